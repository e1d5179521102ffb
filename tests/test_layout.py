"""The package layout: one subpackage per stage, no import cycles, robots in every install.

Every module's imports are read with :mod:`ast` (including those under ``if TYPE_CHECKING:`` and
inside functions: a dependency is a dependency), resolved to modules of ``mpcwalk``, and checked
against the stage order of the README's layout section.
"""

from __future__ import annotations

import ast
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "mpcwalk"

#: Stages, lowest first; a module may import its own stage and those before it.
STAGES = ("root", "steps", "com", "body", "sim", "bench", "cli")
MAX_LINES = 400


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def modules() -> dict[str, Path]:
    return {module_name(path): path for path in sorted(PACKAGE.rglob("*.py"))}


def stage_of(module: str) -> str:
    """``mpcwalk.com.qp.base`` and ``mpcwalk.com`` are in ``com``; ``mpcwalk.params`` is a root module."""
    parts = module.split(".")
    return parts[1] if len(parts) >= 2 and parts[1] in STAGES else "root"


def imports_of(module: str, path: Path, known: set[str]) -> list[tuple[str, list[str], int]]:
    """``(imported module, names, line)`` for every import of a module inside mpcwalk."""
    tree = ast.parse(path.read_text(), filename=str(path))
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] == "mpcwalk":
                    found.append((alias.name, [], node.lineno))
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.split(".")[0] != "mpcwalk":
                continue
            names = [alias.name for alias in node.names]
            submodules = [f"{target}.{name}" for name in names if f"{target}.{name}" in known]
            others = [n for n in names if f"{target}.{n}" not in known]
            if others or not submodules:
                found.append((target, others, node.lineno))
            found.extend((sub, [], node.lineno) for sub in submodules)
    return found


def import_graph() -> dict[str, set[str]]:
    table = modules()
    known = set(table)
    return {name: {target for target, _, _ in imports_of(name, path, known) if target in known}
            for name, path in table.items()}


def test_no_import_cycle():
    graph = import_graph()
    # Tarjan-free check: depth-first search with colours, reporting the first cycle found.
    colour: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        colour[node] = 1
        stack.append(node)
        for target in sorted(graph[node]):
            if target == node or (node.startswith(target + ".") and target != "mpcwalk"):
                continue  # a module importing its own package's __init__ is not a cycle here
            if colour.get(target) == 1:
                return stack[stack.index(target):] + [target]
            if colour.get(target) is None:
                cycle = visit(target)
                if cycle:
                    return cycle
        stack.pop()
        colour[node] = 2
        return None

    for node in sorted(graph):
        if node != "mpcwalk" and colour.get(node) is None:
            cycle = visit(node)
            assert cycle is None, "import cycle: " + " -> ".join(cycle)


def test_lower_stages_never_import_higher_ones():
    table = modules()
    known = set(table)
    wrong = []
    for name, path in table.items():
        if name == "mpcwalk":
            continue  # the public API re-exports every stage
        mine = stage_of(name)
        for target, _, line in imports_of(name, path, known):
            if target == "mpcwalk":
                continue
            theirs = stage_of(target)
            if STAGES.index(theirs) > STAGES.index(mine):
                wrong.append(f"{path.relative_to(ROOT)}:{line} ({mine}) imports {target} ({theirs})")
    assert not wrong, "\n".join(wrong)


def test_no_module_imports_underscore_names():
    table = modules()
    known = set(table)
    wrong = [f"{path.relative_to(ROOT)}:{line} imports {name} from {target}"
             for module, path in table.items()
             for target, names, line in imports_of(module, path, known)
             for name in names if name.startswith("_") and name != "__version__"]
    assert not wrong, "\n".join(wrong)


def test_modules_stay_small():
    long = {str(path.relative_to(ROOT)): count for path in PACKAGE.rglob("*.py")
            if (count := len(path.read_text().splitlines())) > MAX_LINES}
    assert not long, f"modules over {MAX_LINES} lines (split them by concept): {long}"


def test_every_package_is_listed_in_pyproject():
    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    packages = {module_name(path) for path in PACKAGE.rglob("__init__.py")}
    assert packages <= listed, f"add to [tool.setuptools] packages: {sorted(packages - listed)}"


def test_public_api_still_imports_from_the_top():
    import mpcwalk

    for name in mpcwalk.__all__:
        assert getattr(mpcwalk, name) is not None, name


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("wheel")
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q",
                    str(ROOT), "-w", str(out)], check=True, capture_output=True, timeout=300)
    return next(out.glob("mpcwalk-*.whl"))


def test_wheel_ships_the_robots_folder(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    expected = {
        "mpcwalk/robots_data/hrp2like/hrp2like.urdf", "mpcwalk/robots_data/hrp2like/robot.toml",
        "mpcwalk/robots_data/hrp2like/README.md", "mpcwalk/robots_data/hrp2like/LICENSE",
        "mpcwalk/robots_data/talos/robot.toml", "mpcwalk/robots_data/g1/robot.toml",
    }
    assert expected <= names, sorted(expected - names)
    for folder in ("hrp2like", "talos", "g1"):
        for name in ("robot.toml",):
            shipped = zipfile.ZipFile(wheel).read(f"mpcwalk/robots_data/{folder}/{name}")
            assert shipped == (ROOT / "robots" / folder / name).read_bytes()
    modules_in_wheel = {name for name in names if name.endswith(".py") and name.startswith("mpcwalk/")}
    for path in PACKAGE.rglob("*.py"):
        assert str(path.relative_to(ROOT)) in modules_in_wheel, path


def test_readme_layout_names_every_module():
    readme = (ROOT / "README.md").read_text()
    begin = readme.index("```\nmpcwalk/", readme.index("## Layout"))
    block = readme[begin: readme.index("\n```", begin + 4)]
    named: dict[str, set[str]] = {}
    current = None
    for line in block.splitlines()[1:]:
        words = line.split()
        if words and words[0].endswith("/"):
            current = "." if words[0] == "mpcwalk/" else words[0].rstrip("/")
            words = [word for word in words[1:] if word != "root:"]
        if current is not None:
            named.setdefault(current, set()).update(words)
    missing = [str(path.relative_to(ROOT)) for path in sorted(PACKAGE.rglob("*.py"))
               if path.name not in ("__init__.py", "__main__.py")
               and path.stem not in named.get(str(path.parent.relative_to(PACKAGE)), set())]
    assert not missing, f"the README's layout block does not name: {missing}"

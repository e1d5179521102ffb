"""Atomic outputs and the command line's texts: a failed write leaves the previous file or none."""

import argparse
import errno

import numpy as np
import pytest

import mpcwalk
from mpcwalk import plot as plot_module
from mpcwalk.body.robots import available_robots
from mpcwalk.cli import build_parser, main
from mpcwalk.com.qp.factory import solver_names
from mpcwalk.output import OutputError, OutputFiles, atomic_path
from mpcwalk.trajectory import read_csv

STEPS = ["--steps", "0 0.095 0 0.2 -0.19 0 0 0.19 0"]


def _files(folder):
    return sorted(p.name for p in folder.iterdir())


def test_atomic_path_keeps_the_previous_file_on_failure(tmp_path):
    target = tmp_path / "walk.csv"
    target.write_text("previous\n")
    with pytest.raises(OSError):
        with atomic_path(target) as temporary:
            temporary.write_text("partial")
            raise OSError(errno.EFBIG, "File too large")
    assert target.read_text() == "previous\n"
    assert _files(tmp_path) == ["walk.csv"]
    with atomic_path(target) as temporary:
        temporary.write_text("new\n")
        assert target.read_text() == "previous\n"  # not replaced before the block ends
    assert target.read_text() == "new\n" and _files(tmp_path) == ["walk.csv"]


def test_output_files_publish_all_or_none(tmp_path):
    with pytest.raises(RuntimeError):
        with OutputFiles() as outputs:
            outputs.stage(tmp_path / "a.csv").write_text("a")
            outputs.stage(tmp_path / "b.png").write_text("b")
            raise RuntimeError("the figure failed")
    assert _files(tmp_path) == []
    with OutputFiles() as outputs:
        outputs.stage(tmp_path / "a.csv").write_text("a")
    assert _files(tmp_path) == ["a.csv"]
    with pytest.raises(OutputError, match="does not exist"):
        OutputFiles().stage(tmp_path / "missing" / "a.csv")


def _fail_while_writing(monkeypatch, module, name):
    original = getattr(module, name)

    def write_then_fail(*args, **kwargs):
        original(*args, **kwargs)
        raise OSError(errno.EFBIG, "File too large (injected)")

    monkeypatch.setattr(module, name, write_then_fail)


def test_a_failing_plot_leaves_no_new_csv(tmp_path, monkeypatch, capsys):
    """Issue 13: when --plot fails after --out, the CSV must not be left, and an old one stays."""
    out, figure = tmp_path / "walk.csv", tmp_path / "walk.png"
    assert main(["walk", *STEPS, "--out", str(out)]) == 0
    previous = out.read_bytes()
    _fail_while_writing(monkeypatch, plot_module, "plot_walk")
    assert main(["walk", "--out", str(out), "--plot", str(figure)]) == 2  # another walk
    assert "File too large" in capsys.readouterr().err
    assert out.read_bytes() == previous and _files(tmp_path) == ["walk.csv"]
    out.unlink()
    assert main(["walk", "--out", str(out), "--plot", str(figure)]) == 2
    assert _files(tmp_path) == []


@pytest.mark.parametrize("suffix,module,name", [(".csv", "csv_writer", None), (".npz", np, "savez")])
def test_a_failed_trajectory_write_leaves_the_previous_file(suffix, module, name, tmp_path,
                                                            monkeypatch, capsys):
    out = tmp_path / f"walk{suffix}"
    assert main(["walk", *STEPS, "--out", str(out)]) == 0
    previous = out.read_bytes()
    if name is None:  # the CSV: fail after half the rows, as a full disk would
        import csv

        writer = csv.writer

        class Failing:
            def __init__(self, stream):
                self.writer = writer(stream)

            def writerow(self, row):
                self.writer.writerow(row)

            def writerows(self, rows):
                self.writer.writerows(rows[: len(rows) // 2])
                raise OSError(errno.ENOSPC, "No space left on device (injected)")

        monkeypatch.setattr("mpcwalk.trajectory.csv.writer", Failing)
    else:
        _fail_while_writing(monkeypatch, module, name)
    assert main(["walk", "--out", str(out)]) == 2
    capsys.readouterr()
    assert out.read_bytes() == previous and _files(tmp_path) == [out.name]
    if suffix == ".csv":
        assert len(read_csv(out)["t"]) > 500


def test_compare_plot_says_what_it_wrote(tmp_path, capsys):
    figure = tmp_path / "compare.png"
    assert main(["compare", *STEPS, "--qp-period", "0.1", "--double-support", "0.1",
                 "--plot", str(figure)]) == 0
    assert f"wrote {figure}" in capsys.readouterr().out
    assert figure.stat().st_size > 10_000


def _actions(parser):
    yield parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                yield from _actions(sub)


def test_every_flag_has_a_help_line_without_markup():
    for parser in _actions(build_parser()):
        texts = [parser.description or ""]
        for action in parser._actions:
            if action.option_strings and action.help != argparse.SUPPRESS:
                assert action.help, f"{parser.prog} {action.option_strings} has no help"
                texts.append(action.help)
        for text in texts:
            for markup in ("``", ":class:", ":func:", ":mod:", ":meth:"):
                assert markup not in text, f"{parser.prog}: {text!r}"


def test_solver_and_robot_flags_list_their_choices(capsys):
    with pytest.raises(SystemExit):
        build_parser().parse_args(["walk", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    for name in solver_names():
        assert name in text.replace("- ", "-")
    assert "daqp-direct" in text.replace("- ", "-")
    for robot in available_robots():
        assert robot in text


def test_version(capsys):
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"mpcwalk {mpcwalk.__version__}"

"""A walk as a self-contained meshcat HTML animation (``mpcwalk walk --whole-body --html``).

meshcat's ``Visualizer()`` starts a ZMQ server subprocess and ``static_html()`` asks that server
for the scene, so meshcat alone cannot write the file offline. :class:`OfflineWindow` stands in
for meshcat's ``ViewerWindow``: it keeps the scene tree the server would keep (objects,
properties, transforms, animation per path, in the server's order) and renders it into the
same HTML page as the server's ``get_scene`` (the viewer's ``main.min.js`` inlined, every
command a base64 msgpack blob). No process is started and no socket is opened.
"""

from __future__ import annotations

import base64
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import MissingDependency
from .robots import RobotDescription, load_model
from .wholebody import JointTrajectory

_PAGE = """<!DOCTYPE html>
<html>
<head><meta charset=utf-8><title>{title}</title></head>
<body>
<div id="meshcat-pane"></div>
<script>
{script}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
{commands}
</script>
<style>body {{margin: 0;}} #meshcat-pane {{width: 100vw; height: 100vh; overflow: hidden;}}</style>
</body>
</html>
"""

_COMMAND = """fetch("data:application/octet-binary;base64,{}")
  .then(res => res.arrayBuffer())
  .then(buffer => viewer.handle_command_bytearray(new Uint8Array(buffer)));
"""


def _meshcat() -> Any:
    try:
        with warnings.catch_warnings():  # meshcat's server module imports a deprecated zmq API
            warnings.simplefilter("ignore", DeprecationWarning)
            import meshcat  # noqa: PLC0415
            import meshcat.animation  # noqa: F401, PLC0415
        import umsgpack  # noqa: PLC0415
    except ImportError as error:  # pragma: no cover - depends on the environment
        raise MissingDependency("meshcat", "wholebody") from error
    return meshcat, umsgpack


class _Node(dict):
    """One path of the scene tree (children by name)."""

    def __init__(self) -> None:
        super().__init__()
        self.object: bytes | None = None
        self.properties: list[bytes] = []
        self.transform: bytes | None = None
        self.animation: bytes | None = None

    def walk(self):
        yield self
        for child in self.values():
            yield from child.walk()


class OfflineWindow:
    """A meshcat ``ViewerWindow`` that records the scene instead of talking to a server.

    Use it as ``meshcat.Visualizer(window=OfflineWindow())``; ``static_html()`` then works.
    """

    web_url = "(offline: no server)"

    def __init__(self, title: str = "mpcwalk") -> None:
        self.title = title
        self.tree = _Node()

    def _node(self, path: Sequence[str]) -> _Node:
        node = self.tree
        for name in path:
            node = node.setdefault(name, _Node())
        return node

    def send(self, command: Any) -> None:
        """Record one meshcat command (``SetObject``, ``SetTransform``, ...)."""
        _, umsgpack = _meshcat()
        data = command.lower()
        kind = data["type"]
        path = [p for p in data.get("path", "").split("/") if p]
        blob = umsgpack.packb(data)
        if kind == "delete":
            if path:
                self._node(path[:-1]).pop(path[-1], None)
            else:
                self.tree = _Node()
            return
        node = self._node(path)
        if kind == "set_object":
            node.object, node.properties = blob, []
        elif kind == "set_property":
            node.properties.append(blob)
        elif kind == "set_transform":
            node.transform = blob
        elif kind == "set_animation":
            node.animation = blob

    def get_scene(self) -> str:
        """The standalone HTML page of the recorded scene."""
        meshcat, _ = _meshcat()
        script_path = Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js"
        commands = []
        for node in self.tree.walk():
            for blob in (node.object, *node.properties, node.transform, node.animation):
                if blob is not None:
                    commands.append(_COMMAND.format(base64.b64encode(blob).decode("ascii")))
        return _PAGE.format(title=self.title, script=script_path.read_text(),
                            commands="".join(commands))

    def open(self) -> OfflineWindow:  # pragma: no cover - nothing to open
        """Nothing to open: write :meth:`get_scene` to a file instead."""
        return self


def _package_dirs(urdf_path: Path) -> list[str]:
    """Every ancestor of the URDF: ``package://name/...`` resolves under one of them."""
    return [str(parent) for parent in Path(urdf_path).resolve().parents]


def walk_animation_html(description: RobotDescription, joints: JointTrajectory,
                        frame_rate: float = 25.0) -> str:
    """HTML page animating a joint trajectory (visual meshes of the robot's URDF).

    Args:
        description: Robot description (its URDF and meshes).
        joints: The walk.
        frame_rate: Animation frames per second (the trajectory is subsampled) [1/s].

    Returns:
        The page (open it in a browser; the animation plays in the "Animations" panel).
    """
    meshcat, _ = _meshcat()
    import pinocchio as pin  # noqa: PLC0415
    from pinocchio.visualize import MeshcatVisualizer  # noqa: PLC0415

    model = load_model(description)
    visual = pin.buildGeomFromUrdf(model, str(description.urdf_path), pin.GeometryType.VISUAL,
                                   package_dirs=_package_dirs(description.urdf_path))
    visualizer = meshcat.Visualizer(window=OfflineWindow(f"mpcwalk: {description.name} walk"))
    robot = MeshcatVisualizer(model, pin.GeometryModel(), visual)
    robot.initViewer(viewer=visualizer, open=False, loadModel=False)
    robot.loadViewerModel(rootNodeName=description.name)
    robot.display(joints.q[0])
    animation = meshcat.animation.Animation(default_framerate=frame_rate)
    duration = joints.time[-1] - joints.time[0]
    for frame in range(int(duration * frame_rate) + 1):
        sample = min(int(round(frame / frame_rate / joints.sampling_period)),
                     joints.sample_count - 1)
        with animation.at_frame(visualizer, frame) as recorder:
            robot.viewer = recorder
            robot.display(np.asarray(joints.q[sample]))
    robot.viewer = visualizer
    visualizer.set_animation(animation, play=True, repetitions=1)
    return visualizer.static_html()


def write_walk_html(path: str | Path, description: RobotDescription, joints: JointTrajectory,
                    frame_rate: float = 25.0) -> Path:
    """Write :func:`walk_animation_html` to ``path`` and return the path."""
    path = Path(path)
    path.write_text(walk_animation_html(description, joints, frame_rate), encoding="utf-8")
    return path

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
import math
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import MissingDependency
from ..output import atomic_path
from .robots import RobotDescription, load_model
from .wholebody import JointTrajectory

_PAGE = """<!DOCTYPE html>
<html>
<head><meta charset=utf-8><title>{title}</title></head>
<body>
<div id="meshcat-pane"></div>
{legend}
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

    def __init__(self, title: str = "mpcwalk", legend: str = "") -> None:
        self.title = title
        self.legend = legend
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
                            commands="".join(commands), legend=self.legend)

    def open(self) -> OfflineWindow:  # pragma: no cover - nothing to open
        """Nothing to open: write :meth:`get_scene` to a file instead."""
        return self


def _package_dirs(urdf_path: Path) -> list[str]:
    """Every ancestor of the URDF: ``package://name/...`` resolves under one of them."""
    return [str(parent) for parent in Path(urdf_path).resolve().parents]


#: Colours of the scene's overlays (those of the figures): left and right soles, ZMP reference,
#: cart-table ZMP, multibody ZMP, CoM.
OVERLAY_COLOURS = {"left": 0x1F77B4, "right": 0xD62728, "zmp_reference": 0x1A1A1A,
                   "zmp": 0x2CA02C, "zmp_multibody": 0xFF7F0E, "com": 0x9467BD}

_LEGEND = """<div style="position: fixed; left: 8px; bottom: 8px; padding: 6px 10px; font: 13px sans-serif;
 background: rgba(255,255,255,0.85); border-radius: 4px">{}</div>"""


def _legend(entries: Sequence[tuple[str, str]]) -> str:
    items = "".join(f'<div><span style="display:inline-block; width:14px; height:10px; margin-right:6px; '
                    f'background:#{OVERLAY_COLOURS[key]:06x}"></span>{text}</div>' for key, text in entries)
    return _LEGEND.format(items + "<div>The animation loops; its controls are in the Animations panel."
                          "</div>")


def _line(meshcat: Any, points_xy: np.ndarray, height: float | np.ndarray, colour: int) -> Any:
    points = np.column_stack([points_xy[:, 0], points_xy[:, 1],
                              np.broadcast_to(height, len(points_xy))]).T.astype(np.float32)
    geometry = meshcat.geometry
    return geometry.Line(geometry.PointsGeometry(points),
                         geometry.LineBasicMaterial(color=colour, linewidth=2))


def add_walk_overlays(visualizer: Any, walk: Any | None, footprints: Sequence[tuple[np.ndarray, str]],
                      zmp_multibody: np.ndarray | None = None) -> list[tuple[str, str]]:
    """Draw footprints, ZMP and CoM paths in a meshcat scene (under ``overlay/``).

    Args:
        visualizer: A ``meshcat.Visualizer``.
        walk: The cart-table walk (:class:`~mpcwalk.trajectory.WalkTrajectory`: ``zmp_reference``,
            ``zmp``, ``com_position``), or None.
        footprints: ``(corners, side)`` of each sole on the ground: ``(4, 2)`` corners [m], world
            frame, and ``'left'`` or ``'right'``.
        zmp_multibody: ``(K, 2)`` multibody ZMP [m], or None.

    Returns:
        The legend entries ``(colour key, text)`` of what was drawn.
    """
    meshcat, _ = _meshcat()
    geometry = meshcat.geometry
    entries = []
    for number, (corners, side) in enumerate(footprints):
        vertices = np.column_stack([corners, np.full(4, 0.002)])
        mesh = geometry.TriangularMeshGeometry(vertices, np.array([[0, 1, 2], [0, 2, 3]]))
        visualizer[f"overlay/footprints/{number}"].set_object(
            mesh, geometry.MeshBasicMaterial(color=OVERLAY_COLOURS[side], side=2))
    if footprints:
        entries += [("left", "left footprints"), ("right", "right footprints")]
    if walk is not None:
        for key, points, height, text in (
                ("zmp_reference", walk.zmp_reference, 0.004, "ZMP reference"),
                ("zmp", walk.zmp, 0.006, "cart-table ZMP"),
                ("com", walk.com_position[:, :2], walk.com_position[:, 2], "CoM")):
            visualizer[f"overlay/{key}"].set_object(_line(meshcat, points, height, OVERLAY_COLOURS[key]))
            entries.append((key, text))
    if zmp_multibody is not None:
        visualizer["overlay/zmp_multibody"].set_object(
            _line(meshcat, zmp_multibody, 0.008, OVERLAY_COLOURS["zmp_multibody"]))
        entries.append(("zmp_multibody", "multibody ZMP"))
    corners = [c for c, _ in footprints] + ([walk.zmp_reference] if walk is not None else [])
    if corners:  # look at the middle of the walk from its right, above
        points = np.vstack(corners)
        centre = 0.5 * (points.min(axis=0) + points.max(axis=0))
        span = float(np.ptp(points, axis=0).max())
        visualizer["/Cameras/default"].set_transform(meshcat.transformations.translation_matrix(
            [centre[0], centre[1], 0.0]))
        # the camera's own frame is three.js's: y up, z towards the viewer
        distance = max(3.2, 1.6 * span)
        visualizer["/Cameras/default/rotated/<object>"].set_property(
            "position", [0.25 * distance, 0.7 * distance, 1.0 * distance])
    return entries


def walk_animation_html(description: RobotDescription, joints: JointTrajectory,
                        frame_rate: float = 25.0, walk: Any | None = None,
                        footprints: Sequence[tuple[np.ndarray, str]] = (),
                        zmp_multibody: np.ndarray | None = None) -> str:
    """HTML page animating a joint trajectory (visual meshes of the robot's URDF), looping.

    Args:
        description: Robot description (its URDF and meshes).
        joints: The walk.
        frame_rate: Animation frames per second (the trajectory is subsampled) [1/s].
        walk: The cart-table walk whose ZMP reference, ZMP and CoM are drawn (see
            :func:`add_walk_overlays`), or None.
        footprints: Soles drawn on the ground, ``(corners, side)``.
        zmp_multibody: Multibody ZMP path drawn, or None.

    Returns:
        The page (open it in a browser; the animation loops, its controls are in the
        "Animations" panel).
    """
    meshcat, _ = _meshcat()
    import pinocchio as pin  # noqa: PLC0415
    from pinocchio.visualize import MeshcatVisualizer  # noqa: PLC0415

    model = load_model(description)
    visual = pin.buildGeomFromUrdf(model, str(description.urdf_path), pin.GeometryType.VISUAL,
                                   package_dirs=_package_dirs(description.urdf_path))
    window = OfflineWindow(f"mpcwalk: {description.name} walk")
    visualizer = meshcat.Visualizer(window=window)
    window.legend = _legend(add_walk_overlays(visualizer, walk, footprints, zmp_multibody))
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
    visualizer.set_animation(animation, play=True, repetitions=math.inf)  # loops
    return visualizer.static_html()


def write_walk_html(path: str | Path, description: RobotDescription, joints: JointTrajectory,
                    frame_rate: float = 25.0, **overlays: Any) -> Path:
    """Write :func:`walk_animation_html` (``overlays``: its keyword arguments) atomically to ``path``."""
    path = Path(path)
    page = walk_animation_html(description, joints, frame_rate, **overlays)
    with atomic_path(path) as temporary:
        temporary.write_text(page, encoding="utf-8")
    return path

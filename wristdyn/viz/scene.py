"""The meshcat scene of the wrist, shared by the live viewers and the offline pages.

:class:`_Scene` describes the standalone wrist's scene: its objects (the links from
the URDF's primitive visuals through :class:`pinocchio.visualize.MeshcatVisualizer`,
the cylinders of :mod:`wristdyn.viz.drawing`, the tool triad, the tool-point path),
its root, camera and background, and a :class:`_Frame` of poses and chamber colours
per instant. The mounted wrist's scene (:mod:`wristdyn.viz.mounted`) sends its objects
and frames with the same helpers (:func:`_load_scene`, :func:`_scene_frame`).

Scene conventions: the meshcat scene's z axis points up. The URDF's Σ0 has gravity
along +z0, so the scene's root node ``/meshcat/wristdyn`` rotates Σ0 to put gravity
downwards (and centres the wrist at the origin): the wrist hangs from its base.

What a replay reads from a run is a :class:`MotionRecord` (a
:class:`~wristdyn.sim.result.SimResult` is one), validated once by
:func:`_record_arrays` and sampled by :func:`_sample`.

Optional dependencies: ``meshcat`` and ``pinocchio.visualize`` are imported inside the
functions that use them (:func:`_require_meshcat`, :func:`_require_pinocchio_meshcat`).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
import pinocchio as pin

from ..errors import InputShapeError, ModelError, NonFiniteError, ParameterError, UsageError, ViewerError
from ..model.wrist import Wrist
from .drawing import (
    BACKGROUND,
    CHAMBER_KEYS,
    CYLINDER_PARTS,
    NEUTRAL_CHAMBER,
    TOOL_PATH_COLOR,
    CylinderDrawing,
    CylinderPlacement,
    _check_range,
    _Kinematics,
    pressure_color,
)

__all__ = ["MotionRecord"]

ArrayLike = Sequence[float] | np.ndarray

MESHCAT_INSTALL_HINT = "install it with `pip install meshcat` (or `pip install -e .` in the wristdyn checkout)"
PINOCCHIO_VISUALIZE_HINT = (
    "pinocchio.visualize is missing: install pinocchio with its Python extras (`pip install pin`)"
)

_ROOT = "wristdyn"
_ROBOT = f"{_ROOT}/robot"
_CAMERA_NODE = "/Cameras/default/rotated/<object>"
_CAMERA_FOV = 75.0  # [deg]: meshcat's default PerspectiveCamera
_CAMERA_DIRECTION = np.array([1.0, 0.6, 0.3])  # from the wrist towards the eye, scene axes (z up)
_TRIAD_AXES = (  # tool-frame axes: name, colour, rotation of three.js's cylinder (along y) onto the axis
    ("x", (0.9, 0.1, 0.1), np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])),
    ("y", (0.1, 0.75, 0.1), np.eye(3)),
    ("z", (0.1, 0.2, 0.95), np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])),
)


# --- inputs ----------------------------------------------------------------------
class MotionRecord(Protocol):
    """What the replays read from a simulation result (:class:`~wristdyn.sim.result.SimResult` has it).

    Attributes:
        t: Sample times (N,) [s], increasing.
        q: Joint angles (N, 3) [rad].
        pressures: Name → (N,) absolute pressure [Pa]; ``pitch_a``, ``pitch_b``,
            ``swing_a``, ``swing_b`` colour the chambers (missing keys: neutral colour).
    """

    @property
    def t(self) -> np.ndarray:
        """Sample times (N,) [s]."""

    @property
    def q(self) -> np.ndarray:
        """Joint angles (N, 3) [rad]."""

    @property
    def pressures(self) -> Mapping[str, np.ndarray]:
        """Absolute pressures by name (N,) [Pa]."""


# --- the scene ----------------------------------------------------------------------
@dataclass
class _Pose:
    """A node's pose relative to its parent: rigid transform and scale."""

    transform: np.ndarray
    scale: np.ndarray | None = None

    def matrix(self) -> np.ndarray:
        """Homogeneous matrix with the scale applied on the node's own axes."""
        if self.scale is None:
            return self.transform
        return self.transform @ np.diag([*self.scale, 1.0])


@dataclass
class _Frame:
    """Everything that changes between two instants of the scene."""

    poses: dict[str, _Pose]
    colors: dict[str, tuple[float, float, float]]


def _rigid_and_scale(m: np.ndarray, scale: np.ndarray) -> _Pose:
    s = np.asarray(scale, dtype=float)
    return _Pose(m.copy(), None if np.allclose(s, 1.0) else s.copy())


def _require_meshcat() -> Any:
    try:
        with warnings.catch_warnings():
            # meshcat 0.3.2 imports pyzmq's deprecated zmq.eventloop.ioloop when it loads its server module
            # (its code, not ours: it says nothing to a wristdyn user).
            warnings.filterwarnings("ignore", "zmq.eventloop.ioloop is deprecated", DeprecationWarning)
            import meshcat
            import meshcat.geometry
            import meshcat.servers.zmqserver
    except ImportError as exc:  # pragma: no cover - exercised only without meshcat
        raise ImportError(f"wristdyn.viz needs meshcat: {MESHCAT_INSTALL_HINT}") from exc
    return meshcat


def _require_pinocchio_meshcat() -> Any:
    try:
        from pinocchio.visualize import MeshcatVisualizer
    except ImportError as exc:  # pragma: no cover - exercised only without pinocchio.visualize
        raise ImportError(PINOCCHIO_VISUALIZE_HINT) from exc
    return MeshcatVisualizer


def _color_int(rgb: Sequence[float]) -> int:
    r, g, b = (min(255, max(0, round(255 * float(c)))) for c in rgb[:3])
    return (r << 16) | (g << 8) | b


def _check_q(name: str, q: ArrayLike) -> np.ndarray:
    arr = np.asarray(q, dtype=float)
    if arr.shape != (3,):
        raise InputShapeError(name, arr.shape, "(3,)")
    if not np.all(np.isfinite(arr)):
        raise NonFiniteError(name, arr)
    return arr


def _load_scene(
    vis: Any,
    *,
    root: str,
    model: pin.Model,
    visual_model: Any,
    visual_paths: list[str],
    root_transform: np.ndarray,
    drawings: Mapping[str, CylinderDrawing],
    tool_triad: float,
    show_grid: bool,
    camera_position: list[float],
) -> Any:
    """Send a scene's objects to a meshcat visualizer: link visuals, cylinders, tool triad, background, camera.

    Args:
        vis: A ``meshcat.Visualizer`` (live, or on a recording window).
        root: The scene's root node; the links go under ``root/robot``.
        model: Pinocchio model of the links.
        visual_model: Its visual geometry.
        visual_paths: The node of each geometry object, as the frames address them.
        root_transform: Pose of the root node (4, 4).
        drawings: Cylinder drawings by name.
        tool_triad: Length of the tool frame's axes [m] (0: none).
        show_grid: Show meshcat's ground grid.
        camera_position: Eye position in three.js axes [m].

    Returns:
        The ``pinocchio.visualize.MeshcatVisualizer`` holding the link visuals.
    """
    mg = _require_meshcat().geometry
    meshcat_visualizer = _require_pinocchio_meshcat()
    viz = meshcat_visualizer(model, None, visual_model)
    viz.initViewer(viewer=vis)
    viz.loadViewerModel(rootNodeName=f"{root}/robot")
    names = [viz.getViewerNodeName(g, pin.GeometryType.VISUAL) for g in visual_model.geometryObjects]
    if names != visual_paths:
        raise ViewerError(f"unexpected pinocchio node names: {names[:3]} ...")
    vis[root].set_transform(root_transform)
    for name, drawing in drawings.items():
        for part, (color, unit) in CYLINDER_PARTS.items():
            start, end, radius = drawing.parts(0.0, drawing.closed_length)[part]
            height = 1.0 if unit else end - start
            material = mg.MeshPhongMaterial(color=_color_int(color), shininess=60.0)
            vis[f"{root}/cylinders/{name}/{part}"].set_object(mg.Cylinder(height, radius), material)
    if tool_triad > 0.0:
        length, radius = tool_triad, 0.05 * tool_triad
        for axis, color, rot in _TRIAD_AXES:
            node = vis[f"{root}/tool/{axis}"]
            node.set_object(mg.Cylinder(length, radius), mg.MeshLambertMaterial(color=_color_int(color)))
            t = np.eye(4)
            t[:3, :3] = rot
            t[:3, 3] = 0.5 * length * rot[:, 1]
            node.set_transform(t)
    vis["/Background"].set_property("top_color", list(BACKGROUND[0]))
    vis["/Background"].set_property("bottom_color", list(BACKGROUND[1]))
    vis["/Grid"].set_property("visible", bool(show_grid))
    vis["/Axes"].set_property("visible", False)
    vis[_CAMERA_NODE].set_property("position", camera_position)
    return viz


def _set_tool_path(vis: Any, root: str, points: np.ndarray | None) -> None:
    """Draw a tool-point path (N, 3) [m], in the root node's axes, as a line under ``root``; None removes it."""
    if points is None or len(points) < 2:
        vis[f"{root}/tool_path"].delete()
        return
    mg = _require_meshcat().geometry
    pts = np.asarray(points, dtype=np.float32)
    if len(pts) > 4000:
        pts = pts[np.linspace(0, len(pts) - 1, 4000).round().astype(int)]
    vis[f"{root}/tool_path"].set_object(
        mg.Line(mg.PointsGeometry(pts.T.copy()), mg.LineBasicMaterial(color=_color_int(TOOL_PATH_COLOR)))
    )


def _scene_frame(
    root: str,
    visual_paths: list[str],
    visual_model: Any,
    visual_data: Any,
    cylinders: Mapping[str, CylinderPlacement],
    pressure_range: tuple[float, float],
    pressures: Mapping[str, float] | None,
    tool_pose: np.ndarray,
    base_pose: np.ndarray | None = None,
) -> _Frame:
    """Poses and chamber colours of one instant, from updated kinematics.

    Args:
        root: The scene's root node.
        visual_paths: Node of each geometry object.
        visual_model: The visual geometry.
        visual_data: Its placements, updated to this instant.
        cylinders: Cylinder placements in Σ0.
        pressure_range: Colour-map range [Pa].
        pressures: Absolute chamber pressures [Pa] by key; missing ones are grey.
        tool_pose: Pose of the tool node (4, 4).
        base_pose: Pose of Σ0 under the root (None: Σ0 is the root's frame).

    Raises:
        NonFiniteError: On a non-finite pressure.
    """
    poses: dict[str, _Pose] = {}
    for i, g in enumerate(visual_model.geometryObjects):
        poses[visual_paths[i]] = _rigid_and_scale(np.asarray(visual_data.oMg[i].homogeneous), np.asarray(g.meshScale))
    colors: dict[str, tuple[float, float, float]] = {}
    low, high = pressure_range
    for name, placement in cylinders.items():
        base = f"{root}/cylinders/{name}"
        poses[base] = _Pose(placement.barrel if base_pose is None else base_pose @ placement.barrel)
        for part, (_, unit) in CYLINDER_PARTS.items():
            scale = np.array([1.0, placement.lengths[part], 1.0]) if unit else None
            poses[f"{base}/{part}"] = _Pose(placement.parts[part], scale)
        for part, key in zip(("chamber_a", "chamber_b"), CHAMBER_KEYS[name], strict=True):
            value = None if pressures is None else pressures.get(key)
            if value is None:
                colors[f"{base}/{part}"] = NEUTRAL_CHAMBER
            else:
                p = float(value)
                if not math.isfinite(p):
                    raise NonFiniteError(f"pressures[{key!r}]", p)
                colors[f"{base}/{part}"] = pressure_color(p, low, high)
    poses[f"{root}/tool"] = _Pose(tool_pose)
    return _Frame(poses, colors)


class _Scene:
    """The wrist's meshcat scene: objects, root, camera; per-instant poses and colours."""

    def __init__(
        self,
        wrist: Wrist,
        *,
        pressure_range: tuple[float, float] | None = None,
        show_grid: bool = False,
        tool_triad: float = 0.1,
    ) -> None:
        if wrist.urdf_path is None:
            raise ModelError("wrist.urdf_path", None, "the URDF file of the wrist (build it with wristdyn.load())")
        if not (math.isfinite(tool_triad) and tool_triad >= 0.0):
            raise ParameterError("tool_triad", tool_triad, "finite and >= 0 [m]")
        self.wrist = wrist
        self.pressure_range = _check_range(pressure_range)
        self.show_grid = show_grid
        self.tool_triad = float(tool_triad)
        self.visual_model = pin.buildGeomFromUrdf(wrist.model, str(wrist.urdf_path), pin.GeometryType.VISUAL)
        self.kin = _Kinematics(wrist, self.visual_model)
        self.root_transform, self.radius = self._root_and_radius()
        self.pinocchio: Any = None
        self._visual_paths = [f"{_ROBOT}/visuals/{g.name}" for g in self.visual_model.geometryObjects]

    # --- layout --------------------------------------------------------------------
    def _root_and_radius(self) -> tuple[np.ndarray, float]:
        """Scene root (gravity down, wrist centred at the origin) and the wrist's bounding radius [m]."""
        g = np.asarray(self.wrist.gravity_vector, dtype=float)
        rot = np.eye(3)
        if np.linalg.norm(g) > 0.0:
            g_hat = g / np.linalg.norm(g)
            if float(g_hat @ np.array([0.0, 0.0, -1.0])) < -1.0 + 1e-12:
                rot = np.diag([1.0, -1.0, -1.0])  # gravity along +z0: half turn about x
            else:
                rot = pin.Quaternion.FromTwoVectors(g_hat, np.array([0.0, 0.0, -1.0])).toRotationMatrix()
        self.kin.update(np.zeros(3))
        points = [
            np.asarray(self.kin.visual_data.oMg[i].translation) for i in range(len(self.visual_model.geometryObjects))
        ]
        for placement in self.kin.cylinders().values():
            points.append(placement.barrel[:3, 3])
            points.append(placement.rod_end)
        pts = np.array(points)
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        centre = 0.5 * (lo + hi)
        root = np.eye(4)
        root[:3, :3] = rot
        root[:3, 3] = -rot @ centre
        radius = 0.5 * float(np.linalg.norm(hi - lo)) + 0.06
        return root, radius

    def camera_position(self) -> list[float]:
        """Eye position for meshcat's camera node, in three.js axes (x, z, −y of the scene) [m]."""
        d = _CAMERA_DIRECTION / np.linalg.norm(_CAMERA_DIRECTION)
        distance = self.radius / math.tan(math.radians(0.5 * _CAMERA_FOV)) * 1.3
        eye = distance * d
        return [float(eye[0]), float(eye[2]), float(-eye[1])]

    # --- objects -------------------------------------------------------------------
    def load(self, vis: Any) -> None:
        """Send every object, the root, the camera and the background to a meshcat visualizer.

        Args:
            vis: A ``meshcat.Visualizer`` (live, or on a recording window).
        """
        self.pinocchio = _load_scene(
            vis,
            root=_ROOT,
            model=self.wrist.model,
            visual_model=self.visual_model,
            visual_paths=self._visual_paths,
            root_transform=self.root_transform,
            drawings=self.kin.drawings,
            tool_triad=self.tool_triad,
            show_grid=self.show_grid,
            camera_position=self.camera_position(),
        )

    def set_tool_path(self, vis: Any, points: np.ndarray | None) -> None:
        """Draw the tool-point path (Σ0 points (N, 3) [m]) as a line, or remove it (None)."""
        _set_tool_path(vis, _ROOT, points)

    # --- state ---------------------------------------------------------------------
    def frame(self, q: ArrayLike, pressures: Mapping[str, float] | None = None) -> _Frame:
        """Poses and colours at joint angles q [rad] and chamber pressures [Pa]."""
        kin = self.kin
        kin.update(_check_q("q", q))
        return _scene_frame(
            _ROOT,
            self._visual_paths,
            self.visual_model,
            kin.visual_data,
            kin.cylinders(),
            self.pressure_range,
            pressures,
            kin.frame("tool"),
        )

    def tool_positions(self, q: np.ndarray) -> np.ndarray:
        """Tool point P in Σ0 (N, 3) [m] for joint angles (N, 3) [rad]."""
        out = np.empty((len(q), 3))
        for k, qk in enumerate(q):
            self.kin.update(qk)
            out[k] = self.kin.frame("tool")[:3, 3]
        return out


# --- records ------------------------------------------------------------------------------
def _record_arrays(result: MotionRecord) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
    """Validated (t, q, chamber pressures) of a record."""
    try:
        t = np.asarray(result.t, dtype=float)
        q = np.asarray(result.q, dtype=float)
        raw = result.pressures
    except AttributeError as exc:
        raise UsageError("result", type(result).__name__, "an object with t, q and pressures (a SimResult)") from exc
    if t.ndim != 1 or len(t) < 1:
        raise InputShapeError("result.t", t.shape, "(N,) with N >= 1")
    if q.shape != (len(t), 3):
        raise InputShapeError("result.q", q.shape, f"({len(t)}, 3)")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(q))):
        raise NonFiniteError("result.t/q", "NaN or inf")
    if len(t) > 1 and not np.all(np.diff(t) > 0.0):
        raise ParameterError("result.t", "not increasing", "strictly increasing sample times [s]")
    return t, q, _chamber_pressure_rows(raw, t, "result.pressures")


def _chamber_pressure_rows(raw: Mapping[str, Any] | None, t: np.ndarray, name: str) -> dict[str, np.ndarray]:
    """The chamber pressures [Pa] of a record that has them, each checked to be finite and one per sample time.

    Raises:
        InputShapeError, NonFiniteError: Naming ``name[key]``.
    """
    pressures: dict[str, np.ndarray] = {}
    for keys in CHAMBER_KEYS.values():
        for key in keys:
            if raw is not None and key in raw:
                p = np.asarray(raw[key], dtype=float)
                if p.shape != t.shape:
                    raise InputShapeError(f"{name}[{key!r}]", p.shape, f"({len(t)},)")
                if not np.all(np.isfinite(p)):
                    raise NonFiniteError(f"{name}[{key!r}]", "NaN or inf")
                pressures[key] = p
    return pressures


def _sample(
    t: np.ndarray, q: np.ndarray, pressures: Mapping[str, np.ndarray], tk: float
) -> tuple[np.ndarray, dict[str, float]]:
    """Joint angles and pressures at time tk, linearly interpolated."""
    return _interp(t, q, tk), {k: float(np.interp(tk, t, v)) for k, v in pressures.items()}


def _interp(t: np.ndarray, rows: np.ndarray, tk: float) -> np.ndarray:
    """Each column of rows (N, n) linearly interpolated at time tk (n,)."""
    return np.array([np.interp(tk, t, rows[:, j]) for j in range(rows.shape[1])])


def _tool_path_stride(n: int) -> int:
    """Step through N samples that draws a tool-point path from about 2000 of them."""
    return max(1, n // 2000)


def _check_rates(speed: float, fps: float) -> None:
    """Refuse a playback speed or frame rate that is not finite and positive.

    Raises:
        ParameterError: Naming ``speed`` or ``fps``.
    """
    if not (math.isfinite(speed) and speed > 0.0):
        raise ParameterError("speed", speed, "finite and > 0")
    if not (math.isfinite(fps) and fps > 0.0):
        raise ParameterError("fps", fps, "finite and > 0 [Hz]")

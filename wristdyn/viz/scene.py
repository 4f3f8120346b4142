"""Visual inspection of the wrist: a live meshcat viewer, offline HTML replays, headless screenshots.

Three tools share one scene description (:class:`_Scene`):

* :class:`WristViewer` — a live meshcat
  viewer. The wrist's links come from the URDF's primitive visuals through
  :class:`pinocchio.visualize.MeshcatVisualizer`; each hydraulic cylinder is drawn
  between its pivots (O1–O3 pitch, O5–O6 swing) with its two chambers coloured by
  their pressures; the tool frame is a triad and the tool-point path an optional line.
  ``display(q, pressures)``, ``play(result)`` and ``sweep(duration)`` drive it.
* :func:`export_html` — one self-contained ``.html`` file that replays a
  :class:`~wristdyn.simulation.SimResult` (links, cylinders extending, chamber colours
  following pressure) in any browser, with no server and no network.
* :func:`render_png` — a screenshot of such a file (at a chosen animation time) or of
  a live viewer's page, by headless Chromium.

Scene conventions: the meshcat scene's z axis points up. The URDF's Σ0 has gravity
along +z0, so the scene's root node ``/meshcat/wristdyn`` rotates Σ0 to put gravity
downwards (and centres the wrist at the origin): the wrist hangs from its base.

Cylinder drawing (:class:`CylinderDrawing`): the barrel is a fixed-length tube from
the base pivot along the cylinder axis: a steel cap, chamber A (cap side, full bore),
a steel piston, chamber B (rod side, annulus) and a steel head; the chambers' lengths
follow the stroke x = |pivot-to-pivot| − l. The chrome rod runs from the rod pivot
back into the barrel, to the piston. Chambers are coloured by :func:`pressure_color`,
cyan-blue (tank pressure) → violet → red (supply pressure).

Offline HTML, and why it is not ``meshcat.Visualizer.static_html()``: meshcat 0.3.2's
server writes its scene tree root first, and the animation lives at the root, so its
``set_animation`` command comes *before* the objects it animates. The viewer's
``Animator`` binds each clip to the object found at the clip's path *when the
animation is loaded*: transform tracks bind to the (auto-created) group node and
survive, but tracks on a mesh (its ``<object>`` node, e.g. ``.material.color``) bind
to a placeholder that the later ``set_object`` replaces, so colour animations do
nothing. The static page also decodes each command with an asynchronous
``fetch("data:…")``, so even the order of the commands is not guaranteed. Here the
scene is instead recorded client-side (a recording stand-in for meshcat's ZMQ window,
no server at all), and the page is written by :func:`export_html` itself: every
``set_object`` / ``set_property`` / ``set_transform`` command first, ``set_animation``
last, all decoded synchronously in order. Colour then animates with plain three.js
keyframe tracks: meshcat's JS parses clips with ``THREE.AnimationClip.parse`` and
plays them with ``THREE.AnimationMixer``, whose ``PropertyBinding`` resolves the
track ``.material.color`` (type ``"color"``, a ``ColorKeyframeTrack``, linearly
interpolated) on the chamber meshes. Chamber lengths animate with ``.scale`` tracks.
The inlined ``main.min.js`` contains no URL except the XHTML namespace in four
``document.createElementNS("http://www.w3.org/1999/xhtml", tag)`` calls; in an HTML
document that is exactly ``document.createElement(tag)``, so those calls are
rewritten and the file holds no ``http(s)://`` string at all. A Content-Security-Policy
``<meta>`` forbids the page any network access.

Optional dependencies: ``meshcat`` (viewer, export) and ``pinocchio.visualize``
(viewer, export) are imported inside the functions that use them; headless Chromium
(Debian: ``apt-get install chromium``) is needed only by :func:`render_png`.
"""

from __future__ import annotations

import atexit
import base64
import contextlib
import io
import itertools
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time as _time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Any, Protocol, TypeVar

import numpy as np
import pinocchio as pin

from .errors import (
    BrowserNotFoundError,
    GeometryError,
    InputShapeError,
    NonFiniteError,
    ParameterError,
    RenderError,
    ViewerError,
)
from .geometry import CYLINDER_PIVOTS
from .model import Wrist

__all__ = [
    "CHAMBER_KEYS",
    "PRESSURE_COLOR_STOPS",
    "BrowserNotFoundError",
    "CylinderDrawing",
    "CylinderPlacement",
    "MotionRecord",
    "RenderError",
    "ViewerError",
    "WristViewer",
    "cylinder_drawings",
    "cylinder_placements",
    "default_pressure_range",
    "export_html",
    "find_chromium",
    "pressure_color",
    "render_png",
    "workspace_sweep",
]

ArrayLike = Sequence[float] | np.ndarray

MESHCAT_INSTALL_HINT = "install it with `pip install meshcat` (or `pip install -e .` in the wristdyn checkout)"
PINOCCHIO_VISUALIZE_HINT = (
    "pinocchio.visualize is missing: install pinocchio with its Python extras (`pip install pin`)"
)
CHROMIUM_INSTALL_HINT = (
    "headless Chromium is needed to render screenshots: on Debian/Ubuntu run "
    "`apt-get install chromium` (as root), or point the WRISTDYN_CHROMIUM environment "
    "variable at a Chromium/Chrome executable"
)

CHAMBER_KEYS: dict[str, tuple[str, str]] = {"pitch": ("pitch_a", "pitch_b"), "swing": ("swing_a", "swing_b")}
"""Pressure keys (``SimResult.pressures``) of chamber A (cap side) and B (rod side) per cylinder."""

PRESSURE_COLOR_STOPS: tuple[tuple[float, tuple[float, float, float]], ...] = (
    (0.0, (0.05, 0.62, 0.95)),
    (0.5, (0.55, 0.25, 0.85)),
    (1.0, (0.92, 0.06, 0.06)),
)
"""Colour map of chamber pressure: (fraction of [low, high], RGB), cyan-blue → violet → red.

It avoids the wrist's own colours: steel grey, the motor's orange and the sensors' blue."""

STEEL = (0.62, 0.64, 0.68)
"""The URDF's ``steel`` material (RGB)."""
CHROME = (0.86, 0.87, 0.90)
"""Cylinder rods (RGB)."""
NEUTRAL_CHAMBER = (0.42, 0.44, 0.48)
"""Chamber colour when no pressure is given (RGB)."""
TOOL_PATH_COLOR = (0.05, 0.55, 0.20)
"""Tool-point path line (RGB)."""
BACKGROUND = ((1.0, 1.0, 1.0), (0.93, 0.94, 0.96))
"""Scene background gradient (top, bottom) (RGB)."""

_ROOT = "wristdyn"
_ROBOT = f"{_ROOT}/robot"
_CAMERA_NODE = "/Cameras/default/rotated/<object>"
_CAMERA_FOV = 75.0  # [deg]: meshcat's default PerspectiveCamera
_CAMERA_DIRECTION = np.array([1.0, 0.6, 0.3])  # from the wrist towards the eye, scene axes (z up)
_ROD_ALONG_Y = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # three.js cylinder y → barrel x
_MIN_LENGTH = 1e-4  # [m]: shortest drawn chamber (a zero scale cannot be decomposed)
_TRIAD_AXES = (  # tool-frame axes: name, colour, rotation of three.js's cylinder (along y) onto the axis
    ("x", (0.9, 0.1, 0.1), np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])),
    ("y", (0.1, 0.75, 0.1), np.eye(3)),
    ("z", (0.1, 0.2, 0.95), np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])),
)


# --- inputs ----------------------------------------------------------------------
class MotionRecord(Protocol):
    """What the replays read from a simulation result (:class:`~wristdyn.simulation.SimResult` has it).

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


def default_pressure_range() -> tuple[float, float]:
    """Colour-map range [Pa]: the default circuit's tank and pump-compensator pressures (absolute)."""
    from .hydraulics import default_hydraulics

    supply = default_hydraulics().supply
    return float(supply.tank_pressure), float(supply.compensator_pressure)


def _check_range(pressure_range: tuple[float, float] | None) -> tuple[float, float]:
    if pressure_range is None:
        return default_pressure_range()
    try:
        low, high = (float(v) for v in pressure_range)
    except (TypeError, ValueError):
        raise ParameterError("pressure_range", pressure_range, "a pair (low, high) [Pa]") from None
    if not (math.isfinite(low) and math.isfinite(high) and high > low):
        raise ParameterError("pressure_range", pressure_range, "finite (low, high) with high > low [Pa]")
    return low, high


def pressure_color(pressure: float, low: float, high: float) -> tuple[float, float, float]:
    """Colour of a chamber pressure on :data:`PRESSURE_COLOR_STOPS`.

    Args:
        pressure: Absolute pressure [Pa]; values outside [low, high] get the end colours.
        low: Pressure of the first colour (blue) [Pa], e.g. the tank pressure.
        high: Pressure of the last colour (red) [Pa], e.g. the supply pressure; > low.

    Returns:
        (r, g, b), each in [0, 1].

    Raises:
        ParameterError: If the range is empty or a value is not finite.
    """
    if not (math.isfinite(pressure) and math.isfinite(low) and math.isfinite(high) and high > low):
        raise ParameterError("pressure_color", (pressure, low, high), "finite values with high > low [Pa]")
    f = min(1.0, max(0.0, (pressure - low) / (high - low)))
    for (f0, c0), (f1, c1) in itertools.pairwise(PRESSURE_COLOR_STOPS):
        if f <= f1:
            w = (f - f0) / (f1 - f0)
            return (c0[0] + w * (c1[0] - c0[0]), c0[1] + w * (c1[1] - c0[1]), c0[2] + w * (c1[2] - c0[2]))
    return PRESSURE_COLOR_STOPS[-1][1]


# --- cylinder geometry -------------------------------------------------------------
@dataclass(frozen=True)
class CylinderDrawing:
    """Dimensions of one drawn cylinder, along its axis from the base pivot [m].

    The barrel is ``cap + dead + S + piston + dead + head`` long; at stroke x the
    piston spans [cap + dead + x, cap + dead + x + piston], chamber A
    [cap, cap + dead + x] and chamber B [piston end, barrel_length − head]. The rod
    runs from the piston's middle to the rod pivot at l + x.

    Attributes:
        name: ``"pitch"`` or ``"swing"``.
        base_pivot: Frame of the barrel's pivot (``O1``, ``O5``).
        rod_pivot: Frame of the rod-end pivot (``O3``, ``O6``).
        joint: Joint driven by the cylinder; its axis is the linkage plane's normal.
        closed_length: l, pivot-to-pivot length at x = 0 [m].
        stroke_max: S [m].
        barrel_radius: [m].
        rod_radius: [m].
        cap: Barrel bottom (base-pivot end) [m].
        dead: Dead length of each chamber at its end of stroke [m].
        piston: Piston thickness [m].
        head: Barrel head (rod gland) [m].
    """

    name: str
    base_pivot: str
    rod_pivot: str
    joint: str
    closed_length: float
    stroke_max: float
    barrel_radius: float
    rod_radius: float
    cap: float
    dead: float
    piston: float
    head: float

    @property
    def barrel_length(self) -> float:
        """Length of the barrel [m]."""
        return self.cap + 2.0 * self.dead + self.stroke_max + self.piston + self.head

    @property
    def rod_length(self) -> float:
        """Length of the rod, piston middle to rod pivot [m]."""
        return self.closed_length - self.cap - self.dead - 0.5 * self.piston

    def parts(self, stroke: float, length: float) -> dict[str, tuple[float, float, float]]:
        """Drawn parts at a stroke: name → (start [m], end [m], radius [m]) along the axis.

        Args:
            stroke: Stroke x [m] (clipped into [0, S] for the chambers and piston).
            length: Actual pivot-to-pivot length [m] (where the rod ends).
        """
        x = min(self.stroke_max, max(0.0, stroke))
        p0 = self.cap + self.dead + x
        p1 = p0 + self.piston
        r, rr = self.barrel_radius, self.rod_radius
        b_end = self.barrel_length - self.head
        return {
            "cap": (0.0, self.cap, r),
            "chamber_a": (self.cap, max(p0, self.cap + _MIN_LENGTH), r),
            "piston": (p0, p1, 1.04 * r),
            "chamber_b": (min(p1, b_end - _MIN_LENGTH), b_end, r),
            "head": (b_end, self.barrel_length, r),
            "rod": (length - self.rod_length, length, rr),
        }


CYLINDER_PARTS: dict[str, tuple[tuple[float, float, float], bool]] = {
    "cap": (STEEL, False),
    "chamber_a": (NEUTRAL_CHAMBER, True),
    "piston": (STEEL, False),
    "chamber_b": (NEUTRAL_CHAMBER, True),
    "head": (STEEL, False),
    "rod": (CHROME, False),
}
"""Part → (default colour, variable length) of each drawn cylinder."""


def cylinder_drawings(wrist: Wrist) -> dict[str, CylinderDrawing]:
    """How the wrist's pitch and swing cylinders are drawn.

    Radii come from the URDF's ``<wristdyn><cylinder barrel_radius rod_radius>``
    (0.03 m and 0.011 m if the URDF has none); the barrel's end parts take fixed
    fractions of the free length l − S so that the rod always leaves the barrel.

    Args:
        wrist: The wrist.

    Returns:
        ``{"pitch": ..., "swing": ...}``.

    Raises:
        GeometryError: If a linkage has l <= S (the barrel cannot hold the stroke).
    """
    out: dict[str, CylinderDrawing] = {}
    for name in ("pitch", "swing"):
        linkage = getattr(wrist.linkage, name)
        cyl = wrist.cylinders.get(name)
        base, rod = (cyl.base_pivot, cyl.rod_pivot) if cyl is not None else CYLINDER_PIVOTS[name]
        barrel_r = cyl.barrel_radius if cyl is not None and math.isfinite(cyl.barrel_radius) else 0.03
        rod_r = cyl.rod_radius if cyl is not None and math.isfinite(cyl.rod_radius) else 0.011
        l, s_max = float(linkage.l), float(linkage.stroke_max)
        free = l - s_max
        if free <= 0.0:
            raise GeometryError(f"{name} cylinder: closed length l = {l} m <= stroke {s_max} m, cannot be drawn")
        out[name] = CylinderDrawing(
            name=name,
            base_pivot=base,
            rod_pivot=rod,
            joint=name,
            closed_length=l,
            stroke_max=s_max,
            barrel_radius=barrel_r,
            rod_radius=min(rod_r, 0.9 * barrel_r),
            cap=0.2 * free,
            dead=0.04 * free,
            piston=0.1 * free,
            head=0.2 * free,
        )
    return out


@dataclass(frozen=True)
class CylinderPlacement:
    """Where one cylinder is drawn at a pose.

    Attributes:
        name: ``"pitch"`` or ``"swing"``.
        stroke: x = |rod pivot − base pivot| − l [m] (not clipped).
        barrel: Barrel frame in Σ0 (4, 4): origin at the base pivot, x along the
            cylinder towards the rod pivot, z the linkage plane's normal (the driven
            joint's axis).
        parts: Part name → its pose in the barrel frame (4, 4) as drawn: a three.js
            cylinder (axis y, centred) of unit height for the chambers, true height
            for the others; ``lengths[name]`` scales y.
        lengths: Part name → length along the axis [m].
        rod_end: Far end of the drawn rod in Σ0 (3,) [m]: the rod pivot.
    """

    name: str
    stroke: float
    barrel: np.ndarray
    parts: dict[str, np.ndarray]
    lengths: dict[str, float]
    rod_end: np.ndarray

    def part_in_base(self, part: str) -> np.ndarray:
        """A part's pose in Σ0 (4, 4), y scaled to its drawn length if the geometry has unit height."""
        t = self.barrel @ self.parts[part]
        if CYLINDER_PARTS[part][1]:
            t = t @ np.diag([1.0, self.lengths[part], 1.0, 1.0])
        return t


def _part_pose(start: float, end: float) -> np.ndarray:
    """Rigid pose (4, 4) in the barrel frame of a y-axis cylinder centred between start and end on x."""
    t = np.eye(4)
    t[:3, :3] = _ROD_ALONG_Y
    t[0, 3] = 0.5 * (start + end)
    return t


class _Kinematics:
    """Frame, joint-axis and geometry placements of the wrist on private Pinocchio data."""

    def __init__(self, wrist: Wrist, visual_model: Any = None) -> None:
        self.wrist = wrist
        self.model = wrist.model
        self.data = wrist.model.createData()
        self.visual_model = visual_model
        self.visual_data: Any = visual_model.createData() if visual_model is not None else None
        self.drawings = cylinder_drawings(wrist)
        self._frame_ids = {n: self.model.getFrameId(n) for n in ("tool",)}
        for d in self.drawings.values():
            for n in (d.base_pivot, d.rod_pivot):
                if not self.model.existFrame(n):
                    raise GeometryError(f"{d.name} cylinder: the model has no pivot frame {n!r}")
                self._frame_ids[n] = self.model.getFrameId(n)
        self._axis_columns = {
            d.name: self.model.joints[self.model.getJointId(d.joint)].idx_v for d in self.drawings.values()
        }

    def update(self, q: ArrayLike) -> None:
        """Kinematics at joint angles q (α, β, γ) [rad]."""
        qp = self.wrist.pinocchio_configuration(q)
        self._jac = pin.computeJointJacobians(self.model, self.data, qp)
        pin.updateFramePlacements(self.model, self.data)
        if self.visual_model is not None:
            pin.updateGeometryPlacements(self.model, self.data, self.visual_model, self.visual_data)

    def frame(self, name: str) -> np.ndarray:
        """Homogeneous transform of a frame in Σ0 (4, 4) at the last update."""
        return np.asarray(self.data.oMf[self._frame_ids[name]].homogeneous).copy()

    def cylinders(self) -> dict[str, CylinderPlacement]:
        """Cylinder placements at the last update."""
        out: dict[str, CylinderPlacement] = {}
        for name, d in self.drawings.items():
            a = np.asarray(self.data.oMf[self._frame_ids[d.base_pivot]].translation)
            b = np.asarray(self.data.oMf[self._frame_ids[d.rod_pivot]].translation)
            axis = b - a
            length = float(np.linalg.norm(axis))
            if length <= 0.0:
                raise GeometryError(f"{name} cylinder: its pivots coincide")
            u = axis / length
            n = np.asarray(self._jac[3:, self._axis_columns[name]], dtype=float)
            n = n - float(n @ u) * u
            n_norm = float(np.linalg.norm(n))
            if n_norm < 1e-9:
                raise GeometryError(f"{name} cylinder: its axis is parallel to the {d.joint} joint's axis")
            z = n / n_norm
            barrel = np.eye(4)
            barrel[:3, 0] = u
            barrel[:3, 1] = np.cross(z, u)
            barrel[:3, 2] = z
            barrel[:3, 3] = a
            stroke = length - d.closed_length
            parts, lengths = {}, {}
            for part, (start, end, _) in d.parts(stroke, length).items():
                parts[part] = _part_pose(start, end)
                lengths[part] = end - start
            rod_end = barrel @ parts["rod"] @ np.array([0.0, 0.5 * lengths["rod"], 0.0, 1.0])
            out[name] = CylinderPlacement(name, stroke, barrel, parts, lengths, rod_end[:3])
        return out


def cylinder_placements(wrist: Wrist, q: ArrayLike) -> dict[str, CylinderPlacement]:
    """Where the pitch and swing cylinders are drawn at joint angles q.

    Each barrel is placed from the wrist's pivot frames: origin at the base pivot
    (O1, O5), x towards the rod pivot (O3, O6); the rod ends at the rod pivot.

    Args:
        wrist: The wrist.
        q: Joint angles (α, β, γ) [rad].

    Returns:
        ``{"pitch": CylinderPlacement, "swing": CylinderPlacement}``.
    """
    kin = _Kinematics(wrist)
    kin.update(q)
    return kin.cylinders()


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
        import meshcat
        import meshcat.geometry
    except ImportError as exc:  # pragma: no cover - exercised only without meshcat
        raise ImportError(f"wristdyn.visualization needs meshcat: {MESHCAT_INSTALL_HINT}") from exc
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
            raise ParameterError("wrist.urdf_path", None, "the URDF file of the wrist (build it with wristdyn.load())")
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


# --- recording meshcat commands (no server) -------------------------------------------
class _RecordingWindow:
    """Stand-in for ``meshcat.visualizer.ViewerWindow`` that keeps the lowered commands."""

    def __init__(self) -> None:
        self.commands: list[dict[str, Any]] = []
        self.web_url = ""
        self.server_proc = None

    def send(self, command: Any) -> None:
        """Keep one command (lowered now, so later changes to its inputs do not leak in)."""
        self.commands.append(command.lower())

    def get_image(self) -> None:  # pragma: no cover - pinocchio only checks it exists
        """Not available offline."""
        raise ViewerError("a recorded scene has no browser to capture an image from")


# --- the live viewer ----------------------------------------------------------------
DEFAULT_HOST = "127.0.0.1"
"""Address the live viewer's web page listens on unless told otherwise (this machine only)."""

SERVER_START_TIMEOUT = 60.0
"""How long a new meshcat server may take to announce its URLs [s]."""

_RUNNING_SERVERS: set[subprocess.Popen[bytes]] = set()


def _start_server(host: str) -> tuple[subprocess.Popen[bytes], str]:
    """Start a meshcat server whose page listens on host (:mod:`wristdyn._viewer_server`).

    Returns:
        (the server process, the ZMQ address to connect to).

    Raises:
        ViewerError: If it exits or stays silent before announcing its URLs.
    """
    import selectors

    args = [sys.executable, "-u", "-m", "wristdyn._viewer_server", "--host", host, "--parent", str(os.getpid())]
    env = dict(os.environ)
    package_root = str(Path(__file__).resolve().parent.parent)
    import site

    installed_in = {str(Path(p).resolve()) for p in [*site.getsitepackages(), site.getusersitepackages()]}
    if package_root not in installed_in:  # a checkout or a sys.path entry: let the server import wristdyn too
        env["PYTHONPATH"] = os.pathsep.join(p for p in (package_root, env.get("PYTHONPATH", "")) if p)
    proc = subprocess.Popen(
        args, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env, start_new_session=True
    )
    _RUNNING_SERVERS.add(proc)
    try:
        assert proc.stdout is not None
        lines: dict[str, str] = {}
        deadline = _time.monotonic() + SERVER_START_TIMEOUT
        with selectors.DefaultSelector() as sel:
            sel.register(proc.stdout, selectors.EVENT_READ)
            while "web_url" not in lines:
                if not sel.select(timeout=max(0.0, deadline - _time.monotonic())):
                    raise ViewerError(f"the meshcat server did not start within {SERVER_START_TIMEOUT:g} s")
                line = proc.stdout.readline().decode("utf-8", "replace").strip()
                if not line and proc.poll() is not None:
                    err = proc.stderr.read().decode("utf-8", "replace") if proc.stderr else ""
                    raise ViewerError(
                        f"the meshcat server exited with code {proc.returncode} on {host!r}: {err.strip()[-800:]}"
                    )
                key, sep, value = line.partition("=")
                if sep:
                    lines[key] = value
        for stream in (proc.stdout, proc.stderr):
            if stream is not None:
                stream.close()
        return proc, lines["zmq_url"]
    except BaseException:
        _stop_server(proc)
        raise


def _stop_server(proc: subprocess.Popen[bytes]) -> None:
    """Terminate a server's process group (kill it if it lingers), reap it and close its pipes."""
    import signal

    def signal_group(sig: int) -> None:
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(proc.pid, sig)

    if proc.poll() is None:
        signal_group(signal.SIGTERM)
        try:
            proc.wait(timeout=5.0)
        except subprocess.TimeoutExpired:
            signal_group(signal.SIGKILL)
            proc.wait(timeout=5.0)
    signal_group(signal.SIGKILL)  # anything the server left in its group
    for stream in (proc.stdout, proc.stderr):
        if stream is not None:
            with contextlib.suppress(Exception):
                stream.close()
    _RUNNING_SERVERS.discard(proc)


@atexit.register
def _stop_running_servers() -> None:
    for proc in list(_RUNNING_SERVERS):
        with contextlib.suppress(Exception):
            _stop_server(proc)


def _probe_zmq(zmq_url: str, timeout: float = 5.0) -> None:
    """Check that a meshcat server answers at zmq_url (meshcat itself would block forever)."""
    import zmq

    ctx: Any = zmq.Context.instance()
    sock = ctx.socket(zmq.REQ)
    sock.setsockopt(zmq.LINGER, 0)
    sock.setsockopt(zmq.RCVTIMEO, int(timeout * 1000))
    try:
        sock.connect(zmq_url)
        sock.send(b"url")
        sock.recv()
    except zmq.error.ZMQError as exc:
        raise ViewerError(f"no meshcat server answers at {zmq_url!r} within {timeout} s ({exc})") from exc
    finally:
        sock.close(linger=0)


def workspace_sweep(
    wrist: Wrist, duration: float, *, fps: float = 30.0, margin: float = 0.05
) -> tuple[np.ndarray, np.ndarray]:
    """A scripted sweep through the workspace: a 1:2 Lissajous figure of (α, β), one roll turn.

    α(t) = α_c + A_α·sin(2π·t/T), β(t) = β_c + A_β·sin(4π·t/T), γ(t) = 2π·t/T, with
    the centres and amplitudes inside the joint limits by ``margin`` [rad]; the sweep
    starts and ends at the centre pose.

    Args:
        wrist: The wrist (its joint limits).
        duration: T [s], > 0.
        fps: Samples per second [Hz], > 0.
        margin: Distance kept from the pitch and swing limits [rad], >= 0.

    Returns:
        (t (N,) [s], q (N, 3) [rad]).

    Raises:
        ParameterError: On a non-positive duration or rate, or a margin that leaves no range.
    """
    if not (math.isfinite(duration) and duration > 0.0):
        raise ParameterError("duration", duration, "finite and > 0 [s]")
    if not (math.isfinite(fps) and fps > 0.0):
        raise ParameterError("fps", fps, "finite and > 0 [Hz]")
    lo, hi = wrist.lower_limits[:2] + margin, wrist.upper_limits[:2] - margin
    if not (math.isfinite(margin) and margin >= 0.0 and np.all(hi > lo)):
        raise ParameterError("margin", margin, "finite, >= 0 and below half of each joint range [rad]")
    n = max(2, math.ceil(duration * fps) + 1)
    t = np.linspace(0.0, duration, n)
    phase = 2.0 * math.pi * t / duration
    centre, amplitude = 0.5 * (lo + hi), 0.5 * (hi - lo)
    q = np.column_stack(
        [centre[0] + amplitude[0] * np.sin(phase), centre[1] + amplitude[1] * np.sin(2.0 * phase), phase]
    )
    return t, q


_ViewerT = TypeVar("_ViewerT", bound="_LiveViewer")


class _LiveViewer:
    """A meshcat server session shared by the live viewers: connect, draw frames, pace replays, stop.

    Subclasses build their scene (``self._scene``, with ``load(vis)``), then call
    :meth:`_connect`.
    """

    _scene: Any

    def _connect(
        self, meshcat: Any, zmq_url: str | None, open_browser: bool, show_first: Any, host: str = DEFAULT_HOST
    ) -> None:
        """Start (zmq_url None) or reach a meshcat server, load the scene and show the first frame.

        Raises:
            ViewerError: If the server cannot be started or reached.
        """
        self._closed = False
        self._server: subprocess.Popen[bytes] | None = None
        self._last_colors: dict[str, tuple[float, float, float]] = {}
        try:
            if zmq_url is None:
                self._server, zmq_url = _start_server(host)
            else:
                _probe_zmq(zmq_url)
            try:
                with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints the URL itself
                    self._vis = meshcat.Visualizer(zmq_url=zmq_url)
            except Exception as exc:
                raise ViewerError(f"could not start the meshcat viewer: {exc}") from exc
            self._scene.load(self._vis)
            show_first()
            if open_browser:
                self._vis.open()
        except BaseException:
            self.close()
            raise

    # --- properties ----------------------------------------------------------------
    @property
    def url(self) -> str:
        """Address of the viewer's page, as reported by the meshcat server."""
        return str(self._vis.url())

    @property
    def server_process(self) -> subprocess.Popen[bytes] | None:
        """The meshcat server process this viewer started (None if it connected to one)."""
        return self._server

    @property
    def meshcat(self) -> Any:
        """The underlying ``meshcat.Visualizer``."""
        return self._vis

    @property
    def pinocchio(self) -> Any:
        """The underlying ``pinocchio.visualize.MeshcatVisualizer`` (the link visuals)."""
        return self._scene.pinocchio

    @property
    def closed(self) -> bool:
        """Whether :meth:`close` was called."""
        return self._closed

    # --- drawing -------------------------------------------------------------------
    def _check_open(self) -> None:
        if self._closed:
            raise ViewerError("the viewer is closed")

    def _draw(self, frame: _Frame) -> None:
        """Send a frame's poses, and the colours that changed by more than half a level of 255."""
        for path, pose in frame.poses.items():
            self._vis[path].set_transform(pose.matrix())
        for path, rgb in frame.colors.items():
            last = self._last_colors.get(path)
            if last is None or max(abs(a - b) for a, b in zip(last, rgb, strict=True)) > 0.5 / 255.0:
                self._vis[path].set_property("color", [*rgb, 1.0])
                self._last_colors[path] = rgb

    @staticmethod
    def _check_rates(speed: float, fps: float) -> None:
        """Refuse a playback speed or frame rate that is not finite and positive (ParameterError)."""
        if not (math.isfinite(speed) and speed > 0.0):
            raise ParameterError("speed", speed, "finite and > 0")
        if not (math.isfinite(fps) and fps > 0.0):
            raise ParameterError("fps", fps, "finite and > 0 [Hz]")

    @staticmethod
    def _pace(t0: float, t1: float, speed: float, fps: float, show: Any) -> None:
        """Call show(t) for t from t0 to t1 [s] at fps frames per wall second, time scaled by speed."""
        duration = t1 - t0
        start = _time.perf_counter()
        while True:
            elapsed = (_time.perf_counter() - start) * speed
            show(min(t0 + elapsed, t1))
            if elapsed >= duration:
                break
            next_wall = start + (math.floor(elapsed / speed * fps) + 1) / fps
            _time.sleep(max(0.0, next_wall - _time.perf_counter()))

    # --- lifetime ------------------------------------------------------------------
    def close(self) -> None:
        """Stop the meshcat server this viewer started and release its socket (idempotent).

        The server runs in its own session (an interrupt of a notebook cell must not
        end it): this terminates its process group (then kills it if it lingers) and
        reaps it. A server reached through ``zmq_url`` is left running. A server whose
        viewer's process ends without closing it (a signal, ``os._exit``) stops by
        itself within a second (:mod:`wristdyn._viewer_server`).
        """
        if getattr(self, "_closed", True):
            return
        self._closed = True
        window = getattr(getattr(self, "_vis", None), "window", None)
        sock = getattr(window, "zmq_socket", None)
        if sock is not None:
            with contextlib.suppress(Exception):
                sock.close(linger=0)
        if self._server is not None:
            _stop_server(self._server)

    def __enter__(self: _ViewerT) -> _ViewerT:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()

    def __del__(self) -> None:
        with contextlib.suppress(Exception):
            self.close()


class WristViewer(_LiveViewer):
    """A live meshcat viewer of the wrist, its cylinders (coloured by pressure) and its tool.

    Example:
        >>> with WristViewer(open_browser=True) as viewer:  # doctest: +SKIP
        ...     print(viewer.url)
        ...     viewer.display([0.2, -0.1, 0.5], {"pitch_a": 9e6, "pitch_b": 2e6})
        ...     viewer.play(wristdyn.simulate(wrist, reference, 2.0))

    Attributes:
        wrist: The wrist shown.
        pressure_range: Colour-map range (low → blue, high → red) [Pa].
    """

    def __init__(
        self,
        wrist: Wrist | None = None,
        *,
        zmq_url: str | None = None,
        open_browser: bool = False,
        pressure_range: tuple[float, float] | None = None,
        show_grid: bool = False,
        tool_triad: float = 0.1,
        host: str = DEFAULT_HOST,
    ) -> None:
        """Start (or connect to) a meshcat server and draw the wrist at q = 0.

        Args:
            wrist: The wrist (default :func:`wristdyn.load`).
            zmq_url: ZMQ address of a running ``meshcat-server`` (e.g.
                ``"tcp://127.0.0.1:6000"``); None starts a new server process, which
                :meth:`close` stops. The page's address is always the one the server
                reports (:attr:`url`): a server left running elsewhere makes a new one
                take the next free port.
            open_browser: Open the page in the system's web browser.
            pressure_range: Colour-map range [Pa] (default: tank → pump compensator of
                :func:`~wristdyn.hydraulics.default_hydraulics`).
            show_grid: Show meshcat's ground grid (hidden by default: it would cut the wrist).
            tool_triad: Length of the tool frame's axes [m] (0: none).
            host: Address a new server's web page listens on: 127.0.0.1 (default)
                serves this machine only, ``0.0.0.0`` every interface.

        Raises:
            ImportError: If meshcat or pinocchio.visualize is missing (with an install hint).
            ViewerError: If the server cannot be started or reached.
        """
        meshcat = _require_meshcat()
        _require_pinocchio_meshcat()
        if wrist is None:
            from .model import load

            wrist = load()
        self.wrist = wrist
        self._scene = _Scene(wrist, pressure_range=pressure_range, show_grid=show_grid, tool_triad=tool_triad)
        self.pressure_range = self._scene.pressure_range
        self._connect(meshcat, zmq_url, open_browser, lambda: self.display(np.zeros(3)), host)

    # --- drawing -------------------------------------------------------------------
    def display(self, q: ArrayLike, pressures: Mapping[str, float] | None = None) -> None:
        """Show the wrist at joint angles q with chamber pressures.

        Args:
            q: Joint angles (α, β, γ) [rad].
            pressures: Absolute chamber pressures [Pa] by :data:`CHAMBER_KEYS` name
                (``pitch_a`` …); missing chambers get a neutral grey.

        Raises:
            InputShapeError, NonFiniteError: On a bad q or a non-finite pressure.
            ViewerError: If the viewer is closed.
        """
        self._check_open()
        self._draw(self._scene.frame(q, pressures))

    def set_tool_path(self, points: np.ndarray | None) -> None:
        """Draw a tool-point path (N, 3) in Σ0 [m] as a line; None removes it."""
        self._check_open()
        self._scene.set_tool_path(self._vis, None if points is None else np.asarray(points, dtype=float))

    def play(self, result: MotionRecord, speed: float = 1.0, *, fps: float = 30.0, show_tool_path: bool = True) -> None:
        """Replay a simulation in the live viewer, in real time scaled by speed.

        Args:
            result: A :class:`~wristdyn.simulation.SimResult` (or any :class:`MotionRecord`).
            speed: Playback rate [-]: 1 real time, 0.1 ten times slower.
            fps: Frames sent per second of wall time [Hz].
            show_tool_path: Draw the whole run's tool-point path first.

        Raises:
            ParameterError: On a bad record, speed or rate.
        """
        self._check_open()
        self._check_rates(speed, fps)
        t, q, pressures = _record_arrays(result)
        if show_tool_path:
            self.set_tool_path(self._scene.tool_positions(q[:: max(1, len(q) // 2000)]))
        self._pace(float(t[0]), float(t[-1]), speed, fps, lambda tk: self.display(*_sample(t, q, pressures, tk)))

    def sweep(
        self, duration: float = 6.0, *, fps: float = 30.0, margin: float = 0.05, realtime: bool = True
    ) -> np.ndarray:
        """Sweep the wrist through its workspace (:func:`workspace_sweep`), showing the tool path.

        Args:
            duration: Length of the sweep [s].
            fps: Frames per second [Hz].
            margin: Distance kept from the pitch and swing limits [rad].
            realtime: Pace the frames at fps (False: send them as fast as possible).

        Returns:
            The joint angles shown (N, 3) [rad].
        """
        self._check_open()
        t, q = workspace_sweep(self.wrist, duration, fps=fps, margin=margin)
        self.set_tool_path(self._scene.tool_positions(q))
        start = _time.perf_counter()
        for tk, qk in zip(t, q, strict=True):
            if realtime:
                _time.sleep(max(0.0, start + float(tk) - _time.perf_counter()))
            self.display(qk)
        return q


# --- records ------------------------------------------------------------------------------
def _record_arrays(result: MotionRecord) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
    """Validated (t, q, chamber pressures) of a record."""
    try:
        t = np.asarray(result.t, dtype=float)
        q = np.asarray(result.q, dtype=float)
        raw = result.pressures
    except AttributeError as exc:
        raise ParameterError(
            "result", type(result).__name__, "an object with t, q and pressures (a SimResult)"
        ) from exc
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
    qk = np.array([np.interp(tk, t, q[:, j]) for j in range(3)])
    return qk, {k: float(np.interp(tk, t, v)) for k, v in pressures.items()}


# --- offline HTML -----------------------------------------------------------------------
_XHTML_CALL = 'document.createElementNS("http://www.w3.org/1999/xhtml",'
_URL_PATTERN = re.compile(r"https?://", re.IGNORECASE)


def _viewer_javascript() -> str:
    """The bundled meshcat viewer (main.min.js), made free of URLs and safe to inline."""
    meshcat = _require_meshcat()
    path = Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js"
    if not path.is_file():
        raise ViewerError(f"meshcat's viewer bundle is missing: {path}")
    js = path.read_text(encoding="utf-8")
    # The only URL in meshcat 0.3.2's bundle: three.js creates canvases and images in
    # the XHTML namespace. In an HTML document createElement(tag) is the same call.
    js = js.replace(_XHTML_CALL, "document.createElement(")
    return js.replace("</script", "<\\/script")


def _pack(command: Mapping[str, Any]) -> str:
    import umsgpack

    return base64.b64encode(umsgpack.packb(command)).decode("ascii")


def _legend_html(low: float, high: float) -> str:
    stops = ", ".join(
        f"rgb({round(255 * c[0])},{round(255 * c[1])},{round(255 * c[2])}) {round(100 * f)}%"
        for f, c in PRESSURE_COLOR_STOPS
    )
    return (
        '<div id="wristdyn-legend"><div>chamber pressure [MPa, abs]</div>'
        f'<div class="bar" style="background: linear-gradient(to right, {stops});"></div>'
        f'<div class="ends"><span>{low / 1e6:.2f}</span><span>{high / 1e6:.2f}</span></div>'
        '<div id="wristdyn-time">t = 0.000 s</div></div>'
    )


_CSP = (
    "default-src 'none'; script-src 'unsafe-inline' 'unsafe-eval'; style-src 'unsafe-inline'; "
    "img-src data: blob:; worker-src blob:; connect-src 'none'"
)

_PAGE = """<!DOCTYPE html>
<html>
<head>
<meta charset="utf-8">
<meta http-equiv="Content-Security-Policy" content="{csp}">
<title>{title}</title>
<style>
body {{ margin: 0; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
#wristdyn-legend {{ position: absolute; left: 10px; top: 10px; padding: 6px 8px; border-radius: 4px;
  font: 12px sans-serif; color: #222; background: rgba(255, 255, 255, 0.85); }}
#wristdyn-legend .bar {{ width: 180px; height: 10px; margin: 4px 0 2px 0; }}
#wristdyn-legend .ends {{ display: flex; justify-content: space-between; }}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
{legend}
<script>
{viewer_js}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
(function () {{
  // wristdyn: scene commands (set_object, set_property, set_transform) first, the
  // animation last, decoded synchronously in this order.
  var commands = [
{commands}
  ];
  for (var i = 0; i < commands.length; i++) {{
    var text = atob(commands[i]);
    var bytes = new Uint8Array(text.length);
    for (var j = 0; j < text.length; j++) bytes[j] = text.charCodeAt(j);
    viewer.handle_command_bytearray(bytes);
  }}
  var t0 = {t0!r}, speed = {speed!r};
  var label = document.getElementById("wristdyn-time");
  if (label) {{
    (function tick() {{
      label.textContent = "t = " + (t0 + speed * viewer.animator.time).toFixed(3) + " s";
      requestAnimationFrame(tick);
    }})();
  }}
}})();
</script>
</body>
</html>
"""


def export_html(
    result: MotionRecord,
    path: str | os.PathLike[str],
    wrist: Wrist | None = None,
    fps: float = 30.0,
    *,
    speed: float = 1.0,
    loop: bool = True,
    pressure_range: tuple[float, float] | None = None,
    show_tool_path: bool = True,
    legend: bool = True,
    title: str = "wristdyn replay",
) -> Path:
    """Write one self-contained HTML file that replays a simulation, with no server and no network.

    The page holds meshcat's viewer inline and an animation of the wrist's links, the
    cylinders (extending, chambers coloured by pressure) and the tool frame, sampled
    at ``fps`` frames per second of animation; the animation time is
    (t − t[0]) / speed. meshcat's controls (top right, "Animations") pause, scrub and
    replay it.

    Args:
        result: A :class:`~wristdyn.simulation.SimResult` (or any :class:`MotionRecord`).
        path: Output file (``.html``); its folder must exist.
        wrist: The wrist simulated (default :func:`wristdyn.load`).
        fps: Animation frames per second [Hz], > 0.
        speed: Playback rate [-]: 1 real time, 0.1 ten times slower.
        loop: Repeat the animation forever (False: play once and go back to the start).
        pressure_range: Colour-map range [Pa] (default :func:`default_pressure_range`).
        show_tool_path: Draw the run's tool-point path.
        legend: Show the colour legend and the simulation time.
        title: The page's title.

    Returns:
        The path written.

    Raises:
        ParameterError: On a bad record, rate or speed.
        ImportError: If meshcat or pinocchio.visualize is missing.
    """
    meshcat = _require_meshcat()

    if not (math.isfinite(fps) and fps > 0.0):
        raise ParameterError("fps", fps, "finite and > 0 [Hz]")
    if not (math.isfinite(speed) and speed > 0.0):
        raise ParameterError("speed", speed, "finite and > 0")
    t, q, pressures = _record_arrays(result)
    if wrist is None:
        from .model import load

        wrist = load()
    scene = _Scene(wrist, pressure_range=pressure_range)
    window = _RecordingWindow()
    vis = meshcat.Visualizer(window=window)
    scene.load(vis)
    if show_tool_path:
        scene.set_tool_path(vis, scene.tool_positions(q[:: max(1, len(q) // 2000)]))

    # Animation frames: uniform in animation time, plus the record's last instant.
    span = float(t[-1] - t[0]) / speed  # [s] of animation
    frames = list(np.arange(0.0, span * fps + 1e-9, 1.0))
    if span * fps - frames[-1] > 1e-6:
        frames.append(span * fps)
    states = []
    for frame_number in frames:
        qk, pk = _sample(t, q, pressures, float(t[0]) + frame_number / fps * speed)
        states.append(scene.frame(qk, pk))
    return _write_animation_page(
        vis,
        window,
        states,
        frames,
        fps=fps,
        loop=loop,
        pressure_range=scene.pressure_range,
        title=title,
        legend=legend,
        t0=float(t[0]),
        speed=speed,
        path=path,
    )


def _write_animation_page(
    vis: Any,
    window: Any,
    states: Sequence[Any],
    frames: Sequence[float],
    *,
    fps: float,
    loop: bool,
    pressure_range: tuple[float, float],
    title: str,
    legend: bool,
    t0: float,
    speed: float,
    path: str | os.PathLike[str],
) -> Path:
    """Record the initial scene and one animation track per moving or recoloured node; write the page.

    The commands are written objects first and the animation last (meshcat 0.3.2's
    ``static_html`` does the opposite, so its colour tracks bind to nothing).
    """
    import meshcat.animation

    for node, pose in states[0].poses.items():  # the scene as it is before the animation starts
        vis[node].set_transform(pose.matrix())
    for node, rgb in states[0].colors.items():
        vis[node].set_property("color", [*rgb, 1.0])
    # Tracks only for what moves (the base's visuals, for one, never do).
    moving = [n for n in states[0].poses if any(not _same_pose(st.poses[n], states[0].poses[n]) for st in states)]
    recoloured = [n for n in states[0].colors if any(st.colors[n] != states[0].colors[n] for st in states)]
    animation = meshcat.animation.Animation(default_framerate=fps)
    for frame_number, state in zip(frames, states, strict=True):
        with animation.at_frame(vis, float(frame_number)) as af:
            for node in moving:
                pose = state.poses[node]
                af[node].set_transform(pose.transform)
                if pose.scale is not None:
                    af[node].set_property("scale", "vector3", [float(v) for v in pose.scale])
            for node in recoloured:
                color = [float(c) for c in state.colors[node]]
                af[f"{node}/<object>"].set_property("material.color", "color", color)
    vis.set_animation(animation, play=True, repetitions=math.inf if loop else 1)

    commands = [c for c in window.commands if c["type"] != "set_animation"]
    commands += [c for c in window.commands if c["type"] == "set_animation"]
    low, high = pressure_range
    page = _PAGE.format(
        csp=_CSP,
        title=_html_escape(title),
        legend=_legend_html(low, high) if legend else "",
        viewer_js=_viewer_javascript(),
        commands=",\n".join(f'    "{_pack(c)}"' for c in commands),
        t0=t0,
        speed=float(speed),
    )
    out = Path(path)
    out.write_text(page, encoding="utf-8")
    return out


def _same_pose(a: _Pose, b: _Pose) -> bool:
    if not np.allclose(a.transform, b.transform, rtol=0.0, atol=1e-12):
        return False
    if a.scale is None or b.scale is None:
        return a.scale is None and b.scale is None
    return bool(np.allclose(a.scale, b.scale, rtol=0.0, atol=1e-12))


def _html_escape(text: str) -> str:
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;").replace('"', "&quot;")


# --- headless rendering ---------------------------------------------------------------------
def find_chromium() -> str:
    """Path of a Chromium executable: ``$WRISTDYN_CHROMIUM``, else chromium on the PATH.

    Raises:
        BrowserNotFoundError: If none is found (the message says how to install it).
    """
    configured = os.environ.get("WRISTDYN_CHROMIUM")
    if configured:
        if shutil.which(configured) is None:
            raise BrowserNotFoundError(
                f"WRISTDYN_CHROMIUM={configured!r} is not an executable; {CHROMIUM_INSTALL_HINT}"
            )
        return configured
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        found = shutil.which(name)
        if found:
            return found
    if os.access("/usr/bin/chromium", os.X_OK):
        return "/usr/bin/chromium"
    raise BrowserNotFoundError(f"no Chromium executable found; {CHROMIUM_INSTALL_HINT}")


_SEEK_SCRIPT = """<script>
(function () {{
  // wristdyn.render_png: hold the animation at t = {time!r} s.
  var target = {time!r};
  function hold() {{
    if (typeof viewer === "undefined" || !viewer.animator || viewer.animator.actions.length === 0) return;
    var a = viewer.animator;
    var t = Math.max(0, Math.min(target, a.duration - 1e-6));
    a.pause();
    a.seek(t);
    a.display_progress(t);
  }}
  hold();
  setInterval(hold, 50);
}})();
</script>
"""


def _is_url(target: str) -> bool:
    return bool(re.match(r"^(https?|file)://", target, re.IGNORECASE))


def render_png(
    html_path: str | os.PathLike[str],
    png_path: str | os.PathLike[str],
    *,
    time: float | None = None,
    size: tuple[int, int] = (800, 600),
    budget: float = 4.0,
    timeout: float = 120.0,
    chromium: str | None = None,
) -> Path:
    """Screenshot a page with headless Chromium (software WebGL).

    Args:
        html_path: An HTML file (e.g. from :func:`export_html`), or a URL such as a
            live :attr:`WristViewer.url`.
        png_path: Output PNG.
        time: Animation time to show [s] (for :func:`export_html` pages: (t − t[0]) /
            speed): a script injected into a temporary copy of the page pauses
            meshcat's animator there. None: the page as it is after ``budget``.
        size: Window (and image) size (width, height) [px].
        budget: Virtual time the page gets to load and run before the shot [s].
        timeout: Wall-clock limit for Chromium [s].
        chromium: Chromium executable (default :func:`find_chromium`).

    Returns:
        The PNG's path.

    Raises:
        BrowserNotFoundError: If Chromium is not installed (with the install command).
        RenderError: If Chromium fails or writes no image.
        ParameterError: On a bad size, time or budget, or a time for a URL.
    """
    width, height = (int(v) for v in size)
    if width <= 0 or height <= 0:
        raise ParameterError("size", size, "(width, height) > 0 [px]")
    if time is not None and not (math.isfinite(time) and time >= 0.0):
        raise ParameterError("time", time, "finite and >= 0 [s]")
    if not (math.isfinite(budget) and budget > 0.0):
        raise ParameterError("budget", budget, "finite and > 0 [s]")
    exe = chromium if chromium is not None else find_chromium()
    out = Path(png_path).resolve()
    target = os.fspath(html_path)
    with tempfile.TemporaryDirectory(prefix="wristdyn-chromium-") as tmp:
        if _is_url(target):
            if time is not None:
                raise ParameterError("time", time, "None for a URL (seeking needs an HTML file)")
            url = target
        else:
            source = Path(target)
            if not source.is_file():
                raise ParameterError("html_path", target, "an existing HTML file or a URL")
            if time is None:
                url = source.resolve().as_uri()
            else:
                text = source.read_text(encoding="utf-8")
                script = _SEEK_SCRIPT.format(time=float(time))
                cut = text.rfind("</body>")
                text = text[:cut] + script + text[cut:] if cut >= 0 else text + script
                copy = Path(tmp) / "page.html"
                copy.write_text(text, encoding="utf-8")
                url = copy.as_uri()
        if out.exists():
            out.unlink()
        args = [
            exe,
            "--headless=new",
            "--no-sandbox",
            "--use-angle=swiftshader",
            "--enable-unsafe-swiftshader",
            "--disable-gpu",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--disable-extensions",
            "--no-first-run",
            "--no-default-browser-check",
            "--hide-scrollbars",
            "--mute-audio",
            f"--user-data-dir={Path(tmp) / 'profile'}",
            f"--screenshot={out}",
            f"--window-size={width},{height}",
            f"--virtual-time-budget={round(1000 * budget)}",
            url,
        ]
        try:
            proc = subprocess.run(args, capture_output=True, timeout=timeout, check=False, stdin=subprocess.DEVNULL)
        except FileNotFoundError as exc:
            raise BrowserNotFoundError(f"cannot run {exe!r}; {CHROMIUM_INSTALL_HINT}") from exc
        except subprocess.TimeoutExpired as exc:
            raise RenderError(f"Chromium did not finish within {timeout} s rendering {url}") from exc
    if proc.returncode != 0 or not out.is_file() or out.stat().st_size == 0:
        tail = proc.stderr.decode("utf-8", "replace").strip().splitlines()[-12:]
        raise RenderError(f"Chromium (exit {proc.returncode}) wrote no screenshot of {url}:\n" + "\n".join(tail))
    return out

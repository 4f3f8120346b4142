"""Pictures of the wrist on its carrier arm: a live meshcat viewer and an offline HTML replay.

The scene is the combined visual model of a :class:`~wristdyn.carrier.MountedWrist`
(the arm's meshes and the wrist's primitive link visuals, from
:func:`pinocchio.appendModel`), plus what :mod:`wristdyn.viz.scene` draws for the
standalone wrist, reused unchanged: the pitch and swing cylinders between their
pivots (:func:`~wristdyn.viz.drawing.cylinder_drawings`, chambers coloured by
pressure with :func:`~wristdyn.viz.drawing.pressure_color`), the tool triad and the
tool-point path. The cylinders are placed in Σ0 by the standalone wrist's kinematics
and carried to the world by the pose of Σ0 at the arm's configuration.

Scene axes are the world's (the arm's root frame, z up, as meshcat's), shifted so
that the motion's bounding box is centred at the origin, where meshcat's camera
looks. The offline page is written by the same writer as
:func:`wristdyn.viz.export_html`'s (objects first, animation last, no URL, no
network); render it with :func:`wristdyn.viz.render_png`.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from ..carrier import MountedWrist
from ..errors import InputShapeError, ModelError, NonFiniteError, ParameterError
from .drawing import _check_range, _Kinematics
from .html import PageOptions, PageSettings, _timeline, _write_page
from .scene import (
    _CAMERA_DIRECTION,
    _CAMERA_FOV,
    _chamber_pressure_rows,
    _check_rates,
    _Frame,
    _interp,
    _load_scene,
    _require_meshcat,
    _require_pinocchio_meshcat,
    _sample,
    _scene_frame,
    _set_tool_path,
    _tool_path_stride,
)
from .server import DEFAULT_HOST
from .viewer import _LiveViewer

if TYPE_CHECKING:
    from typing_extensions import Unpack

__all__ = ["MountedViewer", "export_mounted_html"]

ArrayLike = Sequence[float] | np.ndarray

_ROOT = "wristdyn_mounted"
_ROBOT = f"{_ROOT}/robot"


class _MountedScene:
    """Objects, layout and per-instant poses and colours of a mounted wrist."""

    def __init__(
        self,
        mounted: MountedWrist,
        *,
        pressure_range: tuple[float, float] | None = None,
        show_grid: bool = False,
        tool_triad: float = 0.1,
    ) -> None:
        if mounted.visual_model is None or len(mounted.visual_model.geometryObjects) == 0:
            raise ModelError("mounted.visual_model", None, "visual geometry (mount with geometry=True)")
        if not (math.isfinite(tool_triad) and tool_triad >= 0.0):
            raise ParameterError("tool_triad", tool_triad, "finite and >= 0 [m]")
        self.mounted = mounted
        self.model = mounted.model
        self.data = mounted.model.createData()
        self.visual_model = mounted.visual_model
        self.visual_data = mounted.visual_model.createData()
        self.wrist_kin = _Kinematics(mounted.wrist)
        self.pressure_range = _check_range(pressure_range)
        self.show_grid = show_grid
        self.tool_triad = float(tool_triad)
        self.pinocchio: Any = None
        self._visual_paths = [f"{_ROBOT}/visuals/{g.name}" for g in self.visual_model.geometryObjects]
        self.root_transform = np.eye(4)
        self.radius = 1.0
        self._reach = np.zeros(3)  # world position of Σ0 (where the camera looks across)

    # --- state -------------------------------------------------------------------------
    def _update(self, q_arm: ArrayLike, q_wrist: ArrayLike) -> np.ndarray:
        """Kinematics at a configuration; returns the pose of Σ0 in the world (4, 4)."""
        q = self.mounted.configuration(q_arm, q_wrist)
        pin.forwardKinematics(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        pin.updateGeometryPlacements(self.model, self.data, self.visual_model, self.visual_data)
        self.wrist_kin.update(q_wrist)
        return np.asarray(self.data.oMf[self.mounted.base_frame_id].homogeneous).copy()

    def frame(self, q_arm: ArrayLike, q_wrist: ArrayLike, pressures: Mapping[str, float] | None = None) -> _Frame:
        """Poses (world) and chamber colours at a configuration and chamber pressures [Pa]."""
        world_T_base = self._update(q_arm, q_wrist)
        return _scene_frame(
            _ROOT,
            self._visual_paths,
            self.visual_model,
            self.visual_data,
            self.wrist_kin.cylinders(),
            self.pressure_range,
            pressures,
            np.asarray(self.data.oMf[self.mounted.tool_frame_id].homogeneous).copy(),
            world_T_base,
        )

    def tool_position(self) -> np.ndarray:
        """The tool point P in the world at the last update (3,) [m]."""
        return np.asarray(self.data.oMf[self.mounted.tool_frame_id].translation).copy()

    def points(self) -> list[np.ndarray]:
        """Points that bound the scene at the last update: geometry origins, cylinder ends, P [m]."""
        pts = [np.asarray(self.visual_data.oMg[i].translation).copy() for i in range(len(self._visual_paths))]
        world_T_base = np.asarray(self.data.oMf[self.mounted.base_frame_id].homogeneous)
        for placement in self.wrist_kin.cylinders().values():
            pts.append(world_T_base[:3, :3] @ placement.barrel[:3, 3] + world_T_base[:3, 3])
            pts.append(world_T_base[:3, :3] @ placement.rod_end + world_T_base[:3, 3])
        pts.append(self.tool_position())
        return pts

    def set_layout(self, q_arm: np.ndarray, q_wrist: np.ndarray) -> None:
        """Centre the scene on the bounding box of the configurations given (rows) and size the camera."""
        pts: list[np.ndarray] = []
        for qa, qw in zip(q_arm, q_wrist, strict=True):
            self._update(qa, qw)
            pts += self.points()
        arr = np.array(pts)
        lo, hi = arr.min(axis=0), arr.max(axis=0)
        self.root_transform = np.eye(4)
        self.root_transform[:3, 3] = -0.5 * (lo + hi)
        self.radius = 0.5 * float(np.linalg.norm(hi - lo)) + 0.08
        self._reach = np.asarray(self.data.oMf[self.mounted.base_frame_id].translation).copy()

    def camera_position(self) -> list[float]:
        """Eye position for meshcat's camera node, in three.js axes (x, z, −y of the scene) [m].

        The eye looks at the arm from its side (across the horizontal line from the
        arm's root to the wrist), a little from the front and from above, so that
        neither hides the other.
        """
        reach = self._reach[:2]
        if np.linalg.norm(reach) < 1e-6:
            d = _CAMERA_DIRECTION / np.linalg.norm(_CAMERA_DIRECTION)
        else:
            out = np.array([reach[0], reach[1], 0.0]) / np.linalg.norm(reach)
            side = np.cross(np.array([0.0, 0.0, 1.0]), out)
            d = 0.9 * side + 0.35 * out + np.array([0.0, 0.0, 0.3])
            d /= np.linalg.norm(d)
        eye = self.radius / math.tan(math.radians(0.5 * _CAMERA_FOV)) * 1.15 * d
        return [float(eye[0]), float(eye[2]), float(-eye[1])]

    # --- objects -----------------------------------------------------------------------
    def load(self, vis: Any) -> None:
        """Send every object, the root, the camera and the background to a meshcat visualizer."""
        self.pinocchio = _load_scene(
            vis,
            root=_ROOT,
            model=self.model,
            visual_model=self.visual_model,
            visual_paths=self._visual_paths,
            root_transform=self.root_transform,
            drawings=self.wrist_kin.drawings,
            tool_triad=self.tool_triad,
            show_grid=self.show_grid,
            camera_position=self.camera_position(),
        )

    def set_tool_path(self, vis: Any, points: np.ndarray | None) -> None:
        """Draw the tool-point path (world points (N, 3) [m]) as a line, or remove it (None)."""
        _set_tool_path(vis, _ROOT, points)

    def tool_positions(self, q_arm: np.ndarray, q_wrist: np.ndarray) -> np.ndarray:
        """The tool point in the world (N, 3) [m] along configurations (rows)."""
        out = np.empty((len(q_arm), 3))
        for k, (qa, qw) in enumerate(zip(q_arm, q_wrist, strict=True)):
            self._update(qa, qw)
            out[k] = self.tool_position()
        return out


# --- inputs ---------------------------------------------------------------------------------
def _trajectory(
    mounted: MountedWrist,
    times: ArrayLike,
    q_arm_traj: ArrayLike,
    q_wrist_traj: ArrayLike,
    pressures: Mapping[str, ArrayLike] | None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict[str, np.ndarray]]:
    """Validated (t (N,), q_arm (N, n), q_wrist (N, 3), chamber pressures (N,) by key)."""
    t = np.asarray(times, dtype=float)
    if t.ndim != 1 or len(t) < 1:
        raise InputShapeError("times", t.shape, "(N,) with N >= 1")
    qa = np.asarray(q_arm_traj, dtype=float)
    widths = {mounted.nv_arm, mounted.nq_arm}
    if qa.ndim != 2 or qa.shape[0] != len(t) or qa.shape[1] not in widths:
        shown = " or ".join(f"({len(t)}, {n})" for n in sorted(widths))
        raise InputShapeError("q_arm_traj", qa.shape, shown)
    qw = np.asarray(q_wrist_traj, dtype=float)
    if qw.shape != (len(t), 3):
        raise InputShapeError("q_wrist_traj", qw.shape, f"({len(t)}, 3)")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(qa)) and np.all(np.isfinite(qw))):
        raise NonFiniteError("times/q_arm_traj/q_wrist_traj", "NaN or inf")
    if len(t) > 1 and not np.all(np.diff(t) > 0.0):
        raise ParameterError("times", "not increasing", "strictly increasing sample times [s]")
    return t, qa, qw, _chamber_pressure_rows(pressures, t, "pressures")


# --- offline HTML -----------------------------------------------------------------------------
def export_mounted_html(
    mounted: MountedWrist,
    q_arm_traj: ArrayLike,
    q_wrist_traj: ArrayLike,
    times: ArrayLike,
    path: str | os.PathLike[str],
    *,
    pressures: Mapping[str, ArrayLike] | None = None,
    **page: Unpack[PageSettings],
) -> Path:
    """Write one self-contained HTML file replaying the mounted wrist (no server, no network).

    The page animates the arm's meshes, the wrist's links, its cylinders (extending,
    chambers coloured by pressure if given) and the tool frame, sampled at ``fps``
    frames per second of animation (animation time = (t − t[0]) / speed).

    Args:
        mounted: The mounted wrist (built with its arm's geometry).
        q_arm_traj: Arm configurations (N, nv_arm) angles or (N, nq_arm) [rad].
        q_wrist_traj: Wrist angles (N, 3) [rad].
        times: Sample times (N,) [s], increasing.
        path: Output ``.html`` file; its folder must exist.
        pressures: Optional absolute chamber pressures (N,) [Pa] by key
            (``pitch_a``, ``pitch_b``, ``swing_a``, ``swing_b``); missing: neutral grey.
        **page: The fields of :class:`~wristdyn.viz.html.PageOptions`: ``fps`` [Hz] (30),
            ``speed`` [-] (1: real time), ``loop`` (True), ``pressure_range`` [Pa] (tank →
            pump compensator), ``show_tool_path`` (True), ``legend`` (True), ``title``
            ("wristdyn: wrist on a carrier arm").

    Returns:
        The path written.

    Raises:
        InputShapeError, NonFiniteError, ParameterError: On bad trajectories or rates.
        UnknownNameError: For a keyword that is not a page option.
        ImportError: If meshcat or pinocchio.visualize is missing.
    """
    options = PageOptions.from_settings(page, title="wristdyn: wrist on a carrier arm")
    _require_meshcat()
    t, qa, qw, chamber = _trajectory(mounted, times, q_arm_traj, q_wrist_traj, pressures)
    scene = _MountedScene(mounted, pressure_range=options.pressure_range)
    timeline = _timeline(t, options.fps, options.speed)
    samples = [(_interp(t, qa, tk), *_sample(t, qw, chamber, tk)) for tk in timeline.times]
    scene.set_layout(np.array([s[0] for s in samples]), np.array([s[1] for s in samples]))
    states = [scene.frame(a, w, p) for a, w, p in samples]
    stride = _tool_path_stride(len(t))
    tool_path = scene.tool_positions(qa[::stride], qw[::stride]) if options.show_tool_path else None
    return _write_page(path, scene, states, timeline, tool_path, options)


# --- the live viewer ----------------------------------------------------------------------------
class MountedViewer(_LiveViewer):
    """A live meshcat viewer of the wrist on its carrier arm.

    Example:
        >>> from wristdyn.carrier import mount
        >>> mounted = mount(wristdyn.load(), "ur5")  # doctest: +SKIP
        >>> with MountedViewer(mounted, open_browser=True) as viewer:  # doctest: +SKIP
        ...     viewer.display(mounted.arm.home, [0.2, -0.1, 0.5])

    Attributes:
        mounted: The mounted wrist shown.
        pressure_range: Colour-map range [Pa].
    """

    def __init__(
        self,
        mounted: MountedWrist,
        *,
        zmq_url: str | None = None,
        open_browser: bool = False,
        pressure_range: tuple[float, float] | None = None,
        show_grid: bool = False,
        tool_triad: float = 0.1,
        host: str = DEFAULT_HOST,
    ) -> None:
        """Start (or connect to) a meshcat server and draw the mounted wrist at the arm's home pose.

        Args:
            mounted: The mounted wrist (built with its arm's geometry).
            zmq_url: ZMQ address of a running ``meshcat-server``; None starts a new
                server process, which :meth:`close` stops.
            open_browser: Open the page in the system's web browser.
            pressure_range: Colour-map range [Pa].
            show_grid: Show meshcat's ground grid.
            tool_triad: Length of the tool frame's axes [m] (0: none).
            host: Address a new server's web page listens on (default 127.0.0.1: this machine only).

        Raises:
            ImportError: If meshcat or pinocchio.visualize is missing.
            ViewerError: If the server cannot be started or reached.
        """
        meshcat = _require_meshcat()
        _require_pinocchio_meshcat()
        self.mounted = mounted
        self._scene = _MountedScene(mounted, pressure_range=pressure_range, show_grid=show_grid, tool_triad=tool_triad)
        self.pressure_range = self._scene.pressure_range
        self._scene.set_layout(mounted.arm.home[None, :], np.zeros((1, 3)))
        self._connect(meshcat, zmq_url, open_browser, lambda: self.display(mounted.arm.home, np.zeros(3)), host)

    def display(self, q_arm: ArrayLike, q_wrist: ArrayLike, pressures: Mapping[str, float] | None = None) -> None:
        """Show the arm and wrist at a configuration, chambers coloured by pressure.

        Args:
            q_arm: Arm configuration (nv_arm,) angles or (nq_arm,) [rad].
            q_wrist: Wrist angles (α, β, γ) [rad].
            pressures: Absolute chamber pressures [Pa] by key (``pitch_a`` …).
        """
        self._check_open()
        self._draw(self._scene.frame(q_arm, q_wrist, pressures))

    def play(
        self,
        times: ArrayLike,
        q_arm_traj: ArrayLike,
        q_wrist_traj: ArrayLike,
        *,
        pressures: Mapping[str, ArrayLike] | None = None,
        speed: float = 1.0,
        fps: float = 30.0,
        show_tool_path: bool = True,
    ) -> None:
        """Replay a motion in real time scaled by speed.

        Args:
            times: Sample times (N,) [s].
            q_arm_traj: Arm configurations (N, nv_arm) or (N, nq_arm) [rad].
            q_wrist_traj: Wrist angles (N, 3) [rad].
            pressures: Optional chamber pressures (N,) [Pa] by key.
            speed: Playback rate [-].
            fps: Frames sent per second of wall time [Hz].
            show_tool_path: Draw the tool point's path first.
        """
        _check_rates(speed, fps)
        t, qa, qw, chamber = _trajectory(self.mounted, times, q_arm_traj, q_wrist_traj, pressures)
        if show_tool_path:
            stride = _tool_path_stride(len(t))
            self._scene.set_tool_path(self._vis, self._scene.tool_positions(qa[::stride], qw[::stride]))

        def show(tk: float) -> None:
            self.display(_interp(t, qa, tk), *_sample(t, qw, chamber, tk))

        self._pace(float(t[0]), float(t[-1]), speed, fps, show)

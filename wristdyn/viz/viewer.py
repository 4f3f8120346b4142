"""The live meshcat viewer of the wrist (:class:`WristViewer`) and what every live viewer shares (:class:`_LiveViewer`).

:class:`WristViewer` draws the wrist's links, its hydraulic cylinders between their
pivots (O1–O3 pitch, O5–O6 swing) with their two chambers coloured by pressure, the
tool frame as a triad and the tool-point path as an optional line;
``display(q, pressures)``, ``play(result)`` and ``sweep(duration)`` drive it.
:func:`workspace_sweep` is the scripted motion ``sweep`` (and ``wristdyn view``) shows.
The server each viewer starts or reaches is managed by :mod:`wristdyn.viz.server`.
"""

from __future__ import annotations

import contextlib
import io
import math
import subprocess
import time as _time
from collections.abc import Mapping, Sequence
from types import TracebackType
from typing import Any, TypeVar

import numpy as np

from ..errors import ParameterError, ViewerError
from ..model.wrist import Wrist
from .scene import (
    MotionRecord,
    _check_rates,
    _Frame,
    _record_arrays,
    _require_meshcat,
    _require_pinocchio_meshcat,
    _sample,
    _Scene,
    _tool_path_stride,
)
from .server import DEFAULT_HOST, _probe_zmq, _start_server, _stop_server

__all__ = ["WristViewer", "workspace_sweep"]

ArrayLike = Sequence[float] | np.ndarray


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
        itself within a second (:mod:`wristdyn.viz.bridge`).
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
            from ..model.wrist import load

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
            result: A :class:`~wristdyn.sim.result.SimResult` (or any :class:`MotionRecord`).
            speed: Playback rate [-]: 1 real time, 0.1 ten times slower.
            fps: Frames sent per second of wall time [Hz].
            show_tool_path: Draw the whole run's tool-point path first.

        Raises:
            ParameterError: On a bad record, speed or rate.
        """
        self._check_open()
        _check_rates(speed, fps)
        t, q, pressures = _record_arrays(result)
        if show_tool_path:
            self.set_tool_path(self._scene.tool_positions(q[:: _tool_path_stride(len(q))]))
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

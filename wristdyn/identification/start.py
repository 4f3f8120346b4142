"""A logged run's state at one instant, as simulate() starts from it, and its valve commands replayed after it.

Replaying a log (hydraulic identification, validation of an identified model) starts each run from the
logged state at t0 — angles, rates, chamber and supply pressures, spool positions and velocities — instead
of the model's own static equilibrium: :func:`start_state` gives it, :meth:`StartState.options` turns it into
simulate()'s ``q0``, ``qd0``, ``initial_pressures``, ``initial_spool`` and ``initial_spool_rate``, and
:func:`logged_commands` the logged commands after t0 as simulate()'s ``valve_commands`` (a zero-order hold,
as the commands were applied). A log seldom has the spools: :func:`spool_history` runs the valves' spool
model (:mod:`wristdyn.hydraulics.laws`) on the logged commands instead.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import OutOfRangeError, ParameterError
from ..hydraulics import laws
from ..hydraulics.system import HydraulicParameters, default_hydraulics
from ..hydraulics.valve import ServoValve

if TYPE_CHECKING:
    from .log import Log

_TIME_SLACK = 1e-9
"""Times within this of a sample count as that sample [s] (the commands' zero-order hold)."""


@dataclass(frozen=True)
class StartState:
    """The state a replay of a log starts from (SI units).

    Attributes:
        t0: The sample time it was taken at [s] (log time).
        index: That sample's row in the log.
        q: Joint angles (3,) [rad].
        qd: Joint rates (3,) [rad/s] (logged, or from a local quadratic fit of q: ``rates`` says which).
        pressures: Node name → absolute pressure [Pa] (the log's nodes).
        spool: Spool positions (3,) [-] (logged, or from :func:`spool_history`).
        spool_rate: Spool velocities (3,) [1/s] (:func:`spool_history`'s).
        rates: ``"logged"`` or ``"fitted over ±<span> s"``: where qd came from.
    """

    t0: float
    index: int
    q: np.ndarray
    qd: np.ndarray
    pressures: dict[str, float]
    spool: np.ndarray
    spool_rate: np.ndarray
    rates: str

    def options(self) -> dict[str, Any]:
        """The simulate() keywords that start a run from this state (q0, qd0, initial pressures, spools, rates)."""
        return {
            "q0": self.q.copy(),
            "qd0": self.qd.copy(),
            "initial_pressures": dict(self.pressures),
            "initial_spool": np.clip(self.spool, -1.0, 1.0),
            "initial_spool_rate": self.spool_rate.copy(),
        }


def _local_fit(t: np.ndarray, y: np.ndarray, k: int, span: float) -> tuple[np.ndarray, np.ndarray]:
    """Value and slope at t[k] of a least-squares quadratic in t through the samples within ±span [s] of t[k].

    Args:
        t: Sample times (N,) [s].
        y: Samples (N, m).
        k: The row.
        span: Half-width of the window [s] (at least the two neighbours are used).

    Returns:
        (value (m,), slope (m,) [per s]).
    """
    lo = int(np.searchsorted(t, t[k] - span - _TIME_SLACK, side="left"))
    hi = int(np.searchsorted(t, t[k] + span + _TIME_SLACK, side="right"))
    lo, hi = min(lo, max(k - 1, 0)), max(hi, min(k + 2, t.size))
    dt = t[lo:hi] - t[k]
    degree = min(2, dt.size - 1)
    basis = np.vander(dt, degree + 1, increasing=True)
    coefficients, *_ = np.linalg.lstsq(basis, y[lo:hi], rcond=None)
    return coefficients[0], coefficients[1]


_SOLENOID_SUBSTEPS = 20
"""Explicit Euler substeps per log interval of a solenoid spool's rate law."""


def spool_history(log: Log, hydraulics: HydraulicParameters | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Spool positions and velocities at every sample, from the valves' spool model driven by the logged commands.

    Each command holds from its sample to the next (a zero-order hold). A servo spool's second-order law
    (:func:`~wristdyn.hydraulics.laws.servo_spool_acceleration`, linear in the saturated command) is
    integrated exactly over each interval (a matrix exponential); a solenoid spool's rate law
    (:func:`~wristdyn.hydraulics.laws.solenoid_spool_rate`) by explicit Euler substeps. The spools start at
    rest at the first command's (or target's) position: that guess is forgotten within a few spool time
    constants (1/(ζ·ω) ≈ 4 ms for the default servo valves).

    Args:
        log: The log.
        hydraulics: The circuit whose valves they are (default :func:`~wristdyn.default_hydraulics`).

    Returns:
        (u (N, 3) [-], u̇ (N, 3) [1/s]).
    """
    from scipy.linalg import expm

    hyd = hydraulics if hydraulics is not None else default_hydraulics()
    t, command = log.t, log.command
    dt = np.diff(t)
    u, ud = np.zeros_like(command), np.zeros_like(command)
    for i, valve in enumerate(hyd.valves):
        if isinstance(valve, ServoValve):
            w, z, limit = float(valve.omega), float(valve.damping), float(valve.command_limit)
            c = np.clip(command[:, i], -limit, limit)
            a = np.array([[0.0, 1.0], [-w * w, -2.0 * z * w]])
            uniform = bool(np.allclose(dt, dt[0], rtol=1e-9, atol=0.0))
            steps = [expm(a * dt[0])] if uniform else [expm(a * h) for h in dt]
            x = np.array([c[0], 0.0])
            u[0, i] = x[0]
            for k in range(dt.size):
                phi = steps[0] if uniform else steps[k]
                # x' = A x + B c with A x* + B c = 0 at x* = (c, 0): x(h) = x* + Φ(h)·(x(0) − x*)
                x = np.array([c[k], 0.0]) + phi @ (x - np.array([c[k], 0.0]))
                u[k + 1, i], ud[k + 1, i] = x[0], x[1]
        else:
            threshold, switching = float(valve.threshold), float(valve.switching_time)
            position = laws.solenoid_target(float(command[0, i]), threshold)
            u[0, i] = position
            for k in range(dt.size):
                h = dt[k] / _SOLENOID_SUBSTEPS
                for _ in range(_SOLENOID_SUBSTEPS):
                    position += h * laws.solenoid_spool_rate(position, float(command[k, i]), threshold, switching)
                u[k + 1, i] = position
                ud[k + 1, i] = laws.solenoid_spool_rate(position, float(command[k + 1, i]), threshold, switching)
    return u, ud


def start_state(
    log: Log,
    t0: float | None = None,
    *,
    hydraulics: HydraulicParameters | None = None,
    span: float = 0.01,
    pressure_span: float = 0.0,
) -> StartState:
    """The logged state at the sample nearest t0, for simulate() to start from (:meth:`StartState.options`).

    Rates not logged are the slope at t0 of a least-squares quadratic through the angles within ±span
    (noise averages down as span^-1.5, the quadratic's bias is O(span²·q⃛)); pressures are the logged values
    (pressure_span = 0) or that fit's value over ±pressure_span, which averages transducer noise. Spools not
    logged come from the valves' model driven by the logged commands (:func:`spool_history`), and so do the
    spools' velocities (logged positions are taken as they are).

    Args:
        log: The log.
        t0: Log time [s] (default: the first sample).
        hydraulics: The circuit whose spool model gives spools not logged (default
            :func:`~wristdyn.default_hydraulics`).
        span: Half-width of the rate fit [s], > 0.
        pressure_span: Half-width of the pressure fit [s], >= 0 (0: the logged values).

    Returns:
        The state at that sample.

    Raises:
        OutOfRangeError: If t0 is outside the log.
        ParameterError: If span <= 0 or pressure_span < 0.
    """
    return start_states(log, [t0], hydraulics=hydraulics, span=span, pressure_span=pressure_span)[0]


def start_states(
    log: Log,
    times: Sequence[float | None],
    *,
    hydraulics: HydraulicParameters | None = None,
    span: float = 0.01,
    pressure_span: float = 0.0,
) -> list[StartState]:
    """:func:`start_state` at several times (the spool model run once).

    Args:
        log: The log.
        times: Log times [s] (None: the first sample).
        hydraulics: As :func:`start_state`'s.
        span: As :func:`start_state`'s [s].
        pressure_span: As :func:`start_state`'s [s].
    """
    t = log.t
    if not span > 0.0:
        raise ParameterError("span", span, "> 0 [s]")
    if not pressure_span >= 0.0:
        raise ParameterError("pressure_span", pressure_span, ">= 0 [s]")
    rows = []
    for t0 in times:
        if t0 is not None and not (t[0] - _TIME_SLACK <= t0 <= t[-1] + _TIME_SLACK):
            raise OutOfRangeError("t0", t0, float(t[0]), float(t[-1]))
        rows.append(0 if t0 is None else int(np.argmin(np.abs(t - t0))))
    history = spool_history(log, hydraulics)
    names = list(log.pressures)
    pressure_rows = np.column_stack([log.pressures[n] for n in names]) if names else np.zeros((t.size, 0))
    states = []
    for k in rows:
        if log.qd is not None:
            qd, rates = log.qd[k].copy(), "logged"
        else:
            qd, rates = _local_fit(t, log.q, k, span)[1], f"fitted over ±{span:g} s"
        if pressure_span > 0.0 and names:
            values = _local_fit(t, pressure_rows, k, pressure_span)[0]
        else:
            values = pressure_rows[k]
        pressures = {n: float(v) for n, v in zip(names, values, strict=True)}
        spool = (history[0] if log.spool is None else log.spool)[k].copy()
        spool_rate = history[1][k].copy()
        qd = np.asarray(qd, dtype=float)
        states.append(StartState(float(t[k]), k, log.q[k].copy(), qd, pressures, spool, spool_rate, rates))
    return states


def logged_commands(log: Log, t0: float) -> Callable[[float], np.ndarray]:
    """The logged valve commands after log time t0 as simulate()'s valve_commands: t ↦ the command held at t0 + t.

    Each logged command holds from its sample to the next (as :class:`~wristdyn.SimResult` records the
    command applied over each period).

    Args:
        log: The log.
        t0: The replay's start in log time [s].
    """
    t, rows = log.t, log.command

    def replayed(t_run: float) -> np.ndarray:
        """The logged command at log time t0 + t_run [s]."""
        k = int(np.searchsorted(t, t0 + t_run + _TIME_SLACK, side="right")) - 1
        return rows[min(max(k, 0), rows.shape[0] - 1)]

    replayed.__name__ = "logged_commands"
    return replayed

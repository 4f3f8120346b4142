"""A logged run's state at one instant, as simulate() starts from it, and its valve commands replayed after it.

Replaying a log (hydraulic identification, validation of an identified model) starts each run from the
logged state at t0 — angles, rates, chamber and supply pressures, spool positions — instead of the model's
own static equilibrium: :func:`start_state` gives it, :meth:`StartState.options` turns it into simulate()'s
``q0``, ``qd0``, ``initial_pressures`` and ``initial_spool``, and :func:`logged_commands` the logged commands
after t0 as simulate()'s ``valve_commands`` (a zero-order hold, as the commands were applied).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import OutOfRangeError, ParameterError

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
        spool: Spool positions (3,) [-] (logged, or the command held over the previous sample).
        rates: ``"logged"`` or ``"fitted over ±<span> s"``: where qd came from.
    """

    t0: float
    index: int
    q: np.ndarray
    qd: np.ndarray
    pressures: dict[str, float]
    spool: np.ndarray
    rates: str

    def options(self) -> dict[str, Any]:
        """The simulate() keywords that start a run from this state: q0, qd0, initial_pressures, initial_spool."""
        return {
            "q0": self.q.copy(),
            "qd0": self.qd.copy(),
            "initial_pressures": dict(self.pressures),
            "initial_spool": np.clip(self.spool, -1.0, 1.0),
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


def start_state(log: Log, t0: float | None = None, *, span: float = 0.01, pressure_span: float = 0.0) -> StartState:
    """The logged state at the sample nearest t0, for simulate() to start from (:meth:`StartState.options`).

    Rates not logged are the slope at t0 of a least-squares quadratic through the angles within ±span
    (noise averages down as span^-1.5, the quadratic's bias is O(span²·q⃛)); pressures are the logged values
    (pressure_span = 0) or that fit's value over ±pressure_span, which averages transducer noise. Spools not
    logged are the command held over the sample before t0 (a servo spool follows its command within a few
    milliseconds: a replay should not count its first such milliseconds).

    Args:
        log: The log.
        t0: Log time [s] (default: the first sample).
        span: Half-width of the rate fit [s], > 0.
        pressure_span: Half-width of the pressure fit [s], >= 0 (0: the logged values).

    Returns:
        The state at that sample.

    Raises:
        OutOfRangeError: If t0 is outside the log.
        ParameterError: If span <= 0 or pressure_span < 0.
    """
    t = log.t
    if not span > 0.0:
        raise ParameterError("span", span, "> 0 [s]")
    if not pressure_span >= 0.0:
        raise ParameterError("pressure_span", pressure_span, ">= 0 [s]")
    if t0 is None:
        k = 0
    else:
        if not (t[0] - _TIME_SLACK <= t0 <= t[-1] + _TIME_SLACK):
            raise OutOfRangeError("t0", t0, float(t[0]), float(t[-1]))
        k = int(np.argmin(np.abs(t - t0)))
    if log.qd is not None:
        qd, rates = log.qd[k].copy(), "logged"
    else:
        qd, rates = _local_fit(t, log.q, k, span)[1], f"fitted over ±{span:g} s"
    names = list(log.pressures)
    if pressure_span > 0.0:
        values = _local_fit(t, np.column_stack([log.pressures[n] for n in names]), k, pressure_span)[0]
        pressures = {n: float(v) for n, v in zip(names, values, strict=True)}
    else:
        pressures = {n: float(log.pressures[n][k]) for n in names}
    spool = log.spool[k].copy() if log.spool is not None else log.command[max(k - 1, 0)].copy()
    return StartState(float(t[k]), k, log.q[k].copy(), np.asarray(qd, dtype=float), pressures, spool, rates)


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

"""The compiled integrators over one control interval: Dormand–Prince 5(4) (:func:`_dopri_interval`) and RK4."""

from __future__ import annotations

import math

import numpy as np

from ..hydraulics.circuit import spool_rates
from .engine_cache import _flat
from .mechanics import _copy, _Work
from .packing import ERR_STEP_UNDERFLOW, G_CIRCUIT, OK, R_N_SUB, RF_H_MAX, RF_TOLERANCE, ST_REJECTED, ST_RHS, ST_STEPS
from .rhs import _check_state, _rhs
from .run_data import DriverRecords, DriverRun, DriverState, PlantData

DOPRI_C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0])
DOPRI_A = np.array(
    [
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [1 / 5, 0.0, 0.0, 0.0, 0.0, 0.0],
        [3 / 40, 9 / 40, 0.0, 0.0, 0.0, 0.0],
        [44 / 45, -56 / 15, 32 / 9, 0.0, 0.0, 0.0],
        [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0.0, 0.0],
        [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656, 0.0],
        [35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84],
    ]
)
DOPRI_E = np.array([71 / 57600, 0.0, -71 / 16695, 71 / 1920, -17253 / 339200, 22 / 525, -1 / 40])
"""Dormand–Prince 5(4) tableau (the Python reference engine, :mod:`wristdyn.sim.simulation`, uses it too)."""
RK4_A = np.array([[0.0, 0.0, 0.0], [0.5, 0.0, 0.0], [0.0, 0.5, 0.0], [0.0, 0.0, 1.0]])
"""Classical RK4's stage coefficients (its weights 1/6, 1/3, 1/3, 1/6 are applied in :func:`_rk4_interval`)."""


# --- the parts both integrators share ------------------------------------------------------------------
@_flat
def _stage(x: np.ndarray, kbuf: np.ndarray, a: np.ndarray, i: int, h: float, xi: np.ndarray) -> None:
    """Xi = x + Σ_j (h·a[i, j])·k_j over j < i, zero coefficients skipped: stage i's argument of a tableau a."""
    n = x.shape[0]
    for m in range(n):
        xi[m] = x[m]
    for j in range(i):
        aij = a[i, j]
        if aij != 0.0:
            ha = h * aij
            kj = kbuf[j]
            for m in range(n):
                xi[m] += ha * kj[m]


@_flat
def _accept(p: np.ndarray, ip: np.ndarray, x: np.ndarray, stats: np.ndarray, err_state: np.ndarray) -> int:
    """A step taken to x: counted and checked (:func:`_check_state`); on failure x is copied into err_state."""
    stats[ST_STEPS] += 1
    code = _check_state(p, ip, x)
    if code != OK:
        _copy(err_state, x)
    return code


@_flat
def error_ratio(e: float, x: float, x_new: float, rtol: float, atol: float) -> float:
    """One entry's local error e over atol + rtol·max(|x|, |x_new|), as both adaptive methods weigh it [-]."""
    return e / (atol + rtol * max(abs(x), abs(x_new)))


@_flat
def _first_stage(
    pd: PlantData,
    t: float,
    x: np.ndarray,
    cmd: np.ndarray,
    k0: np.ndarray,
    out: np.ndarray,
    wk: _Work,
    stats: np.ndarray,
    fresh: bool,
) -> None:
    """k0 = f(x, cmd) at an interval's start: one rhs call if fresh, else k0's command-dependent spool entries.

    Without ``fresh`` k0 must hold f(x, previous command) (the FSAL stage of the previous interval or a
    record's evaluation): only the spools depend on the command, so refreshing them gives the same numbers.
    """
    if fresh:
        _rhs(pd, t, x, cmd, k0, out, True, wk)
        stats[ST_RHS] += 1
    else:
        spool_rates(pd.p, G_CIRCUIT, x, cmd, k0)


@_flat
def _step_underflow(
    p: np.ndarray, ip: np.ndarray, x: np.ndarray, x_new: np.ndarray, err_state: np.ndarray, t: float, h: float
) -> tuple[int, float]:
    """The end of an interval whose step fell below 1e-12 s: (code, time), the failing state in err_state.

    The rejected candidate x_new's own state error (a stroke past its range, a non-finite entry, …)
    if it has one, at t + h; else ERR_STEP_UNDERFLOW at x, t.
    """
    code = _check_state(p, ip, x_new)
    if code != OK:
        _copy(err_state, x_new)
        return code, t + h
    _copy(err_state, x)
    return ERR_STEP_UNDERFLOW, t


@_flat
def dopri_error(kbuf: np.ndarray, x: np.ndarray, x_new: np.ndarray, h: float, rtol: float, atol: np.ndarray) -> float:
    """The RMS of DOPRI5's local error estimate, each entry over atol + rtol·max(|x|, |x_new|) (inf if not finite).

    Args:
        kbuf: The seven stages (7, n) of the step [state units/s].
        x: State at the start of the step.
        x_new: The 5th-order solution at its end.
        h: Step [s].
        rtol: Relative tolerance [-].
        atol: Absolute tolerance per entry [state units].
    """
    n = x.shape[0]
    total = 0.0
    finite = True
    for m in range(n):
        e = h * (
            DOPRI_E[0] * kbuf[0, m]
            + DOPRI_E[2] * kbuf[2, m]
            + DOPRI_E[3] * kbuf[3, m]
            + DOPRI_E[4] * kbuf[4, m]
            + DOPRI_E[5] * kbuf[5, m]
            + DOPRI_E[6] * kbuf[6, m]
        )
        ratio = error_ratio(e, x[m], x_new[m], rtol, atol[m])
        if not math.isfinite(ratio):
            finite = False
        total += ratio * ratio
    return math.sqrt(total / n) if finite else math.inf


@_flat
def controller_factor(err: float, exponent: float) -> float:
    """The factor an adaptive method scales its step by after a step of error ``err`` (accepted if err <= 1) [-].

    0.9·err^(−exponent), exponent = 1/(q + 1) for an error estimate of order q, within [0.2, 5]
    after an accepted step (5 for err = 0) and [0.1, 0.9·…] after a rejected one (0.1 for a
    non-finite error).
    """
    if err <= 1.0:
        return 5.0 if err == 0.0 else min(5.0, max(0.2, 0.9 * err**-exponent))
    return max(0.1, 0.9 * err**-exponent) if math.isfinite(err) else 0.1


@_flat
def step_factor(err: float) -> float:
    """The factor DOPRI5 scales its step by after a step of error ``err``: :func:`controller_factor` with 1/5 [-]."""
    return controller_factor(err, 0.2)


# --- integrators --------------------------------------------------------------------------------
@_flat
def _dopri_interval(
    pd: PlantData, run: DriverRun, rec: DriverRecords, st: DriverState, t0: float, t1: float, h: float, fresh: bool
) -> tuple[int, float, float]:
    """python_engine.dopri_interval from t0 to t1: st.x advanced in place under st.cmd; (code, time, next step).

    The tolerances and the largest step are the run's (run.frun, run.atol), the stages st.kbuf,
    the counters rec.stats. With ``fresh``, k0 = f(x, cmd) is evaluated as in Python. Without,
    kbuf[0] must hold f(x, previous command) (the FSAL stage of the previous interval, or a
    record's evaluation) and only its command-dependent spool entries are recomputed: the same
    numbers as a full evaluation, one rhs call fewer. Stage 6 writes the algebraic outputs, so
    after a finished interval ``st.out`` and ``st.wk`` describe the final x.
    """
    p = pd.p
    x, cmd, kbuf, xi, x_new, out, wk = st.x, st.cmd, st.kbuf, st.xi, st.x_new, st.out, st.wk
    rtol, h_max, atol = run.frun[RF_TOLERANCE], run.frun[RF_H_MAX], run.atol
    stats, err_state = rec.stats, rec.err_state
    n = x.shape[0]
    t = t0
    _first_stage(pd, t, x, cmd, kbuf[0], out, wk, stats, fresh)
    end = t1 - 1e-15 * max(1.0, abs(t1))
    while t < end:
        h = min(h, h_max, t1 - t)
        last = t + h >= end
        for i in range(1, 7):
            _stage(x, kbuf, DOPRI_A, i, h, xi)
            if i == 6:
                for m in range(n):
                    x_new[m] = xi[m]
            _rhs(pd, t + DOPRI_C[i] * h, xi, cmd, kbuf[i], out, i == 6, wk)
        stats[ST_RHS] += 6
        err = dopri_error(kbuf, x, x_new, h, rtol, atol)
        if err <= 1.0:
            t = t1 if last else t + h
            for m in range(n):
                x[m] = x_new[m]
                kbuf[0, m] = kbuf[6, m]
            code = _accept(p, pd.ip, x, stats, err_state)
            if code != OK:
                return code, t, h
        else:
            stats[ST_REJECTED] += 1
        factor = step_factor(err)
        h *= factor
        if h < 1e-12:
            code, t_end = _step_underflow(p, pd.ip, x, x_new, err_state, t, h)
            return code, t_end, h
    return OK, t, h


@_flat
def _rk4_interval(
    pd: PlantData, run: DriverRun, rec: DriverRecords, st: DriverState, tk: float, h: float
) -> tuple[int, float]:
    """simulate()'s fixed-step RK4 over one base interval from tk: run.irun[R_N_SUB] steps of h; (code, time)."""
    x, cmd, kbuf, xi, out, wk = st.x, st.cmd, st.kbuf, st.xi, st.out, st.wk
    stats = rec.stats
    n = x.shape[0]
    n_sub = run.irun[R_N_SUB]
    for sub in range(n_sub):
        t0 = tk + sub * h
        _rhs(pd, t0, x, cmd, kbuf[0], out, False, wk)
        _stage(x, kbuf, RK4_A, 1, h, xi)
        _rhs(pd, t0 + 0.5 * h, xi, cmd, kbuf[1], out, False, wk)
        _stage(x, kbuf, RK4_A, 2, h, xi)
        _rhs(pd, t0 + 0.5 * h, xi, cmd, kbuf[2], out, False, wk)
        _stage(x, kbuf, RK4_A, 3, h, xi)
        _rhs(pd, t0 + h, xi, cmd, kbuf[3], out, False, wk)
        sixth = h / 6.0
        for m in range(n):
            x[m] = x[m] + sixth * (kbuf[0, m] + 2.0 * kbuf[1, m] + 2.0 * kbuf[2, m] + kbuf[3, m])
        stats[ST_RHS] += 4
        code = _accept(pd.p, pd.ip, x, stats, rec.err_state)
        if code != OK:
            return code, t0 + h
    return OK, tk + n_sub * h

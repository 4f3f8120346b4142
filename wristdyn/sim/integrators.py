"""The compiled integrators over one control interval: Dormand–Prince 5(4) (:func:`_dopri_interval`) and RK4."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from ..hydraulics.circuit import spool_rates
from .engine_cache import _flat
from .mechanics import _copy, _Work
from .packing import ERR_STEP_UNDERFLOW, G_CIRCUIT, OK, ST_REJECTED, ST_RHS, ST_STEPS
from .rhs import _check_state, _rhs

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
"""Dormand–Prince 5(4) tableau, the same numbers as :mod:`wristdyn.sim.simulation`'s."""


# --- integrators --------------------------------------------------------------------------------
@_flat
def _dopri_interval(
    dyn: Callable[..., None],
    dynp: Callable[..., None],
    jac: Callable[..., None],
    p: np.ndarray,
    ip: np.ndarray,
    x: np.ndarray,
    t0: float,
    t1: float,
    h: float,
    cmd: np.ndarray,
    rtol: float,
    atol: np.ndarray,
    h_max: float,
    kbuf: np.ndarray,
    xi: np.ndarray,
    x_new: np.ndarray,
    out: np.ndarray,
    stats: np.ndarray,
    err_state: np.ndarray,
    wk: _Work,
    fresh: bool,
) -> tuple[int, float, float]:
    """simulation._dopri_interval: x advanced in place; (code, time, next step).

    With ``fresh``, k0 = f(x, cmd) is evaluated as in Python. Without, kbuf[0] must
    hold f(x, previous command) (the FSAL stage of the previous interval, or a record's
    evaluation) and only its command-dependent spool entries are recomputed: the same
    numbers as a full evaluation, one rhs call fewer. Stage 6 writes the algebraic
    outputs, so after a finished interval ``out`` and ``wk`` describe the final x.
    """
    n = x.shape[0]
    t = t0
    if fresh:
        _rhs(dyn, dynp, jac, p, ip, t, x, cmd, kbuf[0], out, True, wk)
        stats[ST_RHS] += 1
    else:
        spool_rates(p, G_CIRCUIT, x, cmd, kbuf[0])
    end = t1 - 1e-15 * max(1.0, abs(t1))
    while t < end:
        h = min(h, h_max, t1 - t)
        last = t + h >= end
        for i in range(1, 7):
            for m in range(n):
                xi[m] = x[m]
            for j in range(i):
                a = DOPRI_A[i, j]
                if a != 0.0:
                    ha = h * a
                    kj = kbuf[j]
                    for m in range(n):
                        xi[m] += ha * kj[m]
            if i == 6:
                for m in range(n):
                    x_new[m] = xi[m]
            _rhs(dyn, dynp, jac, p, ip, t + DOPRI_C[i] * h, xi, cmd, kbuf[i], out, i == 6, wk)
        stats[ST_RHS] += 6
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
            ratio = e / (atol[m] + rtol * max(abs(x[m]), abs(x_new[m])))
            if not math.isfinite(ratio):
                finite = False
            total += ratio * ratio
        err = math.sqrt(total / n) if finite else math.inf
        if err <= 1.0:
            t = t1 if last else t + h
            for m in range(n):
                x[m] = x_new[m]
                kbuf[0, m] = kbuf[6, m]
            stats[ST_STEPS] += 1
            code = _check_state(p, x)
            if code != OK:
                _copy(err_state, x)
                return code, t, h
            factor = 5.0 if err == 0.0 else min(5.0, max(0.2, 0.9 * err**-0.2))
        else:
            stats[ST_REJECTED] += 1
            factor = max(0.1, 0.9 * err**-0.2) if math.isfinite(err) else 0.1
        h *= factor
        if h < 1e-12:
            code = _check_state(p, x_new)
            if code != OK:
                _copy(err_state, x_new)
                return code, t + h, h
            _copy(err_state, x)
            return ERR_STEP_UNDERFLOW, t, h
    return OK, t, h


@_flat
def _rk4_interval(
    dyn: Callable[..., None],
    dynp: Callable[..., None],
    jac: Callable[..., None],
    p: np.ndarray,
    ip: np.ndarray,
    x: np.ndarray,
    tk: float,
    h: float,
    n_sub: int,
    cmd: np.ndarray,
    kbuf: np.ndarray,
    xi: np.ndarray,
    out: np.ndarray,
    stats: np.ndarray,
    err_state: np.ndarray,
    wk: _Work,
) -> tuple[int, float]:
    """simulate()'s fixed-step RK4 over one base interval: x advanced in place; (code, time)."""
    n = x.shape[0]
    for sub in range(n_sub):
        t0 = tk + sub * h
        _rhs(dyn, dynp, jac, p, ip, t0, x, cmd, kbuf[0], out, False, wk)
        for m in range(n):
            xi[m] = x[m] + 0.5 * h * kbuf[0, m]
        _rhs(dyn, dynp, jac, p, ip, t0 + 0.5 * h, xi, cmd, kbuf[1], out, False, wk)
        for m in range(n):
            xi[m] = x[m] + 0.5 * h * kbuf[1, m]
        _rhs(dyn, dynp, jac, p, ip, t0 + 0.5 * h, xi, cmd, kbuf[2], out, False, wk)
        for m in range(n):
            xi[m] = x[m] + h * kbuf[2, m]
        _rhs(dyn, dynp, jac, p, ip, t0 + h, xi, cmd, kbuf[3], out, False, wk)
        sixth = h / 6.0
        for m in range(n):
            x[m] = x[m] + sixth * (kbuf[0, m] + 2.0 * kbuf[1, m] + 2.0 * kbuf[2, m] + kbuf[3, m])
        stats[ST_STEPS] += 1
        stats[ST_RHS] += 4
        code = _check_state(p, x)
        if code != OK:
            _copy(err_state, x)
            return code, t0 + h
    return OK, tk + n_sub * h

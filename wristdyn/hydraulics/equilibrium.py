"""The static equilibrium of a circuit, solved once for both engines.

Given the packed circuit row (:mod:`wristdyn.hydraulics.layout`), the actuator
coordinates s0 and the forces the actuators must give at rest there (b_s − F_ext:
gravity and loads, the only thing the mechanics contributes),
:func:`solve_equilibrium` finds a state at rest at s0 whose pressures hold the load
exactly. Unknowns are the supply pressure and, per active actuator, both chamber
pressures and the spool position; equations are zero net flow into every node (the
outputs of :func:`wristdyn.hydraulics.circuit.circuit`) and the force (torque)
balance A_A·p_A − A_B·p_B − A_R·p_atm = required. A servo valve whose lands are open
at null (underlap, lap < 0) is a flow path of its own: with lossless hydraulics too its
pressures and spool are solved for, and the state is exactly at rest. A servo axis with
closed lands and no leak path (lossless parameters, lap ≥ 0) has a continuum of
equilibria at u = 0; there the chamber pressures are taken symmetric about the mean of
supply and tank pressure. A solenoid valve cannot meter: its equilibrium is its centre
position u = 0 with the same symmetric pressures, which is at rest when its lands are
closed at the centre (overlapped, the default) and nothing leaks; with leakage (or an
underlapped solenoid spool) no state at rest exists at u = 0 and this is the state the
load starts to drift from. With a load-sensing pump (:class:`~wristdyn.hydraulics.LoadSensingSupply`)
its displacement is set to its target at the state's supply and load pressures, so that it
is at rest too and the supply's net flow closes with that pump flow (its Newton starts from
tank + margin, the pump's stand-by). Damped Newton: one central-difference Jacobian, then
Broyden's rank-one updates, a halving line search, a fresh Jacobian when the search fails.

:func:`wristdyn.sim.simulation.equilibrium_state` (required forces from Pinocchio) and
:func:`wristdyn.sim.compiled.compiled_equilibrium` (from the generated kernels) both call it.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .._cache import cached_njit, sources_key
from . import circuit as _circuit_module
from .circuit import CACHE_DEPENDENCIES as _CIRCUIT_DEPENDENCIES
from .circuit import circuit, pump_displacement_target
from .layout import (
    A_AREA_A,
    A_AREA_B,
    A_G,
    A_K_EXT,
    A_K_INT,
    A_LAP,
    A_O_START,
    A_ROD_AREA,
    A_VALVE_KIND,
    L_ACTUATOR,
    L_COMP_BAND,
    L_COMP_P,
    L_LOAD_SENSING,
    L_LS_MARGIN,
    L_N,
    L_O_FORCE,
    L_O_SUPPLY,
    L_P_ATM,
    L_P_TANK,
    L_P_V,
    L_PUMP_STATE,
    N_ACTUATOR_FIELDS,
    SERVO,
)

CACHE_DEPENDENCIES = (*_CIRCUIT_DEPENDENCIES, Path(_circuit_module.__file__))
"""Sources whose functions or constants this module's machine code holds besides its own file."""
_CACHE_NAME = f"wristdyn-equilibrium-{sources_key(CACHE_DEPENDENCIES)}"
_flat = cached_njit(_CACHE_NAME, _nrt=False)
_jit = cached_njit(_CACHE_NAME)

EQ_OK = 0
"""Found: x holds the equilibrium."""
EQ_FAILED = 1
"""No equilibrium found: info[0] is the residual's largest entry (scaled)."""
EQ_INFEASIBLE = 2
"""EQ_INFEASIBLE + i: the supply cannot hold actuator i's load; info = (required, lowest, highest)."""

SCALE_PRESSURE = 1e7
"""Unknown pressures are solved for in this unit [Pa]."""
SCALE_FLOW = 1e-6
"""Flow residuals are in this unit [m^3/s]."""
TOLERANCE = 1e-6
"""Largest scaled residual accepted."""
MAX_ITERATIONS = 200
"""Newton (Broyden) iterations at most; the result is then checked against :data:`TOLERANCE`."""


@_flat
def is_active(p: np.ndarray, a: int) -> bool:
    """Whether the actuator block at a has a unique equilibrium: a servo valve and some flow path at null.

    A flow path is a leak (land leakage, internal or external) or an underlapped spool
    (lap < 0), whose lands stay open at u = 0: the chamber pressures then follow from the
    flow balance and the spool position that holds the load is unique. A solenoid valve
    cannot meter (its spool rests in the centre position), so it is never active.

    Args:
        p: Packed row.
        a: Offset of the actuator block.
    """
    paths = p[a + A_G] + p[a + A_K_INT] + p[a + A_K_EXT]
    return p[a + A_VALVE_KIND] == SERVO and (paths > 0.0 or p[a + A_LAP] < 0.0)


@_flat
def _fill(p: np.ndarray, c: int, s0: np.ndarray, z: np.ndarray, required: np.ndarray, x: np.ndarray) -> None:
    """The state at rest of the unknowns z into x (spools in x's spool block)."""
    n = int(p[c + L_N])
    p_t, p_atm, p_v = p[c + L_P_TANK], p[c + L_P_ATM], p[c + L_P_V]
    for m in range(x.shape[0]):
        x[m] = 0.0
    for i in range(n):
        x[i] = s0[i]
    p_s = z[0] * SCALE_PRESSURE
    floor = p_v + 1.0
    x[2 * n] = math.log(max(p_s, floor) - p_v)
    j = 0
    for i in range(n):
        a = c + L_ACTUATOR + i * N_ACTUATOR_FIELDS
        if is_active(p, a):
            p_a, p_b, u = z[1 + 3 * j] * SCALE_PRESSURE, z[2 + 3 * j] * SCALE_PRESSURE, z[3 + 3 * j]
            j += 1
        else:
            a_a, a_b, a_r = p[a + A_AREA_A], p[a + A_AREA_B], p[a + A_ROD_AREA]
            p_mid = 0.5 * (p_s + p_t)
            p_a = (required[i] + p_atm * a_r + 2.0 * p_mid * a_b) / (a_a + a_b)
            p_b = 2.0 * p_mid - p_a
            u = 0.0
        x[2 * n + 1 + 2 * i] = math.log(max(p_a, floor) - p_v)
        x[2 * n + 2 + 2 * i] = math.log(max(p_b, floor) - p_v)
        x[4 * n + 1 + i] = u
    if p[c + L_LOAD_SENSING] != 0.0:  # a load-sensing pump at rest: its displacement at its target
        x[int(p[c + L_PUMP_STATE])] = pump_displacement_target(p, c, x, max(p_s, floor))


@_flat
def _residual(
    p: np.ndarray,
    c: int,
    s0: np.ndarray,
    z: np.ndarray,
    required: np.ndarray,
    x: np.ndarray,
    cmd: np.ndarray,
    dx: np.ndarray,
    out: np.ndarray,
    res: np.ndarray,
) -> None:
    """The scaled residual of z into res: supply net flow, then per active actuator net flows A, B and force."""
    _fill(p, c, s0, z, required, x)
    n = int(p[c + L_N])
    for i in range(n):
        cmd[i] = x[4 * n + 1 + i]
    circuit(p, c, x, cmd, dx, out, True)
    res[0] = out[int(p[c + L_O_SUPPLY])] / SCALE_FLOW
    j = 0
    for i in range(n):
        a = c + L_ACTUATOR + i * N_ACTUATOR_FIELDS
        if is_active(p, a):
            o = int(p[a + A_O_START])
            res[1 + 3 * j] = out[o] / SCALE_FLOW
            res[2 + 3 * j] = out[o + 1] / SCALE_FLOW
            a_a = p[a + A_AREA_A]
            p_a, p_b = z[1 + 3 * j] * SCALE_PRESSURE, z[2 + 3 * j] * SCALE_PRESSURE
            force = p_a * a_a - p_b * p[a + A_AREA_B] - p[c + L_P_ATM] * p[a + A_ROD_AREA]
            res[3 + 3 * j] = (force - required[i]) / (SCALE_PRESSURE * a_a)
            j += 1


@_flat
def solve_linear(a: np.ndarray, b: np.ndarray, n: int) -> bool:
    """Solve a[:n, :n]·x = b[:n] in place (Gaussian elimination, partial pivoting); False if singular.

    Args:
        a: Matrix (overwritten).
        b: Right-hand side, overwritten by the solution.
        n: Size of the system.
    """
    for c in range(n):
        best = c
        for r in range(c + 1, n):
            if abs(a[r, c]) > abs(a[best, c]):
                best = r
        if a[best, c] == 0.0 or not math.isfinite(a[best, c]):
            return False
        if best != c:
            for k in range(n):
                a[c, k], a[best, k] = a[best, k], a[c, k]
            b[c], b[best] = b[best], b[c]
        for r in range(c + 1, n):
            f = a[r, c] / a[c, c]
            for k in range(c, n):
                a[r, k] -= f * a[c, k]
            b[r] -= f * b[c]
    for c in range(n - 1, -1, -1):
        total = b[c]
        for k in range(c + 1, n):
            total -= a[c, k] * b[k]
        b[c] = total / a[c, c]
    return True


@_jit
def solve_equilibrium(
    p: np.ndarray, c: int, s0: np.ndarray, required: np.ndarray, x: np.ndarray, info: np.ndarray
) -> int:
    """The state at rest at s0 that holds the required actuator forces, into x.

    Args:
        p: Packed row.
        c: Offset of the circuit in it.
        s0: Actuator coordinates at rest (n,) [m] or [rad].
        required: Forces / torques the actuators must give there, b_s − F_ext (n,) [N] or [N.m].
        x: The state (:func:`wristdyn.state.state_offsets` (n).length,), written: s0, zero rates,
            the pressures, the spools (the equilibrium commands) and zero spool rates and quadratures.
        info: (3,), written on failure: (required, lowest, highest) [N] or [N.m] for an infeasible
            load, (largest scaled residual, 0, 0) if no equilibrium was found.

    Returns:
        :data:`EQ_OK`, :data:`EQ_FAILED` or :data:`EQ_INFEASIBLE` + the actuator's index.
    """
    n_act = int(p[c + L_N])
    dx = np.zeros(x.shape[0])
    out = np.zeros(int(p[c + L_O_FORCE]) + 2 * n_act)
    cmd = np.zeros(n_act)
    p_t, p_atm, p_comp = p[c + L_P_TANK], p[c + L_P_ATM], p[c + L_COMP_P]
    n = 1
    for i in range(n_act):
        a = c + L_ACTUATOR + i * N_ACTUATOR_FIELDS
        a_a, a_b, a_r = p[a + A_AREA_A], p[a + A_AREA_B], p[a + A_ROD_AREA]
        most = p_comp * a_a - p_t * a_b - p_atm * a_r
        least = p_t * a_a - p_comp * a_b - p_atm * a_r
        if not least < required[i] < most:
            info[0], info[1], info[2] = required[i], least, most
            return EQ_INFEASIBLE + i
        if is_active(p, a):
            n += 3
    p_s_guess = p_comp - 0.5 * p[c + L_COMP_BAND]
    if p[c + L_LOAD_SENSING] != 0.0:  # a load-sensing pump idles near tank + margin with the valves centred
        p_s_guess = min(p_t + p[c + L_LS_MARGIN], p_comp) - 0.5 * p[c + L_COMP_BAND]
    z = np.zeros(n)
    z[0] = p_s_guess / SCALE_PRESSURE
    j = 0
    for i in range(n_act):
        a = c + L_ACTUATOR + i * N_ACTUATOR_FIELDS
        if is_active(p, a):
            a_a, a_b, a_r = p[a + A_AREA_A], p[a + A_AREA_B], p[a + A_ROD_AREA]
            p_mid = 0.5 * (p_s_guess + p_t)
            p_a = (required[i] + p_atm * a_r + 2.0 * p_mid * a_b) / (a_a + a_b)
            z[1 + 3 * j] = p_a / SCALE_PRESSURE
            z[2 + 3 * j] = (2.0 * p_mid - p_a) / SCALE_PRESSURE
            # The land law has zero slope at u = 0: start on the side the load needs.
            z[3 + 3 * j] = math.copysign(3e-3, required[i] - (p_mid * (a_a - a_b) - p_atm * a_r))
            j += 1
    res = np.zeros(n)
    trial = np.zeros(n)
    res_trial = np.zeros(n)
    res_plus = np.zeros(n)
    res_minus = np.zeros(n)
    jmat = np.zeros((n, n))
    jsave = np.zeros((n, n))
    step = np.zeros(n)
    _residual(p, c, s0, z, required, x, cmd, dx, out, res)
    norm = np.max(np.abs(res))
    stalled = 0
    fresh = False  # jsave is a finite-difference Jacobian at the current z (not a Broyden update)
    have_jacobian = False
    for _ in range(MAX_ITERATIONS):
        if norm < 1e-14 or stalled >= 3:
            break
        if not have_jacobian:
            # Central differences once; then Broyden's rank-one updates, one residual per iteration.
            for col in range(n):
                hc = 1e-7 * max(abs(z[col]), 1e-3)
                for m in range(n):
                    trial[m] = z[m]
                trial[col] = z[col] + hc
                _residual(p, c, s0, trial, required, x, cmd, dx, out, res_plus)
                trial[col] = z[col] - hc
                _residual(p, c, s0, trial, required, x, cmd, dx, out, res_minus)
                for m in range(n):
                    jsave[m, col] = (res_plus[m] - res_minus[m]) / (2.0 * hc)
            have_jacobian = True
            fresh = True
        for m in range(n):
            step[m] = -res[m]
            for col in range(n):
                jmat[m, col] = jsave[m, col]
        if not solve_linear(jmat, step, n):
            if fresh:
                break
            have_jacobian = False
            continue
        lam = 1.0
        improved = False
        norm_trial = norm
        for _ in range(30):
            for m in range(n):
                trial[m] = z[m] + lam * step[m]
            _residual(p, c, s0, trial, required, x, cmd, dx, out, res_trial)
            norm_trial = np.max(np.abs(res_trial))
            if norm_trial < norm:
                improved = True
                break
            lam *= 0.5
        if not improved:
            if fresh:
                stalled += 1
            have_jacobian = False  # the updated Jacobian may be to blame: recompute it
            continue
        if norm_trial < 0.5 * norm:
            stalled = 0
        else:  # slow: with a Broyden Jacobian, refresh it; with a fresh one, count towards giving up
            if fresh:
                stalled += 1
            have_jacobian = False
        # Broyden: J += (Δres − J·Δz)·Δzᵀ / (Δzᵀ·Δz), with Δz = lam·step.
        dz2 = 0.0
        for m in range(n):
            dz2 += (lam * step[m]) ** 2
        largest = 0.0
        if dz2 > 0.0:
            for m in range(n):
                predicted = 0.0
                for col in range(n):
                    predicted += jsave[m, col] * lam * step[col]
                miss = (res_trial[m] - res[m] - predicted) / dz2
                for col in range(n):
                    jsave[m, col] += miss * lam * step[col]
        for m in range(n):
            largest = max(largest, abs(trial[m] - z[m]) / max(1.0, abs(z[m])))
            z[m] = trial[m]
            res[m] = res_trial[m]
        norm = norm_trial
        fresh = False
        if largest < 1e-15:
            break  # the step no longer changes z: converged to round-off
    _residual(p, c, s0, z, required, x, cmd, dx, out, res)
    norm = np.max(np.abs(res))
    info[0], info[1], info[2] = norm, 0.0, 0.0
    if not norm <= TOLERANCE:
        return EQ_FAILED
    return EQ_OK

"""The compiled right-hand side (:func:`_rhs`, Plant.rhs) and the state checks of a step."""

from __future__ import annotations

import math

import numpy as np

from ..hydraulics.circuit import circuit
from ..state import MAX_LOG_PRESSURE
from .base_motion import _base_inputs, _carrier_power
from .engine_cache import _flat
from .linear_algebra import solve3, solve_spd
from .mechanics import (
    W_CHOLESKY,
    W_F_EXT,
    W_RHS,
    _column_offset,
    _coordinates,
    _external,
    _linkage,
    _Work,
)
from .packing import (
    AC_KIND,
    AC_LINKAGE,
    C_HIGH,
    C_LOW,
    ERR_NON_FINITE,
    ERR_PRESSURE,
    ERR_STROKE,
    G_CIRCUIT,
    G_HAS_BASE,
    G_HAS_HELD,
    G_PAYLOAD,
    I_ACTUATOR,
    I_AXES,
    I_N_ACTUATORS,
    I_NQ,
    I_NV,
    I_O_ACCEL,
    I_O_FORCE,
    I_QUADRATURE,
    KIND_LINKAGE,
    N_ACTUATOR_INTS,
    OK,
)
from .run_data import PlantData


# --- the right-hand side ----------------------------------------------------------------------
@_flat
def _rhs(
    pd: PlantData,
    t: float,
    x: np.ndarray,
    cmd: np.ndarray,
    dx: np.ndarray,
    out: np.ndarray,
    record: bool,
    wk: _Work,
) -> None:
    """Plant.rhs into dx (N_STATE,); with record, the algebraic outputs into out (OUTPUT_NAMES).

    The circuit (:func:`~wristdyn.hydraulics.circuit.circuit`) writes the hydraulic
    entries and the actuator forces; this adds the mechanics. Flat (scalar locals, no
    array-passing helpers but the kernels). The command enters only through
    :func:`~wristdyn.hydraulics.circuit.spool_rates`, so the integrator may refresh
    just those entries when only the command changed.
    """
    dyn, dynp, jac, p, ip = pd.dyn, pd.dynp, pd.jac, pd.p, pd.ip
    circuit(p, G_CIRCUIT, x, cmd, dx, out, record)
    # Mechanics (Plant.mechanics), in place, for the n actuators of the int row (the circuit's).
    y, big_s, second, a_bias, sd, m_s, b_s = wk.y, wk.big_s, wk.second, wk.a_bias, wk.sd, wk.m_s, wk.b_s
    n = ip[I_N_ACTUATORS]
    o_force = ip[I_O_FORCE]
    for k in range(n):
        sd[k] = x[n + k]
    _coordinates(p, ip, x, y, big_s, second)
    col = _column_offset(ip)
    for i in range(ip[I_NV]):
        c = sd[ip[col + i]]
        a_bias[i] = second[i] * c * c
    moving = p[G_HAS_BASE] != 0.0
    if moving:  # the moving-root kernels read the interpolated base motion from y's tail
        _base_inputs(p, ip[I_NQ], y, t)
    dyn(y, big_s, a_bias, sd, m_s, b_s)
    payload = p[G_PAYLOAD]
    if payload != 0.0:  # _add_payload written out: a call that passes wk costs more than this loop
        m_p, b_p = wk.m_p, wk.b_p
        dynp(y, big_s, a_bias, sd, m_p, b_p)
        for r in range(n):
            b_s[r] += payload * b_p[r]
            for c2 in range(n):
                m_s[r, c2] += payload * m_p[r, c2]
    damping_power = _external(jac, p, ip, y, big_s, sd, wk.j_s, wk.vec, t)
    vec = wk.vec
    for k in range(n):
        vec[W_RHS, k] = out[o_force + k] + vec[W_F_EXT, k] - b_s[k]
    if p[G_HAS_HELD] != 0.0:  # plant.held_block, in place (ṡ of a held axis is 0: ½ṡᵀM_sṡ is unchanged)
        held = ip[I_AXES] + 3 * n  # after the damping, the disturbance and its slope (n each)
        for k in range(n):
            if p[held + k] != 0.0:
                for c in range(n):
                    m_s[k, c] = 0.0
                    m_s[c, k] = 0.0
                m_s[k, k] = 1.0
                vec[W_RHS, k] = 0.0
    if n == 3:
        vec[W_RHS, 0], vec[W_RHS, 1], vec[W_RHS, 2] = solve3(m_s, vec[W_RHS, 0], vec[W_RHS, 1], vec[W_RHS, 2])
    else:
        solve_spd(m_s, vec[W_RHS], n, vec[W_CHOLESKY:])
    ext_power = 0.0
    for k in range(n):
        dx[k] = sd[k]
        dx[n + k] = vec[W_RHS, k]
        ext_power += sd[k] * vec[W_F_EXT, k]
    ext_power += damping_power
    if moving:  # the carrier's work on the wrist: v0 · (f_bias + M_bw·S·s̈)
        ext_power += _carrier_power(p, ip, y, vec, W_RHS)
    quadrature = ip[I_QUADRATURE]
    dx[quadrature + 5] += damping_power  # the circuit wrote the actuators' friction loss
    dx[quadrature + 8] = ext_power
    if record:
        o_accel = ip[I_O_ACCEL]
        for k in range(n):
            out[o_accel + k] = vec[W_RHS, k]


@_flat
def _check_state(p: np.ndarray, ip: np.ndarray, x: np.ndarray) -> int:
    """Plant.check_stroke_state as an error code (OK if fine; ERR_STROKE + k for actuator k's stroke)."""
    for m in range(x.shape[0]):
        if not math.isfinite(x[m]):
            return ERR_NON_FINITE
    n = ip[I_N_ACTUATORS]
    for m in range(2 * n, 4 * n + 1):  # the pressure states (wristdyn.state.state_offsets)
        if x[m] > MAX_LOG_PRESSURE:
            return ERR_PRESSURE
    for k in range(n):
        co = ip[I_ACTUATOR + k * N_ACTUATOR_INTS + AC_LINKAGE]
        if co >= 0 and not p[co + C_LOW] <= x[k] <= p[co + C_HIGH]:
            return ERR_STROKE + k
    return OK


@_flat
def _joint_state(p: np.ndarray, ip: np.ndarray, x: np.ndarray, q: np.ndarray, qd: np.ndarray) -> None:
    """simulate()'s joint_state: the angle and rate of each actuator's joint at a state."""
    n = ip[I_N_ACTUATORS]
    for k in range(n):
        b = I_ACTUATOR + k * N_ACTUATOR_INTS
        if ip[b + AC_KIND] == KIND_LINKAGE:
            angle, ratio, _, _, _, _ = _linkage(p, ip[b + AC_LINKAGE], x[k])
            q[k] = angle
            qd[k] = ratio * x[n + k]
        else:
            q[k] = x[k]
            qd[k] = x[n + k]

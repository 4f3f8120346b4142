"""The analytic Jacobian of the circuit's node equations: ∂(hydraulic dx/dt, forces)/∂(state, command).

:func:`circuit_jacobian` differentiates :func:`wristdyn.hydraulics.circuit.circuit` (and
its :func:`~wristdyn.hydraulics.circuit.spool_rates`) by hand, law by law, with the
partials of :mod:`wristdyn.hydraulics.law_derivatives`: the hydraulic half of the plant's
Jacobian (issue 13), which the mechanics' half completes through the force rows. Like
the circuit it reads a packed row (:mod:`wristdyn.hydraulics.layout`) at an offset c, takes
n and the actuator kinds from it, is compiled without numba's reference counting and
allocates nothing; with ``NUMBA_DISABLE_JIT=1`` it runs as plain Python.

Layout (n actuators, state offsets :func:`wristdyn.state.state_offsets` (n); the core
state is its first N = 6n + 1 entries: s, ṡ, z_S, the chambers' z, u, u̇):

* ``jx`` (N + n, N): row r < N is ∂(dx/dt)[r]/∂x[:N]; rows N … N + n − 1 are ∂F_i/∂x[:N],
  F_i the actuator force / torque the circuit writes at ``out[L_O_FORCE + i]`` [N], [N.m].
  The rows of s and ṡ (0 … 2n − 1) are the mechanics' and are left 0.
* ``ju`` (N + n, n): the same rows, ∂/∂cmd[j]. Only the spool rows depend on the command.

Left out: the quadratures (energies and volumes from 6n + 1 on), which nothing integrated
implicitly needs; every entry of dx/dt before them that the circuit writes is covered.
Where a law is only piecewise smooth the one-sided derivative is the one its
``_partials`` function documents (the branch the law selects at the point).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .. import state as _state_module
from .._cache import cached_njit, sources_key
from ..errors import InputShapeError
from ..state import MAX_LOG_PRESSURE
from . import circuit as _circuit_module
from . import law_derivatives as _derivatives_module
from . import laws
from . import layout as _layout_module
from .law_derivatives import (
    accumulator_compliance_partials,
    chamber_volumes_partials,
    cylinder_friction_partials,
    end_stop_partials,
    land_flows_partials,
    load_sensing_displacement_rate_partials,
    load_sensing_port_pressure_partials,
    motor_friction_partials,
    pressure_state_partials,
    pump_flow_partials,
    rate_factor_partials,
    relief_flow_partials,
    servo_spool_acceleration_partials,
    smooth_max_partials,
    solenoid_spool_rate_partials,
)
from .layout import (
    A_AREA_A,
    A_AREA_B,
    A_BETA,
    A_COULOMB,
    A_DP_T,
    A_G,
    A_K,
    A_K_EXT,
    A_K_INT,
    A_KIND,
    A_LAP,
    A_LIMIT,
    A_OMEGA,
    A_P_FRICTION,
    A_ROUND,
    A_SMOOTHING,
    A_STATIC,
    A_STOP_K,
    A_STOP_LAMBDA,
    A_STRIBECK,
    A_STROKE,
    A_SWITCHING_TIME,
    A_THRESHOLD,
    A_V0A,
    A_V0B,
    A_VALVE_KIND,
    A_VISCOUS,
    A_WALL,
    A_ZETA,
    CYLINDER,
    L_ACC_N,
    L_ACC_P0,
    L_ACC_V0,
    L_ACTUATOR,
    L_AIR,
    L_AIR_N,
    L_BULK,
    L_CAV_WIDTH,
    L_COMP_BAND,
    L_COMP_P,
    L_HAS_ACC,
    L_LINE_BETA,
    L_LINE_V,
    L_LINE_WALL,
    L_LOAD_SENSING,
    L_LS_MARGIN,
    L_LS_SMOOTHING,
    L_LS_TAU,
    L_LS_WIDTH,
    L_MAX_FLOW,
    L_N,
    L_P_ATM,
    L_P_ROUND,
    L_P_TANK,
    L_P_V,
    L_PUMP_STATE,
    L_RELIEF_K,
    L_RELIEF_P,
    N_ACTUATOR_FIELDS,
    SERVO,
)

CACHE_DEPENDENCIES = (
    Path(laws.__file__),
    Path(_derivatives_module.__file__),
    Path(_layout_module.__file__),
    Path(_state_module.__file__),
    Path(_circuit_module.__file__),
)
"""Sources whose functions or constants this module's machine code holds besides its own file."""
_flat = cached_njit(f"wristdyn-circuit-jacobian-{sources_key(CACHE_DEPENDENCIES)}", _nrt=False)
"""Allocation-free functions, without numba's reference counting, cached on disk."""


def jacobian_shape(n: int) -> tuple[int, int, int]:
    """(rows, state columns, command columns) = (7n + 1, 6n + 1, n) of the Jacobian of n actuators.

    Args:
        n: Number of actuators, >= 1.
    """
    core = _state_module.state_offsets(n).quadrature
    return core + n, core, n


@_flat
def rate_factor_and_slope(p: np.ndarray, c: int, pressure: float, series: float, wall: float) -> tuple[float, float]:
    """:func:`~.law_derivatives.rate_factor_partials` with the row's fluid: (R, dR/dp) [1], [1/Pa].

    Args:
        p: Packed row.
        c: Offset of the circuit in it.
        pressure: Absolute pressure [Pa].
        series: Series modulus of oil and wall [Pa].
        wall: Wall modulus [Pa].
    """
    return rate_factor_partials(
        pressure,
        p[c + L_P_V],
        p[c + L_CAV_WIDTH],
        series,
        wall,
        p[c + L_BULK],
        p[c + L_AIR],
        p[c + L_AIR_N],
        p[c + L_P_ATM],
    )


@_flat
def spool_rates_jacobian(p: np.ndarray, c: int, x: np.ndarray, cmd: np.ndarray, jx: np.ndarray, ju: np.ndarray) -> None:
    """The spool rows of :func:`circuit_jacobian` (of :func:`~wristdyn.hydraulics.circuit.spool_rates`).

    A servo spool: d(u)/dt = u̇ (∂/∂u̇ = 1), d(u̇)/dt = ü with ∂ü/∂u, ∂ü/∂u̇, ∂ü/∂cmd. A
    solenoid spool: d(u)/dt = u̇(u, cmd) with ∂/∂u; its u̇ row is 0. Writes only those
    entries (the caller zeroes the rest).

    Args:
        p: Packed row.
        c: Offset of the circuit in it.
        x: State.
        cmd: Spool commands (n,) [-].
        jx: ∂/∂x, layout of :func:`circuit_jacobian`.
        ju: ∂/∂cmd, same rows.
    """
    n = int(p[c + L_N])
    iu, iud = 4 * n + 1, 5 * n + 1
    for i in range(n):
        a = c + L_ACTUATOR + i * N_ACTUATOR_FIELDS
        u, ud = x[iu + i], x[iud + i]
        if p[a + A_VALVE_KIND] == SERVO:
            _, d_u, d_ud, d_cmd = servo_spool_acceleration_partials(
                u, ud, cmd[i], p[a + A_OMEGA], p[a + A_ZETA], p[a + A_LIMIT]
            )
            jx[iu + i, iud + i] = 1.0
            jx[iud + i, iu + i] = d_u
            jx[iud + i, iud + i] = d_ud
            ju[iud + i, i] = d_cmd
        else:
            _, d_u, d_cmd = solenoid_spool_rate_partials(u, cmd[i], p[a + A_THRESHOLD], p[a + A_SWITCHING_TIME])
            jx[iu + i, iu + i] = d_u
            ju[iu + i, i] = d_cmd


@_flat
def circuit_jacobian(p: np.ndarray, c: int, x: np.ndarray, cmd: np.ndarray, jx: np.ndarray, ju: np.ndarray) -> None:
    """∂/∂x and ∂/∂cmd of the circuit's dx/dt entries and actuator forces (layout: the module docstring).

    Per actuator, with the land flows Q_k and their partials, the net flows into A and B
    (Q_PA − Q_AT − q_int ∓ …), dz/dt = R(p)/V·Q_net gives ∂/∂z = (R'·Q_net/V + R/V·∂Q_net/∂p)·dp/dz
    on the diagonal and R/V·∂Q_net/∂(other pressure)·dp/dz off it, −R·Q_net/V²·dV/ds in s,
    R/V·∂Q_net/∂ṡ and R/V·∂Q_net/∂u. The supply's dz_S/dt = net_S/D with
    D = V_S/R_S + (p_S − p_v)·C_acc: ∂/∂z_S = ((∂net_S/∂p_S)/D − net_S·D'/D²)·dp_S/dz_S and
    ∂net_S/∂(x)/D for the chambers and spools. The forces p_A·A_A − p_B·A_B − p_atm·A_R −
    F_friction + F_stop (a motor's D·(p_A − p_B) − T_friction) in z, ṡ and s.

    Args:
        p: Packed row.
        c: Offset of the circuit in it.
        x: State (at least the core state, 6n + 1).
        cmd: Spool commands (n,) [-].
        jx: (at least 7n + 1, 6n + 1) output: ∂/∂x of dx/dt's core rows, then of the n forces.
        ju: (at least 7n + 1, n) output: ∂/∂cmd, same rows.
    """
    n = int(p[c + L_N])
    ips, ip, iu, jf = 2 * n, 2 * n + 1, 4 * n + 1, 6 * n + 1
    for r in range(7 * n + 1):
        for k in range(6 * n + 1):
            jx[r, k] = 0.0
        for k in range(n):
            ju[r, k] = 0.0
    spool_rates_jacobian(p, c, x, cmd, jx, ju)
    p_v, p_atm, p_t = p[c + L_P_V], p[c + L_P_ATM], p[c + L_P_TANK]
    ps, es = pressure_state_partials(x[ips], p_v, MAX_LOG_PRESSURE)
    q_supply = 0.0
    q_supply_ps = 0.0  # ∂(valve supply flow)/∂p_S
    for i in range(n):
        a = c + L_ACTUATOR + i * N_ACTUATOR_FIELDS
        ia, ib, iv = ip + 2 * i, ip + 2 * i + 1, n + i
        pa, ea = pressure_state_partials(x[ia], p_v, MAX_LOG_PRESSURE)
        pb, eb = pressure_state_partials(x[ib], p_v, MAX_LOG_PRESSURE)
        f_pa, f_at, f_pb, f_bt, u_pa, u_at, u_pb, u_bt, g_pa, g_at, g_pb, g_bt = land_flows_partials(
            x[iu + i], ps, p_t, pa, pb, p[a + A_K], p[a + A_G], p[a + A_DP_T], p[a + A_LAP], p[a + A_ROUND]
        )
        q_supply += f_pa + f_pb
        q_supply_ps += g_pa + g_pb
        # The supply row holds ∂net_S/∂x until D is known (net_S = … − Q_PA − Q_PB).
        jx[ips, ia] = g_pa * ea
        jx[ips, ib] = g_pb * eb
        jx[ips, iu + i] = -(u_pa + u_pb)
        si, vi = x[i], x[iv]
        k_int, k_ext = p[a + A_K_INT], p[a + A_K_EXT]
        q_int = k_int * (pa - pb)
        ra, ra_p = rate_factor_and_slope(p, c, pa, p[a + A_BETA], p[a + A_WALL])
        rb, rb_p = rate_factor_and_slope(p, c, pb, p[a + A_BETA], p[a + A_WALL])
        if p[a + A_KIND] == CYLINDER:
            area_a, area_b = p[a + A_AREA_A], p[a + A_AREA_B]
            va, vb, va_s, vb_s = chamber_volumes_partials(
                si, p[a + A_STROKE], area_a, area_b, p[a + A_V0A], p[a + A_V0B]
            )
            net_a = f_pa - f_at - q_int - area_a * vi
            net_b = f_pb - f_bt + q_int - k_ext * (pb - p_atm) + area_b * vi
            leak_a, leak_b = k_int, k_int + k_ext  # −∂(leakage out of A, of B)/∂(own pressure)
            disp_a, disp_b = -area_a, area_b  # ∂net/∂ṡ
            seal = laws.SealFriction(
                p[a + A_COULOMB],
                p[a + A_STATIC],
                p[a + A_STRIBECK],
                p[a + A_VISCOUS],
                p[a + A_SMOOTHING],
                p[a + A_P_FRICTION],
            )
            _, fric_v, fric_pa, fric_pb = cylinder_friction_partials(vi, pa, pb, area_a, area_b, seal)
            _, stop_s, stop_v = end_stop_partials(si, vi, p[a + A_STROKE], p[a + A_STOP_K], p[a + A_STOP_LAMBDA])
            jx[jf + i, ia] = (area_a - fric_pa) * ea
            jx[jf + i, ib] = (-area_b - fric_pb) * eb
            jx[jf + i, iv] = stop_v - fric_v
            jx[jf + i, i] = stop_s
        else:
            disp = p[a + A_AREA_A]
            va, vb, va_s, vb_s = p[a + A_V0A], p[a + A_V0B], 0.0, 0.0
            net_a = f_pa - f_at - q_int - k_ext * (pa - p_atm) - disp * vi
            net_b = f_pb - f_bt + q_int - k_ext * (pb - p_atm) + disp * vi
            leak_a = leak_b = k_int + k_ext
            disp_a, disp_b = -disp, disp
            _, fric_v = motor_friction_partials(vi, p[a + A_COULOMB], p[a + A_VISCOUS], p[a + A_SMOOTHING])
            jx[jf + i, ia] = disp * ea
            jx[jf + i, ib] = -disp * eb
            jx[jf + i, iv] = -fric_v
        ka, kb = ra / va, rb / vb
        jx[ia, i] = -ka * net_a / va * va_s
        jx[ia, iv] = ka * disp_a
        jx[ia, ips] = ka * g_pa * es
        jx[ia, ia] = (ra_p * net_a / va - ka * (g_pa + g_at + leak_a)) * ea
        jx[ia, ib] = ka * k_int * eb
        jx[ia, iu + i] = ka * (u_pa - u_at)
        jx[ib, i] = -kb * net_b / vb * vb_s
        jx[ib, iv] = kb * disp_b
        jx[ib, ips] = kb * g_pb * es
        jx[ib, ia] = kb * k_int * ea
        jx[ib, ib] = (rb_p * net_b / vb - kb * (g_pb + g_bt + leak_b)) * eb
        jx[ib, iu + i] = kb * (u_pb - u_bt)
    if p[c + L_LOAD_SENSING] == 0.0:
        q_pump, pump_p = pump_flow_partials(
            ps, p[c + L_MAX_FLOW], p[c + L_COMP_P], p[c + L_COMP_BAND], p[c + L_P_ROUND]
        )
    else:  # Q_max·ε: the displacement is a state of its own (pump_jacobian)
        q_pump, pump_p = p[c + L_MAX_FLOW] * x[int(p[c + L_PUMP_STATE])], 0.0
    q_relief, relief_p = relief_flow_partials(ps, p[c + L_RELIEF_P], p[c + L_RELIEF_K], p[c + L_P_ROUND])
    factor, factor_p = rate_factor_and_slope(p, c, ps, p[c + L_LINE_BETA], p[c + L_LINE_WALL])
    acc = acc_p = 0.0
    if p[c + L_HAS_ACC] != 0.0:
        acc, acc_p = accumulator_compliance_partials(ps, p[c + L_ACC_V0], p[c + L_ACC_P0], p[c + L_ACC_N])
    net_s = q_pump - q_relief - q_supply
    line_v = p[c + L_LINE_V]
    den = line_v / factor + (ps - p_v) * acc
    den_p = -line_v * factor_p / (factor * factor) + acc + (ps - p_v) * acc_p
    for i in range(n):
        jx[ips, ip + 2 * i] /= den
        jx[ips, ip + 2 * i + 1] /= den
        jx[ips, iu + i] /= den
    jx[ips, ips] = ((pump_p - relief_p - q_supply_ps) / den - net_s * den_p / (den * den)) * es


@_flat
def _supply_denominator(p: np.ndarray, c: int, ps: float) -> float:
    """D = V_S/R_S + (p_S − p_v)·C_acc of the supply's dz_S/dt = net_S/D [m^3] (as the circuit forms it)."""
    factor, _ = rate_factor_and_slope(p, c, ps, p[c + L_LINE_BETA], p[c + L_LINE_WALL])
    acc = 0.0
    if p[c + L_HAS_ACC] != 0.0:
        acc, _ = accumulator_compliance_partials(ps, p[c + L_ACC_V0], p[c + L_ACC_P0], p[c + L_ACC_N])
    return p[c + L_LINE_V] / factor + (ps - p[c + L_P_V]) * acc


@_flat
def pump_jacobian(p: np.ndarray, c: int, x: np.ndarray, row: np.ndarray, column: np.ndarray) -> None:
    """The load-sensing pump's row and column of the Jacobian (the displacement ε is outside the core).

    row[:N] = ∂(dε/dt)/∂x[:N] (through p_S and, via the load pressure, the chambers and
    spools), row[N] = ∂(dε/dt)/∂ε = −1/τ; column[:N] = ∂(dx/dt)[:N]/∂ε, whose one nonzero is the
    supply's Q_max/D; N = 6n + 1. The forces do not depend on ε. The load pressure's slopes
    follow the pairwise smooth maximum forward (:func:`~wristdyn.hydraulics.circuit.load_pressure`).
    Zeros without a load-sensing pump.

    Args:
        p: Packed row.
        c: Offset of the circuit in it.
        x: State (the full state, with ε).
        row: (at least 6n + 2,) output.
        column: (at least 6n + 1,) output.
    """
    n = int(p[c + L_N])
    core = 6 * n + 1
    for k in range(core + 1):
        row[k] = 0.0
    for k in range(core):
        column[k] = 0.0
    if p[c + L_LOAD_SENSING] == 0.0:
        return
    ips, ip, iu = 2 * n, 2 * n + 1, 4 * n + 1
    p_v, p_t = p[c + L_P_V], p[c + L_P_TANK]
    width, smoothing = p[c + L_LS_WIDTH], p[c + L_LS_SMOOTHING]
    p_load = p_t
    for i in range(n):  # row holds ∂p_LS/∂x of the maximum so far
        ia, ib = ip + 2 * i, ip + 2 * i + 1
        pa, ea = pressure_state_partials(x[ia], p_v, MAX_LOG_PRESSURE)
        pb, eb = pressure_state_partials(x[ib], p_v, MAX_LOG_PRESSURE)
        port, d_u, d_a, d_b = load_sensing_port_pressure_partials(x[iu + i], pa, pb, p_t, width)
        p_load, w_old, w_new = smooth_max_partials(p_load, port, smoothing)
        for j in range(i):
            row[ip + 2 * j] *= w_old
            row[ip + 2 * j + 1] *= w_old
            row[iu + j] *= w_old
        row[ia] = w_new * d_a * ea
        row[ib] = w_new * d_b * eb
        row[iu + i] = w_new * d_u
    ps, es = pressure_state_partials(x[ips], p_v, MAX_LOG_PRESSURE)
    _, d_eps, d_ps, d_load = load_sensing_displacement_rate_partials(
        x[int(p[c + L_PUMP_STATE])],
        ps,
        p_load,
        p[c + L_LS_MARGIN],
        p[c + L_COMP_P],
        p[c + L_COMP_BAND],
        p[c + L_P_ROUND],
        p[c + L_LS_TAU],
    )
    for i in range(n):
        row[ip + 2 * i] *= d_load
        row[ip + 2 * i + 1] *= d_load
        row[iu + i] *= d_load
    row[ips] = d_ps * es
    row[core] = d_eps
    column[ips] = p[c + L_MAX_FLOW] / _supply_denominator(p, c, ps)


def hydraulic_jacobian(
    row: np.ndarray, x: np.ndarray, cmd: np.ndarray, offset: int = 0
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`circuit_jacobian` into new arrays: (jx (7n + 1, 6n + 1), ju (7n + 1, n)).

    Args:
        row: Packed row (:func:`wristdyn.hydraulics.layout.pack_circuit`).
        x: State (at least the core state of n actuators, 6n + 1 entries).
        cmd: Spool commands (n,) [-].
        offset: Offset of the circuit in the row.

    Raises:
        InputShapeError: If x or cmd does not fit the circuit's n actuators.
    """
    n = int(row[offset + L_N])
    rows, columns, inputs = jacobian_shape(n)
    x = np.ascontiguousarray(x, dtype=float)
    cmd = np.ascontiguousarray(cmd, dtype=float)
    if x.ndim != 1 or x.shape[0] < columns:
        raise InputShapeError("x", x.shape, f"({columns},) or longer for {n} actuators")
    if cmd.shape != (n,):
        raise InputShapeError("cmd", cmd.shape, f"({n},)")
    jx = np.zeros((rows, columns))
    ju = np.zeros((rows, inputs))
    circuit_jacobian(row, offset, x, cmd, jx, ju)
    return jx, ju

"""The circuit's node equations, written once: valves → flows → chamber rates → forces → loss integrands.

:func:`circuit` is the hydraulic half of the right-hand side of both engines: the
compiled one (:func:`wristdyn.sim.rhs._rhs`) calls it and adds the mechanics from the
generated kernels; the Python one (:meth:`wristdyn.sim.plant.Plant.rhs`) calls the same
compiled function once per evaluation and adds the mechanics from Pinocchio. The
equilibrium (:mod:`wristdyn.hydraulics.equilibrium`) solves on it alone.

It reads a packed row (:mod:`wristdyn.hydraulics.layout`) at an offset c; the number
of actuators n and their kinds come from the row, the state layout from
:func:`wristdyn.state.state_offsets` (n). Pressures are states z = ln(p − p_v). One
flat function with scalar locals, compiled without numba's reference counting and
allocating nothing: nested calls that pass arrays cost more than its arithmetic.
With ``NUMBA_DISABLE_JIT=1`` it runs as the plain Python it is written in.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .. import state as _state_module
from .._cache import cached_njit, sources_key
from ..state import MAX_LOG_PRESSURE
from . import laws
from . import layout as _layout_module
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
    A_O_START,
    A_OMEGA,
    A_P_FRICTION,
    A_ROD_AREA,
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
    L_O_FORCE,
    L_O_SUPPLY,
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

CACHE_DEPENDENCIES = (Path(laws.__file__), Path(_layout_module.__file__), Path(_state_module.__file__))
"""Sources whose functions or constants this module's machine code holds besides its own file."""
_flat = cached_njit(f"wristdyn-circuit-{sources_key(CACHE_DEPENDENCIES)}", _nrt=False)
"""Allocation-free functions, without numba's reference counting, cached on disk."""
_inlined = cached_njit(f"wristdyn-circuit-{sources_key(CACHE_DEPENDENCIES)}", _nrt=False, inline="always")
"""The same, inlined into compiled callers by numba (the rhs, the spool rates, the rate factor: the compiled rhs
then costs what it did before the circuit was shared, 440 ns against 437-444 ns; as calls 463 ns)."""


@_flat
def pressure(p: np.ndarray, c: int, z: float) -> float:
    """The absolute pressure [Pa] of a pressure state z = ln(p − p_v) (capped at ``MAX_LOG_PRESSURE``).

    Args:
        p: Packed row.
        c: Offset of the circuit in it.
        z: The state [ln(Pa)].
    """
    return p[c + L_P_V] + math.exp(min(z, MAX_LOG_PRESSURE))


@_inlined
def rate_factor(p: np.ndarray, c: int, pressure: float, series: float, wall: float) -> float:
    """laws.rate_factor with the row's fluid: dz/dt = factor·Q/V for a container of this wall [1/Pa·Pa].

    Args:
        p: Packed row.
        c: Offset of the circuit in it.
        pressure: Absolute pressure [Pa].
        series: Series modulus of oil and wall [Pa].
        wall: Wall modulus [Pa].
    """
    return laws.rate_factor(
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
def chamber_volumes(p: np.ndarray, a: int, s: float) -> tuple[float, float]:
    """Volumes (V_A, V_B) [m^3] of the actuator block at a, at coordinate s (a motor's are constant).

    Args:
        p: Packed row.
        a: Offset of the actuator block.
        s: Its coordinate [m] or [rad].
    """
    if p[a + A_KIND] == CYLINDER:
        return laws.chamber_volumes(s, p[a + A_STROKE], p[a + A_AREA_A], p[a + A_AREA_B], p[a + A_V0A], p[a + A_V0B])
    return p[a + A_V0A], p[a + A_V0B]


@_inlined
def spool_rates(p: np.ndarray, c: int, x: np.ndarray, cmd: np.ndarray, dx: np.ndarray) -> None:
    """The spool entries of dx/dt: the only ones that depend on the command.

    Args:
        p: Packed row.
        c: Offset of the circuit in it.
        x: State.
        cmd: Spool commands (n,) [-].
        dx: dx/dt, whose spool and spool-rate entries are written.
    """
    n = int(p[c + L_N])
    iu, iud = 4 * n + 1, 5 * n + 1
    for i in range(n):
        a = c + L_ACTUATOR + i * N_ACTUATOR_FIELDS
        u, ud = x[iu + i], x[iud + i]
        if p[a + A_VALVE_KIND] == SERVO:
            dx[iu + i] = ud
            dx[iud + i] = laws.servo_spool_acceleration(u, ud, cmd[i], p[a + A_OMEGA], p[a + A_ZETA], p[a + A_LIMIT])
        else:
            dx[iu + i] = laws.solenoid_spool_rate(u, cmd[i], p[a + A_THRESHOLD], p[a + A_SWITCHING_TIME])
            dx[iud + i] = 0.0


@_inlined
def load_pressure(p: np.ndarray, c: int, x: np.ndarray) -> float:
    """The load-sensing signal p_LS [Pa]: the smooth maximum of tank pressure and every valve's LS port.

    Each valve's LS port passes on the working port its spool feeds
    (:func:`.laws.load_sensing_port_pressure`); the shuttle network takes the highest
    (:func:`.laws.smooth_max`, pairwise from p_T). Meaningful for a row with a load-sensing pump.

    Args:
        p: Packed row.
        c: Offset of the circuit in it.
        x: State.
    """
    n = int(p[c + L_N])
    p_v, p_t = p[c + L_P_V], p[c + L_P_TANK]
    width, smoothing = p[c + L_LS_WIDTH], p[c + L_LS_SMOOTHING]
    ip, iu = 2 * n + 1, 4 * n + 1
    p_load = p_t
    for i in range(n):
        pa = p_v + math.exp(min(x[ip + 2 * i], MAX_LOG_PRESSURE))
        pb = p_v + math.exp(min(x[ip + 2 * i + 1], MAX_LOG_PRESSURE))
        port = laws.load_sensing_port_pressure(x[iu + i], pa, pb, p_t, width)
        p_load = laws.smooth_max(p_load, port, smoothing)
    return p_load


@_inlined
def pump_displacement_target(p: np.ndarray, c: int, x: np.ndarray, ps: float) -> float:
    """A load-sensing pump's displacement target [-] at supply pressure ps and the state's load pressure.

    :func:`.laws.load_sensing_displacement_target` at :func:`load_pressure`: the displacement at rest.

    Args:
        p: Packed row (with a load-sensing pump).
        c: Offset of the circuit in it.
        x: State.
        ps: Supply pressure [Pa].
    """
    return laws.load_sensing_displacement_target(
        ps,
        load_pressure(p, c, x),
        p[c + L_LS_MARGIN],
        p[c + L_COMP_P],
        p[c + L_COMP_BAND],
        p[c + L_P_ROUND],
    )


@_inlined
def pump_delivery(p: np.ndarray, c: int, x: np.ndarray, ps: float, dx: np.ndarray) -> float:
    """The pump's flow [m^3/s] at supply pressure ps; with a load-sensing pump also dε/dt into dx.

    A constant-pressure pump: :func:`.laws.pump_flow` (static). A load-sensing pump:
    Q_max·ε with ε its displacement state, which follows
    :func:`.laws.load_sensing_displacement_rate` at the load pressure :func:`load_pressure`.

    Args:
        p: Packed row.
        c: Offset of the circuit in it.
        x: State.
        ps: Supply pressure [Pa].
        dx: dx/dt, whose displacement entry is written (load sensing only).
    """
    if p[c + L_LOAD_SENSING] == 0.0:
        return laws.pump_flow(ps, p[c + L_MAX_FLOW], p[c + L_COMP_P], p[c + L_COMP_BAND], p[c + L_P_ROUND])
    ie = int(p[c + L_PUMP_STATE])
    eps = x[ie]
    dx[ie] = laws.load_sensing_displacement_rate(
        eps,
        ps,
        load_pressure(p, c, x),
        p[c + L_LS_MARGIN],
        p[c + L_COMP_P],
        p[c + L_COMP_BAND],
        p[c + L_P_ROUND],
        p[c + L_LS_TAU],
    )
    return p[c + L_MAX_FLOW] * eps


@_inlined
def circuit(
    p: np.ndarray, c: int, x: np.ndarray, cmd: np.ndarray, dx: np.ndarray, out: np.ndarray, record: bool
) -> None:
    """The hydraulic entries of dx/dt, the actuator forces and (with record) the algebraic outputs.

    Writes into dx: the spools (:func:`spool_rates`), the supply and chamber pressure
    states, and the quadratures except the mechanics' share: ``friction_loss`` holds the
    actuators' friction only (the caller adds the joint damping's power) and
    ``external_work`` is left to the caller. Writes the actuator forces / torques
    (hydraulic force − friction + end stop) [N], [N.m] into out at the row's
    ``L_O_FORCE`` always, and with ``record`` every other output of the circuit
    (:func:`wristdyn.state.output_offsets`; for the wrist :data:`wristdyn.state.OUTPUT_NAMES`
    up to the forces). With a load-sensing pump it writes the displacement's rate too
    (:func:`pump_delivery`). The accelerations are the mechanics'.

    Args:
        p: Packed row.
        c: Offset of the circuit in it.
        x: State (:func:`wristdyn.state.state_offsets` (n).length,).
        cmd: Spool commands (n,) [-].
        dx: dx/dt, written as above.
        out: Outputs, written as above.
        record: Fill the outputs besides the forces.
    """
    n = int(p[c + L_N])
    ips, ip, q0 = 2 * n, 2 * n + 1, 6 * n + 1
    iu = 4 * n + 1
    p_v = p[c + L_P_V]
    ps = p_v + math.exp(min(x[ips], MAX_LOG_PRESSURE))
    p_atm, p_t = p[c + L_P_ATM], p[c + L_P_TANK]
    o_force = int(p[c + L_O_FORCE])
    spool_rates(p, c, x, cmd, dx)
    q_supply = 0.0
    to_tank = 0.0
    throttle = leak = friction_loss = stop_loss = compression = 0.0
    ext_leak_vol = compression_vol = 0.0
    stop_energy = 0.0
    for i in range(n):
        a = c + L_ACTUATOR + i * N_ACTUATOR_FIELDS
        u = x[iu + i]
        pa = p_v + math.exp(min(x[ip + 2 * i], MAX_LOG_PRESSURE))
        pb = p_v + math.exp(min(x[ip + 2 * i + 1], MAX_LOG_PRESSURE))
        f_pa, f_at, f_pb, f_bt = laws.land_flows(
            u, ps, p_t, pa, pb, p[a + A_K], p[a + A_G], p[a + A_DP_T], p[a + A_LAP], p[a + A_ROUND]
        )
        q_supply += f_pa + f_pb
        to_tank += f_at + f_bt
        throttle += (ps - pa) * f_pa + (pa - p_t) * f_at + (ps - pb) * f_pb + (pb - p_t) * f_bt
        si, vi = x[i], x[n + i]
        q_int = p[a + A_K_INT] * (pa - pb)
        beta_w, wall = p[a + A_BETA], p[a + A_WALL]
        o = int(p[a + A_O_START])
        if p[a + A_KIND] == CYLINDER:
            area_a, area_b = p[a + A_AREA_A], p[a + A_AREA_B]
            va, vb = laws.chamber_volumes(si, p[a + A_STROKE], area_a, area_b, p[a + A_V0A], p[a + A_V0B])
            q_ext = p[a + A_K_EXT] * (pb - p_atm)
            net_a = f_pa - f_at - q_int - area_a * vi
            net_b = f_pb - f_bt + q_int - q_ext + area_b * vi
            dx[ip + 2 * i] = rate_factor(p, c, pa, beta_w, wall) / va * net_a
            dx[ip + 2 * i + 1] = rate_factor(p, c, pb, beta_w, wall) / vb * net_b
            f_hyd = pa * area_a - pb * area_b - p_atm * p[a + A_ROD_AREA]
            seal = laws.SealFriction(
                p[a + A_COULOMB],
                p[a + A_STATIC],
                p[a + A_STRIBECK],
                p[a + A_VISCOUS],
                p[a + A_SMOOTHING],
                p[a + A_P_FRICTION],
            )
            f_fric = laws.cylinder_friction(vi, pa, pb, area_a, area_b, seal)
            f_stop, e_stop, p_stop = laws.end_stop(si, vi, p[a + A_STROKE], p[a + A_STOP_K], p[a + A_STOP_LAMBDA])
            out[o_force + i] = f_hyd - f_fric + f_stop
            leak += (pa - pb) * q_int + (pb - p_atm) * q_ext
            friction_loss += f_fric * vi
            stop_loss += p_stop
            stop_energy += e_stop
            ext_leak_vol += q_ext
            if record:
                out[o] = net_a
                out[o + 1] = net_b
                out[o + 2] = f_hyd
                out[o + 3] = f_fric
                out[o + 4] = f_stop
                out[o + 5] = f_pa - f_at
                out[o + 6] = f_pb - f_bt
        else:
            disp = p[a + A_AREA_A]
            q_disp = disp * vi
            k_ext = p[a + A_K_EXT]
            q_ea = k_ext * (pa - p_atm)
            q_eb = k_ext * (pb - p_atm)
            net_a = f_pa - f_at - q_int - q_ea - q_disp
            net_b = f_pb - f_bt + q_int - q_eb + q_disp
            dx[ip + 2 * i] = rate_factor(p, c, pa, beta_w, wall) / p[a + A_V0A] * net_a
            dx[ip + 2 * i + 1] = rate_factor(p, c, pb, beta_w, wall) / p[a + A_V0B] * net_b
            t_hyd = disp * (pa - pb)
            t_fric = laws.motor_friction(vi, p[a + A_COULOMB], p[a + A_VISCOUS], p[a + A_SMOOTHING])
            out[o_force + i] = t_hyd - t_fric
            leak += (pa - pb) * q_int + (pa - p_atm) * q_ea + (pb - p_atm) * q_eb
            friction_loss += t_fric * vi
            ext_leak_vol += q_ea + q_eb
            if record:
                out[o] = net_a
                out[o + 1] = net_b
                out[o + 2] = t_hyd
                out[o + 3] = t_fric
                out[o + 4] = f_pa - f_at
                out[o + 5] = f_pb - f_bt
        compression += (pa - p_atm) * net_a + (pb - p_atm) * net_b
        compression_vol += net_a + net_b
    q_pump = pump_delivery(p, c, x, ps, dx)
    q_relief = laws.relief_flow(ps, p[c + L_RELIEF_P], p[c + L_RELIEF_K], p[c + L_P_ROUND])
    factor = rate_factor(p, c, ps, p[c + L_LINE_BETA], p[c + L_LINE_WALL])
    acc = 0.0
    if p[c + L_HAS_ACC] != 0.0:
        acc = laws.accumulator_compliance(ps, p[c + L_ACC_V0], p[c + L_ACC_P0], p[c + L_ACC_N])
    net_s = q_pump - q_relief - q_supply
    line_v = p[c + L_LINE_V]
    dzs = net_s / (line_v / factor + (ps - p_v) * acc)
    dx[ips] = dzs
    line_flow = line_v * dzs / factor  # V·ṗ/β of the line
    compression += (ps - p_atm) * line_flow
    compression_vol += line_flow
    dx[q0 + 0] = (ps - p_atm) * q_pump
    dx[q0 + 1] = (ps - p_t) * q_relief
    dx[q0 + 2] = throttle
    dx[q0 + 3] = (p_t - p_atm) * (to_tank + q_relief)
    dx[q0 + 4] = leak
    dx[q0 + 5] = friction_loss
    dx[q0 + 6] = stop_loss
    dx[q0 + 7] = compression
    dx[q0 + 9] = q_pump
    dx[q0 + 10] = q_relief
    dx[q0 + 11] = to_tank
    dx[q0 + 12] = ext_leak_vol
    dx[q0 + 13] = compression_vol
    if record:
        o = int(p[c + L_O_SUPPLY])
        out[o] = net_s
        out[o + 1] = q_pump
        out[o + 2] = q_relief
        out[o + 3] = q_supply
        out[o + 4] = to_tank
        out[o + 5] = stop_energy


@_flat
def stored_volume(p: np.ndarray, c: int, x: np.ndarray) -> tuple[float, float]:
    """The geometric volume [m^3] (Σ cylinder chambers at their strokes + accumulator oil) and the gas energy [J].

    The state functions of the oil-volume and energy balances that the circuit holds
    (the accumulator gas energy is booked against ambient pressure; 0 without one).

    Args:
        p: Packed row.
        c: Offset of the circuit in it.
        x: State.
    """
    n = int(p[c + L_N])
    total = 0.0
    for i in range(n):
        a = c + L_ACTUATOR + i * N_ACTUATOR_FIELDS
        if p[a + A_KIND] == CYLINDER:
            va, vb = chamber_volumes(p, a, x[i])
            total += va + vb
    gas = 0.0
    if p[c + L_HAS_ACC] != 0.0:
        ps = pressure(p, c, x[2 * n])
        v0, p0, n_gas = p[c + L_ACC_V0], p[c + L_ACC_P0], p[c + L_ACC_N]
        gas = laws.accumulator_gas_energy(ps, v0, p0, n_gas, p[c + L_P_ATM])
        total += laws.accumulator_oil_volume(ps, v0, p0, n_gas)
    return total, gas

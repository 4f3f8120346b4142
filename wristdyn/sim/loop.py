"""The compiled closed loop: sensors, PID with feedforward, records, equilibrium, one control period.

One control period is :func:`_advance`, shared by the compiled loop :func:`_run_core` and the driver
(:mod:`wristdyn.sim.driver`).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from ..hydraulics import laws
from ..hydraulics.circuit import stored_volume
from ..hydraulics.equilibrium import EQ_FAILED, EQ_INFEASIBLE, EQ_OK, solve_equilibrium
from ..hydraulics.layout import L_O_SUPPLY, L_P_V
from ..model import compiled_dynamics as fast
from ..state import MAX_LOG_PRESSURE, O_NET_SUPPLY, O_RELIEF_FLOW, O_STOP_ENERGY, O_SUPPLY_FLOW
from .base_motion import _base_energies
from .engine_cache import _flat, _jit
from .integrators import _dopri_interval, _rk4_interval
from .mechanics import (
    W_QD,
    W_RHS,
    W_S,
    _actuator_terms,
    _copy,
    _linkage,
    _make_data,
    _make_work,
    _required_forces,
    _stroke_of_angle,
    _Work,
)
from .packing import (
    AC_KIND,
    AC_LINKAGE,
    AC_O_FLOW,
    ERR_COMMAND,
    ERR_EQ_FAILED,
    ERR_EQ_INFEASIBLE,
    ERR_NOISE_EXHAUSTED,
    FS_INFO,
    FS_P_MIN,
    FS_STEP,
    FS_TIME,
    G_CAV_THRESHOLD,
    G_CIRCUIT,
    G_HAS_BASE,
    G_PAYLOAD,
    I_ACTUATOR,
    I_AUX_ENERGY,
    I_AUX_FLOW,
    I_N_ACTUATORS,
    I_N_OUTPUTS,
    I_O_FORCE,
    I_TOOL_FRAME,
    INTEGRATOR_DOPRI5,
    INTEGRATOR_RK4,
    INTEGRATOR_ROSENBROCK,
    K_AXIS,
    K_FEEDFORWARD,
    K_FF_PATM,
    K_FF_PAYLOAD,
    K_FF_PS,
    K_FF_PT,
    K_FF_PV,
    KIND_LINKAGE,
    N_ACTUATOR_INTS,
    N_AXIS_FIELDS,
    OK,
    R_INTEGRATOR,
    R_N_BASE,
    R_OPEN_LOOP,
    R_PER_CONTROL,
    R_PER_SAMPLE,
    RF_BASE,
    RF_H0,
    ST_CAVITATION,
    ST_CODE,
    ST_NOISE,
    ST_RECORDS,
    X_FF_AA,
    X_FF_AB,
    X_FF_AR,
    X_FF_DAMPING,
    X_FF_K,
    X_FF_LAP,
    X_FF_ROUND,
    X_KD,
    X_KI,
    X_KP,
    X_LIMIT,
    X_LOWER,
    X_NOISE,
    X_OMEGA_D,
    X_RATE,
    X_RESOLUTION,
    X_UPPER,
)
from .rhs import _joint_state, _rhs
from .rosenbrock import _rosenbrock_interval, _switching_interval
from .run_data import (
    D_CAVITATING,
    D_NEXT,
    D_SENSORS,
    D_VALID,
    RS_FORCE,
    DriverRecords,
    DriverRun,
    DriverState,
    PlantData,
    RunInputs,
)


# --- sensors and controller ------------------------------------------------------------------------
@_flat
def _measure(
    kp: np.ndarray, ss: np.ndarray, t: float, q: np.ndarray, noise: np.ndarray, stats: np.ndarray, out: np.ndarray
) -> int:
    """AngleSensors.measure of n = q.shape[0] channels; ss = (held (n), next sample index (n), t_last).

    The noise is consumed from stats[ST_NOISE], channel by channel in axis order.
    """
    n = q.shape[0]
    ss[2 * n] = t
    for i in range(n):
        o = K_AXIS + i * N_AXIS_FIELDS
        rate = kp[o + X_RATE]
        take = False
        if math.isinf(rate):
            take = True
        else:
            position = t * rate
            if position >= ss[n + i] - 1e-6:
                take = True
                ss[n + i] = math.floor(position + 1e-6) + 1.0
        if take:
            resolution = kp[o + X_RESOLUTION]
            value = q[i]
            y = value if resolution == 0.0 else np.rint(value / resolution) * resolution
            std = kp[o + X_NOISE]
            if std > 0.0:
                cursor = stats[ST_NOISE]
                if cursor >= noise.shape[0]:
                    return ERR_NOISE_EXHAUSTED
                y += std * noise[cursor]
                stats[ST_NOISE] = cursor + 1
            ss[i] = y
    for i in range(n):
        out[i] = ss[i]
    return OK


@_flat
def _sensor_reset(ss: np.ndarray) -> None:
    """AngleSensors.reset of ss = (held (n), next sample index (n), t_last) (the noise restarts with the array)."""
    n = (ss.shape[0] - 1) // 2
    for i in range(n):
        ss[i] = 0.0
        ss[n + i] = -math.inf
    ss[2 * n] = -math.inf


@_flat
def _pid_reset(kp: np.ndarray, cs: np.ndarray, t: float, q: np.ndarray, u0: np.ndarray) -> None:
    """PIDController.reset(t, q, initial_command=u0) of n = q.shape[0] axes.

    cs = (t_last, q_prev (n), rate (n), integral (n), bias (n)).
    """
    n = q.shape[0]
    cs[0] = t
    for i in range(n):
        o = K_AXIS + i * N_AXIS_FIELDS
        cs[1 + i] = q[i]
        cs[1 + n + i] = 0.0
        limit = kp[o + X_LIMIT]
        u = min(max(u0[i], -limit), limit)
        ki = kp[o + X_KI]
        cs[1 + 2 * n + i] = u / ki if ki > 0.0 else 0.0
        cs[1 + 3 * n + i] = 0.0 if ki > 0.0 else u


@_flat
def _feedforward_command(kp: np.ndarray, axis: int, force: float, velocity: float) -> float:
    """HydraulicParameters.feedforward_command(axis, force, velocity) with the controller's circuit."""
    fo = K_AXIS + axis * N_AXIS_FIELDS
    pressures = laws.FeedforwardPressures(kp[K_FF_PS], kp[K_FF_PT], kp[K_FF_PATM], kp[K_FF_PV])
    actuator = laws.FeedforwardActuator(
        kp[fo + X_FF_K], kp[fo + X_FF_AA], kp[fo + X_FF_AB], kp[fo + X_FF_AR], kp[fo + X_FF_LAP], kp[fo + X_FF_ROUND]
    )
    return laws.feedforward_command(force, velocity, pressures, actuator)


@_flat
def _feedforward(
    dyn: Callable[..., None],
    dynp: Callable[..., None],
    p: np.ndarray,
    ip: np.ndarray,
    kp: np.ndarray,
    ref: np.ndarray,
    wk: _Work,
    u_ff: np.ndarray,
) -> None:
    """PIDController.feedforward_command of a reference row (q (n), q̇ (n), q̈ (n)) into u_ff."""
    sd, vec = wk.sd, wk.vec
    s, ratio, sdd = vec[W_S], vec[W_QD], vec[W_RHS]
    n = ip[I_N_ACTUATORS]
    for i in range(n):
        q_ref = ref[i]
        o = K_AXIS + i * N_AXIS_FIELDS
        q = min(max(q_ref, kp[o + X_LOWER]), kp[o + X_UPPER])
        moving = q == q_ref
        qd = ref[n + i] if moving else 0.0
        qdd = ref[2 * n + i] if moving else 0.0
        b = I_ACTUATOR + i * N_ACTUATOR_INTS
        if ip[b + AC_KIND] == KIND_LINKAGE:
            co = ip[b + AC_LINKAGE]
            si = _stroke_of_angle(p, co, q)
            _, d, dd, _, _, _ = _linkage(p, co, si)
        else:
            si, d, dd = q, 1.0, 0.0
        v = qd / d
        s[i] = si
        sd[i] = v
        ratio[i] = d
        sdd[i] = (qdd - dd * v * v) / d
    _actuator_terms(dyn, dynp, p, ip, s, kp[K_FF_PAYLOAD], wk)
    m_s, b_s = wk.m_s, wk.b_s
    for i in range(n):
        v = sd[i]
        d = ratio[i]
        force = 0.0
        for c in range(n):
            force += m_s[i, c] * sdd[c]
        force = force + b_s[i] + d * kp[K_AXIS + i * N_AXIS_FIELDS + X_FF_DAMPING] * d * v
        u_ff[i] = _feedforward_command(kp, i, force, v)


@_flat
def _pid_update(
    pd: PlantData,
    kp: np.ndarray,
    cs: np.ndarray,
    t: float,
    q: np.ndarray,
    ref: np.ndarray,
    wk: _Work,
    u_ff: np.ndarray,
    out: np.ndarray,
) -> None:
    """PIDController.update(t, q, reference row) of n = q.shape[0] axes into out; u_ff receives the feedforward part."""
    n = q.shape[0]
    dt = t - cs[0]
    if kp[K_FEEDFORWARD] != 0.0:
        _feedforward(pd.dyn, pd.dynp, pd.p, pd.ip, kp, ref, wk, u_ff)
    else:
        for i in range(n):
            u_ff[i] = 0.0
    rate, integral, bias = 1 + n, 1 + 2 * n, 1 + 3 * n  # cs's blocks (see _pid_reset)
    for i in range(n):
        o = K_AXIS + i * N_AXIS_FIELDS
        if dt > 0.0:
            a = math.exp(-kp[o + X_OMEGA_D] * dt)
            cs[rate + i] = a * cs[rate + i] + (1.0 - a) * (q[i] - cs[1 + i]) / dt
        error = ref[i] - q[i]
        u_pd = kp[o + X_KP] * error - kp[o + X_KD] * cs[rate + i] + u_ff[i] + cs[bias + i]
        candidate = cs[integral + i] + error * dt
        ki = kp[o + X_KI]
        limit = kp[o + X_LIMIT]
        u_candidate = u_pd + ki * candidate
        winding = abs(u_candidate) > limit and error * u_candidate > 0.0
        if not winding:
            cs[integral + i] = candidate
        out[i] = min(max(u_pd + ki * cs[integral + i], -limit), limit)
        cs[1 + i] = q[i]
    cs[0] = t


_SUPPLY_FLOW = O_SUPPLY_FLOW - O_NET_SUPPLY
_RELIEF_FLOW = O_RELIEF_FLOW - O_NET_SUPPLY
_STOP_ENERGY = O_STOP_ENERGY - O_NET_SUPPLY
"""Where the pump flow, relief flow and stop springs' energy are among the supply outputs (any n)."""


# --- records, equilibrium, the run ---------------------------------------------------------------------
@_flat
def _record(
    pd: PlantData,
    cm: fast.CompiledModel,
    rec: DriverRecords,
    st: DriverState,
    j: int,
    k: int,
    tk: float,
    dx: np.ndarray,
    evaluate: bool,
) -> None:
    """simulate()'s record(): the state st.x, the command st.cmd and the algebraic channels at sample j (base k).

    With ``evaluate``, rhs(x, cmd) is evaluated into dx (outputs into st.out, M_s and y into
    st.wk); without, st.out and st.wk must already describe x (the last stage of the interval
    that ended at x): the outputs do not depend on the command.
    """
    p, ip = pd.p, pd.ip
    x, cmd, out, wk, data = st.x, st.cmd, st.out, st.wk, st.data
    rec_k, rec_x, rec_cmd, rec_aux = rec.rec_k, rec.rec_x, rec.rec_cmd, rec.rec_aux
    if evaluate:
        _rhs(pd, tk, x, cmd, dx, out, True, wk)
    rec_k[j] = k
    for m in range(x.shape[0]):
        rec_x[j, m] = x[m]
    n = ip[I_N_ACTUATORS]
    for i in range(n):
        rec_cmd[j, i] = cmd[i]
    aux = rec_aux[j]
    # The channels of wristdyn.state.aux_offsets(n): q (n), q̇ (n), forces (n), flows, energies, swept volume.
    _joint_state(p, ip, x, aux[0:n], aux[n : 2 * n])
    o_force = ip[I_O_FORCE]
    for i in range(n):
        aux[2 * n + i] = out[o_force + i]
    a_flow = ip[I_AUX_FLOW]
    o_supply = int(p[G_CIRCUIT + L_O_SUPPLY])  # the circuit's supply outputs (SUPPLY_OUTPUT_NAMES)
    aux[a_flow] = out[o_supply + _SUPPLY_FLOW]
    aux[a_flow + 1] = out[o_supply + _RELIEF_FLOW]
    for i in range(n):
        o_flow = ip[I_ACTUATOR + i * N_ACTUATOR_INTS + AC_O_FLOW]
        aux[a_flow + 2 + 2 * i] = out[o_flow]
        aux[a_flow + 3 + 2 * i] = out[o_flow + 1]
    # Stored energies: ½·ṡᵀ·M_s·ṡ (M_s of this rhs call), V from the model's kinematics.
    m_s = wk.m_s
    kinetic = 0.0
    for c in range(n):
        row = 0.0
        for r in range(n):
            row += x[n + r] * m_s[r, c]
        kinetic += row * x[n + c]
    a_energy = ip[I_AUX_ENERGY]
    aux[a_energy] = 0.5 * kinetic
    fast.forward_kinematics(cm, data, wk.y)
    potential = fast.potential_energy_from_kinematics(cm, data)
    payload = p[G_PAYLOAD]
    if payload != 0.0:
        tool = fast.frame_placement_from_kinematics(cm, data, ip[I_TOOL_FRAME])
        g = cm.gravity
        potential -= payload * (g[0] * tool[0, 3] + g[1] * tool[1, 3] + g[2] * tool[2, 3])
    aux[a_energy + 1] = potential
    if p[G_HAS_BASE] != 0.0:  # on a moving base: in the world (base_motion.py)
        aux[a_energy], aux[a_energy + 1] = _base_energies(p, ip, cm, data, wk.y, tk)
    aux[a_energy + 2] = out[o_supply + _STOP_ENERGY]
    total, gas = stored_volume(p, G_CIRCUIT, x)
    aux[a_energy + 3] = gas
    aux[a_energy + 4] = total


@_jit
def _equilibrium(
    dyn: Callable[..., None],
    dynp: Callable[..., None],
    jac: Callable[..., None],
    p: np.ndarray,
    ip: np.ndarray,
    s0: np.ndarray,
    x_out: np.ndarray,
    u_out: np.ndarray,
    info: np.ndarray,
    wk: _Work,
) -> int:
    """equilibrium_state(plant, s0): the required forces from the kernels, then the circuit's solver.

    info = (value, lowest, highest) for an infeasible load, (residual, 0, 0) if none was found.
    """
    n = ip[I_N_ACTUATORS]
    required = np.empty(n)
    _required_forces(dyn, dynp, jac, p, ip, s0, wk, required)
    code = solve_equilibrium(p, G_CIRCUIT, s0, required, x_out, info)
    for i in range(n):
        u_out[i] = x_out[4 * n + 1 + i]  # the spool positions (wristdyn.state.state_offsets)
    if code == EQ_OK:
        return OK
    if code == EQ_FAILED:
        return ERR_EQ_FAILED
    return ERR_EQ_INFEASIBLE + code - EQ_INFEASIBLE


@_flat
def _cavitation(p: np.ndarray, x: np.ndarray, stats: np.ndarray, fstats: np.ndarray, cavitating: np.ndarray) -> None:
    """simulate()'s per-interval bookkeeping: lowest pressures, and entries below the cavitation threshold.

    ``cavitating`` (2n + 1,) holds 1 for a node that was below the threshold after the previous interval.
    """
    threshold = p[G_CAV_THRESHOLD]
    nodes = cavitating.shape[0]
    supply = nodes - 1  # the supply pressure state, 2n (wristdyn.state.state_offsets)
    for m in range(nodes):
        pressure = p[G_CIRCUIT + L_P_V] + math.exp(min(x[supply + m], MAX_LOG_PRESSURE))
        fstats[FS_P_MIN + m] = min(fstats[FS_P_MIN + m], pressure)
        below = pressure < threshold
        if below and cavitating[m] == 0:
            stats[ST_CAVITATION + m] += 1
        cavitating[m] = 1 if below else 0


# --- one control period: shared by the compiled loop (_run_core) and the driver (wristdyn.sim.driver) ----------
@_jit
def _make_state(
    x: np.ndarray,
    shared: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    p: np.ndarray,
    ip: np.ndarray,
    cm: fast.CompiledModel,
) -> DriverState:
    """A run's DriverState around the state x and ``shared`` = (cmd, q, qd, q_meas, flags), the rest allocated here."""
    cmd, q, qd, q_meas, flags = shared
    n = x.shape[0]
    return DriverState(
        x,
        cmd,
        q,
        qd,
        q_meas,
        np.zeros(2 * ip[I_N_ACTUATORS] + 1),
        flags,
        np.zeros((7, n)),
        np.zeros(n),
        np.zeros(n),
        np.zeros(n),
        np.zeros(ip[I_N_OUTPUTS]),
        _make_work(p, ip),
        _make_data(cm),
        np.zeros((5, 7 * ip[I_N_ACTUATORS] + 1, 6 * ip[I_N_ACTUATORS] + 1)),
        np.zeros(6 * ip[I_N_ACTUATORS] + 1, dtype=np.int64),
        np.zeros(RS_FORCE + ip[I_N_ACTUATORS]),  # run_data.n_rosenbrock_floats
    )


@_flat
def _begin(run: DriverRun, rec: DriverRecords, st: DriverState, q_start: np.ndarray) -> int:
    """Start a run: status cleared, first step h0, and (with st.flags[D_SENSORS]) the sensors reset and read at q_start.

    That first reading is the one the controller's reset takes (simulate()'s
    ``controller.reset(0, sensors.measure(0, q_start))``); it is left in st.q_meas.
    """
    stats, fstats = rec.stats, rec.fstats
    for n in range(stats.shape[0]):
        stats[n] = 0
    for n in range(fstats.shape[0]):
        fstats[n] = 0.0
    for n in range(FS_P_MIN, fstats.shape[0]):
        fstats[n] = math.inf
    fstats[FS_STEP] = run.frun[RF_H0]
    st.flags[D_NEXT] = 0
    st.flags[D_VALID] = 0
    for n in range(RS_FORCE):  # the linearly implicit integrator: no Jacobian, no LU, DOPRI5 first, no window
        st.rs[n] = 0.0
    for n in range(D_CAVITATING, st.flags.shape[0]):
        st.flags[n] = 0
    if st.flags[D_SENSORS] != 0:
        _sensor_reset(st.ss)
        code = _measure(run.kp, st.ss, 0.0, q_start, run.noise, stats, st.q_meas)
        if code != OK:
            stats[ST_CODE] = code
            return code
    return OK


@_flat
def _sense(run: DriverRun, rec: DriverRecords, st: DriverState, t: float) -> int:
    """The joint state at a control instant into st.q, st.qd, and (compiled sensors) its measurement into st.q_meas."""
    _joint_state(run.p, run.ip, st.x, st.q, st.qd)
    if st.flags[D_SENSORS] != 0:
        code = _measure(run.kp, st.ss, t, st.q, run.noise, rec.stats, st.q_meas)
        if code != OK:
            rec.stats[ST_CODE] = code
            rec.fstats[FS_TIME] = t
            return code
    return OK


@_flat
def _advance(
    dyn: Callable[..., None],
    dynp: Callable[..., None],
    jac: Callable[..., None],
    cm: fast.CompiledModel,
    run: DriverRun,
    rec: DriverRecords,
    st: DriverState,
) -> int:
    """One control period under the held command st.cmd: records, integration and bookkeeping (simulate()'s loop).

    Advances from base interval ``st.flags[D_NEXT]`` (a control instant) to the next
    control instant (or the end, whose record it then writes), then reads the joint
    state there (:func:`_sense`). Returns OK or the error code (also in
    rec.stats, with the time and step in rec.fstats and the state in rec.err_state).
    """
    p, irun = run.p, run.irun
    pd = PlantData(dyn, dynp, jac, p, run.ip)
    stats, fstats = rec.stats, rec.fstats
    x, kbuf, flags = st.x, st.kbuf, st.flags
    n_base, per_control, per_sample = irun[R_N_BASE], irun[R_PER_CONTROL], irun[R_PER_SAMPLE]
    method = irun[R_INTEGRATOR]
    dopri = method != INTEGRATOR_RK4  # DOPRI5 and ROS34PW2 carry f(x) in kbuf[0] from interval to interval
    base = run.frun[RF_BASE]
    h = fstats[FS_STEP]
    valid = flags[D_VALID] != 0
    j = stats[ST_RECORDS]
    n_rec = rec.rec_k.shape[0]
    k0 = flags[D_NEXT]
    k1 = min(k0 + per_control, n_base)
    cavitating = flags[D_CAVITATING:]
    for k in range(k0, k1):
        tk = k * base
        if k % per_sample == 0 and j < n_rec:
            target = kbuf[0] if dopri else st.dx
            _record(pd, cm, rec, st, j, k, tk, target, not valid)
            valid = dopri
            j += 1
        if method == INTEGRATOR_DOPRI5:
            code, t_end, h = _dopri_interval(pd, run, rec, st, tk, tk + base, h, not valid)
            valid = code == OK
        elif method == INTEGRATOR_ROSENBROCK:
            code, t_end, h = _rosenbrock_interval(pd, run, rec, st, tk, tk + base, h, not valid)
            valid = code == OK
        elif dopri:
            code, t_end, h = _switching_interval(pd, run, rec, st, tk, tk + base, h, not valid)
            valid = code == OK
        else:
            code, t_end = _rk4_interval(pd, run, rec, st, tk, h)
        if code != OK:
            stats[ST_CODE] = code
            fstats[FS_TIME] = t_end
            fstats[FS_STEP] = h
            stats[ST_RECORDS] = j
            return code
        _cavitation(p, x, stats, fstats, cavitating)
    flags[D_NEXT] = k1
    flags[D_VALID] = 1 if valid else 0
    fstats[FS_STEP] = h
    if k1 >= n_base:
        if j < n_rec:
            _record(pd, cm, rec, st, j, n_base, n_base * base, st.dx, not valid)
            j += 1
        stats[ST_RECORDS] = j
        fstats[FS_TIME] = n_base * base
        return OK
    stats[ST_RECORDS] = j
    return _sense(run, rec, st, k1 * base)


@_jit
def _run_core(
    dyn: Callable[..., None],
    dynp: Callable[..., None],
    jac: Callable[..., None],
    cm: fast.CompiledModel,
    run: DriverRun,
    rec: DriverRecords,
    inputs: RunInputs,
) -> None:
    """The loop of simulate(): control updates (PID or open-loop rows), then one :func:`_advance` per period.

    Also the ``run`` entry point itself (compiled with its explicit signature): an
    entry that only called it would re-optimise all of its code once more.
    """
    p, ip, kp, irun, frun = run.p, run.ip, run.kp, run.irun, run.frun
    stats, fstats, err_state = rec.stats, rec.fstats, rec.err_state
    x0, u0, q_start, ref, cmds = inputs.x0, inputs.u0, inputs.q_start, inputs.ref, inputs.cmds
    x = x0.copy()
    n = ip[I_N_ACTUATORS]
    cmd = np.zeros(n)
    flags = np.zeros(D_CAVITATING + 2 * n + 1, dtype=np.int64)  # one cavitation flag per pressure node
    st = _make_state(x, (cmd, np.zeros(n), np.zeros(n), np.zeros(n), flags), p, ip, cm)
    pd = PlantData(dyn, dynp, jac, p, ip)
    n_base, per_control = irun[R_N_BASE], irun[R_PER_CONTROL]
    open_loop = irun[R_OPEN_LOOP] != 0
    base = frun[RF_BASE]
    cs = np.zeros(1 + 4 * n)
    u_ff = np.zeros(n)
    wk_ff = _make_work(p, ip)  # the feedforward's own buffers: st.wk keeps describing x between intervals
    st.flags[D_SENSORS] = 0 if open_loop else 1
    if _begin(run, rec, st, q_start) != OK:
        return
    if not open_loop:
        _pid_reset(kp, cs, 0.0, st.q_meas, u0)
        for i in range(n):
            cmd[i] = u0[i]
    if _sense(run, rec, st, 0.0) != OK:
        return
    while st.flags[D_NEXT] < n_base:
        k = st.flags[D_NEXT]
        tk = k * base
        if open_loop:
            row = k // per_control
            for i in range(n):
                cmd[i] = cmds[row, i]
        else:
            _pid_update(pd, kp, cs, tk, st.q_meas, ref[k], wk_ff, u_ff, cmd)
            for i in range(n):
                if not math.isfinite(cmd[i]):
                    stats[ST_CODE] = ERR_COMMAND
                    fstats[FS_TIME] = tk
                    fstats[FS_INFO] = cmd[i]
                    _copy(err_state, x)
                    return
        if _advance(dyn, dynp, jac, cm, run, rec, st) != OK:
            return
    if n_base == 0:  # no control instant: only the record of the start
        _advance(dyn, dynp, jac, cm, run, rec, st)

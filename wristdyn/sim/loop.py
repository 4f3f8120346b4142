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
from ..hydraulics.layout import L_P_V
from ..model import compiled_dynamics as fast
from ..state import (
    A_ENERGY,
    A_FLOW,
    A_FORCE,
    A_GEOMETRIC,
    A_Q,
    A_QD,
    IX_PS,
    IX_U,
    MAX_LOG_PRESSURE,
    N_CYLINDER_OUTPUTS,
    N_OUTPUTS,
    O_FORCE,
    O_MOTOR,
    O_RELIEF_FLOW,
    O_STOP_ENERGY,
    O_SUPPLY_FLOW,
)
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
    ERR_COMMAND,
    ERR_EQ_FAILED,
    ERR_EQ_INFEASIBLE,
    ERR_NOISE_EXHAUSTED,
    F_AA,
    F_AB,
    F_AR,
    F_K,
    F_LAP,
    F_ROUND,
    FS_INFO,
    FS_P_MIN,
    FS_STEP,
    FS_TIME,
    G_CAV_THRESHOLD,
    G_CIRCUIT,
    G_CYLINDER,
    G_HAS_BASE,
    G_PAYLOAD,
    I_ACTUATOR,
    I_N_ACTUATORS,
    I_TOOL_FRAME,
    K_FEEDFORWARD,
    K_FF_AXIS,
    K_FF_DAMPING,
    K_FF_PATM,
    K_FF_PAYLOAD,
    K_FF_PS,
    K_FF_PT,
    K_FF_PV,
    K_KD,
    K_KI,
    K_KP,
    K_LIMIT,
    K_LOWER,
    K_NOISE,
    K_OMEGA_D,
    K_RATE,
    K_RESOLUTION,
    K_UPPER,
    KIND_LINKAGE,
    N_ACTUATOR_INTS,
    N_CYLINDER_FIELDS,
    N_FF_FIELDS,
    N_FSTATUS,
    N_STATUS,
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
)
from .rhs import _joint_state, _rhs
from .run_data import (
    D_CAVITATING,
    D_NEXT,
    D_SENSORS,
    D_VALID,
    N_DRIVER_FLAGS,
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
    """AngleSensors.measure; ss = (held (3), next sample index (3), t_last); noise consumed from stats[ST_NOISE]."""
    ss[6] = t
    for i in range(3):
        rate = kp[K_RATE + i]
        take = False
        if math.isinf(rate):
            take = True
        else:
            position = t * rate
            if position >= ss[3 + i] - 1e-6:
                take = True
                ss[3 + i] = math.floor(position + 1e-6) + 1.0
        if take:
            resolution = kp[K_RESOLUTION + i]
            value = q[i]
            y = value if resolution == 0.0 else np.rint(value / resolution) * resolution
            std = kp[K_NOISE + i]
            if std > 0.0:
                cursor = stats[ST_NOISE]
                if cursor >= noise.shape[0]:
                    return ERR_NOISE_EXHAUSTED
                y += std * noise[cursor]
                stats[ST_NOISE] = cursor + 1
            ss[i] = y
    for i in range(3):
        out[i] = ss[i]
    return OK


@_flat
def _sensor_reset(ss: np.ndarray) -> None:
    """AngleSensors.reset (the noise stream restarts with the pre-drawn array)."""
    for i in range(3):
        ss[i] = 0.0
        ss[3 + i] = -math.inf
    ss[6] = -math.inf


@_flat
def _pid_reset(kp: np.ndarray, cs: np.ndarray, t: float, q: np.ndarray, u0: np.ndarray) -> None:
    """PIDController.reset(t, q, initial_command=u0); cs = (t_last, q_prev (3), rate (3), integral (3), bias (3))."""
    cs[0] = t
    for i in range(3):
        cs[1 + i] = q[i]
        cs[4 + i] = 0.0
        limit = kp[K_LIMIT + i]
        u = min(max(u0[i], -limit), limit)
        ki = kp[K_KI + i]
        cs[7 + i] = u / ki if ki > 0.0 else 0.0
        cs[10 + i] = 0.0 if ki > 0.0 else u


@_flat
def _feedforward_command(kp: np.ndarray, axis: int, force: float, velocity: float) -> float:
    """HydraulicParameters.feedforward_command(axis, force, velocity) with the controller's circuit."""
    fo = K_FF_AXIS + axis * N_FF_FIELDS
    pressures = laws.FeedforwardPressures(kp[K_FF_PS], kp[K_FF_PT], kp[K_FF_PATM], kp[K_FF_PV])
    actuator = laws.FeedforwardActuator(
        kp[fo + F_K], kp[fo + F_AA], kp[fo + F_AB], kp[fo + F_AR], kp[fo + F_LAP], kp[fo + F_ROUND]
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
    """PIDController.feedforward_command of a reference row (q, q̇, q̈) into u_ff."""
    sd, vec = wk.sd, wk.vec
    s, ratio, sdd = vec[W_S], vec[W_QD], vec[W_RHS]
    n = ip[I_N_ACTUATORS]
    for i in range(n):
        q_ref = ref[i]
        q = min(max(q_ref, kp[K_LOWER + i]), kp[K_UPPER + i])
        moving = q == q_ref
        qd = ref[3 + i] if moving else 0.0
        qdd = ref[6 + i] if moving else 0.0
        b = I_ACTUATOR + i * N_ACTUATOR_INTS
        if ip[b + AC_KIND] == KIND_LINKAGE:
            co = G_CYLINDER + ip[b + AC_LINKAGE] * N_CYLINDER_FIELDS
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
        force = force + b_s[i] + d * kp[K_FF_DAMPING + i] * d * v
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
    """PIDController.update(t, q, reference row) into out; u_ff receives the feedforward part."""
    dt = t - cs[0]
    if kp[K_FEEDFORWARD] != 0.0:
        _feedforward(pd.dyn, pd.dynp, pd.p, pd.ip, kp, ref, wk, u_ff)
    else:
        for i in range(3):
            u_ff[i] = 0.0
    for i in range(3):
        if dt > 0.0:
            a = math.exp(-kp[K_OMEGA_D + i] * dt)
            cs[4 + i] = a * cs[4 + i] + (1.0 - a) * (q[i] - cs[1 + i]) / dt
        error = ref[i] - q[i]
        u_pd = kp[K_KP + i] * error - kp[K_KD + i] * cs[4 + i] + u_ff[i] + cs[10 + i]
        candidate = cs[7 + i] + error * dt
        ki = kp[K_KI + i]
        limit = kp[K_LIMIT + i]
        u_candidate = u_pd + ki * candidate
        winding = abs(u_candidate) > limit and error * u_candidate > 0.0
        if not winding:
            cs[7 + i] = candidate
        out[i] = min(max(u_pd + ki * cs[7 + i], -limit), limit)
        cs[1 + i] = q[i]
    cs[0] = t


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
    for i in range(3):
        rec_cmd[j, i] = cmd[i]
    aux = rec_aux[j]
    n = ip[I_N_ACTUATORS]
    _joint_state(p, ip, x, aux[A_Q : A_Q + n], aux[A_QD : A_QD + n])
    for i in range(3):
        aux[A_FORCE + i] = out[O_FORCE + i]
    aux[A_FLOW] = out[O_SUPPLY_FLOW]
    aux[A_FLOW + 1] = out[O_RELIEF_FLOW]
    for i in range(2):
        aux[A_FLOW + 2 + 2 * i] = out[N_CYLINDER_OUTPUTS * i + 5]
        aux[A_FLOW + 3 + 2 * i] = out[N_CYLINDER_OUTPUTS * i + 6]
    aux[A_FLOW + 6] = out[O_MOTOR + 4]
    aux[A_FLOW + 7] = out[O_MOTOR + 5]
    # Stored energies: ½·ṡᵀ·M_s·ṡ (M_s of this rhs call), V from the model's kinematics.
    m_s = wk.m_s
    kinetic = 0.0
    for c in range(n):
        row = 0.0
        for r in range(n):
            row += x[n + r] * m_s[r, c]
        kinetic += row * x[n + c]
    aux[A_ENERGY] = 0.5 * kinetic
    fast.forward_kinematics(cm, data, wk.y)
    potential = fast.potential_energy_from_kinematics(cm, data)
    payload = p[G_PAYLOAD]
    if payload != 0.0:
        tool = fast.frame_placement_from_kinematics(cm, data, ip[I_TOOL_FRAME])
        g = cm.gravity
        potential -= payload * (g[0] * tool[0, 3] + g[1] * tool[1, 3] + g[2] * tool[2, 3])
    aux[A_ENERGY + 1] = potential
    if p[G_HAS_BASE] != 0.0:  # on a moving base: in the world (base_motion.py)
        aux[A_ENERGY], aux[A_ENERGY + 1] = _base_energies(p, ip, cm, data, wk.y, tk)
    aux[A_ENERGY + 2] = out[O_STOP_ENERGY]
    total, gas = stored_volume(p, G_CIRCUIT, x)
    aux[A_ENERGY + 3] = gas
    aux[A_GEOMETRIC] = total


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
    required = np.empty(3)
    _required_forces(dyn, dynp, jac, p, ip, s0, wk, required)
    code = solve_equilibrium(p, G_CIRCUIT, s0, required, x_out, info)
    for i in range(3):
        u_out[i] = x_out[IX_U + i]
    if code == EQ_OK:
        return OK
    if code == EQ_FAILED:
        return ERR_EQ_FAILED
    return ERR_EQ_INFEASIBLE + code - EQ_INFEASIBLE


@_flat
def _cavitation(p: np.ndarray, x: np.ndarray, stats: np.ndarray, fstats: np.ndarray, cavitating: np.ndarray) -> None:
    """simulate()'s per-interval bookkeeping: lowest pressures, and entries below the cavitation threshold.

    ``cavitating`` (7,) holds 1 for a node that was below the threshold after the previous interval.
    """
    threshold = p[G_CAV_THRESHOLD]
    for m in range(7):
        pressure = p[G_CIRCUIT + L_P_V] + math.exp(min(x[IX_PS + m], MAX_LOG_PRESSURE))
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
        np.zeros(7),
        flags,
        np.zeros((7, n)),
        np.zeros(n),
        np.zeros(n),
        np.zeros(n),
        np.zeros(N_OUTPUTS),
        _make_work(ip),
        _make_data(cm),
    )


@_flat
def _begin(run: DriverRun, rec: DriverRecords, st: DriverState, q_start: np.ndarray) -> int:
    """Start a run: status cleared, first step h0, and (with st.flags[D_SENSORS]) the sensors reset and read at q_start.

    That first reading is the one the controller's reset takes (simulate()'s
    ``controller.reset(0, sensors.measure(0, q_start))``); it is left in st.q_meas.
    """
    stats, fstats = rec.stats, rec.fstats
    for n in range(N_STATUS):
        stats[n] = 0
    for n in range(N_FSTATUS):
        fstats[n] = 0.0
    for n in range(7):
        fstats[FS_P_MIN + n] = math.inf
    fstats[FS_STEP] = run.frun[RF_H0]
    st.flags[D_NEXT] = 0
    st.flags[D_VALID] = 0
    for n in range(7):
        st.flags[D_CAVITATING + n] = 0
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
    dopri = irun[R_INTEGRATOR] == 0
    base = run.frun[RF_BASE]
    h = fstats[FS_STEP]
    valid = flags[D_VALID] != 0
    j = stats[ST_RECORDS]
    n_rec = rec.rec_k.shape[0]
    k0 = flags[D_NEXT]
    k1 = min(k0 + per_control, n_base)
    cavitating = flags[D_CAVITATING : D_CAVITATING + 7]
    for k in range(k0, k1):
        tk = k * base
        if k % per_sample == 0 and j < n_rec:
            target = kbuf[0] if dopri else st.dx
            _record(pd, cm, rec, st, j, k, tk, target, not valid)
            valid = dopri
            j += 1
        if dopri:
            code, t_end, h = _dopri_interval(pd, run, rec, st, tk, tk + base, h, not valid)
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
    cmd = np.zeros(3)
    st = _make_state(x, (cmd, np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(N_DRIVER_FLAGS, dtype=np.int64)), ip, cm)
    pd = PlantData(dyn, dynp, jac, p, ip)
    n_base, per_control = irun[R_N_BASE], irun[R_PER_CONTROL]
    open_loop = irun[R_OPEN_LOOP] != 0
    base = frun[RF_BASE]
    cs = np.zeros(13)
    u_ff = np.zeros(3)
    wk_ff = _make_work(ip)  # the feedforward's own buffers: st.wk keeps describing x between intervals
    st.flags[D_SENSORS] = 0 if open_loop else 1
    if _begin(run, rec, st, q_start) != OK:
        return
    if not open_loop:
        _pid_reset(kp, cs, 0.0, st.q_meas, u0)
        for i in range(3):
            cmd[i] = u0[i]
    if _sense(run, rec, st, 0.0) != OK:
        return
    while st.flags[D_NEXT] < n_base:
        k = st.flags[D_NEXT]
        tk = k * base
        if open_loop:
            row = k // per_control
            for i in range(3):
                cmd[i] = cmds[row, i]
        else:
            _pid_update(pd, kp, cs, tk, st.q_meas, ref[k], wk_ff, u_ff, cmd)
            if not (math.isfinite(cmd[0]) and math.isfinite(cmd[1]) and math.isfinite(cmd[2])):
                stats[ST_CODE] = ERR_COMMAND
                fstats[FS_TIME] = tk
                fstats[FS_INFO] = cmd[0]
                _copy(err_state, x)
                return
        if _advance(dyn, dynp, jac, cm, run, rec, st) != OK:
            return
    if n_base == 0:  # no control instant: only the record of the start
        _advance(dyn, dynp, jac, cm, run, rec, st)

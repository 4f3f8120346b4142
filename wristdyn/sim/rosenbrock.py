"""The compiled linearly implicit integrator: ROS34PW2 over one control interval (:func:`_rosenbrock_interval`).

ROS34PW2 (Rang & Angermann 2005, BIT 45: 761–787) is a Rosenbrock–W method: four stages, order 3
with an embedded order-2 solution for the error estimate, L-stable and stiffly accurate. Being a
W-method it keeps its order with any approximation A of the Jacobian in its iteration matrix
I/(hγ) − A, so A can be approximate and reused: the step is then bound by accuracy, not by the
open-land chamber modes (|λ| up to ~4e4 1/s), the steep orifice near null, the seal friction at rest
or the end-stop springs, which bound DOPRI5's step.

The Jacobian (:func:`compiled_jacobian`) is assembled on the core state (s, ṡ, z_S, the chambers' z,
u, u̇; the quadratures' rows are 0, so they are integrated by the same stages explicitly):

* the hydraulic rows and the actuator forces' partials ∂F/∂x are the circuit's analytic ones
  (:func:`wristdyn.hydraulics.circuit_jacobian.circuit_jacobian`);
* ds/dt = ṡ gives the identity block;
* the accelerations s̈ = M_s⁻¹·(F + F_ext − b_s): M_s⁻¹·∂F/∂x (analytic, the steep friction and
  end-stop slopes included) plus, in the 2n columns of s and ṡ, a forward difference of the
  mechanics alone, s̈(x + δ) − M_s(x + δ)⁻¹·(F(x + δ) − F(x)), i.e. with the force held at F(x):
  the smooth bias, gravity, joint damping and ∂M_s⁻¹/∂s·F terms. A held axis's rows are 0.

It differs from :func:`wristdyn.sim.jacobian.plant_jacobian` (exact, Pinocchio's derivatives) by the
forward difference's truncation and round-off in those 2n columns (relative ~1e-7) and by the
quadratures, which that one leaves out; ∂f/∂t (f_tool(t), a moving base) is left out too, which a
W-method also tolerates.

Reuse: the mechanics' forward differences (2n + 1 rhs evaluations) serve up to :data:`MAX_AGE`
accepted steps, across control periods; the circuit's analytic rows, which change as fast as the
spools move, are renewed after every :data:`HYDRAULIC_AGE` accepted steps (no rhs evaluation: the
last one described the state). A rejected step that used an older Jacobian renews all of it, as
does the start of a run. The LU of I/(h_lu·γ) − A is kept while A is and h stays within
:data:`LU_WINDOW` of h_lu (the difference 1/(hγ) − 1/(h_lu·γ) then joins A, still a W-method).
Each step costs four rhs evaluations: three stages and f at the new state, which is the next
step's first stage and leaves ``st.out`` and ``st.wk`` describing the state (FSAL-like, the contract
:func:`~wristdyn.sim.integrators._dopri_interval` keeps).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from ..hydraulics.circuit_jacobian import circuit_jacobian
from .engine_cache import _flat, _jit
from .integrators import _accept, _dopri_interval, _first_stage, _step_underflow, controller_factor, error_ratio
from .linear_algebra import lu_factor, lu_solve, solve3, solve_spd
from .mechanics import W_CHOLESKY, W_RHS, _copy, _make_work, _Work
from .packing import (
    ERR_STEP_UNDERFLOW,
    G_CIRCUIT,
    G_HAS_HELD,
    I_AXES,
    I_N_ACTUATORS,
    I_N_OUTPUTS,
    I_O_FORCE,
    OK,
    RF_H_MAX,
    RF_TOLERANCE,
    ST_JACOBIANS,
    ST_LU,
    ST_REJECTED,
    ST_RHS,
    ST_STEPS,
)
from .rhs import _rhs
from .run_data import (
    RS_AGE,
    RS_FORCE,
    RS_H_LU,
    RS_METHOD,
    RS_WINDOW_COUNT,
    RS_WINDOW_STEPS,
    DriverRecords,
    DriverRun,
    DriverState,
    PlantData,
)

ROS_GAMMA = 4.3586652150845900e-01
"""The diagonal γ of ROS34PW2."""
_ALPHA = np.array(
    [
        [0.0, 0.0, 0.0, 0.0],
        [8.7173304301691801e-01, 0.0, 0.0, 0.0],
        [8.4457060015369423e-01, -1.1299064236484185e-01, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
    ]
)
_GAMMA = np.array(
    [
        [ROS_GAMMA, 0.0, 0.0, 0.0],
        [-8.7173304301691801e-01, ROS_GAMMA, 0.0, 0.0],
        [-9.0338057013044082e-01, 5.4180672388095326e-02, ROS_GAMMA, 0.0],
        [2.4212380706095346e-01, -1.2232505839045147e00, 5.4526025533510214e-01, ROS_GAMMA],
    ]
)
_B = np.array([2.4212380706095346e-01, -1.2232505839045147e00, 1.5452602553351020e00, 4.3586652150845900e-01])
_B_HAT = np.array([3.7810903145819369e-01, -9.6042292212423178e-02, 0.5, 2.1793326075422950e-01])
"""ROS34PW2 in Hairer–Wanner's form: (I − hγJ)·k_i = h·f(x + Σ α_ij k_j) + hJ·Σ γ_ij k_j, x₁ = x + Σ b_i k_i."""
_GAMMA_INV = np.linalg.inv(_GAMMA)
ROS_A = _ALPHA @ _GAMMA_INV
"""Stage arguments X_i = x + Σ_j ROS_A[i, j]·U_j of the transformed stages U = Γ·k (Hairer & Wanner IV.7)."""
ROS_C = np.diag(np.diag(_GAMMA_INV)) - _GAMMA_INV
"""(I/(hγ) − J)·U_i = f(X_i) + Σ_{j<i} (ROS_C[i, j]/h)·U_j."""
ROS_M = _B @ _GAMMA_INV
"""x₁ = x + Σ ROS_M[j]·U_j (order 3)."""
ROS_E = (_B - _B_HAT) @ _GAMMA_INV
"""The local error estimate Σ ROS_E[j]·U_j (order 3 minus the embedded order 2)."""
ROS_TIMES = _ALPHA.sum(axis=1)
"""Stage times t + ROS_TIMES[i]·h."""
ERROR_EXPONENT = 1.0 / 3.0
"""The step controller's exponent, 1/(q + 1) for the embedded order q = 2."""
MAX_AGE = 20
"""Accepted steps the mechanics' forward differences serve before they are evaluated afresh (measured)."""
HYDRAULIC_AGE = 1
"""Accepted steps the circuit's analytic rows serve before they are evaluated afresh (measured)."""
LU_WINDOW = 0.2
"""The LU of I/(h_lu·γ) − A serves a step h with |h/h_lu − 1| <= this."""
SWITCH_WINDOW = 20
"""Base intervals over which the switching integrator (:func:`_switching_interval`) counts DOPRI5's step attempts."""
TRIAL_WINDOW = 5
"""Base intervals over which it counts ROS34PW2's (short: a trial where ROS34PW2 does not pay ends soon)."""
STIFF_ATTEMPTS = 2.9
"""DOPRI5 attempts per base interval (window mean) from which the switching integrator takes ROS34PW2."""
SMOOTH_ATTEMPTS = 1.5
"""ROS34PW2 attempts per base interval (window mean) above which the switching integrator takes DOPRI5."""
FD_STEP = math.sqrt(np.finfo(float).eps)
"""Relative forward-difference step of the mechanics' columns (× max(|x_j|, scale_j))."""


@_flat
def _solve_mass(wk: _Work, n: int) -> None:
    """M_s·y = wk.vec[W_RHS] in place for the M_s of wk's last rhs evaluation (as :func:`_rhs` solves it)."""
    v = wk.vec[W_RHS]
    if n == 3:
        v[0], v[1], v[2] = solve3(wk.m_s, v[0], v[1], v[2])
    else:
        solve_spd(wk.m_s, v, n, wk.vec[W_CHOLESKY:])


@_flat
def hydraulic_jacobian(pd: PlantData, x: np.ndarray, cmd: np.ndarray, jw: np.ndarray, wk: _Work) -> None:
    """A's rows afresh from the circuit's analytic Jacobian at x, with the mechanics' part jw[4] kept.

    jw[0] = the hydraulic rows, the identity block ds/dt = ṡ and the accelerations' M_s⁻¹·∂F/∂x + jw[4]
    (the forward-differenced mechanics at the held force, :func:`compiled_jacobian`); a held axis's
    rows are 0. wk.m_s must be M_s at x (the last rhs evaluation's).

    Args:
        pd: The plant.
        x: State (full).
        cmd: Held valve commands (n,) [-].
        jw: (5, 7n + 1, 6n + 1): A in jw[0]; jw[2], jw[3] receive the circuit's ∂/∂x, ∂/∂cmd; jw[4] read.
        wk: The rhs work arrays of an evaluation at x (wk.vec[W_RHS] is clobbered).
    """
    p, ip = pd.p, pd.ip
    n = ip[I_N_ACTUATORS]
    nc = 6 * n + 1
    jm, jx, ju, mech = jw[0], jw[2], jw[3], jw[4]
    v = wk.vec[W_RHS]
    circuit_jacobian(p, G_CIRCUIT, x, cmd, jx, ju)
    for r in range(nc):
        for c in range(nc):
            jm[r, c] = jx[r, c] if r >= 2 * n else 0.0
    for k in range(n):
        jm[k, n + k] = 1.0
    for c in range(nc):  # M_s⁻¹·∂F/∂x, column by column (the forces' zero columns skipped)
        nonzero = False
        for k in range(n):
            v[k] = jx[nc + k, c]
            nonzero = nonzero or v[k] != 0.0
        if nonzero:
            _solve_mass(wk, n)
        for k in range(n):
            jm[n + k, c] = v[k] + mech[k, c]
    if p[G_HAS_HELD] != 0.0:  # a held axis: s̈ = 0 (plant.held_block; the flags follow damping, disturbance, slope)
        held = ip[I_AXES] + 3 * n
        for k in range(n):
            if p[held + k] != 0.0:
                for c in range(nc):
                    jm[n + k, c] = 0.0


@_flat
def compiled_jacobian(
    pd: PlantData,
    t: float,
    x: np.ndarray,
    cmd: np.ndarray,
    jw: np.ndarray,
    scratch: np.ndarray,
    out: np.ndarray,
    wk: _Work,
    forces: np.ndarray,
    scale: np.ndarray,
) -> int:
    """The approximate Jacobian A ≈ ∂f/∂x on the core state into jw[0] (layout: the module docstring).

    The mechanics' part (forward differences at the held force) into jw[4][:n, :2n], then
    :func:`hydraulic_jacobian`. Clobbers out and wk but wk.m_s, which is left M_s(x) (the next
    rhs evaluation restores the rest); jw[4][n:2n, :n] keeps a copy of M_s(x).

    Args:
        pd: The plant.
        t: Time [s].
        x: State (full).
        cmd: Held valve commands (n,) [-].
        jw: (5, 7n + 1, 6n + 1) (:func:`hydraulic_jacobian`'s).
        scratch: (3, len(x)) work rows (f(x), f(x + δ), x + δ).
        out: The rhs outputs.
        wk: The rhs work arrays.
        forces: (n,) work: the actuator forces at x [N, N.m].
        scale: Per-state scale of the forward-difference step (the absolute tolerance's) [state units].

    Returns:
        The number of rhs evaluations it took (2n + 1).
    """
    ip = pd.ip
    n = ip[I_N_ACTUATORS]
    o_force = ip[I_O_FORCE]
    mech, m_s = jw[4], wk.m_s
    f0, f1, xi = scratch[0], scratch[1], scratch[2]
    v = wk.vec[W_RHS]
    _rhs(pd, t, x, cmd, f0, out, False, wk)
    for k in range(n):
        forces[k] = out[o_force + k]
        for c in range(n):
            mech[n + k, c] = m_s[k, c]
    for m in range(x.shape[0]):
        xi[m] = x[m]
    for c in range(2 * n):
        delta = FD_STEP * max(abs(x[c]), scale[c])
        xi[c] = x[c] + delta
        delta = xi[c] - x[c]
        _rhs(pd, t, xi, cmd, f1, out, False, wk)
        xi[c] = x[c]
        for k in range(n):
            v[k] = out[o_force + k] - forces[k]
        _solve_mass(wk, n)
        for k in range(n):
            mech[k, c] = (f1[n + k] - v[k] - f0[n + k]) / delta
    for k in range(n):
        for c in range(n):
            m_s[k, c] = mech[n + k, c]
    hydraulic_jacobian(pd, x, cmd, jw, wk)
    return 1 + 2 * n


@_jit
def jacobian_of(
    kernels: tuple[Callable[..., None], Callable[..., None], Callable[..., None]],
    p: np.ndarray,
    ip: np.ndarray,
    t: float,
    x: np.ndarray,
    cmd: np.ndarray,
    scale: np.ndarray,
) -> np.ndarray:
    """:func:`compiled_jacobian` into a new (6n + 1, 6n + 1) array, for tests and diagnostics (allocates).

    Args:
        kernels: (dyn, dynp, jac) of the plant (CompiledPlant._args()[:3]).
        p: Packed float row.
        ip: Packed int row.
        t: Time [s].
        x: State (full).
        cmd: Valve commands (n,) [-].
        scale: Per-state forward-difference scale [state units].
    """
    n = ip[I_N_ACTUATORS]
    pd = PlantData(kernels[0], kernels[1], kernels[2], p, ip)
    jw = np.zeros((5, 7 * n + 1, 6 * n + 1))
    compiled_jacobian(
        pd, t, x, cmd, jw, np.zeros((3, x.shape[0])), np.zeros(ip[I_N_OUTPUTS]), _make_work(p, ip), np.zeros(n), scale
    )
    return jw[0, : 6 * n + 1].copy()


@_flat
def _factor(st: DriverState, nc: int, h: float) -> bool:
    """The LU of W = I/(hγ) − A (A = st.jw[0]) into st.jw[1], st.piv, by blocks; h_lu = h (0 if singular).

    The spools' rows (the last 2n of the core) depend on the spools alone, so W is block upper
    triangular: W_PP (the 4n + 1 mechanics' and pressure states) and W_SS are factored apart and
    W_PS is kept as it is (:func:`_stage_solve`).
    """
    jm, lu = st.jw[0], st.jw[1]
    diag = 1.0 / (h * ROS_GAMMA)
    for r in range(nc):
        for c in range(nc):
            lu[r, c] = -jm[r, c]
        lu[r, r] += diag
    split = _split(nc)
    ok = lu_factor(lu, split, st.piv) and lu_factor(lu[split:, split:], nc - split, st.piv[split:])
    st.rs[RS_H_LU] = h if ok else 0.0
    return ok


@_flat
def _split(nc: int) -> int:
    """Where the spool block starts in a core of nc = 6n + 1 states (4n + 1)."""
    return 4 * ((nc - 1) // 6) + 1


@_flat
def _stage_solve(st: DriverState, u: np.ndarray, nc: int) -> None:
    """U = W⁻¹·u in place: the spools by W_SS, then the rest by W_PP, the quadratures (A's rows 0) by h_lu·γ."""
    lu = st.jw[1]
    split = _split(nc)
    lu_solve(lu[split:, split:], nc - split, st.piv[split:], u[split:])
    for r in range(split):
        acc = u[r]
        for c in range(split, nc):
            acc -= lu[r, c] * u[c]
        u[r] = acc
    lu_solve(lu, split, st.piv, u)
    hg = st.rs[RS_H_LU] * ROS_GAMMA
    for m in range(nc, u.shape[0]):
        u[m] *= hg


@_flat
def _rosenbrock_step(pd: PlantData, st: DriverState, t: float, h: float, nc: int) -> int:
    """One ROS34PW2 step of h from st.x (f(x) in kbuf[0], the LU current): U_1…U_4 into kbuf[1…4], x₁ into x_new.

    Returns the number of rhs evaluations (3).
    """
    x, cmd, kbuf, xi, x_new, out, wk = st.x, st.cmd, st.kbuf, st.xi, st.x_new, st.out, st.wk
    n = x.shape[0]
    for i in range(4):
        u = kbuf[1 + i]
        if i == 0:
            for m in range(n):
                u[m] = kbuf[0, m]
        else:
            for m in range(n):
                acc = x[m]
                for j in range(i):
                    a = ROS_A[i, j]
                    if a != 0.0:
                        acc += a * kbuf[1 + j, m]
                xi[m] = acc
            _rhs(pd, t + ROS_TIMES[i] * h, xi, cmd, u, out, False, wk)
            for j in range(i):
                cij = ROS_C[i, j] / h
                for m in range(n):
                    u[m] += cij * kbuf[1 + j, m]
        _stage_solve(st, u, nc)
    for m in range(n):
        x_new[m] = x[m] + ROS_M[0] * kbuf[1, m] + ROS_M[1] * kbuf[2, m] + ROS_M[2] * kbuf[3, m] + ROS_M[3] * kbuf[4, m]
    return 3


@_flat
def ros_error(kbuf: np.ndarray, x: np.ndarray, x_new: np.ndarray, rtol: float, atol: np.ndarray) -> float:
    """The RMS of ROS34PW2's error estimate Σ ROS_E[j]·U_j, in DOPRI5's norm (inf if not finite)."""
    n = x.shape[0]
    total = 0.0
    finite = True
    for m in range(n):
        e = ROS_E[0] * kbuf[1, m] + ROS_E[1] * kbuf[2, m] + ROS_E[2] * kbuf[3, m] + ROS_E[3] * kbuf[4, m]
        ratio = error_ratio(e, x[m], x_new[m], rtol, atol[m])
        if not math.isfinite(ratio):
            finite = False
        total += ratio * ratio
    return math.sqrt(total / n) if finite else math.inf


@_flat
def _rosenbrock_interval(
    pd: PlantData, run: DriverRun, rec: DriverRecords, st: DriverState, t0: float, t1: float, h: float, fresh: bool
) -> tuple[int, float, float]:
    """ROS34PW2 from t0 to t1: st.x advanced in place under st.cmd; (code, time, next step).

    The contract of :func:`~wristdyn.sim.integrators._dopri_interval`: the run's tolerances and
    largest step, the counters rec.stats (steps, rhs evaluations, rejections), ``fresh`` (evaluate
    k0 = f(x, cmd)) or kbuf[0] = f(x, previous command) with only
    the spool entries refreshed; after a finished interval kbuf[0] = f(x, cmd) and st.out, st.wk
    describe the final x. A fresh interval keeps the Jacobian (approximate anyway; a rejection
    renews it). Jacobians and LU factorisations are counted in rec.stats (ST_JACOBIANS, ST_LU).
    """
    p = pd.p
    x, cmd, kbuf, x_new, out, wk, rs = st.x, st.cmd, st.kbuf, st.x_new, st.out, st.wk, st.rs
    rtol, h_max, atol = run.frun[RF_TOLERANCE], run.frun[RF_H_MAX], run.atol
    stats, err_state = rec.stats, rec.err_state
    n = x.shape[0]
    nc = 6 * pd.ip[I_N_ACTUATORS] + 1
    t = t0
    _first_stage(pd, t, x, cmd, kbuf[0], out, wk, stats, fresh)
    end = t1 - 1e-15 * max(1.0, abs(t1))
    while t < end:
        h = min(h, h_max, t1 - t)
        last = t + h >= end
        if rs[RS_AGE] == 0.0 or rs[RS_AGE] > MAX_AGE:
            # the FD scale: atol/rtol, the state's own scale, in kbuf[3]; kbuf[4:7] work (free until the stages)
            for m in range(n):
                kbuf[3, m] = atol[m] / rtol
            stats[ST_RHS] += compiled_jacobian(pd, t, x, cmd, st.jw, kbuf[4:7], out, wk, rs[RS_FORCE:], kbuf[3])
            stats[ST_JACOBIANS] += 1
            rs[RS_AGE] = 1.0
            rs[RS_H_LU] = 0.0
        elif rs[RS_AGE] > HYDRAULIC_AGE:  # after an accepted step wk describes x: the circuit's rows afresh
            hydraulic_jacobian(pd, x, cmd, st.jw, wk)
            rs[RS_H_LU] = 0.0
        h_lu = rs[RS_H_LU]
        if h_lu == 0.0 or abs(h / h_lu - 1.0) > LU_WINDOW:
            stats[ST_LU] += 1
            if not _factor(st, nc, h):
                _copy(err_state, x)
                return ERR_STEP_UNDERFLOW, t, h
        stats[ST_RHS] += _rosenbrock_step(pd, st, t, h, nc)
        err = ros_error(kbuf, x, x_new, rtol, atol)
        if err <= 1.0:
            t = t1 if last else t + h
            for m in range(n):
                x[m] = x_new[m]
            code = _accept(p, pd.ip, x, stats, err_state)
            if code != OK:
                return code, t, h
            _rhs(pd, t, x, cmd, kbuf[0], out, True, wk)
            stats[ST_RHS] += 1
            rs[RS_AGE] += 1.0
        else:
            stats[ST_REJECTED] += 1
            if rs[RS_AGE] > 1.0:
                rs[RS_AGE] = 0.0  # a rejection with an older Jacobian: evaluate it here
        h *= controller_factor(err, ERROR_EXPONENT)
        if h < 1e-12:
            code, t_end = _step_underflow(p, pd.ip, x, x_new, err_state, t, h)
            return code, t_end, h
    return OK, t, h


@_flat
def _switching_interval(
    pd: PlantData, run: DriverRun, rec: DriverRecords, st: DriverState, t0: float, t1: float, h: float, fresh: bool
) -> tuple[int, float, float]:
    """DOPRI5 or ROS34PW2 from t0 to t1, whichever the stiffness of the last window calls for; (code, time, step).

    The run starts on DOPRI5 (order 5: fewer steps where accuracy bounds the step). At the end of
    each window (:data:`SWITCH_WINDOW` base intervals on DOPRI5, :data:`TRIAL_WINDOW` on ROS34PW2)
    the mean number of step attempts (accepted and rejected) per interval decides: DOPRI5 at
    :data:`STIFF_ATTEMPTS` or more is bound by stiffness, so ROS34PW2 takes over (with a fresh
    Jacobian); ROS34PW2 above :data:`SMOOTH_ATTEMPTS` is bound by accuracy, so DOPRI5 takes over.
    Both keep f(x) in kbuf[0] and st.out, st.wk describing x, so a switch between intervals costs
    nothing; the contract is :func:`~wristdyn.sim.integrators._dopri_interval`'s. The thresholds
    are measured on the benchmark's maneuvers (benchmarks/bench_simulation.py).
    """
    rs, stats = st.rs, rec.stats
    before = stats[ST_STEPS] + stats[ST_REJECTED]
    if rs[RS_METHOD] == 0.0:
        code, t, h = _dopri_interval(pd, run, rec, st, t0, t1, h, fresh)
    else:
        code, t, h = _rosenbrock_interval(pd, run, rec, st, t0, t1, h, fresh)
    rs[RS_WINDOW_STEPS] += stats[ST_STEPS] + stats[ST_REJECTED] - before
    rs[RS_WINDOW_COUNT] += 1.0
    if rs[RS_WINDOW_COUNT] >= (SWITCH_WINDOW if rs[RS_METHOD] == 0.0 else TRIAL_WINDOW):
        mean = rs[RS_WINDOW_STEPS] / rs[RS_WINDOW_COUNT]
        if rs[RS_METHOD] == 0.0 and mean >= STIFF_ATTEMPTS:
            rs[RS_METHOD] = 1.0
            rs[RS_AGE] = 0.0  # a Jacobian at the state it starts from
        elif rs[RS_METHOD] != 0.0 and mean > SMOOTH_ATTEMPTS:
            rs[RS_METHOD] = 0.0
        rs[RS_WINDOW_STEPS] = 0.0
        rs[RS_WINDOW_COUNT] = 0.0
    return code, t, h

"""The compiled engine's entry points: explicit signatures, compiled lazily and cached (:func:`entry`).

The generated kernels travel as typed function arguments, so one compilation serves every model
(:func:`warmup` compiles them ahead); also the driver's compiled calls and the batch's row loop.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any, NamedTuple

import numba
import numpy as np
from numba import njit, types
from numba.core.errors import NumbaExperimentalFeatureWarning
from numba.typed import List as TypedList

from .._cache import numba_cache_in, python_function
from ..model import compiled_dynamics as fast
from ..model.codegen import GENERATED_DYNAMICS_TYPE, GENERATED_FRAME_JACOBIAN_TYPE
from .engine_cache import cache_directory
from .kernels import _kernels
from .loop import (
    _advance,
    _begin,
    _equilibrium,
    _feedforward,
    _make_state,
    _measure,
    _pid_reset,
    _pid_update,
    _run_core,
    _sense,
    _sensor_reset,
)
from .mechanics import _make_data, _make_work, _required_forces
from .packing import (
    AC_ROD_V,
    FS_INFO,
    I_ACTUATOR,
    I_N_ACTUATORS,
    I_N_AUX,
    I_NQ,
    I_NV,
    N_ACTUATOR_INTS,
    OK,
    ST_CODE,
    ST_RECORDS,
)
from .rhs import _rhs
from .run_data import D_SENSORS, BatchInputs, BatchOutputs, DriverRecords, DriverRun, DriverState, PlantData, RunInputs

if TYPE_CHECKING:
    from ..model.wrist import Wrist


# --- the driver's compiled calls (wristdyn.sim.driver: a Python controller, the plant compiled between samples) ---
class DriverContext(NamedTuple):
    """Everything a driver run's compiled calls use (kept in a one-element typed List: see :func:`_driver_context`)."""

    dyn: Callable[..., None]
    dynp: Callable[..., None]
    jac: Callable[..., None]
    cm: fast.CompiledModel
    run: DriverRun
    rec: DriverRecords
    st: DriverState


def _driver_context(
    dyn: Callable[..., None],
    dynp: Callable[..., None],
    jac: Callable[..., None],
    cm: fast.CompiledModel,
    run: DriverRun,
    rec: DriverRecords,
    x0: np.ndarray,
    shared: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray],
) -> Any:
    """A driver run's context, its work buffers allocated here, in a one-element numba typed List.

    A typed List crosses into compiled code as one pointer, where a NamedTuple of some
    sixty arrays costs about 100 us of unboxing per call and each generated kernel
    passed as a first-class function some 10 us (numba looks its address up in Python):
    the per-sample calls take the list alone. ``shared`` = (cmd, q, qd, q_meas, flags
    (n_driver_flags(n),)) are the caller's arrays (the Python side writes the command into
    cmd, reads q and q_meas, and clears flags[D_VALID] when it changes the plant row,
    e.g. a held load), x0 is copied.
    """
    n = x0.shape[0]
    x = np.zeros(n)
    for m in range(n):
        x[m] = x0[m]
    st = _make_state(x, shared, run.p, run.ip, cm)
    context = TypedList()
    context.append(DriverContext(dyn, dynp, jac, cm, run, rec, st))
    return context


def _driver_start(context: Any, q_start: np.ndarray, u0: np.ndarray, compiled_sensors: bool) -> int:
    """Start a driver run (:func:`_begin`) holding u0, and read the joint state at t = 0 (:func:`_sense`).

    As simulate(): the sensors (compiled_sensors: AngleSensors in compiled code) are
    reset and read once at q_start (the controller's reset, made in Python), then
    read again at t = 0 at the state's angles (the first update).
    """
    ctx = context[0]
    run, rec, st = ctx.run, ctx.rec, ctx.st
    st.flags[D_SENSORS] = 1 if compiled_sensors else 0
    code = _begin(run, rec, st, q_start)
    if code != OK:
        return code
    for i in range(u0.shape[0]):
        st.cmd[i] = u0[i]
    return _sense(run, rec, st, 0.0)


def _driver_period(context: Any) -> int:
    """One control period of a driver run under st.cmd (:func:`_advance`); OK or the error code."""
    ctx = context[0]
    return _advance(ctx.dyn, ctx.dynp, ctx.jac, ctx.cm, ctx.run, ctx.rec, ctx.st)


# --- compiled entry points (explicit signatures: compiled once, cached) --------------------------------
_F1 = types.Array(types.float64, 1, "C")
_F2 = types.Array(types.float64, 2, "C")
_F3 = types.Array(types.float64, 3, "C")
_I1 = types.Array(types.int64, 1, "C")
_I2 = types.Array(types.int64, 2, "C")
_DYN = GENERATED_DYNAMICS_TYPE
_JAC = GENERATED_FRAME_JACOBIAN_TYPE


def _empty_model() -> fast.CompiledModel:
    """A CompiledModel of no joints (its numba type is every model's)."""
    i1, f1, f2 = np.zeros(0, np.int64), np.zeros(0), np.zeros((0, 0))
    return fast.CompiledModel(0, 0, 0, 0, i1, i1, i1, i1, i1, i1, f2, f2, f2, f1, f1, i1, f2)


def _model_type() -> Any:
    """Numba type of a :class:`wristdyn.model.compiled_dynamics.CompiledModel` (the same for every model)."""
    return numba.typeof(_empty_model())


_MODEL = _model_type()


def _rhs_entry(
    dyn: Callable[..., None],
    dynp: Callable[..., None],
    jac: Callable[..., None],
    p: np.ndarray,
    ip: np.ndarray,
    t: float,
    x: np.ndarray,
    cmd: np.ndarray,
    dx: np.ndarray,
    out: np.ndarray,
) -> None:
    """One rhs evaluation from Python (tests, diagnostics): dx and the outputs."""
    wk = _make_work(p, ip)
    _rhs(PlantData(dyn, dynp, jac, p, ip), t, x, cmd, dx, out, True, wk)


def _feedforward_entry(
    dyn: Callable[..., None],
    dynp: Callable[..., None],
    cm: fast.CompiledModel,
    p: np.ndarray,
    ip: np.ndarray,
    kp: np.ndarray,
    refs: np.ndarray,
    u_ff: np.ndarray,
) -> None:
    """Feedforward commands of reference rows (m, 3n) into u_ff (n·m,) (tests)."""
    wk = _make_work(p, ip)
    n = ip[I_N_ACTUATORS]
    out = np.zeros(n)
    for r in range(refs.shape[0]):
        _feedforward(dyn, dynp, p, ip, kp, refs[r], wk, out)
        for i in range(n):
            u_ff[n * r + i] = out[i]


def _controller_entry(
    dyn: Callable[..., None],
    dynp: Callable[..., None],
    jac: Callable[..., None],
    p: np.ndarray,
    ip: np.ndarray,
    kp: np.ndarray,
    reset: tuple[float, np.ndarray, np.ndarray],
    samples: tuple[np.ndarray, np.ndarray, np.ndarray],
    out: np.ndarray,
    u_ff: np.ndarray,
) -> None:
    """PIDController: reset(*reset), then update(times[r], q_meas[r], refs[r]) into out[r] (tests).

    ``reset`` = (t_reset, q_reset, u0), ``samples`` = (times, q_meas, refs).
    """
    t_reset, q_reset, u0 = reset
    times, q_meas, refs = samples
    wk = _make_work(p, ip)
    cs = np.zeros(1 + 4 * q_meas.shape[1])  # _pid_reset's layout
    pd = PlantData(dyn, dynp, jac, p, ip)
    _pid_reset(kp, cs, t_reset, q_reset, u0)
    for r in range(times.shape[0]):
        _pid_update(pd, kp, cs, times[r], q_meas[r], refs[r], wk, u_ff[r], out[r])


def _sensor_entry(
    kp: np.ndarray, times: np.ndarray, q: np.ndarray, noise: np.ndarray, out: np.ndarray, stats: np.ndarray
) -> None:
    """AngleSensors after reset(): measure(times[r], q[r]) into out[r] (tests)."""
    ss = np.zeros(2 * q.shape[1] + 1)  # _measure's layout
    _sensor_reset(ss)
    for r in range(times.shape[0]):
        code = _measure(kp, ss, times[r], q[r], noise, stats, out[r])
        if code != OK:
            stats[ST_CODE] = code
            return


def _equilibrium_entry(
    dyn: Callable[..., None],
    dynp: Callable[..., None],
    jac: Callable[..., None],
    cm: fast.CompiledModel,
    p: np.ndarray,
    ip: np.ndarray,
    s0: np.ndarray,
    x_out: np.ndarray,
    u_out: np.ndarray,
    info: np.ndarray,
) -> int:
    """Compiled equilibrium_state (see :func:`compiled_equilibrium`)."""
    wk = _make_work(p, ip)
    return _equilibrium(dyn, dynp, jac, p, ip, s0, x_out, u_out, info, wk)


def _required_forces_entry(
    dyn: Callable[..., None],
    dynp: Callable[..., None],
    jac: Callable[..., None],
    cm: fast.CompiledModel,
    p: np.ndarray,
    ip: np.ndarray,
    s0: np.ndarray,
    out: np.ndarray,
) -> None:
    """The forces the actuators must give at rest at s0, b_s − F_ext, into out (n,) (tests)."""
    wk = _make_work(p, ip)
    _required_forces(dyn, dynp, jac, p, ip, s0, wk, out)


def _driver_types() -> tuple[Any, Any, Any]:
    """Numba types of DriverRun, DriverRecords and DriverState (the same for every model and run)."""
    f1, f2, i1 = np.zeros(0), np.zeros((0, 0)), np.zeros(0, np.int64)
    ip = np.zeros(I_ACTUATOR + 3 * N_ACTUATOR_INTS + 3, dtype=np.int64)
    ip[I_NQ] = ip[I_NV] = ip[I_N_ACTUATORS] = 3
    for k in range(3):
        ip[I_ACTUATOR + k * N_ACTUATOR_INTS + AC_ROD_V] = -1
    model = _empty_model()
    work, data = python_function(_make_work)(f1, ip), python_function(_make_data)(model)
    state = DriverState(f1, f1, f1, f1, f1, f1, i1, f2, f1, f1, f1, f1, work, data, np.zeros((0, 0, 0)), i1, f1)
    run = DriverRun(f1, i1, f1, f1, i1, f1, f1)
    records = DriverRecords(i1, f2, f2, f2, i1, f1, f1)
    with warnings.catch_warnings():
        # The generated kernels travel as first-class function types, as in every entry's signature
        # (numba calls the feature experimental; it is what lets one compilation serve every model).
        warnings.simplefilter("ignore", NumbaExperimentalFeatureWarning)
        kernel = types.Tuple([_DYN, _DYN, _JAC])
        context = types.NamedTuple([*kernel.types, *numba.typeof((model, run, records, state)).types], DriverContext)
        context_list = types.ListType(context)
    return numba.typeof(run), numba.typeof(records), context_list


_DRIVER_RUN, _DRIVER_RECORDS, _DRIVER_CONTEXT = _driver_types()
_RUN_INPUTS = numba.typeof(RunInputs(np.zeros(0), np.zeros(0), np.zeros(0), np.zeros((0, 0)), np.zeros((0, 0))))
_RUN_SIGNATURE = types.void(_DYN, _DYN, _JAC, _MODEL, _DRIVER_RUN, _DRIVER_RECORDS, _RUN_INPUTS)


N_SUMMARY = 15
"""Per-run summary columns of :func:`run_batch` (the wrist's: 5n with n = 3): final q (n), max |e| (n), RMS e (n),
final q̇ (n), peak |F| (n)."""

_EQUILIBRIUM_SIGNATURE = types.int64(_DYN, _DYN, _JAC, _MODEL, _F1, _I1, _F1, _F1, _F1, _F1)
_F2_, _I1_, _F1_ = np.zeros((0, 0)), np.zeros(0, np.int64), np.zeros(0)
_BATCH_INPUTS = numba.typeof(BatchInputs(_F2_, _I1_, _F2_, _F2_, _F2_, _F2_, _F2_, _F2_, _I1_, _F1_, _F1_))
_F3_, _I2_ = np.zeros((0, 0, 0)), np.zeros((0, 0), np.int64)
_BATCH_OUTPUTS = numba.typeof(BatchOutputs(_I2_, _F3_, _F3_, _F3_, _I2_, _F2_, _F2_, _F2_, _F2_))
_BATCH_SIGNATURE = types.void(
    types.FunctionType(_RUN_SIGNATURE),
    types.FunctionType(_EQUILIBRIUM_SIGNATURE),
    types.UniTuple(types.int64, 2), _DYN, _DYN, _JAC, _MODEL, _BATCH_INPUTS, _BATCH_OUTPUTS, types.boolean,
)  # fmt: skip


def _batch_rows(
    run: Callable[..., None],
    equilibrium: Callable[..., int],
    rows: tuple[int, int],
    dyn: Callable[..., None],
    dynp: Callable[..., None],
    jac: Callable[..., None],
    cm: fast.CompiledModel,
    inputs: BatchInputs,
    outputs: BatchOutputs,
    keep: bool,
) -> None:
    """Rows start..stop-1 (``rows``) of a batch: equilibrium, run and summary per row (compiled ``nogil``).

    ``run`` and ``equilibrium`` are the compiled entry points, passed as typed function
    pointers: called, not linked in, so their code is not optimised once more here.
    With ``keep``, every row's records are kept in outputs (else each row reuses one set).
    """
    start, stop = rows
    prows, ip, krows, s0, q_start = inputs.prows, inputs.ip, inputs.krows, inputs.s0, inputs.q_start
    ref, cmds, noise, irun, frun, atol = inputs.ref, inputs.cmds, inputs.noise, inputs.irun, inputs.frun, inputs.atol
    rec_k, rec_x, rec_cmd, rec_aux = outputs.rec_k, outputs.rec_x, outputs.rec_cmd, outputs.rec_aux
    stats, fstats, x0s, errs, summary = outputs.stats, outputs.fstats, outputs.x0s, outputs.errs, outputs.summary
    n_state = x0s.shape[1]
    n_rec = rec_k.shape[1]
    n = ip[I_N_ACTUATORS]
    info = np.zeros(3)
    u0 = np.zeros(n)
    if not keep:
        rx = np.zeros((n_rec, n_state))
        rc = np.zeros((n_rec, n))
        ra = np.zeros((n_rec, ip[I_N_AUX]))
    for r in range(start, stop):
        p = prows[r]
        x0 = x0s[r]
        code = equilibrium(dyn, dynp, jac, cm, p, ip, s0[r], x0, u0, info)
        if code != OK:
            stats[r, ST_CODE] = code
            fstats[r, FS_INFO] = info[0]
            fstats[r, FS_INFO + 1] = info[1]
            fstats[r, FS_INFO + 2] = info[2]
            continue
        rk = rec_k[r]
        if keep:
            rx, rc, ra = rec_x[r], rec_cmd[r], rec_aux[r]
        row_noise = noise[r] if noise.shape[0] > 1 else noise[0]
        run(
            dyn, dynp, jac, cm, DriverRun(p, ip, krows[r], row_noise, irun, frun, atol),
            DriverRecords(rk, rx, rc, ra, stats[r], fstats[r], errs[r]), RunInputs(x0, u0, q_start[r], ref, cmds),
        )  # fmt: skip
        m = stats[r, ST_RECORDS]
        for i in range(n):  # the channels q, q̇ and forces at 0, n and 2n (wristdyn.state.aux_offsets)
            peak = 0.0
            total = 0.0
            force = 0.0
            for jj in range(m):
                e = ref[rk[jj], i] - ra[jj, i]
                peak = max(peak, abs(e))
                total += e * e
                force = max(force, abs(ra[jj, 2 * n + i]))
            if m > 0:
                summary[r, i] = ra[m - 1, i]
                summary[r, n + i] = peak
                summary[r, 2 * n + i] = math.sqrt(total / m)
                summary[r, 3 * n + i] = ra[m - 1, n + i]
                summary[r, 4 * n + i] = force


_ENTRY_SPECS: dict[str, tuple[Callable[..., Any], Any, bool]] = {
    "driver_context": (
        _driver_context,
        _DRIVER_CONTEXT(
            _DYN, _DYN, _JAC, _MODEL, _DRIVER_RUN, _DRIVER_RECORDS, _F1, types.Tuple((_F1, _F1, _F1, _F1, _I1))
        ),
        False,
    ),
    "driver_start": (_driver_start, types.int64(_DRIVER_CONTEXT, _F1, _F1, types.boolean), False),
    "driver_period": (_driver_period, types.int64(_DRIVER_CONTEXT), False),
    "rhs": (_rhs_entry, types.void(_DYN, _DYN, _JAC, _F1, _I1, types.float64, _F1, _F1, _F1, _F1), False),
    "feedforward": (_feedforward_entry, types.void(_DYN, _DYN, _MODEL, _F1, _I1, _F1, _F2, _F1), False),
    "controller": (
        _controller_entry,
        types.void(
            _DYN,
            _DYN,
            _JAC,
            _F1,
            _I1,
            _F1,
            types.Tuple((types.float64, _F1, _F1)),
            types.Tuple((_F1, _F2, _F2)),
            _F2,
            _F2,
        ),
        False,
    ),
    "sensors": (_sensor_entry, types.void(_F1, _F1, _F2, _F1, _F2, _I1), False),
    "equilibrium": (_equilibrium_entry, _EQUILIBRIUM_SIGNATURE, False),
    "required_forces": (_required_forces_entry, types.void(_DYN, _DYN, _JAC, _MODEL, _F1, _I1, _F1, _F1), False),
    "run": (python_function(_run_core), _RUN_SIGNATURE, False),
    "batch": (_batch_rows, _BATCH_SIGNATURE, True),
}
"""Compiled entry points: Python function, explicit signature, nogil (callable from threads)."""
_ENTRIES: dict[str, Any] = {}


def entry(name: str) -> Any:
    """A compiled entry point, compiled (or loaded from numba's cache) on first use.

    Compiling lazily keeps ``import wristdyn.sim.compiled`` cheap; the explicit signatures
    (generated kernels as typed function arguments) make one compilation serve every
    model, and ``cache=True`` keeps it on disk.

    Args:
        name: One of ``rhs``, ``feedforward``, ``controller``, ``sensors``,
            ``equilibrium``, ``run``, ``batch``, ``driver_context``, ``driver_start``,
            ``driver_period`` (the last three: :mod:`wristdyn.sim.driver`'s).
    """
    found = _ENTRIES.get(name)
    if found is None:
        function, signature, nogil = _ENTRY_SPECS[name]
        with numba_cache_in(cache_directory()), warnings.catch_warnings():
            # PlantData holds the generated kernels as first-class functions (numba: "experimental").
            warnings.simplefilter("ignore", NumbaExperimentalFeatureWarning)
            found = njit(signature, cache=True, nogil=nogil)(function)
        _ENTRIES[name] = found
    return found


def warmup(names: Sequence[str] = tuple(_ENTRY_SPECS), wrist: Wrist | None = None) -> dict[str, float]:
    """Compile (cold cache) or load (warm cache) entry points, and time each [s].

    Args:
        names: Entry points (default: all).
        wrist: Also generate and compile (or load) this wrist's kernels (timed as ``"kernels"``),
            so that a first run of it is not timed with their compilation.
    """
    times = {}
    for name in names:
        start = time.perf_counter()
        entry(name)
        times[name] = time.perf_counter() - start
    if wrist is not None:
        start = time.perf_counter()
        _kernels(wrist)
        times["kernels"] = time.perf_counter() - start
    return times

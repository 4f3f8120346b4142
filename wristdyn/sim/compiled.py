"""Compiled closed-loop simulation engine (numba, nopython): the same model as the Python one, fast.

:class:`wristdyn.sim.plant.Plant` and :func:`wristdyn.sim.simulation.simulate` stay the
reference. The compiled engine packs every constant of a Plant into flat float64/int64
arrays (:class:`~wristdyn.sim.compiled_plant.CompiledPlant`, :mod:`wristdyn.sim.packing`) and
runs the whole loop — sensors, PID with feedforward, Dormand–Prince 5(4) (or RK4)
per control period, records — in one ``@njit`` call, with the same formulas in the
same order:

* :func:`_rhs` is ``Plant.rhs``: both call the same circuit function
  (:func:`wristdyn.hydraulics.circuit.circuit`: valves, flows, chamber rates, forces
  and the loss integrands, on the packed row of :mod:`wristdyn.hydraulics.layout`) and
  add only the mechanics; the equilibrium is the one solver of
  :mod:`wristdyn.hydraulics.equilibrium`, fed the kernels' required forces.
* The rigid-body terms come from :func:`wristdyn.model.codegen.generate_actuator_dynamics`:
  kernels generated from the wrist's augmented Pinocchio model (cylinder bodies
  included) and checked against Pinocchio in ``tests/test_fast.py``. A payload is
  a point mass at the tool point P, and M_s, b_s and the potential energy are
  linear in its mass, so the payload is *data*, not code: one kernel for the
  unloaded wrist plus one for a 1 kg point mass at P give ``M_s = M_s0 + m·M_s1``
  and ``b_s = b_s0 + m·b_s1`` for every payload. Generating a kernel per payload
  would compile for seconds each time; this way a payload sweep, or simulate() with
  a new payload, compiles nothing.
* The integrator is ``python_engine.dopri_interval`` (same tableau, error norm, step
  control, restart each control period, FSAL within it), with two exact savings:
  the rhs depends on the command only through the spool equations
  (:func:`~wristdyn.hydraulics.circuit.spool_rates`), so the restart stage is the previous interval's last stage
  with those entries recomputed, and the outputs a record needs (forces, flows, M_s
  for the kinetic energy) are those of that stage: the same numbers as fresh
  evaluations, seven rhs calls per control period become six, records cost none.
* Sensors and PID reproduce :class:`~wristdyn.control.controller.AngleSensors` and
  :class:`~wristdyn.control.controller.PIDController` exactly; the sensors' Gaussian draws are
  made beforehand by the same ``numpy.random.default_rng(seed)`` in the same order
  (:func:`sensor_noise`), so the noise sequence is bit-identical.
* Failures come back as an error code and the state; Python raises the same
  :class:`~wristdyn.errors.SimulationError` as the Python engine.

Performance notes: inner functions that allocate nothing are compiled without
numba's reference counting (``_flat``): otherwise every call increfs and decrefs
each array it touches, which cost more than the arithmetic of the small functions
here. The ``run`` entry point is ``_run_core`` itself, and the batch calls ``run``
and ``equilibrium`` through typed function pointers: numba re-optimises linked
callee code in every caller, so each layer would add compile time.

The engine's modules, one idea each: :mod:`~wristdyn.sim.packing` (the packed rows and their
layouts), :mod:`~wristdyn.sim.mechanics` (coordinates, M_s, b_s, loads, solves),
:mod:`~wristdyn.sim.rhs`, :mod:`~wristdyn.sim.integrators` (DOPRI5 and RK4, sharing the
stage sum and the step acceptance), :mod:`~wristdyn.sim.loop` (sensors, PID, records, one
control period, the run), :mod:`~wristdyn.sim.run_data` (the NamedTuples they pass),
:mod:`~wristdyn.sim.entries` (typed entry points), :mod:`~wristdyn.sim.engine_cache` (their
keyed cache), :mod:`~wristdyn.sim.kernels` and :mod:`~wristdyn.sim.compiled_plant` (the
Python side of a plant), :mod:`~wristdyn.sim.batch` (:func:`~wristdyn.sim.batch.run_batch`:
N wrists of different parameters, rows shared among threads, one compiled kernel) and
:mod:`~wristdyn.sim.benchmark`.

This module: :func:`unsupported_reason` (None if the compiled engine can run a
configuration), :func:`compiled_equilibrium`, :func:`run_compiled` (one run, a dict of the
:class:`~wristdyn.sim.result.SimResult` fields), :func:`measure_sequence` and
:func:`controller_sequence` (the ported sensors and controller, for tests).
:mod:`wristdyn.sim.driver` runs a Python controller on the same per-period code
(:func:`~wristdyn.sim.loop._advance`, which ``_run_core`` loops over) through the
``driver_*`` entries: one compiled call per control sample. Every ``@njit`` function is
cached on disk (``cache=True``); the entry points (:func:`~wristdyn.sim.entries.entry`,
:func:`~wristdyn.sim.entries.warmup`) are compiled on first use, with explicit signatures that take the
generated kernels as typed function arguments, so they compile once for every model.

numba keys a function's disk cache on its own file only, but the machine code here
also holds what it calls and reads from other modules (:mod:`wristdyn.linkage.compiled_linkage`'s
linkage law, :mod:`wristdyn.model.compiled_dynamics`'s kinematics, the state layout of
:mod:`wristdyn.sim.plant`). So the engine's cache lives in a directory named after
:func:`~wristdyn.sim.engine_cache.cache_key`, a hash of those sources and values and of
every engine module's source (:func:`~wristdyn.sim.engine_cache.cache_directory`): a
change to any of them compiles afresh instead of loading stale code.
"""

from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING, Any

import numpy as np

from .._memo import IdentityMemo
from ..control.controller import DEFAULT_GAINS, AngleSensors, PIDController
from ..errors import InputShapeError, ParameterError, SimulationError, UsageError, WristdynError
from ..model import compiled_dynamics as fast
from ..state import (
    ENERGY_NAMES,
    MAX_LOG_PRESSURE,
    N_AUX,
    OUTPUT_NAMES,
    QUADRATURES,
    STATE_NAMES,
    STATE_SCALES,
    aux_offsets,
    flow_names,
    pressure_names,
)
from .compiled_plant import CompiledPlant
from .entries import entry
from .kernels import _mechanical_model, _payload_between
from .packing import (
    ERR_COMMAND,
    ERR_EQ_INFEASIBLE,
    ERR_NON_FINITE,
    ERR_PRESSURE,
    ERR_STEP_UNDERFLOW,
    ERR_STROKE,
    FS_INFO,
    FS_P_MIN,
    FS_STEP,
    FS_TIME,
    G_CAV_THRESHOLD,
    INTEGRATOR_CODES,
    N_RUN_FLOATS,
    N_RUN_INTS,
    OK,
    R_INTEGRATOR,
    R_N_BASE,
    R_N_SUB,
    R_OPEN_LOOP,
    R_PER_CONTROL,
    R_PER_SAMPLE,
    RF_BASE,
    RF_H0,
    RF_H_MAX,
    RF_TOLERANCE,
    ST_CAVITATION,
    ST_CODE,
    ST_JACOBIANS,
    ST_LU,
    ST_RECORDS,
    ST_REJECTED,
    ST_RHS,
    ST_STEPS,
    error_message,
    n_fstatus,
    n_status,
    pack_controller,
    sensor_noise,
)
from .result import SimResult
from .run_data import DriverRecords, DriverRun, RunInputs
from .timing import DEFAULT_INTEGRATION, Integration, Timing, timing

if TYPE_CHECKING:
    from ..model.wrist import Wrist


def measure_sequence(sensors: AngleSensors, times: Any, angles: Any) -> np.ndarray:
    """The compiled AngleSensors: ``reset()``, then ``measure(times[r], angles[r])`` for every r.

    Args:
        sensors: The sensors (channel parameters and seed).
        times: Non-decreasing measurement times (m,) [s].
        angles: True joint angles (m, channels) [rad].

    Returns:
        Measured angles (m, channels) [rad], the same numbers as the Python sensors.
    """
    channels = len(sensors.params)
    ts = np.array(times, dtype=float).reshape(-1)
    qs = np.array(angles, dtype=float).reshape(len(ts), channels)
    gains = DEFAULT_GAINS if channels == 3 else (DEFAULT_GAINS[0],) * channels
    kp = pack_controller(gains, sensors=sensors)
    out = np.zeros((len(ts), channels))
    stats = np.zeros(n_status(channels), dtype=np.int64)
    entry("sensors")(kp, ts, qs, sensor_noise(sensors, len(ts)), out, stats)
    return out


def controller_sequence(
    cplant: CompiledPlant,
    controller: PIDController,
    reset: tuple[float, Any, Any],
    times: Any,
    measured: Any,
    references: Any,
) -> tuple[np.ndarray, np.ndarray]:
    """The compiled PIDController: ``reset(*reset)``, then ``update(times[r], measured[r], references[r])``.

    Args:
        cplant: The plant (its model serves the feedforward).
        controller: The controller (gains, feedforward model and circuit).
        reset: (t [s], q_measured (n,) [rad], initial_command (n,) [-]).
        times: Update times (m,) [s].
        measured: Measured angles (m, n) [rad].
        references: Reference rows (m, 3n): q [rad], q̇ [rad/s], q̈ [rad/s^2].

    Returns:
        (commands (m, n), feedforward parts (m, n)) [-].
    """
    n = cplant.n
    ts = np.array(times, dtype=float).reshape(-1)
    qs = np.array(measured, dtype=float).reshape(len(ts), n)
    refs = np.array(references, dtype=float).reshape(len(ts), 3 * n)
    t_reset, q_reset, u0 = reset
    out, u_ff = np.zeros((len(ts), n)), np.zeros((len(ts), n))
    k = cplant.kernels
    entry("controller")(
        k.dynamics, k.payload_dynamics, k.frame_jacobian, cplant.params, cplant.ints,
        cplant.controller_parameters(controller, None),
        (float(t_reset), np.array(q_reset, dtype=float), np.array(u0, dtype=float)), (ts, qs, refs), out, u_ff,
    )  # fmt: skip
    return out, u_ff


# --- Python side: what the engine supports, equilibrium, one run ----------------------------------------
_COMPILE_ERRORS: IdentityMemo[str | None] = IdentityMemo()


def _compile_error(wrist: Wrist) -> str | None:
    """Why the wrist's mechanical model cannot be compiled, or None; remembered per wrist (as its kernels are)."""
    return _COMPILE_ERRORS.remembered((wrist,), lambda: _compile_check(wrist))


def _compile_check(wrist: Wrist) -> str | None:
    """:func:`_compile_error` computed: compile the mechanical model once."""
    try:
        fast.compile_model(_mechanical_model(wrist))
    except WristdynError as exc:
        return f"the mechanical model cannot be compiled: {exc}"
    return None


def unsupported_reason(
    wrist: Wrist,
    *,
    f_tool: Any = None,
    disturbance: Any = None,
    controller: Any = None,
    sensors: Any = None,
    valve_commands: Any = None,
    integrator: str = "dopri5",
    payload: float = 0.0,
    base_motion: Any = None,
    driver: bool = False,
) -> str | None:
    """Why the compiled engine cannot run a simulate() configuration, or None if it can.

    With ``driver``: why :mod:`wristdyn.sim.driver` (any controller and sensors called from
    Python once per control sample, the plant compiled between samples) cannot run it.
    The fully compiled loop takes constant loads only; the driver also takes a callable
    f_tool and a callable disturbance: functions of time only, sampled at
    both ends of each control period and interpolated linearly inside it, and a moving base
    (base_motion, sampled likewise: :mod:`wristdyn.sim.base_motion`); a wrist without cylinder
    bodies runs on its own tree.

    Args:
        wrist: The wrist passed to simulate() (without payload).
        f_tool: simulate()'s f_tool: None or a constant (3,)/(6,) (a callable: driver only).
        disturbance: simulate()'s disturbance: None or a constant (3,) (a callable: driver only).
        controller: The controller (None: the default PIDController); only
            :class:`~wristdyn.control.controller.PIDController` itself is compiled, and its
            feedforward model must be the wrist, with or without a payload at P.
        sensors: None or :class:`~wristdyn.control.controller.AngleSensors` itself.
        valve_commands: Open-loop commands: None, a callable or an (n, 3) array.
        integrator: ``"dopri5"`` or ``"rk4"``.
        payload: The payload at P [kg].
        base_motion: simulate()'s base_motion: None (a fixed base), or a callable (driver only).
        driver: Ask for the driver instead (the controller and sensors are then not checked).

    Returns:
        A one-line reason, or None.
    """
    compile_error = _compile_error(wrist)
    if compile_error is not None:
        return compile_error
    if callable(f_tool) and not driver:
        return "f_tool is a callable (sampled per control period by the driver; the compiled loop takes a constant)"
    if callable(disturbance) and not driver:
        return "a disturbance callable (sampled per control period by the driver; the compiled loop takes a constant)"
    if base_motion is not None and not driver:
        return "a moving base (base_motion: sampled per control period by the driver; the compiled loop has none)"
    if integrator not in INTEGRATOR_CODES:
        return f"unknown integrator {integrator!r}"
    if not (math.isfinite(payload) and payload >= 0.0):
        return "invalid payload"
    if driver:
        return None
    if sensors is not None and type(sensors) is not AngleSensors:
        return f"custom sensors ({type(sensors).__name__}) are not compiled"
    if valve_commands is None and controller is not None:
        if type(controller) is not PIDController:
            return f"a custom controller ({type(controller).__name__}) is not compiled"
        if controller.feedforward:
            if controller.wrist is None:
                return "the controller's feedforward has no model"
            if controller.wrist is not wrist and _payload_between(controller.wrist, wrist) is None:
                return "the controller's feedforward model is not the simulated wrist (with or without payload)"
    return None


def compiled_equilibrium(cplant: CompiledPlant, s0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`wristdyn.sim.simulation.equilibrium_state`, compiled (a damped Newton solve of the same equations).

    Args:
        cplant: The compiled plant.
        s0: Actuator coordinates at rest [m, m, rad].

    Returns:
        (x0 (state length,), equilibrium spool commands (n,)), equal to equilibrium_state's
        to the solvers' tolerance.

    Raises:
        SimulationError: If the supply cannot hold the static load or no equilibrium is found.
        InputShapeError: If s0 is not (n,).
    """
    cplant._fixed_base_only("compiled_equilibrium")
    n = cplant.n
    start = np.ascontiguousarray(s0, dtype=float)
    if start.shape != (n,):
        raise InputShapeError("s0", start.shape, f"({n},)")
    x0, u0, info = np.zeros(cplant.state.length), np.zeros(n), np.zeros(3)
    code = entry("equilibrium")(*cplant._args(), cplant.params, cplant.ints, start, x0, u0, info)
    if code != OK:
        raise _equilibrium_error(cplant, code, info)
    return x0, u0


def _equilibrium_error(cplant: CompiledPlant, code: int, info: np.ndarray) -> SimulationError:
    mechanism = cplant.mechanism
    if ERR_EQ_INFEASIBLE <= code < ERR_EQ_INFEASIBLE + mechanism.n:
        i = code - ERR_EQ_INFEASIBLE
        unit = "N.m" if mechanism.motors[i] else "N"
        return SimulationError(
            f"the supply cannot hold the static load on {mechanism.joint_names[i]}: it needs "
            f"{info[0]:.1f} {unit}, the circuit can give [{info[1]:.1f}, {info[2]:.1f}]",
            0.0,
            {"required": float(info[0]), "lowest": float(info[1]), "highest": float(info[2])},
        )
    return SimulationError(
        f"no static equilibrium found at s0 (residual {info[0]:.3g})", 0.0, {"residual": float(info[0])}
    )


def state_names(cplant: CompiledPlant) -> tuple[str, ...]:
    """The names of the core states (strokes, rates, pressures, spools) of a plant, as errors report them.

    The wrist's are :data:`~wristdyn.state.STATE_NAMES`; another mechanism's are its actuators' names
    (``<name>``, ``<name>_dot``), :func:`~wristdyn.state.pressure_names` and ``u_<name>``.
    """
    if cplant.plant is not None:
        return STATE_NAMES
    names = cplant.mechanism.names
    return (*names, *(f"{a}_dot" for a in names), *pressure_names(names), *(f"u_{a}" for a in names))


def _run_error(cplant: CompiledPlant, code: int, t: float, state: np.ndarray, info: float) -> SimulationError:
    """The SimulationError the Python engine raises for an error code of the compiled one."""
    mechanism, layout = cplant.mechanism, cplant.state
    message = error_message(code, mechanism.names, mechanism.joint_names)
    names = state_names(cplant)
    if code == ERR_STEP_UNDERFLOW:
        return SimulationError(message, t, dict(zip(names, state[: layout.spool_rate].tolist(), strict=True)))
    if code == ERR_COMMAND:
        return SimulationError(message, t, {"command": float(np.nan_to_num(info))})
    if code in (ERR_NON_FINITE, ERR_PRESSURE) or ERR_STROKE <= code < ERR_STROKE + mechanism.n:
        problem = cplant.state_problem(state) or message
        shown = np.nan_to_num(state[: layout.spool_rate], nan=math.nan).copy()
        clipped = np.clip(np.nan_to_num(state, nan=0.0), -700.0, 700.0)
        with np.errstate(over="ignore", invalid="ignore"):
            if cplant.plant is not None:
                shown[layout.supply : layout.spool] = cplant.plant.pressures(clipped)
            else:
                z = np.minimum(clipped[layout.supply : layout.spool], MAX_LOG_PRESSURE)
                shown[layout.supply : layout.spool] = mechanism.fluid.vapour_pressure + np.exp(z)
        return SimulationError(problem, t, dict(zip(names, shown.tolist(), strict=True)))
    return SimulationError(message, t, {"code": float(code)})


def sample_reference(reference: Any, times: np.ndarray) -> np.ndarray:
    """A reference at many times as (n, 9) rows (q, q̇, q̈).

    Args:
        reference: A :mod:`wristdyn.trajectory` object (or anything ``as_trajectory``
            accepts); ``sample_many(times) -> (q, qd, qdd)`` is used when it has one.
        times: Sample times (n,) [s].
    """
    from ..trajectory import as_trajectory

    trajectory = as_trajectory(reference)
    many = getattr(trajectory, "sample_many", None)
    if many is not None:
        q, qd, qdd = many(times)
        return np.array(np.hstack([np.asarray(q), np.asarray(qd), np.asarray(qdd)]), dtype=float)
    rows = []
    for t in times.tolist():
        sample = trajectory.sample(t)
        rows.append(np.concatenate([np.asarray(sample.q), np.asarray(sample.qd), np.asarray(sample.qdd)]))
    return np.array(rows, dtype=float)


def _reference_rows(reference: Any, grid: Timing, n: int = 3) -> np.ndarray:
    """The reference of n joints at the base instants as (n_base + 1, 3n) rows (q, q̇, q̈)."""
    if isinstance(reference, tuple) and len(reference) == 3:
        arrays = [np.asarray(a, dtype=float).reshape(len(np.asarray(a)), -1) for a in reference]
        ref = np.array(np.hstack(arrays), dtype=float)
    elif isinstance(reference, np.ndarray) and reference.ndim == 2 and reference.shape[1] == 3 * n:
        ref = np.array(reference, dtype=float)
    else:
        return sample_reference(reference, grid.times)
    if ref.shape != (grid.n_base + 1, 3 * n) or not np.all(np.isfinite(ref)):
        raise ParameterError(
            "reference", ref.shape, f"finite (q, qd, qdd) arrays of {grid.n_base + 1} rows of {n} joints each"
        )
    return ref


def _command_rows(valve_commands: Any, grid: Timing, n: int = 3) -> np.ndarray:
    times = grid.control_times
    if callable(valve_commands):
        rows = np.zeros((len(times), n))
        for r, tk in enumerate(times.tolist()):
            command = np.clip(np.asarray(valve_commands(tk), dtype=float), -1.0, 1.0)
            if command.shape != (n,) or not np.all(np.isfinite(command)):
                raise ParameterError("valve_commands", command.tolist(), f"({n},) finite commands")
            rows[r] = command
        return rows
    rows = np.clip(np.asarray(valve_commands, dtype=float), -1.0, 1.0)
    if rows.shape != (len(times), n) or not np.all(np.isfinite(rows)):
        raise ParameterError("valve_commands", rows.shape, f"finite commands of shape ({len(times)}, {n})")
    return np.ascontiguousarray(rows)


def _results(
    cplant: CompiledPlant,
    grid: Timing,
    ref: np.ndarray,
    rec_k: np.ndarray,
    rec_x: np.ndarray,
    rec_cmd: np.ndarray,
    rec_aux: np.ndarray,
    stats: np.ndarray,
    fstats: np.ndarray,
) -> dict[str, Any]:
    """The SimResult fields of a finished run's records ((N, n) arrays; the channels named after the actuators)."""
    n, layout, names = cplant.n, cplant.state, cplant.mechanism.names
    a = aux_offsets(n)
    j = int(stats[ST_RECORDS])
    x = rec_x[:j]
    aux = rec_aux[:j]
    q_index = {name: layout.quadrature + i for i, name in enumerate(QUADRATURES)}
    energy = {k: x[:, q_index[k]].copy() for k in QUADRATURES if not k.endswith("volume")}
    energy.update({name: aux[:, a.energy + i].copy() for i, name in enumerate(ENERGY_NAMES)})
    volume = {k: x[:, q_index[k]].copy() for k in QUADRATURES if k.endswith("volume")}
    volume["geometric"] = aux[:, a.geometric].copy()
    p_v = cplant.mechanism.fluid.vapour_pressure
    nodes = pressure_names(names)
    return {
        "t": rec_k[:j] * grid.base,
        "q": aux[:, a.q : a.q + n].copy(),
        "qd": aux[:, a.qd : a.qd + n].copy(),
        "q_ref": ref[rec_k[:j], 0:n].copy(),
        "s": x[:, 0:n].copy(),
        "sd": x[:, layout.rate : layout.rate + n].copy(),
        "pressures": {name: p_v + np.exp(x[:, layout.supply + m]) for m, name in enumerate(nodes)},
        "spool": x[:, layout.spool : layout.spool_rate].copy(),
        "command": rec_cmd[:j].copy(),
        "actuator_force": aux[:, a.force : a.force + n].copy(),
        "flows": {name: aux[:, a.flow + i].copy() for i, name in enumerate(flow_names(names))},
        "energy": energy,
        "volume": volume,
        "cavitation_events": {name: int(stats[ST_CAVITATION + m]) for m, name in enumerate(nodes)},
        "min_pressure": {name: float(fstats[FS_P_MIN + m]) for m, name in enumerate(nodes)},
        "step": float(fstats[FS_STEP]),
        "control_period": grid.control_period,
    }


def run_compiled(
    cplant: CompiledPlant,
    x0: np.ndarray | None,
    u_eq: np.ndarray | None,
    q_start: Any,
    reference: Any,
    duration: float,
    *,
    controller: PIDController | None = None,
    sensors: AngleSensors | None = None,
    valve_commands: Any = None,
    integration: Integration = DEFAULT_INTEGRATION,
) -> dict[str, Any]:
    """One run of simulate()'s loop, compiled.

    Args:
        cplant: The compiled plant (a wrist's, or any mechanism's: n actuators).
        x0: Initial state (``cplant.state.length``,), e.g. from equilibrium_state; None:
            :func:`compiled_equilibrium` at the actuator coordinates of q_start.
        u_eq: Equilibrium spool commands (n,) (the controller's bumpless start); None with x0 None.
        q_start: Initial joint angles (n,) [rad], as passed to the first sensors.measure.
        reference: A trajectory (sampled at :attr:`Timing.times`), or its samples there:
            a tuple (q, qd, qdd) of (n_base + 1, n) arrays or an (n_base + 1, 3n) array.
        duration: Simulated time [s].
        controller: A PIDController with one gain per actuator (None with valve_commands: open
            loop; None without: the wrist's default ``PIDController(cplant.plant.wrist, hydraulics,
            feedforward=True)``, which a mechanism without a wrist does not have).
        sensors: Angle sensors, one channel per joint (None: the wrist's default AngleSensors(),
            ideal sensors for another mechanism); their seed is used from reset.
        valve_commands: Open loop: a callable t ↦ (n,) commands sampled at the control
            instants, or their (n_control, n) array; the control rate is then 1 kHz.
        integration: The record rate, integrator, tolerance and step (:class:`~wristdyn.sim.timing.Integration`).

    Returns:
        The :class:`~wristdyn.sim.result.SimResult` fields ``t, q, qd, q_ref, s, sd,
        pressures, spool, command, actuator_force, flows, energy, volume,
        cavitation_events, min_pressure, step, control_period, wall_time`` plus
        ``stats`` = {steps, rejected, rhs}: ``SimResult(**fields, info=...)``.

    Raises:
        ParameterError: On invalid arguments.
        UsageError: Without a controller on a mechanism that has no wrist.
        SimulationError: As the Python engine, if the run diverges.
    """
    wall0 = time.perf_counter()
    sample_rate, integrator, tolerance, step = integration
    plant = cplant.plant
    n, length = cplant.n, cplant.state.length
    open_loop = valve_commands is not None
    if not open_loop and controller is None:
        if plant is None:
            raise UsageError("controller", None, f"a PIDController with {n} gains (the mechanism has no default)")
        controller = PIDController(plant.wrist, plant.hydraulics, feedforward=True)
    control_rate = 1000.0 if open_loop or controller is None else float(controller.sample_rate)
    grid = timing(
        duration, sample_rate=sample_rate, control_rate=control_rate, integrator=integrator, step=step, plant=plant
    )
    if not (math.isfinite(tolerance) and 0.0 < tolerance < 1e-1):
        raise ParameterError("tolerance", tolerance, "in (0, 0.1)")
    q_begin = np.array(q_start, dtype=float)
    if q_begin.shape != (n,) or not np.all(np.isfinite(q_begin)):
        raise ParameterError("q_start", q_begin.tolist(), f"{n} finite angles [rad]")
    if x0 is None:
        x0, u_eq = compiled_equilibrium(cplant, cplant.actuator_from_joint(q_begin))
    if u_eq is None:
        raise UsageError("u_eq", None, f"the equilibrium commands ({n},) with x0")
    x_start = np.array(x0, dtype=float)
    u0 = np.array(u_eq, dtype=float)
    if x_start.shape != (length,) or u0.shape != (n,):
        raise InputShapeError("x0", x_start.shape, f"({length},) with u_eq ({n},)")
    sensor_set = sensors if sensors is not None else (AngleSensors() if plant is not None else AngleSensors.ideal(n))
    kp = cplant.controller_parameters(None if open_loop else controller, sensor_set)
    if open_loop:
        cmds = _command_rows(valve_commands, grid, n)
        noise = np.zeros(0)
    else:
        cmds = np.zeros((0, n))
        noise = sensor_noise(sensor_set, 1 + len(grid.control_times))
    ref = _reference_rows(reference, grid, n)
    irun, frun, atol = _run_settings(grid, integrator, tolerance, open_loop, cplant.scales)
    n_rec = grid.n_records
    rec_k = np.zeros(n_rec, dtype=np.int64)
    rec_x = np.zeros((n_rec, length))
    rec_cmd = np.zeros((n_rec, n))
    rec_aux = np.zeros((n_rec, aux_offsets(n).length))
    stats = np.zeros(n_status(n), dtype=np.int64)
    fstats = np.zeros(n_fstatus(n))
    err_state = np.zeros(length)
    entry("run")(
        *cplant._args(),
        DriverRun(cplant.params, cplant.ints, kp, noise, irun, frun, atol),
        DriverRecords(rec_k, rec_x, rec_cmd, rec_aux, stats, fstats, err_state),
        RunInputs(x_start, u0, q_begin, ref, cmds),
    )
    wall = time.perf_counter() - wall0
    code = int(stats[ST_CODE])
    if code != OK:
        raise _run_error(cplant, code, float(fstats[FS_TIME]), err_state, float(fstats[FS_INFO]))
    out = _results(cplant, grid, ref, rec_k, rec_x, rec_cmd, rec_aux, stats, fstats)
    out["wall_time"] = wall
    out["stats"] = {"steps": int(stats[ST_STEPS]), "rejected": int(stats[ST_REJECTED]), "rhs": int(stats[ST_RHS])}
    if integrator in ("rosenbrock", "auto"):
        out["stats"] |= {"jacobians": int(stats[ST_JACOBIANS]), "factorizations": int(stats[ST_LU])}
    return out


def as_result(cplant: CompiledPlant, out: dict[str, Any], engine: str = "compiled") -> SimResult:
    """A :class:`~wristdyn.sim.result.SimResult` of a :func:`run_compiled` (or driver) run of any mechanism.

    Its ``info`` holds the run's stats, ``engine``, and the joints (``axes``) and actuators it drove.

    Args:
        cplant: The plant the run was made on.
        out: What :func:`run_compiled` or :func:`~wristdyn.sim.driver.run_driver` returned (not changed).
        engine: The engine's name for ``info["engine"]``.
    """
    fields = dict(out)
    info: dict[str, Any] = {**fields.pop("stats"), "engine": engine}
    if "clipped_commands" in fields:
        info["clipped_commands"] = fields.pop("clipped_commands")
    info["axes"] = cplant.mechanism.joint_names if cplant.plant is None else ("pitch", "swing", "roll")
    info["actuators"] = cplant.mechanism.names
    if cplant.plant is None:
        info["motors"] = cplant.mechanism.motors
        info["cavitation_pressure"] = float(cplant.params[G_CAV_THRESHOLD])
    return SimResult(**fields, info=info)


def _run_settings(
    grid: Timing, integrator: str, tolerance: float, open_loop: bool, scales: np.ndarray = STATE_SCALES
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The compiled core's run settings: ints (``R_*``), floats (``RF_*``) and the per-state absolute tolerances."""
    irun = np.zeros(N_RUN_INTS, dtype=np.int64)
    irun[R_N_BASE], irun[R_PER_CONTROL], irun[R_PER_SAMPLE] = grid.n_base, grid.per_control, grid.per_sample
    irun[R_INTEGRATOR] = INTEGRATOR_CODES[integrator]
    irun[R_N_SUB] = grid.n_sub
    irun[R_OPEN_LOOP] = 1 if open_loop else 0
    frun = np.zeros(N_RUN_FLOATS)
    frun[RF_BASE], frun[RF_TOLERANCE], frun[RF_H0], frun[RF_H_MAX] = grid.base, tolerance, grid.h0, grid.h_max
    atol = np.ascontiguousarray(tolerance * scales, dtype=float)
    return irun, frun, atol


__all__ = [
    "N_AUX",
    "OUTPUT_NAMES",
    "STATE_NAMES",
    "as_result",
    "compiled_equilibrium",
    "controller_sequence",
    "measure_sequence",
    "run_compiled",
    "sample_reference",
    "unsupported_reason",
]

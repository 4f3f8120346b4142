"""Closed-loop simulation: controller (sampled sensors) + hydraulics + rigid body.

Integration runs from one controller sample to the next, so every step sees a
constant valve command (the zero-order hold of a digital controller) and no step
straddles a command change. Two integrators:

* ``"dopri5"`` (default): the Dormand–Prince 5(4) embedded Runge–Kutta pair with
  error control and a step that adapts within and across control periods. The
  plant's stiffness varies by orders of magnitude — a valve land near zero pressure
  drop, a chamber near the end of its stroke, an end-stop contact — and an error-
  controlled explicit step follows it: large where the dynamics are smooth, small
  (and stable) where they are stiff. ``tolerance`` is the relative tolerance; the
  absolute tolerances are ``tolerance`` × a scale per state (0.1 mm, 10 mm/s, 10 %
  of pressure, …).
* ``"rk4"``: classical RK4 with a fixed step (``step``, default from
  :func:`~wristdyn.sim.timing.stability_step`, a conservative bound on the fastest eigenvalue).

Accuracy is measured by halving the tolerance or step (tests) and by how well the
energy and oil-volume balances close.

:func:`simulate` checks its options, finds the start (the static equilibrium, the sensors' first
reading, the controller reset: ``_start``) and hands it to an engine: the fully compiled loop
(:func:`wristdyn.sim.compiled.run_compiled`: the built-in PID and sensors, constant loads), the
driver (:func:`wristdyn.sim.driver.run_driver`: anything called from Python once per control
sample, the plant compiled between samples), or the Python reference engine
(:func:`wristdyn.sim.python_engine.run_python`: ``engine="python"``, or a model that cannot be
compiled).
"""

from __future__ import annotations

import copy
import inspect
import threading
from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from .._memo import IdentityMemo
from ..control.controller import AngleSensors, PIDController
from ..errors import ArgumentTypeError, ParameterError, SimulationError, UsageError, WristdynError, real_number
from ..hydraulics.equilibrium import EQ_FAILED, EQ_INFEASIBLE, EQ_OK, solve_equilibrium
from ..hydraulics.layout import has_load_sensing
from ..hydraulics.system import default_hydraulics, warn_if_mismatched
from ..hydraulics.valve import ServoValve
from ..model.wrist import ArrayLike, Wrist
from ..state import (
    CAVITATION_BAND,
    IX_PS,
    IX_U,
    IX_UD,
    N_CORE,
    PRESSURE_NAMES,
    RATE_NAMES,
    STROKE_NAMES,
    state_offsets,
)
from ..trajectory import as_trajectory
from .commands import OPEN_LOOP_RATE, OpenLoopCommands, checked_commands, command_source
from .health import run_warnings
from .options import SimulationOptions, SimulationOverrides, options_signature, resolved_integrator
from .plant import Plant
from .python_engine import RunStart, run_python
from .result import SimResult
from .timing import Integration, timing

if TYPE_CHECKING:
    from typing_extensions import Unpack


def _required_forces(plant: Plant, s0: np.ndarray) -> np.ndarray:
    _, b_s, f_ext, _ = plant.mechanics(0.0, s0, np.zeros(3))
    return b_s - f_ext


def equilibrium_state(plant: Plant, s0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A state at rest at s0 whose pressures hold the static load exactly.

    The load is b_s − F_ext at rest from Pinocchio (:meth:`Plant.mechanics`); the
    circuit's equilibrium is :func:`wristdyn.hydraulics.equilibrium.solve_equilibrium`
    (the compiled engine's too). Unknowns are the supply pressure and, per axis, both
    chamber pressures and the spool position; equations are zero net flow into every
    node and the force (torque) balance G_s − F_ext. An axis without any flow path at
    null (lossless parameters with closed lands, or a solenoid valve in its centre
    position) has a continuum of equilibria at u = 0; there the chamber pressures are
    taken symmetric about the mean of supply and tank pressure. Underlapped servo lands
    are a flow path (:func:`wristdyn.hydraulics.equilibrium.is_active`).

    Args:
        plant: The plant.
        s0: Actuator coordinates at rest [m, m, rad].

    Returns:
        (x0 (N_STATE,), with a load-sensing pump (N_STATE + 1,), equilibrium spool commands (3,)).

    Raises:
        SimulationError: If the supply cannot hold the static load, or no equilibrium is found.
    """
    required = np.ascontiguousarray(_required_forces(plant, s0), dtype=float)
    x = np.zeros(state_offsets(3, has_load_sensing(plant.circuit)).length)
    info = np.zeros(3)
    code = solve_equilibrium(plant.circuit, 0, np.ascontiguousarray(s0, dtype=float), required, x, info)
    if code >= EQ_INFEASIBLE:
        i = code - EQ_INFEASIBLE
        raise SimulationError(
            f"the supply cannot hold the static load on {('pitch', 'swing', 'roll')[i]}: it needs "
            f"{info[0]:.1f} {'N' if i < 2 else 'N.m'}, the circuit can give [{info[1]:.1f}, {info[2]:.1f}]",
            0.0,
            {"required": float(info[0]), "lowest": float(info[1]), "highest": float(info[2])},
        )
    if code == EQ_FAILED:
        raise SimulationError(
            f"no static equilibrium found at s0 (residual {info[0]:.3g})",
            0.0,
            dict(zip(PRESSURE_NAMES, plant.pressures(x), strict=True)),
        )
    assert code == EQ_OK
    return x, x[IX_U:IX_UD].copy()


def _as_load(value: ArrayLike | Callable[[float], Any] | None, name: str, sizes: tuple[int, ...]) -> Any:
    if value is None:
        return None
    if callable(value):
        probe = np.asarray(value(0.0), dtype=float)
        if probe.shape not in {(n,) for n in sizes}:
            raise UsageError(name, probe.shape, f"a callable returning shape {' or '.join(f'({n},)' for n in sizes)}")
        return value
    arr = np.asarray(value, dtype=float)
    if arr.shape not in {(n,) for n in sizes} or not np.all(np.isfinite(arr)):
        raise ParameterError(name, arr.tolist(), f"finite, shape {' or '.join(f'({n},)' for n in sizes)}")
    return lambda t: arr


def _initial_state(
    plant: Plant, x_eq: np.ndarray, pressures: Mapping[str, float] | None, spool: np.ndarray | None
) -> tuple[np.ndarray, np.ndarray]:
    """The equilibrium state x_eq with the given pressures [Pa] and spools [-] (0 if None); (x, spool) (at rest).

    A pressure equal to the equilibrium's (``plant.pressures(x_eq)``, as a run reports it)
    keeps x_eq's state value exactly.
    """
    x = np.array(x_eq, dtype=float)
    at_equilibrium = plant.pressures(x_eq)
    for name, value in (pressures or {}).items():
        n = PRESSURE_NAMES.index(name)
        if value != at_equilibrium[n]:
            x[IX_PS + n] = float(plant.pressure_state(value))
    u = np.zeros(3) if spool is None else np.array(spool, dtype=float)
    x[IX_U:IX_UD] = u
    x[IX_UD:N_CORE] = 0.0
    return x, u.copy()


def _compiled_result(out: dict[str, Any], wall0: float, info: dict[str, Any], engine: str, clipped: int) -> SimResult:
    """The SimResult of a compiled run (fully compiled or the driver), with its run statistics and warnings.

    Args:
        out: The run's record (``run_compiled`` / ``run_driver``), its ``stats`` still in it.
        wall0: ``time.perf_counter()`` when the run's set-up started [s].
        info: simulate()'s run information.
        engine: The engine's name for ``info["engine"]``.
        clipped: Commands clipped to [-1, 1].
    """
    import time as _time

    run_stats = out.pop("stats")
    out["wall_time"] = _time.perf_counter() - wall0
    result = SimResult(**out, info={**info, **run_stats, "clipped_commands": clipped, "engine": engine})
    result.warnings = run_warnings(result)
    return result


def simulate(
    wrist: Wrist,
    reference: Any,
    duration: float,
    options: SimulationOptions | None = None,
    **overrides: Unpack[SimulationOverrides],
) -> SimResult:
    """Simulate the hydraulic wrist in closed loop (or open loop with valve_commands).

    Args:
        wrist: The wrist (``wristdyn.load()``).
        reference: A :mod:`wristdyn.trajectory` object or a callable t ↦ q_ref (3,) [rad].
        duration: Simulated time [s], > 0.
        options: The run options below as one :class:`~wristdyn.sim.options.SimulationOptions`
            (None: the defaults); keyword arguments override its fields. Each option:
        hydraulics: Circuit parameters (default :func:`~wristdyn.hydraulics.default_hydraulics`).
        controller: Anything with the :class:`~wristdyn.control.controller.Controller` protocol
            (default: :class:`~wristdyn.control.controller.PIDController` with feedforward).
        sensors: Angle sensors (default: the documented encoders, seed 0).
        payload: Mass at the tool point P [kg].
        f_tool: Force (3,) [N] or wrench (6,) at P in Σ0 axes, constant or t ↦ value (on a
            moving base too: in world axes with ``f_tool_frame="world"``).
        disturbance: t ↦ joint torques d(t) (3,) [N.m] (eq. 19).
        q0: Initial joint angles [rad] (default: the reference at t = 0).
        qd0: Initial joint rates (3,) [rad/s] (default: at rest; zero on held axes). With q0,
            initial_pressures and initial_spool a run starts from a logged state rather than from the
            equilibrium (:meth:`wristdyn.identification.Log.start_state`).
        valve_commands: t ↦ spool commands (3,) in [−1, 1], sampled at the controller
            rate; replaces the controller (the reference is then only recorded).
        base_motion: t ↦ (world_T_base (4, 4), spatial velocity (6,), spatial
            acceleration (6,)) of Σ0 in Σ0's axes (Pinocchio LOCAL): the wrist on a moving
            carrier, e.g. ``lambda t: mounted.base_motion(q_a(t), qd_a(t), qdd_a(t))``
            with a :class:`~wristdyn.MountedWrist`. Gravity is then ``world_gravity``, the
            carrier's work on the wrist is booked as external work, and energies are in
            the world frame. engine="auto" runs it on the driver: base_motion is called
            once per control sample and, between samples, Σ0's velocity v0, the gravity
            in Σ0's axes R0ᵀ·g and g·p0 are cubic Hermites of their sampled values and
            rates (a0, R0ᵀ·g × ω, R0ᵀ·g·v_lin), the root's acceleration the exact derivative
            of v0's cubic (exact at the control instants, O(T⁴) inside, T the control
            period; a0 should be dv0/dt, as Pinocchio LOCAL's is). The run agrees with
            engine="python", which calls base_motion at every integration stage, to fourth
            order in T, and its energy balance closes (~1e-12 relative on a UR5 at 1 kHz;
            :mod:`wristdyn.sim.base_motion`).
        world_gravity: Gravity in the world frame with ``base_motion`` [m/s^2].
        sample_rate: Rate of the returned record [Hz]; an integer multiple or divisor
            of the controller's rate.
        integrator: ``"dopri5"`` (adaptive, default), ``"rk4"`` (fixed step), ``"rosenbrock"``
            (ROS34PW2, linearly implicit and adaptive, compiled engines only: :mod:`wristdyn.sim.rosenbrock`)
            or ``"auto"`` (on the compiled engines at tolerance >= 1e-8: DOPRI5 switching to ROS34PW2
            while DOPRI5's steps are bound by stiffness, and back; else DOPRI5:
            :func:`~wristdyn.sim.options.resolved_integrator`).
        tolerance: The requested accuracy of the adaptive integrators, whichever runs: their relative
            tolerance (absolute: × each state's scale).
        step: Fixed step of ``"rk4"`` [s] (default from :func:`~wristdyn.sim.timing.stability_step`, rounded
            to divide the control and sample periods); for ``"dopri5"`` the largest step.
        progress: Show a progress bar on stderr (default: for runs over 2 s on a TTY).
        engine: ``"python"`` (the reference, any configuration), ``"compiled"``
            (:mod:`wristdyn.sim.compiled`: the same model and loop in numba, 100× faster, for
            the built-in PID controller and sensors with constant loads; any other
            controller or sensors, or a callable f_tool or disturbance, run on
            :mod:`wristdyn.sim.driver`, called from Python once per control sample with the
            plant compiled in between, ``info["engine"] == "compiled-driver"``, also the
            engine of a moving base; both run a wrist with or without cylinder bodies) or ``"auto"`` (compiled where
            supported, else python). On the driver a callable f_tool or disturbance is
            sampled at both ends of each control period and interpolated linearly inside
            it (``info["sampled_loads"]`` names them): exact for a load linear in t, an
            error of at most T²/8·max|f''| otherwise (T the control period), a step seen
            within one period; the Python engine evaluates them at every integration stage.
            valve_commands with a callable load run on the driver too (sampled at each control
            instant, as on the Python engine: :class:`~wristdyn.sim.commands.OpenLoopCommands`).
            Every configuration runs compiled; ``"python"`` is the reference (Pinocchio mechanics).
        cylinder_inertia: Include the cylinders' barrel and rod bodies (the augmented
            model, when the URDF gives them); False: the cylinders are massless links
            (:meth:`~wristdyn.Wrist.without_cylinder_bodies`), as
            ``Wrist.actuator_dynamics(cylinder_inertia=False)``. Both engines run either.
        initial_pressures: Starting absolute pressures [Pa] by :data:`~wristdyn.state.PRESSURE_NAMES`
            name (``"supply"``, ``"pitch_a"``, …) instead of the equilibrium's (a name not
            given keeps its equilibrium value, as does a value equal to it); the spools then
            start at 0 unless ``initial_spool`` is given.
        initial_spool: Starting spool positions (3,) [-] in [−1, 1] instead of the
            equilibrium openings (at rest); also the command held before the first update.
        initial_spool_rate: Starting spool velocities (3,) [1/s] (default 0: at rest), with
            initial_spool for a spool caught moving (a logged state: :meth:`wristdyn.identification.Log.start_state`).
        held_axes: Axes held fixed at q0, by index (0 pitch, 1 swing, 2 roll) or name:
            ṡ = s̈ = 0 for each, the others move with the free block of M_s (the held
            coordinates' inertia coupling removed); the held axis's hydraulics still run,
            and its recorded actuator force is the force its lock reacts.
        f_tool_frame: The axes f_tool is given in: ``"base"`` (Σ0's, the default, decision 6) or
            ``"world"`` (turned into Σ0's through base_motion's orientation R0(t): R0ᵀ·f, a wrench
            part by part, still at P; on the driver the rotated load is what is sampled and
            interpolated). On a fixed base Σ0 is the world frame: both are the same.

    Returns:
        The sampled result, its ``warnings`` filled by :func:`wristdyn.sim.health.run_warnings`.
        Commands outside [−1, 1] (from the controller or valve_commands) are clipped
        and counted there.

    Raises:
        ParameterError: On invalid arguments (duration, rates, loads, references).
        JointLimitError: If the reference or q0 leaves the joint limits.
        SimulationError: If the run diverges (with the time and the state), or the
            controller or valve_commands returns a non-finite or non-(3,) command
            (naming it and the sample time).
    """
    if not isinstance(wrist, Wrist):
        raise ArgumentTypeError("wrist", wrist, "a Wrist (wristdyn.load())")
    duration = real_number("duration", duration, "finite and > 0 [s]", lower=0.0, lower_open=True)
    opts = SimulationOptions.merged(options, overrides)
    warn_if_mismatched(wrist.design, opts.hydraulics)
    if duration * opts.sample_rate > 1e9:  # the record (~60 float64 channels per sample) would not fit in memory
        raise ParameterError(
            "duration", duration, f"<= {1e9 / opts.sample_rate:.6g} s at sample_rate {opts.sample_rate:g} Hz"
        )
    return _run(wrist, reference, duration, opts)


simulate.__signature__ = options_signature(SimulationOptions, "SimResult")  # type: ignore[attr-defined]
"""simulate()'s signature as documented: the options as keyword arguments (help() and introspection show them)."""


def _run(wrist: Wrist, reference: Any, duration: float, opts: SimulationOptions) -> SimResult:
    """simulate() with checked options: the start, then the compiled engine, the driver or the Python engine."""
    loads = _loads(opts)
    if not opts.cylinder_inertia:
        wrist = _derived_wrist(wrist, None)
    resolved = resolved_integrator(opts.integrator, opts.tolerance, opts.engine != "python")
    compiled_opts = _with_integrator(opts, resolved)
    start = _start(wrist, reference, duration, compiled_opts, loads)
    if opts.engine != "python":
        result = _run_compiled(wrist, start, duration, compiled_opts, loads)
        if result is not None:
            return result
    integrator = resolved_integrator(opts.integrator, opts.tolerance, False)
    if integrator == "rosenbrock":  # "auto" resolves to "dopri5" here
        raise UsageError("integrator", "rosenbrock", "a configuration the compiled engine runs, or 'dopri5' / 'auto'")
    start.info["integrator"] = integrator
    return run_python(start, integrator, opts.tolerance, opts.progress)


def _with_integrator(opts: SimulationOptions, integrator: str) -> SimulationOptions:
    """The checked options with another (resolved, hence valid) integrator, not checked again.

    ``dataclasses.replace`` would run every check once more, calling valve_commands and base_motion at t = 0 again.
    """
    if integrator == opts.integrator:
        return opts
    out = copy.copy(opts)
    object.__setattr__(out, "integrator", integrator)
    return out


_DERIVED: IdentityMemo[Wrist] = IdentityMemo()


def _derived_wrist(wrist: Wrist, payload: float | None) -> Wrist:
    """``wrist.with_payload(payload)`` (None: ``wrist.without_cylinder_bodies()``), made once per wrist and thread.

    A new Wrist costs milliseconds (its model, geometry, linkages and cylinder bodies) and, being a new object,
    misses every per-wrist cache (kernels, payload checks); simulate() runs on the same copy each time. One per
    thread: a Wrist's Pinocchio data is not thread-safe.

    Args:
        wrist: The wrist passed to simulate() (or its copy without cylinder bodies).
        payload: The payload at P [kg], > 0, or None for the copy without cylinder bodies.
    """
    return _DERIVED.remembered(
        (wrist,),
        lambda: wrist.without_cylinder_bodies() if payload is None else wrist.with_payload(payload),
        extra=(payload, threading.get_ident()),
        valid=lambda derived: _same_attributes(wrist, derived),
    )


def _same_attributes(wrist: Wrist, derived: Wrist) -> bool:
    """Whether the copy still has the wrist's public attributes a copy takes over (damping, limits, cylinders)."""
    return (
        derived.strict_limits == wrist.strict_limits
        and np.array_equal(derived.joint_damping, wrist.joint_damping)
        and (derived.cylinder_bodies is None or derived.cylinders == wrist.cylinders)
    )


class _Loads(NamedTuple):
    """simulate()'s f_tool, disturbance and base motion as the engines take them."""

    f_tool: Any
    disturbance: Any
    base_motion: Any


def _loads(opts: SimulationOptions) -> _Loads:
    """The loads of the options: a base motion memoised (one call per t), a world-axes tool load turned into Σ0's."""
    f_tool, base_motion = opts.f_tool, opts.base_motion
    if base_motion is not None:  # one call per t, shared by the plant and a tool load in world axes
        from .base_motion import memoised, tool_load_in_base_axes

        base_motion = memoised(base_motion)
        if f_tool is not None and opts.f_tool_frame == "world":
            f_tool = tool_load_in_base_axes(f_tool, base_motion)
    return _Loads(f_tool, opts.disturbance, base_motion)


def _start(wrist: Wrist, reference: Any, duration: float, opts: SimulationOptions, loads: _Loads) -> RunStart:
    """The plant, grid, start state, sensors and controller every engine starts from (its equilibrium, reset)."""
    hyd = opts.hydraulics if opts.hydraulics is not None else default_hydraulics()
    q0 = None if opts.q0 is None else wrist.check_configuration(opts.q0, strict=True, name="q0")
    trajectory = as_trajectory(reference)
    try:
        trajectory.validate(wrist)
    except WristdynError:
        raise
    except Exception as exc:  # a user callable that fails when sampled
        raise UsageError("reference", reference, f"a reference that can be sampled; it raised {exc!r}") from exc
    payload, valve_commands = opts.payload, opts.valve_commands
    plant_wrist = _derived_wrist(wrist, payload) if payload > 0.0 else wrist
    plant = Plant(
        plant_wrist,
        hyd,
        _as_load(loads.f_tool, "f_tool", (3, 6)),
        _as_load(loads.disturbance, "disturbance", (3,)),
        base_motion=loads.base_motion,
        world_gravity=np.asarray(opts.world_gravity, dtype=float),
        held_axes=opts.held_axes,
    )
    ctrl = opts.controller if opts.controller is not None else PIDController(plant_wrist, hyd, feedforward=True)
    control_rate = float(getattr(ctrl, "sample_rate", 1000.0)) if valve_commands is None else OPEN_LOOP_RATE
    grid = timing(
        duration,
        sample_rate=opts.sample_rate,
        control_rate=control_rate,
        integrator=opts.integrator,
        step=opts.step,
        plant=plant,
    )
    q_start = np.asarray(trajectory.sample(0.0).q if q0 is None else q0, dtype=float)
    s0 = wrist.actuator_from_joint(wrist.check_configuration(q_start, strict=True))
    x, u_eq = equilibrium_state(plant, s0)
    if opts.initial_pressures is not None or opts.initial_spool is not None:
        x, u_eq = _initial_state(plant, x, opts.initial_pressures, opts.initial_spool)
    if opts.initial_spool_rate is not None:
        x[IX_UD:N_CORE] = opts.initial_spool_rate
    if opts.qd0 is not None:
        x[len(STROKE_NAMES) : len(STROKE_NAMES) + len(RATE_NAMES)] = wrist.actuator_velocity_from_joint(
            q_start, opts.qd0
        )
    sensor_set = opts.sensors if opts.sensors is not None else AngleSensors()
    sensor_set.reset()
    q_meas0 = sensor_set.measure(0.0, q_start)
    if valve_commands is None:
        params = inspect.signature(ctrl.reset).parameters
        if "initial_command" in params:
            ctrl.reset(0.0, q_meas0, initial_command=u_eq)  # type: ignore[call-arg]
        else:
            ctrl.reset(0.0, q_meas0)
    source = command_source(ctrl, valve_commands)
    info = {
        "payload": payload,
        "integrator": opts.integrator,
        "tolerance": opts.tolerance,
        "substeps": grid.n_sub,
        "tank_pressure": hyd.supply.tank_pressure,
        "compensator_pressure": hyd.supply.compensator_pressure,
        "relief_pressure": hyd.supply.relief_pressure,
        "valves": [type(v).__name__ for v in hyd.valves],
        "open_loop": valve_commands is not None,
        "servo_valves": all(isinstance(v, ServoValve) for v in hyd.valves),
        "cavitation_pressure": plant.fluid.vapour_pressure + CAVITATION_BAND * plant.fluid.cavitation_width,
        "strokes": [float(v) for v in plant.strokes],
        "command_source": source,
        "command_samples": len(grid.control_times),
    }
    return RunStart(plant, trajectory, grid, x, u_eq, q_start, sensor_set, ctrl, valve_commands, source, info)


def _open_loop_rows(valve_commands: Callable[[float], Any], times: np.ndarray, source: str) -> tuple[np.ndarray, int]:
    """valve_commands sampled at the control instants, as the Python loop samples them: clipped and counted, or refused.

    The samples are checked by :func:`~wristdyn.sim.commands.checked_commands` (all at once; the first
    bad one refused with :func:`~wristdyn.sim.commands.checked_command`'s message).

    Args:
        valve_commands: t ↦ spool commands (3,) [-].
        times: The control instants (m,) [s].
        source: The commands' name in messages (:func:`~wristdyn.sim.commands.command_source`).

    Returns:
        (rows (m, 3) clipped to [−1, 1], the number of rows clipped).
    """
    instants = times.tolist()
    raw: list[Any] = []
    try:
        for tk in instants:
            raw.append(valve_commands(tk))
    except Exception:
        checked_commands(raw, instants, source)  # a bad command before the one that raised is refused first
        raise
    return checked_commands(raw, instants, source)


def _run_compiled(
    wrist: Wrist, start: RunStart, duration: float, opts: SimulationOptions, loads: _Loads
) -> SimResult | None:
    """The run on the fully compiled loop or on the driver; None if neither can run it (then the Python engine).

    Raises:
        UsageError: With ``engine="compiled"``, for a configuration neither compiled path runs.
    """
    import time as _time

    from . import compiled as _compiled
    from .compiled_plant import CompiledPlant

    valve_commands, ctrl, sensor_set, plant = start.valve_commands, start.controller, start.sensors, start.plant
    f_tool, disturbance = loads.f_tool, loads.disturbance
    integration = Integration(opts.sample_rate, opts.integrator, opts.tolerance, opts.step)
    ctl = None if valve_commands is not None else ctrl
    common = {"f_tool": f_tool, "disturbance": disturbance, "base_motion": loads.base_motion}
    reason = _compiled.unsupported_reason(
        wrist,
        **common,
        controller=ctl,
        sensors=sensor_set,
        valve_commands=valve_commands,
        integrator=opts.integrator,
        payload=opts.payload,
    )
    driver_reason = reason
    if reason is not None:  # a Python controller, or valve_commands (OpenLoopCommands), on the driver
        driver_reason = _compiled.unsupported_reason(
            wrist, **common, integrator=opts.integrator, payload=opts.payload, driver=True
        )
    if opts.engine == "compiled" and driver_reason:
        raise UsageError("engine", "compiled", f"a supported configuration ({driver_reason})")
    if reason is not None and driver_reason is None:
        from .driver import ENGINE_NAME, SampledLoads, run_driver

        wall0 = _time.perf_counter()
        sampled_loads = SampledLoads(
            f_tool if callable(f_tool) else None, disturbance if callable(disturbance) else None
        )
        at_start = {
            name: None if fn is None else np.asarray(fn(0.0), dtype=float)
            for name, fn in sampled_loads._asdict().items()
        }
        cplant = CompiledPlant(
            plant,
            f_tool=f_tool if sampled_loads.f_tool is None else at_start["f_tool"],
            disturbance=disturbance if sampled_loads.disturbance is None else at_start["disturbance"],
            unloaded=wrist,
            payload=opts.payload,
        )
        out = run_driver(
            cplant,
            start.x,
            start.u_eq,
            start.q_start,
            start.trajectory,
            duration,
            controller=ctrl if valve_commands is None else OpenLoopCommands(valve_commands),
            sensors=sensor_set,
            integration=integration,
            loads=sampled_loads,
        )
        sampled = [name for name, value in sampled_loads._asdict().items() if value is not None]
        extra: dict[str, Any] = {"sampled_loads": sampled} if sampled else {}
        return _compiled_result(out, wall0, {**start.info, **extra}, ENGINE_NAME, out.pop("clipped_commands"))
    if reason is not None:
        return None
    assert ctl is None or isinstance(ctl, PIDController)  # unsupported_reason refuses any other
    wall0 = _time.perf_counter()
    n_clipped = 0
    open_loop_rows = None
    if valve_commands is not None:
        open_loop_rows, n_clipped = _open_loop_rows(valve_commands, start.grid.control_times, start.source)
    cplant = CompiledPlant(plant, f_tool=f_tool, disturbance=disturbance, unloaded=wrist, payload=opts.payload)
    out = _compiled.run_compiled(
        cplant,
        start.x,
        start.u_eq,
        start.q_start,
        start.trajectory,
        duration,
        controller=ctl,
        sensors=sensor_set,
        valve_commands=open_loop_rows,
        integration=integration,
    )
    return _compiled_result(out, wall0, start.info, "compiled", n_clipped)

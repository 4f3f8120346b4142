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
"""

from __future__ import annotations

import inspect
import math
import sys
from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from ..control.controller import AngleSensors, PIDController
from ..errors import ArgumentTypeError, ParameterError, SimulationError, UsageError, WristdynError, real_number
from ..hydraulics.equilibrium import EQ_FAILED, EQ_INFEASIBLE, EQ_OK, solve_equilibrium
from ..hydraulics.system import default_hydraulics
from ..hydraulics.valve import ServoValve
from ..model.wrist import ArrayLike, Wrist
from ..state import (
    CAVITATION_BAND,
    IX_PS,
    IX_U,
    IX_UD,
    N_CORE,
    N_STATE,
    PRESSURE_NAMES,
    QUADRATURES,
    STATE_NAMES,
    STATE_SCALES,
)
from ..trajectory import as_trajectory
from .commands import OPEN_LOOP_RATE, OpenLoopCommands, checked_command, command_source
from .health import run_warnings
from .integrators import DOPRI_A, DOPRI_C, _stage, dopri_error, step_factor
from .options import SimulationOptions, SimulationOverrides, options_signature
from .plant import Plant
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
    node and the force (torque) balance G_s − F_ext. An axis without any leakage path
    (lossless parameters, or a solenoid valve in its centre position) has a continuum
    of equilibria at u = 0; there the chamber pressures are taken symmetric about the
    mean of supply and tank pressure.

    Args:
        plant: The plant.
        s0: Actuator coordinates at rest [m, m, rad].

    Returns:
        (x0 (N_STATE,), equilibrium spool commands (3,)).

    Raises:
        SimulationError: If the supply cannot hold the static load, or no equilibrium is found.
    """
    required = np.ascontiguousarray(_required_forces(plant, s0), dtype=float)
    x = np.zeros(N_STATE)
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


def _check_state(plant: Plant, x: np.ndarray, t: float) -> None:
    """Raise SimulationError (with the named state) if x is non-finite or a stroke left its range."""
    problem = plant.check_stroke_state(x)
    if problem is None:
        return
    shown = np.nan_to_num(x[:IX_UD], nan=math.nan).copy()
    with np.errstate(over="ignore", invalid="ignore"):
        shown[IX_PS:IX_U] = plant.pressures(np.clip(np.nan_to_num(x, nan=0.0), -700.0, 700.0))
    raise SimulationError(problem, t, dict(zip(STATE_NAMES, shown.tolist(), strict=True)))


def _dopri_interval(
    plant: Plant,
    x: np.ndarray,
    t0: float,
    t1: float,
    h: float,
    command: np.ndarray,
    rtol: float,
    atol: np.ndarray,
    h_max: float,
    stats: dict[str, int],
) -> tuple[np.ndarray, float]:
    """Integrate from t0 to t1 under a held command with Dormand–Prince 5(4) and error control.

    Returns:
        (state at t1, the step to try next).
    """
    t = t0
    kbuf = np.empty((7, len(x)))
    kbuf[0] = plant.rhs(t, x, command)
    stats["rhs"] += 1
    while t < t1 - 1e-15 * max(1.0, abs(t1)):
        h = min(h, h_max, t1 - t)
        last = t + h >= t1 - 1e-15 * max(1.0, abs(t1))
        for i in range(1, 7):
            xi = np.empty_like(x)
            _stage(x, kbuf, DOPRI_A, i, h, xi)  # the compiled engine's stage sum
            if i == 6:
                x_new = xi
            kbuf[i] = plant.rhs(t + DOPRI_C[i] * h, xi, command)
        stats["rhs"] += 6
        err = dopri_error(kbuf, x, x_new, h, rtol, atol)
        if err <= 1.0:
            t = t1 if last else t + h
            x = x_new
            kbuf[0] = kbuf[6]
            stats["steps"] += 1
            _check_state(plant, x, t)
        else:
            stats["rejected"] += 1
        factor = step_factor(err)
        h *= factor
        if h < 1e-12:
            _check_state(plant, x_new, t + h)
            raise SimulationError(
                "the adaptive step fell below 1e-12 s (the model is too stiff here)",
                t,
                dict(zip(STATE_NAMES, x[:IX_UD].tolist(), strict=True)),
            )
    return x, h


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


class _Progress:
    def __init__(self, enabled: bool, total: int) -> None:
        self.enabled, self.total, self.shown = enabled, total, -1

    def update(self, k: int) -> None:
        if not self.enabled:
            return
        pct = int(100 * k / max(self.total, 1))
        if pct != self.shown and pct % 2 == 0:
            self.shown = pct
            bar = "#" * (pct // 4)
            sys.stderr.write(f"\rsimulating [{bar:<25}] {pct:3d}%")
            sys.stderr.flush()

    def close(self) -> None:
        if self.enabled:
            sys.stderr.write("\n")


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
        integrator: ``"dopri5"`` (adaptive, default) or ``"rk4"`` (fixed step).
        tolerance: Relative tolerance of ``"dopri5"`` (absolute: × each state's scale).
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
    if duration * opts.sample_rate > 1e9:  # the record (~60 float64 channels per sample) would not fit in memory
        raise ParameterError(
            "duration", duration, f"<= {1e9 / opts.sample_rate:.6g} s at sample_rate {opts.sample_rate:g} Hz"
        )
    return _run(wrist, reference, duration, opts)


simulate.__signature__ = options_signature(SimulationOptions, "SimResult")  # type: ignore[attr-defined]
"""simulate()'s signature as documented: the options as keyword arguments (help() and introspection show them)."""


def _run(wrist: Wrist, reference: Any, duration: float, opts: SimulationOptions) -> SimResult:
    """simulate() with checked options: plant, start state, then the compiled engine, the driver or the Python loop."""
    import time as _time

    hydraulics = opts.hydraulics
    controller = opts.controller
    sensors = opts.sensors
    payload = opts.payload
    f_tool = opts.f_tool
    disturbance = opts.disturbance
    q0 = opts.q0
    valve_commands = opts.valve_commands
    base_motion = opts.base_motion
    world_gravity = opts.world_gravity
    sample_rate = opts.sample_rate
    integrator = opts.integrator
    tolerance = opts.tolerance
    step = opts.step
    progress = opts.progress
    engine = opts.engine
    cylinder_inertia = opts.cylinder_inertia
    initial_pressures = opts.initial_pressures
    initial_spool = opts.initial_spool
    held_axes = opts.held_axes
    if base_motion is not None:  # one call per t, shared by the plant and a tool load in world axes
        from .base_motion import memoised, tool_load_in_base_axes

        base_motion = memoised(base_motion)
        if f_tool is not None and opts.f_tool_frame == "world":
            f_tool = tool_load_in_base_axes(f_tool, base_motion)
    if not cylinder_inertia:
        wrist = wrist.without_cylinder_bodies()
    held = held_axes
    start_pressures = initial_pressures
    hyd = hydraulics if hydraulics is not None else default_hydraulics()
    if q0 is not None:
        q0 = wrist.check_configuration(q0, strict=True, name="q0")
    trajectory = as_trajectory(reference)
    try:
        trajectory.validate(wrist)
    except WristdynError:
        raise
    except Exception as exc:  # a user callable that fails when sampled
        raise UsageError("reference", reference, f"a reference that can be sampled; it raised {exc!r}") from exc
    plant_wrist = wrist.with_payload(payload) if payload > 0.0 else wrist
    plant = Plant(
        plant_wrist,
        hyd,
        _as_load(f_tool, "f_tool", (3, 6)),
        _as_load(disturbance, "disturbance", (3,)),
        base_motion=base_motion,
        world_gravity=np.asarray(world_gravity, dtype=float),
        held_axes=held,
    )
    ctrl = controller if controller is not None else PIDController(plant_wrist, hyd, feedforward=True)
    control_rate = float(getattr(ctrl, "sample_rate", 1000.0)) if valve_commands is None else OPEN_LOOP_RATE
    grid = timing(
        duration, sample_rate=sample_rate, control_rate=control_rate, integrator=integrator, step=step, plant=plant
    )
    base, n_sub, h = grid.base, grid.n_sub, grid.h0
    atol = tolerance * STATE_SCALES
    stats = {"steps": 0, "rejected": 0, "rhs": 0}
    q_start = np.asarray(trajectory.sample(0.0).q if q0 is None else q0, dtype=float)
    s0 = wrist.actuator_from_joint(wrist.check_configuration(q_start, strict=True))
    x, u_eq = equilibrium_state(plant, s0)
    if start_pressures is not None or initial_spool is not None:
        x, u_eq = _initial_state(plant, x, start_pressures, initial_spool)
    sensor_set = sensors if sensors is not None else AngleSensors()
    sensor_set.reset()
    q_meas0 = sensor_set.measure(0.0, q_start)
    if valve_commands is None:
        params = inspect.signature(ctrl.reset).parameters
        if "initial_command" in params:
            ctrl.reset(0.0, q_meas0, initial_command=u_eq)  # type: ignore[call-arg]
        else:
            ctrl.reset(0.0, q_meas0)
    source = command_source(ctrl, valve_commands)
    cav_threshold = plant.fluid.vapour_pressure + CAVITATION_BAND * plant.fluid.cavitation_width
    n_clipped = 0
    info = {
        "payload": payload,
        "integrator": integrator,
        "tolerance": tolerance,
        "substeps": n_sub,
        "tank_pressure": hyd.supply.tank_pressure,
        "compensator_pressure": hyd.supply.compensator_pressure,
        "relief_pressure": hyd.supply.relief_pressure,
        "valves": [type(v).__name__ for v in hyd.valves],
        "open_loop": valve_commands is not None,
        "servo_valves": all(isinstance(v, ServoValve) for v in hyd.valves),
        "cavitation_pressure": cav_threshold,
        "strokes": [float(v) for v in plant.strokes],
        "command_source": source,
        "command_samples": len(grid.control_times),
    }
    if engine != "python":
        from . import compiled as _compiled
        from .compiled_plant import CompiledPlant

        ctl = None if valve_commands is not None else ctrl
        reason = _compiled.unsupported_reason(
            wrist,
            f_tool=f_tool,
            disturbance=disturbance,
            base_motion=base_motion,
            controller=ctl,
            sensors=sensor_set,
            valve_commands=valve_commands,
            integrator=integrator,
            payload=payload,
        )
        driver_reason = reason
        if reason is not None:  # a Python controller, or valve_commands (OpenLoopCommands), on the driver
            driver_reason = _compiled.unsupported_reason(
                wrist,
                f_tool=f_tool,
                disturbance=disturbance,
                base_motion=base_motion,
                integrator=integrator,
                payload=payload,
                driver=True,
            )
        if engine == "compiled" and driver_reason:
            raise UsageError("engine", "compiled", f"a supported configuration ({driver_reason})")
        if reason is not None and driver_reason is None:
            from .driver import ENGINE_NAME, SampledLoads, run_driver

            wall0 = _time.perf_counter()
            loads = SampledLoads(f_tool if callable(f_tool) else None, disturbance if callable(disturbance) else None)
            at_start = {
                name: None if fn is None else np.asarray(fn(0.0), dtype=float) for name, fn in loads._asdict().items()
            }
            cplant = CompiledPlant(
                plant,
                f_tool=f_tool if loads.f_tool is None else at_start["f_tool"],
                disturbance=disturbance if loads.disturbance is None else at_start["disturbance"],
                unloaded=wrist,
                payload=payload,
            )
            out = run_driver(
                cplant,
                x,
                u_eq,
                q_start,
                trajectory,
                duration,
                controller=ctrl if valve_commands is None else OpenLoopCommands(valve_commands),
                sensors=sensor_set,
                integration=Integration(sample_rate, integrator, tolerance, step),
                loads=loads,
            )
            sampled = [name for name, value in loads._asdict().items() if value is not None]
            extra: dict[str, Any] = {"sampled_loads": sampled} if sampled else {}
            return _compiled_result(out, wall0, {**info, **extra}, ENGINE_NAME, out.pop("clipped_commands"))
        if reason is None:
            assert ctl is None or isinstance(ctl, PIDController)  # unsupported_reason refuses any other
            wall0 = _time.perf_counter()
            open_loop_rows = None
            if valve_commands is not None:
                # Sampled and checked here, as the Python loop does: clipped and counted, or refused.
                open_loop_rows = np.zeros((len(grid.control_times), 3))
                for r, tk in enumerate(grid.control_times.tolist()):
                    open_loop_rows[r], clipped = checked_command(valve_commands(tk), source, tk, {})
                    n_clipped += clipped
            cplant = CompiledPlant(plant, f_tool=f_tool, disturbance=disturbance, unloaded=wrist, payload=payload)
            out = _compiled.run_compiled(
                cplant,
                x,
                u_eq,
                q_start,
                trajectory,
                duration,
                controller=ctl,
                sensors=sensor_set,
                valve_commands=open_loop_rows,
                integration=Integration(sample_rate, integrator, tolerance, step),
            )
            return _compiled_result(out, wall0, info, "compiled", n_clipped)
    # Record buffers.
    n_base, per_sample, per_control, n_rec = grid.n_base, grid.per_sample, grid.per_control, grid.n_records
    rec_t = np.zeros(n_rec)
    rec_x = np.zeros((n_rec, N_STATE))
    rec_q = np.zeros((n_rec, 3))
    rec_qd = np.zeros((n_rec, 3))
    rec_ref = np.zeros((n_rec, 3))
    rec_cmd = np.zeros((n_rec, 3))
    rec_force = np.zeros((n_rec, 3))
    rec_flow = {
        k: np.zeros(n_rec) for k in ("pump", "relief", "pitch_a", "pitch_b", "swing_a", "swing_b", "motor_a", "motor_b")
    }
    rec_energy = {k: np.zeros(n_rec) for k in ("kinetic", "potential", "end_stop_springs", "accumulator")}
    rec_geom = np.zeros(n_rec)
    cavitating = [False] * 7
    cav_events = dict.fromkeys(PRESSURE_NAMES, 0)
    p_min = dict.fromkeys(PRESSURE_NAMES, math.inf)
    command = u_eq.copy() if valve_commands is None else np.zeros(3)
    show = progress if progress is not None else (duration > 2.0 and sys.stderr.isatty())
    bar = _Progress(bool(show), n_base)
    wall0 = _time.perf_counter()

    def joint_state(xx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        q = np.zeros(3)
        qd = np.zeros(3)
        for i in (0, 1):
            angle, ratio_i, *_ = plant.linkages[i].unchecked(float(xx[i]))
            q[i], qd[i] = angle, ratio_i * xx[3 + i]
        q[2], qd[2] = xx[2], xx[5]
        return q, qd

    def record(j: int, tk: float, xx: np.ndarray) -> None:
        out: dict[str, float] = {}
        plant.rhs(tk, xx, command, out)
        rec_t[j] = tk
        rec_x[j] = xx
        rec_q[j], rec_qd[j] = joint_state(xx)
        rec_ref[j] = trajectory.sample(tk).q
        rec_cmd[j] = command
        rec_force[j] = (out["pitch_force"], out["swing_force"], out["roll_torque"])
        rec_flow["pump"][j] = out["supply_flow"]
        rec_flow["relief"][j] = out["relief_flow"]
        for name, key in (("pitch", "pitch"), ("swing", "swing"), ("roll", "motor")):
            rec_flow[f"{key}_a"][j] = out[f"{name}_flow_a"]
            rec_flow[f"{key}_b"][j] = out[f"{name}_flow_b"]
        for k, v in plant.stored_energies(xx, tk).items():
            rec_energy[k][j] = v
        rec_geom[j] = plant.geometric_volume(xx)

    j_rec = 0
    for k in range(n_base):
        tk = k * base
        if k % per_control == 0:
            q_now, _ = joint_state(x)
            if valve_commands is not None:
                raw = valve_commands(tk)
                where = dict(zip(("alpha", "beta", "gamma"), q_now.tolist(), strict=True))
            else:
                q_meas = sensor_set.measure(tk, q_now)
                raw = ctrl.update(tk, q_meas, trajectory.sample(tk))
                where = dict(zip(("alpha_measured", "beta_measured", "gamma_measured"), q_meas.tolist(), strict=True))
            command, clipped = checked_command(raw, source, tk, where)
            n_clipped += clipped
        if k % per_sample == 0:
            record(j_rec, tk, x)
            j_rec += 1
        if integrator == "rk4":
            for m in range(n_sub):
                t0 = tk + m * h
                k1 = plant.rhs(t0, x, command)
                k2 = plant.rhs(t0 + 0.5 * h, x + 0.5 * h * k1, command)
                k3 = plant.rhs(t0 + 0.5 * h, x + 0.5 * h * k2, command)
                k4 = plant.rhs(t0 + h, x + h * k3, command)
                x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
                stats["steps"] += 1
                stats["rhs"] += 4
                _check_state(plant, x, t0 + h)
        else:
            x, h = _dopri_interval(plant, x, tk, tk + base, h, command, tolerance, atol, grid.h_max, stats)
        for n, p in enumerate(plant.pressures(x).tolist()):
            name = PRESSURE_NAMES[n]
            p_min[name] = min(p_min[name], p)
            below = p < cav_threshold
            if below and not cavitating[n]:
                cav_events[name] += 1
            cavitating[n] = below
        bar.update(k + 1)
    if j_rec < n_rec:
        record(j_rec, n_base * base, x)
        j_rec += 1
    bar.close()
    wall = _time.perf_counter() - wall0
    q_index = {name: N_CORE + i for i, name in enumerate(QUADRATURES)}
    energy = {k: rec_x[:j_rec, q_index[k]].copy() for k in QUADRATURES if not k.endswith("volume")}
    energy.update({k: v[:j_rec] for k, v in rec_energy.items()})
    volume = {k: rec_x[:j_rec, q_index[k]].copy() for k in QUADRATURES if k.endswith("volume")}
    volume["geometric"] = rec_geom[:j_rec]
    result = SimResult(
        t=rec_t[:j_rec],
        q=rec_q[:j_rec],
        qd=rec_qd[:j_rec],
        q_ref=rec_ref[:j_rec],
        s=rec_x[:j_rec, 0:3].copy(),
        sd=rec_x[:j_rec, 3:6].copy(),
        pressures={
            name: plant.fluid.vapour_pressure + np.exp(rec_x[:j_rec, IX_PS + n])
            for n, name in enumerate(PRESSURE_NAMES)
        },
        spool=rec_x[:j_rec, IX_U:IX_UD].copy(),
        command=rec_cmd[:j_rec],
        actuator_force=rec_force[:j_rec],
        flows={k: v[:j_rec] for k, v in rec_flow.items()},
        energy=energy,
        volume=volume,
        cavitation_events=cav_events,
        min_pressure=p_min,
        step=h,
        control_period=grid.control_period,
        wall_time=wall,
        info={**info, **stats, "clipped_commands": n_clipped, "engine": "python"},
    )
    result.warnings = run_warnings(result)
    return result

"""A user's Python controller at compiled speed: Python is called once per control sample, the plant runs compiled.

simulate()'s Python engine calls ``Plant.rhs`` from Python six times per Dormand–Prince
step; the compiled engine (:mod:`wristdyn.sim.compiled`) runs the whole loop in numba but
only for the built-in :class:`~wristdyn.control.controller.PIDController` and
:class:`~wristdyn.control.controller.AngleSensors`. This driver sits in between. At every control
instant t_k it does in Python what simulate()'s loop does::

    q_meas = sensors.measure(t_k, q(t_k))            # compiled when sensors is AngleSensors itself
    u      = controller.update(t_k, q_meas, reference sample at t_k)
    u      = checked and clipped to [-1, 1]          # commands.checked_command, counted

and then one compiled call (:func:`wristdyn.sim.entries._driver_period`) advances the
plant over the period under the held command ``u`` with the compiled engine's
integrator and records (``_dopri_interval``/``_rk4_interval``, ``_record``), and reads
the joint state (and, with AngleSensors, its measurement) at the next instant. The
integration restarts at each base interval exactly as in both engines, so the run is
the Python engine's run to the integrator's round-off.

The reference is sampled once beforehand at the base instants (as
:func:`wristdyn.sim.compiled.run_compiled` does); the controller gets a
:class:`~wristdyn.trajectory.ReferenceSample` of those rows (read-only views, not
re-validated). The compiled call takes three NamedTuples (:class:`~wristdyn.sim.run_data.DriverRun`,
:class:`~wristdyn.sim.run_data.DriverRecords`, :class:`~wristdyn.sim.run_data.DriverState`)
built once per run, so a sample costs a dispatch of seven arguments and no allocation
besides what the controller and sensors allocate themselves.

Loads that are functions of time only, a callable ``f_tool`` (force (3,) or wrench (6,)
at P) and a callable ``disturbance`` (joint torques (3,)), are sampled here once per
control instant, t_k and t_{k+1} being both ends of a period, and are **interpolated
linearly** inside it: the compiled rhs sees ``f(t_k) + (t − t_k)·(f(t_{k+1}) − f(t_k))/(t_{k+1} − t_k)``
at every integration stage (the start value and the slope are written into the packed
row, ``G_F_TOOL``/``G_F_TOOL_SLOPE``, ``G_DISTURBANCE``/``G_DISTURBANCE_SLOPE`` from
``G_LOAD_T0``). A load linear in t is thus exact; for a smooth one the error is at most
T²/8·max|f''| (T the control period: 1.2e-4 of the amplitude of a 5 Hz sine at 1 kHz),
second order; a step in the load is seen within one period (as a ramp over it). The
external-work quadrature integrates the same interpolated load, so the energy balance
closes. Each callable is called once per control instant (f(t_{k+1}) serves as the next
period's start). What is held through a period, as in both engines: the valve command.

A moving base (a plant with ``base_motion``, packed with the moving-root kernels) is sampled
once per control instant too, ``base_motion(t_k)``, but not linearly: through the period Σ0's
spatial velocity v0, the gravity in Σ0's axes R0ᵀ·g and g·p0 (for the world potential energy) are
each the **cubic Hermite** of its values and rates at both ends (rates a0, R0ᵀ·g × ω and
R0ᵀ·g·v_lin, from the same samples; ``G_BASE`` block; :mod:`wristdyn.sim.base_motion`), and the
root's acceleration the kernels take is the exact derivative of v0's cubic, with R0ᵀ·g folded in.
The rhs books the carrier's power v0·(f_bias + M_bw·S·s̈) at the same motion, and the records'
kinetic and potential energies are in the world (as ``Plant.stored_energies(x, t)``): the
acceleration is consistent with the velocity, the gravity's kinematics hold to O(T³) inside the
period (exactly at its ends), and the energy balance closes to fourth order in the control period
T (~1e-12 relative on a UR5 at 1 kHz); the run agrees with the Python engine (base_motion at every
stage) to fourth order in T. A tool load in world axes is rotated into Σ0's at each sample and then
interpolated linearly (simulate()'s ``f_tool_frame="world"``).

So, within a period: the valve command is held; f_tool and the disturbance are linear in t
between their samples at t_k and t_{k+1}; the base's v0, R0ᵀ·g and g·p0 are cubic Hermites
between theirs, dv0/dt of the cubic the root's acceleration.
A wrist without cylinder bodies, held axes and a starting state away from the
equilibrium run here as in the compiled loop (they are in the packed row and in x0).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np

from ..control.controller import DEFAULT_GAINS, AngleSensors, Controller
from ..errors import InputShapeError, ParameterError, SimulationError
from ..state import aux_offsets
from ..trajectory import ReferenceSample
from . import compiled, entries, packing, run_data
from .base_motion import SampledBase
from .commands import checked_command, command_source
from .compiled_plant import CompiledPlant
from .timing import DEFAULT_INTEGRATION, Integration, timing

ENGINE_NAME = "compiled-driver"
"""``SimResult.info["engine"]`` of a run of this driver."""


def _reference_samples(ref: np.ndarray) -> Callable[[int], ReferenceSample]:
    """Row k of the sampled reference (m, 3n) as a ReferenceSample of read-only views (rows already checked finite)."""
    n = ref.shape[1] // 3
    parts = []
    for c in (0, n, 2 * n):
        part = np.array(ref[:, c : c + n], dtype=float)
        part.flags.writeable = False
        parts.append(part)
    q, qd, qdd = parts
    new, assign = object.__new__, object.__setattr__

    def sample(k: int) -> ReferenceSample:
        out = new(ReferenceSample)
        assign(out, "q", q[k])
        assign(out, "qd", qd[k])
        assign(out, "qdd", qdd[k])
        return out

    return sample


_NO_STATE: dict[str, float] = {}
_MEASURED = ("alpha_measured", "beta_measured", "gamma_measured")
"""The wrist's measured angles as a command error names them."""


class SampledLoads(NamedTuple):
    """The time-only loads a driver run samples per control period (None: the packed constant, or none)."""

    f_tool: Callable[[float], Any] | None = None
    """t ↦ force (3,) [N] or wrench (6,) [N, N.m] at P, Σ0 axes."""
    disturbance: Callable[[float], Any] | None = None
    """t ↦ joint torques d (n,) [N.m]."""


def _sampled_load(name: str, function: Callable[[float], Any], t: float, size: int) -> np.ndarray:
    """function(t) as a finite float vector of the packed size, or SimulationError naming the load and t."""
    try:
        load = np.asarray(function(t), dtype=float)
    except (TypeError, ValueError) as exc:
        raise SimulationError(f"{name} returned a value that is not numeric ({exc})", t, {}) from None
    if load.shape != (size,) or not np.all(np.isfinite(load)):
        raise SimulationError(f"{name} returned {load.tolist()}, expected {size} finite numbers", t, {})
    return load


class _Interpolated:
    """The sampled loads of a run: writes each period's start value and slope into the packed row."""

    def __init__(self, params: np.ndarray, offsets: packing.PlantOffsets, loads: SampledLoads) -> None:
        """Check that the row (of the layout ``offsets``) has a block for each load and sample each at t = 0.

        Raises:
            ParameterError: If a load is given but the row was packed without it.
        """
        self.params = params
        n = offsets.n
        self.slots: list[tuple[str, Callable[[float], Any], int, int, int]] = []
        if loads.f_tool is not None:
            size = int(params[packing.G_F_TOOL_SIZE])
            if size == 0:
                raise ParameterError("f_tool", loads.f_tool, "None, or a callable with cplant packed with f_tool(0)")
            self.slots.append(("f_tool", loads.f_tool, packing.G_F_TOOL, packing.G_F_TOOL_SLOPE, size))
        if loads.disturbance is not None:
            if params[packing.G_HAS_DISTURBANCE] == 0.0:
                raise ParameterError(
                    "disturbance", loads.disturbance, "None, or a callable with cplant packed with disturbance(0)"
                )
            self.slots.append(("disturbance", loads.disturbance, offsets.disturbance, offsets.disturbance_slope, n))
        self.ends = [_sampled_load(name, fn, 0.0, size) for name, fn, _, _, size in self.slots]

    def period(self, t0: float, t1: float) -> None:
        """Pack the period [t0, t1] [s]: start f(t0) (the previous end), slope (f(t1) − f(t0))/(t1 − t0)."""
        p = self.params
        for n, (name, function, start, slope, size) in enumerate(self.slots):
            first = self.ends[n]
            last = _sampled_load(name, function, t1, size)
            p[start : start + size] = first
            p[slope : slope + size] = (last - first) / (t1 - t0)
            self.ends[n] = last
        p[packing.G_LOAD_T0] = t0


def run_driver(
    cplant: CompiledPlant,
    x0: np.ndarray,
    u_eq: np.ndarray,
    q_start: Any,
    reference: Any,
    duration: float,
    *,
    controller: Controller,
    sensors: Any = None,
    integration: Integration = DEFAULT_INTEGRATION,
    loads: SampledLoads | None = None,
) -> dict[str, Any]:
    """One closed-loop run with a Python controller (and sensors), the plant compiled between samples.

    The controller and the sensors must be reset already, as simulate() leaves them
    (``sensors.reset()``, ``controller.reset(0, sensors.measure(0, q_start), ...)``);
    the first ``update`` is at t = 0. With :class:`~wristdyn.control.controller.AngleSensors`
    itself the measurements are made in compiled code with the same pre-drawn noise
    (the object is not called again); any other sensors object is called from Python.

    Args:
        cplant: The compiled plant.
        x0: Initial state (``cplant.state.length``,) (e.g. from equilibrium_state).
        u_eq: Command held before the first update (n,) [-] (the equilibrium openings).
        q_start: Initial joint angles (n,) [rad] (the reset measurement of AngleSensors).
        reference: A trajectory (sampled at the base instants) or its samples, as
            :func:`~wristdyn.sim.compiled.run_compiled` takes it.
        duration: Simulated time [s].
        controller: Any :class:`~wristdyn.control.controller.Controller`.
        sensors: The sensors (None: the wrist's AngleSensors(); ideal sensors of n channels for another mechanism).
        integration: The record rate, integrator, tolerance and step (:class:`~wristdyn.sim.timing.Integration`).
        loads: Callable time-only loads (f_tool at P, disturbance), sampled at each control
            instant and interpolated linearly through the period, in the rhs and in the
            external-work balance alike (see the module docstring). cplant must be packed
            with each one's value at t = 0. None (or None fields): cplant's constant loads.

    Returns:
        The fields of :func:`~wristdyn.sim.compiled.run_compiled` (``wall_time`` and
        ``stats`` included) plus ``clipped_commands``: the number of samples whose
        command had to be clipped to [−1, 1].

    Raises:
        ParameterError: On invalid arguments.
        SimulationError: If the run diverges, the controller returns a command that is
            not numeric, not (n,) or not finite (naming it and the sample time), or a
            sampled load returns a non-finite value or one of another size (naming it and t).
    """
    wall0 = time.perf_counter()
    sample_rate, integrator, tolerance, step = integration
    grid = timing(
        duration,
        sample_rate=sample_rate,
        control_rate=float(controller.sample_rate),
        integrator=integrator,
        step=step,
        plant=cplant.plant,
    )
    if not (math.isfinite(tolerance) and 0.0 < tolerance < 1e-1):
        raise ParameterError("tolerance", tolerance, "in (0, 0.1)")
    n, length = cplant.n, cplant.state.length
    q_begin = np.array(q_start, dtype=float)
    x_start = np.array(x0, dtype=float)
    u0 = np.array(u_eq, dtype=float)
    if q_begin.shape != (n,) or x_start.shape != (length,) or u0.shape != (n,):
        raise InputShapeError("x0", x_start.shape, f"({length},) with q_start and u_eq ({n},)")
    sensor_set = (
        sensors if sensors is not None else (AngleSensors() if cplant.plant is not None else AngleSensors.ideal(n))
    )
    compiled_sensors = type(sensor_set) is AngleSensors
    gains = DEFAULT_GAINS if n == 3 else (DEFAULT_GAINS[0],) * n  # unused: the controller runs in Python
    kp = packing.pack_controller(gains, sensors=sensor_set if compiled_sensors else None)
    n_measure = 1 + len(grid.control_times)
    noise = packing.sensor_noise(sensor_set, n_measure) if compiled_sensors else np.zeros(0)
    ref = compiled._reference_rows(reference, grid, n)
    irun, frun, atol = compiled._run_settings(grid, integrator, tolerance, False, cplant.scales)
    n_rec = grid.n_records
    params = cplant.params.copy()  # the compiled calls read this row; each period's sampled loads are written into it
    run = run_data.DriverRun(params, cplant.ints, kp, noise, irun, frun, atol)
    rec = run_data.DriverRecords(
        np.zeros(n_rec, dtype=np.int64),
        np.zeros((n_rec, length)),
        np.zeros((n_rec, n)),
        np.zeros((n_rec, aux_offsets(n).length)),
        np.zeros(packing.n_status(n), dtype=np.int64),
        np.zeros(packing.n_fstatus(n)),
        np.zeros(length),
    )
    cmd, q_true, qd_true, q_compiled = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)
    flags = np.zeros(run_data.n_driver_flags(n), dtype=np.int64)
    context = entries.entry("driver_context")(
        *cplant._args(), run, rec, x_start, (cmd, q_true, qd_true, q_compiled, flags)
    )
    code = entries.entry("driver_start")(context, q_begin, u0, compiled_sensors)
    period = entries.entry("driver_period")
    source = command_source(controller, None)
    wrist = cplant.plant is not None
    axis_names = ("pitch", "swing", "roll") if wrist else cplant.mechanism.joint_names
    sample = _reference_samples(ref)
    update, measure = controller.update, sensor_set.measure
    base, n_base, per_control = grid.base, grid.n_base, grid.per_control
    n_clipped = 0
    sampled = _Interpolated(params, cplant.offsets, loads if loads is not None else SampledLoads())
    motion, plant = cplant.base_motion, cplant.plant
    carrier = None  # the base's samples, one per control instant
    if motion is not None and plant is not None:  # a moving base is a wrist Plant's (CompiledPlant.__init__)
        carrier = SampledBase(params, motion, plant.world_gravity)
    if code == packing.OK:
        if n_base == 0:  # no control instant: only the record of the start
            code = period(context)
        for kk in range(0, n_base, per_control):
            tk = kk * base
            q_meas = q_compiled.copy() if compiled_sensors else measure(tk, q_true.copy())
            raw = update(tk, q_meas, sample(kk))
            try:
                command, clipped = checked_command(raw, source, tk, _NO_STATE, axis_names)
            except SimulationError:  # again, with the measured angles in the error's state
                axes = _MEASURED if wrist else tuple(f"{joint}_measured" for joint in axis_names)
                measured = dict(zip(axes, np.asarray(q_meas).tolist(), strict=True))
                checked_command(raw, source, tk, measured, axis_names)
                raise
            n_clipped += clipped
            cmd[:] = command
            if sampled.slots or carrier is not None:
                t_next = min(kk + per_control, n_base) * base
                if sampled.slots:
                    sampled.period(tk, t_next)
                if carrier is not None:
                    carrier.period(tk, t_next)
                flags[run_data.D_VALID] = 0  # the last stage saw the previous period's loads: evaluate afresh
            code = period(context)
            if code != packing.OK:
                break
    stats, fstats = rec.stats, rec.fstats
    wall = time.perf_counter() - wall0
    if code != packing.OK:
        raise compiled._run_error(cplant, code, float(fstats[packing.FS_TIME]), rec.err_state, 0.0)
    out = compiled._results(cplant, grid, ref, rec.rec_k, rec.rec_x, rec.rec_cmd, rec.rec_aux, stats, fstats)
    out["wall_time"] = wall
    out["stats"] = {
        "steps": int(stats[packing.ST_STEPS]),
        "rejected": int(stats[packing.ST_REJECTED]),
        "rhs": int(stats[packing.ST_RHS]),
    }
    if integrator in ("rosenbrock", "auto"):
        out["stats"] |= {"jacobians": int(stats[packing.ST_JACOBIANS]), "factorizations": int(stats[packing.ST_LU])}
    out["clipped_commands"] = n_clipped
    return out


__all__ = ["ENGINE_NAME", "SampledLoads", "run_driver"]

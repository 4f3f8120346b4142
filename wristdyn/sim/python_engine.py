"""The Python reference engine: Pinocchio mechanics (:class:`~wristdyn.sim.plant.Plant`) stepped from Python.

``simulate(..., engine="python")`` runs here, and so does a model the compiled engine cannot compile.
The circuit is the one compiled circuit (:func:`wristdyn.hydraulics.circuit.circuit`, called by
``Plant.rhs``); the integrators share the compiled ones' tableau, stage sum, error norm and step-size law
(:mod:`wristdyn.sim.integrators`), so only the loop around ``Plant.rhs`` is written here. It is the
reference the compiled engine and the driver are tested against, and it is slow (about real time).
"""

from __future__ import annotations

import math
import sys
import time
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from ..errors import SimulationError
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
    state_scales,
)
from .commands import checked_command
from .health import run_warnings
from .integrators import DOPRI_A, DOPRI_C, _stage, dopri_error, step_factor
from .result import SimResult

if TYPE_CHECKING:
    from collections.abc import Callable

    from .plant import Plant
    from .timing import Timing


class RunStart(NamedTuple):
    """What every engine of one ``simulate`` call starts from (made by ``simulation._start``).

    Attributes:
        plant: The Python plant (payload, loads, base motion and held axes in it).
        trajectory: The reference (a :mod:`wristdyn.trajectory` object).
        grid: The time grid (:func:`~wristdyn.sim.timing.timing`).
        x: The start state (N_STATE,).
        u_eq: The command held before the first sample (3,) [-].
        q_start: The joint angles at t = 0 (3,) [rad].
        sensors: The angle sensors (reset, with their t = 0 reading taken).
        controller: The controller (reset), unused in open loop.
        valve_commands: t ↦ commands (3,) in open loop, else None.
        source: How messages name the source of the commands.
        info: The run information of the result.
    """

    plant: Plant
    trajectory: Any
    grid: Timing
    x: np.ndarray
    u_eq: np.ndarray
    q_start: np.ndarray
    sensors: Any
    controller: Any
    valve_commands: Callable[[float], Any] | None
    source: str
    info: dict[str, Any]


def check_state(plant: Plant, x: np.ndarray, t: float) -> None:
    """Raise SimulationError (with the named state) if x is non-finite or a stroke left its range."""
    problem = plant.check_stroke_state(x)
    if problem is None:
        return
    shown = np.nan_to_num(x[:IX_UD], nan=math.nan).copy()
    with np.errstate(over="ignore", invalid="ignore"):
        shown[IX_PS:IX_U] = plant.pressures(np.clip(np.nan_to_num(x, nan=0.0), -700.0, 700.0))
    raise SimulationError(problem, t, dict(zip(STATE_NAMES, shown.tolist(), strict=True)))


def dopri_interval(
    plant: Plant,
    x: np.ndarray,
    interval: tuple[float, float],
    h: float,
    command: np.ndarray,
    tolerances: tuple[float, np.ndarray, float],
    stats: dict[str, int],
) -> tuple[np.ndarray, float]:
    """Integrate from t0 to t1 under a held command with Dormand–Prince 5(4) and error control.

    Args:
        plant: The plant.
        x: State at t0.
        interval: (t0, t1) [s].
        h: The step to try first [s].
        command: The held spool commands (3,) [-].
        tolerances: (relative tolerance [-], absolute tolerance per state, largest step [s]).
        stats: Counters ``steps``, ``rejected``, ``rhs``, updated.

    Returns:
        (state at t1, the step to try next).
    """
    t0, t1 = interval
    rtol, atol, h_max = tolerances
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
            check_state(plant, x, t)
        else:
            stats["rejected"] += 1
        h *= step_factor(err)
        if h < 1e-12:
            check_state(plant, x_new, t + h)
            raise SimulationError(
                "the adaptive step fell below 1e-12 s (the model is too stiff here)",
                t,
                dict(zip(STATE_NAMES, x[:IX_UD].tolist(), strict=True)),
            )
    return x, h


def _rk4_interval(
    plant: Plant, x: np.ndarray, tk: float, grid: Timing, command: np.ndarray, stats: dict[str, int]
) -> np.ndarray:
    """grid.n_sub classical RK4 steps of grid.h0 from tk under a held command (checked after each)."""
    h = grid.h0
    for m in range(grid.n_sub):
        t0 = tk + m * h
        k1 = plant.rhs(t0, x, command)
        k2 = plant.rhs(t0 + 0.5 * h, x + 0.5 * h * k1, command)
        k3 = plant.rhs(t0 + 0.5 * h, x + 0.5 * h * k2, command)
        k4 = plant.rhs(t0 + h, x + h * k3, command)
        x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        stats["steps"] += 1
        stats["rhs"] += 4
        check_state(plant, x, t0 + h)
    return x


class _Progress:
    """A progress bar on stderr (or nothing)."""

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


_FLOW_KEYS = ("pump", "relief", "pitch_a", "pitch_b", "swing_a", "swing_b", "motor_a", "motor_b")
_ENERGY_KEYS = ("kinetic", "potential", "end_stop_springs", "accumulator")


class _Recorder:
    """The records of a Python-engine run, one row per record instant, and the pressure statistics per step."""

    def __init__(self, start: RunStart) -> None:
        n = start.grid.n_records
        self.plant, self.trajectory = start.plant, start.trajectory
        self.t = np.zeros(n)
        self.x = np.zeros((n, len(start.x)))  # N_STATE, + 1 with a load-sensing pump
        self.q = np.zeros((n, 3))
        self.qd = np.zeros((n, 3))
        self.ref = np.zeros((n, 3))
        self.cmd = np.zeros((n, 3))
        self.force = np.zeros((n, 3))
        self.flow = {k: np.zeros(n) for k in _FLOW_KEYS}
        self.energy = {k: np.zeros(n) for k in _ENERGY_KEYS}
        self.geometric = np.zeros(n)
        self.count = 0
        self.cavitating = [False] * len(PRESSURE_NAMES)
        self.cavitation_events = dict.fromkeys(PRESSURE_NAMES, 0)
        self.min_pressure = dict.fromkeys(PRESSURE_NAMES, math.inf)
        fluid = start.plant.fluid
        self.cavitation_threshold = fluid.vapour_pressure + CAVITATION_BAND * fluid.cavitation_width

    def joint_state(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Joint angles [rad] and rates [rad/s] (3,) of a state."""
        q = np.zeros(3)
        qd = np.zeros(3)
        for i in (0, 1):
            angle, ratio_i, *_ = self.plant.linkages[i].unchecked(float(x[i]))
            q[i], qd[i] = angle, ratio_i * x[3 + i]
        q[2], qd[2] = x[2], x[5]
        return q, qd

    def record(self, t: float, x: np.ndarray, command: np.ndarray) -> None:
        """One record row at t [s] of state x under command (3,) [-]."""
        j = self.count
        out: dict[str, float] = {}
        plant = self.plant
        plant.rhs(t, x, command, out)
        self.t[j] = t
        self.x[j] = x
        self.q[j], self.qd[j] = self.joint_state(x)
        self.ref[j] = self.trajectory.sample(t).q
        self.cmd[j] = command
        self.force[j] = (out["pitch_force"], out["swing_force"], out["roll_torque"])
        self.flow["pump"][j] = out["supply_flow"]
        self.flow["relief"][j] = out["relief_flow"]
        for name, key in (("pitch", "pitch"), ("swing", "swing"), ("roll", "motor")):
            self.flow[f"{key}_a"][j] = out[f"{name}_flow_a"]
            self.flow[f"{key}_b"][j] = out[f"{name}_flow_b"]
        for k, v in plant.stored_energies(x, t).items():
            self.energy[k][j] = v
        self.geometric[j] = plant.geometric_volume(x)
        self.count += 1

    def pressures(self, x: np.ndarray) -> None:
        """Track each node's lowest pressure and its entries below the cavitation threshold after a step."""
        for n, p in enumerate(self.plant.pressures(x).tolist()):
            name = PRESSURE_NAMES[n]
            self.min_pressure[name] = min(self.min_pressure[name], p)
            below = p < self.cavitation_threshold
            if below and not self.cavitating[n]:
                self.cavitation_events[name] += 1
            self.cavitating[n] = below

    def result(self, start: RunStart, step: float, wall: float, info: dict[str, Any]) -> SimResult:
        """The SimResult of the rows recorded (its warnings filled)."""
        j = self.count
        rec_x = self.x[:j]
        q_index = {name: N_CORE + i for i, name in enumerate(QUADRATURES)}
        energy = {k: rec_x[:, q_index[k]].copy() for k in QUADRATURES if not k.endswith("volume")}
        energy.update({k: v[:j] for k, v in self.energy.items()})
        volume = {k: rec_x[:, q_index[k]].copy() for k in QUADRATURES if k.endswith("volume")}
        volume["geometric"] = self.geometric[:j]
        result = SimResult(
            t=self.t[:j],
            q=self.q[:j],
            qd=self.qd[:j],
            q_ref=self.ref[:j],
            s=rec_x[:, 0:3].copy(),
            sd=rec_x[:, 3:6].copy(),
            pressures={
                name: self.plant.fluid.vapour_pressure + np.exp(rec_x[:, IX_PS + n])
                for n, name in enumerate(PRESSURE_NAMES)
            },
            spool=rec_x[:, IX_U:IX_UD].copy(),
            command=self.cmd[:j],
            actuator_force=self.force[:j],
            flows={k: v[:j] for k, v in self.flow.items()},
            energy=energy,
            volume=volume,
            cavitation_events=self.cavitation_events,
            min_pressure=self.min_pressure,
            step=step,
            control_period=start.grid.control_period,
            wall_time=wall,
            info=info,
        )
        result.warnings = run_warnings(result)
        return result


def run_python(start: RunStart, integrator: str, tolerance: float, progress: bool | None) -> SimResult:
    """One run on the Python engine from its start.

    Args:
        start: The plant, reference, grid, start state, sensors and controller (or valve_commands).
        integrator: ``"dopri5"`` or ``"rk4"``.
        tolerance: dopri5 relative tolerance (absolute: × each state's scale).
        progress: Show a progress bar (None: for runs over 2 s on a TTY).

    Returns:
        The result, ``info["engine"] == "python"``.

    Raises:
        SimulationError: If the run diverges, or the controller or valve_commands returns a
            non-finite or non-(3,) command (naming it and the sample time).
    """
    plant, grid, trajectory = start.plant, start.grid, start.trajectory
    valve_commands, controller, sensors = start.valve_commands, start.controller, start.sensors
    n_base, per_sample, per_control, base = grid.n_base, grid.per_sample, grid.per_control, grid.base
    scales = STATE_SCALES if len(start.x) == N_STATE else state_scales((False, False, True), load_sensing=True)
    tolerances = (tolerance, tolerance * scales, grid.h_max)
    stats = {"steps": 0, "rejected": 0, "rhs": 0}
    recorder = _Recorder(start)
    x, h = start.x, grid.h0
    command = start.u_eq.copy() if valve_commands is None else np.zeros(3)
    n_clipped = 0
    duration = n_base * base
    show = progress if progress is not None else (duration > 2.0 and sys.stderr.isatty())
    bar = _Progress(bool(show), n_base)
    wall0 = time.perf_counter()
    for k in range(n_base):
        tk = k * base
        if k % per_control == 0:
            q_now, _ = recorder.joint_state(x)
            if valve_commands is not None:
                raw = valve_commands(tk)
                where = dict(zip(("alpha", "beta", "gamma"), q_now.tolist(), strict=True))
            else:
                q_meas = sensors.measure(tk, q_now)
                raw = controller.update(tk, q_meas, trajectory.sample(tk))
                where = dict(zip(("alpha_measured", "beta_measured", "gamma_measured"), q_meas.tolist(), strict=True))
            command, clipped = checked_command(raw, start.source, tk, where)
            n_clipped += clipped
        if k % per_sample == 0:
            recorder.record(tk, x, command)
        if integrator == "rk4":
            x = _rk4_interval(plant, x, tk, grid, command, stats)
        else:
            x, h = dopri_interval(plant, x, (tk, tk + base), h, command, tolerances, stats)
        recorder.pressures(x)
        bar.update(k + 1)
    if recorder.count < grid.n_records:
        recorder.record(n_base * base, x, command)
    bar.close()
    wall = time.perf_counter() - wall0
    info = {**start.info, **stats, "clipped_commands": n_clipped, "engine": "python"}
    return recorder.result(start, h, wall, info)


__all__ = ["RunStart", "check_state", "dopri_interval", "run_python"]

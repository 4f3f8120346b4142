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
  :func:`stability_step`, a conservative bound on the fastest eigenvalue).

Accuracy is measured by halving the tolerance or step (tests) and by how well the
energy and oil-volume balances close.
"""

from __future__ import annotations

import csv
import dataclasses
import inspect
import json
import math
import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from scipy.optimize import root

from .control import AngleSensors, PIDController
from .errors import (
    ArgumentTypeError,
    ParameterError,
    SimulationError,
    WristdynError,
    real_number,
)
from .health import run_warnings
from .hydraulics import laws
from .hydraulics.system import default_hydraulics
from .hydraulics.valve import ServoValve
from .model import ArrayLike, Wrist
from .plant import Plant, _ValveConstants
from .sim_options import SimulationOptions, SimulationOverrides
from .state import (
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
from .trajectory import as_trajectory

if TYPE_CHECKING:
    from typing_extensions import Unpack

DOPRI_C = (0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0)
DOPRI_A = (
    (),
    (1 / 5,),
    (3 / 40, 9 / 40),
    (44 / 45, -56 / 15, 32 / 9),
    (19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729),
    (9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656),
    (35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84),
)
DOPRI_E = np.array([71 / 57600, 0.0, -71 / 16695, 71 / 1920, -17253 / 339200, 22 / 525, -1 / 40])
"""Dormand–Prince 5(4): nodes, stage coefficients (the last row is the 5th-order solution) and error weights."""

STABILITY_FACTOR = 2.0
"""|λ|·h bound used to choose the RK4 step (RK4 is stable to ≈ 2.8 on the real and imaginary axes)."""


@dataclass
class SimResult:
    """The sampled record of a simulation.

    Attributes:
        t: Sample times (N,) [s], uniform at the sample rate.
        q: Joint angles (N, 3) [rad]. qd: joint rates (N, 3) [rad/s].
        q_ref: Reference angles (N, 3) [rad].
        s: Actuator coordinates (N, 3) [m, m, rad]. sd: their rates.
        pressures: Name → (N,) absolute pressure [Pa]: supply, pitch_a, pitch_b,
            swing_a, swing_b, motor_a, motor_b.
        spool: Spool positions (N, 3) [-]. command: Valve commands (N, 3) [-].
        actuator_force: Net actuator force on the linkage (N, 3): rods
            p_A·A_A − p_B·A_B − p_atm·A_rod − friction + end stop [N], motor
            D_m·Δp − friction [N.m].
        flows: Name → (N,) [m^3/s]: pump, relief, per-axis flows into ports A and B.
        energy: Name → (N,) cumulative energy [J] (losses, pump, external work) and
            state-function energies (kinetic, potential, springs, accumulator).
        volume: Name → (N,) cumulative volumes [m^3].
        cavitation_events: Node name → number of entries into the vapour floor.
        min_pressure: Node name → lowest pressure reached [Pa].
        step: Integration step [s]. control_period: [s]. wall_time: [s].
        info: Free-form run information (payload, integrator, engine, the strokes,
            the cavitation pressure, the command source and how many of its
            command_samples had clipped_commands, …).
        warnings: Short, specific sentences on what makes the run unhealthy
            (limit cycle, unsettled tracking, saturated valves, cavitation, relief
            flow, end-stop contact, large final error, clipped commands); empty for a
            healthy run. simulate() fills them with :func:`wristdyn.health.run_warnings`.
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    q_ref: np.ndarray
    s: np.ndarray
    sd: np.ndarray
    pressures: dict[str, np.ndarray]
    spool: np.ndarray
    command: np.ndarray
    actuator_force: np.ndarray
    flows: dict[str, np.ndarray]
    energy: dict[str, np.ndarray]
    volume: dict[str, np.ndarray]
    cavitation_events: dict[str, int]
    min_pressure: dict[str, float]
    step: float
    control_period: float
    wall_time: float = 0.0
    info: dict[str, Any] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)

    def __repr__(self) -> str:
        """A one-line description (the arrays are in the attributes, the table in :meth:`summary`)."""
        payload = self.info.get("payload")
        load = f"{float(payload):g} kg" if isinstance(payload, int | float) else "unknown"
        return (
            f"SimResult(duration={self.duration:.4g} s, samples={len(self.t)}, "
            f"engine={self.info.get('engine', 'unknown')!s}, payload={load}, warnings={len(self.warnings)})"
        )

    @property
    def duration(self) -> float:
        """Simulated time [s] (0 for an empty record)."""
        return float(self.t[-1] - self.t[0]) if len(self.t) else 0.0

    @property
    def real_time_factor(self) -> float:
        """Simulated time per wall-clock time [-]."""
        return self.duration / self.wall_time if self.wall_time > 0.0 else math.inf

    @property
    def tracking_error(self) -> np.ndarray:
        """q_ref − q (N, 3) [rad]."""
        return self.q_ref - self.q

    @property
    def nbytes(self) -> int:
        """Memory held by the record's arrays [bytes] (grows linearly with duration × sample rate)."""
        total = 0
        for value in vars(self).values():
            items = value.values() if isinstance(value, dict) else (value,)
            total += sum(item.nbytes for item in items if isinstance(item, np.ndarray))
        return total

    def energy_balance(self) -> dict[str, float]:
        """The energy balance of the whole run [J].

        Returns:
            Each term's total over the run, ``pump`` on one side and the sum of the
            others in ``accounted``; ``residual`` = pump − accounted and
            ``relative_residual`` = residual / turnover, where the turnover is the
            larger of |pump| and the sum of every term's magnitude (so a run in which
            the pump does no work, valves closed, still has a meaningful figure).
        """
        e = self.energy
        delta = {k: float(e[k][-1] - e[k][0]) for k in ("kinetic", "potential", "end_stop_springs", "accumulator")}
        losses = {
            k: float(e[k][-1])
            for k in (
                "compression_energy",
                "throttling_loss",
                "return_line_loss",
                "relief_loss",
                "leakage_loss",
                "friction_loss",
                "end_stop_loss",
            )
        }
        external = float(e["external_work"][-1])
        pump = float(e["pump_energy"][-1])
        accounted = sum(delta.values()) + sum(losses.values()) - external
        out = {
            "pump": pump,
            **{f"delta_{k}": v for k, v in delta.items()},
            **losses,
            "external_work": external,
            "accounted": accounted,
            "residual": pump - accounted,
        }
        turnover = max(
            abs(pump), sum(abs(v) for v in delta.values()) + sum(abs(v) for v in losses.values()) + abs(external)
        )
        out["turnover"] = turnover
        out["relative_residual"] = out["residual"] / turnover if turnover > 0.0 else 0.0
        return out

    def volume_balance(self) -> dict[str, float]:
        """The oil volume balance of the whole run [m^3] (pumped = everything it went to)."""
        v = self.volume
        pumped = float(v["pumped_volume"][-1])
        parts = {
            "relief": float(v["relief_volume"][-1]),
            "tank": float(v["tank_volume"][-1]),
            "external_leak": float(v["external_leak_volume"][-1]),
            "compression": float(v["compression_volume"][-1]),
            "delta_geometric": float(v["geometric"][-1] - v["geometric"][0]),
        }
        accounted = sum(parts.values())
        turnover = max(abs(pumped), sum(abs(v) for v in parts.values()))
        return {
            "pumped": pumped,
            **parts,
            "accounted": accounted,
            "residual": pumped - accounted,
            "turnover": turnover,
            "relative_residual": (pumped - accounted) / turnover if turnover > 0.0 else 0.0,
        }

    def summary(self) -> str:
        """A plain-text summary table of the run."""
        err = np.degrees(np.abs(self.tracking_error))
        lines = [
            f"simulated {self.duration:.3f} s in {self.wall_time:.2f} s wall ({self.real_time_factor:.2f}x real time), "
            f"{self._integrator_text()}, control period {self.control_period * 1e3:.3f} ms",
            f"{'axis':<6} {'final q [deg]':>14} {'ref [deg]':>10} {'peak |err| [deg]':>17} {'final |err| [deg]':>18}"
            f" {'peak |F| [N|N.m]':>17}",
        ]
        for i, name in enumerate(("pitch", "swing", "roll")):
            lines.append(
                f"{name:<6} {math.degrees(self.q[-1, i]):14.4f} {math.degrees(self.q_ref[-1, i]):10.4f} "
                f"{err[:, i].max():17.4f} {err[-1, i]:18.5f} {np.abs(self.actuator_force[:, i]).max():17.1f}"
            )
        lines.append(
            "pressures [MPa abs]:   "
            + "  ".join(
                f"{k} {self.pressures[k].min() / 1e6:.2f}..{self.pressures[k].max() / 1e6:.2f}" for k in PRESSURE_NAMES
            )
        )
        lines.append(
            f"peak pump flow {self.flows['pump'].max() * 6e4:.2f} L/min, "
            f"peak relief flow {self.flows['relief'].max() * 6e4:.3f} L/min"
        )
        bal = self.energy_balance()
        lines.append(
            f"energy [J]: pump {bal['pump']:.1f} = throttling {bal['throttling_loss']:.1f} + return line "
            f"{bal['return_line_loss']:.1f} + relief {bal['relief_loss']:.1f} + leakage {bal['leakage_loss']:.2f} + "
            f"friction {bal['friction_loss']:.2f} + end stops {bal['end_stop_loss']:.3f} + compression "
            f"{bal['compression_energy']:.2f} + d(mech) {bal['delta_kinetic'] + bal['delta_potential']:.2f} "
            f"+ d(stored) {bal['delta_end_stop_springs'] + bal['delta_accumulator']:.2f} "
            f"- external {bal['external_work']:.2f}; residual {bal['relative_residual']:.2e}"
        )
        vb = self.volume_balance()
        lines.append(f"oil volume: pumped {vb['pumped'] * 1e3:.4f} L, residual {vb['relative_residual']:.2e}")
        cav = {k: n for k, n in self.cavitation_events.items() if n}
        lines.append(f"cavitation events: {cav if cav else 'none'}")
        if self.warnings:
            lines.append("WARNING: this run is not healthy:")
            lines.extend(f"  - {w}" for w in self.warnings)
        return "\n".join(lines)

    def _integrator_text(self) -> str:
        if self.info.get("integrator") == "rk4":
            return f"RK4 step {self.step * 1e6:.1f} us"
        steps = max(int(self.info.get("steps", 0)), 1)
        return (
            f"Dormand-Prince 5(4), tolerance {self.info.get('tolerance', 0):.0e}, {steps} steps "
            f"(mean {self.duration / steps * 1e6:.0f} us, {self.info.get('rejected', 0)} rejected)"
        )

    def to_csv(self, path: str | Path, *, metadata: bool = False) -> Path:
        """Write every sampled channel as CSV columns (SI units, named with units).

        Floats are written by ``csv.writer`` as ``repr`` (the shortest text that reads
        back to the same double), so :meth:`from_csv` returns every array bit for bit.
        Columns, in order: ``t_s``; per angle (alpha, beta, gamma) ``*_rad``,
        ``*_ref_rad``, ``*_rate_rad_s``; ``x1_m, x2_m, theta_m_rad``; ``p_<node>_Pa``;
        ``spool_<axis>, command_<axis>``; ``force_pitch_N, force_swing_N,
        torque_roll_Nm``; ``flow_<name>_m3_s``; ``energy_<name>_J``; then
        ``x1_rate_m_s, x2_rate_m_s, theta_m_rate_rad_s`` and ``volume_<name>_m3``.

        Args:
            path: Output file.
            metadata: Also write the scalars (step, control_period, wall_time,
                cavitation_events, min_pressure, info, warnings) as ``# name: <JSON>``
                comment lines before the header, which :meth:`from_csv` reads back
                (info values JSON cannot hold are written as their text). Off by
                default so that the file stays a plain table (one header line).

        Returns:
            The path written.
        """
        path = Path(path)
        columns = self._csv_columns()
        path.parent.mkdir(parents=True, exist_ok=True)
        with path.open("w", newline="") as fh:
            if metadata:
                fh.write(f"{_CSV_MAGIC}\n")
                for key in _CSV_SCALARS:
                    fh.write(f"# {key}: {json.dumps(getattr(self, key), default=str)}\n")
            writer = csv.writer(fh)
            writer.writerow(columns)
            data = np.column_stack(list(columns.values()))
            writer.writerows(data.tolist())
        return path

    def _csv_columns(self) -> dict[str, np.ndarray]:
        columns: dict[str, np.ndarray] = {"t_s": self.t}
        for i, name in enumerate(_CSV_ANGLES):
            columns[f"{name}_rad"] = self.q[:, i]
            columns[f"{name}_ref_rad"] = self.q_ref[:, i]
            columns[f"{name}_rate_rad_s"] = self.qd[:, i]
        for i, name in enumerate(_CSV_ACTUATORS):
            columns[name] = self.s[:, i]
        for k, v in self.pressures.items():
            columns[f"p_{k}_Pa"] = v
        for i, name in enumerate(_CSV_AXES):
            columns[f"spool_{name}"] = self.spool[:, i]
            columns[f"command_{name}"] = self.command[:, i]
        for i, name in enumerate(_CSV_FORCES):
            columns[name] = self.actuator_force[:, i]
        for k, v in self.flows.items():
            columns[f"flow_{k}_m3_s"] = v
        for k, v in self.energy.items():
            columns[f"energy_{k}_J"] = v
        for i, name in enumerate(_CSV_ACTUATOR_RATES):
            columns[name] = self.sd[:, i]
        for k, v in self.volume.items():
            columns[f"volume_{k}_m3"] = v
        return columns

    @classmethod
    def from_csv(cls, path: str | Path) -> SimResult:
        """Read back a record written by :meth:`to_csv`.

        Every array (t, q, qd, q_ref, s, sd, pressures, spool, command,
        actuator_force, flows, energy, volume) equals the written one exactly, so
        :meth:`energy_balance` and :meth:`volume_balance` give the same numbers. The
        scalars are read from the ``# name: <JSON>`` lines of ``to_csv(...,
        metadata=True)``; without them (the default file) they are not stored and come
        back as: step and control_period NaN, wall_time 0, cavitation_events,
        min_pressure and info empty, warnings empty (call
        :func:`wristdyn.health.run_warnings` for the checks the arrays allow).

        Args:
            path: A CSV file written by :meth:`to_csv`.

        Returns:
            The record.

        Raises:
            ParameterError: Naming the file, line or column: unreadable file, missing
                column, wrong column count, a cell that is not a number, bad metadata.
        """
        p = Path(path)
        try:
            text = p.read_text()
        except OSError as exc:
            raise ParameterError("path", str(p), f"a readable CSV file ({exc})") from exc
        lines = text.splitlines()
        scalars: dict[str, Any] = {}
        n_comment = 0
        while n_comment < len(lines) and lines[n_comment].startswith("#"):
            line = lines[n_comment]
            n_comment += 1
            key, sep, value = line[1:].partition(":")
            key = key.strip()
            if not sep or key not in _CSV_SCALARS:
                continue
            try:
                scalars[key] = json.loads(value)
            except json.JSONDecodeError as exc:
                raise ParameterError(f"{key} (line {n_comment})", value.strip(), f"JSON ({exc.msg})") from None
        rows = list(csv.reader(lines[n_comment:]))
        if not rows or not rows[0]:
            raise ParameterError("path", str(p), "a CSV file written by SimResult.to_csv (header and data rows)")
        header = rows[0]
        data = np.empty((len(rows) - 1, len(header)))
        for i, row in enumerate(rows[1:]):
            line_no = n_comment + i + 2
            if len(row) != len(header):
                raise ParameterError(f"line {line_no}", len(row), f"{len(header)} columns, as the header")
            for j, cell in enumerate(row):
                try:
                    data[i, j] = float(cell)
                except ValueError:
                    raise ParameterError(f"{header[j]} (line {line_no})", cell, "a number") from None
        col = {name: data[:, j] for j, name in enumerate(header)}

        def need(name: str) -> np.ndarray:
            if name not in col:
                raise ParameterError(f"column {name}", None, f"present in {p} (as SimResult.to_csv writes it)")
            return col[name].copy()

        def stack(names: list[str]) -> np.ndarray:
            return np.column_stack([need(n) for n in names]) if names else np.zeros((len(data), 0))

        def group(prefix: str, suffix: str) -> dict[str, np.ndarray]:
            return {
                n[len(prefix) : len(n) - len(suffix)]: col[n].copy()
                for n in header
                if n.startswith(prefix) and n.endswith(suffix) and len(n) > len(prefix) + len(suffix)
            }

        return cls(
            t=need("t_s"),
            q=stack([f"{a}_rad" for a in _CSV_ANGLES]),
            qd=stack([f"{a}_rate_rad_s" for a in _CSV_ANGLES]),
            q_ref=stack([f"{a}_ref_rad" for a in _CSV_ANGLES]),
            s=stack(list(_CSV_ACTUATORS)),
            sd=stack(list(_CSV_ACTUATOR_RATES)),
            pressures=group("p_", "_Pa"),
            spool=stack([f"spool_{a}" for a in _CSV_AXES]),
            command=stack([f"command_{a}" for a in _CSV_AXES]),
            actuator_force=stack(list(_CSV_FORCES)),
            flows=group("flow_", "_m3_s"),
            energy=group("energy_", "_J"),
            volume=group("volume_", "_m3"),
            cavitation_events={str(k): int(v) for k, v in dict(scalars.get("cavitation_events", {})).items()},
            min_pressure={str(k): float(v) for k, v in dict(scalars.get("min_pressure", {})).items()},
            step=float(scalars.get("step", math.nan)),
            control_period=float(scalars.get("control_period", math.nan)),
            wall_time=float(scalars.get("wall_time", 0.0)),
            info=dict(scalars.get("info", {})),
            warnings=[str(w) for w in scalars.get("warnings", [])],
        )


_CSV_MAGIC = "# wristdyn SimResult"
"""First line of a CSV written with metadata."""
_CSV_SCALARS = ("step", "control_period", "wall_time", "cavitation_events", "min_pressure", "info", "warnings")
"""The SimResult fields written as ``# name: <JSON>`` lines by ``to_csv(metadata=True)``."""
_CSV_ANGLES = ("alpha", "beta", "gamma")
_CSV_AXES = ("pitch", "swing", "roll")
_CSV_ACTUATORS = ("x1_m", "x2_m", "theta_m_rad")
_CSV_ACTUATOR_RATES = ("x1_rate_m_s", "x2_rate_m_s", "theta_m_rate_rad_s")
_CSV_FORCES = ("force_pitch_N", "force_swing_N", "torque_roll_Nm")
"""Column names of the CSV record (:meth:`SimResult.to_csv`)."""


def _null_slope(vc: _ValveConstants) -> float:
    """dQ/dΔp of a fully open land at Δp = 0, K/√Δp_t [m^3/(s.Pa)]."""
    return float(laws.orifice_flow_derivative(0.0, vc.k, vc.dp_t))


def stability_step(plant: Plant) -> float:
    """An RK4 step [s] small enough for the plant's fastest modes (an upper bound on |λ|).

    Args:
        plant: The plant.
    """
    fluid = plant.fluid
    beta = laws.series_bulk_modulus(float(fluid.bulk_modulus), float(max(c.wall_bulk_modulus for c in plant.cylinders)))
    rates = []
    for i, cyl in enumerate(plant.cylinders):
        vc = plant.valves[i]
        slope = 2.0 * _null_slope(vc) + 2.0 * vc.g + cyl.internal_leakage + cyl.external_leakage
        v_min = min(cyl.dead_volume_a + cyl.hose_volume_a, cyl.dead_volume_b + cyl.hose_volume_b)
        rates.append(beta / v_min * slope)
    mot, vc = plant.motor, plant.valves[2]
    rates.append(
        beta
        / min(mot.chamber_volume_a, mot.chamber_volume_b)
        * (2.0 * _null_slope(vc) + 2.0 * vc.g + mot.internal_leakage + mot.external_leakage)
    )
    sup = plant.supply
    beta_s = laws.series_bulk_modulus(float(fluid.bulk_modulus), float(sup.line_wall_bulk_modulus))
    rates.append(
        beta_s
        / sup.line_volume
        * (
            sup.max_flow / sup.compensator_band
            + sup.relief_conductance
            + sum(2.0 * _null_slope(v) for v in plant.valves)
        )
    )
    for v in plant.valves:
        rates.append(v.omega if v.kind == 0 else laws.SOLENOID_FOLLOW_GAIN / v.switching_time)
    # Mechanical modes: hydraulic and end-stop stiffness over the lightest actuator inertia.
    s_mid = np.array([0.5 * plant.strokes[0], 0.5 * plant.strokes[1], 0.0])
    m_s, *_ = plant.mechanics(0.0, s_mid, np.zeros(3))
    for i, cyl in enumerate(plant.cylinders):
        v_min = min(cyl.dead_volume_a + cyl.hose_volume_a, cyl.dead_volume_b + cyl.hose_volume_b)
        k_h = beta * (cyl.area_a**2 + cyl.area_b**2) / v_min
        rates.append(math.sqrt((k_h + cyl.stop_stiffness) / m_s[i, i]))
        rates.append(cyl.viscous_friction / m_s[i, i])
    k_m = beta * mot.displacement**2 * (1.0 / mot.chamber_volume_a + 1.0 / mot.chamber_volume_b)
    rates.append(math.sqrt(k_m / m_s[2, 2]))
    rates.append(mot.viscous_friction / m_s[2, 2])
    return STABILITY_FACTOR / max(rates)


def _required_forces(plant: Plant, s0: np.ndarray) -> np.ndarray:
    _, b_s, f_ext, _ = plant.mechanics(0.0, s0, np.zeros(3))
    return b_s - f_ext


def equilibrium_state(plant: Plant, s0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A state at rest at s0 whose pressures hold the static load exactly.

    Unknowns are the supply pressure and, per axis, both chamber pressures and the
    spool position; equations are zero net flow into every node and the force
    (torque) balance G_s − F_ext. An axis without any leakage path (lossless
    parameters, or a solenoid valve in its centre position) has a continuum of
    equilibria at u = 0; there the chamber pressures are taken symmetric about the
    mean of supply and tank pressure.

    Args:
        plant: The plant.
        s0: Actuator coordinates at rest [m, m, rad].

    Returns:
        (x0 (N_STATE,), equilibrium spool commands (3,)).

    Raises:
        SimulationError: If the supply cannot hold the static load.
    """
    required = _required_forces(plant, s0)
    x = np.zeros(N_STATE)
    x[0:3] = s0
    p_t, p_atm = plant.p_tank, plant.p_atm
    sup = plant.supply
    areas = [(c.area_a, c.area_b, c.rod_area) for c in plant.cylinders]
    areas.append((plant.motor.displacement, plant.motor.displacement, 0.0))
    p_s_guess = sup.compensator_pressure - 0.5 * sup.compensator_band
    leaky = []
    for i in range(3):
        vc = plant.valves[i]
        if i < 2:
            c = plant.cylinders[i]
            paths = vc.g + c.internal_leakage + c.external_leakage
        else:
            paths = vc.g + plant.motor.internal_leakage + plant.motor.external_leakage
        leaky.append(vc.kind == 0 and paths > 0.0)

    def symmetric(i: int, p_s: float) -> tuple[float, float]:
        a_a, a_b, a_r = areas[i]
        p_mid = 0.5 * (p_s + p_t)
        p_a = (required[i] + p_atm * a_r + 2.0 * p_mid * a_b) / (a_a + a_b)
        return p_a, 2.0 * p_mid - p_a

    for i, (a_a, a_b, a_r) in enumerate(areas):
        most = sup.compensator_pressure * a_a - p_t * a_b - p_atm * a_r
        least = p_t * a_a - sup.compensator_pressure * a_b - p_atm * a_r
        if not least < required[i] < most:
            raise SimulationError(
                f"the supply cannot hold the static load on {('pitch', 'swing', 'roll')[i]}: it needs "
                f"{required[i]:.1f} {'N' if i < 2 else 'N.m'}, the circuit can give [{least:.1f}, {most:.1f}]",
                0.0,
                {"required": float(required[i]), "lowest": least, "highest": most},
            )
    scale_p, scale_q = 1e7, 1e-6
    active = [i for i in range(3) if leaky[i]]

    def unpack(z: np.ndarray) -> tuple[float, dict[int, tuple[float, float, float]]]:
        p_s = z[0] * scale_p
        out = {}
        for j, i in enumerate(active):
            out[i] = (z[1 + 3 * j] * scale_p, z[2 + 3 * j] * scale_p, z[3 + 3 * j])
        return p_s, out

    def fill(p_s: float, axes: dict[int, tuple[float, float, float]]) -> np.ndarray:
        xx = x.copy()
        p = [p_s]
        for i in range(3):
            if i in axes:
                p_a, p_b, u = axes[i]
            else:
                p_a, p_b = symmetric(i, p_s)
                u = 0.0
            p += [p_a, p_b]
            xx[IX_U + i] = u
        floor = plant.fluid.vapour_pressure + 1.0
        xx[IX_PS:IX_U] = plant.pressure_state(np.maximum(p, floor))
        return xx

    node = ("pitch", "swing", "motor")

    def residual(z: np.ndarray) -> np.ndarray:
        p_s, axes = unpack(z)
        xx = fill(p_s, axes)
        out: dict[str, float] = {}
        plant.rhs(0.0, xx, xx[IX_U:IX_UD], out)
        res = [out["net_flow_supply"] / scale_q]
        for i in active:
            a_a, a_b, a_r = areas[i]
            res.append(out[f"net_flow_{node[i]}_a"] / scale_q)
            res.append(out[f"net_flow_{node[i]}_b"] / scale_q)
            p_a, p_b, _ = axes[i]
            force = p_a * a_a - p_b * a_b - p_atm * a_r
            res.append((force - required[i]) / (scale_p * a_a))
        return np.array(res)

    z0 = [p_s_guess / scale_p]
    for i in active:
        p_a, p_b = symmetric(i, p_s_guess)
        a_a, a_b, a_r = areas[i]
        p_mid = 0.5 * (p_s_guess + p_t)
        # The land law has zero slope at u = 0: start on the side the load needs.
        u0 = math.copysign(3e-3, required[i] - (p_mid * (a_a - a_b) - p_atm * a_r))
        z0 += [p_a / scale_p, p_b / scale_p, u0]
    sol = root(residual, np.array(z0), method="hybr", options={"xtol": 1e-13})
    if not sol.success:
        sol = root(residual, np.array(z0), method="lm", options={"xtol": 1e-14, "ftol": 1e-14})
    p_s, axes = unpack(sol.x)
    xx = fill(p_s, axes)
    if not sol.success or np.max(np.abs(residual(sol.x))) > 1e-6:
        raise SimulationError(
            f"no static equilibrium found at s0 ({sol.message})",
            0.0,
            dict(zip(PRESSURE_NAMES, plant.pressures(xx), strict=True)),
        )
    return xx, xx[IX_U:IX_UD].copy()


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
    k = [np.empty(0)] * 7
    k[0] = plant.rhs(t, x, command)
    stats["rhs"] += 1
    while t < t1 - 1e-15 * max(1.0, abs(t1)):
        h = min(h, h_max, t1 - t)
        last = t + h >= t1 - 1e-15 * max(1.0, abs(t1))
        for i in range(1, 7):
            xi = x.copy()
            for j, a in enumerate(DOPRI_A[i]):
                if a != 0.0:
                    xi += (h * a) * k[j]
            if i == 6:
                x_new = xi
            k[i] = plant.rhs(t + DOPRI_C[i] * h, xi, command)
        stats["rhs"] += 6
        err_vec = h * (
            DOPRI_E[0] * k[0]
            + DOPRI_E[2] * k[2]
            + DOPRI_E[3] * k[3]
            + DOPRI_E[4] * k[4]
            + DOPRI_E[5] * k[5]
            + DOPRI_E[6] * k[6]
        )
        scale = atol + rtol * np.maximum(np.abs(x), np.abs(x_new))
        ratio = err_vec / scale
        err = math.sqrt(float(ratio @ ratio) / len(ratio)) if np.all(np.isfinite(ratio)) else math.inf
        if err <= 1.0:
            t = t1 if last else t + h
            x = x_new
            k[0] = k[6]
            stats["steps"] += 1
            _check_state(plant, x, t)
            factor = 5.0 if err == 0.0 else min(5.0, max(0.2, 0.9 * err**-0.2))
        else:
            stats["rejected"] += 1
            factor = max(0.1, 0.9 * err**-0.2) if math.isfinite(err) else 0.1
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
            raise ParameterError(
                name, probe.shape, f"a callable returning shape {' or '.join(f'({n},)' for n in sizes)}"
            )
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


def _command_source(controller: Any, valve_commands: Callable[[float], Any] | None) -> str:
    """How warnings and errors name the source of the valve commands."""
    if valve_commands is not None:
        name = getattr(valve_commands, "__name__", type(valve_commands).__name__)
        return f"valve_commands {name}"
    return f"controller {type(controller).__name__}"


def _checked_command(raw: Any, source: str, t: float, state: dict[str, float]) -> tuple[np.ndarray, bool]:
    """A sampled valve command (3,), clipped to [−1, 1], and whether it had to be clipped.

    Args:
        raw: What the controller (or valve_commands callable) returned.
        source: Its name in messages (:func:`_command_source`).
        t: The control sample time [s].
        state: Named values shown with an error (the angles the source saw).

    Raises:
        SimulationError: If the command is not numeric, not of shape (3,) or not finite.
    """
    try:
        command = np.asarray(raw, dtype=float)
    except (TypeError, ValueError) as exc:
        raise SimulationError(f"{source} returned a command that is not numeric: {raw!r} ({exc})", t, state) from None
    if command.shape != (3,):
        raise SimulationError(f"{source} returned a command of shape {command.shape}, expected (3,)", t, state)
    c0, c1, c2 = command.tolist()  # scalar checks: a few times cheaper than numpy's on three numbers
    if not (math.isfinite(c0) and math.isfinite(c1) and math.isfinite(c2)):
        raise SimulationError(
            f"{source} returned a non-finite command {command.tolist()}",
            t,
            {**state, **{f"command_{a}": float(c) for a, c in zip(("pitch", "swing", "roll"), command, strict=True)}},
        )
    if abs(c0) > 1.0 or abs(c1) > 1.0 or abs(c2) > 1.0:
        return np.clip(command, -1.0, 1.0), True
    return command, False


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


@dataclass(frozen=True)
class Timing:
    """The time grid of a run (:func:`timing`).

    Attributes:
        base: The base interval min(control period, sample period) [s].
        n_base: Number of base intervals.
        per_control: Base intervals per control period.
        per_sample: Base intervals per record sample.
        n_records: Number of records.
        control_period: [s].
        h0: First step [s] (RK4: the fixed step).
        h_max: Largest step [s].
        n_sub: RK4 steps per base interval (0 for dopri5).
    """

    base: float
    n_base: int
    per_control: int
    per_sample: int
    n_records: int
    control_period: float
    h0: float
    h_max: float
    n_sub: int

    @property
    def times(self) -> np.ndarray:
        """The base instants k·base, k = 0..n_base, where the reference arrays are sampled [s]."""
        return np.arange(self.n_base + 1) * self.base

    @property
    def control_times(self) -> np.ndarray:
        """The control instants [s] (where open-loop commands are sampled)."""
        return np.arange(0, self.n_base, self.per_control) * self.base


def timing(
    duration: float,
    *,
    sample_rate: float = 1000.0,
    control_rate: float = 1000.0,
    integrator: str = "dopri5",
    step: float | None = None,
    plant: Plant | None = None,
) -> Timing:
    """The time grid of a run: simulate()'s, and the compiled engine's (one definition for both).

    Args:
        duration: Simulated time [s], > 0.
        sample_rate: Record rate [Hz]: an integer multiple or divisor of control_rate.
        control_rate: Controller rate [Hz].
        integrator: ``"dopri5"`` or ``"rk4"``.
        step: RK4 step or dopri5 largest step [s] (RK4 default: stability_step(plant)).
        plant: The plant (for the RK4 default step).

    Raises:
        ParameterError: On invalid values.
    """
    if not (math.isfinite(duration) and duration > 0.0):
        raise ParameterError("duration", duration, "finite and > 0 [s]")
    if not (math.isfinite(sample_rate) and sample_rate > 0.0):
        raise ParameterError("sample_rate", sample_rate, "finite and > 0 [Hz]")
    if not (math.isfinite(control_rate) and control_rate > 0.0):
        raise ParameterError("controller.sample_rate", control_rate, "finite and > 0 [Hz]")
    if integrator not in ("dopri5", "rk4"):
        raise ParameterError("integrator", integrator, '"dopri5" or "rk4"')
    if step is not None and not (math.isfinite(step) and step > 0.0):
        raise ParameterError("step", step, "finite and > 0 [s]")
    t_control, t_sample = 1.0 / control_rate, 1.0 / sample_rate
    ratio = t_sample / t_control
    if abs(ratio - round(ratio)) > 1e-9 and abs(1.0 / ratio - round(1.0 / ratio)) > 1e-9:
        raise ParameterError("sample_rate", sample_rate, f"an integer multiple or divisor of {control_rate} Hz")
    base = min(t_control, t_sample)
    if integrator == "rk4":
        if step is None:
            if plant is None:
                raise ParameterError("step", None, "a step [s] or the plant (RK4's default step)")
            step = stability_step(plant)
        n_sub = max(1, math.ceil(base / step - 1e-9))
        h0 = base / n_sub
        h_max = h0
    else:
        n_sub = 0
        h0 = min(base, step) if step is not None else base
        h_max = step or base
    n_base = round(duration / base)
    per_sample = max(1, round(t_sample / base))
    per_control = max(1, round(t_control / base))
    return Timing(base, n_base, per_control, per_sample, n_base // per_sample + 1, t_control, h0, h_max, n_sub)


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
        options: The run options below as one :class:`~wristdyn.sim_options.SimulationOptions`
            (None: the defaults); keyword arguments override its fields. Each option:
        hydraulics: Circuit parameters (default :func:`~wristdyn.hydraulics.default_hydraulics`).
        controller: Anything with the :class:`~wristdyn.control.Controller` protocol
            (default: :class:`~wristdyn.control.PIDController` with feedforward).
        sensors: Angle sensors (default: the documented encoders, seed 0).
        payload: Mass at the tool point P [kg].
        f_tool: Force (3,) [N] or wrench (6,) at P in Σ0 axes, constant or t ↦ value.
        disturbance: t ↦ joint torques d(t) (3,) [N.m] (eq. 19).
        q0: Initial joint angles [rad] (default: the reference at t = 0).
        valve_commands: t ↦ spool commands (3,) in [−1, 1], sampled at the controller
            rate; replaces the controller (the reference is then only recorded).
        base_motion: t ↦ (world_T_base (4, 4), spatial velocity (6,), spatial
            acceleration (6,)) of Σ0 in Σ0's axes (Pinocchio LOCAL): the wrist on a moving
            carrier, e.g. ``lambda t: mounted.base_motion(q_a(t), qd_a(t), qdd_a(t))``
            with a :class:`~wristdyn.MountedWrist`. Gravity is then ``world_gravity``, the
            carrier's work on the wrist is booked as external work, and energies are in
            the world frame.
        world_gravity: Gravity in the world frame with ``base_motion`` [m/s^2].
        sample_rate: Rate of the returned record [Hz]; an integer multiple or divisor
            of the controller's rate.
        integrator: ``"dopri5"`` (adaptive, default) or ``"rk4"`` (fixed step).
        tolerance: Relative tolerance of ``"dopri5"`` (absolute: × each state's scale).
        step: Fixed step of ``"rk4"`` [s] (default from :func:`stability_step`, rounded
            to divide the control and sample periods); for ``"dopri5"`` the largest step.
        progress: Show a progress bar on stderr (default: for runs over 2 s on a TTY).
        engine: ``"python"`` (the reference, any configuration), ``"compiled"``
            (:mod:`wristdyn.compiled`: the same model and loop in numba, 100× faster, for
            the built-in PID controller and sensors with constant loads; any other
            controller or sensors, or a callable f_tool or disturbance, run on
            :mod:`wristdyn.driver`, called from Python once per control sample with the
            plant compiled in between, ``info["engine"] == "compiled-driver"``; both need
            a fixed base, and run a wrist with or without cylinder bodies) or ``"auto"`` (compiled where
            supported, else python). On the driver a callable f_tool or disturbance is
            sampled at both ends of each control period and interpolated linearly inside
            it (``info["sampled_loads"]`` names them): exact for a load linear in t, an
            error of at most T²/8·max|f''| otherwise (T the control period), a step seen
            within one period; the Python engine evaluates them at every integration stage.
            valve_commands with a callable load run on the Python engine.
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

    Returns:
        The sampled result, its ``warnings`` filled by :func:`wristdyn.health.run_warnings`.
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


simulate.__signature__ = inspect.Signature(  # type: ignore[attr-defined]
    [inspect.Parameter(name, inspect.Parameter.POSITIONAL_OR_KEYWORD) for name in ("wrist", "reference", "duration")]
    + [inspect.Parameter("options", inspect.Parameter.POSITIONAL_OR_KEYWORD, default=None)]
    + [
        inspect.Parameter(f.name, inspect.Parameter.KEYWORD_ONLY, default=f.default)
        for f in dataclasses.fields(SimulationOptions)
    ],
    return_annotation="SimResult",
)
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
        raise ParameterError("reference", reference, f"a reference that can be sampled; it raised {exc!r}") from exc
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
    control_rate = float(getattr(ctrl, "sample_rate", 1000.0)) if valve_commands is None else 1000.0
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
    source = _command_source(ctrl, valve_commands)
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
        if reason is not None and valve_commands is None:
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
            raise ParameterError("engine", "compiled", f"a supported configuration ({driver_reason})")
        if reason is not None and driver_reason is None:
            from .driver import ENGINE_NAME, SampledLoads, run_driver

            wall0 = _time.perf_counter()
            loads = SampledLoads(f_tool if callable(f_tool) else None, disturbance if callable(disturbance) else None)
            at_start = {
                name: None if fn is None else np.asarray(fn(0.0), dtype=float) for name, fn in loads._asdict().items()
            }
            cplant = _compiled.CompiledPlant(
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
                controller=ctrl,
                sensors=sensor_set,
                sample_rate=sample_rate,
                integrator=integrator,
                tolerance=tolerance,
                step=step,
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
                    open_loop_rows[r], clipped = _checked_command(valve_commands(tk), source, tk, {})
                    n_clipped += clipped
            cplant = _compiled.CompiledPlant(
                plant, f_tool=f_tool, disturbance=disturbance, unloaded=wrist, payload=payload
            )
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
                sample_rate=sample_rate,
                integrator=integrator,
                tolerance=tolerance,
                step=step,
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
            command, clipped = _checked_command(raw, source, tk, where)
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

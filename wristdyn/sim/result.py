"""The sampled record of a simulation: arrays, balances, summary, CSV round trip.

:func:`wristdyn.sim.simulation.simulate` and the compiled engines return a :class:`SimResult`;
:func:`wristdyn.sim.health.run_warnings` fills its ``warnings``.
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import UsageError
from ..state import PRESSURE_NAMES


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
            healthy run. simulate() fills them with :func:`wristdyn.sim.health.run_warnings`.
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

    @property
    def axis_names(self) -> tuple[str, ...]:
        """The joints of the q columns: ``info["axes"]`` when the run named them, else the wrist's three."""
        names = self.info.get("axes")
        if names is not None:
            return tuple(names)
        n = self.q.shape[1] if self.q.ndim == 2 else 3
        return ("pitch", "swing", "roll") if n == 3 else tuple(f"axis_{i}" for i in range(n))

    def _nodes(self) -> tuple[str, ...]:
        """The pressure nodes in state order (the wrist's :data:`PRESSURE_NAMES` when they are its)."""
        return PRESSURE_NAMES if set(self.pressures) == set(PRESSURE_NAMES) else tuple(self.pressures)

    def summary(self) -> str:
        """A plain-text summary table of the run."""
        err = np.degrees(np.abs(self.tracking_error))
        lines = [
            f"simulated {self.duration:.3f} s in {self.wall_time:.2f} s wall ({self.real_time_factor:.2f}x real time), "
            f"{self._integrator_text()}, control period {self.control_period * 1e3:.3f} ms",
            f"{'axis':<6} {'final q [deg]':>14} {'ref [deg]':>10} {'peak |err| [deg]':>17} {'final |err| [deg]':>18}"
            f" {'peak |F| [N|N.m]':>17}",
        ]
        for i, name in enumerate(self.axis_names):
            lines.append(
                f"{name:<6} {math.degrees(self.q[-1, i]):14.4f} {math.degrees(self.q_ref[-1, i]):10.4f} "
                f"{err[:, i].max():17.4f} {err[-1, i]:18.5f} {np.abs(self.actuator_force[:, i]).max():17.1f}"
            )
        lines.append(
            "pressures [MPa abs]:   "
            + "  ".join(
                f"{k} {self.pressures[k].min() / 1e6:.2f}..{self.pressures[k].max() / 1e6:.2f}" for k in self._nodes()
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
        name = {
            "rosenbrock": "ROS34PW2 (linearly implicit)",
            "auto": "Dormand-Prince 5(4) / ROS34PW2 on stiffness",
        }.get(str(self.info.get("integrator")), "Dormand-Prince 5(4)")
        return (
            f"{name}, tolerance {self.info.get('tolerance', 0):.0e}, {steps} steps "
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
        :func:`wristdyn.sim.health.run_warnings` for the checks the arrays allow).

        Args:
            path: A CSV file written by :meth:`to_csv`.

        Returns:
            The record.

        Raises:
            UsageError: Naming the file, line or column: unreadable file, missing
                column, wrong column count, a cell that is not a number, bad metadata.
        """
        p = Path(path)
        try:
            text = p.read_text()
        except OSError as exc:
            raise UsageError("path", str(p), f"a readable CSV file ({exc})") from exc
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
                raise UsageError(f"{key} (line {n_comment})", value.strip(), f"JSON ({exc.msg})") from None
        rows = list(csv.reader(lines[n_comment:]))
        if not rows or not rows[0]:
            raise UsageError("path", str(p), "a CSV file written by SimResult.to_csv (header and data rows)")
        header = rows[0]
        data = np.empty((len(rows) - 1, len(header)))
        for i, row in enumerate(rows[1:]):
            line_no = n_comment + i + 2
            if len(row) != len(header):
                raise UsageError(f"line {line_no}", len(row), f"{len(header)} columns, as the header")
            for j, cell in enumerate(row):
                try:
                    data[i, j] = float(cell)
                except ValueError:
                    raise UsageError(f"{header[j]} (line {line_no})", cell, "a number") from None
        col = {name: data[:, j] for j, name in enumerate(header)}

        def need(name: str) -> np.ndarray:
            if name not in col:
                raise UsageError(f"column {name}", None, f"present in {p} (as SimResult.to_csv writes it)")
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

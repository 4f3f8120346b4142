"""Energy per duty cycle: what the pump delivered, what reached the load, what the valves burnt.

:func:`duty_cycle_energy` reads a run's energy ledger (:attr:`wristdyn.SimResult.energy`,
the quadratures both engines integrate, whose balance :meth:`~wristdyn.SimResult.energy_balance`
closes) over a time window, and the actuators' power from the record. It compares supplies on
one maneuver: a constant-pressure pump (:class:`~wristdyn.hydraulics.PumpSource`) burns the
difference between its setting and the load pressure in the valves; a load-sensing one
(:class:`~wristdyn.hydraulics.LoadSensingSupply`) only its margin.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputShapeError, UsageError
from ..sim.result import SimResult

_OTHER_LOSSES = ("return_line_loss", "leakage_loss", "friction_loss", "end_stop_loss", "compression_energy")
"""The ledger's terms besides the valves' and the relief's that :attr:`DutyCycleEnergy.other_losses` sums."""


@dataclass(frozen=True)
class DutyCycleEnergy:
    """The energy figures of one duty cycle [J] (a window of a run).

    Attributes:
        duration: Length of the window [s].
        pump_energy: ∫ (p_S − p_atm)·Q_pump dt, the pump's hydraulic output [J].
        useful_work: ∫ Σ_i max(F_i·ṡ_i, 0) dt, the positive mechanical work of the actuators
            on the wrist (rod forces and motor torque net of seal friction and end stops) [J].
        valve_loss: ∫ Σ Δp·Q over the valves' metering lands (the ledger's throttling loss) [J].
        relief_loss: ∫ (p_S − p_T)·Q_relief dt [J].
        other_losses: Return line, leakage, friction, end stops and oil compression [J].
        efficiency: useful_work / pump_energy [-] (0 when the pump did no work).
        valve_share: valve_loss / pump_energy [-] (0 when the pump did no work).
    """

    duration: float
    pump_energy: float
    useful_work: float
    valve_loss: float
    relief_loss: float
    other_losses: float
    efficiency: float
    valve_share: float

    @property
    def mean_pump_power(self) -> float:
        """pump_energy / duration [W]."""
        return self.pump_energy / self.duration if self.duration > 0.0 else 0.0

    def summary(self) -> str:
        """One line: pump energy, useful work, valve loss and efficiency."""
        return (
            f"pump {self.pump_energy:.1f} J ({self.mean_pump_power:.0f} W mean), useful {self.useful_work:.1f} J, "
            f"valves {self.valve_loss:.1f} J ({100.0 * self.valve_share:.1f} %), relief {self.relief_loss:.1f} J, "
            f"other {self.other_losses:.1f} J, efficiency {100.0 * self.efficiency:.2f} %"
        )


def duty_cycle_energy(result: SimResult, start: float | None = None, end: float | None = None) -> DutyCycleEnergy:
    """The energy figures of a run, or of its window [start, end], as one duty cycle.

    The ledger's terms are differences of its cumulative channels between the first and last
    record in the window; the useful work is the trapezoidal integral of the positive actuator
    power over the same records.

    Args:
        result: A simulation record (either engine, either supply).
        start: Start of the window [s]; default the run's start.
        end: End of the window [s]; default the run's end.

    Returns:
        The :class:`DutyCycleEnergy`.

    Raises:
        UsageError: If result is not a SimResult or the window holds fewer than two records.
        InputShapeError: If the record's forces or rates are not (samples, axes).
    """
    if not isinstance(result, SimResult):
        raise UsageError("result", type(result).__name__, "a SimResult")
    t = np.asarray(result.t, dtype=float)
    lo = t[0] if start is None else float(start)
    hi = t[-1] if end is None else float(end)
    window = np.flatnonzero((t >= lo) & (t <= hi))
    if window.size < 2:
        raise UsageError("window", (lo, hi), f"at least two records of the run's [{t[0]}, {t[-1]}] s")
    first, last = int(window[0]), int(window[-1])
    force = np.asarray(result.actuator_force, dtype=float)
    rate = np.asarray(result.sd, dtype=float)
    if force.shape != rate.shape or force.ndim != 2 or force.shape[0] != t.shape[0]:
        raise InputShapeError("actuator_force", force.shape, f"(samples, axes) like sd {rate.shape}")
    e = result.energy

    def spent(key: str) -> float:
        return float(e[key][last] - e[key][first])

    power = np.clip(np.sum(force * rate, axis=1), 0.0, None)[first : last + 1]
    span = t[first : last + 1]
    useful = float(np.sum(0.5 * (power[1:] + power[:-1]) * np.diff(span)))
    pump = spent("pump_energy")
    valves = spent("throttling_loss")
    return DutyCycleEnergy(
        duration=float(t[last] - t[first]),
        pump_energy=pump,
        useful_work=useful,
        valve_loss=valves,
        relief_loss=spent("relief_loss"),
        other_losses=sum(spent(k) for k in _OTHER_LOSSES),
        efficiency=useful / pump if pump > 0.0 else 0.0,
        valve_share=valves / pump if pump > 0.0 else 0.0,
    )


__all__ = ["DutyCycleEnergy", "duty_cycle_energy"]

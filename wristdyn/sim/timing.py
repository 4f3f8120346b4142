"""The time grid of a run (:func:`timing`), shared by the Python engine, the compiled engine and the driver.

Also :func:`stability_step`, RK4's default step: a conservative bound on the plant's fastest eigenvalue.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from ..errors import ParameterError, UsageError
from ..hydraulics import laws
from ..hydraulics.valve import ServoValve, Valve

if TYPE_CHECKING:
    from .plant import Plant

STABILITY_FACTOR = 2.0
"""|λ|·h bound used to choose the RK4 step (RK4 is stable to ≈ 2.8 on the real and imaginary axes)."""


def _null_slope(valve: Valve) -> float:
    """dQ/dΔp of a fully open land at Δp = 0, K/√Δp_t [m^3/(s.Pa)]."""
    return float(laws.orifice_flow_derivative(0.0, valve.conductance, float(valve.transition_pressure)))


def stability_step(plant: Plant) -> float:
    """An RK4 step [s] small enough for the plant's fastest modes (an upper bound on |λ|).

    Args:
        plant: The plant.
    """
    fluid = plant.fluid
    beta = laws.series_bulk_modulus(float(fluid.bulk_modulus), float(max(c.wall_bulk_modulus for c in plant.cylinders)))
    rates = []
    valves = plant.hydraulics.valves
    for i, cyl in enumerate(plant.cylinders):
        vc = valves[i]
        slope = 2.0 * _null_slope(vc) + 2.0 * vc.leakage_conductance + cyl.internal_leakage + cyl.external_leakage
        v_min = min(cyl.dead_volume_a + cyl.hose_volume_a, cyl.dead_volume_b + cyl.hose_volume_b)
        rates.append(beta / v_min * slope)
    mot, vc = plant.motor, valves[2]
    rates.append(
        beta
        / min(mot.chamber_volume_a, mot.chamber_volume_b)
        * (2.0 * _null_slope(vc) + 2.0 * vc.leakage_conductance + mot.internal_leakage + mot.external_leakage)
    )
    sup = plant.supply
    beta_s = laws.series_bulk_modulus(float(fluid.bulk_modulus), float(sup.line_wall_bulk_modulus))
    rates.append(
        beta_s
        / sup.line_volume
        * (sup.max_flow / sup.compensator_band + sup.relief_conductance + sum(2.0 * _null_slope(v) for v in valves))
    )
    for v in valves:
        rates.append(v.omega if isinstance(v, ServoValve) else laws.SOLENOID_FOLLOW_GAIN / v.switching_time)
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


class Integration(NamedTuple):
    """How a compiled run is integrated and recorded (:func:`~wristdyn.sim.compiled.run_compiled`, the driver).

    Attributes:
        sample_rate: Record rate [Hz].
        integrator: ``"dopri5"`` or ``"rk4"``.
        tolerance: dopri5 relative tolerance (absolute: × state.STATE_SCALES).
        step: dopri5 largest step or RK4 step [s] (None: the defaults of :func:`timing`).
    """

    sample_rate: float = 1000.0
    integrator: str = "dopri5"
    tolerance: float = 1e-6
    step: float | None = None


DEFAULT_INTEGRATION = Integration()
"""simulate()'s defaults: records at 1 kHz, dopri5 at a relative tolerance of 1e-6, the default steps."""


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
        integrator: ``"dopri5"``, ``"rk4"``, ``"rosenbrock"`` or ``"auto"`` (adaptive, as dopri5).
        step: RK4 step or the adaptive integrators' largest step [s] (RK4 default: stability_step(plant)).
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
    if integrator not in ("dopri5", "rk4", "rosenbrock", "auto"):
        raise UsageError("integrator", integrator, '"dopri5", "rk4", "rosenbrock" or "auto"')
    if step is not None and not (math.isfinite(step) and step > 0.0):
        raise ParameterError("step", step, "finite and > 0 [s]")
    t_control, t_sample = 1.0 / control_rate, 1.0 / sample_rate
    ratio = t_sample / t_control
    if abs(ratio - round(ratio)) > 1e-9 and abs(1.0 / ratio - round(1.0 / ratio)) > 1e-9:
        raise UsageError("sample_rate", sample_rate, f"an integer multiple or divisor of {control_rate} Hz")
    base = min(t_control, t_sample)
    if integrator == "rk4":
        if step is None:
            if plant is None:
                raise UsageError("step", None, "a step [s] or the plant (RK4's default step)")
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

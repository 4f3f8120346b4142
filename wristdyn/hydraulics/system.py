"""The wrist's hydraulic circuit: one supply, three valves, two cylinders, one motor."""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

from ..errors import ArgumentTypeError, ParameterError, UsageError
from . import laws
from .cylinder import Cylinder
from .fluid import Fluid
from .motor import RotaryMotor
from .supply import PumpSource
from .valve import LITRE_PER_MINUTE, ServoValve, SolenoidValve, Valve

if TYPE_CHECKING:
    from ..design.description import WristDesign

AXES = ("pitch", "swing", "roll")
"""Axis names in the order of the actuator coordinates s = (x1, x2, θm)."""


@dataclass(frozen=True)
class HydraulicParameters:
    """Parameters of the whole circuit (absolute pressures, SI units).

    Attributes:
        fluid: The hydraulic fluid.
        supply: Pump source unit (pump, relief, supply line, accumulator, tank).
        pitch_valve: Valve of the pitch cylinder.
        swing_valve: Valve of the side-swing cylinder.
        roll_valve: Valve of the roll motor.
        pitch_cylinder: Pitch cylinder.
        swing_cylinder: Side-swing cylinder.
        roll_motor: Roll motor.
    """

    fluid: Fluid = field(default_factory=Fluid)
    supply: PumpSource = field(default_factory=PumpSource)
    pitch_valve: Valve = field(default_factory=ServoValve)
    swing_valve: Valve = field(default_factory=ServoValve)
    roll_valve: Valve = field(
        default_factory=lambda: ServoValve(rated_flow=10.0 * LITRE_PER_MINUTE, null_leakage=0.2 * LITRE_PER_MINUTE)
    )
    pitch_cylinder: Cylinder = field(default_factory=Cylinder)
    swing_cylinder: Cylinder = field(default_factory=Cylinder)
    roll_motor: RotaryMotor = field(default_factory=RotaryMotor)

    def __post_init__(self) -> None:
        for name, kind in (
            ("fluid", Fluid),
            ("supply", PumpSource),
            ("pitch_cylinder", Cylinder),
            ("swing_cylinder", Cylinder),
            ("roll_motor", RotaryMotor),
        ):
            if not isinstance(getattr(self, name), kind):
                raise ArgumentTypeError(f"HydraulicParameters.{name}", getattr(self, name), kind.__name__)
        for name in ("pitch_valve", "swing_valve", "roll_valve"):
            if not isinstance(getattr(self, name), ServoValve | SolenoidValve):
                raise ArgumentTypeError(
                    f"HydraulicParameters.{name}", getattr(self, name), "ServoValve or SolenoidValve"
                )
        if self.supply.tank_pressure <= self.fluid.vapour_pressure:
            raise ParameterError(
                "PumpSource.tank_pressure",
                self.supply.tank_pressure,
                f"> the fluid's vapour pressure {self.fluid.vapour_pressure} Pa",
            )

    @property
    def valves(self) -> tuple[Valve, Valve, Valve]:
        """(pitch, swing, roll) valves."""
        return (self.pitch_valve, self.swing_valve, self.roll_valve)

    @property
    def cylinders(self) -> tuple[Cylinder, Cylinder]:
        """(pitch, swing) cylinders."""
        return (self.pitch_cylinder, self.swing_cylinder)

    def lossless(self) -> HydraulicParameters:
        """A copy without friction, leakage or valve null flow (for tests and linear analysis).

        The pump, relief valve and orifice throttling stay: they are the circuit,
        not parasitic losses.
        """
        no_friction = {
            "coulomb_friction": 0.0,
            "static_friction": 0.0,
            "viscous_friction": 0.0,
            "pressure_friction": 0.0,
            "internal_leakage": 0.0,
            "external_leakage": 0.0,
        }
        motor = replace(
            self.roll_motor, coulomb_friction=0.0, viscous_friction=0.0, internal_leakage=0.0, external_leakage=0.0
        )
        return replace(
            self,
            pitch_valve=replace(self.pitch_valve, null_leakage=0.0),
            swing_valve=replace(self.swing_valve, null_leakage=0.0),
            roll_valve=replace(self.roll_valve, null_leakage=0.0),
            pitch_cylinder=replace(self.pitch_cylinder, **no_friction),
            swing_cylinder=replace(self.swing_cylinder, **no_friction),
            roll_motor=motor,
        )

    def feedforward_command(
        self, axis: int, force: float, velocity: float, supply_pressure: float | None = None
    ) -> float:
        """Steady-state valve command that gives an actuator force at a speed.

        Inverts the valve's orifice law with the actuator's flows (critical-centre
        meter-in/meter-out). Extending at ẋ > 0, Q_A = A_A·ẋ enters through P→A and
        Q_B = A_B·ẋ leaves through B→T at the same opening o, so
        p_A = p_S − (Q_A/(K·o))², p_B = p_T + (Q_B/(K·o))², and
        F = p_A·A_A − p_B·A_B − p_atm·A_rod gives o. If that would pull p_A below the
        vapour pressure (an overrunning load), chamber A cavitates and the meter-out
        land alone sets the speed: p_A = p_v and o follows from B→T. Retracting and
        the motor (Q = D_m·ω, τ = D_m·(p_A − p_B)) likewise. The opening is then
        mapped back through the spool's lap and edge rounding
        (:meth:`~.valve.ServoValve.command_for_opening`). The law is
        :func:`.laws.feedforward_command`; this method picks the axis's parameters.

        Args:
            axis: 0 pitch, 1 swing (cylinders: force [N], velocity [m/s]), 2 roll
                (motor: torque [N.m], speed [rad/s]).
            force: Required actuator force [N] or torque [N.m].
            velocity: Actuator speed [m/s] or [rad/s].
            supply_pressure: Supply pressure [Pa]; default the compensator setting.

        Returns:
            Spool command in [−1, 1] (saturated where the force is unreachable).
        """
        if axis not in (0, 1, 2):
            raise UsageError("axis", axis, "0 (pitch), 1 (swing) or 2 (roll)")
        return laws.feedforward_command(
            float(force), float(velocity), self.feedforward_pressures(supply_pressure), self.feedforward_actuator(axis)
        )

    def feedforward_pressures(self, supply_pressure: float | None = None) -> laws.FeedforwardPressures:
        """The pressures :func:`.laws.feedforward_command` works between (p_S, p_T, p_atm, p_v) [Pa].

        Args:
            supply_pressure: Supply pressure [Pa]; default the compensator setting.
        """
        p_s = self.supply.compensator_pressure if supply_pressure is None else supply_pressure
        return laws.FeedforwardPressures(
            float(p_s),
            float(self.supply.tank_pressure),
            float(self.fluid.atmospheric_pressure),
            float(self.fluid.vapour_pressure),
        )

    def feedforward_actuator(self, axis: int) -> laws.FeedforwardActuator:
        """An axis's valve and actuator as :func:`.laws.feedforward_command` takes them.

        Args:
            axis: 0 pitch, 1 swing (A_A, A_B, A_rod [m^2]), 2 roll (D_m, D_m [m^3/rad] and 0).

        Returns:
            (K [m^3/(s.Pa^0.5)], A_A, A_B, A_rod, lap [-], edge rounding [-]).
        """
        if axis < 2:
            cyl = self.cylinders[axis]
            a_a, a_b, a_r = cyl.area_a, cyl.area_b, cyl.rod_area
        else:
            d_m = float(self.roll_motor.displacement)
            a_a, a_b, a_r = d_m, d_m, 0.0
        valve = self.valves[axis]
        return laws.FeedforwardActuator(
            float(valve.conductance),
            float(a_a),
            float(a_b),
            float(a_r),
            float(valve.lap),
            float(valve.opening_rounding),
        )


def default_hydraulics() -> HydraulicParameters:
    """The default circuit: 16 MPa pressure-compensated supply, servo valves, 40/22 mm cylinders.

    See each element's docstring for its defaults and their sources.
    """
    return HydraulicParameters()


class DesignMismatchWarning(UserWarning):
    """A simulation's hydraulic cylinders are not the wrist design's (bore or rod differ)."""


def matching_hydraulics(design: WristDesign, hydraulics: HydraulicParameters | None = None) -> HydraulicParameters:
    """Hydraulics whose pitch and swing cylinders have the design's bore and rod.

    The design is the one source of truth for the cylinders' sizes: their bodies in
    the URDF and their areas in the circuit follow from the same
    :class:`~wristdyn.design.cylinders.CylinderDesign`. Every other parameter (valves,
    supply, friction, volumes) is ``hydraulics``'s.

    Args:
        design: The wrist design (``wrist.design``).
        hydraulics: The circuit to adapt; default :func:`default_hydraulics`.

    Returns:
        The circuit with ``pitch_cylinder``/``swing_cylinder`` bore and rod from the design.
    """
    from ..design.description import WristDesign

    if not isinstance(design, WristDesign):
        raise ArgumentTypeError("design", design, "a wristdyn.WristDesign (e.g. wrist.design)")
    hyd = default_hydraulics() if hydraulics is None else hydraulics
    if not isinstance(hyd, HydraulicParameters):
        raise ArgumentTypeError("hydraulics", hydraulics, "HydraulicParameters or None")
    return replace(
        hyd,
        pitch_cylinder=replace(hyd.pitch_cylinder, bore=design.pitch_cylinder.bore, rod=design.pitch_cylinder.rod),
        swing_cylinder=replace(hyd.swing_cylinder, bore=design.swing_cylinder.bore, rod=design.swing_cylinder.rod),
    )


def design_mismatch(design: WristDesign | None, hydraulics: HydraulicParameters | None) -> str | None:
    """What differs between a design's cylinders and the circuit's (bore, rod), or None if nothing does.

    Args:
        design: The wrist's design, or None (a user URDF: nothing to compare).
        hydraulics: The circuit, or None for :func:`default_hydraulics`.
    """
    if design is None:
        return None
    hyd = default_hydraulics() if hydraulics is None else hydraulics
    diffs = [
        f"{name}_cylinder.{attr}: design {getattr(cyl, attr) * 1e3:g} mm, "
        f"hydraulics {getattr(hyd_cyl, attr) * 1e3:g} mm"
        for name, cyl, hyd_cyl in (
            ("pitch", design.pitch_cylinder, hyd.pitch_cylinder),
            ("swing", design.swing_cylinder, hyd.swing_cylinder),
        )
        for attr in ("bore", "rod")
        if getattr(cyl, attr) != getattr(hyd_cyl, attr)
    ]
    return "; ".join(diffs) if diffs else None


def warn_if_mismatched(design: WristDesign | None, hydraulics: HydraulicParameters | None) -> None:
    """Warn (:class:`DesignMismatchWarning`) when the circuit's cylinders are not the design's.

    A warning, not a refusal: studying a bore in the circuit alone on an unchanged
    wrist is a legitimate what-if (the bodies' inertia barely moves), and is what
    set-up files with ``[hydraulics.pitch_cylinder] bore = ...`` do.

    Args:
        design: The wrist's design (None: nothing to compare).
        hydraulics: The circuit, or None for the default.
    """
    diff = design_mismatch(design, hydraulics)
    if diff is not None:
        warnings.warn(
            f"the hydraulics' cylinders are not the wrist design's ({diff}): the cylinder bodies follow the design, "
            "the areas the hydraulics; use wristdyn.hydraulics.matching_hydraulics(wrist.design, hydraulics)",
            DesignMismatchWarning,
            stacklevel=3,
        )

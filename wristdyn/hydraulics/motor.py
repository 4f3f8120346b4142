"""The roll axis's rotary hydraulic motor."""

from __future__ import annotations

import math
from dataclasses import dataclass

from . import laws
from ._validate import non_negative, positive


@dataclass(frozen=True)
class RotaryMotor:
    """A fixed-displacement rotary motor; its rotor inertia is the model's armature on γ.

    Defaults: a 10 cm³/rev gerotor/orbit motor (22 N·m at 14 MPa), 1 m of DN6 hose
    per port.

    Attributes:
        displacement: Volume per radian [m^3/rad] (10 cm³/rev = 1.59e-6 m³/rad).
        chamber_volume_a: Port A volume, motor and hose [m^3].
        chamber_volume_b: Port B volume, motor and hose [m^3].
        wall_bulk_modulus: Effective bulk modulus of housing and hose walls [Pa].
        internal_leakage: Cross-port leakage A→B per Pa [m^3/(s.Pa)].
        external_leakage: Case-drain leakage per Pa (gauge) from each port [m^3/(s.Pa)].
        coulomb_friction: [N.m]. viscous_friction: [N.m.s/rad].
        friction_smoothing: Speed over which friction changes sign [rad/s].
    """

    displacement: float = 10e-6 / (2.0 * math.pi)
    chamber_volume_a: float = 4.0e-5
    chamber_volume_b: float = 4.0e-5
    wall_bulk_modulus: float = 2.0e9
    internal_leakage: float = 3e-13
    external_leakage: float = 5e-14
    coulomb_friction: float = 0.4
    viscous_friction: float = 0.02
    friction_smoothing: float = 0.01

    def __post_init__(self) -> None:
        positive(
            self, "displacement", "chamber_volume_a", "chamber_volume_b", "wall_bulk_modulus", "friction_smoothing"
        )
        non_negative(self, "internal_leakage", "external_leakage", "coulomb_friction", "viscous_friction")

    def friction(self, omega: float) -> float:
        """Friction torque opposing the speed [N.m]: T_c·tanh(ω/ω_ε) + b·ω (:func:`.laws.motor_friction`).

        Args:
            omega: Motor speed [rad/s].
        """
        return laws.motor_friction(
            float(omega), float(self.coulomb_friction), float(self.viscous_friction), float(self.friction_smoothing)
        )

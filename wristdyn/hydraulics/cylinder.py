"""The asymmetric (single-rod) hydraulic cylinder: areas, chambers, friction, end stops."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import ParameterError
from . import laws
from ._validate import non_negative, positive


@dataclass(frozen=True)
class Cylinder:
    """A double-acting single-rod cylinder between two linkage pivots.

    Chamber A is the cap (bore) side, pressurised to extend; B the rod side. The
    stroke x ∈ [0, S] comes from the linkage (S from the joint limits); the end stops
    sit at both ends. Defaults: bore 40 mm, rod 22 mm (ISO 3320 sizes, area ratio
    0.70), 16 MPa class mill-type cylinder, valve on the arm with 1 m of DN6 hose per
    port.

    Attributes:
        bore: Piston diameter [m].
        rod: Rod diameter [m], < bore.
        dead_volume_a: Cap-side volume at x = 0, cylinder part [m^3].
        dead_volume_b: Rod-side volume at x = S, cylinder part [m^3].
        hose_volume_a: Hose and manifold volume on port A [m^3].
        hose_volume_b: Hose and manifold volume on port B [m^3].
        wall_bulk_modulus: Effective bulk modulus of tube and hose walls [Pa].
        internal_leakage: Piston-seal leakage A→B per Pa [m^3/(s.Pa)].
        external_leakage: Rod-seal leakage B→drain per Pa (gauge) [m^3/(s.Pa)].
        coulomb_friction: Kinetic (Coulomb) seal friction [N].
        static_friction: Breakaway friction [N], >= coulomb_friction.
        stribeck_velocity: Velocity scale of the Stribeck drop [m/s].
        viscous_friction: Viscous friction coefficient [N.s/m].
        friction_smoothing: Velocity over which friction changes sign (tanh) [m/s].
        pressure_friction: Extra Coulomb friction per newton of p_A·A_A + p_B·A_B [-]
            (seal friction rising with pressure); 0 disables it.
        stop_stiffness: End-stop contact stiffness [N/m].
        stop_damping: Hunt–Crossley damping factor λ of the end stop [s/m]: the
            stop pushes with max(k·δ·(1 + λ·δ̇), 0), so it only dissipates energy.
    """

    bore: float = 0.040
    rod: float = 0.022
    dead_volume_a: float = 8e-6
    dead_volume_b: float = 8e-6
    hose_volume_a: float = 3.1e-5
    hose_volume_b: float = 3.1e-5
    wall_bulk_modulus: float = 2.0e9
    internal_leakage: float = 2e-13
    external_leakage: float = 1e-15
    coulomb_friction: float = 150.0
    static_friction: float = 220.0
    stribeck_velocity: float = 0.01
    viscous_friction: float = 1500.0
    friction_smoothing: float = 1e-3
    pressure_friction: float = 0.0
    stop_stiffness: float = 5e7
    stop_damping: float = 20.0

    def __post_init__(self) -> None:
        positive(
            self,
            "bore",
            "rod",
            "dead_volume_a",
            "dead_volume_b",
            "wall_bulk_modulus",
            "stribeck_velocity",
            "friction_smoothing",
            "stop_stiffness",
        )
        non_negative(
            self,
            "hose_volume_a",
            "hose_volume_b",
            "internal_leakage",
            "external_leakage",
            "coulomb_friction",
            "static_friction",
            "viscous_friction",
            "pressure_friction",
            "stop_damping",
        )
        if not self.rod < self.bore:
            raise ParameterError("Cylinder.rod", self.rod, f"< bore = {self.bore} m")
        if self.static_friction < self.coulomb_friction:
            raise ParameterError(
                "Cylinder.static_friction", self.static_friction, f">= coulomb_friction = {self.coulomb_friction} N"
            )

    @property
    def area_a(self) -> float:
        """Cap-side piston area A_A = π·D²/4 [m^2]."""
        return 0.25 * math.pi * self.bore**2

    @property
    def area_b(self) -> float:
        """Annulus area A_B = π·(D² − d²)/4 [m^2]."""
        return 0.25 * math.pi * (self.bore**2 - self.rod**2)

    @property
    def rod_area(self) -> float:
        """Rod cross-section A_A − A_B [m^2], on which the ambient pressure pushes."""
        return 0.25 * math.pi * self.rod**2

    def chamber_volumes(self, x: float, stroke: float) -> tuple[float, float]:
        """Oil volumes (V_A, V_B) at stroke x [m^3], hoses included (:func:`.laws.chamber_volumes`).

        Args:
            x: Rod extension [m].
            stroke: Full stroke S [m].
        """
        return laws.chamber_volumes(
            float(x),
            float(stroke),
            self.area_a,
            self.area_b,
            float(self.dead_volume_a + self.hose_volume_a),
            float(self.dead_volume_b + self.hose_volume_b),
        )

    def friction(self, v: float, p_a: float, p_b: float) -> float:
        """Seal friction opposing the rod velocity [N] (positive for v > 0).

        F = (F_c + (F_s − F_c)·exp(−(v/v_s)²))·tanh(v/v_ε) + b·v, with
        F_c and F_s += pressure_friction·(p_A·A_A + p_B·A_B) (:func:`.laws.cylinder_friction`).

        Args:
            v: Rod velocity [m/s].
            p_a: Absolute pressure in chamber A [Pa].
            p_b: Absolute pressure in chamber B [Pa].
        """
        return laws.cylinder_friction(float(v), float(p_a), float(p_b), self.area_a, self.area_b, self.seal_friction)

    @property
    def seal_friction(self) -> laws.SealFriction:
        """The constants of :func:`.laws.cylinder_friction` (F_c [N], F_s [N], v_s [m/s], b [N.s/m], v_ε [m/s], [-])."""
        return laws.SealFriction(
            float(self.coulomb_friction),
            float(self.static_friction),
            float(self.stribeck_velocity),
            float(self.viscous_friction),
            float(self.friction_smoothing),
            float(self.pressure_friction),
        )

    def stop_force(self, x: float, v: float, stroke: float) -> tuple[float, float, float]:
        """End-stop contact: force on the rod, spring energy, dissipated power.

        Args:
            x: Rod extension [m].
            v: Rod velocity [m/s].
            stroke: Full stroke S [m].

        Returns:
            (force along +x [N] — positive pushes the rod out, spring energy ½·k·δ²
            [J], dissipated power [W] >= 0), from :func:`.laws.end_stop`.
        """
        return laws.end_stop(float(x), float(v), float(stroke), float(self.stop_stiffness), float(self.stop_damping))

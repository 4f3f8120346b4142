"""The hydraulic fluid: density, bulk modulus, entrained air, vapour-pressure floor."""

from __future__ import annotations

from dataclasses import dataclass

from . import laws
from ._validate import in_range, non_negative, positive

ATMOSPHERIC_PRESSURE = 101325.0
"""Standard atmospheric pressure [Pa]."""


@dataclass(frozen=True)
class Fluid:
    """A hydraulic fluid with pressure-dependent effective bulk modulus.

    Defaults: mineral oil HLP 46 (DIN 51524-2) at 40–50 °C: density 870 kg/m³,
    isentropic tangent bulk modulus of the pure oil 1.6 GPa (Jelali & Kroll, Table
    3.1: 1.4–1.8 GPa), no free air, vapour pressure about 2 kPa. Use
    :meth:`water_glycol` for the fire-resistant HFC fluids common underground.

    Attributes:
        density: [kg/m^3].
        bulk_modulus: Bulk modulus of the gas-free fluid [Pa].
        air_fraction: Free (entrained) air volume fraction at atmospheric pressure [-].
        polytropic_index: Of the entrained air [-].
        vapour_pressure: Absolute pressure below which the fluid cavitates [Pa].
        cavitation_width: Width of the smooth floor above the vapour pressure [Pa]:
            the effective bulk modulus is scaled by 1 − exp(−(p − p_v)/width), so a
            chamber's pressure approaches p_v but never crosses it.
        atmospheric_pressure: Ambient absolute pressure [Pa].
    """

    density: float = 870.0
    bulk_modulus: float = 1.6e9
    air_fraction: float = 0.0
    polytropic_index: float = 1.4
    vapour_pressure: float = 2.0e3
    cavitation_width: float = 1.0e4
    atmospheric_pressure: float = ATMOSPHERIC_PRESSURE

    def __post_init__(self) -> None:
        positive(self, "density", "bulk_modulus", "polytropic_index", "cavitation_width", "atmospheric_pressure")
        non_negative(self, "vapour_pressure")
        in_range(self, "air_fraction", 0.0, 0.2)

    @classmethod
    def water_glycol(cls) -> Fluid:
        """HFC water-glycol fire-resistant fluid (ISO 6743-4): 1060 kg/m³, 3.0 GPa, p_v ≈ 10 kPa."""
        return cls(density=1060.0, bulk_modulus=3.0e9, vapour_pressure=1.0e4)

    def fluid_bulk_modulus(self, p: float) -> float:
        """Bulk modulus of the oil-air mixture at absolute pressure p [Pa], without the floor.

        The standard entrained-air model (Jelali & Kroll eq. 3.10): with free air
        fraction a at atmospheric pressure p_a and polytropic index n,
        β(p) = β_oil·(1 + a·(p_a/p)^(1/n)) / (1 + a·(p_a/p)^(1/n)·β_oil/(n·p))
        (:func:`.laws.fluid_bulk_modulus`).

        Args:
            p: Absolute pressure [Pa], > 0.
        """
        return laws.fluid_bulk_modulus(float(p), *self.bulk_parameters)

    @property
    def bulk_parameters(self) -> tuple[float, float, float, float]:
        """The fluid parameters of :func:`.laws.fluid_bulk_modulus` after p, as floats.

        (β_oil [Pa], air fraction [-], polytropic index [-], atmospheric pressure [Pa]).
        """
        return (
            float(self.bulk_modulus),
            float(self.air_fraction),
            float(self.polytropic_index),
            float(self.atmospheric_pressure),
        )

    def floor_factor(self, p: float) -> float:
        """The smooth vapour-pressure floor: 1 − exp(−(p − p_v)/width) for p > p_v, else 0 [-].

        Args:
            p: Absolute pressure [Pa].
        """
        return laws.vapour_floor_factor(float(p), float(self.vapour_pressure), float(self.cavitation_width))

    def effective_bulk_modulus(self, p: float, wall_bulk_modulus: float) -> float:
        """Effective bulk modulus of fluid in a compliant container, floor included [Pa].

        1/β_eff = 1/β_fluid(p) + 1/β_wall (series compliance of fluid and
        hose/tube walls), times :meth:`floor_factor` (:func:`.laws.effective_bulk_modulus`).

        Args:
            p: Absolute pressure [Pa].
            wall_bulk_modulus: Effective bulk modulus of the container walls [Pa].
        """
        return laws.effective_bulk_modulus(
            float(p),
            *self.bulk_parameters,
            float(self.vapour_pressure),
            float(self.cavitation_width),
            float(wall_bulk_modulus),
        )

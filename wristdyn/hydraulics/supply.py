"""The pump source unit: pressure-compensated pump, relief valve, supply line, accumulator."""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import ParameterError
from . import laws
from ._validate import positive
from .fluid import ATMOSPHERIC_PRESSURE
from .valve import LITRE_PER_MINUTE


@dataclass(frozen=True)
class Accumulator:
    """A gas-charged (bladder) accumulator on the supply line.

    Attributes:
        gas_volume: Gas volume at the precharge pressure [m^3].
        precharge_pressure: Absolute gas precharge pressure [Pa].
        polytropic_index: Of the gas [-] (1.0 isothermal … 1.4 adiabatic).
    """

    gas_volume: float = 0.7e-3
    precharge_pressure: float = 9e6 + ATMOSPHERIC_PRESSURE
    polytropic_index: float = 1.4

    def __post_init__(self) -> None:
        positive(self, "gas_volume", "precharge_pressure", "polytropic_index")

    @property
    def gas_parameters(self) -> tuple[float, float, float]:
        """(V0 [m^3], p0 [Pa], n [-]) as floats: the parameters of the :mod:`.laws` accumulator functions."""
        return float(self.gas_volume), float(self.precharge_pressure), float(self.polytropic_index)

    def oil_volume(self, p: float) -> float:
        """Oil held at absolute pressure p [m^3]: V0·(1 − (p0/p)^(1/n)) above precharge, else 0.

        Args:
            p: Absolute pressure [Pa].
        """
        return laws.accumulator_oil_volume(float(p), *self.gas_parameters)

    def compliance(self, p: float) -> float:
        """dV_oil/dp [m^3/Pa] at absolute pressure p (:func:`.laws.accumulator_compliance`).

        Args:
            p: Absolute pressure [Pa].
        """
        return laws.accumulator_compliance(float(p), *self.gas_parameters)

    def stored_energy(self, p: float, reference_pressure: float) -> float:
        """∫ (p' − p_ref)·dV_oil from precharge to p [J]: the gas's stored energy above p_ref.

        The law is :func:`.laws.accumulator_gas_energy`.

        Args:
            p: Absolute pressure [Pa].
            reference_pressure: Gauge reference [Pa] (ambient).
        """
        return laws.accumulator_gas_energy(float(p), *self.gas_parameters, float(reference_pressure))


@dataclass(frozen=True)
class PumpSource:
    """Pressure-compensated pump with relief valve, supply line and optional accumulator.

    All pressures are absolute. Defaults: a 40 L/min pressure-compensated axial
    piston pump set to 16 MPa (gauge) for the wrist's circuit, relief cracking at
    19 MPa and passing full pump flow at 21 MPa (the 16–21 MPa range of mining
    manipulators), 1 L of supply line (10 m of DN10 hose from the pump station), a
    3 bar return-line back pressure at the valves' T ports.

    Attributes:
        max_flow: Pump flow at full displacement [m^3/s].
        compensator_pressure: Pressure at which the pump has destroked fully [Pa].
        compensator_band: Pressure band over which it destrokes [Pa].
        relief_pressure: Relief valve cracking pressure [Pa].
        relief_conductance: Relief flow per Pa above cracking [m^3/(s.Pa)].
        line_volume: Supply line volume between pump and valves [m^3].
        line_wall_bulk_modulus: Effective bulk modulus of its walls [Pa].
        tank_pressure: Pressure at the valves' T ports [Pa].
        accumulator: Optional accumulator on the supply line.
        pressure_rounding: Rounding of the compensator and relief corners [Pa].
    """

    max_flow: float = 40.0 * LITRE_PER_MINUTE
    compensator_pressure: float = 16e6 + ATMOSPHERIC_PRESSURE
    compensator_band: float = 0.5e6
    relief_pressure: float = 19e6 + ATMOSPHERIC_PRESSURE
    relief_conductance: float = 40.0 * LITRE_PER_MINUTE / 2e6
    line_volume: float = 1.0e-3
    line_wall_bulk_modulus: float = 1.5e9
    tank_pressure: float = 3e5 + ATMOSPHERIC_PRESSURE
    accumulator: Accumulator | None = None
    pressure_rounding: float = 2e4

    def __post_init__(self) -> None:
        positive(
            self,
            "max_flow",
            "compensator_pressure",
            "compensator_band",
            "relief_pressure",
            "relief_conductance",
            "line_volume",
            "line_wall_bulk_modulus",
            "tank_pressure",
            "pressure_rounding",
        )
        if not self.compensator_pressure - self.compensator_band > self.tank_pressure:
            raise ParameterError(
                "PumpSource.compensator_pressure",
                self.compensator_pressure,
                f"> tank_pressure + compensator_band = {self.tank_pressure + self.compensator_band} Pa",
            )
        if not self.relief_pressure > self.compensator_pressure:
            raise ParameterError(
                "PumpSource.relief_pressure",
                self.relief_pressure,
                f"> compensator_pressure = {self.compensator_pressure} Pa",
            )

    def pump_flow(self, p_supply: float) -> float:
        """Pump delivery [m^3/s] at supply pressure p (full flow below the band, none above the setting).

        Args:
            p_supply: Supply pressure [Pa] (:func:`.laws.pump_flow`).
        """
        return laws.pump_flow(float(p_supply), *self.pump_parameters)

    @property
    def pump_parameters(self) -> tuple[float, float, float, float]:
        """(Q_max [m^3/s], p_c [Pa], band [Pa], rounding [Pa]) as floats: the parameters of :func:`.laws.pump_flow`."""
        return (
            float(self.max_flow),
            float(self.compensator_pressure),
            float(self.compensator_band),
            float(self.pressure_rounding),
        )

    def relief_flow(self, p_supply: float) -> float:
        """Relief valve flow to tank [m^3/s]: conductance × (p − cracking), C¹-rounded (:func:`.laws.relief_flow`).

        Args:
            p_supply: Supply pressure [Pa].
        """
        return laws.relief_flow(
            float(p_supply), float(self.relief_pressure), float(self.relief_conductance), float(self.pressure_rounding)
        )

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


@dataclass(frozen=True)
class LoadSensingSupply(PumpSource):
    """A load-sensing (LS) pump: its pressure follows the highest load pressure plus a margin.

    The pump of :class:`PumpSource` (flow, pressure cut-off, relief, line, accumulator,
    tank) with an LS compensator in front of the cut-off: the valves' LS ports
    (:func:`.laws.load_sensing_port_pressure`, each the working port its spool feeds, tank
    when centred) meet in a shuttle network whose output, the highest of them
    (:func:`.laws.smooth_max`, C^∞), is the load pressure p_LS. The pump regulates to
    min(p_LS + margin, compensator_pressure) (:func:`.laws.load_sensing_setting`) with the
    compensator's static characteristic over ``compensator_band``, through a first-order
    lag of its displacement fraction ε (:func:`.laws.load_sensing_displacement_rate`,
    τ·dε/dt = target − ε), the state it adds; it delivers max_flow·ε. In steady state the
    pump pressure sits in [p_LS + margin − band, p_LS + margin] (below the cut-off).

    Defaults and sources: a margin of 2 MPa (LS differentials of mobile LS pumps lie in
    about 1.4–2.5 MPa, set on the LS compensator; e.g. the DRS / DFR controllers of the
    Bosch Rexroth A10VO data sheet RE 92701); a 30 ms displacement time constant (the
    swash-plate control of an LS axial piston pump strokes in tens of milliseconds, the
    brief's 20–50 ms; a first-order lag of the displacement is the usual system-level
    model of the control piston and compensator spool, e.g. N. D. Manring and R. C.
    Fales, Hydraulic Control Systems, 2nd ed., Wiley 2019, on pump control); an LS port
    that switches from tank to the fed port over 2 % of spool travel; a 50 kPa smoothing
    of the maximum (with all n valves centred it reads at most 50 kPa·ln(n + 1) above tank).
    These are representative values, not a particular pump's: set them from its data sheet.

    Attributes:
        margin: LS margin Δp_LS [Pa], > 0.
        time_constant: Displacement time constant τ [s], > 0.
        sensing_width: Spool travel over which an LS port switches from tank to the fed port [-], in (0, 1).
        load_pressure_smoothing: Width of the smooth maximum over the LS ports [Pa], > 0.
    """

    margin: float = 2.0e6
    time_constant: float = 0.03
    sensing_width: float = 0.02
    load_pressure_smoothing: float = 5e4

    def __post_init__(self) -> None:
        super().__post_init__()
        positive(self, "margin", "time_constant", "sensing_width", "load_pressure_smoothing")
        if not self.sensing_width < 1.0:
            raise ParameterError("LoadSensingSupply.sensing_width", self.sensing_width, "< 1 (a fraction of travel)")
        if not self.tank_pressure + self.margin < self.compensator_pressure:
            raise ParameterError(
                "LoadSensingSupply.margin",
                self.margin,
                f"< compensator_pressure − tank_pressure = {self.compensator_pressure - self.tank_pressure} Pa",
            )

    def setting(self, p_load: float) -> float:
        """The pressure the pump regulates to at load pressure p_LS [Pa] (:func:`.laws.load_sensing_setting`).

        Args:
            p_load: The highest load pressure p_LS [Pa].
        """
        return laws.load_sensing_setting(
            float(p_load), float(self.margin), float(self.compensator_pressure), float(self.pressure_rounding)
        )

    def displacement_rate(self, displacement: float, p_supply: float, p_load: float) -> float:
        """dε/dt [1/s] at displacement ε, pump and load pressure (:func:`.laws.load_sensing_displacement_rate`).

        Args:
            displacement: ε [-].
            p_supply: Pump pressure [Pa].
            p_load: The highest load pressure p_LS [Pa].
        """
        return laws.load_sensing_displacement_rate(
            float(displacement),
            float(p_supply),
            float(p_load),
            float(self.margin),
            float(self.compensator_pressure),
            float(self.compensator_band),
            float(self.pressure_rounding),
            float(self.time_constant),
        )

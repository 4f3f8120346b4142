"""Directional control valves: a 4/3 proportional servo valve and an on/off solenoid valve.

Both are 4-way, 3-position valves with ports P (supply), T (tank), A and B. A
normalised opening u ∈ [−1, 1] opens P→A and B→T for u > 0 (extending a cylinder),
P→B and A→T for u < 0. Each land is an orifice (:func:`~.orifice.orifice_flow`)
with conductance K = Q_N / √Δp_N from the datasheet rating (rated flow Q_N at a
rated pressure drop Δp_N per land; ISO 10770-1 rates at 35 bar per land, 70 bar
across the valve), plus a laminar null-leakage conductance across every land.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import ParameterError
from . import laws
from ._validate import in_range, non_negative, positive

LITRE_PER_MINUTE = 1e-3 / 60.0
"""1 L/min in [m^3/s]."""


@dataclass(frozen=True)
class ValveFlows:
    """Flows through the four lands of a 4/3 valve [m^3/s] (positive in the arrow's direction).

    Attributes:
        p_to_a: P→A. a_to_t: A→T. p_to_b: P→B. b_to_t: B→T.
    """

    p_to_a: float
    a_to_t: float
    p_to_b: float
    b_to_t: float

    @property
    def into_a(self) -> float:
        """Net flow into port A [m^3/s]."""
        return self.p_to_a - self.a_to_t

    @property
    def into_b(self) -> float:
        """Net flow into port B [m^3/s]."""
        return self.p_to_b - self.b_to_t

    @property
    def from_supply(self) -> float:
        """Flow drawn from P [m^3/s]."""
        return self.p_to_a + self.p_to_b

    @property
    def to_tank(self) -> float:
        """Flow returned to T [m^3/s]."""
        return self.a_to_t + self.b_to_t


@dataclass(frozen=True)
class _FourWayValve:
    """Common land geometry of the 4/3 valves."""

    rated_flow: float
    rated_pressure_drop: float
    lap: float
    null_leakage: float
    null_leakage_pressure: float
    transition_pressure: float
    opening_rounding: float

    def _validate(self) -> None:
        positive(
            self,
            "rated_flow",
            "rated_pressure_drop",
            "null_leakage_pressure",
            "transition_pressure",
            "opening_rounding",
        )
        non_negative(self, "null_leakage")
        in_range(self, "lap", -0.5, 0.5)
        if self.opening_rounding >= 0.5:
            raise ParameterError(f"{type(self).__name__}.opening_rounding", self.opening_rounding, "< 0.5")

    @property
    def conductance(self) -> float:
        """K = Q_N / √Δp_N of one fully open land [m^3/(s.Pa^0.5)]."""
        return self.rated_flow / math.sqrt(self.rated_pressure_drop)

    @property
    def leakage_conductance(self) -> float:
        """Laminar conductance of one land at null [m^3/(s.Pa)].

        The datasheet's null leakage is measured P→T with A and B blocked: two
        paths (P→A→T, P→B→T) of two lands each in series, so the total is
        G·Δp_PT for a per-land conductance G.
        """
        return self.null_leakage / self.null_leakage_pressure

    def land_openings(self, u: float) -> tuple[float, float]:
        """Normalised openings (P→A and B→T, P→B and A→T) of a spool at u ∈ [−1, 1] [-].

        A positive lap (overlap) closes both lands around null; a negative lap
        (underlap) keeps them partly open. Openings reach 1 at |u| = 1
        (:func:`.laws.land_openings`).

        Args:
            u: Spool position [-], clipped to [−1, 1].
        """
        return laws.land_openings(float(u), float(self.lap), float(self.opening_rounding))

    def command_for_opening(self, opening: float) -> float:
        """The spool position u >= 0 whose P→A land opening is ``opening`` (inverse of :meth:`land_openings`).

        Args:
            opening: Normalised land opening in [0, 1].

        Returns:
            u in [lap, 1] (0 for no opening with an underlapped spool clipped at 0).
        """
        return laws.command_for_opening(float(opening), float(self.lap), float(self.opening_rounding))

    def flows(self, u: float, p_supply: float, p_tank: float, p_a: float, p_b: float) -> ValveFlows:
        """Flows through the four lands [m^3/s] (:func:`.laws.land_flows`).

        Args:
            u: Spool opening [-], clipped to [−1, 1].
            p_supply: Absolute pressure at P [Pa].
            p_tank: Absolute pressure at T [Pa].
            p_a: Absolute pressure at A [Pa].
            p_b: Absolute pressure at B [Pa].
        """
        p_to_a, a_to_t, p_to_b, b_to_t = laws.land_flows(
            float(u),
            float(p_supply),
            float(p_tank),
            float(p_a),
            float(p_b),
            self.conductance,
            self.leakage_conductance,
            float(self.transition_pressure),
            float(self.lap),
            float(self.opening_rounding),
        )
        return ValveFlows(p_to_a=p_to_a, a_to_t=a_to_t, p_to_b=p_to_b, b_to_t=b_to_t)


@dataclass(frozen=True)
class ServoValve(_FourWayValve):
    """A 4/3 proportional servo valve with second-order spool dynamics.

    Defaults are those of a direct-drive servo-proportional valve of 20 L/min
    (e.g. Moog D633 class): rated at 35 bar per land, critical centre, null
    leakage 0.3 L/min at 70 bar P→T, −90° phase near 60 Hz, damping 0.7.

    Attributes:
        rated_flow: Flow per land at the rated pressure drop and full opening [m^3/s].
        rated_pressure_drop: Rated pressure drop per land [Pa].
        bandwidth: Natural frequency of the spool's second-order response [Hz].
        damping: Damping ratio of the spool response [-].
        lap: Overlap (> 0) or underlap (< 0) as a fraction of full travel [-].
        null_leakage: Total P→T leakage at null [m^3/s] at null_leakage_pressure.
        null_leakage_pressure: P→T pressure drop of the null-leakage rating [Pa].
        transition_pressure: Δp_t of the orifice regularisation [Pa].
        opening_rounding: Rounding of the land edges, as a fraction of travel [-].
        command_limit: Saturation of the spool command [-], in (0, 1].
    """

    rated_flow: float = 20.0 * LITRE_PER_MINUTE
    rated_pressure_drop: float = 35e5
    lap: float = 0.0
    null_leakage: float = 0.3 * LITRE_PER_MINUTE
    null_leakage_pressure: float = 70e5
    transition_pressure: float = 0.5e5
    opening_rounding: float = 1e-3
    bandwidth: float = 60.0
    damping: float = 0.7
    command_limit: float = 1.0

    def __post_init__(self) -> None:
        self._validate()
        positive(self, "bandwidth", "damping")
        in_range(self, "command_limit", 1e-6, 1.0)

    @property
    def omega(self) -> float:
        """Spool natural angular frequency 2π·bandwidth [rad/s]."""
        return 2.0 * math.pi * self.bandwidth


@dataclass(frozen=True)
class SolenoidValve(_FourWayValve):
    """An on/off 4/3 solenoid valve (the paper's "valve system composed of solenoid valves").

    The spool moves between −1, 0 and +1 at a constant rate, taking
    switching_time for a full 0 → ±1 stroke. A command u selects +1 for
    u > threshold, −1 for u < −threshold, 0 (centre, all ports blocked) otherwise.

    Attributes:
        rated_flow: Flow per land at the rated pressure drop [m^3/s].
        rated_pressure_drop: Rated pressure drop per land [Pa].
        switching_time: Time for a full 0 → ±1 spool stroke [s] (DC solenoids 20–60 ms).
        threshold: Command magnitude that energises a solenoid [-].
        lap: Overlap of the spool [-] (on/off valves are overlapped).
        null_leakage: Total P→T leakage in the centre position [m^3/s].
        null_leakage_pressure: Pressure drop of that rating [Pa].
        transition_pressure: Δp_t of the orifice regularisation [Pa].
        opening_rounding: Rounding of the land edges [-].
    """

    rated_flow: float = 20.0 * LITRE_PER_MINUTE
    rated_pressure_drop: float = 35e5
    lap: float = 0.1
    null_leakage: float = 0.05 * LITRE_PER_MINUTE
    null_leakage_pressure: float = 70e5
    transition_pressure: float = 0.5e5
    opening_rounding: float = 1e-3
    switching_time: float = 0.03
    threshold: float = 0.5

    def __post_init__(self) -> None:
        self._validate()
        positive(self, "switching_time")
        in_range(self, "threshold", 1e-6, 1.0)

    def target(self, command: float) -> float:
        """The spool position a command selects: −1, 0 or +1 (:func:`.laws.solenoid_target`).

        Args:
            command: Valve command [-].
        """
        return laws.solenoid_target(float(command), float(self.threshold))


Valve = ServoValve | SolenoidValve

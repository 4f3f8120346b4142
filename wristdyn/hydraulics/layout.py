"""The circuit's constants as one packed float64 row: one layout, one packing function.

Both engines read the hydraulic constants from this row: the Python
:class:`~wristdyn.sim.plant.Plant` holds it as ``Plant.circuit``, the compiled engine
keeps it at the end of its packed plant row (:func:`wristdyn.sim.packing.pack_plant`);
the circuit right-hand side (:mod:`wristdyn.hydraulics.circuit`) and the equilibrium
(:mod:`wristdyn.hydraulics.equilibrium`) read it at an offset ``c``.

The circuit is data: a fluid, a supply and an ordered list of :class:`Actuator` (a
valve driving a cylinder or a motor). The number of actuators and their kinds are
read from the row; the wrist is [pitch cylinder, swing cylinder, roll motor]
(:func:`wrist_actuators`).

Global block (offsets ``L_*`` from the row's start):

=================  =====================================================  ==========
offset             meaning                                                unit
=================  =====================================================  ==========
L_N                number of actuators n                                  [-]
L_P_V              vapour pressure p_v                                    [Pa]
L_CAV_WIDTH        cavitation width                                       [Pa]
L_P_ATM            ambient pressure p_atm                                 [Pa]
L_AIR              entrained air fraction                                 [-]
L_BULK             oil bulk modulus β_oil                                 [Pa]
L_AIR_N            polytropic index of the air                            [-]
L_P_TANK           tank (return line) pressure p_T                        [Pa]
L_MAX_FLOW         pump flow Q_max                                        [m^3/s]
L_COMP_P           compensator pressure                                   [Pa]
L_COMP_BAND        compensator band                                       [Pa]
L_P_ROUND          pressure rounding of pump and relief                   [Pa]
L_RELIEF_P         relief cracking pressure                               [Pa]
L_RELIEF_K         relief conductance                                     [m^3/(s.Pa)]
L_LINE_V           supply line volume V_S                                 [m^3]
L_LINE_WALL        line wall modulus                                      [Pa]
L_LINE_BETA        series modulus of oil and line wall                    [Pa]
L_HAS_ACC          1 with an accumulator, else 0                          [-]
L_ACC_V0           accumulator gas volume                                 [m^3]
L_ACC_P0           accumulator precharge pressure                         [Pa]
L_ACC_N            accumulator gas polytropic index                       [-]
L_O_SUPPLY         index of the first supply output (``net_flow_supply``) [-]
L_O_FORCE          index of the first actuator force output               [-]
L_LOAD_SENSING     1 with a load-sensing pump, else 0                     [-]
L_LS_MARGIN        LS margin Δp_LS                                        [Pa]
L_LS_TAU           displacement time constant τ                           [s]
L_LS_WIDTH         spool travel over which an LS port switches            [-]
L_LS_SMOOTHING     width of the smooth maximum of the LS ports            [Pa]
L_PUMP_STATE       state index of the displacement ε (-1 without LS)      [-]
=================  =====================================================  ==========

Then n actuator blocks of :data:`N_ACTUATOR_FIELDS`, actuator i's at
``L_ACTUATOR + i·N_ACTUATOR_FIELDS`` (offsets ``A_*`` within a block):

=================  =======================================================  ==================
offset             meaning                                                  unit
=================  =======================================================  ==================
A_KIND             :data:`CYLINDER` or :data:`MOTOR`                         [-]
A_O_START          index of the actuator's first output                      [-]
A_VALVE_KIND       :data:`SERVO` or :data:`SOLENOID`                         [-]
A_K                land conductance K                                        [m^3/(s.Pa^0.5)]
A_G                land leakage conductance G                                [m^3/(s.Pa)]
A_DP_T             orifice transition pressure Δp_t                          [Pa]
A_LAP              spool lap                                                 [-]
A_ROUND            opening rounding                                          [-]
A_OMEGA            servo spool natural frequency (0 for a solenoid)          [rad/s]
A_ZETA             servo spool damping (0 for a solenoid)                    [-]
A_LIMIT            servo command limit (1 for a solenoid)                    [-]
A_SWITCHING_TIME   solenoid full-stroke time (0 for a servo)                 [s]
A_THRESHOLD        solenoid switching threshold (0 for a servo)              [-]
A_AREA_A           piston area A_A; motor: displacement D                    [m^2]; [m^3/rad]
A_AREA_B           annulus area A_B; motor: displacement D                   [m^2]; [m^3/rad]
A_ROD_AREA         rod area A_R (ambient pressure on the rod); motor: 0      [m^2]
A_V0A              dead + hose volume of A; motor: chamber volume A          [m^3]
A_V0B              dead + hose volume of B; motor: chamber volume B          [m^3]
A_K_INT            internal (A→B) leakage coefficient                        [m^3/(s.Pa)]
A_K_EXT            external leakage coefficient (cylinder: from B; motor:    [m^3/(s.Pa)]
                   from A and from B)
A_BETA             series modulus of oil and wall                            [Pa]
A_WALL             wall modulus                                              [Pa]
A_COULOMB          Coulomb friction                                          [N]; [N.m]
A_STATIC           static friction (cylinder)                                [N]
A_P_FRICTION       pressure-dependent friction coefficient (cylinder)        [m^2]
A_STRIBECK         Stribeck velocity (cylinder)                              [m/s]
A_SMOOTHING        friction smoothing velocity                               [m/s]; [rad/s]
A_VISCOUS          viscous friction                                          [N.s/m]; [N.m.s/rad]
A_STOP_K           end-stop stiffness (cylinder)                             [N/m]
A_STOP_LAMBDA      end-stop damping (cylinder)                               [N.s/m]
A_STROKE           full stroke S (cylinder)                                  [m]
=================  =======================================================  ==================
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError, UsageError
from ..state import output_offsets, state_offsets
from . import laws
from .cylinder import Cylinder
from .fluid import Fluid
from .motor import RotaryMotor
from .supply import LoadSensingSupply, PumpSource
from .system import HydraulicParameters
from .valve import ServoValve, SolenoidValve

(
    L_N,
    L_P_V,
    L_CAV_WIDTH,
    L_P_ATM,
    L_AIR,
    L_BULK,
    L_AIR_N,
    L_P_TANK,
    L_MAX_FLOW,
    L_COMP_P,
    L_COMP_BAND,
    L_P_ROUND,
    L_RELIEF_P,
    L_RELIEF_K,
    L_LINE_V,
    L_LINE_WALL,
    L_LINE_BETA,
    L_HAS_ACC,
    L_ACC_V0,
    L_ACC_P0,
    L_ACC_N,
    L_O_SUPPLY,
    L_O_FORCE,
    L_LOAD_SENSING,
    L_LS_MARGIN,
    L_LS_TAU,
    L_LS_WIDTH,
    L_LS_SMOOTHING,
    L_PUMP_STATE,
) = range(29)
L_ACTUATOR = 29
"""Offset of the first actuator block."""
(
    A_KIND,
    A_O_START,
    A_VALVE_KIND,
    A_K,
    A_G,
    A_DP_T,
    A_LAP,
    A_ROUND,
    A_OMEGA,
    A_ZETA,
    A_LIMIT,
    A_SWITCHING_TIME,
    A_THRESHOLD,
    A_AREA_A,
    A_AREA_B,
    A_ROD_AREA,
    A_V0A,
    A_V0B,
    A_K_INT,
    A_K_EXT,
    A_BETA,
    A_WALL,
    A_COULOMB,
    A_STATIC,
    A_P_FRICTION,
    A_STRIBECK,
    A_SMOOTHING,
    A_VISCOUS,
    A_STOP_K,
    A_STOP_LAMBDA,
    A_STROKE,
) = range(31)
N_ACTUATOR_FIELDS = 31
"""Length of one actuator block."""

CYLINDER = 0
"""A_KIND of a differential cylinder (force [N], stroke [m])."""
MOTOR = 1
"""A_KIND of a rotary motor (torque [N.m], angle [rad])."""
SERVO = 0
"""A_VALVE_KIND of a servo valve (second-order spool)."""
SOLENOID = 1
"""A_VALVE_KIND of a solenoid (switching) valve."""


@dataclass(frozen=True)
class Actuator:
    """One actuator of a circuit: a valve and the cylinder or motor it drives.

    Attributes:
        valve: Its valve.
        element: Its cylinder or motor.
        stroke: A cylinder's full stroke S [m] (from its linkage); unused for a motor.
    """

    valve: ServoValve | SolenoidValve
    element: Cylinder | RotaryMotor
    stroke: float = 0.0


def circuit_length(n: int) -> int:
    """Length of the packed row of a circuit of n actuators."""
    return L_ACTUATOR + n * N_ACTUATOR_FIELDS


def wrist_actuators(hydraulics: HydraulicParameters, strokes: Sequence[float]) -> tuple[Actuator, ...]:
    """The wrist's circuit as a list: (pitch cylinder, swing cylinder, roll motor), each with its valve.

    Args:
        hydraulics: The wrist's circuit parameters.
        strokes: Full strokes of the pitch and swing cylinders [m].
    """
    pitch, swing = hydraulics.cylinders
    v_pitch, v_swing, v_roll = hydraulics.valves
    return (
        Actuator(v_pitch, pitch, float(strokes[0])),
        Actuator(v_swing, swing, float(strokes[1])),
        Actuator(v_roll, hydraulics.roll_motor),
    )


def _valve_fields(valve: ServoValve | SolenoidValve) -> tuple[float, ...]:
    """(A_VALVE_KIND … A_THRESHOLD) of a valve."""
    lands = (
        valve.conductance,
        valve.leakage_conductance,
        float(valve.transition_pressure),
        float(valve.lap),
        float(valve.opening_rounding),
    )
    if isinstance(valve, ServoValve):
        return (SERVO, *lands, valve.omega, float(valve.damping), float(valve.command_limit), 0.0, 0.0)
    return (SOLENOID, *lands, 0.0, 0.0, 1.0, float(valve.switching_time), float(valve.threshold))


def _element_fields(fluid: Fluid, element: Cylinder | RotaryMotor, stroke: float) -> tuple[float, ...]:
    """(A_AREA_A … A_STROKE) of a cylinder or a motor."""
    beta = laws.series_bulk_modulus(float(fluid.bulk_modulus), float(element.wall_bulk_modulus))
    if isinstance(element, Cylinder):
        c = element
        return (
            c.area_a,
            c.area_b,
            c.rod_area,
            float(c.dead_volume_a + c.hose_volume_a),
            float(c.dead_volume_b + c.hose_volume_b),
            float(c.internal_leakage),
            float(c.external_leakage),
            beta,
            float(c.wall_bulk_modulus),
            float(c.coulomb_friction),
            float(c.static_friction),
            float(c.pressure_friction),
            float(c.stribeck_velocity),
            float(c.friction_smoothing),
            float(c.viscous_friction),
            float(c.stop_stiffness),
            float(c.stop_damping),
            float(stroke),
        )
    m = element
    return (
        float(m.displacement),
        float(m.displacement),
        0.0,
        float(m.chamber_volume_a),
        float(m.chamber_volume_b),
        float(m.internal_leakage),
        float(m.external_leakage),
        beta,
        float(m.wall_bulk_modulus),
        float(m.coulomb_friction),
        0.0,
        0.0,
        0.0,
        float(m.friction_smoothing),
        float(m.viscous_friction),
        0.0,
        0.0,
        0.0,
    )


def _load_sensing_fields(supply: PumpSource, n: int) -> tuple[float, ...]:
    """(L_LOAD_SENSING … L_PUMP_STATE) of a supply feeding n actuators (zeros and -1 without load sensing)."""
    if not isinstance(supply, LoadSensingSupply):
        return (0.0, 0.0, 0.0, 0.0, 0.0, -1.0)
    return (
        1.0,
        float(supply.margin),
        float(supply.time_constant),
        float(supply.sensing_width),
        float(supply.load_pressure_smoothing),
        float(state_offsets(n, load_sensing=True).pump),
    )


def has_load_sensing(row: np.ndarray, offset: int = 0) -> bool:
    """Whether a packed circuit row has a load-sensing pump (and so the displacement state).

    Args:
        row: Packed row (:func:`pack_circuit`).
        offset: Offset of the circuit in it.
    """
    return bool(row[offset + L_LOAD_SENSING] != 0.0)


def pack_circuit(fluid: Fluid, supply: PumpSource, actuators: Sequence[Actuator]) -> np.ndarray:
    """A circuit's constants as one row (the layout of this module's docstring).

    Args:
        fluid: The oil.
        supply: Pump, compensator, relief, line and accumulator.
        actuators: The actuators in circuit (state) order.

    Returns:
        The packed row (:func:`circuit_length` (n),).

    Raises:
        UsageError: If there is no actuator.
        ParameterError: If a cylinder's stroke is not finite and > 0.
    """
    n = len(actuators)
    if n < 1:
        raise UsageError("actuators", n, "at least one actuator")
    kinds = [isinstance(a.element, RotaryMotor) for a in actuators]
    outputs = output_offsets(kinds)
    row = np.zeros(circuit_length(n))
    acc = supply.accumulator
    row[:L_ACTUATOR] = (
        n,
        fluid.vapour_pressure,
        fluid.cavitation_width,
        fluid.atmospheric_pressure,
        fluid.air_fraction,
        fluid.bulk_modulus,
        fluid.polytropic_index,
        supply.tank_pressure,
        supply.max_flow,
        supply.compensator_pressure,
        supply.compensator_band,
        supply.pressure_rounding,
        supply.relief_pressure,
        supply.relief_conductance,
        supply.line_volume,
        supply.line_wall_bulk_modulus,
        laws.series_bulk_modulus(float(fluid.bulk_modulus), float(supply.line_wall_bulk_modulus)),
        0.0 if acc is None else 1.0,
        0.0 if acc is None else acc.gas_volume,
        0.0 if acc is None else acc.precharge_pressure,
        0.0 if acc is None else acc.polytropic_index,
        outputs.supply,
        outputs.force,
        *_load_sensing_fields(supply, n),
    )
    for i, actuator in enumerate(actuators):
        if not kinds[i] and not (np.isfinite(actuator.stroke) and actuator.stroke > 0.0):
            raise ParameterError(f"actuators[{i}].stroke", actuator.stroke, "finite and > 0 [m] for a cylinder")
        a = L_ACTUATOR + i * N_ACTUATOR_FIELDS
        block = (
            MOTOR if kinds[i] else CYLINDER,
            outputs.actuators[i],
            *_valve_fields(actuator.valve),
            *_element_fields(fluid, actuator.element, actuator.stroke),
        )
        row[a : a + N_ACTUATOR_FIELDS] = block
    return row


def pack_wrist_circuit(hydraulics: HydraulicParameters, strokes: Sequence[float]) -> np.ndarray:
    """:func:`pack_circuit` of the wrist (:func:`wrist_actuators`).

    Args:
        hydraulics: The wrist's circuit parameters.
        strokes: Full strokes of the pitch and swing cylinders [m].
    """
    return pack_circuit(hydraulics.fluid, hydraulics.supply, wrist_actuators(hydraulics, strokes))

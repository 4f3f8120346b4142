"""The simulation state's schema, in one place: names, indices, units and tolerance scales.

Both engines (:mod:`wristdyn.sim.plant` / :mod:`wristdyn.sim.simulation` and the compiled
:mod:`wristdyn.sim.compiled`) read their layout from here. Everything is a module
constant (ints, tuples of str, a float array), so numba freezes the values into
compiled code; :mod:`wristdyn.sim.compiled` hashes this file into its cache key.

State x (all SI, absolute pressures):

====== ==========================================================
index  meaning
====== ==========================================================
0–2    s = (x1 [m], x2 [m], θm [rad])
3–5    ṡ
6      z_S = ln(p_S − p_v): supply pressure
7–12   z = ln(p − p_v) of p_A, p_B of the pitch cylinder, swing cylinder, roll motor
13–15  spool positions u (normalised)
16–18  spool velocities u̇ [1/s] (zero for solenoid valves)
19–32  quadratures: energies [J] and volumes [m^3], see QUADRATURES
33     with a load-sensing supply only: the pump's displacement fraction ε [-]
====== ==========================================================

The load-sensing pump's state (:class:`wristdyn.hydraulics.LoadSensingSupply`) comes after
the quadratures, so that a constant-pressure circuit's layout is unchanged by it; it is
not part of the core state (``StateOffsets.quadrature``): the analytic circuit Jacobian
gives its row and column apart (:func:`wristdyn.hydraulics.circuit_jacobian.pump_jacobian`),
and the Rosenbrock W-method integrates it through its stages explicitly, as it does the
quadratures (order kept: a W-method admits any approximation of the Jacobian).

The algebraic outputs of one rhs evaluation (``Plant.rhs``'s record, the compiled
rhs's ``out`` vector) are named by :data:`OUTPUT_NAMES`; the recorded channels per
sample of the compiled engine by the ``A_*`` offsets, :data:`FLOW_NAMES` and
:data:`ENERGY_NAMES`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .errors import OutOfRangeError, UnknownNameError

# --- state blocks: (names, unit, atol scale per entry) ---------------------------------------------------------------
STROKE_NAMES = ("x1", "x2", "theta_m")
STROKE_UNITS = ("m", "m", "rad")
STROKE_SCALES = (1e-4, 1e-4, 1e-3)
RATE_NAMES = ("x1_dot", "x2_dot", "theta_m_dot")
RATE_UNITS = ("m/s", "m/s", "rad/s")
RATE_SCALES = (1e-2, 1e-2, 1e-1)
PRESSURE_NAMES = ("supply", "pitch_a", "pitch_b", "swing_a", "swing_b", "motor_a", "motor_b")
"""Pressure node names, in state order from :data:`IX_PS` (:func:`pressure_names` of the wrist's actuators)."""
PRESSURE_UNIT = "ln(Pa)"  # z = ln(p − p_v), p − p_v in [Pa]
PRESSURE_SCALE = 0.1  # 10 % of pressure
SPOOL_NAMES = ("u_pitch", "u_swing", "u_roll")
SPOOL_UNIT = "1"  # normalised
SPOOL_SCALE = 0.1
SPOOL_RATE_NAMES = ("u_pitch_dot", "u_swing_dot", "u_roll_dot")
SPOOL_RATE_UNIT = "1/s"
SPOOL_RATE_SCALE = 100.0
QUADRATURES = (
    "pump_energy",
    "relief_loss",
    "throttling_loss",
    "return_line_loss",
    "leakage_loss",
    "friction_loss",
    "end_stop_loss",
    "compression_energy",
    "external_work",
    "pumped_volume",
    "relief_volume",
    "tank_volume",
    "external_leak_volume",
    "compression_volume",
)
"""Names of the integrated quantities after the core state, in order (energies [J], then volumes [m^3])."""
ENERGY_SCALE = 1.0  # [J]
VOLUME_SCALE = 1e-6  # [m^3]
PUMP_STATE_NAME = "pump_displacement"
"""Name of the load-sensing pump's displacement fraction ε [-] (the state after the quadratures, when present)."""
PUMP_STATE_SCALE = 1e-2  # 1 % of full displacement


# --- state indices of a circuit of n actuators ----------------------------------------------------------------------
class StateOffsets(NamedTuple):
    """Where each block of the state of a circuit of n actuators starts.

    s[0:n], ṡ[n:2n], z_S at 2n, the chambers' z at 2n+1 … 4n (A then B per actuator),
    u at 4n+1 …, u̇ at 5n+1 …, the quadratures from 6n+1.

    Attributes:
        n: Number of actuators.
        rate: First actuator rate ṡ.
        supply: The supply pressure state z_S.
        chamber: First chamber pressure state (actuator i's A at chamber + 2i, B at chamber + 2i + 1).
        spool: First spool position u.
        spool_rate: First spool velocity u̇.
        quadrature: First quadrature (= the length of the core state).
        length: Length of the whole state.
        pump: The load-sensing pump's displacement state (after the quadratures), or -1 without one.
    """

    n: int
    rate: int
    supply: int
    chamber: int
    spool: int
    spool_rate: int
    quadrature: int
    length: int
    pump: int = -1


def state_offsets(n: int, load_sensing: bool = False) -> StateOffsets:
    """The state layout of a circuit of n actuators (n = 3 gives the wrist's ``IX_*`` constants).

    Args:
        n: Number of actuators, >= 1.
        load_sensing: With a load-sensing pump: one more state, its displacement, after the quadratures.
    """
    if n < 1:
        raise OutOfRangeError("number of actuators", n, 1, math.inf)
    core = 6 * n + 1
    end = core + len(QUADRATURES)
    if load_sensing:
        return StateOffsets(n, n, 2 * n, 2 * n + 1, 4 * n + 1, 5 * n + 1, core, end + 1, end)
    return StateOffsets(n, n, 2 * n, 2 * n + 1, 4 * n + 1, 5 * n + 1, core, end)


_WRIST = state_offsets(len(STROKE_NAMES))
IX_PS = _WRIST.supply
"""Index of the supply pressure state."""
IX_P = _WRIST.chamber
"""Index of the first of the six chamber pressure states."""
IX_U = _WRIST.spool
"""Index of the first spool position."""
IX_UD = _WRIST.spool_rate
"""Index of the first spool velocity."""
N_CORE = _WRIST.quadrature
"""Length of the core (non-quadrature) state."""
STATE_NAMES = (*STROKE_NAMES, *RATE_NAMES, *PRESSURE_NAMES, *SPOOL_NAMES)
"""Names of the first 16 state entries (as errors report them)."""
ALL_STATE_NAMES = (*STATE_NAMES, *SPOOL_RATE_NAMES, *QUADRATURES)
"""Names of every state entry, in state order."""
N_STATE = len(ALL_STATE_NAMES)
"""Length of the state vector."""

STATE_UNITS = (
    *STROKE_UNITS,
    *RATE_UNITS,
    *(PRESSURE_UNIT,) * len(PRESSURE_NAMES),
    *(SPOOL_UNIT,) * len(SPOOL_NAMES),
    *(SPOOL_RATE_UNIT,) * len(SPOOL_RATE_NAMES),
    *("m^3" if name.endswith("volume") else "J" for name in QUADRATURES),
)
"""Unit of each state entry."""
STATE_SCALES = np.array(
    [
        *STROKE_SCALES,
        *RATE_SCALES,
        *(PRESSURE_SCALE,) * len(PRESSURE_NAMES),
        *(SPOOL_SCALE,) * len(SPOOL_NAMES),
        *(SPOOL_RATE_SCALE,) * len(SPOOL_RATE_NAMES),
        *(VOLUME_SCALE if name.endswith("volume") else ENERGY_SCALE for name in QUADRATURES),
    ]
)
"""Scale of each state; absolute tolerance = tolerance × scale."""
if not (len(STATE_SCALES) == len(STATE_UNITS) == N_STATE == _WRIST.length):  # pragma: no cover - a bad edit
    raise AssertionError(f"state schema: {len(STATE_SCALES)} scales, {len(STATE_UNITS)} units, {N_STATE} names")


def state_scales(motor: Sequence[bool], load_sensing: bool = False) -> np.ndarray:
    """The absolute-tolerance scale of each state of a circuit whose actuator i is a motor where ``motor[i]``.

    A cylinder's stroke and rate take the wrist's cylinder scales (x1's), a motor's the roll motor's (θm's);
    the pressures, spools and quadratures theirs. The wrist's (cylinder, cylinder, motor) is :data:`STATE_SCALES`.

    Args:
        motor: Per actuator, in circuit order: True for a motor, False for a cylinder.
        load_sensing: Append the load-sensing pump's displacement (:data:`PUMP_STATE_SCALE`).
    """
    kinds = [bool(m) for m in motor]
    n = len(kinds)
    stroke = [STROKE_SCALES[2] if m else STROKE_SCALES[0] for m in kinds]
    rate = [RATE_SCALES[2] if m else RATE_SCALES[0] for m in kinds]
    return np.array(
        [
            *stroke,
            *rate,
            *(PRESSURE_SCALE,) * (2 * n + 1),
            *(SPOOL_SCALE,) * n,
            *(SPOOL_RATE_SCALE,) * n,
            *(VOLUME_SCALE if name.endswith("volume") else ENERGY_SCALE for name in QUADRATURES),
            *((PUMP_STATE_SCALE,) if load_sensing else ()),
        ]
    )


if not np.array_equal(state_scales((False, False, True)), STATE_SCALES):  # pragma: no cover - a bad edit
    raise AssertionError("state_scales of the wrist's actuators is not STATE_SCALES")

# --- limits of the state ---------------------------------------------------------------------------------------------
CAVITATION_BAND = 3.0
"""A node counts as cavitating while p < p_vapour + this × cavitation_width."""
MAX_LOG_PRESSURE = math.log(1e9)
"""A pressure state above ln(1 GPa) means the run diverged."""

# --- algebraic outputs of one rhs evaluation (Plant.rhs's record keys, the compiled rhs's out vector) ---------------
CYLINDER_OUTPUT_FIELDS = (
    "net_flow_{}_a",
    "net_flow_{}_b",
    "{}_hydraulic_force",
    "{}_friction",
    "{}_stop_force",
    "{}_flow_a",
    "{}_flow_b",
)
"""Per-cylinder outputs, formatted with the axis name (pitch, swing)."""
MOTOR_OUTPUT_NAMES = (
    "net_flow_motor_a",
    "net_flow_motor_b",
    "roll_hydraulic_torque",
    "roll_friction",
    "roll_flow_a",
    "roll_flow_b",
)
SUPPLY_OUTPUT_NAMES = (
    "net_flow_supply",
    "supply_flow",
    "relief_flow",
    "valve_supply_flow",
    "tank_flow",
    "stop_spring_energy",
)
"""The circuit-wide outputs after the actuators' blocks, in order."""


OUTPUT_NAMES = (
    *(field.format("pitch") for field in CYLINDER_OUTPUT_FIELDS),
    *(field.format("swing") for field in CYLINDER_OUTPUT_FIELDS),
    *MOTOR_OUTPUT_NAMES,
    *SUPPLY_OUTPUT_NAMES,
    "pitch_force",
    "swing_force",
    "roll_torque",
    "acceleration_0",
    "acceleration_1",
    "acceleration_2",
)
"""The algebraic outputs of the rhs, in order: the keys of ``Plant.rhs``'s record."""
N_CYLINDER_OUTPUTS = len(CYLINDER_OUTPUT_FIELDS)
"""Outputs per cylinder; cylinder i's start at i × this."""
N_MOTOR_OUTPUTS = len(MOTOR_OUTPUT_NAMES)
"""Outputs per motor."""


class OutputOffsets(NamedTuple):
    """Where the algebraic outputs of a circuit start (actuator blocks, supply outputs, forces, accelerations).

    Each actuator has a block: a cylinder's :data:`CYLINDER_OUTPUT_FIELDS`, a motor's
    :data:`MOTOR_OUTPUT_NAMES` fields (the same without the stop force); then the
    :data:`SUPPLY_OUTPUT_NAMES`, then the n actuator forces / torques, then the n accelerations s̈.

    Attributes:
        actuators: Start of each actuator's block.
        supply: Start of the supply outputs.
        force: Start of the forces.
        acceleration: Start of the accelerations.
        length: Number of outputs.
    """

    actuators: tuple[int, ...]
    supply: int
    force: int
    acceleration: int
    length: int


def output_offsets(motor: Sequence[bool]) -> OutputOffsets:
    """The output layout of a circuit whose actuator i is a motor where ``motor[i]`` (else a cylinder).

    Args:
        motor: Per actuator, in circuit order: True for a motor, False for a cylinder.
    """
    starts = []
    o = 0
    for is_motor in motor:
        starts.append(o)
        o += N_MOTOR_OUTPUTS if is_motor else N_CYLINDER_OUTPUTS
    n = len(starts)
    force = o + len(SUPPLY_OUTPUT_NAMES)
    return OutputOffsets(tuple(starts), o, force, force + n, force + 2 * n)


O_MOTOR = OUTPUT_NAMES.index("net_flow_motor_a")
O_NET_SUPPLY = OUTPUT_NAMES.index("net_flow_supply")
O_SUPPLY_FLOW = OUTPUT_NAMES.index("supply_flow")
O_RELIEF_FLOW = OUTPUT_NAMES.index("relief_flow")
O_VALVE_SUPPLY = OUTPUT_NAMES.index("valve_supply_flow")
O_TANK = OUTPUT_NAMES.index("tank_flow")
O_STOP_ENERGY = OUTPUT_NAMES.index("stop_spring_energy")
O_FORCE = OUTPUT_NAMES.index("pitch_force")
O_ACCEL = OUTPUT_NAMES.index("acceleration_0")
N_OUTPUTS = len(OUTPUT_NAMES)
_WRIST_OUTPUTS = output_offsets((False, False, True))
if (_WRIST_OUTPUTS.actuators[2], _WRIST_OUTPUTS.supply, _WRIST_OUTPUTS.force, _WRIST_OUTPUTS.acceleration) != (
    O_MOTOR,
    O_NET_SUPPLY,
    O_FORCE,
    O_ACCEL,
) or _WRIST_OUTPUTS.length != N_OUTPUTS:  # pragma: no cover - a layout edit gone wrong
    raise AssertionError(f"output schema: {_WRIST_OUTPUTS} does not match OUTPUT_NAMES")

# --- recorded algebraic channels per sample (compiled engine) -------------------------------------------------------
WRIST_ACTUATOR_NAMES = ("pitch", "swing", "motor")
"""The wrist's actuators as the pressure and flow channels name them (chambers ``<name>_a``, ``<name>_b``)."""


def pressure_names(actuators: Sequence[str]) -> tuple[str, ...]:
    """The pressure nodes of a circuit, in state order: ``supply``, then ``<name>_a``, ``<name>_b`` per actuator.

    Args:
        actuators: The actuators' names, in circuit order.
    """
    return ("supply", *(f"{name}_{port}" for name in actuators for port in ("a", "b")))


def flow_names(actuators: Sequence[str]) -> tuple[str, ...]:
    """The recorded flow channels [m^3/s]: ``pump``, ``relief``, then the flows into ports A and B per actuator.

    Args:
        actuators: The actuators' names, in circuit order.
    """
    return ("pump", "relief", *pressure_names(actuators)[1:])


if pressure_names(WRIST_ACTUATOR_NAMES) != PRESSURE_NAMES:  # pragma: no cover - a layout edit gone wrong
    raise AssertionError("PRESSURE_NAMES is not pressure_names(WRIST_ACTUATOR_NAMES)")
FLOW_NAMES = flow_names(WRIST_ACTUATOR_NAMES)
"""The wrist's recorded flow channels [m^3/s], in order from :data:`A_FLOW`."""
ENERGY_NAMES = ("kinetic", "potential", "end_stop_springs", "accumulator")
"""The recorded energy channels [J], in order from :data:`A_ENERGY`."""


class AuxOffsets(NamedTuple):
    """Where the recorded algebraic channels of a run of n actuators start (per sample).

    Attributes:
        q: Joint angles (n) [rad].
        qd: Joint rates (n) [rad/s].
        force: Actuator forces / torques (n) [N], [N.m].
        flow: The :func:`flow_names` channels (2 + 2n) [m^3/s].
        energy: The :data:`ENERGY_NAMES` channels [J].
        geometric: The geometric (swept) volume [m^3].
        length: Number of channels.
    """

    q: int
    qd: int
    force: int
    flow: int
    energy: int
    geometric: int
    length: int


def aux_offsets(n: int) -> AuxOffsets:
    """The recorded channels' layout of a run of n actuators (n = 3 gives the wrist's ``A_*`` constants).

    Args:
        n: Number of actuators, >= 1.
    """
    if n < 1:
        raise OutOfRangeError("number of actuators", n, 1, math.inf)
    flow = 3 * n
    energy = flow + 2 + 2 * n
    geometric = energy + len(ENERGY_NAMES)
    return AuxOffsets(0, n, 2 * n, flow, energy, geometric, geometric + 1)


_WRIST_AUX = aux_offsets(len(STROKE_NAMES))
A_Q = _WRIST_AUX.q  # joint angles (3) [rad]
A_QD = _WRIST_AUX.qd  # joint rates (3) [rad/s]
A_FORCE = _WRIST_AUX.force  # actuator forces / torque (3) [N], [N.m]
A_FLOW = _WRIST_AUX.flow
A_ENERGY = _WRIST_AUX.energy
A_GEOMETRIC = _WRIST_AUX.geometric  # geometric (swept) volume [m^3]
N_AUX = _WRIST_AUX.length
"""Number of recorded algebraic channels per sample (the wrist's)."""
if len(FLOW_NAMES) != A_ENERGY - A_FLOW:  # pragma: no cover - a layout edit gone wrong
    raise AssertionError(f"aux schema: {A_ENERGY - A_FLOW} flow channels, {len(FLOW_NAMES)} names")


@dataclass(frozen=True)
class StateEntry:
    """One entry of the state vector, for documentation and error messages.

    Attributes:
        index: Its index in the state vector.
        name: Its name (as in :data:`ALL_STATE_NAMES`).
        unit: Its unit.
        scale: Its absolute-tolerance scale, in its unit.
    """

    index: int
    name: str
    unit: str
    scale: float

    def __str__(self) -> str:
        """``x[index] name [unit]``."""
        return f"x[{self.index}] {self.name} [{self.unit}]"


def state_entry(key: int | str) -> StateEntry:
    """The description of one state entry.

    Args:
        key: Its index (0 ≤ key < N_STATE) or its name.

    Returns:
        Its :class:`StateEntry`.

    Raises:
        OutOfRangeError: For an index outside the state.
        UnknownNameError: For an unknown name.
    """
    if isinstance(key, str):
        if key not in ALL_STATE_NAMES:
            raise UnknownNameError("state entry", key, f"one of {', '.join(ALL_STATE_NAMES)}")
        index = ALL_STATE_NAMES.index(key)
    else:
        index = int(key)
        if not 0 <= index < N_STATE:
            raise OutOfRangeError("state index", index, 0, N_STATE - 1)
    return StateEntry(index, ALL_STATE_NAMES[index], STATE_UNITS[index], float(STATE_SCALES[index]))


def state_entries() -> tuple[StateEntry, ...]:
    """Every state entry's description, in state order."""
    return tuple(state_entry(i) for i in range(N_STATE))

"""The packed rows of the compiled engine: their layouts, its error codes, and the Python side that fills them.

The float and int rows of a mechanism of n actuators (:func:`pack_mechanism`, the wrist's :func:`pack_plant`,
:func:`pack_ints`, :func:`pack_controller`, :func:`sensor_noise`). The fixed-size blocks' constants are frozen into
the compiled code of :mod:`wristdyn.sim.mechanics`, :mod:`wristdyn.sim.rhs`, :mod:`wristdyn.sim.integrators` and
:mod:`wristdyn.sim.loop`, so this file is part of their cache key (:mod:`wristdyn.sim.engine_cache`); the blocks
whose place depends on n (:func:`plant_offsets`, the controller's axis blocks, the records' channels of
:func:`wristdyn.state.aux_offsets`) are computed once in Python and read by the compiled code from the int row's
header (``I_*``) and actuator blocks (``AC_*``). The ``G_DAMPING`` … ``N_PLANT_PARAMETERS`` constants are the
wrist's (n = 3, two linkages).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from ..control.controller import AngleSensors, PIDGains
from ..errors import ModelError, ParameterError, UsageError
from ..hydraulics.cylinder import Cylinder
from ..hydraulics.layout import circuit_length, pack_circuit
from ..hydraulics.system import HydraulicParameters
from ..model.mechanism import Mechanism, wrist_mechanism
from ..state import (
    CAVITATION_BAND,
    CYLINDER_OUTPUT_FIELDS,
    MOTOR_OUTPUT_NAMES,
    aux_offsets,
    output_offsets,
    state_offsets,
)
from .plant import stroke_limits

if TYPE_CHECKING:
    from ..model.wrist import Wrist


# --- layouts of the packed arrays ---------------------------------------------------------
# Plant parameters (float64): a global block of fixed size, the circuit's row (wristdyn.hydraulics.layout, read at
# offset G_CIRCUIT, circuit_length(n) long), then the per-actuator blocks and the linkage blocks, whose offsets depend
# on n (plant_offsets; the compiled code reads them from the int row: I_AXES, AC_LINKAGE).
G_F_TOOL_SIZE = 0  # 0 (none), 3 (force) or 6 (wrench)
G_F_TOOL = 1  # the load at P (6) [N], [N.m]
G_PAYLOAD = 7  # point mass at P [kg] (added through the unit-payload kernel)
G_CAV_THRESHOLD = 8  # p_v + CAVITATION_BAND·width [Pa]
# Time-only loads, linear in t within a control period: value(t) = start + (t − G_LOAD_T0)·slope
# (start at G_F_TOOL and at the disturbance block; the driver packs both per period from samples at its ends).
G_LOAD_T0 = 9  # time of the start values [s]
G_F_TOOL_SLOPE = 10  # d(f_tool)/dt (6) [N/s], [N.m/s]
G_HAS_DISTURBANCE = 16  # 1 with a disturbance
G_HAS_HELD = 17  # 1 with held axes
# A moving base (wristdyn.sim.base_motion): v0, R0ᵀ·g and g·p0 each a cubic in dt = t − G_BASE_T0 within a control
# period (the cubic Hermite between the samples at both ends: c0 + c1·dt + c2·dt² + c3·dt³, the four coefficient
# vectors one after the other); the root's acceleration is dv0/dt of the cubic. The driver packs each period's
# coefficients; G_HAS_BASE 0 on a fixed base (the block is then unread).
G_BASE = 18
G_HAS_BASE = G_BASE  # 1 on a moving base (CompiledPlant then holds the moving-root kernels)
G_BASE_T0 = G_BASE + 1  # time the cubics start at [s]
G_BASE_VELOCITY = G_BASE + 2  # v0 of Σ0 in its axes: c0..c3 (4 × 6) [m/s, rad/s], per s, s^2, s^3
G_BASE_GRAVITY = G_BASE + 26  # R0ᵀ·g: c0..c3 (4 × 3) [m/s^2], per s, s^2, s^3
G_BASE_HEIGHT = G_BASE + 38  # g·p0 (world gravity · Σ0's origin): c0..c3 (4) [m^2/s^2], per s, s^2, s^3
N_BASE_FIELDS = 42
G_CIRCUIT = G_BASE + N_BASE_FIELDS
"""Offset of the circuit's packed row (:func:`wristdyn.hydraulics.layout.pack_circuit`)."""
(
    C_STROKE,
    C_LOW,
    C_HIGH,
    C_D,
    C_C,
    C_L,
    C_ANGLE_MIN,
    C_ANGLE_MAX,
    C_PHI0,
    C_SIGN,
    C_CHI0,
    C_DDCC,
    C_TWO_DC,
) = range(13)
N_CYLINDER_FIELDS = 13
"""Length of one linkage block (a cylinder's triangle, stroke range and cylinder-body angle)."""


class PlantOffsets(NamedTuple):
    """Where the blocks of a packed plant row of n actuators (n_linkages of them cylinders) start.

    After the global block and the circuit's row: the joint damping (n) [N.m.s/rad], the disturbance
    torques d (n) [N.m] (``Plant.mechanics``: F_ext += Sᵀ·d), their slopes dd/dt (n) [N.m/s], the held
    flags (n: 1 for a held axis, ṡ = s̈ = 0, the free block of M_s solved), then one linkage block of
    :data:`N_CYLINDER_FIELDS` per cylinder, in actuator order.

    Attributes:
        n: Number of actuators.
        circuit: The circuit's row.
        damping: The joint damping (the int row's ``I_AXES``: the next three blocks follow at +n each).
        disturbance: The disturbance torques.
        disturbance_slope: Their slopes.
        held: The held flags.
        linkages: The first linkage block.
        length: Length of the row.
    """

    n: int
    circuit: int
    damping: int
    disturbance: int
    disturbance_slope: int
    held: int
    linkages: int
    length: int


def plant_offsets(n: int, n_linkages: int) -> PlantOffsets:
    """The packed plant row's layout for n actuators of which n_linkages are cylinders across linkages.

    Args:
        n: Number of actuators, >= 1.
        n_linkages: Number of them that are cylinders, 0 <= n_linkages <= n.
    """
    if n < 1 or not 0 <= n_linkages <= n:
        raise UsageError("actuators", (n, n_linkages), "n >= 1 actuators, of which 0 to n cylinders")
    damping = G_CIRCUIT + circuit_length(n)
    linkages = damping + 4 * n
    return PlantOffsets(n, G_CIRCUIT, damping, damping + n, damping + 2 * n, damping + 3 * n, linkages,
                        linkages + n_linkages * N_CYLINDER_FIELDS)  # fmt: skip


_WRIST = plant_offsets(3, 2)
G_DAMPING = _WRIST.damping
"""The wrist's joint damping (3) (other mechanisms: :func:`plant_offsets`)."""
G_DISTURBANCE = _WRIST.disturbance
"""The wrist's disturbance torques (3)."""
G_DISTURBANCE_SLOPE = _WRIST.disturbance_slope
"""Their slopes (3)."""
G_HELD = _WRIST.held
"""The wrist's held flags (3)."""
G_CYLINDER = _WRIST.linkages
"""The wrist's two linkage blocks (pitch, swing)."""
N_PLANT_PARAMETERS = _WRIST.length
"""Length of the wrist's packed plant row."""

# Plant integers (int64): the mechanical model's indices and the n-dependent offsets of the other rows. After the
# header, one block of N_ACTUATOR_INTS per actuator (the joint it drives, how, its linkage block, its cylinder body's
# joints, where its flows are in the outputs), then the column of S of each velocity (nv).
(
    I_NQ,
    I_NV,
    I_TOOL_FRAME,
    I_N_ACTUATORS,
    I_AXES,
    I_N_OUTPUTS,
    I_O_FORCE,
    I_O_ACCEL,
    I_QUADRATURE,
    I_AUX_FLOW,
    I_AUX_ENERGY,
    I_N_AUX,
    I_KERNEL_CONSTANTS,
    I_N_KERNEL_CONSTANTS,
) = range(14)
"""Header: nq, nv, the tool frame, n, the plant row's :attr:`PlantOffsets.damping`, the number of outputs and the
first force and acceleration output (:func:`wristdyn.state.output_offsets`), the first quadrature state
(:func:`wristdyn.state.state_offsets`), the recorded flow and energy channels and their number
(:func:`wristdyn.state.aux_offsets`), where the generated kernels' model numbers start in the float row (right after
the plant's own blocks, :attr:`PlantOffsets.length`) and how many there are (:mod:`wristdyn.sim.kernels`: they are
copied once per run into the kernels' ``y`` past the moving-root block)."""
I_ACTUATOR = 14
AC_KIND, AC_Q, AC_V, AC_LINKAGE, AC_BARREL_Q, AC_BARREL_V, AC_ROD_V, AC_O_FLOW = range(8)
"""Actuator block: its kind, the q and v index of its joint, the offset of its linkage block in the float row (−1
for none), its cylinder body's barrel q, barrel v and rod v indices (−1: no cylinder body), and the output index of
its flow into port A (port B's follows)."""
N_ACTUATOR_INTS = 8
KIND_LINKAGE = 0  # a cylinder through a triangle linkage: q = angle(s), q̇ = ratio(s)·ṡ
KIND_CONTINUOUS = 1  # a motor on a continuous joint: s is the angle, y = (cos s, sin s), q̇ = ṡ


def pack_ints(
    sizes: tuple[int, int, int],
    blocks: Sequence[Sequence[int]],
    motors: Sequence[bool],
    columns: np.ndarray,
    n_constants: int,
) -> np.ndarray:
    """The plant's int row (the ``I_*`` header, the actuator blocks, the columns of S).

    Args:
        sizes: (nq, nv, tool frame id) of the mechanical model.
        blocks: Per actuator, (kind, q index, v index, barrel q, barrel v, rod v) (−1: no cylinder body).
        motors: Per actuator, True for a motor (its output block is a motor's).
        columns: The actuator column of S of each velocity (nv,).
        n_constants: Number of the generated kernels' model numbers, appended to the float row.

    Raises:
        ModelError: If an actuator's kind and its hydraulic element disagree (a motor must be
            KIND_CONTINUOUS, a cylinder KIND_LINKAGE).
    """
    n = len(blocks)
    n_linkages = sum(1 for b in blocks if b[0] == KIND_LINKAGE)
    offsets = plant_offsets(n, n_linkages)
    outputs = output_offsets(motors)
    aux = aux_offsets(n)
    header = [
        *sizes, n, offsets.damping, outputs.length, outputs.force, outputs.acceleration, state_offsets(n).quadrature,
        aux.flow, aux.energy, aux.length, offsets.length, n_constants,
    ]  # fmt: skip
    ints: list[int] = []
    linkage = offsets.linkages
    for k, (kind, iq, iv, barrel_q, barrel_v, rod_v) in enumerate(blocks):
        if (kind == KIND_CONTINUOUS) != bool(motors[k]):
            raise ModelError(f"actuator {k} kind", kind, "a motor on a continuous joint or a cylinder across a linkage")
        flow = outputs.actuators[k] + (MOTOR_FLOW_A if motors[k] else CYLINDER_FLOW_A)
        ints += [kind, iq, iv, linkage if kind == KIND_LINKAGE else -1, barrel_q, barrel_v, rod_v, flow]
        if kind == KIND_LINKAGE:
            linkage += N_CYLINDER_FIELDS
    return np.array([*header, *ints, *np.asarray(columns, dtype=np.int64).tolist()], dtype=np.int64)


CYLINDER_FLOW_A = CYLINDER_OUTPUT_FIELDS.index("{}_flow_a")
"""Index of a cylinder's flow into A within its output block (B's follows)."""
MOTOR_FLOW_A = MOTOR_OUTPUT_NAMES.index("roll_flow_a")
"""Index of a motor's flow into A within its output block (B's follows)."""


# Controller and sensor parameters (float64): a global block, then one block of N_AXIS_FIELDS per actuator.
K_FEEDFORWARD = 0  # 1 with the model feedforward
K_FF_PAYLOAD = 1  # payload of the controller's model [kg]
K_FF_PS, K_FF_PT, K_FF_PATM, K_FF_PV = 2, 3, 4, 5  # the controller's circuit pressures [Pa]
K_AXIS = 6
"""Offset of the first axis block (axis i's at K_AXIS + i·N_AXIS_FIELDS)."""
(
    X_KP,
    X_KI,
    X_KD,
    X_OMEGA_D,
    X_LIMIT,
    X_FF_DAMPING,
    X_LOWER,
    X_UPPER,
    X_FF_K,
    X_FF_LAP,
    X_FF_ROUND,
    X_FF_AA,
    X_FF_AB,
    X_FF_AR,
    X_RESOLUTION,
    X_NOISE,
    X_RATE,
) = range(17)
"""Axis block: PID gains (kp, ki, kd, derivative filter ω_d [rad/s], output limit), the feedforward model's joint
damping and joint limits [rad], its valve and actuator (conductance, lap, rounding, A_A, A_B, A_R), and the sensor
channel (resolution [rad], noise std [rad], rate [Hz], inf: no hold)."""
N_AXIS_FIELDS = 17


def controller_length(n: int) -> int:
    """Length of a packed controller/sensor row of n axes."""
    return K_AXIS + n * N_AXIS_FIELDS


N_CONTROL_PARAMETERS = controller_length(3)
"""Length of the wrist's packed controller/sensor parameter row."""


# Run settings (int64 and float64) and status.
R_N_BASE, R_PER_CONTROL, R_PER_SAMPLE, R_INTEGRATOR, R_N_SUB, R_OPEN_LOOP = range(6)
N_RUN_INTS = 6
INTEGRATOR_DOPRI5, INTEGRATOR_RK4, INTEGRATOR_ROSENBROCK, INTEGRATOR_SWITCHING = 0, 1, 2, 3
"""The values of irun[R_INTEGRATOR]: DOPRI5, fixed-step RK4, ROS34PW2 and the two switched on stiffness
(:mod:`wristdyn.sim.rosenbrock`)."""
INTEGRATOR_CODES = {
    "dopri5": INTEGRATOR_DOPRI5,
    "rk4": INTEGRATOR_RK4,
    "rosenbrock": INTEGRATOR_ROSENBROCK,
    "auto": INTEGRATOR_SWITCHING,
}
RF_BASE, RF_TOLERANCE, RF_H0, RF_H_MAX = range(4)
N_RUN_FLOATS = 4
ST_CODE, ST_STEPS, ST_REJECTED, ST_RHS, ST_RECORDS, ST_NOISE, ST_JACOBIANS, ST_LU, ST_CAVITATION = range(9)
"""Status ints (ST_JACOBIANS, ST_LU: the linearly implicit integrator's Jacobians and LU factorisations); the
cavitation events per pressure node (2n + 1) from ST_CAVITATION."""
FS_TIME, FS_STEP, FS_INFO, FS_P_MIN = 0, 1, 2, 5
"""Status floats: time and step at the end, three numbers on a failure, the lowest pressure per node (2n + 1)."""


def n_status(n: int) -> int:
    """Length of a run's status ints for n actuators (ST_CAVITATION + 2n + 1 nodes)."""
    return ST_CAVITATION + state_offsets(n).spool - state_offsets(n).supply


def n_fstatus(n: int) -> int:
    """Length of a run's status floats for n actuators (FS_P_MIN + 2n + 1 nodes)."""
    return FS_P_MIN + state_offsets(n).spool - state_offsets(n).supply


N_STATUS = n_status(3)
"""The wrist's status ints."""
N_FSTATUS = n_fstatus(3)
"""The wrist's status floats."""

OK = 0
ERR_NON_FINITE = 1
ERR_PRESSURE = 2
ERR_STEP_UNDERFLOW = 5
ERR_COMMAND = 6
ERR_NOISE_EXHAUSTED = 7
ERR_EQ_FAILED = 13
ERR_STROKE = 100  # + actuator: its stroke left the extended range
ERR_STROKE_PITCH = ERR_STROKE + 0
ERR_STROKE_SWING = ERR_STROKE + 1
ERR_EQ_INFEASIBLE = 200  # + actuator
ERROR_MESSAGES = {
    ERR_NON_FINITE: "the state became non-finite",
    ERR_PRESSURE: "a pressure exceeded 1 GPa",
    ERR_STROKE_PITCH: "pitch stroke left its range past its end stop",
    ERR_STROKE_SWING: "swing stroke left its range past its end stop",
    ERR_STEP_UNDERFLOW: "the adaptive step fell below 1e-12 s (the model is too stiff here)",
    ERR_COMMAND: "the controller returned an invalid command",
    ERR_NOISE_EXHAUSTED: "the pre-drawn sensor noise ran out",
    ERR_EQ_INFEASIBLE + 0: "the supply cannot hold the static load on pitch",
    ERR_EQ_INFEASIBLE + 1: "the supply cannot hold the static load on swing",
    ERR_EQ_INFEASIBLE + 2: "the supply cannot hold the static load on roll",
    ERR_EQ_FAILED: "no static equilibrium found at s0",
}
"""The wrist's error code → message (the Python engine's wording; :func:`run_compiled` adds the numbers)."""


def error_message(code: int, names: Sequence[str], joints: Sequence[str]) -> str:
    """The message of an error code (a stroke code names the actuator, a load code the joint).

    Args:
        code: An error code of the compiled engine.
        names: The actuators' names, in circuit order.
        joints: The joints they drive, in the same order.
    """
    n = len(names)
    if ERR_STROKE <= code < ERR_STROKE + n:
        return f"{names[code - ERR_STROKE]} stroke left its range past its end stop"
    if ERR_EQ_INFEASIBLE <= code < ERR_EQ_INFEASIBLE + n:
        return f"the supply cannot hold the static load on {joints[code - ERR_EQ_INFEASIBLE]}"
    return ERROR_MESSAGES.get(code, f"compiled engine error {code}")


def _load_vector(value: Any, name: str = "f_tool", sizes: tuple[int, ...] = (3, 6)) -> np.ndarray | None:
    """A constant load as a float vector of one of the sizes, or None (ParameterError for a callable or a bad shape)."""
    if value is None:
        return None
    shapes = " or ".join(f"({n},)" for n in sizes)
    if callable(value):
        raise UsageError(
            name, "a callable", f"a constant {shapes} vector in the packed row; the driver samples a callable"
        )
    arr = np.asarray(value, dtype=float)
    if arr.shape not in {(n,) for n in sizes} or not np.all(np.isfinite(arr)):
        raise ParameterError(name, arr.tolist(), f"finite, shape {shapes}")
    return arr


def pack_plant(
    wrist: Wrist,
    hydraulics: HydraulicParameters,
    f_tool: Any = None,
    payload: float = 0.0,
    disturbance: Any = None,
    held_axes: Sequence[int] = (),
) -> np.ndarray:
    """Every constant of ``Plant(wrist.with_payload(payload), hydraulics, f_tool, disturbance)`` as one float64 row.

    :func:`pack_mechanism` of :func:`~wristdyn.model.mechanism.wrist_mechanism` (wrist, hydraulics).

    Args:
        wrist: The wrist without payload (its linkages, cylinder bodies and joint damping).
        hydraulics: The circuit.
        f_tool: Constant force (3,) [N] or wrench (6,) [N, N.m] at P in Σ0 axes, or None.
        payload: Point mass at the tool point P [kg], >= 0.
        disturbance: Constant joint torques d (3,) [N.m], or None.
        held_axes: Axes held fixed (``Plant.held_axes``).

    Returns:
        The packed row (N_PLANT_PARAMETERS,).

    Raises:
        ParameterError: If f_tool is not a constant (3,) or (6,) vector, disturbance not a
            constant (3,) vector, or the payload is negative.
    """
    return pack_mechanism(wrist_mechanism(wrist, hydraulics), f_tool, payload, disturbance, held_axes)


def pack_mechanism(
    mechanism: Mechanism,
    f_tool: Any = None,
    payload: float = 0.0,
    disturbance: Any = None,
    held_axes: Sequence[int] = (),
) -> np.ndarray:
    """Every constant of a mechanism's plant (its mechanics and circuit, loads, payload) as one float64 row.

    The layout is given by the ``G_*`` offsets of this module (the global block), the circuit's row of
    :func:`wristdyn.hydraulics.layout.pack_circuit` from :data:`G_CIRCUIT`, then the per-actuator and
    linkage blocks of :func:`plant_offsets` (n, number of cylinders).

    Args:
        mechanism: The mechanism without payload.
        f_tool: Constant force (3,) [N] or wrench (6,) [N, N.m] at the tool frame, world axes, or None.
        payload: Point mass at the tool frame [kg], >= 0.
        disturbance: Constant joint torques d (n,) [N.m], or None. (The driver makes f_tool
            and d linear in t per control period by writing their start values and slopes,
            the ``G_LOAD_T0``, ``G_F_TOOL_SLOPE`` and disturbance-slope fields.)
        held_axes: Actuators held fixed (``Plant.held_axes``).

    Returns:
        The packed row (``plant_offsets(n, n_linkages).length``,).

    Raises:
        ParameterError: If f_tool is not a constant (3,) or (6,) vector, disturbance not a
            constant (n,) vector, the payload is negative or a held axis does not exist.
    """
    n = mechanism.n
    if not (math.isfinite(payload) and payload >= 0.0):
        raise ParameterError("payload", payload, "finite and >= 0 [kg]")
    load = _load_vector(f_tool)
    torques = _load_vector(disturbance, "disturbance", (n,))
    fl = mechanism.fluid
    off = plant_offsets(n, len(mechanism.linkages))
    p = np.zeros(off.length)
    p[off.damping : off.damping + n] = mechanism.joint_damping
    if load is not None:
        p[G_F_TOOL_SIZE] = float(load.size)
        p[G_F_TOOL : G_F_TOOL + load.size] = load
    if torques is not None:
        p[G_HAS_DISTURBANCE] = 1.0
        p[off.disturbance : off.disturbance + n] = torques
    for axis in held_axes:
        if not 0 <= int(axis) < n:
            raise ParameterError("held_axes", list(held_axes), f"actuator indices in [0, {n - 1}]")
        p[G_HAS_HELD] = 1.0
        p[off.held + int(axis)] = 1.0
    p[G_PAYLOAD] = payload
    p[G_CAV_THRESHOLD] = fl.vapour_pressure + CAVITATION_BAND * fl.cavitation_width
    o = off.linkages
    for actuator in mechanism.actuators:
        lk, body = actuator.linkage, actuator.body  # the cylinder body's sign and angle offset, if any
        if lk is None:
            continue
        element = actuator.drive.element
        assert isinstance(element, Cylinder)  # Mechanism checks it
        lo, hi = stroke_limits(lk, element)
        values = (
            lk.stroke_max,
            lo,
            hi,
            lk.d,
            lk.c,
            lk.l,
            lk.angle_min,
            lk.angle_max,
            lk.phi0,
            body.sign if body is not None else 0.0,
            float(body.linkage.base_angle_derivatives(0.0)[0]) if body is not None else 0.0,
            lk.d**2 + lk.c**2,
            2.0 * lk.d * lk.c,
        )
        p[o : o + N_CYLINDER_FIELDS] = values
        o += N_CYLINDER_FIELDS
    p[G_CIRCUIT : off.damping] = pack_circuit(fl, mechanism.supply, mechanism.drives)
    return p


def pack_controller(
    gains: Sequence[PIDGains],
    *,
    feedforward: bool = False,
    hydraulics: HydraulicParameters | None = None,
    wrist: Wrist | None = None,
    payload: float = 0.0,
    sensors: AngleSensors | None = None,
) -> np.ndarray:
    """PID gains, feedforward model and sensor channels as one float64 row (``K_*``, ``X_*`` offsets).

    Args:
        gains: One PIDGains per axis (n): the row has n axis blocks.
        feedforward: Add the model feedforward (the wrist's: n = 3).
        hydraulics: The circuit the feedforward inverts (required with feedforward).
        wrist: The controller's wrist without payload (limits, damping; required with feedforward).
        payload: Payload of the controller's model [kg].
        sensors: The sensors, one channel per axis (None: ideal, no noise, no hold).

    Returns:
        The packed row (controller_length(n),).

    Raises:
        UsageError: With feedforward but no wrist or hydraulics, or sensors of another number of channels.
    """
    n = len(gains)
    k = np.zeros(controller_length(n))
    axes = [K_AXIS + i * N_AXIS_FIELDS for i in range(n)]
    for o, g in zip(axes, gains, strict=True):
        k[o + X_KP] = g.kp
        k[o + X_KI] = g.ki
        k[o + X_KD] = g.kd
        k[o + X_OMEGA_D] = 2.0 * math.pi * g.derivative_filter
        k[o + X_LIMIT] = g.output_limit
    if feedforward:
        if hydraulics is None or wrist is None or n != 3:
            raise UsageError("feedforward", "wrist or hydraulics missing", "a Wrist and HydraulicParameters")
        k[K_FEEDFORWARD] = 1.0
        k[K_FF_PAYLOAD] = payload
        k[K_FF_PS : K_FF_PV + 1] = hydraulics.feedforward_pressures()  # p_S, p_T, p_atm, p_v
        for i, o in enumerate(axes):
            k[o + X_FF_DAMPING] = wrist.joint_damping[i]
            k[o + X_LOWER] = wrist.lower_limits[i]
            k[o + X_UPPER] = wrist.upper_limits[i]
            a = hydraulics.feedforward_actuator(i)
            k[o + X_FF_K : o + X_FF_AR + 1] = (a.conductance, a.lap, a.rounding, a.area_a, a.area_b, a.rod_area)
    channels = sensors.params if sensors is not None else None
    if channels is not None and len(channels) != n:
        raise UsageError("sensors", f"{len(channels)} channels", f"{n} channels, one per axis")
    for i, o in enumerate(axes):
        if channels is None:
            k[o + X_RESOLUTION], k[o + X_NOISE], k[o + X_RATE] = 0.0, 0.0, math.inf
        else:
            c = channels[i]
            k[o + X_RESOLUTION], k[o + X_NOISE], k[o + X_RATE] = c.resolution, c.noise_std, c.sample_rate
    return k


def sensor_noise(sensors: AngleSensors | None, n_measurements: int) -> np.ndarray:
    """The standard normal draws an AngleSensors (after reset) can use in n measurements, in its order.

    AngleSensors draws one ``standard_normal()`` per noisy channel per sample from
    ``numpy.random.default_rng(seed)``; ``standard_normal(n)`` from the same seed is
    the same sequence, so the compiled sensors consume this array in order.

    Args:
        sensors: The sensors (None: no noise).
        n_measurements: Number of measure() calls.

    Returns:
        (n,) draws, n = n_measurements × the number of channels with noise.
    """
    if sensors is None:
        return np.zeros(0)
    noisy = sum(1 for c in sensors.params if c.noise_std > 0.0)
    return np.random.default_rng(sensors.seed).standard_normal(n_measurements * noisy)

"""The packed rows of the compiled engine: their layouts, its error codes, and the Python side that fills them.

The float and int rows (:func:`pack_plant`, :func:`pack_controller`, :func:`sensor_noise`). The layout constants
are frozen into the compiled code of :mod:`wristdyn.sim.mechanics`, :mod:`wristdyn.sim.rhs`,
:mod:`wristdyn.sim.integrators` and :mod:`wristdyn.sim.loop`, so this file is part of their cache key
(:mod:`wristdyn.sim.engine_cache`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ..control.controller import AngleSensors, PIDGains
from ..errors import ParameterError, UsageError
from ..hydraulics.layout import circuit_length, pack_wrist_circuit
from ..hydraulics.system import HydraulicParameters
from ..state import (
    CAVITATION_BAND,
)
from .plant import stroke_limits

if TYPE_CHECKING:
    from ..model.wrist import Wrist


# --- layouts of the packed arrays ---------------------------------------------------------
# Plant parameters (float64): the mechanics' global block, the two linkage blocks, then the circuit's row
# (wristdyn.hydraulics.layout, read at offset G_CIRCUIT).
G_DAMPING = 0  # joint damping (3) [N.m.s/rad]
G_F_TOOL_SIZE = 3  # 0 (none), 3 (force) or 6 (wrench)
G_F_TOOL = 4  # the load at P (6) [N], [N.m]
G_PAYLOAD = 10  # point mass at P [kg] (added through the unit-payload kernel)
G_CAV_THRESHOLD = 11  # p_v + CAVITATION_BAND·width [Pa]
G_CYLINDER = 12  # two cylinder linkage blocks of N_CYLINDER_FIELDS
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
# Time-only loads, linear in t within a control period: value(t) = start + (t − G_LOAD_T0)·slope
# (start at G_F_TOOL and G_DISTURBANCE; the driver packs both per period from samples at its ends).
G_LOADS = G_CYLINDER + 2 * N_CYLINDER_FIELDS
G_LOAD_T0 = G_LOADS  # time of the start values [s]
G_F_TOOL_SLOPE = G_LOADS + 1  # d(f_tool)/dt (6) [N/s], [N.m/s]
G_HAS_DISTURBANCE = G_LOADS + 7  # 1 with a disturbance
G_DISTURBANCE = G_LOADS + 8  # joint torques d (3) [N.m] (Plant.mechanics: F_ext += S[:3]ᵀ·d)
G_DISTURBANCE_SLOPE = G_LOADS + 11  # dd/dt (3) [N.m/s]
G_HAS_HELD = G_LOADS + 14  # 1 with held axes
G_HELD = G_LOADS + 15  # 1 for each held axis (3): ṡ = s̈ = 0, the free block of M_s solved
# A moving base (wristdyn.sim.base_motion): its motion linear in t within a control period from G_BASE_T0, the
# driver packs each period's start values and slopes; G_HAS_BASE 0 on a fixed base (the block is then unread).
G_BASE = G_LOADS + 18
G_HAS_BASE = G_BASE  # 1 on a moving base (CompiledPlant then holds the moving-root kernels)
G_BASE_T0 = G_BASE + 1  # time of the start values [s]
G_BASE_VELOCITY = G_BASE + 2  # v0 (6) of Σ0 in its axes [m/s, rad/s], then its slope (6)
G_BASE_ACCELERATION = G_BASE + 14  # a0 − (R0ᵀ·g, 0) (6) [m/s^2, rad/s^2], then its slope (6)
G_BASE_GRAVITY = G_BASE + 26  # R0ᵀ·g (3) [m/s^2], then its slope (3)
G_BASE_HEIGHT = G_BASE + 32  # g·p0 [m^2/s^2] (world gravity · Σ0's origin), then its slope
N_BASE_FIELDS = 34
G_CIRCUIT = G_BASE + N_BASE_FIELDS
"""Offset of the circuit's packed row (:func:`wristdyn.hydraulics.layout.pack_wrist_circuit`)."""
N_PLANT_PARAMETERS = G_CIRCUIT + circuit_length(3)
"""Length of a packed plant row."""

# Plant integers (int64): the mechanical model's indices. After the header, one block of N_ACTUATOR_INTS per
# actuator (the joint it drives, how, and its cylinder body's joints), then the column of S of each velocity (nv).
I_NQ, I_NV, I_TOOL_FRAME, I_N_ACTUATORS, I_ACTUATOR = 0, 1, 2, 3, 4
AC_KIND, AC_Q, AC_V, AC_LINKAGE, AC_BARREL_Q, AC_BARREL_V, AC_ROD_V = range(7)
"""Actuator block: its kind, the q and v index of its joint, its linkage block (the cylinder block in the float
row, −1 for none), and its cylinder body's barrel q, barrel v and rod v indices (−1: no cylinder body)."""
N_ACTUATOR_INTS = 7
KIND_LINKAGE = 0  # a cylinder through a triangle linkage: q = angle(s), q̇ = ratio(s)·ṡ
KIND_CONTINUOUS = 1  # a motor on a continuous joint: s is the angle, y = (cos s, sin s), q̇ = ṡ


# Controller and sensor parameters (float64).
K_KP, K_KI, K_KD, K_OMEGA_D, K_LIMIT = 0, 3, 6, 9, 12
K_FEEDFORWARD = 15  # 1 with the model feedforward
K_FF_PAYLOAD = 16  # payload of the controller's model [kg]
K_FF_DAMPING = 17  # its joint damping (3)
K_LOWER, K_UPPER = 20, 23  # joint limits (3 each) [rad]
K_FF_PS, K_FF_PT, K_FF_PATM, K_FF_PV = 26, 27, 28, 29  # the controller's circuit pressures [Pa]
K_FF_AXIS = 30  # three blocks of N_FF_FIELDS
F_K, F_LAP, F_ROUND, F_AA, F_AB, F_AR = range(6)
N_FF_FIELDS = 6
K_RESOLUTION = K_FF_AXIS + 3 * N_FF_FIELDS  # sensor resolution (3) [rad]
K_NOISE = K_RESOLUTION + 3  # sensor noise std (3) [rad]
K_RATE = K_NOISE + 3  # sensor rate (3) [Hz], inf: no hold
N_CONTROL_PARAMETERS = K_RATE + 3
"""Length of a packed controller/sensor parameter row."""


# Run settings (int64 and float64) and status.
R_N_BASE, R_PER_CONTROL, R_PER_SAMPLE, R_INTEGRATOR, R_N_SUB, R_OPEN_LOOP = range(6)
N_RUN_INTS = 6
RF_BASE, RF_TOLERANCE, RF_H0, RF_H_MAX = range(4)
N_RUN_FLOATS = 4
ST_CODE, ST_STEPS, ST_REJECTED, ST_RHS, ST_RECORDS, ST_NOISE, ST_CAVITATION = 0, 1, 2, 3, 4, 5, 6
N_STATUS = ST_CAVITATION + 7
FS_TIME, FS_STEP, FS_P_MIN, FS_INFO = 0, 1, 2, 9
N_FSTATUS = FS_INFO + 3

OK = 0
ERR_NON_FINITE = 1
ERR_PRESSURE = 2
ERR_STROKE_PITCH = 3
ERR_STROKE_SWING = 4
ERR_STEP_UNDERFLOW = 5
ERR_COMMAND = 6
ERR_NOISE_EXHAUSTED = 7
ERR_EQ_INFEASIBLE = 10  # + axis
ERR_EQ_FAILED = 13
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
"""Error code → message (the Python engine's wording; :func:`run_compiled` adds the numbers)."""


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

    The layout is given by the ``G_*`` and ``C_*`` offsets of this module (the mechanics) and, from
    :data:`G_CIRCUIT`, the circuit's row of :func:`wristdyn.hydraulics.layout.pack_wrist_circuit` (the one
    ``Plant.circuit`` holds); :data:`N_PLANT_PARAMETERS` values.

    Args:
        wrist: The wrist without payload (its linkages, cylinder bodies and joint damping).
        hydraulics: The circuit.
        f_tool: Constant force (3,) [N] or wrench (6,) [N, N.m] at P in Σ0 axes, or None.
        payload: Point mass at the tool point P [kg], >= 0.
        disturbance: Constant joint torques d (3,) [N.m], or None. (The driver makes f_tool
            and d linear in t per control period by writing their start values and slopes,
            the ``G_LOAD_T0``, ``G_F_TOOL_SLOPE`` and ``G_DISTURBANCE_SLOPE`` fields.)
        held_axes: Axes held fixed (``Plant.held_axes``).

    Returns:
        The packed row (N_PLANT_PARAMETERS,).

    Raises:
        ParameterError: If f_tool is not a constant (3,) or (6,) vector, disturbance not a
            constant (3,) vector, or the payload is negative.
    """
    if not (math.isfinite(payload) and payload >= 0.0):
        raise ParameterError("payload", payload, "finite and >= 0 [kg]")
    load = _load_vector(f_tool)
    torques = _load_vector(disturbance, "disturbance", (3,))
    fl = hydraulics.fluid
    p = np.zeros(N_PLANT_PARAMETERS)
    p[G_DAMPING : G_DAMPING + 3] = wrist.joint_damping
    if load is not None:
        p[G_F_TOOL_SIZE] = float(load.size)
        p[G_F_TOOL : G_F_TOOL + load.size] = load
    if torques is not None:
        p[G_HAS_DISTURBANCE] = 1.0
        p[G_DISTURBANCE : G_DISTURBANCE + 3] = torques
    for axis in held_axes:
        p[G_HAS_HELD] = 1.0
        p[G_HELD + int(axis)] = 1.0
    p[G_PAYLOAD] = payload
    p[G_CAV_THRESHOLD] = fl.vapour_pressure + CAVITATION_BAND * fl.cavitation_width
    cb = wrist.cylinder_bodies
    bodies = cb.joints if cb is not None else (None, None)  # the cylinder body's sign and angle offset, if any
    linkages = (wrist.linkage.pitch, wrist.linkage.swing)
    for i, (lk, cyl, joint) in enumerate(zip(linkages, hydraulics.cylinders, bodies, strict=True)):
        o = G_CYLINDER + i * N_CYLINDER_FIELDS
        lo, hi = stroke_limits(lk, cyl)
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
            joint.sign if joint is not None else 0.0,
            float(joint.linkage.base_angle_derivatives(0.0)[0]) if joint is not None else 0.0,
            lk.d**2 + lk.c**2,
            2.0 * lk.d * lk.c,
        )
        p[o : o + N_CYLINDER_FIELDS] = values
    p[G_CIRCUIT:] = pack_wrist_circuit(hydraulics, [lk.stroke_max for lk in linkages])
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
    """PID gains, feedforward model and sensor channels as one float64 row (``K_*`` offsets).

    Args:
        gains: (pitch, swing, roll) gains.
        feedforward: Add the model feedforward.
        hydraulics: The circuit the feedforward inverts (required with feedforward).
        wrist: The controller's wrist without payload (limits, damping; required with feedforward).
        payload: Payload of the controller's model [kg].
        sensors: The sensors (None: ideal, no noise, no hold).

    Returns:
        The packed row (N_CONTROL_PARAMETERS,).
    """
    k = np.zeros(N_CONTROL_PARAMETERS)
    for i, g in enumerate(gains):
        k[K_KP + i] = g.kp
        k[K_KI + i] = g.ki
        k[K_KD + i] = g.kd
        k[K_OMEGA_D + i] = 2.0 * math.pi * g.derivative_filter
        k[K_LIMIT + i] = g.output_limit
    if feedforward:
        if hydraulics is None or wrist is None:
            raise UsageError("feedforward", "wrist or hydraulics missing", "a Wrist and HydraulicParameters")
        k[K_FEEDFORWARD] = 1.0
        k[K_FF_PAYLOAD] = payload
        k[K_FF_DAMPING : K_FF_DAMPING + 3] = wrist.joint_damping
        k[K_LOWER : K_LOWER + 3] = wrist.lower_limits
        k[K_UPPER : K_UPPER + 3] = wrist.upper_limits
        k[K_FF_PS] = hydraulics.supply.compensator_pressure
        k[K_FF_PT] = hydraulics.supply.tank_pressure
        k[K_FF_PATM] = hydraulics.fluid.atmospheric_pressure
        k[K_FF_PV] = hydraulics.fluid.vapour_pressure
        for i in range(len(hydraulics.valves)):
            o = K_FF_AXIS + i * N_FF_FIELDS
            a = hydraulics.feedforward_actuator(i)
            k[o : o + N_FF_FIELDS] = (a.conductance, a.lap, a.rounding, a.area_a, a.area_b, a.rod_area)
    channels = sensors.params if sensors is not None else None
    for i in range(3):
        if channels is None:
            k[K_RESOLUTION + i], k[K_NOISE + i], k[K_RATE + i] = 0.0, 0.0, math.inf
        else:
            c = channels[i]
            k[K_RESOLUTION + i], k[K_NOISE + i], k[K_RATE + i] = c.resolution, c.noise_std, c.sample_rate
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

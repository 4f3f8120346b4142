"""Compiled closed-loop simulation engine (numba, nopython): the same model as the Python one, fast.

:class:`wristdyn.sim.plant.Plant` and :func:`wristdyn.sim.simulation.simulate` stay the
reference. This module packs every constant of a Plant into flat float64/int64
arrays (:class:`CompiledPlant`, :func:`pack_plant`, :func:`pack_controller`) and
runs the whole loop — sensors, PID with feedforward, Dormand–Prince 5(4) (or RK4)
per control period, records — in one ``@njit`` call, with the same formulas in the
same order:

* :func:`_rhs` is ``Plant.rhs``: both call the same circuit function
  (:func:`wristdyn.hydraulics.circuit.circuit`: valves, flows, chamber rates, forces
  and the loss integrands, on the packed row of :mod:`wristdyn.hydraulics.layout`) and
  add only the mechanics; the equilibrium is the one solver of
  :mod:`wristdyn.hydraulics.equilibrium`, fed the kernels' required forces.
* The rigid-body terms come from :func:`wristdyn.model.codegen.generate_actuator_dynamics`:
  kernels generated from the wrist's augmented Pinocchio model (cylinder bodies
  included) and checked against Pinocchio in ``tests/test_fast.py``. A payload is
  a point mass at the tool point P, and M_s, b_s and the potential energy are
  linear in its mass, so the payload is *data*, not code: one kernel for the
  unloaded wrist plus one for a 1 kg point mass at P give ``M_s = M_s0 + m·M_s1``
  and ``b_s = b_s0 + m·b_s1`` for every payload. Generating a kernel per payload
  would compile for seconds each time; this way a payload sweep, or simulate() with
  a new payload, compiles nothing.
* The integrator is ``simulation._dopri_interval`` (same tableau, error norm, step
  control, restart each control period, FSAL within it), with two exact savings:
  the rhs depends on the command only through the spool equations
  (:func:`~wristdyn.hydraulics.circuit.spool_rates`), so the restart stage is the previous interval's last stage
  with those entries recomputed, and the outputs a record needs (forces, flows, M_s
  for the kinetic energy) are those of that stage: the same numbers as fresh
  evaluations, seven rhs calls per control period become six, records cost none.
* Sensors and PID reproduce :class:`~wristdyn.control.controller.AngleSensors` and
  :class:`~wristdyn.control.controller.PIDController` exactly; the sensors' Gaussian draws are
  made beforehand by the same ``numpy.random.default_rng(seed)`` in the same order
  (:func:`sensor_noise`), so the noise sequence is bit-identical.
* Failures come back as an error code and the state; Python raises the same
  :class:`~wristdyn.errors.SimulationError` as the Python engine.

Performance notes: inner functions that allocate nothing are compiled without
numba's reference counting (``_flat``): otherwise every call increfs and decrefs
each array it touches, which cost more than the arithmetic of the small functions
here. The ``run`` entry point is ``_run_core`` itself, and the batch calls ``run``
and ``equilibrium`` through typed function pointers: numba re-optimises linked
callee code in every caller, so each layer would add compile time.

Entry points: :class:`CompiledPlant`, :func:`unsupported_reason` (None if the
compiled engine can run a configuration), :func:`compiled_equilibrium`,
:func:`run_compiled` (one run, a dict of the :class:`~wristdyn.sim.result.SimResult`
fields), :func:`run_batch` (N wrists of different parameters: rows shared among
threads, one compiled kernel), :func:`measure_sequence` and
:func:`controller_sequence` (the ported sensors and controller, for tests) and
:func:`benchmark`. :mod:`wristdyn.sim.driver` runs a Python controller on the same
per-period code (:func:`_advance`, which ``_run_core`` loops over) through the
``driver_*`` entries: one compiled call per control sample. Every ``@njit``
function is cached on disk (``cache=True``); the entry points (:func:`entry`,
:func:`warmup`) are compiled on first use, with explicit signatures that take the
generated kernels as typed function arguments, so they compile once for every model.

numba keys a function's disk cache on its own file only, but the machine code here
also holds what it calls and reads from other modules (:mod:`wristdyn.linkage.compiled_linkage`'s
linkage law, :mod:`wristdyn.model.compiled_dynamics`'s kinematics, the state layout of
:mod:`wristdyn.sim.plant`). So this module's cache lives in a directory named after
:func:`cache_key`, a hash of those sources and values (:func:`cache_directory`): a
change to any of them compiles afresh instead of loading stale code.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import math
import os
import time
import warnings
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numba
import numpy as np
import pinocchio as pin
from numba import njit, types
from numba.core.errors import NumbaExperimentalFeatureWarning
from numba.typed import List as TypedList

from .. import state as _state_module
from .._cache import cached_njit, numba_cache_directory, numba_cache_in, python_function
from ..control.controller import DEFAULT_GAINS, AngleSensors, PIDController, PIDGains
from ..design.geometry import JOINT_NAMES
from ..errors import InputShapeError, ModelError, ParameterError, SimulationError, UsageError, WristdynError
from ..hydraulics import circuit as _circuit_module
from ..hydraulics import equilibrium as _equilibrium_module
from ..hydraulics import laws
from ..hydraulics import layout as _layout_module
from ..hydraulics.circuit import circuit, spool_rates, stored_volume
from ..hydraulics.equilibrium import EQ_FAILED, EQ_INFEASIBLE, EQ_OK, solve_equilibrium
from ..hydraulics.layout import L_P_V, circuit_length, pack_wrist_circuit
from ..hydraulics.system import HydraulicParameters
from ..linkage import compiled_linkage as _kernels_module
from ..linkage.compiled_linkage import linkage_unchecked
from ..linkage.triangle import TriangleLinkage
from ..model import compiled_dynamics as fast
from ..model.codegen import GENERATED_DYNAMICS_TYPE, GENERATED_FRAME_JACOBIAN_TYPE, generate_actuator_dynamics
from ..state import (
    A_ENERGY,
    A_FLOW,
    A_FORCE,
    A_GEOMETRIC,
    A_Q,
    A_QD,
    CAVITATION_BAND,
    ENERGY_NAMES,
    FLOW_NAMES,
    IX_PS,
    IX_U,
    IX_UD,
    MAX_LOG_PRESSURE,
    N_AUX,
    N_CORE,
    N_CYLINDER_OUTPUTS,
    N_OUTPUTS,
    N_STATE,
    O_ACCEL,
    O_FORCE,
    O_MOTOR,
    O_RELIEF_FLOW,
    O_STOP_ENERGY,
    O_SUPPLY_FLOW,
    OUTPUT_NAMES,
    PRESSURE_NAMES,
    QUADRATURES,
    STATE_NAMES,
    STATE_SCALES,
)
from . import plant
from .plant import PENETRATION_MARGIN
from .simulation import Timing, timing

if TYPE_CHECKING:
    from ..model.wrist import Wrist
    from .plant import Plant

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
G_CIRCUIT = G_LOADS + 18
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


DOPRI_C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0])
DOPRI_A = np.array(
    [
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [1 / 5, 0.0, 0.0, 0.0, 0.0, 0.0],
        [3 / 40, 9 / 40, 0.0, 0.0, 0.0, 0.0],
        [44 / 45, -56 / 15, 32 / 9, 0.0, 0.0, 0.0],
        [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0.0, 0.0],
        [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656, 0.0],
        [35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84],
    ]
)
DOPRI_E = np.array([71 / 57600, 0.0, -71 / 16695, 71 / 1920, -17253 / 339200, 22 / 525, -1 / 40])
"""Dormand–Prince 5(4) tableau, the same numbers as :mod:`wristdyn.sim.simulation`'s."""

CACHE_DEPENDENCIES: tuple[Path, ...] = (
    Path(_kernels_module.__file__),
    Path(fast.__file__),
    Path(laws.__file__),
    Path(_layout_module.__file__),
    Path(_circuit_module.__file__),
    Path(_equilibrium_module.__file__),
    Path(_state_module.__file__),
)
"""Sources whose compiled functions or frozen constants this module's compiled code uses (the state schema's
constants are compiled in, the others' functions linked into its cache)."""
_PLANT_CONSTANTS = ("PENETRATION_MARGIN",)
"""Globals of :mod:`wristdyn.sim.plant` that compiled code here reads (numba freezes their values)."""
_STATE_CONSTANTS = tuple(sorted(name for name in vars(_state_module) if name.isupper()))
"""Every constant of :mod:`wristdyn.state` (the layout compiled code reads; numba freezes their values)."""


def cache_key(sources: Sequence[Path] = CACHE_DEPENDENCIES) -> str:
    """A hash of everything this module's cached machine code depends on besides its own file.

    Args:
        sources: The dependency sources (default :data:`CACHE_DEPENDENCIES`); their bytes
            are hashed together with the values of the plant and state constants compiled code reads.

    Returns:
        16 hexadecimal digits of a SHA-256.
    """
    digest = hashlib.sha256()
    for path in sources:
        digest.update(path.name.encode())
        digest.update(Path(path).read_bytes())
    digest.update(repr([(name, getattr(plant, name)) for name in _PLANT_CONSTANTS]).encode())
    values = [getattr(_state_module, name) for name in _STATE_CONSTANTS]
    listed = [value.tolist() if isinstance(value, np.ndarray) else value for value in values]
    digest.update(repr(list(zip(_STATE_CONSTANTS, listed, strict=True))).encode())
    return digest.hexdigest()[:16]


def cache_directory() -> Path:
    """The directory of this module's numba cache: ``wristdyn-compiled-<cache_key()>`` in wristdyn's numba cache.

    That is under $NUMBA_CACHE_DIR where it is set, else under wristdyn's generated-files directory
    (:func:`wristdyn._cache.numba_cache_directory`).
    """
    return numba_cache_directory(_CACHE_NAME)


_CACHE_NAME = f"wristdyn-compiled-{cache_key()}"


_jit = cached_njit(_CACHE_NAME)
"""Inner functions that allocate: compiled for the types of their first (compiled) caller, cached on disk."""
_NO_RUNTIME: dict[str, Any] = {"_nrt": False}
_flat = cached_njit(_CACHE_NAME, **_NO_RUNTIME)
"""Inner functions that allocate nothing: without numba's reference counting. A call that passes
arrays otherwise increfs and decrefs every array it uses, at both ends (tens of arrays here,
more than the arithmetic of a small function); the caller keeps them alive."""


# --- scalar models (Plant.rhs's helpers) ------------------------------------------------------
@_flat
def _copy(dst: np.ndarray, src: np.ndarray) -> None:
    """dst[:] = src without numba's runtime (a slice assignment may allocate)."""
    for m in range(src.shape[0]):
        dst[m] = src[m]


@_flat
def _linkage(p: np.ndarray, o: int, x: float) -> tuple[float, float, float, float, float, float]:
    """TriangleLinkage.unchecked of the linkage block at offset o."""
    return linkage_unchecked(p[o + C_D], p[o + C_C], p[o + C_L], p[o + C_ANGLE_MIN], p[o + C_PHI0], x)


@_flat
def _stroke_of_angle(p: np.ndarray, o: int, angle: float) -> float:
    """TriangleLinkage.stroke(angle, clip=True)."""
    a = min(max(angle, p[o + C_ANGLE_MIN]), p[o + C_ANGLE_MAX])
    phi = p[o + C_PHI0] + a - p[o + C_ANGLE_MIN]
    out = math.sqrt(p[o + C_DDCC] - p[o + C_TWO_DC] * math.cos(phi)) - p[o + C_L]
    return min(max(out, 0.0), p[o + C_STROKE])


@_flat
def _column_offset(ip: np.ndarray) -> int:
    """Where the columns of S (one per velocity) start in the int row."""
    return I_ACTUATOR + ip[I_N_ACTUATORS] * N_ACTUATOR_INTS


# --- mechanics ------------------------------------------------------------------------------
W_S, W_QD, W_F_EXT, W_RHS, W_CHOLESKY = 0, 1, 2, 3, 4
"""Rows of :class:`_Work`'s ``vec``: actuator coordinates, joint rates, F_ext, the right side (then s̈)."""


class _Work(NamedTuple):
    """Per-run work buffers of the rigid-body terms (allocated once per run inside the compiled code)."""

    y: np.ndarray
    big_s: np.ndarray
    second: np.ndarray
    a_bias: np.ndarray
    sd: np.ndarray
    m_s: np.ndarray
    b_s: np.ndarray
    j_s: np.ndarray
    m_p: np.ndarray
    b_p: np.ndarray
    vec: np.ndarray
    """(W_CHOLESKY + n, n): rows W_S, W_QD, W_F_EXT, W_RHS (n each), then an n×n Cholesky factor. One array,
    not five: a NamedTuple of arrays is passed field by field to every non-inlined call, so each costs."""


@_jit
def _make_work(ip: np.ndarray) -> _Work:
    nq, nv, n = ip[I_NQ], ip[I_NV], ip[I_N_ACTUATORS]
    big_s = np.zeros((nv, n))
    for k in range(n):
        b = I_ACTUATOR + k * N_ACTUATOR_INTS
        if ip[b + AC_KIND] == KIND_CONTINUOUS:
            big_s[ip[b + AC_V], k] = 1.0
        if ip[b + AC_ROD_V] >= 0:
            big_s[ip[b + AC_ROD_V], k] = 1.0
    return _Work(
        np.zeros(nq),
        big_s,
        np.zeros(nv),
        np.zeros(nv),
        np.zeros(n),
        np.zeros((n, n)),
        np.zeros(n),
        np.zeros((6, n)),
        np.zeros((n, n)),
        np.zeros(n),
        np.zeros((W_CHOLESKY + n, n)),
    )


@_jit
def _make_data(cm: fast.CompiledModel) -> fast.CompiledData:
    """fast.create_data, in compiled code (one set per run: the kernels write into it)."""
    nj = cm.njoints
    joint_placement = np.zeros((nj, fast.PLACEMENT_COLUMNS))
    world_placement = np.zeros((nj, fast.PLACEMENT_COLUMNS))
    for r in range(nj):
        for e in (0, 4, 8):
            joint_placement[r, e] = 1.0
            world_placement[r, e] = 1.0
    return fast.CompiledData(
        joint_placement,
        world_placement,
        np.zeros((nj, 6)),
        np.zeros((nj, 6)),
        np.zeros((nj, 6)),
        np.zeros((nj, 6)),
        np.zeros((nj, fast.INERTIA_COLUMNS)),
        np.zeros((cm.nv, cm.nv)),
        np.zeros(cm.nv),
        np.zeros((6, cm.nv)),
        np.eye(4),
        np.zeros(cm.nv),
        np.zeros(cm.nv),
    )


@_flat
def _coordinates(
    p: np.ndarray, ip: np.ndarray, s: np.ndarray, y: np.ndarray, big_s: np.ndarray, second: np.ndarray
) -> None:
    """The model's configuration y, S and Ṡ's coefficients at actuator coordinates s[:n] (n = ip[I_N_ACTUATORS]).

    CylinderBodiesModel.coordinates_unchecked (Plant._wrist_coordinates without cylinder
    bodies): per actuator, the joint it drives through its linkage (angle, ratio, ratio')
    or directly (a continuous joint: cos s, sin s), and its cylinder body's barrel angle
    and rod stroke when the model has them.
    """
    for k in range(ip[I_N_ACTUATORS]):
        b = I_ACTUATOR + k * N_ACTUATOR_INTS
        x = s[k]
        iq, iv = ip[b + AC_Q], ip[b + AC_V]
        if ip[b + AC_KIND] == KIND_LINKAGE:
            co = G_CYLINDER + ip[b + AC_LINKAGE] * N_CYLINDER_FIELDS
            angle, ratio, ratio_d, chi, dchi, ddchi = _linkage(p, co, x)
            y[iq] = angle
            big_s[iv, k] = ratio
            second[iv] = ratio_d
            bq = ip[b + AC_BARREL_Q]
            if bq >= 0:
                bv = ip[b + AC_BARREL_V]
                sign = p[co + C_SIGN]
                y[bq] = sign * (chi - p[co + C_CHI0])
                y[bq + 1] = x
                big_s[bv, k] = sign * dchi
                second[bv] = sign * ddchi
        else:
            y[iq] = math.cos(x)
            y[iq + 1] = math.sin(x)


@_flat
def _actuator_terms(
    dyn: Callable[..., None],
    dynp: Callable[..., None],
    p: np.ndarray,
    ip: np.ndarray,
    s: np.ndarray,
    payload: float,
    wk: _Work,
) -> None:
    """M_s and b_s (payload included) at (s, wk.sd) into wk.m_s, wk.b_s; wk.y, wk.big_s at s (not the hot path)."""
    y, big_s, second, a_bias, sd, m_s, b_s = wk.y, wk.big_s, wk.second, wk.a_bias, wk.sd, wk.m_s, wk.b_s
    _coordinates(p, ip, s, y, big_s, second)
    col = _column_offset(ip)
    for i in range(ip[I_NV]):
        c = sd[ip[col + i]]
        a_bias[i] = second[i] * c * c
    dyn(y, big_s, a_bias, sd, m_s, b_s)
    if payload != 0.0:
        _add_payload(dyn_payload=dynp, payload=payload, wk=wk, n=ip[I_N_ACTUATORS])


@_flat
def _add_payload(dyn_payload: Callable[..., None], payload: float, wk: _Work, n: int) -> None:
    """M_s += m·M_s1, b_s += m·b_s1: the unit-payload kernel at wk's configuration, scaled by the payload [kg]."""
    m_s, b_s, m_p, b_p = wk.m_s, wk.b_s, wk.m_p, wk.b_p
    dyn_payload(wk.y, wk.big_s, wk.a_bias, wk.sd, m_p, b_p)
    for r in range(n):
        b_s[r] += payload * b_p[r]
        for c2 in range(n):
            m_s[r, c2] += payload * m_p[r, c2]


@_flat
def _external(
    jac: Callable[..., None],
    p: np.ndarray,
    ip: np.ndarray,
    y: np.ndarray,
    big_s: np.ndarray,
    sd: np.ndarray,
    j_s: np.ndarray,
    vec: np.ndarray,
    t: float,
) -> float:
    """Plant.mechanics's F_ext = Sᵀ·(−B·q̇ + d(t)) + (J·S)ᵀ·f_tool(t) and q̇ into vec's rows; the damping power.

    At the configuration (y, big_s) with ṡ = sd, a _Work's arrays passed one by one (a
    NamedTuple argument costs every field of it). Each actuator drives one joint (S's
    joint rows have one entry per column), so q̇ and d are per actuator. d(t) and
    f_tool(t) are the packed loads, linear in t from G_LOAD_T0 (constant when their
    slopes are 0): start + (t − t0)·slope. Returns B·q̇·q̇ summed [W].
    """
    n = ip[I_N_ACTUATORS]
    dt = t - p[G_LOAD_T0]
    disturbed = p[G_HAS_DISTURBANCE] != 0.0
    damping_power = 0.0
    for k in range(n):
        ratio = big_s[ip[I_ACTUATOR + k * N_ACTUATOR_INTS + AC_V], k]
        v = ratio * sd[k]
        vec[W_QD, k] = v
        tau = -p[G_DAMPING + k] * v
        damping_power += p[G_DAMPING + k] * (v * v)
        if disturbed:
            tau += p[G_DISTURBANCE + k] + dt * p[G_DISTURBANCE_SLOPE + k]
        vec[W_F_EXT, k] = ratio * tau
    size = int(p[G_F_TOOL_SIZE])
    if size > 0:
        jac(y, big_s, j_s)
        for k in range(n):
            g = 0.0
            for r in range(size):
                g += j_s[r, k] * (p[G_F_TOOL + r] + dt * p[G_F_TOOL_SLOPE + r])
            vec[W_F_EXT, k] += g
    return damping_power


@_flat
def _required_forces(
    dyn: Callable[..., None],
    dynp: Callable[..., None],
    jac: Callable[..., None],
    p: np.ndarray,
    ip: np.ndarray,
    s: np.ndarray,
    wk: _Work,
    out: np.ndarray,
) -> None:
    """simulation._required_forces: b_s − F_ext at rest at s, into out (n,)."""
    n = ip[I_N_ACTUATORS]
    for r in range(n):
        wk.sd[r] = 0.0
    _actuator_terms(dyn, dynp, p, ip, s, p[G_PAYLOAD], wk)
    _external(jac, p, ip, wk.y, wk.big_s, wk.sd, wk.j_s, wk.vec, p[G_LOAD_T0])
    for r in range(n):
        out[r] = wk.b_s[r] - wk.vec[W_F_EXT, r]


@_flat
def _solve3(m: np.ndarray, b0: float, b1: float, b2: float) -> tuple[float, float, float]:
    """plant._solve3: Cholesky of a symmetric positive-definite 3×3."""
    a00, a01, a02, a11, a12, a22 = m[0, 0], m[0, 1], m[0, 2], m[1, 1], m[1, 2], m[2, 2]
    l00 = math.sqrt(a00)
    l10 = a01 / l00
    l20 = a02 / l00
    l11 = math.sqrt(a11 - l10 * l10)
    l21 = (a12 - l20 * l10) / l11
    l22 = math.sqrt(a22 - l20 * l20 - l21 * l21)
    y0 = b0 / l00
    y1 = (b1 - l10 * y0) / l11
    y2 = (b2 - l20 * y0 - l21 * y1) / l22
    x2 = y2 / l22
    x1 = (y1 - l21 * x2) / l11
    x0 = (y0 - l10 * x1 - l20 * x2) / l00
    return x0, x1, x2


@_flat
def _solve_spd(m: np.ndarray, b: np.ndarray, n: int, low: np.ndarray) -> None:
    """Solve m[:n, :n]·x = b[:n] in place for a symmetric positive-definite m (Cholesky, factor into low).

    For n = 3 the numbers are :func:`_solve3`'s (the same operations in the same order).
    """
    for j in range(n):
        acc = m[j, j]
        for c in range(j):
            acc -= low[j, c] * low[j, c]
        ljj = math.sqrt(acc)
        low[j, j] = ljj
        for r in range(j + 1, n):
            acc = m[j, r]
            for c in range(j):
                acc -= low[r, c] * low[j, c]
            low[r, j] = acc / ljj
    for r in range(n):
        acc = b[r]
        for c in range(r):
            acc -= low[r, c] * b[c]
        b[r] = acc / low[r, r]
    for r in range(n - 1, -1, -1):
        acc = b[r]
        for c in range(r + 1, n):
            acc -= low[c, r] * b[c]
        b[r] = acc / low[r, r]


# --- the right-hand side ----------------------------------------------------------------------
@_flat
def _rhs(
    dyn: Callable[..., None],
    dynp: Callable[..., None],
    jac: Callable[..., None],
    p: np.ndarray,
    ip: np.ndarray,
    t: float,
    x: np.ndarray,
    cmd: np.ndarray,
    dx: np.ndarray,
    out: np.ndarray,
    record: bool,
    wk: _Work,
) -> None:
    """Plant.rhs into dx (N_STATE,); with record, the algebraic outputs into out (OUTPUT_NAMES).

    The circuit (:func:`~wristdyn.hydraulics.circuit.circuit`) writes the hydraulic
    entries and the actuator forces; this adds the mechanics. Flat (scalar locals, no
    array-passing helpers but the kernels). The command enters only through
    :func:`~wristdyn.hydraulics.circuit.spool_rates`, so the integrator may refresh
    just those entries when only the command changed.
    """
    circuit(p, G_CIRCUIT, x, cmd, dx, out, record)
    f_0, f_1, f_2 = out[O_FORCE], out[O_FORCE + 1], out[O_FORCE + 2]
    # Mechanics (Plant.mechanics), in place, for the n actuators of the int row (the circuit drives three).
    y, big_s, second, a_bias, sd, m_s, b_s = wk.y, wk.big_s, wk.second, wk.a_bias, wk.sd, wk.m_s, wk.b_s
    n = ip[I_N_ACTUATORS]
    for k in range(n):
        sd[k] = x[n + k]
    _coordinates(p, ip, x, y, big_s, second)
    col = _column_offset(ip)
    for i in range(ip[I_NV]):
        c = sd[ip[col + i]]
        a_bias[i] = second[i] * c * c
    dyn(y, big_s, a_bias, sd, m_s, b_s)
    payload = p[G_PAYLOAD]
    if payload != 0.0:  # _add_payload written out: a call that passes wk costs more than this loop
        m_p, b_p = wk.m_p, wk.b_p
        dynp(y, big_s, a_bias, sd, m_p, b_p)
        for r in range(n):
            b_s[r] += payload * b_p[r]
            for c2 in range(n):
                m_s[r, c2] += payload * m_p[r, c2]
    damping_power = _external(jac, p, ip, y, big_s, sd, wk.j_s, wk.vec, t)
    vec = wk.vec
    vec[W_RHS, 0], vec[W_RHS, 1], vec[W_RHS, 2] = f_0, f_1, f_2
    for k in range(n):
        vec[W_RHS, k] = vec[W_RHS, k] + vec[W_F_EXT, k] - b_s[k]
    if p[G_HAS_HELD] != 0.0:  # plant.held_block, in place (ṡ of a held axis is 0: ½ṡᵀM_sṡ is unchanged)
        for k in range(n):
            if p[G_HELD + k] != 0.0:
                for c in range(n):
                    m_s[k, c] = 0.0
                    m_s[c, k] = 0.0
                m_s[k, k] = 1.0
                vec[W_RHS, k] = 0.0
    if n == 3:
        vec[W_RHS, 0], vec[W_RHS, 1], vec[W_RHS, 2] = _solve3(m_s, vec[W_RHS, 0], vec[W_RHS, 1], vec[W_RHS, 2])
    else:
        _solve_spd(m_s, vec[W_RHS], n, vec[W_CHOLESKY:])
    ext_power = 0.0
    for k in range(n):
        dx[k] = sd[k]
        dx[n + k] = vec[W_RHS, k]
        ext_power += sd[k] * vec[W_F_EXT, k]
    ext_power += damping_power
    dx[N_CORE + 5] += damping_power  # the circuit wrote the actuators' friction loss
    dx[N_CORE + 8] = ext_power
    if record:
        for k in range(n):
            out[O_ACCEL + k] = vec[W_RHS, k]


@_flat
def _check_state(p: np.ndarray, x: np.ndarray) -> int:
    """Plant.check_stroke_state as an error code (OK if fine)."""
    for n in range(x.shape[0]):
        if not math.isfinite(x[n]):
            return ERR_NON_FINITE
    for n in range(IX_PS, IX_U):
        if x[n] > MAX_LOG_PRESSURE:
            return ERR_PRESSURE
    for i in range(2):
        co = G_CYLINDER + i * N_CYLINDER_FIELDS
        if not p[co + C_LOW] <= x[i] <= p[co + C_HIGH]:
            return ERR_STROKE_PITCH + i
    return OK


@_flat
def _joint_state(p: np.ndarray, ip: np.ndarray, x: np.ndarray, q: np.ndarray, qd: np.ndarray) -> None:
    """simulate()'s joint_state: the angle and rate of each actuator's joint at a state."""
    n = ip[I_N_ACTUATORS]
    for k in range(n):
        b = I_ACTUATOR + k * N_ACTUATOR_INTS
        if ip[b + AC_KIND] == KIND_LINKAGE:
            angle, ratio, _, _, _, _ = _linkage(p, G_CYLINDER + ip[b + AC_LINKAGE] * N_CYLINDER_FIELDS, x[k])
            q[k] = angle
            qd[k] = ratio * x[n + k]
        else:
            q[k] = x[k]
            qd[k] = x[n + k]


# --- integrators --------------------------------------------------------------------------------
@_flat
def _dopri_interval(
    dyn: Callable[..., None],
    dynp: Callable[..., None],
    jac: Callable[..., None],
    p: np.ndarray,
    ip: np.ndarray,
    x: np.ndarray,
    t0: float,
    t1: float,
    h: float,
    cmd: np.ndarray,
    rtol: float,
    atol: np.ndarray,
    h_max: float,
    kbuf: np.ndarray,
    xi: np.ndarray,
    x_new: np.ndarray,
    out: np.ndarray,
    stats: np.ndarray,
    err_state: np.ndarray,
    wk: _Work,
    fresh: bool,
) -> tuple[int, float, float]:
    """simulation._dopri_interval: x advanced in place; (code, time, next step).

    With ``fresh``, k0 = f(x, cmd) is evaluated as in Python. Without, kbuf[0] must
    hold f(x, previous command) (the FSAL stage of the previous interval, or a record's
    evaluation) and only its command-dependent spool entries are recomputed: the same
    numbers as a full evaluation, one rhs call fewer. Stage 6 writes the algebraic
    outputs, so after a finished interval ``out`` and ``wk`` describe the final x.
    """
    n = x.shape[0]
    t = t0
    if fresh:
        _rhs(dyn, dynp, jac, p, ip, t, x, cmd, kbuf[0], out, True, wk)
        stats[ST_RHS] += 1
    else:
        spool_rates(p, G_CIRCUIT, x, cmd, kbuf[0])
    end = t1 - 1e-15 * max(1.0, abs(t1))
    while t < end:
        h = min(h, h_max, t1 - t)
        last = t + h >= end
        for i in range(1, 7):
            for m in range(n):
                xi[m] = x[m]
            for j in range(i):
                a = DOPRI_A[i, j]
                if a != 0.0:
                    ha = h * a
                    kj = kbuf[j]
                    for m in range(n):
                        xi[m] += ha * kj[m]
            if i == 6:
                for m in range(n):
                    x_new[m] = xi[m]
            _rhs(dyn, dynp, jac, p, ip, t + DOPRI_C[i] * h, xi, cmd, kbuf[i], out, i == 6, wk)
        stats[ST_RHS] += 6
        total = 0.0
        finite = True
        for m in range(n):
            e = h * (
                DOPRI_E[0] * kbuf[0, m]
                + DOPRI_E[2] * kbuf[2, m]
                + DOPRI_E[3] * kbuf[3, m]
                + DOPRI_E[4] * kbuf[4, m]
                + DOPRI_E[5] * kbuf[5, m]
                + DOPRI_E[6] * kbuf[6, m]
            )
            ratio = e / (atol[m] + rtol * max(abs(x[m]), abs(x_new[m])))
            if not math.isfinite(ratio):
                finite = False
            total += ratio * ratio
        err = math.sqrt(total / n) if finite else math.inf
        if err <= 1.0:
            t = t1 if last else t + h
            for m in range(n):
                x[m] = x_new[m]
                kbuf[0, m] = kbuf[6, m]
            stats[ST_STEPS] += 1
            code = _check_state(p, x)
            if code != OK:
                _copy(err_state, x)
                return code, t, h
            factor = 5.0 if err == 0.0 else min(5.0, max(0.2, 0.9 * err**-0.2))
        else:
            stats[ST_REJECTED] += 1
            factor = max(0.1, 0.9 * err**-0.2) if math.isfinite(err) else 0.1
        h *= factor
        if h < 1e-12:
            code = _check_state(p, x_new)
            if code != OK:
                _copy(err_state, x_new)
                return code, t + h, h
            _copy(err_state, x)
            return ERR_STEP_UNDERFLOW, t, h
    return OK, t, h


@_flat
def _rk4_interval(
    dyn: Callable[..., None],
    dynp: Callable[..., None],
    jac: Callable[..., None],
    p: np.ndarray,
    ip: np.ndarray,
    x: np.ndarray,
    tk: float,
    h: float,
    n_sub: int,
    cmd: np.ndarray,
    kbuf: np.ndarray,
    xi: np.ndarray,
    out: np.ndarray,
    stats: np.ndarray,
    err_state: np.ndarray,
    wk: _Work,
) -> tuple[int, float]:
    """simulate()'s fixed-step RK4 over one base interval: x advanced in place; (code, time)."""
    n = x.shape[0]
    for sub in range(n_sub):
        t0 = tk + sub * h
        _rhs(dyn, dynp, jac, p, ip, t0, x, cmd, kbuf[0], out, False, wk)
        for m in range(n):
            xi[m] = x[m] + 0.5 * h * kbuf[0, m]
        _rhs(dyn, dynp, jac, p, ip, t0 + 0.5 * h, xi, cmd, kbuf[1], out, False, wk)
        for m in range(n):
            xi[m] = x[m] + 0.5 * h * kbuf[1, m]
        _rhs(dyn, dynp, jac, p, ip, t0 + 0.5 * h, xi, cmd, kbuf[2], out, False, wk)
        for m in range(n):
            xi[m] = x[m] + h * kbuf[2, m]
        _rhs(dyn, dynp, jac, p, ip, t0 + h, xi, cmd, kbuf[3], out, False, wk)
        sixth = h / 6.0
        for m in range(n):
            x[m] = x[m] + sixth * (kbuf[0, m] + 2.0 * kbuf[1, m] + 2.0 * kbuf[2, m] + kbuf[3, m])
        stats[ST_STEPS] += 1
        stats[ST_RHS] += 4
        code = _check_state(p, x)
        if code != OK:
            _copy(err_state, x)
            return code, t0 + h
    return OK, tk + n_sub * h


# --- sensors and controller ------------------------------------------------------------------------
@_flat
def _measure(
    kp: np.ndarray, ss: np.ndarray, t: float, q: np.ndarray, noise: np.ndarray, stats: np.ndarray, out: np.ndarray
) -> int:
    """AngleSensors.measure; ss = (held (3), next sample index (3), t_last); noise consumed from stats[ST_NOISE]."""
    ss[6] = t
    for i in range(3):
        rate = kp[K_RATE + i]
        take = False
        if math.isinf(rate):
            take = True
        else:
            position = t * rate
            if position >= ss[3 + i] - 1e-6:
                take = True
                ss[3 + i] = math.floor(position + 1e-6) + 1.0
        if take:
            resolution = kp[K_RESOLUTION + i]
            value = q[i]
            y = value if resolution == 0.0 else np.rint(value / resolution) * resolution
            std = kp[K_NOISE + i]
            if std > 0.0:
                cursor = stats[ST_NOISE]
                if cursor >= noise.shape[0]:
                    return ERR_NOISE_EXHAUSTED
                y += std * noise[cursor]
                stats[ST_NOISE] = cursor + 1
            ss[i] = y
    for i in range(3):
        out[i] = ss[i]
    return OK


@_flat
def _sensor_reset(ss: np.ndarray) -> None:
    """AngleSensors.reset (the noise stream restarts with the pre-drawn array)."""
    for i in range(3):
        ss[i] = 0.0
        ss[3 + i] = -math.inf
    ss[6] = -math.inf


@_flat
def _pid_reset(kp: np.ndarray, cs: np.ndarray, t: float, q: np.ndarray, u0: np.ndarray) -> None:
    """PIDController.reset(t, q, initial_command=u0); cs = (t_last, q_prev (3), rate (3), integral (3), bias (3))."""
    cs[0] = t
    for i in range(3):
        cs[1 + i] = q[i]
        cs[4 + i] = 0.0
        limit = kp[K_LIMIT + i]
        u = min(max(u0[i], -limit), limit)
        ki = kp[K_KI + i]
        cs[7 + i] = u / ki if ki > 0.0 else 0.0
        cs[10 + i] = 0.0 if ki > 0.0 else u


@_flat
def _feedforward_command(kp: np.ndarray, axis: int, force: float, velocity: float) -> float:
    """HydraulicParameters.feedforward_command(axis, force, velocity) with the controller's circuit."""
    fo = K_FF_AXIS + axis * N_FF_FIELDS
    return laws.feedforward_command(
        force,
        velocity,
        kp[K_FF_PS],
        kp[K_FF_PT],
        kp[K_FF_PATM],
        kp[K_FF_PV],
        kp[fo + F_K],
        kp[fo + F_AA],
        kp[fo + F_AB],
        kp[fo + F_AR],
        kp[fo + F_LAP],
        kp[fo + F_ROUND],
    )


@_flat
def _feedforward(
    dyn: Callable[..., None],
    dynp: Callable[..., None],
    p: np.ndarray,
    ip: np.ndarray,
    kp: np.ndarray,
    ref: np.ndarray,
    wk: _Work,
    u_ff: np.ndarray,
) -> None:
    """PIDController.feedforward_command of a reference row (q, q̇, q̈) into u_ff."""
    sd, vec = wk.sd, wk.vec
    s, ratio, sdd = vec[W_S], vec[W_QD], vec[W_RHS]
    n = ip[I_N_ACTUATORS]
    for i in range(n):
        q_ref = ref[i]
        q = min(max(q_ref, kp[K_LOWER + i]), kp[K_UPPER + i])
        moving = q == q_ref
        qd = ref[3 + i] if moving else 0.0
        qdd = ref[6 + i] if moving else 0.0
        b = I_ACTUATOR + i * N_ACTUATOR_INTS
        if ip[b + AC_KIND] == KIND_LINKAGE:
            co = G_CYLINDER + ip[b + AC_LINKAGE] * N_CYLINDER_FIELDS
            si = _stroke_of_angle(p, co, q)
            _, d, dd, _, _, _ = _linkage(p, co, si)
        else:
            si, d, dd = q, 1.0, 0.0
        v = qd / d
        s[i] = si
        sd[i] = v
        ratio[i] = d
        sdd[i] = (qdd - dd * v * v) / d
    _actuator_terms(dyn, dynp, p, ip, s, kp[K_FF_PAYLOAD], wk)
    m_s, b_s = wk.m_s, wk.b_s
    for i in range(n):
        v = sd[i]
        d = ratio[i]
        force = 0.0
        for c in range(n):
            force += m_s[i, c] * sdd[c]
        force = force + b_s[i] + d * kp[K_FF_DAMPING + i] * d * v
        u_ff[i] = _feedforward_command(kp, i, force, v)


@_flat
def _pid_update(
    dyn: Callable[..., None],
    dynp: Callable[..., None],
    p: np.ndarray,
    ip: np.ndarray,
    kp: np.ndarray,
    cs: np.ndarray,
    t: float,
    q: np.ndarray,
    ref: np.ndarray,
    wk: _Work,
    u_ff: np.ndarray,
    out: np.ndarray,
) -> None:
    """PIDController.update(t, q, reference row) into out; u_ff receives the feedforward part."""
    dt = t - cs[0]
    if kp[K_FEEDFORWARD] != 0.0:
        _feedforward(dyn, dynp, p, ip, kp, ref, wk, u_ff)
    else:
        for i in range(3):
            u_ff[i] = 0.0
    for i in range(3):
        if dt > 0.0:
            a = math.exp(-kp[K_OMEGA_D + i] * dt)
            cs[4 + i] = a * cs[4 + i] + (1.0 - a) * (q[i] - cs[1 + i]) / dt
        error = ref[i] - q[i]
        u_pd = kp[K_KP + i] * error - kp[K_KD + i] * cs[4 + i] + u_ff[i] + cs[10 + i]
        candidate = cs[7 + i] + error * dt
        ki = kp[K_KI + i]
        limit = kp[K_LIMIT + i]
        u_candidate = u_pd + ki * candidate
        winding = abs(u_candidate) > limit and error * u_candidate > 0.0
        if not winding:
            cs[7 + i] = candidate
        out[i] = min(max(u_pd + ki * cs[7 + i], -limit), limit)
        cs[1 + i] = q[i]
    cs[0] = t


# --- records, equilibrium, the run ---------------------------------------------------------------------
@_flat
def _record(
    dyn: Callable[..., None],
    dynp: Callable[..., None],
    jac: Callable[..., None],
    cm: fast.CompiledModel,
    p: np.ndarray,
    ip: np.ndarray,
    j: int,
    k: int,
    tk: float,
    x: np.ndarray,
    cmd: np.ndarray,
    dx: np.ndarray,
    out: np.ndarray,
    rec_k: np.ndarray,
    rec_x: np.ndarray,
    rec_cmd: np.ndarray,
    rec_aux: np.ndarray,
    wk: _Work,
    data: fast.CompiledData,
    evaluate: bool,
) -> None:
    """simulate()'s record(): the state, the command and the algebraic channels at sample j.

    With ``evaluate``, rhs(x, cmd) is evaluated into dx (outputs into out, M_s and y into
    wk); without, out and wk must already describe x (the last stage of the interval
    that ended at x): the outputs do not depend on the command.
    """
    if evaluate:
        _rhs(dyn, dynp, jac, p, ip, tk, x, cmd, dx, out, True, wk)
    rec_k[j] = k
    for m in range(x.shape[0]):
        rec_x[j, m] = x[m]
    for i in range(3):
        rec_cmd[j, i] = cmd[i]
    aux = rec_aux[j]
    n = ip[I_N_ACTUATORS]
    _joint_state(p, ip, x, aux[A_Q : A_Q + n], aux[A_QD : A_QD + n])
    for i in range(3):
        aux[A_FORCE + i] = out[O_FORCE + i]
    aux[A_FLOW] = out[O_SUPPLY_FLOW]
    aux[A_FLOW + 1] = out[O_RELIEF_FLOW]
    for i in range(2):
        aux[A_FLOW + 2 + 2 * i] = out[N_CYLINDER_OUTPUTS * i + 5]
        aux[A_FLOW + 3 + 2 * i] = out[N_CYLINDER_OUTPUTS * i + 6]
    aux[A_FLOW + 6] = out[O_MOTOR + 4]
    aux[A_FLOW + 7] = out[O_MOTOR + 5]
    # Stored energies: ½·ṡᵀ·M_s·ṡ (M_s of this rhs call), V from the model's kinematics.
    m_s = wk.m_s
    kinetic = 0.0
    for c in range(n):
        row = 0.0
        for r in range(n):
            row += x[n + r] * m_s[r, c]
        kinetic += row * x[n + c]
    aux[A_ENERGY] = 0.5 * kinetic
    fast.forward_kinematics(cm, data, wk.y)
    potential = fast.potential_energy_from_kinematics(cm, data)
    payload = p[G_PAYLOAD]
    if payload != 0.0:
        tool = fast.frame_placement_from_kinematics(cm, data, ip[I_TOOL_FRAME])
        g = cm.gravity
        potential -= payload * (g[0] * tool[0, 3] + g[1] * tool[1, 3] + g[2] * tool[2, 3])
    aux[A_ENERGY + 1] = potential
    aux[A_ENERGY + 2] = out[O_STOP_ENERGY]
    total, gas = stored_volume(p, G_CIRCUIT, x)
    aux[A_ENERGY + 3] = gas
    aux[A_GEOMETRIC] = total


@_jit
def _equilibrium(
    dyn: Callable[..., None],
    dynp: Callable[..., None],
    jac: Callable[..., None],
    p: np.ndarray,
    ip: np.ndarray,
    s0: np.ndarray,
    x_out: np.ndarray,
    u_out: np.ndarray,
    info: np.ndarray,
    wk: _Work,
) -> int:
    """equilibrium_state(plant, s0): the required forces from the kernels, then the circuit's solver.

    info = (value, lowest, highest) for an infeasible load, (residual, 0, 0) if none was found.
    """
    required = np.empty(3)
    _required_forces(dyn, dynp, jac, p, ip, s0, wk, required)
    code = solve_equilibrium(p, G_CIRCUIT, s0, required, x_out, info)
    for i in range(3):
        u_out[i] = x_out[IX_U + i]
    if code == EQ_OK:
        return OK
    if code == EQ_FAILED:
        return ERR_EQ_FAILED
    return ERR_EQ_INFEASIBLE + code - EQ_INFEASIBLE


@_flat
def _cavitation(p: np.ndarray, x: np.ndarray, stats: np.ndarray, fstats: np.ndarray, cavitating: np.ndarray) -> None:
    """simulate()'s per-interval bookkeeping: lowest pressures, and entries below the cavitation threshold.

    ``cavitating`` (7,) holds 1 for a node that was below the threshold after the previous interval.
    """
    threshold = p[G_CAV_THRESHOLD]
    for m in range(7):
        pressure = p[G_CIRCUIT + L_P_V] + math.exp(min(x[IX_PS + m], MAX_LOG_PRESSURE))
        fstats[FS_P_MIN + m] = min(fstats[FS_P_MIN + m], pressure)
        below = pressure < threshold
        if below and cavitating[m] == 0:
            stats[ST_CAVITATION + m] += 1
        cavitating[m] = 1 if below else 0


# --- one control period: shared by the compiled loop (_run_core) and the driver (wristdyn.sim.driver) ----------
D_NEXT, D_VALID, D_SENSORS, D_CAVITATING = 0, 1, 2, 3
N_DRIVER_FLAGS = D_CAVITATING + 7
"""Layout of :class:`DriverState`'s ``flags``: the next base interval, whether kbuf[0], out and wk describe
x (the FSAL stage), 1 with the compiled AngleSensors, and the nodes below the cavitation threshold (7)."""


class DriverRun(NamedTuple):
    """The constant inputs of a run (of _run_core, or of the driver: :mod:`wristdyn.sim.driver`)."""

    p: np.ndarray
    ip: np.ndarray
    kp: np.ndarray
    noise: np.ndarray
    irun: np.ndarray
    frun: np.ndarray
    atol: np.ndarray


class DriverRecords(NamedTuple):
    """The outputs of a run: records (written period by period), status and the failing state."""

    rec_k: np.ndarray
    rec_x: np.ndarray
    rec_cmd: np.ndarray
    rec_aux: np.ndarray
    stats: np.ndarray
    fstats: np.ndarray
    err_state: np.ndarray


class DriverState(NamedTuple):
    """What a run carries from one control period to the next (allocated once per run).

    ``cmd`` is the held command (the controller writes it before each period); after a
    period ``q`` and ``qd`` are the joint angles and rates at the next control instant
    and, with the compiled sensors, ``q_meas`` their measurement there.
    """

    x: np.ndarray
    cmd: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    q_meas: np.ndarray
    ss: np.ndarray
    flags: np.ndarray
    kbuf: np.ndarray
    xi: np.ndarray
    x_new: np.ndarray
    dx: np.ndarray
    out: np.ndarray
    wk: _Work
    data: fast.CompiledData


@_flat
def _begin(run: DriverRun, rec: DriverRecords, st: DriverState, q_start: np.ndarray) -> int:
    """Start a run: status cleared, first step h0, and (with st.flags[D_SENSORS]) the sensors reset and read at q_start.

    That first reading is the one the controller's reset takes (simulate()'s
    ``controller.reset(0, sensors.measure(0, q_start))``); it is left in st.q_meas.
    """
    stats, fstats = rec.stats, rec.fstats
    for n in range(N_STATUS):
        stats[n] = 0
    for n in range(N_FSTATUS):
        fstats[n] = 0.0
    for n in range(7):
        fstats[FS_P_MIN + n] = math.inf
    fstats[FS_STEP] = run.frun[RF_H0]
    st.flags[D_NEXT] = 0
    st.flags[D_VALID] = 0
    for n in range(7):
        st.flags[D_CAVITATING + n] = 0
    if st.flags[D_SENSORS] != 0:
        _sensor_reset(st.ss)
        code = _measure(run.kp, st.ss, 0.0, q_start, run.noise, stats, st.q_meas)
        if code != OK:
            stats[ST_CODE] = code
            return code
    return OK


@_flat
def _sense(run: DriverRun, rec: DriverRecords, st: DriverState, t: float) -> int:
    """The joint state at a control instant into st.q, st.qd, and (compiled sensors) its measurement into st.q_meas."""
    _joint_state(run.p, run.ip, st.x, st.q, st.qd)
    if st.flags[D_SENSORS] != 0:
        code = _measure(run.kp, st.ss, t, st.q, run.noise, rec.stats, st.q_meas)
        if code != OK:
            rec.stats[ST_CODE] = code
            rec.fstats[FS_TIME] = t
            return code
    return OK


@_flat
def _advance(
    dyn: Callable[..., None],
    dynp: Callable[..., None],
    jac: Callable[..., None],
    cm: fast.CompiledModel,
    run: DriverRun,
    rec: DriverRecords,
    st: DriverState,
) -> int:
    """One control period under the held command st.cmd: records, integration and bookkeeping (simulate()'s loop).

    Advances from base interval ``st.flags[D_NEXT]`` (a control instant) to the next
    control instant (or the end, whose record it then writes), then reads the joint
    state there (:func:`_sense`). Returns OK or the error code (also in
    rec.stats, with the time and step in rec.fstats and the state in rec.err_state).
    """
    p, ip, irun, frun = run.p, run.ip, run.irun, run.frun
    stats, fstats = rec.stats, rec.fstats
    x, cmd, kbuf, flags = st.x, st.cmd, st.kbuf, st.flags
    n_base, per_control, per_sample = irun[R_N_BASE], irun[R_PER_CONTROL], irun[R_PER_SAMPLE]
    dopri = irun[R_INTEGRATOR] == 0
    base, rtol, h_max = frun[RF_BASE], frun[RF_TOLERANCE], frun[RF_H_MAX]
    h = fstats[FS_STEP]
    valid = flags[D_VALID] != 0
    j = stats[ST_RECORDS]
    n_rec = rec.rec_k.shape[0]
    k0 = flags[D_NEXT]
    k1 = min(k0 + per_control, n_base)
    cavitating = flags[D_CAVITATING : D_CAVITATING + 7]
    for k in range(k0, k1):
        tk = k * base
        if k % per_sample == 0 and j < n_rec:
            target = kbuf[0] if dopri else st.dx
            _record(
                dyn, dynp, jac, cm, p, ip, j, k, tk, x, cmd, target, st.out, rec.rec_k, rec.rec_x, rec.rec_cmd,
                rec.rec_aux, st.wk, st.data, not valid,
            )  # fmt: skip
            valid = dopri
            j += 1
        if dopri:
            code, t_end, h = _dopri_interval(
                dyn, dynp, jac, p, ip, x, tk, tk + base, h, cmd, rtol, run.atol, h_max, kbuf, st.xi, st.x_new,
                st.out, stats, rec.err_state, st.wk, not valid,
            )  # fmt: skip
            valid = code == OK
        else:
            code, t_end = _rk4_interval(
                dyn, dynp, jac, p, ip, x, tk, h, irun[R_N_SUB], cmd, kbuf, st.xi, st.out, stats, rec.err_state, st.wk
            )
        if code != OK:
            stats[ST_CODE] = code
            fstats[FS_TIME] = t_end
            fstats[FS_STEP] = h
            stats[ST_RECORDS] = j
            return code
        _cavitation(p, x, stats, fstats, cavitating)
    flags[D_NEXT] = k1
    flags[D_VALID] = 1 if valid else 0
    fstats[FS_STEP] = h
    if k1 >= n_base:
        if j < n_rec:
            _record(
                dyn, dynp, jac, cm, p, ip, j, n_base, n_base * base, x, cmd, st.dx, st.out, rec.rec_k, rec.rec_x,
                rec.rec_cmd, rec.rec_aux, st.wk, st.data, not valid,
            )  # fmt: skip
            j += 1
        stats[ST_RECORDS] = j
        fstats[FS_TIME] = n_base * base
        return OK
    stats[ST_RECORDS] = j
    return _sense(run, rec, st, k1 * base)


@_jit
def _run_core(
    dyn: Callable[..., None],
    dynp: Callable[..., None],
    jac: Callable[..., None],
    cm: fast.CompiledModel,
    p: np.ndarray,
    ip: np.ndarray,
    kp: np.ndarray,
    x0: np.ndarray,
    u0: np.ndarray,
    q_start: np.ndarray,
    ref: np.ndarray,
    cmds: np.ndarray,
    noise: np.ndarray,
    irun: np.ndarray,
    frun: np.ndarray,
    atol: np.ndarray,
    rec_k: np.ndarray,
    rec_x: np.ndarray,
    rec_cmd: np.ndarray,
    rec_aux: np.ndarray,
    stats: np.ndarray,
    fstats: np.ndarray,
    err_state: np.ndarray,
) -> None:
    """The loop of simulate(): control updates (PID or open-loop rows), then one :func:`_advance` per period.

    Also the ``run`` entry point itself (compiled with its explicit signature): an
    entry that only called it would re-optimise all of its code once more.
    """
    n_state = x0.shape[0]
    x = x0.copy()
    cmd = np.zeros(3)
    st = DriverState(
        x,
        cmd,
        np.zeros(3),
        np.zeros(3),
        np.zeros(3),
        np.zeros(7),
        np.zeros(N_DRIVER_FLAGS, dtype=np.int64),
        np.zeros((7, n_state)),
        np.zeros(n_state),
        np.zeros(n_state),
        np.zeros(n_state),
        np.zeros(N_OUTPUTS),
        _make_work(ip),
        _make_data(cm),
    )
    run = DriverRun(p, ip, kp, noise, irun, frun, atol)
    rec = DriverRecords(rec_k, rec_x, rec_cmd, rec_aux, stats, fstats, err_state)
    n_base, per_control = irun[R_N_BASE], irun[R_PER_CONTROL]
    open_loop = irun[R_OPEN_LOOP] != 0
    base = frun[RF_BASE]
    cs = np.zeros(13)
    u_ff = np.zeros(3)
    wk_ff = _make_work(ip)  # the feedforward's own buffers: st.wk keeps describing x between intervals
    st.flags[D_SENSORS] = 0 if open_loop else 1
    if _begin(run, rec, st, q_start) != OK:
        return
    if not open_loop:
        _pid_reset(kp, cs, 0.0, st.q_meas, u0)
        for i in range(3):
            cmd[i] = u0[i]
    if _sense(run, rec, st, 0.0) != OK:
        return
    while st.flags[D_NEXT] < n_base:
        k = st.flags[D_NEXT]
        tk = k * base
        if open_loop:
            row = k // per_control
            for i in range(3):
                cmd[i] = cmds[row, i]
        else:
            _pid_update(dyn, dynp, p, ip, kp, cs, tk, st.q_meas, ref[k], wk_ff, u_ff, cmd)
            if not (math.isfinite(cmd[0]) and math.isfinite(cmd[1]) and math.isfinite(cmd[2])):
                stats[ST_CODE] = ERR_COMMAND
                fstats[FS_TIME] = tk
                fstats[FS_INFO] = cmd[0]
                _copy(err_state, x)
                return
        if _advance(dyn, dynp, jac, cm, run, rec, st) != OK:
            return
    if n_base == 0:  # no control instant: only the record of the start
        _advance(dyn, dynp, jac, cm, run, rec, st)


# --- the driver's compiled calls (wristdyn.sim.driver: a Python controller, the plant compiled between samples) ---
class DriverContext(NamedTuple):
    """Everything a driver run's compiled calls use (kept in a one-element typed List: see :func:`_driver_context`)."""

    dyn: Callable[..., None]
    dynp: Callable[..., None]
    jac: Callable[..., None]
    cm: fast.CompiledModel
    run: DriverRun
    rec: DriverRecords
    st: DriverState


def _driver_context(
    dyn: Callable[..., None],
    dynp: Callable[..., None],
    jac: Callable[..., None],
    cm: fast.CompiledModel,
    run: DriverRun,
    rec: DriverRecords,
    x0: np.ndarray,
    cmd: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    q_meas: np.ndarray,
    flags: np.ndarray,
) -> Any:
    """A driver run's context, its work buffers allocated here, in a one-element numba typed List.

    A typed List crosses into compiled code as one pointer, where a NamedTuple of some
    sixty arrays costs about 100 us of unboxing per call and each generated kernel
    passed as a first-class function some 10 us (numba looks its address up in Python):
    the per-sample calls take the list alone. cmd, q, qd, q_meas and flags
    (N_DRIVER_FLAGS,) are the caller's arrays (shared: the Python side writes the
    command into cmd, reads q and q_meas, and clears flags[D_VALID] when it changes
    the plant row, e.g. a held load), x0 is copied.
    """
    n = x0.shape[0]
    x = np.zeros(n)
    for m in range(n):
        x[m] = x0[m]
    st = DriverState(
        x,
        cmd,
        q,
        qd,
        q_meas,
        np.zeros(7),
        flags,
        np.zeros((7, n)),
        np.zeros(n),
        np.zeros(n),
        np.zeros(n),
        np.zeros(N_OUTPUTS),
        _make_work(run.ip),
        _make_data(cm),
    )
    context = TypedList()
    context.append(DriverContext(dyn, dynp, jac, cm, run, rec, st))
    return context


def _driver_start(context: Any, q_start: np.ndarray, u0: np.ndarray, compiled_sensors: bool) -> int:
    """Start a driver run (:func:`_begin`) holding u0, and read the joint state at t = 0 (:func:`_sense`).

    As simulate(): the sensors (compiled_sensors: AngleSensors in compiled code) are
    reset and read once at q_start (the controller's reset, made in Python), then
    read again at t = 0 at the state's angles (the first update).
    """
    ctx = context[0]
    run, rec, st = ctx.run, ctx.rec, ctx.st
    st.flags[D_SENSORS] = 1 if compiled_sensors else 0
    code = _begin(run, rec, st, q_start)
    if code != OK:
        return code
    for i in range(3):
        st.cmd[i] = u0[i]
    return _sense(run, rec, st, 0.0)


def _driver_period(context: Any) -> int:
    """One control period of a driver run under st.cmd (:func:`_advance`); OK or the error code."""
    ctx = context[0]
    return _advance(ctx.dyn, ctx.dynp, ctx.jac, ctx.cm, ctx.run, ctx.rec, ctx.st)


# --- compiled entry points (explicit signatures: compiled once, cached) --------------------------------
_F1 = types.Array(types.float64, 1, "C")
_F2 = types.Array(types.float64, 2, "C")
_F3 = types.Array(types.float64, 3, "C")
_I1 = types.Array(types.int64, 1, "C")
_I2 = types.Array(types.int64, 2, "C")
_DYN = GENERATED_DYNAMICS_TYPE
_JAC = GENERATED_FRAME_JACOBIAN_TYPE


def _empty_model() -> fast.CompiledModel:
    """A CompiledModel of no joints (its numba type is every model's)."""
    i1, f1, f2 = np.zeros(0, np.int64), np.zeros(0), np.zeros((0, 0))
    return fast.CompiledModel(0, 0, 0, 0, i1, i1, i1, i1, i1, i1, f2, f2, f2, f1, f1, i1, f2)


def _model_type() -> Any:
    """Numba type of a :class:`wristdyn.model.compiled_dynamics.CompiledModel` (the same for every model)."""
    return numba.typeof(_empty_model())


_MODEL = _model_type()


def _rhs_entry(
    dyn: Callable[..., None],
    dynp: Callable[..., None],
    jac: Callable[..., None],
    cm: fast.CompiledModel,
    p: np.ndarray,
    ip: np.ndarray,
    t: float,
    x: np.ndarray,
    cmd: np.ndarray,
    dx: np.ndarray,
    out: np.ndarray,
) -> None:
    """One rhs evaluation from Python (tests, diagnostics): dx and the outputs."""
    wk = _make_work(ip)
    _rhs(dyn, dynp, jac, p, ip, t, x, cmd, dx, out, True, wk)


def _feedforward_entry(
    dyn: Callable[..., None],
    dynp: Callable[..., None],
    cm: fast.CompiledModel,
    p: np.ndarray,
    ip: np.ndarray,
    kp: np.ndarray,
    refs: np.ndarray,
    u_ff: np.ndarray,
) -> None:
    """Feedforward commands of reference rows (n, 9) into u_ff (3·n,) (tests)."""
    wk = _make_work(ip)
    out = np.zeros(3)
    for r in range(refs.shape[0]):
        _feedforward(dyn, dynp, p, ip, kp, refs[r], wk, out)
        for i in range(3):
            u_ff[3 * r + i] = out[i]


def _controller_entry(
    dyn: Callable[..., None],
    dynp: Callable[..., None],
    cm: fast.CompiledModel,
    p: np.ndarray,
    ip: np.ndarray,
    kp: np.ndarray,
    t_reset: float,
    q_reset: np.ndarray,
    u0: np.ndarray,
    times: np.ndarray,
    q_meas: np.ndarray,
    refs: np.ndarray,
    out: np.ndarray,
    u_ff: np.ndarray,
) -> None:
    """PIDController: reset(t_reset, q_reset, u0), then update(times[r], q_meas[r], refs[r]) into out[r] (tests)."""
    wk = _make_work(ip)
    cs = np.zeros(13)
    _pid_reset(kp, cs, t_reset, q_reset, u0)
    for r in range(times.shape[0]):
        _pid_update(dyn, dynp, p, ip, kp, cs, times[r], q_meas[r], refs[r], wk, u_ff[r], out[r])


def _sensor_entry(
    kp: np.ndarray, times: np.ndarray, q: np.ndarray, noise: np.ndarray, out: np.ndarray, stats: np.ndarray
) -> None:
    """AngleSensors after reset(): measure(times[r], q[r]) into out[r] (tests)."""
    ss = np.zeros(7)
    _sensor_reset(ss)
    for r in range(times.shape[0]):
        code = _measure(kp, ss, times[r], q[r], noise, stats, out[r])
        if code != OK:
            stats[ST_CODE] = code
            return


def _equilibrium_entry(
    dyn: Callable[..., None],
    dynp: Callable[..., None],
    jac: Callable[..., None],
    cm: fast.CompiledModel,
    p: np.ndarray,
    ip: np.ndarray,
    s0: np.ndarray,
    x_out: np.ndarray,
    u_out: np.ndarray,
    info: np.ndarray,
) -> int:
    """Compiled equilibrium_state (see :func:`compiled_equilibrium`)."""
    wk = _make_work(ip)
    return _equilibrium(dyn, dynp, jac, p, ip, s0, x_out, u_out, info, wk)


def _required_forces_entry(
    dyn: Callable[..., None],
    dynp: Callable[..., None],
    jac: Callable[..., None],
    cm: fast.CompiledModel,
    p: np.ndarray,
    ip: np.ndarray,
    s0: np.ndarray,
    out: np.ndarray,
) -> None:
    """The forces the actuators must give at rest at s0, b_s − F_ext, into out (3,) (tests)."""
    wk = _make_work(ip)
    _required_forces(dyn, dynp, jac, p, ip, s0, wk, out)


_RUN_SIGNATURE = types.void(
    _DYN,
    _DYN,
    _JAC,
    _MODEL,
    _F1,
    _I1,
    _F1,
    _F1,
    _F1,
    _F1,
    _F2,
    _F2,
    _F1,
    _I1,
    _F1,
    _F1,
    _I1,
    _F2,
    _F2,
    _F2,
    _I1,
    _F1,
    _F1,
)


N_SUMMARY = 15
"""Per-run summary columns of :func:`run_batch`: final q (3), max |e| (3), RMS e (3), final q̇ (3), peak |F| (3)."""

_EQUILIBRIUM_SIGNATURE = types.int64(_DYN, _DYN, _JAC, _MODEL, _F1, _I1, _F1, _F1, _F1, _F1)
_BATCH_SIGNATURE = types.void(
    types.FunctionType(_RUN_SIGNATURE),
    types.FunctionType(_EQUILIBRIUM_SIGNATURE),
    types.int64, types.int64, _DYN, _DYN, _JAC, _MODEL, _F2, _I1, _F2, _F2, _F2, _F2, _F2, _F2, _I1, _F1, _F1,
    types.boolean, _I2, _F3, _F3, _F3, _I2, _F2, _F2, _F2, _F2,
)  # fmt: skip


def _batch_rows(
    run: Callable[..., None],
    equilibrium: Callable[..., int],
    start: int,
    stop: int,
    dyn: Callable[..., None],
    dynp: Callable[..., None],
    jac: Callable[..., None],
    cm: fast.CompiledModel,
    prows: np.ndarray,
    ip: np.ndarray,
    krows: np.ndarray,
    s0: np.ndarray,
    q_start: np.ndarray,
    ref: np.ndarray,
    cmds: np.ndarray,
    noise: np.ndarray,
    irun: np.ndarray,
    frun: np.ndarray,
    atol: np.ndarray,
    keep: bool,
    rec_k: np.ndarray,
    rec_x: np.ndarray,
    rec_cmd: np.ndarray,
    rec_aux: np.ndarray,
    stats: np.ndarray,
    fstats: np.ndarray,
    x0s: np.ndarray,
    errs: np.ndarray,
    summary: np.ndarray,
) -> None:
    """Rows start..stop-1 of a batch: equilibrium, run and summary per row (compiled ``nogil``: threads share rows).

    ``run`` and ``equilibrium`` are the compiled entry points, passed as typed function
    pointers: called, not linked in, so their code is not optimised once more here.
    """
    n_state = x0s.shape[1]
    n_rec = rec_k.shape[1]
    info = np.zeros(3)
    u0 = np.zeros(3)
    if not keep:
        rx = np.zeros((n_rec, n_state))
        rc = np.zeros((n_rec, 3))
        ra = np.zeros((n_rec, N_AUX))
    for r in range(start, stop):
        p = prows[r]
        x0 = x0s[r]
        code = equilibrium(dyn, dynp, jac, cm, p, ip, s0[r], x0, u0, info)
        if code != OK:
            stats[r, ST_CODE] = code
            fstats[r, FS_INFO] = info[0]
            fstats[r, FS_INFO + 1] = info[1]
            fstats[r, FS_INFO + 2] = info[2]
            continue
        rk = rec_k[r]
        if keep:
            rx, rc, ra = rec_x[r], rec_cmd[r], rec_aux[r]
        row_noise = noise[r] if noise.shape[0] > 1 else noise[0]
        run(
            dyn, dynp, jac, cm, p, ip, krows[r], x0, u0, q_start[r], ref, cmds, row_noise, irun, frun, atol,
            rk, rx, rc, ra, stats[r], fstats[r], errs[r],
        )  # fmt: skip
        m = stats[r, ST_RECORDS]
        for i in range(3):
            peak = 0.0
            total = 0.0
            force = 0.0
            for jj in range(m):
                e = ref[rk[jj], i] - ra[jj, A_Q + i]
                peak = max(peak, abs(e))
                total += e * e
                force = max(force, abs(ra[jj, A_FORCE + i]))
            if m > 0:
                summary[r, i] = ra[m - 1, A_Q + i]
                summary[r, 3 + i] = peak
                summary[r, 6 + i] = math.sqrt(total / m)
                summary[r, 9 + i] = ra[m - 1, A_QD + i]
                summary[r, 12 + i] = force


def _driver_types() -> tuple[Any, Any, Any]:
    """Numba types of DriverRun, DriverRecords and DriverState (the same for every model and run)."""
    f1, f2, i1 = np.zeros(0), np.zeros((0, 0)), np.zeros(0, np.int64)
    ip = np.zeros(I_ACTUATOR + 3 * N_ACTUATOR_INTS + 3, dtype=np.int64)
    ip[I_NQ] = ip[I_NV] = ip[I_N_ACTUATORS] = 3
    for k in range(3):
        ip[I_ACTUATOR + k * N_ACTUATOR_INTS + AC_ROD_V] = -1
    model = _empty_model()
    work, data = python_function(_make_work)(ip), python_function(_make_data)(model)
    state = DriverState(f1, f1, f1, f1, f1, f1, i1, f2, f1, f1, f1, f1, work, data)
    run = DriverRun(f1, i1, f1, f1, i1, f1, f1)
    records = DriverRecords(i1, f2, f2, f2, i1, f1, f1)
    with warnings.catch_warnings():
        # The generated kernels travel as first-class function types, as in every entry's signature
        # (numba calls the feature experimental; it is what lets one compilation serve every model).
        warnings.simplefilter("ignore", NumbaExperimentalFeatureWarning)
        kernel = types.Tuple([_DYN, _DYN, _JAC])
        context = types.NamedTuple([*kernel.types, *numba.typeof((model, run, records, state)).types], DriverContext)
        context_list = types.ListType(context)
    return numba.typeof(run), numba.typeof(records), context_list


_DRIVER_RUN, _DRIVER_RECORDS, _DRIVER_CONTEXT = _driver_types()


_ENTRY_SPECS: dict[str, tuple[Callable[..., Any], Any, bool]] = {
    "driver_context": (
        _driver_context,
        _DRIVER_CONTEXT(_DYN, _DYN, _JAC, _MODEL, _DRIVER_RUN, _DRIVER_RECORDS, _F1, _F1, _F1, _F1, _F1, _I1),
        False,
    ),
    "driver_start": (_driver_start, types.int64(_DRIVER_CONTEXT, _F1, _F1, types.boolean), False),
    "driver_period": (_driver_period, types.int64(_DRIVER_CONTEXT), False),
    "rhs": (_rhs_entry, types.void(_DYN, _DYN, _JAC, _MODEL, _F1, _I1, types.float64, _F1, _F1, _F1, _F1), False),
    "feedforward": (_feedforward_entry, types.void(_DYN, _DYN, _MODEL, _F1, _I1, _F1, _F2, _F1), False),
    "controller": (
        _controller_entry,
        types.void(_DYN, _DYN, _MODEL, _F1, _I1, _F1, types.float64, _F1, _F1, _F1, _F2, _F2, _F2, _F2),
        False,
    ),
    "sensors": (_sensor_entry, types.void(_F1, _F1, _F2, _F1, _F2, _I1), False),
    "equilibrium": (_equilibrium_entry, _EQUILIBRIUM_SIGNATURE, False),
    "required_forces": (_required_forces_entry, types.void(_DYN, _DYN, _JAC, _MODEL, _F1, _I1, _F1, _F1), False),
    "run": (python_function(_run_core), _RUN_SIGNATURE, False),
    "batch": (_batch_rows, _BATCH_SIGNATURE, True),
}
"""Compiled entry points: Python function, explicit signature, nogil (callable from threads)."""
_ENTRIES: dict[str, Any] = {}


def entry(name: str) -> Any:
    """A compiled entry point, compiled (or loaded from numba's cache) on first use.

    Compiling lazily keeps ``import wristdyn.sim.compiled`` cheap; the explicit signatures
    (generated kernels as typed function arguments) make one compilation serve every
    model, and ``cache=True`` keeps it on disk.

    Args:
        name: One of ``rhs``, ``feedforward``, ``controller``, ``sensors``,
            ``equilibrium``, ``run``, ``batch``, ``driver_context``, ``driver_start``,
            ``driver_period`` (the last three: :mod:`wristdyn.sim.driver`'s).
    """
    found = _ENTRIES.get(name)
    if found is None:
        function, signature, nogil = _ENTRY_SPECS[name]
        with numba_cache_in(cache_directory()):
            found = njit(signature, cache=True, nogil=nogil)(function)
        _ENTRIES[name] = found
    return found


def warmup(names: Sequence[str] = tuple(_ENTRY_SPECS), wrist: Wrist | None = None) -> dict[str, float]:
    """Compile (cold cache) or load (warm cache) entry points, and time each [s].

    Args:
        names: Entry points (default: all).
        wrist: Also generate and compile (or load) this wrist's kernels (timed as ``"kernels"``),
            so that a first run of it is not timed with their compilation.
    """
    times = {}
    for name in names:
        start = time.perf_counter()
        entry(name)
        times[name] = time.perf_counter() - start
    if wrist is not None:
        start = time.perf_counter()
        _kernels(wrist)
        times["kernels"] = time.perf_counter() - start
    return times


# --- Python side: kernels, packing ------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class _Kernels:
    """Generated kernels of one unloaded wrist (shared by every CompiledPlant of that wrist)."""

    dynamics: Callable[..., None]
    payload_dynamics: Callable[..., None]
    frame_jacobian: Callable[..., None]
    model: fast.CompiledModel
    ints: np.ndarray


_KERNELS: dict[bytes, _Kernels] = {}
_BY_WRIST: dict[int, tuple[Wrist, _Kernels]] = {}
"""id(wrist) → (wrist, its kernels): a wrist seen before costs no compile_model (the entry keeps it alive)."""


def _model_key(cm: fast.CompiledModel) -> bytes:
    """A byte string identifying a compiled model (every array and size)."""
    parts = []
    for value in cm:
        parts.append(np.asarray(value).tobytes() + str(np.asarray(value).shape).encode())
    return b"|".join(parts)


def _unit_payload_model(model: pin.Model, tool_frame: int) -> pin.Model:
    """The same tree with every body, armature included, massless except a 1 kg point mass at the tool point."""
    unit = pin.Model(model)
    for i in range(1, unit.njoints):
        unit.inertias[i] = pin.Inertia.Zero()
    unit.armature = np.zeros(unit.nv)
    tool = unit.frames[tool_frame]
    unit.appendBodyToJoint(tool.parentJoint, pin.Inertia(1.0, np.zeros(3), np.zeros((3, 3))), tool.placement)
    return unit


def _mechanical_model(wrist: Wrist) -> pin.Model:
    """The tree the mechanics runs on: the augmented one with the cylinders' bodies, else the wrist's own."""
    cb = wrist.cylinder_bodies
    return cb.model if cb is not None else wrist.model


def _actuator_ints(wrist: Wrist, model: pin.Model) -> tuple[list[int], np.ndarray]:
    """The actuator blocks of the int row (N_ACTUATOR_INTS each) and the column of S of each velocity.

    The wrist's actuators: the pitch and swing cylinders through their linkages (linkage
    blocks 0 and 1; with cylinder bodies, their barrel and rod joints) and the roll motor
    on its continuous joint.
    """
    cb = wrist.cylinder_bodies
    bodies = {joint.name: joint for joint in cb.joints} if cb is not None else {}
    blocks: list[int] = []
    for k, name in enumerate(JOINT_NAMES):
        joint = model.joints[model.getJointId(name)]
        kind = KIND_LINKAGE if k < 2 else KIND_CONTINUOUS
        if kind == KIND_CONTINUOUS and joint.nq != 2:  # pragma: no cover - the URDF check enforces it
            raise ModelError(f"{name} joint nq", joint.nq, "2 (a continuous joint: cos, sin)")
        barrel_q = barrel_v = rod_v = -1
        body = bodies.get(name)
        if body is not None:
            barrel, rod = model.joints[body.barrel_joint], model.joints[body.rod_joint]
            barrel_q, barrel_v, rod_v = int(barrel.idx_q), int(barrel.idx_v), int(rod.idx_v)
            if int(rod.idx_q) != barrel_q + 1:
                raise ModelError(f"{name} cylinder rod idx_q", int(rod.idx_q), "the barrel's idx_q + 1")
        linkage = k if kind == KIND_LINKAGE else -1
        blocks += [kind, int(joint.idx_q), int(joint.idx_v), linkage, barrel_q, barrel_v, rod_v]
    col = np.asarray(cb.column_of_velocity, dtype=np.int64) if cb is not None else np.arange(model.nv, dtype=np.int64)
    return blocks, col


def _kernels(wrist: Wrist) -> _Kernels:
    """Generate (or reuse) the kernels of a wrist's mechanical model (augmented if it has cylinder bodies), unloaded."""
    seen = _BY_WRIST.get(id(wrist))
    if seen is not None and seen[0] is wrist:
        return seen[1]
    model = _mechanical_model(wrist)
    cm = fast.compile_model(model)
    key = _model_key(cm)
    found = _KERNELS.get(key)
    if found is not None:
        _remember(wrist, found)
        return found
    nv = model.nv
    blocks, col = _actuator_ints(wrist, model)
    n = len(JOINT_NAMES)
    pattern = np.zeros((nv, n), dtype=bool)
    pattern[np.arange(nv), col] = True
    bias = np.zeros(nv, dtype=bool)
    for k in range(n):
        b = k * N_ACTUATOR_INTS
        if blocks[b + AC_KIND] == KIND_LINKAGE:
            bias[blocks[b + AC_V]] = True
            if blocks[b + AC_BARREL_V] >= 0:
                bias[blocks[b + AC_BARREL_V]] = True
    tool_frame = int(model.getFrameId("tool"))
    gen = generate_actuator_dynamics(model, pattern, bias, frame=tool_frame)
    unit = generate_actuator_dynamics(_unit_payload_model(model, tool_frame), pattern, bias)
    if gen.frame_jacobian is None:  # pragma: no cover - asked for above
        raise ModelError("tool frame", tool_frame, "a frame the Jacobian kernel is generated for")
    ints = np.array([model.nq, nv, tool_frame, n, *blocks, *col.tolist()], dtype=np.int64)
    kernels = _Kernels(gen.dynamics, unit.dynamics, gen.frame_jacobian, cm, ints)
    # Compile (or load from the cache) each kernel for the function type the entry points take it as,
    # here rather than inside the first run's call, where numba would do it while converting it.
    for kernel, kernel_type in (
        (kernels.dynamics, _DYN),
        (kernels.payload_dynamics, _DYN),
        (kernels.frame_jacobian, _JAC),
    ):
        compile_for = getattr(kernel, "compile", None)  # None under NUMBA_DISABLE_JIT=1 (plain functions)
        if compile_for is not None:
            compile_for(kernel_type.signature)
    _KERNELS[key] = kernels
    _remember(wrist, kernels)
    return kernels


def _remember(wrist: Wrist, kernels: _Kernels) -> None:
    if len(_BY_WRIST) >= 64:
        _BY_WRIST.pop(next(iter(_BY_WRIST)))
    _BY_WRIST[id(wrist)] = (wrist, kernels)


def _payload_between(loaded: Wrist, unloaded: Wrist) -> float | None:
    """The point mass at the tool point that turns ``unloaded`` into ``loaded`` (None if that is not what differs)."""
    if loaded is unloaded:
        return 0.0
    if (loaded.cylinder_bodies is None) != (unloaded.cylinder_bodies is None) or loaded.linkage != unloaded.linkage:
        return None
    lm, um = _mechanical_model(loaded), _mechanical_model(unloaded)
    if lm.njoints != um.njoints or lm.nframes != um.nframes:
        return None
    a, b = fast.compile_model(lm), _kernels(unloaded).model
    tool = int(um.frames[um.getFrameId("tool")].parentJoint)
    for name, la, ua in zip(a._fields, a, b, strict=True):
        la, ua = np.asarray(la), np.asarray(ua)
        if name == "inertia":
            la, ua = np.delete(la, tool, axis=0), np.delete(ua, tool, axis=0)
        if la.shape != ua.shape or not np.array_equal(la, ua):
            return None
    mass = float(lm.inertias[tool].mass - um.inertias[tool].mass)
    if not (math.isfinite(mass) and mass >= 0.0):
        return None
    placement = um.frames[um.getFrameId("tool")].placement
    expected = (
        um.inertias[tool] + placement.act(pin.Inertia(mass, np.zeros(3), np.zeros((3, 3))))
    ).toDynamicParameters()
    actual = lm.inertias[tool].toDynamicParameters()
    scale = max(1.0, float(np.max(np.abs(actual))))
    return mass if np.allclose(actual, expected, rtol=1e-12, atol=1e-13 * scale) else None


def _stroke_limits(linkage: TriangleLinkage, cylinder: Any) -> tuple[float, float]:
    """Plant.stroke_limits of one cylinder."""
    stroke = linkage.stroke_max
    lo, hi = linkage.closure_range
    margin = min(
        PENETRATION_MARGIN,
        0.5 * (0.0 - lo),
        0.5 * (hi - stroke),
        0.5 * (cylinder.dead_volume_a + cylinder.hose_volume_a) / cylinder.area_a,
        0.5 * (cylinder.dead_volume_b + cylinder.hose_volume_b) / cylinder.area_b,
    )
    return -margin, stroke + margin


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
        lo, hi = _stroke_limits(lk, cyl)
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
        for i, valve in enumerate(hydraulics.valves):
            o = K_FF_AXIS + i * N_FF_FIELDS
            *_, conductance, a_a, a_b, a_r = hydraulics.feedforward_parameters(i)
            k[o : o + N_FF_FIELDS] = (conductance, valve.lap, valve.opening_rounding, a_a, a_b, a_r)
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


class CompiledPlant:
    """A :class:`~wristdyn.sim.plant.Plant` packed for the compiled engine.

    Attributes:
        plant: The Python plant it was packed from (the reference).
        unloaded: The wrist whose generated kernels are used (without payload).
        payload: The point mass at P that the plant carries beyond ``unloaded`` [kg].
        f_tool: The constant load at P (3,) or (6,) (its value at t = 0), or None.
        disturbance: The constant joint torques (3,) [N.m] (the value at t = 0), or None.
        params: The packed plant row (:func:`pack_plant`).
        ints: The augmented model's indices (``I_*`` offsets).
    """

    def __init__(
        self,
        plant: Plant,
        *,
        f_tool: Any = None,
        unloaded: Wrist | None = None,
        payload: float | None = None,
        disturbance: Any = None,
    ) -> None:
        """Pack a plant.

        Args:
            plant: The plant (its wrist with or without cylinder bodies).
            f_tool: The constant value of ``plant.f_tool``: force (3,) [N] or wrench
                (6,) at P, Σ0 axes (for a time-varying one, its value at t = 0: the driver
                writes each period's start and slope). Required when the plant has an f_tool.
            unloaded: The wrist without payload, if ``plant.wrist`` is
                ``unloaded.with_payload(m)``: the payload m is then found and added as data
                through a unit-payload kernel, so every payload shares the kernels of
                ``unloaded`` (compiled once). None: kernels of ``plant.wrist`` itself (a
                payload already in it is compiled in: a new payload compiles new kernels).
            payload: The payload [kg] that ``plant.wrist`` carries beyond ``unloaded``
                (simulate()'s ``payload``). It is checked against the models and used as
                given (the models' mass difference carries round-off); None: inferred.
            disturbance: The value of ``plant.disturbance`` at t = 0, joint torques (3,)
                [N.m], as f_tool. Required when the plant has a disturbance.

        Raises:
            ParameterError: If the configuration cannot be compiled (see
                :func:`unsupported_reason`), ``f_tool`` or ``disturbance`` does not match the
                plant's at t = 0, or ``plant.wrist`` is not ``unloaded`` plus a point mass at P.
        """
        if getattr(plant, "base_motion", None) is not None:
            raise UsageError("base_motion", "a callable", "None for the compiled engine (a fixed base)")
        load = _load_vector(f_tool)
        torques = _load_vector(disturbance, "disturbance", (3,))
        for name, given, function in (("f_tool", load, plant.f_tool), ("disturbance", torques, plant.disturbance)):
            if (function is None) != (given is None):
                value = None if given is None else given.tolist()
                raise UsageError(name, value, f"the value of plant.{name} at t = 0")
            if given is not None and function is not None:
                probe = np.asarray(function(0.0), dtype=float)
                if probe.shape != given.shape or not np.array_equal(probe, given):
                    raise UsageError(name, given.tolist(), f"plant.{name}'s value {probe.tolist()} at t = 0")
        base = unloaded if unloaded is not None else plant.wrist
        found = _payload_between(plant.wrist, base)
        if found is None:
            raise UsageError("unloaded", "another wrist", "the plant's wrist without its tool-point payload")
        if payload is not None:
            if not (math.isfinite(payload) and abs(payload - found) <= 1e-12 * max(1.0, abs(payload))):
                raise UsageError("payload", payload, f"the payload the models differ by ({found} kg)")
            found = float(payload)
        self.plant = plant
        self.unloaded = base
        self.payload: float = found
        self.f_tool = load
        self.disturbance = torques
        self.kernels = _kernels(base)
        self.params = pack_plant(base, plant.hydraulics, load, found, torques, plant.held_axes)
        self.ints = self.kernels.ints

    def _args(self) -> tuple[Any, ...]:
        k = self.kernels
        return k.dynamics, k.payload_dynamics, k.frame_jacobian, k.model

    def rhs(self, t: float, x: np.ndarray, command: np.ndarray, record: dict[str, float] | None = None) -> np.ndarray:
        """dx/dt, as :meth:`Plant.rhs <wristdyn.sim.plant.Plant.rhs>` (for tests and diagnostics: slow per call).

        Args:
            t: Time [s].
            x: State (N_STATE,).
            command: Spool commands (3,) [-].
            record: If given, filled with the algebraic outputs (:data:`OUTPUT_NAMES`).

        Returns:
            dx/dt (N_STATE,).
        """
        dx = np.zeros(N_STATE)
        out = np.zeros(N_OUTPUTS)
        state = np.ascontiguousarray(x, dtype=float)
        cmd = np.ascontiguousarray(command, dtype=float)
        entry("rhs")(*self._args(), self.params, self.ints, float(t), state, cmd, dx, out)
        if record is not None:
            record.update(zip(OUTPUT_NAMES, out.tolist(), strict=True))
        return dx

    def required_forces(self, s0: np.ndarray) -> np.ndarray:
        """The forces / torque the actuators must give at rest at s0, b_s − F_ext from the kernels [N, N, N.m].

        What the mechanics contributes to the equilibrium (:func:`compiled_equilibrium`).

        Args:
            s0: Actuator coordinates [m, m, rad].
        """
        out = np.zeros(3)
        entry("required_forces")(*self._args(), self.params, self.ints, np.ascontiguousarray(s0, dtype=float), out)
        return out

    def controller_parameters(self, controller: PIDController | None, sensors: AngleSensors | None) -> np.ndarray:
        """Pack a PIDController (and sensors) for this plant (:func:`pack_controller`).

        Args:
            controller: The controller, or None (open loop).
            sensors: The sensors, or None.

        Raises:
            ParameterError: If the controller's feedforward model is not this plant's
                wrist with some payload at P.
        """
        if controller is None:
            return pack_controller((PIDGains(kp=0.0),) * 3, sensors=sensors)
        ff_payload = 0.0
        if controller.feedforward:
            assert controller.wrist is not None
            if controller.wrist is self.plant.wrist:
                ff_payload = self.payload
            else:
                found = _payload_between(controller.wrist, self.unloaded)
                if found is None:
                    raise UsageError(
                        "controller.wrist", "another model", "the plant's wrist, with or without a payload at P"
                    )
                ff_payload = found
        return pack_controller(
            controller.gains,
            feedforward=controller.feedforward,
            hydraulics=controller.hydraulics,
            wrist=controller.wrist if controller.feedforward else None,
            payload=ff_payload,
            sensors=sensors,
        )

    def feedforward(self, controller: PIDController, references: np.ndarray) -> np.ndarray:
        """The compiled PIDController.feedforward_command of reference rows (tests).

        Args:
            controller: A PIDController with feedforward.
            references: (n, 9) rows (q, q̇, q̈) [rad, rad/s, rad/s^2].

        Returns:
            (n, 3) feedforward openings [-].
        """
        refs = np.ascontiguousarray(references, dtype=float).reshape(-1, 9)
        out = np.zeros(3 * len(refs))
        k = self.kernels
        kp = self.controller_parameters(controller, None)
        entry("feedforward")(k.dynamics, k.payload_dynamics, k.model, self.params, self.ints, kp, refs, out)
        return out.reshape(-1, 3)


def measure_sequence(sensors: AngleSensors, times: Any, angles: Any) -> np.ndarray:
    """The compiled AngleSensors: ``reset()``, then ``measure(times[r], angles[r])`` for every r.

    Args:
        sensors: The sensors (channel parameters and seed).
        times: Non-decreasing measurement times (n,) [s].
        angles: True joint angles (n, 3) [rad].

    Returns:
        Measured angles (n, 3) [rad], the same numbers as the Python sensors.
    """
    ts = np.array(times, dtype=float).reshape(-1)
    qs = np.array(angles, dtype=float).reshape(len(ts), 3)
    kp = pack_controller(DEFAULT_GAINS, sensors=sensors)
    out = np.zeros((len(ts), 3))
    stats = np.zeros(N_STATUS, dtype=np.int64)
    entry("sensors")(kp, ts, qs, sensor_noise(sensors, len(ts)), out, stats)
    return out


def controller_sequence(
    cplant: CompiledPlant,
    controller: PIDController,
    reset: tuple[float, Any, Any],
    times: Any,
    measured: Any,
    references: Any,
) -> tuple[np.ndarray, np.ndarray]:
    """The compiled PIDController: ``reset(*reset)``, then ``update(times[r], measured[r], references[r])``.

    Args:
        cplant: The plant (its model serves the feedforward).
        controller: The controller (gains, feedforward model and circuit).
        reset: (t [s], q_measured (3,) [rad], initial_command (3,) [-]).
        times: Update times (n,) [s].
        measured: Measured angles (n, 3) [rad].
        references: Reference rows (n, 9): q [rad], q̇ [rad/s], q̈ [rad/s^2].

    Returns:
        (commands (n, 3), feedforward parts (n, 3)) [-].
    """
    ts = np.array(times, dtype=float).reshape(-1)
    qs = np.array(measured, dtype=float).reshape(len(ts), 3)
    refs = np.array(references, dtype=float).reshape(len(ts), 9)
    t_reset, q_reset, u0 = reset
    out, u_ff = np.zeros((len(ts), 3)), np.zeros((len(ts), 3))
    k = cplant.kernels
    entry("controller")(
        k.dynamics, k.payload_dynamics, k.model, cplant.params, cplant.ints,
        cplant.controller_parameters(controller, None), float(t_reset), np.array(q_reset, dtype=float),
        np.array(u0, dtype=float), ts, qs, refs, out, u_ff,
    )  # fmt: skip
    return out, u_ff


# --- Python side: what the engine supports, equilibrium, one run ----------------------------------------
def unsupported_reason(
    wrist: Wrist,
    *,
    f_tool: Any = None,
    disturbance: Any = None,
    controller: Any = None,
    sensors: Any = None,
    valve_commands: Any = None,
    integrator: str = "dopri5",
    payload: float = 0.0,
    base_motion: Any = None,
    driver: bool = False,
) -> str | None:
    """Why the compiled engine cannot run a simulate() configuration, or None if it can.

    With ``driver``: why :mod:`wristdyn.sim.driver` (any controller and sensors called from
    Python once per control sample, the plant compiled between samples) cannot run it.
    The fully compiled loop takes constant loads only; the driver also takes a callable
    f_tool and a callable disturbance: functions of time only, sampled at
    both ends of each control period and interpolated linearly inside it. Both refuse a
    moving base (it runs on the Python engine); a wrist without cylinder bodies runs on its own tree.

    Args:
        wrist: The wrist passed to simulate() (without payload).
        f_tool: simulate()'s f_tool: None or a constant (3,)/(6,) (a callable: driver only).
        disturbance: simulate()'s disturbance: None or a constant (3,) (a callable: driver only).
        controller: The controller (None: the default PIDController); only
            :class:`~wristdyn.control.controller.PIDController` itself is compiled, and its
            feedforward model must be the wrist, with or without a payload at P.
        sensors: None or :class:`~wristdyn.control.controller.AngleSensors` itself.
        valve_commands: Open-loop commands: None, a callable or an (n, 3) array.
        integrator: ``"dopri5"`` or ``"rk4"``.
        payload: The payload at P [kg].
        base_motion: simulate()'s base_motion: only None (a fixed base) is compiled.
        driver: Ask for the driver instead (the controller and sensors are then not checked).

    Returns:
        A one-line reason, or None.
    """
    try:
        fast.compile_model(_mechanical_model(wrist))
    except WristdynError as exc:
        return f"the mechanical model cannot be compiled: {exc}"
    if callable(f_tool) and not driver:
        return "f_tool is a callable (sampled per control period by the driver; the compiled loop takes a constant)"
    if callable(disturbance) and not driver:
        return "a disturbance callable (sampled per control period by the driver; the compiled loop takes a constant)"
    if base_motion is not None:
        return "a moving base (base_motion) is not compiled"
    if integrator not in ("dopri5", "rk4"):
        return f"unknown integrator {integrator!r}"
    if not (math.isfinite(payload) and payload >= 0.0):
        return "invalid payload"
    if driver:
        return None
    if sensors is not None and type(sensors) is not AngleSensors:
        return f"custom sensors ({type(sensors).__name__}) are not compiled"
    if valve_commands is None and controller is not None:
        if type(controller) is not PIDController:
            return f"a custom controller ({type(controller).__name__}) is not compiled"
        if controller.feedforward:
            if controller.wrist is None:
                return "the controller's feedforward has no model"
            if controller.wrist is not wrist and _payload_between(controller.wrist, wrist) is None:
                return "the controller's feedforward model is not the simulated wrist (with or without payload)"
    return None


def compiled_equilibrium(cplant: CompiledPlant, s0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`wristdyn.sim.simulation.equilibrium_state`, compiled (a damped Newton solve of the same equations).

    Args:
        cplant: The compiled plant.
        s0: Actuator coordinates at rest [m, m, rad].

    Returns:
        (x0 (N_STATE,), equilibrium spool commands (3,)), equal to equilibrium_state's
        to the solvers' tolerance.

    Raises:
        SimulationError: If the supply cannot hold the static load or no equilibrium is found.
    """
    x0, u0, info = np.zeros(N_STATE), np.zeros(3), np.zeros(3)
    code = entry("equilibrium")(
        *cplant._args(), cplant.params, cplant.ints, np.ascontiguousarray(s0, dtype=float), x0, u0, info
    )
    if code != OK:
        raise _equilibrium_error(code, info)
    return x0, u0


def _equilibrium_error(code: int, info: np.ndarray) -> SimulationError:
    if ERR_EQ_INFEASIBLE <= code < ERR_EQ_INFEASIBLE + 3:
        i = code - ERR_EQ_INFEASIBLE
        unit = "N" if i < 2 else "N.m"
        return SimulationError(
            f"the supply cannot hold the static load on {('pitch', 'swing', 'roll')[i]}: it needs "
            f"{info[0]:.1f} {unit}, the circuit can give [{info[1]:.1f}, {info[2]:.1f}]",
            0.0,
            {"required": float(info[0]), "lowest": float(info[1]), "highest": float(info[2])},
        )
    return SimulationError(
        f"no static equilibrium found at s0 (residual {info[0]:.3g})", 0.0, {"residual": float(info[0])}
    )


def _run_error(cplant: CompiledPlant, code: int, t: float, state: np.ndarray, info: float) -> SimulationError:
    """The SimulationError the Python engine raises for an error code of the compiled one."""
    plant = cplant.plant
    if code == ERR_STEP_UNDERFLOW:
        return SimulationError(ERROR_MESSAGES[code], t, dict(zip(STATE_NAMES, state[:IX_UD].tolist(), strict=True)))
    if code == ERR_COMMAND:
        return SimulationError(ERROR_MESSAGES[code], t, {"command": float(np.nan_to_num(info))})
    if code in (ERR_NON_FINITE, ERR_PRESSURE, ERR_STROKE_PITCH, ERR_STROKE_SWING):
        problem = plant.check_stroke_state(state) or ERROR_MESSAGES[code]
        shown = np.nan_to_num(state[:IX_UD], nan=math.nan).copy()
        with np.errstate(over="ignore", invalid="ignore"):
            shown[IX_PS:IX_U] = plant.pressures(np.clip(np.nan_to_num(state, nan=0.0), -700.0, 700.0))
        return SimulationError(problem, t, dict(zip(STATE_NAMES, shown.tolist(), strict=True)))
    return SimulationError(ERROR_MESSAGES.get(code, f"compiled engine error {code}"), t, {"code": float(code)})


def sample_reference(reference: Any, times: np.ndarray) -> np.ndarray:
    """A reference at many times as (n, 9) rows (q, q̇, q̈).

    Args:
        reference: A :mod:`wristdyn.trajectory` object (or anything ``as_trajectory``
            accepts); ``sample_many(times) -> (q, qd, qdd)`` is used when it has one.
        times: Sample times (n,) [s].
    """
    from ..trajectory import as_trajectory

    trajectory = as_trajectory(reference)
    many = getattr(trajectory, "sample_many", None)
    if many is not None:
        q, qd, qdd = many(times)
        return np.array(np.hstack([np.asarray(q), np.asarray(qd), np.asarray(qdd)]), dtype=float)
    out = np.empty((len(times), 9))
    for r, t in enumerate(times.tolist()):
        sample = trajectory.sample(t)
        out[r, 0:3], out[r, 3:6], out[r, 6:9] = sample.q, sample.qd, sample.qdd
    return out


def _reference_rows(reference: Any, grid: Timing) -> np.ndarray:
    if isinstance(reference, tuple) and len(reference) == 3:
        arrays = [np.asarray(a, dtype=float) for a in reference]
        ref = np.array(np.hstack(arrays), dtype=float)
    elif isinstance(reference, np.ndarray) and reference.ndim == 2 and reference.shape[1] == 9:
        ref = np.array(reference, dtype=float)
    else:
        return sample_reference(reference, grid.times)
    if ref.shape != (grid.n_base + 1, 9) or not np.all(np.isfinite(ref)):
        raise ParameterError("reference", ref.shape, f"finite (q, qd, qdd) arrays of {grid.n_base + 1} rows each")
    return ref


def _command_rows(valve_commands: Any, grid: Timing) -> np.ndarray:
    times = grid.control_times
    if callable(valve_commands):
        rows = np.zeros((len(times), 3))
        for r, tk in enumerate(times.tolist()):
            command = np.clip(np.asarray(valve_commands(tk), dtype=float), -1.0, 1.0)
            if command.shape != (3,) or not np.all(np.isfinite(command)):
                raise ParameterError("valve_commands", command.tolist(), "(3,) finite commands")
            rows[r] = command
        return rows
    rows = np.clip(np.asarray(valve_commands, dtype=float), -1.0, 1.0)
    if rows.shape != (len(times), 3) or not np.all(np.isfinite(rows)):
        raise ParameterError("valve_commands", rows.shape, f"finite commands of shape ({len(times)}, 3)")
    return np.ascontiguousarray(rows)


def _results(
    cplant: CompiledPlant,
    grid: Timing,
    ref: np.ndarray,
    rec_k: np.ndarray,
    rec_x: np.ndarray,
    rec_cmd: np.ndarray,
    rec_aux: np.ndarray,
    stats: np.ndarray,
    fstats: np.ndarray,
) -> dict[str, Any]:
    """The SimResult fields of a finished run's records."""
    j = int(stats[ST_RECORDS])
    x = rec_x[:j]
    aux = rec_aux[:j]
    q_index = {name: N_CORE + i for i, name in enumerate(QUADRATURES)}
    energy = {k: x[:, q_index[k]].copy() for k in QUADRATURES if not k.endswith("volume")}
    energy.update({name: aux[:, A_ENERGY + i].copy() for i, name in enumerate(ENERGY_NAMES)})
    volume = {k: x[:, q_index[k]].copy() for k in QUADRATURES if k.endswith("volume")}
    volume["geometric"] = aux[:, A_GEOMETRIC].copy()
    p_v = cplant.plant.fluid.vapour_pressure
    return {
        "t": rec_k[:j] * grid.base,
        "q": aux[:, A_Q : A_Q + 3].copy(),
        "qd": aux[:, A_QD : A_QD + 3].copy(),
        "q_ref": ref[rec_k[:j], 0:3].copy(),
        "s": x[:, 0:3].copy(),
        "sd": x[:, 3:6].copy(),
        "pressures": {name: p_v + np.exp(x[:, IX_PS + n]) for n, name in enumerate(PRESSURE_NAMES)},
        "spool": x[:, IX_U:IX_UD].copy(),
        "command": rec_cmd[:j].copy(),
        "actuator_force": aux[:, A_FORCE : A_FORCE + 3].copy(),
        "flows": {name: aux[:, A_FLOW + i].copy() for i, name in enumerate(FLOW_NAMES)},
        "energy": energy,
        "volume": volume,
        "cavitation_events": {name: int(stats[ST_CAVITATION + n]) for n, name in enumerate(PRESSURE_NAMES)},
        "min_pressure": {name: float(fstats[FS_P_MIN + n]) for n, name in enumerate(PRESSURE_NAMES)},
        "step": float(fstats[FS_STEP]),
        "control_period": grid.control_period,
    }


def run_compiled(
    cplant: CompiledPlant,
    x0: np.ndarray | None,
    u_eq: np.ndarray | None,
    q_start: Any,
    reference: Any,
    duration: float,
    *,
    controller: PIDController | None = None,
    sensors: AngleSensors | None = None,
    valve_commands: Any = None,
    sample_rate: float = 1000.0,
    integrator: str = "dopri5",
    tolerance: float = 1e-6,
    step: float | None = None,
) -> dict[str, Any]:
    """One run of simulate()'s loop, compiled.

    Args:
        cplant: The compiled plant.
        x0: Initial state (N_STATE,), e.g. from equilibrium_state; None: :func:`compiled_equilibrium`
            at the actuator coordinates of q_start.
        u_eq: Equilibrium spool commands (3,) (the controller's bumpless start); None with x0 None.
        q_start: Initial joint angles (3,) [rad], as passed to the first sensors.measure.
        reference: A trajectory (sampled at :attr:`Timing.times`), or its samples there:
            a tuple (q, qd, qdd) of (n_base + 1, 3) arrays or an (n_base + 1, 9) array.
        duration: Simulated time [s].
        controller: A PIDController (None with valve_commands: open loop; None without:
            the default ``PIDController(cplant.plant.wrist, hydraulics, feedforward=True)``).
        sensors: Angle sensors (None: the default AngleSensors()); their seed is used from reset.
        valve_commands: Open loop: a callable t ↦ (3,) commands sampled at the control
            instants, or their (n_control, 3) array; the control rate is then 1 kHz.
        sample_rate: Record rate [Hz].
        integrator: ``"dopri5"`` or ``"rk4"``.
        tolerance: dopri5 relative tolerance (absolute: × state.STATE_SCALES).
        step: dopri5 largest step or RK4 step [s].

    Returns:
        The :class:`~wristdyn.sim.result.SimResult` fields ``t, q, qd, q_ref, s, sd,
        pressures, spool, command, actuator_force, flows, energy, volume,
        cavitation_events, min_pressure, step, control_period, wall_time`` plus
        ``stats`` = {steps, rejected, rhs}: ``SimResult(**fields, info=...)``.

    Raises:
        ParameterError: On invalid arguments.
        SimulationError: As the Python engine, if the run diverges.
    """
    wall0 = time.perf_counter()
    plant = cplant.plant
    open_loop = valve_commands is not None
    if not open_loop and controller is None:
        controller = PIDController(plant.wrist, plant.hydraulics, feedforward=True)
    control_rate = 1000.0 if open_loop or controller is None else float(controller.sample_rate)
    grid = timing(
        duration, sample_rate=sample_rate, control_rate=control_rate, integrator=integrator, step=step, plant=plant
    )
    if not (math.isfinite(tolerance) and 0.0 < tolerance < 1e-1):
        raise ParameterError("tolerance", tolerance, "in (0, 0.1)")
    q_begin = np.array(q_start, dtype=float)
    if q_begin.shape != (3,) or not np.all(np.isfinite(q_begin)):
        raise ParameterError("q_start", q_begin.tolist(), "three finite angles [rad]")
    if x0 is None:
        s0 = cplant.unloaded.actuator_from_joint(q_begin)
        x0, u_eq = compiled_equilibrium(cplant, s0)
    if u_eq is None:
        raise UsageError("u_eq", None, "the equilibrium commands (3,) with x0")
    x_start = np.array(x0, dtype=float)
    u0 = np.array(u_eq, dtype=float)
    if x_start.shape != (N_STATE,) or u0.shape != (3,):
        raise InputShapeError("x0", x_start.shape, f"({N_STATE},) with u_eq (3,)")
    sensor_set = sensors if sensors is not None else AngleSensors()
    kp = cplant.controller_parameters(None if open_loop else controller, sensor_set)
    if open_loop:
        cmds = _command_rows(valve_commands, grid)
        noise = np.zeros(0)
    else:
        cmds = np.zeros((0, 3))
        noise = sensor_noise(sensor_set, 1 + len(grid.control_times))
    ref = _reference_rows(reference, grid)
    irun, frun, atol = _run_settings(grid, integrator, tolerance, open_loop)
    n_rec = grid.n_records
    rec_k = np.zeros(n_rec, dtype=np.int64)
    rec_x = np.zeros((n_rec, N_STATE))
    rec_cmd = np.zeros((n_rec, 3))
    rec_aux = np.zeros((n_rec, N_AUX))
    stats = np.zeros(N_STATUS, dtype=np.int64)
    fstats = np.zeros(N_FSTATUS)
    err_state = np.zeros(N_STATE)
    entry("run")(
        *cplant._args(), cplant.params, cplant.ints, kp, x_start, u0, q_begin, ref, cmds, noise, irun, frun, atol,
        rec_k, rec_x, rec_cmd, rec_aux, stats, fstats, err_state,
    )  # fmt: skip
    wall = time.perf_counter() - wall0
    code = int(stats[ST_CODE])
    if code != OK:
        raise _run_error(cplant, code, float(fstats[FS_TIME]), err_state, float(fstats[FS_INFO]))
    out = _results(cplant, grid, ref, rec_k, rec_x, rec_cmd, rec_aux, stats, fstats)
    out["wall_time"] = wall
    out["stats"] = {"steps": int(stats[ST_STEPS]), "rejected": int(stats[ST_REJECTED]), "rhs": int(stats[ST_RHS])}
    return out


def _run_settings(
    grid: Timing, integrator: str, tolerance: float, open_loop: bool
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The compiled core's run settings: ints (``R_*``), floats (``RF_*``) and the per-state absolute tolerances."""
    irun = np.zeros(N_RUN_INTS, dtype=np.int64)
    irun[R_N_BASE], irun[R_PER_CONTROL], irun[R_PER_SAMPLE] = grid.n_base, grid.per_control, grid.per_sample
    irun[R_INTEGRATOR] = 0 if integrator == "dopri5" else 1
    irun[R_N_SUB] = grid.n_sub
    irun[R_OPEN_LOOP] = 1 if open_loop else 0
    frun = np.zeros(N_RUN_FLOATS)
    frun[RF_BASE], frun[RF_TOLERANCE], frun[RF_H0], frun[RF_H_MAX] = grid.base, tolerance, grid.h0, grid.h_max
    atol = np.ascontiguousarray(tolerance * STATE_SCALES, dtype=float)
    return irun, frun, atol


# --- batches ------------------------------------------------------------------------------------------------
@dataclasses.dataclass
class BatchResult:
    """Per-run results of :func:`run_batch` (row r is run r).

    Attributes:
        status: (N,) error code per run (0: finished; see :data:`ERROR_MESSAGES`).
        error_time: (N,) time of a failure [s] (the end time for finished runs).
        final_q: (N, 3) joint angles at the end [rad].
        final_qd: (N, 3) joint rates at the end [rad/s].
        max_error: (N, 3) peak |q_ref − q| over the records [rad].
        rms_error: (N, 3) RMS of q_ref − q over the records [rad].
        peak_force: (N, 3) peak |actuator force| [N, N, N.m].
        x0: (N, N_STATE) the initial (equilibrium) states.
        steps: (N,) accepted steps. rejected: (N,) rejected steps. rhs: (N,) rhs calls.
        cavitation_events: (N, 7) entries into the vapour floor per node (PRESSURE_NAMES).
        min_pressure: (N, 7) lowest pressure per node [Pa].
        t: (n_records,) record times [s].
        q: (N, n_records, 3) joint angles [rad], if records were kept (else None).
        states: (N, n_records, N_STATE) states, if kept.
        commands: (N, n_records, 3) valve commands, if kept.
        channels: (N, n_records, N_AUX) algebraic channels (``A_*`` offsets), if kept.
        wall_time: Wall time of the compiled batch [s] (setup excluded: see setup_time).
        setup_time: Wall time of the Python packing and reference sampling [s].
    """

    status: np.ndarray
    error_time: np.ndarray
    final_q: np.ndarray
    final_qd: np.ndarray
    max_error: np.ndarray
    rms_error: np.ndarray
    peak_force: np.ndarray
    x0: np.ndarray
    steps: np.ndarray
    rejected: np.ndarray
    rhs: np.ndarray
    cavitation_events: np.ndarray
    min_pressure: np.ndarray
    t: np.ndarray
    q: np.ndarray | None
    states: np.ndarray | None
    commands: np.ndarray | None
    channels: np.ndarray | None
    wall_time: float
    setup_time: float

    @property
    def ok(self) -> np.ndarray:
        """(N,) True where the run finished."""
        return self.status == OK

    def messages(self) -> list[str | None]:
        """One message per run: None if it finished, else what went wrong and when."""
        out: list[str | None] = []
        for code, t in zip(self.status.tolist(), self.error_time.tolist(), strict=True):
            out.append(None if code == OK else f"t = {t:.6f} s: {ERROR_MESSAGES.get(code, f'error {code}')}")
        return out


def _copy_model(cm: fast.CompiledModel) -> fast.CompiledModel:
    """A CompiledModel with its own copies of the arrays."""
    fields: dict[str, Any] = {f: np.copy(v) if isinstance(v, np.ndarray) else v for f, v in cm._asdict().items()}
    return fast.CompiledModel(**fields)


def _three_gains(value: Any, name: str) -> tuple[PIDGains, PIDGains, PIDGains]:
    if isinstance(value, PIDGains):
        return (value, value, value)
    items = tuple(value)
    if len(items) != 3 or not all(isinstance(g, PIDGains) for g in items):
        raise UsageError(name, value, "a PIDGains or three (pitch, swing, roll)")
    return (items[0], items[1], items[2])


def _batch_count(n: int | None, **per_row: int | None) -> int:
    lengths = {k: v for k, v in per_row.items() if v is not None}
    if n is not None:
        lengths["n"] = n
    if len(set(lengths.values())) > 1:
        raise UsageError("run_batch", lengths, "per-row arguments of one common length")
    return next(iter(lengths.values())) if lengths else 1


def run_batch(
    wrist: Wrist,
    reference: Any,
    duration: float,
    *,
    n: int | None = None,
    hydraulics: HydraulicParameters | Sequence[HydraulicParameters] | None = None,
    payload: float | Sequence[float] | np.ndarray = 0.0,
    gains: Any = None,
    feedforward: bool = True,
    control_rate: float = 1000.0,
    sensors: AngleSensors | None = None,
    seeds: Sequence[int] | np.ndarray | None = None,
    f_tool: Any = None,
    q0: Any = None,
    sample_rate: float = 1000.0,
    integrator: str = "dopri5",
    tolerance: float = 1e-6,
    step: float | None = None,
    keep_records: bool = False,
    parallel: bool = True,
    threads: int | None = None,
) -> BatchResult:
    """N closed-loop runs of one wrist with different parameters, in one compiled kernel (rows over threads).

    Row r is what ``simulate(wrist, reference, duration, hydraulics=h[r],
    payload=m[r], controller=PIDController(wrist.with_payload(m[r]), h[r], g[r],
    control_rate, feedforward), sensors=AngleSensors(params, seed[r]), f_tool=f_tool,
    q0=q0[r])`` runs (its equilibrium start is solved in the kernel too, see
    :func:`compiled_equilibrium`). One compiled kernel serves every row: hydraulic
    constants, gains, payloads and sensors are data rows. The payload is a point mass
    at P added through the unit-payload kernel (see the module notes), so a payload
    sweep compiles nothing new. Rows are independent: with ``parallel`` they are shared
    among threads (the kernel releases the GIL).

    Args:
        wrist: The wrist without payload (with or without cylinder bodies).
        reference: A trajectory shared by all rows (or its samples, see :func:`run_compiled`).
        duration: Simulated time [s].
        n: Number of runs (default: the length of the per-row arguments, else 1).
        hydraulics: One circuit for all rows or one per row (default :func:`default_hydraulics`).
        payload: Payload at P [kg], one value or one per row.
        gains: (pitch, swing, roll) gains (or one PIDGains) for all rows, or a list of
            those, one per row (default: DEFAULT_GAINS).
        feedforward: Add the model feedforward (each row's uses its own payload and circuit).
        control_rate: Controller rate [Hz].
        sensors: Sensor channels (default: AngleSensors()) and, unless ``seeds``, their seed.
        seeds: Per-row sensor seeds (default: every row draws the same noise sequence).
        f_tool: Constant force (3,) [N] or wrench (6,) at P for every row, or None.
        q0: Initial joint angles (3,) or (N, 3) [rad] (default: the reference at t = 0).
        sample_rate: Record rate [Hz] (also the rate of the error statistics).
        integrator: ``"dopri5"`` or ``"rk4"``.
        tolerance: dopri5 relative tolerance.
        step: dopri5 largest step or RK4 step [s] (RK4 default: the first row's stability step).
        keep_records: Keep every row's records (N × n_records × N_STATE floats).
        parallel: Share the rows among threads (False: one after the other in this thread).
        threads: Number of threads (default: the machine's CPU count).

    Returns:
        The per-run arrays. A failed row has a non-zero status (no exception is raised).

    Raises:
        ParameterError: On inconsistent arguments or a wrist the engine does not support.
    """
    from ..hydraulics.system import default_hydraulics
    from .plant import Plant

    setup0 = time.perf_counter()
    hyd_rows = list(hydraulics) if hydraulics is not None and not isinstance(hydraulics, HydraulicParameters) else None
    base_hyd = hydraulics if isinstance(hydraulics, HydraulicParameters) else default_hydraulics()
    pay = np.atleast_1d(np.asarray(payload, dtype=float))
    per_row_gains = isinstance(gains, list) and len(gains) > 0 and not isinstance(gains[0], PIDGains)
    gain_rows = [_three_gains(g, "gains") for g in gains] if per_row_gains else None
    shared_gains = _three_gains(gains, "gains") if gains is not None and not per_row_gains else DEFAULT_GAINS
    seed_rows = None if seeds is None else [int(s) for s in np.asarray(seeds).ravel()]
    q0_arr = None if q0 is None else np.asarray(q0, dtype=float)
    count = _batch_count(
        n,
        hydraulics=None if hyd_rows is None else len(hyd_rows),
        payload=pay.size if pay.size > 1 else None,
        gains=None if gain_rows is None else len(gain_rows),
        seeds=None if seed_rows is None else len(seed_rows),
        q0=q0_arr.shape[0] if q0_arr is not None and q0_arr.ndim == 2 else None,
    )
    if not (math.isfinite(tolerance) and 0.0 < tolerance < 1e-1):
        raise ParameterError("tolerance", tolerance, "in (0, 0.1)")
    if np.any(pay < 0.0) or not np.all(np.isfinite(pay)):
        raise ParameterError("payload", pay.tolist(), "finite and >= 0 [kg]")
    kernels = _kernels(wrist)
    first_plant = None
    if integrator == "rk4" and step is None:
        first = hyd_rows[0] if hyd_rows is not None else base_hyd
        first_plant = Plant(wrist.with_payload(float(pay[0])) if pay[0] > 0.0 else wrist, first)
    grid = timing(
        duration,
        sample_rate=sample_rate,
        control_rate=control_rate,
        integrator=integrator,
        step=step,
        plant=first_plant,
    )
    ref = _reference_rows(reference, grid)
    if q0_arr is None:
        q_start = np.tile(ref[0, 0:3], (count, 1))
    else:
        q_start = np.array(np.broadcast_to(q0_arr, (count, 3)), dtype=float)
    s0_rows = np.empty((count, 3))
    starts: dict[bytes, np.ndarray] = {}
    for r in range(count):
        key = q_start[r].tobytes()
        if key not in starts:
            starts[key] = wrist.actuator_from_joint(wrist.check_configuration(q_start[r], strict=True))
        s0_rows[r] = starts[key]
    base_sensors = sensors if sensors is not None else AngleSensors()
    prows = np.empty((count, N_PLANT_PARAMETERS))
    krows = np.empty((count, N_CONTROL_PARAMETERS))
    plant_rows: dict[tuple[int, float], np.ndarray] = {}
    for r in range(count):
        h = hyd_rows[r] if hyd_rows is not None else base_hyd
        m = float(pay[r] if pay.size > 1 else pay[0])
        if (id(h), m) not in plant_rows:
            plant_rows[(id(h), m)] = pack_plant(wrist, h, f_tool, m)
        prows[r] = plant_rows[(id(h), m)]
        krows[r] = pack_controller(
            gain_rows[r] if gain_rows is not None else shared_gains,
            feedforward=feedforward,
            hydraulics=h,
            wrist=wrist,
            payload=m,
            sensors=base_sensors,
        )
    n_measure = 1 + len(grid.control_times)
    if seed_rows is not None:
        noise = np.array([sensor_noise(AngleSensors(base_sensors.params, s), n_measure) for s in seed_rows])
        noise = noise.reshape(count, -1)
    else:
        noise = sensor_noise(base_sensors, n_measure).reshape(1, -1)
    irun, frun, atol = _run_settings(grid, integrator, tolerance, open_loop=False)
    n_rec = grid.n_records
    kept = count if keep_records else 0
    rec_k = np.zeros((count, n_rec), dtype=np.int64)
    rec_x = np.zeros((kept, n_rec, N_STATE))
    rec_cmd = np.zeros((kept, n_rec, 3))
    rec_aux = np.zeros((kept, n_rec, N_AUX))
    stats = np.zeros((count, N_STATUS), dtype=np.int64)
    fstats = np.zeros((count, N_FSTATUS))
    x0s = np.zeros((count, N_STATE))
    errs = np.zeros((count, N_STATE))
    summary = np.zeros((count, N_SUMMARY))
    cmds = np.zeros((0, 3))
    kernel, run, equilibrium = entry("batch"), entry("run"), entry("equilibrium")
    n_threads = max(1, min(count, threads if threads is not None else (os.cpu_count() or 1))) if parallel else 1
    per_row_in = (prows, krows, s0_rows, q_start)
    per_row_out = (rec_k, rec_x, rec_cmd, rec_aux, stats, fstats, x0s, errs, summary)
    shared = (ref, cmds, noise, irun, frun, atol)
    # Threads must not share arrays: every array a compiled call touches has its reference
    # count updated (atomically) on entry and exit, and two cores updating the same counter
    # serialise. So each thread gets its own copies of everything, results are copied back.
    bounds = np.linspace(0, count, n_threads + 1).astype(int).tolist()
    chunks = []
    for a, b in itertools.pairwise(bounds):
        model = _copy_model(kernels.model)
        rows_in = [np.array(v[a:b]) for v in per_row_in]
        rows_out = [np.array(v[a:b]) if len(v) else np.array(v) for v in per_row_out]
        common = [np.array(v) for v in shared]
        if noise.shape[0] > 1:
            common[2] = np.array(noise[a:b])
        chunk_args = (
            run, equilibrium, 0, b - a, kernels.dynamics, kernels.payload_dynamics, kernels.frame_jacobian, model,
            rows_in[0], np.array(kernels.ints), rows_in[1], rows_in[2], rows_in[3], *common, keep_records, *rows_out,
        )  # fmt: skip
        chunks.append((a, b, chunk_args, rows_out))
    setup = time.perf_counter() - setup0
    wall0 = time.perf_counter()
    if n_threads == 1:
        kernel(*chunks[0][2])
    else:
        with ThreadPoolExecutor(n_threads) as pool:
            list(pool.map(lambda chunk: kernel(*chunk[2]), chunks))
    for a, b, _, rows_out in chunks:
        for full, part in zip(per_row_out, rows_out, strict=True):
            if len(full):
                full[a:b] = part
    wall = time.perf_counter() - wall0
    return BatchResult(
        status=stats[:, ST_CODE].copy(),
        error_time=fstats[:, FS_TIME].copy(),
        final_q=summary[:, 0:3].copy(),
        final_qd=summary[:, 9:12].copy(),
        max_error=summary[:, 3:6].copy(),
        rms_error=summary[:, 6:9].copy(),
        peak_force=summary[:, 12:15].copy(),
        x0=x0s,
        steps=stats[:, ST_STEPS].copy(),
        rejected=stats[:, ST_REJECTED].copy(),
        rhs=stats[:, ST_RHS].copy(),
        cavitation_events=stats[:, ST_CAVITATION : ST_CAVITATION + 7].copy(),
        min_pressure=fstats[:, FS_P_MIN : FS_P_MIN + 7].copy(),
        t=np.arange(n_rec) * grid.per_sample * grid.base,
        q=rec_aux[:, :, A_Q : A_Q + 3].copy() if keep_records else None,
        states=rec_x if keep_records else None,
        commands=rec_cmd if keep_records else None,
        channels=rec_aux if keep_records else None,
        wall_time=wall,
        setup_time=setup,
    )


def benchmark(
    *,
    duration: float = 10.0,
    payload: float = 10.0,
    tolerances: Sequence[float] = (1e-6, 1e-5, 1e-4),
    reference_tolerance: float = 1e-9,
    batch_size: int = 1000,
    batch_duration: float = 0.2,
    sequential_sample: int = 50,
    python_duration: float = 0.2,
    repeat: int = 3,
) -> dict[str, Any]:
    """Measure the engine (for reports, not asserts): real-time factors, accuracy, batch throughput.

    The maneuver is a three-axis sine (α 10 ± 15°, β −5 ± 10°, γ ± 60° at 0.5, 0.7 and
    0.4 Hz) with a payload at P, the default circuit, PIDController with feedforward at
    1 kHz and the default (quantised, noisy) sensors; the accuracy is also measured
    with ideal sensors, where quantisation cannot flip a measurement.

    Args:
        duration: Length of the maneuver [s].
        payload: Payload [kg].
        tolerances: dopri5 tolerances to time.
        reference_tolerance: Tolerance of the accuracy reference.
        batch_size: N of the batch.
        batch_duration: Length of each batch run [s].
        sequential_sample: Sequential runs actually timed (the rest extrapolated).
        python_duration: Length of the Python-engine run that is timed and scaled [s].
        repeat: Best of this many timings.

    Returns:
        Name → number (seconds, factors, radians) or nested dicts.
    """
    import wristdyn

    from ..hydraulics.system import default_hydraulics
    from ..trajectory import Sine
    from .plant import Plant
    from .simulation import equilibrium_state, simulate

    out: dict[str, Any] = {"load_or_compile": warmup()}
    wrist = wristdyn.load()
    hyd = default_hydraulics()
    loaded = wrist.with_payload(payload)
    maneuver = Sine(
        center=np.radians([10.0, -5.0, 0.0]),
        amplitude=np.radians([15.0, 10.0, 60.0]),
        frequency=np.array([0.5, 0.7, 0.4]),
    )
    plant = Plant(loaded, hyd)
    cplant = CompiledPlant(plant, unloaded=wrist, payload=payload)
    q_start = maneuver.sample(0.0).q
    x0, u_eq = equilibrium_state(plant, wrist.actuator_from_joint(q_start))
    controller = PIDController(loaded, hyd, feedforward=True)
    start = time.perf_counter()
    ref = sample_reference(maneuver, timing(duration).times)
    out["reference_sampling"] = time.perf_counter() - start
    for label, sensors in (("sensors", AngleSensors()), ("ideal_sensors", AngleSensors.ideal())):
        exact = run_compiled(
            cplant, x0, u_eq, q_start, ref, duration, controller=controller, sensors=sensors,
            tolerance=reference_tolerance,
        )  # fmt: skip
        rows = {}
        for tol in tolerances:
            best = math.inf
            for _ in range(repeat):
                run = run_compiled(
                    cplant, x0, u_eq, q_start, ref, duration, controller=controller, sensors=sensors, tolerance=tol
                )
                best = min(best, run["wall_time"])
            rows[tol] = {
                "real_time_factor": duration / best,
                "wall_time": best,
                "max_dq_vs_reference": float(np.max(np.abs(run["q"] - exact["q"]))),
                **run["stats"],
            }
        out[label] = rows
    # Batch of payloads vs the same runs one by one.
    payloads = np.linspace(0.0, 12.0, batch_size)
    timings = {}
    for parallel in (True, False):
        best = math.inf
        for _ in range(repeat):
            batch = run_batch(wrist, maneuver, batch_duration, payload=payloads, parallel=parallel)
            best = min(best, batch.wall_time + batch.setup_time)
        timings["batch_threads" if parallel else "batch_one_thread"] = best
    picks = np.linspace(0, batch_size - 1, sequential_sample).astype(int)
    start = time.perf_counter()
    for m in payloads[picks]:
        w_m = wrist.with_payload(float(m)) if m > 0.0 else wrist
        p_m = Plant(w_m, hyd)
        c_m = CompiledPlant(p_m, unloaded=wrist, payload=float(m))
        x_m, u_m = equilibrium_state(p_m, wrist.actuator_from_joint(q_start))
        run_compiled(
            c_m, x_m, u_m, q_start, maneuver, batch_duration, controller=PIDController(w_m, hyd, feedforward=True)
        )
    timings["sequential_compiled"] = (time.perf_counter() - start) / sequential_sample * batch_size
    start = time.perf_counter()
    simulate(wrist, maneuver, python_duration, payload=payload)
    timings["sequential_python_engine"] = (time.perf_counter() - start) * batch_duration / python_duration * batch_size
    out["batch"] = {
        "n": batch_size,
        "duration": batch_duration,
        **timings,
        "speedup_vs_sequential_compiled": timings["sequential_compiled"] / timings["batch_threads"],
        "speedup_vs_sequential_python": timings["sequential_python_engine"] / timings["batch_threads"],
    }
    return out


def _main() -> None:  # pragma: no cover - manual benchmark
    import json

    from wristdyn.sim import compiled

    print(json.dumps(compiled.benchmark(), indent=1, default=str))


if __name__ == "__main__":  # pragma: no cover
    _main()


__all__ = [
    "ERROR_MESSAGES",
    "N_AUX",
    "N_CONTROL_PARAMETERS",
    "N_PLANT_PARAMETERS",
    "OUTPUT_NAMES",
    "STATE_NAMES",
    "BatchResult",
    "CompiledPlant",
    "DriverContext",
    "DriverRecords",
    "DriverRun",
    "DriverState",
    "Timing",
    "benchmark",
    "compiled_equilibrium",
    "controller_sequence",
    "entry",
    "measure_sequence",
    "pack_controller",
    "pack_plant",
    "run_batch",
    "run_compiled",
    "sample_reference",
    "sensor_noise",
    "timing",
    "unsupported_reason",
    "warmup",
]

"""The compiled mechanics (Plant.mechanics's helpers): work buffers, coordinates, M_s, b_s, loads, solves.

Actuator coordinates, the rigid-body terms M_s and b_s from the generated kernels (payload included), the
external loads, the required forces at rest and the small symmetric positive-definite solves.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from ..linkage.compiled_linkage import linkage_unchecked
from ..model import compiled_dynamics as fast
from .engine_cache import _flat, _jit
from .packing import (
    AC_BARREL_Q,
    AC_BARREL_V,
    AC_KIND,
    AC_LINKAGE,
    AC_Q,
    AC_ROD_V,
    AC_V,
    C_ANGLE_MAX,
    C_ANGLE_MIN,
    C_C,
    C_CHI0,
    C_D,
    C_DDCC,
    C_L,
    C_PHI0,
    C_SIGN,
    C_STROKE,
    C_TWO_DC,
    G_F_TOOL,
    G_F_TOOL_SIZE,
    G_F_TOOL_SLOPE,
    G_HAS_DISTURBANCE,
    G_LOAD_T0,
    G_PAYLOAD,
    I_ACTUATOR,
    I_AXES,
    I_KERNEL_CONSTANTS,
    I_N_ACTUATORS,
    I_N_KERNEL_CONSTANTS,
    I_NQ,
    I_NV,
    KIND_CONTINUOUS,
    KIND_LINKAGE,
    N_ACTUATOR_INTS,
)


# --- scalar models (Plant.rhs's helpers) ------------------------------------------------------
@_flat
def _copy(dst: np.ndarray, src: np.ndarray) -> None:
    """dst[:] = src without numba's runtime (a slice assignment may allocate)."""
    for m in range(src.shape[0]):
        dst[m] = src[m]


@_flat
def _linkage(p: np.ndarray, o: int, x: float) -> tuple[float, float, float, float, float, float]:
    """TriangleLinkage.unchecked of the linkage block at offset o of the float row (an actuator's ``AC_LINKAGE``)."""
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
def _make_work(p: np.ndarray, ip: np.ndarray) -> _Work:
    """The work buffers of a run; y holds the kernels' model numbers (the float row's tail) past the root block."""
    nq, nv, n = ip[I_NQ], ip[I_NV], ip[I_N_ACTUATORS]
    at = nq + fast.root_tail_length(n)  # past nq: a moving root's inputs and outputs (base_motion.py)
    y = np.zeros(at + ip[I_N_KERNEL_CONSTANTS])
    for k in range(ip[I_N_KERNEL_CONSTANTS]):
        y[at + k] = p[ip[I_KERNEL_CONSTANTS] + k]
    big_s = np.zeros((nv, n))
    for k in range(n):
        b = I_ACTUATOR + k * N_ACTUATOR_INTS
        if ip[b + AC_KIND] == KIND_CONTINUOUS:
            big_s[ip[b + AC_V], k] = 1.0
        if ip[b + AC_ROD_V] >= 0:
            big_s[ip[b + AC_ROD_V], k] = 1.0
    return _Work(
        y,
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
            co = ip[b + AC_LINKAGE]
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
    damping = ip[I_AXES]  # the damping (n), the disturbance (n) and its slope (n) follow each other
    dt = t - p[G_LOAD_T0]
    disturbed = p[G_HAS_DISTURBANCE] != 0.0
    damping_power = 0.0
    for k in range(n):
        ratio = big_s[ip[I_ACTUATOR + k * N_ACTUATOR_INTS + AC_V], k]
        v = ratio * sd[k]
        vec[W_QD, k] = v
        b = p[damping + k]
        tau = -b * v
        damping_power += b * (v * v)
        if disturbed:
            tau += p[damping + n + k] + dt * p[damping + 2 * n + k]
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

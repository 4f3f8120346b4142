"""A moving base on the compiled plant: the per-period base motion, the carrier's power and the world energies.

The wrist's root Σ0 rides on a carrier whose motion ``base_motion(t) -> (world_T_base (4, 4), v0 (6,),
a0 (6,))`` (Σ0's spatial velocity and acceleration in its own axes about its origin, Pinocchio LOCAL, as
:meth:`wristdyn.MountedWrist.base_motion` gives them; then a0 = dv0/dt) is called from Python once per control
sample by the driver (:mod:`wristdyn.sim.driver`), never inside a period. Each sample gives three quantities
and their time derivatives, formed from the same sample (R0 the orientation of Σ0 in the world, p0 its origin,
g the world gravity, ω and v_lin the angular and linear parts of v0):

* v0, Σ0's spatial velocity (6) [m/s, rad/s], rate a0;
* g_b = R0ᵀ·g, the gravity in Σ0's axes (3) [m/s^2], rate g_b × ω (d(R0ᵀ)/dt = −[ω]×·R0ᵀ);
* g·p0 [m^2/s^2], rate g_b·v_lin (= g·(R0·v_lin) = g·dp0/dt).

Through each period [t_k, t_{k+1}] each is the **cubic Hermite** of its values and rates at both ends (exact
at the instants, with the sampled rates there; within the period off by at most T⁴/384·max|f⁗|, T the
control period), packed as the coefficients of a cubic in t − t_k into ``G_BASE`` (:mod:`wristdyn.sim.packing`).
The moving-root kernels take v0(t) and, as the root's acceleration, the **exact derivative** dv0/dt of that
cubic with the gravity folded in, dv0/dt − (g_b(t), 0); the world potential energy is −m·(g·p0)(t) − g_b(t)·h
(m the total mass, h its first moment in Σ0). The rhs (:func:`wristdyn.sim.rhs._rhs`) adds the carrier's power
on the wrist, v0·(f_bias + M_bw·S·s̈) (f_bias the spatial force the root exerts on the tree at s̈ = 0, M_bw·S
the force per unit s̈), to the external-work quadrature, as :class:`~wristdyn.sim.plant.Plant` does. The
records' kinetic and potential energies are in the world (``Plant.stored_energies(x, t)``). The pose itself
(R0, p0) enters only through g_b and g·p0.

So the root's acceleration is consistent with its velocity exactly, and the gravity's kinematic relations
(dg_b/dt = g_b × ω, d(g·p0)/dt = g_b·v_lin) hold exactly at the instants and to O(T³) inside a period, with
an error that vanishes at both ends: the energy balance closes to fourth order in T (its residual falls 16×
per halved T; on the UR5 swinging at 1 Hz it is 1.2e-12 relative at 1 kHz, the integrator's level, where
interpolating each quantity linearly gave 2.1e-6), and the motion agrees with the exact (Python engine) run
to fourth order too.

:func:`tool_load_in_base_axes` turns a tool load given in world axes into Σ0's axes through the carrier's
orientation (``simulate(..., f_tool_frame="world")``), for both engines.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from ..errors import SimulationError
from ..model import compiled_dynamics as fast
from .engine_cache import _flat
from .packing import (
    G_BASE_GRAVITY,
    G_BASE_HEIGHT,
    G_BASE_T0,
    G_BASE_VELOCITY,
    G_HAS_BASE,
    G_PAYLOAD,
    I_N_ACTUATORS,
    I_NQ,
    I_TOOL_FRAME,
)

BaseMotion = Callable[[float], Any]
"""t ↦ (world_T_base (4, 4) [m], v0 (6,) [m/s, rad/s], a0 (6,) [m/s^2, rad/s^2]) of Σ0 (Pinocchio LOCAL)."""

_BLOCKS = ((G_BASE_VELOCITY, 0, 6), (G_BASE_GRAVITY, 6, 3), (G_BASE_HEIGHT, 9, 1))
"""(offset in the packed row, offset in a sample, size) of each cubic; its four coefficient vectors follow."""
N_SAMPLE = 10
"""Values of one base sample (and of its rates): v0 (6), R0ᵀ·g (3), g·p0 (1)."""
_PACKED = np.array(
    [[offset + j * size + r for offset, _, size in _BLOCKS for r in range(size)] for j in range(4)], dtype=np.intp
)
"""Where coefficient j of sample value i goes in the packed row: _PACKED[j, i] (the sample's order is _BLOCKS')."""


# --- compiled: the rhs's and the records' side ---------------------------------------------------------
@_flat
def _cubic(p: np.ndarray, offset: int, size: int, r: int, dt: float) -> float:
    """Component r of the packed cubic at offset (``_BLOCKS``: size components) at dt [s] past its start."""
    c0, c1, c2, c3 = p[offset + r], p[offset + size + r], p[offset + 2 * size + r], p[offset + 3 * size + r]
    return c0 + dt * (c1 + dt * (c2 + dt * c3))


@_flat
def _base_inputs(p: np.ndarray, nq: int, y: np.ndarray, t: float) -> None:
    """v0(t) and dv0/dt − (R0ᵀ·g, 0) of the period's cubics into y's root inputs (``compiled_dynamics.ROOT_*``)."""
    dt = t - p[G_BASE_T0]
    o = G_BASE_VELOCITY
    for r in range(6):
        c1, c2, c3 = p[o + 6 + r], p[o + 12 + r], p[o + 18 + r]
        y[nq + fast.ROOT_VELOCITY + r] = p[o + r] + dt * (c1 + dt * (c2 + dt * c3))
        acceleration = c1 + dt * (2.0 * c2 + 3.0 * dt * c3)
        if r < 3:
            acceleration -= _cubic(p, G_BASE_GRAVITY, 3, r, dt)
        y[nq + fast.ROOT_ACCELERATION + r] = acceleration


@_flat
def _root_force(y: np.ndarray, o: int, n: int, r: int, sdd: np.ndarray, row: int) -> float:
    """Row r of one output slot's root force at the accelerations sdd[row, :n]: f_bias + M_bw·S·s̈."""
    f = y[o + fast.RO_FORCE + r]
    for c in range(n):
        f += y[o + fast.RO_COUPLING + r * n + c] * sdd[row, c]
    return f


@_flat
def _carrier_power(p: np.ndarray, ip: np.ndarray, y: np.ndarray, sdd: np.ndarray, row: int) -> float:
    """The carrier's power on the wrist [W], v0·(f_bias + M_bw·S·s̈), payload included, s̈ = sdd[row, :n].

    After the moving-root kernels ran on y (the tree's slot, and the unit payload's with a payload).
    """
    nq, n = ip[I_NQ], ip[I_N_ACTUATORS]
    payload = p[G_PAYLOAD]
    o = nq + fast.ROOT_INPUTS
    o_payload = o + fast.root_output_length(n)
    power = 0.0
    for r in range(6):
        f = _root_force(y, o, n, r, sdd, row)
        if payload != 0.0:
            f += payload * _root_force(y, o_payload, n, r, sdd, row)
        power += y[nq + fast.ROOT_VELOCITY + r] * f
    return power


@_flat
def _base_energies(
    p: np.ndarray, ip: np.ndarray, cm: fast.CompiledModel, data: fast.CompiledData, y: np.ndarray, t: float
) -> tuple[float, float]:
    """(kinetic, potential) energy in the world [J] at the last rhs call's y (data after forward_kinematics)."""
    nq, n = ip[I_NQ], ip[I_N_ACTUATORS]
    payload = p[G_PAYLOAD]
    o = nq + fast.ROOT_INPUTS + fast.RO_COUPLING + 6 * n
    kinetic = y[o]
    mass, h0, h1, h2 = fast.mass_moment_from_kinematics(cm, data)
    if payload != 0.0:
        kinetic += payload * y[o + fast.root_output_length(n)]
        tool = fast.frame_placement_from_kinematics(cm, data, ip[I_TOOL_FRAME])
        mass += payload
        h0, h1, h2 = h0 + payload * tool[0, 3], h1 + payload * tool[1, 3], h2 + payload * tool[2, 3]
    dt = t - p[G_BASE_T0]
    g0, g1, g2 = (
        _cubic(p, G_BASE_GRAVITY, 3, 0, dt),
        _cubic(p, G_BASE_GRAVITY, 3, 1, dt),
        _cubic(p, G_BASE_GRAVITY, 3, 2, dt),
    )
    height = _cubic(p, G_BASE_HEIGHT, 1, 0, dt)
    return kinetic, -mass * height - (g0 * h0 + g1 * h1 + g2 * h2)


# --- Python: sampling the carrier ---------------------------------------------------------------------
def base_sample(base_motion: BaseMotion, t: float, world_gravity: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One sample of the base at t: the values (N_SAMPLE,) v0, R0ᵀ·g, g·p0 and their rates a0, R0ᵀ·g × ω, R0ᵀ·g·v_lin.

    Args:
        base_motion: t ↦ (world_T_base, v0, a0) of Σ0 (Pinocchio LOCAL).
        t: Time [s].
        world_gravity: Gravity in the world (3,) [m/s^2].

    Returns:
        (values, rates): values in [m/s, rad/s], [m/s^2], [m^2/s^2]; rates the same per second.

    Raises:
        SimulationError: If base_motion returns anything but a finite pose (4, 4) and two (6,) vectors.
    """
    try:
        pose, velocity, acceleration = base_motion(t)
        pose = np.asarray(pose, dtype=float)
        v0, a0 = np.asarray(velocity, dtype=float), np.asarray(acceleration, dtype=float)
    except (TypeError, ValueError) as exc:
        raise SimulationError(f"base_motion returned a value that is not (pose, v, a) ({exc})", t, {}) from None
    if pose.shape != (4, 4) or v0.shape != (6,) or a0.shape != (6,):
        raise SimulationError("base_motion returned shapes other than (4, 4), (6,), (6,)", t, {})
    if not (np.all(np.isfinite(pose)) and np.all(np.isfinite(v0)) and np.all(np.isfinite(a0))):
        raise SimulationError("base_motion returned non-finite values", t, {})
    gx, gy, gz = (pose[:3, :3].T @ world_gravity).tolist()
    vx, vy, vz, wx, wy, wz = v0.tolist()
    height = float(world_gravity @ pose[:3, 3])
    values = np.array([vx, vy, vz, wx, wy, wz, gx, gy, gz, height])
    # R0ᵀ·g × ω and R0ᵀ·g·v_lin written out (np.cross costs more than the base_motion call's share here)
    turn = (gy * wz - gz * wy, gz * wx - gx * wz, gx * wy - gy * wx)
    rates = np.array([*a0.tolist(), *turn, gx * vx + gy * vy + gz * vz])
    return values, rates


def hermite_coefficients(
    start: tuple[np.ndarray, np.ndarray], end: tuple[np.ndarray, np.ndarray], period: float
) -> np.ndarray:
    """The cubic Hermite through (value, rate) at both ends of a period, as coefficients of 1, dt, dt², dt³.

    Args:
        start: (values, rates) at the period's start (rates per second).
        end: (values, rates) at its end, period [s] later.
        period: Length of the period T [s] (> 0).

    Returns:
        (4, N) coefficients c with f(dt) = c0 + c1·dt + c2·dt² + c3·dt³, f(0), f'(0), f(T), f'(T) the samples'.
    """
    (f0, d0), (f1, d1) = start, end
    out = np.empty((4, f0.shape[0]))
    out[0], out[1] = f0, d0
    secant = (f1 - f0) / period
    np.multiply(3.0 * secant - 2.0 * d0 - d1, 1.0 / period, out=out[2])
    np.multiply(d0 + d1 - 2.0 * secant, 1.0 / (period * period), out=out[3])
    return out


def pack_base(params: np.ndarray, t0: float, coefficients: np.ndarray) -> None:
    """Write a period's base cubics (4, N_SAMPLE) (:func:`hermite_coefficients`, from t0 [s]) into the packed row."""
    params[G_HAS_BASE] = 1.0
    params[G_BASE_T0] = t0
    params[_PACKED] = coefficients


class SampledBase:
    """The driver's sampler of a moving base: one base_motion call per control instant, cubic Hermite in between."""

    def __init__(self, params: np.ndarray, base_motion: BaseMotion, world_gravity: Any) -> None:
        """Sample the base at t = 0 and pack its first-order Taylor expansion there (the first period replaces it).

        Args:
            params: The packed plant row the compiled calls read.
            base_motion: t ↦ (world_T_base, v0, a0) of Σ0.
            world_gravity: Gravity in the world (3,) [m/s^2].
        """
        self.params = params
        self.base_motion = base_motion
        self.gravity = np.asarray(world_gravity, dtype=float)
        self.end = base_sample(base_motion, 0.0, self.gravity)
        values, rates = self.end
        pack_base(params, 0.0, np.stack([values, rates, np.zeros(N_SAMPLE), np.zeros(N_SAMPLE)]))

    def period(self, t0: float, t1: float) -> None:
        """Pack the period [t0, t1] [s]: the cubic Hermite from the previous end (t0) to base_motion(t1)."""
        last = base_sample(self.base_motion, t1, self.gravity)
        pack_base(self.params, t0, hermite_coefficients(self.end, last, t1 - t0))
        self.end = last


def memoised(base_motion: BaseMotion) -> BaseMotion:
    """base_motion remembering its last call: a tool load in world axes and the plant then share one call per t."""
    last: list[Any] = [math.nan, None]

    def motion(t: float) -> Any:
        if t != last[0]:
            last[1] = base_motion(t)
            last[0] = t
        return last[1]

    return motion


def tool_load_in_base_axes(f_tool: Any, base_motion: BaseMotion) -> Callable[[float], np.ndarray]:
    """A tool load (constant or t ↦ value) given in world axes, as t ↦ the same load in Σ0's axes (R0(t)ᵀ·f).

    A force (3,) is rotated, a wrench (6,) part by part (both still act at P).

    Args:
        f_tool: Force (3,) [N] or wrench (6,) [N, N.m] at P in world axes, or t ↦ one.
        base_motion: t ↦ (world_T_base, v0, a0) (best :func:`memoised`, shared with the plant).
    """
    constant = None if callable(f_tool) else np.asarray(f_tool, dtype=float)

    def load(t: float) -> np.ndarray:
        value = constant if constant is not None else np.asarray(f_tool(t), dtype=float)
        rotation = np.asarray(base_motion(t)[0], dtype=float)[:3, :3]
        if value.shape == (6,):
            return np.concatenate([rotation.T @ value[:3], rotation.T @ value[3:]])
        return rotation.T @ value

    return load


__all__ = [
    "N_SAMPLE",
    "SampledBase",
    "base_sample",
    "hermite_coefficients",
    "memoised",
    "pack_base",
    "tool_load_in_base_axes",
]

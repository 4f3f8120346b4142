"""A moving base on the compiled plant: the per-period base data, the carrier's power and the world energies.

The wrist's root Σ0 rides on a carrier whose motion ``base_motion(t) -> (world_T_base (4, 4), v0 (6,),
a0 (6,))`` (Σ0's spatial velocity and acceleration in its own axes about its origin, Pinocchio LOCAL, as
:meth:`wristdyn.MountedWrist.base_motion` gives them) is called from Python once per control sample by the
driver (:mod:`wristdyn.sim.driver`), never inside a period. From the samples at both ends of a period
[t_k, t_{k+1}] the driver writes, for each of

* v0, Σ0's spatial velocity (6) [m/s, rad/s],
* a0 − (R0ᵀ·g, 0), its spatial acceleration with the world gravity g folded in (6) [m/s^2, rad/s^2]
  (R0 the orientation of Σ0 in the world): what the moving-root kernels take as the root's acceleration,
* R0ᵀ·g, the gravity in Σ0's axes (3) [m/s^2], and g·p0 (p0 Σ0's origin in the world) [m^2/s^2], which the
  world potential energy −m·(g·p0) − (R0ᵀ·g)·h needs (m the total mass, h its first moment in Σ0),

the start value and the slope into the packed block ``G_BASE`` (:mod:`wristdyn.sim.packing`): each is
**interpolated linearly** through the period, exact at the control instants, as the driver's sampled loads
are. The rhs (:func:`wristdyn.sim.rhs._rhs`) evaluates the moving-root kernels at the interpolated v0 and
a0 − g and adds the carrier's power on the wrist, v0·(f_bias + M_bw·S·s̈) (f_bias the spatial force the
root exerts on the tree at s̈ = 0, M_bw·S the force per unit s̈), to the external-work quadrature, as
:class:`~wristdyn.sim.plant.Plant` does. The records' kinetic and potential energies are in the world
(``Plant.stored_energies(x, t)``). The pose itself (R0, p0) enters only through R0ᵀ·g and g·p0.

Interpolating v0 and a0 separately is consistent to second order: a0 differs from dv0/dt of the
interpolant by O(T) with zero mean over the period, so both the motion and the energy balance agree with
the exact (Python engine) run to O(T²), T the control period.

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
    G_BASE_ACCELERATION,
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

_BLOCKS = ((G_BASE_VELOCITY, 0, 6), (G_BASE_ACCELERATION, 6, 6), (G_BASE_GRAVITY, 12, 3), (G_BASE_HEIGHT, 15, 1))
"""(offset in the packed row, offset in a sample, size) of each interpolated quantity; its slope follows it."""
N_SAMPLE = 16
"""Values of one base sample: v0 (6), a0 − (R0ᵀ·g, 0) (6), R0ᵀ·g (3), g·p0 (1)."""


# --- compiled: the rhs's and the records' side ---------------------------------------------------------
@_flat
def _base_inputs(p: np.ndarray, nq: int, y: np.ndarray, t: float) -> None:
    """The interpolated v0(t) and a0(t) − g into y's root inputs (``compiled_dynamics.ROOT_*``)."""
    dt = t - p[G_BASE_T0]
    for r in range(6):
        y[nq + fast.ROOT_VELOCITY + r] = p[G_BASE_VELOCITY + r] + dt * p[G_BASE_VELOCITY + 6 + r]
        y[nq + fast.ROOT_ACCELERATION + r] = p[G_BASE_ACCELERATION + r] + dt * p[G_BASE_ACCELERATION + 6 + r]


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
    g = G_BASE_GRAVITY
    g0, g1, g2 = p[g] + dt * p[g + 3], p[g + 1] + dt * p[g + 4], p[g + 2] + dt * p[g + 5]
    height = p[G_BASE_HEIGHT] + dt * p[G_BASE_HEIGHT + 1]
    return kinetic, -mass * height - (g0 * h0 + g1 * h1 + g2 * h2)


# --- Python: sampling the carrier ---------------------------------------------------------------------
def base_sample(base_motion: BaseMotion, t: float, world_gravity: np.ndarray) -> np.ndarray:
    """One sample (N_SAMPLE,) of the base data at t: v0, a0 − (R0ᵀ·g, 0), R0ᵀ·g, g·p0.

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
    g_base = pose[:3, :3].T @ world_gravity
    out = np.empty(N_SAMPLE)
    out[0:6] = v0
    out[6:9] = a0[:3] - g_base
    out[9:12] = a0[3:]
    out[12:15] = g_base
    out[15] = float(world_gravity @ pose[:3, 3])
    return out


def pack_base(params: np.ndarray, t0: float, start: np.ndarray, slope: np.ndarray) -> None:
    """Write a period's base data (start values at t0 [s] and slopes per second) into the packed row."""
    params[G_HAS_BASE] = 1.0
    params[G_BASE_T0] = t0
    for offset, at, size in _BLOCKS:
        params[offset : offset + size] = start[at : at + size]
        params[offset + size : offset + 2 * size] = slope[at : at + size]


class SampledBase:
    """The driver's sampler of a moving base: one base_motion call per control instant, linear in between."""

    def __init__(self, params: np.ndarray, base_motion: BaseMotion, world_gravity: Any) -> None:
        """Sample the base at t = 0 and pack it as constant (the first period then packs its slope).

        Args:
            params: The packed plant row the compiled calls read.
            base_motion: t ↦ (world_T_base, v0, a0) of Σ0.
            world_gravity: Gravity in the world (3,) [m/s^2].
        """
        self.params = params
        self.base_motion = base_motion
        self.gravity = np.asarray(world_gravity, dtype=float)
        self.end = base_sample(base_motion, 0.0, self.gravity)
        pack_base(params, 0.0, self.end, np.zeros(N_SAMPLE))

    def period(self, t0: float, t1: float) -> None:
        """Pack the period [t0, t1] [s]: start at the previous end (t0), slope to base_motion(t1)."""
        first = self.end
        last = base_sample(self.base_motion, t1, self.gravity)
        pack_base(self.params, t0, first, (last - first) / (t1 - t0))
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


__all__ = ["N_SAMPLE", "SampledBase", "base_sample", "memoised", "pack_base", "tool_load_in_base_axes"]

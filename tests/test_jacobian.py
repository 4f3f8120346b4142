"""The plant's Jacobian (wristdyn.sim.jacobian) against central differences of Plant.rhs.

At seeded random states about the static equilibrium of random poses (rates of both signs, pressures
±10 %, spools off their equilibrium) of every configuration the tests use (the default wrist, a
payload with a constant tool force and with a tool wrench, a solenoid valve, an accumulator,
lossless hydraulics, entrained air, a wrist without cylinder bodies), each column of
∂f/∂x and ∂f/∂u equals a central difference of :meth:`wristdyn.sim.plant.Plant.rhs` (step 1e-6
scaled per entry) to :data:`RTOL` of that column's norm, per block of rows (strokes, rates, the
circuit's rows). The linkage's third derivatives, which ∂(Ṡ·ṡ)/∂s needs, are checked the same way.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from conftest import random_plant_state

import wristdyn
from wristdyn.errors import UsageError
from wristdyn.hydraulics import Accumulator, Fluid, SolenoidValve, default_hydraulics
from wristdyn.hydraulics.system import HydraulicParameters
from wristdyn.sim.jacobian import mechanics_jacobian, plant_jacobian, tool_input_jacobian
from wristdyn.sim.plant import Plant
from wristdyn.sim.simulation import equilibrium_state
from wristdyn.state import N_CORE

SEED = 20261223
RTOL = 1e-5
"""Largest difference between the analytic and the finite-difference column, over its norm (per row block)."""
STEP = 1e-6
"""Finite-difference step, relative to max(|x_j|, the entry's floor)."""
STATES = 4
"""Random states per configuration."""
NOISE = 100.0
"""Rounding allowance of a central difference, in units of ε·|f|/h (see :func:`_assert_columns_match`)."""
FLOORS = np.array([1e-2] * 6 + [1.0] * 7 + [0.1] * 3 + [10.0] * 3)
"""The scale below which each core entry's step stops shrinking: s, ṡ; z; u; u̇."""
BLOCKS = (slice(0, 3), slice(3, 6), slice(6, N_CORE))
"""Row blocks: strokes (ṡ), rates (s̈), the circuit's rows."""
TOOL_FORCE = np.array([25.0, -15.0, 40.0])
"""A constant tool force at P in Σ0's axes [N]."""


def _steps(x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The difference steps: STEP·max(|x_j|, floor_j) per core state entry, STEP·max(|u_j|, 0.1) per command."""
    return STEP * np.maximum(np.abs(x[:N_CORE]), FLOORS), STEP * np.maximum(np.abs(u), 0.1)


def _differences(plant: Plant, x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Central differences of Plant.rhs's core rows in every core state entry and every command."""
    step_x, step_u = _steps(x, u)
    a_fd, b_fd = np.zeros((N_CORE, N_CORE)), np.zeros((N_CORE, 3))
    for j in range(N_CORE):
        up, down = x.copy(), x.copy()
        up[j] += step_x[j]
        down[j] -= step_x[j]
        a_fd[:, j] = (plant.rhs(0.0, up, u)[:N_CORE] - plant.rhs(0.0, down, u)[:N_CORE]) / (2.0 * step_x[j])
    for j in range(3):
        up, down = u.copy(), u.copy()
        up[j] += step_u[j]
        down[j] -= step_u[j]
        b_fd[:, j] = (plant.rhs(0.0, x, up)[:N_CORE] - plant.rhs(0.0, x, down)[:N_CORE]) / (2.0 * step_u[j])
    return a_fd, b_fd


def _assert_columns_match(
    analytic: np.ndarray, numeric: np.ndarray, value: np.ndarray, steps: np.ndarray, what: str
) -> None:
    """Each column, per row block: max |analytic − numeric| ≤ RTOL·‖numeric‖ + the difference's rounding.

    The rounding of a central difference of a row block whose values are f is about ε·|f|/h; NOISE·ε·max|f|/h
    is allowed on top (it matters only for a column far smaller than its rows' values: the roll rate's
    weak coupling into the cylinders' accelerations).
    """
    for block in BLOCKS:
        magnitude = float(np.max(np.abs(value[block])))
        for j in range(analytic.shape[1]):
            a, f = analytic[block, j], numeric[block, j]
            error = float(np.max(np.abs(a - f)))
            rounding = NOISE * np.finfo(float).eps * magnitude / steps[j]
            assert error <= RTOL * float(np.linalg.norm(f)) + rounding, (what, block, j, a, f)


def _check(plant: Plant, seed: int) -> None:
    """plant_jacobian against differences at STATES random states."""
    rng = np.random.default_rng(seed)
    for k in range(STATES):
        x, u = random_plant_state(rng, plant)
        a_mat, b_mat = plant_jacobian(plant, 0.0, x, u)
        a_fd, b_fd = _differences(plant, x, u)
        value = plant.rhs(0.0, x, u)[:N_CORE]
        step_x, step_u = _steps(x, u)
        _assert_columns_match(a_mat, a_fd, value, step_x, f"A, state {k}")
        _assert_columns_match(b_mat, b_fd, value, step_u, f"B, state {k}")


def _valves(h: HydraulicParameters, **changes: float) -> HydraulicParameters:
    """The parameters h with every servo valve's fields changed."""
    return dataclasses.replace(
        h,
        pitch_valve=dataclasses.replace(h.pitch_valve, **changes),
        swing_valve=dataclasses.replace(h.swing_valve, **changes),
        roll_valve=dataclasses.replace(h.roll_valve, **changes),
    )


def test_default_plant_jacobian_matches_differences(wrist: wristdyn.Wrist) -> None:
    """The default wrist and circuit: every column of A and B matches central differences of Plant.rhs."""
    _check(Plant(wrist, default_hydraulics()), SEED)


def test_payload_and_tool_force_jacobian_matches_differences(wrist: wristdyn.Wrist) -> None:
    """A 7 kg payload with a constant tool force, then a tool wrench: the load's configuration partials."""
    _check(Plant(wrist.with_payload(7.0), default_hydraulics(), f_tool=lambda t: TOOL_FORCE), SEED + 1)
    wrench = np.array([*TOOL_FORCE, 3.0, -2.0, 1.5])
    _check(Plant(wrist.with_payload(7.0), default_hydraulics(), f_tool=lambda t: wrench), SEED + 2)


def test_solenoid_plant_jacobian_matches_differences(wrist: wristdyn.Wrist) -> None:
    """A solenoid valve on the swing axis: its spool row and the mechanics' rows match."""
    _check(Plant(wrist, dataclasses.replace(default_hydraulics(), swing_valve=SolenoidValve())), SEED + 3)


def test_accumulator_plant_jacobian_matches_differences(wrist: wristdyn.Wrist) -> None:
    """An accumulator on the supply line."""
    h = default_hydraulics()
    h = dataclasses.replace(h, supply=dataclasses.replace(h.supply, accumulator=Accumulator()))
    _check(Plant(wrist, h), SEED + 4)


def test_lossless_plant_jacobian_matches_differences(wrist: wristdyn.Wrist) -> None:
    """lossless() hydraulics with underlapped valves (lap −0.02), the linear model's validation case."""
    _check(Plant(wrist.with_payload(6.0), _valves(default_hydraulics().lossless(), lap=-0.02)), SEED + 5)


def test_entrained_air_plant_jacobian_matches_differences(wrist: wristdyn.Wrist) -> None:
    """Entrained air (1 %): the pressure-dependent modulus in every chamber."""
    _check(Plant(wrist, dataclasses.replace(default_hydraulics(), fluid=Fluid(air_fraction=0.01))), SEED + 6)


def test_wrist_without_cylinder_bodies_jacobian_matches_differences(wrist: wristdyn.Wrist) -> None:
    """The tree without the cylinders' bodies (three coordinates only) with damping on every joint."""
    bare = wrist.without_cylinder_bodies()
    plant = Plant(bare.with_payload(3.0), default_hydraulics())
    plant.damping = np.array([2.0, 1.5, 0.5])  # [N.m.s/rad]: exercises the damping's ṡ and s partials
    _check(plant, SEED + 7)


def test_mechanics_jacobian_inverse_mass_and_tool_input(wrist: wristdyn.Wrist) -> None:
    """∂s̈/∂F is M_s⁻¹ (differences of s̈ in F) and ∂s̈/∂w equals differences of s̈ in a tool force w."""
    rng = np.random.default_rng(SEED + 8)
    plant = Plant(wrist.with_payload(4.0), default_hydraulics())
    x, _ = random_plant_state(rng, plant)
    force = rng.uniform(-2e3, 2e3, 3)
    force[2] = 30.0
    _, _, _, m_inv = mechanics_jacobian(plant, 0.0, x, force)
    m_s, _, _, _ = plant.mechanics(0.0, x[0:3], x[3:6])
    np.testing.assert_allclose(m_inv @ m_s, np.eye(3), atol=1e-10)
    analytic = tool_input_jacobian(plant, x[0:3])
    numeric = np.zeros((3, 3))
    for j in range(3):
        w = np.zeros(3)
        w[j] = 1.0
        loaded = Plant(wrist.with_payload(4.0), default_hydraulics(), f_tool=lambda t, w=w: w)
        numeric[:, j] = mechanics_jacobian(loaded, 0.0, x, force)[0] - mechanics_jacobian(plant, 0.0, x, force)[0]
    np.testing.assert_allclose(analytic, numeric, rtol=1e-9, atol=1e-12 * np.abs(numeric).max())


def test_linkage_third_derivatives_match_differences(wrist: wristdyn.Wrist) -> None:
    """TriangleLinkage.third_derivatives: central differences of unchecked()'s dD/dx and d²χ/dx² (rel 1e-6)."""
    for linkage in (wrist.linkage.pitch, wrist.linkage.swing):
        for x in np.linspace(0.0, linkage.stroke_max, 7):
            h = 1e-5
            up, down = linkage.unchecked(x + h), linkage.unchecked(x - h)
            numeric = ((up[2] - down[2]) / (2 * h), (up[5] - down[5]) / (2 * h))
            analytic = linkage.third_derivatives(x)
            np.testing.assert_allclose(analytic, numeric, rtol=1e-6)


def test_jacobian_refuses_what_it_does_not_cover(wrist: wristdyn.Wrist) -> None:
    """Held axes and a disturbance d(t) are refused with a UsageError naming the plant."""
    x, u = equilibrium_state(Plant(wrist, default_hydraulics()), wrist.actuator_from_joint(np.zeros(3)))
    with pytest.raises(UsageError, match="held_axes"):
        plant_jacobian(Plant(wrist, default_hydraulics(), held_axes=(1,)), 0.0, x, u)
    with pytest.raises(UsageError, match="disturbance"):
        plant_jacobian(Plant(wrist, default_hydraulics(), disturbance=lambda t: np.zeros(3)), 0.0, x, u)

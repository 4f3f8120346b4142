"""Tests of the paper's closed-form model (wristdyn.model.paper) against the Pinocchio layer."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from wristdyn.errors import ModelError, ParameterError
from wristdyn.model import paper
from wristdyn.model.wrist import Wrist, load


def _paper_equivalent(wrist: Wrist) -> Wrist:
    """A copy of the wrist whose inertias satisfy the paper's assumptions.

    Part 1's centre of mass on the pitch axis (u1 = 0), part 2 = a body with
    Ixx2 = Izz2 = 0 and its centre of mass on the tool axis, a massless roll output
    and no armature. Not physically realisable, so it is built in memory without
    the URDF checker.
    """
    model = wrist.model.copy()
    part1 = model.inertias[1]
    model.inertias[1] = pin.Inertia(part1.mass, np.array([part1.lever[0], 0.0, 0.0]), part1.inertia)
    model.inertias[2] = pin.Inertia(6.5, np.array([0.0, 0.0, 0.17]), np.diag([0.0, 0.031, 0.0]))
    model.inertias[3] = pin.Inertia.Zero()
    model.armature = np.zeros(3)
    return Wrist(model)


def _poses(rng: np.random.Generator, wrist: Wrist, n: int) -> list[tuple[float, float]]:
    g = wrist.geometry
    return [
        (float(rng.uniform(g.alpha_min, g.alpha_max)), float(rng.uniform(g.beta_min, g.beta_max))) for _ in range(n)
    ]


def test_rotation_is_rx_times_ry() -> None:
    """Eq. (1): the output's orientation equals Pinocchio's Rx(α)·Ry(β) and maps P0 to eq. (2)."""
    rng = np.random.default_rng(1)
    for _ in range(10):
        a, b = rng.uniform(-0.6, 0.6, 2)
        r = paper.rotation(a, b)
        expected = pin.utils.rotate("x", a) @ pin.utils.rotate("y", b)
        np.testing.assert_allclose(r, expected, atol=1e-15)
        np.testing.assert_allclose(r @ np.array([0, 0, 0.3]), paper.tool_position(0.3, a, b), atol=1e-15)


def test_tool_position_vectorised() -> None:
    """Eq. (2) broadcasts over arrays of angles and has |P| = l0."""
    a = np.linspace(-0.6, 0.6, 7)[:, None]
    b = np.linspace(-0.5, 0.5, 5)[None, :]
    p = paper.tool_position(0.3, a, b)
    assert p.shape == (7, 5, 3)
    np.testing.assert_allclose(np.linalg.norm(p, axis=-1), 0.3, rtol=1e-14)


def test_velocity_jacobian_equals_finite_differences() -> None:
    """Eq. (6) corrected per E3 equals central differences of eq. (2)."""
    rng = np.random.default_rng(2)
    h = 1e-6
    for _ in range(10):
        a, b = rng.uniform(-0.6, 0.6, 2)
        jac = paper.tool_velocity_jacobian(0.3, a, b)
        fd = np.column_stack(
            [
                (paper.tool_position(0.3, a + h, b) - paper.tool_position(0.3, a - h, b)) / (2 * h),
                (paper.tool_position(0.3, a, b + h) - paper.tool_position(0.3, a, b - h)) / (2 * h),
            ]
        )
        np.testing.assert_allclose(jac, fd, atol=1e-9)


def test_tool_direction_inverse() -> None:
    """The inverse of eq. (2) recovers (α, β) from the tool direction, any length."""
    rng = np.random.default_rng(3)
    for _ in range(10):
        a, b = rng.uniform(-1.0, 1.0), rng.uniform(-1.2, 1.2)
        got = paper.angles_from_tool_direction(2.7 * paper.tool_position(1.0, a, b))
        np.testing.assert_allclose(got, (a, b), atol=1e-12)
    with pytest.raises(ParameterError):
        paper.angles_from_tool_direction(np.zeros(3))


def test_paper_model_equals_pinocchio_under_paper_assumptions() -> None:
    """With the paper's inertia assumptions, M, C·q̇ and G equal Pinocchio's exactly."""
    wrist = _paper_equivalent(load())
    params = paper.paper_parameters(wrist)
    np.testing.assert_allclose(params.k2 * params.l0, 0.17, rtol=1e-12)
    np.testing.assert_allclose(params.m2, 6.5, rtol=1e-12)
    rng = np.random.default_rng(4)
    for a, b in _poses(rng, wrist, 20):
        gamma = rng.uniform(-math.pi, math.pi)
        q = np.array([a, b, gamma])
        qd = np.array([*rng.uniform(-2, 2, 2), 0.0])
        np.testing.assert_allclose(wrist.mass_matrix(q)[:2, :2], params.mass_matrix(a, b), atol=1e-14)
        np.testing.assert_allclose(wrist.gravity(q)[:2], params.gravity(a, b), atol=1e-12)
        c_full = wrist.coriolis_matrix(q, qd)[:2, :2]
        c_paper = params.coriolis_matrix(a, b, qd[0], qd[1])
        np.testing.assert_allclose(c_full @ qd[:2], c_paper @ qd[:2], atol=1e-13)
        np.testing.assert_allclose(
            wrist.potential_energy(q) - wrist.potential_energy(np.zeros(3)),
            params.potential_energy(a, b) - params.potential_energy(0.0, 0.0),
            atol=1e-12,
        )
    comparison = paper.compare_with_paper(wrist, 7, 5)
    for term in comparison.terms:
        assert term.max_rel < 1e-12, term


def test_paper_coriolis_is_christoffel() -> None:
    """The paper model's C makes Ṁ − 2C skew-symmetric (Ṁ by finite differences)."""
    params = paper.PaperParameters(Ixx1=0.04, Iyy2=0.03, m2=7.0, k2=0.55, l0=0.3, g=9.81)
    rng = np.random.default_rng(5)
    h = 1e-6
    for _ in range(10):
        a, b, ad, bd = rng.uniform(-0.5, 0.5, 4)
        mdot = (params.mass_matrix(a + h * ad, b + h * bd) - params.mass_matrix(a - h * ad, b - h * bd)) / (2 * h)
        n = mdot - 2 * params.coriolis_matrix(a, b, ad, bd)
        np.testing.assert_allclose(n + n.T, 0.0, atol=1e-8)


def test_paper_gravity_is_gradient_of_potential() -> None:
    """G of eq. (17) with E10 is ∂U/∂q."""
    params = paper.PaperParameters(Ixx1=0.04, Iyy2=0.03, m2=7.0, k2=0.55, l0=0.3, g=9.81)
    h = 1e-6
    a, b = 0.31, -0.22
    fd = [
        (params.potential_energy(a + h, b) - params.potential_energy(a - h, b)) / (2 * h),
        (params.potential_energy(a, b + h) - params.potential_energy(a, b - h)) / (2 * h),
    ]
    np.testing.assert_allclose(params.gravity(a, b), fd, rtol=1e-8)


def test_comparison_reports_real_differences_for_shipped_wrist() -> None:
    """For the shipped URDF the paper neglects measurable inertia: M11 and G1 differ by > 1 %."""
    comparison = paper.compare_with_paper(load())
    assert comparison.n_poses == 15 * 13
    # Part 2's Ixx2, Izz2 and part 1's off-axis centre of mass are what the paper drops.
    assert comparison.term("M11").max_rel > 0.05
    assert comparison.term("G1").max_rel > 0.01
    assert comparison.roll_coupling["M33"] > 2.5e-4  # at least the armature
    text = comparison.table()
    assert "M11" in text and "G2" in text


def test_paper_model_refuses_other_mountings() -> None:
    """The paper's potential (17) assumes gravity along +z0; other mountings are refused."""
    with pytest.raises(ModelError, match="gravity"):
        paper.paper_parameters(load(gravity=(9.81, 0.0, 0.0)))

"""Properties of the wrist's rigid-body model (wristdyn.model.wrist)."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy
from scipy.optimize import minimize

import wristdyn.errors
import wristdyn.model.wrist
from wristdyn.errors import (
    InputShapeError,
    JointLimitError,
    NonFiniteError,
    OutOfRangeError,
    ParameterError,
    WristdynError,
)

G0 = np.array([0.0, 0.0, 9.80665])
"""Standard gravity (ISO 80000-3, CGPM 1901) [m/s^2], along +z0: a literal, not the module's constant."""
EYE = np.eye(3)
DAMPING = np.array([2.0, 3.0, 0.5])
ALL_FRAMES = ("floor_plate", "O1", "O2", "O3", "O4", "O5", "O6", "tool")


@pytest.fixture(scope="module")
def damped() -> wristdyn.Wrist:
    """The shipped wrist with viscous joint damping."""
    return wristdyn.model.wrist.load(joint_damping=DAMPING)


def fd_jacobian(fun, q: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """Central finite-difference Jacobian of a vector function of q (columns per joint)."""
    cols = [(np.asarray(fun(q + h * e)) - np.asarray(fun(q - h * e))) / (2 * h) for e in EYE]
    return np.stack(cols, axis=-1)


def fd_angular(wrist: wristdyn.Wrist, q: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """Angular-velocity Jacobian (3, 3) of the tool in Σ0 from the log map of rotation differences."""
    cols = []
    for e in EYE:
        r_plus = wrist.base_T_tool(q + h * e)[:3, :3]
        r_minus = wrist.base_T_tool(q - h * e)[:3, :3]
        cols.append(pin.log3(r_plus @ r_minus.T) / (2 * h))
    return np.stack(cols, axis=-1)


def trajectory(q, qd, qdd, t):
    """Point of the quadratic trajectory q(t) = q + t·q̇ + t²/2·q̈ and its rate."""
    return q + t * qd + 0.5 * t**2 * qdd, qd + t * qdd


def total_energy(wrist, q, qd) -> float:
    """T + V."""
    return wrist.kinetic_energy(q, qd) + wrist.potential_energy(q)


# --- 1. position ------------------------------------------------------------------
def test_tool_position_matches_eq2(wrist, samples):
    """tool_position equals eq. (2): P = l0·(sin β, −sin α cos β, cos α cos β), for any γ."""
    l0 = wrist.geometry.l0
    assert l0 == pytest.approx(0.30, abs=1e-12)
    for q, _, _ in samples():
        a, b, _ = q
        expected = l0 * np.array([math.sin(b), -math.sin(a) * math.cos(b), math.cos(a) * math.cos(b)])
        np.testing.assert_allclose(wrist.tool_position(q), expected, rtol=0, atol=1e-12)
        np.testing.assert_allclose(wrist.base_T_tool(q)[:3, 3], expected, rtol=0, atol=1e-12)


def test_tool_position_at_zero_is_on_z0(wrist):
    """At q = 0 the tool point is P0 = (0, 0, l0) and the tool frame is aligned with Σ0."""
    np.testing.assert_allclose(wrist.tool_position([0.0, 0.0, 0.0]), [0.0, 0.0, 0.30], rtol=0, atol=1e-12)
    np.testing.assert_allclose(wrist.base_T_tool([0.0, 0.0, 0.0])[:3, :3], EYE, rtol=0, atol=1e-12)


# --- 2. Jacobian ------------------------------------------------------------------
def test_tool_jacobian_linear_rows_match_finite_differences(wrist, samples):
    """Linear rows of tool_jacobian equal central finite differences of tool_position."""
    for q, _, _ in samples():
        jac = wrist.tool_jacobian(q)
        assert jac.shape == (6, 3)
        np.testing.assert_allclose(jac[:3], fd_jacobian(wrist.tool_position, q), rtol=0, atol=1e-9)


def test_tool_jacobian_matches_corrected_eq6(wrist, samples):
    """Linear rows equal the corrected eq. (6) (ERRATA E3) and the roll column is zero."""
    l0 = wrist.geometry.l0
    for q, _, _ in samples():
        a, b, _ = q
        ca, sa, cb, sb = math.cos(a), math.sin(a), math.cos(b), math.sin(b)
        expected = l0 * np.array(
            [
                [0.0, cb, 0.0],
                [-ca * cb, sa * sb, 0.0],
                [-sa * cb, -ca * sb, 0.0],
            ]
        )
        np.testing.assert_allclose(wrist.tool_jacobian(q)[:3], expected, rtol=0, atol=1e-12)


def test_tool_jacobian_angular_rows_match_log_map(wrist, samples):
    """Angular rows equal ω from finite differences of the tool rotation (log3), and the joint axes."""
    for q, _, _ in samples():
        a, b, _ = q
        jac = wrist.tool_jacobian(q)
        np.testing.assert_allclose(jac[3:], fd_angular(wrist, q), rtol=0, atol=1e-8)
        axes = np.array(
            [
                [1.0, 0.0, math.sin(b)],
                [0.0, math.cos(a), -math.sin(a) * math.cos(b)],
                [0.0, math.sin(a), math.cos(a) * math.cos(b)],
            ]
        )
        np.testing.assert_allclose(jac[3:], axes, rtol=0, atol=1e-12)


# --- 3./4. mass matrix ------------------------------------------------------------
def test_mass_matrix_columns_equal_rnea_differences(wrist, samples):
    """M[:, j] = τ(q, q̇, e_j) − τ(q, q̇, 0) with gravity and velocity terms present."""
    for q, qd, _ in samples():
        m = wrist.mass_matrix(q)
        base = wrist.inverse_dynamics(q, qd, np.zeros(3))
        cols = np.stack([wrist.inverse_dynamics(q, qd, e) - base for e in EYE], axis=1)
        np.testing.assert_allclose(m, cols, rtol=0, atol=1e-10)


def test_mass_matrix_symmetric_positive_definite(wrist, samples):
    """M(q) is symmetric and positive definite."""
    for q, _, _ in samples():
        m = wrist.mass_matrix(q)
        np.testing.assert_allclose(m, m.T, rtol=0, atol=1e-14)
        assert np.linalg.eigvalsh(m).min() > 1e-4


def test_mass_matrix_includes_roll_armature(wrist, samples):
    """M includes the URDF roll armature 2.5e-4 kg.m² on [2, 2] and nowhere else."""
    no_arm = wristdyn.model.wrist.load(armature=(0.0, 0.0, 0.0))
    np.testing.assert_array_equal(wrist.model.armature, [0.0, 0.0, 2.5e-4])
    np.testing.assert_array_equal(no_arm.model.armature, [0.0, 0.0, 0.0])
    expected = np.zeros((3, 3))
    expected[2, 2] = 2.5e-4
    for q, _, _ in samples():
        np.testing.assert_allclose(wrist.mass_matrix(q) - no_arm.mass_matrix(q), expected, rtol=0, atol=1e-15)


def test_kinetic_energy_is_links_plus_armature(wrist, samples):
    """T equals Pinocchio's kinetic energy of the links (no armature) plus ½·I_a·γ̇² of the roll armature."""
    no_arm = wristdyn.model.wrist.load(armature=(0.0, 0.0, 0.0))
    data = no_arm.model.createData()
    for q, qd, _ in samples():
        links = pin.computeKineticEnergy(no_arm.model, data, no_arm.pinocchio_configuration(q), qd)
        assert no_arm.kinetic_energy(q, qd) == pytest.approx(links, rel=1e-12, abs=1e-14)
        expected = links + 0.5 * 2.5e-4 * qd[2] ** 2
        assert wrist.kinetic_energy(q, qd) == pytest.approx(expected, rel=1e-12, abs=1e-14)


# --- 5./6. Coriolis ---------------------------------------------------------------
def test_mdot_minus_2c_is_skew_symmetric(wrist, samples):
    """Ṁ − 2C is skew-symmetric, with Ṁ by central differences along q̇."""
    h = 1e-6
    for q, qd, _ in samples():
        mdot = (wrist.mass_matrix(q + h * qd) - wrist.mass_matrix(q - h * qd)) / (2 * h)
        n = mdot - 2.0 * wrist.coriolis_matrix(q, qd)
        np.testing.assert_allclose(n + n.T, np.zeros((3, 3)), rtol=0, atol=1e-8)
        assert np.abs(mdot).max() > 1e-3  # Ṁ is not trivially zero on these samples


def test_coriolis_plus_gravity_equals_rnea_without_acceleration(wrist, samples):
    """C(q, q̇)·q̇ + G(q) equals inverse_dynamics(q, q̇, 0)."""
    for q, qd, _ in samples():
        lhs = wrist.coriolis_matrix(q, qd) @ qd + wrist.gravity(q)
        np.testing.assert_allclose(lhs, wrist.inverse_dynamics(q, qd, np.zeros(3)), rtol=0, atol=1e-10)


def test_equation_of_motion_assembles(damped, samples):
    """inverse_dynamics = M·q̈ + C·q̇ + G + D·q̇ − Jᵀ·F (ERRATA E11) with damping and a wrench."""
    rng = np.random.default_rng(7)
    for q, qd, qdd in samples(w=damped):
        f = rng.uniform(-50.0, 50.0, 6)
        expected = (
            damped.mass_matrix(q) @ qdd
            + damped.coriolis_matrix(q, qd) @ qd
            + damped.gravity(q)
            + DAMPING * qd
            - damped.tool_jacobian(q).T @ f
        )
        np.testing.assert_allclose(damped.inverse_dynamics(q, qd, qdd, f), expected, rtol=0, atol=1e-9)


# --- 7. forward dynamics ------------------------------------------------------------
@pytest.mark.parametrize("load", [None, "force", "wrench"])
@pytest.mark.parametrize("which", ["plain", "damped"])
def test_forward_dynamics_inverts_inverse_dynamics(wrist, damped, samples, load, which):
    """forward_dynamics and inverse_dynamics are inverse to each other, with/without load and damping."""
    w = wrist if which == "plain" else damped
    rng = np.random.default_rng(11)
    for q, qd, qdd in samples(w=w):
        f = None if load is None else rng.uniform(-80.0, 80.0, 3 if load == "force" else 6)
        tau = w.inverse_dynamics(q, qd, qdd, f)
        np.testing.assert_allclose(w.forward_dynamics(q, qd, tau, f), qdd, rtol=0, atol=1e-9)
        tau2 = rng.uniform(-20.0, 20.0, 3)
        np.testing.assert_allclose(
            w.inverse_dynamics(q, qd, w.forward_dynamics(q, qd, tau2, f), f), tau2, rtol=0, atol=1e-9
        )


def test_damping_changes_dynamics_by_d_qd(wrist, damped, samples):
    """Damping adds D·q̇ to τ and subtracts M⁻¹·D·q̇ from q̈."""
    np.testing.assert_array_equal(damped.joint_damping, DAMPING)
    for q, qd, qdd in samples():
        np.testing.assert_allclose(
            damped.inverse_dynamics(q, qd, qdd) - wrist.inverse_dynamics(q, qd, qdd), DAMPING * qd, rtol=0, atol=1e-10
        )
        tau = wrist.gravity(q)
        delta = damped.forward_dynamics(q, qd, tau) - wrist.forward_dynamics(q, qd, tau)
        np.testing.assert_allclose(delta, -np.linalg.solve(wrist.mass_matrix(q), DAMPING * qd), rtol=0, atol=1e-8)


def test_scalar_damping_broadcasts():
    """A scalar joint_damping applies the same damping to all three joints."""
    w = wristdyn.model.wrist.load(joint_damping=1.5)
    np.testing.assert_array_equal(w.joint_damping, [1.5, 1.5, 1.5])


# --- 8. energy ----------------------------------------------------------------------
@pytest.mark.parametrize("which", ["plain", "damped"])
def test_power_balance(wrist, damped, samples, which):
    """d(T + V)/dt = q̇ᵀ·(τ − D·q̇) along q(t) = q + t·q̇ + t²/2·q̈ (D = 0 without damping)."""
    w = wrist if which == "plain" else damped
    d = np.zeros(3) if which == "plain" else DAMPING
    h = 1e-5
    for q, qd, qdd in samples(w=w):
        e_plus = total_energy(w, *trajectory(q, qd, qdd, h))
        e_minus = total_energy(w, *trajectory(q, qd, qdd, -h))
        power = (e_plus - e_minus) / (2 * h)
        tau = w.inverse_dynamics(q, qd, qdd)
        assert power == pytest.approx(qd @ (tau - d * qd), rel=1e-7, abs=1e-7)


def test_power_balance_with_tool_force(wrist, samples):
    """d(T + V)/dt = q̇ᵀ·τ + v_P·F when a force F acts at the tool point."""
    rng = np.random.default_rng(3)
    h = 1e-5
    for q, qd, qdd in samples():
        f = rng.uniform(-60.0, 60.0, 3)
        power = total_energy(wrist, *trajectory(q, qd, qdd, h)) - total_energy(wrist, *trajectory(q, qd, qdd, -h))
        power /= 2 * h
        v_p = wrist.tool_position(trajectory(q, qd, qdd, h)[0]) - wrist.tool_position(trajectory(q, qd, qdd, -h)[0])
        v_p /= 2 * h
        tau = wrist.inverse_dynamics(q, qd, qdd, f)
        assert power == pytest.approx(qd @ tau + v_p @ f, rel=1e-7, abs=1e-7)


# --- 9. external load -----------------------------------------------------------------
def test_tool_force_maps_through_virtual_work(wrist, samples):
    """With a force F at P, τ drops by Jᵀ·F, with J from finite differences of tool_position."""
    rng = np.random.default_rng(5)
    for q, qd, qdd in samples():
        f = rng.uniform(-100.0, 100.0, 3)
        delta = wrist.inverse_dynamics(q, qd, qdd, f) - wrist.inverse_dynamics(q, qd, qdd)
        np.testing.assert_allclose(delta, -fd_jacobian(wrist.tool_position, q).T @ f, rtol=0, atol=1e-7)
        np.testing.assert_allclose(wrist.external_torque(q, f), wrist.tool_jacobian(q)[:3].T @ f, rtol=0, atol=1e-12)


def test_tool_moment_maps_through_angular_rows(wrist, samples):
    """A pure moment m in a wrench (0, m) lowers τ by J_ωᵀ·m; the roll joint feels m·z_tool."""
    rng = np.random.default_rng(6)
    for q, qd, qdd in samples():
        moment = rng.uniform(-10.0, 10.0, 3)
        delta = wrist.inverse_dynamics(q, qd, qdd, np.r_[0.0, 0.0, 0.0, moment]) - wrist.inverse_dynamics(q, qd, qdd)
        np.testing.assert_allclose(delta, -fd_angular(wrist, q).T @ moment, rtol=0, atol=1e-7)
        z_tool = wrist.base_T_tool(q)[:3, 2]
        assert delta[2] == pytest.approx(-(z_tool @ moment), abs=1e-10)
        assert delta[0] == pytest.approx(-moment[0], abs=1e-10)


def test_three_vector_equals_wrench_with_zero_moment(wrist, samples):
    """A (3,) force and the (6,) wrench (F, 0) give the same torques."""
    for q, qd, qdd in samples(5):
        f = np.array([12.0, -30.0, 45.0])
        np.testing.assert_allclose(
            wrist.inverse_dynamics(q, qd, qdd, f),
            wrist.inverse_dynamics(q, qd, qdd, np.r_[f, 0.0, 0.0, 0.0]),
            rtol=0,
            atol=1e-12,
        )


def test_tool_load_matches_pinocchio_fext(wrist, samples):
    """A wrench at P equals Pinocchio's rnea with fext on the roll joint, in LOCAL frame about its origin."""
    model = wrist.model
    data = model.createData()
    tool = model.frames[wrist.frame_id("tool")]
    assert tool.parentJoint == 3
    p_local = tool.placement.translation  # P in the roll joint frame
    rng = np.random.default_rng(8)
    for q, qd, qdd in samples():
        w = rng.uniform(-50.0, 50.0, 6)
        qp = wrist.pinocchio_configuration(q)
        pin.forwardKinematics(model, data, qp)
        rot = data.oMi[3].rotation
        f_local, m_local = rot.T @ w[:3], rot.T @ w[3:]
        fext = pin.StdVec_Force()
        for _ in range(model.njoints):
            fext.append(pin.Force.Zero())
        fext[3] = pin.Force(f_local, np.cross(p_local, f_local) + m_local)
        expected = pin.rnea(model, data, qp, qd, qdd, fext).copy()
        np.testing.assert_allclose(wrist.inverse_dynamics(q, qd, qdd, w), expected, rtol=0, atol=1e-10)


# --- 10. gravity ----------------------------------------------------------------------
def test_default_gravity_is_plus_z0(wrist):
    """Default gravity is +9.80665 m/s² along +z0 (ERRATA E10: the wrist hangs down)."""
    np.testing.assert_array_equal(wrist.gravity_vector, G0)
    assert wristdyn.model.wrist.STANDARD_GRAVITY == 9.80665


def test_gravity_is_gradient_of_potential_energy(wrist, samples):
    """G(q) = ∂V/∂q by central finite differences."""
    for q, _, _ in samples():
        grad = fd_jacobian(lambda x: np.array([wrist.potential_energy(x)]), q)[0]
        np.testing.assert_allclose(wrist.gravity(q), grad, rtol=0, atol=1e-7)


def test_rotated_gravity(samples):
    """load(gravity=R·g0) changes G, and G = −J_comᵀ·m·g = ∂V/∂q for the rotated gravity."""
    rot = pin.exp3(np.array([0.7, -0.4, 1.1]))
    g = rot @ G0
    wg = wristdyn.model.wrist.load(gravity=g)
    w0 = wristdyn.model.wrist.load()
    np.testing.assert_allclose(wg.gravity_vector, g, rtol=0, atol=1e-15)
    data = wg.model.createData()
    for q, _, _ in samples(w=wg):
        gq = wg.gravity(q)
        assert np.abs(gq - w0.gravity(q)).max() > 0.1
        jcom = pin.jacobianCenterOfMass(wg.model, data, wg.pinocchio_configuration(q))
        mass = data.mass[0]
        np.testing.assert_allclose(gq, -jcom.T @ (mass * g), rtol=0, atol=1e-10)
        grad = fd_jacobian(lambda x: np.array([wg.potential_energy(x)]), q)[0]
        np.testing.assert_allclose(gq, grad, rtol=0, atol=1e-7)
    # Zero gravity: G vanishes identically.
    wz = wristdyn.model.wrist.load(gravity=(0.0, 0.0, 0.0))
    for q, _, _ in samples(5, w=wz):
        np.testing.assert_allclose(wz.gravity(q), np.zeros(3), rtol=0, atol=1e-14)


def test_gravity_at_zero_comes_only_from_com_offsets(wrist):
    """G(0) = (−g·Σ m·c_y, g·Σ_(swing, roll) m·c_x, 0): only the deliberate COM offsets load q = 0."""
    inertias = [wrist.model.inertias[i] for i in (1, 2, 3)]
    g = 9.80665
    expected = np.array(
        [
            -g * sum(i.mass * i.lever[1] for i in inertias),
            g * sum(i.mass * i.lever[0] for i in inertias[1:]),
            0.0,
        ]
    )
    np.testing.assert_allclose(wrist.gravity([0.0, 0.0, 0.0]), expected, rtol=1e-12, atol=1e-14)
    # Small compared with the gravity torque of the hanging mass tilted to a limit.
    assert np.abs(expected).max() < 0.1 * np.abs(wrist.gravity([wrist.geometry.alpha_max, 0.0, 0.0])).max()


def test_q_zero_is_near_the_stable_equilibrium(wrist, samples):
    """With gravity along +z0, V has its minimum within 3° of α = β = 0 and grows away from it."""
    v0 = wrist.potential_energy([0.0, 0.0, 0.0])
    res = minimize(lambda x: wrist.potential_energy(x), np.zeros(3), method="BFGS")
    assert res.success
    assert np.abs(res.x[:2]).max() < math.radians(3.0)
    hess = np.array(
        [
            [(wrist.gravity(res.x + 1e-5 * e) - wrist.gravity(res.x - 1e-5 * e))[k] / 2e-5 for k in range(2)]
            for e in EYE[:2]
        ]
    )
    assert np.linalg.eigvalsh(0.5 * (hess + hess.T)).min() > 1.0  # [N.m/rad]
    hanging_up = wristdyn.model.wrist.load(gravity=-G0)
    checked = 0
    for q, _, _ in samples(40):
        if max(abs(q[0]), abs(q[1])) > 0.1:
            checked += 1
            assert wrist.potential_energy(q) > v0
            assert hanging_up.potential_energy(q) < hanging_up.potential_energy([0.0, 0.0, 0.0])
    assert checked >= 20


# --- 11. input validation ---------------------------------------------------------------
@pytest.mark.parametrize(
    "bad",
    [
        [0.1, 0.2],
        [0.1, 0.2, 0.3, 0.4],
        [[0.1, 0.2, 0.3]],
        0.1,
        np.array([0.1, 0.2]),
        np.array([[0.1], [0.2], [0.3]]),
        np.array([[0.1, 0.2, 0.3]]),
        np.array(0.1),
    ],
)
def test_wrong_q_shape_raises_input_shape_error(wrist, bad):
    """Joint angles of the wrong shape, lists or float64 arrays (the fast path), raise InputShapeError."""
    for call in (
        wrist.tool_position,
        wrist.mass_matrix,
        wrist.gravity,
        wrist.tool_jacobian,
        wrist.potential_energy,
        wrist.pinocchio_configuration,
        wrist.check_configuration,
    ):
        with pytest.raises(InputShapeError) as exc:
            call(bad)
        assert exc.value.name == "q"
        assert exc.value.shape == np.shape(bad)


def test_wrong_rate_shapes_raise_input_shape_error(wrist):
    """Wrong shapes of q̇, q̈, τ, F and the Pinocchio configuration raise InputShapeError."""
    q, v = np.array([0.1, 0.2, 0.3]), np.array([0.4, 0.5, 0.6])
    cases = [
        lambda: wrist.inverse_dynamics(q, v[:2], v),
        lambda: wrist.inverse_dynamics(q, v, np.ones(4)),
        lambda: wrist.forward_dynamics(q, v, np.ones(2)),
        lambda: wrist.coriolis_matrix(q, np.ones((3, 1))),
        lambda: wrist.kinetic_energy(q, np.ones(2)),
        lambda: wrist.inverse_dynamics(q, v, v, np.ones(4)),
        lambda: wrist.forward_dynamics(q, v, v, np.ones(5)),
        lambda: wrist.external_torque(q, np.ones((2, 3))),
        lambda: wrist.joint_angles(np.ones(3)),
    ]
    for case in cases:
        with pytest.raises(InputShapeError):
            case()


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_inputs_raise(wrist, bad):
    """NaN or ±inf in q, q̇, q̈, τ or F raises NonFiniteError."""
    q, v = np.array([0.1, 0.2, 0.3]), np.array([0.4, 0.5, 0.6])
    spoiled = np.array([0.1, bad, 0.3])
    cases = [
        lambda: wrist.tool_position(spoiled),
        lambda: wrist.mass_matrix(spoiled),
        lambda: wrist.inverse_dynamics(q, spoiled, v),
        lambda: wrist.inverse_dynamics(q, v, spoiled),
        lambda: wrist.forward_dynamics(q, v, spoiled),
        lambda: wrist.coriolis_matrix(q, spoiled),
        lambda: wrist.inverse_dynamics(q, v, v, spoiled),
        lambda: wrist.forward_dynamics(q, v, v, np.r_[spoiled, 0.0, 0.0, 0.0]),
        lambda: wrist.joint_angles(np.r_[spoiled, 1.0]),
        lambda: wrist.gravity(np.array([0.1, 0.2, bad])),
        lambda: wrist.tool_jacobian(np.array([bad, 0.2, 0.3])),
        lambda: wrist.forward_dynamics(q, np.array([0.1, 0.2, bad]), v),
    ]
    for case in cases:
        with pytest.raises(NonFiniteError):
            case()


def test_large_finite_inputs_are_accepted(wrist):
    """Finiteness is checked per entry: rates whose sum overflows (3 × 1e308) are finite and accepted."""
    q = np.array([0.1, 0.2, 0.3])
    big = np.array([1e308, 1e308, 1e308])
    assert wristdyn.model.wrist._vector("qd", big, 3) is big
    assert wristdyn.model.wrist._vector("qd", [1e308, 1e308, 1e308], 3).tolist() == big.tolist()
    assert wristdyn.model.wrist._vector3("qd", big) is big
    assert wrist.check_configuration(q) is q


def test_dynamics_results_are_fresh_arrays(wrist):
    """Every joint-space call returns an array the caller owns: writing into it changes no later result."""
    q, v = np.array([0.21, -0.13, 0.4]), np.array([0.4, -0.5, 0.6])
    calls = [
        lambda: wrist.mass_matrix(q),
        lambda: wrist.coriolis_matrix(q, v),
        lambda: wrist.gravity(q),
        lambda: wrist.inverse_dynamics(q, v, v),
        lambda: wrist.forward_dynamics(q, v, v),
        lambda: wrist.tool_jacobian(q),
        lambda: wrist.tool_position(q),
        lambda: wrist.base_T_tool(q),
        lambda: wrist.actuator_dynamics(wrist.actuator_from_joint(q), v * 0.01)[0],
        lambda: wrist.actuator_dynamics(wrist.actuator_from_joint(q), v * 0.01, cylinder_inertia=False)[1],
    ]
    for call in calls:
        first = call()
        expected = first.copy()
        first[...] = 7.0
        np.testing.assert_array_equal(call(), expected)
    m = wrist.mass_matrix(q)
    np.testing.assert_array_equal(m, m.T)


def test_strict_limits_refuse_out_of_range_angles():
    """strict_limits=True refuses α ∉ [−35°, 35°] and β ∉ [−30°, 30°] with a filled JointLimitError."""
    strict = wristdyn.model.wrist.load(strict_limits=True)
    lo, hi = math.radians(-35.0), math.radians(35.0)
    for alpha in (math.radians(35.5), math.radians(-36.0), 1.0):
        with pytest.raises(JointLimitError) as exc:
            strict.tool_position([alpha, 0.1, 0.2])
        err = exc.value
        assert err.value == pytest.approx(alpha, abs=0)
        assert err.lower == pytest.approx(lo, abs=1e-11)
        assert err.upper == pytest.approx(hi, abs=1e-11)
        assert err.name == "alpha"
        assert isinstance(err, OutOfRangeError)
    with pytest.raises(JointLimitError) as exc:
        strict.inverse_dynamics([0.1, math.radians(-31.0), 0.0], np.ones(3), np.ones(3))
    assert exc.value.name == "beta"
    with pytest.raises(JointLimitError) as exc:  # the float64-array fast path checks the limits too
        strict.mass_matrix(np.array([0.1, math.radians(30.5), 0.0]))
    assert exc.value.name == "beta"
    assert exc.value.lower == pytest.approx(math.radians(-30.0), abs=1e-11)
    # The limits are closed (at the URDF's values), and roll is unbounded.
    strict.tool_position([strict.lower_limits[0], strict.upper_limits[1], 50.0])
    strict.tool_position([strict.upper_limits[0], strict.lower_limits[1], -50.0])


def test_strict_limits_accept_the_design_limits_exactly():
    """strict_limits=True accepts α = ±35° and β = ±30° exactly (the closed design range)."""
    strict = wristdyn.model.wrist.load(strict_limits=True)
    for alpha, beta in ((-35.0, -30.0), (35.0, 30.0)):
        strict.tool_position([math.radians(alpha), math.radians(beta), 0.0])


def test_check_configuration_strict_flag(wrist):
    """check_configuration(q, strict=True) refuses α = 40° that the non-strict wrist accepts."""
    q = [math.radians(40.0), 0.1, 0.2]
    with pytest.raises(JointLimitError) as exc:
        wrist.check_configuration(q, strict=True)
    assert exc.value.value == pytest.approx(math.radians(40.0))
    assert exc.value.upper == pytest.approx(math.radians(35.0), abs=1e-11)
    np.testing.assert_array_equal(wrist.check_configuration(q), q)
    assert wrist.tool_position(q).shape == (3,)
    strict = wristdyn.model.wrist.load(strict_limits=True)
    np.testing.assert_array_equal(strict.check_configuration(q, strict=False), q)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"gravity": (0.0, math.nan, 9.81)},
        {"gravity": (0.0, 0.0, math.inf)},
        {"armature": (0.0, 0.0, -1e-4)},
        {"armature": (0.0, math.nan, 0.0)},
        {"joint_damping": -1.0},
        {"joint_damping": (1.0, math.nan, 1.0)},
        {"joint_damping": (1.0, 1.0, -0.1)},
    ],
)
def test_bad_parameters_raise_parameter_error(kwargs):
    """Non-physical gravity, armature or damping in load() raise ParameterError."""
    with pytest.raises(ParameterError) as exc:
        wristdyn.model.wrist.load(**kwargs)
    assert exc.value.field in kwargs


def test_wrong_armature_or_gravity_shape_raises_input_shape_error():
    """An armature or gravity of the wrong shape raises InputShapeError (a WristdynError)."""
    with pytest.raises(InputShapeError):
        wristdyn.model.wrist.load(armature=(0.0, 2.5e-4))
    with pytest.raises(InputShapeError):
        wristdyn.model.wrist.load(gravity=(0.0, 9.81))


def test_wrong_damping_shape_raises_wristdyn_error():
    """A joint_damping of the wrong shape raises InputShapeError, not a bare numpy error."""
    with pytest.raises(InputShapeError):
        wristdyn.model.wrist.load(joint_damping=(1.0, 2.0))


def test_all_errors_derive_from_wristdyn_error():
    """Every exported exception derives from WristdynError (and the value errors from ValueError).

    The run-time failures (a simulation, the viewer, the headless renderer) derive from RuntimeError.
    """
    runtime = {
        "SimulationError",
        "ViewerError",
        "RenderError",
        "BrowserNotFoundError",
        "MissingDependencyError",
        "CacheError",
    }
    for name in wristdyn.errors.__all__:
        cls = getattr(wristdyn.errors, name)
        assert issubclass(cls, WristdynError), name
        if name in runtime:
            assert issubclass(cls, RuntimeError), name
        elif name != "WristdynError":
            assert issubclass(cls, ValueError), name
    assert issubclass(JointLimitError, OutOfRangeError)


# --- 12. configuration ------------------------------------------------------------------
def test_pinocchio_configuration_roundtrip(wrist, samples):
    """joint_angles(pinocchio_configuration(q)) == q and the configuration is (α, β, cos γ, sin γ)."""
    for q, _, _ in samples():
        qp = wrist.pinocchio_configuration(q)
        np.testing.assert_allclose(qp, [q[0], q[1], math.cos(q[2]), math.sin(q[2])], rtol=0, atol=0)
        np.testing.assert_allclose(wrist.joint_angles(qp), q, rtol=0, atol=1e-15)
        wrapped = wrist.joint_angles(wrist.pinocchio_configuration(q + np.array([0.0, 0.0, 2 * math.pi])))
        np.testing.assert_allclose(wrapped, q, rtol=0, atol=1e-12)


def test_roll_is_2pi_periodic(wrist, samples):
    """γ and γ + 2π give identical kinematics and dynamics."""
    turn = np.array([0.0, 0.0, 2 * math.pi])
    for q, qd, qdd in samples(10):
        q2 = q + turn
        np.testing.assert_allclose(wrist.base_T_tool(q2), wrist.base_T_tool(q), rtol=0, atol=1e-12)
        np.testing.assert_allclose(wrist.mass_matrix(q2), wrist.mass_matrix(q), rtol=0, atol=1e-12)
        np.testing.assert_allclose(wrist.coriolis_matrix(q2, qd), wrist.coriolis_matrix(q, qd), rtol=0, atol=1e-12)
        np.testing.assert_allclose(wrist.gravity(q2), wrist.gravity(q), rtol=0, atol=1e-12)
        np.testing.assert_allclose(
            wrist.inverse_dynamics(q2, qd, qdd), wrist.inverse_dynamics(q, qd, qdd), rtol=0, atol=1e-11
        )
        tau = np.array([3.0, -2.0, 0.5])
        np.testing.assert_allclose(
            wrist.forward_dynamics(q2, qd, tau), wrist.forward_dynamics(q, qd, tau), rtol=0, atol=1e-10
        )


def test_unknown_frame_raises_key_error(wrist):
    """frame_position of an unknown frame raises KeyError naming the frame."""
    with pytest.raises(KeyError, match="O7"):
        wrist.frame_position("O7", [0.0, 0.0, 0.0])


# --- 13. independent URDF parser ----------------------------------------------------------
def test_frames_match_yourdfpy(wrist, samples, urdf_path):
    """Frame positions of O1…O6, floor_plate and tool match yourdfpy's forward kinematics."""
    robot = yourdfpy.URDF.load(str(urdf_path), load_meshes=False, build_scene_graph=True)
    for q, _, _ in samples():
        robot.update_cfg({"pitch": q[0], "swing": q[1], "roll": q[2]})
        for name in ALL_FRAMES:
            expected = robot.get_transform(frame_to=name, frame_from="base")
            np.testing.assert_allclose(wrist.frame_position(name, q), expected[:3, 3], rtol=0, atol=1e-9, err_msg=name)
        np.testing.assert_allclose(
            wrist.base_T_tool(q), robot.get_transform(frame_to="tool", frame_from="base"), rtol=0, atol=1e-9
        )

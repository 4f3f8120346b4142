"""The closed chain (Pinocchio loop constraints) against the reduced actuator-space model."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import wristdyn.model.wrist
from wristdyn.errors import InputShapeError, ModelError, ParameterError
from wristdyn.model.closed_chain import ClosedChainWrist, CylinderInertiaEffect, cylinder_inertia_effect

N = 20
"""Random samples per property test."""

STROKE_MARGIN = 2e-3
"""Distance kept from the stroke ends in random samples [m]."""


def _signed(rng: np.random.Generator, low: float, high: float, size: int) -> np.ndarray:
    """Magnitudes uniform in [low, high] with random signs (never near zero)."""
    return rng.uniform(low, high, size) * rng.choice((-1.0, 1.0), size)


def draw_state(rng: np.random.Generator, wrist: wristdyn.Wrist) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Draw (s, ṡ, F) inside the stroke ranges with no special-case zeros."""
    s = np.array(
        [
            rng.uniform(STROKE_MARGIN, wrist.linkage.pitch.stroke_max - STROKE_MARGIN),
            rng.uniform(STROKE_MARGIN, wrist.linkage.swing.stroke_max - STROKE_MARGIN),
            float(_signed(rng, 0.1, 3.0, 1)[0]),
        ]
    )
    sd = np.concatenate([_signed(rng, 0.02, 0.3, 2), _signed(rng, 0.2, 3.0, 1)])
    forces = np.concatenate([_signed(rng, 200.0, 3000.0, 2), _signed(rng, 1.0, 20.0, 1)])
    return s, sd, forces


@pytest.fixture(scope="module")
def chain(wrist: wristdyn.Wrist) -> ClosedChainWrist:
    """The shipped wrist closed at its rod pivots."""
    return ClosedChainWrist(wrist)


@pytest.fixture(scope="module")
def weightless() -> wristdyn.Wrist:
    """The shipped wrist with gravity off."""
    return wristdyn.model.wrist.load(gravity=(0.0, 0.0, 0.0))


@pytest.fixture(scope="module")
def weightless_chain(weightless: wristdyn.Wrist) -> ClosedChainWrist:
    """The weightless wrist closed at its rod pivots."""
    return ClosedChainWrist(weightless)


# --- loop closure ------------------------------------------------------------------------
def test_loop_residual_zero_on_closed_form_map(
    chain: ClosedChainWrist, wrist: wristdyn.Wrist, rng: np.random.Generator
) -> None:
    """Both loops close (≤ 1e-12 m) at y = coordinates(s); moving α or β alone opens only its own loop."""
    pitch_v, swing_v = chain.wrist_v[0], chain.wrist_v[1]
    for _ in range(N):
        s, _, _ = draw_state(rng, wrist)
        y, _ = chain.state_from_actuator(s, np.zeros(3))
        assert chain.loop_residual(y).shape == (2, 3)
        assert np.max(np.abs(chain.loop_residual(y))) <= 1e-12
        for k, (iv, crank) in enumerate(((pitch_v, wrist.linkage.pitch.c), (swing_v, wrist.linkage.swing.c))):
            delta = float(_signed(rng, 1e-4, 1e-3, 1)[0])
            dv = np.zeros(chain.model.nv)
            dv[iv] = delta
            r = np.linalg.norm(chain.loop_residual(pin.integrate(chain.model, y, dv)), axis=1)
            # The pivot moves on a circle of radius c about the joint axis: chord ≈ c·|δ|.
            assert r[k] == pytest.approx(crank * abs(delta), rel=1e-3)
            assert r[1 - k] <= 1e-12


def test_constraint_jacobian_is_relative_point_jacobian_with_zero_normal_rows(
    chain: ClosedChainWrist, wrist: wristdyn.Wrist, rng: np.random.Generator
) -> None:
    """The loop Jacobian equals the rod end's minus the pivot's point Jacobian (rod axes); normal rows vanish."""
    model = chain.model
    model_data = model.createData()
    for _ in range(5):
        s, _, _ = draw_state(rng, wrist)
        y, _ = chain.state_from_actuator(s, np.zeros(3))
        jac = chain.constraint_jacobian(y)
        assert jac.shape == (6, model.nv)
        pin.computeJointJacobians(model, model_data, y)
        pin.updateFramePlacements(model, model_data)
        for k, cj in enumerate(chain.bodies.joints):
            rot = model_data.oMf[cj.rod_end_frame].rotation
            world = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
            ja = pin.getFrameJacobian(model, model_data, cj.rod_end_frame, world)[:3]
            jb = pin.getFrameJacobian(model, model_data, cj.pivot_frame, world)[:3]
            np.testing.assert_allclose(jac[3 * k : 3 * k + 3], rot.T @ (ja - jb), rtol=0, atol=1e-12)
            assert np.max(np.abs(jac[3 * k + 2])) <= 1e-12  # the redundant direction
        assert np.linalg.matrix_rank(jac, tol=1e-9) == 4


# --- dynamics ------------------------------------------------------------------------------
def test_reduced_model_matches_closed_chain(
    chain: ClosedChainWrist, wrist: wristdyn.Wrist, rng: np.random.Generator
) -> None:
    """wrist.actuator_acceleration(cylinder_inertia=True) equals the closed chain's s̈ to 1e-6; False differs."""
    worst, worst_without = 0.0, 0.0
    for _ in range(N):
        s, sd, forces = draw_state(rng, wrist)
        sdd_chain = chain.actuator_acceleration(s, sd, forces)
        sdd_reduced = wrist.actuator_acceleration(s, sd, forces, cylinder_inertia=True)
        sdd_tree = wrist.actuator_acceleration(s, sd, forces, cylinder_inertia=False)
        rel = np.abs(sdd_chain - sdd_reduced) / np.abs(sdd_reduced)
        np.testing.assert_allclose(sdd_chain, sdd_reduced, rtol=1e-6, atol=0.0)
        worst = max(worst, float(rel.max()))
        worst_without = max(worst_without, float((np.abs(sdd_tree - sdd_chain) / np.abs(sdd_chain))[:2].max()))
    print(f"\nmax relative |closed chain - reduced| = {worst:.3g}; without cylinder bodies: {worst_without:.3g}")
    assert worst_without > 0.05


def test_reduced_model_matches_closed_chain_with_damping_and_tool_load(rng: np.random.Generator) -> None:
    """With joint damping and a tool wrench, the reduced and the closed-chain s̈ still agree to 1e-6."""
    damped = wristdyn.model.wrist.load(joint_damping=(3.0, 2.0, 0.05))
    damped_chain = ClosedChainWrist(damped)
    for _ in range(5):
        s, sd, forces = draw_state(rng, damped)
        wrench = np.concatenate([_signed(rng, 20.0, 200.0, 3), _signed(rng, 1.0, 10.0, 3)])
        for load in (wrench[:3], wrench):
            expected = damped.actuator_acceleration(s, sd, forces, f_tool=load)
            np.testing.assert_allclose(damped_chain.actuator_acceleration(s, sd, forces, load), expected, rtol=1e-6)


def test_constrained_accelerations_follow_analytic_map(
    chain: ClosedChainWrist, wrist: wristdyn.Wrist, rng: np.random.Generator
) -> None:
    """The full constrained ÿ equals S·s̈ + Ṡ·ṡ (S from coordinates, Ṡ from velocity_map_derivative) to 1e-6."""
    bodies = chain.bodies
    for _ in range(N):
        s, sd, forces = draw_state(rng, wrist)
        y, v = chain.state_from_actuator(s, sd)
        ydd, _ = chain.forward_dynamics(y, v, chain.generalized_forces(y, v, forces))
        sdd = np.array([ydd[chain.rod_v[0]], ydd[chain.rod_v[1]], ydd[chain.roll_v]])
        big_s = bodies.coordinates(s)[1].copy()
        expected = big_s @ sdd + bodies.velocity_map_derivative(s, sd) @ sd
        np.testing.assert_allclose(ydd, expected, rtol=0.0, atol=1e-6 * np.max(np.abs(ydd)))
        np.testing.assert_allclose(v, big_s @ sd, rtol=0.0, atol=1e-15)


@pytest.mark.parametrize("k", [0, 1], ids=["pitch", "swing"])
def test_constraint_forces_reproduce_moment_arms(
    k: int, weightless: wristdyn.Wrist, weightless_chain: ClosedChainWrist, rng: np.random.Generator
) -> None:
    """At rest without gravity, F on a rod is held by τ = −F·moment_arm and the loop force is F along the axis."""
    chain = weightless_chain
    cj = chain.bodies.joints[k]
    linkage = cj.linkage
    base_frame = chain.model.getFrameId(weightless.cylinders[cj.name].base_pivot)
    data = chain.model.createData()
    for _ in range(10):
        s, _, forces = draw_state(rng, weightless)
        force = float(forces[k])
        y, v = chain.state_from_actuator(s, np.zeros(3))
        actuator = np.zeros(3)
        actuator[k] = force
        tau = chain.generalized_forces(y, v, actuator)
        tau[chain.wrist_v[k]] = -force * linkage.moment_arm(float(s[k]))
        ydd, lam = chain.forward_dynamics(y, v, tau)
        # Balanced: no motion (the scale of a free acceleration is |F| / M ~ 1e2).
        assert np.max(np.abs(ydd)) <= 1e-9
        # The wrist pushes back on the rod with exactly F along the axis, nothing across it.
        assert lam[k, 0] == pytest.approx(-force, rel=1e-12)
        assert abs(lam[k, 1]) <= 1e-10 * abs(force)
        assert abs(lam[k, 2]) <= 1e-6 * abs(force)
        assert np.max(np.abs(lam[1 - k])) <= 1e-10 * abs(force)
        # In Σ0 the force on the wrist at the rod pivot is F along (rod pivot − base pivot).
        pin.framesForwardKinematics(chain.model, data, y)
        axis = data.oMf[cj.pivot_frame].translation - data.oMf[base_frame].translation
        on_wrist = -data.oMf[cj.rod_end_frame].rotation @ lam[k]
        np.testing.assert_allclose(on_wrist, force * axis / np.linalg.norm(axis), rtol=0, atol=1e-9 * abs(force))
        # A 0.1 % wrong holding torque does move the joint: the test is not vacuous.
        tau[chain.wrist_v[k]] *= 1.001
        assert abs(chain.forward_dynamics(y, v, tau)[0][chain.wrist_v[k]]) > 1e-4


def test_simulated_motion_reproduces_angle_of_stroke(chain: ClosedChainWrist, wrist: wristdyn.Wrist) -> None:
    """Over 0.2 s under constant forces, α(t) = pitch.angle(x1(t)), β(t) = swing.angle(x2(t)), loops stay closed."""
    s0 = np.array([0.5 * wrist.linkage.pitch.stroke_max, 0.5 * wrist.linkage.swing.stroke_max, 0.3])
    _, _, hold = wrist.actuator_dynamics(s0, np.zeros(3))
    forces = hold + np.array([40.0, -25.0, 1e-2])
    dt = 1e-3
    for project in (False, True):
        traj = chain.simulate(s0, np.zeros(3), forces, 0.2, dt, project=project)
        assert traj.y.shape == (201, chain.model.nq)
        x1, x2 = traj.s[:, 0], traj.s[:, 1]
        assert np.ptp(x1) > 5e-3 and np.ptp(x2) > 5e-3  # it moved, and stayed inside the strokes:
        assert np.all((x1 > 0) & (x1 < wrist.linkage.pitch.stroke_max))
        assert np.all((x2 > 0) & (x2 < wrist.linkage.swing.stroke_max))
        assert np.max(np.abs(traj.y[:, 0] - wrist.linkage.pitch.angle(x1))) <= 1e-6
        assert np.max(np.abs(traj.y[:, 1] - wrist.linkage.swing.angle(x2))) <= 1e-6
        assert np.max(traj.loop_residual) <= 1e-6
    # The same motion from the reduced model's ODE (RK4 on s), to integrator accuracy.
    s, sd = s0.copy(), np.zeros(3)

    def f(s: np.ndarray, sd: np.ndarray) -> np.ndarray:
        return wrist.actuator_acceleration(s, sd, forces)

    for _ in range(200):
        k1v, k1a = sd, f(s, sd)
        k2v, k2a = sd + 0.5 * dt * k1a, f(s + 0.5 * dt * k1v, sd + 0.5 * dt * k1a)
        k3v, k3a = sd + 0.5 * dt * k2a, f(s + 0.5 * dt * k2v, sd + 0.5 * dt * k2a)
        k4v, k4a = sd + dt * k3a, f(s + dt * k3v, sd + dt * k3a)
        s = s + dt / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v)
        sd = sd + dt / 6.0 * (k1a + 2 * k2a + 2 * k3a + k4a)
    np.testing.assert_allclose(traj.s[-1], s, rtol=0, atol=1e-9)
    np.testing.assert_allclose(traj.sd[-1], sd, rtol=0, atol=1e-8)


def test_baumgarte_pulls_a_perturbed_state_back(weightless_chain: ClosedChainWrist) -> None:
    """Started 1e-5 rad off the loop, Baumgarte-stabilised integration closes the loops again (≤ 1e-9 m)."""
    chain = weightless_chain
    y, v = chain.state_from_actuator([0.03, 0.04, 0.3], [0.0, 0.0, 0.0])
    y[0] += 1e-5
    chain.set_baumgarte(1e4, 200.0)
    try:
        start = float(np.max(np.linalg.norm(chain.loop_residual(y), axis=1)))
        for _ in range(200):
            a, _ = chain.forward_dynamics(y, v, chain.generalized_forces(y, v, [0.0, 0.0, 0.0]))
            v = v + 1e-3 * a
            y = pin.integrate(chain.model, y, 1e-3 * v)
    finally:
        chain.set_baumgarte(0.0, 0.0)
    assert start > 5e-7
    assert np.max(np.linalg.norm(chain.loop_residual(y), axis=1)) <= 1e-9


# --- the cylinders' own inertia ------------------------------------------------------------
def test_cylinder_inertia_effect_is_positive_on_pitch(wrist: wristdyn.Wrist) -> None:
    """The cylinders' bodies add to M_s[0,0] everywhere and change the pitch holding force G_s[0]; roll is untouched."""
    effect = cylinder_inertia_effect(wrist, n=11)
    assert isinstance(effect, CylinderInertiaEffect)
    print("\n" + effect.table())
    # A grid point is the model's own diag M_s and G_s with and without the cylinder bodies.
    assert (effect.x1[0], effect.x1[-1]) == (0.0, wrist.linkage.pitch.stroke_max)
    i, j = 3, 8
    s = np.array([effect.x1[i], effect.x2[j], effect.roll])
    for flag, mass, gravity in (
        (True, effect.mass_with, effect.gravity_with),
        (False, effect.mass_without, effect.gravity_without),
    ):
        m_s, _, g_s = wrist.actuator_dynamics(s, np.zeros(3), cylinder_inertia=flag)
        np.testing.assert_allclose(mass[i, j], np.diag(m_s), rtol=1e-12, atol=0.0)
        np.testing.assert_allclose(gravity[i, j], g_s, rtol=1e-12, atol=1e-12 * np.abs(g_s).max())
    assert effect.mass_with.shape == (11, 11, 3)
    assert np.all(effect.mass_difference[:, :, 0] > 1.0)  # [kg]
    assert np.all(effect.mass_difference[:, :, 1] > 0.0)
    dm, _, _ = effect.max_mass_difference(0)
    dg, _, _ = effect.max_gravity_difference(0)
    assert dm > 10.0 and dg > 10.0  # [kg], [N]
    assert effect.max_mass_relative(0)[0] > 0.05
    assert np.max(np.abs(effect.mass_difference[:, :, 2])) <= 1e-12
    assert np.max(np.abs(effect.gravity_difference[:, :, 2])) <= 1e-12
    assert "M_s[0,0]" in effect.table() and "G_s[0]" in effect.table()


# --- errors --------------------------------------------------------------------------------
def test_invalid_inputs_are_refused(chain: ClosedChainWrist, wrist: wristdyn.Wrist) -> None:
    """A wrist without cylinder bodies, bad solver settings, shapes and time steps raise wristdyn errors."""
    bare = wristdyn.Wrist(wrist.model)
    with pytest.raises(ModelError, match=r"wrist\.cylinder_bodies"):
        ClosedChainWrist(bare)
    with pytest.raises(ModelError, match=r"wrist\.cylinder_bodies"):
        cylinder_inertia_effect(bare)
    with pytest.raises(ParameterError):
        cylinder_inertia_effect(wrist, n=1)
    with pytest.raises(ParameterError):
        ClosedChainWrist(wrist, mu=0.0)
    with pytest.raises(ParameterError):
        chain.set_baumgarte(-1.0, 0.0)
    with pytest.raises(InputShapeError):
        chain.loop_residual(np.zeros(3))
    y, v = chain.state_from_actuator([0.03, 0.04, 0.3], [0.0, 0.0, 0.0])
    with pytest.raises(InputShapeError):
        chain.forward_dynamics(y, v, np.zeros(3))
    with pytest.raises(ParameterError):
        chain.simulate([0.03, 0.04, 0.3], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], 0.1, 0.0)

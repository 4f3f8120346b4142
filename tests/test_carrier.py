"""The wrist on a carrier arm (wristdyn.carrier, wristdyn.viz.mounted) and the URDF checker over example-robot-data.

Regenerate the pinned checker verdicts with
``python -m wristdyn.carrier --verdicts > tests/data/erd_checker_verdicts.json``.
"""

from __future__ import annotations

import base64
import json
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import wristdyn
from wristdyn.carrier import (
    ARMS,
    MountedWrist,
    available_arms,
    default_placement,
    example_robot_data_dir,
    example_robot_data_urdfs,
    example_robot_data_version,
    load_arm,
    mount,
)
from wristdyn.design.urdf_check import check_urdf
from wristdyn.errors import InputShapeError, UnknownNameError, UsageError, WristdynError

VERDICTS = Path(__file__).parent / "data" / "erd_checker_verdicts.json"
N_ARM_SAMPLES = 8
"""Random (arm, wrist) states per property test."""
ATOL_TORQUE = 1e-9  # [N.m]: torques and wrenches here are 1–300 N·m / N
RTOL = 1e-10


# --- helpers ------------------------------------------------------------------------
def _signed(rng: np.random.Generator, low: float, high: float, size: int) -> np.ndarray:
    """Magnitudes uniform in [low, high] with random signs (never near zero)."""
    return rng.uniform(low, high, size) * rng.choice((-1.0, 1.0), size)


def _arm_state(rng: np.random.Generator, mounted: MountedWrist) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Arm angles (home + offsets of 0.1–0.5 rad), rates and accelerations of 0.2–1.5, no zeros, signs random."""
    q = mounted.arm.home + _signed(rng, 0.1, 0.5, mounted.nv_arm)
    return q, _signed(rng, 0.2, 1.5, mounted.nv_arm), _signed(rng, 0.2, 1.5, mounted.nv_arm)


def _floating_wrist(wrist: wristdyn.Wrist, gravity: np.ndarray) -> tuple[pin.Model, pin.Data]:
    """The standalone wrist on a free-flyer base (independent of appendModel), same armature, world gravity."""
    model = pin.buildModelFromXML(Path(wrist.urdf_path).read_text(), pin.JointModelFreeFlyer())
    model.armature = np.concatenate([np.zeros(6), wrist.model.armature])
    model.gravity = pin.Motion(gravity, np.zeros(3))
    return model, model.createData()


def _floating_state(
    mounted: MountedWrist, qa: np.ndarray, qda: np.ndarray, qdda: np.ndarray, qw: np.ndarray, qdw: np.ndarray, qddw
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Free-flyer (q, v, a) that moves the wrist's base exactly as the arm moves Σ0."""
    world_T_base, v_base, a_base = mounted.base_motion(qa, qda, qdda)
    xyzquat = pin.SE3ToXYZQUAT(pin.SE3(world_T_base[:3, :3], world_T_base[:3, 3]))
    q = np.concatenate([xyzquat, [qw[0], qw[1], math.cos(qw[2]), math.sin(qw[2])]])
    return q, np.concatenate([v_base, qdw]), np.concatenate([a_base, qddw])


def _mount_rotation(mounted: MountedWrist, qa: np.ndarray) -> np.ndarray:
    """R_mount, orientation of Σ0 in the world, from the mount frame's pose and the placement (not base_motion)."""
    world_T_mount = mounted.world_T_frame(mounted.mount_frame, qa, np.zeros(3))
    return world_T_mount[:3, :3] @ mounted.placement.rotation


# --- fixtures -----------------------------------------------------------------------
@pytest.fixture(scope="module")
def ur5(wrist: wristdyn.Wrist) -> MountedWrist:
    """The shipped wrist on a UR5's tool0 (kinematics and inertias only)."""
    return mount(wrist, "ur5", geometry=False)


@pytest.fixture(scope="module")
def kinova(wrist: wristdyn.Wrist) -> MountedWrist:
    """The shipped wrist on a Kinova Jaco2 (three continuous joints: nq_arm = 9, nv_arm = 6)."""
    return mount(wrist, "kinova", geometry=False)


@pytest.fixture(scope="module", params=["ur5", "kinova", "panda"])
def mounted(request: pytest.FixtureRequest, wrist: wristdyn.Wrist) -> MountedWrist:
    """The wrist on three arms of different structure (revolute, continuous, 7-DOF after stripping the hand)."""
    return mount(wrist, request.param, geometry=False)


# --- example-robot-data and the arm table -------------------------------------------------
def test_example_robot_data_is_located() -> None:
    """The data of example-robot-data is found through its distribution's files, with 69 URDFs in 6.0.0."""
    robots = example_robot_data_dir()
    assert robots.name == "robots" and robots.parent.name == "example-robot-data"
    urdfs = example_robot_data_urdfs()
    assert example_robot_data_version() == "6.0.0", (
        f"requirements.lock pins example-robot-data 6.0.0, found {example_robot_data_version()}: "
        "install from the lock (make install), or update the lock and re-pin the counts in this file"
    )
    assert len(urdfs) == 69
    assert {"ur5", "panda", "kinova", "so100"} <= set(available_arms())


def test_unknown_arm_lists_the_available_names(wrist: wristdyn.Wrist) -> None:
    """A missing arm name raises WristdynError listing every arm mount() knows."""
    with pytest.raises(WristdynError) as info:
        mount(wrist, "ur55")
    for name in available_arms():
        assert name in str(info.value)


def test_missing_frame_lists_the_frames(wrist: wristdyn.Wrist) -> None:
    """A mount frame the arm lacks raises UnknownNameError naming the arm's body frames."""
    with pytest.raises(UnknownNameError, match=r"unknown frame 'flange_x'; .*body frames: .*tool0"):
        mount(wrist, "ur5", frame="flange_x", geometry=False)


@pytest.mark.parametrize("name", sorted(ARMS))
def test_every_named_arm_carries_the_wrist_hanging_at_home(wrist: wristdyn.Wrist, name: str) -> None:
    """Each table arm mounts (nv = nv_arm + 3, its gripper stripped) and at its home pose z0 points down (±0.5°)."""
    assert name in available_arms(), f"{ARMS[name].urdf} is not in this example-robot-data (the lock pins 6.0.0)"
    mw = mount(wrist, name, geometry=False)
    assert mw.nv == mw.nv_arm + 3 and mw.model.nq == mw.nq_arm + 4
    frames = {f.name for f in mw.model.frames}
    assert {"wristdyn_tool", "wristdyn_O1", "wristdyn_base"} <= frames
    assert not frames & set(ARMS[name].strip_links)
    arm = mw.arm.model
    for j in range(1, arm.njoints):  # the home pose respects the bounded joints' limits
        joint = arm.joints[j]
        if joint.nq == 1:
            assert (
                arm.lowerPositionLimit[joint.idx_q] <= mw.arm.home[joint.idx_v] <= arm.upperPositionLimit[joint.idx_q]
            )
    z0 = mw.world_T_base(mw.arm.home)[:3, 2]
    assert float(z0 @ np.array([0.0, 0.0, -1.0])) > math.cos(math.radians(0.5)), z0
    # The mount face is where the wrist's rearmost point (the motor housing) sits.
    assert mw.placement.translation[2] == pytest.approx(
        ARMS[name].flange_pose.translation[2]
        + default_placement(wrist).translation[2] * ARMS[name].flange_rotation[2][2]
    )


def test_default_placement_puts_the_motor_housing_on_the_flange(wrist: wristdyn.Wrist) -> None:
    """The default standoff is the depth of the roll-motor housing's back face behind Σ0 (0.306 m)."""
    assert default_placement(wrist).translation == pytest.approx([0.0, 0.0, 0.306], abs=1e-12)


# --- the combined model ------------------------------------------------------------------
def test_wrist_block_of_mass_matrix_is_the_standalone_wrists(mounted: MountedWrist, rng, samples) -> None:
    """At any arm pose the wrist block of M equals the standalone wrist's M (rotated gravity), armature included."""
    w = mounted.wrist_velocity_indices
    assert mounted.wrist.model.armature[2] > 0.0
    np.testing.assert_array_equal(mounted.model.armature[w], mounted.wrist.model.armature)
    for q_w, _, _ in samples(N_ARM_SAMPLES):
        qa, _, _ = _arm_state(rng, mounted)
        reference = wristdyn.load(gravity=_mount_rotation(mounted, qa).T @ mounted.gravity_vector)
        m = mounted.mass_matrix(qa, q_w)
        np.testing.assert_allclose(m, m.T, rtol=0.0, atol=1e-13)
        np.testing.assert_allclose(m[np.ix_(w, w)], reference.mass_matrix(q_w), rtol=1e-12, atol=1e-13)


def test_payload_comes_along(wrist: wristdyn.Wrist, rng, samples) -> None:
    """A wrist carrying a payload mounts with it: M_ww is the payload wrist's, and the flange carries its weight."""
    loaded = wrist.with_payload(4.0, np.diag([0.02, 0.03, 0.01]))
    heavy, light = mount(loaded, "ur5", geometry=False), mount(wrist, "ur5", geometry=False)
    w = heavy.wrist_velocity_indices
    zeros = np.zeros(heavy.nv_arm)
    for q_w, _, _ in samples(3):
        qa, _, _ = _arm_state(rng, heavy)
        np.testing.assert_allclose(heavy.mass_matrix(qa, q_w)[np.ix_(w, w)], loaded.mass_matrix(q_w), rtol=1e-12)
        extra = heavy.flange_wrench(qa, zeros, zeros, q_w, np.zeros(3), np.zeros(3)) - light.flange_wrench(
            qa, zeros, zeros, q_w, np.zeros(3), np.zeros(3)
        )
        r = heavy.world_T_frame(heavy.mount_frame, qa, q_w)[:3, :3]
        np.testing.assert_allclose(extra[:3], r.T @ (4.0 * heavy.gravity_vector), rtol=1e-12, atol=1e-10)


def test_wrist_gravity_follows_the_arm_pose(mounted: MountedWrist, rng, samples) -> None:
    """With the arm at rest, the wrist's gravity torques equal wristdyn.load(gravity=R_mountᵀ·g).gravity(q_w)."""
    w = mounted.wrist_velocity_indices
    zeros_arm = np.zeros(mounted.nv_arm)
    for q_w, _, _ in samples(N_ARM_SAMPLES):
        qa, _, _ = _arm_state(rng, mounted)
        g_base = _mount_rotation(mounted, qa).T @ mounted.gravity_vector
        np.testing.assert_allclose(mounted.base_gravity(qa), g_base, rtol=0.0, atol=1e-12)
        expected = wristdyn.load(gravity=g_base).gravity(q_w)
        assert np.all(np.abs(expected[:2]) > 1e-2)  # no special zeros (γ's is small: the roll COM is 0.46 mm off axis)
        np.testing.assert_allclose(mounted.gravity(qa, q_w)[w], expected, rtol=RTOL, atol=ATOL_TORQUE)
        _, bias = mounted.wrist_dynamics(qa, zeros_arm, zeros_arm, q_w, np.zeros(3))
        np.testing.assert_allclose(bias, expected, rtol=RTOL, atol=ATOL_TORQUE)


def test_wrist_dynamics_equal_the_floating_base_wrists(mounted: MountedWrist, rng, samples) -> None:
    """Under a prescribed arm motion, M_ww·q̈_w + bias_w is the free-flyer wrist's RNEA with Σ0 moved by the arm."""
    ff, ffd = _floating_wrist(mounted.wrist, mounted.gravity_vector)
    w = mounted.wrist_velocity_indices
    for q_w, qd_w, qdd_w in samples(N_ARM_SAMPLES):
        qa, qda, qdda = _arm_state(rng, mounted)
        m_ww, bias = mounted.wrist_dynamics(qa, qda, qdda, q_w, qd_w)
        tau = m_ww @ qdd_w + bias
        q, v, a = _floating_state(mounted, qa, qda, qdda, q_w, qd_w, qdd_w)
        np.testing.assert_allclose(tau, pin.rnea(ff, ffd, q, v, a)[6:], rtol=RTOL, atol=ATOL_TORQUE)
        full = mounted.inverse_dynamics(qa, qda, qdda, q_w, qd_w, qdd_w)
        np.testing.assert_allclose(tau, full[w], rtol=RTOL, atol=ATOL_TORQUE)
        # The arm's motion matters: bias_w differs from the standalone wrist's at the same rotated gravity.
        still = wristdyn.load(gravity=mounted.base_gravity(qa))
        standalone = still.coriolis_matrix(q_w, qd_w) @ qd_w + still.gravity(q_w)
        assert np.max(np.abs(bias - standalone)) > 0.1


def test_wrist_dynamics_include_joint_damping(wrist: wristdyn.Wrist, rng, samples) -> None:
    """bias_w carries the wrist's viscous joint damping B·q̇_w, as Wrist.inverse_dynamics does."""
    damping = np.array([3.0, 2.0, 0.5])
    damped = mount(wristdyn.load(joint_damping=damping), "ur5", geometry=False)
    plain = mount(wrist, "ur5", geometry=False)
    for q_w, qd_w, _ in samples(4):
        qa, qda, qdda = _arm_state(rng, plain)
        _, b_damped = damped.wrist_dynamics(qa, qda, qdda, q_w, qd_w)
        _, b_plain = plain.wrist_dynamics(qa, qda, qdda, q_w, qd_w)
        np.testing.assert_allclose(b_damped - b_plain, damping * qd_w, rtol=1e-12, atol=1e-12)


def test_flange_wrench_is_newton_euler_of_the_whole_wrist(mounted: MountedWrist, rng, samples) -> None:
    """The flange wrench equals Σ over wrist bodies (base included) of I·a + v×*I·v − m·g, and dḣ_G − m·g at the COM."""
    model, data = mounted.model, mounted.model.createData()
    g = pin.Motion(mounted.gravity_vector, np.zeros(3))
    base_inertia = mounted.wrist.model.inertias[0]
    wrist_joints = [model.getJointId(n) for n in mounted.wrist_joint_names]
    ff, ffd = _floating_wrist(mounted.wrist, mounted.gravity_vector)
    for q_w, qd_w, qdd_w in samples(N_ARM_SAMPLES):
        qa, qda, qdda = _arm_state(rng, mounted)
        on_wrist = mounted.flange_wrench(qa, qda, qdda, q_w, qd_w, qdd_w, acting_on="wrist")
        on_arm = mounted.flange_wrench(qa, qda, qdda, q_w, qd_w, qdd_w)
        np.testing.assert_array_equal(on_arm, -on_wrist)
        # Sum over bodies, each in its own frame, moved to the world, then to the mount frame.
        q = mounted.configuration(qa, q_w)
        v = mounted.velocity(qda, qd_w)
        a = mounted.velocity(qdda, qdd_w)
        pin.forwardKinematics(model, data, q, v, a)
        pin.updateFramePlacements(model, data)
        bodies = [(model.inertias[j], data.oMi[j], data.v[j], data.a[j]) for j in wrist_joints]
        fid = mounted.base_frame_id
        bodies.append(
            (
                base_inertia,
                data.oMf[fid],
                pin.getFrameVelocity(model, data, fid, pin.ReferenceFrame.LOCAL),
                pin.getFrameAcceleration(model, data, fid, pin.ReferenceFrame.LOCAL),
            )
        )
        total = pin.Force.Zero()
        for inertia, o_M_b, vel, acc in bodies:
            f = inertia * (acc - o_M_b.actInv(g)) + vel.cross(inertia * vel)
            total += o_M_b.act(f)
        world_M_mount = data.oMf[mounted.mount_frame_id]
        np.testing.assert_allclose(on_wrist, world_M_mount.actInv(total).vector, rtol=RTOL, atol=ATOL_TORQUE)
        # Centroidal momentum rate of the free-flyer wrist (an independent model).
        qf, vf, af = _floating_state(mounted, qa, qda, qdda, q_w, qd_w, qdd_w)
        dh = pin.computeCentroidalMomentumTimeVariation(ff, ffd, qf, vf, af)
        mass, com = ffd.mass[0], ffd.com[0]
        force = dh.linear - mass * mounted.gravity_vector
        p = world_M_mount.translation
        moment = dh.angular + np.cross(com - p, force)
        r = world_M_mount.rotation
        np.testing.assert_allclose(on_wrist, np.concatenate([r.T @ force, r.T @ moment]), rtol=RTOL, atol=ATOL_TORQUE)


def test_flange_wrench_at_rest_is_the_wrists_weight(ur5: MountedWrist, rng, samples) -> None:
    """At rest the wrist loads the flange with its weight m·g at its centre of mass (m = 29.62 kg)."""
    zeros = np.zeros(ur5.nv_arm)
    ff, ffd = _floating_wrist(ur5.wrist, ur5.gravity_vector)
    mass = sum(ff.inertias[i].mass for i in range(1, ff.njoints))
    assert mass == pytest.approx(29.62, abs=0.01)
    for q_w, _, _ in samples(4):
        qa, _, _ = _arm_state(rng, ur5)
        wrench = ur5.flange_wrench(qa, zeros, zeros, q_w, np.zeros(3), np.zeros(3))
        world_T_mount = ur5.world_T_frame(ur5.mount_frame, qa, q_w)
        r, p = world_T_mount[:3, :3], world_T_mount[:3, 3]
        qf, _, _ = _floating_state(ur5, qa, zeros, zeros, q_w, np.zeros(3), np.zeros(3))
        com = pin.centerOfMass(ff, ffd, qf)
        weight = mass * ur5.gravity_vector
        np.testing.assert_allclose(wrench[:3], r.T @ weight, rtol=1e-12, atol=1e-10)
        np.testing.assert_allclose(wrench[3:], r.T @ np.cross(com - p, weight), rtol=1e-12, atol=1e-10)


def test_combined_equations_of_motion_hold(mounted: MountedWrist, rng, samples) -> None:
    """For all joints, RNEA = M·q̈ + C·q̇ + G, Ṁ − 2C is skew, and G is the gradient of the potential energy."""
    for q_w, qd_w, qdd_w in samples(3):
        qa, qda, qdda = _arm_state(rng, mounted)
        v, a = mounted.velocity(qda, qd_w), mounted.velocity(qdda, qdd_w)
        m = mounted.mass_matrix(qa, q_w)
        c = mounted.coriolis_matrix(qa, qda, q_w, qd_w)
        g = mounted.gravity(qa, q_w)
        tau = mounted.inverse_dynamics(qa, qda, qdda, q_w, qd_w, qdd_w)
        np.testing.assert_allclose(tau, m @ a + c @ v + g, rtol=1e-10, atol=1e-9)
        q = mounted.configuration(qa, q_w)
        h = 1e-6
        m_dot = (
            pin.crba(mounted.model, pin.Data(mounted.model), pin.integrate(mounted.model, q, h * v))
            - pin.crba(mounted.model, pin.Data(mounted.model), pin.integrate(mounted.model, q, -h * v))
        ) / (2 * h)
        m_dot = np.triu(m_dot) + np.triu(m_dot, 1).T
        skew = m_dot - 2.0 * c
        np.testing.assert_allclose(skew, -skew.T, rtol=0.0, atol=1e-6)
        d = pin.Data(mounted.model)
        grad = np.array(
            [
                (
                    pin.computePotentialEnergy(mounted.model, d, pin.integrate(mounted.model, q, h * e))
                    - pin.computePotentialEnergy(mounted.model, d, pin.integrate(mounted.model, q, -h * e))
                )
                / (2 * h)
                for e in np.eye(mounted.nv)
            ]
        )
        np.testing.assert_allclose(grad, g, rtol=1e-6, atol=1e-6)


def test_combined_results_are_fresh_arrays(mounted: MountedWrist, rng, samples) -> None:
    """Every whole-tree call returns an array the caller owns (writing into it changes no later result); M symmetric."""
    ((q_w, qd_w, qdd_w),) = samples(1)
    qa, qda, qdda = _arm_state(rng, mounted)
    calls = [
        lambda: mounted.mass_matrix(qa, q_w),
        lambda: mounted.coriolis_matrix(qa, qda, q_w, qd_w),
        lambda: mounted.gravity(qa, q_w),
        lambda: mounted.inverse_dynamics(qa, qda, qdda, q_w, qd_w, qdd_w),
        lambda: mounted.wrist_dynamics(qa, qda, qdda, q_w, qd_w)[0],
        lambda: mounted.tool_jacobian(qa, q_w),
        lambda: mounted.frame_jacobian("wristdyn_tool", qa, q_w),
        lambda: mounted.joint_jacobian("wristdyn_roll", qa, q_w),
    ]
    for call in calls:
        first = call()
        expected = first.copy()
        first[...] = 7.0
        np.testing.assert_array_equal(call(), expected)
    m = mounted.mass_matrix(qa, q_w)
    np.testing.assert_array_equal(m, m.T)
    mww = mounted.wrist_dynamics(qa, qda, qdda, q_w, qd_w)[0]
    np.testing.assert_array_equal(mww, mww.T)


def test_tool_jacobian_over_all_joints(mounted: MountedWrist, rng, samples) -> None:
    """The tool Jacobian maps q̇ to P's velocity (finite differences), and its wrist columns are R_mount·J_wrist."""
    w = mounted.wrist_velocity_indices
    for q_w, qd_w, _ in samples(3):
        qa, qda, _ = _arm_state(rng, mounted)
        jac = mounted.tool_jacobian(qa, q_w)
        assert jac.shape == (6, mounted.nv)
        h = 1e-6
        dp = (
            mounted.tool_position(qa + h * qda, q_w + h * qd_w) - mounted.tool_position(qa - h * qda, q_w - h * qd_w)
        ) / (2 * h)
        np.testing.assert_allclose(jac[:3] @ mounted.velocity(qda, qd_w), dp, rtol=1e-7, atol=1e-8)
        r = _mount_rotation(mounted, qa)
        j_wrist = mounted.wrist.tool_jacobian(q_w)
        np.testing.assert_allclose(jac[:3, w], r @ j_wrist[:3], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(jac[3:, w], r @ j_wrist[3:], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(mounted.frame_jacobian("wristdyn_tool", qa, q_w), jac, rtol=0.0, atol=0.0)
        joint_jac = mounted.joint_jacobian("wristdyn_roll", qa, q_w)
        np.testing.assert_allclose(joint_jac[3:], jac[3:], rtol=0.0, atol=1e-12)  # same body: same ω


def test_arm_angles_and_pinocchio_configuration_agree(kinova: MountedWrist, rng, samples) -> None:
    """Continuous arm joints take either angles (nv_arm) or Pinocchio's (cos, sin) configuration (nq_arm)."""
    assert (kinova.nv_arm, kinova.nq_arm) == (6, 9)
    arm = kinova.arm.model
    for q_w, qd_w, _ in samples(3):
        qa, qda, qdda = _arm_state(rng, kinova)
        qp = np.concatenate(
            [
                [qa[arm.joints[j].idx_v]]
                if arm.joints[j].nq == 1
                else [math.cos(qa[arm.joints[j].idx_v]), math.sin(qa[arm.joints[j].idx_v])]
                for j in range(1, arm.njoints)
            ]
        )
        np.testing.assert_array_equal(kinova.configuration(qa, q_w), kinova.configuration(qp, q_w))
        m1, b1 = kinova.wrist_dynamics(qa, qda, qdda, q_w, qd_w)
        m2, b2 = kinova.wrist_dynamics(qp, qda, qdda, q_w, qd_w)
        np.testing.assert_array_equal(m1, m2)
        np.testing.assert_array_equal(b1, b2)
    with pytest.raises(InputShapeError, match="q_arm"):
        kinova.wrist_dynamics(np.zeros(7), np.zeros(6), np.zeros(6), np.zeros(3), np.zeros(3))


def test_mount_from_urdf_path_and_model_match_the_named_arm(
    wrist: wristdyn.Wrist, ur5: MountedWrist, rng, samples
) -> None:
    """mount() with the UR5's URDF path or its Pinocchio model gives the same dynamics as mount(wrist, "ur5")."""
    path = example_robot_data_dir() / ARMS["ur5"].urdf
    by_path = mount(wrist, path, geometry=False)
    by_model = mount(wrist, load_arm("ur5", geometry=False).model)
    assert by_path.mount_frame == by_model.mount_frame == "tool0"
    for q_w, qd_w, qdd_w in samples(2):
        qa, qda, qdda = _arm_state(rng, ur5)
        expected = ur5.flange_wrench(qa, qda, qdda, q_w, qd_w, qdd_w)
        for other in (by_path, by_model):
            np.testing.assert_allclose(
                other.flange_wrench(qa, qda, qdda, q_w, qd_w, qdd_w), expected, rtol=0, atol=1e-12
            )
    moved = mount(wrist, "ur5", frame="wrist_3_link", placement=np.eye(4), geometry=False)
    assert moved.placement == pin.SE3.Identity()


# --- the URDF checker over the example-robot-data corpus ----------------------------------------
def test_checker_verdicts_on_example_robot_data_are_pinned() -> None:
    """The checker runs on every example-robot-data URDF; per file (errors, warnings, fields) match the pinned table."""
    pinned = json.loads(VERDICTS.read_text())
    version = example_robot_data_version()
    assert version == pinned["example_robot_data_version"], (
        f"verdicts pinned for example-robot-data {pinned['example_robot_data_version']} (requirements.lock), "
        f"found {version}: install from the lock, or after updating the lock refresh the pinned verdicts with "
        f"`{pinned['regenerate']}` and review the diff"
    )
    robots = example_robot_data_dir()
    found: dict[str, dict[str, object]] = {}
    for path in example_robot_data_urdfs():
        findings = check_urdf(path)  # must not raise
        found[path.relative_to(robots).as_posix()] = {
            "errors": sum(f.severity == "error" for f in findings),
            "warnings": sum(f.severity == "warning" for f in findings),
            "fields": sorted({f.field for f in findings}),
        }
    assert sorted(found) == sorted(pinned["files"]), "the corpus changed: " + pinned["regenerate"]
    changed = {k: (pinned["files"][k], v) for k, v in found.items() if v != pinned["files"][k]}
    assert not changed, f"checker verdicts changed (pinned, now): {changed}; if intended: {pinned['regenerate']}"
    assert sum(1 for v in found.values() if v["errors"] or v["warnings"]) == 55


# --- pictures ---------------------------------------------------------------------------------------
def _colour_counts(png: Path) -> dict[str, int]:
    """Pixels below the legend that are dark (arm housings), the motor's orange, or a chamber's supply red."""
    from PIL import Image

    rgb = np.asarray(Image.open(png).convert("RGB"), dtype=float)[60:] / 255.0
    mx, mn = rgb.max(axis=-1), rgb.min(axis=-1)
    sat = (mx - mn) / np.maximum(mx, 1e-9)
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    return {
        "dark": int((mx < 0.2).sum()),
        "orange": int(((r > 0.6) & (g > 0.25) & (g < 0.6) & (b < 0.25) & (sat > 0.6)).sum()),
        "red": int(((r > 0.7) & (g < 0.2) & (b < 0.2)).sum()),
    }


@pytest.fixture(scope="module")
def ur5_html(wrist: wristdyn.Wrist, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """An offline replay of the wrist on a UR5 (meshes); chambers A at supply, B at tank pressure."""
    from wristdyn.viz import default_pressure_range, export_mounted_html

    mw = mount(wrist, "ur5")
    low, high = default_pressure_range()
    t = np.linspace(0.0, 1.0, 11)
    qa = mw.arm.home[None, :] + np.outer(np.sin(np.pi * t), np.full(mw.nv_arm, 0.2))
    qw = np.column_stack([0.3 * t, -0.2 * t, 1.5 * t])
    pressures = {
        key: np.full_like(t, high if key.endswith("_a") else low)
        for key in ("pitch_a", "pitch_b", "swing_a", "swing_b")
    }
    return export_mounted_html(
        mw, qa, qw, t, tmp_path_factory.mktemp("mount") / "ur5.html", pressures=pressures, fps=10
    )


def test_mounted_html_is_offline_with_arm_and_wrist(ur5_html: Path) -> None:
    """The mounted replay holds no URL, animates last, and carries the arm's meshes and the wrist's nodes."""
    html = ur5_html.read_text(encoding="utf-8")
    assert not re.search(r"https?://", html)
    import umsgpack  # meshcat's own dependency

    block = html[html.index("var commands = [") : html.index("];", html.index("var commands = ["))]
    commands = [umsgpack.unpackb(base64.b64decode(b)) for b in re.findall(r'"([A-Za-z0-9+/=]{8,})"', block)]
    assert commands[-1]["type"] == "set_animation" and all(c["type"] != "set_animation" for c in commands[:-1])
    paths = {c.get("path", "") for c in commands if c["type"] == "set_object"}
    assert any("/visuals/wrist_3_link" in p for p in paths)  # a UR5 mesh
    assert any("/visuals/wristdyn_roll_link" in p for p in paths)  # a wrist link
    assert any(p.endswith("/cylinders/pitch/chamber_a") for p in paths)


def test_mounted_screenshot_shows_arm_wrist_and_pressure(ur5_html: Path, tmp_path: Path) -> None:
    """A headless screenshot shows the UR5's dark housings, the wrist's orange motor and red pressurised chambers."""
    from wristdyn.viz import BrowserNotFoundError, find_chromium, render_png

    try:
        find_chromium()
    except BrowserNotFoundError as exc:
        pytest.skip(str(exc))
    png = render_png(ur5_html, tmp_path / "ur5.png", time=0.5, size=(800, 600))
    counts = _colour_counts(png)
    assert counts["dark"] > 2000 and counts["orange"] > 1500 and counts["red"] > 300, counts


def test_live_mounted_viewer_draws_and_close_stops_its_server(wrist: wristdyn.Wrist) -> None:
    """A live MountedViewer serves the scene, displays and replays, and close() ends the meshcat server it started."""
    from wristdyn.viz import MountedViewer

    mw = mount(wrist, "panda")
    with MountedViewer(mw) as viewer:
        assert re.fullmatch(r"http://127\.0\.0\.1:\d+/static/", viewer.url), viewer.url
        proc = viewer.server_process
        assert proc is not None and proc.poll() is None
        t = np.linspace(0.0, 0.1, 4)
        viewer.play(t, np.tile(mw.arm.home, (4, 1)), np.column_stack([t, -t, 3 * t]), speed=2.0)
        viewer.display(mw.arm.home, [0.2, -0.1, 0.4], {"pitch_a": 1e7})
        with pytest.raises(InputShapeError):
            viewer.display(np.zeros(3), np.zeros(3))
    assert viewer.closed and proc.poll() is not None
    with pytest.raises(WristdynError, match="closed"):
        viewer.display(mw.arm.home, np.zeros(3))


def _arm_sine(mounted_arm: str, amplitude: np.ndarray, frequency: float):
    from wristdyn.carrier import ARMS

    home = np.asarray(ARMS[mounted_arm].home, dtype=float)
    omega = 2 * math.pi * frequency

    def arm(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return (
            home + amplitude * np.sin(omega * t),
            amplitude * omega * np.cos(omega * t),
            -amplitude * omega**2 * np.sin(omega * t),
        )

    return home, arm


def test_simulation_on_a_moving_arm_closes_its_power_balance():
    """The hydraulic wrist on a moving UR5 (1 Hz, all six joints) holds its pose; pump + carrier work balance.

    engine="auto" runs it on the compiled driver (base_motion sampled once per control period, cubic
    Hermite in between, the root's acceleration its exact derivative): the energy balance closes to
    1e-11 relative (1.2e-12 measured; 2.1e-6 with the earlier linear interpolation).
    """
    wrist = wristdyn.load()
    mounted = mount(wrist, "ur5", geometry=False)
    _, arm = _arm_sine("ur5", np.array([0.3, 0.2, -0.25, 0.2, 0.3, 0.4]), 1.0)
    q0 = np.radians([10.0, -5.0, 20.0])
    result = wristdyn.simulate(
        wrist, wristdyn.trajectory.Hold(q0), 0.15, payload=5.0, base_motion=lambda t: mounted.base_motion(*arm(t))
    )
    assert result.info["engine"] == "compiled-driver"
    balance = result.energy_balance()
    assert abs(balance["relative_residual"]) < 1e-11, balance
    assert abs(balance["external_work"]) > 1e-4  # the carrier does work on the wrist
    assert abs(result.volume_balance()["relative_residual"]) < 1e-3
    assert np.abs(result.tracking_error).max() < math.radians(0.5)


def _ideal_sensors() -> wristdyn.AngleSensors:
    """Sensors without quantisation, noise or hold: a tiny change of q cannot flip a reading into another command."""
    from wristdyn.control.controller import IDEAL_SENSOR

    return wristdyn.AngleSensors((IDEAL_SENSOR,) * 3)


def test_base_sample_rates_are_the_time_derivatives_of_its_values(wrist: wristdyn.Wrist):
    """base_sample's rates (a0, R0ᵀ·g × ω, R0ᵀ·g·v_lin) are central differences of its values on the UR5's motion.

    The conventions the Hermite cubics rest on: Pinocchio LOCAL's a0 is dv0/dt of the body-frame v0,
    d(R0ᵀ·g)/dt = R0ᵀ·g × ω (not ω × R0ᵀ·g) and d(g·p0)/dt = R0ᵀ·g·v_lin. A step of 1e-5 s gives an
    O(h²) difference of ~1e-6 against rates of 1–100; the opposite sign of the gravity's would be off by ~10.
    """
    from wristdyn.sim.base_motion import base_sample

    mounted = mount(wrist, "ur5", geometry=False)
    _, arm = _arm_sine("ur5", np.array([0.3, 0.2, -0.25, 0.2, 0.3, 0.4]), 3.0)
    motion = lambda t: mounted.base_motion(*arm(t))  # noqa: E731
    gravity = np.array([0.0, 0.0, -9.80665])
    h = 1e-5  # [s]
    for t in np.random.default_rng(7).uniform(0.0, 0.3, 5):
        values, rates = base_sample(motion, t, gravity)
        difference = (base_sample(motion, t + h, gravity)[0] - base_sample(motion, t - h, gravity)[0]) / (2 * h)
        np.testing.assert_allclose(difference, rates, rtol=0.0, atol=1e-5 * max(1.0, np.max(np.abs(rates))))
        assert np.max(np.abs(rates[6:9])) > 1.0  # the gravity turns in Σ0 [m/s^3]
        np.testing.assert_array_equal(values[6:9], mounted.base_motion(*arm(t))[0][:3, :3].T @ gravity)


def test_packed_base_cubics_are_hermite_with_the_exact_derivative(wrist: wristdyn.Wrist):
    """The compiled _base_inputs of a packed period: the samples at both ends, dv0/dt − g as root acceleration.

    At dt = 0 and dt = T the root inputs are (v0, a0 − (R0ᵀ·g, 0)) of the samples (1e-12 relative); inside,
    the acceleration with the cubic's R0ᵀ·g added back is the central difference of the velocity (1e-5, the
    difference's round-off), that R0ᵀ·g is the exact one to 1e-6 m/s^2; and the largest mid-period
    error of v0 against the exact motion falls by 16 (within [13, 19]) when T halves (T = 4, 2 ms): fourth order.
    """
    from wristdyn.model import compiled_dynamics as fast
    from wristdyn.sim.base_motion import _base_inputs, base_sample, hermite_coefficients, pack_base
    from wristdyn.sim.packing import G_CIRCUIT

    mounted = mount(wrist, "ur5", geometry=False)
    _, arm = _arm_sine("ur5", np.array([0.3, 0.2, -0.25, 0.2, 0.3, 0.4]), 3.0)
    motion = lambda t: mounted.base_motion(*arm(t))  # noqa: E731
    gravity = np.array([0.0, 0.0, -9.80665])
    nq = 5
    velocity, acceleration = nq + fast.ROOT_VELOCITY, nq + fast.ROOT_ACCELERATION
    y = np.zeros(nq + fast.ROOT_INPUTS)
    params = np.zeros(G_CIRCUIT)

    def inputs(t: float) -> tuple[np.ndarray, np.ndarray]:
        _base_inputs(params, nq, y, t)
        return y[velocity : velocity + 6].copy(), y[acceleration : acceleration + 6].copy()

    errors = []
    t0 = 0.041  # [s]
    for period in (4e-3, 2e-3):
        start, end = base_sample(motion, t0, gravity), base_sample(motion, t0 + period, gravity)
        cubic = hermite_coefficients(start, end, period)
        pack_base(params, t0, cubic)
        for t, (values, rates) in ((t0, start), (t0 + period, end)):
            v, a = inputs(t)
            expected = np.concatenate([rates[:3] - values[6:9], rates[3:6]])
            np.testing.assert_allclose(v, values[:6], rtol=1e-12, atol=1e-12)
            np.testing.assert_allclose(a, expected, rtol=1e-12, atol=1e-9)
        h = 1e-6 * period
        worst = 0.0
        for t in t0 + period * np.linspace(0.1, 0.9, 9):
            v, a = inputs(t)
            dt = t - t0
            g_base = cubic[0, 6:9] + dt * (cubic[1, 6:9] + dt * (cubic[2, 6:9] + dt * cubic[3, 6:9]))
            difference = (inputs(t + h)[0] - inputs(t - h)[0]) / (2 * h)
            np.testing.assert_allclose(a + np.concatenate([g_base, np.zeros(3)]), difference, rtol=0.0, atol=1e-5)
            np.testing.assert_allclose(g_base, motion(t)[0][:3, :3].T @ gravity, rtol=0.0, atol=1e-6)
            worst = max(worst, float(np.max(np.abs(v - motion(t)[1]))))
        errors.append(worst)
    assert errors[0] > 1e-10, errors
    assert 13.0 <= errors[0] / errors[1] <= 19.0, errors


def test_moving_base_driver_agrees_with_the_python_engine_to_fourth_order():
    """The compiled driver on the moving UR5 is the Python engine's run to O(T⁴), energy balance included.

    The driver packs the carrier's v0, R0ᵀ·g and g·p0 as cubic Hermites through each control period
    (the root's acceleration dv0/dt of the cubic); the Python engine calls base_motion at every stage.
    With the same PID (feedforward), ideal sensors and a 1e-11 integrator tolerance (so that the
    interpolation shows above the integration error) at 500 Hz and 1 kHz, the largest |Δq| between the
    engines falls by ≥ 12 (19 measured) and the driver's energy-balance residual by 16 (within [14, 18];
    16.0 measured, 1.6e-10 → 1.0e-11) when T halves; the stored energies (in the world) agree to 1e-7
    relative (4.4e-8 measured at 500 Hz, on the records between control instants: the cubic's O(T⁴) error).
    """
    wrist = wristdyn.load()
    mounted = mount(wrist, "ur5", geometry=False)
    _, arm = _arm_sine("ur5", np.array([0.3, 0.2, -0.25, 0.2, 0.3, 0.4]), 3.0)
    q0 = np.radians([10.0, -5.0, 20.0])
    hyd = wristdyn.default_hydraulics()
    gaps, residuals = [], []
    for rate in (500.0, 1000.0):
        runs = {}
        for engine in ("auto", "python"):
            controller = wristdyn.PIDController(wrist.with_payload(5.0), hyd, feedforward=True, sample_rate=rate)
            runs[engine] = wristdyn.simulate(
                wrist,
                wristdyn.trajectory.Hold(q0),
                0.1,
                payload=5.0,
                controller=controller,
                sensors=_ideal_sensors(),
                base_motion=lambda t: mounted.base_motion(*arm(t)),
                engine=engine,
                tolerance=1e-11,
            )
        driver, exact = runs["auto"], runs["python"]
        assert driver.info["engine"] == "compiled-driver" and exact.info["engine"] == "python"
        for name in ("kinetic", "potential"):  # in the world, as Plant.stored_energies
            np.testing.assert_allclose(driver.energy[name], exact.energy[name], rtol=1e-7, atol=1e-9)
        gaps.append(float(np.max(np.abs(driver.q - exact.q))))
        residuals.append(abs(driver.energy_balance()["relative_residual"]))
        assert abs(exact.energy_balance()["relative_residual"]) < 1e-13
    assert gaps[0] > 1e-12 and residuals[1] > 1e-13, (gaps, residuals)  # the interpolation shows above round-off
    assert gaps[0] / gaps[1] >= 12.0, gaps
    assert 14.0 <= residuals[0] / residuals[1] <= 18.0, residuals


def test_compiled_rhs_on_a_moving_base_is_the_python_plants():
    """At the instant the base block is packed, the compiled rhs (moving-root kernels) is Plant.rhs on a free flyer.

    dx — strokes, rates, accelerations, pressures and the external-power quadrature that holds the carrier's
    power v0·(f_bias + M_bw·S·s̈) — agrees to 1e-12 relative on the moving UR5, with a payload, a tool wrench and
    the wrist moving; the carrier's power is a large share of the external power. The Python plant's
    equilibrium, not the compiled one, serves a moving base (the compiled one refuses it).
    """
    from wristdyn.sim.compiled import compiled_equilibrium
    from wristdyn.sim.compiled_plant import CompiledPlant
    from wristdyn.sim.plant import Plant
    from wristdyn.sim.simulation import equilibrium_state
    from wristdyn.state import N_CORE

    wrist = wristdyn.load()
    mounted = mount(wrist, "ur5", geometry=False)
    _, arm = _arm_sine("ur5", np.array([0.3, 0.2, -0.25, 0.2, 0.3, 0.4]), 1.0)
    t = 0.13
    pose, v0, a0 = mounted.base_motion(*arm(t))
    motion = lambda _t: (pose, v0, a0)  # noqa: E731 - the base at t, for every t
    wrench = np.array([40.0, -25.0, 60.0, 1.5, -2.0, 0.5])
    hyd = wristdyn.default_hydraulics()
    plant = Plant(wrist.with_payload(3.0), hyd, lambda _t: wrench, base_motion=motion)
    cplant = CompiledPlant(plant, f_tool=wrench, unloaded=wrist, payload=3.0)
    x, u = equilibrium_state(plant, wrist.actuator_from_joint(np.radians([10.0, -5.0, 20.0])))
    x = x.copy()
    x[3:6] = [0.02, -0.03, 0.4]  # moving strokes and roll [m/s, rad/s]
    for command in (u, u + 0.05):
        expected = plant.rhs(0.0, x, command)
        got = cplant.rhs(0.0, x, command)
        scale = np.maximum(np.abs(expected), 1e-6 * np.max(np.abs(expected)))
        np.testing.assert_array_less(np.abs(got - expected) / scale, 1e-12)
    _, _, f_ext, qd = plant.mechanics(0.0, x[0:3], x[3:6])
    carrier = expected[N_CORE + 8] - float(x[3:6] @ f_ext) - float(plant.damping @ (qd * qd))
    assert abs(carrier) > 0.1 * abs(expected[N_CORE + 8]) and abs(carrier) > 1.0  # [W]
    with pytest.raises(UsageError, match="moving base"):
        compiled_equilibrium(cplant, x[0:3])


def test_static_carrier_equals_rotated_gravity():
    """A carrier at rest is the fixed wrist with gravity rotated into Σ0: identical runs to 1e-12 rad."""
    wrist = wristdyn.load()
    mounted = mount(wrist, "ur5", geometry=False)
    home, _ = _arm_sine("ur5", np.zeros(6), 1.0)
    world_t_base = mounted.world_T_base(home)
    q0 = np.radians([10.0, -5.0, 20.0])
    moving = wristdyn.simulate(
        wrist,
        wristdyn.trajectory.Hold(q0),
        0.05,
        payload=5.0,
        base_motion=lambda t: (world_t_base, np.zeros(6), np.zeros(6)),
    )
    assert moving.info["engine"] == "compiled-driver"
    rotated = wristdyn.load(gravity=world_t_base[:3, :3].T @ np.array([0.0, 0.0, -9.80665]))
    fixed = wristdyn.simulate(rotated, wristdyn.trajectory.Hold(q0), 0.05, payload=5.0)
    np.testing.assert_allclose(moving.q, fixed.q, atol=1e-12)
    np.testing.assert_allclose(moving.pressures["pitch_a"], fixed.pressures["pitch_a"], rtol=1e-12)


@pytest.mark.parametrize("engine", ["auto", "python"])
def test_static_carrier_with_a_tool_force_equals_the_fixed_wrist(engine: str):
    """Decision 6: f_tool with base_motion is the force in Σ0's axes, or in the world's with f_tool_frame="world".

    A carrier at rest with a tool wrench (Σ0 axes) runs as the fixed wrist with rotated gravity and the same
    wrench (1e-12 rad), on both engines; the same wrench given in world axes (R0·f) with
    f_tool_frame="world" is the same run. (Replaces the test that refused f_tool with base_motion.)
    """
    wrist = wristdyn.load()
    mounted = mount(wrist, "ur5", geometry=False)
    home, _ = _arm_sine("ur5", np.zeros(6), 1.0)
    world_t_base = mounted.world_T_base(home)
    r0 = world_t_base[:3, :3]
    q0 = np.radians([10.0, -5.0, 20.0])
    wrench = np.array([120.0, -60.0, 90.0, 3.0, -2.0, 4.0])  # [N, N.m] at P, Σ0 axes

    def load(t: float) -> np.ndarray:
        return wrench * (1.0 + 2.0 * t)

    def in_world(t: float) -> np.ndarray:
        return np.concatenate([r0 @ load(t)[:3], r0 @ load(t)[3:]])

    common = {"payload": 2.0, "engine": engine}
    static = {"base_motion": lambda t: (world_t_base, np.zeros(6), np.zeros(6))}
    duration = 0.04
    on_carrier = wristdyn.simulate(wrist, wristdyn.trajectory.Hold(q0), duration, f_tool=load, **static, **common)
    in_world_axes = wristdyn.simulate(
        wrist, wristdyn.trajectory.Hold(q0), duration, f_tool=in_world, f_tool_frame="world", **static, **common
    )
    rotated = wristdyn.load(gravity=r0.T @ np.array([0.0, 0.0, -9.80665]))
    fixed = wristdyn.simulate(rotated, wristdyn.trajectory.Hold(q0), duration, f_tool=load, **common)
    assert on_carrier.info["engine"] == fixed.info["engine"]
    free = wristdyn.simulate(rotated, wristdyn.trajectory.Hold(q0), duration, payload=2.0, engine=engine)
    assert np.max(np.abs(fixed.q - free.q)) > 1e-6  # the wrench moves the wrist measurably [rad]
    np.testing.assert_allclose(on_carrier.q, fixed.q, rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(in_world_axes.q, fixed.q, rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(on_carrier.pressures["swing_a"], fixed.pressures["swing_a"], rtol=1e-12)
    assert abs(on_carrier.energy_balance()["relative_residual"]) < 1e-6


def test_python_m_carrier_lists_the_arms() -> None:
    """`python -m wristdyn.carrier --arms` (the package __main__) lists each installed arm with its URDF and flange."""
    arms = available_arms()
    if not arms:
        pytest.skip("example-robot-data is not installed")
    proc = subprocess.run(
        [sys.executable, "-m", "wristdyn.carrier", "--arms"], capture_output=True, text=True, timeout=300, check=False
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    lines = proc.stdout.splitlines()
    assert [line.split(":")[0] for line in lines] == arms
    assert "ur5: ur_description/urdf/ur5_robot.urdf at tool0 (" in proc.stdout

"""The compiled rigid-body kernels (wristdyn.model.compiled_dynamics) against Pinocchio, on seeded random states.

Models: the wrist (RX, RY, RUBZ), its augmented tree with the cylinders' bodies
(adds RZ, PX), the augmented tree with a 7 kg payload, and a branching sample model
built here with every supported joint type (unaligned revolute, prismatic and
continuous joints), random placements, inertias, armature and an oblique gravity.
"""

from __future__ import annotations

import itertools
import math
import re
from collections.abc import Callable

import numba
import numpy as np
import pinocchio as pin
import pytest
from numba import njit, types

import wristdyn
from wristdyn.errors import InputShapeError, ModelError, UnknownNameError, UsageError
from wristdyn.linkage.cylinder_bodies import CylinderBodiesModel
from wristdyn.model import codegen, trace
from wristdyn.model import compiled_dynamics as fast
from wristdyn.model.fast_dynamics import FastDynamics

pytestmark = pytest.mark.nojit  # also run as plain Python by `make nojit` (NUMBA_DISABLE_JIT=1)

REQUIRES_JIT = pytest.mark.skipif(
    bool(numba.config.DISABLE_JIT), reason="NUMBA_DISABLE_JIT=1: calls compiled code from compiled code or times it"
)
"""Tests of the machine code itself: meaningless without the jit."""

N_STATES = 20
"""Random states per model and property."""
SEED = 20240611
"""Seed of every random draw here."""
CRBA_RTOL = 1e-12
"""|M − M_pin|_max / |M_pin|_max."""
RNEA_RTOL = 1e-10
"""|τ − τ_pin|_max / |τ_pin|_max (also for gravity and for b_s)."""
JACOBIAN_RTOL = 1e-12
"""|J − J_pin|_max / max(1, |J_pin|_max)."""
ENERGY_RTOL = 1e-12
"""|E − E_pin| / max(1 J, |E_pin|)."""
PLACEMENT_ATOL = 1e-12
"""Placement entries [-] and [m]."""

MODEL_NAMES = ("wrist", "augmented", "payload", "sample")

_A1, _A2 = types.Array(types.float64, 1, "C"), types.Array(types.float64, 2, "C")


@njit(
    types.float64(
        codegen.GENERATED_DYNAMICS_TYPE, codegen.GENERATED_FRAME_JACOBIAN_TYPE, _A1, _A2, _A1, _A1, _A2, _A1, _A2
    ),
    cache=True,
)
def _compiled_caller(
    dynamics: Callable[..., None],
    frame_jacobian: Callable[..., None],
    y: np.ndarray,
    big_s: np.ndarray,
    a_bias: np.ndarray,
    sd: np.ndarray,
    m_s: np.ndarray,
    b_s: np.ndarray,
    j_s: np.ndarray,
) -> float:
    """How the simulator calls generated kernels: as typed function arguments of a cached @njit function."""
    dynamics(y, big_s, a_bias, sd, m_s, b_s)
    frame_jacobian(y, big_s, j_s)
    return m_s[0, 0]


State = tuple[np.ndarray, np.ndarray, np.ndarray]


def _signed(rng: np.random.Generator, low: float, high: float, size: int | None = None) -> np.ndarray:
    """Magnitudes uniform in [low, high] with random signs (never near zero)."""
    return rng.uniform(low, high, size) * rng.choice((-1.0, 1.0), size)


def _unit(rng: np.random.Generator) -> np.ndarray:
    """A random unit vector with no component near zero."""
    u = _signed(rng, 0.2, 1.0, 3)
    return u / np.linalg.norm(u)


def _placement(rng: np.random.Generator) -> pin.SE3:
    """A random placement: rotation about an oblique axis by 0.3–2.5 rad, translation 2–30 cm per axis."""
    angle = float(_signed(rng, 0.3, 2.5))
    return pin.SE3(pin.AngleAxis(angle, _unit(rng)).matrix(), _signed(rng, 0.02, 0.3, 3))


def _inertia(rng: np.random.Generator) -> pin.Inertia:
    """A random physical inertia: 0.3–3 kg, lever 1–20 cm, full (non-diagonal) rotational inertia."""
    mass = float(rng.uniform(0.3, 3.0))
    principal = rng.uniform(0.005, 0.05, 3)
    principal[2] = rng.uniform(abs(principal[0] - principal[1]) + 1e-3, principal[0] + principal[1] - 1e-3)
    rot = pin.AngleAxis(float(_signed(rng, 0.3, 2.5)), _unit(rng)).matrix()
    return pin.Inertia(mass, _signed(rng, 0.01, 0.2, 3), rot @ np.diag(principal) @ rot.T)


def build_sample_model() -> pin.Model:
    """A branching tree with every supported joint type, random placements, inertias, armature and gravity."""
    rng = np.random.default_rng(SEED + 1)
    unbounded_unaligned = pin.JointModelRevoluteUnboundedUnaligned()  # axis not settable from Python: (1, 0, 0)
    spec = [  # (parent in this list, 0 = universe; joint model); depth-first, so subtrees have contiguous indices
        (0, pin.JointModelRevoluteUnaligned(_unit(rng))),
        (1, pin.JointModelPrismaticUnaligned(_unit(rng))),
        (2, pin.JointModelRUBX()),
        (3, pin.JointModelPX()),
        (1, pin.JointModelPY()),
        (5, unbounded_unaligned),
        (0, pin.JointModelRZ()),
        (7, pin.JointModelPZ()),
        (8, pin.JointModelRY()),
        (9, pin.JointModelRX()),
        (9, pin.JointModelRUBY()),
        (11, pin.JointModelRUBZ()),
        (12, pin.JointModelRevoluteUnaligned(_unit(rng))),
    ]
    model = pin.Model()
    for k, (parent, joint) in enumerate(spec, start=1):
        jid = model.addJoint(parent, joint, _placement(rng), f"j{k}_{joint.shortname()}")
        assert jid == k
        model.appendBodyToJoint(jid, _inertia(rng), _placement(rng))
        if k % 4 == 0:  # a second body on some joints
            model.appendBodyToJoint(jid, _inertia(rng), _placement(rng))
    model.addFrame(pin.Frame("tool", 12, _placement(rng), pin.FrameType.OP_FRAME))
    model.addFrame(pin.Frame("side", 6, _placement(rng), pin.FrameType.OP_FRAME))
    model.armature = rng.uniform(0.01, 0.1, model.nv)
    model.gravity = pin.Motion(np.array([1.3, -2.1, -9.2]), np.zeros(3))
    return model


@pytest.fixture(scope="module")
def models() -> dict[str, pin.Model]:
    """The four Pinocchio models under test, by name."""
    wrist = wristdyn.load()
    augmented = wrist.cylinder_bodies
    payload = wrist.with_payload(7.0).cylinder_bodies
    assert augmented is not None and payload is not None
    return {
        "wrist": wrist.model,
        "augmented": augmented.model,
        "payload": payload.model,
        "sample": build_sample_model(),
    }


@pytest.fixture(scope="module")
def compiled(models: dict[str, pin.Model]) -> dict[str, FastDynamics]:
    """One FastDynamics per model (kernels compiled or loaded from numba's cache on first use)."""
    out = {name: FastDynamics(m) for name, m in models.items()}
    out["wrist"].warmup()
    return out


def random_state(rng: np.random.Generator, model: pin.Model) -> State:
    """(q, v, a) with no special zeros: angles 0.2–2.8 rad, continuous joints away from k·π/2, strokes 2–30 cm.

    Rates and accelerations have magnitudes in [0.2, 1.5] with random signs. The
    angles ignore joint limits: the properties tested hold everywhere.
    """
    q = np.zeros(model.nq)
    for i in range(1, model.njoints):
        joint = model.joints[i]
        kind = fast.SUPPORTED_JOINTS[joint.shortname()][0]
        if kind == fast.JOINT_REVOLUTE_UNBOUNDED:
            while True:
                theta = float(rng.uniform(-math.pi, math.pi))
                if all(abs(theta - k * math.pi / 2) > 0.05 for k in range(-2, 3)):
                    break
            q[joint.idx_q : joint.idx_q + 2] = (math.cos(theta), math.sin(theta))
        elif kind == fast.JOINT_REVOLUTE:
            q[joint.idx_q] = _signed(rng, 0.2, 2.8)
        else:
            q[joint.idx_q] = _signed(rng, 0.02, 0.3)
    return q, _signed(rng, 0.2, 1.5, model.nv), _signed(rng, 0.2, 1.5, model.nv)


@pytest.fixture(scope="module")
def states(models: dict[str, pin.Model]) -> dict[str, list[State]]:
    """N_STATES seeded random (q, v, a) per model."""
    rng = np.random.default_rng(SEED)
    return {name: [random_state(rng, m) for _ in range(N_STATES)] for name, m in models.items()}


def _symmetrized(m_upper: np.ndarray) -> np.ndarray:
    return np.triu(m_upper) + np.triu(m_upper, 1).T


def _rel(err: np.ndarray, ref: np.ndarray, floor: float = 0.0) -> float:
    return float(np.max(np.abs(err)) / max(floor, float(np.max(np.abs(ref)))))


# --- compile_model ------------------------------------------------------------------------


@pytest.mark.parametrize("name", MODEL_NAMES)
def test_compiled_arrays_mirror_the_model(models: dict[str, pin.Model], name: str) -> None:
    """compile_model copies parents, index layout, placements, inertias, armature, gravity and frames exactly."""
    model = models[name]
    cm = fast.compile_model(model)
    assert (cm.njoints, cm.nq, cm.nv, cm.nframes) == (model.njoints, model.nq, model.nv, model.nframes)
    assert cm.parent.tolist() == [0] + [int(model.parents[i]) for i in range(1, model.njoints)]
    for i in range(1, model.njoints):
        joint = model.joints[i]
        assert (cm.idx_q[i], cm.idx_v[i], cm.nq_joint[i], cm.nv_joint[i]) == (
            joint.idx_q,
            joint.idx_v,
            joint.nq,
            joint.nv,
        )
        np.testing.assert_array_equal(cm.placement[i, :9].reshape(3, 3), model.jointPlacements[i].rotation)
        np.testing.assert_array_equal(cm.placement[i, 9:], model.jointPlacements[i].translation)
        body = model.inertias[i]
        assert cm.inertia[i, 0] == body.mass
        np.testing.assert_array_equal(cm.inertia[i, 1:4], body.lever)
        sym = body.inertia
        np.testing.assert_array_equal(
            cm.inertia[i, 4:], [sym[0, 0], sym[0, 1], sym[1, 1], sym[0, 2], sym[1, 2], sym[2, 2]]
        )
    np.testing.assert_array_equal(cm.armature, model.armature)
    np.testing.assert_array_equal(cm.gravity, np.concatenate([model.gravity.linear, model.gravity.angular]))
    for k in range(model.nframes):
        assert cm.frame_parent[k] == model.frames[k].parentJoint
        np.testing.assert_array_equal(cm.frame_placement[k, 9:], model.frames[k].placement.translation)


def test_sample_model_covers_every_supported_joint_type(models: dict[str, pin.Model]) -> None:
    """The sample model uses every joint type of SUPPORTED_JOINTS, so the comparisons below cover them all."""
    model = models["sample"]
    assert {model.joints[i].shortname() for i in range(1, model.njoints)} == set(fast.SUPPORTED_JOINTS)


@pytest.mark.parametrize(
    "joint",
    [
        pin.JointModelFreeFlyer(),
        pin.JointModelSpherical(),
        pin.JointModelSphericalZYX(),
        pin.JointModelPlanar(),
        pin.JointModelTranslation(),
        pin.JointModelHX(1.5),
        pin.JointModelUniversal(np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])),
    ],
    ids=lambda j: j.shortname(),
)
def test_unsupported_joint_type_is_refused(joint: pin.JointModel) -> None:
    """compile_model and the generator refuse a joint type they do not know, naming the joint and its type."""
    model = pin.Model()
    first = model.addJoint(0, pin.JointModelRX(), pin.SE3.Identity(), "fine")
    model.addJoint(first, joint, pin.SE3.Identity(), "odd_joint")
    with pytest.raises(ModelError, match=rf"joint 2 'odd_joint' type = '{joint.shortname()}' is invalid"):
        fast.compile_model(model)
    with pytest.raises(ModelError, match=rf"joint 2 'odd_joint' type = '{joint.shortname()}' is invalid"):
        codegen.generate_actuator_dynamics(model)


def test_wrapper_rejects_bad_shapes_and_unknown_frames(compiled: dict[str, FastDynamics]) -> None:
    """FastDynamics raises InputShapeError for a wrong-sized q and UnknownNameError for an unknown frame."""
    fd = compiled["wrist"]
    with pytest.raises(InputShapeError):
        fd.mass_matrix(np.zeros(3))
    with pytest.raises(InputShapeError):
        fd.actuator_space_dynamics(np.zeros(4), np.zeros((4, 3)), np.zeros(3), np.zeros(3))
    with pytest.raises(UnknownNameError, match="unknown frame 'nowhere'; the model has no frame of that name"):
        fd.frame_jacobian(np.array([0.1, 0.2, 1.0, 0.0]), "nowhere")
    with pytest.raises(UnknownNameError, match=r"unknown frame 10000; frame ids are 0\.\."):
        fd.frame_jacobian(np.array([0.1, 0.2, 1.0, 0.0]), 10_000)


# --- kernels against Pinocchio ------------------------------------------------------------


@pytest.mark.parametrize("name", MODEL_NAMES)
def test_crba_matches_pinocchio(
    states: dict[str, list[State]],
    models: dict[str, pin.Model],
    compiled: dict[str, FastDynamics],
    name: str,
) -> None:
    """The crba kernel equals pin.crba (symmetrized, armature included) to 1e-12 relative; it is symmetric."""
    model, fd = models[name], compiled[name]
    data = model.createData()
    for q, _, _ in states[name]:
        m_pin = _symmetrized(pin.crba(model, data, q))
        m = fd.mass_matrix(q)
        assert _rel(m - m_pin, m_pin) <= CRBA_RTOL
        np.testing.assert_array_equal(m, m.T)


@pytest.mark.parametrize("name", MODEL_NAMES)
def test_rnea_matches_pinocchio(
    states: dict[str, list[State]],
    models: dict[str, pin.Model],
    compiled: dict[str, FastDynamics],
    name: str,
) -> None:
    """The rnea kernel equals pin.rnea (gravity and armature included) to 1e-10 relative."""
    model, fd = models[name], compiled[name]
    data = model.createData()
    for q, v, a in states[name]:
        tau_pin = pin.rnea(model, data, q, v, a)
        assert _rel(fd.rnea(q, v, a) - tau_pin, tau_pin) <= RNEA_RTOL


@pytest.mark.parametrize("name", MODEL_NAMES)
def test_generalized_gravity_matches_pinocchio(
    states: dict[str, list[State]],
    models: dict[str, pin.Model],
    compiled: dict[str, FastDynamics],
    name: str,
) -> None:
    """rnea(q, 0, 0) equals pin.computeGeneralizedGravity to 1e-10 relative."""
    model, fd = models[name], compiled[name]
    data = model.createData()
    for q, _, _ in states[name]:
        g_pin = pin.computeGeneralizedGravity(model, data, q)
        assert _rel(fd.generalized_gravity(q) - g_pin, g_pin) <= RNEA_RTOL


@pytest.mark.parametrize("name", MODEL_NAMES)
def test_rnea_is_mass_matrix_times_acceleration_plus_bias(
    compiled: dict[str, FastDynamics], states: dict[str, list[State]], name: str
) -> None:
    """Within the kernels, rnea(q, v, a) − rnea(q, v, 0) = M(q)·a to 1e-10 relative (CRBA and RNEA agree)."""
    fd = compiled[name]
    for q, v, a in states[name]:
        lhs = fd.rnea(q, v, a) - fd.rnea(q, v, np.zeros(fd.nv))
        rhs = fd.mass_matrix(q) @ a
        assert _rel(lhs - rhs, rhs) <= RNEA_RTOL


@pytest.mark.parametrize("name", MODEL_NAMES)
def test_frame_jacobian_matches_pinocchio(
    states: dict[str, list[State]],
    models: dict[str, pin.Model],
    compiled: dict[str, FastDynamics],
    name: str,
) -> None:
    """Every frame's Jacobian (tool included) equals pin.computeFrameJacobian(LOCAL_WORLD_ALIGNED) to 1e-12."""
    model, fd = models[name], compiled[name]
    data = model.createData()
    frames = range(model.nframes)
    for q, _, _ in states[name]:
        for fid in frames:
            j_pin = pin.computeFrameJacobian(model, data, q, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            assert _rel(fd.frame_jacobian(q, fid) - j_pin, j_pin, floor=1.0) <= JACOBIAN_RTOL
    q = states[name][0][0]
    np.testing.assert_array_equal(fd.frame_jacobian(q, "tool"), fd.frame_jacobian(q, model.getFrameId("tool")))


@pytest.mark.parametrize("name", MODEL_NAMES)
def test_frame_placement_matches_pinocchio(
    states: dict[str, list[State]],
    models: dict[str, pin.Model],
    compiled: dict[str, FastDynamics],
    name: str,
) -> None:
    """The world placement of every frame equals Pinocchio's oMf to 1e-12 (forward kinematics, placement order)."""
    model, fd = models[name], compiled[name]
    data = model.createData()
    for q, _, _ in states[name][:5]:
        pin.framesForwardKinematics(model, data, q)
        for fid in range(model.nframes):
            np.testing.assert_allclose(
                fd.frame_placement(q, fid), data.oMf[fid].homogeneous, rtol=0.0, atol=PLACEMENT_ATOL
            )


@pytest.mark.parametrize("name", MODEL_NAMES)
def test_potential_energy_matches_pinocchio(
    states: dict[str, list[State]],
    models: dict[str, pin.Model],
    compiled: dict[str, FastDynamics],
    name: str,
) -> None:
    """potential_energy equals pin.computePotentialEnergy to 1e-12 relative."""
    model, fd = models[name], compiled[name]
    data = model.createData()
    for q, _, _ in states[name]:
        e_pin = pin.computePotentialEnergy(model, data, q)
        assert abs(fd.potential_energy(q) - e_pin) <= ENERGY_RTOL * max(1.0, abs(e_pin))


@pytest.mark.parametrize("name", MODEL_NAMES)
def test_kinetic_energy_is_half_v_m_v(
    states: dict[str, list[State]],
    models: dict[str, pin.Model],
    compiled: dict[str, FastDynamics],
    name: str,
) -> None:
    """kinetic_energy equals ½·vᵀ·M_pin·v (armature included) to 1e-12 relative."""
    model, fd = models[name], compiled[name]
    data = model.createData()
    for q, v, _ in states[name]:
        ref = 0.5 * float(v @ _symmetrized(pin.crba(model, data, q)) @ v)
        assert abs(fd.kinetic_energy(q, v) - ref) <= ENERGY_RTOL * max(1.0, abs(ref))


def _pin_projection(
    model: pin.Model, y: np.ndarray, big_s: np.ndarray, a_bias: np.ndarray, sd: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    data = model.createData()
    m_y = _symmetrized(pin.crba(model, data, y))
    return big_s.T @ m_y @ big_s, big_s.T @ pin.rnea(model, data, y, big_s @ sd, a_bias)


def _assert_projection(
    model: pin.Model,
    dynamics: Callable[..., tuple[np.ndarray, np.ndarray]],
    y: np.ndarray,
    a_bias: np.ndarray,
    rng: np.random.Generator,
) -> np.ndarray:
    """For a dense random S (nv×3) and ṡ, dynamics(y, S, Ṡ·ṡ, ṡ) is Sᵀ·M_pin·S (1e-12) and Sᵀ·pin.rnea (1e-10).

    Also checks M_s is exactly symmetric; returns the S it drew.
    """
    big_s = rng.uniform(0.1, 2.0, (model.nv, 3)) * rng.choice((-1.0, 1.0), (model.nv, 3))
    sd = _signed(rng, 0.2, 1.5, 3)
    m_ref, b_ref = _pin_projection(model, y, big_s, a_bias, sd)
    m_s, b_s = dynamics(y, big_s, a_bias, sd)
    assert _rel(m_s - m_ref, m_ref) <= CRBA_RTOL
    assert _rel(b_s - b_ref, b_ref) <= RNEA_RTOL
    np.testing.assert_array_equal(m_s, m_s.T)
    return big_s


@pytest.mark.parametrize("name", MODEL_NAMES)
def test_actuator_space_dynamics_matches_pinocchio_projection(
    states: dict[str, list[State]],
    models: dict[str, pin.Model],
    compiled: dict[str, FastDynamics],
    name: str,
) -> None:
    """For dense random S (nv×3), Ṡ·ṡ and ṡ: M_s = Sᵀ·M_pin·S to 1e-12 and b_s = Sᵀ·pin.rnea(y, S·ṡ, Ṡ·ṡ) to 1e-10."""
    model, fd = models[name], compiled[name]
    rng = np.random.default_rng(SEED + 2)
    for y, _, a_bias in states[name]:
        _assert_projection(model, fd.actuator_space_dynamics, y, a_bias, rng)


@pytest.mark.parametrize("payload", [0.0, 7.0])
def test_actuator_space_dynamics_on_closed_chain_states(
    actuator_samples: Callable[..., list[tuple[np.ndarray, np.ndarray, np.ndarray]]], payload: float
) -> None:
    """On closed-chain states the fused kernel equals Pinocchio's projection and CylinderBodiesModel.dynamics.

    y, S and Ṡ·ṡ come from CylinderBodiesModel.coordinates; tolerances 1e-12 (M_s) and 1e-10 (b_s) against
    Sᵀ·M·S and Sᵀ·rnea, 1e-10 against dynamics()' M_s and C_s·ṡ + G_s (Coriolis matrix and gravity).
    """
    wrist = wristdyn.load().with_payload(payload) if payload else wristdyn.load()
    cb = wrist.cylinder_bodies
    assert cb is not None
    fd = FastDynamics(cb.model)
    col = cb.column_of_velocity
    for s, sd, _ in actuator_samples(w=wrist):
        y, big_s, second = cb.coordinates(s)
        a_bias = second * sd[col] * sd[col]
        m_s, b_s = fd.actuator_space_dynamics(y, big_s, a_bias, sd)
        m_ref, b_ref = _pin_projection(cb.model, y, big_s, a_bias, sd)
        assert _rel(m_s - m_ref, m_ref) <= CRBA_RTOL
        assert _rel(b_s - b_ref, b_ref) <= RNEA_RTOL
        m_dyn, c_dyn, g_dyn = cb.dynamics(s, sd)
        assert _rel(m_s - m_dyn, m_dyn) <= RNEA_RTOL
        assert _rel(b_s - (c_dyn @ sd + g_dyn), b_ref) <= RNEA_RTOL


# --- generated specialisation --------------------------------------------------------------


def _structural_pattern(cb: CylinderBodiesModel) -> np.ndarray:
    """S's structure: each augmented velocity depends on one actuator coordinate."""
    pattern = np.zeros((cb.model.nv, 3), dtype=bool)
    pattern[np.arange(cb.model.nv), cb.column_of_velocity] = True
    return pattern


MODES = ("folded", "runtime")
"""The model's numbers folded into the generated code, or read at run time from y (``constants_at``)."""


def _constants_at(model: pin.Model) -> int:
    """Where the run-time-constant kernels here read the model's numbers: a little past the configuration."""
    return model.nq + 5


@pytest.fixture(scope="module")
def generated(models: dict[str, pin.Model]) -> dict[tuple[str, str], codegen.GeneratedDynamics]:
    """Generated kernels (dense S, tool frame) per (model, mode); written to the user cache, compiled on first use."""
    out = {}
    for name, m in models.items():
        out[name, "folded"] = codegen.generate_actuator_dynamics(m, frame="tool")
        out[name, "runtime"] = codegen.generate_actuator_dynamics(m, frame="tool", constants_at=_constants_at(m))
    return out


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("name", MODEL_NAMES)
def test_generated_dynamics_matches_pinocchio_projection(
    states: dict[str, list[State]],
    models: dict[str, pin.Model],
    generated: dict[tuple[str, str], codegen.GeneratedDynamics],
    name: str,
    mode: str,
) -> None:
    """The generated kernel gives Sᵀ·M_pin·S (1e-12) and Sᵀ·pin.rnea(y, S·ṡ, Ṡ·ṡ) (1e-10) for dense random S."""
    model, gen = models[name], generated[name, mode]
    rng = np.random.default_rng(SEED + 4)
    for y, _, a_bias in states[name]:
        _assert_projection(model, gen.actuator_space_dynamics, y, a_bias, rng)


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("name", MODEL_NAMES)
def test_generated_frame_jacobian_matches_pinocchio(
    states: dict[str, list[State]],
    models: dict[str, pin.Model],
    generated: dict[tuple[str, str], codegen.GeneratedDynamics],
    name: str,
    mode: str,
) -> None:
    """The generated J·S equals pin.computeFrameJacobian(tool, LOCAL_WORLD_ALIGNED)·S to 1e-12."""
    model, gen = models[name], generated[name, mode]
    data = model.createData()
    tool = model.getFrameId("tool")
    assert gen.frame == tool
    rng = np.random.default_rng(SEED + 5)
    for y, _, _ in states[name]:
        big_s = rng.uniform(0.1, 2.0, (model.nv, 3)) * rng.choice((-1.0, 1.0), (model.nv, 3))
        ref = pin.computeFrameJacobian(model, data, y, tool, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED) @ big_s
        assert _rel(gen.actuator_frame_jacobian(y, big_s) - ref, ref, floor=1.0) <= JACOBIAN_RTOL


@pytest.mark.parametrize("payload", [0.0, 7.0])
def test_generated_dynamics_on_closed_chain_states(
    actuator_samples: Callable[..., list[State]], payload: float
) -> None:
    """With S's structural pattern, the generated kernels match Pinocchio on closed-chain states (1e-12 / 1e-10)."""
    wrist = wristdyn.load().with_payload(payload) if payload else wristdyn.load()
    cb = wrist.cylinder_bodies
    assert cb is not None
    pattern = _structural_pattern(cb)
    gen = codegen.generate_actuator_dynamics(cb.model, pattern, frame="tool")
    data = cb.model.createData()
    tool = cb.model.getFrameId("tool")
    col = cb.column_of_velocity
    for s, sd, _ in actuator_samples(w=wrist):
        y, big_s, second = cb.coordinates(s)
        a_bias = second * sd[col] * sd[col]
        m_ref, b_ref = _pin_projection(cb.model, y, big_s, a_bias, sd)
        m_s, b_s = gen.actuator_space_dynamics(y, big_s, a_bias, sd)
        assert _rel(m_s - m_ref, m_ref) <= CRBA_RTOL
        assert _rel(b_s - b_ref, b_ref) <= RNEA_RTOL
        j_ref = pin.computeFrameJacobian(cb.model, data, y, tool, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED) @ big_s
        assert _rel(gen.actuator_frame_jacobian(y, big_s) - j_ref, j_ref, floor=1.0) <= JACOBIAN_RTOL


@REQUIRES_JIT
def test_generated_kernels_are_callable_from_one_cached_compiled_caller(
    states: dict[str, list[State]],
    models: dict[str, pin.Model],
    generated: dict[tuple[str, str], codegen.GeneratedDynamics],
) -> None:
    """One @njit caller with an explicit signature runs every model's generated kernels, with the same results."""
    for name, mode in itertools.product(MODEL_NAMES, MODES):
        model, gen = models[name], generated[name, mode]
        y, _, a_bias = states[name][0]
        big_s = np.random.default_rng(SEED + 6).uniform(0.1, 1.0, (model.nv, 3))
        sd = np.array([0.4, -0.7, 1.1])
        m_s, b_s, j_s = np.zeros((3, 3)), np.zeros(3), np.zeros((6, 3))
        assert gen.frame_jacobian is not None
        _compiled_caller(gen.dynamics, gen.frame_jacobian, gen.kernel_y(y), big_s, a_bias, sd, m_s, b_s, j_s)
        m_ref, b_ref = gen.actuator_space_dynamics(y, big_s, a_bias, sd)
        np.testing.assert_array_equal(m_s, m_ref)
        np.testing.assert_array_equal(b_s, b_ref)
        np.testing.assert_array_equal(j_s, gen.actuator_frame_jacobian(y, big_s))
    assert len(_compiled_caller.signatures) == 1


def test_generated_kernels_are_reused_and_specific(models: dict[str, pin.Model]) -> None:
    """Generating twice reuses the same module file (unchanged, so numba's cache holds); another model gets another."""
    first = codegen.generate_actuator_dynamics(models["augmented"], frame="tool")
    stamp = first.source_path.stat().st_mtime_ns
    again = codegen.generate_actuator_dynamics(models["augmented"], frame="tool")
    assert again.source_path == first.source_path and again.dynamics is first.dynamics
    assert first.source_path.stat().st_mtime_ns == stamp
    other = codegen.generate_actuator_dynamics(models["payload"], frame="tool")
    assert other.source_path != first.source_path
    sparse = codegen.generate_actuator_dynamics(models["augmented"], np.eye(models["augmented"].nv, 3, dtype=bool))
    assert sparse.operations < first.operations and sparse.frame_jacobian is None


def _renumbered(model: pin.Model, rng: np.random.Generator) -> pin.Model:
    """The same tree with every placement's translation, every inertia, the armature and gravity scaled randomly.

    Factors in [0.7, 1.4] (never 1): no number becomes 0 or ±1, so the structure is kept.
    """
    out = pin.Model(model)
    for i in range(1, out.njoints):
        placement = out.jointPlacements[i]
        out.jointPlacements[i] = pin.SE3(placement.rotation, placement.translation * rng.uniform(0.7, 1.4, 3))
        inertia = out.inertias[i]
        out.inertias[i] = pin.Inertia(
            inertia.mass * rng.uniform(0.7, 1.4), inertia.lever * rng.uniform(0.7, 1.4, 3), inertia.inertia * 1.3
        )
    out.armature = out.armature * rng.uniform(0.7, 1.4, out.nv)
    out.gravity = pin.Motion(out.gravity.linear * 1.2, np.zeros(3))
    return out


def test_runtime_constants_share_one_kernel_across_the_numbers_of_a_structure(
    states: dict[str, list[State]],
    models: dict[str, pin.Model],
    generated: dict[tuple[str, str], codegen.GeneratedDynamics],
) -> None:
    """A model with other numbers (same structure) reuses the run-time-constant kernel, which computes its dynamics.

    The folded kernel of that model is another module (its numbers are in the code); the shared one
    matches Pinocchio on the renumbered model (1e-12 / 1e-10) from that model's constants alone.
    """
    rng = np.random.default_rng(SEED + 8)
    model = models["sample"]
    other = _renumbered(model, rng)
    first = generated["sample", "runtime"]
    gen = codegen.generate_actuator_dynamics(other, frame="tool", constants_at=_constants_at(other))
    assert gen.source_path == first.source_path and gen.dynamics is first.dynamics
    remembered = codegen._BY_STRUCTURE.copy()
    codegen._BY_STRUCTURE.clear()  # traced afresh, the renumbered model gives the very source the memo stood for
    try:
        traced = codegen.generate_actuator_dynamics(other, frame="tool", constants_at=_constants_at(other))
    finally:
        codegen._BY_STRUCTURE.update(remembered)
    assert traced.source_path == gen.source_path and traced.operations == gen.operations
    assert gen.constants is not None and first.constants is not None
    assert not np.array_equal(gen.constants, first.constants)
    folded = codegen.generate_actuator_dynamics(other, frame="tool")
    assert folded.source_path not in (generated["sample", "folded"].source_path, first.source_path)
    data = other.createData()
    tool = other.getFrameId("tool")
    for y, _, a_bias in states["sample"][:5]:
        big_s = _assert_projection(other, gen.actuator_space_dynamics, y, a_bias, rng)
        j_ref = pin.computeFrameJacobian(other, data, y, tool, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED) @ big_s
        assert _rel(gen.actuator_frame_jacobian(y, big_s) - j_ref, j_ref, floor=1.0) <= JACOBIAN_RTOL


def test_runtime_constants_keep_exact_zeros_and_ones_as_structure(models: dict[str, pin.Model]) -> None:
    """A number becoming exactly 0 changes the structure (another module, fewer operations); 0s and ±1s are not read."""
    model = models["sample"]
    gen = codegen.generate_actuator_dynamics(model, frame="tool", constants_at=_constants_at(model))
    assert gen.constants is not None
    read = {int(k) - _constants_at(model) for k in re.findall(r"y\[(\d+)\]", gen.source_path.read_text())}
    read &= set(range(gen.constants.size))
    folded = {k for k, v in enumerate(gen.constants) if v in trace.FOLDED}
    unused = _unused_entries(model)
    assert read and not read & folded and not read & unused
    assert read | folded | unused == set(range(gen.constants.size))  # every other number is read
    zeroed = pin.Model(model)
    placement = zeroed.jointPlacements[3]
    zeroed.jointPlacements[3] = pin.SE3(placement.rotation, placement.translation * np.array([0.0, 1.0, 1.0]))
    other = codegen.generate_actuator_dynamics(zeroed, frame="tool", constants_at=_constants_at(zeroed))
    assert other.source_path != gen.source_path and other.operations < gen.operations


def _unused_entries(model: pin.Model) -> set[int]:
    """Layout entries no kernel reads: the universe's placement and, on a fixed root, the universe's body."""
    return set(range(trace.PLACEMENT_SIZE)) | {trace.PLACEMENT_SIZE * model.njoints + k for k in range(trace.BODY_SIZE)}


def test_runtime_constants_refuse_a_place_inside_the_configuration(models: dict[str, pin.Model]) -> None:
    """constants_at must lie past the configuration (and past the moving-root block for that variant)."""
    model = models["wrist"]
    with pytest.raises(UsageError, match="constants_at"):
        codegen.generate_actuator_dynamics(model, constants_at=model.nq - 1)
    with pytest.raises(UsageError, match="constants_at"):
        codegen.generate_actuator_dynamics(model, moving_root=True, constants_at=model.nq + 1)


def test_generated_kernels_refuse_inputs_outside_their_patterns(models: dict[str, pin.Model]) -> None:
    """The Python entry points refuse S or Ṡ·ṡ with non-zeros the kernel would silently ignore, and a missing frame."""
    model = models["wrist"]
    pattern = np.eye(model.nv, 3, dtype=bool)
    gen = codegen.generate_actuator_dynamics(model, pattern, np.array([True, True, False]))
    y = np.array([0.3, -0.2, math.cos(0.7), math.sin(0.7)])
    big_s = np.diag([1.2, 0.8, 1.0])
    gen.actuator_space_dynamics(y, big_s, np.array([0.1, 0.2, 0.0]), np.ones(3))
    with pytest.raises(UsageError, match=r"big_s = .* zero outside the velocity pattern"):
        gen.actuator_space_dynamics(y, big_s + 0.1, np.zeros(3), np.ones(3))
    with pytest.raises(UsageError, match=r"a_bias = .* zero outside the bias pattern"):
        gen.actuator_space_dynamics(y, big_s, np.array([0.1, 0.2, 0.3]), np.ones(3))
    with pytest.raises(UsageError, match="frame = None is invalid: must be given"):
        gen.actuator_frame_jacobian(y, big_s)
    with pytest.raises(UnknownNameError, match="unknown frame 'nowhere'"):
        codegen.generate_actuator_dynamics(model, frame="nowhere")
    with pytest.raises(InputShapeError, match="velocity_pattern has shape"):
        codegen.generate_actuator_dynamics(model, np.ones((2, 3), dtype=bool))


def test_kernels_leave_data_for_follow_up_calls(states: dict[str, list[State]], models: dict[str, pin.Model]) -> None:
    """After actuator_space_dynamics, *_from_kinematics give the tool Jacobian and energy of fresh calls."""
    model = models["payload"]
    cm = fast.compile_model(model)
    data = fast.create_data(cm)
    y, _, a_bias = states["payload"][3]
    big_s = np.random.default_rng(SEED + 3).uniform(0.1, 1.0, (model.nv, 3))
    sd = np.array([0.03, -0.05, 0.8])
    m_s, b_s = np.zeros((3, 3)), np.zeros(3)
    tool = model.getFrameId("tool")
    fast.actuator_space_dynamics(cm, data, y, big_s, a_bias, sd, m_s, b_s)
    jac = fast.frame_jacobian_from_kinematics(cm, data, tool).copy()
    energy = fast.potential_energy_from_kinematics(cm, data)
    np.testing.assert_allclose(data.velocity_work, big_s @ sd, rtol=1e-15, atol=0.0)
    other = fast.create_data(cm)
    np.testing.assert_array_equal(jac, fast.frame_jacobian_local_world_aligned(cm, other, y, tool))
    assert energy == fast.potential_energy(cm, other, y)


def test_compiled_loop_allocates_nothing(states: dict[str, list[State]], compiled: dict[str, FastDynamics]) -> None:
    """actuator_space_dynamics 1000 times in compiled code allocates no more than once (numba NRT stats)."""
    from numba.core.runtime import _nrt_python as nrt
    from numba.core.runtime import rtsys

    fd = compiled["payload"]
    fd.warmup()
    cm, data = fd.compiled, fd.data
    y, _, a_bias = states["payload"][0]
    args = (y.copy(), np.full((fd.nv, 3), 0.5), a_bias, np.array([0.03, -0.05, 0.8]), np.zeros((3, 3)), np.zeros(3))
    fast.actuator_dynamics_loop(cm, data, *args, 1)  # compile or load before counting
    nrt.memsys_enable_stats()
    try:
        counts = []
        for n in (1, 1000):
            before = rtsys.get_allocation_stats()
            fast.actuator_dynamics_loop(cm, data, *args, n)
            after = rtsys.get_allocation_stats()
            counts.append(after.alloc - before.alloc)
    finally:
        nrt.memsys_disable_stats()
    # Unboxing the arguments at the Python boundary allocates a fixed number of blocks; the loop adds none.
    assert counts[0] == counts[1]


@REQUIRES_JIT
def test_benchmark_reports_timings(models: dict[str, pin.Model], capsys: pytest.CaptureFixture[str]) -> None:
    """benchmark() times every case; per-call times are printed and only bounded by 1 ms (compiled, not interpreted)."""
    wrist = wristdyn.load().with_payload(7.0)
    cb = wrist.cylinder_bodies
    assert cb is not None
    s = np.array([0.3 * wrist.linkage.pitch.stroke_max, 0.6 * wrist.linkage.swing.stroke_max, 0.7])
    sd = np.array([0.03, -0.05, 0.8])
    y, big_s, second = cb.coordinates(s)
    times = codegen.benchmark(cb.model, y, big_s, second * sd[cb.column_of_velocity] ** 2, sd, repeat=500, loop=2000)
    with capsys.disabled():
        print("\nwristdyn.fast per-call times [us]: " + ", ".join(f"{k} {v * 1e6:.2f}" for k, v in times.items()))
    assert all(math.isfinite(t) and t > 0.0 for t in times.values())
    calls = {k for k in times if "warmup" not in k}
    assert {"warmup", "generated_warmup"} <= set(times) and len(calls) == 12, sorted(times)
    # Per call, compiled or C++: microseconds. 1 ms would mean a fall back to interpreted code.
    assert all(times[k] < 1e-3 for k in calls), {k: times[k] for k in calls}

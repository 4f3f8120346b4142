"""The generated moving-root kernels (codegen, moving_root=True) against Pinocchio's free-flyer model.

The reference is what :class:`wristdyn.sim.plant.Plant` evaluates on a moving base: the tree appended
to a free flyer (``plant._on_free_flyer``), world gravity, crba and rnea at the free flyer's
configuration, velocity and acceleration; the kernels get the root's velocity and its acceleration
with gravity folded in, a0 − (R0ᵀ·g, 0), in the root's axes. Seeded random states: root pose, twist
and acceleration, strokes and rates.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import wristdyn
from wristdyn.model import codegen
from wristdyn.sim.kernels import _actuator_ints, _mechanism_of, _patterns, _unit_payload_model
from wristdyn.sim.plant import _on_free_flyer

pytestmark = pytest.mark.nojit

SEED = 20240611
"""Seed of every random draw here."""
N_STATES = 12
"""Random states per kernel."""
RTOL = 1e-10
"""|x − x_pin|_max / max(1, |x_pin|_max) for every output."""
WORLD_GRAVITY = np.array([0.3, -1.2, -9.7])
"""An oblique world gravity [m/s^2] (not the model's own)."""


def _kernel_inputs(wrist: wristdyn.Wrist, rng: np.random.Generator) -> tuple[np.ndarray, ...]:
    """(y, S, Ṡ·ṡ, ṡ) of the augmented tree at random strokes (inside the strokes) and rates."""
    cb = wrist.cylinder_bodies
    assert cb is not None
    strokes = (wrist.linkage.pitch.stroke_max, wrist.linkage.swing.stroke_max)
    s = np.array([rng.uniform(0.1, 0.9) * strokes[0], rng.uniform(0.1, 0.9) * strokes[1], rng.uniform(-3.0, 3.0)])
    sd = rng.uniform(-0.2, 0.2, 3) * np.array([1.0, 1.0, 10.0])
    y, big_s, second = cb.coordinates(s)
    col = cb.column_of_velocity
    return y.copy(), big_s.copy(), second * sd[col] * sd[col], sd


def _reference(model: pin.Model, y, big_s, a_bias, sd, pose: pin.SE3, v0, a0) -> dict[str, np.ndarray | float]:
    """Plant's free-flyer evaluation: M_s, b_s, the root's rnea rows, M_bw·S and ½·vᵀ·M·v."""
    full = _on_free_flyer(model, WORLD_GRAVITY)
    data = full.createData()
    q = np.concatenate([pin.SE3ToXYZQUAT(pose), y])
    v = np.concatenate([v0, big_s @ sd])
    m = pin.crba(full, data, q)
    m = np.triu(m) + np.triu(m, 1).T
    b = pin.rnea(full, data, q, v, np.concatenate([a0, a_bias]))
    return {
        "m_s": big_s.T @ m[6:, 6:] @ big_s,
        "b_s": big_s.T @ b[6:],
        "root_force": b[:6],
        "coupling": m[:6, 6:] @ big_s,
        "kinetic": 0.5 * float(v @ m @ v),
    }


@pytest.fixture(scope="module")
def models() -> dict[str, pin.Model]:
    """The augmented tree (cylinder bodies) and its unit payload at P (the root body massless)."""
    wrist = wristdyn.load()
    cb = wrist.cylinder_bodies
    assert cb is not None
    tree = cb.model
    return {"tree": tree, "unit_payload": _unit_payload_model(tree, tree.getFrameId("tool"))}


@pytest.mark.parametrize(("name", "slot"), [("tree", 0), ("unit_payload", 1)])
def test_moving_root_kernel_matches_the_free_flyer(models: dict[str, pin.Model], name: str, slot: int) -> None:
    """M_s, b_s (base Coriolis and a0 coupling), the root force, M_bw·S and the world kinetic energy are Pinocchio's."""
    wrist = wristdyn.load()
    model = models[name]
    blocks, col = _actuator_ints(_mechanism_of(wrist), models["tree"])
    pattern, bias = _patterns(blocks, col, 3)
    gen = codegen.generate_actuator_dynamics(model, pattern, bias, moving_root=True, root_slot=slot)
    fixed = codegen.generate_actuator_dynamics(model, pattern, bias)
    rng = np.random.default_rng(SEED)
    worst = 0.0
    for _ in range(N_STATES):
        y, big_s, a_bias, sd = _kernel_inputs(wrist, rng)
        pose = pin.SE3.Random()
        v0, a0 = rng.uniform(-1.5, 1.5, 6), rng.uniform(-4.0, 4.0, 6)
        a_root = a0 - np.concatenate([pose.rotation.T @ WORLD_GRAVITY, np.zeros(3)])
        got = gen.moving_root_dynamics(y, big_s, a_bias, sd, (v0, a_root))
        expected = _reference(model, y, big_s, a_bias, sd, pose, v0, a0)
        for key, value in expected.items():
            scale = max(1.0, float(np.max(np.abs(value))))
            error = float(np.max(np.abs(np.asarray(got[key]) - value))) / scale
            assert error < RTOL, (name, key, got[key], value)
            worst = max(worst, error)
        # The moving root matters here: the fixed-root b_s (model gravity, no base motion) differs.
        m_fixed, b_fixed = fixed.actuator_space_dynamics(y, big_s, a_bias, sd)
        np.testing.assert_allclose(got["m_s"], m_fixed, rtol=1e-12, atol=1e-14)
        assert np.max(np.abs(got["b_s"] - b_fixed)) > 1e-3 * max(1.0, np.max(np.abs(b_fixed)))
    assert worst < RTOL


def test_a_root_at_rest_with_the_models_gravity_is_the_fixed_kernel(models: dict[str, pin.Model]) -> None:
    """v0 = 0 and a0 − g = −model.gravity reproduce the fixed-root kernel's M_s and b_s (1e-12 relative)."""
    wrist = wristdyn.load()
    model = models["tree"]
    blocks, col = _actuator_ints(_mechanism_of(wrist), model)
    pattern, bias = _patterns(blocks, col, 3)
    gen = codegen.generate_actuator_dynamics(model, pattern, bias, moving_root=True)
    fixed = codegen.generate_actuator_dynamics(model, pattern, bias)
    rng = np.random.default_rng(SEED + 1)
    for _ in range(4):
        y, big_s, a_bias, sd = _kernel_inputs(wrist, rng)
        still = np.concatenate([-np.asarray(model.gravity.linear), np.zeros(3)])
        got = gen.moving_root_dynamics(y, big_s, a_bias, sd, (np.zeros(6), still))
        m_fixed, b_fixed = fixed.actuator_space_dynamics(y, big_s, a_bias, sd)
        np.testing.assert_allclose(got["m_s"], m_fixed, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(got["b_s"], b_fixed, rtol=1e-12, atol=1e-12 * np.max(np.abs(b_fixed)))


def test_fixed_root_kernel_refuses_root_inputs(models: dict[str, pin.Model]) -> None:
    """moving_root_dynamics on a fixed-root kernel, or an output slot that does not exist, is a UsageError."""
    model = models["tree"]
    fixed = codegen.generate_actuator_dynamics(model)
    with pytest.raises(wristdyn.errors.UsageError, match="root"):
        fixed.moving_root_dynamics(
            np.zeros(model.nq), np.ones((model.nv, 3)), np.zeros(model.nv), np.zeros(3), (np.zeros(6),) * 2
        )
    with pytest.raises(wristdyn.errors.UsageError, match="root_slot"):
        codegen.generate_actuator_dynamics(model, moving_root=True, root_slot=2)

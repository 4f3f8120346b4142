"""Shared fixtures: the shipped wrist, a seeded generator, random joint samples."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pytest

import wristdyn.model.wrist
from wristdyn.design.description import DEFAULT_URDF_PATH

if TYPE_CHECKING:
    from wristdyn.sim.plant import Plant

SEED = 20240611
"""Seed of every random sample in the suite."""

N_SAMPLES = 20
"""Number of random poses per property test."""

Sample = tuple[np.ndarray, np.ndarray, np.ndarray]


def _nonzero_uniform(rng: np.random.Generator, low: float, high: float, size: int) -> np.ndarray:
    """Magnitudes uniform in [low, high] with a random sign (never near zero)."""
    return rng.uniform(low, high, size) * rng.choice((-1.0, 1.0), size)


def draw_sample(rng: np.random.Generator, wrist: wristdyn.Wrist, *, margin: float = 0.02) -> Sample:
    """Draw (q, qd, qdd) strictly inside the limits with no special-case zeros.

    α and β are uniform inside [lower + margin, upper − margin] and at least
    ``margin`` away from 0; γ is uniform in (−π, π), also away from 0 and ±π/2;
    rates and accelerations have magnitudes in [0.2, 1.5] with random signs.

    Args:
        rng: Seeded generator.
        wrist: The wrist whose limits are used.
        margin: Distance kept from the limits and from the special values [rad].

    Returns:
        (q, qd, qdd), each of shape (3,).
    """

    def away_from(lo: float, hi: float, specials: tuple[float, ...]) -> float:
        while True:
            x = float(rng.uniform(lo, hi))
            if all(abs(x - s) > margin for s in specials):
                return x

    lo, hi = wrist.lower_limits, wrist.upper_limits
    alpha = away_from(lo[0] + margin, hi[0] - margin, (0.0,))
    beta = away_from(lo[1] + margin, hi[1] - margin, (0.0,))
    gamma = away_from(-math.pi + margin, math.pi - margin, (0.0, math.pi / 2, -math.pi / 2))
    q = np.array([alpha, beta, gamma])
    qd = _nonzero_uniform(rng, 0.2, 1.5, 3)
    qdd = _nonzero_uniform(rng, 0.2, 1.5, 3)
    return q, qd, qdd


@pytest.fixture(scope="session")
def wrist() -> wristdyn.Wrist:
    """The shipped wrist (default gravity, no damping, URDF armature)."""
    return wristdyn.model.wrist.load()


@pytest.fixture
def rng() -> np.random.Generator:
    """A freshly seeded generator (same numbers in every test)."""
    return np.random.default_rng(SEED)


@pytest.fixture
def samples(rng: np.random.Generator, wrist: wristdyn.Wrist) -> Callable[..., list[Sample]]:
    """Factory: ``samples(n=N_SAMPLES, w=wrist)`` gives n seeded (q, qd, qdd) draws."""

    def make(n: int = N_SAMPLES, w: wristdyn.Wrist | None = None) -> list[Sample]:
        return [draw_sample(rng, w if w is not None else wrist) for _ in range(n)]

    return make


@pytest.fixture(scope="session")
def urdf_path() -> Path:
    """Path of the shipped URDF."""
    return DEFAULT_URDF_PATH


@pytest.fixture(scope="session")
def urdf_text(urdf_path: Path) -> str:
    """Text of the shipped URDF."""
    return urdf_path.read_text()


def _edit_once(text: str, old: str, new: str) -> str:
    """Replace a substring that must occur exactly once (so each edit is unambiguous).

    Args:
        text: Document.
        old: Substring to replace; must occur exactly once.
        new: Replacement.

    Returns:
        The edited document.
    """
    count = text.count(old)
    assert count == 1, f"{old!r} occurs {count} times in the URDF, expected once"
    return text.replace(old, new)


@pytest.fixture(scope="session")
def edit_once() -> Callable[[str, str, str], str]:
    """The one-edit helper: ``edit_once(text, old, new)`` (old must occur exactly once)."""
    return _edit_once


ActuatorSample = tuple[np.ndarray, np.ndarray, np.ndarray]


def draw_actuator_sample(rng: np.random.Generator, wrist: wristdyn.Wrist, *, margin: float = 0.03) -> ActuatorSample:
    """Draw (s, ṡ, s̈) in actuator space strictly inside the strokes, with no special-case zeros.

    Strokes x1, x2 are uniform in [margin·S, (1 − margin)·S] and rejected if their
    joint angle is within 0.02 rad of 0; θm is drawn like γ in :func:`draw_sample`.
    Rod speeds have magnitudes in [0.01, 0.08] m/s, rod accelerations in
    [0.05, 0.5] m/s^2, the roll rate and acceleration in [0.2, 1.5], all with random signs.

    Args:
        rng: Seeded generator.
        wrist: The wrist whose stroke ranges are used.
        margin: Fraction of each stroke kept from its ends.

    Returns:
        (s, sd, sdd), each of shape (3,).
    """

    def stroke(linkage) -> float:
        s_max = linkage.stroke_max
        while True:
            x = float(rng.uniform(margin * s_max, (1.0 - margin) * s_max))
            if abs(linkage.angle(x)) > 0.02:
                return x

    while True:
        theta = float(rng.uniform(-math.pi + 0.02, math.pi - 0.02))
        if all(abs(theta - v) > 0.02 for v in (0.0, math.pi / 2, -math.pi / 2)):
            break
    s = np.array([stroke(wrist.linkage.pitch), stroke(wrist.linkage.swing), theta])
    sd = np.concatenate([_nonzero_uniform(rng, 0.01, 0.08, 2), _nonzero_uniform(rng, 0.2, 1.5, 1)])
    sdd = np.concatenate([_nonzero_uniform(rng, 0.05, 0.5, 2), _nonzero_uniform(rng, 0.2, 1.5, 1)])
    return s, sd, sdd


@pytest.fixture
def actuator_samples(rng: np.random.Generator, wrist: wristdyn.Wrist) -> Callable[..., list[ActuatorSample]]:
    """Factory: ``actuator_samples(n=N_SAMPLES, w=wrist)`` gives n seeded (s, ṡ, s̈) draws."""

    def make(n: int = N_SAMPLES, w: wristdyn.Wrist | None = None) -> list[ActuatorSample]:
        return [draw_actuator_sample(rng, w if w is not None else wrist) for _ in range(n)]

    return make


SupplyLimitCase = tuple["Plant", np.ndarray, float, float]

PITCH_AREAS = (math.pi * 0.040**2 / 4.0, math.pi * (0.040**2 - 0.022**2) / 4.0, math.pi * 0.022**2 / 4.0)
"""Hand values of the default 40/22 mm cylinder's A_A, A_B and rod area [m^2]."""
TANK_PRESSURE = 3e5 + 101325.0
"""The default tank pressure, 3 bar gauge [Pa abs]."""
ATMOSPHERE = 101325.0
"""[Pa]."""


@pytest.fixture
def supply_limit(wrist: wristdyn.Wrist) -> Callable[[str, float], SupplyLimitCase]:
    """Factory ``supply_limit(side, margin)``: a circuit whose supply can hold the pitch load to within margin [N].

    side "most": the pitch load (+120.8 N at q = (14°, −9°, 20°)) must be pushed; the compensator
    pressure P is chosen so that the largest force the circuit can make, P·A_A − p_T·A_B − p_atm·A_rod
    (hand formula, hand areas), is load − margin. side "least": the load (−81.5 N at (−30°, 0, 0))
    must be pulled and the smallest force, p_T·A_A − P·A_B − p_atm·A_rod, is load + margin. So
    margin > 0 is just outside what the supply can hold, margin < 0 just inside.

    Returns:
        (plant, s0 at rest, the hand-computed bound [N], the pitch load [N]).
    """
    from dataclasses import replace

    from wristdyn.hydraulics import default_hydraulics
    from wristdyn.sim.plant import Plant

    a_a, a_b, a_r = PITCH_AREAS

    def make(side: str, margin: float) -> SupplyLimitCase:
        q = np.radians([14.0, -9.0, 20.0] if side == "most" else [-30.0, 0.0, 0.0])
        s0 = wrist.actuator_from_joint(q)
        load = float(wrist.actuator_dynamics(s0, np.zeros(3))[2][0])
        assert (load > 50.0) if side == "most" else (load < -50.0)
        if side == "most":
            bound = load - margin
            p_comp = (bound + TANK_PRESSURE * a_b + ATMOSPHERE * a_r) / a_a
        else:
            bound = load + margin
            p_comp = (TANK_PRESSURE * a_a - ATMOSPHERE * a_r - bound) / a_b
        h = default_hydraulics()
        supply = replace(h.supply, compensator_pressure=p_comp, compensator_band=1e3, relief_pressure=p_comp + 1e6)
        return Plant(wrist, replace(h, supply=supply)), s0, bound, load

    return make


def random_plant_state(rng: np.random.Generator, plant: Plant) -> tuple[np.ndarray, np.ndarray]:
    """A core state off the equilibrium of a random pose (tests/test_jacobian.py, test_load_sensing.py).

    The pose is inside the middle half of the pitch and swing ranges; the rates are 1e-3…3e-2 m/s (or rad/s) of
    either sign, the pressures and spools perturbed, the spool rates up to ±20 1/s. Returns the state and
    commands near the equilibrium ones.
    """
    from wristdyn.sim.simulation import equilibrium_state
    from wristdyn.state import IX_PS, IX_U, IX_UD, N_CORE

    w = plant.wrist
    lo, hi = w.lower_limits[:2], w.upper_limits[:2]
    q = np.array([*rng.uniform(lo + 0.25 * (hi - lo), hi - 0.25 * (hi - lo)), rng.uniform(-3.0, 3.0)])
    x, u0 = equilibrium_state(plant, w.actuator_from_joint(q))
    x = x.copy()
    x[3:6] = rng.choice([-1.0, 1.0], 3) * 10.0 ** rng.uniform(-3.0, -1.5, 3)
    x[IX_PS] += rng.uniform(-0.02, 0.02)
    x[IX_PS + 1 : IX_U] += rng.uniform(-0.1, 0.1, IX_U - IX_PS - 1)
    x[IX_U:IX_UD] = u0 + rng.uniform(-0.1, 0.1, 3)
    x[IX_UD:N_CORE] = rng.uniform(-20.0, 20.0, 3)
    return x, u0 + rng.uniform(-0.1, 0.1, 3)

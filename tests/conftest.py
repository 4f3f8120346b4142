"""Shared fixtures: the shipped wrist, a seeded generator, random joint samples."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

import wristdyn.model
from wristdyn.description import DEFAULT_URDF_PATH

SEED = 20240611
"""Seed of every random sample in the suite."""

N_SAMPLES = 20
"""Number of random poses per property test."""

Sample = tuple[np.ndarray, np.ndarray, np.ndarray]


def _nonzero_uniform(rng: np.random.Generator, low: float, high: float, size: int) -> np.ndarray:
    """Magnitudes uniform in [low, high] with a random sign (never near zero)."""
    return rng.uniform(low, high, size) * rng.choice((-1.0, 1.0), size)


def draw_sample(rng: np.random.Generator, wrist: wristdyn.model.Wrist, *, margin: float = 0.02) -> Sample:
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
def wrist() -> wristdyn.model.Wrist:
    """The shipped wrist (default gravity, no damping, URDF armature)."""
    return wristdyn.model.load()


@pytest.fixture
def rng() -> np.random.Generator:
    """A freshly seeded generator (same numbers in every test)."""
    return np.random.default_rng(SEED)


@pytest.fixture
def samples(rng: np.random.Generator, wrist: wristdyn.model.Wrist) -> Callable[..., list[Sample]]:
    """Factory: ``samples(n=N_SAMPLES, w=wrist)`` gives n seeded (q, qd, qdd) draws."""

    def make(n: int = N_SAMPLES, w: wristdyn.model.Wrist | None = None) -> list[Sample]:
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


def draw_actuator_sample(
    rng: np.random.Generator, wrist: wristdyn.model.Wrist, *, margin: float = 0.03
) -> ActuatorSample:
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
def actuator_samples(rng: np.random.Generator, wrist: wristdyn.model.Wrist) -> Callable[..., list[ActuatorSample]]:
    """Factory: ``actuator_samples(n=N_SAMPLES, w=wrist)`` gives n seeded (s, ṡ, s̈) draws."""

    def make(n: int = N_SAMPLES, w: wristdyn.model.Wrist | None = None) -> list[ActuatorSample]:
        return [draw_actuator_sample(rng, w if w is not None else wrist) for _ in range(n)]

    return make

"""Tests of wristdyn.identification.excitation: the Fourier-series trajectory, the limits, the design, identify-plan."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import wristdyn
from wristdyn.cli import commands as cli
from wristdyn.errors import ParameterError
from wristdyn.hydraulics import default_hydraulics
from wristdyn.identification.excitation import (
    FourierTrajectory,
    SearchSettings,
    _at_rest,
    _margins,
    condition_number,
    design_excitation,
    excitation_limits,
    multisine,
)


def _random_series(rng: np.random.Generator, harmonics: int = 4) -> FourierTrajectory:
    return FourierTrajectory(rng.normal(size=3), rng.normal(size=(3, harmonics)), rng.normal(size=(3, harmonics)), 0.3)


def test_fourier_rates_are_the_derivatives(rng: np.random.Generator) -> None:
    """q̇ and q̈ are the time derivatives of q (central differences, 1e-6 relative) and the series has period 1/f."""
    ref = _random_series(rng)
    t = np.linspace(0.0, 2 * ref.end_time, 301)
    h = 1e-5
    q, qd, qdd = ref.sample_many(t)
    qp, qdp, _ = ref.sample_many(t + h)
    qm, qdm, _ = ref.sample_many(t - h)
    np.testing.assert_allclose(qd, (qp - qm) / (2 * h), rtol=1e-6, atol=1e-6 * np.abs(qd).max())
    np.testing.assert_allclose(qdd, (qdp - qdm) / (2 * h), rtol=1e-6, atol=1e-6 * np.abs(qdd).max())
    np.testing.assert_allclose(ref.sample_many(t + ref.end_time)[0], q, atol=1e-12)
    assert ref.end_time == pytest.approx(1.0 / 0.3)
    one = ref.sample(0.7)
    np.testing.assert_allclose(one.q, ref.sample_many(np.array([0.7]))[0][0], rtol=1e-15)


def test_fourier_dict_round_trip_and_checks(rng: np.random.Generator) -> None:
    """to_dict → from_dict gives the same coefficients; bad shapes and frequencies are refused."""
    ref = _random_series(rng)
    back = FourierTrajectory.from_dict(json.loads(json.dumps(ref.to_dict())))
    np.testing.assert_array_equal(back.a, ref.a)
    np.testing.assert_array_equal(back.b, ref.b)
    np.testing.assert_array_equal(back.q0, ref.q0)
    with pytest.raises(ParameterError, match="frequency"):
        FourierTrajectory(ref.q0, ref.a, ref.b, 0.0)
    with pytest.raises(ParameterError):
        FourierTrajectory(ref.q0, ref.a, ref.b[:, :2], 0.3)


def test_at_rest_coefficients_start_at_rest(rng: np.random.Generator) -> None:
    """With the first harmonic from _at_rest, q̇(0) = q̈(0) = 0 (1e-12) for any higher harmonics."""
    a, b = _at_rest(rng.normal(size=(3, 4)), rng.normal(size=(3, 4)))
    ref = FourierTrajectory(np.zeros(3), a, b, 0.2)
    sample = ref.sample(0.0)
    np.testing.assert_allclose(sample.qd, 0.0, atol=1e-12)
    np.testing.assert_allclose(sample.qdd, 0.0, atol=1e-12)


def test_limits_come_from_the_joints_and_the_valves(wrist: wristdyn.Wrist) -> None:
    """The angle limits are the joint limits less the margin; speeds are fraction × rated flow / cap area (or D_m)."""
    h = default_hydraulics()
    lim = excitation_limits(wrist, h, margin=0.1, roll_range=2.0, speed_fraction=0.5)
    np.testing.assert_allclose(lim.lower, [wrist.lower_limits[0] + 0.1, wrist.lower_limits[1] + 0.1, -2.0])
    np.testing.assert_allclose(lim.upper, [wrist.upper_limits[0] - 0.1, wrist.upper_limits[1] - 0.1, 2.0])
    assert lim.rod_speed[0] == pytest.approx(0.5 * h.pitch_valve.rated_flow / h.pitch_cylinder.area_a)
    assert lim.motor_speed == pytest.approx(0.5 * h.roll_valve.rated_flow / h.roll_motor.displacement)
    with pytest.raises(ParameterError, match="margin"):
        excitation_limits(wrist, h, margin=1.0)


def test_multisine_baseline_keeps_the_limits(wrist: wristdyn.Wrist) -> None:
    """The baseline is equal-amplitude, zero-phase sines (a ∝ l, b = 0) within the limits on a fine grid."""
    lim = excitation_limits(wrist)
    base = multisine(wrist, lim, period=5.0, harmonics=3)
    np.testing.assert_array_equal(base.b, 0.0)
    np.testing.assert_allclose(base.a / base.a[:, :1], np.tile([1.0, 2.0, 3.0], (3, 1)), rtol=1e-12)
    t = np.linspace(0.0, 5.0, 2001)
    q, qd, _ = base.sample_many(t)
    assert np.all(_margins(wrist, lim, q, qd) >= 0.0)


@pytest.mark.parametrize(("what", "harmonics", "gain"), [(("payload_mass", "friction"), 3, 1.1), (("base",), 2, 10.0)])
def test_design_beats_the_multisine_within_the_limits(
    wrist: wristdyn.Wrist, what: tuple[str, ...], harmonics: int, gain: float
) -> None:
    """The design's condition number is at least ``gain`` × lower than the multi-sine's, within every limit.

    Measured (period 5 s, 40 samples, 20 iterations): payload mass and friction 2.58 against 3.13 with 3 harmonics;
    base parameters 1.3e5 against 9.1e6 with 2 harmonics.
    """
    search = SearchSettings(samples=40, maxiter=20)
    plan = design_excitation(wrist, period=5.0, harmonics=harmonics, what=what, search=search)
    assert plan.condition_number * gain < plan.baseline_condition_number
    t = np.linspace(0.0, 5.0, 2001)
    q, qd, _ = plan.trajectory.sample_many(t)
    assert np.all(_margins(wrist, plan.limits, q, qd) >= 0.0)
    plan.trajectory.validate(wrist)
    assert condition_number(wrist, plan.trajectory, what=what, samples=40) == pytest.approx(plan.condition_number)


def test_design_at_rest_starts_at_rest(wrist: wristdyn.Wrist) -> None:
    """at_rest=True gives a trajectory with q̇(0) = q̈(0) = 0, within the limits, and a finite condition number."""
    search = SearchSettings(samples=30, maxiter=3, starts=2)
    plan = design_excitation(wrist, period=5.0, harmonics=3, at_rest=True, search=search)
    sample = plan.trajectory.sample(0.0)
    np.testing.assert_allclose(sample.qd, 0.0, atol=1e-12)
    np.testing.assert_allclose(sample.qdd, 0.0, atol=1e-12)
    assert math.isfinite(plan.condition_number) and plan.condition_number > 1.0


def test_identify_plan_writes_the_plan(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`wristdyn identify-plan` writes the coefficients and both condition numbers, and prints them."""
    out = tmp_path / "plan.json"
    argv = ["identify-plan", "-o", str(out), "--duration", "4", "--harmonics", "2", "--maxiter", "2"]
    assert cli.main(argv) == 0
    plan = json.loads(out.read_text())
    assert plan["period_s"] == pytest.approx(4.0)
    assert plan["harmonics"] == 2
    ref = FourierTrajectory.from_dict(plan["trajectory"])
    assert ref.end_time == pytest.approx(4.0)
    printed = capsys.readouterr().out
    assert f"{plan['condition_number']:.4g} designed" in printed
    assert f"{plan['baseline_condition_number']:.4g} multi-sine" in printed


@pytest.mark.parametrize(
    "argv",
    [["identify-plan", "--harmonics", "1"], ["identify-plan", "--duration", "-2"], ["identify-plan", "--what", "x"]],
)
def test_identify_plan_refuses_bad_arguments(argv: list[str], tmp_path: Path) -> None:
    """Bad harmonics or durations are usage errors (exit 2); an unknown what is an invalid input (exit 1)."""
    argv = [*argv, "-o", str(tmp_path / "p.json")]
    if "--what" in argv:
        assert cli.main(argv) == cli.EXIT_INVALID
    else:
        with pytest.raises(SystemExit) as exc:
            cli.main(argv)
        assert exc.value.code == 2

"""Properties of the joint reference trajectories (wristdyn.trajectory)."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

import wristdyn.model.paper
from wristdyn.errors import InputShapeError, JointLimitError, ParameterError, UsageError
from wristdyn.trajectory import (
    FunctionTrajectory,
    Hold,
    MinimumJerk,
    ReferenceSample,
    Sine,
    Step,
    Table,
    ToolDirections,
    Trajectory,
    Waypoints,
    as_trajectory,
)

H = 1e-5  # [s]: finite-difference step of the derivative checks
Q0 = np.array([0.1, -0.2, 0.3])
Q1 = np.array([-0.3, 0.25, -1.2])
TABLE_T = np.array([0.0, 0.4, 1.1, 1.5, 2.3])
TABLE_Q = np.array(
    [
        [0.0, 0.0, 0.0],
        [0.2, -0.1, 0.5],
        [0.35, 0.05, 0.4],
        [0.1, 0.3, 1.5],
        [-0.2, 0.1, 2.0],
    ]
)


def _directions() -> tuple[np.ndarray, np.ndarray]:
    """Four tool directions of random lengths from seeded angles inside the limits, and their times."""
    rng = np.random.default_rng(7)
    alphas = rng.uniform(-0.5, 0.5, 4)
    betas = rng.uniform(-0.45, 0.45, 4)
    lengths = rng.uniform(0.1, 5.0, 4)
    dirs = wristdyn.model.paper.tool_position(1.0, alphas, betas) * lengths[:, None]
    return np.array([0.0, 0.7, 1.5, 2.0]), dirs


def _trajectories() -> dict[str, Trajectory]:
    """One instance of each smooth trajectory type, with knots (times to avoid in difference checks)."""
    times, dirs = _directions()
    return {
        "minimum_jerk": MinimumJerk(Q0, Q1, t0=0.3, duration=1.2),
        "sine": Sine([0.1, -0.1, 0.0], [0.3, 0.2, 1.0], [0.7, 1.3, 2.0], [0.0, 0.5, -1.0]),
        "waypoints": Waypoints([0.0, 0.5, 1.2, 2.0], [Q0, Q1, Q0 * 2, Q1 / 2]),
        "tool_directions": ToolDirections(times, dirs, gamma=[0.0, 1.0, -0.5, 0.2]),
        "table_cubic": Table(TABLE_T, TABLE_Q),
        "table_linear": Table(TABLE_T, TABLE_Q, interpolation="linear"),
        "hold": Hold(Q0),
        "step": Step(Q0, Q1, t_step=0.8),
    }


TRAJECTORIES = _trajectories()

KNOTS: dict[str, np.ndarray] = {
    "minimum_jerk": np.array([0.3, 1.5]),
    "waypoints": np.array([0.0, 0.5, 1.2, 2.0]),
    "tool_directions": np.array([0.0, 0.7, 1.5, 2.0]),
    "table_cubic": TABLE_T,
    "table_linear": TABLE_T,
    "step": np.array([0.8]),
}


def _smooth_times(name: str, rng: np.random.Generator, n: int = 40) -> np.ndarray:
    """Seeded times in [−0.5, 3] s at least 1 ms from the trajectory's knots."""
    knots = KNOTS.get(name, np.zeros(0))
    out: list[float] = []
    while len(out) < n:
        t = float(rng.uniform(-0.5, 3.0))
        if knots.size == 0 or np.min(np.abs(knots - t)) > 1e-3:
            out.append(t)
    return np.array(out)


# --- derivatives --------------------------------------------------------------------------
@pytest.mark.parametrize("name", sorted(TRAJECTORIES))
def test_analytic_rates_match_central_differences(name, rng):
    """q̇ of every trajectory equals the central difference of q, and q̈ that of q̇ (away from knots)."""
    traj = TRAJECTORIES[name]
    for t in _smooth_times(name, rng):
        s = traj.sample(t)
        fd_qd = (traj.sample(t + H).q - traj.sample(t - H).q) / (2 * H)
        fd_qdd = (traj.sample(t + H).qd - traj.sample(t - H).qd) / (2 * H)
        np.testing.assert_allclose(s.qd, fd_qd, rtol=0, atol=1e-6, err_msg=f"{name} qd at t={t}")
        np.testing.assert_allclose(s.qdd, fd_qdd, rtol=0, atol=1e-5, err_msg=f"{name} qdd at t={t}")


@pytest.mark.parametrize("name", sorted(TRAJECTORIES))
def test_vectorised_positions_equal_samples(name, rng):
    """positions(times) and __call__ give the same q as sample(t).q, knots included."""
    traj = TRAJECTORIES[name]
    times = np.concatenate([_smooth_times(name, rng, 20), KNOTS.get(name, np.zeros(0))])
    batch = traj.positions(times)
    assert batch.shape == (len(times), 3)
    for t, row in zip(times, batch, strict=True):
        np.testing.assert_allclose(row, traj.sample(t).q, rtol=0, atol=1e-14)
        np.testing.assert_allclose(traj(t), traj.sample(t).q, rtol=0, atol=0)


@pytest.mark.parametrize("name", sorted(set(TRAJECTORIES) - {"sine"}))
def test_constant_after_end_time(name):
    """Every non-periodic trajectory (all but Sine) is constant with zero rate and acceleration after end_time."""
    traj = TRAJECTORIES[name]
    end = traj.sample(traj.end_time)
    for dt in (1e-3, 0.5, 10.0):
        later = traj.sample(traj.end_time + dt)
        np.testing.assert_allclose(later.q, end.q, rtol=0, atol=1e-15)
        np.testing.assert_array_equal(later.qd, np.zeros(3))
        np.testing.assert_array_equal(later.qdd, np.zeros(3))


# --- minimum jerk and waypoints ------------------------------------------------------------------
def test_minimum_jerk_boundary_conditions():
    """MinimumJerk holds q0 before t0, starts and ends at rest, reaches q1 at t0 + duration, peaks at 1.875·Δ/T."""
    traj = MinimumJerk(Q0, Q1, t0=0.5, duration=2.0)
    for t in (-1.0, 0.0, 0.5):
        s = traj.sample(t)
        np.testing.assert_allclose(s.q, Q0, rtol=0, atol=1e-15)
        np.testing.assert_allclose(s.qd, 0.0, rtol=0, atol=1e-15)
        np.testing.assert_allclose(s.qdd, 0.0, rtol=0, atol=1e-15)
    end = traj.sample(2.5)
    np.testing.assert_allclose(end.q, Q1, rtol=0, atol=1e-15)
    np.testing.assert_allclose(end.qd, 0.0, rtol=0, atol=1e-15)
    np.testing.assert_allclose(end.qdd, 0.0, rtol=0, atol=1e-14)
    mid = traj.sample(1.5)
    np.testing.assert_allclose(mid.q, 0.5 * (Q0 + Q1), rtol=0, atol=1e-15)
    np.testing.assert_allclose(mid.qd, 1.875 * (Q1 - Q0) / 2.0, rtol=1e-12)
    np.testing.assert_allclose(mid.qdd, 0.0, rtol=0, atol=1e-14)
    assert traj.end_time == 2.5


def test_waypoints_pass_through_points_at_rest():
    """Waypoints reach every point at its time with zero rate and acceleration, and never overshoot between."""
    times = np.array([0.0, 0.4, 1.0, 1.3])
    points = np.array([Q0, Q1, Q0 + 0.1, Q1 - 0.2])
    traj = Waypoints(times, points)
    for t, p in zip(times, points, strict=True):
        s = traj.sample(t)
        np.testing.assert_allclose(s.q, p, rtol=0, atol=1e-15)
        np.testing.assert_allclose(s.qd, 0.0, rtol=0, atol=1e-14)
        np.testing.assert_allclose(s.qdd, 0.0, rtol=0, atol=1e-12)
    for k in range(len(times) - 1):
        grid = np.linspace(times[k], times[k + 1], 101)
        q = traj.positions(grid)
        lo = np.minimum(points[k], points[k + 1]) - 1e-15
        hi = np.maximum(points[k], points[k + 1]) + 1e-15
        assert np.all((q >= lo) & (q <= hi))
    single = Waypoints([1.0], [Q1])
    np.testing.assert_array_equal(single.sample(0.0).q, Q1)
    np.testing.assert_array_equal(single.sample(5.0).qd, np.zeros(3))


def test_tool_directions_reproduce_the_directions(wrist):
    """At each waypoint time the tool axis (paper eq. 2 and the model's P) is parallel to the target direction."""
    times, dirs = _directions()
    gammas = np.array([0.0, 1.0, -0.5, 0.2])
    traj = ToolDirections(times, dirs, gamma=gammas)
    for t, d, g in zip(times, dirs, gammas, strict=True):
        q = traj.sample(t).q
        unit = d / np.linalg.norm(d)
        p = wristdyn.model.paper.tool_position(1.0, q[0], q[1])
        np.testing.assert_allclose(p, unit, rtol=0, atol=1e-12)
        p_model = wrist.tool_position(q)
        np.testing.assert_allclose(p_model / np.linalg.norm(p_model), unit, rtol=0, atol=1e-12)
        assert q[2] == pytest.approx(g, abs=1e-15)
    constant = ToolDirections(times, dirs, gamma=0.7)
    np.testing.assert_allclose(constant.positions(np.linspace(-1, 3, 50))[:, 2], 0.7, rtol=0, atol=1e-15)
    np.testing.assert_allclose(constant.joint_waypoints.points[:, :2], traj.joint_waypoints.points[:, :2])


# --- table ----------------------------------------------------------------------------------
@pytest.mark.parametrize("interpolation", ["cubic", "linear"])
def test_table_interpolates_rows_and_holds_ends(interpolation):
    """Table passes through its rows, holds its first and last rows outside, and stays within each row pair."""
    table = Table(TABLE_T, TABLE_Q, interpolation=interpolation)
    for t, q in zip(TABLE_T, TABLE_Q, strict=True):
        np.testing.assert_allclose(table(t), q, rtol=0, atol=1e-14)
    np.testing.assert_array_equal(table(-3.0), TABLE_Q[0])
    np.testing.assert_array_equal(table(9.0), TABLE_Q[-1])
    np.testing.assert_array_equal(table.sample(-3.0).qd, np.zeros(3))
    np.testing.assert_array_equal(table.sample(9.0).qd, np.zeros(3))
    for k in range(len(TABLE_T) - 1):
        q = table.positions(np.linspace(TABLE_T[k], TABLE_T[k + 1], 51))
        lo = np.minimum(TABLE_Q[k], TABLE_Q[k + 1]) - 1e-14
        hi = np.maximum(TABLE_Q[k], TABLE_Q[k + 1]) + 1e-14
        assert np.all((q >= lo) & (q <= hi)), f"overshoot in segment {k}"


def test_cubic_table_rate_is_continuous():
    """The cubic table's q̇ is continuous at every row, including the joins to the held ends (C¹)."""
    table = Table(TABLE_T, TABLE_Q)
    eps = 1e-9
    for t in TABLE_T:
        np.testing.assert_allclose(table.sample(t - eps).qd, table.sample(t + eps).qd, rtol=0, atol=1e-6)
    np.testing.assert_allclose(table.sample(TABLE_T[0]).qd, 0.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(table.sample(TABLE_T[-1]).qd, 0.0, rtol=0, atol=1e-12)


def test_table_csv_round_trip(tmp_path: Path):
    """to_csv then from_csv gives back the table, in radians and in degree columns."""
    table = Table(TABLE_T, TABLE_Q)
    for degrees in (False, True):
        path = tmp_path / f"ref_{degrees}.csv"
        table.to_csv(path, degrees=degrees)
        header = path.read_text().splitlines()[0]
        assert header == ("t,alpha_deg,beta_deg,gamma_deg" if degrees else "t,alpha,beta,gamma")
        back = Table.from_csv(path)
        np.testing.assert_allclose(back.t, TABLE_T, rtol=0, atol=0)
        np.testing.assert_allclose(back.q, TABLE_Q, rtol=1e-15, atol=1e-15)
        times = np.linspace(-0.5, 2.8, 37)
        np.testing.assert_allclose(back.positions(times), table.positions(times), rtol=0, atol=1e-14)


def test_table_csv_degree_columns(tmp_path: Path):
    """Degree columns (any mix, any case, with comments and blank lines) are read and converted to radians."""
    path = tmp_path / "deg.csv"
    path.write_text("# a reference\nT, Alpha_deg, beta, gamma_deg\n0, 0, 0.1, 90\n\n1.5, 30, -0.2, -180\n")
    table = Table.from_csv(path, interpolation="linear")
    np.testing.assert_allclose(table.t, [0.0, 1.5])
    np.testing.assert_allclose(table.q, [[0.0, 0.1, math.pi / 2], [math.pi / 6, -0.2, -math.pi]], rtol=1e-15)
    assert table.interpolation == "linear"


@pytest.mark.parametrize(
    ("text", "field_part", "cls"),
    [
        ("time,alpha,beta,gamma\n0,0,0,0\n1,0,0,0\n", "header", UsageError),
        ("t,alpha,beta\n0,0,0\n1,0,0\n", "header", UsageError),
        ("t,alpha,beta,gamma\n0,0,0,0\n1,0,0\n", "line 3", UsageError),
        ("t,alpha,beta,gamma\n0,0,0,0\n1,0,nan,0\n", "beta (line 3)", ParameterError),
        ("t,alpha,beta,gamma\n0,0,0,0\n1,0,zero,0\n", "beta (line 3)", UsageError),
        ("t,alpha,beta,gamma\n0,0,0,0\n1,0,0,0\n1,0.1,0,0\n", "t (line 4)", ParameterError),
        ("t,alpha,beta,gamma\n0,0,0,0\n", "path", UsageError),
        ("", "path", UsageError),
    ],
)
def test_table_csv_refuses_bad_files(tmp_path: Path, text, field_part, cls):
    """from_csv raises an error naming the header, the line or the column of the problem.

    UsageError for a file that is not in the format (header, column count, a cell that is not a number),
    ParameterError for a bad value (NaN, times out of order).
    """
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(cls) as info:
        Table.from_csv(path)
    assert field_part in info.value.field


def test_table_csv_missing_file(tmp_path: Path):
    """from_csv of a missing file raises UsageError naming the path."""
    with pytest.raises(UsageError) as info:
        Table.from_csv(tmp_path / "missing.csv")
    assert info.value.field == "path"


# --- joint limits -------------------------------------------------------------------------------
def test_validate_refuses_pitch_beyond_35_degrees(wrist):
    """validate() raises JointLimitError naming alpha, the farthest value and the ±35° range."""
    target = np.array([math.radians(40.0), 0.0, 0.0])
    traj = MinimumJerk(np.zeros(3), target, t0=0.2, duration=1.0)
    with pytest.raises(JointLimitError) as info:
        traj.validate(wrist)
    err = info.value
    assert err.name == "alpha"
    assert err.value == pytest.approx(math.radians(40.0), abs=1e-12)
    assert err.lower == pytest.approx(math.radians(-35.0), abs=1e-12)
    assert err.upper == pytest.approx(math.radians(35.0), abs=1e-12)
    assert "alpha" in str(err) and "0.698" in str(err) and "0.6108" in str(err)


def test_validate_names_beta_and_catches_intermediate_excursions(wrist):
    """A waypoint beyond the swing limit between in-range ends, and a too-wide sine, are refused naming the axis."""
    inside = np.array([0.1, 0.1, 0.0])
    beyond = np.array([0.1, math.radians(-31.0), 5.0])
    with pytest.raises(JointLimitError) as info:
        Waypoints([0.0, 1.0, 2.0], [inside, beyond, inside]).validate(wrist)
    assert info.value.name == "beta"
    assert info.value.value == pytest.approx(math.radians(-31.0), abs=1e-12)
    with pytest.raises(JointLimitError) as info:
        Sine([0.3, 0.0, 0.0], [0.35, 0.1, 0.0], [0.5, 0.5, 0.0]).validate(wrist)
    assert info.value.name == "alpha"
    assert info.value.value == pytest.approx(0.65, abs=1e-12)


def test_validate_accepts_references_within_limits(wrist):
    """validate() accepts every built-in trajectory that stays inside the limits (roll unbounded)."""
    for name, traj in TRAJECTORIES.items():
        traj.validate(wrist)  # all inside; must not raise
        assert isinstance(traj, Trajectory), name
    Sine([0.0, 0.0, 0.0], [0.61, 0.52, 100.0], [1.0, 2.0, 3.0]).validate(wrist)
    Step(np.zeros(3), [0.0, 0.0, 50.0], t_step=0.1).validate(wrist)


def test_validate_refuses_step_beyond_limit(wrist):
    """validate() sees a step to beyond the pitch limit (the value after t_step)."""
    with pytest.raises(JointLimitError) as info:
        Step(np.zeros(3), [-0.7, 0.0, 0.0], t_step=0.25).validate(wrist)
    assert info.value.name == "alpha" and info.value.value == pytest.approx(-0.7)


def test_validate_refuses_non_finite_callable(wrist):
    """A callable reference that returns NaN is refused with ParameterError, not passed on."""
    traj = as_trajectory(lambda t: np.array([0.0, math.nan if t > 0.5 else 0.0, 0.0]), end_time=1.0)
    with pytest.raises(ParameterError):
        traj.validate(wrist)


# --- callables ---------------------------------------------------------------------------------
def test_as_trajectory_callable_uses_central_differences():
    """A plain callable gets q̇ and q̈ from central differences (h = 1e-4 s) within their O(h²) error."""

    def fun(t: float) -> np.ndarray:
        return np.array([0.3 * math.sin(2.0 * t), 0.1 * t**2, math.cos(t)])

    traj = as_trajectory(fun)
    assert isinstance(traj, FunctionTrajectory) and traj.h == 1e-4
    for t in np.linspace(-1.0, 2.0, 13):
        s = traj.sample(t)
        np.testing.assert_allclose(s.q, fun(t), rtol=0, atol=0)
        qd = np.array([0.6 * math.cos(2.0 * t), 0.2 * t, -math.sin(t)])
        qdd = np.array([-1.2 * math.sin(2.0 * t), 0.2, -math.cos(t)])
        np.testing.assert_allclose(s.qd, qd, rtol=0, atol=1e-8)
        np.testing.assert_allclose(s.qdd, qdd, rtol=0, atol=1e-5)


def test_as_trajectory_passes_trajectories_and_wraps_constants():
    """as_trajectory returns a Trajectory unchanged, a constant q as a Hold, and refuses anything else."""
    traj = TRAJECTORIES["minimum_jerk"]
    assert as_trajectory(traj) is traj
    held = as_trajectory([0.1, 0.2, 0.3])
    assert isinstance(held, Hold)
    np.testing.assert_array_equal(held(4.0), [0.1, 0.2, 0.3])
    with pytest.raises(UsageError) as info:
        as_trajectory("sine")
    assert info.value.field == "reference"
    bad = as_trajectory(lambda t: np.zeros(2))
    with pytest.raises(InputShapeError):
        bad.sample(0.0)


# --- bad inputs ----------------------------------------------------------------------------------
BAD_INPUTS: list[tuple[str, Callable[[], object], str]] = [
    ("hold shape", lambda: Hold([0.0, 0.0]), "Hold.q"),
    ("hold nan", lambda: Hold([0.0, math.nan, 0.0]), "Hold.q"),
    ("step nan time", lambda: Step(Q0, Q1, t_step=math.inf), "Step.t_step"),
    ("mj zero duration", lambda: MinimumJerk(Q0, Q1, 0.0, 0.0), "MinimumJerk.duration"),
    ("mj negative duration", lambda: MinimumJerk(Q0, Q1, 0.0, -1.0), "MinimumJerk.duration"),
    ("mj q1 shape", lambda: MinimumJerk(Q0, np.zeros((3, 1)), 0.0, 1.0), "MinimumJerk.q1"),
    ("sine frequency", lambda: Sine(0.0, 0.1, [1.0, -1.0, 0.0]), "Sine.frequency"),
    ("sine amplitude nan", lambda: Sine(0.0, [0.1, math.nan, 0.0], 1.0), "Sine.amplitude"),
    ("waypoints order", lambda: Waypoints([0.0, 1.0, 1.0], [Q0, Q1, Q0]), "Waypoints.times[2]"),
    ("waypoints shape", lambda: Waypoints([0.0, 1.0], [Q0]), "Waypoints.points"),
    ("waypoints nan", lambda: Waypoints([0.0, 1.0], [Q0, [0.0, 0.0, math.nan]]), "Waypoints.points[1] (gamma)"),
    ("waypoints empty", lambda: Waypoints([], np.zeros((0, 3))), "Waypoints.times"),
    ("tool zero", lambda: ToolDirections([0.0, 1.0], [[0, 0, 1], [0, 0, 0]]), "ToolDirections.directions[1]"),
    ("tool nan", lambda: ToolDirections([0.0, 1.0], [[0, 0, 1], [0, math.nan, 1]]), "ToolDirections.directions[1]"),
    ("tool shape", lambda: ToolDirections([0.0, 1.0], [[0, 0, 1]]), "ToolDirections.directions"),
    ("tool gamma", lambda: ToolDirections([0.0, 1.0], [[0, 0, 1], [0, 0, 1]], gamma=[0, 1, 2]), "ToolDirections.gamma"),
    ("tool times", lambda: ToolDirections([1.0, 0.0], [[0, 0, 1], [0, 0, 1]]), "ToolDirections.times[1]"),
    ("table one row", lambda: Table([0.0], [Q0]), "Table.t"),
    ("table order", lambda: Table([0.0, 2.0, 1.0], [Q0, Q1, Q0]), "Table.t[2]"),
    ("table nan", lambda: Table([0.0, 1.0], [Q0, [0.0, math.nan, 0.0]]), "Table.q[1] (beta)"),
    ("table kind", lambda: Table([0.0, 1.0], [Q0, Q1], interpolation="quadratic"), "Table.interpolation"),  # type: ignore[arg-type]
    ("sample nan", lambda: ReferenceSample(Q0, Q0, np.array([0.0, math.nan, 0.0])), "ReferenceSample.qdd"),
    ("sample time", lambda: TRAJECTORIES["minimum_jerk"].sample(math.nan), "t"),
    ("function h", lambda: FunctionTrajectory(math.sin, h=0.0), "h"),
    ("function duration", lambda: FunctionTrajectory(math.sin, duration=-1.0), "duration"),
    ("validate step", lambda: TRAJECTORIES["hold"].validate(None, step=0.0), "step"),  # type: ignore[arg-type]
]


MISUSE_INPUTS: dict[str, type[Exception]] = {
    "hold shape": InputShapeError,
    "mj q1 shape": InputShapeError,
    "waypoints shape": InputShapeError,
    "waypoints empty": InputShapeError,
    "tool shape": InputShapeError,
    "tool gamma": InputShapeError,
    "table one row": InputShapeError,
    "table kind": UsageError,
}
"""The BAD_INPUTS cases that are misuse (a wrong shape or option), not a bad physical value."""


@pytest.mark.parametrize(("case", "make", "field"), BAD_INPUTS, ids=[c[0] for c in BAD_INPUTS])
def test_bad_inputs_raise_parameter_error_naming_the_field(case, make, field):
    """NaN/inf, non-positive durations, unordered times and zero directions raise ParameterError naming the field.

    Wrong shapes raise InputShapeError and an unknown interpolation UsageError (MISUSE_INPUTS).
    """
    with pytest.raises(MISUSE_INPUTS.get(case, ParameterError)) as info:
        make()
    assert info.value.field == field, case


def test_trajectories_are_frozen():
    """Trajectories and samples are immutable: attributes cannot be rebound and arrays are read-only."""
    traj = MinimumJerk(Q0, Q1, 0.0, 1.0)
    with pytest.raises(AttributeError):
        traj.duration = 2.0  # type: ignore[misc]
    with pytest.raises(ValueError):
        traj.q0[0] = 1.0
    s = traj.sample(0.5)
    with pytest.raises(ValueError):
        s.q[0] = 1.0
    source = np.array(Q0)
    held = Hold(source)
    source[0] = 9.0
    assert held.q[0] == Q0[0]


def test_sample_many_equals_sample_for_every_trajectory():
    """sample_many(times) equals sample(t) row by row for every trajectory type (vectorised or looped)."""
    from wristdyn import trajectory as tr

    q0, q1 = np.radians([-5.0, 3.0, 10.0]), np.radians([12.0, -8.0, 40.0])
    cases = [
        tr.Hold(q0),
        tr.Step(q0, q1, 0.2),
        tr.MinimumJerk(q0, q1, 0.1, 0.5),
        tr.Sine(q0, np.radians([4.0, 3.0, 20.0]), np.array([1.0, 2.0, 0.5]), np.array([0.1, 0.2, 0.3])),
        tr.Waypoints(np.array([0.0, 0.3, 0.7]), np.vstack([q0, q1, q0])),
        tr.ToolDirections(np.array([0.0, 0.5]), np.array([[0.0, 0.0, 1.0], [0.2, -0.1, 1.0]])),
        tr.Table(np.array([0.0, 0.2, 0.5, 0.9]), np.vstack([q0, q1, q0, q1])),
        tr.as_trajectory(lambda t: q0 + np.sin(t) * (q1 - q0)),
    ]
    times = np.linspace(-0.1, 1.1, 37)
    for traj in cases:
        q, qd, qdd = traj.sample_many(times)
        assert q.shape == qd.shape == qdd.shape == (37, 3), type(traj).__name__
        for k, t in enumerate(times):
            r = traj.sample(float(t))
            np.testing.assert_allclose(q[k], r.q, atol=1e-12, err_msg=type(traj).__name__)
            np.testing.assert_allclose(qd[k], r.qd, atol=1e-9, err_msg=type(traj).__name__)
            np.testing.assert_allclose(qdd[k], r.qdd, atol=1e-6, err_msg=type(traj).__name__)

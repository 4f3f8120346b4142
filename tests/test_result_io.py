"""SimResult I/O and presentation: the CSV round trip, Table.from_csv of a record, progress bar, repr."""

from __future__ import annotations

import csv
import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

import wristdyn
from wristdyn.errors import UsageError
from wristdyn.sim.result import SimResult
from wristdyn.sim.simulation import simulate
from wristdyn.trajectory import Hold, MinimumJerk, Table

ARRAYS = ("t", "q", "qd", "q_ref", "s", "sd", "spool", "command", "actuator_force")
DICTS = ("pressures", "flows", "energy", "volume")
SCALARS = ("step", "control_period", "wall_time", "cavitation_events", "min_pressure", "info", "warnings")


@pytest.fixture(scope="module")
def move(wrist: wristdyn.Wrist) -> SimResult:
    """A 0.3 s three-axis move with 10 kg (compiled engine)."""
    ref = MinimumJerk(np.zeros(3), np.radians([10.0, -8.0, 30.0]), t0=0.05, duration=0.2)
    return simulate(wrist, ref, 0.3, payload=10.0)


@pytest.fixture(scope="module")
def overdriven(wrist: wristdyn.Wrist) -> SimResult:
    """A 60 ms open-loop run with clipped, reversing full-opening commands: warnings and cavitation."""

    def commands(t: float) -> np.ndarray:
        return np.array([1.3, -1.3, 1.3]) * (1.0 if (25.0 * t) % 1.0 < 0.5 else -1.0)

    return simulate(wrist, Hold(np.radians([15.0, 0.0, 0.0])), 0.06, payload=10.0, valve_commands=commands)


def assert_same_arrays(back: SimResult, original: SimResult) -> None:
    """Every array and array dict of back equals the original's exactly (same keys, same order, same bits)."""
    for name in ARRAYS:
        a, b = getattr(back, name), getattr(original, name)
        assert a.shape == b.shape, name
        np.testing.assert_array_equal(a, b, err_msg=name, strict=True)
    for name in DICTS:
        a, b = getattr(back, name), getattr(original, name)
        assert list(a) == list(b), name
        for key in b:
            np.testing.assert_array_equal(a[key], b[key], err_msg=f"{name}[{key}]", strict=True)


@pytest.mark.parametrize("which", ["move", "overdriven"])
def test_csv_round_trip_is_exact(tmp_path: Path, which: str, request: pytest.FixtureRequest) -> None:
    """from_csv(to_csv(r)) has every array of r bit for bit, hence the same energy and volume balances."""
    result: SimResult = request.getfixturevalue(which)
    back = SimResult.from_csv(result.to_csv(tmp_path / "run.csv"))
    assert_same_arrays(back, result)
    assert back.energy_balance() == result.energy_balance()
    assert back.volume_balance() == result.volume_balance()


def test_default_csv_is_a_plain_table_without_scalars(tmp_path: Path, move: SimResult) -> None:
    """The default file is one header line and one row per sample; the scalars read back as documented defaults."""
    path = move.to_csv(tmp_path / "run.csv")
    lines = path.read_text().splitlines()
    assert len(lines) == len(move.t) + 1
    assert lines[0].startswith("t_s,alpha_rad,")
    back = SimResult.from_csv(path)
    assert math.isnan(back.step) and math.isnan(back.control_period)
    assert back.wall_time == 0.0
    assert back.cavitation_events == {} and back.min_pressure == {} and back.info == {} and back.warnings == []


def test_csv_metadata_round_trip(tmp_path: Path, overdriven: SimResult) -> None:
    """With metadata=True the scalars (info, warnings, cavitation counts, ...) come back equal, and the arrays too."""
    assert overdriven.warnings, "the fixture is meant to have warnings"
    assert sum(overdriven.cavitation_events.values()) > 0, "the fixture is meant to cavitate"
    path = overdriven.to_csv(tmp_path / "run.csv", metadata=True)
    text = path.read_text()
    assert text.startswith("# wristdyn SimResult\n")
    back = SimResult.from_csv(path)
    assert_same_arrays(back, overdriven)
    for name in SCALARS:
        assert getattr(back, name) == getattr(overdriven, name), name
    assert back.summary() == overdriven.summary()


def test_csv_keeps_awkward_floats(tmp_path: Path, move: SimResult) -> None:
    """-0.0, a subnormal, 0.1 + 0.2, the largest double, NaN and ±inf are written as repr and read back exactly."""
    special = np.array([-0.0, 5e-324, 0.1 + 0.2, 1.7976931348623157e308, math.nan, math.inf, -math.inf, 1 / 3])
    q = move.q.copy()
    q[: len(special), 0] = special
    odd = dataclasses.replace(move, q=q)
    path = odd.to_csv(tmp_path / "odd.csv")
    rows = list(csv.reader(path.read_text().splitlines()))
    assert [rows[1 + i][1] for i in range(4)] == ["-0.0", "5e-324", "0.30000000000000004", "1.7976931348623157e+308"]
    back = SimResult.from_csv(path)
    np.testing.assert_array_equal(back.q, odd.q, strict=True)  # NaN equal to NaN here
    assert math.copysign(1.0, back.q[0, 0]) == -1.0


def test_from_csv_refuses_bad_files(tmp_path: Path, move: SimResult) -> None:
    """A missing file, a missing column, a short row or a non-number raise UsageError naming it.

    UsageError: the file is not in the format SimResult.to_csv writes (not a bad physical value).
    """
    with pytest.raises(UsageError) as info:
        SimResult.from_csv(tmp_path / "missing.csv")
    assert info.value.field == "path"
    lines = move.to_csv(tmp_path / "run.csv").read_text().splitlines()
    header = lines[0].split(",")
    cut = [",".join(c for j, c in enumerate(line.split(",")) if header[j] != "x2_rate_m_s") for line in lines]
    (tmp_path / "cut.csv").write_text("\n".join(cut) + "\n")
    with pytest.raises(UsageError, match="x2_rate_m_s"):
        SimResult.from_csv(tmp_path / "cut.csv")
    (tmp_path / "short.csv").write_text("\n".join([*lines[:3], "0.1,0.2", *lines[3:]]) + "\n")
    with pytest.raises(UsageError) as info:
        SimResult.from_csv(tmp_path / "short.csv")
    assert info.value.field == "line 4"
    bad = lines[2].split(",")
    bad[3] = "oops"
    (tmp_path / "text.csv").write_text("\n".join([lines[0], lines[1], ",".join(bad), *lines[3:]]) + "\n")
    with pytest.raises(UsageError) as info:
        SimResult.from_csv(tmp_path / "text.csv")
    assert info.value.field == f"{header[3]} (line 3)"


# --- Table.from_csv of a record ----------------------------------------------------------------------------------
@pytest.mark.parametrize("metadata", [False, True])
def test_table_reads_a_simulation_record(tmp_path: Path, move: SimResult, metadata: bool) -> None:
    """Table.from_csv of a to_csv file takes t_s and alpha_rad, beta_rad, gamma_rad (the motion), ignoring the rest."""
    table = Table.from_csv(move.to_csv(tmp_path / "run.csv", metadata=metadata), interpolation="linear")
    np.testing.assert_array_equal(table.t, move.t, strict=True)
    np.testing.assert_array_equal(table.q, move.q, strict=True)
    mid = 0.5 * (move.t[10] + move.t[11])
    np.testing.assert_allclose(table.sample(mid).q, 0.5 * (move.q[10] + move.q[11]), rtol=0, atol=1e-15)


def test_table_column_names_mix_and_ignore_others(tmp_path: Path) -> None:
    """Mixed names (T_S, Alpha_Rad, beta, gamma_deg) in any order, with text in ignored columns, read correctly."""
    path = tmp_path / "mixed.csv"
    path.write_text("note,gamma_deg,T_S,Alpha_Rad,beta\nstart,90,0,0.1,0.2\nend,-45,2,0.3,-0.1\n")
    table = Table.from_csv(path)
    np.testing.assert_array_equal(table.t, [0.0, 2.0])
    np.testing.assert_allclose(table.q, [[0.1, 0.2, math.pi / 2], [0.3, -0.1, -math.pi / 4]], rtol=1e-15, atol=0)


@pytest.mark.parametrize(
    "header",
    ["t,t_s,alpha,beta,gamma", "t,alpha,alpha_rad,beta,gamma", "t_s,alpha_rad,beta_rad", "t,alpha,beta,gamma,gamma"],
)
def test_table_refuses_ambiguous_or_missing_columns(tmp_path: Path, header: str) -> None:
    """Two time or angle columns for one quantity, or a missing one, raise UsageError naming the header."""
    n = len(header.split(","))
    path = tmp_path / "bad.csv"
    path.write_text(f"{header}\n{','.join(['0'] * n)}\n{','.join(['1'] * n)}\n")
    with pytest.raises(UsageError) as info:
        Table.from_csv(path)
    assert "header" in info.value.field


# --- progress bar and repr ---------------------------------------------------------------------------------------
def test_progress_bar_ends_at_100_percent(wrist: wristdyn.Wrist, capsys: pytest.CaptureFixture[str]) -> None:
    """progress=True draws a bar on stderr that ends at 100 % (it stopped at 98 %), then a newline."""
    simulate(wrist, Hold(np.zeros(3)), 0.01, progress=True, engine="python")
    err = capsys.readouterr().err
    frames = [f for f in err.split("\r") if f]
    assert frames[-1] == "simulating [" + "#" * 25 + "] 100%\n"
    percents = [int(f.rstrip("\n%").split("]")[1]) for f in frames]
    assert percents == sorted(percents) and percents[0] <= 10


def test_repr_is_compact(move: SimResult, overdriven: SimResult) -> None:
    """The repr names duration, samples, engine, payload and the warning count in < 300 characters, no arrays."""
    text = repr(move)
    assert len(text) < 300
    assert text == f"SimResult(duration=0.3 s, samples={len(move.t)}, engine=compiled, payload=10 kg, warnings=0)"
    other = repr(overdriven)
    assert len(other) < 300 and "array" not in other
    assert other.endswith(f"warnings={len(overdriven.warnings)})")
    assert f"engine={overdriven.info['engine']}," in other

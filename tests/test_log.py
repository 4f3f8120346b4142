"""Tests of wristdyn.identification.log and .read: the Log container, reading logs, resampling, derivatives."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

import wristdyn
from wristdyn.errors import InputShapeError, NonFiniteError, ParameterError, UnknownNameError, UsageError
from wristdyn.identification import Log, derivatives, read_log, resample
from wristdyn.sim.result import SimResult
from wristdyn.sim.simulation import simulate
from wristdyn.state import PRESSURE_NAMES
from wristdyn.trajectory import MinimumJerk


def _arrays(n: int = 5) -> dict:
    rng = np.random.default_rng(3)
    return {
        "t": np.linspace(0.0, 0.04, n),
        "q": rng.normal(size=(n, 3)),
        "pressures": {"pitch_a": 1e6 + rng.random(n)},
        "command": rng.uniform(-1, 1, size=(n, 3)),
    }


def test_log_refuses_bad_arrays() -> None:
    """Shapes, finiteness, time order and pressure names are checked, naming the field."""
    a = _arrays()
    with pytest.raises(InputShapeError, match="q"):
        Log(**{**a, "q": a["q"][:, :2]})
    bad = a["q"].copy()
    bad[2, 1] = np.nan
    with pytest.raises(NonFiniteError, match="q"):
        Log(**{**a, "q": bad})
    with pytest.raises(UsageError, match="increasing"):
        Log(**{**a, "t": a["t"][::-1]})
    with pytest.raises(UnknownNameError, match="pitch_c"):
        Log(**{**a, "pressures": {"pitch_c": a["pressures"]["pitch_a"]}})


def test_log_keeps_values() -> None:
    """A valid log stores float copies with the given values and reports its length and duration."""
    a = _arrays()
    log = Log(**a)
    assert len(log) == 5
    assert log.duration == pytest.approx(0.04, abs=1e-15)
    np.testing.assert_array_equal(log.q, a["q"])
    assert log.qd is None


# --- reading, resampling, derivatives (wristdyn.identification.read) ---------------------------------


@pytest.fixture(scope="module")
def run(wrist: wristdyn.Wrist) -> SimResult:
    """A 0.3 s three-axis move with 2 kg (compiled engine)."""
    ref = MinimumJerk(np.zeros(3), np.radians([10.0, -8.0, 30.0]), t0=0.05, duration=0.2)
    return simulate(wrist, ref, 0.3, payload=2.0)


def _assert_log_equals_result(log: Log, result: SimResult) -> None:
    np.testing.assert_array_equal(log.t, result.t, strict=True)
    np.testing.assert_array_equal(log.q, result.q, strict=True)
    np.testing.assert_array_equal(log.qd, result.qd, strict=True)
    np.testing.assert_array_equal(log.command, result.command, strict=True)
    np.testing.assert_array_equal(log.s, result.s, strict=True)
    np.testing.assert_array_equal(log.spool, result.spool, strict=True)
    assert list(log.pressures) == list(result.pressures)
    for key, value in result.pressures.items():
        np.testing.assert_array_equal(log.pressures[key], value, strict=True)
    assert list(log.flows) == list(result.flows)
    for key, value in result.flows.items():
        np.testing.assert_array_equal(log.flows[key], value, strict=True)


@pytest.mark.parametrize("metadata", [False, True])
def test_read_log_of_to_csv_is_exact(tmp_path: Path, run: SimResult, metadata: bool) -> None:
    """read_log(SimResult.to_csv(...)) holds the record's arrays bit for bit, with or without metadata lines."""
    log = read_log(run.to_csv(tmp_path / "run.csv", metadata=metadata))
    _assert_log_equals_result(log, run)
    assert log.source.endswith("run.csv")


def _daq_table(run: SimResult) -> dict[str, np.ndarray]:
    """The run as a DAQ would export it: ms, deg, bar, its own column names, an extra column."""
    table = {"time_ms": run.t * 1e3, "status": np.ones(len(run.t))}
    for j, name in enumerate(("pitch", "swing", "roll")):
        table[f"{name}_deg"] = np.degrees(run.q[:, j])
        table[f"u_{name}"] = run.command[:, j]
    for key, value in run.pressures.items():
        table[f"P_{key}_bar"] = value / 1e5
    return table


def _daq_columns() -> dict[str, object]:
    columns: dict[str, object] = {"t": "time_ms", "alpha": "pitch_deg", "beta": "swing_deg", "gamma": "roll_deg"}
    for name in ("pitch", "swing", "roll"):
        columns[f"command_{name}"] = f"u_{name}"
    for key in PRESSURE_NAMES:
        columns[f"p_{key}"] = f"P_{key}_bar"
    return columns


@pytest.mark.parametrize("kind", ["csv", "parquet"])
def test_read_log_maps_daq_columns_and_units(tmp_path: Path, run: SimResult, kind: str) -> None:
    """A DAQ export with its own names in ms, deg and bar reads back as the SI record (to 1e-12 relative)."""
    table = _daq_table(run)
    if kind == "csv":
        path = tmp_path / "daq.csv"
        with path.open("w", newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow(list(table))
            writer.writerows(np.column_stack(list(table.values())).tolist())
    else:
        import pyarrow as pa
        import pyarrow.parquet as pq

        path = tmp_path / "daq.parquet"
        pq.write_table(pa.table(table), path)
    log = read_log(path, columns=_daq_columns())
    np.testing.assert_allclose(log.t, run.t, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(log.q, run.q, rtol=1e-12, atol=1e-15)
    np.testing.assert_array_equal(log.command, run.command)
    for key, value in run.pressures.items():
        np.testing.assert_allclose(log.pressures[key], value, rtol=1e-12)
    assert log.qd is None and log.s is None and log.spool is None


def test_read_log_explicit_units_and_errors(tmp_path: Path, run: SimResult) -> None:
    """(column, unit) pairs override the name; wrong kinds, unknown names and missing columns are refused."""
    table = _daq_table(run)
    table["clock"] = table.pop("time_ms")
    path = tmp_path / "daq.csv"
    with path.open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(list(table))
        writer.writerows(np.column_stack(list(table.values())).tolist())
    columns = {**_daq_columns(), "t": ("clock", "ms")}
    np.testing.assert_allclose(read_log(path, columns=columns).t, run.t, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(read_log(path, columns={**columns, "t": ("clock", 1e-3)}).t, run.t, rtol=1e-12)
    with pytest.raises(UsageError, match="pressure"):
        read_log(path, columns={**columns, "p_pitch_a": "pitch_deg"})
    with pytest.raises(UnknownNameError, match="p_pitch_c"):
        read_log(path, columns={**columns, "p_pitch_c": "P_pitch_a_bar"})
    with pytest.raises(UnknownNameError, match="furlong"):
        read_log(path, columns={**columns, "t": ("clock", "furlong")})
    with pytest.raises(UsageError, match="time_ms"):
        read_log(path, columns={**columns, "t": "time_ms"})


def test_resample_is_linear_interpolation() -> None:
    """Resampling puts every channel on the uniform grid by linear interpolation (exact on a linear signal)."""
    t = np.sort(np.random.default_rng(5).uniform(0.0, 1.0, 200))
    t[0], t[-1] = 0.0, 1.0
    q = np.column_stack([2.0 * t, -t + 0.5, 3.0 * t])
    log = Log(t=t, q=q, pressures={"supply": 1e7 + 1e5 * t}, command=np.zeros((200, 3)))
    out = resample(log, 100.0)
    assert len(out) == 101
    np.testing.assert_allclose(out.t, np.arange(101) / 100.0, atol=1e-15)
    np.testing.assert_allclose(out.q[:, 0], 2.0 * out.t, atol=1e-12)
    np.testing.assert_allclose(out.pressures["supply"], 1e7 + 1e5 * out.t, rtol=1e-14)
    assert "100 Hz" in out.notes[-1]


def test_derivatives_of_a_noisy_quantised_sine() -> None:
    """q, q̇, q̈ of a 1 Hz sine (14-bit steps, 5e-5 rad noise, 1 kHz) within 1e-4 rad, 0.3 % and 1.5 % of their peaks.

    Zero-phase 10 Hz, 4th-order Butterworth, the 0.2 s trimmed at each end; measured 4.4e-5 rad, 0.07 % and 0.4 %
    (the tolerances, about 3x those, are the documented accuracy of derivatives() at 10 Hz on such a signal).
    """
    rng = np.random.default_rng(11)
    t = np.arange(0.0, 4.0, 1e-3)
    w = 2.0 * np.pi
    amplitude = 0.3
    q_true = np.column_stack([amplitude * np.sin(w * t), amplitude * np.cos(w * t), 2.0 * amplitude * np.sin(w * t)])
    step = 2.0 * np.pi / 2**14
    q = np.round(q_true / step) * step + rng.normal(0.0, 5e-5, q_true.shape)
    log = Log(t=t, q=q, pressures={"pitch_a": 1e6 + 1e4 * np.sin(w * t)}, command=np.zeros_like(q))
    out = derivatives(log, 10.0)
    keep = (t >= 0.2 - 1e-9) & (t <= t[-1] - 0.2 + 1e-9)
    np.testing.assert_array_equal(out.t, t[keep])
    scale = np.array([1.0, 1.0, 2.0])
    qd_true = amplitude * w * np.column_stack([np.cos(w * t), -np.sin(w * t), 2.0 * np.cos(w * t)])[keep]
    qdd_true = -(w**2) * q_true[keep]
    assert np.max(np.abs(out.q - q_true[keep])) < 1e-4
    assert out.qd is not None and out.qdd is not None
    assert np.max(np.abs(out.qd - qd_true) / (amplitude * w * scale)) < 0.003
    assert np.max(np.abs(out.qdd - qdd_true) / (amplitude * w**2 * scale)) < 0.015
    np.testing.assert_allclose(out.pressures["pitch_a"], 1e6 + 1e4 * np.sin(w * t[keep]), atol=30.0)
    assert "Butterworth" in out.notes[-1] and "10 Hz" in out.notes[-1]


def test_derivatives_refuse_bad_input() -> None:
    """A non-uniform log, a cutoff at Nyquist and a bad order are refused, naming the argument."""
    a = _arrays(50)
    log = Log(**{**a, "t": np.linspace(0.0, 0.049, 50)})
    with pytest.raises(ParameterError, match="cutoff_hz"):
        derivatives(log, 600.0)
    with pytest.raises(ParameterError, match="order"):
        derivatives(log, 10.0, order=0)
    t = np.linspace(0.0, 0.049, 50)
    t[10] += 3e-4
    with pytest.raises(UsageError, match="resample"):
        derivatives(Log(**{**a, "t": t}), 10.0)

"""The benchmark scripts run in --quick mode and print their tables (no timing assertions)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parent.parent / "benchmarks"


@pytest.fixture(autouse=True)
def _bench_path(monkeypatch, tmp_path):
    monkeypatch.syspath_prepend(str(BENCH))
    import _timing

    monkeypatch.setattr(_timing, "RESULTS_DIR", tmp_path)


@pytest.mark.parametrize(
    "script", ["bench_dynamics", "bench_peers", "bench_batch", "bench_simulation", "bench_sweep", "bench_design"]
)
def test_benchmark_runs_quick_and_writes_its_table(script, tmp_path, capsys):
    """Each benchmark runs with --quick, prints a Markdown table with ratios, and writes JSON + Markdown."""
    module = __import__(script)
    rows = module.main(["--quick"])
    assert rows, script
    out = capsys.readouterr().out
    assert "| quantity |" in out
    written = sorted(p.suffix for p in tmp_path.iterdir())
    assert written == [".json", ".md"]
    payload = json.loads(next(tmp_path.glob("*.json")).read_text())
    assert payload["rows"] and all("seconds" in r for r in payload["rows"])
    if script == "bench_dynamics":
        assert all(r.baseline_seconds > 0 for r in rows if r.baseline_name)
    sys.modules.pop(script, None)


def test_table_prints_not_installed_for_a_missing_peer():
    """A row marked missing prints its text ("not installed") instead of a time, and no ratio."""
    import _timing

    text = _timing.table(
        "t", [_timing.Row("MuJoCo", 0.0, "pin.crba", 2e-6, missing="not installed"), _timing.Row("pin", 3e-6)]
    )
    row = next(line for line in text.splitlines() if line.startswith("| MuJoCo"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[1] == "not installed" and cells[4] == ""
    assert "0.000 us" not in text and "3.000 us" in text

"""Shared timing helpers for the benchmark scripts (median of repeats, tables, JSON/Markdown)."""

from __future__ import annotations

import json
import platform
import resource
import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

RESULTS_DIR = Path(__file__).resolve().parent / "results"


@dataclass(frozen=True)
class Row:
    """One benchmark row: a measured cost and, where there is one, its baseline in the same run.

    ``missing`` (e.g. "not installed") marks a row that was not measured: the table prints it
    instead of a time, and ``seconds`` is 0.
    """

    name: str
    seconds: float
    baseline_name: str = ""
    baseline_seconds: float = 0.0
    note: str = ""
    missing: str = ""

    @property
    def ratio(self) -> float:
        """Cost relative to the baseline (NaN without one)."""
        return self.seconds / self.baseline_seconds if self.baseline_seconds > 0 else float("nan")


def peak_rss_mb() -> float:
    """Peak resident set size of this process so far [MB] (Linux reports kB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def per_call(fn: Callable[[], object], *, number: int, repeat: int) -> float:
    """Median over ``repeat`` runs of the mean time of one call over ``number`` calls [s]."""
    fn()  # warm-up (imports, JIT, caches)
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        times.append((time.perf_counter() - t0) / number)
    return statistics.median(times)


def once(fn: Callable[[], object], *, repeat: int) -> float:
    """Median wall time of ``repeat`` whole runs of fn [s]."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def _fmt_time(seconds: float) -> str:
    if seconds >= 1.0:
        return f"{seconds:.3f} s"
    if seconds >= 1e-3:
        return f"{seconds * 1e3:.3f} ms"
    return f"{seconds * 1e6:.3f} us"


def table(title: str, rows: Sequence[Row]) -> str:
    """A Markdown table of rows (name, time, baseline, ratio, note)."""
    lines = [
        f"### {title}",
        "",
        "| quantity | time | baseline | baseline time | ratio | note |",
        "|---|---:|---|---:|---:|---|",
    ]
    for r in rows:
        ratio = f"{r.ratio:.2f}" if r.baseline_seconds > 0 and not r.missing else ""
        base_t = _fmt_time(r.baseline_seconds) if r.baseline_seconds > 0 else ""
        time_text = r.missing or _fmt_time(r.seconds)
        lines.append(f"| {r.name} | {time_text} | {r.baseline_name} | {base_t} | {ratio} | {r.note} |")
    return "\n".join(lines)


def write_results(stem: str, title: str, rows: Sequence[Row], extra: dict[str, object] | None = None) -> Path:
    """Print the table and write it as JSON and Markdown under benchmarks/results/."""
    text = table(title, rows)
    print(text)
    print()
    RESULTS_DIR.mkdir(parents=True, exist_ok=True)
    meta = {"python": platform.python_version(), "machine": platform.machine(), "processor": platform.processor()}
    payload = {"title": title, "meta": meta, "rows": [asdict(r) | {"ratio": r.ratio} for r in rows], **(extra or {})}
    (RESULTS_DIR / f"{stem}.json").write_text(json.dumps(payload, indent=2, default=str))
    (RESULTS_DIR / f"{stem}.md").write_text(text + "\n")
    return RESULTS_DIR / f"{stem}.md"

"""Batched closed-loop simulation (a parameter sweep) against the same runs one by one, and memory.

N wrists that differ in payload (0 to 12 kg at P) track the three-axis sine (α 10 ± 15°,
β −5 ± 10°, γ ± 60° at 0.5, 0.7, 0.4 Hz) with the default circuit, sensors and
PIDController with feedforward at 1 kHz. Timed in the same run:

* ``run_batch``: one compiled kernel, rows shared among the machine's threads
  (set-up included: packing, reference sampling, equilibria);
* the same batch on one thread;
* sequential: N calls of ``wristdyn.simulate(wrist, maneuver, duration, payload=m)``,
  which is what a user writes without ``run_batch`` (each call pays its Python
  set-up: payload model, plant, static equilibrium, packing).

Memory is measured in child processes (peak resident set size, every state recorded
at 1 kHz): the interpreter with wristdyn and its compiled kernels loaded, a 10 s
``simulate``, and the N-run batch with ``keep_records=True``.

Usage: python benchmarks/bench_sweep.py [--quick]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _timing import Row, peak_rss_mb, write_results

import wristdyn

MAX_PAYLOAD = 12.0  # [kg]


def maneuver() -> Any:
    """The three-axis tracking maneuver shared by every run."""
    from wristdyn.trajectory import Sine

    return Sine(
        center=np.radians([10.0, -5.0, 0.0]),
        amplitude=np.radians([15.0, 10.0, 60.0]),
        frequency=np.array([0.5, 0.7, 0.4]),
    )


def _child(kind: str, duration: float, n: int) -> dict[str, float]:
    """Run one memory case in this (fresh) process and report its sizes [MB]."""
    from wristdyn.sim import batch, entries

    entries.warmup()
    wrist = wristdyn.load()
    loaded_mb = peak_rss_mb()
    if kind == "baseline":
        return {"peak_rss_mb": loaded_mb, "loaded_rss_mb": loaded_mb, "result_mb": 0.0}
    if kind == "simulate":
        result = wristdyn.simulate(wrist, maneuver(), duration, payload=10.0)
        result_mb = result.nbytes / 1e6
        records = len(result.t)
    else:
        batch = batch.run_batch(
            wrist, maneuver(), duration, payload=np.linspace(0.0, MAX_PAYLOAD, n), keep_records=True
        )
        kept = (batch.t, batch.q, batch.states, batch.commands, batch.channels, batch.x0)
        result_mb = sum(a.nbytes for a in kept if a is not None) / 1e6
        records = len(batch.t) * n
    return {
        "peak_rss_mb": peak_rss_mb(),
        "loaded_rss_mb": loaded_mb,
        "result_mb": result_mb,
        "records": float(records),
    }


def _measure_in_child(kind: str, duration: float, n: int) -> dict[str, float]:
    cmd = [sys.executable, str(Path(__file__).resolve()), "--child", kind, str(duration), str(n)]
    done = subprocess.run(cmd, capture_output=True, text=True, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> list[Row]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="N = 20 short runs (CI)")
    parser.add_argument("--child", nargs=3, metavar=("KIND", "DURATION", "N"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        kind, duration, n = args.child
        print(json.dumps(_child(kind, float(duration), int(n))))
        return []
    from wristdyn.sim import batch, entries

    n, duration, long_duration = (20, 0.05, 0.2) if args.quick else (1000, 0.2, 10.0)
    entries.warmup()
    wrist = wristdyn.load()
    traj = maneuver()
    payloads = np.linspace(0.0, MAX_PAYLOAD, n)
    timings: dict[str, float] = {}
    batches = {}
    for label, parallel in (("threads", True), ("one thread", False)):
        batch.run_batch(wrist, traj, duration, payload=payloads[:2], parallel=parallel)  # warm
        t0 = time.perf_counter()
        batches[label] = batch.run_batch(wrist, traj, duration, payload=payloads, parallel=parallel)
        timings[label] = time.perf_counter() - t0
    wristdyn.simulate(wrist, traj, duration, payload=1.0)  # warm
    finals = np.empty((n, 3))
    t0 = time.perf_counter()
    for r, m in enumerate(payloads):
        finals[r] = wristdyn.simulate(wrist, traj, duration, payload=float(m)).q[-1]
    timings["sequential"] = time.perf_counter() - t0
    batch = batches["threads"]
    if not batch.ok.all():
        raise RuntimeError(f"batch rows failed: {[m for m in batch.messages() if m]}")
    agreement = float(np.abs(batch.final_q - finals).max())
    seq = timings["sequential"]
    runs = f"{n} runs of {duration:g} s"
    rows = [
        Row(
            f"run_batch, {runs}, threads",
            timings["threads"],
            f"{n} sequential simulate()",
            seq,
            f"throughput {seq / timings['threads']:.1f}x sequential; set-up {batch.setup_time * 1e3:.0f} ms; "
            f"max |q_end - q_end(simulate)| {agreement:.1e} rad",
        ),
        Row(
            f"run_batch, {runs}, one thread",
            timings["one thread"],
            f"{n} sequential simulate()",
            seq,
            f"throughput {seq / timings['one thread']:.1f}x sequential; "
            f"threads give {timings['one thread'] / timings['threads']:.2f}x",
        ),
        Row(
            f"sequential simulate(), per run ({duration:g} s)",
            seq / n,
            "real time",
            duration,
            f"{duration * n / seq:.1f}x real time per run incl. set-up",
        ),
    ]
    memory: dict[str, float] = {}
    base = _measure_in_child("baseline", 0.0, 0)
    single = _measure_in_child("simulate", long_duration, 1)
    many = _measure_in_child("batch", duration, n)
    memory["interpreter + wristdyn + kernels loaded: peak RSS [MB]"] = base["peak_rss_mb"]
    memory[f"simulate {long_duration:g} s: peak RSS [MB]"] = single["peak_rss_mb"]
    memory[f"simulate {long_duration:g} s: result [MB]"] = single["result_mb"]
    memory["simulate: result growth [MB per simulated second at 1 kHz]"] = single["result_mb"] / long_duration
    memory[f"batch {n} x {duration:g} s with records: peak RSS [MB]"] = many["peak_rss_mb"]
    memory[f"batch {n} x {duration:g} s with records: result [MB]"] = many["result_mb"]
    memory["batch: result growth [MB per run per simulated second at 1 kHz]"] = many["result_mb"] / (n * duration)
    write_results(
        "sweep",
        f"Batched simulation of {n} wrists vs {n} sequential simulate() calls (same run)",
        rows,
        {"memory": memory, "n": n, "duration": duration},
    )
    for k, v in memory.items():
        print(f"{k}: {v:.2f}")
    return rows


if __name__ == "__main__":
    main()

"""A 1,000-point ``wristdyn.sweep`` on a Dask LocalCluster against the same sweep run sequentially.

Each point is one 0.2 s closed-loop ``simulate`` of the default wrist (a minimum-jerk move on all three
axes, default PID with feedforward at 1 kHz) at one payload × compensator pressure of the grid, its record
written to a Zarr store. Timed in the same run, every sweep from a cold start of its scheduler:

* ``simulate`` loop: the points as plain ``simulate`` calls in this process (no sweep machinery, no store);
* ``sequential``: ``wristdyn.sweep(..., scheduler="sequential")``: the same in this process, plus the grid,
  the store and the progress bookkeeping;
* ``processes``: the default scheduler, a LocalCluster of one single-threaded worker process per core
  (cluster start-up and the workers' first imports included, then the cluster's steady rate alone);
* ``threads``: a LocalCluster of one worker process with one thread per core.

The table's ratio is each time over its baseline's (< 1: faster than the baseline); the last lines print
sequential time over cluster time (> 1: the cluster is faster) and the machine's load average, since other
processes on the machine take cores from the workers.

Usage: python benchmarks/bench_dask_sweep.py [--points N] [--quick]
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _timing import Row, write_results

import wristdyn
from wristdyn.study.sweep import client_for, local_workers

DURATION = 0.2  # [s] simulated per point


def maneuver() -> Any:
    """The move every point tracks."""
    from wristdyn.trajectory import MinimumJerk

    return MinimumJerk(np.zeros(3), np.radians([10.0, -8.0, 30.0]), t0=0.02, duration=0.15)


def grid(points: int) -> dict[str, list[float]]:
    """``points`` points: payloads [kg] × compensator pressures [Pa] (10 of them when points divides by 10)."""
    pressures = 10 if points % 10 == 0 and points >= 20 else 1
    return {
        "payload": np.linspace(0.0, 12.0, points // pressures).tolist(),
        "hydraulics.supply.compensator_pressure": np.linspace(14e6, 18.5e6, pressures).tolist(),
    }


def _timed_sweep(points: int, scheduler: Any, folder: Path, name: str) -> tuple[float, Any]:
    start = time.perf_counter()
    result = wristdyn.sweep(
        grid(points),
        reference=maneuver(),
        duration=DURATION,
        scheduler=scheduler,
        store=folder / f"{name}.zarr",
        progress=False,
    )
    seconds = time.perf_counter() - start
    bad = int(result.attrs["points_failed"])
    assert bad == 0, f"{name}: {bad} points failed"
    return seconds, result


def _simulate_loop(points: int) -> float:
    wrist = wristdyn.load()
    g = grid(points)
    hyd0 = wristdyn.default_hydraulics()
    start = time.perf_counter()
    for m in g["payload"]:
        for p in g["hydraulics.supply.compensator_pressure"]:
            hyd = dataclasses.replace(hyd0, supply=dataclasses.replace(hyd0.supply, compensator_pressure=p))
            wristdyn.simulate(wrist, maneuver(), DURATION, payload=m, hydraulics=hyd)
    return time.perf_counter() - start


def _steady_cluster(points: int, folder: Path, processes: bool) -> tuple[float, float, Any]:
    """(start-up [s], sweep on the warm cluster [s], result): the cluster started and warmed first."""
    start = time.perf_counter()
    with client_for("processes" if processes else "threads") as client:
        warm = {"payload": list(np.linspace(0.0, 1.0, 2 * local_workers()))}
        wristdyn.sweep(warm, reference=maneuver(), duration=DURATION, scheduler=client, progress=False)
        startup = time.perf_counter() - start
        seconds, result = _timed_sweep(points, client, folder, f"warm-{processes}")
    return startup, seconds, result


def main(argv: list[str] | None = None) -> list[Row]:
    """Run the benchmark, print and write its table; the rows."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=1000, help="number of grid points (default: %(default)s)")
    parser.add_argument("--quick", action="store_true", help="40 points (CI)")
    args = parser.parse_args(argv)
    points = 40 if args.quick else args.points
    wristdyn.simulate(wristdyn.load(), maneuver(), DURATION)  # compile / load the engine once
    load_before = os.getloadavg()[0]
    folder = Path(tempfile.mkdtemp(prefix="bench-dask-sweep-"))
    try:
        loop = _simulate_loop(points)
        sequential, reference = _timed_sweep(points, "sequential", folder, "sequential")
        processes, by_processes = _timed_sweep(points, "processes", folder, "processes")
        threads, by_threads = _timed_sweep(points, "threads", folder, "threads")
        p_start, p_warm, _ = _steady_cluster(points, folder, processes=True)
        t_start, t_warm, _ = _steady_cluster(points, folder, processes=False)
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    for other in (by_processes, by_threads):
        assert bool((other.max_error == reference.max_error).all()), "a cluster sweep differs from the sequential one"
    n = local_workers()
    per = f"{points} points x {DURATION:g} s"
    rows = [
        Row(f"simulate() loop, {per}", loop, note="plain calls, no store"),
        Row(f"sweep sequential, {per}", sequential, "simulate() loop", loop, note="Zarr store"),
        Row(f"sweep processes ({n} x 1 thread), {per}", processes, "sweep sequential", sequential, "cold cluster"),
        Row(f"sweep threads (1 x {n} threads), {per}", threads, "sweep sequential", sequential, "cold cluster"),
        Row(f"processes: warm cluster, {per}", p_warm, "sweep sequential", sequential, f"start-up {p_start:.1f} s"),
        Row(f"threads: warm cluster, {per}", t_warm, "sweep sequential", sequential, f"start-up {t_start:.1f} s"),
    ]
    write_results(
        "dask_sweep",
        f"wristdyn.sweep of {points} points on a LocalCluster vs sequential (same run, {n} cores)",
        rows,
        {
            "points": points,
            "duration": DURATION,
            "cores": n,
            "per_point_sequential": sequential / points,
            "load_average": [load_before, os.getloadavg()[0]],
        },
    )
    print(f"load average (1 min) before / after: {load_before:.1f} / {os.getloadavg()[0]:.1f} on {n} cores")
    print(f"sequential / cluster time: processes {sequential / processes:.2f} (warm {sequential / p_warm:.2f}), ")
    print(f"threads {sequential / threads:.2f} (warm {sequential / t_warm:.2f})")
    return rows


if __name__ == "__main__":
    main()

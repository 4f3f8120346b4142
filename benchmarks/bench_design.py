"""The cost of a new wrist design: design check + URDF, model, kernels and first simulate.

A sweep over geometry builds one wrist per point. Measured in fresh child processes (no
in-process memo helps), for a design never seen before (l0 drawn at random, so no
cached URDF, generated kernel source or numba machine code matches it):

* ``check + URDF``: :func:`wristdyn.design.checks.design_urdf_path` (linkage, stroke
  and collision checks, URDF text, write into the cache);
* ``load``: ``wristdyn.load(design=...)``: the check (remembered per design in the
  process), the URDF found in the cache, Pinocchio model, geometry, linkages, cylinder bodies;
* ``first simulate``: the kernels for that model, then the run (a 0.2 s step on pitch,
  compiled engine). The kernels read the model's numbers at run time, so a design of the
  default's structure reuses the default wrist's compiled kernels: no numba compile, only
  the model's numbers (and a trace, remembered per structure);
* ``second simulate``: the same run again (warm);
* then a second process with the same design, where the generated source and the numba
  cache on disk are found (the cost a sweep pays when a point is re-run or resumed);
* a geometry sweep's cost per point: :data:`GEOMETRY_POINTS` more never-seen designs
  (tool length and end cover) loaded and simulated one after the other.

Baseline for every row: the default wrist's warm simulate of the same maneuver in the same
process.

Usage: python benchmarks/bench_design.py [--quick]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _timing import Row, write_results

DURATION = 0.2  # [s]
GEOMETRY_POINTS = 10
"""Never-seen designs loaded and simulated one after the other (the per-point cost of a geometry sweep)."""


def _child(l0: float, duration: float) -> dict[str, float]:
    """Time the stages of one new design in this (fresh) process [s]."""
    from dataclasses import replace

    import wristdyn
    from wristdyn.design.checks import design_urdf_path
    from wristdyn.trajectory import Step

    step = Step(np.zeros(3), np.radians([5.0, 0.0, 0.0]), 0.02)
    default = wristdyn.load()
    wristdyn.simulate(default, step, duration)  # warm the default wrist's kernels
    t0 = time.perf_counter()
    wristdyn.simulate(default, step, duration)
    warm_default = time.perf_counter() - t0
    design = replace(wristdyn.default_design(), l0=l0)
    t0 = time.perf_counter()
    design_urdf_path(design)
    t1 = time.perf_counter()
    wrist = wristdyn.load(design=design)
    t2 = time.perf_counter()
    wristdyn.simulate(wrist, step, duration)
    t3 = time.perf_counter()
    wristdyn.simulate(wrist, step, duration)
    t4 = time.perf_counter()
    # What a geometry sweep pays per point: load and simulate designs never seen, one after the other.
    rng = np.random.default_rng()
    lengths = l0 + rng.uniform(0.001, 0.05, GEOMETRY_POINTS)
    parts = replace(design.parts, cover_radius=0.99 * design.parts.cover_radius)
    t5 = time.perf_counter()
    for length in lengths:
        wristdyn.simulate(wristdyn.load(design=replace(design, l0=float(length), parts=parts)), step, duration)
    t6 = time.perf_counter()
    return {
        "warm_default": warm_default,
        "check_urdf": t1 - t0,
        "load": t2 - t1,
        "first_simulate": t3 - t2,
        "second_simulate": t4 - t3,
        "per_design": (t6 - t5) / GEOMETRY_POINTS,
    }


def _in_child(l0: float, duration: float) -> dict[str, float]:
    cmd = [sys.executable, str(Path(__file__).resolve()), "--child", repr(l0), repr(duration)]
    done = subprocess.run(cmd, capture_output=True, text=True, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> list[Row]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a 0.05 s maneuver and a fixed design (CI)")
    parser.add_argument("--child", nargs=2, metavar=("L0", "DURATION"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        print(json.dumps(_child(float(args.child[0]), float(args.child[1]))))
        return []
    duration = 0.05 if args.quick else DURATION
    # A design no cache has seen; --quick (CI) takes a fixed one, so that repeated runs find it cached.
    l0 = 0.3137 if args.quick else float(0.30 + np.random.default_rng().uniform(0.01, 0.15))
    new = _in_child(l0, duration)
    again = _in_child(l0, duration)
    base, label = new["warm_default"], f"default wrist, warm simulate {duration:g} s"
    rows = [
        Row("new design: check + URDF", new["check_urdf"], label, base),
        Row("new design: load(design=) (model, linkages; check remembered)", new["load"], label, base),
        Row(
            "new design: first simulate (its numbers into the shared kernels + run)", new["first_simulate"], label, base
        ),
        Row("new design: second simulate (warm)", new["second_simulate"], label, base),
        Row(
            "same design, 2nd process: first simulate",
            again["first_simulate"],
            label,
            again["warm_default"],
            "generated source and numba cache found on disk",
        ),
    ]
    rows.append(
        Row(
            f"geometry sweep: load + simulate per new design ({GEOMETRY_POINTS} in a row)",
            new["per_design"],
            label,
            base,
            "tool length and end cover changed",
        )
    )
    total = new["check_urdf"] + new["load"] + new["first_simulate"]
    rows.append(Row("new design: total to first result", total, label, base, f"l0 = {l0:.4f} m"))
    write_results("design", f"Cost of a new wrist design (URDF + model + kernels + first {duration:g} s run)", rows)
    return rows


if __name__ == "__main__":
    main()

"""Batch evaluation of 10^4 poses: Pinocchio's abaInParallel / rneaInParallel (ModelPool) vs a Python loop.

Usage: python benchmarks/bench_batch.py [--quick]
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _timing import Row, once, write_results

import wristdyn


def main(argv: list[str] | None = None) -> list[Row]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="10^3 poses, fewer repeats (CI)")
    args = parser.parse_args(argv)
    n, repeat = (1000, 3) if args.quick else (10000, 5)
    threads = os.cpu_count() or 1
    wrist = wristdyn.load()
    model = wrist.model
    rng = np.random.default_rng(2)
    g = wrist.geometry
    angles = np.column_stack(
        [
            rng.uniform(g.alpha_min, g.alpha_max, n),
            rng.uniform(g.beta_min, g.beta_max, n),
            rng.uniform(-np.pi, np.pi, n),
        ]
    )
    q = np.asfortranarray(np.vstack([angles[:, 0], angles[:, 1], np.cos(angles[:, 2]), np.sin(angles[:, 2])]))
    v = np.asfortranarray(rng.uniform(-1, 1, (3, n)))
    a = np.asfortranarray(rng.uniform(-1, 1, (3, n)))
    tau = np.asfortranarray(rng.uniform(-5, 5, (3, n)))
    pool = pin.ModelPool(model, threads)
    out = np.zeros((3, n), order="F")
    data = model.createData()

    def loop_rnea() -> None:
        for k in range(n):
            out[:, k] = pin.rnea(model, data, q[:, k], v[:, k], a[:, k])

    def loop_aba() -> None:
        for k in range(n):
            out[:, k] = pin.aba(model, data, q[:, k], v[:, k], tau[:, k])

    def loop_wrapper() -> None:
        for k in range(n):
            out[:, k] = wrist.inverse_dynamics(angles[k], v[:, k].copy(), a[:, k].copy())

    def par_rnea(t: int) -> None:
        pin.rneaInParallel(t, pool, q, v, a, out)

    def par_aba(t: int) -> None:
        pin.abaInParallel(t, pool, q, v, tau, out)

    ref = np.zeros((3, n), order="F")
    pin.rneaInParallel(threads, pool, q, v, a, ref)
    loop_rnea()
    assert np.allclose(out, ref, atol=1e-12), "rneaInParallel disagrees with the loop"
    base_r = once(loop_rnea, repeat=repeat)
    base_a = once(loop_aba, repeat=repeat)
    rows = [
        Row(f"Python loop of pin.rnea, {n} poses", base_r),
        Row(
            f"Python loop of wrist.inverse_dynamics, {n} poses",
            once(loop_wrapper, repeat=repeat),
            "loop of pin.rnea",
            base_r,
        ),
        Row("rneaInParallel, 1 thread", once(lambda: par_rnea(1), repeat=repeat), "loop of pin.rnea", base_r),
        Row(
            f"rneaInParallel, {threads} threads",
            once(lambda: par_rnea(threads), repeat=repeat),
            "loop of pin.rnea",
            base_r,
        ),
        Row(f"Python loop of pin.aba, {n} poses", base_a),
        Row("abaInParallel, 1 thread", once(lambda: par_aba(1), repeat=repeat), "loop of pin.aba", base_a),
        Row(
            f"abaInParallel, {threads} threads",
            once(lambda: par_aba(threads), repeat=repeat),
            "loop of pin.aba",
            base_a,
        ),
    ]
    write_results("batch", f"Batch of {n} poses: ModelPool parallel vs Python loop (same run)", rows)
    return rows


if __name__ == "__main__":
    main()

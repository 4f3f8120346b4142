"""A payload sweep in one compiled kernel: ``wristdyn.sim.batch.run_batch`` runs N wrists at once.

Run ``python examples/batch_sweep.py``. Every row is the built-in PID + feedforward
loop on the same three-axis move with its own payload at the tool point (each row's
feedforward knows its payload); the rows share the machine's threads. The table shows,
per payload, the peak tracking error per axis and the pitch cylinder's peak force, which
grows with the payload; the sweep goes past the demo's 10 kg to show where the default
gains stop coping (compare the last row's error and force with the others). The first run on a machine compiles the
kernel (up to a minute); ``WRISTDYN_EXAMPLES_QUICK=1`` shortens the move and the sweep.
"""

from __future__ import annotations

import numpy as np
from _common import QUICK

import wristdyn
from wristdyn.sim.batch import run_batch
from wristdyn.trajectory import MinimumJerk


def main() -> None:
    """Run the sweep and print one row per payload."""
    wrist = wristdyn.load()
    payloads = np.array([0.0, 5.0, 10.0] if QUICK else [0.0, 2.5, 5.0, 7.5, 10.0, 15.0])  # [kg]
    move = 0.25 if QUICK else 0.8  # [s]
    reference = MinimumJerk(np.zeros(3), np.radians([20.0, -15.0, 45.0]), t0=0.1, duration=move)
    batch = run_batch(wrist, reference, move + 0.3, payload=payloads)

    print(f"{len(payloads)} runs of {move + 0.3:.2f} s in {batch.wall_time:.2f} s (compiled kernel, rows over threads)")
    print(f"{'payload [kg]':>12} {'status':>8} {'peak |err| pitch/swing/roll [deg]':>36} {'peak |F| pitch [N]':>19}")
    for m, ok, err, force in zip(payloads, batch.ok, np.degrees(batch.max_error), batch.peak_force, strict=True):
        errors = " ".join(f"{e:.4f}" for e in err)
        print(f"{m:12.1f} {'ok' if ok else 'FAILED':>8} {errors:>36} {force[0]:19.1f}")
    failed = [f"{m:g} kg: {msg}" for m, msg in zip(payloads, batch.messages(), strict=True) if msg is not None]
    print(f"failed runs: {len(failed)}" + "".join(f"\n  {line}" for line in failed))


if __name__ == "__main__":
    main()

"""A closed-loop run with a payload: the summary table, a CSV of every channel and a tracking plot.

Run ``python examples/simulate_and_plot.py``. The wrist carries a 10 kg payload at the
tool point through a minimum-jerk move of all three axes under the built-in PID +
feedforward controller (the compiled engine; its first run on a machine compiles for up
to a minute). Files go to ``$WRISTDYN_EXAMPLES_OUT/simulate_and_plot`` (default: a new
temporary folder); ``WRISTDYN_EXAMPLES_QUICK=1`` shortens the run.
"""

from __future__ import annotations

import numpy as np
from _common import QUICK, output_dir

import wristdyn
from wristdyn.trajectory import MinimumJerk
from wristdyn.viz import plot_pressures, plot_tracking

PAYLOAD = 10.0  # [kg] at the tool point P (the demo's)


def main() -> None:
    """Simulate, print the summary and a few figures, write the CSV and two plots."""
    out = output_dir("simulate_and_plot")
    wrist = wristdyn.load()
    move = 0.5 if QUICK else 0.8  # [s]
    target = np.radians([25.0, -18.0, 60.0])  # [rad]
    reference = MinimumJerk(np.zeros(3), target, t0=0.1, duration=move)
    result = wristdyn.simulate(wrist, reference, move + 0.4, payload=PAYLOAD)  # then 0.3 s of hold

    print(result.summary())
    peak = np.degrees(np.abs(result.tracking_error).max(axis=0))
    final = np.degrees(np.abs(result.tracking_error[-1]))
    print("engine:", result.info.get("engine"))
    print("peak |error| [deg]:", " ".join(f"{v:.4f}" for v in peak))
    print("final |error| [deg]:", " ".join(f"{v:.4f}" for v in final))
    print(f"energy balance relative residual: {result.energy_balance()['relative_residual']:.1e}")

    csv = result.to_csv(out / "simulation.csv")
    tracking = plot_tracking(result, path=out / "tracking.png")
    pressures = plot_pressures(result, path=out / "pressures.png")
    print(f"wrote {csv} ({len(result.t)} samples)")
    print(f"wrote {out / 'tracking.png'} and {out / 'pressures.png'} ({len(tracking.axes) + len(pressures.axes)} axes)")


if __name__ == "__main__":
    main()

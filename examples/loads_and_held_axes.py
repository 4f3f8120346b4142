"""A load that changes in time, an axis held fixed, a start away from equilibrium — all on the compiled plant.

Run ``python examples/loads_and_held_axes.py``. Three runs of the built-in PID with 5 kg at P:

1. a tool force at P, 150 N down plus ±100 N at 2 Hz (``f_tool=lambda t: ...``): simulate
   samples it at both ends of each control period and interpolates it linearly in between
   (``info["sampled_loads"]``), so the plant still integrates compiled;
2. roll held (``held_axes=["roll"]``) while the reference turns it 30°: γ stays at q0, the
   roll valve opens against the lock and the motor's chambers pressurise;
3. the four cylinder chambers started at 5 MPa (``initial_pressures`` [Pa]) instead of the
   static equilibrium: the loop settles the wrist again.

Each run closes its energy balance (the sampled force's work is booked as external work).
``WRISTDYN_EXAMPLES_QUICK=1`` shortens the runs.
"""

from __future__ import annotations

import numpy as np
from _common import QUICK

import wristdyn
from wristdyn.trajectory import Hold, MinimumJerk

Q0 = np.radians([20.0, -10.0, 0.0])  # [rad]


def main() -> None:
    """Run the three cases and print what each shows."""
    wrist = wristdyn.load()
    duration = 0.3 if QUICK else 1.0  # [s]

    def push(t: float) -> np.ndarray:
        return np.array([0.0, 0.0, -150.0 - 100.0 * np.sin(2.0 * np.pi * 2.0 * t)])  # [N] in Σ0

    run = wristdyn.simulate(wrist, Hold(Q0), duration, payload=5.0, f_tool=push)
    err = np.degrees(np.abs(run.q - Q0).max(axis=0))
    print("1 engine:", run.info["engine"], "- sampled loads:", ", ".join(run.info["sampled_loads"]))
    print("1 peak |q - q0| [deg]:", " ".join(f"{e:.4f}" for e in err))
    print(f"1 energy balance relative residual: {run.energy_balance()['relative_residual']:.2e}")

    turn = MinimumJerk(Q0, Q0 + np.radians([0.0, 0.0, 30.0]), duration=0.5 * duration)
    held = wristdyn.simulate(wrist, turn, duration, payload=5.0, held_axes=["roll"])
    dp = held.pressures["motor_a"] - held.pressures["motor_b"]
    print("2 engine:", held.info["engine"])
    print("2 roll stays at q0:", bool(np.all(held.q[:, 2] == Q0[2])))
    print(f"2 motor pressure difference rose by [MPa]: {np.max(np.abs(dp - dp[0])) / 1e6:.3f}")
    print(f"2 energy balance relative residual: {held.energy_balance()['relative_residual']:.2e}")

    chambers = ("pitch_a", "pitch_b", "swing_a", "swing_b")
    start = wristdyn.simulate(wrist, Hold(Q0), duration, payload=5.0, initial_pressures=dict.fromkeys(chambers, 5e6))
    print("3 engine:", start.info["engine"])
    print("3 first pressures [MPa]:", " ".join(f"{start.pressures[c][0] / 1e6:.4f}" for c in chambers))
    print("3 final |q - q0| [deg]:", " ".join(f"{e:.4f}" for e in np.degrees(np.abs(start.q[-1] - Q0))))
    print(f"3 energy balance relative residual: {start.energy_balance()['relative_residual']:.2e}")


if __name__ == "__main__":
    main()

"""Your own controller: a plain proportional (P) position loop to the ``wristdyn.Controller`` protocol.

Run ``python examples/custom_controller.py``. Any object with ``sample_rate``,
``reset(t, q_measured)`` and ``update(t, q_measured, reference)`` (returning the three
spool commands in [-1, 1]) can close the loop; no base class is needed. ``simulate``
calls it from Python once per control sample and runs the plant compiled in between
(``info["engine"] == "compiled-driver"``, :mod:`wristdyn.sim.driver`).
A valve-driven axis integrates its command (q̇ ≈ c·u), so during the move a P loop lags
by about q̇_ref / (c·kp) and, once the reference stops, P alone pulls the error back
down; a small offset can stay, since a P loop needs an error to hold any non-zero command.
``WRISTDYN_EXAMPLES_QUICK=1`` shortens the run.
"""

from __future__ import annotations

import numpy as np
from _common import QUICK

import wristdyn
from wristdyn.trajectory import MinimumJerk, ReferenceSample


class ProportionalController:
    """u = clip(kp · (q_ref − q_measured), −1, 1) per axis, at ``sample_rate``; no integral, no feedforward.

    Attributes:
        sample_rate: Control rate [Hz].
        kp: Gains (pitch, swing, roll) [1/rad].
    """

    def __init__(self, kp: tuple[float, float, float], sample_rate: float = 500.0) -> None:
        """Store the gains [1/rad] and the rate [Hz]."""
        self.kp = np.asarray(kp, dtype=float)
        self.sample_rate = sample_rate
        self.updates = 0

    def reset(self, t: float, q_measured: np.ndarray) -> None:
        """Start again (nothing to forget but the update count)."""
        self.updates = 0

    def update(self, t: float, q_measured: np.ndarray, reference: ReferenceSample) -> np.ndarray:
        """Spool commands (3,) [-] from the position error."""
        self.updates += 1
        return np.clip(self.kp * (reference.q - q_measured), -1.0, 1.0)


def main() -> None:
    """Run the P controller on a three-axis move and print how well it tracks."""
    wrist = wristdyn.load()
    controller = ProportionalController(kp=(7.5, 10.0, 0.25))
    print("follows the protocol:", isinstance(controller, wristdyn.Controller))
    move = 0.2 if QUICK else 0.6  # [s]
    target = np.radians([15.0, 10.0, -30.0])
    reference = MinimumJerk(np.zeros(3), target, t0=0.05, duration=move)
    result = wristdyn.simulate(wrist, reference, move + 0.25, controller=controller, payload=5.0)

    print("engine:", result.info.get("engine"), f"- controller updates: {controller.updates}")
    print("peak |error| [deg]:", " ".join(f"{v:.4f}" for v in np.degrees(np.abs(result.tracking_error).max(axis=0))))
    print("final q [deg]:", " ".join(f"{v:.4f}" for v in np.degrees(result.q[-1])))
    print("target  [deg]:", " ".join(f"{v:.4f}" for v in np.degrees(target)))
    print("commands stayed in [-1, 1]:", bool(np.all(np.abs(result.command) <= 1.0)))


if __name__ == "__main__":
    main()

"""The wrist on a carrier arm: example-robot-data's UR5 swings while the hydraulic wrist holds its pose.

Run ``python examples/carrier_arm.py`` (needs the ``example-robot-data`` package, in
requirements.lock). ``wristdyn.mount`` appends the wrist to the UR5's Pinocchio model at
its tool flange; ``MountedWrist.base_motion`` turns the arm's (q, q̇, q̈) into the motion
of the wrist's base, which ``simulate`` takes as ``base_motion`` (on the compiled driver: sampled once
per control period, a cubic Hermite between samples; the energy balance closes to ~1e-12). After
the run, the load on the arm's flange is evaluated along the record with
``flange_wrench``: at rest it is the weight of the wrist and its payload, in motion it swings around it.
``WRISTDYN_EXAMPLES_QUICK=1`` shortens the run.
"""

from __future__ import annotations

import numpy as np
from _common import QUICK

import wristdyn
from wristdyn.trajectory import Hold

G = 9.80665  # [m/s^2]
PAYLOAD = 5.0  # [kg]


def main() -> None:
    """Mount, swing the arm, simulate the wrist on it and print the flange loads."""
    wrist = wristdyn.load()
    # The payload comes along into the combined tree; geometry=False: dynamics only, no meshes.
    mounted = wristdyn.mount(wrist.with_payload(PAYLOAD), "ur5", geometry=False)
    print(mounted)
    home = mounted.arm.home  # the UR5 with its flange pointing down [rad]
    amplitude = np.array([0.4, 0.2, -0.3, 0.0, 0.0, 0.5])  # [rad]
    omega = 2.0 * np.pi * 1.0  # a 1 Hz swing [rad/s]

    def arm(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The arm's joint angles [rad], rates [rad/s] and accelerations [rad/s^2] at t [s]."""
        wave = np.sin(omega * t)
        return home + amplitude * wave, amplitude * omega * np.cos(omega * t), -amplitude * omega**2 * wave

    q = np.radians([10.0, -5.0, 20.0])  # the wrist's pose to hold [rad]
    zero6, zero3 = np.zeros(6), np.zeros(3)
    static = mounted.flange_wrench(home, zero6, zero6, q, zero3, zero3)
    weight = np.linalg.norm(static[:3])  # [N]
    print(f"load on the flange at rest: {weight:.2f} N = {weight / G:.2f} kg (wrist and payload)")

    duration = 0.25 if QUICK else 1.0  # [s]
    result = wristdyn.simulate(
        wrist, Hold(q), duration, payload=PAYLOAD, base_motion=lambda t: mounted.base_motion(*arm(t))
    )
    print("engine:", result.info.get("engine"))
    print(f"peak |error| while the arm swings: {np.degrees(np.abs(result.tracking_error).max()):.4f} deg")
    balance = result.energy_balance()
    work, residual = balance["external_work"], balance["relative_residual"]
    print(f"carrier's work on the wrist: {work:.2f} J; energy balance relative residual {residual:.1e}")

    # The flange load along the run, the wrist's accelerations from its recorded rates.
    qdd = np.gradient(result.qd, result.t, axis=0)
    forces = np.array(
        [
            np.linalg.norm(mounted.flange_wrench(*arm(t), qk, qdk, qddk)[:3])
            for t, qk, qdk, qddk in zip(result.t, result.q, result.qd, qdd, strict=True)
        ]
    )
    print(f"flange force while swinging: {forces.min():.1f} .. {forces.max():.1f} N (at rest {weight:.1f} N)")


if __name__ == "__main__":
    main()

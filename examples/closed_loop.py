"""The closed loop of the linear model under the built-in PID: bandwidth, margins, and the valves (issue 13).

Run ``python examples/closed_loop.py``. ``LinearModel.closed_loop()`` samples the plant at the PID's
1 kHz with zero-order hold and closes it with the PID's discrete law (the timing of ``simulate``).
Per axis it prints the −3 dB bandwidth of r → q, the margins of the loop broken at that axis's
command with |L| and ∠L at the crossovers, a reference step of the linear loop against ``simulate``,
and whether the 60 Hz valves limit the loop. The zero-lapped valves' nulls are centred in their
edge rounding (``centred_null``), where the land law has a flow gain.
"""

from __future__ import annotations

import numpy as np

import wristdyn
from wristdyn.analysis.valves import centred_null, valve_limit
from wristdyn.control.controller import AngleSensors
from wristdyn.hydraulics import HydraulicParameters, default_hydraulics
from wristdyn.trajectory import Step

NAMES = ("pitch", "swing", "roll")


def step_error(
    wrist: wristdyn.Wrist, loop: wristdyn.ClosedLoopModel, hydraulics: HydraulicParameters, axis: int
) -> float:
    """Max |simulate − linear loop| over 0.1 s of a 1e-4 rad reference step at 10 ms, relative to the peak [-]."""
    dq = np.zeros(3)
    dq[axis] = 1e-4
    run = wristdyn.simulate(
        wrist, Step(np.zeros(3), dq, 0.01), 0.1, hydraulics=hydraulics, payload=10.0,
        sensors=AngleSensors.ideal(), tolerance=1e-10, sample_rate=1000.0,
    )  # fmt: skip
    z, linear = np.zeros(loop.A.shape[0]), []
    for t in run.t:
        w = np.concatenate([dq if t >= 0.01 - 1e-12 else np.zeros(3), np.zeros(3)])
        linear.append(loop.C[axis] @ z + loop.D[axis] @ w)
        z = loop.A @ z + loop.B @ w
    return float(np.max(np.abs(run.q[:, axis] - linear)) / np.max(np.abs(linear)))


def main() -> None:
    """Close the loop at q = 0 with 10 kg and print its bandwidth, margins, a step check and the valve answer."""
    wrist, hydraulics = wristdyn.load(), centred_null(default_hydraulics())
    loop = wristdyn.linearize(wrist, np.zeros(3), payload=10.0, hydraulics=hydraulics).closed_loop()
    print(f"closed loop: {loop.A.shape[0]} states, period {loop.dt * 1e3:g} ms, stable {loop.is_stable()}")
    bandwidth, margins = loop.bandwidth(), loop.margins()
    for i, name in enumerate(NAMES):
        gain_at_bw = abs(loop.frequency_response(bandwidth[i])[i, i, 0])
        at_gc = loop.loop_response(margins.gain_crossover_hz[i], i)[0]
        at_pc = loop.loop_response(margins.phase_crossover_hz[i], i)[0]
        print(f"{name}: bandwidth {bandwidth[i]:.3f} Hz, |T| there {gain_at_bw:.4f}")
        print(
            f"{name}: gain margin {margins.gain_margin_db[i]:.3f} dB at {margins.phase_crossover_hz[i]:.3f} Hz "
            f"where |L| {abs(at_pc):.6g}; phase margin {margins.phase_margin_deg[i]:.3f} deg at "
            f"{margins.gain_crossover_hz[i]:.3f} Hz where angle(L) {np.degrees(np.angle(at_gc)):.3f} deg"
        )
    for i, name in enumerate(NAMES):
        print(f"{name}: reference step, simulate vs linear loop: {step_error(wrist, loop, hydraulics, i):.4f}")
    print("valves: " + valve_limit(wrist, np.zeros(3), payload=10.0, factors=(1.0, 10.0)).sentence())


if __name__ == "__main__":
    main()

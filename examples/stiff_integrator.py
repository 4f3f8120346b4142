"""The integrators on a stiff maneuver: DOPRI5, ROS34PW2 and "auto" on a closed-valve hold (issue 13).

Run ``python examples/stiff_integrator.py``. A 15 kg payload held off-centre: the valves sit near
null, where the steep orifice, the open-land chamber modes and the seal friction at rest make the
plant stiff and bound DOPRI5's step. ROS34PW2 (``integrator="rosenbrock"``) builds its iteration
matrix from the analytic circuit Jacobian, so its step is bound by accuracy only; ``"auto"`` switches
to it while DOPRI5 is bound by stiffness. Each run is compared with a tolerance-1e-9 DOPRI5 run
(ideal sensors) and prints its rhs evaluations per control period, its error and its balances.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from _common import QUICK

import wristdyn
from wristdyn.control.controller import AngleSensors
from wristdyn.trajectory import Hold


def main() -> None:
    """Run the hold with each integrator and print its cost, its error and its energy and volume balances."""
    wrist, duration = wristdyn.load(), 0.5 if QUICK else 2.0
    hold = Hold(np.radians([14.0, -9.0, 20.0]))
    common: dict[str, Any] = {"payload": 15.0, "sensors": AngleSensors.ideal(), "engine": "compiled"}
    reference = wristdyn.simulate(wrist, hold, duration, integrator="dopri5", tolerance=1e-9, **common)
    periods = round(duration * 1000.0)
    print(f"hold of {duration:g} s with 15 kg at q = (14, -9, 20) deg, tolerance 1e-6, {periods} control periods")
    for integrator in ("dopri5", "rosenbrock", "auto"):
        wristdyn.simulate(wrist, hold, 0.01, integrator=integrator, **common)  # compile / load the engine
        start = time.perf_counter()
        run = wristdyn.simulate(wrist, hold, duration, integrator=integrator, **common)
        elapsed = time.perf_counter() - start
        error = float(np.max(np.abs(run.q - reference.q)))
        energy = run.energy_balance()["relative_residual"]
        volume = run.volume_balance()["relative_residual"]
        print(
            f"{integrator}: rhs per period {run.info['rhs'] / periods:.2f}, "
            f"steps {run.info['steps']}, rejected {run.info['rejected']}, "
            f"jacobians {run.info.get('jacobians', 0)}, max error {error:.2e} rad, "
            f"energy residual {energy:.1e}, volume residual {volume:.1e}, {duration / elapsed:.0f}x real time"
        )


if __name__ == "__main__":
    main()

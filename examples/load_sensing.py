"""Energy per duty cycle: the constant-pressure supply against a load-sensing one on the demo maneuver.

Run ``python examples/load_sensing.py``. The wrist carries the demo's 10 kg payload through the
demo maneuver (``wristdyn demo``'s waypoints) twice on the compiled engine: with the default
16 MPa pressure-compensated pump (:class:`~wristdyn.hydraulics.PumpSource`), and with a
load-sensing pump (:class:`~wristdyn.hydraulics.LoadSensingSupply`: 2 MPa margin, 30 ms
displacement lag). For each it prints the pump energy, the useful (positive actuator) work,
the valves' throttling loss and the efficiency (:func:`wristdyn.analysis.energy.duty_cycle_energy`),
the mean supply pressure, the tracking error and the energy balance's residual.
``WRISTDYN_EXAMPLES_QUICK=1`` runs the first 1.2 s only.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from _common import QUICK

import wristdyn
from wristdyn.analysis.energy import duty_cycle_energy
from wristdyn.cli.demo import DEMO_PAYLOAD, default_maneuver
from wristdyn.hydraulics import LoadSensingSupply, default_hydraulics


def main() -> None:
    """Simulate the maneuver on both supplies and print the energy per cycle of each."""
    wrist = wristdyn.load()
    maneuver = default_maneuver()
    duration = 1.2 if QUICK else 2.4  # [s]
    supplies = {
        "constant-pressure": default_hydraulics(),
        "load-sensing": dataclasses.replace(default_hydraulics(), supply=LoadSensingSupply()),
    }
    figures = {}
    for name, hydraulics in supplies.items():
        result = wristdyn.simulate(
            wrist, maneuver, duration, hydraulics=hydraulics, payload=DEMO_PAYLOAD, progress=False
        )
        energy = duty_cycle_energy(result)
        figures[name] = energy
        error = np.degrees(np.abs(result.tracking_error).max())
        print(f"{name} supply: {energy.summary()}")
        print(
            f"  mean supply pressure {np.mean(result.pressures['supply']) / 1e6:.2f} MPa (abs), "
            f"peak tracking error {error:.3f} deg, "
            f"energy balance residual {result.energy_balance()['relative_residual']:.1e}"
        )
    cp, ls = figures["constant-pressure"], figures["load-sensing"]
    print(
        f"pump energy per cycle: constant-pressure {cp.pump_energy:.1f} J, load-sensing {ls.pump_energy:.1f} J "
        f"({100.0 * (1.0 - ls.pump_energy / cp.pump_energy):.1f} % less)"
    )
    print(f"efficiency: constant-pressure {100.0 * cp.efficiency:.2f} %, load-sensing {100.0 * ls.efficiency:.2f} %")


if __name__ == "__main__":
    main()

"""Resize the default wrist's cylinders and valves for a 25 kg payload at P (issue 14).

Run ``python examples/sizing.py``. ``wristdyn.size`` picks the smallest ISO 3320 bore (and the
rod of the series nearest the original 40/22 mm area ratio) whose worst-case payload over the
workspace holds 25 kg × 1.25, then each axis's smallest valve of a 4 … 63 L/min series
(rated at 35 bar per land) that reaches its joint speed × 1.1 at every pose, and reports each
margin. The default wrist (40/22 mm, 20 L/min) holds over 500 kg: it is far oversized for 25 kg.
"""

from __future__ import annotations

import time

from _common import QUICK

import wristdyn
from wristdyn.analysis.sizing import ISO_3320_BORES


def main() -> None:
    """Size for 25 kg and 1.5/1.5/3 rad/s, print the report and the bores tried."""
    wrist = wristdyn.load()
    grid = 3 if QUICK else 5
    requirements = wristdyn.Requirements(payload=25.0, joint_speed=(1.5, 1.5, 3.0))
    start = time.perf_counter()
    sizing = wristdyn.size(wrist, requirements, grid=grid)
    print(f"sized on a {grid} x {grid} grid in {time.perf_counter() - start:.1f} s")
    print(sizing.report())
    for bore, worst in sizing.candidates:
        print(f"tried bore {1e3 * bore:g} mm: worst-case payload {worst:.2f} kg")
    cyl = sizing.hydraulics.pitch_cylinder
    print(f"chosen areas [mm^2]: A_A {1e6 * cyl.area_a:.2f}, A_B {1e6 * cyl.area_b:.2f}")
    index = ISO_3320_BORES.index(sizing.bore)
    print(f"next smaller series bore: {1e3 * ISO_3320_BORES[index - 1]:g} mm")
    print("valve rated flows [L/min]: " + " ".join(f"{6e4 * q:g}" for q in sizing.valve_flows))


if __name__ == "__main__":
    main()

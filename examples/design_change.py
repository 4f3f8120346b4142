"""Changing the design: a longer tool and a larger pitch cylinder, built with no file to manage.

Run ``python examples/design_change.py``. ``wristdyn.default_design()`` is the shipped
wrist as a frozen :class:`wristdyn.WristDesign`; ``dataclasses.replace`` makes a new
one, and ``wristdyn.load(design=...)`` checks it (linkage triangles, dead points,
transmission angles, strokes, collisions over the range), writes its URDF into the
cache and loads it. Every solid follows the numbers: a longer l0 lengthens the output
shaft and moves the flange; a new bore resizes the cylinder's barrel and rod. The
circuit takes the same bore through ``matching_hydraulics``. A design that cannot work
is refused with the parameter and its valid range.
"""

from __future__ import annotations

import os
from dataclasses import replace
from pathlib import Path

import numpy as np

import wristdyn
from wristdyn.hydraulics import matching_hydraulics


def main() -> None:
    """Build two new designs, compare them with the shipped wrist, export one and show a refusal."""
    base = wristdyn.default_design()
    long_tool = replace(base, l0=0.45)
    big_bore = replace(base, pitch_cylinder=replace(base.pitch_cylinder, bore=0.05, rod=0.028))
    wrists = {"shipped": wristdyn.load(), "l0 = 0.45 m": wristdyn.load(design=long_tool)}
    wrists["pitch bore 50 mm"] = wristdyn.load(design=big_bore)

    q = np.radians([30.0, 10.0, 0.0])
    print("design            roll link [kg]  moving mass [kg]  tool z at q=0 [m]  G(q) pitch [N.m]  pitch barrel [kg]")
    for name, w in wrists.items():
        print(
            f"{name:<17} {w.model.inertias[3].mass:14.4f} {w.total_mass:17.4f} "
            f"{w.tool_position(np.zeros(3))[2]:18.4f} {w.gravity(q)[0]:17.4f} {w.cylinders['pitch'].barrel_mass:18.4f}"
        )
    gain = wrists["l0 = 0.45 m"].model.inertias[3].mass - wrists["shipped"].model.inertias[3].mass
    print(f"longer shaft adds {gain:.4f} kg to the roll link")

    hyd = matching_hydraulics(big_bore)  # or wrist.design, the same
    pitch = hyd.pitch_cylinder
    print(f"matching hydraulics: pitch bore {pitch.bore * 1e3:.0f} mm, rod {pitch.rod * 1e3:.0f} mm")

    out = Path(os.environ.get("WRISTDYN_EXAMPLES_OUT", ".")) / "design_change"
    print("exported", long_tool.write_urdf(out / "long_tool.urdf"))

    try:
        wristdyn.load(design=replace(base, phi1_at_zero=np.radians(150.0)))
    except wristdyn.ParameterError as exc:
        print("refused:", exc.field, "-", exc.valid.split(":")[0])


if __name__ == "__main__":
    main()

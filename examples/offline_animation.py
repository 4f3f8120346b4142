"""An offline 3-D replay: one self-contained ``animation.html`` that opens from disk with no server or network.

Run ``python examples/offline_animation.py`` and open the printed file in a browser.
The page replays the simulated motion with meshcat's viewer inlined: the links, the
cylinders extending with their chambers coloured by pressure, the tool frame and the
tool point's path; "Animations" (top right) pauses, scrubs and replays. Files go to
``$WRISTDYN_EXAMPLES_OUT/offline_animation`` (default: a new temporary folder);
``WRISTDYN_EXAMPLES_QUICK=1`` shortens the run.
"""

from __future__ import annotations

import numpy as np
from _common import QUICK, output_dir

import wristdyn
from wristdyn.trajectory import Waypoints
from wristdyn.viz import export_html

PAYLOAD = 5.0  # [kg]


def main() -> None:
    """Simulate an out-and-back move and write its replay page."""
    out = output_dir("offline_animation")
    wrist = wristdyn.load()
    scale = 0.4 if QUICK else 1.0  # time scale of the move
    times = scale * np.array([0.0, 0.1, 0.7, 0.9, 1.5])  # [s]
    points = np.radians([[0, 0, 0], [0, 0, 0], [25, -20, 90], [25, -20, 90], [0, 0, 0]])  # [rad]
    result = wristdyn.simulate(wrist, Waypoints(times, points), float(times[-1]), payload=PAYLOAD)
    print(f"simulated {result.duration:.2f} s; peak |error| {np.degrees(np.abs(result.tracking_error).max()):.3f} deg")

    # 30 animation frames per second, played at half speed; the wrist as simulated, payload included.
    page = export_html(result, out / "animation.html", wrist=wrist.with_payload(PAYLOAD), fps=30.0, speed=0.5)
    print(f"wrote {page} ({page.stat().st_size / 1e6:.1f} MB)")


if __name__ == "__main__":
    main()

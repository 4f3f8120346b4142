"""A parameter sweep on Dask: ``wristdyn.sweep`` runs one ``simulate`` per grid point, into a Zarr store.

Run ``python examples/sweep.py``. The grid is payload × compensator pressure; every point tracks the same
three-axis move. The points run on a local Dask cluster (the default scheduler) and each finished point is
written to the store at once, so a second call with the same arguments resumes: here it finds every point
done and runs none. A payload the circuit cannot hold fails its points with the SimulationError's message;
the others are unaffected. Scripts that start a local cluster need the ``if __name__ == "__main__":``
guard (its worker processes import the script). ``WRISTDYN_EXAMPLES_QUICK=1`` makes the grid smaller and
runs it on a LocalCluster of threads in this process (no worker processes to start).
The same sweep from a set-up file: ``wristdyn sweep examples/sweep.toml``.
"""

from __future__ import annotations

import numpy as np
from _common import QUICK, output_dir

import wristdyn
from wristdyn.trajectory import MinimumJerk


def main() -> None:
    """Run the sweep, print its table, then call it again to show the resume."""
    reference = MinimumJerk(np.radians([20.0, 15.0, 0.0]), np.radians([30.0, 5.0, 45.0]), t0=0.02, duration=0.2)
    grid = {
        "payload": [0.0, 10.0, 5000.0] if QUICK else [0.0, 5.0, 10.0, 15.0, 20.0, 5000.0],  # [kg]
        "hydraulics.supply.compensator_pressure": [15e6, 19e6],  # [Pa]
    }
    store = output_dir("sweep") / "sweep.zarr"
    scheduler = "threads" if QUICK else None  # None: the default, a LocalCluster of worker processes
    ds = wristdyn.sweep(grid, reference=reference, duration=0.3, scheduler=scheduler, store=store, progress=False)

    print(f"{ds.attrs['points']} points on {ds.attrs['scheduler']}, {ds.attrs['points_failed']} failed; store {store}")
    print(f"{'payload [kg]':>12} {'p_comp [MPa]':>12} {'max |err| [deg]':>16} {'pump energy [J]':>16}  status")
    for m in grid["payload"]:
        for p in grid["hydraulics.supply.compensator_pressure"]:
            point = ds.sel({"payload": m, "hydraulics.supply.compensator_pressure": p})
            status = str(point.status.item()).splitlines()[0]
            error, energy = np.degrees(float(point.max_error)), float(point.pump_energy)
            print(f"{m:12.1f} {p / 1e6:12.1f} {error:16.4f} {energy:16.1f}  {status}")
    again = wristdyn.sweep(grid, reference=reference, duration=0.3, scheduler=scheduler, store=store, progress=False)
    same = bool(np.array_equal(again.max_error.values, ds.max_error.values, equal_nan=True))
    print(f"resumed: {again.attrs['points_run']} points run, {again.attrs['points_resumed']} read back, same: {same}")


if __name__ == "__main__":
    main()

"""Capability maps of the default wrist over its workspace (issue 14): what can it hold, push and reach?

Run ``python examples/capability_map.py``. ``wristdyn.capability`` evaluates at every (α, β) of
a grid the largest payload at P the cylinders hold with the supply on one side and tank on the
other, the tool force envelope along ±x, ±y, ±z of Σ0, the largest joint speeds (valve or pump,
whichever binds), the hydraulic natural frequencies and the closed-loop bandwidth, in an
``xarray.Dataset`` with units in its attributes. Writes the maps (PNG and netCDF).
"""

from __future__ import annotations

import time

import numpy as np
from _common import QUICK, output_dir

import wristdyn
from wristdyn.analysis.capability import capability_table, holding_limits
from wristdyn.plotting import plot_capability


def main() -> None:
    """Map the workspace, time it, print the figures and write the files."""
    out = output_dir("capability_map")
    wrist = wristdyn.load()
    hyd = wristdyn.default_hydraulics()
    n = 3 if QUICK else 7
    alpha = np.linspace(wrist.lower_limits[0], wrist.upper_limits[0], n)
    beta = np.linspace(wrist.lower_limits[1], wrist.upper_limits[1], n)
    limits = holding_limits(hyd)
    print(f"pitch cylinder holding force [N]: {limits[0, 0]:.2f} .. {limits[0, 1]:.2f}")
    print(f"roll motor holding torque [N.m]: {limits[2, 0]:.3f} .. {limits[2, 1]:.3f}")
    wristdyn.capability(wrist, alpha=0.1, beta=0.1)  # compile the kernels once
    start = time.perf_counter()
    wristdyn.capability(wrist, alpha=alpha, beta=beta, bandwidth=False)
    static = (time.perf_counter() - start) / n**2
    start = time.perf_counter()
    maps = wristdyn.capability(wrist, alpha=alpha, beta=beta, payload=10.0)
    full = (time.perf_counter() - start) / n**2
    print(f"cost per grid point [ms]: static and speeds {1e3 * static:.1f}, with bandwidth {1e3 * full:.0f}")
    print(capability_table(maps))
    i, j = 0, n - 1
    point = maps.isel(alpha=i, beta=j)
    print(
        f"at alpha = {np.degrees(alpha[i]):.1f} deg, beta = {np.degrees(beta[j]):.1f} deg: "
        f"max payload {float(point['max_payload']):.2f} kg ({point['payload_limited_by'].item()}), "
        f"max +z force with 10 kg {float(point['max_tool_force'].sel(direction='z', sign='+')):.1f} N"
    )
    empty = wristdyn.capability(wrist, alpha=alpha[i], beta=beta[j], bandwidth=False).isel(alpha=0, beta=0)
    up = float(empty["max_tool_force"].sel(direction="z", sign="+"))
    print(f"the same pose without payload: max +z force {up:.1f} N")
    plot_capability(maps, path=out / "capability.png")
    maps.to_netcdf(out / "capability.nc")
    print(f"wrote {out / 'capability.png'}, {out / 'capability.nc'}")


if __name__ == "__main__":
    main()

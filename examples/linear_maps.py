"""Maps of the linear model over the workspace and payload, a Bode plot and a pole map (issue 13).

Run ``python examples/linear_maps.py``. ``wristdyn.linear_maps`` linearises the wrist at every
(α, β, payload) of a grid and closes the loop under the default PID (1 kHz): poles, closed-loop
bandwidth and margins per axis, in an ``xarray.Dataset`` with the units in its attributes. The
grid reaches past the joint limits on purpose: those points are NaN with a status saying why.
Files written: the maps (PNG and a CSV table), a Bode plot and pole maps at q = 0 with 10 kg.
"""

from __future__ import annotations

import time
from collections import Counter

import numpy as np
from _common import QUICK, output_dir

import wristdyn
from wristdyn.analysis.valves import centred_null
from wristdyn.hydraulics import default_hydraulics
from wristdyn.plotting import plot_bode, plot_linear_maps, plot_pole_map


def main() -> None:
    """Map a coarse grid, time it, print the figures at q = 0 with 10 kg and write the plots."""
    out = output_dir("linear_maps")
    wrist = wristdyn.load()
    n = 4 if QUICK else 7
    alpha, beta = np.radians(np.linspace(-40.0, 40.0, n)), np.radians(np.linspace(-34.0, 34.0, n))
    payload = [0.0, 10.0] if QUICK else [0.0, 10.0, 25.0]
    print("alpha [deg]: " + " ".join(f"{a:g}" for a in np.degrees(alpha)))
    print("beta [deg]: " + " ".join(f"{b:g}" for b in np.degrees(beta)))
    wristdyn.linear_maps(wrist, alpha=0.0, beta=0.0, closed_loop=False)  # compile the kernels once
    start = time.perf_counter()
    wristdyn.linear_maps(wrist, alpha=alpha, beta=beta, payload=payload, closed_loop=False)
    open_cost = time.perf_counter() - start
    start = time.perf_counter()
    maps = wristdyn.linear_maps(wrist, alpha=alpha, beta=beta, payload=payload)
    closed_cost = time.perf_counter() - start
    kinds = Counter(str(s).split(":")[0] for s in maps["status"].values.ravel())
    print(f"grid points: {maps['status'].size}; " + ", ".join(f"{k}: {v}" for k, v in sorted(kinds.items())))
    n_ok = kinds["ok"]
    print(f"cost per ok point [ms]: open loop {1e3 * open_cost / n_ok:.1f}, closed loop {1e3 * closed_cost / n_ok:.0f}")
    for name in ("least_damped_frequency", "bandwidth", "phase_margin", "gain_margin"):
        var = maps[name]
        for axis in var["axis"].values if "axis" in var.dims else [None]:
            values = (var if axis is None else var.sel(axis=axis)).values
            finite = values[np.isfinite(values)]
            what = name if axis is None else f"{name} {axis}"
            shown = f"{finite.min():.4g} .. {finite.max():.4g}" if finite.size else "none finite"
            print(f"over the map, {what} [{var.attrs['units']}]: {shown}")
    model = wristdyn.linearize(wrist, np.zeros(3), payload=10.0, hydraulics=centred_null(default_hydraulics()))
    loop = model.closed_loop()
    margins = loop.margins()
    print("at q = 0 with 10 kg, stable: " + str(loop.is_stable()))
    print("at q = 0 with 10 kg, bandwidth [Hz]: " + " ".join(f"{b:.3f}" for b in loop.bandwidth()))
    print("at q = 0 with 10 kg, phase margin [deg]: " + " ".join(f"{p:.2f}" for p in margins.phase_margin_deg))
    print("at q = 0 with 10 kg, gain margin [dB]: " + " ".join(f"{g:.2f}" for g in margins.gain_margin_db))
    files = {
        "maps.png": lambda p: plot_linear_maps(maps, path=p),
        "bode_open_loop.png": lambda p: plot_bode(model, path=p),
        "bode_closed_loop.png": lambda p: plot_bode(loop, path=p),
        "poles_s_plane.png": lambda p: plot_pole_map(model, path=p),
        "poles_z_plane.png": lambda p: plot_pole_map(loop, path=p),
    }
    for name, draw in files.items():
        draw(out / name)
    maps.to_dataframe().to_csv(out / "linear_maps.csv")
    print("wrote " + ", ".join(str(out / name) for name in [*files, "linear_maps.csv"]))


if __name__ == "__main__":
    main()

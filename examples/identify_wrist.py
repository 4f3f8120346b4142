"""Identify a wrist from its logged sensors, and check the identified model on a run it was not fitted on (#15).

Run ``python examples/identify_wrist.py``. The simulator plays the "real" wrist: a 1.5 kg payload, a
bulk modulus of 1.2 GPa (1.6 nominal) and a pitch valve 15 % slower than its datasheet. Its closed-loop
multisine run is logged through the default encoders and 25 MPa, 12-bit pressure transducers
(``measured_log``). ``wristdyn.identify`` fits
the payload and the friction on the forces the pressures
push with, then the bulk modulus and the valve gains on the pressures, replaying the logged valve commands
in 0.25 s windows from the logged states. The identified ``(wrist, hydraulics)`` then replays a fresh run.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from _common import QUICK, output_dir

import wristdyn
from wristdyn.identification import measured_log, replay


def multisine(seed: int) -> wristdyn.trajectory.FunctionTrajectory:
    """Three sines per axis (0.4–2.5 Hz, ±0.03–0.08 rad, roll ×3), seeded, starting at q = 0."""
    rng = np.random.default_rng(seed)
    amplitude, frequency = rng.uniform(0.03, 0.08, (3, 3)) * [[1], [1], [3]], rng.uniform(0.4, 2.5, (3, 3))
    phase = rng.uniform(0.0, 2 * np.pi, (3, 3))
    return wristdyn.trajectory.FunctionTrajectory(
        lambda t: np.sum(amplitude * (np.sin(2 * np.pi * frequency * t + phase) - np.sin(phase)), axis=1), duration=10
    )


def main() -> None:
    """Log the true wrist, identify it, print the estimates and the fresh run's prediction errors."""
    wrist, nominal = wristdyn.load(), wristdyn.default_hydraulics()
    truth = dataclasses.replace(
        nominal,
        fluid=dataclasses.replace(nominal.fluid, bulk_modulus=1.2e9),
        pitch_valve=dataclasses.replace(nominal.pitch_valve, rated_flow=0.85 * nominal.pitch_valve.rated_flow),
    )
    true_wrist = wrist.with_payload(1.5)
    log = measured_log(wristdyn.simulate(true_wrist, multisine(1), 4.0, hydraulics=truth), seed=1)
    found = wristdyn.identify(wrist, log, what=("payload_mass", "friction", "bulk_modulus", "rated_flow"))
    out = output_dir("identify_wrist")
    (out / "identification.txt").write_text(found.report() + "\n", encoding="utf-8")
    e = found.estimates
    print(f"payload.mass: {e['payload.mass'].value:.3f} ± {e['payload.mass'].std_error:.3f} kg (true 1.5)")
    print(f"fluid.bulk_modulus: {e['fluid.bulk_modulus'].value / 1e9:.4f} GPa (true 1.2)")
    for axis in ("pitch", "swing", "roll"):
        flow = e[f"{axis}_valve.rated_flow"]
        true = getattr(truth, f"{axis}_valve").rated_flow
        print(f"{axis}_valve.rated_flow: {flow.value * 6e4:.3f} ± {flow.std_error * 6e4:.3f} L/min", end="")
        print(f" (true {true * 6e4:.3f})")
    print(f"pitch.coulomb_friction: {e['pitch.coulomb_friction'].value:.1f} N (true 150.0)")
    fresh = wristdyn.simulate(true_wrist, multisine(2), 1.5 if QUICK else 3.0, hydraulics=truth)
    fresh_log = measured_log(fresh, seed=2)
    models = {"nominal": (wrist, nominal), "identified": found.apply()}
    for name, (w, h) in models.items():
        p = replay(w, fresh_log, h)
        m = p.scored
        angle = np.sqrt(np.mean((p.q[m] - fresh.q[m]) ** 2))
        dp = np.concatenate([p.pressures[k][m] - fresh.pressures[k][m] for k in p.pressures])
        pressure = np.sqrt(np.mean(dp**2))
        print(f"fresh run, {name} model: angle RMS {1e3 * angle:.3f} mrad, pressure RMS {pressure / 1e3:.1f} kPa")
    files = found.plots(out)
    print(f"wrote {', '.join(f.name for f in files)} and identification.txt to {out}")


if __name__ == "__main__":
    main()

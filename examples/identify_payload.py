"""Identify a payload and the seal friction from a logged run (issue 15): plan, log, read, fit, apply.

Run ``python examples/identify_payload.py``. A "true" wrist carries 2.5 kg and has other seal and
motor friction than the nominal circuit. ``design_excitation`` plans a Fourier-series trajectory
that conditions the fit (printed against a plain multi-sine); the true wrist runs it, the run is
written as CSV and read back by ``wristdyn.read_log`` with encoder and pressure-sensor noise and
quantisation added; ``fit_inertial`` recovers the mass at P and the friction with standard
errors, and ``apply`` gives the identified wrist and circuit. File written: the log (CSV).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from _common import QUICK, output_dir

import wristdyn
from wristdyn.identification import fit_inertial
from wristdyn.identification.excitation import SearchSettings, design_excitation

PAYLOAD = 2.5
FRICTION = {"coulomb_friction": 200.0, "static_friction": 270.0, "viscous_friction": 2200.0}


def main() -> None:
    """Plan, simulate the true wrist, read its noisy log, fit and apply; print identified against true values."""
    out = output_dir("identify_payload")
    wrist, nominal = wristdyn.load(), wristdyn.default_hydraulics()
    true = dataclasses.replace(
        nominal,
        pitch_cylinder=dataclasses.replace(nominal.pitch_cylinder, **FRICTION),
        roll_motor=dataclasses.replace(nominal.roll_motor, coulomb_friction=0.6),
    )
    what = ("payload_mass", "friction")
    search = SearchSettings(samples=40, maxiter=5 if QUICK else 25)
    plan = design_excitation(wrist, period=4.0, harmonics=3, what=what, search=search)
    print(f"condition number: designed {plan.condition_number:.3f}, multi-sine {plan.baseline_condition_number:.3f}")
    result = wristdyn.simulate(wrist, plan.trajectory, 8.0, hydraulics=true, payload=PAYLOAD)
    path = result.to_csv(out / "log.csv")
    log = wristdyn.read_log(path)
    rng = np.random.default_rng(7)  # 14-bit encoders with 5e-5 rad noise, 16-bit roll; 2e4 Pa, 16 bits of 400 bar
    step = 2.0 * np.pi / np.array([2**14, 2**14, 2**16])
    q = np.round(log.q / step) * step + rng.normal(0.0, 1.0, log.q.shape) * np.array([5e-5, 5e-5, 0.0])
    lsb = 400e5 / 2**16
    pressures = {k: np.round((p + rng.normal(0.0, 2e4, p.shape)) / lsb) * lsb for k, p in log.pressures.items()}
    log = dataclasses.replace(log, q=q, pressures=pressures)
    print(f"log: {len(log)} samples over {log.duration:g} s read from {path.name}")
    fit = fit_inertial(wrist, log, hydraulics=nominal, what=what)
    truth = {
        "payload.mass": PAYLOAD,
        "pitch.coulomb_friction": FRICTION["coulomb_friction"],
        "pitch.viscous_friction": FRICTION["viscous_friction"],
        "swing.coulomb_friction": nominal.swing_cylinder.coulomb_friction,
        "swing.viscous_friction": nominal.swing_cylinder.viscous_friction,
        "motor.coulomb_friction": 0.6,
        "motor.viscous_friction": nominal.roll_motor.viscous_friction,
    }
    for name, value in truth.items():
        e = fit.estimates[name]
        print(f"{name} [{e.unit}]: true {value:g} identified {e.value:.4g} +- {e.std_error:.2g}")
    print(f"fit condition number: {fit.condition_number:.3f}; rms force residual [N, N, N.m]: {fit.rms_residual}")
    new_wrist, new_hydraulics = fit.apply(wrist, nominal)
    print(f"identified wrist moving mass [kg]: {new_wrist.total_mass:.3f} (nominal {wrist.total_mass:.3f})")
    print(f"identified pitch seal: {new_hydraulics.pitch_cylinder.coulomb_friction:.4g} N Coulomb")


if __name__ == "__main__":
    main()

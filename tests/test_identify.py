"""Identification from logged data: the hydraulic fit (wristdyn.identification.hydraulic) and the identify() façade.

The logs are made by the simulator from a "true" wrist that differs from the nominal one, read through the
default encoders and the documented pressure transducers (0–25 MPa, 0.25 % FS as 2σ, 12 bit).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable

import numpy as np
import pytest

import wristdyn
from wristdyn.errors import ArgumentTypeError, UnknownNameError, UsageError
from wristdyn.hydraulics import HydraulicParameters, default_hydraulics
from wristdyn.identification.hydraulic import (
    GROUPS,
    field_value,
    fit_hydraulic,
    parameter_names,
    replay,
    with_values,
)
from wristdyn.identification.log import Log
from wristdyn.identification.transducer import PressureTransducer, measured_log
from wristdyn.sim.simulation import simulate


def multisine(seed: int) -> Callable[[float], np.ndarray]:
    """A seeded reference: three sines per axis (0.4–2.5 Hz; ±0.03–0.08 rad, roll ×3), zero at t = 0."""
    rng = np.random.default_rng(seed)
    amplitude = rng.uniform(0.03, 0.08, (3, 3))
    amplitude[2] *= 3.0
    frequency = rng.uniform(0.4, 2.5, (3, 3))
    phase = rng.uniform(0.0, 2.0 * np.pi, (3, 3))
    offset = np.sum(amplitude * np.sin(phase), axis=1)

    def reference(t: float) -> np.ndarray:
        return np.sum(amplitude * np.sin(2.0 * np.pi * frequency * t + phase), axis=1) - offset

    return reference


def true_hydraulics(nominal: HydraulicParameters) -> HydraulicParameters:
    """The "real" circuit: bulk modulus 1.1 GPa (1.6 nominal: air, hoses), the pitch valve's gain 20 % low."""
    return with_values(
        nominal, {"fluid.bulk_modulus": 1.1e9, "pitch_valve.rated_flow": 0.8 * nominal.pitch_valve.rated_flow}
    )


def test_parameter_names_and_values() -> None:
    """The what argument selects groups or single fields in GROUPS order; with_values replaces exactly those fields."""
    assert parameter_names(("rated_flow", "bulk_modulus")) == ("fluid.bulk_modulus", *GROUPS["rated_flow"])
    assert parameter_names("roll_motor.internal_leakage") == ("roll_motor.internal_leakage",)
    with pytest.raises(UnknownNameError):
        parameter_names(("bulk",))
    nominal = default_hydraulics()
    changed = with_values(nominal, {"fluid.bulk_modulus": 1.2e9, "swing_valve.rated_flow": 2e-4})
    assert field_value(changed, "fluid.bulk_modulus") == 1.2e9 and changed.swing_valve.rated_flow == 2e-4
    assert changed.pitch_valve == nominal.pitch_valve and changed.fluid.density == nominal.fluid.density
    with pytest.raises(UsageError, match="> 0"):
        fit_hydraulic(wristdyn.load(), _tiny_log(), hydraulics=nominal.lossless(), what=("leakage",))


def _tiny_log() -> Log:
    """A 0.4 s log at rest (for argument checks)."""
    t = np.arange(0.0, 0.4, 1e-3)
    return Log(t=t, q=np.zeros((t.size, 3)), pressures={"supply": np.full(t.size, 16e6)}, command=np.zeros((t.size, 3)))


def test_transducer_noise_and_steps() -> None:
    """A reading's noise has the stated std (±5 %), sits on the converter's grid and clips to the range."""
    transducer = PressureTransducer()
    assert transducer.noise_std == pytest.approx(31.25e3) and transducer.resolution == pytest.approx(25e6 / 4096)
    rng = np.random.default_rng(5)
    reading = transducer.read(np.full(20000, 8e6), rng)
    gauge = reading - transducer.atmospheric_pressure
    np.testing.assert_allclose(gauge / transducer.resolution, np.round(gauge / transducer.resolution), atol=1e-9)
    assert np.std(reading) == pytest.approx(np.hypot(transducer.noise_std, transducer.resolution / 12**0.5), rel=0.05)
    assert abs(np.mean(reading) - 8e6) < 1e3
    assert transducer.read(np.array([30e6]), rng)[0] == pytest.approx(25e6 + transducer.atmospheric_pressure)


def test_replaying_the_true_model_follows_its_log(wrist: wristdyn.Wrist) -> None:
    """The true circuit replayed window by window from the logged states follows its own noise-free log.

    Within 0.25 s windows (rates fitted from the angles, spools from the spool model, pressures averaged
    over ±5 ms): angles within 1 mrad RMS, pressures within 15 kPa RMS; the nominal circuit 10× worse.
    """
    nominal = default_hydraulics()
    true = true_hydraulics(nominal)
    run = simulate(wrist, multisine(7), 1.3, hydraulics=true)
    log = Log.from_result(run)
    good = replay(wrist, log, true, max_windows=4).rms(log)
    bad = replay(wrist, log, nominal, max_windows=4).rms(log)
    assert good["q"] < 1e-3 and good["pressure"] < 15e3
    assert bad["q"] > 10 * good["q"] and bad["pressure"] > 10 * good["pressure"]


def test_fit_hydraulic_recovers_bulk_modulus_and_valve_gains(wrist: wristdyn.Wrist) -> None:
    """From a noisy 2 s log, the bulk modulus and the three valve gains come back within 2 % of the true ones.

    The mechanics are known (the true wrist is the nominal one); the residual after the fit is the
    transducer noise (within 15 %), the standard errors are positive and below 1 % of each value.
    """
    nominal = default_hydraulics()
    true = true_hydraulics(nominal)
    run = simulate(wrist, multisine(1), 2.0, hydraulics=true)
    log = measured_log(run, seed=1)
    fit = fit_hydraulic(wrist, log, hydraulics=nominal, what=("bulk_modulus", "rated_flow"), max_windows=6)
    assert set(fit.estimates) == {"fluid.bulk_modulus", *GROUPS["rated_flow"]}
    for name, estimate in fit.estimates.items():
        assert estimate.value == pytest.approx(field_value(true, name), rel=0.02), name
        assert 0.0 < estimate.std_error < 0.01 * estimate.value, name
    assert fit.unidentifiable == ()
    assert fit.rms_after == pytest.approx(PressureTransducer().noise_std, rel=0.15)
    assert fit.rms_before > 3.0 * fit.rms_after
    applied = fit.apply(nominal)
    assert applied.fluid.bulk_modulus == fit.estimates["fluid.bulk_modulus"].value
    assert applied.roll_motor == nominal.roll_motor


# --- validation of identify(): a "true" wrist differing in five ways, a fresh trajectory ---------------------------
PAYLOAD = 2.0
"""The true wrist's payload at P [kg] (the nominal wrist has none)."""
EXTRA_ROLL_MASS = 0.4
"""Mass added to the true roll link at its own centre of mass [kg]: the data see it lumped with the payload."""
SEAL = {"coulomb_friction": 225.0, "static_friction": 295.0, "viscous_friction": 2200.0}
"""The true cylinders' seal friction (nominal 150 N, 220 N, 1500 N.s/m)."""
TOLERANCES = {
    "payload.mass": 0.05,
    "pitch.coulomb_friction": 0.05,
    "swing.coulomb_friction": 0.05,
    "pitch.viscous_friction": 0.10,
    "swing.viscous_friction": 0.10,
    "motor.coulomb_friction": 0.05,
    "motor.viscous_friction": 0.35,
    "fluid.bulk_modulus": 0.03,
    "pitch_valve.rated_flow": 0.02,
    "swing_valve.rated_flow": 0.02,
    "roll_valve.rated_flow": 0.02,
}
"""Relative tolerance of each identified value (the motor's viscous friction is barely excited: the roll
motor's friction torque is ~1 % of its load)."""


def _with_roll_mass(wrist: wristdyn.Wrist, extra: float) -> wristdyn.Wrist:
    """A copy of the wrist whose roll link carries ``extra`` kg more at its centre of mass."""
    import pinocchio as pin

    model = pin.Model(wrist.model)
    roll = model.getJointId("roll")
    body = model.inertias[roll]
    model.inertias[roll] = body + pin.Inertia(extra, body.lever, np.zeros((3, 3)))
    return wristdyn.Wrist(
        model,
        urdf_path=wrist.urdf_path,
        cylinders=wrist.cylinders,
        joint_damping=wrist.joint_damping,
        strict_limits=wrist.strict_limits,
        warnings=wrist.warnings,
    )


def _true_values(nominal: HydraulicParameters, truth: HydraulicParameters) -> dict[str, float]:
    """The value each estimate should come back as (the payload: lumped with the roll link's extra mass)."""
    values = {"payload.mass": PAYLOAD + EXTRA_ROLL_MASS}
    for axis, part in (("pitch", "pitch_cylinder"), ("swing", "swing_cylinder"), ("motor", "roll_motor")):
        for name in ("coulomb_friction", "viscous_friction"):
            values[f"{axis}.{name}"] = float(getattr(getattr(truth, part), name))
    for name in ("fluid.bulk_modulus", *GROUPS["rated_flow"]):
        values[name] = field_value(truth, name)
    return values


def test_identify_recovers_a_true_wrist_and_predicts_a_fresh_run(wrist: wristdyn.Wrist) -> None:
    """identify() on a noisy 4 s log recovers every identifiable parameter and predicts a fresh run ≥ 5× better.

    The true wrist has a 2 kg payload, 0.4 kg more on the roll link, 1.5× the seal friction, a 1.1 GPa
    bulk modulus and a pitch valve 20 % slower than the nominal one; its log is a closed-loop multisine
    through the default encoders and the documented transducers. Each estimate is within TOLERANCES of the
    truth. On a fresh 2 s multisine (another seed, not fitted on), the identified model's windowed replay of
    the logged commands (0.25 s windows from the logged states) is ≥ 5× closer to the true run than the
    nominal model's, in angles and in pressures (RMS against the true signals: against the logged ones the
    transducers' 31 kPa noise floors both). Its cost is bounded: identify() within 60 s.
    """
    nominal = default_hydraulics()
    truth = with_values(nominal, {"fluid.bulk_modulus": 1.1e9, "pitch_valve.rated_flow": 0.8 * 20.0 / 60e3})
    truth = dataclasses.replace(
        truth,
        pitch_cylinder=dataclasses.replace(nominal.pitch_cylinder, **SEAL),
        swing_cylinder=dataclasses.replace(nominal.swing_cylinder, **SEAL),
    )
    true_wrist = _with_roll_mass(wrist, EXTRA_ROLL_MASS).with_payload(PAYLOAD)
    log = measured_log(simulate(true_wrist, multisine(1), 4.0, hydraulics=truth), seed=1)
    start = time.perf_counter()
    found = wristdyn.identify(wrist, log, what=("payload", "friction", "bulk_modulus", "rated_flow"))
    assert time.perf_counter() - start < 60.0
    for name, value in _true_values(nominal, truth).items():
        estimate = found.estimates[name]
        assert estimate.value == pytest.approx(value, rel=TOLERANCES[name]), (name, estimate, value)
        assert estimate.std_error > 0.0, name
    identified_wrist, identified_hydraulics = found.apply()
    assert identified_hydraulics.fluid.bulk_modulus == found.estimates["fluid.bulk_modulus"].value
    assert identified_hydraulics.pitch_cylinder.coulomb_friction == found.estimates["pitch.coulomb_friction"].value
    assert identified_wrist.total_mass == pytest.approx(wrist.total_mass + found.estimates["payload.mass"].value)

    fresh = simulate(true_wrist, multisine(11), 2.0, hydraulics=truth)
    fresh_log = measured_log(fresh, seed=11)
    errors = {}
    for label, (w, h) in {"nominal": (wrist, nominal), "identified": (identified_wrist, identified_hydraulics)}.items():
        predicted = replay(w, fresh_log, h)
        m = predicted.scored
        dp = np.concatenate([predicted.pressures[n][m] - fresh.pressures[n][m] for n in predicted.pressures])
        errors[label] = (np.sqrt(np.mean((predicted.q[m] - fresh.q[m]) ** 2)), np.sqrt(np.mean(dp**2)))
    assert errors["nominal"][0] > 5.0 * errors["identified"][0], errors
    assert errors["nominal"][1] > 5.0 * errors["identified"][1], errors
    text = found.report()
    assert "fluid.bulk_modulus" in text and "payload.mass" in text and "condition number" in text


def test_identify_command_writes_the_report_and_figures(wrist: wristdyn.Wrist, tmp_path, capsys) -> None:
    """`wristdyn identify LOG.csv -o DIR` reads a SimResult CSV, prints the report and writes it with two figures."""
    pytest.importorskip("matplotlib")
    from wristdyn.cli.commands import main

    true = with_values(default_hydraulics(), {"fluid.bulk_modulus": 1.1e9})
    run = simulate(wrist.with_payload(1.0), multisine(3), 1.2, hydraulics=true)
    path = run.to_csv(tmp_path / "run.csv")
    out = tmp_path / "out"
    assert main(["identify", str(path), "-o", str(out), "--what", "payload_mass", "bulk_modulus"]) == 0
    printed = capsys.readouterr().out
    assert {p.name for p in out.iterdir()} == {"identification.txt", "forces.png", "pressures.png"}
    report = (out / "identification.txt").read_text()
    assert report.strip() in printed
    rows = {
        line.split()[0]: float(line.split()[1]) for line in report.splitlines() if line.startswith(("payload", "fluid"))
    }
    assert rows["fluid.bulk_modulus"] == pytest.approx(1.1e9, rel=0.03)
    assert rows["payload.mass"] == pytest.approx(1.0, rel=0.25)


def test_identify_refuses_bad_arguments(wrist: wristdyn.Wrist) -> None:
    """identify() names a wrong wrist or log type, an empty what, and an item neither fit knows."""
    log = _tiny_log()
    with pytest.raises(ArgumentTypeError):
        wristdyn.identify("wrist", log)
    with pytest.raises(ArgumentTypeError):
        wristdyn.identify(wrist, {"t": [0.0]})
    with pytest.raises(UsageError):
        wristdyn.identify(wrist, log, what=())
    with pytest.raises(UnknownNameError):
        wristdyn.identify(wrist, log, what=("payload", "mass"))
    with pytest.raises(UsageError, match="options"):
        wristdyn.identify(wrist, log, what=("bulk_modulus",), options={"hydraulics": {}})

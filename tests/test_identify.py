"""Identification from logged data: the hydraulic fit (wristdyn.identify.hydraulic) and the identify() façade.

The logs are made by the simulator from a "true" wrist that differs from the nominal one, read through the
default encoders and the documented pressure transducers (0–25 MPa, 0.25 % FS as 2σ, 12 bit).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

import wristdyn
from wristdyn.errors import UnknownNameError, UsageError
from wristdyn.hydraulics import HydraulicParameters, default_hydraulics
from wristdyn.identify.hydraulic import (
    GROUPS,
    field_value,
    fit_hydraulic,
    parameter_names,
    replay,
    with_values,
)
from wristdyn.identify.log import Log
from wristdyn.identify.transducer import PressureTransducer, measured_log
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

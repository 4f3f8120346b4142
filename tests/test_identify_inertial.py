"""Tests of wristdyn.identification.inertial: the actuator-space regressor, friction columns, payload and friction fits.

The validation logs come from a "true" wrist the simulator runs: 2 kg at P and seal and motor friction changed from
the nominal circuit the fits start from (pitch F_c 150 → 200 N, b 1500 → 2200 N.s/m; swing F_c 150 → 120 N,
b 1500 → 1200 N.s/m; motor T_c 0.4 → 0.6 N.m, b 0.02 → 0.03 N.m.s/rad), an 8 s three-axis sine in closed loop.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from conftest import SEED

import wristdyn
from wristdyn.errors import UnknownNameError, UsageError
from wristdyn.hydraulics import HydraulicParameters, default_hydraulics
from wristdyn.identification import Log, fit_inertial, inertial, measured_forces
from wristdyn.sim.result import SimResult
from wristdyn.sim.simulation import simulate
from wristdyn.trajectory import Sine

PAYLOAD = 2.0
TRUE_FRICTION = {
    "pitch.coulomb_friction": 200.0,
    "pitch.viscous_friction": 2200.0,
    "swing.coulomb_friction": 120.0,
    "swing.viscous_friction": 1200.0,
    "motor.coulomb_friction": 0.6,
    "motor.viscous_friction": 0.03,
}


def true_hydraulics() -> HydraulicParameters:
    """The "real" circuit: the nominal one with the seal and motor friction of TRUE_FRICTION."""
    h = default_hydraulics()
    return dataclasses.replace(
        h,
        pitch_cylinder=dataclasses.replace(
            h.pitch_cylinder, coulomb_friction=200.0, static_friction=270.0, viscous_friction=2200.0
        ),
        swing_cylinder=dataclasses.replace(
            h.swing_cylinder, coulomb_friction=120.0, static_friction=190.0, viscous_friction=1200.0
        ),
        roll_motor=dataclasses.replace(h.roll_motor, coulomb_friction=0.6, viscous_friction=0.03),
    )


@pytest.fixture(scope="module")
def truth(wrist: wristdyn.Wrist) -> SimResult:
    """8 s of a three-axis sine on the true wrist (2 kg at P, changed friction), compiled engine."""
    ref = Sine(center=[0.05, -0.05, 0.0], amplitude=[0.4, 0.35, 2.0], frequency=[0.7, 1.1, 0.5], phase=[0.0, 1.0, 2.0])
    return simulate(wrist, ref, 8.0, hydraulics=true_hydraulics(), payload=PAYLOAD)


def sensed(result: SimResult, seed: int) -> Log:
    """The log real transducers would give.

    14-bit pitch and swing encoders with 5e-5 rad noise, a 16-bit roll encoder (the controller's defaults),
    pressures with 2e4 Pa noise quantised to 16 bits of 400 bar.
    """
    rng = np.random.default_rng(seed)
    clean = Log.from_result(result)
    step = 2.0 * np.pi / np.array([2**14, 2**14, 2**16])
    q = np.round(clean.q / step) * step + rng.normal(0.0, 1.0, clean.q.shape) * np.array([5e-5, 5e-5, 0.0])
    lsb = 400e5 / 2**16
    pressures = {k: np.round((v + rng.normal(0.0, 2e4, v.shape)) / lsb) * lsb for k, v in clean.pressures.items()}
    return dataclasses.replace(clean, q=q, pressures=pressures)


def test_regressor_times_parameters_is_actuator_forces(wrist: wristdyn.Wrist, rng: np.random.Generator) -> None:
    """Sᵀ·Y·π + known = Wrist.actuator_forces (cylinder bodies, armature) at random states, to 1e-9 relative."""
    n = 12
    q = np.column_stack([rng.uniform(-0.5, 0.5, n), rng.uniform(-0.4, 0.4, n), rng.uniform(-3.0, 3.0, n)])
    qd, qdd = rng.uniform(-1.5, 1.5, (n, 3)), rng.uniform(-5.0, 5.0, (n, 3))
    chambers = {k: np.full(n, 2e6) for k in ("pitch_a", "pitch_b", "swing_a", "swing_b", "motor_a", "motor_b")}
    log = Log(t=np.arange(n) * 1e-3, q=q, qd=qd, qdd=qdd, pressures=chambers, command=np.zeros((n, 3)))
    samples = inertial._samples(wrist, log, default_hydraulics())
    got = samples.known + np.einsum("nkp,p->nk", samples.rigid, inertial._nominal_parameters(wrist))
    for i in range(n):
        s = wrist.actuator_from_joint(q[i])
        sd = wrist.actuator_velocity_from_joint(q[i], qd[i])
        sdd = wrist.actuator_acceleration_from_joint(q[i], qd[i], qdd[i])
        expected = wrist.actuator_forces(s, sd, sdd)
        np.testing.assert_allclose(got[i], expected, rtol=1e-9, atol=1e-9 * np.abs(expected).max())


def test_friction_columns_are_the_friction_laws(rng: np.random.Generator) -> None:
    """Φ·θ + the known part equals Cylinder.friction and RotaryMotor.friction at the hydraulics' values (1e-12)."""
    h = true_hydraulics()
    n = 40
    sd = np.column_stack([rng.uniform(-0.05, 0.05, (n, 2)), rng.uniform(-3.0, 3.0, n)])
    pressures = {k: rng.uniform(1e5, 2e7, n) for k in ("pitch_a", "pitch_b", "swing_a", "swing_b")}
    samples = inertial._Samples(
        np.arange(n),
        np.zeros((n, 3)),
        sd,
        np.ones((n, 3)),
        np.zeros((n, 3)),
        np.zeros((n, 3, 0)),
        np.zeros((n, 3)),
        pressures,
    )
    for model in ("coulomb_viscous", "stribeck"):
        phi, known, names = inertial._friction_columns(samples, h, model)
        theta = []
        for name, _, k in names:
            part, field = name.split(".")
            element = h.roll_motor if part == "motor" else h.cylinders[k]
            theta.append(getattr(element, field))
        got = known + np.einsum("nkf,f->nk", phi, np.array(theta))
        np.testing.assert_allclose(got, inertial._nominal_friction(samples, h), rtol=1e-12, atol=1e-12)


def test_measured_forces_are_the_pressure_forces(truth: SimResult) -> None:
    """measured_forces = SimResult.actuator_force + the friction the record implies (the end stops idle), 1e-9."""
    h = true_hydraulics()
    forces = measured_forces(Log.from_result(truth), h)
    friction = np.array(
        [
            [
                h.pitch_cylinder.friction(v[0], truth.pressures["pitch_a"][i], truth.pressures["pitch_b"][i]),
                h.swing_cylinder.friction(v[1], truth.pressures["swing_a"][i], truth.pressures["swing_b"][i]),
                h.roll_motor.friction(v[2]),
            ]
            for i, v in enumerate(truth.sd)
        ]
    )
    np.testing.assert_allclose(forces, truth.actuator_force + friction, rtol=1e-9, atol=1e-9)


def _check_friction(fit: inertial.InertialFit, tolerance: float) -> None:
    for name, value in TRUE_FRICTION.items():
        assert fit.estimates[name].value == pytest.approx(value, rel=tolerance), name


def test_payload_and_friction_from_a_noise_free_log(wrist: wristdyn.Wrist, truth: SimResult) -> None:
    """Noise-free: the payload mass within 2 % (alone or with its centre, within 6 mm of P), friction 2 %.

    Measured: m 2.026 kg (at P) and 1.997 kg (with c, |c| = 4 mm along the roll axis), friction within 0.5 %.
    """
    log = Log.from_result(truth)
    fit = fit_inertial(wrist, log, hydraulics=default_hydraulics(), what=("payload_mass", "friction"))
    assert fit.estimates["payload.mass"].value == pytest.approx(PAYLOAD, rel=0.02)
    _check_friction(fit, 0.02)
    assert 1.0 < fit.condition_number < 1e3
    full = fit_inertial(wrist, log, hydraulics=default_hydraulics())
    assert full.estimates["payload.mass"].value == pytest.approx(PAYLOAD, rel=0.02)
    com = [full.estimates[f"payload.com_{a}"].value for a in "xyz"]
    assert np.linalg.norm(com) < 6e-3
    _check_friction(full, 0.02)
    assert full.estimates["payload.mass"].unit == "kg"
    assert 0.0 < full.estimates["payload.mass"].std_error < 0.05


@pytest.mark.parametrize("seed", [SEED, SEED + 1])
def test_payload_and_friction_from_a_noisy_quantised_log(wrist: wristdyn.Wrist, truth: SimResult, seed: int) -> None:
    """Encoder quantisation and noise, pressure noise and quantisation: the mass at P within 5 %, friction 6 %.

    Measured over six seeds: the mass at P −0.6 % to +4.0 %, every friction value within 4.6 % (the motor's viscous
    coefficient the worst), the mass's standard error 0.054 kg against a scatter of 0.036 kg; with the centre of
    mass fitted too, the mass (correlated with c along the roll axis,
    which only the inertial terms separate from it) +4 % to +8.4 %, tested within 10 %.
    """
    log = sensed(truth, seed)
    fit = fit_inertial(wrist, log, hydraulics=default_hydraulics(), what=("payload_mass", "friction"))
    mass = fit.estimates["payload.mass"]
    assert mass.value == pytest.approx(PAYLOAD, rel=0.05)
    assert abs(mass.value - PAYLOAD) < 3.0 * mass.std_error  # the standard error covers the noise (decorrelated)
    _check_friction(fit, 0.06)
    full = fit_inertial(wrist, log, hydraulics=default_hydraulics())
    assert full.estimates["payload.mass"].value == pytest.approx(PAYLOAD, rel=0.10)


def test_apply_gives_the_identified_wrist_and_circuit(wrist: wristdyn.Wrist, truth: SimResult) -> None:
    """apply(): a point mass at P + c on the roll link and the friction fields; the pair predicts the forces."""
    log = Log.from_result(truth)
    h = default_hydraulics()
    fit = fit_inertial(wrist, log, hydraulics=h)
    new_wrist, new_h = fit.apply(wrist, h)
    assert new_wrist.total_mass == pytest.approx(wrist.total_mass + fit.estimates["payload.mass"].value, rel=1e-12)
    assert new_h.pitch_cylinder.coulomb_friction == fit.estimates["pitch.coulomb_friction"].value
    assert new_h.roll_motor.viscous_friction == fit.estimates["motor.viscous_friction"].value
    assert new_h.pitch_cylinder.static_friction - new_h.pitch_cylinder.coulomb_friction == pytest.approx(70.0)
    refit = fit_inertial(new_wrist, log, hydraulics=new_h, what=("payload_mass",))
    assert abs(refit.estimates["payload.mass"].value) < 0.01
    measured, predicted = fit.measured(log), fit.predicted_forces(log)
    assert measured.shape == predicted.shape
    rms = np.sqrt(np.mean((predicted - measured) ** 2, axis=0))
    np.testing.assert_allclose(rms, fit.rms_residual, rtol=1e-9)
    assert np.all(rms < np.array([5.0, 5.0, 0.02]))


def test_base_parameters_fit_the_forces(wrist: wristdyn.Wrist, truth: SimResult) -> None:
    """The base-parameter fit predicts the forces as well as the payload fit and names what it cannot see.

    It refuses apply(): a base set does not determine the bodies.
    """
    log = Log.from_result(truth)
    h = default_hydraulics()
    base = fit_inertial(wrist, log, hydraulics=h, what=("base", "friction"))
    payload = fit_inertial(wrist, log, hydraulics=h)
    assert base.unidentifiable
    assert set(base.unidentifiable).isdisjoint(base.estimates)
    assert np.all(base.rms_residual <= payload.rms_residual * 1.05)
    assert base.condition_number > payload.condition_number
    _check_friction(base, 0.03)
    with pytest.raises(UsageError, match="base"):
        base.apply(wrist, h)


def test_fit_inertial_refuses_bad_requests(wrist: wristdyn.Wrist, truth: SimResult) -> None:
    """Unknown what or friction, two rigid-body choices at once and a log without chamber pressures are refused."""
    log = Log.from_result(truth)
    with pytest.raises(UnknownNameError, match="links"):
        fit_inertial(wrist, log, what=("links",))
    with pytest.raises(UsageError, match="at most one"):
        fit_inertial(wrist, log, what=("payload", "base"))
    with pytest.raises(UnknownNameError, match="lugre"):
        fit_inertial(wrist, log, friction="lugre")
    no_motor = dataclasses.replace(log, pressures={k: v for k, v in log.pressures.items() if "motor" not in k})
    with pytest.raises(UsageError, match="motor_a"):
        fit_inertial(wrist, no_motor)


def test_stribeck_fit_finds_the_breakaway_friction(wrist: wristdyn.Wrist, truth: SimResult) -> None:
    """friction="stribeck" also fits F_s: within 20 % (the hump sits below v_s = 10 mm/s, where rows are few).

    Measured on the noise-free log: pitch F_s 269.2 N (true 270), swing 156.9 N (true 190); the payload and the
    Coulomb and viscous values stay within 2 %.
    """
    fit = fit_inertial(wrist, Log.from_result(truth), hydraulics=default_hydraulics(), friction="stribeck")
    _check_friction(fit, 0.02)
    assert fit.estimates["payload.mass"].value == pytest.approx(PAYLOAD, rel=0.02)
    assert fit.estimates["pitch.static_friction"].value == pytest.approx(270.0, rel=0.2)
    assert fit.estimates["swing.static_friction"].value == pytest.approx(190.0, rel=0.2)
    assert fit.estimates["pitch.static_friction"].unit == "N"
    _, h = fit.apply(wrist, default_hydraulics())
    assert h.swing_cylinder.static_friction == pytest.approx(fit.estimates["swing.static_friction"].value)

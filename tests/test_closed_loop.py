"""The discrete closed loop of the linear model under the PID (wristdyn.analysis.closed_loop).

Validated against the nonlinear simulation (a reference step at the sample instants; a sine sweep
of the open and the closed loop), python-control (ZOH discretisation, stability margins) and brute
force (bandwidth). The circuit of the validation is the default one (seal friction, leakage) with
the zero-lapped valves' null centred in their edge rounding (``centred_null``): at the default
valve's corner the roll axis, which carries no static load, has no flow gain (a step there is not
linear at any amplitude); a small step keeps every axis inside the friction's viscous band.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import wristdyn
from wristdyn.analysis.closed_loop import ClosedLoopModel, StabilityMargins
from wristdyn.analysis.linearize import LinearModel, linearize
from wristdyn.analysis.valves import centred_null, scaled_controller
from wristdyn.control.controller import AngleSensors, PIDController, PIDGains
from wristdyn.errors import ParameterError, UsageError
from wristdyn.hydraulics import default_hydraulics
from wristdyn.trajectory import Hold, Sine, Step

Q_VALIDATION = np.zeros(3)
"""The validation pose [rad]."""
PAYLOAD = 10.0
"""The validation payload [kg]."""
REFERENCE_STEP = 1e-4
"""The reference step of the validation (i) [rad] (pitch/swing: < 1 mm/s, inside the seals' viscous band)."""
T_STEP = 0.01
"""The step's time [s]: from the tenth sample on, so the PID's first update (Δt = 0) sees no error."""


@pytest.fixture(scope="module")
def model(wrist: wristdyn.Wrist) -> LinearModel:
    """The linear model of the validation: 10 kg at q = 0, default circuit, valve nulls centred."""
    return linearize(wrist, Q_VALIDATION, payload=PAYLOAD, hydraulics=centred_null(default_hydraulics()))


@pytest.fixture(scope="module")
def loop(model: LinearModel) -> ClosedLoopModel:
    """Its closed loop under the default PID."""
    return model.closed_loop()


def _linear_run(loop: ClosedLoopModel, references: np.ndarray) -> np.ndarray:
    """The closed loop's angle outputs (n, 3) [rad] for reference rows (n, 3), from rest."""
    z = np.zeros(loop.A.shape[0])
    out = np.empty_like(references)
    for k, r in enumerate(references):
        w = np.concatenate([r, np.zeros(3)])
        out[k] = loop.C[0:3] @ z + loop.D[0:3] @ w
        z = loop.A @ z + loop.B @ w
    return out


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_reference_step_matches_the_nonlinear_loop(wrist: wristdyn.Wrist, loop: ClosedLoopModel, axis: int) -> None:
    """Validation (i): a 1e-4 rad reference step: simulate (ideal sensors) = the linear loop within 2 % of the peak.

    At every sample instant over 0.1 s, every axis; the default PID (its feedforward is 0 for a step).
    """
    dq = np.zeros(3)
    dq[axis] = REFERENCE_STEP
    result = wristdyn.simulate(
        wrist,
        Step(Q_VALIDATION, Q_VALIDATION + dq, T_STEP),
        0.1,
        hydraulics=centred_null(default_hydraulics()),
        payload=PAYLOAD,
        sensors=AngleSensors.ideal(),
        tolerance=1e-10,
        sample_rate=1000.0,
    )
    references = np.where((result.t >= T_STEP - 1e-12)[:, None], dq[None, :], 0.0)
    linear = _linear_run(loop, references)
    peak = np.max(np.abs(linear[:, axis]))
    assert peak > 0.1 * REFERENCE_STEP
    error = np.max(np.abs(result.q - Q_VALIDATION - linear), axis=0)
    assert np.all(error <= 0.02 * peak), (error / peak).tolist()


def test_discretisation_is_scipy_zero_order_hold(model: LinearModel, loop: ClosedLoopModel) -> None:
    """The plant block of A and B is scipy's cont2discrete(method='zoh') at the controller's period."""
    from scipy.signal import cont2discrete

    ad, bd, _, _, _ = cont2discrete((model.A, model.B, model.C, model.D), loop.dt, method="zoh")
    n = model.A.shape[0]
    lp = loop._loop
    np.testing.assert_allclose(lp.a0[:n, :n], ad, rtol=1e-9, atol=1e-9 * np.max(np.abs(ad)))
    np.testing.assert_allclose(lp.bu[:n], bd[:, 0:3], rtol=1e-9, atol=1e-9 * np.max(np.abs(bd[:, 0:3])))
    assert loop.dt == pytest.approx(1e-3)
    assert loop.A.shape == (n + 9, n + 9) and loop.B.shape == (n + 9, 6)
    assert loop.C.shape == (16, n + 9) and loop.D.shape == (16, 6)
    assert len(loop.state_names) == n + 9 and loop.output_names[:3] == ("alpha", "beta", "gamma")


def test_frequency_response_is_the_unit_circle_transfer(loop: ClosedLoopModel) -> None:
    """frequency_response(f) = C·(z − A)⁻¹·B + D at z = exp(j2πfT); tracking gain → 1 at low frequency."""
    f = np.array([0.05, 3.0, 40.0, 499.0])
    h = loop.frequency_response(f)
    assert h.shape == (16, 6, 4)
    z = np.exp(2j * np.pi * f[2] * loop.dt)
    direct = loop.C @ np.linalg.solve(z * np.eye(loop.A.shape[0]) - loop.A, loop.B) + loop.D
    # Round-off: cond(z·I − A) ≈ 2.3e9 at 40 Hz bounds either backward-stable solve at cond·eps ≈ 5e-7 of
    # max |H|; they agree to 1.6e-12 of it on the shipped wrist (1.0e-12 before its derived cylinder bodies).
    np.testing.assert_allclose(h[:, :, 2], direct, rtol=1e-10, atol=1e-11 * np.max(np.abs(direct)))
    np.testing.assert_allclose(np.diagonal(h[0:3, 0:3, 0]), np.ones(3), atol=0.02)
    with pytest.raises(ParameterError):
        loop.frequency_response([0.0])
    with pytest.raises(ParameterError):
        loop.frequency_response([501.0])


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_margins_agree_with_python_control(loop: ClosedLoopModel, axis: int) -> None:
    """Validation (iii): gain and phase margins and crossovers = python-control's stability_margins of L_i."""
    control = pytest.importorskip("control")
    a, b, c, d = loop.loop_state_space(axis)
    system = control.ss(a, b, c, d, loop.dt)
    omega = 2.0 * np.pi * np.geomspace(1e-2, loop.nyquist * (1.0 - 1e-6), 6000)
    gm, pm, _, w_pc, w_gc, _ = control.stability_margins(control.frd(system, omega))
    ours = loop.margins()
    assert isinstance(ours, StabilityMargins)
    assert ours.gain_margin_db[axis] == pytest.approx(20.0 * math.log10(gm), abs=0.01)
    assert ours.phase_margin_deg[axis] == pytest.approx(pm, abs=0.05)
    assert ours.gain_crossover_hz[axis] == pytest.approx(w_gc / (2.0 * np.pi), rel=1e-3)
    assert ours.phase_crossover_hz[axis] == pytest.approx(w_pc / (2.0 * np.pi), rel=1e-3)
    # the definition itself: |L| = 1 at the gain crossover, ∠L = −180° at the phase crossover
    at_gc = loop.loop_response(ours.gain_crossover_hz[axis], axis)[0]
    at_pc = loop.loop_response(ours.phase_crossover_hz[axis], axis)[0]
    assert abs(at_gc) == pytest.approx(1.0, abs=1e-8)
    assert at_pc.real < 0.0 and abs(at_pc.imag) < 1e-8 * abs(at_pc)


def test_loop_response_closes_to_the_closed_loop(loop: ClosedLoopModel) -> None:
    """Closing the broken loop (command = the PID's) gives the closed loop, and 1 + L_i is the return difference.

    A_i − B_i·C_i = A (r = 0), and 1 + L_i(z) = det(z·I − A)/det(z·I − A_i) at points of the unit circle.
    """
    f = np.array([0.7, 9.0, 60.0])
    z = np.exp(2j * np.pi * f * loop.dt)
    eye = np.eye(loop.A.shape[0])
    for axis in range(3):
        a, b, c, _ = loop.loop_state_space(axis)
        np.testing.assert_allclose(a - b @ c, loop.A, rtol=1e-12, atol=1e-12 * np.max(np.abs(loop.A)))
        ratio = [np.linalg.det(zk * eye - loop.A) / np.linalg.det(zk * eye - a) for zk in z]
        np.testing.assert_allclose(1.0 + loop.loop_response(f, axis), ratio, rtol=1e-7)
        assert abs(loop.loop_response(0.05, axis)[0]) > 10.0  # integral action: high gain at low frequency


def test_bandwidth_is_the_first_3db_drop(loop: ClosedLoopModel) -> None:
    """Validation (iii): bandwidth() against a brute-force search of |r_i → q_i| on a fine linear grid."""
    bw = loop.bandwidth()
    f = np.linspace(0.01, 50.0, 50001)
    h = np.abs(np.diagonal(loop.frequency_response(f)[0:3, 0:3], axis1=0, axis2=1)).T  # (3, n)
    level = np.abs(np.diagonal(loop.frequency_response([0.01])[0:3, 0:3, 0])) * 10.0 ** (-3.0 / 20.0)
    for axis in range(3):
        brute = f[np.argmax(h[axis] < level[axis])]
        assert bw[axis] == pytest.approx(brute, abs=2 * (f[1] - f[0]))


def test_closed_loop_checks_its_controller(model: LinearModel) -> None:
    """None is the default PIDController; a PIDController's gains and rate are used; anything else: UsageError."""
    default = model.closed_loop()
    explicit = model.closed_loop(PIDController(None))
    np.testing.assert_array_equal(default.A, explicit.A)
    slow = model.closed_loop(PIDController(None, sample_rate=500.0))
    assert slow.dt == pytest.approx(2e-3)
    assert not np.allclose(model.closed_loop(scaled_controller(PIDController(None), 0, 2.0)).A, default.A)
    for bad in ("pid", 1.0, PIDController(None, gains=[PIDGains(1.0)] * 2)):
        with pytest.raises(UsageError):
            model.closed_loop(bad)  # type: ignore[arg-type]
    with pytest.raises(UsageError):
        default.loop_response([1.0], 3)
    assert isinstance(wristdyn.ClosedLoopModel, type) and "StabilityMargins" in wristdyn.__all__


def test_default_loop_is_stable_with_margins(loop: ClosedLoopModel) -> None:
    """The default PID on the default wrist (10 kg, q = 0): stable, gain margin > 6 dB, phase margin > 30°."""
    assert loop.is_stable()
    assert np.max(np.abs(loop.poles())) < 1.0
    m = loop.margins()
    assert np.all(m.gain_margin_db > 6.0) and np.all(m.phase_margin_deg > 30.0)
    assert np.all(np.isfinite(loop.bandwidth())) and np.all(loop.bandwidth() > 0.1)


SWEEP_FREQUENCIES = (1.0, 3.0, 10.0, 30.0, 100.0)
"""The sine sweep's frequencies [Hz] (validation (ii), issue 13 item 4 (c))."""
SWEEP_AMPLITUDE = 1e-4
"""The sweep's amplitude: reference [rad] (closed loop), valve command [-] (open loop)."""
SETTLE = 1.0
"""Time left for the transient before the fit [s] (the slowest closed-loop mode: τ ≈ 0.7 s on the roll)."""


def _sine_fit(t: np.ndarray, y: np.ndarray, f: float) -> complex:
    """The phasor H of y ≈ a + b·t + Im(H·e^{j2πft}): least squares over the samples (whole periods) given."""
    w = 2.0 * np.pi * f
    basis = np.column_stack([np.ones_like(t), t - t.mean(), np.sin(w * t), np.cos(w * t)])
    coef, *_ = np.linalg.lstsq(basis, y, rcond=None)
    return complex(coef[2], coef[3])


def _sweep_window(f: float) -> tuple[float, int]:
    """(run duration [s], whole periods fitted) at frequency f [Hz]: the settling time, then ≥ 2 periods, ≥ 0.2 s."""
    periods = max(2, math.ceil(0.2 * f))
    return SETTLE + periods / f, periods


def _assert_close(measured: complex, model: complex, label: str) -> None:
    """Within 1 dB and 5° of the model."""
    ratio = measured / model
    assert abs(20.0 * math.log10(abs(ratio))) <= 1.0, f"{label}: {20.0 * math.log10(abs(ratio)):+.3f} dB"
    assert abs(math.degrees(np.angle(ratio))) <= 5.0, f"{label}: {math.degrees(np.angle(ratio)):+.2f} deg"


def test_sine_sweep_matches_the_closed_loop_response(wrist: wristdyn.Wrist, loop: ClosedLoopModel) -> None:
    """Validation (ii), closed loop: a 1e-4 rad reference sine through simulate = frequency_response r_i → q_i.

    Pitch and roll (the slowest and the fastest-resonating axes), 1–100 Hz, within 1 dB and 5°. The
    default PID without feedforward (the linear loop has none), ideal sensors; amplitude and phase by a
    least-squares fit of a sine (beside a constant and a trend) over whole periods after 1 s of settling,
    on the 1 kHz samples (the discrete loop's own instants).
    """
    for f in SWEEP_FREQUENCIES:
        duration, periods = _sweep_window(f)
        for axis in (0, 2):
            amplitude = np.zeros(3)
            amplitude[axis] = SWEEP_AMPLITUDE
            result = wristdyn.simulate(
                wrist,
                Sine(Q_VALIDATION, amplitude, f),
                duration,
                hydraulics=centred_null(default_hydraulics()),
                payload=PAYLOAD,
                controller=PIDController(None),
                sensors=AngleSensors.ideal(),
                tolerance=1e-9,
                sample_rate=1000.0,
            )
            fitted = result.t >= duration - periods / f - 1e-9
            measured = _sine_fit(result.t[fitted], result.q[fitted, axis] - Q_VALIDATION[axis], f) / SWEEP_AMPLITUDE
            _assert_close(measured, loop.frequency_response(f)[axis, axis, 0], f"axis {axis} at {f} Hz")


def test_sine_sweep_matches_the_open_loop_response(wrist: wristdyn.Wrist, model: LinearModel) -> None:
    """Validation (ii), open loop: a 1e-4 valve-command sine through simulate = LinearModel.frequency_response.

    u_pitch → p_pitch_a, u_swing → swing_force, u_roll → p_motor_a, 1–100 Hz, within 1 dB and 5°. The
    command is sampled at 1 kHz and held: the model's response is multiplied by the hold's
    (1 − e^{−jωT})/(jωT) (the held sine's fundamental); the output is recorded at 10 kHz, fitted over
    whole periods (which the hold's images at k·1 kHz ± f are orthogonal to).
    """
    period = 1e-3
    channels = ((0, "p_pitch_a"), (1, "swing_force"), (2, "p_motor_a"))
    for f in SWEEP_FREQUENCIES:
        duration, periods = _sweep_window(f)
        hold = (1.0 - np.exp(-2j * np.pi * f * period)) / (2j * np.pi * f * period)
        response = model.frequency_response(f)
        for axis, output in channels:
            du = np.zeros(3)
            du[axis] = SWEEP_AMPLITUDE
            result = wristdyn.simulate(
                wrist,
                Hold(Q_VALIDATION),
                duration,
                hydraulics=centred_null(default_hydraulics()),
                payload=PAYLOAD,
                valve_commands=lambda t, du=du, f=f: model.u0 + du * np.sin(2.0 * np.pi * f * t),
                sensors=AngleSensors.ideal(),
                tolerance=1e-9,
                sample_rate=10000.0,
            )
            y = result.actuator_force[:, 1] if output == "swing_force" else result.pressures[output.removeprefix("p_")]
            fitted = result.t >= duration - periods / f - 1e-9
            measured = _sine_fit(result.t[fitted], y[fitted], f) / SWEEP_AMPLITUDE
            expected = response[model.output_names.index(output), axis, 0] * hold
            _assert_close(measured, expected, f"{output} at {f} Hz")


def test_centred_null_moves_only_zero_lapped_servo_valves() -> None:
    """centred_null: lap −rounding/2 on zero-lapped servo valves, other valves and every other field unchanged."""
    import dataclasses

    from wristdyn.hydraulics import SolenoidValve

    h = default_hydraulics()
    centred = centred_null(h)
    for valve, moved in zip(h.valves, centred.valves, strict=True):
        assert moved.lap == pytest.approx(-0.5 * valve.opening_rounding)
        assert dataclasses.replace(moved, lap=0.0) == valve
    mixed = dataclasses.replace(
        h, roll_valve=SolenoidValve(), pitch_valve=dataclasses.replace(h.pitch_valve, lap=-0.02)
    )
    again = centred_null(mixed)
    assert again.roll_valve == mixed.roll_valve and again.pitch_valve == mixed.pitch_valve
    assert again.swing_valve.lap == pytest.approx(-0.5 * h.swing_valve.opening_rounding)


def test_achievable_gain_is_where_a_margin_binds(model: LinearModel) -> None:
    """achievable(): both margins hold at the gain scale returned, 3 % more gain breaks one; its bandwidth."""
    from wristdyn.analysis.valves import GAIN_MARGIN_DB, PHASE_MARGIN_DEG, achievable

    pid = PIDController(None)
    for axis in range(3):
        scale, bandwidth, crossover = achievable(model, pid, axis)
        at = model.closed_loop(scaled_controller(pid, axis, scale))
        above = model.closed_loop(scaled_controller(pid, axis, 1.03 * scale))
        assert at.is_stable() and at.margins().meets(GAIN_MARGIN_DB, PHASE_MARGIN_DEG)[axis]
        assert not (above.is_stable() and above.margins().meets(GAIN_MARGIN_DB, PHASE_MARGIN_DEG)[axis])
        assert bandwidth == pytest.approx(at.bandwidth()[axis], rel=1e-9)
        m = at.margins()
        assert crossover in (pytest.approx(m.gain_crossover_hz[axis]), pytest.approx(m.phase_crossover_hz[axis]))


def test_valve_limit_answers_with_the_ten_percent_rule(wrist: wristdyn.Wrist) -> None:
    """valve_limit at 10 kg, q = 0: faster valves never lower the achievable bandwidth; 'limited' is the 10 % rule.

    The sufficient valve bandwidth is the first scanned one within 10 % of the fastest's achievable bandwidth.
    """
    from wristdyn.analysis.valves import GROWTH, valve_limit

    answer = valve_limit(wrist, Q_VALIDATION, payload=PAYLOAD, factors=(1.0, 2.0, 5.0, 10.0))
    bw = answer.bandwidth
    assert bw.shape == (4, 3) and np.all(np.isfinite(bw))
    assert np.all(np.diff(bw, axis=0) >= -1e-6 * bw[:-1])
    np.testing.assert_array_equal(answer.limited, bw[-1] > (1.0 + GROWTH) * bw[0])
    for axis in range(3):
        first = next(k for k in range(4) if bw[-1, axis] <= (1.0 + GROWTH) * bw[k, axis])
        assert answer.sufficient_bandwidth[axis] == pytest.approx(60.0 * answer.factors[first])
        assert (
            answer.limit[axis] == "valve" if answer.limited[axis] else answer.limit[axis] in ("hydraulics", "sampling")
        )
    sentence = answer.sentence()
    assert sentence.startswith("the 60 Hz valves ") and f"{bw[0, 0]:.1f} -> {bw[-1, 0]:.1f} Hz" in sentence
    with pytest.raises(ParameterError):
        valve_limit(wrist, Q_VALIDATION, factors=(2.0, 1.0))
    with pytest.raises(UsageError):
        valve_limit(wrist, Q_VALIDATION, controller="pid")  # type: ignore[arg-type]


def test_valve_limit_tells_sampling_from_hydraulics(wrist: wristdyn.Wrist) -> None:
    """What limits beyond the valves: the hydraulics with the PID at 1 kHz, the sampling with the PID at 100 Hz.

    At 100 Hz the same gains sampled 10x faster raise the achievable bandwidth by more than 10 % (the hold's
    delay binds); at 1 kHz they do not. 'limit' is 'valve' where the valves limit, else 'beyond'.
    """
    from wristdyn.analysis.valves import valve_limit

    for rate, cause in ((1000.0, "hydraulics"), (100.0, "sampling")):
        answer = valve_limit(
            wrist, Q_VALIDATION, payload=PAYLOAD, controller=PIDController(None, sample_rate=rate), factors=(1.0, 10.0)
        )
        assert answer.beyond == (cause,) * 3, (rate, answer.beyond)
        assert answer.limit == tuple("valve" if answer.limited[i] else cause for i in range(3))
        assert answer.sentence().endswith(f"then limited by the {cause}") == bool(np.any(answer.limited))


def test_valve_sentence_names_the_limited_loops_in_plain_words() -> None:
    """The sentence lists the limited loops as words ("pitch loop", "pitch and swing loops", "a, b and c loops")."""
    from wristdyn.analysis.valves import _loops

    assert _loops(["roll"]) == "roll loop"
    assert _loops(["pitch", "swing"]) == "pitch and swing loops"
    assert _loops(["pitch", "swing", "roll"]) == "pitch, swing and roll loops"

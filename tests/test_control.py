"""Properties of the angle sensors and joint controllers (wristdyn.control.controller)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from wristdyn.control.controller import (
    DEFAULT_GAINS,
    IDEAL_SENSOR,
    PITCH_SENSOR,
    ROLL_SENSOR,
    SWING_SENSOR,
    AngleSensors,
    Controller,
    PIDController,
    PIDGains,
    SensorParameters,
)
from wristdyn.errors import ArgumentTypeError, InputShapeError, OutOfRangeError, ParameterError, UsageError
from wristdyn.hydraulics import default_hydraulics
from wristdyn.trajectory import Hold, MinimumJerk, ReferenceSample, Sine, Trajectory

RATE = 1000.0  # [Hz]
DT = 1.0 / RATE  # [s]


@pytest.fixture(scope="module")
def hydraulics():
    """The default hydraulic circuit."""
    return default_hydraulics()


def simulate(
    controller,
    c: np.ndarray,
    reference: Trajectory,
    duration: float,
    *,
    q0: np.ndarray | None = None,
    disturbance: np.ndarray | None = None,
    sensors: AngleSensors | None = None,
    blocked_until: float = -1.0,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pure-integrator plant q̇ = c·u + d, explicit Euler at the controller rate.

    The plant is held still (an end stop) while t < blocked_until.

    Returns:
        (times (n,), q (n, 3), u (n, 3)): the state at each instant and the command computed there.
    """
    dt = 1.0 / controller.sample_rate
    n = round(duration / dt) + 1
    q = np.zeros(3) if q0 is None else np.array(q0, dtype=float)
    d = np.zeros(3) if disturbance is None else disturbance
    measure = (lambda t, x: x) if sensors is None else sensors.measure
    controller.reset(0.0, measure(0.0, q))
    times, qs, us = np.arange(n) * dt, np.empty((n, 3)), np.empty((n, 3))
    for k, t in enumerate(times):
        u = controller.update(t, measure(t, q), reference.sample(t))  # at t = 0: the sample taken for reset
        qs[k], us[k] = q, u
        if t >= blocked_until:
            q = q + dt * (c * u + d)
    return times, qs, us


# --- sensors -------------------------------------------------------------------------------
def test_default_sensor_parameters():
    """Defaults: 14-bit pitch and swing encoders with 5e-5 rad noise, a noiseless 16-bit roll encoder, all 1 kHz."""
    for p in (PITCH_SENSOR, SWING_SENSOR, SensorParameters()):
        assert p.resolution == pytest.approx(2 * math.pi / 2**14, rel=1e-15)
        assert p.noise_std == 5e-5 and p.sample_rate == 1000.0
    assert ROLL_SENSOR.resolution == pytest.approx(2 * math.pi / 2**16, rel=1e-15)
    assert ROLL_SENSOR.noise_std == 0.0 and ROLL_SENSOR.sample_rate == 1000.0
    assert AngleSensors().params == (PITCH_SENSOR, SWING_SENSOR, ROLL_SENSOR)


def test_quantisation_error_is_at_most_half_a_step(rng):
    """With zero noise a measurement is a multiple of the resolution within resolution/2 of the true angle."""
    p14 = replace(PITCH_SENSOR, noise_std=0.0)
    sensors = AngleSensors((p14, p14, ROLL_SENSOR))
    res = np.array([p14.resolution, p14.resolution, ROLL_SENSOR.resolution])
    for k in range(2000):
        q = rng.uniform(-3.0, 3.0, 3)
        y = sensors.measure(k * DT, q)
        assert np.all(np.abs(y - q) <= res / 2 * (1 + 1e-9))
        np.testing.assert_allclose(y / res, np.round(y / res), rtol=0, atol=1e-6)
    quantised = sensors.measure(2000 * DT, np.array([res[0] * 0.49, res[1] * 0.51, 0.0]))
    np.testing.assert_allclose(quantised, [0.0, res[1], 0.0], rtol=0, atol=1e-15)


def test_noise_standard_deviation_matches_within_10_percent():
    """Over 20000 samples the noise on the default pitch channel has std 5e-5 rad within 10 % and zero mean."""
    sensors = AngleSensors(seed=3)
    q = np.array([0.123, -0.2, 0.4])
    res = PITCH_SENSOR.resolution
    n = 20000
    noise = np.empty((n, 2))
    for k in range(n):
        y = sensors.measure(k * DT, q)
        noise[k] = y[:2] - np.round(q[:2] / res) * res
    std = noise.std(axis=0)
    np.testing.assert_allclose(std, 5e-5, rtol=0.10)
    assert np.all(np.abs(noise.mean(axis=0)) < 4 * 5e-5 / math.sqrt(n))
    assert abs(np.corrcoef(noise[:, 0], noise[:, 1])[0, 1]) < 0.05


def test_same_seed_same_sequence_different_seed_different():
    """Same seed and calls give identical measurements, another seed different ones, reset() restarts the stream."""

    def run(sensors: AngleSensors) -> np.ndarray:
        return np.array([sensors.measure(k * DT, np.array([0.1, 0.2, 0.3]) * k * DT) for k in range(200)])

    a, b, c = AngleSensors(seed=11), AngleSensors(seed=11), AngleSensors(seed=12)
    first = run(a)
    np.testing.assert_array_equal(first, run(b))
    assert np.max(np.abs(first[:, :2] - run(c)[:, :2])) > 1e-5
    a.reset()
    np.testing.assert_array_equal(run(a), first)


def test_sample_and_hold_at_250_hz():
    """A 250 Hz channel samples at t = 0, 4 ms, 8 ms, ... and holds the value (noise included) in between."""
    slow = SensorParameters(resolution=0.0, noise_std=0.0, sample_rate=250.0)
    noisy = SensorParameters(resolution=0.0, noise_std=1e-3, sample_rate=250.0)
    sensors = AngleSensors((slow, noisy, IDEAL_SENSOR), seed=5)
    ys = np.array([sensors.measure(k / 1000.0, np.array([k / 1000.0, 0.0, k / 1000.0])) for k in range(41)])
    k = np.arange(41)
    np.testing.assert_allclose(ys[:, 0], 4 * (k // 4) / 1000.0, rtol=0, atol=1e-15)
    np.testing.assert_allclose(ys[:, 2], k / 1000.0, rtol=0, atol=0)  # the ideal channel follows every call
    held = ys[:, 1].reshape(-1)[:40].reshape(10, 4)
    assert np.all(held == held[:, :1]) and len(np.unique(held[:, 0])) == 10
    # Calls in between instants and repeated calls at one time do not sample or draw noise.
    again = AngleSensors((slow, noisy, IDEAL_SENSOR), seed=5)
    ys2 = [again.measure(t, np.array([t, 0.0, t])) for t in (0.0, 0.0, 0.0013, 0.004, 0.0041, 0.008)]
    np.testing.assert_allclose([y[1] for y in ys2], ys[[0, 0, 0, 4, 4, 8], 1], rtol=0, atol=0)


def test_ideal_sensors_return_the_true_angles(rng):
    """AngleSensors.ideal() returns q exactly at any call times."""
    sensors = AngleSensors.ideal()
    for t in np.sort(rng.uniform(0.0, 1.0, 50)):
        q = rng.normal(size=3)
        np.testing.assert_array_equal(sensors.measure(t, q), q)


def test_sensor_input_validation():
    """Bad sensor parameters or inputs raise ParameterError or a misuse error naming the field; OutOfRangeError.

    Going back in time is an OutOfRangeError.

    A wrong tuple of parameters is a UsageError, a q of the wrong shape an InputShapeError.
    """
    cases = [
        (lambda: SensorParameters(resolution=-1e-4), "SensorParameters.resolution", ParameterError),
        (lambda: SensorParameters(noise_std=math.nan), "SensorParameters.noise_std", ParameterError),
        (lambda: SensorParameters(sample_rate=0.0), "SensorParameters.sample_rate", ParameterError),
        (lambda: SensorParameters.encoder(0), "bits", ParameterError),
        (lambda: AngleSensors((PITCH_SENSOR, SWING_SENSOR)), "params", UsageError),  # type: ignore[arg-type]
        (lambda: AngleSensors(seed=-1), "seed", ParameterError),
        (lambda: AngleSensors().measure(0.0, [0.0, 0.0]), "q", InputShapeError),
        (lambda: AngleSensors().measure(0.0, [0.0, math.inf, 0.0]), "q", ParameterError),
        (lambda: AngleSensors().measure(math.nan, [0.0, 0.0, 0.0]), "t", ParameterError),
    ]
    for make, field, cls in cases:
        with pytest.raises(cls) as info:
            make()
        assert info.value.field == field
    sensors = AngleSensors()
    sensors.measure(0.01, np.zeros(3))
    with pytest.raises(OutOfRangeError) as err:
        sensors.measure(0.005, np.zeros(3))
    assert err.value.name == "t"


# --- PID: closed loop on an integrator --------------------------------------------------------
def test_proportional_time_constant_is_one_over_c_kp(wrist):
    """With ki = kd = 0 a step on q̇ = c·u decays with time constant 1/(c·kp) within 10 %, on every axis."""
    c = np.array([10.0, 5.0, 100.0])
    kp = np.array([2.0, 3.0, 0.1])
    gains = [PIDGains(kp=float(k), ki=0.0, kd=0.0) for k in kp]
    step = np.array([0.1, -0.05, 0.3])
    times, q, u = simulate(PIDController(wrist, gains=gains), c, Hold(step), 0.5)
    assert np.max(np.abs(u)) < 1.0  # linear: never saturated
    for i in range(3):
        error = np.abs(step[i] - q[:, i]) / abs(step[i])
        k = int(np.argmax(error <= math.exp(-1.0)))
        frac = (error[k - 1] - math.exp(-1.0)) / (error[k - 1] - error[k])
        tau = times[k - 1] + frac * DT
        assert tau == pytest.approx(1.0 / (c[i] * kp[i]), rel=0.10), f"axis {i}"


def test_integral_removes_steady_state_error(wrist):
    """With a constant disturbance rate, the default PID settles with no steady error where P alone keeps −d/(c·kp)."""
    c = np.array([6.7, 5.0, 157.0])
    d = np.array([0.05, -0.04, 0.5])
    target = np.array([0.2, -0.1, 0.5])
    _, q, _ = simulate(PIDController(wrist), c, Hold(target), 4.0, disturbance=d)
    np.testing.assert_allclose(q[-1], target, rtol=0, atol=1e-6)
    p_only = [replace(g, ki=0.0) for g in DEFAULT_GAINS]
    _, q_p, _ = simulate(PIDController(wrist, gains=p_only), c, Hold(target), 4.0, disturbance=d)
    kp = np.array([g.kp for g in DEFAULT_GAINS])
    np.testing.assert_allclose(q_p[-1] - target, d / (c * kp), rtol=1e-3)


def test_anti_windup_bounds_the_recovery_overshoot(wrist):
    """Blocked at an end stop for 2 s while saturated, the integrator does not wind up and the overshoot stays small."""
    gains = PIDGains(kp=5.0, ki=20.0, kd=0.0, output_limit=0.5)
    c = np.full(3, 5.0)
    target = np.full(3, 0.2)
    controller = PIDController(wrist, gains=gains)
    times, q, u = simulate(controller, c, Hold(target), 4.0, blocked_until=2.0)
    blocked = times < 2.0
    np.testing.assert_allclose(u[blocked], 0.5, rtol=0, atol=0)  # saturated the whole time
    overshoot = np.max(q[~blocked] - target, axis=0) / target
    assert np.all(overshoot < 0.05), overshoot
    np.testing.assert_allclose(q[-1], target, rtol=0, atol=1e-4)

    # The same loop with a naive (always integrating) PI overshoots by far: the scenario detects wind-up.
    qn, integral = np.zeros(3), np.zeros(3)
    peak = np.zeros(3)
    for t in times:
        e = target - qn
        integral = integral + e * DT
        un = np.clip(gains.kp * e + gains.ki * integral, -0.5, 0.5)
        if t >= 2.0:
            qn = qn + DT * c * un
        peak = np.maximum(peak, qn)
    assert np.all((peak - target) / target > 0.5)


def test_output_always_within_the_limit(wrist, hydraulics, rng):
    """Commands never leave ±output_limit for random gains, measurements, references and saturating feedforward."""
    for trial in range(8):
        limit = float(rng.uniform(0.05, 1.0))
        gains = [
            PIDGains(kp=float(rng.uniform(0, 50)), ki=float(rng.uniform(0, 200)), kd=float(rng.uniform(0, 1)),
                     derivative_filter=float(rng.uniform(5, 400)), output_limit=limit)
            for _ in range(3)
        ]  # fmt: skip
        controller = PIDController(wrist, hydraulics, gains=gains, feedforward=bool(trial % 2))
        reference = Sine([0.0, 0.0, 0.0], [0.6, 0.5, 3.0], [3.0, 2.0, 40.0])
        for k in range(300):
            t = k * DT
            u = controller.update(t, rng.uniform(-1.0, 1.0, 3), reference.sample(t))
            assert np.all(np.abs(u) <= limit), (trial, k, u)
            np.testing.assert_array_equal(controller.last_command, u)


# --- PID: structure ----------------------------------------------------------------------------
def test_positive_error_gives_positive_command(wrist):
    """Sign convention: a reference above the measurement commands a positive opening on every axis, and vice versa."""
    controller = PIDController(wrist)
    ref = ReferenceSample(np.array([0.05, 0.05, 0.05]), np.zeros(3), np.zeros(3))
    first = controller.update(0.0, np.zeros(3), ref)
    assert np.all(first > 0.0)
    # The first sample is the proportional term alone: kp·e with the default kp = 7.5, 10, 0.25.
    np.testing.assert_allclose(first, [7.5 * 0.05, 10.0 * 0.05, 0.25 * 0.05], rtol=1e-12)
    controller.reset(0.0, np.zeros(3))
    second = controller.update(0.0, np.full(3, 0.1), ref)
    assert np.all(second < 0.0)
    np.testing.assert_allclose(second, [-7.5 * 0.05, -10.0 * 0.05, -0.25 * 0.05], rtol=1e-12)


def test_derivative_acts_on_filtered_measurement(wrist):
    """A reference step gives no derivative kick (u = kp·e); a measured ramp v gives u = −kd·v·(1 − exp(−2π·f·t))."""
    gains = PIDGains(kp=3.0, ki=0.0, kd=0.5, derivative_filter=20.0)
    controller = PIDController(wrist, gains=gains)
    controller.reset(0.0, np.zeros(3))
    for k in range(5):
        ref = ReferenceSample(np.full(3, 0.1 if k >= 2 else 0.0), np.zeros(3), np.zeros(3))
        np.testing.assert_allclose(controller.update(k * DT, np.zeros(3), ref), 3.0 * ref.q, rtol=0, atol=1e-15)
    v = np.array([0.2, -0.1, 0.05])
    ramp = PIDController(wrist, gains=replace(gains, kp=0.0))
    ramp.reset(0.0, np.zeros(3))
    for k in range(1, 200):
        t = k * DT
        u = ramp.update(t, v * t, ReferenceSample(v * t, v, np.zeros(3)))
        expected = -0.5 * v * (1.0 - math.exp(-2 * math.pi * 20.0 * t))
        np.testing.assert_allclose(u, expected, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(ramp.measured_rate, v, rtol=1e-9)


def test_reset_restores_a_fresh_controller(wrist, rng):
    """After reset() the controller repeats exactly the outputs of a fresh one (integrator, filter, command cleared)."""
    measurements = rng.uniform(-0.2, 0.2, (100, 3))
    reference = MinimumJerk(np.zeros(3), [0.3, -0.2, 1.0], 0.0, 0.05)

    def run(ctrl: PIDController) -> np.ndarray:
        ctrl.reset(0.0, measurements[0])
        return np.array([ctrl.update(k * DT, m, reference.sample(k * DT)) for k, m in enumerate(measurements)])

    used = PIDController(wrist)
    first = run(used)
    assert np.any(used.integral != 0.0) and np.any(used.last_command != 0.0)
    used.reset(0.0, np.zeros(3))
    np.testing.assert_array_equal(used.integral, 0.0)
    np.testing.assert_array_equal(used.last_command, 0.0)
    np.testing.assert_array_equal(run(used), first)
    np.testing.assert_array_equal(run(PIDController(wrist)), first)
    auto = PIDController(wrist)  # no reset: the first update resets at its own time
    np.testing.assert_array_equal(auto.update(0.0, measurements[0], reference.sample(0.0)), first[0])


def test_initial_command_gives_a_bumpless_start(wrist):
    """reset(initial_command=u0): with zero error the commands stay at u0 (integral or, with ki = 0, bias), clipped."""
    gains = (PIDGains(kp=5.0, ki=10.0), PIDGains(kp=5.0, ki=0.0), PIDGains(kp=5.0, ki=10.0, output_limit=0.2))
    controller = PIDController(wrist, gains=gains)
    q = np.array([0.1, -0.1, 0.2])
    controller.reset(0.0, q, initial_command=np.array([0.03, -0.02, 0.5]))
    expected = np.array([0.03, -0.02, 0.2])
    np.testing.assert_allclose(controller.last_command, expected, rtol=0, atol=1e-15)
    ref = Hold(q).sample(0.0)
    for k in range(20):
        np.testing.assert_allclose(controller.update(k * DT, q, ref), expected, rtol=0, atol=1e-15)
    np.testing.assert_allclose(controller.integral, [0.003, 0.0, 0.02], rtol=1e-12)
    controller.reset(0.0, q)
    np.testing.assert_array_equal(controller.update(0.0, q, ref), np.zeros(3))
    with pytest.raises(ParameterError) as info:
        controller.reset(0.0, q, initial_command=np.array([0.0, math.nan, 0.0]))
    assert info.value.field == "initial_command"


def test_default_gains_give_a_5_to_10_hz_loop(wrist, hydraulics):
    """The default kp·c (c from the default valves and linkage ratios) is a 5–10 Hz loop on every axis."""
    d, _ = wrist.actuator_ratio(wrist.actuator_from_joint(np.zeros(3)))
    # Secant of the no-load speed-to-command map between two speeds with openings of a few percent:
    # the small-signal velocity gain, free of the spool's edge-rounding offset at null.
    speeds = (0.02, 0.02, 2.0)  # [m/s], [m/s], [rad/s]
    for i, (gains, v) in enumerate(zip(DEFAULT_GAINS, speeds, strict=True)):
        ff = hydraulics.feedforward_command
        c_extend = d[i] * v / (ff(i, 0.0, 2 * v) - ff(i, 0.0, v))
        c_retract = d[i] * v / (ff(i, 0.0, -v) - ff(i, 0.0, -2 * v))
        assert 0.02 < ff(i, 0.0, 2 * v) < 0.2  # a few percent opening: the linear range
        bandwidth = 0.5 * (c_extend + c_retract) * gains.kp / (2 * math.pi)
        assert 5.0 <= bandwidth <= 10.0, (i, bandwidth)
        assert gains.ki < 5 * gains.kp and gains.kd * 0.5 * (c_extend + c_retract) < 0.2


def test_tracks_a_move_with_default_sensors(wrist):
    """Default gains and encoders on q̇ = c·u lag a move by less than v_max/(c·kp) and settle within 2 encoder steps."""
    c = np.array([6.7, 5.0, 157.0])
    target = np.array([0.4, -0.3, 2.0])
    reference = MinimumJerk(np.zeros(3), target, t0=0.1, duration=1.0)
    _, q, _ = simulate(PIDController(wrist), c, reference, 3.0, sensors=AngleSensors(seed=1))
    res = np.array([PITCH_SENSOR.resolution, SWING_SENSOR.resolution, ROLL_SENSOR.resolution])
    assert np.all(np.abs(q[-1] - target) < 2 * res)
    lag = np.max(np.abs(q - reference.positions(np.arange(len(q)) * DT)), axis=0)
    kp = np.array([g.kp for g in DEFAULT_GAINS])
    assert np.all(lag < 1.875 * np.abs(target) / (c * kp)), lag  # the velocity error of a type-1 loop


# --- feedforward ----------------------------------------------------------------------------------
def test_feedforward_is_zero_for_a_held_reference(wrist, hydraulics, rng):
    """With q̇ = q̈ = 0 the feedforward is exactly zero (a closed valve holds the load), so u is the PID's alone."""
    with_ff = PIDController(wrist, hydraulics, feedforward=True)
    without = PIDController(wrist)
    for k in range(10):
        q = rng.uniform(wrist.lower_limits[:2] * 0.9, wrist.upper_limits[:2] * 0.9)
        q = np.append(q, rng.uniform(-3, 3))
        ref = Hold(q).sample(0.0)
        np.testing.assert_array_equal(with_ff.feedforward_command(ref), np.zeros(3))
        y = q + rng.normal(0, 0.01, 3)
        np.testing.assert_array_equal(with_ff.update(k * DT, y, ref), without.update(k * DT, y, ref))
        np.testing.assert_array_equal(with_ff.last_feedforward, np.zeros(3))


@pytest.mark.parametrize("direction", [1.0, -1.0])
def test_feedforward_has_the_sign_of_the_reference_velocity(wrist, hydraulics, direction):
    """Mid-move, u_ff has the sign of q̇ on every axis, equals feedforward_command of the actuator-space forces."""
    qa = np.array([-0.3, -0.25, -1.0])
    qb = -qa
    start, end = (qa, qb) if direction > 0 else (qb, qa)
    reference = MinimumJerk(start, end, t0=0.0, duration=1.0)
    controller = PIDController(wrist, hydraulics, feedforward=True)
    for t in (0.3, 0.5, 0.7):
        ref = reference.sample(t)
        u_ff = controller.feedforward_command(ref)
        assert np.all(np.sign(u_ff) == np.sign(ref.qd)) and np.all(np.abs(u_ff) > 1e-3), u_ff
        s = wrist.actuator_from_joint(ref.q, clip=True)
        sd = wrist.actuator_velocity_from_joint(ref.q, ref.qd)
        sdd = wrist.actuator_acceleration_from_joint(ref.q, ref.qd, ref.qdd)
        forces = wrist.actuator_forces(s, sd, sdd)
        expected = [hydraulics.feedforward_command(i, forces[i], sd[i]) for i in range(3)]
        np.testing.assert_allclose(u_ff, expected, rtol=1e-12, atol=1e-15)
        controller.reset(t, ref.q)
        np.testing.assert_allclose(controller.update(t, ref.q, ref), u_ff, rtol=0, atol=1e-15)  # zero error


def test_feedforward_clips_references_beyond_the_limits(wrist, hydraulics):
    """A reference beyond a joint limit raises nothing; the clipped axis gets no feedforward, the others keep theirs."""
    controller = PIDController(wrist, hydraulics, feedforward=True)
    ref = ReferenceSample(np.array([0.8, 0.1, 0.0]), np.array([0.5, 0.5, 0.5]), np.zeros(3))
    u_ff = controller.feedforward_command(ref)
    assert u_ff[0] == 0.0 and u_ff[1] > 0.0 and u_ff[2] > 0.0


# --- protocol and validation --------------------------------------------------------------------------
def test_user_class_satisfies_the_controller_protocol(wrist):
    """A user class with sample_rate, reset and update is a Controller; one missing update is not."""

    class Bang:
        sample_rate = 200.0

        def reset(self, t: float, q_measured: np.ndarray) -> None:
            self.started = t

        def update(self, t: float, q_measured: np.ndarray, reference: ReferenceSample) -> np.ndarray:
            return np.sign(reference.q - q_measured)

    class Incomplete:
        sample_rate = 200.0

        def reset(self, t: float, q_measured: np.ndarray) -> None:
            pass

    user: Controller = Bang()  # also a static (mypy) check of the protocol
    assert isinstance(user, Controller)
    assert isinstance(PIDController(wrist), Controller)
    assert not isinstance(Incomplete(), Controller)
    _, q, _ = simulate(user, np.full(3, 1.0), Hold(np.full(3, 0.1)), 0.5)
    assert user.sample_rate == 200.0 and np.all(np.abs(q[-1] - 0.1) <= 1.0 / 200.0 + 1e-12)


def test_pid_validation_names_the_field(wrist):
    """Bad gains, output limit or rate raise ParameterError, misuse a UsageError subclass, each naming the field.

    Misuse: wrong gains, feedforward without hydraulics or wrist (UsageError), a q of the wrong shape
    (InputShapeError), a reference that is not a ReferenceSample (ArgumentTypeError).
    """
    cases = [
        (lambda: PIDGains(kp=-1.0), "PIDGains.kp", ParameterError),
        (lambda: PIDGains(kp=1.0, ki=math.nan), "PIDGains.ki", ParameterError),
        (lambda: PIDGains(kp=1.0, kd=math.inf), "PIDGains.kd", ParameterError),
        (lambda: PIDGains(kp=1.0, derivative_filter=0.0), "PIDGains.derivative_filter", ParameterError),
        (lambda: PIDGains(kp=1.0, output_limit=0.0), "PIDGains.output_limit", ParameterError),
        (lambda: PIDGains(kp=1.0, output_limit=1.5), "PIDGains.output_limit", ParameterError),
        (lambda: PIDController(wrist, sample_rate=0.0), "sample_rate", ParameterError),
        (lambda: PIDController(wrist, sample_rate=math.nan), "sample_rate", ParameterError),
        (lambda: PIDController(wrist, gains=[DEFAULT_GAINS[0]] * 2), "gains", UsageError),
        (lambda: PIDController(wrist, feedforward=True), "hydraulics", UsageError),
        (lambda: PIDController(None, default_hydraulics(), feedforward=True), "wrist", UsageError),
        (
            lambda: PIDController(wrist).update(0.0, [0.0, 0.0], Hold(np.zeros(3)).sample(0.0)),
            "q_measured",
            InputShapeError,
        ),
        (
            lambda: PIDController(wrist).update(0.0, np.zeros(3), np.zeros(3)),  # type: ignore[arg-type]
            "reference",
            ArgumentTypeError,
        ),
        (
            lambda: PIDController(wrist).update(math.inf, np.zeros(3), Hold(np.zeros(3)).sample(0.0)),
            "t",
            ParameterError,
        ),
    ]
    for make, field, cls in cases:
        with pytest.raises(cls) as info:
            make()
        assert info.value.field == field
    controller = PIDController(wrist)
    controller.reset(1.0, np.zeros(3))
    with pytest.raises(OutOfRangeError):
        controller.update(0.5, np.zeros(3), Hold(np.zeros(3)).sample(0.5))

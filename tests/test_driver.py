"""The compiled driver (wristdyn.sim.driver): a Python controller and sensors, the plant compiled between samples."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
import pytest

import wristdyn
from wristdyn.control.controller import AngleSensors, PIDController, SensorParameters
from wristdyn.errors import SimulationError
from wristdyn.sim import compiled
from wristdyn.sim.driver import ENGINE_NAME
from wristdyn.sim.result import SimResult
from wristdyn.sim.simulation import simulate
from wristdyn.trajectory import Hold, ReferenceSample, Sine

pytestmark = pytest.mark.nojit  # also run as plain Python by `make nojit` (NUMBA_DISABLE_JIT=1)

Q_ATOL = 1e-7
"""Joint-angle agreement [rad] of a driver run with the Python engine's and the compiled engine's."""
COMMAND_ATOL = 1e-6
"""Command agreement [-] (the same controller fed angles that agree to Q_ATOL)."""
BALANCE_TOLERANCE = 1e-6
"""Relative residual of the energy and oil-volume balances of a 0.3 s run at tolerance 1e-6."""
PAYLOAD = 5.0
MANEUVER = Sine(
    center=np.radians([10.0, -5.0, 0.0]), amplitude=np.radians([15.0, 10.0, 60.0]), frequency=[0.5, 0.7, 0.4]
)
"""A three-axis tracking maneuver inside the joint limits."""


@pytest.fixture(scope="module")
def wrist() -> wristdyn.Wrist:
    """The shipped wrist with a little joint damping (so the damping terms are exercised)."""
    return wristdyn.load(joint_damping=[0.5, 0.3, 0.05])


class Proportional:
    """u = clip(kp·(q_ref − q_measured), −1, 1): a plain Python P controller; counts its updates."""

    def __init__(self, kp: tuple[float, float, float] = (7.5, 10.0, 0.25), sample_rate: float = 1000.0) -> None:
        self.kp = np.asarray(kp, dtype=float)
        self.sample_rate = sample_rate
        self.updates = 0
        self.seen: list[tuple[float, np.ndarray]] = []

    def reset(self, t: float, q_measured: np.ndarray) -> None:
        """Forget the updates."""
        self.updates = 0
        self.seen = []

    def update(self, t: float, q_measured: np.ndarray, reference: ReferenceSample) -> np.ndarray:
        """The P command; remembers (t, q_measured)."""
        self.updates += 1
        self.seen.append((t, np.array(q_measured)))
        return np.clip(self.kp * (reference.q - q_measured), -1.0, 1.0)


class DelegatingPID:
    """The built-in PIDController behind a plain Python class: "custom" to simulate(), the same numbers."""

    def __init__(self, inner: PIDController) -> None:
        self.inner = inner

    @property
    def sample_rate(self) -> float:
        """The inner controller's rate [Hz]."""
        return self.inner.sample_rate

    def reset(self, t: float, q_measured: np.ndarray, initial_command: np.ndarray | None = None) -> None:
        """Delegated."""
        self.inner.reset(t, q_measured, initial_command=initial_command)

    def update(self, t: float, q_measured: np.ndarray, reference: ReferenceSample) -> np.ndarray:
        """Delegated."""
        return self.inner.update(t, q_measured, reference)


def _assert_same_run(driver: SimResult, other: SimResult, *, same_steps: bool = True) -> None:
    """Records, statistics and balances of two runs of the same configuration agree."""
    assert np.array_equal(driver.t, other.t)
    np.testing.assert_allclose(driver.q, other.q, rtol=0.0, atol=Q_ATOL)
    np.testing.assert_allclose(driver.q_ref, other.q_ref, rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(driver.command, other.command, rtol=0.0, atol=COMMAND_ATOL)
    assert driver.cavitation_events == other.cavitation_events
    if same_steps:
        assert driver.info["steps"] == other.info["steps"]
        assert driver.info["rejected"] == other.info["rejected"]
    for name, p_min in other.min_pressure.items():
        assert driver.min_pressure[name] == pytest.approx(p_min, rel=1e-6)
    for balance in ("energy_balance", "volume_balance"):
        ours, theirs = getattr(driver, balance)(), getattr(other, balance)()
        assert abs(ours["relative_residual"]) < BALANCE_TOLERANCE, ours
        assert ours["turnover"] == pytest.approx(theirs["turnover"], rel=1e-6)


def test_python_p_controller_matches_python_engine(wrist: wristdyn.Wrist) -> None:
    """A Python P controller through the driver: the Python engine's run (q to 1e-7 rad, same steps, balances)."""
    duration = 0.3
    fast_controller, slow_controller = Proportional(), Proportional()
    driver = simulate(wrist, MANEUVER, duration, controller=fast_controller, payload=PAYLOAD)
    python = simulate(wrist, MANEUVER, duration, controller=slow_controller, payload=PAYLOAD, engine="python")
    assert driver.info["engine"] == ENGINE_NAME and python.info["engine"] == "python"
    _assert_same_run(driver, python)
    assert driver.info["command_source"] == "controller Proportional"
    assert driver.info["command_samples"] == 300 and driver.info["clipped_commands"] == 0
    # The controller was called from Python at every control instant k/1 kHz, with the same measurements.
    assert fast_controller.updates == slow_controller.updates == 300
    times = [t for t, _ in fast_controller.seen]
    assert times == [k * 1e-3 for k in range(300)]
    measured = np.array([q for _, q in fast_controller.seen])
    np.testing.assert_allclose(measured, np.array([q for _, q in slow_controller.seen]), rtol=0.0, atol=Q_ATOL)
    assert driver.warnings == python.warnings


def test_delegating_pid_matches_python_and_compiled_engines(wrist: wristdyn.Wrist) -> None:
    """The built-in PID wrapped in a Python class: the Python engine's run and the fully compiled run."""
    duration = 0.3
    loaded = wrist.with_payload(PAYLOAD)
    hyd = wristdyn.default_hydraulics()

    def custom() -> DelegatingPID:
        return DelegatingPID(PIDController(loaded, hyd, feedforward=True))

    driver = simulate(wrist, MANEUVER, duration, controller=custom(), payload=PAYLOAD)
    python = simulate(wrist, MANEUVER, duration, controller=custom(), payload=PAYLOAD, engine="python")
    builtin = simulate(wrist, MANEUVER, duration, payload=PAYLOAD, engine="compiled")
    assert driver.info["engine"] == ENGINE_NAME and builtin.info["engine"] == "compiled"
    _assert_same_run(driver, python)
    _assert_same_run(driver, builtin)
    assert driver.info["command_source"] == "controller DelegatingPID"


@pytest.mark.parametrize(
    ("integrator", "sample_rate", "control_rate", "step"),
    [("dopri5", 250.0, 1000.0, None), ("dopri5", 1000.0, 500.0, None), ("rk4", 2000.0, 1000.0, 1e-4)],
)
def test_record_rates_control_rates_and_rk4_match_python_engine(
    wrist: wristdyn.Wrist, integrator: str, sample_rate: float, control_rate: float, step: float | None
) -> None:
    """Records slower and faster than the controller, a 500 Hz controller and RK4: the Python engine's run."""
    duration = 0.1
    kwargs: dict[str, Any] = {"sample_rate": sample_rate, "integrator": integrator, "step": step}
    driver = simulate(wrist, MANEUVER, duration, controller=Proportional(sample_rate=control_rate), **kwargs)
    python = simulate(
        wrist, MANEUVER, duration, controller=Proportional(sample_rate=control_rate), engine="python", **kwargs
    )
    assert driver.info["engine"] == ENGINE_NAME
    assert len(driver.t) == round(duration * sample_rate) + 1
    _assert_same_run(driver, python)


class Overdriven(Proportional):
    """The P controller plus 1.2 on roll for the first 10 ms (so its roll command leaves [−1, 1] there)."""

    def update(self, t: float, q_measured: np.ndarray, reference: ReferenceSample) -> np.ndarray:
        """P, plus 1.2 on roll before 10 ms."""
        return super().update(t, q_measured, reference) + np.array([0.0, 0.0, 1.2 if t < 0.0095 else 0.0])


class Failing(Proportional):
    """The P controller, returning ``bad`` from 5 ms on."""

    def __init__(self, bad: object) -> None:
        super().__init__()
        self.bad = bad

    def update(self, t: float, q_measured: np.ndarray, reference: ReferenceSample) -> Any:
        """P, then ``bad`` from 5 ms."""
        command = super().update(t, q_measured, reference)
        return self.bad if t > 0.0045 else command


def test_commands_outside_range_are_clipped_and_counted(wrist: wristdyn.Wrist) -> None:
    """Roll commands above 1 at the 10 samples before 10 ms (of 30) are clipped to 1 and counted by the driver."""
    result = simulate(wrist, Hold(np.zeros(3)), 0.03, controller=Overdriven(), engine="compiled")
    assert result.info["engine"] == ENGINE_NAME
    assert result.info["clipped_commands"] == 10 and result.info["command_samples"] == 30
    assert "controller Overdriven returned commands outside [-1, 1] at 10 of 30 samples; clipped" in result.warnings
    np.testing.assert_array_equal(result.command[:10, 2], 1.0)
    assert np.max(np.abs(result.command[10:, 2])) < 1.0


@pytest.mark.parametrize(
    ("bad", "text"),
    [
        (np.array([math.nan, 0.0, 0.0]), "non-finite command"),
        (np.array([0.0, math.inf, 0.0]), "non-finite command"),
        (np.zeros(2), "shape (2,)"),
        ("open", "not numeric"),
    ],
)
def test_invalid_command_raises_naming_class_and_time(wrist: wristdyn.Wrist, bad: object, text: str) -> None:
    """NaN, inf, a wrong shape or text from a controller: SimulationError naming the class and t = 5 ms."""
    with pytest.raises(SimulationError) as info:
        simulate(wrist, Hold(np.zeros(3)), 0.02, controller=Failing(bad), engine="compiled")
    assert info.value.time == pytest.approx(0.005, abs=1e-12)
    assert "controller Failing returned" in str(info.value)
    assert text in str(info.value)
    assert {"alpha_measured", "beta_measured", "gamma_measured"} <= set(info.value.state)


class BiasedSensors:
    """Ideal angles plus a constant bias, from Python; records every call."""

    def __init__(self, bias: tuple[float, float, float]) -> None:
        self.bias = np.asarray(bias, dtype=float)
        self.calls: list[float] = []

    def reset(self) -> None:
        """Forget the calls."""
        self.calls = []

    def measure(self, t: float, q: np.ndarray) -> np.ndarray:
        """The angles plus the bias [rad]."""
        self.calls.append(t)
        return np.asarray(q, dtype=float) + self.bias


def test_custom_sensors_are_called_from_python(wrist: wristdyn.Wrist) -> None:
    """A Python sensors object: called at the reset and every control instant; the controller sees its output."""
    duration, bias = 0.05, (0.01, -0.02, 0.03)
    sensors, controller = BiasedSensors(bias), Proportional()
    driver = simulate(wrist, MANEUVER, duration, controller=controller, sensors=sensors)
    assert driver.info["engine"] == ENGINE_NAME
    assert sensors.calls == [0.0] + [k * 1e-3 for k in range(50)]  # reset measurement, then each update
    # What the controller saw is the recorded angle at that instant plus the bias.
    seen = np.array([q for _, q in controller.seen])
    np.testing.assert_allclose(seen - driver.q[:50], np.tile(bias, (50, 1)), rtol=0.0, atol=1e-12)
    python_sensors = BiasedSensors(bias)
    python = simulate(wrist, MANEUVER, duration, controller=Proportional(), sensors=python_sensors, engine="python")
    assert python_sensors.calls == sensors.calls
    _assert_same_run(driver, python)
    # The built-in PID with these sensors runs on the driver too (the PID in Python).
    pid = simulate(wrist, MANEUVER, 0.02, sensors=BiasedSensors(bias))
    assert pid.info["engine"] == ENGINE_NAME


def test_built_in_sensors_with_a_custom_controller_are_measured_compiled(wrist: wristdyn.Wrist) -> None:
    """AngleSensors with a non-default seed and ideal sensors: the driver's measurements are the Python engine's."""
    for sensors in (AngleSensors(seed=7), AngleSensors.ideal()):
        a, b = Proportional(), Proportional()
        driver = simulate(wrist, MANEUVER, 0.05, controller=a, sensors=sensors)
        python = simulate(wrist, MANEUVER, 0.05, controller=b, sensors=sensors, engine="python")
        seen_driver = np.array([q for _, q in a.seen])
        seen_python = np.array([q for _, q in b.seen])
        np.testing.assert_allclose(seen_driver, seen_python, rtol=0.0, atol=1e-12)
        _assert_same_run(driver, python)


def test_what_stays_on_the_python_engine(wrist: wristdyn.Wrist) -> None:
    """The driver takes custom controllers, sensors, callable loads and a moving base; the compiled loop takes none."""
    controller = Proportional()
    assert "custom controller" in str(compiled.unsupported_reason(wrist, controller=controller))
    sensors = BiasedSensors((0.0, 0.0, 0.0))
    assert compiled.unsupported_reason(wrist, controller=controller, sensors=sensors, driver=True) is None
    assert "callable" in str(compiled.unsupported_reason(wrist, f_tool=lambda t: np.ones(3)))
    assert "disturbance" in str(compiled.unsupported_reason(wrist, disturbance=lambda t: np.zeros(3)))
    assert compiled.unsupported_reason(wrist, f_tool=lambda t: np.ones(3), driver=True) is None
    assert compiled.unsupported_reason(wrist, disturbance=lambda t: np.zeros(3), driver=True) is None
    assert compiled.unsupported_reason(wrist, disturbance=np.ones(3)) is None  # a constant is packed
    assert compiled.unsupported_reason(wrist, base_motion=_still_base, driver=True) is None
    assert "moving base" in str(compiled.unsupported_reason(wrist, base_motion=_still_base))
    load = simulate(wrist, Hold(np.zeros(3)), 0.005, controller=controller, f_tool=lambda t: np.zeros(3))
    assert load.info["engine"] == ENGINE_NAME and load.info["sampled_loads"] == ["f_tool"]
    moving = simulate(
        wrist, Hold(np.zeros(3)), 0.005, controller=controller, base_motion=_still_base, engine="compiled"
    )
    assert moving.info["engine"] == ENGINE_NAME  # a moving base runs on the driver (base_motion sampled per period)


def _still_base(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A base at rest at the origin."""
    return np.eye(4), np.zeros(6), np.zeros(6)


CONTROL_PERIOD = 1e-3
"""The control period T of the runs below [s] (1 kHz)."""


def _linear_wrench(t: float) -> np.ndarray:
    """A wrench at P linear in t [N, N.m]."""
    return np.array([40.0 + 300.0 * t, -30.0 + 100.0 * t, 20.0, 1.0 - 10.0 * t, 2.0, -3.0 + 20.0 * t])


def _linear_torques(t: float) -> np.ndarray:
    """Joint torques linear in t [N.m]."""
    return np.array([5.0 - 40.0 * t, 2.0 + 30.0 * t, 0.5 - 3.0 * t])


@pytest.mark.parametrize(
    "loads",
    [
        {"f_tool": _linear_wrench},
        {"disturbance": _linear_torques},
        {"f_tool": _linear_wrench, "disturbance": _linear_torques},
    ],
    ids=["f_tool", "disturbance", "both"],
)
def test_loads_linear_in_t_are_the_python_engines_run(wrist: wristdyn.Wrist, loads: dict[str, Any]) -> None:
    """Loads linear in t, interpolated linearly per period by the driver ("auto"): the Python engine's run.

    Linear interpolation of a linear function is exact, so the rhs is the Python
    engine's to round-off: q to 1e-9 rad, the same steps, the balances closed; the
    built-in PID runs on the driver ("compiled-driver"), the sampled loads named.
    """
    duration = 0.2
    driver = simulate(wrist, MANEUVER, duration, payload=PAYLOAD, **loads)
    assert driver.info["engine"] == ENGINE_NAME and driver.info["sampled_loads"] == list(loads)
    python = simulate(wrist, MANEUVER, duration, payload=PAYLOAD, engine="python", **loads)
    np.testing.assert_allclose(driver.q, python.q, rtol=0.0, atol=1e-9)
    _assert_same_run(driver, python)
    assert abs(driver.energy_balance()["external_work"]) > 0.1  # the loads did work [J], and it is booked


def test_open_loop_commands_with_a_callable_load_run_on_the_driver(wrist: wristdyn.Wrist) -> None:
    """valve_commands with a load linear in t run on the driver ("auto"): the Python engine's run, same steps.

    The commands are sampled at the same control instants on both engines and the linear load is
    interpolated exactly, so the runs agree to round-off; the balances close; a non-finite command names
    valve_commands and the sample time.
    """

    def commands(t: float) -> np.ndarray:
        return np.array([0.3 * math.sin(40.0 * t), -0.2 + t, 0.1 * math.cos(25.0 * t)])

    duration = 0.15
    driver = simulate(wrist, MANEUVER, duration, payload=PAYLOAD, valve_commands=commands, f_tool=_linear_wrench)
    assert driver.info["engine"] == ENGINE_NAME and driver.info["sampled_loads"] == ["f_tool"]
    assert driver.info["open_loop"]
    python = simulate(
        wrist, MANEUVER, duration, payload=PAYLOAD, valve_commands=commands, f_tool=_linear_wrench, engine="python"
    )
    np.testing.assert_allclose(driver.q, python.q, rtol=0.0, atol=1e-9)
    _assert_same_run(driver, python)
    assert np.abs(driver.q[-1] - driver.q[0]).max() > 1e-3  # the open valves moved the wrist [rad]

    def failing(t: float) -> np.ndarray:
        return np.array([0.1, math.nan if t >= 0.004 else 0.0, 0.0])

    with pytest.raises(SimulationError, match="valve_commands failing returned a non-finite command") as caught:
        simulate(wrist, MANEUVER, 0.01, valve_commands=failing, f_tool=_linear_wrench)
    assert caught.value.time == pytest.approx(0.004)


@pytest.mark.parametrize("name", ["f_tool", "disturbance"])
def test_a_5_hz_sine_load_agrees_to_second_order_in_the_period(wrist: wristdyn.Wrist, name: str) -> None:
    """A 5 Hz sine load: the interpolated run is the exact (Python) run to the bound of linear interpolation.

    Linear interpolation of f = A·sin(ωt) over a period T errs by at most (ωT)²/8·|A|,
    with mean (ωT)²/12·f (the chord under the arc: −T²/12·f''). The error acts as a load
    of relative size ≈ (ωT)²/12 with f's own time course, so each axis's deviation from
    the exact run is that fraction of the load's own effect Δq (exact run minus a run
    without the load): between (ωT)²/24·Δq and (ωT)²/8·Δq (1.2e-4 at 5 Hz and 1 kHz).
    Ideal sensors, so that no quantised reading flips.
    """
    omega = 2.0 * math.pi * 5.0
    amplitudes = {"f_tool": [150.0, -80.0, 120.0, 4.0, -6.0, 3.0], "disturbance": [20.0, 40.0, 1.0]}  # [N, N.m]
    amplitude = np.array(amplitudes[name])

    def load(t: float) -> np.ndarray:
        return amplitude * math.sin(omega * t)

    duration = 0.3
    common: dict[str, Any] = {"payload": PAYLOAD}
    driver = simulate(wrist, MANEUVER, duration, sensors=_ideal(), **common, **{name: load})
    assert driver.info["engine"] == ENGINE_NAME and driver.info["sampled_loads"] == [name]
    exact = simulate(wrist, MANEUVER, duration, sensors=_ideal(), engine="python", **common, **{name: load})
    unloaded = simulate(wrist, MANEUVER, duration, sensors=_ideal(), engine="python", **common)
    effect = np.max(np.abs(exact.q - unloaded.q), axis=0)
    gap = np.max(np.abs(driver.q - exact.q), axis=0)
    bound = (omega * CONTROL_PERIOD) ** 2
    assert np.all(effect > 1e-5), effect  # the load moves every axis measurably [rad]
    assert np.all(gap <= bound / 8.0 * effect + 1e-9), (gap, bound / 8.0 * effect)
    assert np.all(gap >= bound / 24.0 * effect), (gap, bound / 24.0 * effect)


def _ideal() -> AngleSensors:
    """Sensors without quantisation or noise: a tiny change of q cannot flip a reading into a different command."""
    return AngleSensors((SensorParameters(resolution=0.0, noise_std=0.0),) * 3)


def test_interpolated_loads_close_the_energy_balance(wrist: wristdyn.Wrist) -> None:
    """Sine and step loads interpolated per period: the external work of the interpolated loads closes the balance.

    The external-work quadrature integrates the same interpolated load as the rhs, so
    the energy and oil-volume balances close as tightly as without loads (1e-6 relative
    at tolerance 1e-6), with a load that did work; a load step at 50.5 ms is seen
    within one period (the run 1 ms after it differs from a run without the step).
    """

    def wrench(t: float) -> np.ndarray:
        s = math.sin(2.0 * math.pi * 7.0 * t)
        return np.array([40.0 + 80.0 * s, -30.0, 60.0 * s, 2.0, -1.5 + 4.0 * s, 3.0])

    def torques(t: float) -> np.ndarray:
        return np.array([10.0, -5.0, 0.5]) * (1.0 if t >= 0.0505 else 0.0)

    duration = 0.2
    run = simulate(wrist, MANEUVER, duration, controller=Proportional(), f_tool=wrench, disturbance=torques)
    assert run.info["sampled_loads"] == ["f_tool", "disturbance"]
    for balance in (run.energy_balance(), run.volume_balance()):
        assert abs(balance["relative_residual"]) < BALANCE_TOLERANCE, balance
    assert abs(run.energy_balance()["external_work"]) > 1e-3  # [J]
    without = simulate(wrist, MANEUVER, duration, controller=Proportional(), f_tool=wrench)
    k_step = 50  # records at 1 kHz: index = time in ms; the step falls inside the period [50, 51] ms
    assert np.array_equal(run.q[: k_step + 1], without.q[: k_step + 1])
    assert np.all(np.abs(run.q[k_step + 1] - without.q[k_step + 1]) > 0.0)  # seen by the end of that period


def test_a_held_f_tool_returning_nan_raises_naming_it_and_the_time(wrist: wristdyn.Wrist) -> None:
    """A held f_tool that turns NaN at 3 ms: SimulationError naming f_tool at t = 3 ms."""

    def load(t: float) -> np.ndarray:
        return np.array([math.nan if t > 0.0025 else 10.0, 0.0, 0.0])

    with pytest.raises(SimulationError, match="f_tool returned") as info:
        simulate(wrist, Hold(np.zeros(3)), 0.01, controller=Proportional(), f_tool=load, engine="compiled")
    assert info.value.time == pytest.approx(0.003, abs=1e-12)


class FullPitch:
    """A controller that holds the pitch valve fully open (+1) and the others closed."""

    sample_rate = 1000.0

    def reset(self, t: float, q_measured: np.ndarray) -> None:
        """Nothing to reset."""

    def update(self, t: float, q_measured: np.ndarray, reference: object) -> np.ndarray:
        """(1, 0, 0)."""
        return np.array([1.0, 0.0, 0.0])


def test_a_diverging_run_raises_the_python_engines_error(wrist: wristdyn.Wrist) -> None:
    """Pitch driven through a weakened end stop: the same SimulationError, time and state names as the Python engine."""
    hyd = wristdyn.default_hydraulics()
    weak = dataclasses.replace(hyd, pitch_cylinder=dataclasses.replace(hyd.pitch_cylinder, stop_stiffness=1e3))
    q0 = np.radians([10.0, -5.0, 0.0])
    errors = {}
    for engine in ("python", "auto"):
        with pytest.raises(SimulationError) as error:
            simulate(wrist, Hold(q0), 0.5, hydraulics=weak, controller=FullPitch(), engine=engine)
        errors[engine] = error.value
    assert "pitch stroke" in str(errors["auto"]) and "pitch stroke" in str(errors["python"])
    assert errors["auto"].time == pytest.approx(errors["python"].time, abs=1e-9)
    assert errors["auto"].state.keys() == errors["python"].state.keys()
    assert 0.0 < errors["auto"].time < 0.5

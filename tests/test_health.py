"""Run health (wristdyn.sim.health): thresholds on synthetic records, and the unhealthy runs users met."""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path

import numpy as np
import pytest

import wristdyn
from wristdyn.cli.demo import DEMO_PAYLOAD, default_maneuver
from wristdyn.control.controller import PIDController, PIDGains
from wristdyn.design.description import default_design, urdf_text
from wristdyn.errors import ArgumentTypeError, ParameterError, SimulationError
from wristdyn.hydraulics import default_hydraulics
from wristdyn.sim.health import DEFAULT_THRESHOLDS, HealthThresholds, dominant_oscillation, run_warnings
from wristdyn.sim.result import SimResult
from wristdyn.sim.simulation import simulate
from wristdyn.state import PRESSURE_NAMES
from wristdyn.trajectory import Hold, MinimumJerk

TH = DEFAULT_THRESHOLDS
RATE = 1000.0
"""Sample rate of the synthetic records [Hz]."""
STROKES = (0.08, 0.07)
"""Strokes of the synthetic records [m]."""
FLOOR_P = 32e3
"""Cavitation floor of the synthetic records [Pa]."""
MOVE = MinimumJerk(np.zeros(3), np.radians([20.0, -15.0, 60.0]), t0=0.1, duration=1.0)
"""The move of the user reports: minimum jerk to (20°, −15°, 60°) from t = 0.1 s over 1 s."""


def record(duration: float = 1.0, **arrays: np.ndarray) -> SimResult:
    """A healthy synthetic record (at rest, zero error, mid-stroke, 8 MPa, no flows), with arrays replaced.

    Keyword arrays: any SimResult array field, or ``relief`` (flow), ``events``/``min_pressure`` (dicts),
    ``info`` (merged into the default info).
    """
    n = round(duration * RATE) + 1
    t = np.arange(n) / RATE
    zeros3 = np.zeros((n, 3))
    info = {"open_loop": False, "strokes": list(STROKES), "cavitation_pressure": FLOOR_P, "payload": 0.0}
    info.update(arrays.pop("info", {}))
    fields = {
        "t": t,
        "q": zeros3.copy(),
        "qd": zeros3.copy(),
        "q_ref": zeros3.copy(),
        "s": np.tile([0.5 * STROKES[0], 0.5 * STROKES[1], 0.0], (n, 1)),
        "sd": zeros3.copy(),
        "pressures": {k: np.full(n, 8e6) for k in PRESSURE_NAMES},
        "spool": zeros3.copy(),
        "command": zeros3.copy(),
        "actuator_force": zeros3.copy(),
        "flows": {"pump": np.zeros(n), "relief": arrays.pop("relief", np.zeros(n))},
        "energy": {"end_stop_springs": np.zeros(n), "end_stop_loss": np.zeros(n)},
        "volume": {"relief_volume": np.zeros(n)},
        "cavitation_events": arrays.pop("events", dict.fromkeys(PRESSURE_NAMES, 0)),
        "min_pressure": arrays.pop("min_pressure", dict.fromkeys(PRESSURE_NAMES, 8e6)),
        "step": 1e-4,
        "control_period": 1e-3,
        "info": info,
    }
    fields.update(arrays)
    return SimResult(**fields)


def sine(t: np.ndarray, amplitude: float, frequency: float, phase: float = 0.3) -> np.ndarray:
    """The sinusoid amplitude · sin(2π f t + phase)."""
    return amplitude * np.sin(2.0 * np.pi * frequency * t + phase)


def column(n_rows: int, axis: int, values: np.ndarray) -> np.ndarray:
    """An (n, 3) array, zero but for one column."""
    out = np.zeros((n_rows, 3))
    out[:, axis] = values
    return out


def test_healthy_synthetic_record_has_no_warnings() -> None:
    """The baseline synthetic record (at rest, zero error, no flows or contact) gives no warnings."""
    assert run_warnings(record()) == []


# --- sustained oscillation --------------------------------------------------------------------------------
@pytest.mark.parametrize(("axis", "frequency"), [(0, 17.0), (1, 9.0), (2, 41.0)])
def test_angle_oscillation_just_above_floor_is_flagged(axis: int, frequency: float) -> None:
    """A steady sinusoidal tracking error 5 % above the angle floor is flagged with its axis, frequency, amplitude."""
    base = record()
    amplitude = 1.05 * TH.angle_amplitude
    q = column(len(base.t), axis, sine(base.t, amplitude, frequency))
    warnings = run_warnings(record(q=q))
    assert len(warnings) == 1, warnings
    name = ("pitch", "swing", "roll")[axis]
    match = re.fullmatch(
        rf"{name}: sustained oscillation ([\d.]+) Hz, ([\d.]+) deg amplitude over the last 0.50 s.*", warnings[0]
    )
    assert match, warnings[0]
    assert float(match.group(1)) == pytest.approx(frequency, abs=0.1)
    assert float(match.group(2)) == pytest.approx(0.0525, abs=0.001)  # 1.05 × 0.05 deg


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_angle_oscillation_just_below_floor_is_not_flagged(axis: int) -> None:
    """The same oscillation 5 % below the floor gives no warning."""
    base = record()
    q = column(len(base.t), axis, sine(base.t, 0.95 * TH.angle_amplitude, 17.0))
    assert run_warnings(record(q=q)) == []


def test_dominant_oscillation_measures_frequency_and_amplitude() -> None:
    """A 0.8 deg, 17.2 Hz sinusoid on a ramp: the frequency within 0.02 Hz, the amplitude within 0.5 %."""
    t = np.arange(501) / RATE
    y = 0.3 * t + sine(t, math.radians(0.8), 17.2)
    osc = dominant_oscillation(t, y, 6.0, 450.0)
    assert osc is not None
    assert osc.frequency == pytest.approx(17.2, abs=0.02)
    assert osc.amplitude == pytest.approx(math.radians(0.8), rel=5e-3)
    assert osc.early == pytest.approx(math.radians(0.8), rel=5e-3)
    assert osc.late == pytest.approx(math.radians(0.8), rel=5e-3)
    assert osc.crossing_frequency == pytest.approx(17.2, rel=0.1)


@pytest.mark.parametrize(("axis", "floor", "unit"), [(0, 500.0, "N"), (1, 500.0, "N"), (2, 1.0, "N.m")])
def test_force_oscillation_threshold(axis: int, floor: float, unit: str) -> None:
    """A rod force / motor torque oscillation at 1.05 × its floor is flagged (with its unit); at 0.95 × it is not."""
    base = record()
    above = column(len(base.t), axis, 300.0 + sine(base.t, 1.05 * floor, 23.0))
    below = column(len(base.t), axis, 300.0 + sine(base.t, 0.95 * floor, 23.0))
    warnings = run_warnings(record(actuator_force=above))
    assert len(warnings) == 1, warnings
    kind = "motor torque" if axis == 2 else "rod force"
    assert warnings[0].startswith(f"{('pitch', 'swing', 'roll')[axis]}: sustained {kind} oscillation 23.0 Hz")
    assert f"threshold {floor:g} {unit}" in warnings[0]
    assert run_warnings(record(actuator_force=below)) == []


@pytest.mark.parametrize(("ratio", "flagged"), [(0.6, False), (0.8, True)])
def test_decaying_oscillation_is_a_transient(ratio: float, flagged: bool) -> None:
    """An error ringing at 20× the floor that decays by `ratio` per half window: flagged only if ratio >= 0.7."""
    base = record()
    t_end = base.t[-1]
    sigma = -math.log(ratio) / (0.5 * TH.window)  # envelope ratio of the window's second half to its first
    amplitude = 20.0 * TH.angle_amplitude * np.exp(-sigma * (base.t - (t_end - TH.window)))
    q = column(len(base.t), 0, amplitude * np.sin(2 * np.pi * 19.0 * base.t))
    oscillations = [w for w in run_warnings(record(q=q)) if "oscillation" in w]
    assert bool(oscillations) is flagged, oscillations


@pytest.mark.parametrize(("growth", "final"), [(3.0, 3.0), (10.0, 3.0), (30.0, 10.0)])
def test_growing_oscillation_is_flagged(growth: float, final: float) -> None:
    """An error growing by `growth` per half window, from below the floor to `final` × the floor, is flagged.

    Its early cycles are far smaller than its late ones, so its zero crossings are counted against its
    own envelope, and only its second half (where it has grown to) must exceed the floor; each case
    has a second-half amplitude above the floor (with growth 30 and 3× at the end it is not).
    """
    base = record()
    t_end = base.t[-1]
    sigma = math.log(growth) / (0.5 * TH.window)
    amplitude = final * TH.angle_amplitude * np.exp(sigma * (base.t - t_end))
    q = column(len(base.t), 0, amplitude * np.sin(2 * np.pi * 31.0 * base.t))
    oscillations = [w for w in run_warnings(record(q=q)) if "oscillation" in w]
    assert len(oscillations) == 1 and oscillations[0].startswith("pitch: sustained oscillation 31."), oscillations


def test_slow_large_motion_is_not_an_oscillation() -> None:
    """A 5 deg error wandering at 1 Hz (the 2000 kg stall) leaks into the band but is not a limit cycle."""
    base = record()
    q = column(len(base.t), 1, sine(base.t, math.radians(5.0), 1.0))
    q_ref = np.zeros_like(q)
    q_ref[:, 1] = base.t  # a moving reference: no settling check, only the oscillation check applies
    result = record(q=q_ref - q, q_ref=q_ref)
    assert not [w for w in run_warnings(result) if "oscillation" in w]


def test_tracking_a_sine_reference_is_not_a_limit_cycle() -> None:
    """Following a 10 deg, 8 Hz sine reference with a 0.3 deg error is tracking, not a sustained oscillation."""
    base = record()
    q_ref = column(len(base.t), 0, sine(base.t, math.radians(10.0), 8.0, phase=0.0))
    assert run_warnings(record(q=0.97 * q_ref, q_ref=q_ref)) == []


# --- tracking -------------------------------------------------------------------------------------------------
@pytest.mark.parametrize(("factor", "flagged"), [(1.1, True), (0.9, False)])
def test_unsettled_error_threshold(factor: float, flagged: bool) -> None:
    """Reference at rest from 0.4 s; an error of factor × 0.25 deg from 0.7 s on is flagged only above 1 (±10 %)."""
    base = record()
    ref = np.minimum(base.t, 0.4) * 0.5
    error = np.where(base.t > 0.69, factor * TH.settled_error, 0.0)
    q_ref = column(len(base.t), 2, ref)
    q = column(len(base.t), 2, ref - error)
    warnings = run_warnings(record(q=q, q_ref=q_ref))
    assert bool(warnings) is flagged, warnings
    if flagged:
        assert warnings == [
            f"roll: tracking error has not settled: up to {factor * 0.25:.3g} deg after t = 0.700 s, 0.3 s after "
            "the reference came to rest (threshold 0.25 deg)"
        ]


def test_error_before_the_settle_time_is_allowed() -> None:
    """A large error that is gone by 0.3 s after the reference stops is not flagged."""
    base = record()
    ref = np.minimum(base.t, 0.4) * 0.5
    error = np.where(base.t < 0.69, math.radians(3.0), 0.0)
    assert run_warnings(record(q=column(len(base.t), 0, ref - error), q_ref=column(len(base.t), 0, ref))) == []


@pytest.mark.parametrize(("factor", "flagged"), [(1.05, True), (0.95, False)])
def test_final_error_threshold(factor: float, flagged: bool) -> None:
    """With the reference still moving (a ramp), a final lag of factor × 0.5 deg is flagged only above 1."""
    base = record()
    ref = 0.2 * base.t
    lag = factor * TH.final_error
    warnings = run_warnings(record(q=column(len(base.t), 1, ref - lag), q_ref=column(len(base.t), 1, ref)))
    assert bool(warnings) is flagged, warnings
    if flagged:
        assert warnings[0].startswith(f"swing: final tracking error {factor * 0.5:.3g} deg")


# --- saturation, cavitation, relief, end stops, clipping -------------------------------------------------------
@pytest.mark.parametrize(("share", "flagged"), [(0.21, True), (0.19, False)])
def test_saturation_share_threshold(share: float, flagged: bool) -> None:
    """Commands at |u| = 0.99 in 21 % of the samples are flagged, in 19 % they are not."""
    base = record()
    n = len(base.t)
    command = np.zeros((n, 3))
    command[: round(share * n), 1] = -0.99
    command[round(share * n) :, 1] = 0.989  # just below the saturation level: not counted
    warnings = run_warnings(record(command=command))
    assert bool(warnings) is flagged, warnings
    if flagged:
        assert warnings == [
            f"swing: valve command saturated (|u| >= 0.99) in {100 * round(share * n) / n:.1f} % of the samples "
            "(threshold 20 %)"
        ]


def test_saturation_is_not_checked_open_loop() -> None:
    """Open-loop commands at full opening (the user's choice) are not flagged as saturation."""
    base = record()
    command = np.ones((len(base.t), 3))
    assert run_warnings(record(command=command, info={"open_loop": True})) == []


def test_cavitation_thresholds() -> None:
    """One cavitation event, or a lowest pressure 1 % under the floor, is flagged; 1 % above with none is not."""
    events = dict.fromkeys(PRESSURE_NAMES, 0)
    assert run_warnings(record(min_pressure={**dict.fromkeys(PRESSURE_NAMES, 8e6), "motor_b": 1.01 * FLOOR_P})) == []
    flagged = run_warnings(record(events={**events, "motor_a": 1}))
    assert flagged == [
        "cavitation: motor_a 1 event, down to 8.0000 MPa "
        "(cavitating below 0.0320 MPa: vapour pressure + 3 cavitation widths; threshold 0 events)"
    ]
    low = run_warnings(record(min_pressure={**dict.fromkeys(PRESSURE_NAMES, 8e6), "pitch_b": 0.99 * FLOOR_P}))
    assert low == [
        "cavitation: pitch_b 0 events, down to 0.0317 MPa "
        "(cavitating below 0.0320 MPa: vapour pressure + 3 cavitation widths; threshold 0 events)"
    ]


@pytest.mark.parametrize(("factor", "flagged"), [(1.05, True), (0.95, False)])
def test_relief_flow_threshold(factor: float, flagged: bool) -> None:
    """A relief flow peak of factor × 0.01 L/min is flagged only above 1."""
    base = record()
    relief = np.zeros(len(base.t))
    relief[500] = factor * 0.01 / 6e4
    warnings = run_warnings(record(relief=relief))
    assert bool(warnings) is flagged, warnings
    if flagged:
        assert warnings[0].startswith(f"relief valve open: peak flow {factor * 0.01:.4g} L/min")


@pytest.mark.parametrize(("depth", "flagged"), [(1.05e-6, True), (0.95e-6, False)])
@pytest.mark.parametrize("side", ["retracted", "extended"])
def test_end_stop_threshold(depth: float, flagged: bool, side: str) -> None:
    """A swing stroke 1.05 µm past either stop for 3 samples is flagged (side, depth, time); 0.95 µm is not."""
    base = record()
    s = base.s.copy()
    s[100:103, 1] = -depth if side == "retracted" else STROKES[1] + depth
    warnings = run_warnings(record(s=s))
    assert bool(warnings) is flagged, warnings
    if flagged:
        assert warnings == [
            f"swing: end-stop contact: {depth * 1e3:.4g} mm past the {side} stop, 3 ms in contact (threshold 0.001 mm)"
        ]


@pytest.mark.parametrize(("factor", "flagged"), [(1.05, True), (0.95, False)])
def test_end_stop_energy_without_strokes(factor: float, flagged: bool) -> None:
    """Without the strokes (a record read from CSV), end-stop spring energy of factor × 1 µJ is flagged above 1."""
    base = record()
    springs = np.zeros(len(base.t))
    springs[300] = factor * 1e-6
    result = record(energy={"end_stop_springs": springs, "end_stop_loss": np.zeros(len(base.t))})
    result.info.pop("strokes")
    warnings = run_warnings(result)
    assert bool(warnings) is flagged, warnings


def test_clipped_commands_are_reported() -> None:
    """The clipped-command count in info becomes the warning that names the source."""
    result = record(info={"clipped_commands": 7, "command_samples": 1000, "command_source": "controller Loud"})
    assert run_warnings(result) == ["controller Loud returned commands outside [-1, 1] at 7 of 1000 samples; clipped"]


def test_thresholds_are_validated() -> None:
    """Non-positive, non-finite or out-of-range thresholds raise ParameterError naming the field."""
    for field, value in (
        ("window", 0.0),
        ("angle_amplitude", math.nan),
        ("saturation_share", 1.5),
        ("relief_flow", -1),
    ):
        with pytest.raises(ParameterError, match=f"HealthThresholds.{field}"):
            HealthThresholds(**{field: value})
    with pytest.raises(ArgumentTypeError, match="thresholds must be HealthThresholds; got dict"):
        run_warnings(record(), thresholds={"window": 1.0})  # type: ignore[arg-type]


def test_custom_thresholds_change_the_verdict() -> None:
    """A 0.2 deg oscillation is flagged by the defaults and not with a 0.3 deg floor."""
    base = record()
    q = column(len(base.t), 0, sine(base.t, math.radians(0.2), 15.0))
    result = record(q=q)
    assert run_warnings(result)
    assert run_warnings(result, HealthThresholds(angle_amplitude=math.radians(0.3))) == []


# --- the runs users met ----------------------------------------------------------------------------------------
def _kp_controller(wrist: wristdyn.Wrist, kp: tuple[float, float, float]) -> PIDController:
    """A PIDController with only kp overridden, built the way ``wristdyn simulate`` builds it from a config."""
    hyd = default_hydraulics()
    defaults = PIDController(wrist, hyd).gains
    fields = ("kp", "ki", "kd", "derivative_filter", "output_limit")
    gains = tuple(PIDGains(**{**{f: getattr(defaults[i], f) for f in fields}, "kp": kp[i]}) for i in range(3))
    return PIDController(wrist, hyd, gains=gains, sample_rate=1000.0, feedforward=True)


def _number(pattern: str, warnings: list[str]) -> float:
    """The first number matched by pattern's group in any warning (fails if none matches)."""
    for w in warnings:
        match = re.search(pattern, w)
        if match:
            return float(match.group(1))
    raise AssertionError(f"no warning matches {pattern!r}: {warnings}")


def test_high_kp_roll_limit_cycle_is_flagged(wrist: wristdyn.Wrist) -> None:
    """Gains kp = [20, 20, 10] (config docstring): roll limit cycle, unsettled, saturated, cavitating; pitch ok."""
    result = simulate(wrist, MOVE, 2.0, controller=_kp_controller(wrist, (20.0, 20.0, 10.0)), engine="compiled")
    w = result.warnings
    assert 8.0 < _number(r"^roll: sustained oscillation ([\d.]+) Hz", w) < 15.0
    assert _number(r"^roll: sustained oscillation [\d.]+ Hz, ([\d.]+) deg", w) > 30.0
    assert _number(r"^roll: tracking error has not settled: up to ([\d.]+) deg", w) > 30.0
    assert _number(r"^roll: valve command saturated .* in ([\d.]+) %", w) > 50.0
    assert _number(r"motor_a (\d+) events", w) >= 10
    assert _number(r"motor_b (\d+) events", w) >= 10
    assert not [x for x in w if x.startswith(("pitch", "swing"))], w
    assert "WARNING: this run is not healthy:" in result.summary()


@pytest.fixture(scope="module")
def long_tool(tmp_path_factory: pytest.TempPathFactory) -> wristdyn.Wrist:
    """The design with the tool length l0 = 0.45 m (instead of 0.30 m)."""
    path = Path(tmp_path_factory.mktemp("l0")) / "long_tool.urdf"
    path.write_text(urdf_text(dataclasses.replace(default_design(), l0=0.45)))
    return wristdyn.load(path)


def test_long_tool_pitch_limit_cycle_is_flagged(long_tool: wristdyn.Wrist) -> None:
    """l0 = 0.45 m with 25 kg: a ~17 Hz, ~0.8 deg pitch limit cycle is flagged on pitch only."""
    result = simulate(long_tool, MOVE, 2.0, payload=25.0, engine="compiled")
    w = result.warnings
    assert 15.0 < _number(r"^pitch: sustained oscillation ([\d.]+) Hz", w) < 20.0
    assert 0.5 < _number(r"^pitch: sustained oscillation [\d.]+ Hz, ([\d.]+) deg", w) < 1.2
    assert _number(r"^pitch: .*\(rod force ([\d.]+) kN amplitude", w) > 5.0
    assert not [x for x in w if "oscillation" in x and not x.startswith("pitch")], w


def test_heavy_payload_stall_is_flagged(wrist: wristdyn.Wrist) -> None:
    """2000 kg: pitch stalls > 10 deg short with its valve saturated; the error is flagged as unsettled and final."""
    result = simulate(wrist, MOVE, 1.5, payload=2000.0, engine="compiled")
    w = result.warnings
    assert _number(r"^pitch: final tracking error ([\d.]+) deg", w) > 10.0
    assert _number(r"^pitch: tracking error has not settled: up to ([\d.]+) deg", w) > 10.0
    assert _number(r"^pitch: valve command saturated .* in ([\d.]+) %", w) > 20.0


def test_growing_pitch_oscillation_after_a_fast_move_with_15_kg_is_flagged(wrist: wristdyn.Wrist) -> None:
    """15 kg, a 0.8 s three-axis move, 0.3 s after it: pitch rings at ~32 Hz and grows (±12.7 kN); it is flagged.

    Measured: the error's amplitude grows from 0.05 deg to 0.7 deg over the last 0.5 s; the same move
    with 10 kg is healthy.
    """
    reference = MinimumJerk(np.zeros(3), np.radians([20.0, -15.0, 45.0]), t0=0.1, duration=0.8)
    heavy = simulate(wrist, reference, 1.1, payload=15.0)
    cycles = [w for w in heavy.warnings if w.startswith("pitch: sustained oscillation")]
    assert len(cycles) == 1, heavy.warnings
    assert 25.0 < _number(r"oscillation ([0-9.]+) Hz", cycles) < 40.0
    assert simulate(wrist, reference, 1.1, payload=10.0).warnings == []


def test_demo_is_healthy(wrist: wristdyn.Wrist) -> None:
    """The demo (default maneuver, 10 kg payload, default controller) gives no warnings."""
    result = simulate(wrist, default_maneuver(), 2.4, payload=DEMO_PAYLOAD)
    assert result.info["engine"] == "compiled"
    assert result.warnings == []


# --- commands checked at each sample ------------------------------------------------------------------------------
class Loud:
    """A controller that commands 1.2 on roll for the first 10 ms, then holds zero."""

    sample_rate = 1000.0

    def reset(self, t: float, q_measured: np.ndarray) -> None:
        """Nothing to reset."""

    def update(self, t: float, q_measured: np.ndarray, reference: object) -> np.ndarray:
        """1.2 on roll before 10 ms."""
        return np.array([0.0, 0.0, 1.2 if t < 0.0095 else 0.0])


class Broken:
    """A controller that returns `bad` from 5 ms on."""

    sample_rate = 1000.0

    def __init__(self, bad: object) -> None:
        self.bad = bad

    def reset(self, t: float, q_measured: np.ndarray) -> None:
        """Nothing to reset."""

    def update(self, t: float, q_measured: np.ndarray, reference: object) -> object:
        """Zero, then `bad` from 5 ms."""
        return self.bad if t > 0.0045 else np.zeros(3)


@pytest.mark.parametrize(("engine", "ran"), [("python", "python"), ("auto", "compiled-driver")])
def test_controller_commands_outside_range_are_clipped_and_counted(
    wrist: wristdyn.Wrist, engine: str, ran: str
) -> None:
    """Commands of 1.2 at 10 of 30 samples are clipped to 1 and reported with the class name, by either engine."""
    result = simulate(
        wrist, Hold(np.zeros(3)), 0.03, controller=Loud(), sensors=wristdyn.AngleSensors.ideal(), engine=engine
    )
    assert result.info["engine"] == ran
    assert "controller Loud returned commands outside [-1, 1] at 10 of 30 samples; clipped" in result.warnings
    assert result.command[5, 2] == 1.0
    assert np.max(np.abs(result.command)) == 1.0


@pytest.mark.parametrize(
    ("bad", "text"),
    [
        (np.array([math.nan, 0.0, 0.0]), "non-finite command"),
        (np.array([0.0, math.inf, 0.0]), "non-finite command"),
        (np.zeros(2), "shape (2,)"),
        ("open", "not numeric"),
    ],
)
def test_invalid_controller_command_raises_naming_class_and_time(wrist: wristdyn.Wrist, bad: object, text: str) -> None:
    """NaN, inf, a wrong shape or text from a controller raise SimulationError naming the class and sample time.

    On the Python engine's loop (tests/test_driver.py checks the compiled driver's).
    """
    with pytest.raises(SimulationError) as info:
        simulate(wrist, Hold(np.zeros(3)), 0.02, controller=Broken(bad), engine="python")
    assert info.value.time == pytest.approx(0.005, abs=1e-12)
    assert "controller Broken returned" in str(info.value)
    assert text in str(info.value)
    assert str(info.value).startswith("t = 0.005000 s:")


@pytest.mark.parametrize("engine", ["python", "compiled"])
def test_valve_commands_outside_range_are_clipped_and_counted(wrist: wristdyn.Wrist, engine: str) -> None:
    """An open-loop command of −1.5 on swing at all 20 samples is clipped and counted, by either engine."""

    def overdrive(t: float) -> np.ndarray:
        return np.array([0.0, -1.5, 0.0])

    result = simulate(wrist, Hold(np.zeros(3)), 0.02, valve_commands=overdrive, engine=engine)
    assert result.info["engine"] == engine
    assert "valve_commands overdrive returned commands outside [-1, 1] at 20 of 20 samples; clipped" in result.warnings
    np.testing.assert_array_equal(result.command[:-1, 1], -1.0)


@pytest.mark.parametrize("engine", ["python", "compiled"])
def test_invalid_valve_commands_raise_naming_the_callable(wrist: wristdyn.Wrist, engine: str) -> None:
    """A NaN open-loop command at 3 ms raises SimulationError naming valve_commands and the time, by either engine."""
    with pytest.raises(SimulationError, match=r"valve_commands <lambda> returned a non-finite command") as info:
        simulate(
            wrist,
            Hold(np.zeros(3)),
            0.02,
            valve_commands=lambda t: [math.nan if t > 0.0025 else 0.0, 0.0, 0.0],
            engine=engine,
        )
    assert info.value.time == pytest.approx(0.003, abs=1e-12)


def test_short_healthy_hold_has_no_warnings_on_either_engine(wrist: wristdyn.Wrist) -> None:
    """A 50 ms hold with 5 kg has no warnings on the Python or the compiled engine (no false positives)."""
    for engine in ("python", "compiled"):
        result = simulate(wrist, Hold(np.radians([10.0, 5.0, 0.0])), 0.05, payload=5.0, engine=engine)
        assert result.warnings == [], (engine, result.warnings)

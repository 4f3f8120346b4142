"""Is a run healthy? Short, specific warnings from a finished simulation record.

:func:`run_warnings` looks at a :class:`~wristdyn.sim.result.SimResult` once, after
the run (vectorised numpy over the record; nothing in the integration loop), and
returns one sentence per problem, each naming the axis or node, the value found and
the threshold it crossed, e.g. ``"pitch: sustained oscillation 17.8 Hz, 0.79 deg
amplitude over the last 0.50 s (threshold 0.05 deg)"``. :func:`~wristdyn.simulate`
stores them in ``SimResult.warnings`` for both engines.

Checks (each threshold is a field of :class:`HealthThresholds`):

* **sustained oscillation** (a limit cycle) of the tracking error or of the rod
  force / motor torque in the final window: the linearly detrended signal's
  strongest Fourier component in the band [max(min_frequency, min_cycles / window),
  0.45 × sample rate]; its amplitude (least-squares fit of a sinusoid at that
  frequency) must be above the floor over the whole window and in its second half,
  and the second half's amplitude at least ``sustain_ratio`` × the first half's
  (a decaying transient fails this). An oscillation that the reference itself has at
  that frequency (tracking a sine) is not a limit cycle and is not flagged.
* **unsettled tracking**: the reference of an axis has been at rest for at least
  ``settle_time`` but the tracking error after that is still above ``settled_error``.
* **final error** above ``final_error``.
* **saturated valve commands** (|u| >= ``saturation_level``) in more than
  ``saturation_share`` of the samples.
* **cavitation**: any entry into the cavitation band (p < p_v + CAVITATION_BAND × cavitation
  width), or a node's lowest pressure in it.
* **relief valve flow** above ``relief_flow``.
* **end-stop contact**: a stroke past an end stop by more than ``end_stop_penetration``.
* **clipped controller commands** (counted by :func:`~wristdyn.simulate`).

Open-loop runs (``valve_commands``) record the reference without following it: the
tracking and saturation checks are skipped there and the oscillation check looks at
the joint angle itself.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..errors import ArgumentTypeError, ParameterError
from ..hydraulics.fluid import Fluid
from ..state import CAVITATION_BAND, PRESSURE_NAMES

if TYPE_CHECKING:
    from .result import SimResult

AXES = ("pitch", "swing", "roll")
"""Axis names, in joint order (α, β, γ)."""

FORCE_NAMES = ("rod force", "rod force", "motor torque")
"""What the actuator_force column of each axis is."""

FORCE_UNITS = ("N", "N", "N.m")
"""Units of the actuator_force columns."""


def _axes(result: SimResult, th: HealthThresholds) -> list[tuple[str, float, str, str]]:
    """Per q column: (axis name, force amplitude floor, force name, unit); the wrist's unless the run names its own.

    A run of another mechanism (:func:`wristdyn.sim.compiled.as_result`) names its joints in ``info["axes"]``
    and its motors in ``info["motors"]`` (a cylinder's column is a rod force, a motor's a torque).
    """
    motors = result.info.get("motors")
    if motors is None:
        return list(zip(AXES, th.force_amplitudes, FORCE_NAMES, FORCE_UNITS, strict=True))
    return [
        (name, th.motor_torque_amplitude, "motor torque", "N.m")
        if motor
        else (name, th.rod_force_amplitude, "rod force", "N")
        for name, motor in zip(result.axis_names, motors, strict=True)
    ]


_BAND_TOP = 0.45
"""Top of the searched band as a fraction of the sample rate (just below Nyquist, 0.5)."""

REGULARITY = 0.3
"""Largest relative difference between the zero-crossing and the spectral frequency of an oscillation [-]."""

_MIN_WINDOW_SAMPLES = 16
"""Fewer samples than this in the final window: no oscillation check (no meaningful spectrum)."""


@dataclass(frozen=True)
class HealthThresholds:
    """Thresholds of :func:`run_warnings` (defaults chosen from the default wrist's runs).

    The reference runs behind the defaults (default wrist, 1 kHz record): the demo
    (:func:`~wristdyn.cli.demo.default_maneuver`, 10 kg) has at most 0.004 deg / 30 N /
    0.002 N.m of ripple in its last 0.5 s, a final error of 0.09 deg, no saturation,
    cavitation, relief flow or end-stop contact; the unhealthy runs in the tests have
    limit cycles of 0.8 deg and 16 kN (l0 = 0.45 m, 25 kg) or 80 deg (kp = [20, 20, 10]
    on roll), errors of 4-65 deg and saturation in 65-90 % of the run.

    Attributes:
        window: Length of the final window searched for a sustained oscillation [s]
            (capped at half the run): 0.5 s holds 5 cycles of the slowest hydraulic
            limit cycles seen (11 Hz) and is short enough to follow the end of a move.
        min_frequency: Lowest oscillation frequency considered [Hz]: slower motion in
            a 0.5 s window is drift (or a move), not a cycle that can be counted.
        min_cycles: Least number of cycles in the window [-]: the band starts at
            max(min_frequency, min_cycles / window), so a "frequency" is never read
            from less than 3 periods.
        angle_amplitude: Amplitude floor of an oscillation of the tracking error
            [rad]; default 0.05 deg, > 2 counts of the 14-bit pitch/swing encoders
            (0.022 deg, so quantisation hunting stays below) and 12× the demo's ripple.
        rod_force_amplitude: Amplitude floor of a rod force oscillation [N]; 500 N is
            2.5 % of a rod's stall force (16 MPa on the 40 mm bore: 20 kN) and 17× the
            demo's ripple.
        motor_torque_amplitude: Amplitude floor of a motor torque oscillation [N.m];
            1 N.m is 4 % of the motor's stall torque (16 MPa × 1.6 cm^3/rad: 25 N.m)
            and 500× the demo's ripple.
        sustain_ratio: Least ratio of the oscillation amplitude in the second half of
            the window to the first [-]; 0.7 over 0.25 s refuses transients decaying
            faster than 1.4 /s (a damping ratio of 0.013 at 17 Hz).
        reference_rest: The reference of an axis is at rest once it stays within this
            of its final value [rad]; 1e-6 rad is 400× below the pitch encoder step.
        settle_time: Time allowed after the reference comes to rest before its error
            must be settled [s]; in the demo every axis is within 0.11 deg 0.05 s after
            its reference stops.
        settled_error: Largest |tracking error| allowed once settle_time has passed
            [rad]; default 0.25 deg, 2.4× the demo's largest error then (roll, 0.106 deg).
        final_error: Largest |tracking error| allowed at the last sample [rad];
            default 0.5 deg, 5× the demo's worst final error.
        saturation_level: |valve command| counted as saturated [-] (the commands are
            clipped to [-1, 1]; 0.99 also counts commands pinned just below the limit).
        saturation_share: Largest share of the samples with a saturated command [-];
            20 %: a fast move may saturate during its acceleration, but not for a
            fifth of the run.
        cavitation_events: Largest number of entries into the vapour floor per node
            [-]; 0: the model's cavitation floor is a limit of validity, not a regime.
        relief_flow: Largest relief valve flow [m^3/s]; 1.67e-7 m^3/s = 0.01 L/min,
            0.05 % of the pump's 20 L/min: the relief valve stays shut in a healthy run.
        end_stop_penetration: Largest travel past an end stop [m]; 1 µm: contact of
            any real consequence compresses the stop by far more.
        end_stop_energy: Without the strokes in ``info`` (a record read back from
            CSV): largest end-stop spring energy or dissipated end-stop energy [J].
    """

    window: float = 0.5
    min_frequency: float = 5.0
    min_cycles: float = 3.0
    angle_amplitude: float = math.radians(0.05)
    rod_force_amplitude: float = 500.0
    motor_torque_amplitude: float = 1.0
    sustain_ratio: float = 0.7
    reference_rest: float = 1e-6
    settle_time: float = 0.3
    settled_error: float = math.radians(0.25)
    final_error: float = math.radians(0.5)
    saturation_level: float = 0.99
    saturation_share: float = 0.2
    cavitation_events: int = 0
    relief_flow: float = 0.01 / 6e4
    end_stop_penetration: float = 1e-6
    end_stop_energy: float = 1e-6

    def __post_init__(self) -> None:
        for name in (
            "window",
            "min_frequency",
            "min_cycles",
            "angle_amplitude",
            "rod_force_amplitude",
            "motor_torque_amplitude",
            "reference_rest",
            "settled_error",
            "final_error",
            "saturation_level",
        ):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0.0):
                raise ParameterError(f"HealthThresholds.{name}", value, "finite and > 0")
        for name in ("settle_time", "relief_flow", "end_stop_penetration", "end_stop_energy", "cavitation_events"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value >= 0.0):
                raise ParameterError(f"HealthThresholds.{name}", value, "finite and >= 0")
        for name in ("sustain_ratio", "saturation_share"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and 0.0 < value <= 1.0):
                raise ParameterError(f"HealthThresholds.{name}", value, "in (0, 1]")

    @property
    def force_amplitudes(self) -> tuple[float, float, float]:
        """Amplitude floors of the actuator_force columns (pitch rod, swing rod, motor) [N, N, N.m]."""
        return (self.rod_force_amplitude, self.rod_force_amplitude, self.motor_torque_amplitude)


DEFAULT_THRESHOLDS = HealthThresholds()
"""The thresholds simulate() uses."""


@dataclass(frozen=True)
class Oscillation:
    """The strongest oscillation of one signal in the final window (:func:`dominant_oscillation`).

    Attributes:
        frequency: [Hz].
        amplitude: Of the fitted sinusoid over the whole window (signal units).
        early: Its amplitude over the first half of the window.
        late: Its amplitude over the second half.
        crossing_frequency: Half the rate of the detrended signal's zero crossings
            (:func:`crossing_frequency`, hysteresis half the amplitude) [Hz]. For a
            growing oscillation (late > early) the signal, less its mean over one period, is
            first divided by its envelope (the largest |value| within one period) and the
            hysteresis is half of that:
            against one band for the whole window the small early cycles would stay inside
            a band set by the large late ones.
    """

    frequency: float
    amplitude: float
    early: float
    late: float
    crossing_frequency: float

    @property
    def regular(self) -> bool:
        """True if the zero crossings count the same frequency as the spectrum (within REGULARITY).

        A spectral peak that is the leakage of slower, larger motion (or of a transient)
        has far fewer crossings than the peak's frequency implies.
        """
        return abs(self.crossing_frequency - self.frequency) <= REGULARITY * self.frequency

    def sustained(self, floor: float, ratio: float) -> bool:
        """True if regular, above the floor in its second half, and not decaying faster than ratio.

        A steady or decaying one must also be above the floor over the whole window; a growing
        one (late > early, an instability) only where it has grown to, the second half.
        """
        whole = self.amplitude > floor or self.late > self.early
        return self.regular and whole and self.late > floor and self.late >= ratio * self.early


def sine_amplitude(t: np.ndarray, y: np.ndarray, frequency: float) -> float:
    """Amplitude of the least-squares fit y ≈ c0 + c1·t + a·cos(2πft) + b·sin(2πft).

    Args:
        t: Times (n,) [s].
        y: Samples (n,).
        frequency: f [Hz].

    Returns:
        √(a² + b²) (units of y).
    """
    tt = t - t[0]
    w = 2.0 * math.pi * frequency * tt
    basis = np.column_stack([np.ones_like(tt), tt, np.cos(w), np.sin(w)])
    coef, *_ = np.linalg.lstsq(basis, y, rcond=None)
    return float(math.hypot(coef[2], coef[3]))


def dominant_oscillation(t: np.ndarray, y: np.ndarray, f_low: float, f_high: float) -> Oscillation | None:
    """The strongest sinusoid of y in the band [f_low, f_high] (uniform samples).

    The linearly detrended, Hann-windowed signal is Fourier transformed (zero padded
    8×); the largest local maximum of the magnitude in the band (a true peak: the
    leakage of slower motion into the band's lowest bins is not one) is refined by a parabola through the log magnitudes
    of it and its neighbours, and the amplitude at that frequency is fitted by least
    squares (:func:`sine_amplitude`) over the whole signal and each half.

    Args:
        t: Uniform times (n,) [s].
        y: Samples (n,).
        f_low: Band [Hz].
        f_high: Band [Hz].

    Returns:
        The oscillation, or None if the band holds no spectral peak or y is a straight line.
    """
    n = len(t)
    dt = float(t[1] - t[0])
    tt = t - t[0]
    trend = np.polyfit(tt, y, 1)
    resid = y - np.polyval(trend, tt)
    if not np.any(resid):
        return None
    n_fft = 8 * n
    spectrum = np.abs(np.fft.rfft(resid * np.hanning(n), n_fft))
    freqs = np.fft.rfftfreq(n_fft, dt)
    inner = np.arange(1, len(spectrum) - 1)
    peaks = inner[(spectrum[inner] > spectrum[inner - 1]) & (spectrum[inner] >= spectrum[inner + 1])]
    band = peaks[(freqs[peaks] >= f_low) & (freqs[peaks] <= f_high)]
    if band.size == 0:
        return None
    k = int(band[np.argmax(spectrum[band])])
    f = float(freqs[k])
    if np.all(spectrum[k - 1 : k + 2] > 0.0):
        a, b, c = np.log(spectrum[k - 1 : k + 2])
        denom = a - 2.0 * b + c
        if denom < 0.0:
            f += 0.5 * (a - c) / denom * float(freqs[1] - freqs[0])
    half = n // 2
    amplitude = sine_amplitude(t, y, f)
    early = sine_amplitude(t[:half], y[:half], f)
    late = sine_amplitude(t[half:], y[half:], f)
    if late > early:  # growing: against its own envelope (see Oscillation.crossing_frequency)
        period = max(1, round(1.0 / (f * dt)))
        pad = (period // 2, period - 1 - period // 2)
        windows = np.lib.stride_tricks.sliding_window_view(np.pad(y, pad, mode="edge"), period)
        # About its mean over one period: a line fitted through the whole window can be larger than the early cycles.
        local = y - windows.mean(axis=1)
        padded = np.pad(np.abs(local), pad, mode="edge")
        envelope = np.lib.stride_tricks.sliding_window_view(padded, period).max(axis=1)
        crossings = crossing_frequency(t, local / np.maximum(envelope, np.finfo(float).tiny), 0.5)
    else:
        crossings = crossing_frequency(t, resid, 0.5 * amplitude)
    return Oscillation(f, amplitude, early, late, crossings)


def crossing_frequency(t: np.ndarray, y: np.ndarray, hysteresis: float) -> float:
    """Frequency [Hz] counted from the zero crossings of y with a hysteresis band (a Schmitt trigger).

    y is +1 above +hysteresis, −1 below −hysteresis and keeps its last sign in
    between; each sign change is one half period.

    Args:
        t: Times (n,) [s].
        y: Samples (n,), oscillating about 0.
        hysteresis: Half-width of the band [units of y], > 0.

    Returns:
        (number of sign changes) / (2 × time span).
    """
    state = np.where(y > hysteresis, 1, np.where(y < -hysteresis, -1, 0))
    known = np.flatnonzero(state)
    if known.size < 2:
        return 0.0
    changes = np.count_nonzero(np.diff(state[known]))
    return float(changes / (2.0 * (t[-1] - t[0])))


def _final_window(result: SimResult, th: HealthThresholds) -> tuple[np.ndarray, float, float, float] | None:
    """(mask of the final window, its length [s], the band [Hz]) or None if too short for a spectrum."""
    t = result.t
    if len(t) < 2 * _MIN_WINDOW_SAMPLES:
        return None
    window = min(th.window, 0.5 * result.duration)
    mask = t >= t[-1] - window - 1e-9 * max(1.0, abs(float(t[-1])))
    if np.count_nonzero(mask) < _MIN_WINDOW_SAMPLES:
        return None
    dt = float(t[1] - t[0])
    f_low = max(th.min_frequency, th.min_cycles / window)
    f_high = _BAND_TOP / dt
    if f_high <= f_low:
        return None
    return mask, window, f_low, f_high


def oscillation_warnings(result: SimResult, th: HealthThresholds = DEFAULT_THRESHOLDS) -> list[str]:
    """Sustained oscillations (limit cycles) of each axis's tracking error and actuator force.

    Args:
        result: The run.
        th: Thresholds.

    Returns:
        At most one sentence per axis.
    """
    found = _final_window(result, th)
    if found is None:
        return []
    mask, window, f_low, f_high = found
    t = result.t[mask]
    open_loop = bool(result.info.get("open_loop", False))
    angle = result.q[mask] if open_loop else result.tracking_error[mask]
    ref = result.q_ref[mask]
    force = result.actuator_force[mask]
    out = []
    for i, (axis, f_floor, f_name, f_unit) in enumerate(_axes(result, th)):
        osc = dominant_oscillation(t, angle[:, i], f_low, f_high)
        if osc is not None and osc.sustained(th.angle_amplitude, th.sustain_ratio):
            tracked = not open_loop and sine_amplitude(t, ref[:, i], osc.frequency) >= osc.amplitude
            if not tracked:
                f_amp = sine_amplitude(t, force[:, i], osc.frequency)
                out.append(
                    f"{axis}: sustained oscillation {osc.frequency:.1f} Hz, {math.degrees(osc.amplitude):.3g} deg "
                    f"amplitude over the last {window:.2f} s ({f_name} {_force_text(f_amp, f_unit)} amplitude; "
                    f"threshold {math.degrees(th.angle_amplitude):.3g} deg)"
                )
                continue
        osc = dominant_oscillation(t, force[:, i], f_low, f_high)
        if osc is not None and osc.sustained(f_floor, th.sustain_ratio):
            ref_amp = 0.0 if open_loop else sine_amplitude(t, ref[:, i], osc.frequency)
            if ref_amp < th.angle_amplitude:
                a_amp = sine_amplitude(t, angle[:, i], osc.frequency)
                out.append(
                    f"{axis}: sustained {f_name} oscillation {osc.frequency:.1f} Hz, "
                    f"{_force_text(osc.amplitude, f_unit)} amplitude over the last {window:.2f} s "
                    f"(angle {math.degrees(a_amp):.3g} deg; threshold {_force_text(f_floor, f_unit)})"
                )
    return out


def _force_text(value: float, unit: str) -> str:
    """A force [N] (in kN from 1 kN) or torque [N.m] with 3 significant digits."""
    if unit == "N" and abs(value) >= 1e3:
        return f"{value / 1e3:.3g} kN"
    return f"{value:.3g} {unit}"


def tracking_warnings(result: SimResult, th: HealthThresholds = DEFAULT_THRESHOLDS) -> list[str]:
    """Tracking errors that do not settle after the reference has come to rest, and large final errors.

    Args:
        result: The run.
        th: Thresholds.

    Returns:
        Sentences naming the axis, the error and the threshold.
    """
    if result.info.get("open_loop", False) or len(result.t) == 0:
        return []
    t = result.t
    err = np.abs(result.tracking_error)
    moving = np.abs(result.q_ref - result.q_ref[-1]) > th.reference_rest
    out = []
    for i, axis in enumerate(result.axis_names):
        idx = np.flatnonzero(moving[:, i])
        t_rest = float(t[idx[-1] + 1]) if idx.size else float(t[0])
        later = t >= t_rest + th.settle_time - 1e-9
        if t[-1] - t_rest >= th.settle_time - 1e-9 and np.any(later):
            worst = float(err[later, i].max())
            if worst > th.settled_error:
                out.append(
                    f"{axis}: tracking error has not settled: up to {math.degrees(worst):.3g} deg after "
                    f"t = {t_rest + th.settle_time:.3f} s, {th.settle_time:g} s after the reference came to rest "
                    f"(threshold {math.degrees(th.settled_error):.3g} deg)"
                )
        if err[-1, i] > th.final_error:
            out.append(
                f"{axis}: final tracking error {math.degrees(err[-1, i]):.3g} deg (q = "
                f"{math.degrees(result.q[-1, i]):.4g} deg, reference {math.degrees(result.q_ref[-1, i]):.4g} deg; "
                f"threshold {math.degrees(th.final_error):.3g} deg)"
            )
    return out


def saturation_warnings(result: SimResult, th: HealthThresholds = DEFAULT_THRESHOLDS) -> list[str]:
    """Valve commands pinned at their limit for a large share of a closed-loop run.

    Args:
        result: The run.
        th: Thresholds.

    Returns:
        One sentence per saturated axis.
    """
    if result.info.get("open_loop", False) or len(result.t) == 0:
        return []
    share = np.mean(np.abs(result.command) >= th.saturation_level, axis=0)
    return [
        f"{axis}: valve command saturated (|u| >= {th.saturation_level:g}) in {100.0 * share[i]:.1f} % of the "
        f"samples (threshold {100.0 * th.saturation_share:g} %)"
        for i, axis in enumerate(result.axis_names)
        if share[i] > th.saturation_share
    ]


def hydraulic_warnings(result: SimResult, th: HealthThresholds = DEFAULT_THRESHOLDS) -> list[str]:
    """Cavitation, relief valve flow and end-stop contact.

    The cavitation floor is ``info["cavitation_pressure"]`` (set by simulate(): p_v +
    CAVITATION_BAND × width of the run's fluid), else that of the default fluid; the
    strokes are ``info["strokes"]``, else the end-stop energies are used.

    Args:
        result: The run.
        th: Thresholds.

    Returns:
        Sentences naming the node or axis, the value and the threshold.
    """
    out = []
    fluid = Fluid()
    floor = float(
        result.info.get("cavitation_pressure", fluid.vapour_pressure + CAVITATION_BAND * fluid.cavitation_width)
    )
    nodes = sorted(set(result.cavitation_events) | set(result.min_pressure), key=_node_order)
    bad = []
    for node in nodes:
        n = int(result.cavitation_events.get(node, 0))
        p_min = float(result.min_pressure.get(node, math.inf))
        if n > th.cavitation_events or p_min < floor:
            bad.append(f"{node} {n} event{'s' if n != 1 else ''}, down to {p_min / 1e6:.4f} MPa")
    if bad:
        out.append(
            f"cavitation: {'; '.join(bad)} (cavitating below {floor / 1e6:.4f} MPa: vapour pressure + "
            f"{CAVITATION_BAND:g} cavitation widths; "
            f"threshold {th.cavitation_events} events)"
        )
    relief = result.flows.get("relief")
    if relief is not None and relief.size and float(relief.max()) > th.relief_flow:
        volume = result.volume.get("relief_volume")
        total = f", {float(volume[-1]) * 1e3:.4g} L over the run" if volume is not None and volume.size else ""
        out.append(
            f"relief valve open: peak flow {float(relief.max()) * 6e4:.4g} L/min{total} "
            f"(threshold {th.relief_flow * 6e4:.3g} L/min)"
        )
    out.extend(_end_stop_warnings(result, th))
    return out


def _node_order(node: str) -> tuple[int, str]:
    return (PRESSURE_NAMES.index(node) if node in PRESSURE_NAMES else len(PRESSURE_NAMES), node)


def _end_stop_warnings(result: SimResult, th: HealthThresholds) -> list[str]:
    strokes = result.info.get("strokes")
    if strokes is not None and len(result.t):
        dt = float(result.t[1] - result.t[0]) if len(result.t) > 1 else 0.0
        out = []
        for i, stroke in enumerate(strokes):
            x = result.s[:, i]
            below, beyond = -x, x - float(stroke)
            depth = float(max(below.max(), beyond.max()))
            if depth > th.end_stop_penetration:
                side = "retracted" if below.max() >= beyond.max() else "extended"
                n_contact = int(np.count_nonzero((below > 0.0) | (beyond > 0.0)))
                out.append(
                    f"{result.axis_names[i]}: end-stop contact: {depth * 1e3:.4g} mm past the {side} stop, "
                    f"{n_contact * dt * 1e3:.4g} ms in contact (threshold {th.end_stop_penetration * 1e3:.3g} mm)"
                )
        return out
    springs = result.energy.get("end_stop_springs")
    loss = result.energy.get("end_stop_loss")
    stored = float(springs.max()) if springs is not None and springs.size else 0.0
    lost = float(loss[-1]) if loss is not None and loss.size else 0.0
    if max(stored, lost) > th.end_stop_energy:
        return [
            f"end-stop contact: up to {stored:.4g} J in the stop springs, {lost:.4g} J dissipated "
            f"(threshold {th.end_stop_energy:.3g} J)"
        ]
    return []


def command_warnings(result: SimResult) -> list[str]:
    """Commands outside [-1, 1] that simulate() clipped (``info["clipped_commands"]``).

    Args:
        result: The run.

    Returns:
        One sentence, or none.
    """
    n = int(result.info.get("clipped_commands", 0))
    if n <= 0:
        return []
    total = int(result.info.get("command_samples", 0))
    source = result.info.get("command_source", "the controller")
    return [f"{source} returned commands outside [-1, 1] at {n} of {total} samples; clipped"]


def run_warnings(result: SimResult, thresholds: HealthThresholds = DEFAULT_THRESHOLDS) -> list[str]:
    """Everything that makes a run unhealthy, one short sentence each (empty for a healthy run).

    Args:
        result: The run (any engine; also a record read back with ``SimResult.from_csv``).
        thresholds: The thresholds.

    Returns:
        Warnings in the order: clipped commands, oscillations, tracking, saturation,
        cavitation, relief flow, end-stop contact.
    """
    if not isinstance(thresholds, HealthThresholds):
        raise ArgumentTypeError("thresholds", thresholds, "HealthThresholds")
    return [
        *command_warnings(result),
        *oscillation_warnings(result, thresholds),
        *tracking_warnings(result, thresholds),
        *saturation_warnings(result, thresholds),
        *hydraulic_warnings(result, thresholds),
    ]


__all__ = [
    "DEFAULT_THRESHOLDS",
    "HealthThresholds",
    "Oscillation",
    "command_warnings",
    "dominant_oscillation",
    "hydraulic_warnings",
    "oscillation_warnings",
    "run_warnings",
    "saturation_warnings",
    "sine_amplitude",
    "tracking_warnings",
]

"""Joint-angle sensors and joint-space position controllers for the wrist.

The loop a simulation closes at each controller sample instant t_k::

    q_meas = sensors.measure(t_k, q(t_k))                 # encoders: hold, quantise, noise
    u      = controller.update(t_k, q_meas, ref.sample(t_k))   # spool commands (3,) in [-1, 1]

``u`` is held (zero-order hold) until the next instant t_k + 1/controller.sample_rate.
Any object with the members of :class:`Controller` can stand in for the built-in
:class:`PIDController`.

Sign convention: a positive command opens the valve P→A and extends the cylinder
(or turns the roll motor positive); α and β grow with the strokes (linkage ratio
D = dq/dx > 0) and γ with the motor angle, so a positive joint error asks for a
positive command on every axis.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import numpy as np

from ..errors import ArgumentTypeError, InputShapeError, OutOfRangeError, ParameterError, UsageError, real_array
from ..trajectory import ReferenceSample, _vec3

if TYPE_CHECKING:
    from ..hydraulics.system import HydraulicParameters
    from ..model.wrist import Wrist

AXIS_NAMES = ("alpha", "beta", "gamma")
"""Joint axis names in the order of q and of the commands."""

_SAMPLE_TOLERANCE = 1e-6  # fraction of a sample period within which a call counts as "at" the instant


def _finite_time(t: Any) -> float:
    """A finite time [s], or ParameterError naming ``t``."""
    try:
        x = float(t)
    except (TypeError, ValueError):
        raise ArgumentTypeError("t", t, "a finite time [s]") from None
    if not math.isfinite(x):
        raise ParameterError("t", t, "a finite time [s]")
    return x


def _check(owner: str, name: str, value: Any, ok: bool, valid: str) -> None:
    """Raise ParameterError("owner.name", value, valid) unless ok."""
    if not ok:
        raise ParameterError(f"{owner}.{name}", value, valid)


def _vector(name: str, value: Any, n: int) -> np.ndarray:
    """A finite float vector of shape (n,) (a read-only copy): :func:`~wristdyn.trajectory._vec3` for n = 3."""
    if n == 3:
        return _vec3(name, value)
    arr = np.array(real_array(name, value, f"{n} finite numbers (shape ({n},))"), dtype=float)
    if arr.shape != (n,):
        raise InputShapeError(name, arr.shape, f"shape ({n},)")
    if not np.all(np.isfinite(arr)):
        raise ParameterError(name, arr.tolist(), "finite (no NaN or inf)")
    arr.flags.writeable = False
    return arr


def _is_real(value: Any) -> bool:
    """A real number (numpy scalars included), not a bool."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool | np.bool_)


# --- sensors -------------------------------------------------------------------------------
@dataclass(frozen=True)
class SensorParameters:
    """One joint-angle sensor channel.

    The defaults are a 14-bit absolute encoder sampled at 1 kHz; see
    :data:`PITCH_SENSOR`, :data:`SWING_SENSOR` and :data:`ROLL_SENSOR`.

    Attributes:
        resolution: Quantisation step [rad], >= 0 (0: no quantisation).
        noise_std: Standard deviation of the additive Gaussian noise [rad], >= 0.
        sample_rate: Sampling rate [Hz], > 0 (``math.inf``: a new sample at every
            call, no hold).
    """

    resolution: float = 2.0 * math.pi / 2**14
    noise_std: float = 5e-5
    sample_rate: float = 1000.0

    def __post_init__(self) -> None:
        name = type(self).__name__
        r, n, f = self.resolution, self.noise_std, self.sample_rate
        _check(name, "resolution", r, _is_real(r) and math.isfinite(r) and r >= 0.0, "finite and >= 0 [rad]")
        _check(name, "noise_std", n, _is_real(n) and math.isfinite(n) and n >= 0.0, "finite and >= 0 [rad]")
        _check(name, "sample_rate", f, _is_real(f) and f > 0.0 and not math.isnan(f), "> 0 [Hz] (inf: no hold)")

    @classmethod
    def encoder(cls, bits: int, noise_std: float = 0.0, sample_rate: float = 1000.0) -> SensorParameters:
        """An absolute encoder of ``bits`` bits per turn: resolution 2π/2**bits [rad].

        Args:
            bits: Resolution in bits per revolution, 1..32.
            noise_std: Noise standard deviation [rad].
            sample_rate: Sampling rate [Hz].
        """
        if not (isinstance(bits, int) and not isinstance(bits, bool) and 1 <= bits <= 32):
            raise ParameterError("bits", bits, "an integer in [1, 32]")
        return cls(2.0 * math.pi / 2**bits, noise_std, sample_rate)


PITCH_SENSOR = SensorParameters.encoder(14, noise_std=5e-5, sample_rate=1000.0)
"""Pitch angle α: 14-bit absolute encoder (3.8e-4 rad steps), 5e-5 rad noise, 1 kHz."""

SWING_SENSOR = SensorParameters.encoder(14, noise_std=5e-5, sample_rate=1000.0)
"""Side-swing angle β: 14-bit absolute encoder, 5e-5 rad noise, 1 kHz."""

ROLL_SENSOR = SensorParameters.encoder(16, noise_std=0.0, sample_rate=1000.0)
"""Roll angle γ: 16-bit encoder (9.6e-5 rad steps, turns counted), no noise, 1 kHz."""

IDEAL_SENSOR = SensorParameters(resolution=0.0, noise_std=0.0, sample_rate=math.inf)
"""A perfect channel: no quantisation, no noise, no hold."""


class AngleSensors:
    """The three joint-angle sensors (α, β, γ).

    Each channel samples at its own rate, the first sample at t = 0 and then at
    k/sample_rate; between its instants it holds the last sample. A sample is
    ``round(q/resolution)·resolution + noise_std·N(0, 1)``: quantised, then
    Gaussian noise from ``numpy.random.default_rng(seed)`` (one draw per channel
    per sample, in axis order). The angle passed to :meth:`measure` stands for the
    angle at the latest sample instant, so call it at (or just after) the
    instants. The roll channel counts turns: γ is measured unwrapped.

    Measurements are deterministic for a given seed and call sequence; calls must
    not go back in time (call :meth:`reset` to start again).

    Attributes:
        params: The channel parameters, one per joint (the wrist's: α, β, γ).
        seed: Seed of the noise generator.
    """

    def __init__(
        self,
        params: Sequence[SensorParameters] | None = None,
        seed: int = 0,
        *,
        channels: int = 3,
    ) -> None:
        """Set up the sensors.

        Args:
            params: Parameters of the channels, one per joint; None for the wrist's defaults
                (:data:`PITCH_SENSOR`, :data:`SWING_SENSOR`, :data:`ROLL_SENSOR`).
            seed: Seed of the noise generator [-].
            channels: The number of channels params must have (the wrist's three; a mechanism
                of n actuators: n).

        Raises:
            UsageError: If params is not a tuple of ``channels`` SensorParameters.
            ParameterError: If seed is not a non-negative integer.
        """
        chosen = (PITCH_SENSOR, SWING_SENSOR, ROLL_SENSOR) if params is None else params
        if not (
            isinstance(chosen, tuple | list)
            and len(chosen) == channels
            and all(isinstance(p, SensorParameters) for p in chosen)
        ):
            names = " (alpha, beta, gamma) or None" if channels == 3 else ""
            raise UsageError("params", params, f"a tuple of {channels} SensorParameters{names}")
        if not (isinstance(seed, int | np.integer) and not isinstance(seed, bool) and seed >= 0):
            raise ParameterError("seed", seed, "an integer >= 0")
        self.params: tuple[SensorParameters, ...] = tuple(chosen)
        self.seed = int(seed)
        self.reset()

    @classmethod
    def ideal(cls, n: int = 3) -> AngleSensors:
        """Perfect sensors of n channels: ``measure(t, q)`` returns q exactly (no quantisation, noise or hold)."""
        return cls((IDEAL_SENSOR,) * n, channels=n)

    def reset(self) -> None:
        """Restart the noise stream and forget the held samples (the next call samples)."""
        n = len(self.params)
        self._rng = np.random.default_rng(self.seed)
        self._held = np.zeros(n)
        self._next = [-math.inf] * n  # next sample index per channel (-inf: sample now)
        self._t_last = -math.inf

    def _sample(self, i: int, value: float) -> float:
        p = self.params[i]
        y = value if p.resolution == 0.0 else round(value / p.resolution) * p.resolution
        if p.noise_std > 0.0:
            y += p.noise_std * float(self._rng.standard_normal())
        return y

    def measure(self, t: float, q: np.ndarray) -> np.ndarray:
        """Measured joint angles at time t.

        Args:
            t: Time [s], >= the previous call's time.
            q: True joint angles (one per channel; the wrist's α, β, γ) [rad].

        Returns:
            Measured angles (n,) [rad].

        Raises:
            ParameterError: If t or q is not finite.
            InputShapeError: If q is not of shape (n,).
            OutOfRangeError: If t is earlier than the previous call's time.
        """
        t = _finite_time(t)
        arr = _vector("q", q, len(self.params))
        if t < self._t_last:
            raise OutOfRangeError("t", t, self._t_last, math.inf, "s")
        self._t_last = t
        for i, p in enumerate(self.params):
            if math.isinf(p.sample_rate):
                self._held[i] = self._sample(i, float(arr[i]))
                continue
            position = t * p.sample_rate
            if position >= self._next[i] - _SAMPLE_TOLERANCE:
                self._held[i] = self._sample(i, float(arr[i]))
                self._next[i] = math.floor(position + _SAMPLE_TOLERANCE) + 1.0
        return self._held.copy()


# --- controller protocol ------------------------------------------------------------------
@runtime_checkable
class Controller(Protocol):
    """The plug-in protocol for joint controllers (the built-in one is :class:`PIDController`).

    A simulation calls :meth:`reset` once at the start, then :meth:`update` at
    every sample instant t_k = t_0 + k/sample_rate and holds the returned command
    until the next one. Any class with these three members works; no base class
    is needed (``isinstance(obj, Controller)`` checks that the members exist).
    ``reset`` may also take an optional keyword ``initial_command`` (3,) [-], the
    spool openings that hold the plant at the start; :class:`PIDController` does,
    and a simulation may pass it when the signature has it.

    Example:
        >>> import numpy as np
        >>> class Proportional:
        ...     sample_rate = 500.0  # [Hz]
        ...     def reset(self, t, q_measured):
        ...         pass
        ...     def update(self, t, q_measured, reference):
        ...         return np.clip(10.0 * (reference.q - q_measured), -1.0, 1.0)
        >>> isinstance(Proportional(), Controller)
        True
    """

    @property
    def sample_rate(self) -> float:
        """Rate at which :meth:`update` is called [Hz]."""
        ...

    def reset(self, t: float, q_measured: np.ndarray) -> None:
        """Start (or restart) the controller.

        Args:
            t: Start time [s].
            q_measured: Measured joint angles (3,) [rad].
        """
        ...

    def update(self, t: float, q_measured: np.ndarray, reference: ReferenceSample) -> np.ndarray:
        """One control step.

        Args:
            t: Sample time [s].
            q_measured: Measured joint angles (3,) [rad].
            reference: Joint reference q [rad], q̇ [rad/s], q̈ [rad/s^2] at t.

        Returns:
            Spool commands (pitch, swing, roll) (3,) [-], each in [−1, 1].
        """
        ...


# --- PID -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class PIDGains:
    """Gains of one axis's PID position loop (command u is the normalised spool opening).

    u = kp·e + ki·∫e dt − kd·(dq_meas/dt, low-pass filtered) [+ feedforward],
    saturated to ±output_limit, with e = q_ref − q_meas.

    Attributes:
        kp: Proportional gain [1/rad], >= 0.
        ki: Integral gain [1/(rad.s)], >= 0.
        kd: Derivative gain on the measurement [s/rad], >= 0.
        derivative_filter: Cut-off of the first-order low-pass on the measured
            rate [Hz], > 0.
        output_limit: Command saturation [-], in (0, 1].
    """

    kp: float
    ki: float = 0.0
    kd: float = 0.0
    derivative_filter: float = 50.0
    output_limit: float = 1.0

    def __post_init__(self) -> None:
        name = type(self).__name__
        for field_name in ("kp", "ki", "kd"):
            v = getattr(self, field_name)
            _check(name, field_name, v, _is_real(v) and math.isfinite(v) and v >= 0.0, "finite and >= 0")
        f, lim = self.derivative_filter, self.output_limit
        _check(name, "derivative_filter", f, _is_real(f) and math.isfinite(f) and f > 0.0, "finite and > 0 [Hz]")
        _check(name, "output_limit", lim, _is_real(lim) and 0.0 < lim <= 1.0, "in (0, 1]")


PITCH_GAINS = PIDGains(kp=7.5, ki=22.0, kd=0.01, derivative_filter=50.0, output_limit=1.0)
"""Default pitch gains: velocity gain c ≈ 6.7 rad/s per unit command -> c·kp ≈ 50 1/s (≈ 8 Hz)."""

SWING_GAINS = PIDGains(kp=10.0, ki=30.0, kd=0.014, derivative_filter=50.0, output_limit=1.0)
"""Default side-swing gains: c ≈ 5.0 rad/s per unit command -> c·kp ≈ 50 1/s (≈ 8 Hz)."""

ROLL_GAINS = PIDGains(kp=0.25, ki=0.75, kd=0.0, derivative_filter=50.0, output_limit=1.0)
"""Default roll gains: c ≈ 157 rad/s per unit command -> c·kp ≈ 39 1/s (≈ 6 Hz), gain margin ≈ 2.3."""

DEFAULT_GAINS: tuple[PIDGains, PIDGains, PIDGains] = (PITCH_GAINS, SWING_GAINS, ROLL_GAINS)
"""Default (pitch, swing, roll) gains of :class:`PIDController`."""


class PIDController:
    """Per-axis discrete PID position control in joint space, optional model feedforward.

    At each :meth:`update` (nominally every 1/sample_rate), per axis, with
    e = q_ref − q_meas and Δt the time since the previous update::

        rate   ← a·rate + (1 − a)·(q_meas − q_prev)/Δt,   a = exp(−2π·f_d·Δt)
        I      ← I + e·Δt            (conditional integration, below)
        u      = clip(kp·e + ki·I − kd·rate + u_ff, −output_limit, +output_limit)

    (plus the optional start bias of :meth:`reset`). The derivative acts on the
    filtered measured rate (no kick on reference steps).
    Anti-windup is **conditional integration**: an axis does not integrate in a
    step when the unsaturated output with the new integral would exceed the limit
    and the error has the same sign as that output (it still integrates when the
    error drives the output back out of saturation). The first update after
    :meth:`reset` at the reset time has Δt = 0: no integration, no rate update.
    Without an explicit reset, the first update resets at its own t and q_meas.

    Default gains (:data:`DEFAULT_GAINS`). The command is the spool opening; an
    axis behaves, below the hydraulic resonance, like an integrator
    q̇ ≈ c·u with c = D·ẋ(u = 1), and the proportional loop then has the
    bandwidth c·kp/(2π) [Hz]. From :func:`wristdyn.hydraulics.default_hydraulics`
    (20 L/min servo valves at 35 bar per land, 16 MPa supply, 40/22 mm cylinders,
    10 cm³/rev motor) and the shipped wrist's ratios:

    - pitch: rod speed per unit opening 0.49 m/s extending, 0.40 m/s retracting
      (no load; gravity needs < 1 % of the stall force), D1 ≈ 15 rad/m at α = 0
      (14–22 rad/m over the range): c ≈ 6.7 rad/s. kp = 7.5 /rad gives
      c·kp ≈ 50 1/s, an 8 Hz loop (5–12 Hz over the range and directions),
      well below the hydraulic resonance (≈ 85 Hz with the 88 kg equivalent rod
      mass) and the 60 Hz valve.
    - swing: D2 ≈ 11 rad/m: c ≈ 5.0 rad/s; kp = 10 /rad, again ≈ 8 Hz.
    - roll: the motor turns at ≈ 157 rad/s per unit opening (1500 rpm), so kp is
      small: kp = 0.25 /rad gives c·kp ≈ 39 1/s (≈ 6 Hz). Its oil column
      resonates with the small roll inertia (≈ 26 Hz, lightly damped), which
      caps c·kp near 2ζ·ω_h; kd = 0, since a rate term only raises the gain there.
    - ki = 3·kp [1/(rad.s)] on every axis: the integral corner (3 rad/s) sits a
      decade or more below the crossover, costing < 10° of phase margin, and
      removes the steady error of friction, leakage and valve offsets.
    - Checked on the full nonlinear plant (:mod:`wristdyn.sim.simulation`, default
      circuit, 0.02 rad steps at α = 5°, β = −5°): 63 % rise in 16 ms (pitch),
      19 ms (swing), 33 ms (roll) with ≤ 5 % overshoot; the roll loop overshoots
      63 % at kp = 0.5 and diverges at 0.6 (gain margin ≈ 2.3), pitch overshoots
      63 % at 3.3·kp.
    - kd ≈ 1.3 ms·kp on pitch and swing (c·kd ≈ 0.07: a modest rate damping that
      barely slows the loop), its rate filtered at 50 Hz, well below the 500 Hz
      Nyquist rate, so encoder noise (5e-5 rad) adds < 1e-3 to the command.

    These gains are a starting point for the default circuit; retune if the valves,
    supply or linkage change (the loop gain scales with rated flow, √p_S and D).

    Feedforward (``feedforward=True``): the reference is clipped into the joint
    limits (an axis clipped at a limit gets zero q̇ and q̈, since the clipped
    reference does not move), mapped to actuator space s, ṡ, s̈, and the rigid-body
    forces F = ``wrist.actuator_forces(s, ṡ, s̈)`` (cylinder bodies included when
    the URDF has them) are turned into the steady-state valve openings
    u_ff[i] = ``hydraulics.feedforward_command(i, F[i], ṡ[i])``, added before the
    saturation. u_ff is 0 at zero actuator speed (a closed critically-centred
    valve holds any load); seal friction is not fed forward.

    Attributes:
        wrist: The wrist (needed for feedforward), or None.
        hydraulics: The hydraulic circuit (needed for feedforward), or None.
        feedforward: Whether the model feedforward is added.
    """

    def __init__(
        self,
        wrist: Wrist | None,
        hydraulics: HydraulicParameters | None = None,
        gains: PIDGains | Sequence[PIDGains] | None = None,
        sample_rate: float = 1000.0,
        feedforward: bool = False,
    ) -> None:
        """Build the controller (call :meth:`reset` before the first update, or let it reset itself).

        Args:
            wrist: The wrist model (required for feedforward; may be None otherwise).
            hydraulics: Hydraulic parameters (required for feedforward).
            gains: One PIDGains for all three axes, one per axis (a wrist's three: pitch, swing,
                roll; with wrist None, any n for a mechanism of n actuators), or None for
                :data:`DEFAULT_GAINS`.
            sample_rate: Controller rate [Hz], > 0.
            feedforward: Add the model-based valve feedforward.

        Raises:
            ParameterError: On a non-positive sample rate.
            UsageError: On gains that are not PIDGains, or feedforward without a wrist or hydraulics.
            ArgumentTypeError: If feedforward is not a bool.
        """
        if not (_is_real(sample_rate) and math.isfinite(sample_rate) and sample_rate > 0.0):
            raise ParameterError("sample_rate", sample_rate, "finite and > 0 [Hz]")
        if gains is None:
            chosen: tuple[PIDGains, ...] = DEFAULT_GAINS
        elif isinstance(gains, PIDGains):
            chosen = (gains, gains, gains)
        elif isinstance(gains, Sequence) and len(gains) >= 1 and all(isinstance(g, PIDGains) for g in gains):
            chosen = tuple(gains)
        else:
            raise UsageError("gains", gains, "a PIDGains, one PIDGains per axis (pitch, swing, roll) or None")
        if (wrist is not None or feedforward) and len(chosen) != 3:
            raise UsageError("gains", gains, "three PIDGains (pitch, swing, roll) for a wrist")
        if not isinstance(feedforward, bool):
            raise ArgumentTypeError("feedforward", feedforward, "True or False")
        if feedforward and hydraulics is None:
            raise UsageError("hydraulics", None, "HydraulicParameters when feedforward=True")
        if feedforward and wrist is None:
            raise UsageError("wrist", None, "a Wrist when feedforward=True")
        self.wrist = wrist
        self.hydraulics = hydraulics
        self._gains = chosen
        self.feedforward = feedforward
        self._sample_rate = float(sample_rate)
        self._kp = np.array([g.kp for g in chosen])
        self._ki = np.array([g.ki for g in chosen])
        self._kd = np.array([g.kd for g in chosen])
        self._omega_d = np.array([2.0 * math.pi * g.derivative_filter for g in chosen])
        self._limit = np.array([g.output_limit for g in chosen])
        self._n = len(chosen)
        self._t_last: float | None = None
        self._q_prev = np.zeros(self._n)
        self._rate = np.zeros(self._n)
        self._integral = np.zeros(self._n)
        self._bias = np.zeros(self._n)
        self._command = np.zeros(self._n)
        self._u_ff = np.zeros(self._n)

    @property
    def sample_rate(self) -> float:
        """Controller rate [Hz]."""
        return self._sample_rate

    @property
    def gains(self) -> tuple[PIDGains, ...]:
        """Per-axis gains (the wrist's: pitch, swing, roll) (fixed at construction)."""
        return self._gains

    @property
    def last_command(self) -> np.ndarray:
        """The command of the latest update (3,) [-] (zeros after a reset)."""
        return self._command.copy()

    @property
    def last_feedforward(self) -> np.ndarray:
        """The feedforward part of the latest command (3,) [-], before saturation."""
        return self._u_ff.copy()

    @property
    def integral(self) -> np.ndarray:
        """The error integrals ∫e dt (3,) [rad.s]."""
        return self._integral.copy()

    @property
    def measured_rate(self) -> np.ndarray:
        """The filtered measured joint rates used by the derivative term (3,) [rad/s]."""
        return self._rate.copy()

    def reset(self, t: float, q_measured: np.ndarray, initial_command: np.ndarray | None = None) -> None:
        """Clear the integrators, the rate filter and the last command.

        Args:
            t: Start time [s].
            q_measured: Measured joint angles (3,) [rad] (the rate filter's starting point).
            initial_command: Optional bumpless start (3,) [-], e.g. the spool openings
                that hold the plant in equilibrium: the integral term starts at this
                value (ki·∫e = initial_command; on an axis with ki = 0 it is a constant
                bias until the next reset), so with zero error the first command
                equals it. Clipped to ±output_limit. None: start from 0.

        Raises:
            ParameterError: On non-finite or wrongly shaped inputs.
        """
        n = self._n
        self._t_last = _finite_time(t)
        self._q_prev = _vector("q_measured", q_measured, n)
        self._rate = np.zeros(n)
        self._integral = np.zeros(n)
        self._bias = np.zeros(n)
        self._command = np.zeros(n)
        self._u_ff = np.zeros(n)
        if initial_command is not None:
            u0 = np.clip(_vector("initial_command", initial_command, n), -self._limit, self._limit)
            has_i = self._ki > 0.0
            self._integral = np.where(has_i, u0 / np.where(has_i, self._ki, 1.0), 0.0)
            self._bias = np.where(has_i, 0.0, u0)
            self._command = u0

    def feedforward_command(self, reference: ReferenceSample) -> np.ndarray:
        """The model feedforward openings u_ff (3,) [-] of a reference (see the class notes).

        Args:
            reference: Joint reference q [rad], q̇ [rad/s], q̈ [rad/s^2].

        Raises:
            UsageError: If the controller has no wrist or no hydraulics.
        """
        if self.wrist is None or self.hydraulics is None:
            raise UsageError("feedforward", "wrist or hydraulics missing", "a Wrist and HydraulicParameters")
        wrist = self.wrist
        q_ref = np.asarray(reference.q, dtype=float)
        q = np.clip(q_ref, wrist.lower_limits, wrist.upper_limits)
        moving = q == q_ref
        qd = np.where(moving, reference.qd, 0.0)
        qdd = np.where(moving, reference.qdd, 0.0)
        s = wrist.actuator_from_joint(q, clip=True)
        # ṡ = D⁻¹·q̇ and s̈ = D⁻¹·(q̈ − D'·ṡ²), exactly Wrist.actuator_velocity_from_joint and
        # actuator_acceleration_from_joint, with the ratio evaluated once instead of three times.
        d, dd = wrist.actuator_ratio(s)
        sd = qd / d
        sdd = (qdd - dd * sd * sd) / d
        forces = wrist.actuator_forces(s, sd, sdd, cylinder_inertia=wrist.cylinder_bodies is not None)
        hyd = self.hydraulics
        return np.array([hyd.feedforward_command(i, float(forces[i]), float(sd[i])) for i in range(3)])

    def update(self, t: float, q_measured: np.ndarray, reference: ReferenceSample) -> np.ndarray:
        """One control step.

        Args:
            t: Sample time [s], >= the previous update's (or the reset's) time.
            q_measured: Measured joint angles (3,) [rad].
            reference: Joint reference at t.

        Returns:
            Spool commands (pitch, swing, roll) (3,) [-], within ±output_limit.

        Raises:
            ParameterError: On non-finite or wrongly shaped inputs.
            OutOfRangeError: If t is earlier than the previous update.
        """
        t = _finite_time(t)
        q = _vector("q_measured", q_measured, self._n)
        if not isinstance(reference, ReferenceSample):
            raise ArgumentTypeError("reference", reference, "a ReferenceSample")
        if self._t_last is None:
            self.reset(t, q)
        assert self._t_last is not None
        dt = t - self._t_last
        if dt < 0.0:
            raise OutOfRangeError("t", t, self._t_last, math.inf, "s")
        if dt > 0.0:
            a = np.exp(-self._omega_d * dt)
            self._rate = a * self._rate + (1.0 - a) * (q - self._q_prev) / dt
        error = reference.q - q
        u_ff = self.feedforward_command(reference) if self.feedforward else np.zeros(self._n)
        u_pd = self._kp * error - self._kd * self._rate + u_ff + self._bias
        candidate = self._integral + error * dt
        u_candidate = u_pd + self._ki * candidate
        winding = (np.abs(u_candidate) > self._limit) & (error * u_candidate > 0.0)
        self._integral = np.where(winding, self._integral, candidate)
        u = np.clip(u_pd + self._ki * self._integral, -self._limit, self._limit)
        self._t_last = t
        self._q_prev = q
        self._command = u
        self._u_ff = u_ff
        return u.copy()


__all__ = [
    "AXIS_NAMES",
    "DEFAULT_GAINS",
    "IDEAL_SENSOR",
    "PITCH_GAINS",
    "PITCH_SENSOR",
    "ROLL_GAINS",
    "ROLL_SENSOR",
    "SWING_GAINS",
    "SWING_SENSOR",
    "AngleSensors",
    "Controller",
    "PIDController",
    "PIDGains",
    "SensorParameters",
]

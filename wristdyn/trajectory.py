"""Joint-space reference trajectories for the wrist: q(t), q̇(t), q̈(t).

Every trajectory gives, at a time t [s], a :class:`ReferenceSample` with the joint
angles q = (α, β, γ) [rad], their rates q̇ [rad/s] and accelerations q̈ [rad/s^2].
The built-in trajectories compute q̇ and q̈ analytically (exactly); a plain callable
t -> q wrapped by :func:`as_trajectory` gets them by central finite differences.

Before its start a trajectory holds its first value and after its
:attr:`~Trajectory.end_time` its last one (periodic ones run for ever), so a
simulation may sample it at any time.

Example:
    >>> import numpy as np
    >>> from wristdyn.trajectory import MinimumJerk
    >>> ref = MinimumJerk(np.zeros(3), np.radians([20.0, -10.0, 90.0]), t0=0.5, duration=1.0)
    >>> bool(np.allclose(ref(2.0), np.radians([20.0, -10.0, 90.0])))
    True
"""

from __future__ import annotations

import bisect
import csv
import math
from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from scipy.interpolate import CubicHermiteSpline, PchipInterpolator

from .errors import ArgumentTypeError, InputShapeError, JointLimitError, ParameterError, UsageError, is_real, real_array
from .model.paper import angles_from_tool_direction

if TYPE_CHECKING:
    from .model.wrist import Wrist

ArrayLike = Sequence[float] | np.ndarray

AXIS_NAMES = ("alpha", "beta", "gamma")
"""Names of the three joint axes, in the order of q."""

VALIDATION_STEP = 1e-3
"""Default time step of :meth:`Trajectory.validate`'s dense sampling [s]."""

FINITE_DIFFERENCE_STEP = 1e-4
"""Step h of the central differences of :func:`as_trajectory` for callables [s]."""

_LIMIT_SLACK = 1e-12  # [rad]: round-off tolerated at a joint limit


# --- validation helpers ---------------------------------------------------------------
def _vec3(name: str, value: Any) -> np.ndarray:
    """A finite float vector of shape (3,) (a read-only copy), or ParameterError naming ``name``."""
    if isinstance(value, np.ndarray) and value.shape == (3,) and value.dtype == np.float64:
        arr = value.copy()  # fast path: the common case inside a simulation loop
        if math.isfinite(arr[0]) and math.isfinite(arr[1]) and math.isfinite(arr[2]):
            arr.flags.writeable = False
            return arr
    arr = np.array(real_array(name, value, "three finite numbers (shape (3,))"))  # a copy
    if arr.shape != (3,):
        raise InputShapeError(name, arr.shape, "shape (3,)")
    if not np.all(np.isfinite(arr)):
        raise ParameterError(name, arr.tolist(), "finite (no NaN or inf)")
    arr.flags.writeable = False
    return arr


def _per_axis(name: str, value: Any) -> np.ndarray:
    """A finite (3,) vector; a scalar is broadcast to the three axes."""
    arr = real_array(name, value, "a number or three numbers")
    if arr.shape == ():
        arr = np.full(3, float(arr))
    return _vec3(name, arr)


def _number(name: str, value: Any) -> float:
    """A finite real number, or ParameterError (ArgumentTypeError for a str, None, bool, ...) naming ``name``."""
    if not is_real(value):
        raise ArgumentTypeError(name, value, "a finite number")
    x = float(value)
    if not math.isfinite(x):
        raise ParameterError(name, value, "a finite number")
    return x


def _positive(name: str, value: Any, unit: str) -> float:
    """A finite number > 0, or ParameterError naming ``name``."""
    x = _number(name, value)
    if x <= 0.0:
        raise ParameterError(name, value, f"finite and > 0 [{unit}]")
    return x


def _time(t: Any) -> float:
    """Validate a sample time [s]."""
    return _number("t", t)


def _times_array(name: str, value: Any, min_len: int = 1) -> np.ndarray:
    """A 1-D, finite, strictly increasing time vector [s] (read-only copy)."""
    arr = np.array(real_array(name, value, "a 1-D sequence of finite numbers [s]"))  # a copy
    if arr.ndim != 1 or arr.size < min_len:
        raise InputShapeError(name, arr.shape, f"a 1-D sequence of at least {min_len} times [s]")
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        i = int(bad[0])
        raise ParameterError(f"{name}[{i}]", float(arr[i]), "a finite time [s]")
    steps = np.diff(arr)
    bad = np.flatnonzero(steps <= 0.0)
    if bad.size:
        i = int(bad[0]) + 1
        raise ParameterError(
            f"{name}[{i}]", float(arr[i]), f"> {name}[{i - 1}] = {arr[i - 1]!r} (times strictly increasing)"
        )
    arr.flags.writeable = False
    return arr


def _points_array(name: str, value: Any, n: int) -> np.ndarray:
    """A finite (n, 3) array of joint angles [rad] (read-only copy)."""
    arr = np.array(real_array(name, value, f"an ({n}, 3) array of joint angles [rad]"))  # a copy
    if arr.shape != (n, 3):
        raise InputShapeError(name, arr.shape, f"shape ({n}, 3): one (alpha, beta, gamma) row per time")
    bad = np.argwhere(~np.isfinite(arr))
    if bad.size:
        i, j = (int(k) for k in bad[0])
        raise ParameterError(f"{name}[{i}] ({AXIS_NAMES[j]})", float(arr[i, j]), "a finite angle [rad]")
    arr.flags.writeable = False
    return arr


def _sample_times(t: Any) -> np.ndarray:
    """A finite 1-D array of sample times [s]."""
    arr = np.atleast_1d(np.asarray(t, dtype=float))
    if arr.ndim != 1:
        raise InputShapeError("times", arr.shape, "a 1-D array of times [s]")
    if not np.all(np.isfinite(arr)):
        raise ParameterError("times", arr.tolist(), "finite times [s]")
    return arr


def _minimum_jerk_scalar(tau: float) -> tuple[float, float, float]:
    """Scalar :func:`_minimum_jerk` (τ clipped to [0, 1])."""
    x = min(1.0, max(0.0, tau))
    x2 = x * x
    return (
        x2 * x * (10.0 + x * (-15.0 + 6.0 * x)),
        30.0 * x2 * (1.0 - x) ** 2,
        60.0 * x * (1.0 - x) * (1.0 - 2.0 * x),
    )


def _minimum_jerk(tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The quintic blend s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ and its first two derivatives in τ.

    τ is clipped to [0, 1], so the blend holds 0 before and 1 after with zero
    derivatives.
    """
    x = np.clip(tau, 0.0, 1.0)
    x2 = x * x
    s = x2 * x * (10.0 + x * (-15.0 + 6.0 * x))
    s1 = 30.0 * x2 * (1.0 - x) ** 2
    s2 = 60.0 * x * (1.0 - x) * (1.0 - 2.0 * x)
    return s, s1, s2


# --- the sample and the base class ---------------------------------------------------------
@dataclass(frozen=True, eq=False)
class ReferenceSample:
    """The joint reference at one instant.

    Arrays are validated (shape (3,), finite) and stored as read-only float copies;
    equality is identity (compare the arrays with numpy).

    Attributes:
        q: Joint angles (α, β, γ) [rad].
        qd: Joint rates (α̇, β̇, γ̇) [rad/s].
        qdd: Joint accelerations (α̈, β̈, γ̈) [rad/s^2].
    """

    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "q", _vec3("ReferenceSample.q", self.q))
        object.__setattr__(self, "qd", _vec3("ReferenceSample.qd", self.qd))
        object.__setattr__(self, "qdd", _vec3("ReferenceSample.qdd", self.qdd))


class Trajectory(ABC):
    """A joint-space reference t -> (q, q̇, q̈) (the base of every trajectory).

    Subclasses implement :meth:`sample` and :attr:`end_time`; they may override
    :meth:`positions` with a vectorised version and :meth:`_checked_times` with
    times where extremes may lie (knots, waypoints).
    """

    @abstractmethod
    def sample(self, t: float) -> ReferenceSample:
        """The reference at time t.

        Args:
            t: Time [s] (any finite value; the trajectory holds its ends).

        Returns:
            q [rad], q̇ [rad/s], q̈ [rad/s^2].

        Raises:
            ParameterError: If t is not finite.
        """

    @property
    @abstractmethod
    def end_time(self) -> float:
        """Time after which the reference is constant, or one period of a periodic one [s]."""

    def __call__(self, t: float) -> np.ndarray:
        """Joint angles q(t) (3,) [rad].

        Args:
            t: Time [s].
        """
        return self.sample(t).q

    def positions(self, times: ArrayLike) -> np.ndarray:
        """Joint angles at many times (n, 3) [rad].

        Args:
            times: Sample times (n,) [s].
        """
        ts = _sample_times(times)
        return np.array([self.sample(float(t)).q for t in ts]).reshape(len(ts), 3)

    def sample_many(self, times: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q, q̇, q̈ at many times, each (n, 3) [rad, rad/s, rad/s^2] (vectorised where possible).

        Args:
            times: Sample times (n,) [s].

        Returns:
            (q, qd, qdd); row i equals :meth:`sample` at times[i].
        """
        ts = _sample_times(times)
        evaluate = getattr(self, "_eval", None)
        if evaluate is not None:
            q, qd, qdd = evaluate(ts)
            return np.asarray(q, dtype=float), np.asarray(qd, dtype=float), np.asarray(qdd, dtype=float)
        samples = [self.sample(float(t)) for t in ts]
        return (
            np.array([r.q for r in samples]).reshape(len(ts), 3),
            np.array([r.qd for r in samples]).reshape(len(ts), 3),
            np.array([r.qdd for r in samples]).reshape(len(ts), 3),
        )

    def _checked_times(self) -> np.ndarray:
        """Extra times [s] that :meth:`validate` checks besides its dense grid."""
        return np.zeros(0)

    def validate(self, wrist: Wrist, step: float = VALIDATION_STEP) -> None:
        """Check that α and β stay within the wrist's joint limits over [0, end_time].

        Samples q on a grid of ``step`` over [0, max(end_time, 0)] (end point
        included) plus the trajectory's own knots; γ is unbounded.

        Args:
            wrist: The wrist whose ``lower_limits`` / ``upper_limits`` apply.
            step: Grid spacing [s], > 0.

        Raises:
            JointLimitError: Naming the axis ("alpha" or "beta"), the sampled value
                farthest outside the limits and the range, if the reference leaves them.
            ParameterError: If the reference is not finite or step is not > 0.
        """
        dt = _positive("step", step, "s")
        t_end = max(float(self.end_time), 0.0)
        n = math.floor(t_end / dt + 1e-9) + 1
        grid = np.concatenate([np.arange(n) * dt, [t_end], self._checked_times()])
        grid = np.unique(grid[(grid >= 0.0) & (grid <= t_end)])
        q = self.positions(grid)
        if not np.all(np.isfinite(q)):
            i, j = (int(k) for k in np.argwhere(~np.isfinite(q))[0])
            raise ParameterError(f"reference {AXIS_NAMES[j]} at t = {grid[i]:.6g} s", float(q[i, j]), "finite")
        lower, upper = np.asarray(wrist.lower_limits, dtype=float), np.asarray(wrist.upper_limits, dtype=float)
        for j in (0, 1):
            lo, hi = float(lower[j]), float(upper[j])
            excess = np.maximum(lo - q[:, j], q[:, j] - hi)
            k = int(np.argmax(excess))
            if excess[k] > _LIMIT_SLACK:
                raise JointLimitError(AXIS_NAMES[j], float(q[k, j]), lo, hi, "rad")


# --- concrete trajectories ------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class Hold(Trajectory):
    """A constant reference q.

    Attributes:
        q: Joint angles (α, β, γ) [rad].
    """

    q: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "q", _vec3("Hold.q", self.q))

    @property
    def end_time(self) -> float:
        """0 [s]: constant from the start."""
        return 0.0

    def sample(self, t: float) -> ReferenceSample:
        """q, zero rate and acceleration at any time t [s]."""
        _time(t)
        return ReferenceSample(self.q, np.zeros(3), np.zeros(3))

    def positions(self, times: ArrayLike) -> np.ndarray:
        """Joint angles at many times (n, 3) [rad]."""
        return np.tile(self.q, (len(_sample_times(times)), 1))

    def _eval(self, ts: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        zeros = np.zeros((len(ts), 3))
        return np.tile(self.q, (len(ts), 1)), zeros, zeros.copy()


@dataclass(frozen=True, eq=False)
class Step(Trajectory):
    """A step from q0 to q1 at t_step (rate and acceleration zero; the jump is not differentiated).

    Attributes:
        q0: Angles before the step [rad].
        q1: Angles from t_step on [rad].
        t_step: Time of the step [s].
    """

    q0: np.ndarray
    q1: np.ndarray
    t_step: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "q0", _vec3("Step.q0", self.q0))
        object.__setattr__(self, "q1", _vec3("Step.q1", self.q1))
        object.__setattr__(self, "t_step", _number("Step.t_step", self.t_step))

    @property
    def end_time(self) -> float:
        """t_step [s]."""
        return self.t_step

    def sample(self, t: float) -> ReferenceSample:
        """q0 for t < t_step, q1 for t >= t_step [rad]; zero rate and acceleration."""
        q = self.q1 if _time(t) >= self.t_step else self.q0
        return ReferenceSample(q, np.zeros(3), np.zeros(3))

    def positions(self, times: ArrayLike) -> np.ndarray:
        """Joint angles at many times (n, 3) [rad]."""
        ts = _sample_times(times)
        return np.where((ts >= self.t_step)[:, None], self.q1[None, :], self.q0[None, :])

    def _eval(self, ts: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        zeros = np.zeros((len(ts), 3))
        return self.positions(ts), zeros, zeros.copy()

    def _checked_times(self) -> np.ndarray:
        return np.array([self.t_step])


@dataclass(frozen=True, eq=False)
class MinimumJerk(Trajectory):
    """A rest-to-rest minimum-jerk move q0 -> q1 over [t0, t0 + duration].

    q(t) = q0 + (q1 − q0)·s(τ), τ = (t − t0)/duration, s = 10τ³ − 15τ⁴ + 6τ⁵; holds
    q0 before t0 and q1 after. Rate and acceleration are zero at both ends; the peak
    rate is 1.875·|q1 − q0|/duration.

    Attributes:
        q0: Start angles [rad].
        q1: End angles [rad].
        t0: Start time [s].
        duration: Length of the move [s], > 0.
    """

    q0: np.ndarray
    q1: np.ndarray
    t0: float = 0.0
    duration: float = 1.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "q0", _vec3("MinimumJerk.q0", self.q0))
        object.__setattr__(self, "q1", _vec3("MinimumJerk.q1", self.q1))
        object.__setattr__(self, "t0", _number("MinimumJerk.t0", self.t0))
        object.__setattr__(self, "duration", _positive("MinimumJerk.duration", self.duration, "s"))

    @property
    def end_time(self) -> float:
        """t0 + duration [s]."""
        return self.t0 + self.duration

    def _eval(self, ts: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        s, s1, s2 = _minimum_jerk((ts - self.t0) / self.duration)
        delta = self.q1 - self.q0
        return (
            self.q0 + s[:, None] * delta,
            (s1 / self.duration)[:, None] * delta,
            (s2 / self.duration**2)[:, None] * delta,
        )

    def sample(self, t: float) -> ReferenceSample:
        """The reference at time t [s]."""
        T = self.duration
        s, s1, s2 = _minimum_jerk_scalar((_time(t) - self.t0) / T)
        delta = self.q1 - self.q0
        return ReferenceSample(self.q0 + s * delta, (s1 / T) * delta, (s2 / (T * T)) * delta)

    def positions(self, times: ArrayLike) -> np.ndarray:
        """Joint angles at many times (n, 3) [rad]."""
        return self._eval(_sample_times(times))[0]


@dataclass(frozen=True, eq=False)
class Sine(Trajectory):
    """A sinusoid per axis: q = center + amplitude·sin(2π·frequency·t + phase).

    Scalars are broadcast to the three axes. It is periodic; :attr:`end_time` is the
    longest period among the moving axes (0 if none moves), over which every axis
    covers its whole range.

    Attributes:
        center: Mean angles [rad].
        amplitude: Amplitudes [rad] (any sign).
        frequency: Frequencies [Hz], >= 0.
        phase: Phases [rad].
    """

    center: np.ndarray
    amplitude: np.ndarray
    frequency: np.ndarray
    phase: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self) -> None:
        for name in ("center", "amplitude", "frequency", "phase"):
            object.__setattr__(self, name, _per_axis(f"Sine.{name}", getattr(self, name)))
        if np.any(self.frequency < 0.0):
            raise ParameterError("Sine.frequency", self.frequency.tolist(), ">= 0 [Hz] on every axis")

    @property
    def omega(self) -> np.ndarray:
        """Angular frequencies 2π·frequency (3,) [rad/s]."""
        return 2.0 * math.pi * self.frequency

    @property
    def end_time(self) -> float:
        """The longest period 1/frequency among the moving axes [s] (0 if none moves)."""
        moving = (self.frequency > 0.0) & (self.amplitude != 0.0)
        return float(1.0 / self.frequency[moving].min()) if np.any(moving) else 0.0

    def _eval(self, ts: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        w = self.omega
        arg = ts[:, None] * w[None, :] + self.phase[None, :]
        sin, cos = np.sin(arg), np.cos(arg)
        return self.center + self.amplitude * sin, self.amplitude * w * cos, -self.amplitude * w * w * sin

    def sample(self, t: float) -> ReferenceSample:
        """The reference at time t [s]."""
        q, qd, qdd = self._eval(np.array([_time(t)]))
        return ReferenceSample(q[0], qd[0], qdd[0])

    def positions(self, times: ArrayLike) -> np.ndarray:
        """Joint angles at many times (n, 3) [rad]."""
        return self._eval(_sample_times(times))[0]

    def validate(self, wrist: Wrist, step: float = VALIDATION_STEP) -> None:
        """Check the exact extremes center ± |amplitude| of α and β against the limits.

        A moving axis reaches both extremes; a still axis (frequency 0) stays at
        center + amplitude·sin(phase).

        Args:
            wrist: The wrist whose joint limits apply.
            step: Unused (kept for the common signature) [s], > 0.

        Raises:
            JointLimitError: Naming the axis, the extreme value and the range.
        """
        _positive("step", step, "s")
        still = self.frequency == 0.0
        still_value = self.center + self.amplitude * np.sin(self.phase)
        lows = np.where(still, still_value, self.center - np.abs(self.amplitude))
        highs = np.where(still, still_value, self.center + np.abs(self.amplitude))
        for j in (0, 1):
            lo, hi = float(wrist.lower_limits[j]), float(wrist.upper_limits[j])
            if lows[j] < lo - _LIMIT_SLACK:
                raise JointLimitError(AXIS_NAMES[j], float(lows[j]), lo, hi, "rad")
            if highs[j] > hi + _LIMIT_SLACK:
                raise JointLimitError(AXIS_NAMES[j], float(highs[j]), lo, hi, "rad")


@dataclass(frozen=True, eq=False)
class Waypoints(Trajectory):
    """Rest-to-rest minimum-jerk segments through joint waypoints.

    Between times[k] and times[k+1] the reference is the minimum-jerk move
    points[k] -> points[k+1], so it stops (zero rate and acceleration) at every
    waypoint. Before times[0] it holds points[0], after times[-1] points[-1].

    Attributes:
        times: Waypoint times (n,) [s], strictly increasing, n >= 1.
        points: Waypoints (n, 3) (α, β, γ) [rad].
    """

    times: np.ndarray
    points: np.ndarray
    _time_list: list[float] = field(init=False, repr=False, default_factory=list)

    def __post_init__(self) -> None:
        times = _times_array("Waypoints.times", self.times)
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "_time_list", [float(x) for x in times])
        object.__setattr__(self, "points", _points_array("Waypoints.points", self.points, len(times)))

    @property
    def end_time(self) -> float:
        """The last waypoint time [s]."""
        return float(self.times[-1])

    def _eval(self, ts: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if len(self.times) == 1:
            n = len(ts)
            return np.tile(self.points[0], (n, 1)), np.zeros((n, 3)), np.zeros((n, 3))
        k = np.clip(np.searchsorted(self.times, ts, side="right") - 1, 0, len(self.times) - 2)
        t0, t1 = self.times[k], self.times[k + 1]
        length = t1 - t0
        s, s1, s2 = _minimum_jerk((ts - t0) / length)
        p0 = self.points[k]
        delta = self.points[k + 1] - p0
        return (
            p0 + s[:, None] * delta,
            (s1 / length)[:, None] * delta,
            (s2 / length**2)[:, None] * delta,
        )

    def sample(self, t: float) -> ReferenceSample:
        """The reference at time t [s]."""
        t = _time(t)
        times = self.times
        n = len(times)
        if n == 1:
            return ReferenceSample(self.points[0], np.zeros(3), np.zeros(3))
        k = min(max(bisect.bisect_right(self._time_list, t) - 1, 0), n - 2)
        t0 = self._time_list[k]
        length = self._time_list[k + 1] - t0
        s, s1, s2 = _minimum_jerk_scalar((t - t0) / length)
        p0 = self.points[k]
        delta = self.points[k + 1] - p0
        return ReferenceSample(p0 + s * delta, (s1 / length) * delta, (s2 / (length * length)) * delta)

    def positions(self, times: ArrayLike) -> np.ndarray:
        """Joint angles at many times (n, 3) [rad]."""
        return self._eval(_sample_times(times))[0]

    def _checked_times(self) -> np.ndarray:
        return np.asarray(self.times)


@dataclass(frozen=True, eq=False)
class ToolDirections(Trajectory):
    """Minimum-jerk moves between tool-axis directions.

    Each direction d_k (a non-zero 3-vector in Σ0, any length) is converted by
    :func:`wristdyn.model.paper.angles_from_tool_direction` (the inverse of eq. 2) into
    (α_k, β_k); the α sequence is unwrapped so that consecutive waypoints never
    differ by more than π. γ is a constant or one value per direction. The joint
    waypoints are then joined by :class:`Waypoints`. The tool axis points along d_k
    at times[k]; between waypoints it moves on the joint-space minimum-jerk path
    (not a great circle).

    Attributes:
        times: Waypoint times (n,) [s], strictly increasing.
        directions: Tool directions (n, 3) in Σ0 [-].
        gamma: Roll angle [rad]: a constant, or a sequence (n,) per waypoint.
    """

    times: np.ndarray
    directions: np.ndarray
    gamma: float | np.ndarray = 0.0
    _waypoints: Waypoints = field(init=False, repr=False)

    def __post_init__(self) -> None:
        times = _times_array("ToolDirections.times", self.times)
        n = len(times)
        dirs = np.array(real_array("ToolDirections.directions", self.directions, f"an ({n}, 3) array"))  # a copy
        if dirs.shape != (n, 3):
            raise InputShapeError("ToolDirections.directions", dirs.shape, f"shape ({n}, 3): one 3-vector per time")
        angles = np.empty((n, 2))
        for k in range(n):
            norm = float(np.linalg.norm(dirs[k]))
            if not (np.all(np.isfinite(dirs[k])) and norm > 0.0):
                raise ParameterError(f"ToolDirections.directions[{k}]", dirs[k].tolist(), "a finite non-zero 3-vector")
            angles[k] = angles_from_tool_direction(dirs[k])
        angles[:, 0] = np.unwrap(angles[:, 0])
        gamma = np.array(real_array("ToolDirections.gamma", self.gamma, f"a number or shape ({n},) [rad]"))
        if gamma.shape == ():
            gamma = np.full(n, float(gamma))
        if gamma.shape != (n,):
            raise InputShapeError("ToolDirections.gamma", gamma.shape, f"a number or shape ({n},) [rad]")
        if not np.all(np.isfinite(gamma)):
            raise ParameterError("ToolDirections.gamma", gamma.tolist(), "finite [rad]")
        dirs.flags.writeable = False
        gamma.flags.writeable = False
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "directions", dirs)
        object.__setattr__(self, "gamma", gamma if np.ndim(self.gamma) else float(gamma[0]))
        object.__setattr__(self, "_waypoints", Waypoints(times, np.column_stack([angles, gamma])))

    @property
    def joint_waypoints(self) -> Waypoints:
        """The equivalent joint-space :class:`Waypoints` (α, β, γ) [rad]."""
        return self._waypoints

    @property
    def end_time(self) -> float:
        """The last waypoint time [s]."""
        return self._waypoints.end_time

    def sample(self, t: float) -> ReferenceSample:
        """The reference at time t [s]."""
        return self._waypoints.sample(t)

    def positions(self, times: ArrayLike) -> np.ndarray:
        """Joint angles at many times (n, 3) [rad]."""
        return self._waypoints.positions(times)

    def _eval(self, ts: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self._waypoints.sample_many(ts)

    def _checked_times(self) -> np.ndarray:
        return np.asarray(self.times)


_DEGREE_SUFFIX = "_deg"


@dataclass(frozen=True, eq=False)
class Table(Trajectory):
    """A tabulated reference q(t), interpolated with derivatives; holds its ends.

    ``interpolation="cubic"`` is a C¹ piecewise-cubic Hermite curve with the
    monotone (PCHIP, Fritsch–Carlson) slopes inside and zero slopes at the first
    and last rows, so it never overshoots the tabulated values and joins the held
    ends without a jump in rate; q̈ is piecewise linear (it jumps at the rows).
    ``interpolation="linear"`` joins the rows by straight lines: q̇ is the slope
    of the segment (that of the following segment at a row), q̈ = 0.

    Attributes:
        t: Times (n,) [s], strictly increasing, n >= 2.
        q: Joint angles (n, 3) (α, β, γ) [rad].
        interpolation: ``"cubic"`` or ``"linear"``.
    """

    t: np.ndarray
    q: np.ndarray
    interpolation: Literal["cubic", "linear"] = "cubic"
    _spline: CubicHermiteSpline | None = field(init=False, repr=False, default=None)

    def __post_init__(self) -> None:
        times = _times_array("Table.t", self.t, min_len=2)
        object.__setattr__(self, "t", times)
        object.__setattr__(self, "q", _points_array("Table.q", self.q, len(times)))
        if not isinstance(self.interpolation, str) or self.interpolation not in ("cubic", "linear"):
            raise UsageError("Table.interpolation", self.interpolation, '"cubic" or "linear"')
        if self.interpolation == "cubic":
            slopes = PchipInterpolator(times, self.q, axis=0).derivative()(times)
            slopes[0] = 0.0
            slopes[-1] = 0.0
            object.__setattr__(self, "_spline", CubicHermiteSpline(times, self.q, slopes, axis=0))

    @classmethod
    def from_csv(cls, path: str | Path, interpolation: Literal["cubic", "linear"] = "cubic") -> Table:
        """Read a table from a CSV file.

        The header names the time column ``t`` or ``t_s`` [s] and, per angle, one of
        ``alpha``/``alpha_rad`` [rad] or ``alpha_deg`` [deg] (likewise beta, gamma);
        other columns are ignored, so a record written by
        :meth:`wristdyn.sim.result.SimResult.to_csv` (``t_s, alpha_rad, ...``) reads
        as the motion it recorded. Blank lines and lines starting with ``#`` are
        skipped; names are case-insensitive.

        Args:
            path: CSV file.
            interpolation: ``"cubic"`` or ``"linear"``.

        Returns:
            The table, angles in radians.

        Raises:
            UsageError: Naming the header, the line or the column: unreadable
                file, wrong header, wrong column count, a non-number, fewer than two rows.
            ParameterError: On NaN/inf or times not strictly increasing.
        """
        p = Path(path)
        try:
            text = p.read_text()
        except OSError as exc:
            raise UsageError("path", str(p), f"a readable CSV file ({exc})") from exc
        rows = [
            (n, row)
            for n, row in enumerate(csv.reader(text.splitlines()), start=1)
            if row and any(c.strip() for c in row) and not row[0].lstrip().startswith("#")
        ]
        if not rows:
            raise UsageError("path", str(p), "a CSV file with a header t,alpha,beta,gamma and data rows")
        header_line, header = rows[0]
        names = [c.strip().lower() for c in header]
        wanted = [("t", "t_s")] + [(axis, axis + "_rad", axis + _DEGREE_SUFFIX) for axis in AXIS_NAMES]
        picked: list[int] = []
        degrees = [False, False, False]
        for j, options in enumerate(wanted):
            present = [names.index(o) for o in options if o in names]
            if len(present) != 1 or any(names.count(o) > 1 for o in options):
                raise UsageError(
                    f"header (line {header_line})",
                    header,
                    "one column each of t (or t_s), alpha, beta, gamma (or alpha_rad, ..., or alpha_deg, ... "
                    "in degrees); other columns are ignored",
                )
            picked.append(present[0])
            if j > 0:
                degrees[j - 1] = names[present[0]].endswith(_DEGREE_SUFFIX)
        data = np.empty((len(rows) - 1, 4))
        for i, (line, row) in enumerate(rows[1:]):
            if len(row) != len(names):
                raise UsageError(f"line {line}", row, f"{len(names)} columns: {','.join(names)}")
            for j, col in enumerate(picked):
                cell = row[col]
                column = f"{names[col]} (line {line})"
                try:
                    value = float(cell)
                except ValueError:
                    raise UsageError(column, cell, "a number") from None
                if not math.isfinite(value):
                    raise ParameterError(column, cell, "finite (no NaN or inf)")
                data[i, j] = value
        for j in range(3):
            if degrees[j]:
                data[:, j + 1] = np.radians(data[:, j + 1])
        lines = [line for line, _ in rows[1:]]
        steps = np.diff(data[:, 0])
        bad = np.flatnonzero(steps <= 0.0)
        if bad.size:
            k = int(bad[0]) + 1
            raise ParameterError(f"t (line {lines[k]})", float(data[k, 0]), f"> {data[k - 1, 0]!r} (increasing)")
        if len(data) < 2:
            raise UsageError("path", str(p), "at least two data rows")
        return cls(data[:, 0], data[:, 1:], interpolation)

    def to_csv(self, path: str | Path, degrees: bool = False) -> None:
        """Write the table as CSV (the format :meth:`from_csv` reads).

        Args:
            path: Output file.
            degrees: Write ``alpha_deg,beta_deg,gamma_deg`` columns in degrees
                instead of radians.
        """
        q = np.degrees(self.q) if degrees else self.q
        suffix = _DEGREE_SUFFIX if degrees else ""
        lines = ["t," + ",".join(a + suffix for a in AXIS_NAMES)]
        lines += [",".join(repr(float(x)) for x in (t, *row)) for t, row in zip(self.t, q, strict=True)]
        Path(path).write_text("\n".join(lines) + "\n")

    @property
    def end_time(self) -> float:
        """The last tabulated time [s]."""
        return float(self.t[-1])

    def _eval(self, ts: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        tc = np.clip(ts, self.t[0], self.t[-1])
        inside = ((ts >= self.t[0]) & (ts <= self.t[-1]))[:, None]
        if self._spline is not None:
            spline = self._spline
            col = ts[:, None]
            q = np.where(col <= self.t[0], self.q[0], np.where(col >= self.t[-1], self.q[-1], spline(tc)))
            qd = np.where(inside, spline(tc, 1), 0.0)
            qdd = np.where(inside, spline(tc, 2), 0.0)
            return q, qd, qdd
        k = np.clip(np.searchsorted(self.t, tc, side="right") - 1, 0, len(self.t) - 2)
        length = self.t[k + 1] - self.t[k]
        slope = (self.q[k + 1] - self.q[k]) / length[:, None]
        q = np.where(ts[:, None] >= self.t[-1], self.q[-1], self.q[k] + (tc - self.t[k])[:, None] * slope)
        inside_open = ((ts >= self.t[0]) & (ts < self.t[-1]))[:, None]
        return q, np.where(inside_open, slope, 0.0), np.zeros_like(q)

    def sample(self, t: float) -> ReferenceSample:
        """The reference at time t [s]."""
        q, qd, qdd = self._eval(np.array([_time(t)]))
        return ReferenceSample(q[0], qd[0], qdd[0])

    def positions(self, times: ArrayLike) -> np.ndarray:
        """Joint angles at many times (n, 3) [rad]."""
        return self._eval(_sample_times(times))[0]

    def _checked_times(self) -> np.ndarray:
        return np.asarray(self.t)


@dataclass(frozen=True, eq=False)
class FunctionTrajectory(Trajectory):
    """A plain callable t -> q (3,) [rad] as a trajectory (see :func:`as_trajectory`).

    q̇ and q̈ are central finite differences with step h [s]::

        q̇(t) ≈ (q(t + h) − q(t − h)) / (2h)            error O(h²·q⁽³⁾)
        q̈(t) ≈ (q(t + h) − 2·q(t) + q(t − h)) / h²     error O(h²·q⁽⁴⁾), round-off ~ ε·|q|/h²

    so each sample calls the function three times, also at t − h < 0 at the start;
    near a kink or jump of q the differences are not meaningful.

    Attributes:
        function: The callable t [s] -> q (3,) [rad].
        duration: Time after which the reference is taken as constant, for
            :meth:`~Trajectory.validate` [s], >= 0.
        h: Finite-difference step [s], > 0.
    """

    function: Callable[[float], Any]
    duration: float = 0.0
    h: float = FINITE_DIFFERENCE_STEP

    def __post_init__(self) -> None:
        if not callable(self.function):
            raise ArgumentTypeError("function", self.function, "a callable t -> q (3,) [rad]")
        duration = _number("duration", self.duration)
        if duration < 0.0:
            raise ParameterError("duration", self.duration, ">= 0 [s]")
        object.__setattr__(self, "duration", duration)
        object.__setattr__(self, "h", _positive("h", self.h, "s"))

    @property
    def end_time(self) -> float:
        """The given duration [s]."""
        return self.duration

    def _q(self, t: float) -> np.ndarray:
        return _vec3(f"reference({t!r})", self.function(t))

    def sample(self, t: float) -> ReferenceSample:
        """q(t) and its central differences at time t [s]."""
        t = _time(t)
        h = self.h
        q, qp, qm = self._q(t), self._q(t + h), self._q(t - h)
        return ReferenceSample(q, (qp - qm) / (2.0 * h), (qp - 2.0 * q + qm) / (h * h))

    def positions(self, times: ArrayLike) -> np.ndarray:
        """Joint angles at many times (n, 3) [rad] (one call each)."""
        ts = _sample_times(times)
        return np.array([self._q(float(t)) for t in ts]).reshape(len(ts), 3)


def as_trajectory(reference: Trajectory | Callable[[float], Any] | ArrayLike, *, end_time: float = 0.0) -> Trajectory:
    """Turn a reference into a :class:`Trajectory`.

    Args:
        reference: A Trajectory (returned as is); a plain callable t [s] -> q (3,)
            [rad], wrapped in :class:`FunctionTrajectory`, whose q̇ and q̈ are
            central finite differences with h = 1e-4 s (error O(h²); three calls
            per sample); or a constant q (3,) [rad], a :class:`Hold`.
        end_time: For a callable, the time after which it is constant, used by
            :meth:`~Trajectory.validate` [s], >= 0.

    Returns:
        The trajectory.

    Raises:
        UsageError: If the reference is none of these.
    """
    if isinstance(reference, Trajectory):
        return reference
    if callable(reference):
        return FunctionTrajectory(reference, duration=end_time)
    try:
        return Hold(_vec3("reference", reference))
    except (ParameterError, UsageError):
        raise UsageError(
            "reference", reference, "a Trajectory, a callable t -> q (3,) [rad] or constant angles (3,) [rad]"
        ) from None


__all__ = [
    "AXIS_NAMES",
    "FINITE_DIFFERENCE_STEP",
    "VALIDATION_STEP",
    "FunctionTrajectory",
    "Hold",
    "MinimumJerk",
    "ReferenceSample",
    "Sine",
    "Step",
    "Table",
    "ToolDirections",
    "Trajectory",
    "Waypoints",
    "as_trajectory",
]

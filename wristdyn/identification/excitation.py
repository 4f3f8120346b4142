"""Excitation design: a periodic Fourier-series trajectory that makes the identification well conditioned.

Each joint follows a finite Fourier series of the base frequency f = 1/T (Swevers et al. 1997)::

    q_i(t) = q0_i + Σ_{l=1..N} [a_il/(ω·l)·sin(ω·l·t) − b_il/(ω·l)·cos(ω·l·t)],   ω = 2π·f

so q̇_i = Σ a_il·cos(ω·l·t) + b_il·sin(ω·l·t). The first harmonic's coefficients are set
so that q̇(0) = q̈(0) = 0 with ``at_rest`` (Σ_l a_il = 0, Σ_l l·b_il = 0): the trajectory
then starts, and repeats, at rest. :func:`design_excitation` chooses the coefficients (``scipy.optimize``'s
SLSQP from a seeded start) to minimise the condition number of the regressor
:func:`~wristdyn.identification.inertial.fit_inertial` would stack on the trajectory (its columns
scaled to unit norm, the rows weighted as in the fit), subject to the joint limits (with a
margin), a roll range, and rod and motor speeds within a fraction of what the valves'
rated flow can feed. The baseline is a plain multi-sine: every harmonic with the same
amplitude and no phase shift, scaled into the same limits.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from scipy import optimize

from ..errors import ParameterError, UsageError
from ..hydraulics import HydraulicParameters, default_hydraulics
from ..model.wrist import Wrist
from ..trajectory import ReferenceSample, Trajectory
from . import inertial
from .log import Log

_CHAMBERS = ("supply", "pitch_a", "pitch_b", "swing_a", "swing_b", "motor_a", "motor_b")


@dataclass(frozen=True, eq=False)
class FourierTrajectory(Trajectory):
    """A periodic reference: a finite Fourier series per joint (the module docstring's form).

    Attributes:
        q0: Offsets (3,) [rad].
        a: Cosine coefficients of q̇ (3, N) [rad/s].
        b: Sine coefficients of q̇ (3, N) [rad/s].
        frequency: Base frequency f [Hz], > 0 (period 1/f).
    """

    q0: np.ndarray
    a: np.ndarray
    b: np.ndarray
    frequency: float

    def __post_init__(self) -> None:
        q0 = np.asarray(self.q0, dtype=float)
        a, b = np.asarray(self.a, dtype=float), np.asarray(self.b, dtype=float)
        if q0.shape != (3,) or a.ndim != 2 or a.shape[0] != 3 or b.shape != a.shape or a.shape[1] < 1:
            raise ParameterError("FourierTrajectory", (q0.shape, a.shape, b.shape), "q0 (3,), a and b (3, N), N >= 1")
        if not (np.all(np.isfinite(q0)) and np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
            raise ParameterError("FourierTrajectory coefficients", "non-finite", "finite numbers")
        f = float(self.frequency)
        if not (math.isfinite(f) and f > 0.0):
            raise ParameterError("FourierTrajectory.frequency", self.frequency, "finite and > 0 [Hz]")
        object.__setattr__(self, "q0", q0)
        object.__setattr__(self, "a", a)
        object.__setattr__(self, "b", b)
        object.__setattr__(self, "frequency", f)

    @property
    def harmonics(self) -> int:
        """Number of harmonics N."""
        return int(self.a.shape[1])

    @property
    def end_time(self) -> float:
        """One period 1/f [s] (the trajectory repeats for ever)."""
        return 1.0 / self.frequency

    def _eval(self, ts: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        w = 2.0 * math.pi * self.frequency * np.arange(1, self.harmonics + 1)
        arg = np.asarray(ts, dtype=float)[:, None] * w[None, :]
        sin, cos = np.sin(arg), np.cos(arg)
        q = self.q0 + (sin / w) @ self.a.T - (cos / w) @ self.b.T
        qd = cos @ self.a.T + sin @ self.b.T
        qdd = (-sin * w) @ self.a.T + (cos * w) @ self.b.T
        return q, qd, qdd

    def sample(self, t: float) -> ReferenceSample:
        """The reference at time t [s]."""
        if not math.isfinite(float(t)):
            raise ParameterError("t", t, "finite [s]")
        q, qd, qdd = self._eval(np.array([float(t)]))
        return ReferenceSample(q[0], qd[0], qdd[0])

    def to_dict(self) -> dict[str, Any]:
        """The coefficients as JSON-ready lists (:meth:`from_dict` reads them back)."""
        return {"frequency": self.frequency, "q0": self.q0.tolist(), "a": self.a.tolist(), "b": self.b.tolist()}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> FourierTrajectory:
        """The trajectory of :meth:`to_dict`'s output.

        Raises:
            UsageError: If a key is missing.
        """
        try:
            return cls(np.array(data["q0"]), np.array(data["a"]), np.array(data["b"]), float(data["frequency"]))
        except KeyError as exc:
            raise UsageError("plan", sorted(data), f"the keys frequency, q0, a, b ({exc} missing)") from None


def _at_rest(free_a: np.ndarray, free_b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Full (3, N) coefficients from the harmonics 2..N: the first set so that q̇(0) = q̈(0) = 0."""
    n = free_a.shape[1] + 1
    a = np.concatenate([-free_a.sum(axis=1, keepdims=True), free_a], axis=1)
    ell = np.arange(2, n + 1)
    b = np.concatenate([-(free_b * ell).sum(axis=1, keepdims=True), free_b], axis=1)
    return a, b


@dataclass(frozen=True)
class ExcitationLimits:
    """What an excitation trajectory must stay within.

    Attributes:
        lower: Lowest joint angles (3,) [rad] (the joint limits plus the margin; roll: −range).
        upper: Highest joint angles (3,) [rad].
        rod_speed: Largest rod speed of each cylinder (2,) [m/s].
        motor_speed: Largest motor speed [rad/s].
    """

    lower: np.ndarray
    upper: np.ndarray
    rod_speed: np.ndarray
    motor_speed: float


def excitation_limits(
    wrist: Wrist,
    hydraulics: HydraulicParameters | None = None,
    *,
    margin: float = 0.05,
    roll_range: float = math.pi,
    speed_fraction: float = 0.5,
) -> ExcitationLimits:
    """The joint, speed and flow limits of an excitation.

    Args:
        wrist: The wrist (joint limits).
        hydraulics: Its circuit: a rod's speed limit is ``speed_fraction`` × the valve's
            rated flow / the cap area (the smaller annulus area for retraction gives a
            faster rod: the cap side bounds), the motor's the rated flow / displacement.
        margin: Kept from each joint limit [rad], >= 0.
        roll_range: Roll stays within ±roll_range of 0 [rad], > 0.
        speed_fraction: Fraction of the rated-flow speed allowed, in (0, 1].

    Raises:
        ParameterError: On a bad margin, range or fraction, or a margin that closes a joint's range.
    """
    h = default_hydraulics() if hydraulics is None else hydraulics
    for name, value, ok in (
        ("margin", margin, margin >= 0.0),
        ("roll_range", roll_range, roll_range > 0.0),
        ("speed_fraction", speed_fraction, 0.0 < speed_fraction <= 1.0),
    ):
        if not (math.isfinite(float(value)) and ok):
            raise ParameterError(name, value, "finite, margin >= 0, roll_range > 0, speed_fraction in (0, 1]")
    lower = np.array([wrist.lower_limits[0] + margin, wrist.lower_limits[1] + margin, -roll_range])
    upper = np.array([wrist.upper_limits[0] - margin, wrist.upper_limits[1] - margin, roll_range])
    if not np.all(lower < upper):
        raise ParameterError("margin", margin, "smaller than half of each joint's range")
    valves = h.valves
    rods = np.array([speed_fraction * valves[k].rated_flow / c.area_a for k, c in enumerate(h.cylinders)])
    motor = speed_fraction * valves[2].rated_flow / h.roll_motor.displacement
    return ExcitationLimits(lower, upper, rods, float(motor))


def condition_number(
    wrist: Wrist,
    trajectory: Trajectory,
    *,
    hydraulics: HydraulicParameters | None = None,
    what: Sequence[str] = ("payload", "friction"),
    samples: int = 120,
) -> float:
    """The condition number of the regressor fit_inertial would stack along one period of a trajectory [-].

    The columns are those :func:`~wristdyn.identification.inertial.fit_inertial` fits for ``what``
    (the payload's linearised at a point mass at P: its mass and first moments), scaled to
    unit norm; rows weighted by the pressure sensors' force noise. Exact rates and
    accelerations of the trajectory at ``samples`` evenly spaced times.

    Args:
        wrist: The nominal wrist.
        trajectory: The reference (one period: its end_time, > 0).
        hydraulics: The circuit (areas, friction law constants).
        what: As fit_inertial's.
        samples: Times per period [-].

    Raises:
        UsageError: On an unknown what.
        ParameterError: On fewer than 4 samples or a trajectory with no duration.
    """
    h = default_hydraulics() if hydraulics is None else hydraulics
    chosen = inertial._checked_what(what, "coulomb_viscous")
    if samples < 4:
        raise ParameterError("samples", samples, ">= 4")
    period = float(trajectory.end_time)
    if not period > 0.0:
        raise ParameterError("trajectory.end_time", period, "> 0 [s] (one period)")
    t = np.arange(samples) * (period / samples)
    q, qd, qdd = trajectory.sample_many(t)
    return _condition(wrist, h, chosen, t, q, qd, qdd)


def _condition(
    wrist: Wrist,
    h: HydraulicParameters,
    what: tuple[str, ...],
    t: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    qdd: np.ndarray,
) -> float:
    """The weighted, column-normalised regressor's condition number at given states."""
    pressures = {name: np.full(t.size, 1e6) for name in _CHAMBERS}
    log = Log(t=t, q=q, qd=qd, qdd=qdd, pressures=pressures, command=np.zeros((t.size, 3)))
    smp = inertial._samples(wrist, log, h)
    weights = inertial._row_weights(h, inertial.DEFAULT_PRESSURE_NOISE)
    blocks: list[np.ndarray] = []
    if "payload" in what or "payload_mass" in what:
        first, p_tool, r_tool = inertial._payload_block(wrist)
        rigid = smp.rigid[:, :, first : first + 10]
        blocks.append((rigid @ inertial._point_mass(1.0, p_tool))[:, :, None])
        if "payload" in what:
            blocks.append(rigid[:, :, 1:4] @ r_tool)
    elif "base" in what:
        wr = (smp.rigid * weights[None, :, None]).reshape(3 * t.size, -1)
        base, _, _ = inertial._base_columns(wr)
        blocks.append(smp.rigid[:, :, base])
    if "friction" in what:
        blocks.append(inertial._friction_columns(smp, h, "coulomb_viscous")[0])
    full = np.concatenate(blocks, axis=2) * weights[None, :, None]
    return inertial._condition(full.reshape(3 * t.size, -1))


@dataclass(frozen=True)
class ExcitationPlan:
    """A designed excitation and how well it conditions the fit.

    Attributes:
        trajectory: The designed trajectory (one period; repeat it for a longer log).
        condition_number: Its regressor's condition number [-].
        baseline: The plain multi-sine of the same harmonics within the same limits.
        baseline_condition_number: The baseline's condition number [-].
        what: What the design conditions (fit_inertial's ``what``).
        limits: The limits it keeps.
        iterations: Optimiser iterations.
    """

    trajectory: FourierTrajectory
    condition_number: float
    baseline: FourierTrajectory
    baseline_condition_number: float
    what: tuple[str, ...]
    limits: ExcitationLimits = field(repr=False)
    iterations: int = 0

    def to_json(self, path: str | Path) -> Path:
        """Write the plan (both trajectories' coefficients and condition numbers) as JSON.

        Args:
            path: Output file.

        Returns:
            The path written.
        """
        p = Path(path)
        p.parent.mkdir(parents=True, exist_ok=True)
        data = {
            "what": list(self.what),
            "period_s": self.trajectory.end_time,
            "harmonics": self.trajectory.harmonics,
            "condition_number": self.condition_number,
            "baseline_condition_number": self.baseline_condition_number,
            "trajectory": self.trajectory.to_dict(),
            "baseline": self.baseline.to_dict(),
        }
        p.write_text(json.dumps(data, indent=2) + "\n")
        return p


def _margins(wrist: Wrist, limits: ExcitationLimits, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """Constraint values at the grid, >= 0 where kept: angles within the limits, rod and motor speeds within theirs.

    Each is a fraction of its range (angles) or of its limit (speeds), so all weigh alike.
    """
    span = limits.upper - limits.lower
    rod = np.empty((q.shape[0], 2))
    for i in range(q.shape[0]):
        d, _ = wrist.actuator_ratio(wrist.actuator_from_joint(q[i], clip=True))
        rod[i] = np.abs(qd[i, :2] / d[:2])
    return np.concatenate(
        [
            ((q - limits.lower) / span).reshape(-1),
            ((limits.upper - q) / span).reshape(-1),
            (1.0 - rod / limits.rod_speed).reshape(-1),
            1.0 - np.abs(qd[:, 2]) / limits.motor_speed,
        ]
    )


def _fitted(
    wrist: Wrist, limits: ExcitationLimits, a: np.ndarray, b: np.ndarray, frequency: float, t: np.ndarray
) -> FourierTrajectory:
    """The series with coefficients a, b scaled per joint and centred to fill 80 % of the angle range, within speeds."""
    unit = FourierTrajectory(np.zeros(3), a, b, frequency)
    q, _, _ = unit.sample_many(t)
    middle = 0.5 * (q.max(axis=0) + q.min(axis=0))
    half_span = 0.5 * (q.max(axis=0) - q.min(axis=0))
    factor = 0.8 * 0.5 * (limits.upper - limits.lower) / np.where(half_span > 0.0, half_span, 1.0)
    centre = 0.5 * (limits.upper + limits.lower)
    for _ in range(60):
        trial = FourierTrajectory(centre - factor * middle, a * factor[:, None], b * factor[:, None], frequency)
        q, qd, _ = trial.sample_many(t)
        if np.all(_margins(wrist, limits, q, qd) >= 0.0):
            return trial
        factor = factor * 0.85
    raise ParameterError("excitation", "no scaling fits", "limits an excitation of this frequency can keep")


def _shrunk(wrist: Wrist, limits: ExcitationLimits, trajectory: FourierTrajectory, t: np.ndarray) -> FourierTrajectory:
    """The trajectory shrunk by 2 % steps towards the limits' centre until it keeps them on the times t."""
    zero = FourierTrajectory(np.zeros(3), trajectory.a, trajectory.b, trajectory.frequency)
    u, _, _ = zero.sample_many(t)
    mid_u = 0.5 * (u.max(axis=0) + u.min(axis=0))
    middle = trajectory.q0 + mid_u
    centre = 0.5 * (limits.lower + limits.upper)
    k = 1.0
    for _ in range(200):
        k *= 0.98
        shifted = centre + k * (middle - centre)
        trial = FourierTrajectory(shifted - k * mid_u, k * trajectory.a, k * trajectory.b, trajectory.frequency)
        q, qd, _ = trial.sample_many(t)
        if np.all(_margins(wrist, limits, q, qd) >= 0.0):
            return trial
    raise ParameterError("excitation", "no shrinking fits", "a trajectory within the limits")


def _pack(trajectory: FourierTrajectory, at_rest: bool) -> np.ndarray:
    """The optimiser's variables: q0, then a and b (without the first harmonic's when at rest)."""
    first = 1 if at_rest else 0
    return np.concatenate([trajectory.q0, trajectory.a[:, first:].reshape(-1), trajectory.b[:, first:].reshape(-1)])


def _unpack(x: np.ndarray, harmonics: int, frequency: float, at_rest: bool) -> FourierTrajectory:
    m = 3 * (harmonics - 1 if at_rest else harmonics)
    a, b = x[3 : 3 + m].reshape(3, -1), x[3 + m :].reshape(3, -1)
    if at_rest:
        a, b = _at_rest(a, b)
    return FourierTrajectory(x[:3], a, b, frequency)


def multisine(
    wrist: Wrist, limits: ExcitationLimits, *, period: float, harmonics: int, samples: int = 120
) -> FourierTrajectory:
    """The baseline: q_i = q0_i + A_i·Σ_l sin(2π·l·t/T), every harmonic alike, no phase, filling 80 % of the limits.

    Args:
        wrist: The wrist (speed limits through its linkages).
        limits: What to stay within (:func:`excitation_limits`).
        period: T [s], > 0.
        harmonics: N, >= 1.
        samples: Grid over one period on which the limits are checked.
    """
    frequency = 1.0 / float(period)
    ell = np.arange(1, harmonics + 1, dtype=float)
    a = np.tile(2.0 * math.pi * frequency * ell, (3, 1))
    t = np.arange(samples) * (float(period) / samples)
    return _fitted(wrist, limits, a, np.zeros_like(a), frequency, t)


@dataclass(frozen=True)
class SearchSettings:
    """How :func:`design_excitation` searches.

    Attributes:
        seed: Seed of the random starts.
        samples: Grid points per period for the objective and the constraints.
        maxiter: SLSQP iterations.
        starts: Random starts drawn; the optimiser starts from the best of them (and of the
            baseline, when it is a candidate: not ``at_rest``), so the design is never worse
            than the multi-sine.
    """

    seed: int = 0
    samples: int = 80
    maxiter: int = 40
    starts: int = 4


def design_excitation(
    wrist: Wrist,
    *,
    hydraulics: HydraulicParameters | None = None,
    period: float = 10.0,
    harmonics: int = 5,
    what: Sequence[str] = ("payload", "friction"),
    limits: ExcitationLimits | None = None,
    at_rest: bool = False,
    search: SearchSettings | None = None,
) -> ExcitationPlan:
    """A Fourier-series excitation minimising the identification's condition number within the limits.

    SLSQP (``scipy.optimize.minimize``) on the log of :func:`condition_number` at ``samples``
    times per period, the limits of :func:`_margins` as inequality constraints on the same grid,
    from the best of ``starts`` seeded random starts scaled into the limits, each harmonic's amplitude
    bounded by the half range; the result is then checked on a grid four times as fine (and
    shrunk towards the limits' centre if it overshoots there; the start kept if the result is
    no better).

    Args:
        wrist: The nominal wrist.
        hydraulics: Its circuit (speed limits, friction law constants).
        period: The trajectory's period T [s], > 0 (the log repeats it).
        harmonics: N, >= 2.
        what: What the fit will identify (fit_inertial's ``what``).
        limits: The limits (default :func:`excitation_limits` of the wrist and circuit).
        at_rest: Start (and repeat) at rest, q̇(0) = q̈(0) = 0, through the first harmonic's
            coefficients (fewer free coefficients; the baseline then is no candidate).
        search: The optimiser's settings (default :class:`SearchSettings`).

    Returns:
        The plan: the designed trajectory, its condition number, the multi-sine baseline and its.

    Raises:
        ParameterError: On a bad period, harmonics, samples, maxiter or starts.
    """
    settings = SearchSettings() if search is None else search
    seed, samples, maxiter, starts = settings.seed, settings.samples, settings.maxiter, settings.starts
    h = default_hydraulics() if hydraulics is None else hydraulics
    chosen = inertial._checked_what(what, "coulomb_viscous")
    period = float(period)
    if not (math.isfinite(period) and period > 0.0):
        raise ParameterError("period", period, "finite and > 0 [s]")
    checks = (("harmonics", harmonics, 2), ("samples", samples, 8), ("maxiter", maxiter, 1), ("starts", starts, 1))
    for name, value, low in checks:
        if isinstance(value, bool) or not isinstance(value, int) or value < low:
            raise ParameterError(name, value, f"an integer >= {low}")
    lim = excitation_limits(wrist, h) if limits is None else limits
    frequency = 1.0 / period
    t = np.arange(samples) * (period / samples)
    fine = np.arange(4 * samples) * (period / (4 * samples))
    rng = np.random.default_rng(seed)

    def objective(x: np.ndarray) -> float:
        q, qd, qdd = _unpack(x, harmonics, frequency, at_rest).sample_many(t)
        return math.log(_condition(wrist, h, chosen, t, q, qd, qdd))

    def constraints(x: np.ndarray) -> np.ndarray:
        q, qd, _ = _unpack(x, harmonics, frequency, at_rest).sample_many(t)
        return _margins(wrist, lim, q, qd)

    baseline = multisine(wrist, lim, period=period, harmonics=harmonics, samples=samples)
    candidates = [] if at_rest else [baseline]
    for _ in range(starts):
        a, b = rng.normal(size=(2, 3, harmonics - 1 if at_rest else harmonics))
        if at_rest:
            a, b = _at_rest(a, b)
        candidates.append(_fitted(wrist, lim, a, b, frequency, t))
    start = min(candidates, key=lambda c: objective(_pack(c, at_rest)))
    x0 = _pack(start, at_rest)
    # Bounds: q0 within the angle limits; each harmonic's amplitude a/(ω·l), b/(ω·l) within the half range.
    half = 0.5 * (lim.upper - lim.lower)
    first = 2 if at_rest else 1
    omega_l = 2.0 * math.pi * frequency * np.arange(first, harmonics + 1)
    amp = (half[:, None] * omega_l[None, :]).reshape(-1)
    bounds = list(zip(lim.lower, lim.upper, strict=True)) + [(-x, x) for x in np.concatenate([amp, amp])]
    sol = optimize.minimize(
        objective,
        x0,
        method="SLSQP",
        bounds=bounds,
        constraints=[{"type": "ineq", "fun": constraints}],
        options={"maxiter": maxiter, "ftol": 1e-4},
    )
    best = _unpack(sol.x, harmonics, frequency, at_rest)
    q, qd, _ = best.sample_many(fine)
    if not np.all(_margins(wrist, lim, q, qd) >= 0.0):
        try:
            best = _shrunk(wrist, lim, best, fine)
        except ParameterError:  # SLSQP left far outside: keep its start
            best = start
    if objective(_pack(best, at_rest)) > objective(x0):  # SLSQP may stop at a worse feasible point
        best = start
    return ExcitationPlan(
        best,
        condition_number(wrist, best, hydraulics=h, what=chosen, samples=samples),
        baseline,
        condition_number(wrist, baseline, hydraulics=h, what=chosen, samples=samples),
        chosen,
        lim,
        int(sol.nit),
    )


__all__ = [
    "ExcitationLimits",
    "ExcitationPlan",
    "FourierTrajectory",
    "SearchSettings",
    "condition_number",
    "design_excitation",
    "excitation_limits",
    "multisine",
]

"""Hydraulic identification: bulk modulus, valve flow gains and leakages from the logged pressures.

The logged valve commands are replayed through the compiled engine, open loop, in short windows each
started from the logged state at its first sample (:func:`~wristdyn.identification.start.start_state`: angles,
rates fitted from the angles, pressures averaged over ±5 ms, spools = the previous command): an open-loop
hydraulic actuator integrates its flow, so one long replay would drift in position and the pressures with
it, while a window of 0.25 s stays on the logged motion. The first ``settle`` seconds of each window
(the spools and the noisy start state settling) are not scored. The chosen parameters are fitted by
:func:`scipy.optimize.least_squares` (trust-region reflective, finite-difference Jacobian) on the
pressure residuals of every scored sample divided by the transducer noise, each parameter as
ln(value / nominal) within a factor 10 of its nominal value. Standard errors come from the Jacobian at
the solution: cov = s²·(JᵀJ)⁻¹, s² the residuals' mean square per degree of freedom. They treat the
residuals as white; the start states' errors make them correlated within a window, so they are optimistic:
on the validation log (tests/test_identify.py) the bulk modulus and valve gains come back within 0.3–1 %
of the truth with standard errors of 0.1–0.6 %. Cost: a fit of 4 parameters on 8 windows of 0.25 s runs
about 40 replays of the windows (some 15 s); with the six leakages, some 200 (under 2 minutes).

Parameters (``what``): ``"bulk_modulus"`` (``fluid.bulk_modulus``, the effective one: hoses and walls
keep their own compliance), ``"rated_flow"`` (each valve's ``rated_flow``: one flow gain per valve, the
same for its four lands) and ``"leakage"`` (each valve's ``null_leakage`` and each actuator's
``internal_leakage``).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import ParameterError, SimulationError, UnknownNameError, UsageError, real_number
from ..hydraulics.system import HydraulicParameters, default_hydraulics
from ..model.wrist import Wrist
from ..sim.simulation import simulate
from .inertial import Estimate
from .log import Log
from .start import StartState, logged_commands, start_states

if TYPE_CHECKING:
    from scipy.optimize import OptimizeResult

GROUPS: dict[str, tuple[str, ...]] = {
    "bulk_modulus": ("fluid.bulk_modulus",),
    "rated_flow": ("pitch_valve.rated_flow", "swing_valve.rated_flow", "roll_valve.rated_flow"),
    "leakage": (
        "pitch_valve.null_leakage",
        "swing_valve.null_leakage",
        "roll_valve.null_leakage",
        "pitch_cylinder.internal_leakage",
        "swing_cylinder.internal_leakage",
        "roll_motor.internal_leakage",
    ),
}
"""The groups ``what`` names, and the ``HydraulicParameters`` fields (``part.field``) each one fits."""
UNITS = {"bulk_modulus": "Pa", "rated_flow": "m^3/s", "null_leakage": "m^3/s", "internal_leakage": "m^3/(s.Pa)"}
"""Unit of each fitted field."""
RANGE = 10.0
"""Each parameter is searched within [nominal / RANGE, nominal · RANGE]."""
UNIDENTIFIABLE = 0.5
"""A parameter whose relative standard error exceeds this is reported as one the data cannot see."""
PRESSURE_SCALE = 31.25e3
"""Default residual scale [Pa]: the noise of the documented transducer (0.25 % of 25 MPa as 2σ)."""
LEAD = 0.05
"""The first window starts this long after the log's start [s]: the spool model's guess at the start (at rest
at the first command) forgotten, the rate fit two-sided."""
_FAILED_RESIDUAL = 1e3
"""Scaled residual given to every sample of a window whose replay failed (a diverged trial)."""


def field_value(hydraulics: HydraulicParameters, name: str) -> float:
    """The value of a ``part.field`` name of :data:`GROUPS` in the circuit parameters.

    Args:
        hydraulics: The circuit parameters.
        name: E.g. ``"pitch_valve.rated_flow"``.
    """
    part, field = name.split(".")
    return float(getattr(getattr(hydraulics, part), field))


def with_values(hydraulics: HydraulicParameters, values: dict[str, float]) -> HydraulicParameters:
    """The circuit parameters with the ``part.field`` values replaced (each part's own checks run).

    Args:
        hydraulics: The circuit parameters.
        values: ``part.field`` name → value (in the field's unit).
    """
    parts: dict[str, dict[str, float]] = {}
    for name, value in values.items():
        part, field = name.split(".")
        parts.setdefault(part, {})[field] = float(value)
    replaced = {part: dataclasses.replace(getattr(hydraulics, part), **fields) for part, fields in parts.items()}
    return dataclasses.replace(hydraulics, **replaced)


def parameter_names(what: Sequence[str]) -> tuple[str, ...]:
    """The ``part.field`` names a ``what`` selects, in :data:`GROUPS` order (a group or a single field name).

    Raises:
        UnknownNameError: For a name that is neither a group nor one of their fields.
    """
    if isinstance(what, str):
        what = (what,)
    every = [name for names in GROUPS.values() for name in names]
    chosen: set[str] = set()
    for item in what:
        if item in GROUPS:
            chosen.update(GROUPS[item])
        elif item in every:
            chosen.add(item)
        else:
            raise UnknownNameError("what", item, f"one of {', '.join(GROUPS)} or a field among {', '.join(every)}")
    return tuple(name for name in every if name in chosen)


@dataclass(frozen=True)
class _Window:
    """One replayed window: its start state, the log rows it scores, its duration [s]."""

    start: StartState
    rows: np.ndarray
    scored: np.ndarray
    duration: float


def replay_windows(
    log: Log,
    hydraulics: HydraulicParameters | None = None,
    *,
    window: float = 0.25,
    settle: float = 0.02,
    max_windows: int | None = None,
) -> list[Any]:
    """The windows a replay of the log runs: consecutive from :data:`LEAD`, ``window`` long, thinned to max_windows.

    Args:
        log: The log.
        hydraulics: The circuit whose spool model gives the spools
            (:func:`~wristdyn.identification.start.start_states`).
        window: Length of each window [s].
        settle: Unscored start of each window [s], < window.
        max_windows: Most windows kept (None: all).

    Raises:
        ParameterError: On a window not longer than settle, or a log shorter than one window.
    """
    window = real_number("window", window, "finite and > 0 [s]", lower=0.0, lower_open=True)
    settle = real_number("settle", settle, f"in [0, window = {window:g}) [s]", lower=0.0, upper=window, upper_open=True)
    t = log.t
    starts, k = [], int(np.searchsorted(t, t[0] + LEAD - 1e-9, side="left"))
    while k < t.size and t[k] + window <= t[-1] + 1e-9:
        starts.append(k)
        k = int(np.searchsorted(t, t[k] + window - 1e-9, side="left"))
    if not starts:
        raise ParameterError("window", window, f"<= the log's duration {log.duration:g} s")
    if max_windows is not None and len(starts) > max_windows:
        pick = np.unique(np.round(np.linspace(0, len(starts) - 1, max(int(max_windows), 1))).astype(int))
        starts = [starts[i] for i in pick]
    states = start_states(log, [float(t[k]) for k in starts], hydraulics=hydraulics, span=0.01, pressure_span=0.005)
    windows = []
    for state in states:
        t0 = state.t0
        rows = np.nonzero((t >= t0 - 1e-12) & (t <= t0 + window + 1e-9))[0]
        windows.append(_Window(state, rows, t[rows] - t0 >= settle - 1e-12, float(t[rows[-1]] - t0)))
    return windows


@dataclass(frozen=True)
class Replay:
    """A model's prediction of a log, window by window (NaN outside the windows).

    Attributes:
        t: The log's times (N,) [s].
        scored: (N,) whether a sample is scored (in a window, after its settling time).
        q: Predicted joint angles (N, 3) [rad].
        pressures: Node name → predicted absolute pressure (N,) [Pa] (the log's nodes).
        windows: (t0, t1) of each window [s].
        failed: How many windows' replays failed (their predictions NaN).
    """

    t: np.ndarray
    scored: np.ndarray
    q: np.ndarray
    pressures: dict[str, np.ndarray]
    windows: tuple[tuple[float, float], ...]
    failed: int

    def rms(self, log: Log) -> dict[str, float]:
        """RMS errors over the scored samples: ``"q"`` [rad] (all three angles) and ``"pressure"`` [Pa] (every node).

        Args:
            log: The log the prediction is of.
        """
        m = self.scored & np.all(np.isfinite(self.q), axis=1)
        dq = self.q[m] - log.q[m]
        dp = np.concatenate([self.pressures[n][m] - log.pressures[n][m] for n in self.pressures])
        return {"q": float(np.sqrt(np.mean(dq**2))), "pressure": float(np.sqrt(np.mean(dp**2)))}


def _run_window(wrist: Wrist, log: Log, hydraulics: HydraulicParameters, w: _Window, tolerance: float) -> Any:
    """One window's replay (a SimResult at 1 kHz), or None if it failed."""
    hold = w.start.q.copy()
    try:
        return simulate(
            wrist,
            lambda t: hold,
            w.duration,
            hydraulics=hydraulics,
            valve_commands=logged_commands(log, w.start.t0),
            integrator="dopri5",
            tolerance=tolerance,
            engine="compiled",
            **w.start.options(),
        )
    except SimulationError:
        return None


def _predict(wrist: Wrist, log: Log, hydraulics: HydraulicParameters, windows: list[Any], tolerance: float) -> Replay:
    """The replay of every window (:func:`replay`'s work, on windows already made)."""
    n = log.t.size
    q = np.full((n, 3), np.nan)
    pressures = {name: np.full(n, np.nan) for name in log.pressures}
    scored = np.zeros(n, dtype=bool)
    failed = 0
    for w in windows:
        result = _run_window(wrist, log, hydraulics, w, tolerance)
        scored[w.rows[w.scored]] = True
        if result is None:
            failed += 1
            continue
        tau = log.t[w.rows] - w.start.t0
        for i in range(3):
            q[w.rows, i] = np.interp(tau, result.t, result.q[:, i])
        for name in pressures:
            pressures[name][w.rows] = np.interp(tau, result.t, result.pressures[name])
    spans = tuple((w.start.t0, w.start.t0 + w.duration) for w in windows)
    return Replay(log.t.copy(), scored, q, pressures, spans, failed)


def replay(
    wrist: Wrist,
    log: Log,
    hydraulics: HydraulicParameters | None = None,
    *,
    window: float = 0.25,
    settle: float = 0.02,
    max_windows: int | None = None,
    tolerance: float = 1e-8,
) -> Replay:
    """A model's prediction of a log: its valve commands replayed window by window from the logged states.

    Args:
        wrist: The wrist (its payload in it: :meth:`~wristdyn.Wrist.with_payload`).
        log: The log.
        hydraulics: The circuit (default :func:`~wristdyn.default_hydraulics`).
        window: Length of each window [s].
        settle: Unscored start of each window [s].
        max_windows: Most windows (None: every window of the log).
        tolerance: The integrator's relative tolerance (DOPRI5).
    """
    hyd = hydraulics if hydraulics is not None else default_hydraulics()
    windows = replay_windows(log, hyd, window=window, settle=settle, max_windows=max_windows)
    return _predict(wrist, log, hyd, windows, tolerance)


@dataclass(frozen=True)
class HydraulicFit:
    """The result of :func:`fit_hydraulic`.

    Attributes:
        estimates: ``part.field`` name → :class:`~wristdyn.identification.inertial.Estimate` (value, unit, standard
            error from the Jacobian at the solution).
        nominal: ``part.field`` name → the value the fit started from.
        hydraulics: The circuit parameters with the estimates in them.
        condition_number: Of the scaled Jacobian at the solution (columns: d residual / d ln value).
        unidentifiable: Names whose relative standard error exceeds :data:`UNIDENTIFIABLE`.
        rms_before: RMS pressure residual of the nominal parameters [Pa].
        rms_after: RMS pressure residual at the solution [Pa].
        evaluations: Replays of the whole set of windows the fit ran (Jacobian columns included).
        wall_time: Time the fit took [s].
        windows: (t0, t1) of each replayed window [s].
        message: The optimiser's termination message.
    """

    estimates: dict[str, Estimate]
    nominal: dict[str, float]
    hydraulics: HydraulicParameters
    condition_number: float
    unidentifiable: tuple[str, ...]
    rms_before: float
    rms_after: float
    evaluations: int
    wall_time: float
    windows: tuple[tuple[float, float], ...]
    message: str

    def apply(self, hydraulics: HydraulicParameters) -> HydraulicParameters:
        """``hydraulics`` with the estimated values (the identifiable ones and the others alike).

        Args:
            hydraulics: The circuit parameters to update (e.g. with friction from an inertial fit).
        """
        return with_values(hydraulics, {name: e.value for name, e in self.estimates.items()})


def _covariance(solution: OptimizeResult, n_parameters: int) -> tuple[np.ndarray, float]:
    """(covariance of the fitted ln values, condition number of the Jacobian at the solution)."""
    jac = np.asarray(solution.jac, dtype=float)
    m = jac.shape[0]
    s2 = 2.0 * float(solution.cost) / max(m - n_parameters, 1)
    singular = np.linalg.svd(jac, compute_uv=False)
    condition = float(singular[0] / singular[-1]) if singular[-1] > 0.0 else math.inf
    return s2 * np.linalg.pinv(jac.T @ jac), condition


def fit_hydraulic(
    wrist: Wrist,
    log: Log,
    *,
    hydraulics: HydraulicParameters | None = None,
    what: Sequence[str] = ("bulk_modulus", "rated_flow", "leakage"),
    window: float = 0.25,
    settle: float = 0.02,
    max_windows: int | None = 8,
    pressure_scale: float = PRESSURE_SCALE,
    tolerance: float = 1e-8,
) -> HydraulicFit:
    """Fit hydraulic parameters to a log by nonlinear least squares on its pressures (module docstring).

    Args:
        wrist: The wrist, its mechanics as known (payload, masses; friction is in hydraulics).
        log: The log (pressures of every node it has, commands; angles for the start states).
        hydraulics: The circuit the fit starts from (default :func:`~wristdyn.default_hydraulics`).
        what: Groups of :data:`GROUPS` and/or single ``part.field`` names to fit.
        window: Length of each replayed window [s].
        settle: Unscored start of each window [s].
        max_windows: Most windows replayed (evenly spread over the log; None: all).
        pressure_scale: Residuals are divided by this [Pa] (the transducers' noise).
        tolerance: The replays' integrator tolerance (DOPRI5; tight, for smooth finite differences).

    Returns:
        The estimates with standard errors, the updated circuit and the fit's statistics.

    Raises:
        UsageError: If a chosen parameter is 0 in the starting circuit (a ratio cannot be fitted).
        UnknownNameError: For an unknown name in what.
    """
    from scipy.optimize import least_squares

    wall0 = time.perf_counter()
    hyd = hydraulics if hydraulics is not None else default_hydraulics()
    names = parameter_names(what)
    scale = real_number("pressure_scale", pressure_scale, "finite and > 0 [Pa]", lower=0.0, lower_open=True)
    nominal = {name: field_value(hyd, name) for name in names}
    zero = [name for name, value in nominal.items() if value <= 0.0]
    if zero:
        raise UsageError("what", zero[0], "parameters that are > 0 in the starting hydraulics (fitted as ratios)")
    windows = replay_windows(log, hyd, window=window, settle=settle, max_windows=max_windows)
    channels = list(log.pressures)
    measured = np.concatenate([log.pressures[c][w.rows[w.scored]] for w in windows for c in channels])
    evaluations = 0

    def residuals(theta: np.ndarray) -> np.ndarray:
        """Scaled pressure residuals of the circuit with values nominal·exp(theta)."""
        nonlocal evaluations
        evaluations += 1
        trial = with_values(hyd, {n: nominal[n] * math.exp(v) for n, v in zip(names, theta, strict=True)})
        predicted = _predict(wrist, log, trial, windows, tolerance)
        values = np.concatenate([predicted.pressures[c][w.rows[w.scored]] for w in windows for c in channels])
        out = (values - measured) / scale
        return np.where(np.isfinite(out), out, _FAILED_RESIDUAL)

    theta0 = np.zeros(len(names))
    r0 = residuals(theta0)
    bound = math.log(RANGE)
    solution = least_squares(residuals, theta0, bounds=(-bound, bound), diff_step=1e-3, x_scale=1.0, method="trf")
    covariance, condition = _covariance(solution, len(names))
    estimates = {}
    for i, name in enumerate(names):
        value = nominal[name] * math.exp(float(solution.x[i]))
        std = value * math.sqrt(max(float(covariance[i, i]), 0.0))  # d value = value · d ln value
        estimates[name] = Estimate(value, UNITS[name.split(".")[1]], std)
    unidentifiable = tuple(n for n, e in estimates.items() if e.std_error > UNIDENTIFIABLE * abs(e.value))
    return HydraulicFit(
        estimates=estimates,
        nominal=nominal,
        hydraulics=with_values(hyd, {name: e.value for name, e in estimates.items()}),
        condition_number=condition,
        unidentifiable=unidentifiable,
        rms_before=float(np.sqrt(np.mean(r0**2))) * scale,
        rms_after=float(np.sqrt(np.mean(solution.fun**2))) * scale,
        evaluations=evaluations,
        wall_time=time.perf_counter() - wall0,
        windows=tuple((w.start.t0, w.start.t0 + w.duration) for w in windows),
        message=str(solution.message),
    )

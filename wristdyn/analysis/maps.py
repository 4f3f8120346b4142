"""Maps of the linear model over the workspace and the payload: ``wristdyn.linear_maps``.

One :func:`~wristdyn.analysis.linearize.linearize` per grid point (α, β, payload) at a fixed
roll angle γ, condensed into a few figures per point and returned as an
:class:`xarray.Dataset` with the conventions of the capability maps (issue 14): coordinates
``alpha``, ``beta`` [rad] and ``payload`` [kg] (and ``axis`` = pitch, swing, roll for the
per-axis variables), every variable with its ``units`` and ``description`` in its attributes,
and a ``status`` per point, ``"ok"`` or the reason its values are NaN:

* ``"outside workspace: …"`` — the pose is outside the joint limits (the limit error's message),
* ``"no equilibrium: …"`` — the supply cannot hold the static load there, or no static
  equilibrium is found (the :class:`~wristdyn.errors.SimulationError`'s message).

The figures of the poles leave out the *drift poles*, the real poles and pole pairs slower than
:data:`DRIFT_RATE`: a valve-controlled axis integrates the valve flow into position, so each
axis has a pole at or near zero (shifted by ~1e-2 1/s by leakage and gravity, or several exact
zeros with sealed chambers), a time constant beyond any manoeuvre and round-off-sized where it
is exactly zero. Their number is the variable ``drift_poles``.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from ..control.controller import PIDController
from ..errors import (
    ArgumentTypeError,
    InputShapeError,
    MissingDependencyError,
    OutOfRangeError,
    ParameterError,
    SimulationError,
    boolean,
    real_array,
    real_number,
)
from ..hydraulics.system import HydraulicParameters, default_hydraulics
from ..model.wrist import Wrist
from .closed_loop import checked_controller
from .linearize import LinearModel, linearize
from .valves import centred_null

if TYPE_CHECKING:
    import xarray as xr

XARRAY_HINT = "pip install xarray (a dependency of wristdyn: reinstall it with pip install -e .)"
"""How to install xarray, which :func:`linear_maps` returns its maps in."""

AXES = ("pitch", "swing", "roll")
"""The ``axis`` coordinate of the per-axis variables."""

DRIFT_RATE = 0.1
"""[1/s]: poles with |p| at or below this are drift poles (time constant ≥ 10 s), left out of the pole figures."""

OK = "ok"
"""The ``status`` of a grid point whose values are computed."""
OUTSIDE_WORKSPACE = "outside workspace"
"""Prefix of the ``status`` of a pose outside the joint limits."""
NO_EQUILIBRIUM = "no equilibrium"
"""Prefix of the ``status`` of a point where the static load cannot be held (or no equilibrium is found)."""

POINT_DIMS = ("alpha", "beta", "payload")
AXIS_DIMS = (*POINT_DIMS, "axis")

OPEN_LOOP_VARIABLES: dict[str, tuple[tuple[str, ...], str, str]] = {
    "slowest_real_pole": (
        POINT_DIMS,
        "1/s",
        f"the real pole of A nearest zero beyond the drift poles (|p| > {DRIFT_RATE:g} 1/s); < 0 decays",
    ),
    "fastest_real_pole": (POINT_DIMS, "1/s", "the real pole of A farthest from zero"),
    "least_damped_frequency": (
        POINT_DIMS,
        "Hz",
        f"natural frequency |p|/2π of the least-damped complex pole pair (|p| > {DRIFT_RATE:g} 1/s); "
        "NaN if the model has none (oscillatory_pairs = 0)",
    ),
    "least_damped_damping": (
        POINT_DIMS,
        "1",
        "damping ratio −Re p/|p| of that pole pair; NaN if the model has none (oscillatory_pairs = 0)",
    ),
    "oscillatory_pairs": (POINT_DIMS, "1", f"number of complex pole pairs with |p| > {DRIFT_RATE:g} 1/s"),
    "drift_poles": (
        POINT_DIMS,
        "1",
        f"number of poles with |p| <= {DRIFT_RATE:g} 1/s (the valve-controlled axes' position integrators)",
    ),
    "u0": (AXIS_DIMS, "1", "the equilibrium valve command of each axis (the spool offset that holds the load)"),
}
"""Open-loop variables: name → (dimensions, units, description)."""

CLOSED_LOOP_VARIABLES: dict[str, tuple[tuple[str, ...], str, str]] = {
    "bandwidth": (
        AXIS_DIMS,
        "Hz",
        "closed-loop bandwidth of each axis: where |r → q| first falls 3 dB below its low-frequency gain "
        "(ClosedLoopModel.bandwidth); inf if it never does below Nyquist, NaN where the loop is unstable (stable = 0)",
    ),
    "gain_margin": (
        AXIS_DIMS,
        "dB",
        "gain margin of each axis's loop broken at its valve command (ClosedLoopModel.margins); "
        "inf if the phase never crosses −180°",
    ),
    "phase_margin": (
        AXIS_DIMS,
        "deg",
        "phase margin of each axis's loop broken at its valve command; inf if the loop gain never crosses 1",
    ),
    "gain_crossover": (
        AXIS_DIMS,
        "Hz",
        "frequency of the phase margin's crossing |L| = 1; NaN if there is none (phase_margin = inf)",
    ),
    "stable": (POINT_DIMS, "1", "1 if every closed-loop pole is inside the unit circle, else 0"),
}
"""Closed-loop variables (the discrete loop under the PID): name → (dimensions, units, description)."""


def _require_xarray() -> Any:
    """The xarray module, or a MissingDependencyError with an install hint."""
    try:
        import xarray
    except ImportError as exc:  # pragma: no cover - xarray is a dependency
        raise MissingDependencyError("xarray", "xarray is not installed", XARRAY_HINT) from exc
    return xarray


def _grid(name: str, values: Any, valid: str, *, lower: float = -np.inf) -> np.ndarray:
    """A 1-D, non-empty, finite grid coordinate (a scalar is a grid of one) as a float copy."""
    grid = np.atleast_1d(real_array(name, values, valid)).astype(float)
    if grid.ndim != 1 or grid.size == 0:
        raise InputShapeError(name, grid.shape, "(n,) with n >= 1")
    if not (np.all(np.isfinite(grid)) and np.all(grid >= lower)):
        raise ParameterError(name, grid.tolist(), valid)
    return grid


def open_loop_figures(model: LinearModel) -> dict[str, Any]:
    """The open-loop variables of :data:`OPEN_LOOP_VARIABLES` for one linear model.

    Args:
        model: The linear model of one grid point.

    Returns:
        Name → value (a float, or (3,) for ``u0``); NaN where a model has no such pole.
    """
    real = model.real_poles()
    real_fast = real[np.abs(real) > DRIFT_RATE]
    frequency, damping = model.oscillatory_poles()
    pairs = 2.0 * np.pi * frequency > DRIFT_RATE
    out: dict[str, Any] = {
        "slowest_real_pole": float(real_fast[np.argmin(np.abs(real_fast))]) if real_fast.size else np.nan,
        "fastest_real_pole": float(real_fast[np.argmax(np.abs(real_fast))]) if real_fast.size else np.nan,
        "least_damped_frequency": np.nan,
        "least_damped_damping": np.nan,
        "oscillatory_pairs": float(np.count_nonzero(pairs)),
        "drift_poles": float(np.count_nonzero(np.abs(model.poles()) <= DRIFT_RATE)),
        "u0": np.asarray(model.u0, dtype=float),
    }
    if np.any(pairs):
        k = int(np.argmin(np.where(pairs, damping, np.inf)))
        out["least_damped_frequency"] = float(frequency[k])
        out["least_damped_damping"] = float(damping[k])
    return out


def closed_loop_figures(model: LinearModel, controller: PIDController | None) -> dict[str, Any]:
    """The open-loop figures and those of :data:`CLOSED_LOOP_VARIABLES` for one linear model.

    Args:
        model: The linear model of one grid point.
        controller: The PID that closes the loop (None: the default ``PIDController(None)``).

    Returns:
        Name → value: floats, (3,) arrays for the per-axis variables.
    """
    loop = model.closed_loop(controller)
    margins = loop.margins()
    return {
        **open_loop_figures(model),
        "bandwidth": loop.bandwidth(),
        "gain_margin": margins.gain_margin_db,
        "phase_margin": margins.phase_margin_deg,
        "gain_crossover": margins.gain_crossover_hz,
        "stable": float(loop.is_stable()),
    }


def _reason(prefix: str, exc: Exception) -> str:
    """A status ``"<prefix>: <the error's first line>"`` (a SimulationError's ``t = 0 s:`` left out)."""
    text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
    return f"{prefix}: {re.sub(r'^t = [^:]*: ', '', text)}"


def _evaluate(
    figures: Callable[[LinearModel], dict[str, Any]],
    wrist: Wrist,
    q: np.ndarray,
    payload: float,
    hydraulics: HydraulicParameters | None,
) -> tuple[str, dict[str, Any] | None]:
    """(status, figures) of one grid point; figures is None unless the status is ok."""
    try:
        model = linearize(wrist, q, payload=payload, hydraulics=hydraulics)
    except OutOfRangeError as exc:
        return _reason(OUTSIDE_WORKSPACE, exc), None
    except SimulationError as exc:
        return _reason(NO_EQUILIBRIUM, exc), None
    return OK, figures(model)


def build_dataset(
    coords: dict[str, np.ndarray],
    variables: dict[str, tuple[tuple[str, ...], str, str]],
    values: dict[str, np.ndarray],
    status: np.ndarray,
    attrs: dict[str, Any],
) -> xr.Dataset:
    """The maps as an xarray.Dataset: coordinates and variables with their units and descriptions.

    Args:
        coords: ``alpha``, ``beta`` [rad], ``payload`` [kg] grids.
        variables: Name → (dimensions, units, description) of each variable in ``values``.
        values: Name → array over its dimensions.
        status: The status of each point (alpha, beta, payload).
        attrs: The dataset's attributes.

    Returns:
        The dataset.
    """
    description = (
        f"'{OK}', or why the point's values are NaN: '{OUTSIDE_WORKSPACE}: …' (joint limits) or "
        f"'{NO_EQUILIBRIUM}: …' (the supply cannot hold the static load, or no equilibrium is found)"
    )
    grids = {**coords, "axis": np.array(AXES)}
    return map_dataset(variables, values, (POINT_DIMS, status, description), grids, COORDINATE_ATTRS, attrs)


COORDINATE_ATTRS: dict[str, dict[str, str]] = {
    "alpha": {"units": "rad", "description": "pitch angle α"},
    "beta": {"units": "rad", "description": "side-swing angle β"},
    "payload": {"units": "kg", "description": "mass at the tool point P"},
    "axis": {"units": "", "description": "actuated axis: pitch (x1 → α), swing (x2 → β), roll (θm → γ)"},
}
"""Units and descriptions of the coordinates the workspace maps share (``linear_maps``, ``capability``)."""


def map_dataset(
    variables: dict[str, tuple[tuple[str, ...], str, str]],
    values: dict[str, np.ndarray],
    status: tuple[tuple[str, ...], np.ndarray, str],
    grids: dict[str, np.ndarray],
    coord_attrs: dict[str, dict[str, str]],
    attrs: dict[str, Any],
) -> Any:
    """A workspace map as an ``xarray.Dataset``: each variable with its units and description, a status per point.

    Args:
        variables: Name → (dims, units, description).
        values: Name → array of each variable (shaped as its dims).
        status: (dims, per-point strings, description of the status values).
        grids: Coordinate name → its values.
        coord_attrs: Coordinate name → its ``units`` and ``description``.
        attrs: The dataset's attributes.
    """
    xr_mod = _require_xarray()
    data_vars: dict[str, Any] = {
        name: (dims, values[name], {"units": units, "description": text})
        for name, (dims, units, text) in variables.items()
    }
    dims, per_point, description = status
    data_vars["status"] = (dims, per_point, {"units": "", "description": description})
    return xr_mod.Dataset(
        data_vars=data_vars,
        coords={name: (name, grid, coord_attrs[name]) for name, grid in grids.items()},
        attrs=attrs,
    )


def linear_maps(
    wrist: Wrist,
    *,
    alpha: ArrayLike,
    beta: ArrayLike,
    payload: ArrayLike = (0.0,),
    gamma: float = 0.0,
    hydraulics: HydraulicParameters | None = None,
    controller: PIDController | None = None,
    closed_loop: bool = True,
    centre_null: bool = True,
) -> xr.Dataset:
    """The linear model's poles, closed-loop bandwidth and margins over the workspace and payloads.

    Each point (α, β, payload) is :func:`~wristdyn.analysis.linearize.linearize` at q = (α, β, γ)
    (≈2 ms), condensed into the variables of :data:`OPEN_LOOP_VARIABLES`, and its discrete closed
    loop under the PID (:meth:`~wristdyn.analysis.linearize.LinearModel.closed_loop`, ≈25 ms: the
    margin and bandwidth searches) into those of :data:`CLOSED_LOOP_VARIABLES`. See the module
    docstring for the drift poles left out and for the ``status`` of the points that are NaN.

    Args:
        wrist: The wrist (``wristdyn.load()``).
        alpha: Pitch angles α [rad], 1-D (a scalar is a grid of one).
        beta: Side-swing angles β [rad], 1-D.
        payload: Masses at the tool point P [kg], 1-D, each >= 0.
        gamma: The roll angle γ of every point [rad].
        hydraulics: Circuit parameters (default :func:`~wristdyn.hydraulics.default_hydraulics`).
        controller: The three-axis PID that closes the loop (None: the default
            ``PIDController(None)``, default gains at 1 kHz).
        closed_loop: Compute the closed-loop variables (False: the open-loop ones only, ~8× faster).
        centre_null: Linearise with every zero-lapped servo valve's null centred in its edge
            rounding (:func:`~wristdyn.analysis.valves.centred_null`), as the demo summary and
            :func:`~wristdyn.analysis.valves.valve_limit` do: at the exact zero-lap corner a valve
            has no flow gain and its axis no loop (the roll, which carries no static load, sits
            there). False: the circuit as given.

    Returns:
        A Dataset with coordinates ``alpha``, ``beta`` [rad], ``payload`` [kg], ``axis``; the
        variables of :data:`OPEN_LOOP_VARIABLES` (and :data:`CLOSED_LOOP_VARIABLES`) and
        ``status``, each with ``units`` and ``description`` attributes; attributes ``gamma``
        [rad], ``drift_rate`` [1/s] and, closed, ``sample_rate`` [Hz].

    Raises:
        ArgumentTypeError, InputShapeError, ParameterError: For bad arguments.
        UsageError: If controller is neither None nor a three-axis PIDController.
        MissingDependencyError: If xarray is not installed.

    Example:
        >>> import numpy as np, wristdyn
        >>> maps = wristdyn.linear_maps(wristdyn.load(), alpha=[0.0, 0.3], beta=[0.0], payload=[0.0, 10.0])
        >>> maps["least_damped_frequency"].dims, maps["phase_margin"].dims[-1], maps["bandwidth"].attrs["units"]
        (('alpha', 'beta', 'payload'), 'axis', 'Hz')
    """
    if not isinstance(wrist, Wrist):
        raise ArgumentTypeError("wrist", wrist, "a Wrist (wristdyn.load())")
    if hydraulics is not None and not isinstance(hydraulics, HydraulicParameters):
        raise ArgumentTypeError("hydraulics", hydraulics, "HydraulicParameters or None")
    coords = {
        "alpha": _grid("alpha", alpha, "1-D finite angles [rad]"),
        "beta": _grid("beta", beta, "1-D finite angles [rad]"),
        "payload": _grid("payload", payload, "1-D finite masses >= 0 [kg]", lower=0.0),
    }
    roll = real_number("gamma", gamma, "finite [rad]")
    closed = boolean("closed_loop", closed_loop)
    if boolean("centre_null", centre_null):
        hydraulics = centred_null(hydraulics if hydraulics is not None else default_hydraulics())
    pid = checked_controller(controller)
    _require_xarray()
    variables = {**OPEN_LOOP_VARIABLES, **(CLOSED_LOOP_VARIABLES if closed else {})}
    figures_of: Callable[[LinearModel], dict[str, Any]] = (
        (lambda model: closed_loop_figures(model, pid)) if closed else open_loop_figures
    )
    shape = tuple(len(coords[d]) for d in POINT_DIMS)
    values = {
        name: np.full(shape + (len(AXES),) * (dims == AXIS_DIMS), np.nan) for name, (dims, _, _) in variables.items()
    }
    status = np.full(shape, OK, dtype=object)
    for index in np.ndindex(*shape):
        i, j, k = index
        q = np.array([coords["alpha"][i], coords["beta"][j], roll])
        status[index], figures = _evaluate(figures_of, wrist, q, float(coords["payload"][k]), hydraulics)
        for name, value in (figures or {}).items():
            values[name][index] = value
    attrs = {
        "title": "linear model of the wrist over the workspace (wristdyn.linear_maps)",
        "gamma": roll,
        "gamma_units": "rad",
        "drift_rate": DRIFT_RATE,
        "drift_rate_units": "1/s",
        **({"sample_rate": float(pid.sample_rate), "sample_rate_units": "Hz"} if closed else {}),
    }
    return build_dataset(coords, variables, values, status.astype(str), attrs)


__all__ = [
    "AXES",
    "CLOSED_LOOP_VARIABLES",
    "DRIFT_RATE",
    "NO_EQUILIBRIUM",
    "OK",
    "OPEN_LOOP_VARIABLES",
    "OUTSIDE_WORKSPACE",
    "linear_maps",
]

"""Figures of the linear model (needs matplotlib): Bode plots, pole maps and maps over the workspace.

:func:`plot_bode` draws the frequency response of a
:class:`~wristdyn.analysis.linearize.LinearModel` (magnitude [dB], phase [deg]);
:func:`plot_pole_map` its poles in the s-plane with lines of constant damping;
:func:`plot_linear_maps` the maps of :func:`~wristdyn.analysis.maps.linear_maps` over (α, β),
one column per payload. Conventions (colours, ``gid`` of each line, saving) are
:mod:`wristdyn.viz.figure`'s.

Example:
    >>> import numpy as np, wristdyn
    >>> from wristdyn.viz import plot_bode
    >>> fig = plot_bode(wristdyn.linearize(wristdyn.load(), np.zeros(3)), path="bode.png")  # doctest: +SKIP
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..analysis.closed_loop import ClosedLoopModel
from ..analysis.linearize import LinearModel
from ..analysis.maps import DRIFT_RATE, NO_EQUILIBRIUM, OK, OUTSIDE_WORKSPACE
from ..errors import ArgumentTypeError, InputShapeError, UnknownNameError, UsageError, real_array
from .figure import AXIS_COLOURS, DEFAULT_DPI, REFERENCE_COLOUR, Axes, Figure, _finish, _legend, _new_figure

__all__ = ["CLOSED_MAP_VARIABLES", "DAMPING_LINES", "MAP_VARIABLES", "plot_bode", "plot_linear_maps", "plot_pole_map"]

DAMPING_LINES = (0.1, 0.4, 0.7, 0.9)
"""Damping ratios [-] drawn as reference lines on a pole map."""

MAP_VARIABLES = ("least_damped_frequency", "least_damped_damping", "slowest_real_pole")
"""The variables :func:`plot_linear_maps` draws by default for open-loop maps."""
CLOSED_MAP_VARIABLES = ("least_damped_frequency", "bandwidth", "phase_margin")
"""The variables :func:`plot_linear_maps` draws by default for maps with the closed loop."""

_OUTPUT_AXIS = {"alpha": "pitch", "beta": "swing", "gamma": "roll", "x1": "pitch", "x2": "swing", "theta_m": "roll"}
"""Output name → the axis whose colour it is drawn in."""


def _check_model(model: Any) -> LinearModel | ClosedLoopModel:
    if not isinstance(model, LinearModel | ClosedLoopModel):
        raise ArgumentTypeError(
            "model", model, "a LinearModel (wristdyn.linearize) or a ClosedLoopModel (LinearModel.closed_loop)"
        )
    return model


def _plant(model: LinearModel | ClosedLoopModel) -> LinearModel:
    """The continuous model (a closed loop's plant)."""
    return model.plant if isinstance(model, ClosedLoopModel) else model


def _pose(model: LinearModel | ClosedLoopModel) -> str:
    """The equilibrium pose of a model, in degrees, for a title."""
    return "(" + ", ".join(f"{math.degrees(v):.1f}" for v in _plant(model).q) + ") deg"


def _select(name: str, wanted: Sequence[str] | None, names: Sequence[str], default: int) -> list[int]:
    """Indices of the wanted names among names (default: the first ``default``)."""
    if wanted is None:
        return list(range(min(default, len(names))))
    if isinstance(wanted, str) or not isinstance(wanted, Sequence):
        raise ArgumentTypeError(name, wanted, f"a sequence of names from {', '.join(names)}")
    if len(wanted) == 0:
        raise UsageError(name, list(wanted), "at least one name")
    out = []
    for item in wanted:
        if item not in names:
            raise UnknownNameError(name[:-1], item, f"the model's {name}: {', '.join(names)}")
        out.append(list(names).index(item))
    return out


def _frequencies(f: ArrayLike | None, model: LinearModel | ClosedLoopModel) -> np.ndarray:
    """The frequencies of a Bode plot [Hz]: 400 from 0.1 Hz to 1 kHz (a closed loop: to its Nyquist frequency)."""
    if f is None:
        top = model.nyquist if isinstance(model, ClosedLoopModel) else 1e3
        return np.geomspace(0.1, top, 400)
    freqs = np.atleast_1d(real_array("f", f, "1-D frequencies [Hz], finite and > 0"))
    if freqs.ndim != 1 or freqs.size < 2:
        raise InputShapeError("f", freqs.shape, "(n,) with n >= 2 frequencies [Hz]")
    return freqs  # the model's frequency_response checks the values


def _colour(output: str, k: int) -> str:
    axis = _OUTPUT_AXIS.get(output)
    return AXIS_COLOURS[axis] if axis is not None else f"C{3 + k}"


def plot_bode(
    model: LinearModel | ClosedLoopModel,
    *,
    inputs: Sequence[str] | None = None,
    outputs: Sequence[str] | None = None,
    f: ArrayLike | None = None,
    path: str | Path | None = None,
    dpi: float = DEFAULT_DPI,
) -> Figure:
    """Bode plot of a linear model or its closed loop: magnitude [dB] and phase [deg] against frequency [Hz].

    One column per input, holding the responses of every selected output to it, coloured by axis
    (α blue, β orange, γ green); lines carry the gids ``magnitude_<output>_<input>`` and
    ``phase_<output>_<input>``. The magnitude is 20·log10 |G| of the output's unit per the
    input's unit (rad per unit valve command for a LinearModel's defaults, rad per rad of
    reference for a ClosedLoopModel's, with a −3 dB line); the phase is unwrapped.

    Args:
        model: The linear model (:func:`wristdyn.linearize`) or its closed loop
            (:meth:`~wristdyn.analysis.linearize.LinearModel.closed_loop`).
        inputs: Input names (default the first three: the valve commands ``u_pitch``, ``u_swing``,
            ``u_roll``, or a closed loop's references ``alpha_ref``, ``beta_ref``, ``gamma_ref``).
        outputs: Output names (default the joint angles ``alpha``, ``beta``, ``gamma``).
        f: Frequencies [Hz], 1-D, at least two, finite and > 0, for a closed loop at most its
            Nyquist frequency (default 400 from 0.1 Hz to 1 kHz or to the Nyquist frequency).
        path: Save the figure there (``.png``, ``.pdf`` or ``.svg``), if given.
        dpi: Resolution of a saved raster image [dots per inch].

    Returns:
        The figure (2 rows × one column per input).

    Raises:
        ArgumentTypeError: If model is neither model kind or a name list is not a sequence.
        UnknownNameError: If an input or output name is not the model's.
        UsageError: For an empty name list or an unknown file suffix.
        InputShapeError, ParameterError: For bad frequencies.
    """
    lin = _check_model(model)
    cols = _select("inputs", inputs, lin.input_names, 3)
    rows = _select("outputs", outputs, lin.output_names, 3)
    freqs = _frequencies(f, lin)
    response = lin.frequency_response(freqs)
    output_units = _plant(lin).output_units
    closed = isinstance(lin, ClosedLoopModel)
    fig = _new_figure(4.6 * len(cols) + 0.6, 6.4)
    axes = np.asarray(fig.subplots(2, len(cols), sharex=True, squeeze=False))
    for c, j in enumerate(cols):
        ax_mag, ax_phase = axes[0, c], axes[1, c]
        for k, i in enumerate(rows):
            g = response[i, j]
            magnitude = np.where(np.abs(g) > 0.0, np.abs(g), np.nan)
            pair = f"{lin.output_names[i]}_{lin.input_names[j]}"
            style = {"color": _colour(lin.output_names[i], k), "lw": 1.6}
            label = f"{lin.output_names[i]} [{output_units[i]}]"
            ax_mag.semilogx(freqs, 20.0 * np.log10(magnitude), gid=f"magnitude_{pair}", label=label, **style)
            ax_phase.semilogx(freqs, np.degrees(np.unwrap(np.angle(g))), gid=f"phase_{pair}", label=label, **style)
        if closed:
            ax_mag.axhline(-3.0, color=REFERENCE_COLOUR, ls=":", lw=1.0, label="−3 dB", gid="minus_3_db")
        ax_mag.set_title(f"from {lin.input_names[j]} [{lin.input_units[j]}]")
        ax_mag.set_ylabel("magnitude [dB]")
        ax_phase.set_ylabel("phase [deg]")
        ax_phase.set_xlabel("frequency [Hz]")
        for ax in (ax_mag, ax_phase):
            ax.grid(True, which="both", alpha=0.3)
        _legend(ax_mag, loc="best", fontsize=8)
    kind = f"Closed-loop (PID at {1.0 / lin.dt:g} Hz)" if isinstance(lin, ClosedLoopModel) else "Open-loop"
    fig.suptitle(f"{kind} frequency response about the equilibrium at q = {_pose(lin)}")
    return _finish(fig, path, dpi)


def _damping_lines(ax: Axes, radius: float, damping: Sequence[float]) -> None:
    """Rays of constant damping ζ from the origin to |s| = radius in the left half-plane, labelled."""
    omega = np.concatenate([[0.0], np.logspace(-2.0, math.log10(radius), 200)])
    for n, zeta in enumerate(damping):
        s = omega * (-zeta + 1j * math.sqrt(1.0 - zeta * zeta))
        for sign in (1.0, -1.0):
            ax.plot(s.real, sign * s.imag, color=REFERENCE_COLOUR, lw=0.7, ls=":", gid=f"damping_{zeta:g}")
        height = radius ** (0.8 - 0.08 * (n % 2))  # labels along two lines Im s = −height, staggered
        where = (-zeta * height / math.sqrt(1.0 - zeta * zeta), -height)
        ax.annotate(f"ζ = {zeta:g}", where, fontsize=7, color=REFERENCE_COLOUR, ha="left", va="top")


def _z_damping_lines(ax: Axes, dt: float, damping: Sequence[float]) -> None:
    """Curves z = exp(s·dt) of constant damping ζ, from z = 1 to the Nyquist angle π, labelled."""
    for zeta in damping:
        root = math.sqrt(1.0 - zeta * zeta)
        omega = np.linspace(0.0, math.pi / (dt * root), 300)
        z = np.exp(omega * (-zeta + 1j * root) * dt)
        for sign in (1.0, -1.0):
            ax.plot(z.real, sign * z.imag, color=REFERENCE_COLOUR, lw=0.7, ls=":", gid=f"damping_{zeta:g}")
        k = len(z) // 2
        ax.annotate(f"ζ = {zeta:g}", (z.real[k], z.imag[k]), fontsize=7, color=REFERENCE_COLOUR, ha="left")


def _check_damping(damping: Any) -> list[float]:
    ratios = np.atleast_1d(real_array("damping", damping, "damping ratios in [0, 1)"))
    if ratios.ndim != 1 or not np.all((ratios >= 0.0) & (ratios < 1.0)):
        raise UsageError("damping", ratios.tolist(), "1-D damping ratios in [0, 1)")
    return [float(z) for z in ratios]


def _pairs(s_poles: np.ndarray, limit: int) -> list[tuple[int, str]]:
    """(index, "f Hz, ζ = …") of the complex pairs (upper half), least damped first, at most ``limit``.

    Frequency [Hz] and damping [-] are those of the s-plane pole; drift poles (|s| <= DRIFT_RATE)
    and repeats of a label are left out.
    """
    upper = (s_poles.imag > 0.0) & (np.abs(s_poles) > DRIFT_RATE)
    zeta = np.where(upper, -s_poles.real / np.where(upper, np.abs(s_poles), 1.0), np.inf)
    out: list[tuple[int, str]] = []
    for k in np.flatnonzero(upper)[np.argsort(zeta[upper])]:
        text = f"{abs(s_poles[k]) / (2 * math.pi):.1f} Hz, ζ = {zeta[k]:.3f}"
        if text not in {t for _, t in out} and len(out) < limit:
            out.append((int(k), text))
    return out


def _z_plane(ax: Axes, model: ClosedLoopModel, poles: np.ndarray, ratios: Sequence[float]) -> str:
    """Draw the z-plane parts (unit circle, damping curves, a zoom on z ≈ 1, the pairs' list); the title."""
    _z_damping_lines(ax, model.dt, ratios)
    theta = np.linspace(0.0, 2.0 * math.pi, 721)
    ax.plot(np.cos(theta), np.sin(theta), color="black", lw=1.0, label="unit circle |z| = 1", gid="unit_circle")
    s_poles = np.full(poles.shape, complex(math.nan, math.nan))
    nonzero = np.abs(poles) > 0.0  # z = 0: a pure delay (the PID's stored samples), no s-plane pole
    s_poles[nonzero] = np.log(poles[nonzero].astype(complex)) / model.dt
    pairs = _pairs(s_poles, 6)
    listing = "least-damped pairs (s = ln z / T):\n" + "\n".join(text for _, text in pairs)
    ax.text(0.02, 0.98, listing, transform=ax.transAxes, fontsize=8, va="top", gid="pairs")
    bound = max(1.1, 1.05 * float(np.max(np.abs(poles))))
    ax.set_xlim(-bound, bound)
    ax.set_ylim(-bound, bound)
    ax.set_aspect("equal")
    near = poles[np.abs(poles) > 0.5]
    if near.size:  # the slow poles crowd z = 1: a zoom on them
        left, top = float(np.min(near.real)) - 0.03, float(np.max(np.abs(near.imag))) + 0.03
        inset = ax.inset_axes((0.04, 0.04, 0.42, 0.42), xlim=(left, min(1.02, bound)), ylim=(-top, top))
        inset.plot(np.cos(theta), np.sin(theta), color="black", lw=1.0)
        inset.plot(poles.real, poles.imag, "x", color="tab:red", ms=7, mew=1.5, gid="poles_zoom")
        inset.tick_params(labelsize=7)
        inset.grid(True, alpha=0.25)
        ax.indicate_inset_zoom(inset, edgecolor="0.5")
    ax.set_xlabel("real part of z [-]")
    ax.set_ylabel("imaginary part of z [-]")
    verdict = "stable" if model.is_stable() else "UNSTABLE"
    largest = float(np.max(np.abs(poles)))
    shown = f"1 − {1.0 - largest:.2g}" if 0.999 < largest < 1.0 else f"{largest:.4f}"
    return f"Closed-loop poles (PID at {1.0 / model.dt:g} Hz) at q = {_pose(model)}: {verdict}, largest |z| = {shown}"


def plot_pole_map(
    model: LinearModel | ClosedLoopModel,
    *,
    damping: Sequence[float] = DAMPING_LINES,
    path: str | Path | None = None,
    dpi: float = DEFAULT_DPI,
) -> Figure:
    """The poles of a linear model in the s-plane [1/s], or of its closed loop in the z-plane, with damping lines.

    A LinearModel's poles span five decades (the spool and chamber modes at 10²–10⁴ 1/s, the
    axes' drift poles at ~1e-2 1/s), so both axes are symmetric-logarithmic (linear within
    ±1 1/s), with rays of constant damping. A ClosedLoopModel's poles z are drawn with the unit
    circle (the stability boundary) and the curves z = exp(s·T) of constant damping. Complex
    pairs are labelled with the natural frequency [Hz] and damping [-] of their s-plane pole
    (z: s = ln z / T, the least-damped six listed in a corner, and a zoom on the slow poles that
    crowd z = 1). The poles carry the gid ``poles``.

    Args:
        model: The linear model (:func:`wristdyn.linearize`) or its closed loop
            (:meth:`~wristdyn.analysis.linearize.LinearModel.closed_loop`).
        damping: The damping ratios [-] of the reference lines, each in [0, 1).
        path: Save the figure there (``.png``, ``.pdf`` or ``.svg``), if given.
        dpi: Resolution of a saved raster image [dots per inch].

    Returns:
        The figure (one axes).

    Raises:
        ArgumentTypeError: If model is neither model kind.
        UsageError: For a damping ratio outside [0, 1) or an unknown file suffix.
    """
    lin = _check_model(model)
    ratios = _check_damping(damping)
    poles = lin.poles()
    fig = _new_figure(9.0, 6.5) if isinstance(lin, LinearModel) else _new_figure(8.0, 7.5)
    ax = fig.subplots()
    if isinstance(lin, ClosedLoopModel):
        title = _z_plane(ax, lin, poles, ratios)
    else:
        radius = float(max(np.max(np.abs(poles)), 1.0))
        _damping_lines(ax, radius, ratios)
        pairs = _pairs(poles, 12)
        for k, text in pairs:
            ax.annotate(text, (poles[k].real, poles[k].imag), xytext=(6, 6), textcoords="offset points", fontsize=8)
        ax.set_xscale("symlog", linthresh=1.0)
        ax.set_yscale("symlog", linthresh=1.0)
        ax.set_xlim(-2.0 * radius, max(1.0, 2.0 * float(np.max(poles.real))))
        ax.set_xlabel("real part [1/s] (symmetric log)")
        ax.set_ylabel("imaginary part [1/s] (symmetric log)")
        n_pairs = int(np.count_nonzero((poles.imag > 0.0) & (np.abs(poles) > DRIFT_RATE)))
        title = (
            f"Poles of the linear model at q = {_pose(lin)}: {n_pairs} complex pairs, "
            f"largest real part {np.max(poles.real):.3g} 1/s"
        )
    ax.plot(poles.real, poles.imag, "x", color="tab:red", ms=8, mew=1.8, label=f"poles ({poles.size})", gid="poles")
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.axvline(0.0, color="0.6", lw=0.6)
    ax.grid(True, alpha=0.25)
    ax.legend(loc="upper right" if isinstance(lin, ClosedLoopModel) else "lower left", fontsize=8)
    fig.suptitle(title)
    return _finish(fig, path, dpi)


def _edges(centres: np.ndarray) -> np.ndarray:
    """Cell edges around grid centres (±0.5 of a unit for a single centre)."""
    if centres.size == 1:
        return np.array([centres[0] - 0.5, centres[0] + 0.5])
    mid = 0.5 * (centres[1:] + centres[:-1])
    return np.concatenate([[2 * centres[0] - mid[0]], mid, [2 * centres[-1] - mid[-1]]])


def _panels(dataset: Any, variables: Sequence[str] | None) -> list[tuple[str, str | None]]:
    """(variable, axis or None) of each row of maps."""
    default = CLOSED_MAP_VARIABLES if "bandwidth" in dataset.data_vars else MAP_VARIABLES
    present = [name for name in default if name in dataset.data_vars] if variables is None else list(variables)
    if isinstance(variables, str):
        raise ArgumentTypeError("variables", variables, "a sequence of variable names")
    if not present:
        raise UsageError("variables", present, "at least one variable of the dataset")
    rows: list[tuple[str, str | None]] = []
    for name in present:
        if name not in dataset.data_vars or name == "status":
            names = ", ".join(v for v in dataset.data_vars if v != "status")
            raise UnknownNameError("variable", name, f"the dataset's variables: {names}")
        axes = list(dataset[name]["axis"].values) if "axis" in dataset[name].dims else [None]
        rows.extend((name, axis) for axis in axes)
    return rows


def _check_dataset_type(dataset: Any, source: str) -> None:
    """Refuse anything but an xarray.Dataset (``source``: the function that makes the expected one)."""
    try:
        import xarray
    except ImportError as exc:  # pragma: no cover - xarray is a dependency
        raise ArgumentTypeError("dataset", dataset, "an xarray.Dataset (xarray is not installed)") from exc
    if not isinstance(dataset, xarray.Dataset):
        raise ArgumentTypeError("dataset", dataset, f"an xarray.Dataset from {source}")


def _check_dataset(dataset: Any) -> None:
    """Refuse anything but a Dataset with the coordinates and status of :func:`linear_maps`."""
    _check_dataset_type(dataset, "wristdyn.linear_maps")
    missing = [c for c in ("alpha", "beta", "payload") if c not in dataset.coords]
    if missing or "status" not in dataset.data_vars:
        raise UsageError(
            "dataset", f"coordinates {list(dataset.coords)}", "a dataset of linear_maps (alpha, beta, payload, status)"
        )


_STATUS_MARKS = ((OUTSIDE_WORKSPACE, "o", "0.6"), (NO_EQUILIBRIUM, "x", "black"))
"""(status prefix, marker, colour) of the points a map leaves uncoloured."""
NOT_FINITE = "ok, but ±inf or NaN (see the variable's description)"
"""Legend of the points whose status is ok and whose value is not finite (e.g. no gain crossover)."""


def _finite_range(arrays: Sequence[np.ndarray]) -> tuple[float, float]:
    """(min, max) of the finite values of some arrays, (0, 1) if there are none: one colour scale for them."""
    finite = np.concatenate([np.ravel(a)[np.isfinite(np.ravel(a))] for a in arrays])
    return (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)


def _map_panel(
    ax: Axes,
    grid: tuple[np.ndarray, np.ndarray],
    values: np.ndarray,
    value_range: tuple[float, float],
    gid: str,
    status: np.ndarray,
    marks: dict[str, Any],
) -> Any:
    """One α × β map [deg]: the values (α rows, β columns) as cells coloured over ``value_range``, NaN left blank.

    The points left uncoloured are marked (:func:`_mark_status`); returns the mesh, for a colour bar.
    """
    alpha, beta = grid
    vmin, vmax = value_range
    mesh = ax.pcolormesh(
        _edges(beta), _edges(alpha), np.ma.masked_invalid(values), vmin=vmin, vmax=vmax, cmap="viridis", gid=gid
    )
    _mark_status(ax, status, values, grid, marks)
    ax.set_xlabel("β [deg]")
    ax.set_ylabel("α [deg]")
    return mesh


def _mark_status(
    ax: Axes, status: np.ndarray, values: np.ndarray, grid: tuple[np.ndarray, np.ndarray], marks: dict[str, Any]
) -> None:
    """Mark the points a map leaves uncoloured, one marker per reason; the first line of each goes into marks.

    The reasons: the status (outside the workspace, no equilibrium), or a value that is not finite
    at a point whose status is ok.
    """
    alpha, beta = grid
    ok = status == OK
    reasons = [
        (np.char.startswith(status, prefix), prefix, marker, colour, f"status_{prefix.replace(' ', '_')}")
        for prefix, marker, colour in _STATUS_MARKS
    ]
    reasons.append((ok & ~np.isfinite(values), NOT_FINITE, "+", "tab:red", "not_finite"))
    for where, prefix, marker, colour, gid in reasons:
        ii, jj = np.nonzero(where)
        if ii.size:
            (line,) = ax.plot(beta[jj], alpha[ii], marker, color=colour, ms=6, ls="none", label=prefix, gid=gid)
            marks.setdefault(prefix, line)


def plot_linear_maps(
    dataset: Any,
    *,
    variables: Sequence[str] | None = None,
    payload: Sequence[float] | None = None,
    path: str | Path | None = None,
    dpi: float = DEFAULT_DPI,
) -> Figure:
    """Maps over (α, β) [deg] of the variables of :func:`~wristdyn.analysis.maps.linear_maps`, one column per payload.

    Each variable is a row (a per-axis variable one row per axis), coloured with its own scale
    and its units on the colour bar. Points whose status is not ok are not coloured: a grey dot
    marks a pose outside the workspace, a black cross a load the supply cannot hold; a red plus
    marks a point whose status is ok but whose value is ±inf or NaN (a margin without crossing,
    the bandwidth of an unstable loop: the variable's description says which).

    Args:
        dataset: The Dataset of :func:`wristdyn.linear_maps`.
        variables: Variables to draw (default those of :data:`CLOSED_MAP_VARIABLES` if the dataset
            has the closed loop, else of :data:`MAP_VARIABLES`).
        payload: Payloads [kg] to draw, each one of the dataset's (default all).
        path: Save the figure there (``.png``, ``.pdf`` or ``.svg``), if given.
        dpi: Resolution of a saved raster image [dots per inch].

    Returns:
        The figure (rows of variables × columns of payloads, with colour bars).

    Raises:
        ArgumentTypeError: If dataset is not an xarray.Dataset, or variables not a sequence of names.
        UnknownNameError: If a variable is not the dataset's.
        UsageError: For a dataset without the maps' coordinates, a payload not in it, or a bad suffix.
    """
    _check_dataset(dataset)
    rows = _panels(dataset, variables)
    masses = (
        list(dataset["payload"].values)
        if payload is None
        else list(np.atleast_1d(real_array("payload", payload, "[kg]")))
    )
    for m in masses:
        if m not in dataset["payload"].values:
            raise UsageError(
                "payload", float(m), f"one of the dataset's payloads {dataset['payload'].values.tolist()} [kg]"
            )
    alpha, beta = np.degrees(dataset["alpha"].values), np.degrees(dataset["beta"].values)
    fig = _new_figure(4.2 * len(masses) + 1.2, 3.2 * len(rows) + 0.6)
    axes = np.asarray(fig.subplots(len(rows), len(masses), squeeze=False))
    marks: dict[str, Any] = {}
    for r, (name, axis) in enumerate(rows):
        var = dataset[name] if axis is None else dataset[name].sel(axis=axis)
        units = var.attrs.get("units", "")
        label = f"{name}{'' if axis is None else f' ({axis})'} [{units or '-'}]"
        data = [var.sel(payload=m).transpose("alpha", "beta").values for m in masses]
        value_range = _finite_range(data)
        mesh = None
        for c, (m, values) in enumerate(zip(masses, data, strict=True)):
            ax = axes[r, c]
            status = dataset["status"].sel(payload=m).transpose("alpha", "beta").values.astype(str)
            mesh = _map_panel(ax, (alpha, beta), values, value_range, f"map_{name}_{axis or ''}_{m:g}", status, marks)
            ax.set_title(f"{label}, payload {m:g} kg", fontsize=9)
        if mesh is not None:
            fig.colorbar(mesh, ax=list(axes[r]), label=label, shrink=0.9)
    if marks:
        fig.legend(list(marks.values()), list(marks), loc="outside lower center", ncols=len(marks), fontsize=9)
    gamma = dataset.attrs.get("gamma", 0.0)
    fig.suptitle(f"Linear model over the workspace (γ = {math.degrees(float(gamma)):g} deg)")
    return _finish(fig, path, dpi)

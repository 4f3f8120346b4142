"""Figures of a simulation run and of the wrist's design curves (needs matplotlib).

Every function builds a :class:`matplotlib.figure.Figure` directly, without
``pyplot``: no global figure state, no GUI backend, nothing to close. Give a
``path`` to also save it (the format follows the suffix: ``.png``, ``.pdf`` or
``.svg``). Each axis keeps one colour throughout: pitch α blue, side swing β orange,
roll γ green; chamber A is drawn solid and chamber B dashed.

Every data line carries a ``gid`` (e.g. ``"q_pitch"``, ``"p_swing_b"``,
``"moment_arm_pitch"``) so that scripts and tests can find it with
``[line for ax in fig.axes for line in ax.get_lines() if line.get_gid() == name]``.

Example:
    >>> from wristdyn.plotting import save_report_plots
    >>> save_report_plots(result, wrist, "out/")  # doctest: +SKIP
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Literal, cast

import numpy as np

try:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure
    from mpl_toolkits.mplot3d.axes3d import Axes3D
except ImportError as exc:  # pragma: no cover - depends on the environment
    raise ImportError(
        "wristdyn.plotting needs matplotlib: install it with `pip install 'wristdyn[plot]'` "
        "(or `pip install matplotlib`)"
    ) from exc

from .analysis import VALVE_BANDWIDTH_RULE, natural_frequencies
from .errors import InputShapeError, ParameterError, WristdynError
from .hydraulics.system import HydraulicParameters, default_hydraulics
from .hydraulics.valve import ServoValve
from .model import Wrist
from .simulation import SimResult

AXIS_NAMES = ("pitch", "swing", "roll")
"""Axis names in the order of q = (α, β, γ) and s = (x1, x2, θm)."""
AXIS_SYMBOLS = ("α", "β", "γ")
"""Joint-angle symbols per axis."""
AXIS_COLOURS = {"pitch": "tab:blue", "swing": "tab:orange", "roll": "tab:green"}
"""One colour per axis, used by every figure."""
SUPPLY_COLOUR = "black"
"""Colour of the supply pressure and pump flow."""
REFERENCE_COLOUR = "0.35"
"""Colour of reference lines (set points, settings, limits)."""
SAVE_FORMATS = ("png", "pdf", "svg")
"""File formats :func:`save_report_plots` and the ``path`` arguments accept."""
REPORT_FILES = ("tracking", "actuators", "pressures", "flows", "power", "workspace", "linkage")
"""File stems written by :func:`save_report_plots`, in order."""
DEFAULT_DPI = 100
"""Resolution of saved raster images [dots per inch]; figures are sized to be readable at it."""

M3S_TO_LPM = 6e4
"""[m^3/s] → [L/min]."""

_PRESSURE_NODES = (("pitch", "pitch"), ("swing", "swing"), ("roll", "motor"))
"""(axis, node prefix in SimResult.pressures / flows)."""

# Energy terms of the balance: key in SimResult.energy, label, colour, kind.
#   "loss": cumulative from 0 (the record's value); "state": change since t0; "external": −W_ext.
_ENERGY_TERMS: tuple[tuple[str, str, str, str], ...] = (
    ("throttling_loss", "valve throttling", "#d62728", "loss"),
    ("return_line_loss", "return line", "#ff9896", "loss"),
    ("relief_loss", "relief valve", "#8c564b", "loss"),
    ("leakage_loss", "leakage", "#e377c2", "loss"),
    ("friction_loss", "friction", "#bcbd22", "loss"),
    ("end_stop_loss", "end-stop damping", "#c49c94", "loss"),
    ("compression_energy", "oil compression", "#9467bd", "loss"),
    ("kinetic", "Δ kinetic", "#1f77b4", "state"),
    ("potential", "Δ potential", "#aec7e8", "state"),
    ("end_stop_springs", "Δ end-stop springs", "#17becf", "state"),
    ("accumulator", "Δ accumulator", "#9edae5", "state"),
    ("external_work", "− external work", "#2ca02c", "external"),
)


# --- helpers -----------------------------------------------------------------------
def _new_figure(width: float, height: float) -> Figure:
    """A figure of width × height [in] with constrained layout."""
    return Figure(figsize=(width, height), layout="constrained")


def _check_path(path: str | Path) -> Path:
    out = Path(path)
    if out.suffix.lower().lstrip(".") not in SAVE_FORMATS:
        raise ParameterError(
            "path", str(path), f"a file name ending in one of {', '.join('.' + f for f in SAVE_FORMATS)}"
        )
    return out


def _finish(fig: Figure, path: str | Path | None, dpi: float) -> Figure:
    """Save fig to path (if given, creating its folder) and return it."""
    if path is not None:
        out = _check_path(path)
        out.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(out, dpi=dpi)
    return fig


def _legend(ax: Axes, **kwargs: Any) -> None:
    """Add a legend if the axes has more than one labelled artist."""
    handles, labels = ax.get_legend_handles_labels()
    if len(handles) > 1:
        ax.legend(handles, labels, **kwargs)


def _check_series(result: SimResult, names: Sequence[str]) -> int:
    """Check that the named SimResult fields have N rows (N = len(t) ≥ 1) and 3 columns where 2-D.

    Returns:
        N.

    Raises:
        InputShapeError: On a field of the wrong shape.
    """
    t = np.asarray(result.t)
    if t.ndim != 1 or t.size < 1:
        raise InputShapeError("result.t", t.shape, "(N,) with N >= 1")
    n = t.size
    for name in names:
        value = getattr(result, name)
        if isinstance(value, dict):
            for key, arr in value.items():
                if np.shape(arr) != (n,):
                    raise InputShapeError(f"result.{name}[{key!r}]", np.shape(arr), f"({n},)")
        elif np.shape(value) != (n, 3):
            raise InputShapeError(f"result.{name}", np.shape(value), f"({n}, 3)")
    return n


def _require_keys(mapping: dict[str, np.ndarray], keys: Sequence[str], name: str) -> None:
    missing = [k for k in keys if k not in mapping]
    if missing:
        raise ParameterError(name, sorted(mapping), f"a dict with the keys {', '.join(keys)} (missing {missing})")


def _reference_pressures(result: SimResult, hydraulics: HydraulicParameters | None) -> dict[str, float]:
    """Tank, supply-setting and relief pressures [Pa] from hydraulics, else from result.info, else none."""
    if hydraulics is not None:
        sup = hydraulics.supply
        return {"tank": sup.tank_pressure, "supply": sup.compensator_pressure, "relief": sup.relief_pressure}
    out = {}
    for name, keys in (
        ("tank", ("tank_pressure",)),
        ("supply", ("compensator_pressure", "supply_pressure")),
        ("relief", ("relief_pressure",)),
    ):
        for key in keys:
            value = result.info.get(key)
            if isinstance(value, int | float) and math.isfinite(value):
                out[name] = float(value)
                break
    return out


# --- simulation figures ------------------------------------------------------------
def plot_tracking(
    result: SimResult,
    *,
    error_unit: Literal["mrad", "deg"] = "mrad",
    path: str | Path | None = None,
    dpi: float = DEFAULT_DPI,
) -> Figure:
    """Joint angles against their reference and the tracking error, one row per axis.

    Left column: measured angle q and reference q_ref [deg]; right column: the
    tracking error q_ref − q [mrad or deg], each on its own scale.

    Args:
        result: A simulation record.
        error_unit: Unit of the tracking error, ``"mrad"`` or ``"deg"``.
        path: Save the figure there (``.png``, ``.pdf`` or ``.svg``), if given.
        dpi: Resolution of a saved raster image [dots per inch].

    Returns:
        The figure (3 × 2 axes).

    Raises:
        ParameterError: On an unknown error_unit or file suffix.
        InputShapeError: If the record's arrays disagree in shape.
    """
    if error_unit not in ("mrad", "deg"):
        raise ParameterError("error_unit", error_unit, "'mrad' or 'deg'")
    _check_series(result, ("q", "q_ref"))
    t = result.t
    error = result.tracking_error
    error_plot = 1e3 * error if error_unit == "mrad" else np.degrees(error)
    fig = _new_figure(12.0, 8.0)
    axes = fig.subplots(3, 2, sharex=True, squeeze=False)
    for i, (name, sym) in enumerate(zip(AXIS_NAMES, AXIS_SYMBOLS, strict=True)):
        colour = AXIS_COLOURS[name]
        ax = axes[i, 0]
        ax.plot(
            t,
            np.degrees(result.q_ref[:, i]),
            color=REFERENCE_COLOUR,
            ls="--",
            lw=1.5,
            label=f"{sym} reference",
            gid=f"q_ref_{name}",
        )
        ax.plot(t, np.degrees(result.q[:, i]), color=colour, lw=1.8, label=f"{sym} simulated", gid=f"q_{name}")
        ax.set_ylabel(f"{sym} [deg]")
        ax.set_title(
            f"{name} {sym}: angle (final {math.degrees(result.q[-1, i]):.3f} deg, "
            f"reference {math.degrees(result.q_ref[-1, i]):.3f} deg)"
        )
        _legend(ax, loc="best")
        ax.grid(True, alpha=0.3)
        ax = axes[i, 1]
        ax.axhline(0.0, color=REFERENCE_COLOUR, lw=0.8)
        ax.plot(t, error_plot[:, i], color=colour, lw=1.5, label=f"{sym} error", gid=f"error_{name}")
        ax.set_ylabel(f"{sym}_ref − {sym} [{error_unit}]")
        peak = float(np.max(np.abs(error_plot[:, i])))
        ax.set_title(
            f"{name} {sym}: tracking error (peak |e| {peak:.3g} {error_unit}, "
            f"final {error_plot[-1, i]:+.3g} {error_unit})"
        )
        ax.grid(True, alpha=0.3)
    for ax in axes.ravel():
        ax.set_xlabel("time [s]")
    fig.suptitle(f"Joint tracking ({result.duration:.3g} s simulated, payload {result.info.get('payload', 0.0):g} kg)")
    return _finish(fig, path, dpi)


def plot_actuators(
    result: SimResult,
    wrist: Wrist | None = None,
    *,
    path: str | Path | None = None,
    dpi: float = DEFAULT_DPI,
) -> Figure:
    """Actuator coordinates, valve commands and spool positions, and actuator forces, one column per axis.

    Rows: rod strokes x1, x2 [mm] and motor angle θm [deg]; valve command and
    spool position [-]; rod forces [kN] and motor torque [N.m].

    Args:
        result: A simulation record.
        wrist: If given, the stroke ends 0 and S are drawn as reference lines.
        path: Save the figure there (``.png``, ``.pdf`` or ``.svg``), if given.
        dpi: Resolution of a saved raster image [dots per inch].

    Returns:
        The figure (3 × 3 axes).

    Raises:
        InputShapeError: If the record's arrays disagree in shape.
        ParameterError: On an unknown file suffix.
    """
    _check_series(result, ("s", "spool", "command", "actuator_force"))
    t = result.t
    fig = _new_figure(14.0, 8.5)
    axes = fig.subplots(3, 3, sharex=True, squeeze=False)
    strokes = (None, None) if wrist is None else (wrist.linkage.pitch.stroke_max, wrist.linkage.swing.stroke_max)
    coordinate = (("x1", "mm"), ("x2", "mm"), ("θm", "deg"))
    for i, name in enumerate(AXIS_NAMES):
        colour = AXIS_COLOURS[name]
        symbol, unit = coordinate[i]
        ax = axes[0, i]
        value = 1e3 * result.s[:, i] if i < 2 else np.degrees(result.s[:, i])
        ax.plot(t, value, color=colour, lw=1.8, label=f"{symbol}", gid=f"stroke_{name}")
        if i < 2 and strokes[i] is not None:
            s_max = float(cast(float, strokes[i]))
            ax.axhline(0.0, color=REFERENCE_COLOUR, ls=":", lw=1.2, label="end stops (0, S)")
            ax.axhline(1e3 * s_max, color=REFERENCE_COLOUR, ls=":", lw=1.2)
        ax.set_ylabel(f"{symbol} [{unit}]")
        kind = "rod stroke" if i < 2 else "motor angle"
        ax.set_title(f"{name}: {kind} {symbol} ({value.min():.3g}..{value.max():.3g} {unit})")
        _legend(ax, loc="best", fontsize=8)
        ax = axes[1, i]
        ax.axhline(0.0, color=REFERENCE_COLOUR, lw=0.8)
        ax.plot(
            t, result.command[:, i], color=colour, ls="--", lw=1.2, alpha=0.8, label="command", gid=f"command_{name}"
        )
        ax.plot(t, result.spool[:, i], color=colour, lw=1.8, label="spool", gid=f"spool_{name}")
        ax.set_ylabel("valve opening [-]")
        ax.set_title(f"{name}: valve (peak |spool| {np.max(np.abs(result.spool[:, i])):.3g})")
        _legend(ax, loc="best", fontsize=8)
        ax = axes[2, i]
        ax.axhline(0.0, color=REFERENCE_COLOUR, lw=0.8)
        if i < 2:
            force, label, unit, title = 1e-3 * result.actuator_force[:, i], "F", "kN", "rod force"
        else:
            force, label, unit, title = result.actuator_force[:, i], "τm", "N.m", "motor torque"
        ax.plot(t, force, color=colour, lw=1.8, label=label, gid=f"force_{name}")
        ax.set_ylabel(f"{label} [{unit}]")
        ax.set_title(f"{name}: {title} (peak |{label}| {np.max(np.abs(force)):.3g} {unit})")
    for ax in axes.ravel():
        ax.set_xlabel("time [s]")
        ax.grid(True, alpha=0.3)
    fig.suptitle("Actuators: coordinates, valves and forces")
    return _finish(fig, path, dpi)


def plot_pressures(
    result: SimResult,
    hydraulics: HydraulicParameters | None = None,
    *,
    path: str | Path | None = None,
    dpi: float = DEFAULT_DPI,
) -> Figure:
    """Supply and chamber pressures [MPa abs] with the tank and supply settings as reference lines.

    The reference pressures come from hydraulics if given, else from the keys
    ``tank_pressure``, ``compensator_pressure`` (or ``supply_pressure``) and
    ``relief_pressure`` of ``result.info`` if present; otherwise none are drawn.

    Args:
        result: A simulation record.
        hydraulics: The circuit the run used (for the reference lines).
        path: Save the figure there (``.png``, ``.pdf`` or ``.svg``), if given.
        dpi: Resolution of a saved raster image [dots per inch].

    Returns:
        The figure (2 × 2 axes: supply, pitch, swing, roll).

    Raises:
        ParameterError: If a pressure channel is missing, or on an unknown file suffix.
        InputShapeError: If the record's arrays disagree in shape.
    """
    nodes = ("supply", *(f"{node}_{port}" for _, node in _PRESSURE_NODES for port in ("a", "b")))
    _require_keys(result.pressures, nodes, "result.pressures")
    _check_series(result, ("pressures",))
    t = result.t
    refs = _reference_pressures(result, hydraulics)
    fig = _new_figure(12.0, 7.5)
    axes = fig.subplots(2, 2, sharex=True, squeeze=False).ravel()

    def reference_lines(ax: Axes, panel: str) -> None:
        # gid ref_<kind>_<panel>, kind in supply, relief (supply panel only), tank.
        if "supply" in refs:
            ax.axhline(
                refs["supply"] / 1e6,
                color=REFERENCE_COLOUR,
                ls="--",
                lw=1.2,
                label=f"supply setting {refs['supply'] / 1e6:.2f} MPa",
                gid=f"ref_supply_{panel}",
            )
        if panel == "supply" and "relief" in refs:
            ax.axhline(
                refs["relief"] / 1e6,
                color="tab:red",
                ls="-.",
                lw=1.2,
                label=f"relief cracking {refs['relief'] / 1e6:.2f} MPa",
                gid=f"ref_relief_{panel}",
            )
        if "tank" in refs:
            ax.axhline(
                refs["tank"] / 1e6,
                color=REFERENCE_COLOUR,
                ls=":",
                lw=1.5,
                label=f"tank {refs['tank'] / 1e6:.2f} MPa",
                gid=f"ref_tank_{panel}",
            )

    ax = axes[0]
    p_s = result.pressures["supply"] / 1e6
    ax.plot(t, p_s, color=SUPPLY_COLOUR, lw=1.8, label="supply p_S", gid="p_supply")
    reference_lines(ax, "supply")
    ax.set_title(f"supply (range {p_s.min():.2f}..{p_s.max():.2f} MPa)")
    for ax, (axis, node) in zip(axes[1:], _PRESSURE_NODES, strict=True):
        colour = AXIS_COLOURS[axis]
        p_a = result.pressures[f"{node}_a"] / 1e6
        p_b = result.pressures[f"{node}_b"] / 1e6
        ax.plot(t, p_a, color=colour, lw=1.8, label=f"{node} A", gid=f"p_{node}_a")
        ax.plot(t, p_b, color=colour, lw=1.8, ls="--", label=f"{node} B", gid=f"p_{node}_b")
        reference_lines(ax, axis)
        kind = "motor ports" if node == "motor" else "cylinder chambers"
        ax.set_title(f"{axis}: {kind} (A {p_a.min():.2f}..{p_a.max():.2f}, B {p_b.min():.2f}..{p_b.max():.2f} MPa)")
    for ax in axes:
        ax.set_xlabel("time [s]")
        ax.set_ylabel("pressure [MPa abs]")
        ax.grid(True, alpha=0.3)
        # Headroom above the highest line (often the supply setting) for the legend.
        ax.set_ylim(0.0, 1.3 * ax.get_ylim()[1])
        _legend(ax, loc="upper center", fontsize=8, ncol=2)
    fig.suptitle("Pressures (absolute)" + ("" if refs else " — no circuit given: reference lines omitted"))
    return _finish(fig, path, dpi)


def plot_flows(result: SimResult, *, path: str | Path | None = None, dpi: float = DEFAULT_DPI) -> Figure:
    """Pump and relief flows and the net flow into every actuator port [L/min].

    Args:
        result: A simulation record.
        path: Save the figure there (``.png``, ``.pdf`` or ``.svg``), if given.
        dpi: Resolution of a saved raster image [dots per inch].

    Returns:
        The figure (2 × 2 axes: supply, pitch, swing, roll).

    Raises:
        ParameterError: If a flow channel is missing, or on an unknown file suffix.
        InputShapeError: If the record's arrays disagree in shape.
    """
    keys = ("pump", "relief", *(f"{node}_{port}" for _, node in _PRESSURE_NODES for port in ("a", "b")))
    _require_keys(result.flows, keys, "result.flows")
    _check_series(result, ("flows",))
    t = result.t
    fig = _new_figure(12.0, 7.5)
    axes = fig.subplots(2, 2, sharex=True, squeeze=False).ravel()
    ax = axes[0]
    pump = result.flows["pump"] * M3S_TO_LPM
    relief = result.flows["relief"] * M3S_TO_LPM
    ax.plot(t, pump, color=SUPPLY_COLOUR, lw=1.8, label="pump", gid="flow_pump")
    ax.plot(t, relief, color="tab:red", lw=1.5, ls="-.", label="relief (to tank)", gid="flow_relief")
    ax.set_title(f"supply (peak pump {pump.max():.3g} L/min, peak relief {relief.max():.3g} L/min)")
    for ax, (axis, node) in zip(axes[1:], _PRESSURE_NODES, strict=True):
        colour = AXIS_COLOURS[axis]
        ax.axhline(0.0, color=REFERENCE_COLOUR, lw=0.8)
        q_a = result.flows[f"{node}_a"] * M3S_TO_LPM
        q_b = result.flows[f"{node}_b"] * M3S_TO_LPM
        ax.plot(t, q_a, color=colour, lw=1.8, label="into port A", gid=f"flow_{node}_a")
        ax.plot(t, q_b, color=colour, lw=1.8, ls="--", label="into port B", gid=f"flow_{node}_b")
        ax.set_title(f"{axis}: {node} ports (peak |Q| A {np.abs(q_a).max():.3g}, B {np.abs(q_b).max():.3g} L/min)")
    for ax in axes:
        ax.set_xlabel("time [s]")
        ax.set_ylabel("flow [L/min]")
        ax.grid(True, alpha=0.3)
        _legend(ax, loc="best", fontsize=8)
    fig.suptitle("Flows")
    return _finish(fig, path, dpi)


def energy_terms(result: SimResult) -> dict[str, np.ndarray]:
    """The energy balance's terms over time [J], as :func:`plot_power` stacks them.

    Losses and the pump energy as recorded (cumulative from the start), state
    energies as their change since the first sample, and external work negated,
    so that at the last sample each value equals the matching entry of
    :meth:`SimResult.energy_balance` and the terms sum to its ``accounted``.

    Args:
        result: A simulation record.

    Returns:
        Energy key (as in ``result.energy``) → (N,) [J]; ``"pump_energy"`` first.

    Raises:
        ParameterError: If an energy channel is missing.
    """
    _require_keys(result.energy, ("pump_energy", *(k for k, *_ in _ENERGY_TERMS)), "result.energy")
    e = result.energy
    out = {"pump_energy": np.asarray(e["pump_energy"], dtype=float)}
    for key, _, _, kind in _ENERGY_TERMS:
        value = np.asarray(e[key], dtype=float)
        if kind == "state":
            value = value - value[0]
        elif kind == "external":
            value = 0.0 - value  # not -value: no "-0" for zero work
        out[key] = value
    return out


def plot_power(result: SimResult, *, path: str | Path | None = None, dpi: float = DEFAULT_DPI) -> Figure:
    """The energy balance: stacked cumulative terms over time and the final breakdown.

    Left: the losses, the changes of stored and mechanical energy and minus the
    external work, stacked over time [J], against the pump energy. Right: each
    term's total over the run [J] with its share of the pump energy. The title
    gives the balance residual (pump − sum of terms).

    Args:
        result: A simulation record.
        path: Save the figure there (``.png``, ``.pdf`` or ``.svg``), if given.
        dpi: Resolution of a saved raster image [dots per inch].

    Returns:
        The figure (two axes).

    Raises:
        ParameterError: If an energy channel is missing, or on an unknown file suffix.
        InputShapeError: If the record's arrays disagree in shape.
    """
    terms = energy_terms(result)
    _check_series(result, ("energy",))
    t = result.t
    balance = result.energy_balance()
    fig = _new_figure(14.0, 6.0)
    ax_stack, ax_bar = fig.subplots(1, 2, width_ratios=(1.5, 1.0))
    lower = np.zeros_like(t, dtype=float)
    for key, label, colour, _ in _ENERGY_TERMS:
        upper = lower + terms[key]
        ax_stack.fill_between(t, lower, upper, color=colour, alpha=0.85, lw=0.0, label=label, gid=f"band_{key}")
        lower = upper
    ax_stack.plot(t, lower, color="0.15", lw=1.2, label="sum of terms", gid="energy_accounted")
    ax_stack.plot(t, terms["pump_energy"], color=SUPPLY_COLOUR, ls="--", lw=2.0, label="pump energy", gid="energy_pump")
    ax_stack.set_xlabel("time [s]")
    ax_stack.set_ylabel("cumulative energy [J]")
    ax_stack.set_title("cumulative energy: pump against losses + Δ stored + Δ mechanical − external work")
    ax_stack.grid(True, alpha=0.3)
    ax_stack.legend(loc="upper left", fontsize=8, ncol=2)

    pump = float(terms["pump_energy"][-1])
    names = ["pump energy", *(label for _, label, _, _ in _ENERGY_TERMS), "residual"]
    values = [pump, *(float(terms[key][-1]) for key, *_ in _ENERGY_TERMS), float(balance["residual"])]
    colours = [SUPPLY_COLOUR, *(c for _, _, c, _ in _ENERGY_TERMS), "0.6"]

    def share(v: float) -> str:
        return f"{100.0 * v / pump:.3g} %" if pump != 0.0 else "n/a"

    y = np.arange(len(values))
    ax_bar.barh(y, values, color=colours, gid="energy_bars")
    ax_bar.set_yticks(y, [f"{n} ({share(v)})" for n, v in zip(names, values, strict=True)], fontsize=9)
    ax_bar.invert_yaxis()
    ax_bar.axvline(0.0, color=REFERENCE_COLOUR, lw=0.8)
    # Symmetric log scale: the small terms stay visible next to the throttling loss.
    span = max(abs(v) for v in values) or 1.0
    linthresh = 10.0 ** math.floor(math.log10(1e-3 * span))  # a power of ten: clean ticks
    ax_bar.set_xscale("symlog", linthresh=linthresh)
    for k, v in enumerate(values):
        ax_bar.annotate(
            f"{v:.3g} J",
            (max(v, 0.0), float(y[k])),
            xytext=(3, 0),
            textcoords="offset points",
            va="center",
            ha="left",
            fontsize=8,
        )
    most_negative = min(0.0, min(values))
    ax_bar.set_xlim(3.0 * most_negative if most_negative < -linthresh else -linthresh, 8.0 * span)
    ax_bar.set_xlabel(f"energy over the run, t = {t[0]:.3g}..{t[-1]:.3g} s [J]")
    ax_bar.set_ylabel("term (share of pump energy [%])")
    ax_bar.set_title(f"final breakdown (log scale, linear within ±{linthresh:.2g} J)")
    ax_bar.grid(True, axis="x", alpha=0.3)
    rel = balance["relative_residual"]
    fig.suptitle(
        f"Energy balance: pump {pump:.4g} J, residual {balance['residual']:.3g} J ({rel:.2e} of the pump energy)"
    )
    return _finish(fig, path, dpi)


# --- design figures ----------------------------------------------------------------
def workspace_grid(wrist: Wrist, n: int = 25) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Tool point P over an n × n grid of (α, β) spanning the joint limits (γ = 0).

    Args:
        wrist: The wrist.
        n: Grid points per joint, ≥ 2.

    Returns:
        (α grid (n, n) [rad], β grid (n, n) [rad], P (n, n, 3) [m]); rows vary α,
        columns β.

    Raises:
        ParameterError: If n < 2.
    """
    if not isinstance(n, int | np.integer) or n < 2:
        raise ParameterError("n", n, "an integer >= 2")
    alphas = np.linspace(wrist.lower_limits[0], wrist.upper_limits[0], int(n))
    betas = np.linspace(wrist.lower_limits[1], wrist.upper_limits[1], int(n))
    a_grid, b_grid = np.meshgrid(alphas, betas, indexing="ij")
    points = np.empty((int(n), int(n), 3))
    for i in range(int(n)):
        for j in range(int(n)):
            points[i, j] = wrist.tool_position(np.array([a_grid[i, j], b_grid[i, j], 0.0]))
    return a_grid, b_grid, points


def _boundary(points: np.ndarray) -> np.ndarray:
    """The closed boundary of a grid (n, n, 3): α_min edge, β_max, α_max, β_min, back to the start."""
    return np.concatenate([points[0, :], points[1:, -1], points[-1, -2::-1], points[-2::-1, 0]])


def plot_workspace(
    wrist: Wrist,
    n: int = 25,
    *,
    path: str | Path | None = None,
    dpi: float = DEFAULT_DPI,
) -> Figure:
    """The tool point P over the pitch and side-swing limits: a 3-D surface and three projections [mm].

    P does not depend on the roll angle; it is computed with
    :meth:`Wrist.tool_position` (eq. 2 for the model's l0) on an n × n grid of the
    joint limits. The boundary (the limits) is drawn in red; the 2-D views show
    the α- and β-iso lines of the grid.

    Args:
        wrist: The wrist.
        n: Grid points per joint, ≥ 2.
        path: Save the figure there (``.png``, ``.pdf`` or ``.svg``), if given.
        dpi: Resolution of a saved raster image [dots per inch].

    Returns:
        The figure (one 3-D and three 2-D axes).

    Raises:
        ParameterError: If n < 2, or on an unknown file suffix.
    """
    _, _, points = workspace_grid(wrist, n)
    p = 1e3 * points
    edge = _boundary(p)
    neutral = 1e3 * wrist.tool_position(np.zeros(3))
    g = wrist.geometry
    limits = (
        f"α ∈ [{math.degrees(g.alpha_min):.0f}, {math.degrees(g.alpha_max):.0f}] deg, "
        f"β ∈ [{math.degrees(g.beta_min):.0f}, {math.degrees(g.beta_max):.0f}] deg"
    )
    fig = _new_figure(12.0, 10.0)
    ax3 = cast(Axes3D, fig.add_subplot(2, 2, 1, projection="3d"))
    ax3.plot_surface(
        p[..., 0],
        p[..., 1],
        p[..., 2],
        color="tab:blue",
        alpha=0.45,
        edgecolor="tab:blue",
        linewidth=0.2,
        rstride=1,
        cstride=1,
        label="reachable P",
    )
    ax3.plot(edge[:, 0], edge[:, 1], edge[:, 2], color="tab:red", lw=2.0, label="joint limits", gid="boundary_3d")
    ax3.plot([0.0], [0.0], [0.0], "k^", ms=7, label="origin of Σ0")
    ax3.plot([neutral[0]], [neutral[1]], [neutral[2]], "ko", ms=6, label="P at q = 0")
    ax3.set_xlabel("x [mm]")
    ax3.set_ylabel("y [mm]")
    ax3.set_zlabel("z [mm]")
    ax3.set_title("tool point P in Σ0")
    ax3.set_box_aspect(
        (float(np.ptp(p[..., 0])), float(np.ptp(p[..., 1])), float(np.ptp(np.r_[p[..., 2].ravel(), 0.0])))
    )
    ax3.legend(loc="upper left", fontsize=8)
    views = ((0, 1, "top view (x–y)"), (0, 2, "front view (x–z)"), (1, 2, "side view (y–z)"))
    coords = "xyz"
    for k, (a, b, title) in enumerate(views):
        ax = fig.add_subplot(2, 2, k + 2)
        for i in range(p.shape[0]):
            ax.plot(
                p[i, :, a],
                p[i, :, b],
                color="tab:blue",
                lw=0.5,
                alpha=0.6,
                label="α = const" if i == 0 else "_nolegend_",
            )
        for j in range(p.shape[1]):
            ax.plot(
                p[:, j, a],
                p[:, j, b],
                color="tab:orange",
                lw=0.5,
                alpha=0.6,
                label="β = const" if j == 0 else "_nolegend_",
            )
        ax.plot(
            edge[:, a],
            edge[:, b],
            color="tab:red",
            lw=2.0,
            label="joint limits",
            gid=f"boundary_{coords[a]}{coords[b]}",
        )
        ax.plot(neutral[a], neutral[b], "ko", ms=6, label="P at q = 0")
        ax.set_xlabel(f"{coords[a]} [mm]")
        ax.set_ylabel(f"{coords[b]} [mm]")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(title)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    fig.suptitle(f"Workspace of the tool point (l0 = {1e3 * g.l0:.0f} mm; {limits}; γ does not move P)")
    return _finish(fig, path, dpi)


def linkage_curves(
    wrist: Wrist,
    hydraulics: HydraulicParameters | None = None,
    payload: float = 0.0,
    n: int = 41,
    roll: float = 0.0,
) -> dict[str, dict[str, np.ndarray]]:
    """Angle, moment arm and hydraulic natural frequency along each cylinder's stroke.

    One stroke is swept over [0, S] while the other is held at mid-stroke and
    the roll angle at ``roll``. The natural frequency is that of the swept axis
    (:func:`~wristdyn.analysis.natural_frequencies`), NaN where the pose is
    statically unstable.

    Args:
        wrist: The wrist.
        hydraulics: Circuit parameters (default :func:`default_hydraulics`).
        payload: Mass at the tool point [kg].
        n: Points per sweep, ≥ 2.
        roll: Roll angle γ during the sweeps [rad].

    Returns:
        ``{"pitch": {...}, "swing": {...}}``, each with ``stroke`` [m], ``angle``
        [rad], ``moment_arm`` [m] and ``frequency`` [Hz], arrays of shape (n,).

    Raises:
        ParameterError: If n < 2.
    """
    if not isinstance(n, int | np.integer) or n < 2:
        raise ParameterError("n", n, "an integer >= 2")
    hyd = hydraulics if hydraulics is not None else default_hydraulics()
    links = (wrist.linkage.pitch, wrist.linkage.swing)
    mid = np.array([0.5 * links[0].stroke_max, 0.5 * links[1].stroke_max, roll])
    out: dict[str, dict[str, np.ndarray]] = {}
    for i, link in enumerate(links):
        strokes = np.linspace(0.0, link.stroke_max, int(n))
        freq = np.full(strokes.shape, math.nan)
        for k, x in enumerate(strokes):
            s = mid.copy()
            s[i] = x
            with contextlib.suppress(WristdynError):  # statically unstable pose: no frequency
                freq[k] = natural_frequencies(wrist, wrist.joint_from_actuator(s), hyd, payload=payload)[i]
        out[AXIS_NAMES[i]] = {
            "stroke": strokes,
            "angle": np.asarray(link.angle(strokes)),
            "moment_arm": np.asarray(link.moment_arm(strokes)),
            "frequency": freq,
        }
    return out


def plot_linkage_curves(
    wrist: Wrist,
    hydraulics: HydraulicParameters | None = None,
    payload: float = 0.0,
    *,
    n: int = 41,
    roll: float = 0.0,
    path: str | Path | None = None,
    dpi: float = DEFAULT_DPI,
) -> Figure:
    """Joint angle [deg], moment arm [mm] and hydraulic natural frequency [Hz] against stroke [mm].

    Both linkages on each axes (see :func:`linkage_curves` for the sweeps). The
    frequency plot shows each servo valve's bandwidth and the design limit
    bandwidth / 3 (:data:`~wristdyn.analysis.VALVE_BANDWIDTH_RULE`) as reference lines.

    Args:
        wrist: The wrist.
        hydraulics: Circuit parameters (default :func:`default_hydraulics`).
        payload: Mass at the tool point [kg].
        n: Points per sweep, ≥ 2.
        roll: Roll angle γ during the sweeps [rad].
        path: Save the figure there (``.png``, ``.pdf`` or ``.svg``), if given.
        dpi: Resolution of a saved raster image [dots per inch].

    Returns:
        The figure (three axes: angle, moment arm, natural frequency).

    Raises:
        ParameterError: If n < 2, or on an unknown file suffix.
    """
    hyd = hydraulics if hydraulics is not None else default_hydraulics()
    curves = linkage_curves(wrist, hyd, payload, n, roll)
    fig = _new_figure(15.0, 5.0)
    ax_angle, ax_arm, ax_freq = fig.subplots(1, 3)
    for i, (name, c) in enumerate(curves.items()):
        colour = AXIS_COLOURS[name]
        sym, x_sym = AXIS_SYMBOLS[i], f"x{i + 1}"
        x_mm = 1e3 * c["stroke"]
        ax_angle.plot(
            x_mm, np.degrees(c["angle"]), color=colour, lw=1.8, label=f"{name}: {sym}({x_sym})", gid=f"angle_{name}"
        )
        ax_arm.plot(
            x_mm, 1e3 * c["moment_arm"], color=colour, lw=1.8, label=f"{name}: r({x_sym})", gid=f"moment_arm_{name}"
        )
        ax_freq.plot(x_mm, c["frequency"], color=colour, lw=1.8, label=f"{name}: f_n({x_sym})", gid=f"frequency_{name}")
    shown: set[float] = set()
    for i, valve in enumerate(hyd.valves[:2]):
        if isinstance(valve, ServoValve) and valve.bandwidth not in shown:
            shown.add(valve.bandwidth)
            owners = [
                AXIS_NAMES[j]
                for j, v in enumerate(hyd.valves[:2])
                if isinstance(v, ServoValve) and v.bandwidth == valve.bandwidth
            ]
            ax_freq.axhline(
                valve.bandwidth,
                color=REFERENCE_COLOUR,
                ls="--",
                lw=1.3,
                label=f"valve bandwidth {valve.bandwidth:g} Hz ({', '.join(owners)})",
                gid=f"valve_bandwidth_{AXIS_NAMES[i]}",
            )
            ax_freq.axhline(
                valve.bandwidth / VALVE_BANDWIDTH_RULE,
                color=REFERENCE_COLOUR,
                ls=":",
                lw=1.3,
                label=f"design limit bandwidth / {VALVE_BANDWIDTH_RULE:g}",
                gid=f"bandwidth_rule_{AXIS_NAMES[i]}",
            )
    ax_angle.set_ylabel("joint angle [deg]")
    ax_angle.set_title("joint angle over the stroke")
    ax_arm.set_ylabel("moment arm r = dL/dθ [mm]")
    ax_arm.set_title("moment arm (joint torque = F·r)")
    ax_freq.set_ylabel("hydraulic natural frequency [Hz]")
    ax_freq.set_title(f"hydraulic natural frequency (payload {payload:g} kg)")
    ax_freq.set_ylim(bottom=0.0)
    for ax in (ax_angle, ax_arm, ax_freq):
        ax.set_xlabel("stroke x1, x2 [mm]")
        ax.grid(True, alpha=0.3)
        _legend(ax, loc="best", fontsize=8)
    fig.suptitle(
        f"Cylinder linkages: pitch (x1 → α) and side swing (x2 → β); frequencies with the other stroke "
        f"at mid-stroke and γ = {math.degrees(roll):g} deg"
    )
    return _finish(fig, path, dpi)


# --- all at once -------------------------------------------------------------------
def save_report_plots(
    result: SimResult,
    wrist: Wrist,
    out_dir: str | Path,
    formats: Sequence[str] = ("png",),
    *,
    hydraulics: HydraulicParameters | None = None,
    payload: float | None = None,
    dpi: float = DEFAULT_DPI,
) -> list[Path]:
    """Write every figure of a run into out_dir with fixed names (:data:`REPORT_FILES`).

    Files: tracking, actuators, pressures, flows, power, workspace and linkage,
    each in every format (e.g. ``tracking.png``).

    Args:
        result: A simulation record.
        wrist: The wrist the run used.
        out_dir: Output folder (created if missing).
        formats: File formats, from :data:`SAVE_FORMATS`.
        hydraulics: The circuit the run used (reference pressures, linkage curves;
            default :func:`default_hydraulics` for the linkage curves only).
        payload: Payload for the natural frequencies [kg] (default
            ``result.info["payload"]``, else 0).
        dpi: Resolution of raster images [dots per inch].

    Returns:
        The paths written, figure by figure, formats in the given order.

    Raises:
        ParameterError: On an unknown or empty format list.
    """
    fmts = [f.lower().lstrip(".") for f in formats] if not isinstance(formats, str) else [formats.lower().lstrip(".")]
    if not fmts or any(f not in SAVE_FORMATS for f in fmts):
        raise ParameterError("formats", list(formats), f"a non-empty selection of {', '.join(SAVE_FORMATS)}")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    mass = float(payload if payload is not None else result.info.get("payload", 0.0))
    figures = {
        "tracking": lambda: plot_tracking(result),
        "actuators": lambda: plot_actuators(result, wrist),
        "pressures": lambda: plot_pressures(result, hydraulics),
        "flows": lambda: plot_flows(result),
        "power": lambda: plot_power(result),
        "workspace": lambda: plot_workspace(wrist),
        "linkage": lambda: plot_linkage_curves(wrist, hydraulics, mass),
    }
    written: list[Path] = []
    for stem in REPORT_FILES:
        fig = figures[stem]()
        for fmt in fmts:
            target = out / f"{stem}.{fmt}"
            fig.savefig(target, dpi=dpi)
            written.append(target)
    return written

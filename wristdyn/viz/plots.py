"""Figures of a simulation run (needs matplotlib), one call each or all at once.

:func:`plot_tracking`, :func:`plot_actuators`, :func:`plot_pressures`,
:func:`plot_flows`, :func:`plot_power` draw a :class:`~wristdyn.sim.result.SimResult`;
:func:`save_report_plots` writes those and the design figures
(:mod:`wristdyn.viz.design_plots`) into one folder. Conventions (colours, ``gid`` of
each line, saving) are :mod:`wristdyn.viz.figure`'s.

Example:
    >>> from wristdyn.viz import save_report_plots
    >>> save_report_plots(result, wrist, "out/")  # doctest: +SKIP
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Literal, cast

import numpy as np

from ..errors import InputShapeError, UsageError
from ..hydraulics.system import HydraulicParameters
from ..model.wrist import Wrist
from ..sim.result import SimResult
from .design_plots import plot_linkage_curves, plot_workspace
from .figure import (
    AXIS_COLOURS,
    AXIS_NAMES,
    AXIS_SYMBOLS,
    DEFAULT_DPI,
    REFERENCE_COLOUR,
    SAVE_FORMATS,
    SUPPLY_COLOUR,
    Axes,
    Figure,
    _finish,
    _legend,
    _new_figure,
)

__all__ = [
    "REPORT_FILES",
    "energy_terms",
    "plot_actuators",
    "plot_flows",
    "plot_power",
    "plot_pressures",
    "plot_tracking",
    "save_report_plots",
]

REPORT_FILES = ("tracking", "actuators", "pressures", "flows", "power", "workspace", "linkage")
"""File stems written by :func:`save_report_plots`, in order."""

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


# --- checks ------------------------------------------------------------------------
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
        raise UsageError(name, sorted(mapping), f"a dict with the keys {', '.join(keys)} (missing {missing})")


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
        UsageError: On an unknown error_unit or file suffix.
        InputShapeError: If the record's arrays disagree in shape.
    """
    if error_unit not in ("mrad", "deg"):
        raise UsageError("error_unit", error_unit, "'mrad' or 'deg'")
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
        UsageError: On an unknown file suffix.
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
        UsageError: If a pressure channel is missing, or on an unknown file suffix.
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
        UsageError: If a flow channel is missing, or on an unknown file suffix.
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
        UsageError: If an energy channel is missing.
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
        UsageError: If an energy channel is missing, or on an unknown file suffix.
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
        UsageError: On an unknown or empty format list.
    """
    fmts = [f.lower().lstrip(".") for f in formats] if not isinstance(formats, str) else [formats.lower().lstrip(".")]
    if not fmts or any(f not in SAVE_FORMATS for f in fmts):
        raise UsageError("formats", list(formats), f"a non-empty selection of {', '.join(SAVE_FORMATS)}")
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

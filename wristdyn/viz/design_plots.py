"""Figures of the wrist's design (needs matplotlib): the tool point's workspace and the linkage curves.

:func:`plot_workspace` draws the tool point over the (α, β) joint range
(:func:`workspace_grid`); :func:`plot_linkage_curves` the moment arms, forces and
torques of the cylinder linkages and the natural frequencies over the range
(:func:`linkage_curves`). Conventions (colours, ``gid`` of each line, saving) are
:mod:`wristdyn.viz.figure`'s.
"""

from __future__ import annotations

import contextlib
import math
from pathlib import Path
from typing import cast

import numpy as np

from ..analysis.modal import VALVE_BANDWIDTH_RULE, natural_frequencies
from ..errors import ParameterError, WristdynError
from ..hydraulics.system import HydraulicParameters, default_hydraulics
from ..hydraulics.valve import ServoValve
from ..model.wrist import Wrist
from .figure import (
    AXIS_COLOURS,
    AXIS_NAMES,
    AXIS_SYMBOLS,
    DEFAULT_DPI,
    REFERENCE_COLOUR,
    Axes3D,
    Figure,
    _finish,
    _legend,
    _new_figure,
)

__all__ = ["linkage_curves", "plot_linkage_curves", "plot_workspace", "workspace_grid"]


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
        ParameterError: If n < 2.
        UsageError: On an unknown file suffix.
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
    (:func:`~wristdyn.analysis.modal.natural_frequencies`), NaN where the pose is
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
    bandwidth / 3 (:data:`~wristdyn.analysis.modal.VALVE_BANDWIDTH_RULE`) as reference lines.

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
        ParameterError: If n < 2.
        UsageError: On an unknown file suffix.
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

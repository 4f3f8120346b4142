"""What every wristdyn figure shares (needs matplotlib): axis names and colours, creating and saving a figure.

Every figure is a :class:`matplotlib.figure.Figure` built directly, without
``pyplot``: no global figure state, no GUI backend, nothing to close. A ``path``
argument also saves it (the format follows the suffix: ``.png``, ``.pdf`` or
``.svg``). Each axis keeps one colour throughout: pitch α blue, side swing β orange,
roll γ green; chamber A is drawn solid and chamber B dashed.

Every data line carries a ``gid`` (e.g. ``"q_pitch"``, ``"p_swing_b"``,
``"moment_arm_pitch"``) so that scripts and tests can find it with
``[line for ax in fig.axes for line in ax.get_lines() if line.get_gid() == name]``.
The figures are :mod:`wristdyn.viz.plots` (a run) and :mod:`wristdyn.viz.design_plots`
(the design curves).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

try:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure
    from mpl_toolkits.mplot3d.axes3d import Axes3D
except ImportError as exc:  # pragma: no cover - depends on the environment
    raise ImportError(
        "wristdyn.viz's figures need matplotlib: install it with `pip install 'wristdyn[plot]'` "
        "(or `pip install matplotlib`)"
    ) from exc

from ..errors import UsageError

__all__ = [
    "AXIS_COLOURS",
    "AXIS_NAMES",
    "AXIS_SYMBOLS",
    "DEFAULT_DPI",
    "REFERENCE_COLOUR",
    "SAVE_FORMATS",
    "SUPPLY_COLOUR",
    "Axes",
    "Axes3D",
    "Figure",
]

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
DEFAULT_DPI = 100
"""Resolution of saved raster images [dots per inch]; figures are sized to be readable at it."""


def _new_figure(width: float, height: float) -> Figure:
    """A figure of width × height [in] with constrained layout."""
    return Figure(figsize=(width, height), layout="constrained")


def _check_path(path: str | Path) -> Path:
    out = Path(path)
    if out.suffix.lower().lstrip(".") not in SAVE_FORMATS:
        raise UsageError("path", str(path), f"a file name ending in one of {', '.join('.' + f for f in SAVE_FORMATS)}")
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

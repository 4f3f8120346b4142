"""Every figure of wristdyn in one place: ``from wristdyn.plotting import plot_bode``.

A façade over :mod:`wristdyn.viz`'s figure modules — :mod:`~wristdyn.viz.plots` (a run),
:mod:`~wristdyn.viz.design_plots` (the design), :mod:`~wristdyn.viz.linear_plots` (the
linear model) and :mod:`~wristdyn.viz.capability_plots` (the capability maps) — that imports
nothing of matplotlib until a figure function is first asked for. Each name is the very
function of its module.

Example:
    >>> import numpy as np, wristdyn
    >>> from wristdyn.plotting import plot_bode, plot_pole_map
    >>> model = wristdyn.linearize(wristdyn.load(), np.zeros(3), payload=10.0)
    >>> fig = plot_bode(model, path="bode.png")  # doctest: +SKIP
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .viz.capability_plots import plot_capability
    from .viz.design_plots import plot_linkage_curves, plot_workspace
    from .viz.linear_plots import plot_bode, plot_linear_maps, plot_pole_map
    from .viz.plots import (
        plot_actuators,
        plot_flows,
        plot_power,
        plot_pressures,
        plot_tracking,
        save_report_plots,
    )

__all__ = [
    "plot_actuators",
    "plot_bode",
    "plot_capability",
    "plot_flows",
    "plot_linear_maps",
    "plot_linkage_curves",
    "plot_pole_map",
    "plot_power",
    "plot_pressures",
    "plot_tracking",
    "plot_workspace",
    "save_report_plots",
]


def __getattr__(name: str) -> Any:
    """A figure function of wristdyn.viz, imported (with matplotlib) when first asked for."""
    if name not in __all__:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    from . import viz

    value = getattr(viz, name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    """The module's names, the figure functions included before they are loaded."""
    return sorted({*globals(), *__all__})

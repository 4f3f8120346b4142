"""Pictures of the wrist: matplotlib figures, a live meshcat viewer, offline HTML replays, screenshots.

Modules, one idea each:

* :mod:`~wristdyn.viz.drawing` — colours and the cylinders' drawn parts and placements (no meshcat);
* :mod:`~wristdyn.viz.scene` — the meshcat scene of the wrist, shared by the viewers and the pages;
* :mod:`~wristdyn.viz.viewer` — the live viewer (:class:`WristViewer`), :func:`workspace_sweep`;
* :mod:`~wristdyn.viz.server` and :mod:`~wristdyn.viz.bridge` — the meshcat server process
  (started, stopped, probed) and what runs inside it;
* :mod:`~wristdyn.viz.html` — :func:`export_html`, the self-contained replay page;
* :mod:`~wristdyn.viz.render` — :func:`render_png`, screenshots by headless Chromium;
* :mod:`~wristdyn.viz.mounted` — the same for the wrist on a carrier arm
  (:class:`MountedViewer`, :func:`export_mounted_html`);
* :mod:`~wristdyn.viz.figure`, :mod:`~wristdyn.viz.plots`, :mod:`~wristdyn.viz.design_plots`,
  :mod:`~wristdyn.viz.linear_plots` — matplotlib figures of a run, of the design and of the
  linear model; imported on first use (``from wristdyn.viz import plot_tracking``), so that
  ``import wristdyn`` does not load matplotlib. :mod:`wristdyn.plotting` gathers them.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from ..errors import BrowserNotFoundError, RenderError, ViewerError
from .drawing import (
    CHAMBER_KEYS,
    PRESSURE_COLOR_STOPS,
    CylinderDrawing,
    CylinderPlacement,
    cylinder_drawings,
    cylinder_placements,
    default_pressure_range,
    pressure_color,
)
from .html import PageOptions, export_html
from .mounted import MountedViewer, export_mounted_html
from .render import find_chromium, render_png
from .scene import MotionRecord
from .viewer import WristViewer, workspace_sweep

if TYPE_CHECKING:
    from .capability_plots import plot_capability
    from .design_plots import linkage_curves, plot_linkage_curves, plot_workspace, workspace_grid
    from .linear_plots import plot_bode, plot_linear_maps, plot_pole_map
    from .plots import (
        REPORT_FILES,
        energy_terms,
        plot_actuators,
        plot_flows,
        plot_power,
        plot_pressures,
        plot_tracking,
        save_report_plots,
    )

_LAZY = {
    **dict.fromkeys(
        (
            "REPORT_FILES",
            "energy_terms",
            "plot_actuators",
            "plot_flows",
            "plot_power",
            "plot_pressures",
            "plot_tracking",
            "save_report_plots",
        ),
        "plots",
    ),
    **dict.fromkeys(("linkage_curves", "plot_linkage_curves", "plot_workspace", "workspace_grid"), "design_plots"),
    **dict.fromkeys(("plot_bode", "plot_linear_maps", "plot_pole_map"), "linear_plots"),
    "plot_capability": "capability_plots",
}
"""Names imported from a matplotlib module on first access: name → module of wristdyn.viz."""

__all__ = [
    "CHAMBER_KEYS",
    "PRESSURE_COLOR_STOPS",
    "REPORT_FILES",
    "BrowserNotFoundError",
    "CylinderDrawing",
    "CylinderPlacement",
    "MotionRecord",
    "MountedViewer",
    "PageOptions",
    "RenderError",
    "ViewerError",
    "WristViewer",
    "cylinder_drawings",
    "cylinder_placements",
    "default_pressure_range",
    "energy_terms",
    "export_html",
    "export_mounted_html",
    "find_chromium",
    "linkage_curves",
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
    "pressure_color",
    "render_png",
    "save_report_plots",
    "workspace_grid",
    "workspace_sweep",
]


def __getattr__(name: str) -> Any:
    """The figure functions, imported (with matplotlib) when first asked for."""
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{module}"), name)
    globals()[name] = value
    return value

"""Figures of the capability maps (:func:`wristdyn.capability`): ``plot_capability``.

Imports matplotlib: reach it through :mod:`wristdyn.plotting` (lazily) so that
``import wristdyn`` does not load it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ArgumentTypeError, UnknownNameError, UsageError
from .figure import DEFAULT_DPI, Figure, _finish, _new_figure
from .linear_plots import _check_dataset_type, _finite_range, _map_panel

CAPABILITY_VARIABLES = ("max_payload", "max_joint_speed", "natural_frequency", "closed_loop_bandwidth")
"""The variables drawn by default (those of them the dataset has)."""

_SPLIT = ("axis", "direction")
"""Dimensions drawn as columns, one panel per value."""


def _check_capability(dataset: Any) -> None:
    """Refuse anything but a Dataset with the coordinates and status of :func:`wristdyn.capability`."""
    _check_dataset_type(dataset, "wristdyn.capability")
    if any(c not in dataset.coords for c in ("alpha", "beta")) or "payload" in dataset.dims:
        raise UsageError("dataset", f"coordinates {list(dataset.coords)}", "a dataset of wristdyn.capability")
    if "status" not in dataset.data_vars or "max_payload" not in dataset.data_vars:
        raise UsageError("dataset", f"variables {list(dataset.data_vars)}", "a dataset of wristdyn.capability")


def _rows(dataset: Any, variables: Sequence[str] | None) -> list[str]:
    """The variables to draw, checked against the dataset's numeric variables."""
    if isinstance(variables, str):
        raise ArgumentTypeError("variables", variables, "a sequence of variable names")
    names = [v for v in CAPABILITY_VARIABLES if v in dataset.data_vars] if variables is None else list(variables)
    numeric = [v for v in dataset.data_vars if dataset[v].dtype.kind == "f"]
    if not names:
        raise UsageError("variables", names, "at least one variable of the dataset")
    for name in names:
        if name not in numeric:
            raise UnknownNameError("variable", name, f"the dataset's numeric variables: {', '.join(numeric)}")
    return names


def plot_capability(
    dataset: Any,
    *,
    variables: Sequence[str] | None = None,
    path: str | Path | None = None,
    dpi: float = DEFAULT_DPI,
) -> Figure:
    """Maps over (α, β) [deg] of the variables of :func:`wristdyn.capability`, one row per variable.

    A per-axis variable (or the tool force, per Σ0 direction) has one panel per axis; a variable
    with a ``sign`` (the speeds, the tool force) shows the weaker of its two directions. Each panel
    has its own colour scale, its units on the colour bar. As in ``plot_linear_maps``, a grey
    dot marks a pose outside the workspace, a black cross a load the supply cannot hold, a red plus
    an ok point whose value is ±inf (a load that puts nothing on that actuator).

    Args:
        dataset: The Dataset of :func:`wristdyn.capability`.
        variables: Numeric variables to draw (default those of :data:`CAPABILITY_VARIABLES` it has).
        path: Save the figure there (``.png``, ``.pdf`` or ``.svg``), if given.
        dpi: Resolution of a saved raster image [dots per inch].

    Returns:
        The figure.

    Raises:
        ArgumentTypeError: If dataset is not an xarray.Dataset, or variables not a sequence of names.
        UnknownNameError: If a variable is not one of the dataset's numeric variables.
        UsageError: For a dataset that is not a capability map, or a bad suffix.
    """
    _check_capability(dataset)
    rows = _rows(dataset, variables)
    columns = max(
        (dataset.sizes[d] for name in rows for d in dataset[name].dims if d in _SPLIT),
        default=1,
    )
    alpha, beta = np.degrees(dataset["alpha"].values), np.degrees(dataset["beta"].values)
    status = dataset["status"].transpose("alpha", "beta").values.astype(str)
    fig = _new_figure(3.6 * columns + 1.2, 3.0 * len(rows) + 0.6)
    axes = np.asarray(fig.subplots(len(rows), columns, squeeze=False))
    marks: dict[str, Any] = {}
    for r, name in enumerate(rows):
        var = dataset[name]
        weaker = "sign" in var.dims
        if weaker:
            var = var.min("sign", skipna=False)
        split = next((d for d in var.dims if d in _SPLIT), None)
        panels = [(str(v), var.sel({split: v})) for v in var[split].values] if split else [("", var)]
        units = dataset[name].attrs.get("units", "")
        for c, (value, panel) in enumerate(panels):
            ax = axes[r, c]
            values = panel.transpose("alpha", "beta").values
            gid = f"capability_{name}_{value}"
            mesh = _map_panel(ax, (alpha, beta), values, _finite_range([values]), gid, status, marks)
            fig.colorbar(mesh, ax=ax, label=f"[{units or '-'}]", shrink=0.9)
            title = name + (f" ({value})" if value else "") + (", weaker of ±" if weaker else "")
            ax.set_title(title, fontsize=9)
        for c in range(len(panels), columns):
            axes[r, c].set_visible(False)
    if marks:
        fig.legend(list(marks.values()), list(marks), loc="outside lower center", ncols=len(marks), fontsize=9)
    gamma = float(dataset.attrs.get("gamma", 0.0))
    payload = float(dataset.attrs.get("payload", 0.0))
    fig.suptitle(f"Capability over the workspace (γ = {math.degrees(gamma):g} deg, payload {payload:g} kg)")
    return _finish(fig, path, dpi)


__all__ = ["CAPABILITY_VARIABLES", "plot_capability"]

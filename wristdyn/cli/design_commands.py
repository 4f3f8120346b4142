"""The design sub-commands of ``wristdyn``: ``capability`` (maps over the workspace) and ``size``.

Registered in :func:`wristdyn.cli.commands.build_parser` by :func:`add_design_commands`. Bad
values (a grid below 2, a negative payload, an impossible requirement) raise the project's
errors, which the command line reports with exit code 2.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import ParameterError, UsageError
from ..hydraulics.fluid import ATMOSPHERIC_PRESSURE
from ..model.wrist import load

if TYPE_CHECKING:
    import xarray as xr

FIGURE_SUFFIXES = (".png", ".pdf", ".svg")
"""Suffixes of ``-o`` that draw the maps (:func:`wristdyn.plotting.plot_capability`)."""
DATA_SUFFIX = ".nc"
"""Suffix of ``-o`` that writes the maps' Dataset (netCDF)."""


def _grid(n: int) -> int:
    """The points per joint, >= 2."""
    if n < 2:
        raise ParameterError("--grid", n, "an integer >= 2 (points per joint)")
    return n


def _out_path(out: str | None) -> Path | None:
    """The ``-o`` path, checked before any work: a netCDF file (.nc) or a figure (.png, .pdf, .svg)."""
    if out is None:
        return None
    path = Path(out)
    if path.suffix.lower() not in (DATA_SUFFIX, *FIGURE_SUFFIXES):
        raise UsageError("-o", out, f"a file ending in {DATA_SUFFIX} (netCDF) or {', '.join(FIGURE_SUFFIXES)}")
    return path


def _write(ds: xr.Dataset, path: Path) -> None:
    """Write the maps to a netCDF file or draw them (:func:`_out_path` checked the suffix)."""
    if path.suffix.lower() == DATA_SUFFIX:
        ds.to_netcdf(path)
    else:
        from ..viz.capability_plots import plot_capability

        plot_capability(ds, path=path)
    print(f"wrote {path.resolve()}")


def cmd_capability(args: argparse.Namespace) -> int:
    """``wristdyn capability``: the default wrist's capability maps, printed as min/max and optionally written."""
    from ..analysis.capability import capability, capability_table

    out = _out_path(args.out)
    n = _grid(args.grid)
    wrist = load()
    ds = capability(
        wrist,
        alpha=np.linspace(wrist.lower_limits[0], wrist.upper_limits[0], n),
        beta=np.linspace(wrist.lower_limits[1], wrist.upper_limits[1], n),
        payload=args.payload,
        bandwidth=not args.no_bandwidth,
    )
    print(f"capability of the default wrist on a {n} x {n} grid of the workspace, payload {args.payload:g} kg:")
    print(capability_table(ds))
    if out is not None:
        _write(ds, out)
    return 0


def cmd_size(args: argparse.Namespace) -> int:
    """``wristdyn size``: cylinders and valves of the default wrist for the requirements, and their margins."""
    from ..analysis.sizing import Requirements, size

    out = _out_path(args.out)
    supply = None if args.supply_pressure is None else args.supply_pressure * 1e6 + ATMOSPHERIC_PRESSURE
    requirements = Requirements(
        payload=args.payload, joint_speed=tuple(args.speed), bandwidth=args.bandwidth, supply_pressure=supply
    )
    sizing = size(load(), requirements, grid=_grid(args.grid))
    print(sizing.report())
    if out is not None:
        _write(sizing.maps, out)
    return 0


def add_design_commands(sub: Any, epilog: str) -> None:
    """Register ``capability`` and ``size`` on the ``wristdyn`` sub-parsers.

    Args:
        sub: The sub-parsers of the ``wristdyn`` parser (``parser.add_subparsers()``).
        epilog: The exit codes' help text.
    """
    out_help = f"write the maps: {DATA_SUFFIX} (netCDF Dataset) or {', '.join(FIGURE_SUFFIXES)} (figure)"
    cap = sub.add_parser(
        "capability",
        help="capability maps of the default wrist: payload, tool force, joint speed, natural frequency, bandwidth",
        epilog=epilog,
    )
    cap.add_argument("--grid", type=int, default=5, help="points per joint over the workspace (default: 5)")
    cap.add_argument(
        "--payload",
        type=float,
        default=0.0,
        help="mass at P [kg] carried for the force, speed, frequency and bandwidth maps (default: 0)",
    )
    cap.add_argument("--no-bandwidth", action="store_true", help="leave out the closed-loop bandwidth (faster)")
    cap.add_argument("-o", "--out", default=None, help=out_help)
    cap.set_defaults(func=cmd_capability)
    sz = sub.add_parser(
        "size",
        help="size the cylinders (ISO 3320) and valves of the default wrist for a payload, speeds and bandwidth",
        epilog=epilog,
    )
    sz.add_argument("--payload", type=float, required=True, help="mass at P held over the workspace [kg]")
    sz.add_argument(
        "--speed",
        type=float,
        nargs=3,
        default=[0.0, 0.0, 0.0],
        metavar=("PITCH", "SWING", "ROLL"),
        help="joint speeds to reach in both directions [rad/s] (default: 0 0 0, valves kept)",
    )
    sz.add_argument("--bandwidth", type=float, default=0.0, help="closed-loop bandwidth of pitch and swing [Hz]")
    sz.add_argument("--supply-pressure", type=float, default=None, help="compensator setting [MPa gauge]")
    sz.add_argument("--grid", type=int, default=5, help="points per joint over the workspace (default: 5)")
    sz.add_argument("-o", "--out", default=None, help=out_help)
    sz.set_defaults(func=cmd_size)


__all__ = ["add_design_commands", "cmd_capability", "cmd_size"]

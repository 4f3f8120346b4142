"""``wristdyn sweep FILE.toml``: a sweep (:func:`wristdyn.sweep`) of a simulate set-up, from a ``[sweep]`` table.

The file is a ``wristdyn simulate`` set-up (:mod:`wristdyn.cli.config`) with one more table::

    [sweep]
    duration = 0.5                  # [s] per point (default: simulation.duration)
    store = "sweep.zarr"            # Zarr store (relative: to the working folder; default: wristdyn-out/sweep.zarr)
    scheduler = "processes"         # processes | threads | sequential | a scheduler address (default: processes)
    resume = true                   # skip the points the store already holds (default: true)

    [sweep.grid]                    # parameter key -> values (wristdyn.study.grid); the full factorial product
    payload = [0.0, 5.0, 10.0]      # [kg]
    "hydraulics.supply.compensator_pressure" = [15e6, 19e6]   # [Pa]
    "controller.kp[0]" = [4.0, 6.0]

The rest of the file is the base set-up every point starts from (its ``[controller]`` table is not taken:
gains vary in ``[sweep.grid]``). Grid values are in SI units (no ``_deg`` / ``_MPa`` keys).
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ..errors import ConfigError, UsageError

SWEEP_KEYS = ("grid", "duration", "store", "scheduler", "resume")
"""The keys of the ``[sweep]`` table."""

DEFAULT_STORE = Path("wristdyn-out") / "sweep.zarr"
"""The store when neither ``--store`` nor ``sweep.store`` names one."""

SHOWN_POINTS = 20
"""At most this many points are printed one per line."""


def _flat_grid(table: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """The grid table with nested tables (TOML dotted keys) as dotted keys."""
    out: dict[str, Any] = {}
    for key, value in table.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            out.update(_flat_grid(value, f"{name}."))
        else:
            out[name] = value
    return out


def _sweep_table(data: dict[str, Any], path: Path) -> dict[str, Any]:
    """Take the [sweep] table out of the file's tables and check its keys."""
    table = data.pop("sweep", None)
    if not isinstance(table, dict):
        raise ConfigError(path, "sweep", table, "a [sweep] table with a [sweep.grid] of parameter = [values]")
    for key in table:
        if key not in SWEEP_KEYS:
            raise ConfigError(path, f"sweep.{key}", table[key], f"one of {', '.join(SWEEP_KEYS)}")
    if not isinstance(table.get("grid"), dict) or not table["grid"]:
        raise ConfigError(path, "sweep.grid", table.get("grid"), "a table of parameter = [values]")
    if data.get("controller"):
        raise ConfigError(
            path, "controller", data["controller"], "absent in a sweep file: vary gains in [sweep.grid] (controller.kp)"
        )
    if "resume" in table and not isinstance(table["resume"], bool):
        raise ConfigError(path, "sweep.resume", table["resume"], "true or false")
    if "scheduler" in table and not isinstance(table["scheduler"], str):
        raise ConfigError(path, "sweep.scheduler", table["scheduler"], "processes, threads, sequential or an address")
    return table


def _print_points(dataset: Any, names: list[str]) -> None:
    flat = dataset.stack(point=names) if len(names) > 1 else dataset.rename({names[0]: "point"})
    n = flat.sizes["point"]
    widths = [max(14, len(name)) for name in names]
    header = "  ".join(f"{name:>{w}}" for name, w in zip(names, widths, strict=True))
    print(f"{header}  max_error [mrad]  pump [J]  status")
    for i in range(min(n, SHOWN_POINTS)):
        row = flat.isel(point=i)
        values = [row[name].item() if len(names) > 1 else row["point"].item() for name in names]
        cells = "  ".join(
            f"{v:>{w}.6g}" if isinstance(v, float) else f"{v!s:>{w}}" for v, w in zip(values, widths, strict=True)
        )
        status = str(row["status"].item())
        print(f"{cells}  {1e3 * float(row['max_error']):16.4f}  {float(row['pump_energy']):8.2f}  {status[:60]}")
    if n > SHOWN_POINTS:
        print(f"... {n - SHOWN_POINTS} more points in the store")


def run(args: argparse.Namespace) -> int:
    """Run ``wristdyn sweep`` (the parsed arguments of :func:`add_parser`); the exit code."""
    from ..model.wrist import load
    from ..study.sweep import sweep
    from .config import check_limits, read_tables, setup_from_tables

    path = Path(args.config)
    data = read_tables(path)
    table = _sweep_table(data, path)
    setup = setup_from_tables(data, path)
    wrist = load(setup.urdf, gravity=setup.gravity)
    check_limits(setup, wrist)
    store = Path(args.store) if args.store else Path(table.get("store", DEFAULT_STORE))
    duration = table.get("duration", setup.duration)
    options = {
        "payload": setup.payload,
        "f_tool": setup.f_tool,
        "sample_rate": setup.sample_rate,
        "step": setup.step,
        "cylinder_inertia": setup.cylinder_inertia,
        "held_axes": setup.held_axes,
        "initial_pressures": setup.initial_pressures,
    }
    grid = _flat_grid(table["grid"])
    designs = any(key.startswith("design.") for key in grid)
    if designs and setup.urdf is not None:
        raise ConfigError(
            path, "wrist.urdf", str(setup.urdf), "absent with design.* grid keys (the design is the wrist)"
        )
    store.parent.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    try:
        dataset = sweep(
            grid,
            reference=setup.reference,
            duration=duration,
            wrist=None if designs else wrist,
            hydraulics=setup.hydraulics,
            scheduler=args.scheduler or table.get("scheduler"),
            store=store,
            options=options,
            resume=not args.no_resume and table.get("resume", True),
            progress=not args.quiet,
        )
    except UsageError as exc:
        if exc.field == "grid key" or exc.field.startswith("grid["):
            key = exc.value if exc.field == "grid key" else exc.field[6:-2]
            raise ConfigError(path, f"sweep.grid.{key}", exc.value, exc.valid) from exc
        raise
    print(f"wristdyn sweep {path}")
    _print_points(dataset, list(grid))
    attrs = dataset.attrs
    print(
        f"{attrs['points']} points ({attrs['points_run']} run, {attrs['points_resumed']} resumed from the store, "
        f"{attrs['points_failed']} failed) in {time.perf_counter() - start:.1f} s on {attrs['scheduler']}; "
        f"store: {store}"
    )
    return 0


def add_parser(sub: Any, epilog: str) -> None:
    """Add the ``sweep`` subcommand to the ``wristdyn`` parser's subparsers.

    Args:
        sub: The subparsers of the ``wristdyn`` parser.
        epilog: The exit codes' help text.
    """
    parser = sub.add_parser(
        "sweep",
        help="run a set-up over a grid of parameters (a [sweep] table) on Dask, into a Zarr store; resumes",
        epilog=epilog,
    )
    parser.add_argument("config", help="TOML or YAML file: a simulate set-up with a [sweep] table")
    parser.add_argument("--store", default=None, help=f"Zarr store (default: sweep.store, else {DEFAULT_STORE})")
    parser.add_argument(
        "--scheduler", default=None, help="processes, threads, sequential or a scheduler address (default: processes)"
    )
    parser.add_argument("--no-resume", action="store_true", help="start afresh (overwrite the store)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.set_defaults(func=run)

"""The identification sub-commands of ``wristdyn``: ``identify`` (a log → the identified model's report and plots)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from ..errors import MissingDependencyError

DEFAULT_IDENTIFY_OUT = "wristdyn-identify"
"""Output folder of ``wristdyn identify`` unless told otherwise."""


def _cmd_identify(args: argparse.Namespace) -> int:
    """Read the log, identify, print the report and write it with the figures into the output folder."""
    from ..identify.api import identify
    from ..identify.read import read_log
    from ..model.wrist import load

    log = read_log(args.log)
    found = identify(load(args.urdf), log, what=tuple(args.what)) if args.what else identify(load(args.urdf), log)
    text = found.report()
    print(text)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    files = [out / "identification.txt"]
    files[0].write_text(text + "\n", encoding="utf-8")
    if not args.no_plots:
        try:
            files += found.plots(out)
        except MissingDependencyError as exc:
            print(f"wristdyn: no figures: {exc}")
    print(f"\nwrote {len(files)} files to {out.resolve()}:")
    for path in files:
        print(f"  {path}")
    return 0


def register(sub: Any) -> None:
    """Add the identification sub-commands to the ``wristdyn`` parser's sub-parsers ``sub``."""
    command = sub.add_parser(
        "identify",
        help="identify a wrist from a logged run (CSV or Parquet): payload, friction, bulk modulus, valve gains",
    )
    command.add_argument("log", help="the log (SimResult.to_csv output or a DAQ export with the schema's columns)")
    command.add_argument(
        "-o",
        "--out",
        default=DEFAULT_IDENTIFY_OUT,
        help="output folder for the report and plots (default: %(default)s)",
    )
    command.add_argument("--urdf", default=None, help="the nominal wrist's URDF (default: the shipped wrist)")
    command.add_argument(
        "--what",
        nargs="+",
        default=None,
        metavar="ITEM",
        help="what to fit: payload, payload_mass, base, friction, bulk_modulus, rated_flow, leakage or a "
        "part.field name (default: payload friction bulk_modulus rated_flow leakage)",
    )
    command.add_argument("--no-plots", action="store_true", help="skip the PNG figures")
    command.set_defaults(func=_cmd_identify)

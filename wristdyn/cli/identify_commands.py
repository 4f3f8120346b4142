"""The identification commands of the ``wristdyn`` command line: ``identify-plan`` and ``identify``.

``identify-plan`` designs an excitation; ``identify`` turns a log into the identified model's report and figures.

:func:`add_identify_commands` registers them on :func:`wristdyn.cli.commands.build_parser`'s sub-parsers.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ..errors import MissingDependencyError

DEFAULT_PLAN = "identify_plan.json"
"""Where ``wristdyn identify-plan`` writes the plan by default."""
DEFAULT_IDENTIFY_OUT = "wristdyn-identify"
"""Output folder of ``wristdyn identify`` unless told otherwise."""


def _bounded(description: str, convert: Callable[[str], Any], valid: Callable[[Any], bool]) -> Callable[[str], Any]:
    """An argparse ``type``: ``convert(text)`` for which ``valid`` holds, else an error naming ``description``."""

    def parse(text: str) -> Any:
        try:
            value = convert(text)
        except ValueError:
            value = None
        if value is None or not valid(value):
            raise argparse.ArgumentTypeError(f"{text!r} is not {description}")
        return value

    return parse


def _cmd_identify_plan(args: argparse.Namespace) -> int:
    from ..identification.excitation import SearchSettings, design_excitation
    from ..model.wrist import load

    wrist = load()
    what = tuple(w.strip() for w in args.what.split(",") if w.strip())
    search = SearchSettings(seed=args.seed, maxiter=args.maxiter)
    plan = design_excitation(wrist, period=args.duration, harmonics=args.harmonics, what=what, search=search)
    path = plan.to_json(Path(args.output))
    print(
        f"excitation for {', '.join(plan.what)}: a {plan.trajectory.harmonics}-harmonic Fourier series, "
        f"period {plan.trajectory.end_time:g} s ({plan.iterations} SLSQP iterations)"
    )
    print(f"condition number: {plan.condition_number:.4g} designed, {plan.baseline_condition_number:.4g} multi-sine")
    print(f"plan: {path}")
    return 0


def _cmd_identify(args: argparse.Namespace) -> int:
    """Read the log, identify, print the report and write it with the figures into the output folder."""
    from ..identification.api import identify
    from ..identification.read import read_log
    from ..model.wrist import load

    log = read_log(args.log)
    wrist = load(args.urdf)
    found = identify(wrist, log, what=tuple(args.what)) if args.what else identify(wrist, log)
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


def _add_identify(sub: Any) -> None:
    """Add ``identify`` to the ``wristdyn`` sub-parsers."""
    command = sub.add_parser(
        "identify",
        help="identify a wrist from a logged run (CSV or Parquet): payload, friction, bulk modulus, valve gains",
    )
    command.add_argument("log", help="the log (SimResult.to_csv output or a DAQ export with the schema's columns)")
    command.add_argument(
        "-o", "--out", default=DEFAULT_IDENTIFY_OUT, help="folder for the report and plots (default: %(default)s)"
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


def add_identify_commands(sub: Any) -> None:
    """Add ``identify-plan`` and ``identify`` to the ``wristdyn`` sub-parsers.

    Args:
        sub: The ``argparse`` sub-parsers action of the ``wristdyn`` parser.
    """
    plan = sub.add_parser(
        "identify-plan",
        help="design an excitation trajectory for identification (minimal regressor condition number), as JSON",
    )
    plan.add_argument("-o", "--output", default=DEFAULT_PLAN, help="plan file (default: %(default)s)")
    plan.add_argument(
        "--duration",
        type=_bounded("a finite period > 0 [s]", float, lambda v: math.isfinite(v) and v > 0.0),
        default=5.0,
        help="the trajectory's period [s] (default: %(default)s)",
    )
    plan.add_argument(
        "--harmonics",
        type=_bounded("an integer >= 2", int, lambda v: v >= 2),
        default=4,
        help="harmonics of the Fourier series (default: %(default)s)",
    )
    plan.add_argument(
        "--what",
        default="payload,friction",
        help="what the fit identifies, comma-separated: payload, payload_mass, base, friction (default: %(default)s)",
    )
    plan.add_argument("--seed", type=_bounded("an integer >= 0", int, lambda v: v >= 0), default=0, help="seed")
    plan.add_argument(
        "--maxiter",
        type=_bounded("an integer >= 1", int, lambda v: v >= 1),
        default=30,
        help="optimiser iterations (default: %(default)s)",
    )
    plan.set_defaults(func=_cmd_identify_plan)
    _add_identify(sub)


__all__ = ["DEFAULT_IDENTIFY_OUT", "DEFAULT_PLAN", "add_identify_commands"]

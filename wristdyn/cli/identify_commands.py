"""The identification commands of the ``wristdyn`` command line: ``identify-plan`` (an excitation design).

:func:`add_identify_commands` registers them on :func:`wristdyn.cli.commands.build_parser`'s sub-parsers.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

DEFAULT_PLAN = "identify_plan.json"
"""Where ``wristdyn identify-plan`` writes the plan by default."""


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
    from ..identify.excitation import SearchSettings, design_excitation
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


def add_identify_commands(sub: Any) -> None:
    """Add ``identify-plan`` to the ``wristdyn`` sub-parsers.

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


__all__ = ["DEFAULT_PLAN", "add_identify_commands"]

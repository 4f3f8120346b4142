"""The ``wristdyn`` command line."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from .errors import WristdynError
from .model import load
from .report import model_report
from .urdf_check import check_urdf


def _cmd_report(args: argparse.Namespace) -> int:
    wrist = load(args.urdf)
    print(model_report(wrist))
    return 0


def _cmd_demo(args: argparse.Namespace) -> int:
    wrist = load()
    print(model_report(wrist))
    return 0


def _cmd_check(args: argparse.Namespace) -> int:
    status = 0
    for path in args.urdf:
        findings = check_urdf(path, wrist=args.wrist)
        errors = [f for f in findings if f.severity == "error"]
        warnings = [f for f in findings if f.severity == "warning"]
        verdict = "FAIL" if errors else "ok"
        print(f"{path}: {verdict} ({len(errors)} error(s), {len(warnings)} warning(s))")
        for f in findings:
            print(f"  {f}")
        if errors:
            status = 1
    return status


def _cmd_urdf(args: argparse.Namespace) -> int:
    from . import description

    return description.main(["--check"] if args.check else [])


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``wristdyn`` command."""
    parser = argparse.ArgumentParser(prog="wristdyn", description="Dynamics of a 3-DOF hydraulic robot wrist.")
    sub = parser.add_subparsers(dest="command", required=True)
    demo = sub.add_parser("demo", help="the main job on the built-in default wrist")
    demo.set_defaults(func=_cmd_demo)
    report = sub.add_parser("report", help="model report: masses, limits, geometry, M and G at a few poses")
    report.add_argument("urdf", nargs="?", default=None, help="wrist URDF (default: the shipped wrist)")
    report.set_defaults(func=_cmd_report)
    check = sub.add_parser("check", help="check URDF files for non-physical or malformed content")
    check.add_argument("urdf", nargs="+", help="URDF file(s)")
    check.add_argument("--wrist", action="store_true", help="also require the joints and frames of a wrist")
    check.set_defaults(func=_cmd_check)
    urdf = sub.add_parser("urdf", help="regenerate urdf/hydraulic_wrist.urdf from wristdyn/description.py")
    urdf.add_argument("--check", action="store_true", help="exit 1 if the committed URDF or its README is stale")
    urdf.set_defaults(func=_cmd_urdf)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit code (0 ok, 1 check failed, 2 error)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except WristdynError as exc:
        print(f"wristdyn: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())

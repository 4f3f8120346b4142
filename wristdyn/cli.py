"""The ``wristdyn`` command line.

Exit codes: 0 success, 1 a check found errors, 2 invalid input or a failed run
(the message names the file, field and allowed range).
"""

from __future__ import annotations

import argparse
import contextlib
import sys
from collections.abc import Sequence
from pathlib import Path

from .errors import WristdynError
from .model import load
from .report import model_report
from .urdf_check import check_urdf


def _cmd_report(args: argparse.Namespace) -> int:
    print(model_report(load(args.urdf)))
    return 0


def _cmd_demo(args: argparse.Namespace) -> int:
    from .demo import run_demo

    outputs = run_demo(
        args.out, duration=args.duration, html=not args.no_html, plots=not args.no_plots, progress=not args.quiet
    )
    print(outputs.summary)
    print(f"\nwrote {len(outputs.files)} files to {outputs.out_dir.resolve()}:")
    for path in outputs.files:
        print(f"  {path}")
    return 0


def _cmd_simulate(args: argparse.Namespace) -> int:
    from .config import load_setup
    from .control import PIDController, PIDGains
    from .simulation import simulate

    setup = load_setup(args.config)
    wrist = load(setup.urdf, gravity=setup.gravity)
    plant_wrist = wrist.with_payload(setup.payload) if setup.payload > 0 else wrist
    ctrl_args = dict(setup.controller)
    feedforward = bool(ctrl_args.pop("feedforward", True))
    sample_rate = float(ctrl_args.pop("sample_rate", 1000.0))
    gains = None
    if ctrl_args:
        import numpy as np

        defaults = PIDController(plant_wrist, setup.hydraulics).gains
        gains = tuple(
            PIDGains(
                **{
                    **{f: getattr(defaults[i], f) for f in ("kp", "ki", "kd", "derivative_filter", "output_limit")},
                    **{k: float(np.broadcast_to(np.asarray(v, dtype=float), (3,))[i]) for k, v in ctrl_args.items()},
                }
            )
            for i in range(3)
        )
    controller = PIDController(
        plant_wrist, setup.hydraulics, gains=gains, sample_rate=sample_rate, feedforward=feedforward
    )
    result = simulate(
        wrist,
        setup.reference,
        setup.duration,
        hydraulics=setup.hydraulics,
        controller=controller,
        payload=setup.payload,
        f_tool=setup.f_tool,
        sample_rate=setup.sample_rate,
        step=setup.step,
        progress=not args.quiet,
    )
    print(result.summary())
    out = Path(args.out) if args.out else setup.out
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        written = [result.to_csv(out / "simulation.csv")]
        if not args.no_plots:
            from .plotting import save_report_plots

            written += save_report_plots(result, wrist, out, hydraulics=setup.hydraulics)
        print(f"wrote {len(written)} files to {out.resolve()}")
    return 0


def _cmd_view(args: argparse.Namespace) -> int:
    from .visualization import WristViewer

    with WristViewer(load(args.urdf), open_browser=args.open) as viewer:
        print(f"meshcat viewer at {viewer.url}  (Ctrl-C to stop)")
        with contextlib.suppress(KeyboardInterrupt):
            viewer.sweep(args.duration)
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


def _cmd_bench(args: argparse.Namespace) -> int:
    import runpy

    script = Path(__file__).resolve().parent.parent / "benchmarks" / "run_all.py"
    if not script.exists():
        raise WristdynError(f"benchmark scripts not found at {script.parent} (run from a source checkout)")
    sys.argv = [str(script), *(["--quick"] if args.quick else [])]
    runpy.run_path(str(script), run_name="__main__")
    return 0


def _cmd_urdf(args: argparse.Namespace) -> int:
    from . import description

    return description.main(["--check"] if args.check else [])


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``wristdyn`` command."""
    parser = argparse.ArgumentParser(prog="wristdyn", description="Dynamics of a 3-DOF hydraulic robot wrist.")
    parser.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    demo = sub.add_parser("demo", help="the main job: simulate the default wrist and write plots, HTML and CSV")
    demo.add_argument("--out", default="wristdyn-out", help="output folder (default: %(default)s)")
    demo.add_argument("--duration", type=float, default=None, help="simulated time [s] (default: 2.4)")
    demo.add_argument("--no-html", action="store_true", help="skip the HTML animation")
    demo.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    demo.add_argument("--quiet", action="store_true", help="no progress bar")
    demo.set_defaults(func=_cmd_demo)
    simulate = sub.add_parser("simulate", help="simulate a set-up from a TOML or YAML file")
    simulate.add_argument("config", help="TOML or YAML file (see wristdyn/config.py for the schema)")
    simulate.add_argument("--out", default=None, help="output folder for CSV and plots")
    simulate.add_argument("--no-plots", action="store_true", help="CSV only")
    simulate.add_argument("--quiet", action="store_true", help="no progress bar")
    simulate.set_defaults(func=_cmd_simulate)
    view = sub.add_parser("view", help="live meshcat viewer with a scripted sweep through the workspace")
    view.add_argument("urdf", nargs="?", default=None, help="wrist URDF (default: the shipped wrist)")
    view.add_argument("--duration", type=float, default=30.0, help="sweep duration [s]")
    view.add_argument("--open", action="store_true", help="open a browser tab")
    view.set_defaults(func=_cmd_view)
    check = sub.add_parser("check", help="check URDF files for non-physical or malformed content")
    check.add_argument("urdf", nargs="+", help="URDF file(s)")
    check.add_argument("--wrist", action="store_true", help="also require the joints and frames of a wrist")
    check.set_defaults(func=_cmd_check)
    report = sub.add_parser("report", help="model report: masses, limits, geometry, M and G at a few poses")
    report.add_argument("urdf", nargs="?", default=None, help="wrist URDF (default: the shipped wrist)")
    report.set_defaults(func=_cmd_report)
    bench = sub.add_parser("bench", help="run the benchmarks and print their tables")
    bench.add_argument("--quick", action="store_true", help="short runs (CI)")
    bench.set_defaults(func=_cmd_bench)
    urdf = sub.add_parser("urdf", help="regenerate urdf/hydraulic_wrist.urdf from wristdyn/description.py")
    urdf.add_argument("--check", action="store_true", help="exit 1 if the committed URDF or its README is stale")
    urdf.set_defaults(func=_cmd_urdf)
    return parser


def _version() -> str:
    from . import __version__

    return __version__


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except WristdynError as exc:
        print(f"wristdyn: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # pragma: no cover - interactive
        print("wristdyn: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())

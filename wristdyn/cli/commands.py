"""The ``wristdyn`` command line.

Exit codes:

* 0 — success (also a viewer stopped by Ctrl-C, SIGTERM or SIGHUP).
* 1 — a check found errors (``check``, ``urdf --check``).
* 2 — invalid input or a failed run: the message names the file, field and allowed range.
* 3 — the run finished but is not healthy (its WARNING lines), with ``--strict``.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import signal
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from types import FrameType
from typing import TYPE_CHECKING

from ..design.urdf_check import check_urdf
from ..errors import MissingDependencyError, UsageError, WristdynError
from ..model.wrist import load
from .design_commands import add_design_commands
from .identify_commands import add_identify_commands
from .report import model_report

if TYPE_CHECKING:
    from ..sim.result import SimResult

EXIT_OK = 0
EXIT_CHECK_FAILED = 1
EXIT_INVALID = 2
EXIT_UNHEALTHY = 3

EXIT_CODES_HELP = (
    "exit codes: 0 ok; 1 a check found errors; 2 invalid input or a failed run; "
    "3 the run is not healthy (WARNING lines) and --strict was given"
)

DEFAULT_OUT = "wristdyn-out"
"""Output folder of ``demo`` and ``simulate`` unless told otherwise."""

SWEEP_PERIOD = 12.0
"""Length of one workspace sweep of ``wristdyn view`` [s]; it repeats until stopped."""

BENCHMARKS_HELP = (
    "the benchmark scripts are not packaged: they live in the benchmarks/ folder of the wristdyn source "
    "repository. Clone it, install it (pip install -e '.[bench]') and run `wristdyn bench [--quick]` there, "
    "or `python benchmarks/run_all.py [--quick]` (one script: python benchmarks/bench_dynamics.py)"
)


def _print_files(out_dir: Path, files: Sequence[Path]) -> None:
    print(f"\nwrote {len(files)} files to {out_dir.resolve()}:")
    for path in files:
        print(f"  {path}")


def _health(result: SimResult, strict: bool) -> int:
    """Exit code for a finished run: 3 with --strict when it has warnings (summary() printed them)."""
    if not result.warnings:
        return EXIT_OK
    if strict:
        print(
            f"wristdyn: the run is not healthy ({len(result.warnings)} warning(s)); exit 3 (--strict)", file=sys.stderr
        )
        return EXIT_UNHEALTHY
    print(f"wristdyn: the run is not healthy ({len(result.warnings)} warning(s)); --strict exits 3", file=sys.stderr)
    return EXIT_OK


def _cmd_report(args: argparse.Namespace) -> int:
    print(model_report(load(args.urdf)))
    return EXIT_OK


def _cmd_demo(args: argparse.Namespace) -> int:
    from .demo import run_demo

    outputs = run_demo(
        args.out, duration=args.duration, html=not args.no_html, plots=not args.no_plots, progress=not args.quiet
    )
    print(outputs.summary)
    _print_files(outputs.out_dir, outputs.files)
    return _health(outputs.result, args.strict)


def _cmd_simulate(args: argparse.Namespace) -> int:
    from ..sim.simulation import simulate
    from .config import build_controller, check_limits, load_setup
    from .demo import write_outputs

    setup = load_setup(args.config)
    wrist = load(setup.urdf, gravity=setup.gravity)
    check_limits(setup, wrist)
    plant_wrist = wrist.with_payload(setup.payload) if setup.payload > 0 else wrist
    result = simulate(
        wrist,
        setup.reference,
        setup.duration,
        hydraulics=setup.hydraulics,
        controller=build_controller(setup, plant_wrist),
        payload=setup.payload,
        f_tool=setup.f_tool,
        sample_rate=setup.sample_rate,
        step=setup.step,
        progress=not args.quiet,
        cylinder_inertia=setup.cylinder_inertia,
        held_axes=setup.held_axes,
        initial_pressures=setup.initial_pressures,
    )
    summary = f"wristdyn simulate {setup.source}\n{result.summary()}"
    print(summary)
    out = Path(args.out) if args.out else (setup.out if setup.out is not None else Path(DEFAULT_OUT))
    files = write_outputs(
        out,
        result,
        wrist,
        summary,
        hydraulics=setup.hydraulics,
        payload=setup.payload,
        html=not args.no_html,
        plots=not args.no_plots,
    )
    _print_files(out, files)
    return _health(result, args.strict)


class _Stopped(BaseException):
    """SIGTERM or SIGHUP arrived: unwind (closing the viewer) and exit cleanly.

    A BaseException, like KeyboardInterrupt, so that no ``except Exception`` on the way
    turns it into an error.
    """

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


@contextlib.contextmanager
def _stop_on_signals() -> Iterator[None]:
    """Turn SIGTERM and SIGHUP into an exception for the duration, so that ``with`` blocks clean up."""
    names = [n for n in ("SIGTERM", "SIGHUP") if hasattr(signal, n)]

    def handler(signum: int, frame: FrameType | None) -> None:
        for name in names:  # one clean shutdown: ignore repeats while unwinding
            signal.signal(getattr(signal, name), signal.SIG_IGN)
        raise _Stopped(signum)

    previous = {n: signal.signal(getattr(signal, n), handler) for n in names}
    try:
        yield
    finally:
        for name, old in previous.items():
            signal.signal(getattr(signal, name), old)


def _cmd_view(args: argparse.Namespace) -> int:
    from ..viz import WristViewer

    stopped = "finished"
    with _stop_on_signals():
        try:
            with WristViewer(load(args.urdf), open_browser=args.open, host=args.host) as viewer:
                until = f"for {args.duration:g} s" if args.duration is not None else "until stopped"
                print(f"meshcat viewer at {viewer.url}  (running {until}; Ctrl-C to stop)", flush=True)
                deadline = None if args.duration is None else time.monotonic() + args.duration
                while True:
                    remaining = SWEEP_PERIOD if deadline is None else deadline - time.monotonic()
                    if remaining <= 0.05:
                        break
                    viewer.sweep(min(SWEEP_PERIOD, remaining))
        except KeyboardInterrupt:
            stopped = "stopped (Ctrl-C)"
        except _Stopped as exc:
            stopped = f"stopped ({exc})"
    print(f"wristdyn view: {stopped}; the meshcat server is shut down", file=sys.stderr)
    return EXIT_OK


def _cmd_check(args: argparse.Namespace) -> int:
    missing = [p for p in args.urdf if not Path(p).is_file()]
    if missing:
        raise UsageError("URDF", missing, "existing URDF files to check (no such file)")
    status = EXIT_OK
    for path in args.urdf:
        findings = check_urdf(path, wrist=args.wrist)
        errors = [f for f in findings if f.severity == "error"]
        warnings = [f for f in findings if f.severity == "warning"]
        verdict = "FAIL" if errors else "ok"
        print(f"{path}: {verdict} ({len(errors)} error(s), {len(warnings)} warning(s))")
        for f in findings:
            print(f"  {f}")
        if errors:
            status = EXIT_CHECK_FAILED
    return status


def benchmarks_directory() -> Path | None:
    """The benchmark scripts' folder of a source checkout (None in an installed copy: they are not packaged)."""
    from ..design.description import SOURCE_ROOT, source_checkout

    folder = SOURCE_ROOT / "benchmarks"
    return folder if source_checkout() and (folder / "run_all.py").is_file() else None


def _cmd_bench(args: argparse.Namespace) -> int:
    import runpy

    folder = benchmarks_directory()
    if folder is None:
        raise MissingDependencyError("benchmarks", "this is an installed copy", BENCHMARKS_HELP)
    script = folder / "run_all.py"
    sys.argv = [str(script), *(["--quick"] if args.quick else [])]
    runpy.run_path(str(script), run_name="__main__")
    return EXIT_OK


def _cmd_linearize(args: argparse.Namespace) -> int:
    import numpy as np

    from ..analysis.linearize import linearize
    from ..analysis.valves import centred_null, valve_limit
    from ..hydraulics.system import default_hydraulics

    wrist = load()
    q = np.radians(np.asarray(args.q, dtype=float))
    hydraulics = default_hydraulics().lossless() if args.lossless else None
    model = linearize(wrist, q, payload=args.payload, hydraulics=hydraulics)
    circuit = "lossless hydraulics" if args.lossless else "the default circuit"
    shown = ", ".join(f"{v:g}" for v in args.q)
    print(
        f"linear model of the default wrist at q = ({shown}) deg, payload {args.payload:g} kg, {circuit}: "
        f"{model.A.shape[0]} states, {model.B.shape[1]} inputs, {model.C.shape[0]} outputs"
    )
    print("equilibrium valve commands u0 [-]: " + "  ".join(f"{u:+.6f}" for u in model.u0))
    frequencies, damping = model.oscillatory_poles()
    print("oscillatory poles:   frequency [Hz]   damping [-]")
    for f, zeta in zip(frequencies.tolist(), damping.tolist(), strict=True):
        print(f"                     {f:14.3f}   {zeta:11.4f}")
    print("real poles [1/s]: " + "  ".join(f"{p:.4g}" for p in model.real_poles().tolist()))
    base = hydraulics if hydraulics is not None else default_hydraulics()
    loop = linearize(wrist, q, payload=args.payload, hydraulics=centred_null(base)).closed_loop()
    print(f"{loop.summary()} (zero-lapped valve nulls centred in their edge rounding)")
    print(f"valves: {valve_limit(wrist, q, payload=args.payload, hydraulics=base).sentence()}")
    return EXIT_OK


def _cmd_urdf(args: argparse.Namespace) -> int:
    from ..design import description

    return description.main([*(["--check"] if args.check else []), *(["--out", args.out] if args.out else [])])


def _number_argument(description: str, valid: Callable[[float], bool]) -> Callable[[str], float]:
    """An argparse ``type``: a finite float for which ``valid`` holds, else an error naming ``description``."""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            value = math.nan
        if not (math.isfinite(value) and valid(value)):
            raise argparse.ArgumentTypeError(f"{text!r} is not a finite {description}")
        return value

    return parse


_positive_seconds = _number_argument("time > 0 [s]", lambda v: v > 0.0)
_angle = _number_argument("angle [deg]", lambda v: True)
_payload = _number_argument("mass >= 0 [kg]", lambda v: v >= 0.0)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``wristdyn`` command."""
    parser = argparse.ArgumentParser(
        prog="wristdyn", description="Dynamics of a 3-DOF hydraulic robot wrist.", epilog=EXIT_CODES_HELP
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    demo = sub.add_parser(
        "demo", help="the main job: simulate the default wrist and write plots, HTML and CSV", epilog=EXIT_CODES_HELP
    )
    demo.add_argument("--out", default=DEFAULT_OUT, help="output folder (default: %(default)s)")
    demo.add_argument("--duration", type=_positive_seconds, default=None, help="simulated time [s] (default: 2.4)")
    demo.add_argument("--no-html", action="store_true", help="skip the HTML animation")
    demo.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    demo.add_argument("--quiet", action="store_true", help="no progress bar")
    demo.add_argument("--strict", action="store_true", help="exit 3 if the run is not healthy (WARNING lines)")
    demo.set_defaults(func=_cmd_demo)
    simulate = sub.add_parser(
        "simulate",
        help="simulate a set-up from a TOML or YAML file; writes the same outputs as demo",
        epilog=EXIT_CODES_HELP,
    )
    simulate.add_argument("config", help="TOML or YAML file (see wristdyn/cli/config.py for the schema)")
    simulate.add_argument(
        "--out", default=None, help=f"output folder (default: the file's simulation.out, else {DEFAULT_OUT})"
    )
    simulate.add_argument("--no-html", action="store_true", help="skip the HTML animation")
    simulate.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    simulate.add_argument("--quiet", action="store_true", help="no progress bar")
    simulate.add_argument("--strict", action="store_true", help="exit 3 if the run is not healthy (WARNING lines)")
    simulate.set_defaults(func=_cmd_simulate)
    view = sub.add_parser("view", help="live meshcat viewer with a scripted sweep through the workspace")
    view.add_argument("urdf", nargs="?", default=None, help="wrist URDF (default: the shipped wrist)")
    view.add_argument(
        "--duration", type=_positive_seconds, default=None, help="stop after this time [s] (default: run until Ctrl-C)"
    )
    view.add_argument(
        "--host",
        default="127.0.0.1",
        help="address the viewer's web page listens on (default: %(default)s, this machine only; 0.0.0.0: every "
        "interface)",
    )
    view.add_argument("--open", action="store_true", help="open a browser tab")
    view.set_defaults(func=_cmd_view)
    check = sub.add_parser("check", help="check URDF files for non-physical or malformed content")
    check.add_argument("urdf", nargs="+", help="URDF file(s)")
    check.add_argument("--wrist", action="store_true", help="also require the joints and frames of a wrist")
    check.set_defaults(func=_cmd_check)
    report = sub.add_parser("report", help="model report: masses, limits, geometry, M and G at a few poses")
    report.add_argument("urdf", nargs="?", default=None, help="wrist URDF (default: the shipped wrist)")
    report.set_defaults(func=_cmd_report)
    bench = sub.add_parser("bench", help="run the benchmarks and print their tables (source checkout only)")
    bench.add_argument("--quick", action="store_true", help="short runs (CI)")
    bench.set_defaults(func=_cmd_bench)
    linear = sub.add_parser(
        "linearize",
        help="linearise the default wrist at a pose: its poles, the closed loop's bandwidth and margins, the valves",
        epilog=EXIT_CODES_HELP,
    )
    linear.add_argument(
        "--q",
        nargs=3,
        type=_angle,
        default=[0.0, 0.0, 0.0],
        metavar=("ALPHA", "BETA", "GAMMA"),
        help="joint angles [deg] (default: 0 0 0)",
    )
    linear.add_argument("--payload", type=_payload, default=0.0, help="mass at the tool point [kg] (default: 0)")
    linear.add_argument("--lossless", action="store_true", help="lossless hydraulics (no friction, no leakage)")
    linear.set_defaults(func=_cmd_linearize)
    urdf = sub.add_parser(
        "urdf",
        help="regenerate urdf/hydraulic_wrist.urdf from the design (in a checkout), or write it to --out",
    )
    urdf.add_argument(
        "--check",
        action="store_true",
        help="exit 1 if the URDF is stale: the committed one and its README (checkout), the generated one (installed)",
    )
    urdf.add_argument("--out", default=None, help="write (or check) the URDF at this path instead")
    urdf.set_defaults(func=_cmd_urdf)
    add_design_commands(sub, EXIT_CODES_HELP)
    add_identify_commands(sub)
    return parser


def _version() -> str:
    from .. import __version__

    return __version__


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        status = int(args.func(args))
        sys.stdout.flush()  # a closed pipe shows here, not in the interpreter's final flush
        return status
    except WristdynError as exc:
        print(f"wristdyn: error: {exc}", file=sys.stderr)
        return EXIT_INVALID
    except BrokenPipeError:
        # The reader went away (`wristdyn report | head`): stop quietly. Python flushes stdout
        # at exit, which would fail again: point it at devnull first.
        devnull = os.open(os.devnull, os.O_WRONLY)
        with contextlib.suppress(Exception):
            os.dup2(devnull, sys.stdout.fileno())
        return EXIT_OK
    except KeyboardInterrupt:  # pragma: no cover - interactive
        print("wristdyn: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())

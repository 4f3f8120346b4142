"""The main job: the default wrist on the default maneuver, with every output a user looks at."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..analysis.linearize import linearize
from ..analysis.modal import modal_analysis
from ..analysis.valves import FAST_FACTOR, centred_null, valve_limit
from ..hydraulics.system import HydraulicParameters, default_hydraulics
from ..model.wrist import Wrist, load
from ..sim.result import SimResult
from ..sim.simulation import simulate
from ..trajectory import Waypoints

DEMO_PAYLOAD = 10.0
"""Payload of the demo [kg]: a small gripper with a held part."""


def default_maneuver() -> Waypoints:
    """The demo's three-axis maneuver: hold, move out, move across, return (minimum-jerk segments).

    Returns:
        Joint-space waypoints over 2.4 s [rad].
    """
    deg = math.pi / 180.0
    times = np.array([0.0, 0.15, 0.85, 1.0, 1.7, 1.85, 2.4])
    points = (
        np.array(
            [
                [0.0, 0.0, 0.0],
                [0.0, 0.0, 0.0],
                [25.0, -18.0, 90.0],
                [25.0, -18.0, 90.0],
                [-20.0, 15.0, -45.0],
                [-20.0, 15.0, -45.0],
                [-20.0, 15.0, -45.0],
            ]
        )
        * deg
    )
    return Waypoints(times, points)


@dataclass(frozen=True)
class DemoOutputs:
    """What the demo wrote.

    Attributes:
        out_dir: The output folder.
        result: The simulation result.
        summary: The printed summary text.
        files: Every file written.
    """

    out_dir: Path
    result: SimResult
    summary: str
    files: tuple[Path, ...]


def run_demo(
    out_dir: str | Path = "wristdyn-out",
    *,
    wrist: Wrist | None = None,
    hydraulics: HydraulicParameters | None = None,
    duration: float | None = None,
    payload: float = DEMO_PAYLOAD,
    html: bool = True,
    plots: bool = True,
    progress: bool | None = None,
) -> DemoOutputs:
    """Simulate the default wrist on the default maneuver and write the outputs.

    Writes ``summary.txt``, ``simulation.csv``, the PNG plots and ``animation.html``
    (self-contained, opens offline) into ``out_dir``.

    Args:
        out_dir: Output folder (created).
        wrist: The wrist (default: the shipped one).
        hydraulics: Circuit (default: :func:`default_hydraulics`).
        duration: Simulated time [s] (default: the maneuver's 2.4 s).
        payload: Mass at the tool point [kg].
        html: Write the HTML animation.
        plots: Write the PNG plots.
        progress: Progress bar on stderr.

    Returns:
        The outputs.
    """
    wrist = wrist if wrist is not None else load()
    hyd = hydraulics if hydraulics is not None else default_hydraulics()
    maneuver = default_maneuver()
    t_end = float(maneuver.times[-1]) if duration is None else duration
    out = Path(out_dir)
    from ..sim import entries

    # Compile (first run in a checkout) or load the engine first, so the wall time below is the simulation's.
    ready = sum(entries.warmup(("run",), wrist=wrist).values())
    result = simulate(wrist, maneuver, t_end, hydraulics=hyd, payload=payload, progress=progress)
    modes = modal_analysis(wrist, np.zeros(3), hyd, payload=payload)
    lines = [
        "wristdyn demo: default wrist, default maneuver (3 axes, minimum-jerk waypoints), "
        f"payload {payload:g} kg at the tool point",
        f"compiled engine ready in {ready:.1f} s (compiled on the first run in a checkout, then loaded from cache)",
        result.summary(),
        "hydraulic natural frequencies at q = 0 [Hz]: "
        + ", ".join(f"{n} {f:.1f}" for n, f in zip(("pitch", "swing", "roll"), modes.frequencies, strict=True)),
        *loop_lines(wrist, np.zeros(3), payload, hyd),
    ]
    summary = "\n".join(lines)
    files = write_outputs(out, result, wrist, summary, hydraulics=hyd, payload=payload, html=html, plots=plots)
    return DemoOutputs(out, result, summary, files)


def loop_lines(wrist: Wrist, q: np.ndarray, payload: float, hydraulics: HydraulicParameters) -> list[str]:
    """The summary's closed-loop lines: bandwidth and margins per axis, and whether the valves limit them.

    The linear model at q (zero-lapped valve nulls centred in their edge rounding:
    :func:`~wristdyn.analysis.valves.centred_null`) under the default PID, and
    :func:`~wristdyn.analysis.valves.valve_limit` against valves FAST_FACTOR times faster.

    Args:
        wrist: The wrist (without the payload).
        q: The pose [rad].
        payload: Mass at the tool point [kg].
        hydraulics: The circuit.
    """
    loop = linearize(wrist, q, payload=payload, hydraulics=centred_null(hydraulics)).closed_loop()
    valves = valve_limit(wrist, q, payload=payload, hydraulics=hydraulics, factors=(1.0, FAST_FACTOR))
    pose = ", ".join(f"{v:g}" for v in np.degrees(q))
    return [f"linear {loop.summary()} (at q = ({pose}) deg, {payload:g} kg)", f"valves: {valves.sentence()}"]


def write_outputs(
    out_dir: str | Path,
    result: SimResult,
    wrist: Wrist,
    summary: str,
    *,
    hydraulics: HydraulicParameters,
    payload: float = 0.0,
    html: bool = True,
    plots: bool = True,
) -> tuple[Path, ...]:
    """Write a run's outputs: ``summary.txt``, ``simulation.csv``, the PNG plots, ``animation.html``.

    The one writer of ``wristdyn demo`` and ``wristdyn simulate``.

    Args:
        out_dir: Output folder (created).
        result: The simulation result.
        wrist: The wrist simulated (without the payload).
        summary: The text of ``summary.txt``.
        hydraulics: The circuit simulated.
        payload: Mass at the tool point [kg], drawn in the animation.
        html: Write the HTML animation (self-contained, opens offline).
        plots: Write the PNG plots.

    Returns:
        Every file written.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files = [out / "summary.txt", result.to_csv(out / "simulation.csv")]
    (out / "summary.txt").write_text(summary + "\n")
    if plots:
        from ..viz.plots import save_report_plots

        files += save_report_plots(result, wrist, out, hydraulics=hydraulics)
    if html:
        from ..viz import export_html

        shown = wrist.with_payload(payload) if payload > 0.0 else wrist
        files.append(export_html(result, out / "animation.html", wrist=shown))
    return tuple(files)

"""Figures of a run and of the design curves (wristdyn.viz.plots, wristdyn.viz.design_plots, wristdyn.viz.figure)."""

from __future__ import annotations

import ast
import importlib
import math
import re
import subprocess
import sys
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("matplotlib")

from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.image import imread
from matplotlib.lines import Line2D

import wristdyn
from wristdyn.errors import InputShapeError, ParameterError, UsageError
from wristdyn.hydraulics import ServoValve, default_hydraulics
from wristdyn.model.paper import tool_position
from wristdyn.sim.result import SimResult
from wristdyn.trajectory import MinimumJerk
from wristdyn.viz import design_plots, figure, plots

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
UNIT = re.compile(r"\[[^\]]+\]|\([^)]+\)")
"""A unit in brackets or parentheses."""
N_SAMPLES = 120
RESIDUAL = 1.5
"""Energy the synthetic record's pump delivers beyond its terms [J]."""


# --- fixtures ------------------------------------------------------------------------
def synthetic_result(n: int = N_SAMPLES) -> SimResult:
    """A SimResult with distinct, smooth channels of the right shapes (no simulation).

    Every channel differs from every other one, so a plot that swapped two would
    be caught; the energy terms are chosen so the balance leaves RESIDUAL J.
    """
    t = np.linspace(0.0, 0.2, n)
    ramp = t / t[-1]
    q_ref = np.column_stack([0.2 * ramp, -0.15 * ramp, 0.6 * ramp])
    q = q_ref - np.column_stack([1e-3 * np.sin(9 * t), 2e-3 * np.sin(7 * t), 4e-3 * np.sin(5 * t)])
    s = np.column_stack([0.030 + 0.01 * ramp, 0.045 - 0.008 * ramp, q[:, 2]])
    pressures = {"supply": 16.0e6 + 1e4 * np.sin(30 * t)}
    for k, node in enumerate(("pitch", "swing", "motor")):
        pressures[f"{node}_a"] = (5.0 + k + np.sin(10 * t + k)) * 1e6
        pressures[f"{node}_b"] = (9.0 - k + np.cos(10 * t + k)) * 1e6
    flows = {"pump": 2e-4 * (1.0 + np.sin(20 * t) ** 2), "relief": 1e-6 * ramp}
    for k, node in enumerate(("pitch", "swing", "motor")):
        flows[f"{node}_a"] = (1.0 + k) * 1e-4 * np.sin(15 * t)
        flows[f"{node}_b"] = -(0.7 + k) * 1e-4 * np.sin(15 * t)
    terms = {
        "throttling_loss": 80.0,
        "return_line_loss": 3.0,
        "relief_loss": 0.2,
        "leakage_loss": 0.9,
        "friction_loss": 1.7,
        "end_stop_loss": 0.05,
        "compression_energy": -0.3,
        "external_work": 2.0,
    }
    energy = {k: v * ramp for k, v in terms.items()}
    # State functions with non-zero initial values: only their change counts.
    energy["kinetic"] = 0.4 + 0.1 * np.sin(np.pi * ramp)
    energy["potential"] = 5.0 + 2.5 * ramp
    energy["end_stop_springs"] = np.full(n, 0.01)
    energy["accumulator"] = 7.0 - 0.5 * ramp
    accounted = sum(terms[k] for k in terms if k != "external_work") - terms["external_work"] + 2.5 - 0.5
    energy["pump_energy"] = (accounted + RESIDUAL) * ramp
    return SimResult(
        t=t,
        q=q,
        qd=np.gradient(q, t, axis=0),
        q_ref=q_ref,
        s=s,
        sd=np.gradient(s, t, axis=0),
        pressures=pressures,
        spool=np.column_stack([0.3 * np.sin(11 * t), -0.2 * np.sin(13 * t), 0.05 * np.sin(17 * t)]),
        command=np.column_stack([0.31 * np.sin(11 * t), -0.21 * np.sin(13 * t), 0.051 * np.sin(17 * t)]),
        actuator_force=np.column_stack([400.0 + 50 * np.sin(8 * t), -120.0 + 30 * np.cos(8 * t), 0.4 * np.sin(6 * t)]),
        flows=flows,
        energy=energy,
        volume={},
        cavitation_events={},
        min_pressure={},
        step=5e-5,
        control_period=1e-3,
        info={"payload": 2.0},
    )


@pytest.fixture(scope="module")
def result() -> SimResult:
    """The synthetic record."""
    return synthetic_result()


@pytest.fixture(scope="module")
def hydraulics():
    """The default circuit."""
    return default_hydraulics()


def lines_by_gid(fig: Figure) -> dict[str, Line2D]:
    """Every line of the figure that carries a gid, by gid (gids must be unique)."""
    found: dict[str, Line2D] = {}
    for ax in fig.axes:
        for line in ax.get_lines():
            gid = line.get_gid()
            if gid is not None:
                assert gid not in found, f"duplicate gid {gid!r}"
                found[gid] = line
    return found


def ydata(fig: Figure, gid: str) -> np.ndarray:
    return np.asarray(lines_by_gid(fig)[gid].get_ydata(), dtype=float)


def xdata(fig: Figure, gid: str) -> np.ndarray:
    return np.asarray(lines_by_gid(fig)[gid].get_xdata(), dtype=float)


BUILDERS: dict[str, Callable[..., Figure]] = {
    "tracking": lambda r, w, h: plots.plot_tracking(r),
    "actuators": lambda r, w, h: plots.plot_actuators(r, w),
    "pressures": lambda r, w, h: plots.plot_pressures(r, h),
    "flows": lambda r, w, h: plots.plot_flows(r),
    "power": lambda r, w, h: plots.plot_power(r),
    "workspace": lambda r, w, h: design_plots.plot_workspace(w, n=9),
    "linkage": lambda r, w, h: design_plots.plot_linkage_curves(w, h, payload=2.0, n=9),
}


@pytest.fixture(scope="module")
def figures(result, wrist, hydraulics) -> dict[str, Figure]:
    """Every figure of the module, built once from the synthetic record and the shipped wrist."""
    return {name: build(result, wrist, hydraulics) for name, build in BUILDERS.items()}


@pytest.fixture(scope="module")
def report(tmp_path_factory, wrist, hydraulics) -> tuple[Path, list[Path]]:
    """save_report_plots of the synthetic record into a fresh folder (PNG)."""
    out = tmp_path_factory.mktemp("report") / "plots"
    return out, plots.save_report_plots(synthetic_result(), wrist, out, hydraulics=hydraulics)


# --- every figure ---------------------------------------------------------------------
@pytest.mark.parametrize("name", list(BUILDERS))
def test_figure_axes_have_unit_labels_and_titles(figures, name):
    """Every axes has an x and y (and z) label with a unit in brackets or parentheses, and a title."""
    fig = figures[name]
    assert isinstance(fig, Figure)
    assert fig.axes, "no axes"
    assert fig.get_suptitle().strip()
    for ax in fig.axes:
        labels = [ax.get_xlabel(), ax.get_ylabel()]
        if hasattr(ax, "get_zlabel"):
            labels.append(ax.get_zlabel())
        for label in labels:
            assert label.strip(), f"{name}: empty axis label on {ax.get_title()!r}"
            assert UNIT.search(label), f"{name}: no unit in {label!r}"
        assert ax.get_title().strip(), f"{name}: axes without a title"


@pytest.mark.parametrize("name", list(BUILDERS))
def test_figure_data_lines_are_labelled_and_in_a_legend(figures, name):
    """Every data line has a label, and axes with more than one labelled artist show all of them in a legend."""
    fig = figures[name]
    for ax in fig.axes:
        for line in ax.get_lines():
            if line.get_gid() is not None:
                assert not line.get_label().startswith("_"), f"{name}: unlabelled data line {line.get_gid()}"
        _, labels = ax.get_legend_handles_labels()
        if len(labels) > 1:
            legend = ax.get_legend()
            assert legend is not None, f"{name}: {ax.get_title()!r} has {len(labels)} labelled artists, no legend"
            assert [t.get_text() for t in legend.get_texts()] == labels


def test_axis_colours_are_the_same_in_every_figure(figures):
    """The pitch, swing and roll lines have their axis's colour in every figure."""
    gids = {
        "pitch": [("tracking", "q_pitch"), ("actuators", "stroke_pitch"), ("pressures", "p_pitch_a"),
                  ("flows", "flow_pitch_b"), ("linkage", "moment_arm_pitch")],
        "swing": [("tracking", "error_swing"), ("actuators", "force_swing"), ("pressures", "p_swing_b"),
                  ("flows", "flow_swing_a"), ("linkage", "frequency_swing")],
        "roll": [("tracking", "q_roll"), ("actuators", "spool_roll"), ("pressures", "p_motor_a"),
                 ("flows", "flow_motor_b")],
    }  # fmt: skip
    from matplotlib.colors import to_rgba

    for axis, places in gids.items():
        for fig_name, gid in places:
            colour = lines_by_gid(figures[fig_name])[gid].get_color()
            assert to_rgba(colour) == to_rgba(figure.AXIS_COLOURS[axis]), (fig_name, gid)
    assert len({to_rgba(c) for c in figure.AXIS_COLOURS.values()}) == 3


# --- data ------------------------------------------------------------------------------
def test_tracking_lines_equal_the_record(result, figures):
    """Angles and references are the record in degrees; the error is q_ref − q in mrad (or deg)."""
    fig = figures["tracking"]
    for i, name in enumerate(figure.AXIS_NAMES):
        np.testing.assert_array_equal(xdata(fig, f"q_{name}"), result.t)
        np.testing.assert_allclose(ydata(fig, f"q_{name}"), np.degrees(result.q[:, i]), rtol=1e-14)
        np.testing.assert_allclose(ydata(fig, f"q_ref_{name}"), np.degrees(result.q_ref[:, i]), rtol=1e-14)
        np.testing.assert_allclose(ydata(fig, f"error_{name}"), 1e3 * (result.q_ref[:, i] - result.q[:, i]))
    in_deg = plots.plot_tracking(result, error_unit="deg")
    np.testing.assert_allclose(ydata(in_deg, "error_roll"), np.degrees(result.q_ref[:, 2] - result.q[:, 2]))
    assert "[deg]" in lines_by_gid(in_deg)["error_roll"].axes.get_ylabel()
    with pytest.raises(UsageError, match="error_unit = 'rad'"):
        plots.plot_tracking(result, error_unit="rad")


def test_actuator_lines_equal_the_record(result, wrist, figures):
    """Strokes in mm, motor angle in deg, command and spool as recorded, forces in kN and torque in N.m."""
    fig = figures["actuators"]
    np.testing.assert_allclose(ydata(fig, "stroke_pitch"), 1e3 * result.s[:, 0])
    np.testing.assert_allclose(ydata(fig, "stroke_swing"), 1e3 * result.s[:, 1])
    np.testing.assert_allclose(ydata(fig, "stroke_roll"), np.degrees(result.s[:, 2]))
    for i, name in enumerate(figure.AXIS_NAMES):
        np.testing.assert_array_equal(ydata(fig, f"command_{name}"), result.command[:, i])
        np.testing.assert_array_equal(ydata(fig, f"spool_{name}"), result.spool[:, i])
    np.testing.assert_allclose(ydata(fig, "force_pitch"), 1e-3 * result.actuator_force[:, 0])
    np.testing.assert_allclose(ydata(fig, "force_swing"), 1e-3 * result.actuator_force[:, 1])
    np.testing.assert_array_equal(ydata(fig, "force_roll"), result.actuator_force[:, 2])
    # The end stops of the wrist's pitch cylinder are drawn at 0 and S.
    ax = lines_by_gid(fig)["stroke_pitch"].axes
    levels = sorted(float(line.get_ydata()[0]) for line in ax.get_lines() if line.get_gid() is None)
    np.testing.assert_allclose(levels, [0.0, 1e3 * wrist.linkage.pitch.stroke_max])
    assert "[kN]" in lines_by_gid(fig)["force_pitch"].axes.get_ylabel()
    assert "[N.m]" in lines_by_gid(fig)["force_roll"].axes.get_ylabel()


def test_pressure_lines_equal_the_record_with_reference_lines(result, hydraulics, figures):
    """Pressures are the record in MPa; tank and supply settings come from hydraulics, else from info, else none."""
    fig = figures["pressures"]
    np.testing.assert_allclose(ydata(fig, "p_supply"), result.pressures["supply"] / 1e6)
    for node in ("pitch", "swing", "motor"):
        for port in ("a", "b"):
            np.testing.assert_allclose(ydata(fig, f"p_{node}_{port}"), result.pressures[f"{node}_{port}"] / 1e6)
    levels = {gid: float(line.get_ydata()[0]) for gid, line in lines_by_gid(fig).items() if gid.startswith("ref_")}
    sup = hydraulics.supply
    expected = {"ref_relief_supply": sup.relief_pressure / 1e6}
    for panel in ("supply", "pitch", "swing", "roll"):
        expected[f"ref_supply_{panel}"] = sup.compensator_pressure / 1e6
        expected[f"ref_tank_{panel}"] = sup.tank_pressure / 1e6
    assert levels == pytest.approx(expected)
    # Each reference line sits on its own panel (the supply panel holds the relief line).
    lines = lines_by_gid(fig)
    assert lines["ref_relief_supply"].axes is lines["p_supply"].axes
    assert lines["ref_tank_swing"].axes is lines["p_swing_a"].axes
    bare = plots.plot_pressures(result)
    assert not [g for g in lines_by_gid(bare) if g.startswith("ref_")]
    assert "reference lines omitted" in bare.get_suptitle()
    from_info = plots.plot_pressures(replace(result, info={"tank_pressure": 0.5e6, "supply_pressure": 14e6}))
    levels = {g: float(ln.get_ydata()[0]) for g, ln in lines_by_gid(from_info).items() if g.startswith("ref_")}
    assert levels["ref_tank_roll"] == pytest.approx(0.5) and levels["ref_supply_pitch"] == pytest.approx(14.0)
    assert "ref_relief_supply" not in levels


def test_flow_lines_equal_the_record_in_litre_per_minute(result, figures):
    """Pump, relief and port flows are the record × 60000 [L/min]."""
    fig = figures["flows"]
    for key in ("pump", "relief", "pitch_a", "pitch_b", "swing_a", "swing_b", "motor_a", "motor_b"):
        np.testing.assert_allclose(ydata(fig, f"flow_{key}"), 6e4 * result.flows[key], rtol=1e-14)
    for ax in fig.axes:
        assert "[L/min]" in ax.get_ylabel()


def test_power_terms_and_bars_equal_the_energy_balance(result, figures):
    """The stack's terms and the bars are energy_balance()'s entries; the top of the stack is their sum."""
    balance = result.energy_balance()
    assert balance["residual"] == pytest.approx(RESIDUAL)
    terms = plots.energy_terms(result)
    expected = {
        "throttling_loss": balance["throttling_loss"],
        "compression_energy": balance["compression_energy"],
        "kinetic": balance["delta_kinetic"],
        "potential": balance["delta_potential"],
        "accumulator": balance["delta_accumulator"],
        "end_stop_springs": balance["delta_end_stop_springs"],
        "external_work": -balance["external_work"],
        "pump_energy": balance["pump"],
    }
    for key, value in expected.items():
        assert terms[key][-1] == pytest.approx(value, abs=1e-12), key
    stacked = sum(v for k, v in terms.items() if k != "pump_energy")
    assert stacked[-1] == pytest.approx(balance["accounted"])
    fig = figures["power"]
    np.testing.assert_allclose(ydata(fig, "energy_accounted"), stacked, atol=1e-12)
    np.testing.assert_array_equal(ydata(fig, "energy_pump"), result.energy["pump_energy"])
    bar_axes = next(ax for ax in fig.axes if ax.get_xscale() == "symlog")
    widths = [patch.get_width() for patch in bar_axes.patches]
    order = [k for k, *_ in plots._ENERGY_TERMS]
    np.testing.assert_allclose(widths, [balance["pump"], *(terms[k][-1] for k in order), balance["residual"]])
    assert f"residual {balance['residual']:.3g} J" in fig.get_suptitle()


def test_power_plot_has_no_negative_zero(result):
    """Zero external work is shown as 0 J, not −0 J."""
    energy = dict(result.energy, external_work=np.zeros_like(result.t))
    fig = plots.plot_power(replace(result, energy=energy))
    texts = [t.get_text() for ax in fig.axes for t in ax.texts]
    assert "0 J" in texts and "-0 J" not in texts


# --- design figures ----------------------------------------------------------------------
def test_workspace_is_the_tool_point_over_the_joint_limits(wrist, figures):
    """The grid is wrist.tool_position (= eq. 2) over the limits; the boundary line runs along the limits in mm."""
    a, b, points = design_plots.workspace_grid(wrist, 9)
    g = wrist.geometry
    assert a.min() == g.alpha_min and a.max() == g.alpha_max and b.min() == g.beta_min and b.max() == g.beta_max
    np.testing.assert_allclose(points, tool_position(g.l0, a, b), atol=1e-12)
    fig = figures["workspace"]
    boundary = lines_by_gid(fig)["boundary_xy"]
    edge_alpha = np.concatenate([a[0, :], a[1:, -1], a[-1, -2::-1], a[-2::-1, 0]])
    edge_beta = np.concatenate([b[0, :], b[1:, -1], b[-1, -2::-1], b[-2::-1, 0]])
    expected = 1e3 * tool_position(g.l0, edge_alpha, edge_beta)
    np.testing.assert_allclose(boundary.get_xdata(), expected[:, 0], atol=1e-9)
    np.testing.assert_allclose(boundary.get_ydata(), expected[:, 1], atol=1e-9)
    z_line = lines_by_gid(fig)["boundary_yz"]
    np.testing.assert_allclose(z_line.get_ydata(), expected[:, 2], atol=1e-9)
    assert len(boundary.get_xdata()) == 4 * 9 - 3  # closed: the start repeated at the end
    with pytest.raises(ParameterError):
        design_plots.plot_workspace(wrist, n=1)


def test_linkage_moment_arm_line_equals_the_linkage(wrist, hydraulics, figures):
    """The moment-arm lines are linkage.moment_arm × 1000 over strokes [0, S] in mm; f_n is natural_frequencies."""
    fig = figures["linkage"]
    for name in ("pitch", "swing"):
        link = getattr(wrist.linkage, name)
        x_mm = xdata(fig, f"moment_arm_{name}")
        assert x_mm[0] == 0.0 and x_mm[-1] == pytest.approx(1e3 * link.stroke_max)
        np.testing.assert_allclose(ydata(fig, f"moment_arm_{name}"), 1e3 * link.moment_arm(x_mm / 1e3), rtol=1e-12)
        np.testing.assert_allclose(ydata(fig, f"angle_{name}"), np.degrees(link.angle(x_mm / 1e3)), rtol=1e-12)
    # One frequency point: pitch stroke at 3/8 of S, swing at mid, payload 2 kg.
    x_mm = xdata(fig, "frequency_pitch")
    s = np.array([x_mm[3] / 1e3, 0.5 * wrist.linkage.swing.stroke_max, 0.0])
    f_n = wristdyn.natural_frequencies(wrist, wrist.joint_from_actuator(s), hydraulics, payload=2.0)[0]
    assert ydata(fig, "frequency_pitch")[3] == pytest.approx(f_n, rel=1e-12)
    bandwidth = ydata(fig, "valve_bandwidth_pitch")
    assert bandwidth[0] == pytest.approx(hydraulics.pitch_valve.bandwidth)
    assert ydata(fig, "bandwidth_rule_pitch")[0] == pytest.approx(hydraulics.pitch_valve.bandwidth / 3.0)


def test_linkage_curves_draw_one_bandwidth_line_per_distinct_valve(wrist):
    """Two servo valves of different bandwidth give two bandwidth lines; equal ones share one."""
    hyd = replace(default_hydraulics(), swing_valve=ServoValve(bandwidth=90.0))
    fig = design_plots.plot_linkage_curves(wrist, hyd, n=3)
    lines = lines_by_gid(fig)
    assert float(lines["valve_bandwidth_pitch"].get_ydata()[0]) == pytest.approx(60.0)
    assert float(lines["valve_bandwidth_swing"].get_ydata()[0]) == pytest.approx(90.0)
    same = lines_by_gid(design_plots.plot_linkage_curves(wrist, n=3))
    assert "valve_bandwidth_pitch" in same and "valve_bandwidth_swing" not in same
    assert "pitch, swing" in same["valve_bandwidth_pitch"].get_label()


# --- files ---------------------------------------------------------------------------------
def test_save_report_plots_writes_the_fixed_png_files(report):
    """Seven PNG files with the fixed names, each starting with the PNG signature."""
    out, paths = report
    assert [p.name for p in paths] == [
        "tracking.png", "actuators.png", "pressures.png", "flows.png", "power.png", "workspace.png", "linkage.png",
    ]  # fmt: skip
    for path in paths:
        assert path.parent == out
        assert path.stat().st_size > 10_000, path
        assert path.read_bytes()[:8] == PNG_SIGNATURE, path


def test_report_pngs_are_not_blank_and_sized_for_100_dpi(report):
    """Every image read back has pixel variance > 0 and the figure size × 100 dpi."""
    _, paths = report
    sizes = {"tracking": (800, 1200), "workspace": (1000, 1200), "linkage": (500, 1500)}
    for path in paths:
        image = imread(path)
        assert image.ndim == 3 and image.shape[2] in (3, 4)
        assert float(np.var(image[..., :3])) > 0.0, path
        # Not mostly blank: at least 3 % of the pixels differ from white.
        assert np.mean(np.any(image[..., :3] < 0.95, axis=-1)) > 0.03, path
        if path.stem in sizes:
            assert image.shape[:2] == sizes[path.stem], path


def test_single_figure_saves_pdf_and_refuses_unknown_suffixes(result, wrist, tmp_path):
    """A .pdf path gives a PDF file; an unknown suffix or format raises UsageError before writing."""
    target = tmp_path / "sub" / "power.pdf"
    fig = plots.plot_power(result, path=target)
    assert isinstance(fig, Figure)
    assert target.read_bytes()[:5] == b"%PDF-"
    with pytest.raises(UsageError, match=r"flows\.txt"):
        plots.plot_flows(result, path=tmp_path / "flows.txt")
    with pytest.raises(UsageError, match="formats"):
        plots.save_report_plots(result, None, tmp_path / "bad", formats=("png", "bmp"))
    with pytest.raises(UsageError, match="formats"):
        plots.save_report_plots(result, None, tmp_path / "bad", formats=())
    assert not (tmp_path / "flows.txt").exists() and not (tmp_path / "bad").exists()


def test_inconsistent_record_raises_input_shape_error(result):
    """A record whose arrays disagree with t raises InputShapeError, a missing channel UsageError."""
    with pytest.raises(InputShapeError):
        plots.plot_tracking(replace(result, q=result.q[:-1]))
    with pytest.raises(InputShapeError):
        plots.plot_actuators(replace(result, spool=result.spool[:, :2]))
    with pytest.raises(InputShapeError):
        plots.plot_flows(replace(result, flows=dict(result.flows, pump=result.flows["pump"][:-2])))
    with pytest.raises(UsageError, match="missing"):
        plots.plot_pressures(replace(result, pressures={"supply": result.pressures["supply"]}))


def test_figures_of_a_real_simulation(wrist, hydraulics):
    """A 0.05 s simulation plots with every channel equal to its record."""
    traj = MinimumJerk(np.zeros(3), np.radians([2.0, -1.0, 4.0]), 0.0, 0.05)
    run = wristdyn.simulate(wrist, traj, 0.05, payload=1.0)
    tracking = plots.plot_tracking(run)
    np.testing.assert_allclose(ydata(tracking, "q_pitch"), np.degrees(run.q[:, 0]), rtol=1e-14)
    pressures = plots.plot_pressures(run, hydraulics)
    np.testing.assert_allclose(ydata(pressures, "p_swing_b"), run.pressures["swing_b"] / 1e6)
    flows = plots.plot_flows(run)
    np.testing.assert_allclose(ydata(flows, "flow_pump"), 6e4 * run.flows["pump"])
    power = plots.plot_power(run)
    assert ydata(power, "energy_accounted")[-1] == pytest.approx(run.energy_balance()["accounted"], rel=1e-12)
    assert math.isfinite(run.energy_balance()["relative_residual"])
    actuators = plots.plot_actuators(run)
    np.testing.assert_array_equal(ydata(actuators, "spool_roll"), run.spool[:, 2])


# --- import ----------------------------------------------------------------------------------
FIGURE_MODULES = ("wristdyn.viz.plots", "wristdyn.viz.design_plots", "wristdyn.viz.figure")


@pytest.mark.parametrize("module", FIGURE_MODULES)
def test_missing_matplotlib_gives_an_install_hint(monkeypatch, module):
    """Without matplotlib, importing any figure module of wristdyn.viz raises ImportError naming the pip install."""
    for name in ("matplotlib", "matplotlib.axes", "matplotlib.figure", "mpl_toolkits", "mpl_toolkits.mplot3d",
                 "mpl_toolkits.mplot3d.axes3d"):  # fmt: skip
        monkeypatch.setitem(sys.modules, name, None)
    for name in FIGURE_MODULES:
        monkeypatch.delitem(sys.modules, name)
    with pytest.raises(ImportError, match=r"pip install .*wristdyn\[plot\]"):
        importlib.import_module(module)


def test_figures_load_matplotlib_on_first_use():
    """`import wristdyn.viz` loads no matplotlib; its figure names are the plots modules' functions, loaded on use."""
    code = (
        "import sys, wristdyn.viz as viz\n"
        "before = 'matplotlib' in sys.modules\n"
        "from wristdyn.viz import design_plots, plots\n"
        "same = viz.plot_tracking is plots.plot_tracking and viz.plot_workspace is design_plots.plot_workspace\n"
        "try:\n"
        "    viz.no_such_figure\n"
        "except AttributeError:\n"
        "    missing = True\n"
        "print(before, 'matplotlib' in sys.modules, same, missing)\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300, check=False)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.split() == ["False", "True", "True", "True"]


def test_plotting_does_not_use_pyplot():
    """The figure modules import no pyplot and select no backend: their figures carry no global state."""
    imported = set()
    for module in (plots, design_plots, figure):
        imported |= _imports_without_backend(Path(module.__file__).read_text())
    assert "matplotlib.figure.Figure" in imported
    assert not [m for m in imported if "pyplot" in m], imported


def _imports_without_backend(source: str) -> set[str]:
    """The modules and names a source imports; fails if it selects a matplotlib backend."""
    tree = ast.parse(source)
    imported = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            imported.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            imported.add(node.module)
            imported.update(f"{node.module}.{alias.name}" for alias in node.names)
        elif isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute):
            assert node.func.attr not in ("use", "switch_backend"), "the module selects a backend"
    return imported


def test_axes_type_is_matplotlib_axes(figures):
    """Every axes is a matplotlib Axes (the figures are plain Figure objects, not pyplot-managed)."""
    for fig in figures.values():
        assert all(isinstance(ax, Axes) for ax in fig.axes)
        assert fig.canvas.manager is None

"""Figures of the linear model (wristdyn.viz.linear_plots): Bode plots, pole maps, maps over the workspace.

Each figure renders to a PNG, labels its axes with units, draws the numbers it claims (the
frequency response, the poles, the dataset's values and statuses), and refuses bad input with
the project's errors; the same for the discrete closed loop (z-plane, unit circle). The Bode
plot of a valve-controlled axis shows an integrator: −20 dB per decade and −90° at low
frequency; that of the closed loop under the PI tracks: 0 dB at low frequency.
"""

from __future__ import annotations

import importlib
import math
import re
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

pytest.importorskip("matplotlib")

from matplotlib.image import imread
from matplotlib.lines import Line2D

import wristdyn
from wristdyn.analysis.maps import NO_EQUILIBRIUM, OK, OUTSIDE_WORKSPACE, linear_maps
from wristdyn.errors import ArgumentTypeError, InputShapeError, ParameterError, UnknownNameError, UsageError
from wristdyn.viz import linear_plots
from wristdyn.viz.linear_plots import CLOSED_MAP_VARIABLES, NOT_FINITE, plot_bode, plot_linear_maps, plot_pole_map

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
UNIT = re.compile(r"\[[^\]]+\]")
"""A unit in brackets."""


@pytest.fixture(scope="module")
def model(wrist: wristdyn.Wrist) -> wristdyn.LinearModel:
    """The default wrist with 10 kg at q = 0."""
    return wristdyn.linearize(wrist, np.zeros(3), payload=10.0)


@pytest.fixture(scope="module")
def loop(model: wristdyn.LinearModel) -> wristdyn.ClosedLoopModel:
    """That model's discrete closed loop under the default PID (1 kHz)."""
    return model.closed_loop()


@pytest.fixture(scope="module")
def maps(wrist: wristdyn.Wrist) -> xr.Dataset:
    """A 3 × 2 × 2 map with a pose outside the limits (α = 0.7 rad) and a load the supply cannot hold (1 t)."""
    return linear_maps(wrist, alpha=[0.0, 0.5, 0.7], beta=[-0.2, 0.4], payload=[0.0, 1000.0])


def lines(fig, gid: str) -> list[Line2D]:
    """The lines of a figure (its axes and their insets) with this gid."""
    axes = [*fig.axes, *(child for ax in fig.axes for child in ax.child_axes)]
    return [line for ax in axes for line in ax.get_lines() if line.get_gid() == gid]


def check_png(fig, path: Path) -> None:
    """The figure was written to path as a PNG of its size at 100 dpi."""
    assert path.read_bytes()[:8] == PNG_SIGNATURE
    image = imread(path)
    width, height = fig.get_size_inches() * 100
    assert image.shape[:2] == (round(height), round(width))


def test_bode_renders_labelled_axes_and_the_frequency_response(model, tmp_path: Path) -> None:
    """PNG written; a unit on every y label; each line is 20·log10|G| or the unwrapped phase of its pair."""
    f = np.logspace(-1, 2, 60)
    fig = plot_bode(model, f=f, path=tmp_path / "bode.png", dpi=100)
    check_png(fig, tmp_path / "bode.png")
    assert len(fig.axes) == 6
    for ax in fig.axes:
        assert UNIT.search(ax.get_ylabel()), ax.get_ylabel()
    assert {ax.get_xlabel() for ax in fig.axes[3:]} == {"frequency [Hz]"}
    response = model.frequency_response(f)
    for j, source in enumerate(("u_pitch", "u_swing", "u_roll")):
        for i, output in enumerate(("alpha", "beta", "gamma")):
            (mag,) = lines(fig, f"magnitude_{output}_{source}")
            (phase,) = lines(fig, f"phase_{output}_{source}")
            np.testing.assert_allclose(mag.get_xdata(), f)
            np.testing.assert_allclose(mag.get_ydata(), 20 * np.log10(np.abs(response[i, j])), rtol=1e-12)
            wrapped = np.radians(phase.get_ydata())
            np.testing.assert_allclose(np.exp(1j * wrapped), np.exp(1j * np.angle(response[i, j])), atol=1e-9)


def test_bode_of_a_valve_controlled_axis_is_an_integrator_at_low_frequency(model) -> None:
    """α/u_pitch and β/u_swing fall 20 dB per decade (±3) from 0.1 to 1 Hz with a phase of −90° (±10°) at 0.1 Hz."""
    fig = plot_bode(model, f=[0.1, 1.0])
    for output, source in (("alpha", "u_pitch"), ("beta", "u_swing")):
        (mag,) = lines(fig, f"magnitude_{output}_{source}")
        (phase,) = lines(fig, f"phase_{output}_{source}")
        slope = mag.get_ydata()[1] - mag.get_ydata()[0]
        assert -23.0 < slope < -17.0, (output, slope)
        assert abs(((phase.get_ydata()[0] + 180.0) % 360.0 - 180.0) + 90.0) < 10.0


def test_bode_selects_inputs_and_outputs_by_name(model) -> None:
    """inputs=['f_tool_z'], outputs=['p_pitch_a', 'alpha']: one column, its two lines, units in the legend."""
    fig = plot_bode(model, inputs=["f_tool_z"], outputs=["p_pitch_a", "alpha"], f=[1.0, 10.0])
    assert len(fig.axes) == 2
    assert lines(fig, "magnitude_p_pitch_a_f_tool_z") and lines(fig, "phase_alpha_f_tool_z")
    labels = [line.get_label() for line in fig.axes[0].get_lines()]
    assert labels == ["p_pitch_a [Pa]", "alpha [rad]"]
    assert fig.axes[0].get_title() == "from f_tool_z [N]"


@pytest.mark.parametrize(
    ("kwargs", "error"),
    [
        ({"inputs": ["u_yaw"]}, UnknownNameError),
        ({"outputs": ["delta"]}, UnknownNameError),
        ({"inputs": []}, UsageError),
        ({"inputs": "u_pitch"}, ArgumentTypeError),
        ({"f": [-1.0, 2.0]}, ParameterError),
        ({"f": [1.0]}, InputShapeError),
        ({"f": "10 Hz"}, ArgumentTypeError),
        ({"path": "bode.jpg"}, UsageError),
    ],
)
def test_bode_refuses_bad_input(model, kwargs: dict, error: type) -> None:
    """Unknown names, an empty or bare-string name list, bad frequencies and a bad suffix raise the project's errors."""
    with pytest.raises(error):
        plot_bode(model, **kwargs)


def test_figures_refuse_anything_but_a_linear_model() -> None:
    """plot_bode and plot_pole_map raise ArgumentTypeError for a matrix in place of a model."""
    for plot in (plot_bode, plot_pole_map):
        with pytest.raises(ArgumentTypeError, match="model"):
            plot(np.eye(3))


def test_pole_map_draws_every_pole_and_the_damping_lines(model, tmp_path: Path) -> None:
    """PNG written; the 'poles' line holds A's eigenvalues; a ray per damping ratio at its angle; symlog axes."""
    fig = plot_pole_map(model, damping=(0.2, 0.6), path=tmp_path / "poles.png")
    check_png(fig, tmp_path / "poles.png")
    (poles,) = lines(fig, "poles")
    drawn = np.sort_complex(poles.get_xdata() + 1j * poles.get_ydata())
    np.testing.assert_allclose(drawn, np.sort_complex(np.linalg.eigvals(model.A)), rtol=1e-9, atol=1e-9)
    for zeta in (0.2, 0.6):
        rays = lines(fig, f"damping_{zeta:g}")
        assert len(rays) == 2
        x, y = rays[0].get_xdata()[1:], rays[0].get_ydata()[1:]
        np.testing.assert_allclose(-x / np.hypot(x, y), zeta, rtol=1e-12)
    ax = fig.axes[0]
    assert ax.get_xscale() == "symlog" and ax.get_yscale() == "symlog"
    assert UNIT.search(ax.get_xlabel()) and UNIT.search(ax.get_ylabel())
    texts = [t.get_text() for t in ax.texts]
    assert "60.0 Hz, ζ = 0.700" in texts, texts  # the servo valves' spool mode


def test_pole_map_refuses_damping_outside_zero_to_one(model) -> None:
    """A damping ratio of 1 or below 0 has no ray in the s-plane: UsageError."""
    for bad in ((1.0,), (-0.1, 0.5)):
        with pytest.raises(UsageError, match="damping"):
            plot_pole_map(model, damping=bad)


def test_linear_maps_figure_draws_the_values_and_marks_the_statuses(maps, tmp_path: Path) -> None:
    """A panel per variable (per axis) and payload, each mesh the dataset's values; markers where status is not ok."""
    fig = plot_linear_maps(maps, variables=["least_damped_frequency", "u0"], path=tmp_path / "maps.png")
    check_png(fig, tmp_path / "maps.png")
    panels = [ax for ax in fig.axes if ax.collections and ax.get_label() != "<colorbar>"]
    assert len(panels) == (1 + 3) * 2
    meshes = {c.get_gid(): c for ax in panels for c in ax.collections}
    for m in (0.0, 1000.0):
        expected = maps["least_damped_frequency"].sel(payload=m).values
        drawn = np.ma.filled(meshes[f"map_least_damped_frequency__{m:g}"].get_array(), np.nan).reshape(expected.shape)
        np.testing.assert_array_equal(drawn, expected)
        drawn_u0 = np.ma.filled(meshes[f"map_u0_swing_{m:g}"].get_array(), np.nan).reshape(expected.shape)
        np.testing.assert_array_equal(drawn_u0, maps["u0"].sel(payload=m, axis="swing").values)
    status = maps["status"].values.astype(str)
    outside = np.char.startswith(status, OUTSIDE_WORKSPACE)
    heavy = np.char.startswith(status, NO_EQUILIBRIUM)
    assert outside.any() and heavy.any() and (status == OK).any()
    marked_outside = sum(len(line.get_xdata()) for line in lines(fig, "status_outside_workspace"))
    marked_heavy = sum(len(line.get_xdata()) for line in lines(fig, "status_no_equilibrium"))
    assert marked_outside == 4 * outside.sum() and marked_heavy == 4 * heavy.sum()  # 4 rows of panels
    for ax in panels:
        assert ax.get_xlabel() == "β [deg]" and ax.get_ylabel() == "α [deg]"
    legend_texts = [t.get_text() for legend in fig.legends for t in legend.get_texts()]
    assert legend_texts == [OUTSIDE_WORKSPACE, NO_EQUILIBRIUM]


def test_linear_maps_figure_of_one_payload_with_the_default_variables(maps) -> None:
    """payload=[0.0]: one column; the closed-loop default variables, a per-axis one a row per axis."""
    fig = plot_linear_maps(maps, payload=[0.0])
    panels = [ax for ax in fig.axes if ax.get_label() != "<colorbar>"]
    assert len(panels) == sum(3 if "axis" in maps[name].dims else 1 for name in CLOSED_MAP_VARIABLES) == 7
    assert all(ax.get_title().endswith("payload 0 kg") for ax in panels)


@pytest.mark.parametrize(
    ("kwargs", "error"),
    [
        ({"variables": ["nope"]}, UnknownNameError),
        ({"variables": ["status"]}, UnknownNameError),
        ({"variables": "u0"}, ArgumentTypeError),
        ({"variables": []}, UsageError),
        ({"payload": [5.0]}, UsageError),
        ({"path": "maps.gif"}, UsageError),
    ],
)
def test_linear_maps_figure_refuses_bad_input(maps, kwargs: dict, error: type) -> None:
    """Unknown or bare-string variables, a payload the dataset lacks and a bad suffix raise the project's errors."""
    with pytest.raises(error):
        plot_linear_maps(maps, **kwargs)


def test_linear_maps_figure_needs_a_maps_dataset(maps) -> None:
    """Not a Dataset: ArgumentTypeError; a Dataset without the maps' coordinates or status: UsageError."""
    with pytest.raises(ArgumentTypeError, match="dataset"):
        plot_linear_maps({"alpha": [0.0]})
    with pytest.raises(UsageError, match="dataset"):
        plot_linear_maps(maps.drop_vars("status"))
    with pytest.raises(UsageError, match="dataset"):
        plot_linear_maps(xr.Dataset({"x": ("t", np.arange(3.0))}))


def test_missing_matplotlib_gives_an_install_hint(monkeypatch) -> None:
    """Without matplotlib, importing linear_plots raises ImportError naming the pip install."""
    for name in ("matplotlib", "matplotlib.axes", "matplotlib.figure", "mpl_toolkits", "mpl_toolkits.mplot3d",
                 "mpl_toolkits.mplot3d.axes3d"):  # fmt: skip
        monkeypatch.setitem(sys.modules, name, None)
    for name in ("wristdyn.viz.linear_plots", "wristdyn.viz.figure"):
        monkeypatch.delitem(sys.modules, name)
    with pytest.raises(ImportError, match=r"pip install"):
        importlib.import_module("wristdyn.viz.linear_plots")


def test_damping_labels_are_on_their_rays(model) -> None:
    """Each ζ label sits on its ray: −Re/|s| = ζ at the labelled point."""
    fig = plot_pole_map(model)
    for text in fig.axes[0].texts:
        if text.get_text().startswith("ζ = "):
            zeta = float(text.get_text()[4:])
            x, y = text.xy
            assert math.isclose(-x / math.hypot(x, y), zeta, rel_tol=1e-12)
    assert tuple(sorted(linear_plots.DAMPING_LINES)) == linear_plots.DAMPING_LINES


def test_closed_loop_bode_tracks_at_low_frequency(loop, tmp_path: Path) -> None:
    """References to angles by default, up to Nyquist; lines are the loop's response; pitch and swing track (±1 dB)."""
    fig = plot_bode(loop, path=tmp_path / "closed.png")
    check_png(fig, tmp_path / "closed.png")
    (mag,) = lines(fig, "magnitude_alpha_alpha_ref")
    f = mag.get_xdata()
    assert f[0] == pytest.approx(0.1) and f[-1] == pytest.approx(loop.nyquist)
    response = loop.frequency_response(f)
    np.testing.assert_allclose(mag.get_ydata(), 20 * np.log10(np.abs(response[0, 0])), rtol=1e-12)
    for output in ("alpha", "beta"):
        (line,) = lines(fig, f"magnitude_{output}_{output}_ref")
        assert abs(line.get_ydata()[0]) < 1.0, output
    assert len(lines(fig, "minus_3_db")) == 3
    assert fig.get_suptitle().startswith("Closed-loop (PID at 1000 Hz)")
    with pytest.raises(ParameterError):
        plot_bode(loop, f=[1.0, 600.0])  # beyond the Nyquist frequency 500 Hz


def test_closed_loop_pole_map_is_the_z_plane(loop, tmp_path: Path) -> None:
    """Unit circle; the poles are A's eigenvalues; damping curves satisfy ln|z|/∠z = −ζ/√(1−ζ²); zoom and list."""
    fig = plot_pole_map(loop, damping=(0.3,), path=tmp_path / "z.png")
    check_png(fig, tmp_path / "z.png")
    (circle,) = lines(fig, "unit_circle")
    np.testing.assert_allclose(np.hypot(circle.get_xdata(), circle.get_ydata()), 1.0, rtol=1e-12)
    (poles,) = lines(fig, "poles")
    drawn = np.sort_complex(poles.get_xdata() + 1j * poles.get_ydata())
    np.testing.assert_allclose(drawn, np.sort_complex(np.linalg.eigvals(loop.A)), atol=1e-12)
    for curve in lines(fig, "damping_0.3"):
        z = (curve.get_xdata() + 1j * curve.get_ydata())[1:]
        ratio = np.log(np.abs(z)) / np.abs(np.angle(z))
        np.testing.assert_allclose(ratio, -0.3 / math.sqrt(1 - 0.09), rtol=1e-9)
    assert lines(fig, "poles_zoom")
    ax = fig.axes[0]
    assert UNIT.search(ax.get_xlabel()) and UNIT.search(ax.get_ylabel())
    listing = next(t.get_text() for t in ax.texts if t.get_gid() == "pairs")
    assert "60.0 Hz, ζ = 0.700" in listing  # the servo valves' spool mode, outside the loop's reach
    assert "stable" in fig.get_suptitle()


def test_maps_mark_values_that_are_not_finite(wrist: wristdyn.Wrist) -> None:
    """At q = 0 the roll loop's gain never crosses 1: its crossover is NaN with status ok, marked by a red plus.

    The circuit as given (centre_null=False): the zero-lapped roll valve at its exact null has no flow gain.
    """
    maps = linear_maps(wrist, alpha=[0.0, 0.3], beta=[0.0], centre_null=False)
    ok = maps["status"].values.astype(str) == OK
    crossover = maps["gain_crossover"].values  # (alpha, beta, payload, axis)
    expected = int(np.count_nonzero(ok[..., None] & ~np.isfinite(crossover)))
    assert expected >= 1 and np.isinf(maps["phase_margin"].sel(axis="roll").values[0, 0, 0])
    fig = plot_linear_maps(maps, variables=["gain_crossover"])
    assert sum(len(line.get_xdata()) for line in lines(fig, "not_finite")) == expected
    assert NOT_FINITE in [t.get_text() for legend in fig.legends for t in legend.get_texts()]

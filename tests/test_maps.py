"""Maps of the linear model over the workspace and payloads (wristdyn.analysis.maps.linear_maps).

Each map value is checked against a separate ``linearize`` call at that point, condensed here
from the eigenvalues of A directly (not with the module's own helper), and against that model's
own closed loop (margins, bandwidth, stability) under the default or a given PID; poses outside
the joint limits and loads the supply cannot hold are NaN with a status naming why; every
variable and coordinate carries its units; the payload is a dimension of its own.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr

import wristdyn
from wristdyn.analysis.maps import (
    AXES,
    CLOSED_LOOP_VARIABLES,
    DRIFT_RATE,
    NO_EQUILIBRIUM,
    OK,
    OPEN_LOOP_VARIABLES,
    OUTSIDE_WORKSPACE,
    linear_maps,
)
from wristdyn.analysis.modal import natural_frequencies
from wristdyn.analysis.valves import centred_null
from wristdyn.control.controller import PIDController, PIDGains
from wristdyn.errors import ArgumentTypeError, InputShapeError, ParameterError, UsageError
from wristdyn.hydraulics import default_hydraulics

ALPHA = np.array([0.0, 0.3])
BETA = np.array([-0.2, 0.25])
PAYLOAD = np.array([0.0, 12.0])
GAMMA = 0.4
CENTRED = centred_null(default_hydraulics())
"""The circuit linear_maps linearises by default (centre_null=True)."""
SCALARS = (
    "slowest_real_pole",
    "fastest_real_pole",
    "least_damped_frequency",
    "least_damped_damping",
    "oscillatory_pairs",
    "drift_poles",
)


@pytest.fixture(scope="module")
def maps(wrist: wristdyn.Wrist) -> xr.Dataset:
    """A 2 × 2 × 2 map (α, β, payload) at γ = 0.4 rad, default hydraulics."""
    return linear_maps(wrist, alpha=ALPHA, beta=BETA, payload=PAYLOAD, gamma=GAMMA)


def expected_figures(model: wristdyn.LinearModel) -> dict[str, float]:
    """The map's scalar figures from the eigenvalues of A, written out independently of maps.py."""
    poles = np.linalg.eigvals(model.A)
    fast = poles[np.abs(poles) > DRIFT_RATE]
    is_real = np.abs(fast.imag) <= 1e-9 * np.abs(fast)
    real = fast[is_real].real
    upper = fast[~is_real & (fast.imag > 0)]
    zeta = -upper.real / np.abs(upper)
    k = int(np.argmin(zeta))
    return {
        "slowest_real_pole": real[np.argmin(np.abs(real))],
        "fastest_real_pole": real[np.argmax(np.abs(real))],
        "least_damped_frequency": abs(upper[k]) / (2 * math.pi),
        "least_damped_damping": zeta[k],
        "oscillatory_pairs": float(upper.size),
        "drift_poles": float(poles.size - fast.size),
    }


def test_map_values_equal_per_point_linearize(wrist: wristdyn.Wrist, maps: xr.Dataset) -> None:
    """Every point's figures and u0 equal those of its own linearize call (rtol 1e-9), and every status is ok."""
    for i, a in enumerate(ALPHA):
        for j, b in enumerate(BETA):
            for k, m in enumerate(PAYLOAD):
                point = maps.isel(alpha=i, beta=j, payload=k)
                assert point["status"].item() == OK
                model = wristdyn.linearize(wrist, np.array([a, b, GAMMA]), payload=float(m), hydraulics=CENTRED)
                for name, value in expected_figures(model).items():
                    assert point[name].item() == pytest.approx(value, rel=1e-9), (name, a, b, m)
                np.testing.assert_allclose(point["u0"].values, model.u0, rtol=1e-12, atol=0.0)
                loop = model.closed_loop()
                margins = loop.margins()
                np.testing.assert_allclose(point["bandwidth"].values, loop.bandwidth(), rtol=1e-9)
                np.testing.assert_allclose(point["gain_margin"].values, margins.gain_margin_db, rtol=1e-9)
                np.testing.assert_allclose(point["phase_margin"].values, margins.phase_margin_deg, rtol=1e-9)
                np.testing.assert_allclose(point["gain_crossover"].values, margins.gain_crossover_hz, rtol=1e-9)
                assert point["stable"].item() == float(loop.is_stable())


def test_points_outside_the_workspace_are_nan_with_the_limit_named(wrist: wristdyn.Wrist) -> None:
    """α or β beyond its joint limit: every variable NaN there, status 'outside workspace: <axis> = …'; others ok."""
    alpha = [0.0, float(wrist.upper_limits[0]) + 0.05]
    beta = [float(wrist.lower_limits[1]) - 0.05, 0.1]
    maps = linear_maps(wrist, alpha=alpha, beta=beta, closed_loop=False)
    status = maps["status"].values[:, :, 0]
    assert status[0, 1] == OK
    assert status[0, 0].startswith(f"{OUTSIDE_WORKSPACE}: beta")
    assert status[1, 1].startswith(f"{OUTSIDE_WORKSPACE}: alpha")
    assert status[1, 0].startswith(OUTSIDE_WORKSPACE)
    for name in (*SCALARS, "u0"):
        values = maps[name].values[:, :, 0]
        assert np.all(np.isfinite(values[0, 1])), name
        for i, j in ((0, 0), (1, 0), (1, 1)):
            assert np.all(np.isnan(values[i, j])), (name, i, j)


def test_a_load_the_supply_cannot_hold_is_nan_with_the_reason(wrist: wristdyn.Wrist) -> None:
    """1 t at α = 0.5 rad: status 'no equilibrium: the supply cannot hold … on pitch', NaN; 0 kg there is ok."""
    maps = linear_maps(wrist, alpha=0.5, beta=0.4, payload=[0.0, 1000.0])
    for name in CLOSED_LOOP_VARIABLES:
        assert np.all(np.isnan(maps[name].values[0, 0, 1])), name
        assert np.all(np.isfinite(maps[name].values[0, 0, 0]) | np.isinf(maps[name].values[0, 0, 0])), name
    ok, heavy = maps["status"].values[0, 0]
    assert ok == OK
    assert heavy.startswith(f"{NO_EQUILIBRIUM}: the supply cannot hold the static load on pitch"), heavy
    assert "t = " not in heavy
    assert math.isnan(maps["slowest_real_pole"].values[0, 0, 1])
    assert np.all(np.isnan(maps["u0"].values[0, 0, 1]))
    assert math.isfinite(maps["slowest_real_pole"].values[0, 0, 0])


def test_every_variable_and_coordinate_has_units_and_a_description(maps: xr.Dataset) -> None:
    """alpha, beta [rad], payload [kg], poles [1/s], frequencies [Hz]; every variable names units and description."""
    assert maps["alpha"].attrs["units"] == "rad" and maps["beta"].attrs["units"] == "rad"
    assert maps["payload"].attrs["units"] == "kg"
    assert list(maps["axis"].values) == list(AXES)
    expected_units = {
        "slowest_real_pole": "1/s",
        "fastest_real_pole": "1/s",
        "least_damped_frequency": "Hz",
        "bandwidth": "Hz",
        "gain_margin": "dB",
        "phase_margin": "deg",
    }
    for name, units in expected_units.items():
        assert maps[name].attrs["units"] == units
    for name, var in maps.data_vars.items():
        assert "units" in var.attrs and var.attrs["description"], name
    assert maps.attrs["gamma"] == GAMMA and maps.attrs["gamma_units"] == "rad"
    assert maps.attrs["sample_rate"] == 1000.0 and maps.attrs["sample_rate_units"] == "Hz"
    assert set(maps.data_vars) == {*OPEN_LOOP_VARIABLES, *CLOSED_LOOP_VARIABLES, "status"}


def test_open_loop_only_leaves_out_the_closed_loop_variables(wrist: wristdyn.Wrist, maps: xr.Dataset) -> None:
    """closed_loop=False: the open-loop variables alone, equal to the full map's; no sample_rate attribute."""
    open_only = linear_maps(wrist, alpha=ALPHA[:1], beta=BETA[:1], payload=PAYLOAD[:1], gamma=GAMMA, closed_loop=False)
    assert set(open_only.data_vars) == {*OPEN_LOOP_VARIABLES, "status"}
    assert "sample_rate" not in open_only.attrs
    for name in OPEN_LOOP_VARIABLES:
        np.testing.assert_array_equal(open_only[name].values[0, 0, 0], maps[name].values[0, 0, 0])


def test_a_given_controller_closes_the_loop(wrist: wristdyn.Wrist) -> None:
    """A PID at 500 Hz with other gains: the map's margins are that loop's, not the default one's."""
    pid = PIDController(None, gains=[PIDGains(kp=3.0), PIDGains(kp=4.0), PIDGains(kp=0.1)], sample_rate=500.0)
    maps = linear_maps(wrist, alpha=0.1, beta=-0.1, controller=pid)
    model = wristdyn.linearize(wrist, np.array([0.1, -0.1, 0.0]), hydraulics=CENTRED)
    expected = model.closed_loop(pid).margins().phase_margin_deg
    np.testing.assert_allclose(maps["phase_margin"].values[0, 0, 0], expected, rtol=1e-9)
    default = model.closed_loop().margins().phase_margin_deg
    assert not np.allclose(expected, default, rtol=1e-3)
    assert maps.attrs["sample_rate"] == 500.0


def test_payload_is_a_dimension_that_changes_the_model(wrist: wristdyn.Wrist, maps: xr.Dataset) -> None:
    """Dims (alpha, beta, payload[, axis]); a payload's slice is that payload's own map; 12 kg changes the poles."""
    assert maps["slowest_real_pole"].dims == ("alpha", "beta", "payload")
    assert maps["u0"].dims == ("alpha", "beta", "payload", "axis")
    np.testing.assert_array_equal(maps["payload"].values, PAYLOAD)
    np.testing.assert_array_equal(maps["alpha"].values, ALPHA)
    alone = linear_maps(wrist, alpha=ALPHA, beta=BETA, payload=PAYLOAD[1], gamma=GAMMA, closed_loop=False)
    for name in (*SCALARS, "u0"):
        np.testing.assert_array_equal(maps[name].isel(payload=1).values, alone[name].isel(payload=0).values)
    for name in ("slowest_real_pole", "u0"):
        assert not np.allclose(maps[name].isel(payload=0), maps[name].isel(payload=1), rtol=1e-3), name


def test_lossless_least_damped_mode_is_a_sealed_chamber_mode(wrist: wristdyn.Wrist) -> None:
    """Lossless, closed valves at q = 0 with 10 kg: the least-damped pair is undamped at a natural frequency (0.5 %)."""
    lossless = default_hydraulics().lossless()
    maps = linear_maps(
        wrist, alpha=0.0, beta=0.0, payload=10.0, hydraulics=lossless, closed_loop=False, centre_null=False
    )
    point = maps.isel(alpha=0, beta=0, payload=0)
    assert abs(point["least_damped_damping"].item()) < 1e-6
    modes = natural_frequencies(wrist, np.zeros(3), lossless, payload=10.0)
    assert np.min(np.abs(modes / point["least_damped_frequency"].item() - 1.0)) < 5e-3
    assert point["drift_poles"].item() >= 3  # sealed chambers: every position is a conserved quantity


@pytest.mark.parametrize(
    ("kwargs", "error"),
    [
        ({"alpha": []}, InputShapeError),
        ({"alpha": [[0.0, 0.1]]}, InputShapeError),
        ({"alpha": "0.1"}, ArgumentTypeError),
        ({"beta": [0.0, math.nan]}, ParameterError),
        ({"payload": [-1.0]}, ParameterError),
        ({"gamma": math.inf}, ParameterError),
        ({"hydraulics": "lossless"}, ArgumentTypeError),
        ({"controller": "pid"}, UsageError),
        ({"closed_loop": 1}, ArgumentTypeError),
    ],
)
def test_bad_arguments_raise_the_projects_errors(wrist: wristdyn.Wrist, kwargs: dict, error: type) -> None:
    """A wrong shape, type or value of a grid, γ, the hydraulics or the controller raises before any point runs."""
    args = {"alpha": [0.0], "beta": [0.0], **kwargs}
    with pytest.raises(error):
        linear_maps(wrist, **args)


def test_the_wrist_must_be_a_wrist() -> None:
    """Anything but a Wrist raises ArgumentTypeError naming the argument."""
    with pytest.raises(ArgumentTypeError, match="wrist"):
        linear_maps("wrist", alpha=[0.0], beta=[0.0])  # type: ignore[arg-type]


def test_centre_null_false_maps_the_circuit_as_given(wrist: wristdyn.Wrist) -> None:
    """centre_null=False linearises the circuit as given: at q = 0 the zero-lapped roll valve has no flow gain.

    With the nulls centred (the default) the roll loop has a bandwidth of the order of 1 Hz; at the
    exact zero-lap corner only the null leakage couples the motor, and its bandwidth collapses
    (below 0.1 Hz), the figure of a per-point linearize of the default circuit.
    """
    given = linear_maps(wrist, alpha=0.0, beta=0.0, payload=10.0, centre_null=False)
    centred = linear_maps(wrist, alpha=0.0, beta=0.0, payload=10.0)
    model = wristdyn.linearize(wrist, np.zeros(3), payload=10.0)
    np.testing.assert_allclose(given["bandwidth"].values.ravel(), model.closed_loop().bandwidth(), rtol=1e-9)
    roll_given = float(given["bandwidth"].sel(axis="roll").item())
    roll_centred = float(centred["bandwidth"].sel(axis="roll").item())
    assert roll_given < 0.1 < 0.5 < roll_centred, (roll_given, roll_centred)

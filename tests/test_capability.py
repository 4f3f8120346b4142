"""Capability maps of the wrist (wristdyn.analysis.capability.capability).

The figures are checked against a static calculation written out here, independently of the
module: the holding forces from pressure × area (ambient pressure on the rod included), the
joint torque of a unit mass or a unit force at P from a finite-difference Jacobian of the tool
point, mapped to the rods through a finite-difference derivative of each stroke map. Only the
wrist's own static rod forces (its links and the cylinder bodies) are taken from the model's
``actuator_forces``. The speeds are checked against the meter-in/meter-out statics solved in
closed form for a fully open valve, and against the pump's flow over the meter-in area.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import xarray as xr

import wristdyn
from wristdyn.analysis.capability import BANDWIDTH_VARIABLE, PUMP, UNSTABLE, VALVE, VARIABLES, capability
from wristdyn.analysis.maps import NO_EQUILIBRIUM, OK, OUTSIDE_WORKSPACE, linear_maps
from wristdyn.analysis.modal import natural_frequencies
from wristdyn.errors import ArgumentTypeError, InputShapeError, ParameterError
from wristdyn.hydraulics import HydraulicParameters, default_hydraulics
from wristdyn.hydraulics.valve import LITRE_PER_MINUTE

H = 1e-6
"""Finite-difference step [rad]."""
RTOL = 1e-5
"""Relative tolerance against the finite-difference calculation [-]."""


def random_poses(wrist: wristdyn.Wrist, n: int, seed: int = 14) -> np.ndarray:
    """Seeded poses, n of them, (α, β) well inside the joint limits [rad]."""
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(0.9 * wrist.lower_limits[k], 0.9 * wrist.upper_limits[k], n) for k in range(2)])


def holding(hyd: HydraulicParameters) -> np.ndarray:
    """(3, 2) force limits at rest [N, N, N.m]: supply on one side, tank on the other."""
    p_s, p_t, p_atm = hyd.supply.compensator_pressure, hyd.supply.tank_pressure, hyd.fluid.atmospheric_pressure
    rows = []
    for c in hyd.cylinders:
        a_a = math.pi * c.bore**2 / 4.0
        a_r = math.pi * c.rod**2 / 4.0
        a_b = a_a - a_r
        rows.append((p_t * a_a - p_s * a_b - p_atm * a_r, p_s * a_a - p_t * a_b - p_atm * a_r))
    torque = hyd.roll_motor.displacement * (p_s - p_t)
    return np.array([*rows, (-torque, torque)])


def joint_per_rod(wrist: wristdyn.Wrist, q: np.ndarray) -> np.ndarray:
    """dq/ds (3,) by central differences of the stroke maps [rad/m, rad/m, 1]."""
    maps = (wrist.linkage.pitch, wrist.linkage.swing)
    dx = [(maps[k].stroke(q[k] + H) - maps[k].stroke(q[k] - H)) / (2.0 * H) for k in range(2)]
    return np.array([1.0 / dx[0], 1.0 / dx[1], 1.0])


def tool_point_jacobian(wrist: wristdyn.Wrist, q: np.ndarray) -> np.ndarray:
    """∂P/∂q (3, 3) by central differences of the tool position [m/rad]."""
    cols = []
    for k in range(3):
        step = np.zeros(3)
        step[k] = H
        cols.append((wrist.tool_position(q + step) - wrist.tool_position(q - step)) / (2.0 * H))
    return np.column_stack(cols)


def largest(base: np.ndarray, rate: np.ndarray, limits: np.ndarray) -> np.ndarray:
    """Per actuator the largest t with base + t·rate within the limits (inf where rate ≈ 0)."""
    out = np.full(3, np.inf)
    for i in range(3):
        if rate[i] > 1e-9:
            out[i] = (limits[i, 1] - base[i]) / rate[i]
        elif rate[i] < -1e-9:
            out[i] = (limits[i, 0] - base[i]) / rate[i]
    return out


def own_weight(wrist: wristdyn.Wrist, q: np.ndarray) -> np.ndarray:
    """The model's rod forces holding the wrist alone at rest, cylinder bodies included [N, N, N.m]."""
    zero = np.zeros(3)
    return wrist.actuator_forces(wrist.actuator_from_joint(q), zero, zero, cylinder_inertia=True)


@pytest.fixture(scope="module")
def poses(wrist: wristdyn.Wrist) -> np.ndarray:
    """Four seeded random poses (α, β) [rad]."""
    return random_poses(wrist, 4)


def test_payload_matches_pressure_times_area_through_the_stroke_jacobian(
    wrist: wristdyn.Wrist, poses: np.ndarray
) -> None:
    """max_payload_axis and max_payload equal the independent static calculation at random poses (rtol 1e-5)."""
    hyd = default_hydraulics()
    limits = holding(hyd)
    g = wrist.gravity_vector
    for alpha, beta in poses:
        q = np.array([alpha, beta, 0.0])
        ds = capability(wrist, alpha=alpha, beta=beta, bandwidth=False)
        per_kg = -(tool_point_jacobian(wrist, q).T @ g) * joint_per_rod(wrist, q)
        expected = largest(own_weight(wrist, q), per_kg, limits)
        got = ds["max_payload_axis"].isel(alpha=0, beta=0).values
        np.testing.assert_allclose(got[:2], expected[:2], rtol=RTOL)
        assert got[2] == expected[2] or math.isclose(got[2], expected[2], rel_tol=1e-3)
        assert float(ds["max_payload"].isel(alpha=0, beta=0)) == pytest.approx(expected[:2].min(), rel=RTOL)
        which = str(ds["payload_limited_by"].isel(alpha=0, beta=0).values)
        axis = int(np.argmin(expected[:2]))
        direction = "extending" if per_kg[axis] > 0 else "retracting"
        assert which == f"{('pitch', 'swing')[axis]} {direction}"


def test_cylinder_bodies_weight_is_included(wrist: wristdyn.Wrist, poses: np.ndarray) -> None:
    """Without the cylinder bodies the payload figure changes by the bodies' weight load (and both match the calc)."""
    bare = wrist.without_cylinder_bodies()
    alpha, beta = poses[0]
    q = np.array([alpha, beta, 0.0])
    with_bodies = capability(wrist, alpha=alpha, beta=beta, bandwidth=False)["max_payload_axis"].values[0, 0]
    without = capability(bare, alpha=alpha, beta=beta, bandwidth=False)["max_payload_axis"].values[0, 0]
    zero = np.zeros(3)
    tree = bare.actuator_forces(bare.actuator_from_joint(q), zero, zero, cylinder_inertia=False)
    per_kg = -(tool_point_jacobian(wrist, q).T @ wrist.gravity_vector) * joint_per_rod(wrist, q)
    expected = largest(tree, per_kg, holding(default_hydraulics()))
    np.testing.assert_allclose(without[:2], expected[:2], rtol=RTOL)
    assert np.all(np.abs(with_bodies[:2] - without[:2]) > 1e-3)


def test_tool_force_envelope_matches_the_static_calculation(wrist: wristdyn.Wrist, poses: np.ndarray) -> None:
    """max_tool_force (±x, ±y, ±z, with a 5 kg payload) equals min over actuators of the calculation (rtol 1e-5)."""
    hyd = default_hydraulics()
    limits = holding(hyd)
    payload = 5.0
    for alpha, beta in poses[:2]:
        q = np.array([alpha, beta, 0.0])
        ds = capability(wrist, alpha=alpha, beta=beta, payload=payload, bandwidth=False)
        jac = tool_point_jacobian(wrist, q)
        ratio = joint_per_rod(wrist, q)
        base = own_weight(wrist, q) - payload * (jac.T @ wrist.gravity_vector) * ratio
        for k, direction in enumerate("xyz"):
            for sign_name, sign in (("+", 1.0), ("-", -1.0)):
                rate = -sign * jac[k] * ratio
                expected = largest(base, rate, limits).min()
                got = float(ds["max_tool_force"].sel(direction=direction, sign=sign_name).values[0, 0])
                assert got == pytest.approx(expected, rel=RTOL), (direction, sign_name)


def test_a_downward_tool_force_is_the_payload_times_g(wrist: wristdyn.Wrist) -> None:
    """Gravity is along +z0: the largest +z force at P with no payload is g × max_payload (the roll is free)."""
    ds = capability(wrist, alpha=[-0.4, 0.2, 0.5], beta=[-0.3, 0.35], bandwidth=False)
    force = ds["max_tool_force"].sel(direction="z", sign="+").values
    np.testing.assert_allclose(force, wristdyn.model.wrist.STANDARD_GRAVITY * ds["max_payload"].values, rtol=1e-9)


def closed_form_speed(hyd: HydraulicParameters, axis: int, rod_sign: float) -> float:
    """Rod speed [m/s] of a fully open valve with no load.

    p_S·a_in − p_T·a_out ∓ p_atm·A_rod = v²·(a_in³ + a_out³)/K² (meter-in and meter-out lands at full opening).
    """
    p_s, p_t, p_atm = hyd.supply.compensator_pressure, hyd.supply.tank_pressure, hyd.fluid.atmospheric_pressure
    valve = hyd.valves[axis]
    k = valve.rated_flow / math.sqrt(valve.rated_pressure_drop)
    if axis < 2:
        c = hyd.cylinders[axis]
        a_a, a_r = math.pi * c.bore**2 / 4.0, math.pi * c.rod**2 / 4.0
        a_b = a_a - a_r
    else:
        a_a = a_b = hyd.roll_motor.displacement
        a_r = 0.0
    a_in, a_out = (a_a, a_b) if rod_sign > 0 else (a_b, a_a)
    margin = p_s * a_in - p_t * a_out - rod_sign * p_atm * a_r
    return k * math.sqrt(margin / (a_in**3 + a_out**3))


def test_valve_limited_speed_is_the_open_valve_statics() -> None:
    """No gravity, no friction: max_joint_speed = |dq/dx| × the closed-form open-valve speed, 'valve' binds."""
    weightless = wristdyn.load(gravity=(0.0, 0.0, 0.0))
    hyd = default_hydraulics().lossless()
    for alpha, beta in random_poses(weightless, 2, seed=3):
        q = np.array([alpha, beta, 0.0])
        ds = capability(weightless, hyd, alpha=alpha, beta=beta, bandwidth=False)
        ratio = joint_per_rod(weightless, q)
        for axis, name in enumerate(("pitch", "swing", "roll")):
            for sign_name, sign in (("+", 1.0), ("-", -1.0)):
                rod_sign = sign * math.copysign(1.0, ratio[axis])
                expected = abs(ratio[axis]) * closed_form_speed(hyd, axis, rod_sign)
                point = {"axis": name, "sign": sign_name}
                assert float(ds["max_joint_speed"].sel(point).values[0, 0]) == pytest.approx(expected, rel=RTOL)
                assert str(ds["speed_limited_by"].sel(point).values[0, 0]) == VALVE


def test_pump_limited_speed_is_pump_flow_over_the_inflow_area(wrist: wristdyn.Wrist) -> None:
    """A 2 L/min pump binds every axis: speed = Q_max / a_in × |dq/dx|, 'pump' binds."""
    base = default_hydraulics()
    hyd = dataclasses.replace(base, supply=dataclasses.replace(base.supply, max_flow=2.0 * LITRE_PER_MINUTE))
    alpha, beta = 0.21, -0.17
    ds = capability(wrist, hyd, alpha=alpha, beta=beta, bandwidth=False)
    ratio = joint_per_rod(wrist, np.array([alpha, beta, 0.0]))
    for axis, name in enumerate(("pitch", "swing", "roll")):
        for sign_name, sign in (("+", 1.0), ("-", -1.0)):
            extending = sign * ratio[axis] > 0
            if axis < 2:
                c = hyd.cylinders[axis]
                area = math.pi * c.bore**2 / 4.0 if extending else math.pi * (c.bore**2 - c.rod**2) / 4.0
            else:
                area = hyd.roll_motor.displacement
            expected = 2.0 * LITRE_PER_MINUTE / area * abs(ratio[axis])
            point = {"axis": name, "sign": sign_name}
            assert float(ds["max_joint_speed"].sel(point).values[0, 0]) == pytest.approx(expected, rel=1e-9)
            assert str(ds["speed_limited_by"].sel(point).values[0, 0]) == PUMP


def test_gravity_free_roll_is_symmetric_and_payload_free_axes_are_inf() -> None:
    """No gravity: roll speed + equals −; the payload loads no actuator, so every max_payload_axis is inf."""
    weightless = wristdyn.load(gravity=(0.0, 0.0, 0.0))
    ds = capability(weightless, alpha=[-0.3, 0.4], beta=[0.2], bandwidth=False)
    roll = ds["max_joint_speed"].sel(axis="roll").values
    np.testing.assert_allclose(roll[..., 0], roll[..., 1], rtol=1e-9)
    assert np.all(np.isinf(ds["max_payload_axis"].values))
    assert np.all(ds["payload_limited_by"].values == "none")


def test_frequency_and_bandwidth_come_from_modal_and_linear_maps(wrist: wristdyn.Wrist) -> None:
    """natural_frequency is natural_frequencies', closed_loop_bandwidth linear_maps' 'bandwidth', point by point."""
    alpha, beta, payload = [0.1, -0.3], [0.25], 3.0
    ds = capability(wrist, alpha=alpha, beta=beta, payload=payload, gamma=0.2)
    maps = linear_maps(wrist, alpha=alpha, beta=beta, payload=[payload], gamma=0.2)
    np.testing.assert_array_equal(
        ds["closed_loop_bandwidth"].values, maps["bandwidth"].isel(payload=0).transpose("alpha", "beta", "axis").values
    )
    for i, a in enumerate(alpha):
        expected = natural_frequencies(wrist, np.array([a, beta[0], 0.2]), payload=payload)
        np.testing.assert_allclose(ds["natural_frequency"].values[i, 0], expected, rtol=1e-12)


def test_outside_workspace_and_unheld_loads_are_nan_with_a_reason(wrist: wristdyn.Wrist) -> None:
    """α beyond its limit, or a 5 t payload the supply cannot hold: NaN values, empty texts, the status says why."""
    ds = capability(wrist, alpha=[0.0, 1.0], beta=[0.3], payload=5000.0, bandwidth=False)
    status = ds["status"].values[:, 0]
    assert status[1].startswith(f"{OUTSIDE_WORKSPACE}: "), status[1]
    assert status[0].startswith(f"{NO_EQUILIBRIUM}: the supply cannot hold the static load on "), status[0]
    assert "5000 kg" in status[0]
    for name in ("max_payload", "max_tool_force", "max_joint_speed", "natural_frequency"):
        assert np.all(np.isnan(ds[name].values)), name
    assert np.all(ds["speed_limited_by"].values == "")
    held = capability(wrist, alpha=[0.0], beta=[0.3], payload=20.0, bandwidth=False)
    assert held["status"].values[0, 0] == OK
    assert UNSTABLE == "unstable pose"


def test_every_variable_and_coordinate_has_units_and_a_description(wrist: wristdyn.Wrist) -> None:
    """Each variable of VARIABLES, BANDWIDTH_VARIABLE and status carries its units and description; dims as listed."""
    ds = capability(wrist, alpha=[0.0], beta=[0.1])
    assert isinstance(ds, xr.Dataset)
    for name, (dims, units, _) in {**VARIABLES, **BANDWIDTH_VARIABLE}.items():
        assert ds[name].dims == dims
        assert ds[name].attrs["units"] == units and ds[name].attrs["description"]
    for coord in ("alpha", "beta", "axis", "direction", "sign"):
        assert "units" in ds[coord].attrs and ds[coord].attrs["description"]
    assert ds.attrs["supply_pressure"] == default_hydraulics().supply.compensator_pressure
    assert "closed_loop_bandwidth" not in capability(wrist, alpha=[0.0], beta=[0.1], bandwidth=False)


@pytest.mark.parametrize(
    ("kwargs", "error"),
    [
        ({"alpha": [], "beta": [0.0]}, InputShapeError),
        ({"alpha": [math.nan], "beta": [0.0]}, ParameterError),
        ({"alpha": [0.0], "beta": [0.0], "payload": -1.0}, ParameterError),
        ({"alpha": [0.0], "beta": [0.0], "bandwidth": 1}, ArgumentTypeError),
        ({"alpha": [0.0], "beta": [0.0], "gamma": "x"}, ArgumentTypeError),
    ],
)
def test_bad_arguments_raise_the_projects_errors(wrist: wristdyn.Wrist, kwargs: dict, error: type) -> None:
    """Empty or non-finite grids, a negative payload, a non-bool flag: the project's error types."""
    with pytest.raises(error):
        capability(wrist, **kwargs)


def test_the_wrist_and_hydraulics_must_have_their_types(wrist: wristdyn.Wrist) -> None:
    """A non-Wrist or non-HydraulicParameters argument is an ArgumentTypeError."""
    with pytest.raises(ArgumentTypeError):
        capability("wrist", alpha=0.0, beta=0.0)  # type: ignore[arg-type]
    with pytest.raises(ArgumentTypeError):
        capability(wrist, "hyd", alpha=0.0, beta=0.0)  # type: ignore[arg-type]


def test_capability_figure_draws_each_panel_with_its_values(wrist: wristdyn.Wrist, tmp_path) -> None:
    """plot_capability: one mesh per (variable, axis) holding the map's values (the weaker of ±), saved as PNG."""
    pytest.importorskip("matplotlib")
    from wristdyn.plotting import plot_capability

    ds = capability(wrist, alpha=[-0.3, 0.0, 0.4], beta=[-0.2, 0.3, 1.0], bandwidth=False)
    out = tmp_path / "capability.png"
    fig = plot_capability(ds, variables=["max_payload", "max_joint_speed", "max_tool_force"], path=out)
    assert out.stat().st_size > 0
    meshes = {c.get_gid(): c for ax in fig.axes for c in ax.collections if c.get_gid()}
    assert "capability_max_payload_" in meshes
    assert {f"capability_max_joint_speed_{a}" for a in ("pitch", "swing", "roll")} <= set(meshes)
    assert {f"capability_max_tool_force_{d}" for d in "xyz"} <= set(meshes)
    speed = np.ma.masked_invalid(ds["max_joint_speed"].sel(axis="swing").min("sign", skipna=False).values)
    drawn = meshes["capability_max_joint_speed_swing"].get_array()
    np.testing.assert_array_equal(np.ma.getdata(drawn).ravel()[~np.ma.getmaskarray(speed).ravel()], speed.compressed())
    with pytest.raises(ArgumentTypeError):
        plot_capability("maps")
    with pytest.raises(wristdyn.UnknownNameError):
        plot_capability(ds, variables=["payload_limited_by"])


def test_cli_capability_prints_the_table_and_writes_netcdf(tmp_path, capsys) -> None:
    """`wristdyn capability --grid 2 --no-bandwidth -o maps.nc`: exit 0, min/max lines, a readable Dataset."""
    from wristdyn.cli import commands

    out = tmp_path / "maps.nc"
    assert commands.main(["capability", "--grid", "2", "--no-bandwidth", "--payload", "5", "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "max_payload" in text and "max_joint_speed         pitch +" in text and "points: 4 ok" in text
    ds = xr.load_dataset(out)
    assert ds["max_payload"].shape == (2, 2) and ds.attrs["payload"] == 5.0
    assert "closed_loop_bandwidth" not in ds


@pytest.mark.parametrize("argv", [["--grid", "1"], ["-o", "maps.txt"], ["--payload", "-3"]])
def test_cli_capability_refuses_bad_input_with_exit_2(argv: list[str], capsys) -> None:
    """A grid below 2, an unknown output suffix, a negative payload: exit 2 and an error naming the field."""
    from wristdyn.cli import commands

    assert commands.main(["capability", "--no-bandwidth", *argv]) == 2
    assert "wristdyn: error:" in capsys.readouterr().err

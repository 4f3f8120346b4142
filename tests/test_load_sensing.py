"""The load-sensing supply (wristdyn.hydraulics.LoadSensingSupply): its laws, Jacobian, engines and energy.

The laws and their partials against central differences at seeded random points; the plant's Jacobian
with the pump's displacement row and column against central differences of Plant.rhs; the Python and
compiled engines on one run; the energy and volume balances; the pump pressure following the highest
load pressure plus the margin while an axis moves; the linear model with the extra state; the energy
per duty cycle of both supplies on the demo maneuver.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np
import pytest
from conftest import random_plant_state

import wristdyn
from wristdyn import state
from wristdyn.analysis.energy import DutyCycleEnergy, duty_cycle_energy
from wristdyn.cli.demo import DEMO_PAYLOAD, default_maneuver
from wristdyn.errors import ParameterError, UsageError
from wristdyn.hydraulics import LoadSensingSupply, PumpSource, default_hydraulics, law_derivatives, laws
from wristdyn.hydraulics import layout as lay
from wristdyn.hydraulics.system import HydraulicParameters
from wristdyn.sim.jacobian import full_state, plant_jacobian
from wristdyn.sim.plant import Plant
from wristdyn.sim.simulation import equilibrium_state
from wristdyn.state import IX_PS, IX_U, IX_UD, N_CORE, N_STATE

SEED = 20261224
RTOL = 1e-6
"""Relative tolerance of a law's partial against its central difference."""
BALANCE = 1e-6
"""Largest relative residual of the energy and volume balances."""


def _ls_hydraulics(**changes: float) -> HydraulicParameters:
    """The default circuit with the default load-sensing supply (fields changed as given)."""
    return dataclasses.replace(default_hydraulics(), supply=LoadSensingSupply(**changes))


def _partial(f: Callable[..., float], args: tuple[float, ...], k: int, h: float) -> float:
    """The central difference of f(*args) in its argument k with step h."""
    up, down = list(args), list(args)
    up[k] += h
    down[k] -= h
    return (f(*up) - f(*down)) / (2.0 * h)


# --- laws ------------------------------------------------------------------------------------------
@pytest.mark.nojit
def test_smooth_max_partials_match_differences() -> None:
    """smooth_max is above max(a, b) by at most width·ln 2; its partials equal central differences."""
    rng = np.random.default_rng(SEED)
    for _ in range(200):
        a, b, w = rng.uniform(0.0, 2e7), rng.uniform(0.0, 2e7), 10.0 ** rng.uniform(3.0, 6.0)
        if rng.uniform() < 0.3:
            b = a + rng.uniform(-3.0, 3.0) * w
        value, d_a, d_b = law_derivatives.smooth_max_partials(a, b, w)
        assert value == laws.smooth_max(a, b, w) >= max(a, b)
        assert value - max(a, b) <= w * np.log(2.0) * (1.0 + 1e-12)
        args = (a, b, w)
        assert d_a == pytest.approx(_partial(laws.smooth_max, args, 0, 1e-4 * w), rel=1e-5, abs=1e-9)
        assert d_b == pytest.approx(_partial(laws.smooth_max, args, 1, 1e-4 * w), rel=1e-5, abs=1e-9)


@pytest.mark.nojit
def test_port_pressure_partials_match_differences() -> None:
    """The LS port pressure's partials in u, p_A and p_B equal central differences (inside and outside its band)."""
    rng = np.random.default_rng(SEED + 1)
    port = laws.load_sensing_port_pressure
    for _ in range(200):
        u, width = rng.uniform(-1.0, 1.0), rng.uniform(0.005, 0.05)
        if rng.uniform() < 0.5:
            u = rng.uniform(-1.6, 1.6) * width
        args = (u, *rng.uniform(1e5, 2e7, 2), 4e5, width)
        value, d_u, d_pa, d_pb = law_derivatives.load_sensing_port_pressure_partials(*args)
        assert value == port(*args)
        assert d_u == pytest.approx(_partial(port, args, 0, 1e-7 * width), rel=RTOL, abs=1e-3)
        assert d_pa == pytest.approx(_partial(port, args, 1, 1.0), rel=RTOL, abs=1e-9)
        assert d_pb == pytest.approx(_partial(port, args, 2, 1.0), rel=RTOL, abs=1e-9)


@pytest.mark.nojit
def test_displacement_rate_partials_match_differences() -> None:
    """dε/dt's partials in ε, p_S and p_LS equal central differences, in and out of the compensator band."""
    rng = np.random.default_rng(SEED + 2)
    margin, p_c, band, rounding, tau = 2e6, 16.1e6, 5e5, 2e4, 0.03
    rate = laws.load_sensing_displacement_rate
    for _ in range(200):
        eps, ps, pl = rng.uniform(0.0, 1.0), rng.uniform(1e6, 1.8e7), rng.uniform(4e5, 1.7e7)
        if rng.uniform() < 0.5:  # inside the band, where the target moves
            ps = laws.load_sensing_setting(pl, margin, p_c, rounding) - rng.uniform(0.0, band)
        args = (eps, ps, pl, margin, p_c, band, rounding, tau)
        value, d_e, d_s, d_l = law_derivatives.load_sensing_displacement_rate_partials(*args)
        assert value == rate(*args)
        assert d_e == pytest.approx(_partial(rate, args, 0, 1e-6), rel=RTOL)
        assert d_s == pytest.approx(_partial(rate, args, 1, 1.0), rel=1e-5, abs=1e-9)
        assert d_l == pytest.approx(_partial(rate, args, 2, 1.0), rel=1e-5, abs=1e-9)


@pytest.mark.nojit
def test_load_sensing_setting_and_port_limits() -> None:
    """The setting is p_LS + margin below the cut-off and the cut-off above it; a centred valve's LS port reads tank."""
    supply = LoadSensingSupply()
    p_c, w = supply.compensator_pressure, supply.pressure_rounding
    for p_load in (1e5, 4e6, p_c - supply.margin - w):
        assert supply.setting(p_load) == pytest.approx(p_load + supply.margin, rel=1e-15)
    for p_load in (p_c - supply.margin + w, 3e7):
        assert supply.setting(p_load) == pytest.approx(p_c, rel=1e-15)
    port = laws.load_sensing_port_pressure
    assert port(0.0, 9e6, 2e6, 4e5, 0.02) == 4e5
    assert port(0.5, 9e6, 2e6, 4e5, 0.02) == 9e6
    assert port(-0.5, 9e6, 2e6, 4e5, 0.02) == 2e6
    # At rest at the target: full displacement well below the setting, none at it.
    target = laws.load_sensing_displacement_target
    assert target(supply.setting(5e6) - 2 * supply.compensator_band, 5e6, supply.margin, p_c, 5e5, w) == 1.0
    assert target(supply.setting(5e6), 5e6, supply.margin, p_c, 5e5, w) == 0.0
    assert supply.displacement_rate(0.25, supply.setting(5e6), 5e6) == pytest.approx(-0.25 / supply.time_constant)


def test_load_sensing_supply_validation_and_packing() -> None:
    """Bad LS parameters are refused by name; the row carries the LS fields and ε's index; a PumpSource's does not."""
    for bad in ({"margin": -1.0}, {"time_constant": 0.0}, {"sensing_width": 1.5}, {"margin": 17e6}):
        with pytest.raises(ParameterError, match=r"LoadSensingSupply|margin|time_constant|sensing_width"):
            LoadSensingSupply(**bad)  # type: ignore[arg-type]
    supply = LoadSensingSupply(margin=1.5e6, time_constant=0.04)
    assert isinstance(supply, PumpSource)
    hyd = dataclasses.replace(default_hydraulics(), supply=supply)
    row = lay.pack_wrist_circuit(hyd, (0.1, 0.1))
    assert lay.has_load_sensing(row)
    assert (row[lay.L_LS_MARGIN], row[lay.L_LS_TAU]) == (1.5e6, 0.04)
    assert int(row[lay.L_PUMP_STATE]) == N_STATE == state.state_offsets(3, load_sensing=True).pump
    assert state.state_offsets(3, load_sensing=True).length == N_STATE + 1
    plain = lay.pack_wrist_circuit(default_hydraulics(), (0.1, 0.1))
    assert not lay.has_load_sensing(plain) and int(plain[lay.L_PUMP_STATE]) == -1
    assert state.state_offsets(3) == state.state_offsets(3, load_sensing=False)
    assert state.state_offsets(3).length == N_STATE and state.state_offsets(3).pump == -1
    scales = state.state_scales((False, False, True), load_sensing=True)
    assert np.array_equal(scales[:N_STATE], state.STATE_SCALES) and scales[N_STATE] == state.PUMP_STATE_SCALE


# --- the plant: equilibrium and Jacobian ------------------------------------------------------------
def test_load_sensing_equilibrium_is_at_rest(wrist: wristdyn.Wrist) -> None:
    """The equilibrium with an LS pump: the displacement at its target and every core rate and dε/dt zero."""
    plant = Plant(wrist.with_payload(10.0), _ls_hydraulics())
    x, _ = equilibrium_state(plant, wrist.actuator_from_joint(np.array([0.2, -0.1, 0.5])))
    assert x.shape == (N_STATE + 1,)
    assert 0.0 < x[N_STATE] < 1.0
    dx = plant.rhs(0.0, x, x[IX_U:IX_UD])
    assert np.max(np.abs(dx[IX_PS:IX_U])) < 1e-6  # the pressure states [1/s]
    assert abs(dx[N_STATE]) < 1e-6
    assert np.max(np.abs(dx[3:6])) < 1e-6


def _random_state(rng: np.random.Generator, plant: Plant) -> tuple[np.ndarray, np.ndarray]:
    """A full state off the LS equilibrium of a random pose, the displacement anywhere in (0.05, 0.95)."""
    x, u = random_plant_state(rng, plant)
    x[N_STATE] = rng.uniform(0.05, 0.95)
    return x, u


@pytest.mark.parametrize("accumulator", [False, True])
def test_load_sensing_plant_jacobian_matches_differences(wrist: wristdyn.Wrist, accumulator: bool) -> None:
    """A and B on (core, ε) equal central differences of Plant.rhs, column by column (row blocks apart)."""
    hyd = _ls_hydraulics()
    if accumulator:
        hyd = dataclasses.replace(
            hyd, supply=dataclasses.replace(hyd.supply, accumulator=wristdyn.hydraulics.Accumulator())
        )
    plant = Plant(wrist.with_payload(5.0), hyd)
    rng = np.random.default_rng(SEED + int(accumulator))
    columns = [*range(N_CORE), N_STATE]  # the linear state's entries in the full state
    floors = np.array([1e-2] * 6 + [1.0] * 7 + [0.1] * 3 + [10.0] * 3 + [0.1])
    blocks = (slice(0, 3), slice(3, 6), slice(6, N_CORE), slice(N_CORE, N_CORE + 1))
    for _ in range(4):
        x, u = _random_state(rng, plant)
        a_mat, b_mat = plant_jacobian(plant, 0.0, x, u)
        assert a_mat.shape == (N_CORE + 1, N_CORE + 1) and b_mat.shape == (N_CORE + 1, 3)
        np.testing.assert_array_equal(plant_jacobian(plant, 0.0, x[columns], u)[0], a_mat)

        def f(xx: np.ndarray, uu: np.ndarray) -> np.ndarray:
            return plant.rhs(0.0, xx, uu)[columns]

        value = f(x, u)
        steps = 1e-6 * np.maximum(np.abs(x[columns]), floors)
        for j, (col, h) in enumerate(zip(columns, steps, strict=True)):
            up, down = x.copy(), x.copy()
            up[col] += h
            down[col] -= h
            numeric = (f(up, u) - f(down, u)) / (2.0 * h)
            for block in blocks:
                rounding = 100.0 * np.finfo(float).eps * float(np.max(np.abs(value[block]))) / h
                error = float(np.max(np.abs(a_mat[block, j] - numeric[block])))
                assert error <= 1e-5 * float(np.linalg.norm(numeric[block])) + rounding, (j, block)
        for j in range(3):
            h = 1e-6 * max(abs(u[j]), 0.1)
            up, down = u.copy(), u.copy()
            up[j] += h
            down[j] -= h
            numeric = (f(x, up) - f(x, down)) / (2.0 * h)
            assert np.allclose(b_mat[:, j], numeric, rtol=1e-5, atol=1e-6 * float(np.linalg.norm(numeric)))
    assert a_mat[N_CORE, N_CORE] == pytest.approx(-1.0 / hyd.supply.time_constant)
    with pytest.raises(wristdyn.errors.InputShapeError):
        full_state(plant, x[:N_CORE])


def test_linearize_with_load_sensing(wrist: wristdyn.Wrist) -> None:
    """The linear model has 20 states with ε last; its A is plant_jacobian's at the equilibrium; x0 holds ε."""
    hyd = _ls_hydraulics()
    model = wristdyn.linearize(wrist, np.zeros(3), payload=10.0, hydraulics=hyd)
    assert model.A.shape == (N_CORE + 1, N_CORE + 1) and model.B.shape == (N_CORE + 1, 6)
    assert model.C.shape[1] == N_CORE + 1
    assert model.state_names[-1] == state.PUMP_STATE_NAME and len(model.state_names) == N_CORE + 1
    plant = Plant(wrist.with_payload(10.0), hyd)
    x, u0 = equilibrium_state(plant, wrist.actuator_from_joint(np.zeros(3)))
    assert model.x0[-1] == x[N_STATE]
    np.testing.assert_allclose(model.A, plant_jacobian(plant, 0.0, x, u0)[0], rtol=1e-12, atol=0.0)
    assert model.A[N_CORE, IX_PS] != 0.0 and model.A[IX_PS, N_CORE] > 0.0


# --- runs -------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def ls_runs(wrist: wristdyn.Wrist) -> dict[str, wristdyn.SimResult]:
    """The demo maneuver's first 0.6 s with the LS supply on the Python engine, compiled DOPRI5 and ROS34PW2."""
    hyd = _ls_hydraulics()
    ref = default_maneuver()
    runs = {}
    for key, engine, integrator in (
        ("python", "python", "dopri5"),
        ("compiled", "compiled", "dopri5"),
        ("rosenbrock", "compiled", "rosenbrock"),
    ):
        runs[key] = wristdyn.simulate(
            wrist, ref, 0.6, hydraulics=hyd, payload=DEMO_PAYLOAD, engine=engine, integrator=integrator, progress=False
        )
    return runs


def test_engines_agree_with_load_sensing(ls_runs: dict[str, wristdyn.SimResult]) -> None:
    """Python and compiled engines (DOPRI5) give the same run; the Rosenbrock W-method stays close to it."""
    py, cc, ros = ls_runs["python"], ls_runs["compiled"], ls_runs["rosenbrock"]
    np.testing.assert_allclose(cc.q, py.q, rtol=0.0, atol=1e-7)
    np.testing.assert_allclose(cc.pressures["supply"], py.pressures["supply"], rtol=1e-6)
    np.testing.assert_allclose(cc.flows["pump"], py.flows["pump"], rtol=1e-5, atol=1e-9)
    assert cc.energy["pump_energy"][-1] == pytest.approx(py.energy["pump_energy"][-1], rel=1e-6)
    np.testing.assert_allclose(ros.q, py.q, rtol=0.0, atol=1e-4)
    assert ros.energy["pump_energy"][-1] == pytest.approx(py.energy["pump_energy"][-1], rel=1e-3)


def test_balances_close_with_load_sensing(ls_runs: dict[str, wristdyn.SimResult]) -> None:
    """Energy and oil-volume balances close to 1e-6 on every engine with the LS pump's power p_S·Q_pump booked."""
    for key, result in ls_runs.items():
        assert abs(result.energy_balance()["relative_residual"]) < BALANCE, key
        assert abs(result.volume_balance()["relative_residual"]) < BALANCE, key
        assert result.energy_balance()["pump"] > 0.0


def test_pump_pressure_tracks_load_plus_margin(wrist: wristdyn.Wrist) -> None:
    """Moving the pitch cylinder open loop at a steady command: p_S − p_LS sits in [margin − band, margin].

    p_LS is recomputed from the record (its chamber pressures and spools) with the laws; the
    compensator band is the proportional droop of the LS compensator.
    """
    supply = LoadSensingSupply()
    hyd = dataclasses.replace(default_hydraulics(), supply=supply)
    result = wristdyn.simulate(
        wrist,
        np.zeros(3),
        0.5,
        hydraulics=hyd,
        payload=10.0,
        valve_commands=lambda t: np.array([0.25 if t > 0.05 else 0.0, 0.0, 0.0]),
        engine="compiled",
        progress=False,
    )
    p = result.pressures
    late = result.t > 0.3
    assert np.all(result.sd[late, 0] > 0.01)  # the pitch cylinder extends steadily
    p_t = supply.tank_pressure
    ports = [
        [laws.load_sensing_port_pressure(u, a, b, p_t, supply.sensing_width) for u, a, b in zip(*cols, strict=True)]
        for cols in (
            (result.spool[late, 0], p["pitch_a"][late], p["pitch_b"][late]),
            (result.spool[late, 1], p["swing_a"][late], p["swing_b"][late]),
            (result.spool[late, 2], p["motor_a"][late], p["motor_b"][late]),
        )
    ]
    p_load = []
    for k in range(int(late.sum())):
        value = p_t
        for i in range(3):
            value = laws.smooth_max(value, ports[i][k], supply.load_pressure_smoothing)
        p_load.append(value)
    gap = p["supply"][late] - np.array(p_load)
    assert np.all(gap <= supply.margin + 1e4), gap.max()
    assert np.all(gap >= supply.margin - supply.compensator_band - 1e4), gap.min()
    assert np.max(np.abs(np.array(p_load) - p["pitch_a"][late])) < 0.2e6  # the pitch valve feeds A, the highest
    assert abs(result.energy_balance()["relative_residual"]) < BALANCE


def test_batch_refuses_load_sensing(wrist: wristdyn.Wrist) -> None:
    """run_batch (fixed-length state rows) refuses an LS supply by name rather than run it wrong."""
    from wristdyn.sim.batch import run_batch

    with pytest.raises(UsageError, match="supply"):
        run_batch(wrist, default_maneuver(), 0.1, hydraulics=[_ls_hydraulics()])


# --- energy per duty cycle --------------------------------------------------------------------------
def test_duty_cycle_energy_of_both_supplies(wrist: wristdyn.Wrist) -> None:
    """On the demo maneuver the LS supply needs less pump energy and burns less in the valves; the figures add up."""
    figures = {}
    for name, hyd in (("constant", default_hydraulics()), ("load_sensing", _ls_hydraulics())):
        result = wristdyn.simulate(
            wrist, default_maneuver(), 2.4, hydraulics=hyd, payload=DEMO_PAYLOAD, engine="compiled", progress=False
        )
        e = duty_cycle_energy(result)
        balance = result.energy_balance()
        assert isinstance(e, DutyCycleEnergy)
        assert e.pump_energy == pytest.approx(balance["pump"], rel=1e-12)
        assert e.valve_loss == pytest.approx(balance["throttling_loss"], rel=1e-12)
        stored = sum(v for k, v in balance.items() if k.startswith("delta_"))
        total = e.valve_loss + e.relief_loss + e.other_losses + stored - balance["external_work"]
        assert total == pytest.approx(e.pump_energy, rel=1e-6)
        assert 0.0 < e.useful_work < e.pump_energy and e.efficiency == pytest.approx(e.useful_work / e.pump_energy)
        half = duty_cycle_energy(result, end=1.2)
        assert 0.0 < half.pump_energy < e.pump_energy and half.duration == pytest.approx(1.2, abs=2e-3)
        figures[name] = e
    cp, ls = figures["constant"], figures["load_sensing"]
    assert ls.pump_energy < 0.5 * cp.pump_energy
    assert ls.valve_loss < 0.5 * cp.valve_loss
    assert ls.efficiency > 2.0 * cp.efficiency
    assert ls.useful_work == pytest.approx(cp.useful_work, rel=0.2)  # the same maneuver
    with pytest.raises(UsageError):
        duty_cycle_energy(result, start=5.0)


@pytest.mark.nojit
@pytest.mark.parametrize("n", [1, 3, 4])
def test_circuit_pump_jacobian_matches_differences(n: int) -> None:
    """Circuits of n actuators with an LS pump: ∂(dx/dt)/∂(core, ε) of the circuit equals central differences.

    The core block is hydraulic_jacobian's (ε held), ε's row and column pump_jacobian's; random states
    with spools in and beyond the LS switching band, pressures 0.1–20 MPa, ε in (0, 1).
    """
    from wristdyn.hydraulics import Cylinder, RotaryMotor, ServoValve
    from wristdyn.hydraulics.circuit import circuit
    from wristdyn.hydraulics.circuit_jacobian import hydraulic_jacobian, pump_jacobian

    supply = LoadSensingSupply()
    elements = [(Cylinder(), 0.1), (Cylinder(bore=0.05), 0.12), (RotaryMotor(), 0.0), (Cylinder(), 0.08)][:n]
    fluid = default_hydraulics().fluid
    row = lay.pack_circuit(fluid, supply, [lay.Actuator(ServoValve(), e, s) for e, s in elements])
    o = state.state_offsets(n, load_sensing=True)
    core, ie = o.quadrature, o.pump
    columns = [*range(core), ie]
    rng = np.random.default_rng(SEED + n)
    p_v = fluid.vapour_pressure

    def f(x: np.ndarray) -> np.ndarray:
        dx, out = np.zeros(o.length), np.zeros(64)
        circuit(row, 0, x, np.zeros(n), dx, out, False)
        return dx[columns]

    for _ in range(8):
        x = np.zeros(o.length)
        for i, (_, stroke) in enumerate(elements):
            x[i] = rng.uniform(0.1, 0.9) * (stroke if stroke > 0.0 else 1.0)
            x[o.rate + i] = rng.uniform(-0.05, 0.05)
            for k in range(2):
                x[o.chamber + 2 * i + k] = np.log(10.0 ** rng.uniform(5.0, np.log10(2e7)))
            w = supply.sensing_width
            x[o.spool + i] = rng.uniform(-1.5 * w, 1.5 * w) if rng.uniform() < 0.6 else rng.uniform(-0.9, 0.9)
        x[o.supply] = np.log(rng.uniform(1e6, 1.7e7) - p_v)
        x[ie] = rng.uniform(0.02, 0.98)
        jx, _ = hydraulic_jacobian(row, x, np.zeros(n))
        prow, pcol = np.zeros(core + 1), np.zeros(core)
        pump_jacobian(row, 0, x, prow, pcol)
        analytic = np.zeros((core + 1, core + 1))
        analytic[:core, :core] = jx[:core]
        analytic[:core, core] = pcol
        analytic[core] = prow
        analytic[: 2 * n] = 0.0  # the mechanics' rows: the circuit leaves ṡ, s̈ to the caller
        value = f(x)
        for j, col in enumerate(columns):
            h = 1e-6 * max(abs(x[col]), 0.1)
            up, down = x.copy(), x.copy()
            up[col] += h
            down[col] -= h
            numeric = (f(up) - f(down)) / (2.0 * h)
            numeric[: 2 * n] = 0.0
            for block in (slice(o.supply, o.chamber), slice(o.chamber, o.spool), slice(core, core + 1)):
                rounding = 100.0 * np.finfo(float).eps * float(np.max(np.abs(value[block]))) / h
                error = float(np.max(np.abs(analytic[block, j] - numeric[block])))
                assert error <= 1e-5 * float(np.linalg.norm(numeric[block])) + rounding, (n, j, block)

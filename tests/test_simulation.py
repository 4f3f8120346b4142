"""Closed-loop simulation of the hydraulic wrist (wristdyn.sim.simulation, wristdyn.analysis.modal)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import wristdyn
from wristdyn.analysis.modal import modal_analysis, natural_frequencies
from wristdyn.control.controller import AngleSensors
from wristdyn.errors import JointLimitError, ParameterError, SimulationError, UsageError
from wristdyn.hydraulics import default_hydraulics
from wristdyn.sim.result import SimResult
from wristdyn.sim.simulation import equilibrium_state, simulate
from wristdyn.state import PRESSURE_NAMES
from wristdyn.trajectory import Hold, MinimumJerk

Q_HOLD = np.radians([14.0, -9.0, 20.0])
STANDARD_G = 9.80665


def _balances_close(result: SimResult, tolerance: float = 1e-3) -> None:
    energy = result.energy_balance()
    volume = result.volume_balance()
    assert abs(energy["relative_residual"]) < tolerance, energy
    assert abs(volume["relative_residual"]) < tolerance, volume


def _ring_frequency(t: np.ndarray, x: np.ndarray, guess: float) -> float:
    """Ring frequency [Hz]: least-squares fit of cubic drift + a decaying sinusoid, started from an FFT peak.

    The FFT peak is searched within a factor 2 of ``guess`` only to start the fit; the fit itself is free.
    """
    from scipy.optimize import curve_fit

    t = t - t[0]
    y = x - np.polyval(np.polyfit(t, x, 3), t)
    n = 64 * len(y)
    spectrum = np.abs(np.fft.rfft(y * np.hanning(len(y)), n))
    freqs = np.fft.rfftfreq(n, t[1] - t[0])
    band = np.nonzero((freqs > 0.5 * guess) & (freqs < 2.0 * guess))[0]
    f0 = float(freqs[band[np.argmax(spectrum[band])]])

    def model(tt, c0, c1, c2, c3, amp, decay, freq, phase):
        return (
            c0 + c1 * tt + c2 * tt**2 + c3 * tt**3 + amp * np.exp(-decay * tt) * np.sin(2 * np.pi * freq * tt + phase)
        )

    p0 = [float(np.mean(x)), 0, 0, 0, np.ptp(y) / 2, 10.0, f0, 0.0]
    lower = [-np.inf] * 4 + [0.0, -50.0, 0.5 * guess, -np.inf]
    upper = [np.inf] * 4 + [np.inf, 1e4, 2.0 * guess, np.inf]
    best = None
    for phase in np.linspace(0, 2 * np.pi, 8, endpoint=False):
        p0[-1] = phase
        try:
            popt, _ = curve_fit(model, t, x, p0=p0, bounds=(lower, upper), maxfev=20000)
        except RuntimeError:
            continue
        res = float(np.sum((model(t, *popt) - x) ** 2))
        if best is None or res < best[0]:
            best = (res, popt)
    assert best is not None, "no fit converged"
    return abs(float(best[1][6]))


@pytest.fixture(scope="module")
def held(wrist):
    """A held pose with a 10 kg payload, default hydraulics, PID + feedforward and ideal sensors."""
    return simulate(wrist, Hold(Q_HOLD), 0.8, payload=10.0, sensors=AngleSensors.ideal())


def test_hold_with_payload_balances_static_load(wrist, held):
    """After settling, the actuator force equals G_s plus the payload's weight mapped by Dᵀ·Jᵀ, within 0.5 %."""
    last = held.t > 0.6
    s = held.s[last].mean(axis=0)
    force = held.actuator_force[last].mean(axis=0)
    _, _, g_s = wrist.actuator_dynamics(s, np.zeros(3))
    q = wrist.joint_from_actuator(s)
    d, _ = wrist.actuator_ratio(s)
    weight = np.array([0.0, 0.0, 10.0 * STANDARD_G])
    static = g_s - d * (wrist.tool_jacobian(q)[:3].T @ weight)
    np.testing.assert_allclose(force[:2], static[:2], rtol=5e-3)
    # Same load from the payload-carrying model.
    _, _, g_payload = wrist.with_payload(10.0).actuator_dynamics(s, np.zeros(3))
    np.testing.assert_allclose(static, g_payload, rtol=1e-9, atol=1e-9)
    assert abs(force[2] - static[2]) < 5e-3 * abs(static[:2]).max()
    np.testing.assert_allclose(held.q[-1], Q_HOLD, atol=2e-4)
    _balances_close(held)


def test_hold_starts_in_equilibrium(held):
    """The run starts from consistent equilibrium pressures: no start-up transient."""
    early = held.t < 0.05
    assert np.abs(held.q[early] - Q_HOLD).max() < 2e-5
    for name in ("pitch_a", "pitch_b", "swing_a", "swing_b"):
        p = held.pressures[name][early]
        assert np.ptp(p) < 1e-3 * p.mean(), name


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_sealed_axis_rings_at_predicted_frequency_lossless(wrist, axis):
    """Valves closed, lossless circuit, one axis kicked: it rings at natural_frequencies within 2 %."""
    hyd = default_hydraulics().lossless()
    kick = np.zeros(3)
    kick[axis] = (30.0, 30.0, 0.5)[axis]
    result = simulate(
        wrist,
        Hold(Q_HOLD),
        0.25,
        hydraulics=hyd,
        payload=5.0,
        valve_commands=lambda t: np.zeros(3),
        disturbance=lambda t: kick if t < 0.004 else np.zeros(3),
    )
    predicted = natural_frequencies(wrist, Q_HOLD, hyd, payload=5.0)[axis]
    window = (result.t > 0.006) & (result.t < 0.006 + 8.0 / predicted)
    measured = _ring_frequency(result.t[window], result.s[window, axis], predicted)
    assert measured == pytest.approx(predicted, rel=0.02)
    _balances_close(result)
    assert result.energy_balance()["pump"] == pytest.approx(0.0, abs=1e-9)  # a closed lossless valve draws nothing


@pytest.mark.parametrize("axis", [0, 1])
def test_sealed_axis_rings_at_predicted_frequency_default(wrist, axis):
    """Valves closed with the default, lossy circuit: the ring is within 5 % of the lossless prediction.

    The kick is large enough that the rod speed (≈ 20 mm/s) is far above the friction law's 1 mm/s smoothing,
    where seal friction acts as Coulomb friction (amplitude decay) rather than as a pre-sliding damper.
    """
    kick = np.zeros(3)
    kick[axis] = 250.0
    result = simulate(
        wrist,
        Hold(Q_HOLD),
        0.25,
        payload=5.0,
        valve_commands=lambda t: np.zeros(3),
        disturbance=lambda t: kick if t < 0.003 else np.zeros(3),
    )
    predicted = natural_frequencies(wrist, Q_HOLD, default_hydraulics(), payload=5.0)[axis]
    window = (result.t > 0.005) & (result.t < 0.005 + 5.0 / predicted)  # friction stops the ring within ~5 cycles
    measured = _ring_frequency(result.t[window], result.s[window, axis], predicted)
    assert measured == pytest.approx(predicted, rel=0.05)
    _balances_close(result)


@pytest.fixture(scope="module")
def move(wrist):
    """A minimum-jerk move on all three axes at once with a 10 kg payload (default sensors, seed 0)."""
    q0 = np.radians([-10.0, 8.0, 0.0])
    q1 = np.radians([20.0, -15.0, 60.0])
    return simulate(wrist, MinimumJerk(q0, q1, 0.1, 0.6), 1.0, payload=10.0)


def test_minimum_jerk_move_tracks(move):
    """A three-axis minimum-jerk move with payload tracks its reference and settles."""
    err = np.abs(move.tracking_error)
    assert err.max() < math.radians(3.0)
    assert np.all(err[-1] < math.radians(0.1))
    assert move.cavitation_events == dict.fromkeys(move.cavitation_events, 0)
    _balances_close(move)


def test_pressures_stay_physical(move):
    """The supply stays in its compensator band; every chamber stays between tank and supply pressure.

    (A pressure above the vapour pressure and finite holds by construction: the state is ln(p − p_v) and
    a non-finite state raises. The bounds below can fail: measured chambers 4.8–11.8 MPa, supply
    15.89–16.07 MPa against a 16.1 MPa setting with a 0.5 MPa band.)
    """
    hyd = default_hydraulics()
    supply = move.pressures["supply"]
    assert np.all((supply > hyd.supply.compensator_pressure - hyd.supply.compensator_band) & (supply < 16.2e6))
    for name, p in move.pressures.items():
        assert p.max() < hyd.supply.relief_pressure + 2e6, name
        if name != "supply":
            assert np.all((p > hyd.supply.tank_pressure) & (p < supply.max())), name


def test_halving_the_tolerance_changes_q_by_less_than_1e5(wrist):
    """Halving the adaptive integrator's tolerance changes the joint angles by less than 1e-5 rad over a move."""
    ref = MinimumJerk(np.radians([0.0, 0.0, 0.0]), np.radians([12.0, -8.0, 30.0]), 0.02, 0.25)
    coarse = simulate(wrist, ref, 0.3, payload=5.0)
    fine = simulate(wrist, ref, 0.3, payload=5.0, tolerance=coarse.info["tolerance"] / 2)
    assert fine.info["steps"] > coarse.info["steps"]
    assert np.abs(fine.q - coarse.q).max() < 1e-5
    _balances_close(coarse)


def test_halving_the_rk4_step_changes_q_by_less_than_1e5(wrist):
    """With the fixed-step RK4 integrator, halving the step changes q by less than 1e-5 rad; it agrees with DOPRI5."""
    ref = MinimumJerk(np.radians([0.0, 0.0, 0.0]), np.radians([6.0, -4.0, 15.0]), 0.01, 0.1)
    coarse = simulate(wrist, ref, 0.12, integrator="rk4")
    fine = simulate(wrist, ref, 0.12, integrator="rk4", step=coarse.step / 2)
    assert fine.step == pytest.approx(coarse.step / 2)
    assert np.abs(fine.q - coarse.q).max() < 1e-5
    adaptive = simulate(wrist, ref, 0.12)
    assert np.abs(adaptive.q - fine.q).max() < 1e-5


def test_simulation_is_deterministic(wrist):
    """Two identical runs (same sensor seed) give bit-identical records."""
    ref = MinimumJerk(np.zeros(3), np.radians([5.0, 5.0, 5.0]), 0.0, 0.05)
    a = simulate(wrist, ref, 0.06)
    b = simulate(wrist, ref, 0.06)
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.pressures["supply"], b.pressures["supply"])


def test_result_is_sampled_uniformly(wrist):
    """The record is uniform at sample_rate, includes both ends, and has consistent shapes."""
    r = simulate(wrist, Hold(np.zeros(3)), 0.05, sample_rate=500.0)
    assert len(r.t) == 26
    np.testing.assert_allclose(np.diff(r.t), 1 / 500.0, rtol=1e-9)
    assert r.q.shape == r.qd.shape == r.q_ref.shape == r.s.shape == r.actuator_force.shape == (26, 3)
    assert set(r.pressures) == {"supply", "pitch_a", "pitch_b", "swing_a", "swing_b", "motor_a", "motor_b"}


def test_result_size_grows_linearly_with_records(wrist):
    """SimResult.nbytes counts every recorded array: the same bytes per record at 26 and 51 records, >= t, q, p."""
    short = simulate(wrist, Hold(np.zeros(3)), 0.05, sample_rate=500.0)
    long = simulate(wrist, Hold(np.zeros(3)), 0.10, sample_rate=500.0)
    per_record = (long.nbytes - short.nbytes) / (len(long.t) - len(short.t))
    assert per_record == pytest.approx(short.nbytes / len(short.t), rel=1e-9)
    assert per_record >= 8 * (1 + 3 + 7)


def test_open_loop_valve_command_extends_cylinder(wrist):
    """Opening the pitch valve positively extends the pitch rod and increases α (open loop)."""
    r = simulate(wrist, Hold(np.zeros(3)), 0.1, valve_commands=lambda t: np.array([0.3, 0.0, 0.0]))
    assert r.s[-1, 0] > r.s[0, 0] + 1e-3
    assert r.q[-1, 0] > r.q[0, 0]
    assert r.info["open_loop"]
    np.testing.assert_allclose(r.command[5:, 0], 0.3)
    _balances_close(r)


def test_cavitation_floor_keeps_pressure_positive(wrist):
    """A fast open-loop move stopped by slamming the valve shut hits the vapour floor, which is counted."""
    hyd = default_hydraulics()

    def commands(t: float) -> np.ndarray:
        return np.array([-1.0 if t < 0.06 else 0.0, 0.0, 0.0])

    r = simulate(wrist, Hold(np.radians([20.0, 0.0, 0.0])), 0.12, payload=20.0, valve_commands=commands)
    floor = hyd.fluid.vapour_pressure
    assert min(p.min() for p in r.pressures.values()) >= floor
    assert sum(r.cavitation_events.values()) >= 1
    assert min(r.min_pressure.values()) < floor + 10 * hyd.fluid.cavitation_width
    _balances_close(r)


def test_diverging_run_raises_simulation_error(wrist):
    """A fixed RK4 step far beyond stability makes the run diverge: SimulationError with time and state, never NaN."""
    import dataclasses

    hyd = default_hydraulics()
    stiff = dataclasses.replace(hyd, fluid=dataclasses.replace(hyd.fluid, bulk_modulus=1e13))
    stiff = dataclasses.replace(
        stiff,
        pitch_cylinder=dataclasses.replace(stiff.pitch_cylinder, wall_bulk_modulus=1e13),
        swing_cylinder=dataclasses.replace(stiff.swing_cylinder, wall_bulk_modulus=1e13),
        roll_motor=dataclasses.replace(stiff.roll_motor, wall_bulk_modulus=1e13),
    )
    ref = MinimumJerk(np.zeros(3), np.radians([10.0, 0, 0]), 0.0, 0.1)
    with pytest.raises(SimulationError) as exc:
        simulate(wrist, ref, 0.2, hydraulics=stiff, integrator="rk4", step=1e-3)
    assert 0.0 < exc.value.time <= 0.2
    assert "x1" in exc.value.state


def test_bad_references_and_arguments_are_refused(wrist):
    """References beyond the joint limits, NaN, bad durations and rates raise errors naming the field."""
    with pytest.raises(JointLimitError) as exc:
        simulate(wrist, Hold(np.radians([40.0, 0.0, 0.0])), 0.01)
    assert exc.value.name == "alpha"
    with pytest.raises(ParameterError):
        simulate(wrist, lambda t: np.array([math.nan, 0.0, 0.0]), 0.01)
    with pytest.raises(ParameterError) as exc2:
        simulate(wrist, Hold(np.zeros(3)), -1.0)
    assert exc2.value.field == "duration"
    with pytest.raises(UsageError) as exc3:  # not a multiple or divisor of the control rate: unsupported
        simulate(wrist, Hold(np.zeros(3)), 0.01, sample_rate=300.0)
    assert exc3.value.field == "sample_rate"
    with pytest.raises(ParameterError):
        simulate(wrist, Hold(np.zeros(3)), 0.01, payload=-1.0)
    with pytest.raises(ParameterError):
        simulate(wrist, Hold(np.zeros(3)), 0.01, f_tool=[1.0, 2.0])


def test_unreachable_static_load_is_refused(wrist):
    """A tool force the supply cannot hold is refused before the run with a SimulationError."""
    with pytest.raises(SimulationError, match="cannot hold"):
        simulate(wrist, Hold(np.radians([20.0, 0.0, 0.0])), 0.01, f_tool=[0.0, 2e5, 0.0])


@pytest.mark.parametrize("side", ["most", "least"])
def test_supply_limit_is_exact_to_one_newton(supply_limit, side):
    """1 N beyond the hand-computed force limit equilibrium_state refuses the load; 1 N inside it holds it.

    The limits are P·A_A − p_T·A_B − p_atm·A_rod (pushing) and p_T·A_A − P·A_B − p_atm·A_rod (pulling),
    computed in the fixture from hand areas; the error reports the same number.
    """
    plant, s0, bound, load = supply_limit(side, 1.0)
    with pytest.raises(SimulationError, match="cannot hold the static load on pitch") as exc:
        equilibrium_state(plant, s0)
    assert f"it needs {load:.1f} N, the circuit can give [" in str(exc.value)
    assert exc.value.state["required"] == pytest.approx(load, abs=1e-9)
    assert exc.value.state["highest" if side == "most" else "lowest"] == pytest.approx(bound, abs=1e-6)
    plant, s0, bound, load = supply_limit(side, -1.0)
    if side == "most":
        # At so low a supply the swing load is out of reach: the pitch check passed, the swing one fired.
        with pytest.raises(SimulationError, match="cannot hold the static load on swing"):
            equilibrium_state(plant, s0)
        return
    x, _ = equilibrium_state(plant, s0)
    p = plant.pressures(x)
    a_a, a_b, a_r = math.pi * 0.040**2 / 4, math.pi * (0.040**2 - 0.022**2) / 4, math.pi * 0.022**2 / 4
    assert p[1] * a_a - p[2] * a_b - 101325.0 * a_r == pytest.approx(load, abs=1e-3)


def test_summary_and_csv(tmp_path, move):
    """summary() reports the run in a table; to_csv writes one row per sample with named SI columns."""
    text = move.summary()
    for word in ("pitch", "swing", "roll", "energy", "residual", "cavitation"):
        assert word in text
    path = move.to_csv(tmp_path / "run.csv")
    lines = path.read_text().splitlines()
    assert len(lines) == len(move.t) + 1
    header = lines[0].split(",")
    assert header[0] == "t_s" and "p_supply_Pa" in header and "force_pitch_N" in header


def test_modal_analysis_properties(wrist):
    """Frequencies are plausible, close to the uncoupled √(k/m) per axis, drop with payload; bandwidth ratio."""
    hyd = default_hydraulics().lossless()
    m = modal_analysis(wrist, Q_HOLD, hyd, gravity_stiffness=False)
    assert np.all(m.frequencies > 5.0) and np.all(m.frequencies < 500.0)
    uncoupled = np.sqrt(np.diag(m.stiffness) / np.diag(m.mass_matrix)) / (2 * math.pi)
    np.testing.assert_allclose(m.frequencies, uncoupled, rtol=0.05)
    assert not np.allclose(m.frequencies, uncoupled, rtol=1e-6)  # the coupling is real
    np.testing.assert_allclose(m.valve_bandwidth_ratio, 60.0 / m.frequencies, rtol=1e-12)
    assert m.meets_bandwidth_rule.dtype == bool
    assert m.meets_bandwidth_rule.tolist() == [False, False, False]  # 60 Hz valves vs 77, 141, 26 Hz modes
    # Each axis uses its own valve's bandwidth (45 Hz swing, 250 Hz roll); they do not enter the modes.
    varied = dataclasses.replace(
        hyd,
        swing_valve=dataclasses.replace(hyd.swing_valve, bandwidth=45.0),
        roll_valve=dataclasses.replace(hyd.roll_valve, bandwidth=250.0),
    )
    mv = modal_analysis(wrist, Q_HOLD, varied, gravity_stiffness=False)
    np.testing.assert_allclose(mv.frequencies, m.frequencies, rtol=1e-12)
    np.testing.assert_allclose(mv.valve_bandwidth_ratio * mv.frequencies, [60.0, 45.0, 250.0], rtol=1e-12)
    assert mv.meets_bandwidth_rule.tolist() == [False, False, True]  # 250 Hz ≥ 3 × 26 Hz on roll only
    assert np.all(natural_frequencies(wrist, Q_HOLD, hyd, payload=20.0) < natural_frequencies(wrist, Q_HOLD, hyd))


def test_natural_frequency_scales_with_sqrt_of_stiffness(wrist):
    """Doubling every bulk modulus raises each hydraulic natural frequency by √2 (no gravity stiffness)."""
    import dataclasses

    hyd = default_hydraulics().lossless()
    double = dataclasses.replace(
        hyd,
        fluid=dataclasses.replace(hyd.fluid, bulk_modulus=2 * hyd.fluid.bulk_modulus),
        pitch_cylinder=dataclasses.replace(
            hyd.pitch_cylinder, wall_bulk_modulus=2 * hyd.pitch_cylinder.wall_bulk_modulus
        ),
        swing_cylinder=dataclasses.replace(
            hyd.swing_cylinder, wall_bulk_modulus=2 * hyd.swing_cylinder.wall_bulk_modulus
        ),
        roll_motor=dataclasses.replace(hyd.roll_motor, wall_bulk_modulus=2 * hyd.roll_motor.wall_bulk_modulus),
    )
    f1 = modal_analysis(wrist, Q_HOLD, hyd, gravity_stiffness=False).frequencies
    f2 = modal_analysis(wrist, Q_HOLD, double, gravity_stiffness=False).frequencies
    np.testing.assert_allclose(f2 / f1, math.sqrt(2.0), rtol=1e-9)


def test_public_api_exports_simulation():
    """The package root exports simulate, SimResult, natural_frequencies and default_hydraulics."""
    for name in ("simulate", "SimResult", "natural_frequencies", "default_hydraulics", "SimulationError"):
        assert hasattr(wristdyn, name), name


def test_plant_mechanics_without_cylinder_bodies_is_the_models(urdf_text, edit_once, tmp_path):
    """For a wrist without <cylinder> data the plant's own coordinates give the model's M_s and C_s·ṡ + G_s.

    Roll angles away from 0 and ±π/2 (the COM offsets make G_s depend on θm through cos θm and sin θm).
    """
    from wristdyn.sim.plant import Plant

    start, end = urdf_text.index("    <cylinder "), urdf_text.index("  </wristdyn>")
    path = tmp_path / "no_cylinders.urdf"
    path.write_text(edit_once(urdf_text, urdf_text[start:end], ""))
    bare = wristdyn.load(path)
    assert bare.cylinder_bodies is None
    plant = Plant(bare, default_hydraulics())
    rng = np.random.default_rng(20240611)
    for _ in range(5):
        s = np.array([0.4 * bare.linkage.pitch.stroke_max, 0.7 * bare.linkage.swing.stroke_max, 0.0])
        s[:2] *= rng.uniform(0.5, 1.3, 2)
        s[2] = rng.uniform(0.2, 1.3) * rng.choice([-1.0, 1.0])
        sd = rng.uniform(-0.05, 0.05, 3) * np.array([1.0, 1.0, 20.0])
        m_s, b_s, _, _ = plant.mechanics(0.0, s, sd)
        m_ref, c_ref, g_ref = bare.actuator_dynamics(s, sd, cylinder_inertia=False)
        np.testing.assert_allclose(m_s, m_ref, rtol=1e-10, atol=1e-12 * np.abs(m_ref).max())
        b_ref = c_ref @ sd + g_ref
        np.testing.assert_allclose(b_s, b_ref, rtol=1e-9, atol=1e-10 * np.abs(b_ref).max())


def test_equilibrium_holds_the_load_at_time_zero(wrist):
    """equilibrium_state balances the tool load at t = 0: a load ramping from f0 gives f0's equilibrium."""
    from wristdyn.sim.plant import Plant

    f0, rate = np.array([30.0, -20.0, 40.0]), np.array([200.0, 150.0, -300.0])
    s0 = wrist.actuator_from_joint(Q_HOLD)
    ramp = Plant(wrist, default_hydraulics(), lambda t: f0 + rate * t)
    constant = Plant(wrist, default_hydraulics(), lambda t: f0)
    x_ramp, u_ramp = equilibrium_state(ramp, s0)
    x_constant, u_constant = equilibrium_state(constant, s0)
    np.testing.assert_allclose(x_ramp, x_constant, rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(u_ramp, u_constant, rtol=0.0, atol=1e-12)
    later = Plant(wrist, default_hydraulics(), lambda t: f0 + rate)
    assert np.max(np.abs(equilibrium_state(later, s0)[0] - x_constant)) > 1e-3  # the load does move it


def test_equilibrium_refuses_a_solver_success_that_does_not_solve(wrist, monkeypatch):
    """A solve stopped before it converged (its start, residual ≫ 1e-6) is caught by the final check."""
    import wristdyn.sim.simulation as simulation
    from wristdyn.hydraulics import equilibrium
    from wristdyn.sim.plant import Plant

    plant = Plant(wrist, default_hydraulics())
    s0 = wrist.actuator_from_joint(Q_HOLD)

    equilibrium_state(plant, s0)  # the genuine solve passes its own check
    # The solver as plain Python reads its iteration limit at run time: with none it returns its start.
    monkeypatch.setattr(simulation, "solve_equilibrium", equilibrium.solve_equilibrium.py_func)
    monkeypatch.setattr(equilibrium, "MAX_ITERATIONS", 0)
    with pytest.raises(SimulationError, match="no static equilibrium found") as caught:
        equilibrium_state(plant, s0)
    assert set(caught.value.state) == set(PRESSURE_NAMES)


HELD_MANEUVER = MinimumJerk(np.radians([14.0, -9.0, 20.0]), np.radians([4.0, 3.0, 80.0]), duration=0.15)
"""A move on every axis, roll by 60°: a held roll's valve opens fully against its lock."""


def test_a_held_axis_stays_at_q0_while_its_chambers_pressurise(wrist):
    """Roll held while the reference turns it 60°: γ stays exactly at q0, the motor's chambers pressurise.

    The PID opens the roll valve against the lock (a pressure difference of > 1 MPa builds
    up), pitch and swing track; the compiled engine's run is the Python engine's (1e-9 rad),
    and the energy balance closes (a held axis does no work).
    """
    duration = 0.2
    runs = {
        e: simulate(wrist, HELD_MANEUVER, duration, payload=5.0, held_axes=["roll"], engine=e)
        for e in ("compiled", "python")
    }
    held, python = runs["compiled"], runs["python"]
    assert held.info["engine"] == "compiled"
    q0 = HELD_MANEUVER.sample(0.0).q
    assert np.all(held.q[:, 2] == q0[2]) and np.all(python.q[:, 2] == q0[2])
    assert np.all(held.qd[:, 2] == 0.0)
    dp = held.pressures["motor_a"] - held.pressures["motor_b"]
    assert float(np.max(np.abs(dp - dp[0]))) > 1e6  # [Pa]
    np.testing.assert_allclose(held.q, python.q, rtol=0.0, atol=1e-9)
    assert float(np.max(np.abs(held.q[:, 0] - q0[0]))) > 1e-3  # pitch moved [rad]
    _balances_close(held, 1e-6)


def test_held_axis_accelerations_are_the_locked_joint_reduced_models(wrist):
    """The free axes' s̈ with roll held equal the accelerations of Pinocchio's model with the roll joint locked.

    pin.buildReducedModel locks the roll joint at γ; its M_r q̈ + b_r(q, q̇) = τ with
    τ_j = F_j / r_j − B_j·q̇_j (r_j = dq_j/ds_j, F_j the cylinder forces) gives q̈, and
    s̈_j = (q̈_j − r'_j·ṡ_j²) / r_j. Both engines' rhs (body-less wrist, seeded states) match
    it to 1e-9 relative, with s̈ = ṡ = 0 for the roll.
    """
    import pinocchio as pin

    from wristdyn.sim import compiled_plant
    from wristdyn.sim.plant import Plant
    from wristdyn.state import IX_P

    bare = wrist.without_cylinder_bodies()
    plant = Plant(bare, default_hydraulics(), held_axes=(2,))
    cplant = compiled_plant.CompiledPlant(plant)
    model = bare.model
    roll = model.getJointId("roll")
    rng = np.random.default_rng(20261216)
    linkages = (bare.linkage.pitch, bare.linkage.swing)
    for _ in range(4):
        s = np.array([rng.uniform(0.3, 0.7) * lk.stroke_max for lk in linkages] + [rng.uniform(-1.5, 1.5)])
        x, u = equilibrium_state(plant, s)
        x[3:5] = rng.uniform(-0.05, 0.05, 2)  # free axes moving [m/s]
        x[IX_P : IX_P + 6] += rng.uniform(-0.05, 0.05, 6)  # chamber pressures off balance (log state)
        record: dict[str, float] = {}
        dx = plant.rhs(0.0, x, u, record)
        dx_compiled = cplant.rhs(0.0, x, u)
        terms = [lk.unchecked(float(s[j]))[:3] for j, lk in enumerate(linkages)]
        q = np.array([terms[0][0], terms[1][0]])
        r = np.array([terms[0][1], terms[1][1]])
        r_d = np.array([terms[0][2], terms[1][2]])
        qd = r * x[3:5]
        full = np.array([q[0], q[1], math.cos(s[2]), math.sin(s[2])])
        reduced = pin.buildReducedModel(model, [roll], full)
        data = reduced.createData()
        m_r = pin.crba(reduced, data, q)
        m_r = np.triu(m_r) + np.triu(m_r, 1).T
        b_r = pin.rnea(reduced, data, q, qd, np.zeros(2))
        forces = np.array([record["pitch_force"], record["swing_force"]])
        tau = forces / r - bare.joint_damping[:2] * qd
        qdd = np.linalg.solve(m_r, tau - b_r)
        sdd = (qdd - r_d * x[3:5] ** 2) / r
        for rates in (dx, dx_compiled):
            np.testing.assert_allclose(rates[3:5], sdd, rtol=1e-9, atol=1e-12 * float(np.max(np.abs(sdd))))
            assert rates[5] == 0.0 and rates[2] == 0.0


def test_initial_pressures_equal_to_the_equilibriums_reproduce_the_default_run_bitwise(wrist):
    """initial_pressures = a default run's first pressures, initial_spool its first spools: that run, bitwise."""
    default = simulate(wrist, HELD_MANEUVER, 0.1, payload=5.0)
    again = simulate(
        wrist,
        HELD_MANEUVER,
        0.1,
        payload=5.0,
        initial_pressures={name: p[0] for name, p in default.pressures.items()},
        initial_spool=default.spool[0],
    )
    assert np.array_equal(again.q, default.q) and np.array_equal(again.command, default.command)
    for name in default.pressures:
        assert np.array_equal(again.pressures[name], default.pressures[name])


def test_initial_pressures_away_from_equilibrium_close_the_balances_on_both_engines(wrist):
    """Pitch A at 4 MPa, the supply at 15 MPa, spools at 0: the run starts there, both engines agree, balances close.

    The energy stored in the compressed oil differs from the equilibrium's; the
    compression term books it, so the energy balance closes to 1e-6 (relative) as usual.
    """
    start = {"pitch_a": 4e6, "supply": 1.5e7}
    runs = {
        e: simulate(wrist, HELD_MANEUVER, 0.2, payload=5.0, initial_pressures=start, engine=e)
        for e in ("compiled", "python")
    }
    run = runs["compiled"]
    assert run.pressures["pitch_a"][0] == pytest.approx(4e6, rel=1e-12)
    assert run.pressures["supply"][0] == pytest.approx(1.5e7, rel=1e-12)
    assert np.all(run.spool[0] == 0.0)
    np.testing.assert_allclose(run.q, runs["python"].q, rtol=0.0, atol=1e-9)
    _balances_close(run, 1e-6)


@pytest.mark.parametrize(
    ("options", "text", "error"),
    [
        ({"held_axes": [3]}, "held_axes", UsageError),
        ({"held_axes": ["yaw"]}, "held_axes", UsageError),
        ({"held_axes": [0, "pitch"]}, "held_axes", UsageError),
        ({"held_axes": "roll"}, "held_axes", UsageError),
        ({"initial_pressures": {"tank": 1e6}}, "initial_pressures", UsageError),
        ({"initial_pressures": {"supply": -1.0}}, "initial_pressures", ParameterError),
        ({"initial_pressures": [1e6]}, "initial_pressures", UsageError),
        ({"initial_spool": [0.0, 2.0, 0.0]}, "initial_spool", ParameterError),
    ],
)
def test_invalid_starting_state_and_held_axes_raise_naming_them(wrist, options, text, error):
    """Bad held_axes, initial_pressures or initial_spool: an error naming the argument, before any work.

    A wrong axis, name or type is misuse (UsageError); a pressure or spool position out of range is
    a physical value (ParameterError).
    """
    with pytest.raises(error, match=text) as caught:
        simulate(wrist, Hold(Q_HOLD), 0.01, **options)
    assert type(caught.value) is error

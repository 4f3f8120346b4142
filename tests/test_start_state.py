"""Runs started from a logged state: simulate's qd0 with q0, initial_pressures, initial_spool (identify.start)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

import wristdyn
from wristdyn.errors import OutOfRangeError, ParameterError, UsageError
from wristdyn.identification.log import Log
from wristdyn.identification.start import logged_commands, spool_history, start_state
from wristdyn.sim.simulation import simulate
from wristdyn.state import PRESSURE_NAMES

Q0 = np.radians([10.0, -6.0, 15.0])
SEGMENT = 0.1
"""Each command is held this long [s]: the servo spools settle within it (their rates ~0 at a segment's end)."""


def _segments(seed: int, n: int) -> np.ndarray:
    """Seeded commands (n, 3) in ±0.12 [-], one per segment."""
    return np.random.default_rng(seed).uniform(-0.12, 0.12, (n, 3))


def _piecewise(rows: np.ndarray) -> Callable[[float], np.ndarray]:
    """The commands t ↦ rows[⌊t / SEGMENT⌋] (the last row after the end)."""

    def commands(t: float) -> np.ndarray:
        return rows[min(int(np.floor(t / SEGMENT + 1e-9)), rows.shape[0] - 1)]

    return commands


def _zero(t: float) -> np.ndarray:
    return np.zeros(3)


@pytest.mark.parametrize(
    ("engine", "integrator", "tolerance"),
    [("compiled", "rk4", 1e-6), ("compiled", "dopri5", 1e-11), ("python", "rk4", 1e-6)],
)
def test_a_run_from_the_state_at_t1_reproduces_the_remainder(
    wrist: wristdyn.Wrist, engine: str, integrator: str, tolerance: float
) -> None:
    """Restarted at t1 from the state a run had there (angles, rates, pressures, spools), a run gives its remainder.

    Open loop, commands held over 0.1 s segments and t1 at a segment's end (spool rates ~0, which a start
    state sets to 0): angles within 1e-9 rad and pressures within 1 Pa (rk4: the same step grid; dopri5 at
    tolerance 1e-11: its step history differs), on both engines.
    """
    duration, t1 = (0.3, 0.2) if engine == "python" else (0.6, 0.3)
    options = {"engine": engine, "integrator": integrator, "tolerance": tolerance, "q0": Q0}
    rows = _segments(3, round(duration / SEGMENT))
    first = simulate(wrist, _zero, duration, valve_commands=_piecewise(rows), **options)
    log = Log.from_result(first, rates=True, strokes=True)
    state = log.start_state(t1)
    assert state.t0 == pytest.approx(t1, abs=1e-12) and state.rates == "logged"
    assert np.max(np.abs(state.qd)) > 0.05  # moving at t1: the rates matter
    restart_options = {**options, **state.options()}
    second = simulate(wrist, _zero, duration - t1, valve_commands=logged_commands(log, t1), **restart_options)
    k = state.index
    assert second.t.size == first.t.size - k
    np.testing.assert_allclose(second.t + t1, first.t[k:], atol=1e-12)
    np.testing.assert_allclose(second.command, first.command[k:], atol=0.0)
    np.testing.assert_allclose(second.q, first.q[k:], atol=1e-9, rtol=0.0)
    for name in PRESSURE_NAMES:
        np.testing.assert_allclose(second.pressures[name], first.pressures[name][k:], atol=1.0, rtol=0.0)


def test_qd0_starts_the_joints_moving(wrist: wristdyn.Wrist) -> None:
    """qd0 is the rate at t = 0 (recorded as given) on both engines, and the python and compiled starts agree."""
    qd0 = np.array([0.3, -0.2, 0.5])
    runs = [
        simulate(wrist, _zero, 0.01, valve_commands=_zero, q0=Q0, qd0=qd0, engine=engine, integrator="rk4")
        for engine in ("compiled", "python")
    ]
    for run in runs:
        np.testing.assert_allclose(run.qd[0], qd0, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(run.q[0], Q0, atol=1e-12)
    np.testing.assert_allclose(runs[0].q, runs[1].q, atol=1e-9)


def test_qd0_is_checked(wrist: wristdyn.Wrist) -> None:
    """qd0 must be three finite rates, zero on every held axis; initial_spool_rate three finite rates."""
    with pytest.raises(ParameterError, match="initial_spool_rate"):
        simulate(wrist, _zero, 0.01, initial_spool_rate=[0.1, 0.2])
    with pytest.raises(ParameterError, match="qd0"):
        simulate(wrist, _zero, 0.01, qd0=[0.1, 0.2])
    with pytest.raises(ParameterError, match="qd0"):
        simulate(wrist, _zero, 0.01, qd0=[0.1, np.nan, 0.0])
    with pytest.raises(UsageError, match="held"):
        simulate(wrist, _zero, 0.01, qd0=[0.1, 0.2, 0.0], held_axes=("swing",))


def _sine_log(noise: float, seed: int) -> tuple[Log, np.ndarray]:
    """A 1 kHz log of q = a·sin(ωt) (+ Gaussian noise of std ``noise`` [rad]) and its true rates."""
    t = np.arange(0.0, 0.5, 1e-3)
    amplitude, omega = np.array([0.2, -0.1, 0.4]), np.array([6.0, 9.0, 4.0])
    q = amplitude * np.sin(np.outer(t, omega))
    qd = amplitude * omega * np.cos(np.outer(t, omega))
    q_noisy = q + np.random.default_rng(seed).normal(0.0, noise, q.shape) if noise else q
    p = {name: np.full(t.size, 5e6) + 1e5 * np.sin(20.0 * t) for name in PRESSURE_NAMES}
    return Log(t=t, q=q_noisy, pressures=p, command=np.zeros((t.size, 3))), qd


def test_fitted_rates_and_pressures() -> None:
    """Rates not logged come from a local quadratic: bias ~|q⃛|·span²/10 noise-free, ~3e-3 rad/s at 1e-4 rad noise.

    The pressures are the logged values (pressure_span 0) or the fit's value (within 10 Pa of the smooth signal).
    """
    log, qd = _sine_log(0.0, 1)
    for k in (0, 137, 499):
        state = start_state(log, float(log.t[k]), span=0.01)
        assert state.index == k and state.rates.startswith("fitted")
        np.testing.assert_allclose(state.qd, qd[k], atol=3e-3 if k in (0, 499) else 5e-4)
    noisy, qd = _sine_log(1e-4, 2)
    state = start_state(noisy, 0.25, span=0.02, pressure_span=0.01)
    np.testing.assert_allclose(state.qd, qd[250], atol=3e-3)
    assert state.pressures["pitch_a"] == pytest.approx(5e6 + 1e5 * np.sin(5.0), abs=10.0)
    assert start_state(noisy, 0.25).pressures["supply"] == noisy.pressures["supply"][250]
    with pytest.raises(OutOfRangeError):
        start_state(noisy, 0.6)
    with pytest.raises(ParameterError):
        start_state(noisy, 0.1, span=0.0)


def test_spool_history_follows_the_simulated_spools(wrist: wristdyn.Wrist) -> None:
    """The spool model on a closed-loop run's logged commands gives its spools and their rates (after 60 ms).

    The servo spools' exact zero-order-hold solution agrees with the engine's integration within 1e-6 in
    position, and within 5 % of the peak rate with differences of the record, once the guess at the start
    (at rest at the first command) has died out; a start state without logged spools takes them from it.
    """
    reference = wristdyn.trajectory.Sine(center=Q0, amplitude=[0.08, 0.05, 0.3], frequency=[1.5, 2.0, 1.0])
    run = simulate(wrist, reference, 0.3)
    log = Log.from_result(run)
    u, ud = spool_history(log)
    settled = run.t >= 0.06
    np.testing.assert_allclose(u[settled], run.spool[settled], atol=1e-6, rtol=0.0)
    rates = np.gradient(run.spool, run.t, axis=0)  # second-order differences of the recorded spools
    np.testing.assert_allclose(ud[settled][1:-1], rates[settled][1:-1], atol=0.05 * np.abs(rates).max())
    state = start_state(log, 0.2)
    np.testing.assert_array_equal(state.spool, u[200])
    np.testing.assert_array_equal(state.spool_rate, ud[200])


def test_logged_commands_hold_each_sample() -> None:
    """logged_commands(log, t0)(t) is the command of the last sample at or before t0 + t (a zero-order hold)."""
    t = np.arange(0.0, 0.01, 1e-3)
    command = np.column_stack([t, -t, 2 * t])
    log = Log(t=t, q=np.zeros((t.size, 3)), pressures={}, command=command)
    replay = logged_commands(log, 0.003)
    np.testing.assert_array_equal(replay(0.0), command[3])
    np.testing.assert_array_equal(replay(0.0015), command[4])
    np.testing.assert_array_equal(replay(0.002), command[5])
    np.testing.assert_array_equal(replay(1.0), command[-1])

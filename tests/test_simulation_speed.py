"""simulate()'s fixed cost: set-up done once per wrist, options checked once, open-loop commands checked at once.

Each cut must leave the results bit for bit what they were (wristdyn.sim.simulation, wristdyn.sim.compiled,
wristdyn.sim.kernels).
"""

from __future__ import annotations

import threading

import numpy as np
import pytest

import wristdyn
from wristdyn.control.controller import AngleSensors
from wristdyn.errors import SimulationError
from wristdyn.model.wrist import Wrist
from wristdyn.sim import compiled, kernels, simulation
from wristdyn.sim.commands import checked_command
from wristdyn.trajectory import Hold

POSE = np.radians([5.0, -4.0, 10.0])


@pytest.fixture(scope="module")
def wrist() -> Wrist:
    return wristdyn.load()


def test_payload_wrist_is_made_once_per_wrist_payload_and_thread(wrist):
    """_derived_wrist returns one with_payload copy per (wrist, payload, thread), the same physics as a fresh one."""
    first = simulation._derived_wrist(wrist, 3.0)
    assert simulation._derived_wrist(wrist, 3.0) is first
    assert simulation._derived_wrist(wrist, 4.0) is not first
    fresh = wrist.with_payload(3.0)
    assert fresh.total_mass == first.total_mass
    s = wrist.actuator_from_joint(POSE)
    for a, b in zip(first.actuator_dynamics(s, np.zeros(3)), fresh.actuator_dynamics(s, np.zeros(3)), strict=True):
        np.testing.assert_array_equal(a, b)
    other: list[Wrist] = []
    thread = threading.Thread(target=lambda: other.append(simulation._derived_wrist(wrist, 3.0)))
    thread.start()
    thread.join()
    assert other[0] is not first  # a Wrist's Pinocchio data is not shared between threads
    massless = simulation._derived_wrist(wrist, None)
    assert massless.cylinder_bodies is None and simulation._derived_wrist(wrist, None) is massless


def test_payload_wrist_is_made_again_after_the_wrist_changes():
    """A wrist whose damping or limit mode changed in place after a run gets a new copy that carries the change."""
    wrist = wristdyn.load()
    first = simulation._derived_wrist(wrist, 2.0)
    wrist.joint_damping[1] = 3.0
    second = simulation._derived_wrist(wrist, 2.0)
    assert second is not first and second.joint_damping[1] == 3.0
    wrist.strict_limits = True
    third = simulation._derived_wrist(wrist, 2.0)
    assert third is not second and third.strict_limits
    assert simulation._derived_wrist(wrist, 2.0) is third


def test_repeated_runs_build_no_new_wrist_and_agree_bit_for_bit(wrist, monkeypatch):
    """A second simulate() with a payload builds no Wrist; its record equals the first run's and a cold-cache run's."""
    kwargs = {"payload": 5.0, "sensors": AngleSensors.ideal(), "engine": "compiled"}
    simulation._DERIVED.clear()
    cold = wristdyn.simulate(wrist, Hold(POSE + 0.01), 0.02, **kwargs)
    built = []
    original = Wrist.__init__

    def counting(self, *args, **kw):  # type: ignore[no-untyped-def]
        built.append(1)
        original(self, *args, **kw)

    monkeypatch.setattr(Wrist, "__init__", counting)
    warm = wristdyn.simulate(wrist, Hold(POSE + 0.01), 0.02, **kwargs)
    assert built == []
    for name in ("t", "q", "qd", "s", "spool", "command", "actuator_force"):
        np.testing.assert_array_equal(getattr(warm, name), getattr(cold, name), err_msg=name)


def test_payload_check_and_compile_check_are_remembered(wrist, monkeypatch):
    """_payload_between and the compile check compare the models once per wrist pair; the answers are unchanged."""
    loaded = wrist.with_payload(2.5)
    assert kernels._payload_between(loaded, wrist) == pytest.approx(2.5, rel=1e-12)
    assert compiled._compile_error(wrist) is None
    calls = []
    monkeypatch.setattr(kernels, "_compare_payload", lambda *a: calls.append(a))
    monkeypatch.setattr(compiled.fast, "compile_model", lambda *a: calls.append(a))
    assert kernels._payload_between(loaded, wrist) == pytest.approx(2.5, rel=1e-12)
    assert compiled._compile_error(wrist) is None
    assert calls == []
    assert kernels._payload_between(wrist, wrist) == 0.0


def test_payload_copy_carries_its_payload_exactly(wrist):
    """A with_payload copy is run as its wrist with that payload exactly; another wrist's copy is compared by model.

    (m_tool + m) - m_tool rounds for most m: the sweep's and a user's construction of the same point
    agreed only to 1e-15 before the copy carried its payload as data.
    """
    rng = np.random.default_rng(11)
    for mass in rng.uniform(0.1, 30.0, size=5):
        loaded = wrist.with_payload(float(mass))
        assert loaded.payload_origin == (wrist, float(mass))
        assert kernels._payload_between(loaded, wrist) == float(mass)
        other = wristdyn.load().with_payload(float(mass))  # same model, another base object: compared numerically
        assert other.payload_origin is not None and other.payload_origin[0] is not wrist
        assert kernels._payload_between(other, wrist) == pytest.approx(float(mass), rel=1e-12)
    assert wrist.with_payload(2.0, inertia=np.eye(3) * 1e-3).payload_origin is None  # not a point mass


def test_options_are_checked_once(wrist):
    """valve_commands is probed once by the option checks, then sampled once per control instant (no second probe)."""
    times: list[float] = []

    def commands(t: float) -> np.ndarray:
        times.append(t)
        return np.zeros(3)

    result = wristdyn.simulate(wrist, Hold(POSE), 0.01, payload=5.0, valve_commands=commands, integrator="auto")
    assert result.info["integrator"] in {"auto", "dopri5", "rosenbrock"}
    assert len(times) == 1 + result.info["command_samples"]


def test_open_loop_rows_match_the_row_by_row_check():
    """Checked at once, sampled commands are clipped and counted exactly as checked_command does row by row."""
    rng = np.random.default_rng(13)
    table = rng.uniform(-1.5, 1.5, size=(40, 3))
    table[::3] *= 0.5  # some rows inside [-1, 1]
    times = np.arange(40) * 1e-3

    def commands(t: float) -> list[float]:
        return table[round(t * 1e3)].tolist()

    rows, clipped = simulation._open_loop_rows(commands, times, "valve_commands commands")
    expected = [checked_command(commands(t), "s", t, {}) for t in times.tolist()]
    np.testing.assert_array_equal(rows, np.array([e[0] for e in expected]))
    assert clipped == sum(e[1] for e in expected) and 0 < clipped < 40


@pytest.mark.parametrize(
    ("bad", "message"),
    [(np.array([0.1, np.nan, 0.0]), "non-finite"), (np.zeros(2), "shape"), ("abc", "not numeric")],
)
def test_open_loop_rows_refuse_the_first_bad_command_by_its_time(bad, message):
    """A bad sampled command is refused with checked_command's message and the first bad sample's time."""
    times = np.arange(10) * 1e-3

    def commands(t: float) -> object:
        return bad if round(t * 1e3) in (4, 7) else np.zeros(3)

    with pytest.raises(SimulationError, match=message) as info:
        simulation._open_loop_rows(commands, times, "valve_commands commands")
    assert info.value.time == pytest.approx(0.004)


def test_open_loop_rows_refuse_a_bad_command_before_a_later_exception():
    """A bad command sampled before the callable raises is refused first, as the row-by-row loop did; else it raises."""
    times = np.arange(10) * 1e-3

    def commands(t: float) -> np.ndarray:
        if round(t * 1e3) == 6:
            raise RuntimeError("boom")
        return np.full(3, np.nan) if round(t * 1e3) == 2 else np.zeros(3)

    with pytest.raises(SimulationError, match="non-finite"):
        simulation._open_loop_rows(commands, times, "valve_commands commands")

    def raising(t: float) -> np.ndarray:
        if round(t * 1e3) == 6:
            raise RuntimeError("boom")
        return np.zeros(3)

    with pytest.raises(RuntimeError, match="boom"):
        simulation._open_loop_rows(raising, times, "valve_commands commands")

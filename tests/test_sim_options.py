"""simulate()'s options as data (wristdyn.sim.options.SimulationOptions): checked once, the same run either way."""

from __future__ import annotations

import dataclasses
import inspect

import numpy as np
import pytest

import wristdyn
from wristdyn.errors import ArgumentTypeError, ParameterError, UsageError
from wristdyn.sim.options import OPTION_NAMES, SimulationOptions
from wristdyn.sim.simulation import simulate
from wristdyn.trajectory import Hold

Q_HOLD = np.radians([10.0, -5.0, 20.0])


@pytest.fixture(scope="module")
def wrist() -> wristdyn.Wrist:
    """The shipped wrist."""
    return wristdyn.load()


def test_an_options_object_and_keywords_give_the_same_run(wrist: wristdyn.Wrist) -> None:
    """SimulationOptions(payload=5, engine="python") and the same keywords: bitwise the same record; overrides win."""
    options = SimulationOptions(payload=5.0, engine="python", sample_rate=500.0)
    by_object = simulate(wrist, Hold(Q_HOLD), 0.02, options)
    by_keywords = simulate(wrist, Hold(Q_HOLD), 0.02, payload=5.0, engine="python", sample_rate=500.0)
    assert np.array_equal(by_object.q, by_keywords.q) and np.array_equal(by_object.t, by_keywords.t)
    overridden = simulate(wrist, Hold(Q_HOLD), 0.02, options, sample_rate=1000.0)
    assert len(overridden.t) == 21 and len(by_object.t) == 11  # 1 kHz and 500 Hz records over 20 ms
    assert overridden.info["payload"] == 5.0 and overridden.info["engine"] == "python"


def test_options_are_checked_on_construction_with_simulates_messages(wrist: wristdyn.Wrist) -> None:
    """An invalid option raises when the options are built, with the message simulate() gives for it."""
    with pytest.raises(ParameterError) as built:
        SimulationOptions(payload=-1.0)
    with pytest.raises(ParameterError) as called:
        simulate(wrist, Hold(Q_HOLD), 0.01, payload=-1.0)
    assert str(built.value) == str(called.value) and built.value.field == "payload"
    with pytest.raises(UsageError, match="engine"):
        dataclasses.replace(SimulationOptions(), engine="fast")
    with pytest.raises(TypeError, match="unknown_option"):
        simulate(wrist, Hold(Q_HOLD), 0.01, unknown_option=1.0)
    with pytest.raises(ArgumentTypeError, match="options"):
        simulate(wrist, Hold(Q_HOLD), 0.01, {"payload": 1.0})  # type: ignore[arg-type]


def test_simulate_signature_shows_every_option_and_the_values_are_normalised() -> None:
    """inspect.signature(simulate) lists the options as keyword-only with their defaults; held axes become indices."""
    params = inspect.signature(simulate).parameters
    assert list(params)[:4] == ["wrist", "reference", "duration", "options"]
    assert tuple(list(params)[4:]) == OPTION_NAMES and params["engine"].default == "auto"
    assert all(params[name].kind is inspect.Parameter.KEYWORD_ONLY for name in OPTION_NAMES)
    options = SimulationOptions(held_axes=["roll", 0], payload=2, world_gravity=[0, 0, -9.81])
    assert options.held_axes == (0, 2) and isinstance(options.payload, float)
    assert isinstance(options.world_gravity, np.ndarray) and options.world_gravity.shape == (3,)

"""BatchOptions: run_batch's options as one object or as keywords, checked before anything is packed."""

from __future__ import annotations

import inspect

import numpy as np
import pytest

import wristdyn
from wristdyn.control.controller import DEFAULT_GAINS, PIDGains
from wristdyn.errors import ArgumentTypeError, InputShapeError, ParameterError, UsageError
from wristdyn.hydraulics import default_hydraulics
from wristdyn.sim.batch import run_batch
from wristdyn.sim.batch_options import BATCH_OPTION_NAMES, BatchOptions


def test_rows_expand_shared_and_per_row_options() -> None:
    """One value is repeated over the rows; per-row sequences set the count; gains become three per row."""
    h = default_hydraulics()
    stiff = PIDGains(kp=50.0)
    three = (stiff, stiff, stiff)
    rows = BatchOptions(hydraulics=h, payload=[0.0, 2.5, 5.0], gains=[three, DEFAULT_GAINS, three], q0=[0.1, 0.0, 0.2])
    assert rows.rows().n == 3
    expanded = rows.rows()
    assert all(r is h for r in expanded.hydraulics)
    np.testing.assert_array_equal(expanded.payload, [0.0, 2.5, 5.0])
    assert expanded.gains[0] == (stiff, stiff, stiff) and expanded.gains[1] == DEFAULT_GAINS
    assert expanded.q0 is not None and expanded.q0.shape == (3, 3)
    assert expanded.seeds is None
    assert BatchOptions(n=4).rows().n == 4 and BatchOptions().rows().n == 1


@pytest.mark.parametrize(
    ("options", "error", "text"),
    [
        ({"payload": [1.0, -1.0]}, ParameterError, "payload"),
        ({"payload": [1.0, float("nan")]}, ParameterError, "payload"),
        ({"payload": [1.0, 2.0], "seeds": [1, 2, 3]}, UsageError, "common length"),
        ({"payload": [1.0, 2.0], "n": 3}, UsageError, "common length"),
        ({"tolerance": 0.5}, ParameterError, "tolerance"),
        ({"control_rate": 0.0}, ParameterError, "control_rate"),
        ({"sample_rate": float("inf")}, ParameterError, "sample_rate"),
        ({"integrator": "euler"}, UsageError, "integrator"),
        ({"threads": 0}, ParameterError, "threads"),
        ({"n": 0}, ParameterError, "n"),
        ({"q0": np.zeros(4)}, InputShapeError, "q0"),
        ({"gains": [1.0, 2.0]}, UsageError, "gains"),
        ({"hydraulics": [default_hydraulics(), "no"]}, ArgumentTypeError, "hydraulics"),
        ({"sensors": "encoders"}, ArgumentTypeError, "sensors"),
    ],
)
def test_bad_options_are_refused_naming_the_option(options: dict, error: type, text: str) -> None:
    """Each invalid option raises its error class, naming the option, when the options are built."""
    with pytest.raises(error, match=text):
        BatchOptions(**options)


def test_unknown_keyword_and_wrong_options_type_are_refused() -> None:
    """run_batch refuses a keyword that names no option (TypeError) and options that are not BatchOptions."""
    wrist = wristdyn.load()
    hold = wristdyn.trajectory.Hold(np.zeros(3))
    with pytest.raises(TypeError, match="payloads"):
        run_batch(wrist, hold, 0.01, payloads=[1.0])  # type: ignore[call-arg]
    with pytest.raises(ArgumentTypeError, match="options"):
        run_batch(wrist, hold, 0.01, {"payload": 1.0})  # type: ignore[arg-type]


def test_options_object_and_keywords_give_the_same_batch() -> None:
    """run_batch(options=BatchOptions(...)) and the same options as keywords run the same rows (bit for bit)."""
    wrist = wristdyn.load()
    move = wristdyn.trajectory.Hold(np.radians([5.0, -3.0, 10.0]))
    options = BatchOptions(payload=[0.0, 4.0], parallel=False)
    by_object = run_batch(wrist, move, 0.05, options)
    by_keywords = run_batch(wrist, move, 0.05, payload=[0.0, 4.0], parallel=False)
    overridden = run_batch(wrist, move, 0.05, options, payload=[4.0, 0.0])
    assert np.all(by_object.ok) and np.array_equal(by_object.final_q, by_keywords.final_q)
    np.testing.assert_array_equal(overridden.final_q[::-1], by_object.final_q)


def test_signature_lists_every_option() -> None:
    """help(run_batch) shows each BatchOptions field as a keyword with its default."""
    parameters = inspect.signature(run_batch).parameters
    assert tuple(parameters)[:4] == ("wrist", "reference", "duration", "options")
    assert tuple(parameters)[4:] == BATCH_OPTION_NAMES
    assert parameters["control_rate"].default == 1000.0

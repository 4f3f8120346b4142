"""Tests of wristdyn.identify.log: the Log container and its checks."""

from __future__ import annotations

import numpy as np
import pytest

from wristdyn.errors import InputShapeError, NonFiniteError, UnknownNameError, UsageError
from wristdyn.identify import Log


def _arrays(n: int = 5) -> dict:
    rng = np.random.default_rng(3)
    return {
        "t": np.linspace(0.0, 0.04, n),
        "q": rng.normal(size=(n, 3)),
        "pressures": {"pitch_a": 1e6 + rng.random(n)},
        "command": rng.uniform(-1, 1, size=(n, 3)),
    }


def test_log_refuses_bad_arrays() -> None:
    """Shapes, finiteness, time order and pressure names are checked, naming the field."""
    a = _arrays()
    with pytest.raises(InputShapeError, match="q"):
        Log(**{**a, "q": a["q"][:, :2]})
    bad = a["q"].copy()
    bad[2, 1] = np.nan
    with pytest.raises(NonFiniteError, match="q"):
        Log(**{**a, "q": bad})
    with pytest.raises(UsageError, match="increasing"):
        Log(**{**a, "t": a["t"][::-1]})
    with pytest.raises(UnknownNameError, match="pitch_c"):
        Log(**{**a, "pressures": {"pitch_c": a["pressures"]["pitch_a"]}})


def test_log_keeps_values() -> None:
    """A valid log stores float copies with the given values and reports its length and duration."""
    a = _arrays()
    log = Log(**a)
    assert len(log) == 5
    assert log.duration == pytest.approx(0.04, abs=1e-15)
    np.testing.assert_array_equal(log.q, a["q"])
    assert log.qd is None

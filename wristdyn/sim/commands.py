"""Valve commands from a controller or a valve_commands callable: their name in messages and their checks.

Shared by :func:`wristdyn.sim.simulation.simulate` and the driver (:mod:`wristdyn.sim.driver`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from ..errors import SimulationError

_WRIST_AXES = ("pitch", "swing", "roll")


def command_source(controller: Any, valve_commands: Callable[[float], Any] | None) -> str:
    """How warnings and errors name the source of the valve commands."""
    if valve_commands is not None:
        name = getattr(valve_commands, "__name__", type(valve_commands).__name__)
        return f"valve_commands {name}"
    return f"controller {type(controller).__name__}"


def checked_command(
    raw: Any, source: str, t: float, state: dict[str, float], names: Sequence[str] = _WRIST_AXES
) -> tuple[np.ndarray, bool]:
    """A sampled valve command (n,), clipped to [−1, 1], and whether it had to be clipped.

    Args:
        raw: What the controller (or valve_commands callable) returned.
        source: Its name in messages (:func:`command_source`).
        t: The control sample time [s].
        state: Named values shown with an error (the angles the source saw).
        names: The axes the command drives (n of them; the wrist's pitch, swing, roll by default).

    Raises:
        SimulationError: If the command is not numeric, not of shape (n,) or not finite.
    """
    try:
        command = np.asarray(raw, dtype=float)
    except (TypeError, ValueError) as exc:
        raise SimulationError(f"{source} returned a command that is not numeric: {raw!r} ({exc})", t, state) from None
    n = len(names)
    if command.shape != (n,):
        raise SimulationError(f"{source} returned a command of shape {command.shape}, expected ({n},)", t, state)
    values = command.tolist()  # scalar checks: a few times cheaper than numpy's on a few numbers
    if n == 3:  # the wrist's, once per control sample: unrolled
        c0, c1, c2 = values
        finite = math.isfinite(c0) and math.isfinite(c1) and math.isfinite(c2)
        clipped = abs(c0) > 1.0 or abs(c1) > 1.0 or abs(c2) > 1.0
    else:
        finite = all(math.isfinite(c) for c in values)
        clipped = any(abs(c) > 1.0 for c in values)
    if not finite:
        raise SimulationError(
            f"{source} returned a non-finite command {values}",
            t,
            {**state, **{f"command_{a}": float(c) for a, c in zip(names, command, strict=True)}},
        )
    if clipped:
        return np.clip(command, -1.0, 1.0), True
    return command, False

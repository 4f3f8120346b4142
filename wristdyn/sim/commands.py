"""Valve commands from a controller or a valve_commands callable: their name in messages and their checks.

Shared by :func:`wristdyn.sim.simulation.simulate` and the driver (:mod:`wristdyn.sim.driver`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from ..errors import SimulationError


def command_source(controller: Any, valve_commands: Callable[[float], Any] | None) -> str:
    """How warnings and errors name the source of the valve commands."""
    if valve_commands is not None:
        name = getattr(valve_commands, "__name__", type(valve_commands).__name__)
        return f"valve_commands {name}"
    return f"controller {type(controller).__name__}"


def checked_command(raw: Any, source: str, t: float, state: dict[str, float]) -> tuple[np.ndarray, bool]:
    """A sampled valve command (3,), clipped to [−1, 1], and whether it had to be clipped.

    Args:
        raw: What the controller (or valve_commands callable) returned.
        source: Its name in messages (:func:`command_source`).
        t: The control sample time [s].
        state: Named values shown with an error (the angles the source saw).

    Raises:
        SimulationError: If the command is not numeric, not of shape (3,) or not finite.
    """
    try:
        command = np.asarray(raw, dtype=float)
    except (TypeError, ValueError) as exc:
        raise SimulationError(f"{source} returned a command that is not numeric: {raw!r} ({exc})", t, state) from None
    if command.shape != (3,):
        raise SimulationError(f"{source} returned a command of shape {command.shape}, expected (3,)", t, state)
    c0, c1, c2 = command.tolist()  # scalar checks: a few times cheaper than numpy's on three numbers
    if not (math.isfinite(c0) and math.isfinite(c1) and math.isfinite(c2)):
        raise SimulationError(
            f"{source} returned a non-finite command {command.tolist()}",
            t,
            {**state, **{f"command_{a}": float(c) for a, c in zip(("pitch", "swing", "roll"), command, strict=True)}},
        )
    if abs(c0) > 1.0 or abs(c1) > 1.0 or abs(c2) > 1.0:
        return np.clip(command, -1.0, 1.0), True
    return command, False

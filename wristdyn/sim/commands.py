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
OPEN_LOOP_RATE = 1000.0
"""The rate at which simulate() samples a ``valve_commands`` callable [Hz]."""


class OpenLoopCommands:
    """simulate()'s ``valve_commands`` as a :class:`~wristdyn.control.controller.Controller` for the driver.

    ``update(t, …)`` returns ``valve_commands(t)`` at each control instant (every 1/:data:`OPEN_LOOP_RATE`
    s), held through the period, exactly as the Python engine samples it; the measured angles and the
    reference are not used (they are still recorded).

    Attributes:
        valve_commands: t ↦ spool commands (n,) [-].
        sample_rate: :data:`OPEN_LOOP_RATE` [Hz].
    """

    sample_rate = OPEN_LOOP_RATE

    def __init__(self, valve_commands: Callable[[float], Any]) -> None:
        """Wrap a callable t [s] ↦ spool commands (n,) [-]."""
        self.valve_commands = valve_commands

    def reset(self, t: float, q_measured: np.ndarray) -> None:
        """Nothing to reset (t [s], q_measured [rad] unused)."""

    def update(self, t: float, q_measured: np.ndarray, reference: Any) -> Any:
        """valve_commands(t) at the control instant t [s] (q_measured [rad] and reference unused)."""
        return self.valve_commands(t)


def command_source(controller: Any, valve_commands: Callable[[float], Any] | None) -> str:
    """How warnings and errors name the source of the valve commands."""
    if valve_commands is None and isinstance(controller, OpenLoopCommands):
        valve_commands = controller.valve_commands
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


def checked_commands(raw: Sequence[Any], instants: Sequence[float], source: str) -> tuple[np.ndarray, int]:
    """:func:`checked_command` over sampled wrist commands: the rows (m, 3) clipped to [−1, 1], and how many were.

    All at once when every sample is a finite (3,) command; otherwise row by row through
    :func:`checked_command`, which refuses the first bad one with its message and time.

    Args:
        raw: What the source returned at each of the first len(raw) instants.
        instants: The control sample times [s].
        source: The commands' name in messages (:func:`command_source`).

    Raises:
        SimulationError: If a command is not numeric, not of shape (3,) or not finite.
    """
    try:
        rows = np.array(raw, dtype=float)
    except (TypeError, ValueError):
        rows = None
    if rows is not None and rows.shape == (len(raw), 3) and np.all(np.isfinite(rows)):
        outside = np.any(np.abs(rows) > 1.0, axis=1)
        rows[outside] = np.clip(rows[outside], -1.0, 1.0)
        return rows, int(np.count_nonzero(outside))
    checked, n_clipped = np.zeros((len(raw), 3)), 0
    for r, (tk, value) in enumerate(zip(instants, raw, strict=False)):
        checked[r], clipped = checked_command(value, source, tk, {})
        n_clipped += clipped
    return checked, n_clipped

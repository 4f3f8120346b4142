"""Exceptions raised by wristdyn.

Every error derives from :class:`WristdynError`. Errors about a value carry the
offending value and, where one exists, the valid range, so that a message such as
``stroke x1 = 0.091 m is outside [0, 0.0764] m`` tells the user what to change.
"""

from __future__ import annotations

from typing import Any


class WristdynError(Exception):
    """Root of every exception raised by wristdyn."""


class InputShapeError(WristdynError, ValueError):
    """An array argument has the wrong shape.

    Attributes:
        name: Argument name.
        shape: Shape that was given.
        expected: Shape that was expected, as text.
    """

    def __init__(self, name: str, shape: tuple[int, ...], expected: str) -> None:
        self.name = name
        self.shape = shape
        self.expected = expected
        super().__init__(f"{name} has shape {shape}, expected {expected}")


class NonFiniteError(WristdynError, ValueError):
    """An input contains NaN or infinity.

    Attributes:
        name: Argument name.
        value: The offending value.
    """

    def __init__(self, name: str, value: Any) -> None:
        self.name = name
        self.value = value
        super().__init__(f"{name} contains a non-finite value: {value!r}")


class OutOfRangeError(WristdynError, ValueError):
    """A value lies outside its valid closed range [lower, upper].

    Attributes:
        name: Name of the quantity.
        value: The offending value.
        lower: Lower bound of the valid range.
        upper: Upper bound of the valid range.
        unit: Unit of the quantity, e.g. ``"rad"``.
    """

    def __init__(self, name: str, value: float, lower: float, upper: float, unit: str = "") -> None:
        self.name = name
        self.value = value
        self.lower = lower
        self.upper = upper
        self.unit = unit
        u = f" {unit}" if unit else ""
        super().__init__(f"{name} = {value:.10g}{u} is outside [{lower:.10g}, {upper:.10g}]{u}")


class JointLimitError(OutOfRangeError):
    """A joint angle lies outside the joint's limits."""


class StrokeRangeError(OutOfRangeError):
    """A cylinder stroke lies outside [0, S]."""


class ParameterError(WristdynError, ValueError):
    """A physical parameter is invalid (non-physical, non-finite, inconsistent).

    Attributes:
        field: Name of the parameter.
        value: The offending value.
        valid: Description of the valid range.
    """

    def __init__(self, field: str, value: Any, valid: str) -> None:
        self.field = field
        self.value = value
        self.valid = valid
        super().__init__(f"{field} = {value!r} is invalid: must be {valid}")


class ConfigError(ParameterError):
    """A value in a set-up file (``wristdyn simulate FILE``) is unknown or invalid.

    The message names the file, the ``table.key``, the value as the user wrote it
    (degrees for ``*_deg`` keys, MPa for ``*_MPa``) and the allowed range.

    Attributes:
        file: The set-up file (None if not known yet).
        key: ``table.key`` (or ``table`` for a whole table).
        value: The value as written in the file.
        valid: Description of the valid range, in the unit of the key.
    """

    def __init__(self, file: Any, key: str, value: Any, valid: str, *, problem: str | None = None) -> None:
        self.file = file
        self.key = key
        self.problem = problem
        ValueError.__init__(self)  # message set below; ParameterError's would repr numpy scalars
        self.field = key
        self.value = value
        self.valid = valid
        what = problem if problem is not None else f"{key} = {_plain(value)} is invalid"
        where = f"{file}: " if file is not None else ""
        self.args = (f"{where}{what}: must be {valid}",)


def _plain(value: Any) -> str:
    """A value as a user would write it: plain numbers and lists, no numpy reprs (``[1.5, 2, 0]``)."""
    if hasattr(value, "tolist") and not isinstance(value, str):
        value = value.tolist()
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:.10g}"
    if isinstance(value, int | str):
        return repr(value) if isinstance(value, str) else str(value)
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_plain(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k} = {_plain(v)}" for k, v in value.items()) + "}"
    return repr(value)


class GeometryError(WristdynError, ValueError):
    """The wrist's kinematic structure or linkage geometry is not usable.

    Raised when the pitch and swing axes do not meet, a linkage is not planar, a
    linkage triangle cannot be closed, or it comes near a dead point.
    """


class URDFError(WristdynError, ValueError):
    """A URDF is malformed or describes a non-physical robot.

    Attributes:
        findings: One entry per problem, each naming the element and the value.
    """

    def __init__(self, source: str, findings: list[Any]) -> None:
        self.source = source
        self.findings = list(findings)
        lines = "\n".join(f"  - {f}" for f in self.findings)
        super().__init__(f"{source}: {len(self.findings)} problem(s):\n{lines}")


__all__ = [
    "ConfigError",
    "GeometryError",
    "InputShapeError",
    "JointLimitError",
    "NonFiniteError",
    "OutOfRangeError",
    "ParameterError",
    "SimulationError",
    "StrokeRangeError",
    "URDFError",
    "WristdynError",
]


class SimulationError(WristdynError, RuntimeError):
    """A simulation diverged or left the model's validity range.

    Attributes:
        time: Simulation time at which it happened [s].
        state: Named state values at that time (SI units).
    """

    def __init__(self, message: str, time: float, state: dict[str, float]) -> None:
        self.time = time
        self.state = dict(state)
        shown = ", ".join(f"{k}={v:.6g}" for k, v in self.state.items())
        super().__init__(f"t = {time:.6f} s: {message}\n  state: {shown}")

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

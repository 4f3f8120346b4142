"""Exceptions raised by wristdyn.

Every error derives from :class:`WristdynError`. Errors about a value carry the
offending value and, where one exists, the valid range, so that a message such as
``stroke x1 = 0.091 m is outside [0, 0.0764] m`` tells the user what to change.

A wrong *type* of argument (a string, None, a bool where a number is expected) is
API misuse rather than a bad physical value: :class:`ArgumentTypeError`, both a
:class:`ParameterError` and a :class:`TypeError`, names the argument, the type
received and what was expected. The public entry points validate their arguments
once, at the boundary, with the checks at the end of this module
(:func:`real_number`, :func:`real_array`, :func:`boolean`, :func:`function`,
:func:`choice`), so that no raw TypeError, ValueError or AttributeError escapes.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable
from typing import Any

import numpy as np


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


def _shown(value: Any, limit: int = 120) -> str:
    """The repr of a value, shortened to ``limit`` characters (large arrays, long strings)."""
    try:
        text = repr(value)
    except Exception:  # a broken __repr__ must not hide the real error
        text = f"<{type(value).__name__} object>"
    return text if len(text) <= limit else text[: limit - 3] + "..."


class ArgumentTypeError(ParameterError, TypeError):
    """An argument has the wrong type: API misuse rather than a bad physical value.

    A :class:`ParameterError` (so ``except ParameterError`` keeps catching it) and a
    :class:`TypeError` (as Python raises for a wrong type).

    Attributes:
        field: Argument name.
        value: The offending value.
        valid: What was expected, as text.
        received: Name of the type that was given.
    """

    def __init__(self, field: str, value: Any, valid: str) -> None:
        self.field = field
        self.value = value
        self.valid = valid
        self.received = type(value).__name__
        Exception.__init__(self, f"{field} must be {valid}; got {self.received} {_shown(value)}")


class UnknownNameError(ParameterError, KeyError):
    """A name (frame, joint) that the model does not have.

    A :class:`ParameterError` and a :class:`KeyError` (as a failed lookup raises).

    Attributes:
        field: Argument name.
        value: The unknown name.
        valid: The names that exist, as text.
    """

    def __init__(self, field: str, value: Any, valid: str) -> None:
        self.field = field
        self.value = value
        self.valid = valid
        Exception.__init__(self, f"unknown {field} {_shown(value)}; {valid}")

    def __str__(self) -> str:
        return str(self.args[0])  # not KeyError's quoted repr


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
    "ArgumentTypeError",
    "BrowserNotFoundError",
    "ConfigError",
    "GeometryError",
    "InputShapeError",
    "JointLimitError",
    "NonFiniteError",
    "OutOfRangeError",
    "ParameterError",
    "RenderError",
    "SimulationError",
    "StrokeRangeError",
    "URDFError",
    "UnknownNameError",
    "ViewerError",
    "WristdynError",
]


class ViewerError(WristdynError, RuntimeError):
    """The meshcat viewer could not be started, reached or used."""


class RenderError(WristdynError, RuntimeError):
    """Headless Chromium failed to render a page."""


class BrowserNotFoundError(RenderError):
    """No Chromium executable was found (the message says how to install one)."""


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


# --- argument checks shared by the public entry points ---------------------------------------
_REAL_KINDS = frozenset("iuf")  # numpy dtype kinds accepted as real numbers (not bool, complex, str, object)
_F64 = np.dtype(np.float64)


def is_real(value: Any) -> bool:
    """True for a real number: int, float, numpy real scalar or 0-d real array; not bool, str or complex."""
    if isinstance(value, bool | np.bool_):
        return False
    if isinstance(value, numbers.Real):
        return True
    return isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in _REAL_KINDS


def real_number(
    name: str,
    value: Any,
    valid: str,
    *,
    lower: float = -math.inf,
    upper: float = math.inf,
    lower_open: bool = False,
    upper_open: bool = False,
) -> float:
    """A finite real argument within [lower, upper] (or open ends), as a float.

    Args:
        name: Argument name, for the message.
        value: The argument.
        valid: What is valid, with the unit, e.g. ``"finite and > 0 [s]"``.
        lower: Lower bound.
        upper: Upper bound.
        lower_open: Exclude the lower bound.
        upper_open: Exclude the upper bound.

    Raises:
        ArgumentTypeError: If value is not a real number (a str, None, bool, array, ...).
        ParameterError: If it is NaN, infinite or outside the bounds.
    """
    if not is_real(value):
        raise ArgumentTypeError(name, value, f"a real number ({valid})")
    x = float(value)
    if not math.isfinite(x) or x < lower or x > upper or (lower_open and x == lower) or (upper_open and x == upper):
        raise ParameterError(name, value, valid)
    return x


def real_array(name: str, value: Any, expected: str) -> np.ndarray:
    """An array argument of real numbers as float64 (no shape or finiteness check; no copy if already float64).

    Args:
        name: Argument name, for the message.
        value: The argument (array, nested sequence, scalar).
        expected: What is expected, e.g. ``"shape (3,) [rad]"``.

    Raises:
        ArgumentTypeError: If value is None, contains strings, bools, complex numbers or
            other objects, or is a ragged nested sequence.
    """
    cls = value.__class__
    if cls is np.ndarray:
        raw = value
    elif cls is not list and cls is not tuple and (value is None or isinstance(value, (str, bytes))):
        raise ArgumentTypeError(name, value, f"real numbers, {expected}")
    else:
        try:
            raw = np.asarray(value)
        except (TypeError, ValueError):  # ragged nested sequences, objects numpy cannot hold
            raise ArgumentTypeError(name, value, f"real numbers, {expected}") from None
    dtype = raw.dtype
    if dtype is _F64:
        return raw
    if dtype.kind not in _REAL_KINDS:
        raise ArgumentTypeError(name, value, f"real numbers, {expected}")
    return raw.astype(np.float64)


def boolean(name: str, value: Any) -> bool:
    """A bool argument (Python or numpy bool).

    Raises:
        ArgumentTypeError: For anything else (1, "yes", None, ...).
    """
    if isinstance(value, bool | np.bool_):
        return bool(value)
    raise ArgumentTypeError(name, value, "True or False")


def function(name: str, value: Any, valid: str) -> Callable[..., Any]:
    """A callable argument.

    Raises:
        ArgumentTypeError: If value is not callable.
    """
    if not callable(value):
        raise ArgumentTypeError(name, value, valid)
    return value


def choice(name: str, value: Any, options: tuple[str, ...]) -> str:
    """One of a few string options.

    Raises:
        ArgumentTypeError: If value is not a str.
        ParameterError: If it is not one of the options.
    """
    shown = " or ".join(f'"{o}"' for o in options)
    if not isinstance(value, str):
        raise ArgumentTypeError(name, value, shown)
    if value not in options:
        raise ParameterError(name, value, shown)
    return value

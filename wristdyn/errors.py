"""Exceptions raised by wristdyn.

Every error derives from :class:`WristdynError`. Errors about a value carry the
offending value and, where one exists, the valid range, so that a message such as
``stroke x1 = 0.091 m is outside [0, 0.0764] m`` tells the user what to change.

Which class means what:

* :class:`ParameterError` -- a *physical* value is invalid: a negative mass, a rod
  not thinner than its bore, a non-physical inertia, a pressure or a time out of its
  range (:class:`ConfigError` for a value in a set-up file).
* :class:`UsageError` -- the *call* is wrong, not a physical value: a wrong type,
  shape, option name or combination of arguments, an unsupported configuration, a
  file that is not in the expected format. Its subclasses:
  :class:`ArgumentTypeError` (a wrong type, also a :class:`TypeError`),
  :class:`UnknownNameError` (a frame, joint, arm name that does not exist, also a
  :class:`KeyError`), :class:`InputShapeError` (an array of the wrong shape) and
  :class:`ModelError` (the model given cannot do what was asked: a wrist without
  cylinder bodies, a joint type the compiled kernels do not support).
* :class:`OutOfRangeError` (:class:`JointLimitError`, :class:`StrokeRangeError`),
  :class:`NonFiniteError`, :class:`GeometryError`, :class:`URDFError`,
  :class:`UnstablePoseError` -- a value, a geometry, a file or a pose that the
  physics rejects.
* :class:`SimulationError` -- a run diverged; :class:`MissingDependencyError` -- an
  optional package or data set is not installed; :class:`CacheError` -- the
  generated-code directory cannot be written or read; :class:`ViewerError`,
  :class:`RenderError`, :class:`BrowserNotFoundError` -- the viewer or Chromium.

Changed in this version: :class:`ArgumentTypeError` and :class:`UnknownNameError`
were subclasses of :class:`ParameterError`; they are now subclasses of
:class:`UsageError` (still a :class:`TypeError` and a :class:`KeyError`, and both
still :class:`ValueError`), so ``except ParameterError`` no longer catches a wrong
type or an unknown name. Catch :class:`WristdynError` (or ``ValueError``) for
both kinds. A wrong option name (``engine``, ``integrator``), a wrong shape, a
callable where a constant is needed and a wrist without cylinder bodies, formerly
reported as :class:`ParameterError`, are :class:`UsageError` now.

The public entry points validate their arguments once, at the boundary, with the
checks at the end of this module (:func:`real_number`, :func:`real_array`,
:func:`boolean`, :func:`function`, :func:`choice`), so that no raw TypeError,
ValueError or AttributeError escapes.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable
from typing import Any

import numpy as np


class WristdynError(Exception):
    """Root of every exception raised by wristdyn."""


class UsageError(WristdynError, ValueError):
    """The call is wrong -- a wrong type, shape, name or combination of arguments -- not a physical value.

    Raised for an unknown option (``engine="fast"``), an argument that cannot be used
    with another (a callable ``f_tool`` for the compiled engine), an unsupported
    configuration or a file that is not in the expected format. Same constructor and
    message as :class:`ParameterError`: ``engine = 'fast' is invalid: must be "auto",
    "python" or "compiled"``.

    Attributes:
        field: Argument name.
        value: The offending value.
        valid: What is accepted, as text.
    """

    def __init__(self, field: str, value: Any, valid: str) -> None:
        self.field = field
        self.value = value
        self.valid = valid
        super().__init__(f"{field} = {_shown(value)} is invalid: must be {valid}")


class InputShapeError(UsageError):
    """An array argument has the wrong shape.

    A :class:`UsageError` (and so a ValueError); ``field``, ``value`` and ``valid``
    repeat ``name``, ``shape`` and ``expected``.

    Attributes:
        name: Argument name.
        shape: Shape that was given.
        expected: Shape that was expected, as text.
    """

    def __init__(self, name: str, shape: tuple[int, ...], expected: str) -> None:
        self.name = name
        self.shape = shape
        self.expected = expected
        self.field, self.value, self.valid = name, shape, expected
        Exception.__init__(self, f"{name} has shape {shape}, expected {expected}")


class ModelError(UsageError):
    """The model given cannot do what was asked.

    A wrist without cylinder bodies where the cylinders' own inertia or the compiled
    engine needs them, a joint type or layout the compiled kernels do not support, a
    wrist whose gravity is not along +z0 for the paper's formulas, an arm whose data
    does not fit its model.

    Attributes:
        field: What of the model is wrong (``"wrist"``, ``"joint 2 'roll'"``, ...).
        value: The offending value.
        valid: What is needed, as text.
    """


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


class ArgumentTypeError(UsageError, TypeError):
    """An argument has the wrong type: API misuse rather than a bad physical value.

    A :class:`UsageError` and a :class:`TypeError` (as Python raises for a wrong
    type). It was a :class:`ParameterError` before; ``except ParameterError`` no
    longer catches it.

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


class UnknownNameError(UsageError, KeyError):
    """A name (frame, joint, arm) that does not exist.

    A :class:`UsageError` and a :class:`KeyError` (as a failed lookup raises). It was
    a :class:`ParameterError` before; ``except ParameterError`` no longer catches it.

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


class UnstablePoseError(WristdynError, ValueError):
    """A pose is statically unstable, so an analysis that needs a stable equilibrium has none.

    Attributes:
        q: The pose (alpha, beta, gamma) [rad].
        eigenvalue: The smallest stiffness eigenvalue of K v = lambda M v (<= 0) [1/s^2].
    """

    def __init__(self, q: Any, eigenvalue: float) -> None:
        self.q = q
        self.eigenvalue = eigenvalue
        super().__init__(
            f"pose q = {_shown(q)} rad is statically unstable: stiffness eigenvalue {eigenvalue:.3g} 1/s^2, must be > 0"
        )


class MissingDependencyError(WristdynError, RuntimeError):
    """An optional package, data set or source-checkout file is not installed or not found.

    Attributes:
        dependency: What is missing (``"example-robot-data"``, ``"benchmarks"``).
        value: The offending value (a configured path, a missing file), or None.
        hint: How to install it.
    """

    def __init__(self, dependency: str, problem: str, hint: str, value: Any = None) -> None:
        self.dependency = dependency
        self.value = value
        self.hint = hint
        super().__init__(f"{problem}; {hint}")


class CacheError(WristdynError, RuntimeError):
    """The directory for generated code cannot be written, or a generated file cannot be imported.

    Attributes:
        value: The directory or directories tried, or the file.
    """

    def __init__(self, problem: str, value: Any) -> None:
        self.value = value
        super().__init__(f"{problem}: {value}")


__all__ = [
    "ArgumentTypeError",
    "BrowserNotFoundError",
    "CacheError",
    "ConfigError",
    "GeometryError",
    "InputShapeError",
    "JointLimitError",
    "MissingDependencyError",
    "ModelError",
    "NonFiniteError",
    "OutOfRangeError",
    "ParameterError",
    "RenderError",
    "SimulationError",
    "StrokeRangeError",
    "URDFError",
    "UnknownNameError",
    "UnstablePoseError",
    "UsageError",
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
        UsageError: If it is not one of the options.
    """
    shown = " or ".join(f'"{o}"' for o in options)
    if not isinstance(value, str):
        raise ArgumentTypeError(name, value, shown)
    if value not in options:
        raise UsageError(name, value, shown)
    return value

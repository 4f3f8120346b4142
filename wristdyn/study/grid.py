"""The parameter grid of a sweep: its keys, checked against the base set-up, and one point's set-up.

A key names one scalar of the set-up (:data:`ROUTES`):

* ``"payload"``: the mass at the tool point P [kg];
* ``"design.<field>"``: a field of the :class:`~wristdyn.design.description.WristDesign` (nested fields with
  dots: ``"design.pitch_cylinder.barrel_mass"``), the wrist then built from that design;
* ``"hydraulics.<element>.<field>"``: a field of one element of the
  :class:`~wristdyn.hydraulics.HydraulicParameters` (``"hydraulics.pitch_cylinder.bore"``);
* ``"controller.<gain>"``: a :class:`~wristdyn.control.controller.PIDGains` field on every axis, or on one
  with an index (``"controller.kp[0]"``: pitch); also ``"controller.sample_rate"``, ``"controller.feedforward"``;
* ``"reference.<field>"``: a field of the reference's dataclass (``"reference.duration"``), one entry of an
  array field with an index (``"reference.q1[1]"``: β's end angle);
* ``"options.<field>"``: a :class:`~wristdyn.sim.options.SimulationOptions` field (``"options.tolerance"``).

Every change is a ``dataclasses.replace`` (nested ones too), so each value is checked by the dataclass itself:
a value it refuses is that point's failure, not the sweep's.
"""

from __future__ import annotations

import dataclasses
import difflib
import itertools
import math
import re
from collections.abc import Iterator, Mapping, Sequence
from typing import Any

import numpy as np

from ..errors import ArgumentTypeError, UnknownNameError, UsageError

ROUTES = ("payload", "design", "hydraulics", "controller", "reference", "options")
"""The first part of every grid key."""

CONTROLLER_FIELDS = ("kp", "ki", "kd", "derivative_filter", "output_limit", "sample_rate", "feedforward")
"""What ``controller.<name>`` may set: the PIDGains fields (per axis), the control rate [Hz] and feedforward."""

PER_AXIS_GAINS = ("kp", "ki", "kd", "derivative_filter", "output_limit")
"""The controller fields that have one value per axis (an index picks one axis)."""

OPTION_EXCLUDED = ("hydraulics", "controller", "payload", "progress")
"""SimulationOptions fields a grid does not set as ``options.<field>``: they have their own routes."""

_INDEX = re.compile(r"^(.*)\[(\d+)\]$")


@dataclasses.dataclass(frozen=True)
class Key:
    """One grid key, parsed.

    Attributes:
        text: The key as written.
        route: Its first part (one of :data:`ROUTES`).
        path: The field names after the route (empty for ``payload``).
        index: The array entry it sets, or None for the whole field.
    """

    text: str
    route: str
    path: tuple[str, ...]
    index: int | None


def _did_you_mean(name: str, allowed: Sequence[str]) -> str:
    close = difflib.get_close_matches(name, list(allowed), n=1)
    return f"; did you mean {close[0]!r}?" if close else ""


def _unknown(key: str, name: str, allowed: Sequence[str], where: str) -> UnknownNameError:
    return UnknownNameError(
        "grid key", key, f"{where}: one of {', '.join(allowed)}{_did_you_mean(name, allowed)} (unknown {name!r})"
    )


def _field_names(obj: Any) -> tuple[str, ...]:
    return tuple(f.name for f in dataclasses.fields(obj) if f.init)


def _check_path(key: str, obj: Any, path: tuple[str, ...], where: str) -> Any:
    """The value at ``path`` in the nested dataclass ``obj``, or an error naming the unknown part."""
    for depth, name in enumerate(path):
        if not dataclasses.is_dataclass(obj) or isinstance(obj, type):
            shown = ".".join((where, *path[:depth]))
            raise UsageError("grid key", key, f"a field path: {shown} is a value, not a dataclass with fields")
        names = _field_names(obj)
        if name not in names:
            raise _unknown(key, name, names, ".".join((where, *path[:depth])))
        obj = getattr(obj, name)
    return obj


def parse_key(text: Any) -> Key:
    """Split a grid key into route, field path and index.

    Raises:
        ArgumentTypeError: If the key is not a string.
        UnknownNameError: If its route is unknown (with the closest one).
    """
    if not isinstance(text, str):
        raise ArgumentTypeError("grid key", text, "a string such as 'payload' or 'hydraulics.supply.pressure'")
    body, index = text, None
    match = _INDEX.match(text)
    if match:
        body, index = match.group(1), int(match.group(2))
    route, *path = body.split(".")
    if route not in ROUTES:
        raise _unknown(text, route, ROUTES, "the first part of a grid key")
    if (route == "payload") != (not path):
        valid = "'payload' alone" if route == "payload" else f"'{route}.<field>'"
        raise UsageError("grid key", text, valid)
    return Key(text, route, tuple(path), index)


def check_key(key: Key, base: Mapping[str, Any]) -> None:
    """Check that the key names a scalar of the base set-up.

    Args:
        key: The parsed key.
        base: ``design``, ``hydraulics``, ``reference`` and ``options`` (a SimulationOptions) of the sweep.

    Raises:
        UnknownNameError: If a field is unknown (listing the allowed ones, with the closest).
        UsageError: If the key does not name one scalar (an index out of range, an index on a scalar).
    """
    if key.route == "payload":
        value: Any = 0.0
    elif key.route == "controller":
        if len(key.path) != 1 or key.path[0] not in CONTROLLER_FIELDS:
            raise _unknown(key.text, ".".join(key.path), CONTROLLER_FIELDS, "controller")
        if key.index is not None and (key.path[0] not in PER_AXIS_GAINS or key.index > 2):
            raise UsageError("grid key", key.text, "an axis index 0, 1 or 2 on a per-axis gain")
        return
    elif key.route == "options":
        names = tuple(n for n in _field_names(base["options"]) if n not in OPTION_EXCLUDED)
        if len(key.path) != 1 or key.path[0] not in names:
            raise _unknown(key.text, ".".join(key.path), names, "options")
        value = getattr(base["options"], key.path[0])
    else:
        obj = base[key.route]
        if not dataclasses.is_dataclass(obj):
            raise UsageError("grid key", key.text, f"a {key.route} that is a dataclass (got {type(obj).__name__})")
        value = _check_path(key.text, obj, key.path, key.route)
    if key.index is None:
        if dataclasses.is_dataclass(value):
            names = _field_names(value)
            raise UsageError("grid key", key.text, f"a scalar field: one of {key.text}.{{{', '.join(names)}}}")
        if np.ndim(value) > 0:
            raise UsageError("grid key", key.text, f"one entry of the array field: {key.text}[i]")
    elif not (np.ndim(value) == 1 and key.index < np.shape(value)[0]):
        raise UsageError("grid key", key.text, f"an index within the array field's {np.size(value)} entries")


def _scalar(value: Any) -> bool:
    if isinstance(value, bool | str | np.bool_ | np.str_):
        return True
    return isinstance(value, int | float | np.integer | np.floating) and math.isfinite(float(value))


def checked_grid(grid: Any, base: Mapping[str, Any]) -> tuple[tuple[Key, ...], tuple[tuple[Any, ...], ...]]:
    """The grid's keys (parsed, checked) and values (each a non-empty tuple of scalars).

    Args:
        grid: Mapping parameter key → values.
        base: The base set-up (see :func:`check_key`).

    Raises:
        ArgumentTypeError: If the grid is not a mapping, or values are not sequences.
        UnknownNameError: For an unknown key, with the allowed ones and the closest.
        UsageError: For a key that is not a scalar, empty or repeated values, or non-scalar values.
    """
    if not isinstance(grid, Mapping) or not grid:
        raise ArgumentTypeError("grid", grid, "a non-empty mapping parameter key -> values")
    keys: list[Key] = []
    values: list[tuple[Any, ...]] = []
    for text, raw in grid.items():
        key = parse_key(text)
        check_key(key, base)
        if isinstance(raw, str | bytes) or not isinstance(raw, Sequence | np.ndarray):
            raise ArgumentTypeError(f"grid[{text!r}]", raw, "a sequence of values (a list, tuple or 1-D array)")
        items = tuple(v.item() if isinstance(v, np.generic) else v for v in raw)
        if not items or not all(_scalar(v) for v in items):
            raise UsageError(f"grid[{text!r}]", raw, "a non-empty sequence of finite numbers, booleans or strings")
        if len(set(items)) != len(items):
            raise UsageError(f"grid[{text!r}]", raw, "distinct values (each is one coordinate)")
        keys.append(key)
        values.append(items)
    return tuple(keys), tuple(values)


def points(values: Sequence[Sequence[Any]]) -> Iterator[tuple[Any, ...]]:
    """The full factorial product of the values, the last key varying fastest (C order)."""
    return itertools.product(*values)


def _set(obj: Any, path: tuple[str, ...], index: int | None, value: Any) -> Any:
    """A copy of the nested dataclass ``obj`` with the field at ``path`` (entry ``index``) set to ``value``."""
    head = path[0]
    current = getattr(obj, head)
    if len(path) > 1:
        new = _set(current, path[1:], index, value)
    elif index is not None:
        new = np.array(current, dtype=float)
        new[index] = value
    else:
        new = value
    return dataclasses.replace(obj, **{head: new})


def apply(keys: Sequence[Key], point: Sequence[Any], base: Mapping[str, Any]) -> dict[str, Any]:
    """One point's set-up: the base with the point's values set.

    Args:
        keys: The grid keys.
        point: One value per key.
        base: ``design`` (or None), ``hydraulics``, ``reference``, ``options`` (a dict of simulate keyword
            options) and ``payload`` [kg].

    Returns:
        ``design``, ``hydraulics``, ``reference``, ``options``, ``payload`` and ``controller`` (the
        changed controller fields: per-axis gains as (3,) lists, or None entries for unchanged ones).

    Raises:
        ParameterError: If a dataclass refuses a value (the point's failure).
    """
    out: dict[str, Any] = {
        "design": base["design"],
        "hydraulics": base["hydraulics"],
        "reference": base["reference"],
        "options": dict(base["options"]),
        "payload": base["payload"],
        "controller": {},
    }
    for key, value in zip(keys, point, strict=True):
        if key.route == "payload":
            out["payload"] = value
        elif key.route == "options":
            out["options"][key.path[0]] = value
        elif key.route == "controller":
            name = key.path[0]
            if name in PER_AXIS_GAINS:
                gains = out["controller"].setdefault(name, [None, None, None])
                for axis in range(3) if key.index is None else (key.index,):
                    gains[axis] = value
            else:
                out["controller"][name] = value
        else:
            out[key.route] = _set(out[key.route], key.path, key.index, value)
    return out

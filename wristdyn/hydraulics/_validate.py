"""Shared validation of hydraulic parameter dataclasses."""

from __future__ import annotations

import math
from typing import Any

from ..errors import ParameterError


def positive(obj: Any, *fields: str) -> None:
    """Require finite values > 0 for the named fields of a dataclass."""
    for name in fields:
        value = getattr(obj, name)
        if not (isinstance(value, int | float) and math.isfinite(value) and value > 0.0):
            raise ParameterError(f"{type(obj).__name__}.{name}", value, "finite and > 0")


def non_negative(obj: Any, *fields: str) -> None:
    """Require finite values >= 0 for the named fields of a dataclass."""
    for name in fields:
        value = getattr(obj, name)
        if not (isinstance(value, int | float) and math.isfinite(value) and value >= 0.0):
            raise ParameterError(f"{type(obj).__name__}.{name}", value, "finite and >= 0")


def in_range(obj: Any, name: str, lower: float, upper: float) -> None:
    """Require a finite value in [lower, upper]."""
    value = getattr(obj, name)
    if not (isinstance(value, int | float) and math.isfinite(value) and lower <= value <= upper):
        raise ParameterError(f"{type(obj).__name__}.{name}", value, f"in [{lower}, {upper}]")

"""Identification of a real wrist from its logged sensors: logs, inertial and friction fits, hydraulic fits."""

from __future__ import annotations

from .log import Log

__all__ = ["Log"]

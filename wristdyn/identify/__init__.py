"""Identification of a real wrist from its logged sensors: logs, inertial and friction fits, hydraulic fits."""

from __future__ import annotations

from .inertial import Estimate, InertialFit, fit_inertial, measured_forces
from .log import Log
from .read import derivatives, read_log, resample

__all__ = ["Estimate", "InertialFit", "Log", "derivatives", "fit_inertial", "measured_forces", "read_log", "resample"]

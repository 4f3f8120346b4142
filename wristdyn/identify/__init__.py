"""Identification of a real wrist from its logged sensors: logs, inertial and friction fits, hydraulic fits.

The package is callable: ``wristdyn.identify(wrist, log, …)`` is :func:`~wristdyn.identify.api.identify`
(the façade), and ``wristdyn.identify.Log``, ``wristdyn.identify.fit_hydraulic``, … its parts.
"""

from __future__ import annotations

import sys
import types
from typing import Any

from .api import Identification, identify
from .excitation import ExcitationPlan, FourierTrajectory, design_excitation
from .hydraulic import HydraulicFit, Replay, fit_hydraulic, replay
from .inertial import Estimate, InertialFit, fit_inertial, measured_forces
from .log import Log
from .read import derivatives, read_log, resample
from .start import StartState, logged_commands, start_state
from .transducer import PressureTransducer, measured_log

__all__ = [
    "Estimate",
    "ExcitationPlan",
    "FourierTrajectory",
    "HydraulicFit",
    "Identification",
    "InertialFit",
    "Log",
    "PressureTransducer",
    "Replay",
    "StartState",
    "derivatives",
    "design_excitation",
    "fit_hydraulic",
    "fit_inertial",
    "identify",
    "logged_commands",
    "measured_forces",
    "measured_log",
    "read_log",
    "replay",
    "resample",
    "start_state",
]


class _CallablePackage(types.ModuleType):
    """This package, callable as :func:`~wristdyn.identify.api.identify` (``wristdyn.identify(wrist, log)``)."""

    def __call__(self, *args: Any, **kwargs: Any) -> Identification:
        """:func:`~wristdyn.identify.api.identify` (its arguments and result)."""
        return identify(*args, **kwargs)


sys.modules[__name__].__class__ = _CallablePackage

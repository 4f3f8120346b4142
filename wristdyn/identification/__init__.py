"""Identification of a real wrist from its logged sensors: logs, inertial and friction fits, hydraulic fits.

``wristdyn.identify(wrist, log, …)`` is the façade (:func:`~wristdyn.identification.api.identify`);
``wristdyn.read_log`` reads a log; the parts (``Log``, ``fit_inertial``, ``fit_hydraulic``, …) are here.
"""

from __future__ import annotations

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

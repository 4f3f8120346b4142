"""The hydraulic actuator layer: fluid, orifices, valves, cylinders, motor, supply.

One element a module; :class:`HydraulicParameters` assembles the wrist's circuit
and :func:`default_hydraulics` gives the documented defaults. All pressures are
absolute [Pa], flows [m^3/s], forces [N].
"""

from __future__ import annotations

from .cylinder import Cylinder
from .fluid import ATMOSPHERIC_PRESSURE, Fluid
from .motor import RotaryMotor
from .orifice import orifice_flow, orifice_flow_derivative, smooth_ramp
from .supply import Accumulator, LoadSensingSupply, PumpSource
from .system import AXES, HydraulicParameters, default_hydraulics
from .valve import LITRE_PER_MINUTE, ServoValve, SolenoidValve, Valve, ValveFlows

__all__ = [
    "ATMOSPHERIC_PRESSURE",
    "AXES",
    "LITRE_PER_MINUTE",
    "Accumulator",
    "Cylinder",
    "Fluid",
    "HydraulicParameters",
    "LoadSensingSupply",
    "PumpSource",
    "RotaryMotor",
    "ServoValve",
    "SolenoidValve",
    "Valve",
    "ValveFlows",
    "default_hydraulics",
    "orifice_flow",
    "orifice_flow_derivative",
    "smooth_ramp",
]

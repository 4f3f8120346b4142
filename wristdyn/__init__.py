"""wristdyn: dynamics of a three-degree-of-freedom hydraulic robot wrist.

Data flow: design parameters → URDF → Pinocchio model (joint space q = (α, β, γ))
→ linkages (actuator space s = (x1, x2, θm)) → hydraulics → closed-loop simulation.

Example:
    >>> import numpy as np, wristdyn
    >>> wrist = wristdyn.load()
    >>> wrist.mass_matrix(np.array([0.1, -0.2, 0.3])).shape
    (3, 3)
"""

from __future__ import annotations

from . import hydraulics, identification, trajectory
from .analysis.capability import capability
from .analysis.closed_loop import ClosedLoopModel, StabilityMargins
from .analysis.linearize import LinearModel, linearize
from .analysis.maps import linear_maps
from .analysis.modal import modal_analysis, natural_frequencies
from .analysis.sizing import Requirements, Sizing, size
from .carrier import MountedWrist, mount
from .control.controller import AngleSensors, Controller, PIDController
from .design.description import WristDesign, default_design
from .design.geometry import WristGeometry
from .design.urdf_check import Finding, check_urdf
from .errors import (
    ArgumentTypeError,
    BrowserNotFoundError,
    CacheError,
    ConfigError,
    GeometryError,
    InputShapeError,
    JointLimitError,
    MissingDependencyError,
    ModelError,
    NonFiniteError,
    OutOfRangeError,
    ParameterError,
    RenderError,
    SimulationError,
    StrokeRangeError,
    UnknownNameError,
    UnstablePoseError,
    URDFError,
    UsageError,
    ViewerError,
    WristdynError,
)
from .hydraulics import HydraulicParameters, default_hydraulics
from .identification.api import Identification, identify
from .identification.read import read_log
from .model.paper import compare_with_paper
from .model.wrist import Wrist, load
from .sim.health import HealthThresholds, run_warnings
from .sim.result import SimResult
from .sim.simulation import simulate
from .study import sweep
from .viz import MountedViewer, export_mounted_html

__version__ = "0.1.0"

__all__ = [
    "AngleSensors",
    "ArgumentTypeError",
    "BrowserNotFoundError",
    "CacheError",
    "ClosedLoopModel",
    "ConfigError",
    "Controller",
    "Finding",
    "GeometryError",
    "HealthThresholds",
    "HydraulicParameters",
    "Identification",
    "InputShapeError",
    "JointLimitError",
    "LinearModel",
    "MissingDependencyError",
    "ModelError",
    "MountedViewer",
    "MountedWrist",
    "NonFiniteError",
    "OutOfRangeError",
    "PIDController",
    "ParameterError",
    "RenderError",
    "Requirements",
    "SimResult",
    "SimulationError",
    "Sizing",
    "StabilityMargins",
    "StrokeRangeError",
    "URDFError",
    "UnknownNameError",
    "UnstablePoseError",
    "UsageError",
    "ViewerError",
    "Wrist",
    "WristDesign",
    "WristGeometry",
    "WristdynError",
    "__version__",
    "capability",
    "check_urdf",
    "compare_with_paper",
    "default_design",
    "default_hydraulics",
    "export_mounted_html",
    "hydraulics",
    "identification",
    "identify",
    "linear_maps",
    "linearize",
    "load",
    "modal_analysis",
    "mount",
    "natural_frequencies",
    "read_log",
    "run_warnings",
    "simulate",
    "size",
    "sweep",
    "trajectory",
]

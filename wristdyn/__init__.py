"""wristdyn: dynamics of a three-degree-of-freedom hydraulic robot wrist.

Data flow: design parameters → URDF → Pinocchio model (joint space q = (α, β, γ))
→ paper's closed-form check.

Example:
    >>> import numpy as np, wristdyn
    >>> wrist = wristdyn.load()
    >>> wrist.mass_matrix(np.array([0.1, -0.2, 0.3])).shape
    (3, 3)
"""

from __future__ import annotations

from .errors import (
    GeometryError,
    InputShapeError,
    JointLimitError,
    NonFiniteError,
    OutOfRangeError,
    ParameterError,
    StrokeRangeError,
    URDFError,
    WristdynError,
)
from .geometry import WristGeometry
from .model import Wrist, load
from .paper import compare_with_paper
from .urdf_check import Finding, check_urdf

__version__ = "0.1.0"

__all__ = [
    "Finding",
    "GeometryError",
    "InputShapeError",
    "JointLimitError",
    "NonFiniteError",
    "OutOfRangeError",
    "ParameterError",
    "StrokeRangeError",
    "URDFError",
    "Wrist",
    "WristGeometry",
    "WristdynError",
    "__version__",
    "check_urdf",
    "compare_with_paper",
    "load",
]

"""The wrist on a carrier arm: the arms (:mod:`~wristdyn.carrier.arms`) and the mounted wrist (:mod:`~.mounted`).

``python -m wristdyn.carrier --arms`` lists the arms :func:`mount` knows by name;
``--verdicts`` prints the URDF checker's verdicts on example-robot-data.
Pictures of a mounted wrist are :class:`wristdyn.viz.MountedViewer` and
:func:`wristdyn.viz.export_mounted_html`.
"""

from __future__ import annotations

from .arms import (
    ARMS,
    ArmSpec,
    LoadedArm,
    available_arms,
    checker_verdicts,
    example_robot_data_dir,
    example_robot_data_urdfs,
    example_robot_data_version,
    load_arm,
    main,
)
from .mounted import MountedWrist, default_placement, mount

__all__ = [
    "ARMS",
    "ArmSpec",
    "LoadedArm",
    "MountedWrist",
    "available_arms",
    "checker_verdicts",
    "default_placement",
    "example_robot_data_dir",
    "example_robot_data_urdfs",
    "example_robot_data_version",
    "load_arm",
    "main",
    "mount",
]

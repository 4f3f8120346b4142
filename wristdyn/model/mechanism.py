"""A mechanism the compiled engine is built from: a Pinocchio tree and an ordered list of actuators.

Issue 12 ("one physics, any driver"): the circuit is data, not three hard-coded axes. A
:class:`Mechanism` is the tree the mechanics runs on (optionally augmented with cylinder bodies),
its tool frame, the viscous damping and limits of each actuated joint, and the actuators in circuit
(state) order, each a :class:`MechanismActuator`: the joint it drives, how (a cylinder across a
:class:`~wristdyn.linkage.triangle.TriangleLinkage`, or a motor on a continuous joint), and its
:class:`~wristdyn.hydraulics.layout.Actuator` (valve and cylinder or motor); plus the oil and the supply.

The wrist is one instance (:func:`wrist_mechanism`: pitch and swing cylinders, roll motor); the
one-cylinder test rig of :mod:`wristdyn.model.rig` another. The compiled engine
(:mod:`wristdyn.sim.packing`, :mod:`wristdyn.sim.kernels`,
:class:`~wristdyn.sim.compiled_plant.CompiledPlant`) reads nothing else.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from ..errors import ModelError, ParameterError, StrokeRangeError, UnknownNameError, UsageError
from ..hydraulics.cylinder import Cylinder
from ..hydraulics.fluid import Fluid
from ..hydraulics.layout import Actuator, wrist_actuators
from ..hydraulics.motor import RotaryMotor
from ..hydraulics.supply import PumpSource
from ..linkage.cylinder_bodies import CylinderJoint
from ..linkage.triangle import TriangleLinkage

if TYPE_CHECKING:
    from ..hydraulics.system import HydraulicParameters
    from .wrist import Wrist


@dataclass(frozen=True, eq=False)
class MechanismActuator:
    """One actuator of a mechanism: the joint it drives, how, and its valve and cylinder or motor.

    Attributes:
        name: Its name (the pressure and flow channels are ``<name>_a``, ``<name>_b``; errors name it).
        joint: The Pinocchio joint it drives (revolute for a cylinder, continuous for a motor).
        drive: Its valve and cylinder or motor (``drive.stroke``: a cylinder's full stroke S [m],
            its linkage's ``stroke_max``).
        linkage: A cylinder's triangle linkage (joint angle = ``linkage.angle(x)``); None for a motor.
        body: A cylinder's own bodies in an augmented tree (barrel and rod joints), or None.
    """

    name: str
    joint: str
    drive: Actuator
    linkage: TriangleLinkage | None = None
    body: CylinderJoint | None = None

    @property
    def is_motor(self) -> bool:
        """True for a motor (its coordinate is the joint angle), False for a cylinder across a linkage."""
        return isinstance(self.drive.element, RotaryMotor)


@dataclass(frozen=True, eq=False)
class Mechanism:
    """A Pinocchio tree driven by an ordered list of hydraulic actuators (what the compiled engine is built from).

    Attributes:
        name: A label (``"wrist"``, ``"one-cylinder rig"``).
        model: The tree the mechanics runs on (with the cylinders' bodies if any actuator has one).
        tool_frame: Name of the frame where f_tool and a payload act.
        actuators: The actuators in circuit (state) order.
        joint_damping: Viscous damping of each actuated joint, in actuator order (n,) [N.m.s/rad].
        lower_limits: Lower joint limits (n,) [rad] (a motor's: −inf).
        upper_limits: Upper joint limits (n,) [rad] (a motor's: +inf).
        fluid: The oil.
        supply: Pump, compensator, relief, line and accumulator.
        column_of_velocity: For an augmented tree, the actuator each velocity belongs to (nv,); None:
            velocity v belongs to the actuator driving it (a tree of the actuated joints only).
    """

    name: str
    model: pin.Model
    tool_frame: str
    actuators: tuple[MechanismActuator, ...]
    joint_damping: np.ndarray
    lower_limits: np.ndarray
    upper_limits: np.ndarray
    fluid: Fluid = field(default_factory=Fluid)
    supply: PumpSource = field(default_factory=PumpSource)
    column_of_velocity: tuple[int, ...] | None = None

    def __post_init__(self) -> None:
        """Check the actuators against the tree (joints, kinds, strokes) and the per-actuator arrays.

        Raises:
            UsageError: If there is no actuator or two share a name.
            UnknownNameError: If a joint or the tool frame is not in the model.
            ModelError: If a cylinder's joint is not revolute (nq = 1) or a motor's not continuous (nq = 2),
                or a cylinder has no linkage (or a motor one).
            ParameterError: On damping or limits of the wrong size or non-physical values, or a
                cylinder whose drive stroke is not its linkage's stroke S.
        """
        n = len(self.actuators)
        if n < 1:
            raise UsageError("actuators", n, "at least one actuator")
        names = [a.name for a in self.actuators]
        if len(set(names)) != n:
            raise UsageError("actuator names", names, "distinct names")
        if not self.model.existFrame(self.tool_frame):
            raise UnknownNameError("tool frame", self.tool_frame, "a frame of the model")
        for a in self.actuators:
            if not self.model.existJointName(a.joint):
                raise UnknownNameError(f"{a.name} joint", a.joint, "a joint of the model")
            joint = self.model.joints[self.model.getJointId(a.joint)]
            if a.is_motor:
                if a.linkage is not None or joint.nq != 2:
                    raise ModelError(
                        f"{a.name} actuator", a.joint, "a motor on a continuous joint (nq = 2), no linkage"
                    )
            else:
                if a.linkage is None or joint.nq != 1:
                    raise ModelError(f"{a.name} actuator", a.joint, "a cylinder across a linkage on a revolute joint")
                if not isinstance(a.drive.element, Cylinder):
                    raise ModelError(f"{a.name} drive", type(a.drive.element).__name__, "a Cylinder or a RotaryMotor")
                if a.drive.stroke != a.linkage.stroke_max:
                    raise ParameterError(
                        f"{a.name} stroke", a.drive.stroke, f"the linkage's S = {a.linkage.stroke_max}"
                    )
        for label in ("joint_damping", "lower_limits", "upper_limits"):
            value = np.asarray(getattr(self, label), dtype=float)
            if value.shape != (n,) or np.any(np.isnan(value)):
                raise ParameterError(label, value.tolist(), f"{n} numbers, one per actuator")
            object.__setattr__(self, label, value.copy())
        if not (np.all(np.isfinite(self.joint_damping)) and np.all(self.joint_damping >= 0.0)):
            raise ParameterError("joint_damping", self.joint_damping.tolist(), "finite and >= 0 [N.m.s/rad]")
        if not np.all(self.lower_limits < self.upper_limits):
            raise ParameterError(
                "joint limits", (self.lower_limits.tolist(), self.upper_limits.tolist()), "lower < upper"
            )
        if self.column_of_velocity is not None and len(self.column_of_velocity) != self.model.nv:
            raise ParameterError("column_of_velocity", len(self.column_of_velocity), f"{self.model.nv} entries (nv)")

    # --- sizes and names ----------------------------------------------------------------------------
    @property
    def n(self) -> int:
        """Number of actuators."""
        return len(self.actuators)

    @property
    def names(self) -> tuple[str, ...]:
        """The actuators' names, in circuit order."""
        return tuple(a.name for a in self.actuators)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """The driven joints' names, in actuator order."""
        return tuple(a.joint for a in self.actuators)

    @property
    def motors(self) -> tuple[bool, ...]:
        """Per actuator: True for a motor, False for a cylinder."""
        return tuple(a.is_motor for a in self.actuators)

    @property
    def drives(self) -> tuple[Actuator, ...]:
        """The circuit's actuators (valve and cylinder or motor), in order (for ``layout.pack_circuit``)."""
        return tuple(a.drive for a in self.actuators)

    @property
    def linkages(self) -> tuple[TriangleLinkage, ...]:
        """The cylinders' linkages, in actuator order (motors skipped)."""
        return tuple(a.linkage for a in self.actuators if a.linkage is not None)

    # --- joint space <-> actuator space -------------------------------------------------------------
    def _vector(self, name: str, value: Sequence[float] | np.ndarray) -> np.ndarray:
        arr = np.asarray(value, dtype=float)
        if arr.shape != (self.n,) or not np.all(np.isfinite(arr)):
            raise ParameterError(name, arr.tolist(), f"{self.n} finite numbers")
        return arr

    def actuator_from_joint(self, q: Sequence[float] | np.ndarray) -> np.ndarray:
        """Actuator coordinates s (n,) [m or rad] of joint angles q (n,) [rad] (a cylinder's stroke, a motor's angle).

        Raises:
            JointLimitError: If a cylinder's joint angle is outside its linkage's range.
        """
        angles = self._vector("q", q)
        out = angles.copy()
        for k, a in enumerate(self.actuators):
            if a.linkage is not None:
                out[k] = a.linkage.stroke(float(angles[k]))
        return out

    def joint_from_actuator(self, s: Sequence[float] | np.ndarray) -> np.ndarray:
        """Joint angles q (n,) [rad] of actuator coordinates s (n,).

        Raises:
            StrokeRangeError: If a stroke is outside [0, S].
        """
        coordinates = self._vector("s", s)
        out = coordinates.copy()
        for k, a in enumerate(self.actuators):
            if a.linkage is not None:
                out[k] = a.linkage.angle(float(coordinates[k]))
        return out

    def stroke_problem(self, s: Sequence[float] | np.ndarray, ranges: Sequence[tuple[float, float]]) -> str | None:
        """The message naming the first cylinder whose stroke is outside its extended range, or None.

        Args:
            s: Actuator coordinates (n,).
            ranges: Each cylinder's extended stroke range (lo, hi) [m], in linkage order.
        """
        cylinders = [k for k, a in enumerate(self.actuators) if a.linkage is not None]
        for k, (lo, hi) in zip(cylinders, ranges, strict=True):
            x = float(s[k])
            if not lo <= x <= hi:
                error = StrokeRangeError(f"{self.actuators[k].name} stroke", x, lo, hi, "m")
                return f"{self.actuators[k].name} stroke left its range past its end stop ({error})"
        return None


def wrist_mechanism(wrist: Wrist, hydraulics: HydraulicParameters) -> Mechanism:
    """The wrist as a mechanism: pitch and swing cylinders across their linkages, the roll motor.

    The tree is the augmented one when the wrist has cylinder bodies, else its own; the actuators are
    named ``pitch``, ``swing``, ``motor`` (:data:`wristdyn.state.WRIST_ACTUATOR_NAMES`).

    Args:
        wrist: The wrist (with or without a payload, cylinder bodies).
        hydraulics: Its circuit (the valves, cylinders and motor of ``layout.wrist_actuators``).
    """
    from ..state import WRIST_ACTUATOR_NAMES

    linkages = (wrist.linkage.pitch, wrist.linkage.swing)
    drives = wrist_actuators(hydraulics, [lk.stroke_max for lk in linkages])
    cb = wrist.cylinder_bodies
    bodies = {joint.name: joint for joint in cb.joints} if cb is not None else {}
    joints = wrist.joint_names
    actuators = tuple(
        MechanismActuator(
            WRIST_ACTUATOR_NAMES[k],
            joints[k],
            drives[k],
            linkages[k] if k < 2 else None,
            bodies.get(joints[k]),
        )
        for k in range(3)
    )
    return Mechanism(
        "wrist",
        cb.model if cb is not None else wrist.model,
        "tool",
        actuators,
        wrist.joint_damping,
        wrist.lower_limits,
        wrist.upper_limits,
        hydraulics.fluid,
        hydraulics.supply,
        tuple(int(c) for c in cb.column_of_velocity) if cb is not None else None,
    )


__all__ = ["Mechanism", "MechanismActuator", "wrist_mechanism"]

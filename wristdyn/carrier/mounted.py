"""The wrist on a carrier arm: one Pinocchio tree, the wrist's dynamics under the arm's motion, the flange wrench.

:func:`mount` appends the wrist's model (and its visual geometry) to a carrier arm's
model (:mod:`wristdyn.carrier.arms`) at one of the arm's frames with
:func:`pinocchio.appendModel`, giving a :class:`MountedWrist`: the combined tree's M,
C, G, Jacobians for all joints, the wrist's joint-space dynamics with the arm's motion
as an input (:meth:`MountedWrist.wrist_dynamics`) and the wrench the wrist and the arm
exchange at the flange (:meth:`MountedWrist.flange_wrench`).

Conventions:

* Σ0 is the wrist's URDF root (the base frame of :func:`wristdyn.load`). The
  placement of the wrist is the pose of Σ0 in the mount frame. The default puts the
  wrist's axis (z0) on the flange's outward axis with the rearmost point of the
  wrist's base (the roll-motor housing) on the flange face.
* The world is the arm's root frame; gravity is (0, 0, −9.80665) m/s² there unless
  given. The standalone wrist's default gravity (+z0, hanging) is not used: in the
  mounted model gravity on the wrist follows the arm's pose.
* The wrist's joint names, frame names and geometry names get a prefix (default
  ``"wristdyn_"``) so that they cannot collide with the arm's (the UR arms have a
  ``base`` link, as the wrist has; the SO-100 a ``wrist_roll`` joint): the tool
  frame is ``wristdyn_tool``, the pitch joint ``wristdyn_pitch``.
* The wrist's configuration is three angles (α, β, γ) [rad] as for
  :class:`~wristdyn.model.wrist.Wrist`. The arm's is either its joint angles (one value
  per degree of freedom, nv_arm, when every arm joint has one degree of freedom;
  continuous joints are converted to (cos, sin) inside) or its Pinocchio
  configuration vector (nq_arm).
* Spatial vectors are Pinocchio's: [linear, angular]; wrenches are
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from typing import Literal

import numpy as np
import pinocchio as pin

from ..design.geometry import JOINT_NAMES
from ..errors import (
    ArgumentTypeError,
    InputShapeError,
    ParameterError,
    UnknownNameError,
    UsageError,
    boolean,
    choice,
    real_array,
)
from ..model.wrist import STANDARD_GRAVITY, Wrist, _vector
from .arms import LoadedArm, _default_flange, load_arm

__all__ = ["MountedWrist", "default_placement", "mount"]

ArrayLike = Sequence[float] | np.ndarray


def _frame_index(model: pin.Model, name: str, what: str) -> int:
    """Index of a frame by name, preferring the body frame when a joint and a link share the name."""
    matches = [i for i, f in enumerate(model.frames) if f.name == name]
    if not matches:
        bodies = sorted({f.name for f in model.frames if f.type == pin.FrameType.BODY})
        raise UnknownNameError("frame", name, f"{what}'s body frames: {', '.join(bodies)}")
    for kind in (pin.FrameType.BODY, pin.FrameType.FIXED_JOINT, pin.FrameType.OP_FRAME):
        for i in matches:
            if model.frames[i].type == kind:
                return i
    return matches[0]


def default_placement(wrist: Wrist) -> pin.SE3:
    """Pose of Σ0 on a mount face whose z axis points out of the arm.

    z0 along the face's z; Σ0 pushed out along it by the depth of the wrist's base
    behind Σ0 (the largest −z0 extent of the base's visual geometry, i.e. the back of
    the roll-motor housing: 0.306 m for the shipped wrist), so the wrist stands on
    the face.

    Args:
        wrist: The wrist (its URDF gives the base's visuals).

    Returns:
        The placement (rotation identity).
    """
    depth = 0.0
    if wrist.urdf_path is not None:
        visual = pin.buildGeomFromUrdf(wrist.model, str(wrist.urdf_path), pin.GeometryType.VISUAL)
        for g in visual.geometryObjects:
            if g.parentJoint != 0:
                continue
            geom = g.geometry
            geom.computeLocalAABB()
            lo, hi = np.array(geom.aabb_local.min_), np.array(geom.aabb_local.max_)
            corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
            corners = corners * np.asarray(g.meshScale)
            z = (g.placement.rotation @ corners.T)[2] + g.placement.translation[2]
            depth = max(depth, -float(z.min()))
    return pin.SE3(np.eye(3), np.array([0.0, 0.0, depth]))


# --- the mounted wrist -------------------------------------------------------------------
def _prefixed_wrist(wrist: Wrist, prefix: str) -> tuple[pin.Model, pin.GeometryModel | None]:
    """A copy of the wrist's model (and visuals) with every joint, frame and geometry name prefixed."""
    model = pin.Model(wrist.model)
    for i in range(1, model.njoints):
        model.names[i] = prefix + model.names[i]
    for i in range(len(model.frames)):
        frame = model.frames[i]
        frame.name = prefix + frame.name
        model.frames[i] = frame
    visual = None
    if wrist.urdf_path is not None:
        visual = pin.buildGeomFromUrdf(wrist.model, str(wrist.urdf_path), pin.GeometryType.VISUAL)
        for g in visual.geometryObjects:
            g.name = prefix + g.name
    return model, visual


def _se3(placement: pin.SE3 | np.ndarray | None, name: str) -> pin.SE3 | None:
    if placement is None or isinstance(placement, pin.SE3):
        return placement
    m = real_array(name, placement, "a (4, 4) homogeneous transform or a pinocchio.SE3")
    if m.shape != (4, 4):
        raise InputShapeError(name, m.shape, "(4, 4) homogeneous transform (or a pinocchio.SE3)")
    r = m[:3, :3]
    if not (np.all(np.isfinite(m)) and np.allclose(r.T @ r, np.eye(3), atol=1e-9) and np.linalg.det(r) > 0.0):
        raise ParameterError(name, m.tolist(), "a finite rigid transform (orthonormal rotation, det +1)")
    return pin.SE3(r.copy(), m[:3, 3].copy())


_QD = ("qd_arm", "qd_wrist")
_QDD = ("qdd_arm", "qdd_wrist")


def _selector(indices: np.ndarray) -> slice | np.ndarray:
    """A slice for a contiguous increasing run of indices (fast assignment), else the index array."""
    if indices.size and np.all(np.diff(indices) == 1):
        return slice(int(indices[0]), int(indices[0]) + int(indices.size))
    return indices


class MountedWrist:
    """The wrist on a carrier arm: one Pinocchio tree (arm joints first, then α, β, γ).

    Build one with :func:`mount`. Every method takes the arm's configuration (joint
    angles (nv_arm,) [rad] or Pinocchio's (nq_arm,)) and the wrist's angles (α, β, γ)
    [rad]; positions are in the world (the arm's root frame) unless said otherwise.

    Attributes:
        model: The combined Pinocchio model (armatures of arm and wrist carried over).
        data: Data used by every call (not thread-safe: one MountedWrist per thread).
        visual_model: Combined visual geometry (arm meshes, wrist primitives), or None.
        collision_model: Combined collision geometry (the wrist's URDF has none), or None.
        wrist: The standalone wrist that was mounted.
        arm: The carrier arm's models as loaded (name, flange, viewing pose).
        mount_frame: Name of the arm's frame the wrist is mounted on.
        placement: Pose of Σ0 in the mount frame.
        prefix: Prefix of the wrist's joint, frame and geometry names.
        gravity_vector: Gravity in the world (3,) [m/s^2].
    """

    def __init__(
        self,
        arm: LoadedArm,
        wrist: Wrist,
        *,
        frame: str,
        placement: pin.SE3,
        gravity: np.ndarray,
        prefix: str,
    ) -> None:
        """Append the wrist to the arm (use :func:`mount`)."""
        self.wrist = wrist
        self.arm = arm
        self.prefix = prefix
        self.mount_frame = frame
        self.placement = placement
        arm_model = arm.model
        fid = _frame_index(arm_model, frame, f"arm {arm.name!r}")
        wrist_model, wrist_visual = _prefixed_wrist(wrist, prefix)
        arm_visual = arm.visual_model if arm.visual_model is not None else pin.GeometryModel()
        try:
            model, visual = pin.appendModel(
                arm_model, wrist_model, arm_visual, wrist_visual or pin.GeometryModel(), fid, placement
            )
            collision = None
            if arm.collision_model is not None:  # the wrist's URDF has no collision geometry
                _, collision = pin.appendModel(
                    arm_model, wrist_model, arm.collision_model, pin.GeometryModel(), fid, placement
                )
        except (RuntimeError, ValueError) as exc:
            raise UsageError(
                "prefix", prefix, f"a prefix that lets the wrist be appended to arm {arm.name!r} at {frame!r} ({exc})"
            ) from exc
        model.gravity = pin.Motion(np.asarray(gravity, dtype=float), np.zeros(3))
        self.model = model
        self.data = model.createData()
        self.visual_model = visual
        self.collision_model = collision
        self.gravity_vector = np.asarray(gravity, dtype=float).copy()

        # Index maps, arm joints in the arm model's order, wrist joints α, β, γ.
        self.arm_joint_names: tuple[str, ...] = tuple(arm_model.names[i] for i in range(1, arm_model.njoints))
        self.wrist_joint_names: tuple[str, ...] = tuple(prefix + n for n in JOINT_NAMES)
        arm_ids = [model.getJointId(n) for n in self.arm_joint_names]
        wrist_ids = [model.getJointId(n) for n in self.wrist_joint_names]
        self._wrist_joint_ids = wrist_ids
        self.nq_arm = int(arm_model.nq)
        self.nv_arm = int(arm_model.nv)
        q_map: list[int] = []
        v_map: list[int] = []
        plain_q, plain_in, circle_cos, circle_sin, circle_in = [], [], [], [], []
        self._arm_angles_ok = True
        for jid, arm_jid in zip(arm_ids, range(1, arm_model.njoints), strict=True):
            joint = model.joints[jid]
            arm_joint = arm_model.joints[arm_jid]
            q_map += list(range(joint.idx_q, joint.idx_q + joint.nq))
            v_map += list(range(joint.idx_v, joint.idx_v + joint.nv))
            if joint.nv == 1 and joint.nq == 1:
                plain_q.append(joint.idx_q)
                plain_in.append(arm_joint.idx_v)
            elif joint.nv == 1 and joint.nq == 2:
                circle_cos.append(joint.idx_q)
                circle_sin.append(joint.idx_q + 1)
                circle_in.append(arm_joint.idx_v)
            else:
                self._arm_angles_ok = False
        # q_map lists combined-model indices in the arm model's joint order; the arm's
        # own idx_q order may differ from its joint order only for exotic trees.
        arm_q_order = [
            arm_model.joints[j].idx_q + k for j in range(1, arm_model.njoints) for k in range(arm_model.joints[j].nq)
        ]
        arm_v_order = [
            arm_model.joints[j].idx_v + k for j in range(1, arm_model.njoints) for k in range(arm_model.joints[j].nv)
        ]
        self._q_arm_idx = np.empty(self.nq_arm, dtype=int)
        self._q_arm_idx[arm_q_order] = q_map
        self._v_arm_idx = np.empty(self.nv_arm, dtype=int)
        self._v_arm_idx[arm_v_order] = v_map
        self._plain_q = np.array(plain_q, dtype=int)
        self._plain_in = np.array(plain_in, dtype=int)
        self._circle_cos = np.array(circle_cos, dtype=int)
        self._circle_sin = np.array(circle_sin, dtype=int)
        self._circle_in = np.array(circle_in, dtype=int)
        w = [model.joints[j] for j in wrist_ids]
        self._q_wrist_idx = (w[0].idx_q, w[1].idx_q, w[2].idx_q, w[2].idx_q + 1)
        self._v_wrist_idx = np.array([w[0].idx_v, w[1].idx_v, w[2].idx_v], dtype=int)
        self._v_arm_sel = _selector(self._v_arm_idx)
        self._v_wrist_sel = _selector(self._v_wrist_idx)
        self._q_arm_sel = _selector(self._q_arm_idx)
        self._arm_direct = self.nq_arm == self.nv_arm and self._arm_angles_ok
        self._strict = bool(wrist.strict_limits)

        # Armature: Pinocchio's appendModel does not copy it.
        armature = np.zeros(model.nv)
        armature[self._v_arm_idx] = np.asarray(arm_model.armature, dtype=float)
        armature[self._v_wrist_idx] = np.asarray(wrist.model.armature, dtype=float)
        model.armature = armature
        self.data = model.createData()

        # Frames and placements used on the hot paths.
        root_link = next(
            f.name for f in wrist.model.frames if f.type == pin.FrameType.BODY and f.parentJoint == 0
        )  # the wrist URDF's root link, Σ0 ("base")
        self.base_frame_id = model.getFrameId(prefix + root_link, pin.FrameType.BODY)
        self.tool_frame_id = model.getFrameId(prefix + "tool", pin.FrameType.BODY)
        self.mount_frame_id = _frame_index(model, frame, "the mounted model")
        base_frame = model.frames[self.base_frame_id]
        self._parent_joint = int(base_frame.parentJoint)
        self._parent_M_base: pin.SE3 = pin.SE3(base_frame.placement)
        pitch = wrist_ids[0]
        self._pitch_joint = pitch
        self._base_inertia: pin.Inertia = pin.Inertia(wrist.model.inertias[0])
        self._mount_M_base: pin.SE3 = pin.SE3(placement)
        self._damping = np.asarray(wrist.joint_damping, dtype=float).copy()
        self._damped = bool(np.any(self._damping > 0.0))

        self._q = pin.neutral(model)
        self._v = np.zeros(model.nv)
        self._a = np.zeros(model.nv)
        self._frame_ids = {f.name: i for i, f in enumerate(model.frames)}

    # --- configuration ---------------------------------------------------------------
    @property
    def nv(self) -> int:
        """Degrees of freedom of the combined tree (nv_arm + 3)."""
        return int(self.model.nv)

    @property
    def arm_velocity_indices(self) -> np.ndarray:
        """Indices of the arm's velocities in the combined velocity vector (nv_arm,)."""
        return self._v_arm_idx.copy()

    @property
    def wrist_velocity_indices(self) -> np.ndarray:
        """Indices of (α̇, β̇, γ̇) in the combined velocity vector (3,)."""
        return self._v_wrist_idx.copy()

    def _fill_q(self, q_arm: ArrayLike, q_wrist: ArrayLike) -> np.ndarray:
        """The combined Pinocchio configuration, in the reused buffer."""
        qp = self._q
        if self._arm_direct:  # every arm joint has nq = nv = 1: angles are the configuration
            qp[self._q_arm_sel] = _vector("q_arm", q_arm, self.nq_arm)
        else:
            arr = real_array("q_arm", q_arm, f"({self.nv_arm},) joint angles or ({self.nq_arm},) configuration")
            if arr.shape == (self.nv_arm,) and self._arm_angles_ok:
                qa = _vector("q_arm", arr, self.nv_arm)
                if self._plain_q.size:
                    qp[self._plain_q] = qa[self._plain_in]
                angles = qa[self._circle_in]
                qp[self._circle_cos] = np.cos(angles)
                qp[self._circle_sin] = np.sin(angles)
            elif arr.shape == (self.nq_arm,):
                qp[self._q_arm_sel] = _vector("q_arm", arr, self.nq_arm)
            else:
                expected = f"({self.nv_arm},) joint angles or ({self.nq_arm},) Pinocchio configuration"
                if not self._arm_angles_ok:
                    expected = f"({self.nq_arm},) Pinocchio configuration"
                raise InputShapeError("q_arm", arr.shape, expected)
        if self._strict:
            self.wrist.check_configuration(q_wrist, strict=True, name="q_wrist")
        alpha, beta, gamma = _vector("q_wrist", q_wrist, 3).tolist()
        i0, i1, i2, i3 = self._q_wrist_idx
        qp[i0] = alpha
        qp[i1] = beta
        qp[i2] = math.cos(gamma)
        qp[i3] = math.sin(gamma)
        return qp

    def _fill(
        self,
        buf: np.ndarray,
        arm: ArrayLike,
        wrist: ArrayLike | None,
        names: tuple[str, str],
        *,
        wrist_at_rest: bool = False,
    ) -> np.ndarray:
        """A combined velocity-sized vector from its arm and wrist parts (wrist_at_rest: zeros), in buf.

        A user's wrist part is always validated (None is refused, not taken as zeros).
        """
        buf[self._v_arm_sel] = _vector(names[0], arm, self.nv_arm)
        if wrist_at_rest:
            buf[self._v_wrist_sel] = 0.0
        else:
            buf[self._v_wrist_sel] = _vector(names[1], wrist, 3)
        return buf

    def configuration(self, q_arm: ArrayLike, q_wrist: ArrayLike) -> np.ndarray:
        """The combined Pinocchio configuration (nq,) of arm and wrist coordinates.

        Args:
            q_arm: Arm joint angles (nv_arm,) [rad] or Pinocchio configuration (nq_arm,).
            q_wrist: Wrist angles (α, β, γ) [rad].
        """
        return self._fill_q(q_arm, q_wrist).copy()

    def velocity(self, qd_arm: ArrayLike, qd_wrist: ArrayLike) -> np.ndarray:
        """The combined velocity (nv,) of arm rates (nv_arm,) and wrist rates (3,) [rad/s]."""
        return self._fill(np.zeros(self.nv), qd_arm, qd_wrist, _QD).copy()

    def split(self, vector: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """(arm part (nv_arm,), wrist part (3,)) of a combined velocity-sized vector (nv,)."""
        arr = _vector("vector", vector, self.nv)
        return arr[self._v_arm_idx].copy(), arr[self._v_wrist_idx].copy()

    # --- kinematics --------------------------------------------------------------------
    def frame_id(self, name: str) -> int:
        """Index of a frame of the combined model (wrist frames carry the prefix, e.g. ``wristdyn_tool``).

        Raises:
            UnknownNameError: If there is no such frame (the message lists the body frames).
            ArgumentTypeError: If name is not a string.
        """
        if not isinstance(name, str):
            raise ArgumentTypeError("name", name, "a frame name (str)")
        fid = self._frame_ids.get(name)
        if fid is None or self.model.frames[fid].type != pin.FrameType.BODY:
            return _frame_index(self.model, name, "the mounted model")
        return fid

    def world_T_frame(self, name: str, q_arm: ArrayLike, q_wrist: ArrayLike) -> np.ndarray:
        """Homogeneous transform of a frame in the world (4, 4) [m]."""
        fid = self.frame_id(name)
        pin.forwardKinematics(self.model, self.data, self._fill_q(q_arm, q_wrist))
        return pin.updateFramePlacement(self.model, self.data, fid).homogeneous.copy()

    def world_T_base(self, q_arm: ArrayLike) -> np.ndarray:
        """Pose of the wrist's base frame Σ0 in the world (4, 4) [m]; R_mount is its rotation block."""
        pin.forwardKinematics(self.model, self.data, self._fill_q(q_arm, np.zeros(3)))
        return pin.updateFramePlacement(self.model, self.data, self.base_frame_id).homogeneous.copy()

    def base_gravity(self, q_arm: ArrayLike) -> np.ndarray:
        """Gravity in Σ0 (3,) [m/s^2] at an arm pose: R_mountᵀ·g (the ``gravity`` of :func:`wristdyn.load`)."""
        rot = self.world_T_base(q_arm)[:3, :3]
        return rot.T @ self.gravity_vector

    def base_motion(
        self, q_arm: ArrayLike, qd_arm: ArrayLike, qdd_arm: ArrayLike
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Motion of Σ0 under the arm's motion (the wrist's base as a moving platform).

        Args:
            q_arm: Arm configuration.
            qd_arm: Arm rates (nv_arm,) [rad/s].
            qdd_arm: Arm accelerations (nv_arm,) [rad/s^2].

        Returns:
            (world_T_base (4, 4) [m], spatial velocity (6,) [m/s, rad/s], spatial
            acceleration (6,) [m/s^2, rad/s^2]), both in Σ0's axes about Σ0's origin
            (Pinocchio's LOCAL; the spatial acceleration, not the classical one:
            the origin's classical acceleration is a_lin + ω × v_lin).
        """
        q = self._fill_q(q_arm, np.zeros(3))
        v = self._fill(self._v, qd_arm, None, _QD, wrist_at_rest=True)
        a = self._fill(self._a, qdd_arm, None, _QDD, wrist_at_rest=True)
        pin.forwardKinematics(self.model, self.data, q, v, a)
        placement = pin.updateFramePlacement(self.model, self.data, self.base_frame_id).homogeneous.copy()
        vel = pin.getFrameVelocity(self.model, self.data, self.base_frame_id, pin.ReferenceFrame.LOCAL).vector.copy()
        acc = pin.getFrameAcceleration(
            self.model, self.data, self.base_frame_id, pin.ReferenceFrame.LOCAL
        ).vector.copy()
        return placement, vel, acc

    def frame_jacobian(
        self,
        name: str,
        q_arm: ArrayLike,
        q_wrist: ArrayLike,
        reference: pin.ReferenceFrame = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED,
    ) -> np.ndarray:
        """Jacobian of a frame over all joints (6, nv): rows [linear [m/s], angular [rad/s]] per unit rate.

        Args:
            name: Frame of the combined model.
            q_arm: Arm configuration.
            q_wrist: Wrist angles [rad].
            reference: Pinocchio reference frame (default: at the frame's origin, world axes).
        """
        fid = self.frame_id(name)
        if not isinstance(reference, pin.ReferenceFrame):
            raise ArgumentTypeError("reference", reference, "a pinocchio.ReferenceFrame")
        return pin.computeFrameJacobian(self.model, self.data, self._fill_q(q_arm, q_wrist), fid, reference)

    def joint_jacobian(
        self,
        joint: str,
        q_arm: ArrayLike,
        q_wrist: ArrayLike,
        reference: pin.ReferenceFrame = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED,
    ) -> np.ndarray:
        """Jacobian of a joint's frame over all joints (6, nv) (arm joint names, or the wrist's with the prefix)."""
        if not isinstance(joint, str):
            raise ArgumentTypeError("joint", joint, "a joint name (str)")
        if not isinstance(reference, pin.ReferenceFrame):
            raise ArgumentTypeError("reference", reference, "a pinocchio.ReferenceFrame")
        if not self.model.existJointName(joint):
            raise UnknownNameError(
                "joint", joint, f"joints: {', '.join(self.arm_joint_names + self.wrist_joint_names)}"
            )
        jid = self.model.getJointId(joint)
        pin.computeJointJacobians(self.model, self.data, self._fill_q(q_arm, q_wrist))
        return pin.getJointJacobian(self.model, self.data, jid, reference)

    def tool_jacobian(self, q_arm: ArrayLike, q_wrist: ArrayLike) -> np.ndarray:
        """Jacobian of the wrist's tool frame at P over all joints, world axes (6, nv)."""
        return pin.computeFrameJacobian(
            self.model,
            self.data,
            self._fill_q(q_arm, q_wrist),
            self.tool_frame_id,
            pin.ReferenceFrame.LOCAL_WORLD_ALIGNED,
        )

    def tool_position(self, q_arm: ArrayLike, q_wrist: ArrayLike) -> np.ndarray:
        """The tool point P in the world (3,) [m]."""
        pin.forwardKinematics(self.model, self.data, self._fill_q(q_arm, q_wrist))
        return pin.updateFramePlacement(self.model, self.data, self.tool_frame_id).translation.copy()

    # --- dynamics of the whole tree ------------------------------------------------------
    def mass_matrix(self, q_arm: ArrayLike, q_wrist: ArrayLike) -> np.ndarray:
        """Joint-space inertia of the combined tree (nv, nv) [kg.m^2 / kg.m / kg], armatures included."""
        # Pinocchio's binding returns a fresh array with both triangles filled (test_carrier checks).
        return pin.crba(self.model, self.data, self._fill_q(q_arm, q_wrist))

    def coriolis_matrix(
        self, q_arm: ArrayLike, qd_arm: ArrayLike, q_wrist: ArrayLike, qd_wrist: ArrayLike
    ) -> np.ndarray:
        """Coriolis/centrifugal matrix C(q, q̇) of the combined tree (nv, nv), Ṁ − 2C skew."""
        q = self._fill_q(q_arm, q_wrist)
        v = self._fill(self._v, qd_arm, qd_wrist, _QD)
        return pin.computeCoriolisMatrix(self.model, self.data, q, v)

    def gravity(self, q_arm: ArrayLike, q_wrist: ArrayLike) -> np.ndarray:
        """Generalized gravity G(q) of the combined tree (nv,) [N.m or N]."""
        return pin.computeGeneralizedGravity(self.model, self.data, self._fill_q(q_arm, q_wrist))

    def inverse_dynamics(
        self,
        q_arm: ArrayLike,
        qd_arm: ArrayLike,
        qdd_arm: ArrayLike,
        q_wrist: ArrayLike,
        qd_wrist: ArrayLike,
        qdd_wrist: ArrayLike,
    ) -> np.ndarray:
        """Joint torques of the whole tree (nv,): M·q̈ + C·q̇ + G, plus the wrist's joint damping on its rows."""
        q = self._fill_q(q_arm, q_wrist)
        v = self._fill(self._v, qd_arm, qd_wrist, _QD)
        a = self._fill(self._a, qdd_arm, qdd_wrist, _QDD)
        tau = pin.rnea(self.model, self.data, q, v, a)
        if self._damped:
            tau[self._v_wrist_idx] += self._damping * v[self._v_wrist_idx]
        return tau

    # --- the wrist under the arm's motion ------------------------------------------------
    def wrist_dynamics(
        self, q_arm: ArrayLike, qd_arm: ArrayLike, qdd_arm: ArrayLike, q_wrist: ArrayLike, qd_wrist: ArrayLike
    ) -> tuple[np.ndarray, np.ndarray]:
        """The wrist's joint-space dynamics with the arm's motion prescribed: M_ww·q̈_w + bias_w = τ_w.

        bias_w = M_wa·q̈_a + h_w(q, q̇) + B·q̇_w: the arm's acceleration, the Coriolis
        and centrifugal terms of the whole tree's motion, gravity at the current arm
        pose, and the wrist's viscous joint damping B (``Wrist.joint_damping``).
        M_ww is the wrist block of the combined inertia (equal to the standalone
        wrist's M, armature included). Buffers are reused and nothing is looked up:
        call it in a simulation loop.

        Args:
            q_arm: Arm configuration (nv_arm,) angles or (nq_arm,) [rad].
            qd_arm: Arm rates (nv_arm,) [rad/s].
            qdd_arm: Arm accelerations (nv_arm,) [rad/s^2].
            q_wrist: Wrist angles (α, β, γ) [rad].
            qd_wrist: Wrist rates (3,) [rad/s].

        Returns:
            (M_ww (3, 3) [kg.m^2], bias_w (3,) [N.m]).
        """
        q = self._fill_q(q_arm, q_wrist)
        v = self._fill(self._v, qd_arm, qd_wrist, _QD)
        a = self._fill(self._a, qdd_arm, None, _QDD, wrist_at_rest=True)
        tau = pin.rnea(self.model, self.data, q, v, a)
        m = pin.crba(self.model, self.data, q)
        sl = self._v_wrist_sel
        bias = tau[sl].copy()
        mww = m[sl, sl].copy() if isinstance(sl, slice) else m[np.ix_(sl, sl)]
        if self._damped:
            bias += self._damping * v[sl]
        return mww, bias

    def flange_wrench(
        self,
        q_arm: ArrayLike,
        qd_arm: ArrayLike,
        qdd_arm: ArrayLike,
        q_wrist: ArrayLike,
        qd_wrist: ArrayLike,
        qdd_wrist: ArrayLike,
        *,
        acting_on: Literal["arm", "wrist"] = "arm",
    ) -> np.ndarray:
        """The wrench the wrist and the arm exchange at the mount frame (6,) [N, N.m].

        The wrist as a whole (base and moving links) obeys Newton–Euler: the wrench
        the flange applies on it is the rate of change of its momentum minus its
        weight, Σ_i (I_i·a_i + v_i ×* I_i·v_i − m_i·g). With ``acting_on="arm"``
        (default) the result is the reaction, the load the wrist puts on the arm's
        flange (its negative). It comes from Pinocchio's RNEA: ``data.f`` of the
        pitch joint (what the base transmits to the moving links) plus the base's own
        inertial and gravity wrench, moved to the mount frame. Rotor (armature)
        reaction torques are not included: Pinocchio models armature as a joint-space
        inertia only.

        Args:
            q_arm: Arm configuration.
            qd_arm: Arm rates (nv_arm,) [rad/s].
            qdd_arm: Arm accelerations (nv_arm,) [rad/s^2].
            q_wrist: Wrist angles [rad].
            qd_wrist: Wrist rates [rad/s].
            qdd_wrist: Wrist accelerations [rad/s^2].
            acting_on: ``"arm"``: the wrench on the arm (the wrist's load);
                ``"wrist"``: the wrench the arm applies on the wrist.

        Returns:
            [force (3,) [N], moment about the mount frame's origin (3,) [N.m]], in the
            mount frame's axes.
        """
        choice("acting_on", acting_on, ("arm", "wrist"))
        q = self._fill_q(q_arm, q_wrist)
        v = self._fill(self._v, qd_arm, qd_wrist, _QD)
        a = self._fill(self._a, qdd_arm, qdd_wrist, _QDD)
        data = self.data
        pin.rnea(self.model, data, q, v, a)
        p = self._parent_joint
        v_base = self._parent_M_base.actInv(data.v[p])
        a_base = self._parent_M_base.actInv(data.a_gf[p])  # includes −g
        inertia = self._base_inertia
        f_base = inertia * a_base + v_base.cross(inertia * v_base)
        # data.f[pitch] is in the pitch joint's (moving) frame: liMi[pitch] is its placement on the arm's joint.
        total = f_base + self._parent_M_base.actInv(data.liMi[self._pitch_joint].act(data.f[self._pitch_joint]))
        wrench = self._mount_M_base.act(total).vector.copy()
        return wrench if acting_on == "wrist" else -wrench

    @property
    def total_mass(self) -> float:
        """Mass of the arm's moving links and the whole wrist [kg] (bodies on the arm's fixed root excluded)."""
        return float(sum(self.model.inertias[i].mass for i in range(1, self.model.njoints)))

    def __repr__(self) -> str:
        return (
            f"MountedWrist(arm={self.arm.name!r}, frame={self.mount_frame!r}, nq={self.model.nq}, nv={self.model.nv}, "
            f"wrist mass={self.wrist.total_mass + self._base_inertia.mass:.3f} kg)"
        )


def mount(
    wrist: Wrist,
    arm: str | os.PathLike[str] | pin.Model | LoadedArm,
    frame: str | None = None,
    placement: pin.SE3 | np.ndarray | None = None,
    *,
    gravity: ArrayLike = (0.0, 0.0, -STANDARD_GRAVITY),
    prefix: str = "wristdyn_",
    visual_model: pin.GeometryModel | None = None,
    collision_model: pin.GeometryModel | None = None,
    package_dirs: Sequence[str | os.PathLike[str]] | None = None,
    geometry: bool = True,
) -> MountedWrist:
    """Mount the wrist on a carrier arm.

    Args:
        wrist: The wrist (e.g. :func:`wristdyn.load`; its armature, damping and any
            payload come along; its gravity does not).
        arm: An example-robot-data name from :data:`ARMS` (``"ur5"``, ``"panda"``,
            ``"kinova"``, ``"so100"``, …), a URDF path, a Pinocchio model, or a
            :class:`LoadedArm`.
        frame: The arm's frame to mount on; default its tool flange (the
            :data:`ARMS` entry's, else ``tool0``/``flange``, else the last body frame
            of its last joint).
        placement: Pose of Σ0 in that frame (pinocchio.SE3 or (4, 4)); default: the
            mount face of :data:`ARMS` (when ``frame`` is not given) composed with
            :func:`default_placement`.
        gravity: Gravity in the world (the arm's root frame) [m/s^2].
        prefix: Prefix of the wrist's joint, frame and geometry names in the combined model.
        visual_model: The arm's visual geometry, when ``arm`` is a Pinocchio model.
        collision_model: The arm's collision geometry, when ``arm`` is a Pinocchio model.
        package_dirs: Where ``package://`` meshes are found (URDF arms; see :func:`load_arm`).
        geometry: Load the arm's meshes (False: dynamics only, faster; the combined
            visual model then holds the wrist's primitives alone).

    Returns:
        The mounted wrist.

    Raises:
        UnknownNameError: On an unknown arm name (listing the available ones).
        UnknownNameError: On a missing frame (listing the frames).
        UsageError: On an empty prefix or a name clash under the prefix.
        ArgumentTypeError: If an argument has the wrong type (wrist, arm, frame, prefix, ...).
        ParameterError, InputShapeError: On a bad placement or gravity.
    """
    if not isinstance(wrist, Wrist):
        raise ArgumentTypeError("wrist", wrist, "a Wrist (wristdyn.load())")
    if frame is not None and not isinstance(frame, str):
        raise ArgumentTypeError("frame", frame, "a frame name (str) or None")
    if not isinstance(prefix, str):
        raise ArgumentTypeError("prefix", prefix, "a non-empty string")
    boolean("geometry", geometry)
    for name, geom in (("visual_model", visual_model), ("collision_model", collision_model)):
        if geom is not None and not isinstance(geom, pin.GeometryModel):
            raise ArgumentTypeError(name, geom, "a pinocchio.GeometryModel or None")
    g = real_array("gravity", gravity, "shape (3,) [m/s^2]")
    if g.shape != (3,):
        raise InputShapeError("gravity", g.shape, "(3,)")
    if not np.all(np.isfinite(g)):
        raise ParameterError("gravity", g.tolist(), "three finite numbers [m/s^2]")
    if not prefix:
        raise UsageError("prefix", prefix, "a non-empty string")
    given = _se3(placement, "placement")
    if isinstance(arm, LoadedArm):
        loaded = arm
    elif isinstance(arm, pin.Model):
        loaded = LoadedArm(
            arm,
            visual_model,
            collision_model,
            str(arm.name) or "arm",
            _default_flange(arm),
            pin.SE3.Identity(),
            np.zeros(arm.nv),
        )
    elif isinstance(arm, str | os.PathLike):
        loaded = load_arm(arm, package_dirs=package_dirs, geometry=geometry)
    else:
        raise ArgumentTypeError("arm", arm, "an arm name, a URDF path, a pinocchio.Model or a LoadedArm")
    if frame is None:
        frame = loaded.flange
        pose = given if given is not None else loaded.flange_pose * default_placement(wrist)
    else:
        pose = given if given is not None else default_placement(wrist)
    return MountedWrist(loaded, wrist, frame=frame, placement=pose, gravity=g, prefix=prefix)

"""Compiled rigid-body kernels generated from a Pinocchio model (numba, nopython).

Pinocchio stays the source of truth for M, C and G. This module does not encode
the wrist: :func:`compile_model` reads any Pinocchio model whose joints are
one-degree-of-freedom revolute, continuous (cos/sin) or prismatic joints into flat
numpy arrays (:class:`CompiledModel`), and the ``@njit`` kernels below evaluate
Featherstone's algorithms on them with Pinocchio's conventions:

* spatial vectors are 6-vectors, linear part first: motions (v, ω), forces (f, n);
* joint i's placement in its parent is ``jointPlacements[i] · M_J(q)`` (the fixed
  placement is applied before the joint motion);
* a continuous joint (RUBX/RUBY/RUBZ, RevoluteUnboundedUnaligned) takes two
  configuration entries (cos θ, sin θ) and one velocity entry; as for Pinocchio
  (``pin.isNormalized``) the pair must lie on the unit circle: it is not
  normalised, and off the circle the results are not defined;
* the mass matrix includes ``model.armature`` on its diagonal and RNEA adds
  ``armature · a`` (as :func:`pinocchio.crba` and :func:`pinocchio.rnea` do);
* gravity is ``model.gravity`` (a spatial motion), applied as the base's
  acceleration −g.

The kernels take the model and a :class:`CompiledData` of preallocated work
buffers (Pinocchio's Model/Data split), write into those buffers, and allocate
nothing: they are meant to be called from other ``@njit`` code (the simulator's
compiled integrator). :class:`wristdyn.model.fast_dynamics.FastDynamics` wraps them for Python callers.

:func:`wristdyn.model.codegen.generate_actuator_dynamics` goes one step further for the
simulator's inner loop: it traces the same algorithms once on one model, folds the
model's constants in, and writes straight-line ``@njit`` kernels for M_s, b_s and the
tool Jacobian times S (about 6× faster than the generic kernels, see
:func:`wristdyn.model.codegen.benchmark`).

The test suite (``tests/test_fast.py``) checks every kernel, generic and
generated, against Pinocchio on seeded random states of the wrist, its augmented
model (with and without payload) and a branching sample model with every
supported joint type.

Example:
    >>> import numpy as np, wristdyn
    >>> from wristdyn.model.fast_dynamics import FastDynamics
    >>> fd = FastDynamics(wristdyn.load().model)
    >>> fd.mass_matrix(np.array([0.1, 0.2, 1.0, 0.0])).shape
    (3, 3)
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from .._cache import cached_njit
from ..errors import ModelError

JOINT_UNIVERSE = 0
"""Kind code of the universe (joint 0, never moves)."""
JOINT_REVOLUTE = 1
"""Kind code of a revolute joint: one configuration entry θ [rad]."""
JOINT_REVOLUTE_UNBOUNDED = 2
"""Kind code of a continuous joint: configuration (cos θ, sin θ)."""
JOINT_PRISMATIC = 3
"""Kind code of a prismatic joint: one configuration entry x [m]."""

SUPPORTED_JOINTS: dict[str, tuple[int, tuple[float, float, float] | None]] = {
    "JointModelRX": (JOINT_REVOLUTE, (1.0, 0.0, 0.0)),
    "JointModelRY": (JOINT_REVOLUTE, (0.0, 1.0, 0.0)),
    "JointModelRZ": (JOINT_REVOLUTE, (0.0, 0.0, 1.0)),
    "JointModelRevoluteUnaligned": (JOINT_REVOLUTE, None),
    "JointModelRUBX": (JOINT_REVOLUTE_UNBOUNDED, (1.0, 0.0, 0.0)),
    "JointModelRUBY": (JOINT_REVOLUTE_UNBOUNDED, (0.0, 1.0, 0.0)),
    "JointModelRUBZ": (JOINT_REVOLUTE_UNBOUNDED, (0.0, 0.0, 1.0)),
    "JointModelRevoluteUnboundedUnaligned": (JOINT_REVOLUTE_UNBOUNDED, None),
    "JointModelPX": (JOINT_PRISMATIC, (1.0, 0.0, 0.0)),
    "JointModelPY": (JOINT_PRISMATIC, (0.0, 1.0, 0.0)),
    "JointModelPZ": (JOINT_PRISMATIC, (0.0, 0.0, 1.0)),
    "JointModelPrismaticUnaligned": (JOINT_PRISMATIC, None),
}
"""Pinocchio joint types :func:`compile_model` accepts: kind code and fixed axis (None: read from the joint)."""


PLACEMENT_COLUMNS = 12
"""Placement rows: rotation row-major (columns 0–8) then translation (9–11) [m]."""
INERTIA_COLUMNS = 10
"""Inertia rows: mass [kg], lever (3) [m], inertia (xx, xy, yy, xz, yz, zz) [kg.m^2] (Pinocchio's order)."""

# A moving root (the tree on a prescribed carrier): the generated moving-root kernels keep the fixed-base
# kernels' function type, so their extra inputs and outputs travel in y past the configuration (nq entries):
# y[nq + ROOT_VELOCITY : +6] the root's spatial velocity v0 and y[nq + ROOT_ACCELERATION : +6] its spatial
# acceleration with gravity folded in, a0 − g (both in the root's axes about its origin, linear first), then one
# output slot per kernel (slot 0: the tree, slot 1: the unit payload) of root_output_length(nu) entries:
# RO_FORCE (6) the spatial force the root must exert on the tree with s̈ = 0, RO_COUPLING (6·nu, row-major)
# M_bw·S (the root rows of M times S: the force per unit s̈), then RO_KINETIC the kinetic energy in the world.
ROOT_VELOCITY = 0
"""Offset past nq of the root's spatial velocity v0 (6) [m/s, rad/s]."""
ROOT_ACCELERATION = 6
"""Offset past nq of the root's spatial acceleration with gravity folded in, a0 − g (6) [m/s^2, rad/s^2]."""
ROOT_INPUTS = 12
"""Offset past nq of the first output slot."""
RO_FORCE, RO_COUPLING = 0, 6
"""Offsets in an output slot: the root force f_bias (6) [N, N.m], then M_bw·S (6, nu) row-major."""
ROOT_SLOTS = 2
"""Output slots after the inputs: the tree's (0) and the unit payload's (1)."""


class CompiledModel(NamedTuple):
    """A Pinocchio model as flat arrays (read-only input of the kernels).

    Joint arrays have one row per Pinocchio joint, row 0 being the universe (never
    moved; its inertia, the bodies fixed to the root, is ignored on a fixed base, as in
    Pinocchio, and moves with a moving root). A placement row is a rotation
    (row-major, columns 0–8) and a translation (columns 9–11) [m], see
    :data:`PLACEMENT_COLUMNS`; an inertia row is ``pin.Inertia``'s mass [kg],
    lever [m] and rotational inertia about the centre of mass in the order
    (xx, xy, yy, xz, yz, zz) [kg.m^2], see :data:`INERTIA_COLUMNS`.

    Attributes:
        njoints: Number of joints, universe included.
        nq: Configuration size.
        nv: Velocity size.
        nframes: Number of frames.
        parent: (njoints,) parent joint (parent[i] < i; parent[0] = 0).
        kind: (njoints,) ``JOINT_*`` kind code.
        idx_q: (njoints,) first configuration index (-1 for the universe).
        idx_v: (njoints,) velocity index (-1 for the universe).
        nq_joint: (njoints,) configuration entries of each joint (2 for a continuous joint).
        nv_joint: (njoints,) velocity entries of each joint (1, 0 for the universe).
        axis: (njoints, 3) rotation or translation axis in the joint frame.
        placement: (njoints, 12) ``model.jointPlacements``: joint frame in the parent joint's frame.
        inertia: (njoints, 10) ``model.inertias`` in the joint frames.
        armature: (nv,) ``model.armature`` [kg.m^2] or [kg].
        gravity: (6,) ``model.gravity``: linear [m/s^2] then angular [rad/s^2].
        frame_parent: (nframes,) parent joint of each frame.
        frame_placement: (nframes, 12) frame placement in its parent joint's frame.
    """

    njoints: int
    nq: int
    nv: int
    nframes: int
    parent: np.ndarray
    kind: np.ndarray
    idx_q: np.ndarray
    idx_v: np.ndarray
    nq_joint: np.ndarray
    nv_joint: np.ndarray
    axis: np.ndarray
    placement: np.ndarray
    inertia: np.ndarray
    armature: np.ndarray
    gravity: np.ndarray
    frame_parent: np.ndarray
    frame_placement: np.ndarray


class CompiledData(NamedTuple):
    """Work buffers of the kernels (one set per thread; overwritten by every call).

    Attributes:
        joint_placement: (njoints, 12) placement of joint i in its parent (liMi) at the last q.
        world_placement: (njoints, 12) placement of joint i in the world (oMi).
        world_motion: (njoints, 6) joint i's motion subspace in world axes, at the world origin.
        velocity: (njoints, 6) spatial velocities in the joint frames (RNEA).
        acceleration: (njoints, 6) spatial accelerations in the joint frames, −g included (RNEA).
        force: (njoints, 6) spatial forces in the joint frames (RNEA).
        composite: (njoints, 10) composite-body inertias in world axes about the world
            origin: mass, mass·centre of mass (3), rotational inertia (6) (CRBA).
        mass_matrix: (nv, nv) result of :func:`crba`.
        tau: (nv,) result of :func:`rnea`.
        jacobian: (6, nv) result of :func:`frame_jacobian_local_world_aligned`.
        frame_placement: (4, 4) result of :func:`frame_placement_from_kinematics`.
        velocity_work: (nv,) S·ṡ in :func:`actuator_space_dynamics`.
        row_work: (nv,) a row of Sᵀ·M in :func:`actuator_space_dynamics`.
    """

    joint_placement: np.ndarray
    world_placement: np.ndarray
    world_motion: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    force: np.ndarray
    composite: np.ndarray
    mass_matrix: np.ndarray
    tau: np.ndarray
    jacobian: np.ndarray
    frame_placement: np.ndarray
    velocity_work: np.ndarray
    row_work: np.ndarray


@cached_njit()
def root_output_length(nu: int) -> int:
    """Entries of one moving-root output slot for nu actuator coordinates: f (6), M_bw·S (6·nu), kinetic energy."""
    return RO_COUPLING + 6 * nu + 1


@cached_njit()
def root_tail_length(nu: int) -> int:
    """Entries past nq that a moving-root kernel's y holds: the root motion, then :data:`ROOT_SLOTS` output slots."""
    return ROOT_INPUTS + ROOT_SLOTS * root_output_length(nu)


def _joint_axis(model: pin.Model, jid: int, kind: int, fixed: tuple[float, float, float] | None) -> np.ndarray:
    """Axis of a one-DOF joint, read from its (constant) motion subspace and checked against its type."""
    jmodel = model.joints[jid]
    jdata = jmodel.createData()
    jmodel.calc(jdata, pin.neutral(model))
    s = np.asarray(jdata.S, dtype=float).reshape(6)
    axis, other = (s[:3], s[3:]) if kind == JOINT_PRISMATIC else (s[3:], s[:3])
    label = f"joint {jid} '{model.names[jid]}' ({jmodel.shortname()})"
    if np.any(other != 0.0) or not np.all(np.isfinite(axis)) or not np.linalg.norm(axis) > 0.0:
        raise ModelError(f"{label} motion subspace", s.tolist(), "a constant unit axis, zero in the other three rows")
    if fixed is not None and not np.array_equal(axis, np.array(fixed)):
        raise ModelError(f"{label} axis", axis.tolist(), f"{list(fixed)} for this joint type")
    return axis.copy()


def _placement_row(placement: pin.SE3) -> np.ndarray:
    rotation = np.asarray(placement.rotation, dtype=float)
    return np.concatenate([rotation.reshape(9), np.asarray(placement.translation, dtype=float)])


def _inertia_row(body: pin.Inertia) -> np.ndarray:
    """A ``pin.Inertia`` as an inertia row (:data:`INERTIA_COLUMNS`)."""
    sym = np.asarray(body.inertia, dtype=float)
    lever = np.asarray(body.lever, dtype=float)
    return np.array([float(body.mass), *lever, sym[0, 0], sym[0, 1], sym[1, 1], sym[0, 2], sym[1, 2], sym[2, 2]])


def compile_model(model: pin.Model) -> CompiledModel:
    """Extract a Pinocchio model into the flat arrays the kernels read.

    Args:
        model: A Pinocchio model whose joints are all in :data:`SUPPORTED_JOINTS`.

    Returns:
        The compiled model, a snapshot: later edits of ``model`` are not seen.

    Raises:
        ModelError: If a joint type is not supported (the message names the joint
            and its type), or the model's indices are not the one-DOF layout expected.
    """
    nj = int(model.njoints)
    parent = np.zeros(nj, dtype=np.int64)
    kind = np.full(nj, JOINT_UNIVERSE, dtype=np.int64)
    idx_q = np.full(nj, -1, dtype=np.int64)
    idx_v = np.full(nj, -1, dtype=np.int64)
    nq_joint = np.zeros(nj, dtype=np.int64)
    nv_joint = np.zeros(nj, dtype=np.int64)
    axis = np.zeros((nj, 3))
    placement = np.zeros((nj, PLACEMENT_COLUMNS))
    placement[0] = _placement_row(pin.SE3.Identity())
    inertia = np.zeros((nj, INERTIA_COLUMNS))
    inertia[0] = _inertia_row(model.inertias[0])
    for i in range(1, nj):
        jmodel = model.joints[i]
        type_name = jmodel.shortname()
        if type_name not in SUPPORTED_JOINTS:
            raise ModelError(
                f"joint {i} '{model.names[i]}' type",
                type_name,
                f"a type wristdyn.model.compiled_dynamics supports: {', '.join(sorted(SUPPORTED_JOINTS))}",
            )
        code, fixed = SUPPORTED_JOINTS[type_name]
        expected_nq = 2 if code == JOINT_REVOLUTE_UNBOUNDED else 1
        if jmodel.nq != expected_nq or jmodel.nv != 1:
            raise ModelError(
                f"joint {i} '{model.names[i]}' ({type_name}) (nq, nv)", (jmodel.nq, jmodel.nv), f"({expected_nq}, 1)"
            )
        parent[i] = int(model.parents[i])
        if not 0 <= parent[i] < i:
            raise ModelError(
                f"joint {i} '{model.names[i]}' parent", int(parent[i]), f"an earlier joint, in [0, {i - 1}]"
            )
        kind[i] = code
        idx_q[i] = int(jmodel.idx_q)
        idx_v[i] = int(jmodel.idx_v)
        nq_joint[i] = int(jmodel.nq)
        nv_joint[i] = int(jmodel.nv)
        axis[i] = _joint_axis(model, i, code, fixed)
        placement[i] = _placement_row(model.jointPlacements[i])
        inertia[i] = _inertia_row(model.inertias[i])
    if sorted(idx_v[1:].tolist()) != list(range(model.nv)):
        raise ModelError("velocity indices", idx_v[1:].tolist(), f"0..{model.nv - 1}, each once")
    nf = int(model.nframes)
    frame_parent = np.array([int(model.frames[k].parentJoint) for k in range(nf)], dtype=np.int64)
    frame_placement = np.array([_placement_row(model.frames[k].placement) for k in range(nf)]).reshape(
        nf, PLACEMENT_COLUMNS
    )
    gravity = np.concatenate([np.asarray(model.gravity.linear, dtype=float), np.asarray(model.gravity.angular)])
    return CompiledModel(
        njoints=nj,
        nq=int(model.nq),
        nv=int(model.nv),
        nframes=nf,
        parent=parent,
        kind=kind,
        idx_q=idx_q,
        idx_v=idx_v,
        nq_joint=nq_joint,
        nv_joint=nv_joint,
        axis=axis,
        placement=placement,
        inertia=inertia,
        armature=np.array(model.armature, dtype=float).reshape(model.nv),
        gravity=np.ascontiguousarray(gravity, dtype=float),
        frame_parent=frame_parent,
        frame_placement=np.ascontiguousarray(frame_placement),
    )


def create_data(cm: CompiledModel) -> CompiledData:
    """Allocate the work buffers for a compiled model.

    Args:
        cm: The compiled model.

    Returns:
        Fresh buffers; the universe's placements are the identity.
    """
    nj, nv = cm.njoints, cm.nv
    identity = _placement_row(pin.SE3.Identity())
    joint_placement = np.zeros((nj, PLACEMENT_COLUMNS))
    joint_placement[0] = identity
    world_placement = np.zeros((nj, PLACEMENT_COLUMNS))
    world_placement[0] = identity
    return CompiledData(
        joint_placement=joint_placement,
        world_placement=world_placement,
        world_motion=np.zeros((nj, 6)),
        velocity=np.zeros((nj, 6)),
        acceleration=np.zeros((nj, 6)),
        force=np.zeros((nj, 6)),
        composite=np.zeros((nj, INERTIA_COLUMNS)),
        mass_matrix=np.zeros((nv, nv)),
        tau=np.zeros(nv),
        jacobian=np.zeros((6, nv)),
        frame_placement=np.eye(4),
        velocity_work=np.zeros(nv),
        row_work=np.zeros(nv),
    )


# --- kernels -----------------------------------------------------------------------
_kernel = cached_njit(inline="always")
"""Kernels are inlined into their compiled callers by numba: passing the model and data
tuples through a call costs more than the smaller kernels themselves, and LLVM does not
inline functions that large."""
_helper = cached_njit()
"""Small helpers: LLVM inlines them (numba-level inlining of these only slows compilation)."""

# Scalar code: each row is loaded once into locals and stored once, and nothing is
# allocated. Spatial vectors are (linear, angular); a symmetric 3×3 is
# (xx, xy, yy, xz, yz, zz).


@_helper
def _cross(a0: float, a1: float, a2: float, b0: float, b1: float, b2: float) -> tuple[float, float, float]:
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@_helper
def _sym_apply(s: np.ndarray, row: int, col: int, x0: float, x1: float, x2: float) -> tuple[float, float, float]:
    """Symmetric 3×3 stored at s[row, col:col + 6] times x."""
    xx, xy, yy, xz, yz, zz = (
        s[row, col],
        s[row, col + 1],
        s[row, col + 2],
        s[row, col + 3],
        s[row, col + 4],
        s[row, col + 5],
    )
    return xx * x0 + xy * x1 + xz * x2, xy * x0 + yy * x1 + yz * x2, xz * x0 + yz * x1 + zz * x2


@_helper
def _rotate(pl: np.ndarray, row: int, x0: float, x1: float, x2: float) -> tuple[float, float, float]:
    """R·x for the placement pl[row]."""
    return (
        pl[row, 0] * x0 + pl[row, 1] * x1 + pl[row, 2] * x2,
        pl[row, 3] * x0 + pl[row, 4] * x1 + pl[row, 5] * x2,
        pl[row, 6] * x0 + pl[row, 7] * x1 + pl[row, 8] * x2,
    )


@_helper
def _rotate_back(pl: np.ndarray, row: int, x0: float, x1: float, x2: float) -> tuple[float, float, float]:
    """Rᵀ·x for the placement pl[row]."""
    return (
        pl[row, 0] * x0 + pl[row, 3] * x1 + pl[row, 6] * x2,
        pl[row, 1] * x0 + pl[row, 4] * x1 + pl[row, 7] * x2,
        pl[row, 2] * x0 + pl[row, 5] * x1 + pl[row, 8] * x2,
    )


@_helper
def _transform_point(pl: np.ndarray, row: int, x0: float, x1: float, x2: float) -> tuple[float, float, float]:
    """R·x + t for the placement pl[row]."""
    r0, r1, r2 = _rotate(pl, row, x0, x1, x2)
    return r0 + pl[row, 9], r1 + pl[row, 10], r2 + pl[row, 11]


@_kernel
def forward_kinematics(cm: CompiledModel, data: CompiledData, q: np.ndarray) -> None:
    """Joint placements, in the parent and in the world, and world motion subspaces at q.

    Fills ``joint_placement`` (liMi = jointPlacement · M_J(q)), ``world_placement``
    (oMi) and ``world_motion`` of ``data``.

    Args:
        cm: Compiled model.
        data: Work buffers.
        q: Configuration (nq,) in Pinocchio's layout [rad], [m], (cos θ, sin θ).
    """
    pl, li, om, wm = cm.placement, data.joint_placement, data.world_placement, data.world_motion
    for i in range(1, cm.njoints):
        kind = cm.kind[i]
        iq = cm.idx_q[i]
        ax, ay, az = cm.axis[i, 0], cm.axis[i, 1], cm.axis[i, 2]
        p00, p01, p02 = pl[i, 0], pl[i, 1], pl[i, 2]
        p10, p11, p12 = pl[i, 3], pl[i, 4], pl[i, 5]
        p20, p21, p22 = pl[i, 6], pl[i, 7], pl[i, 8]
        tx, ty, tz = pl[i, 9], pl[i, 10], pl[i, 11]
        if kind == JOINT_PRISMATIC:
            x = q[iq]
            r00, r01, r02, r10, r11, r12, r20, r21, r22 = p00, p01, p02, p10, p11, p12, p20, p21, p22
            tx += x * (p00 * ax + p01 * ay + p02 * az)
            ty += x * (p10 * ax + p11 * ay + p12 * az)
            tz += x * (p20 * ax + p21 * ay + p22 * az)
        else:
            if kind == JOINT_REVOLUTE:
                c = math.cos(q[iq])
                s = math.sin(q[iq])
            else:
                c = q[iq]
                s = q[iq + 1]
            t = 1.0 - c
            # Rodrigues' formula, as pinocchio::toRotationMatrix(axis, cos, sin).
            m00 = t * ax * ax + c
            m01 = t * ax * ay - s * az
            m02 = t * ax * az + s * ay
            m10 = t * ax * ay + s * az
            m11 = t * ay * ay + c
            m12 = t * ay * az - s * ax
            m20 = t * ax * az - s * ay
            m21 = t * ay * az + s * ax
            m22 = t * az * az + c
            r00 = p00 * m00 + p01 * m10 + p02 * m20
            r01 = p00 * m01 + p01 * m11 + p02 * m21
            r02 = p00 * m02 + p01 * m12 + p02 * m22
            r10 = p10 * m00 + p11 * m10 + p12 * m20
            r11 = p10 * m01 + p11 * m11 + p12 * m21
            r12 = p10 * m02 + p11 * m12 + p12 * m22
            r20 = p20 * m00 + p21 * m10 + p22 * m20
            r21 = p20 * m01 + p21 * m11 + p22 * m21
            r22 = p20 * m02 + p21 * m12 + p22 * m22
        li[i, 0], li[i, 1], li[i, 2] = r00, r01, r02
        li[i, 3], li[i, 4], li[i, 5] = r10, r11, r12
        li[i, 6], li[i, 7], li[i, 8] = r20, r21, r22
        li[i, 9], li[i, 10], li[i, 11] = tx, ty, tz
        # oMi = oM_parent · liMi.
        par = cm.parent[i]
        for r in range(3):
            a0, a1, a2 = om[par, 3 * r], om[par, 3 * r + 1], om[par, 3 * r + 2]
            om[i, 3 * r] = a0 * r00 + a1 * r10 + a2 * r20
            om[i, 3 * r + 1] = a0 * r01 + a1 * r11 + a2 * r21
            om[i, 3 * r + 2] = a0 * r02 + a1 * r12 + a2 * r22
            om[i, 9 + r] = om[par, 9 + r] + a0 * tx + a1 * ty + a2 * tz
        # Motion subspace in world axes at the world origin.
        u0, u1, u2 = _rotate(om, i, ax, ay, az)
        if kind == JOINT_PRISMATIC:
            wm[i, 0], wm[i, 1], wm[i, 2] = u0, u1, u2
            wm[i, 3], wm[i, 4], wm[i, 5] = 0.0, 0.0, 0.0
        else:
            wm[i, 0], wm[i, 1], wm[i, 2] = _cross(om[i, 9], om[i, 10], om[i, 11], u0, u1, u2)
            wm[i, 3], wm[i, 4], wm[i, 5] = u0, u1, u2


@_kernel
def crba_from_kinematics(cm: CompiledModel, data: CompiledData) -> np.ndarray:
    """Joint-space mass matrix at the configuration of the last :func:`forward_kinematics`.

    Composite rigid bodies in world axes about the world origin; the full symmetric
    matrix, with the armature on the diagonal.

    Args:
        cm: Compiled model.
        data: Work buffers, after :func:`forward_kinematics`.

    Returns:
        ``data.mass_matrix`` (nv, nv) [kg], [kg.m], [kg.m^2].
    """
    om, wm, comp, body = data.world_placement, data.world_motion, data.composite, cm.inertia
    out = data.mass_matrix
    for i in range(1, cm.njoints):
        m = body[i, 0]
        c0, c1, c2 = _transform_point(om, i, body[i, 1], body[i, 2], body[i, 3])
        # R·Ic·Rᵀ: row k of R·Ic is Ic·(row k of R), then dot with the rows of R.
        t00, t01, t02 = _sym_apply(body, i, 4, om[i, 0], om[i, 1], om[i, 2])
        t10, t11, t12 = _sym_apply(body, i, 4, om[i, 3], om[i, 4], om[i, 5])
        t20, t21, t22 = _sym_apply(body, i, 4, om[i, 6], om[i, 7], om[i, 8])
        comp[i, 0] = m
        comp[i, 1], comp[i, 2], comp[i, 3] = m * c0, m * c1, m * c2
        # Parallel axes to the world origin: + m·(|c|²·1 − c·cᵀ).
        comp[i, 4] = t00 * om[i, 0] + t01 * om[i, 1] + t02 * om[i, 2] + m * (c1 * c1 + c2 * c2)
        comp[i, 5] = t00 * om[i, 3] + t01 * om[i, 4] + t02 * om[i, 5] - m * c0 * c1
        comp[i, 6] = t10 * om[i, 3] + t11 * om[i, 4] + t12 * om[i, 5] + m * (c0 * c0 + c2 * c2)
        comp[i, 7] = t00 * om[i, 6] + t01 * om[i, 7] + t02 * om[i, 8] - m * c0 * c2
        comp[i, 8] = t10 * om[i, 6] + t11 * om[i, 7] + t12 * om[i, 8] - m * c1 * c2
        comp[i, 9] = t20 * om[i, 6] + t21 * om[i, 7] + t22 * om[i, 8] + m * (c0 * c0 + c1 * c1)
    out[:, :] = 0.0
    for i in range(cm.njoints - 1, 0, -1):
        m, h0, h1, h2 = comp[i, 0], comp[i, 1], comp[i, 2], comp[i, 3]
        v0, v1, v2, w0, w1, w2 = wm[i, 0], wm[i, 1], wm[i, 2], wm[i, 3], wm[i, 4], wm[i, 5]
        # F = Y_c·S_i: linear m·v − h×ω, angular I·ω + h×v.
        x0, x1, x2 = _cross(h0, h1, h2, w0, w1, w2)
        f0, f1, f2 = m * v0 - x0, m * v1 - x1, m * v2 - x2
        n0, n1, n2 = _sym_apply(comp, i, 4, w0, w1, w2)
        x0, x1, x2 = _cross(h0, h1, h2, v0, v1, v2)
        n0, n1, n2 = n0 + x0, n1 + x1, n2 + x2
        vi = cm.idx_v[i]
        j = i
        while j > 0:
            val = wm[j, 0] * f0 + wm[j, 1] * f1 + wm[j, 2] * f2 + wm[j, 3] * n0 + wm[j, 4] * n1 + wm[j, 5] * n2
            vj = cm.idx_v[j]
            out[vi, vj] = val
            out[vj, vi] = val
            j = cm.parent[j]
        par = cm.parent[i]
        if par > 0:
            for k in range(INERTIA_COLUMNS):
                comp[par, k] += comp[i, k]
    for k in range(cm.nv):
        out[k, k] += cm.armature[k]
    return out


@_kernel
def crba(cm: CompiledModel, data: CompiledData, q: np.ndarray) -> np.ndarray:
    """Joint-space mass matrix M(q), as :func:`pinocchio.crba` but full instead of upper-triangular.

    Args:
        cm: Compiled model.
        data: Work buffers.
        q: Configuration (nq,).

    Returns:
        ``data.mass_matrix`` (nv, nv), symmetric, armature on the diagonal.
    """
    forward_kinematics(cm, data, q)
    return crba_from_kinematics(cm, data)


@_kernel
def rnea_from_kinematics(cm: CompiledModel, data: CompiledData, v: np.ndarray, a: np.ndarray) -> np.ndarray:
    """Inverse dynamics at the configuration of the last :func:`forward_kinematics`.

    Pinocchio's recursive Newton–Euler algorithm in the joint frames, gravity as the
    base's acceleration −g, plus ``armature · a``.

    Args:
        cm: Compiled model.
        data: Work buffers, after :func:`forward_kinematics`.
        v: Joint velocity (nv,) [rad/s], [m/s].
        a: Joint acceleration (nv,) [rad/s^2], [m/s^2].

    Returns:
        ``data.tau`` (nv,) = M(q)·a + C(q, v)·v + G(q) [N.m], [N].
    """
    li, body = data.joint_placement, cm.inertia
    vel, acc, frc = data.velocity, data.acceleration, data.force
    for k in range(6):
        vel[0, k] = 0.0
        acc[0, k] = -cm.gravity[k]
    for i in range(1, cm.njoints):
        par = cm.parent[i]
        vi = cm.idx_v[i]
        qd, qdd = v[vi], a[vi]
        ax, ay, az = cm.axis[i, 0], cm.axis[i, 1], cm.axis[i, 2]
        tx, ty, tz = li[i, 9], li[i, 10], li[i, 11]
        # Parent motion into the joint frame (SE3 actInv): ω' = Rᵀ·ω, v' = Rᵀ·(v − t×ω).
        pw0, pw1, pw2 = vel[par, 3], vel[par, 4], vel[par, 5]
        x0, x1, x2 = _cross(tx, ty, tz, pw0, pw1, pw2)
        v0, v1, v2 = _rotate_back(li, i, vel[par, 0] - x0, vel[par, 1] - x1, vel[par, 2] - x2)
        w0, w1, w2 = _rotate_back(li, i, pw0, pw1, pw2)
        pb0, pb1, pb2 = acc[par, 3], acc[par, 4], acc[par, 5]
        x0, x1, x2 = _cross(tx, ty, tz, pb0, pb1, pb2)
        a0, a1, a2 = _rotate_back(li, i, acc[par, 0] - x0, acc[par, 1] - x1, acc[par, 2] - x2)
        b0, b1, b2 = _rotate_back(li, i, pb0, pb1, pb2)
        # Joint motion vJ = S·qd: linear for a prismatic joint, angular otherwise; a += S·qdd.
        if cm.kind[i] == JOINT_PRISMATIC:
            j0, j1, j2, k0, k1, k2 = ax * qd, ay * qd, az * qd, 0.0, 0.0, 0.0
            a0, a1, a2 = a0 + ax * qdd, a1 + ay * qdd, a2 + az * qdd
        else:
            j0, j1, j2, k0, k1, k2 = 0.0, 0.0, 0.0, ax * qd, ay * qd, az * qd
            b0, b1, b2 = b0 + ax * qdd, b1 + ay * qdd, b2 + az * qdd
        v0, v1, v2, w0, w1, w2 = v0 + j0, v1 + j1, v2 + j2, w0 + k0, w1 + k1, w2 + k2
        # a += v × vJ: linear ω×vJ_lin + v×vJ_ang, angular ω×vJ_ang.
        x0, x1, x2 = _cross(w0, w1, w2, j0, j1, j2)
        y0, y1, y2 = _cross(v0, v1, v2, k0, k1, k2)
        z0, z1, z2 = _cross(w0, w1, w2, k0, k1, k2)
        a0, a1, a2 = a0 + x0 + y0, a1 + x1 + y1, a2 + x2 + y2
        b0, b1, b2 = b0 + z0, b1 + z1, b2 + z2
        vel[i, 0], vel[i, 1], vel[i, 2], vel[i, 3], vel[i, 4], vel[i, 5] = v0, v1, v2, w0, w1, w2
        acc[i, 0], acc[i, 1], acc[i, 2], acc[i, 3], acc[i, 4], acc[i, 5] = a0, a1, a2, b0, b1, b2
        # Body inertia about the joint origin: m, h = m·c, I_o = Ic + m·(|c|²·1 − c·cᵀ).
        m, c0, c1, c2 = body[i, 0], body[i, 1], body[i, 2], body[i, 3]
        h0, h1, h2 = m * c0, m * c1, m * c2
        ixx = body[i, 4] + m * (c1 * c1 + c2 * c2)
        ixy = body[i, 5] - m * c0 * c1
        iyy = body[i, 6] + m * (c0 * c0 + c2 * c2)
        ixz = body[i, 7] - m * c0 * c2
        iyz = body[i, 8] - m * c1 * c2
        izz = body[i, 9] + m * (c0 * c0 + c1 * c1)
        # (l, n) = I·v and (f, u) = I·a: linear m·v − h×ω, angular I_o·ω + h×v.
        x0, x1, x2 = _cross(h0, h1, h2, w0, w1, w2)
        l0, l1, l2 = m * v0 - x0, m * v1 - x1, m * v2 - x2
        x0, x1, x2 = _cross(h0, h1, h2, v0, v1, v2)
        n0 = ixx * w0 + ixy * w1 + ixz * w2 + x0
        n1 = ixy * w0 + iyy * w1 + iyz * w2 + x1
        n2 = ixz * w0 + iyz * w1 + izz * w2 + x2
        x0, x1, x2 = _cross(h0, h1, h2, b0, b1, b2)
        f0, f1, f2 = m * a0 - x0, m * a1 - x1, m * a2 - x2
        x0, x1, x2 = _cross(h0, h1, h2, a0, a1, a2)
        u0 = ixx * b0 + ixy * b1 + ixz * b2 + x0
        u1 = ixy * b0 + iyy * b1 + iyz * b2 + x1
        u2 = ixz * b0 + iyz * b1 + izz * b2 + x2
        # f = I·a + v ×* (I·v): linear ω×l, angular ω×n + v×l.
        x0, x1, x2 = _cross(w0, w1, w2, l0, l1, l2)
        y0, y1, y2 = _cross(w0, w1, w2, n0, n1, n2)
        z0, z1, z2 = _cross(v0, v1, v2, l0, l1, l2)
        frc[i, 0], frc[i, 1], frc[i, 2] = f0 + x0, f1 + x1, f2 + x2
        frc[i, 3], frc[i, 4], frc[i, 5] = u0 + y0 + z0, u1 + y1 + z1, u2 + y2 + z2
    tau = data.tau
    for i in range(cm.njoints - 1, 0, -1):
        vi = cm.idx_v[i]
        ax, ay, az = cm.axis[i, 0], cm.axis[i, 1], cm.axis[i, 2]
        f0, f1, f2, u0, u1, u2 = frc[i, 0], frc[i, 1], frc[i, 2], frc[i, 3], frc[i, 4], frc[i, 5]
        if cm.kind[i] == JOINT_PRISMATIC:
            tau[vi] = ax * f0 + ay * f1 + az * f2 + cm.armature[vi] * a[vi]
        else:
            tau[vi] = ax * u0 + ay * u1 + az * u2 + cm.armature[vi] * a[vi]
        par = cm.parent[i]
        if par > 0:
            # Force into the parent frame (SE3 act): f' = R·f, n' = R·n + t×f'.
            g0, g1, g2 = _rotate(li, i, f0, f1, f2)
            e0, e1, e2 = _rotate(li, i, u0, u1, u2)
            x0, x1, x2 = _cross(li[i, 9], li[i, 10], li[i, 11], g0, g1, g2)
            frc[par, 0] += g0
            frc[par, 1] += g1
            frc[par, 2] += g2
            frc[par, 3] += e0 + x0
            frc[par, 4] += e1 + x1
            frc[par, 5] += e2 + x2
    return tau


@_kernel
def rnea(cm: CompiledModel, data: CompiledData, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
    """Inverse dynamics τ = M(q)·a + C(q, v)·v + G(q), as :func:`pinocchio.rnea`.

    Args:
        cm: Compiled model.
        data: Work buffers.
        q: Configuration (nq,).
        v: Joint velocity (nv,) [rad/s], [m/s].
        a: Joint acceleration (nv,) [rad/s^2], [m/s^2].

    Returns:
        ``data.tau`` (nv,) [N.m], [N].
    """
    forward_kinematics(cm, data, q)
    return rnea_from_kinematics(cm, data, v, a)


@_kernel
def frame_jacobian_from_kinematics(cm: CompiledModel, data: CompiledData, frame: int) -> np.ndarray:
    """LOCAL_WORLD_ALIGNED frame Jacobian at the configuration of the last :func:`forward_kinematics`.

    Args:
        cm: Compiled model.
        data: Work buffers, after :func:`forward_kinematics`.
        frame: Pinocchio frame id.

    Returns:
        ``data.jacobian`` (6, nv): rows 0–2 the velocity of the frame's origin in
        world axes, rows 3–5 the angular velocity, per unit joint rate.
    """
    om, wm, jac = data.world_placement, data.world_motion, data.jacobian
    jac[:, :] = 0.0
    jp = cm.frame_parent[frame]
    fp = cm.frame_placement
    px, py, pz = _transform_point(om, jp, fp[frame, 9], fp[frame, 10], fp[frame, 11])
    j = jp
    while j > 0:
        col = cm.idx_v[j]
        w0, w1, w2 = wm[j, 3], wm[j, 4], wm[j, 5]
        # Velocity of the point p: v_origin + ω × p.
        x0, x1, x2 = _cross(w0, w1, w2, px, py, pz)
        jac[0, col], jac[1, col], jac[2, col] = wm[j, 0] + x0, wm[j, 1] + x1, wm[j, 2] + x2
        jac[3, col], jac[4, col], jac[5, col] = w0, w1, w2
        j = cm.parent[j]
    return jac


@_kernel
def frame_jacobian_local_world_aligned(cm: CompiledModel, data: CompiledData, q: np.ndarray, frame: int) -> np.ndarray:
    """Frame Jacobian, as :func:`pinocchio.computeFrameJacobian` in LOCAL_WORLD_ALIGNED.

    Args:
        cm: Compiled model.
        data: Work buffers.
        q: Configuration (nq,).
        frame: Pinocchio frame id.

    Returns:
        ``data.jacobian`` (6, nv), linear rows first.
    """
    forward_kinematics(cm, data, q)
    return frame_jacobian_from_kinematics(cm, data, frame)


@_kernel
def frame_placement_from_kinematics(cm: CompiledModel, data: CompiledData, frame: int) -> np.ndarray:
    """World placement oMf of a frame at the configuration of the last :func:`forward_kinematics`.

    Args:
        cm: Compiled model.
        data: Work buffers, after :func:`forward_kinematics`.
        frame: Pinocchio frame id.

    Returns:
        ``data.frame_placement`` (4, 4) homogeneous transform, translation [m].
    """
    om, fp, out = data.world_placement, cm.frame_placement, data.frame_placement
    jp = cm.frame_parent[frame]
    for col in range(3):
        out[0, col], out[1, col], out[2, col] = _rotate(om, jp, fp[frame, col], fp[frame, 3 + col], fp[frame, 6 + col])
    out[0, 3], out[1, 3], out[2, 3] = _transform_point(om, jp, fp[frame, 9], fp[frame, 10], fp[frame, 11])
    return out


@_kernel
def potential_energy_from_kinematics(cm: CompiledModel, data: CompiledData) -> float:
    """Gravitational potential energy at the configuration of the last :func:`forward_kinematics`.

    Args:
        cm: Compiled model.
        data: Work buffers, after :func:`forward_kinematics`.

    Returns:
        −Σ m_i·g·c_i [J] over the moving bodies, as :func:`pinocchio.computePotentialEnergy`.
    """
    om, body = data.world_placement, cm.inertia
    g0, g1, g2 = cm.gravity[0], cm.gravity[1], cm.gravity[2]
    energy = 0.0
    for i in range(1, cm.njoints):
        c0, c1, c2 = _transform_point(om, i, body[i, 1], body[i, 2], body[i, 3])
        energy -= body[i, 0] * (g0 * c0 + g1 * c1 + g2 * c2)
    return energy


@_kernel
def mass_moment_from_kinematics(cm: CompiledModel, data: CompiledData) -> tuple[float, float, float, float]:
    """Total mass and first moment of mass of every body, the root's own included, at the last kinematics.

    With a moving root (placement R0, p0 in the world) the world potential energy is
    −m·(g·p0) − (R0ᵀ·g)·h, Pinocchio's :func:`pinocchio.computePotentialEnergy` of the tree on a free flyer.

    Args:
        cm: Compiled model.
        data: Work buffers, after :func:`forward_kinematics`.

    Returns:
        (m [kg], h = Σ m_i·c_i (3) [kg.m] in the root's axes about its origin), row 0 (the universe) included.
    """
    om, body = data.world_placement, cm.inertia
    mass = body[0, 0]
    h0, h1, h2 = mass * body[0, 1], mass * body[0, 2], mass * body[0, 3]
    for i in range(1, cm.njoints):
        c0, c1, c2 = _transform_point(om, i, body[i, 1], body[i, 2], body[i, 3])
        m = body[i, 0]
        mass += m
        h0, h1, h2 = h0 + m * c0, h1 + m * c1, h2 + m * c2
    return mass, h0, h1, h2


@_kernel
def potential_energy(cm: CompiledModel, data: CompiledData, q: np.ndarray) -> float:
    """Gravitational potential energy at q, as :func:`pinocchio.computePotentialEnergy`.

    Args:
        cm: Compiled model.
        data: Work buffers.
        q: Configuration (nq,).

    Returns:
        Potential energy [J].
    """
    forward_kinematics(cm, data, q)
    return potential_energy_from_kinematics(cm, data)


@_kernel
def actuator_space_dynamics(
    cm: CompiledModel,
    data: CompiledData,
    y: np.ndarray,
    big_s: np.ndarray,
    a_bias: np.ndarray,
    sd: np.ndarray,
    m_s: np.ndarray,
    b_s: np.ndarray,
) -> None:
    """Rigid-body terms projected onto actuator coordinates, as ``Plant.mechanics``.

    With ẏ = S·ṡ and ÿ = S·s̈ + Ṡ·ṡ::

        M_s = Sᵀ·M(y)·S,   b_s = Sᵀ·rnea(y, S·ṡ, Ṡ·ṡ) = C_s·ṡ + G_s

    Leaves ``data`` at y: :func:`frame_jacobian_from_kinematics` and
    :func:`potential_energy_from_kinematics` may follow without another
    :func:`forward_kinematics`; ``data.mass_matrix`` then holds M(y), ``data.tau``
    rnea(y, S·ṡ, Ṡ·ṡ) and ``data.velocity_work`` ẏ = S·ṡ.

    Args:
        cm: Compiled model.
        data: Work buffers.
        y: Configuration (nq,).
        big_s: Velocity map S = ∂ẏ/∂ṡ (nv, nu).
        a_bias: Bias acceleration Ṡ·ṡ (nv,).
        sd: Actuator rates ṡ (nu,).
        m_s: Output (nu, nu), overwritten with M_s (exactly symmetric).
        b_s: Output (nu,), overwritten with b_s.
    """
    nv = cm.nv
    nu = big_s.shape[1]
    forward_kinematics(cm, data, y)
    m_y = crba_from_kinematics(cm, data)
    vel = data.velocity_work
    for k in range(nv):
        total = 0.0
        for c in range(nu):
            total += big_s[k, c] * sd[c]
        vel[k] = total
    tau = rnea_from_kinematics(cm, data, vel, a_bias)
    row = data.row_work
    for p in range(nu):
        # row = (column p of S)ᵀ·M, skipping the zeros of S (it is sparse).
        for k in range(nv):
            row[k] = 0.0
        total_b = 0.0
        for i in range(nv):
            sip = big_s[i, p]
            if sip != 0.0:
                total_b += sip * tau[i]
                for k in range(nv):
                    row[k] += sip * m_y[i, k]
        b_s[p] = total_b
        for c in range(p, nu):
            total = 0.0
            for k in range(nv):
                total += row[k] * big_s[k, c]
            m_s[p, c] = total
            m_s[c, p] = total


@_kernel
def actuator_dynamics_loop(
    cm: CompiledModel,
    data: CompiledData,
    y: np.ndarray,
    big_s: np.ndarray,
    a_bias: np.ndarray,
    sd: np.ndarray,
    m_s: np.ndarray,
    b_s: np.ndarray,
    n: int,
) -> float:
    """Benchmark: n calls of :func:`actuator_space_dynamics` from compiled code (y nudged between calls)."""
    total = 0.0
    for k in range(n):
        y[0] += 1e-9 if k % 2 == 0 else -1e-9
        actuator_space_dynamics(cm, data, y, big_s, a_bias, sd, m_s, b_s)
        total += m_s[0, 0] + b_s[0]
    return total


__all__ = [
    "INERTIA_COLUMNS",
    "JOINT_PRISMATIC",
    "JOINT_REVOLUTE",
    "JOINT_REVOLUTE_UNBOUNDED",
    "JOINT_UNIVERSE",
    "PLACEMENT_COLUMNS",
    "ROOT_ACCELERATION",
    "ROOT_INPUTS",
    "ROOT_SLOTS",
    "ROOT_VELOCITY",
    "RO_COUPLING",
    "RO_FORCE",
    "SUPPORTED_JOINTS",
    "CompiledData",
    "CompiledModel",
    "actuator_space_dynamics",
    "compile_model",
    "crba",
    "crba_from_kinematics",
    "create_data",
    "forward_kinematics",
    "frame_jacobian_from_kinematics",
    "frame_jacobian_local_world_aligned",
    "frame_placement_from_kinematics",
    "mass_moment_from_kinematics",
    "potential_energy",
    "potential_energy_from_kinematics",
    "rnea",
    "rnea_from_kinematics",
    "root_output_length",
    "root_tail_length",
]

"""The paper's geometric symbols, read from a wrist's Pinocchio model.

The URDF is the source of truth: :func:`geometry_from_model` measures the pivot
frames ``O1`` … ``O6``, ``floor_plate`` and ``tool`` at q = 0 and returns the
symbols of the paper's Figs. 3 and 4 (with ERRATA E4: l1 and l2 are the pivot
distances at the lower joint limits). It also checks the structure the paper's
formulas assume: the pitch axis is x0 through Σ0's origin, the swing axis meets it
there at right angles, the roll axis is the tool axis, O2 lies on the pitch axis
and O4 on the swing axis, each linkage is planar, and extending a rod increases its
joint angle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..errors import GeometryError

REQUIRED_FRAMES = ("floor_plate", "O1", "O2", "O3", "O4", "O5", "O6", "tool")

CYLINDER_PIVOTS = {"pitch": ("O1", "O3"), "swing": ("O5", "O6")}
"""(base pivot, rod pivot) frames of each cylinder (Figs. 3 and 4)."""
"""Frames every wrist URDF must define (as links attached by fixed joints)."""

JOINT_NAMES = ("pitch", "swing", "roll")
"""Joint names, proximal to distal: pitch α (revolute), side swing β (revolute), roll γ (continuous)."""

_TOL = 1e-7  # [m] and [-]: structural tolerance on the URDF's numbers


@dataclass(frozen=True)
class WristGeometry:
    """The wrist's geometry with the paper's symbols (Figs. 2–4, ERRATA E4).

    Attributes:
        l0: Distance from Σ0's origin to the tool point P [m].
        a1: Horizontal distance between pivots O1 and O2 [m].
        b1: Distance of O2 (on the pitch axis) from the floor plate [m].
        c1: Crank length |O2O3| [m].
        e1: Distance of O1 from the floor plate [m].
        l1: |O1O3| at α = alpha_min (pitch rod fully retracted) [m].
        a2: Distance of O5 from O4 along the pitch axis [m].
        b2: Distance of O6 from O4 along the tool axis [m].
        c2: Distance of O6 from the tool axis [m].
        e2: Distance of O5 from O4 along the tool axis [m].
        l2: |O5O6| at β = beta_min (swing rod fully retracted) [m].
        alpha_min: Pitch lower limit [rad].
        alpha_max: Pitch upper limit [rad].
        beta_min: Side-swing lower limit [rad].
        beta_max: Side-swing upper limit [rad].
    """

    l0: float
    a1: float
    b1: float
    c1: float
    e1: float
    l1: float
    a2: float
    b2: float
    c2: float
    e2: float
    l2: float
    alpha_min: float
    alpha_max: float
    beta_min: float
    beta_max: float

    @property
    def d1(self) -> float:
        """|O1O2| = √(a1² + (b1 − e1)²) [m]."""
        return math.hypot(self.a1, self.b1 - self.e1)

    @property
    def r5(self) -> float:
        """|O4O5| = √(a2² + e2²) [m]."""
        return math.hypot(self.a2, self.e2)

    @property
    def r6(self) -> float:
        """|O4O6| = √(b2² + c2²) [m]."""
        return math.hypot(self.b2, self.c2)


def _axis_line(model: pin.Model, data: pin.Data, joint_id: int) -> tuple[np.ndarray, np.ndarray]:
    """Origin [m] and unit axis of a 1-DOF joint in the world frame at the current data."""
    jac = pin.getJointJacobian(model, data, joint_id, pin.ReferenceFrame.LOCAL)
    col = jac[:, model.joints[joint_id].idx_v]
    placement = data.oMi[joint_id]
    axis = placement.rotation @ col[3:]
    return placement.translation.copy(), axis / np.linalg.norm(axis)


def _check_axis(name: str, origin: np.ndarray, axis: np.ndarray, expected: np.ndarray) -> None:
    if np.linalg.norm(axis - expected) > _TOL:
        raise GeometryError(
            f"joint '{name}' axis at q = 0 is {np.round(axis, 9).tolist()} in Σ0, expected {expected.tolist()}"
        )
    offset = float(np.linalg.norm(np.cross(origin, axis)))
    if offset > _TOL:
        raise GeometryError(f"joint '{name}' axis misses Σ0's origin by {offset:.3g} m (the axes must meet there)")


def signed_angle(u: np.ndarray, v: np.ndarray, axis: np.ndarray) -> float:
    """Angle from u to v about ``axis`` (right-hand rule), in (−π, π] [rad].

    Args:
        u: First vector (3,).
        v: Second vector (3,).
        axis: Unit rotation axis (3,), perpendicular to u and v.

    Returns:
        The signed angle [rad].
    """
    return math.atan2(float(np.dot(np.cross(u, v), axis)), float(np.dot(u, v)))


def geometry_from_model(model: pin.Model) -> WristGeometry:
    """Measure the paper's symbols on a wrist model.

    Args:
        model: Pinocchio model of a wrist URDF (joints ``pitch``, ``swing``,
            ``roll``; frames :data:`REQUIRED_FRAMES`).

    Returns:
        The wrist geometry.

    Raises:
        GeometryError: If a frame or joint is missing, the axes do not meet at Σ0's
            origin as in eq. (1), a linkage is not planar, O2/O4 are off their axes,
            or extending a rod would decrease its angle.
    """
    for name in JOINT_NAMES:
        if not model.existJointName(name):
            raise GeometryError(f"the model has no joint named '{name}' (needs {', '.join(JOINT_NAMES)})")
    for name in REQUIRED_FRAMES:
        if not model.existFrame(name):
            raise GeometryError(f"the model has no frame named '{name}' (needs {', '.join(REQUIRED_FRAMES)})")
    ids = [model.getJointId(n) for n in JOINT_NAMES]
    if ids != [1, 2, 3] or [model.parents[i] for i in ids] != [0, 1, 2]:
        raise GeometryError("joints must form the chain base → pitch → swing → roll")
    data = model.createData()
    q0 = pin.neutral(model)
    pin.computeJointJacobians(model, data, q0)
    pin.updateFramePlacements(model, data)
    ex, ey, ez = np.eye(3)
    lines = [_axis_line(model, data, i) for i in ids]
    for name, (origin, axis), expected in zip(JOINT_NAMES, lines, (ex, ey, ez), strict=True):
        _check_axis(name, origin, axis, expected)

    def at(name: str) -> np.ndarray:
        return data.oMf[model.getFrameId(name)].translation.copy()

    p = {n: at(n) for n in REQUIRED_FRAMES}
    tool = p["tool"]
    if abs(tool[0]) > _TOL or abs(tool[1]) > _TOL or tool[2] <= 0.0:
        raise GeometryError(f"tool frame at q = 0 is {tool.tolist()}, expected (0, 0, l0) with l0 > 0")
    frame_joint = {n: model.frames[model.getFrameId(n)].parentJoint for n in REQUIRED_FRAMES}
    expected_joint = {
        "floor_plate": 0,
        "O1": 0,
        "O2": ids[0],
        "O3": ids[0],
        "O4": ids[0],
        "O5": ids[0],
        "O6": ids[1],
        "tool": ids[2],
    }
    for name, joint in expected_joint.items():
        if frame_joint[name] != joint:
            raise GeometryError(
                f"frame '{name}' must be carried by {model.names[joint]!r}, not {model.names[frame_joint[name]]!r}"
            )
    o1, o2, o3, o4, o5, o6 = (p[f"O{i}"] for i in range(1, 7))
    # Pitch linkage: plane x = const, O2 on the pitch axis.
    if abs(o2[1]) > _TOL or abs(o2[2]) > _TOL:
        raise GeometryError(f"O2 = {o2.tolist()} is not on the pitch axis x0")
    if max(abs(o1[0] - o2[0]), abs(o3[0] - o2[0])) > _TOL:
        raise GeometryError("pitch linkage O1–O2–O3 is not planar (x0 coordinates differ)")
    # Swing linkage: plane y = const in the pitch link, O4 on the swing axis.
    if abs(o4[0]) > _TOL or abs(o4[2]) > _TOL:
        raise GeometryError(f"O4 = {o4.tolist()} is not on the swing axis")
    if max(abs(o5[1] - o4[1]), abs(o6[1] - o4[1])) > _TOL:
        raise GeometryError("swing linkage O5–O4–O6 is not planar (y coordinates differ)")
    floor_z = p["floor_plate"][2]
    b1, e1 = abs(o2[2] - floor_z), abs(o1[2] - floor_z)
    if abs((b1 - e1) - abs(o1[2] - o2[2])) > _TOL:
        raise GeometryError("O1 must lie between the floor plate and the pitch axis (b1 > e1)")

    lower, upper = model.lowerPositionLimit, model.upperPositionLimit
    alpha_min, alpha_max = float(lower[0]), float(upper[0])
    beta_min, beta_max = float(lower[1]), float(upper[1])
    # Extending a rod must increase its angle (ERRATA E4): the signed angle at the
    # crank pivot grows with the joint angle, so it must stay inside (0, π).
    phi1_0 = signed_angle(o1 - o2, o3 - o2, ex)
    phi2_0 = signed_angle(o5 - o4, o6 - o4, ey)
    for label, phi0, lo, hi in (("pitch", phi1_0, alpha_min, alpha_max), ("swing", phi2_0, beta_min, beta_max)):
        if not (phi0 + lo > 0.0 and phi0 + hi < math.pi):
            raise GeometryError(
                f"{label} linkage: the crank angle runs over [{math.degrees(phi0 + lo):.2f}, "
                f"{math.degrees(phi0 + hi):.2f}] deg; it must stay inside (0, 180) deg and grow "
                "with the joint angle (extending the rod increases the angle)"
            )

    def length_at(joint_value: float, which: str) -> float:
        q = q0.copy()
        q[0 if which == "pitch" else 1] = joint_value
        d = model.createData()
        pin.framesForwardKinematics(model, d, q)
        a, b = CYLINDER_PIVOTS[which]
        return float(np.linalg.norm(d.oMf[model.getFrameId(a)].translation - d.oMf[model.getFrameId(b)].translation))

    return WristGeometry(
        l0=float(tool[2]),
        a1=float(abs(o1[1] - o2[1])),
        b1=float(b1),
        c1=float(np.linalg.norm(o3 - o2)),
        e1=float(e1),
        l1=length_at(alpha_min, "pitch"),
        a2=float(abs(o5[0] - o4[0])),
        b2=float(abs(o6[2] - o4[2])),
        c2=float(abs(o6[0] - o4[0])),
        e2=float(abs(o5[2] - o4[2])),
        l2=length_at(beta_min, "swing"),
        alpha_min=alpha_min,
        alpha_max=alpha_max,
        beta_min=beta_min,
        beta_max=beta_max,
    )

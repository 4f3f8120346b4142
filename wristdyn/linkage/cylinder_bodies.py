"""The cylinders' own bodies: an augmented Pinocchio tree and its stroke-space projection.

Each cylinder is two bodies: a barrel pinned at its base pivot (O1 on the base, O5
on the pitch component), turning about the linkage plane's normal, and a rod
sliding in it whose end is the rod pivot (O3, O6). Added to the wrist's tree they
give a 7-DOF augmented model with coordinates::

    y = (α, β, γ, ψ1, x1, ψ2, x2)     (Pinocchio: α, β, cos γ, sin γ, ψ1, x1, ψ2, x2)

where ψi is the barrel's swing about its pivot and xi the rod's extension. The loop
closes at the rod pivots; there, every coordinate is a closed-form function of one
actuator coordinate of s = (x1, x2, θm): α(x1), ψ1(x1) = σ1·(χ1(x1) − χ1(0)), β(x2),
ψ2(x2), γ = θm, with χ the triangle's angle at the barrel pivot. So ẏ = S(s)·ṡ and
ÿ = S·s̈ + Ṡ·ṡ with a sparse S, and the reduced dynamics of the closed chain are
Pinocchio's own terms projected::

    M_s = Sᵀ·M_y·S,   C_s = Sᵀ·(M_y·Ṡ + C_y·S),   G_s = Sᵀ·G_y

Since Ṁ_y − 2·C_y is skew-symmetric, so is Ṁ_s − 2·C_s. :mod:`wristdyn.model.closed_chain`
closes the same tree with Pinocchio loop constraints to verify this map.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from .._cache import python_function
from ..design.geometry import signed_angle
from ..errors import GeometryError
from .compiled_linkage import LINKAGE_FIELDS, actuator_terms_source
from .triangle import Linkages, TriangleLinkage

CYLINDER_NAMES = ("pitch", "swing")


@dataclass(frozen=True)
class CylinderInertia:
    """Own bodies of a hydraulic cylinder, from the URDF's wristdyn extension.

    Attributes:
        name: ``"pitch"`` or ``"swing"``.
        base_pivot: Frame of the barrel's pivot (``O1`` or ``O5``).
        rod_pivot: Frame of the rod end's pivot (``O3`` or ``O6``).
        barrel_mass: Barrel mass [kg].
        barrel_com: Barrel centre of mass from the base pivot along the axis [m].
        barrel_inertia: Transverse, about the barrel's centre of mass [kg.m^2].
        barrel_axial_inertia: About the cylinder axis [kg.m^2].
        rod_mass: Rod and piston mass [kg].
        rod_com: Rod centre of mass from the rod-end pivot along the axis [m].
        rod_inertia: Transverse, about the rod's centre of mass [kg.m^2].
        rod_axial_inertia: About the cylinder axis [kg.m^2].
        barrel_radius: Visual radius [m].
        rod_radius: Visual radius [m].
    """

    name: str
    base_pivot: str
    rod_pivot: str
    barrel_mass: float
    barrel_com: float
    barrel_inertia: float
    barrel_axial_inertia: float
    rod_mass: float
    rod_com: float
    rod_inertia: float
    rod_axial_inertia: float
    barrel_radius: float
    rod_radius: float

    def barrel_spatial_inertia(self) -> pin.Inertia:
        """Barrel inertia in its joint frame (x along the cylinder axis, origin at the base pivot)."""
        return pin.Inertia(
            self.barrel_mass,
            np.array([self.barrel_com, 0.0, 0.0]),
            np.diag([self.barrel_axial_inertia, self.barrel_inertia, self.barrel_inertia]),
        )

    def rod_spatial_inertia(self) -> pin.Inertia:
        """Rod inertia in its joint frame (origin at the rod-end pivot, x along the axis)."""
        return pin.Inertia(
            self.rod_mass,
            np.array([-self.rod_com, 0.0, 0.0]),
            np.diag([self.rod_axial_inertia, self.rod_inertia, self.rod_inertia]),
        )


@dataclass(frozen=True)
class CylinderJoint:
    """Where one cylinder sits in the augmented tree.

    Attributes:
        name: ``"pitch"`` or ``"swing"``.
        linkage: Its triangle linkage.
        barrel_joint: Pinocchio joint id of the barrel's revolute joint.
        rod_joint: Pinocchio joint id of the rod's prismatic joint.
        rod_end_frame: Frame id of the rod end (the rod pivot, on the rod).
        pivot_frame: Frame id of the rod pivot on the wrist (O3 or O6).
        sign: σ = ±1 with ψ = σ·(χ(x) − χ(0)).
    """

    name: str
    linkage: TriangleLinkage
    barrel_joint: int
    rod_joint: int
    rod_end_frame: int
    pivot_frame: int
    sign: float


def _placement_at(model: pin.Model, q: np.ndarray, frame: str, joint: int) -> np.ndarray:
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    return np.asarray(data.oMi[joint].actInv(data.oMf[model.getFrameId(frame)]).translation)


class CylinderBodiesModel:
    """The wrist plus its cylinders' own bodies, projected onto actuator space.

    Attributes:
        model: The augmented Pinocchio model (nq = 8, nv = 7).
        data: Its data.
        joints: One :class:`CylinderJoint` per cylinder, pitch then swing.
    """

    def __init__(self, wrist_model: pin.Model, linkages: Linkages, cylinders: dict[str, CylinderInertia]) -> None:
        """Add the barrels and rods to a copy of the wrist's tree.

        Args:
            wrist_model: The wrist's Pinocchio model (joints pitch, swing, roll).
            linkages: The wrist's linkages.
            cylinders: Own bodies of the ``"pitch"`` and ``"swing"`` cylinders.

        Raises:
            GeometryError: If a cylinder is missing or its pivots do not match the linkage.
        """
        missing = [n for n in CYLINDER_NAMES if n not in cylinders]
        if missing:
            raise GeometryError(f"no own-body data for cylinder(s) {missing} in the URDF's <wristdyn> block")
        model = pin.Model(wrist_model)
        q_wrist = pin.neutral(wrist_model)
        joints = []
        # Pinocchio needs every subtree's velocity indices contiguous: the swing
        # cylinder (carried by the pitch link) goes right after the wrist's joints,
        # before the pitch cylinder (carried by the base).
        for name, parent_joint, driven_joint, linkage in (
            ("swing", 1, 2, linkages.swing),
            ("pitch", 0, 1, linkages.pitch),
        ):
            cyl = cylinders[name]
            data = wrist_model.createData()
            pin.forwardKinematics(wrist_model, data, q_wrist)
            # Plane normal: the driven joint's axis, in the frame of the joint carrying the barrel.
            jac = pin.computeJointJacobians(wrist_model, data, q_wrist)
            axis_world = jac[3:, wrist_model.joints[driven_joint].idx_v]
            normal = data.oMi[parent_joint].rotation.T @ (axis_world / np.linalg.norm(axis_world))
            q_min = q_wrist.copy()
            q_min[driven_joint - 1] = linkage.angle_min
            q_max = q_wrist.copy()
            q_max[driven_joint - 1] = linkage.angle_max
            a = _placement_at(wrist_model, q_min, cyl.base_pivot, parent_joint)
            b_min = _placement_at(wrist_model, q_min, cyl.rod_pivot, parent_joint)
            b_max = _placement_at(wrist_model, q_max, cyl.rod_pivot, parent_joint)
            u_min = b_min - a
            if abs(np.linalg.norm(u_min) - linkage.l) > 1e-9:
                raise GeometryError(
                    f"{name} cylinder: pivots {cyl.base_pivot}-{cyl.rod_pivot} do not match the linkage"
                )
            u_min /= np.linalg.norm(u_min)
            y_axis = np.cross(normal, u_min)
            rotation = np.column_stack([u_min, y_axis, normal])
            swing_actual = signed_angle(u_min, b_max - a, normal)
            chi = linkage.base_angle_derivatives(np.array([0.0, linkage.stroke_max]))[0]
            swing_chi = float(chi[1] - chi[0])
            sign = math.copysign(1.0, swing_actual * swing_chi)
            if abs(swing_actual - sign * swing_chi) > 1e-9:
                raise GeometryError(f"{name} cylinder: barrel swing {swing_actual} rad does not match the triangle")
            barrel = model.addJoint(parent_joint, pin.JointModelRZ(), pin.SE3(rotation, a), f"{name}_barrel")
            model.appendBodyToJoint(barrel, cyl.barrel_spatial_inertia(), pin.SE3.Identity())
            model.addBodyFrame(f"{name}_barrel_body", barrel, pin.SE3.Identity(), model.addJointFrame(barrel))
            rod = model.addJoint(
                barrel, pin.JointModelPX(), pin.SE3(np.eye(3), np.array([linkage.l, 0.0, 0.0])), f"{name}_rod"
            )
            model.appendBodyToJoint(rod, cyl.rod_spatial_inertia(), pin.SE3.Identity())
            rod_end = model.addBodyFrame(f"{name}_rod_end", rod, pin.SE3.Identity(), model.addJointFrame(rod))
            model.lowerPositionLimit[model.joints[rod].idx_q] = 0.0
            model.upperPositionLimit[model.joints[rod].idx_q] = linkage.stroke_max
            joints.append(CylinderJoint(name, linkage, barrel, rod, rod_end, model.getFrameId(cyl.rod_pivot), sign))
        self.model = model
        self.data = model.createData()
        self.joints = (joints[1], joints[0])
        self._chi0 = tuple(float(j.linkage.base_angle_derivatives(0.0)[0]) for j in self.joints)
        self._y = pin.neutral(model)
        self._S = np.zeros((model.nv, 3))
        self._Sdot = np.zeros((model.nv, 3))
        self._second = np.zeros(model.nv)
        self._lp = np.zeros((2, LINKAGE_FIELDS))
        for k, joint in enumerate(self.joints):
            lk = joint.linkage
            self._lp[k] = (
                lk.d,
                lk.c,
                lk.l,
                lk.angle_min,
                lk.phi0,
                joint.sign,
                self._chi0[k],
                model.joints[joint.barrel_joint].idx_q,
                model.joints[joint.barrel_joint].idx_v,
                model.joints[joint.rod_joint].idx_v,
            )
        self._fy = pin.neutral(model)
        self._fS = np.zeros((model.nv, 3))
        self._fsecond = np.zeros(model.nv)
        self._fv = np.zeros(model.nv)
        self._fbias = np.zeros(model.nv)
        self._fzero = np.zeros(model.nv)
        self._fwork = np.zeros((7, 3))
        self._generated: Any = None
        self._terms: Any = None
        self._out = (np.zeros((3, 3)), np.zeros((3, 3)), np.zeros(3))
        self._S[2, 2] = 1.0
        # Which actuator coordinate each augmented velocity depends on (fixed by structure).
        self.column_of_velocity = np.array([0, 1, 2] + [0] * (model.nv - 3), dtype=np.int64)
        for k, joint in enumerate(self.joints):
            self._S[model.joints[joint.rod_joint].idx_v, k] = 1.0
            for jid in (joint.barrel_joint, joint.rod_joint):
                self.column_of_velocity[model.joints[jid].idx_v] = k

    def coordinates(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Augmented configuration and its velocity map at actuator coordinates s.

        Args:
            s: (x1 [m], x2 [m], θm [rad]), strokes within their ranges.

        Returns:
            (y (8,) Pinocchio configuration, S (7, 3), second (7,)): ``second[i]`` is
            d²y_i/ds_j² for the one actuator coordinate j = ``column_of_velocity[i]``
            that y_i depends on. Fresh arrays, owned by the caller.

        Raises:
            StrokeRangeError: If a stroke is outside its range.
        """
        for k in (0, 1):
            self.joints[k].linkage.check_stroke(float(s[k]))
        y, big_s, second = self.coordinates_unchecked(np.asarray(s, dtype=float))
        return y.copy(), big_s.copy(), second.copy()

    def coordinates_unchecked(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`coordinates` without range checks, for integrator inner loops.

        Args:
            s: Actuator coordinates, strokes inside each linkage's closure range.

        Returns:
            (y, S, second) as :meth:`coordinates`; the arrays are reused between calls.
        """
        y, big_s, second = self._y, self._S, self._second
        model_joints = self.model.joints
        for k in (0, 1):
            joint = self.joints[k]
            x = float(s[k])
            angle, ratio, ratio_d, chi, dchi, ddchi = joint.linkage.unchecked(x)
            y[k] = angle
            big_s[k, k] = ratio
            second[k] = ratio_d
            jm = model_joints[joint.barrel_joint]
            y[jm.idx_q] = joint.sign * (chi - self._chi0[k])
            y[jm.idx_q + 1] = x
            big_s[jm.idx_v, k] = joint.sign * dchi
            second[jm.idx_v] = joint.sign * ddchi
        y[2] = math.cos(s[2])
        y[3] = math.sin(s[2])
        return y, big_s, second

    def velocity_map_derivative(self, s: np.ndarray, sd: np.ndarray) -> np.ndarray:
        """Ṡ(s, ṡ) (7, 3), so that ÿ = S·s̈ + Ṡ·ṡ.

        Args:
            s: Actuator coordinates [m, m, rad].
            sd: Actuator rates [m/s, m/s, rad/s].
        """
        _, _, second = self.coordinates(s)
        sdot = np.zeros((self.model.nv, 3))
        rows = np.arange(self.model.nv)
        cols = self.column_of_velocity
        sdot[rows, cols] = second * np.asarray(sd, dtype=float)[cols]
        return sdot

    def fast_dynamics(self, s: np.ndarray, sd: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`dynamics` through the kernel generated from this Pinocchio model (≈ 20× faster).

        M_s and G_s equal :meth:`dynamics`'s; C_s is the Christoffel factorisation of
        the same equations (C_s·ṡ equal, Ṁ_s − 2·C_s skew), see
        :func:`wristdyn.linkage.compiled_linkage.actuator_terms`. Inputs are trusted (validate first).

        Args:
            s: Actuator coordinates (3,) float64, strokes in range [m, m, rad].
            sd: Actuator rates (3,) float64 [m/s, m/s, rad/s].
        """
        terms = self._terms if self._terms is not None else self._load_terms()
        m_s, c_s, g_s = self._out
        terms(
            s,
            sd,
            self._lp,
            self.column_of_velocity,
            self._fy,
            self._fS,
            self._fsecond,
            self._fv,
            self._fbias,
            self._fzero,
            m_s,
            c_s,
            g_s,
            self._fwork,
        )
        return m_s.copy(), c_s.copy(), g_s.copy()

    def _load_terms(self) -> Any:
        from ..model.codegen import _load_generated

        gen = self.generated_kernel()
        module, _ = _load_generated(actuator_terms_source(python_function(gen.dynamics).__module__), None)
        self._terms = module.actuator_terms
        return self._terms

    def generated_kernel(self) -> Any:
        """The M_s, b_s kernel generated from this model (:func:`wristdyn.model.codegen.generate_actuator_dynamics`).

        Generated and compiled on first use (a few seconds), then loaded from the disk cache.
        """
        if self._generated is None:
            from ..model.codegen import generate_actuator_dynamics

            pattern = np.zeros((self.model.nv, 3), dtype=bool)
            pattern[np.arange(self.model.nv), self.column_of_velocity] = True
            self._generated = generate_actuator_dynamics(self.model, pattern, frame="tool")
        return self._generated

    def dynamics(self, s: np.ndarray, sd: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Reduced closed-chain dynamics in actuator space.

        Args:
            s: Actuator coordinates (x1 [m], x2 [m], θm [rad]).
            sd: Actuator rates [m/s, m/s, rad/s].

        Returns:
            (M_s (3, 3), C_s (3, 3), G_s (3,)) in [kg]/[kg.m^2], [N.s/m]/..., [N]/[N.m].
        """
        y, big_s, second = self.coordinates(s)
        v = big_s @ sd
        m_y = pin.crba(self.model, self.data, y)
        c_y = pin.computeCoriolisMatrix(self.model, self.data, y, v)
        g_y = pin.computeGeneralizedGravity(self.model, self.data, y)
        sdot = np.zeros_like(big_s)
        rows = np.arange(self.model.nv)
        sdot[rows, self.column_of_velocity] = second * sd[self.column_of_velocity]
        m_s = big_s.T @ m_y @ big_s
        c_s = big_s.T @ (m_y @ sdot + c_y @ big_s)
        g_s = big_s.T @ g_y
        return 0.5 * (m_s + m_s.T), c_s, g_s

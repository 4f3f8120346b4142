"""The wrist's rigid-body model in joint space, through Pinocchio.

``q = (α, β, γ)`` are three angles [rad]: pitch about x0, side swing about the
rotated y, roll about the tool axis. Pinocchio represents the continuous roll joint
by (cos γ, sin γ); the conversion happens inside. Velocities and accelerations are
the joint rates (α̇, β̇, γ̇) [rad/s] and (α̈, β̈, γ̈) [rad/s^2].

The equation of motion is ERRATA E11's corrected eq. (19)::

    M(q)·q̈ + C(q, q̇)·q̇ + G(q) + τ_c(q̇) = τ + Jᵀ(q)·F_tool

with τ_c = joint_damping·q̇ and J the tool Jacobian at P.
"""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from ..design.description import WristDesign, default_design, default_urdf_path
from ..design.geometry import CYLINDER_PIVOTS, JOINT_NAMES, WristGeometry, geometry_from_model
from ..design.urdf_check import Finding, validate_urdf_text
from ..errors import (
    ArgumentTypeError,
    InputShapeError,
    JointLimitError,
    ModelError,
    NonFiniteError,
    ParameterError,
    UnknownNameError,
    URDFError,
    UsageError,
    boolean,
    real_array,
    real_number,
)
from ..linkage.cylinder_bodies import CylinderBodiesModel, CylinderInertia
from ..linkage.triangle import Linkages

STANDARD_GRAVITY = 9.80665
"""Standard acceleration of gravity [m/s^2]."""

ArrayLike = Sequence[float] | np.ndarray

_LIMIT_SLACK = 1e-12  # [rad]: round-off tolerated at a joint limit in strict mode


_NDARRAY = np.ndarray
_LOCAL_WORLD_ALIGNED = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_F64 = np.dtype(np.float64)
_SHAPE_TEXT = {n: f"shape ({n},)" for n in (2, 3, 4, 6)}


def _vector(name: str, value: Any, size: int) -> np.ndarray:
    """Validate a vector argument: real numbers, shape (size,), finite.

    A float64 array of the right shape is returned as it is (no copy): this is the
    hot path of every dynamics call, kept to a few hundred nanoseconds.

    Raises:
        ArgumentTypeError: If value is None, a string, or holds non-real entries.
        InputShapeError: If its shape is not (size,).
        NonFiniteError: If it contains NaN or ±inf.
    """
    if value.__class__ is _NDARRAY and value.dtype is _F64 and value.ndim == 1:
        arr: np.ndarray = value
        values = arr.tolist()
        if len(values) != size:
            raise InputShapeError(name, arr.shape, f"({size},)")
    else:
        arr = real_array(name, value, _SHAPE_TEXT.get(size) or f"shape ({size},)")
        if arr.shape != (size,):
            raise InputShapeError(name, arr.shape, f"({size},)")
        values = arr.tolist()
    total = 0.0
    for x in values:
        total += x - x  # 0 for a finite x, NaN for NaN or ±inf (a plain sum would overflow on large finite values)
    if total != 0.0:
        raise NonFiniteError(name, arr)
    return arr


def _vector3(name: str, value: ArrayLike) -> np.ndarray:
    """:func:`_vector` for size 3, with a fast path for a finite float64 (3,) array (returned as is)."""
    if value.__class__ is _NDARRAY and value.dtype is _F64:
        try:
            a, b, c = value.tolist()
            if a - a + b - b + c - c == 0.0:  # NaN/inf give NaN; a (3, k) array raises TypeError
                return value
        except (TypeError, ValueError):
            pass
    return _vector(name, value, 3)


def _parse_extension(text: str) -> tuple[dict[str, float], dict[str, CylinderInertia]]:
    """Read armatures and cylinder bodies from the URDF's <wristdyn> block."""
    root = ET.fromstring(text)
    armature: dict[str, float] = {}
    cylinders: dict[str, CylinderInertia] = {}
    ext = root.find("wristdyn")
    if ext is None:
        return armature, cylinders
    for el in ext.findall("armature"):
        armature[str(el.get("joint"))] = float(el.get("value", "0"))
    for el in ext.findall("cylinder"):
        barrel, rod = el.find("barrel"), el.find("rod")
        assert barrel is not None and rod is not None  # guaranteed by the checker
        name = str(el.get("name"))
        cylinders[name] = CylinderInertia(
            name=name,
            base_pivot=str(el.get("base_pivot")),
            rod_pivot=str(el.get("rod_pivot")),
            barrel_mass=float(barrel.get("mass", "nan")),
            barrel_com=float(barrel.get("com", "nan")),
            barrel_inertia=float(barrel.get("inertia", "nan")),
            barrel_axial_inertia=float(barrel.get("axial_inertia", "0")),
            rod_mass=float(rod.get("mass", "nan")),
            rod_com=float(rod.get("com", "nan")),
            rod_inertia=float(rod.get("inertia", "nan")),
            rod_axial_inertia=float(rod.get("axial_inertia", "0")),
            barrel_radius=float(el.get("barrel_radius", "nan")),
            rod_radius=float(el.get("rod_radius", "nan")),
        )
    return armature, cylinders


class Wrist:
    """A 3-DOF hydraulic wrist: Pinocchio model plus the paper's geometry.

    Build one with :func:`load`. All positions are in Σ0 (the URDF root), all
    angles in radians.

    Attributes:
        model: The Pinocchio model (nq = 4: α, β, cos γ, sin γ; nv = 3).
        data: Pinocchio data used by every call (not thread-safe: one Wrist per thread).
        urdf_path: The URDF the model came from (None if built in memory).
        geometry: The paper's symbols, measured on the model's pivot frames.
        linkage: The pitch and swing cylinder linkages (``linkage.pitch``, ``linkage.swing``).
        cylinders: Own bodies of the pitch and swing cylinders, if the URDF gives them.
        joint_damping: Viscous joint damping per joint [N.m.s/rad].
        strict_limits: If True, every call refuses angles outside the joint limits.
        warnings: Checker warnings for the URDF (suspicious but accepted values).
        design: The :class:`~wristdyn.WristDesign` the wrist was built from
            (``load(design=...)`` or the default wrist), None for a user URDF.
        payload_origin: ``(wrist, mass [kg])`` for a copy made by ``wrist.with_payload(mass)``
            (a point mass), else None: the payload as data, so a run of the copy is the run of
            ``wrist`` with that payload exactly.
    """

    def __init__(
        self,
        model: pin.Model,
        *,
        urdf_path: Path | None = None,
        cylinders: dict[str, CylinderInertia] | None = None,
        joint_damping: float | ArrayLike = 0.0,
        strict_limits: bool = False,
        warnings: Sequence[Finding] = (),
        design: WristDesign | None = None,
    ) -> None:
        """Wrap a Pinocchio model of a wrist (no URDF check: see :func:`load`).

        Args:
            model: Pinocchio model with joints ``pitch``, ``swing``, ``roll`` and the
                pivot and tool frames.
            urdf_path: Where the model came from, for reference.
            cylinders: Own bodies of the cylinders (for the linkage dynamics).
            joint_damping: Viscous damping per joint [N.m.s/rad] (scalar or (3,)).
            strict_limits: Refuse angles outside the joint limits in every call.
            warnings: Checker warnings to keep with the wrist.
            design: The design the URDF was generated from (None for a user URDF).
        """
        self.model = model
        self.design = design
        self.data = model.createData()
        self.urdf_path = urdf_path
        self.geometry: WristGeometry = geometry_from_model(model)
        self.linkage = Linkages.from_geometry(self.geometry)
        self._stroke_max = (self.linkage.pitch.stroke_max, self.linkage.swing.stroke_max)
        self.cylinders = dict(cylinders or {})
        self._cylinder_bodies: CylinderBodiesModel | None = (
            CylinderBodiesModel(model, self.linkage, self.cylinders)
            if all(n in self.cylinders for n in ("pitch", "swing"))
            else None
        )
        damping = real_array("joint_damping", joint_damping, "a number or three numbers [N.m.s/rad]")
        if damping.shape not in {(), (3,)}:
            raise InputShapeError("joint_damping", damping.shape, "() or (3,)")
        damping = np.broadcast_to(damping, (3,)).copy()
        if not np.all(np.isfinite(damping)) or np.any(damping < 0.0):
            raise ParameterError("joint_damping", damping.tolist(), "finite and >= 0 [N.m.s/rad]")
        self.joint_damping = damping
        self._damped = bool(np.any(damping > 0.0))
        self.strict_limits = boolean("strict_limits", strict_limits)
        self.warnings = tuple(warnings)
        self.payload_origin: tuple[Wrist, float] | None = None  # (wrist, point mass [kg]) of with_payload's copies
        self.tool_frame_id = model.getFrameId("tool")
        self._frame_ids = {f.name: i for i, f in enumerate(model.frames)}
        self.lower_limits = np.array([self.geometry.alpha_min, self.geometry.beta_min, -math.inf])
        """Lower joint limits [rad] (roll is unbounded)."""
        self.upper_limits = np.array([self.geometry.alpha_max, self.geometry.beta_max, math.inf])
        """Upper joint limits [rad] (roll is unbounded)."""
        self._massless: CylinderBodiesModel | None = None
        self._q = pin.neutral(model)
        self._q_view: Any = memoryview(self._q)  # element writes through a memoryview cost ~40 ns, numpy's ~80 ns
        self._limit_box = (
            self.geometry.alpha_min - _LIMIT_SLACK,
            self.geometry.alpha_max + _LIMIT_SLACK,
            self.geometry.beta_min - _LIMIT_SLACK,
            self.geometry.beta_max + _LIMIT_SLACK,
        )

    # --- configuration ---------------------------------------------------------
    @property
    def joint_names(self) -> tuple[str, str, str]:
        """Joint names, proximal to distal."""
        return JOINT_NAMES

    @property
    def gravity_vector(self) -> np.ndarray:
        """Gravity acceleration in Σ0 [m/s^2]."""
        return np.array(self.model.gravity.linear)

    def check_configuration(self, q: ArrayLike, *, strict: bool | None = None, name: str = "q") -> np.ndarray:
        """Validate joint angles.

        Args:
            q: Joint angles (α, β, γ) [rad].
            strict: Refuse angles outside the joint limits (default: the wrist's
                ``strict_limits``).
            name: The argument's name in error messages (e.g. ``"q0"``); a limit error
                names the axis, ``"alpha"`` or ``"beta"`` (prefixed by the name if it is
                not ``"q"``).

        Returns:
            q as a float array of shape (3,).

        Raises:
            ArgumentTypeError: If q is not real numbers (None, a string, ...).
            InputShapeError: If q is not of shape (3,).
            NonFiniteError: If q contains NaN or inf.
            JointLimitError: If strict and α or β is outside its limits.
        """
        arr = _vector(name, q, 3)
        if self.strict_limits if strict is None else boolean("strict", strict):
            for i, (axis, unit) in enumerate((("alpha", "rad"), ("beta", "rad"))):
                if not self.lower_limits[i] - _LIMIT_SLACK <= arr[i] <= self.upper_limits[i] + _LIMIT_SLACK:
                    raise JointLimitError(
                        axis if name == "q" else f"{name} {axis}",
                        float(arr[i]),
                        float(self.lower_limits[i]),
                        float(self.upper_limits[i]),
                        unit,
                    )
        return arr

    def pinocchio_configuration(self, q: ArrayLike) -> np.ndarray:
        """Pinocchio configuration (α, β, cos γ, sin γ) of joint angles q [rad]."""
        arr = self.check_configuration(q)
        return np.array([arr[0], arr[1], math.cos(arr[2]), math.sin(arr[2])])

    def joint_angles(self, q_pinocchio: ArrayLike) -> np.ndarray:
        """Joint angles (α, β, γ) [rad] of a Pinocchio configuration (nq = 4)."""
        arr = _vector("q_pinocchio", q_pinocchio, 4)
        return np.array([arr[0], arr[1], math.atan2(arr[3], arr[2])])

    def _config(self, q: ArrayLike) -> np.ndarray:
        """Validated Pinocchio configuration of q, in a buffer reused between calls (the hot path).

        A finite float64 (3,) array within the limits takes ~0.5 us; anything else goes
        through :meth:`check_configuration`, which raises the precise error.
        """
        accepted = False
        if q.__class__ is _NDARRAY and q.dtype is _F64:
            try:
                alpha, beta, gamma = q.tolist()
                accepted = alpha - alpha + beta - beta + gamma - gamma == 0.0
            except (TypeError, ValueError):
                pass
            if accepted and self.strict_limits:
                lo_a, hi_a, lo_b, hi_b = self._limit_box
                accepted = lo_a <= alpha <= hi_a and lo_b <= beta <= hi_b
        if not accepted:
            alpha, beta, gamma = self.check_configuration(q).tolist()
        view = self._q_view
        view[0] = alpha
        view[1] = beta
        view[2] = math.cos(gamma)
        view[3] = math.sin(gamma)
        return self._q

    # --- kinematics ------------------------------------------------------------
    def frame_id(self, name: str) -> int:
        """Index of a frame by name.

        Raises:
            UnknownNameError: If the model has no such frame (a KeyError; the message lists them).
            ArgumentTypeError: If name is not a string.
        """
        fid = self._frame_ids.get(name) if isinstance(name, str) else None
        if fid is None:
            if not isinstance(name, str):
                raise ArgumentTypeError("name", name, "a frame name (str)")
            raise UnknownNameError("name", name, f"frames: {', '.join(sorted(self._frame_ids))}")
        return fid

    def base_T_frame(self, name: str, q: ArrayLike) -> np.ndarray:
        """Homogeneous transform of a frame in Σ0 (4, 4) [m]."""
        fid = self.frame_id(name)
        pin.forwardKinematics(self.model, self.data, self._config(q))
        return pin.updateFramePlacement(self.model, self.data, fid).homogeneous

    def frame_position(self, name: str, q: ArrayLike) -> np.ndarray:
        """Position of a frame's origin in Σ0 (3,) [m].

        Args:
            name: Frame name, e.g. ``"O3"`` or ``"tool"``.
            q: Joint angles (α, β, γ) [rad].
        """
        fid = self.frame_id(name)
        pin.forwardKinematics(self.model, self.data, self._config(q))
        return pin.updateFramePlacement(self.model, self.data, fid).translation.copy()

    def tool_position(self, q: ArrayLike) -> np.ndarray:
        """Tool point P in Σ0 (3,) [m] (eq. 2 for this model's l0).

        Args:
            q: Joint angles (α, β, γ) [rad].
        """
        pin.forwardKinematics(self.model, self.data, self._config(q))
        return pin.updateFramePlacement(self.model, self.data, self.tool_frame_id).translation.copy()

    def base_T_tool(self, q: ArrayLike) -> np.ndarray:
        """Homogeneous transform of the tool frame in Σ0 (4, 4) [m]."""
        return self.base_T_frame("tool", q)

    def tool_jacobian(self, q: ArrayLike) -> np.ndarray:
        """Jacobian of the tool frame at P, axes of Σ0 (6, 3).

        Rows 0–2 map q̇ [rad/s] to P's linear velocity [m/s]; rows 3–5 to the tool's
        angular velocity [rad/s].

        Args:
            q: Joint angles (α, β, γ) [rad].
        """
        return pin.computeFrameJacobian(
            self.model, self.data, self._config(q), self.tool_frame_id, _LOCAL_WORLD_ALIGNED
        )

    # --- dynamics --------------------------------------------------------------
    def mass_matrix(self, q: ArrayLike) -> np.ndarray:
        """Joint-space inertia matrix M(q) (3, 3) [kg.m^2], armature included.

        Args:
            q: Joint angles (α, β, γ) [rad].
        """
        # The binding fills the lower triangle and returns a fresh array (tested).
        return pin.crba(self.model, self.data, self._config(q))

    def coriolis_matrix(self, q: ArrayLike, qd: ArrayLike) -> np.ndarray:
        """Coriolis/centrifugal matrix C(q, q̇) (3, 3) [N.m.s/rad], with Ṁ − 2C skew.

        Args:
            q: Joint angles [rad].
            qd: Joint rates [rad/s].
        """
        v = _vector3("qd", qd)
        return pin.computeCoriolisMatrix(self.model, self.data, self._config(q), v)

    def gravity(self, q: ArrayLike) -> np.ndarray:
        """Generalized gravity G(q) (3,) [N.m]: the torque that holds the wrist still.

        Args:
            q: Joint angles [rad].
        """
        return pin.computeGeneralizedGravity(self.model, self.data, self._config(q))

    def external_torque(self, q: ArrayLike, f_tool: ArrayLike | None) -> np.ndarray:
        """Joint torques Jᵀ·F of a load at the tool point (3,) [N.m].

        Args:
            q: Joint angles [rad].
            f_tool: Force (3,) [N] or wrench (6,) = [force [N], moment about P
                [N.m]] in Σ0 axes, acting on the wrist; None for no load.
        """
        if f_tool is None:
            return np.zeros(3)
        f = real_array("f_tool", f_tool, "a (3,) force [N] or (6,) wrench [N, N.m]")
        if f.shape not in {(3,), (6,)}:
            raise InputShapeError("f_tool", f.shape, "(3,) force or (6,) wrench")
        if not np.all(np.isfinite(f)):
            raise NonFiniteError("f_tool", f)
        jac = self.tool_jacobian(q)
        return jac[:3].T @ f if f.shape == (3,) else jac.T @ f

    def inverse_dynamics(
        self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, f_tool: ArrayLike | None = None
    ) -> np.ndarray:
        """Joint torques τ that produce q̈ (eq. 19 solved for τ) (3,) [N.m].

        τ = M·q̈ + C·q̇ + G + τ_c − Jᵀ·F_tool.

        Args:
            q: Joint angles [rad].
            qd: Joint rates [rad/s].
            qdd: Joint accelerations [rad/s^2].
            f_tool: Load at P acting on the wrist (see :meth:`external_torque`).
        """
        v = _vector3("qd", qd)
        a = _vector3("qdd", qdd)
        tau = pin.rnea(self.model, self.data, self._config(q), v, a)
        if self._damped:
            tau += self.joint_damping * v
        if f_tool is not None:
            tau -= self.external_torque(q, f_tool)
        return tau

    def forward_dynamics(
        self, q: ArrayLike, qd: ArrayLike, tau: ArrayLike, f_tool: ArrayLike | None = None
    ) -> np.ndarray:
        """Joint accelerations q̈ under torques τ (eq. 19 solved for q̈) (3,) [rad/s^2].

        Args:
            q: Joint angles [rad].
            qd: Joint rates [rad/s].
            tau: Joint torques [N.m].
            f_tool: Load at P acting on the wrist (see :meth:`external_torque`).
        """
        v = _vector3("qd", qd)
        t = _vector3("tau", tau)
        if self._damped:
            t = t - self.joint_damping * v
        if f_tool is not None:
            t = t + self.external_torque(q, f_tool)
        return pin.aba(self.model, self.data, self._config(q), v, t)

    def kinetic_energy(self, q: ArrayLike, qd: ArrayLike) -> float:
        """Kinetic energy ½·q̇ᵀ·M·q̇ [J], armature included."""
        v = _vector("qd", qd, 3)
        return 0.5 * float(v @ self.mass_matrix(q) @ v)

    def potential_energy(self, q: ArrayLike) -> float:
        """Gravitational potential energy [J] (zero at Σ0's origin)."""
        return float(pin.computePotentialEnergy(self.model, self.data, self._config(q)))

    # --- actuator space s = (x1, x2, θm) ----------------------------------------
    def check_actuator(self, s: ArrayLike, *, clip: bool = False) -> np.ndarray:
        """Validate actuator coordinates (x1 [m], x2 [m], θm [rad]).

        Args:
            s: Actuator coordinates.
            clip: Clip the strokes into their ranges instead of raising.

        Returns:
            s as a float array (3,), strokes clipped if asked.

        Raises:
            InputShapeError, NonFiniteError: On a wrong shape or NaN/inf.
            StrokeRangeError: If a stroke is outside [0, S] and clip is False.
        """
        x1, x2, theta = _vector("s", s, 3).tolist()
        return np.array(
            [self.linkage.pitch._scalar_stroke(x1, clip), self.linkage.swing._scalar_stroke(x2, clip), theta]
        )

    def _checked_strokes(self, s: ArrayLike) -> np.ndarray:
        """Fast validation of actuator coordinates (shape, finite, strokes in range) for the hot paths."""
        arr = _vector("s", s, 3)
        x1, x2, _ = arr.tolist()
        s1, s2 = self._stroke_max
        if not (-1e-12 <= x1 <= s1 + 1e-12 and -1e-12 <= x2 <= s2 + 1e-12):
            return self.check_actuator(arr)  # raises with the full message (or clips round-off)
        return arr

    def actuator_from_joint(self, q: ArrayLike, *, clip: bool = False) -> np.ndarray:
        """Actuator coordinates s = (x1, x2, θm) of joint angles q; θm = γ (CV joint).

        Args:
            q: Joint angles (α, β, γ) [rad], α and β within the joint limits.
            clip: Clip α and β into their limits instead of raising.

        Returns:
            s: (x1 [m], x2 [m], θm [rad]).
        """
        arr = _vector("q", q, 3)
        return np.array(
            [
                self.linkage.pitch.stroke(float(arr[0]), clip=clip),
                self.linkage.swing.stroke(float(arr[1]), clip=clip),
                arr[2],
            ]
        )

    def joint_from_actuator(self, s: ArrayLike, *, clip: bool = False) -> np.ndarray:
        """Joint angles q = (α, β, γ) [rad] of actuator coordinates s (eqs. 3, 4 with E4).

        Args:
            s: (x1 [m], x2 [m], θm [rad]), strokes within [0, S].
            clip: Clip the strokes instead of raising.
        """
        x1, x2, theta = self.check_actuator(s, clip=clip).tolist()
        return np.array([self.linkage.pitch.unchecked(x1)[0], self.linkage.swing.unchecked(x2)[0], theta])

    def actuator_ratio(self, s: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Diagonals of D = dq/ds and of dD/ds at s.

        Args:
            s: Actuator coordinates (x1 [m], x2 [m], θm [rad]).

        Returns:
            (D (3,) = (D1 [rad/m], D2 [rad/m], 1), dD/ds (3,) [rad/m^2]).
        """
        x1, x2, _ = self._checked_strokes(s).tolist()
        _, d1, dd1, *_ = self.linkage.pitch.unchecked(x1)
        _, d2, dd2, *_ = self.linkage.swing.unchecked(x2)
        return np.array([d1, d2, 1.0]), np.array([dd1, dd2, 0.0])

    def joint_velocity_from_actuator(self, s: ArrayLike, sd: ArrayLike) -> np.ndarray:
        """q̇ = D·ṡ [rad/s].

        Args:
            s: Actuator coordinates [m, m, rad].
            sd: Actuator rates (ẋ1 [m/s], ẋ2 [m/s], θ̇m [rad/s]).
        """
        d, _ = self.actuator_ratio(s)
        return d * _vector("sd", sd, 3)

    def actuator_velocity_from_joint(self, q: ArrayLike, qd: ArrayLike) -> np.ndarray:
        """ṡ = D⁻¹·q̇ [m/s, m/s, rad/s].

        Args:
            q: Joint angles [rad] within the limits.
            qd: Joint rates [rad/s].
        """
        d, _ = self.actuator_ratio(self.actuator_from_joint(q))
        return _vector("qd", qd, 3) / d

    def joint_acceleration_from_actuator(self, s: ArrayLike, sd: ArrayLike, sdd: ArrayLike) -> np.ndarray:
        """q̈ = D·s̈ + Ḋ·ṡ [rad/s^2], with Ḋ = dD/ds·ṡ.

        Args:
            s: Actuator coordinates [m, m, rad].
            sd: Actuator rates [m/s, m/s, rad/s].
            sdd: Actuator accelerations [m/s^2, m/s^2, rad/s^2].
        """
        d, dd = self.actuator_ratio(s)
        v = _vector("sd", sd, 3)
        return d * _vector("sdd", sdd, 3) + dd * v * v

    def actuator_acceleration_from_joint(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> np.ndarray:
        """s̈ = D⁻¹·(q̈ − Ḋ·ṡ) [m/s^2, m/s^2, rad/s^2].

        Args:
            q: Joint angles [rad] within the limits.
            qd: Joint rates [rad/s].
            qdd: Joint accelerations [rad/s^2].
        """
        s = self.actuator_from_joint(q)
        d, dd = self.actuator_ratio(s)
        sd = _vector("qd", qd, 3) / d
        return (_vector("qdd", qdd, 3) - dd * sd * sd) / d

    def stroke_jacobian(self, x: ArrayLike) -> np.ndarray:
        """Eq. (8) with E7: P's linear velocity per unit rod speed (3, 2) [m/m].

        Args:
            x: Strokes (x1, x2) [m] within their ranges.
        """
        arr = _vector("x", x, 2)
        return self.linkage.stroke_jacobian(arr, self.geometry.l0)

    def actuator_dynamics(
        self, s: ArrayLike, sd: ArrayLike, cylinder_inertia: bool = True
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Equations of motion in actuator space: M_s·s̈ + C_s·ṡ + G_s = F.

        F = Dᵀ·τ are the rod forces [N] and the motor torque [N.m] (virtual work:
        Fᵀ·ṡ = τᵀ·q̇). Joint damping, if any, adds Dᵀ·B·D·ṡ (see
        :meth:`actuator_forces`).

        Args:
            s: Actuator coordinates (x1 [m], x2 [m], θm [rad]).
            sd: Actuator rates (ẋ1 [m/s], ẋ2 [m/s], θ̇m [rad/s]).
            cylinder_inertia: Include the barrels' and rods' own inertia and weight
                (the closed chain, exactly); False gives exactly the URDF tree's
                terms M_s = Dᵀ·M·D, C_s = Dᵀ·(M·Ḋ + C·D), G_s = Dᵀ·G.

        Returns:
            (M_s (3, 3), C_s (3, 3), G_s (3,)).

        Raises:
            ModelError: If cylinder_inertia is asked for and the URDF has no
                cylinder bodies.
        """
        arr = self._checked_strokes(s)
        v = _vector("sd", sd, 3)
        if cylinder_inertia.__class__ is not bool:
            cylinder_inertia = boolean("cylinder_inertia", cylinder_inertia)
        if cylinder_inertia:
            if self._cylinder_bodies is None:
                raise ModelError("cylinder_inertia", True, "False: this URDF has no <wristdyn><cylinder> data")
            return self._cylinder_bodies.fast_dynamics(arr, v)
        return self._tree_projection().fast_dynamics(arr, v)

    def _tree_projection(self) -> CylinderBodiesModel:
        """The URDF tree in actuator space: the augmented tree with massless cylinder bodies.

        With zero-inertia barrels and rods, Sᵀ·M_y·S = Dᵀ·M·D, Sᵀ·(M_y·Ṡ + C_y·S) =
        Dᵀ·(M·Ḋ + C·D) and Sᵀ·G_y = Dᵀ·G, so the generated kernel serves both paths
        (``test_linkage`` checks all three against the direct projection).
        """
        if self._massless is None:
            bodies = {
                name: CylinderInertia(name, base, rod, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
                for name, (base, rod) in CYLINDER_PIVOTS.items()
            }
            self._massless = CylinderBodiesModel(self.model, self.linkage, bodies)
        return self._massless

    def actuator_forces(
        self,
        s: ArrayLike,
        sd: ArrayLike,
        sdd: ArrayLike,
        f_tool: ArrayLike | None = None,
        cylinder_inertia: bool = True,
    ) -> np.ndarray:
        """Rod forces [N] and motor torque [N.m] that produce s̈.

        F = M_s·s̈ + C_s·ṡ + G_s + Dᵀ·B·D·ṡ − Dᵀ·Jᵀ·F_tool.

        Args:
            s: Actuator coordinates [m, m, rad].
            sd: Actuator rates [m/s, m/s, rad/s].
            sdd: Actuator accelerations [m/s^2, m/s^2, rad/s^2].
            f_tool: Load at P acting on the wrist (see :meth:`external_torque`).
            cylinder_inertia: Include the cylinders' own bodies.
        """
        m_s, c_s, g_s = self.actuator_dynamics(s, sd, cylinder_inertia)
        v = _vector("sd", sd, 3)
        d, _ = self.actuator_ratio(s)
        f = m_s @ _vector("sdd", sdd, 3) + c_s @ v + g_s + d * self.joint_damping * d * v
        if f_tool is not None:
            f -= d * self.external_torque(self.joint_from_actuator(s), f_tool)
        return f

    def actuator_acceleration(
        self,
        s: ArrayLike,
        sd: ArrayLike,
        forces: ArrayLike,
        f_tool: ArrayLike | None = None,
        cylinder_inertia: bool = True,
    ) -> np.ndarray:
        """s̈ under rod forces [N] and motor torque [N.m] (inverse of :meth:`actuator_forces`).

        Args:
            s: Actuator coordinates [m, m, rad].
            sd: Actuator rates [m/s, m/s, rad/s].
            forces: (F1 [N], F2 [N], τm [N.m]).
            f_tool: Load at P acting on the wrist.
            cylinder_inertia: Include the cylinders' own bodies.
        """
        m_s, c_s, g_s = self.actuator_dynamics(s, sd, cylinder_inertia)
        v = _vector("sd", sd, 3)
        d, _ = self.actuator_ratio(s)
        rhs = _vector("forces", forces, 3) - c_s @ v - g_s - d * self.joint_damping * d * v
        if f_tool is not None:
            rhs += d * self.external_torque(self.joint_from_actuator(s), f_tool)
        return np.linalg.solve(m_s, rhs)

    def with_payload(
        self, mass: float, inertia: ArrayLike | None = None, *, center_of_mass: ArrayLike | None = None
    ) -> Wrist:
        """A copy of the wrist carrying a payload at the tool point P.

        Args:
            mass: Payload mass [kg], >= 0 (0 returns an unchanged copy).
            inertia: Payload inertia about its centre of mass (P unless ``center_of_mass``),
                tool axes (3, 3) [kg.m^2]; default a point mass.
            center_of_mass: The payload's centre of mass from P in the tool axes (3,) [m];
                default P.

        Returns:
            A new Wrist whose roll link carries the payload.

        Raises:
            ArgumentTypeError: If mass is not a real number or inertia not real numbers.
            ParameterError: If mass is negative or not finite, or inertia is not a
                finite, symmetric, positive semi-definite (3, 3) matrix.
            InputShapeError: If center_of_mass is not a (3,) vector.
            NonFiniteError: If center_of_mass is not finite.
        """
        mass = real_number("payload", mass, "finite and >= 0 [kg]", lower=0.0)
        com = np.zeros(3) if center_of_mass is None else _vector3("center_of_mass", center_of_mass)
        rot = np.zeros((3, 3)) if inertia is None else real_array("inertia", inertia, "a (3, 3) matrix [kg.m^2]")
        if rot.shape != (3, 3) or not np.all(np.isfinite(rot)):
            raise ParameterError("inertia", rot.tolist(), "a finite (3, 3) matrix [kg.m^2]")
        if not np.allclose(rot, rot.T, rtol=1e-9, atol=1e-12 * max(1.0, float(np.abs(rot).max()))):
            raise ParameterError("inertia", rot.tolist(), "a symmetric (3, 3) matrix [kg.m^2]")
        eig_min = float(np.linalg.eigvalsh(rot).min())
        if eig_min < -1e-12 * max(1.0, float(np.abs(rot).max())):
            raise ParameterError("inertia", rot.tolist(), f"positive semi-definite [kg.m^2] (eigenvalue {eig_min:.3g})")
        model = pin.Model(self.model)
        tool = model.frames[self.tool_frame_id]
        if mass > 0.0:
            body = pin.Inertia(mass, com, rot)
            model.appendBodyToJoint(tool.parentJoint, body, tool.placement)
        loaded = Wrist(
            model,
            urdf_path=self.urdf_path,
            cylinders=self.cylinders,
            joint_damping=self.joint_damping,
            strict_limits=self.strict_limits,
            warnings=self.warnings,
            design=self.design,
        )
        # The payload as data (DESIGN.md): the copy knows which wrist and which point mass it was made from,
        # so the compiled engine runs it as that wrist with that payload exactly, not with a mass recovered by
        # subtracting the two models' body masses (which rounds: (m_tool + m) - m_tool != m in general).
        if inertia is None and not np.any(com):
            loaded.payload_origin = (self, mass)
        return loaded

    def without_cylinder_bodies(self) -> Wrist:
        """A copy of the wrist whose cylinders are massless links (their barrels' and rods' bodies left out).

        The same tree, linkages, damping and limits; ``cylinder_bodies`` is None, so the
        dynamics are ``actuator_dynamics(..., cylinder_inertia=False)``'s.
        """
        return Wrist(
            self.model,
            urdf_path=self.urdf_path,
            cylinders=None,
            joint_damping=self.joint_damping,
            strict_limits=self.strict_limits,
            warnings=self.warnings,
            design=self.design,
        )

    @property
    def cylinder_bodies(self) -> CylinderBodiesModel | None:
        """The augmented tree with the cylinders' own bodies (None if the URDF has none)."""
        return self._cylinder_bodies

    @property
    def total_mass(self) -> float:
        """Mass of all moving links [kg] (the base is fixed and excluded)."""
        return float(sum(self.model.inertias[i].mass for i in range(1, self.model.njoints)))

    def __repr__(self) -> str:
        g = self.geometry
        return (
            f"Wrist(urdf={self.urdf_path}, moving mass={self.total_mass:.3f} kg, l0={g.l0} m, "
            f"alpha=[{math.degrees(g.alpha_min):.1f}, {math.degrees(g.alpha_max):.1f}] deg, "
            f"beta=[{math.degrees(g.beta_min):.1f}, {math.degrees(g.beta_max):.1f}] deg)"
        )


def load(
    urdf_path: str | Path | None = None,
    *,
    design: WristDesign | None = None,
    gravity: ArrayLike = (0.0, 0.0, STANDARD_GRAVITY),
    joint_damping: float | ArrayLike = 0.0,
    armature: ArrayLike | None = None,
    strict_limits: bool = False,
) -> Wrist:
    """Load a wrist from its URDF or its design (default: the shipped wrist).

    With ``design``, the design is checked (:func:`wristdyn.design.checks.check_design`:
    linkage triangles, dead points, transmission angles, strokes, collisions) and its
    URDF written once into the wristdyn cache, keyed by content
    (:func:`wristdyn.design.checks.design_urdf_path`); ``wrist.design`` gives it back
    (``wrist.urdf_path`` is the cached file, to export it see
    :meth:`WristDesign.write_urdf`). The URDF is checked first
    (:func:`wristdyn.design.urdf_check.check_urdf`); any error raises
    :class:`~wristdyn.errors.URDFError` naming the element and the value.

    Args:
        urdf_path: URDF file; None for ``urdf/hydraulic_wrist.urdf`` (or ``design``'s).
        design: A :class:`~wristdyn.WristDesign` to build the wrist from; not
            together with ``urdf_path``.
        gravity: Gravity acceleration in Σ0 [m/s^2]; the default follows the paper
            (ERRATA E10: along +z0, the wrist hanging down). Rotate it to mount the
            wrist differently.
        joint_damping: Viscous joint damping [N.m.s/rad], scalar or per joint
            (default 0: friction belongs to the actuators).
        armature: Rotor inertia per joint (3,) [kg.m^2]; None takes the URDF's
            ``<wristdyn><armature>`` entries (the roll motor rotor and CV shaft).
        strict_limits: Refuse joint angles outside the limits in every call.

    Returns:
        The wrist.

    Raises:
        URDFError: If the URDF is missing, unreadable, malformed or non-physical.
        GeometryError: If the kinematic structure is not the paper's.
        ArgumentTypeError: If an argument has the wrong type (e.g. a string gravity).
        InputShapeError: If gravity, armature or joint_damping have the wrong shape.
        ParameterError: If gravity, damping or armature are not physical, or the
            design cannot work (naming the design parameter and its valid range).
        UsageError: If both ``urdf_path`` and ``design`` are given.
    """
    # The arguments first: a bad one fails before the URDF is read.
    g = real_array("gravity", gravity, "shape (3,) [m/s^2]")
    if g.shape != (3,):
        raise InputShapeError("gravity", g.shape, "(3,)")
    if not np.all(np.isfinite(g)):
        raise ParameterError("gravity", g.tolist(), "three finite numbers [m/s^2]")
    arm_given = None
    if armature is not None:
        arm_given = real_array("armature", armature, "shape (3,) [kg.m^2]")
        if arm_given.shape != (3,):
            raise InputShapeError("armature", arm_given.shape, "(3,)")
        if not np.all(np.isfinite(arm_given)) or np.any(arm_given < 0.0):
            raise ParameterError("armature", arm_given.tolist(), "finite and >= 0 [kg.m^2]")
    strict_limits = boolean("strict_limits", strict_limits)
    if urdf_path is not None and not isinstance(urdf_path, str | os.PathLike):
        raise ArgumentTypeError("urdf_path", urdf_path, "a path (str or os.PathLike) or None")
    if design is not None:
        if urdf_path is not None:
            raise UsageError("urdf_path", urdf_path, "None when design is given (one source for the wrist, not both)")
        if not isinstance(design, WristDesign):
            raise ArgumentTypeError("design", design, "a wristdyn.WristDesign or None")
        from ..design.checks import design_urdf_path

        path = design_urdf_path(design)
    elif urdf_path is None:
        path, design = default_urdf_path(), default_design()
    else:
        path = Path(urdf_path)
    if path.is_dir():
        raise URDFError(str(path), ["urdf_path is a directory, not a URDF file"])
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise URDFError(str(path), [f"urdf_path: cannot read the file: {exc}"]) from exc
    warnings = validate_urdf_text(text, wrist=True, source=str(path))
    try:
        model = pin.buildModelFromXML(text)
    except (RuntimeError, ValueError) as exc:  # pragma: no cover - checker catches what we know
        raise URDFError(str(path), [f"Pinocchio refused it: {exc}"]) from exc
    arm_by_joint, cylinders = _parse_extension(text)
    model.gravity = pin.Motion(g, np.zeros(3))
    arm = np.array([arm_by_joint.get(n, 0.0) for n in JOINT_NAMES]) if arm_given is None else arm_given
    if not np.all(np.isfinite(arm)) or np.any(arm < 0.0):
        raise ParameterError("armature", arm.tolist(), "finite and >= 0 [kg.m^2]")
    model.armature = arm
    return Wrist(
        model,
        urdf_path=path,
        cylinders=cylinders,
        joint_damping=joint_damping,
        strict_limits=strict_limits,
        warnings=warnings,
        design=design,
    )

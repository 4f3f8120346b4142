"""The wrist as a true closed chain: Pinocchio loop constraints at the rod pivots.

:mod:`wristdyn.linkage.cylinder_bodies` reduces the augmented tree (wrist + barrels + rods)
to actuator space with the closed-form map y(s). This module checks that map
independently: it takes the same tree, cuts nothing, and closes each loop with a
Pinocchio :class:`pinocchio.RigidConstraintModel` of type ``CONTACT_3D`` between
the rod end (the rod joint's origin) and the wrist's pivot frame (O3 on the pitch
link, O6 on the swing link). Pinocchio's ``constraintDynamics`` then gives the
constrained accelerations and the loop forces with no use of the linkage formulas.

Redundancy: a 3-D point constraint has three rows but each linkage is planar. The
rod end and the pivot both move in the linkage plane (the barrel turns about the
plane's normal, the crank about the driven joint's axis, which is that normal), so
the row of the constraint Jacobian along the normal is identically zero and the
KKT matrix ``[[M, Jᵀ], [J, 0]]`` is singular. Pinocchio's proximal solver handles
it: it regularises ``J·M⁻¹·Jᵀ`` with ``μ·I`` and iterates the proximal-point update
``(J·M⁻¹·Jᵀ + μ·I)·λ_{k+1} = μ·λ_k − rhs`` (schematically). On the in-plane rows it converges
geometrically (rate μ / (σ_min + μ)) to the exact solution; the accelerations are
unique and exact. On the normal row, λ starts at 0 and only picks up round-off
(the right-hand side there is ~1e-15 m/s^2, so it grows by rhs/μ per iteration:
at most ~1e-6 N here). The normal force is indeterminate (any value does no work)
and is reported as solved, i.e. ≈ 0. Because of that round-off the solver's own
stopping test on the change of λ may not fire for a tiny tolerance, so the defaults
are a force accuracy of 1e-8 N, μ = 1e-6 and at most 20 iterations: the in-plane
forces (~1e3 N) are converged to machine precision after 3 iterations, and the
accelerations agree with the reduced model to ~1e-13 (relative).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from ..errors import InputShapeError, ModelError, NonFiniteError, ParameterError
from ..linkage.cylinder_bodies import CylinderBodiesModel
from .wrist import Wrist

ArrayLike = Sequence[float] | np.ndarray

ForceLaw = Callable[[float, np.ndarray, np.ndarray], ArrayLike]
"""forces(t [s], s, ṡ) -> (F1 [N], F2 [N], τm [N.m])."""

DEFAULT_ACCURACY = 1e-8
"""Proximal solver's force accuracy [N]."""

DEFAULT_MU = 1e-6
"""Proximal regularisation μ [1/kg], small against the eigenvalues of J·M⁻¹·Jᵀ."""

DEFAULT_MAX_ITER = 20
"""Proximal solver's iteration cap."""


def _vector(name: str, value: ArrayLike, size: int) -> np.ndarray:
    """Validate a vector argument: shape (size,), finite."""
    arr = np.asarray(value, dtype=float)
    if arr.shape != (size,):
        raise InputShapeError(name, arr.shape, f"({size},)")
    if not np.all(np.isfinite(arr)):
        raise NonFiniteError(name, arr)
    return arr


@dataclass(frozen=True)
class ClosedChainTrajectory:
    """A simulated constrained motion of the augmented model.

    Attributes:
        t: Sample times (N,) [s].
        y: Augmented Pinocchio configurations (N, nq) (α, β, cos γ, sin γ, ψ2, x2, ψ1, x1).
        v: Augmented velocities (N, nv) [rad/s, m/s].
        s: Actuator coordinates (N, 3) read from y (x1 [m], x2 [m], θm [rad]).
        sd: Actuator rates (N, 3) read from v [m/s, m/s, rad/s].
        loop_residual: Largest loop-closure distance at each sample (N,) [m].
    """

    t: np.ndarray
    y: np.ndarray
    v: np.ndarray
    s: np.ndarray
    sd: np.ndarray
    loop_residual: np.ndarray


class ClosedChainWrist:
    """The augmented wrist tree closed at both rod pivots by Pinocchio constraints.

    Attributes:
        wrist: The wrist it was built from.
        bodies: The wrist's augmented tree (``wrist.cylinder_bodies``).
        model: The augmented Pinocchio model (nq = 8, nv = 7), shared with ``bodies``.
        data: Data owned by this object (not thread-safe).
        constraint_models: One ``CONTACT_3D`` constraint per cylinder, pitch then swing;
            joint 1 is the rod (contact frame = rod-end frame, x along the cylinder
            axis, z the plane normal), joint 2 the wrist link carrying the pivot.
        constraint_datas: Their data.
        prox_settings: Proximal solver settings; after a solve ``iter`` and
            ``relative_residual`` tell how it went.
        rod_v: Velocity indices of the pitch and swing rod joints (x1, x2).
        roll_v: Velocity index of the roll joint (θm).
        wrist_v: Velocity indices of pitch, swing, roll in the augmented model.
    """

    def __init__(
        self,
        wrist: Wrist,
        *,
        accuracy: float = DEFAULT_ACCURACY,
        mu: float = DEFAULT_MU,
        max_iter: int = DEFAULT_MAX_ITER,
    ) -> None:
        """Close the wrist's augmented tree at its rod pivots.

        Args:
            wrist: A wrist with cylinder bodies (its URDF has ``<wristdyn><cylinder>``).
            accuracy: Proximal solver's force accuracy [N].
            mu: Proximal regularisation μ [1/kg], > 0 (handles the redundant normal rows).
            max_iter: Proximal iteration cap, >= 1.

        Raises:
            ModelError: If the wrist has no cylinder bodies.
            ParameterError: If a setting is invalid.
        """
        bodies = wrist.cylinder_bodies
        if bodies is None:
            raise ModelError("wrist.cylinder_bodies", None, "a URDF with <wristdyn><cylinder> data")
        if not (math.isfinite(accuracy) and accuracy > 0.0):
            raise ParameterError("accuracy", accuracy, "finite and > 0 [N]")
        if not (math.isfinite(mu) and mu > 0.0):
            raise ParameterError("mu", mu, "finite and > 0 (the normal rows are redundant)")
        if max_iter < 1:
            raise ParameterError("max_iter", max_iter, ">= 1")
        self.wrist = wrist
        self.bodies: CylinderBodiesModel = bodies
        self.model: pin.Model = bodies.model
        self.data = self.model.createData()
        model = self.model
        self.constraint_models = pin.StdVec_RigidConstraintModel()
        self.constraint_datas = pin.StdVec_RigidConstraintData()
        for cj in bodies.joints:
            pivot = model.frames[cj.pivot_frame]
            rod_end = model.frames[cj.rod_end_frame]
            cm = pin.RigidConstraintModel(
                pin.ContactType.CONTACT_3D,
                model,
                int(rod_end.parentJoint),
                rod_end.placement,
                int(pivot.parentJoint),
                pivot.placement,
                pin.ReferenceFrame.LOCAL,
            )
            cm.name = f"{cj.name}_loop"
            self.constraint_models.append(cm)
            self.constraint_datas.append(cm.createData())
        pin.initConstraintDynamics(model, self.data, self.constraint_models, self.constraint_datas)
        self.prox_settings = pin.ProximalSettings(accuracy, mu, max_iter)
        self.rod_v = tuple(int(model.joints[cj.rod_joint].idx_v) for cj in bodies.joints)
        self._rod_q = tuple(int(model.joints[cj.rod_joint].idx_q) for cj in bodies.joints)
        wrist_ids = [int(model.getJointId(n)) for n in wrist.joint_names]
        self.wrist_v = tuple(int(model.joints[j].idx_v) for j in wrist_ids)
        self._wrist_q = tuple(int(model.joints[j].idx_q) for j in wrist_ids)
        self.roll_v = self.wrist_v[2]
        self._tool_frame = int(model.getFrameId("tool"))
        self.set_baumgarte(0.0, 0.0)

    # --- configuration helpers ----------------------------------------------------
    def set_baumgarte(self, kp: float, kd: float) -> None:
        """Set the Baumgarte gains of both loops: desired loop acceleration −kp·e − kd·ė.

        Args:
            kp: Position gain [1/s^2], >= 0.
            kd: Velocity gain [1/s], >= 0.

        Raises:
            ParameterError: If a gain is negative or non-finite.
        """
        for name, value in (("kp", kp), ("kd", kd)):
            if not (math.isfinite(value) and value >= 0.0):
                raise ParameterError(name, value, "finite and >= 0")
        for cm in self.constraint_models:
            cm.setBaumgarteCorrectorParameters(pin.BaumgarteCorrectorParameters(float(kp), float(kd)))

    def state_from_actuator(self, s: ArrayLike, sd: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Consistent augmented state (y, v) of actuator coordinates (via the closed-form map).

        Args:
            s: (x1 [m], x2 [m], θm [rad]), strokes within their ranges.
            sd: (ẋ1 [m/s], ẋ2 [m/s], θ̇m [rad/s]).

        Returns:
            (y (nq,), v = S·ṡ (nv,)), fresh arrays.
        """
        arr = self.wrist.check_actuator(s)
        rate = _vector("sd", sd, 3)
        y, big_s, _ = self.bodies.coordinates(arr)
        return y.copy(), big_s @ rate

    def actuator_state(self, y: ArrayLike, v: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Actuator coordinates and rates read off an augmented state.

        Args:
            y: Augmented configuration (nq,).
            v: Augmented velocity (nv,).

        Returns:
            (s = (x1 [m], x2 [m], θm [rad]), ṡ [m/s, m/s, rad/s]).
        """
        q = _vector("y", y, self.model.nq)
        vel = _vector("v", v, self.model.nv)
        iq = self._wrist_q[2]
        s = np.array([q[self._rod_q[0]], q[self._rod_q[1]], math.atan2(q[iq + 1], q[iq])])
        sd = np.array([vel[self.rod_v[0]], vel[self.rod_v[1]], vel[self.roll_v]])
        return s, sd

    def generalized_forces(
        self, y: ArrayLike, v: ArrayLike, forces: ArrayLike, f_tool: ArrayLike | None = None
    ) -> np.ndarray:
        """Augmented generalized forces of actuator forces, joint damping and a tool load.

        Args:
            y: Augmented configuration (nq,).
            v: Augmented velocity (nv,).
            forces: (F1 [N], F2 [N], τm [N.m]) on the pitch rod, swing rod and roll.
            f_tool: Load at the tool point acting on the wrist, force (3,) [N] or
                wrench (6,) in Σ0 axes (as :meth:`Wrist.external_torque`); None for none.

        Returns:
            τ (nv,): rod forces on the prismatic joints, τm on roll, minus the wrist's
            joint damping on pitch/swing/roll (passive otherwise), plus Jᵀ·F_tool.
        """
        f = _vector("forces", forces, 3)
        vel = _vector("v", v, self.model.nv)
        tau = np.zeros(self.model.nv)
        tau[self.rod_v[0]] = f[0]
        tau[self.rod_v[1]] = f[1]
        tau[self.roll_v] = f[2]
        wv = list(self.wrist_v)
        tau[wv] -= self.wrist.joint_damping * vel[wv]
        if f_tool is not None:
            load = np.asarray(f_tool, dtype=float)
            if load.shape not in {(3,), (6,)}:
                raise InputShapeError("f_tool", load.shape, "(3,) force or (6,) wrench")
            if not np.all(np.isfinite(load)):
                raise NonFiniteError("f_tool", load)
            jac = pin.computeFrameJacobian(
                self.model,
                self.data,
                _vector("y", y, self.model.nq),
                self._tool_frame,
                pin.ReferenceFrame.LOCAL_WORLD_ALIGNED,
            )
            tau += jac[:3].T @ load if load.shape == (3,) else jac.T @ load
        return tau

    # --- loop closure -------------------------------------------------------------
    def loop_residual(self, y: ArrayLike) -> np.ndarray:
        """Loop-closure error at an augmented configuration.

        Args:
            y: Augmented Pinocchio configuration (nq,).

        Returns:
            (2, 3): rod-end position minus wrist-pivot position, pitch loop then swing
            loop, in Σ0 axes [m]. Zero on the closed chain.
        """
        q = _vector("y", y, self.model.nq)
        pin.framesForwardKinematics(self.model, self.data, q)
        return np.array(
            [
                self.data.oMf[cj.rod_end_frame].translation - self.data.oMf[cj.pivot_frame].translation
                for cj in self.bodies.joints
            ]
        )

    def constraint_jacobian(self, y: ArrayLike) -> np.ndarray:
        """Stacked loop-constraint Jacobian (6, nv) in the rod-end frames.

        Rows 3k..3k+2 map v to the rod end's velocity relative to the pivot, loop k
        (pitch, swing), in rod-end axes; rows 3k+2 (plane normal) are zero.

        Args:
            y: Augmented configuration (nq,).
        """
        q = _vector("y", y, self.model.nq)
        pin.computeJointJacobians(self.model, self.data, q)
        for cm, cd in zip(self.constraint_models, self.constraint_datas, strict=True):
            cm.calc(self.model, self.data, cd)
        # Not RigidConstraintModel.jacobian(): in pinocchio 4.1 its Python binding
        # returns a reused buffer that keeps the previous constraint's columns.
        return np.array(
            pin.getConstraintsJacobian(self.model, self.data, self.constraint_models, self.constraint_datas)
        )

    # --- dynamics -------------------------------------------------------------------
    def forward_dynamics(self, y: ArrayLike, v: ArrayLike, tau: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Constrained accelerations and loop forces (Pinocchio ``constraintDynamics``).

        Solves M_y·ÿ + b_y = τ + Jᵀ·λ with J·ÿ + J̇·v = −kp·e − kd·ė (Baumgarte gains of
        :meth:`set_baumgarte`, zero by default).

        Args:
            y: Augmented configuration (nq,).
            v: Augmented velocity (nv,) [rad/s, m/s].
            tau: Augmented generalized forces (nv,): rod forces [N] on the prismatic
                joints, motor torque [N.m] on roll, torques [N.m] on the (passive)
                pitch and swing joints, zero on the barrels.

        Returns:
            (ÿ (nv,) [rad/s^2, m/s^2], λ (2, 3) [N]): λ[k] is the force the wrist
            exerts on rod k's end (pitch, swing), in rod-end axes (x along the
            cylinder axis, from barrel pivot to rod pivot; z the plane normal,
            indeterminate and ≈ 0). The wrist receives −λ[k] at O3 / O6.
        """
        q = _vector("y", y, self.model.nq)
        vel = _vector("v", v, self.model.nv)
        t = _vector("tau", tau, self.model.nv)
        a = pin.constraintDynamics(
            self.model, self.data, q, vel, t, self.constraint_models, self.constraint_datas, self.prox_settings
        )
        forces = np.array([np.array(cd.contact_force.linear) for cd in self.constraint_datas])
        return np.array(a), forces

    def actuator_acceleration(
        self, s: ArrayLike, sd: ArrayLike, forces: ArrayLike, f_tool: ArrayLike | None = None
    ) -> np.ndarray:
        """s̈ of the closed chain under actuator forces (cf. :meth:`Wrist.actuator_acceleration`).

        Builds the consistent (y, v) from s, ṡ, applies the forces (and the wrist's
        joint damping, and a tool load if given), solves the constrained dynamics and
        reads s̈ from the rod and roll accelerations.

        Args:
            s: (x1 [m], x2 [m], θm [rad]).
            sd: (ẋ1 [m/s], ẋ2 [m/s], θ̇m [rad/s]).
            forces: (F1 [N], F2 [N], τm [N.m]).
            f_tool: Load at the tool point acting on the wrist (see :meth:`generalized_forces`).

        Returns:
            (ẍ1 [m/s^2], ẍ2 [m/s^2], θ̈m [rad/s^2]).
        """
        y, v = self.state_from_actuator(s, sd)
        ydd, _ = self.forward_dynamics(y, v, self.generalized_forces(y, v, forces, f_tool))
        return np.array([ydd[self.rod_v[0]], ydd[self.rod_v[1]], ydd[self.roll_v]])

    def project(
        self, y: ArrayLike, v: ArrayLike, *, tol: float = 1e-13, max_iter: int = 10
    ) -> tuple[np.ndarray, np.ndarray]:
        """Project a state onto the constraint manifold (generic Gauss–Newton, no linkage formulas).

        Positions: y ← y ⊕ (−J⁺·e) until |e| <= tol; velocities: v ← (I − J⁺·J)·v.
        J⁺ is the pseudo-inverse (the zero normal rows are dropped by its cut-off),
        so the correction is the smallest in the Euclidean norm of v.

        Args:
            y: Augmented configuration (nq,).
            v: Augmented velocity (nv,).
            tol: Loop-closure tolerance [m].
            max_iter: Newton iterations cap.

        Returns:
            (y, v) projected (fresh arrays).
        """
        q = _vector("y", y, self.model.nq).copy()
        vel = _vector("v", v, self.model.nv).copy()
        for _ in range(max_iter):
            jac = self.constraint_jacobian(q)
            err = np.concatenate([-np.array(cd.c1Mc2.translation) for cd in self.constraint_datas])
            if np.max(np.abs(err)) <= tol:
                break
            q = pin.integrate(self.model, q, -np.linalg.pinv(jac, rcond=1e-10) @ err)
        jac = self.constraint_jacobian(q)
        vel = vel - np.linalg.pinv(jac, rcond=1e-10) @ (jac @ vel)
        return q, vel

    def simulate(
        self,
        s0: ArrayLike,
        sd0: ArrayLike,
        forces: ArrayLike | ForceLaw,
        duration: float,
        dt: float,
        *,
        baumgarte: tuple[float, float] = (100.0, 20.0),
        project: bool = False,
        f_tool: ArrayLike | None = None,
    ) -> ClosedChainTrajectory:
        """Integrate the closed chain (RK4 on the augmented state with constraintDynamics).

        The constraint drift of the integrator is held by Baumgarte stabilisation and,
        if asked, a projection (:meth:`project`) after every step. Neither uses the
        linkage's closed-form angle(x): only the initial state does.

        Args:
            s0: Initial actuator coordinates (x1 [m], x2 [m], θm [rad]).
            sd0: Initial actuator rates [m/s, m/s, rad/s].
            forces: Constant (F1 [N], F2 [N], τm [N.m]) or a law forces(t, s, ṡ).
            duration: Simulated time [s], > 0.
            dt: Time step [s], > 0.
            baumgarte: (kp [1/s^2], kd [1/s]) of the loop stabilisation.
            project: Also project (y, v) onto the loops after every step.
            f_tool: Constant load at the tool point (see :meth:`generalized_forces`).

        Returns:
            The trajectory at t = 0, dt, ..., duration.

        Raises:
            ParameterError: If duration or dt is not positive and finite.
        """
        for name, value in (("duration", duration), ("dt", dt)):
            if not (math.isfinite(value) and value > 0.0):
                raise ParameterError(name, value, "finite and > 0 [s]")
        law: ForceLaw
        if callable(forces):
            law = forces
        else:
            constant = _vector("forces", forces, 3)

            def law(t: float, s: np.ndarray, sd: np.ndarray) -> ArrayLike:
                return constant

        steps = max(1, round(duration / dt))
        h = duration / steps
        model = self.model

        def accel(t: float, q: np.ndarray, vel: np.ndarray) -> np.ndarray:
            s, sd = self.actuator_state(q, vel)
            return self.forward_dynamics(q, vel, self.generalized_forces(q, vel, law(t, s, sd), f_tool))[0]

        y, v = self.state_from_actuator(s0, sd0)
        ys, vs = [y.copy()], [v.copy()]
        saved = [(cm.m_baumgarte_parameters.Kp, cm.m_baumgarte_parameters.Kd) for cm in self.constraint_models]
        self.set_baumgarte(*baumgarte)
        try:
            for k in range(steps):
                t = k * h
                a1 = accel(t, y, v)
                v2 = v + 0.5 * h * a1
                y2 = pin.integrate(model, y, 0.5 * h * v)
                a2 = accel(t + 0.5 * h, y2, v2)
                v3 = v + 0.5 * h * a2
                y3 = pin.integrate(model, y, 0.5 * h * v2)
                a3 = accel(t + 0.5 * h, y3, v3)
                v4 = v + h * a3
                y4 = pin.integrate(model, y, h * v3)
                a4 = accel(t + h, y4, v4)
                y = pin.integrate(model, y, h / 6.0 * (v + 2.0 * v2 + 2.0 * v3 + v4))
                v = v + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
                if project:
                    y, v = self.project(y, v)
                ys.append(np.array(y))
                vs.append(np.array(v))
        finally:
            for cm, (kp, kd) in zip(self.constraint_models, saved, strict=True):
                cm.setBaumgarteCorrectorParameters(pin.BaumgarteCorrectorParameters(kp, kd))
        y_arr, v_arr = np.array(ys), np.array(vs)
        states = [self.actuator_state(q, vel) for q, vel in zip(y_arr, v_arr, strict=True)]
        return ClosedChainTrajectory(
            t=np.arange(steps + 1) * h,
            y=y_arr,
            v=v_arr,
            s=np.array([st[0] for st in states]),
            sd=np.array([st[1] for st in states]),
            loop_residual=np.array([np.max(np.linalg.norm(self.loop_residual(q), axis=1)) for q in y_arr]),
        )


# --- the cylinders' own inertia, which the paper neglects ------------------------------
_TERM_NAMES = ("x1 (pitch)", "x2 (swing)", "thetam (roll)")
_RELATIVE_FLOOR = 0.05
"""Pointwise relative differences are taken only where |False value| >= this fraction of its grid maximum."""


@dataclass(frozen=True)
class CylinderInertiaEffect:
    """How much the cylinders' own bodies change the actuator-space dynamics.

    Over an n × n grid of strokes (x1, x2) at one roll angle, compares
    ``wrist.actuator_dynamics(s, 0, cylinder_inertia=True)`` with ``False``.

    Attributes:
        x1: Pitch strokes of the grid (n,) [m].
        x2: Swing strokes of the grid (n,) [m].
        roll: Roll angle θm of the grid [rad].
        mass_with: diag M_s with the cylinder bodies (n, n, 3) [kg, kg, kg.m^2].
        mass_without: diag M_s without them (n, n, 3).
        gravity_with: G_s with them (n, n, 3) [N, N, N.m]: the static rod forces
            and motor torque that hold the wrist.
        gravity_without: G_s without them (n, n, 3).
    """

    x1: np.ndarray
    x2: np.ndarray
    roll: float
    mass_with: np.ndarray
    mass_without: np.ndarray
    gravity_with: np.ndarray
    gravity_without: np.ndarray
    relative_floor: float = field(default=_RELATIVE_FLOOR)

    @property
    def mass_difference(self) -> np.ndarray:
        """Difference of the diagonals, M_s(True) − M_s(False) (n, n, 3) [kg, kg, kg.m^2]."""
        return self.mass_with - self.mass_without

    @property
    def gravity_difference(self) -> np.ndarray:
        """G_s(True) − G_s(False) (n, n, 3) [N, N, N.m]."""
        return self.gravity_with - self.gravity_without

    @staticmethod
    def _relative(diff: np.ndarray, base: np.ndarray, floor: float) -> np.ndarray:
        scale = np.max(np.abs(base), axis=(0, 1))
        with np.errstate(divide="ignore", invalid="ignore"):
            rel = np.abs(diff) / np.abs(base)
        mask = np.abs(base) >= floor * scale
        return np.where(mask, rel, 0.0)

    @property
    def mass_relative(self) -> np.ndarray:
        """|Δ diag M_s| / |diag M_s(False)| (n, n, 3), 0 where the False value is below the floor."""
        return self._relative(self.mass_difference, self.mass_without, self.relative_floor)

    @property
    def gravity_relative(self) -> np.ndarray:
        """|Δ G_s| / |G_s(False)| (n, n, 3), 0 where |G_s(False)| < floor · its grid maximum."""
        return self._relative(self.gravity_difference, self.gravity_without, self.relative_floor)

    def _max_at(self, values: np.ndarray, term: int) -> tuple[float, float, float]:
        flat = np.abs(values[:, :, term])
        i, j = np.unravel_index(int(np.argmax(flat)), flat.shape)
        return float(values[i, j, term]), float(self.x1[i]), float(self.x2[j])

    def max_mass_difference(self, term: int) -> tuple[float, float, float]:
        """Largest |Δ M_s[term, term]| on the grid: (signed value, x1 [m], x2 [m])."""
        return self._max_at(self.mass_difference, term)

    def max_gravity_difference(self, term: int) -> tuple[float, float, float]:
        """Largest |Δ G_s[term]| on the grid: (signed value, x1 [m], x2 [m])."""
        return self._max_at(self.gravity_difference, term)

    def max_mass_relative(self, term: int) -> tuple[float, float, float]:
        """Largest relative |Δ M_s[term, term]| / |M_s(False)|: (value, x1 [m], x2 [m])."""
        return self._max_at(self.mass_relative, term)

    def max_gravity_relative(self, term: int) -> tuple[float, float, float]:
        """Largest relative |Δ G_s[term]| / |G_s(False)| (above the floor): (value, x1 [m], x2 [m])."""
        return self._max_at(self.gravity_relative, term)

    def table(self) -> str:
        """Plain-text table of the effect (max over the grid and where it occurs)."""
        n1, n2 = len(self.x1), len(self.x2)
        units_m = ("kg", "kg", "kg.m^2")
        units_g = ("N", "N", "N.m")
        lines = [
            f"Cylinder own-body effect on actuator-space dynamics ({n1} x {n2} grid, "
            f"x1 in [{self.x1[0]:.4f}, {self.x1[-1]:.4f}] m, x2 in [{self.x2[0]:.4f}, {self.x2[-1]:.4f}] m, "
            f"roll {self.roll:.3f} rad)",
            f"{'term':<22}{'max |with-without|':>22}{'at x1, x2 [m]':>18}{'rel there':>11}"
            f"{'max rel':>10}{'at x1, x2 [m]':>18}{'range without':>26}{'range with':>26}",
        ]

        def row(
            label: str, unit: str, diff: np.ndarray, rel: np.ndarray, base: np.ndarray, full: np.ndarray, k: int
        ) -> str:
            flat = np.abs(diff[:, :, k])
            i, j = np.unravel_index(int(np.argmax(flat)), flat.shape)
            b = base[i, j, k]
            rel_there = abs(diff[i, j, k] / b) if b != 0.0 else math.inf
            r, rx1, rx2 = self._max_at(rel, k)
            lo0, hi0 = float(base[:, :, k].min()), float(base[:, :, k].max())
            lo1, hi1 = float(full[:, :, k].min()), float(full[:, :, k].max())
            return (
                f"{label:<22}{diff[i, j, k]:>+15.5g} {unit:<6}"
                f"{self.x1[i]:>9.4f},{self.x2[j]:>8.4f}{rel_there:>10.2%} {r:>9.2%}{rx1:>9.4f},{rx2:>8.4f}"
                f"  [{lo0:>+10.4g}, {hi0:>+10.4g}]  [{lo1:>+10.4g}, {hi1:>+10.4g}]"
            )

        for k in range(3):
            lines.append(
                row(
                    f"M_s[{k},{k}] {_TERM_NAMES[k]}",
                    units_m[k],
                    self.mass_difference,
                    self.mass_relative,
                    self.mass_without,
                    self.mass_with,
                    k,
                )
            )
        for k in range(3):
            lines.append(
                row(
                    f"G_s[{k}] {_TERM_NAMES[k]}",
                    units_g[k],
                    self.gravity_difference,
                    self.gravity_relative,
                    self.gravity_without,
                    self.gravity_with,
                    k,
                )
            )
        lines.append(
            f"(G_s = static rod forces / motor torque holding the wrist; 'max rel' only where |without| >= "
            f"{self.relative_floor:.0%} of its grid maximum)"
        )
        return "\n".join(lines)


def cylinder_inertia_effect(wrist: Wrist, n: int = 11, *, roll: float = 0.0) -> CylinderInertiaEffect:
    """Quantify the cylinders' own inertia and weight, which the paper neglects.

    Args:
        wrist: A wrist with cylinder bodies.
        n: Grid points per stroke range (n × n in all), >= 2.
        roll: Roll angle θm at which the grid is taken [rad].

    Returns:
        The diagonal of M_s and G_s with and without the cylinder bodies on the grid.

    Raises:
        ParameterError: If n < 2 or roll is not finite.
        ModelError: If the wrist has no cylinder bodies.
    """
    if n < 2:
        raise ParameterError("n", n, ">= 2")
    if not math.isfinite(roll):
        raise ParameterError("roll", roll, "finite [rad]")
    if wrist.cylinder_bodies is None:
        raise ModelError("wrist.cylinder_bodies", None, "a URDF with <wristdyn><cylinder> data")
    x1 = np.linspace(0.0, wrist.linkage.pitch.stroke_max, n)
    x2 = np.linspace(0.0, wrist.linkage.swing.stroke_max, n)
    shape = (n, n, 3)
    m_with, m_without = np.empty(shape), np.empty(shape)
    g_with, g_without = np.empty(shape), np.empty(shape)
    sd = np.zeros(3)
    for i, a in enumerate(x1):
        for j, b in enumerate(x2):
            s = np.array([a, b, roll])
            m1, _, g1 = wrist.actuator_dynamics(s, sd, cylinder_inertia=True)
            m0, _, g0 = wrist.actuator_dynamics(s, sd, cylinder_inertia=False)
            m_with[i, j], m_without[i, j] = np.diag(m1), np.diag(m0)
            g_with[i, j], g_without[i, j] = g1, g0
    return CylinderInertiaEffect(x1, x2, float(roll), m_with, m_without, g_with, g_without)

"""Compiled rigid-body dynamics of one Pinocchio model for Python callers (:class:`FastDynamics`).

The kernels are :mod:`wristdyn.model.compiled_dynamics`'s; this wraps them with shape checks, copies out of the
work buffers and bound compiled entry points.

Example:
    >>> import numpy as np, wristdyn
    >>> from wristdyn.model.fast_dynamics import FastDynamics
    >>> fd = FastDynamics(wristdyn.load().model)
    >>> fd.mass_matrix(np.array([0.1, 0.2, 1.0, 0.0])).shape
    (3, 3)
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any, cast

import numba
import numpy as np
import pinocchio as pin

from ..errors import InputShapeError, UnknownNameError
from .compiled_dynamics import (
    JOINT_REVOLUTE_UNBOUNDED,
    actuator_space_dynamics,
    compile_model,
    crba,
    create_data,
    forward_kinematics,
    frame_jacobian_local_world_aligned,
    frame_placement_from_kinematics,
    potential_energy,
    rnea,
)


def checked_vector(name: str, value: np.ndarray, size: int) -> np.ndarray:
    """Value as a contiguous float64 vector of shape (size,).

    Raises:
        InputShapeError: If it has another shape (``name`` in the message).
    """
    out = np.ascontiguousarray(value, dtype=np.float64)
    if out.shape != (size,):
        raise InputShapeError(name, out.shape, f"({size},)")
    return out


def _entry_point(kernel: Any, args: tuple[Any, ...]) -> Callable[..., Any]:
    """The compiled entry of a kernel for these argument types, or the kernel itself.

    Calling it skips numba's per-call type dispatch, which for the model and data
    tuples costs several times the kernel. Relies on numba's ``overloads`` table and
    falls back to the dispatcher if that is not there.
    """
    try:
        return cast(Callable[..., Any], kernel.overloads[tuple(numba.typeof(a) for a in args)].entry_point)
    except (AttributeError, KeyError, TypeError, ValueError):  # pragma: no cover - other numba internals
        return cast(Callable[..., Any], kernel)


class FastDynamics:
    """Compiled rigid-body dynamics of one Pinocchio model, for Python callers.

    Inputs are checked for shape and converted to contiguous float64; results are
    copied out of the work buffers, so they stay valid. The first call of each
    method compiles its kernel (or loads it from numba's cache, see :meth:`warmup`)
    and binds its compiled entry point. Compiled (``@njit``) callers should instead
    pass :attr:`compiled` and :attr:`data` to this module's kernels: no checks, no
    copies, no allocation. Not thread-safe: one instance per thread.

    Attributes:
        compiled: The :class:`CompiledModel`.
        data: The :class:`CompiledData` work buffers.
        joint_types: Pinocchio type name of each joint, universe first.
    """

    def __init__(self, model: pin.Model) -> None:
        """Extract a Pinocchio model (JIT compilation happens on first use, see :meth:`warmup`).

        Args:
            model: The Pinocchio model (joints from :data:`SUPPORTED_JOINTS`).

        Raises:
            ModelError: If a joint type is not supported.
        """
        self.compiled = compile_model(model)
        self.data = create_data(self.compiled)
        self.joint_types = tuple(model.joints[i].shortname() for i in range(model.njoints))
        self._frame_ids: dict[str, int] = {}
        for k in range(model.nframes):
            self._frame_ids.setdefault(model.frames[k].name, k)
        self._entries: dict[Any, Callable[..., Any]] = {}
        self._zero = np.zeros(self.compiled.nv)
        self._m_s = np.zeros((3, 3))
        self._b_s = np.zeros(3)

    def _call(self, kernel: Any, *args: Any) -> Any:
        entry = self._entries.get(kernel)
        if entry is not None:
            return entry(*args)
        result = kernel(*args)
        self._entries[kernel] = _entry_point(kernel, args)
        return result

    @property
    def nq(self) -> int:
        """Configuration size."""
        return self.compiled.nq

    @property
    def nv(self) -> int:
        """Velocity size."""
        return self.compiled.nv

    def frame_id(self, frame: str | int) -> int:
        """Pinocchio frame id of a frame name (an id is checked and returned).

        Args:
            frame: Frame name or id.

        Returns:
            The frame id (the first frame of that name, as ``model.getFrameId``).

        Raises:
            UnknownNameError: If there is no such frame.
        """
        if isinstance(frame, str):
            if frame not in self._frame_ids:
                raise UnknownNameError("frame", frame, "the model has no frame of that name")
            return self._frame_ids[frame]
        if not 0 <= int(frame) < self.compiled.nframes:
            raise UnknownNameError("frame", frame, f"frame ids are 0..{self.compiled.nframes - 1}")
        return int(frame)

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """Joint-space mass matrix M(q), full symmetric, armature included.

        Args:
            q: Configuration (nq,) in Pinocchio's layout: [rad], [m], (cos θ, sin θ).

        Returns:
            M (nv, nv) [kg.m^2] (revolute), [kg] (prismatic), [kg.m] (mixed).
        """
        out: np.ndarray = self._call(crba, self.compiled, self.data, checked_vector("q", q, self.nq))
        return out.copy()

    def rnea(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        """Inverse dynamics τ = M(q)·a + C(q, v)·v + G(q).

        Args:
            q: Configuration (nq,).
            v: Joint velocity (nv,) [rad/s], [m/s].
            a: Joint acceleration (nv,) [rad/s^2], [m/s^2].

        Returns:
            τ (nv,) [N.m], [N].
        """
        q, v, a = checked_vector("q", q, self.nq), checked_vector("v", v, self.nv), checked_vector("a", a, self.nv)
        out: np.ndarray = self._call(rnea, self.compiled, self.data, q, v, a)
        return out.copy()

    def generalized_gravity(self, q: np.ndarray) -> np.ndarray:
        """Generalized gravity G(q) = rnea(q, 0, 0).

        Args:
            q: Configuration (nq,).

        Returns:
            G (nv,) [N.m], [N].
        """
        out: np.ndarray = self._call(
            rnea, self.compiled, self.data, checked_vector("q", q, self.nq), self._zero, self._zero
        )
        return out.copy()

    def frame_jacobian(self, q: np.ndarray, frame: str | int) -> np.ndarray:
        """Frame Jacobian in LOCAL_WORLD_ALIGNED: frame origin velocity and angular velocity, world axes.

        Args:
            q: Configuration (nq,).
            frame: Frame name or id.

        Returns:
            J (6, nv), linear rows first: [m/rad] or [m/m], then [rad/rad] or [rad/m].
        """
        fid = self.frame_id(frame)
        out: np.ndarray = self._call(
            frame_jacobian_local_world_aligned, self.compiled, self.data, checked_vector("q", q, self.nq), fid
        )
        return out.copy()

    def frame_placement(self, q: np.ndarray, frame: str | int) -> np.ndarray:
        """World placement oMf of a frame.

        Args:
            q: Configuration (nq,).
            frame: Frame name or id.

        Returns:
            (4, 4) homogeneous transform, translation [m].
        """
        fid = self.frame_id(frame)
        self._call(forward_kinematics, self.compiled, self.data, checked_vector("q", q, self.nq))
        out: np.ndarray = self._call(frame_placement_from_kinematics, self.compiled, self.data, fid)
        return out.copy()

    def potential_energy(self, q: np.ndarray) -> float:
        """Gravitational potential energy.

        Args:
            q: Configuration (nq,).

        Returns:
            Potential energy [J].
        """
        return float(self._call(potential_energy, self.compiled, self.data, checked_vector("q", q, self.nq)))

    def kinetic_energy(self, q: np.ndarray, v: np.ndarray) -> float:
        """Kinetic energy ½·vᵀ·M(q)·v, armature included.

        Args:
            q: Configuration (nq,).
            v: Joint velocity (nv,).

        Returns:
            Kinetic energy [J].
        """
        vv = checked_vector("v", v, self.nv)
        m = self._call(crba, self.compiled, self.data, checked_vector("q", q, self.nq))
        return 0.5 * float(vv @ m @ vv)

    def actuator_space_dynamics(
        self, y: np.ndarray, big_s: np.ndarray, a_bias: np.ndarray, sd: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """M_s = Sᵀ·M(y)·S and b_s = Sᵀ·rnea(y, S·ṡ, Ṡ·ṡ), as ``Plant.mechanics``.

        Args:
            y: Configuration (nq,).
            big_s: Velocity map S = ∂ẏ/∂ṡ (nv, nu).
            a_bias: Bias acceleration Ṡ·ṡ (nv,).
            sd: Actuator rates ṡ (nu,) [m/s], [rad/s].

        Returns:
            (M_s (nu, nu) [kg] for strokes, [kg.m^2] for angles; b_s = C_s·ṡ + G_s (nu,) [N], [N.m]).
        """
        s_map = np.ascontiguousarray(big_s, dtype=np.float64)
        if s_map.ndim != 2 or s_map.shape[0] != self.nv:
            raise InputShapeError("big_s", s_map.shape, f"({self.nv}, nu)")
        nu = s_map.shape[1]
        if self._m_s.shape != (nu, nu):
            self._m_s, self._b_s = np.zeros((nu, nu)), np.zeros(nu)
        self._call(
            actuator_space_dynamics,
            self.compiled,
            self.data,
            checked_vector("y", y, self.nq),
            s_map,
            checked_vector("a_bias", a_bias, self.nv),
            checked_vector("sd", sd, nu),
            self._m_s,
            self._b_s,
        )
        return self._m_s.copy(), self._b_s.copy()

    def warmup(self) -> float:
        """Compile every kernel (or load it from numba's on-disk cache) and bind the entry points.

        Uses the model's neutral configuration. The first run on a machine compiles
        (tens of seconds); later processes load the cache (well under a second).

        Returns:
            Wall time [s] of the calls.
        """
        start = time.perf_counter()
        cm = self.compiled
        q = np.zeros(self.nq)
        for i in range(1, cm.njoints):
            if cm.kind[i] == JOINT_REVOLUTE_UNBOUNDED:
                q[cm.idx_q[i]] = 1.0
        nu = 3
        s_map = np.zeros((self.nv, nu))
        self.mass_matrix(q)
        self.rnea(q, self._zero, self._zero)
        self.frame_jacobian(q, 0)
        self.frame_placement(q, 0)
        self.potential_energy(q)
        self.actuator_space_dynamics(q, s_map, self._zero, np.zeros(nu))
        return time.perf_counter() - start


__all__ = ["FastDynamics", "checked_vector"]

"""Straight-line kernels generated from one Pinocchio model: M_s, b_s and the tool Jacobian in actuator space.

:func:`generate_actuator_dynamics` traces the generic algorithms of :mod:`wristdyn.model.compiled_dynamics`
once on one model, folds the model's constants in, and writes straight-line ``@njit``
kernels for M_s, b_s and the tool Jacobian times S (about 6× faster than the generic
kernels, see :func:`benchmark`). The simulator's inner loop calls them through the
function types :data:`GENERATED_DYNAMICS_TYPE` and :data:`GENERATED_FRAME_JACOBIAN_TYPE`.
``tests/test_fast.py`` checks them against Pinocchio on seeded random states.
"""

from __future__ import annotations

import hashlib
import importlib.util
import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Any

import numba
import numpy as np
import pinocchio as pin
from numba import njit

from .._cache import generated_directory, python_function, write_if_changed
from ..errors import CacheError, InputShapeError, ModelError, UnknownNameError, UsageError
from .compiled_dynamics import (
    JOINT_PRISMATIC,
    JOINT_REVOLUTE,
    RO_COUPLING,
    RO_FORCE,
    ROOT_ACCELERATION,
    ROOT_INPUTS,
    ROOT_SLOTS,
    ROOT_VELOCITY,
    CompiledModel,
    actuator_dynamics_loop,
    actuator_space_dynamics,
    compile_model,
    crba,
    rnea,
    root_output_length,
    root_tail_length,
)
from .fast_dynamics import FastDynamics, checked_vector
from .trace import (
    ConstantReader,
    Mat,
    Tracer,
    Value,
    Vec,
    dot,
    folded,
    mm,
    model_constants,
    mtv,
    mv,
    text,
    vadd,
    vcross,
    vscale,
    vsub,
)

# --- generated specialisation ----------------------------------------------------------
# The same algorithms, traced once at generation time on one model: the model's structure
# (joints, axes, the patterns of S and Ṡ·ṡ) is folded in, and its numbers (placements,
# inertias, armature, gravity) either folded in too or read at run time from y (all but
# the exact 0s and ±1s: trace.ConstantReader); products with exact zeros and ones vanish,
# and what is left is written out as straight-line numba code. Joint placements and
# motion subspaces are kept in the joint frames (Pinocchio's local convention), where
# they are sparsest.


def _inertia_times(m: Value, h: Vec, inertia: Mat, lin: Vec, ang: Vec) -> tuple[Vec, Vec]:
    """Spatial inertia (about the frame origin) times a motion: (m·v − h×ω, I·ω + h×v)."""
    return vsub(vscale(lin, m), vcross(h, ang)), vadd(mv(inertia, ang), vcross(h, lin))


def _axis(cm: CompiledModel, i: int) -> Vec:
    """Joint i's axis (structure: always folded in)."""
    return [float(x) for x in cm.axis[i]]


def _motion_subspace(cm: CompiledModel, i: int) -> tuple[Vec, Vec]:
    axis = _axis(cm, i)
    return (axis, [0.0, 0.0, 0.0]) if cm.kind[i] == JOINT_PRISMATIC else ([0.0, 0.0, 0.0], axis)


def _trace_kinematics(tr: Tracer, cm: CompiledModel, k: ConstantReader) -> tuple[list[Mat], list[Vec]]:
    """Placements of the joints in their parents, jointPlacement · M_J(q), reading q from ``y``."""
    rotations: list[Mat] = [[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]]
    translations: list[Vec] = [[0.0, 0.0, 0.0]]
    for i in range(1, cm.njoints):
        iq = int(cm.idx_q[i])
        ax, ay, az = _axis(cm, i)
        pr, pt = k.placement(i)
        if cm.kind[i] == JOINT_PRISMATIC:
            x = tr.emit(f"y[{iq}]", 0)
            rotations.append(pr)
            translations.append(vadd(pt, vscale(mv(pr, [ax, ay, az]), x)))
            continue
        if cm.kind[i] == JOINT_REVOLUTE:
            angle = tr.emit(f"y[{iq}]", 0)
            c: Value = tr.emit(f"math.cos({angle.name})")
            s: Value = tr.emit(f"math.sin({angle.name})")
        else:
            c, s = tr.emit(f"y[{iq}]", 0), tr.emit(f"y[{iq + 1}]", 0)
        if (ax, ay, az) == (1.0, 0.0, 0.0):
            rj: Mat = [[1.0, 0.0, 0.0], [0.0, c, -1.0 * s], [0.0, s, c]]
        elif (ax, ay, az) == (0.0, 1.0, 0.0):
            rj = [[c, 0.0, s], [0.0, 1.0, 0.0], [-1.0 * s, 0.0, c]]
        elif (ax, ay, az) == (0.0, 0.0, 1.0):
            rj = [[c, -1.0 * s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
        else:  # Rodrigues, as pinocchio::toRotationMatrix(axis, cos, sin)
            t = 1.0 - c
            rj = [
                [t * (ax * ax) + c, t * (ax * ay) - s * az, t * (ax * az) + s * ay],
                [t * (ax * ay) + s * az, t * (ay * ay) + c, t * (ay * az) - s * ax],
                [t * (ax * az) - s * ay, t * (ay * az) + s * ax, t * (az * az) + c],
            ]
        rotations.append(mm(pr, rj))
        translations.append(pt)
    return rotations, translations


class _Root:
    """A moving root's traced motion (inputs) and what the tree does to it (outputs of the trace)."""

    def __init__(self, velocity: Vec, acceleration: Vec) -> None:
        self.velocity = velocity
        self.acceleration = acceleration
        self.force: Vec = [0.0] * 6
        self.kinetic: Value = 0.0
        self.columns: list[Vec] = []


def _trace_rnea(
    cm: CompiledModel,
    k: ConstantReader,
    rot: list[Mat],
    trans: list[Vec],
    qd: Vec,
    qdd: Vec,
    root: _Root | None = None,
) -> Vec:
    """τ = rnea(q, qd, qdd) (gravity and armature included), as :func:`rnea_from_kinematics`.

    With ``root``, the root moves: its velocity and acceleration (gravity folded in) are the
    traced inputs instead of 0 and −g, its own body (the universe's inertia) takes part, and
    ``root.force`` receives the spatial force the root exerts on the tree, ``root.kinetic``
    the kinetic energy of every body (armature included).
    """
    zero: Vec = [0.0, 0.0, 0.0]
    gravity = k.minus_gravity()
    vel: list[tuple[Vec, Vec]] = [(zero, zero)]
    acc: list[tuple[Vec, Vec]] = [(gravity[:3], gravity[3:])]
    frc: list[tuple[Vec, Vec]] = [(zero, zero)]
    kinetic: Value = 0.0
    if root is not None:
        v0, a0 = root.velocity, root.acceleration
        vel, acc = [(v0[:3], v0[3:])], [(a0[:3], a0[3:])]
        m, h, inertia = k.body(0)
        l_lin, l_ang = _inertia_times(m, h, inertia, v0[:3], v0[3:])
        f_lin, f_ang = _inertia_times(m, h, inertia, a0[:3], a0[3:])
        w, v = v0[3:], v0[:3]
        frc = [(vadd(f_lin, vcross(w, l_lin)), vadd(f_ang, vcross(w, l_ang), vcross(v, l_lin)))]
        kinetic = dot(v, l_lin) + dot(w, l_ang)
    for i in range(1, cm.njoints):
        par, vi = int(cm.parent[i]), int(cm.idx_v[i])
        r, t = rot[i], trans[i]
        pv, pw = vel[par]
        pa, pb = acc[par]
        v = mtv(r, vsub(pv, vcross(t, pw)))
        w = mtv(r, pw)
        a = mtv(r, vsub(pa, vcross(t, pb)))
        b = mtv(r, pb)
        s_lin, s_ang = _motion_subspace(cm, i)
        j_lin, j_ang = vscale(s_lin, qd[vi]), vscale(s_ang, qd[vi])
        v, w = vadd(v, j_lin), vadd(w, j_ang)
        a = vadd(a, vscale(s_lin, qdd[vi]), vcross(w, j_lin), vcross(v, j_ang))
        b = vadd(b, vscale(s_ang, qdd[vi]), vcross(w, j_ang))
        vel.append((v, w))
        acc.append((a, b))
        m, h, inertia = k.body(i)
        l_lin, l_ang = _inertia_times(m, h, inertia, v, w)
        f_lin, f_ang = _inertia_times(m, h, inertia, a, b)
        frc.append((vadd(f_lin, vcross(w, l_lin)), vadd(f_ang, vcross(w, l_ang), vcross(v, l_lin))))
        if root is not None:
            armature = k.armature(vi)
            kinetic = kinetic + dot(v, l_lin) + dot(w, l_ang) + (qd[vi] * qd[vi]) * armature
    tau: Vec = [0.0] * cm.nv
    for i in range(cm.njoints - 1, 0, -1):
        vi = int(cm.idx_v[i])
        f_lin, f_ang = frc[i]
        s_lin, s_ang = _motion_subspace(cm, i)
        tau[vi] = dot(s_lin, f_lin) + dot(s_ang, f_ang) + k.armature(vi) * qdd[vi]
        par = int(cm.parent[i])
        if par > 0 or root is not None:
            g = mv(rot[i], f_lin)
            frc[par] = (vadd(frc[par][0], g), vadd(frc[par][1], mv(rot[i], f_ang), vcross(trans[i], g)))
    if root is not None:
        root.force = [*frc[0][0], *frc[0][1]]
        root.kinetic = kinetic * 0.5
    return tau


def _trace_crba(
    cm: CompiledModel, k: ConstantReader, rot: list[Mat], trans: list[Vec], root: _Root | None = None
) -> Mat:
    """M(q) by composite rigid bodies in the joint frames (Pinocchio's local convention).

    With ``root``, ``root.columns[v]`` receives column v of the root's rows of the floating
    base's mass matrix, M_bw (6 per velocity, in the root's axes about its origin).
    """
    composite: list[tuple[Value, Vec, Mat]] = [(0.0, [0.0] * 3, [[0.0] * 3 for _ in range(3)])]
    composite += [k.body(i) for i in range(1, cm.njoints)]
    out: Mat = [[0.0] * cm.nv for _ in range(cm.nv)]
    columns: list[Vec] = [[0.0] * 6 for _ in range(cm.nv)]
    for i in range(cm.njoints - 1, 0, -1):
        m, h, inertia = composite[i]
        f_lin, f_ang = _inertia_times(m, h, inertia, *_motion_subspace(cm, i))
        vi = int(cm.idx_v[i])
        j = i
        while True:
            s_lin, s_ang = _motion_subspace(cm, j)
            value = dot(s_lin, f_lin) + dot(s_ang, f_ang)
            out[vi][int(cm.idx_v[j])] = value
            out[int(cm.idx_v[j])][vi] = value
            if cm.parent[j] == 0 and root is None:
                break
            g = mv(rot[j], f_lin)
            f_lin, f_ang = g, vadd(mv(rot[j], f_ang), vcross(trans[j], g))
            if cm.parent[j] == 0:
                columns[vi] = [*f_lin, *f_ang]
                break
            j = int(cm.parent[j])
        par = int(cm.parent[i])
        if par > 0:
            # Y_parent += liMi·Y_i: h' = R·h, I' = R·I·Rᵀ, then shift by t to the parent's origin:
            # + m·(|t|²·1 − t·tᵀ) + 2·(t·h')·1 − t·h'ᵀ − h'·tᵀ, and the first moment gains m·t.
            r, t = rot[i], trans[i]
            hp = mv(r, h)
            rotated = mm(mm(r, inertia), [[r[c][d] for c in range(3)] for d in range(3)])
            tt, th = dot(t, t), dot(t, hp)
            pm, ph, pi = composite[par]
            shifted: Mat = [
                [
                    pi[a][b]
                    + rotated[a][b]
                    + ((m * tt + 2.0 * th) if a == b else 0.0)
                    - m * (t[a] * t[b])
                    - t[a] * hp[b]
                    - hp[a] * t[b]
                    for b in range(3)
                ]
                for a in range(3)
            ]
            composite[par] = (pm + m, vadd(ph, hp, vscale(t, m)), shifted)
    for v in range(cm.nv):
        out[v][v] = out[v][v] + k.armature(v)
    if root is not None:
        root.columns = columns
    return out


def _trace_frame_jacobian(cm: CompiledModel, k: ConstantReader, rot: list[Mat], trans: list[Vec], frame: int) -> Mat:
    """LOCAL_WORLD_ALIGNED Jacobian (6, nv) of a frame."""
    path = []
    j = int(cm.frame_parent[frame])
    while j > 0:
        path.append(j)
        j = int(cm.parent[j])
    path.reverse()
    world_r: dict[int, Mat] = {0: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]}
    world_p: dict[int, Vec] = {0: [0.0, 0.0, 0.0]}
    for j in path:
        par = int(cm.parent[j])
        world_r[j] = mm(world_r[par], rot[j])
        world_p[j] = vadd(world_p[par], mv(world_r[par], trans[j]))
    jp = int(cm.frame_parent[frame])
    origin = vadd(world_p[jp], mv(world_r[jp], k.frame_translation()))
    out: Mat = [[0.0] * cm.nv for _ in range(6)]
    for j in path:
        u = mv(world_r[j], _axis(cm, j))
        # Prismatic: (u, 0); revolute: the velocity of the frame's origin u × (origin − joint), then u.
        prismatic = cm.kind[j] == JOINT_PRISMATIC
        column = [*u, 0.0, 0.0, 0.0] if prismatic else [*vcross(u, vsub(origin, world_p[j])), *u]
        for r in range(6):
            out[r][int(cm.idx_v[j])] = column[r]
    return out


def _project(big_s: Mat, mat: Mat, vec: Vec, nu: int) -> tuple[Mat, Vec]:
    """Sᵀ·mat·S (symmetric) and Sᵀ·vec."""
    nv = len(big_s)
    m_s: Mat = [[0.0] * nu for _ in range(nu)]
    b_s: Vec = [0.0] * nu
    for p in range(nu):
        column = [big_s[i][p] for i in range(nv)]
        b_s[p] = dot(column, vec)
        row = [dot(column, [mat[i][k] for i in range(nv)]) for k in range(nv)]
        for c in range(p, nu):
            m_s[p][c] = m_s[c][p] = dot(row, [big_s[k][c] for k in range(nv)])
    return m_s, b_s


def _root_outputs(root: _Root, big_s: Mat, offset: int, nu: int) -> list[str]:
    """Lines storing a moving root's outputs (force, M_bw·S, kinetic energy) into y from ``offset``."""
    nv = len(big_s)
    out = [f"    y[{offset + RO_FORCE + r}] = {text(root.force[r])}" for r in range(6)]
    for r in range(6):
        for c in range(nu):
            value = dot([root.columns[i][r] for i in range(nv)], [big_s[i][c] for i in range(nv)])
            out.append(f"    y[{offset + RO_COUPLING + r * nu + c}] = {text(value)}")
    out.append(f"    y[{offset + RO_COUPLING + 6 * nu}] = {text(root.kinetic)}")
    return out


def _generated_source(
    cm: CompiledModel,
    velocity_pattern: np.ndarray,
    bias_pattern: np.ndarray,
    frame: int | None,
    root_slot: int | None = None,
    constants_at: int | None = None,
    constants: np.ndarray | None = None,
) -> tuple[str, int]:
    """Source of the generated module and its operation count (one function, two with a frame).

    With ``root_slot`` (0 or 1) the dynamics kernel is the moving-root variant writing that output slot. With
    ``constants_at`` the model's numbers are read from ``y[constants_at:]``. ``constants``: the model's
    ``trace.model_constants`` for ``frame``, if the caller has them (else computed here).
    """
    values = model_constants(cm, frame) if constants is None else constants
    nv, nu = velocity_pattern.shape
    functions = []
    operations = 0
    for which in ("dynamics", "frame_jacobian"):
        if which == "frame_jacobian" and frame is None:
            continue
        tr = Tracer()
        big_s: Mat = [
            [tr.emit(f"big_s[{i}, {c}]", 0) if velocity_pattern[i, c] else 0.0 for c in range(nu)] for i in range(nv)
        ]
        k = ConstantReader(tr, cm, values, constants_at)
        rot, trans = _trace_kinematics(tr, cm, k)
        out: list[str] = []
        if which == "dynamics":
            sd = [tr.emit(f"sd[{c}]", 0) for c in range(nu)]
            a_bias: Vec = [tr.emit(f"a_bias[{i}]", 0) if bias_pattern[i] else 0.0 for i in range(nv)]
            qd = [dot(big_s[i], sd) for i in range(nv)]
            root = None
            if root_slot is not None:
                v0: Vec = [tr.emit(f"y[{cm.nq + ROOT_VELOCITY + r}]", 0) for r in range(6)]
                a0: Vec = [tr.emit(f"y[{cm.nq + ROOT_ACCELERATION + r}]", 0) for r in range(6)]
                root = _Root(v0, a0)
            tau = _trace_rnea(cm, k, rot, trans, qd, a_bias, root)
            m_s, b_s = _project(big_s, _trace_crba(cm, k, rot, trans, root), tau, nu)
            out += [f"    m_s[{p}, {c}] = {text(m_s[p][c])}" for p in range(nu) for c in range(nu)]
            out += [f"    b_s[{p}] = {text(b_s[p])}" for p in range(nu)]
            signature = "dynamics(y, big_s, a_bias, sd, m_s, b_s)"
            doc = "M_s = Sᵀ·M(y)·S and b_s = Sᵀ·rnea(y, S·ṡ, Ṡ·ṡ) into m_s (nu, nu) and b_s (nu,)."
            if root is not None:
                offset = cm.nq + ROOT_INPUTS + root_slot * python_function(root_output_length)(nu)
                out += _root_outputs(root, big_s, offset, nu)
                doc += (
                    f"\n\n    Moving root: v0 = y[{cm.nq + ROOT_VELOCITY}:+6], "
                    f"a0 - g = y[{cm.nq + ROOT_ACCELERATION}:+6] in;\n    root force, M_bw.S and "
                    f"kinetic energy out from y[{offset}] (compiled_dynamics.ROOT_*)."
                )
        else:
            assert frame is not None
            jac = _trace_frame_jacobian(cm, k, rot, trans, frame)
            for r in range(6):
                for c in range(nu):
                    value = dot(jac[r], [big_s[i][c] for i in range(nv)])
                    out.append(f"    j_s[{r}, {c}] = {text(value)}")
            signature = "frame_jacobian(y, big_s, j_s)"
            doc = f"J·S (6, nu) into j_s: frame {frame}'s LOCAL_WORLD_ALIGNED Jacobian times S."
        operations += tr.operations
        body = "\n".join(tr.lines + out)
        functions.append(f'@njit(cache=True)\ndef {signature}:\n    """{doc}"""\n{body}\n')
    header = (
        '"""Generated by wristdyn.model.codegen.generate_actuator_dynamics from a Pinocchio model: do not edit.\n\n'
        f"nq = {cm.nq}, nv = {nv}, nu = {nu}, frame = {frame}, {operations} arithmetic operations.\n"
        + ("" if root_slot is None else f"Moving root, output slot {root_slot}.\n")
        + (
            ""
            if constants_at is None
            else f"The model's numbers (but 0 and +-1) read from y[{constants_at}:] (trace.model_constants).\n"
        )
        + '"""\n\nimport math\n\nfrom numba import njit\n'
    )
    return header + "\n\n" + "\n\n".join(functions), operations


_GENERATED_MODULES: dict[str, ModuleType] = {}


def _load_generated(source: str, directory: str | Path | None) -> tuple[ModuleType, Path]:
    digest = hashlib.sha256(source.encode()).hexdigest()[:20]
    name = f"wristdyn_generated_{digest}"
    folder = generated_directory(directory)
    path = folder / f"{name}.py"
    if name in _GENERATED_MODULES:
        return _GENERATED_MODULES[name], path
    # Atomic, and only when the content changes: numba's cache is keyed on the file's timestamp.
    write_if_changed(path, source)
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:  # pragma: no cover - file just written
        raise CacheError("cannot import the generated kernel", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    _GENERATED_MODULES[name] = module
    return module, path


@dataclass(frozen=True)
class GeneratedDynamics:
    """Straight-line numba kernels generated from one Pinocchio model.

    ``dynamics(y, big_s, a_bias, sd, m_s, b_s)`` computes what
    :func:`actuator_space_dynamics` does (M_s = Sᵀ·M(y)·S, b_s = Sᵀ·rnea(y, S·ṡ, Ṡ·ṡ))
    and ``frame_jacobian(y, big_s, j_s)`` J·S for one frame (None without a frame).
    Both are ``@njit`` dispatchers, callable from Python and from compiled code (pass
    them as arguments to an ``@njit`` function). Entries of S outside
    ``velocity_pattern`` and of Ṡ·ṡ outside ``bias_pattern`` are taken as zero, unread.

    Attributes:
        dynamics: The fused M_s, b_s kernel.
        frame_jacobian: The J·S kernel, or None.
        frame: Frame id of ``frame_jacobian``, or None.
        velocity_pattern: (nv, nu) bool, entries of S the kernels read.
        bias_pattern: (nv,) bool, entries of Ṡ·ṡ ``dynamics`` reads.
        operations: Arithmetic operations left after constant folding (both kernels).
        source_path: The generated module.
        nq: Configuration size.
        root_slot: None for a fixed root; for the moving-root variant, the output slot its
            ``dynamics`` writes (see :meth:`moving_root_dynamics` and ``compiled_dynamics.ROOT_*``).
        constants_at: None if the model's numbers are folded in; else where the kernels read
            them in their ``y`` argument (``y[constants_at:]`` must hold :attr:`constants`).
        constants: The model's numbers (:func:`wristdyn.model.trace.model_constants`) when read at
            run time, else None. The methods below put them into y themselves.
    """

    dynamics: Callable[..., None]
    frame_jacobian: Callable[..., None] | None
    frame: int | None
    velocity_pattern: np.ndarray
    bias_pattern: np.ndarray
    operations: int
    source_path: Path
    nq: int
    root_slot: int | None = None
    constants_at: int | None = None
    constants: np.ndarray | None = None

    def kernel_y(self, configuration: np.ndarray, length: int | None = None) -> np.ndarray:
        """The ``y`` the kernels read: the configuration, zeros up to ``length``, then the run-time constants (if any).

        Args:
            configuration: The model's configuration (nq,).
            length: The least length of y (default nq; the moving-root variant reads its root block past nq).
        """
        q = checked_vector("y", configuration, self.nq)
        length = self.nq if length is None else int(length)
        if self.constants is None or self.constants_at is None:
            if length == self.nq:
                return q
            full = np.zeros(length)
        else:
            full = np.zeros(max(length, self.constants_at + self.constants.size))
            full[self.constants_at :] = self.constants
        full[: self.nq] = q
        return full

    def _check_s(self, big_s: np.ndarray) -> np.ndarray:
        s_map = np.ascontiguousarray(big_s, dtype=np.float64)
        if s_map.shape != self.velocity_pattern.shape:
            raise InputShapeError("big_s", s_map.shape, str(self.velocity_pattern.shape))
        if np.any(s_map[~self.velocity_pattern] != 0.0):
            raise UsageError("big_s", s_map.tolist(), "zero outside the velocity pattern the kernel was generated for")
        return s_map

    def actuator_space_dynamics(
        self, y: np.ndarray, big_s: np.ndarray, a_bias: np.ndarray, sd: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """M_s and b_s, with the inputs checked against the patterns (for Python callers).

        Args:
            y: Configuration (nq,).
            big_s: Velocity map S (nv, nu), zero outside ``velocity_pattern``.
            a_bias: Bias acceleration Ṡ·ṡ (nv,), zero outside ``bias_pattern``.
            sd: Actuator rates ṡ (nu,) [m/s], [rad/s].

        Returns:
            (M_s (nu, nu), b_s (nu,)), fresh arrays, units as :meth:`FastDynamics.actuator_space_dynamics`.

        Raises:
            InputShapeError: If a shape is wrong.
            UsageError: If S or Ṡ·ṡ has non-zeros outside the patterns.
        """
        nv, nu = self.velocity_pattern.shape
        s_map = self._check_s(big_s)
        bias = checked_vector("a_bias", a_bias, nv)
        if np.any(bias[~self.bias_pattern] != 0.0):
            raise UsageError("a_bias", bias.tolist(), "zero outside the bias pattern the kernel was generated for")
        m_s, b_s = np.zeros((nu, nu)), np.zeros(nu)
        self.dynamics(self.kernel_y(y, self.nq), s_map, bias, checked_vector("sd", sd, nu), m_s, b_s)
        return m_s, b_s

    def moving_root_dynamics(
        self, y: np.ndarray, big_s: np.ndarray, a_bias: np.ndarray, sd: np.ndarray, root: tuple[np.ndarray, np.ndarray]
    ) -> dict[str, Any]:
        """The moving-root variant's outputs, inputs checked (for Python callers and tests).

        Args:
            y: Configuration (nq,) of the tree (without the root).
            big_s: Velocity map S (nv, nu), zero outside ``velocity_pattern``.
            a_bias: Bias acceleration Ṡ·ṡ (nv,), zero outside ``bias_pattern``.
            sd: Actuator rates ṡ (nu,) [m/s], [rad/s].
            root: (v0, a0 − g): the root's spatial velocity (6,) [m/s, rad/s] and spatial acceleration with
                gravity folded in (6,) [m/s^2, rad/s^2], in its own axes about its origin (Pinocchio LOCAL),
                linear parts first.

        Returns:
            ``m_s`` (nu, nu) and ``b_s`` (nu,) (the root's motion included), ``root_force`` (6,) [N, N.m] the
            spatial force the root exerts on the tree at s̈ = 0 (its axes, about its origin), ``coupling``
            (6, nu) M_bw·S (the root force per unit s̈), ``kinetic`` the kinetic energy in the world [J].

        Raises:
            UsageError: If the kernel is the fixed-root one, or S, Ṡ·ṡ have non-zeros outside the patterns.
            InputShapeError: If a shape is wrong.
        """
        if self.root_slot is None:
            raise UsageError("root", "given", "a kernel generated with moving_root=True")
        nv, nu = self.velocity_pattern.shape
        s_map = self._check_s(big_s)
        bias = checked_vector("a_bias", a_bias, nv)
        if np.any(bias[~self.bias_pattern] != 0.0):
            raise UsageError("a_bias", bias.tolist(), "zero outside the bias pattern the kernel was generated for")
        tail = python_function(root_tail_length)(nu)
        full = self.kernel_y(y, self.nq + tail)
        full[self.nq + ROOT_VELOCITY : self.nq + ROOT_VELOCITY + 6] = checked_vector("v0", root[0], 6)
        full[self.nq + ROOT_ACCELERATION : self.nq + ROOT_ACCELERATION + 6] = checked_vector("a0", root[1], 6)
        m_s, b_s = np.zeros((nu, nu)), np.zeros(nu)
        self.dynamics(full, s_map, bias, checked_vector("sd", sd, nu), m_s, b_s)
        o = self.nq + ROOT_INPUTS + self.root_slot * python_function(root_output_length)(nu)
        return {
            "m_s": m_s,
            "b_s": b_s,
            "root_force": full[o + RO_FORCE : o + RO_FORCE + 6].copy(),
            "coupling": full[o + RO_COUPLING : o + RO_COUPLING + 6 * nu].reshape(6, nu).copy(),
            "kinetic": float(full[o + RO_COUPLING + 6 * nu]),
        }

    def actuator_frame_jacobian(self, y: np.ndarray, big_s: np.ndarray) -> np.ndarray:
        """J·S for the frame the kernels were generated for (for Python callers).

        Args:
            y: Configuration (nq,).
            big_s: Velocity map S (nv, nu), zero outside ``velocity_pattern``.

        Returns:
            (6, nu): linear rows first, world axes, per unit actuator rate.

        Raises:
            UsageError: If generated without a frame, or S has non-zeros outside the pattern.
        """
        if self.frame_jacobian is None:
            raise UsageError("frame", None, "given to generate_actuator_dynamics for a frame Jacobian")
        s_map = self._check_s(big_s)
        j_s = np.zeros((6, s_map.shape[1]))
        self.frame_jacobian(self.kernel_y(y, self.nq), s_map, j_s)
        return j_s


def generate_actuator_dynamics(
    model: pin.Model,
    velocity_pattern: np.ndarray | None = None,
    bias_pattern: np.ndarray | None = None,
    *,
    nu: int = 3,
    frame: str | int | None = None,
    directory: str | Path | None = None,
    moving_root: bool = False,
    root_slot: int = 0,
    constants_at: int | None = None,
) -> GeneratedDynamics:
    """Generate, write and import constant-folded kernels for one model (about 6× faster than the generic ones).

    The generic kernels' algorithms (local-frame kinematics, RNEA, CRBA, then the
    projection) are traced once with the model's structure and numbers folded in; the
    result is a module of straight-line ``@njit(cache=True)`` code, named after the hash of
    its source, so a later process reuses both the file and numba's cache. Pinocchio
    remains the reference: ``tests/test_fast.py`` checks the generated kernels
    against it like the generic ones.

    With ``constants_at`` the numbers are not folded in but read at run time from
    ``y[constants_at:]`` (the layout of :func:`wristdyn.model.trace.model_constants`),
    all but the exact 0s and ±1s, which carry the sparsity. Models that differ only in
    their numbers (a design changed in its lengths, masses or bores) then share one
    source, so one compilation: a new geometry costs a trace (milliseconds), not a
    compile (seconds), for the same speed.

    Args:
        model: The Pinocchio model (joints from :data:`SUPPORTED_JOINTS`).
        velocity_pattern: (nv, nu) bool, the structurally non-zero entries of S
            (default: all, i.e. a dense S); zeros let the projection skip work.
        bias_pattern: (nv,) bool, the structurally non-zero entries of Ṡ·ṡ (default: all).
        nu: Number of actuator coordinates when ``velocity_pattern`` is None.
        frame: Frame (name or id) for the J·S kernel; None for none.
        directory: Where to write the module (default: ``$WRISTDYN_GENERATED_DIR``, else
            ``$XDG_CACHE_HOME/wristdyn/generated`` (``~/.cache/...``), else the temp directory).
        moving_root: Generate the moving-root variant of ``dynamics``: the root's spatial
            velocity v0 and acceleration a0 − g (gravity folded in, in the root's axes:
            ``model.gravity`` is not used) are inputs read from y past the configuration, the
            root's own body (``model.inertias[0]``) moves with it, and the kernel also writes
            the spatial force the root exerts on the tree at s̈ = 0, M_bw·S and the kinetic
            energy in the world (layout: ``compiled_dynamics.ROOT_*``; y then holds
            ``nq + root_tail_length(nu)`` entries). The function type is the fixed-root one's.
        root_slot: The output slot (0 … ROOT_SLOTS − 1) the moving-root variant writes, so that
            two kernels (the tree and a unit payload) can share one y.
        constants_at: None to fold the model's numbers in; else where they start in y, at or
            past ``nq`` (past ``nq + root_tail_length(nu)`` for the moving-root variant), their
            values being the returned :attr:`GeneratedDynamics.constants`.

    Returns:
        The kernels; they compile on first call (seconds) or load from numba's cache.

    Raises:
        ModelError: If a joint type is unsupported.
        UnknownNameError: If the frame is unknown.
        InputShapeError: If a pattern has the wrong shape.
        UsageError: If root_slot is not a slot, or constants_at overlaps the configuration or root block.
    """
    if moving_root and not 0 <= int(root_slot) < ROOT_SLOTS:
        raise UsageError("root_slot", root_slot, f"an output slot in 0..{ROOT_SLOTS - 1}")
    cm = compile_model(model)
    pattern = np.ones((cm.nv, nu), dtype=bool) if velocity_pattern is None else np.asarray(velocity_pattern, bool)
    if pattern.ndim != 2 or pattern.shape[0] != cm.nv:
        raise InputShapeError("velocity_pattern", pattern.shape, f"({cm.nv}, nu)")
    if constants_at is not None:
        first = cm.nq + (python_function(root_tail_length)(pattern.shape[1]) if moving_root else 0)
        if int(constants_at) < first:
            raise UsageError("constants_at", constants_at, f"an index of y at or past {first}")
    bias = np.ones(cm.nv, dtype=bool) if bias_pattern is None else np.asarray(bias_pattern, dtype=bool)
    if bias.shape != (cm.nv,):
        raise InputShapeError("bias_pattern", bias.shape, f"({cm.nv},)")
    fid: int | None = None
    if frame is not None:
        if isinstance(frame, str):
            if not model.existFrame(frame):
                raise UnknownNameError("frame", frame, "the model has no frame of that name")
            fid = int(model.getFrameId(frame))
        elif 0 <= int(frame) < cm.nframes:
            fid = int(frame)
        else:
            raise UnknownNameError("frame", frame, f"frame ids are 0..{cm.nframes - 1}")
    slot = int(root_slot) if moving_root else None
    at = None if constants_at is None else int(constants_at)
    constants = model_constants(cm, fid)
    key = _structure_key(cm, (pattern, bias), (fid, slot, at), constants, directory)
    found = _BY_STRUCTURE.get(key)
    if found is None:
        source, operations = _generated_source(cm, pattern, bias, fid, slot, at, constants)
        module, path = _load_generated(source, directory)
        found = _BY_STRUCTURE[key] = (module, path, operations)
    module, path, operations = found
    return GeneratedDynamics(
        dynamics=module.dynamics,
        frame_jacobian=getattr(module, "frame_jacobian", None),
        frame=fid,
        velocity_pattern=pattern.copy(),
        bias_pattern=bias.copy(),
        operations=operations,
        source_path=path,
        nq=cm.nq,
        root_slot=slot,
        constants_at=at,
        constants=None if at is None else constants,
    )


_BY_STRUCTURE: dict[bytes, tuple[ModuleType, Path, int]] = {}
"""Generated modules by :func:`_structure_key`: a model of a structure seen before costs no trace."""


def _structure_key(
    cm: CompiledModel,
    patterns: tuple[np.ndarray, np.ndarray],
    where: tuple[int | None, int | None, int | None],
    constants: np.ndarray,
    directory: str | Path | None,
) -> bytes:
    """What the generated source is a function of: the tree, patterns, frame, root slot, ``constants_at``, numbers.

    Of the numbers, with run-time constants only which entries are 0 or ±1 (and which of them) count; folded,
    all of them.
    """
    frame, slot, at = where
    structural = np.where(folded(constants), constants, np.nan) if at is not None else constants
    parts = [
        repr((cm.njoints, cm.nq, cm.nv, frame, slot, at, None if directory is None else str(directory))).encode(),
        *(np.ascontiguousarray(a).tobytes() for a in (cm.parent, cm.kind, cm.idx_q, cm.idx_v, cm.axis)),
        *(np.ascontiguousarray(a).tobytes() + repr(a.shape).encode() for a in patterns),
        b"" if frame is None else np.ascontiguousarray(cm.frame_parent[frame]).tobytes(),
        structural.tobytes(),
    ]
    return b"|".join(parts)


_ARRAY_1D = numba.types.Array(numba.types.float64, 1, "C")
_ARRAY_2D = numba.types.Array(numba.types.float64, 2, "C")
GENERATED_DYNAMICS_TYPE = numba.types.FunctionType(
    numba.types.void(_ARRAY_1D, _ARRAY_2D, _ARRAY_1D, _ARRAY_1D, _ARRAY_2D, _ARRAY_1D)
)
"""numba type of :attr:`GeneratedDynamics.dynamics` ``(y, big_s, a_bias, sd, m_s, b_s)``.

Declare it in the explicit signature of an ``@njit(sig, cache=True)`` caller and pass
the kernel as an argument: the caller then compiles once for every model, stays in
numba's on-disk cache, and calls the kernel through a pointer (no measurable cost).
Without an explicit signature numba specialises the caller on the kernel object
itself, which is not cacheable across processes. All arrays C-contiguous float64.
"""
GENERATED_FRAME_JACOBIAN_TYPE = numba.types.FunctionType(numba.types.void(_ARRAY_1D, _ARRAY_2D, _ARRAY_2D))
"""numba type of :attr:`GeneratedDynamics.frame_jacobian` ``(y, big_s, j_s)``, see :data:`GENERATED_DYNAMICS_TYPE`."""


@njit
def _generated_loop(
    kernel: Callable[..., None],
    y: np.ndarray,
    big_s: np.ndarray,
    a_bias: np.ndarray,
    sd: np.ndarray,
    m_s: np.ndarray,
    b_s: np.ndarray,
    n: int,
) -> float:
    """Benchmark: n calls of a generated kernel from compiled code (specialised on the kernel, so not cached)."""
    total = 0.0
    for k in range(n):
        y[0] += 1e-9 if k % 2 == 0 else -1e-9
        kernel(y, big_s, a_bias, sd, m_s, b_s)
        total += m_s[0, 0] + b_s[0]
    return total


def benchmark(
    model: pin.Model,
    y: np.ndarray,
    big_s: np.ndarray,
    a_bias: np.ndarray,
    sd: np.ndarray,
    *,
    repeat: int = 20000,
    loop: int = 100000,
) -> dict[str, float]:
    """Per-call times [s] of the kernels and of Pinocchio's equivalents, for reports (not for asserts).

    Args:
        model: Pinocchio model.
        y: Configuration (nq,).
        big_s: Velocity map (nv, nu).
        a_bias: Bias acceleration Ṡ·ṡ (nv,).
        sd: Actuator rates (nu,).
        repeat: Calls per Python-level timing (best of 5 rounds).
        loop: Calls in the compiled loop.

    Returns:
        Seconds per call by case: ``numba_*`` a kernel called from Python through
        numba's dispatcher, ``wrapper_*`` through :class:`FastDynamics`, ``pin_*``
        Pinocchio from Python (``pin_actuator_projection``: crba, symmetrise, rnea and
        the two projections, as ``Plant.mechanics``), ``njit_loop_*`` the kernel called
        ``loop`` times from compiled code, ``*generated*`` the kernel of
        :func:`generate_actuator_dynamics` (S's and Ṡ·ṡ's non-zeros as patterns);
        ``warmup`` and ``generated_warmup`` are the first calls' times [s]
        (compilation on a cold cache, loading on a warm one).
    """
    fd = FastDynamics(model)
    times = {"warmup": fd.warmup()}
    cm, data = fd.compiled, fd.data
    pdata = model.createData()
    y = np.ascontiguousarray(y, dtype=float)
    big_s = np.ascontiguousarray(big_s, dtype=float)
    a_bias = np.ascontiguousarray(a_bias, dtype=float)
    sd = np.ascontiguousarray(sd, dtype=float)
    v = big_s @ sd
    nu = big_s.shape[1]
    m_s, b_s = np.zeros((nu, nu)), np.zeros(nu)
    lower = np.tril_indices(model.nv, -1)

    def pin_projection() -> None:
        m_y = pin.crba(model, pdata, y)
        m_y[lower] = m_y.T[lower]
        b_y = pin.rnea(model, pdata, y, big_s @ sd, a_bias)
        _ = big_s.T @ m_y @ big_s, big_s.T @ b_y

    cases: dict[str, Callable[[], Any]] = {
        "numba_crba": lambda: crba(cm, data, y),
        "numba_rnea": lambda: rnea(cm, data, y, v, a_bias),
        "numba_actuator_space_dynamics": lambda: actuator_space_dynamics(cm, data, y, big_s, a_bias, sd, m_s, b_s),
        "wrapper_mass_matrix": lambda: fd.mass_matrix(y),
        "wrapper_rnea": lambda: fd.rnea(y, v, a_bias),
        "wrapper_actuator_space_dynamics": lambda: fd.actuator_space_dynamics(y, big_s, a_bias, sd),
        "pin_crba": lambda: pin.crba(model, pdata, y),
        "pin_rnea": lambda: pin.rnea(model, pdata, y, v, a_bias),
        "pin_actuator_projection": pin_projection,
    }
    start = time.perf_counter()
    gen = generate_actuator_dynamics(model, big_s != 0.0, a_bias != 0.0)
    gen.dynamics(y, big_s, a_bias, sd, m_s, b_s)
    times["generated_warmup"] = time.perf_counter() - start
    cases["generated_dynamics"] = lambda: gen.dynamics(y, big_s, a_bias, sd, m_s, b_s)
    rounds = 5
    for name, fn in cases.items():
        fn()
        best = math.inf
        for _ in range(rounds):
            start = time.perf_counter()
            for _ in range(max(1, repeat // rounds)):
                fn()
            best = min(best, (time.perf_counter() - start) / max(1, repeat // rounds))
        times[name] = best
    loops: dict[str, Callable[[int], Any]] = {
        "njit_loop_actuator_space_dynamics": lambda n: actuator_dynamics_loop(
            cm, data, y_loop, big_s, a_bias, sd, m_s, b_s, n
        ),
        "njit_loop_generated_dynamics": lambda n: _generated_loop(gen.dynamics, y_loop, big_s, a_bias, sd, m_s, b_s, n),
    }
    for name, run in loops.items():
        y_loop = y.copy()
        run(1)  # compile or load
        best = math.inf
        for _ in range(rounds):
            start = time.perf_counter()
            run(loop)
            best = min(best, (time.perf_counter() - start) / loop)
        times[name] = best
    return times


def _main() -> None:  # pragma: no cover - manual benchmark
    import wristdyn

    wrist = wristdyn.load().with_payload(7.0)
    cb = wrist.cylinder_bodies
    if cb is None:
        raise ModelError("wrist.cylinder_bodies", None, "the shipped URDF's cylinder bodies")
    s = np.array([0.3 * wrist.linkage.pitch.stroke_max, 0.6 * wrist.linkage.swing.stroke_max, 0.7])
    sd = np.array([0.03, -0.05, 0.8])
    y, big_s, second = cb.coordinates(s)
    col = cb.column_of_velocity
    from wristdyn.model import codegen

    for name, seconds in codegen.benchmark(cb.model, y, big_s, second * sd[col] * sd[col], sd).items():
        print(f"{name:36s} {seconds * 1e6:12.3f} us")


if __name__ == "__main__":  # pragma: no cover
    _main()


__all__ = [
    "GENERATED_DYNAMICS_TYPE",
    "GENERATED_FRAME_JACOBIAN_TYPE",
    "GeneratedDynamics",
    "benchmark",
    "generate_actuator_dynamics",
]

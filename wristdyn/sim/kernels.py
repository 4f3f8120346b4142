"""The generated kernels of a wrist for the compiled engine (one set per unloaded wrist, shared by its payloads)."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from ..design.geometry import JOINT_NAMES
from ..errors import ModelError
from ..model import compiled_dynamics as fast
from ..model.codegen import GENERATED_DYNAMICS_TYPE, GENERATED_FRAME_JACOBIAN_TYPE, generate_actuator_dynamics
from .packing import AC_BARREL_V, AC_KIND, AC_V, KIND_CONTINUOUS, KIND_LINKAGE, N_ACTUATOR_INTS

if TYPE_CHECKING:
    from ..model.wrist import Wrist


# --- Python side: kernels, packing ------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class _Kernels:
    """Generated kernels of one unloaded wrist (shared by every CompiledPlant of that wrist)."""

    dynamics: Callable[..., None]
    payload_dynamics: Callable[..., None]
    frame_jacobian: Callable[..., None]
    model: fast.CompiledModel
    ints: np.ndarray


_KERNELS: dict[bytes, _Kernels] = {}
_BY_WRIST: dict[int, tuple[Wrist, _Kernels]] = {}
"""id(wrist) → (wrist, its kernels): a wrist seen before costs no compile_model (the entry keeps it alive)."""


def _model_key(cm: fast.CompiledModel) -> bytes:
    """A byte string identifying a compiled model (every array and size)."""
    parts = []
    for value in cm:
        parts.append(np.asarray(value).tobytes() + str(np.asarray(value).shape).encode())
    return b"|".join(parts)


def _unit_payload_model(model: pin.Model, tool_frame: int) -> pin.Model:
    """The same tree with every body, armature included, massless except a 1 kg point mass at the tool point.

    The root's own body (the universe's inertia, which only a moving root feels) is massless too.
    """
    unit = pin.Model(model)
    for i in range(unit.njoints):
        unit.inertias[i] = pin.Inertia.Zero()
    unit.armature = np.zeros(unit.nv)
    tool = unit.frames[tool_frame]
    unit.appendBodyToJoint(tool.parentJoint, pin.Inertia(1.0, np.zeros(3), np.zeros((3, 3))), tool.placement)
    return unit


def _mechanical_model(wrist: Wrist) -> pin.Model:
    """The tree the mechanics runs on: the augmented one with the cylinders' bodies, else the wrist's own."""
    cb = wrist.cylinder_bodies
    return cb.model if cb is not None else wrist.model


def _actuator_ints(wrist: Wrist, model: pin.Model) -> tuple[list[int], np.ndarray]:
    """The actuator blocks of the int row (N_ACTUATOR_INTS each) and the column of S of each velocity.

    The wrist's actuators: the pitch and swing cylinders through their linkages (linkage
    blocks 0 and 1; with cylinder bodies, their barrel and rod joints) and the roll motor
    on its continuous joint.
    """
    cb = wrist.cylinder_bodies
    bodies = {joint.name: joint for joint in cb.joints} if cb is not None else {}
    blocks: list[int] = []
    for k, name in enumerate(JOINT_NAMES):
        joint = model.joints[model.getJointId(name)]
        kind = KIND_LINKAGE if k < 2 else KIND_CONTINUOUS
        if kind == KIND_CONTINUOUS and joint.nq != 2:  # pragma: no cover - the URDF check enforces it
            raise ModelError(f"{name} joint nq", joint.nq, "2 (a continuous joint: cos, sin)")
        barrel_q = barrel_v = rod_v = -1
        body = bodies.get(name)
        if body is not None:
            barrel, rod = model.joints[body.barrel_joint], model.joints[body.rod_joint]
            barrel_q, barrel_v, rod_v = int(barrel.idx_q), int(barrel.idx_v), int(rod.idx_v)
            if int(rod.idx_q) != barrel_q + 1:
                raise ModelError(f"{name} cylinder rod idx_q", int(rod.idx_q), "the barrel's idx_q + 1")
        linkage = k if kind == KIND_LINKAGE else -1
        blocks += [kind, int(joint.idx_q), int(joint.idx_v), linkage, barrel_q, barrel_v, rod_v]
    col = np.asarray(cb.column_of_velocity, dtype=np.int64) if cb is not None else np.arange(model.nv, dtype=np.int64)
    return blocks, col


def _patterns(blocks: list[int], col: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The non-zeros of S (nv, n) and of Ṡ·ṡ (nv,) the kernels are generated for (each velocity in its column)."""
    nv = len(col)
    pattern = np.zeros((nv, n), dtype=bool)
    pattern[np.arange(nv), col] = True
    bias = np.zeros(nv, dtype=bool)
    for k in range(n):
        b = k * N_ACTUATOR_INTS
        if blocks[b + AC_KIND] == KIND_LINKAGE:
            bias[blocks[b + AC_V]] = True
            if blocks[b + AC_BARREL_V] >= 0:
                bias[blocks[b + AC_BARREL_V]] = True
    return pattern, bias


def _kernels(wrist: Wrist) -> _Kernels:
    """Generate (or reuse) the kernels of a wrist's mechanical model (augmented if it has cylinder bodies), unloaded."""
    seen = _BY_WRIST.get(id(wrist))
    if seen is not None and seen[0] is wrist:
        return seen[1]
    model = _mechanical_model(wrist)
    cm = fast.compile_model(model)
    key = _model_key(cm)
    found = _KERNELS.get(key)
    if found is not None:
        _remember(wrist, found)
        return found
    nv = model.nv
    blocks, col = _actuator_ints(wrist, model)
    n = len(JOINT_NAMES)
    pattern, bias = _patterns(blocks, col, n)
    tool_frame = int(model.getFrameId("tool"))
    gen = generate_actuator_dynamics(model, pattern, bias, frame=tool_frame)
    unit = generate_actuator_dynamics(_unit_payload_model(model, tool_frame), pattern, bias)
    if gen.frame_jacobian is None:  # pragma: no cover - asked for above
        raise ModelError("tool frame", tool_frame, "a frame the Jacobian kernel is generated for")
    ints = np.array([model.nq, nv, tool_frame, n, *blocks, *col.tolist()], dtype=np.int64)
    kernels = _Kernels(gen.dynamics, unit.dynamics, gen.frame_jacobian, cm, ints)
    # Compile (or load from the cache) each kernel for the function type the entry points take it as,
    # here rather than inside the first run's call, where numba would do it while converting it.
    for kernel, kernel_type in (
        (kernels.dynamics, GENERATED_DYNAMICS_TYPE),
        (kernels.payload_dynamics, GENERATED_DYNAMICS_TYPE),
        (kernels.frame_jacobian, GENERATED_FRAME_JACOBIAN_TYPE),
    ):
        compile_for = getattr(kernel, "compile", None)  # None under NUMBA_DISABLE_JIT=1 (plain functions)
        if compile_for is not None:
            compile_for(kernel_type.signature)
    _KERNELS[key] = kernels
    _remember(wrist, kernels)
    return kernels


_MOVING_ROOT: dict[bytes, _Kernels] = {}


def _moving_root_kernels(wrist: Wrist) -> _Kernels:
    """The kernels of a wrist on a moving root: its :func:`_kernels` with the moving-root ``dynamics`` variants.

    The tree's kernel writes output slot 0, the unit payload's slot 1 (``compiled_dynamics.ROOT_*``); the frame
    Jacobian, the model and the int row are the fixed root's. Generated on first use of a wrist on a carrier.
    """
    fixed = _kernels(wrist)
    key = _model_key(fixed.model)
    found = _MOVING_ROOT.get(key)
    if found is not None:
        return found
    model = _mechanical_model(wrist)
    blocks, col = _actuator_ints(wrist, model)
    pattern, bias = _patterns(blocks, col, len(JOINT_NAMES))
    tool_frame = int(model.getFrameId("tool"))
    gen = generate_actuator_dynamics(model, pattern, bias, moving_root=True, root_slot=0)
    unit = generate_actuator_dynamics(
        _unit_payload_model(model, tool_frame), pattern, bias, moving_root=True, root_slot=1
    )
    kernels = dataclasses.replace(fixed, dynamics=gen.dynamics, payload_dynamics=unit.dynamics)
    for kernel in (kernels.dynamics, kernels.payload_dynamics):
        compile_for = getattr(kernel, "compile", None)  # None under NUMBA_DISABLE_JIT=1
        if compile_for is not None:
            compile_for(GENERATED_DYNAMICS_TYPE.signature)
    _MOVING_ROOT[key] = kernels
    return kernels


def _remember(wrist: Wrist, kernels: _Kernels) -> None:
    if len(_BY_WRIST) >= 64:
        _BY_WRIST.pop(next(iter(_BY_WRIST)))
    _BY_WRIST[id(wrist)] = (wrist, kernels)


def _payload_between(loaded: Wrist, unloaded: Wrist) -> float | None:
    """The point mass at the tool point that turns ``unloaded`` into ``loaded`` (None if that is not what differs)."""
    if loaded is unloaded:
        return 0.0
    if (loaded.cylinder_bodies is None) != (unloaded.cylinder_bodies is None) or loaded.linkage != unloaded.linkage:
        return None
    lm, um = _mechanical_model(loaded), _mechanical_model(unloaded)
    if lm.njoints != um.njoints or lm.nframes != um.nframes:
        return None
    a, b = fast.compile_model(lm), _kernels(unloaded).model
    tool = int(um.frames[um.getFrameId("tool")].parentJoint)
    for name, la, ua in zip(a._fields, a, b, strict=True):
        la, ua = np.asarray(la), np.asarray(ua)
        if name == "inertia":
            la, ua = np.delete(la, tool, axis=0), np.delete(ua, tool, axis=0)
        if la.shape != ua.shape or not np.array_equal(la, ua):
            return None
    mass = float(lm.inertias[tool].mass - um.inertias[tool].mass)
    if not (math.isfinite(mass) and mass >= 0.0):
        return None
    placement = um.frames[um.getFrameId("tool")].placement
    expected = (
        um.inertias[tool] + placement.act(pin.Inertia(mass, np.zeros(3), np.zeros((3, 3))))
    ).toDynamicParameters()
    actual = lm.inertias[tool].toDynamicParameters()
    scale = max(1.0, float(np.max(np.abs(actual))))
    return mass if np.allclose(actual, expected, rtol=1e-12, atol=1e-13 * scale) else None

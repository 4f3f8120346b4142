"""The generated kernels of a mechanism for the compiled engine (one set per unloaded model, shared by its payloads).

A :class:`~wristdyn.model.mechanism.Mechanism` (the wrist's: :func:`~wristdyn.model.mechanism.wrist_mechanism`)
gives the tree, the tool frame and the actuators; its int row (:func:`wristdyn.sim.packing.pack_ints`) is made here.

The kernels read the model's numbers at run time (``generate_actuator_dynamics(..., constants_at=...)``): the tree's
and the unit payload's :func:`~wristdyn.model.trace.model_constants` follow each other in the kernels' ``y``, past
the configuration and the moving-root block, copied there once per run from the end of the float row
(:meth:`_Kernels.plant_row`). So two designs that differ in their lengths, masses or bores share one compiled
kernel (a new geometry costs a trace of milliseconds, not a compile of seconds); only a new structure (other
joints, or a number that becomes exactly 0 or ±1) compiles.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from .._cache import python_function
from .._memo import IdentityMemo
from ..errors import ModelError
from ..model import compiled_dynamics as fast
from ..model.codegen import GENERATED_DYNAMICS_TYPE, GENERATED_FRAME_JACOBIAN_TYPE, generate_actuator_dynamics
from ..model.mechanism import Mechanism, wrist_mechanism
from ..model.trace import constants_length
from .packing import KIND_CONTINUOUS, KIND_LINKAGE, pack_ints

if TYPE_CHECKING:
    from ..model.wrist import Wrist


# --- Python side: kernels, packing ------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class _Kernels:
    """Generated kernels of one unloaded mechanism (shared by every CompiledPlant of that model)."""

    dynamics: Callable[..., None]
    payload_dynamics: Callable[..., None]
    frame_jacobian: Callable[..., None]
    model: fast.CompiledModel
    ints: np.ndarray
    constants: np.ndarray
    """The model numbers the kernels read (the tree's, then the unit payload's), the float row's tail."""

    def plant_row(self, row: np.ndarray) -> np.ndarray:
        """A packed plant row (:func:`~wristdyn.sim.packing.pack_mechanism`) with the kernels' numbers appended."""
        return np.concatenate([row, self.constants])


_KERNELS: dict[bytes, _Kernels] = {}
"""Kernels by model value (:func:`_model_key`): an equal model built again reuses them (at most KERNELS_KEPT)."""
KERNELS_KEPT = 256
"""Models whose kernels each of the two stores keeps (a long geometry sweep drops the oldest: they cost no compile)."""


def _keep(store: dict[bytes, _Kernels], key: bytes, kernels: _Kernels) -> None:
    """store[key] = kernels, dropping the oldest entry beyond :data:`KERNELS_KEPT`."""
    store.pop(key, None)
    if len(store) >= KERNELS_KEPT:
        store.pop(next(iter(store)))
    store[key] = kernels


_BY_WRIST: IdentityMemo[_Kernels] = IdentityMemo()
"""A wrist's or mechanism's kernels, by identity: one seen before costs no compile_model."""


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


def _actuator_ints(mechanism: Mechanism, model: pin.Model) -> tuple[list[tuple[int, ...]], np.ndarray]:
    """Per actuator (kind, q, v, barrel q, barrel v, rod v) for ``packing.pack_ints``; the column of S per velocity.

    A cylinder drives its joint through its linkage (with a cylinder body, also its barrel and
    rod joints), a motor its continuous joint.
    """
    blocks: list[tuple[int, ...]] = []
    for actuator in mechanism.actuators:
        joint = model.joints[model.getJointId(actuator.joint)]
        kind = KIND_CONTINUOUS if actuator.linkage is None else KIND_LINKAGE
        barrel_q = barrel_v = rod_v = -1
        body = actuator.body
        if body is not None:
            barrel, rod = model.joints[body.barrel_joint], model.joints[body.rod_joint]
            barrel_q, barrel_v, rod_v = int(barrel.idx_q), int(barrel.idx_v), int(rod.idx_v)
            if int(rod.idx_q) != barrel_q + 1:
                raise ModelError(f"{actuator.name} cylinder rod idx_q", int(rod.idx_q), "the barrel's idx_q + 1")
        blocks.append((kind, int(joint.idx_q), int(joint.idx_v), barrel_q, barrel_v, rod_v))
    if mechanism.column_of_velocity is not None:
        col = np.asarray(mechanism.column_of_velocity, dtype=np.int64)
    else:
        col = np.zeros(model.nv, dtype=np.int64)
        driven = np.zeros(model.nv, dtype=bool)
        for k, block in enumerate(blocks):
            col[block[2]] = k
            driven[block[2]] = True
        if not np.all(driven):
            raise ModelError("velocities", int(np.count_nonzero(~driven)), "every velocity driven by an actuator")
    return blocks, col


def _patterns(blocks: list[tuple[int, ...]], col: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The non-zeros of S (nv, n) and of Ṡ·ṡ (nv,) the kernels are generated for (each velocity in its column)."""
    nv = len(col)
    pattern = np.zeros((nv, n), dtype=bool)
    pattern[np.arange(nv), col] = True
    bias = np.zeros(nv, dtype=bool)
    for kind, _, iv, _, barrel_v, _ in blocks:
        if kind == KIND_LINKAGE:
            bias[iv] = True
            if barrel_v >= 0:
                bias[barrel_v] = True
    return pattern, bias


def _constants_at(model: pin.Model, n: int) -> int:
    """Where the kernels' model numbers start in their y: past the configuration and the moving-root block."""
    return int(model.nq) + python_function(fast.root_tail_length)(n)


def _mechanism_of(source: Wrist | Mechanism) -> Mechanism:
    """A mechanism itself, or a wrist's (:func:`~wristdyn.model.mechanism.wrist_mechanism`: only its mechanics read)."""
    if isinstance(source, Mechanism):
        return source
    from ..hydraulics.system import default_hydraulics

    return wrist_mechanism(source, default_hydraulics())


def _kernels(source: Wrist | Mechanism) -> _Kernels:
    """Generate (or reuse) the kernels of a mechanism's model (a wrist's: augmented with cylinder bodies), unloaded.

    Args:
        source: A mechanism, or a wrist (its :func:`~wristdyn.model.mechanism.wrist_mechanism`: the kernels
            read only its mechanics, not its circuit).
    """
    return _BY_WRIST.remembered((source,), lambda: _generated_kernels(source))


def _generated_kernels(source: Wrist | Mechanism) -> _Kernels:
    """:func:`_kernels` computed: the kernels of an equal model reused, else generated and compiled."""
    mechanism = _mechanism_of(source)
    model = mechanism.model
    tool_frame = int(model.getFrameId(mechanism.tool_frame))
    blocks, col = _actuator_ints(mechanism, model)
    cm = fast.compile_model(model)
    length = constants_length(cm.njoints, cm.nv)
    ints = pack_ints((model.nq, model.nv, tool_frame), blocks, mechanism.motors, col, 2 * length)
    key = _model_key(cm) + b"|" + ints.tobytes()
    found = _KERNELS.get(key)
    if found is not None:
        return found
    pattern, bias = _patterns(blocks, col, mechanism.n)
    at = _constants_at(model, mechanism.n)
    gen = generate_actuator_dynamics(model, pattern, bias, frame=tool_frame, constants_at=at)
    unit_model = _unit_payload_model(model, tool_frame)
    unit = generate_actuator_dynamics(unit_model, pattern, bias, constants_at=at + length)
    if gen.frame_jacobian is None or gen.constants is None or unit.constants is None:  # pragma: no cover - asked for
        raise ModelError("tool frame", tool_frame, "a frame the Jacobian kernel is generated for")
    constants = np.concatenate([gen.constants, unit.constants])
    kernels = _Kernels(gen.dynamics, unit.dynamics, gen.frame_jacobian, cm, ints, constants)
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
    _keep(_KERNELS, key, kernels)
    return kernels


_MOVING_ROOT: dict[bytes, _Kernels] = {}


def _moving_root_kernels(source: Wrist | Mechanism) -> _Kernels:
    """The kernels of a mechanism on a moving root: its :func:`_kernels` with the moving-root ``dynamics`` variants.

    The tree's kernel writes output slot 0, the unit payload's slot 1 (``compiled_dynamics.ROOT_*``); the frame
    Jacobian, the model and the int row are the fixed root's. Generated on first use of a mechanism on a carrier.
    """
    fixed = _kernels(source)
    key = _model_key(fixed.model) + b"|" + fixed.ints.tobytes()
    found = _MOVING_ROOT.get(key)
    if found is not None:
        return found
    mechanism = _mechanism_of(source)
    model = mechanism.model
    blocks, col = _actuator_ints(mechanism, model)
    pattern, bias = _patterns(blocks, col, mechanism.n)
    tool_frame = int(model.getFrameId(mechanism.tool_frame))
    at = _constants_at(model, mechanism.n)
    gen = generate_actuator_dynamics(model, pattern, bias, moving_root=True, root_slot=0, constants_at=at)
    unit_model = _unit_payload_model(model, tool_frame)
    at_unit = at + constants_length(fixed.model.njoints, fixed.model.nv)
    unit = generate_actuator_dynamics(unit_model, pattern, bias, moving_root=True, root_slot=1, constants_at=at_unit)
    kernels = dataclasses.replace(fixed, dynamics=gen.dynamics, payload_dynamics=unit.dynamics)
    for kernel in (kernels.dynamics, kernels.payload_dynamics):
        compile_for = getattr(kernel, "compile", None)  # None under NUMBA_DISABLE_JIT=1
        if compile_for is not None:
            compile_for(GENERATED_DYNAMICS_TYPE.signature)
    _keep(_MOVING_ROOT, key, kernels)
    return kernels


_PAYLOADS: IdentityMemo[float | None] = IdentityMemo()
""":func:`_payload_between` per (loaded, unloaded) pair of wrists."""


def _payload_between(loaded: Wrist, unloaded: Wrist) -> float | None:
    """The point mass at the tool point that turns ``unloaded`` into ``loaded`` (None if that is not what differs).

    Remembered per pair of wrists (as the kernels are per wrist): simulate() asks it of the same pair at every run.
    """
    if loaded is unloaded:
        return 0.0
    origin = loaded.payload_origin
    if origin is not None and origin[0] is unloaded:  # made by unloaded.with_payload(m): m itself
        return origin[1]
    return _PAYLOADS.remembered((loaded, unloaded), lambda: _compare_payload(loaded, unloaded))


def _compare_payload(loaded: Wrist, unloaded: Wrist) -> float | None:
    """:func:`_payload_between` computed: the models compared field by field, the tool body's extra mass a point."""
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

"""Traced scalars for the kernel generator, and the numbers of a model as a traced kernel reads them.

:class:`Tracer` records arithmetic on :class:`Sym` values as lines of Python, folding
every operation whose operands are numbers (and the products by 0 and ±1). The model's
numbers come from a :class:`ConstantReader`: folded in as numbers (one kernel per model),
or read at run time from the kernel's ``y`` argument past ``at``, in the layout of
:func:`model_constants`, except the exact 0s and ±1s, which stay folded (one kernel per
*structure*: every model with the same joints, patterns and exact 0s and ±1s shares its
source, hence its compilation).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .compiled_dynamics import CompiledModel


class Sym:
    """A traced scalar: a local variable of the generated function."""

    __slots__ = ("name", "tracer")

    def __init__(self, tracer: Tracer, name: str) -> None:
        self.tracer = tracer
        self.name = name

    def __add__(self, other: Value) -> Value:
        return self.tracer.add(self, other)

    def __radd__(self, other: Value) -> Value:
        return self.tracer.add(other, self)

    def __sub__(self, other: Value) -> Value:
        return self.tracer.sub(self, other)

    def __rsub__(self, other: Value) -> Value:
        return self.tracer.sub(other, self)

    def __mul__(self, other: Value) -> Value:
        return self.tracer.mul(self, other)

    def __rmul__(self, other: Value) -> Value:
        return self.tracer.mul(other, self)

    def __neg__(self) -> Value:
        return self.tracer.emit(f"-{self.name}")


Value = float | Sym
Vec = list[Value]
Mat = list[list[Value]]


def text(x: Value) -> str:
    """The Python text of a traced value: its variable, or the number's repr."""
    return repr(float(x)) if isinstance(x, float) else x.name


class Tracer:
    """Records the operations on traced scalars as lines of Python, folding constants."""

    def __init__(self) -> None:
        self.lines: list[str] = []
        self.operations = 0

    def emit(self, expr: str, operations: int = 1) -> Sym:
        """A new local variable ``t<k> = expr``, counting ``operations`` arithmetic operations."""
        sym = Sym(self, f"t{len(self.lines)}")
        self.lines.append(f"    {sym.name} = {expr}")
        self.operations += operations
        return sym

    def add(self, a: Value, b: Value) -> Value:
        """The sum a + b, folded when both are numbers or one is 0."""
        if isinstance(a, float) and isinstance(b, float):
            return a + b
        if isinstance(a, float) and a == 0.0:
            return b
        if isinstance(b, float) and b == 0.0:
            return a
        return self.emit(f"{text(a)} + {text(b)}")

    def sub(self, a: Value, b: Value) -> Value:
        """The difference a − b, folded when both are numbers or one is 0."""
        if isinstance(a, float) and isinstance(b, float):
            return a - b
        if isinstance(b, float) and b == 0.0:
            return a
        if isinstance(a, float) and a == 0.0:
            return self.emit(f"-{text(b)}")
        return self.emit(f"{text(a)} - {text(b)}")

    def mul(self, a: Value, b: Value) -> Value:
        """The product a · b, folded when both are numbers or one is 0 or ±1."""
        if isinstance(a, float) and isinstance(b, float):
            return a * b
        sym, other = (a, b) if isinstance(a, Sym) else (b, a)
        assert isinstance(sym, Sym)
        if isinstance(other, float):
            if other == 0.0:
                return 0.0
            if other == 1.0:
                return sym
            if other == -1.0:
                return self.emit(f"-{sym.name}")
        return self.emit(f"{text(a)} * {text(b)}")


def dot(a: Sequence[Value], b: Sequence[Value]) -> Value:
    """The dot product a · b."""
    total: Value = 0.0
    for x, y in zip(a, b, strict=True):
        total = total + x * y
    return total


def vcross(a: Vec, b: Vec) -> Vec:
    """The cross product a × b (3-vectors)."""
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def vadd(*vs: Vec) -> Vec:
    """The sum of vectors."""
    out = list(vs[0])
    for v in vs[1:]:
        out = [x + y for x, y in zip(out, v, strict=True)]
    return out


def vsub(a: Vec, b: Vec) -> Vec:
    """The difference of two vectors."""
    return [x - y for x, y in zip(a, b, strict=True)]


def vscale(a: Vec, s: Value) -> Vec:
    """The vector a times a scalar."""
    return [x * s for x in a]


def mv(m: Mat, x: Vec) -> Vec:
    """The product of a matrix and a vector."""
    return [dot(row, x) for row in m]


def mtv(m: Mat, x: Vec) -> Vec:
    """The transpose of a 3 × 3 matrix times a vector."""
    return [dot([m[0][c], m[1][c], m[2][c]], x) for c in range(3)]


def mm(a: Mat, b: Mat) -> Mat:
    """The product of two 3 × 3 matrices."""
    return [[dot(a[r], [b[0][c], b[1][c], b[2][c]]) for c in range(3)] for r in range(3)]


# --- the numbers of a model ---------------------------------------------------------------
PLACEMENT_SIZE = 12
"""Per joint: the rotation of its placement in its parent (row-major), then the translation [m]."""
BODY_SIZE = 10
"""Per body: m [kg], h = m·c (3) [kg.m], the rotational inertia about the joint origin (xx, xy, yy, xz, yz, zz)
[kg.m^2]."""


def body_constants(row: Sequence[float]) -> list[float]:
    """(m, h = m·c, rotational inertia about the joint origin) of an inertia row (m, c, I_c as ``INERTIA_COLUMNS``).

    The inertia about the origin is I_c + m·(|c|²·1 − c·cᵀ), in the order (xx, xy, yy, xz, yz, zz).
    """
    m = float(row[0])
    c = [float(x) for x in row[1:4]]
    xx, xy, yy, xz, yz, zz = (float(x) for x in row[4:10])
    cc = c[0] * c[0] + c[1] * c[1] + c[2] * c[2]
    return [
        m,
        *(m * x for x in c),
        xx + m * (cc - c[0] * c[0]),
        xy - m * c[0] * c[1],
        yy + m * (cc - c[1] * c[1]),
        xz - m * c[0] * c[2],
        yz - m * c[1] * c[2],
        zz + m * (cc - c[2] * c[2]),
    ]


def constants_length(njoints: int, nv: int) -> int:
    """Length of :func:`model_constants` for a model of ``njoints`` joints (universe included) and nv velocities."""
    return njoints * (PLACEMENT_SIZE + BODY_SIZE) + nv + 6 + 3


def model_constants(cm: CompiledModel, frame: int | None) -> np.ndarray:
    """The numbers of a model that a generated kernel reads, in its run-time layout.

    In order: every joint's placement (:data:`PLACEMENT_SIZE` each, universe first), every
    body's :func:`body_constants` (:data:`BODY_SIZE` each, the universe's first), the
    armature (nv) [kg.m^2] or [kg], −g (6) [m/s^2] (the fixed root's acceleration) and the
    translation of ``frame`` in its parent joint (3) [m] (zeros without a frame).

    Args:
        cm: The compiled model.
        frame: The frame of the Jacobian kernel, or None.

    Returns:
        (:func:`constants_length`,) float64.
    """
    values: list[float] = []
    for i in range(cm.njoints):
        values += [float(x) for x in cm.placement[i]]
    for i in range(cm.njoints):
        values += body_constants(cm.inertia[i])
    values += [float(x) for x in cm.armature]
    values += [-float(x) for x in cm.gravity]
    values += [float(x) for x in cm.frame_placement[frame, 9:12]] if frame is not None else [0.0, 0.0, 0.0]
    return np.array(values, dtype=np.float64)


FOLDED = (0.0, 1.0, -1.0)
"""The numbers a run-time-constant kernel still folds in (they make the sparsity, and its structure)."""


def folded(values: np.ndarray) -> np.ndarray:
    """Which entries of a :func:`model_constants` layout a run-time-constant kernel folds in (bool, same shape)."""
    return np.isin(values, FOLDED)


class ConstantReader:
    """The numbers of one model as one traced function reads them: folded in, or loaded from ``y[at + k]``.

    Args:
        tracer: The function's tracer (a loaded number is a local variable of it, loaded once).
        cm: The compiled model.
        values: Its :func:`model_constants`.
        at: None to fold every number in; else where the layout starts in ``y``.
    """

    def __init__(self, tracer: Tracer, cm: CompiledModel, values: np.ndarray, at: int | None) -> None:
        self.tracer = tracer
        self.values = values
        self.at = at
        self.njoints = cm.njoints
        self.nv = cm.nv
        self._folded = folded(values)
        self._loaded: dict[int, Sym] = {}

    def value(self, k: int) -> Value:
        """Entry k of the layout: a number if folded (always, or 0 and ±1 at run time), else its load."""
        number = float(self.values[k])
        if self.at is None or self._folded[k]:
            return number
        sym = self._loaded.get(k)
        if sym is None:
            sym = self._loaded[k] = self.tracer.emit(f"y[{self.at + k}]", 0)
        return sym

    def placement(self, i: int) -> tuple[Mat, Vec]:
        """Joint i's placement in its parent: (rotation, translation [m])."""
        o = PLACEMENT_SIZE * i
        rotation: Mat = [[self.value(o + 3 * r + c) for c in range(3)] for r in range(3)]
        return rotation, [self.value(o + 9 + r) for r in range(3)]

    def body(self, i: int) -> tuple[Value, Vec, Mat]:
        """Body i: (m [kg], h = m·c [kg.m], rotational inertia about the joint origin [kg.m^2])."""
        o = PLACEMENT_SIZE * self.njoints + BODY_SIZE * i
        xx, xy, yy, xz, yz, zz = (self.value(o + 4 + k) for k in range(6))
        return self.value(o), [self.value(o + 1 + k) for k in range(3)], [[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]]

    def armature(self, v: int) -> Value:
        """Armature of velocity v [kg.m^2] or [kg]."""
        return self.value((PLACEMENT_SIZE + BODY_SIZE) * self.njoints + v)

    def minus_gravity(self) -> Vec:
        """−g (6): the acceleration of a fixed root, linear [m/s^2] then angular."""
        o = (PLACEMENT_SIZE + BODY_SIZE) * self.njoints + self.nv
        return [self.value(o + k) for k in range(6)]

    def frame_translation(self) -> Vec:
        """The Jacobian frame's translation in its parent joint [m]."""
        o = (PLACEMENT_SIZE + BODY_SIZE) * self.njoints + self.nv + 6
        return [self.value(o + k) for k in range(3)]


__all__ = [
    "BODY_SIZE",
    "FOLDED",
    "PLACEMENT_SIZE",
    "ConstantReader",
    "Mat",
    "Sym",
    "Tracer",
    "Value",
    "Vec",
    "body_constants",
    "constants_length",
    "dot",
    "folded",
    "mm",
    "model_constants",
    "mtv",
    "mv",
    "text",
    "vadd",
    "vcross",
    "vscale",
    "vsub",
]

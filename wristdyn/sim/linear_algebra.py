"""The small dense solves of the mechanics: M_s·s̈ = F for the actuators' mass matrix, once for both engines.

:func:`solve3` is the 3×3 Cholesky the wrist uses (scalars, no allocation); :func:`solve_spd` the same for
any n (factor into a work array). The compiled rhs calls them; the Python plant calls :func:`solve3` too.
"""

from __future__ import annotations

import math

import numpy as np

from .._cache import cached_njit

_flat = cached_njit("wristdyn-linear-algebra", _nrt=False)
"""Allocation-free, without numba's reference counting, cached on disk (this file is all its code depends on)."""


@_flat
def solve3(m: np.ndarray, b0: float, b1: float, b2: float) -> tuple[float, float, float]:
    """The solution (3,) of m·x = b for a symmetric positive-definite 3×3 m, by Cholesky in scalars.

    Faster than LAPACK at this size, from compiled code and from Python (the Python plant calls it too).
    Reads m's upper triangle.
    """
    a00, a01, a02, a11, a12, a22 = m[0, 0], m[0, 1], m[0, 2], m[1, 1], m[1, 2], m[2, 2]
    l00 = math.sqrt(a00)
    l10 = a01 / l00
    l20 = a02 / l00
    l11 = math.sqrt(a11 - l10 * l10)
    l21 = (a12 - l20 * l10) / l11
    l22 = math.sqrt(a22 - l20 * l20 - l21 * l21)
    y0 = b0 / l00
    y1 = (b1 - l10 * y0) / l11
    y2 = (b2 - l20 * y0 - l21 * y1) / l22
    x2 = y2 / l22
    x1 = (y1 - l21 * x2) / l11
    x0 = (y0 - l10 * x1 - l20 * x2) / l00
    return x0, x1, x2


@_flat
def solve_spd(m: np.ndarray, b: np.ndarray, n: int, low: np.ndarray) -> None:
    """Solve m[:n, :n]·x = b[:n] in place for a symmetric positive-definite m (Cholesky, factor into low).

    For n = 3 the numbers are :func:`solve3`'s (the same operations in the same order).
    """
    for j in range(n):
        acc = m[j, j]
        for c in range(j):
            acc -= low[j, c] * low[j, c]
        ljj = math.sqrt(acc)
        low[j, j] = ljj
        for r in range(j + 1, n):
            acc = m[j, r]
            for c in range(j):
                acc -= low[r, c] * low[j, c]
            low[r, j] = acc / ljj
    for r in range(n):
        acc = b[r]
        for c in range(r):
            acc -= low[r, c] * b[c]
        b[r] = acc / low[r, r]
    for r in range(n - 1, -1, -1):
        acc = b[r]
        for c in range(r + 1, n):
            acc -= low[c, r] * b[c]
        b[r] = acc / low[r, r]

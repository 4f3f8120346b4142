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


@_flat
def lu_factor(a: np.ndarray, n: int, piv: np.ndarray) -> bool:
    """LU-factor a[:n, :n] in place by Gaussian elimination with partial pivoting (row swaps into piv).

    After the call a holds U on and above the diagonal and L's multipliers below it (unit diagonal),
    piv[k] the row swapped with row k at step k. Allocates nothing (the linearly implicit integrator,
    :mod:`wristdyn.sim.rosenbrock`, factors its iteration matrix with it).

    Args:
        a: Matrix (at least n × n), overwritten.
        n: Order of the leading block factored.
        piv: Pivot rows (at least n,) output.

    Returns:
        False if a pivot was exactly zero or not finite (the matrix is singular to working precision).
    """
    for k in range(n):
        best = k
        size = abs(a[k, k])
        for r in range(k + 1, n):
            v = abs(a[r, k])
            if v > size:
                best, size = r, v
        piv[k] = best
        if not (size > 0.0 and math.isfinite(size)):
            return False
        if best != k:
            for c in range(n):
                a[k, c], a[best, c] = a[best, c], a[k, c]
        inv = 1.0 / a[k, k]
        for r in range(k + 1, n):
            m = a[r, k] * inv
            a[r, k] = m
            if m != 0.0:
                for c in range(k + 1, n):
                    a[r, c] -= m * a[k, c]
    return True


@_flat
def lu_solve(a: np.ndarray, n: int, piv: np.ndarray, b: np.ndarray) -> None:
    """Solve A·x = b[:n] in place with the factors of :func:`lu_factor` (a, piv).

    Args:
        a: The factored matrix.
        n: Order of the factored block.
        piv: Its pivot rows.
        b: Right-hand side (at least n,), overwritten by the solution.
    """
    for k in range(n):
        r = piv[k]
        if r != k:
            b[k], b[r] = b[r], b[k]
    for r in range(1, n):
        acc = b[r]
        for c in range(r):
            acc -= a[r, c] * b[c]
        b[r] = acc
    for r in range(n - 1, -1, -1):
        acc = b[r]
        for c in range(r + 1, n):
            acc -= a[r, c] * b[c]
        b[r] = acc / a[r, r]

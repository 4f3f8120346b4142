"""Cylinder linkages: joint space (α, β, γ) ↔ actuator space (x1, x2, θm).

Each of the pitch and side-swing joints is driven by a cylinder across a triangle
(paper Figs. 3 and 4): a fixed side d between the barrel pivot and the crank pivot
(d1 = |O1O2|, r5 = |O4O5|), a crank c (c1 = |O2O3|, r6 = |O4O6|) and the
cylinder's pivot-to-pivot length L = l + x. With ERRATA E4 the joint angle is::

    angle(x) = angle_min + φ(x) − φ(0),  φ(x) = arccos[(d² + c² − (l + x)²) / (2·d·c)]

The moment arm is dL/d angle = d·c·sin φ / L = c·sin θ (E6), θ the angle at the rod
pivot between the cylinder and the crank, and it is exactly 1 / (d angle / dx).

Every arccos here has its argument checked inside [−1, 1] before numpy sees it: the
stroke range is validated when the linkage is built and inputs are range-checked
(or clipped on request) before evaluation.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import overload

import numpy as np

from .._cache import python_function
from ..design.geometry import WristGeometry
from ..errors import (
    GeometryError,
    InputShapeError,
    JointLimitError,
    NonFiniteError,
    StrokeRangeError,
    boolean,
    real_array,
    real_number,
)
from .compiled_linkage import linkage_unchecked as _compiled_linkage_unchecked

_linkage_unchecked = python_function(_compiled_linkage_unchecked)  # the pure-Python function numba compiles

DEAD_POINT_SIN = 0.1
"""Linkages with |sin| of the crank or transmission angle below this anywhere on the stroke are refused."""

_RANGE_SLACK = 1e-12  # [m] or [rad]: round-off tolerated at the ends of a range


def arccos_derivatives(f: np.ndarray, df: np.ndarray, ddf: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Value, first and second derivative of arccos(f(L)) with respect to L.

    Args:
        f: cos of the angle, strictly inside (−1, 1).
        df: df/dL.
        ddf: d²f/dL².

    Returns:
        (angle [rad], d angle/dL, d² angle/dL²).
    """
    s2 = 1.0 - f * f
    s = np.sqrt(s2)
    return np.arccos(f), -df / s, -ddf / s - f * df * df / (s2 * s)


def arccos_third_derivative(f: float, df: float, ddf: float, dddf: float) -> float:
    """d³/dL³ of arccos(f(L)), continuing :func:`arccos_derivatives`.

    With s = √(1 − f²): −f‴/s − (3·f·f′·f″ + f′³)/s³ − 3·f²·f′³/s⁵.

    Args:
        f: cos of the angle, strictly inside (−1, 1).
        df: df/dL.
        ddf: d²f/dL².
        dddf: d³f/dL³.

    Returns:
        d³ angle/dL³ [rad per unit of L cubed].
    """
    s2 = 1.0 - f * f
    s = math.sqrt(s2)
    return -dddf / s - (3.0 * f * df * ddf + df**3) / (s2 * s) - 3.0 * f * f * df**3 / (s2 * s2 * s)


@dataclass(frozen=True)
class TriangleLinkage:
    """A cylinder driving a revolute joint across a triangle (eqs. 3, 4, 10, 11).

    Attributes:
        name: ``"pitch"`` or ``"swing"``.
        d: Fixed side between barrel pivot and crank pivot [m] (d1 or r5).
        c: Crank, crank pivot to rod pivot [m] (c1 or r6).
        l: Pivot-to-pivot length at full retraction, x = 0 [m] (l1 or l2).
        angle_min: Joint angle at x = 0 [rad].
        angle_max: Joint angle at full extension x = S [rad].
    """

    name: str
    d: float
    c: float
    l: float
    angle_min: float
    angle_max: float

    def __post_init__(self) -> None:
        for attr in ("d", "c", "l"):
            value = getattr(self, attr)
            if not (math.isfinite(value) and value > 0.0):
                raise GeometryError(f"{self.name} linkage: {attr} = {value!r} m must be finite and > 0")
        if not (math.isfinite(self.angle_min) and math.isfinite(self.angle_max) and self.angle_min < self.angle_max):
            raise GeometryError(
                f"{self.name} linkage: joint range [{self.angle_min}, {self.angle_max}] rad must be finite and ordered"
            )
        lo, hi = abs(self.d - self.c), self.d + self.c
        if not lo < self.l < hi:
            raise GeometryError(
                f"{self.name} linkage: retracted length l = {self.l:.6g} m cannot close a triangle with "
                f"d = {self.d:.6g} m and c = {self.c:.6g} m (needs {lo:.6g} < l < {hi:.6g} m)"
            )
        phi_lo = self.phi0
        phi_hi = phi_lo + (self.angle_max - self.angle_min)
        if phi_hi >= math.pi:
            raise GeometryError(
                f"{self.name} linkage: the crank angle would reach {math.degrees(phi_hi):.2f} deg >= 180 deg at "
                f"the upper limit {math.degrees(self.angle_max):.2f} deg: no triangle closes there"
            )
        # sin φ and sin θ are smallest at the ends of the range (φ moves monotonically in (0, π)).
        for x in (0.0, self.stroke_max):
            phi = float(self._phi(np.asarray(x)))
            big_l = self.l + x
            sin_theta = self.d * math.sin(phi) / big_l
            for label, value in (("crank angle phi", math.sin(phi)), ("transmission angle theta", sin_theta)):
                if abs(value) < DEAD_POINT_SIN:
                    raise GeometryError(
                        f"{self.name} linkage comes near a dead point: |sin({label})| = {abs(value):.4f} < "
                        f"{DEAD_POINT_SIN} at stroke x = {x:.6g} m"
                    )

    # --- scalar properties ------------------------------------------------------
    @property
    def phi0(self) -> float:
        """Crank angle φ at full retraction [rad]."""
        return math.acos((self.d**2 + self.c**2 - self.l**2) / (2.0 * self.d * self.c))

    @functools.cached_property
    def stroke_max(self) -> float:
        """Usable stroke S: the extension at the upper joint limit [m]."""
        phi = self.phi0 + self.angle_max - self.angle_min
        return math.sqrt(self.d**2 + self.c**2 - 2.0 * self.d * self.c * math.cos(phi)) - self.l

    @property
    def stroke_range(self) -> tuple[float, float]:
        """(0, S) [m]."""
        return (0.0, self.stroke_max)

    # --- validation ---------------------------------------------------------------
    def _scalar_stroke(self, x: float, clip: bool) -> float:
        """Validate one stroke (the fast path of every scalar call)."""
        if clip.__class__ is not bool:
            clip = boolean("clip", clip)
        if x - x != 0.0:
            raise NonFiniteError(f"{self.name} stroke", x)
        s_max = self.stroke_max
        if x < 0.0 or x > s_max:
            if not clip and (x < -_RANGE_SLACK or x > s_max + _RANGE_SLACK):
                raise StrokeRangeError(f"{self.name} stroke", x, 0.0, s_max, "m")
            x = min(max(x, 0.0), s_max)
        return x

    def _strokes(self, x: np.ndarray | float, clip: bool) -> np.ndarray:
        if clip.__class__ is not bool:
            clip = boolean("clip", clip)
        arr = real_array(f"{self.name} stroke x", x, "strokes [m] in [0, S]")
        if not np.all(np.isfinite(arr)):
            raise NonFiniteError(f"{self.name} stroke", arr)
        s_max = self.stroke_max
        if clip:
            return np.clip(arr, 0.0, s_max)
        lo, hi = float(arr.min(initial=0.0)), float(arr.max(initial=0.0))
        if lo < -_RANGE_SLACK or hi > s_max + _RANGE_SLACK:
            bad = lo if lo < -_RANGE_SLACK else hi
            raise StrokeRangeError(f"{self.name} stroke", bad, 0.0, s_max, "m")
        return np.clip(arr, 0.0, s_max)

    def check_stroke(self, x: np.ndarray | float, *, clip: bool = False) -> np.ndarray:
        """Validate stroke(s) against [0, S] (round-off of 1e-12 m tolerated).

        Args:
            x: Rod extension(s) [m].
            clip: Clip into [0, S] instead of raising.

        Returns:
            The strokes as an array, inside [0, S].

        Raises:
            StrokeRangeError: If outside [0, S] and clip is False.
            NonFiniteError: If NaN or inf.
        """
        if isinstance(x, float | int) and x.__class__ is not bool:
            return np.asarray(self._scalar_stroke(float(x), clip))
        return self._strokes(x, clip)

    def _angles(self, angle: np.ndarray | float, clip: bool) -> np.ndarray:
        if clip.__class__ is not bool:
            clip = boolean("clip", clip)
        arr = real_array(f"{self.name} angle", angle, "joint angles [rad] within the limits")
        if not np.all(np.isfinite(arr)):
            raise NonFiniteError(f"{self.name} angle", arr)
        if clip:
            return np.clip(arr, self.angle_min, self.angle_max)
        lo, hi = float(arr.min(initial=self.angle_min)), float(arr.max(initial=self.angle_min))
        if lo < self.angle_min - _RANGE_SLACK or hi > self.angle_max + _RANGE_SLACK:
            bad = lo if lo < self.angle_min - _RANGE_SLACK else hi
            raise JointLimitError(f"{self.name} angle", bad, self.angle_min, self.angle_max, "rad")
        return np.clip(arr, self.angle_min, self.angle_max)

    def _phi(self, x: np.ndarray) -> np.ndarray:
        big_l = self.l + x
        return np.arccos((self.d**2 + self.c**2 - big_l**2) / (2.0 * self.d * self.c))

    # --- maps (scalars or arrays) --------------------------------------------------
    @overload
    def angle(self, x: float, *, clip: bool = False) -> float: ...
    @overload
    def angle(self, x: np.ndarray, *, clip: bool = False) -> np.ndarray: ...
    def angle(self, x: np.ndarray | float, *, clip: bool = False) -> np.ndarray | float:
        """Joint angle of a stroke, eqs. (3)/(4) with the E4 offsets [rad].

        Args:
            x: Rod extension(s) from full retraction [m], in [0, S].
            clip: Clip to [0, S] instead of raising.

        Raises:
            StrokeRangeError: If x is outside [0, S] and clip is False.
            NonFiniteError: If x contains NaN or inf.
        """
        if isinstance(x, float | int) and x.__class__ is not bool:
            return self.unchecked(self._scalar_stroke(float(x), clip))[0]
        xs = self._strokes(x, clip)
        out = self.angle_min + self._phi(xs) - self.phi0
        return float(out) if np.ndim(x) == 0 else out

    @overload
    def stroke(self, angle: float, *, clip: bool = False) -> float: ...
    @overload
    def stroke(self, angle: np.ndarray, *, clip: bool = False) -> np.ndarray: ...
    def stroke(self, angle: np.ndarray | float, *, clip: bool = False) -> np.ndarray | float:
        """Stroke of a joint angle: the exact inverse of :meth:`angle` [m].

        Args:
            angle: Joint angle(s) [rad] within the joint limits.
            clip: Clip to the limits instead of raising.

        Raises:
            JointLimitError: If the angle is outside the limits and clip is False.
            NonFiniteError: If the angle contains NaN or inf.
        """
        if isinstance(angle, float | int) and angle.__class__ is not bool:
            a_f = float(angle)
            if clip.__class__ is not bool:
                clip = boolean("clip", clip)
            if a_f - a_f != 0.0:
                raise NonFiniteError(f"{self.name} angle", a_f)
            if a_f < self.angle_min or a_f > self.angle_max:
                if not clip and (a_f < self.angle_min - _RANGE_SLACK or a_f > self.angle_max + _RANGE_SLACK):
                    raise JointLimitError(f"{self.name} angle", a_f, self.angle_min, self.angle_max, "rad")
                a_f = min(max(a_f, self.angle_min), self.angle_max)
            phi_f = self.phi0 + a_f - self.angle_min
            x_f = math.sqrt(self.d**2 + self.c**2 - 2.0 * self.d * self.c * math.cos(phi_f)) - self.l
            return min(max(x_f, 0.0), self.stroke_max)
        a = self._angles(angle, clip)
        phi = self.phi0 + a - self.angle_min
        out = np.sqrt(self.d**2 + self.c**2 - 2.0 * self.d * self.c * np.cos(phi)) - self.l
        out = np.clip(out, 0.0, self.stroke_max)
        return float(out) if np.ndim(angle) == 0 else out

    def length(self, x: np.ndarray | float, *, clip: bool = False) -> np.ndarray | float:
        """Pivot-to-pivot length L = l + x [m].

        Args:
            x: Rod extension(s) [m], in [0, S].
            clip: Clip to [0, S] instead of raising.
        """
        xs = self._strokes(x, clip)
        out = self.l + xs
        return float(out) if np.ndim(x) == 0 else out

    def derivatives(self, x: np.ndarray | float, *, clip: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Angle, d angle/dx and d² angle/dx² at once (arrays, same shape as x).

        Args:
            x: Rod extension(s) [m], in [0, S].
            clip: Clip to [0, S] instead of raising.

        Returns:
            (angle [rad], ratio [rad/m], ratio derivative [rad/m^2]).
        """
        xs = self._strokes(x, clip)
        big_l = self.l + xs
        dc = self.d * self.c
        f = (self.d**2 + self.c**2 - big_l**2) / (2.0 * dc)
        phi, dphi, ddphi = arccos_derivatives(f, -big_l / dc, np.full_like(big_l, -1.0 / dc))
        return self.angle_min + phi - self.phi0, dphi, ddphi

    def ratio(self, x: np.ndarray | float, *, clip: bool = False) -> np.ndarray | float:
        """D = d angle / dx = L / (d·c·sin φ) [rad/m] (the paper's D1, D2).

        Args:
            x: Rod extension(s) [m], in [0, S].
            clip: Clip to [0, S] instead of raising.
        """
        if isinstance(x, float | int) and x.__class__ is not bool:
            return self.unchecked(self._scalar_stroke(float(x), clip))[1]
        out = self.derivatives(x, clip=clip)[1]
        return float(out) if np.ndim(x) == 0 else out

    def ratio_derivative(self, x: np.ndarray | float, *, clip: bool = False) -> np.ndarray | float:
        """dD/dx = d² angle / dx² [rad/m^2].

        Args:
            x: Rod extension(s) [m], in [0, S].
            clip: Clip to [0, S] instead of raising.
        """
        if isinstance(x, float | int) and x.__class__ is not bool:
            return self.unchecked(self._scalar_stroke(float(x), clip))[2]
        out = self.derivatives(x, clip=clip)[2]
        return float(out) if np.ndim(x) == 0 else out

    def moment_arm(self, x: np.ndarray | float, *, clip: bool = False) -> np.ndarray | float:
        """DL / d angle = d·c·sin φ / L = c·sin θ [m] (eqs. 10/11 corrected per E6).

        The joint torque of a rod force F [N] is F·moment_arm [N.m].

        Args:
            x: Rod extension(s) [m], in [0, S].
            clip: Clip to [0, S] instead of raising.
        """
        if isinstance(x, float | int) and x.__class__ is not bool:
            return 1.0 / self.unchecked(self._scalar_stroke(float(x), clip))[1]
        xs = self._strokes(x, clip)
        big_l = self.l + xs
        out = self.d * self.c * np.sin(self._phi(xs)) / big_l
        return float(out) if np.ndim(x) == 0 else out

    def transmission_angle(self, x: np.ndarray | float, *, clip: bool = False) -> np.ndarray | float:
        """θ, the angle at the rod pivot between cylinder axis and crank [rad] (eq. 10's |θ1|).

        Args:
            x: Rod extension(s) [m], in [0, S].
            clip: Clip to [0, S] instead of raising.
        """
        xs = self._strokes(x, clip)
        big_l = self.l + xs
        cos_theta = np.clip((self.c**2 + big_l**2 - self.d**2) / (2.0 * self.c * big_l), -1.0, 1.0)
        out = np.arccos(cos_theta)
        return float(out) if np.ndim(x) == 0 else out

    @property
    def closure_range(self) -> tuple[float, float]:
        """Strokes (x_lo, x_hi) [m] between which the triangle still closes: |d − c| < l + x < d + c."""
        return (abs(self.d - self.c) - self.l, self.d + self.c - self.l)

    def unchecked(self, x: float) -> tuple[float, float, float, float, float, float]:
        """Angle, D, dD/dx, χ, dχ/dx, d²χ/dx² at a scalar stroke, without range checks.

        For integrator inner loops, where a stroke may briefly pass an end stop;
        the caller keeps x inside :attr:`closure_range`.

        Args:
            x: Rod extension [m].

        Returns:
            (angle [rad], D [rad/m], dD/dx [rad/m^2], χ [rad], dχ/dx [rad/m], d²χ/dx² [rad/m^2]).
        """
        # The compiled engine's kernel, run as plain Python: one formula for both.
        return _linkage_unchecked(self.d, self.c, self.l, self.angle_min, self.phi0, float(x))

    def base_angle_derivatives(self, x: np.ndarray | float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Angle χ at the barrel pivot (between the fixed side and the cylinder) and its x-derivatives.

        χ is how the cylinder swings about its barrel pivot; it moves the cylinder's
        own bodies.

        Args:
            x: Rod extension(s) [m], in [0, S].

        Returns:
            (χ [rad], dχ/dx [rad/m], d²χ/dx² [rad/m^2]).
        """
        xs = self._strokes(x, False)
        big_l = self.l + xs
        d, c = self.d, self.c
        f = (d**2 + big_l**2 - c**2) / (2.0 * d * big_l)
        df = (big_l**2 - d**2 + c**2) / (2.0 * d * big_l**2)
        ddf = (d**2 - c**2) / (d * big_l**3)
        return arccos_derivatives(f, df, ddf)

    def third_derivatives(self, x: float) -> tuple[float, float]:
        """d³ angle/dx³ and d³χ/dx³ at a scalar stroke, without range checks (as :meth:`unchecked`).

        The next derivative of :meth:`unchecked`'s dD/dx and d²χ/dx²: what the plant's
        Jacobian needs for ∂(Ṡ·ṡ)/∂s (:mod:`wristdyn.sim.jacobian`).

        Args:
            x: Rod extension [m], inside :attr:`closure_range`.

        Returns:
            (d³ angle/dx³ [rad/m^3], d³χ/dx³ [rad/m^3]).
        """
        big_l = self.l + float(x)
        d, c = self.d, self.c
        f = (d * d + c * c - big_l * big_l) / (2.0 * d * c)
        angle3 = arccos_third_derivative(f, -big_l / (d * c), -1.0 / (d * c), 0.0)
        g = (d * d + big_l * big_l - c * c) / (2.0 * d * big_l)
        dg = (big_l * big_l - d * d + c * c) / (2.0 * d * big_l * big_l)
        ddg = (d * d - c * c) / (d * big_l**3)
        dddg = -3.0 * (d * d - c * c) / (d * big_l**4)
        return angle3, arccos_third_derivative(g, dg, ddg, dddg)


@dataclass(frozen=True)
class Linkages:
    """The wrist's two cylinder linkages.

    Attributes:
        pitch: O1–O2–O3, drives α with stroke x1.
        swing: O5–O4–O6, drives β with stroke x2.
    """

    pitch: TriangleLinkage
    swing: TriangleLinkage

    @classmethod
    def from_geometry(cls, geometry: WristGeometry) -> Linkages:
        """Build both linkages from the paper's symbols.

        Args:
            geometry: The wrist geometry (``wrist.geometry``).

        Raises:
            GeometryError: If a triangle cannot close or nears a dead point.
        """
        g = geometry
        return cls(
            pitch=TriangleLinkage("pitch", g.d1, g.c1, g.l1, g.alpha_min, g.alpha_max),
            swing=TriangleLinkage("swing", g.r5, g.r6, g.l2, g.beta_min, g.beta_max),
        )

    def stroke_jacobian(self, x: np.ndarray, l0: float) -> np.ndarray:
        """Eq. (8) with E7: V_P = J(x)·(ẋ1, ẋ2), J of shape (3, 2) [m/m].

        Args:
            x: Strokes (x1, x2) [m], each within its range [0, S].
            l0: Distance from Σ0's origin to P [m], > 0.

        Raises:
            ArgumentTypeError: If x or l0 are not real numbers.
            InputShapeError: If x is not of shape (2,).
            NonFiniteError, StrokeRangeError: If a stroke is NaN/inf or out of range.
            ParameterError: If l0 is not finite and > 0.
        """
        strokes = real_array("x", x, "strokes (x1, x2) [m]")
        if strokes.shape != (2,):
            raise InputShapeError("x", strokes.shape, "(2,)")
        if not np.all(np.isfinite(strokes)):
            raise NonFiniteError("x", strokes)
        l0 = real_number("l0", l0, "finite and > 0 [m]", lower=0.0, lower_open=True)
        t1, d1, _ = self.pitch.derivatives(strokes[0])
        t2, d2, _ = self.swing.derivatives(strokes[1])
        c1, s1, c2, s2 = math.cos(t1), math.sin(t1), math.cos(t2), math.sin(t2)
        return l0 * np.array(
            [
                [0.0, float(d2) * c2],
                [-float(d1) * c1 * c2, float(d2) * s1 * s2],
                [-float(d1) * s1 * c2, -float(d2) * c1 * s2],
            ]
        )

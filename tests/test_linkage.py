"""Cylinder linkages and the wrist's actuator space (linkage.triangle, linkage.cylinder_bodies, Wrist methods)."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

import wristdyn.model.wrist
from wristdyn.design.description import default_design, format_number
from wristdyn.errors import (
    GeometryError,
    InputShapeError,
    JointLimitError,
    ModelError,
    NonFiniteError,
    StrokeRangeError,
)
from wristdyn.linkage.triangle import TriangleLinkage

EYE3 = np.eye(3)
DAMPING = (0.5, 0.3, 0.01)
LINKAGES = ("pitch", "swing")
PIVOTS = {"pitch": ("O1", "O2", "O3"), "swing": ("O5", "O4", "O6")}
"""Barrel pivot, crank pivot, rod pivot of each linkage."""

O3_SHIPPED = 'xyz="0.125 0.04200000000000001 0.056"'
O6_SHIPPED = 'xyz="0.06 -0.1 0.08"'


# --- helpers -------------------------------------------------------------------------
@pytest.fixture(scope="module")
def damped() -> wristdyn.Wrist:
    """The shipped wrist with viscous joint damping (0.5, 0.3, 0.01) N.m.s/rad."""
    return wristdyn.model.wrist.load(joint_damping=DAMPING)


def link(wrist: wristdyn.Wrist, name: str) -> TriangleLinkage:
    """wrist.linkage.pitch or wrist.linkage.swing by name."""
    return getattr(wrist.linkage, name)


def strokes(rng: np.random.Generator, linkage: TriangleLinkage, n: int = 20, margin: float = 0.02) -> np.ndarray:
    """Seeded strokes (n of them) strictly inside (0, S), at least margin·S from the ends [m]."""
    s_max = linkage.stroke_max
    return rng.uniform(margin * s_max, (1.0 - margin) * s_max, n)


def angles(rng: np.random.Generator, linkage: TriangleLinkage, n: int = 20, margin: float = 0.02) -> np.ndarray:
    """Seeded joint angles (n of them) strictly inside the limits, away from 0 [rad]."""
    out = []
    while len(out) < n:
        a = float(rng.uniform(linkage.angle_min + margin, linkage.angle_max - margin))
        if abs(a) > margin:
            out.append(a)
    return np.array(out)


def fd(fun, x: float, h: float = 1e-6):
    """Central difference of a scalar function of x."""
    return (fun(x + h) - fun(x - h)) / (2.0 * h)


def joint_state(wrist: wristdyn.Wrist, s, sd, sdd):
    """(q, q̇, q̈) consistent with (s, ṡ, s̈)."""
    return (
        wrist.joint_from_actuator(s),
        wrist.joint_velocity_from_actuator(s, sd),
        wrist.joint_acceleration_from_actuator(s, sd, sdd),
    )


def augmented_state(wrist: wristdyn.Wrist, s: np.ndarray, sd: np.ndarray | None = None):
    """Copies of (y, S) of the augmented tree at s, and v = S·ṡ if ṡ is given."""
    y, big_s, _ = wrist.cylinder_bodies.coordinates(np.asarray(s, dtype=float))
    y, big_s = y.copy(), big_s.copy()
    return y, big_s, (None if sd is None else big_s @ sd)


def potential(wrist: wristdyn.Wrist, s: np.ndarray, cylinder_inertia: bool) -> float:
    """Potential energy [J] at s: of the augmented tree (with cylinders) or of the URDF tree."""
    if cylinder_inertia:
        cb = wrist.cylinder_bodies
        y, _, _ = augmented_state(wrist, s)
        return float(pin.computePotentialEnergy(cb.model, cb.model.createData(), y))
    return wrist.potential_energy(wrist.joint_from_actuator(s))


def path(s, sd, sdd, t: float):
    """s(t) = s + t·ṡ + t²/2·s̈ and ṡ(t)."""
    return s + t * sd + 0.5 * t**2 * sdd, sd + t * sdd


# --- 1. angle ↔ stroke -----------------------------------------------------------------
@pytest.mark.parametrize("name", LINKAGES)
def test_stroke_inverts_angle(wrist, rng, name):
    """stroke(angle(x)) == x and angle(stroke(a)) == a to 1e-12 for seeded strokes and angles."""
    lk = link(wrist, name)
    for x in strokes(rng, lk):
        assert lk.stroke(lk.angle(x)) == pytest.approx(x, abs=1e-12)
    for a in angles(rng, lk):
        assert lk.angle(lk.stroke(a)) == pytest.approx(a, abs=1e-12)


@pytest.mark.parametrize("name", LINKAGES)
def test_stroke_range_ends_map_to_joint_limits(wrist, name):
    """angle(0) = angle_min, angle(S) = angle_max, stroke_range == (0, S), and the limits are the URDF's."""
    lk = link(wrist, name)
    g = wrist.geometry
    lo, hi = (g.alpha_min, g.alpha_max) if name == "pitch" else (g.beta_min, g.beta_max)
    assert (lk.angle_min, lk.angle_max) == (lo, hi)
    assert lk.stroke_range == (0.0, lk.stroke_max)
    assert lk.stroke_max > 0.0
    assert lk.angle(0.0) == pytest.approx(lo, abs=1e-12)
    assert lk.angle(lk.stroke_max) == pytest.approx(hi, abs=1e-12)
    assert lk.stroke(lo) == pytest.approx(0.0, abs=1e-12)
    assert lk.stroke(hi) == pytest.approx(lk.stroke_max, abs=1e-12)


def test_stroke_ranges_and_moment_arms_of_shipped_wrist(wrist):
    """Stroke ranges S1, S2 and the moment-arm ranges over each stroke have the design's values."""
    p, s = wrist.linkage.pitch, wrist.linkage.swing
    assert p.stroke_max == pytest.approx(0.0770780489, abs=1e-9)
    assert s.stroke_max == pytest.approx(0.0913700503, abs=1e-9)
    arm_p = p.moment_arm(np.linspace(0.0, p.stroke_max, 4001))
    arm_s = s.moment_arm(np.linspace(0.0, s.stroke_max, 4001))
    # pitch: θ1 passes 90° inside the stroke, so the arm peaks at c1; swing: θ2 = 90° at x2 = 0.
    assert (arm_p.min(), arm_p.max()) == pytest.approx((0.0464482736, 0.07), abs=1e-9)
    assert (arm_s.min(), arm_s.max()) == pytest.approx((0.0654653671, 0.1), abs=1e-9)


@pytest.mark.parametrize("name", LINKAGES)
def test_angle_increases_with_stroke(wrist, name):
    """Extending a rod increases its joint angle (ERRATA E4): the ratio D is positive over the whole stroke."""
    lk = link(wrist, name)
    x = np.linspace(0.0, lk.stroke_max, 501)
    assert np.all(np.diff(lk.angle(x)) > 0.0)
    assert np.all(lk.ratio(x) > 0.0)


# --- 2. derivatives, moment arm, paper formulas --------------------------------------------
@pytest.mark.parametrize("name", LINKAGES)
def test_ratio_and_its_derivative_match_finite_differences(wrist, rng, name):
    """The ratio is d angle/dx and ratio_derivative is d ratio/dx, by central differences."""
    lk = link(wrist, name)
    for x in strokes(rng, lk):
        assert lk.ratio(x) == pytest.approx(fd(lk.angle, x), rel=1e-7)
        assert lk.ratio_derivative(x) == pytest.approx(fd(lk.ratio, x), rel=1e-6, abs=1e-6)
        angle, ratio, ratio_d = lk.derivatives(x)
        assert (float(angle), float(ratio), float(ratio_d)) == pytest.approx(
            (lk.angle(x), lk.ratio(x), lk.ratio_derivative(x)), rel=1e-15
        )


@pytest.mark.parametrize("name", LINKAGES)
def test_moment_arm_is_dl_dangle_and_inverse_ratio(wrist, rng, name):
    """moment_arm == dL/d angle (central differences in the angle) and == 1/ratio to 1e-12 relative."""
    lk = link(wrist, name)
    for x in strokes(rng, lk):
        a = lk.angle(x)
        dl_da = fd(lambda t: lk.length(lk.stroke(t)), a, h=1e-7)
        assert lk.moment_arm(x) == pytest.approx(dl_da, rel=1e-7)
        assert lk.moment_arm(x) == pytest.approx(1.0 / lk.ratio(x), rel=1e-12)


@pytest.mark.parametrize("name", LINKAGES)
def test_moment_arm_is_crank_times_sin_transmission_angle(wrist, rng, name):
    """moment_arm == c·sin θ, with c = c1 (pitch) or r6 = √(b2² + c2²) (swing) (ERRATA E6)."""
    lk = link(wrist, name)
    g = wrist.geometry
    crank = g.c1 if name == "pitch" else math.hypot(g.b2, g.c2)
    assert lk.c == pytest.approx(crank, rel=1e-15)
    for x in strokes(rng, lk):
        assert lk.moment_arm(x) == pytest.approx(crank * math.sin(lk.transmission_angle(x)), rel=1e-12)


def test_transmission_angles_match_eqs_10_and_corrected_11(wrist, rng):
    """|θ1| of eq. (10) is transmission_angle; θ2 needs r6 for c2 (E6), and eq. (11) as printed is off (b2 ≠ 0)."""
    g = wrist.geometry
    d1sq = g.a1**2 + (g.b1 - g.e1) ** 2
    r5sq, r6 = g.a2**2 + g.e2**2, math.hypot(g.b2, g.c2)
    for x in strokes(rng, wrist.linkage.pitch):
        big_l = g.l1 + x
        theta1 = -math.acos((g.c1**2 + big_l**2 - d1sq) / (2 * g.c1 * big_l))
        assert wrist.linkage.pitch.transmission_angle(x) == pytest.approx(abs(theta1), abs=1e-12)
    for x in strokes(rng, wrist.linkage.swing):
        big_l = g.l2 + x
        theta2 = math.acos((r6**2 + big_l**2 - r5sq) / (2 * r6 * big_l))
        assert wrist.linkage.swing.transmission_angle(x) == pytest.approx(theta2, abs=1e-12)
        cos_printed = (g.c2**2 + big_l**2 - r5sq) / (2 * g.c2 * big_l)
        printed_arm = g.c2 * math.sqrt(max(0.0, 1.0 - min(1.0, cos_printed**2)))
        assert abs(printed_arm - wrist.linkage.swing.moment_arm(x)) > 1e-3


@pytest.mark.parametrize("name", LINKAGES)
def test_base_angle_derivatives_match_finite_differences(wrist, rng, name):
    """base_angle_derivatives: χ is the law-of-cosines angle at the barrel pivot; dχ/dx, d²χ/dx² are its differences."""
    lk = link(wrist, name)

    def chi(x):
        return float(lk.base_angle_derivatives(x)[0])

    def dchi(x):
        return float(lk.base_angle_derivatives(x)[1])

    for x in strokes(rng, lk):
        value, first, second = (float(v) for v in lk.base_angle_derivatives(x))
        big_l = lk.l + x
        assert value == pytest.approx(math.acos((lk.d**2 + big_l**2 - lk.c**2) / (2 * lk.d * big_l)), abs=1e-12)
        assert first == pytest.approx(fd(chi, x), rel=1e-6, abs=1e-7)
        assert second == pytest.approx(fd(dchi, x), rel=1e-6, abs=1e-5)


@pytest.mark.parametrize("name", LINKAGES)
def test_triangle_angles_sum_to_pi(wrist, rng, name):
    """Crank angle φ, transmission angle θ and base angle χ close the triangle: φ + θ + χ = π."""
    lk = link(wrist, name)
    for x in strokes(rng, lk):
        phi = lk.angle(x) - lk.angle_min + lk.phi0
        chi = float(lk.base_angle_derivatives(x)[0])
        assert phi + lk.transmission_angle(x) + chi == pytest.approx(math.pi, abs=1e-12)


def test_pitch_ratio_equals_paper_d1(wrist, rng):
    """Eq. (8)'s D1 = [(l1 + x1)/(c1·√(a1² + (b1 − e1)²))] / √(1 − [...]²) equals pitch.ratio."""
    g = wrist.geometry
    root = math.sqrt(g.a1**2 + (g.b1 - g.e1) ** 2)
    for x in strokes(rng, wrist.linkage.pitch):
        big_l = g.l1 + x
        arg = (g.a1**2 + g.c1**2 + (g.b1 - g.e1) ** 2 - big_l**2) / (2 * g.c1 * root)
        d1 = (big_l / (g.c1 * root)) / math.sqrt(1.0 - arg**2)
        assert wrist.linkage.pitch.ratio(x) == pytest.approx(d1, rel=1e-12)


def test_swing_ratio_equals_paper_d2(wrist, rng):
    """Eq. (8)'s D2 = [(l2 + x2)/√((a2² + e2²)(b2² + c2²))] / √(1 − [...]²) equals swing.ratio."""
    g = wrist.geometry
    root = math.sqrt((g.a2**2 + g.e2**2) * (g.b2**2 + g.c2**2))
    assert wrist.linkage.swing.d == pytest.approx(math.hypot(g.a2, g.e2), rel=1e-15)
    assert wrist.linkage.swing.c == pytest.approx(math.hypot(g.b2, g.c2), rel=1e-15)
    for x in strokes(rng, wrist.linkage.swing):
        big_l = g.l2 + x
        arg = (g.a2**2 + g.b2**2 + g.c2**2 + g.e2**2 - big_l**2) / (2 * root)
        d2 = (big_l / root) / math.sqrt(1.0 - arg**2)
        assert wrist.linkage.swing.ratio(x) == pytest.approx(d2, rel=1e-12)


def test_angles_equal_eqs_3_and_4_with_e4_offsets(wrist, rng):
    """angle(x) = angle_min + arccos[...(l + x)...] − arccos[...l...] as eqs. (3)/(4) with the E4 offsets."""
    g = wrist.geometry
    den1 = 2 * g.c1 * math.sqrt(g.a1**2 + (g.b1 - g.e1) ** 2)
    num1 = g.a1**2 + g.c1**2 + (g.b1 - g.e1) ** 2
    den2 = 2 * math.sqrt((g.a2**2 + g.e2**2) * (g.b2**2 + g.c2**2))
    num2 = g.a2**2 + g.b2**2 + g.c2**2 + g.e2**2
    for x in strokes(rng, wrist.linkage.pitch):
        alpha = g.alpha_min + math.acos((num1 - (g.l1 + x) ** 2) / den1) - math.acos((num1 - g.l1**2) / den1)
        assert wrist.linkage.pitch.angle(x) == pytest.approx(alpha, abs=1e-12)
    for x in strokes(rng, wrist.linkage.swing):
        beta = g.beta_min + math.acos((num2 - (g.l2 + x) ** 2) / den2) - math.acos((num2 - g.l2**2) / den2)
        assert wrist.linkage.swing.angle(x) == pytest.approx(beta, abs=1e-12)


# --- 3. vectorisation --------------------------------------------------------------------
SCALAR_MAPS = ("angle", "length", "ratio", "ratio_derivative", "moment_arm", "transmission_angle")


@pytest.mark.parametrize("name", LINKAGES)
def test_maps_give_floats_for_zero_dimensional_arrays(wrist, name):
    """A 0-d array stroke gives a Python float (like a float stroke), equal to the float's result."""
    lk = link(wrist, name)
    x = 0.37 * lk.stroke_max
    for method in SCALAR_MAPS:
        out = getattr(lk, method)(np.array(x))
        assert type(out) is float, method
        assert out == pytest.approx(getattr(lk, method)(x), rel=1e-15), method


@pytest.mark.parametrize("name", LINKAGES)
@pytest.mark.parametrize("shape", [(7,), (4, 3)])
def test_maps_are_vectorised(wrist, rng, name, shape):
    """Arrays of shape (n,) and (n, m) give elementwise the scalar results, in the same shape."""
    lk = link(wrist, name)
    x = strokes(rng, lk, n=int(np.prod(shape))).reshape(shape)
    for method in SCALAR_MAPS:
        out = getattr(lk, method)(x)
        assert isinstance(out, np.ndarray) and out.shape == shape, method
        expected = np.vectorize(getattr(lk, method))(x)
        np.testing.assert_allclose(out, expected, rtol=1e-14, atol=0, err_msg=method)
    a = lk.angle(x)
    np.testing.assert_allclose(lk.stroke(a), np.vectorize(lk.stroke)(a), rtol=1e-14, atol=0)
    assert lk.stroke(a).shape == shape
    for method in ("derivatives", "base_angle_derivatives"):
        parts = getattr(lk, method)(x)
        for k, part in enumerate(parts):
            assert part.shape == shape, method
            expected = np.vectorize(lambda v, m=method, k=k: float(getattr(lk, m)(v)[k]))(x)
            np.testing.assert_allclose(part, expected, rtol=1e-14, atol=0, err_msg=method)


@pytest.mark.parametrize("name", LINKAGES)
def test_scalars_return_python_floats(wrist, name):
    """A scalar stroke (python float or numpy scalar) gives a python float from every scalar map and stroke()."""
    lk = link(wrist, name)
    x = 0.37 * lk.stroke_max
    for arg in (x, np.float64(x)):
        for method in SCALAR_MAPS:
            assert type(getattr(lk, method)(arg)) is float, method
    assert type(lk.stroke(0.1)) is float
    assert type(lk.stroke(np.float64(0.1))) is float


# --- 4. input errors ------------------------------------------------------------------------
STROKE_METHODS = ("angle", "length", "ratio", "ratio_derivative", "moment_arm", "transmission_angle", "derivatives")


@pytest.mark.parametrize("name", LINKAGES)
@pytest.mark.parametrize("method", [*STROKE_METHODS, "base_angle_derivatives"])
@pytest.mark.parametrize("where", ["below", "above"])
def test_out_of_range_stroke_raises_stroke_range_error(wrist, name, method, where):
    """A stroke below 0 or above S raises StrokeRangeError with .value, .lower == 0, .upper == S and the range."""
    lk = link(wrist, name)
    s_max = lk.stroke_max
    bad = -1e-9 if where == "below" else s_max + 1e-9
    with pytest.raises(StrokeRangeError) as exc:
        getattr(lk, method)(bad)
    err = exc.value
    assert err.value == bad
    assert err.lower == 0.0
    assert err.upper == s_max
    assert f"[0, {s_max:.10g}] m" in str(err), str(err)
    assert name in str(err)
    with pytest.raises(StrokeRangeError) as exc:
        getattr(lk, method)(np.array([0.3 * s_max, bad, 0.6 * s_max]))
    assert exc.value.value == bad


@pytest.mark.parametrize("name", LINKAGES)
@pytest.mark.parametrize("method", STROKE_METHODS)
def test_clip_true_clips_strokes(wrist, name, method):
    """clip=True evaluates a stroke below 0 or above S at the end of the range instead of raising."""
    lk = link(wrist, name)
    s_max = lk.stroke_max

    def val(x, **kw):
        out = getattr(lk, method)(x, **kw)
        return np.asarray([np.asarray(o, dtype=float) for o in out] if method == "derivatives" else out)

    np.testing.assert_array_equal(val(-0.01, clip=True), val(0.0))
    np.testing.assert_array_equal(val(s_max + 0.01, clip=True), val(s_max))
    assert lk.angle(np.array([-1.0, 0.5 * s_max, 1.0]), clip=True) == pytest.approx(
        [lk.angle_min, lk.angle(0.5 * s_max), lk.angle_max], abs=1e-12
    )


@pytest.mark.parametrize("name", LINKAGES)
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_input_raises_non_finite_error(wrist, name, bad):
    """NaN or ±inf raises NonFiniteError from the stroke maps (even with clip=True) and from stroke()."""
    lk = link(wrist, name)
    for method in [*STROKE_METHODS, "base_angle_derivatives"]:
        with pytest.raises(NonFiniteError):
            getattr(lk, method)(bad)
        with pytest.raises(NonFiniteError):
            getattr(lk, method)(np.array([0.01, bad]))
    with pytest.raises(NonFiniteError):
        lk.angle(bad, clip=True)
    with pytest.raises(NonFiniteError):
        lk.stroke(bad)
    with pytest.raises(NonFiniteError):
        lk.stroke(bad, clip=True)


@pytest.mark.parametrize("name", LINKAGES)
def test_angle_outside_limits_raises_joint_limit_error(wrist, name):
    """stroke() of an angle outside [angle_min, angle_max] raises JointLimitError; clip=True clips to 0 or S."""
    lk = link(wrist, name)
    for bad in (lk.angle_min - 1e-9, lk.angle_max + 1e-9):
        with pytest.raises(JointLimitError) as exc:
            lk.stroke(bad)
        assert exc.value.value == bad
        assert (exc.value.lower, exc.value.upper) == (lk.angle_min, lk.angle_max)
    assert lk.stroke(lk.angle_min - 0.1, clip=True) == pytest.approx(0.0, abs=1e-12)
    assert lk.stroke(lk.angle_max + 0.1, clip=True) == pytest.approx(lk.stroke_max, abs=1e-12)


# --- 5. construction ------------------------------------------------------------------------
def _length_for(d: float, c: float, phi_deg: float) -> float:
    """Side opposite the crank angle φ: √(d² + c² − 2·d·c·cos φ) [m]."""
    return math.sqrt(d**2 + c**2 - 2 * d * c * math.cos(math.radians(phi_deg)))


BAD_LINKAGES = {
    "l_equals_d_plus_c": ((0.2, 0.07, 0.27, -0.6, 0.6), "cannot close a triangle"),
    "l_above_d_plus_c": ((0.2, 0.07, 0.3, -0.6, 0.6), "cannot close a triangle"),
    "l_equals_d_minus_c": ((0.2, 0.07, 0.13, -0.6, 0.6), "cannot close a triangle"),
    "l_below_d_minus_c": ((0.2, 0.07, 0.1, -0.6, 0.6), "cannot close a triangle"),
    "l_below_c_minus_d": ((0.07, 0.2, 0.1, -0.6, 0.6), "cannot close a triangle"),
    "range_past_180deg": ((0.2, 0.07, _length_for(0.2, 0.07, 55.0), -0.6, 2.1), ">= 180 deg"),
    "dead_point_at_retraction": ((0.2, 0.07, _length_for(0.2, 0.07, 4.0), -0.6, 0.6), "dead point"),
    "dead_point_at_extension": ((0.2, 0.07, _length_for(0.2, 0.07, 105.0), -0.6, 0.6), "dead point"),
    "dead_transmission_angle": ((0.05, 1.0, _length_for(0.05, 1.0, 60.0), -0.5, 0.5), "transmission angle"),
    "zero_d": ((0.0, 0.07, 0.17, -0.6, 0.6), "d = 0.0 m"),
    "negative_c": ((0.2, -0.07, 0.17, -0.6, 0.6), "c = -0.07 m"),
    "zero_l": ((0.2, 0.07, 0.0, -0.6, 0.6), "l = 0.0 m"),
    "nan_l": ((0.2, 0.07, math.nan, -0.6, 0.6), "l = nan m"),
    "inf_d": ((math.inf, 0.07, 0.17, -0.6, 0.6), "d = inf m"),
    "unordered_range": ((0.2, 0.07, 0.17, 0.6, -0.6), "must be finite and ordered"),
    "empty_range": ((0.2, 0.07, 0.17, 0.6, 0.6), "must be finite and ordered"),
}


@pytest.mark.parametrize("case", sorted(BAD_LINKAGES))
def test_bad_geometry_raises_geometry_error(case):
    """TriangleLinkage refuses impossible triangles, ranges past 180°, dead points and non-positive lengths."""
    args, needle = BAD_LINKAGES[case]
    with pytest.raises(GeometryError) as exc:
        TriangleLinkage("test", *args)
    assert needle in str(exc.value), str(exc.value)


def test_dead_point_threshold_is_sin_0_1():
    """The dead-point check triggers at |sin φ| = 0.1: φ0 = 5.2° passes, φ0 = 5.6° with the same range is refused."""
    asin = math.degrees(math.asin(0.1))  # 5.739°
    ok = TriangleLinkage("ok", 0.2, 0.07, _length_for(0.2, 0.07, asin + 0.2), -0.6, 0.6)
    assert math.sin(ok.phi0) > 0.1
    with pytest.raises(GeometryError, match="dead point"):
        TriangleLinkage("bad", 0.2, 0.07, _length_for(0.2, 0.07, asin - 0.2), -0.6, 0.6)


def test_healthy_linkage_constructs():
    """A healthy TriangleLinkage constructs with φ0 from the law of cosines and a positive stroke."""
    lk = TriangleLinkage("t", 0.2, 0.07, _length_for(0.2, 0.07, 55.0), -0.6, 0.6)
    assert lk.phi0 == pytest.approx(math.radians(55.0), abs=1e-12)
    assert lk.stroke_max == pytest.approx(_length_for(0.2, 0.07, 55.0 + math.degrees(1.2)) - lk.l, abs=1e-12)
    assert lk.angle(lk.stroke_max) == pytest.approx(0.6, abs=1e-12)


def _pitch_crank(angle_deg: float) -> str:
    """O3 origin text for a crank angle ∠O1O2O3 of angle_deg at α = 0 (design otherwise unchanged)."""
    d = default_design()
    theta = math.atan2(-(d.b1 - d.e1), d.a1) + math.radians(angle_deg)
    return 'xyz="{}"'.format(
        " ".join(format_number(v) for v in (d.pitch_plane_x, d.c1 * math.cos(theta), d.c1 * math.sin(theta)))
    )


def _swing_crank(angle_deg: float) -> str:
    """O6 origin text for a crank angle ∠O5O4O6 of angle_deg about +y at β = 0 (design otherwise unchanged)."""
    d = default_design()
    u = np.array([-d.a2, d.e2]) / math.hypot(d.a2, d.e2)  # O4→O5 in the (x, z) plane
    p, r6 = math.radians(angle_deg), math.hypot(d.b2, d.c2)
    x = r6 * (u[0] * math.cos(p) + u[1] * math.sin(p))
    z = r6 * (-u[0] * math.sin(p) + u[1] * math.cos(p))
    return 'xyz="{}"'.format(" ".join(format_number(v) for v in (x, d.swing_plane_y, z)))


def test_crank_helpers_reproduce_shipped_pivots(urdf_text):
    """The O3/O6 helpers at 90° give the shipped URDF text (so each edit below changes one parameter)."""
    assert _pitch_crank(90.0) == O3_SHIPPED
    assert _swing_crank(90.0) == O6_SHIPPED
    assert O3_SHIPPED in urdf_text and O6_SHIPPED in urdf_text


@pytest.mark.parametrize(
    ("which", "angle_deg", "needle"),
    [
        ("pitch", 40.0, "pitch linkage comes near a dead point: |sin(crank angle phi)|"),
        ("pitch", 140.0, "pitch linkage comes near a dead point: |sin(crank angle phi)|"),
        ("swing", 34.0, "swing linkage comes near a dead point: |sin(crank angle phi)|"),
        ("swing", 144.0, "swing linkage comes near a dead point: |sin(transmission angle theta)|"),
    ],
)
def test_urdf_with_crank_near_dead_point_raises_geometry_error(
    urdf_text, edit_once, tmp_path, which, angle_deg, needle
):
    """A URDF whose crank keeps φ inside (0°, 180°) but brings |sin| below 0.1 at a stroke end fails to load."""
    old, new = (O3_SHIPPED, _pitch_crank(angle_deg)) if which == "pitch" else (O6_SHIPPED, _swing_crank(angle_deg))
    path_ = tmp_path / f"{which}_{angle_deg:g}.urdf"
    path_.write_text(edit_once(urdf_text, old, new))
    with pytest.raises(GeometryError) as exc:
        wristdyn.model.wrist.load(path_)
    assert needle in str(exc.value), str(exc.value)


@pytest.mark.parametrize(("which", "angle_deg"), [("pitch", 60.0), ("swing", 60.0)])
def test_urdf_with_moved_crank_loads_with_new_linkage(urdf_text, edit_once, tmp_path, which, angle_deg):
    """A moved crank that stays clear of dead points loads, with l from the law of cosines at the lower limit."""
    old, new = (O3_SHIPPED, _pitch_crank(angle_deg)) if which == "pitch" else (O6_SHIPPED, _swing_crank(angle_deg))
    path_ = tmp_path / f"{which}.urdf"
    path_.write_text(edit_once(urdf_text, old, new))
    w = wristdyn.model.wrist.load(path_)
    lk = link(w, which)
    lower = math.degrees(lk.angle_min)
    assert lk.l == pytest.approx(_length_for(lk.d, lk.c, angle_deg + lower), abs=1e-11)
    assert lk.phi0 == pytest.approx(math.radians(angle_deg + lower), abs=1e-9)


# --- 6. Pinocchio cross-checks ----------------------------------------------------------------
def _angle_at(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """Angle at vertex p of the triangle (p, a, b) [rad]."""
    u, v = a - p, b - p
    return math.atan2(np.linalg.norm(np.cross(u, v)), float(u @ v))


@pytest.mark.parametrize("name", LINKAGES)
def test_cylinder_length_and_triangle_angles_match_pinocchio_frames(wrist, samples, name):
    """|O1O3| (|O5O6|) from frame_position equals length(stroke(α)) (β) to 1e-12; θ, χ, φ match the frames."""
    lk = link(wrist, name)
    base, crank, rod = PIVOTS[name]
    for q, _, _ in samples():
        angle = q[0] if name == "pitch" else q[1]
        x = lk.stroke(angle)
        pa, pc, pr = (wrist.frame_position(f, q) for f in (base, crank, rod))
        assert np.linalg.norm(pr - pa) == pytest.approx(lk.length(x), abs=1e-12)
        assert _angle_at(pr, pa, pc) == pytest.approx(lk.transmission_angle(x), abs=1e-10)
        assert _angle_at(pa, pc, pr) == pytest.approx(float(lk.base_angle_derivatives(x)[0]), abs=1e-10)
        assert _angle_at(pc, pa, pr) == pytest.approx(lk.phi0 + angle - lk.angle_min, abs=1e-10)
        assert np.linalg.norm(pc - pa) == pytest.approx(lk.d, abs=1e-12)
        assert np.linalg.norm(pr - pc) == pytest.approx(lk.c, abs=1e-12)


# --- 7. actuator ↔ joint ----------------------------------------------------------------------
def test_joint_actuator_round_trips(wrist, samples, actuator_samples):
    """joint_from_actuator ∘ actuator_from_joint == identity both ways (1e-12), and θm = γ exactly."""
    for q, _, _ in samples():
        s = wrist.actuator_from_joint(q)
        assert s.shape == (3,)
        assert s[2] == q[2]
        assert s[0] == wrist.linkage.pitch.stroke(q[0])
        assert s[1] == wrist.linkage.swing.stroke(q[1])
        np.testing.assert_allclose(wrist.joint_from_actuator(s), q, rtol=0, atol=1e-12)
    for s, _, _ in actuator_samples():
        q = wrist.joint_from_actuator(s)
        assert q[2] == s[2]
        np.testing.assert_allclose(wrist.actuator_from_joint(q), s, rtol=0, atol=1e-12)


def test_check_actuator_clips_and_accepts_lists(wrist):
    """check_actuator returns a float (3,) copy; clip=True clips strokes into [0, S] and leaves θm alone."""
    s_max = (wrist.linkage.pitch.stroke_max, wrist.linkage.swing.stroke_max)
    given = [0.01, 0.02, 7.0]
    out = wrist.check_actuator(given)
    assert out.dtype == float and out.shape == (3,)
    np.testing.assert_array_equal(out, given)
    np.testing.assert_array_equal(wrist.check_actuator([-0.5, 0.5, -7.0], clip=True), [0.0, s_max[1], -7.0])
    np.testing.assert_allclose(
        wrist.joint_from_actuator([-0.5, 0.5, 1.0], clip=True),
        [wrist.geometry.alpha_min, wrist.geometry.beta_max, 1.0],
        rtol=0,
        atol=1e-12,
    )


# --- 8. velocity and acceleration maps -----------------------------------------------------------
def test_velocity_map_matches_finite_differences(wrist, actuator_samples):
    """q̇ = D·ṡ equals central differences of joint_from_actuator along ṡ; actuator_velocity_from_joint inverts it."""
    h = 1e-6
    for s, sd, _ in actuator_samples():
        qd = wrist.joint_velocity_from_actuator(s, sd)
        d, _ = wrist.actuator_ratio(s)
        assert d[2] == 1.0
        assert (d[0], d[1]) == (wrist.linkage.pitch.ratio(s[0]), wrist.linkage.swing.ratio(s[1]))
        expected = (wrist.joint_from_actuator(s + h * sd) - wrist.joint_from_actuator(s - h * sd)) / (2 * h)
        np.testing.assert_allclose(qd, expected, rtol=1e-7, atol=1e-10)
        q = wrist.joint_from_actuator(s)
        np.testing.assert_allclose(wrist.actuator_velocity_from_joint(q, qd), sd, rtol=1e-12, atol=1e-15)


def test_acceleration_map_matches_second_differences(wrist, actuator_samples):
    """q̈ = D·s̈ + Ḋ·ṡ equals second differences of q(s(t)), s(t) = s + tṡ + ½t²s̈; the joint-side map inverts it."""
    h = 1e-3
    for s, sd, sdd in actuator_samples():
        qdd = wrist.joint_acceleration_from_actuator(s, sd, sdd)
        q_p, q_0, q_m = (wrist.joint_from_actuator(path(s, sd, sdd, t)[0]) for t in (h, 0.0, -h))
        np.testing.assert_allclose(qdd, (q_p - 2 * q_0 + q_m) / h**2, rtol=1e-5, atol=1e-6)
        _, dd = wrist.actuator_ratio(s)
        assert (dd[0], dd[1], dd[2]) == (
            wrist.linkage.pitch.ratio_derivative(s[0]),
            wrist.linkage.swing.ratio_derivative(s[1]),
            0.0,
        )
        q, qd = q_0, wrist.joint_velocity_from_actuator(s, sd)
        np.testing.assert_allclose(wrist.actuator_acceleration_from_joint(q, qd, qdd), sdd, rtol=1e-10, atol=1e-12)


# --- 9. stroke Jacobian -----------------------------------------------------------------------------
def test_stroke_jacobian_is_tool_jacobian_times_ratios(wrist, actuator_samples):
    """stroke_jacobian(x) == tool_jacobian(q)[:3, :2] @ diag(D1, D2) to 1e-12."""
    for s, _, _ in actuator_samples():
        d, _ = wrist.actuator_ratio(s)
        jac = wrist.stroke_jacobian(s[:2])
        assert jac.shape == (3, 2)
        expected = wrist.tool_jacobian(wrist.joint_from_actuator(s))[:3, :2] @ np.diag(d[:2])
        np.testing.assert_allclose(jac, expected, rtol=0, atol=1e-12)


def test_stroke_jacobian_matches_finite_differences(wrist, actuator_samples):
    """stroke_jacobian columns equal central differences of tool_position(joint_from_actuator(s)) in x1, x2."""
    h = 1e-6
    for s, _, _ in actuator_samples():
        cols = [
            (
                wrist.tool_position(wrist.joint_from_actuator(s + h * e))
                - wrist.tool_position(wrist.joint_from_actuator(s - h * e))
            )
            / (2 * h)
            for e in EYE3[:2]
        ]
        np.testing.assert_allclose(wrist.stroke_jacobian(s[:2]), np.column_stack(cols), rtol=0, atol=1e-8)


def test_stroke_jacobian_matches_corrected_eq8(wrist, actuator_samples):
    """stroke_jacobian equals eq. (8) with E7 written out (J22 = +l0·D2·sin T1·sin T2), T from eqs. (3)/(4)+E4."""
    l0 = wrist.geometry.l0
    for s, _, _ in actuator_samples():
        t1, t2 = wrist.linkage.pitch.angle(s[0]), wrist.linkage.swing.angle(s[1])
        d1, d2 = wrist.linkage.pitch.ratio(s[0]), wrist.linkage.swing.ratio(s[1])
        c1, s1, c2, s2 = math.cos(t1), math.sin(t1), math.cos(t2), math.sin(t2)
        expected = np.array(
            [
                [0.0, l0 * d2 * c2],
                [-l0 * d1 * c1 * c2, l0 * d2 * s1 * s2],
                [-l0 * d1 * s1 * c2, -l0 * d2 * c1 * s2],
            ]
        )
        jac = wrist.stroke_jacobian(s[:2])
        np.testing.assert_allclose(jac, expected, rtol=0, atol=1e-12)
        printed_j22 = -l0 * d1 * c1 * c2
        assert abs(jac[1, 1] - printed_j22) > 1e-3


# --- 10. actuator dynamics without cylinder bodies -------------------------------------------------
def test_actuator_dynamics_equals_mapped_inverse_dynamics(wrist, actuator_samples):
    """M_s·s̈ + C_s·ṡ + G_s == D·inverse_dynamics(q, q̇, q̈) at consistent states (cylinder_inertia=False)."""
    for s, sd, sdd in actuator_samples():
        q, qd, qdd = joint_state(wrist, s, sd, sdd)
        d, _ = wrist.actuator_ratio(s)
        m_s, c_s, g_s = wrist.actuator_dynamics(s, sd, cylinder_inertia=False)
        expected = d * wrist.inverse_dynamics(q, qd, qdd)
        np.testing.assert_allclose(m_s @ sdd + c_s @ sd + g_s, expected, rtol=1e-10, atol=1e-9)
        np.testing.assert_allclose(
            wrist.actuator_forces(s, sd, sdd, cylinder_inertia=False), expected, rtol=1e-10, atol=1e-9
        )


def test_actuator_mass_and_gravity_are_d_m_d_and_d_g(wrist, actuator_samples):
    """Without cylinder bodies M_s == D·M·D and G_s == D·G (D diagonal) to 1e-12 relative."""
    for s, sd, _ in actuator_samples():
        q = wrist.joint_from_actuator(s)
        d, _ = wrist.actuator_ratio(s)
        m_s, _, g_s = wrist.actuator_dynamics(s, sd, cylinder_inertia=False)
        np.testing.assert_allclose(m_s, np.diag(d) @ wrist.mass_matrix(q) @ np.diag(d), rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(g_s, d * wrist.gravity(q), rtol=1e-12, atol=1e-12)


def test_actuator_coriolis_is_projected_pinocchio_coriolis(wrist, actuator_samples):
    """Without cylinder bodies C_s == D·(M·Ḋ + C·D) with Pinocchio's C (the generated kernel's massless path), 1e-12."""
    for s, sd, _ in actuator_samples():
        q = wrist.joint_from_actuator(s)
        d, dd = wrist.actuator_ratio(s)
        qd = d * sd
        m, c = wrist.mass_matrix(q), wrist.coriolis_matrix(q, qd)
        expected = np.diag(d) @ (m @ np.diag(dd * sd) + c @ np.diag(d))
        _, c_s, _ = wrist.actuator_dynamics(s, sd, cylinder_inertia=False)
        np.testing.assert_allclose(c_s, expected, rtol=1e-12, atol=1e-12 * np.abs(expected).max())


@pytest.mark.parametrize("which", ["plain", "damped"])
def test_actuator_power_balance(wrist, damped, actuator_samples, which):
    """Virtual work: ṡᵀF == q̇ᵀτ, F = actuator_forces (no cylinder bodies), τ = inverse_dynamics, damping included."""
    w = wrist if which == "plain" else damped
    for s, sd, sdd in actuator_samples(w=w):
        q, qd, qdd = joint_state(w, s, sd, sdd)
        forces = w.actuator_forces(s, sd, sdd, cylinder_inertia=False)
        tau = w.inverse_dynamics(q, qd, qdd)
        assert float(sd @ forces) == pytest.approx(float(qd @ tau), rel=1e-10, abs=1e-10)


def test_damping_adds_d_b_d_sd(wrist, damped, actuator_samples):
    """Joint damping B adds exactly D·B·D·ṡ to the actuator forces (both cylinder_inertia settings)."""
    b = np.array(DAMPING)
    for s, sd, sdd in actuator_samples():
        d, _ = wrist.actuator_ratio(s)
        for ci in (False, True):
            diff = damped.actuator_forces(s, sd, sdd, cylinder_inertia=ci) - wrist.actuator_forces(
                s, sd, sdd, cylinder_inertia=ci
            )
            np.testing.assert_allclose(diff, d * b * d * sd, rtol=1e-9, atol=1e-10)


# --- 11. structure of M_s, C_s, G_s --------------------------------------------------------------
@pytest.mark.parametrize("ci", [False, True])
def test_actuator_mass_matrix_is_symmetric_positive_definite(wrist, actuator_samples, ci):
    """M_s is symmetric (1e-12 relative) and positive definite."""
    for s, sd, _ in actuator_samples():
        m_s, _, _ = wrist.actuator_dynamics(s, sd, cylinder_inertia=ci)
        np.testing.assert_allclose(m_s, m_s.T, rtol=0, atol=1e-12 * np.abs(m_s).max())
        assert np.linalg.eigvalsh(m_s).min() > 0.0


@pytest.mark.parametrize("ci", [False, True])
def test_actuator_mdot_minus_2c_is_skew_symmetric(wrist, actuator_samples, ci):
    """Ṁ_s − 2C_s is skew-symmetric, with Ṁ_s by central differences of M_s along ṡ."""
    h = 1e-6
    for s, sd, _ in actuator_samples():
        m_p = wrist.actuator_dynamics(s + h * sd, sd, cylinder_inertia=ci)[0]
        m_m = wrist.actuator_dynamics(s - h * sd, sd, cylinder_inertia=ci)[0]
        _, c_s, _ = wrist.actuator_dynamics(s, sd, cylinder_inertia=ci)
        a = (m_p - m_m) / (2 * h) - 2 * c_s
        scale = np.abs(c_s).max()
        assert scale > 0.0
        np.testing.assert_allclose(a + a.T, np.zeros((3, 3)), rtol=0, atol=1e-7 * scale)


@pytest.mark.parametrize("ci", [False, True])
def test_actuator_gravity_is_gradient_of_potential(wrist, actuator_samples, ci):
    """G_s equals the central-difference gradient in s of the potential energy (augmented tree if cylinder_inertia)."""
    h = 1e-6
    for s, sd, _ in actuator_samples():
        _, _, g_s = wrist.actuator_dynamics(s, sd, cylinder_inertia=ci)
        grad = [(potential(wrist, s + h * e, ci) - potential(wrist, s - h * e, ci)) / (2 * h) for e in EYE3]
        np.testing.assert_allclose(g_s, grad, rtol=1e-7, atol=1e-7)


@pytest.mark.parametrize("ci", [False, True])
def test_actuator_energy_balance(wrist, actuator_samples, ci):
    """d/dt(½ṡᵀM_sṡ + V) == ṡᵀF along s(t) = s + tṡ + ½t²s̈, F = actuator_forces(s, ṡ, s̈) (central differences)."""
    h = 1e-5

    def energy(t, s, sd, sdd):
        st, sdt = path(s, sd, sdd, t)
        m_s = wrist.actuator_dynamics(st, sdt, cylinder_inertia=ci)[0]
        return 0.5 * float(sdt @ m_s @ sdt) + potential(wrist, st, ci)

    for s, sd, sdd in actuator_samples():
        de_dt = (energy(h, s, sd, sdd) - energy(-h, s, sd, sdd)) / (2 * h)
        power = float(sd @ wrist.actuator_forces(s, sd, sdd, cylinder_inertia=ci))
        assert de_dt == pytest.approx(power, rel=1e-6, abs=1e-7)


# --- 12. augmented tree --------------------------------------------------------------------------
@pytest.mark.parametrize("name", LINKAGES)
def test_augmented_tree_closes_its_loops(wrist, actuator_samples, name):
    """At y = coordinates(s) the rod end frame coincides with its pivot (O3/O6) to 1e-12, and y holds q and x."""
    cb = wrist.cylinder_bodies
    model, data = cb.model, cb.model.createData()
    rod_end, pivot = model.getFrameId(f"{name}_rod_end"), model.getFrameId(PIVOTS[name][2])
    rod_q = model.joints[model.getJointId(f"{name}_rod")].idx_q
    for s, _, _ in actuator_samples():
        y, _, _ = augmented_state(wrist, s)
        q = wrist.joint_from_actuator(s)
        np.testing.assert_allclose(y[:4], wrist.pinocchio_configuration(q), rtol=0, atol=1e-15)
        assert y[rod_q] == s[0 if name == "pitch" else 1]
        pin.framesForwardKinematics(model, data, y)
        np.testing.assert_allclose(data.oMf[rod_end].translation, data.oMf[pivot].translation, rtol=0, atol=1e-12)
        np.testing.assert_allclose(
            data.oMf[pivot].translation, wrist.frame_position(PIVOTS[name][2], q), rtol=0, atol=1e-12
        )


@pytest.mark.parametrize("name", LINKAGES)
def test_augmented_velocity_map_closes_the_loops(wrist, actuator_samples, name):
    """With v = S·ṡ the rod end's linear velocity (LOCAL_WORLD_ALIGNED) equals its pivot's to 1e-10."""
    cb = wrist.cylinder_bodies
    model, data = cb.model, cb.model.createData()
    rod_end, pivot = model.getFrameId(f"{name}_rod_end"), model.getFrameId(PIVOTS[name][2])
    for s, sd, _ in actuator_samples():
        y, _, v = augmented_state(wrist, s, sd)
        pin.forwardKinematics(model, data, y, v)
        pin.updateFramePlacements(model, data)
        v_rod = pin.getFrameVelocity(model, data, rod_end, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED).linear
        v_piv = pin.getFrameVelocity(model, data, pivot, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED).linear
        assert np.linalg.norm(v_piv) > 1e-3
        np.testing.assert_allclose(v_rod, v_piv, rtol=0, atol=1e-10)


def test_velocity_map_derivative_matches_finite_differences(wrist, actuator_samples):
    """velocity_map_derivative(s, ṡ) equals central differences of S(s) along ṡ."""
    cb = wrist.cylinder_bodies
    h = 1e-6
    for s, sd, _ in actuator_samples():
        s_p = augmented_state(wrist, s + h * sd)[1]
        s_m = augmented_state(wrist, s - h * sd)[1]
        np.testing.assert_allclose(cb.velocity_map_derivative(s, sd), (s_p - s_m) / (2 * h), rtol=1e-6, atol=1e-7)


def test_coordinates_returns_independent_arrays(wrist):
    """coordinates(s) returns fresh arrays: a later call does not change them, and writing them changes nothing."""
    cb = wrist.cylinder_bodies
    s1, s2 = np.array([0.01, 0.02, 0.3]), np.array([0.05, 0.06, 1.0])
    y1, big_s1, _ = cb.coordinates(s1)
    y1_copy, big_s1_copy = y1.copy(), big_s1.copy()
    cb.coordinates(s2)
    np.testing.assert_array_equal(y1, y1_copy)
    np.testing.assert_array_equal(big_s1, big_s1_copy)


# --- 13. the cylinders' own bodies ------------------------------------------------------------------
def test_cylinder_inertia_adds_positive_semidefinite_mass(wrist, actuator_samples):
    """M_s(True) − M_s(False) is positive semi-definite, nonzero on the stroke diagonal, and zero for roll."""
    for s, sd, _ in actuator_samples():
        m_t = wrist.actuator_dynamics(s, sd, cylinder_inertia=True)[0]
        m_f = wrist.actuator_dynamics(s, sd, cylinder_inertia=False)[0]
        delta = m_t - m_f
        assert np.linalg.eigvalsh(delta).min() > -1e-12 * np.abs(delta).max()
        assert delta[0, 0] > 0.1 and delta[1, 1] > 0.1
        np.testing.assert_allclose(delta[2], 0.0, atol=1e-12)


def _cylinder_state(wrist: wristdyn.Wrist, name: str, s: np.ndarray):
    """Axis unit vector, barrel and rod centres of mass of a cylinder, all from the wrist's pivot frames."""
    q = wrist.joint_from_actuator(s)
    cyl = wrist.cylinders[name]
    a, b = wrist.frame_position(cyl.base_pivot, q), wrist.frame_position(cyl.rod_pivot, q)
    u = (b - a) / np.linalg.norm(b - a)
    return u, a + cyl.barrel_com * u, b - cyl.rod_com * u


def _cylinder_energies(wrist: wristdyn.Wrist, s: np.ndarray, sd: np.ndarray, h: float = 1e-7):
    """Kinetic and potential energy of the barrels and rods, computed from the wrist's pivot frames only."""
    g = wrist.gravity_vector
    q, qd = wrist.joint_from_actuator(s), wrist.joint_velocity_from_actuator(s, sd)
    kinetic, pot = 0.0, 0.0
    for name in LINKAGES:
        cyl = wrist.cylinders[name]
        u, c_barrel, c_rod = _cylinder_state(wrist, name, s)
        u_p, cb_p, cr_p = _cylinder_state(wrist, name, s + h * sd)
        u_m, cb_m, cr_m = _cylinder_state(wrist, name, s - h * sd)
        u_dot = (u_p - u_m) / (2 * h)
        if name == "pitch":  # barrel on the base, turning about x0
            carrier, normal = np.zeros(3), np.array([1.0, 0.0, 0.0])
        else:  # barrel on the pitch link (ω = α̇·x0), turning about the swing axis
            carrier, normal = np.array([qd[0], 0.0, 0.0]), wrist.tool_jacobian(q)[3:, 1]
        psi_dot = float((u_dot - np.cross(carrier, u)) @ np.cross(normal, u))
        omega = carrier + psi_dot * normal
        w_axial = float(omega @ u)
        w_perp_sq = float(omega @ omega) - w_axial**2
        for mass, c, cp, cm, i_tr, i_ax in (
            (cyl.barrel_mass, c_barrel, cb_p, cb_m, cyl.barrel_inertia, cyl.barrel_axial_inertia),
            (cyl.rod_mass, c_rod, cr_p, cr_m, cyl.rod_inertia, cyl.rod_axial_inertia),
        ):
            v = (cp - cm) / (2 * h)
            kinetic += 0.5 * mass * float(v @ v) + 0.5 * (i_ax * w_axial**2 + i_tr * w_perp_sq)
            pot -= mass * float(g @ c)
    return kinetic, pot


def test_cylinder_kinetic_energy_matches_pivot_frames(wrist, actuator_samples):
    """½ṡᵀ(M_s(True) − M_s(False))ṡ equals the barrels' and rods' kinetic energy built from the pivot frames."""
    for s, sd, _ in actuator_samples():
        delta = (
            wrist.actuator_dynamics(s, sd, cylinder_inertia=True)[0]
            - wrist.actuator_dynamics(s, sd, cylinder_inertia=False)[0]
        )
        kinetic, _ = _cylinder_energies(wrist, s, sd)
        assert kinetic > 0.0
        assert 0.5 * float(sd @ delta @ sd) == pytest.approx(kinetic, rel=1e-6)


def test_cylinder_weight_changes_gravity_by_its_potential_gradient(wrist, actuator_samples):
    """G_s(True) − G_s(False) is nonzero and is the gradient of the cylinders' weight potential from pivot frames."""
    h = 1e-6
    zero = np.zeros(3)
    for s, sd, _ in actuator_samples():
        delta = (
            wrist.actuator_dynamics(s, sd, cylinder_inertia=True)[2]
            - wrist.actuator_dynamics(s, sd, cylinder_inertia=False)[2]
        )
        grad = [
            (_cylinder_energies(wrist, s + h * e, zero)[1] - _cylinder_energies(wrist, s - h * e, zero)[1]) / (2 * h)
            for e in EYE3
        ]
        assert abs(delta[0]) > 1.0 and abs(delta[1]) > 1.0
        np.testing.assert_allclose(delta, grad, rtol=1e-6, atol=1e-6)


def test_cylinder_bodies_property(wrist, urdf_text, edit_once, tmp_path):
    """wrist.cylinder_bodies is the 7-DOF augmented tree; without <cylinder> data it is None and True is refused."""
    cb = wrist.cylinder_bodies
    assert (cb.model.nq, cb.model.nv) == (8, 7)
    assert [j.name for j in cb.joints] == ["pitch", "swing"]
    start = urdf_text.index("    <cylinder ")
    end = urdf_text.index("  </wristdyn>")
    path_ = tmp_path / "no_cylinders.urdf"
    path_.write_text(edit_once(urdf_text, urdf_text[start:end], ""))
    bare = wristdyn.model.wrist.load(path_)
    assert bare.cylinder_bodies is None
    s, sd = np.array([0.03, 0.04, 0.5]), np.array([0.02, -0.03, 0.4])
    with pytest.raises(ModelError, match="cylinder_inertia = True"):
        bare.actuator_dynamics(s, sd, cylinder_inertia=True)
    np.testing.assert_allclose(
        bare.actuator_dynamics(s, sd, cylinder_inertia=False)[0],
        wrist.actuator_dynamics(s, sd, cylinder_inertia=False)[0],
        rtol=1e-14,
    )


# --- 14. forces ↔ accelerations ---------------------------------------------------------------------
F_TOOL = {"none": None, "force": np.array([12.0, -7.0, 25.0]), "wrench": np.array([12.0, -7.0, 25.0, 1.5, -2.0, 0.8])}


@pytest.mark.parametrize("load", sorted(F_TOOL))
@pytest.mark.parametrize("ci", [False, True])
@pytest.mark.parametrize("which", ["plain", "damped"])
def test_actuator_forces_and_acceleration_invert_each_other(wrist, damped, actuator_samples, load, ci, which):
    """actuator_acceleration(actuator_forces(s̈)) == s̈ and actuator_forces(actuator_acceleration(F)) == F."""
    w = wrist if which == "plain" else damped
    f_tool = F_TOOL[load]
    for s, sd, sdd in actuator_samples(n=10, w=w):
        forces = w.actuator_forces(s, sd, sdd, f_tool=f_tool, cylinder_inertia=ci)
        back = w.actuator_acceleration(s, sd, forces, f_tool=f_tool, cylinder_inertia=ci)
        np.testing.assert_allclose(back, sdd, rtol=1e-9, atol=1e-10)
        given = np.array([150.0, -80.0, 2.0])
        acc = w.actuator_acceleration(s, sd, given, f_tool=f_tool, cylinder_inertia=ci)
        np.testing.assert_allclose(
            w.actuator_forces(s, sd, acc, f_tool=f_tool, cylinder_inertia=ci), given, rtol=1e-9, atol=1e-9
        )


def test_default_cylinder_inertia_is_true(wrist, actuator_samples):
    """actuator_dynamics and actuator_forces include the cylinders' own bodies by default."""
    for s, sd, sdd in actuator_samples(n=3):
        for got, want in zip(
            wrist.actuator_dynamics(s, sd), wrist.actuator_dynamics(s, sd, cylinder_inertia=True), strict=True
        ):
            np.testing.assert_array_equal(got, want)
        np.testing.assert_array_equal(
            wrist.actuator_forces(s, sd, sdd), wrist.actuator_forces(s, sd, sdd, cylinder_inertia=True)
        )


# --- 15. tool load in actuator space ----------------------------------------------------------------
@pytest.mark.parametrize("ci", [False, True])
def test_tool_load_maps_through_d_and_jacobian(wrist, actuator_samples, ci):
    """F_with − F_without == −D·(J[:3]ᵀ·f) for a force and −D·(Jᵀ·w) for a wrench."""
    force, wrench = F_TOOL["force"], F_TOOL["wrench"]
    for s, sd, sdd in actuator_samples():
        q = wrist.joint_from_actuator(s)
        d, _ = wrist.actuator_ratio(s)
        jac = wrist.tool_jacobian(q)
        f0 = wrist.actuator_forces(s, sd, sdd, cylinder_inertia=ci)
        f_force = wrist.actuator_forces(s, sd, sdd, f_tool=force, cylinder_inertia=ci)
        f_wrench = wrist.actuator_forces(s, sd, sdd, f_tool=wrench, cylinder_inertia=ci)
        np.testing.assert_allclose(f_force - f0, -d * (jac[:3].T @ force), rtol=1e-10, atol=1e-9)
        np.testing.assert_allclose(f_wrench - f0, -d * (jac.T @ wrench), rtol=1e-10, atol=1e-9)


def test_tool_force_does_virtual_work_through_stroke_jacobian(wrist, actuator_samples):
    """A pure tool force f changes the rod forces by −J_sᵀ·f (J_s = stroke_jacobian) and the roll torque not at all."""
    force = F_TOOL["force"]
    for s, sd, sdd in actuator_samples():
        f0 = wrist.actuator_forces(s, sd, sdd, cylinder_inertia=False)
        f1 = wrist.actuator_forces(s, sd, sdd, f_tool=force, cylinder_inertia=False)
        np.testing.assert_allclose((f1 - f0)[:2], -wrist.stroke_jacobian(s[:2]).T @ force, rtol=1e-10, atol=1e-9)
        assert abs((f1 - f0)[2]) < 1e-12


# --- 16. input errors in actuator space --------------------------------------------------------------
def _actuator_calls(wrist, s, sd=None, sdd=None):
    """Every actuator-space call with the given s (and valid rates unless given)."""
    sd = np.array([0.02, -0.03, 0.4]) if sd is None else sd
    sdd = np.array([0.1, 0.2, -0.5]) if sdd is None else sdd
    return {
        "check_actuator": lambda: wrist.check_actuator(s),
        "joint_from_actuator": lambda: wrist.joint_from_actuator(s),
        "actuator_ratio": lambda: wrist.actuator_ratio(s),
        "joint_velocity_from_actuator": lambda: wrist.joint_velocity_from_actuator(s, sd),
        "joint_acceleration_from_actuator": lambda: wrist.joint_acceleration_from_actuator(s, sd, sdd),
        "actuator_dynamics_false": lambda: wrist.actuator_dynamics(s, sd, cylinder_inertia=False),
        "actuator_dynamics_true": lambda: wrist.actuator_dynamics(s, sd, cylinder_inertia=True),
        "actuator_forces": lambda: wrist.actuator_forces(s, sd, sdd),
        "actuator_acceleration": lambda: wrist.actuator_acceleration(s, sd, np.ones(3)),
        "stroke_jacobian": lambda: wrist.stroke_jacobian(s[:2]),
    }


CALLS = sorted(_actuator_calls(None, np.zeros(3)))


@pytest.mark.parametrize("call", CALLS)
@pytest.mark.parametrize("bad", ["x1_low", "x1_high", "x2_low", "x2_high"])
def test_out_of_range_actuator_raises_stroke_range_error(wrist, call, bad):
    """A stroke outside [0, S] in s raises StrokeRangeError naming that stroke, from every actuator-space call."""
    s = np.array([0.03, 0.04, 0.5])
    k = 0 if bad.startswith("x1") else 1
    lk = wrist.linkage.pitch if k == 0 else wrist.linkage.swing
    s[k] = -1e-6 if bad.endswith("low") else lk.stroke_max + 1e-6
    with pytest.raises(StrokeRangeError) as exc:
        _actuator_calls(wrist, s)[call]()
    assert exc.value.value == s[k]
    assert exc.value.upper == lk.stroke_max
    assert lk.name in str(exc.value)


def test_actuator_from_joint_refuses_angles_outside_limits(wrist):
    """actuator_from_joint raises JointLimitError for α or β outside the limits; clip=True gives the stroke ends."""
    g = wrist.geometry
    with pytest.raises(JointLimitError):
        wrist.actuator_from_joint([g.alpha_max + 0.01, 0.1, 0.2])
    with pytest.raises(JointLimitError):
        wrist.actuator_from_joint([0.1, g.beta_min - 0.01, 0.2])
    np.testing.assert_allclose(
        wrist.actuator_from_joint([g.alpha_max + 0.01, g.beta_min - 0.01, 0.2], clip=True),
        [wrist.linkage.pitch.stroke_max, 0.0, 0.2],
        rtol=0,
        atol=1e-12,
    )


@pytest.mark.parametrize("call", CALLS)
@pytest.mark.parametrize("shape", [(2,), (4,), (3, 1), ()])
def test_wrong_s_shape_raises_input_shape_error(wrist, call, shape):
    """An s of shape other than (3,) (x other than (2,) for stroke_jacobian) raises InputShapeError."""
    s = np.full(shape, 0.03)
    if call == "stroke_jacobian":
        s = np.full((3,) if shape == (2,) else shape, 0.03)
        with pytest.raises(InputShapeError):
            wrist.stroke_jacobian(s)
        return
    with pytest.raises(InputShapeError):
        _actuator_calls(wrist, s)[call]()


@pytest.mark.parametrize("which", ["sd", "sdd", "forces", "qd", "qdd"])
def test_wrong_rate_shapes_raise_input_shape_error(wrist, which):
    """ṡ, s̈, the forces and the joint-side rates must have shape (3,)."""
    s, sd, sdd = np.array([0.03, 0.04, 0.5]), np.array([0.02, -0.03, 0.4]), np.array([0.1, 0.2, -0.5])
    q = wrist.joint_from_actuator(s)
    bad = np.ones(2)
    calls = {
        "sd": [
            lambda: wrist.joint_velocity_from_actuator(s, bad),
            lambda: wrist.actuator_dynamics(s, bad, cylinder_inertia=False),
            lambda: wrist.actuator_dynamics(s, bad, cylinder_inertia=True),
            lambda: wrist.actuator_forces(s, bad, sdd),
        ],
        "sdd": [
            lambda: wrist.joint_acceleration_from_actuator(s, sd, bad),
            lambda: wrist.actuator_forces(s, sd, bad),
        ],
        "forces": [lambda: wrist.actuator_acceleration(s, sd, bad)],
        "qd": [lambda: wrist.actuator_velocity_from_joint(q, bad)],
        "qdd": [lambda: wrist.actuator_acceleration_from_joint(q, sd, bad)],
    }
    for fn in calls[which]:
        with pytest.raises(InputShapeError):
            fn()


@pytest.mark.parametrize(
    ("call", "where"), [(c, k) for c in CALLS for k in range(3) if not (c == "stroke_jacobian" and k == 2)]
)
@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_non_finite_actuator_raises_non_finite_error(wrist, call, where, bad):
    """NaN or inf anywhere in s raises NonFiniteError (θm included; stroke_jacobian only sees x1, x2)."""
    s = np.array([0.03, 0.04, 0.5])
    s[where] = bad
    with pytest.raises(NonFiniteError):
        _actuator_calls(wrist, s)[call]()


@pytest.mark.parametrize("which", ["sd", "sdd", "forces", "f_tool"])
def test_non_finite_rates_raise_non_finite_error(wrist, which):
    """NaN in ṡ, s̈, the forces or the tool load raises NonFiniteError."""
    s, sd, sdd = np.array([0.03, 0.04, 0.5]), np.array([0.02, -0.03, 0.4]), np.array([0.1, 0.2, -0.5])
    nan3 = np.array([0.1, math.nan, 0.2])
    calls = {
        "sd": [lambda: wrist.actuator_forces(s, nan3, sdd), lambda: wrist.joint_velocity_from_actuator(s, nan3)],
        "sdd": [
            lambda: wrist.actuator_forces(s, sd, nan3),
            lambda: wrist.joint_acceleration_from_actuator(s, sd, nan3),
        ],
        "forces": [lambda: wrist.actuator_acceleration(s, sd, nan3)],
        "f_tool": [
            lambda: wrist.actuator_forces(s, sd, sdd, f_tool=nan3),
            lambda: wrist.actuator_acceleration(s, sd, np.ones(3), f_tool=nan3),
        ],
    }
    for fn in calls[which]:
        with pytest.raises(NonFiniteError):
            fn()


def test_velocity_map_derivative_layout_is_structural(wrist, monkeypatch):
    """Ṡ's column layout comes from the tree's structure, not from S's values (dχ/dx = 0 keeps its column)."""
    cb = wrist.cylinder_bodies
    swing = cb.joints[1].linkage
    original = type(swing).unchecked

    def zero_dchi(self, x):  # the swing barrel's dχ/dx exactly zero, as it is analytically at x2 = 0
        out = original(self, x)
        return (*out[:4], 0.0, out[5]) if self is swing else out

    monkeypatch.setattr(type(swing), "unchecked", zero_dchi)
    s, sd = np.array([0.03, 0.02, 0.2]), np.array([0.1, 0.2, 0.3])
    sdot = cb.velocity_map_derivative(s, sd)
    swing_barrel_v = cb.model.joints[cb.joints[1].barrel_joint].idx_v
    assert sdot[swing_barrel_v, 0] == 0.0
    assert sdot[swing_barrel_v, 1] != 0.0


def test_compiled_actuator_dynamics_equals_reference(wrist, rng):
    """The generated-kernel actuator_dynamics equals the Pinocchio projection: M_s, G_s, C_s·ṡ to 1e-10, and C_s."""
    cb = wrist.cylinder_bodies
    for _ in range(10):
        s = np.array(
            [
                rng.uniform(0.05, 0.95) * cb.joints[0].linkage.stroke_max,
                rng.uniform(0.05, 0.95) * cb.joints[1].linkage.stroke_max,
                rng.uniform(-3.0, 3.0),
            ]
        )
        sd = rng.uniform(-0.1, 0.1, 3) + np.array([0.02, -0.03, 0.5])
        m_ref, c_ref, g_ref = cb.dynamics(s, sd)
        m_s, c_s, g_s = cb.fast_dynamics(s, sd)
        np.testing.assert_allclose(m_s, m_ref, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(g_s, g_ref, rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(c_s @ sd, c_ref @ sd, rtol=1e-9, atol=1e-10)
        np.testing.assert_allclose(c_s, c_ref, rtol=1e-8, atol=1e-9)


def test_compiled_coordinates_equal_python_reference(wrist, rng):
    """The compiled augmented_coordinates equals coordinates_unchecked (y, S, second) and fills v = S·ṡ."""
    from wristdyn.linkage.compiled_linkage import augmented_coordinates

    cb = wrist.cylinder_bodies
    for _ in range(10):
        s = np.array([rng.uniform(0.0, 0.077), rng.uniform(0.0, 0.091), rng.uniform(-3.0, 3.0)])
        sd = rng.uniform(-0.1, 0.1, 3)
        y_ref, s_ref, second_ref = (a.copy() for a in cb.coordinates_unchecked(s))
        y, big_s, second, v = (np.zeros_like(a) for a in (y_ref, s_ref, second_ref, second_ref))
        augmented_coordinates(s, sd, cb._lp, y, big_s, second, v)
        np.testing.assert_allclose(y, y_ref, atol=1e-15)
        np.testing.assert_allclose(big_s, s_ref, atol=1e-13)
        np.testing.assert_allclose(second, second_ref, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(v, s_ref @ sd, atol=1e-15)

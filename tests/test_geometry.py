"""The paper's symbols measured on the model, and the structural checks (wristdyn.design.geometry)."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

import wristdyn.design.description
import wristdyn.model.wrist
from wristdyn.design.description import default_design, format_number
from wristdyn.design.geometry import geometry_from_model, signed_angle
from wristdyn.errors import GeometryError


@pytest.fixture(scope="module")
def design():
    """The shipped design."""
    return default_design()


def _angle(u: np.ndarray, v: np.ndarray) -> float:
    return math.acos(float(u @ v / (np.linalg.norm(u) * np.linalg.norm(v))))


def _pivot_angles(design) -> tuple[float, float]:
    """φ1(0) = ∠O1O2O3 and φ2(0) = ∠O5O4O6 at q = 0, from the design's pivot positions."""
    piv = {k: np.array(v[1]) for k, v in design.pivots().items()}
    return _angle(piv["O1"] - piv["O2"], piv["O3"] - piv["O2"]), _angle(piv["O5"] - piv["O4"], piv["O6"] - piv["O4"])


def _law_of_cosines(a: float, b: float, angle: float) -> float:
    return math.sqrt(a**2 + b**2 - 2 * a * b * math.cos(angle))


def _crank_pivot(angle_deg: float) -> str:
    """O3 origin text for a crank angle ∠O1O2O3 of angle_deg at α = 0 (design otherwise unchanged)."""
    d = default_design()
    theta = math.atan2(-(d.b1 - d.e1), d.a1) + math.radians(angle_deg)
    return " ".join(format_number(v) for v in (d.pitch_plane_x, d.c1 * math.cos(theta), d.c1 * math.sin(theta)))


O3_XYZ = f'xyz="{_crank_pivot(90.0)}"'


def test_geometry_symbols_match_design(wrist, design):
    """geometry_from_model gives the design's a1, b1, c1, e1, a2, b2, c2, e2, l0 and joint limits."""
    g = geometry_from_model(wrist.model)
    for name in ("l0", "a1", "b1", "c1", "e1", "a2", "b2", "c2", "e2"):
        assert getattr(g, name) == pytest.approx(getattr(design, name), abs=1e-12), name
    for name in ("alpha_min", "alpha_max", "beta_min", "beta_max"):
        assert getattr(g, name) == pytest.approx(getattr(design, name), abs=1e-11), name
    assert wrist.geometry == g


def test_derived_lengths(wrist, design):
    """d1 = √(a1² + (b1 − e1)²), r5 = √(a2² + e2²), r6 = √(b2² + c2²) (0.2, 0.2, 0.1 m for the design)."""
    g = wrist.geometry
    assert g.d1 == pytest.approx(math.hypot(design.a1, design.b1 - design.e1), abs=1e-12)
    assert g.r5 == pytest.approx(math.hypot(design.a2, design.e2), abs=1e-12)
    assert g.r6 == pytest.approx(math.hypot(design.b2, design.c2), abs=1e-12)
    assert (g.d1, g.r5, g.r6) == pytest.approx((0.2, 0.2, 0.1), abs=1e-12)


def test_l1_l2_are_pivot_distances_at_lower_limits(wrist, design):
    """l1 and l2 follow the law of cosines at α_min and β_min (ERRATA E4)."""
    g = wrist.geometry
    phi1_0, phi2_0 = _pivot_angles(design)
    assert phi1_0 == pytest.approx(design.phi1_at_zero, abs=1e-12)
    l1 = _law_of_cosines(g.d1, design.c1, design.phi1_at_zero + design.alpha_min)
    l2 = _law_of_cosines(g.r5, g.r6, phi2_0 + design.beta_min)
    assert g.l1 == pytest.approx(l1, abs=1e-11)
    assert g.l2 == pytest.approx(l2, abs=1e-11)
    assert g.l2 == pytest.approx(math.sqrt(0.03), abs=1e-11)  # φ2 = 90° − 30°: 0.04 + 0.01 − 0.02
    q_min = [design.alpha_min, design.beta_min, 0.7]
    assert np.linalg.norm(wrist.frame_position("O3", q_min) - wrist.frame_position("O1", q_min)) == pytest.approx(
        g.l1, abs=1e-12
    )
    assert np.linalg.norm(wrist.frame_position("O6", q_min) - wrist.frame_position("O5", q_min)) == pytest.approx(
        g.l2, abs=1e-12
    )


def test_link_lengths_constant_over_motion(wrist, samples):
    """|O1O2| = d1, |O2O3| = c1, |O4O5| = r5, |O4O6| = r6 at random q."""
    g = wrist.geometry

    def dist(a, b, q):
        return np.linalg.norm(wrist.frame_position(a, q) - wrist.frame_position(b, q))

    for q, _, _ in samples():
        assert dist("O1", "O2", q) == pytest.approx(g.d1, abs=1e-12)
        assert dist("O2", "O3", q) == pytest.approx(g.c1, abs=1e-12)
        assert dist("O4", "O5", q) == pytest.approx(g.r5, abs=1e-12)
        assert dist("O4", "O6", q) == pytest.approx(g.r6, abs=1e-12)


def test_cylinder_lengths_follow_joint_angles(wrist, design, samples):
    """|O1O3| depends on α only, |O5O6| on β only, by the law of cosines with φ(0) + angle, growing with it."""
    g = wrist.geometry
    phi1_0, phi2_0 = _pivot_angles(design)
    previous = None
    for q, _, _ in sorted(samples(), key=lambda s: s[0][0]):
        l_pitch = np.linalg.norm(wrist.frame_position("O3", q) - wrist.frame_position("O1", q))
        l_swing = np.linalg.norm(wrist.frame_position("O6", q) - wrist.frame_position("O5", q))
        assert l_pitch == pytest.approx(_law_of_cosines(g.d1, g.c1, phi1_0 + q[0]), abs=1e-12)
        assert l_swing == pytest.approx(_law_of_cosines(g.r5, g.r6, phi2_0 + q[1]), abs=1e-12)
        if previous is not None:
            assert l_pitch >= previous  # extending the rod increases α
        previous = l_pitch


def test_pivots_stay_on_their_axes(wrist, samples):
    """O1 is fixed, O2 stays on the pitch axis, O4 on the swing axis Rx(α)·y0, P at l0 from Σ0."""
    o1_0 = wrist.frame_position("O1", [0.0, 0.0, 0.0])
    o2_0 = wrist.frame_position("O2", [0.0, 0.0, 0.0])
    for q, _, _ in samples():
        np.testing.assert_allclose(wrist.frame_position("O1", q), o1_0, rtol=0, atol=1e-15)
        np.testing.assert_allclose(wrist.frame_position("O2", q), o2_0, rtol=0, atol=1e-15)
        swing_axis = np.array([0.0, math.cos(q[0]), math.sin(q[0])])
        o4 = wrist.frame_position("O4", q)
        np.testing.assert_allclose(np.cross(o4, swing_axis), np.zeros(3), rtol=0, atol=1e-15)
        assert np.linalg.norm(wrist.tool_position(q)) == pytest.approx(wrist.geometry.l0, abs=1e-14)


def test_signed_angle():
    """signed_angle follows the right-hand rule about the axis and spans (−π, π]."""
    ex, ey, ez = np.eye(3)
    assert signed_angle(ey, ez, ex) == pytest.approx(math.pi / 2)
    assert signed_angle(ez, ey, ex) == pytest.approx(-math.pi / 2)
    assert signed_angle(ey, -ey, ex) == pytest.approx(math.pi)
    u = np.array([0.0, math.cos(0.3), math.sin(0.3)])
    assert signed_angle(ey, u, ex) == pytest.approx(0.3, abs=1e-15)


BROKEN = {
    "O2_off_pitch_axis": (
        '<origin xyz="0.125 0 0" rpy="0 0 0"/>',
        '<origin xyz="0.125 0.01 0" rpy="0 0 0"/>',
        "O2 = [0.125, 0.01",
    ),
    "pitch_linkage_not_planar": (O3_XYZ, O3_XYZ.replace('"0.125 ', '"0.13 '), "O1–O2–O3 is not planar"),
    "pitch_axis_flipped": ('<axis xyz="1 0 0"/>', '<axis xyz="-1 0 0"/>', "joint 'pitch' axis at q = 0 is [-1.0"),
    "crank_on_wrong_side": (O3_XYZ, 'xyz="0.125 -0.042 -0.056"', "runs over [-125.00, -55.00] deg"),
    "crank_reaches_dead_point": (O3_XYZ, f'xyz="{_crank_pivot(150.0)}"', "[115.00, 185.00] deg"),
    "swing_axis_misses_origin": (
        '<child link="swing_link"/>\n    <origin xyz="0 0 0" rpy="0 0 0"/>',
        '<child link="swing_link"/>\n    <origin xyz="0 0 0.01" rpy="0 0 0"/>',
        "joint 'swing' axis misses",
    ),
    "O4_off_swing_axis": ('xyz="0 -0.1 0"', 'xyz="0 -0.1 0.01"', "is not on the swing axis"),
    "swing_linkage_not_planar": ('xyz="-0.16 -0.1 0.12"', 'xyz="-0.16 -0.09 0.12"', "O5–O4–O6 is not planar"),
    "tool_off_roll_axis": ('xyz="0 0 0.3"', 'xyz="0.01 0 0.3"', "tool frame at q = 0"),
    "O6_on_wrong_link": (
        '<joint name="O6_joint" type="fixed">\n    <parent link="swing_link"/>',
        '<joint name="O6_joint" type="fixed">\n    <parent link="pitch_link"/>',
        "frame 'O6' must be carried by 'swing'",
    ),
}


def test_crank_pivot_helper_reproduces_design():
    """_crank_pivot(90°) reproduces the shipped O3 (so the dead-point case is a one-parameter change)."""
    assert O3_XYZ in wristdyn.design.description.urdf_text(default_design())
    np.testing.assert_allclose([float(v) for v in _crank_pivot(90.0).split()], [0.125, 0.042, 0.056], atol=1e-15)


@pytest.mark.parametrize("case", sorted(BROKEN))
def test_structural_errors_raise_geometry_error(case, urdf_text, edit_once, tmp_path):
    """A URDF that breaks the paper's structure passes the URDF check but load() raises GeometryError."""
    old, new, needle = BROKEN[case]
    text = edit_once(urdf_text, old, new)
    with pytest.raises(GeometryError) as exc:
        geometry_from_model(pin.buildModelFromXML(text))
    assert needle in str(exc.value), str(exc.value)
    path = tmp_path / f"{case}.urdf"
    path.write_text(text)
    with pytest.raises(GeometryError):
        wristdyn.model.wrist.load(path)


def test_crank_at_edge_of_range_is_accepted(urdf_text, edit_once, tmp_path):
    """A crank angle of 120° keeps φ1 inside (0°, 180°) over ±35°, so the model loads with the new l1."""
    text = edit_once(urdf_text, O3_XYZ, f'xyz="{_crank_pivot(120.0)}"')
    path = tmp_path / "crank120.urdf"
    path.write_text(text)
    g = wristdyn.model.wrist.load(path).geometry
    assert g.l1 == pytest.approx(_law_of_cosines(0.2, 0.07, math.radians(120.0 - 35.0)), abs=1e-11)

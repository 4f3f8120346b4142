"""The design parameters and the generated URDF (wristdyn.design.description)."""

from __future__ import annotations

import math
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest

import wristdyn
from wristdyn.design.description import (
    DEFAULT_URDF_PATH,
    STEEL_DENSITY,
    Solid,
    bar,
    composite_inertial,
    default_design,
    main,
    rpy_to_matrix,
    urdf_text,
)
from wristdyn.errors import ParameterError


@pytest.fixture(scope="module")
def design():
    """The shipped design."""
    return default_design()


def _box_inertia(m: float, lx: float, ly: float, lz: float) -> np.ndarray:
    return m / 12.0 * np.diag([ly**2 + lz**2, lx**2 + lz**2, lx**2 + ly**2])


def test_committed_urdf_is_up_to_date(design):
    """urdf/hydraulic_wrist.urdf equals urdf_text(default_design()) byte for byte."""
    assert DEFAULT_URDF_PATH.read_bytes() == urdf_text(design).encode()
    assert urdf_text(design) == urdf_text(default_design())  # deterministic


def test_description_check_cli_exit_code(tmp_path):
    """`python -m wristdyn.design.description --check` exits 0 on the committed file and 1 on a stale one."""
    ok = subprocess.run(
        [sys.executable, "-m", "wristdyn.design.description", "--check"], capture_output=True, text=True, check=False
    )
    assert ok.returncode == 0, ok.stderr
    stale = tmp_path / "stale.urdf"
    stale.write_text(DEFAULT_URDF_PATH.read_text().replace("0.00025", "0.00026"))
    assert main(["--check", "--out", str(stale)]) == 1
    fresh = tmp_path / "fresh.urdf"
    assert main(["--out", str(fresh)]) == 0
    assert fresh.read_bytes() == DEFAULT_URDF_PATH.read_bytes()


def test_composite_inertial_two_boxes_by_hand():
    """composite_inertial of two steel boxes matches a hand parallel-axis computation."""
    # Box A: 0.1 x 0.2 x 0.3 m at the origin; box B: 0.1 m cube at (0.2, 0.1, 0).
    a = Solid("a", "box", (0.1, 0.2, 0.3), (0.0, 0.0, 0.0))
    b = Solid("b", "box", (0.1, 0.1, 0.1), (0.2, 0.1, 0.0))
    ma, mb = STEEL_DENSITY * 0.006, STEEL_DENSITY * 0.001  # 47.1 kg, 7.85 kg
    assert a.mass == pytest.approx(ma, rel=1e-14)
    assert b.mass == pytest.approx(mb, rel=1e-14)
    m = ma + mb
    com = np.array([0.2 * mb, 0.1 * mb, 0.0]) / m  # = (0.2, 0.1, 0)/7
    np.testing.assert_allclose(com, [0.2 / 7, 0.1 / 7, 0.0], rtol=1e-14)
    da, db = -com, np.array([0.2, 0.1, 0.0]) - com
    # Steiner terms written out component by component.
    ia = _box_inertia(ma, 0.1, 0.2, 0.3) + ma * np.array(
        [
            [da[1] ** 2 + da[2] ** 2, -da[0] * da[1], -da[0] * da[2]],
            [-da[0] * da[1], da[0] ** 2 + da[2] ** 2, -da[1] * da[2]],
            [-da[0] * da[2], -da[1] * da[2], da[0] ** 2 + da[1] ** 2],
        ]
    )
    ib = _box_inertia(mb, 0.1, 0.1, 0.1) + mb * np.array(
        [
            [db[1] ** 2 + db[2] ** 2, -db[0] * db[1], -db[0] * db[2]],
            [-db[0] * db[1], db[0] ** 2 + db[2] ** 2, -db[1] * db[2]],
            [-db[0] * db[2], -db[1] * db[2], db[0] ** 2 + db[1] ** 2],
        ]
    )
    got = composite_inertial((a, b))
    assert got.mass == pytest.approx(m, rel=1e-14)
    np.testing.assert_allclose(got.com, com, rtol=0, atol=1e-15)
    np.testing.assert_allclose(got.inertia, ia + ib, rtol=1e-12, atol=1e-15)
    # The product of inertia ixy: −Σ m·dx·dy = −(ma·mb/m)·0.2·0.1.
    assert got.inertia[0, 1] == pytest.approx(-(ma * mb / m) * 0.02, rel=1e-12)


def test_composite_inertial_matches_pinocchio_sum(design):
    """composite_inertial of each link's solids equals the sum of pin.Inertia of the solids."""
    for solids in (design.pitch_solids, design.swing_solids, design.roll_solids, design.base_solids):
        total = pin.Inertia.Zero()
        for s in solids:
            total += pin.Inertia(s.mass, np.array(s.xyz, dtype=float), s.inertia_about_centre())
        got = composite_inertial(solids)
        assert got.mass == pytest.approx(total.mass, rel=1e-12)
        np.testing.assert_allclose(got.com, total.lever, rtol=0, atol=1e-14)
        np.testing.assert_allclose(got.inertia, total.inertia, rtol=1e-10, atol=1e-14)


def test_rotated_box_inertia_is_r_i_rt():
    """A rotated box's inertia about its centre is R·I·Rᵀ with R = rpyToMatrix(rpy)."""
    rpy = (0.3, -0.7, 1.2)
    s = Solid("box", "box", (0.05, 0.12, 0.2), (0.1, 0.2, 0.3), rpy, fill=0.6)
    m = STEEL_DENSITY * 0.05 * 0.12 * 0.2 * 0.6
    assert s.mass == pytest.approx(m, rel=1e-14)
    rot = pin.rpy.rpyToMatrix(*rpy)
    expected = rot @ _box_inertia(m, 0.05, 0.12, 0.2) @ rot.T
    np.testing.assert_allclose(s.inertia_about_centre(), expected, rtol=1e-12, atol=1e-16)
    # Rotation keeps the principal moments.
    np.testing.assert_allclose(
        np.linalg.eigvalsh(s.inertia_about_centre()), np.sort(np.diag(_box_inertia(m, 0.05, 0.12, 0.2))), rtol=1e-12
    )


def test_cylinder_inertia_formula():
    """A cylinder has I_xx = I_yy = m(3r² + h²)/12, I_zz = m r²/2 about its centre, axis along its own z."""
    r, h = 0.04, 0.15
    s = Solid("cyl", "cylinder", (r, h), (0.0, 0.0, 0.0), fill=0.8)
    m = STEEL_DENSITY * math.pi * r**2 * h * 0.8
    assert s.mass == pytest.approx(m, rel=1e-14)
    side = m * (3 * r**2 + h**2) / 12
    np.testing.assert_allclose(s.inertia_about_centre(), np.diag([side, side, 0.5 * m * r**2]), rtol=1e-13)
    # Axis turned onto x0 by pitching π/2.
    turned = Solid("cyl", "cylinder", (r, h), (0.0, 0.0, 0.0), (0.0, math.pi / 2, 0.0), fill=0.8)
    np.testing.assert_allclose(
        turned.inertia_about_centre(), np.diag([0.5 * m * r**2, side, side]), rtol=1e-12, atol=1e-16
    )


def test_bar_runs_from_start_to_end():
    """bar() centres a box between its ends with its x axis along them and its length the distance."""
    start, end = (0.01, -0.02, 0.03), (0.11, 0.05, -0.04)
    s = bar("b", start, end, 0.02, 0.03)
    d = np.subtract(end, start)
    np.testing.assert_allclose(s.xyz, 0.5 * np.add(start, end), rtol=0, atol=1e-15)
    assert s.size[0] == pytest.approx(np.linalg.norm(d), rel=1e-14)
    np.testing.assert_allclose(rpy_to_matrix(s.rpy)[:, 0], d / np.linalg.norm(d), rtol=0, atol=1e-14)


def test_moving_mass_is_plausible(design, wrist):
    """The moving links weigh between 10 and 40 kg, and the model carries the design's masses."""
    masses = [composite_inertial(s).mass for s in (design.pitch_solids, design.swing_solids, design.roll_solids)]
    assert 10.0 < sum(masses) < 40.0
    assert all(m > 1.0 for m in masses)
    assert wrist.total_mass == pytest.approx(sum(masses), rel=1e-10)
    for i, m in enumerate(masses, start=1):
        assert wrist.model.inertias[i].mass == pytest.approx(m, rel=1e-10)


def test_links_are_generic_rigid_bodies(design):
    """Every link's COM is off its joint axis and every inertia tensor has nonzero products of inertia."""
    links = {
        "base": (design.base_solids, None),
        "pitch_link": (design.pitch_solids, np.array([1.0, 0.0, 0.0])),
        "swing_link": (design.swing_solids, np.array([0.0, 1.0, 0.0])),
        "roll_link": (design.roll_solids, np.array([0.0, 0.0, 1.0])),
    }
    for name, (solids, axis) in links.items():
        inertial = composite_inertial(solids)
        for other in np.eye(3):  # off every joint axis through Σ0's origin (all meet there at q = 0)
            assert np.linalg.norm(np.cross(inertial.com, other)) > 1e-4, name
        if axis is not None:
            assert np.linalg.norm(np.cross(inertial.com, axis)) > 1e-4, name
        inn = inertial.inertia
        for i, j in ((0, 1), (0, 2), (1, 2)):
            assert abs(inn[i, j]) > 1e-6, f"{name} I[{i},{j}] = {inn[i, j]}"
        np.testing.assert_allclose(inn, inn.T, rtol=0, atol=0)
        moments = np.sort(np.linalg.eigvalsh(inn))
        assert moments[0] > 0 and moments[0] + moments[1] >= moments[2], name


def test_rpy_to_matrix_matches_pinocchio(rng):
    """rpy_to_matrix equals pinocchio.rpy.rpyToMatrix for random angles."""
    for _ in range(20):
        rpy = tuple(rng.uniform(-math.pi, math.pi, 3))
        np.testing.assert_allclose(rpy_to_matrix(rpy), pin.rpy.rpyToMatrix(*rpy), rtol=0, atol=1e-14)
    np.testing.assert_allclose(rpy_to_matrix((0.0, 0.0, 0.0)), np.eye(3), rtol=0, atol=0)


def test_pivots_match_paper_symbols(design):
    """The design's pivots reproduce a1, b1 − e1, c1, φ1(0) and a2, e2, b2, c2."""
    piv = design.pivots()
    o1, o2, o3 = (np.array(piv[k][1]) for k in ("O1", "O2", "O3"))
    o4, o5, o6 = (np.array(piv[k][1]) for k in ("O4", "O5", "O6"))
    assert [piv[k][0] for k in sorted(piv)] == ["base", *["pitch_link"] * 4, "swing_link"]
    np.testing.assert_allclose(o1 - o2, [0.0, design.a1, -(design.b1 - design.e1)], rtol=0, atol=1e-15)
    assert np.linalg.norm(o3 - o2) == pytest.approx(design.c1, rel=1e-14)
    cos_phi = (o1 - o2) @ (o3 - o2) / (np.linalg.norm(o1 - o2) * np.linalg.norm(o3 - o2))
    assert math.acos(cos_phi) == pytest.approx(design.phi1_at_zero, abs=1e-12)
    np.testing.assert_allclose(o5 - o4, [-design.a2, 0.0, design.e2], rtol=0, atol=1e-15)
    np.testing.assert_allclose(o6 - o4, [design.c2, 0.0, design.b2], rtol=0, atol=1e-15)


@pytest.mark.parametrize(
    "changes",
    [
        {"a1": -0.1},
        {"c1": 0.0},
        {"l0": math.nan},
        {"b2": math.inf},
        {"e1": 0.2},  # e1 > b1 = 0.18
        {"e1": 0.18},  # e1 == b1
        {"alpha_min": 0.1},
        {"alpha_max": -0.1},
        {"beta_min": 0.0},
        {"roll_armature": -1e-4},
        {"roll_armature": math.nan},
    ],
)
def test_invalid_design_raises_parameter_error(design, changes):
    """A non-physical or inconsistent WristDesign raises ParameterError."""
    with pytest.raises(ParameterError):
        replace(design, **changes)


def test_installed_copy_without_urdf_folder_generates_the_same_urdf(monkeypatch, tmp_path):
    """Without the committed urdf/ (a non-editable install), load() uses the same text generated into the cache."""
    from wristdyn.design import description

    committed_path = description.DEFAULT_URDF_PATH
    committed = committed_path.read_text()
    monkeypatch.setattr(description, "DEFAULT_URDF_PATH", tmp_path / "missing" / "hydraulic_wrist.urdf")
    monkeypatch.setenv("WRISTDYN_GENERATED_DIR", str(tmp_path / "cache"))
    path = description.default_urdf_path()
    assert path.parent == tmp_path / "cache"
    assert path.read_text() == committed
    stamp = path.stat().st_mtime_ns
    assert description.default_urdf_path() == path and path.stat().st_mtime_ns == stamp  # not rewritten
    wrist = wristdyn.load()
    assert wrist.urdf_path == path
    q = np.array([0.1, 0.2, 0.3])
    np.testing.assert_array_equal(wrist.mass_matrix(q), wristdyn.load(committed_path).mass_matrix(q))

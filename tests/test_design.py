"""The parametric design (wristdyn.design: parts, cylinders, checks) and wristdyn.load(design=...)."""

from __future__ import annotations

import math
import warnings
from dataclasses import replace

import numpy as np
import pytest

import wristdyn
from wristdyn.design.checks import MIN_TRANSMISSION_ANGLE, check_design, design_urdf_path
from wristdyn.design.cylinders import CylinderDesign
from wristdyn.design.description import STEEL_DENSITY, WristDesign, default_design
from wristdyn.errors import ConfigError, ParameterError, UsageError
from wristdyn.hydraulics import DesignMismatchWarning, default_hydraulics, matching_hydraulics

RHO = STEEL_DENSITY


@pytest.fixture(scope="module")
def base() -> WristDesign:
    """The shipped design."""
    return default_design()


def _cyl(m: float, r: float, h: float) -> np.ndarray:
    """Solid cylinder about its centre, axis z: written out independently of the package."""
    side = m * (3.0 * r * r + h * h) / 12.0
    return np.diag([side, side, 0.5 * m * r * r])


def _box(m: float, lx: float, ly: float, lz: float) -> np.ndarray:
    return m / 12.0 * np.diag([ly * ly + lz * lz, lx * lx + lz * lz, lx * lx + ly * ly])


def _steiner(m: float, d: np.ndarray) -> np.ndarray:
    return m * (float(d @ d) * np.eye(3) - np.outer(d, d))


def _roll_link_by_hand(l0: float) -> tuple[float, np.ndarray, np.ndarray]:
    """The roll link of the default part sizes at tool length l0: shaft, encoder ring, flange, key."""
    shaft_end = l0 - 0.015
    parts = [  # (mass, centre, inertia about centre)
        (RHO * math.pi * 0.022**2 * (shaft_end - 0.12) * 0.9, (0.0, 0.0, 0.5 * (0.12 + shaft_end)), None),
        (RHO * math.pi * 0.04**2 * 0.01 * 0.5, (0.0, 0.0, 0.18), None),
        (RHO * math.pi * 0.065**2 * 0.015, (0.0, 0.0, l0 - 0.0075), None),
        (RHO * 0.025 * 0.015 * 0.012, (0.045, 0.01, shaft_end - 0.006), None),
    ]
    inertias = [
        _cyl(parts[0][0], 0.022, shaft_end - 0.12),
        _cyl(parts[1][0], 0.04, 0.01),
        _cyl(parts[2][0], 0.065, 0.015),
        _box(parts[3][0], 0.025, 0.015, 0.012),
    ]
    mass = sum(p[0] for p in parts)
    com = sum(p[0] * np.array(p[1]) for p in parts) / mass
    inertia = sum(i + _steiner(p[0], np.array(p[1]) - com) for p, i in zip(parts, inertias, strict=True))
    return mass, com, inertia


def _tube(m_per_area: float, ro: float, ri: float, h: float) -> tuple[float, float, float]:
    """(mass, transverse inertia about its centre, axial inertia) of a steel tube."""
    m = m_per_area * math.pi * (ro * ro - ri * ri) * h
    return m, m * (3.0 * (ro * ro + ri * ri) + h * h) / 12.0, 0.5 * m * (ro * ro + ri * ri)


def _cylinder_by_hand(bore: float, rod: float, l: float, stroke: float) -> dict[str, float]:
    """Barrel (cap 20 mm, tube over piston 20 mm + S, gland 25 mm, wall 10 mm) and rod (eye, rod, piston) by hand."""
    ro, rb, rr = bore / 2 + 0.010, bore / 2, rod / 2
    cap, tube, gland = _tube(RHO, ro, 0.0, 0.020), _tube(RHO, ro, rb, 0.020 + stroke), _tube(RHO, ro, rr, 0.025)
    centres = (0.010, 0.020 + (0.020 + stroke) / 2, 0.020 + 0.020 + stroke + 0.0125)
    mb = cap[0] + tube[0] + gland[0]
    cb = (cap[0] * centres[0] + tube[0] * centres[1] + gland[0] * centres[2]) / mb
    ib = sum(p[1] + p[0] * (c - cb) ** 2 for p, c in zip((cap, tube, gland), centres, strict=True))
    rod_len = l - 0.040
    eye, bar, piston = _tube(RHO, ro, 0.0, 0.010), _tube(RHO, rr, 0.0, rod_len), _tube(RHO, rb, 0.0, 0.020)
    mr = eye[0] + bar[0] + piston[0]
    cr = (eye[0] * 0.005 + bar[0] * rod_len / 2 + piston[0] * (rod_len + 0.010)) / mr
    ir = (
        eye[1]
        + eye[0] * (0.005 - cr) ** 2
        + bar[1]
        + bar[0] * (rod_len / 2 - cr) ** 2
        + piston[1]
        + piston[0] * (rod_len + 0.010 - cr) ** 2
    )
    return {
        "barrel_mass": mb,
        "barrel_com": cb,
        "barrel_inertia": ib,
        "barrel_axial_inertia": cap[2] + tube[2] + gland[2],
        "rod_mass": mr,
        "rod_com": cr,
        "rod_inertia": ir,
        "rod_axial_inertia": eye[2] + bar[2] + piston[2],
    }


def _inertial(wrist: wristdyn.Wrist, joint: int) -> tuple[float, np.ndarray, np.ndarray]:
    body = wrist.model.inertias[joint]
    return float(body.mass), np.array(body.lever), np.array(body.inertia)


def test_default_design_is_the_dataclass_default(base):
    """default_design() equals WristDesign() and is public as wristdyn.default_design / wristdyn.WristDesign."""
    assert base == WristDesign() and wristdyn.default_design() == base
    assert wristdyn.WristDesign is WristDesign and "WristDesign" in wristdyn.__all__


def test_longer_tool_moves_the_shaft_and_flange(base):
    """l0 = 0.45 m: the roll link's mass, COM and inertia equal hand-computed solids; the other links are unchanged."""
    wrist0, wrist = wristdyn.load(), wristdyn.load(design=replace(base, l0=0.45))
    mass, com, inertia = _roll_link_by_hand(0.45)
    got = _inertial(wrist, 3)
    assert got[0] == pytest.approx(mass, rel=1e-12)
    np.testing.assert_allclose(got[1], com, rtol=0, atol=1e-13)
    np.testing.assert_allclose(got[2], inertia, rtol=1e-10, atol=1e-14)
    m0, _, i0 = _roll_link_by_hand(0.30)  # and the default's roll link by the same hand formulas
    np.testing.assert_allclose(_inertial(wrist0, 3)[2], i0, rtol=1e-10, atol=1e-14)
    assert _inertial(wrist0, 3)[0] == pytest.approx(m0, rel=1e-12)
    assert got[0] - m0 == pytest.approx(RHO * math.pi * 0.022**2 * 0.15 * 0.9, rel=1e-10)  # 0.15 m more shaft
    for j in (1, 2):
        for a, b in zip(_inertial(wrist, j), _inertial(wrist0, j), strict=True):
            np.testing.assert_array_equal(a, b)
    assert wrist.tool_position(np.zeros(3))[2] == pytest.approx(0.45, abs=1e-15)
    assert wrist.cylinders == wrist0.cylinders


def test_bore_change_moves_the_cylinder_bodies(base):
    """A 50/28 mm pitch cylinder: its barrel and rod bodies equal hand-computed tubes; links and swing unchanged."""
    design = replace(base, pitch_cylinder=replace(base.pitch_cylinder, bore=0.05, rod=0.028))
    wrist0, wrist = wristdyn.load(), wristdyn.load(design=design)
    pitch = wrist.linkage.pitch
    expected = _cylinder_by_hand(0.05, 0.028, pitch.l, pitch.stroke_max)
    got = wrist.cylinders["pitch"]
    for name, value in expected.items():
        assert getattr(got, name) == pytest.approx(value, rel=1e-12), name
    assert got.barrel_radius == pytest.approx(0.035) and got.rod_radius == pytest.approx(0.014)
    default = _cylinder_by_hand(0.04, 0.022, pitch.l, pitch.stroke_max)
    assert wrist0.cylinders["pitch"].barrel_mass == pytest.approx(default["barrel_mass"], rel=1e-12)
    assert wrist.cylinders["swing"] == wrist0.cylinders["swing"]
    for j in (1, 2, 3):
        for a, b in zip(_inertial(wrist, j), _inertial(wrist0, j), strict=True):
            np.testing.assert_array_equal(a, b)


def test_design_geometry_matches_the_model(base, rng):
    """WristDesign.geometry() equals geometry_from_model of the loaded wrist (default and a changed design)."""
    for design in (base, replace(base, a1=0.17, c2=0.065, l0=0.35, beta_max=math.radians(28.0))):
        g, w = design.geometry(), wristdyn.load(design=design).geometry
        for name in ("l0", "a1", "b1", "c1", "e1", "l1", "a2", "b2", "c2", "e2", "l2"):
            assert getattr(g, name) == pytest.approx(getattr(w, name), abs=1e-12), name


def test_load_design_default_equals_load(base, rng):
    """load(design=default_design()) has load()'s dynamics to 1e-12 and gives its design back; a user URDF has none."""
    w0, w1 = wristdyn.load(), wristdyn.load(design=base)
    assert w1.design == base and w0.design == base
    assert w1.urdf_path != w0.urdf_path and w1.urdf_path.read_text() == w0.urdf_path.read_text()
    for _ in range(5):
        q, qd = rng.uniform(-0.5, 0.5, 3), rng.uniform(-1.0, 1.0, 3)
        np.testing.assert_allclose(w1.mass_matrix(q), w0.mass_matrix(q), rtol=0, atol=1e-12)
        np.testing.assert_allclose(w1.gravity(q), w0.gravity(q), rtol=0, atol=1e-12)
        np.testing.assert_allclose(w1.coriolis_matrix(q, qd), w0.coriolis_matrix(q, qd), rtol=0, atol=1e-12)
        s, sd = w0.actuator_from_joint(q), rng.uniform(-0.05, 0.05, 3)
        for a, b in zip(w1.actuator_dynamics(s, sd), w0.actuator_dynamics(s, sd), strict=True):
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)
    assert wristdyn.load(w0.urdf_path).design is None
    assert w1.with_payload(2.0).design == base


def test_design_urdf_is_cached_by_content(base, tmp_path, monkeypatch):
    """The design's URDF is written once into the cache (keyed by content) and reused; another design, another file."""
    monkeypatch.setenv("WRISTDYN_GENERATED_DIR", str(tmp_path))
    path = design_urdf_path(base)
    assert path.parent == tmp_path / "designs" and path.read_text() == base.urdf()
    stamp = path.stat().st_mtime_ns
    assert design_urdf_path(default_design()) == path and path.stat().st_mtime_ns == stamp
    other = design_urdf_path(replace(base, l0=0.31))
    assert other != path and len(list((tmp_path / "designs").iterdir())) == 2
    assert wristdyn.load(design=base).urdf_path == path


def test_urdf_path_and_design_together_are_refused(base):
    """load(urdf_path, design=...) is a UsageError; a non-design is refused too."""
    with pytest.raises(UsageError, match="urdf_path"):
        wristdyn.load("x.urdf", design=base)
    with pytest.raises(TypeError):
        wristdyn.load(design="l0=0.4")  # type: ignore[arg-type]


def test_write_urdf_exports_the_checked_design(base, tmp_path):
    """WristDesign.write_urdf writes the design's URDF, which loads to the same wrist; a bad design writes nothing."""
    design = replace(base, l0=0.4)
    out = design.write_urdf(tmp_path / "sub" / "w.urdf")
    assert out.read_text() == design.urdf()
    q = np.array([0.2, -0.1, 0.3])
    np.testing.assert_allclose(wristdyn.load(out).mass_matrix(q), wristdyn.load(design=design).mass_matrix(q), atol=0)
    with pytest.raises(ParameterError):
        replace(base, phi1_at_zero=math.radians(160)).write_urdf(tmp_path / "bad.urdf")
    assert not (tmp_path / "bad.urdf").exists()


@pytest.mark.parametrize(
    ("changes", "field", "text"),
    [
        ({"alpha_min": -1.7, "alpha_max": 1.6}, "alpha_min, alpha_max", "under 180 deg"),
        ({"phi1_at_zero": math.radians(-60.0)}, "phi1_at_zero", "impossible triangle"),
        ({"phi1_at_zero": math.radians(160.0)}, "phi1_at_zero", "dead point"),
        ({"phi1_at_zero": math.radians(130.0)}, "phi1_at_zero", "transmission angle stays within [30, 150] deg"),
        ({"c2": 0.2}, "a2, e2, b2, c2", "transmission angle"),
        ({"l0": 0.13}, "l0", "> shaft_start + flange_thickness"),
    ],
)
def test_impossible_linkages_are_refused(base, changes, field, text):
    """Each impossible linkage raises ParameterError naming the parameter and its valid range."""
    with pytest.raises(ParameterError) as info:
        check_design(replace(base, **changes))
    assert info.value.field == field and text in str(info.value)


def test_dead_point_names_the_valid_crank_angles(base):
    """A crank angle passing 180 deg names the range of phi1_at_zero that keeps it in (0, 180) deg."""
    with pytest.raises(ParameterError, match=r"in \(35, 145\) deg") as info:
        check_design(replace(base, phi1_at_zero=math.radians(150.0)))
    assert "alpha = 30 deg" in str(info.value)


def test_transmission_angle_minimum_is_documented(base):
    """The minimum is 30 deg and the default wrist keeps 40.9 deg or more on both strokes."""
    assert math.degrees(MIN_TRANSMISSION_ANGLE) == pytest.approx(30.0)
    links = wristdyn.load().linkage
    for link in (links.pitch, links.swing):
        theta = np.degrees(link.transmission_angle(np.linspace(0.0, link.stroke_max, 101)))
        assert theta.min() > 40.0 and theta.max() < 150.0


def test_stroke_longer_than_the_cylinder_is_refused(base):
    """A 40 mm gland leaves less room than the swing stroke: refused naming swing_cylinder and the longest stroke."""
    design = replace(base, swing_cylinder=replace(base.swing_cylinder, gland_length=0.04))
    with pytest.raises(ParameterError) as info:
        check_design(design)
    link = wristdyn.load().linkage.swing
    assert info.value.field == "swing_cylinder"
    assert f"{link.l - 0.09:.6g} m" in str(info.value)  # l2 − (cap + piston + gland + eye)
    check_design(replace(base, swing_cylinder=replace(base.swing_cylinder, gland_length=0.03)))  # still fits


def test_colliding_parts_are_refused(base):
    """A 70 mm end cover hits the pitch yoke inside the swing range: refused naming both parts; the default is free."""
    check_design(base)
    with pytest.raises(ParameterError) as info:
        check_design(replace(base, parts=replace(base.parts, cover_radius=0.07)))
    assert "end_cover_housing" in info.value.field and "yoke" in info.value.field
    assert "stay apart" in str(info.value)
    check_design(replace(base, parts=replace(base.parts, cover_radius=0.07)), collisions=False)


def _brute_force_contact(design: WristDesign) -> str | None:
    """The collision check done the plain way: every pair of parts on different joints at every grid point.

    Returns the first contact as check_design words it ("(first, second) contact at alpha = ..."), or None.
    """
    import itertools

    import pinocchio as pin

    from wristdyn.design import checks

    text = design.urdf()
    model = pin.buildModelFromXML(text)
    geom = pin.buildGeomFromUrdfString(model, text, pin.GeometryType.VISUAL)
    pairs = []
    for i, j in itertools.combinations(range(geom.ngeoms), 2):
        a, b = geom.geometryObjects[i].parentJoint, geom.geometryObjects[j].parentJoint
        if a != b:
            pairs.append((i, j, abs(a - b) == 1))
            geom.addCollisionPair(pin.CollisionPair(i, j))
    data, gdata = model.createData(), pin.GeometryData(geom)
    pin.computeCollisions(model, data, geom, gdata, pin.neutral(model), False)
    mounted = {k for k, (_, _, adj) in enumerate(pairs) if adj and gdata.collisionResults[k].isCollision()}
    names = checks._part_names(design)
    for alpha, beta, gamma in checks._configurations(design):
        pin.computeCollisions(model, data, geom, gdata, checks._configuration((alpha, beta, gamma)), False)
        for k, (i, j, _) in enumerate(pairs):
            if k not in mounted and gdata.collisionResults[k].isCollision():
                first, second = (names.get(geom.geometryObjects[n].name, geom.geometryObjects[n].name) for n in (i, j))
                at = f"alpha = {math.degrees(alpha):.4g} deg, beta = {math.degrees(beta):.4g} deg"
                return f"({first}, {second}) contact at {at}, gamma = {math.degrees(gamma):.4g} deg"
    return None


def test_pruned_collision_check_agrees_with_the_brute_force_one(base):
    """The broad phase and the once-per-relative-pose narrow phase find the brute-force check's first contact.

    On 10 seeded designs, from free to colliding: the default, end covers of 50-75 mm and every part size scaled
    by a random factor in [0.85, 1.2] (with one of the covers), the refusal names the same parts at the same angles.
    """
    rng = np.random.default_rng(20261222)
    designs = [base] + [replace(base, parts=replace(base.parts, cover_radius=r)) for r in (0.05, 0.06, 0.065, 0.07)]
    for _ in range(5):
        sizes = {
            name: value * float(rng.uniform(0.85, 1.2))
            for name, value in vars(base.parts).items()
            if isinstance(value, float) and not name.endswith("fill")
        }
        sizes["cover_radius"] = float(rng.choice([0.05, 0.075]))
        designs.append(replace(base, parts=replace(base.parts, **sizes)))
    verdicts = []
    for design in designs:
        expected = _brute_force_contact(design)
        try:
            check_design(design)
            found = None
        except ParameterError as error:
            found = f"{error.field.removeprefix('parts ')} {error.value}"
        assert found == expected
        verdicts.append(expected is None)
    assert any(verdicts) and not all(verdicts)  # both kinds of design were tried


def test_bad_cylinder_sizes_are_refused():
    """CylinderDesign refuses a rod not below the bore and non-positive sizes, naming the field."""
    with pytest.raises(ParameterError, match=r"CylinderDesign\.rod"):
        CylinderDesign(bore=0.03, rod=0.03)
    with pytest.raises(ParameterError, match=r"CylinderDesign\.wall"):
        CylinderDesign(wall=0.0)


def test_matching_hydraulics_takes_the_design_bore_and_rod(base):
    """matching_hydraulics copies bore and rod of both cylinders and keeps every other parameter."""
    design = replace(base, pitch_cylinder=CylinderDesign(bore=0.05, rod=0.028), swing_cylinder=CylinderDesign(rod=0.02))
    hyd = replace(
        default_hydraulics(), pitch_cylinder=replace(default_hydraulics().pitch_cylinder, coulomb_friction=90.0)
    )
    got = matching_hydraulics(design, hyd)
    assert (got.pitch_cylinder.bore, got.pitch_cylinder.rod) == (0.05, 0.028)
    assert (got.swing_cylinder.bore, got.swing_cylinder.rod) == (0.04, 0.02)
    assert got.pitch_cylinder.coulomb_friction == 90.0 and got.supply == hyd.supply
    assert matching_hydraulics(base) == default_hydraulics()


def test_simulate_warns_when_hydraulics_disagree_with_the_design(base):
    """Simulate warns (DesignMismatchWarning) on a 50 mm circuit bore with a 40 mm design; a matching one is silent."""
    from wristdyn.hydraulics.system import design_mismatch

    wrist = wristdyn.load()
    hyd = replace(default_hydraulics(), pitch_cylinder=replace(default_hydraulics().pitch_cylinder, bore=0.05))
    assert design_mismatch(base, hyd) == "pitch_cylinder.bore: design 40 mm, hydraulics 50 mm"
    assert design_mismatch(None, hyd) is None and design_mismatch(base, None) is None
    with pytest.warns(DesignMismatchWarning, match="matching_hydraulics"):
        wristdyn.simulate(wrist, np.zeros(3), 0.002, hydraulics=hyd, engine="python")
    with warnings.catch_warnings():
        warnings.simplefilter("error", DesignMismatchWarning)
        wristdyn.simulate(wrist, np.zeros(3), 0.002, engine="python")


def _setup(tmp_path, text: str):
    from wristdyn.cli.config import load_setup

    path = tmp_path / "run.toml"
    path.write_text(text)
    return load_setup(path)


def test_design_table_round_trip(base, tmp_path):
    """A [design] table with sub-tables gives that WristDesign, and the hydraulics take its bore and rod."""
    setup = _setup(
        tmp_path,
        "[design]\nl0 = 0.4\nalpha_max_deg = 34\n[design.pitch_cylinder]\nbore = 0.05\n"
        "[design.parts]\nflange_radius = 0.06\n",
    )
    expected = replace(
        base,
        l0=0.4,
        alpha_max=34.0 * math.pi / 180.0,
        pitch_cylinder=replace(base.pitch_cylinder, bore=0.05),
        parts=replace(base.parts, flange_radius=0.06),
    )
    assert setup.design == expected
    assert setup.hydraulics == matching_hydraulics(expected, default_hydraulics())
    assert _setup(tmp_path, "[simulation]\nduration = 1.0\n").design is None


def test_design_table_errors_name_the_key(tmp_path):
    """Unknown design keys get a did-you-mean; a refused design, urdf + design and a bore in both are ConfigErrors."""
    with pytest.raises(ConfigError, match="did you mean l0"):
        _setup(tmp_path, "[design]\nl00 = 0.4\n")
    with pytest.raises(ConfigError, match="did you mean bore"):
        _setup(tmp_path, "[design.pitch_cylinder]\nbroe = 0.05\n")
    with pytest.raises(ConfigError, match=r"design\.phi1_at_zero_deg.*dead point"):
        _setup(tmp_path, "[design]\nphi1_at_zero_deg = 150\n")
    with pytest.raises(ConfigError, match=r"wrist\.urdf"):
        _setup(tmp_path, '[wrist]\nurdf = "w.urdf"\n[design]\nl0 = 0.4\n')
    with pytest.raises(ConfigError, match=r"hydraulics\.pitch_cylinder\.bore.*design\.pitch_cylinder"):
        _setup(tmp_path, "[design]\nl0 = 0.4\n[hydraulics.pitch_cylinder]\nbore = 0.05\n")
    with pytest.raises(ConfigError, match=r"design\.swing_cylinder\.rod"):
        _setup(tmp_path, "[design.swing_cylinder]\nrod = 0.05\n")


def test_urdf_command_exports_a_design_file(base, tmp_path):
    """`wristdyn urdf --design FILE -o OUT` writes the file's design; a refused design exits 2 and writes nothing."""
    from wristdyn.cli.commands import main

    good, bad = tmp_path / "good.toml", tmp_path / "bad.toml"
    good.write_text("[design]\nl0 = 0.4\n")
    bad.write_text("[design]\nphi1_at_zero_deg = 150\n")
    assert main(["urdf", "--design", str(good), "-o", str(tmp_path / "w.urdf")]) == 0
    assert (tmp_path / "w.urdf").read_text() == replace(base, l0=0.4).urdf()
    assert main(["urdf", "--design", str(bad), "-o", str(tmp_path / "bad.urdf")]) == 2
    assert not (tmp_path / "bad.urdf").exists()


def test_simulate_command_runs_the_design_table(base, tmp_path, capsys):
    """`wristdyn simulate FILE` with a [design] table (here the shipped numbers, so no new compile) runs healthy."""
    from wristdyn.cli.commands import main

    path = tmp_path / "run.toml"
    path.write_text(
        '[simulation]\nduration = 0.2\n[reference]\ntype = "step"\nq1_deg = [2, 0, 0]\nt_step = 0.02\n'
        "[design]\nl0 = 0.3\nalpha_max_deg = 35\n"
    )
    status = main(["simulate", str(path), "--out", str(tmp_path / "out"), "--no-plots", "--no-html", "--quiet"])
    printed = capsys.readouterr()
    assert status == 0, printed.out + printed.err
    rows = (tmp_path / "out" / "simulation.csv").read_text().splitlines()
    assert len(rows) == 1 + 201 and "WARNING" not in printed.out

"""The URDF checker refuses what Pinocchio silently accepts (wristdyn.design.urdf_check)."""

from __future__ import annotations

import pinocchio as pin
import pytest

import wristdyn.model.wrist
from wristdyn.design.description import composite_inertial, default_design
from wristdyn.design.urdf_check import Finding, check_urdf, check_urdf_text, validate_urdf_text
from wristdyn.errors import URDFError, WristdynError

_DESIGN = default_design()
_PITCH, _SWING, _ROLL = (
    composite_inertial(_DESIGN.pitch_solids),
    composite_inertial(_DESIGN.swing_solids),
    composite_inertial(_DESIGN.roll_solids),
)


def _num(x: float) -> str:
    """A number as the URDF generator writes it (shortest round-trip repr)."""
    return repr(float(x))


PITCH_MASS, SWING_MASS, ROLL_MASS = (_num(b.mass) for b in (_PITCH, _SWING, _ROLL))
PITCH_IXX, ROLL_IXX = _num(_PITCH.inertia[0, 0]), _num(_ROLL.inertia[0, 0])
_I = _ROLL.inertia
ROLL_INERTIA = (
    f'ixx="{_num(_I[0, 0])}" ixy="{_num(_I[0, 1])}" ixz="{_num(_I[0, 2])}" '
    f'iyy="{_num(_I[1, 1])}" iyz="{_num(_I[1, 2])}" izz="{_num(_I[2, 2])}"'
)
ALPHA_LIMITS = f'lower="{_num(_DESIGN.alpha_min)}" upper="{_num(_DESIGN.alpha_max)}"'
TRIANGLE_VIOLATION = 'ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.01"'
ROLL_INERTIAL_BLOCK = (
    "    <inertial>\n"
    f'      <origin xyz="{" ".join(_num(c) for c in _ROLL.com)}" rpy="0 0 0"/>\n'
    f'      <mass value="{ROLL_MASS}"/>\n'
    f"      <inertia {ROLL_INERTIA}/>\n"
    "    </inertial>\n"
)
TOOL_BLOCK = (
    '  <joint name="tool_joint" type="fixed">\n'
    '    <parent link="roll_link"/>\n'
    '    <child link="tool"/>\n'
    '    <origin xyz="0 0 0.3" rpy="0 0 0"/>\n'
    "  </joint>\n"
    '  <link name="tool"/>\n'
)

# id: (old, new, substrings the error message must contain)
MALFORMED = {
    "negative_mass": (
        f'<mass value="{PITCH_MASS}"/>',
        f'<mass value="-{PITCH_MASS}"/>',
        ["pitch_link", "mass", f"-{PITCH_MASS}"],
    ),
    "zero_mass": (f'<mass value="{SWING_MASS}"/>', '<mass value="0"/>', ["swing_link", "inertial/mass = 0"]),
    "nan_inertia": (f'ixx="{ROLL_IXX}"', 'ixx="nan"', ["roll_link", "ixx", "nan"]),
    "not_positive_definite": (
        f'ixx="{PITCH_IXX}"',
        f'ixx="-{PITCH_IXX}"',
        ["pitch_link", "positive definite", "-0.0346"],
    ),
    "triangle_inequality": (ROLL_INERTIA, TRIANGLE_VIOLATION, ["roll_link", "triangle", "0.01"]),
    "non_unit_axis": ('<axis xyz="0 0 1"/>', '<axis xyz="0 0 2"/>', ["joint 'roll'", "0 0 2", "unit"]),
    "zero_axis": ('<axis xyz="0 1 0"/>', '<axis xyz="0 0 0"/>', ["joint 'swing'", "0 0 0", "norm 0"]),
    "lower_above_upper": (
        ALPHA_LIMITS,
        'lower="0.7" upper="0.6"',
        ["joint 'pitch'", "0.7", "0.6", "lower must be < upper"],
    ),
    "missing_tool_frame": (TOOL_BLOCK, "", ["link 'tool'", "missing"]),
    "unknown_parent_link": (
        '<joint name="O6_joint" type="fixed">\n    <parent link="swing_link"/>',
        '<joint name="O6_joint" type="fixed">\n    <parent link="swing_lnk"/>',
        ["joint 'O6_joint'", "swing_lnk", "existing link"],
    ),
    "unparsable_xml": ('<link name="O4"/>', '<link name="O4">', ["xml", "unparsable"]),
    "duplicate_link": ('<link name="O4"/>', '<link name="O4"/>\n  <link name="O4"/>', ["link 'O4'", "duplicate"]),
    "massless_moving_leaf": (ROLL_INERTIAL_BLOCK, "", ["link 'roll_link'", "inertial", "joint 'roll'"]),
}


def _errors(findings: list[Finding]) -> list[Finding]:
    return [f for f in findings if f.severity == "error"]


def test_shipped_urdf_is_clean(urdf_path, urdf_text):
    """The shipped URDF has zero errors and zero warnings, as a file and as text, with wrist checks."""
    assert check_urdf(urdf_path, wrist=True) == []
    assert check_urdf_text(urdf_text, wrist=True) == []
    assert check_urdf_text(urdf_text) == []
    assert validate_urdf_text(urdf_text, wrist=True) == []
    assert wristdyn.model.wrist.load(urdf_path).warnings == ()


@pytest.mark.parametrize("case", sorted(MALFORMED))
def test_malformed_urdf_is_refused(case, urdf_text, edit_once, tmp_path):
    """Each one-edit malformed URDF yields an error Finding and load() raises URDFError naming element and value."""
    old, new, expected = MALFORMED[case]
    text = edit_once(urdf_text, old, new)
    errors = _errors(check_urdf_text(text, wrist=True))
    assert errors, f"{case}: no error finding"
    joined = "\n".join(str(f) for f in errors)
    for part in expected:
        assert part in joined, f"{case}: {part!r} not in findings:\n{joined}"
    path = tmp_path / f"{case}.urdf"
    path.write_text(text)
    with pytest.raises(URDFError) as exc:
        wristdyn.model.wrist.load(path)
    assert isinstance(exc.value, WristdynError)
    assert exc.value.source == str(path)
    assert exc.value.findings and all(f.severity == "error" for f in exc.value.findings)
    message = str(exc.value)
    for part in expected:
        assert part in message, f"{case}: {part!r} not in URDFError message:\n{message}"
    with pytest.raises(URDFError):
        validate_urdf_text(text, wrist=True)


def test_missing_tool_frame_is_only_a_wrist_error(urdf_text, edit_once):
    """Without the tool frame a URDF is fine in general but an error when wrist=True."""
    text = edit_once(urdf_text, TOOL_BLOCK, "")
    assert _errors(check_urdf_text(text)) == []
    errors = _errors(check_urdf_text(text, wrist=True))
    assert [(f.element, f.field) for f in errors] == [("link 'tool'", "presence")]


def test_finding_fields(urdf_text, edit_once):
    """A negative mass yields one Finding with element, field and value set."""
    text = edit_once(urdf_text, f'<mass value="{PITCH_MASS}"/>', f'<mass value="-{PITCH_MASS}"/>')
    errors = _errors(check_urdf_text(text, wrist=True))
    assert len(errors) == 1
    f = errors[0]
    assert (f.element, f.field, float(f.value)) == ("link 'pitch_link'", "inertial/mass", -_PITCH.mass)
    assert str(f).startswith("error: link 'pitch_link': inertial/mass = ")


def test_placeholder_mass_is_a_warning(urdf_text, edit_once, tmp_path):
    """A placeholder mass of 1e-5 kg is a warning, not an error, and load() keeps it in wrist.warnings."""
    text = edit_once(urdf_text, f'<mass value="{ROLL_MASS}"/>', '<mass value="1e-05"/>')
    findings = check_urdf_text(text, wrist=True)
    assert _errors(findings) == []
    assert len(findings) == 1
    assert findings[0].severity == "warning"
    assert findings[0].element == "link 'roll_link'"
    assert findings[0].field == "inertial/mass"
    path = tmp_path / "placeholder.urdf"
    path.write_text(text)
    w = wristdyn.model.wrist.load(path)
    assert [f.element for f in w.warnings] == ["link 'roll_link'"]
    assert w.total_mass == pytest.approx(_PITCH.mass + _SWING.mass + 1e-5, rel=1e-12)


def test_unreadable_file_is_an_error(tmp_path):
    """A missing file is an error finding for check_urdf and a URDFError for load()."""
    missing = tmp_path / "nope.urdf"
    findings = check_urdf(missing)
    assert len(findings) == 1 and findings[0].severity == "error"
    with pytest.raises(URDFError, match=r"nope\.urdf"):
        wristdyn.model.wrist.load(missing)


@pytest.mark.parametrize(
    ("old", "new"),
    [
        (f'<mass value="{PITCH_MASS}"/>', f'<mass value="-{PITCH_MASS}"/>'),
        (ROLL_INERTIA, TRIANGLE_VIOLATION),
    ],
    ids=["negative_mass", "triangle_inequality"],
)
def test_pinocchio_accepts_non_physical_urdf_silently(old, new, urdf_text, edit_once):
    """pin.buildModelFromXML loads a negative mass or a triangle-violating inertia without complaint."""
    text = edit_once(urdf_text, old, new)
    model = pin.buildModelFromXML(text)  # no exception: this is why wristdyn checks
    if "mass" in old:
        assert model.inertias[1].mass == pytest.approx(-_PITCH.mass)
    else:
        moments = sorted(model.inertias[3].inertia.diagonal())
        assert moments[0] + moments[1] < moments[2]
    assert _errors(check_urdf_text(text, wrist=True))

"""Physical validity of a URDF, stricter than the parsers.

Pinocchio, PyBullet and yourdfpy load URDFs with negative masses, inertia tensors
that violate the triangle inequality, non-unit or zero joint axes, inverted limits
or NaN without complaint (PyBullet even gives a link without ``<inertial>`` 1 kg).
:func:`check_urdf` lists every such problem as a :class:`Finding`;
:func:`validate_urdf` raises :class:`~wristdyn.errors.URDFError` when any is an
error. :func:`wristdyn.load` runs it on every URDF it is given.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from ..errors import URDFError
from .geometry import JOINT_NAMES, REQUIRED_FRAMES

_JOINT_TYPES = {"revolute", "continuous", "prismatic", "fixed", "floating", "planar"}
_AXIS_TOLERANCE = 1e-6
_TRIANGLE_TOLERANCE = 1e-9
PLACEHOLDER_MASS = 1e-3
"""Masses at or below this [kg] are reported as likely placeholders (a warning)."""


@dataclass(frozen=True)
class Finding:
    """One problem found in a URDF.

    Attributes:
        severity: ``"error"`` (refused) or ``"warning"`` (suspicious, accepted).
        element: The element, e.g. ``link 'pitch_link'``.
        field: The offending attribute, e.g. ``inertial/mass``.
        value: The offending value as text.
        message: What is wrong and what is valid.
    """

    severity: Literal["error", "warning"]
    element: str
    field: str
    value: str
    message: str

    def __str__(self) -> str:
        return f"{self.severity}: {self.element}: {self.field} = {self.value}: {self.message}"


def _floats(text: str | None, n: int) -> list[float] | None:
    """Parse n floats; None if the text is missing or malformed."""
    if text is None:
        return None
    try:
        values = [float(t) for t in text.split()]
    except ValueError:
        return None
    return values if len(values) == n else None


class _Checker:
    def __init__(self) -> None:
        self.findings: list[Finding] = []

    def add(self, severity: Literal["error", "warning"], element: str, fld: str, value: object, msg: str) -> None:
        self.findings.append(Finding(severity, element, fld, str(value), msg))

    def number(self, el: ET.Element, attr: str, where: str, fld: str) -> float | None:
        raw = el.get(attr)
        if raw is None:
            self.add("error", where, fld, "missing", "required attribute")
            return None
        try:
            value = float(raw)
        except ValueError:
            self.add("error", where, fld, raw, "not a number")
            return None
        if not math.isfinite(value):
            self.add("error", where, fld, raw, "must be finite")
            return None
        return value

    def origin(self, parent: ET.Element, where: str) -> None:
        origin = parent.find("origin")
        if origin is None:
            return
        for attr in ("xyz", "rpy"):
            raw = origin.get(attr)
            if raw is None:
                continue
            values = _floats(raw, 3)
            if values is None:
                self.add("error", where, f"origin/{attr}", raw, "must be three numbers")
            elif not all(math.isfinite(v) for v in values):
                self.add("error", where, f"origin/{attr}", raw, "must be finite")

    def inertial(self, link: ET.Element, where: str) -> bool:
        """Check a link's <inertial>; return True if it has positive mass."""
        inertial = link.find("inertial")
        if inertial is None:
            return False
        self.origin(inertial, where)
        mass_el = inertial.find("mass")
        mass = None
        if mass_el is None:
            self.add("error", where, "inertial/mass", "missing", "an <inertial> needs a <mass>")
        else:
            mass = self.number(mass_el, "value", where, "inertial/mass")
            if mass is not None and mass <= 0.0:
                self.add("error", where, "inertial/mass", mass, "must be > 0 [kg]")
                mass = None
            elif mass is not None and mass <= PLACEHOLDER_MASS:
                self.add("warning", where, "inertial/mass", mass, f"<= {PLACEHOLDER_MASS} kg: likely a placeholder")
        inertia_el = inertial.find("inertia")
        if inertia_el is None:
            self.add("error", where, "inertial/inertia", "missing", "an <inertial> needs an <inertia>")
            return mass is not None
        names = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
        values = [self.number(inertia_el, n, where, f"inertial/inertia/{n}") for n in names]
        if any(v is None for v in values):
            return mass is not None
        ixx, ixy, ixz, iyy, iyz, izz = (float(v) for v in values)  # type: ignore[arg-type]
        tensor = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        principal = np.linalg.eigvalsh(tensor)
        shown = "(" + ", ".join(f"{v:.6g}" for v in (ixx, ixy, ixz, iyy, iyz, izz)) + ")"
        if principal[0] <= 0.0:
            self.add(
                "error",
                where,
                "inertial/inertia",
                shown,
                f"not positive definite (principal moments {np.round(principal, 12).tolist()} kg.m^2)",
            )
        else:
            a, b, c = principal
            scale = float(principal.sum())
            if a + b < c - _TRIANGLE_TOLERANCE * scale:
                self.add(
                    "error",
                    where,
                    "inertial/inertia",
                    shown,
                    f"principal moments ({a:.6g}, {b:.6g}, {c:.6g}) violate the triangle inequality "
                    "I1 + I2 >= I3: no rigid body has this inertia",
                )
        return mass is not None

    def joint(self, joint: ET.Element, where: str, kind: str) -> None:
        self.origin(joint, where)
        if kind in {"revolute", "continuous", "prismatic", "planar"}:
            axis_el = joint.find("axis")
            raw = axis_el.get("xyz") if axis_el is not None else None
            if raw is None:
                # URDF default axis is (1, 0, 0): legal, but the toolkit's joints name theirs.
                pass
            else:
                axis = _floats(raw, 3)
                if axis is None or not all(math.isfinite(v) for v in axis):
                    self.add("error", where, "axis/xyz", raw, "must be three finite numbers")
                else:
                    norm = math.sqrt(sum(v * v for v in axis))
                    if abs(norm - 1.0) > _AXIS_TOLERANCE:
                        self.add("error", where, "axis/xyz", raw, f"norm {norm:.9g}: joint axes must be unit vectors")
        limit = joint.find("limit")
        if kind in {"revolute", "prismatic"}:
            if limit is None:
                self.add("error", where, "limit", "missing", f"a {kind} joint needs <limit lower upper>")
                return
            lower = self.number(limit, "lower", where, "limit/lower") if limit.get("lower") is not None else 0.0
            upper = self.number(limit, "upper", where, "limit/upper") if limit.get("upper") is not None else 0.0
            if lower is not None and upper is not None and not lower < upper:
                self.add("error", where, "limit", f"[{lower}, {upper}]", "lower must be < upper")
        if limit is not None:
            for attr in ("effort", "velocity"):
                if limit.get(attr) is not None:
                    value = self.number(limit, attr, where, f"limit/{attr}")
                    if value is not None and value < 0.0:
                        self.add("error", where, f"limit/{attr}", value, "must be >= 0")
        dynamics = joint.find("dynamics")
        if dynamics is not None:
            for attr in ("damping", "friction"):
                if dynamics.get(attr) is not None:
                    value = self.number(dynamics, attr, where, f"dynamics/{attr}")
                    if value is not None and value < 0.0:
                        self.add("error", where, f"dynamics/{attr}", value, "must be >= 0")


def check_urdf_text(text: str, *, wrist: bool = False, source: str = "<string>") -> list[Finding]:
    """List the problems of a URDF document.

    Args:
        text: The URDF XML.
        wrist: Also require what wristdyn needs of a wrist: joints ``pitch``
            (revolute), ``swing`` (revolute), ``roll`` (continuous) and the frames
            ``O1`` … ``O6``, ``floor_plate``, ``tool``, and a valid extension block.
        source: Name used in messages.

    Returns:
        Every finding, errors and warnings, in document order.
    """
    chk = _Checker()
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        chk.add("error", source, "xml", "unparsable", str(exc))
        return chk.findings
    if root.tag != "robot":
        chk.add("error", source, "root element", root.tag, "must be <robot>")
        return chk.findings
    links: dict[str, ET.Element] = {}
    for link in root.findall("link"):
        name = link.get("name")
        if not name:
            chk.add("error", "link", "name", "missing", "every <link> needs a name")
            continue
        if name in links:
            chk.add("error", f"link '{name}'", "name", name, "duplicate link name")
        links[name] = link
    massive = {name: chk.inertial(link, f"link '{name}'") for name, link in links.items()}
    joints: dict[str, ET.Element] = {}
    parent_of: dict[str, str] = {}
    children: dict[str, list[tuple[str, str]]] = {name: [] for name in links}
    for joint in root.findall("joint"):
        name = joint.get("name") or ""
        where = f"joint '{name}'"
        if not name:
            chk.add("error", "joint", "name", "missing", "every <joint> needs a name")
        elif name in joints:
            chk.add("error", where, "name", name, "duplicate joint name")
        joints[name] = joint
        kind = joint.get("type") or ""
        if kind not in _JOINT_TYPES:
            chk.add("error", where, "type", kind or "missing", f"must be one of {sorted(_JOINT_TYPES)}")
        parent_el, child_el = joint.find("parent"), joint.find("child")
        parent = parent_el.get("link") if parent_el is not None else None
        child = child_el.get("link") if child_el is not None else None
        for role, ref in (("parent", parent), ("child", child)):
            if ref is None or ref not in links:
                chk.add("error", where, f"{role}/link", ref or "missing", "must name an existing link")
        chk.joint(joint, where, kind)
        if parent in links and child in links:
            if child in parent_of:
                chk.add("error", where, "child/link", child, "link already has a parent joint (not a tree)")
            parent_of[child] = parent
            children[parent].append((child, kind))
    roots = [name for name in links if name not in parent_of]
    if links and len(roots) != 1:
        chk.add("error", source, "tree", roots, "a URDF must have exactly one root link")
    # Cycles: walk up from every link.
    for start in links:
        seen, node = {start}, start
        while node in parent_of:
            node = parent_of[node]
            if node in seen:
                chk.add("error", f"link '{start}'", "tree", node, "kinematic loop: URDF must be a tree")
                break
            seen.add(node)

    for joint_name, joint in joints.items():
        if joint.get("type") in {"revolute", "continuous", "prismatic", "floating", "planar"}:
            child_el = joint.find("child")
            child = child_el.get("link") if child_el is not None else None
            if child in links and not _subtree_has_mass(child, children, massive):
                chk.add(
                    "error",
                    f"link '{child}'",
                    "inertial",
                    "missing",
                    f"moved by joint '{joint_name}' but neither it nor anything it carries has mass "
                    "(the mass matrix would be singular; PyBullet would silently give it 1 kg)",
                )
    if wrist:
        _check_wrist(chk, root, links, joints)
    return chk.findings


def _subtree_has_mass(link: str, children: dict[str, list[tuple[str, str]]], massive: dict[str, bool]) -> bool:
    """True if ``link`` or any descendant has mass (a massless link inside a chain is fine)."""
    stack = [link]
    while stack:
        node = stack.pop()
        if massive.get(node, False):
            return True
        stack.extend(c for c, _ in children.get(node, []))
    return False


def _check_wrist(chk: _Checker, root: ET.Element, links: dict[str, ET.Element], joints: dict[str, ET.Element]) -> None:
    expected = dict(zip(JOINT_NAMES, ("revolute", "revolute", "continuous"), strict=True))
    for name, kind in expected.items():
        joint = joints.get(name)
        if joint is None:
            chk.add("error", f"joint '{name}'", "presence", "missing", f"a wrist needs a {kind} joint named '{name}'")
        elif joint.get("type") != kind:
            chk.add("error", f"joint '{name}'", "type", joint.get("type"), f"must be {kind}")
    for frame in REQUIRED_FRAMES:
        if frame not in links:
            chk.add(
                "error", f"link '{frame}'", "presence", "missing", "a wrist needs this frame (a link on a fixed joint)"
            )
    ext = root.find("wristdyn")
    if ext is None:
        return
    for arm in ext.findall("armature"):
        where = f"wristdyn/armature '{arm.get('joint')}'"
        if arm.get("joint") not in joints:
            chk.add("error", where, "joint", arm.get("joint"), "must name a joint")
        value = chk.number(arm, "value", where, "value")
        if value is not None and value < 0.0:
            chk.add("error", where, "value", value, "must be >= 0 [kg.m^2]")
    for cyl in ext.findall("cylinder"):
        where = f"wristdyn/cylinder '{cyl.get('name')}'"
        for attr in ("base_pivot", "rod_pivot"):
            if cyl.get(attr) not in links:
                chk.add("error", where, attr, cyl.get(attr), "must name a pivot frame")
        for attr in ("barrel_radius", "rod_radius"):
            value = chk.number(cyl, attr, where, attr)
            if value is not None and value <= 0.0:
                chk.add("error", where, attr, value, "must be > 0 [m]")
        for part in ("barrel", "rod"):
            el = cyl.find(part)
            if el is None:
                chk.add("error", where, part, "missing", f"needs a <{part} mass com inertia/>")
                continue
            for attr, valid in (("mass", "> 0 [kg]"), ("com", ">= 0 [m]"), ("inertia", "> 0 [kg.m^2]")):
                value = chk.number(el, attr, where, f"{part}/{attr}")
                if value is not None and (value < 0.0 or (attr in {"mass", "inertia"} and value == 0.0)):
                    chk.add("error", where, f"{part}/{attr}", value, f"must be {valid}")
            if el.get("axial_inertia") is not None:
                axial = chk.number(el, "axial_inertia", where, f"{part}/axial_inertia")
                transverse = _float_or_none(el.get("inertia"))
                if axial is not None and (axial < 0.0 or (transverse is not None and axial > 2.0 * transverse)):
                    chk.add(
                        "error",
                        where,
                        f"{part}/axial_inertia",
                        axial,
                        "must be in [0, 2 x transverse inertia] (triangle inequality) [kg.m^2]",
                    )


def _float_or_none(text: str | None) -> float | None:
    try:
        return float(text) if text is not None else None
    except ValueError:
        return None


def check_urdf(path: str | Path, *, wrist: bool = False) -> list[Finding]:
    """List the problems of a URDF file (see :func:`check_urdf_text`).

    Args:
        path: Path of the URDF file.
        wrist: Also require what wristdyn needs of a wrist.

    Returns:
        Every finding, errors and warnings.
    """
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        return [Finding("error", str(path), "file", "unreadable", str(exc))]
    return check_urdf_text(text, wrist=wrist, source=str(path))


def validate_urdf_text(text: str, *, wrist: bool = False, source: str = "<string>") -> list[Finding]:
    """Raise on any error in a URDF document; return its warnings.

    Args:
        text: The URDF XML.
        wrist: Also require what wristdyn needs of a wrist.
        source: Name used in messages.

    Returns:
        The warnings (suspicious but accepted).

    Raises:
        URDFError: If there is any error; its ``findings`` lists them all.
    """
    findings = check_urdf_text(text, wrist=wrist, source=source)
    errors = [f for f in findings if f.severity == "error"]
    if errors:
        raise URDFError(source, errors)
    return [f for f in findings if f.severity == "warning"]

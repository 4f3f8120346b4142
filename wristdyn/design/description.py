"""A wrist's design parameters (:class:`WristDesign`) and the URDF generated from them.

A design is the single source of truth for every number of a wrist: the paper's
linkage symbols (a1, b1, c1, e1, a2, b2, c2, e2, l0), the joint limits, the part
sizes (:class:`~wristdyn.design.parts.PartSizes`) from which each link's solids are
computed (and from them masses, centres of mass, inertia tensors *and* visuals), the
roll armature and the cylinders' sizes
(:class:`~wristdyn.design.cylinders.CylinderDesign`), from which their own bodies
follow. :func:`default_design` is the shipped wrist; ``urdf/hydraulic_wrist.urdf``
is generated from it by
``wristdyn urdf`` and a test checks that the committed file is up
to date. Everything downstream (:class:`wristdyn.WristGeometry`, linkages,
visuals) is read back from the URDF, so a user's own URDF works the same way.

Frames (all link frames coincide with Σ0 at q = 0, as every joint origin is the
identity):

* ``base`` = Σ0: origin where the pitch axis x0 and the swing axis meet; +z0 along
  the tool axis at q = 0 (the wrist hangs down when gravity is along +z0).
* ``pitch_link`` rotates about x0 by α, ``swing_link`` about the rotated y by β,
  ``roll_link`` about the tool axis z by γ; ``tool`` = P at (0, 0, l0).
* ``O1`` … ``O6``: cylinder pivots (Figs. 3 and 4), ``floor_plate``: the floor
  plate's face, from which b1 and e1 are measured.
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import ArgumentTypeError, ParameterError
from . import parts
from .cylinders import CylinderBodies, CylinderDesign, cylinder_bodies
from .geometry import CYLINDER_PIVOTS, WristGeometry
from .parts import PartSizes
from .solids import STEEL_DENSITY, Inertial, Solid, Vector3, bar, composite_inertial, rpy_to_matrix

__all__ = [
    "STEEL_DENSITY",
    "CylinderBodies",
    "CylinderDesign",
    "Inertial",
    "PartSizes",
    "Solid",
    "WristDesign",
    "bar",
    "composite_inertial",
    "default_design",
    "rpy_to_matrix",
    "urdf_text",
]


SOURCE_ROOT = Path(__file__).resolve().parents[2]
"""The folder holding the ``wristdyn`` package: the repository in a source checkout, site-packages when installed."""

DEFAULT_URDF_PATH = SOURCE_ROOT / "urdf" / "hydraulic_wrist.urdf"
"""Where the generated URDF of the default wrist is committed (in a source checkout)."""

URDF_README_PATH = DEFAULT_URDF_PATH.parent / "README.md"
"""The URDF's provenance document, whose table at the end is generated too."""

_BEGIN = "<!-- BEGIN GENERATED: wristdyn urdf -->"
_END = "<!-- END GENERATED -->"


_DEG = math.pi / 180.0


@dataclass(frozen=True)
class WristDesign:
    """Design parameters of a hydraulic wrist, with the paper's symbols (defaults: the shipped wrist).

    Every solid, inertia, visual and cylinder body follows from these numbers
    (:mod:`wristdyn.design.parts`, :mod:`wristdyn.design.cylinders`), so
    ``dataclasses.replace(design, l0=0.45)`` is a new wrist whose shaft and flange
    follow the tool point, and ``replace(design, pitch_cylinder=replace(design.pitch_cylinder,
    bore=0.05))`` one whose pitch cylinder's bodies follow the bore.

    Attributes:
        l0: Distance from Σ0's origin to the tool point P (the flange face) [m].
        a1: Horizontal (y0) distance between pivots O1 and O2 [m].
        b1: Distance of O2 (on the pitch axis) from the floor plate [m].
        e1: Distance of O1 from the floor plate [m].
        c1: Crank length |O2O3| [m].
        pitch_plane_x: x0 coordinate of the pitch linkage plane [m].
        phi1_at_zero: Angle O1-O2-O3 at α = 0 [rad]; sets where O3 sits on the
            pitch component (π/2 centres the transmission angle on the range).
        a2: Distance of O5 from O4 along the pitch axis [m].
        e2: Distance of O5 from the swing-axis plane (along the tool axis) [m].
        b2: Distance of O6 from O4 along the tool axis [m].
        c2: Distance of O6 from the tool (roll) axis [m].
        swing_plane_y: y coordinate of the swing linkage plane in the pitch link [m].
        alpha_min: Pitch lower limit [rad].
        alpha_max: Pitch upper limit [rad].
        beta_min: Side-swing lower limit [rad].
        beta_max: Side-swing upper limit [rad].
        roll_armature: Roll motor rotor + constant-velocity shaft inertia on γ [kg.m^2].
        pitch_velocity_limit: [rad/s]. swing_velocity_limit: [rad/s].
        roll_velocity_limit: [rad/s].
        pitch_effort_limit: [N.m]. swing_effort_limit: [N.m]. roll_effort_limit: [N.m].
        parts: Sizes of the links' parts (plate, supports, yoke, shaft, flange …).
        pitch_cylinder: Sizes of the pitch cylinder (bore, rod, wall …).
        swing_cylinder: Sizes of the side-swing cylinder.
    """

    l0: float = 0.30
    a1: float = 0.16
    b1: float = 0.18
    e1: float = 0.06
    c1: float = 0.07
    pitch_plane_x: float = 0.125
    phi1_at_zero: float = 90.0 * _DEG
    a2: float = 0.16
    e2: float = 0.12
    b2: float = 0.08
    c2: float = 0.06
    swing_plane_y: float = -0.10
    alpha_min: float = -35.0 * _DEG
    alpha_max: float = 35.0 * _DEG
    beta_min: float = -30.0 * _DEG
    beta_max: float = 30.0 * _DEG
    roll_armature: float = 2.5e-4
    pitch_velocity_limit: float = 1.5
    swing_velocity_limit: float = 1.5
    roll_velocity_limit: float = 6.0
    pitch_effort_limit: float = 1500.0
    swing_effort_limit: float = 1500.0
    roll_effort_limit: float = 60.0
    parts: PartSizes = field(default_factory=PartSizes)
    pitch_cylinder: CylinderDesign = field(default_factory=CylinderDesign)
    swing_cylinder: CylinderDesign = field(default_factory=CylinderDesign)

    def __post_init__(self) -> None:
        for name in ("l0", "a1", "b1", "e1", "c1", "a2", "e2", "b2", "c2"):
            value = getattr(self, name)
            if (
                isinstance(value, bool)
                or not isinstance(value, int | float)
                or not (math.isfinite(value) and value > 0)
            ):
                raise ParameterError(name, value, "finite and > 0 [m]")
        for name in (
            "pitch_plane_x",
            "phi1_at_zero",
            "swing_plane_y",
            "alpha_min",
            "alpha_max",
            "beta_min",
            "beta_max",
        ):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
                raise ParameterError(name, value, "a finite number")
        if not self.b1 > self.e1:
            raise ParameterError("e1", self.e1, f"< b1 = {self.b1} m (O1 lies between O2 and the floor plate)")
        if not self.alpha_min < 0.0 < self.alpha_max:
            raise ParameterError("alpha_min, alpha_max", (self.alpha_min, self.alpha_max), "alpha_min < 0 < alpha_max")
        if not self.beta_min < 0.0 < self.beta_max:
            raise ParameterError("beta_min, beta_max", (self.beta_min, self.beta_max), "beta_min < 0 < beta_max")
        if not (math.isfinite(self.roll_armature) and self.roll_armature >= 0.0):
            raise ParameterError("roll_armature", self.roll_armature, "finite and >= 0 [kg.m^2]")
        for name, kind in (
            ("parts", PartSizes),
            ("pitch_cylinder", CylinderDesign),
            ("swing_cylinder", CylinderDesign),
        ):
            if not isinstance(getattr(self, name), kind):
                raise ArgumentTypeError(f"WristDesign.{name}", getattr(self, name), f"a {kind.__name__}")

    @property
    def base_solids(self) -> tuple[Solid, ...]:
        """Floor plate, supports, brackets, motor housing (:func:`.parts.base_solids`)."""
        return parts.base_solids(self)

    @property
    def pitch_solids(self) -> tuple[Solid, ...]:
        """Pitch component: yoke, crank, swing-cylinder bracket (:func:`.parts.pitch_solids`)."""
        return parts.pitch_solids(self)

    @property
    def swing_solids(self) -> tuple[Solid, ...]:
        """Side-swing end cover, lugs, rod lug (:func:`.parts.swing_solids`)."""
        return parts.swing_solids(self)

    @property
    def roll_solids(self) -> tuple[Solid, ...]:
        """Roll output shaft and end flange (:func:`.parts.roll_solids`)."""
        return parts.roll_solids(self)

    def links(self) -> tuple[tuple[str, tuple[Solid, ...]], ...]:
        """(link name, solids) of the four links, base to roll."""
        return (
            ("base", self.base_solids),
            ("pitch_link", self.pitch_solids),
            ("swing_link", self.swing_solids),
            ("roll_link", self.roll_solids),
        )

    # --- pivot positions, each in the frame of the link that carries it -----------
    def pivots(self) -> dict[str, tuple[str, Vector3]]:
        """Pivot positions: name → (carrying link, position in that link [m]).

        O1 on the base, O2…O5 on the pitch link, O6 on the swing link; at q = 0 all
        link frames coincide with Σ0.
        """
        xp, ys = self.pitch_plane_x, self.swing_plane_y
        o1 = (xp, self.a1, -(self.b1 - self.e1))
        theta1 = math.atan2(o1[2], o1[1])  # direction of O2→O1 about +x0, from +y0
        theta3 = theta1 + self.phi1_at_zero
        o3 = (xp, self.c1 * math.cos(theta3), self.c1 * math.sin(theta3))
        return {
            "O1": ("base", o1),
            "O2": ("pitch_link", (xp, 0.0, 0.0)),
            "O3": ("pitch_link", o3),
            "O4": ("pitch_link", (0.0, ys, 0.0)),
            "O5": ("pitch_link", (-self.a2, ys, self.e2)),
            "O6": ("swing_link", (self.c2, ys, self.b2)),
        }

    def geometry(self) -> WristGeometry:
        """The paper's symbols of this design, with l1 and l2 from the pivots at the lower limits (ERRATA E4).

        The same numbers :func:`wristdyn.design.geometry.geometry_from_model` measures on
        the loaded model (a test holds them together); computed here without building
        one, as the cylinder bodies need the strokes before the URDF exists.
        """
        piv = self.pivots()
        o1, o3 = np.array(piv["O1"][1]), np.array(piv["O3"][1])
        o5, o6 = np.array(piv["O5"][1]), np.array(piv["O6"][1])
        ca, sa = math.cos(self.alpha_min), math.sin(self.alpha_min)
        cb, sb = math.cos(self.beta_min), math.sin(self.beta_min)
        o3_low = np.array([o3[0], ca * o3[1] - sa * o3[2], sa * o3[1] + ca * o3[2]])  # Rx(α_min)·O3
        o6_low = np.array([cb * o6[0] + sb * o6[2], o6[1], -sb * o6[0] + cb * o6[2]])  # Ry(β_min)·O6
        return WristGeometry(
            l0=self.l0,
            a1=self.a1,
            b1=self.b1,
            c1=self.c1,
            e1=self.e1,
            l1=float(np.linalg.norm(o3_low - o1)),
            a2=self.a2,
            b2=self.b2,
            c2=self.c2,
            e2=self.e2,
            l2=float(np.linalg.norm(o6_low - o5)),
            alpha_min=self.alpha_min,
            alpha_max=self.alpha_max,
            beta_min=self.beta_min,
            beta_max=self.beta_max,
        )

    def cylinder_bodies(self) -> dict[str, CylinderBodies]:
        """The pitch and swing cylinders' bodies from their sizes, strokes and retracted lengths.

        Raises:
            ParameterError: If a stroke is longer than its cylinder allows.
            GeometryError: If a linkage triangle cannot close or nears a dead point.
        """
        from ..linkage.triangle import Linkages

        links = Linkages.from_geometry(self.geometry())
        return {
            "pitch": cylinder_bodies(self.pitch_cylinder, links.pitch.l, links.pitch.stroke_max),
            "swing": cylinder_bodies(self.swing_cylinder, links.swing.l, links.swing.stroke_max),
        }

    def urdf(self) -> str:
        """The design's URDF text (:func:`urdf_text`), unchecked: see :meth:`write_urdf`."""
        return urdf_text(self)

    def write_urdf(self, path: str | Path) -> Path:
        """Check the design (:func:`wristdyn.design.checks.check_design`) and write its URDF.

        Args:
            path: Output file.

        Returns:
            The path written.
        """
        from .checks import check_design

        text = check_design(self)
        out = Path(path)
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(text)
        return out


def default_design() -> WristDesign:
    """The shipped wrist: a compact 3-DOF mining wrist of about 33 kg.

    Sizes are those of a 100 mm-class hydraulic wrist for a coal-mine manipulator
    (floor plate 0.26 m × 0.34 m, l0 = 0.30 m); masses follow from steel density and
    a fill fraction per part. ``urdf/README.md`` documents each choice. It equals
    ``WristDesign()``.
    """
    return WristDesign()


# --- URDF text ---------------------------------------------------------------------
_MATERIALS = {
    "steel": (0.62, 0.64, 0.68, 1.0),
    "motor": (0.85, 0.45, 0.10, 1.0),
    "sensor": (0.15, 0.35, 0.75, 1.0),
}


def format_number(x: float) -> str:
    """A number as the URDF carries it: the shortest text that round-trips exactly.

    Integers are written without a decimal point ("1", "0"), everything else with
    ``repr`` so that the URDF holds the design's doubles bit for bit.

    Args:
        x: The number.
    """
    x = float(x)
    if x.is_integer() and abs(x) < 1e15:
        return str(int(x))
    return repr(x)


_f = format_number


def _v(xs: tuple[float, ...] | np.ndarray) -> str:
    return " ".join(_f(float(x)) for x in xs)


def _link_xml(name: str, solids: tuple[Solid, ...]) -> list[str]:
    out = [f'  <link name="{name}">']
    if solids:
        inertial = composite_inertial(solids)
        inn = inertial.inertia
        out += [
            "    <inertial>",
            f'      <origin xyz="{_v(inertial.com)}" rpy="0 0 0"/>',
            f'      <mass value="{_f(inertial.mass)}"/>',
            f'      <inertia ixx="{_f(inn[0, 0])}" ixy="{_f(inn[0, 1])}" ixz="{_f(inn[0, 2])}" '
            f'iyy="{_f(inn[1, 1])}" iyz="{_f(inn[1, 2])}" izz="{_f(inn[2, 2])}"/>',
            "    </inertial>",
        ]
    for s in solids:
        geom = (
            f'<box size="{_v(s.size)}"/>'
            if s.shape == "box"
            else f'<cylinder radius="{_f(s.size[0])}" length="{_f(s.size[1])}"/>'
        )
        out += [
            f'    <visual name="{s.name}">',
            f'      <origin xyz="{_v(s.xyz)}" rpy="{_v(s.rpy)}"/>',
            f"      <geometry>{geom}</geometry>",
            f'      <material name="{s.material}"/>',
            "    </visual>",
        ]
    out.append("  </link>")
    return out


def _frame_xml(name: str, parent: str, xyz: Vector3) -> list[str]:
    return [
        f'  <joint name="{name}_joint" type="fixed">',
        f'    <parent link="{parent}"/>',
        f'    <child link="{name}"/>',
        f'    <origin xyz="{_v(xyz)}" rpy="0 0 0"/>',
        "  </joint>",
        f'  <link name="{name}"/>',
    ]


def _joint_xml(
    name: str,
    kind: str,
    parent: str,
    child: str,
    axis: Vector3,
    limits: tuple[float, float] | None,
    effort: float,
    velocity: float,
) -> list[str]:
    lim = (
        f'    <limit lower="{_f(limits[0])}" upper="{_f(limits[1])}" effort="{_f(effort)}" velocity="{_f(velocity)}"/>'
        if limits is not None
        else f'    <limit effort="{_f(effort)}" velocity="{_f(velocity)}"/>'
    )
    return [
        f'  <joint name="{name}" type="{kind}">',
        f'    <parent link="{parent}"/>',
        f'    <child link="{child}"/>',
        '    <origin xyz="0 0 0" rpy="0 0 0"/>',
        f'    <axis xyz="{_v(axis)}"/>',
        lim,
        '    <dynamics damping="0" friction="0"/>',
        "  </joint>",
    ]


def _cylinder_xml(name: str, base_pivot: str, rod_pivot: str, c: CylinderBodies) -> list[str]:
    return [
        f'    <cylinder name="{name}" base_pivot="{base_pivot}" rod_pivot="{rod_pivot}"'
        f' barrel_radius="{_f(c.barrel_radius)}" rod_radius="{_f(c.rod_radius)}">',
        f'      <barrel mass="{_f(c.barrel_mass)}" com="{_f(c.barrel_com)}" inertia="{_f(c.barrel_inertia)}"'
        f' axial_inertia="{_f(c.barrel_axial_inertia)}"/>',
        f'      <rod mass="{_f(c.rod_mass)}" com="{_f(c.rod_com)}" inertia="{_f(c.rod_inertia)}"'
        f' axial_inertia="{_f(c.rod_axial_inertia)}"/>',
        "    </cylinder>",
    ]


def urdf_text(design: WristDesign) -> str:
    """Generate the URDF of a wrist design.

    Args:
        design: The design parameters.

    Returns:
        The URDF document as text (deterministic: same design, same bytes).
    """
    piv = design.pivots()
    lines = [
        '<?xml version="1.0"?>',
        "<!-- Generated by `wristdyn urdf` from wristdyn/design/description.py."
        " Do not edit: edit the design and regenerate. -->",
        '<robot name="hydraulic_wrist">',
    ]
    for mat, rgba in _MATERIALS.items():
        lines += [f'  <material name="{mat}">', f'    <color rgba="{_v(rgba)}"/>', "  </material>"]
    lines += _link_xml("base", design.base_solids)
    lines += _frame_xml("floor_plate", "base", (0.0, 0.0, -design.b1))
    lines += _joint_xml(
        "pitch",
        "revolute",
        "base",
        "pitch_link",
        (1.0, 0.0, 0.0),
        (design.alpha_min, design.alpha_max),
        design.pitch_effort_limit,
        design.pitch_velocity_limit,
    )
    lines += _link_xml("pitch_link", design.pitch_solids)
    lines += _joint_xml(
        "swing",
        "revolute",
        "pitch_link",
        "swing_link",
        (0.0, 1.0, 0.0),
        (design.beta_min, design.beta_max),
        design.swing_effort_limit,
        design.swing_velocity_limit,
    )
    lines += _link_xml("swing_link", design.swing_solids)
    lines += _joint_xml(
        "roll",
        "continuous",
        "swing_link",
        "roll_link",
        (0.0, 0.0, 1.0),
        None,
        design.roll_effort_limit,
        design.roll_velocity_limit,
    )
    lines += _link_xml("roll_link", design.roll_solids)
    for name, (parent, xyz) in piv.items():
        lines += _frame_xml(name, parent, xyz)
    lines += _frame_xml("tool", "roll_link", (0.0, 0.0, design.l0))
    lines += [
        "  <!-- wristdyn extension: read by wristdyn.load(); other URDF parsers ignore it. -->",
        "  <wristdyn>",
        f'    <armature joint="roll" value="{_f(design.roll_armature)}"/>',
    ]
    for name, bodies in design.cylinder_bodies().items():
        lines += _cylinder_xml(name, *CYLINDER_PIVOTS[name], bodies)
    lines += ["  </wristdyn>", "</robot>", ""]
    return "\n".join(lines)


def inertial_table(design: WristDesign) -> str:
    """Markdown table of each link's mass, centre of mass and inertia tensor.

    Args:
        design: The design parameters.

    Returns:
        The table, as written between the markers of ``urdf/README.md``.
    """
    rows = [
        "| link | mass [kg] | centre of mass [m] | Ixx, Iyy, Izz [kg.m^2] | Ixy, Ixz, Iyz [kg.m^2] |",
        "|---|---|---|---|---|",
    ]
    for name, solids in design.links():
        inertial = composite_inertial(solids)
        i = inertial.inertia
        rows.append(
            f"| {name} | {inertial.mass:.3f} | ({', '.join(f'{c:.4f}' for c in inertial.com)}) | "
            f"{i[0, 0]:.4e}, {i[1, 1]:.4e}, {i[2, 2]:.4e} | {i[0, 1]:.3e}, {i[0, 2]:.3e}, {i[1, 2]:.3e} |"
        )
    rows.append("")
    rows.append("| solid | link part of | mass [kg] |")
    rows.append("|---|---|---|")
    for name, solids in design.links():
        for s in solids:
            rows.append(f"| {s.name} | {name} | {s.mass:.3f} |")
    return "\n".join(rows)


def readme_text(current: str, design: WristDesign) -> str:
    """``urdf/README.md`` with its generated table replaced by the design's.

    Args:
        current: The README as it is.
        design: The design parameters.

    Returns:
        The README text with a fresh table between the markers.
    """
    head, _, rest = current.partition(_BEGIN)
    _, _, tail = rest.partition(_END)
    return f"{head}{_BEGIN}\n{inertial_table(design)}\n{_END}{tail}"


def source_checkout() -> bool:
    """Whether this copy of wristdyn runs from a source checkout (or an editable install of one).

    The one place that decides it: the package's parent folder holds the project's
    ``pyproject.toml`` (an installed copy's parent is site-packages, which has none).
    In a checkout, ``wristdyn urdf`` may rewrite the committed ``urdf/`` and
    ``wristdyn bench`` finds ``benchmarks/``; an installed copy writes nothing beside
    its package.
    """
    try:
        text = (SOURCE_ROOT / "pyproject.toml").read_text()
    except OSError:
        return False
    return 'name = "wristdyn"' in text


def cached_urdf_path() -> Path:
    """Where an installed copy keeps the generated default URDF (the user cache; not written here)."""
    from .._cache import generated_directory

    return generated_directory() / DEFAULT_URDF_PATH.name


def default_urdf_path() -> Path:
    """The URDF of the default wrist as a file.

    In a source checkout (or an editable install) that is the committed
    ``urdf/hydraulic_wrist.urdf``. An installed copy of the package has no ``urdf/``
    folder beside it, so the same text, generated from :func:`default_design` (the
    committed file equals it byte for byte, see ``wristdyn urdf --check``), is
    written once into the user cache (:func:`wristdyn._cache.generated_directory`).
    """
    if source_checkout() and DEFAULT_URDF_PATH.is_file():
        return DEFAULT_URDF_PATH
    from .._cache import write_if_changed

    return write_if_changed(cached_urdf_path(), urdf_text(default_design()))


def _inside(path: Path, folder: Path) -> bool:
    try:
        path.resolve().relative_to(folder.resolve())
    except ValueError:
        return False
    return True


def main(argv: list[str] | None = None) -> int:
    """Write (or check) the URDF of the default design.

    In a source checkout: writes (``--check``: checks) the committed
    ``urdf/hydraulic_wrist.urdf`` and the table of ``urdf/README.md``, or the URDF
    alone at ``--out``. In an installed copy there is nothing committed: ``--check``
    checks the generated copy that :func:`wristdyn.load` uses (in the user cache),
    and writing needs an explicit ``--out`` outside the package (nothing is written
    into site-packages).

    Args:
        argv: Command-line arguments; ``--check`` exits 1 if the file is stale.

    Returns:
        Process exit code: 0 ok, 1 stale (``--check``), 2 refused.
    """
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument("--check", action="store_true", help="exit 1 if the URDF (and its README table) is out of date")
    parser.add_argument(
        "--out", type=Path, default=None, help="output path (default: the committed urdf/ of a source checkout)"
    )
    args = parser.parse_args(argv)
    design = default_design()
    checkout = source_checkout()
    if args.out is not None and not checkout and _inside(args.out, SOURCE_ROOT):
        print(
            f"wristdyn urdf: refusing to write {args.out}: it is inside the installed package's folder "
            f"{SOURCE_ROOT}; give an --out path elsewhere",
            file=sys.stderr,
        )
        return 2
    if args.out is None and not checkout:
        cached = cached_urdf_path()
        if args.check:
            if not cached.is_file():
                print(f"{cached}: not generated yet (wristdyn.load() writes it on first use); nothing is stale")
                return 0
            if cached.read_text() != urdf_text(design):
                print(f"{cached} is out of date: wristdyn.load() rewrites it on its next call", file=sys.stderr)
                return 1
            print(f"{cached}: up to date (the generated default URDF that wristdyn.load() uses)")
            return 0
        print(
            "wristdyn urdf: this is an installed copy (no source checkout): the default URDF is generated from "
            f"wristdyn/design/description.py into {cached} whenever wristdyn.load() needs it, so there is nothing to "
            "regenerate. To write a copy, give a path: wristdyn urdf --out my_wrist.urdf",
            file=sys.stderr,
        )
        return 2
    out = args.out if args.out is not None else DEFAULT_URDF_PATH
    outputs = {out: urdf_text(design)}
    if checkout and out == DEFAULT_URDF_PATH and URDF_README_PATH.exists():
        outputs[URDF_README_PATH] = readme_text(URDF_README_PATH.read_text(), design)
    if args.check:
        stale = [p for p, text in outputs.items() if not p.exists() or p.read_text() != text]
        for p in stale:
            print(f"{p} is out of date: run `wristdyn urdf`", file=sys.stderr)
        return 1 if stale else 0
    for p, text in outputs.items():
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text)
        print(f"wrote {p}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Refusals of designs that cannot work, each naming the parameter and its valid range.

:func:`check_design` runs, in order (the first failure raises
:class:`~wristdyn.errors.ParameterError`):

1. **Impossible triangle**: over the joint range the pivots cannot form the
   linkage's triangle with the rod extending as the angle rises (the crank angle
   φ = ∠(barrel pivot, joint, rod pivot) lies outside (0°, 180°) over the whole
   range, or the range spans 180° or more).
2. **Dead point on the stroke**: φ reaches 0° or 180° inside the range (the
   cylinder and the crank line up: transmission angle 0° or 180°), or comes within
   :data:`wristdyn.linkage.triangle.DEAD_POINT_SIN` of it.
3. **Transmission angle** θ (between the cylinder axis and the crank, at the rod
   pivot) outside [:data:`MIN_TRANSMISSION_ANGLE`, 180° − it] anywhere on the stroke:
   below 30° the cylinder spends most of its force on the bearings (the classic
   rule for four-bar and cylinder linkages, e.g. Hartenberg & Denavit, *Kinematic
   Synthesis of Linkages*, 1964, §3.9).
4. **Stroke longer than the cylinder allows**: the stroke S from the linkage must
   fit the retracted pivot-to-pivot length l with the barrel's end cap, piston,
   gland and rod eye (:func:`wristdyn.design.cylinders.max_stroke`).
5. **Parts that collide over the range**: the links' solids (the URDF's visual
   geometry, which is what :func:`wristdyn.load`'s model and the viewer carry) are
   checked with coal at a grid of :data:`COLLISION_SAMPLES` α × β values (and three
   roll angles). Parts of links that do not share a joint must never touch; parts of
   adjacent links that touch at q = 0 are mounted together (a hub in its support)
   and are not checked, any other pair of adjacent-link parts must not touch either.
   The cylinders' own bodies are not part of this check.

It returns the design's URDF text, which :func:`wristdyn.load` and
:meth:`WristDesign.write_urdf` then use.
"""

from __future__ import annotations

import functools
import hashlib
import itertools
import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from ..errors import GeometryError, ParameterError
from ..linkage.triangle import Linkages
from .cylinders import max_stroke
from .geometry import signed_angle

if TYPE_CHECKING:
    from .description import WristDesign

MIN_TRANSMISSION_ANGLE = math.radians(30.0)
"""Least transmission angle allowed anywhere on a stroke [rad] (and at most π minus it)."""

COLLISION_SAMPLES = 9
"""Joint angles sampled per axis (pitch and swing, limits included) by the collision check."""

_ROLL_SAMPLES = (0.0, 2.0 * math.pi / 3.0, 4.0 * math.pi / 3.0)


def crank_angles(design: WristDesign) -> dict[str, tuple[float, float]]:
    """The crank angle φ of each linkage at the lower and upper joint limits [rad].

    Pitch: φ1 = ∠O1O2O3 = ``phi1_at_zero`` + α. Swing: φ2 = ∠O5O4O6 (signed about the
    swing axis) + β. Extending a rod increases φ and the joint angle together.
    """
    piv = design.pivots()
    o4, o5, o6 = (np.array(piv[k][1]) for k in ("O4", "O5", "O6"))
    phi2 = signed_angle(o5 - o4, o6 - o4, np.array([0.0, 1.0, 0.0]))
    phi1 = design.phi1_at_zero
    return {
        "pitch": (phi1 + design.alpha_min, phi1 + design.alpha_max),
        "swing": (phi2 + design.beta_min, phi2 + design.beta_max),
    }


_NAMES = {
    "pitch": ("phi1_at_zero", "alpha", "the angle O1-O2-O3 at alpha = 0"),
    "swing": ("a2, e2, b2, c2", "beta", "the angle O5-O4-O6 at beta = 0 (from the pivots O5 and O6)"),
}


def _check_triangles(design: WristDesign) -> None:
    for name, (lo, hi) in crank_angles(design).items():
        field, joint, what = _NAMES[name]
        span = hi - lo
        at_zero = lo - (design.alpha_min if name == "pitch" else design.beta_min)
        low, high = lo - at_zero, hi - at_zero  # the joint limits
        valid = f"{what} in ({math.degrees(-low):.4g}, {math.degrees(math.pi - high):.4g}) deg"
        if span >= math.pi:
            raise ParameterError(
                f"{joint}_min, {joint}_max",
                (low, high),
                f"an {joint} range under 180 deg: no {name} triangle closes over {math.degrees(span):.4g} deg",
            )
        if hi <= 0.0 or lo >= math.pi:
            raise ParameterError(
                field,
                f"{math.degrees(at_zero):.6g} deg",
                f"{valid}: the {name} pivots cannot form the triangle over {joint} in "
                f"[{math.degrees(low):.4g}, {math.degrees(high):.4g}] deg (impossible triangle)",
            )
        if lo <= 0.0 or hi >= math.pi:
            where = low - lo if lo <= 0.0 else high - (hi - math.pi)
            raise ParameterError(
                field,
                f"{math.degrees(at_zero):.6g} deg",
                f"{valid}: the {name} cylinder passes a dead point (transmission angle 0 or 180 deg) at "
                f"{joint} = {math.degrees(where):.4g} deg, "
                f"inside [{math.degrees(low):.4g}, {math.degrees(high):.4g}] deg",
            )


def _linkages(design: WristDesign) -> Linkages:
    try:
        return Linkages.from_geometry(design.geometry())
    except GeometryError as exc:  # near a dead point (|sin| < DEAD_POINT_SIN)
        raise ParameterError("pivots and joint limits", str(exc), "a linkage away from its dead points") from exc


def _check_transmission(design: WristDesign, links: Linkages) -> None:
    lo_ok, hi_ok = MIN_TRANSMISSION_ANGLE, math.pi - MIN_TRANSMISSION_ANGLE
    for name, link in (("pitch", links.pitch), ("swing", links.swing)):
        xs = np.linspace(0.0, link.stroke_max, 201)
        theta = np.asarray(link.transmission_angle(xs))
        worst = int(np.argmax(np.maximum(lo_ok - theta, theta - hi_ok)))
        if theta[worst] < lo_ok or theta[worst] > hi_ok:
            field, joint, _ = _NAMES[name]
            angle = float(link.angle(float(xs[worst])))
            raise ParameterError(
                field,
                f"transmission angle {math.degrees(theta[worst]):.4g} deg at {joint} = {math.degrees(angle):.4g} deg",
                f"a {name} linkage whose transmission angle stays within [{math.degrees(lo_ok):.4g}, "
                f"{math.degrees(hi_ok):.4g}] deg over the whole stroke (MIN_TRANSMISSION_ANGLE)",
            )


def _check_strokes(design: WristDesign, links: Linkages) -> None:
    for name, link in (("pitch", links.pitch), ("swing", links.swing)):
        cylinder = design.pitch_cylinder if name == "pitch" else design.swing_cylinder
        longest = max_stroke(cylinder, link.l)
        if link.stroke_max > longest:
            raise ParameterError(
                f"{name}_cylinder",
                f"stroke {link.stroke_max:.6g} m",
                f"a stroke <= l - (cap_length + piston_length + gland_length + rod_eye_length) = "
                f"{link.l:.6g} - {cylinder.dead_length:.6g} = {longest:.6g} m (the barrel and rod eye must fit "
                f"between the pivots at full retraction): shorten the cylinder's parts, narrow the joint range or "
                f"move the pivots apart",
            )


def _part_names(design: WristDesign) -> dict[str, str]:
    """URDF geometry name (``<link>_<i>``) → solid name."""
    return {f"{link}_{i}": s.name for link, solids in design.links() for i, s in enumerate(solids)}


def _configurations(design: WristDesign) -> list[tuple[float, float, float]]:
    """The (α, β, γ) grid of the collision check [rad], in the order it is checked."""
    alphas = np.linspace(design.alpha_min, design.alpha_max, COLLISION_SAMPLES)
    betas = np.linspace(design.beta_min, design.beta_max, COLLISION_SAMPLES)
    return [(float(a), float(b), g) for a, b, g in itertools.product(alphas, betas, _ROLL_SAMPLES)]


def _configuration(angles: tuple[float, float, float]) -> np.ndarray:
    alpha, beta, gamma = angles
    return np.array([alpha, beta, math.cos(gamma), math.sin(gamma)])


_REVOLUTE_AXES = {"RX": 0, "RY": 1, "RZ": 2, "RUBX": 0, "RUBY": 1, "RUBZ": 2}
"""Pinocchio's axis-aligned revolute joints (bounded and unbounded) by short name, and their axis."""


def joint_placements(model: pin.Model, configurations: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The joints' world placements at many configurations at once: rotations (C, njoints, 3, 3), translations [m].

    Pinocchio's forward kinematics vectorised over the configurations for trees of axis-aligned revolute joints
    (the wrist's RX, RY and RUBZ); any other joint falls back to ``pin.forwardKinematics`` per configuration.

    Args:
        model: The model.
        configurations: (C, nq) configurations.
    """
    count = len(configurations)
    rotations = np.empty((count, model.njoints, 3, 3))
    translations = np.empty((count, model.njoints, 3))
    rotations[:, 0], translations[:, 0] = np.eye(3), 0.0
    kinds = [model.joints[j].shortname().removeprefix("JointModel") for j in range(1, model.njoints)]
    if not all(kind in _REVOLUTE_AXES for kind in kinds):
        data = model.createData()
        for c, q in enumerate(configurations):
            pin.forwardKinematics(model, data, q)
            for j in range(model.njoints):
                rotations[c, j], translations[c, j] = data.oMi[j].rotation, data.oMi[j].translation
        return rotations, translations
    for j, kind in enumerate(kinds, start=1):
        iq, axis = model.joints[j].idx_q, _REVOLUTE_AXES[kind]
        if kind.startswith("RUB"):
            cos, sin = configurations[:, iq], configurations[:, iq + 1]
        else:
            cos, sin = np.cos(configurations[:, iq]), np.sin(configurations[:, iq])
        joint = np.zeros((count, 3, 3))
        b, c = (axis + 1) % 3, (axis + 2) % 3
        joint[:, axis, axis] = 1.0
        joint[:, b, b], joint[:, b, c], joint[:, c, b], joint[:, c, c] = cos, -sin, sin, cos
        placement, parent = model.jointPlacements[j], model.parents[j]
        rotations[:, j] = rotations[:, parent] @ placement.rotation @ joint
        translations[:, j] = translations[:, parent] + rotations[:, parent] @ placement.translation
    return rotations, translations


def _sphere_gaps(
    model: pin.Model, geom: pin.GeometryModel, configurations: np.ndarray, pairs: np.ndarray
) -> np.ndarray:
    """Distance between the bounding spheres of each pair of parts [m], per configuration: (C, P).

    A part's sphere is coal's local AABB's centre and radius, which hold the part: two parts whose gap is
    positive cannot touch.

    Args:
        model: The model.
        geom: Its geometry.
        configurations: (C, nq) configurations.
        pairs: (P, 2) geometry indices.
    """
    shapes = [g.geometry for g in geom.geometryObjects]
    for shape in shapes:
        shape.computeLocalAABB()
    radii = np.array([float(s.aabb_radius) for s in shapes])
    parents = np.array([g.parentJoint for g in geom.geometryObjects])
    local = np.array([g.placement.act(np.asarray(shapes[k].aabb_center)) for k, g in enumerate(geom.geometryObjects)])
    rotations, translations = joint_placements(model, configurations)
    centres = np.einsum("cgab,gb->cga", rotations[:, parents], local) + translations[:, parents]
    first, second = pairs[:, 0], pairs[:, 1]
    return np.linalg.norm(centres[:, first] - centres[:, second], axis=2) - (radii[first] + radii[second])


def _check_collisions(design: WristDesign, text: str) -> None:
    """The fifth check: coal's narrow phase where the bounding spheres meet, once per relative pose of each pair.

    The chain is serial (base, pitch, swing, roll), so the pose of a part on joint b relative to one on joint
    a < b depends on the angles of joints a + 1 … b only: a pair is tested once per distinct value of those.
    The grid is walked in order and the first contact raises, so the refusal is the one of a full check.
    """
    model = pin.buildModelFromXML(text)
    geom = pin.buildGeomFromUrdfString(model, text, pin.GeometryType.VISUAL)
    grid = _configurations(design)
    configurations = np.array([pin.neutral(model), *(_configuration(angles) for angles in grid)])
    joints = [g.parentJoint for g in geom.geometryObjects]
    candidates = np.array([(i, j) for i, j in itertools.combinations(range(geom.ngeoms), 2) if joints[i] != joints[j]])
    meet = _sphere_gaps(model, geom, configurations, candidates) <= 1e-9
    pairs: list[tuple[int, int, int, int]] = []  # (i, j, the lower and the higher of their joints)
    columns: list[int] = []  # each pair's column of ``meet``
    for column in np.flatnonzero(np.any(meet, axis=0)):
        i, j = (int(n) for n in candidates[column])
        pairs.append((i, j, min(joints[i], joints[j]), max(joints[i], joints[j])))
        columns.append(int(column))
        geom.addCollisionPair(pin.CollisionPair(i, j))
    data, gdata = model.createData(), pin.GeometryData(geom)
    pin.updateGeometryPlacements(model, data, geom, gdata, configurations[0])
    serial = all(model.parents[joint] == joint - 1 for joint in range(1, model.njoints))
    # Each grid point's angle indices (column m: joint m + 1), so that a relative pose is one integer.
    index = np.column_stack([np.unique(column, return_inverse=True)[1] for column in np.array(grid).T])
    tests: list[tuple[int, int]] = []  # (configuration, pair), the first configuration of each relative pose
    for k, (_, _, a, b) in enumerate(pairs):
        if b - a == 1 and pin.computeCollision(geom, gdata, k):
            continue  # touching at q = 0: mounted together
        rows = np.flatnonzero(meet[1:, columns[k]])
        used = index[rows][:, a:b] if serial else index[rows]
        codes = used @ (len(grid) ** np.arange(used.shape[1]))
        tests += [(int(c), k) for c in rows[np.unique(codes, return_index=True)[1]]]
    names = _part_names(design)
    placed = -1
    for c, k in sorted(tests):
        i, j, _, _ = pairs[k]
        alpha, beta, gamma = grid[c]
        if c != placed:
            pin.updateGeometryPlacements(model, data, geom, gdata, configurations[c + 1])
            placed = c
        if pin.computeCollision(geom, gdata, k):
            first, second = (names.get(geom.geometryObjects[n].name, geom.geometryObjects[n].name) for n in (i, j))
            raise ParameterError(
                f"parts ({first}, {second})",
                f"contact at alpha = {math.degrees(alpha):.4g} deg, beta = {math.degrees(beta):.4g} deg, "
                f"gamma = {math.degrees(gamma):.4g} deg",
                f"part sizes and pivots with which {first} and {second} stay apart over alpha in "
                f"[{math.degrees(design.alpha_min):.4g}, {math.degrees(design.alpha_max):.4g}] deg and beta in "
                f"[{math.degrees(design.beta_min):.4g}, {math.degrees(design.beta_max):.4g}] deg",
            )


def check_design(design: WristDesign, *, collisions: bool = True) -> str:
    """Refuse a design that cannot work (the module docstring's five checks) and return its URDF.

    Args:
        design: The design.
        collisions: Run the collision check (about 10 ms); False skips it.

    Returns:
        The design's URDF text (:meth:`WristDesign.urdf`).

    Raises:
        ParameterError: Naming the parameter, the offending value and the valid range.
    """
    _check_triangles(design)
    links = _linkages(design)
    _check_transmission(design, links)
    _check_strokes(design, links)
    text = design.urdf()
    if collisions:
        _check_collisions(design, text)
    return text


@functools.lru_cache(maxsize=256)
def _checked_urdf(design: WristDesign) -> str:
    """:func:`check_design`, remembered per design (a frozen dataclass) in this process.

    A sweep loads a design at every point that uses it; a refusal is not remembered (it raises again).
    """
    return check_design(design)


def design_urdf_path(design: WristDesign) -> Path:
    """Check a design and write its URDF into the wristdyn cache, keyed by the text's content hash.

    The file is ``<generated>/designs/wrist-<16 hex digits of SHA-256>.urdf``
    (:func:`wristdyn._cache.generated_directory`); a design seen before finds its file
    and it is not rewritten.

    Args:
        design: The design.

    Returns:
        The URDF's path.

    Raises:
        ParameterError: If the design cannot work (:func:`check_design`).
    """
    from .._cache import generated_directory, write_if_changed

    text = _checked_urdf(design)
    folder = generated_directory() / "designs"
    folder.mkdir(parents=True, exist_ok=True)
    key = hashlib.sha256(text.encode()).hexdigest()[:16]
    return write_if_changed(folder / f"wrist-{key}.urdf", text)

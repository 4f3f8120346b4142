"""The hydraulic cylinders' own bodies (barrel and rod), computed from their sizes.

A :class:`CylinderDesign` holds what a designer chooses (bore, rod, wall thickness,
the lengths of the end cap, piston and gland, the steel density); the stroke S and
the retracted pivot-to-pivot length l come from the linkage (the pivots and the
joint limits). :func:`cylinder_bodies` turns them into the masses, centres of mass
and inertias of the barrel and the rod (:class:`CylinderBodies`), by hand formulas:

* barrel, from the base pivot along the axis: a solid end cap (radius R = bore/2 +
  wall, length ``cap_length``), the tube (R, bore/2) over the piston length plus the
  stroke, and the gland (R, rod/2) of length ``gland_length``. Its length is
  L_b = cap + piston + S + gland.
* rod, from the rod-end pivot towards the base pivot: the rod eye (a solid boss of the
  barrel's outer radius R and ``rod_eye_length`` long, centred on the pivot's side of
  the rod), a solid rod (rod/2) of length l − cap − piston (at full retraction the
  piston touches the cap) and the piston (bore/2, ``piston_length``) beyond it.
* each part a homogeneous steel tube: m = ρ·π·(R² − r²)·h, I_axial = m·(R² + r²)/2,
  I_transverse = m·(3·(R² + r²) + h²)/12 about its own centre, moved to the body's
  centre of mass along the axis by the parallel-axis theorem (+ m·d²). The oil is
  not counted (about 0.1 kg for the 40 mm bore).

The pivot-to-pivot length at full retraction must hold the barrel and a rod eye:
l ≥ L_b + ``rod_eye_length``, i.e. S ≤ l − (cap + piston + gland + eye); a longer
stroke is refused (:func:`max_stroke`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import ParameterError
from ..hydraulics._validate import positive
from .solids import STEEL_DENSITY


@dataclass(frozen=True)
class CylinderBodies:
    """The own bodies of one hydraulic cylinder (barrel and rod), for the linkage.

    Attributes:
        barrel_mass: Barrel mass (end cap, tube, gland) [kg].
        barrel_com: Barrel centre of mass from the base pivot along the axis [m].
        barrel_inertia: Barrel moment of inertia about its centre of mass,
            transverse to the axis [kg.m^2].
        barrel_axial_inertia: Barrel moment of inertia about its own axis [kg.m^2].
        rod_mass: Rod and piston mass [kg].
        rod_com: Rod centre of mass from the rod-end pivot along the axis, towards
            the base pivot [m].
        rod_inertia: Rod moment of inertia about its centre of mass, transverse to
            the axis [kg.m^2].
        rod_axial_inertia: Rod moment of inertia about its own axis [kg.m^2].
        barrel_radius: Outer barrel radius, for visuals [m].
        rod_radius: Rod radius, for visuals [m].
    """

    barrel_mass: float
    barrel_com: float
    barrel_inertia: float
    barrel_axial_inertia: float
    rod_mass: float
    rod_com: float
    rod_inertia: float
    rod_axial_inertia: float
    barrel_radius: float
    rod_radius: float


@dataclass(frozen=True)
class CylinderDesign:
    """Sizes of one single-rod hydraulic cylinder (the hydraulics read bore and rod from here).

    Defaults: a 40/22 mm ISO 3320 cylinder of a compact mill-type series, 10 mm
    steel wall (16 MPa class), 20 mm end cap and piston, 25 mm gland.

    Attributes:
        bore: Piston diameter [m].
        rod: Rod diameter [m], < bore.
        wall: Barrel wall thickness [m].
        cap_length: End cap (base side, holding the base pivot) length [m].
        piston_length: Piston length [m].
        gland_length: Gland (rod guide and seals) length [m].
        rod_eye_length: Length of the rod eye, the least rod length between the gland
            and the rod-end pivot at full retraction [m].
        density: Steel density [kg/m^3].
    """

    bore: float = 0.040
    rod: float = 0.022
    wall: float = 0.010
    cap_length: float = 0.020
    piston_length: float = 0.020
    gland_length: float = 0.025
    rod_eye_length: float = 0.010
    density: float = STEEL_DENSITY

    def __post_init__(self) -> None:
        positive(
            self, "bore", "rod", "wall", "cap_length", "piston_length", "gland_length", "rod_eye_length", "density"
        )
        if not self.rod < self.bore:
            raise ParameterError("CylinderDesign.rod", self.rod, f"< bore = {self.bore} m")

    @property
    def outer_radius(self) -> float:
        """Barrel outer radius R = bore/2 + wall [m]."""
        return 0.5 * self.bore + self.wall

    @property
    def dead_length(self) -> float:
        """Pivot-to-pivot length at full retraction that is not stroke: cap + piston + gland + rod eye [m]."""
        return self.cap_length + self.piston_length + self.gland_length + self.rod_eye_length


def max_stroke(cylinder: CylinderDesign, retracted_length: float) -> float:
    """The longest stroke a cylinder of these sizes has between pivots ``retracted_length`` apart [m].

    Args:
        cylinder: The cylinder's sizes.
        retracted_length: Pivot-to-pivot length at full retraction l [m].
    """
    return retracted_length - cylinder.dead_length


def _tube(
    density: float, outer: float, inner: float, length: float, centre: float
) -> tuple[float, float, float, float]:
    """(mass [kg], centre along the axis [m], transverse and axial inertia about its own centre [kg.m^2])."""
    mass = density * math.pi * (outer**2 - inner**2) * length
    radii = outer**2 + inner**2
    return mass, centre, mass * (3.0 * radii + length**2) / 12.0, 0.5 * mass * radii


def _body(parts: list[tuple[float, float, float, float]]) -> tuple[float, float, float, float]:
    """Sum coaxial parts: (mass, centre of mass, transverse inertia about it, axial inertia)."""
    mass = sum(p[0] for p in parts)
    com = sum(p[0] * p[1] for p in parts) / mass
    transverse = sum(p[2] + p[0] * (p[1] - com) ** 2 for p in parts)
    return mass, com, transverse, sum(p[3] for p in parts)


def cylinder_bodies(cylinder: CylinderDesign, retracted_length: float, stroke: float) -> CylinderBodies:
    """Barrel and rod bodies of a cylinder between two pivots (the hand formulas of the module docstring).

    Args:
        cylinder: The cylinder's sizes.
        retracted_length: Pivot-to-pivot length at full retraction l [m].
        stroke: Stroke S, from the linkage [m].

    Returns:
        The bodies, centres of mass measured from each body's own pivot.

    Raises:
        ParameterError: If the stroke is longer than the pivots leave room for.
    """
    longest = max_stroke(cylinder, retracted_length)
    if not 0.0 < stroke <= longest:
        raise ParameterError(
            "stroke",
            stroke,
            f"in (0, {longest:.6g}] m: l − (cap + piston + gland + rod eye) with l = {retracted_length:.6g} m",
        )
    c, rho = cylinder, cylinder.density
    r_bore, r_rod, r_out = 0.5 * c.bore, 0.5 * c.rod, c.outer_radius
    tube_length = c.piston_length + stroke
    barrel = _body(
        [
            _tube(rho, r_out, 0.0, c.cap_length, 0.5 * c.cap_length),
            _tube(rho, r_out, r_bore, tube_length, c.cap_length + 0.5 * tube_length),
            _tube(rho, r_out, r_rod, c.gland_length, c.cap_length + tube_length + 0.5 * c.gland_length),
        ]
    )
    rod_length = retracted_length - c.cap_length - c.piston_length
    rod = _body(
        [
            _tube(rho, r_out, 0.0, c.rod_eye_length, 0.5 * c.rod_eye_length),
            _tube(rho, r_rod, 0.0, rod_length, 0.5 * rod_length),
            _tube(rho, r_bore, 0.0, c.piston_length, rod_length + 0.5 * c.piston_length),
        ]
    )
    return CylinderBodies(
        barrel_mass=barrel[0],
        barrel_com=barrel[1],
        barrel_inertia=barrel[2],
        barrel_axial_inertia=barrel[3],
        rod_mass=rod[0],
        rod_com=rod[1],
        rod_inertia=rod[2],
        rod_axial_inertia=rod[3],
        barrel_radius=r_out,
        rod_radius=r_rod,
    )

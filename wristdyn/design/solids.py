"""Homogeneous primitive solids and rigid-body sums: the bricks every link's inertia and visual are made of.

A :class:`Solid` is a steel box or cylinder with a fill fraction (pockets, bores);
:func:`composite_inertial` sums solids into one rigid body with the parallel-axis
theorem; :func:`bar` places a box between two points (cranks, brackets, lugs).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

STEEL_DENSITY = 7850.0
"""Density of structural steel [kg/m^3] (EN 10025 S355: 7850 kg/m^3)."""


Vector3 = tuple[float, float, float]


@dataclass(frozen=True)
class Solid:
    """A homogeneous primitive solid, used both as inertia and as visual.

    Attributes:
        name: Name of the part (becomes the visual's name).
        shape: ``"box"`` or ``"cylinder"``.
        size: Box edge lengths (lx, ly, lz) [m], or cylinder (radius, length) [m].
        xyz: Centre of the solid in the link frame [m].
        rpy: Orientation of the solid in the link frame (roll, pitch, yaw) [rad];
            a cylinder's axis is the solid's own z axis.
        fill: Fraction of the envelope filled with steel (pockets, bores) [-].
        material: Visual material name.
    """

    name: str
    shape: Literal["box", "cylinder"]
    size: tuple[float, ...]
    xyz: Vector3
    rpy: Vector3 = (0.0, 0.0, 0.0)
    fill: float = 1.0
    material: str = "steel"

    @property
    def volume(self) -> float:
        """Envelope volume [m^3]."""
        if self.shape == "box":
            lx, ly, lz = self.size
            return lx * ly * lz
        radius, length = self.size
        return math.pi * radius**2 * length

    @property
    def mass(self) -> float:
        """Mass = steel density × envelope volume × fill [kg]."""
        return STEEL_DENSITY * self.volume * self.fill

    def inertia_about_centre(self) -> np.ndarray:
        """Inertia tensor about the solid's centre, in link axes [kg.m^2]."""
        m = self.mass
        if self.shape == "box":
            lx, ly, lz = self.size
            local = np.diag([ly**2 + lz**2, lx**2 + lz**2, lx**2 + ly**2]) * m / 12.0
        else:
            r, h = self.size
            side = m * (3.0 * r**2 + h**2) / 12.0
            local = np.diag([side, side, 0.5 * m * r**2])
        rot = rpy_to_matrix(self.rpy)
        return rot @ local @ rot.T


@dataclass(frozen=True)
class Inertial:
    """Rigid-body inertial parameters of one link.

    Attributes:
        mass: Mass [kg].
        com: Centre of mass in the link frame [m].
        inertia: Inertia tensor about the centre of mass, link axes [kg.m^2].
    """

    mass: float
    com: np.ndarray
    inertia: np.ndarray


def composite_inertial(solids: tuple[Solid, ...]) -> Inertial:
    """Combine solids into one rigid body (parallel-axis theorem).

    Args:
        solids: The link's solids.

    Returns:
        The link's mass [kg], centre of mass [m] and inertia about it [kg.m^2].
    """
    masses = np.array([s.mass for s in solids])
    centres = np.array([s.xyz for s in solids], dtype=float)
    mass = float(masses.sum())
    com = (masses[:, None] * centres).sum(axis=0) / mass
    inertia = np.zeros((3, 3))
    for s, m_i, c_i in zip(solids, masses, centres, strict=True):
        d = c_i - com
        inertia += s.inertia_about_centre() + m_i * (d @ d * np.eye(3) - np.outer(d, d))
    return Inertial(mass, com, 0.5 * (inertia + inertia.T))


def rpy_to_matrix(rpy: Vector3) -> np.ndarray:
    """Rotation matrix of URDF roll-pitch-yaw angles, R = Rz(y)·Ry(p)·Rx(r).

    Args:
        rpy: (roll, pitch, yaw) [rad].

    Returns:
        The (3, 3) rotation matrix.
    """
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def bar(name: str, start: Vector3, end: Vector3, width: float, height: float, fill: float = 1.0) -> Solid:
    """A box-shaped bar from ``start`` to ``end`` (its long edge is its own x axis).

    Args:
        name: Part name.
        start: One end of the bar's centre line [m].
        end: Other end [m].
        width: Edge along the solid's y axis [m].
        height: Edge along the solid's z axis [m].
        fill: Steel fraction [-].

    Returns:
        The solid.
    """
    a, b = np.asarray(start, float), np.asarray(end, float)
    d = b - a
    length = float(np.linalg.norm(d))
    u = d / length
    yaw = math.atan2(u[1], u[0])
    pitch = -math.asin(max(-1.0, min(1.0, u[2])))
    mid = 0.5 * (a + b)
    return Solid(
        name, "box", (length, width, height), (float(mid[0]), float(mid[1]), float(mid[2])), (0.0, pitch, yaw), fill
    )

"""How the wrist is drawn, independent of meshcat: the colours, and the cylinders' parts and placements.

Cylinder drawing (:class:`CylinderDrawing`): the barrel is a fixed-length tube from
the base pivot along the cylinder axis: a steel cap, chamber A (cap side, full bore),
a steel piston, chamber B (rod side, annulus) and a steel head; the chambers' lengths
follow the stroke x = |pivot-to-pivot| − l. The chrome rod runs from the rod pivot
back into the barrel, to the piston. Chambers are coloured by :func:`pressure_color`,
cyan-blue (tank pressure) → violet → red (supply pressure).

:func:`cylinder_placements` (and the scenes, through :class:`_Kinematics`) place the
drawn parts in Σ0 at a pose from the wrist's pivot frames and joint axes.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from ..design.geometry import CYLINDER_PIVOTS
from ..errors import GeometryError, ParameterError, UsageError
from ..model.wrist import Wrist

__all__ = [
    "CHAMBER_KEYS",
    "CYLINDER_PARTS",
    "PRESSURE_COLOR_STOPS",
    "CylinderDrawing",
    "CylinderPlacement",
    "cylinder_drawings",
    "cylinder_placements",
    "default_pressure_range",
    "pressure_color",
]

ArrayLike = Sequence[float] | np.ndarray

CHAMBER_KEYS: dict[str, tuple[str, str]] = {"pitch": ("pitch_a", "pitch_b"), "swing": ("swing_a", "swing_b")}
"""Pressure keys (``SimResult.pressures``) of chamber A (cap side) and B (rod side) per cylinder."""

PRESSURE_COLOR_STOPS: tuple[tuple[float, tuple[float, float, float]], ...] = (
    (0.0, (0.05, 0.62, 0.95)),
    (0.5, (0.55, 0.25, 0.85)),
    (1.0, (0.92, 0.06, 0.06)),
)
"""Colour map of chamber pressure: (fraction of [low, high], RGB), cyan-blue → violet → red.

It avoids the wrist's own colours: steel grey, the motor's orange and the sensors' blue."""

STEEL = (0.62, 0.64, 0.68)
"""The URDF's ``steel`` material (RGB)."""
CHROME = (0.86, 0.87, 0.90)
"""Cylinder rods (RGB)."""
NEUTRAL_CHAMBER = (0.42, 0.44, 0.48)
"""Chamber colour when no pressure is given (RGB)."""
TOOL_PATH_COLOR = (0.05, 0.55, 0.20)
"""Tool-point path line (RGB)."""
BACKGROUND = ((1.0, 1.0, 1.0), (0.93, 0.94, 0.96))
"""Scene background gradient (top, bottom) (RGB)."""

_ROD_ALONG_Y = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # three.js cylinder y → barrel x
_MIN_LENGTH = 1e-4  # [m]: shortest drawn chamber (a zero scale cannot be decomposed)


# --- colours --------------------------------------------------------------------------
def default_pressure_range() -> tuple[float, float]:
    """Colour-map range [Pa]: the default circuit's tank and pump-compensator pressures (absolute)."""
    from ..hydraulics import default_hydraulics

    supply = default_hydraulics().supply
    return float(supply.tank_pressure), float(supply.compensator_pressure)


def _check_range(pressure_range: tuple[float, float] | None) -> tuple[float, float]:
    if pressure_range is None:
        return default_pressure_range()
    try:
        low, high = (float(v) for v in pressure_range)
    except (TypeError, ValueError):
        raise UsageError("pressure_range", pressure_range, "a pair (low, high) [Pa]") from None
    if not (math.isfinite(low) and math.isfinite(high) and high > low):
        raise ParameterError("pressure_range", pressure_range, "finite (low, high) with high > low [Pa]")
    return low, high


def pressure_color(pressure: float, low: float, high: float) -> tuple[float, float, float]:
    """Colour of a chamber pressure on :data:`PRESSURE_COLOR_STOPS`.

    Args:
        pressure: Absolute pressure [Pa]; values outside [low, high] get the end colours.
        low: Pressure of the first colour (blue) [Pa], e.g. the tank pressure.
        high: Pressure of the last colour (red) [Pa], e.g. the supply pressure; > low.

    Returns:
        (r, g, b), each in [0, 1].

    Raises:
        ParameterError: If the range is empty or a value is not finite.
    """
    if not (math.isfinite(pressure) and math.isfinite(low) and math.isfinite(high) and high > low):
        raise ParameterError("pressure_color", (pressure, low, high), "finite values with high > low [Pa]")
    f = min(1.0, max(0.0, (pressure - low) / (high - low)))
    for (f0, c0), (f1, c1) in itertools.pairwise(PRESSURE_COLOR_STOPS):
        if f <= f1:
            w = (f - f0) / (f1 - f0)
            return (c0[0] + w * (c1[0] - c0[0]), c0[1] + w * (c1[1] - c0[1]), c0[2] + w * (c1[2] - c0[2]))
    return PRESSURE_COLOR_STOPS[-1][1]


# --- cylinder geometry -------------------------------------------------------------
@dataclass(frozen=True)
class CylinderDrawing:
    """Dimensions of one drawn cylinder, along its axis from the base pivot [m].

    The barrel is ``cap + dead + S + piston + dead + head`` long; at stroke x the
    piston spans [cap + dead + x, cap + dead + x + piston], chamber A
    [cap, cap + dead + x] and chamber B [piston end, barrel_length − head]. The rod
    runs from the piston's middle to the rod pivot at l + x.

    Attributes:
        name: ``"pitch"`` or ``"swing"``.
        base_pivot: Frame of the barrel's pivot (``O1``, ``O5``).
        rod_pivot: Frame of the rod-end pivot (``O3``, ``O6``).
        joint: Joint driven by the cylinder; its axis is the linkage plane's normal.
        closed_length: l, pivot-to-pivot length at x = 0 [m].
        stroke_max: S [m].
        barrel_radius: [m].
        rod_radius: [m].
        cap: Barrel bottom (base-pivot end) [m].
        dead: Dead length of each chamber at its end of stroke [m].
        piston: Piston thickness [m].
        head: Barrel head (rod gland) [m].
    """

    name: str
    base_pivot: str
    rod_pivot: str
    joint: str
    closed_length: float
    stroke_max: float
    barrel_radius: float
    rod_radius: float
    cap: float
    dead: float
    piston: float
    head: float

    @property
    def barrel_length(self) -> float:
        """Length of the barrel [m]."""
        return self.cap + 2.0 * self.dead + self.stroke_max + self.piston + self.head

    @property
    def rod_length(self) -> float:
        """Length of the rod, piston middle to rod pivot [m]."""
        return self.closed_length - self.cap - self.dead - 0.5 * self.piston

    def parts(self, stroke: float, length: float) -> dict[str, tuple[float, float, float]]:
        """Drawn parts at a stroke: name → (start [m], end [m], radius [m]) along the axis.

        Args:
            stroke: Stroke x [m] (clipped into [0, S] for the chambers and piston).
            length: Actual pivot-to-pivot length [m] (where the rod ends).
        """
        x = min(self.stroke_max, max(0.0, stroke))
        p0 = self.cap + self.dead + x
        p1 = p0 + self.piston
        r, rr = self.barrel_radius, self.rod_radius
        b_end = self.barrel_length - self.head
        return {
            "cap": (0.0, self.cap, r),
            "chamber_a": (self.cap, max(p0, self.cap + _MIN_LENGTH), r),
            "piston": (p0, p1, 1.04 * r),
            "chamber_b": (min(p1, b_end - _MIN_LENGTH), b_end, r),
            "head": (b_end, self.barrel_length, r),
            "rod": (length - self.rod_length, length, rr),
        }


CYLINDER_PARTS: dict[str, tuple[tuple[float, float, float], bool]] = {
    "cap": (STEEL, False),
    "chamber_a": (NEUTRAL_CHAMBER, True),
    "piston": (STEEL, False),
    "chamber_b": (NEUTRAL_CHAMBER, True),
    "head": (STEEL, False),
    "rod": (CHROME, False),
}
"""Part → (default colour, variable length) of each drawn cylinder."""


def cylinder_drawings(wrist: Wrist) -> dict[str, CylinderDrawing]:
    """How the wrist's pitch and swing cylinders are drawn.

    Radii come from the URDF's ``<wristdyn><cylinder barrel_radius rod_radius>``
    (0.03 m and 0.011 m if the URDF has none); the barrel's end parts take fixed
    fractions of the free length l − S so that the rod always leaves the barrel.

    Args:
        wrist: The wrist.

    Returns:
        ``{"pitch": ..., "swing": ...}``.

    Raises:
        GeometryError: If a linkage has l <= S (the barrel cannot hold the stroke).
    """
    out: dict[str, CylinderDrawing] = {}
    for name in ("pitch", "swing"):
        linkage = getattr(wrist.linkage, name)
        cyl = wrist.cylinders.get(name)
        base, rod = (cyl.base_pivot, cyl.rod_pivot) if cyl is not None else CYLINDER_PIVOTS[name]
        barrel_r = cyl.barrel_radius if cyl is not None and math.isfinite(cyl.barrel_radius) else 0.03
        rod_r = cyl.rod_radius if cyl is not None and math.isfinite(cyl.rod_radius) else 0.011
        l, s_max = float(linkage.l), float(linkage.stroke_max)
        free = l - s_max
        if free <= 0.0:
            raise GeometryError(f"{name} cylinder: closed length l = {l} m <= stroke {s_max} m, cannot be drawn")
        out[name] = CylinderDrawing(
            name=name,
            base_pivot=base,
            rod_pivot=rod,
            joint=name,
            closed_length=l,
            stroke_max=s_max,
            barrel_radius=barrel_r,
            rod_radius=min(rod_r, 0.9 * barrel_r),
            cap=0.2 * free,
            dead=0.04 * free,
            piston=0.1 * free,
            head=0.2 * free,
        )
    return out


@dataclass(frozen=True)
class CylinderPlacement:
    """Where one cylinder is drawn at a pose.

    Attributes:
        name: ``"pitch"`` or ``"swing"``.
        stroke: x = |rod pivot − base pivot| − l [m] (not clipped).
        barrel: Barrel frame in Σ0 (4, 4): origin at the base pivot, x along the
            cylinder towards the rod pivot, z the linkage plane's normal (the driven
            joint's axis).
        parts: Part name → its pose in the barrel frame (4, 4) as drawn: a three.js
            cylinder (axis y, centred) of unit height for the chambers, true height
            for the others; ``lengths[name]`` scales y.
        lengths: Part name → length along the axis [m].
        rod_end: Far end of the drawn rod in Σ0 (3,) [m]: the rod pivot.
    """

    name: str
    stroke: float
    barrel: np.ndarray
    parts: dict[str, np.ndarray]
    lengths: dict[str, float]
    rod_end: np.ndarray

    def part_in_base(self, part: str) -> np.ndarray:
        """A part's pose in Σ0 (4, 4), y scaled to its drawn length if the geometry has unit height."""
        t = self.barrel @ self.parts[part]
        if CYLINDER_PARTS[part][1]:
            t = t @ np.diag([1.0, self.lengths[part], 1.0, 1.0])
        return t


def _part_pose(start: float, end: float) -> np.ndarray:
    """Rigid pose (4, 4) in the barrel frame of a y-axis cylinder centred between start and end on x."""
    t = np.eye(4)
    t[:3, :3] = _ROD_ALONG_Y
    t[0, 3] = 0.5 * (start + end)
    return t


class _Kinematics:
    """Frame, joint-axis and geometry placements of the wrist on private Pinocchio data."""

    def __init__(self, wrist: Wrist, visual_model: Any = None) -> None:
        self.wrist = wrist
        self.model = wrist.model
        self.data = wrist.model.createData()
        self.visual_model = visual_model
        self.visual_data: Any = visual_model.createData() if visual_model is not None else None
        self.drawings = cylinder_drawings(wrist)
        self._frame_ids = {n: self.model.getFrameId(n) for n in ("tool",)}
        for d in self.drawings.values():
            for n in (d.base_pivot, d.rod_pivot):
                if not self.model.existFrame(n):
                    raise GeometryError(f"{d.name} cylinder: the model has no pivot frame {n!r}")
                self._frame_ids[n] = self.model.getFrameId(n)
        self._axis_columns = {
            d.name: self.model.joints[self.model.getJointId(d.joint)].idx_v for d in self.drawings.values()
        }

    def update(self, q: ArrayLike) -> None:
        """Kinematics at joint angles q (α, β, γ) [rad]."""
        qp = self.wrist.pinocchio_configuration(q)
        self._jac = pin.computeJointJacobians(self.model, self.data, qp)
        pin.updateFramePlacements(self.model, self.data)
        if self.visual_model is not None:
            pin.updateGeometryPlacements(self.model, self.data, self.visual_model, self.visual_data)

    def frame(self, name: str) -> np.ndarray:
        """Homogeneous transform of a frame in Σ0 (4, 4) at the last update."""
        return np.asarray(self.data.oMf[self._frame_ids[name]].homogeneous).copy()

    def cylinders(self) -> dict[str, CylinderPlacement]:
        """Cylinder placements at the last update."""
        out: dict[str, CylinderPlacement] = {}
        for name, d in self.drawings.items():
            a = np.asarray(self.data.oMf[self._frame_ids[d.base_pivot]].translation)
            b = np.asarray(self.data.oMf[self._frame_ids[d.rod_pivot]].translation)
            axis = b - a
            length = float(np.linalg.norm(axis))
            if length <= 0.0:
                raise GeometryError(f"{name} cylinder: its pivots coincide")
            u = axis / length
            n = np.asarray(self._jac[3:, self._axis_columns[name]], dtype=float)
            n = n - float(n @ u) * u
            n_norm = float(np.linalg.norm(n))
            if n_norm < 1e-9:
                raise GeometryError(f"{name} cylinder: its axis is parallel to the {d.joint} joint's axis")
            z = n / n_norm
            barrel = np.eye(4)
            barrel[:3, 0] = u
            barrel[:3, 1] = np.cross(z, u)
            barrel[:3, 2] = z
            barrel[:3, 3] = a
            stroke = length - d.closed_length
            parts, lengths = {}, {}
            for part, (start, end, _) in d.parts(stroke, length).items():
                parts[part] = _part_pose(start, end)
                lengths[part] = end - start
            rod_end = barrel @ parts["rod"] @ np.array([0.0, 0.5 * lengths["rod"], 0.0, 1.0])
            out[name] = CylinderPlacement(name, stroke, barrel, parts, lengths, rod_end[:3])
        return out


def cylinder_placements(wrist: Wrist, q: ArrayLike) -> dict[str, CylinderPlacement]:
    """Where the pitch and swing cylinders are drawn at joint angles q.

    Each barrel is placed from the wrist's pivot frames: origin at the base pivot
    (O1, O5), x towards the rod pivot (O3, O6); the rod ends at the rod pivot.

    Args:
        wrist: The wrist.
        q: Joint angles (α, β, γ) [rad].

    Returns:
        ``{"pitch": CylinderPlacement, "swing": CylinderPlacement}``.
    """
    kin = _Kinematics(wrist)
    kin.update(q)
    return kin.cylinders()

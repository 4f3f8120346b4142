"""The part sizes of a wrist and the solids computed from them and the paper's symbols.

Every solid of every link follows from :class:`PartSizes` and the design's linkage
symbols: the supports are b1 tall, the pitch-cylinder bracket e1, the crank runs
from O2 to O3, the swing-cylinder bracket from the yoke to O5, the rod lug to O6,
and the output shaft runs from ``shaft_start`` to the end flange, whose face is the
tool point P at l0. The default sizes are those of ``urdf/README.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import TYPE_CHECKING

from ..errors import ParameterError
from .solids import Solid, bar

if TYPE_CHECKING:
    from .description import WristDesign

_HALF_TURN = math.pi / 2


@dataclass(frozen=True)
class PartSizes:
    """Sizes of the wrist's parts [m] and their steel fill fractions [-] (all lengths in metres).

    Attributes:
        plate_length: Floor plate edge along x0. plate_width: along y0.
        plate_thickness: Floor plate thickness. plate_offset_y: plate centre's y0.
        plate_fill: Floor plate fill [-].
        support_thickness: Pitch support plate thickness (x0). support_width: along y0
            (their height is b1).
        bracket_length: Pitch-cylinder bracket along x0. bracket_width: along y0
            (its height is e1).
        motor_radius: Roll motor housing radius. motor_length: its length.
        motor_fill: Motor housing fill [-].
        rib_thickness: Auxiliary rib (x0). rib_length: (y0). rib_height: (z0). rib_y: its centre's y0.
        yoke_length: Pitch yoke side plates along x0. yoke_plate: Yoke plate thickness.
        yoke_height: Side plate height. yoke_half_width: Side plates' y0 offset.
        yoke_side_z: Side plates' centre z0. yoke_end_height: End plate height.
        yoke_end_z: End plates' centre z0.
        pitch_hub_radius: Pitch bearing hub radius. pitch_hub_length: its length.
        arm_width: Width of the crank and the swing-cylinder bracket.
        arm_height: Their height.
        bracket_root_z: z0 where the swing-cylinder bracket leaves the yoke.
        pitch_sensor_x: |x0| of the pitch angle sensor.
        cover_radius: End cover housing radius. cover_length: its length.
        cover_z: its centre on the tool axis. cover_fill: its fill [-].
        lug_length: Swing lugs along x0. lug_thickness: along y. lug_height: along z.
        lug_y: Swing lugs' (and hubs') y offset. lug_z: Lugs' centre z.
        swing_hub_radius: Swing bearing hub radius. swing_hub_length: its length.
        rod_lug_x: Rod lug root x. rod_lug_y: root y. rod_lug_z: root z.
        rod_lug_size: Rod lug cross-section edge.
        limit_block_x: Limit block centre x. limit_block_y: y. limit_block_z: z.
        swing_sensor_y: y of the swing angle sensor.
        shaft_radius: Output shaft radius. shaft_start: Where the shaft starts on the
            tool axis (it ends at the flange). shaft_fill: its fill [-].
        encoder_z: Encoder ring centre on the tool axis.
        flange_radius: End flange radius. flange_thickness: its thickness (its face is P).
    """

    plate_length: float = 0.26
    plate_width: float = 0.34
    plate_thickness: float = 0.016
    plate_offset_y: float = 0.02
    plate_fill: float = 0.75
    support_thickness: float = 0.016
    support_width: float = 0.07
    bracket_length: float = 0.03
    bracket_width: float = 0.04
    motor_radius: float = 0.045
    motor_length: float = 0.11
    motor_fill: float = 0.55
    rib_thickness: float = 0.012
    rib_length: float = 0.10
    rib_height: float = 0.06
    rib_y: float = 0.14
    yoke_length: float = 0.13
    yoke_plate: float = 0.014
    yoke_height: float = 0.10
    yoke_half_width: float = 0.085
    yoke_side_z: float = 0.02
    yoke_end_height: float = 0.05
    yoke_end_z: float = -0.01
    pitch_hub_radius: float = 0.025
    pitch_hub_length: float = 0.02
    arm_width: float = 0.014
    arm_height: float = 0.03
    bracket_root_z: float = 0.03
    pitch_sensor_x: float = 0.105
    cover_radius: float = 0.055
    cover_length: float = 0.12
    cover_z: float = 0.11
    cover_fill: float = 0.35
    lug_length: float = 0.03
    lug_thickness: float = 0.014
    lug_height: float = 0.08
    lug_y: float = 0.07
    lug_z: float = 0.03
    swing_hub_radius: float = 0.02
    swing_hub_length: float = 0.02
    rod_lug_x: float = 0.04
    rod_lug_y: float = -0.06
    rod_lug_z: float = 0.09
    rod_lug_size: float = 0.03
    limit_block_x: float = -0.055
    limit_block_y: float = 0.03
    limit_block_z: float = 0.08
    swing_sensor_y: float = 0.092
    shaft_radius: float = 0.022
    shaft_start: float = 0.12
    shaft_fill: float = 0.9
    encoder_z: float = 0.18
    flange_radius: float = 0.065
    flange_thickness: float = 0.015

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
                raise ParameterError(f"parts.{f.name}", value, "a finite number [m]")
            if f.name.endswith("_fill") and not 0.0 < value <= 1.0:
                raise ParameterError(f"parts.{f.name}", value, "in (0, 1] [-]")
            positional = f.name.endswith(("_x", "_y", "_z", "_start"))
            if not positional and value <= 0.0:
                raise ParameterError(f"parts.{f.name}", value, "> 0 [m]")
        if not 2.0 * self.yoke_half_width > self.yoke_plate:
            raise ParameterError(
                "parts.yoke_plate", self.yoke_plate, f"< 2·yoke_half_width = {2 * self.yoke_half_width}"
            )


def base_solids(d: WristDesign) -> tuple[Solid, ...]:
    """Floor plate, pitch supports, pitch-cylinder bracket, roll motor housing and rib (frame Σ0)."""
    p, b1, xp = d.parts, d.b1, d.pitch_plane_x
    support_x = pitch_hub_x(p) + 0.5 * p.pitch_hub_length
    return (
        Solid(
            "floor_plate",
            "box",
            (p.plate_length, p.plate_width, p.plate_thickness),
            (0.0, p.plate_offset_y, -b1 - 0.5 * p.plate_thickness),
            fill=p.plate_fill,
        ),
        Solid("pitch_support_left", "box", (p.support_thickness, p.support_width, b1), (support_x, 0.0, -b1 / 2)),
        Solid("pitch_support_right", "box", (p.support_thickness, p.support_width, b1), (-support_x, 0.0, -b1 / 2)),
        Solid(
            "pitch_cylinder_bracket",
            "box",
            (p.bracket_length, p.bracket_width, d.e1),
            (xp, d.a1, -b1 + d.e1 / 2),
            fill=0.8,
        ),
        Solid(
            "roll_motor_housing",
            "cylinder",
            (p.motor_radius, p.motor_length),
            (0.0, 0.0, -b1 - p.plate_thickness - 0.5 * p.motor_length),
            fill=p.motor_fill,
            material="motor",
        ),
        Solid(
            "auxiliary_rib",
            "box",
            (p.rib_thickness, p.rib_length, p.rib_height),
            (0.0, p.rib_y, -b1 + 0.5 * p.rib_height),
        ),
    )


def pitch_hub_x(p: PartSizes) -> float:
    """|x0| of the pitch hubs' centres: each hub stands on the outer face of a yoke end plate [m]."""
    return 0.5 * p.yoke_length + p.yoke_plate + 0.5 * p.pitch_hub_length


def pitch_solids(d: WristDesign) -> tuple[Solid, ...]:
    """Yoke, hubs, crank O2→O3, swing-cylinder bracket to O5 and the pitch sensor (pitch link frame)."""
    p, piv = d.parts, d.pivots()
    end_x = 0.5 * (p.yoke_length + p.yoke_plate)
    end = (p.yoke_plate, 2.0 * p.yoke_half_width - p.yoke_plate, p.yoke_end_height)
    side = (p.yoke_length, p.yoke_plate, p.yoke_height)
    hub, hub_x = (p.pitch_hub_radius, p.pitch_hub_length), pitch_hub_x(p)
    return (
        Solid("yoke_side_left", "box", side, (0.0, p.yoke_half_width, p.yoke_side_z)),
        Solid("yoke_side_right", "box", side, (0.0, -p.yoke_half_width, p.yoke_side_z)),
        Solid("yoke_end_left", "box", end, (end_x, 0.0, p.yoke_end_z)),
        Solid("yoke_end_right", "box", end, (-end_x, 0.0, p.yoke_end_z)),
        Solid("pitch_hub_left", "cylinder", hub, (hub_x, 0.0, 0.0), (0.0, _HALF_TURN, 0.0)),
        Solid("pitch_hub_right", "cylinder", hub, (-hub_x, 0.0, 0.0), (0.0, _HALF_TURN, 0.0)),
        bar("pitch_crank", piv["O2"][1], piv["O3"][1], p.arm_width, p.arm_height),
        bar(
            "swing_cylinder_bracket",
            (-0.5 * p.yoke_length, d.swing_plane_y, p.bracket_root_z),
            piv["O5"][1],
            p.arm_width,
            p.arm_height,
        ),
        Solid(
            "pitch_angle_sensor",
            "cylinder",
            (0.02, 0.03),
            (-p.pitch_sensor_x, 0.0, 0.0),
            (0.0, _HALF_TURN, 0.0),
            fill=0.4,
            material="sensor",
        ),
    )


def swing_solids(d: WristDesign) -> tuple[Solid, ...]:
    """End cover, lugs, hubs, rod lug to O6, limit block and swing sensor (swing link frame)."""
    p, piv = d.parts, d.pivots()
    lug = (p.lug_length, p.lug_thickness, p.lug_height)
    hub = (p.swing_hub_radius, p.swing_hub_length)
    return (
        Solid(
            "end_cover_housing", "cylinder", (p.cover_radius, p.cover_length), (0.0, 0.0, p.cover_z), fill=p.cover_fill
        ),
        Solid("swing_lug_left", "box", lug, (0.0, p.lug_y, p.lug_z)),
        Solid("swing_lug_right", "box", lug, (0.0, -p.lug_y, p.lug_z)),
        Solid("swing_hub_left", "cylinder", hub, (0.0, p.lug_y, 0.0), (_HALF_TURN, 0.0, 0.0)),
        Solid("swing_hub_right", "cylinder", hub, (0.0, -p.lug_y, 0.0), (_HALF_TURN, 0.0, 0.0)),
        bar("swing_rod_lug", (p.rod_lug_x, p.rod_lug_y, p.rod_lug_z), piv["O6"][1], p.rod_lug_size, p.rod_lug_size),
        Solid("limit_block", "box", (0.02, 0.03, 0.02), (p.limit_block_x, p.limit_block_y, p.limit_block_z)),
        Solid(
            "swing_angle_sensor",
            "cylinder",
            (0.018, 0.025),
            (0.0, p.swing_sensor_y, 0.0),
            (_HALF_TURN, 0.0, 0.0),
            fill=0.4,
            material="sensor",
        ),
    )


def roll_solids(d: WristDesign) -> tuple[Solid, ...]:
    """Output shaft from ``shaft_start`` to the flange, encoder ring, end flange (face at P) and key (roll link).

    Raises:
        ParameterError: If l0 leaves no shaft between ``shaft_start`` and the flange.
    """
    p, l0 = d.parts, d.l0
    shaft_end = l0 - p.flange_thickness
    if not shaft_end > p.shaft_start:
        raise ParameterError(
            "l0",
            l0,
            f"> shaft_start + flange_thickness = {p.shaft_start + p.flange_thickness:.6g} m (room for the shaft)",
        )
    key_h = 0.012
    return (
        Solid(
            "output_shaft",
            "cylinder",
            (p.shaft_radius, shaft_end - p.shaft_start),
            (0.0, 0.0, 0.5 * (p.shaft_start + shaft_end)),
            fill=p.shaft_fill,
        ),
        Solid("encoder_ring", "cylinder", (0.04, 0.01), (0.0, 0.0, p.encoder_z), fill=0.5, material="sensor"),
        Solid(
            "end_flange", "cylinder", (p.flange_radius, p.flange_thickness), (0.0, 0.0, l0 - 0.5 * p.flange_thickness)
        ),
        Solid("locating_key", "box", (0.025, 0.015, key_h), (0.045, 0.01, shaft_end - 0.5 * key_h)),
    )

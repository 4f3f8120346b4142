"""Sizing of the cylinders and valves for a set of requirements: ``wristdyn.size``.

Given :class:`Requirements` (a payload at P, joint speeds, a closed-loop bandwidth, a supply
pressure and the margins on each), :func:`size` proposes

* one cylinder for both the pitch and the swing axis (the wrist's two cylinders are the same
  part): the smallest bore of the ISO 3320 series (:data:`ISO_3320_BORES`) whose worst-case
  ``max_payload`` over the workspace holds the payload × its margin, with the rod of the ISO
  3320 rod series (:data:`ISO_3320_RODS`) whose area ratio φ = A_A/A_B is nearest the original
  cylinder's (40/22 mm: φ = 1.43, ISO 3320's 1.4 family);
* each axis's valve: the smallest rated flow of :data:`VALVE_RATED_FLOWS` (at
  :data:`VALVE_RATED_PRESSURE_DROP` per land) whose worst-case ``max_joint_speed`` (both
  directions) reaches the speed × its margin;
* if a bandwidth is asked for, the next larger bore (valves re-sized) until the worst
  ``closed_loop_bandwidth`` of pitch and swing under the default PID reaches it.

Every requirement is checked over a grid of the workspace with
:func:`~wristdyn.analysis.capability.capability`; :meth:`Sizing.report` lists each margin.
The pump and the roll motor are not sized: a speed only a larger pump could give, and a
payload or bandwidth the largest candidates cannot reach, are refused with a
:class:`~wristdyn.errors.ParameterError` naming the requirement.

The cylinder bodies (barrel and rod masses, centres of mass, inertias) follow each candidate
bore: a wrist built from a design (``wristdyn.load()``, ``load(design=...)``) is rebuilt with the
candidate's bore and rod (:func:`design_hook`); a wrist loaded from a user URDF keeps its bodies
unless ``design_for(bore, rod) -> Wrist`` rebuilds it.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import ArgumentTypeError, InputShapeError, ParameterError, function, real_array, real_number
from ..hydraulics.system import AXES, HydraulicParameters, default_hydraulics
from ..hydraulics.valve import LITRE_PER_MINUTE
from ..model.wrist import Wrist
from .capability import capability
from .maps import OK

if TYPE_CHECKING:
    import xarray as xr

MILLIMETRE = 1e-3
"""1 mm in [m]."""

ISO_3320_BORES = tuple(d * MILLIMETRE for d in (8, 10, 12, 16, 20, 25, 32, 40, 50, 63, 80, 100, 125, 160, 200, 250))
"""Cylinder bores [m]: ISO 3320:2013 (Fluid power — cylinder bore and piston rod diameters, metric series),
bore series 8 … 250 mm (the standard continues to 400 mm, beyond a wrist's size)."""

ISO_3320_RODS = tuple(
    d * MILLIMETRE
    for d in (
        4,
        5,
        6,
        8,
        10,
        12,
        14,
        16,
        18,
        20,
        22,
        25,
        28,
        32,
        36,
        40,
        45,
        50,
        56,
        63,
        70,
        80,
        90,
        100,
        110,
        125,
        140,
    )
)
"""Piston rod diameters [m]: ISO 3320:2013 rod series 4 … 125 mm (continued to 360 mm in the standard)."""

VALVE_RATED_FLOWS = tuple(q * LITRE_PER_MINUTE for q in (4, 8, 12, 16, 24, 40, 63))
"""Valve rated flows [m^3/s]: 4/8/12/16/24/40/63 L/min, a catalogue series of direct-drive servo-proportional
valves (ISO 4401 size 03/05 class). Not an ISO series: manufacturers' nominal flows, rated per land."""

VALVE_RATED_PRESSURE_DROP = 35e5
"""[Pa]: the pressure drop per land at which :data:`VALVE_RATED_FLOWS` are rated (ISO 10770-1: 35 bar per land,
70 bar across the valve)."""

DEFAULT_GRID = 5
"""Grid points per joint (α, β) over the workspace on which each requirement is checked."""

DesignFor = Callable[[float, float], Wrist]
"""A hook ``(bore [m], rod [m]) -> Wrist``: the wrist whose cylinder bodies are that cylinder's."""


def _non_negative(name: str, value: Any) -> float:
    """A finite number >= 0 (ParameterError otherwise)."""
    return real_number(f"Requirements.{name}", value, "finite and >= 0", lower=0.0)


@dataclass(frozen=True)
class Requirements:
    """What the wrist must do (SI units; margins are factors on the requirement).

    Attributes:
        payload: Mass at the tool point P held at rest at every pose of the workspace [kg].
        joint_speed: Steady speed each axis (pitch, swing, roll) must reach in both directions
            at every pose, with the payload [rad/s]; 0 leaves that axis's valve as it is.
        bandwidth: Closed-loop bandwidth of the pitch and swing axes under the default PID at
            every pose [Hz]; 0 for no requirement.
        supply_pressure: Compensator setting, absolute [Pa]; None keeps the circuit's (the relief
            keeps its margin above it).
        payload_margin: The payload is sized for payload × this [-], >= 1.
        speed_margin: The speeds are sized for joint_speed × this [-], >= 1.
        bandwidth_margin: The bandwidth is sized for bandwidth × this [-], >= 1.
        area_ratio: A_A/A_B the rod is chosen for [-], > 1; None keeps the circuit's cylinder's.
    """

    payload: float
    joint_speed: tuple[float, float, float] = (0.0, 0.0, 0.0)
    bandwidth: float = 0.0
    supply_pressure: float | None = None
    payload_margin: float = 1.25
    speed_margin: float = 1.1
    bandwidth_margin: float = 1.0
    area_ratio: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "payload", _non_negative("payload", self.payload))
        speeds = real_array("Requirements.joint_speed", self.joint_speed, "three speeds >= 0 [rad/s]")
        if speeds.shape != (3,):
            raise InputShapeError("Requirements.joint_speed", speeds.shape, "(3,): pitch, swing, roll [rad/s]")
        if not (np.all(np.isfinite(speeds)) and np.all(speeds >= 0.0)):
            raise ParameterError("Requirements.joint_speed", speeds.tolist(), "three finite speeds >= 0 [rad/s]")
        object.__setattr__(self, "joint_speed", tuple(float(v) for v in speeds))
        object.__setattr__(self, "bandwidth", _non_negative("bandwidth", self.bandwidth))
        if self.supply_pressure is not None:
            value = real_number("Requirements.supply_pressure", self.supply_pressure, "> 0 absolute [Pa]")
            if not value > 0.0:
                raise ParameterError("Requirements.supply_pressure", value, "> 0 absolute [Pa]")
            object.__setattr__(self, "supply_pressure", value)
        for name in ("payload_margin", "speed_margin", "bandwidth_margin"):
            object.__setattr__(self, name, real_number(f"Requirements.{name}", getattr(self, name), ">= 1", lower=1.0))
        if self.area_ratio is not None:
            ratio = real_number("Requirements.area_ratio", self.area_ratio, "> 1 [-]")
            if not ratio > 1.0:
                raise ParameterError("Requirements.area_ratio", ratio, "> 1 [-] (A_A/A_B of a single-rod cylinder)")
            object.__setattr__(self, "area_ratio", ratio)


@dataclass(frozen=True)
class Margin:
    """One requirement against what the sized wrist achieves at its worst pose.

    Attributes:
        name: What is required (e.g. ``"payload"``, ``"pitch speed"``).
        required: The requirement, before its margin factor [units].
        achieved: The worst case over the workspace [units].
        units: Units of required and achieved.
    """

    name: str
    required: float
    achieved: float
    units: str

    @property
    def ratio(self) -> float:
        """The margin achieved / required [-] (inf if nothing is required)."""
        return self.achieved / self.required if self.required > 0.0 else math.inf


@dataclass(frozen=True)
class Sizing:
    """The result of :func:`size`.

    Attributes:
        requirements: What was asked for.
        hydraulics: The circuit with the chosen cylinders, valves and supply pressure.
        bore: Chosen bore of the pitch and swing cylinders [m].
        rod: Chosen rod diameter [m].
        valve_flows: Rated flow of the pitch, swing and roll valves [m^3/s].
        margins: Each requirement and what is achieved.
        candidates: (bore [m], worst max_payload [kg]) of each bore tried for the payload, in order.
        maps: The capability maps of the sized wrist on the sizing grid.
    """

    requirements: Requirements
    hydraulics: HydraulicParameters
    bore: float
    rod: float
    valve_flows: tuple[float, float, float]
    margins: tuple[Margin, ...]
    candidates: tuple[tuple[float, float], ...] = field(default=())
    maps: Any = field(default=None, repr=False, compare=False)

    def report(self) -> str:
        """A table of the choices and of each margin (achieved / required, worst over the workspace)."""
        supply = self.hydraulics.supply
        gauge = supply.compensator_pressure - self.hydraulics.fluid.atmospheric_pressure
        lines = [
            f"cylinders (pitch and swing): bore {self.bore / MILLIMETRE:g} mm, rod {self.rod / MILLIMETRE:g} mm "
            "(ISO 3320)",
            "valves: "
            + ", ".join(
                f"{axis} {q / LITRE_PER_MINUTE:g} L/min" for axis, q in zip(AXES, self.valve_flows, strict=True)
            )
            + f" at {VALVE_RATED_PRESSURE_DROP / 1e5:g} bar per land",
            f"supply: {gauge / 1e6:g} MPa gauge, pump {supply.max_flow / LITRE_PER_MINUTE:g} L/min",
            f"{'requirement':<20}{'required':>12}{'worst case':>14}{'margin':>9}",
        ]
        for m in self.margins:
            lines.append(f"{m.name:<20}{m.required:>12.4g}{m.achieved:>14.4g}{m.ratio:>8.2f}x  [{m.units}]")
        return "\n".join(lines)


def rod_for(bore: float, area_ratio: float) -> float:
    """The ISO 3320 rod whose area ratio A_A/A_B with ``bore`` is nearest ``area_ratio`` [m].

    Args:
        bore: Piston diameter [m].
        area_ratio: Target φ = D²/(D² − d²) [-], > 1.
    """
    rods = [d for d in ISO_3320_RODS if d < bore]
    return min(rods, key=lambda d: abs(bore**2 / (bore**2 - d**2) - area_ratio))


def with_cylinders(hydraulics: HydraulicParameters, bore: float, rod: float) -> HydraulicParameters:
    """The circuit with both cylinders' bore and rod replaced (their other parameters kept)."""
    return replace(
        hydraulics,
        pitch_cylinder=replace(hydraulics.pitch_cylinder, bore=bore, rod=rod),
        swing_cylinder=replace(hydraulics.swing_cylinder, bore=bore, rod=rod),
    )


def with_valve_flows(hydraulics: HydraulicParameters, flows: tuple[float | None, ...]) -> HydraulicParameters:
    """The circuit with each valve given a rated flow (None keeps it) at :data:`VALVE_RATED_PRESSURE_DROP`."""
    names = ("pitch_valve", "swing_valve", "roll_valve")
    changes = {
        name: replace(getattr(hydraulics, name), rated_flow=q, rated_pressure_drop=VALVE_RATED_PRESSURE_DROP)
        for name, q in zip(names, flows, strict=True)
        if q is not None
    }
    return replace(hydraulics, **changes)


def _with_supply(hydraulics: HydraulicParameters, pressure: float | None) -> HydraulicParameters:
    """The circuit with the compensator at ``pressure`` (absolute) and the relief as far above it as before."""
    if pressure is None:
        return hydraulics
    supply = hydraulics.supply
    relief = pressure + (supply.relief_pressure - supply.compensator_pressure)
    return replace(hydraulics, supply=replace(supply, compensator_pressure=pressure, relief_pressure=relief))


def design_hook(wrist: Wrist) -> DesignFor | None:
    """The ``design_for`` of a wrist built from a design: its design with each candidate's bore and rod.

    The pitch and swing cylinders of ``wrist.design`` take the candidate bore and rod, so the barrels and
    rods (masses, centres of mass, inertias) follow them; gravity, joint damping, armature and strict
    limits are the wrist's. None for a wrist without a design (a user URDF).

    Args:
        wrist: The wrist sized.
    """
    design = wrist.design
    if design is None:
        return None
    from ..model.wrist import load

    gravity = np.array(wrist.model.gravity.linear, dtype=float)
    armature = np.array(wrist.model.armature, dtype=float)

    def rebuilt(bore: float, rod: float) -> Wrist:
        cylinders = {
            name: replace(getattr(design, name), bore=float(bore), rod=float(rod))
            for name in ("pitch_cylinder", "swing_cylinder")
        }
        return load(
            design=replace(design, **cylinders),
            gravity=gravity,
            joint_damping=wrist.joint_damping,
            armature=armature,
            strict_limits=wrist.strict_limits,
        )

    return rebuilt


@dataclass
class _Study:
    """The fixed inputs of one sizing: the grid, the wrist (or its hook) and the payload."""

    wrist: Wrist
    design_for: DesignFor | None
    alpha: np.ndarray
    beta: np.ndarray
    payload: float
    wrists: dict[tuple[float, float], Wrist] = field(default_factory=dict)

    def wrist_for(self, bore: float, rod: float) -> Wrist:
        """The wrist of a candidate cylinder: the hook's (built once per (bore, rod)), else the given wrist."""
        if self.design_for is None:
            return self.wrist
        if (bore, rod) not in self.wrists:
            wrist = self.design_for(bore, rod)
            if not isinstance(wrist, Wrist):
                raise ArgumentTypeError("design_for(bore, rod)", wrist, "a Wrist")
            self.wrists[bore, rod] = wrist
        return self.wrists[bore, rod]

    def maps(self, hydraulics: HydraulicParameters, bandwidth: bool = False, *, loaded: bool = True) -> xr.Dataset:
        """The capability maps of a candidate circuit (the wrist rebuilt for its bore by the hook).

        ``loaded``: with the payload (False: without it; ``max_payload`` does not depend on it).
        """
        cyl = hydraulics.pitch_cylinder
        return capability(
            self.wrist_for(cyl.bore, cyl.rod),
            hydraulics,
            alpha=self.alpha,
            beta=self.beta,
            payload=self.payload if loaded else 0.0,
            bandwidth=bandwidth,
        )


def _worst(ds: xr.Dataset, name: str, **sel: Any) -> float:
    """The smallest value of a variable over the grid; 0 if a point is not ok or NaN (an unstable loop)."""
    values = ds[name].sel(**sel).values
    if np.any(ds["status"].values != OK) or np.any(np.isnan(values)):
        return 0.0
    return float(np.min(values))


def _size_cylinder(study: _Study, hyd: HydraulicParameters, req: Requirements, start: int) -> tuple[int, list]:
    """Index of the smallest bore (from ``start``) holding the payload × margin, and the candidates tried."""
    ratio = req.area_ratio or hyd.pitch_cylinder.area_a / hyd.pitch_cylinder.area_b
    target = req.payload * req.payload_margin
    tried: list[tuple[float, float]] = []
    for index in range(start, len(ISO_3320_BORES)):
        bore = ISO_3320_BORES[index]
        worst = _worst(study.maps(with_cylinders(hyd, bore, rod_for(bore, ratio)), loaded=False), "max_payload")
        tried.append((bore, worst))
        if worst >= target:
            return index, tried
    best = max(w for _, w in tried)
    raise ParameterError(
        "Requirements.payload",
        req.payload,
        f"<= {best / req.payload_margin:.4g} kg: the largest ISO 3320 bore tried "
        f"({ISO_3320_BORES[-1] / MILLIMETRE:g} mm) holds {best:.4g} kg at its worst pose (margin "
        f"{req.payload_margin:g})",
    )


@dataclass(frozen=True)
class _Shortfall:
    """A requirement a candidate bore misses: the refusal to raise, the worst case reached, which requirement."""

    error: ParameterError
    reached: float
    kind: str


SEARCH_PATIENCE = 2
"""Stop trying larger bores once what a requirement reaches has not grown for this many bores in a row."""


def _stalled(shortfalls: list[_Shortfall]) -> bool:
    """True if the last SEARCH_PATIENCE bores missed the same requirement and reached less than an earlier bore."""
    last = shortfalls[-(SEARCH_PATIENCE + 1) :]
    if len(last) <= SEARCH_PATIENCE or len({f.kind for f in last}) != 1:
        return False
    same = [f.reached for f in shortfalls if f.kind == last[-1].kind]
    return max(same[-SEARCH_PATIENCE:]) < max(same)


def _size_valves(study: _Study, hyd: HydraulicParameters, req: Requirements) -> HydraulicParameters | _Shortfall:
    """The circuit with each axis's smallest series valve that reaches its speed × margin (or the shortfall)."""
    chosen: list[float | None] = [None if v == 0.0 else math.nan for v in req.joint_speed]
    for flow in VALVE_RATED_FLOWS:
        trial = with_valve_flows(hyd, tuple(flow if q is not None and math.isnan(q) else q for q in chosen))
        ds = study.maps(trial)
        for axis, name in enumerate(AXES):
            q = chosen[axis]
            if q is None or not math.isnan(q):
                continue
            if _worst(ds, "max_joint_speed", axis=name) >= req.joint_speed[axis] * req.speed_margin:
                chosen[axis] = flow
        if not any(q is not None and math.isnan(q) for q in chosen):
            return with_valve_flows(hyd, tuple(chosen))
    axis = next(k for k, q in enumerate(chosen) if q is not None and math.isnan(q))
    worst = _worst(ds, "max_joint_speed", axis=AXES[axis])
    limited = ds["speed_limited_by"].sel(axis=AXES[axis]).values
    by = "the pump's flow" if np.any(limited == "pump") else "the valve"
    error = ParameterError(
        "Requirements.joint_speed",
        list(req.joint_speed),
        f"{AXES[axis]} <= {worst / req.speed_margin:.4g} rad/s: with the largest valve of the series "
        f"({VALVE_RATED_FLOWS[-1] / LITRE_PER_MINUTE:g} L/min) and a {hyd.pitch_cylinder.bore / MILLIMETRE:g} mm "
        f"bore the worst pose reaches {worst:.4g} rad/s, limited by {by} (margin {req.speed_margin:g})",
    )
    return _Shortfall(error, worst, f"{AXES[axis]} speed")


def _check_bandwidth_reachable(hyd: HydraulicParameters, req: Requirements) -> None:
    """Refuse a bandwidth × margin at or above the pitch or swing valve's own spool bandwidth."""
    for valve in hyd.valves[:2]:
        limit = getattr(valve, "bandwidth", None)
        if limit is not None and req.bandwidth * req.bandwidth_margin >= limit:
            raise ParameterError(
                "Requirements.bandwidth",
                req.bandwidth,
                f"< {limit / req.bandwidth_margin:.4g} Hz: the closed loop cannot be faster than the valves' "
                f"{limit:g} Hz spool (margin {req.bandwidth_margin:g})",
            )


def _meet_bandwidth(
    study: _Study, sized: HydraulicParameters, req: Requirements
) -> tuple[tuple[HydraulicParameters, xr.Dataset] | None, float]:
    """The sized circuit (and its maps) with the pitch and swing valves stepped up until the bandwidth is met.

    Returns:
        ((circuit, maps) or None if no valve of the series reaches it, the best worst-case bandwidth [Hz]).
    """
    if req.bandwidth == 0.0:
        return (sized, study.maps(sized)), math.inf
    target = req.bandwidth * req.bandwidth_margin
    best = -math.inf
    floor = min(sized.pitch_valve.rated_flow, sized.swing_valve.rated_flow)
    for flow in [q for q in VALVE_RATED_FLOWS if q >= floor * (1.0 - 1e-9)]:
        trial = with_valve_flows(
            sized, (max(flow, sized.pitch_valve.rated_flow), max(flow, sized.swing_valve.rated_flow), None)
        )
        maps = study.maps(trial, bandwidth=True)
        reached = _worst(maps, "closed_loop_bandwidth", axis=["pitch", "swing"])
        best = max(best, reached)
        if reached >= target:
            return (trial, maps), best
    return None, best


def _bandwidth_error(req: Requirements, bore: float, reached: float) -> ParameterError:
    """The refusal of a bandwidth no valve of the series reaches with this bore."""
    return ParameterError(
        "Requirements.bandwidth",
        req.bandwidth,
        f"<= {reached / req.bandwidth_margin:.4g} Hz: with a {bore / MILLIMETRE:g} mm bore and valves up to "
        f"{VALVE_RATED_FLOWS[-1] / LITRE_PER_MINUTE:g} L/min the worst pose reaches {reached:.4g} Hz under the "
        f"default PID (an unstable loop counts as 0; margin {req.bandwidth_margin:g})",
    )


def size(
    wrist: Wrist,
    requirements: Requirements,
    hydraulics: HydraulicParameters | None = None,
    *,
    grid: int = DEFAULT_GRID,
    design_for: DesignFor | None = None,
) -> Sizing:
    """Choose the cylinder bore/rod and the valves that meet the requirements over the workspace.

    See the module docstring for the rule. Each candidate costs one capability map on the
    grid (≈ 10 ms a point; ≈ 70–120 ms a point with a bandwidth requirement).

    Args:
        wrist: The wrist (``wristdyn.load()``).
        requirements: What it must do.
        hydraulics: The circuit to start from (default :func:`~wristdyn.hydraulics.default_hydraulics`);
            everything but the bores, rods, valve flows and supply pressure is kept.
        grid: Points per joint over the workspace (α and β between their limits, γ = 0), >= 2.
        design_for: ``(bore [m], rod [m]) -> Wrist`` rebuilding the wrist (its cylinder bodies)
            for each candidate; None: :func:`design_hook` for a wrist built from a design
            (``wristdyn.load()``, ``load(design=...)``), else ``wrist`` for every bore.

    Returns:
        The sizing: :attr:`Sizing.hydraulics` is the new circuit, :meth:`Sizing.report` its margins.

    Raises:
        ArgumentTypeError: For arguments of the wrong type.
        ParameterError: For a requirement the series cannot meet (naming it and what is reachable),
            a grid below 2, or a supply pressure the pump source refuses.

    Example:
        >>> import wristdyn
        >>> sizing = wristdyn.size(wristdyn.load(), wristdyn.Requirements(payload=25.0), grid=3)
        >>> round(sizing.bore * 1000), round(sizing.rod * 1000)
        (12, 6)
    """
    if not isinstance(wrist, Wrist):
        raise ArgumentTypeError("wrist", wrist, "a Wrist (wristdyn.load())")
    if not isinstance(requirements, Requirements):
        raise ArgumentTypeError("requirements", requirements, "a wristdyn.Requirements")
    if hydraulics is not None and not isinstance(hydraulics, HydraulicParameters):
        raise ArgumentTypeError("hydraulics", hydraulics, "HydraulicParameters or None")
    if design_for is not None:
        function("design_for", design_for, "a callable (bore [m], rod [m]) -> Wrist")
    else:
        design_for = design_hook(wrist)
    if isinstance(grid, bool) or not isinstance(grid, int | np.integer) or grid < 2:
        raise ParameterError("grid", grid, "an integer >= 2 (points per joint)")
    req = requirements
    hyd = _with_supply(hydraulics if hydraulics is not None else default_hydraulics(), req.supply_pressure)
    study = _Study(
        wrist,
        design_for,
        np.linspace(wrist.lower_limits[0], wrist.upper_limits[0], int(grid)),
        np.linspace(wrist.lower_limits[1], wrist.upper_limits[1], int(grid)),
        req.payload,
    )
    ratio = req.area_ratio or hyd.pitch_cylinder.area_a / hyd.pitch_cylinder.area_b
    if req.bandwidth > 0.0:
        _check_bandwidth_reachable(hyd, req)
    index, candidates = _size_cylinder(study, hyd, req, 0)
    found: tuple[HydraulicParameters, xr.Dataset] | None = None
    shortfalls: list[_Shortfall] = []
    for bore in ISO_3320_BORES[index:]:
        outcome = _size_valves(study, with_cylinders(hyd, bore, rod_for(bore, ratio)), req)
        if isinstance(outcome, _Shortfall):
            shortfalls.append(outcome)
        else:
            found, best = _meet_bandwidth(study, outcome, req)
            if found is not None:
                break
            shortfalls.append(_Shortfall(_bandwidth_error(req, bore, best), best, "bandwidth"))
        if _stalled(shortfalls):
            break  # larger bores only do worse
    if found is None:
        last = shortfalls[-1].kind
        raise max((f for f in shortfalls if f.kind == last), key=lambda f: f.reached).error
    sized, maps = found
    bore = sized.pitch_cylinder.bore
    return Sizing(
        requirements=req,
        hydraulics=sized,
        bore=bore,
        rod=rod_for(bore, ratio),
        valve_flows=(sized.pitch_valve.rated_flow, sized.swing_valve.rated_flow, sized.roll_valve.rated_flow),
        margins=_margins(maps, req),
        candidates=tuple(candidates),
        maps=maps,
    )


def _margins(maps: xr.Dataset, req: Requirements) -> tuple[Margin, ...]:
    """Each requirement against the sized wrist's worst case on the grid."""
    margins = [Margin("payload", req.payload, _worst(maps, "max_payload"), "kg")]
    for axis, name in enumerate(AXES):
        margins.append(
            Margin(f"{name} speed", req.joint_speed[axis], _worst(maps, "max_joint_speed", axis=name), "rad/s")
        )
    if "closed_loop_bandwidth" in maps:
        for name in ("pitch", "swing"):
            margins.append(
                Margin(f"{name} bandwidth", req.bandwidth, _worst(maps, "closed_loop_bandwidth", axis=name), "Hz")
            )
    return tuple(margins)


__all__ = [
    "ISO_3320_BORES",
    "ISO_3320_RODS",
    "VALVE_RATED_FLOWS",
    "VALVE_RATED_PRESSURE_DROP",
    "Margin",
    "Requirements",
    "Sizing",
    "rod_for",
    "size",
    "with_cylinders",
    "with_valve_flows",
]

"""Simulation set-ups from TOML or YAML files, for ``wristdyn simulate``.

A file has up to five tables; every key is optional and in SI units unless its name
ends in ``_deg`` (degrees) or ``_MPa`` (megapascal, absolute)::

    [simulation]
    duration = 2.0          # [s]
    sample_rate = 1000.0    # [Hz]
    payload = 10.0          # [kg] at the tool point
    f_tool = [0, 0, 50]     # [N] (3) or wrench [N, N.m] (6) at P, Σ0 axes
    step = 5e-5             # [s] integration step (default: from the stability bound)
    cylinder_inertia = true # include the cylinders' barrel and rod bodies (false: massless cylinders)
    held_axes = []          # axes held fixed at q0: any of "pitch", "swing", "roll"
    # initial_pressures_MPa = { supply = 15.0, pitch_a = 4.0 }  # start pressures [MPa, absolute] by name
                            # (supply, pitch_a, ..., motor_b), in (0, 1000]; the others stay at the
                            # equilibrium's, the spools start at 0 (default: the equilibrium state)

    [reference]
    type = "minimum_jerk"   # hold | step | minimum_jerk | sine | waypoints
    q0_deg = [0, 0, 0]
    q1_deg = [20, -15, 60]
    t0 = 0.1                # [s]
    duration = 1.0          # [s]

    [controller]            # default gains: wristdyn.control.controller.DEFAULT_GAINS
    feedforward = true
    kp = [6.0, 8.0, 0.2]    # [1/rad] per axis (pitch, swing, roll), or one number for all
    ki = [18.0, 24.0, 0.6]  # [1/(rad.s)] (and kd [s/rad], output_limit [-], derivative_filter [Hz])

    [hydraulics.pitch_cylinder]   # any element: fluid, supply, pitch_valve, ...
    bore = 0.05             # a field of the element's dataclass

    [wrist]
    urdf = "path/to/wrist.urdf"
    gravity = [0, 0, 9.80665]

    # [design]                # instead of [wrist] urdf: a wristdyn.WristDesign's fields
    # l0 = 0.40               # [m]; angles as alpha_max_deg = 34 or alpha_max = 0.59 [rad]
    # [design.pitch_cylinder] # CylinderDesign fields (also [design.swing_cylinder], [design.parts])
    # bore = 0.05             # [m]: the circuit's pitch cylinder gets the same bore and rod (then
    #                         # [hydraulics.pitch_cylinder] may not set bore or rod)

Unknown tables or keys are refused with an error that names them, lists the
allowed ones and suggests the closest; values are validated by the parameter
dataclasses themselves. Every error is a :class:`~wristdyn.errors.ConfigError`
naming the file, the ``table.key``, the value as written (degrees for ``*_deg``
keys, MPa for ``*_MPa``) and the allowed range.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import re
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import ConfigError, JointLimitError, ParameterError, UsageError
from ..hydraulics.system import HydraulicParameters, default_hydraulics

if TYPE_CHECKING:
    from ..control.controller import PIDController, PIDGains
    from ..design.description import WristDesign
    from ..model.wrist import Wrist

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

TABLES = ("simulation", "reference", "controller", "hydraulics", "wrist", "design")
SIMULATION_KEYS = (
    "duration",
    "sample_rate",
    "payload",
    "f_tool",
    "step",
    "out",
    "cylinder_inertia",
    "held_axes",
    "initial_pressures_MPa",
)
AXIS_NAMES = ("pitch", "swing", "roll")
REFERENCE_TYPES = ("hold", "step", "minimum_jerk", "sine", "waypoints")
CONTROLLER_KEYS = ("feedforward", "kp", "ki", "kd", "output_limit", "derivative_filter", "sample_rate")
GAIN_KEYS = ("kp", "ki", "kd", "output_limit", "derivative_filter")
_AXES = ("alpha", "beta", "gamma")
_POSITION_KEYS = ("q", "q0", "q1", "center", "points")


@dataclasses.dataclass(frozen=True)
class AngleEntry:
    """A joint-position entry of the ``[reference]`` table, kept to check it against the wrist's limits.

    Attributes:
        key: The key as written (``q1_deg``, ``points`` ...).
        raw: The value as written (degrees for ``*_deg``).
        q: The positions (N, 3) [rad].
    """

    key: str
    raw: Any
    q: np.ndarray


@dataclasses.dataclass(frozen=True)
class SimulationSetup:
    """Everything ``wristdyn simulate`` needs, parsed and validated.

    Attributes:
        duration: [s]. sample_rate: [Hz]. payload: [kg]. f_tool: force/wrench or None.
        step: Integration step [s] or None. out: Output folder or None.
        cylinder_inertia: Include the cylinders' bodies. held_axes: Axes held fixed (names).
        initial_pressures: Start pressures [Pa] by ``state.PRESSURE_NAMES`` name, or None.
        reference: The trajectory object.
        hydraulics: Circuit parameters.
        controller: Keyword arguments for :class:`~wristdyn.control.controller.PIDController`.
        urdf: Wrist URDF path or None. gravity: Gravity in Σ0 [m/s^2].
        design: The ``[design]`` table's :class:`~wristdyn.WristDesign`, or None.
        source: The file read (named in errors found later, e.g. by :func:`check_limits`).
        positions: The reference's joint-position entries as written.
    """

    duration: float
    sample_rate: float
    payload: float
    f_tool: tuple[float, ...] | None
    step: float | None
    out: Path | None
    reference: Any
    hydraulics: HydraulicParameters
    controller: dict[str, Any]
    urdf: Path | None
    gravity: tuple[float, float, float]
    source: Path | None = None
    positions: tuple[AngleEntry, ...] = ()
    cylinder_inertia: bool = True
    held_axes: tuple[str, ...] = ()
    initial_pressures: dict[str, float] | None = None
    design: WristDesign | None = None


def _did_you_mean(name: str, allowed: tuple[str, ...] | list[str], fmt: str = "{}") -> str:
    close = difflib.get_close_matches(name, list(allowed), n=1)
    return f"; did you mean {fmt.format(close[0])}?" if close else ""


def _unknown(section: str, data: dict[str, Any], allowed: tuple[str, ...]) -> None:
    for key in data:
        if key in allowed:
            continue
        if not section:
            raise ConfigError(
                None,
                str(key),
                data[key],
                "one of " + ", ".join(f"[{t}]" for t in allowed) + _did_you_mean(str(key), allowed, "[{}]"),
                problem=f"unknown table [{key}]",
            )
        raise ConfigError(
            None,
            f"{section}.{key}",
            data[key],
            f"one of {', '.join(allowed)}{_did_you_mean(str(key), allowed)}",
            problem=f"unknown key {section}.{key}",
        )


def _table(name: str, value: Any) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise ConfigError(None, name, value, f"a table ([{name}] with key = value lines)")
    return value


def _number(section: str, key: str, value: Any, *, positive: bool = False, minimum: float | None = None) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ConfigError(None, f"{section}.{key}", value, "a finite number")
    if positive and value <= 0.0:
        raise ConfigError(None, f"{section}.{key}", value, "> 0")
    if minimum is not None and value < minimum:
        raise ConfigError(None, f"{section}.{key}", value, f">= {minimum:g}")
    return float(value)


def _start_options(sim: dict[str, Any]) -> dict[str, Any]:
    """The [simulation] table's cylinder_inertia, held_axes and initial_pressures_MPa (as Pa), checked."""
    from ..state import PRESSURE_NAMES

    inertia = sim.get("cylinder_inertia", True)
    if not isinstance(inertia, bool):
        raise ConfigError(None, "simulation.cylinder_inertia", inertia, "true or false")
    held = sim.get("held_axes", [])
    if not (
        isinstance(held, list) and all(a in AXIS_NAMES for a in held) and len(set(held)) == len(held)
    ):  # unhashable entries cannot pass the membership test
        raise ConfigError(None, "simulation.held_axes", held, f"a list of distinct axes among {', '.join(AXIS_NAMES)}")
    pressures = None
    if "initial_pressures_MPa" in sim:
        raw = _table("simulation.initial_pressures_MPa", sim["initial_pressures_MPa"])
        pressures = {}
        for name, value in raw.items():
            key = f"simulation.initial_pressures_MPa.{name}"
            if name not in PRESSURE_NAMES:
                raise ConfigError(None, key, value, f"a pressure named among {', '.join(PRESSURE_NAMES)}")
            if isinstance(value, bool) or not isinstance(value, int | float) or not 0.0 < value <= 1000.0:
                raise ConfigError(None, key, value, "in (0, 1000] MPa (absolute)")
            pressures[name] = float(value) * 1e6
    return {"cylinder_inertia": inertia, "held_axes": tuple(held), "initial_pressures": pressures}


def _finite_array(raw: Any) -> np.ndarray | None:
    """The value as a float array, or None if it is not an array of finite numbers (booleans and strings refused)."""
    try:
        arr = np.asarray(raw, dtype=float)
    except (TypeError, ValueError):
        return None
    flat = np.asarray(raw, dtype=object).ravel()
    if any(isinstance(v, bool | str) for v in flat) or not np.all(np.isfinite(arr)):
        return None
    return arr


def _angles(
    section: str, data: dict[str, Any], name: str, default: Any = None, record: list[AngleEntry] | None = None
) -> np.ndarray:
    """Read ``name`` [rad] or ``name_deg`` [deg] as a 3-vector."""
    if name in data and f"{name}_deg" in data:
        raise ConfigError(None, f"{section}.{name}", data[name], f"given once: as {name} [rad] or as {name}_deg [deg]")
    if f"{name}_deg" in data:
        key, scale = f"{name}_deg", math.pi / 180.0
    elif name in data:
        key, scale = name, 1.0
    elif default is not None:
        return np.asarray(default, dtype=float)
    else:
        raise ConfigError(None, f"{section}.{name}", None, f"given ({name} [rad] or {name}_deg [deg])")
    raw = data[key]
    arr = _finite_array(raw)
    if arr is None or arr.shape != (3,):
        unit = "deg" if scale != 1.0 else "rad"
        raise ConfigError(None, f"{section}.{key}", raw, f"three finite numbers (alpha, beta, gamma) [{unit}]")
    if record is not None and name in _POSITION_KEYS:
        record.append(AngleEntry(key, raw, (arr * scale)[None, :]))
    return arr * scale


def _per_axis(section: str, key: str, raw: Any) -> np.ndarray:
    """A number or three numbers (per axis) as a (3,) array."""
    arr = _finite_array(raw)
    if arr is None or arr.shape not in {(), (3,)}:
        raise ConfigError(None, f"{section}.{key}", raw, "a finite number or three (pitch, swing, roll)")
    return np.broadcast_to(arr, (3,)).copy()


def _waypoints(data: dict[str, Any], record: list[AngleEntry]) -> Any:
    from ..trajectory import Waypoints

    if "times" not in data:
        raise ConfigError(None, "reference.times", None, "given: the waypoint times [s]")
    raw_times = data["times"]
    times = _finite_array(raw_times)
    if times is None or times.ndim != 1 or times.size < 2:
        raise ConfigError(None, "reference.times", raw_times, "a list of at least two finite times [s]")
    for i in range(1, times.size):
        if not times[i] > times[i - 1]:
            raise ConfigError(
                None,
                "reference.times",
                raw_times,
                f"strictly increasing [s] (times[{i}] = {times[i]:g} follows times[{i - 1}] = {times[i - 1]:g})",
            )
    if "points" in data and "points_deg" in data:
        raise ConfigError(None, "reference.points", data["points"], "given once: as points [rad] or points_deg [deg]")
    key = "points_deg" if "points_deg" in data else "points"
    if key not in data:
        raise ConfigError(None, "reference.points", None, "given (points [rad] or points_deg [deg])")
    raw = data[key]
    points = _finite_array(raw)
    unit = "deg" if key == "points_deg" else "rad"
    if points is None or points.shape != (times.size, 3):
        raise ConfigError(
            None, f"reference.{key}", raw, f"{times.size} rows (one per time) of three finite numbers [{unit}]"
        )
    q = points * (math.pi / 180.0 if key == "points_deg" else 1.0)
    record.append(AngleEntry(key, raw, q))
    return Waypoints(times, q)


def _reference(data: dict[str, Any], record: list[AngleEntry]) -> Any:
    from .. import trajectory as tr

    kind = data.get("type", "hold")
    if kind not in REFERENCE_TYPES:
        raise ConfigError(
            None,
            "reference.type",
            kind,
            f"one of {', '.join(REFERENCE_TYPES)}{_did_you_mean(str(kind), REFERENCE_TYPES)}",
        )
    allowed: dict[str, tuple[str, ...]] = {
        "hold": ("type", "q", "q_deg"),
        "step": ("type", "q0", "q0_deg", "q1", "q1_deg", "t_step"),
        "minimum_jerk": ("type", "q0", "q0_deg", "q1", "q1_deg", "t0", "duration"),
        "sine": ("type", "center", "center_deg", "amplitude", "amplitude_deg", "frequency", "phase"),
        "waypoints": ("type", "times", "points", "points_deg"),
    }
    _unknown("reference", data, allowed[kind])
    zero = np.zeros(3)
    if kind == "hold":
        return tr.Hold(_angles("reference", data, "q", zero, record))
    if kind == "step":
        return tr.Step(
            _angles("reference", data, "q0", zero, record),
            _angles("reference", data, "q1", None, record),
            _number("reference", "t_step", data.get("t_step", 0.1), minimum=0.0),
        )
    if kind == "minimum_jerk":
        return tr.MinimumJerk(
            _angles("reference", data, "q0", zero, record),
            _angles("reference", data, "q1", None, record),
            _number("reference", "t0", data.get("t0", 0.1), minimum=0.0),
            _number("reference", "duration", data.get("duration", 1.0), positive=True),
        )
    if kind == "sine":
        return tr.Sine(
            _angles("reference", data, "center", zero, record),
            _angles("reference", data, "amplitude"),
            _per_axis("reference", "frequency", data.get("frequency", 1.0)),
            _per_axis("reference", "phase", data.get("phase", 0.0)),
        )
    return _waypoints(data, record)


_PA_NUMBER = re.compile(r"(-?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?) Pa\b")


def _in_mpa(text: str) -> str:
    """Rewrite every ``<number> Pa`` of a message in MPa."""
    return _PA_NUMBER.sub(lambda m: f"{float(m.group(1)) / 1e6:g} MPa", text)


def _hydraulic_error(element: str, values: dict[str, Any], exc: ParameterError | UsageError) -> ConfigError:
    """Blame the user's key for an element's validation error, in the key's unit.

    The element's own check names its field (``Cylinder.rod``); when that field is
    not one the file set, the file's key made an unchanged field invalid (``bore``
    below the default rod): the message names the file's key and the field it broke.
    """
    attr = exc.field.rsplit(".", 1)[-1]
    names = {(k[:-4] if k.endswith("_MPa") else k): k for k in values}
    key = names.get(attr)
    if key is not None:
        valid = _in_mpa(exc.valid) if key.endswith("_MPa") else exc.valid
        return ConfigError(None, f"hydraulics.{element}.{key}", values[key], valid)
    key = next(iter(values))
    other = exc.value
    shown = f"{other / 1e6:g} MPa" if "pressure" in attr and isinstance(other, int | float) else f"{other!r}"
    valid = _in_mpa(exc.valid) if any(k.endswith("_MPa") for k in values) else exc.valid
    return ConfigError(
        None,
        f"hydraulics.{element}.{key}",
        values[key],
        f"a value with which the element's unchanged {attr} = {shown} is valid ({attr} must be {valid})",
    )


def _hydraulics(data: dict[str, Any]) -> HydraulicParameters:
    hyd = default_hydraulics()
    elements = tuple(sorted(f.name for f in dataclasses.fields(HydraulicParameters)))
    for element, values in data.items():
        if element not in elements:
            raise ConfigError(
                None,
                f"hydraulics.{element}",
                values,
                f"one of {', '.join(elements)}{_did_you_mean(element, elements)}",
                problem=f"unknown hydraulic element [hydraulics.{element}]",
            )
        if not isinstance(values, dict):
            raise ConfigError(None, f"hydraulics.{element}", values, "a table of the element's fields")
        current = getattr(hyd, element)
        fields = tuple(sorted(f.name for f in dataclasses.fields(current) if f.name != "accumulator"))
        changes: dict[str, Any] = {}
        for key, value in values.items():
            name, scale = (key[:-4], 1e6) if key.endswith("_MPa") else (key, 1.0)
            if name not in fields:
                raise ConfigError(
                    None,
                    f"hydraulics.{element}.{key}",
                    value,
                    f"a field of {type(current).__name__}: one of {', '.join(fields)}{_did_you_mean(name, fields)}",
                    problem=f"unknown key hydraulics.{element}.{key}",
                )
            changes[name] = _number(f"hydraulics.{element}", key, value) * scale
        try:
            hyd = dataclasses.replace(hyd, **{element: dataclasses.replace(current, **changes)})
        except (ParameterError, UsageError) as exc:
            raise _hydraulic_error(element, values, exc) from exc
    return hyd


_DESIGN_TABLES = ("parts", "pitch_cylinder", "swing_cylinder")
_DESIGN_ANGLES = ("phi1_at_zero", "alpha_min", "alpha_max", "beta_min", "beta_max")


def _design_values(
    section: str, data: dict[str, Any], names: tuple[str, ...], angles: tuple[str, ...]
) -> dict[str, Any]:
    """The numbers of one design (sub-)table by field name, ``*_deg`` keys of angle fields in radians."""
    allowed = tuple(sorted(names + tuple(f"{a}_deg" for a in angles)))
    values: dict[str, Any] = {}
    for key, value in data.items():
        name, scale = (key[:-4], math.pi / 180.0) if key.endswith("_deg") and key[:-4] in angles else (key, 1.0)
        if name not in names or key in _DESIGN_TABLES:
            raise ConfigError(
                None,
                f"{section}.{key}",
                value,
                f"one of {', '.join(allowed)}{_did_you_mean(str(key), allowed)}",
                problem=f"unknown key {section}.{key}",
            )
        if name in values:
            raise ConfigError(None, f"{section}.{key}", value, f"given once: as {name} [rad] or as {name}_deg [deg]")
        values[name] = _number(section, key, value) * scale
    return values


def _design(data: dict[str, Any]) -> WristDesign:
    """The ``[design]`` table (and its sub-tables) over :func:`~wristdyn.default_design`."""
    from ..design.description import default_design

    base = default_design()
    names = tuple(f.name for f in dataclasses.fields(base) if f.name not in _DESIGN_TABLES)
    flat = {k: v for k, v in data.items() if k not in _DESIGN_TABLES}
    changes: dict[str, Any] = _design_values("design", flat, names, _DESIGN_ANGLES)
    for sub in _DESIGN_TABLES:
        if sub not in data:
            continue
        table = _table(f"design.{sub}", data[sub])
        current = getattr(base, sub)
        fields = tuple(f.name for f in dataclasses.fields(current))
        values = _design_values(f"design.{sub}", table, fields, ())
        try:
            changes[sub] = dataclasses.replace(current, **values)
        except (ParameterError, UsageError) as exc:
            attr = exc.field.rsplit(".", 1)[-1]
            key = attr if attr in table else next(iter(table))
            raise ConfigError(None, f"design.{sub}.{key}", table[key], exc.valid) from exc
    from ..design.checks import check_design

    try:
        design = dataclasses.replace(base, **changes)
        check_design(design)
    except (ParameterError, UsageError) as exc:
        key = exc.field if exc.field in flat else f"{exc.field}_deg" if f"{exc.field}_deg" in flat else exc.field
        raise ConfigError(None, f"design.{key}", flat.get(key, exc.value), exc.valid) from exc
    return design


def _with_design(hyd: HydraulicParameters, data: dict[str, Any], design: WristDesign) -> HydraulicParameters:
    """The circuit with the design's cylinder bore and rod; refuses a bore or rod set in both tables."""
    from ..hydraulics.system import matching_hydraulics

    for name in ("pitch_cylinder", "swing_cylinder"):
        given = data.get(name, {})
        for key in ("bore", "rod"):
            if isinstance(given, dict) and key in given:
                raise ConfigError(
                    None,
                    f"hydraulics.{name}.{key}",
                    given[key],
                    f"set in [design.{name}] when the file has a [design] table (one source of truth for the "
                    "cylinders' sizes: their bodies and areas follow it)",
                )
    return matching_hydraulics(design, hyd)


def _controller(data: dict[str, Any]) -> dict[str, Any]:
    _unknown("controller", data, CONTROLLER_KEYS)
    if "feedforward" in data and not isinstance(data["feedforward"], bool):
        raise ConfigError(None, "controller.feedforward", data["feedforward"], "true or false")
    if "sample_rate" in data:
        _number("controller", "sample_rate", data["sample_rate"], positive=True)
    for key in GAIN_KEYS:
        if key in data:
            _per_axis("controller", key, data[key])
    return dict(data)


def _read(path: Path) -> dict[str, Any]:
    try:
        text = path.read_text()
    except OSError as exc:
        problem = "cannot read it"
        raise ConfigError(None, "file", str(path), f"a readable file ({exc.strerror})", problem=problem) from exc
    suffix = path.suffix.lower()
    if suffix in {".yaml", ".yml"}:
        try:
            import yaml
        except ImportError as exc:  # pragma: no cover - PyYAML is an optional dependency
            raise ConfigError(
                None, "file", str(path), "TOML, or install PyYAML (pip install pyyaml) for YAML", problem="YAML"
            ) from exc
        try:
            data = yaml.safe_load(text) or {}
        except yaml.YAMLError as exc:
            raise ConfigError(None, "file", str(path), f"valid YAML ({exc})", problem="not valid YAML") from exc
    elif suffix == ".toml":
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise ConfigError(None, "file", str(path), f"valid TOML ({exc})", problem="not valid TOML") from exc
    else:
        problem = f"unknown file type {suffix!r}"
        raise ConfigError(None, "file", str(path), "a .toml, .yaml or .yml file", problem=problem)
    if not isinstance(data, dict):
        raise ConfigError(None, "file", str(path), "a mapping of tables", problem="no tables")
    return data


def _parse(path: Path) -> SimulationSetup:
    return _parse_tables(_read(path), path)


def _parse_tables(data: dict[str, Any], path: Path) -> SimulationSetup:
    _unknown("", data, TABLES)
    sim = _table("simulation", data.get("simulation", {}))
    _unknown("simulation", sim, SIMULATION_KEYS)
    f_tool = sim.get("f_tool")
    if f_tool is not None:
        arr = _finite_array(f_tool)
        if arr is None or arr.shape not in {(3,), (6,)}:
            raise ConfigError(None, "simulation.f_tool", f_tool, "3 (force [N]) or 6 (wrench [N, N.m]) finite numbers")
        f_tool = tuple(arr.tolist())
    ctrl = _controller(_table("controller", data.get("controller", {})))
    wrist = _table("wrist", data.get("wrist", {}))
    _unknown("wrist", wrist, ("urdf", "gravity"))
    gravity = _finite_array(wrist.get("gravity", (0.0, 0.0, 9.80665)))
    if gravity is None or gravity.shape != (3,):
        raise ConfigError(None, "wrist.gravity", wrist.get("gravity"), "three finite numbers [m/s^2]")
    positions: list[AngleEntry] = []
    reference = _reference(_table("reference", data.get("reference", {})), positions)
    hyd_table = _table("hydraulics", data.get("hydraulics", {}))
    hydraulics = _hydraulics(hyd_table)
    design = None
    if "design" in data:
        if "urdf" in wrist:
            raise ConfigError(None, "wrist.urdf", wrist["urdf"], "left out when the file has a [design] table")
        design = _design(_table("design", data["design"]))
        hydraulics = _with_design(hydraulics, hyd_table, design)
    return SimulationSetup(
        duration=_number("simulation", "duration", sim.get("duration", 2.0), positive=True),
        sample_rate=_number("simulation", "sample_rate", sim.get("sample_rate", 1000.0), positive=True),
        payload=_number("simulation", "payload", sim.get("payload", 0.0), minimum=0.0),
        f_tool=f_tool,
        step=_number("simulation", "step", sim["step"], positive=True) if "step" in sim else None,
        out=Path(sim["out"]) if "out" in sim else None,
        reference=reference,
        hydraulics=hydraulics,
        controller=ctrl,
        urdf=(path.parent / wrist["urdf"]) if "urdf" in wrist else None,
        gravity=(float(gravity[0]), float(gravity[1]), float(gravity[2])),
        source=path,
        positions=tuple(positions),
        design=design,
        **_start_options(sim),
    )


def _in_file(path: Path | None, exc: ParameterError | UsageError) -> ConfigError:
    """The error as a ConfigError that names the file."""
    if isinstance(exc, ConfigError):
        return ConfigError(path, exc.key, exc.value, exc.valid, problem=exc.problem)
    return ConfigError(path, exc.field, exc.value, re.sub(r"np\.float64\(([^)]*)\)", r"\1", exc.valid))


def load_setup(path: str | Path) -> SimulationSetup:
    """Read a TOML (``.toml``) or YAML (``.yaml``/``.yml``) simulation set-up.

    Args:
        path: The file.

    Returns:
        The validated set-up.

    Raises:
        ConfigError: Naming the file, the table and key of any unknown or invalid
            value, the value as written and the allowed range.
    """
    path = Path(path)
    try:
        return _parse(path)
    except (ParameterError, UsageError) as exc:
        raise _in_file(path, exc) from exc


def read_tables(path: str | Path) -> dict[str, Any]:
    """The tables of a TOML or YAML set-up file, unchecked (for commands that add tables: ``wristdyn sweep``).

    Raises:
        ConfigError: If the file cannot be read or parsed.
    """
    path = Path(path)
    try:
        return _read(path)
    except (ParameterError, UsageError) as exc:
        raise _in_file(path, exc) from exc


def setup_from_tables(data: dict[str, Any], path: str | Path) -> SimulationSetup:
    """The set-up of already read tables (:func:`read_tables`, a command's own tables removed), as :func:`load_setup`.

    Raises:
        ConfigError: As :func:`load_setup`.
    """
    path = Path(path)
    try:
        return _parse_tables(data, path)
    except (ParameterError, UsageError) as exc:
        raise _in_file(path, exc) from exc


def load_design(path: str | Path) -> WristDesign:
    """The ``[design]`` table of a set-up file (TOML or YAML) as a checked :class:`~wristdyn.WristDesign`.

    Args:
        path: The file; its other tables are not read.

    Raises:
        ConfigError: If the file has no ``[design]`` table, or naming the key of an
            unknown or invalid value (the design checks included).
    """
    path = Path(path)
    try:
        data = _read(path)
        if "design" not in data:
            raise ConfigError(
                None, "design", None, "a [design] table (keys: WristDesign fields)", problem="no [design]"
            )
        return _design(_table("design", data["design"]))
    except (ParameterError, UsageError) as exc:
        raise _in_file(path, exc) from exc


def check_limits(setup: SimulationSetup, wrist: Wrist) -> None:
    """Check the set-up's reference against the wrist's joint limits, naming the key that leaves them.

    Args:
        setup: A set-up from :func:`load_setup`.
        wrist: The wrist it runs on.

    Raises:
        ConfigError: Naming the file, the ``reference`` key, its value as written and
            the limits in the key's unit (degrees for ``*_deg`` keys).
    """
    lower, upper = np.asarray(wrist.lower_limits, dtype=float), np.asarray(wrist.upper_limits, dtype=float)
    uses_deg = any(e.key.endswith("_deg") for e in setup.positions)
    for entry in setup.positions:
        deg = entry.key.endswith("_deg")
        scale, unit = (180.0 / math.pi, "deg") if deg else (1.0, "rad")
        for j in (0, 1):
            lo, hi = float(lower[j]), float(upper[j])
            if np.any(entry.q[:, j] < lo - 1e-9) or np.any(entry.q[:, j] > hi + 1e-9):
                raise ConfigError(
                    setup.source,
                    f"reference.{entry.key}",
                    entry.raw,
                    f"within the joint limits: {_AXES[j]} in [{lo * scale:.6g}, {hi * scale:.6g}] {unit}",
                )
    try:
        setup.reference.validate(wrist)
    except JointLimitError as exc:
        scale, unit = (180.0 / math.pi, "deg") if uses_deg else (1.0, "rad")
        raise ConfigError(
            setup.source,
            "reference",
            exc.value * scale,
            f"within [{exc.lower * scale:.6g}, {exc.upper * scale:.6g}] {unit}",
            problem=f"the reference reaches {exc.name} = {exc.value * scale:.6g} {unit}",
        ) from exc


def build_controller(setup: SimulationSetup, wrist: Wrist) -> PIDController:
    """The PID controller of a set-up: its ``[controller]`` values over the default gains.

    Args:
        setup: A set-up from :func:`load_setup`.
        wrist: The wrist (with its payload, for the feedforward).

    Raises:
        ConfigError: Naming the ``controller`` key of a gain the controller refuses.
    """
    from ..control.controller import DEFAULT_GAINS, PIDController

    ctrl = setup.controller
    feedforward = bool(ctrl.get("feedforward", True))
    sample_rate = float(ctrl.get("sample_rate", 1000.0))
    given = {k: _per_axis("controller", k, ctrl[k]) for k in GAIN_KEYS if k in ctrl}
    gains: list[PIDGains] = []
    for i, default in enumerate(DEFAULT_GAINS):
        try:
            gains.append(dataclasses.replace(default, **{k: float(v[i]) for k, v in given.items()}))
        except (ParameterError, UsageError) as exc:
            key = exc.field.rsplit(".", 1)[-1]
            if key in ctrl:
                raise ConfigError(setup.source, f"controller.{key}", ctrl[key], f"{exc.valid} on every axis") from exc
            raise _in_file(setup.source, exc) from exc
    return PIDController(
        wrist, setup.hydraulics, gains=(gains[0], gains[1], gains[2]), sample_rate=sample_rate, feedforward=feedforward
    )

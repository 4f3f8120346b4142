"""Simulation set-ups from TOML or YAML files, for ``wristdyn simulate``.

A file has up to five tables; every key is optional and in SI units unless its name
ends in ``_deg`` (degrees) or ``_MPa`` (megapascal, absolute)::

    [simulation]
    duration = 2.0          # [s]
    sample_rate = 1000.0    # [Hz]
    payload = 10.0          # [kg] at the tool point
    f_tool = [0, 0, 50]     # [N] (3) or wrench [N, N.m] (6) at P, Σ0 axes
    step = 5e-5             # [s] integration step (default: from the stability bound)

    [reference]
    type = "minimum_jerk"   # hold | step | minimum_jerk | sine | waypoints
    q0_deg = [0, 0, 0]
    q1_deg = [20, -15, 60]
    t0 = 0.1                # [s]
    duration = 1.0          # [s]

    [controller]
    feedforward = true
    kp = [20, 20, 10]       # [1/rad] per axis (and ki, kd, output_limit)

    [hydraulics.pitch_cylinder]   # any element: fluid, supply, pitch_valve, ...
    bore = 0.05             # a field of the element's dataclass

    [wrist]
    urdf = "path/to/wrist.urdf"
    gravity = [0, 0, 9.80665]

Unknown tables or keys are refused with an error that names them and lists the
allowed ones; values are validated by the parameter dataclasses themselves.
"""

from __future__ import annotations

import dataclasses
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

from .errors import ParameterError
from .hydraulics.system import HydraulicParameters, default_hydraulics

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

TABLES = ("simulation", "reference", "controller", "hydraulics", "wrist")
SIMULATION_KEYS = ("duration", "sample_rate", "payload", "f_tool", "step", "out")
REFERENCE_TYPES = ("hold", "step", "minimum_jerk", "sine", "waypoints")


@dataclasses.dataclass(frozen=True)
class SimulationSetup:
    """Everything ``wristdyn simulate`` needs, parsed and validated.

    Attributes:
        duration: [s]. sample_rate: [Hz]. payload: [kg]. f_tool: force/wrench or None.
        step: Integration step [s] or None. out: Output folder or None.
        reference: The trajectory object.
        hydraulics: Circuit parameters.
        controller: Keyword arguments for :class:`~wristdyn.control.PIDController`.
        urdf: Wrist URDF path or None. gravity: Gravity in Σ0 [m/s^2].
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


def _unknown(section: str, data: dict[str, Any], allowed: tuple[str, ...]) -> None:
    for key in data:
        if key not in allowed:
            raise ParameterError(f"{section}.{key}", data[key], f"a known key: one of {', '.join(allowed)}")


def _number(section: str, key: str, value: Any, *, positive: bool = False, minimum: float | None = None) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ParameterError(f"{section}.{key}", value, "a finite number")
    if positive and value <= 0.0:
        raise ParameterError(f"{section}.{key}", value, "> 0")
    if minimum is not None and value < minimum:
        raise ParameterError(f"{section}.{key}", value, f">= {minimum}")
    return float(value)


def _angles(section: str, data: dict[str, Any], name: str, default: Any = None) -> np.ndarray:
    """Read ``name`` [rad] or ``name_deg`` [deg] as a 3-vector."""
    if name in data and f"{name}_deg" in data:
        raise ParameterError(f"{section}.{name}", data[name], f"only one of {name} and {name}_deg")
    if f"{name}_deg" in data:
        raw, scale = data[f"{name}_deg"], math.pi / 180.0
        key = f"{name}_deg"
    elif name in data:
        raw, scale, key = data[name], 1.0, name
    elif default is not None:
        return np.asarray(default, dtype=float)
    else:
        raise ParameterError(f"{section}.{name}", None, f"required ({name} [rad] or {name}_deg [deg])")
    arr = np.asarray(raw, dtype=float)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ParameterError(f"{section}.{key}", raw, "three finite numbers (alpha, beta, gamma)")
    return arr * scale


def _reference(data: dict[str, Any]) -> Any:
    from . import trajectory as tr

    kind = data.get("type", "hold")
    if kind not in REFERENCE_TYPES:
        raise ParameterError("reference.type", kind, f"one of {', '.join(REFERENCE_TYPES)}")
    allowed: dict[str, tuple[str, ...]] = {
        "hold": ("type", "q", "q_deg"),
        "step": ("type", "q0", "q0_deg", "q1", "q1_deg", "t_step"),
        "minimum_jerk": ("type", "q0", "q0_deg", "q1", "q1_deg", "t0", "duration"),
        "sine": ("type", "center", "center_deg", "amplitude", "amplitude_deg", "frequency", "phase"),
        "waypoints": ("type", "times", "points", "points_deg"),
    }
    _unknown("reference", data, allowed[kind])
    if kind == "hold":
        return tr.Hold(_angles("reference", data, "q", np.zeros(3)))
    if kind == "step":
        return tr.Step(
            _angles("reference", data, "q0", np.zeros(3)),
            _angles("reference", data, "q1"),
            _number("reference", "t_step", data.get("t_step", 0.1), minimum=0.0),
        )
    if kind == "minimum_jerk":
        return tr.MinimumJerk(
            _angles("reference", data, "q0", np.zeros(3)),
            _angles("reference", data, "q1"),
            _number("reference", "t0", data.get("t0", 0.1), minimum=0.0),
            _number("reference", "duration", data.get("duration", 1.0), positive=True),
        )
    if kind == "sine":
        freq = np.broadcast_to(np.asarray(data.get("frequency", 1.0), dtype=float), (3,))
        return tr.Sine(
            _angles("reference", data, "center", np.zeros(3)),
            _angles("reference", data, "amplitude"),
            freq.copy(),
            np.broadcast_to(np.asarray(data.get("phase", 0.0), dtype=float), (3,)).copy(),
        )
    times = np.asarray(data.get("times"), dtype=float)
    key = "points_deg" if "points_deg" in data else "points"
    if key not in data:
        raise ParameterError("reference.points", None, "required (points [rad] or points_deg [deg])")
    points = np.asarray(data[key], dtype=float) * (math.pi / 180.0 if key == "points_deg" else 1.0)
    return tr.Waypoints(times, points)


def _hydraulics(data: dict[str, Any]) -> HydraulicParameters:
    hyd = default_hydraulics()
    elements = {f.name for f in dataclasses.fields(HydraulicParameters)}
    for element, values in data.items():
        if element not in elements:
            raise ParameterError(f"hydraulics.{element}", values, f"an element: one of {', '.join(sorted(elements))}")
        if not isinstance(values, dict):
            raise ParameterError(f"hydraulics.{element}", values, "a table of the element's fields")
        current = getattr(hyd, element)
        fields = {f.name for f in dataclasses.fields(current)}
        changes: dict[str, Any] = {}
        for key, value in values.items():
            name, scale = (key[:-4], 1e6) if key.endswith("_MPa") else (key, 1.0)
            if name not in fields or name == "accumulator":
                raise ParameterError(
                    f"hydraulics.{element}.{key}",
                    value,
                    f"a field of {type(current).__name__}: one of {', '.join(sorted(fields))}",
                )
            changes[name] = _number(f"hydraulics.{element}", key, value) * scale
        hyd = dataclasses.replace(hyd, **{element: dataclasses.replace(current, **changes)})
    return hyd


def load_setup(path: str | Path) -> SimulationSetup:
    """Read a TOML (``.toml``) or YAML (``.yaml``/``.yml``) simulation set-up.

    Args:
        path: The file.

    Returns:
        The validated set-up.

    Raises:
        ParameterError: Naming the table and key of any unknown or invalid value.
    """
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise ParameterError("file", str(path), f"a readable file ({exc.strerror})") from exc
    if path.suffix.lower() in {".yaml", ".yml"}:
        try:
            import yaml
        except ImportError as exc:  # pragma: no cover - PyYAML is an optional dependency
            raise ParameterError("file", str(path), "TOML, or install PyYAML (pip install pyyaml) for YAML") from exc
        data = yaml.safe_load(text) or {}
    elif path.suffix.lower() == ".toml":
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise ParameterError("file", str(path), f"valid TOML ({exc})") from exc
    else:
        raise ParameterError("file", str(path), "a .toml, .yaml or .yml file")
    if not isinstance(data, dict):
        raise ParameterError("file", str(path), "a mapping of tables")
    _unknown("", data, TABLES)
    sim = data.get("simulation", {})
    _unknown("simulation", sim, SIMULATION_KEYS)
    f_tool = sim.get("f_tool")
    if f_tool is not None:
        arr = np.asarray(f_tool, dtype=float)
        if arr.shape not in {(3,), (6,)} or not np.all(np.isfinite(arr)):
            raise ParameterError("simulation.f_tool", f_tool, "3 (force [N]) or 6 (wrench) finite numbers")
        f_tool = tuple(arr.tolist())
    ctrl = data.get("controller", {})
    _unknown("controller", ctrl, ("feedforward", "kp", "ki", "kd", "output_limit", "derivative_filter", "sample_rate"))
    wrist = data.get("wrist", {})
    _unknown("wrist", wrist, ("urdf", "gravity"))
    gravity = np.asarray(wrist.get("gravity", (0.0, 0.0, 9.80665)), dtype=float)
    if gravity.shape != (3,) or not np.all(np.isfinite(gravity)):
        raise ParameterError("wrist.gravity", wrist.get("gravity"), "three finite numbers [m/s^2]")
    return SimulationSetup(
        duration=_number("simulation", "duration", sim.get("duration", 2.0), positive=True),
        sample_rate=_number("simulation", "sample_rate", sim.get("sample_rate", 1000.0), positive=True),
        payload=_number("simulation", "payload", sim.get("payload", 0.0), minimum=0.0),
        f_tool=f_tool,
        step=_number("simulation", "step", sim["step"], positive=True) if "step" in sim else None,
        out=Path(sim["out"]) if "out" in sim else None,
        reference=_reference(data.get("reference", {})),
        hydraulics=_hydraulics(data.get("hydraulics", {})),
        controller=dict(ctrl),
        urdf=(path.parent / wrist["urdf"]) if "urdf" in wrist else None,
        gravity=(float(gravity[0]), float(gravity[1]), float(gravity[2])),
    )

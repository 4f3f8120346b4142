"""simulate()'s run options as data: :class:`SimulationOptions`, validated once.

``simulate(wrist, reference, duration, options, **overrides)`` takes the options as
one frozen dataclass (or as keyword arguments, which override its fields); the checks
and their error messages are simulate()'s own (``tests/test_api_errors.py``).
"""

from __future__ import annotations

import dataclasses
import inspect
from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any, TypedDict, TypeVar

import numpy as np

from ..errors import (
    ArgumentTypeError,
    ParameterError,
    UsageError,
    WristdynError,
    boolean,
    choice,
    function,
    real_array,
    real_number,
)
from ..hydraulics.system import HydraulicParameters, default_hydraulics
from ..state import PRESSURE_NAMES

if TYPE_CHECKING:
    from ..control.controller import Controller


class SimulationOverrides(TypedDict, total=False):
    """simulate()'s keyword arguments (the fields of :class:`SimulationOptions`), for type checkers."""

    hydraulics: HydraulicParameters | None
    controller: Controller | None
    sensors: Any
    payload: float
    f_tool: Any
    disturbance: Any
    q0: Any
    qd0: Any
    valve_commands: Callable[[float], Any] | None
    base_motion: Callable[[float], Any] | None
    world_gravity: Any
    sample_rate: float
    integrator: str
    tolerance: float
    step: float | None
    progress: bool | None
    engine: str
    cylinder_inertia: bool
    initial_pressures: Mapping[str, float] | None
    initial_spool: Any
    initial_spool_rate: Any
    held_axes: Any
    f_tool_frame: str


_Options = TypeVar("_Options")


def merged_options(cls: type[_Options], options: _Options | None, overrides: Mapping[str, Any]) -> _Options:
    """An options dataclass ``options`` (None: ``cls()``) with the fields in ``overrides`` replaced, checked.

    The one rule behind ``simulate(wrist, …, options, **overrides)`` and ``run_batch(…, options, **overrides)``.

    Raises:
        ArgumentTypeError: If options is not a ``cls``.
        TypeError: If an override names no field.
    """
    if options is None:
        return cls(**overrides)
    if not isinstance(options, cls):
        raise ArgumentTypeError("options", options, f"a {cls.__name__} or None")
    return dataclasses.replace(options, **overrides) if overrides else options  # type: ignore[type-var]


def options_signature(cls: type, return_annotation: str) -> inspect.Signature:
    """The documented signature of ``f(wrist, reference, duration, options=None, **overrides)``.

    The overrides appear as keyword-only parameters, one per field of the options dataclass ``cls`` with its
    default, so help() and introspection show them (``simulate`` and ``run_batch`` set it as ``__signature__``).

    Args:
        cls: The options dataclass.
        return_annotation: The function's return type, as text.
    """
    positional = [
        inspect.Parameter(name, inspect.Parameter.POSITIONAL_OR_KEYWORD) for name in ("wrist", "reference", "duration")
    ]
    options = inspect.Parameter("options", inspect.Parameter.POSITIONAL_OR_KEYWORD, default=None)
    keywords = [
        inspect.Parameter(f.name, inspect.Parameter.KEYWORD_ONLY, default=f.default) for f in dataclasses.fields(cls)
    ]
    return inspect.Signature([*positional, options, *keywords], return_annotation=return_annotation)


@dataclasses.dataclass(frozen=True, eq=False)
class SimulationOptions:
    """The run options of :func:`~wristdyn.sim.simulation.simulate` (its keyword arguments), checked on construction.

    Every field is documented with simulate()'s argument of the same name.

    Attributes:
        hydraulics: Circuit parameters (default :func:`~wristdyn.hydraulics.default_hydraulics`).
        controller: A :class:`~wristdyn.control.controller.Controller` (default: PIDController with feedforward).
        sensors: Angle sensors (default: the documented encoders, seed 0).
        payload: Mass at the tool point P [kg], >= 0.
        f_tool: Force (3,) [N] or wrench (6,) at P in Σ0 axes, constant or t ↦ value.
        disturbance: Joint torques d (3,) [N.m], constant or t ↦ value.
        q0: Initial joint angles [rad] (default: the reference at t = 0).
        qd0: Initial joint rates (3,) [rad/s] (default: at rest).
        valve_commands: t ↦ spool commands (3,), replacing the controller.
        base_motion: t ↦ (world_T_base, twist, acceleration) of Σ0.
        world_gravity: Gravity in the world frame with base_motion [m/s^2].
        sample_rate: Rate of the record [Hz], > 0.
        integrator: ``"dopri5"``, ``"rk4"``, ``"rosenbrock"`` (compiled engine only) or ``"auto"``
            (:func:`resolved_integrator`).
        tolerance: Relative tolerance of the adaptive integrators, in (0, 0.1).
        step: RK4 step or dopri5 largest step [s].
        progress: Show a progress bar (default: runs over 2 s on a TTY).
        engine: ``"auto"``, ``"python"`` or ``"compiled"``.
        cylinder_inertia: Include the cylinders' barrel and rod bodies.
        initial_pressures: Start pressures [Pa] by PRESSURE_NAMES name.
        initial_spool: Start spool positions (3,) [-] in [−1, 1].
        initial_spool_rate: Start spool velocities (3,) [1/s] (default 0).
        held_axes: Axes held fixed (indices 0..2 or names).
        f_tool_frame: Axes of f_tool: ``"base"`` (Σ0's, the default) or ``"world"`` (on a moving base).
    """

    hydraulics: HydraulicParameters | None = None
    controller: Controller | None = None
    sensors: Any = None
    payload: float = 0.0
    f_tool: Any = None
    disturbance: Any = None
    q0: Any = None
    qd0: Any = None
    valve_commands: Callable[[float], Any] | None = None
    base_motion: Callable[[float], Any] | None = None
    world_gravity: Any = (0.0, 0.0, -9.80665)
    sample_rate: float = 1000.0
    integrator: str = "dopri5"
    tolerance: float = 1e-6
    step: float | None = None
    progress: bool | None = None
    engine: str = "auto"
    cylinder_inertia: bool = True
    initial_pressures: Mapping[str, float] | None = None
    initial_spool: Any = None
    initial_spool_rate: Any = None
    held_axes: Any = ()
    f_tool_frame: str = "base"

    def __post_init__(self) -> None:
        """Check every option (the same checks and messages as simulate()) and store the normalised values.

        Raises:
            ParameterError: On an invalid value (ArgumentTypeError for a wrong type).
        """
        for name, value in _checked({f.name: getattr(self, f.name) for f in dataclasses.fields(self)}).items():
            object.__setattr__(self, name, value)

    @classmethod
    def merged(cls, options: SimulationOptions | None, overrides: Mapping[str, Any]) -> SimulationOptions:
        """``options`` (None: the defaults) with the fields in ``overrides`` replaced, checked.

        Raises:
            ArgumentTypeError: If options is not a SimulationOptions.
            TypeError: If an override names no option.
        """
        return merged_options(cls, options, overrides)


OPTION_NAMES = tuple(f.name for f in dataclasses.fields(SimulationOptions))

INTEGRATORS = ("dopri5", "rk4", "rosenbrock", "auto")
"""simulate()'s integrator choices."""
AUTO_STIFF_TOLERANCE = 1e-8
"""``integrator="auto"`` switches between DOPRI5 and ROS34PW2 on a compiled engine at tolerances >= this; below
it (and on the Python engine) it runs DOPRI5."""


def resolved_integrator(integrator: str, tolerance: float, compiled: bool) -> str:
    """The integrator a run uses: ``integrator`` itself, or for ``"auto"`` the rule of :data:`AUTO_STIFF_TOLERANCE`.

    ``"auto"`` on a compiled engine is the switching integrator
    (:func:`wristdyn.sim.rosenbrock._switching_interval`): DOPRI5 while its steps are bound by
    accuracy, ROS34PW2 (order 3, linearly implicit) while DOPRI5's are bound by stiffness (holds,
    contact). At tighter tolerances DOPRI5's order 5 needs fewer steps: DOPRI5 alone. The Python
    engine (the reference) runs DOPRI5.

    Args:
        integrator: One of :data:`INTEGRATORS`.
        tolerance: The run's relative tolerance [-].
        compiled: Whether the compiled loop or the driver runs it.
    """
    if integrator != "auto":
        return integrator
    return "auto" if compiled and tolerance >= AUTO_STIFF_TOLERANCE else "dopri5"


"""The option names, in order."""


def _held_axes(value: Any) -> tuple[int, ...]:
    """simulate()'s held_axes as sorted axis indices (UsageError for anything but distinct axes)."""
    valid = "distinct axes among 0, 1, 2 (or 'pitch', 'swing', 'roll')"
    if isinstance(value, str) or not isinstance(value, Sequence | np.ndarray):
        raise UsageError("held_axes", value, f"a sequence of {valid}")
    names = {"pitch": 0, "swing": 1, "roll": 2}
    axes = []
    for item in list(value):
        if isinstance(item, str) and item in names:
            axes.append(names[item])
        elif isinstance(item, int | np.integer) and not isinstance(item, bool) and 0 <= int(item) < 3:
            axes.append(int(item))
        else:
            raise UsageError("held_axes", list(value), valid)
    if len(set(axes)) != len(axes):
        raise UsageError("held_axes", list(value), valid)
    return tuple(sorted(axes))


def _initial_rates(value: Any, held_axes: tuple[int, ...]) -> np.ndarray | None:
    """simulate()'s qd0 checked: None, or three finite joint rates [rad/s], zero on every held axis."""
    if value is None:
        return None
    rates = real_array("qd0", value, "(3,) joint rates [rad/s]")
    if rates.shape != (3,) or not np.all(np.isfinite(rates)):
        raise ParameterError("qd0", rates.tolist(), "(3,) finite joint rates [rad/s], or None")
    moving = [axis for axis in held_axes if rates[axis] != 0.0]
    if moving:
        raise UsageError("qd0", rates.tolist(), f"zero rates on the held axes (axis {moving[0]} is held)")
    return rates


def _initial_pressures(value: Any, vapour_pressure: float) -> dict[str, float] | None:
    """simulate()'s initial_pressures checked: names of PRESSURE_NAMES, finite in (p_v, 1 GPa] [Pa]."""
    if value is None:
        return None
    if not isinstance(value, Mapping):
        raise UsageError("initial_pressures", value, f"a mapping of {', '.join(PRESSURE_NAMES)} to pressures [Pa]")
    out = {}
    for name, pressure in value.items():
        if name not in PRESSURE_NAMES:
            raise UsageError("initial_pressures", name, f"names among {', '.join(PRESSURE_NAMES)}")
        out[name] = real_number(
            f"initial_pressures[{name!r}]",
            pressure,
            f"finite, > the vapour pressure {vapour_pressure:g} Pa and <= 1e9 [Pa]",
            lower=vapour_pressure,
            upper=1e9,
            lower_open=True,
        )
    return out


def _checked(values: dict[str, Any]) -> dict[str, Any]:
    """simulate()'s argument checks of the run options, in simulate()'s order; the normalised values."""
    hydraulics = values["hydraulics"]
    controller = values["controller"]
    sensors = values["sensors"]
    payload = values["payload"]
    f_tool = values["f_tool"]
    disturbance = values["disturbance"]
    q0 = values["q0"]
    qd0 = values["qd0"]
    valve_commands = values["valve_commands"]
    base_motion = values["base_motion"]
    world_gravity = values["world_gravity"]
    sample_rate = values["sample_rate"]
    integrator = values["integrator"]
    tolerance = values["tolerance"]
    step = values["step"]
    progress = values["progress"]
    engine = values["engine"]
    cylinder_inertia = values["cylinder_inertia"]
    initial_pressures = values["initial_pressures"]
    initial_spool = values["initial_spool"]
    initial_spool_rate = values["initial_spool_rate"]
    held_axes = values["held_axes"]
    f_tool_frame = choice("f_tool_frame", values["f_tool_frame"], ("base", "world"))
    payload = real_number("payload", payload, "finite and >= 0 [kg]", lower=0.0)
    sample_rate = real_number("sample_rate", sample_rate, "finite and > 0 [Hz]", lower=0.0, lower_open=True)
    tolerance = real_number(
        "tolerance", tolerance, "in (0, 0.1)", lower=0.0, upper=0.1, lower_open=True, upper_open=True
    )
    if step is not None:
        step = real_number("step", step, "finite and > 0 [s], or None", lower=0.0, lower_open=True)
    integrator = choice("integrator", integrator, INTEGRATORS)
    engine = choice("engine", engine, ("auto", "python", "compiled"))
    if engine == "python" and integrator == "rosenbrock":
        raise UsageError(
            "integrator",
            "rosenbrock",
            "'dopri5', 'rk4' or 'auto' on engine='python' (the reference engine; 'auto' runs DOPRI5 there), "
            "or engine='compiled' / 'auto' for the linearly implicit ROS34PW2",
        )
    if progress is not None:
        progress = boolean("progress", progress)
    cylinder_inertia = boolean("cylinder_inertia", cylinder_inertia)
    held_axes = _held_axes(held_axes)
    qd0 = _initial_rates(qd0, held_axes)
    world_gravity = real_array("world_gravity", world_gravity, "shape (3,) [m/s^2]")
    if world_gravity.shape != (3,) or not np.all(np.isfinite(world_gravity)):
        raise ParameterError("world_gravity", world_gravity.tolist(), "three finite numbers [m/s^2]")

    def probe(name: str, function: Callable[[float], Any], valid: str) -> Any:
        """function(0.0), a failure of the call reported as a ParameterError naming the argument."""
        try:
            return function(0.0)
        except WristdynError:
            raise
        except Exception as exc:
            raise UsageError(name, function, f"{valid}; calling it at t = 0 raised {exc!r}") from exc

    def vector(name: str, value: Any, sizes: tuple[int, ...], valid: str) -> None:
        """Check a finite real vector of one of the sizes (ParameterError naming the argument)."""
        arr = real_array(name, value, valid)
        if arr.shape not in {(n,) for n in sizes} or not np.all(np.isfinite(arr)):
            raise ParameterError(name, arr.tolist(), valid)

    for name, load, sizes, what in (
        ("f_tool", f_tool, (3, 6), "a (3,) force [N] or (6,) wrench [N, N.m]"),
        ("disturbance", disturbance, (3,), "(3,) joint torques [N.m]"),
    ):
        if callable(load):
            vector(name, probe(name, load, f"a callable t -> {what}"), sizes, f"a callable returning finite {what}")
        elif load is not None:
            vector(name, load, sizes, f"finite {what}, a callable t -> value, or None")
    if valve_commands is not None:
        function("valve_commands", valve_commands, "a callable t -> (3,) spool commands in [-1, 1], or None")
        commands = probe("valve_commands", valve_commands, "a callable t -> (3,) commands")
        vector("valve_commands", commands, (3,), "a callable returning (3,) finite commands")
    if base_motion is not None:
        function("base_motion", base_motion, "a callable t -> (world_T_base (4, 4), v (6,), a (6,)), or None")
        motion = probe("base_motion", base_motion, "a callable t -> (world_T_base, v, a)")
        if not (isinstance(motion, tuple | list) and len(motion) == 3):
            raise UsageError("base_motion", motion, "a callable returning (world_T_base (4, 4), v (6,), a (6,))")
        pose = real_array("base_motion world_T_base", motion[0], "a (4, 4) rigid transform")
        rot = pose[:3, :3] if pose.shape == (4, 4) else np.zeros((3, 3))
        if not (
            pose.shape == (4, 4)
            and np.all(np.isfinite(pose))
            and np.allclose(rot.T @ rot, np.eye(3), atol=1e-9)
            and np.linalg.det(rot) > 0.0
        ):
            raise ParameterError("base_motion world_T_base", pose.tolist(), "a finite (4, 4) rigid transform")
        vector("base_motion velocity", motion[1], (6,), "a finite (6,) spatial velocity [m/s, rad/s]")
        vector("base_motion acceleration", motion[2], (6,), "a finite (6,) spatial acceleration [m/s^2, rad/s^2]")

    def protocol(name: str, obj: Any, valid: str, members: dict[str, tuple[str, ...]]) -> None:
        """Check that obj has callable members accepting the given positional arguments (without calling them)."""
        for member, arguments in members.items():
            method = getattr(obj, member, None)
            if not callable(method):
                raise ArgumentTypeError(name, obj, f"{valid}; {member}() is missing")
            try:
                signature = inspect.signature(method)
            except (TypeError, ValueError):  # no signature to inspect (a builtin): the call will tell
                continue
            try:
                signature.bind(*arguments)
            except TypeError:
                raise ArgumentTypeError(
                    name, obj, f"{valid}; {member}{signature} cannot be called as {member}({', '.join(arguments)})"
                ) from None

    if controller is not None:
        controller_members = {"reset": ("t", "q_measured"), "update": ("t", "q_measured", "reference")}
        protocol("controller", controller, "a Controller (sample_rate, reset(), update())", controller_members)
        real_number(
            "controller.sample_rate",
            getattr(controller, "sample_rate", None),
            "finite and > 0 [Hz]",
            lower=0.0,
            lower_open=True,
        )
    if sensors is not None:
        sensor_members: dict[str, tuple[str, ...]] = {"reset": (), "measure": ("t", "q")}
        protocol("sensors", sensors, "AngleSensors (reset(), measure())", sensor_members)
    hyd = hydraulics if hydraulics is not None else default_hydraulics()
    if not isinstance(hyd, HydraulicParameters):
        raise ArgumentTypeError("hydraulics", hyd, "HydraulicParameters or None")
    initial_pressures = _initial_pressures(initial_pressures, float(hyd.fluid.vapour_pressure))
    if initial_spool is not None:
        initial_spool = real_array("initial_spool", initial_spool, "(3,) spool positions in [-1, 1]")
        if initial_spool.shape != (3,) or not np.all(np.abs(initial_spool) <= 1.0):
            raise ParameterError("initial_spool", initial_spool.tolist(), "(3,) finite spool positions in [-1, 1]")
    if initial_spool_rate is not None:
        initial_spool_rate = real_array("initial_spool_rate", initial_spool_rate, "(3,) spool velocities [1/s]")
        if initial_spool_rate.shape != (3,) or not np.all(np.isfinite(initial_spool_rate)):
            raise ParameterError(
                "initial_spool_rate", initial_spool_rate.tolist(), "(3,) finite spool velocities [1/s], or None"
            )
    return {
        "hydraulics": hydraulics,
        "controller": controller,
        "sensors": sensors,
        "payload": payload,
        "f_tool": f_tool,
        "disturbance": disturbance,
        "q0": q0,
        "qd0": qd0,
        "valve_commands": valve_commands,
        "base_motion": base_motion,
        "world_gravity": world_gravity,
        "sample_rate": sample_rate,
        "integrator": integrator,
        "tolerance": tolerance,
        "step": step,
        "progress": progress,
        "engine": engine,
        "cylinder_inertia": cylinder_inertia,
        "initial_pressures": initial_pressures,
        "initial_spool": initial_spool,
        "initial_spool_rate": initial_spool_rate,
        "held_axes": held_axes,
        "f_tool_frame": f_tool_frame,
    }


__all__ = [
    "AUTO_STIFF_TOLERANCE",
    "INTEGRATORS",
    "OPTION_NAMES",
    "SimulationOptions",
    "SimulationOverrides",
    "resolved_integrator",
]

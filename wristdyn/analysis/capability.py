"""Capability maps of the wrist over the workspace: ``wristdyn.capability``.

At each pose q = (α, β, γ) of a grid the wrist is at rest and each actuator can push between
its *holding limits*: a cylinder with the compensator pressure p_S on one side and the tank
pressure p_T on the other, F ∈ [p_T·A_A − p_S·A_B − p_atm·A_rod, p_S·A_A − p_T·A_B − p_atm·A_rod]
(the ambient pressure on the rod's cross-section included, as in the circuit), the motor
τ ∈ ±D_m·(p_S − p_T). The static rod forces the wrist needs,
F = G_s(s) − Dᵀ·J_Pᵀ·f (the actuator-space gravity, the cylinder bodies' own weight included,
and a force f at the tool point P), are affine in a payload m at P (f = m·g) and in a tool
force f = t·e, so each figure is the largest scale that keeps every actuator within its limits
(:func:`largest_scale`). Seal friction is left out of the holding figures (stiction could only
help), so they are the supply's, not the seals'.

The joint speed of each axis (the others at rest) is the slower of

* the valve: the largest rod speed at which :func:`~wristdyn.hydraulics.laws.feedforward_command`
  (the critical-centre meter-in/meter-out statics) still needs less than the full opening, with
  the static load and the seal friction at that speed (pressure-dependent friction evaluated
  with the supply on the meter-in side and the tank on the meter-out side);
* the pump: its full flow Q_max through the meter-in area (the supply pressure is then below the
  compensator's band);

mapped to the joint through the linkage ratio D = dq/ds. The natural frequency is
:func:`~wristdyn.analysis.modal.natural_frequencies`', the closed-loop bandwidth
:func:`~wristdyn.analysis.maps.linear_maps`' (the default PID, valve nulls centred).

The Dataset follows :func:`~wristdyn.analysis.maps.linear_maps`' conventions: ``units`` and
``description`` in each variable's attributes, ``status`` per point ``"ok"`` or the reason its
values are NaN (``"outside workspace: …"``, ``"no equilibrium: …"``, ``"unstable pose: …"``).
An ``inf`` is a figure no actuator bounds: the load or force puts no load on that axis (a force
along the tool shaft at the centre pose is carried by the bearings).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import (
    ArgumentTypeError,
    OutOfRangeError,
    UnstablePoseError,
    boolean,
    real_number,
)
from ..hydraulics import laws
from ..hydraulics.system import HydraulicParameters, default_hydraulics
from ..model.wrist import Wrist
from .maps import (
    AXES,
    COORDINATE_ATTRS,
    NO_EQUILIBRIUM,
    OK,
    OUTSIDE_WORKSPACE,
    _grid,
    _reason,
    _require_xarray,
    linear_maps,
    map_dataset,
)
from .modal import natural_frequencies

if TYPE_CHECKING:
    import xarray as xr

UNSTABLE = "unstable pose"
"""Prefix of the ``status`` of a pose whose hydraulic stiffness cannot hold it (no natural frequency)."""

DIRECTIONS = ("x", "y", "z")
"""The ``direction`` coordinate: the Σ0 axis along which a tool force acts."""

SIGNS = ("+", "-")
"""The ``sign`` coordinate: positive or negative along a Σ0 axis (force) or a joint (speed)."""

ZERO_LOAD = 1e-9
"""[N/kg, N/N, N.m/N]: an actuator whose load per unit payload or tool force is at most this carries none."""

SPEED_TOLERANCE = 1e-10
"""Relative tolerance of the valve-limited speed's bisection [-]."""

PUMP = "pump"
VALVE = "valve"

POINT = ("alpha", "beta")
PER_AXIS = ("alpha", "beta", "axis")
PER_FORCE = ("alpha", "beta", "direction", "sign")
PER_SPEED = ("alpha", "beta", "axis", "sign")

VARIABLES: dict[str, tuple[tuple[str, ...], str, str]] = {
    "max_payload": (
        POINT,
        "kg",
        "largest mass at P the pitch and swing cylinders hold at rest with the compensator pressure on one side and "
        "the tank pressure on the other, in whichever direction binds (min of max_payload_axis over pitch and swing)",
    ),
    "max_payload_axis": (
        PER_AXIS,
        "kg",
        "largest mass at P each actuator holds at rest (roll: the motor at ±D_m·(p_S − p_T)); "
        "inf where the payload puts no load on the axis",
    ),
    "payload_limited_by": (POINT, "", "the cylinder and direction that bind max_payload, e.g. 'pitch extending'"),
    "max_tool_force": (
        PER_FORCE,
        "N",
        "largest force at P along ±each Σ0 axis (acting on the wrist) all three actuators resist at rest, "
        "with the payload; inf where the direction is carried by the structure alone",
    ),
    "max_joint_speed": (
        PER_SPEED,
        "rad/s",
        "largest steady joint speed of each axis in each direction (the others at rest) with the static load: "
        "the slower of the fully open valve at the available pressure drop and the pump's full flow",
    ),
    "speed_limited_by": (PER_SPEED, "", "what binds max_joint_speed: 'valve' or 'pump'"),
    "natural_frequency": (PER_AXIS, "Hz", "hydraulic natural frequency of each axis (modal.natural_frequencies)"),
}
"""Variables: name → (dimensions, units, description)."""

BANDWIDTH_VARIABLE: dict[str, tuple[tuple[str, ...], str, str]] = {
    "closed_loop_bandwidth": (
        PER_AXIS,
        "Hz",
        "closed-loop bandwidth of each axis under the default PID (linear_maps' 'bandwidth', valve nulls centred); "
        "inf if it never falls 3 dB below Nyquist, NaN where the loop is unstable",
    ),
}
"""The closed-loop variable (``bandwidth=True``)."""

TEXT_VARIABLES = ("payload_limited_by", "speed_limited_by")


def holding_limits(hydraulics: HydraulicParameters) -> np.ndarray:
    """The force range of each actuator at rest, supply on one side and tank on the other (3, 2).

    Args:
        hydraulics: Circuit parameters (p_S is the compensator setting).

    Returns:
        Rows pitch, swing [N] and roll [N.m]; columns (lower, upper).
    """
    p_s = float(hydraulics.supply.compensator_pressure)
    p_t = float(hydraulics.supply.tank_pressure)
    p_atm = float(hydraulics.fluid.atmospheric_pressure)
    rows = [
        (p_t * c.area_a - p_s * c.area_b - p_atm * c.rod_area, p_s * c.area_a - p_t * c.area_b - p_atm * c.rod_area)
        for c in hydraulics.cylinders
    ]
    torque = float(hydraulics.roll_motor.displacement) * (p_s - p_t)
    return np.array([*rows, (-torque, torque)])


def largest_scale(base: np.ndarray, rate: np.ndarray, limits: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The largest t >= 0 with limits[:, 0] <= base + t·rate <= limits[:, 1], per actuator.

    Args:
        base: Actuator loads at t = 0 (n,), within the limits.
        rate: Their change per unit t (n,).
        limits: (n, 2) lower and upper limits.

    Returns:
        (t (n,), inf where |rate| <= :data:`ZERO_LOAD`; bound (n,): +1 where the upper limit binds,
        −1 the lower, 0 none).
    """
    up = rate > ZERO_LOAD
    down = rate < -ZERO_LOAD
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(up, (limits[:, 1] - base) / rate, np.where(down, (limits[:, 0] - base) / rate, np.inf))
    return np.maximum(t, 0.0), up.astype(float) - down.astype(float)


def static_loads(wrist: Wrist, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rod forces and motor torque that hold the wrist at rest, and their change with a load at P.

    Args:
        wrist: The wrist (its cylinder bodies included if it has them).
        q: Joint angles [rad] within the limits.

    Returns:
        (F0 (3,) [N, N, N.m] of the wrist alone; per kilogram at P (3,) [N/kg, N/kg, N.m/kg];
        B (3, 3) with F = F0 − B·f for a force f at P in Σ0 [N/N, N/N, N.m/N]).
    """
    s = wrist.actuator_from_joint(q)
    zero = np.zeros(3)
    bodies = wrist.cylinder_bodies is not None
    f0 = wrist.actuator_forces(s, zero, zero, cylinder_inertia=bodies)
    d, _ = wrist.actuator_ratio(s)
    b = d[:, None] * wrist.tool_jacobian(q)[:3].T
    return f0, -b @ wrist.gravity_vector, b


def _valve_speed(
    load: Callable[[float], float], actuator: laws.FeedforwardActuator, pressures: Any, sign: float
) -> float:
    """Largest rod speed [m/s] (>= 0) in direction sign at which the open valve still drives ``load(v)``."""

    def reachable(speed: float) -> bool:
        v = sign * speed
        return abs(laws.feedforward_command(load(v), v, pressures, actuator)) < 1.0

    if not reachable(1e-9):
        return 0.0
    low, high = 1e-9, 0.1
    while reachable(high):
        low, high = high, 2.0 * high
        if high > 1e6:
            return math.inf
    while high - low > SPEED_TOLERANCE * high:
        mid = 0.5 * (low + high)
        low, high = (mid, high) if reachable(mid) else (low, mid)
    return low


def _moving_load(hydraulics: HydraulicParameters, axis: int, static: float) -> Callable[[float], float]:
    """The force [N] (torque [N.m]) an actuator must make at speed v: the static load plus the seal friction.

    A cylinder's pressure-dependent friction is evaluated with the supply on the meter-in side and the
    tank on the meter-out side (its largest value at full opening).
    """
    p_s, p_t = float(hydraulics.supply.compensator_pressure), float(hydraulics.supply.tank_pressure)
    if axis == 2:
        motor = hydraulics.roll_motor
        return lambda v: static + motor.friction(v)
    cyl = hydraulics.cylinders[axis]
    return lambda v: static + (cyl.friction(v, p_s, p_t) if v > 0.0 else cyl.friction(v, p_t, p_s))


def joint_speeds(
    wrist: Wrist, q: np.ndarray, hydraulics: HydraulicParameters, load: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The largest joint speed of each axis in each direction at a pose, and what binds it.

    Args:
        wrist: The wrist.
        q: Joint angles [rad] within the limits.
        hydraulics: Circuit parameters.
        load: Static actuator loads (3,) [N, N, N.m] (:func:`static_loads` with the payload).

    Returns:
        (speeds (3, 2) [rad/s], columns joint rate +, −; limited_by (3, 2) 'valve' or 'pump').
    """
    d, _ = wrist.actuator_ratio(wrist.actuator_from_joint(q))
    pressures = hydraulics.feedforward_pressures()
    speeds = np.zeros((3, 2))
    limited = np.full((3, 2), VALVE, dtype=object)
    for axis in range(3):
        actuator = hydraulics.feedforward_actuator(axis)
        force = _moving_load(hydraulics, axis, float(load[axis]))
        for column, joint_sign in enumerate((1.0, -1.0)):
            rod_sign = joint_sign * math.copysign(1.0, float(d[axis]))
            inflow_area = actuator.area_a if rod_sign > 0.0 else actuator.area_b
            valve = _valve_speed(force, actuator, pressures, rod_sign)
            pump = float(hydraulics.supply.max_flow) / inflow_area
            if pump < valve:
                limited[axis, column] = PUMP
            speeds[axis, column] = abs(float(d[axis])) * min(valve, pump)
    return speeds, limited


def _point(
    wrist: Wrist, loaded: Wrist, q: np.ndarray, hydraulics: HydraulicParameters, payload: float
) -> tuple[str, dict[str, Any] | None]:
    """(status, figures) of one pose; figures is None unless the status is ok.

    ``loaded`` is ``wrist.with_payload(payload)``, built once per map (it costs more than a point).
    """
    try:
        q = wrist.check_configuration(q, strict=True)
    except OutOfRangeError as exc:
        return _reason(OUTSIDE_WORKSPACE, exc), None
    limits = holding_limits(hydraulics)
    f0, per_kg, b = static_loads(wrist, q)
    with_payload = f0 + payload * per_kg
    for name, forces in (("the wrist", f0), (f"the wrist with {payload:g} kg at P", with_payload)):
        outside = (forces < limits[:, 0]) | (forces > limits[:, 1])
        if np.any(outside):
            axis = AXES[int(np.argmax(outside))]
            return f"{NO_EQUILIBRIUM}: the supply cannot hold the static load on {axis} ({name})", None
    try:
        frequencies = natural_frequencies(loaded, q, hydraulics)
    except UnstablePoseError as exc:
        return _reason(UNSTABLE, exc), None
    per_axis, bound = largest_scale(f0, per_kg, limits)
    binding = int(np.argmin(per_axis[:2]))
    forces = np.empty((3, 2))
    for k in range(3):
        for column, sign in enumerate((1.0, -1.0)):
            forces[k, column] = float(np.min(largest_scale(with_payload, -sign * b[:, k], limits)[0]))
    speeds, limited = joint_speeds(wrist, q, hydraulics, with_payload)
    return OK, {
        "max_payload": float(per_axis[binding]),
        "max_payload_axis": per_axis,
        "payload_limited_by": (
            f"{AXES[binding]} {'extending' if bound[binding] > 0 else 'retracting'}" if bound[binding] else "none"
        ),
        "max_tool_force": forces,
        "max_joint_speed": speeds,
        "speed_limited_by": limited,
        "natural_frequency": np.asarray(frequencies, dtype=float),
    }


def _dataset(
    coords: dict[str, np.ndarray],
    variables: dict[str, tuple[tuple[str, ...], str, str]],
    values: dict[str, np.ndarray],
    status: np.ndarray,
    attrs: dict[str, Any],
) -> xr.Dataset:
    """The capability maps as an xarray.Dataset (units and descriptions in the attributes)."""
    coord_attrs = {
        **COORDINATE_ATTRS,
        "direction": {"units": "", "description": "Σ0 axis of a tool force at P"},
        "sign": {"units": "", "description": "'+' or '-' along the direction (force) or the joint (speed)"},
    }
    description = (
        f"'{OK}', or why the point's values are NaN: '{OUTSIDE_WORKSPACE}: …' (joint limits), "
        f"'{NO_EQUILIBRIUM}: …' (the supply cannot hold the static load) or '{UNSTABLE}: …'"
    )
    grids = {**coords, "axis": np.array(AXES), "direction": np.array(DIRECTIONS), "sign": np.array(SIGNS)}
    return map_dataset(variables, values, (POINT, status, description), grids, coord_attrs, attrs)


def capability(
    wrist: Wrist,
    hydraulics: HydraulicParameters | None = None,
    *,
    alpha: ArrayLike,
    beta: ArrayLike,
    gamma: float = 0.0,
    payload: float = 0.0,
    bandwidth: bool = True,
) -> xr.Dataset:
    """Payload, tool force, joint speed, natural frequency and bandwidth maps over the workspace.

    See the module docstring for the laws. Cost per grid point ≈ 10 ms (statics, speeds, frequencies),
    ≈ 70–120 ms with the bandwidth (the closed-loop searches of :func:`linear_maps`).

    Args:
        wrist: The wrist (``wristdyn.load()``).
        hydraulics: Circuit parameters (default :func:`~wristdyn.hydraulics.default_hydraulics`).
        alpha: Pitch angles α [rad], 1-D (a scalar is a grid of one).
        beta: Side-swing angles β [rad], 1-D.
        gamma: The roll angle γ of every point [rad].
        payload: Mass at P [kg] carried for the tool force, speed, frequency and bandwidth maps
            (``max_payload`` is the wrist's own and does not depend on it).
        bandwidth: Compute ``closed_loop_bandwidth`` (False: leave it out, ~7–10× faster).

    Returns:
        A Dataset with coordinates ``alpha``, ``beta`` [rad], ``axis`` (pitch, swing, roll),
        ``direction`` (x, y, z), ``sign`` (+, −); the variables of :data:`VARIABLES` (and
        :data:`BANDWIDTH_VARIABLE`) and ``status``; attributes ``gamma``, ``payload``,
        ``supply_pressure``, ``tank_pressure``, ``pump_max_flow`` with their units.

    Raises:
        ArgumentTypeError, InputShapeError, ParameterError: For bad arguments.
        MissingDependencyError: If xarray is not installed.

    Example:
        >>> import wristdyn
        >>> maps = wristdyn.capability(wristdyn.load(), alpha=[0.0, 0.3], beta=[0.0], bandwidth=False)
        >>> maps["max_payload"].dims, maps["max_joint_speed"].attrs["units"]
        (('alpha', 'beta'), 'rad/s')
    """
    if not isinstance(wrist, Wrist):
        raise ArgumentTypeError("wrist", wrist, "a Wrist (wristdyn.load())")
    if hydraulics is not None and not isinstance(hydraulics, HydraulicParameters):
        raise ArgumentTypeError("hydraulics", hydraulics, "HydraulicParameters or None")
    hyd = hydraulics if hydraulics is not None else default_hydraulics()
    coords = {
        "alpha": _grid("alpha", alpha, "1-D finite angles [rad]"),
        "beta": _grid("beta", beta, "1-D finite angles [rad]"),
    }
    roll = real_number("gamma", gamma, "finite [rad]")
    mass = real_number("payload", payload, "finite and >= 0 [kg]", lower=0.0)
    closed = boolean("bandwidth", bandwidth)
    _require_xarray()
    variables = {**VARIABLES, **(BANDWIDTH_VARIABLE if closed else {})}
    sizes = {"alpha": coords["alpha"].size, "beta": coords["beta"].size, "axis": 3, "direction": 3, "sign": 2}
    values = {
        name: (
            np.full(tuple(sizes[d] for d in dims), "", dtype=object)
            if name in TEXT_VARIABLES
            else np.full(tuple(sizes[d] for d in dims), np.nan)
        )
        for name, (dims, _, _) in variables.items()
    }
    status = np.full((sizes["alpha"], sizes["beta"]), OK, dtype=object)
    loaded = wrist.with_payload(mass) if mass > 0.0 else wrist
    for i, j in np.ndindex(*status.shape):
        q = np.array([coords["alpha"][i], coords["beta"][j], roll])
        status[i, j], figures = _point(wrist, loaded, q, hyd, mass)
        for name, value in (figures or {}).items():
            values[name][i, j] = value
    if closed:
        _add_bandwidth(wrist, hyd, coords, roll, mass, values, status)
    for name in TEXT_VARIABLES:
        values[name] = values[name].astype(str)
    attrs = {
        "title": "capability of the wrist over the workspace (wristdyn.capability)",
        "gamma": roll,
        "gamma_units": "rad",
        "payload": mass,
        "payload_units": "kg",
        "supply_pressure": float(hyd.supply.compensator_pressure),
        "supply_pressure_units": "Pa (absolute, the compensator setting)",
        "tank_pressure": float(hyd.supply.tank_pressure),
        "tank_pressure_units": "Pa (absolute)",
        "pump_max_flow": float(hyd.supply.max_flow),
        "pump_max_flow_units": "m^3/s",
    }
    return _dataset(coords, variables, values, status.astype(str), attrs)


def _add_bandwidth(
    wrist: Wrist,
    hydraulics: HydraulicParameters,
    coords: dict[str, np.ndarray],
    gamma: float,
    payload: float,
    values: dict[str, np.ndarray],
    status: np.ndarray,
) -> None:
    """Fill ``closed_loop_bandwidth`` from :func:`linear_maps`; a point it cannot linearise takes its status."""
    maps = linear_maps(
        wrist, alpha=coords["alpha"], beta=coords["beta"], payload=[payload], gamma=gamma, hydraulics=hydraulics
    )
    band = maps["bandwidth"].isel(payload=0).transpose("alpha", "beta", "axis").values
    lin_status = maps["status"].isel(payload=0).transpose("alpha", "beta").values
    for i, j in np.ndindex(*status.shape):
        if status[i, j] != OK:
            continue
        if lin_status[i, j] != OK:
            status[i, j] = str(lin_status[i, j])
            for array in values.values():
                array[i, j] = "" if array.dtype == object else np.nan
            continue
        values["closed_loop_bandwidth"][i, j] = band[i, j]


def capability_table(ds: xr.Dataset) -> str:
    """The capability maps in numbers: min and max over the workspace's ok points of each figure.

    Args:
        ds: A Dataset of :func:`capability`.

    Returns:
        One line per variable (and axis, direction, sign): its minimum, maximum and units, then the
        count of points by status and by what limits the speeds.
    """
    ok = ds["status"].values == OK
    lines = [f"{'variable':<24}{'':<12}{'min':>11}{'max':>11}  units"]
    for name in (*VARIABLES, *BANDWIDTH_VARIABLE):
        if name not in ds or name in TEXT_VARIABLES:
            continue
        var = ds[name].transpose("alpha", "beta", ...)
        extra = var.dims[2:]
        for index in np.ndindex(*(ds.sizes[d] for d in extra)):
            values = var.isel(dict(zip(extra, index, strict=True))).values[ok]
            label = " ".join(str(ds[d].values[k]) for d, k in zip(extra, index, strict=True))
            low, high = (float(np.min(values)), float(np.max(values))) if values.size else (math.nan, math.nan)
            lines.append(f"{name:<24}{label:<12}{low:>11.4g}{high:>11.4g}  {var.attrs['units']}")
    statuses, counts = np.unique(ds["status"].values, return_counts=True)
    lines.append("points: " + ", ".join(f"{n} {s}" for s, n in zip(statuses, counts, strict=True)))
    limited = ds["speed_limited_by"].values[ok]
    lines.append(
        "speeds limited by: " + ", ".join(f"{by} {int(np.sum(limited == by))}" for by in (VALVE, PUMP)) + " (of "
        f"{limited.size} axis-directions)"
    )
    return "\n".join(lines)


__all__ = [
    "BANDWIDTH_VARIABLE",
    "DIRECTIONS",
    "SIGNS",
    "UNSTABLE",
    "VARIABLES",
    "capability",
    "capability_table",
    "holding_limits",
    "joint_speeds",
    "largest_scale",
    "static_loads",
]

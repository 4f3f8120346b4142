"""The partial derivatives of the element laws the circuit calls, each beside its law.

For every law of :mod:`wristdyn.hydraulics.laws` that :func:`wristdyn.hydraulics.circuit.circuit`
and :func:`wristdyn.hydraulics.circuit.spool_rates` call, ``<law>_partials`` returns the
law's value, computed by calling the law itself (never a copy of it), and its partial
derivatives with respect to the arguments that are states or commands. They are scalar
numba functions like the laws (floats and NamedTuples in, a tuple of floats out, no
allocation), so that :func:`wristdyn.hydraulics.circuit_jacobian.circuit_jacobian` links
them into its compiled code; with ``NUMBA_DISABLE_JIT=1`` they run as plain Python.

Where a law is not differentiable everywhere, the derivative returned is that of the
branch the law itself selects at the point (the same comparisons decide), which makes it
a one-sided derivative at the kink; each function's docstring says which side:

* C¹ laws (:func:`~.laws.smooth_ramp` corners of the land edges, the pump's compensator
  and the relief valve): the derivative is continuous, only the second derivative jumps.
* C⁰ laws (the spool clip at |u| = 1, the servo command limit, the solenoid's rate
  limit, the end-stop contact and its ``max(·, 0)``, the pressure cap
  ``MAX_LOG_PRESSURE``): the derivative jumps; at the kink the side given.
* The accumulator's compliance itself jumps at the precharge pressure (0 below, V0/(n·p0)
  above): its slope is that of the side the law selects.
* The solenoid's target is a step in the command: its derivative is 0 away from the
  thresholds and not defined on them; 0 is returned.
* The regularised orifice, tanh-smoothed friction and the fluid laws are C^∞ where they
  are used (p > p_v, p ≥ 1 Pa for the air model).
"""

from __future__ import annotations

import math
from pathlib import Path

from .._cache import cached_njit, sources_key
from . import laws
from .laws import SealFriction

CACHE_DEPENDENCIES = (Path(laws.__file__),)
"""Sources whose functions this module's machine code holds besides its own file."""
_law = cached_njit(f"wristdyn-law-derivatives-{sources_key(CACHE_DEPENDENCIES)}")
"""Scalar derivative laws, cached on disk with the laws they call (recompiled when laws.py changes)."""

_SERIES_BELOW = 1e-2
"""Below this u = (p − p_v)/width the slope of (1 − e^(−u))/u is summed as its series (no cancellation) [-]."""


# --- pressure nodes ---------------------------------------------------------------------------------------------------
@_law
def pressure_state_partials(z: float, vapour_pressure: float, max_log_pressure: float) -> tuple[float, float]:
    """The pressure of a state z = ln(p − p_v), capped at ``max_log_pressure``, and dp/dz [Pa], [Pa].

    p = p_v + exp(min(z, z_max)) (:func:`wristdyn.hydraulics.circuit.pressure`); dp/dz = exp(z)
    below the cap, 0 at and above it (the cap's side: a state there means the run diverged).

    Args:
        z: Pressure state [ln(Pa)].
        vapour_pressure: p_v [Pa].
        max_log_pressure: The cap z_max [ln(Pa)].
    """
    e = math.exp(min(z, max_log_pressure))
    return vapour_pressure + e, e if z < max_log_pressure else 0.0


# --- orifices and valves ----------------------------------------------------------------------------------------------
@_law
def land_openings_partials(u: float, lap: float, rounding: float) -> tuple[float, float, float, float]:
    """:func:`~.laws.land_openings` and their slopes in u: (o_PA/BT, o_PB/AT, do_PA/du, do_PB/du) [-], [-].

    Each opening is a :func:`~.laws.smooth_ramp` of the edge travel over its full value
    (C¹ at the edge and at the end of the rounding). The law clips u to [−1, 1]: the
    slopes are 0 for |u| > 1 and the unclipped ones at |u| = 1 (the inner side).

    Args:
        u: Spool position [-].
        lap: Overlap (> 0) or underlap (< 0) [-].
        rounding: Edge rounding [-], > 0.
    """
    pos, neg = laws.land_openings(u, lap, rounding)
    if u > 1.0 or u < -1.0:
        return pos, neg, 0.0, 0.0
    full = laws.smooth_ramp(1.0 - lap, rounding)
    return (
        pos,
        neg,
        laws.smooth_ramp_derivative(u - lap, rounding) / full,
        -laws.smooth_ramp_derivative(-u - lap, rounding) / full,
    )


@_law
def land_flows_partials(
    u: float,
    p_supply: float,
    p_tank: float,
    p_a: float,
    p_b: float,
    conductance: float,
    leakage_conductance: float,
    dp_transition: float,
    lap: float,
    rounding: float,
) -> tuple[float, float, float, float, float, float, float, float, float, float, float, float]:
    """:func:`~.laws.land_flows`, their slopes in u and in each land's own pressure drop.

    Land k (P→A, A→T, P→B, B→T) carries Q_k(u, Δp_k) = K·o_k(u)·q(Δp_k) + G·Δp_k with q the
    regularised orifice of unit conductance and Δp_k = (p_S − p_A, p_A − p_T, p_S − p_B,
    p_B − p_T). So ∂Q_k/∂u = K·o_k'(u)·q(Δp_k) and ∂Q_k/∂Δp_k = K·o_k·q'(Δp_k) + G; the
    pressure partials follow by the chain rule: ∂Q_PA/∂p_S = −∂Q_PA/∂p_A = g_PA, ∂Q_AT/∂p_A =
    g_AT, ∂Q_PB/∂p_S = −∂Q_PB/∂p_B = g_PB, ∂Q_BT/∂p_B = g_BT (p_T is a constant).
    Smooth in the pressures (C^∞); C¹ in u (see :func:`land_openings_partials`).

    Args:
        u: Spool position [-].
        p_supply: Pressure at P [Pa].
        p_tank: Pressure at T [Pa].
        p_a: Pressure at A [Pa].
        p_b: Pressure at B [Pa].
        conductance: K of one fully open land [m^3/(s.Pa^0.5)].
        leakage_conductance: G of one land at null [m^3/(s.Pa)].
        dp_transition: Δp_t of the orifice regularisation [Pa].
        lap: Overlap (> 0) or underlap (< 0) [-].
        rounding: Edge rounding [-].

    Returns:
        (Q_PA, Q_AT, Q_PB, Q_BT) [m^3/s], their ∂/∂u in the same order [m^3/s], and
        (g_PA, g_AT, g_PB, g_BT) = ∂Q_k/∂Δp_k [m^3/(s.Pa)].
    """
    f_pa, f_at, f_pb, f_bt = laws.land_flows(
        u, p_supply, p_tank, p_a, p_b, conductance, leakage_conductance, dp_transition, lap, rounding
    )
    pos, neg, d_pos, d_neg = land_openings_partials(u, lap, rounding)
    d_pa, d_at, d_pb, d_bt = p_supply - p_a, p_a - p_tank, p_supply - p_b, p_b - p_tank
    k, g, t = conductance, leakage_conductance, dp_transition
    return (
        f_pa,
        f_at,
        f_pb,
        f_bt,
        k * d_pos * laws.orifice_flow(d_pa, 1.0, t),
        k * d_neg * laws.orifice_flow(d_at, 1.0, t),
        k * d_neg * laws.orifice_flow(d_pb, 1.0, t),
        k * d_pos * laws.orifice_flow(d_bt, 1.0, t),
        laws.orifice_flow_derivative(d_pa, k * pos, t) + g,
        laws.orifice_flow_derivative(d_at, k * neg, t) + g,
        laws.orifice_flow_derivative(d_pb, k * neg, t) + g,
        laws.orifice_flow_derivative(d_bt, k * pos, t) + g,
    )


@_law
def servo_spool_acceleration_partials(
    u: float, u_dot: float, command: float, omega: float, damping: float, command_limit: float
) -> tuple[float, float, float, float]:
    """:func:`~.laws.servo_spool_acceleration` and its partials in u, u̇ and the command.

    ∂ü/∂u = −ω², ∂ü/∂u̇ = −2ζω; ∂ü/∂c = ω² strictly inside the command limits, 0 at and
    beyond them (the saturated side of the clip).

    Args:
        u: Spool position [-].
        u_dot: Spool velocity [1/s].
        command: Commanded position [-].
        omega: Natural angular frequency [rad/s].
        damping: Damping ratio ζ [-].
        command_limit: Saturation of the command [-], > 0.

    Returns:
        (ü [1/s^2], ∂ü/∂u [1/s^2], ∂ü/∂u̇ [1/s], ∂ü/∂c [1/s^2]).
    """
    value = laws.servo_spool_acceleration(u, u_dot, command, omega, damping, command_limit)
    gain = omega * omega if -command_limit < command < command_limit else 0.0
    return value, -omega * omega, -2.0 * damping * omega, gain


@_law
def solenoid_spool_rate_partials(
    u: float, command: float, threshold: float, switching_time: float
) -> tuple[float, float, float]:
    """:func:`~.laws.solenoid_spool_rate` and its partials (∂/∂u, ∂/∂command) [1/s], [1/s], [1/s].

    u̇ = clip((G/T)·(target − u), ±1/T): ∂u̇/∂u = −G/T while the rate is inside its
    limit (|u̇| < 1/T), 0 where it is limited (at the limit itself too). The target is a
    step in the command: ∂u̇/∂command = 0 (not defined at ±threshold, where 0 is given).

    Args:
        u: Spool position [-].
        command: Valve command [-].
        threshold: Command magnitude that energises a solenoid [-].
        switching_time: Time of a full 0 → ±1 stroke T [s], > 0.
    """
    value = laws.solenoid_spool_rate(u, command, threshold, switching_time)
    limited = abs(value) >= 1.0 / switching_time
    return value, 0.0 if limited else -laws.SOLENOID_FOLLOW_GAIN / switching_time, 0.0


# --- fluid ------------------------------------------------------------------------------------------------------------
@_law
def fluid_bulk_modulus_partials(
    p: float, bulk_modulus: float, air_fraction: float, polytropic_index: float, atmospheric_pressure: float
) -> tuple[float, float]:
    """:func:`~.laws.fluid_bulk_modulus` and dβ/dp [Pa], [-].

    With r = a·(p_a/p)^(1/n) (dr/dp = −r/(n·p)), β = β_oil·(1 + r)/D, D = 1 + r·β_oil/(n·p):
    dβ/dp = (β_oil·r'·D − β_oil·(1 + r)·D')/D², D' = (β_oil/n)·(r'/p − r/p²). 0 without air.

    Args:
        p: Absolute pressure [Pa], > 0.
        bulk_modulus: β_oil [Pa].
        air_fraction: Free air fraction at atmospheric pressure [-].
        polytropic_index: n of the air [-].
        atmospheric_pressure: p_a [Pa].
    """
    value = laws.fluid_bulk_modulus(p, bulk_modulus, air_fraction, polytropic_index, atmospheric_pressure)
    if air_fraction == 0.0:
        return value, 0.0
    n, b = polytropic_index, bulk_modulus
    r = air_fraction * (atmospheric_pressure / p) ** (1.0 / n)
    r_p = -r / (n * p)
    d = 1.0 + r * b / (n * p)
    d_p = (b / n) * (r_p / p - r / (p * p))
    return value, (b * r_p * d - b * (1.0 + r) * d_p) / (d * d)


@_law
def vapour_floor_over_slope(p: float, vapour_pressure: float, cavitation_width: float) -> float:
    """d/dp of the vapour-floor factor over the gauge pressure, φ(p) = (1 − e^(−u))/(u·w), u = (p − p_v)/w [1/Pa^2].

    φ is the factor :func:`~.laws.rate_factor` multiplies the modulus by, in the same
    three branches: −1/(u²·w²) above u = 40; ((1 + u)·e^(−u) − 1)/(u²·w²) between, summed as
    its series −1/2 + u/3 − u²/8 + u³/30 − u⁴/144 (over w²) below u = 1e-2; −1/(2·w²) below
    u = 1e-9, where the law uses 1 − u/2.

    Args:
        p: Absolute pressure [Pa].
        vapour_pressure: p_v [Pa].
        cavitation_width: Width w of the floor [Pa], > 0.
    """
    w = cavitation_width
    u = (p - vapour_pressure) / w
    if u > 40.0:
        slope = -1.0 / (u * u)
    elif u > _SERIES_BELOW:
        slope = ((1.0 + u) * math.exp(-u) - 1.0) / (u * u)
    elif u > 1e-9:
        slope = -0.5 + u * (1.0 / 3.0 + u * (-1.0 / 8.0 + u * (1.0 / 30.0 - u / 144.0)))
    else:
        slope = -0.5
    return slope / (w * w)


@_law
def rate_factor_partials(
    p: float,
    vapour_pressure: float,
    cavitation_width: float,
    series_modulus: float,
    wall_bulk_modulus: float,
    bulk_modulus: float,
    air_fraction: float,
    polytropic_index: float,
    atmospheric_pressure: float,
) -> tuple[float, float]:
    """:func:`~.laws.rate_factor` R = β(p)·φ(p) and dR/dp [1/Pa·Pa], [1/Pa].

    φ is :func:`~.laws.rate_factor` of a unit modulus without air, its slope
    :func:`vapour_floor_over_slope`; β the series modulus of fluid and wall, constant
    without air, else with dβ/dβ_fluid = (β/β_fluid)² and :func:`fluid_bulk_modulus_partials`
    (β_fluid of max(p, 1 Pa): no slope below 1 Pa, as the law).

    Args:
        p: Absolute pressure [Pa].
        vapour_pressure: p_v [Pa].
        cavitation_width: Width of the floor [Pa], > 0.
        series_modulus: Series modulus of β_oil and β_wall [Pa] (used without free air).
        wall_bulk_modulus: β_wall [Pa].
        bulk_modulus: β_oil [Pa].
        air_fraction: Free air fraction at atmospheric pressure [-].
        polytropic_index: n of the air [-].
        atmospheric_pressure: [Pa].
    """
    value = laws.rate_factor(
        p,
        vapour_pressure,
        cavitation_width,
        series_modulus,
        wall_bulk_modulus,
        bulk_modulus,
        air_fraction,
        polytropic_index,
        atmospheric_pressure,
    )
    floor_over = laws.rate_factor(p, vapour_pressure, cavitation_width, 1.0, 1.0, 1.0, 0.0, 1.0, 1.0)
    floor_slope = vapour_floor_over_slope(p, vapour_pressure, cavitation_width)
    if air_fraction == 0.0:
        return value, series_modulus * floor_slope
    fluid, fluid_slope = fluid_bulk_modulus_partials(
        max(p, 1.0), bulk_modulus, air_fraction, polytropic_index, atmospheric_pressure
    )
    if p < 1.0:
        fluid_slope = 0.0
    modulus = laws.series_bulk_modulus(fluid, wall_bulk_modulus)
    ratio = modulus / fluid
    return value, ratio * ratio * fluid_slope * floor_over + modulus * floor_slope


# --- actuators --------------------------------------------------------------------------------------------------------
@_law
def chamber_volumes_partials(
    x: float, stroke: float, area_a: float, area_b: float, volume_a0: float, volume_b0: float
) -> tuple[float, float, float, float]:
    """:func:`~.laws.chamber_volumes` and their slopes in x: (V_A, V_B, A_A, −A_B) [m^3], [m^2].

    Args:
        x: Rod extension [m].
        stroke: Full stroke S [m].
        area_a: A_A [m^2].
        area_b: A_B [m^2].
        volume_a0: Cap-side volume at x = 0 [m^3].
        volume_b0: Rod-side volume at x = S [m^3].
    """
    va, vb = laws.chamber_volumes(x, stroke, area_a, area_b, volume_a0, volume_b0)
    return va, vb, area_a, -area_b


@_law
def cylinder_friction_partials(
    v: float, p_a: float, p_b: float, area_a: float, area_b: float, seal: SealFriction
) -> tuple[float, float, float, float]:
    """:func:`~.laws.cylinder_friction` F and its partials (∂F/∂v, ∂F/∂p_A, ∂F/∂p_B) [N], [N.s/m], [m^2], [m^2].

    F = S(v)·tanh(v/v_ε) + b·v with S = F_c + L + (F_s − F_c)·e^(−(v/v_s)²) and the seal
    loading L = c_p·(p_A·A_A + p_B·A_B) (F_s − F_c does not depend on it):
    ∂F/∂v = S·(1 − tanh²)/v_ε − 2·(v/v_s²)·(F_s − F_c)·e^(−(v/v_s)²)·tanh + b,
    ∂F/∂p_A = c_p·A_A·tanh, ∂F/∂p_B = c_p·A_B·tanh. Smooth (C^∞).

    Args:
        v: Rod velocity [m/s].
        p_a: Pressure in chamber A [Pa].
        p_b: Pressure in chamber B [Pa].
        area_a: A_A [m^2].
        area_b: A_B [m^2].
        seal: The friction constants (:class:`~.laws.SealFriction`).
    """
    value = laws.cylinder_friction(v, p_a, p_b, area_a, area_b, seal)
    loading = seal.pressure_friction * (p_a * area_a + p_b * area_b)
    r = v / seal.stribeck_velocity
    decay = math.exp(-(r * r))
    stribeck = seal.coulomb + loading + (seal.static - seal.coulomb) * decay
    th = math.tanh(v / seal.smoothing)
    d_v = (
        stribeck * (1.0 - th * th) / seal.smoothing
        - 2.0 * r / seal.stribeck_velocity * (seal.static - seal.coulomb) * decay * th
        + seal.viscous
    )
    return value, d_v, seal.pressure_friction * area_a * th, seal.pressure_friction * area_b * th


@_law
def end_stop_partials(
    x: float, v: float, stroke: float, stiffness: float, damping: float
) -> tuple[float, float, float]:
    """:func:`~.laws.end_stop`'s force F and its partials (∂F/∂x, ∂F/∂v) [N], [N/m], [N.s/m].

    In contact (x < 0 or x > S, penetration δ, its rate δ̇) and pushing
    (k·δ·(1 + λ·δ̇) > 0): ∂F/∂x = −k·(1 + λ·δ̇), ∂F/∂v = −k·λ·δ at both ends. Otherwise
    0: the contact is C⁰ at x = 0, x = S (where the law has no contact, so the slope is
    the one from inside the stroke) and where the Hunt–Crossley force would pull
    (``max(·, 0)``: the released side, also where it is exactly 0).

    Args:
        x: Rod extension [m].
        v: Rod velocity [m/s].
        stroke: Full stroke S [m].
        stiffness: Contact stiffness k [N/m].
        damping: Hunt–Crossley damping factor λ [s/m].
    """
    force = laws.end_stop(x, v, stroke, stiffness, damping)[0]
    if x < 0.0:
        delta, delta_dot = -x, -v
    elif x > stroke:
        delta, delta_dot = x - stroke, v
    else:
        return force, 0.0, 0.0
    if force == 0.0:
        return force, 0.0, 0.0
    return force, -stiffness * (1.0 + damping * delta_dot), -stiffness * damping * delta


@_law
def motor_friction_partials(omega: float, coulomb: float, viscous: float, smoothing: float) -> tuple[float, float]:
    """:func:`~.laws.motor_friction` T and dT/dω = T_c·(1 − tanh²(ω/ω_ε))/ω_ε + b [N.m], [N.m.s/rad].

    Args:
        omega: Motor speed [rad/s].
        coulomb: T_c [N.m].
        viscous: b [N.m.s/rad].
        smoothing: ω_ε [rad/s], > 0.
    """
    th = math.tanh(omega / smoothing)
    return laws.motor_friction(omega, coulomb, viscous, smoothing), coulomb * (1.0 - th * th) / smoothing + viscous


# --- supply -----------------------------------------------------------------------------------------------------------
@_law
def pump_flow_partials(
    p_supply: float, max_flow: float, compensator_pressure: float, compensator_band: float, pressure_rounding: float
) -> tuple[float, float]:
    """:func:`~.laws.pump_flow` and dQ/dp [m^3/s], [m^3/(s.Pa)]: −(Q_max/band)·(r'(z) − r'(z − 1)), C¹.

    r' is :func:`~.laws.smooth_ramp_derivative` with the rounding over the band, z = (p_c − p)/band.

    Args:
        p_supply: Supply pressure [Pa].
        max_flow: Q_max [m^3/s].
        compensator_pressure: p_c [Pa].
        compensator_band: Band of the destroking [Pa], > 0.
        pressure_rounding: Rounding of the corners [Pa], > 0.
    """
    value = laws.pump_flow(p_supply, max_flow, compensator_pressure, compensator_band, pressure_rounding)
    z = (compensator_pressure - p_supply) / compensator_band
    w = pressure_rounding / compensator_band
    slope = laws.smooth_ramp_derivative(z, w) - laws.smooth_ramp_derivative(z - 1.0, w)
    return value, -max_flow * slope / compensator_band


@_law
def relief_flow_partials(
    p_supply: float, relief_pressure: float, relief_conductance: float, pressure_rounding: float
) -> tuple[float, float]:
    """:func:`~.laws.relief_flow` and dQ/dp = G·r'(p − p_crack) [m^3/s], [m^3/(s.Pa)] (C¹).

    Args:
        p_supply: Supply pressure [Pa].
        relief_pressure: Cracking pressure [Pa].
        relief_conductance: G [m^3/(s.Pa)].
        pressure_rounding: Rounding of the corner [Pa], > 0.
    """
    value = laws.relief_flow(p_supply, relief_pressure, relief_conductance, pressure_rounding)
    return value, relief_conductance * laws.smooth_ramp_derivative(p_supply - relief_pressure, pressure_rounding)


@_law
def smooth_max_partials(a: float, b: float, width: float) -> tuple[float, float, float]:
    """:func:`~.laws.smooth_max` and its partials (value, ∂/∂a, ∂/∂b): the logistic weights of a and b (C^∞).

    Args:
        a: First value [any unit].
        b: Second value [same unit].
        width: Smoothing width [same unit], > 0.
    """
    value = laws.smooth_max(a, b, width)
    e = math.exp(-abs(a - b) / width)
    high, low = 1.0 / (1.0 + e), e / (1.0 + e)
    if a > b:
        return value, high, low
    return value, low, high


@_law
def load_sensing_port_pressure_partials(
    u: float, p_a: float, p_b: float, p_tank: float, sensing_width: float
) -> tuple[float, float, float, float]:
    """:func:`~.laws.load_sensing_port_pressure` and its partials (value, ∂/∂u, ∂/∂p_A, ∂/∂p_B) (C¹).

    Args:
        u: Spool position [-].
        p_a: Pressure at A [Pa].
        p_b: Pressure at B [Pa].
        p_tank: Pressure at T [Pa].
        sensing_width: Switching travel [-], > 0.
    """
    value = laws.load_sensing_port_pressure(u, p_a, p_b, p_tank, sensing_width)
    za, zb = u / sensing_width, -u / sensing_width
    w_a = laws.smooth_unit_saturation(za, 0.5)
    w_b = laws.smooth_unit_saturation(zb, 0.5)
    s_a = laws.smooth_ramp_derivative(za, 0.5) - laws.smooth_ramp_derivative(za - 1.0, 0.5)
    s_b = laws.smooth_ramp_derivative(zb, 0.5) - laws.smooth_ramp_derivative(zb - 1.0, 0.5)
    d_u = (s_a * (p_a - p_tank) - s_b * (p_b - p_tank)) / sensing_width
    return value, d_u, w_a, w_b


@_law
def load_sensing_displacement_rate_partials(
    displacement: float,
    p_supply: float,
    p_load: float,
    margin: float,
    compensator_pressure: float,
    compensator_band: float,
    pressure_rounding: float,
    time_constant: float,
) -> tuple[float, float, float, float]:
    """:func:`~.laws.load_sensing_displacement_rate` and (value, ∂/∂ε, ∂/∂p_S, ∂/∂p_LS) [1/s], [1/(s.Pa)] (C¹).

    The target (:func:`~.laws.load_sensing_displacement_target`) is :func:`~.laws.pump_flow` of
    unit flow about the setting: its slope in p_S is :func:`pump_flow_partials`', in the setting
    the opposite; the setting's slope in p_LS is 1 − r'(d − p_c + w/2).

    Args:
        displacement: ε [-].
        p_supply: Pump pressure [Pa].
        p_load: Highest load pressure [Pa].
        margin: Δp_LS [Pa].
        compensator_pressure: p_c [Pa].
        compensator_band: Band [Pa], > 0.
        pressure_rounding: Rounding [Pa], > 0.
        time_constant: τ [s], > 0.
    """
    value = laws.load_sensing_displacement_rate(
        displacement,
        p_supply,
        p_load,
        margin,
        compensator_pressure,
        compensator_band,
        pressure_rounding,
        time_constant,
    )
    setting = laws.load_sensing_setting(p_load, margin, compensator_pressure, pressure_rounding)
    _, target_p = pump_flow_partials(p_supply, 1.0, setting, compensator_band, pressure_rounding)
    corner = p_load + margin - compensator_pressure + 0.5 * pressure_rounding
    setting_load = 1.0 - laws.smooth_ramp_derivative(corner, pressure_rounding)
    return value, -1.0 / time_constant, target_p / time_constant, -target_p * setting_load / time_constant


@_law
def accumulator_compliance_partials(
    p: float, gas_volume: float, precharge_pressure: float, polytropic_index: float
) -> tuple[float, float]:
    """:func:`~.laws.accumulator_compliance` C and dC/dp = −C·(1 + 1/n)/p above precharge [m^3/Pa], [m^3/Pa^2].

    The compliance jumps from 0 to V0/(n·p0) at the precharge (C⁰ fails there): at and
    below it (the law's empty side) both are 0.

    Args:
        p: Absolute pressure [Pa].
        gas_volume: V0 [m^3].
        precharge_pressure: p0 [Pa].
        polytropic_index: n [-].
    """
    value = laws.accumulator_compliance(p, gas_volume, precharge_pressure, polytropic_index)
    if p <= precharge_pressure:
        return value, 0.0
    return value, -value * (1.0 + 1.0 / polytropic_index) / p

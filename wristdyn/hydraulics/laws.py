"""Each hydraulic element law, written once, as a scalar numba function.

Every function here takes floats (and, where a law has many constants, a NamedTuple of
floats: :class:`SealFriction`, :class:`FeedforwardPressures`, :class:`FeedforwardActuator`)
and returns a float or a tuple of floats: no arrays, no dataclasses, no allocation. They
are decorated with ``njit(cache=True)``, so

* the compiled engine (:mod:`wristdyn.sim.compiled`) calls them from its ``@njit`` code,
  where numba links and inlines them like its own code;
* the Python engine (:class:`wristdyn.sim.plant.Plant`) and the element dataclasses of
  :mod:`wristdyn.hydraulics` (which keep validation, units, defaults and sources and
  pass their fields here) call the same compiled functions from Python;
* with ``NUMBA_DISABLE_JIT=1`` they run as the plain Python they are written in.

All pressures are absolute [Pa], flows [m^3/s], volumes [m^3], forces [N] (torques
[N.m] for the motor). Where two engines used to compute a law in different
floating-point forms, the form kept is named in the function's docstring.

numba caches each compiled function keyed on its own source file: a cache of a
function that calls these laws must be invalidated when this file changes.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from .._cache import cached_njit

_law = cached_njit()
"""Scalar laws: compiled on first call for the argument types, cached on disk (wristdyn's numba cache)."""

SOLENOID_FOLLOW_GAIN = 20.0
"""A solenoid spool approaches its target at this many full strokes per switching time, rate-limited [-]."""

ISOTHERMAL_TOLERANCE = 1e-12
"""|n − 1| below which a gas is treated as isothermal (the logarithmic work formula) [-]."""


# --- smooth helpers ---------------------------------------------------------------------------------
@_law
def smooth_ramp(z: float, width: float) -> float:
    """C¹ ramp: 0 for z ≤ 0, z²/(2·width) on (0, width), z − width/2 beyond.

    The quadratic corner replaces the kink of max(z, 0) (a rounded valve edge or
    pressure corner); value and slope are continuous at 0 and at ``width``.

    Args:
        z: Argument [any unit].
        width: Rounding width [same unit as z], > 0.

    Returns:
        The ramp [same unit as z].
    """
    if z <= 0.0:
        return 0.0
    if z < width:
        return 0.5 * z * z / width
    return z - 0.5 * width


@_law
def smooth_ramp_derivative(z: float, width: float) -> float:
    """d/dz of :func:`smooth_ramp`: 0, z/width, then 1 [-].

    Args:
        z: Argument [any unit].
        width: Rounding width [same unit as z], > 0.
    """
    if z <= 0.0:
        return 0.0
    if z < width:
        return z / width
    return 1.0


@_law
def smooth_unit_saturation(z: float, width: float) -> float:
    """C¹ saturation of z onto [0, 1]: two :func:`smooth_ramp` corners, at 0 and at 1 [-].

    Args:
        z: Argument [-].
        width: Rounding width of both corners [-], > 0.
    """
    return smooth_ramp(z, width) - smooth_ramp(z - 1.0, width)


# --- orifices and valves ------------------------------------------------------------------------------
@_law
def orifice_flow(dp: float, conductance: float, dp_transition: float) -> float:
    """Regularised turbulent orifice flow Q = K·Δp / (Δp² + Δp_t²)^(1/4) [m^3/s].

    The turbulent law Q = K·sign(Δp)·√|Δp| (Bernoulli through a sharp-edged orifice,
    Merritt §3.2) with its infinite slope at Δp = 0 regularised: odd, C^∞, slope
    K/√Δp_t at zero, below the turbulent law everywhere and within 1 % of it for
    |Δp| ≥ 5·Δp_t. The fourth root is computed as ``sqrt(sqrt(·))`` (the compiled
    engine's form: within an ulp of ``(·)**0.25`` and about four times faster).

    Args:
        dp: Pressure drop across the orifice [Pa] (signed).
        conductance: K = Q_N / √Δp_N of the open orifice [m^3/(s.Pa^0.5)].
        dp_transition: Δp_t of the laminar-turbulent regularisation [Pa], > 0.
    """
    return conductance * dp / math.sqrt(math.sqrt(dp * dp + dp_transition * dp_transition))


@_law
def orifice_flow_derivative(dp: float, conductance: float, dp_transition: float) -> float:
    """dQ/dΔp of :func:`orifice_flow`: K·(Δp²/2 + Δp_t²)/(Δp² + Δp_t²)^(5/4) [m^3/(s.Pa)].

    Args:
        dp: Pressure drop across the orifice [Pa] (signed).
        conductance: K of the open orifice [m^3/(s.Pa^0.5)].
        dp_transition: Δp_t of the regularisation [Pa], > 0.
    """
    s = dp * dp + dp_transition * dp_transition
    return conductance * (0.5 * dp * dp + dp_transition * dp_transition) / s**1.25


@_law
def land_openings(u: float, lap: float, rounding: float) -> tuple[float, float]:
    """Normalised openings of the lands of a 4/3 spool at position u [-].

    The metering edge of the P→A and B→T lands opens at u = lap (overlap lap > 0,
    underlap lap < 0), that of P→B and A→T at u = −lap; each opening is a
    :func:`smooth_ramp` of the edge travel (the edge rounding), normalised so that
    it reaches 1 at |u| = 1. u is clipped to [−1, 1] (a NaN passes through).

    Args:
        u: Spool position [-] (normalised travel).
        lap: Overlap (> 0) or underlap (< 0) as a fraction of full travel [-], |lap| < 1.
        rounding: Rounding width of the land edges, a fraction of travel [-], > 0.

    Returns:
        (opening of P→A and B→T, opening of P→B and A→T) [-].
    """
    u = 1.0 if u > 1.0 else (-1.0 if u < -1.0 else u)
    full = smooth_ramp(1.0 - lap, rounding)
    return smooth_ramp(u - lap, rounding) / full, smooth_ramp(-u - lap, rounding) / full


@_law
def land_flows(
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
) -> tuple[float, float, float, float]:
    """Flows through the four lands of a 4/3 valve at spool u [m^3/s].

    Each land is a regularised orifice (:func:`orifice_flow`) of conductance
    K·opening (:func:`land_openings`) in parallel with a laminar null-leakage
    conductance G (the datasheet's P→T null leakage, ISO 10770-1). Positive flows go
    in the arrow's direction.

    Args:
        u: Spool position [-].
        p_supply: Pressure at P [Pa].
        p_tank: Pressure at T [Pa].
        p_a: Pressure at A [Pa].
        p_b: Pressure at B [Pa].
        conductance: K = Q_N/√Δp_N of one fully open land [m^3/(s.Pa^0.5)].
        leakage_conductance: G of one land at null [m^3/(s.Pa)].
        dp_transition: Δp_t of the orifice regularisation [Pa].
        lap: Overlap (> 0) or underlap (< 0) [-].
        rounding: Edge rounding [-].

    Returns:
        (P→A, A→T, P→B, B→T) [m^3/s].
    """
    pos, neg = land_openings(u, lap, rounding)
    k_pos, k_neg, g, t = conductance * pos, conductance * neg, leakage_conductance, dp_transition
    d_pa, d_at, d_pb, d_bt = p_supply - p_a, p_a - p_tank, p_supply - p_b, p_b - p_tank
    return (
        orifice_flow(d_pa, k_pos, t) + g * d_pa,
        orifice_flow(d_at, k_neg, t) + g * d_at,
        orifice_flow(d_pb, k_neg, t) + g * d_pb,
        orifice_flow(d_bt, k_pos, t) + g * d_bt,
    )


@_law
def command_for_opening(opening: float, lap: float, rounding: float) -> float:
    """The spool position u >= 0 whose P→A land opening is ``opening`` (inverse of :func:`land_openings`) [-].

    Inverts the rounded edge: r = opening·full is the :func:`smooth_ramp` value, so
    the edge travel is r + w/2 on the linear part and √(2·w·r) on the quadratic one.

    Args:
        opening: Normalised land opening [-], clipped to [0, 1].
        lap: Overlap (> 0) or underlap (< 0) [-].
        rounding: Edge rounding w [-], > 0.

    Returns:
        u in [lap, 1] (max(0, lap) for no opening: an underlapped spool is clipped at 0).
    """
    o = min(1.0, max(0.0, opening))
    r = o * smooth_ramp(1.0 - lap, rounding)
    w = rounding
    excess = r + 0.5 * w if r >= 0.5 * w else math.sqrt(2.0 * w * r)
    return min(1.0, max(0.0, lap + excess)) if o > 0.0 else max(0.0, lap)


@_law
def servo_spool_acceleration(
    u: float, u_dot: float, command: float, omega: float, damping: float, command_limit: float
) -> float:
    """ü of a servo valve's spool: second order, ü = ω²·(c − u) − 2·ζ·ω·u̇ with the command c saturated [1/s^2].

    The standard servo-valve model (Merritt §5.6; Jelali & Kroll §4.4): the spool
    follows its command with natural frequency ω and damping ζ; the command
    saturates at ±command_limit.

    Args:
        u: Spool position [-].
        u_dot: Spool velocity [1/s].
        command: Commanded position [-].
        omega: Natural angular frequency 2π·bandwidth [rad/s].
        damping: Damping ratio ζ [-].
        command_limit: Saturation of the command [-], > 0.
    """
    uc = max(-command_limit, min(command_limit, command))
    return omega * omega * (uc - u) - 2.0 * damping * omega * u_dot


@_law
def solenoid_target(command: float, threshold: float) -> float:
    """The spool position an on/off solenoid valve's command selects: +1, −1 or 0 [-].

    Args:
        command: Valve command [-].
        threshold: Command magnitude that energises a solenoid [-].
    """
    if command > threshold:
        return 1.0
    if command < -threshold:
        return -1.0
    return 0.0


@_law
def solenoid_spool_rate(u: float, command: float, threshold: float, switching_time: float) -> float:
    """u̇ of a solenoid valve's spool [1/s].

    The spool moves towards :func:`solenoid_target` at a constant rate 1/T (a full
    0 → ±1 stroke in the switching time T), slowing in the last 1/SOLENOID_FOLLOW_GAIN
    of the stroke: u̇ = clip((G/T)·(target − u), ±1/T) with G = SOLENOID_FOLLOW_GAIN.

    Args:
        u: Spool position [-].
        command: Valve command [-].
        threshold: Command magnitude that energises a solenoid [-].
        switching_time: Time of a full 0 → ±1 stroke [s], > 0.
    """
    rate = SOLENOID_FOLLOW_GAIN / switching_time * (solenoid_target(command, threshold) - u)
    limit = 1.0 / switching_time
    return max(-limit, min(limit, rate))


# --- fluid -------------------------------------------------------------------------------------------
@_law
def fluid_bulk_modulus(
    p: float, bulk_modulus: float, air_fraction: float, polytropic_index: float, atmospheric_pressure: float
) -> float:
    """Bulk modulus of an oil with entrained air at pressure p, without the vapour floor [Pa].

    The standard entrained-air model (Jelali & Kroll eq. 3.10): with free air fraction
    a at atmospheric pressure p_a and polytropic index n, r = a·(p_a/p)^(1/n) and
    β(p) = β_oil·(1 + r) / (1 + r·β_oil/(n·p)); β_oil without air.

    Args:
        p: Absolute pressure [Pa], > 0.
        bulk_modulus: β_oil of the gas-free fluid [Pa].
        air_fraction: Free air volume fraction at atmospheric pressure [-].
        polytropic_index: n of the air [-].
        atmospheric_pressure: p_a [Pa].
    """
    if air_fraction == 0.0:
        return bulk_modulus
    r = air_fraction * (atmospheric_pressure / p) ** (1.0 / polytropic_index)
    return bulk_modulus * (1.0 + r) / (1.0 + r * bulk_modulus / (polytropic_index * p))


@_law
def vapour_floor_factor(p: float, vapour_pressure: float, cavitation_width: float) -> float:
    """The smooth vapour-pressure floor 1 − exp(−(p − p_v)/width) for p > p_v, else 0 [-].

    Scaling the bulk modulus by it makes a chamber's pressure approach the vapour
    pressure p_v without crossing it (a lumped cavitation model).

    Args:
        p: Absolute pressure [Pa].
        vapour_pressure: p_v [Pa].
        cavitation_width: Width of the floor [Pa], > 0.
    """
    z = (p - vapour_pressure) / cavitation_width
    return -math.expm1(-z) if z > 0.0 else 0.0


@_law
def series_bulk_modulus(fluid_bulk_modulus: float, wall_bulk_modulus: float) -> float:
    """Bulk modulus of fluid in a compliant container: 1/β = 1/β_fluid + 1/β_wall [Pa].

    The compliances of the fluid and of the hose/tube walls add (Merritt §2.5).

    Args:
        fluid_bulk_modulus: β_fluid [Pa].
        wall_bulk_modulus: β_wall of the container [Pa].
    """
    return 1.0 / (1.0 / fluid_bulk_modulus + 1.0 / wall_bulk_modulus)


@_law
def effective_bulk_modulus(
    p: float,
    bulk_modulus: float,
    air_fraction: float,
    polytropic_index: float,
    atmospheric_pressure: float,
    vapour_pressure: float,
    cavitation_width: float,
    wall_bulk_modulus: float,
) -> float:
    """β_eff of fluid in a compliant container, vapour floor included [Pa].

    :func:`series_bulk_modulus` of β_fluid(max(p, 1 Pa)) and β_wall, times
    :func:`vapour_floor_factor`.

    Args:
        p: Absolute pressure [Pa].
        bulk_modulus: β_oil [Pa].
        air_fraction: Free air fraction at atmospheric pressure [-].
        polytropic_index: n of the air [-].
        atmospheric_pressure: [Pa].
        vapour_pressure: p_v [Pa].
        cavitation_width: Width of the floor [Pa].
        wall_bulk_modulus: β_wall of the container [Pa].
    """
    fluid = fluid_bulk_modulus(max(p, 1.0), bulk_modulus, air_fraction, polytropic_index, atmospheric_pressure)
    return series_bulk_modulus(fluid, wall_bulk_modulus) * vapour_floor_factor(p, vapour_pressure, cavitation_width)


@_law
def rate_factor(
    p: float,
    vapour_pressure: float,
    cavitation_width: float,
    series_modulus: float,
    wall_bulk_modulus: float,
    bulk_modulus: float,
    air_fraction: float,
    polytropic_index: float,
    atmospheric_pressure: float,
) -> float:
    """β_eff(p)/(p − p_v) of a chamber, so that d ln(p − p_v)/dt = factor·Q_net/V [1].

    :func:`effective_bulk_modulus` over the gauge pressure above the vapour floor,
    in a form that stays finite down to p = p_v: with u = (p − p_v)/width,
    (1 − e^(−u))/(u·width), its series 1 − u/2 below u = 1e-9, and 1/(u·width) above
    u = 40, where expm1(−u) is exactly −1 in double precision (the compiled engine's
    shortcut: the same numbers, one call fewer). Without free air the fluid's modulus
    is constant and the precomputed series modulus of fluid and wall is used.

    Args:
        p: Absolute pressure [Pa].
        vapour_pressure: p_v [Pa].
        cavitation_width: Width of the floor [Pa], > 0.
        series_modulus: :func:`series_bulk_modulus` of β_oil and β_wall [Pa] (used without free air).
        wall_bulk_modulus: β_wall [Pa].
        bulk_modulus: β_oil [Pa].
        air_fraction: Free air fraction at atmospheric pressure [-].
        polytropic_index: n of the air [-].
        atmospheric_pressure: [Pa].
    """
    width = cavitation_width
    u = (p - vapour_pressure) / width
    if u > 40.0:
        floor_over = (1.0 / u) / width
    elif u > 1e-9:
        floor_over = (-math.expm1(-u) / u) / width
    else:
        floor_over = (1.0 - 0.5 * u) / width
    if air_fraction == 0.0:
        return series_modulus * floor_over
    fluid = fluid_bulk_modulus(max(p, 1.0), bulk_modulus, air_fraction, polytropic_index, atmospheric_pressure)
    return series_bulk_modulus(fluid, wall_bulk_modulus) * floor_over


# --- actuators ----------------------------------------------------------------------------------------
@_law
def chamber_volumes(
    x: float, stroke: float, area_a: float, area_b: float, volume_a0: float, volume_b0: float
) -> tuple[float, float]:
    """Oil volumes (V_A, V_B) of a single-rod cylinder at extension x [m^3].

    V_A = V_A0 + A_A·x, V_B = V_B0 + A_B·(S − x), with V_A0, V_B0 the dead and hose
    volumes at x = 0 and x = S.

    Args:
        x: Rod extension [m].
        stroke: Full stroke S [m].
        area_a: Cap-side area A_A [m^2].
        area_b: Annulus area A_B [m^2].
        volume_a0: Cap-side volume at x = 0, hoses included [m^3].
        volume_b0: Rod-side volume at x = S, hoses included [m^3].
    """
    return volume_a0 + area_a * x, volume_b0 + area_b * (stroke - x)


class SealFriction(NamedTuple):
    """The seal-friction constants of a cylinder (:func:`cylinder_friction`).

    Attributes:
        coulomb: Kinetic friction F_c [N].
        static: Breakaway friction F_s [N].
        stribeck_velocity: v_s [m/s], > 0.
        viscous: b [N.s/m].
        smoothing: v_ε of the tanh [m/s], > 0.
        pressure_friction: Extra friction per newton of p_A·A_A + p_B·A_B [-].
    """

    coulomb: float
    static: float
    stribeck_velocity: float
    viscous: float
    smoothing: float
    pressure_friction: float


@_law
def cylinder_friction(v: float, p_a: float, p_b: float, area_a: float, area_b: float, seal: SealFriction) -> float:
    """Seal friction of a cylinder opposing the rod velocity [N] (positive for v > 0).

    Coulomb + Stribeck + viscous (Armstrong-Hélouvry; Jelali & Kroll §4.6) with a
    pressure-dependent seal loading, smoothed through zero speed by tanh:
    F = (F_c + (F_s − F_c)·exp(−(v/v_s)²))·tanh(v/v_ε) + b·v, where F_c and F_s both
    grow by pressure_friction·(p_A·A_A + p_B·A_B).

    Args:
        v: Rod velocity [m/s].
        p_a: Pressure in chamber A [Pa].
        p_b: Pressure in chamber B [Pa].
        area_a: A_A [m^2].
        area_b: A_B [m^2].
        seal: The friction constants (F_c [N], F_s [N], v_s [m/s], b [N.s/m], v_ε [m/s], pressure_friction [-]).
    """
    loading = seal.pressure_friction * (p_a * area_a + p_b * area_b)
    fc = seal.coulomb + loading
    fs = seal.static + loading
    r = v / seal.stribeck_velocity
    stribeck = fc + (fs - fc) * math.exp(-(r * r))
    return stribeck * math.tanh(v / seal.smoothing) + seal.viscous * v


@_law
def end_stop(x: float, v: float, stroke: float, stiffness: float, damping: float) -> tuple[float, float, float]:
    """End-stop contact of a cylinder at both ends of its stroke: force, spring energy, dissipated power.

    Hunt–Crossley contact (Hunt & Crossley 1975): with penetration δ past 0 or S,
    the stop pushes with max(k·δ·(1 + λ·δ̇), 0) — it never pulls, so it only
    dissipates energy.

    Args:
        x: Rod extension [m].
        v: Rod velocity [m/s].
        stroke: Full stroke S [m].
        stiffness: Contact stiffness k [N/m].
        damping: Hunt–Crossley damping factor λ [s/m].

    Returns:
        (force along +x [N] (positive pushes the rod out), spring energy ½·k·δ² [J],
        dissipated power [W] >= 0).
    """
    if x < 0.0:
        delta, delta_dot, sign = -x, -v, 1.0
    elif x > stroke:
        delta, delta_dot, sign = x - stroke, v, -1.0
    else:
        return 0.0, 0.0, 0.0
    spring = stiffness * delta
    total = max(spring * (1.0 + damping * delta_dot), 0.0)
    return sign * total, 0.5 * stiffness * delta * delta, (total - spring) * delta_dot


@_law
def motor_friction(omega: float, coulomb: float, viscous: float, smoothing: float) -> float:
    """Friction torque of a rotary motor opposing its speed: T_c·tanh(ω/ω_ε) + b·ω [N.m].

    Args:
        omega: Motor speed [rad/s].
        coulomb: T_c [N.m].
        viscous: b [N.m.s/rad].
        smoothing: ω_ε [rad/s], > 0.
    """
    return coulomb * math.tanh(omega / smoothing) + viscous * omega


class FeedforwardPressures(NamedTuple):
    """The circuit pressures the feedforward inverse works between (:func:`feedforward_command`).

    Attributes:
        supply: Supply pressure p_S [Pa].
        tank: Tank pressure p_T [Pa].
        atmospheric: Ambient pressure p_atm [Pa].
        vapour: Vapour pressure p_v [Pa].
    """

    supply: float
    tank: float
    atmospheric: float
    vapour: float


class FeedforwardActuator(NamedTuple):
    """One valve and its actuator as the feedforward inverse sees them (:func:`feedforward_command`).

    Attributes:
        conductance: K of one fully open land [m^3/(s.Pa^0.5)].
        area_a: A_A [m^2] (the motor's D_m [m^3/rad]).
        area_b: A_B [m^2] (D_m [m^3/rad]).
        rod_area: A_rod on which the ambient pressure pushes [m^2] (0 for the motor).
        lap: Spool lap [-].
        rounding: Edge rounding [-].
    """

    conductance: float
    area_a: float
    area_b: float
    rod_area: float
    lap: float
    rounding: float


@_law
def feedforward_command(
    force: float, velocity: float, pressures: FeedforwardPressures, actuator: FeedforwardActuator
) -> float:
    """Steady-state valve command that gives an actuator force at a speed [-] (in [−1, 1]).

    Inverts the critical-centre meter-in/meter-out statics of a valve and an actuator
    (Merritt §5.3). In the frame of the motion (meter-in area a_in, meter-out area
    a_out), Q_in = a_in·|v| enters through one land and Q_out = a_out·|v| leaves
    through the other at the same opening o, p_in = p_S − (Q_in/(K·o))²,
    p_out = p_T + (Q_out/(K·o))², and p_in·a_in − p_out·a_out = ±(F + p_atm·A_rod)
    gives o. If that would pull p_in below the vapour pressure (an overrunning load),
    the meter-in side cavitates and the meter-out land alone sets the speed:
    p_in = p_v and o follows from it. The opening is mapped to a spool position by
    :func:`command_for_opening`. For the motor pass (D_m, D_m, 0) as the areas.

    Args:
        force: Required actuator force [N] (torque [N.m] for the motor).
        velocity: Actuator speed [m/s] ([rad/s]).
        pressures: p_S, p_T, p_atm, p_v [Pa].
        actuator: The land conductance K [m^3/(s.Pa^0.5)], the areas A_A, A_B, A_rod [m^2]
            (D_m, D_m [m^3/rad], 0 for the motor), the lap and edge rounding [-].

    Returns:
        Spool command [-]; ±1 where the force is unreachable, 0 at rest.
    """
    p_supply, p_tank, atmospheric_pressure, vapour_pressure = pressures
    conductance, area_a, area_b, rod_area, lap, rounding = actuator
    if velocity == 0.0:
        return 0.0
    k = conductance
    sign = 1.0 if velocity > 0.0 else -1.0
    if sign > 0.0:
        a_in, a_out = area_a, area_b
    else:
        a_in, a_out = area_b, area_a
    f_in = sign * (force + atmospheric_pressure * rod_area)  # force the pressures must make: p_in·a_in − p_out·a_out
    speed = abs(velocity)
    q_in, q_out = a_in * speed, a_out * speed
    margin = p_supply * a_in - p_tank * a_out - f_in
    if margin <= 0.0:
        return sign
    opening = math.sqrt((q_in * q_in * a_in + q_out * q_out * a_out) / (k * k * margin))
    drop = q_in / (k * opening)
    p_in = p_supply - drop * drop
    if p_in < vapour_pressure:  # overrunning: the meter-in side cavitates, the meter-out land controls
        p_out = (vapour_pressure * a_in - f_in) / a_out
        if p_out <= p_tank:
            return sign
        opening = q_out / (k * math.sqrt(p_out - p_tank))
    if opening >= 1.0:
        return sign
    return sign * command_for_opening(opening, lap, rounding)


# --- supply -----------------------------------------------------------------------------------------
@_law
def pump_flow(
    p_supply: float, max_flow: float, compensator_pressure: float, compensator_band: float, pressure_rounding: float
) -> float:
    """Delivery of a pressure-compensated pump [m^3/s].

    Full flow below p_c − band, none above the compensator setting p_c, linear in
    between (the static characteristic of a compensated axial piston pump), with
    C¹-rounded corners: Q = Q_max·sat((p_c − p)/band).

    Args:
        p_supply: Supply pressure [Pa].
        max_flow: Q_max at full displacement [m^3/s].
        compensator_pressure: p_c, fully destroked [Pa].
        compensator_band: Pressure band of the destroking [Pa], > 0.
        pressure_rounding: Rounding of the corners [Pa], > 0.
    """
    z = (compensator_pressure - p_supply) / compensator_band
    return max_flow * smooth_unit_saturation(z, pressure_rounding / compensator_band)


@_law
def relief_flow(p_supply: float, relief_pressure: float, relief_conductance: float, pressure_rounding: float) -> float:
    """Flow of a direct relief valve to tank: G·(p − p_crack), C¹-rounded at cracking [m^3/s].

    Args:
        p_supply: Supply pressure [Pa].
        relief_pressure: Cracking pressure [Pa].
        relief_conductance: Flow per Pa above cracking [m^3/(s.Pa)].
        pressure_rounding: Rounding of the corner [Pa], > 0.
    """
    return relief_conductance * smooth_ramp(p_supply - relief_pressure, pressure_rounding)


# --- load-sensing pump -----------------------------------------------------------------------------
@_law
def smooth_max(a: float, b: float, width: float) -> float:
    """C^∞ maximum of two values: the log-sum-exp width·ln(e^(a/width) + e^(b/width)) [unit of a].

    It exceeds max(a, b) by width·ln(1 + e^(−|a − b|/width)), at most width·ln 2 (at a = b),
    and is associative: ``smooth_max(smooth_max(a, b), c)`` is the log-sum-exp of the three,
    so a maximum over many values is taken pairwise without an array.

    Args:
        a: First value [any unit].
        b: Second value [same unit].
        width: Smoothing width [same unit], > 0.
    """
    m = a if a > b else b
    return m + width * math.log1p(math.exp(-abs(a - b) / width))


@_law
def load_sensing_port_pressure(u: float, p_a: float, p_b: float, p_tank: float, sensing_width: float) -> float:
    """The pressure a 4/3 valve's load-sensing (LS) port passes on: that of the working port its spool feeds [Pa].

    p_T + w(u)·(p_A − p_T) + w(−u)·(p_B − p_T), with w(u) = sat(u/width) a C¹ unit
    saturation (:func:`smooth_unit_saturation`, corner rounding ½): in its centre band the
    valve's LS port is vented to tank (an LS directional valve's LS gallery), at u ≥ width
    it reads port A (P→A open), at u ≤ −width port B.

    Args:
        u: Spool position [-].
        p_a: Pressure at A [Pa].
        p_b: Pressure at B [Pa].
        p_tank: Pressure at T [Pa].
        sensing_width: Spool travel over which the LS port switches from tank to the fed port [-], > 0.
    """
    w_a = smooth_unit_saturation(u / sensing_width, 0.5)
    w_b = smooth_unit_saturation(-u / sensing_width, 0.5)
    return p_tank + w_a * (p_a - p_tank) + w_b * (p_b - p_tank)


@_law
def load_sensing_setting(p_load: float, margin: float, compensator_pressure: float, pressure_rounding: float) -> float:
    """The pressure a load-sensing pump regulates to: p_LS + Δp_LS, limited by the pressure compensator [Pa].

    min(p_LS + Δp, p_c) with a C¹ corner of the rounding's width below p_c:
    d − r(d − p_c + w/2) with d = p_LS + Δp and r the :func:`smooth_ramp` of width w, so that it
    is exactly d up to p_c − w/2 and exactly p_c from p_c + w/2 on.

    Args:
        p_load: The highest load pressure p_LS [Pa].
        margin: The LS margin Δp_LS [Pa].
        compensator_pressure: The pressure cut-off p_c [Pa].
        pressure_rounding: Rounding of the corner [Pa], > 0.
    """
    demand = p_load + margin
    return demand - smooth_ramp(demand - compensator_pressure + 0.5 * pressure_rounding, pressure_rounding)


@_law
def load_sensing_displacement_target(
    p_supply: float,
    p_load: float,
    margin: float,
    compensator_pressure: float,
    compensator_band: float,
    pressure_rounding: float,
) -> float:
    """The displacement fraction a load-sensing pump's compensator asks for at rest [-] in [0, 1].

    The compensator's static characteristic (:func:`pump_flow` with unit flow) about the LS
    setting (:func:`load_sensing_setting`): full displacement below setting − band, none at
    the setting, C¹-rounded corners.

    Args:
        p_supply: Pump (supply) pressure [Pa].
        p_load: The highest load pressure p_LS [Pa].
        margin: The LS margin Δp_LS [Pa].
        compensator_pressure: The pressure cut-off p_c [Pa].
        compensator_band: Pressure band of the destroking [Pa], > 0.
        pressure_rounding: Rounding of the corners [Pa], > 0.
    """
    setting = load_sensing_setting(p_load, margin, compensator_pressure, pressure_rounding)
    return pump_flow(p_supply, 1.0, setting, compensator_band, pressure_rounding)


@_law
def load_sensing_displacement_rate(
    displacement: float,
    p_supply: float,
    p_load: float,
    margin: float,
    compensator_pressure: float,
    compensator_band: float,
    pressure_rounding: float,
    time_constant: float,
) -> float:
    """dε/dt of a load-sensing pump's displacement fraction ε: a first-order lag to its target [1/s].

    The swash plate follows :func:`load_sensing_displacement_target` with the time constant τ
    of its control piston and LS compensator spool: dε/dt = (target − ε)/τ. The pump then
    delivers Q_max·ε.

    Args:
        displacement: ε [-] in [0, 1].
        p_supply: Pump (supply) pressure [Pa].
        p_load: The highest load pressure p_LS [Pa].
        margin: The LS margin Δp_LS [Pa].
        compensator_pressure: The pressure cut-off p_c [Pa].
        compensator_band: Pressure band of the destroking [Pa], > 0.
        pressure_rounding: Rounding of the corners [Pa], > 0.
        time_constant: τ [s], > 0.
    """
    target = load_sensing_displacement_target(
        p_supply, p_load, margin, compensator_pressure, compensator_band, pressure_rounding
    )
    return (target - displacement) / time_constant


@_law
def accumulator_oil_volume(p: float, gas_volume: float, precharge_pressure: float, polytropic_index: float) -> float:
    """Oil held by a gas-charged accumulator at pressure p [m^3].

    Polytropic gas p·V_gas^n = p0·V0^n: V_oil = V0·(1 − (p0/p)^(1/n)) above the
    precharge p0, else 0.

    Args:
        p: Absolute pressure [Pa].
        gas_volume: V0 at the precharge [m^3].
        precharge_pressure: p0 [Pa].
        polytropic_index: n of the gas [-].
    """
    if p <= precharge_pressure:
        return 0.0
    return gas_volume * (1.0 - (precharge_pressure / p) ** (1.0 / polytropic_index))


@_law
def accumulator_compliance(p: float, gas_volume: float, precharge_pressure: float, polytropic_index: float) -> float:
    """dV_oil/dp of :func:`accumulator_oil_volume`: V0·(p0/p)^(1/n)/(n·p) above precharge, else 0 [m^3/Pa].

    Args:
        p: Absolute pressure [Pa].
        gas_volume: V0 [m^3].
        precharge_pressure: p0 [Pa].
        polytropic_index: n [-].
    """
    if p <= precharge_pressure:
        return 0.0
    n = polytropic_index
    return gas_volume * (precharge_pressure / p) ** (1.0 / n) / (n * p)


@_law
def accumulator_gas_energy(
    p: float, gas_volume: float, precharge_pressure: float, polytropic_index: float, reference_pressure: float
) -> float:
    """∫ (p' − p_ref)·dV_oil from the precharge to p: the gas's stored energy above p_ref [J].

    With V_gas = V0 − V_oil and p·V_gas^n = p0·V0^n, ∫ p dV_oil = (p·V_gas − p0·V0)/(n − 1),
    or p0·V0·ln(V0/V_gas) for an isothermal gas (|n − 1| < ISOTHERMAL_TOLERANCE).

    Args:
        p: Absolute pressure [Pa].
        gas_volume: V0 [m^3].
        precharge_pressure: p0 [Pa].
        polytropic_index: n [-].
        reference_pressure: p_ref (ambient) [Pa].
    """
    if p <= precharge_pressure:
        return 0.0
    n, v0, p0 = polytropic_index, gas_volume, precharge_pressure
    v = accumulator_oil_volume(p, v0, p0, n)
    if abs(n - 1.0) < ISOTHERMAL_TOLERANCE:
        work = p0 * v0 * math.log(v0 / (v0 - v))
    else:
        work = (p * (v0 - v) - p0 * v0) / (n - 1.0)
    return work - reference_pressure * v

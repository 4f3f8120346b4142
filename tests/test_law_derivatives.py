"""The derivative laws (wristdyn.hydraulics.law_derivatives) against their laws and central finite differences.

Each ``<law>_partials`` must return exactly the law's value and partials that match a central
difference of the law (relative 1e-6) at seeded random points away from the law's kinks; at the
kinks, the one-sided derivative its docstring names. Runs compiled and, with ``NUMBA_DISABLE_JIT=1``
(``make nojit``), as plain Python.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest

from wristdyn.hydraulics import law_derivatives as d
from wristdyn.hydraulics import laws

pytestmark = pytest.mark.nojit

SEED = 20261222
RTOL = 1e-6
SAMPLES = 40


def _central(f: Callable[..., float], args: list[float], k: int, step: float) -> float:
    """Central difference of f in its argument k with the given step."""
    up, down = list(args), list(args)
    up[k] += step
    down[k] -= step
    return (f(*up) - f(*down)) / (2.0 * step)


def _close(analytic: float, numeric: float, scale: float = 0.0) -> bool:
    """|analytic − numeric| ≤ RTOL·max(|numeric|, scale)."""
    return abs(analytic - numeric) <= RTOL * max(abs(numeric), scale)


def _near_edge_corner(u: float, lap: float, rounding: float) -> bool:
    """Whether u is within 1 % of the rounding of a C¹ corner of a land edge (u = ±lap, ±(lap + rounding))."""
    corners = (lap, lap + rounding, -lap, -lap - rounding)
    return min(abs(u - corner) for corner in corners) < 1e-2 * rounding


def test_pressure_state_slope_is_the_exponential_below_the_cap() -> None:
    """The pressure is p_v + e^z, dp/dz = e^z (central differences); at and above the cap the slope is 0."""
    rng = np.random.default_rng(SEED)
    for _ in range(SAMPLES):
        z = rng.uniform(0.0, 19.0)
        p, slope = d.pressure_state_partials(z, 2e3, 20.0)
        assert p == 2e3 + math.exp(z)
        numeric = _central(lambda zz: d.pressure_state_partials(zz, 2e3, 20.0)[0], [z], 0, 1e-5)
        assert _close(slope, numeric)
    assert d.pressure_state_partials(20.0, 2e3, 20.0)[1] == 0.0
    assert d.pressure_state_partials(25.0, 2e3, 20.0) == (2e3 + math.exp(20.0), 0.0)


def test_land_openings_slopes_match_differences_and_vanish_past_full_travel() -> None:
    """do/du of both openings match central differences for laps −0.05…0.1, roundings 1e-3…0.05; 0 for |u| > 1."""
    rng = np.random.default_rng(SEED + 1)
    for _ in range(SAMPLES * 4):
        lap, rounding = rng.uniform(-0.05, 0.1), rng.uniform(1e-3, 0.05)
        u = rng.uniform(-0.99, 0.99)
        if _near_edge_corner(u, lap, rounding):
            continue
        pos, neg, d_pos, d_neg = d.land_openings_partials(u, lap, rounding)
        assert (pos, neg) == laws.land_openings(u, lap, rounding)
        step = 1e-4 * rounding
        for k, slope in enumerate((d_pos, d_neg)):
            numeric = _central(lambda uu, w, e, kk=k: laws.land_openings(uu, w, e)[kk], [u, lap, rounding], 0, step)
            assert _close(slope, numeric, 1.0), (u, lap, rounding, k, slope, numeric)
    assert d.land_openings_partials(1.2, 0.0, 1e-3)[2:] == (0.0, 0.0)
    assert d.land_openings_partials(-1.2, 0.0, 1e-3)[2:] == (0.0, 0.0)


def test_land_flow_partials_match_differences_in_spool_and_pressures() -> None:
    """∂Q_k/∂u and ∂Q_k/∂Δp_k of the four lands match central differences in u, p_S, p_A and p_B.

    Spools anywhere in (−0.98, 0.98) (closed, rounded and open lands; lapped and underlapped),
    pressures 1 kPa … 20 MPa (drops of both signs, through the orifice's transition).
    """
    rng = np.random.default_rng(SEED + 2)
    for _ in range(SAMPLES * 4):
        u = rng.uniform(-0.98, 0.98)
        ps, pt = rng.uniform(5e6, 2e7), rng.uniform(1e5, 5e5)
        pa, pb = rng.uniform(1e3, 2e7), rng.uniform(1e3, 2e7)
        constants = [rng.uniform(1e-8, 3e-7), rng.uniform(0.0, 1e-12), rng.uniform(1e4, 1e5)]
        constants += [rng.uniform(-0.05, 0.1), rng.uniform(1e-3, 0.05)]
        if _near_edge_corner(u, constants[3], constants[4]):
            continue
        args = [u, ps, pt, pa, pb, *constants]
        got = d.land_flows_partials(*args)
        flows = laws.land_flows(*args)
        assert got[:4] == flows
        scale = max(abs(q) for q in flows)
        for k in range(4):

            def flow(*a: float, kk: int = k) -> float:
                return laws.land_flows(*a)[kk]

            assert _close(got[4 + k], _central(flow, args, 0, 1e-4 * constants[4]), scale)
        g_pa, g_at, g_pb, g_bt = got[8:]
        expected = {  # (land, pressure argument): ∂Q/∂p by the chain rule
            (0, 1): g_pa,
            (0, 3): -g_pa,
            (1, 3): g_at,
            (2, 1): g_pb,
            (2, 4): -g_pb,
            (3, 4): g_bt,
        }
        for (k, arg), slope in expected.items():

            def flow(*a: float, kk: int = k) -> float:
                return laws.land_flows(*a)[kk]

            numeric = _central(flow, args, arg, 1e-5 * constants[2])
            assert _close(slope, numeric, 1e-3 * scale / constants[2]), (k, arg, slope, numeric)


def test_servo_spool_partials_are_its_linear_gains_inside_the_command_limit() -> None:
    """∂ü/∂u = −ω², ∂ü/∂u̇ = −2ζω, ∂ü/∂c = ω² inside ±limit and 0 beyond it, as central differences give."""
    rng = np.random.default_rng(SEED + 3)
    for _ in range(SAMPLES):
        omega, zeta, limit = rng.uniform(100.0, 1000.0), rng.uniform(0.3, 1.0), rng.uniform(0.5, 1.0)
        command = rng.uniform(-1.5, 1.5) * limit
        if abs(abs(command) - limit) < 1e-3:
            continue
        args = [rng.uniform(-1.0, 1.0), rng.uniform(-50.0, 50.0), command, omega, zeta, limit]
        got = d.servo_spool_acceleration_partials(*args)
        assert got[0] == laws.servo_spool_acceleration(*args)
        for k, step in ((0, 1e-5), (1, 1e-3), (2, 1e-5)):
            numeric = _central(laws.servo_spool_acceleration, args, k, step)
            assert _close(got[1 + k], numeric, omega * omega * 1e-6)
        assert got[3] == (omega * omega if abs(command) < limit else 0.0)


def test_solenoid_spool_partials_follow_the_rate_limit() -> None:
    """∂u̇/∂u = −G/T in the approach band (|target − u| < 1/G), 0 where the rate is limited; ∂u̇/∂cmd = 0."""
    rng = np.random.default_rng(SEED + 4)
    band = 1.0 / laws.SOLENOID_FOLLOW_GAIN
    seen = {True: 0, False: 0}
    for _ in range(SAMPLES * 2):
        threshold, switching_time = rng.uniform(0.1, 0.5), rng.uniform(0.01, 0.06)
        command = rng.choice([-1.0, 0.0, 1.0]) * rng.uniform(threshold + 0.01, 1.0)
        target = laws.solenoid_target(command, threshold)
        u = target + rng.uniform(-3.0, 3.0) * band
        if abs(abs(u - target) - band) < 1e-4:
            continue
        args = [u, command, threshold, switching_time]
        value, d_u, d_cmd = d.solenoid_spool_rate_partials(*args)
        assert value == laws.solenoid_spool_rate(*args)
        assert _close(d_u, _central(laws.solenoid_spool_rate, args, 0, 1e-6), 1.0 / switching_time)
        assert d_cmd == 0.0 == _central(laws.solenoid_spool_rate, args, 1, 1e-6)
        seen[abs(u - target) < band] += 1
    assert min(seen.values()) > 5  # both the approach band and the rate limit were sampled


def test_fluid_modulus_and_rate_factor_slopes_with_and_without_air() -> None:
    """dβ_fluid/dp and dR/dp match central differences, air 0…10 %, 1 kPa…20 MPa (every vapour-floor branch)."""
    rng = np.random.default_rng(SEED + 5)
    for k in range(SAMPLES * 2):
        air = 0.0 if k % 3 == 0 else rng.uniform(1e-4, 0.1)
        n_air, p_atm, bulk, wall = rng.uniform(1.0, 1.4), 101325.0, rng.uniform(1e9, 2e9), rng.uniform(1e9, 3e9)
        p_v, width = rng.uniform(1e3, 1e4), rng.uniform(5e3, 2e4)
        gauge = 10.0 ** rng.uniform(1.0, 7.3)  # p − p_v: u from 5e-4 (series branch) to > 40
        p = p_v + gauge
        fluid, fluid_p = d.fluid_bulk_modulus_partials(p, bulk, air, n_air, p_atm)
        assert fluid == laws.fluid_bulk_modulus(p, bulk, air, n_air, p_atm)
        numeric = _central(laws.fluid_bulk_modulus, [p, bulk, air, n_air, p_atm], 0, 1e-5 * p)
        assert _close(fluid_p, numeric, fluid / p)
        series = laws.series_bulk_modulus(bulk, wall)
        args = [p, p_v, width, series, wall, bulk, air, n_air, p_atm]
        value, slope = d.rate_factor_partials(*args)
        assert value == laws.rate_factor(*args)
        step = 1e-5 * min(gauge, width)
        assert _close(slope, _central(laws.rate_factor, args, 0, step)), (p, air, gauge / width)


def test_vapour_floor_slope_is_continuous_across_its_branches() -> None:
    """The slope of φ = (1 − e^(−u))/(u·w) meets itself at the branch limits u = 1e-9, 1e-2 and 40 (rel 1e-8)."""
    width = 1e4
    for limit in (1e-9, 1e-2, 40.0):
        below = d.vapour_floor_over_slope(limit * width * (1.0 - 1e-12), 0.0, width)
        above = d.vapour_floor_over_slope(limit * width * (1.0 + 1e-12), 0.0, width)
        assert abs(below - above) <= 1e-8 * abs(above), (limit, below, above)
    assert d.vapour_floor_over_slope(0.0, 0.0, width) == -0.5 / width**2


def test_volume_friction_and_stop_partials_match_differences() -> None:
    """Chamber volumes, seal friction (with pressure loading), motor friction and the end stop against differences.

    The end stop in contact at both ends, pushing and (where the damping would pull) released; and 0
    inside the stroke.
    """
    rng = np.random.default_rng(SEED + 6)
    stroke = 0.1
    volumes = [0.05, stroke, 1.2e-3, 9e-4, 3.9e-5, 3.9e-5]
    got = d.chamber_volumes_partials(*volumes)
    assert got[:2] == laws.chamber_volumes(*volumes)
    for k in range(2):
        numeric = _central(lambda *a, kk=k: laws.chamber_volumes(*a)[kk], volumes, 0, 1e-6)
        assert _close(got[2 + k], numeric)
    for _ in range(SAMPLES):
        seal = laws.SealFriction(
            rng.uniform(50.0, 200.0),
            rng.uniform(200.0, 300.0),
            rng.uniform(5e-3, 2e-2),
            rng.uniform(0.0, 2e3),
            rng.uniform(5e-4, 2e-3),
            rng.uniform(0.0, 1e-3),
        )
        v = rng.choice([-1.0, 1.0]) * 10.0 ** rng.uniform(-5.0, -1.0)
        pa, pb, area_a, area_b = rng.uniform(1e5, 2e7), rng.uniform(1e5, 2e7), 1.26e-3, 8.8e-4
        value, f_v, f_pa, f_pb = d.cylinder_friction_partials(v, pa, pb, area_a, area_b, seal)
        assert value == laws.cylinder_friction(v, pa, pb, area_a, area_b, seal)
        args = [v, pa, pb, area_a, area_b, seal]
        scale = seal.static / seal.smoothing
        assert _close(f_v, _central(laws.cylinder_friction, args, 0, 1e-5 * seal.smoothing), 1e-6 * scale)
        assert _close(f_pa, _central(laws.cylinder_friction, args, 1, 1e-2 * pa), 1e-9)
        assert _close(f_pb, _central(laws.cylinder_friction, args, 2, 1e-2 * pb), 1e-9)
        omega, coulomb, viscous, smoothing = v * 100.0, rng.uniform(0.1, 1.0), rng.uniform(0.0, 0.1), 1e-2
        t, t_w = d.motor_friction_partials(omega, coulomb, viscous, smoothing)
        assert t == laws.motor_friction(omega, coulomb, viscous, smoothing)
        numeric = _central(laws.motor_friction, [omega, coulomb, viscous, smoothing], 0, 1e-6)
        assert _close(t_w, numeric, 1e-6 * coulomb / smoothing)
    seen = {"push": 0, "released": 0}
    for _ in range(SAMPLES * 2):
        k_stop, lam = rng.uniform(1e7, 1e8), rng.uniform(5.0, 50.0)
        depth = 10.0 ** rng.uniform(-6.0, -3.0)
        x = -depth if rng.uniform() < 0.5 else stroke + depth
        v = rng.uniform(-0.3, 0.3)
        inward = -v if x < 0.0 else v  # δ̇
        if abs(1.0 + lam * inward) < 1e-3:
            continue
        args = [x, v, stroke, k_stop, lam]
        force, f_x, f_v = d.end_stop_partials(*args)
        assert force == laws.end_stop(*args)[0]
        scale = k_stop * (1.0 + lam * abs(v))
        assert _close(f_x, _central(lambda *a: laws.end_stop(*a)[0], args, 0, 1e-3 * depth), 1e-6 * scale)
        assert _close(f_v, _central(lambda *a: laws.end_stop(*a)[0], args, 1, 1e-6), 1e-6 * k_stop * lam * depth)
        seen["push" if force != 0.0 else "released"] += 1
    assert min(seen.values()) > 5
    assert d.end_stop_partials(0.05, 0.1, stroke, 5e7, 20.0) == (0.0, 0.0, 0.0)
    assert d.end_stop_partials(0.0, -0.1, stroke, 5e7, 20.0) == (0.0, 0.0, 0.0)  # the inside slope at the edge


def test_supply_partials_match_differences() -> None:
    """Pump flow across its compensator band and corners, relief flow across cracking, accumulator compliance."""
    rng = np.random.default_rng(SEED + 7)
    q_max, p_c, band, rounding = 6.7e-4, 1.61e7, 5e5, 2e4
    p_relief, g_relief, v0, p0, n_gas = 1.91e7, 3.3e-10, 1e-4, 9.1e6, rng.uniform(1.0, 1.4)
    corners = (p_c - band - rounding, p_c - band, p_c - rounding, p_c, p_relief, p_relief + rounding)
    for _ in range(SAMPLES * 2):
        p = rng.uniform(p_c - 2.0 * band, p_relief + 2.0 * rounding)
        if min(abs(p - corner) for corner in corners) < 0.1 * rounding:  # a C¹ corner: differences straddle it
            continue
        args = [p, q_max, p_c, band, rounding]
        q, slope = d.pump_flow_partials(*args)
        assert q == laws.pump_flow(*args)
        assert _close(slope, _central(laws.pump_flow, args, 0, 1e-3 * rounding), q_max / band)
        args = [p, p_relief, g_relief, rounding]
        q, slope = d.relief_flow_partials(*args)
        assert q == laws.relief_flow(*args)
        assert _close(slope, _central(laws.relief_flow, args, 0, 1e-3 * rounding), g_relief)
        p_acc = rng.uniform(0.5, 2.0) * p0
        if abs(p_acc - p0) < 1e-3 * p0:
            continue
        args = [p_acc, v0, p0, n_gas]
        compliance, slope = d.accumulator_compliance_partials(*args)
        assert compliance == laws.accumulator_compliance(*args)
        assert _close(slope, _central(laws.accumulator_compliance, args, 0, 1e-5 * p_acc))
    assert d.accumulator_compliance_partials(p0, v0, p0, n_gas) == (0.0, 0.0)  # the empty side at the precharge

"""The scalar element laws (wristdyn.hydraulics.laws) against hand calculations, and the dataclasses that wrap them.

Each law is checked at seeded random points against something computed another way:
a literal worked by hand, a defining relation solved the other way round (the gas law,
the inverse of the floor, the fourth power of the orifice law), a quadrature or an ODE
solution with a closed-form answer. Each derivative is checked against central finite
differences. The element dataclasses must return exactly what the law returns for
their fields. The file runs unchanged with ``NUMBA_DISABLE_JIT=1`` (plain Python).
"""

from __future__ import annotations

import dataclasses
import math
import os
import typing
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp
from scipy.optimize import brentq

from wristdyn.hydraulics import (
    ATMOSPHERIC_PRESSURE,
    Accumulator,
    Cylinder,
    Fluid,
    PumpSource,
    RotaryMotor,
    ServoValve,
    SolenoidValve,
    default_hydraulics,
    laws,
)

pytestmark = pytest.mark.nojit  # also run as plain Python by `make nojit` (NUMBA_DISABLE_JIT=1)

N = 30
"""Random draws per property test."""

JIT_DISABLED = os.environ.get("NUMBA_DISABLE_JIT", "0") not in ("", "0")


def log_uniform(rng: np.random.Generator, low: float, high: float, size: int = N) -> list[float]:
    """Values log-uniform in [low, high], as Python floats."""
    return [float(v) for v in np.exp(rng.uniform(math.log(low), math.log(high), size))]


def central_difference(f: Callable[[float], float], x: float, h: float) -> float:
    """(f(x + h) − f(x − h)) / (2·h)."""
    return (f(x + h) - f(x - h)) / (2.0 * h)


# --- smooth helpers -------------------------------------------------------------------------------
def test_smooth_ramp_is_the_integral_of_a_clipped_linear_slope(rng: np.random.Generator) -> None:
    """smooth_ramp(z, w) = ∫_0^z clip(t/w, 0, 1) dt (quadrature), and literals at z = w/2, w, 3w."""
    for w in log_uniform(rng, 1e-4, 1.0, 10):
        for z in rng.uniform(-2.0 * w, 4.0 * w, 8):
            z = float(z)
            expected = quad(lambda t, w=w: min(max(t / w, 0.0), 1.0), 0.0, max(z, 0.0), points=[w])[0]
            assert laws.smooth_ramp(z, w) == pytest.approx(expected, rel=1e-12, abs=1e-15 * w)
        assert laws.smooth_ramp(0.5 * w, w) == pytest.approx(w / 8.0, rel=1e-15)
        assert laws.smooth_ramp(w, w) == pytest.approx(w / 2.0, rel=1e-15)
        assert laws.smooth_ramp(3.0 * w, w) == pytest.approx(2.5 * w, rel=1e-15)
        assert laws.smooth_ramp(-w, w) == 0.0


def test_smooth_ramp_derivative_matches_central_differences(rng: np.random.Generator) -> None:
    """smooth_ramp_derivative equals central differences of smooth_ramp away from the corners."""
    for w in log_uniform(rng, 1e-3, 1.0, 10):
        h = 1e-6 * w
        for z in rng.uniform(-w, 3.0 * w, 10):
            z = float(z)
            if min(abs(z), abs(z - w)) < 10.0 * h:
                continue
            fd = central_difference(lambda s, w=w: laws.smooth_ramp(s, w), z, h)
            assert laws.smooth_ramp_derivative(z, w) == pytest.approx(fd, rel=1e-7, abs=1e-9)


def test_smooth_unit_saturation_region_by_region(rng: np.random.Generator) -> None:
    """smooth_unit_saturation is 0 below 0, z²/(2w) on (0, w), z − w/2 on [w, 1], 1 above 1 + w (w < 1/2)."""
    for w in log_uniform(rng, 1e-4, 0.4, 10):
        assert laws.smooth_unit_saturation(-0.3, w) == 0.0
        assert laws.smooth_unit_saturation(1.0 + w + 0.1, w) == pytest.approx(1.0, rel=1e-15)
        z = float(rng.uniform(0.0, w))
        assert laws.smooth_unit_saturation(z, w) == pytest.approx(z * z / (2.0 * w), rel=1e-13)
        z = float(rng.uniform(w, 1.0))
        assert laws.smooth_unit_saturation(z, w) == pytest.approx(z - w / 2.0, rel=1e-13)


# --- orifice and valve lands ---------------------------------------------------------------------
def test_orifice_flow_solves_its_quartic(rng: np.random.Generator) -> None:
    """The regularised orifice flow solves Q⁴·(Δp² + Δp_t²) = K⁴·Δp⁴ with the sign of Δp; a literal at Δp = Δp_t."""
    for k, t in zip(log_uniform(rng, 1e-8, 1e-6), log_uniform(rng, 1e3, 1e6), strict=True):
        dp = float(rng.uniform(-300.0, 300.0)) * t
        q = laws.orifice_flow(dp, k, t)
        assert math.copysign(1.0, q) == math.copysign(1.0, dp)
        assert q**4 * (dp * dp + t * t) == pytest.approx(k**4 * dp**4, rel=1e-13)
        # At Δp = Δp_t: Q = K·Δp_t/(2·Δp_t²)^(1/4) = K·√Δp_t / 2^(1/4).
        assert laws.orifice_flow(t, k, t) == pytest.approx(k * math.sqrt(t) / 2.0**0.25, rel=1e-15)


def test_orifice_flow_derivative_matches_central_differences(rng: np.random.Generator) -> None:
    """orifice_flow_derivative equals central differences of orifice_flow (slope K/√Δp_t at zero)."""
    for k, t in zip(log_uniform(rng, 1e-8, 1e-6, 15), log_uniform(rng, 1e3, 1e6, 15), strict=True):
        assert laws.orifice_flow_derivative(0.0, k, t) == pytest.approx(k / math.sqrt(t), rel=1e-14)
        for dp in rng.uniform(-20.0 * t, 20.0 * t, 6):
            fd = central_difference(lambda x, k=k, t=t: laws.orifice_flow(x, k, t), float(dp), 1e-4 * t)
            assert laws.orifice_flow_derivative(float(dp), k, t) == pytest.approx(fd, rel=1e-7)


def test_land_openings_by_hand() -> None:
    """Worked values, lap 0.1, rounding 0.02: full opening 0.89; at u = 0.5, (0.5 − 0.1 − 0.01)/0.89; in the lap 0."""
    pos, neg = laws.land_openings(0.5, 0.1, 0.02)
    assert pos == pytest.approx(0.39 / 0.89, rel=1e-14)
    assert neg == 0.0
    # On the rounded edge: u − lap = 0.01 < w gives 0.01²/(2·0.02) = 0.0025, over 0.89.
    assert laws.land_openings(-0.11, 0.1, 0.02) == pytest.approx((0.0, 0.0025 / 0.89), rel=1e-12)
    assert laws.land_openings(1.7, 0.1, 0.02) == (1.0, 0.0)
    # An underlap of 0.05 keeps both lands open at null: (0.05 − 0.01)/(1.05 − 0.01).
    assert laws.land_openings(0.0, -0.05, 0.02) == pytest.approx((0.04 / 1.04, 0.04 / 1.04), rel=1e-14)
    assert all(math.isnan(v) for v in laws.land_openings(math.nan, 0.0, 0.01))


def test_land_openings_mirror_and_linear_part(rng: np.random.Generator) -> None:
    """neg(u) = pos(−u), and on the linear part the opening is (u − lap − w/2)/(1 − lap − w/2)."""
    for _ in range(N):
        lap, w = float(rng.uniform(-0.3, 0.3)), float(rng.uniform(1e-4, 0.05))
        u = float(rng.uniform(lap + w, 1.0))
        pos, neg = laws.land_openings(u, lap, w)
        assert pos == pytest.approx((u - lap - w / 2.0) / (1.0 - lap - w / 2.0), rel=1e-13)
        assert laws.land_openings(-u, lap, w) == (neg, pos)


def test_land_flows_are_orifices_in_parallel_with_leakage(rng: np.random.Generator) -> None:
    """Without leakage each land flow solves the orifice quartic with K·opening (0 if closed); leakage adds G·Δp."""
    for _ in range(N):
        k, g, t = float(rng.uniform(1e-7, 3e-7)), float(rng.uniform(1e-13, 1e-12)), float(rng.uniform(1e4, 1e5))
        lap, w = float(rng.uniform(0.0, 0.2)), float(rng.uniform(1e-3, 0.02))
        u = float(rng.uniform(-1.0, 1.0))
        p_t = float(rng.uniform(1e5, 5e5))
        p_s = float(rng.uniform(8e6, 2e7))
        p_a, p_b = (float(v) for v in rng.uniform(p_t, p_s, 2))
        drops = (p_s - p_a, p_a - p_t, p_s - p_b, p_b - p_t)
        pos, neg = laws.land_openings(u, lap, w)
        dry = laws.land_flows(u, p_s, p_t, p_a, p_b, k, 0.0, t, lap, w)
        for q, dp, opening in zip(dry, drops, (pos, neg, neg, pos), strict=True):
            if opening == 0.0:
                assert q == 0.0
            else:
                assert q**4 * (dp * dp + t * t) == pytest.approx((k * opening) ** 4 * dp**4, rel=1e-12)
        leaky = laws.land_flows(u, p_s, p_t, p_a, p_b, k, g, t, lap, w)
        for wet, q, dp in zip(leaky, dry, drops, strict=True):
            assert wet - q == pytest.approx(g * dp, rel=1e-9, abs=1e-15 * abs(q))


def test_command_for_opening_by_hand_and_round_trip(rng: np.random.Generator) -> None:
    """Lap 0, rounding 0.01, opening 0.5: u = 0.5·0.995 + 0.005 = 0.5025; and land_openings inverts it."""
    assert laws.command_for_opening(0.5, 0.0, 0.01) == pytest.approx(0.5025, rel=1e-15)
    assert laws.command_for_opening(0.0, 0.1, 0.01) == 0.1
    assert laws.command_for_opening(0.0, -0.1, 0.01) == 0.0
    assert laws.command_for_opening(1.5, 0.0, 0.01) == 1.0
    for _ in range(N):
        lap, w = float(rng.uniform(0.0, 0.2)), float(rng.uniform(1e-4, 0.05))
        opening = float(rng.uniform(1e-6, 1.0))
        u = laws.command_for_opening(opening, lap, w)
        assert laws.land_openings(u, lap, w)[0] == pytest.approx(opening, rel=1e-9)


# --- spools ----------------------------------------------------------------------------------------
def test_servo_spool_step_response_is_the_second_order_closed_form(rng: np.random.Generator) -> None:
    """From rest, a step command c gives u(t) = c·(1 − e^(−ζωt)·sin(ω_d·t + φ)/√(1 − ζ²)), φ = acos ζ; c saturates."""
    for _ in range(4):
        omega, zeta = float(rng.uniform(100.0, 500.0)), float(rng.uniform(0.3, 0.9))
        limit = float(rng.uniform(0.5, 1.0))
        command = float(rng.uniform(-1.5, 1.5))
        c = min(max(command, -limit), limit)

        def f(
            _t: float, y: np.ndarray, c0: float = command, w: float = omega, z: float = zeta, lim: float = limit
        ) -> list:
            return [y[1], laws.servo_spool_acceleration(float(y[0]), float(y[1]), c0, w, z, lim)]

        times = np.linspace(0.0, 8.0 / omega, 9)
        sol = solve_ivp(f, (0.0, times[-1]), [0.0, 0.0], t_eval=times, rtol=1e-11, atol=1e-13)
        wd = omega * math.sqrt(1.0 - zeta * zeta)
        closed = c * (
            1.0 - np.exp(-zeta * omega * times) * np.sin(wd * times + math.acos(zeta)) / math.sqrt(1.0 - zeta * zeta)
        )
        np.testing.assert_allclose(sol.y[0], closed, rtol=0.0, atol=1e-8)
    # A worked value: ω = 100, ζ = 0.7, u = 0.2, u̇ = 3, c = 0.5: 1e4·0.3 − 2·0.7·100·3 = 2580.
    assert laws.servo_spool_acceleration(0.2, 3.0, 0.5, 100.0, 0.7, 1.0) == pytest.approx(2580.0, rel=1e-14)


def test_solenoid_target_literals() -> None:
    """Commands above +threshold select +1, below −threshold −1, in between (threshold included) 0."""
    assert laws.solenoid_target(0.51, 0.5) == 1.0
    assert laws.solenoid_target(-0.51, 0.5) == -1.0
    assert laws.solenoid_target(0.5, 0.5) == 0.0
    assert laws.solenoid_target(-0.2, 0.5) == 0.0


def test_solenoid_spool_moves_at_constant_rate_then_settles(rng: np.random.Generator) -> None:
    """From 0 to +1: u = t/T up to (1 − 1/G)·T, then 1 − e^(−G·(t − t1)/T)/G (G = SOLENOID_FOLLOW_GAIN)."""
    gain = laws.SOLENOID_FOLLOW_GAIN
    for switching_time in log_uniform(rng, 0.01, 0.1, 4):
        t1 = (1.0 - 1.0 / gain) * switching_time
        times = np.linspace(0.0, 1.5 * switching_time, 31)

        def f(_t: float, y: np.ndarray, big_t: float = switching_time) -> list:
            return [laws.solenoid_spool_rate(float(y[0]), 0.9, 0.5, big_t)]

        sol = solve_ivp(f, (0.0, times[-1]), [0.0], t_eval=times, rtol=1e-11, atol=1e-13, max_step=t1 / 50)
        closed = np.where(
            times <= t1, times / switching_time, 1.0 - np.exp(-gain * (times - t1) / switching_time) / gain
        )
        np.testing.assert_allclose(sol.y[0], closed, rtol=0.0, atol=1e-6)
        assert laws.solenoid_spool_rate(0.3, 0.0, 0.5, switching_time) == pytest.approx(-1.0 / switching_time)


# --- fluid ------------------------------------------------------------------------------------------
def test_fluid_bulk_modulus_is_the_mixture_compressibility(rng: np.random.Generator) -> None:
    """β_mix = (V_oil + V_air)/(V_oil/β_oil − dV_air/dp), V_oil = 1, V_air = a·(p_atm/p)^(1/n), dV_air/dp by FD."""
    for _ in range(N):
        beta, a, n = float(rng.uniform(1.2e9, 2e9)), float(rng.uniform(1e-3, 0.2)), float(rng.uniform(1.0, 1.4))
        p = float(np.exp(rng.uniform(math.log(2e4), math.log(3e7))))

        def air(x: float, a: float = a, n: float = n) -> float:
            return a * (ATMOSPHERIC_PRESSURE / x) ** (1.0 / n)

        expected = (1.0 + air(p)) / (1.0 / beta - central_difference(air, p, 1e-5 * p))
        assert laws.fluid_bulk_modulus(p, beta, a, n, ATMOSPHERIC_PRESSURE) == pytest.approx(expected, rel=1e-7)
        assert laws.fluid_bulk_modulus(p, beta, 0.0, n, ATMOSPHERIC_PRESSURE) == beta


def test_vapour_floor_factor_inverts_its_exponential(rng: np.random.Generator) -> None:
    """The floor reaches y at p = p_v + width·ln(1/(1 − y)) (½ at width·ln 2), and is 0 at and below p_v."""
    for _ in range(N):
        p_v, width, y = float(rng.uniform(0.0, 1e4)), float(rng.uniform(1e3, 1e5)), float(rng.uniform(1e-3, 0.999))
        p = p_v + width * -math.log1p(-y)
        assert laws.vapour_floor_factor(p, p_v, width) == pytest.approx(y, rel=1e-9)
        assert laws.vapour_floor_factor(p_v + width * math.log(2.0), p_v, width) == pytest.approx(0.5, rel=1e-12)
        assert laws.vapour_floor_factor(p_v - float(rng.uniform(0.0, 1e4)), p_v, width) == 0.0


def test_series_bulk_modulus_adds_compliances(rng: np.random.Generator) -> None:
    """Two equal moduli in series give half; a rigid wall (1e300) gives the fluid's; literal 1.6 and 2 GPa → 8/9 GPa."""
    for beta in log_uniform(rng, 1e8, 1e10, 10):
        assert laws.series_bulk_modulus(beta, beta) == pytest.approx(beta / 2.0, rel=1e-15)
        assert laws.series_bulk_modulus(beta, 1e300) == pytest.approx(beta, rel=1e-15)
    assert laws.series_bulk_modulus(1.6e9, 2e9) == pytest.approx(8e9 / 9.0, rel=1e-15)


def test_effective_bulk_modulus_is_fluid_and_wall_in_series(rng: np.random.Generator) -> None:
    """1/(β_eff/floor) = 1/β_fluid + 1/β_wall; at and below 1 Pa the fluid modulus is that of 1 Pa."""
    for _ in range(N):
        beta, a, n = float(rng.uniform(1.2e9, 2e9)), float(rng.uniform(0.0, 0.1)), 1.4
        p_v, width, wall = 2e3, float(rng.uniform(1e3, 1e5)), float(rng.uniform(5e8, 3e9))
        p = float(rng.uniform(1e4, 3e7))
        beta_eff = laws.effective_bulk_modulus(p, beta, a, n, ATMOSPHERIC_PRESSURE, p_v, width, wall)
        fluid = laws.fluid_bulk_modulus(p, beta, a, n, ATMOSPHERIC_PRESSURE)
        floor = laws.vapour_floor_factor(p, p_v, width)
        assert floor / beta_eff == pytest.approx(1.0 / fluid + 1.0 / wall, rel=1e-13)
    low = laws.effective_bulk_modulus(0.5, 1.6e9, 0.05, 1.4, ATMOSPHERIC_PRESSURE, 0.0, 1e4, 2e9)
    at_one = laws.fluid_bulk_modulus(1.0, 1.6e9, 0.05, 1.4, ATMOSPHERIC_PRESSURE)
    assert low == pytest.approx(1.0 / (1.0 / at_one + 1.0 / 2e9) * -math.expm1(-0.5 / 1e4), rel=1e-13)


@pytest.mark.parametrize("air", [0.0, 0.03])
def test_rate_factor_is_effective_modulus_over_gauge_pressure(air: float, rng: np.random.Generator) -> None:
    """rate_factor = β_eff(p)/(p − p_v) above the floor (both sides of u = 40), and → β_series/width at p = p_v."""
    beta, n, wall, p_v = 1.6e9, 1.4, 2e9, 2e3
    series = laws.series_bulk_modulus(beta, wall)
    for width in log_uniform(rng, 1e3, 1e5, 8):
        for u in (*rng.uniform(1e-6, 40.0, 5), *log_uniform(rng, 40.0, 1e4, 5), 40.0):
            p = p_v + float(u) * width
            factor = laws.rate_factor(p, p_v, width, series, wall, beta, air, n, ATMOSPHERIC_PRESSURE)
            beta_eff = laws.effective_bulk_modulus(p, beta, air, n, ATMOSPHERIC_PRESSURE, p_v, width, wall)
            assert factor == pytest.approx(beta_eff / (p - p_v), rel=1e-9)
        if air == 0.0:
            at_floor = laws.rate_factor(p_v, p_v, width, series, wall, beta, air, n, ATMOSPHERIC_PRESSURE)
            assert at_floor == pytest.approx(series / width, rel=1e-15)


# --- actuators ----------------------------------------------------------------------------------------
def test_chamber_volumes_by_hand() -> None:
    """Worked values: A_A = 1e-3, A_B = 6e-4, V0 = 2e-5 both, S = 0.1: at x = 0.04, V_A = 6e-5, V_B = 5.6e-5."""
    assert laws.chamber_volumes(0.04, 0.1, 1e-3, 6e-4, 2e-5, 2e-5) == pytest.approx((6e-5, 5.6e-5), rel=1e-14)
    assert laws.chamber_volumes(0.0, 0.1, 1e-3, 6e-4, 2e-5, 3e-5)[0] == 2e-5
    assert laws.chamber_volumes(0.1, 0.1, 1e-3, 6e-4, 2e-5, 3e-5)[1] == 3e-5


def test_cylinder_friction_at_special_speeds(rng: np.random.Generator) -> None:
    """Odd in v; F_c + b·v at high speed; (F_c + (F_s − F_c)/e)·tanh(v_s/v_ε) + b·v_s at v = v_s; loading by FD."""
    for _ in range(N):
        area_a, area_b = float(rng.uniform(5e-4, 2e-3)), float(rng.uniform(2e-4, 5e-4))
        f_c, b = float(rng.uniform(10.0, 300.0)), float(rng.uniform(0.0, 3e3))
        f_s = f_c + float(rng.uniform(0.0, 200.0))
        v_s, v_eps = float(rng.uniform(5e-3, 2e-2)), float(rng.uniform(1e-4, 2e-3))
        k_p = float(rng.uniform(0.0, 0.05))
        p_a, p_b = (float(v) for v in rng.uniform(1e5, 2e7, 2))
        params = (area_a, area_b, laws.SealFriction(f_c, f_s, v_s, b, v_eps, k_p))
        loading = k_p * (p_a * area_a + p_b * area_b)
        v = float(rng.uniform(-0.3, 0.3))
        assert laws.cylinder_friction(-v, p_a, p_b, *params) == -laws.cylinder_friction(v, p_a, p_b, *params)
        fast = 20.0 * v_s
        assert laws.cylinder_friction(fast, p_a, p_b, *params) == pytest.approx(f_c + loading + b * fast, rel=1e-13)
        at_vs = (f_c + loading + (f_s - f_c) / math.e) * math.tanh(v_s / v_eps) + b * v_s
        assert laws.cylinder_friction(v_s, p_a, p_b, *params) == pytest.approx(at_vs, rel=1e-13)
        slope = central_difference(
            lambda x, pb=p_b, pr=params, vs=v_s: laws.cylinder_friction(20.0 * vs, x, pb, *pr), p_a, 1e3
        )
        assert slope == pytest.approx(k_p * area_a, rel=1e-6, abs=1e-12)
    assert (
        laws.cylinder_friction(0.0, 1e7, 1e7, 1e-3, 5e-4, laws.SealFriction(100.0, 150.0, 0.01, 1e3, 1e-3, 0.01)) == 0.0
    )


def test_end_stop_by_hand() -> None:
    """Stiffness 5e7, λ = 20, 1 mm past the lower stop moving in at 0.1 m/s: 1.5e5 N out, 25 J, 1e4 W."""
    force, energy, power = laws.end_stop(-1e-3, -0.1, 0.05, 5e7, 20.0)
    assert (force, energy, power) == pytest.approx((1.5e5, 25.0, 1e4), rel=1e-14)
    # Past the upper stop moving out at 0.1 m/s: the same magnitudes, force inwards.
    assert laws.end_stop(0.051, 0.1, 0.05, 5e7, 20.0) == pytest.approx((-1.5e5, 25.0, 1e4), rel=1e-9)
    # Leaving fast (λ·δ̇ < −1): the stop does not pull.
    assert laws.end_stop(-1e-3, 0.1, 0.05, 5e7, 20.0)[0] == 0.0
    assert laws.end_stop(0.02, 3.0, 0.05, 5e7, 20.0) == (0.0, 0.0, 0.0)


def test_end_stop_spring_is_the_gradient_of_its_energy(rng: np.random.Generator) -> None:
    """Without damping the force is −dE/dx (FD) at both stops, and the dissipated power is never negative."""
    for _ in range(N):
        k, stroke = float(rng.uniform(1e6, 1e8)), float(rng.uniform(0.03, 0.1))
        for x in (-float(rng.uniform(1e-5, 3e-3)), stroke + float(rng.uniform(1e-5, 3e-3))):
            energy = central_difference(lambda s, k=k, st=stroke: laws.end_stop(s, 0.0, st, k, 0.0)[1], x, 1e-8)
            assert laws.end_stop(x, 0.0, stroke, k, 0.0)[0] == pytest.approx(-energy, rel=1e-6)
            lam, v = float(rng.uniform(0.0, 50.0)), float(rng.uniform(-1.0, 1.0))
            assert laws.end_stop(x, v, stroke, k, lam)[2] >= 0.0


def test_motor_friction_literals(rng: np.random.Generator) -> None:
    """Odd; T_c + b·ω far above ω_ε; T_c·tanh(1) + b·ω_ε at ω = ω_ε; 0 at rest."""
    for _ in range(N):
        t_c, b, w = float(rng.uniform(0.0, 2.0)), float(rng.uniform(0.0, 0.1)), float(rng.uniform(1e-3, 0.1))
        omega = float(rng.uniform(-5.0, 5.0))
        assert laws.motor_friction(-omega, t_c, b, w) == -laws.motor_friction(omega, t_c, b, w)
        assert laws.motor_friction(50.0 * w, t_c, b, w) == pytest.approx(t_c + 50.0 * b * w, rel=1e-14)
        assert laws.motor_friction(w, t_c, b, w) == pytest.approx(t_c * 0.7615941559557649 + b * w, rel=1e-14)
    assert laws.motor_friction(0.0, 0.4, 0.02, 0.01) == 0.0


# --- supply --------------------------------------------------------------------------------------------
def test_pump_flow_characteristic_by_hand(rng: np.random.Generator) -> None:
    """Full flow below p_c − band − rounding, none above p_c, Q_max·(z − w/2) on the linear part of the band."""
    for _ in range(N):
        q_max, p_c = float(rng.uniform(1e-4, 1e-3)), float(rng.uniform(1e7, 2e7))
        band, rounding = float(rng.uniform(2e5, 1e6)), float(rng.uniform(1e3, 5e4))
        assert laws.pump_flow(p_c - band - 2.0 * rounding, q_max, p_c, band, rounding) == pytest.approx(q_max)
        assert laws.pump_flow(p_c + 1.0, q_max, p_c, band, rounding) == 0.0
        z = float(rng.uniform(2.0 * rounding / band, 1.0))
        expected = q_max * (z - 0.5 * rounding / band)
        assert laws.pump_flow(p_c - z * band, q_max, p_c, band, rounding) == pytest.approx(expected, rel=1e-9)


def test_relief_flow_by_hand(rng: np.random.Generator) -> None:
    """0 up to cracking, G·(p − p_crack − rounding/2) beyond the rounding."""
    for _ in range(N):
        p_r, g, r = float(rng.uniform(1.5e7, 2.5e7)), float(rng.uniform(1e-11, 1e-9)), float(rng.uniform(1e3, 5e4))
        assert laws.relief_flow(p_r - 1.0, p_r, g, r) == 0.0
        dp = float(rng.uniform(r, 3e6))
        assert laws.relief_flow(p_r + dp, p_r, g, r) == pytest.approx(g * (dp - 0.5 * r), rel=1e-9)


@pytest.mark.parametrize("n", [1.4, 1.0])
def test_accumulator_obeys_the_gas_law(n: float, rng: np.random.Generator) -> None:
    """p·(V0 − V_oil)^n = p0·V0^n above precharge (0 below); compliance = dV_oil/dp by FD; energy = quadrature."""
    for _ in range(N):
        v0, p0 = float(rng.uniform(1e-4, 2e-3)), float(rng.uniform(2e6, 1e7))
        p = p0 * float(rng.uniform(1.01, 3.0))
        v_oil = laws.accumulator_oil_volume(p, v0, p0, n)
        assert p * (v0 - v_oil) ** n == pytest.approx(p0 * v0**n, rel=1e-12)
        assert laws.accumulator_oil_volume(0.99 * p0, v0, p0, n) == 0.0
        assert laws.accumulator_compliance(0.99 * p0, v0, p0, n) == 0.0
        fd = central_difference(lambda x, v0=v0, p0=p0: laws.accumulator_oil_volume(x, v0, p0, n), p, 1e-4 * p0)
        assert laws.accumulator_compliance(p, v0, p0, n) == pytest.approx(fd, rel=1e-7)
        p_ref = ATMOSPHERIC_PRESSURE
        work = quad(
            lambda x, v0=v0, p0=p0: (x - ATMOSPHERIC_PRESSURE) * laws.accumulator_compliance(x, v0, p0, n), p0, p
        )[0]
        assert laws.accumulator_gas_energy(p, v0, p0, n, p_ref) == pytest.approx(work, rel=1e-8)
        assert laws.accumulator_gas_energy(0.5 * p0, v0, p0, n, p_ref) == 0.0


# --- feedforward ------------------------------------------------------------------------------------
def test_feedforward_command_replays_to_the_force(rng: np.random.Generator) -> None:
    """The command's land opening is the root o of the meter-in/meter-out statics (brentq), or the meter-out one.

    With p_in = p_S − (Q_in/(K·o))² and p_out = p_T + (Q_out/(K·o))², p_in·a_in − p_out·a_out = ±(F + p_atm·A_rod)
    fixes o; where that root has p_in < p_v (an overrunning load) the meter-in side cavitates, p_in = p_v, and
    o = Q_out/(K·√(p_out − p_T)) with p_out from the force balance.
    """
    p_s, p_t, p_atm, p_v = 16.1e6, 4e5, ATMOSPHERIC_PRESSURE, 2e3
    k = 20.0 / 60000.0 / math.sqrt(35e5)
    area_a, area_b, area_r = 1.2566e-3, 8.765e-4, 3.801e-4
    lap, w = 0.05, 1e-3
    pressures = laws.FeedforwardPressures(p_s, p_t, p_atm, p_v)
    actuator = laws.FeedforwardActuator(k, area_a, area_b, area_r, lap, w)
    counts = {"metered": 0, "overrunning": 0}
    for _ in range(2000):
        if min(counts.values()) >= 8:
            break
        v = float(rng.uniform(0.005, 0.3)) * float(rng.choice((-1.0, 1.0)))
        f = float(rng.uniform(-4e4, 4e4))
        u = laws.feedforward_command(f, v, pressures, actuator)
        if abs(u) >= 1.0:
            continue
        assert math.copysign(1.0, u) == math.copysign(1.0, v)
        opening = laws.land_openings(abs(u), lap, w)[0]
        a_in, a_out = (area_a, area_b) if v > 0 else (area_b, area_a)
        f_in = math.copysign(1.0, v) * (f + p_atm * area_r)
        q_in, q_out = a_in * abs(v), a_out * abs(v)

        def balance(
            o: float, a_in: float = a_in, a_out: float = a_out, q_in: float = q_in, q_out: float = q_out
        ) -> float:
            return (p_s - (q_in / (k * o)) ** 2) * a_in - (p_t + (q_out / (k * o)) ** 2) * a_out

        root = brentq(lambda o, f_in=f_in: balance(o) - f_in, 1e-9, 1e3, xtol=1e-15, rtol=1e-14)
        if p_s - (q_in / (k * root)) ** 2 >= p_v:
            expected = root
            counts["metered"] += 1
        else:
            p_out = (p_v * a_in - f_in) / a_out
            expected = q_out / (k * math.sqrt(p_out - p_t))
            counts["overrunning"] += 1
        assert opening == pytest.approx(expected, rel=1e-8)
    assert min(counts.values()) >= 8, counts
    assert laws.feedforward_command(100.0, 0.0, pressures, actuator) == 0.0
    stall = p_s * area_a - p_t * area_b - p_atm * area_r
    assert laws.feedforward_command(stall, 0.01, pressures, actuator) == 1.0


# --- the dataclasses call the laws --------------------------------------------------------------------
def test_valve_methods_equal_the_laws(rng: np.random.Generator) -> None:
    """ServoValve/SolenoidValve land_openings, flows, command_for_opening and target return the laws' numbers."""
    for valve in (ServoValve(), ServoValve(lap=-0.1, opening_rounding=0.02), SolenoidValve()):
        k, g, t = valve.conductance, valve.leakage_conductance, valve.transition_pressure
        for _ in range(10):
            u = float(rng.uniform(-1.2, 1.2))
            p_s, p_t, p_a, p_b = 2e7, 4e5, *(float(v) for v in rng.uniform(4e5, 2e7, 2))
            assert valve.land_openings(u) == laws.land_openings(u, valve.lap, valve.opening_rounding)
            f = valve.flows(u, p_s, p_t, p_a, p_b)
            expected = laws.land_flows(u, p_s, p_t, p_a, p_b, k, g, t, valve.lap, valve.opening_rounding)
            assert (f.p_to_a, f.a_to_t, f.p_to_b, f.b_to_t) == expected
            o = float(rng.uniform(0.0, 1.0))
            assert valve.command_for_opening(o) == laws.command_for_opening(o, valve.lap, valve.opening_rounding)
        if isinstance(valve, SolenoidValve):
            for c in rng.uniform(-1.0, 1.0, 10):
                assert valve.target(float(c)) == laws.solenoid_target(float(c), valve.threshold)


def test_actuator_methods_equal_the_laws(rng: np.random.Generator) -> None:
    """Cylinder.friction/stop_force/chamber_volumes and RotaryMotor.friction return the laws' numbers."""
    cyl = Cylinder(pressure_friction=0.01)
    mot = RotaryMotor()
    for _ in range(N):
        v, x, stroke = float(rng.uniform(-0.3, 0.3)), float(rng.uniform(-0.005, 0.1)), 0.09
        p_a, p_b = (float(p) for p in rng.uniform(1e4, 2e7, 2))
        friction = laws.cylinder_friction(
            v,
            p_a,
            p_b,
            cyl.area_a,
            cyl.area_b,
            laws.SealFriction(
                cyl.coulomb_friction,
                cyl.static_friction,
                cyl.stribeck_velocity,
                cyl.viscous_friction,
                cyl.friction_smoothing,
                cyl.pressure_friction,
            ),
        )
        assert cyl.friction(v, p_a, p_b) == friction
        assert cyl.stop_force(x, v, stroke) == laws.end_stop(x, v, stroke, cyl.stop_stiffness, cyl.stop_damping)
        v0a, v0b = cyl.dead_volume_a + cyl.hose_volume_a, cyl.dead_volume_b + cyl.hose_volume_b
        assert cyl.chamber_volumes(x, stroke) == laws.chamber_volumes(x, stroke, cyl.area_a, cyl.area_b, v0a, v0b)
        omega = float(rng.uniform(-10.0, 10.0))
        expected = laws.motor_friction(omega, mot.coulomb_friction, mot.viscous_friction, mot.friction_smoothing)
        assert mot.friction(omega) == expected


def test_fluid_and_supply_methods_equal_the_laws(rng: np.random.Generator) -> None:
    """Fluid, PumpSource and Accumulator methods return the laws' numbers for their fields."""
    fl = Fluid(air_fraction=0.02)
    sup = PumpSource()
    acc = Accumulator()
    for _ in range(N):
        p = float(rng.uniform(1e3, 2.2e7))
        air = (fl.bulk_modulus, fl.air_fraction, fl.polytropic_index, fl.atmospheric_pressure)
        assert fl.fluid_bulk_modulus(p) == laws.fluid_bulk_modulus(p, *air)
        assert fl.floor_factor(p) == laws.vapour_floor_factor(p, fl.vapour_pressure, fl.cavitation_width)
        expected = laws.effective_bulk_modulus(p, *air, fl.vapour_pressure, fl.cavitation_width, 2e9)
        assert fl.effective_bulk_modulus(p, 2e9) == expected
        pump = laws.pump_flow(p, sup.max_flow, sup.compensator_pressure, sup.compensator_band, sup.pressure_rounding)
        assert sup.pump_flow(p) == pump
        relief = laws.relief_flow(p, sup.relief_pressure, sup.relief_conductance, sup.pressure_rounding)
        assert sup.relief_flow(p) == relief
        gas = (acc.gas_volume, acc.precharge_pressure, acc.polytropic_index)
        assert acc.oil_volume(p) == laws.accumulator_oil_volume(p, *gas)
        assert acc.compliance(p) == laws.accumulator_compliance(p, *gas)
        assert acc.stored_energy(p, 1e5) == laws.accumulator_gas_energy(p, *gas, 1e5)


def test_feedforward_method_equals_the_law(rng: np.random.Generator) -> None:
    """HydraulicParameters.feedforward_command returns the law's number for the axis's valve and actuator."""
    h = dataclasses.replace(default_hydraulics(), swing_valve=ServoValve(lap=0.05))
    for axis in (0, 1, 2):
        valve = h.valves[axis]
        if axis < 2:
            cyl = h.cylinders[axis]
            areas = (cyl.area_a, cyl.area_b, cyl.rod_area)
        else:
            areas = (h.roll_motor.displacement, h.roll_motor.displacement, 0.0)
        for _ in range(10):
            f = float(rng.uniform(-2e4, 2e4)) if axis < 2 else float(rng.uniform(-20.0, 20.0))
            v = float(rng.uniform(-0.08, 0.08)) if axis < 2 else float(rng.uniform(-50.0, 50.0))
            expected = laws.feedforward_command(
                f,
                v,
                laws.FeedforwardPressures(
                    h.supply.compensator_pressure,
                    h.supply.tank_pressure,
                    h.fluid.atmospheric_pressure,
                    h.fluid.vapour_pressure,
                ),
                laws.FeedforwardActuator(valve.conductance, *areas, valve.lap, valve.opening_rounding),
            )
            assert h.feedforward_command(axis, f, v) == expected


LAWS = sorted(
    name
    for name, obj in vars(laws).items()
    if not name.startswith("_")
    and callable(obj)
    and not isinstance(obj, type)  # the NamedTuples of constants some laws take
    and getattr(obj, "__module__", None) == laws.__name__
)


def _random_arguments(law: Any, rng: np.random.Generator) -> tuple[Any, ...]:
    """Random arguments in [0.1, 2] for a law: floats, and its NamedTuples of constants filled with them."""
    hints = typing.get_type_hints(law.py_func)
    names = law.py_func.__code__.co_varnames[: law.py_func.__code__.co_argcount]
    args: list[Any] = []
    for name in names:
        hint = hints[name]
        if hint is float:
            args.append(float(rng.uniform(0.1, 2.0)))
        else:
            args.append(hint(*(float(v) for v in rng.uniform(0.1, 2.0, len(hint._fields)))))
    return tuple(args)


def test_the_laws_are_listed() -> None:
    """Every element law of the module is found by the listing the compile test uses."""
    assert len(LAWS) == 31
    assert {"land_flows", "rate_factor", "feedforward_command", "accumulator_gas_energy"} <= set(LAWS)
    assert {"smooth_max", "load_sensing_port_pressure", "load_sensing_displacement_rate"} <= set(LAWS)
    assert "SealFriction" not in LAWS


@pytest.mark.skipif(JIT_DISABLED, reason="NUMBA_DISABLE_JIT=1: the laws are plain Python")
@pytest.mark.parametrize("name", LAWS)
def test_every_law_compiles_in_nopython_mode_and_equals_its_python(name: str, rng: np.random.Generator) -> None:
    """Each law compiled for float64 arguments returns what its pure-Python source returns (1e-14 relative).

    Random arguments in [0.1, 2] may divide by zero (a lap beyond the travel): then both must raise.
    """
    law = getattr(laws, name)
    for _ in range(10):
        args = _random_arguments(law, rng)
        try:
            python = law.py_func(*args)
        except ZeroDivisionError:
            with pytest.raises(ZeroDivisionError):
                law(*args)
            continue
        compiled = law(*args)
        np.testing.assert_allclose(np.atleast_1d(compiled), np.atleast_1d(python), rtol=1e-14, atol=1e-300)
    expected = tuple("float64" if isinstance(a, float) else type(a).__name__ for a in args)
    compiled_types = {
        tuple("float64" if str(a) == "float64" else str(a).split("(")[0] for a in sig) for sig in law.signatures
    }
    assert expected in compiled_types, (expected, law.signatures)

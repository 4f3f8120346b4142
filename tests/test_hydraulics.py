"""The hydraulic element layer (wristdyn.hydraulics): orifices, valves, cylinder, motor, fluid, supply, circuit."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq

from wristdyn.errors import ArgumentTypeError, ParameterError, UsageError
from wristdyn.hydraulics import (
    ATMOSPHERIC_PRESSURE,
    LITRE_PER_MINUTE,
    Accumulator,
    Cylinder,
    Fluid,
    HydraulicParameters,
    PumpSource,
    RotaryMotor,
    ServoValve,
    SolenoidValve,
    ValveFlows,
    default_hydraulics,
    orifice_flow,
    orifice_flow_derivative,
    smooth_ramp,
)
from wristdyn.hydraulics.orifice import TURBULENT_MATCH_RATIO, smooth_ramp_derivative, smooth_unit_saturation

pytestmark = pytest.mark.nojit  # also run as plain Python by `make nojit` (NUMBA_DISABLE_JIT=1)

N = 40
"""Random draws per property test."""

VALVE_CLASSES = (ServoValve, SolenoidValve)
MPA = 1e6


# --- helpers -------------------------------------------------------------------------
def signed(rng: np.random.Generator, low: float, high: float, size: int = N) -> np.ndarray:
    """Magnitudes uniform in [low, high] with random signs (never near zero)."""
    return rng.uniform(low, high, size) * rng.choice((-1.0, 1.0), size)


def log_uniform(rng: np.random.Generator, low: float, high: float, size: int = N) -> np.ndarray:
    """Values log-uniform in [low, high]."""
    return np.exp(rng.uniform(math.log(low), math.log(high), size))


def pressures(rng: np.random.Generator) -> tuple[float, float, float, float]:
    """A random (p_S, p_T, p_A, p_B): tank 1–5 bar abs, supply 8–21 MPa abs, ports anywhere between."""
    p_t = float(rng.uniform(1e5, 5e5))
    p_s = float(rng.uniform(8 * MPA, 21 * MPA))
    p_a, p_b = (float(x) for x in rng.uniform(p_t + 1e4, p_s - 1e4, 2))
    return p_s, p_t, p_a, p_b


def raises_field(field: str, make: Callable[[], object], cls: type[Exception] = ParameterError) -> None:
    """Assert that make() raises cls (ParameterError unless told) whose .field is field."""
    with pytest.raises(cls) as exc:
        make()
    assert exc.value.field == field


# --- 1. orifice law and smooth helpers -----------------------------------------------
def test_orifice_flow_is_odd(rng: np.random.Generator) -> None:
    """orifice_flow is odd in Δp: Q(−Δp) = −Q(Δp)."""
    for dp, k, t in zip(signed(rng, 1.0, 3e7), log_uniform(rng, 1e-8, 1e-6), log_uniform(rng, 1e2, 1e6), strict=True):
        q = orifice_flow(dp, k, t)
        assert q != 0.0
        assert orifice_flow(-dp, k, t) == pytest.approx(-q, rel=1e-14, abs=0.0)
        assert math.copysign(1.0, q) == math.copysign(1.0, dp)


def test_orifice_derivative_matches_central_differences(rng: np.random.Generator) -> None:
    """orifice_flow_derivative equals central finite differences of orifice_flow, across 0 and ±Δp_t."""
    k, t = 1.7e-7, float(rng.uniform(2e4, 8e4))
    grid = np.concatenate([np.linspace(-8.0 * t, 8.0 * t, 161), [0.0, t, -t], signed(rng, 0.01 * t, 20.0 * t)])
    assert np.any(grid == 0.0) and np.any(grid == t) and np.any(grid == -t)
    h = 1e-4 * t
    scale = k / math.sqrt(t)
    for dp in grid:
        fd = (orifice_flow(dp + h, k, t) - orifice_flow(dp - h, k, t)) / (2.0 * h)
        assert orifice_flow_derivative(dp, k, t) == pytest.approx(fd, rel=1e-6, abs=1e-8 * scale)


def test_orifice_derivative_is_continuous(rng: np.random.Generator) -> None:
    """The orifice slope is C⁰ (so the law is C¹): one-sided difference quotients agree at 0 and ±Δp_t."""
    k, t = 2.3e-7, float(rng.uniform(1e4, 1e5))
    h = 1e-5 * t
    for dp in (0.0, t, -t, *signed(rng, 0.1 * t, 6.0 * t, 10)):
        left = (orifice_flow(dp, k, t) - orifice_flow(dp - h, k, t)) / h
        right = (orifice_flow(dp + h, k, t) - orifice_flow(dp, k, t)) / h
        assert left == pytest.approx(right, rel=1e-4)
        assert orifice_flow_derivative(dp - h, k, t) == pytest.approx(orifice_flow_derivative(dp + h, k, t), rel=1e-4)


def test_orifice_slope_at_zero_is_finite(rng: np.random.Generator) -> None:
    """The slope at Δp = 0 is the finite K/√Δp_t (analytic and difference quotient)."""
    for k, t in zip(log_uniform(rng, 1e-8, 1e-6, 10), log_uniform(rng, 1e3, 1e6, 10), strict=True):
        expected = k / math.sqrt(t)
        assert orifice_flow_derivative(0.0, k, t) == pytest.approx(expected, rel=1e-12)
        h = 1e-5 * t
        assert orifice_flow(h, k, t) / h == pytest.approx(expected, rel=1e-6)


def test_orifice_flow_below_turbulent_law(rng: np.random.Generator) -> None:
    """|orifice_flow| < K·√|Δp| everywhere (the regularisation only reduces the flow)."""
    k, t = 1.9e-7, 5e4
    for dp in np.concatenate([signed(rng, 1.0, 3e7, 200), [t, -t, 5 * t]]):
        assert abs(orifice_flow(dp, k, t)) < k * math.sqrt(abs(dp))


def test_orifice_flow_matches_turbulent_law_far_from_zero(rng: np.random.Generator) -> None:
    """Within 1 % of K·sign·√|Δp| for |Δp| ≥ TURBULENT_MATCH_RATIO·Δp_t, but not within 1 % at |Δp| = Δp_t."""
    k, t = 1.9e-7, float(rng.uniform(1e4, 1e5))
    far = np.concatenate(
        [signed(rng, TURBULENT_MATCH_RATIO * t, 1e3 * t, 200), [TURBULENT_MATCH_RATIO * t, -TURBULENT_MATCH_RATIO * t]]
    )
    for dp in far:
        turbulent = k * math.copysign(math.sqrt(abs(dp)), dp)
        assert abs(orifice_flow(dp, k, t) / turbulent - 1.0) < 0.01
    for dp in (t, -t):
        turbulent = k * math.copysign(math.sqrt(abs(dp)), dp)
        assert abs(orifice_flow(dp, k, t) / turbulent - 1.0) > 0.01


def test_orifice_flow_hand_values() -> None:
    """orifice_flow at rated conditions: Q_N·√(Δp/Δp_N), times the regularisation's (1 + (Δp_t/Δp)²)^(−1/4).

    The turbulent law Q = C_d·A·√(2Δp/ρ) rated at (Q_N, Δp_N) is Q = Q_N·√(Δp/Δp_N) whatever C_d, A and ρ;
    the regularised law K·Δp/(Δp² + Δp_t²)^(1/4) differs from it by exactly that factor.
    """
    q_n, dp_n, dp_t = 20e-3 / 60.0, 35e5, 0.5e5  # 20 L/min at 35 bar, Δp_t 0.5 bar
    k = q_n / math.sqrt(dp_n)
    assert orifice_flow(dp_n, k, dp_t) == pytest.approx(q_n * (1.0 + (dp_t / dp_n) ** 2) ** -0.25, rel=1e-12)
    # 70 bar: √2 × 20 L/min, regularisation factor (1 + 5.102e-5)^(−1/4) = 0.9999872.
    assert orifice_flow(70e5, k, dp_t) == pytest.approx(math.sqrt(2.0) * q_n * 0.99998724530, rel=1e-9)
    assert orifice_flow(-70e5, k, dp_t) == pytest.approx(-math.sqrt(2.0) * q_n * 0.99998724530, rel=1e-9)
    # At Δp = Δp_t: K·√Δp_t·2^(−1/4) (the regularised law's own scale).
    assert orifice_flow(dp_t, k, dp_t) == pytest.approx(q_n * math.sqrt(dp_t / dp_n) * 2.0**-0.25, rel=1e-12)


def test_smooth_ramp_zero_for_non_positive_argument(rng: np.random.Generator) -> None:
    """smooth_ramp is exactly 0 for z ≤ 0."""
    width = 0.3
    for z in (0.0, *(-rng.uniform(1e-6, 10.0, N))):
        assert smooth_ramp(z, width) == 0.0


def test_smooth_ramp_is_linear_beyond_width(rng: np.random.Generator) -> None:
    """smooth_ramp equals z − width/2 for z ≥ width."""
    for width in log_uniform(rng, 1e-4, 1.0, 10):
        for z in rng.uniform(width, width + 10.0, 10):
            assert smooth_ramp(z, width) == pytest.approx(z - 0.5 * width, rel=1e-14, abs=1e-15)


@pytest.mark.parametrize("where", ["zero", "width"])
def test_smooth_ramp_is_c1_at_its_corners(where: str, rng: np.random.Generator) -> None:
    """smooth_ramp's value and one-sided slopes match at z = 0 and z = width (slope 0 and 1)."""
    for width in log_uniform(rng, 1e-3, 2.0, 10):
        z0 = 0.0 if where == "zero" else width
        h = 1e-6 * width
        left = (smooth_ramp(z0, width) - smooth_ramp(z0 - h, width)) / h
        right = (smooth_ramp(z0 + h, width) - smooth_ramp(z0, width)) / h
        expected = 0.0 if where == "zero" else 1.0
        assert left == pytest.approx(expected, abs=1e-5)
        assert right == pytest.approx(expected, abs=1e-5)
        assert smooth_ramp(z0 + h, width) - smooth_ramp(z0 - h, width) == pytest.approx(2 * h * expected, abs=1e-5 * h)
        assert smooth_ramp_derivative(z0, width) == pytest.approx(expected, abs=1e-12)


def test_smooth_ramp_derivative_matches_differences(rng: np.random.Generator) -> None:
    """smooth_ramp_derivative is 0 below 0, z/width on (0, width), 1 beyond: central differences of smooth_ramp."""
    assert (smooth_ramp_derivative(-0.1, 0.5), smooth_ramp_derivative(0.2, 0.5), smooth_ramp_derivative(0.7, 0.5)) == (
        0.0,
        0.4,
        1.0,
    )
    for width in log_uniform(rng, 1e-3, 2.0, 10):
        h = 1e-6 * width
        for z in rng.uniform(-width, 3.0 * width, 20):
            if min(abs(z), abs(z - width)) < 10.0 * h:
                continue
            fd = (smooth_ramp(float(z) + h, width) - smooth_ramp(float(z) - h, width)) / (2.0 * h)
            assert smooth_ramp_derivative(float(z), width) == pytest.approx(fd, rel=1e-6, abs=1e-9)


def test_smooth_unit_saturation_bounded_and_monotone(rng: np.random.Generator) -> None:
    """smooth_unit_saturation lies in [0, 1], is non-decreasing, 0 below 0 and 1 beyond 1 + width."""
    for width in log_uniform(rng, 1e-3, 0.45, 8):
        z = np.sort(rng.uniform(-1.0, 2.5, 400))
        s = np.array([smooth_unit_saturation(float(x), width) for x in z])
        # Saturated values are 1 − (z − 1) + z rounded: allow one ulp of cancellation noise.
        assert np.all(s >= 0.0) and np.all(s <= 1.0 + 1e-15)
        assert np.all(np.diff(s) >= -1e-15)
        assert np.all(np.diff(s[(z > 0.0) & (z < 1.0)]) > 0.0)
        assert smooth_unit_saturation(-0.1, width) == 0.0
        assert smooth_unit_saturation(1.0 + width + 0.1, width) == pytest.approx(1.0, abs=1e-14)
        assert 0.0 < smooth_unit_saturation(0.5, width) < 1.0


# --- 2. valves -----------------------------------------------------------------------
@pytest.mark.parametrize("cls", VALVE_CLASSES)
def test_valve_conductance_from_rating(cls: type, rng: np.random.Generator) -> None:
    """K = Q_N / √Δp_N for random ratings."""
    for q_n, dp_n in zip(log_uniform(rng, 1.0, 200.0, 10) * LITRE_PER_MINUTE, rng.uniform(5e5, 1e7, 10), strict=True):
        valve = cls(rated_flow=float(q_n), rated_pressure_drop=float(dp_n))
        assert valve.conductance == pytest.approx(q_n / math.sqrt(dp_n), rel=1e-14)


@pytest.mark.parametrize("cls", VALVE_CLASSES)
def test_valve_passes_rated_flow_at_full_opening(cls: type, rng: np.random.Generator) -> None:
    """At u = ±1 and Δp_N across a land the land flow is Q_N within 1 % (null leakage removed or subtracted)."""
    for _ in range(10):
        p_s, p_t, _, p_b = pressures(rng)
        lossless = cls(null_leakage=0.0)
        leaky = cls()
        dp_n = lossless.rated_pressure_drop
        p_a = p_s - dp_n
        q_n = lossless.rated_flow
        assert lossless.flows(1.0, p_s, p_t, p_a, p_b).p_to_a == pytest.approx(q_n, rel=0.01)
        assert lossless.flows(-1.0, p_s, p_t, p_b, p_s - dp_n).p_to_b == pytest.approx(q_n, rel=0.01)
        assert lossless.flows(1.0, p_s, p_t, p_a, p_t + dp_n).b_to_t == pytest.approx(q_n, rel=0.01)
        leak = leaky.leakage_conductance * dp_n
        assert leaky.flows(1.0, p_s, p_t, p_a, p_b).p_to_a - leak == pytest.approx(q_n, rel=0.01)
        # Half the rated drop gives 1/√2 of the rated flow (turbulent, not laminar).
        half = lossless.flows(1.0, p_s, p_t, p_s - 0.5 * dp_n, p_b).p_to_a
        assert half == pytest.approx(q_n / math.sqrt(2.0), rel=0.01)


def test_critically_lapped_valve_blocks_at_null(rng: np.random.Generator) -> None:
    """A critically lapped valve without null leakage passes exactly zero flow on every land at u = 0."""
    valve = ServoValve(lap=0.0, null_leakage=0.0)
    assert valve.land_openings(0.0) == (0.0, 0.0)
    for _ in range(N):
        f = valve.flows(0.0, *pressures(rng))
        assert (f.p_to_a, f.a_to_t, f.p_to_b, f.b_to_t) == (0.0, 0.0, 0.0, 0.0)
    # ... and opens as soon as u leaves null: o = (0.01 − 5e-4)/(1 − 5e-4), 20 L/min·o·√(8 MPa/3.5 MPa).
    assert valve.flows(0.01, 16e6, 4e5, 8e6, 8e6).p_to_a > 0.0
    assert valve.flows(0.01, 16e6, 4e5, 8e6, 8e6).p_to_a == pytest.approx(4.7898981883e-06, rel=1e-8)


@pytest.mark.parametrize(
    "valve",
    [
        ServoValve(),
        SolenoidValve(),
        ServoValve(null_leakage=1.1 * LITRE_PER_MINUTE, null_leakage_pressure=100e5),
        SolenoidValve(null_leakage=0.02 * LITRE_PER_MINUTE, null_leakage_pressure=50e5, lap=0.25),
    ],
    ids=["servo", "solenoid", "servo-leaky", "solenoid-tight"],
)
def test_null_leakage_matches_datasheet(valve: ServoValve | SolenoidValve, rng: np.random.Generator) -> None:
    """With A and B blocked (port pressures for zero net port flow) the P→T flow at u = 0 is the rated null leakage."""

    def into_a(p: float, p_s: float, p_t: float) -> float:
        return valve.flows(0.0, p_s, p_t, p, 0.5 * (p_s + p_t)).into_a

    def into_b(p: float, p_s: float, p_t: float) -> float:
        return valve.flows(0.0, p_s, p_t, 0.5 * (p_s + p_t), p).into_b

    for _ in range(5):
        p_t = float(rng.uniform(1e5, 5e5))
        p_s = p_t + valve.null_leakage_pressure
        p_a = brentq(into_a, p_t, p_s, args=(p_s, p_t), xtol=1e-9)
        p_b = brentq(into_b, p_t, p_s, args=(p_s, p_t), xtol=1e-9)
        f = valve.flows(0.0, p_s, p_t, p_a, p_b)
        assert abs(f.into_a) < 1e-12 * valve.null_leakage and abs(f.into_b) < 1e-12 * valve.null_leakage
        assert f.from_supply == pytest.approx(valve.null_leakage, rel=0.01)
        assert f.to_tank == pytest.approx(valve.null_leakage, rel=0.01)


@pytest.mark.parametrize("cls", VALVE_CLASSES)
def test_overlap_keeps_lands_closed_inside_lap(cls: type, rng: np.random.Generator) -> None:
    """With overlap lap > 0 both lands stay closed (and flow is zero without leakage) for |u| < lap."""
    for lap in rng.uniform(0.05, 0.45, 8):
        valve = cls(lap=float(lap), null_leakage=0.0)
        for u in signed(rng, 1e-3 * lap, lap * (1.0 - 1e-9), 5):
            assert valve.land_openings(float(u)) == (0.0, 0.0)
            assert valve.flows(float(u), *pressures(rng)).from_supply == 0.0
        beyond = lap + 0.5 * (1.0 - lap)
        assert valve.land_openings(beyond)[0] > 0.0
        assert valve.land_openings(-beyond)[1] > 0.0
        # Halfway between the lap and full travel: (½(1 − lap) − w/2)/((1 − lap) − w/2), w = 1e-3.
        half = (0.5 * (1.0 - lap) - 0.5e-3) / ((1.0 - lap) - 0.5e-3)
        assert valve.land_openings(beyond)[0] == pytest.approx(half, rel=1e-12)
        assert valve.land_openings(-beyond)[1] == pytest.approx(half, rel=1e-12)


@pytest.mark.parametrize("cls", VALVE_CLASSES)
def test_underlap_opens_both_lands_at_null(cls: type, rng: np.random.Generator) -> None:
    """With underlap lap < 0 both lands are (equally) open at u = 0, so P→T flows without leakage."""
    for lap in rng.uniform(-0.45, -0.05, 8):
        valve = cls(lap=float(lap), null_leakage=0.0)
        pos, neg = valve.land_openings(0.0)
        assert pos > 0.0 and neg > 0.0
        assert pos == pytest.approx(neg, rel=1e-14)
        assert pos == pytest.approx(
            smooth_ramp(-lap, valve.opening_rounding) / smooth_ramp(1 - lap, valve.opening_rounding), rel=1e-12
        )
        assert valve.flows(0.0, 16e6, 4e5, 8e6, 8e6).to_tank > 0.0


@pytest.mark.parametrize("lap", [-0.3, 0.0, 0.2])
@pytest.mark.parametrize("cls", VALVE_CLASSES)
def test_land_openings_reach_one_and_clip(cls: type, lap: float, rng: np.random.Generator) -> None:
    """Land openings are 1 at |u| = 1, 0 on the opposite land, clipped for |u| > 1 and monotone in u."""
    valve = cls(lap=lap)
    assert valve.land_openings(1.0) == (pytest.approx(1.0, rel=1e-14), 0.0)
    assert valve.land_openings(-1.0) == (0.0, pytest.approx(1.0, rel=1e-14))
    for u in rng.uniform(1.0 + 1e-6, 10.0, 10):
        assert valve.land_openings(float(u)) == valve.land_openings(1.0)
        assert valve.land_openings(-float(u)) == valve.land_openings(-1.0)
    us = np.sort(rng.uniform(-1.2, 1.2, 300))
    pos, neg = np.array([valve.land_openings(float(u)) for u in us]).T
    assert np.all(np.diff(pos) >= 0.0) and np.all(np.diff(neg) <= 0.0)
    assert np.all((pos >= 0.0) & (pos <= 1.0)) and np.all((neg >= 0.0) & (neg <= 1.0))


def test_valve_flows_properties_consistent(rng: np.random.Generator) -> None:
    """ValveFlows.into_a/into_b/from_supply/to_tank are the land sums, and supply − tank = into A + into B."""
    for _ in range(N):
        land = rng.uniform(-1e-3, 1e-3, 4)
        f = ValveFlows(*(float(x) for x in land))
        assert f.into_a == pytest.approx(land[0] - land[1], rel=1e-14, abs=1e-20)
        assert f.into_b == pytest.approx(land[2] - land[3], rel=1e-14, abs=1e-20)
        assert f.from_supply == pytest.approx(land[0] + land[2], rel=1e-14, abs=1e-20)
        assert f.to_tank == pytest.approx(land[1] + land[3], rel=1e-14, abs=1e-20)
    valve = ServoValve()
    for u in signed(rng, 0.01, 1.0):
        f = valve.flows(float(u), *pressures(rng))
        assert f.from_supply - f.to_tank == pytest.approx(f.into_a + f.into_b, rel=1e-12, abs=1e-18)


@pytest.mark.parametrize("valve", [ServoValve(), SolenoidValve(), ServoValve(lap=-0.2)], ids=["servo", "sol", "under"])
def test_valve_flows_antisymmetric(valve: ServoValve | SolenoidValve, rng: np.random.Generator) -> None:
    """flows(−u) with A↔B swapped mirrors flows(u): P→A↔P→B and A→T↔B→T exchange."""
    for u in signed(rng, 0.01, 1.2):
        p_s, p_t, p_a, p_b = pressures(rng)
        f = valve.flows(float(u), p_s, p_t, p_a, p_b)
        g = valve.flows(-float(u), p_s, p_t, p_b, p_a)
        assert g.p_to_a == pytest.approx(f.p_to_b, rel=1e-12, abs=1e-18)
        assert g.p_to_b == pytest.approx(f.p_to_a, rel=1e-12, abs=1e-18)
        assert g.a_to_t == pytest.approx(f.b_to_t, rel=1e-12, abs=1e-18)
        assert g.b_to_t == pytest.approx(f.a_to_t, rel=1e-12, abs=1e-18)
        assert f.p_to_a != pytest.approx(f.p_to_b, rel=1e-3)  # the swap is not trivially symmetric


@pytest.mark.parametrize("u", [1.0, 0.5, -0.25, -1.0])
def test_valve_land_flows_hand_values(u: float) -> None:
    """Each land of the default servo valve passes Q_N·o·√(Δp/Δp_N)·(1 + (Δp_t/Δp)²)^(−1/4) + G·Δp.

    Hand calculation from the datasheet numbers (20 L/min at 35 bar per land, 0.3 L/min null leakage at
    70 bar P→T, Δp_t 0.5 bar, 1e-3 edge rounding): the opening of the land u opens is
    o = (|u| − w/2)/(1 − w/2), the other land's is 0; G = 0.3 L/min / 70 bar.
    """
    q_n, dp_n, dp_t, w = 20e-3 / 60.0, 35e5, 0.5e5, 1e-3
    g = 0.3e-3 / 60.0 / 70e5
    p_s, p_t, p_a, p_b = 20e6, 5e5, 13e6, 4e6
    opening = (abs(u) - 0.5 * w) / (1.0 - 0.5 * w)
    pos, neg = (opening, 0.0) if u > 0 else (0.0, opening)

    def land(o: float, dp: float) -> float:
        return q_n * o * math.sqrt(dp / dp_n) * (1.0 + (dp_t / dp) ** 2) ** -0.25 + g * dp

    f = ServoValve().flows(u, p_s, p_t, p_a, p_b)
    assert f.p_to_a == pytest.approx(land(pos, p_s - p_a), rel=1e-9)
    assert f.a_to_t == pytest.approx(land(neg, p_a - p_t), rel=1e-9)
    assert f.p_to_b == pytest.approx(land(neg, p_s - p_b), rel=1e-9)
    assert f.b_to_t == pytest.approx(land(pos, p_b - p_t), rel=1e-9)
    # The open lands carry litres per minute, the closed ones only the leakage (≈ 0.1–0.2 L/min).
    assert max(f.p_to_a, f.p_to_b) > 5.0 * LITRE_PER_MINUTE


def test_servo_valve_omega_is_two_pi_times_bandwidth() -> None:
    """ServoValve.omega [rad/s] is 2π × bandwidth [Hz]: 376.991 rad/s at the default 60 Hz, 157.080 at 25 Hz."""
    assert ServoValve().omega == pytest.approx(376.99111843, rel=1e-10)
    assert ServoValve(bandwidth=25.0).omega == pytest.approx(157.07963268, rel=1e-10)


def test_solenoid_target_thresholds(rng: np.random.Generator) -> None:
    """SolenoidValve.target gives +1 above the threshold, −1 below −threshold, 0 in between (and at ±threshold)."""
    for thr in rng.uniform(0.1, 0.9, 10):
        valve = SolenoidValve(threshold=float(thr))
        assert valve.target(float(thr)) == 0.0 and valve.target(-float(thr)) == 0.0
        for c in rng.uniform(thr + 1e-9, 3.0, 5):
            assert valve.target(float(c)) == 1.0
            assert valve.target(-float(c)) == -1.0
        for c in signed(rng, 0.0, thr * (1 - 1e-9), 5):
            assert valve.target(float(c)) == 0.0


@pytest.mark.parametrize(
    ("cls", "field", "value"),
    [
        (ServoValve, "rated_flow", 0.0),
        (ServoValve, "rated_flow", -1e-4),
        (ServoValve, "rated_flow", math.nan),
        (ServoValve, "rated_pressure_drop", math.inf),
        (ServoValve, "lap", 0.6),
        (ServoValve, "lap", -0.51),
        (ServoValve, "lap", math.nan),
        (ServoValve, "null_leakage", -1e-6),
        (ServoValve, "command_limit", 1.2),
        (ServoValve, "command_limit", 0.0),
        (ServoValve, "damping", 0.0),
        (ServoValve, "damping", -0.5),
        (ServoValve, "bandwidth", math.nan),
        (ServoValve, "opening_rounding", 0.5),
        (ServoValve, "transition_pressure", 0.0),
        (SolenoidValve, "rated_flow", 0.0),
        (SolenoidValve, "rated_flow", math.nan),
        (SolenoidValve, "lap", 0.7),
        (SolenoidValve, "lap", -0.6),
        (SolenoidValve, "switching_time", 0.0),
        (SolenoidValve, "threshold", 1.5),
        (SolenoidValve, "null_leakage_pressure", -1.0),
    ],
)
def test_valve_validation(cls: type, field: str, value: float) -> None:
    """Invalid valve parameters raise ParameterError naming Class.field."""
    raises_field(f"{cls.__name__}.{field}", lambda: cls(**{field: value}))


@pytest.mark.parametrize("cls", VALVE_CLASSES)
def test_valve_accepts_boundary_laps(cls: type) -> None:
    """Laps of exactly ±0.5 are accepted (the range is closed)."""
    for lap in (-0.5, 0.5):
        assert cls(lap=lap).lap == lap


# --- 3. cylinder ---------------------------------------------------------------------
def test_cylinder_areas(rng: np.random.Generator) -> None:
    """A_A = πD²/4, A_B = π(D² − d²)/4, rod area = A_A − A_B = πd²/4."""
    for bore in rng.uniform(0.02, 0.2, N):
        rod = float(bore * rng.uniform(0.2, 0.9))
        c = Cylinder(bore=float(bore), rod=rod)
        assert c.area_a == pytest.approx(math.pi / 4 * bore**2, rel=1e-14)
        assert c.area_b == pytest.approx(math.pi / 4 * (bore**2 - rod**2), rel=1e-14)
        assert c.rod_area == pytest.approx(c.area_a - c.area_b, rel=1e-12)
        assert c.rod_area == pytest.approx(math.pi / 4 * rod**2, rel=1e-14)
    d = Cylinder()
    assert d.area_b / d.area_a == pytest.approx(1 - (22 / 40) ** 2, rel=1e-12)


def test_cylinder_chamber_volumes_linear_and_positive(rng: np.random.Generator) -> None:
    """V_A, V_B are linear in x with slopes A_A and −A_B, and stay positive over [0, S]."""
    c = Cylinder(hose_volume_a=0.0, hose_volume_b=0.0)
    for cyl in (Cylinder(), c):
        for stroke in rng.uniform(0.03, 0.3, 10):
            x1, x2 = np.sort(rng.uniform(0.0, stroke, 2))
            va1, vb1 = cyl.chamber_volumes(float(x1), float(stroke))
            va2, vb2 = cyl.chamber_volumes(float(x2), float(stroke))
            assert (va2 - va1) / (x2 - x1) == pytest.approx(cyl.area_a, rel=1e-8)
            assert (vb2 - vb1) / (x2 - x1) == pytest.approx(-cyl.area_b, rel=1e-8)
            for x in (0.0, float(stroke), *rng.uniform(0.0, stroke, 5)):
                va, vb = cyl.chamber_volumes(float(x), float(stroke))
                assert va > 0.0 and vb > 0.0
            assert cyl.chamber_volumes(0.0, float(stroke))[0] == pytest.approx(
                cyl.dead_volume_a + cyl.hose_volume_a, rel=1e-14
            )
            assert cyl.chamber_volumes(float(stroke), float(stroke))[1] == pytest.approx(
                cyl.dead_volume_b + cyl.hose_volume_b, rel=1e-14
            )


def test_cylinder_friction_odd_and_zero_at_rest(rng: np.random.Generator) -> None:
    """Seal friction (pressure_friction 0) is odd in v, has the sign of v, and is 0 at v = 0."""
    c = Cylinder()
    assert c.friction(0.0, 1e7, 5e6) == 0.0
    for v in signed(rng, 1e-5, 0.5):
        p_a, p_b = rng.uniform(1e5, 2e7, 2)
        f = c.friction(float(v), p_a, p_b)
        assert f == pytest.approx(-c.friction(-float(v), p_a, p_b), rel=1e-14)
        assert math.copysign(1.0, f) == math.copysign(1.0, v)


def test_cylinder_friction_at_high_speed(rng: np.random.Generator) -> None:
    """For |v| ≫ v_s and v_ε friction is b·v + F_c·sign(v)."""
    c = Cylinder()
    for v in signed(rng, 0.08, 1.0):
        expected = c.viscous_friction * v + math.copysign(c.coulomb_friction, v)
        assert c.friction(float(v), 1e6, 1e6) == pytest.approx(expected, rel=1e-6)


def test_cylinder_friction_stribeck_hump(rng: np.random.Generator) -> None:
    """Near v ≈ v_s with F_s > F_c friction exceeds b·v + F_c (Stribeck hump); without it, it does not.

    The hump at v = r·v_s is (220 N − 150 N)·e^(−r²) (hand values: 36.9105, 25.7516, 16.5849 N at r = 0.8,
    1, 1.2); tanh(v/v_ε) ≥ tanh(8) differs from 1 by < 3e-7 there.
    """
    c = Cylinder()
    flat = Cylinder(static_friction=c.coulomb_friction)
    for ratio, hump in ((0.8, 36.910469683), (1.0, 25.751560882), (1.2, 16.584943108)):
        v = ratio * 0.01
        kinetic = 1500.0 * v + 150.0
        excess = c.friction(v, 1e6, 1e6) - kinetic
        assert excess > 0.05 * (220.0 - 150.0)
        assert excess == pytest.approx(hump, rel=1e-5)
        assert flat.friction(v, 1e6, 1e6) <= kinetic * (1 + 1e-12)
    for v in rng.uniform(0.8 * 0.01, 1.2 * 0.01, 10):
        excess = c.friction(float(v), 1e6, 1e6) - (1500.0 * v + 150.0)
        assert 16.58 < excess < 36.92  # the hump decreases monotonically between the tabulated ends
    # The breakaway peak: just above the smoothing velocity friction approaches F_s.
    v = 3 * c.friction_smoothing
    assert c.friction(v, 1e6, 1e6) > c.coulomb_friction + 0.5 * (c.static_friction - c.coulomb_friction)


def test_cylinder_pressure_friction_rises_with_pressure(rng: np.random.Generator) -> None:
    """With pressure_friction > 0 the friction magnitude grows with chamber pressure, by pf·ΔF_pressure."""
    base = Cylinder()
    c = Cylinder(pressure_friction=0.02)
    for v in signed(rng, 0.05, 0.5, 10):
        p1 = float(rng.uniform(1e5, 5e6))
        p2 = p1 + float(rng.uniform(1e6, 1e7))
        f1, f2 = abs(c.friction(float(v), p1, p1)), abs(c.friction(float(v), p2, p2))
        assert f2 > f1
        assert f1 > abs(base.friction(float(v), p1, p1))
        # A_A + A_B = π/4·(2·0.040² − 0.022²) = 2.13314141e-3 m² (hand value for the 40/22 mm cylinder).
        extra = 0.02 * (p2 - p1) * 2.13314141179e-3 * math.tanh(abs(v) / 1e-3)
        assert f2 - f1 == pytest.approx(extra, rel=1e-6)


@pytest.mark.parametrize(
    ("v", "p_a", "p_b", "expected"),
    [
        (0.005, 12e6, 3e6, 566.14848307),
        (-0.002, 2e6, 15e6, -514.38968502),
        (0.01, 8e6, 8e5, 405.83755871),
        (0.0005, 1e7, 1e7, 299.48725415),
    ],
)
def test_cylinder_pressure_friction_hand_values(v: float, p_a: float, p_b: float, expected: float) -> None:
    """At low speed (Stribeck term alive) and p_A ≠ p_B, friction is the hand-computed value.

    Hand calculation for the 40/22 mm cylinder with pressure_friction 0.02: A_A = 1.25663706e-3 m²,
    A_B = 8.76504350e-4 m², L = 0.02·(p_A·A_A + p_B·A_B); F = (150 + L + 70·e^(−(v/0.01)²))·tanh(v/1e-3)
    + 1500·v [N]. E.g. v = 5 mm/s, 12/3 MPa: L = 354.18 N, 504.18 + 70·e^(−0.25) = 558.70 N,
    × tanh(5) = 558.65 N, + 7.5 N = 566.15 N. Swapping A_B for A_A in either term moves it by > 2 N.
    """
    c = Cylinder(pressure_friction=0.02)
    assert c.friction(v, p_a, p_b) == pytest.approx(expected, rel=1e-8)


def test_stop_force_zero_inside_stroke(rng: np.random.Generator) -> None:
    """The end stop exerts no force, stores no energy and dissipates nothing for x ∈ [0, S]."""
    c = Cylinder()
    stroke = 0.08
    for x, v in zip((0.0, stroke, *rng.uniform(0.0, stroke, N)), (1.0, -1.0, *signed(rng, 1e-3, 1.0)), strict=True):
        assert c.stop_force(float(x), float(v), stroke) == (0.0, 0.0, 0.0)


def test_stop_force_pushes_back_and_stores_spring_energy(rng: np.random.Generator) -> None:
    """Beyond the ends the stop pushes the rod back inside (sign) and stores ½·k·δ²; it never pulls."""
    c = Cylinder()
    stroke = 0.08
    for delta, v in zip(log_uniform(rng, 1e-7, 1e-3), signed(rng, 1e-4, 2.0), strict=True):
        x_high = stroke + float(delta)
        d_high = x_high - stroke  # the penetration the float x_high really has
        f_low, e_low, _ = c.stop_force(-float(delta), float(v), stroke)
        f_high, e_high, _ = c.stop_force(x_high, float(v), stroke)
        assert f_low >= 0.0 and f_high <= 0.0
        assert e_low == pytest.approx(0.5 * c.stop_stiffness * delta**2, rel=1e-12)
        assert e_high == pytest.approx(0.5 * c.stop_stiffness * d_high**2, rel=1e-12)
        # At rest inside the contact the force is exactly the spring force.
        assert c.stop_force(-float(delta), 0.0, stroke)[0] == pytest.approx(c.stop_stiffness * delta, rel=1e-12)
        assert c.stop_force(x_high, 0.0, stroke)[0] == pytest.approx(-c.stop_stiffness * d_high, rel=1e-12)
        # Penetrating faster pushes harder (Hunt–Crossley).
        assert c.stop_force(-float(delta), -abs(v), stroke)[0] > c.stop_stiffness * delta
        assert c.stop_force(x_high, abs(v), stroke)[0] < -c.stop_stiffness * d_high


def test_stop_force_only_dissipates_and_balances_energy(rng: np.random.Generator) -> None:
    """Dissipated power ≥ 0 for all penetrations/velocities, and −F·v = dE_spring/dt + P_diss."""
    c = Cylinder()
    stroke = 0.08
    for delta, v in zip(log_uniform(rng, 1e-6, 1e-3, 60), signed(rng, 1e-4, 2.0, 60), strict=True):
        h = 0.1 * delta / abs(v)  # stays inside the contact, where E is exactly quadratic
        for x in (-float(delta), stroke + float(delta)):
            force, _, power = c.stop_force(x, float(v), stroke)
            assert power >= 0.0
            e_plus = c.stop_force(x + v * h, float(v), stroke)[1]
            e_minus = c.stop_force(x - v * h, float(v), stroke)[1]
            de_dt = (e_plus - e_minus) / (2 * h)
            assert -force * v == pytest.approx(de_dt + power, rel=1e-6, abs=1e-7 * (abs(de_dt) + power))


def test_stop_force_continuous_at_contact_onset() -> None:
    """The stop force and energy go to 0 as the penetration δ → 0 (no jump at contact)."""
    c = Cylinder()
    stroke = 0.08
    for v in (-0.5, 0.5):
        for d in (1e-6, 1e-9, 1e-12):
            delta = (stroke + d) - stroke  # representable penetration at both ends
            f_low, e_low, p_low = c.stop_force(-delta, v, stroke)
            f_high, e_high, p_high = c.stop_force(stroke + delta, v, stroke)
            bound = c.stop_stiffness * delta * (1 + c.stop_damping * abs(v))
            assert abs(f_low) <= bound * (1 + 1e-12) and abs(f_high) <= bound * (1 + 1e-12)
            assert e_low <= 0.5 * c.stop_stiffness * delta**2 * (1 + 1e-12)
            assert e_high <= 0.5 * c.stop_stiffness * delta**2 * (1 + 1e-9)
            assert p_low <= bound * abs(v) and p_high <= bound * abs(v)
    assert abs(c.stop_force(-1e-12, -0.5, stroke)[0]) < 1e-3


@pytest.mark.parametrize(
    ("field", "kwargs"),
    [
        ("Cylinder.rod", {"rod": 0.040}),
        ("Cylinder.rod", {"rod": 0.05}),
        ("Cylinder.rod", {"rod": math.nan}),
        ("Cylinder.dead_volume_a", {"dead_volume_a": 0.0}),
        ("Cylinder.dead_volume_b", {"dead_volume_b": 0.0}),
        ("Cylinder.static_friction", {"static_friction": 100.0}),
        ("Cylinder.bore", {"bore": math.nan}),
        ("Cylinder.coulomb_friction", {"coulomb_friction": -1.0}),
        ("Cylinder.stop_stiffness", {"stop_stiffness": 0.0}),
        ("Cylinder.stop_damping", {"stop_damping": math.nan}),
        ("Cylinder.hose_volume_a", {"hose_volume_a": -1e-6}),
    ],
)
def test_cylinder_validation(field: str, kwargs: dict[str, float]) -> None:
    """Non-physical cylinder parameters raise ParameterError naming the field."""
    raises_field(field, lambda: Cylinder(**kwargs))


# --- 4. rotary motor -----------------------------------------------------------------
def test_motor_default_displacement() -> None:
    """The default motor displaces 10 cm³ per revolution."""
    m = RotaryMotor()
    assert m.displacement * 2 * math.pi == pytest.approx(10e-6, rel=1e-12)


def test_motor_friction_odd_with_viscous_slope(rng: np.random.Generator) -> None:
    """Motor friction is odd, 0 at rest, and its slope is the viscous coefficient at speed (T_c + b·ω)."""
    m = RotaryMotor()
    assert m.friction(0.0) == 0.0
    for w in signed(rng, 1e-3, 100.0):
        assert m.friction(-float(w)) == pytest.approx(-m.friction(float(w)), rel=1e-14)
        assert math.copysign(1.0, m.friction(float(w))) == math.copysign(1.0, w)
    for w in signed(rng, 0.5, 100.0, 10):
        h = 1e-4
        slope = (m.friction(float(w) + h) - m.friction(float(w) - h)) / (2 * h)
        assert slope == pytest.approx(m.viscous_friction, rel=1e-6)
        assert m.friction(float(w)) == pytest.approx(
            math.copysign(m.coulomb_friction, w) + m.viscous_friction * w, rel=1e-9
        )


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("displacement", 0.0),
        ("displacement", math.nan),
        ("chamber_volume_a", -1e-5),
        ("friction_smoothing", 0.0),
        ("coulomb_friction", -0.1),
        ("viscous_friction", math.inf),
        ("internal_leakage", -1e-13),
    ],
)
def test_motor_validation(field: str, value: float) -> None:
    """Invalid motor parameters raise ParameterError naming RotaryMotor.field."""
    raises_field(f"RotaryMotor.{field}", lambda: RotaryMotor(**{field: value}))


# --- 5. fluid ------------------------------------------------------------------------
def test_fluid_series_bulk_modulus_without_air(rng: np.random.Generator) -> None:
    """Without air, β_eff = 1/(1/β_oil + 1/β_wall) at high pressure (floor factor ≈ 1)."""
    for beta, wall in zip(rng.uniform(1e9, 3e9, 10), rng.uniform(3e8, 5e9, 10), strict=True):
        fluid = Fluid(bulk_modulus=float(beta))
        for p in rng.uniform(2 * MPA, 30 * MPA, 4):
            expected = 1.0 / (1.0 / beta + 1.0 / wall)
            assert fluid.effective_bulk_modulus(float(p), float(wall)) == pytest.approx(expected, rel=1e-12)


def test_fluid_air_softens_at_low_pressure(rng: np.random.Generator) -> None:
    """With air the bulk modulus rises monotonically with p, is far below β_oil at low p and → β_oil at high p."""
    for air in rng.uniform(0.002, 0.2, 6):
        for n in (1.0, 1.4):
            fluid = Fluid(air_fraction=float(air), polytropic_index=n)
            ps = np.geomspace(5e3, 2e8, 400)
            beta = np.array([fluid.fluid_bulk_modulus(float(p)) for p in ps])
            assert np.all(np.diff(beta) > 0.0)
            assert np.all(beta < fluid.bulk_modulus)
            assert fluid.fluid_bulk_modulus(ATMOSPHERIC_PRESSURE) < 0.1 * fluid.bulk_modulus
            assert fluid.fluid_bulk_modulus(2e8) > 0.99 * fluid.bulk_modulus
            eff = np.array([fluid.effective_bulk_modulus(float(p), 2e9) for p in ps])
            assert np.all(np.diff(eff) > 0.0)
            assert eff[-1] == pytest.approx(1 / (1 / fluid.bulk_modulus + 1 / 2e9), rel=0.01)


def test_fluid_air_model_matches_mixture_compressibility(rng: np.random.Generator) -> None:
    """β(p) = −V·dp/dV of oil plus polytropic air (volume a·(p_a/p)^(1/n) per unit oil), by finite differences."""
    for air, n in zip(rng.uniform(0.005, 0.2, 8), rng.uniform(1.0, 1.4, 8), strict=True):
        fluid = Fluid(air_fraction=float(air), polytropic_index=float(n))
        p = float(rng.uniform(2e5, 2e7))

        def volume(q: float, p: float = p, a: float = float(air), m: float = float(n), b: float = fluid.bulk_modulus):
            # Oil of tangent bulk modulus β (unit volume at p) plus the air's polytropic volume.
            return math.exp(-(q - p) / b) + a * (ATMOSPHERIC_PRESSURE / q) ** (1.0 / m)

        h = 1e-4 * p
        dv = (volume(p + h) - volume(p - h)) / (2 * h)
        assert fluid.fluid_bulk_modulus(p) == pytest.approx(-volume(p) / dv, rel=1e-6)


def test_fluid_floor_factor(rng: np.random.Generator) -> None:
    """floor_factor is 0 at/below vapour pressure, in (0, 1) just above, ≈ 1 far above, monotone."""
    fluid = Fluid()
    assert fluid.floor_factor(fluid.vapour_pressure) == 0.0
    for p in rng.uniform(0.0, fluid.vapour_pressure, 10):
        assert fluid.floor_factor(float(p)) == 0.0
    assert 0.0 < fluid.floor_factor(fluid.vapour_pressure + 1.0) < 1e-3
    assert fluid.floor_factor(fluid.vapour_pressure + 20 * fluid.cavitation_width) == pytest.approx(1.0, abs=1e-8)
    assert fluid.floor_factor(1e6) == pytest.approx(1.0, abs=1e-12)
    ps = np.sort(rng.uniform(fluid.vapour_pressure, 5e5, 300))
    ff = np.array([fluid.floor_factor(float(p)) for p in ps])
    assert np.all(np.diff(ff) >= 0.0) and np.all((ff >= 0.0) & (ff <= 1.0))


def test_fluid_effective_bulk_modulus_never_negative(rng: np.random.Generator) -> None:
    """effective_bulk_modulus ≥ 0 for any pressure, including ≤ 0 and below vapour pressure, with and without air."""
    for fluid in (Fluid(), Fluid(air_fraction=0.05), Fluid.water_glycol()):
        for p in np.concatenate([rng.uniform(-1e6, 1e4, 30), rng.uniform(1e4, 3e7, 30), [0.0, -1.0]]):
            beta = fluid.effective_bulk_modulus(float(p), 1.5e9)
            assert math.isfinite(beta) and beta >= 0.0
        assert fluid.effective_bulk_modulus(fluid.vapour_pressure * 0.5, 1.5e9) == 0.0


def test_water_glycol_values() -> None:
    """Fluid.water_glycol() has 1060 kg/m³, 3.0 GPa, p_v = 10 kPa and no air."""
    wg = Fluid.water_glycol()
    assert wg.density == 1060.0
    assert wg.bulk_modulus == 3.0e9
    assert wg.vapour_pressure == 1.0e4
    assert wg.air_fraction == 0.0
    assert wg.atmospheric_pressure == ATMOSPHERIC_PRESSURE


def test_fluid_defaults_mineral_oil() -> None:
    """The default fluid is HLP 46-like: 870 kg/m³, β 1.4–1.8 GPa, no air, p_v a few kPa."""
    f = Fluid()
    assert f.density == 870.0
    assert 1.4e9 <= f.bulk_modulus <= 1.8e9
    assert f.air_fraction == 0.0
    assert 0.0 < f.vapour_pressure < 1e4


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("bulk_modulus", 0.0),
        ("bulk_modulus", -1e9),
        ("bulk_modulus", math.nan),
        ("air_fraction", 0.21),
        ("air_fraction", -0.01),
        ("air_fraction", math.nan),
        ("density", math.nan),
        ("vapour_pressure", -1.0),
        ("cavitation_width", 0.0),
    ],
)
def test_fluid_validation(field: str, value: float) -> None:
    """Invalid fluid parameters raise ParameterError naming Fluid.field."""
    raises_field(f"Fluid.{field}", lambda: Fluid(**{field: value}))


# --- 6. supply -----------------------------------------------------------------------
def test_pump_flow_compensator(rng: np.random.Generator) -> None:
    """Pump flow is max_flow well below the band, 0 at/above the setting, non-increasing and continuous."""
    pump = PumpSource()
    pc, band = pump.compensator_pressure, pump.compensator_band
    for p in rng.uniform(pump.tank_pressure, pc - band - 2 * pump.pressure_rounding, N):
        assert pump.pump_flow(float(p)) == pytest.approx(pump.max_flow, rel=1e-12)
    for p in (pc, *rng.uniform(pc, pc + 1e7, N)):
        assert pump.pump_flow(float(p)) == 0.0
    ps = np.linspace(pc - 3 * band, pc + 0.5 * band, 4001)
    q = np.array([pump.pump_flow(float(p)) for p in ps])
    assert np.all(np.diff(q) <= 0.0)
    step = ps[1] - ps[0]
    assert np.max(np.abs(np.diff(q))) <= 1.01 * pump.max_flow / band * step
    mid = pc - 0.5 * band
    assert pump.pump_flow(mid) == pytest.approx((0.5 - 0.5 * pump.pressure_rounding / band) * pump.max_flow, rel=1e-9)


def test_relief_flow(rng: np.random.Generator) -> None:
    """Relief flow is 0 below cracking and ≈ conductance·(p − p_crack) well above it."""
    pump = PumpSource()
    pr = pump.relief_pressure
    for p in (pr, *rng.uniform(pump.tank_pressure, pr, N)):
        assert pump.relief_flow(float(p)) == 0.0
    for p in rng.uniform(pr + 1e6, pr + 5e6, N):
        assert pump.relief_flow(float(p)) == pytest.approx(pump.relief_conductance * (p - pr), rel=0.011)
        assert pump.relief_flow(float(p)) == pytest.approx(
            pump.relief_conductance * (p - pr - 0.5 * pump.pressure_rounding), rel=1e-12
        )
    ps = np.sort(rng.uniform(pr - 1e5, pr + 1e5, 300))
    q = np.array([pump.relief_flow(float(p)) for p in ps])
    assert np.all(np.diff(q) >= 0.0)


def test_pump_source_validation() -> None:
    """Inconsistent pump pressures raise ParameterError naming the PumpSource field."""
    raises_field("PumpSource.compensator_pressure", lambda: PumpSource(compensator_pressure=2e5))
    raises_field(
        "PumpSource.compensator_pressure",
        lambda: PumpSource(compensator_pressure=8e5, compensator_band=5e5, tank_pressure=4e5),
    )
    raises_field("PumpSource.relief_pressure", lambda: PumpSource(relief_pressure=15e6))
    raises_field("PumpSource.relief_pressure", lambda: PumpSource(relief_pressure=PumpSource().compensator_pressure))
    raises_field("PumpSource.max_flow", lambda: PumpSource(max_flow=0.0))
    raises_field("PumpSource.line_volume", lambda: PumpSource(line_volume=math.nan))


@pytest.mark.parametrize("n", [1.4, 1.0])
def test_accumulator_oil_volume_and_compliance(n: float, rng: np.random.Generator) -> None:
    """Oil volume is 0 up to the precharge, then increasing; compliance = dV_oil/dp by finite differences."""
    acc = Accumulator(polytropic_index=n)
    p0 = acc.precharge_pressure
    for p in (p0, *rng.uniform(1e5, p0, 10)):
        assert acc.oil_volume(float(p)) == 0.0 and acc.compliance(float(p)) == 0.0
    ps = np.sort(rng.uniform(p0 * (1 + 1e-6), 25e6, 200))
    v = np.array([acc.oil_volume(float(p)) for p in ps])
    assert np.all(np.diff(v) > 0.0) and np.all(v > 0.0) and np.all(v < acc.gas_volume)
    for p in rng.uniform(1.01 * p0, 25e6, 20):
        h = 1e-5 * p
        fd = (acc.oil_volume(p + h) - acc.oil_volume(p - h)) / (2 * h)
        assert acc.compliance(float(p)) == pytest.approx(fd, rel=1e-6)
    # Gas law: p·(V0 − V_oil)^n = p0·V0^n.
    for p in rng.uniform(p0, 25e6, 5):
        assert p * (acc.gas_volume - acc.oil_volume(float(p))) ** n == pytest.approx(p0 * acc.gas_volume**n, rel=1e-10)


@pytest.mark.parametrize("n", [1.4, 1.0])
def test_accumulator_stored_energy_is_integral(n: float, rng: np.random.Generator) -> None:
    """stored_energy(p) = ∫_{p0}^{p} (p' − p_ref)·compliance(p') dp' (numerical quadrature)."""
    acc = Accumulator(polytropic_index=n, gas_volume=float(rng.uniform(0.2e-3, 2e-3)))
    p0 = acc.precharge_pressure
    assert acc.stored_energy(0.9 * p0, ATMOSPHERIC_PRESSURE) == 0.0
    for p in rng.uniform(1.01 * p0, 25e6, 8):
        expected, _ = quad(lambda q: (q - ATMOSPHERIC_PRESSURE) * acc.compliance(q), p0, float(p), epsrel=1e-12)
        assert acc.stored_energy(float(p), ATMOSPHERIC_PRESSURE) == pytest.approx(expected, rel=1e-8)
        assert expected > 0.0


@pytest.mark.parametrize("field", ["gas_volume", "precharge_pressure", "polytropic_index"])
def test_accumulator_validation(field: str) -> None:
    """Non-positive or NaN accumulator parameters raise ParameterError naming Accumulator.field."""
    raises_field(f"Accumulator.{field}", lambda: Accumulator(**{field: 0.0}))
    raises_field(f"Accumulator.{field}", lambda: Accumulator(**{field: math.nan}))


# --- 7. circuit parameters -----------------------------------------------------------
def test_default_hydraulics_plausible() -> None:
    """The default circuit fits a 16–21 MPa mining manipulator: 16/19 MPa gauge settings, 40/22 mm, 20 L/min."""
    h = default_hydraulics()
    atm = h.fluid.atmospheric_pressure
    assert h.supply.compensator_pressure - atm == pytest.approx(16e6, rel=1e-12)
    assert h.supply.relief_pressure - atm == pytest.approx(19e6, rel=1e-12)
    relief_full = h.supply.relief_pressure + h.supply.max_flow / h.supply.relief_conductance - atm
    assert 16e6 <= relief_full <= 21.5e6
    assert 1e5 <= h.supply.tank_pressure - atm <= 1e6
    for cyl in h.cylinders:
        assert cyl.bore == pytest.approx(0.040) and cyl.rod == pytest.approx(0.022)
    for valve in h.valves[:2]:
        assert valve.rated_flow == pytest.approx(20.0 * LITRE_PER_MINUTE, rel=1e-12)
        assert valve.rated_pressure_drop == pytest.approx(35e5)
    assert 1.0 * LITRE_PER_MINUTE <= h.roll_valve.rated_flow <= 20.0 * LITRE_PER_MINUTE
    for valve in h.valves:
        assert 0.0 < valve.null_leakage < 0.05 * valve.rated_flow
    assert h.roll_motor.displacement * 2 * math.pi == pytest.approx(10e-6)
    assert h.fluid == Fluid() and h.supply.tank_pressure > h.fluid.vapour_pressure
    assert default_hydraulics() == h


LOSS_FIELDS = {
    "cyl": {
        "coulomb_friction",
        "static_friction",
        "viscous_friction",
        "pressure_friction",
        "internal_leakage",
        "external_leakage",
    },
    "motor": {"coulomb_friction", "viscous_friction", "internal_leakage", "external_leakage"},
    "valve": {"null_leakage"},
}


def test_lossless_zeroes_only_losses() -> None:
    """lossless() zeroes friction, leakage and null leakage on every element and leaves every other field equal."""
    h = HydraulicParameters(
        fluid=Fluid(air_fraction=0.01),
        supply=PumpSource(accumulator=Accumulator()),
        pitch_valve=ServoValve(lap=0.05, bandwidth=80.0),
        swing_valve=SolenoidValve(),
        pitch_cylinder=Cylinder(pressure_friction=0.01, bore=0.05),
        swing_cylinder=Cylinder(static_friction=300.0),
    )
    lo = h.lossless()
    assert lo.fluid == h.fluid and lo.supply == h.supply
    pairs = [
        (h.pitch_valve, lo.pitch_valve, "valve"),
        (h.swing_valve, lo.swing_valve, "valve"),
        (h.roll_valve, lo.roll_valve, "valve"),
        (h.pitch_cylinder, lo.pitch_cylinder, "cyl"),
        (h.swing_cylinder, lo.swing_cylinder, "cyl"),
        (h.roll_motor, lo.roll_motor, "motor"),
    ]
    for before, after, kind in pairs:
        assert type(after) is type(before)
        b, a = dataclasses.asdict(before), dataclasses.asdict(after)
        losses = LOSS_FIELDS[kind]
        assert losses <= set(b)
        assert any(b[f] != 0.0 for f in losses)  # the original had losses to remove
        assert all(a[f] == 0.0 for f in losses)
        assert {k: v for k, v in a.items() if k not in losses} == {k: v for k, v in b.items() if k not in losses}
    # No friction and no null flow left.
    assert lo.pitch_cylinder.friction(0.3, 1e7, 1e7) == 0.0
    assert lo.roll_motor.friction(5.0) == 0.0
    assert lo.pitch_valve.flows(0.0, 16e6, 4e5, 8e6, 8e6).from_supply == 0.0


@pytest.mark.parametrize(
    "name",
    ["fluid", "supply", "pitch_valve", "swing_valve", "roll_valve", "pitch_cylinder", "swing_cylinder", "roll_motor"],
)
def test_hydraulic_parameters_reject_wrong_types(name: str) -> None:
    """An element of the wrong type raises ArgumentTypeError naming HydraulicParameters.<field> and the type given."""
    wrong = RotaryMotor() if name != "roll_motor" else Cylinder()
    field = f"HydraulicParameters.{name}"
    raises_field(field, lambda: HydraulicParameters(**{name: wrong}), ArgumentTypeError)
    raises_field(field, lambda: HydraulicParameters(**{name: None}), ArgumentTypeError)
    with pytest.raises(ArgumentTypeError, match=f"{field} must be .*; got {type(wrong).__name__} "):
        HydraulicParameters(**{name: wrong})


def test_hydraulic_parameters_refuse_tank_below_vapour_pressure() -> None:
    """A tank pressure at or below the fluid's vapour pressure is refused (PumpSource.tank_pressure)."""
    raises_field(
        "PumpSource.tank_pressure",
        lambda: HydraulicParameters(fluid=Fluid(vapour_pressure=5e4), supply=PumpSource(tank_pressure=4e4)),
    )
    raises_field(
        "PumpSource.tank_pressure",
        lambda: HydraulicParameters(fluid=Fluid(vapour_pressure=5e4), supply=PumpSource(tank_pressure=5e4)),
    )
    ok = HydraulicParameters(fluid=Fluid(vapour_pressure=5e4), supply=PumpSource(tank_pressure=6e4))
    assert ok.supply.tank_pressure == 6e4


# --- 8. feedforward command ----------------------------------------------------------
def ideal_valve(rated_flow: float, lap: float = 0.0, opening_rounding: float = 1e-9) -> ServoValve:
    """A valve whose land law is the pure turbulent orifice: no null leakage, Δp_t = 1 Pa, sharp edges."""
    return ServoValve(
        rated_flow=rated_flow,
        null_leakage=0.0,
        transition_pressure=1.0,
        opening_rounding=opening_rounding,
        lap=lap,
    )


def ideal_circuit(**valves: ServoValve) -> HydraulicParameters:
    """The default circuit with ideal valves on every axis (overridable per axis)."""
    h = default_hydraulics()
    fields = {
        "pitch_valve": ideal_valve(h.pitch_valve.rated_flow),
        "swing_valve": ideal_valve(h.swing_valve.rated_flow),
        "roll_valve": ideal_valve(h.roll_valve.rated_flow),
    }
    fields.update(valves)
    return dataclasses.replace(h, **fields)


def actuator_areas(h: HydraulicParameters, axis: int) -> tuple[float, float, float]:
    """(A_A, A_B, A_rod) of a cylinder axis, (D_m, D_m, 0) of the motor."""
    if axis < 2:
        cyl = h.cylinders[axis]
        return cyl.area_a, cyl.area_b, cyl.rod_area
    d_m = h.roll_motor.displacement
    return d_m, d_m, 0.0


def replay_pressures(h: HydraulicParameters, axis: int, u: float, velocity: float, p_s: float) -> tuple[float, float]:
    """Port pressures (p_A, p_B) at which the valve's own land law passes the steady flows A_A·v and A_B·v."""
    valve = h.valves[axis]
    p_t = h.supply.tank_pressure
    a_a, a_b, _ = actuator_areas(h, axis)
    q_a, q_b = a_a * velocity, a_b * velocity
    low, high = -1e9, p_s + 1e9
    # A steadily moving actuator takes Q_A into A and returns Q_B out of B (both signs of v).
    p_a = brentq(lambda p: valve.flows(u, p_s, p_t, p, p_t).into_a - q_a, low, high, xtol=1e-7, rtol=1e-15)
    p_b = brentq(lambda p: valve.flows(u, p_s, p_t, p_a, p).into_b + q_b, low, high, xtol=1e-7, rtol=1e-15)
    return p_a, p_b


def replay_force(h: HydraulicParameters, axis: int, u: float, velocity: float, p_s: float) -> float:
    """Actuator force F = p_A·A_A − p_B·A_B − p_atm·A_rod at the replayed port pressures."""
    a_a, a_b, a_r = actuator_areas(h, axis)
    p_a, p_b = replay_pressures(h, axis, u, velocity, p_s)
    return p_a * a_a - p_b * a_b - h.fluid.atmospheric_pressure * a_r


AXIS_RANGES = {
    0: ((0.004, 0.08), (1e3, 1.6e4)),
    1: ((0.004, 0.08), (1e3, 1.6e4)),
    2: ((2.0, 60.0), (1.0, 20.0)),
}
"""Per axis: (speed magnitude range, force/torque magnitude range) for the feedforward samples."""


def feasible_pairs(h: HydraulicParameters, axis: int, rng: np.random.Generator, n: int = 12) -> list[tuple]:
    """Seeded (force, velocity, u) within capability: |u| < 0.98 and no chamber below vapour pressure.

    Overrunning loads at speed would need a negative absolute meter-in pressure
    (cavitation); those draws are rejected, as are unreachable ones.
    """
    (v_lo, v_hi), (f_lo, f_hi) = AXIS_RANGES[axis]
    p_s = h.supply.compensator_pressure
    out: list[tuple] = []
    while len(out) < n:
        v = float(signed(rng, v_lo, v_hi, 1)[0])
        f = float(signed(rng, f_lo, f_hi, 1)[0])
        u = h.feedforward_command(axis, f, v)
        if abs(u) < 0.98 and min(replay_pressures(h, axis, u, v, p_s)) > h.fluid.vapour_pressure:
            out.append((f, v, u))
    return out


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_feedforward_command_reproduces_force(axis: int, rng: np.random.Generator) -> None:
    """Replaying the feedforward command through the valve + actuator statics gives back the force (1e-3 rel)."""
    h = ideal_circuit()
    samples = feasible_pairs(h, axis, rng)
    assert any(v > 0 for _, v, _ in samples) and any(v < 0 for _, v, _ in samples)
    assert any(f > 0 for f, _, _ in samples) and any(f < 0 for f, _, _ in samples)
    for force, velocity, u in samples:
        assert math.copysign(1.0, u) == math.copysign(1.0, velocity)
        replayed = replay_force(h, axis, u, velocity, h.supply.compensator_pressure)
        assert replayed == pytest.approx(force, rel=1e-3)


def test_feedforward_command_with_explicit_supply_pressure(rng: np.random.Generator) -> None:
    """With supply_pressure given, the command reproduces the force at that supply pressure."""
    h = ideal_circuit()
    for _ in range(8):
        p_s = float(rng.uniform(10e6, 20e6))
        v = float(signed(rng, 0.01, 0.05, 1)[0])
        f = float(rng.uniform(1e3, 5e3))
        u = h.feedforward_command(0, f, v, supply_pressure=p_s)
        assert abs(u) < 1.0
        assert replay_force(h, 0, u, v, p_s) == pytest.approx(f, rel=1e-3)
        assert u != pytest.approx(h.feedforward_command(0, f, v), rel=1e-6)


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_feedforward_command_saturates_and_rests(axis: int, rng: np.random.Generator) -> None:
    """The command is ±1 (sign of v) when the force is unreachable, and 0 at v = 0."""
    h = default_hydraulics()
    (v_lo, v_hi), (f_lo, f_hi) = AXIS_RANGES[axis]
    p_s = h.supply.compensator_pressure
    if axis < 2:
        stall_out, stall_in = p_s * h.cylinders[axis].area_a, p_s * h.cylinders[axis].area_b
    else:
        stall_out = stall_in = p_s * h.roll_motor.displacement
    for v in rng.uniform(v_lo, v_hi, 8):
        assert h.feedforward_command(axis, 1.05 * stall_out, float(v)) == 1.0
        assert h.feedforward_command(axis, -1.05 * stall_in, -float(v)) == -1.0
        # Far too fast for the valve even without load.
        assert h.feedforward_command(axis, 0.0, 1000.0 * float(v)) == 1.0
    for f in signed(rng, f_lo, f_hi, 8):
        assert h.feedforward_command(axis, float(f), 0.0) == 0.0


def test_feedforward_command_invalid_axis() -> None:
    """An axis other than 0, 1, 2 raises UsageError (misuse, not a physical value) naming 'axis'."""
    h = default_hydraulics()
    for axis in (-1, 3, 7):
        raises_field("axis", lambda a=axis: h.feedforward_command(a, 100.0, 0.01), UsageError)


def test_feedforward_command_overlapped_valve_reproduces_force(rng: np.random.Generator) -> None:
    """With an overlapped valve (lap 0.2) the feedforward command still reproduces the force."""
    h = ideal_circuit(pitch_valve=ideal_valve(20.0 * LITRE_PER_MINUTE, lap=0.2))
    for force, velocity, u in feasible_pairs(h, 0, rng, n=6):
        assert replay_force(h, 0, u, velocity, h.supply.compensator_pressure) == pytest.approx(force, rel=1e-3)


def test_feedforward_command_default_rounding_reproduces_force() -> None:
    """With the default edge rounding (1e-3) the feedforward command reproduces a light load at 10 mm/s."""
    h = ideal_circuit(pitch_valve=ideal_valve(20.0 * LITRE_PER_MINUTE, opening_rounding=1e-3))
    for force, velocity in ((5e3, 0.01), (-3e3, -0.02)):
        u = h.feedforward_command(0, force, velocity)
        assert replay_force(h, 0, u, velocity, h.supply.compensator_pressure) == pytest.approx(force, rel=1e-3)


def test_feedforward_command_overrunning_load_meters_out() -> None:
    """A pulling load while extending: chamber A would cavitate, so the B→T land alone sets the speed."""
    h = ideal_circuit()
    cyl, valve = h.pitch_cylinder, h.pitch_valve
    p_v, p_t, p_atm = h.fluid.vapour_pressure, h.supply.tank_pressure, h.fluid.atmospheric_pressure
    for force, velocity in ((-15000.0, 0.05), (-12000.0, 0.02)):
        u = h.feedforward_command(0, force, velocity)
        assert 0.0 < u < 1.0
        opening = valve.land_openings(u)[0]
        p_b = (p_v * cyl.area_a - p_atm * cyl.rod_area - force) / cyl.area_b
        q_b = valve.conductance * opening * math.sqrt(p_b - p_t)
        assert q_b == pytest.approx(cyl.area_b * velocity, rel=1e-3)


def test_command_for_opening_inverts_land_openings() -> None:
    """command_for_opening is the exact inverse of land_openings for laps of both signs and any rounding."""
    for lap, rounding in ((0.0, 1e-3), (0.15, 1e-2), (-0.05, 1e-3), (0.0, 0.2)):
        valve = ServoValve(lap=lap, opening_rounding=rounding)
        for opening in (1e-6, 1e-4, 0.003, 0.2, 0.7, 0.999):
            u = valve.command_for_opening(opening)
            if lap < 0.0 and opening < valve.land_openings(0.0)[0]:
                continue
            assert valve.land_openings(u)[0] == pytest.approx(opening, rel=1e-9)


@pytest.mark.parametrize("lap", [-0.2, 0.0, 0.1])
def test_command_for_opening_clips_its_argument(lap: float) -> None:
    """Openings outside [0, 1] are clipped: below 0 gives the closed spool max(0, lap), above 1 the full stroke 1."""
    valve = ServoValve(lap=lap)
    for opening in (-0.3, -1e-9, 0.0):
        assert valve.command_for_opening(opening) == max(0.0, lap)
    for opening in (1.0, 1.0 + 1e-9, 7.0):
        assert valve.command_for_opening(opening) == pytest.approx(1.0, abs=1e-15)

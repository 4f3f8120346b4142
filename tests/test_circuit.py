"""The circuit written once: packed layout, node equations and equilibrium, for the wrist and other circuits.

Runs compiled and, with ``NUMBA_DISABLE_JIT=1`` (``make nojit``), as plain Python.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from wristdyn import state
from wristdyn.hydraulics import Accumulator, Cylinder, RotaryMotor, ServoValve, default_hydraulics
from wristdyn.hydraulics.circuit import circuit, stored_volume
from wristdyn.hydraulics.equilibrium import EQ_INFEASIBLE, EQ_OK, solve_equilibrium
from wristdyn.hydraulics.layout import Actuator, pack_circuit, pack_wrist_circuit

pytestmark = pytest.mark.nojit  # also run as plain Python by `make nojit` (NUMBA_DISABLE_JIT=1)

SEED = 20261216
STROKES = (0.12, 0.1)
"""Cylinder strokes [m] of the test circuits (the wrist's are of this size)."""
N_QUADRATURES = len(state.QUADRATURES)


def _offsets(n: int) -> dict[str, int]:
    """The state layout of n actuators, by hand: s, ṡ, z_S, chambers, u, u̇, quadratures."""
    return {"rate": n, "supply": 2 * n, "chamber": 2 * n + 1, "spool": 4 * n + 1, "spool_rate": 5 * n + 1}


def _evaluate(row: np.ndarray, x: np.ndarray, cmd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    n = len(cmd)
    dx = np.full(len(x), np.nan)
    dx[:n] = dx[n : 2 * n] = 0.0  # the mechanics' entries, which the circuit leaves alone
    n_out = 64
    out = np.zeros(n_out)
    circuit(row, 0, x, cmd, dx, out, True)
    return dx, out


def _random_actuator_state(rng: np.random.Generator, stroke: float) -> tuple[float, float, float, float, float, float]:
    """(s, ṡ, p_A, p_B, u, u̇) with the spool well open (u ∈ (0.2, 0.9)) and the rod inside its stroke."""
    return (
        rng.uniform(0.2, 0.8) * stroke,
        rng.uniform(-0.05, 0.05),
        rng.uniform(2e6, 1.2e7),
        rng.uniform(2e6, 1.2e7),
        rng.uniform(0.2, 0.9),
        rng.uniform(-20.0, 20.0),
    )


def _state(p_v: float, p_s: float, actuators: list[tuple[float, ...]]) -> tuple[np.ndarray, np.ndarray]:
    """The state of n actuators laid out by hand, and a command."""
    n = len(actuators)
    o = _offsets(n)
    x = np.zeros(6 * n + 1 + N_QUADRATURES)
    x[o["supply"]] = math.log(p_s - p_v)
    for i, (s, sd, pa, pb, u, ud) in enumerate(actuators):
        x[i], x[o["rate"] + i] = s, sd
        x[o["chamber"] + 2 * i] = math.log(pa - p_v)
        x[o["chamber"] + 2 * i + 1] = math.log(pb - p_v)
        x[o["spool"] + i], x[o["spool_rate"] + i] = u, ud
    return x, np.array([0.3 + 0.1 * i for i in range(n)])


def test_state_offsets_follow_the_layout_for_any_number_of_actuators() -> None:
    """state_offsets(n) is the hand layout for n = 1…5, and n = 3 gives the wrist's IX_* values (6, 7, 13, 16, 19)."""
    for n in range(1, 6):
        got = state.state_offsets(n)
        hand = _offsets(n)
        assert (got.rate, got.supply, got.chamber, got.spool, got.spool_rate) == tuple(hand.values())
        assert got.quadrature == 6 * n + 1 and got.length == 6 * n + 1 + 14
    assert (state.IX_PS, state.IX_P, state.IX_U, state.IX_UD, state.N_CORE, state.N_STATE) == (6, 7, 13, 16, 19, 33)


def test_circuit_matches_hand_formulas_at_a_random_state() -> None:
    """Pitch land flows, net chamber flows, chamber rates and the rod force equal the textbook formulas.

    With the spool open towards A (u ∈ (0.2, 0.9), zero lap), P→A and B→T are orifices of K·opening
    (opening = (u − w/2)/(1 − w/2) past the rounded edge) in parallel with the null leakage G; A→T and
    P→B are the leakage alone. Net flow into A: Q_PA − Q_AT − k_int·(p_A − p_B) − A_A·ẋ; dz_A/dt =
    β/(p_A − p_v)/V_A · Q_net with 1/β = 1/β_oil + 1/β_wall; F_hyd = p_A·A_A − p_B·A_B − p_atm·A_R.
    """
    rng = np.random.default_rng(SEED)
    h = default_hydraulics()
    row = pack_wrist_circuit(h, STROKES)
    p_v, p_t, p_atm = h.fluid.vapour_pressure, h.supply.tank_pressure, h.fluid.atmospheric_pressure
    p_s = rng.uniform(1.3e7, 1.6e7)
    axes = [_random_actuator_state(rng, STROKES[0]), _random_actuator_state(rng, STROKES[1])]
    axes.append(_random_actuator_state(rng, 1.0))
    x, cmd = _state(p_v, p_s, axes)
    dx, out = _evaluate(row, x, cmd)
    s, sd, pa, pb, u, _ = axes[0]
    valve, cyl = h.pitch_valve, h.pitch_cylinder
    w = valve.opening_rounding
    opening = (u - 0.5 * w) / (1.0 - 0.5 * w)
    k, g, dp_t = valve.conductance * opening, valve.leakage_conductance, valve.transition_pressure

    def orifice(dp: float) -> float:
        return k * dp / (dp * dp + dp_t * dp_t) ** 0.25 + g * dp

    q_pa, q_at, q_pb, q_bt = orifice(p_s - pa), g * (pa - p_t), g * (p_s - pb), orifice(pb - p_t)
    np.testing.assert_allclose(out[5], q_pa - q_at, rtol=1e-12)  # pitch_flow_a
    np.testing.assert_allclose(out[6], q_pb - q_bt, rtol=1e-12)  # pitch_flow_b
    area_a, area_b = math.pi * cyl.bore**2 / 4.0, math.pi * (cyl.bore**2 - cyl.rod**2) / 4.0
    net_a = q_pa - q_at - cyl.internal_leakage * (pa - pb) - area_a * sd
    net_b = q_pb - q_bt + cyl.internal_leakage * (pa - pb) - cyl.external_leakage * (pb - p_atm) + area_b * sd
    scale = abs(q_pa) + abs(area_a * sd)
    assert abs(out[0] - net_a) <= 1e-12 * scale and abs(out[1] - net_b) <= 1e-12 * scale
    beta = 1.0 / (1.0 / h.fluid.bulk_modulus + 1.0 / cyl.wall_bulk_modulus)
    v_a = cyl.dead_volume_a + cyl.hose_volume_a + area_a * s
    v_b = cyl.dead_volume_b + cyl.hose_volume_b + area_b * (STROKES[0] - s)
    rate_scale = beta / (pa - p_v) / v_a * scale
    assert abs(dx[7] - beta / (pa - p_v) / v_a * net_a) <= 1e-10 * rate_scale
    assert abs(dx[8] - beta / (pb - p_v) / v_b * net_b) <= 1e-10 * rate_scale
    f_hyd = pa * area_a - pb * area_b - p_atm * math.pi * cyl.rod**2 / 4.0
    np.testing.assert_allclose(out[2], f_hyd, rtol=1e-12)
    assert out[4] == 0.0  # inside the stroke: no end-stop force
    assert out[state.O_FORCE] == out[2] - out[3]  # hydraulic − friction
    # The motor: torque D·(p_A − p_B) minus its friction.
    _, _, pa_m, pb_m, _, _ = axes[2]
    np.testing.assert_allclose(out[state.O_MOTOR + 2], h.roll_motor.displacement * (pa_m - pb_m), rtol=1e-12)
    assert out[state.O_FORCE + 2] == out[state.O_MOTOR + 2] - out[state.O_MOTOR + 3]


def _wrist_reference(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, list]:
    h = default_hydraulics()
    row = pack_wrist_circuit(h, STROKES)
    axes = [_random_actuator_state(rng, STROKES[0]), _random_actuator_state(rng, STROKES[1])]
    axes.append(_random_actuator_state(rng, 1.0))
    x, cmd = _state(h.fluid.vapour_pressure, 1.45e7, axes)
    dx, out = _evaluate(row, x, cmd)
    return x, cmd, dx, out, axes


@pytest.mark.parametrize("order", [("cylinder",), ("motor", "motor", "cylinder"), ("cylinder", "motor")])
def test_a_circuit_that_is_not_the_wrist(order: tuple[str, ...]) -> None:
    """A circuit that is not the wrist gives each actuator the wrist's values for its kind at the same state.

    Circuits packed from other lists (one cylinder; two motors and a cylinder; …): each actuator's
    pressure rates, spool rates, force and outputs equal those of the wrist's actuator of its kind
    (pitch, roll), and its valve supply and tank flows and loss integrands are the sums of its actuators'
    alone. Nothing in the circuit assumes three axes: the number and kinds come from the row.
    """
    rng = np.random.default_rng(SEED + len(order))
    h = default_hydraulics()
    _, cmd_w, dx_w, out_w, axes = _wrist_reference(rng)
    twin = {"cylinder": 0, "motor": 2}  # the wrist actuator each kind is compared with: pitch, roll
    actuators = [
        Actuator(h.pitch_valve, h.pitch_cylinder, STROKES[0])
        if kind == "cylinder"
        else Actuator(h.roll_valve, h.roll_motor)
        for kind in order
    ]
    row = pack_circuit(h.fluid, h.supply, actuators)
    n = len(order)
    x, _ = _state(h.fluid.vapour_pressure, 1.45e7, [axes[twin[kind]] for kind in order])
    cmd = np.array([cmd_w[twin[kind]] for kind in order])
    dx, out = _evaluate(row, x, cmd)
    o, ow = _offsets(n), _offsets(3)
    wrist_out_start = {0: 0, 2: state.O_MOTOR}
    start = 0
    for i, kind in enumerate(order):
        j = twin[kind]
        for key in ("chamber",):
            assert dx[o[key] + 2 * i] == dx_w[ow[key] + 2 * j]
            assert dx[o[key] + 2 * i + 1] == dx_w[ow[key] + 2 * j + 1]
        assert dx[o["spool"] + i] == dx_w[ow["spool"] + j]
        assert dx[o["spool_rate"] + i] == dx_w[ow["spool_rate"] + j]
        size = 7 if kind == "cylinder" else 6
        np.testing.assert_array_equal(out[start : start + size], out_w[wrist_out_start[j] : wrist_out_start[j] + size])
        start += size
    force = start + 6
    for i, kind in enumerate(order):
        assert out[force + i] == out_w[state.O_FORCE + twin[kind]]
    # The circuit-wide sums are the sums over its actuators, each evaluated as a circuit of its own.
    q0 = 6 * n + 1
    summed = [0.0] * 8
    magnitude = [0.0] * 8
    for i, kind in enumerate(order):
        x1, _ = _state(h.fluid.vapour_pressure, 1.45e7, [axes[twin[kind]]])
        dx1, out1 = _evaluate(pack_circuit(h.fluid, h.supply, [actuators[i]]), x1, cmd[i : i + 1])
        size1 = 7 if kind == "cylinder" else 6
        terms = [out1[size1 + 3], out1[size1 + 4], *(dx1[7 + k] for k in (2, 4, 5, 6, 11, 12))]
        for k, term in enumerate(terms):
            summed[k] += term
            magnitude[k] += abs(term)
    got = [out[start + 3], out[start + 4], *(dx[q0 + k] for k in (2, 4, 5, 6, 11, 12))]
    for k, (value, total, size) in enumerate(zip(got, summed, magnitude, strict=True)):
        assert abs(value - total) <= 1e-12 * size, (k, value, total)


def test_one_actuator_equilibrium_is_at_rest() -> None:
    """A one-cylinder circuit and a one-motor circuit hold a load at rest; a load beyond the supply is refused.

    At the state found, every pressure and spool rate is ≈ 0 and the force (torque) equals the load;
    an impossible load reports its bounds p_C·A_A − p_T·A_B − p_atm·A_R (and the lower one).
    """
    h = default_hydraulics()
    cases = [
        (Actuator(h.pitch_valve, h.pitch_cylinder, STROKES[0]), 0.04, 2500.0),
        (Actuator(h.roll_valve, h.roll_motor), 0.3, 4.0),
    ]
    for actuator, s0, load in cases:
        row = pack_circuit(h.fluid, h.supply, [actuator])
        x = np.zeros(7 + N_QUADRATURES)
        info = np.zeros(3)
        assert solve_equilibrium(row, 0, np.array([s0]), np.array([load]), x, info) == EQ_OK
        assert x[0] == s0 and x[1] == 0.0
        dx = np.zeros_like(x)
        out = np.zeros(32)
        circuit(row, 0, x, np.array([x[5]]), dx, out, True)
        assert np.max(np.abs(dx[2:7])) < 1e-8, dx[2:7]  # supply, chambers, spool, spool rate
        force = 7 if isinstance(actuator.element, Cylinder) else 6
        np.testing.assert_allclose(out[force + 6], load, rtol=1e-9)
    cyl = h.pitch_cylinder
    row = pack_circuit(h.fluid, h.supply, [cases[0][0]])
    area_a, area_b, area_r = (math.pi * d2 / 4.0 for d2 in (cyl.bore**2, cyl.bore**2 - cyl.rod**2, cyl.rod**2))
    p_c, p_t, p_atm = h.supply.compensator_pressure, h.supply.tank_pressure, h.fluid.atmospheric_pressure
    info = np.zeros(3)
    code = solve_equilibrium(row, 0, np.array([0.04]), np.array([1e5]), np.zeros(7 + N_QUADRATURES), info)
    assert code == EQ_INFEASIBLE + 0
    np.testing.assert_allclose(
        info,
        [1e5, p_t * area_a - p_c * area_b - p_atm * area_r, p_c * area_a - p_t * area_b - p_atm * area_r],
        rtol=1e-12,
    )


@pytest.mark.parametrize("accumulator", [False, True])
def test_circuit_oil_volume_balance(accumulator: bool) -> None:
    """Pumped − relief − tank − external leakage = compression volume rate + d(geometric volume)/dt.

    For the wrist and for a circuit of two motors and a cylinder, at seeded random states; the geometric
    volume's rate is a central finite difference along dx/dt.
    """
    rng = np.random.default_rng(SEED + 7)
    h = default_hydraulics()
    if accumulator:
        h = dataclasses.replace(h, supply=dataclasses.replace(h.supply, accumulator=Accumulator()))
    rows = [
        pack_wrist_circuit(h, STROKES),
        pack_circuit(
            h.fluid,
            h.supply,
            [
                Actuator(h.roll_valve, h.roll_motor),
                Actuator(h.roll_valve, h.roll_motor),
                Actuator(h.swing_valve, h.swing_cylinder, STROKES[1]),
            ],
        ),
    ]
    strokes = [(STROKES[0], STROKES[1], 1.0), (1.0, 1.0, STROKES[1])]
    for row, st in zip(rows, strokes, strict=True):
        for _ in range(5):
            axes = [_random_actuator_state(rng, st[i]) for i in range(3)]
            x, cmd = _state(h.fluid.vapour_pressure, rng.uniform(1.2e7, 1.6e7), axes)
            dx, _ = _evaluate(row, x, cmd)
            dx[:3] = x[3:6]  # the strokes move at their rates
            q0 = 19
            balance = dx[q0 + 9] - dx[q0 + 10] - dx[q0 + 11] - dx[q0 + 12]
            step = 1e-6
            forward, backward = x + step * np.nan_to_num(dx), x - step * np.nan_to_num(dx)
            geometric_rate = (stored_volume(row, 0, forward)[0] - stored_volume(row, 0, backward)[0]) / (2 * step)
            scale = abs(dx[q0 + 9]) + abs(dx[q0 + 11]) + abs(geometric_rate)
            assert abs(balance - dx[q0 + 13] - geometric_rate) <= 1e-7 * scale


def test_packing_refuses_a_circuit_without_actuators_or_a_cylinder_without_stroke() -> None:
    """pack_circuit needs at least one actuator, and a cylinder needs a finite stroke > 0."""
    from wristdyn.errors import ParameterError, UsageError

    h = default_hydraulics()
    with pytest.raises(UsageError, match="actuators"):
        pack_circuit(h.fluid, h.supply, [])
    with pytest.raises(ParameterError, match="stroke"):
        pack_circuit(h.fluid, h.supply, [Actuator(ServoValve(), Cylinder())])
    row = pack_circuit(h.fluid, h.supply, [Actuator(ServoValve(), RotaryMotor())])
    assert row[0] == 1.0

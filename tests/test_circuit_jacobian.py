"""The analytic Jacobian of the circuit (wristdyn.hydraulics.circuit_jacobian) against differences of the circuit.

At seeded random states of every configuration the tests use (the default wrist, a solenoid valve on
one axis, an accumulator, lossless hydraulics, entrained air, underlapped valves near null, circuits
of 1 and 4 actuators), each column of ∂(dx/dt, forces)/∂x and ∂/∂cmd equals a central finite
difference of :func:`wristdyn.hydraulics.circuit.circuit` itself (step 1e-6 scaled per entry) to 1e-5
of that column's norm, taken per block of rows (supply, chambers, spools, spool rates, forces: a
stricter test than over the whole column, whose rows have different units). Runs compiled and, with
``NUMBA_DISABLE_JIT=1`` (``make nojit``), as plain Python.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from wristdyn import state
from wristdyn.errors import InputShapeError
from wristdyn.hydraulics import Accumulator, Fluid, SolenoidValve, default_hydraulics, laws
from wristdyn.hydraulics import layout as lay
from wristdyn.hydraulics.circuit import circuit
from wristdyn.hydraulics.circuit_jacobian import circuit_jacobian, hydraulic_jacobian, jacobian_shape
from wristdyn.hydraulics.equilibrium import EQ_OK, solve_equilibrium
from wristdyn.hydraulics.layout import L_O_FORCE, Actuator, pack_circuit, pack_wrist_circuit
from wristdyn.hydraulics.system import HydraulicParameters

pytestmark = pytest.mark.nojit

SEED = 20261222
STROKES = (0.12, 0.1)
"""Cylinder strokes [m] of the test circuits."""
RTOL = 1e-5
"""Largest difference between the analytic and the finite-difference column, over its norm (per row block)."""
STEP = 1e-6
"""Finite-difference step, relative to max(|x_j|, the entry's floor)."""
STATES = 16
"""Random states per configuration."""
NOISE = 100.0
"""Rounding allowance of a central difference, in units of ε·|f|/h (see :func:`_assert_columns_match`)."""


def _floors(n: int) -> np.ndarray:
    """The scale below which each core state entry's step stops shrinking: s, ṡ 1e-2; z 1; u 0.1; u̇ 10."""
    o = state.state_offsets(n)
    floors = np.empty(o.quadrature)
    floors[: o.supply] = 1e-2
    floors[o.supply : o.spool] = 1.0
    floors[o.spool : o.spool_rate] = 0.1
    floors[o.spool_rate :] = 10.0
    return floors


def _blocks(n: int) -> list[slice]:
    """Row blocks of the Jacobian: supply, chambers, spools, spool rates, forces (the s, ṡ rows are the mechanics')."""
    o = state.state_offsets(n)
    return [
        slice(o.supply, o.chamber),
        slice(o.chamber, o.spool),
        slice(o.spool, o.spool_rate),
        slice(o.spool_rate, o.quadrature),
        slice(o.quadrature, o.quadrature + n),
    ]


def _rhs(row: np.ndarray, x: np.ndarray, cmd: np.ndarray) -> np.ndarray:
    """The circuit's core dx/dt entries followed by its n forces (the rows of the Jacobian)."""
    n = len(cmd)
    dx = np.zeros(len(x))
    out = np.zeros(64)
    circuit(row, 0, x, cmd, dx, out, False)
    core = state.state_offsets(n).quadrature
    force = int(row[L_O_FORCE])
    return np.concatenate([dx[:core], out[force : force + n]])


def _steps(x: np.ndarray, cmd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The difference steps: STEP·max(|x_j|, floor_j) per core state entry, STEP·max(|cmd_j|, 0.1) per command."""
    n = len(cmd)
    core = state.state_offsets(n).quadrature
    return STEP * np.maximum(np.abs(x[:core]), _floors(n)), STEP * np.maximum(np.abs(cmd), 0.1)


def _differences(row: np.ndarray, x: np.ndarray, cmd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Central differences of :func:`_rhs` in every core state entry and every command."""
    n = len(cmd)
    rows, columns, _ = jacobian_shape(n)
    step_x, step_u = _steps(x, cmd)
    jx, ju = np.zeros((rows, columns)), np.zeros((rows, n))
    for j in range(columns):
        up, down = x.copy(), x.copy()
        up[j] += step_x[j]
        down[j] -= step_x[j]
        jx[:, j] = (_rhs(row, up, cmd) - _rhs(row, down, cmd)) / (2.0 * step_x[j])
    for j in range(n):
        up, down = cmd.copy(), cmd.copy()
        up[j] += step_u[j]
        down[j] -= step_u[j]
        ju[:, j] = (_rhs(row, x, up) - _rhs(row, x, down)) / (2.0 * step_u[j])
    return jx, ju


def _assert_columns_match(
    analytic: np.ndarray, numeric: np.ndarray, value: np.ndarray, steps: np.ndarray, what: str
) -> None:
    """Each column, per row block: max |analytic − numeric| ≤ RTOL·‖numeric‖ + the difference's rounding.

    The rounding of a central difference of a row block whose values are f is about ε·|f|/h; NOISE·ε·max|f|/h
    is allowed on top (it matters only for entries far smaller than their row's value: a supply row's
    dependence on one closed land). Where the difference is exactly 0, the analytic entry must be 0 too.
    """
    n = (analytic.shape[0] - 1) // 7
    assert np.all(analytic[: 2 * n] == 0.0), f"{what}: the mechanics' rows must be left 0"
    for block in _blocks(n):
        magnitude = float(np.max(np.abs(value[block])))
        for j in range(analytic.shape[1]):
            a, f = analytic[block, j], numeric[block, j]
            norm = float(np.linalg.norm(f))
            error = float(np.max(np.abs(a - f)))
            rounding = NOISE * np.finfo(float).eps * magnitude / steps[j]
            assert error <= RTOL * norm + rounding or (norm == 0.0 and error == 0.0), (what, block, j, a, f)


def _actuator_state(rng: np.random.Generator, stroke: float, p_v: float, **regime: float) -> list[float]:
    """(s, ṡ, p_A, p_B, u, u̇) of one actuator, drawn over its working range.

    The rod anywhere in its stroke and, one time in five, up to 0.1 mm into an end stop; speeds
    of both signs down to 1e-4 m/s (through the friction's smoothing); chamber pressures log-uniform
    from 1 kPa above the vapour pressure (the cavitation floor) to 20 MPa; the spool anywhere in
    (−0.95, 0.95), or within ``regime['near_null']`` of null; the spool rate ±20 1/s.
    """
    if rng.uniform() < 0.2:
        depth = 10.0 ** rng.uniform(-6.0, -4.0)
        s = -depth if rng.uniform() < 0.5 else stroke + depth
    else:
        s = rng.uniform(0.02, 0.98) * stroke
    speed = rng.choice([-1.0, 1.0]) * 10.0 ** rng.uniform(-4.0, math.log10(0.04))
    pa, pb = (p_v + 10.0 ** rng.uniform(3.0, math.log10(2e7)) for _ in range(2))
    width = regime.get("near_null", 0.95)
    return [s, speed, pa, pb, rng.uniform(-width, width), rng.uniform(-20.0, 20.0)]


def _state(
    rng: np.random.Generator, strokes: list[float], p_v: float, **regime: float
) -> tuple[np.ndarray, np.ndarray]:
    """A random state of a circuit (its actuators' strokes given, 1 for a motor) and a random command.

    The supply 5…17 MPa (below and above the compensator), kept 1 % away from ``regime['avoid']``
    (the accumulator's precharge, where its compliance jumps); servo commands ±1.4 (some saturated),
    kept 1e-3 away from the limit ±1.
    """
    n = len(strokes)
    o = state.state_offsets(n)
    x = np.zeros(o.length)
    while True:
        p_s = rng.uniform(5e6, 1.7e7)
        if abs(p_s - regime.get("avoid", -1.0)) > 1e-2 * p_s:
            break
    x[o.supply] = math.log(p_s - p_v)
    for i, stroke in enumerate(strokes):
        s, sd, pa, pb, u, ud = _actuator_state(rng, stroke, p_v, **regime)
        x[i], x[o.rate + i] = s, sd
        x[o.chamber + 2 * i] = math.log(pa - p_v)
        x[o.chamber + 2 * i + 1] = math.log(pb - p_v)
        x[o.spool + i], x[o.spool_rate + i] = u, ud
    cmd = rng.uniform(-1.4, 1.4, n)
    cmd[np.abs(np.abs(cmd) - 1.0) < 1e-3] = 0.5
    return x, cmd


def _check(row: np.ndarray, strokes: list[float], p_v: float, seed: int, **regime: float) -> None:
    """The analytic Jacobian equals the differences at STATES random states of the circuit in row."""
    rng = np.random.default_rng(seed)
    for _ in range(STATES):
        x, cmd = _state(rng, strokes, p_v, **regime)
        _settle_kinks(row, x, cmd)
        jx, ju = hydraulic_jacobian(row, x, cmd)
        fx, fu = _differences(row, x, cmd)
        value = _rhs(row, x, cmd)
        step_x, step_u = _steps(x, cmd)
        _assert_columns_match(jx, fx, value, step_x, "d/dx")
        _assert_columns_match(ju, fu, value, step_u, "d/dcmd")


def _settle_kinks(row: np.ndarray, x: np.ndarray, cmd: np.ndarray) -> None:
    """Move a state off the C⁰ kinks a central difference would straddle (in place).

    A solenoid spool 1e-3 away from the edge of its approach band (|target − u| = 1/G) and its
    command away from the thresholds; an end-stop contact away from where its damping would pull
    (1 + λ·δ̇ = 0).
    """
    n = len(cmd)
    o = state.state_offsets(n)
    band = 1.0 / laws.SOLENOID_FOLLOW_GAIN
    for i in range(n):
        a = lay.L_ACTUATOR + i * lay.N_ACTUATOR_FIELDS
        if row[a + lay.A_VALVE_KIND] == lay.SOLENOID:
            threshold = row[a + lay.A_THRESHOLD]
            if abs(abs(cmd[i]) - threshold) < 1e-2:
                cmd[i] += 0.05
            target = laws.solenoid_target(cmd[i], threshold)
            if abs(abs(x[o.spool + i] - target) - band) < 1e-3:
                x[o.spool + i] = target + 0.5 * band
        if row[a + lay.A_KIND] == lay.CYLINDER:
            stroke, lam = row[a + lay.A_STROKE], row[a + lay.A_STOP_LAMBDA]
            inward = -x[o.rate + i] if x[i] < 0.0 else x[o.rate + i]
            if (x[i] < 0.0 or x[i] > stroke) and abs(1.0 + lam * inward) < 1e-2:
                x[o.rate + i] *= 0.5


def _wrist(h: HydraulicParameters) -> np.ndarray:
    return pack_wrist_circuit(h, STROKES)


WRIST_STROKES = [STROKES[0], STROKES[1], 1.0]


def test_default_wrist_jacobian_matches_differences() -> None:
    """The default wrist circuit: every column of ∂/∂x and ∂/∂cmd matches central differences of the circuit."""
    h = default_hydraulics()
    _check(_wrist(h), WRIST_STROKES, h.fluid.vapour_pressure, SEED)


def test_solenoid_axis_jacobian_matches_differences() -> None:
    """A solenoid valve on the swing axis: its spool row (rate limit, approach band) and the rest match."""
    h = dataclasses.replace(default_hydraulics(), swing_valve=SolenoidValve())
    _check(_wrist(h), WRIST_STROKES, h.fluid.vapour_pressure, SEED + 1)
    # Spools near their targets (the approach band, ∂u̇/∂u = −G/T) as well as far from them.
    _check(_wrist(h), WRIST_STROKES, h.fluid.vapour_pressure, SEED + 2, near_null=0.04)


def test_accumulator_jacobian_matches_differences() -> None:
    """An accumulator on the supply: the supply row's compliance and its slope above and below the precharge."""
    acc = Accumulator()
    h = default_hydraulics()
    h = dataclasses.replace(h, supply=dataclasses.replace(h.supply, accumulator=acc))
    _check(_wrist(h), WRIST_STROKES, h.fluid.vapour_pressure, SEED + 3, avoid=acc.precharge_pressure)


def test_lossless_jacobian_matches_differences() -> None:
    """lossless() hydraulics (no friction, leakage, null flow): closed lands contribute exactly nothing."""
    h = default_hydraulics().lossless()
    _check(_wrist(h), WRIST_STROKES, h.fluid.vapour_pressure, SEED + 4)


def test_entrained_air_jacobian_matches_differences() -> None:
    """Entrained air (1 % at atmospheric pressure): the pressure-dependent modulus's slope in every chamber."""
    h = dataclasses.replace(default_hydraulics(), fluid=Fluid(air_fraction=0.01))
    _check(_wrist(h), WRIST_STROKES, h.fluid.vapour_pressure, SEED + 5)


def test_underlapped_valves_near_null_jacobian_matches_differences() -> None:
    """Every valve underlapped (lap = −0.02) with its spool within ±0.03 of null: both lands of a side open."""
    h = default_hydraulics()
    h = dataclasses.replace(
        h,
        pitch_valve=dataclasses.replace(h.pitch_valve, lap=-0.02),
        swing_valve=dataclasses.replace(h.swing_valve, lap=-0.02),
        roll_valve=dataclasses.replace(h.roll_valve, lap=-0.02),
    )
    _check(_wrist(h), WRIST_STROKES, h.fluid.vapour_pressure, SEED + 6, near_null=0.03)
    _check(_wrist(h.lossless()), WRIST_STROKES, h.fluid.vapour_pressure, SEED + 7, near_null=0.03)


@pytest.mark.parametrize("kinds", [("cylinder",), ("motor",), ("cylinder", "motor", "motor", "cylinder")])
def test_circuits_that_are_not_the_wrist(kinds: tuple[str, ...]) -> None:
    """Circuits of 1 and 4 actuators (packed as tests/test_circuit.py packs them) match their differences too.

    n comes from the row: the offsets of every block move with it (rows 6n + 1 … 7n are the forces).
    """
    h = default_hydraulics()
    actuators = [
        Actuator(h.pitch_valve, h.pitch_cylinder, STROKES[0])
        if kind == "cylinder"
        else Actuator(h.roll_valve, h.roll_motor)
        for kind in kinds
    ]
    strokes = [STROKES[0] if kind == "cylinder" else 1.0 for kind in kinds]
    row = pack_circuit(h.fluid, h.supply, actuators)
    _check(row, strokes, h.fluid.vapour_pressure, SEED + 8 + len(kinds))


@pytest.mark.parametrize("accumulator", [False, True])
def test_jacobian_at_the_static_equilibrium_matches_differences(accumulator: bool) -> None:
    """At the equilibrium solve_equilibrium finds (the operating point of a linear model) the Jacobian still matches.

    There every node's net flow is ≈ 0, so the differences of the supply and chamber rows are
    differences of nearly cancelling flows; the chamber block of ∂/∂x has only eigenvalues with a
    negative real part (the valves' pressure feedback and the leakage damp every chamber mode with the
    mechanics held).
    """
    h = default_hydraulics()
    if accumulator:
        h = dataclasses.replace(h, supply=dataclasses.replace(h.supply, accumulator=Accumulator()))
    row = _wrist(h)
    x = np.zeros(state.N_STATE)
    info = np.zeros(3)
    assert solve_equilibrium(row, 0, np.array([0.06, 0.05, 0.2]), np.array([2000.0, -1500.0, 3.0]), x, info) == EQ_OK
    cmd = x[state.IX_U : state.IX_UD].copy()
    value = _rhs(row, x, cmd)
    assert np.max(np.abs(value[state.IX_PS : state.N_CORE])) < 1e-8
    jx, ju = hydraulic_jacobian(row, x, cmd)
    fx, fu = _differences(row, x, cmd)
    step_x, step_u = _steps(x, cmd)
    _assert_columns_match(jx, fx, value, step_x, "d/dx")
    _assert_columns_match(ju, fu, value, step_u, "d/dcmd")
    chambers = slice(state.IX_PS, state.IX_U)
    assert np.max(np.linalg.eigvals(jx[chambers, chambers]).real) < 0.0


def test_jacobian_writes_exactly_its_block() -> None:
    """circuit_jacobian fills its (7n + 1, 6n + 1) and (7n + 1, n) blocks, zero rows for s and ṡ, and nothing else.

    Arrays larger than needed and full of NaN: the block comes back finite, everything outside it
    untouched; a second call at another state overwrites every entry it wrote (no stale sums).
    """
    h = default_hydraulics()
    row = _wrist(h)
    rng = np.random.default_rng(SEED + 20)
    rows, columns, inputs = jacobian_shape(3)
    assert (rows, columns, inputs) == (22, 19, 3)
    jx, ju = np.full((rows + 2, columns + 3), np.nan), np.full((rows + 2, inputs + 1), np.nan)
    for _ in range(2):
        x, cmd = _state(rng, WRIST_STROKES, h.fluid.vapour_pressure)
        circuit_jacobian(row, 0, x, cmd, jx, ju)
        reference_x, reference_u = hydraulic_jacobian(row, x, cmd)
        np.testing.assert_array_equal(jx[:rows, :columns], reference_x)
        np.testing.assert_array_equal(ju[:rows, :inputs], reference_u)
        assert np.isnan(jx[rows:]).all() and np.isnan(jx[:, columns:]).all()
        assert np.isnan(ju[rows:]).all() and np.isnan(ju[:, inputs:]).all()
        assert np.all(jx[:6, :columns] == 0.0) and np.all(ju[:6, :inputs] == 0.0)


def test_hydraulic_jacobian_refuses_a_state_or_command_of_the_wrong_size() -> None:
    """A state shorter than the core state or a command of the wrong length is an InputShapeError."""
    h = default_hydraulics()
    row = _wrist(h)
    x, cmd = _state(np.random.default_rng(SEED + 21), WRIST_STROKES, h.fluid.vapour_pressure)
    with pytest.raises(InputShapeError, match="x"):
        hydraulic_jacobian(row, x[:10], cmd)
    with pytest.raises(InputShapeError, match="cmd"):
        hydraulic_jacobian(row, x, cmd[:2])

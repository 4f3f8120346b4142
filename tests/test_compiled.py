"""The compiled simulation engine (wristdyn.sim.compiled) against the Python reference engine."""

from __future__ import annotations

import dataclasses
import hashlib
import inspect
import math
import os
import time
import types
from pathlib import Path
from typing import Any

import numba
import numpy as np
import pytest

import wristdyn
from wristdyn import state
from wristdyn.control.controller import DEFAULT_GAINS, AngleSensors, PIDController, PIDGains, SensorParameters
from wristdyn.errors import ArgumentTypeError, SimulationError, UsageError
from wristdyn.hydraulics import (
    circuit,
    circuit_jacobian,
    default_hydraulics,
    equilibrium,
    law_derivatives,
    laws,
    layout,
    matching_hydraulics,
)
from wristdyn.hydraulics.fluid import Fluid
from wristdyn.hydraulics.supply import Accumulator
from wristdyn.hydraulics.system import HydraulicParameters
from wristdyn.hydraulics.valve import SolenoidValve
from wristdyn.linkage import compiled_linkage as _kernels
from wristdyn.model import compiled_dynamics as fast
from wristdyn.model import trace
from wristdyn.sim import (
    base_motion,
    compiled,
    compiled_plant,
    engine_cache,
    entries,
    integrators,
    linear_algebra,
    loop,
    mechanics,
    packing,
    rhs,
    rosenbrock,
    run_data,
)
from wristdyn.sim import batch as batch_module
from wristdyn.sim import kernels as kernels_module
from wristdyn.sim.plant import Plant
from wristdyn.sim.result import SimResult
from wristdyn.sim.simulation import equilibrium_state, simulate
from wristdyn.sim.timing import Integration
from wristdyn.state import IX_PS, IX_U, IX_UD, N_CORE, N_STATE
from wristdyn.trajectory import Hold, ReferenceSample, Sine

pytestmark = pytest.mark.nojit  # also run as plain Python by `make nojit` (NUMBA_DISABLE_JIT=1)

REQUIRES_JIT = pytest.mark.skipif(
    bool(numba.config.DISABLE_JIT), reason="NUMBA_DISABLE_JIT=1: inspects numba's compiled dispatchers or times them"
)
"""Tests of the machine code itself (dispatchers, caches, compiled signatures, speed): meaningless without the jit."""

SEED = 20240611
RHS_RTOL = 1e-10
"""Per-component relative tolerance of the compiled rhs against Plant.rhs."""
RUN_Q_ATOL = 1e-7
"""Joint-angle agreement [rad] of a compiled run with the Python engine's."""
EXACT = 1e-12
"""Agreement of the ported sensors and PID (the same operations in the same order)."""
FEEDFORWARD_ATOL = 1e-12
"""Feedforward openings [-]: M_s and b_s come from the generated kernels, not Pinocchio's calls (≈1e-14 apart)."""
EQUILIBRIUM_ATOL = 1e-9
"""Equilibrium states (ln-pressures, spool positions) of one solver fed by the two mechanics' required forces."""
BALANCE_TOLERANCE = 1e-3
"""Relative residual of the energy and oil-volume balances of a 0.3 s run."""
Q_MANEUVER = np.radians([10.0, -5.0, 0.0])
MANEUVER = Sine(center=Q_MANEUVER, amplitude=np.radians([15.0, 10.0, 60.0]), frequency=[0.5, 0.7, 0.4])
"""A three-axis tracking maneuver inside the joint limits."""


def _python_engine(**kwargs: Any) -> SimResult:
    """simulate() on the Python engine (whatever its default engine is)."""
    if "engine" in inspect.signature(simulate).parameters:
        kwargs["engine"] = "python"
    return simulate(**kwargs)


def _hydraulics(name: str) -> HydraulicParameters:
    h = default_hydraulics()
    if name == "solenoid":
        return dataclasses.replace(h, pitch_valve=SolenoidValve(), roll_valve=SolenoidValve())
    if name == "accumulator":
        return dataclasses.replace(h, supply=dataclasses.replace(h.supply, accumulator=Accumulator()))
    if name == "lossless":
        return h.lossless()
    if name == "air":
        return dataclasses.replace(h, fluid=Fluid(air_fraction=0.01))
    if name == "pressure_friction":  # seal friction rising with p_A·A_A + p_B·A_B, different per cylinder
        return dataclasses.replace(
            h,
            pitch_cylinder=dataclasses.replace(h.pitch_cylinder, pressure_friction=0.02),
            swing_cylinder=dataclasses.replace(h.swing_cylinder, pressure_friction=0.035, static_friction=400.0),
        )
    return h


CONFIGS: dict[str, tuple[float, str, Any]] = {
    "default": (0.0, "default", None),
    "payload": (10.0, "default", None),
    "force": (5.0, "default", np.array([40.0, -30.0, 60.0])),
    "wrench": (0.0, "default", np.array([40.0, -30.0, 60.0, 2.0, -1.5, 3.0])),
    "solenoid": (3.0, "solenoid", None),
    "accumulator": (0.0, "accumulator", None),
    "lossless": (7.0, "lossless", None),
    "air": (0.0, "air", None),
    "pressure_friction": (2.0, "pressure_friction", None),
}
"""name → (payload [kg], circuit, constant f_tool)."""


@pytest.fixture(scope="module")
def wrist() -> wristdyn.Wrist:
    """The shipped wrist with a little joint damping (so the damping terms are exercised)."""
    return wristdyn.load(joint_damping=[0.5, 0.3, 0.05])


def _plants(wrist: wristdyn.Wrist, name: str) -> tuple[Plant, compiled_plant.CompiledPlant]:
    payload, circuit, f_tool = CONFIGS[name]
    loaded = wrist.with_payload(payload) if payload > 0.0 else wrist
    plant = Plant(loaded, _hydraulics(circuit), None if f_tool is None else (lambda t, f=f_tool: f))
    return plant, compiled_plant.CompiledPlant(plant, f_tool=f_tool, unloaded=wrist, payload=payload)


def _random_state(rng: np.random.Generator, plant: Plant) -> tuple[np.ndarray, np.ndarray]:
    """A state anywhere in the model's range (strokes past the stops, near-vapour pressures) and a command."""
    x = np.zeros(N_STATE)
    for i, (lo, hi) in enumerate(plant.stroke_limits):
        x[i] = rng.uniform(lo, hi)
    x[2] = rng.uniform(-math.pi, math.pi)
    x[3:5] = rng.uniform(-0.1, 0.1, 2)
    x[5] = rng.uniform(-5.0, 5.0)
    x[IX_PS : IX_PS + 7] = plant.pressure_state(10.0 ** rng.uniform(3.0, 7.4, 7) + plant.fluid.vapour_pressure)
    x[IX_U : IX_U + 3] = rng.uniform(-1.2, 1.2, 3)
    x[IX_UD : IX_UD + 3] = rng.uniform(-50.0, 50.0, 3)
    x[N_CORE:] = rng.normal(0.0, 1.0, N_STATE - N_CORE)
    return x, rng.uniform(-1.2, 1.2, 3)


RHS_GROUPS = {
    "stroke and motor rates [m/s, rad/s]": slice(0, 3),
    "accelerations [m/s^2, rad/s^2]": slice(3, 6),
    "ln-pressure rates [1/s]": slice(IX_PS, IX_U),
    "spool rates [1/s]": slice(IX_U, IX_UD),
    "spool accelerations [1/s^2]": slice(IX_UD, N_CORE),
    "power integrands [W]": slice(N_CORE, N_CORE + 9),
    "volume integrands [m^3/s]": slice(N_CORE + 9, N_STATE),
}
"""The rhs components grouped by physical quantity: a group's largest term sets its round-off floor."""
ROUND_OFF = 1e-12
"""Absolute floor of each comparison, relative to the largest magnitude of its group at the same state.

A component that is a sum of terms that cancel (the external power with no external load, a net flow
at rest) is round-off of its terms' size, not of its own: compared with atol=0 it fails on the last bit
of a different numpy or numba build."""


def _record_group(key: str) -> str:
    """The physical quantity of a Plant.rhs record key (flows, energies, accelerations, forces)."""
    for word in ("flow", "energy", "acceleration"):
        if word in key:
            return word
    return "force"


def _assert_scaled_close(actual: np.ndarray, expected: np.ndarray, floor: np.ndarray, what: str) -> None:
    """|actual − expected| <= RHS_RTOL·|expected| + floor, component by component, with a readable report."""
    err = np.abs(actual - expected)
    bound = RHS_RTOL * np.abs(expected) + floor
    bad = np.flatnonzero(~(err <= bound))
    assert bad.size == 0, f"{what}: components {bad.tolist()} differ by {err[bad]} > {bound[bad]}"


@pytest.mark.parametrize("name", list(CONFIGS))
def test_rhs_matches_plant_at_random_states(wrist: wristdyn.Wrist, name: str) -> None:
    """The compiled rhs and its algebraic outputs equal Plant.rhs component by component at 25 random states.

    Each component agrees to RHS_RTOL relative, with an absolute floor of ROUND_OFF times the largest
    component of the same physical quantity at that state (so a sum that cancels to ~0 is judged on
    the size of its terms). Every state is compared; the first mismatch names the state.
    """
    plant, cplant = _plants(wrist, name)
    rng = np.random.default_rng(SEED)
    for n in range(25):
        x, command = _random_state(rng, plant)
        ref_record: dict[str, float] = {}
        out_record: dict[str, float] = {}
        expected = plant.rhs(0.0, x, command, ref_record)
        actual = cplant.rhs(0.0, x, command, out_record)
        floor = np.zeros(N_STATE)
        for block in RHS_GROUPS.values():
            floor[block] = ROUND_OFF * np.max(np.abs(expected[block]))
        _assert_scaled_close(actual, expected, floor, f"{name}, state {n}: rhs")
        assert set(ref_record) == set(compiled.OUTPUT_NAMES)
        keys = sorted(ref_record)
        want = np.array([ref_record[k] for k in keys])
        got = np.array([out_record[k] for k in keys])
        groups = np.array([_record_group(k) for k in keys])
        record_floor = np.zeros(len(keys))
        for group in set(groups.tolist()):
            mask = groups == group
            record_floor[mask] = ROUND_OFF * np.max(np.abs(want[mask]))
        _assert_scaled_close(got, want, record_floor, f"{name}, state {n}: record {keys}")


LAND_Q_N, LAND_DP_N, LAND_DP_T, LAND_W = 20e-3 / 60.0, 35e5, 0.5e5, 1e-3
"""The default pitch valve's datasheet numbers: 20 L/min at 35 bar per land, Δp_t 0.5 bar, edge rounding."""


def _land(opening: float, dp: float) -> float:
    """Hand calculation of one land [m^3/s]: Q_N·o·√(Δp/Δp_N)·(1 + (Δp_t/Δp)²)^(−1/4) (no null leakage)."""
    if opening == 0.0:
        return 0.0
    return LAND_Q_N * opening * math.sqrt(dp / LAND_DP_N) * (1.0 + (LAND_DP_T / dp) ** 2) ** -0.25


@pytest.mark.parametrize("engine", ["python", "compiled"])
@pytest.mark.parametrize("u", [1.0, 0.4, -0.7])
def test_land_flows_in_the_rhs_match_hand_calculation(wrist: wristdyn.Wrist, engine: str, u: float) -> None:
    """Each engine's rhs passes the hand-calculated flow through each of the pitch valve's four lands.

    Valves without null leakage; the pitch spool at u, swing and roll spools at 0 (closed, no flow).
    The records give P→A − A→T, P→B − B→T, P→A + P→B and A→T + B→T, which fix all four lands; the open
    land pair has opening o = (|u| − w/2)/(1 − w/2), the other pair is closed.
    """
    h = default_hydraulics()
    tight = {
        f"{axis}_valve": dataclasses.replace(v, null_leakage=0.0)
        for axis, v in zip(("pitch", "swing", "roll"), h.valves, strict=True)
    }
    plant = Plant(wrist, dataclasses.replace(h, **tight))
    p_s, p_t, p_a, p_b = 16e6, 3e5 + 101325.0, 9e6, 5e6
    x = np.zeros(N_STATE)
    x[0:3] = wrist.actuator_from_joint(Q_MANEUVER)
    x[IX_PS : IX_PS + 7] = plant.pressure_state(np.array([p_s, p_a, p_b, 8e6, 8e6, 8e6, 8e6]))
    x[IX_U] = u
    record: dict[str, float] = {}
    if engine == "python":
        plant.rhs(0.0, x, np.zeros(3), record)
    else:
        compiled_plant.CompiledPlant(plant).rhs(0.0, x, np.zeros(3), record)
    o = (abs(u) - 0.5 * LAND_W) / (1.0 - 0.5 * LAND_W)
    pos, neg = (o, 0.0) if u > 0 else (0.0, o)
    p_to_a, a_to_t = _land(pos, p_s - p_a), _land(neg, p_a - p_t)
    p_to_b, b_to_t = _land(neg, p_s - p_b), _land(pos, p_b - p_t)
    assert record["pitch_flow_a"] == pytest.approx(p_to_a - a_to_t, rel=1e-9)
    assert record["pitch_flow_b"] == pytest.approx(p_to_b - b_to_t, rel=1e-9)
    assert record["valve_supply_flow"] == pytest.approx(p_to_a + p_to_b, rel=1e-9)
    assert record["tank_flow"] == pytest.approx(a_to_t + b_to_t, rel=1e-9)


@pytest.mark.parametrize("side", ["most", "least"])
def test_compiled_supply_limit_is_exact_to_one_newton(supply_limit: Any, side: str) -> None:
    """1 N beyond the hand-computed force limit the compiled equilibrium refuses the load; 1 N inside, not on pitch.

    The same cases as test_simulation's (the fixture computes the limit from hand areas).
    """
    plant, s0, bound, load = supply_limit(side, 1.0)
    with pytest.raises(SimulationError, match="cannot hold the static load on pitch") as exc:
        compiled.compiled_equilibrium(compiled_plant.CompiledPlant(plant), s0)
    assert exc.value.state["required"] == pytest.approx(load, abs=1e-9)
    assert exc.value.state["highest" if side == "most" else "lowest"] == pytest.approx(bound, abs=1e-6)
    plant, s0, bound, load = supply_limit(side, -1.0)
    if side == "most":
        with pytest.raises(SimulationError, match="cannot hold the static load on swing"):
            compiled.compiled_equilibrium(compiled_plant.CompiledPlant(plant), s0)
        return
    x, _ = compiled.compiled_equilibrium(compiled_plant.CompiledPlant(plant), s0)
    p = plant.pressures(x)
    a_a, a_b, a_r = math.pi * 0.040**2 / 4, math.pi * (0.040**2 - 0.022**2) / 4, math.pi * 0.022**2 / 4
    assert p[1] * a_a - p[2] * a_b - 101325.0 * a_r == pytest.approx(load, abs=1e-3)


ENGINE_JIT_MODULES = (mechanics, base_motion, rhs, integrators, rosenbrock, loop, entries)
"""The engine's modules with ``@njit`` code (each links the others' functions into its cache entries)."""


@REQUIRES_JIT
def test_cache_dependencies_cover_every_compiled_callee() -> None:
    """Every numba function an engine module reaches, in another file of wristdyn, is a CACHE_DEPENDENCIES source.

    numba links a callee's machine code into its caller's cache entry but keys the entry on the
    caller's file only; a callee module missing from the list would leave stale code cached. The
    engine is split over several modules that call each other, so each of them must be a source of
    the key too (a change to mechanics.py must recompile loop.py's functions that link it).
    """
    from numba.core.registry import CPUDispatcher

    package = Path(wristdyn.__file__).resolve().parent
    deps = {Path(p).resolve() for p in engine_cache.CACHE_DEPENDENCIES}
    seen = set()
    for module in ENGINE_JIT_MODULES:
        own = Path(module.__file__).resolve()
        for value in vars(module).values():
            if isinstance(value, CPUDispatcher):
                targets = [value]
            elif isinstance(value, types.ModuleType) and value.__name__.startswith("wristdyn"):
                targets = [v for v in vars(value).values() if isinstance(v, CPUDispatcher)]
            else:
                continue
            for dispatcher in targets:
                source = Path(inspect.getfile(dispatcher.py_func)).resolve()
                if source.is_relative_to(package) and source != own:
                    seen.add(source)
                    assert source in deps, f"{source.name} defines {dispatcher.__name__} but is not a cache dependency"
    assert {Path(laws.__file__).resolve(), Path(_kernels.__file__).resolve()} <= seen
    split = {Path(m.__file__).resolve() for m in (mechanics, rhs, integrators, loop)}
    assert split <= seen  # the engine's modules do link each other
    assert split | {Path(packing.__file__).resolve(), Path(entries.__file__).resolve()} <= deps


@REQUIRES_JIT
def test_cache_key_follows_the_dependency_sources(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Editing a source compiled code links in, or a plant or state constant it compiles in, changes the cache key.

    numba keys a cache on the decorated function's own file; the engine's cache directory carries
    engine_cache.cache_key() instead, so stale machine code is never loaded after _kernels.py, fast.py,
    hydraulics/laws.py, layout.py, circuit.py, equilibrium.py, state.py, sim/linear_algebra.py or one of the
    engine's own modules (packing.py, mechanics.py, base_motion.py, run_data.py, rhs.py, integrators.py, loop.py,
    entries.py)
    change. Every cached function of the engine's modules (inner helpers and entry points) lives there, and the
    process-wide numba setting is left as it was.
    """
    modules = (
        _kernels,
        fast,
        laws,
        layout,
        circuit,
        circuit_jacobian,
        law_derivatives,
        equilibrium,
        state,
        linear_algebra,
        packing,
        run_data,
        *ENGINE_JIT_MODULES,
    )
    sources = [Path(source) for source in engine_cache.CACHE_DEPENDENCIES]
    assert {s.resolve() for s in sources} == {Path(str(m.__file__)).resolve() for m in modules}
    copies = []
    for source in sources:
        copy = tmp_path / source.name
        copy.write_bytes(source.read_bytes())
        copies.append(copy)
    assert len({c.name for c in copies}) == len(modules)
    key = engine_cache.cache_key(copies)
    assert key == engine_cache.cache_key() and len(key) == 16
    for copy in copies:
        original = copy.read_bytes()
        copy.write_bytes(original + b"\nEDITED = 1.0  # a one-line change\n")
        assert engine_cache.cache_key(copies) != key, copy.name
        copy.write_bytes(original)
        assert engine_cache.cache_key(copies) == key
    monkeypatch.setattr(wristdyn.state, "MAX_LOG_PRESSURE", math.log(2e9))
    assert engine_cache.cache_key(copies) != key
    monkeypatch.undo()
    monkeypatch.setattr(wristdyn.state, "STATE_SCALES", state.STATE_SCALES * (1 + 1e-12))
    assert engine_cache.cache_key(copies) != key
    monkeypatch.undo()
    monkeypatch.setattr(wristdyn.sim.plant, "PENETRATION_MARGIN", 6e-3)
    assert engine_cache.cache_key(copies) != key
    monkeypatch.undo()
    assert engine_cache.cache_key(copies) == key
    directory = engine_cache.cache_directory()
    assert directory.name == f"wristdyn-compiled-{key}"
    functions = (mechanics._make_work, rhs._check_state, rhs._rhs, integrators._rk4_interval, loop._run_core)
    for function in (*functions, entries.entry("rhs")):
        assert Path(function._cache.cache_path).is_relative_to(directory), function
    assert os.environ.get("NUMBA_CACHE_DIR", "") == numba.config.CACHE_DIR
    # The generated actuator-terms module (which compiles _kernels' functions in) is named after its text,
    # and the text carries the digest of _kernels.py.
    digest = hashlib.sha256(Path(str(_kernels.__file__)).read_bytes()).hexdigest()[:16]
    assert _kernels.source_digest() == digest and digest in _kernels.actuator_terms_source("some_module")


def test_packing_follows_the_plant(wrist: wristdyn.Wrist) -> None:
    """Stroke limits, strokes and payload in the packed row are the Plant's own numbers."""
    plant, cplant = _plants(wrist, "payload")
    for i, (lo, hi) in enumerate(plant.stroke_limits):
        o = packing.G_CYLINDER + i * packing.N_CYLINDER_FIELDS
        assert (cplant.params[o + packing.C_LOW], cplant.params[o + packing.C_HIGH]) == (lo, hi)
        assert cplant.params[o + packing.C_STROKE] == plant.strokes[i]
    assert cplant.payload == 10.0
    # The plant's own blocks, then the kernels' model numbers: the tree's, then the unit payload's.
    tree = trace.model_constants(cplant.kernels.model, int(cplant.ints[packing.I_TOOL_FRAME]))
    start, count = int(cplant.ints[packing.I_KERNEL_CONSTANTS]), int(cplant.ints[packing.I_N_KERNEL_CONSTANTS])
    assert start == packing.N_PLANT_PARAMETERS and count == 2 * tree.size
    assert cplant.params.shape == (packing.N_PLANT_PARAMETERS + count,)
    np.testing.assert_array_equal(cplant.params[start : start + tree.size], tree)


REST_LN_PRESSURE_RATE = 1e-8
"""|dz/dt| [1/s] of a solved pressure node at a found equilibrium (the solver's residual is ~1e-14 of 1e-6 m^3/s)."""
REST_ACCELERATION = 1e-9
"""|s̈| [m/s^2, rad/s^2] at a found equilibrium."""


@pytest.mark.parametrize("name", list(CONFIGS))
def test_equilibrium_of_both_mechanics_is_at_rest(wrist: wristdyn.Wrist, name: str) -> None:
    """One equilibrium solver, two mechanics: the required forces agree and each engine's start is at rest.

    The kernels' b_s − F_ext equals Pinocchio's to 1e-10 of its size; at the state each engine's
    equilibrium returns, its own rhs has the supply's and every servo-valve axis's pressure rates, every
    spool rate and every acceleration ≈ 0, the actuator forces (hydraulic − friction + stop) balance the
    required forces, and the two states agree. (A solenoid-valve axis sits at u = 0 with symmetric
    pressures, which its valve's null leakage then moves: its chamber rates are not zero.)
    """
    plant, cplant = _plants(wrist, name)
    s0 = wrist.actuator_from_joint(np.radians([14.0, -9.0, 20.0]))
    _, b_s, f_ext, _ = plant.mechanics(0.0, s0, np.zeros(3))
    required = b_s - f_ext
    scale = float(np.max(np.abs(required)))
    assert scale > 1.0  # gravity loads the cylinders
    assert np.max(np.abs(cplant.required_forces(s0) - required)) <= 1e-10 * scale
    solved = [IX_PS]
    for i, valve in enumerate(plant.hydraulics.valves):
        if not isinstance(valve, SolenoidValve):
            solved += [IX_PS + 1 + 2 * i, IX_PS + 2 + 2 * i]
    x_ref, u_ref = equilibrium_state(plant, s0)
    x, u = compiled.compiled_equilibrium(cplant, s0)
    for engine, start, command in ((plant, x_ref, u_ref), (cplant, x, u)):
        assert np.array_equal(start[IX_U:IX_UD], command) and np.array_equal(start[0:3], s0)
        record: dict[str, float] = {}
        rates = engine.rhs(0.0, start, command, record)
        assert np.max(np.abs(rates[solved])) < REST_LN_PRESSURE_RATE, rates[IX_PS:IX_U]
        assert np.max(np.abs(rates[IX_U:N_CORE])) < REST_LN_PRESSURE_RATE, rates[IX_U:N_CORE]
        assert np.max(np.abs(rates[3:6])) < REST_ACCELERATION, rates[3:6]
        forces = np.array([record["pitch_force"], record["swing_force"], record["roll_torque"]])
        np.testing.assert_allclose(forces, required, rtol=1e-9, atol=1e-9 * scale)
    np.testing.assert_allclose(x, x_ref, rtol=0.0, atol=EQUILIBRIUM_ATOL)
    np.testing.assert_allclose(u, u_ref, rtol=0.0, atol=EQUILIBRIUM_ATOL)


def _compiled_result(out: dict[str, Any]) -> SimResult:
    fields = {k: v for k, v in out.items() if k != "stats"}
    return SimResult(**fields, info={"integrator": "dopri5", **out["stats"]})


def _assert_same_run(result: SimResult, out: dict[str, Any], *, same_steps: bool = True) -> None:
    assert np.array_equal(out["t"], result.t)
    np.testing.assert_allclose(out["q"], result.q, rtol=0.0, atol=RUN_Q_ATOL)
    np.testing.assert_allclose(out["q_ref"], result.q_ref, rtol=0.0, atol=0.0)
    assert out["cavitation_events"] == result.cavitation_events
    if same_steps:
        assert out["stats"]["steps"] == result.info["steps"]
        assert out["stats"]["rejected"] == result.info["rejected"]
    else:
        assert out["stats"]["steps"] == pytest.approx(result.info["steps"], rel=0.01)
    for name, p_min in result.min_pressure.items():
        assert out["min_pressure"][name] == pytest.approx(p_min, rel=1e-6)
    mine = _compiled_result(out)
    for balance in ("energy_balance", "volume_balance"):
        ours, theirs = getattr(mine, balance)(), getattr(result, balance)()
        assert abs(ours["relative_residual"]) < BALANCE_TOLERANCE, ours
        assert ours["turnover"] == pytest.approx(theirs["turnover"], rel=1e-6)


def test_closed_loop_run_matches_python_engine(wrist: wristdyn.Wrist) -> None:
    """PID + feedforward, quantised noisy sensors, 10 kg payload: the same run as the Python engine for 0.3 s."""
    payload, duration = 10.0, 0.3
    result = _python_engine(wrist=wrist, reference=MANEUVER, duration=duration, payload=payload)
    loaded = wrist.with_payload(payload)
    plant = Plant(loaded, default_hydraulics())
    cplant = compiled_plant.CompiledPlant(plant, unloaded=wrist, payload=payload)
    q_start = MANEUVER.sample(0.0).q
    x0, u_eq = equilibrium_state(plant, wrist.actuator_from_joint(q_start))
    controller = PIDController(loaded, plant.hydraulics, feedforward=True)
    out = compiled.run_compiled(
        cplant, x0, u_eq, q_start, MANEUVER, duration, controller=controller, sensors=AngleSensors()
    )
    _assert_same_run(result, out)
    np.testing.assert_allclose(out["command"], result.command, rtol=0.0, atol=1e-6)


@pytest.mark.parametrize(
    ("integrator", "sample_rate", "step"), [("dopri5", 2000.0, None), ("dopri5", 250.0, None), ("rk4", 1000.0, 1e-4)]
)
def test_record_rates_and_rk4_match_python_engine(
    wrist: wristdyn.Wrist, integrator: str, sample_rate: float, step: float | None
) -> None:
    """Records faster and slower than the controller, and the fixed-step RK4, as the Python engine."""
    duration = 0.1
    result = _python_engine(
        wrist=wrist, reference=MANEUVER, duration=duration, sample_rate=sample_rate, integrator=integrator, step=step
    )
    plant = Plant(wrist, default_hydraulics())
    q_start = MANEUVER.sample(0.0).q
    x0, u_eq = equilibrium_state(plant, wrist.actuator_from_joint(q_start))
    out = compiled.run_compiled(
        compiled_plant.CompiledPlant(plant),
        x0,
        u_eq,
        q_start,
        MANEUVER,
        duration,
        controller=PIDController(wrist, plant.hydraulics, feedforward=True),
        integration=Integration(sample_rate=sample_rate, integrator=integrator, step=step),
    )
    _assert_same_run(result, out)
    np.testing.assert_allclose(out["energy"]["potential"], result.energy["potential"], rtol=1e-12)
    np.testing.assert_allclose(out["volume"]["geometric"], result.volume["geometric"], rtol=1e-12)


def test_open_loop_run_with_cavitation_matches_python_engine(wrist: wristdyn.Wrist) -> None:
    """Full-opening command reversals at 10 Hz cavitate several chambers: same events as the Python engine.

    In the cavitating transients a step's accept/reject decision can flip on round-off
    (the two engines' M_s differ in the last bits); at tolerance 1e-9 that moves q by
    less than RUN_Q_ATOL (at 1e-6 by up to 6e-5 rad, the integration error there; at 1e-8
    by up to 1.6e-6 rad on some wrists: 0.1 mm changes of a cylinder's wall or rod eye
    flip it).
    """
    payload, duration, tolerance = 10.0, 0.3, 1e-9

    def commands(t: float) -> np.ndarray:
        return np.array([1.0, -1.0, 1.0]) * (1.0 if (10.0 * t) % 1.0 < 0.5 else -1.0)

    result = _python_engine(
        wrist=wrist,
        reference=Hold(Q_MANEUVER),
        duration=duration,
        payload=payload,
        valve_commands=commands,
        tolerance=tolerance,
    )
    assert sum(result.cavitation_events.values()) >= 5
    loaded = wrist.with_payload(payload)
    plant = Plant(loaded, default_hydraulics())
    cplant = compiled_plant.CompiledPlant(plant, unloaded=wrist, payload=payload)
    x0, u_eq = equilibrium_state(plant, wrist.actuator_from_joint(Q_MANEUVER))
    out = compiled.run_compiled(
        cplant,
        x0,
        u_eq,
        Q_MANEUVER,
        Hold(Q_MANEUVER),
        duration,
        valve_commands=commands,
        integration=Integration(tolerance=tolerance),
    )
    _assert_same_run(result, out, same_steps=False)


def test_sensors_match_angle_sensors_exactly() -> None:
    """Quantisation, hold at each channel's rate (incl. no hold) and the seeded noise sequence are AngleSensors'."""
    params = (
        SensorParameters.encoder(14, noise_std=5e-5, sample_rate=1000.0),
        SensorParameters.encoder(12, noise_std=2e-4, sample_rate=250.0),
        SensorParameters(resolution=1e-4, noise_std=1e-5, sample_rate=math.inf),
    )
    sensors = AngleSensors(params, seed=7)
    rng = np.random.default_rng(SEED)
    times = np.concatenate([[0.0, 0.0], np.arange(1, 400) * 1e-3, 0.4 + np.cumsum(rng.uniform(0.0, 3e-3, 100))])
    angles = rng.uniform(-0.6, 0.6, (len(times), 3))
    sensors.reset()
    expected = np.array([sensors.measure(float(t), q) for t, q in zip(times, angles, strict=True)])
    np.testing.assert_allclose(compiled.measure_sequence(sensors, times, angles), expected, rtol=0.0, atol=EXACT)


@pytest.mark.parametrize("feedforward", [False, True])
def test_pid_matches_pid_controller_exactly(wrist: wristdyn.Wrist, feedforward: bool) -> None:
    """Gains, rate filter, conditional integration, saturation, bumpless start and feedforward as PIDController."""
    loaded = wrist.with_payload(4.0)
    plant = Plant(loaded, default_hydraulics())
    cplant = compiled_plant.CompiledPlant(plant, unloaded=wrist, payload=4.0)
    gains = (DEFAULT_GAINS[0], PIDGains(kp=10.0, ki=0.0, kd=0.02, output_limit=0.6), DEFAULT_GAINS[2])
    controller = PIDController(loaded, plant.hydraulics, gains, feedforward=feedforward)
    rng = np.random.default_rng(SEED)
    n = 600
    times = np.arange(n) * 1e-3
    references = np.hstack([np.vstack([s.q, s.qd, s.qdd]).T.reshape(1, 9) for s in map(MANEUVER.sample, times)])
    references = references.reshape(n, 9)
    measured = references[:, 0:3] + np.cumsum(rng.normal(0.0, 1e-2, (n, 3)), axis=0)  # drifts into saturation
    u0 = np.array([0.02, -0.03, 0.4])
    controller.reset(0.0, measured[0], initial_command=u0)
    expected = np.array(
        [
            controller.update(float(t), q, ReferenceSample(r[0:3], r[3:6], r[6:9]))
            for t, q, r in zip(times, measured, references, strict=True)
        ]
    )
    commands, _ = compiled.controller_sequence(cplant, controller, (0.0, measured[0], u0), times, measured, references)
    assert np.any(np.abs(expected) == 1.0) and np.any(np.abs(expected[:, 1]) == 0.6)  # saturation was exercised
    np.testing.assert_allclose(commands, expected, rtol=0.0, atol=EXACT if not feedforward else FEEDFORWARD_ATOL)


def test_feedforward_matches_pid_controller(wrist: wristdyn.Wrist) -> None:
    """The feedforward openings, incl. references beyond the limits, overrunning loads and saturation."""
    loaded = wrist.with_payload(12.0)
    plant = Plant(loaded, default_hydraulics())
    cplant = compiled_plant.CompiledPlant(plant, unloaded=wrist, payload=12.0)
    controller = PIDController(loaded, plant.hydraulics, feedforward=True)
    rng = np.random.default_rng(SEED)
    lo, hi = wrist.lower_limits[:2], wrist.upper_limits[:2]
    rows = []
    for k in range(300):
        q = np.concatenate([rng.uniform(lo - 0.05, hi + 0.05), rng.uniform(-3.0, 3.0, 1)])
        qd = rng.normal(0.0, [0.5, 0.5, 8.0]) * (0.0 if k % 10 == 0 else 10.0 ** rng.uniform(-2.0, 1.0))
        qdd = rng.normal(0.0, [5.0, 5.0, 50.0]) * 10.0 ** rng.uniform(-1.0, 1.5)
        rows.append(np.concatenate([q, qd, qdd]))
    refs = np.array(rows)
    expected = np.array([controller.feedforward_command(ReferenceSample(r[0:3], r[3:6], r[6:9])) for r in refs])
    assert np.any(np.abs(expected) == 1.0) and np.any(expected == 0.0)
    np.testing.assert_allclose(cplant.feedforward(controller, refs), expected, rtol=0.0, atol=FEEDFORWARD_ATOL)


def test_run_failures_raise_the_python_engines_errors(wrist: wristdyn.Wrist) -> None:
    """A stroke driven past its (weakened) stop, a pressure blow-up and a non-finite state raise SimulationErrors."""
    hyd = default_hydraulics()
    weak = dataclasses.replace(hyd, pitch_cylinder=dataclasses.replace(hyd.pitch_cylinder, stop_stiffness=1e3))
    plant = Plant(wrist, weak)
    cplant = compiled_plant.CompiledPlant(plant)
    with pytest.raises(SimulationError) as python_error:
        _python_engine(
            wrist=wrist, reference=Hold(Q_MANEUVER), duration=0.5, hydraulics=weak, valve_commands=lambda t: [1, 0, 0]
        )
    x0, u_eq = equilibrium_state(plant, wrist.actuator_from_joint(Q_MANEUVER))
    with pytest.raises(SimulationError) as compiled_error:
        compiled.run_compiled(cplant, x0, u_eq, Q_MANEUVER, Hold(Q_MANEUVER), 0.5, valve_commands=lambda t: [1, 0, 0])
    assert "pitch stroke" in str(compiled_error.value)
    assert compiled_error.value.time == pytest.approx(python_error.value.time, abs=1e-9)
    assert compiled_error.value.state.keys() == python_error.value.state.keys()
    # A state beyond the model's range: the error codes come back as the Python engine's messages.
    plant = Plant(wrist, hyd)
    cplant = compiled_plant.CompiledPlant(plant)
    x0, u_eq = equilibrium_state(plant, wrist.actuator_from_joint(Q_MANEUVER))
    for index, value, message in ((IX_PS, math.log(1e13), "exceeded 1 GPa"), (N_CORE + 3, math.nan, "non-finite")):
        bad = x0.copy()
        bad[index] = value
        with pytest.raises(SimulationError, match=message) as error:
            compiled.run_compiled(cplant, bad, u_eq, Q_MANEUVER, MANEUVER, 0.01)
        assert plant.check_stroke_state(bad) is not None and list(error.value.state) == list(compiled.STATE_NAMES)


def test_infeasible_equilibrium_and_unsupported_configurations(wrist: wristdyn.Wrist) -> None:
    """A load the supply cannot hold fails as in Python; callables and custom controllers are not compiled."""
    heavy = wrist.with_payload(5000.0)
    plant = Plant(heavy, default_hydraulics())
    s0 = wrist.actuator_from_joint(Q_MANEUVER)
    with pytest.raises(SimulationError, match="cannot hold the static load"):
        equilibrium_state(plant, s0)
    with pytest.raises(SimulationError, match="cannot hold the static load"):
        compiled.compiled_equilibrium(compiled_plant.CompiledPlant(plant, unloaded=wrist, payload=5000.0), s0)
    assert compiled.unsupported_reason(wrist, payload=10.0) is None
    assert compiled.unsupported_reason(wrist, f_tool=np.ones(3)) is None
    assert "callable" in str(compiled.unsupported_reason(wrist, f_tool=lambda t: np.ones(3)))
    assert "disturbance" in str(compiled.unsupported_reason(wrist, disturbance=lambda t: np.zeros(3)))
    assert "moving base" in str(compiled.unsupported_reason(wrist, base_motion=lambda t: None))

    class Custom(PIDController):
        pass

    assert "custom controller" in str(compiled.unsupported_reason(wrist, controller=Custom(None)))
    with pytest.raises(UsageError, match="f_tool"):
        compiled_plant.CompiledPlant(
            Plant(wrist, default_hydraulics(), lambda t: np.ones(3))
        )  # no constant value given
    with pytest.raises(UsageError, match=r"payload = 3\.0"):
        compiled_plant.CompiledPlant(Plant(wrist.with_payload(2.0), default_hydraulics()), unloaded=wrist, payload=3.0)


def _single_batch_row(
    wrist: wristdyn.Wrist,
    payload: float,
    hydraulics: HydraulicParameters,
    gains: tuple[PIDGains, ...],
    duration: float,
    integration: Any = None,
) -> dict[str, Any]:
    """One row of run_batch (payload, circuit, gains) as a single run_compiled of MANEUVER."""
    from wristdyn.sim.timing import DEFAULT_INTEGRATION

    loaded = wrist.with_payload(payload) if payload > 0.0 else wrist
    cplant = compiled_plant.CompiledPlant(Plant(loaded, hydraulics), unloaded=wrist, payload=payload)
    return compiled.run_compiled(
        cplant,
        None,
        None,
        MANEUVER.sample(0.0).q,
        MANEUVER,
        duration,
        controller=PIDController(loaded, hydraulics, gains, feedforward=True),
        integration=DEFAULT_INTEGRATION if integration is None else integration,
    )


def test_batch_rows_equal_single_runs(wrist: wristdyn.Wrist) -> None:
    """Each batch row (payload, supply pressure, gains) is the single compiled run; threads change nothing."""
    hyd = default_hydraulics()
    payloads = [0.0, 3.0, 10.0, 6.5]
    circuits = [
        dataclasses.replace(hyd, supply=dataclasses.replace(hyd.supply, compensator_pressure=p * 1e6))
        for p in (16.1, 14.0, 17.5, 12.0)
    ]
    stiffer = tuple(dataclasses.replace(g, kp=1.5 * g.kp) for g in DEFAULT_GAINS)
    gains = [DEFAULT_GAINS, DEFAULT_GAINS, stiffer, DEFAULT_GAINS]
    duration = 0.2
    batch = batch_module.run_batch(
        wrist, MANEUVER, duration, hydraulics=circuits, payload=payloads, gains=gains, keep_records=True
    )
    serial = batch_module.run_batch(
        wrist, MANEUVER, duration, hydraulics=circuits, payload=payloads, gains=gains, parallel=False
    )
    assert np.all(batch.ok) and np.array_equal(batch.final_q, serial.final_q)
    assert batch.q is not None
    for r, (m, h, g) in enumerate(zip(payloads, circuits, gains, strict=True)):
        out = _single_batch_row(wrist, m, h, g, duration)
        np.testing.assert_array_equal(batch.q[r], out["q"])
        assert batch.steps[r] == out["stats"]["steps"]
        np.testing.assert_allclose(batch.max_error[r], np.max(np.abs(out["q_ref"] - out["q"]), axis=0), rtol=0.0)


@pytest.mark.parametrize("integrator", ["rosenbrock", "auto"])
def test_batch_rows_equal_single_runs_with_the_stiff_integrators(wrist: wristdyn.Wrist, integrator: str) -> None:
    """run_batch with ROS34PW2 (or the switching "auto") gives each row's single compiled run exactly.

    The batch resolves the integrator as simulate does on a compiled engine, so a row is the
    same run as run_compiled with that integrator: equal records and step counts.
    """
    from wristdyn.sim.timing import Integration

    payloads, duration = [0.0, 10.0], 0.2
    batch = batch_module.run_batch(
        wrist, MANEUVER, duration, payload=payloads, integrator=integrator, keep_records=True, parallel=False
    )
    assert np.all(batch.ok) and batch.q is not None
    dopri = batch_module.run_batch(wrist, MANEUVER, duration, payload=payloads, keep_records=True, parallel=False)
    assert dopri.q is not None and not np.array_equal(dopri.q, batch.q)  # the integrator reached the kernel
    for r, m in enumerate(payloads):
        out = _single_batch_row(
            wrist, m, default_hydraulics(), DEFAULT_GAINS, duration, Integration(integrator=integrator)
        )
        np.testing.assert_array_equal(batch.q[r], out["q"])
        assert batch.steps[r] == out["stats"]["steps"]


@REQUIRES_JIT
def test_report_real_time_factor_and_batch_throughput(wrist: wristdyn.Wrist) -> None:
    """Report the real-time factor of a 10 s maneuver and a batch's throughput; both runs must track.

    The timings are printed, not asserted (shared machines). What is asserted: the 10 s run reaches its
    end on the sampled reference and tracks the three-axis maneuver within 1.5°, 1°, 3° (measured 0.70°,
    0.26°, 1.68°), and each of 64 payloads (0–12 kg) tracks its first 0.1 s within 1°, 1°, 3°.
    """
    payload, duration = 10.0, 10.0
    loaded = wrist.with_payload(payload)
    plant = Plant(loaded, default_hydraulics())
    cplant = compiled_plant.CompiledPlant(plant, unloaded=wrist, payload=payload)
    q_start = MANEUVER.sample(0.0).q
    x0, u_eq = compiled.compiled_equilibrium(cplant, wrist.actuator_from_joint(q_start))
    controller = PIDController(loaded, plant.hydraulics, feedforward=True)
    reference = compiled.sample_reference(MANEUVER, compiled.timing(duration).times)
    for tolerance in (1e-5,):
        out = compiled.run_compiled(
            cplant,
            x0,
            u_eq,
            q_start,
            reference,
            duration,
            controller=controller,
            integration=Integration(tolerance=tolerance),
        )
        print(
            f"\n10 s maneuver, tolerance {tolerance:.0e}: {duration / out['wall_time']:.0f}x real time, {out['stats']}"
        )
        assert out["t"][-1] == pytest.approx(duration, abs=1e-12)
        expected_ref = np.array([MANEUVER.sample(float(t)).q for t in out["t"]])
        np.testing.assert_allclose(out["q_ref"], expected_ref, rtol=0.0, atol=1e-12)
        assert np.all(np.max(np.abs(out["q_ref"] - out["q"]), axis=0) < np.radians([1.5, 1.0, 3.0]))
    start = time.perf_counter()
    batch = batch_module.run_batch(wrist, MANEUVER, 0.1, payload=np.linspace(0.0, 12.0, 64))
    wall = time.perf_counter() - start
    print(f"batch of 64 x 0.1 s: {wall:.3f} s ({batch.wall_time / 64 * 1e3:.2f} ms per run in the kernel)")
    assert np.all(batch.ok)
    assert np.all(batch.max_error < np.radians([1.0, 1.0, 3.0]))


@REQUIRES_JIT
def test_kernels_are_compiled_for_their_function_types() -> None:
    """warmup(wrist=) leaves the wrist's generated kernels compiled for the function types the entries take.

    Otherwise numba compiles them while converting them at the first run's call, inside its timed
    window (the demo's first run measured 1.2x instead of ~90x real time).
    """
    fresh = wristdyn.load(armature=[0.0123, 0.0234, 0.0345])  # a model no other test generated kernels for
    assert fresh.cylinder_bodies is not None
    assert kernels_module._model_key(fast.compile_model(fresh.cylinder_bodies.model)) not in kernels_module._KERNELS
    times = entries.warmup(("run",), wrist=fresh)
    assert set(times) == {"run", "kernels"}
    kernels = kernels_module._kernels(fresh)
    for kernel, kernel_type in (
        (kernels.dynamics, entries._DYN),
        (kernels.payload_dynamics, entries._DYN),
        (kernels.frame_jacobian, entries._JAC),
    ):
        assert tuple(kernel_type.signature.args) in [tuple(s) for s in kernel.signatures], kernel


def test_designs_of_one_structure_share_the_kernels_and_run_as_the_python_engine(wrist: wristdyn.Wrist) -> None:
    """A design with another tool length and bore reuses the default wrist's compiled kernels, reading its own numbers.

    The kernels are the same functions (no compile for a new geometry), the appended model numbers differ, and
    a PID run on the new design (0.2 s, 3 kg) is the Python engine's on that design (RUN_Q_ATOL, same steps).
    """
    base = wristdyn.default_design()
    design = dataclasses.replace(
        base, l0=0.3517, pitch_cylinder=dataclasses.replace(base.pitch_cylinder, bore=0.045, rod=0.025)
    )
    other = wristdyn.load(design=design)
    hydraulics = matching_hydraulics(design)
    mine, default = kernels_module._kernels(other), kernels_module._kernels(wrist)
    for name in ("dynamics", "payload_dynamics", "frame_jacobian"):
        assert getattr(mine, name) is getattr(default, name), name
    assert mine.constants.shape == default.constants.shape and not np.array_equal(mine.constants, default.constants)
    payload, duration = 3.0, 0.2
    result = _python_engine(wrist=other, reference=MANEUVER, duration=duration, payload=payload, hydraulics=hydraulics)
    plant = Plant(other.with_payload(payload), hydraulics)
    cplant = compiled_plant.CompiledPlant(plant, unloaded=other, payload=payload)
    q_start = MANEUVER.sample(0.0).q
    x0, u_eq = equilibrium_state(plant, other.actuator_from_joint(q_start))
    controller = PIDController(plant.wrist, hydraulics, feedforward=True)
    out = compiled.run_compiled(
        cplant, x0, u_eq, q_start, MANEUVER, duration, controller=controller, sensors=AngleSensors()
    )
    _assert_same_run(result, out)


def test_kernels_kept_per_model_are_bounded(monkeypatch: pytest.MonkeyPatch) -> None:
    """A sweep over many geometries keeps at most KERNELS_KEPT models' kernels, the newest (no unbounded growth)."""
    monkeypatch.setattr(kernels_module, "KERNELS_KEPT", 2)
    monkeypatch.setattr(kernels_module, "_KERNELS", {})
    base = wristdyn.default_design()
    wrists = [wristdyn.load(design=dataclasses.replace(base, l0=length)) for length in (0.3113, 0.3227, 0.3341)]
    made = [kernels_module._generated_kernels(w) for w in wrists]
    assert len(kernels_module._KERNELS) == 2
    assert list(kernels_module._KERNELS.values()) == made[1:]
    assert all(k.dynamics is made[0].dynamics for k in made)  # one compiled kernel for the three


def test_a_wrist_without_cylinder_bodies_runs_compiled_as_the_python_engine(wrist: wristdyn.Wrist) -> None:
    """Massless cylinders (no barrel/rod bodies): the compiled run on the wrist's own tree is the Python engine's.

    PID + feedforward, 5 kg payload, a constant tool force, 0.3 s: q to rtol 1e-10
    (atol 1e-12 rad where an angle crosses zero), the same steps, the balances closed.
    """
    bare = wrist.without_cylinder_bodies()
    assert bare.cylinder_bodies is None and compiled.unsupported_reason(bare) is None
    payload, duration, force = 5.0, 0.3, np.array([30.0, -20.0, 40.0])
    result = _python_engine(wrist=bare, reference=MANEUVER, duration=duration, payload=payload, f_tool=force)
    loaded = bare.with_payload(payload)
    plant = Plant(loaded, default_hydraulics(), lambda t: force)
    cplant = compiled_plant.CompiledPlant(plant, f_tool=force, unloaded=bare, payload=payload)
    q_start = MANEUVER.sample(0.0).q
    x0, u_eq = equilibrium_state(plant, bare.actuator_from_joint(q_start))
    controller = PIDController(loaded, plant.hydraulics, feedforward=True)
    out = compiled.run_compiled(
        cplant, x0, u_eq, q_start, MANEUVER, duration, controller=controller, sensors=AngleSensors()
    )
    _assert_same_run(result, out)
    np.testing.assert_allclose(out["q"], result.q, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(out["command"], result.command, rtol=0.0, atol=1e-6)


def test_simulate_cylinder_inertia_false_runs_compiled(wrist: wristdyn.Wrist) -> None:
    """simulate(cylinder_inertia=False) runs compiled, equals the Python engine's run of it, and differs from True.

    The cylinders' bodies carry mass, so leaving them out changes the motion measurably
    (> 1e-6 rad over 0.2 s of a fast maneuver); both engines agree on each model.
    """
    duration = 0.2
    light = simulate(wrist, MANEUVER, duration, payload=5.0, cylinder_inertia=False)
    assert light.info["engine"] == "compiled"
    reference = _python_engine(wrist=wrist, reference=MANEUVER, duration=duration, payload=5.0, cylinder_inertia=False)
    np.testing.assert_allclose(light.q, reference.q, rtol=1e-10, atol=1e-12)
    full = simulate(wrist, MANEUVER, duration, payload=5.0)
    assert float(np.max(np.abs(full.q - light.q))) > 1e-6
    with pytest.raises(ArgumentTypeError, match="cylinder_inertia"):
        simulate(wrist, MANEUVER, duration, cylinder_inertia=1)


@pytest.mark.parametrize("n", [1, 2, 3, 4, 6])
def test_cholesky_solve_of_any_size(n: int) -> None:
    """solve_spd solves an n×n symmetric positive-definite system (numpy's solution to 1e-12), and is solve3 at n = 3.

    Seeded random SPD matrices A = B·Bᵀ + n·I.
    """
    rng = np.random.default_rng(1000 + n)
    for _ in range(5):
        b_mat = rng.normal(size=(n, n))
        a = b_mat @ b_mat.T + n * np.eye(n)
        rhs = rng.normal(size=n)
        x = rhs.copy()
        linear_algebra.solve_spd(a, x, n, np.zeros((n, n)))
        np.testing.assert_allclose(x, np.linalg.solve(a, rhs), rtol=1e-12, atol=1e-12 * float(np.abs(rhs).max()))
        if n == 3:
            assert tuple(x) == linear_algebra.solve3(a, rhs[0], rhs[1], rhs[2])

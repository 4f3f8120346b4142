"""The state schema (wristdyn.state): one consistent layout that both engines follow."""

from __future__ import annotations

import math

import numpy as np
import pytest

import wristdyn
from wristdyn import state
from wristdyn.errors import OutOfRangeError, UnknownNameError
from wristdyn.hydraulics import default_hydraulics
from wristdyn.sim import compiled, compiled_plant, python_engine
from wristdyn.sim.plant import Plant
from wristdyn.sim.simulation import equilibrium_state

SEED = 20261216


def test_state_indices_match_the_documented_layout() -> None:
    """The indices are the documented table's: 0–2 s, 3–5 ṡ, 6 supply, 7–12 chambers, 13–15 u, 16–18 u̇, 19– rest."""
    assert (state.IX_PS, state.IX_P, state.IX_U, state.IX_UD, state.N_CORE) == (6, 7, 13, 16, 19)
    assert state.N_STATE == 19 + 14
    assert len(state.QUADRATURES) == 14
    assert state.ALL_STATE_NAMES[6] == "supply" and state.ALL_STATE_NAMES[7] == "pitch_a"
    assert state.ALL_STATE_NAMES[12] == "motor_b" and state.ALL_STATE_NAMES[13] == "u_pitch"
    assert state.ALL_STATE_NAMES[19] == "pump_energy" and state.ALL_STATE_NAMES[-1] == "compression_volume"
    assert state.ALL_STATE_NAMES[:16] == state.STATE_NAMES


def test_state_names_are_unique_and_blocks_contiguous() -> None:
    """Every name occurs once, and the blocks tile 0..N_STATE-1 without gaps or overlaps, in order."""
    names = state.ALL_STATE_NAMES
    assert len(set(names)) == len(names) == state.N_STATE
    blocks = (
        state.STROKE_NAMES,
        state.RATE_NAMES,
        state.PRESSURE_NAMES,
        state.SPOOL_NAMES,
        state.SPOOL_RATE_NAMES,
        state.QUADRATURES,
    )
    starts = (0, 3, state.IX_PS, state.IX_U, state.IX_UD, state.N_CORE)
    end = 0
    for block, start in zip(blocks, starts, strict=True):
        assert start == end, block
        assert names[start : start + len(block)] == block
        end = start + len(block)
    assert end == state.N_STATE
    assert state.PRESSURE_NAMES[1:] == names[state.IX_P : state.IX_U]


def test_state_scales_and_units_cover_every_entry() -> None:
    """Scales are finite, positive and one per state (the documented values per block); units one per state."""
    scales = state.STATE_SCALES
    assert scales.shape == (state.N_STATE,) and scales.dtype == np.float64
    assert np.all(np.isfinite(scales)) and np.all(scales > 0.0)
    assert len(state.STATE_UNITS) == state.N_STATE and all(state.STATE_UNITS)
    np.testing.assert_allclose(scales[:6], [1e-4, 1e-4, 1e-3, 1e-2, 1e-2, 1e-1], rtol=1e-15)
    np.testing.assert_allclose(scales[6:16], 0.1, rtol=1e-15)
    np.testing.assert_allclose(scales[16:19], 100.0, rtol=1e-15)
    np.testing.assert_allclose(scales[19:28], 1.0, rtol=1e-15)  # nine energies [J]
    np.testing.assert_allclose(scales[28:], 1e-6, rtol=1e-15)  # five volumes [m^3]
    assert state.STATE_UNITS[:3] == ("m", "m", "rad") and state.STATE_UNITS[-1] == "m^3"
    assert state.STATE_UNITS[19] == "J"


def test_state_entry_describes_one_entry_and_rejects_unknown_ones() -> None:
    """state_entry by index or name gives (index, name, unit, scale); bad keys raise the project's errors."""
    entry = state.state_entry("x2_dot")
    assert (entry.index, entry.name, entry.unit) == (4, "x2_dot", "m/s")
    assert entry.scale == pytest.approx(1e-2, rel=1e-15)
    assert state.state_entry(4) == entry
    assert str(state.state_entry(0)) == "x[0] x1 [m]"
    entries = state.state_entries()
    assert [e.index for e in entries] == list(range(state.N_STATE))
    assert tuple(e.name for e in entries) == state.ALL_STATE_NAMES
    with pytest.raises(OutOfRangeError) as error:
        state.state_entry(state.N_STATE)
    assert error.value.value == 33 and error.value.upper == 32
    with pytest.raises(OutOfRangeError):
        state.state_entry(-1)
    with pytest.raises(UnknownNameError):
        state.state_entry("x3")


def test_output_and_record_channel_indices() -> None:
    """Output names are unique, the O_* indices name the right outputs, and the A_* channels tile 0..N_AUX-1."""
    names = state.OUTPUT_NAMES
    assert len(set(names)) == len(names) == state.N_OUTPUTS == 32
    assert names[0] == "net_flow_pitch_a" and names[state.N_CYLINDER_OUTPUTS] == "net_flow_swing_a"
    assert (state.O_MOTOR, state.O_NET_SUPPLY, state.O_FORCE, state.O_ACCEL) == (14, 20, 26, 29)
    assert names[state.O_TANK] == "tank_flow" and names[state.O_STOP_ENERGY] == "stop_spring_energy"
    assert names[state.O_FORCE : state.O_FORCE + 3] == ("pitch_force", "swing_force", "roll_torque")
    assert names[state.O_ACCEL + 2] == "acceleration_2" == names[-1]
    assert (state.A_Q, state.A_QD, state.A_FORCE, state.A_FLOW, state.A_ENERGY, state.A_GEOMETRIC) == (
        0,
        3,
        6,
        9,
        17,
        21,
    )
    assert state.A_ENERGY - state.A_FLOW == len(state.FLOW_NAMES) == 8
    assert state.A_GEOMETRIC - state.A_ENERGY == len(state.ENERGY_NAMES) == 4
    assert state.N_AUX == 22
    assert len(set(state.FLOW_NAMES)) == 8 and len(set(state.ENERGY_NAMES)) == 4


def test_engines_use_the_schema() -> None:
    """The engines' names are the schema's objects (no second copy) and compiled's public re-exports stay."""
    assert compiled.OUTPUT_NAMES is state.OUTPUT_NAMES
    assert compiled.STATE_NAMES is state.STATE_NAMES
    assert compiled.N_AUX == state.N_AUX
    assert python_engine.STATE_SCALES is state.STATE_SCALES
    assert wristdyn.sim.health.PRESSURE_NAMES is state.PRESSURE_NAMES
    assert math.isclose(state.MAX_LOG_PRESSURE, math.log(1e9), rel_tol=1e-15)


@pytest.fixture(scope="module")
def plants(wrist: wristdyn.Wrist) -> tuple[Plant, compiled_plant.CompiledPlant]:
    """The default wrist's plant on the default circuit, and its compiled packing."""
    plant = Plant(wrist, default_hydraulics())
    return plant, compiled_plant.CompiledPlant(plant)


def test_rhs_record_keys_are_the_output_names(plants: tuple[Plant, compiled_plant.CompiledPlant]) -> None:
    """Plant.rhs at the default wrist's equilibrium fills exactly the schema's output names."""
    plant, _ = plants
    x, u = equilibrium_state(plant, np.array([0.5 * (lo + hi) for lo, hi in plant.stroke_limits] + [0.0]))
    record: dict[str, float] = {}
    dx = plant.rhs(0.0, x, u, record)
    assert dx.shape == (state.N_STATE,)
    assert set(record) == set(state.OUTPUT_NAMES)
    assert len(record) == state.N_OUTPUTS
    assert all(math.isfinite(v) for v in record.values())


def test_compiled_output_order_is_the_schemas(plants: tuple[Plant, compiled_plant.CompiledPlant]) -> None:
    """Slot i of the compiled rhs's outputs holds the Plant's record value named OUTPUT_NAMES[i].

    Off equilibrium (seeded velocities, pressures and commands) the outputs differ from one another,
    so a swapped pair of slots would show.
    """
    plant, cplant = plants
    rng = np.random.default_rng(SEED)
    x, u = equilibrium_state(plant, np.array([0.5 * (lo + hi) for lo, hi in plant.stroke_limits] + [0.3]))
    x = x.copy()
    x[3:6] = rng.uniform(-0.05, 0.05, 3)
    x[state.IX_PS : state.IX_U] += rng.uniform(-0.2, 0.2, 7)
    command = u + rng.uniform(-0.2, 0.2, 3)
    want: dict[str, float] = {}
    plant.rhs(0.0, x, command, want)
    got: dict[str, float] = {}
    cplant.rhs(0.0, x, command, got)
    assert list(got) == list(state.OUTPUT_NAMES)
    expected = np.array([want[k] for k in state.OUTPUT_NAMES])
    actual = np.array([got[k] for k in state.OUTPUT_NAMES])
    # Distinct magnitudes: the check below could catch a permutation.
    assert len({round(abs(v), 12) for v in expected}) > state.N_OUTPUTS // 2
    scale = np.maximum(np.abs(expected), 1e-12 * np.max(np.abs(expected)))
    np.testing.assert_array_less(np.abs(actual - expected), 1e-6 * scale + 1e-15)

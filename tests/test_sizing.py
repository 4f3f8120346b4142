"""Sizing of cylinders and valves for requirements (wristdyn.analysis.sizing.size).

Each choice is checked to be the smallest of its series that meets its requirement: the chosen
bore's worst-case payload over the workspace holds the payload × margin and the next smaller
ISO 3320 bore's does not; likewise the valves and the speeds. The capability figures these
checks use are themselves tested against an independent static calculation in
test_capability.py. Requirements the series cannot meet are refused with a ParameterError
naming the requirement.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import wristdyn
from wristdyn.analysis.capability import capability
from wristdyn.analysis.sizing import (
    ISO_3320_BORES,
    ISO_3320_RODS,
    VALVE_RATED_FLOWS,
    VALVE_RATED_PRESSURE_DROP,
    Requirements,
    Sizing,
    design_hook,
    rod_for,
    size,
    with_cylinders,
    with_valve_flows,
)
from wristdyn.errors import ArgumentTypeError, InputShapeError, ParameterError
from wristdyn.hydraulics import default_hydraulics
from wristdyn.hydraulics.fluid import ATMOSPHERIC_PRESSURE

GRID = 3


def workspace(wrist: wristdyn.Wrist, n: int = GRID) -> dict[str, np.ndarray]:
    """The sizing grid: n points per joint between the limits [rad]."""
    return {
        "alpha": np.linspace(wrist.lower_limits[0], wrist.upper_limits[0], n),
        "beta": np.linspace(wrist.lower_limits[1], wrist.upper_limits[1], n),
    }


def worst_payload(wrist: wristdyn.Wrist, bore: float, rod: float) -> float:
    """The smallest max_payload over the grid of the default circuit with this cylinder [kg].

    The wrist is its design rebuilt with this bore and rod (the barrels and rods follow them), as size() does.
    """
    hook = design_hook(wrist)
    assert hook is not None
    rebuilt = hook(bore, rod)
    ds = capability(rebuilt, with_cylinders(default_hydraulics(), bore, rod), bandwidth=False, **workspace(wrist))
    assert np.all(ds["status"].values == "ok")
    return float(ds["max_payload"].min())


@pytest.fixture(scope="module")
def sized_25(wrist: wristdyn.Wrist) -> Sizing:
    """The default wrist resized for 25 kg at P and 1.5/1.5/3 rad/s."""
    return size(wrist, Requirements(payload=25.0, joint_speed=(1.5, 1.5, 3.0)), grid=GRID)


def test_the_smallest_series_bore_that_holds_the_payload_is_chosen(wrist: wristdyn.Wrist, sized_25: Sizing) -> None:
    """25 kg × 1.25: the chosen ISO 3320 bore holds it at the worst pose, the next smaller bore does not."""
    assert sized_25.bore in ISO_3320_BORES and sized_25.rod in ISO_3320_RODS
    target = 25.0 * sized_25.requirements.payload_margin
    assert worst_payload(wrist, sized_25.bore, sized_25.rod) >= target
    smaller = ISO_3320_BORES[ISO_3320_BORES.index(sized_25.bore) - 1]
    assert worst_payload(wrist, smaller, rod_for(smaller, 0.040**2 / (0.040**2 - 0.022**2))) < target
    assert sized_25.hydraulics.pitch_cylinder.bore == sized_25.hydraulics.swing_cylinder.bore == sized_25.bore
    assert [b for b, _ in sized_25.candidates][-1] == sized_25.bore


def test_the_rod_keeps_the_area_ratio_nearest_the_original() -> None:
    """rod_for picks, among ISO 3320 rods below the bore, the one whose D²/(D² − d²) is nearest the target."""
    ratio = 0.040**2 / (0.040**2 - 0.022**2)
    for bore in ISO_3320_BORES[:8]:
        rod = rod_for(bore, ratio)
        errors = {d: abs(bore**2 / (bore**2 - d**2) - ratio) for d in ISO_3320_RODS if d < bore}
        assert errors[rod] == min(errors.values())
    assert rod_for(0.040, ratio) == pytest.approx(0.022)


def test_each_valve_is_the_smallest_of_the_series_reaching_its_speed(wrist: wristdyn.Wrist, sized_25: Sizing) -> None:
    """The chosen rated flows reach 1.5/1.5/3 rad/s × 1.1 at the worst pose; the next smaller flow does not."""
    req = sized_25.requirements
    for axis, name in enumerate(("pitch", "swing", "roll")):
        flow = sized_25.valve_flows[axis]
        assert flow in VALVE_RATED_FLOWS
        assert sized_25.hydraulics.valves[axis].rated_pressure_drop == VALVE_RATED_PRESSURE_DROP
        target = req.joint_speed[axis] * req.speed_margin
        ds = capability(wrist, sized_25.hydraulics, payload=25.0, bandwidth=False, **workspace(wrist))
        assert float(ds["max_joint_speed"].sel(axis=name).min()) >= target
        index = VALVE_RATED_FLOWS.index(flow)
        if index > 0:
            flows: list[float | None] = [None, None, None]
            flows[axis] = VALVE_RATED_FLOWS[index - 1]
            slower = capability(
                wrist,
                with_valve_flows(sized_25.hydraulics, tuple(flows)),
                payload=25.0,
                bandwidth=False,
                **workspace(wrist),
            )
            assert float(slower["max_joint_speed"].sel(axis=name).min()) < target


def test_a_faster_requirement_needs_a_larger_valve(wrist: wristdyn.Wrist, sized_25: Sizing) -> None:
    """Doubling the pitch speed (still reachable) never chooses a smaller pitch valve."""
    faster = size(wrist, Requirements(payload=25.0, joint_speed=(3.0, 1.5, 3.0)), grid=GRID)
    assert faster.valve_flows[0] >= sized_25.valve_flows[0]
    assert faster.valve_flows[1] == sized_25.valve_flows[1]


def test_report_lists_every_margin_and_each_is_met(sized_25: Sizing) -> None:
    """report() names the bore, rod and valves and one line per requirement; every margin ratio is >= its factor."""
    text = sized_25.report()
    assert f"bore {sized_25.bore * 1000:g} mm" in text and "L/min" in text
    names = [m.name for m in sized_25.margins]
    assert names == ["payload", "pitch speed", "swing speed", "roll speed"]
    for margin in sized_25.margins:
        assert margin.name in text
    req = sized_25.requirements
    assert sized_25.margins[0].ratio >= req.payload_margin
    for margin in sized_25.margins[1:]:
        assert margin.ratio >= req.speed_margin


def test_a_lower_supply_pressure_needs_a_larger_bore(wrist: wristdyn.Wrist, sized_25: Sizing) -> None:
    """At 6 MPa the bore is at least that at 16 MPa; the circuit's compensator is set and the relief keeps its gap."""
    pressure = 6e6 + ATMOSPHERIC_PRESSURE
    low = size(wrist, Requirements(payload=25.0, supply_pressure=pressure), grid=GRID)
    assert low.bore > sized_25.bore
    base = default_hydraulics().supply
    assert low.hydraulics.supply.compensator_pressure == pressure
    assert low.hydraulics.supply.relief_pressure == pytest.approx(
        pressure + base.relief_pressure - base.compensator_pressure
    )


def test_design_for_hook_rebuilds_the_wrist_per_bore(wrist: wristdyn.Wrist, sized_25: Sizing) -> None:
    """The hook is called with each candidate (bore, rod) in series order; a heavier wrist needs a bore >= before."""
    calls: list[tuple[float, float]] = []

    def heavier(bore: float, rod: float) -> wristdyn.Wrist:
        calls.append((bore, rod))
        return wrist.with_payload(2000.0 * bore)  # 'bodies' 2 kg per mm of bore at P

    sized = size(wrist, Requirements(payload=25.0), grid=GRID, design_for=heavier)
    bores = [b for b, _ in calls]
    assert bores[: len(sized.candidates)] == list(ISO_3320_BORES[: len(sized.candidates)])
    assert sized.bore >= sized_25.bore
    assert all(r == rod_for(b, 0.040**2 / (0.040**2 - 0.022**2)) for b, r in calls)


def test_a_wrist_of_a_design_is_rebuilt_with_each_candidate_bore(wrist: wristdyn.Wrist) -> None:
    """Without a hook, a wrist of a design is sized with its cylinder bodies following the bore.

    The 12/6 mm barrel of the rebuilt design is lighter than the shipped 40/22 mm one, by the steel the
    design's own formulas give, and the rebuilt wrist holds more than the same circuit on the 40 mm bodies.
    """
    hook = design_hook(wrist)
    assert hook is not None and design_hook(wristdyn.load(wrist.urdf_path)) is None  # a user URDF: no design
    small = hook(0.012, 0.006)
    expected = dataclasses.replace(wrist.design.pitch_cylinder, bore=0.012, rod=0.006)
    assert small.design is not None and small.design.pitch_cylinder == expected
    assert small.cylinders["pitch"].barrel_mass < wrist.cylinders["pitch"].barrel_mass
    assert small.cylinders["swing"].rod_mass < wrist.cylinders["swing"].rod_mass
    circuit = with_cylinders(default_hydraulics(), 0.012, 0.006)
    on_rebuilt = capability(small, circuit, bandwidth=False, **workspace(wrist))["max_payload"].min()
    on_shipped = capability(wrist, circuit, bandwidth=False, **workspace(wrist))["max_payload"].min()
    assert float(on_rebuilt) > float(on_shipped)


def test_a_bandwidth_requirement_is_met_at_the_worst_pose(wrist: wristdyn.Wrist) -> None:
    """5 Hz for pitch and swing under the default PID: both bandwidth margins >= 1 on the grid."""
    sized = size(wrist, Requirements(payload=25.0, joint_speed=(1.0, 1.0, 3.0), bandwidth=5.0), grid=2)
    bands = [m for m in sized.margins if m.name.endswith("bandwidth")]
    assert [m.name for m in bands] == ["pitch bandwidth", "swing bandwidth"]
    assert all(m.ratio >= 1.0 for m in bands)
    assert "closed_loop_bandwidth" in sized.maps


@pytest.mark.parametrize(
    ("requirements", "field"),
    [
        (Requirements(payload=1e6), "Requirements.payload"),
        (Requirements(payload=5.0, joint_speed=(200.0, 0.0, 0.0)), "Requirements.joint_speed"),
        (Requirements(payload=5.0, bandwidth=80.0), "Requirements.bandwidth"),
    ],
)
def test_impossible_requirements_are_refused(wrist: wristdyn.Wrist, requirements: Requirements, field: str) -> None:
    """A payload beyond the largest bore, a speed beyond the largest valve and pump, a bandwidth beyond the spool."""
    with pytest.raises(ParameterError, match=field):
        size(wrist, requirements, grid=2)


@pytest.mark.parametrize(
    ("kwargs", "error"),
    [
        ({"payload": -1.0}, ParameterError),
        ({"payload": math.nan}, ParameterError),
        ({"payload": 1.0, "joint_speed": (1.0, 1.0)}, InputShapeError),
        ({"payload": 1.0, "joint_speed": (1.0, -1.0, 0.0)}, ParameterError),
        ({"payload": 1.0, "bandwidth": -1.0}, ParameterError),
        ({"payload": 1.0, "payload_margin": 0.9}, ParameterError),
        ({"payload": 1.0, "supply_pressure": -1.0}, ParameterError),
        ({"payload": 1.0, "area_ratio": 1.0}, ParameterError),
        ({"payload": "heavy"}, ArgumentTypeError),
    ],
)
def test_bad_requirements_are_refused(kwargs: dict, error: type) -> None:
    """Negative, non-finite or mis-shaped requirements and margins below 1 raise the project's errors."""
    with pytest.raises(error):
        Requirements(**kwargs)


def test_bad_arguments_of_size(wrist: wristdyn.Wrist) -> None:
    """Wrong types, a grid below 2 and a supply pressure the pump source refuses raise the project's errors."""
    req = Requirements(payload=1.0)
    with pytest.raises(ArgumentTypeError):
        size("wrist", req)  # type: ignore[arg-type]
    with pytest.raises(ArgumentTypeError):
        size(wrist, {"payload": 1.0})  # type: ignore[arg-type]
    with pytest.raises(ParameterError):
        size(wrist, req, grid=1)
    with pytest.raises(ParameterError):
        size(wrist, dataclasses.replace(req, supply_pressure=2e5), grid=2)
    with pytest.raises(ArgumentTypeError):
        size(wrist, req, grid=2, design_for=lambda bore, rod: "not a wrist")  # type: ignore[arg-type,return-value]


def test_cli_size_prints_the_report(capsys) -> None:
    """`wristdyn size --payload 25 --speed 1.5 1.5 3 --grid 3`: exit 0 and the report of size() for the same input."""
    from wristdyn.cli import commands

    assert commands.main(["size", "--payload", "25", "--speed", "1.5", "1.5", "3", "--grid", "3"]) == 0
    expected = size(wristdyn.load(), Requirements(payload=25.0, joint_speed=(1.5, 1.5, 3.0)), grid=3).report()
    assert capsys.readouterr().out.strip() == expected


def test_cli_size_refuses_an_impossible_payload_and_lists_the_commands(capsys) -> None:
    """An impossible payload exits 2 naming Requirements.payload; --help lists capability and size."""
    from wristdyn.cli import commands

    assert commands.main(["size", "--payload", "1e6", "--grid", "2"]) == 2
    assert "Requirements.payload" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        commands.main(["--help"])
    out = capsys.readouterr().out
    assert "capability" in out and "size" in out

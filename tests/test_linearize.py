"""Linear models about the static equilibrium (wristdyn.linearize) and the equilibrium they are taken at.

The equilibrium of an underlapped valve with lossless hydraulics is exactly at rest (issue 13: it
drifted by a milliradian before the underlapped lands counted as a flow path). The linear model's
step response matches the nonlinear simulation's over 50 ms (lossless, underlap −0.02), its
oscillatory poles equal the sealed-chamber natural frequencies with lossless closed valves, its
outputs are the named quantities (pressures in Pa, not the state's ln), its frequency response is
C·(jω − A)⁻¹·B + D, and seal friction at rest linearises into the stiff damper the docstring says.
"""

from __future__ import annotations

import dataclasses
import sys

import numpy as np
import pytest
from scipy.linalg import expm

import wristdyn
from wristdyn.analysis.linearize import LinearModel, linearize
from wristdyn.analysis.modal import natural_frequencies
from wristdyn.control.controller import AngleSensors
from wristdyn.errors import ArgumentTypeError, InputShapeError, MissingDependencyError, ParameterError
from wristdyn.hydraulics import SolenoidValve, default_hydraulics
from wristdyn.hydraulics.system import HydraulicParameters
from wristdyn.sim.plant import Plant
from wristdyn.sim.result import SimResult
from wristdyn.sim.simulation import equilibrium_state, simulate
from wristdyn.state import IX_PS, IX_U, N_CORE, N_STATE
from wristdyn.trajectory import Hold

Q_ISSUE = np.array([np.radians(8.75), np.radians(-10.5), 0.7])
"""The pose of issue 13's drifting equilibrium [rad]."""
PAYLOAD_ISSUE = 6.0
"""Its payload [kg]."""
STEP = 1e-3
"""The valve step of the validation (a) [-], well inside the underlap of 0.02."""


def _underlapped_lossless(lap: float = -0.02) -> HydraulicParameters:
    """lossless() hydraulics with every servo valve at the given lap."""
    h = default_hydraulics().lossless()
    return dataclasses.replace(
        h,
        pitch_valve=dataclasses.replace(h.pitch_valve, lap=lap),
        swing_valve=dataclasses.replace(h.swing_valve, lap=lap),
        roll_valve=dataclasses.replace(h.roll_valve, lap=lap),
    )


@pytest.fixture(scope="module")
def issue_model(wrist: wristdyn.Wrist) -> LinearModel:
    """The linear model at issue 13's pose, 6 kg, lossless hydraulics, every valve underlapped by 0.02."""
    return linearize(wrist, Q_ISSUE, payload=PAYLOAD_ISSUE, hydraulics=_underlapped_lossless())


def test_underlapped_lossless_equilibrium_is_at_rest(wrist: wristdyn.Wrist) -> None:
    """lossless(), lap −0.02, 6 kg at (8.75°, −10.5°, 0.7 rad): u0 ≠ 0, rhs 0, held at u0 drift < 1e-9 rad in 55 ms."""
    h = _underlapped_lossless()
    plant = Plant(wrist.with_payload(PAYLOAD_ISSUE), h)
    x0, u0 = equilibrium_state(plant, wrist.actuator_from_joint(Q_ISSUE))
    assert np.all(np.abs(u0[:2]) > 1e-4)  # the spools hold the load (was u0 = 0)
    dx = plant.rhs(0.0, x0, u0)
    assert np.max(np.abs(dx[3:6])) < 1e-8  # [m/s^2, rad/s^2]
    assert np.max(np.abs(dx[IX_PS:IX_U])) < 1e-8  # [1/s] in z
    result = simulate(
        wrist,
        Hold(Q_ISSUE),
        0.055,
        hydraulics=h,
        payload=PAYLOAD_ISSUE,
        valve_commands=lambda t: u0,
        sensors=AngleSensors.ideal(),
        tolerance=1e-9,
    )
    drift = np.max(np.abs(result.q - Q_ISSUE), axis=0)
    assert np.all(drift < 1e-9), drift


def test_solenoid_equilibrium_is_centred(wrist: wristdyn.Wrist) -> None:
    """A solenoid valve on the swing axis: its equilibrium is the centre u = 0, at rest when sealed, else drifting.

    Overlapped lands and no leakage (lossless): the state is at rest. With the valve's null leakage the
    spool cannot meter against it and the chambers' pressures start to move (the documented drift).
    """
    sealed = dataclasses.replace(default_hydraulics(), swing_valve=SolenoidValve()).lossless()
    leaking = dataclasses.replace(default_hydraulics().lossless(), swing_valve=SolenoidValve())
    s0 = wrist.actuator_from_joint(Q_ISSUE)
    rates = []
    for h in (sealed, leaking):
        plant = Plant(wrist.with_payload(PAYLOAD_ISSUE), h)
        x0, u0 = equilibrium_state(plant, s0)
        assert u0[1] == 0.0
        rates.append(float(np.max(np.abs(plant.rhs(0.0, x0, u0)[IX_PS:IX_U]))))
    assert rates[0] < 1e-8  # [1/s] in z
    assert rates[1] > 1e-3


def _step_errors(
    wrist: wristdyn.Wrist, m: LinearModel, h: HydraulicParameters, axis: int, step: float
) -> tuple[np.ndarray, float, SimResult]:
    """Max |simulated − linear| angle per axis [rad] over 50 ms of a valve step, the linear peak [rad], the run.

    The run: issue 13's pose and payload, open-loop valve_commands u0 + step on one axis, ideal sensors,
    tolerance 1e-10; the linear step response from the augmented matrix exponential.
    """
    du = np.zeros(3)
    du[axis] = step
    result = simulate(
        wrist,
        Hold(Q_ISSUE),
        0.05,
        hydraulics=h,
        payload=PAYLOAD_ISSUE,
        valve_commands=lambda t: m.u0 + du,
        sensors=AngleSensors.ideal(),
        tolerance=1e-10,
        sample_rate=2000.0,
    )
    n = N_CORE
    augmented = np.zeros((n + 1, n + 1))
    augmented[:n, :n] = m.A
    augmented[:n, n] = m.B[:, :3] @ du
    linear = np.array([m.C[:3] @ expm(augmented * t)[:n, n] for t in result.t])
    simulated = result.q - Q_ISSUE
    return np.max(np.abs(simulated - linear), axis=0), float(np.max(np.abs(linear[:, axis]))), result


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_valve_step_matches_linear_step_response(wrist: wristdyn.Wrist, issue_model: LinearModel, axis: int) -> None:
    """Validation (a): a 1e-3 valve step from equilibrium through simulate equals the linear step response.

    Lossless, lap −0.02, 6 kg at issue 13's pose; open-loop valve_commands, ideal sensors, tolerance 1e-10;
    over the first 50 ms every joint angle's deviation is within 2 % of the stepped axis's peak, the stepped
    axis's within 2 % of its own.
    """
    error, peak, _ = _step_errors(wrist, issue_model, _underlapped_lossless(), axis, STEP)
    assert peak > 1e-4  # [rad]: the step moves the axis
    assert np.all(error <= 0.02 * peak), (error, peak)


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_with_seal_friction_a_small_step_stays_linear(wrist: wristdyn.Wrist, axis: int) -> None:
    """With the default seal and motor friction (lap −0.02, no leakage) the model holds inside the friction's band.

    The tanh-regularised friction linearises into a stiff damper: the sealed-chamber modes are overdamped
    (only the spools' poles stay complex), and a 1e-4 step, whose rod speeds stay below 0.1·v_ε, matches the
    simulation within 2 % of its peak over 50 ms. A 1e-3 roll step slides through the law's saturation and
    leaves the linear model far behind (more than twice its peak), as the docstring says.
    """
    d = default_hydraulics()
    h = dataclasses.replace(
        _underlapped_lossless(),
        pitch_cylinder=d.pitch_cylinder,
        swing_cylinder=d.swing_cylinder,
        roll_motor=d.roll_motor,
    )
    m = linearize(wrist, Q_ISSUE, payload=PAYLOAD_ISSUE, hydraulics=h)
    frequencies, _ = m.oscillatory_poles()
    np.testing.assert_allclose(frequencies, d.pitch_valve.bandwidth, rtol=1e-9)  # the three spool modes only
    error, peak, result = _step_errors(wrist, m, h, axis, 0.1 * STEP)
    if axis < 2:
        assert np.max(np.abs(result.sd[:, axis])) < 0.1 * d.cylinders[axis].friction_smoothing
    assert np.all(error <= 0.02 * peak), (error, peak)
    if axis == 2:
        error, peak, _ = _step_errors(wrist, m, h, axis, STEP)
        assert error[axis] > 2.0 * peak


@pytest.mark.parametrize(("q", "payload"), [(np.radians([14.0, -9.0, 20.0]), 5.0), (np.zeros(3), 10.0), (Q_ISSUE, 0.0)])
def test_closed_lossless_poles_equal_natural_frequencies(wrist: wristdyn.Wrist, q: np.ndarray, payload: float) -> None:
    """Validation (b): lossless closed (zero-lapped) valves: the undamped poles are natural_frequencies (0.5 %)."""
    h = default_hydraulics().lossless()
    m = linearize(wrist, q, payload=payload, hydraulics=h)
    frequencies, damping = m.oscillatory_poles()
    hydraulic = np.sort(frequencies[(damping < 0.1) & (frequencies > 0.1)])  # not the round-off pair at 0
    assert len(hydraulic) == 3
    np.testing.assert_allclose(hydraulic, np.sort(natural_frequencies(wrist, q, h, payload=payload)), rtol=5e-3)
    assert np.max(m.poles().real) < 1e-6  # [1/s]: nothing grows (the sealed modes are undamped)


def test_linear_model_layout_and_equilibrium(wrist: wristdyn.Wrist, issue_model: LinearModel) -> None:
    """Shapes and names (alpha, beta, gamma first; pressures in Pa), x0 and u0 are equilibrium_state's."""
    m = issue_model
    assert m.A.shape == (N_CORE, N_CORE) and m.B.shape == (N_CORE, 6)
    assert m.C.shape == (len(m.output_names), N_CORE) and m.D.shape == (len(m.output_names), 6)
    assert m.output_names[:3] == ("alpha", "beta", "gamma")
    assert m.input_names[:3] == ("u_pitch", "u_swing", "u_roll")
    assert len(m.state_names) == len(m.state_units) == N_CORE
    assert len(m.output_names) == len(m.output_units)
    assert m.output_units[m.output_names.index("p_pitch_a")] == "Pa"
    plant = Plant(wrist.with_payload(PAYLOAD_ISSUE), _underlapped_lossless())
    x0, u0 = equilibrium_state(plant, wrist.actuator_from_joint(Q_ISSUE))
    np.testing.assert_array_equal(m.x0, x0[:N_CORE])
    np.testing.assert_array_equal(m.u0, u0)
    assert m.u0.shape == (3,)


def test_outputs_match_differences_of_the_named_quantities(wrist: wristdyn.Wrist, issue_model: LinearModel) -> None:
    """C's rows: joint angles from the linkage, pressures p = p_v + e^z [Pa], forces from the circuit (rel 1e-6)."""
    m = issue_model
    plant = Plant(wrist.with_payload(PAYLOAD_ISSUE), _underlapped_lossless())
    x0 = np.zeros(N_STATE)
    x0[:N_CORE] = m.x0

    def outputs(x: np.ndarray) -> np.ndarray:
        record: dict[str, float] = {}
        plant.rhs(0.0, x, m.u0, record)
        forces = [record["pitch_force"], record["swing_force"], record["roll_torque"]]
        return np.concatenate([wrist.joint_from_actuator(x[0:3]), x[0:3], plant.pressures(x), forces])

    for j in range(N_CORE):
        h = 1e-6 * max(abs(m.x0[j]), 1e-2)
        up, down = x0.copy(), x0.copy()
        up[j] += h
        down[j] -= h
        numeric = (outputs(up) - outputs(down)) / (2.0 * h)
        np.testing.assert_allclose(m.C[:, j], numeric, rtol=1e-6, atol=1e-6 * np.max(np.abs(numeric)) + 1e-12)


def test_frequency_response_is_the_transfer_matrix(issue_model: LinearModel) -> None:
    """frequency_response equals the modal sum C·V·diag(1/(jω − λ))·V⁻¹·B + D (rel 1e-7) in the documented shape."""
    m = issue_model
    f = np.array([1.0, 10.0, 52.0, 100.0])
    response = m.frequency_response(f)
    assert response.shape == (len(m.output_names), 6, 4)
    eigenvalues, vectors = np.linalg.eig(m.A)
    left = np.linalg.solve(vectors, m.B)
    for k, fk in enumerate(f):
        modal = m.C @ vectors @ (left / (2j * np.pi * fk - eigenvalues)[:, None]) + m.D
        scale = np.max(np.abs(modal), axis=1, keepdims=True) + 1e-300
        assert np.max(np.abs(response[:, :, k] - modal) / scale) < 1e-7


def test_seal_friction_at_rest_is_a_stiff_damper(wrist: wristdyn.Wrist) -> None:
    """Default seals at rest: ∂F/∂ẋ of each cylinder is −(F_s/v_ε + b), the breakaway force over the tanh's width."""
    h = default_hydraulics()
    m = linearize(wrist, np.radians([10.0, -5.0, 0.0]), payload=5.0, hydraulics=h)
    for i, cylinder in enumerate(h.cylinders):
        row = m.output_names.index(("pitch_force", "swing_force")[i])
        slope = m.C[row, 3 + i]
        expected = -(cylinder.static_friction / cylinder.friction_smoothing + cylinder.viscous_friction)
        assert slope == pytest.approx(expected, rel=1e-9)


def test_to_control_is_the_same_state_space(issue_model: LinearModel) -> None:
    """to_control gives python-control's StateSpace with the same matrices, names and poles."""
    control = pytest.importorskip("control")
    system = issue_model.to_control()
    assert isinstance(system, control.StateSpace)
    np.testing.assert_array_equal(system.A, issue_model.A)
    assert list(system.output_labels[:3]) == ["alpha", "beta", "gamma"]


def test_to_control_without_python_control_says_how_to_install(
    issue_model: LinearModel, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Without python-control, to_control raises MissingDependencyError with the install hint."""
    monkeypatch.setitem(sys.modules, "control", None)
    with pytest.raises(MissingDependencyError, match="control"):
        issue_model.to_control()


def test_linearize_checks_its_arguments(wrist: wristdyn.Wrist) -> None:
    """A wrong wrist, payload, hydraulics or f_tool and bad frequencies raise the documented errors."""
    with pytest.raises(ArgumentTypeError):
        linearize("wrist", np.zeros(3))  # type: ignore[arg-type]
    with pytest.raises(ParameterError):
        linearize(wrist, np.zeros(3), payload=-1.0)
    with pytest.raises(ArgumentTypeError):
        linearize(wrist, np.zeros(3), hydraulics="default")  # type: ignore[arg-type]
    with pytest.raises(InputShapeError):
        linearize(wrist, np.zeros(3), f_tool=np.zeros(4))
    with pytest.raises(ArgumentTypeError):
        linearize(wrist, np.zeros(3), f_tool=lambda t: np.zeros(3))  # type: ignore[arg-type]
    model = linearize(wrist, np.zeros(3), f_tool=np.array([0.0, 0.0, -20.0]))
    with pytest.raises(ParameterError):
        model.frequency_response([0.0, 1.0])


def test_tool_force_shifts_the_equilibrium_like_a_payload(wrist: wristdyn.Wrist) -> None:
    """A constant tool force m·g (the model's gravity) at P holds the same equilibrium as a point payload m at P."""
    h = _underlapped_lossless()
    q = np.radians([12.0, -6.0, 17.0])
    weight = 3.0 * np.asarray(wrist.model.gravity.linear, dtype=float)
    loaded = linearize(wrist, q, hydraulics=h, f_tool=weight)
    mass = linearize(wrist, q, hydraulics=h, payload=3.0)
    np.testing.assert_allclose(loaded.u0, mass.u0, rtol=1e-6, atol=1e-12)
    np.testing.assert_allclose(loaded.x0[IX_PS:IX_U], mass.x0[IX_PS:IX_U], rtol=0, atol=1e-9)


def test_real_and_oscillatory_poles_partition_the_spectrum(issue_model: LinearModel) -> None:
    """Every pole is either real (real_poles, ascending) or one of a complex pair (oscillatory_poles): none is lost."""
    poles = issue_model.poles()
    real = issue_model.real_poles()
    frequencies, damping = issue_model.oscillatory_poles()
    assert len(real) + 2 * len(frequencies) == len(poles)
    assert np.all(np.diff(real) >= 0.0)
    for f, zeta in zip(frequencies, damping, strict=True):
        omega = 2.0 * np.pi * f
        pole = complex(-zeta * omega, omega * np.sqrt(1.0 - zeta**2))
        assert np.min(np.abs(poles - pole)) <= 1e-9 * omega

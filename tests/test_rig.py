"""The one-cylinder test rig runs through the wrist's drivers (issue 12: one physics, any driver).

The rig (:mod:`wristdyn.model.rig`) is a mechanism of one actuator: a boom on one revolute joint lifted by a
cylinder across a triangle linkage. Each test checks a property against something worked out independently of
the compiled engine: the URDF's pivot frames, Pinocchio's dynamics plus the circuit, the energy and oil balances.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from wristdyn.control.controller import AngleSensors, PIDController, PIDGains, SensorParameters
from wristdyn.design.urdf_check import check_urdf_text
from wristdyn.errors import ModelError, SimulationError, UsageError
from wristdyn.hydraulics.circuit import circuit
from wristdyn.hydraulics.layout import Actuator, circuit_length, pack_circuit
from wristdyn.hydraulics.system import default_hydraulics
from wristdyn.model.mechanism import Mechanism, MechanismActuator, wrist_mechanism
from wristdyn.model.rig import RIG_ACTUATOR, RigDimensions, one_cylinder_rig, rig_urdf
from wristdyn.sim import packing
from wristdyn.sim.compiled import as_result, compiled_equilibrium, controller_sequence, measure_sequence, run_compiled
from wristdyn.sim.compiled_plant import CompiledPlant
from wristdyn.sim.driver import SampledLoads, run_driver
from wristdyn.sim.health import run_warnings
from wristdyn.sim.packing import pack_mechanism
from wristdyn.sim.result import SimResult
from wristdyn.sim.timing import Integration, timing
from wristdyn.state import (
    A_ENERGY,
    A_FLOW,
    A_FORCE,
    A_GEOMETRIC,
    A_Q,
    A_QD,
    N_AUX,
    QUADRATURES,
    WRIST_ACTUATOR_NAMES,
    aux_offsets,
    state_offsets,
)
from wristdyn.trajectory import ReferenceSample

pytestmark = pytest.mark.nojit  # also run as plain Python by `make nojit` (NUMBA_DISABLE_JIT=1)

ROOT = Path(__file__).resolve().parent.parent
BALANCE_TOLERANCE = 1e-6
"""Relative residual of the energy and oil-volume balances at tolerance 1e-9 (as tests/test_driver.py)."""
RHS_TOLERANCE = 1e-9
"""Relative agreement of the compiled rhs with Pinocchio plus the circuit."""
GAINS = PIDGains(kp=8.0, ki=24.0, kd=0.01)
"""The rig's PID: c·kp ≈ 3.3 rad/s · 8 /rad ≈ 26 1/s (a 4 Hz loop), well below its hydraulic resonance."""


@pytest.fixture(scope="module")
def rig() -> Mechanism:
    return one_cylinder_rig()


@pytest.fixture(scope="module")
def cplant(rig: Mechanism) -> CompiledPlant:
    return CompiledPlant.of_mechanism(rig)


def _step_reference(duration: float, q0: float, q1: float, t_step: float = 0.05) -> np.ndarray:
    """(n_base + 1, 3) rows (q, q̇, q̈) of a step from q0 to q1 at t_step [s]."""
    grid = timing(duration)
    t = np.arange(grid.n_base + 1) * grid.base
    q = np.where(t > t_step, q1, q0)[:, None]
    return np.hstack([q, np.zeros_like(q), np.zeros_like(q)])


def _result(out: dict, cplant: CompiledPlant) -> SimResult:
    return as_result(cplant, out)


def test_rig_urdf_is_clean_shipped_and_matches_its_linkage(rig: Mechanism) -> None:
    """The URDF passes the project's check, the shipped file is the generated one, and its pivots make the linkage.

    The distance between the barrel and rod pivot frames at joint angle q is the cylinder's length
    l + x(q) of the linkage (the triangle closes on the model's own frames), at the limits and between.
    """
    text = rig_urdf()
    assert check_urdf_text(text) == []
    assert (ROOT / "urdf" / "test_rig.urdf").read_text() == text
    model = rig.model
    data = model.createData()
    linkage = rig.linkages[0]
    for q in np.linspace(linkage.angle_min, linkage.angle_max, 7):
        pin.framesForwardKinematics(model, data, np.array([q]))
        barrel = data.oMf[model.getFrameId("barrel_pivot")].translation
        rod = data.oMf[model.getFrameId("rod_pivot")].translation
        assert math.isclose(np.linalg.norm(rod - barrel), linkage.l + linkage.stroke(float(q)), rel_tol=1e-12)
    tool = data.oMf[model.getFrameId("tool")].translation
    assert math.isclose(tool[2] - RigDimensions().joint_height, math.sin(linkage.angle_max), rel_tol=1e-12)
    assert 20.0 <= sum(i.mass for i in model.inertias[1:]) <= 40.0  # a ~1 m, 20-40 kg boom


def test_rig_rhs_equals_pinocchio_plus_the_circuit(rig: Mechanism, cplant: CompiledPlant) -> None:
    """At seeded random states, the compiled rhs is the circuit's rates plus Pinocchio's rigid body, to 1e-9.

    The reference: the circuit function on the rig's own circuit row gives the hydraulic rates and the
    actuator force F; Pinocchio's crba and rnea at q = angle(x), q̇ = D·ẋ give M and b = C·q̇ + g, so
    ẍ = (F + D·(−B·q̇) − D·(b + M·D'·ẋ²)) / (D²·M); the damping power B·q̇² adds to the friction loss and
    the external work is ẋ·D·(−B·q̇) + B·q̇².
    """
    rng = np.random.default_rng(12)
    linkage = rig.linkages[0]
    layout = state_offsets(1)
    row = pack_circuit(rig.fluid, rig.supply, rig.drives)
    damping = float(rig.joint_damping[0])
    data = rig.model.createData()
    p_v = rig.fluid.vapour_pressure
    for _ in range(8):
        x = np.zeros(layout.length)
        x[0] = rng.uniform(0.05, 0.95) * linkage.stroke_max
        x[layout.rate] = rng.uniform(-0.2, 0.2)
        x[layout.supply : layout.spool] = np.log(rng.uniform(1e6, 1.5e7, 3) - p_v)
        x[layout.spool] = rng.uniform(-0.5, 0.5)
        x[layout.spool_rate] = rng.uniform(-20.0, 20.0)
        command = rng.uniform(-1.0, 1.0, 1)
        out: dict[str, float] = {}
        dx = cplant.rhs(0.0, x, command, out)
        ref = np.zeros(layout.length)
        outputs = np.zeros(len(cplant.output_names))
        circuit(row, 0, x, command, ref, outputs, True)
        force = outputs[cplant.output_names.index(f"{RIG_ACTUATOR}_force")]
        s, sd = float(x[0]), float(x[layout.rate])
        angle = linkage.angle(s)
        ratio, ratio_d = linkage.ratio(s), linkage.ratio_derivative(s)
        qd = ratio * sd
        m = pin.crba(rig.model, data, np.array([angle]))[0, 0]
        b = pin.rnea(rig.model, data, np.array([angle]), np.array([qd]), np.zeros(1))[0]
        f_ext = ratio * (-damping * qd)
        ref[0] = sd
        ref[layout.rate] = (force + f_ext - ratio * (b + m * ratio_d * sd * sd)) / (ratio * ratio * m)
        ref[layout.quadrature + QUADRATURES.index("friction_loss")] += damping * qd * qd
        ref[layout.quadrature + QUADRATURES.index("external_work")] = sd * f_ext + damping * qd * qd
        scale = np.maximum(np.abs(ref), 1e-6 * np.max(np.abs(ref)))
        assert np.all(np.abs(dx - ref) <= RHS_TOLERANCE * scale), np.abs(dx - ref) / scale
        assert out[f"{RIG_ACTUATOR}_force"] == force


def test_rig_holds_its_compiled_equilibrium_at_rest(rig: Mechanism, cplant: CompiledPlant) -> None:
    """From the compiled equilibrium at q = 0.2 rad, a 1 s hold under the built-in PID drifts < 1e-6 rad.

    The equilibrium state has zero rates (its rhs vanishes to round-off), so the hold only sees
    the integrator's error.
    """
    q0 = np.array([0.2])
    x0, u0 = compiled_equilibrium(cplant, rig.actuator_from_joint(q0))
    assert np.max(np.abs(cplant.rhs(0.0, x0, u0)[: state_offsets(1).quadrature])) < 1e-6
    duration = 1.0
    hold = _step_reference(duration, 0.2, 0.2)
    controller = PIDController(None, gains=[GAINS])
    result = _result(
        run_compiled(
            cplant, x0, u0, q0, hold, duration, controller=controller, integration=Integration(tolerance=1e-9)
        ),
        cplant,
    )
    assert result.q.shape == (len(result.t), 1)
    assert np.max(np.abs(result.q[:, 0] - 0.2)) < 1e-6


def test_rig_step_through_the_builtin_pid_tracks_and_balances(rig: Mechanism, cplant: CompiledPlant) -> None:
    """A 0.2 → 0.4 rad step under run_compiled's PID settles within 1 mrad and closes both balances to 1e-6."""
    q0 = np.array([0.2])
    x0, u0 = compiled_equilibrium(cplant, rig.actuator_from_joint(q0))
    duration = 1.5
    out = run_compiled(
        cplant, x0, u0, q0, _step_reference(duration, 0.2, 0.4), duration,
        controller=PIDController(None, gains=[GAINS]), integration=Integration(tolerance=1e-9),
    )  # fmt: skip
    result = _result(out, cplant)
    assert abs(result.q[-1, 0] - 0.4) < 1e-3
    assert np.max(result.q[:, 0]) > 0.4  # it moved there (and overshot a little)
    assert set(result.pressures) == {"supply", "lift_a", "lift_b"}
    assert abs(result.energy_balance()["relative_residual"]) < BALANCE_TOLERANCE
    assert abs(result.volume_balance()["relative_residual"]) < BALANCE_TOLERANCE
    assert result.energy_balance()["pump"] > 0.0
    assert result.axis_names == ("boom",) and result.info["actuators"] == ("lift",)
    summary = result.summary()
    assert "boom" in summary and "lift_a" in summary
    warnings = run_warnings(result)  # no cavitation, relief flow or end-stop contact; the boom settles slowly
    assert warnings and all(w.startswith("boom: tracking error has not settled") for w in warnings), warnings


class _Proportional:
    """u = u_hold + kp·(q_ref − q) on the rig's one axis: a plain Python controller for run_driver."""

    sample_rate = 1000.0

    def __init__(self, kp: float, u_hold: np.ndarray) -> None:
        self.kp = kp
        self.u_hold = np.asarray(u_hold, dtype=float)
        self.calls = 0

    def reset(self, t: float, q_measured: np.ndarray) -> None:
        self.calls = 0

    def update(self, t: float, q_measured: np.ndarray, reference: ReferenceSample) -> np.ndarray:
        self.calls += 1
        return np.clip(self.u_hold + self.kp * (reference.q - q_measured), -1.0, 1.0)


def test_rig_step_through_a_python_controller_tracks_and_balances(rig: Mechanism, cplant: CompiledPlant) -> None:
    """A Python P controller on run_driver moves the boom 0.2 → 0.3 rad (to its P offset) and closes both balances.

    A P loop with the equilibrium opening as its bias settles near the reference (within 5 mrad here: the
    load change along the move needs a small error); the driver calls it once per control sample.
    """
    q0 = np.array([0.2])
    x0, u0 = compiled_equilibrium(cplant, rig.actuator_from_joint(q0))
    duration = 1.0
    controller = _Proportional(8.0, u0)
    out = run_driver(
        cplant, x0, u0, q0, _step_reference(duration, 0.2, 0.3), duration,
        controller=controller, integration=Integration(tolerance=1e-9),
    )  # fmt: skip
    result = _result(out, cplant)
    assert controller.calls == round(duration * controller.sample_rate)
    assert abs(result.q[-1, 0] - 0.3) < 5e-3
    assert abs(result.energy_balance()["relative_residual"]) < BALANCE_TOLERANCE
    assert abs(result.volume_balance()["relative_residual"]) < BALANCE_TOLERANCE


def test_rig_stroke_beyond_its_range_raises_naming_the_actuator(rig: Mechanism, cplant: CompiledPlant) -> None:
    """A start state past the extended stroke range stops the run with a SimulationError naming ``lift``."""
    x0, u0 = compiled_equilibrium(cplant, rig.actuator_from_joint(np.array([0.2])))
    _, hi = cplant.stroke_ranges[0]
    bad = x0.copy()
    bad[0] = hi + 1e-3
    with pytest.raises(SimulationError, match=RIG_ACTUATOR) as info:
        run_compiled(
            cplant, bad, u0, np.array([0.2]), _step_reference(0.01, 0.2, 0.2), 0.01,
            controller=PIDController(None, gains=[GAINS]),
        )  # fmt: skip
    assert "stroke" in str(info.value)
    assert cplant.state_problem(bad) is not None and RIG_ACTUATOR in str(cplant.state_problem(bad))
    assert cplant.state_problem(x0) is None


def test_rig_refuses_misuse(rig: Mechanism, cplant: CompiledPlant) -> None:
    """Gains of the wrong count, a run without a controller and a motor on a revolute joint are misuse errors."""
    x0, u0 = compiled_equilibrium(cplant, rig.actuator_from_joint(np.array([0.2])))
    reference = _step_reference(0.01, 0.2, 0.2)
    with pytest.raises(UsageError, match="gains"):
        run_compiled(
            cplant, x0, u0, np.array([0.2]), reference, 0.01, controller=PIDController(None, gains=[GAINS] * 2)
        )
    with pytest.raises(UsageError, match="controller"):
        run_compiled(cplant, x0, u0, np.array([0.2]), reference, 0.01)
    motor = MechanismActuator("spin", "boom", rig.actuators[0].drive.__class__(rig.drives[0].valve, _motor()))
    with pytest.raises(ModelError):
        Mechanism("bad", rig.model, "tool", (motor,), np.zeros(1), np.zeros(1), np.ones(1))


def _motor():  # type: ignore[no-untyped-def]
    from wristdyn.hydraulics.motor import RotaryMotor

    return RotaryMotor()


def _one_axis_sample(row: np.ndarray) -> ReferenceSample:
    """A ReferenceSample of one joint (its constructor checks three; built as the driver builds its samples)."""
    sample = object.__new__(ReferenceSample)
    for name, value in zip(("q", "qd", "qdd"), row, strict=True):
        object.__setattr__(sample, name, np.array([value]))
    return sample


def test_compiled_pid_and_sensors_of_one_axis_match_the_python_ones(cplant: CompiledPlant) -> None:
    """The compiled PID and sensors of one channel give the Python PIDController's and AngleSensors' numbers.

    Seeded random measurements and references through reset and 50 updates; a noisy, quantised, held
    channel of AngleSensors(channels=1) with the pre-drawn noise of the same seed.
    """
    rng = np.random.default_rng(3)
    times = np.arange(50) * 1e-3
    measured = 0.2 + 0.01 * rng.standard_normal((50, 1))
    refs = np.hstack([0.25 + 0.01 * rng.standard_normal((50, 1)), np.zeros((50, 2))])
    controller = PIDController(None, gains=[GAINS])
    u_start = np.array([0.01])
    commands, _ = controller_sequence(cplant, controller, (0.0, measured[0], u_start), times, measured, refs)
    python = PIDController(None, gains=[GAINS])
    python.reset(0.0, measured[0], initial_command=u_start)
    for r, t in enumerate(times):
        sample = _one_axis_sample(refs[r])
        assert np.array_equal(python.update(float(t), measured[r], sample), commands[r])
    sensors = AngleSensors((SensorParameters.encoder(12, noise_std=1e-3, sample_rate=500.0),), seed=7, channels=1)
    compiled_readings = measure_sequence(sensors, times, measured)
    sensors.reset()
    for r, t in enumerate(times):
        assert np.array_equal(sensors.measure(float(t), measured[r]), compiled_readings[r])


def test_the_wrist_is_one_mechanism(wrist) -> None:  # type: ignore[no-untyped-def]
    """The wrist's mechanism has its three actuators, and the n-dependent layouts give the wrist's constants.

    Its packed row is pack_plant's (the wrist's runs are unchanged bit for bit: tests/test_compiled.py).
    """
    hydraulics = default_hydraulics()
    mechanism = wrist_mechanism(wrist, hydraulics)
    assert mechanism.names == WRIST_ACTUATOR_NAMES and mechanism.motors == (False, False, True)
    assert mechanism.joint_names == ("pitch", "swing", "roll")
    assert np.array_equal(pack_mechanism(mechanism), packing.pack_plant(wrist, hydraulics))
    layout = packing.plant_offsets(3, 2)
    assert (layout.damping, layout.disturbance, layout.held, layout.linkages, layout.length) == (
        packing.G_DAMPING, packing.G_DISTURBANCE, packing.G_HELD, packing.G_CYLINDER, packing.N_PLANT_PARAMETERS,
    )  # fmt: skip
    assert tuple(aux_offsets(3)) == (A_Q, A_QD, A_FORCE, A_FLOW, A_ENERGY, A_GEOMETRIC, N_AUX)
    one = packing.plant_offsets(1, 1)
    assert one.length == packing.G_CIRCUIT + circuit_length(1) + 4 + packing.N_CYLINDER_FIELDS


def _boom_and_spindle() -> Mechanism:
    """The rig plus a 5 kg spindle on a continuous joint at the boom's tip, turned by the wrist's roll motor."""
    rig = one_cylinder_rig()
    model = pin.Model(rig.model)
    tip = pin.SE3(np.eye(3), np.array([RigDimensions().boom_length, 0.0, 0.0]))
    spin = model.addJoint(model.getJointId("boom"), pin.JointModelRUBX(), tip, "spin")
    model.appendBodyToJoint(
        spin, pin.Inertia(5.0, np.array([0.0, 0.0, 0.05]), np.diag([0.02, 0.01, 0.01])), pin.SE3.Identity()
    )
    hydraulics = default_hydraulics()
    motor = MechanismActuator("motor", "spin", Actuator(hydraulics.valves[2], hydraulics.roll_motor))
    return Mechanism(
        "boom and spindle", model, "tool", (*rig.actuators, motor), np.array([5.0, 0.1]),
        np.array([rig.lower_limits[0], -math.inf]), np.array([rig.upper_limits[0], math.inf]),
        rig.fluid, rig.supply,
    )  # fmt: skip


def test_a_cylinder_and_a_motor_run_through_the_same_drivers() -> None:
    """Two actuators of two kinds (the boom's cylinder, a spindle's motor): both move and the balances close.

    n = 2 takes the general n x n solve and mixed output blocks; the spindle's off-centre mass loads the boom
    and itself through gravity, so the two axes are coupled.
    """
    mechanism = _boom_and_spindle()
    plant = CompiledPlant.of_mechanism(mechanism)
    q0 = np.array([0.2, 0.0])
    x0, u0 = compiled_equilibrium(plant, mechanism.actuator_from_joint(q0))
    assert np.max(np.abs(plant.rhs(0.0, x0, u0)[: state_offsets(2).quadrature])) < 1e-6
    duration = 0.5
    grid = timing(duration)
    t = np.arange(grid.n_base + 1) * grid.base
    q = np.column_stack([np.where(t > 0.05, 0.25, 0.2), np.where(t > 0.05, 0.3, 0.0)])
    reference = np.hstack([q, np.zeros_like(q), np.zeros_like(q)])
    gains = [GAINS, PIDGains(kp=0.25, ki=0.75)]
    out = run_compiled(
        plant, x0, u0, q0, reference, duration, controller=PIDController(None, gains=gains),
        integration=Integration(tolerance=1e-9),
    )  # fmt: skip
    result = _result(out, plant)
    assert result.q.shape == (len(result.t), 2) and result.command.shape == (len(result.t), 2)
    assert set(result.pressures) == {"supply", "lift_a", "lift_b", "motor_a", "motor_b"}
    assert np.all(np.max(result.q, axis=0) > np.array([0.225, 0.15]))  # both moved past half their step
    assert np.all(np.abs(result.q[-1] - np.array([0.25, 0.3])) < np.array([5e-3, 0.1]))  # and settle (roll: slower)
    assert abs(result.energy_balance()["relative_residual"]) < BALANCE_TOLERANCE
    assert abs(result.volume_balance()["relative_residual"]) < BALANCE_TOLERANCE


def test_rig_loads_and_held_axes_use_the_per_actuator_blocks(rig: Mechanism) -> None:
    """A sampled disturbance torque on the boom does external work the balance accounts for; a held motor stays put.

    The disturbance ramp d(t) = 400·t N.m goes through run_driver's per-period sampling into the
    n-sized disturbance block; holding the spindle's motor (held_axes=(1,)) keeps its angle at exactly 0.
    """
    loaded = CompiledPlant.of_mechanism(rig, disturbance=np.zeros(1))
    q0 = np.array([0.2])
    x0, u0 = compiled_equilibrium(loaded, rig.actuator_from_joint(q0))
    duration = 0.5
    out = run_driver(
        loaded, x0, u0, q0, _step_reference(duration, 0.2, 0.2), duration, controller=_Proportional(8.0, u0),
        integration=Integration(tolerance=1e-9),
        loads=SampledLoads(disturbance=lambda t: np.array([400.0 * t])),
    )  # fmt: skip
    disturbed = _result(out, loaded)
    balance = disturbed.energy_balance()
    assert np.max(np.abs(disturbed.q[:, 0] - 0.2)) > 1e-5  # it pushed the boom (undisturbed: 1e-16, above)
    assert abs(balance["external_work"]) > 1e-3
    assert abs(balance["relative_residual"]) < BALANCE_TOLERANCE
    mechanism = _boom_and_spindle()
    held = CompiledPlant.of_mechanism(mechanism, held_axes=(1,))
    q1 = np.array([0.2, 0.0])
    x1, u1 = compiled_equilibrium(held, mechanism.actuator_from_joint(q1))
    grid = timing(0.2)
    rows = np.zeros((grid.n_base + 1, 6))
    rows[:, 0], rows[:, 1] = 0.25, 0.5  # the motor is asked to turn, but it is held
    result = _result(
        run_compiled(held, x1, u1, q1, rows, 0.2, controller=PIDController(None, gains=[GAINS, PIDGains(kp=0.25)])),
        held,
    )
    assert np.all(result.q[:, 1] == 0.0) and np.max(result.q[:, 0]) > 0.21


def test_rig_payload_and_tool_force_are_the_same_static_load(rig: Mechanism, cplant: CompiledPlant) -> None:
    """A payload m at the boom's tip needs the same holding force as a tool force (0, 0, −m·g) there.

    The payload enters through the unit-payload kernel (M_s, b_s linear in m), the force through the tool
    frame's Jacobian kernel; the difference from the unloaded boom is m·g·L·cos q times dq/dx (F·ẋ = τ·q̇).
    """
    mass, g = 12.0, 9.81  # Pinocchio's gravity
    s0 = rig.actuator_from_joint(np.array([0.3]))
    heavy = CompiledPlant.of_mechanism(rig, payload=mass).required_forces(s0)
    pushed = CompiledPlant.of_mechanism(rig, f_tool=np.array([0.0, 0.0, -mass * g])).required_forces(s0)
    bare = cplant.required_forces(s0)
    linkage = rig.linkages[0]
    expected = mass * g * RigDimensions().boom_length * math.cos(0.3) * linkage.ratio(float(s0[0]))  # F = τ·dq/dx
    assert math.isclose(heavy[0], pushed[0], rel_tol=1e-12)
    assert math.isclose(heavy[0] - bare[0], expected, rel_tol=1e-12)

"""The linearly implicit integrator ROS34PW2 (wristdyn.sim.rosenbrock) and the integrator option.

Accuracy is measured with ideal sensors against a tolerance-1e-9 DOPRI5 run (with quantising encoders
a run is one of many equally valid paths: decision 3).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from numba.core.errors import NumbaExperimentalFeatureWarning

import wristdyn
from wristdyn.control.controller import AngleSensors
from wristdyn.errors import UsageError
from wristdyn.hydraulics import default_hydraulics
from wristdyn.sim.options import AUTO_STIFF_TOLERANCE, resolved_integrator
from wristdyn.trajectory import Hold, ReferenceSample, Sine

Q_TOL = 1e-4
"""The issue's accuracy target against the tolerance-1e-9 reference [rad]."""
BALANCE_TOL = 1e-6
"""Largest relative residual of the energy and volume balances."""
Q_POSE = np.radians([5.0, -4.0, 10.0])
SINE = Sine(Q_POSE, np.radians([15.0, 10.0, 60.0]), np.array([0.5, 0.7, 0.4]), np.array([0.0, 0.5, 1.0]))
FAST = Sine(Q_POSE, np.radians([20.0, 15.0, 90.0]), np.array([2.0, 2.5, 1.5]), np.array([0.0, 0.5, 1.0]))


@pytest.fixture(scope="module")
def wrist() -> wristdyn.Wrist:
    return wristdyn.load()


def _pair(
    wrist: wristdyn.Wrist, reference: object, duration: float, integrator: str = "rosenbrock", **kwargs: object
) -> tuple[object, object]:
    """(integrator at the default tolerance, DOPRI5 at 1e-9), ideal sensors, compiled."""
    common = {"sensors": AngleSensors.ideal(), "engine": "compiled", **kwargs}
    ros = wristdyn.simulate(wrist, reference, duration, integrator=integrator, **common)
    ref = wristdyn.simulate(wrist, reference, duration, integrator="dopri5", tolerance=1e-9, **common)
    return ros, ref


def _balances_close(result: object) -> None:
    energy = result.energy_balance()["relative_residual"]
    volume = result.volume_balance()["relative_residual"]
    assert abs(energy) <= BALANCE_TOL and abs(volume) <= BALANCE_TOL, (energy, volume)


# --- the method -------------------------------------------------------------------------------------------------
def _ros_step(f, jac, x: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """One ROS34PW2 step in numpy with the module's transformed coefficients: (x₁, error estimate)."""
    from wristdyn.sim import rosenbrock as ros

    w = np.eye(len(x)) / (h * ros.ROS_GAMMA) - jac(x)
    u = np.zeros((4, len(x)))
    for i in range(4):
        xi = x + sum(ros.ROS_A[i, j] * u[j] for j in range(i))
        u[i] = np.linalg.solve(w, f(xi) + sum(ros.ROS_C[i, j] / h * u[j] for j in range(i)))
    return x + ros.ROS_M @ u, ros.ROS_E @ u


@pytest.mark.nojit
@pytest.mark.parametrize("jacobian_scale", [1.0, 0.5])
def test_order_three_on_a_smooth_problem_with_an_exact_or_approximate_jacobian(jacobian_scale: float) -> None:
    """The compiled tableau is of order 3: halving h divides the global error by ~8, also with A = 0.5·J (a W-method).

    The embedded estimate is of local order 3 (order 2): halving h divides it by ~8 too.
    """

    def f(x: np.ndarray) -> np.ndarray:  # a damped nonlinear oscillator with a stiff-ish linear part
        return np.array([x[1], -20.0 * x[0] - 3.0 * x[1] - x[0] ** 3])

    def jac(x: np.ndarray) -> np.ndarray:
        return jacobian_scale * np.array([[0.0, 1.0], [-20.0 - 3.0 * x[0] ** 2, -3.0]])

    def solve(h: float) -> np.ndarray:
        x = np.array([1.0, 0.0])
        for _ in range(round(1.0 / h)):
            x, _ = _ros_step(f, jac, x, h)
        return x

    reference = solve(1e-4)
    errors = [np.abs(solve(h) - reference).max() for h in (0.02, 0.01, 0.005)]
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all((ratios > 6.5) & (ratios < 10.0)), ratios
    estimates = [np.abs(_ros_step(f, jac, np.array([1.0, 0.0]), h)[1]).max() for h in (0.02, 0.01, 0.005)]
    est_ratios = np.array(estimates[:-1]) / np.array(estimates[1:])
    assert np.all((est_ratios > 6.0) & (est_ratios < 10.0)), est_ratios


def test_the_compiled_jacobian_against_plant_jacobian(wrist: wristdyn.Wrist, rng: np.random.Generator) -> None:
    """The engine's approximate ∂f/∂x equals plant_jacobian's (Pinocchio's exact derivatives) to 1e-5 per row.

    What differs: the 2n mechanics' columns (s, ṡ) of the accelerations are forward differences at
    the held force (truncation and round-off ~1e-7 of the row's size); the hydraulic rows and
    M_s⁻¹·∂F/∂x are the same analytic partials.
    """
    from wristdyn.sim.compiled_plant import CompiledPlant
    from wristdyn.sim.jacobian import plant_jacobian
    from wristdyn.sim.plant import Plant
    from wristdyn.sim.rosenbrock import jacobian_of
    from wristdyn.sim.simulation import equilibrium_state
    from wristdyn.state import STATE_SCALES

    for payload in (0.0, 6.0):
        plant = Plant(wrist.with_payload(payload) if payload else wrist, default_hydraulics())
        cplant = CompiledPlant(plant)
        x0, _ = equilibrium_state(plant, wrist.actuator_from_joint(Q_POSE))
        for _ in range(3):
            x = x0.copy()
            x[3:6] += rng.normal(0.0, [0.02, 0.02, 0.5])
            x[6:13] += rng.normal(0.0, 0.05, 7)
            x[13:16] = rng.uniform(-0.3, 0.3, 3)
            x[16:19] = rng.normal(0.0, 20.0, 3)
            cmd = rng.uniform(-0.5, 0.5, 3)
            exact, _ = plant_jacobian(plant, 0.0, x, cmd)
            with warnings.catch_warnings():  # the kernels travel as first-class functions, as in every entry
                warnings.simplefilter("ignore", NumbaExperimentalFeatureWarning)
                approx = jacobian_of(cplant._args()[:3], cplant.params, cplant.ints, 0.0, x, cmd, STATE_SCALES.copy())
            row_size = np.abs(exact).max(axis=1)
            row_error = np.abs(approx - exact).max(axis=1)
            assert np.all(row_error <= 1e-5 * row_size), row_error / np.maximum(row_size, 1e-300)
            assert np.array_equal(approx[6:] == 0.0, exact[6:] == 0.0)  # the hydraulic rows: the same partials


# --- accuracy on the maneuvers ----------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("label", "reference", "duration", "payload"),
    [("sine", SINE, 0.6, 10.0), ("fast three-axis", FAST, 0.4, 10.0), ("hold", Hold(Q_POSE), 0.3, 15.0)],
)
def test_accuracy_and_balances_on_the_maneuvers(
    wrist: wristdyn.Wrist, label: str, reference: object, duration: float, payload: float
) -> None:
    """Within 1e-4 rad of DOPRI5 at tolerance 1e-9, energy and volume balances closing to 1e-6, a healthy run."""
    ros, ref = _pair(wrist, reference, duration, payload=payload)
    assert ros.info["integrator"] == "rosenbrock" and ros.info["jacobians"] >= 1
    assert np.abs(ros.q - ref.q).max() <= Q_TOL, label
    _balances_close(ros)
    assert ros.warnings == ref.warnings


def _configuration(name: str) -> dict[str, object]:
    """simulate() options of a circuit variant (the configurations the Jacobian's tests use) or held axes."""
    import dataclasses

    from wristdyn.hydraulics import Accumulator, Fluid, SolenoidValve

    h = default_hydraulics()
    variants = {
        "solenoid": lambda: dataclasses.replace(h, pitch_valve=SolenoidValve(), roll_valve=SolenoidValve()),
        "accumulator": lambda: dataclasses.replace(h, supply=dataclasses.replace(h.supply, accumulator=Accumulator())),
        "lossless": h.lossless,
        "air": lambda: dataclasses.replace(h, fluid=Fluid(air_fraction=0.01)),
    }
    if name == "held roll":
        return {"held_axes": (2,)}
    return {"hydraulics": variants[name]()}


@pytest.mark.parametrize("name", ["solenoid", "accumulator", "lossless", "air", "held roll"])
def test_accuracy_on_circuit_variants_and_held_axes(wrist: wristdyn.Wrist, name: str) -> None:
    """Solenoid valves, an accumulator, lossless hydraulics, entrained air, a held axis: within 1e-4 rad of DOPRI5."""
    ros, ref = _pair(wrist, SINE, 0.25, payload=5.0, **_configuration(name))
    assert np.abs(ros.q - ref.q).max() <= Q_TOL, name
    assert ros.warnings == ref.warnings


def test_demo_maneuver(wrist: wristdyn.Wrist) -> None:
    """The demo maneuver (first 0.8 s): within 1e-4 rad of the reference, balances closing."""
    from wristdyn.cli.demo import DEMO_PAYLOAD, default_maneuver

    ros, ref = _pair(wrist, default_maneuver(), 0.8, payload=DEMO_PAYLOAD)
    assert np.abs(ros.q - ref.q).max() <= Q_TOL
    _balances_close(ros)


def test_closed_valve_hold(wrist: wristdyn.Wrist) -> None:
    """Valves held closed (open loop, zero commands): the reference's slow sag to 1e-4 rad, balances closing."""
    ros, ref = _pair(wrist, Hold(Q_POSE), 0.3, payload=10.0, valve_commands=lambda t: np.zeros(3))
    assert np.abs(ros.q - ref.q).max() <= Q_TOL
    assert np.abs(ros.q - ros.q[0]).max() > 0.0  # it does move (leakage), and the reference with it
    _balances_close(ros)


def test_end_stop_contact(wrist: wristdyn.Wrist) -> None:
    """Pitch driven open loop into its end stop: the contact is reported as by the reference, the angles agree."""
    ros, ref = _pair(wrist, Hold(Q_POSE), 0.3, payload=5.0, valve_commands=lambda t: np.array([0.4, 0.0, 0.0]))
    contact = [w for w in ref.warnings if "end-stop" in w]
    assert contact, ref.warnings
    assert [w.split(":")[0] for w in ros.warnings if "end-stop" in w] == [w.split(":")[0] for w in contact]
    assert np.abs(ros.q - ref.q).max() <= Q_TOL


class _Proportional:
    """A plain Python P controller (runs on the compiled driver)."""

    sample_rate = 1000.0

    def reset(self, t: float, q_measured: np.ndarray) -> None:
        """Nothing to reset."""

    def update(self, t: float, q_measured: np.ndarray, reference: ReferenceSample) -> np.ndarray:
        """clip(kp·(q_ref − q), −1, 1)."""
        return np.clip(np.array([7.5, 10.0, 0.25]) * (reference.q - q_measured), -1.0, 1.0)


def test_driver_path_with_a_python_controller(wrist: wristdyn.Wrist) -> None:
    """A Python controller on the compiled driver with ROS34PW2: within 1e-4 rad of the reference, balances closing."""
    ros, ref = _pair(wrist, SINE, 0.3, controller=_Proportional())
    assert ros.info["engine"] == "compiled-driver" and ros.info["integrator"] == "rosenbrock"
    assert np.abs(ros.q - ref.q).max() <= Q_TOL
    _balances_close(ros)


# --- the option -------------------------------------------------------------------------------------------------
@pytest.mark.nojit
def test_auto_rule() -> None:
    """The "auto" rule: switching on a compiled engine at tolerance >= 1e-8, else (and on Python) DOPRI5."""
    assert resolved_integrator("auto", 1e-6, True) == "auto"
    assert resolved_integrator("auto", AUTO_STIFF_TOLERANCE, True) == "auto"
    assert resolved_integrator("auto", 1e-9, True) == "dopri5"
    assert resolved_integrator("auto", 1e-6, False) == "dopri5"
    for name in ("dopri5", "rk4", "rosenbrock"):
        assert resolved_integrator(name, 1e-6, True) == name


@pytest.mark.nojit
def test_option_validation(wrist: wristdyn.Wrist) -> None:
    """An unknown integrator, and "rosenbrock" on the Python engine, are UsageErrors naming the alternatives."""
    with pytest.raises(UsageError, match="rosenbrock"):
        wristdyn.simulate(wrist, Hold(Q_POSE), 0.01, integrator="implicit")
    with pytest.raises(UsageError, match="dopri5"):
        wristdyn.simulate(wrist, Hold(Q_POSE), 0.01, integrator="rosenbrock", engine="python")


@pytest.mark.nojit
def test_auto_on_the_python_engine_runs_dopri5(wrist: wristdyn.Wrist) -> None:
    """integrator="auto" with engine="python" runs DOPRI5, bit for bit as integrator="dopri5"."""
    auto = wristdyn.simulate(wrist, Hold(Q_POSE), 0.005, integrator="auto", engine="python")
    dopri = wristdyn.simulate(wrist, Hold(Q_POSE), 0.005, integrator="dopri5", engine="python")
    assert auto.info["integrator"] == "dopri5"
    np.testing.assert_array_equal(auto.q, dopri.q)


def test_auto_on_the_compiled_engine(wrist: wristdyn.Wrist) -> None:
    """integrator="auto" switches to ROS34PW2 on a hold (DOPRI5 is bound by stiffness there) and back when moving.

    On the hold it takes under half DOPRI5's rhs evaluations; on the demo maneuver (moves and rests) it
    takes fewer rhs evaluations than DOPRI5 and stays within 1e-4 rad of the reference, balances
    closing; at 1e-9 it is DOPRI5.
    """
    from wristdyn.cli.demo import DEMO_PAYLOAD, default_maneuver

    hold, _ = _pair(wrist, Hold(Q_POSE), 0.2, payload=15.0)
    common = {"sensors": AngleSensors.ideal(), "engine": "compiled"}
    auto = wristdyn.simulate(wrist, Hold(Q_POSE), 0.2, payload=15.0, integrator="auto", **common)
    dopri = wristdyn.simulate(wrist, Hold(Q_POSE), 0.2, payload=15.0, integrator="dopri5", **common)
    assert auto.info["integrator"] == "auto" and auto.info["jacobians"] >= 1
    assert auto.info["rhs"] < 0.5 * dopri.info["rhs"]
    assert np.abs(auto.q - hold.q).max() <= Q_TOL
    demo, ref = _pair(wrist, default_maneuver(), 1.2, "auto", payload=DEMO_PAYLOAD)
    demo_dopri = wristdyn.simulate(wrist, default_maneuver(), 1.2, payload=DEMO_PAYLOAD, **common)
    assert demo.info["factorizations"] > 0 and demo.info["rhs"] < demo_dopri.info["rhs"]
    assert np.abs(demo.q - ref.q).max() <= Q_TOL
    _balances_close(demo)
    tight = wristdyn.simulate(wrist, SINE, 0.02, integrator="auto", tolerance=1e-9, engine="compiled")
    assert tight.info["integrator"] == "dopri5"


@pytest.mark.nojit
def test_step_underflow_reports_the_candidates_error_else_underflow(wrist: wristdyn.Wrist) -> None:
    """Both integrators' exit on a step below 1e-12 s: the candidate's own error, else ERR_STEP_UNDERFLOW.

    x_new's own state error at t + h if it has one, else ERR_STEP_UNDERFLOW at (x, t); the failing
    state lands in err_state either way.
    """
    from wristdyn.sim.compiled_plant import CompiledPlant
    from wristdyn.sim.integrators import _step_underflow
    from wristdyn.sim.packing import ERR_NON_FINITE, ERR_STEP_UNDERFLOW
    from wristdyn.sim.plant import Plant
    from wristdyn.sim.simulation import equilibrium_state

    plant = Plant(wrist, default_hydraulics())
    cplant = CompiledPlant(plant)
    x, _ = equilibrium_state(plant, wrist.actuator_from_joint(Q_POSE))
    err_state = np.zeros_like(x)
    code, t = _step_underflow(cplant.params, cplant.ints, x, x + 1e-9, err_state, 0.25, 1e-13)
    assert (code, t) == (ERR_STEP_UNDERFLOW, 0.25) and np.array_equal(err_state, x)
    bad = x.copy()
    bad[4] = np.nan
    code, t = _step_underflow(cplant.params, cplant.ints, x, bad, err_state, 0.25, 1e-13)
    assert (code, t) == (ERR_NON_FINITE, 0.25 + 1e-13) and np.isnan(err_state[4])

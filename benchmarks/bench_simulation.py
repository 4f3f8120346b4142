"""Closed-loop simulation: real-time factor and accuracy, against scipy LSODA restarted each control period.

For the demo maneuver and a three-axis tracking maneuver (10 s, or 1 s with --quick)
at 1 kHz control, times ``wristdyn.simulate`` (each available engine) and the same
plant integrated by ``scipy.integrate.solve_ivp(method="LSODA")`` restarted every
control period — the naive approach — in the same run, and measures each one's largest
joint-angle error against a tight-tolerance reference; and a plain Python P controller
on the compiled driver (wristdyn.sim.driver) against the Python engine and the built-in PID
compiled. Also reports the peak resident memory and how the result grows with duration, and, per
shipped maneuver, DOPRI5 (before) against the linearly implicit ROS34PW2 (after) with the floor of one
rhs evaluation per control period, and the fixed cost of one simulate() call (a one-period run).

Usage: python benchmarks/bench_simulation.py [--quick]
"""

from __future__ import annotations

import argparse
import importlib.util
import math
import sys
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _timing import Row, peak_rss_mb, write_results

import wristdyn
from wristdyn.cli.demo import DEMO_PAYLOAD, default_maneuver
from wristdyn.control.controller import AngleSensors, PIDController
from wristdyn.hydraulics import default_hydraulics
from wristdyn.sim.plant import Plant
from wristdyn.sim.simulation import equilibrium_state
from wristdyn.trajectory import Hold, ReferenceSample, Sine


def tracking_maneuver(duration: float) -> Sine:
    """Three axes at once: sines of 0.5, 0.7 and 0.3 Hz around a tilted pose."""
    del duration
    return Sine(
        np.radians([5.0, -4.0, 0.0]),
        np.radians([20.0, 15.0, 90.0]),
        np.array([0.5, 0.7, 0.3]),
        np.array([0.0, 0.5, 1.0]),
    )


def simulate_lsoda(
    wrist: wristdyn.Wrist, reference: object, duration: float, payload: float
) -> tuple[np.ndarray, float]:
    """The naive baseline: solve_ivp(LSODA) on the same plant, restarted at every control period.

    Returns:
        (q at each control instant (n, 3) [rad], wall time [s]).
    """
    from wristdyn.trajectory import as_trajectory

    traj = as_trajectory(reference)
    plant_wrist = wrist.with_payload(payload)
    hyd = default_hydraulics()
    plant = Plant(plant_wrist, hyd)
    ctrl = PIDController(plant_wrist, hyd, feedforward=True)
    sensors = AngleSensors()
    q0 = traj.sample(0.0).q
    x, u_eq = equilibrium_state(plant, wrist.actuator_from_joint(q0))
    sensors.reset()
    ctrl.reset(0.0, sensors.measure(0.0, q0), initial_command=u_eq)
    period = 1.0 / ctrl.sample_rate
    n = round(duration / period)
    qs = np.zeros((n + 1, 3))
    t0 = time.perf_counter()
    for k in range(n + 1):
        tk = k * period
        q = np.array([plant.linkages[0].unchecked(float(x[0]))[0], plant.linkages[1].unchecked(float(x[1]))[0], x[2]])
        qs[k] = q
        if k == n:
            break
        command = np.asarray(ctrl.update(tk, sensors.measure(tk, q), traj.sample(tk)), dtype=float)
        sol = solve_ivp(
            lambda t, xx, c=command: plant.rhs(t, xx, c), (tk, tk + period), x, method="LSODA", rtol=1e-6, atol=1e-9
        )
        x = sol.y[:, -1]
    return qs, time.perf_counter() - t0


def _tolerance_rows(
    wrist: wristdyn.Wrist, reference: object, duration: float, label: str, q_tight: np.ndarray
) -> list[Row]:
    """The compiled engine at two tolerances, with the default encoders and with ideal sensors.

    With quantised encoders a perturbation of 1e-12 can flip one measurement by a count
    (3.8e-4 rad at 14 bits) and the closed loop then follows a different, equally valid
    path, so the integration error is measured with ideal sensors against an ideal-sensor
    reference at tolerance 1e-9; the encoder rows give the speed and the size of that spread.
    """
    out = []
    ideal_ref = wristdyn.simulate(
        wrist, reference, duration, payload=DEMO_PAYLOAD, tolerance=1e-9, sensors=AngleSensors.ideal()
    ).q
    for sensor_label, sensors, q_ref in (
        ("encoders", None, q_tight),
        ("ideal sensors", AngleSensors.ideal(), ideal_ref),
    ):
        for tol in (1e-6, 1e-5):
            best, result = math.inf, None
            for _ in range(3):
                t0 = time.perf_counter()
                result = wristdyn.simulate(
                    wrist, reference, duration, payload=DEMO_PAYLOAD, tolerance=tol, sensors=sensors, engine="compiled"
                )
                best = min(best, time.perf_counter() - t0)
            assert result is not None
            err = float(np.abs(result.q - q_ref).max())
            out.append(
                Row(
                    f"{label}: simulate (compiled, {sensor_label}, tol {tol:g}), best of 3",
                    best,
                    "real time",
                    duration,
                    f"{duration / best:.1f}x real time; max |q - q_tight({sensor_label})| {err:.1e} rad",
                )
            )
    return out


def shipped_maneuvers(quick: bool) -> list[tuple[str, object, float, dict[str, object]]]:
    """The issue's five maneuvers: (label, reference, duration [s], simulate() options).

    The demo, the 10 s three-axis sine, a fast three-axis move that opens the valves wide, a hold
    off-centre with the valves closed (open loop, zero commands: on the driver) and pitch driven
    open loop into its end stop (on the driver).
    """
    pose = np.radians([5.0, -4.0, 10.0])
    fast = Sine(pose, np.radians([20.0, 15.0, 90.0]), np.array([2.0, 2.5, 1.5]), np.array([0.0, 0.5, 1.0]))
    long_duration = 0.4 if quick else 10.0
    short = 0.3 if quick else 2.0
    return [
        ("demo", default_maneuver(), 0.3 if quick else float(default_maneuver().times[-1]), {"payload": DEMO_PAYLOAD}),
        (
            f"three-axis sine {long_duration:g} s",
            tracking_maneuver(long_duration),
            long_duration,
            {"payload": DEMO_PAYLOAD},
        ),
        ("fast three-axis move", fast, short, {"payload": DEMO_PAYLOAD}),
        ("closed-valve hold, 15 kg", Hold(pose), short, {"payload": 15.0, "valve_commands": lambda t: np.zeros(3)}),
        (
            "end-stop contact",
            Hold(pose),
            short,
            {"payload": 5.0, "valve_commands": lambda t: np.array([0.4, 0.0, 0.0])},
        ),
    ]


def _rhs_floor_seconds(wrist: wristdyn.Wrist, payload: float, count: int = 20000) -> float:
    """The cost of one compiled rhs evaluation [s]: a compiled loop of ``count`` calls at an equilibrium state."""
    import numba

    from wristdyn.sim.compiled_plant import CompiledPlant
    from wristdyn.sim.mechanics import _make_work
    from wristdyn.sim.packing import I_N_OUTPUTS
    from wristdyn.sim.rhs import _rhs
    from wristdyn.sim.run_data import PlantData

    @numba.njit
    def loop(kernels, p, ip, x, cmd, count):  # type: ignore[no-untyped-def]
        pd = PlantData(kernels[0], kernels[1], kernels[2], p, ip)
        wk = _make_work(p, ip)
        dx = np.zeros(x.shape[0])
        out = np.zeros(ip[I_N_OUTPUTS])
        total = 0.0
        for i in range(count):
            x[3] = 1e-9 * i  # a different state each call
            _rhs(pd, 0.0, x, cmd, dx, out, False, wk)
            total += dx[3]
        return total

    plant = Plant(wrist.with_payload(payload), default_hydraulics())
    cplant = CompiledPlant(plant)
    x, u = equilibrium_state(plant, wrist.actuator_from_joint(np.radians([5.0, -4.0, 10.0])))
    args = (cplant._args()[:3], cplant.params, cplant.ints, x.copy(), u.copy())
    loop(*args, 10)
    best = math.inf
    for _ in range(5):
        t0 = time.perf_counter()
        loop(*args, count)
        best = min(best, (time.perf_counter() - t0) / count)
    return best


def _fixed_cost_rows(wrist: wristdyn.Wrist, quick: bool) -> list[Row]:
    """The fixed cost of one simulate() call: a one-control-period run (1 ms), best of 20 (5 with --quick).

    For the demo's closed loop (the built-in PID, fully compiled), the closed-valve hold (open-loop
    commands, fully compiled) and a Python controller on the driver: set-up (checks, plant, packing,
    equilibrium, controller reset), the compiled call and the result with its health checks.
    """
    pose = np.radians([5.0, -4.0, 10.0])
    cases: list[tuple[str, object, dict[str, object]]] = [
        ("demo (built-in PID, compiled)", default_maneuver(), {"payload": DEMO_PAYLOAD, "engine": "compiled"}),
        (
            "closed-valve hold (open loop, compiled)",
            Hold(pose),
            {"payload": 15.0, "valve_commands": lambda t: np.zeros(3)},
        ),
        ("hold, Python P controller (driver)", Hold(pose), {"payload": 15.0, "controller": ProportionalController()}),
    ]
    rows = []
    for label, reference, options in cases:
        common = {"sensors": AngleSensors.ideal(), **options}
        result = wristdyn.simulate(wrist, reference, 0.001, **common)
        best = math.inf
        for _ in range(5 if quick else 20):
            t0 = time.perf_counter()
            result = wristdyn.simulate(wrist, reference, 0.001, **common)
            best = min(best, time.perf_counter() - t0)
        rows.append(
            Row(
                f"fixed cost of simulate(): {label}, one 1 ms period, best of {5 if quick else 20}",
                best,
                "one 1 ms control period of real time",
                0.001,
                f"{best * 1e3:.2f} ms per call ({result.info['engine']}): {best / 2.0:.2%} of a 2 s maneuver",
            )
        )
    return rows


def _integrator_rows(wrist: wristdyn.Wrist, quick: bool) -> list[Row]:
    """Per shipped maneuver: DOPRI5 (before), ROS34PW2 and "auto" (after) at tolerance 1e-6, same run, ideal sensors.

    Each row: the real-time factor (best of 3), the largest angle error against a tolerance-1e-9
    DOPRI5 run, steps, rhs evaluations, and the floor: one compiled rhs evaluation per control period.
    """
    rows: list[Row] = []
    t_rhs = _rhs_floor_seconds(wrist, DEMO_PAYLOAD)
    floor_rtf = 1.0 / (1000.0 * t_rhs)
    rows.append(
        Row(
            "floor: one compiled rhs evaluation per 1 ms control period",
            t_rhs * 1000.0,
            "real time",
            1.0,
            f"{t_rhs * 1e6:.2f} us per rhs: {floor_rtf:.0f}x real time at most with one evaluation per period",
        )
    )
    for label, reference, duration, options in shipped_maneuvers(quick):
        common = {"sensors": AngleSensors.ideal(), "engine": "compiled", **options}
        ref = wristdyn.simulate(wrist, reference, duration, tolerance=1e-9, integrator="dopri5", **common)
        walls: dict[str, float] = {}
        for integrator in ("dopri5", "rosenbrock", "auto"):
            best, result = math.inf, None
            for _ in range(3):
                t0 = time.perf_counter()
                result = wristdyn.simulate(wrist, reference, duration, integrator=integrator, **common)
                best = min(best, time.perf_counter() - t0)
            assert result is not None
            walls[integrator] = best
            err = float(np.abs(result.q - ref.q).max())
            info = result.info
            periods = duration * 1000.0
            extra = ""
            if integrator != "dopri5":
                extra = f", {info['jacobians']} Jacobians, {info['factorizations']} LUs"
            rows.append(
                Row(
                    f"{label}: {integrator} (tol 1e-6, ideal sensors, {info['engine']})",
                    best,
                    "real time" if integrator == "dopri5" else "dopri5, same run",
                    duration if integrator == "dopri5" else walls["dopri5"],
                    f"{duration / best:.1f}x real time ({duration / best / floor_rtf:.0%} of the floor); "
                    f"max |q - q(dopri5, 1e-9)| {err:.1e} rad; {info['steps'] / periods:.2f} steps and "
                    f"{info['rhs'] / periods:.1f} rhs per period, {info['rejected']} rejected{extra}",
                )
            )
    return rows


class ProportionalController:
    """A plain Python P controller to the wristdyn.Controller protocol (examples/custom_controller.py's), at 1 kHz."""

    sample_rate = 1000.0

    def __init__(self, kp: tuple[float, float, float] = (7.5, 10.0, 0.25)) -> None:
        self.kp = np.asarray(kp, dtype=float)

    def reset(self, t: float, q_measured: np.ndarray) -> None:
        """Nothing to reset."""

    def update(self, t: float, q_measured: np.ndarray, reference: ReferenceSample) -> np.ndarray:
        """The spool commands clip(kp·(q_ref − q_measured), −1, 1) (3,) [-]."""
        return np.clip(self.kp * (reference.q - q_measured), -1.0, 1.0)


def _python_controller_rows(
    wrist: wristdyn.Wrist, reference: object, duration: float, label: str, python_duration: float
) -> list[Row]:
    """A Python P controller on the compiled driver vs the Python engine, and the built-in PID compiled, same run.

    The driver calls the controller from Python once per control sample and integrates
    the plant compiled in between; the built-in PID runs entirely compiled. Best of 3
    for the compiled runs; the Python engine is timed over ``python_duration`` once.
    """
    best: dict[str, float] = {}
    for name, kwargs in (
        ("driver", {"controller": ProportionalController()}),
        ("builtin", {"engine": "compiled"}),
    ):
        best[name] = math.inf
        for _ in range(3):
            t0 = time.perf_counter()
            result = wristdyn.simulate(wrist, reference, duration, payload=DEMO_PAYLOAD, **kwargs)
            best[name] = min(best[name], time.perf_counter() - t0)
        if name == "driver":
            assert result.info["engine"] == "compiled-driver", result.info["engine"]
    t0 = time.perf_counter()
    wristdyn.simulate(
        wrist, reference, python_duration, payload=DEMO_PAYLOAD, controller=ProportionalController(), engine="python"
    )
    python_rtf = python_duration / (time.perf_counter() - t0)
    driver_rtf, builtin_rtf = duration / best["driver"], duration / best["builtin"]
    samples = round(duration * ProportionalController.sample_rate)
    extra = (best["driver"] - best["builtin"]) / samples * 1e6
    return [
        Row(
            f"{label}: Python P controller, compiled driver, best of 3",
            best["driver"],
            "built-in PID, fully compiled",
            best["builtin"],
            f"{driver_rtf:.1f}x real time (built-in PID compiled {builtin_rtf:.1f}x, ratio "
            f"{driver_rtf / builtin_rtf:.2f}); {extra:+.1f} us per control sample",
        ),
        Row(
            f"{label}: Python P controller, Python engine ({python_duration:g} s, scaled)",
            duration / python_rtf,
            "the same on the compiled driver",
            best["driver"],
            f"{python_rtf:.2f}x real time; the driver is {driver_rtf / python_rtf:.0f}x faster",
        ),
    ]


def main(argv: list[str] | None = None) -> list[Row]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="short maneuvers (CI)")
    args = parser.parse_args(argv)
    wrist = wristdyn.load()
    long_duration = 0.4 if args.quick else 10.0
    cases = [
        ("demo maneuver", default_maneuver(), 0.3 if args.quick else float(default_maneuver().times[-1])),
        (f"3-axis tracking, {long_duration:g} s", tracking_maneuver(long_duration), long_duration),
    ]
    engines = ["python"]
    if importlib.util.find_spec("wristdyn.sim.compiled") is not None:
        engines.append("compiled")
    rows: list[Row] = []
    memory: dict[str, float] = {}
    for engine in engines:  # compile (or load from numba's cache) each engine's code before any row is timed
        wristdyn.simulate(wrist, cases[0][1], 0.002, payload=DEMO_PAYLOAD, engine=engine)
    for label, reference, duration in cases:
        ref = wristdyn.simulate(
            wrist,
            reference,
            duration,
            payload=DEMO_PAYLOAD,
            tolerance=1e-9,
            **({"engine": engines[-1]} if len(engines) > 1 else {}),
        )
        q_ref = ref.q[::1]
        timings: dict[str, float] = {}
        for engine in engines:
            kwargs = {"engine": engine} if len(engines) > 1 else {}
            t0 = time.perf_counter()
            result = wristdyn.simulate(wrist, reference, duration, payload=DEMO_PAYLOAD, **kwargs)
            wall = time.perf_counter() - t0
            timings[engine] = wall
            err = float(np.abs(result.q - q_ref).max())
            rows.append(
                Row(
                    f"{label}: simulate ({engine}, tol 1e-6)",
                    wall,
                    "real time",
                    duration,
                    f"{duration / wall:.2f}x real time; max |q - q_tight| {err:.1e} rad",
                )
            )
            memory[f"{label} {engine}: result arrays [MB]"] = result.nbytes / 1e6
        if engines[-1] == "compiled" and label.startswith("3-axis"):
            rows.extend(_tolerance_rows(wrist, reference, duration, label, q_ref))
            python_duration = min(duration, 0.1 if args.quick else 1.0)
            rows.extend(_python_controller_rows(wrist, reference, duration, label, python_duration))
        lsoda_duration = min(duration, 0.1 if args.quick else 2.0)
        q_lsoda, wall = simulate_lsoda(wrist, reference, lsoda_duration, DEMO_PAYLOAD)
        err = float(np.abs(q_lsoda - q_ref[: len(q_lsoda)]).max())
        base = timings[engines[0]] * lsoda_duration / duration
        rows.append(
            Row(
                f"{label}: scipy LSODA restarted each 1 ms ({lsoda_duration:g} s)",
                wall,
                f"simulate ({engines[0]}) scaled to {lsoda_duration:g} s",
                base,
                f"{lsoda_duration / wall:.2f}x real time; max |q - q_tight| {err:.1e} rad",
            )
        )
    rows.extend(_fixed_cost_rows(wrist, args.quick))
    rows.extend(_integrator_rows(wrist, args.quick))
    peak = peak_rss_mb()
    memory["peak resident memory of this process [MB]"] = peak
    per_second = memory.get(f"3-axis tracking, {long_duration:g} s {engines[-1]}: result arrays [MB]", math.nan)
    memory["result growth [MB per simulated second at 1 kHz]"] = per_second / long_duration
    write_results(
        "simulation", "Closed-loop simulation at 1 kHz control: real-time factor and accuracy", rows, {"memory": memory}
    )
    for k, v in memory.items():
        print(f"{k}: {v:.2f}")
    return rows


if __name__ == "__main__":
    main()

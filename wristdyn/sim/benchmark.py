"""A manual benchmark of the compiled engine (:func:`benchmark`): real-time factors, accuracy, batch throughput."""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..control.controller import AngleSensors, PIDController
from .batch import run_batch
from .compiled import run_compiled, sample_reference
from .compiled_plant import CompiledPlant
from .entries import warmup
from .timing import Integration, timing


def benchmark(
    *,
    duration: float = 10.0,
    payload: float = 10.0,
    tolerances: Sequence[float] = (1e-6, 1e-5, 1e-4),
    reference_tolerance: float = 1e-9,
    batch_size: int = 1000,
    batch_duration: float = 0.2,
    sequential_sample: int = 50,
    python_duration: float = 0.2,
    repeat: int = 3,
) -> dict[str, Any]:
    """Measure the engine (for reports, not asserts): real-time factors, accuracy, batch throughput.

    The maneuver is a three-axis sine (α 10 ± 15°, β −5 ± 10°, γ ± 60° at 0.5, 0.7 and
    0.4 Hz) with a payload at P, the default circuit, PIDController with feedforward at
    1 kHz and the default (quantised, noisy) sensors; the accuracy is also measured
    with ideal sensors, where quantisation cannot flip a measurement.

    Args:
        duration: Length of the maneuver [s].
        payload: Payload [kg].
        tolerances: dopri5 tolerances to time.
        reference_tolerance: Tolerance of the accuracy reference.
        batch_size: N of the batch.
        batch_duration: Length of each batch run [s].
        sequential_sample: Sequential runs actually timed (the rest extrapolated).
        python_duration: Length of the Python-engine run that is timed and scaled [s].
        repeat: Best of this many timings.

    Returns:
        Name → number (seconds, factors, radians) or nested dicts.
    """
    import wristdyn

    from ..hydraulics.system import default_hydraulics
    from ..trajectory import Sine
    from .plant import Plant
    from .simulation import equilibrium_state, simulate

    out: dict[str, Any] = {"load_or_compile": warmup()}
    wrist = wristdyn.load()
    hyd = default_hydraulics()
    loaded = wrist.with_payload(payload)
    maneuver = Sine(
        center=np.radians([10.0, -5.0, 0.0]),
        amplitude=np.radians([15.0, 10.0, 60.0]),
        frequency=np.array([0.5, 0.7, 0.4]),
    )
    plant = Plant(loaded, hyd)
    cplant = CompiledPlant(plant, unloaded=wrist, payload=payload)
    q_start = maneuver.sample(0.0).q
    x0, u_eq = equilibrium_state(plant, wrist.actuator_from_joint(q_start))
    controller = PIDController(loaded, hyd, feedforward=True)
    start = time.perf_counter()
    ref = sample_reference(maneuver, timing(duration).times)
    out["reference_sampling"] = time.perf_counter() - start
    for label, sensors in (("sensors", AngleSensors()), ("ideal_sensors", AngleSensors.ideal())):
        exact = run_compiled(
            cplant, x0, u_eq, q_start, ref, duration, controller=controller, sensors=sensors,
            integration=Integration(tolerance=reference_tolerance),
        )  # fmt: skip
        rows = {}
        for tol in tolerances:
            best = math.inf
            for _ in range(repeat):
                run = run_compiled(
                    cplant,
                    x0,
                    u_eq,
                    q_start,
                    ref,
                    duration,
                    controller=controller,
                    sensors=sensors,
                    integration=Integration(tolerance=tol),
                )
                best = min(best, run["wall_time"])
            rows[tol] = {
                "real_time_factor": duration / best,
                "wall_time": best,
                "max_dq_vs_reference": float(np.max(np.abs(run["q"] - exact["q"]))),
                **run["stats"],
            }
        out[label] = rows
    # Batch of payloads vs the same runs one by one.
    payloads = np.linspace(0.0, 12.0, batch_size)
    timings = {}
    for parallel in (True, False):
        best = math.inf
        for _ in range(repeat):
            batch = run_batch(wrist, maneuver, batch_duration, payload=payloads, parallel=parallel)
            best = min(best, batch.wall_time + batch.setup_time)
        timings["batch_threads" if parallel else "batch_one_thread"] = best
    picks = np.linspace(0, batch_size - 1, sequential_sample).astype(int)
    start = time.perf_counter()
    for m in payloads[picks]:
        w_m = wrist.with_payload(float(m)) if m > 0.0 else wrist
        p_m = Plant(w_m, hyd)
        c_m = CompiledPlant(p_m, unloaded=wrist, payload=float(m))
        x_m, u_m = equilibrium_state(p_m, wrist.actuator_from_joint(q_start))
        run_compiled(
            c_m, x_m, u_m, q_start, maneuver, batch_duration, controller=PIDController(w_m, hyd, feedforward=True)
        )
    timings["sequential_compiled"] = (time.perf_counter() - start) / sequential_sample * batch_size
    start = time.perf_counter()
    simulate(wrist, maneuver, python_duration, payload=payload)
    timings["sequential_python_engine"] = (time.perf_counter() - start) * batch_duration / python_duration * batch_size
    out["batch"] = {
        "n": batch_size,
        "duration": batch_duration,
        **timings,
        "speedup_vs_sequential_compiled": timings["sequential_compiled"] / timings["batch_threads"],
        "speedup_vs_sequential_python": timings["sequential_python_engine"] / timings["batch_threads"],
    }
    return out


def _main() -> None:  # pragma: no cover - manual benchmark
    import json

    print(json.dumps(benchmark(), indent=1, default=str))


if __name__ == "__main__":  # pragma: no cover
    _main()

"""The compiled engine's own source as its pure-Python reference: ``NUMBA_DISABLE_JIT=1`` runs it as plain Python.

With the jit disabled numba's decorators return the functions undecorated, so the fully
compiled path (``_run_core``: the built-in PID, sensors, Dormand–Prince and records in one
call) and the driver path (a Python controller, the plant advanced by ``_driver_period``)
execute the very source the machine code is compiled from, line by line in CPython.

:func:`test_pure_python_run_agrees_with_the_compiled_run` runs a seeded 0.2 s maneuver (a
payload, the reference moving on all three axes, default hydraulics, seeded noisy sensors) on
both paths in a fresh process with the jit disabled and in this process compiled, and compares
the joint angles to :data:`Q_ATOL` and the pressures to :data:`PRESSURE_RTOL`.

Why a tolerance and not 0: the project compiles without ``fastmath`` (no ``fastmath`` anywhere in
``wristdyn/``), so numba neither reassociates nor contracts a multiply-add into an FMA, and on the
locked environment the two runs are equal bit for bit (measured: max |Δq| = 0). What can still differ
is the last bit of an expression LLVM and CPython evaluate in different ways: an integer power
(``x**3`` is repeated multiplication in compiled code, a correctly rounded libm ``pow`` in Python),
a transcendental function from LLVM's lowering against CPython's libm call, FMA contraction by
another LLVM or CPU target. One-ulp differences (~1e-16 relative) carried through 0.2 s of closed
loop stay orders of magnitude below 1e-9 rad, while a wrong coefficient in either copy does not:
scaling one orifice conductance by 1 + 1e-6 in the compiled path alone moves q by far more.

The pure-Python side is also a test of its own (:func:`test_the_pure_python_side_runs_as_plain_python`,
marker ``nojit``): ``make nojit`` runs it in a process with the jit disabled, where it checks that
the engine's functions are plain Python and that its run is the Python engine's (plant.py) run.

Run as a script (``python tests/test_nojit.py DIRECTORY``) it writes both paths' results as CSV
(:meth:`~wristdyn.sim.simulation.SimResult.to_csv`, bit-exact) into DIRECTORY: the subprocess side.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path
from types import FunctionType

import numba
import numpy as np
import pytest

import wristdyn
from wristdyn.control.controller import AngleSensors
from wristdyn.sim import entries, loop, rhs
from wristdyn.sim.simulation import SimResult, simulate
from wristdyn.trajectory import ReferenceSample, Sine

SEED = 20240611
"""Seed of the maneuver draw and of the sensors' noise (conftest's SEED)."""
DURATION = 0.2
"""Simulated time of each run [s]."""
PAYLOAD = 4.0
"""Mass at the tool point [kg]."""
Q_ATOL = 1e-9
"""Joint-angle agreement [rad] of the pure-Python and the compiled run (see the module docstring)."""
PRESSURE_RTOL = 1e-9
"""Relative agreement of every pressure node [-] (pressures are absolute, >= the vapour floor, never near 0)."""
PYTHON_ENGINE_Q_ATOL = 1e-7
"""Joint-angle agreement [rad] with the Python engine (plant.py): tests/test_compiled.py's RUN_Q_ATOL."""
PATHS = ("pid", "driver")
"""The two compiled paths: the built-in PID fully compiled, and a Python P controller on the driver."""
ENGINES = {"pid": "compiled", "driver": "compiled-driver"}
"""``info["engine"]`` of each path."""
JIT_DISABLED = bool(numba.config.DISABLE_JIT)


class Proportional:
    """u = clip(kp·(q_ref − q_measured), −1, 1) at 1 kHz: a user's plain Python controller (the driver path)."""

    sample_rate = 1000.0

    def __init__(self) -> None:
        self.kp = np.array([7.5, 10.0, 0.25])

    def reset(self, t: float, q_measured: np.ndarray) -> None:
        """Nothing to reset."""

    def update(self, t: float, q_measured: np.ndarray, reference: ReferenceSample) -> np.ndarray:
        """The P command [-]."""
        return np.clip(self.kp * (reference.q - q_measured), -1.0, 1.0)


def maneuver() -> Sine:
    """A seeded three-axis sine: each axis moves by tens of degrees within the 0.2 s (1.5–3 Hz)."""
    rng = np.random.default_rng(SEED)
    return Sine(
        center=np.radians([5.0, -4.0, 0.0]) + rng.uniform(-0.05, 0.05, 3),
        amplitude=np.radians([15.0, 10.0, 60.0]) * rng.uniform(0.8, 1.0, 3),
        frequency=rng.uniform(1.5, 3.0, 3),
        phase=rng.uniform(0.0, 2.0 * np.pi, 3),
    )


def run_path(wrist: wristdyn.Wrist, path: str, engine: str = "compiled") -> SimResult:
    """One path's 0.2 s run (``engine="python"``: the same configuration on the Python engine)."""
    controller = Proportional() if path == "driver" else None
    sensors = AngleSensors(seed=SEED)
    return simulate(wrist, maneuver(), DURATION, payload=PAYLOAD, controller=controller, sensors=sensors, engine=engine)


def write_runs(directory: Path) -> None:
    """Run both paths and write ``<path>.csv`` (every channel and the run information) into directory."""
    directory.mkdir(parents=True, exist_ok=True)
    wrist = wristdyn.load()
    for path in PATHS:
        run_path(wrist, path).to_csv(directory / f"{path}.csv", metadata=True)


def _engine_functions_are_plain() -> bool:
    """True if the compiled engine's functions are plain Python functions (numba's jit disabled)."""
    return all(type(f) is FunctionType for f in (loop._run_core, rhs._rhs, entries.entry("driver_period")))


def _assert_moving(result: SimResult) -> None:
    """The maneuver is not trivial: every axis moves by more than 0.05 rad within the run."""
    span = result.q.max(axis=0) - result.q.min(axis=0)
    assert np.all(span > 0.05), span


@pytest.mark.skipif(JIT_DISABLED, reason="compares with the compiled run: needs the jit in this process")
def test_pure_python_run_agrees_with_the_compiled_run(tmp_path: Path) -> None:
    """Both compiled paths, run as plain Python in a fresh process, give the compiled q to 1e-9 rad.

    The fresh process has NUMBA_DISABLE_JIT=1 and its own numba cache and generated-files directories
    (under tmp_path). Pressures agree to PRESSURE_RTOL at every node and sample; the time grids are equal.
    """
    out = tmp_path / "nojit"
    env = dict(
        os.environ,
        NUMBA_DISABLE_JIT="1",
        NUMBA_CACHE_DIR=str(tmp_path / "numba"),
        WRISTDYN_GENERATED_DIR=str(tmp_path / "generated"),
    )
    done = subprocess.run(
        [sys.executable, __file__, str(out)], env=env, capture_output=True, text=True, timeout=600, check=False
    )
    assert done.returncode == 0, done.stderr[-3000:]
    assert done.stdout.strip() == "plain Python", done.stdout
    wrist = wristdyn.load()
    for path in PATHS:
        python = SimResult.from_csv(out / f"{path}.csv")
        machine = run_path(wrist, path)
        assert python.info["engine"] == machine.info["engine"] == ENGINES[path]
        _assert_moving(machine)
        assert np.array_equal(python.t, machine.t)
        dq = float(np.max(np.abs(python.q - machine.q)))
        assert dq <= Q_ATOL, (path, dq, python.info["steps"], machine.info["steps"])
        assert set(python.pressures) == set(machine.pressures)
        for node, p in machine.pressures.items():
            np.testing.assert_allclose(python.pressures[node], p, rtol=PRESSURE_RTOL, atol=0.0, err_msg=node)


@pytest.mark.nojit
@pytest.mark.skipif(not JIT_DISABLED, reason="the pure-Python side: runs in `make nojit` (NUMBA_DISABLE_JIT=1)")
def test_the_pure_python_side_runs_as_plain_python() -> None:
    """With the jit disabled the engine's functions are plain Python, and both paths are the Python engine's run.

    The runs the subprocess of the comparison test makes (same configuration, same code) agree with
    simulate(engine="python") to PYTHON_ENGINE_Q_ATOL, with the same step counts.
    """
    assert _engine_functions_are_plain()
    wrist = wristdyn.load()
    for path in PATHS:
        result = run_path(wrist, path)
        assert result.info["engine"] == ENGINES[path]
        _assert_moving(result)
        reference = run_path(wrist, path, engine="python")
        assert np.array_equal(result.t, reference.t)
        np.testing.assert_allclose(result.q, reference.q, rtol=0.0, atol=PYTHON_ENGINE_Q_ATOL, err_msg=path)
        assert (result.info["steps"], result.info["rejected"]) == (reference.info["steps"], reference.info["rejected"])


if __name__ == "__main__":
    write_runs(Path(sys.argv[1]))
    print("plain Python" if _engine_functions_are_plain() else "compiled")

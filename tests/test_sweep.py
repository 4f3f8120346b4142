"""wristdyn.sweep: grid keys, a LocalCluster sweep against plain simulate() calls, failures, resume, killed workers.

Every sweep here is short (0.2 s runs, a few to a hundred points); the cluster tests share one LocalCluster of
two single-threaded worker processes (module fixture), started with this process's numba and generated-file
caches so that no worker compiles the engine.
"""

from __future__ import annotations

import dataclasses
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import wristdyn
from wristdyn.control.controller import DEFAULT_GAINS, PIDController
from wristdyn.errors import UnknownNameError, UsageError
from wristdyn.trajectory import MinimumJerk

DURATION = 0.2  # [s] per point
REFERENCE = MinimumJerk(np.radians([20.0, 15.0, 0.0]), np.radians([25.0, 8.0, 30.0]), 0.02, 0.15)


def _supply(hyd: wristdyn.HydraulicParameters, pressure: float) -> wristdyn.HydraulicParameters:
    return dataclasses.replace(hyd, supply=dataclasses.replace(hyd.supply, compensator_pressure=pressure))


def _by_hand(wrist: wristdyn.Wrist, payload: float, pressure: float, kp_pitch: float | None = None):
    """The point as a user writes it without sweep(): one simulate() call."""
    hyd = _supply(wristdyn.default_hydraulics(), pressure)
    options = {}
    if kp_pitch is not None:
        gains = (dataclasses.replace(DEFAULT_GAINS[0], kp=kp_pitch), DEFAULT_GAINS[1], DEFAULT_GAINS[2])
        loaded = wrist.with_payload(payload) if payload > 0 else wrist
        options["controller"] = PIDController(loaded, hyd, gains=gains, feedforward=True)
    return wristdyn.simulate(wrist, REFERENCE, DURATION, payload=payload, hydraulics=hyd, **options)


@pytest.fixture(scope="module")
def client():
    """A LocalCluster of 2 single-threaded worker processes (warmed up), and its Client."""
    pytest.importorskip("distributed")
    from distributed import Client, LocalCluster

    from wristdyn.study.sweep import _worker_env

    with (
        LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0", env=_worker_env()
        ) as cluster,
        Client(cluster) as c,
    ):
        wristdyn.sweep({"payload": [0.0, 1.0]}, reference=REFERENCE, duration=DURATION, scheduler=c, progress=False)
        yield c


def test_unknown_keys_are_refused_with_the_closest_name():
    """An unknown route, element or field is an UnknownNameError listing the allowed names and the closest."""
    cases = {
        "paylod": "did you mean 'payload'",
        "hydraulics.suply.compensator_pressure": "did you mean 'supply'",
        "hydraulics.supply.compensator_presure": "did you mean 'compensator_pressure'",
        "options.tolerence": "did you mean 'tolerance'",
        "controller.kpp": "did you mean 'kp'",
        "reference.duraton": "did you mean 'duration'",
    }
    for key, hint in cases.items():
        with pytest.raises(UnknownNameError, match=hint):
            wristdyn.sweep({key: [1.0]}, reference=REFERENCE, duration=DURATION, scheduler="sequential")
    with pytest.raises(UsageError, match="scalar field"):
        wristdyn.sweep({"hydraulics.supply": [1.0]}, reference=REFERENCE, duration=DURATION, scheduler="sequential")
    with pytest.raises(UsageError, match=r"reference.q1\[i\]"):
        wristdyn.sweep({"reference.q1": [0.1]}, reference=REFERENCE, duration=DURATION, scheduler="sequential")
    with pytest.raises(UsageError, match="did you mean 'sequential'"):
        wristdyn.sweep({"payload": [0.0]}, reference=REFERENCE, duration=DURATION, scheduler="sequental")
    with pytest.raises(UsageError, match="vary the payload"):  # workers rebuild the wrist from its URDF
        wristdyn.sweep(
            {"payload": [0.0]}, reference=REFERENCE, duration=DURATION, wrist=wristdyn.load().with_payload(5.0)
        )
    with pytest.raises(UsageError, match="takes it as the hydraulics argument"):
        wristdyn.sweep(
            {"payload": [0.0]}, reference=REFERENCE, duration=DURATION, options={"hydraulics": None}, progress=False
        )


def test_cluster_sweep_equals_sequential_simulate_calls(client, wrist):
    """A 2-worker LocalCluster sweep gives, at every point, exactly (bit for bit) the simulate() call's figures."""
    grid = {
        "payload": [0.0, 6.0],
        "hydraulics.supply.compensator_pressure": [15e6, 18e6],
        "controller.kp[0]": [5.0, 7.0],
    }
    ds = wristdyn.sweep(grid, reference=REFERENCE, duration=DURATION, scheduler=client, progress=False)
    assert ds.attrs["points"] == 8 and ds.attrs["points_failed"] == 0
    assert ds.max_error.dims == tuple(grid) and ds.final_q.dims == (*grid, "axis")
    assert ds.max_error.attrs["units"] == "rad" and ds.pump_energy.attrs["units"] == "J"
    for m in grid["payload"]:
        for p in grid["hydraulics.supply.compensator_pressure"]:
            for kp in grid["controller.kp[0]"]:
                point = ds.sel({"payload": m, "hydraulics.supply.compensator_pressure": p, "controller.kp[0]": kp})
                result = _by_hand(wrist, m, p, kp)
                assert str(point.status.item()) == "ok"
                assert float(point.max_error) == float(np.max(np.abs(result.q_ref - result.q)))
                np.testing.assert_array_equal(point.final_q.values, result.q[-1])
                assert float(point.pump_energy) == float(result.energy["pump_energy"][-1])
    # the gain changes the run (the key is not ignored)
    assert float(ds.max_error.isel({"controller.kp[0]": 0}).sum()) != float(
        ds.max_error.isel({"controller.kp[0]": 1}).sum()
    )


def test_a_failed_point_records_its_message_and_keeps_the_others(tmp_path, wrist):
    """A SimulationError and a refused value (ParameterError) become those points' status; the rest run normally."""
    grid = {"payload": [0.0, 5000.0], "hydraulics.supply.compensator_pressure": [15e6, 30e6]}
    ds = wristdyn.sweep(
        grid, reference=REFERENCE, duration=DURATION, scheduler="sequential", store=tmp_path / "s.zarr", progress=False
    )
    status = ds.status.values
    assert status[0, 0] == "ok"
    assert "cannot hold the static load on pitch" in status[1, 0]
    assert "relief_pressure" in status[0, 1] and "compensator_pressure" in status[0, 1]
    assert ds.attrs["points_failed"] == 3
    assert np.isnan(ds.max_error.values[1, 0]) and np.all(np.isnan(ds.final_q.values[0, 1]))
    result = _by_hand(wrist, 0.0, 15e6)
    assert float(ds.max_error.values[0, 0]) == float(np.max(np.abs(result.q_ref - result.q)))
    import xarray as xr

    flat = xr.open_zarr(tmp_path / "s.zarr", consolidated=False)  # the store is a flat xarray Dataset too
    assert list(flat.status.values) == list(status.ravel())
    assert list(flat["payload"].values) == [0.0, 0.0, 5000.0, 5000.0]


def test_design_keys_build_the_wrist_from_the_design(tmp_path):
    """A design.l0 point equals simulate() on the wrist loaded from that design's URDF, bit for bit."""
    from wristdyn.design.description import default_design, urdf_text

    ds = wristdyn.sweep(
        {"design.l0": [0.3, 0.33], "payload": [5.0]},
        reference=REFERENCE,
        duration=DURATION,
        scheduler="sequential",
        progress=False,
    )
    for l0 in (0.3, 0.33):
        path = tmp_path / f"l0-{l0}.urdf"
        path.write_text(urdf_text(dataclasses.replace(default_design(), l0=l0)))
        result = wristdyn.simulate(wristdyn.load(path), REFERENCE, DURATION, payload=5.0)
        point = ds.sel({"design.l0": l0, "payload": 5.0})
        assert float(point.max_error) == float(np.max(np.abs(result.q_ref - result.q)))
    assert float(ds.max_error.values[0, 0]) != float(ds.max_error.values[1, 0])  # a longer tool, another run
    # A wrist of a design starts the design keys from its design; a user URDF's wrist (no design) is refused.
    same = wristdyn.sweep(
        {"design.l0": [0.33], "payload": [5.0]},
        reference=REFERENCE,
        duration=DURATION,
        wrist=wristdyn.load(),
        scheduler="sequential",
        progress=False,
    )
    assert float(same.max_error.values[0, 0]) == float(ds.max_error.values[1, 0])
    with pytest.raises(UsageError, match="a wrist of a design"):
        wristdyn.sweep({"design.l0": [0.3]}, reference=REFERENCE, duration=DURATION, wrist=wristdyn.load(path))


def test_reference_and_option_keys_change_those_fields(wrist):
    """reference.q1[1] sets one entry of the move's end angles and options.tolerance simulate()'s tolerance."""
    beta = [0.1, 0.2]
    ds = wristdyn.sweep(
        {"reference.q1[1]": beta, "options.tolerance": [1e-5]},
        reference=REFERENCE,
        duration=DURATION,
        scheduler="sequential",
        progress=False,
    )
    for b in beta:
        q1 = REFERENCE.q1.copy()
        q1[1] = b
        move = dataclasses.replace(REFERENCE, q1=q1)
        result = wristdyn.simulate(wrist, move, DURATION, tolerance=1e-5)
        np.testing.assert_array_equal(ds.final_q.sel({"reference.q1[1]": b}).values[0], result.q[-1])


def test_a_store_of_another_sweep_is_not_resumed(tmp_path):
    """resume=True on a store written by another grid refuses; resume=False starts afresh."""
    store = tmp_path / "s.zarr"
    kwargs = {"reference": REFERENCE, "duration": DURATION, "scheduler": "sequential", "progress": False}
    wristdyn.sweep({"payload": [0.0]}, store=store, **kwargs)
    with pytest.raises(UsageError, match="another grid or set-up"):
        wristdyn.sweep({"payload": [1.0]}, store=store, **kwargs)
    again = wristdyn.sweep({"payload": [1.0]}, store=store, resume=False, **kwargs)
    assert again.attrs["points_run"] == 1
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "data.txt").write_text("not a store")
    with pytest.raises(UsageError, match="holds other data"):
        wristdyn.sweep({"payload": [1.0]}, store=tmp_path / "other", **kwargs)


RESUME_SCRIPT = """
import numpy as np, wristdyn
from wristdyn.trajectory import MinimumJerk
REFERENCE = MinimumJerk(np.radians([20.0, 15.0, 0.0]), np.radians([25.0, 8.0, 30.0]), 0.02, 0.15)
wristdyn.sweep({{"payload": list(np.linspace(0.0, 10.0, {n}))}}, reference=REFERENCE, duration={duration},
               scheduler="sequential", store={store!r}, progress=False)
"""


def _finished(store: Path) -> int:
    import zarr

    try:
        return int(np.sum(np.asarray(zarr.open_group(str(store), mode="r")["status"][:], dtype=object) != ""))
    except Exception:  # not created yet
        return 0


def test_an_interrupted_sweep_resumes_with_only_the_missing_points(tmp_path, wrist):
    """A sweep terminated mid-way (SIGTERM) left k finished points; called again it runs only the other n - k."""
    n, store = 150, tmp_path / "resume.zarr"
    script = RESUME_SCRIPT.format(n=n, duration=DURATION, store=str(store))
    proc = subprocess.Popen([sys.executable, "-c", textwrap.dedent(script)], env=dict(os.environ))
    try:
        deadline = time.monotonic() + 300.0
        while _finished(store) == 0 and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        proc.terminate()
        proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    done = _finished(store)
    assert 0 < done < n, f"the sweep was not interrupted mid-way ({done} of {n} points finished)"
    payloads = list(np.linspace(0.0, 10.0, n))
    ds = wristdyn.sweep(
        {"payload": payloads},
        reference=REFERENCE,
        duration=DURATION,
        scheduler="sequential",
        store=store,
        progress=False,
    )
    assert ds.attrs["points_resumed"] == done and ds.attrs["points_run"] == n - done
    assert list(ds.status.values) == ["ok"] * n
    for i in (0, done - 1, done, n - 1):  # points of the interrupted run and of the resumed one
        result = wristdyn.simulate(wrist, REFERENCE, DURATION, payload=payloads[i])
        assert float(ds.max_error.values[i]) == float(np.max(np.abs(result.q_ref - result.q)))


def test_a_killed_worker_is_survived(client, tmp_path):
    """SIGKILL of a worker process mid-sweep: its points re-run elsewhere, every point finishes, values unchanged."""
    grid = {"payload": list(np.linspace(0.0, 10.0, 24))}
    kwargs = {"reference": REFERENCE, "duration": 1.0, "progress": False}
    pids = client.run(os.getpid)
    out: dict[str, object] = {}

    def run() -> None:
        try:
            out["ds"] = wristdyn.sweep(grid, scheduler=client, store=tmp_path / "k.zarr", **kwargs)
        except BaseException as exc:  # reported by the assertion below
            out["error"] = exc

    thread = threading.Thread(target=run)
    thread.start()
    victim = None
    deadline = time.monotonic() + 120.0
    while victim is None and time.monotonic() < deadline and thread.is_alive():
        busy = [address for address, keys in client.processing().items() if keys]
        if busy:
            victim = pids[busy[0]]
        time.sleep(0.02)
    assert victim is not None, "no worker was busy"
    os.kill(victim, signal.SIGKILL)
    thread.join(timeout=300)
    assert "error" not in out, out.get("error")
    ds = out["ds"]
    assert victim not in client.run(os.getpid).values()
    assert list(ds.status.values) == ["ok"] * len(grid["payload"])
    reference = wristdyn.sweep(grid, scheduler="sequential", **kwargs)
    np.testing.assert_array_equal(ds.max_error.values, reference.max_error.values)
    np.testing.assert_array_equal(ds.final_q.values, reference.final_q.values)
    client.wait_for_workers(2, timeout=120)


SWEEP_TOML = """
[simulation]
duration = 0.5
[reference]
type = "minimum_jerk"
q0_deg = [20, 15, 0]
q1_deg = [25, 8, 30]
t0 = 0.02
duration = 0.15
[sweep]
duration = 0.2
store = "out.zarr"
scheduler = "sequential"
[sweep.grid]
payload = [0.0, 6.0]
hydraulics.supply.compensator_pressure = [15e6, 18e6]
"""


def test_the_toml_route(tmp_path, capsys, wrist):
    """`wristdyn sweep FILE.toml` runs the [sweep] grid into its store, prints each point, and resumes on a rerun."""
    from wristdyn.cli.commands import main

    path = tmp_path / "sweep.toml"
    text = SWEEP_TOML.replace("out.zarr", str(tmp_path / "out.zarr"))
    path.write_text(text)
    assert main(["sweep", str(path), "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "4 points (4 run, 0 resumed from the store, 0 failed)" in out
    import xarray as xr

    flat = xr.open_zarr(tmp_path / "out.zarr", consolidated=False)
    result = _by_hand(wrist, 6.0, 18e6)
    assert float(flat.max_error.values[3]) == float(np.max(np.abs(result.q_ref - result.q)))
    assert main(["sweep", str(path), "--quiet"]) == 0
    assert "4 points (0 run, 4 resumed from the store, 0 failed)" in capsys.readouterr().out
    path.write_text(text.replace("payload =", "paylod ="))
    assert main(["sweep", str(path), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "sweep.grid.paylod" in err and "did you mean 'payload'" in err

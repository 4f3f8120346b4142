"""Parameter sweeps on Dask: :func:`sweep`, the full factorial product of a grid, one ``simulate`` per point.

Where the points run (``scheduler``):

* None (default) or ``"processes"``: a ``dask.distributed.LocalCluster`` on this machine, one single-threaded
  worker process per core. Processes, not threads, from a measurement (``benchmarks/bench_dask_sweep.py``):
  the compiled loop releases the GIL, but a short run spends much of its time in Python and Pinocchio (the
  start: equilibrium, packing, the record), which hold it, so threads of one process serialise on it.
* ``"threads"``: a LocalCluster of one process with one thread per core (to measure the above).
* ``"sequential"``: every point in this process, one after the other: the reference.
* an address (``"tcp://host:8786"``), a ``distributed.Client`` or a cluster object: that cluster's workers
  (each needs wristdyn installed; point them at shared ``NUMBA_CACHE_DIR`` / ``WRISTDYN_GENERATED_DIR``
  folders or each compiles the engine once, ~50 s).

Worker processes of the LocalCluster get this process's numba and generated-files cache folders
(:func:`wristdyn._cache.numba_cache_directory`, :func:`wristdyn._cache.generated_directory`), so they load the
compiled engine instead of compiling it. A design key (``"design.l0"``, a bore, a part size) costs no compile
either: every design of the default's structure runs on the same generated kernels, which read the model's
numbers at run time (:mod:`wristdyn.sim.kernels`); a point pays its design check, model and the run
(``benchmarks/bench_design.py``: about 30 ms per new design with a 0.2 s maneuver).

Records go to a Zarr store (:mod:`wristdyn.study.store`) as each point finishes. An interrupted sweep called
again with the same arguments and store resumes: the finished points are read back, only the others run. A
point whose run fails (:data:`~wristdyn.study.points.POINT_FAILURES`: a SimulationError, a ParameterError
from a refused value, ...) records the message as its status; the other points are unaffected. A worker that
dies mid-sweep takes its running point with it: the scheduler re-runs it on another worker (and the sweep
resubmits a point the scheduler gave up on, up to :data:`RESUBMISSIONS` times).
"""

from __future__ import annotations

import contextlib
import difflib
import hashlib
import math
import os
import sys
import time
import uuid
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ArgumentTypeError, UsageError, real_number
from . import grid as grid_keys
from .points import ENERGY_FIGURES, SweepBase, WristSpec, check_rebuilt, failed_figures, run_point, run_points
from .store import AXES, DESCRIPTIONS, UNITS, SweepStore

SCHEDULERS = ("sequential", "processes", "threads")
"""The named schedulers (besides an address, a Client or a cluster)."""

DEFAULT_SCHEDULER = "processes"
"""What ``scheduler=None`` runs on (see the module docstring for the measurement)."""

RESUBMISSIONS = 3
"""How many times the sweep resubmits a point whose workers kept dying (beyond the scheduler's own retries)."""

MAX_BATCH = 8
"""Most points one task runs (a batch amortises the scheduler's per-task cost over short runs)."""

BATCHES_PER_WORKER = 4
"""Batches are sized for about this many tasks per worker thread (so that the load balances)."""

OPTION_ROUTES = {"hydraulics": "the hydraulics argument", "controller": "controller.<gain> grid keys"}
"""simulate() options a sweep takes elsewhere than in ``options``."""


def _worker_env() -> dict[str, str]:
    """The cache folders of this process, for worker processes (so they load, not compile, the engine)."""
    from .._cache import generated_directory, numba_cache_directory

    return {"NUMBA_CACHE_DIR": str(numba_cache_directory()), "WRISTDYN_GENERATED_DIR": str(generated_directory())}


def local_workers() -> int:
    """The number of cores this process may use (one worker each)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


@contextlib.contextmanager
def client_for(scheduler: Any) -> Iterator[Any]:
    """A distributed Client for a scheduler (a LocalCluster started here, closed on exit, for the named ones).

    Args:
        scheduler: ``"processes"``, ``"threads"``, an address, a Client (used as is) or a cluster.

    Raises:
        ArgumentTypeError: For anything else.
    """
    import logging

    from distributed import Client, LocalCluster

    if isinstance(scheduler, Client):
        yield scheduler
        return
    if scheduler in ("processes", "threads"):
        n = local_workers()
        processes = scheduler == "processes"
        cluster = LocalCluster(
            n_workers=n if processes else 1,
            threads_per_worker=1 if processes else n,
            processes=processes,
            dashboard_address=":0",
            silence_logs=logging.CRITICAL,
            **({"env": _worker_env()} if processes else {}),
        )
        with cluster, Client(cluster) as client:
            yield client
        return
    if not isinstance(scheduler, str) and not hasattr(scheduler, "scheduler_address"):
        raise ArgumentTypeError(
            "scheduler",
            scheduler,
            f"None, one of {', '.join(SCHEDULERS)}, a scheduler address ('tcp://host:8786'), a Client or a cluster",
        )
    with Client(scheduler) as client:
        yield client


def _checked_options(options: Any) -> tuple[dict[str, Any], float, Any]:
    """The options as a dict (payload taken out), the base payload [kg] and the checked SimulationOptions."""
    from ..sim.options import SimulationOptions

    if options is None:
        options = {}
    if not isinstance(options, Mapping):
        raise ArgumentTypeError("options", options, "a mapping of simulate() keyword options, or None")
    out = dict(options)
    for name, route in OPTION_ROUTES.items():
        if name in out:
            raise UsageError(f"options[{name!r}]", out[name], f"absent from options (a sweep takes it as {route})")
    out.pop("progress", None)
    try:
        checked = SimulationOptions.merged(None, out)
    except TypeError as exc:
        from ..sim.options import OPTION_NAMES

        raise UsageError("options", sorted(out), f"simulate() options: {', '.join(OPTION_NAMES)}") from exc
    payload = float(out.pop("payload", 0.0))
    return out, payload, checked


def _fingerprint(base: SweepBase, keys: Sequence[str], values: Sequence[Sequence[Any]]) -> str:
    """A hash of everything the points' results depend on (to refuse resuming another sweep's store)."""
    from dask.base import tokenize

    try:
        token = tokenize(base, list(keys), [list(v) for v in values], ensure_deterministic=True)
    except (RuntimeError, TypeError):  # an object dask cannot hash deterministically: its repr then
        token = repr((base, list(keys), [list(v) for v in values]))
    return hashlib.sha256(str(token).encode()).hexdigest()


class _Bar:
    """A text progress bar on stderr: points done, failed, elapsed and remaining time."""

    def __init__(self, enabled: bool, total: int, skipped: int) -> None:
        self.enabled, self.total, self.done, self.failed = enabled, total, skipped, 0
        self.start, self.skipped, self.shown = time.perf_counter(), skipped, -1.0

    def update(self, ok: bool) -> None:
        self.done += 1
        self.failed += 0 if ok else 1
        now = time.perf_counter()
        if not self.enabled or (now - self.shown < 0.2 and self.done < self.total):
            return
        self.shown = now
        elapsed = now - self.start
        ran = self.done - self.skipped
        left = elapsed / ran * (self.total - self.done) if ran else math.nan
        frac = self.done / max(self.total, 1)
        bar = "#" * int(25 * frac)
        sys.stderr.write(
            f"\rsweep [{bar:<25}] {self.done}/{self.total} points, {self.failed} failed, "
            f"{elapsed:.0f} s, ~{left:.0f} s left "
        )
        sys.stderr.flush()

    def close(self) -> None:
        if self.enabled and self.done > self.skipped:
            sys.stderr.write("\n")


def _run_sequential(
    base: SweepBase, keys: Sequence[Any], todo: Sequence[tuple[int, tuple[Any, ...]]], sink: Any
) -> None:
    for index, point in todo:
        sink(run_point(base, keys, index, point))


def batch_size(points: int, workers: int) -> int:
    """Points per task: about :data:`BATCHES_PER_WORKER` tasks per worker, at most :data:`MAX_BATCH` points each.

    Args:
        points: Points to run.
        workers: Worker threads of the cluster.
    """
    return max(1, min(MAX_BATCH, points // (BATCHES_PER_WORKER * max(workers, 1))))


def _run_distributed(
    client: Any, base: SweepBase, keys: Sequence[Any], todo: Sequence[tuple[int, tuple[Any, ...]]], sink: Any
) -> None:
    """Submit the points in batches, record each batch as it completes, resubmit a batch whose workers died."""
    from distributed import as_completed
    from distributed.scheduler import KilledWorker

    prefix = f"wristdyn-sweep-{uuid.uuid4().hex[:12]}"
    pending: dict[str, tuple[list[tuple[int, tuple[Any, ...]]], int]] = {}

    def submit(batch: list[tuple[int, tuple[Any, ...]]], attempt: int) -> Any:
        future = client.submit(run_points, base, keys, batch, pure=False, key=f"{prefix}-{batch[0][0]}-{attempt}")
        pending[future.key] = (batch, attempt)
        return future

    size = batch_size(len(todo), sum(client.nthreads().values()))
    queue = as_completed([submit(list(todo[i : i + size]), 0) for i in range(0, len(todo), size)])
    try:
        for future in queue:
            batch, attempt = pending.pop(future.key)
            try:
                records = future.result()
            except KilledWorker:
                if attempt < RESUBMISSIONS:
                    queue.add(submit(batch, attempt + 1))
                    continue
                records = [
                    {**failed_figures(f"the workers running this point died {attempt + 1} times"), "index": i}
                    for i, _ in batch
                ]
                for record in records:
                    record["wall_time"] = math.nan
            for record in records:
                sink(record)
    finally:
        client.cancel(list(queue.futures))


def sweep(
    grid: Mapping[str, Sequence[Any]],
    *,
    reference: Any,
    duration: float,
    wrist: Any = None,
    hydraulics: Any = None,
    scheduler: Any = None,
    store: str | Path | None = None,
    options: Mapping[str, Any] | None = None,
    resume: bool = True,
    progress: bool = True,
) -> Any:
    """Run ``simulate`` at every point of the full factorial product of a grid, on Dask, into Zarr.

    Args:
        grid: Parameter key → values (:mod:`wristdyn.study.grid`): ``"payload"`` [kg], ``"design.<field>"``,
            ``"hydraulics.<element>.<field>"``, ``"controller.<gain>"`` (``[i]``: one axis),
            ``"reference.<field>"`` (``[i]``: one entry), ``"options.<field>"``.
        reference: The reference trajectory (a :mod:`wristdyn.trajectory` dataclass for ``reference.*`` keys).
        duration: Simulated time per point [s].
        wrist: The wrist (None: the shipped one); rebuilt on workers from its URDF and load() arguments.
            Not with ``design.*`` keys, which build the wrist from the design.
        hydraulics: Circuit parameters (None: :func:`~wristdyn.hydraulics.default_hydraulics`).
        scheduler: None (a local cluster of worker processes), ``"processes"``, ``"threads"``,
            ``"sequential"``, a scheduler address, a ``distributed.Client`` or a cluster (module docstring).
        store: Zarr store folder for the records (None: records kept in memory only, no resume).
        options: Further simulate() keyword options (``payload`` here is the base payload [kg]).
        resume: With an existing store of the same sweep, run only its unfinished points (False: start afresh).
        progress: A progress bar on stderr.

    Returns:
        An ``xarray.Dataset`` with one coordinate per grid key (dimension named by the key) and the variables
        ``max_error`` [rad], ``final_q`` [rad] (also along ``axis``), ``pump_energy`` [J], ``throttling_loss``
        [J], ``wall_time`` [s] and ``status`` ("ok" or the failure's message); units in each variable's attrs.
        Its attrs: ``points``, ``points_run`` (this call), ``points_resumed`` (read from the store),
        ``points_failed``, ``scheduler``, ``duration`` [s] and ``store``.

    Raises:
        UnknownNameError: For an unknown grid key (listing the allowed names, with the closest).
        UsageError: For other misuse (a key that is no scalar, options that simulate() does not take, a
            store of another sweep with resume=True, a misused option value from a point's run).
    """
    from ..design.description import default_design
    from ..hydraulics.system import default_hydraulics
    from ..model.wrist import Wrist

    duration = real_number("duration", duration, "finite and > 0 [s]", lower=0.0, lower_open=True)
    opts, payload, checked = _checked_options(options)
    has_design = any(str(k).startswith("design.") for k in (grid if isinstance(grid, Mapping) else ()))
    if wrist is not None and not isinstance(wrist, Wrist):
        raise ArgumentTypeError("wrist", wrist, "a Wrist (wristdyn.load()) or None")
    if wrist is not None and has_design and wrist.design is None:
        raise UsageError(
            "wrist", wrist, "None or a wrist of a design (wristdyn.load(design=...)) with design.* grid keys"
        )
    spec = WristSpec() if wrist is None else WristSpec.of(wrist)
    if wrist is not None:
        check_rebuilt(wrist, spec)
    base = SweepBase(
        wrist=spec,
        design=(default_design() if wrist is None or wrist.design is None else wrist.design) if has_design else None,
        hydraulics=default_hydraulics() if hydraulics is None else hydraulics,
        reference=reference,
        duration=duration,
        options=opts,
        payload=payload,
    )
    keys, values = grid_keys.checked_grid(grid, {**base.as_mapping(), "options": checked})
    names = [k.text for k in keys]
    all_points = list(grid_keys.points(values))
    flat = {name: [p[j] for p in all_points] for j, name in enumerate(names)}
    records: dict[int, dict[str, Any]] = {}
    sink_store: SweepStore | None = None
    done = np.zeros(len(all_points), dtype=bool)
    if store is not None:
        sink_store = SweepStore.open(
            store, dict(zip(names, values, strict=True)), flat, _fingerprint(base, names, values), resume
        )
        done = sink_store.finished()
    todo = [(i, p) for i, p in enumerate(all_points) if not done[i]]
    bar = _Bar(bool(progress), len(all_points), int(done.sum()))

    def sink(record: dict[str, Any]) -> None:
        if sink_store is not None:
            sink_store.add(record)
        else:
            records[int(record["index"])] = record
        bar.update(record["status"] == "ok")

    chosen = DEFAULT_SCHEDULER if scheduler is None else scheduler
    if isinstance(chosen, str) and chosen not in SCHEDULERS and ":" not in chosen:
        close = difflib.get_close_matches(chosen, SCHEDULERS, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise UsageError("scheduler", chosen, f"one of {', '.join(SCHEDULERS)} or an address 'tcp://host:port'{hint}")
    try:
        if not todo:
            pass
        elif chosen == "sequential":
            _run_sequential(base, keys, todo, sink)
        else:
            with client_for(chosen) as client:
                _run_distributed(client, base, keys, todo, sink)
    finally:
        if sink_store is not None:
            sink_store.flush()
        bar.close()
    flat_records = sink_store.records() if sink_store is not None else _stacked(records, len(all_points))
    attrs = {
        "points": len(all_points),
        "points_run": len(todo),
        "points_resumed": int(done.sum()),
        "scheduler": chosen if isinstance(chosen, str) else type(chosen).__name__,
        "duration": duration,
        "store": "" if store is None else str(store),
    }
    return _dataset(names, values, flat_records, attrs)


def _stacked(records: Mapping[int, Mapping[str, Any]], n: int) -> dict[str, np.ndarray]:
    """In-memory records as flat arrays (like :meth:`SweepStore.records`)."""
    out: dict[str, np.ndarray] = {name: np.full(n, np.nan) for name in ("max_error", *ENERGY_FIGURES, "wall_time")}
    out["final_q"] = np.full((n, 3), np.nan)
    out["status"] = np.full(n, "", dtype=object)
    for i, record in records.items():
        for name in out:
            out[name][i] = record[name]
    return out


def _dataset(
    names: Sequence[str], values: Sequence[Sequence[Any]], flat: Mapping[str, np.ndarray], attrs: dict[str, Any]
) -> Any:
    """The records on the grid: one dimension per key, ``axis`` for final_q."""
    import xarray as xr

    shape = tuple(len(v) for v in values)
    dims = tuple(names)
    data: dict[str, Any] = {}
    for name in ("max_error", *ENERGY_FIGURES, "wall_time"):
        data[name] = (dims, np.asarray(flat[name], dtype=float).reshape(shape), {"units": UNITS[name]})
    data["final_q"] = ((*dims, "axis"), np.asarray(flat["final_q"], dtype=float).reshape((*shape, 3)), {"units": "rad"})
    data["status"] = (dims, np.asarray(flat["status"], dtype=object).reshape(shape), {})
    for name, (_, _, var_attrs) in data.items():
        var_attrs["description"] = DESCRIPTIONS[name]
    coords = {name: (name, list(v)) for name, v in zip(names, values, strict=True)}
    coords["axis"] = ("axis", list(AXES))
    failed = int(np.sum((data["status"][1] != "ok") & (data["status"][1] != "")))
    return xr.Dataset(data, coords=coords, attrs={**attrs, "points_failed": failed})


__all__ = ["sweep"]

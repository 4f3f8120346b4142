"""A sweep's Zarr store: one record per point, written as each point finishes, read back to resume.

Layout (a Zarr v3 group; every array along the dimension ``point``, the flat C-order index over the grid, in
chunks of :data:`CHUNK` points, each chunk file replaced atomically by zarr's local store):

* one array per grid key holding that key's value at each point (its name is the key);
* ``max_error`` [rad], ``final_q`` (point, axis) [rad], ``pump_energy`` and ``throttling_loss`` [J],
  ``wall_time`` [s] and ``status`` ("" for a point not run yet, "ok", or the failure's message);
* attributes: the grid (keys, values), the grid's shape, the set-up's fingerprint and the units.

Finished points are buffered and written at least every :data:`FLUSH_PERIOD`, statuses after figures, so a
point counts as finished only once all of it is on disk: an interrupted sweep loses at most its last second
of points (a KeyboardInterrupt none: the sweep flushes on the way out). ``xarray.open_zarr(path)`` reads
the store as a flat Dataset along ``point``; :func:`wristdyn.sweep` returns it on the grid.
"""

from __future__ import annotations

import shutil
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import UsageError
from .points import ENERGY_FIGURES

FORMAT = "wristdyn-sweep/1"
"""The store's format tag (attribute ``format``)."""

UNITS = {
    "max_error": "rad",
    "final_q": "rad",
    "pump_energy": "J",
    "throttling_loss": "J",
    "wall_time": "s",
}
"""Units of the stored figures."""

DESCRIPTIONS = {
    "max_error": "largest |q_ref - q| over time and axes",
    "final_q": "joint angles at the end of the run",
    "pump_energy": "energy the pump delivered over the run",
    "throttling_loss": "energy lost throttling in the valves over the run",
    "wall_time": "wall-clock time of the point on its worker (set-up and wrist included)",
    "status": "'ok', or the message of the point's SimulationError / ParameterError",
}
"""What each stored variable is."""

CHUNK = 128
"""Points per chunk of the record arrays (each chunk file is written atomically, whole)."""

FLUSH_PERIOD = 1.0
"""Longest time a finished point waits in memory before it is written [s]."""

AXES = ("alpha", "beta", "gamma")
"""The ``axis`` coordinate of ``final_q``."""


def _param_dtype(values: Sequence[Any]) -> Any:
    if all(isinstance(v, bool) for v in values):
        return bool
    if all(isinstance(v, int | float) and not isinstance(v, bool) for v in values):
        return np.float64
    return str


class SweepStore:
    """The Zarr store of one sweep (open it with :meth:`open`)."""

    def __init__(self, group: Any, n_points: int) -> None:
        """Wrap an opened group (use :meth:`open`).

        Args:
            group: The zarr group.
            n_points: Number of grid points.
        """
        self.group = group
        self.n_points = n_points
        self._buffer: list[dict[str, Any]] = []
        self._since = 0.0

    @classmethod
    def open(
        cls,
        path: str | Path,
        grid: Mapping[str, Sequence[Any]],
        flat: Mapping[str, Sequence[Any]],
        fingerprint: str,
        resume: bool,
    ) -> SweepStore:
        """Open the store of this sweep at ``path``: the existing one to resume, or a new one.

        Args:
            path: The store's folder.
            grid: Key → values of the grid.
            flat: Key → the value at each point (length: the number of points).
            fingerprint: A hash of everything the points depend on.
            resume: Keep the finished points of an existing store of the same sweep (False: start afresh,
                removing the old store).

        Raises:
            UsageError: If ``path`` holds something that is not a sweep store, or (with resume) another sweep's.
        """
        import zarr

        path = Path(path)
        n = len(next(iter(flat.values())))
        if path.exists():
            try:
                old = zarr.open_group(str(path), mode="r")
                tag = old.attrs.get("format")
            except Exception:  # anything unreadable is "not a sweep store"
                tag = None
            if tag != FORMAT:
                raise UsageError("store", str(path), "a new folder or a wristdyn sweep store (it holds other data)")
            if resume:
                if old.attrs.get("fingerprint") != fingerprint:
                    raise UsageError(
                        "store",
                        str(path),
                        "the store of this very sweep to resume (it holds another grid or set-up); "
                        "give another store, or resume=False to overwrite it",
                    )
                return cls(zarr.open_group(str(path), mode="r+"), n)
            shutil.rmtree(path)
        group = zarr.open_group(str(path), mode="w")
        group.attrs.update(
            {
                "format": FORMAT,
                "fingerprint": fingerprint,
                "keys": list(grid),
                "values": {k: list(v) for k, v in grid.items()},
                "shape": [len(v) for v in grid.values()],
                "units": UNITS,
            }
        )
        for key, values in flat.items():
            dtype = _param_dtype(grid[key])
            arr = group.create_array(key, shape=(n,), chunks=(n,), dtype=dtype, dimension_names=["point"])
            arr[:] = np.asarray(values, dtype=object if dtype is str else dtype)
        for name in ("max_error", *ENERGY_FIGURES, "wall_time"):
            group.create_array(
                name, shape=(n,), chunks=(min(n, CHUNK),), dtype="float64", fill_value=np.nan, dimension_names=["point"]
            ).attrs.update({"units": UNITS[name], "description": DESCRIPTIONS[name]})
        group.create_array(
            "final_q",
            shape=(n, 3),
            chunks=(min(n, CHUNK), 3),
            dtype="float64",
            fill_value=np.nan,
            dimension_names=["point", "axis"],
        ).attrs.update({"units": "rad", "description": DESCRIPTIONS["final_q"]})
        axis = group.create_array("axis", shape=(3,), dtype=str, dimension_names=["axis"])
        axis[:] = np.array(AXES, dtype=object)
        group.create_array(
            "status", shape=(n,), chunks=(min(n, CHUNK),), dtype=str, fill_value="", dimension_names=["point"]
        )
        group["status"].attrs.update({"description": DESCRIPTIONS["status"]})
        return cls(group, n)

    def finished(self) -> np.ndarray:
        """Which points have a record (bool (n_points,))."""
        return np.asarray(self.group["status"][:], dtype=object) != ""

    def add(self, record: Mapping[str, Any]) -> None:
        """Take one point's record (from :func:`wristdyn.study.points.run_point`); written by :meth:`flush`.

        The buffer is flushed when its oldest record is :data:`FLUSH_PERIOD` old.
        """
        if not self._buffer:
            self._since = time.perf_counter()
        self._buffer.append(dict(record))
        if time.perf_counter() - self._since >= FLUSH_PERIOD:
            self.flush()

    def flush(self) -> None:
        """Write the buffered records, every figure first and the statuses last."""
        if not self._buffer:
            return
        rows = sorted(self._buffer, key=lambda r: int(r["index"]))
        index = np.array([int(r["index"]) for r in rows])
        for name in ("max_error", *ENERGY_FIGURES, "wall_time"):
            self.group[name].oindex[index] = np.array([float(r[name]) for r in rows])
        self.group["final_q"].oindex[index, :] = np.array([np.asarray(r["final_q"], dtype=float) for r in rows])
        self.group["status"].oindex[index] = np.array([str(r["status"]) for r in rows], dtype=object)
        self._buffer = []

    def records(self) -> dict[str, np.ndarray]:
        """Every point's figures and status, by name (flat arrays along ``point``)."""
        out = {name: np.asarray(self.group[name][:]) for name in ("max_error", *ENERGY_FIGURES, "wall_time")}
        out["final_q"] = np.asarray(self.group["final_q"][:])
        out["status"] = np.asarray(self.group["status"][:], dtype=object)
        return out

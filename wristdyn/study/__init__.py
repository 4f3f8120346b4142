"""Design studies: parameter sweeps on Dask with a Zarr store (:func:`wristdyn.study.sweep.sweep`)."""

from __future__ import annotations

from .sweep import sweep

__all__ = ["sweep"]

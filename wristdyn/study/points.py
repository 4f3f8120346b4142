"""One point of a sweep, run where a worker runs it (:func:`run_point`), and what it sends back.

A worker is often another process: it gets the base set-up as plain data (:class:`SweepBase`: the wrist as
its URDF and ``load()`` arguments, :class:`WristSpec`, not as a Pinocchio model) and builds the wrist once per
process and thread (:func:`_wrist`), so every later point on it hits the per-wrist caches of ``simulate``.
"""

from __future__ import annotations

import dataclasses
import threading
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import GeometryError, OutOfRangeError, ParameterError, SimulationError, URDFError, UsageError

POINT_FAILURES = (SimulationError, ParameterError, OutOfRangeError, GeometryError, URDFError)
"""What a point records as its status instead of failing the sweep: a run that fails, a value refused."""

ENERGY_FIGURES = ("pump_energy", "throttling_loss")
"""The energy figures kept per point: each the run's total [J] (``SimResult.energy[name][-1]``)."""


@dataclasses.dataclass(frozen=True)
class WristSpec:
    """How to build a wrist: ``wristdyn.load(urdf, gravity=..., joint_damping=..., armature=..., strict_limits=...)``.

    Attributes:
        urdf: The URDF file (None: the shipped wrist).
        gravity: Gravity in Σ0 [m/s^2].
        joint_damping: Viscous damping per joint [N.m.s/rad].
        armature: Rotor inertia per joint [kg.m^2].
        strict_limits: Refuse angles outside the limits.
    """

    urdf: str | None = None
    gravity: tuple[float, float, float] = (0.0, 0.0, 9.80665)
    joint_damping: tuple[float, float, float] = (0.0, 0.0, 0.0)
    armature: tuple[float, float, float] | None = None
    strict_limits: bool = False

    @classmethod
    def of(cls, wrist: Any) -> WristSpec:
        """The spec that rebuilds ``wrist`` (a :class:`~wristdyn.Wrist` loaded from a URDF file).

        Args:
            wrist: The wrist.
        """
        if wrist.urdf_path is None:
            raise UsageError(
                "wrist", wrist, "a wrist loaded from a URDF file (wristdyn.load(path)): workers rebuild it"
            )
        g = np.asarray(wrist.model.gravity.linear, dtype=float)
        arm = np.asarray(wrist.model.armature, dtype=float)
        damping = np.asarray(wrist.joint_damping, dtype=float)
        return cls(
            urdf=None if wrist.urdf_path is None else str(Path(wrist.urdf_path).resolve()),
            gravity=(float(g[0]), float(g[1]), float(g[2])),
            joint_damping=(float(damping[0]), float(damping[1]), float(damping[2])),
            armature=(float(arm[0]), float(arm[1]), float(arm[2])),
            strict_limits=bool(wrist.strict_limits),
        )


def check_rebuilt(wrist: Any, spec: WristSpec) -> None:
    """Check that ``spec`` rebuilds ``wrist``: the same bodies (masses, centres of mass, inertias) and cylinders.

    Raises:
        UsageError: If the wrist was changed after loading (``with_payload``, an edited model): workers,
            which rebuild it from its URDF, would not run it.
    """
    rebuilt = _load(spec)

    def bodies(w: Any) -> np.ndarray:
        return np.array([[i.mass, *i.lever, *np.ravel(i.inertia)] for i in w.model.inertias], dtype=float)

    same = (
        bodies(wrist).shape == bodies(rebuilt).shape
        and np.array_equal(bodies(wrist), bodies(rebuilt))
        and wrist.cylinders == rebuilt.cylinders
    )
    if not same:
        raise UsageError(
            "wrist",
            wrist,
            "a wrist as wristdyn.load() returns it (workers rebuild it from its URDF); vary the payload "
            "with the 'payload' grid key or options={'payload': m}",
        )


@dataclasses.dataclass(frozen=True)
class SweepBase:
    """The set-up every point starts from (plain, picklable data).

    Attributes:
        wrist: How to build the wrist.
        design: The design that ``design.*`` keys change (None when no key does: the wrist is ``wrist``'s).
        hydraulics: Circuit parameters.
        reference: The reference trajectory.
        duration: Simulated time per point [s].
        options: Further simulate() keyword options.
        payload: The payload at P when the grid does not set it [kg].
    """

    wrist: WristSpec
    design: Any
    hydraulics: Any
    reference: Any
    duration: float
    options: dict[str, Any]
    payload: float = 0.0

    def as_mapping(self) -> dict[str, Any]:
        """The fields :func:`wristdyn.study.grid.apply` changes."""
        return {
            "design": self.design,
            "hydraulics": self.hydraulics,
            "reference": self.reference,
            "options": self.options,
            "payload": self.payload,
        }


_WRISTS: dict[tuple[Any, ...], Any] = {}
_WRISTS_LOCK = threading.Lock()
_MAX_WRISTS = 16


def _wrist_for_design(design: Any, spec: WristSpec) -> Any:
    """The wrist of a design: ``wristdyn.load(design=design)`` with spec's other load() arguments.

    The design is checked there (a refused design is the point's ParameterError) and its URDF is
    written once into the generated-files cache, named by a hash of its text.

    Args:
        design: A :class:`~wristdyn.WristDesign`.
        spec: The load() arguments (its urdf is not used).
    """
    from ..model.wrist import load

    return load(
        design=design,
        gravity=spec.gravity,
        joint_damping=spec.joint_damping,
        armature=spec.armature,
        strict_limits=spec.strict_limits,
    )


def _load(spec: WristSpec) -> Any:
    from ..model.wrist import load

    return load(
        spec.urdf,
        gravity=spec.gravity,
        joint_damping=spec.joint_damping,
        armature=spec.armature,
        strict_limits=spec.strict_limits,
    )


def _wrist(spec: WristSpec, design: Any) -> Any:
    """The wrist of spec (or of design), built once per process and thread (a Wrist's data is not thread-safe)."""
    key = (spec, design, threading.get_ident())
    with _WRISTS_LOCK:
        wrist = _WRISTS.get(key)
    if wrist is None:
        wrist = _load(spec) if design is None else _wrist_for_design(design, spec)
        with _WRISTS_LOCK:
            if len(_WRISTS) >= _MAX_WRISTS:
                _WRISTS.pop(next(iter(_WRISTS)))
            _WRISTS[key] = wrist
    return wrist


def _controller(wrist: Any, setup: dict[str, Any]) -> Any:
    """The point's PIDController (default gains with the grid's changes, feedforward), or None when unchanged."""
    changes = setup["controller"]
    if not changes:
        return None
    from ..control.controller import DEFAULT_GAINS, PIDController
    from ..sim.simulation import _derived_wrist

    gains = []
    for axis, default in enumerate(DEFAULT_GAINS):
        fields = {k: float(v[axis]) for k, v in changes.items() if isinstance(v, list) and v[axis] is not None}
        gains.append(dataclasses.replace(default, **fields))
    payload = float(setup["payload"])
    plant_wrist = _derived_wrist(wrist, payload) if payload > 0.0 else wrist
    return PIDController(
        plant_wrist,
        setup["hydraulics"],
        gains=tuple(gains),
        sample_rate=float(changes.get("sample_rate", 1000.0)),
        feedforward=bool(changes.get("feedforward", True)),
    )


def point_figures(result: Any) -> dict[str, Any]:
    """The summary figures of one run: max_error, final_q [rad] and the energy figures [J].

    Args:
        result: The run's :class:`~wristdyn.SimResult`.
    """
    out: dict[str, Any] = {
        "max_error": float(np.max(np.abs(result.q_ref - result.q))),
        "final_q": np.asarray(result.q[-1], dtype=float).copy(),
    }
    for name in ENERGY_FIGURES:
        out[name] = float(result.energy[name][-1])
    return out


def failed_figures(message: str) -> dict[str, Any]:
    """The record of a failed point: NaN figures and the message as its status."""
    out: dict[str, Any] = {"max_error": float("nan"), "final_q": np.full(3, np.nan)}
    out.update({name: float("nan") for name in ENERGY_FIGURES})
    out["status"] = message or "failed"
    return out


def run_point(base: SweepBase, keys: Sequence[Any], index: int, point: Sequence[Any]) -> dict[str, Any]:
    """Run one point: the base set-up with the point's values, one ``simulate``.

    Args:
        base: The base set-up.
        keys: The grid keys (:class:`~wristdyn.study.grid.Key`).
        index: The point's flat index (C order over the grid), returned with its record.
        point: One value per key.

    Returns:
        ``index``, ``status`` ("ok" or the failure's message), ``wall_time`` [s] (building the point's set-up
        and wrist included) and the figures of :func:`point_figures` (NaN for a failed point).

    Raises:
        UsageError: For misuse (an unknown option value, a wrong type): it fails the sweep, not the point.
    """
    from ..sim.simulation import simulate
    from .grid import apply

    start = time.perf_counter()
    try:
        setup = apply(keys, point, base.as_mapping())
        if setup["design"] is not None:  # the circuit's cylinders are the design's (one source of truth)
            from ..hydraulics.system import matching_hydraulics

            setup["hydraulics"] = matching_hydraulics(setup["design"], setup["hydraulics"])
        wrist = _wrist(base.wrist, setup["design"])
        options = dict(setup["options"])
        controller = _controller(wrist, setup)
        if controller is not None:
            options["controller"] = controller
        result = simulate(
            wrist,
            setup["reference"],
            base.duration,
            hydraulics=setup["hydraulics"],
            payload=float(setup["payload"]),
            progress=False,
            **options,
        )
        record = {**point_figures(result), "status": "ok"}
    except POINT_FAILURES as exc:
        record = failed_figures(str(exc))
    record["index"] = index
    record["wall_time"] = time.perf_counter() - start
    return record


def run_points(
    base: SweepBase, keys: Sequence[Any], batch: Sequence[tuple[int, Sequence[Any]]]
) -> list[dict[str, Any]]:
    """Run a batch of points (one task of a distributed sweep): :func:`run_point` on each (index, point)."""
    return [run_point(base, keys, index, point) for index, point in batch]

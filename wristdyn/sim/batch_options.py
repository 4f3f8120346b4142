"""The options of a batch of runs (:class:`BatchOptions`): what every row shares and what varies per row.

:func:`~wristdyn.sim.batch.run_batch` takes them as one object or as keyword arguments of the same
names, as :func:`~wristdyn.simulate` takes its :class:`~wristdyn.sim.options.SimulationOptions`.
A per-row option is one value for every row or a sequence with one value per row; the number of
rows is their common length (or ``n``). :meth:`BatchOptions.rows` expands them.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from typing import Any, NamedTuple, TypedDict

import numpy as np

from ..control.controller import DEFAULT_GAINS, AngleSensors, PIDGains
from ..errors import ArgumentTypeError, InputShapeError, ParameterError, UsageError
from ..hydraulics.system import HydraulicParameters, default_hydraulics
from .options import INTEGRATORS, merged_options
from .timing import Integration

Gains = tuple[PIDGains, PIDGains, PIDGains]


class BatchOverrides(TypedDict, total=False):
    """run_batch()'s keyword arguments (the fields of :class:`BatchOptions`), for type checkers."""

    n: int | None
    hydraulics: HydraulicParameters | Sequence[HydraulicParameters] | None
    payload: float | Sequence[float] | np.ndarray
    gains: Any
    seeds: Sequence[int] | np.ndarray | None
    q0: Any
    feedforward: bool
    control_rate: float
    sensors: AngleSensors | None
    f_tool: Any
    sample_rate: float
    integrator: str
    tolerance: float
    step: float | None
    keep_records: bool
    parallel: bool
    threads: int | None


class BatchRows(NamedTuple):
    """The per-row options of a batch expanded to one entry per row (:meth:`BatchOptions.rows`).

    Attributes:
        n: Number of rows N.
        hydraulics: The circuit of each row (N,).
        payload: Payload at P of each row (N,) [kg].
        gains: The (pitch, swing, roll) gains of each row (N,).
        seeds: The sensor seed of each row (N,), or None (every row draws the shared sensors' noise).
        q0: Initial joint angles (N, 3) [rad], or None (the reference at t = 0).
    """

    n: int
    hydraulics: tuple[HydraulicParameters, ...]
    payload: np.ndarray
    gains: tuple[Gains, ...]
    seeds: tuple[int, ...] | None
    q0: np.ndarray | None


def _three_gains(value: Any, name: str) -> Gains:
    """One PIDGains for every axis, or three (pitch, swing, roll)."""
    if isinstance(value, PIDGains):
        return (value, value, value)
    items = tuple(value) if isinstance(value, Sequence) else ()
    if len(items) != 3 or not all(isinstance(g, PIDGains) for g in items):
        raise UsageError(name, value, "a PIDGains or three (pitch, swing, roll)")
    return (items[0], items[1], items[2])


def _batch_count(n: int | None, **per_row: int | None) -> int:
    """The common length of the per-row options (and n); 1 if none is per row."""
    lengths = {k: v for k, v in per_row.items() if v is not None}
    if n is not None:
        lengths["n"] = n
    if len(set(lengths.values())) > 1:
        raise UsageError("run_batch", lengths, "per-row arguments of one common length")
    return next(iter(lengths.values())) if lengths else 1


@dataclasses.dataclass(frozen=True, eq=False)
class BatchOptions:
    """The options of :func:`~wristdyn.sim.batch.run_batch`, checked on construction.

    Per row (one value for all rows, or one per row):

    Attributes:
        hydraulics: One circuit, or one per row (default :func:`~wristdyn.hydraulics.default_hydraulics`).
        payload: Payload at P [kg], >= 0: one value or one per row.
        gains: (pitch, swing, roll) gains (or one PIDGains) for all rows, or a list of those, one per row
            (default: DEFAULT_GAINS).
        seeds: Per-row sensor seeds (default: every row draws the same noise sequence).
        q0: Initial joint angles (3,) or (N, 3) [rad] (default: the reference at t = 0).
        n: Number of runs (default: the common length of the per-row options, else 1).

    Shared by every row:

    Attributes:
        feedforward: Add the model feedforward (each row's uses its own payload and circuit).
        control_rate: Controller rate [Hz], > 0.
        sensors: Sensor channels (default: AngleSensors()) and, unless ``seeds``, their seed.
        f_tool: Constant force (3,) [N] or wrench (6,) at P, Σ0 axes, or None.
        sample_rate: Record rate [Hz] (also the rate of the error statistics), > 0.
        integrator: ``"dopri5"``, ``"rk4"``, ``"rosenbrock"`` (ROS34PW2) or ``"auto"`` (as
            :func:`wristdyn.simulate` on the compiled engine:
            :func:`~wristdyn.sim.options.resolved_integrator`).
        tolerance: The adaptive integrators' relative tolerance, in (0, 0.1).
        step: dopri5 largest step or RK4 step [s] (RK4 default: the first row's stability step).
        keep_records: Keep every row's records (N × n_records × N_STATE floats).
        parallel: Share the rows among threads (False: one after the other in this thread).
        threads: Number of threads, >= 1 (default: the machine's CPU count).
    """

    hydraulics: HydraulicParameters | Sequence[HydraulicParameters] | None = None
    payload: float | Sequence[float] | np.ndarray = 0.0
    gains: Any = None
    seeds: Sequence[int] | np.ndarray | None = None
    q0: Any = None
    n: int | None = None
    feedforward: bool = True
    control_rate: float = 1000.0
    sensors: AngleSensors | None = None
    f_tool: Any = None
    sample_rate: float = 1000.0
    integrator: str = "dopri5"
    tolerance: float = 1e-6
    step: float | None = None
    keep_records: bool = False
    parallel: bool = True
    threads: int | None = None

    def __post_init__(self) -> None:
        """Check the options that do not need the wrist (the rows' common length among them).

        Raises:
            UsageError: On per-row options of different lengths, a wrong integrator or a bad type.
            ParameterError: On a negative or non-finite payload, or a tolerance, rate or thread count out of range.
        """
        for name in ("control_rate", "sample_rate"):
            rate = getattr(self, name)
            if not (isinstance(rate, int | float) and math.isfinite(rate) and rate > 0.0):
                raise ParameterError(name, rate, "finite and > 0 [Hz]")
        if not (isinstance(self.tolerance, int | float) and math.isfinite(self.tolerance) and 0 < self.tolerance < 0.1):
            raise ParameterError("tolerance", self.tolerance, "in (0, 0.1)")
        if self.integrator not in INTEGRATORS:
            raise UsageError("integrator", self.integrator, "'dopri5', 'rk4', 'rosenbrock' or 'auto'")
        if self.threads is not None and not (isinstance(self.threads, int) and self.threads >= 1):
            raise ParameterError("threads", self.threads, "an int >= 1, or None (the CPU count)")
        if self.n is not None and not (isinstance(self.n, int) and self.n >= 1):
            raise ParameterError("n", self.n, "an int >= 1, or None")
        if self.sensors is not None and not isinstance(self.sensors, AngleSensors):
            raise ArgumentTypeError("sensors", self.sensors, "an AngleSensors or None")
        self.rows()  # the per-row checks

    @classmethod
    def merged(cls, options: BatchOptions | None, overrides: Mapping[str, Any]) -> BatchOptions:
        """``options`` (None: the defaults) with the fields in ``overrides`` replaced, checked.

        Raises:
            ArgumentTypeError: If options is not a BatchOptions.
            TypeError: If an override names no option.
        """
        return merged_options(cls, options, overrides)

    @property
    def integration(self) -> Integration:
        """The record rate, integrator, tolerance and step as one :class:`~wristdyn.sim.timing.Integration`."""
        return Integration(self.sample_rate, self.integrator, self.tolerance, self.step)

    def rows(self) -> BatchRows:
        """The per-row options expanded to one entry per row.

        Raises:
            UsageError: On per-row options of different lengths, or gains that are not PIDGains.
            ParameterError: On a negative or non-finite payload.
            InputShapeError: On q0 that is not (3,) or (N, 3).
        """
        h = self.hydraulics
        per_row_hydraulics = h is not None and not isinstance(h, HydraulicParameters)
        hyd_rows = tuple(h) if per_row_hydraulics else None  # type: ignore[arg-type]
        if hyd_rows is not None and not all(isinstance(v, HydraulicParameters) for v in hyd_rows):
            raise ArgumentTypeError("hydraulics", h, "a HydraulicParameters, a sequence of them, or None")
        pay = np.atleast_1d(np.asarray(self.payload, dtype=float))
        if pay.ndim != 1 or np.any(pay < 0.0) or not np.all(np.isfinite(pay)):
            raise ParameterError("payload", pay.tolist(), "finite and >= 0 [kg]")
        g = self.gains
        per_row_gains = isinstance(g, list) and len(g) > 0 and not isinstance(g[0], PIDGains)
        gain_rows = tuple(_three_gains(v, "gains") for v in g) if per_row_gains else None
        shared_gains = _three_gains(g, "gains") if g is not None and not per_row_gains else DEFAULT_GAINS
        seed_rows = None if self.seeds is None else tuple(int(s) for s in np.asarray(self.seeds).ravel())
        q0 = None if self.q0 is None else np.asarray(self.q0, dtype=float)
        if q0 is not None and not (q0.shape == (3,) or (q0.ndim == 2 and q0.shape[1] == 3)):
            raise InputShapeError("q0", q0.shape, "(3,) or (N, 3) [rad]")
        count = _batch_count(
            self.n,
            hydraulics=None if hyd_rows is None else len(hyd_rows),
            payload=pay.size if pay.size > 1 else None,
            gains=None if gain_rows is None else len(gain_rows),
            seeds=None if seed_rows is None else len(seed_rows),
            q0=q0.shape[0] if q0 is not None and q0.ndim == 2 else None,
        )
        base = h if isinstance(h, HydraulicParameters) else default_hydraulics()
        return BatchRows(
            count,
            hyd_rows if hyd_rows is not None else (base,) * count,
            np.broadcast_to(pay, (count,)).copy(),
            gain_rows if gain_rows is not None else (shared_gains,) * count,
            seed_rows,
            None if q0 is None else np.array(np.broadcast_to(q0, (count, 3)), dtype=float),
        )


BATCH_OPTION_NAMES = tuple(f.name for f in dataclasses.fields(BatchOptions))
"""The option names, in order."""

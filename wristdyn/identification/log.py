"""A logged run of a wrist: the sampled signals identification reads (from a DAQ export or a simulation).

:class:`Log` holds what a real wrist's sensors give: time, joint angles, chamber and supply pressures,
valve commands, and optionally rates, strokes, spool positions and flows. :meth:`Log.from_result` makes one
from a :class:`~wristdyn.SimResult` (the simulator as the "real" wrist).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import InputShapeError, NonFiniteError, UnknownNameError, UsageError
from ..sim.result import SimResult
from ..state import PRESSURE_NAMES

if TYPE_CHECKING:
    from .start import StartState


def _rows(name: str, value: np.ndarray | None, n: int, width: int) -> np.ndarray | None:
    """``value`` as a finite float array of shape (n, width), or None."""
    if value is None:
        return None
    a = np.asarray(value, dtype=float)
    if a.shape != (n, width):
        raise InputShapeError(name, a.shape, f"({n}, {width})")
    if not np.all(np.isfinite(a)):
        raise NonFiniteError(name, a[~np.isfinite(a)][:3].tolist())
    return a


def _channels(name: str, value: Mapping[str, np.ndarray], n: int) -> dict[str, np.ndarray]:
    """A name → (n,) finite float array mapping, checked."""
    out: dict[str, np.ndarray] = {}
    for key, v in value.items():
        a = np.asarray(v, dtype=float)
        if a.shape != (n,):
            raise InputShapeError(f"{name}[{key!r}]", a.shape, f"({n},)")
        if not np.all(np.isfinite(a)):
            raise NonFiniteError(f"{name}[{key!r}]", a[~np.isfinite(a)][:3].tolist())
        out[str(key)] = a
    return out


@dataclass(frozen=True)
class Log:
    """A logged run, SI units, one row per sample.

    Attributes:
        t: Sample times (N,) [s], strictly increasing (not necessarily uniform).
        q: Joint angles (N, 3) [rad] (alpha, beta, gamma).
        pressures: Node name → (N,) absolute pressure [Pa]; the names
            :class:`~wristdyn.SimResult` uses: supply, pitch_a, pitch_b, swing_a, swing_b,
            motor_a, motor_b (a log may hold a subset).
        command: Valve commands (N, 3) [-] in [−1, 1] (pitch, swing, roll).
        qd: Joint rates (N, 3) [rad/s], if logged (else None: derived by filtering).
        qdd: Joint accelerations (N, 3) [rad/s^2], if derived
            (:func:`wristdyn.identification.read.derivatives`; else None).
        s: Actuator coordinates (N, 3) [m, m, rad] (x1, x2, θm), if logged.
        spool: Spool positions (N, 3) [-], if logged.
        flows: Name → (N,) [m^3/s], if logged (the names SimResult uses).
        source: Where the log came from (a file path or "SimResult").
        notes: Processing applied so far (resampling, filters), one sentence each.
    """

    t: np.ndarray
    q: np.ndarray
    pressures: dict[str, np.ndarray]
    command: np.ndarray
    qd: np.ndarray | None = None
    qdd: np.ndarray | None = None
    s: np.ndarray | None = None
    spool: np.ndarray | None = None
    flows: dict[str, np.ndarray] = field(default_factory=dict)
    source: str = ""
    notes: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        t = np.asarray(self.t, dtype=float)
        if t.ndim != 1 or t.size < 2:
            raise InputShapeError("t", t.shape, "(N,) with N >= 2")
        if not np.all(np.isfinite(t)):
            raise NonFiniteError("t", t[~np.isfinite(t)][:3].tolist())
        if not np.all(np.diff(t) > 0.0):
            k = int(np.argmin(np.diff(t)))
            raise UsageError("t", float(t[k + 1]), f"strictly increasing sample times (row {k + 1} after {t[k]})")
        n = t.size
        object.__setattr__(self, "t", t)
        for name, width in (("q", 3), ("command", 3), ("qd", 3), ("qdd", 3), ("s", 3), ("spool", 3)):
            object.__setattr__(self, name, _rows(name, getattr(self, name), n, width))
        for key in self.pressures:
            if key not in PRESSURE_NAMES:
                raise UnknownNameError("pressures", key, f"one of {', '.join(PRESSURE_NAMES)}")
        object.__setattr__(self, "pressures", _channels("pressures", self.pressures, n))
        object.__setattr__(self, "flows", _channels("flows", self.flows, n))

    def __len__(self) -> int:
        """Number of samples."""
        return int(self.t.size)

    @property
    def duration(self) -> float:
        """Logged time span [s]."""
        return float(self.t[-1] - self.t[0])

    def start_state(self, t0: float | None = None, **fit: Any) -> StartState:
        """The logged state at the sample nearest t0 (default: the first), for simulate() to start from.

        :func:`wristdyn.identification.start.start_state` (rates fitted when not logged, spools from the valves'
        model); ``simulate(..., **state.options())`` starts there.

        Args:
            t0: Log time [s].
            **fit: ``hydraulics``, ``span`` [s], ``pressure_span`` [s] of that function.
        """
        from .start import start_state

        return start_state(self, t0, **fit)

    @classmethod
    def from_result(cls, result: SimResult, *, rates: bool = False, strokes: bool = False) -> Log:
        """The log a wrist with the simulated signals would have recorded.

        Args:
            result: A simulation's record (its sensors' angles are the true ones: add
                the transducers' noise and quantisation to make it a realistic log).
            rates: Keep the true joint rates (a real log seldom has them; False: None).
            strokes: Keep the actuator coordinates and spool positions.

        Returns:
            The log: t, q, every pressure, the valve commands (and rates, strokes, spool
            positions and flows when asked).
        """
        return cls(
            t=result.t.copy(),
            q=result.q.copy(),
            pressures={k: v.copy() for k, v in result.pressures.items()},
            command=result.command.copy(),
            qd=result.qd.copy() if rates else None,
            s=result.s.copy() if strokes else None,
            spool=result.spool.copy() if strokes else None,
            flows={k: v.copy() for k, v in result.flows.items()} if strokes else {},
            source="SimResult",
        )

"""Reading logs (the project's CSV, a DAQ's CSV or Parquet), resampling and zero-phase derivatives.

Log schema
----------
A log is a table, one row per sample, with units in the column names. The canonical
names are those :meth:`wristdyn.SimResult.to_csv` writes, so a simulation's CSV reads
back with no column map:

============================  ==========  ==============================================
column                        required    meaning
============================  ==========  ==============================================
``t_s``                       yes         sample time [s], strictly increasing
``alpha_rad``, ``beta_rad``,  yes         joint angles [rad] (γ unwrapped: counts turns)
``gamma_rad``
``command_pitch``,            yes         valve commands [-] in [−1, 1]
``command_swing``,
``command_roll``
``p_<node>_Pa``               no (each)   absolute pressure [Pa], node one of ``supply``,
                                          ``pitch_a``, ``pitch_b``, ``swing_a``, ``swing_b``,
                                          ``motor_a``, ``motor_b`` (the inertial fit needs
                                          the chambers of the actuators it fits)
``alpha_rate_rad_s`` …        no          joint rates [rad/s] (all three or none)
``x1_m``, ``x2_m``,           no          actuator coordinates [m, m, rad] (all or none)
``theta_m_rad``
``spool_<axis>``              no          spool positions [-] (all three or none)
``flow_<name>_m3_s``          no          flows [m^3/s], the names SimResult uses
============================  ==========  ==============================================

Other columns are ignored. A DAQ export with its own names is read through a column
map, ``columns={"t": "time_ms", "alpha": "pitch_deg", "p_pitch_a": "pA1_bar", ...}``:
each key is a schema name without its unit (``t``, ``alpha``, ``alpha_rate``,
``p_pitch_a``, ``command_pitch``, ``x1``, ``theta_m``, ``spool_pitch``, ``flow_pump``; the
full canonical name such as ``t_s`` is accepted too), each value the file's column name,
or a pair ``(column, unit)`` with the unit a name of :data:`UNITS` or a factor to SI.
Without a pair, the unit is read from the column name's last one or two ``_`` tokens
(``time_ms`` → ms, ``pA1_bar`` → bar, ``pitch_deg`` → deg, ``rate_deg_s`` → deg/s); a
name with no known unit is taken as SI. A unit of the wrong kind (a pressure in deg)
is refused. Schema names the map does not give keep their canonical column names.

Filtering
---------
:func:`derivatives` low-passes q (and the pressures) with a zero-phase Butterworth
filter (``scipy.signal.butter`` as second-order sections, run forward and backward by
``sosfiltfilt``: no delay, the magnitude response squared) and differentiates the
filtered angles by central differences (``numpy.gradient``) for q̇ and q̈; it states the
filter in ``log.notes``. :func:`resample` puts a log on a uniform grid first.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
from scipy import signal

from ..errors import MissingDependencyError, ParameterError, UnknownNameError, UsageError
from ..hydraulics.valve import LITRE_PER_MINUTE
from ..state import FLOW_NAMES, PRESSURE_NAMES
from .log import Log

_ANGLES = ("alpha", "beta", "gamma")
_AXES = ("pitch", "swing", "roll")
_STROKES = ("x1", "x2", "theta_m")

UNITS: dict[str, tuple[str, float]] = {
    "s": ("time", 1.0),
    "ms": ("time", 1e-3),
    "us": ("time", 1e-6),
    "rad": ("angle", 1.0),
    "deg": ("angle", math.pi / 180.0),
    "rad_s": ("rate", 1.0),
    "deg_s": ("rate", math.pi / 180.0),
    "Pa": ("pressure", 1.0),
    "kPa": ("pressure", 1e3),
    "MPa": ("pressure", 1e6),
    "bar": ("pressure", 1e5),
    "psi": ("pressure", 6894.757293168361),
    "m": ("length", 1.0),
    "mm": ("length", 1e-3),
    "m3_s": ("flow", 1.0),
    "l_min": ("flow", LITRE_PER_MINUTE),
    "L_min": ("flow", LITRE_PER_MINUTE),
    "pct": ("fraction", 0.01),
}
"""Unit name → (kind, factor to SI): what a column name may end with (``_ms``, ``_bar``, …)."""


def _schema() -> dict[str, tuple[str, str]]:
    """Schema name (no unit) → (canonical column, kind)."""
    out: dict[str, tuple[str, str]] = {"t": ("t_s", "time")}
    for a in _ANGLES:
        out[a] = (f"{a}_rad", "angle")
        out[f"{a}_rate"] = (f"{a}_rate_rad_s", "rate")
    for name in PRESSURE_NAMES:
        out[f"p_{name}"] = (f"p_{name}_Pa", "pressure")
    for axis in _AXES:
        out[f"command_{axis}"] = (f"command_{axis}", "fraction")
        out[f"spool_{axis}"] = (f"spool_{axis}", "fraction")
    out["x1"] = ("x1_m", "length")
    out["x2"] = ("x2_m", "length")
    out["theta_m"] = ("theta_m_rad", "angle")
    for name in FLOW_NAMES:
        out[f"flow_{name}"] = (f"flow_{name}_m3_s", "flow")
    return out


SCHEMA = _schema()
"""Schema name → (canonical column name with its unit, kind of quantity)."""


def _unit_in_name(column: str) -> tuple[str, float] | None:
    """(kind, factor to SI) of the unit a column's last two or one ``_`` tokens name, or None."""
    parts = column.split("_")
    for n in (2, 1):
        tail = "_".join(parts[-n:])
        if len(parts) > n and tail in UNITS:
            return UNITS[tail]
    return None


def _resolve(columns: Mapping[str, Any] | None) -> dict[str, tuple[str, float]]:
    """Schema name → (file column, factor to SI) for every schema name."""
    canonical = {col: key for key, (col, _) in SCHEMA.items()}
    given: dict[str, Any] = {}
    for key, value in (columns or {}).items():
        name = canonical.get(str(key), str(key))
        if name not in SCHEMA:
            raise UnknownNameError("columns", key, f"a log schema name ({', '.join(SCHEMA)})")
        given[name] = value
    out: dict[str, tuple[str, float]] = {}
    for name, (col, kind) in SCHEMA.items():
        value = given.get(name, col)
        unit: Any = None
        if isinstance(value, tuple | list):
            if len(value) != 2:
                raise UsageError(f"columns[{name!r}]", value, "a column name or a (column, unit) pair")
            value, unit = value
        source = str(value)
        if unit is None:
            found = _unit_in_name(source)
            if found is not None and found[0] != kind:
                raise UsageError(
                    f"columns[{name!r}]", source, f"a column in a unit of {kind} (its name says {found[0]})"
                )
            factor = 1.0 if found is None else found[1]
        elif isinstance(unit, str):
            if unit not in UNITS:
                raise UnknownNameError(f"columns[{name!r}] unit", unit, f"one of {', '.join(UNITS)}")
            if UNITS[unit][0] != kind:
                raise UsageError(f"columns[{name!r}] unit", unit, f"a unit of {kind}")
            factor = UNITS[unit][1]
        else:
            factor = float(unit)
            if not (math.isfinite(factor) and factor != 0.0):
                raise ParameterError(f"columns[{name!r}] factor", factor, "a finite non-zero factor to SI")
        out[name] = (source, factor)
    return out


def _read_csv(path: Path) -> dict[str, np.ndarray]:
    """Column name → float array of a CSV file (``#`` comment lines before the header skipped)."""
    try:
        lines = path.read_text().splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise UsageError("path", str(path), f"a readable CSV file ({exc})") from exc
    k = 0
    while k < len(lines) and lines[k].startswith("#"):
        k += 1
    rows = [row for row in csv.reader(lines[k:]) if row]
    if len(rows) < 2:
        raise UsageError("path", str(path), "a CSV file with a header and data rows")
    header = [h.strip() for h in rows[0]]
    body = rows[1:]
    for i, row in enumerate(body):
        if len(row) != len(header):
            raise UsageError(f"line {k + i + 2} of {path}", len(row), f"{len(header)} columns, as the header")
    try:
        data = np.array(body, dtype=float)  # float() per cell: the shortest repr reads back bit for bit
    except ValueError:
        for i, row in enumerate(body):
            for j, cell in enumerate(row):
                try:
                    float(cell)
                except ValueError:
                    raise UsageError(f"{header[j]} (line {k + i + 2})", cell, "a number") from None
        raise  # pragma: no cover - np.array failed on cells that float() reads
    return {h: data[:, j] for j, h in enumerate(header)}


def _read_parquet(path: Path) -> dict[str, np.ndarray]:
    try:
        import pyarrow.parquet as pq
    except ImportError as exc:  # pragma: no cover - pyarrow is a dependency
        raise MissingDependencyError("pyarrow", "Parquet logs need pyarrow", "pip install pyarrow") from exc
    try:
        table = pq.read_table(path)
    except (OSError, ValueError) as exc:
        raise UsageError("path", str(path), f"a readable Parquet file ({exc})") from exc
    out: dict[str, np.ndarray] = {}
    for name in table.column_names:
        try:
            out[name] = np.asarray(table.column(name).to_numpy(), dtype=float)
        except (TypeError, ValueError):
            continue  # a non-numeric column (a label): not part of the schema
    return out


def read_log(path: str | Path, columns: Mapping[str, Any] | None = None) -> Log:
    """Read a log: the project's own CSV (with or without metadata), a DAQ's CSV or Parquet file.

    The schema (required and optional columns, units, the column map) is in this
    module's docstring. Values are converted to SI with the units of the column names
    (or the map's); nothing else is changed (no filter, no resampling).

    Args:
        path: A ``.csv`` file or a ``.parquet`` / ``.pq`` file.
        columns: Schema name → the file's column name, or a ``(column, unit)`` pair
            (unit a name in :data:`UNITS` or a factor to SI); None: the canonical names.

    Returns:
        The log, ``source`` the path.

    Raises:
        UsageError: On an unreadable file, a missing required column (naming it and the
            column looked for), a cell that is not a number, a unit of the wrong kind, or
            an optional group given in part.
        UnknownNameError: On a map key that is no schema name or an unknown unit.
    """
    p = Path(path)
    mapping = _resolve(columns)
    table = _read_parquet(p) if p.suffix.lower() in {".parquet", ".pq"} else _read_csv(p)

    def get(name: str) -> np.ndarray | None:
        source, factor = mapping[name]
        if source not in table:
            return None
        return table[source] * factor if factor != 1.0 else table[source].copy()

    def need(name: str) -> np.ndarray:
        value = get(name)
        if value is None:
            raise UsageError(f"column {mapping[name][0]}", None, f"present in {p} (the log's {name!r})")
        return value

    def group(names: list[str]) -> np.ndarray | None:
        values = [get(n) for n in names]
        present = [v for v in values if v is not None]
        if not present:
            return None
        if len(present) < len(values):
            missing = [mapping[n][0] for n, v in zip(names, values, strict=True) if v is None]
            raise UsageError(f"columns {', '.join(missing)}", None, f"present with the rest of {names} in {p}")
        return np.column_stack(present)

    pressures = {n: v for n in PRESSURE_NAMES if (v := get(f"p_{n}")) is not None}
    flows = {n: v for n in FLOW_NAMES if (v := get(f"flow_{n}")) is not None}
    return Log(
        t=need("t"),
        q=np.column_stack([need(a) for a in _ANGLES]),
        pressures=pressures,
        command=np.column_stack([need(f"command_{a}") for a in _AXES]),
        qd=group([f"{a}_rate" for a in _ANGLES]),
        s=group(list(_STROKES)),
        spool=group([f"spool_{a}" for a in _AXES]),
        flows=flows,
        source=str(p),
    )


def _map_rows(log: Log, fn: Any) -> dict[str, Any]:
    """Every sampled field of ``log`` passed through ``fn`` (arrays along axis 0), as Log keyword arguments."""
    out: dict[str, Any] = {}
    for name in ("q", "command", "qd", "qdd", "s", "spool"):
        value = getattr(log, name)
        out[name] = None if value is None else fn(value)
    out["pressures"] = {k: fn(v) for k, v in log.pressures.items()}
    out["flows"] = {k: fn(v) for k, v in log.flows.items()}
    return out


def resample(log: Log, rate: float) -> Log:
    """The log on a uniform grid: t0 + k/rate over its span, every channel linearly interpolated.

    Linear interpolation does not low-pass: to downsample a noisy log by much, filter it
    first (:func:`derivatives`) or expect the noise to alias.

    Args:
        log: A log (any sample times).
        rate: The new sample rate [Hz], > 0, giving at least 2 samples.

    Returns:
        A new log, its notes extended by the resampling.
    """
    rate = float(rate)
    if not (math.isfinite(rate) and rate > 0.0):
        raise ParameterError("rate", rate, "finite and > 0 [Hz]")
    n = math.floor(log.duration * rate * (1.0 + 1e-12)) + 1
    if n < 2:
        raise ParameterError("rate", rate, f">= {1.0 / log.duration:.6g} Hz (two samples over the log)")
    t = log.t[0] + np.arange(n) / rate

    def interp(a: np.ndarray) -> np.ndarray:
        if a.ndim == 1:
            return np.interp(t, log.t, a)
        return np.column_stack([np.interp(t, log.t, a[:, j]) for j in range(a.shape[1])])

    note = f"resampled to {rate:g} Hz by linear interpolation"
    return replace(log, t=t, **_map_rows(log, interp), notes=(*log.notes, note))


def _uniform_step(t: np.ndarray) -> float:
    dt = np.diff(t)
    step = float(np.mean(dt))
    if float(np.max(np.abs(dt - step))) > 1e-6 * step:
        raise UsageError("log.t", f"steps {dt.min():.6g}..{dt.max():.6g} s", "uniform sampling (call resample first)")
    return step


def lowpass(values: np.ndarray, rate: float, cutoff_hz: float, order: int = 4) -> np.ndarray:
    """Zero-phase Butterworth low-pass of uniformly sampled values along their first axis.

    ``scipy.signal.butter(order, cutoff_hz, fs=rate)`` as second-order sections, run
    forward and backward (``sosfiltfilt``, the signal extended at each end by its odd
    reflection over 3 / cutoff_hz, three of the filter's time constants): no delay, the
    magnitude response squared (−6 dB at the cutoff).

    Args:
        values: Samples (N, ...).
        rate: Sample rate [Hz].
        cutoff_hz: Cutoff [Hz], in (0, rate / 2).
        order: Butterworth order [-], 1..10.

    Raises:
        ParameterError: On a cutoff at or above Nyquist or a bad order.
    """
    cutoff = float(cutoff_hz)
    if not (math.isfinite(cutoff) and 0.0 < cutoff < 0.5 * rate):
        raise ParameterError("cutoff_hz", cutoff, f"in (0, {0.5 * rate:g}) Hz (below Nyquist)")
    if isinstance(order, bool) or not isinstance(order, int | np.integer) or not 1 <= int(order) <= 10:
        raise ParameterError("order", order, "an integer in 1..10")
    sos = signal.butter(int(order), cutoff, btype="low", fs=rate, output="sos")
    values = np.asarray(values, dtype=float)
    pad = min(values.shape[0] - 1, math.ceil(3.0 * rate / cutoff))
    return np.asarray(signal.sosfiltfilt(sos, values, axis=0, padtype="odd", padlen=pad), dtype=float)


def sample_rate(log: Log) -> float:
    """The sample rate of a uniformly sampled log [Hz].

    Raises:
        UsageError: If the sample times are not uniform (to 1e-6 of the step).
    """
    return 1.0 / _uniform_step(log.t)


def trimmed(log: Log, cut: float) -> np.ndarray:
    """The mask of the samples more than ``cut`` [s] from either end of the log."""
    step = float(np.mean(np.diff(log.t)))
    keep = (log.t >= log.t[0] + cut - 1e-9 * step) & (log.t <= log.t[-1] - cut + 1e-9 * step)
    if int(keep.sum()) < 2:
        raise ParameterError("trim", cut, f"< half the log's {log.duration:g} s")
    return keep


def derivatives(log: Log, cutoff_hz: float, order: int = 4, *, trim: float | None = None) -> Log:
    """Zero-phase low-pass angles, rates and accelerations (and filtered pressures) of a uniform log.

    q and every pressure are filtered by :func:`lowpass` (Butterworth of ``order`` at
    ``cutoff_hz``, forward and backward: zero phase); q̇ and q̈ are central differences
    (``numpy.gradient``, second order) of the filtered q. The filter's start and end
    transients are cut off (``trim`` at each end). The commands, strokes, spools and
    flows are kept as logged (trimmed alike).

    Args:
        log: A uniformly sampled log (:func:`resample` one that is not).
        cutoff_hz: The low-pass cutoff [Hz], below half the sample rate.
        order: Butterworth order [-], 1..10.
        trim: Time cut from each end [s] (None: 2 / cutoff_hz; 0 keeps every sample).

    Returns:
        A new log with the filtered q and pressures, qd and qdd; notes state the filter.

    Raises:
        UsageError: If the log is not uniformly sampled.
        ParameterError: On a cutoff at or above Nyquist, a bad order or a trim that leaves
            fewer than 2 samples.
    """
    rate = sample_rate(log)
    step = 1.0 / rate
    q = lowpass(log.q, rate, cutoff_hz, order)
    cut = 2.0 / float(cutoff_hz) if trim is None else float(trim)
    if not (math.isfinite(cut) and cut >= 0.0):
        raise ParameterError("trim", trim, "finite and >= 0 [s]")
    keep = trimmed(log, cut)
    qd = np.gradient(q, step, axis=0, edge_order=2)
    qdd = np.gradient(qd, step, axis=0, edge_order=2)
    note = (
        f"zero-phase Butterworth low-pass, order {int(order)} at {float(cutoff_hz):g} Hz (scipy sosfiltfilt, "
        f"{rate:g} Hz samples) on q and pressures; qd, qdd central differences of the filtered q; "
        f"{cut:g} s trimmed at each end"
    )
    fields = _map_rows(log, lambda a: a[keep])
    fields["q"], fields["qd"], fields["qdd"] = q[keep], qd[keep], qdd[keep]
    fields["pressures"] = {k: lowpass(v, rate, cutoff_hz, order)[keep] for k, v in log.pressures.items()}
    return replace(log, t=log.t[keep], **fields, notes=(*log.notes, note))


__all__ = ["SCHEMA", "UNITS", "derivatives", "lowpass", "read_log", "resample", "sample_rate", "trimmed"]

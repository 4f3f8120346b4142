"""N wrists of different parameters in one compiled kernel (:func:`run_batch`, :class:`BatchResult`)."""

from __future__ import annotations

import dataclasses
import itertools
import os
import time
from concurrent.futures import ThreadPoolExecutor
from typing import TYPE_CHECKING, Any

import numpy as np

from ..control.controller import AngleSensors
from ..errors import UsageError
from ..hydraulics.supply import LoadSensingSupply
from ..model import compiled_dynamics as fast
from ..state import (
    A_Q,
    N_AUX,
    N_STATE,
)
from .batch_options import BatchOptions, BatchOverrides
from .compiled import _reference_rows, _run_settings
from .entries import N_SUMMARY, entry
from .kernels import _kernels
from .options import options_signature, resolved_integrator
from .packing import (
    ERROR_MESSAGES,
    FS_P_MIN,
    FS_TIME,
    N_CONTROL_PARAMETERS,
    N_FSTATUS,
    N_PLANT_PARAMETERS,
    N_STATUS,
    OK,
    ST_CAVITATION,
    ST_CODE,
    ST_REJECTED,
    ST_RHS,
    ST_STEPS,
    pack_controller,
    pack_plant,
    sensor_noise,
)
from .run_data import BatchInputs, BatchOutputs
from .timing import timing

if TYPE_CHECKING:
    from typing_extensions import Unpack

    from ..model.wrist import Wrist


# --- batches ------------------------------------------------------------------------------------------------
@dataclasses.dataclass
class BatchResult:
    """Per-run results of :func:`run_batch` (row r is run r).

    Attributes:
        status: (N,) error code per run (0: finished; see :data:`ERROR_MESSAGES`).
        error_time: (N,) time of a failure [s] (the end time for finished runs).
        final_q: (N, 3) joint angles at the end [rad].
        final_qd: (N, 3) joint rates at the end [rad/s].
        max_error: (N, 3) peak |q_ref − q| over the records [rad].
        rms_error: (N, 3) RMS of q_ref − q over the records [rad].
        peak_force: (N, 3) peak |actuator force| [N, N, N.m].
        x0: (N, N_STATE) the initial (equilibrium) states.
        steps: (N,) accepted steps. rejected: (N,) rejected steps. rhs: (N,) rhs calls.
        cavitation_events: (N, 7) entries into the vapour floor per node (PRESSURE_NAMES).
        min_pressure: (N, 7) lowest pressure per node [Pa].
        t: (n_records,) record times [s].
        q: (N, n_records, 3) joint angles [rad], if records were kept (else None).
        states: (N, n_records, N_STATE) states, if kept.
        commands: (N, n_records, 3) valve commands, if kept.
        channels: (N, n_records, N_AUX) algebraic channels (``A_*`` offsets), if kept.
        wall_time: Wall time of the compiled batch [s] (setup excluded: see setup_time).
        setup_time: Wall time of the Python packing and reference sampling [s].
    """

    status: np.ndarray
    error_time: np.ndarray
    final_q: np.ndarray
    final_qd: np.ndarray
    max_error: np.ndarray
    rms_error: np.ndarray
    peak_force: np.ndarray
    x0: np.ndarray
    steps: np.ndarray
    rejected: np.ndarray
    rhs: np.ndarray
    cavitation_events: np.ndarray
    min_pressure: np.ndarray
    t: np.ndarray
    q: np.ndarray | None
    states: np.ndarray | None
    commands: np.ndarray | None
    channels: np.ndarray | None
    wall_time: float
    setup_time: float

    @property
    def ok(self) -> np.ndarray:
        """(N,) True where the run finished."""
        return self.status == OK

    def messages(self) -> list[str | None]:
        """One message per run: None if it finished, else what went wrong and when."""
        out: list[str | None] = []
        for code, t in zip(self.status.tolist(), self.error_time.tolist(), strict=True):
            out.append(None if code == OK else f"t = {t:.6f} s: {ERROR_MESSAGES.get(code, f'error {code}')}")
        return out


def _copy_model(cm: fast.CompiledModel) -> fast.CompiledModel:
    """A CompiledModel with its own copies of the arrays."""
    fields: dict[str, Any] = {f: np.copy(v) if isinstance(v, np.ndarray) else v for f, v in cm._asdict().items()}
    return fast.CompiledModel(**fields)


def run_batch(
    wrist: Wrist,
    reference: Any,
    duration: float,
    options: BatchOptions | None = None,
    **overrides: Unpack[BatchOverrides],
) -> BatchResult:
    """N closed-loop runs of one wrist with different parameters, in one compiled kernel (rows over threads).

    Row r is what ``simulate(wrist, reference, duration, hydraulics=h[r],
    payload=m[r], controller=PIDController(wrist.with_payload(m[r]), h[r], g[r],
    control_rate, feedforward), sensors=AngleSensors(params, seed[r]), f_tool=f_tool,
    q0=q0[r])`` runs (its equilibrium start is solved in the kernel too, see
    :func:`compiled_equilibrium`). One compiled kernel serves every row: hydraulic
    constants, gains, payloads and sensors are data rows. The payload is a point mass
    at P added through the unit-payload kernel (see the module notes), so a payload
    sweep compiles nothing new. Rows are independent: with ``parallel`` they are shared
    among threads (the kernel releases the GIL).

    Args:
        wrist: The wrist without payload (with or without cylinder bodies).
        reference: A trajectory shared by all rows (or its samples, see :func:`run_compiled`).
        duration: Simulated time [s].
        options: The options as one :class:`~wristdyn.sim.batch_options.BatchOptions` (None: the
            defaults); keyword arguments of the same names override its fields:
            per row ``hydraulics``, ``payload`` [kg], ``gains``, ``seeds``, ``q0`` [rad] (one value for
            every row, or one per row; ``n`` rows, default their common length), shared
            ``feedforward``, ``control_rate`` [Hz], ``sensors``, ``f_tool`` [N] or [N, N.m],
            ``sample_rate`` [Hz], ``integrator``, ``tolerance``, ``step`` [s], ``keep_records``,
            ``parallel``, ``threads``. Each is documented in BatchOptions.

    Returns:
        The per-run arrays. A failed row has a non-zero status (no exception is raised).

    Raises:
        ParameterError: On inconsistent arguments or a wrist the engine does not support.
        UsageError: On per-row options of different lengths or an unknown option (TypeError).
    """
    from .plant import Plant

    setup0 = time.perf_counter()
    opts = BatchOptions.merged(options, overrides)
    rows = opts.rows()
    count = rows.n
    kernels = _kernels(wrist)
    first_plant = None
    if opts.integrator == "rk4" and opts.step is None:
        first_plant = Plant(
            wrist.with_payload(float(rows.payload[0])) if rows.payload[0] > 0.0 else wrist, rows.hydraulics[0]
        )
    grid = timing(
        duration,
        sample_rate=opts.sample_rate,
        control_rate=opts.control_rate,
        integrator=opts.integrator,
        step=opts.step,
        plant=first_plant,
    )
    ref = _reference_rows(reference, grid)
    q_start = np.tile(ref[0, 0:3], (count, 1)) if rows.q0 is None else rows.q0
    s0_rows = np.empty((count, 3))
    starts: dict[bytes, np.ndarray] = {}
    for r in range(count):
        key = q_start[r].tobytes()
        if key not in starts:
            starts[key] = wrist.actuator_from_joint(wrist.check_configuration(q_start[r], strict=True))
        s0_rows[r] = starts[key]
    base_sensors = opts.sensors if opts.sensors is not None else AngleSensors()
    prows = np.empty((count, N_PLANT_PARAMETERS + kernels.constants.size))
    krows = np.empty((count, N_CONTROL_PARAMETERS))
    plant_rows: dict[tuple[int, float], np.ndarray] = {}
    for r in range(count):
        h, m = rows.hydraulics[r], float(rows.payload[r])
        if isinstance(h.supply, LoadSensingSupply):  # its state is one longer: simulate() runs it
            raise UsageError(f"rows[{r}].hydraulics.supply", "LoadSensingSupply", "a constant-pressure PumpSource")
        if (id(h), m) not in plant_rows:
            plant_rows[(id(h), m)] = kernels.plant_row(pack_plant(wrist, h, opts.f_tool, m))
        prows[r] = plant_rows[(id(h), m)]
        krows[r] = pack_controller(
            rows.gains[r],
            feedforward=opts.feedforward,
            hydraulics=h,
            wrist=wrist,
            payload=m,
            sensors=base_sensors,
        )
    seed_rows = rows.seeds
    n_measure = 1 + len(grid.control_times)
    if seed_rows is not None:
        noise = np.array([sensor_noise(AngleSensors(base_sensors.params, s), n_measure) for s in seed_rows])
        noise = noise.reshape(count, -1)
    else:
        noise = sensor_noise(base_sensors, n_measure).reshape(1, -1)
    integrator = resolved_integrator(opts.integrator, opts.tolerance, compiled=True)
    irun, frun, atol = _run_settings(grid, integrator, opts.tolerance, open_loop=False)
    n_rec = grid.n_records
    keep_records, threads = opts.keep_records, opts.threads
    kept = count if keep_records else 0
    rec_k = np.zeros((count, n_rec), dtype=np.int64)
    rec_x = np.zeros((kept, n_rec, N_STATE))
    rec_cmd = np.zeros((kept, n_rec, 3))
    rec_aux = np.zeros((kept, n_rec, N_AUX))
    stats = np.zeros((count, N_STATUS), dtype=np.int64)
    fstats = np.zeros((count, N_FSTATUS))
    x0s = np.zeros((count, N_STATE))
    errs = np.zeros((count, N_STATE))
    summary = np.zeros((count, N_SUMMARY))
    cmds = np.zeros((0, 3))
    kernel, run, equilibrium = entry("batch"), entry("run"), entry("equilibrium")
    n_threads = max(1, min(count, threads if threads is not None else (os.cpu_count() or 1))) if opts.parallel else 1
    per_row_in = (prows, krows, s0_rows, q_start)
    per_row_out = (rec_k, rec_x, rec_cmd, rec_aux, stats, fstats, x0s, errs, summary)
    shared = (ref, cmds, noise, irun, frun, atol)
    # Threads must not share arrays: every array a compiled call touches has its reference
    # count updated (atomically) on entry and exit, and two cores updating the same counter
    # serialise. So each thread gets its own copies of everything, results are copied back.
    bounds = np.linspace(0, count, n_threads + 1).astype(int).tolist()
    chunks = []
    for a, b in itertools.pairwise(bounds):
        model = _copy_model(kernels.model)
        rows_in = [np.array(v[a:b]) for v in per_row_in]
        rows_out = [np.array(v[a:b]) if len(v) else np.array(v) for v in per_row_out]
        common = [np.array(v) for v in shared]
        if noise.shape[0] > 1:
            common[2] = np.array(noise[a:b])
        inputs = BatchInputs(rows_in[0], np.array(kernels.ints), rows_in[1], rows_in[2], rows_in[3], *common)
        chunk_args = (
            run, equilibrium, (0, b - a), kernels.dynamics, kernels.payload_dynamics, kernels.frame_jacobian, model,
            inputs, BatchOutputs(*rows_out), keep_records,
        )  # fmt: skip
        chunks.append((a, b, chunk_args, rows_out))
    setup = time.perf_counter() - setup0
    wall0 = time.perf_counter()
    if n_threads == 1:
        kernel(*chunks[0][2])
    else:
        with ThreadPoolExecutor(n_threads) as pool:
            list(pool.map(lambda chunk: kernel(*chunk[2]), chunks))
    for a, b, _, rows_out in chunks:
        for full, part in zip(per_row_out, rows_out, strict=True):
            if len(full):
                full[a:b] = part
    wall = time.perf_counter() - wall0
    return BatchResult(
        status=stats[:, ST_CODE].copy(),
        error_time=fstats[:, FS_TIME].copy(),
        final_q=summary[:, 0:3].copy(),
        final_qd=summary[:, 9:12].copy(),
        max_error=summary[:, 3:6].copy(),
        rms_error=summary[:, 6:9].copy(),
        peak_force=summary[:, 12:15].copy(),
        x0=x0s,
        steps=stats[:, ST_STEPS].copy(),
        rejected=stats[:, ST_REJECTED].copy(),
        rhs=stats[:, ST_RHS].copy(),
        cavitation_events=stats[:, ST_CAVITATION : ST_CAVITATION + 7].copy(),
        min_pressure=fstats[:, FS_P_MIN : FS_P_MIN + 7].copy(),
        t=np.arange(n_rec) * grid.per_sample * grid.base,
        q=rec_aux[:, :, A_Q : A_Q + 3].copy() if keep_records else None,
        states=rec_x if keep_records else None,
        commands=rec_cmd if keep_records else None,
        channels=rec_aux if keep_records else None,
        wall_time=wall,
        setup_time=setup,
    )


run_batch.__signature__ = options_signature(BatchOptions, "BatchResult")  # type: ignore[attr-defined]
"""run_batch()'s signature as documented: the options as keyword arguments (help() and introspection show them)."""

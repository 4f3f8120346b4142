"""The NamedTuples the compiled engine's functions pass around: a plant, a run's inputs, records and state.

The plant's kernels and rows (:class:`PlantData`), a run's constant inputs (:class:`DriverRun`,
:class:`RunInputs`), its records (:class:`DriverRecords`) and what it carries from one control period
to the next (:class:`DriverState`). Grouping the arrays a call passes on keeps every compiled function at
≤ 10 parameters; numba passes a NamedTuple field by field, so a call costs what the separate arguments cost
(no allocation, no copy).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from ..model import compiled_dynamics as fast
from .mechanics import _Work


class PlantData(NamedTuple):
    """The generated kernels and the packed rows of one plant: what every compiled mechanics call reads.

    ``dyn`` and ``dynp`` are the generated actuator dynamics of the unloaded wrist and of a 1 kg payload at P,
    ``jac`` the tool frame's Jacobian in actuator coordinates; ``p`` and ``ip`` the packed float and int rows
    (:mod:`wristdyn.sim.packing`).
    """

    dyn: Callable[..., None]
    dynp: Callable[..., None]
    jac: Callable[..., None]
    p: np.ndarray
    ip: np.ndarray


class RunInputs(NamedTuple):
    """The per-run inputs of the compiled closed loop (:func:`wristdyn.sim.loop._run_core`).

    The start state x0 (state_offsets(n).length,) and command u0 (n,), the angles q_start (n,) the sensors first
    read, the reference rows (n_base + 1, 3n: q, q̇, q̈) and the open-loop command rows (n_control, n) (empty in
    closed loop).
    """

    x0: np.ndarray
    u0: np.ndarray
    q_start: np.ndarray
    ref: np.ndarray
    cmds: np.ndarray


D_NEXT, D_VALID, D_SENSORS, D_CAVITATING = 0, 1, 2, 3
"""Layout of :class:`DriverState`'s ``flags``: the next base interval, whether kbuf[0], out and wk describe
x (the FSAL stage), 1 with the compiled AngleSensors, and the nodes below the cavitation threshold (2n + 1)."""


def n_driver_flags(n: int) -> int:
    """Length of :class:`DriverState`'s ``flags`` for n actuators (one cavitation flag per pressure node)."""
    return D_CAVITATING + 2 * n + 1


N_DRIVER_FLAGS = n_driver_flags(3)
"""The wrist's."""


RS_H_LU, RS_AGE, RS_METHOD, RS_WINDOW_STEPS, RS_WINDOW_COUNT, RS_FORCE = range(6)
"""Layout of :class:`DriverState`'s ``rs`` (:mod:`wristdyn.sim.rosenbrock`): the step h_lu of the current LU
(0: none), 1 + the accepted steps since the Jacobian (0: none), the switching integrator's method (0 DOPRI5,
1 ROS34PW2), its window's step attempts and base intervals, and the n actuator forces at the Jacobian's
state (scratch)."""


def n_rosenbrock_floats(n: int) -> int:
    """Length of :class:`DriverState`'s ``rs`` for n actuators."""
    return RS_FORCE + n


class DriverRun(NamedTuple):
    """The constant inputs of a run (of _run_core, or of the driver: :mod:`wristdyn.sim.driver`)."""

    p: np.ndarray
    ip: np.ndarray
    kp: np.ndarray
    noise: np.ndarray
    irun: np.ndarray
    frun: np.ndarray
    atol: np.ndarray


class DriverRecords(NamedTuple):
    """The outputs of a run: records (written period by period), status and the failing state."""

    rec_k: np.ndarray
    rec_x: np.ndarray
    rec_cmd: np.ndarray
    rec_aux: np.ndarray
    stats: np.ndarray
    fstats: np.ndarray
    err_state: np.ndarray


class DriverState(NamedTuple):
    """What a run carries from one control period to the next (allocated once per run).

    ``cmd`` is the held command (the controller writes it before each period); after a
    period ``q`` and ``qd`` are the joint angles and rates at the next control instant
    and, with the compiled sensors, ``q_meas`` their measurement there. ``jw`` (5, 7n + 1,
    6n + 1), ``piv`` (6n + 1,) and ``rs`` (:func:`n_rosenbrock_floats`) are the linearly implicit
    integrator's: its Jacobian, LU, the circuit's ∂/∂x and ∂/∂cmd, the mechanics' part and M_s, the pivots
    and its floats (``RS_*``).
    """

    x: np.ndarray
    cmd: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    q_meas: np.ndarray
    ss: np.ndarray
    flags: np.ndarray
    kbuf: np.ndarray
    xi: np.ndarray
    x_new: np.ndarray
    dx: np.ndarray
    out: np.ndarray
    wk: _Work
    data: fast.CompiledData
    jw: np.ndarray
    piv: np.ndarray
    rs: np.ndarray


class BatchInputs(NamedTuple):
    """The inputs of a batch's rows (:func:`wristdyn.sim.entries._batch_rows`); row r of each 2-D array is run r's.

    The packed plant rows (N, N_PLANT_PARAMETERS + the kernels' numbers), the shared int row, the controller
    rows, the start strokes s0 (N, 3), the angles q_start (N, 3) the sensors first read, and the shared
    reference rows, open-loop commands, sensor noise (one row, or one per run), run settings and absolute
    tolerances.
    """

    prows: np.ndarray
    ip: np.ndarray
    krows: np.ndarray
    s0: np.ndarray
    q_start: np.ndarray
    ref: np.ndarray
    cmds: np.ndarray
    noise: np.ndarray
    irun: np.ndarray
    frun: np.ndarray
    atol: np.ndarray


class BatchOutputs(NamedTuple):
    """The outputs of a batch's rows: records, status, start states, failing states and the per-run summary.

    The records are (N, n_rec, …), empty but rec_k unless kept; the summary is (N, N_SUMMARY).
    """

    rec_k: np.ndarray
    rec_x: np.ndarray
    rec_cmd: np.ndarray
    rec_aux: np.ndarray
    stats: np.ndarray
    fstats: np.ndarray
    x0s: np.ndarray
    errs: np.ndarray
    summary: np.ndarray

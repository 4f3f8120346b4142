"""Do the servo valves limit the closed loop? The achievable bandwidth at given margins, against valve bandwidth.

Criterion (:func:`valve_limit`): per axis, the PID gains of that axis (kp, ki, kd together, the
other two axes at their own gains) are scaled by one factor k until a margin binds — the largest
k with gain margin >= :data:`GAIN_MARGIN_DB` and phase margin >= :data:`PHASE_MARGIN_DEG` on a
stable loop (bisection on log k) — and the **achievable bandwidth** is the closed-loop −3 dB
bandwidth (:meth:`~wristdyn.analysis.closed_loop.ClosedLoopModel.bandwidth`) at that k. This is
done at the shipped valve bandwidth and at faster valves (every servo valve's ``bandwidth`` scaled
alike, the spool's damping kept). The valves **limit** an axis if the achievable bandwidth grows by
more than :data:`GROWTH` (10 %) when the valves are made :data:`FAST_FACTOR` times faster; the
valve bandwidth that "would not limit" is the lowest of the scanned ones above which the
achievable bandwidth grows by no more than 10 % up to the fastest scanned valve.

What limits an axis beyond the valves (``beyond``, at the fastest scanned valves): ``"sampling"``
if the same PID sampled :data:`FAST_FACTOR` times faster raises the achievable bandwidth there by
more than 10 % (the hold's delay of T/2 and the sampled derivative); else ``"hydraulics"`` — the
actuator's own dynamics: the oil column against the load, which at rest the seal friction damps
as the stiff viscous damper its regularised Coulomb law linearises into
(:class:`~wristdyn.analysis.linearize.LinearModel`: right for motions well inside the friction's
smoothing speed; without it the lightly damped oil column binds the loop much lower).
``limit`` is ``"valve"`` for an axis the valves limit, else ``beyond``.

A zero-lapped valve (lap = 0) has no flow gain at null in the linear model (the land law's
corner, :class:`~wristdyn.analysis.linearize.LinearModel`); :func:`centred_null` puts each such
valve's null in the middle of its edge rounding (lap = −rounding/2), where each land's slope is
½ — the mean of the corner's one-sided slopes 0 and 1 — so that the two lands together have the
critical-centre flow gain. :func:`valve_limit` and the demo summary analyse that valve.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..control.controller import PIDController, PIDGains
from ..errors import ArgumentTypeError, ParameterError, real_array
from ..hydraulics import default_hydraulics
from ..hydraulics.system import HydraulicParameters
from ..hydraulics.valve import ServoValve
from ..model.wrist import Wrist
from .closed_loop import ClosedLoopModel, checked_controller
from .linearize import LinearModel, linearize

GAIN_MARGIN_DB = 6.0
"""The least gain margin of an achievable design [dB]."""
PHASE_MARGIN_DEG = 45.0
"""The least phase margin of an achievable design [deg]."""
GROWTH = 0.10
"""The relative growth of the achievable bandwidth above which the valves count as limiting [-]."""
FAST_FACTOR = 10.0
"""How much faster the comparison valves of :func:`valve_limit` are [-]."""
VALVE_FACTORS = (1.0, 1.5, 2.0, 3.0, 5.0, 10.0)
"""The valve-bandwidth multiples :func:`valve_limit` scans (the last is :data:`FAST_FACTOR`) [-]."""
_SCALE_RANGE = (1e-2, 1e2)
_SCAN_POINTS = 9
_BISECTIONS = 7
_SERVO_VALVES = ("pitch_valve", "swing_valve", "roll_valve")


def centred_null(hydraulics: HydraulicParameters) -> HydraulicParameters:
    """The circuit with every zero-lapped servo valve's null centred in its edge rounding (module notes).

    Args:
        hydraulics: The circuit.

    Returns:
        A copy in which each :class:`~wristdyn.hydraulics.valve.ServoValve` with lap = 0 has
        lap = −opening_rounding/2; other valves unchanged.
    """
    changes: dict[str, Any] = {}
    for name in _SERVO_VALVES:
        valve = getattr(hydraulics, name)
        if isinstance(valve, ServoValve) and valve.lap == 0.0:
            changes[name] = dataclasses.replace(valve, lap=-0.5 * valve.opening_rounding)
    return dataclasses.replace(hydraulics, **changes)


def with_valve_bandwidth(hydraulics: HydraulicParameters, factor: float) -> HydraulicParameters:
    """The circuit with every servo valve's bandwidth multiplied by factor (damping kept).

    Args:
        hydraulics: The circuit.
        factor: The multiple [-], > 0.
    """
    changes: dict[str, Any] = {}
    for name in _SERVO_VALVES:
        valve = getattr(hydraulics, name)
        if isinstance(valve, ServoValve):
            changes[name] = dataclasses.replace(valve, bandwidth=valve.bandwidth * factor)
    return dataclasses.replace(hydraulics, **changes)


def scaled_controller(controller: PIDController, axis: int, scale: float) -> PIDController:
    """The controller with one axis's kp, ki and kd multiplied by scale (filter, limit and rate kept).

    Args:
        controller: A three-axis PIDController.
        axis: 0 (pitch), 1 (swing) or 2 (roll).
        scale: The gain factor [-], > 0.
    """
    gains = list(controller.gains)
    g = gains[axis]
    gains[axis] = PIDGains(g.kp * scale, g.ki * scale, g.kd * scale, g.derivative_filter, g.output_limit)
    return PIDController(None, gains=gains, sample_rate=controller.sample_rate)


def _acceptable(loop: ClosedLoopModel, axis: int) -> bool:
    """A stable loop whose axis has both margins (the achievable design's test)."""
    if not loop.is_stable():
        return False
    gm, pm, _, _ = loop._axis_margins(axis)
    return bool(gm >= GAIN_MARGIN_DB and pm >= PHASE_MARGIN_DEG)


def achievable(model: LinearModel, controller: PIDController, axis: int) -> tuple[float, float, float]:
    """(gain scale k, achievable bandwidth [Hz], the binding crossover [Hz]) of one axis (module notes).

    k is the largest factor of the axis's gains in [0.01, 100] with both margins: a scan of nine
    factors (half a decade apart), then bisection on log k above the largest acceptable one (low
    gains can fail too: the PI corner then eats the phase margin); 0 and nan bandwidth if none is
    acceptable. The other two axes keep their gains, and the whole loop must be stable. The
    binding crossover is the gain crossover at k, or the phase crossover if the gain margin binds.

    Args:
        model: The linear model.
        controller: A three-axis PIDController (the other axes' gains, the rate, the filters).
        axis: 0 (pitch), 1 (swing) or 2 (roll).
    """
    grid = np.linspace(math.log(_SCALE_RANGE[0]), math.log(_SCALE_RANGE[1]), _SCAN_POINTS)
    ok = [_acceptable(model.closed_loop(scaled_controller(controller, axis, math.exp(g))), axis) for g in grid]
    if not any(ok):
        return 0.0, math.nan, math.nan
    last = max(k for k in range(len(grid)) if ok[k])
    low = float(grid[last])
    if last + 1 < len(grid):
        high = float(grid[last + 1])
        for _ in range(_BISECTIONS):
            mid = 0.5 * (low + high)
            if _acceptable(model.closed_loop(scaled_controller(controller, axis, math.exp(mid))), axis):
                low = mid
            else:
                high = mid
    scale = math.exp(low)
    loop = model.closed_loop(scaled_controller(controller, axis, scale))
    m = loop.margins()
    gm_slack = m.gain_margin_db[axis] - GAIN_MARGIN_DB
    pm_slack = m.phase_margin_deg[axis] - PHASE_MARGIN_DEG
    binding = (
        m.phase_crossover_hz[axis]
        if gm_slack / GAIN_MARGIN_DB < pm_slack / PHASE_MARGIN_DEG
        else m.gain_crossover_hz[axis]
    )
    return scale, float(loop.bandwidth()[axis]), float(binding)


@dataclass(frozen=True)
class ValveLimit:
    """The answer of :func:`valve_limit`, per axis (pitch, swing, roll).

    Attributes:
        valve_bandwidth: The shipped servo valves' bandwidth (pitch, swing, roll) [Hz].
        factors: The scanned valve-bandwidth multiples (n,) [-].
        gain_scale: The largest gain factor with both margins (n, 3) [-], one row per multiple.
        bandwidth: The achievable closed-loop bandwidth (n, 3) [Hz].
        limited: Whether the valves limit each axis (3,) (growth > 10 % at FAST_FACTOR× faster).
        sufficient_bandwidth: The valve bandwidth above which the achievable bandwidth grows by
            no more than 10 % (3,) [Hz].
        limit: What limits each axis at the shipped valves: "valve", else ``beyond``'s.
        beyond: What limits each axis at the fastest scanned valves: "hydraulics" or "sampling".
    """

    valve_bandwidth: np.ndarray
    factors: np.ndarray
    gain_scale: np.ndarray
    bandwidth: np.ndarray
    limited: np.ndarray
    sufficient_bandwidth: np.ndarray
    limit: tuple[str, str, str]
    beyond: tuple[str, str, str]

    def sentence(self) -> str:
        """One plain sentence: do the valves limit the loop, and (with a scan) what valve bandwidth would not."""
        names = ("pitch", "swing", "roll")
        fast = self.factors[-1]
        growth = ", ".join(
            f"{n} {a:.1f} -> {b:.1f} Hz" for n, a, b in zip(names, self.bandwidth[0], self.bandwidth[-1], strict=True)
        )
        rated = f"{self.valve_bandwidth[0]:.0f} Hz"
        achieved = f"at {GAIN_MARGIN_DB:g} dB / {PHASE_MARGIN_DEG:g} deg the achievable bandwidth goes {growth}"
        limited = [names[i] for i in range(3) if self.limited[i]]
        unreachable = [names[i] for i in range(3) if not np.isfinite(self.bandwidth[0, i])]
        if unreachable:
            return (
                f"no scaling of the PID gains gives the {_loops(unreachable)} {GAIN_MARGIN_DB:g} dB / "
                f"{PHASE_MARGIN_DEG:g} deg with the {rated} valves: the valves are not what limits it"
            )
        causes = " and ".join(sorted(set(self.beyond)))
        if not limited:
            return f"the {rated} valves do not limit the loop, the {causes} do: with {fast:g}x faster valves {achieved}"
        text = f"the {rated} valves limit the {_loops(limited)}: with {fast:g}x faster valves {achieved}"
        if len(self.factors) > 2:
            need = ", ".join(f"{names[i]} {self.sufficient_bandwidth[i]:.0f} Hz" for i in range(3) if self.limited[i])
            text += f"; valves of {need} would not limit it (within {GROWTH:.0%}), the {causes} would"
        else:
            text += f", then limited by the {causes}"
        return text


def _loops(names: list[str]) -> str:
    """'pitch loop', 'pitch and swing loops', 'pitch, swing and roll loops'."""
    if len(names) == 1:
        return f"{names[0]} loop"
    return f"{', '.join(names[:-1])} and {names[-1]} loops"


def _factors(factors: ArrayLike) -> np.ndarray:
    """The valve-bandwidth multiples checked: ascending, finite, >= 1, starting at 1."""
    arr = np.atleast_1d(real_array("factors", factors, "valve-bandwidth multiples [-], ascending from 1"))
    if arr.ndim != 1 or arr.size < 2 or arr[0] != 1.0 or not np.all(np.isfinite(arr)) or np.any(np.diff(arr) <= 0):
        raise ParameterError("factors", arr.tolist(), "at least two ascending finite multiples [-], the first 1")
    return arr


def valve_limit(
    wrist: Wrist,
    q: ArrayLike,
    *,
    payload: float = 0.0,
    hydraulics: HydraulicParameters | None = None,
    controller: PIDController | None = None,
    factors: ArrayLike = VALVE_FACTORS,
) -> ValveLimit:
    """Do the servo valves limit this wrist's loop at pose q, and what valve bandwidth would not?

    See the module notes for the criterion. Zero-lapped valves are analysed with their null
    centred in the edge rounding (:func:`centred_null`).

    Args:
        wrist: The wrist (``wristdyn.load()``).
        q: Joint angles (α, β, γ) [rad], inside the joint limits.
        payload: Mass at the tool point P [kg], >= 0.
        hydraulics: Circuit parameters (default :func:`~wristdyn.hydraulics.default_hydraulics`).
        controller: The PIDController whose gains are scaled (None: the default gains at 1 kHz).
        factors: Valve-bandwidth multiples to scan [-], ascending from 1; the last one is the
            "much faster" comparison.

    Returns:
        The :class:`ValveLimit`.

    Raises:
        UsageError: For a controller that is not a three-axis PIDController, or bad arguments
            (as :func:`wristdyn.linearize`).
        ParameterError: For bad factors.
    """
    if hydraulics is not None and not isinstance(hydraulics, HydraulicParameters):
        raise ArgumentTypeError("hydraulics", hydraulics, "HydraulicParameters or None")
    pid = checked_controller(controller)
    mult = _factors(factors)
    base = centred_null(hydraulics if hydraulics is not None else default_hydraulics())
    rows = []
    for factor in mult:
        model = linearize(wrist, q, payload=payload, hydraulics=with_valve_bandwidth(base, float(factor)))
        rows.append([achievable(model, pid, axis) for axis in range(3)])
    table = np.array(rows)  # (n, 3, 3): scale, bandwidth, binding crossover
    bandwidth = table[:, :, 1]
    limited = bandwidth[-1] > (1.0 + GROWTH) * bandwidth[0]
    shipped = np.array([getattr(v, "bandwidth", math.nan) for v in base.valves])
    sufficient = np.empty(3)
    beyond = []
    faster = PIDController(None, gains=pid.gains, sample_rate=FAST_FACTOR * pid.sample_rate)
    for axis in range(3):
        ok = [k for k in range(len(mult)) if bandwidth[-1, axis] <= (1.0 + GROWTH) * bandwidth[k, axis]]
        sufficient[axis] = shipped[axis] * mult[ok[0]] if ok else math.nan
        sampled_faster = achievable(model, faster, axis)[1]  # model: the fastest valves'
        beyond.append("sampling" if sampled_faster > (1.0 + GROWTH) * bandwidth[-1, axis] else "hydraulics")
    limit = ["valve" if limited[axis] else beyond[axis] for axis in range(3)]
    return ValveLimit(
        valve_bandwidth=shipped,
        factors=mult,
        gain_scale=table[:, :, 0].copy(),
        bandwidth=bandwidth.copy(),
        limited=limited,
        sufficient_bandwidth=sufficient,
        limit=(limit[0], limit[1], limit[2]),
        beyond=(beyond[0], beyond[1], beyond[2]),
    )


__all__ = ["ValveLimit", "achievable", "centred_null", "scaled_controller", "valve_limit", "with_valve_bandwidth"]

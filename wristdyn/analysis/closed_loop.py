"""The discrete closed loop of a linear wrist model under the built-in PID: margins and bandwidth.

:meth:`wristdyn.analysis.linearize.LinearModel.closed_loop` builds a :class:`ClosedLoopModel`:
the plant ẋ = A·x + B·u discretised exactly by zero-order hold at the controller's period T
(the matrix exponential of the augmented [[A, B], [0, 0]]·T), in series with
:meth:`~wristdyn.control.controller.PIDController.update`'s discrete law, with the timing of
:func:`wristdyn.sim.simulate`'s loop: at each instant t_k = k·T the joint angles q_k are read
(ideal sensors), the command u_k is computed from them **in the same instant** (no one-sample
delay) and held over [t_k, t_k + T). Per axis, in deviations from the equilibrium::

    e_k    = r_k − q_k
    rate_k = a·rate_{k−1} + (1 − a)·(q_k − q_{k−1})/T,    a = exp(−2π·f_d·T)
    I_k    = I_{k−1} + e_k·T
    u_k    = kp·e_k + ki·I_k − kd·rate_k

The closed loop's state is z_k = (x(t_k) (19), I_{k−1} (3), rate_{k−1} (3), q_{k−1} (3)), its
inputs the three angle references r (``alpha_ref``, ``beta_ref``, ``gamma_ref`` [rad]) and the
tool-force deviation (3,) [N] (held over each period like the command), its outputs
:class:`~wristdyn.analysis.linearize.LinearModel`'s: z_{k+1} = A·z_k + B·w_k, y_k = C·z_k + D·w_k.

What the linear model leaves out: the command's saturation (±output_limit) and with it the
anti-windup (conditional integration acts only in saturation), the spool's travel limits,
encoder quantisation, noise and hold (the loop is that of ideal sensors), and the first update
after a reset (Δt = 0: no integration, no rate update; a reference that moves from t = T on sees
exactly this law). The model feedforward (``feedforward=True``) is left out: at rest it is 0 for
any reference position (a closed critically-centred valve holds any load), so it enters only
through the reference's rate and acceleration, which are not inputs of this model; the loop's
margins and its r → q response are those of the feedback alone.

Margins are read from the loop transfer L_i(e^{jωT}) of one axis broken at its command (the
other two loops closed): the frequency grid is logarithmic from :data:`F_LOW` to the Nyquist
frequency 1/(2T), each crossing refined by Brent's method.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike
from scipy.linalg import expm, schur, solve_triangular
from scipy.optimize import brentq

from ..control.controller import PIDController
from ..errors import ParameterError, UsageError, real_array

if TYPE_CHECKING:
    from .linearize import LinearModel

REFERENCE_NAMES = ("alpha_ref", "beta_ref", "gamma_ref")
"""The closed loop's first three inputs: the joint-angle references [rad]."""
CLOSED_LOOP_INPUT_NAMES = (*REFERENCE_NAMES, "f_tool_x", "f_tool_y", "f_tool_z")
CLOSED_LOOP_INPUT_UNITS = ("rad", "rad", "rad", "N", "N", "N")
CONTROLLER_STATE_NAMES = (
    *(f"integral_{a}" for a in ("alpha", "beta", "gamma")),
    *(f"rate_{a}" for a in ("alpha", "beta", "gamma")),
    *(f"previous_{a}" for a in ("alpha", "beta", "gamma")),
)
CONTROLLER_STATE_UNITS = ("rad.s",) * 3 + ("rad/s",) * 3 + ("rad",) * 3
F_LOW = 1e-2
"""The lowest frequency of the margin and bandwidth searches [Hz]; also the bandwidth's reference gain."""
GRID_POINTS = 1200
"""Points of the logarithmic frequency grid of the margin and bandwidth searches [-]."""
BANDWIDTH_DROP_DB = -3.0
"""The bandwidth's gain drop from the low-frequency gain [dB] (python-control's ``dbdrop``)."""


@dataclass(frozen=True)
class StabilityMargins:
    """Gain and phase margins per axis (pitch, swing, roll) of the loop broken at that axis's command.

    L_i is the loop transfer (:meth:`ClosedLoopModel.loop_response`), so the loop is
    1 + L_i = 0 at the edge of stability. Over (0, Nyquist], of all crossings the one with the
    smallest margin is reported (python-control's ``stability_margins`` convention).

    Attributes:
        gain_margin_db: −20·log10|L_i| at a phase crossover (∠L_i = −180° mod 360°) [dB]; inf if
            the phase never crosses −180°. Negative: the loop is unstable at that crossing's side.
        phase_margin_deg: 180° + ∠L_i at a gain crossover (|L_i| = 1), wrapped to (−180°, 180°]
            [deg]; inf if |L_i| never crosses 1.
        gain_crossover_hz: Frequency of the reported phase margin's crossing (|L_i| = 1) [Hz]; nan if none.
        phase_crossover_hz: Frequency of the reported gain margin's crossing (∠L_i = −180°) [Hz]; nan if none.
    """

    gain_margin_db: np.ndarray
    phase_margin_deg: np.ndarray
    gain_crossover_hz: np.ndarray
    phase_crossover_hz: np.ndarray

    def meets(self, gain_margin_db: float = 6.0, phase_margin_deg: float = 45.0) -> np.ndarray:
        """Per axis: both margins at least the given ones (3,) bool.

        Args:
            gain_margin_db: The least gain margin [dB].
            phase_margin_deg: The least phase margin [deg].
        """
        return (self.gain_margin_db >= gain_margin_db) & (self.phase_margin_deg >= phase_margin_deg)


def checked_controller(controller: Any) -> PIDController:
    """The controller of a closed loop, checked once for closed_loop, valve_limit and linear_maps.

    Args:
        controller: None (the default ``PIDController(None)``) or a three-axis PIDController.

    Raises:
        UsageError: For anything else.
    """
    if controller is None:
        return PIDController(None)
    if not isinstance(controller, PIDController) or len(controller.gains) != 3:
        raise UsageError("controller", controller, "a PIDController of three axes (pitch, swing, roll) or None")
    return controller


def _zoh(a_mat: np.ndarray, b_mat: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """The exact zero-order-hold discretisation (A_d, B_d) of ẋ = A·x + B·u at period dt [s]."""
    n, m = b_mat.shape
    augmented = np.zeros((n + m, n + m))
    augmented[:n, :n] = a_mat
    augmented[:n, n:] = b_mat
    phi = expm(augmented * dt)
    return phi[:n, :n], phi[:n, n:]


@dataclass(frozen=True)
class _Loop:
    """The interconnection's blocks: z⁺ = A0·z + Bu·u_p + Bw·w, u_c = Kz·z + Kr·r, y = Cy·z + Du·u_p + Dw·w."""

    a0: np.ndarray
    bu: np.ndarray
    bw: np.ndarray
    kz: np.ndarray
    kr: np.ndarray
    cy: np.ndarray
    du: np.ndarray
    dw: np.ndarray


def _interconnection(model: LinearModel, controller: PIDController) -> tuple[_Loop, float]:
    """The plant's ZOH discretisation beside the PID's discrete law, not yet connected; and T [s]."""
    dt = 1.0 / controller.sample_rate
    n = model.A.shape[0]
    ad, bd = _zoh(model.A, model.B, dt)
    cq = model.C[0:3]
    gains = controller.gains
    kp = np.array([g.kp for g in gains])
    ki = np.array([g.ki for g in gains])
    kd = np.array([g.kd for g in gains])
    a = np.exp(-2.0 * math.pi * np.array([g.derivative_filter for g in gains]) * dt)
    nz = n + 9
    ii, ir, iq = slice(n, n + 3), slice(n + 3, n + 6), slice(n + 6, n + 9)
    a0 = np.zeros((nz, nz))
    a0[:n, :n] = ad
    a0[ii, :n] = -dt * cq
    a0[ii, ii] = np.eye(3)
    a0[ir, :n] = ((1.0 - a) / dt)[:, None] * cq
    a0[ir, ir] = np.diag(a)
    a0[ir, iq] = -np.diag((1.0 - a) / dt)
    a0[iq, :n] = cq
    bu = np.zeros((nz, 3))
    bu[:n] = bd[:, 0:3]
    bw = np.zeros((nz, 6))
    bw[:n, 3:6] = bd[:, 3:6]
    bw[ii, 0:3] = dt * np.eye(3)
    kz = np.zeros((3, nz))
    kz[:, :n] = -(kp + ki * dt + kd * (1.0 - a) / dt)[:, None] * cq
    kz[:, ii] = np.diag(ki)
    kz[:, ir] = -np.diag(kd * a)
    kz[:, iq] = np.diag(kd * (1.0 - a) / dt)
    kr = np.diag(kp + ki * dt)
    cy = np.zeros((model.C.shape[0], nz))
    cy[:, :n] = model.C
    dw = np.zeros((model.D.shape[0], 6))
    dw[:, 3:6] = model.D[:, 3:6]
    loop = _Loop(a0, bu, bw, kz, kr, cy, model.D[:, 0:3].copy(), dw)
    return loop, dt


def _frequencies(f: ArrayLike, nyquist: float) -> np.ndarray:
    """Frequencies f [Hz] checked: real, 1-D, in (0, nyquist]."""
    freqs = np.atleast_1d(real_array("f", f, f"frequencies [Hz] in (0, {nyquist:g}] (the Nyquist frequency)"))
    if freqs.ndim != 1 or not (np.all(np.isfinite(freqs)) and np.all(freqs > 0.0) and np.all(freqs <= nyquist)):
        raise ParameterError("f", freqs.tolist(), f"1-D frequencies [Hz] in (0, {nyquist:g}] (the Nyquist frequency)")
    return freqs


class _Transfer:
    """C·(z·I − A)⁻¹·B + D evaluated through the complex Schur form A = Q·T·Qᴴ (backward stable, O(n²) per z)."""

    def __init__(self, a_mat: np.ndarray, b_mat: np.ndarray, c_mat: np.ndarray, d_mat: np.ndarray) -> None:
        t_mat, q_mat = schur(a_mat, output="complex")
        self._t = t_mat
        self._w = q_mat.conj().T @ b_mat
        self._c = c_mat @ q_mat
        self._d = d_mat

    def __call__(self, z: np.ndarray) -> np.ndarray:
        """The transfer at the points z (N,): complex (n_out, n_in, N)."""
        t_mat, n = self._t, self._t.shape[0]
        x = np.empty((n, self._w.shape[1], len(z)), dtype=complex)
        for i in range(n - 1, -1, -1):  # back substitution of (z·I − T)·X = Qᴴ·B, all z at once
            acc = self._w[i][:, None] + np.einsum("j,jmk->mk", t_mat[i, i + 1 :], x[i + 1 :])
            x[i] = acc / (z - t_mat[i, i])
        return np.einsum("oj,jmk->omk", self._c, x) + self._d[:, :, None]

    def at(self, f: float, dt: float) -> complex:
        """The (0, 0) element at one frequency f [Hz] for the period dt [s] (one triangular solve)."""
        z = np.exp(2j * np.pi * f * dt)
        shifted = -self._t
        shifted[np.diag_indices_from(shifted)] += z
        x = solve_triangular(shifted, self._w[:, 0], check_finite=False)
        return complex(self._c[0] @ x + self._d[0, 0])


@dataclass(frozen=True)
class ClosedLoopModel:
    """z_{k+1} = A·z_k + B·w_k, y_k = C·z_k + D·w_k: the sampled wrist under the PID (see the module notes).

    Attributes:
        A: State matrix (28, 28) [-]: the plant's 19 states at t_k, then the PID's integrals
            I_{k−1} [rad.s], filtered rates rate_{k−1} [rad/s] and previous angles q_{k−1} [rad].
        B: Input matrix (28, 6): inputs the references ``alpha_ref``, ``beta_ref``, ``gamma_ref``
            [rad] and the tool force ``f_tool_x`` … ``f_tool_z`` [N] (deviations, held over a period).
        C: Output matrix (16, 28): :class:`~wristdyn.analysis.linearize.LinearModel`'s outputs.
        D: Feedthrough (16, 6).
        dt: The sample period T [s] (1/the controller's sample rate).
        plant: The continuous model that was closed.
        controller: The PID whose discrete law closes it.
        state_names: The 28 states' names; ``input_names``, ``output_names`` likewise.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    dt: float
    plant: LinearModel
    controller: PIDController
    _loop: _Loop
    state_names: tuple[str, ...]
    input_names: tuple[str, ...] = CLOSED_LOOP_INPUT_NAMES
    input_units: tuple[str, ...] = CLOSED_LOOP_INPUT_UNITS

    @property
    def output_names(self) -> tuple[str, ...]:
        """The outputs' names (the plant's)."""
        return self.plant.output_names

    @property
    def nyquist(self) -> float:
        """The Nyquist frequency 1/(2T) [Hz]."""
        return 0.5 / self.dt

    def poles(self) -> np.ndarray:
        """The eigenvalues of A (z-plane) [-], sorted by |z| then angle."""
        poles = np.linalg.eigvals(self.A)
        return poles[np.lexsort((np.angle(poles), np.abs(poles)))]

    def is_stable(self) -> bool:
        """Asymptotic stability: every pole strictly inside the unit circle."""
        return bool(np.max(np.abs(self.poles())) < 1.0)

    def frequency_response(self, f: ArrayLike) -> np.ndarray:
        """The transfer matrix C·(z·I − A)⁻¹·B + D on the unit circle, z = exp(j·2π·f·T).

        Args:
            f: Frequencies [Hz] in (0, Nyquist] (scalar or 1-D).

        Returns:
            Complex (n_outputs, n_inputs, len(f)) in the outputs' units per input unit.

        Raises:
            ArgumentTypeError: If f is not real numbers.
            ParameterError: If a frequency is not in (0, 1/(2T)].
        """
        freqs = _frequencies(f, self.nyquist)
        return _Transfer(self.A, self.B, self.C, self.D)(np.exp(2j * np.pi * freqs * self.dt))

    def loop_state_space(self, axis: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(A, B, C, D) of L, one axis's loop broken at its command (:meth:`loop_response`), period :attr:`dt`.

        Input: the command the plant receives on that axis [-]; output: minus the PID's command
        there [-]; the other two loops closed, references zero.

        Args:
            axis: 0 (pitch, α), 1 (swing, β) or 2 (roll, γ).

        Raises:
            UsageError: If axis is not 0, 1 or 2.
        """
        if not (isinstance(axis, int | np.integer) and not isinstance(axis, bool) and 0 <= axis <= 2):
            raise UsageError("axis", axis, "0 (pitch), 1 (swing) or 2 (roll)")
        i = int(axis)
        lp = self._loop
        keep = np.eye(3)
        keep[i, i] = 0.0
        return lp.a0 + lp.bu @ keep @ lp.kz, lp.bu[:, i : i + 1].copy(), -lp.kz[i : i + 1], np.zeros((1, 1))

    def loop_response(self, f: ArrayLike, axis: int) -> np.ndarray:
        """The loop transfer L(e^{j2πfT}) of one axis, broken at its command, the other two loops closed.

        L = −(the PID's command on that axis)/(the command the plant receives there), references
        zero, so that the closed loop is critically stable at 1 + L = 0 (the PI and the actuator's
        integration give |L| → ∞, ∠L → −180° at low frequency).

        Args:
            f: Frequencies [Hz] in (0, Nyquist].
            axis: 0 (pitch, α), 1 (swing, β) or 2 (roll, γ).

        Returns:
            Complex (len(f),) [-].

        Raises:
            UsageError: If axis is not 0, 1 or 2.
            ParameterError: If a frequency is not in (0, 1/(2T)].
        """
        transfer = _Transfer(*self.loop_state_space(axis))
        freqs = _frequencies(f, self.nyquist)
        return transfer(np.exp(2j * np.pi * freqs * self.dt))[0, 0]

    def _grid(self) -> np.ndarray:
        """The search grid [Hz]: logarithmic from F_LOW to just below Nyquist."""
        return np.geomspace(F_LOW, self.nyquist * (1.0 - 1e-6), GRID_POINTS)

    def _axis_margins(self, axis: int) -> tuple[float, float, float, float]:
        """(gain margin [dB], phase margin [deg], gain crossover [Hz], phase crossover [Hz]) of one axis."""
        grid = self._grid()
        transfer = _Transfer(*self.loop_state_space(axis))
        response = transfer(np.exp(2j * np.pi * grid * self.dt))[0, 0]

        def loop(f: float) -> complex:
            return transfer.at(f, self.dt)

        gm, f_pc = math.inf, math.nan
        crossings = [
            brentq(lambda f: loop(f).imag, grid[k], grid[k + 1], xtol=1e-12, rtol=1e-12)
            for k in np.flatnonzero(np.diff(np.sign(response.imag)) != 0)
            if response.real[k] + response.real[k + 1] < 0.0
        ]
        end = loop(self.nyquist)
        if end.real < 0.0:  # L(−1) is real: a phase crossover at Nyquist itself
            crossings.append(self.nyquist)
        for fc in crossings:
            margin = -20.0 * math.log10(abs(loop(fc)))
            if abs(margin) < abs(gm):
                gm, f_pc = margin, fc
        pm, f_gc = math.inf, math.nan
        magnitude = np.abs(response) - 1.0
        for k in np.flatnonzero(np.diff(np.sign(magnitude)) != 0):
            fc = brentq(lambda f: abs(loop(f)) - 1.0, grid[k], grid[k + 1], xtol=1e-12, rtol=1e-12)
            margin = 180.0 + math.degrees(np.angle(loop(fc)))
            margin = margin - 360.0 if margin > 180.0 else margin
            if abs(margin) < abs(pm):
                pm, f_gc = margin, fc
        return gm, pm, f_gc, f_pc

    def margins(self) -> StabilityMargins:
        """The gain and phase margins per axis (see :class:`StabilityMargins` for the conventions)."""
        rows = np.array([self._axis_margins(axis) for axis in range(3)])
        return StabilityMargins(
            gain_margin_db=rows[:, 0].copy(),
            phase_margin_deg=rows[:, 1].copy(),
            gain_crossover_hz=rows[:, 2].copy(),
            phase_crossover_hz=rows[:, 3].copy(),
        )

    def summary(self) -> str:
        """One line: stability, then per axis the bandwidth [Hz], gain margin [dB] and phase margin [deg]."""
        m = self.margins()
        rate = self.controller.sample_rate
        head = f"closed loop, PID at {rate:g} Hz: " + (
            "stable" if self.is_stable() else f"UNSTABLE (largest |z| = {np.max(np.abs(self.poles())):.4f})"
        )
        axes = "; ".join(
            f"{name} {bw:.1f} Hz, {gm:.1f} dB, {pm:.0f} deg"
            for name, bw, gm, pm in zip(
                ("pitch", "swing", "roll"), self.bandwidth(), m.gain_margin_db, m.phase_margin_deg, strict=True
            )
        )
        return f"{head}; bandwidth, gain margin, phase margin per axis: {axes}"

    def _drop(self, transfer: _Transfer, level: float, low: float, high: float) -> float:
        """The frequency in [low, high] [Hz] where |transfer| = level (the bandwidth's root)."""
        return float(brentq(lambda f: abs(transfer.at(f, self.dt)) - level, low, high, xtol=1e-12))

    def bandwidth(self) -> np.ndarray:
        """The closed-loop bandwidth per axis (3,) [Hz]: where |r_i → q_i| first falls 3 dB below its gain at F_LOW.

        inf if it stays above that level up to Nyquist; nan for an axis of an unstable loop
        (:meth:`is_stable`) or whose gain at F_LOW is 0.
        """
        if not self.is_stable():
            return np.full(3, math.nan)
        grid = self._grid()
        z_grid = np.exp(2j * np.pi * grid * self.dt)
        out = np.full(3, math.inf)
        for axis in range(3):
            i = slice(axis, axis + 1)
            transfer = _Transfer(self.A, self.B[:, i], self.C[i], self.D[i, i])
            level = abs(transfer.at(F_LOW, self.dt)) * 10.0 ** (BANDWIDTH_DROP_DB / 20.0)
            if level == 0.0:
                out[axis] = math.nan
                continue
            below = np.flatnonzero(np.abs(transfer(z_grid)[0, 0]) < level)
            if below.size:
                k = int(below[0])
                out[axis] = (
                    grid[0]
                    if k == 0
                    else brentq(
                        lambda f, t=transfer, v=level: abs(t.at(f, self.dt)) - v, grid[k - 1], grid[k], xtol=1e-12
                    )
                )
        return out


def closed_loop(model: LinearModel, controller: PIDController | None = None) -> ClosedLoopModel:
    """The discrete closed loop of a linear model under a PIDController (see the module notes).

    Args:
        model: The continuous linear model (:func:`wristdyn.linearize`).
        controller: A three-axis :class:`~wristdyn.control.controller.PIDController`, or None for
            the default ``PIDController(None)`` (default gains, 1 kHz). Its gains and sample rate
            are used; its feedforward is not (module notes).

    Returns:
        The :class:`ClosedLoopModel`.

    Raises:
        UsageError: If controller is anything else.
    """
    pid = checked_controller(controller)
    lp, dt = _interconnection(model, pid)
    a_mat = lp.a0 + lp.bu @ lp.kz
    b_mat = lp.bw.copy()
    b_mat[:, 0:3] += lp.bu @ lp.kr
    c_mat = lp.cy + lp.du @ lp.kz
    d_mat = lp.dw.copy()
    d_mat[:, 0:3] += lp.du @ lp.kr
    return ClosedLoopModel(
        A=a_mat,
        B=b_mat,
        C=c_mat,
        D=d_mat,
        dt=dt,
        plant=model,
        controller=pid,
        _loop=lp,
        state_names=(*model.state_names, *CONTROLLER_STATE_NAMES),
    )


__all__ = ["ClosedLoopModel", "StabilityMargins", "checked_controller", "closed_loop"]

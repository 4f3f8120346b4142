"""Linear models of the wrist about a static equilibrium: ``wristdyn.linearize``.

The model is the plant's Jacobian (:func:`wristdyn.sim.jacobian.plant_jacobian`: analytic
hydraulics, Pinocchio's derivatives for the mechanics) at the static equilibrium that
:func:`wristdyn.simulate` starts from (:func:`wristdyn.sim.simulation.equilibrium_state`), in
deviations from it: ẋ = A·x + B·u, y = C·x + D·u with

* x: the core state (s, ṡ, z_S and the chambers' z = ln(p − p_v), spools u, spool rates u̇),
* u: the three valve commands [-] (beside the equilibrium's ``u0``), then a tool force
  (3,) [N] at P in Σ0's axes (beside the constant ``f_tool``, if any),
* y: the joint angles ``alpha``, ``beta``, ``gamma`` [rad], the strokes x1, x2 [m] and θm [rad],
  the supply and chamber pressures [Pa] (the state holds z, so their rows carry
  ∂p/∂z = p − p_v), and the actuators' net forces F (pitch, swing [N], roll [N.m]: hydraulic
  force less seal friction and end-stop force, what drives the mechanics).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..control.controller import PIDController
from ..errors import ArgumentTypeError, InputShapeError, MissingDependencyError, ParameterError, real_array, real_number
from ..hydraulics import default_hydraulics
from ..hydraulics.circuit_jacobian import hydraulic_jacobian
from ..hydraulics.system import HydraulicParameters
from ..model.wrist import Wrist
from ..sim.jacobian import plant_jacobian, tool_input_jacobian, tree_coordinates
from ..sim.plant import Plant
from ..sim.simulation import equilibrium_state
from ..state import (
    ALL_STATE_NAMES,
    IX_PS,
    IX_U,
    N_CORE,
    N_STATE,
    PRESSURE_NAMES,
    PUMP_STATE_NAME,
    SPOOL_NAMES,
    STATE_UNITS,
)
from .closed_loop import ClosedLoopModel, closed_loop

CONTROL_HINT = "pip install 'wristdyn[control]' (or pip install control)"
"""How to install python-control, which :meth:`LinearModel.to_control` needs."""

INPUT_NAMES = (*SPOOL_NAMES, "f_tool_x", "f_tool_y", "f_tool_z")
INPUT_UNITS = ("1", "1", "1", "N", "N", "N")
OUTPUT_NAMES = (
    "alpha",
    "beta",
    "gamma",
    "x1",
    "x2",
    "theta_m",
    *(f"p_{name}" for name in PRESSURE_NAMES),
    "pitch_force",
    "swing_force",
    "roll_torque",
)
OUTPUT_UNITS = ("rad", "rad", "rad", "m", "m", "rad", *("Pa",) * len(PRESSURE_NAMES), "N", "N", "N.m")


@dataclass(frozen=True)
class LinearModel:
    """ẋ = A·x + B·u, y = C·x + D·u: the wrist linearised about a static equilibrium, in deviations from it.

    At a zero-lapped valve's null (lap = 0) the land law has a corner: the flow of each
    land grows as u²/(2·rounding) over the rounding width and no single flow gain exists.
    The Jacobian takes the land law's one-sided slope there, which is 0: the model's valve
    inputs then move the spools but no flow, and only the null leakage (the land leakage
    conductance) couples the chambers to supply and tank. Such a model is right for the
    closed-valve dynamics and blind to the valve; linearise an underlapped valve (lap < 0)
    or about a non-zero spool position for a flow gain. With seal friction the regularised
    Coulomb–Stribeck law (F_c + (F_s − F_c)·e^(−(v/v_s)²))·tanh(v/v_ε) + b·v linearises at
    rest into a viscous damper of slope F_s/v_ε + b — stiff (the default seal: 220 N over
    1 mm/s, 2.2e5 N.s/m against b = 1500 N.s/m): the model then shows the axis overdamped
    (real poles in place of the sealed-chamber modes), right only for motions whose speed
    stays well inside ±v_ε; a larger motion slides through the law's saturation, and a
    real seal would stick there instead. :func:`wristdyn.hydraulics.default_hydraulics` ``.lossless()`` removes
    friction and leakage for a model of the hydraulic stiffness alone.

    Attributes:
        A: State matrix (19, 19) [1/s and the states' units].
        B: Input matrix (19, 6).
        C: Output matrix (19, 19).
        D: Feedthrough (19, 6).
        x0: The equilibrium core state (19,) (:data:`state_names`' units).
        u0: The equilibrium valve commands (3,) [-] (the first three inputs' operating point).
        q: The pose [rad] of the equilibrium.
        state_names: Names of the 19 states; ``state_units`` their units. With a load-sensing
            pump (:class:`~wristdyn.hydraulics.LoadSensingSupply`) a 20th state, its displacement
            ``pump_displacement`` [-], follows them (A, B, C, x0 one larger).
        input_names: ``u_pitch``, ``u_swing``, ``u_roll``, ``f_tool_x``, ``f_tool_y``, ``f_tool_z``;
            ``input_units`` their units.
        output_names: ``alpha``, ``beta``, ``gamma``, ``x1``, ``x2``, ``theta_m``, the seven
            pressures ``p_supply`` … ``p_motor_b``, ``pitch_force``, ``swing_force``,
            ``roll_torque``; ``output_units`` their units.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    x0: np.ndarray
    u0: np.ndarray
    q: np.ndarray
    state_names: tuple[str, ...]
    state_units: tuple[str, ...]
    input_names: tuple[str, ...] = INPUT_NAMES
    input_units: tuple[str, ...] = INPUT_UNITS
    output_names: tuple[str, ...] = OUTPUT_NAMES
    output_units: tuple[str, ...] = OUTPUT_UNITS

    def poles(self) -> np.ndarray:
        """The eigenvalues of A [1/s], sorted by frequency |Im| then real part."""
        poles = np.linalg.eigvals(self.A)
        return poles[np.lexsort((poles.real, np.abs(poles.imag)))]

    def real_poles(self, rtol: float = 1e-9) -> np.ndarray:
        """The real eigenvalues of A [1/s], ascending: those with |Im p| <= rtol·max(1, |p|).

        Args:
            rtol: The imaginary part, relative to max(1, |p|), below which a pole counts as real [-].
        """
        poles = self.poles()
        return np.sort(poles[np.abs(poles.imag) <= rtol * np.maximum(1.0, np.abs(poles))].real)

    def oscillatory_poles(self) -> tuple[np.ndarray, np.ndarray]:
        """Natural frequencies [Hz] and damping ratios [-] of the complex pole pairs (Im > 0), by frequency."""
        poles = self.poles()
        upper = poles[poles.imag > 0.0]
        upper = upper[np.argsort(np.abs(upper))]
        omega = np.abs(upper)
        return omega / (2.0 * np.pi), -upper.real / omega

    def frequency_response(self, f: ArrayLike) -> np.ndarray:
        """The transfer matrix C·(j·2π·f·I − A)⁻¹·B + D at frequencies f [Hz].

        Args:
            f: Frequencies [Hz], finite and > 0 (scalar or 1-D).

        Returns:
            Complex (n_outputs, n_inputs, len(f)) in the outputs' units per input unit.

        Raises:
            ArgumentTypeError: If f is not real numbers.
            ParameterError: If a frequency is not finite and > 0.
        """
        freqs = np.atleast_1d(real_array("f", f, "frequencies [Hz], finite and > 0"))
        if freqs.ndim != 1 or not (np.all(np.isfinite(freqs)) and np.all(freqs > 0.0)):
            raise ParameterError("f", freqs.tolist(), "1-D frequencies [Hz], finite and > 0")
        n = self.A.shape[0]
        out = np.empty((self.C.shape[0], self.B.shape[1], len(freqs)), dtype=complex)
        for k, fk in enumerate(freqs):
            out[:, :, k] = self.C @ np.linalg.solve(2j * np.pi * fk * np.eye(n) - self.A, self.B) + self.D
        return out

    def closed_loop(self, controller: PIDController | None = None) -> ClosedLoopModel:
        """The discrete closed loop under the built-in PID, sampled with zero-order hold (see :mod:`.closed_loop`).

        Args:
            controller: A three-axis :class:`~wristdyn.control.controller.PIDController` (its gains
                and sample rate), or None for the default one (default gains, 1 kHz).

        Returns:
            The :class:`~wristdyn.analysis.closed_loop.ClosedLoopModel`: ``margins()``, ``bandwidth()``, …

        Raises:
            UsageError: If controller is neither None nor a three-axis PIDController.
        """
        return closed_loop(self, controller)

    def to_control(self) -> Any:
        """The model as a python-control ``StateSpace`` with its state, input and output names.

        Raises:
            MissingDependencyError: If python-control is not installed.
        """
        try:
            import control
        except ImportError as exc:
            raise MissingDependencyError("control", "python-control is not installed", CONTROL_HINT) from exc
        return control.ss(
            self.A,
            self.B,
            self.C,
            self.D,
            states=list(self.state_names),
            inputs=list(self.input_names),
            outputs=list(self.output_names),
        )


def _check_arguments(
    wrist: Any, q: Any, payload: Any, hydraulics: Any, f_tool: Any
) -> tuple[np.ndarray, float, HydraulicParameters, np.ndarray | None]:
    """The boundary checks of :func:`linearize` (types and values of every argument)."""
    if not isinstance(wrist, Wrist):
        raise ArgumentTypeError("wrist", wrist, "a Wrist (wristdyn.load())")
    pose = wrist.check_configuration(q, strict=True)
    mass = real_number("payload", payload, "finite and >= 0 [kg]", lower=0.0)
    if hydraulics is not None and not isinstance(hydraulics, HydraulicParameters):
        raise ArgumentTypeError("hydraulics", hydraulics, "HydraulicParameters or None")
    hyd = hydraulics if hydraulics is not None else default_hydraulics()
    load = None
    if f_tool is not None:
        if callable(f_tool):
            raise ArgumentTypeError("f_tool", f_tool, "a constant force (3,) [N] or wrench (6,) about an equilibrium")
        load = real_array("f_tool", f_tool, "a force (3,) [N] or wrench (6,) [N, N.m] at P in Σ0's axes")
        if load.shape not in ((3,), (6,)):
            raise InputShapeError("f_tool", load.shape, "(3,) or (6,)")
        if not np.all(np.isfinite(load)):
            raise ParameterError("f_tool", load.tolist(), "finite [N, N.m]")
        load = load.copy()
    return pose, mass, hyd, load


def _outputs(plant: Plant, x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(C, D) of the outputs in the core state and the six inputs at (x, u)."""
    n_out = len(OUTPUT_NAMES)
    c_mat = np.zeros((n_out, N_CORE + (len(x) - N_STATE)))  # + ε with a load-sensing pump
    d_mat = np.zeros((n_out, len(INPUT_NAMES)))
    _, big_s, _, _ = tree_coordinates(plant, x[0:3])
    c_mat[0:3, 0:3] = big_s[0:3, 0:3]  # dq/ds: the linkages' ratios, 1 for the roll
    c_mat[3:6, 0:3] = np.eye(3)
    n_p = IX_U - IX_PS
    c_mat[6 : 6 + n_p, IX_PS:IX_U] = np.diag(plant.pressures(x) - plant.vapour_pressure)
    jx, ju = hydraulic_jacobian(plant.circuit, np.ascontiguousarray(x, dtype=float), u)
    c_mat[6 + n_p :, :N_CORE] = jx[N_CORE : N_CORE + 3]
    d_mat[6 + n_p :, 0:3] = ju[N_CORE : N_CORE + 3]
    return c_mat, d_mat


def linearize(
    wrist: Wrist,
    q: ArrayLike,
    *,
    payload: float = 0.0,
    hydraulics: HydraulicParameters | None = None,
    f_tool: ArrayLike | None = None,
) -> LinearModel:
    """The wrist linearised about its static equilibrium at pose q (the state simulate starts from).

    See :class:`LinearModel` for the states, inputs and outputs, and for what the model does at a
    zero-lapped valve's null and with seal friction at rest.

    Args:
        wrist: The wrist (``wristdyn.load()``), with its cylinder bodies or without.
        q: Joint angles (α, β, γ) [rad], inside the joint limits.
        payload: Mass at the tool point P [kg], >= 0.
        hydraulics: Circuit parameters (default :func:`~wristdyn.hydraulics.default_hydraulics`).
        f_tool: A constant force (3,) [N] or wrench (6,) [N, N.m] at P in Σ0's axes held during
            the equilibrium (the model's tool-force inputs are deviations from it).

    Returns:
        The :class:`LinearModel`.

    Raises:
        ArgumentTypeError, InputShapeError, NonFiniteError, JointLimitError, ParameterError: For
            bad arguments.
        SimulationError: If the supply cannot hold the static load or no equilibrium is found.

    Example:
        >>> import numpy as np, wristdyn
        >>> model = wristdyn.linearize(wristdyn.load(), np.zeros(3), payload=10.0)
        >>> model.A.shape, model.B.shape, model.output_names[:3]
        ((19, 19), (19, 6), ('alpha', 'beta', 'gamma'))
    """
    pose, mass, hyd, load = _check_arguments(wrist, q, payload, hydraulics, f_tool)
    plant_wrist = wrist.with_payload(mass) if mass > 0.0 else wrist
    plant = Plant(plant_wrist, hyd, None if load is None else (lambda t: load))
    x_full, u0 = equilibrium_state(plant, wrist.actuator_from_joint(pose))
    a_mat, b_valves = plant_jacobian(plant, 0.0, x_full, u0)
    extra = len(x_full) - N_STATE  # 1 with a load-sensing pump: its displacement after the core
    b_mat = np.zeros((N_CORE + extra, len(INPUT_NAMES)))
    b_mat[:, 0:3] = b_valves
    b_mat[3:6, 3:6] = tool_input_jacobian(plant, x_full[0:3])
    c_mat, d_mat = _outputs(plant, x_full, u0)
    return LinearModel(
        A=a_mat,
        B=b_mat,
        C=c_mat,
        D=d_mat,
        x0=np.concatenate([x_full[:N_CORE], x_full[N_STATE:]]),
        u0=np.asarray(u0, dtype=float).copy(),
        q=pose.copy(),
        state_names=tuple(ALL_STATE_NAMES[:N_CORE]) + (PUMP_STATE_NAME,) * extra,
        state_units=tuple(STATE_UNITS[:N_CORE]) + ("1",) * extra,
    )


__all__ = ["LinearModel", "linearize"]

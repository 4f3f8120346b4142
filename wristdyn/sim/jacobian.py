"""The plant's Jacobian: ∂f/∂x and ∂f/∂u of :meth:`wristdyn.sim.plant.Plant.rhs` on the core state.

The core state is :mod:`wristdyn.state`'s first N_CORE = 19 entries (s, ṡ, z_S, the chambers'
z, u, u̇); the quadratures (energies, volumes) are left out, as a linear model needs none.

* The hydraulic rows (z, u, u̇) and the actuator forces' partials are
  :func:`wristdyn.hydraulics.circuit_jacobian.hydraulic_jacobian`'s (analytic, law by law).
* The mechanics' rows, s̈ = M_s⁻¹·(F + F_ext − b_s), are :func:`mechanics_jacobian`'s:
  Pinocchio's RNEA derivatives on the tree (cylinder bodies and payload included) in its own
  coordinates y, chained through the linkage. With v = S(s)·ṡ and a = S(s)·s̈ + a_bias(s, ṡ),
  a_bias,i = y_i''·ṡ_j² (each tree coordinate y_i depends on one actuator coordinate j), the
  residual R(s, ṡ, s̈) = Sᵀ·(τ(y, v, a) + B·v − Jᵀ·w) − F vanishes on the motion, so
  ∂s̈/∂(s, ṡ) = −M_s⁻¹·∂R/∂(s, ṡ) at fixed s̈ and ∂s̈/∂F = M_s⁻¹. dy/ds is S in tangent
  space; ∂S/∂s and ∂a_bias/∂s take the linkage's second and third derivatives
  (:meth:`wristdyn.linkage.triangle.TriangleLinkage.third_derivatives`). B is the joint
  damping; w the tool load f_tool(t), held constant (its partial in the configuration is
  from Pinocchio's frame-Jacobian time variation along each tangent direction).
* The forces' partials chain into s̈: ∂s̈/∂x += M_s⁻¹·∂F/∂x, ∂s̈/∂u = M_s⁻¹·∂F/∂u.

With a load-sensing pump (:class:`wristdyn.hydraulics.LoadSensingSupply`) the linear state is the
core state and the pump's displacement ε after it (N_CORE + 1 entries): its row and column are
:func:`wristdyn.hydraulics.circuit_jacobian.pump_jacobian`'s.

A plant on a moving base, with held axes or with a disturbance d(t) is refused: the first two
change the mechanics' form, and d(t) is an input, not a function of the state (leave it out).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..errors import InputShapeError, UsageError
from ..hydraulics.circuit import circuit
from ..hydraulics.circuit_jacobian import hydraulic_jacobian, pump_jacobian
from ..hydraulics.layout import has_load_sensing
from ..state import N_CORE, N_OUTPUTS, N_STATE, O_FORCE
from .plant import Plant

N_ACTUATORS = 3
"""Actuator coordinates of the wrist (x1, x2, θm)."""


def _check_plant(plant: Plant) -> None:
    """Refuse what the Jacobian does not cover (a moving base, held axes, a disturbance)."""
    if plant.base_motion is not None:
        raise UsageError("plant", "a plant on a moving base", "a plant on a fixed base for its Jacobian")
    if plant.held_axes:
        raise UsageError("plant", f"held_axes={plant.held_axes}", "no held axes for its Jacobian")
    if plant.disturbance is not None:
        raise UsageError("plant", "a plant with a disturbance d(t)", "no disturbance for its Jacobian (an input)")


def tree_coordinates(plant: Plant, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The tree's configuration and the linkage's derivatives at actuator coordinates s.

    Args:
        plant: The plant (with or without cylinder bodies).
        s: Actuator coordinates (3,) [m, m, rad].

    Returns:
        (y (nq,), S = dy/ds (nv, 3) in tangent space, y'' (nv,), y''' (nv,)): y_i'' and y_i''' are
        the second and third derivatives of tree coordinate i in the one actuator coordinate
        ``plant.column_of_velocity[i]`` it depends on [rad/m^2, rad/m^3] (0 for the rods and the roll). Fresh arrays.
    """
    y, big_s, second = (a.copy() for a in plant.coordinates(np.asarray(s, dtype=float)))
    third = np.zeros(plant.model.nv)
    cb = plant.wrist.cylinder_bodies
    for k in (0, 1):
        angle3, chi3 = plant.linkages[k].third_derivatives(float(s[k]))
        third[k] = angle3
        if cb is not None:
            joint = cb.joints[k]
            third[plant.model.joints[joint.barrel_joint].idx_v] = joint.sign * chi3
    return y, big_s, second, third


def _tool_load(plant: Plant, t: float) -> np.ndarray | None:
    """The tool load w (3,) [N] or (6,) [N, N.m] at t, or None."""
    if plant.f_tool is None:
        return None
    return np.asarray(plant.f_tool(t), dtype=float)


def _tool_terms(plant: Plant, y: np.ndarray, w: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """(Jᵀ·w (nv,), ∂(Jᵀ·w)/∂y (nv, nv) in tangent space) of the tool load, J in Σ0's axes at P."""
    nv = plant.model.nv
    if w is None:
        return np.zeros(nv), np.zeros((nv, nv))
    model, data, frame = plant.model, plant.data, plant.tool_frame
    world = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    rows = slice(0, w.shape[0])
    jac = pin.computeFrameJacobian(model, data, y, frame, world)
    d_tau = np.zeros((nv, nv))
    direction = np.zeros(nv)
    for j in range(nv):
        direction[:] = 0.0
        direction[j] = 1.0
        pin.computeJointJacobiansTimeVariation(model, data, y, direction)
        pin.updateFramePlacements(model, data)
        d_jac = pin.getFrameJacobianTimeVariation(model, data, frame, world)
        d_tau[:, j] = d_jac[rows].T @ w
    return jac[rows].T @ w, d_tau


def mechanics_jacobian(
    plant: Plant, t: float, x: np.ndarray, force: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """s̈ and its partials in s, ṡ and the actuator forces F at a state, analytic from Pinocchio.

    Args:
        plant: The plant (fixed base, no held axes, no disturbance).
        t: Time [s] (where f_tool is evaluated; it is then held constant).
        x: State (at least s, ṡ: 6 entries) [m, m, rad, m/s, m/s, rad/s].
        force: Actuator forces F (3,) [N, N, N.m] (the circuit's).

    Returns:
        (s̈ (3,), ∂s̈/∂s (3, 3), ∂s̈/∂ṡ (3, 3), ∂s̈/∂F = M_s⁻¹ (3, 3)) in SI units.

    Raises:
        UsageError: For a plant on a moving base, with held axes or a disturbance.
    """
    _check_plant(plant)
    s = np.asarray(x[0:3], dtype=float)
    sd = np.asarray(x[3:6], dtype=float)
    model, data, col = plant.model, plant.data, plant.column_of_velocity
    nv = model.nv
    y, big_s, second, third = tree_coordinates(plant, s)
    m_s, b_s, f_ext, _ = plant.mechanics(t, s, sd)
    sdd = np.linalg.solve(m_s, np.asarray(force, dtype=float) + f_ext - b_s)
    v = big_s @ sd
    a = big_s @ sdd + second * sd[col] * sd[col]
    dtau_dq, dtau_dv, mass = (np.array(m) for m in pin.computeRNEADerivatives(model, data, y, v, a))
    mass = np.triu(mass) + np.triu(mass, 1).T
    tau = pin.rnea(model, data, y, v, a)
    damping = np.zeros(nv)
    damping[:3] = plant.damping
    tool, d_tool = _tool_terms(plant, y, _tool_load(plant, t))
    g = tau + damping * v - tool
    owner = np.zeros((nv, N_ACTUATORS))  # owner[i, j] = 1 if tree coordinate i depends on s_j
    owner[np.arange(nv), col] = 1.0
    dv_ds = owner * (second * sd[col])[:, None]
    da_ds = owner * (second * sdd[col] + third * sd[col] * sd[col])[:, None]
    da_dsd = owner * (2.0 * second * sd[col])[:, None]
    dv_total = dtau_dv + np.diag(damping)
    d_r_ds = np.diag(owner.T @ (second * g)) + big_s.T @ ((dtau_dq - d_tool) @ big_s + dv_total @ dv_ds + mass @ da_ds)
    d_r_dsd = big_s.T @ (dv_total @ big_s + mass @ da_dsd)
    m_inv = np.linalg.inv(m_s)
    return sdd, -m_inv @ d_r_ds, -m_inv @ d_r_dsd, m_inv


def tool_input_jacobian(plant: Plant, s: np.ndarray) -> np.ndarray:
    """∂s̈/∂w (3, 3) [1/kg, 1/kg, 1/(kg.m^2)·m] of a tool force w (3,) [N] at P in Σ0's axes.

    Args:
        plant: The plant (fixed base, no held axes, no disturbance).
        s: Actuator coordinates (3,) [m, m, rad].
    """
    _check_plant(plant)
    y, big_s, _, _ = tree_coordinates(plant, np.asarray(s, dtype=float))
    m_s, _, _, _ = plant.mechanics(0.0, np.asarray(s, dtype=float), np.zeros(3))
    jac = pin.computeFrameJacobian(plant.model, plant.data, y, plant.tool_frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    return np.linalg.solve(m_s, big_s.T @ jac[:3].T)


def full_state(plant: Plant, x: np.ndarray) -> np.ndarray:
    """The full state (zero quadratures) of a linear state: the core, and with a load-sensing pump ε after it.

    Args:
        plant: The plant.
        x: The core state (N_CORE,), with a load-sensing pump the core and ε (N_CORE + 1,), or the
            full state (N_STATE,), with a load-sensing pump (N_STATE + 1,).

    Raises:
        InputShapeError: If x has none of these shapes.
    """
    xc = np.asarray(x, dtype=float)
    if not has_load_sensing(plant.circuit):
        if xc.ndim != 1 or xc.shape[0] not in (N_CORE, N_STATE):
            raise InputShapeError("x", xc.shape, f"({N_CORE},) or ({N_STATE},)")
        full = np.zeros(N_STATE)
        full[: xc.shape[0]] = xc
        return full
    if xc.ndim != 1 or xc.shape[0] not in (N_CORE + 1, N_STATE + 1):
        raise InputShapeError("x", xc.shape, f"({N_CORE + 1},) or ({N_STATE + 1},) with a load-sensing pump")
    if xc.shape[0] == N_STATE + 1:
        return xc.copy()
    full = np.zeros(N_STATE + 1)
    full[:N_CORE] = xc[:N_CORE]
    full[N_STATE] = xc[N_CORE]
    return full


def plant_jacobian(plant: Plant, t: float, x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """∂f/∂x (N_CORE, N_CORE) and ∂f/∂u (N_CORE, 3) of :meth:`Plant.rhs` on the core state.

    Rows and columns in :data:`wristdyn.state.ALL_STATE_NAMES`' order (its first N_CORE = 19
    entries: s, ṡ, z_S and the chambers' z = ln(p − p_v), u, u̇); u the three valve commands.
    With a load-sensing pump the pump's displacement ε is row and column N_CORE: (N_CORE + 1)².

    Args:
        plant: The plant (fixed base, no held axes, no disturbance; f_tool is held at its value at t).
        t: Time [s].
        x: State: the linear state or the full state (:func:`full_state`).
        u: Valve commands (3,) [-].

    Returns:
        (A, B) in the state's and commands' units.

    Raises:
        UsageError: For a plant on a moving base, with held axes or a disturbance.
        InputShapeError: If x or u has the wrong shape.
    """
    _check_plant(plant)
    full = full_state(plant, x)
    jx, ju = hydraulic_jacobian(plant.circuit, full, u)
    force = _forces(plant, full, u)
    _, d_s, d_sd, m_inv = mechanics_jacobian(plant, t, full, force)
    size = N_CORE + 1 if has_load_sensing(plant.circuit) else N_CORE
    a_mat = np.zeros((size, size))
    b_mat = np.zeros((size, 3))
    a_mat[:N_CORE, :N_CORE] = jx[:N_CORE]
    b_mat[:N_CORE] = ju[:N_CORE]
    a_mat[0:3, 3:6] = np.eye(3)
    a_mat[3:6, :N_CORE] = m_inv @ jx[N_CORE : N_CORE + 3]
    a_mat[3:6, 0:3] += d_s
    a_mat[3:6, 3:6] += d_sd
    b_mat[3:6] = m_inv @ ju[N_CORE : N_CORE + 3]
    if size > N_CORE:  # ε's row and its column (only the supply depends on it; the forces do not)
        row, column = np.zeros(N_CORE + 1), np.zeros(N_CORE)
        pump_jacobian(plant.circuit, 0, full, row, column)
        a_mat[N_CORE] = row
        a_mat[:N_CORE, N_CORE] = column
    return a_mat, b_mat


def _forces(plant: Plant, full: np.ndarray, u: np.ndarray) -> np.ndarray:
    """The circuit's actuator forces (3,) [N, N, N.m] at the full state under commands u."""
    dx = np.zeros(full.shape[0])
    out = np.zeros(N_OUTPUTS)
    circuit(plant.circuit, 0, full, np.ascontiguousarray(u, dtype=float), dx, out, False)
    return out[O_FORCE : O_FORCE + 3].copy()

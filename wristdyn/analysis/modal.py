"""Linear analysis: hydraulic natural frequencies and the valve-bandwidth design rule.

With the valves closed, each actuator is a mass on oil springs. For a cylinder at
stroke x the hydraulic stiffness in stroke space is (Merritt; Jelali & Kroll eq. 5.5)::

    k_h = β_A·A_A² / V_A(x) + β_B·A_B² / V_B(x)

and for the motor k_h = β·D_m²·(1/V_A + 1/V_B). Together with the gravity stiffness
∂G_s/∂s they act on the actuator-space mass matrix M_s (cylinder bodies and payload
included), whose off-diagonal terms couple the axes; the natural frequencies are
the generalized eigenvalues of (K, M_s), each assigned to the axis that dominates
its mode shape.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg

from ..errors import (
    ArgumentTypeError,
    InputShapeError,
    ParameterError,
    UnstablePoseError,
    boolean,
    real_array,
    real_number,
)
from ..hydraulics.system import HydraulicParameters, default_hydraulics
from ..hydraulics.valve import ServoValve
from ..model.wrist import ArrayLike, Wrist

VALVE_BANDWIDTH_RULE = 3.0
"""Design rule: valve bandwidth ≥ this × the load's hydraulic natural frequency."""


@dataclass(frozen=True)
class ModalAnalysis:
    """Hydraulic modes of the wrist at one pose.

    Attributes:
        frequencies: Natural frequency per axis (pitch, swing, roll) [Hz].
        mode_shapes: Columns are the modes in actuator space, ordered like frequencies.
        stiffness: Actuator-space stiffness K (3, 3) [N/m, N.m/rad].
        mass_matrix: M_s (3, 3) [kg, kg.m^2].
        valve_bandwidth_ratio: Valve bandwidth / natural frequency per axis [-]
            (NaN for a solenoid valve).
    """

    frequencies: np.ndarray
    mode_shapes: np.ndarray
    stiffness: np.ndarray
    mass_matrix: np.ndarray
    valve_bandwidth_ratio: np.ndarray

    @property
    def meets_bandwidth_rule(self) -> np.ndarray:
        """Per axis: valve bandwidth ≥ 3 × natural frequency."""
        return self.valve_bandwidth_ratio >= VALVE_BANDWIDTH_RULE


def _pressures(pressures: ArrayLike) -> np.ndarray:
    """Validated chamber pressures (6,) [Pa]: real, finite, > 0 (absolute)."""
    p = real_array("pressures", pressures, "shape (6,) absolute pressures [Pa]")
    if p.shape != (6,):
        raise InputShapeError("pressures", p.shape, "(6,): pitch A, B, swing A, B, motor A, B")
    if not (np.all(np.isfinite(p)) and np.all(p > 0.0)):
        raise ParameterError("pressures", p.tolist(), "finite absolute pressures > 0 [Pa]")
    return p


def _check_arguments(
    wrist: Any, hydraulics: Any, payload: Any, pressures: Any, gravity_stiffness: Any
) -> tuple[HydraulicParameters, float, np.ndarray | None]:
    """The boundary checks of :func:`modal_analysis` (types and values of every argument)."""
    if not isinstance(wrist, Wrist):
        raise ArgumentTypeError("wrist", wrist, "a Wrist (wristdyn.load())")
    if hydraulics is not None and not isinstance(hydraulics, HydraulicParameters):
        raise ArgumentTypeError("hydraulics", hydraulics, "HydraulicParameters or None")
    mass = real_number("payload", payload, "finite and >= 0 [kg]", lower=0.0)
    boolean("gravity_stiffness", gravity_stiffness)
    hyd = hydraulics if hydraulics is not None else default_hydraulics()
    return hyd, mass, None if pressures is None else _pressures(pressures)


def hydraulic_stiffness(
    wrist: Wrist, s: np.ndarray, hydraulics: HydraulicParameters, pressures: ArrayLike | None = None
) -> np.ndarray:
    """Diagonal hydraulic stiffness of the sealed actuators (3,) [N/m, N/m, N.m/rad].

    Args:
        wrist: The wrist.
        s: Actuator coordinates [m, m, rad].
        hydraulics: Circuit parameters.
        pressures: Chamber pressures (pitch A, B, swing A, B, motor A, B) [Pa] for
            the pressure-dependent bulk modulus; default the mean of supply and tank.

    Raises:
        ArgumentTypeError: If wrist or hydraulics have the wrong type.
        InputShapeError, NonFiniteError, StrokeRangeError: If s is not valid actuator coordinates.
        ParameterError: If pressures are not finite and > 0.
    """
    if not isinstance(wrist, Wrist):
        raise ArgumentTypeError("wrist", wrist, "a Wrist (wristdyn.load())")
    if not isinstance(hydraulics, HydraulicParameters):
        raise ArgumentTypeError("hydraulics", hydraulics, "HydraulicParameters")
    s = wrist.check_actuator(s)
    fluid = hydraulics.fluid
    p_mid = 0.5 * (hydraulics.supply.compensator_pressure + hydraulics.supply.tank_pressure)
    p = np.full(6, p_mid) if pressures is None else _pressures(pressures)
    k = np.zeros(3)
    for i, cyl in enumerate(hydraulics.cylinders):
        stroke = (wrist.linkage.pitch, wrist.linkage.swing)[i].stroke_max
        v_a, v_b = cyl.chamber_volumes(float(s[i]), stroke)
        beta_a = fluid.effective_bulk_modulus(float(p[2 * i]), cyl.wall_bulk_modulus)
        beta_b = fluid.effective_bulk_modulus(float(p[2 * i + 1]), cyl.wall_bulk_modulus)
        k[i] = beta_a * cyl.area_a**2 / v_a + beta_b * cyl.area_b**2 / v_b
    mot = hydraulics.roll_motor
    beta_a = fluid.effective_bulk_modulus(float(p[4]), mot.wall_bulk_modulus)
    beta_b = fluid.effective_bulk_modulus(float(p[5]), mot.wall_bulk_modulus)
    k[2] = mot.displacement**2 * (beta_a / mot.chamber_volume_a + beta_b / mot.chamber_volume_b)
    return k


def modal_analysis(
    wrist: Wrist,
    q: ArrayLike,
    hydraulics: HydraulicParameters | None = None,
    *,
    payload: float = 0.0,
    pressures: ArrayLike | None = None,
    gravity_stiffness: bool = True,
) -> ModalAnalysis:
    """Hydraulic natural frequencies and mode shapes at a pose.

    Args:
        wrist: The wrist.
        q: Joint angles (α, β, γ) [rad] within the limits.
        hydraulics: Circuit parameters (default :func:`default_hydraulics`).
        payload: Mass at the tool point [kg].
        pressures: Chamber pressures for the bulk modulus [Pa] (see :func:`hydraulic_stiffness`).
        gravity_stiffness: Add ∂G_s/∂s (central differences) to the stiffness.

    Returns:
        The modal analysis.

    Raises:
        ArgumentTypeError: If an argument has the wrong type.
        ParameterError: If payload or pressures are not physical.
        InputShapeError, NonFiniteError, JointLimitError: If q is not a pose within the limits.
        UnstablePoseError: If the pose is statically unstable.
    """
    hyd, payload, pressures = _check_arguments(wrist, hydraulics, payload, pressures, gravity_stiffness)
    q_checked = wrist.check_configuration(q, strict=True)
    plant_wrist = wrist.with_payload(payload) if payload > 0.0 else wrist
    s = plant_wrist.actuator_from_joint(q_checked)
    m_s, _, _ = plant_wrist.actuator_dynamics(s, np.zeros(3), cylinder_inertia=plant_wrist.cylinder_bodies is not None)
    k = np.diag(hydraulic_stiffness(plant_wrist, s, hyd, pressures))
    if gravity_stiffness:
        h = 1e-6
        for j in range(3):
            sp, sm = s.copy(), s.copy()
            sp[j] += h
            sm[j] -= h
            if j < 2:
                lo, hi = (plant_wrist.linkage.pitch, plant_wrist.linkage.swing)[j].stroke_range
                sp[j], sm[j] = min(sp[j], hi), max(sm[j], lo)
            gp = plant_wrist.actuator_dynamics(sp, np.zeros(3), plant_wrist.cylinder_bodies is not None)[2]
            gm = plant_wrist.actuator_dynamics(sm, np.zeros(3), plant_wrist.cylinder_bodies is not None)[2]
            k[:, j] += (gp - gm) / (sp[j] - sm[j])
        k = 0.5 * (k + k.T)
    eigvals, vecs = scipy.linalg.eigh(k, m_s)
    if np.any(eigvals <= 0.0):
        raise UnstablePoseError(q_checked.tolist(), float(eigvals.min()))
    freqs = np.sqrt(eigvals) / (2.0 * math.pi)
    # Assign each mode to the axis with the largest kinetic-energy share.
    shares = np.abs(vecs * (m_s @ vecs))
    order = [-1, -1, -1]
    for mode in np.argsort(-shares.max(axis=0)):
        for axis in np.argsort(-shares[:, mode]):
            if order[axis] == -1:
                order[axis] = int(mode)
                break
    frequencies = freqs[order]
    ratios = np.array(
        [
            v.bandwidth / f if isinstance(v, ServoValve) else math.nan
            for v, f in zip(hyd.valves, frequencies, strict=True)
        ]
    )
    return ModalAnalysis(frequencies, vecs[:, order], k, m_s, ratios)


def natural_frequencies(
    wrist: Wrist, q: ArrayLike, hydraulics: HydraulicParameters | None = None, *, payload: float = 0.0
) -> np.ndarray:
    """Each axis's hydraulic natural frequency (pitch, swing, roll) [Hz] at pose q.

    Args:
        wrist: The wrist.
        q: Joint angles (α, β, γ) [rad].
        hydraulics: Circuit parameters (default :func:`default_hydraulics`).
        payload: Mass at the tool point [kg], >= 0.

    Raises:
        The errors of :func:`modal_analysis`.
    """
    return modal_analysis(wrist, q, hydraulics, payload=payload).frequencies

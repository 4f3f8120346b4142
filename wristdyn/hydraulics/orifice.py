"""Orifice flow and the smooth functions the hydraulic elements share.

The turbulent orifice law Q = K·sign(Δp)·√|Δp| has infinite slope at Δp = 0, which
makes a valve-controlled chamber infinitely stiff there. :func:`orifice_flow`
regularises it as Q = K·Δp / (Δp² + Δp_t²)^(1/4): odd, C^∞, slope K/√Δp_t at
zero, always below the turbulent law and within 1 % of it for |Δp| ≥ 5·Δp_t.
"""

from __future__ import annotations

TURBULENT_MATCH_RATIO = 5.0
"""|Δp| ≥ this × Δp_t keeps the regularised flow within 1 % of the turbulent law."""


def orifice_flow(dp: float, conductance: float, dp_transition: float) -> float:
    """Regularised turbulent orifice flow [m^3/s].

    Args:
        dp: Pressure drop across the orifice [Pa] (signed).
        conductance: K = Q_N / √Δp_N of the open orifice [m^3/(s.Pa^0.5)].
        dp_transition: Δp_t of the laminar-turbulent regularisation [Pa], > 0.
    """
    return conductance * dp / (dp * dp + dp_transition * dp_transition) ** 0.25


def orifice_flow_derivative(dp: float, conductance: float, dp_transition: float) -> float:
    """dQ/dΔp of :func:`orifice_flow` [m^3/(s.Pa)]: K·(Δp²/2 + Δp_t²)/(Δp² + Δp_t²)^(5/4)."""
    s = dp * dp + dp_transition * dp_transition
    return conductance * (0.5 * dp * dp + dp_transition * dp_transition) / s**1.25


def smooth_ramp(z: float, width: float) -> float:
    """C¹ ramp: 0 for z ≤ 0, z²/(2·width) on (0, width), z − width/2 beyond.

    Args:
        z: Argument.
        width: Rounding width, > 0.
    """
    if z <= 0.0:
        return 0.0
    if z < width:
        return 0.5 * z * z / width
    return z - 0.5 * width


def smooth_ramp_derivative(z: float, width: float) -> float:
    """Derivative of :func:`smooth_ramp`."""
    if z <= 0.0:
        return 0.0
    if z < width:
        return z / width
    return 1.0


def smooth_unit_saturation(z: float, width: float) -> float:
    """C¹ saturation of z onto [0, 1] (two :func:`smooth_ramp` corners)."""
    return smooth_ramp(z, width) - smooth_ramp(z - 1.0, width)

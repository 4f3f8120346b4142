"""Orifice flow and the smooth functions the hydraulic elements share.

The turbulent orifice law Q = K·sign(Δp)·√|Δp| has infinite slope at Δp = 0, which
makes a valve-controlled chamber infinitely stiff there. :func:`orifice_flow`
regularises it as Q = K·Δp / (Δp² + Δp_t²)^(1/4): odd, C^∞, slope K/√Δp_t at
zero, always below the turbulent law and within 1 % of it for |Δp| ≥ 5·Δp_t.

The functions are the scalar laws of :mod:`.laws` (compiled, shared with both
simulation engines), re-exported here.
"""

from __future__ import annotations

from .laws import orifice_flow, orifice_flow_derivative, smooth_ramp, smooth_ramp_derivative, smooth_unit_saturation

__all__ = [
    "TURBULENT_MATCH_RATIO",
    "orifice_flow",
    "orifice_flow_derivative",
    "smooth_ramp",
    "smooth_ramp_derivative",
    "smooth_unit_saturation",
]

TURBULENT_MATCH_RATIO = 5.0
"""|Δp| ≥ this × Δp_t keeps the regularised flow within 1 % of the turbulent law."""

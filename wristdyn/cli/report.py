"""A plain-text model report: masses, limits, geometry, M and G at a few poses."""

from __future__ import annotations

import math

import numpy as np

from ..model.paper import compare_with_paper
from ..model.wrist import Wrist

REPORT_POSES_DEG = ((0.0, 0.0, 0.0), (20.0, -15.0, 45.0), (-35.0, 30.0, 90.0), (35.0, -30.0, -120.0))
"""Poses (α, β, γ) [deg] shown in the report: neutral, mid-range and two corners."""


def _matrix(m: np.ndarray, indent: str) -> str:
    return "\n".join(indent + "  ".join(f"{v:+11.5e}" for v in row) for row in np.atleast_2d(m))


def model_report(wrist: Wrist) -> str:
    """Describe a wrist: links, limits, paper symbols, M and G at a few poses.

    Args:
        wrist: The wrist to describe.

    Returns:
        The report as text.
    """
    model, geo = wrist.model, wrist.geometry
    lines = [f"wristdyn model report — {wrist.urdf_path}", ""]
    lines.append("links (moving):")
    for j in range(1, model.njoints):
        inertia = model.inertias[j]
        lines.append(f"  {model.names[j]:<6} mass {inertia.mass:7.3f} kg   com {np.round(inertia.lever, 4).tolist()} m")
    lines.append(f"  total moving mass {wrist.total_mass:.3f} kg; roll armature {model.armature[2]:.3g} kg.m^2")
    g = wrist.gravity_vector
    lines.append(f"gravity in Σ0: {g.tolist()} m/s^2")
    lines.append("joint limits:")
    lines.append(f"  pitch alpha [{math.degrees(geo.alpha_min):.1f}, {math.degrees(geo.alpha_max):.1f}] deg")
    lines.append(f"  swing beta  [{math.degrees(geo.beta_min):.1f}, {math.degrees(geo.beta_max):.1f}] deg")
    lines.append("  roll  gamma continuous")
    lines.append("paper symbols [m]:")
    lines.append(
        "  "
        + ", ".join(
            f"{k} = {getattr(geo, k):.4f}" for k in ("l0", "a1", "b1", "c1", "e1", "l1", "a2", "b2", "c2", "e2", "l2")
        )
    )
    for pose in REPORT_POSES_DEG:
        q = np.radians(pose)
        lines.append(f"pose (alpha, beta, gamma) = {pose} deg:")
        lines.append(f"  tool position P = {np.round(wrist.tool_position(q), 5).tolist()} m")
        lines.append("  M(q) [kg.m^2] =")
        lines.append(_matrix(wrist.mass_matrix(q), "    "))
        lines.append("  G(q) [N.m] =")
        lines.append(_matrix(wrist.gravity(q), "    "))
    if np.allclose(g / max(np.linalg.norm(g), 1e-300), (0, 0, 1)):
        lines.append("")
        lines.append(compare_with_paper(wrist).table())
    return "\n".join(lines)

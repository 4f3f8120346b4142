"""The paper's closed-form model, corrected per ERRATA, as an independent check.

Implements eqs. (1), (2) and (6) (with E2, E3) and the reduced Lagrangian of
eqs. (13)–(17) (with E9, E10)::

    K = ½·Ixx1·α̇² + ½·m2·k2²·l0²·(α̇²·cos²β + β̇²) + ½·Iyy2·β̇²
    U = −m2·g·k2·l0·cos α·cos β            (gravity along +z0)

so that M(α, β) = diag(Ixx1 + m2·k2²·l0²·cos²β, Iyy2 + m2·k2²·l0²). The paper
neglects part 2's rotational inertia about its x and z axes, its products of
inertia, any centre of mass off the tool axis, part 1's centre of mass off the
pitch axis, the roll output, the roll armature and the cylinders' own masses.
:func:`compare_with_paper` measures what that costs on a full URDF model.

Only on a body that is not physically realisable (Ixx2 = Izz2 = 0 breaks the
triangle inequality) does the paper's model equal the full one exactly; the tests
build such a model in memory, bypassing the URDF checker, to show it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ModelError, ParameterError
from .wrist import Wrist


def rotation(alpha: float, beta: float) -> np.ndarray:
    """Eq. (1): orientation of the output, R = Rx(α)·Ry(β) (3, 3).

    Args:
        alpha: Pitch angle α [rad].
        beta: Side-swing angle β [rad].
    """
    ca, sa, cb, sb = math.cos(alpha), math.sin(alpha), math.cos(beta), math.sin(beta)
    rx = np.array([[1.0, 0.0, 0.0], [0.0, ca, -sa], [0.0, sa, ca]])
    ry = np.array([[cb, 0.0, sb], [0.0, 1.0, 0.0], [-sb, 0.0, cb]])
    return rx @ ry


def tool_position(l0: float, alpha: np.ndarray | float, beta: np.ndarray | float) -> np.ndarray:
    """Eq. (2) (with E2): P = l0·(sin β, −sin α·cos β, cos α·cos β) [m].

    Args:
        l0: Distance from Σ0's origin to P [m].
        alpha: Pitch angle(s) α [rad], scalar or array.
        beta: Side-swing angle(s) β [rad], broadcast against alpha.

    Returns:
        Array of shape broadcast(alpha, beta).shape + (3,) [m].
    """
    a, b = np.broadcast_arrays(np.asarray(alpha, dtype=float), np.asarray(beta, dtype=float))
    return l0 * np.stack([np.sin(b), -np.sin(a) * np.cos(b), np.cos(a) * np.cos(b)], axis=-1)


def tool_velocity_jacobian(l0: float, alpha: float, beta: float) -> np.ndarray:
    """Eq. (6) (with E3): V_P = J·(α̇, β̇), J of shape (3, 2) [m/rad].

    Args:
        l0: Distance from Σ0's origin to P [m].
        alpha: Pitch angle α [rad].
        beta: Side-swing angle β [rad].
    """
    ca, sa, cb, sb = math.cos(alpha), math.sin(alpha), math.cos(beta), math.sin(beta)
    return l0 * np.array([[0.0, cb], [-ca * cb, sa * sb], [-sa * cb, -ca * sb]])


def angles_from_tool_direction(direction: np.ndarray) -> tuple[float, float]:
    """Inverse of eq. (2): the (α, β) that point the tool axis along ``direction``.

    Args:
        direction: Tool direction in Σ0 (3,), any non-zero length [-].

    Returns:
        (α, β) [rad] with β ∈ [−π/2, π/2].

    Raises:
        ParameterError: If the direction is zero or not finite.
    """
    d = np.asarray(direction, dtype=float)
    norm = float(np.linalg.norm(d)) if d.shape == (3,) else 0.0
    if not (math.isfinite(norm) and norm > 0.0):
        raise ParameterError("direction", d.tolist(), "a finite non-zero 3-vector")
    x, y, z = d / norm
    beta = math.asin(max(-1.0, min(1.0, x)))
    alpha = math.atan2(-y, z)
    return alpha, beta


@dataclass(frozen=True)
class PaperParameters:
    """Lumped parameters of the paper's two-part model (Fig. 5).

    Attributes:
        Ixx1: Moment of inertia of part 1 about the pitch axis [kg.m^2].
        Iyy2: Moment of inertia of part 2 about its own y axis through its centre
            of mass [kg.m^2].
        m2: Mass of part 2 (everything the swing cylinder moves) [kg].
        k2: Part 2's centre of mass lies at k2·l0 along the tool axis [-].
        l0: Distance from Σ0's origin to P [m].
        g: Gravity acceleration along +z0 [m/s^2].
    """

    Ixx1: float
    Iyy2: float
    m2: float
    k2: float
    l0: float
    g: float

    @property
    def swing_inertia(self) -> float:
        """m2·k2²·l0², part 2's point-mass inertia about Σ0's origin [kg.m^2]."""
        return self.m2 * self.k2**2 * self.l0**2

    def mass_matrix(self, alpha: float, beta: float) -> np.ndarray:
        """M(α, β) = diag(Ixx1 + m2·k2²·l0²·cos²β, Iyy2 + m2·k2²·l0²) (2, 2) [kg.m^2].

        Args:
            alpha: Pitch angle α [rad] (M does not depend on it).
            beta: Side-swing angle β [rad].
        """
        k = self.swing_inertia
        return np.diag([self.Ixx1 + k * math.cos(beta) ** 2, self.Iyy2 + k])

    def coriolis_matrix(self, alpha: float, beta: float, alpha_dot: float, beta_dot: float) -> np.ndarray:
        """Christoffel-symbol C(q, q̇) of :meth:`mass_matrix` (2, 2) [N.m.s/rad].

        Args:
            alpha: Pitch angle α [rad].
            beta: Side-swing angle β [rad].
            alpha_dot: α̇ [rad/s].
            beta_dot: β̇ [rad/s].
        """
        h = -self.swing_inertia * math.sin(2.0 * beta)  # dM11/dβ
        return 0.5 * h * np.array([[beta_dot, alpha_dot], [-alpha_dot, 0.0]])

    def gravity(self, alpha: float, beta: float) -> np.ndarray:
        """G = ∂U/∂q with U = −m2·g·k2·l0·cos α·cos β (E10) (2,) [N.m].

        Args:
            alpha: Pitch angle α [rad].
            beta: Side-swing angle β [rad].
        """
        w = self.m2 * self.g * self.k2 * self.l0
        return w * np.array([math.sin(alpha) * math.cos(beta), math.cos(alpha) * math.sin(beta)])

    def kinetic_energy(self, alpha: float, beta: float, alpha_dot: float, beta_dot: float) -> float:
        """Eq. (15) with E9's reading [J]."""
        v = np.array([alpha_dot, beta_dot])
        return 0.5 * float(v @ self.mass_matrix(alpha, beta) @ v)

    def potential_energy(self, alpha: float, beta: float) -> float:
        """Eq. (17) with E10 [J]."""
        return -self.m2 * self.g * self.k2 * self.l0 * math.cos(alpha) * math.cos(beta)


def _is_along_plus_z(g: np.ndarray) -> bool:
    norm = float(np.linalg.norm(g))
    return norm > 0.0 and bool(np.allclose(g / norm, (0.0, 0.0, 1.0), atol=1e-12))


def paper_parameters(wrist: Wrist) -> PaperParameters:
    """Lump a full wrist model into the paper's two parts.

    Part 1 is the pitch link; part 2 is the swing link plus the roll output (at
    γ = 0), everything the side-swing cylinder moves. k2·l0 is the projection of
    part 2's centre of mass on the tool axis; Iyy2 its inertia about its centre of
    mass; Ixx1 part 1's inertia about the pitch axis.

    Args:
        wrist: The wrist, mounted with gravity along +z0 (the paper's case).

    Returns:
        The paper's parameters.

    Raises:
        ModelError: If gravity is not along +z0 (the paper's eq. (17) assumes it).
    """
    model = wrist.model
    g = np.array(model.gravity.linear)
    if not _is_along_plus_z(g):
        raise ModelError("gravity", g.tolist(), "along +z0 (the paper's model assumes it) [m/s^2]")
    part1 = model.inertias[1]
    c1 = part1.lever
    ixx1 = float(part1.inertia[0, 0] + part1.mass * (c1[1] ** 2 + c1[2] ** 2))
    part2 = model.inertias[2] + model.jointPlacements[3].act(model.inertias[3])
    com2 = part2.lever
    return PaperParameters(
        Ixx1=ixx1,
        Iyy2=float(part2.inertia[1, 1]),
        m2=float(part2.mass),
        k2=float(com2[2] / wrist.geometry.l0),
        l0=wrist.geometry.l0,
        g=float(np.linalg.norm(g)),
    )


@dataclass(frozen=True)
class TermDifference:
    """Largest difference of one term between the paper's and the full model.

    Attributes:
        term: E.g. ``"M11"`` or ``"G2"``.
        max_abs: Largest |paper − full| over the grid [kg.m^2] or [N.m].
        max_rel: Largest |paper − full| / scale over the grid [-], where the scale
            is ‖M_full(q)‖₂ at the same pose for M terms and max over the grid of
            ‖G_full‖ for G terms.
        at: (α, β) [rad] where max_rel occurs.
    """

    term: str
    max_abs: float
    max_rel: float
    at: tuple[float, float]


@dataclass(frozen=True)
class PaperComparison:
    """What the paper's reduced model neglects, measured over the workspace.

    Attributes:
        parameters: The lumped paper parameters used.
        terms: Differences in M11, M12, M22, G1, G2.
        roll_coupling: Largest |M13|, |M23|, |M33| [kg.m^2] and |G3| [N.m] of the
            full model (terms the paper has no row for).
        n_poses: Number of grid poses.
    """

    parameters: PaperParameters
    terms: tuple[TermDifference, ...]
    roll_coupling: dict[str, float]
    n_poses: int

    def term(self, name: str) -> TermDifference:
        """The row for one term, e.g. ``"M11"``."""
        for t in self.terms:
            if t.term == name:
                return t
        raise KeyError(name)

    def table(self) -> str:
        """A plain-text table of the comparison."""
        p = self.parameters
        lines = [
            f"paper parameters: Ixx1 = {p.Ixx1:.5g} kg.m^2, Iyy2 = {p.Iyy2:.5g} kg.m^2, m2 = {p.m2:.4g} kg, "
            f"k2 = {p.k2:.4f}, l0 = {p.l0:.4g} m",
            f"paper vs full model over {self.n_poses} poses:",
            f"  {'term':<5} {'max |diff|':>12} {'max rel':>10}   at (alpha, beta) [deg]",
        ]
        for t in self.terms:
            lines.append(
                f"  {t.term:<5} {t.max_abs:12.4e} {t.max_rel:9.3%}   "
                f"({math.degrees(t.at[0]):6.1f}, {math.degrees(t.at[1]):6.1f})"
            )
        lines.append(
            "  full-model terms the paper omits: "
            + ", ".join(f"max|{k}| = {v:.3e}" for k, v in self.roll_coupling.items())
        )
        return "\n".join(lines)


def compare_with_paper(wrist: Wrist, n_alpha: int = 15, n_beta: int = 13, gamma: float = 0.0) -> PaperComparison:
    """Compare the paper's M and G with the full model's over the joint limits.

    Args:
        wrist: The wrist (gravity along +z0).
        n_alpha: Grid points over [alpha_min, alpha_max].
        n_beta: Grid points over [beta_min, beta_max].
        gamma: Roll angle for the full model [rad].

    Returns:
        The per-term differences and the omitted roll coupling.
    """
    params = paper_parameters(wrist)
    geo = wrist.geometry
    alphas = np.linspace(geo.alpha_min, geo.alpha_max, n_alpha)
    betas = np.linspace(geo.beta_min, geo.beta_max, n_beta)
    names = ("M11", "M12", "M22", "G1", "G2")
    rows: list[tuple[float, float, float, float, float]] = []  # abs diffs per pose per term
    m_scale, g_full = [], []
    omitted = {"M13": 0.0, "M23": 0.0, "M33": 0.0, "G3": 0.0}
    poses = [(a, b) for a in alphas for b in betas]
    for a, b in poses:
        q = np.array([a, b, gamma])
        m_full = wrist.mass_matrix(q)
        g = wrist.gravity(q)
        mp, gp = params.mass_matrix(a, b), params.gravity(a, b)
        rows.append(
            (
                abs(mp[0, 0] - m_full[0, 0]),
                abs(mp[0, 1] - m_full[0, 1]),
                abs(mp[1, 1] - m_full[1, 1]),
                abs(gp[0] - g[0]),
                abs(gp[1] - g[1]),
            )
        )
        m_scale.append(float(np.linalg.norm(m_full, 2)))
        g_full.append(float(np.linalg.norm(g)))
        for key, value in (("M13", m_full[0, 2]), ("M23", m_full[1, 2]), ("M33", m_full[2, 2]), ("G3", g[2])):
            omitted[key] = max(omitted[key], abs(float(value)))
    diffs = np.array(rows)
    g_scale = max(max(g_full), np.finfo(float).tiny)
    scales = np.column_stack([m_scale, m_scale, m_scale, np.full(len(poses), g_scale), np.full(len(poses), g_scale)])
    rel = diffs / scales
    terms = []
    for j, name in enumerate(names):
        k = int(np.argmax(rel[:, j]))
        terms.append(TermDifference(name, float(diffs[:, j].max()), float(rel[k, j]), poses[k]))
    return PaperComparison(params, tuple(terms), omitted, len(poses))

"""Inertial and friction identification in actuator space from logged angles and chamber pressures.

The model (:meth:`wristdyn.Wrist.actuator_forces` with the seal and motor friction of
:mod:`wristdyn.hydraulics.laws`) is linear in the rigid bodies' inertial parameters and in
the friction constants::

    F_p = Sᵀ·Y(y, ẏ, ÿ)·π + Sᵀ·(a ⊙ ÿ) + D·B·D·ṡ + Φ(ṡ, p)·θ + F_known

* ``F_p`` (N, 3): the forces the pressures push with, p_A·A_A − p_B·A_B − p_atm·A_rod per
  cylinder [N] and D_m·(p_A − p_B) for the motor [N.m] (:func:`measured_forces`);
* ``Y``: Pinocchio's joint-torque regressor (``computeJointTorqueRegressor``) of the tree the
  simulator runs on (the augmented tree with the cylinders' barrels and rods when the wrist
  has them), at y, ẏ = S·ṡ, ÿ = S·s̈ + Ṡ·ṡ; S the velocity map of
  :class:`~wristdyn.linkage.cylinder_bodies.CylinderBodiesModel` (without cylinder bodies,
  S = diag(D), D = dq/ds); π (10 per body) the bodies' ``toDynamicParameters``;
* a the armature (rotor inertia) and B the joint damping, known;
* Φ·θ the friction: per cylinder F_c·tanh(v/v_ε) + (F_s − F_c)·e^{−(v/v_s)²}·tanh(v/v_ε) + b·v
  (the columns are :func:`~wristdyn.hydraulics.laws.cylinder_friction` itself at unit
  constants; v_ε, v_s and the pressure loading kept from the hydraulics), per motor
  T_c·tanh(ω/ω_ε) + b·ω.

What is fitted (``what``): ``"payload"`` — a point mass m at P + c (c in the tool axes) on
the nominal bodies, a small nonlinear least-squares problem (m, c enter π through the point
mass's second moment; m and c along the roll axis are told apart only by the inertial terms,
gravity seeing m·(l + c_z) alone: expect them correlated); ``"payload_mass"`` — the mass of a
point at P only (what ``simulate(payload=m)`` models), linear; ``"base"`` — every base
parameter of the rigid bodies (the independent columns of the regressor found by QR with
column pivoting; the dependent ones are named in ``unidentifiable``, their coefficients in
``base_combinations``); ``"friction"`` — F_c and b per cylinder, T_c and b of the motor (``friction="stribeck"`` also
F_s; ``"coulomb_viscous"`` keeps the nominal F_s − F_c). Rows are weighted by the force noise
the pressure sensors give (σ_F = σ_p·√(A_A² + A_B²) per cylinder, σ_p·D_m·√2 for the motor,
σ_p = ``pressure_noise``); standard errors are from the residual covariance,
σ̂²·(JᵀJ)⁻¹ with σ̂² = the weighted residual sum of squares / (rows − parameters), times
sample rate / (2·cutoff) when the fit filtered the log: filtered residuals are correlated
over the filter's time scale, one independent sample in that many. On the tests' noisy,
quantised logs they match the scatter of the estimates over noise seeds (payload: scatter
0.036 kg, standard error 0.054 kg); a bias from the angle noise in the regressor (errors in
the variables, +1.3 % on the payload there) is not in them.

Signals: a raw log is low-passed (zero phase, ``cutoff_hz``) for q, q̇, q̈ and the pressures,
and every regressor column is passed through the same filter ("parallel filtering"), the
friction columns evaluated at rates filtered at the higher ``friction_cutoff_hz``: the seals'
friction flips with the rods' fast oscillations (the hydraulic modes, 40-80 Hz on the
default wrist), which the low-passed rates would average away while the pressures keep
their filtered effect (without this, the payload came out 15 % high on a noise-free log).
A row is left out while its actuator moves slower than ``min_speed`` (stick-slip at the
reversals, which no velocity-based friction law follows).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import NamedTuple

import numpy as np
import pinocchio as pin
from scipy import linalg, optimize

from ..errors import ParameterError, UnknownNameError, UsageError
from ..hydraulics import HydraulicParameters, default_hydraulics, laws
from ..hydraulics.cylinder import Cylinder
from ..model.wrist import Wrist
from .log import Log
from .read import derivatives, lowpass, sample_rate, trimmed

WHAT = ("payload", "payload_mass", "base", "friction")
"""What :func:`fit_inertial` fits: at most one of payload, payload_mass, base; and/or friction."""
FRICTION_MODELS = ("coulomb_viscous", "stribeck")
"""Friction models of :func:`fit_inertial`."""
DEFAULT_MIN_SPEED = (0.005, 0.05)
"""Rows slower than (rod [m/s], motor [rad/s]) are left out of the fit (stick-slip near reversals)."""
DEFAULT_PRESSURE_NOISE = 2.0e4
"""σ_p of a pressure transducer [Pa]: 0.08 % of a 250 bar span, a typical industrial one."""
_PARAMETER_NAMES = ("m", "mx", "my", "mz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")
_PARAMETER_UNITS = ("kg", "kg.m", "kg.m", "kg.m", "kg.m^2", "kg.m^2", "kg.m^2", "kg.m^2", "kg.m^2", "kg.m^2")
_CYLINDERS = ("pitch", "swing")


@dataclass(frozen=True)
class Estimate:
    """An identified value.

    Attributes:
        value: The estimate, in ``unit``.
        unit: Its unit (``"kg"``, ``"N.s/m"``, …).
        std_error: Its standard error (same unit), from the residual covariance.
    """

    value: float
    unit: str
    std_error: float


class _Samples(NamedTuple):
    """Per-sample terms of the force model at a log's samples (N samples, p rigid parameters)."""

    t: np.ndarray
    s: np.ndarray
    sd: np.ndarray
    ratio: np.ndarray
    measured: np.ndarray
    rigid: np.ndarray
    known: np.ndarray
    pressures: dict[str, np.ndarray]


class _Terms(NamedTuple):
    """The force model's terms at a log's samples, filtered as the measured forces are (N samples).

    Attributes:
        measured: Forces from the pressures (N, 3). known: armature and joint damping (N, 3).
        rigid: Rigid-body regressor in actuator space (N, 3, p). phi: friction regressor (N, 3, f).
        phi_known: The friction not fitted in the fitted model (N, 3). nominal_friction: The
            hydraulics' friction (N, 3). names: (name, unit) per friction column.
        sd: Actuator rates (N, 3) [m/s, m/s, rad/s] (from the filtered angles).
        notes: How the samples were derived.
        correlation: Samples per independent one [-]: rate / (2·cutoff) after the low-pass, else 1.
    """

    measured: np.ndarray
    known: np.ndarray
    rigid: np.ndarray
    phi: np.ndarray
    phi_known: np.ndarray
    nominal_friction: np.ndarray
    names: list[tuple[str, str]]
    sd: np.ndarray
    notes: tuple[str, ...]
    correlation: float = 1.0


def _terms(
    wrist: Wrist, log: Log, h: HydraulicParameters, friction: str, cutoff_hz: float, friction_cutoff_hz: float
) -> _Terms:
    """Every term of the model at a log's samples.

    A log without accelerations is derived here (:func:`derivatives` at ``cutoff_hz``) and
    every regressor column is filtered by the same zero-phase filter as the pressures
    ("parallel filtering"), then 2 / cutoff_hz is trimmed at each end. The friction columns
    are evaluated at rates filtered at ``friction_cutoff_hz`` before that: the friction's
    sign follows the rods' fast oscillations (the hydraulic modes, tens of Hz), which a
    rate filtered at the low cutoff would average away, while the measured force holds
    their filtered effect. A log that has ``qdd`` is used as it is.
    """
    if log.qd is not None and log.qdd is not None:
        smp = _samples(wrist, log, h)
        phi, phi_known, names = _friction_columns(smp, h, friction)
        return _Terms(
            smp.measured,
            smp.known,
            smp.rigid,
            phi,
            phi_known,
            _nominal_friction(smp, h),
            [(nm, u) for nm, u, _ in names],
            smp.sd,
            log.notes,
        )
    rate = sample_rate(log)
    full = derivatives(log, cutoff_hz, trim=0.0)
    keep = trimmed(full, 2.0 / float(cutoff_hz))
    smp = _samples(wrist, full, h)
    fast_cutoff = min(float(friction_cutoff_hz), 0.45 * rate)
    fast = derivatives(log, fast_cutoff, trim=0.0)
    at_fast = smp._replace(sd=np.asarray(fast.qd) / smp.ratio)
    phi, phi_known, names = _friction_columns(at_fast, h, friction)

    def smooth(a: np.ndarray) -> np.ndarray:
        return lowpass(a, rate, cutoff_hz)[keep]

    note = (
        f"the regressor columns filtered by the same filter (parallel filtering), the friction's at rates "
        f"filtered at {fast_cutoff:g} Hz; {2.0 / float(cutoff_hz):g} s trimmed at each end"
    )
    return _Terms(
        smp.measured[keep],
        smooth(smp.known),
        smooth(smp.rigid),
        smooth(phi),
        smooth(phi_known),
        smooth(_nominal_friction(at_fast, h)),
        [(nm, u) for nm, u, _ in names],
        smp.sd[keep],
        (*full.notes, note),
        max(1.0, rate / (2.0 * float(cutoff_hz))),
    )


def measured_forces(log: Log, hydraulics: HydraulicParameters | None = None) -> np.ndarray:
    """The forces the chamber pressures push with (N, 3): rods [N] and motor [N.m].

    p_A·A_A − p_B·A_B − p_atm·A_rod for each cylinder, D_m·(p_A − p_B) for the motor:
    :attr:`wristdyn.SimResult.actuator_force` before friction and the end stops.

    Args:
        log: A log holding pitch_a, pitch_b, swing_a, swing_b, motor_a, motor_b.
        hydraulics: The circuit (areas, displacement, p_atm; default_hydraulics()).

    Raises:
        UsageError: If a chamber pressure is not in the log.
    """
    h = default_hydraulics() if hydraulics is None else hydraulics
    need = ("pitch_a", "pitch_b", "swing_a", "swing_b", "motor_a", "motor_b")
    missing = [n for n in need if n not in log.pressures]
    if missing:
        raise UsageError("log.pressures", sorted(log.pressures), f"the chamber pressures {', '.join(missing)} too")
    p = log.pressures
    p_atm = h.fluid.atmospheric_pressure
    out = np.empty((len(log), 3))
    for k, (name, cyl) in enumerate(zip(_CYLINDERS, h.cylinders, strict=True)):
        out[:, k] = p[f"{name}_a"] * cyl.area_a - p[f"{name}_b"] * cyl.area_b - p_atm * cyl.rod_area
    out[:, 2] = h.roll_motor.displacement * (p["motor_a"] - p["motor_b"])
    return out


def _tree(wrist: Wrist) -> pin.Model:
    cb = wrist.cylinder_bodies
    return cb.model if cb is not None else wrist.model


def _body_names(wrist: Wrist) -> tuple[str, ...]:
    model = _tree(wrist)
    return tuple(str(model.names[j]) for j in range(1, model.njoints))


def _samples(wrist: Wrist, log: Log, hydraulics: HydraulicParameters) -> _Samples:
    """The regressor, the known forces and the measured forces at every sample of a derived log."""
    if log.qd is None or log.qdd is None:  # pragma: no cover - the callers derive first
        raise UsageError("log", "no qd/qdd", "a log with rates and accelerations (identify.derivatives)")
    model = _tree(wrist)
    data = model.createData()
    cb = wrist.cylinder_bodies
    n = len(log)
    p = 10 * (model.njoints - 1)
    rigid = np.empty((n, 3, p))
    known = np.empty((n, 3))
    s_all = np.empty((n, 3))
    sd_all = np.empty((n, 3))
    ratio = np.empty((n, 3))
    armature = np.asarray(model.armature, dtype=float)
    for i in range(n):
        q, qd, qdd = log.q[i], log.qd[i], log.qdd[i]
        s = wrist.actuator_from_joint(q, clip=True)
        d, dd = wrist.actuator_ratio(s)
        sd = qd / d
        sdd = (qdd - dd * sd * sd) / d
        if cb is not None:
            y, big_s, second = cb.coordinates_unchecked(s)
            cols = cb.column_of_velocity
            v = big_s @ sd
            a = big_s @ sdd + second * sd[cols] * sd[cols]
        else:
            y, big_s = wrist.pinocchio_configuration(q), np.diag(d)
            v, a = qd, qdd
        regressor = pin.computeJointTorqueRegressor(model, data, y, v, a)
        rigid[i] = big_s.T @ regressor
        known[i] = big_s.T @ (armature * a) + d * wrist.joint_damping * d * sd
        s_all[i], sd_all[i], ratio[i] = s, sd, d
    return _Samples(log.t, s_all, sd_all, ratio, measured_forces(log, hydraulics), rigid, known, log.pressures)


def _friction_columns(
    smp: _Samples, hydraulics: HydraulicParameters, model: str
) -> tuple[np.ndarray, np.ndarray, list[tuple[str, str, int]]]:
    """Friction regressor (N, 3, f), its known part (N, 3) and (name, unit, actuator) per column."""
    n = smp.s.shape[0]
    cols: list[np.ndarray] = []
    names: list[tuple[str, str, int]] = []
    known = np.zeros((n, 3))
    for k, (name, cyl) in enumerate(zip(_CYLINDERS, hydraulics.cylinders, strict=True)):
        seal = cyl.seal_friction
        pa, pb = smp.pressures[f"{name}_a"], smp.pressures[f"{name}_b"]

        rate = smp.sd[:, k]
        kinetic = _seal_law(
            rate, pa, pb, cyl, seal._replace(coulomb=1.0, static=0.0, viscous=0.0, pressure_friction=0.0)
        )
        breakaway = _seal_law(
            rate, pa, pb, cyl, seal._replace(coulomb=0.0, static=1.0, viscous=0.0, pressure_friction=0.0)
        )
        known[:, k] = _seal_law(rate, pa, pb, cyl, seal._replace(coulomb=0.0, static=0.0, viscous=0.0))
        if model == "stribeck":
            blocks = [(kinetic, "coulomb_friction", "N"), (breakaway, "static_friction", "N")]
        else:
            blocks = [(kinetic + breakaway, "coulomb_friction", "N")]
            known[:, k] += (seal.static - seal.coulomb) * breakaway
        blocks.append((smp.sd[:, k].copy(), "viscous_friction", "N.s/m"))
        for column, field_name, unit in blocks:
            full = np.zeros((n, 3))
            full[:, k] = column
            cols.append(full)
            names.append((f"{name}.{field_name}", unit, k))
    motor = hydraulics.roll_motor
    omega = smp.sd[:, 2]
    for coulomb, viscous, field_name, unit in (
        (1.0, 0.0, "coulomb_friction", "N.m"),
        (0.0, 1.0, "viscous_friction", "N.m.s/rad"),
    ):
        full = np.zeros((n, 3))
        full[:, 2] = [laws.motor_friction(float(w), coulomb, viscous, motor.friction_smoothing) for w in omega]
        cols.append(full)
        names.append((f"motor.{field_name}", unit, 2))
    return np.stack(cols, axis=2), known, names


def _seal_law(rate: np.ndarray, pa: np.ndarray, pb: np.ndarray, cyl: Cylinder, seal: laws.SealFriction) -> np.ndarray:
    """:func:`~wristdyn.hydraulics.laws.cylinder_friction` at each sample (N,) [N] with the constants ``seal``."""
    return np.array(
        [
            laws.cylinder_friction(float(v), float(a), float(b), cyl.area_a, cyl.area_b, seal)
            for v, a, b in zip(rate, pa, pb, strict=True)
        ]
    )


def _nominal_friction(smp: _Samples, hydraulics: HydraulicParameters) -> np.ndarray:
    """The hydraulics' own friction forces (N, 3) at the samples (when friction is not fitted)."""
    out = np.empty((smp.s.shape[0], 3))
    for k, (name, cyl) in enumerate(zip(_CYLINDERS, hydraulics.cylinders, strict=True)):
        pa, pb = smp.pressures[f"{name}_a"], smp.pressures[f"{name}_b"]
        out[:, k] = [cyl.friction(float(v), float(a), float(b)) for v, a, b in zip(smp.sd[:, k], pa, pb, strict=True)]
    out[:, 2] = [hydraulics.roll_motor.friction(float(w)) for w in smp.sd[:, 2]]
    return out


def _nominal_parameters(wrist: Wrist) -> np.ndarray:
    model = _tree(wrist)
    return np.concatenate([np.asarray(model.inertias[j].toDynamicParameters()) for j in range(1, model.njoints)])


def _row_weights(hydraulics: HydraulicParameters, pressure_noise: float) -> np.ndarray:
    """1/σ_F per actuator row [1/N, 1/N, 1/(N.m)] from the pressure sensors' noise."""
    sigma = [pressure_noise * math.hypot(c.area_a, c.area_b) for c in hydraulics.cylinders]
    sigma.append(pressure_noise * hydraulics.roll_motor.displacement * math.sqrt(2.0))
    return 1.0 / np.array(sigma)


def _condition(j: np.ndarray) -> float:
    """Condition number of a regressor with its columns scaled to unit norm [-]."""
    norms = np.linalg.norm(j, axis=0)
    sv = np.linalg.svd(j / np.where(norms > 0.0, norms, 1.0), compute_uv=False)
    return float(sv[0] / sv[-1]) if sv[-1] > 0.0 else math.inf


def _covariance(j: np.ndarray, residual: np.ndarray) -> np.ndarray:
    """σ̂²·(JᵀJ)⁺ with σ̂² = rᵀr / (rows used − parameters) (rows left out are zero rows of J)."""
    dof = max(int(np.count_nonzero(np.any(j != 0.0, axis=1))) - j.shape[1], 1)
    sigma2 = float(residual @ residual) / dof
    return sigma2 * np.linalg.pinv(j.T @ j)


def _point_mass(mass: float, r: np.ndarray) -> np.ndarray:
    """Dynamic parameters (10,) of a point mass at r in its joint's frame."""
    return np.asarray(pin.Inertia(mass, np.asarray(r, dtype=float), np.zeros((3, 3))).toDynamicParameters())


@dataclass(frozen=True)
class InertialFit:
    """The result of :func:`fit_inertial`.

    Attributes:
        estimates: Name → :class:`Estimate`: ``payload.mass`` [kg], ``payload.com_x/y/z`` [m]
            (centre of mass from P in the tool axes); ``<body>.<parameter>`` base parameters
            (``roll.mz`` …, each a combination given in ``base_combinations``);
            ``pitch.coulomb_friction`` [N], ``pitch.static_friction`` [N] (Stribeck),
            ``pitch.viscous_friction`` [N.s/m], the same for ``swing``,
            ``motor.coulomb_friction`` [N.m], ``motor.viscous_friction`` [N.m.s/rad].
        condition_number: Of the weighted regressor (Jacobian) with unit-norm columns [-].
        unidentifiable: Parameters the data cannot see (dependent or zero regressor columns).
        base_combinations: Base parameter name → {dependent parameter: coefficient} it lumps.
        what: What was fitted.
        friction: The friction model.
        rms_residual: RMS of the force residual per actuator (3,) [N, N, N.m].
        notes: How the fit was made (filter, weights, samples).
    """

    estimates: dict[str, Estimate]
    condition_number: float
    unidentifiable: tuple[str, ...]
    base_combinations: dict[str, dict[str, float]]
    what: tuple[str, ...]
    friction: str
    rms_residual: np.ndarray
    notes: tuple[str, ...]
    _wrist: Wrist = field(repr=False)
    _hydraulics: HydraulicParameters = field(repr=False)
    _rigid: np.ndarray = field(repr=False)
    _theta: np.ndarray = field(repr=False)
    _cutoffs: tuple[float, float] = field(repr=False)

    def predicted_forces(self, log: Log) -> np.ndarray:
        """The identified model's actuator forces at a log's samples (N', 3) [N, N, N.m].

        The log is derived, its regressor filtered and trimmed as in the fit: compare
        with :meth:`measured` of the same log.

        Args:
            log: A log of the wrist (with its chamber pressures).
        """
        terms = _terms(self._wrist, log, self._hydraulics, self.friction, *self._cutoffs)
        return _model_forces(terms, self._rigid, self._theta, self.what)

    def measured(self, log: Log) -> np.ndarray:
        """The forces the log's pressures push with, filtered and trimmed as :meth:`predicted_forces` (N', 3).

        Args:
            log: A log of the wrist (with its chamber pressures).
        """
        return _terms(self._wrist, log, self._hydraulics, self.friction, *self._cutoffs).measured

    def apply(self, wrist: Wrist, hydraulics: HydraulicParameters) -> tuple[Wrist, HydraulicParameters]:
        """The wrist and circuit with the identified values.

        A payload becomes a point mass at P + c on the roll link (a new Wrist); friction
        values become the cylinders' and motor's fields (``coulomb_friction``,
        ``static_friction``, ``viscous_friction``; with ``"coulomb_viscous"`` the static
        friction keeps its nominal excess over the Coulomb one).

        Args:
            wrist: The nominal wrist the fit started from (or another to update).
            hydraulics: The circuit to update.

        Raises:
            UsageError: For a ``"base"`` fit (a base-parameter set does not determine the
                bodies: only its forces are predicted).
            ParameterError: If an identified friction is negative.
        """
        if "base" in self.what:
            raise UsageError(
                "apply", "a base-parameter fit", "a payload and/or friction fit (base parameters are combinations)"
            )
        out_wrist = wrist
        e = self.estimates
        if "payload" in self.what:
            com = np.array([e["payload.com_x"].value, e["payload.com_y"].value, e["payload.com_z"].value])
            out_wrist = _with_point_payload(wrist, e["payload.mass"].value, com)
        elif "payload_mass" in self.what:
            out_wrist = _with_point_payload(wrist, e["payload.mass"].value, None)
        h = hydraulics
        if "friction" in self.what:
            new: list[Cylinder] = []
            for name, cyl in zip(_CYLINDERS, hydraulics.cylinders, strict=True):
                fc = self.estimates[f"{name}.coulomb_friction"].value
                fs_key = f"{name}.static_friction"
                fs = (
                    self.estimates[fs_key].value
                    if fs_key in self.estimates
                    else fc + cyl.static_friction - cyl.coulomb_friction
                )
                new.append(
                    replace(
                        cyl,
                        coulomb_friction=fc,
                        static_friction=max(fs, fc),
                        viscous_friction=self.estimates[f"{name}.viscous_friction"].value,
                    )
                )
            motor = replace(
                hydraulics.roll_motor,
                coulomb_friction=self.estimates["motor.coulomb_friction"].value,
                viscous_friction=self.estimates["motor.viscous_friction"].value,
            )
            h = replace(hydraulics, pitch_cylinder=new[0], swing_cylinder=new[1], roll_motor=motor)
        return out_wrist, h


def _with_point_payload(wrist: Wrist, mass: float, com: np.ndarray | None) -> Wrist:
    """``wrist.with_payload``: a point mass at P + com (tool axes; None: at P), its error naming ``payload.mass``."""
    if not (math.isfinite(mass) and mass >= 0.0):
        raise ParameterError("payload.mass", mass, "finite and >= 0 [kg]")
    return wrist.with_payload(mass, center_of_mass=com)


def _payload_block(wrist: Wrist) -> tuple[int, np.ndarray, np.ndarray]:
    """(first column of the tool link's parameters, P in that link's frame, the tool axes' rotation)."""
    model = _tree(wrist)
    tool = wrist.model.frames[wrist.tool_frame_id]
    joint = model.getJointId(str(wrist.model.names[tool.parentJoint]))
    return 10 * (joint - 1), np.asarray(tool.placement.translation), np.asarray(tool.placement.rotation)


def _model_forces(terms: _Terms, rigid: np.ndarray, theta: np.ndarray, what: tuple[str, ...]) -> np.ndarray:
    """The model's forces (N, 3) with rigid parameters π and friction parameters θ."""
    forces = terms.known + np.einsum("nkp,p->nk", terms.rigid, rigid)
    if "friction" in what:
        return forces + terms.phi_known + np.einsum("nkf,f->nk", terms.phi, theta)
    return forces + terms.nominal_friction


def _checked_what(what: Sequence[str], friction: str) -> tuple[str, ...]:
    chosen = tuple(str(w) for w in ((what,) if isinstance(what, str) else what))
    for w in chosen:
        if w not in WHAT:
            raise UnknownNameError("what", w, f"one of {', '.join(WHAT)}")
    if not chosen or sum(w in chosen for w in ("payload", "payload_mass", "base")) > 1:
        raise UsageError("what", chosen, "at most one of payload, payload_mass, base, and/or friction")
    if friction not in FRICTION_MODELS:
        raise UnknownNameError("friction", friction, f"one of {', '.join(FRICTION_MODELS)}")
    return chosen


def fit_inertial(
    wrist: Wrist,
    log: Log,
    *,
    hydraulics: HydraulicParameters | None = None,
    friction: str = "coulomb_viscous",
    what: Sequence[str] = ("payload", "friction"),
    pressure_noise: float = DEFAULT_PRESSURE_NOISE,
    cutoff_hz: float = 10.0,
    friction_cutoff_hz: float = 100.0,
    min_speed: tuple[float, float] = DEFAULT_MIN_SPEED,
) -> InertialFit:
    """Fit a payload or the rigid bodies' base parameters, and the friction, to a log.

    The model and the weights are in this module's docstring. The nominal ``wrist``
    (without the payload to find) and ``hydraulics`` give everything not fitted.

    Args:
        wrist: The nominal wrist.
        log: A uniformly sampled log with angles and the six chamber pressures (raw: it
            is filtered and differentiated here, :func:`~wristdyn.identification.read.derivatives`
            at ``cutoff_hz``, the regressor filtered alike); a log that already has ``qdd``
            is used as it is.
        hydraulics: The nominal circuit (areas, displacement, friction's smoothing and
            Stribeck velocity, and the friction itself when it is not fitted).
        friction: ``"coulomb_viscous"`` or ``"stribeck"``.
        what: At most one of ``"payload"`` (m and c), ``"payload_mass"`` (m at P), ``"base"``,
            with or without ``"friction"``.
        pressure_noise: σ_p of the pressure transducers [Pa], > 0 (the rows' weights).
        cutoff_hz: The low-pass cutoff for the derivatives [Hz] (well above the motion's
            bandwidth, well below the sample rate's half).
        friction_cutoff_hz: The cutoff of the rates the friction columns are evaluated at
            [Hz] (above the hydraulic modes; at most 0.45 × the sample rate).
        min_speed: (rod [m/s], motor [rad/s]): an actuator's row of a sample is left out
            while its speed is below this (near a reversal the seals stick and slip, which
            no velocity-based friction law nor the filtered rates resolve); (0, 0) keeps all.

    Returns:
        The fit: estimates with standard errors, the condition number, what cannot be
        identified.

    Raises:
        UsageError: On a missing chamber pressure, an unknown ``what`` or a non-uniform log.
        ParameterError: On a non-positive pressure_noise or a bad cutoff.
    """
    chosen = _checked_what(what, friction)
    sigma_p = float(pressure_noise)
    if not (math.isfinite(sigma_p) and sigma_p > 0.0):
        raise ParameterError("pressure_noise", pressure_noise, "finite and > 0 [Pa]")
    h = default_hydraulics() if hydraulics is None else hydraulics
    terms = _terms(wrist, log, h, friction, cutoff_hz, friction_cutoff_hz)
    speeds = np.array([float(min_speed[0]), float(min_speed[0]), float(min_speed[1])])
    if len(min_speed) != 2 or not (np.all(np.isfinite(speeds)) and np.all(speeds >= 0.0)):
        raise ParameterError("min_speed", min_speed, "two finite speeds >= 0 [m/s, rad/s]")
    used = np.abs(terms.sd) >= speeds
    weights = _row_weights(h, sigma_p)[None, :] * used
    n = terms.measured.shape[0]
    pi_nominal = _nominal_parameters(wrist)
    target = terms.measured - terms.known
    if "friction" in chosen:
        target = target - terms.phi_known
        linear, names = terms.phi, list(terms.names)
    else:
        target = target - terms.nominal_friction
        linear, names = np.zeros((n, 3, 0)), []
    wl = (linear * weights[:, :, None]).reshape(3 * n, -1)
    wt = (target * weights).reshape(-1)
    notes = (
        *terms.notes,
        f"rows weighted by 1/σ_F, σ_p = {sigma_p:g} Pa; {n} samples, rows below {speeds[0]:g} m/s "
        f"or {speeds[2]:g} rad/s left out ({int(used.sum())} of {3 * n} rows used)",
    )
    unidentifiable: tuple[str, ...] = ()
    combos: dict[str, dict[str, float]] = {}
    if "payload" in chosen or "payload_mass" in chosen:
        values, labels, jac, res, rigid = _fit_payload(wrist, terms, pi_nominal, weights, wt, wl, "payload" in chosen)
        labels += names
    elif "base" in chosen:
        rigid_names = [
            (f"{b}.{p}", u) for b in _body_names(wrist) for p, u in zip(_PARAMETER_NAMES, _PARAMETER_UNITS, strict=True)
        ]
        wr = (terms.rigid * weights[:, :, None]).reshape(3 * n, -1)
        base, dependent, k_map = _base_columns(wr)
        jac = np.column_stack([wr[:, base], wl])
        values = np.linalg.lstsq(jac, wt, rcond=None)[0]
        res = jac @ values - wt
        unidentifiable = tuple(rigid_names[j][0] for j in dependent)
        for i, b in enumerate(base):
            combos[rigid_names[b][0]] = {
                rigid_names[d][0]: float(k_map[i, m]) for m, d in enumerate(dependent) if abs(k_map[i, m]) > 1e-12
            }
        labels = [rigid_names[j] for j in base] + names
        rigid = np.zeros_like(pi_nominal)
        rigid[base] = values[: len(base)]
    else:
        wt = wt - (np.einsum("nkp,p->nk", terms.rigid, pi_nominal) * weights).reshape(-1)
        jac = wl
        values = np.linalg.lstsq(jac, wt, rcond=None)[0]
        res = jac @ values - wt
        labels, rigid = names, pi_nominal
    cov = _covariance(jac, res) * terms.correlation
    estimates = {
        name: Estimate(float(v), unit, float(math.sqrt(max(var, 0.0))))
        for (name, unit), v, var in zip(labels, values, np.diag(cov), strict=True)
    }
    theta = np.asarray(values[len(values) - len(names) :] if names else np.zeros(0), dtype=float)
    rms = np.sqrt(np.mean((_model_forces(terms, rigid, theta, chosen) - terms.measured) ** 2, axis=0))
    return InertialFit(
        estimates,
        _condition(jac),
        unidentifiable,
        combos,
        chosen,
        friction,
        rms,
        notes,
        wrist,
        h,
        rigid,
        theta,
        (float(cutoff_hz), float(friction_cutoff_hz)),
    )


def _fit_payload(
    wrist: Wrist,
    terms: _Terms,
    pi_nominal: np.ndarray,
    weights: np.ndarray,
    wt: np.ndarray,
    wl: np.ndarray,
    com: bool,
) -> tuple[np.ndarray, list[tuple[str, str]], np.ndarray, np.ndarray, np.ndarray]:
    """A point mass m at P (+ c if ``com``) on the nominal bodies, with the linear columns wl.

    Returns:
        (values, their (name, unit) labels without wl's, the weighted Jacobian, the
        weighted residual, the fitted rigid parameters π).
    """
    n = terms.measured.shape[0]
    first, p_tool, r_tool = _payload_block(wrist)
    wb = (terms.rigid[:, :, first : first + 10] * weights[:, :, None]).reshape(3 * n, 10)
    wt = wt - (np.einsum("nkp,p->nk", terms.rigid, pi_nominal) * weights).reshape(-1)
    labels = [("payload.mass", "kg")]
    if not com:  # linear: the mass of a point at P
        jac = np.column_stack([wb @ _point_mass(1.0, p_tool), wl])
        values = np.linalg.lstsq(jac, wt, rcond=None)[0]
        rigid = pi_nominal.copy()
        rigid[first : first + 10] += _point_mass(float(values[0]), p_tool)
        return values, labels, jac, jac @ values - wt, rigid

    def residual(x: np.ndarray) -> np.ndarray:
        return wb @ _point_mass(x[0], p_tool + r_tool @ x[1:4]) + wl @ x[4:] - wt

    # Start: the mass and first moments m·c linear (second moments of a point mass at P), then the exact model.
    start = np.column_stack([wb @ _point_mass(1.0, p_tool), wb[:, 1:4] @ r_tool, wl])
    x0 = np.linalg.lstsq(start, wt, rcond=None)[0]
    mass0 = x0[0] if abs(x0[0]) > 1e-6 else 1e-6
    guess = np.concatenate([[x0[0]], x0[1:4] / mass0, x0[4:]])
    sol = optimize.least_squares(residual, guess, method="lm", x_scale="jac")
    rigid = pi_nominal.copy()
    rigid[first : first + 10] += _point_mass(float(sol.x[0]), p_tool + r_tool @ sol.x[1:4])
    labels += [("payload.com_x", "m"), ("payload.com_y", "m"), ("payload.com_z", "m")]
    return sol.x, labels, sol.jac, sol.fun, rigid


def _base_columns(w: np.ndarray, tol: float = 1e-8) -> tuple[list[int], list[int], np.ndarray]:
    """Independent (base) and dependent columns of w, and K with w[:, dependent] = w[:, base]·K.

    QR with column pivoting of w with unit-norm columns; a column of zero norm or past the
    numerical rank (|R_ii| <= tol·|R_00|) is dependent.
    """
    norms = np.linalg.norm(w, axis=0)
    scale = float(norms.max()) if norms.size else 0.0
    live = np.flatnonzero(norms > 1e-12 * max(scale, 1e-300))
    _, r, perm = linalg.qr(w[:, live] / norms[live], mode="economic", pivoting=True)
    diag = np.abs(np.diag(r))
    rank = int(np.sum(diag > tol * diag[0])) if diag.size else 0
    base = sorted(int(live[j]) for j in perm[:rank])
    dependent = sorted(set(range(w.shape[1])) - set(base))
    k_map = np.linalg.lstsq(w[:, base], w[:, dependent], rcond=None)[0] if dependent else np.zeros((len(base), 0))
    return base, dependent, k_map


__all__ = [
    "DEFAULT_PRESSURE_NOISE",
    "FRICTION_MODELS",
    "WHAT",
    "Estimate",
    "InertialFit",
    "fit_inertial",
    "measured_forces",
]

"""The coupled hydraulic-mechanical plant: state layout and right-hand side.

The state layout (names, indices, units, tolerance scales) is :mod:`wristdyn.state`'s. The
circuit's node equations are :func:`wristdyn.hydraulics.circuit.circuit` on the packed row
``Plant.circuit`` (the compiled engine's too); this module adds the mechanics from Pinocchio.

Pressures are integrated as z = ln(p − p_v), p_v the fluid's vapour pressure: a
pressure can then never cross the vapour floor, and the floor — where the effective
bulk modulus vanishes as p → p_v — is not stiff in z (dz/dt = β(p)/(p − p_v)·Q/V
stays finite). While a chamber cavitates, z falls in proportion to the net outflow,
so the vapour volume must be refilled before the pressure recovers, as it should.
:meth:`Plant.pressures` and :meth:`Plant.pressure_state` convert.

Energy is booked against ambient pressure p_atm (p̂ = p − p_atm): with the node
equations (continuity in every chamber and the supply line) each flow's power
telescopes, so that exactly::

    E_pump = Δ(T + V) + ΔE_stops + ΔE_accumulator + E_compression
             + E_throttling + E_return_line + E_relief + E_leakage
             + E_friction + E_end_stops − W_external

where T + V are the mechanical kinetic and potential energy (state functions,
from Pinocchio), E_stops the end stops' spring energy, E_accumulator the gas's
stored energy, E_compression = ∫ Σ p̂·V·ṗ/β dt the oil's compression energy and the
rest are loss integrals. The identity holds for the continuous equations; how
closely a run satisfies it measures the integrator's accuracy.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pinocchio as pin

from ..errors import UsageError
from ..hydraulics.circuit import circuit, stored_volume
from ..hydraulics.cylinder import Cylinder
from ..hydraulics.layout import pack_wrist_circuit
from ..hydraulics.system import HydraulicParameters
from ..linkage.triangle import TriangleLinkage
from ..model.wrist import Wrist
from ..state import IX_PS, IX_U, MAX_LOG_PRESSURE, N_CORE, N_OUTPUTS, N_STATE, O_ACCEL, O_FORCE, OUTPUT_NAMES
from .linear_algebra import solve3

PENETRATION_MARGIN = 5e-3
"""How far [m] past an end stop a stroke may go before the run is declared diverged."""

LoadFunction = Callable[[float], np.ndarray]
BaseMotionFunction = Callable[[float], tuple[np.ndarray, np.ndarray, np.ndarray]]


def _on_free_flyer(model: pin.Model, world_gravity: np.ndarray | None) -> pin.Model:
    """The tree on a free-flyer root (the carrier's flange), whose motion is then prescribed."""
    ff = pin.Model()
    joint = ff.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "carrier_flange")
    frame = ff.addJointFrame(joint)
    full = pin.appendModel(ff, model, frame, pin.SE3.Identity())
    full.armature[6:] = model.armature
    g = np.array([0.0, 0.0, -9.80665]) if world_gravity is None else np.asarray(world_gravity, dtype=float)
    full.gravity = pin.Motion(g, np.zeros(3))
    return full


def stroke_limits(linkage: TriangleLinkage, cylinder: Cylinder) -> tuple[float, float]:
    """The extended stroke range [m] a cylinder's stroke may reach before a run is declared diverged.

    Past the end stops by at most :data:`PENETRATION_MARGIN`, and by less where the linkage closes
    (half the way to its closure range) or the dead volume of a chamber would be used up (half of it).

    Args:
        linkage: The cylinder's triangle linkage (its stroke and closure range [m]).
        cylinder: The cylinder (its dead and hose volumes [m^3] and areas [m^2]).
    """
    stroke = linkage.stroke_max
    lo, hi = linkage.closure_range
    margin = min(
        PENETRATION_MARGIN,
        0.5 * (0.0 - lo),
        0.5 * (hi - stroke),
        0.5 * (cylinder.dead_volume_a + cylinder.hose_volume_a) / cylinder.area_a,
        0.5 * (cylinder.dead_volume_b + cylinder.hose_volume_b) / cylinder.area_b,
    )
    return -margin, stroke + margin


def held_block(m_s: np.ndarray, net: np.ndarray, held: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
    """The system M·s̈ = net with the held axes locked: their rows and columns unit, their right side 0.

    Its solution is s̈_h = 0 and the free block's M_ff·s̈_f = net_f (the held coordinates'
    inertia coupling removed), with the same Cholesky as the free system.

    Args:
        m_s: Actuator-space mass matrix (3, 3).
        net: Forces less bias (3,) [N, N.m].
        held: The held axes.
    """
    m = m_s.copy()
    r = net.copy()
    for a in held:
        m[a, :] = 0.0
        m[:, a] = 0.0
        m[a, a] = 1.0
        r[a] = 0.0
    return m, r


class Plant:
    """The wrist (with payload) coupled to its hydraulic circuit.

    Attributes:
        wrist: The mechanical model (payload included).
        hydraulics: The circuit's parameters.
        strokes: Full stroke S of the pitch and swing cylinders [m].
        coordinates: s ↦ (y, S, D): the tree's configuration, S = ∂y/∂s (nv, 3) in tangent space and
            each velocity's second linkage derivative (the cylinder bodies' when the wrist has them).
        column_of_velocity: The actuator (column of S) each velocity of the tree follows (nv,).
        vapour_pressure: p_v [Pa]: pressure states are z = ln(p − p_v).
    """

    def __init__(
        self,
        wrist: Wrist,
        hydraulics: HydraulicParameters,
        f_tool: LoadFunction | None = None,
        disturbance: LoadFunction | None = None,
        base_motion: BaseMotionFunction | None = None,
        world_gravity: np.ndarray | None = None,
        held_axes: tuple[int, ...] = (),
    ) -> None:
        """Precompute constants.

        Args:
            wrist: The wrist, with its payload already attached.
            hydraulics: Circuit parameters.
            f_tool: t ↦ force (3,) [N] or wrench (6,) at P in Σ0 axes, acting on the wrist (on a
                moving base too; :func:`wristdyn.sim.base_motion.tool_load_in_base_axes` turns a load
                in world axes into one in Σ0's).
            disturbance: t ↦ joint torques d(t) (3,) [N.m] (eq. 19).
            base_motion: t ↦ (world_T_base (4, 4) [m], spatial velocity (6,) [m/s, rad/s],
                spatial acceleration (6,) [m/s^2, rad/s^2]) of Σ0, both in Σ0's axes about
                its origin (Pinocchio's LOCAL, as :meth:`wristdyn.MountedWrist.base_motion`
                gives): the wrist rides on a moving carrier.
            world_gravity: Gravity in the world frame [m/s^2] when ``base_motion`` is given.
            held_axes: Axes (0 pitch, 1 swing, 2 roll) held fixed: ṡ and s̈ of each are 0 (it
                must start at rest), the others move with the free block of M_s (the held
                coordinates' inertia coupling removed); its hydraulics still run and its
                actuator force is what the lock reacts.

        Raises:
            ParameterError: If held_axes is not distinct axes among 0, 1, 2.
        """
        self.wrist = wrist
        self.hydraulics = hydraulics
        self.f_tool = f_tool
        self.disturbance = disturbance
        self.base_motion = base_motion
        held = tuple(int(a) for a in held_axes)
        if len(set(held)) != len(held) or not all(0 <= a < 3 for a in held):
            raise UsageError("held_axes", list(held_axes), "distinct axes among 0, 1, 2")
        self.held_axes = tuple(sorted(held))
        self._base_terms: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        cb = wrist.cylinder_bodies
        if cb is not None:
            self.model = cb.model
            self.coordinates = cb.coordinates_unchecked
            self.column_of_velocity = cb.column_of_velocity
        else:
            self.model = wrist.model
            self.coordinates = self._wrist_coordinates
            self.column_of_velocity = np.array([0, 1, 2])
            self._y = np.zeros(4)
            self._S = np.zeros((3, 3))
            self._S[2, 2] = 1.0
            self._second = np.zeros(3)
        self._tree = self.model  # the tree on Σ0: its tool Jacobian maps a load in Σ0's axes
        self.world_gravity = np.array([0.0, 0.0, -9.80665]) if world_gravity is None else np.array(world_gravity, float)
        """Gravity in the world [m/s^2] (used with a base motion)."""
        if base_motion is not None:
            self.model = _on_free_flyer(self.model, self.world_gravity)
        self._nb = 6 if base_motion is not None else 0
        self.data = self.model.createData()
        self._tree_data = self._tree.createData()
        self._tree_tool = self._tree.getFrameId("tool")
        self.tool_frame = self.model.getFrameId("tool")
        self.damping = wrist.joint_damping.copy()
        self.linkages = (wrist.linkage.pitch, wrist.linkage.swing)
        self.strokes = (self.linkages[0].stroke_max, self.linkages[1].stroke_max)
        h = hydraulics
        self.fluid = h.fluid
        self.p_atm = h.fluid.atmospheric_pressure
        self.p_tank = h.supply.tank_pressure
        self.cylinders = h.cylinders
        self.motor = h.roll_motor
        self.supply = h.supply
        self.vapour_pressure = float(h.fluid.vapour_pressure)
        """p_v [Pa]: pressure states are z = ln(p − p_v)."""
        self.circuit = pack_wrist_circuit(h, self.strokes)
        """The circuit's packed row (:func:`~wristdyn.hydraulics.layout.pack_wrist_circuit`)."""
        n = self.model.nv
        self._lower = np.tril_indices(n, -1)
        self.stroke_limits = [stroke_limits(lk, cyl) for lk, cyl in zip(self.linkages, self.cylinders, strict=True)]

    def pressures(self, x: np.ndarray) -> np.ndarray:
        """Absolute pressures (7,) [Pa] of a state: supply, pitch A/B, swing A/B, motor A/B."""
        return self.vapour_pressure + np.exp(np.minimum(np.asarray(x[IX_PS:IX_U], dtype=float), MAX_LOG_PRESSURE))

    def pressure_state(self, p: np.ndarray | float) -> np.ndarray:
        """State values z = ln(p − p_v) of absolute pressures p [Pa] (p > p_v)."""
        return np.log(np.asarray(p, dtype=float) - self.vapour_pressure)

    # --- mechanics -----------------------------------------------------------------
    def _wrist_coordinates(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        y, big_s, second = self._y, self._S, self._second
        for k in (0, 1):
            angle, ratio, ratio_d, *_ = self.linkages[k].unchecked(float(s[k]))
            y[k] = angle
            big_s[k, k] = ratio
            second[k] = ratio_d
        y[2] = math.cos(s[2])
        y[3] = math.sin(s[2])
        return y, big_s, second

    def mechanics(
        self, t: float, s: np.ndarray, sd: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Actuator-space mass matrix, bias, external and damping forces.

        Args:
            t: Time [s].
            s: Actuator coordinates [m, m, rad].
            sd: Actuator rates [m/s, m/s, rad/s].

        Returns:
            (M_s (3, 3), b_s = C_s·ṡ + G_s (3,), F_ext (3,) from f_tool and d(t),
            joint velocities q̇ (3,) [rad/s]).
        """
        y, big_s, second = self.coordinates(s)
        y_tree = y
        col = self.column_of_velocity
        v = big_s @ sd
        a_bias = second * sd[col] * sd[col]
        if self.base_motion is not None:
            y, v, a_bias = self._with_base(t, y, v, a_bias)
        m_y = pin.crba(self.model, self.data, y)
        m_y[self._lower] = m_y.T[self._lower]
        b_y = pin.rnea(self.model, self.data, y, v, a_bias)
        nb = self._nb
        if nb:
            self._base_terms = (v[:nb].copy(), b_y[:nb].copy(), m_y[:nb, nb:] @ big_s)
            m_y, b_y, v = m_y[nb:, nb:], b_y[nb:], v[nb:]
        m_s = big_s.T @ m_y @ big_s
        b_s = big_s.T @ b_y
        qd = v[:3]
        tau = -self.damping * qd
        if self.disturbance is not None:
            tau = tau + np.asarray(self.disturbance(t), dtype=float)
        f_ext = big_s[:3].T @ tau
        if self.f_tool is not None:
            w = np.asarray(self.f_tool(t), dtype=float)
            tree = self._tree  # Σ0's axes, the tree's own columns (on a moving base too)
            jac = pin.computeFrameJacobian(
                tree, self._tree_data, y_tree, self._tree_tool, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
            )
            tau_y = jac[:3].T @ w if w.shape == (3,) else jac.T @ w
            f_ext = f_ext + big_s.T @ tau_y
        return m_s, b_s, f_ext, qd

    def _with_base(
        self, t: float, y: np.ndarray, v: np.ndarray, a: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Prepend the prescribed free-flyer motion of Σ0 to the tree's configuration, velocity, acceleration."""
        assert self.base_motion is not None
        world_T_base, twist, accel = self.base_motion(t)
        placement = pin.SE3(np.asarray(world_T_base, dtype=float))
        q_base = pin.SE3ToXYZQUAT(placement)
        return (
            np.concatenate([q_base, y]),
            np.concatenate([np.asarray(twist, float), v]),
            np.concatenate([np.asarray(accel, float), a]),
        )

    def mechanical_energy(self, s: np.ndarray, sd: np.ndarray, t: float = 0.0) -> tuple[float, float]:
        """Kinetic and potential energy [J] (cylinders' bodies and payload included; on a moving base, in the world).

        Args:
            s: Actuator coordinates [m, m, rad].
            sd: Actuator rates [m/s, m/s, rad/s].
            t: Time [s] (only with a base motion).
        """
        y, big_s, second = self.coordinates(s)
        v = big_s @ sd
        if self.base_motion is not None:
            y, v, _ = self._with_base(t, y, v, second)
        m_y = pin.crba(self.model, self.data, y)
        m_y[self._lower] = m_y.T[self._lower]
        return 0.5 * float(v @ m_y @ v), float(pin.computePotentialEnergy(self.model, self.data, y))

    # --- the right-hand side ---------------------------------------------------------
    def rhs(self, t: float, x: np.ndarray, command: np.ndarray, record: dict[str, float] | None = None) -> np.ndarray:
        """dx/dt under valve commands held over the step.

        Args:
            t: Time [s].
            x: State (N_STATE,), with a load-sensing pump (N_STATE + 1,) (its displacement last).
            command: Spool commands (3,) [-].
            record: If given, filled with the algebraic outputs (forces, flows, powers).

        Returns:
            dx/dt, x's length.
        """
        xc = np.ascontiguousarray(x, dtype=float)
        dx = np.zeros(max(N_STATE, xc.shape[0]))  # a load-sensing pump's displacement after the quadratures
        out = np.zeros(N_OUTPUTS)
        circuit(self.circuit, 0, xc, np.ascontiguousarray(command, dtype=float), dx, out, record is not None)
        # Mechanics.
        s, sd = xc[0:3], xc[3:6]
        m_s, b_s, f_ext, qd = self.mechanics(t, s, sd)
        net = out[O_FORCE : O_FORCE + 3] + f_ext - b_s
        if self.held_axes:
            m_s, net = held_block(m_s, net, self.held_axes)
        sdd = np.array(solve3(np.ascontiguousarray(m_s), *net.tolist()))
        dx[0:3] = sd
        dx[3:6] = sdd
        damping_power = float(self.damping @ (qd * qd))
        ext_power = float(sd @ f_ext) + damping_power  # work of the loads and d(t); f_ext holds −B·q̇ too
        if self._base_terms is not None:  # the carrier's work on the wrist: v_b · (b_b + M_bw·S·s̈)
            v_b, b_b, m_bw_s = self._base_terms
            ext_power += float(v_b @ (b_b + m_bw_s @ sdd))
        dx[N_CORE + 5] += damping_power  # the circuit wrote the actuators' friction loss
        dx[N_CORE + 8] = ext_power
        if record is not None:
            out[O_ACCEL : O_ACCEL + 3] = sdd
            record.update(zip(OUTPUT_NAMES, out.tolist(), strict=True))
        return dx

    # --- state functions for the balances -------------------------------------------
    def stored_energies(self, x: np.ndarray, t: float = 0.0) -> dict[str, float]:
        """State-function energies [J]: kinetic, potential, end-stop springs, accumulator gas (t for a moving base)."""
        kinetic, potential = self.mechanical_energy(x[0:3], x[3:6], t)
        springs = sum(
            cyl.stop_force(float(x[i]), float(x[3 + i]), self.strokes[i])[1] for i, cyl in enumerate(self.cylinders)
        )
        acc = self.supply.accumulator
        gas = acc.stored_energy(float(self.pressures(x)[0]), self.p_atm) if acc is not None else 0.0
        return {"kinetic": kinetic, "potential": potential, "end_stop_springs": springs, "accumulator": gas}

    def geometric_volume(self, x: np.ndarray) -> float:
        """Σ chamber volumes at the current strokes, plus accumulator oil [m^3] (for the volume balance)."""
        return float(stored_volume(self.circuit, 0, np.ascontiguousarray(x, dtype=float))[0])

    def check_stroke_state(self, x: np.ndarray) -> str | None:
        """A message if a stroke left its extended range or a value is not finite, else None."""
        if not np.all(np.isfinite(x)):
            return "the state became non-finite"
        if np.max(x[IX_PS:IX_U]) > MAX_LOG_PRESSURE:
            return "a pressure exceeded 1 GPa"
        for i, (lo, hi) in enumerate(self.stroke_limits):
            if not lo <= x[i] <= hi:
                return f"{('pitch', 'swing')[i]} stroke {x[i]:.6g} m left [{lo:.6g}, {hi:.6g}] m past its end stop"
        return None

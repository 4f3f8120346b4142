"""The coupled hydraulic-mechanical plant: state layout and right-hand side.

The state layout (names, indices, units, tolerance scales) is :mod:`wristdyn.state`'s.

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
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .errors import ParameterError
from .hydraulics import laws
from .hydraulics.system import HydraulicParameters
from .hydraulics.valve import ServoValve, SolenoidValve
from .model import Wrist
from .state import IX_P, IX_PS, IX_U, IX_UD, MAX_LOG_PRESSURE, N_CORE, N_STATE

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


@dataclass(frozen=True)
class _ValveConstants:
    """A valve's parameters of the :mod:`~wristdyn.hydraulics.laws` valve functions, as floats."""

    kind: int  # 0 servo, 1 solenoid
    k: float  # conductance [m^3/(s.Pa^0.5)]
    g: float  # leakage conductance [m^3/(s.Pa)]
    dp_t: float  # transition pressure [Pa]
    lap: float
    rounding: float
    omega: float  # servo: spool natural frequency [rad/s]
    zeta: float  # servo: damping [-]
    limit: float  # servo: command limit [-] (1 for a solenoid valve)
    switching_time: float  # solenoid: full-stroke time [s] (0 for a servo valve)
    threshold: float  # solenoid: switching threshold [-]

    @property
    def land_parameters(self) -> tuple[float, float, float, float, float]:
        """(K, G, Δp_t, lap, rounding): the parameters of :func:`~wristdyn.hydraulics.laws.land_flows` after p_b."""
        return self.k, self.g, self.dp_t, self.lap, self.rounding


def _valve_constants(valve: ServoValve | SolenoidValve) -> _ValveConstants:
    lands = (
        valve.conductance,
        valve.leakage_conductance,
        float(valve.transition_pressure),
        float(valve.lap),
        float(valve.opening_rounding),
    )
    if isinstance(valve, ServoValve):
        return _ValveConstants(0, *lands, valve.omega, float(valve.damping), float(valve.command_limit), 0.0, 0.0)
    return _ValveConstants(1, *lands, 0.0, 0.0, 1.0, float(valve.switching_time), float(valve.threshold))


def _solve3(m: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Solve a symmetric positive-definite 3×3 system by Cholesky, in scalars (faster than LAPACK here)."""
    (a00, a01, a02), (_, a11, a12), (_, _, a22) = m.tolist()
    b0, b1, b2 = b.tolist()
    l00 = math.sqrt(a00)
    l10 = a01 / l00
    l20 = a02 / l00
    l11 = math.sqrt(a11 - l10 * l10)
    l21 = (a12 - l20 * l10) / l11
    l22 = math.sqrt(a22 - l20 * l20 - l21 * l21)
    y0 = b0 / l00
    y1 = (b1 - l10 * y0) / l11
    y2 = (b2 - l20 * y0 - l21 * y1) / l22
    x2 = y2 / l22
    x1 = (y1 - l21 * x2) / l11
    x0 = (y0 - l10 * x1 - l20 * x2) / l00
    return np.array([x0, x1, x2])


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
            f_tool: t ↦ force (3,) [N] or wrench (6,) at P in Σ0 axes, acting on the wrist.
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
            ParameterError: If held_axes is not distinct axes among 0, 1, 2, or f_tool is
                given with base_motion.
        """
        self.wrist = wrist
        self.hydraulics = hydraulics
        self.f_tool = f_tool
        self.disturbance = disturbance
        self.base_motion = base_motion
        held = tuple(int(a) for a in held_axes)
        if len(set(held)) != len(held) or not all(0 <= a < 3 for a in held):
            raise ParameterError("held_axes", list(held_axes), "distinct axes among 0, 1, 2")
        self.held_axes = tuple(sorted(held))
        self._base_terms: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        cb = wrist.cylinder_bodies
        if cb is not None:
            self.model = cb.model
            self._coords = cb.coordinates_unchecked
            self._col = cb.column_of_velocity
        else:
            self.model = wrist.model
            self._coords = self._wrist_coordinates
            self._col = np.array([0, 1, 2])
            self._y = np.zeros(4)
            self._S = np.zeros((3, 3))
            self._S[2, 2] = 1.0
            self._second = np.zeros(3)
        if base_motion is not None:
            if f_tool is not None:
                raise ParameterError("f_tool", "given with base_motion", "None (not supported on a moving base yet)")
            self.model = _on_free_flyer(self.model, world_gravity)
        self._nb = 6 if base_motion is not None else 0
        self.data = self.model.createData()
        self.tool_frame = self.model.getFrameId("tool")
        self.damping = wrist.joint_damping.copy()
        self.linkages = (wrist.linkage.pitch, wrist.linkage.swing)
        self.strokes = (self.linkages[0].stroke_max, self.linkages[1].stroke_max)
        h = hydraulics
        self.fluid = h.fluid
        self.p_atm = h.fluid.atmospheric_pressure
        self.p_tank = h.supply.tank_pressure
        self.valves = tuple(_valve_constants(v) for v in h.valves)
        self.cylinders = h.cylinders
        self.motor = h.roll_motor
        self.supply = h.supply
        self._floor = (float(h.fluid.vapour_pressure), float(h.fluid.cavitation_width))
        self._cyl = tuple(
            (
                c.area_a,
                c.area_b,
                c.rod_area,
                float(c.dead_volume_a + c.hose_volume_a),
                float(c.dead_volume_b + c.hose_volume_b),
                float(c.internal_leakage),
                float(c.external_leakage),
                self._rate_parameters(c.wall_bulk_modulus),
                c.friction_parameters,
                (float(c.stop_stiffness), float(c.stop_damping)),
            )
            for c in h.cylinders
        )
        mot = h.roll_motor
        self._motor_rate = self._rate_parameters(mot.wall_bulk_modulus)
        self._motor_friction = (float(mot.coulomb_friction), float(mot.viscous_friction), float(mot.friction_smoothing))
        sup = h.supply
        self._line_rate = self._rate_parameters(sup.line_wall_bulk_modulus)
        self._pump = sup.pump_parameters
        self._relief = (float(sup.relief_pressure), float(sup.relief_conductance), float(sup.pressure_rounding))
        self._gas = sup.accumulator.gas_parameters if sup.accumulator is not None else None
        n = self.model.nv
        self._lower = np.tril_indices(n, -1)
        self.stroke_limits = []
        for lk, stroke, cyl in zip(self.linkages, self.strokes, self.cylinders, strict=True):
            lo, hi = lk.closure_range
            margin = min(
                PENETRATION_MARGIN,
                0.5 * (0.0 - lo),
                0.5 * (hi - stroke),
                0.5 * (cyl.dead_volume_a + cyl.hose_volume_a) / cyl.area_a,
                0.5 * (cyl.dead_volume_b + cyl.hose_volume_b) / cyl.area_b,
            )
            self.stroke_limits.append((-margin, stroke + margin))

    def pressures(self, x: np.ndarray) -> np.ndarray:
        """Absolute pressures (7,) [Pa] of a state: supply, pitch A/B, swing A/B, motor A/B."""
        return self._floor[0] + np.exp(np.minimum(np.asarray(x[IX_PS:IX_U], dtype=float), MAX_LOG_PRESSURE))

    def pressure_state(self, p: np.ndarray | float) -> np.ndarray:
        """State values z = ln(p − p_v) of absolute pressures p [Pa] (p > p_v)."""
        return np.log(np.asarray(p, dtype=float) - self._floor[0])

    def _rate_parameters(self, wall: float) -> tuple[float, ...]:
        """The parameters of :func:`~wristdyn.hydraulics.laws.rate_factor` after p, for a container wall [Pa].

        dz/dt = rate_factor(p, …)·Q/V for z = ln(p − p_v).
        """
        fl = self.fluid
        series = laws.series_bulk_modulus(float(fl.bulk_modulus), float(wall))
        return (*self._floor, series, float(wall), *fl.bulk_parameters)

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
        y, big_s, second = self._coords(s)
        col = self._col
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
            jac = pin.computeFrameJacobian(
                self.model, self.data, y, self.tool_frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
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
        y, big_s, second = self._coords(s)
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
            x: State (N_STATE,).
            command: Spool commands (3,) [-].
            record: If given, filled with the algebraic outputs (forces, flows, powers).

        Returns:
            dx/dt (N_STATE,).
        """
        xs = x.tolist()
        p_v = self._floor[0]
        for n in range(IX_PS, IX_U):
            xs[n] = p_v + math.exp(min(xs[n], MAX_LOG_PRESSURE))
        ps = xs[IX_PS]
        p_atm, p_t = self.p_atm, self.p_tank
        dx = np.zeros(N_STATE)
        forces = [0.0, 0.0, 0.0]
        q_supply = 0.0
        to_tank = 0.0
        throttle = leak = friction_loss = stop_loss = compression = 0.0
        ext_leak_vol = compression_vol = 0.0
        stop_energy = 0.0
        cmd = command.tolist()
        for i in range(3):
            vc = self.valves[i]
            u, ud = xs[IX_U + i], xs[IX_UD + i]
            if vc.kind == 0:
                dx[IX_U + i] = ud
                dx[IX_UD + i] = laws.servo_spool_acceleration(u, ud, cmd[i], vc.omega, vc.zeta, vc.limit)
            else:
                dx[IX_U + i] = laws.solenoid_spool_rate(u, cmd[i], vc.threshold, vc.switching_time)
            pa, pb = xs[IX_P + 2 * i], xs[IX_P + 2 * i + 1]
            f_pa, f_at, f_pb, f_bt = laws.land_flows(u, ps, p_t, pa, pb, *vc.land_parameters)
            q_supply += f_pa + f_pb
            to_tank += f_at + f_bt
            throttle += (ps - pa) * f_pa + (pa - p_t) * f_at + (ps - pb) * f_pb + (pb - p_t) * f_bt
            if i < 2:
                area_a, area_b, rod_area, v0a, v0b, k_int, k_ext, rate, friction, (k_stop, lam_stop) = self._cyl[i]
                xi, vi = xs[i], xs[3 + i]
                stroke = self.strokes[i]
                va, vb = laws.chamber_volumes(xi, stroke, area_a, area_b, v0a, v0b)
                q_int = k_int * (pa - pb)
                q_ext = k_ext * (pb - p_atm)
                net_a = f_pa - f_at - q_int - area_a * vi
                net_b = f_pb - f_bt + q_int - q_ext + area_b * vi
                dx[IX_P + 2 * i] = laws.rate_factor(pa, *rate) / va * net_a
                dx[IX_P + 2 * i + 1] = laws.rate_factor(pb, *rate) / vb * net_b
                f_hyd = pa * area_a - pb * area_b - p_atm * rod_area
                f_fric = laws.cylinder_friction(vi, pa, pb, *friction)
                f_stop, e_stop, p_stop = laws.end_stop(xi, vi, stroke, k_stop, lam_stop)
                forces[i] = f_hyd - f_fric + f_stop
                leak += (pa - pb) * q_int + (pb - p_atm) * q_ext
                friction_loss += f_fric * vi
                stop_loss += p_stop
                stop_energy += e_stop
                ext_leak_vol += q_ext
                compression += (pa - p_atm) * net_a + (pb - p_atm) * net_b
                compression_vol += net_a + net_b
                if record is not None:
                    name = ("pitch", "swing")[i]
                    record[f"net_flow_{name}_a"] = net_a
                    record[f"net_flow_{name}_b"] = net_b
                    record[f"{name}_hydraulic_force"] = f_hyd
                    record[f"{name}_friction"] = f_fric
                    record[f"{name}_stop_force"] = f_stop
                    record[f"{name}_flow_a"] = f_pa - f_at
                    record[f"{name}_flow_b"] = f_pb - f_bt
            else:
                mot = self.motor
                omega = xs[5]
                q_disp = mot.displacement * omega
                q_int = mot.internal_leakage * (pa - pb)
                q_ea = mot.external_leakage * (pa - p_atm)
                q_eb = mot.external_leakage * (pb - p_atm)
                net_a = f_pa - f_at - q_int - q_ea - q_disp
                net_b = f_pb - f_bt + q_int - q_eb + q_disp
                dx[IX_P + 4] = laws.rate_factor(pa, *self._motor_rate) / mot.chamber_volume_a * net_a
                dx[IX_P + 5] = laws.rate_factor(pb, *self._motor_rate) / mot.chamber_volume_b * net_b
                t_hyd = mot.displacement * (pa - pb)
                t_fric = laws.motor_friction(omega, *self._motor_friction)
                forces[2] = t_hyd - t_fric
                leak += (pa - pb) * q_int + (pa - p_atm) * q_ea + (pb - p_atm) * q_eb
                friction_loss += t_fric * omega
                ext_leak_vol += q_ea + q_eb
                compression += (pa - p_atm) * net_a + (pb - p_atm) * net_b
                compression_vol += net_a + net_b
                if record is not None:
                    record["net_flow_motor_a"] = net_a
                    record["net_flow_motor_b"] = net_b
                    record["roll_hydraulic_torque"] = t_hyd
                    record["roll_friction"] = t_fric
                    record["roll_flow_a"] = f_pa - f_at
                    record["roll_flow_b"] = f_pb - f_bt
        sup = self.supply
        q_pump = laws.pump_flow(ps, *self._pump)
        q_relief = laws.relief_flow(ps, *self._relief)
        factor = laws.rate_factor(ps, *self._line_rate)
        acc = laws.accumulator_compliance(ps, *self._gas) if self._gas is not None else 0.0
        net_s = q_pump - q_relief - q_supply
        dzs = net_s / (sup.line_volume / factor + (ps - p_v) * acc)
        dx[IX_PS] = dzs
        line_flow = sup.line_volume * dzs / factor  # V·ṗ/β of the line
        compression += (ps - p_atm) * line_flow
        compression_vol += line_flow
        # Mechanics.
        s, sd = x[0:3], x[3:6]
        m_s, b_s, f_ext, qd = self.mechanics(t, s, sd)
        net = np.asarray(forces) + f_ext - b_s
        if self.held_axes:
            m_s, net = held_block(m_s, net, self.held_axes)
        sdd = _solve3(m_s, net)
        dx[0:3] = sd
        dx[3:6] = sdd
        damping_power = float(self.damping @ (qd * qd))
        ext_power = float(sd @ f_ext) + damping_power  # work of the loads and d(t); f_ext holds −B·q̇ too
        if self._base_terms is not None:  # the carrier's work on the wrist: v_b · (b_b + M_bw·S·s̈)
            v_b, b_b, m_bw_s = self._base_terms
            ext_power += float(v_b @ (b_b + m_bw_s @ sdd))
        q0 = N_CORE
        dx[q0 + 0] = (ps - p_atm) * q_pump
        dx[q0 + 1] = (ps - p_t) * q_relief
        dx[q0 + 2] = throttle
        dx[q0 + 3] = (p_t - p_atm) * (to_tank + q_relief)
        dx[q0 + 4] = leak
        dx[q0 + 5] = friction_loss + damping_power
        dx[q0 + 6] = stop_loss
        dx[q0 + 7] = compression
        dx[q0 + 8] = ext_power
        dx[q0 + 9] = q_pump
        dx[q0 + 10] = q_relief
        dx[q0 + 11] = to_tank
        dx[q0 + 12] = ext_leak_vol
        dx[q0 + 13] = compression_vol
        if record is not None:
            record.update(
                net_flow_supply=net_s,
                supply_flow=q_pump,
                relief_flow=q_relief,
                valve_supply_flow=q_supply,
                tank_flow=to_tank,
                stop_spring_energy=stop_energy,
                pitch_force=forces[0],
                swing_force=forces[1],
                roll_torque=forces[2],
            )
            for j in range(3):
                record[f"acceleration_{j}"] = float(sdd[j])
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
        total = 0.0
        for i, cyl in enumerate(self.cylinders):
            va, vb = cyl.chamber_volumes(float(x[i]), self.strokes[i])
            total += va + vb
        acc = self.supply.accumulator
        if acc is not None:
            total += acc.oil_volume(float(self.pressures(x)[0]))
        return total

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

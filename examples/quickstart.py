"""Quick start: load the wrist; its kinematics; its dynamics in joint space and in actuator space.

Run ``python examples/quickstart.py``. At one pose and motion it prints the tool point
and Jacobian, M(q), G(q) and the joint torques τ of the motion, then the same motion in
actuator space (cylinder strokes x1, x2 and the roll-motor angle θm) with the rod forces
and motor torque F that drive it. Two checks a user can read off: the joint → actuator →
joint round trip returns q, and F·ṡ = τ·q̇ (virtual work) for the URDF tree's forces;
the cylinders' own barrels and rods (bodies of their own) then add to F.
"""

from __future__ import annotations

import numpy as np

import wristdyn


def main() -> None:
    """Print the kinematics and dynamics of the shipped wrist at one pose and motion."""
    np.set_printoptions(precision=4, suppress=True)
    wrist = wristdyn.load()  # the shipped URDF, checked on loading
    q = np.radians([20.0, -15.0, 45.0])  # (alpha, beta, gamma) [rad]
    qd = np.array([0.3, -0.2, 1.0])  # [rad/s]
    qdd = np.array([1.0, 0.5, -2.0])  # [rad/s^2]

    print(wrist)
    print("tool point P in Σ0 [m]:", wrist.tool_position(q))
    print("tool Jacobian at P, rows [linear; angular]:\n", wrist.tool_jacobian(q))
    print("M(q) [kg.m^2]:\n", wrist.mass_matrix(q))
    print("G(q) [N.m]:", wrist.gravity(q))
    tau = wrist.inverse_dynamics(q, qd, qdd)
    print("tau = M qdd + C qd + G [N.m]:", tau)

    s = wrist.actuator_from_joint(q)  # (x1 [m], x2 [m], θm [rad])
    sd = wrist.actuator_velocity_from_joint(q, qd)
    sdd = wrist.actuator_acceleration_from_joint(q, qd, qdd)
    print("strokes and motor angle s [m, m, rad]:", s)
    arms = wrist.linkage.pitch.moment_arm(s[0]), wrist.linkage.swing.moment_arm(s[1])
    print(f"moment arms dL/dq of the pitch and swing cylinders: {arms[0]:.4f} m, {arms[1]:.4f} m")
    print(f"round trip |joint_from_actuator(s) - q| = {np.abs(wrist.joint_from_actuator(s) - q).max():.1e} rad")

    f_tree = wrist.actuator_forces(s, sd, sdd, cylinder_inertia=False)  # the URDF tree only
    f_full = wrist.actuator_forces(s, sd, sdd)  # barrels and rods as bodies too
    print("rod forces [N] and motor torque [N.m], URDF tree:", f_tree)
    print(f"power: F.sd = {f_tree @ sd:.6f} W, tau.qd = {tau @ qd:.6f} W")
    print("with the cylinders' own bodies:", f_full, "difference:", f_full - f_tree)


if __name__ == "__main__":
    main()

"""The same dynamics from MuJoCo and PyBullet on the same URDF, as ratios to Pinocchio in the same run.

Both are optional (``pip install 'wristdyn[bench]'``); a missing one is reported, not an error.
Before timing, each engine's mass matrix and inverse dynamics are checked against
Pinocchio at one pose (max |difference| printed), with the known traps handled:
MuJoCo's URDF import fuses fixed links and knows no armature (set by hand), PyBullet
has zero gravity by default and recomputes inertia unless told not to.

Usage: python benchmarks/bench_peers.py [--quick]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _timing import Row, per_call, write_results

import wristdyn


def _mujoco_rows(
    wrist: wristdyn.Wrist,
    q: np.ndarray,
    qd: np.ndarray,
    qdd: np.ndarray,
    number: int,
    repeat: int,
    pin_times: dict[str, float],
) -> list[Row]:
    try:
        import mujoco
    except ImportError:
        return [Row("MuJoCo", 0.0, note="pip install mujoco", missing="not installed")]
    m = mujoco.MjModel.from_xml_path(str(wrist.urdf_path))
    m.opt.gravity[:] = wrist.gravity_vector
    m.dof_armature[:] = wrist.model.armature
    m.dof_damping[:] = 0.0
    d = mujoco.MjData(m)
    d.qpos[:], d.qvel[:] = q, qd
    mujoco.mj_forward(m, d)  # computes qacc: set the acceleration for mj_rne afterwards
    d.qacc[:] = qdd
    full = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, full)
    res = np.zeros(m.nv)
    mujoco.mj_rne(m, d, 1, res)
    dm = np.abs(full - wrist.mass_matrix(q)).max()
    dtau = np.abs(res - wrist.inverse_dynamics(q, qd, qdd)).max()
    note = f"agrees with Pinocchio: max|dM| {dm:.1e}, max|dtau| {dtau:.1e} (mj_rne leaves out armature*qdd)"

    def mass() -> object:
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_crb(m, d)
        return d.M

    def rne() -> object:
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_comVel(m, d)
        mujoco.mj_rne(m, d, 1, res)
        return res

    def forward() -> object:
        mujoco.mj_forward(m, d)
        return d.qacc

    return [
        Row(
            "MuJoCo mass matrix (kinematics+comPos+crb)",
            per_call(mass, number=number, repeat=repeat),
            "pin.crba",
            pin_times["crba"],
            note,
        ),
        Row(
            "MuJoCo mj_rne (with kinematics, comVel)",
            per_call(rne, number=number, repeat=repeat),
            "pin.rnea",
            pin_times["rnea"],
        ),
        Row("MuJoCo mj_forward", per_call(forward, number=number, repeat=repeat), "pin.aba", pin_times["aba"]),
    ]


def _pybullet_rows(
    wrist: wristdyn.Wrist,
    q: np.ndarray,
    qd: np.ndarray,
    qdd: np.ndarray,
    number: int,
    repeat: int,
    pin_times: dict[str, float],
) -> list[Row]:
    try:
        import pybullet as pb
    except ImportError:
        return [Row("PyBullet", 0.0, note="pip install pybullet", missing="not installed")]
    client = pb.connect(pb.DIRECT)
    try:
        pb.setGravity(*wrist.gravity_vector.tolist(), physicsClientId=client)
        body = pb.loadURDF(
            str(wrist.urdf_path), useFixedBase=True, flags=pb.URDF_USE_INERTIA_FROM_FILE, physicsClientId=client
        )
        joints = range(pb.getNumJoints(body, physicsClientId=client))
        movable = [j for j in joints if pb.getJointInfo(body, j, physicsClientId=client)[2] != pb.JOINT_FIXED]
        # PyBullet gives every link without <inertial> 1 kg: our frame links (O1…O6, tool, floor_plate) would add
        # eight phantom kilograms. Zero them.
        for j in joints:
            if pb.getJointInfo(body, j, physicsClientId=client)[2] == pb.JOINT_FIXED:
                pb.changeDynamics(body, j, mass=0.0, localInertiaDiagonal=[0.0, 0.0, 0.0], physicsClientId=client)
        ql, qdl, qddl = q.tolist(), qd.tolist(), qdd.tolist()
        mass = np.array(pb.calculateMassMatrix(body, ql, physicsClientId=client))
        tau = np.array(pb.calculateInverseDynamics(body, ql, qdl, qddl, physicsClientId=client))
        # PyBullet knows no armature: compare against the model without it.
        no_arm = wrist.mass_matrix(q) - np.diag(wrist.model.armature)
        tau_ref = wrist.inverse_dynamics(q, qd, qdd) - wrist.model.armature * qdd
        note = (
            f"{len(movable)} joints; vs Pinocchio without armature: max|dM| {np.abs(mass - no_arm).max():.1e}, "
            f"max|dtau| {np.abs(tau - tau_ref).max():.1e}"
        )

        def mass() -> object:
            return pb.calculateMassMatrix(body, ql, physicsClientId=client)

        rows = [
            Row(
                "PyBullet calculateMassMatrix",
                per_call(mass, number=number, repeat=repeat),
                "pin.crba",
                pin_times["crba"],
                note,
            ),
            Row(
                "PyBullet calculateInverseDynamics",
                per_call(
                    lambda: pb.calculateInverseDynamics(body, ql, qdl, qddl, physicsClientId=client),
                    number=number,
                    repeat=repeat,
                ),
                "pin.rnea",
                pin_times["rnea"],
            ),
        ]
    finally:
        pb.disconnect(client)
    return rows


def main(argv: list[str] | None = None) -> list[Row]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats (CI)")
    args = parser.parse_args(argv)
    number, repeat = (200, 3) if args.quick else (5000, 7)
    wrist = wristdyn.load()
    model, data = wrist.model, wrist.model.createData()
    rng = np.random.default_rng(1)
    q = np.array([0.31, -0.22, 0.7])
    qd, qdd = rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3)
    qp = wrist.pinocchio_configuration(q)
    tau = wrist.inverse_dynamics(q, qd, qdd)
    pin_times = {
        "crba": per_call(lambda: pin.crba(model, data, qp), number=number, repeat=repeat),
        "rnea": per_call(lambda: pin.rnea(model, data, qp, qd, qdd), number=number, repeat=repeat),
        "aba": per_call(lambda: pin.aba(model, data, qp, qd, tau), number=number, repeat=repeat),
    }
    rows = [Row(f"Pinocchio {k}", v) for k, v in pin_times.items()]
    rows += _mujoco_rows(wrist, q, qd, qdd, number, repeat, pin_times)
    rows += _pybullet_rows(wrist, q, qd, qdd, number, repeat, pin_times)
    write_results("peers", "Peers on the same URDF: MuJoCo and PyBullet vs Pinocchio (Python calls, same run)", rows)
    return rows


if __name__ == "__main__":
    main()

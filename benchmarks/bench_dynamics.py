"""Per-call cost of every public dynamics function next to the raw Pinocchio call it wraps.

Loads the wrist once, draws inputs outside the timed loop, reports the median of
repeats and the ratio wrapper / raw measured in the same run.

Usage: python benchmarks/bench_dynamics.py [--quick]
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


def main(argv: list[str] | None = None) -> list[Row]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats (CI)")
    args = parser.parse_args(argv)
    number, repeat = (200, 3) if args.quick else (5000, 7)
    wrist = wristdyn.load()
    model, data = wrist.model, wrist.model.createData()
    rng = np.random.default_rng(0)
    q = np.array([0.31, -0.22, 0.7])
    qd, qdd, tau = rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3), rng.uniform(-5, 5, 3)
    qp = wrist.pinocchio_configuration(q)
    tool = wrist.tool_frame_id
    s = wrist.actuator_from_joint(q)
    sd = rng.uniform(-0.05, 0.05, 3)
    pitch = wrist.linkage.pitch
    cb = wrist.cylinder_bodies
    assert cb is not None
    y, big_s, _ = cb.coordinates(s)
    aug_data = cb.model.createData()

    def raw_jac() -> object:
        return pin.computeFrameJacobian(model, data, qp, tool, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)

    def raw_fk_tool() -> object:
        # The position itself, as a user of raw Pinocchio reads it: the SE3's translation.
        pin.forwardKinematics(model, data, qp)
        return pin.updateFramePlacement(model, data, tool).translation

    def raw_actuator() -> object:
        pin.crba(cb.model, aug_data, y)
        pin.computeCoriolisMatrix(cb.model, aug_data, y, big_s @ sd)
        return pin.computeGeneralizedGravity(cb.model, aug_data, y)

    cases = [
        ("mass_matrix", lambda: wrist.mass_matrix(q), "pin.crba", lambda: pin.crba(model, data, qp)),
        (
            "coriolis_matrix",
            lambda: wrist.coriolis_matrix(q, qd),
            "pin.computeCoriolisMatrix",
            lambda: pin.computeCoriolisMatrix(model, data, qp, qd),
        ),
        (
            "gravity",
            lambda: wrist.gravity(q),
            "pin.computeGeneralizedGravity",
            lambda: pin.computeGeneralizedGravity(model, data, qp),
        ),
        (
            "inverse_dynamics",
            lambda: wrist.inverse_dynamics(q, qd, qdd),
            "pin.rnea",
            lambda: pin.rnea(model, data, qp, qd, qdd),
        ),
        (
            "forward_dynamics",
            lambda: wrist.forward_dynamics(q, qd, tau),
            "pin.aba",
            lambda: pin.aba(model, data, qp, qd, tau),
        ),
        ("tool_jacobian", lambda: wrist.tool_jacobian(q), "pin.computeFrameJacobian", raw_jac),
        ("tool_position", lambda: wrist.tool_position(q), "pin FK+updateFramePlacement+.translation", raw_fk_tool),
        (
            "actuator_dynamics (cylinder bodies)",
            lambda: wrist.actuator_dynamics(s, sd),
            "crba+coriolis+gravity (augmented)",
            raw_actuator,
        ),
        (
            "actuator_dynamics (URDF tree)",
            lambda: wrist.actuator_dynamics(s, sd, cylinder_inertia=False),
            "pin.crba+coriolis+gravity",
            lambda: (
                pin.crba(model, data, qp),
                pin.computeCoriolisMatrix(model, data, qp, qd),
                pin.computeGeneralizedGravity(model, data, qp),
            ),
        ),
        ("linkage.pitch.angle (scalar)", lambda: pitch.angle(0.03), "", None),
        ("linkage.pitch.ratio (scalar)", lambda: pitch.ratio(0.03), "", None),
        ("joint_from_actuator", lambda: wrist.joint_from_actuator(s), "", None),
        ("actuator_from_joint", lambda: wrist.actuator_from_joint(q), "", None),
    ]
    rows = []
    for name, fn, base_name, base in cases:
        t = per_call(fn, number=number, repeat=repeat)
        tb = per_call(base, number=number, repeat=repeat) if base is not None else 0.0
        target = "" if base is None else ("within 2x + 1 us" if t <= 2 * tb + 1e-6 else "over 2x + 1 us")
        rows.append(Row(name, t, base_name, tb, target))
    write_results("dynamics", "Per-call cost: wristdyn wrapper vs raw Pinocchio (same run)", rows)
    return rows


if __name__ == "__main__":
    main()

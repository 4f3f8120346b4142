"""The one-cylinder test rig: the wrist's drivers on a boom lifted by one cylinder (issue 12: any actuator list).

Run ``python examples/one_cylinder_rig.py``. The rig (:mod:`wristdyn.model.rig`) is a 1 m, 30 kg boom on
one revolute joint, lifted by a 40/22 mm cylinder across a triangle linkage, built from its own small URDF;
``CompiledPlant.of_mechanism`` packs it for the same compiled engine as the wrist. It holds its static
equilibrium, then steps 0.2 → 0.4 rad under the built-in PID (``run_compiled``, one gain per actuator),
and the energy and oil balances of the run close. ``WRISTDYN_EXAMPLES_QUICK=1`` shortens the run.
"""

from __future__ import annotations

import numpy as np
from _common import QUICK

from wristdyn.control.controller import PIDController, PIDGains
from wristdyn.model.rig import one_cylinder_rig
from wristdyn.sim.compiled import as_result, compiled_equilibrium, run_compiled
from wristdyn.sim.compiled_plant import CompiledPlant
from wristdyn.sim.timing import Integration, timing


def main() -> None:
    """Build the rig, find its equilibrium, step it under PID and print the balances."""
    rig = one_cylinder_rig()
    cplant = CompiledPlant.of_mechanism(rig)
    linkage = rig.linkages[0]
    print(
        f"rig: {rig.n} actuator {rig.names[0]!r} on joint {rig.joint_names[0]!r}, stroke S = {linkage.stroke_max:.4f} m"
    )
    q0 = np.array([0.2])
    x0, u0 = compiled_equilibrium(cplant, rig.actuator_from_joint(q0))
    force: dict[str, float] = {}
    cplant.rhs(0.0, x0, u0, force)
    print(f"holding force at q = 0.2 rad [N]: {force['lift_force']:.2f}")
    duration = 0.6 if QUICK else 1.5
    grid = timing(duration)
    t = np.arange(grid.n_base + 1) * grid.base
    q_ref = np.where(t > 0.05, 0.4, 0.2)[:, None]
    reference = np.hstack([q_ref, np.zeros_like(q_ref), np.zeros_like(q_ref)])
    controller = PIDController(None, gains=[PIDGains(kp=8.0, ki=24.0, kd=0.01)])
    out = run_compiled(
        cplant, x0, u0, q0, reference, duration, controller=controller, integration=Integration(tolerance=1e-9)
    )
    result = as_result(cplant, out)
    print(f"final angle [rad]: {result.q[-1, 0]:.5f} (reference 0.4)")
    energy, volume = result.energy_balance(), result.volume_balance()
    print(f"pump energy [J]: {energy['pump']:.3f}")
    print(f"energy balance relative residual: {energy['relative_residual']:.3e}")
    print(f"oil volume balance relative residual: {volume['relative_residual']:.3e}")


if __name__ == "__main__":
    main()

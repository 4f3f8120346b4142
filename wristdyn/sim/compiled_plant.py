"""A :class:`~wristdyn.sim.plant.Plant` packed for the compiled engine (:class:`CompiledPlant`)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from ..control.controller import AngleSensors, PIDController, PIDGains
from ..errors import UsageError
from ..state import (
    N_OUTPUTS,
    N_STATE,
    OUTPUT_NAMES,
)
from .base_motion import SampledBase
from .entries import entry
from .kernels import _kernels, _moving_root_kernels, _payload_between
from .packing import _load_vector, pack_controller, pack_plant

if TYPE_CHECKING:
    from ..model.wrist import Wrist
    from .plant import Plant


class CompiledPlant:
    """A :class:`~wristdyn.sim.plant.Plant` packed for the compiled engine.

    Attributes:
        plant: The Python plant it was packed from (the reference).
        unloaded: The wrist whose generated kernels are used (without payload).
        payload: The point mass at P that the plant carries beyond ``unloaded`` [kg].
        f_tool: The constant load at P (3,) or (6,) (its value at t = 0), or None.
        disturbance: The constant joint torques (3,) [N.m] (the value at t = 0), or None.
        params: The packed plant row (:func:`pack_plant`).
        ints: The augmented model's indices (``I_*`` offsets).
    """

    def __init__(
        self,
        plant: Plant,
        *,
        f_tool: Any = None,
        unloaded: Wrist | None = None,
        payload: float | None = None,
        disturbance: Any = None,
    ) -> None:
        """Pack a plant.

        Args:
            plant: The plant (its wrist with or without cylinder bodies).
            f_tool: The constant value of ``plant.f_tool``: force (3,) [N] or wrench
                (6,) at P, Σ0 axes (for a time-varying one, its value at t = 0: the driver
                writes each period's start and slope). Required when the plant has an f_tool.
            unloaded: The wrist without payload, if ``plant.wrist`` is
                ``unloaded.with_payload(m)``: the payload m is then found and added as data
                through a unit-payload kernel, so every payload shares the kernels of
                ``unloaded`` (compiled once). None: kernels of ``plant.wrist`` itself (a
                payload already in it is compiled in: a new payload compiles new kernels).
            payload: The payload [kg] that ``plant.wrist`` carries beyond ``unloaded``
                (simulate()'s ``payload``). It is checked against the models and used as
                given (the models' mass difference carries round-off); None: inferred.
            disturbance: The value of ``plant.disturbance`` at t = 0, joint torques (3,)
                [N.m], as f_tool. Required when the plant has a disturbance.

        A plant on a moving base (``plant.base_motion``) is packed with the moving-root kernels and its
        base at t = 0 (the driver writes each control period's, :mod:`wristdyn.sim.base_motion`).

        Raises:
            ParameterError: If the configuration cannot be compiled (see
                :func:`unsupported_reason`), ``f_tool`` or ``disturbance`` does not match the
                plant's at t = 0, or ``plant.wrist`` is not ``unloaded`` plus a point mass at P.
        """
        load = _load_vector(f_tool)
        torques = _load_vector(disturbance, "disturbance", (3,))
        for name, given, function in (("f_tool", load, plant.f_tool), ("disturbance", torques, plant.disturbance)):
            if (function is None) != (given is None):
                value = None if given is None else given.tolist()
                raise UsageError(name, value, f"the value of plant.{name} at t = 0")
            if given is not None and function is not None:
                probe = np.asarray(function(0.0), dtype=float)
                if probe.shape != given.shape or not np.array_equal(probe, given):
                    raise UsageError(name, given.tolist(), f"plant.{name}'s value {probe.tolist()} at t = 0")
        base = unloaded if unloaded is not None else plant.wrist
        found = _payload_between(plant.wrist, base)
        if found is None:
            raise UsageError("unloaded", "another wrist", "the plant's wrist without its tool-point payload")
        if payload is not None:
            if not (math.isfinite(payload) and abs(payload - found) <= 1e-12 * max(1.0, abs(payload))):
                raise UsageError("payload", payload, f"the payload the models differ by ({found} kg)")
            found = float(payload)
        self.plant = plant
        self.unloaded = base
        self.payload: float = found
        self.f_tool = load
        self.disturbance = torques
        self.base_motion = getattr(plant, "base_motion", None)
        """The plant's base motion (None: a fixed base); with one, the moving-root kernels (base_motion.py)."""
        self.kernels = _kernels(base) if self.base_motion is None else _moving_root_kernels(base)
        self.params = pack_plant(base, plant.hydraulics, load, found, torques, plant.held_axes)
        self.ints = self.kernels.ints
        if self.base_motion is not None:  # the base at t = 0, held (the driver packs each period's)
            SampledBase(self.params, self.base_motion, plant.world_gravity)

    def _fixed_base_only(self, what: str) -> None:
        if self.base_motion is not None:
            raise UsageError(what, "on a moving base", "a fixed base (on a moving base: the Python plant's)")

    def _args(self) -> tuple[Any, ...]:
        k = self.kernels
        return k.dynamics, k.payload_dynamics, k.frame_jacobian, k.model

    def rhs(self, t: float, x: np.ndarray, command: np.ndarray, record: dict[str, float] | None = None) -> np.ndarray:
        """dx/dt, as :meth:`Plant.rhs <wristdyn.sim.plant.Plant.rhs>` (for tests and diagnostics: slow per call).

        Args:
            t: Time [s].
            x: State (N_STATE,).
            command: Spool commands (3,) [-].
            record: If given, filled with the algebraic outputs (:data:`OUTPUT_NAMES`).

        Returns:
            dx/dt (N_STATE,).
        """
        dx = np.zeros(N_STATE)
        out = np.zeros(N_OUTPUTS)
        state = np.ascontiguousarray(x, dtype=float)
        cmd = np.ascontiguousarray(command, dtype=float)
        k = self.kernels
        entry("rhs")(
            k.dynamics, k.payload_dynamics, k.frame_jacobian, self.params, self.ints, float(t), state, cmd, dx, out
        )
        if record is not None:
            record.update(zip(OUTPUT_NAMES, out.tolist(), strict=True))
        return dx

    def required_forces(self, s0: np.ndarray) -> np.ndarray:
        """The forces / torque the actuators must give at rest at s0, b_s − F_ext from the kernels [N, N, N.m].

        What the mechanics contributes to the equilibrium (:func:`compiled_equilibrium`).

        Args:
            s0: Actuator coordinates [m, m, rad].
        """
        self._fixed_base_only("required_forces")
        out = np.zeros(3)
        entry("required_forces")(*self._args(), self.params, self.ints, np.ascontiguousarray(s0, dtype=float), out)
        return out

    def controller_parameters(self, controller: PIDController | None, sensors: AngleSensors | None) -> np.ndarray:
        """Pack a PIDController (and sensors) for this plant (:func:`pack_controller`).

        Args:
            controller: The controller, or None (open loop).
            sensors: The sensors, or None.

        Raises:
            ParameterError: If the controller's feedforward model is not this plant's
                wrist with some payload at P.
        """
        if controller is None:
            return pack_controller((PIDGains(kp=0.0),) * 3, sensors=sensors)
        ff_payload = 0.0
        if controller.feedforward:
            assert controller.wrist is not None
            if controller.wrist is self.plant.wrist:
                ff_payload = self.payload
            else:
                found = _payload_between(controller.wrist, self.unloaded)
                if found is None:
                    raise UsageError(
                        "controller.wrist", "another model", "the plant's wrist, with or without a payload at P"
                    )
                ff_payload = found
        return pack_controller(
            controller.gains,
            feedforward=controller.feedforward,
            hydraulics=controller.hydraulics,
            wrist=controller.wrist if controller.feedforward else None,
            payload=ff_payload,
            sensors=sensors,
        )

    def feedforward(self, controller: PIDController, references: np.ndarray) -> np.ndarray:
        """The compiled PIDController.feedforward_command of reference rows (tests).

        Args:
            controller: A PIDController with feedforward.
            references: (n, 9) rows (q, q̇, q̈) [rad, rad/s, rad/s^2].

        Returns:
            (n, 3) feedforward openings [-].
        """
        self._fixed_base_only("feedforward")
        refs = np.ascontiguousarray(references, dtype=float).reshape(-1, 9)
        out = np.zeros(3 * len(refs))
        k = self.kernels
        kp = self.controller_parameters(controller, None)
        entry("feedforward")(k.dynamics, k.payload_dynamics, k.model, self.params, self.ints, kp, refs, out)
        return out.reshape(-1, 3)

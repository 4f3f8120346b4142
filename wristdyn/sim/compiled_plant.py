"""A plant packed for the compiled engine (:class:`CompiledPlant`): a wrist's Plant, or any mechanism."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from ..control.controller import AngleSensors, PIDController, PIDGains
from ..errors import InputShapeError, ModelError, UsageError
from ..hydraulics.layout import has_load_sensing
from ..model.mechanism import Mechanism, wrist_mechanism
from ..state import (
    CYLINDER_OUTPUT_FIELDS,
    MOTOR_OUTPUT_NAMES,
    OUTPUT_NAMES,
    SUPPLY_OUTPUT_NAMES,
    WRIST_ACTUATOR_NAMES,
    StateOffsets,
    state_offsets,
    state_scales,
)
from .base_motion import SampledBase
from .entries import entry
from .kernels import _kernels, _moving_root_kernels, _payload_between
from .packing import G_CIRCUIT, PlantOffsets, _load_vector, pack_controller, pack_mechanism, plant_offsets
from .plant import stroke_limits

if TYPE_CHECKING:
    from ..model.wrist import Wrist
    from .plant import Plant


def output_names(mechanism: Mechanism) -> tuple[str, ...]:
    """The names of the rhs's algebraic outputs of a mechanism (the wrist's: :data:`~wristdyn.state.OUTPUT_NAMES`).

    A cylinder's block is :data:`~wristdyn.state.CYLINDER_OUTPUT_FIELDS` formatted with its name, a motor's
    :data:`~wristdyn.state.MOTOR_OUTPUT_NAMES` prefixed by it; then the supply outputs, ``<name>_force``
    and ``acceleration_<k>`` per actuator.
    """
    if mechanism.names == WRIST_ACTUATOR_NAMES and mechanism.motors == (False, False, True):
        return OUTPUT_NAMES
    names: list[str] = []
    for a in mechanism.actuators:
        names += (
            [f"{a.name}:{f}" for f in MOTOR_OUTPUT_NAMES]
            if a.is_motor
            else [f.format(a.name) for f in CYLINDER_OUTPUT_FIELDS]
        )
    names += SUPPLY_OUTPUT_NAMES
    names += [f"{name}_force" for name in mechanism.names]
    names += [f"acceleration_{k}" for k in range(mechanism.n)]
    return tuple(names)


class CompiledPlant:
    """A plant packed for the compiled engine: a wrist's :class:`~wristdyn.sim.plant.Plant`, or any mechanism.

    Build one from a Plant (``CompiledPlant(plant, ...)``, the wrist) or from a
    :class:`~wristdyn.model.mechanism.Mechanism` (:meth:`of_mechanism`, e.g. the test rig of
    :mod:`wristdyn.model.rig`); both run through the same drivers.

    Attributes:
        plant: The Python plant it was packed from (the reference), or None (built from a mechanism).
        unloaded: The wrist whose generated kernels are used (without payload), or None (a mechanism).
        mechanism: The mechanism it was packed from (the wrist's: ``wrist_mechanism(unloaded, hydraulics)``).
        payload: The point mass at P that the plant carries beyond ``unloaded`` [kg].
        f_tool: The constant load at P (3,) or (6,) (its value at t = 0), or None.
        disturbance: The constant joint torques (n,) [N.m] (the value at t = 0), or None.
        held_axes: The actuators held fixed.
        params: The packed plant row (:func:`~wristdyn.sim.packing.pack_mechanism`), then the generated kernels'
            model numbers (``kernels.plant_row``: ``I_KERNEL_CONSTANTS`` in the int row).
        ints: The model's indices and the rows' offsets (``I_*``).
        offsets: The packed plant row's layout (:func:`~wristdyn.sim.packing.plant_offsets`).
        state: The state layout (:func:`~wristdyn.state.state_offsets` (n)).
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
                ``unloaded``. None: kernels of ``plant.wrist`` itself (a payload already in
                its model is in the kernels' numbers; the compiled kernels are shared all the same).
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
        self.plant: Plant | None = plant
        self.unloaded: Wrist | None = base
        self.base_motion = getattr(plant, "base_motion", None)
        """The plant's base motion (None: a fixed base); with one, the moving-root kernels (base_motion.py)."""
        self.kernels = _kernels(base) if self.base_motion is None else _moving_root_kernels(base)
        self.ints = self.kernels.ints
        self._setup(wrist_mechanism(base, plant.hydraulics), load, found, torques, tuple(plant.held_axes))
        if self.base_motion is not None:  # the base at t = 0 (the driver packs each period's)
            SampledBase(self.params, self.base_motion, plant.world_gravity)

    @classmethod
    def of_mechanism(
        cls,
        mechanism: Mechanism,
        *,
        f_tool: Any = None,
        payload: float = 0.0,
        disturbance: Any = None,
        held_axes: tuple[int, ...] = (),
    ) -> CompiledPlant:
        """Pack a mechanism (no Python Plant behind it: the rig of :mod:`wristdyn.model.rig`, any actuator list).

        Args:
            mechanism: The mechanism without payload.
            f_tool: Constant force (3,) [N] or wrench (6,) at its tool frame, world axes, or None.
            payload: Point mass at the tool frame [kg] (added through the unit-payload kernel).
            disturbance: Constant joint torques (n,) [N.m], or None.
            held_axes: Actuators held fixed.

        Raises:
            ParameterError: On a bad load, payload or held axis.
        """
        out = cls.__new__(cls)
        out.plant = None
        out.unloaded = None
        out.base_motion = None
        out.kernels = _kernels(mechanism)
        out.ints = out.kernels.ints
        out._setup(
            mechanism,
            _load_vector(f_tool),
            float(payload),
            _load_vector(disturbance, "disturbance", (mechanism.n,)),
            tuple(held_axes),
        )
        return out

    def _fixed_base_only(self, what: str) -> None:
        if self.base_motion is not None:
            raise UsageError(what, "on a moving base", "a fixed base (on a moving base: the Python plant's)")

    def _setup(
        self,
        mechanism: Mechanism,
        load: np.ndarray | None,
        payload: float,
        torques: np.ndarray | None,
        held: tuple[int, ...],
    ) -> None:
        """The packed row (the kernels' numbers appended: set ``self.kernels`` first) and the layouts of a mechanism."""
        self.mechanism = mechanism
        self.payload = payload
        self.f_tool = load
        self.disturbance = torques
        self.held_axes = held
        self.params = self.kernels.plant_row(pack_mechanism(mechanism, load, payload, torques, held))
        self.offsets: PlantOffsets = plant_offsets(mechanism.n, len(mechanism.linkages))
        load_sensing = has_load_sensing(self.params, G_CIRCUIT)
        self.state: StateOffsets = state_offsets(mechanism.n, load_sensing)
        self.output_names = output_names(mechanism)
        self.scales = state_scales(mechanism.motors, load_sensing)
        """The absolute-tolerance scale of each state."""
        self.stroke_ranges = tuple(
            stroke_limits(a.linkage, a.drive.element)  # type: ignore[arg-type]  # a cylinder (Mechanism checks it)
            for a in mechanism.actuators
            if a.linkage is not None
        )
        """Each cylinder's extended stroke range (lo, hi) [m] (``C_LOW``, ``C_HIGH``), in actuator order."""

    @property
    def n(self) -> int:
        """Number of actuators."""
        return self.mechanism.n

    def actuator_from_joint(self, q: np.ndarray) -> np.ndarray:
        """Actuator coordinates (n,) of joint angles q (n,) [rad] (the wrist's own conversion for a wrist plant)."""
        if self.unloaded is not None:
            return self.unloaded.actuator_from_joint(q)
        return self.mechanism.actuator_from_joint(q)

    def state_problem(self, state: np.ndarray) -> str | None:
        """What is wrong with a state (non-finite, a pressure, a stroke naming its actuator), or None."""
        if self.plant is not None:
            return self.plant.check_stroke_state(state)
        if not np.all(np.isfinite(state)):
            return "the state became non-finite"
        return self.mechanism.stroke_problem(state, self.stroke_ranges)

    def _args(self) -> tuple[Any, ...]:
        k = self.kernels
        return k.dynamics, k.payload_dynamics, k.frame_jacobian, k.model

    def rhs(self, t: float, x: np.ndarray, command: np.ndarray, record: dict[str, float] | None = None) -> np.ndarray:
        """dx/dt, as :meth:`Plant.rhs <wristdyn.sim.plant.Plant.rhs>` (for tests and diagnostics: slow per call).

        Args:
            t: Time [s].
            x: State (``self.state.length``,).
            command: Spool commands (n,) [-].
            record: If given, filled with the algebraic outputs (:attr:`output_names`).

        Returns:
            dx/dt (``self.state.length``,).

        Raises:
            InputShapeError: If x or command has the wrong shape.
        """
        state = np.ascontiguousarray(x, dtype=float)
        cmd = np.ascontiguousarray(command, dtype=float)
        if state.shape != (self.state.length,) or cmd.shape != (self.n,):
            raise InputShapeError("x", state.shape, f"({self.state.length},) with command ({self.n},)")
        dx = np.zeros(self.state.length)
        out = np.zeros(len(self.output_names))
        k = self.kernels
        entry("rhs")(
            k.dynamics, k.payload_dynamics, k.frame_jacobian, self.params, self.ints, float(t), state, cmd, dx, out
        )
        if record is not None:
            record.update(zip(self.output_names, out.tolist(), strict=True))
        return dx

    def required_forces(self, s0: np.ndarray) -> np.ndarray:
        """The forces / torque the actuators must give at rest at s0, b_s − F_ext from the kernels [N, N, N.m].

        What the mechanics contributes to the equilibrium (:func:`compiled_equilibrium`).

        Args:
            s0: Actuator coordinates (n,) [m or rad].
        """
        self._fixed_base_only("required_forces")
        out = np.zeros(self.n)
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
            UsageError: If the controller has not one gain per actuator, or feedforward on a mechanism
                without a wrist.
        """
        if controller is None:
            return pack_controller((PIDGains(kp=0.0),) * self.n, sensors=sensors)
        if len(controller.gains) != self.n:
            raise UsageError("controller.gains", len(controller.gains), f"{self.n} PIDGains, one per actuator")
        ff_payload = 0.0
        if controller.feedforward:
            if self.plant is None or self.unloaded is None:
                raise ModelError("controller.feedforward", True, "False for a mechanism without a wrist model")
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
            references: (m, 3n) rows (q, q̇, q̈) [rad, rad/s, rad/s^2].

        Returns:
            (m, n) feedforward openings [-].
        """
        self._fixed_base_only("feedforward")
        n = self.n
        refs = np.ascontiguousarray(references, dtype=float).reshape(-1, 3 * n)
        out = np.zeros(n * len(refs))
        k = self.kernels
        kp = self.controller_parameters(controller, None)
        entry("feedforward")(k.dynamics, k.payload_dynamics, k.model, self.params, self.ints, kp, refs, out)
        return out.reshape(-1, n)

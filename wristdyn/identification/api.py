"""``wristdyn.identify(wrist, log, …)``: the model of a real wrist from its logged sensors, in one call.

Practice in hydraulic manipulators, in two stages:

1. the rigid body and the friction from the forces the chamber pressures push with
   (:func:`~wristdyn.identification.inertial.fit_inertial`: linear least squares on the regressor, or a small
   nonlinear fit for a payload at P);
2. the hydraulic parameters from the pressure dynamics (:func:`~wristdyn.identification.hydraulic.fit_hydraulic`:
   the logged valve commands replayed through the compiled engine from the logged states, nonlinear least
   squares), on the wrist and circuit stage 1 identified.

:class:`Identification` holds both fits' estimates (name → value, unit, standard error), writes a text
report and the measured-vs-predicted figures, and :meth:`Identification.apply` gives the identified
``(wrist, hydraulics)``, which :func:`~wristdyn.simulate` takes directly.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ArgumentTypeError, MissingDependencyError, UsageError
from ..hydraulics.system import HydraulicParameters, default_hydraulics
from ..model.wrist import Wrist
from .hydraulic import GROUPS, HydraulicFit, Replay, field_value, fit_hydraulic, parameter_names, replay
from .inertial import WHAT as INERTIAL_WHAT
from .inertial import Estimate, InertialFit, fit_inertial
from .log import Log

DEFAULT_WHAT = ("payload", "friction", "bulk_modulus", "rated_flow", "leakage")
"""What :func:`identify` fits by default: a payload at P, the seal and motor friction, then the hydraulics."""
PLOT_HINT = "identify's figures need matplotlib: install it with `pip install 'wristdyn[plot]'` (or matplotlib)"
_PARTS = {"pitch": "pitch_cylinder", "swing": "swing_cylinder", "motor": "roll_motor"}
"""The inertial fit's friction names (``pitch.coulomb_friction``) → the circuit part holding the field."""


def _split(what: Sequence[str]) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """``what`` as (the inertial fit's items, the hydraulic fit's items), in the given order.

    Raises:
        UsageError: For an empty what.
        UnknownNameError: For a name neither fit knows.
    """
    items = (what,) if isinstance(what, str) else tuple(str(w) for w in what)
    if not items:
        raise UsageError("what", what, f"one or more of {', '.join((*INERTIAL_WHAT, *GROUPS))}")
    mechanical = tuple(w for w in items if w in INERTIAL_WHAT)
    hydraulic = tuple(w for w in items if w not in INERTIAL_WHAT)
    if hydraulic:
        parameter_names(hydraulic)  # the unknown-name check, naming both fits' choices
    return mechanical, hydraulic


def nominal_value(name: str, wrist: Wrist, hydraulics: HydraulicParameters) -> float | None:
    """The value an estimate's parameter had in the model the fit started from (None if not a field).

    Args:
        name: An estimate's name (``payload.mass``, ``pitch.coulomb_friction``, ``fluid.bulk_modulus``, …).
        wrist: The nominal wrist (a payload starts at 0 on it).
        hydraulics: The nominal circuit.
    """
    part, _, attribute = name.partition(".")
    if part == "payload":
        return 0.0
    if part in _PARTS and hasattr(getattr(hydraulics, _PARTS[part]), attribute):
        return float(getattr(getattr(hydraulics, _PARTS[part]), attribute))
    if hasattr(hydraulics, part) and hasattr(getattr(hydraulics, part), attribute):
        return field_value(hydraulics, name)
    return None


@dataclass(frozen=True)
class Identification:
    """The identified model of a wrist (:func:`identify`).

    Attributes:
        estimates: Name → :class:`~wristdyn.identification.inertial.Estimate` (value, unit, standard error) of
            both fits: ``payload.mass``, ``pitch.coulomb_friction``, …, ``fluid.bulk_modulus``,
            ``pitch_valve.rated_flow``, ….
        wrist: The nominal wrist the identification started from.
        hydraulics: The nominal circuit.
        log: The log it was fitted on.
        inertial: The rigid-body and friction fit (None if not asked for).
        hydraulic: The hydraulic fit (None if not asked for).
        wall_time: Time both fits took [s].
    """

    estimates: dict[str, Estimate]
    wrist: Wrist
    hydraulics: HydraulicParameters
    log: Log
    inertial: InertialFit | None
    hydraulic: HydraulicFit | None
    wall_time: float
    _applied: list[tuple[Wrist, HydraulicParameters]] = field(default_factory=list, repr=False, compare=False)

    def apply(self) -> tuple[Wrist, HydraulicParameters]:
        """The identified ``(wrist, hydraulics)``: a payload as a mass at P in the wrist, the rest as circuit fields.

        Returns:
            A new Wrist (the nominal one with the identified payload) and HydraulicParameters with the
            identified friction, bulk modulus, valve gains and leakages (every other field nominal).

        Raises:
            UsageError: For a ``"base"`` inertial fit (base parameters do not determine the bodies).
        """
        if not self._applied:
            wrist, hydraulics = self.wrist, self.hydraulics
            if self.inertial is not None:
                wrist, hydraulics = self.inertial.apply(wrist, hydraulics)
            if self.hydraulic is not None:
                hydraulics = self.hydraulic.apply(hydraulics)
            self._applied.append((wrist, hydraulics))
        return self._applied[0]

    def report(self) -> str:
        """A text report: every estimate against its nominal value, each fit's conditioning and residuals."""
        log = self.log
        lines = [
            "wristdyn identification",
            f"log: {log.source or 'in memory'}, {len(log)} samples over {log.duration:.3f} s",
            *(f"  {note}" for note in log.notes),
            "",
            f"{'parameter':<34} {'estimate':>12} {'std error':>10} {'rel':>7} {'nominal':>12}  unit",
        ]
        for name, e in self.estimates.items():
            nominal = nominal_value(name, self.wrist, self.hydraulics)
            rel = f"{100 * e.std_error / abs(e.value):6.2f}%" if e.value else "      -"
            shown = "-" if nominal is None else f"{nominal:12.5g}"
            lines.append(f"{name:<34} {e.value:12.5g} {e.std_error:10.3g} {rel:>7} {shown:>12}  {e.unit}")
        if self.inertial is not None:
            fit = self.inertial
            rms = ", ".join(f"{v:.3g}" for v in np.asarray(fit.rms_residual).ravel())
            lines += [
                "",
                f"inertial fit ({', '.join(fit.what)}, friction {fit.friction}): condition number "
                f"{fit.condition_number:.3g}, force residual RMS [N, N, N.m] {rms}",
                f"  not identifiable: {', '.join(fit.unidentifiable) or 'none'}",
                *(f"  {note}" for note in fit.notes),
            ]
        if self.hydraulic is not None:
            fit_h = self.hydraulic
            lines += [
                "",
                f"hydraulic fit: {len(fit_h.windows)} windows of {fit_h.windows[0][1] - fit_h.windows[0][0]:.3f} s "
                f"replayed open loop from the logged states; condition number {fit_h.condition_number:.3g}",
                f"  pressure residual RMS {fit_h.rms_before / 1e3:.1f} kPa (nominal) -> "
                f"{fit_h.rms_after / 1e3:.1f} kPa (identified)",
                f"  {fit_h.evaluations} replays in {fit_h.wall_time:.1f} s; {fit_h.message}",
                f"  not identifiable (relative std error > 50 %): {', '.join(fit_h.unidentifiable) or 'none'}",
            ]
        lines.append(f"\ntotal time {self.wall_time:.1f} s")
        return "\n".join(lines)

    def predicted(self, log: Log | None = None, *, identified: bool = True) -> Replay:
        """A model's replay of a log (:func:`~wristdyn.identification.hydraulic.replay`, 0.25 s windows).

        Args:
            log: The log (default: the one fitted on; another one validates the model).
            identified: The identified model (False: the nominal one).
        """
        wrist, hydraulics = self.apply() if identified else (self.wrist, self.hydraulics)
        return replay(wrist, self.log if log is None else log, hydraulics)

    def plots(self, path: str | Path) -> list[Path]:
        """Write the measured-vs-predicted figures into the folder ``path``: forces and pressures (PNG).

        ``forces.png``: the actuator forces the pressures push with against the identified rigid-body and
        friction model's (the inertial fit). ``pressures.png``: each logged pressure against the nominal and
        the identified models' windowed replays of the logged commands.

        Args:
            path: Output folder (created).

        Returns:
            The files written.

        Raises:
            MissingDependencyError: Without matplotlib.
        """
        try:
            from ..viz.figure import AXIS_COLOURS, AXIS_NAMES, _finish, _new_figure
        except ImportError as exc:
            raise MissingDependencyError("matplotlib", "matplotlib is not installed", PLOT_HINT) from exc
        out = Path(path)
        out.mkdir(parents=True, exist_ok=True)
        written = []
        if self.inertial is not None:
            measured, model = self.inertial.measured(self.log), self.inertial.predicted_forces(self.log)
            fig = _new_figure(9.0, 7.0)
            axes = fig.subplots(3, 1, sharex=True)
            for i, (ax, name) in enumerate(zip(axes, AXIS_NAMES, strict=True)):
                ax.plot(measured[:, i], color="0.6", lw=0.8, label="from pressures", gid=f"measured_{name}")
                ax.plot(model[:, i], color=AXIS_COLOURS[name], lw=1.0, label="identified model", gid=f"model_{name}")
                ax.set_ylabel(f"{name} [{'N.m' if i == 2 else 'N'}]")
                ax.legend(loc="upper right", fontsize="small")
            axes[-1].set_xlabel("sample (filtered, trimmed)")
            fig.suptitle("actuator forces: measured vs identified")
            written.append(out / "forces.png")
            _finish(fig, written[-1], 100)
        nominal, identified = self.predicted(identified=False), self.predicted()
        names = list(self.log.pressures)
        fig = _new_figure(10.0, 1.8 * len(names) + 1.0)
        axes = np.atleast_1d(fig.subplots(len(names), 1, sharex=True))
        for ax, name in zip(axes, names, strict=True):
            ax.plot(self.log.t, self.log.pressures[name] / 1e6, color="0.6", lw=0.6, label="logged", gid=f"p_{name}")
            ax.plot(self.log.t, nominal.pressures[name] / 1e6, color="tab:red", lw=0.8, label="nominal")
            ax.plot(self.log.t, identified.pressures[name] / 1e6, color="tab:blue", lw=0.8, label="identified")
            ax.set_ylabel(f"{name} [MPa]")
        axes[0].legend(loc="upper right", fontsize="small", ncol=3)
        axes[-1].set_xlabel("t [s]")
        fig.suptitle("pressures: logged vs replayed (windows from the logged states)")
        written.append(out / "pressures.png")
        _finish(fig, written[-1], 100)
        return written


def identify(
    wrist: Wrist,
    log: Log,
    *,
    hydraulics: HydraulicParameters | None = None,
    what: Sequence[str] = DEFAULT_WHAT,
    friction: str = "coulomb_viscous",
    max_windows: int | None = 8,
    options: dict[str, Any] | None = None,
) -> Identification:
    """Identify a wrist's parameters from a log: rigid body and friction first, then the hydraulics.

    Args:
        wrist: The nominal wrist (without the payload to find).
        log: The log (:func:`~wristdyn.read_log`; angles, the chamber and supply pressures, commands).
        hydraulics: The nominal circuit (default :func:`~wristdyn.default_hydraulics`).
        what: The inertial fit's items (``"payload"``, ``"payload_mass"``, ``"base"``, ``"friction"``)
            and the hydraulic fit's (``"bulk_modulus"``, ``"rated_flow"``, ``"leakage"``, or single
            ``part.field`` names of :data:`~wristdyn.identification.hydraulic.GROUPS`).
        friction: The inertial fit's friction model (``"coulomb_viscous"`` or ``"stribeck"``).
        max_windows: Most replay windows of the hydraulic fit (None: the whole log).
        options: More keyword arguments for the fits: ``{"inertial": {...}, "hydraulic": {...}}``.

    Returns:
        The identification: estimates, report(), plots(), apply().

    Raises:
        ArgumentTypeError: If wrist or log has the wrong type.
        UsageError: On an empty or unknown what, a missing pressure, a non-uniform log.
    """
    if not isinstance(wrist, Wrist):
        raise ArgumentTypeError("wrist", wrist, "a Wrist (wristdyn.load())")
    if not isinstance(log, Log):
        raise ArgumentTypeError("log", log, "a Log (wristdyn.read_log())")
    wall0 = time.perf_counter()
    hyd = hydraulics if hydraulics is not None else default_hydraulics()
    mechanical, hydraulic_what = _split(what)
    extra = options or {}
    unknown = set(extra) - {"inertial", "hydraulic"}
    if unknown:
        raise UsageError("options", sorted(unknown), "keys among 'inertial' and 'hydraulic'")
    estimates: dict[str, Estimate] = {}
    inertial = None
    fitted_wrist, fitted_hyd = wrist, hyd
    if mechanical:
        inertial = fit_inertial(
            wrist, log, hydraulics=hyd, friction=friction, what=mechanical, **extra.get("inertial", {})
        )
        estimates.update(inertial.estimates)
        if "base" not in mechanical:
            fitted_wrist, fitted_hyd = inertial.apply(wrist, hyd)
    hydraulic = None
    if hydraulic_what:
        hydraulic = fit_hydraulic(
            fitted_wrist,
            log,
            hydraulics=fitted_hyd,
            what=hydraulic_what,
            max_windows=max_windows,
            **extra.get("hydraulic", {}),
        )
        estimates.update(hydraulic.estimates)
    return Identification(estimates, wrist, hyd, log, inertial, hydraulic, time.perf_counter() - wall0)

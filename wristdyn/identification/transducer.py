"""What a real wrist's sensors would have logged of a simulated run: encoders and pressure transducers.

A :class:`~wristdyn.SimResult` holds the true angles and pressures; identification is tested on what
sensors make of them. :func:`measured_log` reads the angles through the wrist's encoders
(:class:`~wristdyn.AngleSensors`, quantised and noisy) and every pressure through a
:class:`PressureTransducer`: a gauge transducer of 0–25 MPa, 0.25 % FS accuracy, read by a 12-bit converter
(an industrial thin-film transducer on a DAQ card).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..control.controller import AngleSensors
from ..hydraulics._validate import positive
from ..hydraulics.fluid import ATMOSPHERIC_PRESSURE
from ..sim.result import SimResult
from .log import Log


@dataclass(frozen=True)
class PressureTransducer:
    """A gauge pressure transducer and its converter.

    A reading is the gauge pressure plus Gaussian noise of std accuracy·full_scale/2 (the accuracy read as
    a 2σ band), clipped to [0, full_scale] and quantised to full_scale/2^bits; the log holds it as an
    absolute pressure (+ atmospheric).

    Attributes:
        full_scale: Range of the transducer, gauge [Pa].
        accuracy: Accuracy as a fraction of full scale [-] (the 2σ band of the noise).
        bits: Resolution of the converter [bit].
        atmospheric_pressure: The reference of the gauge reading [Pa].
    """

    full_scale: float = 25e6
    accuracy: float = 0.0025
    bits: int = 12
    atmospheric_pressure: float = ATMOSPHERIC_PRESSURE

    def __post_init__(self) -> None:
        positive(self, "full_scale", "accuracy", "bits", "atmospheric_pressure")

    @property
    def noise_std(self) -> float:
        """Standard deviation of the reading's noise [Pa]."""
        return 0.5 * self.accuracy * self.full_scale

    @property
    def resolution(self) -> float:
        """One converter step [Pa]."""
        return self.full_scale / 2.0**self.bits

    def read(self, pressure: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """The logged values of absolute pressures [Pa] (same shape), one noise draw per sample.

        Args:
            pressure: True absolute pressures [Pa].
            rng: The noise generator.
        """
        p = np.asarray(pressure, dtype=float)
        gauge = p - self.atmospheric_pressure + rng.normal(0.0, self.noise_std, p.shape)
        steps = np.round(np.clip(gauge, 0.0, self.full_scale) / self.resolution)
        return steps * self.resolution + self.atmospheric_pressure


def measured_log(
    result: SimResult,
    *,
    sensors: AngleSensors | None = None,
    transducer: PressureTransducer | None = None,
    seed: int = 0,
) -> Log:
    """The log a wrist's sensors would have made of a run: angles through encoders, pressures through transducers.

    Args:
        result: The run (the "real" wrist).
        sensors: The angle sensors (default: the wrist's documented encoders with ``seed``), reset and
            read at every sample.
        transducer: The pressure transducers (default :class:`PressureTransducer`), one per node.
        seed: Seed of the pressure noise (and of the default encoders).

    Returns:
        A log of the measured angles and pressures and the commands applied (no rates, strokes or flows).
    """
    encoders = sensors if sensors is not None else AngleSensors(seed=seed)
    gauge = transducer if transducer is not None else PressureTransducer()
    encoders.reset()
    q = np.array([encoders.measure(float(t), qk) for t, qk in zip(result.t, result.q, strict=True)], dtype=float)
    rng = np.random.default_rng(seed)
    pressures = {name: gauge.read(values, rng) for name, values in result.pressures.items()}
    note = (
        f"angles through {type(encoders).__name__}; pressures through a {gauge.full_scale / 1e6:g} MPa, "
        f"{100 * gauge.accuracy:g} % FS, {gauge.bits}-bit transducer (seed {seed})"
    )
    return Log(
        t=result.t.copy(),
        q=q,
        pressures=pressures,
        command=result.command.copy(),
        source="SimResult",
        notes=(note,),
    )

"""Linearise the wrist about its static equilibrium and print its poles (issue 13).

Run ``python examples/linearize_wrist.py``. ``wristdyn.linearize`` takes the plant's Jacobian (analytic
hydraulics, Pinocchio's derivatives for the mechanics) at the equilibrium ``simulate`` starts from:
here q = 0 with a 10 kg payload. With the default circuit the seal friction at rest linearises into a
stiff damper and the leakage damps the chambers: apart from the valves' own spool modes (60 Hz,
ζ = 0.7) the poles are real. With ``lossless()`` hydraulics and the valves closed the three
sealed-chamber modes appear, equal to ``natural_frequencies``.
"""

from __future__ import annotations

import numpy as np

import wristdyn
from wristdyn.hydraulics import default_hydraulics


def print_poles(model: wristdyn.LinearModel) -> None:
    """The oscillatory poles (frequency, damping) and the real ones of a linear model."""
    frequencies, damping = model.oscillatory_poles()
    for f, zeta in zip(frequencies, damping, strict=True):
        if f > 0.1:  # [Hz]: leave out the round-off pairs of the zero poles
            print(f"  oscillatory pole: {f:9.3f} Hz, damping {zeta:.4f}")
    print("  real poles [1/s]: " + " ".join(f"{p:.4g}" for p in model.real_poles(rtol=1e-6)))
    print(f"  largest real part [1/s]: {np.max(model.poles().real):.3e}")


def main() -> None:
    """Linearise at q = 0 with 10 kg, default and lossless hydraulics, and print the poles."""
    wrist = wristdyn.load()
    q = np.zeros(3)
    model = wristdyn.linearize(wrist, q, payload=10.0)
    print(
        f"linear model at q = 0 with 10 kg: {model.A.shape[0]} states, {model.B.shape[1]} inputs, "
        f"{model.C.shape[0]} outputs ({', '.join(model.output_names[:3])}, ...)"
    )
    print("equilibrium valve commands u0: " + " ".join(f"{u:.6f}" for u in model.u0))
    print("default hydraulics:")
    print_poles(model)
    lossless = default_hydraulics().lossless()
    sealed = wristdyn.linearize(wrist, q, payload=10.0, hydraulics=lossless)
    print("lossless hydraulics, valves closed:")
    print_poles(sealed)
    frequencies, damping = sealed.oscillatory_poles()
    modes = np.sort(frequencies[(damping < 0.1) & (frequencies > 0.1)])
    print("sealed-chamber modes [Hz]: " + " ".join(f"{f:.3f}" for f in modes))
    predicted = np.sort(wristdyn.natural_frequencies(wrist, q, lossless, payload=10.0))
    print("natural_frequencies [Hz]: " + " ".join(f"{f:.3f}" for f in predicted))


if __name__ == "__main__":
    main()

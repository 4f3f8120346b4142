"""Each script in examples/ runs as a user runs it (``python examples/<name>.py``) and prints what it claims.

The scripts run in subprocesses with ``WRISTDYN_EXAMPLES_QUICK=1`` (short runs) and
``WRISTDYN_EXAMPLES_OUT`` set to a scratch folder; numba's cache folder
(``NUMBA_CACHE_DIR``) and wristdyn's generated kernels (``WRISTDYN_GENERATED_DIR``)
come from this process's environment, so the compiled engine is compiled at most once.
Every test checks numbers against values worked out independently of the code under
test (geometry by hand, masses read from the URDF file, physical ordering), not just
the exit status.
"""

from __future__ import annotations

import math
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"
URDF = ROOT / "urdf" / "hydraulic_wrist.urdf"
G = 9.80665  # [m/s^2]
TIMEOUT = 600.0  # [s]: a first compiled run on a cold cache compiles for up to a minute, more on a loaded machine


def run_example(name: str, out: Path) -> str:
    """Run ``examples/<name>.py`` in a subprocess (quick mode, files into ``out``); its stdout, after exit 0."""
    env = {**os.environ, "WRISTDYN_EXAMPLES_QUICK": "1", "WRISTDYN_EXAMPLES_OUT": str(out), "MPLBACKEND": "Agg"}
    proc = subprocess.run(
        [sys.executable, str(EXAMPLES / f"{name}.py")],
        cwd=out,
        env=env,
        capture_output=True,
        text=True,
        timeout=TIMEOUT,
        check=False,
    )
    assert proc.returncode == 0, f"{name}.py exited {proc.returncode}\nstdout:\n{proc.stdout}\nstderr:\n{proc.stderr}"
    return proc.stdout


def numbers(line: str) -> list[float]:
    """The numbers in a line of output, in order."""
    return [float(x) for x in re.findall(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?", line)]


def line_with(output: str, prefix: str) -> str:
    """The first output line starting with ``prefix`` (the text after it)."""
    for line in output.splitlines():
        if line.startswith(prefix):
            return line[len(prefix) :]
    raise AssertionError(f"no line starting with {prefix!r} in:\n{output}")


def test_every_example_is_tested_and_documented() -> None:
    """examples/ holds the promised scripts (EXPECTED), each with a module docstring and under ~80 lines."""
    scripts = sorted(p.stem for p in EXAMPLES.glob("*.py") if not p.name.startswith("_"))
    assert scripts == sorted(EXPECTED), scripts
    for name in scripts:
        text = (EXAMPLES / f"{name}.py").read_text(encoding="utf-8")
        assert text.startswith('"""'), name
        assert len(text.splitlines()) <= 80, name


def check_quickstart(out: str, folder: Path) -> None:
    """P is l0 = 0.3 m from Σ0's origin with p_z = l0·cos α·cos β; F·ṡ = τ·q̇; the round trip returns q."""
    p = numbers(line_with(out, "tool point P in Σ0 [m]:"))
    alpha, beta = math.radians(20.0), math.radians(-15.0)
    assert math.isclose(math.hypot(*p), 0.3, abs_tol=2e-4), p  # printed to 4 decimals
    assert math.isclose(p[2], 0.3 * math.cos(alpha) * math.cos(beta), abs_tol=1e-4), p
    f_power, tau_power = _power(out)
    assert abs(f_power) > 0.1
    assert math.isclose(f_power, tau_power, rel_tol=0.0, abs_tol=2e-6), (f_power, tau_power)
    assert numbers(line_with(out, "round trip"))[-1] < 1e-12


def _power(out: str) -> tuple[float, float]:
    """(F·ṡ, τ·q̇) [W] from the quickstart's power line."""
    m = re.search(r"F\.sd = (\S+) W, tau\.qd = (\S+) W", out)
    assert m, out
    return float(m.group(1)), float(m.group(2))


def check_simulate_and_plot(out: str, folder: Path) -> None:
    """The run ends within 0.2 deg of a (25, -18, 60) deg move, closes its energy books, writes a CSV and two PNGs."""
    assert line_with(out, "engine:").strip() == "compiled"
    assert max(numbers(line_with(out, "final |error| [deg]:"))) < 0.2
    assert abs(numbers(line_with(out, "energy balance relative residual:"))[0]) < 1e-6
    written = folder / "simulate_and_plot"
    rows = (written / "simulation.csv").read_text().splitlines()
    header = rows[0].split(",")
    assert header[0] == "t_s" and "p_pitch_a_Pa" in header
    duration = 0.5 + 0.4  # the quick run [s], sampled at 1 kHz
    assert len(rows) - 1 == round(duration * 1000) + 1
    assert float(rows[-1].split(",")[0]) == pytest.approx(duration, abs=1e-9)
    for png in ("tracking.png", "pressures.png"):
        assert (written / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", png


def check_custom_controller(out: str, folder: Path) -> None:
    """The P controller passes the protocol check, runs on the compiled driver at 500 Hz, lags as a P loop should."""
    assert line_with(out, "follows the protocol:").strip() == "True"
    engine = line_with(out, "engine:")
    assert engine.split()[0] == "compiled-driver"
    assert numbers(engine)[-1] == 225  # instants k/500 Hz in [0, 0.45 s)
    final, target = numbers(line_with(out, "final q [deg]:")), numbers(line_with(out, "target  [deg]:"))
    assert target == [15.0, 10.0, -30.0]
    assert max(abs(a - b) for a, b in zip(final, target, strict=True)) < 0.5
    assert line_with(out, "commands stayed in [-1, 1]:").strip() == "True"
    # A valve-driven axis is an integrator q̇ ≈ c·u, so a P loop lags a ramp by q̇_ref / (c·kp). Hand numbers:
    # velocity gains c ≈ 6.7, 5.0, 157 rad/s per unit command (PIDController's notes), the example's kp, and
    # a minimum-jerk move's peak rate 1.875·Δ/T over the quick run's T = 0.2 s.
    c, kp = (6.7, 5.0, 157.0), (7.5, 10.0, 0.25)
    lag = [
        math.degrees(1.875 * math.radians(abs(d)) / 0.2 / (ci * ki)) for d, ci, ki in zip(target, c, kp, strict=True)
    ]
    peak = numbers(line_with(out, "peak |error| [deg]:"))
    for observed, predicted in zip(peak, lag, strict=True):
        assert 0.7 * predicted < observed < 1.3 * predicted, (peak, lag)


def check_carrier_arm(out: str, folder: Path) -> None:
    """The flange carries the URDF's masses + 5 kg at rest, more and less while swinging; the wrist holds its pose."""
    urdf_mass = sum(float(m) for m in re.findall(r'<mass value="([^"]+)"', URDF.read_text()))
    rest = line_with(out, "load on the flange at rest:")
    newton, kg = numbers(rest)
    assert math.isclose(kg, urdf_mass + 5.0, abs_tol=0.006), (kg, urdf_mass)
    assert math.isclose(newton, (urdf_mass + 5.0) * G, abs_tol=0.006)
    # A moving base runs on the compiled driver (base_motion sampled per control period, cubic Hermite in between,
    # the root's acceleration its exact derivative): its energy balance closes to ~2e-12 relative at 1 kHz.
    assert line_with(out, "engine:").strip() == "compiled-driver"
    assert numbers(line_with(out, "peak |error| while the arm swings:"))[0] < 0.1
    assert abs(numbers(line_with(out, "carrier's work on the wrist:"))[-1]) < 1e-6
    low, high, at_rest = numbers(line_with(out, "flange force while swinging:"))
    assert low < at_rest < high


def check_batch_sweep(out: str, folder: Path) -> None:
    """Every payload's run finishes, and the pitch cylinder's peak force grows with the payload."""
    rows = [numbers(line) for line in out.splitlines() if re.match(r"\s+\d+\.\d\s+ok\s", line)]
    assert [r[0] for r in rows] == [0.0, 5.0, 10.0], out
    forces = [r[-1] for r in rows]
    assert forces == sorted(forces) and forces[0] < forces[-1], forces
    assert all(max(r[1:4]) < 1.0 for r in rows), rows  # peak errors [deg]
    assert line_with(out, "failed runs:").strip() == "0"


def check_offline_animation(out: str, folder: Path) -> None:
    """The page is written into the output folder, holds the inlined viewer and names no http(s) URL."""
    page = folder / "offline_animation" / "animation.html"
    assert str(page) in line_with(out, "wrote ")
    text = page.read_text(encoding="utf-8")
    assert "MeshCat.Viewer" in text
    assert not re.findall(r"https?://", text, re.IGNORECASE)
    assert page.stat().st_size > 500_000  # meshcat's JavaScript is inline


def check_loads_and_held_axes(out: str, folder: Path) -> None:
    """A sampled tool force runs on the driver; a held roll stays exactly at q0; a 5 MPa start settles; books close.

    The held axis's angle is compared exactly (a locked joint does not move by round-off either); the
    roll valve, opened against the lock by a 30° turn of the reference, pressurises the motor by more
    than 1 MPa; the first recorded chamber pressures are the 5 MPa asked for; each run's energy balance
    closes to 1e-8 of its turnover (the interpolated force's work included).
    """
    assert line_with(out, "1 engine:").split()[0] == "compiled-driver"
    assert line_with(out, "1 engine:").split()[-1] == "f_tool"
    assert max(numbers(line_with(out, "1 peak |q - q0| [deg]:"))) < 0.1
    assert line_with(out, "2 engine:").strip() == "compiled"
    assert line_with(out, "2 roll stays at q0:").strip() == "True"
    assert numbers(line_with(out, "2 motor pressure difference rose by [MPa]:"))[0] > 1.0
    assert line_with(out, "3 engine:").strip() == "compiled"
    assert numbers(line_with(out, "3 first pressures [MPa]:")) == [5.0, 5.0, 5.0, 5.0]
    assert max(numbers(line_with(out, "3 final |q - q0| [deg]:"))) < 0.1
    for case in "123":
        assert abs(numbers(line_with(out, f"{case} energy balance relative residual:"))[0]) < 1e-8


def check_one_cylinder_rig(out: str, folder: Path) -> None:
    """The rig holds the boom's weight through its linkage, moves to the step and closes its balances.

    The holding force is the gravity torque m·g·(L/2)·cos q over the moment arm d·c·sin φ / l_cyl.
    """
    d, c, l, angle_min, q = 0.5, 0.3, 0.45, -0.3, 0.2  # RigDimensions' defaults, by hand
    phi = math.acos((d * d + c * c - l * l) / (2.0 * d * c)) + q - angle_min
    arm = d * c * math.sin(phi) / math.sqrt(d * d + c * c - 2.0 * d * c * math.cos(phi))
    expected = 30.0 * 9.81 * 0.5 * math.cos(q) / arm  # Pinocchio's g = 9.81 m/s^2
    assert math.isclose(numbers(line_with(out, "holding force at q = 0.2 rad [N]:"))[-1], expected, abs_tol=0.01)
    assert abs(numbers(line_with(out, "final angle [rad]:"))[0] - 0.4) < 0.02
    assert numbers(line_with(out, "pump energy [J]:"))[0] > 0.0
    assert abs(numbers(line_with(out, "energy balance relative residual:"))[0]) < 1e-6
    assert abs(numbers(line_with(out, "oil volume balance relative residual:"))[0]) < 1e-6


def check_linearize_wrist(out: str, folder: Path) -> None:
    """The model's sizes, the spool poles, stability, and the lossless modes equal natural_frequencies (0.5 %).

    The valves' spool poles sit at their bandwidth and damping (three in each model); nothing grows;
    the sealed-chamber modes are those of natural_frequencies' formula, not of the linearisation.
    """
    import numpy as np

    import wristdyn
    from wristdyn.hydraulics import default_hydraulics

    assert numbers(line_with(out, "linear model at q = 0 with 10 kg:"))[:3] == [19.0, 6.0, 16.0]
    valve = default_hydraulics().pitch_valve
    spools = [numbers(line) for line in out.splitlines() if line.strip().startswith("oscillatory pole:")]
    at_bandwidth = [p for p in spools if math.isclose(p[0], valve.bandwidth, rel_tol=1e-4)]
    assert len(at_bandwidth) == 6 and all(math.isclose(p[1], valve.damping, abs_tol=1e-4) for p in at_bandwidth)
    for line in out.splitlines():
        if "largest real part" in line:
            assert numbers(line)[-1] < 1e-6, line
    lossless = default_hydraulics().lossless()
    predicted = np.sort(wristdyn.natural_frequencies(wristdyn.load(), np.zeros(3), lossless, payload=10.0))
    modes = numbers(line_with(out, "sealed-chamber modes [Hz]:"))
    np.testing.assert_allclose(modes, predicted, rtol=5e-3)


def check_linear_maps(out: str, folder: Path) -> None:
    """The map's statuses follow the URDF's joint limits; the q = 0 figures are closed_loop()'s; the files exist.

    A grid point is outside the workspace exactly when α or β passes its URDF limit (counted here
    from the printed grid); the pitch and swing loops at q = 0 with 10 kg are stable with phase
    margins in (30°, 90°) and a bandwidth of a few Hz, the numbers of a fresh ``closed_loop()``.
    """
    import numpy as np

    import wristdyn

    text = URDF.read_text()
    limits = [float(m) for m in re.findall(r'<limit lower="[^"]+" upper="([^"]+)"', text)]
    alpha, beta = numbers(line_with(out, "alpha [deg]:")), numbers(line_with(out, "beta [deg]:"))
    inside = sum(abs(math.radians(a)) <= limits[0] for a in alpha) * sum(
        abs(math.radians(b)) <= limits[1] for b in beta
    )
    grid = line_with(out, "grid points:")
    payloads = 2  # the quick run's 0 and 10 kg
    assert numbers(grid)[0] == len(alpha) * len(beta) * payloads
    assert re.search(rf"ok: {inside * payloads}\b", grid) and 0 < inside < len(alpha) * len(beta), grid
    assert re.search(rf"outside workspace: {(len(alpha) * len(beta) - inside) * payloads}\b", grid), grid
    open_cost, closed_cost = numbers(line_with(out, "cost per ok point [ms]:"))
    assert 0.0 < open_cost < closed_cost
    assert line_with(out, "at q = 0 with 10 kg, stable:").strip() == "True"
    from wristdyn.analysis.valves import centred_null

    centred = centred_null(wristdyn.default_hydraulics())
    loop = wristdyn.linearize(wristdyn.load(), np.zeros(3), payload=10.0, hydraulics=centred).closed_loop()
    margins = loop.margins()
    bandwidth = numbers(line_with(out, "at q = 0 with 10 kg, bandwidth [Hz]:"))
    np.testing.assert_allclose(bandwidth, loop.bandwidth(), rtol=1e-3, atol=1e-3)
    phase = numbers(line_with(out, "at q = 0 with 10 kg, phase margin [deg]:"))
    np.testing.assert_allclose(phase[:2], margins.phase_margin_deg[:2], atol=0.01)
    assert all(30.0 < p < 90.0 for p in phase[:2]) and all(1.0 < b < 60.0 for b in bandwidth[:2])
    written = folder / "linear_maps"
    for png in ("maps", "bode_open_loop", "bode_closed_loop", "poles_s_plane", "poles_z_plane"):
        assert (written / f"{png}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", png
    rows = (written / "linear_maps.csv").read_text().splitlines()
    assert rows[0].startswith("alpha,beta,payload,axis,") and rows[0].endswith(",status")
    assert len(rows) - 1 == len(alpha) * len(beta) * payloads * 3  # one row per point and axis


def check_closed_loop(out: str, folder: Path) -> None:
    """The printed margins and bandwidth obey their definitions, and the linear loop tracks simulate (2 %).

    At the bandwidth |T| = 10^(−3/20) ≈ 0.708 (the tracking gain is 1 at low frequency, integral action); the
    gain margin is −20·log10|L| at the phase crossover and the phase margin 180° + ∠L at the gain crossover,
    from the printed |L| and ∠L; the reference step of the linear loop matches simulate's within 2 % of its peak.
    """
    assert numbers(line_with(out, "closed loop:"))[0] == 28.0 and "stable True" in out
    for name in ("pitch", "swing", "roll"):
        bandwidth, gain = numbers(line_with(out, f"{name}: bandwidth"))
        assert bandwidth > 0.1 and math.isclose(gain, 10.0 ** (-3.0 / 20.0), abs_tol=2e-3), (name, gain)
        gm, _, magnitude, pm, _, angle = numbers(line_with(out, f"{name}: gain margin"))
        assert math.isclose(gm, -20.0 * math.log10(magnitude), abs_tol=2e-3), (name, gm, magnitude)
        assert math.isclose(pm, 180.0 + angle, abs_tol=2e-3), (name, pm, angle)
        assert gm > 6.0 and pm > 30.0
        assert numbers(line_with(out, f"{name}: reference step, simulate vs linear loop:"))[0] < 0.02
    assert line_with(out, "valves: ").startswith("the 60 Hz valves ")


def check_stiff_integrator(out: str, folder: Path) -> None:
    """On the stiff hold ROS34PW2 needs under half of DOPRI5's rhs evaluations; every run is accurate and balanced.

    Each adaptive step ends inside a control period, so every integrator takes at least one step
    per period; the runs stay within 1e-4 rad of the tolerance-1e-9 run and their energy and volume
    balances close to 1e-6 (the issue's targets); "auto" switches to ROS34PW2 (Jacobians > 0) and
    needs fewer evaluations than DOPRI5.
    """
    del folder
    periods = int(numbers(line_with(out, "hold of"))[-1])
    runs = {}
    for name in ("dopri5", "rosenbrock", "auto"):
        rhs, steps, rejected, jacobians, error, energy, volume, _ = numbers(line_with(out, f"{name}:"))
        assert steps >= periods and rhs >= 1.0 and rejected >= 0, (name, steps, rhs)
        assert error <= 1e-4 and abs(energy) <= 1e-6 and abs(volume) <= 1e-6, (name, error, energy, volume)
        runs[name] = (rhs, jacobians)
    assert runs["rosenbrock"][0] < 0.5 * runs["dopri5"][0], runs
    assert runs["dopri5"][1] == 0 and runs["rosenbrock"][1] > 0 and runs["auto"][1] > 0, runs
    assert runs["auto"][0] < runs["dopri5"][0], runs


def check_identify_wrist(out: str, folder: Path) -> None:
    """The identified values are near the true wrist's and the identified model predicts a fresh run ≥ 5× better.

    Truth (set in the script): payload 1.5 kg, bulk modulus 1.2 GPa, pitch valve 17 L/min, the other valves
    at their datasheet 20 and 10 L/min, seal friction 150 N; the report and both figures are written.
    """
    assert abs(numbers(line_with(out, "payload.mass:"))[0] - 1.5) < 0.1
    assert abs(numbers(line_with(out, "fluid.bulk_modulus:"))[0] - 1.2) < 0.03
    for axis, flow in (("pitch", 17.0), ("swing", 20.0), ("roll", 10.0)):
        assert abs(numbers(line_with(out, f"{axis}_valve.rated_flow:"))[0] - flow) < 0.02 * flow
    assert abs(numbers(line_with(out, "pitch.coulomb_friction:"))[0] - 150.0) < 10.0
    nominal = numbers(line_with(out, "fresh run, nominal model:"))
    identified = numbers(line_with(out, "fresh run, identified model:"))
    assert nominal[0] > 5.0 * identified[0] and nominal[1] > 5.0 * identified[1], (nominal, identified)
    written = {p.name for p in (folder / "identify_wrist").iterdir()}
    assert written == {"identification.txt", "forces.png", "pressures.png"}


P_SUPPLY, P_TANK, P_ATM = 16e6 + 101325.0, 3e5 + 101325.0, 101325.0  # the default circuit [Pa, absolute]


def check_capability_map(out: str, folder: Path) -> None:
    """Holding limits are pressure × area by hand (40/22 mm, 10 cm³/rev); a 10 kg payload takes 10·g off the +z force.

    Gravity is along +z0, so a mass m at P is a +z force m·g at P: the +z envelope with 10 kg is the
    empty wrist's less 98.1 N (to the printed 0.1 N). Every payload and speed is positive, and the
    files are written.
    """
    a_a, a_r = math.pi * 0.040**2 / 4.0, math.pi * 0.022**2 / 4.0
    a_b = a_a - a_r
    low, high = numbers(line_with(out, "pitch cylinder holding force [N]:"))
    assert math.isclose(high, P_SUPPLY * a_a - P_TANK * a_b - P_ATM * a_r, abs_tol=0.006)
    assert math.isclose(low, P_TANK * a_a - P_SUPPLY * a_b - P_ATM * a_r, abs_tol=0.006)
    torque = 10e-6 / (2.0 * math.pi) * (P_SUPPLY - P_TANK)
    assert numbers(line_with(out, "roll motor holding torque [N.m]:")) == pytest.approx([-torque, torque], abs=6e-4)
    static, full = numbers(line_with(out, "cost per grid point [ms]:"))
    assert 0.0 < static < full
    assert numbers(line_with(out, "max_payload  "))[0] > 25.0
    assert min(numbers(line_with(out, "max_joint_speed         pitch -"))) > 0.0
    loaded = numbers(line_with(out, "at alpha = "))[-1]
    empty = numbers(line_with(out, "the same pose without payload:"))[-1]
    assert math.isclose(empty - loaded, 10.0 * G, abs_tol=0.11), (empty, loaded)
    written = folder / "capability_map"
    assert (written / "capability.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (written / "capability.nc").stat().st_size > 0


def check_sizing(out: str, folder: Path) -> None:
    """The chosen bore is the first of the tried ISO bores whose payload reaches 25 × 1.25 kg; areas by hand.

    The worst-case payload grows with the bore (tried in series order), the one before the chosen
    fails, every margin line is at least its factor (1.25 payload, 1.1 speeds).
    """
    del folder
    tried = [numbers(line) for line in out.splitlines() if line.startswith("tried bore")]
    bores, worst = [t[0] for t in tried], [t[1] for t in tried]
    assert bores == sorted(bores) and worst == sorted(worst)
    assert worst[-1] >= 25.0 * 1.25 > worst[-2]
    bore, rod = numbers(line_with(out, "cylinders (pitch and swing): bore"))[:2]
    assert bore == bores[-1]
    assert numbers(line_with(out, "next smaller series bore:"))[0] == bores[-2]
    a_a, a_b = numbers(line_with(out, "chosen areas [mm^2]:"))
    assert math.isclose(a_a, math.pi * bore**2 / 4.0, abs_tol=0.006)
    assert math.isclose(a_b, math.pi * (bore**2 - rod**2) / 4.0, abs_tol=0.006)
    assert numbers(line_with(out, "payload  "))[-1] >= 1.25
    for axis in ("pitch", "swing", "roll"):
        assert numbers(line_with(out, f"{axis} speed  "))[-1] >= 1.1, axis


def check_load_sensing(out: str, folder: Path) -> None:
    """The load-sensing supply needs less pump energy and is more efficient; both runs track and balance.

    Physical ordering: a constant-pressure pump holds about its 16 MPa setting, a load-sensing one
    follows the load (lower mean pressure), so it delivers less energy for the same maneuver, with
    about the same useful work; each run's energy balance closes to 1e-6. Its tracking error is larger
    (the PID gains were tuned for a 16 MPa supply; the LS pump rises from standby with its lag).
    """
    del folder
    pressures = {}
    for name in ("constant-pressure", "load-sensing"):
        pump, _, useful, valves, _, _, _, efficiency = numbers(line_with(out, f"{name} supply: pump"))
        assert 0.0 < useful < pump and 0.0 <= valves < pump and 0.0 < efficiency < 100.0, (name, pump, useful)
        assert math.isclose(efficiency, 100.0 * useful / pump, rel_tol=0.02, abs_tol=0.01), (name, efficiency)
        details = [line for line in out.splitlines() if line.startswith("  mean supply pressure")]
        assert len(details) == 2, out
        mean_p, error, residual = numbers(details[0 if name == "constant-pressure" else 1])
        # The LS pump starts a move from its standby pressure through a 30 ms lag: the loop lags more.
        assert error < (1.0 if name == "constant-pressure" else 5.0) and abs(residual) < 1e-6, (name, error, residual)
        pressures[name] = mean_p
    assert 15.5 < pressures["constant-pressure"] < 16.2, pressures
    assert pressures["load-sensing"] < 0.8 * pressures["constant-pressure"], pressures
    cp, ls, saving = numbers(line_with(out, "pump energy per cycle:"))
    assert ls < cp and math.isclose(saving, 100.0 * (1.0 - ls / cp), abs_tol=0.1), (cp, ls, saving)
    cp_eff, ls_eff = numbers(line_with(out, "efficiency:"))
    assert ls_eff > cp_eff, (cp_eff, ls_eff)


def check_identify_payload(out: str, folder: Path) -> None:
    """The design conditions better than the multi-sine; the mass within 5 %, friction 6 %, of the true values.

    The tolerances are those of tests/test_identify_inertial.py for a noisy, quantised log; the CSV log exists and
    the applied wrist carries the identified mass.
    """
    designed, baseline = numbers(line_with(out, "condition number:"))
    assert designed <= baseline
    for name in ("payload.mass", "pitch.coulomb_friction", "pitch.viscous_friction", "motor.coulomb_friction"):
        line = next(x for x in out.splitlines() if x.startswith(name))
        true, identified = numbers(line.split("]:")[1])[:2]
        assert math.isclose(identified, true, rel_tol=0.05 if name == "payload.mass" else 0.06), line
    mass, nominal = numbers(line_with(out, "identified wrist moving mass [kg]:"))
    identified = numbers(next(x for x in out.splitlines() if x.startswith("payload.mass")).split("]:")[1])[1]
    assert math.isclose(mass - nominal, identified, abs_tol=2e-3)
    assert (folder / "identify_payload" / "log.csv").is_file()


def check_sweep(out: str, folder: Path) -> None:
    """Feasible points run; the 5000 kg points fail with the supply's message; more pressure, more pump energy; resume.

    The pump delivers its flow at the compensator pressure, so the same move costs more pump energy at
    19 MPa than at 15 MPa; 5000 kg at P needs far more force than either pressure gives.
    """
    assert (folder / "sweep" / "sweep.zarr").is_dir()
    rows = [line.split() for line in out.splitlines() if re.match(r"\s+\d+\.\d\s+\d+\.\d\s", line)]
    assert [float(r[0]) for r in rows] == [0.0, 0.0, 10.0, 10.0, 5000.0, 5000.0], out
    for low, high in zip(rows[0:4:2], rows[1:4:2], strict=True):
        assert low[4] == high[4] == "ok", (low, high)
        assert 0.0 < float(low[2]) < 5.0 and float(high[3]) > float(low[3]) > 0.0, (low, high)
    assert all("cannot hold the static load" in " ".join(r) for r in rows[4:]), rows
    assert "6 points on" in out and "2 failed" in out
    assert line_with(out, "resumed:").strip() == "0 points run, 6 read back, same: True"


def check_design_change(out: str, folder: Path) -> None:
    """l0 = 0.45 m adds ρ·π·r²·0.15·fill of shaft and moves P; a 50 mm bore grows the barrel; a dead point refused."""
    rows = {line[:17].strip(): numbers(line[17:]) for line in out.splitlines() if line[:1] in "slp" and "  " in line}
    shipped, long_tool, big_bore = rows["shipped"], rows["l0 = 0.45 m"], rows["pitch bore 50 mm"]
    shaft = 7850.0 * math.pi * 0.022**2 * 0.15 * 0.9  # [kg]: Ø44 mm shaft, 90 % steel, 0.15 m longer
    assert math.isclose(long_tool[0] - shipped[0], shaft, abs_tol=2e-4), (long_tool, shipped)
    assert math.isclose(long_tool[1] - shipped[1], shaft, abs_tol=2e-4)
    assert (shipped[2], long_tool[2], big_bore[2]) == (0.3, 0.45, 0.3)
    assert long_tool[3] > shipped[3] == big_bore[3]  # a longer tool, more gravity torque on pitch
    # The barrel's tube and gland grow with the bore: π·ρ·((R+5 mm)² − R²)·L for the outer radius alone > 0.3 kg.
    assert big_bore[4] - shipped[4] > 0.3 and big_bore[:4] == shipped[:4]
    assert numbers(line_with(out, "matching hydraulics:")) == [50.0, 28.0]
    assert (folder / "design_change" / "long_tool.urdf").is_file()
    assert line_with(out, "refused:").startswith(" phi1_at_zero")


EXPECTED = {
    "load_sensing": check_load_sensing,
    "closed_loop": check_closed_loop,
    "design_change": check_design_change,
    "quickstart": check_quickstart,
    "simulate_and_plot": check_simulate_and_plot,
    "custom_controller": check_custom_controller,
    "carrier_arm": check_carrier_arm,
    "batch_sweep": check_batch_sweep,
    "offline_animation": check_offline_animation,
    "loads_and_held_axes": check_loads_and_held_axes,
    "one_cylinder_rig": check_one_cylinder_rig,
    "linearize_wrist": check_linearize_wrist,
    "linear_maps": check_linear_maps,
    "stiff_integrator": check_stiff_integrator,
    "identify_wrist": check_identify_wrist,
    "capability_map": check_capability_map,
    "sizing": check_sizing,
    "identify_payload": check_identify_payload,
    "sweep": check_sweep,
}


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_example_runs_and_prints_checkable_numbers(name: str, tmp_path: Path) -> None:
    """``python examples/<name>.py`` exits 0, writes only into its output folder, and its numbers check out."""
    before = {p.name for p in ROOT.iterdir()} | {p.name for p in EXAMPLES.iterdir()}
    out = run_example(name, tmp_path)
    EXPECTED[name](out, tmp_path)
    after = {p.name for p in ROOT.iterdir()} | {p.name for p in EXAMPLES.iterdir()}
    assert after <= before | {"__pycache__"}, after - before

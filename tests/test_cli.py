"""The `wristdyn` command line and the TOML/YAML set-up files (wristdyn.cli, wristdyn.config)."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from wristdyn import cli
from wristdyn.config import load_setup
from wristdyn.errors import ParameterError
from wristdyn.trajectory import MinimumJerk

REPO = Path(__file__).resolve().parent.parent


def test_help_lists_every_subcommand(capsys):
    """`wristdyn --help` exits 0 and names every sub-command."""
    with pytest.raises(SystemExit) as exc:
        cli.main(["--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    for name in ("demo", "simulate", "view", "check", "report", "bench", "urdf"):
        assert name in out


def test_console_script_is_installed():
    """The `wristdyn` console script runs (`--version`) in a subprocess."""
    exe = Path(sys.executable).parent / "wristdyn"
    proc = subprocess.run([str(exe), "--version"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0
    assert "wristdyn" in proc.stdout


def test_check_exit_codes(tmp_path, capsys):
    """`wristdyn check` exits 0 on the shipped URDF and 1 on a URDF with a negative mass, naming the link."""
    shipped = REPO / "urdf" / "hydraulic_wrist.urdf"
    assert cli.main(["check", str(shipped), "--wrist"]) == 0
    bad = tmp_path / "bad.urdf"
    text = shipped.read_text()
    start = text.index('<mass value="', text.index('<link name="pitch_link">'))
    bad.write_text(text[: start + len('<mass value="')] + "-" + text[start + len('<mass value="') :])
    assert cli.main(["check", str(bad)]) == 1
    out = capsys.readouterr().out
    assert "FAIL" in out and "pitch_link" in out and "mass" in out


def test_report_prints_masses_and_paper_comparison(capsys):
    """`wristdyn report` prints the masses, limits, M and G at the report poses, and the paper comparison."""
    assert cli.main(["report"]) == 0
    out = capsys.readouterr().out
    for word in ("total moving mass", "joint limits", "M(q)", "G(q)", "paper vs full model"):
        assert word in out


def test_urdf_check_passes_on_committed_files():
    """`wristdyn urdf --check` exits 0: the committed URDF and its README table are up to date."""
    assert cli.main(["urdf", "--check"]) == 0


def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def test_setup_file_toml(tmp_path):
    """A TOML set-up is parsed: degrees converted, hydraulic overrides applied, controller options kept."""
    path = _write(
        tmp_path / "run.toml",
        """
[simulation]
duration = 0.5
payload = 4.0
f_tool = [0.0, 0.0, 20.0]

[reference]
type = "minimum_jerk"
q0_deg = [0, 0, 0]
q1_deg = [10, -5, 30]
t0 = 0.05
duration = 0.3

[controller]
feedforward = false
kp = [8.0, 9.0, 0.2]

[hydraulics.pitch_cylinder]
bore = 0.05

[hydraulics.supply]
compensator_pressure_MPa = 18.1
""",
    )
    setup = load_setup(path)
    assert setup.duration == 0.5 and setup.payload == 4.0 and setup.f_tool == (0.0, 0.0, 20.0)
    assert isinstance(setup.reference, MinimumJerk)
    np.testing.assert_allclose(setup.reference.sample(1.0).q, np.radians([10, -5, 30]))
    assert setup.hydraulics.pitch_cylinder.bore == 0.05
    assert setup.hydraulics.swing_cylinder.bore == 0.040
    assert setup.hydraulics.supply.compensator_pressure == pytest.approx(18.1e6)
    assert setup.controller == {"feedforward": False, "kp": [8.0, 9.0, 0.2]}


def test_setup_file_yaml(tmp_path):
    """The same schema reads from YAML."""
    path = _write(tmp_path / "run.yaml", "simulation:\n  duration: 0.2\nreference:\n  type: hold\n  q_deg: [5, 5, 0]\n")
    setup = load_setup(path)
    assert setup.duration == 0.2
    np.testing.assert_allclose(setup.reference.sample(0.0).q, np.radians([5, 5, 0]))


@pytest.mark.parametrize(
    ("text", "field"),
    [
        ("[simulation]\nduraton = 1.0\n", "simulation.duraton"),
        ("[simulation]\nduration = -1.0\n", "simulation.duration"),
        ("[reference]\ntype = 'spline'\n", "reference.type"),
        ("[reference]\ntype = 'hold'\nq_deg = [1, 2]\n", "reference.q_deg"),
        ("[hydraulics.pitch_cylinder]\nbroe = 0.05\n", "hydraulics.pitch_cylinder.broe"),
        ("[hydraulics.pitch_cylinder]\nrod = 0.06\n", "Cylinder.rod"),
        ("[hydraulics.pump]\nmax_flow = 1.0\n", "hydraulics.pump"),
        ("[extra]\na = 1\n", ".extra"),
    ],
)
def test_setup_file_errors_name_the_field(tmp_path, text, field):
    """A bad set-up file raises ParameterError naming the table and key (and the allowed values)."""
    with pytest.raises(ParameterError) as exc:
        load_setup(_write(tmp_path / "bad.toml", text))
    assert field in exc.value.field


def test_simulate_command_runs_a_file(tmp_path, capsys):
    """`wristdyn simulate FILE --out DIR` runs the set-up, prints the summary and writes the CSV."""
    path = _write(
        tmp_path / "run.toml",
        "[simulation]\nduration = 0.1\n[reference]\ntype = 'step'\nq1_deg = [2, 0, 0]\nt_step = 0.02\n",
    )
    out = tmp_path / "out"
    assert cli.main(["simulate", str(path), "--out", str(out), "--no-plots", "--quiet"]) == 0
    text = capsys.readouterr().out
    assert "pitch" in text and "energy" in text
    assert (out / "simulation.csv").exists()


def test_simulate_command_bad_file_exits_2(tmp_path, capsys):
    """A bad set-up file exits with code 2 and an error message that names the field and allowed range."""
    path = _write(tmp_path / "run.toml", "[simulation]\nduration = 'long'\n")
    assert cli.main(["simulate", str(path), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "simulation.duration" in err and "finite number" in err


def test_demo_writes_every_output(tmp_path):
    """The main job writes the summary, CSV, every PNG plot and the offline HTML animation."""
    from wristdyn.demo import run_demo
    from wristdyn.plotting import REPORT_FILES

    outputs = run_demo(tmp_path / "demo", duration=0.3, progress=False)
    names = {p.name for p in outputs.files}
    assert {"summary.txt", "simulation.csv", "animation.html"} <= names
    assert {f"{stem}.png" for stem in REPORT_FILES} <= names
    for p in outputs.files:
        assert p.exists() and p.stat().st_size > 500, p
    assert "natural frequencies" in outputs.summary
    assert math.isfinite(outputs.result.energy_balance()["relative_residual"])

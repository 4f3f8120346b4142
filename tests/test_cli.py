"""The `wristdyn` command line and the TOML/YAML set-up files (wristdyn.cli.commands, wristdyn.cli.config)."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from wristdyn.cli import commands as cli
from wristdyn.cli.config import load_setup
from wristdyn.errors import ParameterError
from wristdyn.trajectory import MinimumJerk

REPO = Path(__file__).resolve().parent.parent


def test_help_lists_every_subcommand(capsys):
    """`wristdyn --help` exits 0 and names every sub-command."""
    with pytest.raises(SystemExit) as exc:
        cli.main(["--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    for name in ("demo", "simulate", "view", "check", "report", "bench", "urdf", "linearize"):
        assert name in out


def test_linearize_prints_the_poles_of_the_linear_model(capsys):
    """`wristdyn linearize` prints u0 and the poles: lossless at q = 0 with 10 kg, the natural frequencies."""
    import numpy as np

    import wristdyn

    assert cli.main(["linearize", "--q", "0", "0", "0", "--payload", "10", "--lossless"]) == 0
    out = capsys.readouterr().out
    assert "19 states" in out and "equilibrium valve commands" in out
    printed = [float(line.split()[0]) for line in out.splitlines() if line.startswith(" " * 21) and line.strip()]
    lossless = wristdyn.default_hydraulics().lossless()
    for f in wristdyn.natural_frequencies(wristdyn.load(), np.zeros(3), lossless, payload=10.0):
        assert min(abs(p - f) for p in printed) < 1e-3 * f, (f, printed)
    assert any(abs(p - 60.0) < 1e-3 for p in printed)  # the valves' spool modes
    # lossless: nothing damps the oil columns, and the closed loop under the default PID says so
    assert "closed loop, PID at 1000 Hz: UNSTABLE" in out
    assert "valves: no scaling of the PID gains gives the pitch, swing and roll loops 6 dB / 45 deg" in out


def test_linearize_prints_the_closed_loop_bandwidth_and_margins(capsys):
    """`wristdyn linearize` prints the closed loop's bandwidth and margins per axis, the valve answer (default circuit).

    The printed numbers are ClosedLoopModel.bandwidth() and margins() of the centred-null model, the valve line
    valve_limit's sentence.
    """
    import numpy as np

    import wristdyn
    from wristdyn.analysis.valves import centred_null, valve_limit

    assert cli.main(["linearize", "--q", "0", "0", "0", "--payload", "10"]) == 0
    out = capsys.readouterr().out
    wrist, h = wristdyn.load(), wristdyn.default_hydraulics()
    loop = wristdyn.linearize(wrist, np.zeros(3), payload=10.0, hydraulics=centred_null(h)).closed_loop()
    bandwidth, margins = loop.bandwidth(), loop.margins()
    line = next(t for t in out.splitlines() if t.startswith("closed loop, PID at 1000 Hz: stable"))
    for i, name in enumerate(("pitch", "swing", "roll")):
        shown = (
            f"{name} {bandwidth[i]:.1f} Hz, {margins.gain_margin_db[i]:.1f} dB, {margins.phase_margin_deg[i]:.0f} deg"
        )
        assert shown in line, (shown, line)
    assert f"valves: {valve_limit(wrist, np.zeros(3), payload=10.0, hydraulics=h).sentence()}" in out


@pytest.mark.parametrize("argv", [["linearize", "--payload", "-1"], ["linearize", "--q", "0", "nan", "0"]])
def test_linearize_refuses_bad_input(argv, capsys):
    """A negative payload or a non-finite angle is refused by the parser (exit 2, naming the value)."""
    with pytest.raises(SystemExit) as exc:
        cli.main(argv)
    assert exc.value.code == 2
    assert "not a finite" in capsys.readouterr().err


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
        ("[hydraulics.pitch_cylinder]\nrod = 0.06\n", "hydraulics.pitch_cylinder.rod"),
        ("[hydraulics.pump]\nmax_flow = 1.0\n", "hydraulics.pump"),
        ("[extra]\na = 1\n", "extra"),
    ],
)
def test_setup_file_errors_name_the_field(tmp_path, text, field):
    """A bad set-up file raises ParameterError naming the table and key (and the allowed values)."""
    with pytest.raises(ParameterError) as exc:
        load_setup(_write(tmp_path / "bad.toml", text))
    assert field in exc.value.field


def test_simulate_command_runs_a_file(tmp_path, capsys):
    """`wristdyn simulate FILE --out DIR` runs the set-up, prints the summary, writes the CSV and summary.txt."""
    path = _write(
        tmp_path / "run.toml",
        "[simulation]\nduration = 0.1\n[reference]\ntype = 'step'\nq1_deg = [2, 0, 0]\nt_step = 0.02\n",
    )
    out = tmp_path / "out"
    assert cli.main(["simulate", str(path), "--out", str(out), "--no-plots", "--quiet"]) == 0
    text = capsys.readouterr().out
    assert "pitch" in text and "energy" in text
    assert (out / "simulation.csv").exists()
    assert "energy" in (out / "summary.txt").read_text()
    for name in ("simulation.csv", "summary.txt", "animation.html"):
        assert str(out / name) in text


def test_simulate_command_bad_file_exits_2(tmp_path, capsys):
    """A bad set-up file exits with code 2 and an error message that names the field and allowed range."""
    path = _write(tmp_path / "run.toml", "[simulation]\nduration = 'long'\n")
    assert cli.main(["simulate", str(path), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "simulation.duration" in err and "finite number" in err


def test_demo_writes_every_output(tmp_path):
    """The main job writes the summary, CSV, every PNG plot and the offline HTML animation."""
    from wristdyn.cli.demo import run_demo
    from wristdyn.viz.plots import REPORT_FILES

    outputs = run_demo(tmp_path / "demo", duration=0.3, progress=False)
    names = {p.name for p in outputs.files}
    assert {"summary.txt", "simulation.csv", "animation.html"} <= names
    assert {f"{stem}.png" for stem in REPORT_FILES} <= names
    for p in outputs.files:
        assert p.exists() and p.stat().st_size > 500, p
    assert "natural frequencies" in outputs.summary
    # decision 4: the closed-loop bandwidth and margins per axis, and whether the valves limit them
    assert "design rule" not in outputs.summary and "valve bandwidth / natural frequency" not in outputs.summary
    closed = [line for line in outputs.summary.splitlines() if line.startswith("linear closed loop, PID at 1000 Hz")]
    assert len(closed) == 1 and all(f"{name} " in closed[0] for name in ("pitch", "swing", "roll"))
    assert "valves: the 60 Hz valves " in outputs.summary
    assert math.isfinite(outputs.result.energy_balance()["relative_residual"])


def test_demo_loop_lines_are_the_closed_loop_and_valve_analysis(wrist):
    """The demo's closed-loop lines: the centred-null model's ClosedLoopModel.summary(), valve_limit's sentence."""
    from wristdyn.analysis.linearize import linearize
    from wristdyn.analysis.valves import FAST_FACTOR, centred_null, valve_limit
    from wristdyn.cli.demo import DEMO_PAYLOAD, loop_lines
    from wristdyn.hydraulics import default_hydraulics

    h = default_hydraulics()
    lines = loop_lines(wrist, np.zeros(3), DEMO_PAYLOAD, h)
    loop = linearize(wrist, np.zeros(3), payload=DEMO_PAYLOAD, hydraulics=centred_null(h)).closed_loop()
    assert lines[0] == f"linear {loop.summary()} (at q = (0, 0, 0) deg, {DEMO_PAYLOAD:g} kg)"
    answer = valve_limit(wrist, np.zeros(3), payload=DEMO_PAYLOAD, hydraulics=h, factors=(1.0, FAST_FACTOR))
    assert lines[1] == f"valves: {answer.sentence()}"


# --- outputs, --strict, exit codes ------------------------------------------------------------
_SHORT_RUN = "[simulation]\nduration = 0.1\n[reference]\ntype = 'step'\nq1_deg = [2, 0, 0]\nt_step = 0.02\n"


def test_simulate_writes_to_wristdyn_out_by_default(tmp_path, monkeypatch, capsys):
    """Without --out, `simulate` writes summary.txt, simulation.csv, animation.html to ./wristdyn-out, listing them."""
    path = _write(tmp_path / "run.toml", _SHORT_RUN)
    monkeypatch.chdir(tmp_path)
    assert cli.main(["simulate", str(path), "--no-plots", "--quiet"]) == 0
    out = capsys.readouterr().out
    folder = tmp_path / "wristdyn-out"
    for name in ("summary.txt", "simulation.csv", "animation.html"):
        assert (folder / name).stat().st_size > 500, name
        assert str(Path("wristdyn-out") / name) in out
    assert "wrote 3 files to" in out and str(folder) in out
    assert "<script" in (folder / "animation.html").read_text()[:200_000]


def test_demo_and_simulate_share_one_writer(tmp_path, monkeypatch):
    """`demo` and `simulate` both write through wristdyn.cli.demo.write_outputs (one writer, not a copy)."""
    import wristdyn.cli.demo

    calls: list[str] = []
    real = wristdyn.cli.demo.write_outputs

    def recording(out_dir, *args, **kwargs):
        calls.append(Path(out_dir).name)
        return real(out_dir, *args, **kwargs)

    monkeypatch.setattr(wristdyn.cli.demo, "write_outputs", recording)
    path = _write(tmp_path / "run.toml", _SHORT_RUN)
    assert cli.main(["simulate", str(path), "--out", str(tmp_path / "sim"), "--no-plots", "--no-html", "--quiet"]) == 0
    assert cli.main(["demo", "--out", str(tmp_path / "dem"), "--duration", "0.05", "--no-plots", "--no-html"]) == 0
    assert calls == ["sim", "dem"]


def _unhealthy(monkeypatch, module, name="simulate"):
    """Make module.simulate return its real result with one synthetic warning."""
    real = getattr(module, name)

    def with_warning(*args, **kwargs):
        result = real(*args, **kwargs)
        result.warnings.append("synthetic: roll did not settle")
        return result

    monkeypatch.setattr(module, name, with_warning)


@pytest.mark.parametrize("strict", [False, True])
def test_simulate_strict_exits_3_on_warnings(tmp_path, monkeypatch, capsys, strict):
    """A run with warnings prints them under WARNING; exit 0 without --strict, 3 with it."""
    import wristdyn.sim.simulation

    _unhealthy(monkeypatch, wristdyn.sim.simulation)
    path = _write(tmp_path / "run.toml", _SHORT_RUN)
    argv = ["simulate", str(path), "--out", str(tmp_path / "o"), "--no-plots", "--no-html", "--quiet"]
    assert cli.main(argv + (["--strict"] if strict else [])) == (3 if strict else 0)
    printed = capsys.readouterr()
    assert "WARNING" in printed.out and "synthetic: roll did not settle" in printed.out
    assert "not healthy" in printed.err


def test_demo_strict_exits_3_on_warnings(tmp_path, monkeypatch, capsys):
    """`demo --strict` exits 3 when the run has warnings, and the summary.txt it writes lists them."""
    import wristdyn.cli.demo

    _unhealthy(monkeypatch, wristdyn.cli.demo)
    out = tmp_path / "d"
    argv = ["demo", "--out", str(out), "--duration", "0.05", "--no-plots", "--no-html", "--quiet", "--strict"]
    assert cli.main(argv) == 3
    assert "synthetic: roll did not settle" in (out / "summary.txt").read_text()


def test_strict_healthy_run_exits_0(tmp_path):
    """A run without warnings exits 0 under --strict."""
    path = _write(tmp_path / "run.toml", _SHORT_RUN)
    argv = ["simulate", str(path), "--out", str(tmp_path / "o"), "--no-plots", "--no-html", "--quiet", "--strict"]
    assert cli.main(argv) == 0


@pytest.mark.parametrize("command", [[], ["simulate"], ["demo"]])
def test_help_documents_exit_codes_and_strict(capsys, command):
    """`--help` (top level, simulate, demo) lists the exit codes 0-3; simulate and demo offer --strict."""
    with pytest.raises(SystemExit):
        cli.main([*command, "--help"])
    out = " ".join(capsys.readouterr().out.split())
    for text in ("0 ok", "1 a check found errors", "2 invalid input or a failed run", "3 the run is not healthy"):
        assert text in out
    if command:
        assert "--strict" in out
    for code in ("0", "1", "2", "3"):
        assert f"* {code} " in (cli.__doc__ or "")


def test_view_help_shows_duration_and_host(capsys):
    """`view --help` offers --duration (default: until Ctrl-C) and --host (default 127.0.0.1)."""
    with pytest.raises(SystemExit):
        cli.main(["view", "--help"])
    out = " ".join(capsys.readouterr().out.split())
    assert "--duration" in out and "until Ctrl-C" in out
    assert "--host" in out and "127.0.0.1" in out


def test_check_missing_file_exits_2(tmp_path, capsys):
    """`wristdyn check missing.urdf` is invalid input: exit 2 naming the file (1 stays for check findings)."""
    assert cli.main(["check", str(tmp_path / "missing.urdf")]) == 2
    assert "missing.urdf" in capsys.readouterr().err


def test_broken_pipe_exits_quietly():
    """Output into a closed pipe ends quietly: exit 0, no traceback (`wristdyn report | head -1`)."""
    exe = str(Path(sys.executable).parent / "wristdyn")
    proc = subprocess.Popen([exe, "report"], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.close()  # the reader is gone before the first write
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 0, err
    assert "Traceback" not in err and "BrokenPipe" not in err
    shell = subprocess.run(
        f"'{exe}' report | head -1", shell=True, capture_output=True, text=True, timeout=120, check=False
    )
    assert shell.stdout.strip() and len(shell.stdout.splitlines()) == 1
    assert "Traceback" not in shell.stderr and "BrokenPipe" not in shell.stderr


# --- an installed (non-editable) copy ------------------------------------------------------
def _snapshot(folder: Path) -> dict[str, tuple[int, int]]:
    return {
        str(p.relative_to(folder)): (p.stat().st_mtime_ns, p.stat().st_size)
        for p in folder.rglob("*")
        if p.is_file() and "__pycache__" not in p.parts
    }


def test_source_checkout_decision():
    """This checkout is a source checkout; a package folder whose parent has no pyproject.toml is not."""
    from wristdyn.design import description

    assert description.source_checkout() is True
    assert (description.SOURCE_ROOT / "pyproject.toml").is_file()


def test_source_checkout_false_without_pyproject(monkeypatch, tmp_path):
    """With the package's parent lacking the project's pyproject.toml (site-packages), it is an installed copy."""
    from wristdyn.design import description

    monkeypatch.setattr(description, "SOURCE_ROOT", tmp_path)
    assert description.source_checkout() is False
    (tmp_path / "pyproject.toml").write_text('[project]\nname = "other"\n')
    assert description.source_checkout() is False


@pytest.fixture
def installed(monkeypatch, tmp_path):
    """Act as an installed copy (source_checkout() False), with the user cache in tmp_path/cache."""
    from wristdyn.design import description

    monkeypatch.setattr(description, "source_checkout", lambda: False)
    monkeypatch.setenv("WRISTDYN_GENERATED_DIR", str(tmp_path / "cache"))
    return tmp_path / "cache" / "hydraulic_wrist.urdf"


def test_installed_bench_says_where_the_scripts_are(installed, capsys):
    """In an installed copy `wristdyn bench` exits 2 saying the scripts are not packaged and how to run them."""
    assert cli.main(["bench", "--quick"]) == 2
    err = " ".join(capsys.readouterr().err.split())
    assert "not packaged" in err and "benchmarks/" in err and "python benchmarks/run_all.py" in err


def test_checkout_bench_finds_the_scripts():
    """In the checkout, the benchmark folder is found beside the package."""
    assert cli.benchmarks_directory() == REPO / "benchmarks"


def test_installed_urdf_check_checks_the_cached_copy(installed, capsys):
    """`urdf --check` in an installed copy checks the user-cache URDF load() uses: missing ok, fresh ok, stale 1."""
    from wristdyn.design import description

    assert cli.main(["urdf", "--check"]) == 0
    assert "not generated yet" in capsys.readouterr().out
    assert description.default_urdf_path() == installed  # what load() uses
    assert cli.main(["urdf", "--check"]) == 0
    assert str(installed) in capsys.readouterr().out
    installed.write_text(installed.read_text().replace("0.00025", "0.00026"))
    assert cli.main(["urdf", "--check"]) == 1
    assert f"{installed} is out of date" in capsys.readouterr().err


def test_installed_urdf_writes_only_to_an_explicit_path_outside(installed, tmp_path, capsys):
    """In an installed copy `urdf` refuses without --out and inside the package folder; writes --out elsewhere."""
    from wristdyn.design import description

    package = REPO / "wristdyn"
    before, before_urdf = _snapshot(package), _snapshot(REPO / "urdf")
    assert cli.main(["urdf"]) == 2
    assert "installed copy" in capsys.readouterr().err
    inside = description.SOURCE_ROOT / "urdf" / "stray.urdf"
    assert cli.main(["urdf", "--out", str(inside)]) == 2
    assert "refusing" in capsys.readouterr().err and not inside.exists()
    assert cli.main(["urdf", "--out", str(package / "x.urdf")]) == 2
    target = tmp_path / "mine.urdf"
    assert cli.main(["urdf", "--out", str(target)]) == 0
    assert target.read_text() == description.urdf_text(description.default_design())
    wrist = __import__("wristdyn").load()
    assert wrist.urdf_path == installed  # the cache copy, not a urdf/ beside the package
    assert _snapshot(package) == before and _snapshot(REPO / "urdf") == before_urdf
    assert not (package / "x.urdf").exists()

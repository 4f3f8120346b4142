"""Set-up files (cli.config): errors that name the file, key, value as written and range; the schema example."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

import wristdyn.cli.config
from wristdyn.cli import commands as cli
from wristdyn.cli.config import load_setup
from wristdyn.errors import ConfigError, ParameterError


def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def _error(tmp_path: Path, text: str) -> ConfigError:
    path = _write(tmp_path / "setup.toml", text)
    with pytest.raises(ConfigError) as exc:
        load_setup(path)
    assert isinstance(exc.value, ParameterError)
    assert exc.value.file == path
    assert str(path) in str(exc.value)
    return exc.value


def test_bore_below_default_rod_blames_the_bore(tmp_path):
    """A bore of 0.02 m (below the default 22 mm rod) names hydraulics.pitch_cylinder.bore, its value and the rod."""
    err = _error(tmp_path, "[hydraulics.pitch_cylinder]\nbore = 0.02\n")
    text = str(err)
    assert err.key == "hydraulics.pitch_cylinder.bore" and err.value == 0.02
    assert "hydraulics.pitch_cylinder.bore = 0.02 is invalid" in text
    assert "rod = 0.022" in text and "< bore = 0.02 m" in text
    assert "Cylinder.rod" not in text


def test_joint_limit_error_in_degrees_with_the_key(tmp_path):
    """q1_deg = [50, 0, 0] beyond the ±35° pitch limit is reported in degrees, naming reference.q1_deg."""
    path = _write(tmp_path / "setup.toml", "[reference]\ntype = 'minimum_jerk'\nq1_deg = [50, 0, 0]\n")
    setup = load_setup(path)
    with pytest.raises(ConfigError) as exc:
        wristdyn.cli.config.check_limits(setup, wristdyn.load())
    text = str(exc.value)
    assert exc.value.key == "reference.q1_deg"
    assert "reference.q1_deg = [50, 0, 0]" in text
    assert "alpha in [-35, 35] deg" in text  # the shipped wrist's pitch limits, ±35° (urdf/README.md)
    assert "rad" not in text and str(path) in text


def test_joint_limit_error_in_radians_for_a_radian_key(tmp_path):
    """q1 = [0, 0.9, 0] [rad] beyond the ±30° = ±π/6 swing limit is reported in radians, naming reference.q1."""
    path = _write(tmp_path / "setup.toml", "[reference]\ntype = 'step'\nq1 = [0, 0.9, 0]\n")
    with pytest.raises(ConfigError, match=r"reference\.q1 = \[0, 0\.9, 0\].*beta in \[-0\.523599, 0\.523599\] rad"):
        wristdyn.cli.config.check_limits(load_setup(path), wristdyn.load())


def test_sine_reference_leaving_the_limits_names_the_reference(tmp_path):
    """A sine whose centre is inside but centre + amplitude (20° + 30° = 50°) is not: the peak, in degrees."""
    path = _write(
        tmp_path / "s.toml", "[reference]\ntype = 'sine'\ncenter_deg = [20, 0, 0]\namplitude_deg = [30, 0, 0]\n"
    )
    with pytest.raises(ConfigError, match=r"reaches alpha = 50 deg: must be within \[-35, 35\] deg"):
        wristdyn.cli.config.check_limits(load_setup(path), wristdyn.load())


def test_unknown_table_is_named_with_a_suggestion(tmp_path):
    """A misspelt table prints as `unknown table [controler]` and suggests [controller]."""
    err = _error(tmp_path, "[controler]\nkp = 1.0\n")
    text = str(err)
    assert "unknown table [controler]" in text
    assert "did you mean [controller]?" in text
    assert ".controler" not in text


def test_unknown_key_and_element_suggestions(tmp_path):
    """A misspelt key or hydraulic element is named with its table and the closest allowed name."""
    assert "did you mean duration?" in str(_error(tmp_path, "[simulation]\nduraton = 1.0\n"))
    assert "did you mean bore?" in str(_error(tmp_path, "[hydraulics.pitch_cylinder]\nbroe = 0.05\n"))
    err = _error(tmp_path, "[hydraulics.pitch_cylindr]\nbore = 0.05\n")
    assert "unknown hydraulic element [hydraulics.pitch_cylindr]" in str(err)
    assert "did you mean pitch_cylinder?" in str(err)


def test_waypoint_times_error_prints_plain_numbers(tmp_path):
    """Decreasing waypoint times are reported as written ([0, 1, 0.5]), without numpy reprs."""
    err = _error(
        tmp_path,
        "[reference]\ntype = 'waypoints'\ntimes = [0.0, 1.0, 0.5]\npoints_deg = [[0, 0, 0], [1, 1, 1], [2, 2, 2]]\n",
    )
    text = str(err)
    assert "reference.times = [0, 1, 0.5]" in text and "strictly increasing" in text
    assert "np." not in text and "float64" not in text


def test_waypoint_points_shape(tmp_path):
    """Waypoint points with a row missing name points_deg and the expected rows, in degrees."""
    err = _error(tmp_path, "[reference]\ntype = 'waypoints'\ntimes = [0, 1, 2]\npoints_deg = [[0, 0, 0], [1, 1, 1]]\n")
    assert err.key == "reference.points_deg" and "3 rows" in str(err) and "[deg]" in str(err)


def test_mpa_keys_answer_in_mpa(tmp_path):
    """A relief pressure below the compensator's, given in MPa, is reported in MPa: value and bound."""
    err = _error(tmp_path, "[hydraulics.supply]\nrelief_pressure_MPa = 10\n")
    text = str(err)
    assert err.key == "hydraulics.supply.relief_pressure_MPa" and err.value == 10
    assert "relief_pressure_MPa = 10 is invalid" in text
    bound = float(re.search(r"> compensator_pressure = ([\d.]+) MPa", text).group(1))
    compensator = wristdyn.hydraulics.default_hydraulics().supply.compensator_pressure
    assert bound == pytest.approx(compensator / 1e6, rel=1e-5)
    assert " Pa" not in text


def test_negative_mpa_value_as_written(tmp_path):
    """A negative pressure in MPa is shown as written (-3), not converted to Pa."""
    text = str(_error(tmp_path, "[hydraulics.supply]\ncompensator_pressure_MPa = -3\n"))
    assert "compensator_pressure_MPa = -3 is invalid" in text and "3000000" not in text


def test_controller_values_are_checked_with_their_key(tmp_path):
    """A negative gain names controller.kp on building the controller; a string gain is refused on reading."""
    path = _write(tmp_path / "c.toml", "[controller]\nkp = [1, -2, 3]\n")
    with pytest.raises(ConfigError, match=r"controller\.kp = \[1, -2, 3\] is invalid: must be finite and >= 0"):
        wristdyn.cli.config.build_controller(load_setup(path), wristdyn.load())
    assert _error(tmp_path, "[controller]\nki = 'high'\n").key == "controller.ki"
    assert _error(tmp_path, "[controller]\nfeedforward = 1\n").key == "controller.feedforward"


def test_controller_gains_override_defaults_per_axis(tmp_path):
    """The file's kp replaces the default per axis; the other gains stay at DEFAULT_GAINS."""
    from wristdyn.control.controller import DEFAULT_GAINS

    path = _write(tmp_path / "c.toml", "[controller]\nkp = [1.5, 2.5, 0.125]\nfeedforward = false\n")
    ctrl = wristdyn.cli.config.build_controller(load_setup(path), wristdyn.load())
    assert [g.kp for g in ctrl.gains] == [1.5, 2.5, 0.125]
    assert [g.ki for g in ctrl.gains] == [g.ki for g in DEFAULT_GAINS]


def test_unreadable_file_names_it(tmp_path):
    """A missing file is a ConfigError naming the path."""
    with pytest.raises(ConfigError, match=r"missing\.toml"):
        load_setup(tmp_path / "missing.toml")


def _docstring_example() -> str:
    """The TOML example of wristdyn.cli.config's docstring, dedented."""
    doc = wristdyn.cli.config.__doc__ or ""
    block = doc.split("::", 1)[1].split("\nUnknown tables", 1)[0]
    lines = [line[4:] if line.startswith("    ") else line for line in block.splitlines()]
    return "\n".join(lines).strip() + "\n"


def test_docstring_example_runs_healthy(tmp_path, capsys):
    """The schema docstring's example, run through `wristdyn simulate --strict`, is healthy: roll reaches 60° ± 1°."""
    text = _docstring_example()
    assert "[controller]" in text and "kp = " in text
    text = text.replace('urdf = "path/to/wrist.urdf"\n', "")  # the shipped wrist
    text = re.sub(r"(?m)^duration = 2\.0", "duration = 1.5", text, count=1)  # the move ends at 1.1 s
    path = _write(tmp_path / "example.toml", text)
    setup = load_setup(path)
    assert setup.duration == 1.5 and setup.urdf is None
    out = tmp_path / "out"
    status = cli.main(["simulate", str(path), "--out", str(out), "--strict", "--no-plots", "--no-html", "--quiet"])
    printed = capsys.readouterr()
    assert status == 0, printed.out + printed.err
    assert "WARNING" not in printed.out
    rows = np.genfromtxt(out / "simulation.csv", delimiter=",", names=True)
    target = np.radians([20.0, -15.0, 60.0])  # the example's q1_deg
    final = np.array([rows[f"{axis}_rad"][-1] for axis in ("alpha", "beta", "gamma")])
    assert np.all(np.abs(final - target) < math.radians(1.0)), np.degrees(final)


def test_starting_state_and_model_options_are_read_and_checked(tmp_path):
    """cylinder_inertia, held_axes and initial_pressures_MPa are read (MPa → Pa); bad values name key, value, range."""
    path = _write(
        tmp_path / "setup.toml",
        "[simulation]\ncylinder_inertia = false\nheld_axes = ['roll']\n"
        "initial_pressures_MPa = { supply = 15.0, pitch_a = 4 }\n",
    )
    setup = load_setup(path)
    assert setup.cylinder_inertia is False and setup.held_axes == ("roll",)
    assert setup.initial_pressures == {"supply": 15e6, "pitch_a": 4e6}
    default = load_setup(_write(tmp_path / "default.toml", "[simulation]\nduration = 1.0\n"))
    assert default.cylinder_inertia is True and default.held_axes == () and default.initial_pressures is None
    cases = [
        ("cylinder_inertia = 1", "simulation.cylinder_inertia", "true or false"),
        ("held_axes = ['yaw']", "simulation.held_axes", "pitch, swing, roll"),
        ("held_axes = ['roll', 'roll']", "simulation.held_axes", "distinct"),
        ("initial_pressures_MPa = { tank = 1.0 }", "simulation.initial_pressures_MPa.tank", "supply, pitch_a"),
        ("initial_pressures_MPa = { supply = -1.0 }", "simulation.initial_pressures_MPa.supply", "(0, 1000] MPa"),
        ("initial_pressures_MPa = { supply = 2000.0 }", "simulation.initial_pressures_MPa.supply", "(0, 1000] MPa"),
    ]
    for line, key, valid in cases:
        err = _error(tmp_path, f"[simulation]\n{line}\n")
        assert err.key == key and valid in str(err), (line, str(err))

"""The error hierarchy of wristdyn.errors, the misuse class, and the raise sites reclassified by it.

ParameterError means a physical value is invalid; a wrong call (type, shape, name, option, combination of
arguments, a model that cannot do what was asked) is a UsageError or one of its subclasses. Every raise site whose
class changed is triggered here (or in the module's own tests, named in the comments) and checked for the new class
and for a message that names the argument or the value. A scan of the source fails on any bare WristdynError.
"""

from __future__ import annotations

import argparse
import ast
import dataclasses
import importlib.metadata
import math
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import wristdyn
from wristdyn import _cache, carrier, errors, trajectory
from wristdyn.carrier import arms
from wristdyn.cli import commands as cli
from wristdyn.control import controller as control
from wristdyn.errors import (
    ArgumentTypeError,
    CacheError,
    ConfigError,
    InputShapeError,
    MissingDependencyError,
    ModelError,
    ParameterError,
    UnknownNameError,
    UnstablePoseError,
    UsageError,
    WristdynError,
)
from wristdyn.hydraulics import default_hydraulics
from wristdyn.model import codegen
from wristdyn.model.closed_chain import cylinder_inertia_effect
from wristdyn.model.paper import paper_parameters
from wristdyn.sim import batch_options, compiled_plant, packing, result, simulation
from wristdyn.sim import timing as sim_timing
from wristdyn.sim.plant import Plant
from wristdyn.trajectory import Hold

SOURCE = Path(wristdyn.__file__).parent


# --- the hierarchy -----------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("cls", "bases"),
    [
        (UsageError, (WristdynError, ValueError)),
        (ArgumentTypeError, (UsageError, TypeError)),
        (UnknownNameError, (UsageError, KeyError)),
        (InputShapeError, (UsageError,)),
        (ModelError, (UsageError,)),
        (ParameterError, (WristdynError, ValueError)),
        (ConfigError, (ParameterError,)),
        (UnstablePoseError, (WristdynError, ValueError)),
        (MissingDependencyError, (WristdynError, RuntimeError)),
        (CacheError, (WristdynError, RuntimeError)),
    ],
    ids=lambda c: c.__name__ if isinstance(c, type) else None,
)
def test_each_class_has_the_documented_bases(cls: type[Exception], bases: tuple[type, ...]) -> None:
    """Each class's direct bases are the ones the module docstring documents."""
    assert cls.__bases__ == bases


def test_misuse_is_not_a_parameter_error() -> None:
    """Misuse classes are not ParameterErrors (ParameterError means physics); all remain ValueErrors."""
    for cls in (UsageError, ArgumentTypeError, UnknownNameError, InputShapeError, ModelError):
        assert not issubclass(cls, ParameterError), cls
        assert issubclass(cls, ValueError), cls
    assert issubclass(ArgumentTypeError, TypeError) and issubclass(UnknownNameError, KeyError)
    assert not issubclass(ParameterError, UsageError)


def test_new_classes_are_exported() -> None:
    """The new classes are in wristdyn.errors.__all__ and, as the same objects, in wristdyn.__all__."""
    names = ("UsageError", "ModelError", "UnstablePoseError", "MissingDependencyError", "CacheError")
    for name in (*names, "ViewerError", "RenderError", "BrowserNotFoundError"):
        assert name in errors.__all__ and name in wristdyn.__all__, name
        assert getattr(wristdyn, name) is getattr(errors, name)


# --- messages and attributes -------------------------------------------------------------------
def test_usage_error_message_and_attributes() -> None:
    """UsageError carries field, value, valid and says 'field = value is invalid: must be valid'."""
    err = UsageError("engine", "fast", '"auto", "python" or "compiled"')
    assert (err.field, err.value, err.valid) == ("engine", "fast", '"auto", "python" or "compiled"')
    assert str(err) == 'engine = \'fast\' is invalid: must be "auto", "python" or "compiled"'


def test_usage_error_shortens_a_long_value() -> None:
    """A large value is shown shortened to 120 characters, ending in '...', in the message (not in .value)."""
    value = list(range(1000))
    err = UsageError("rows", value, "fewer rows")
    shown = str(err).split(" = ", 1)[1].split(" is invalid")[0]
    assert len(shown) == 120 and shown.endswith("...")
    assert err.value is value


def test_input_shape_error_also_has_the_usage_attributes() -> None:
    """InputShapeError keeps name/shape/expected and mirrors them as field/value/valid."""
    err = InputShapeError("x0", (5,), "(20,)")
    assert (err.name, err.shape, err.expected) == ("x0", (5,), "(20,)")
    assert (err.field, err.value, err.valid) == ("x0", (5,), "(20,)")
    assert str(err) == "x0 has shape (5,), expected (20,)"


def test_argument_type_and_unknown_name_keep_their_messages() -> None:
    """ArgumentTypeError and UnknownNameError keep their attributes and message formats under UsageError."""
    err = ArgumentTypeError("duration", "1", "a real number")
    assert (err.field, err.value, err.valid, err.received) == ("duration", "1", "a real number", "str")
    assert str(err) == "duration must be a real number; got str '1'"
    name = UnknownNameError("frame", "nope", "frames: a, b")
    assert str(name) == "unknown frame 'nope'; frames: a, b"


def test_the_other_new_classes_carry_their_values() -> None:
    """UnstablePoseError, MissingDependencyError and CacheError carry the offending value and say it."""
    pose = UnstablePoseError([0.1, 0.2, 0.3], -4.5)
    assert pose.q == [0.1, 0.2, 0.3] and pose.eigenvalue == -4.5
    assert "[0.1, 0.2, 0.3]" in str(pose) and "-4.5" in str(pose)
    dep = MissingDependencyError("example-robot-data", "it is not installed", "pip install it", "/x")
    assert (dep.dependency, dep.hint, dep.value) == ("example-robot-data", "pip install it", "/x")
    assert str(dep) == "it is not installed; pip install it"
    cache = CacheError("no writable directory", ["/a", "/b"])
    assert cache.value == ["/a", "/b"] and str(cache) == "no writable directory: ['/a', '/b']"


# --- no bare root class ------------------------------------------------------------------------
def test_no_bare_wristdyn_error_is_raised() -> None:
    """No module of wristdyn/ raises the bare root class WristdynError(...) (every raise names a kind)."""
    found = []
    for path in sorted(SOURCE.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Raise) and node.exc is not None:
                exc = node.exc.func if isinstance(node.exc, ast.Call) else node.exc
                name = exc.attr if isinstance(exc, ast.Attribute) else getattr(exc, "id", None)
                if name == "WristdynError":
                    found.append(f"{path.relative_to(SOURCE)}:{node.lineno}")
    assert found == []
    assert len(list(SOURCE.rglob("*.py"))) > 20  # the scan saw the package


# --- the raise sites ---------------------------------------------------------------------------
@pytest.fixture(scope="module")
def bare(tmp_path_factory: pytest.TempPathFactory, urdf_text: str, edit_once: Callable[..., str]) -> wristdyn.Wrist:
    """The shipped wrist without its <wristdyn><cylinder> data (no cylinder bodies)."""
    start = urdf_text.index("    <cylinder ")
    end = urdf_text.index("  </wristdyn>")
    path = tmp_path_factory.mktemp("bare") / "no_cylinders.urdf"
    path.write_text(edit_once(urdf_text, urdf_text[start:end], ""))
    w = wristdyn.load(path)
    assert w.cylinder_bodies is None
    return w


def _gains() -> list[Any]:
    return [control.DEFAULT_GAINS[0]] * 2


def _simulate(wrist: wristdyn.Wrist, **kw: Any) -> Any:
    return wristdyn.simulate(wrist, Hold(np.zeros(3)), 0.01, engine="python", **kw)


# (site, call(wrist, bare, tmp_path), class, text the message must contain)
SITES: list[tuple[str, Callable[[Any, Any, Path], Any], type[Exception], str]] = [
    ("errors.choice", lambda w, b, p: errors.choice("integrator", "euler", ("dopri5", "rk4")), UsageError, "'euler'"),
    (
        "model:cylinder_inertia",
        lambda w, b, p: b.actuator_dynamics(np.array([0.03, 0.04, 0.5]), np.zeros(3), cylinder_inertia=True),
        ModelError,
        "cylinder_inertia = True",
    ),
    ("compiled:_load_vector", lambda w, b, p: packing._load_vector(lambda t: np.zeros(3)), UsageError, "f_tool"),
    (
        "compiled:disturbance",
        lambda w, b, p: compiled_plant.CompiledPlant(Plant(w, default_hydraulics(), disturbance=lambda t: np.zeros(3))),
        UsageError,
        "disturbance",
    ),
    (
        "compiled:f_tool missing",
        lambda w, b, p: compiled_plant.CompiledPlant(Plant(w, default_hydraulics(), f_tool=lambda t: np.ones(3))),
        UsageError,
        "f_tool = None",
    ),
    (
        "compiled:f_tool value",
        lambda w, b, p: compiled_plant.CompiledPlant(
            Plant(w, default_hydraulics(), f_tool=lambda t: np.ones(3)), f_tool=[1.0, 1.0, 2.0]
        ),
        UsageError,
        "f_tool = [1.0, 1.0, 2.0]",
    ),
    (
        "compiled:payload",
        lambda w, b, p: compiled_plant.CompiledPlant(
            Plant(w.with_payload(1.0), default_hydraulics()), unloaded=w, payload=2.0
        ),
        UsageError,
        "payload = 2.0",
    ),
    (
        "batch:gains",
        lambda w, b, p: batch_options.BatchOptions(gains=_gains()),
        UsageError,
        "gains",
    ),
    (
        "batch:row_counts",
        lambda w, b, p: batch_options.BatchOptions(payload=[1.0, 2.0], seeds=[1, 2, 3]),
        UsageError,
        "run_batch = {'payload': 2, 'seeds': 3}",
    ),
    ("carrier:prefix", lambda w, b, p: carrier.mount(w, "ur5", prefix=""), UsageError, "prefix = ''"),
    (
        "carrier:frame",
        lambda w, b, p: carrier.mount(w, "ur5", frame="nope", geometry=False),
        UnknownNameError,
        "unknown frame 'nope'",
    ),
    (
        "simulation:timing integrator",
        lambda w, b, p: sim_timing.timing(1.0, integrator="euler"),
        UsageError,
        "integrator = 'euler'",
    ),
    (
        "simulation:timing rates",
        lambda w, b, p: sim_timing.timing(1.0, sample_rate=300.0),
        UsageError,
        "sample_rate = 300.0",
    ),
    ("simulation:timing rk4 step", lambda w, b, p: sim_timing.timing(1.0, integrator="rk4"), UsageError, "step = None"),
    (
        "simulation:_as_load",
        lambda w, b, p: simulation._as_load(lambda t: np.zeros(2), "f_tool", (3, 6)),
        UsageError,
        "f_tool = (2,)",
    ),
    ("simulation:probe", lambda w, b, p: _simulate(w, f_tool=lambda t: 1 / 0), UsageError, "ZeroDivisionError"),
    ("simulation:base_motion", lambda w, b, p: _simulate(w, base_motion=lambda t: 5), UsageError, "base_motion = 5"),
    (
        "simulation:reference",
        lambda w, b, p: wristdyn.simulate(w, lambda t: 1 / 0, 0.01, engine="python"),
        UsageError,
        "reference",
    ),
    ("simulation:from_csv", lambda w, b, p: result.SimResult.from_csv(p / "none.csv"), UsageError, "none.csv"),
    (  # f_tool with base_motion is allowed now (decision 6); its axes are an option
        "options:f_tool_frame",
        lambda w, b, p: _simulate(w, f_tool=[0.0, 0.0, 1.0], f_tool_frame="flange"),
        UsageError,
        "f_tool_frame = 'flange'",
    ),
    (
        "closed_chain:cylinder_inertia_effect",
        lambda w, b, p: cylinder_inertia_effect(b, 3),
        ModelError,
        "wrist.cylinder_bodies = None",
    ),
    ("trajectory:_vec3", lambda w, b, p: Hold([0.0, 0.0]), InputShapeError, "Hold.q has shape (2,)"),
    ("trajectory:as_trajectory", lambda w, b, p: trajectory.as_trajectory("sine"), UsageError, "'sine'"),
    (
        "trajectory:Table.interpolation",
        lambda w, b, p: trajectory.Table([0.0, 1.0], np.zeros((2, 3)), "cubicc"),
        UsageError,
        "'cubicc'",
    ),  # type: ignore[arg-type]
    (
        "control:PIDController wrist",
        lambda w, b, p: control.PIDController(None, default_hydraulics(), feedforward=True),
        UsageError,
        "wrist = None",
    ),
    (
        "control:PIDController feedforward",
        lambda w, b, p: control.PIDController(w, feedforward=1),
        ArgumentTypeError,
        "feedforward must be True or False; got int 1",
    ),  # type: ignore[arg-type]
    (
        "control:_finite_time",
        lambda w, b, p: control.AngleSensors().measure("x", np.zeros(3)),
        ArgumentTypeError,
        "t must be a finite time",
    ),  # type: ignore[arg-type]
    (
        "hydraulics:feedforward axis",
        lambda w, b, p: default_hydraulics().feedforward_command(3, 1.0, 0.0),
        UsageError,
        "axis = 3",
    ),
    (
        "health:thresholds",
        lambda w, b, p: wristdyn.run_warnings(None, thresholds=1),
        ArgumentTypeError,
        "thresholds must be HealthThresholds; got int 1",
    ),  # type: ignore[arg-type]
    (
        "fast:bias_pattern",
        lambda w, b, p: codegen.generate_actuator_dynamics(w.model, bias_pattern=np.ones(2, bool)),
        InputShapeError,
        "bias_pattern has shape (2,)",
    ),
    (
        "fast:frame name",
        lambda w, b, p: codegen.generate_actuator_dynamics(w.model, frame="nope"),
        UnknownNameError,
        "unknown frame 'nope'",
    ),
    (
        "fast:frame id",
        lambda w, b, p: codegen.generate_actuator_dynamics(w.model, frame=10**6),
        UnknownNameError,
        "unknown frame 1000000",
    ),
    (
        "cache:generated_directory",
        lambda w, b, p: _cache.generated_directory(_a_file(p)),
        CacheError,
        "no writable directory",
    ),
    (
        "paper:gravity",
        lambda w, b, p: paper_parameters(wristdyn.load(gravity=[9.81, 0.0, 0.0])),
        ModelError,
        "gravity = [9.81, 0.0, 0.0]",
    ),
    (
        "cli:check",
        lambda w, b, p: cli._cmd_check(argparse.Namespace(urdf=[str(p / "no.urdf")], wrist=False)),
        UsageError,
        "no.urdf",
    ),
]


def _a_file(folder: Path) -> Path:
    path = folder / "a_file"
    path.write_text("not a folder")
    return path


@pytest.mark.parametrize(("site", "call", "cls", "text"), SITES, ids=[s[0] for s in SITES])
def test_raise_site_has_the_new_class_and_names_the_value(
    site: str,
    call: Callable[..., Any],
    cls: type[Exception],
    text: str,
    wrist: wristdyn.Wrist,
    bare: Any,
    tmp_path: Path,
) -> None:
    """The call raises exactly the new class (not a ParameterError unless it is one) with the argument/value named."""
    with pytest.raises(cls) as info:
        call(wrist, bare, tmp_path)
    assert type(info.value) is cls, site
    assert not isinstance(info.value, ParameterError), site
    assert text in str(info.value), (site, str(info.value))


def test_cli_bench_outside_a_checkout_is_a_missing_dependency(monkeypatch: pytest.MonkeyPatch) -> None:
    """`wristdyn bench` in an installed copy raises MissingDependencyError with the how-to of BENCHMARKS_HELP."""
    monkeypatch.setattr(cli, "benchmarks_directory", lambda: None)
    with pytest.raises(MissingDependencyError) as info:
        cli._cmd_bench(argparse.Namespace(quick=True))
    assert info.value.dependency == "benchmarks" and info.value.hint == cli.BENCHMARKS_HELP
    assert cli.BENCHMARKS_HELP in str(info.value)


@pytest.fixture
def fresh_erd() -> Any:
    """example_robot_data_dir's cache emptied before and after the test (its result depends on the environment)."""
    arms.example_robot_data_dir.cache_clear()
    yield
    arms.example_robot_data_dir.cache_clear()


@pytest.mark.usefixtures("fresh_erd")
def test_example_robot_data_folder_without_robots(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    """A configured example-robot-data folder without robots/ is a MissingDependencyError carrying the folder."""
    monkeypatch.setenv(arms.ERD_ENV, str(tmp_path))
    with pytest.raises(MissingDependencyError) as info:
        arms.example_robot_data_dir()
    assert info.value.value == str(tmp_path) and str(tmp_path) in str(info.value)
    assert info.value.hint == arms.ERD_INSTALL_HINT


@pytest.mark.usefixtures("fresh_erd")
def test_example_robot_data_not_installed(monkeypatch: pytest.MonkeyPatch) -> None:
    """With no distribution and nothing on sys.path, example_robot_data_dir raises MissingDependencyError."""

    def missing(name: str) -> Any:
        raise importlib.metadata.PackageNotFoundError(name)

    monkeypatch.delenv(arms.ERD_ENV, raising=False)
    monkeypatch.setattr(arms.importlib.metadata, "distribution", missing)
    monkeypatch.setattr(sys, "path", [])
    with pytest.raises(MissingDependencyError, match="example-robot-data is not installed") as info:
        arms.example_robot_data_dir()
    assert info.value.dependency == arms.ERD_DISTRIBUTION


def test_arm_file_missing_from_example_robot_data(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    """An arm whose URDF is absent from the installed data raises MissingDependencyError naming the file."""
    monkeypatch.setattr(arms, "example_robot_data_dir", lambda: tmp_path)
    with pytest.raises(MissingDependencyError) as info:
        carrier.load_arm("ur5", geometry=False)
    assert info.value.value == str(tmp_path / carrier.ARMS["ur5"].urdf)
    assert str(tmp_path / carrier.ARMS["ur5"].urdf) in str(info.value)


def test_arm_home_pose_of_the_wrong_size(monkeypatch: pytest.MonkeyPatch) -> None:
    """An arm spec whose home pose does not fit the model's nv raises ModelError naming the arm and the pose."""
    monkeypatch.setitem(carrier.ARMS, "ur5", dataclasses.replace(carrier.ARMS["ur5"], home=(0.0, 0.0)))
    with pytest.raises(ModelError) as info:
        carrier.load_arm("ur5", geometry=False)
    assert info.value.value == (0.0, 0.0) and "arm 'ur5' home pose" in str(info.value)


def test_mounted_joint_jacobian_of_an_unknown_joint(wrist: wristdyn.Wrist) -> None:
    """MountedWrist.joint_jacobian of a joint that does not exist raises UnknownNameError listing the joints."""
    mw = carrier.mount(wrist, "ur5", geometry=False)
    with pytest.raises(UnknownNameError) as info:
        mw.joint_jacobian("nope", mw.arm.home, np.zeros(3))
    assert info.value.value == "nope" and mw.arm_joint_names[0] in str(info.value)


def test_unstable_pose_error_from_modal_analysis(monkeypatch: pytest.MonkeyPatch, wrist: wristdyn.Wrist) -> None:
    """A pose whose stiffness has a non-positive eigenvalue raises UnstablePoseError carrying q and the eigenvalue.

    The hydraulic stiffness is replaced by a negative one (a pose made unstable on purpose): the smallest generalised
    eigenvalue of K v = λ M v is then negative.
    """
    from wristdyn.analysis import modal as analysis

    monkeypatch.setattr(analysis, "hydraulic_stiffness", lambda *a, **k: -np.ones(3))
    q = [0.1, -0.2, 0.3]
    with pytest.raises(UnstablePoseError) as info:
        analysis.modal_analysis(wrist, q)
    assert info.value.q == q and info.value.eigenvalue < 0.0 and math.isfinite(info.value.eigenvalue)
    assert "[0.1, -0.2, 0.3]" in str(info.value)

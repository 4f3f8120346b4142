"""Every public entry point refuses bad input with a WristdynError that names the argument (property-based).

Strategies of malformed arguments (wrong types, strings, None, nested and ragged lists, wrong shapes, NaN, ±inf,
negative masses and durations, huge durations, out-of-range strokes and angles) must raise a
:class:`~wristdyn.errors.WristdynError` whose ``name``/``field`` and message name the argument; strategies of valid
arguments must give finite outputs of the right shape. Examples are derandomized (reproducible) and the budgets
keep the file within seconds: a bad ``simulate()`` argument fails at validation, before any integration, and only
a handful of tiny valid runs are made.

Run with ``pytest tests/test_api_errors.py --hypothesis-show-statistics`` to see how many examples each entry
point saw.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import wristdyn
from wristdyn.analysis.modal import hydraulic_stiffness
from wristdyn.errors import (
    ArgumentTypeError,
    InputShapeError,
    JointLimitError,
    NonFiniteError,
    ParameterError,
    StrokeRangeError,
    UnknownNameError,
    URDFError,
    UsageError,
    WristdynError,
)
from wristdyn.trajectory import Hold, MinimumJerk, Sine, Step, Waypoints

WRIST = wristdyn.load()
STRICT = wristdyn.load(strict_limits=True)
G = WRIST.geometry
S1, S2 = WRIST.linkage.pitch.stroke_max, WRIST.linkage.swing.stroke_max
HOLD = Hold(np.array([0.1, -0.05, 0.2]))


def budget(n: int) -> settings:
    """Hypothesis settings: n examples, no deadline (a loaded machine), reproducible, no example database."""
    return settings(
        max_examples=n,
        deadline=None,
        derandomize=True,
        database=None,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
    )


def assert_names(err: BaseException, name: str) -> None:
    """The error is a WristdynError whose name/field starts with ``name`` and whose message contains it."""
    assert isinstance(err, WristdynError), type(err)
    label = getattr(err, "name", None) or getattr(err, "field", None) or ""
    assert str(label).startswith(name), (label, name, str(err))
    assert name in str(err), (name, str(err))


def raises_naming(name: str, call: Callable[[], Any]) -> WristdynError:
    """Run call, assert it raises a WristdynError naming ``name``, and return the error."""
    with pytest.raises(WristdynError) as info:
        call()
    assert_names(info.value, name)
    return info.value


# --- strategies ------------------------------------------------------------------------------------------------
FINITE = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)
NON_FINITE = st.sampled_from([math.nan, math.inf, -math.inf])
ODD_OBJECTS = st.one_of(
    st.text(max_size=6),
    st.none(),
    st.booleans(),
    st.complex_numbers(min_magnitude=1e-3, max_magnitude=1e3, allow_nan=False, allow_infinity=False).filter(
        lambda z: z.imag != 0.0
    ),
    st.dictionaries(st.text(max_size=2), FINITE, max_size=2),
    st.just(object()),
    st.sets(st.integers(0, 5), max_size=3),
)
"""Values that are no real number and no array of real numbers."""


def not_a_number() -> st.SearchStrategy[Any]:
    """Anything but a real scalar: strings, None, bools, complex, containers, arrays, objects."""
    return st.one_of(ODD_OBJECTS, st.lists(FINITE, max_size=3), hnp.arrays(np.float64, st.integers(1, 3)))


def bad_scalar(lower: float = -math.inf, upper: float = math.inf, *, open_lower: bool = False) -> st.SearchStrategy:
    """Invalid values of a real argument valid in [lower, upper] (``(lower, upper]`` if open_lower)."""
    outside = []
    if math.isfinite(lower):
        outside.append(st.floats(max_value=lower, exclude_max=not open_lower, allow_nan=False, allow_infinity=False))
        outside.append(st.just(lower - 1.0))
    if math.isfinite(upper):
        outside.append(st.floats(min_value=upper, exclude_min=True, allow_nan=False, allow_infinity=False))
    return st.one_of(not_a_number(), NON_FINITE, *outside)


def _put(values: list[Any], index: int, item: Any) -> list[Any]:
    out = list(values)
    out[index % len(out)] = item
    return out


def _spoil_array(arr: np.ndarray, index: int, item: float) -> np.ndarray:
    out = arr.copy()
    out.flat[index % out.size] = item
    return out


def bad_vectors(n: int, valid_sizes: tuple[int, ...] | None = None) -> st.SearchStrategy[Any]:
    """Malformed (n,) real vectors: wrong types, strings, None, wrong lengths and shapes, ragged lists, NaN, ±inf.

    Args:
        n: The valid length.
        valid_sizes: All valid lengths (default (n,)); wrong lengths avoid them.
    """
    sizes = valid_sizes or (n,)
    wrong_length = st.integers(0, 8).filter(lambda k: k not in sizes)
    entry_spoilers = st.one_of(st.text(max_size=4), st.none(), NON_FINITE, st.lists(FINITE, min_size=2, max_size=2))
    return st.one_of(
        ODD_OBJECTS,
        FINITE,  # a scalar: shape ()
        NON_FINITE,
        wrong_length.flatmap(lambda k: st.lists(FINITE, min_size=k, max_size=k)),
        wrong_length.flatmap(lambda k: hnp.arrays(np.float64, k, elements=FINITE)),
        st.builds(_put, st.lists(FINITE, min_size=n, max_size=n), st.integers(0, n - 1), entry_spoilers),
        st.builds(
            _spoil_array, hnp.arrays(np.float64, n, elements=FINITE), st.integers(0, n - 1), NON_FINITE
        ),  # the float64 fast path
        st.builds(
            _spoil_array, hnp.arrays(np.float32, n, elements=st.floats(-1e3, 1e3, width=32)), st.integers(0), NON_FINITE
        ),
        hnp.arrays(np.float64, st.sampled_from([(n, 1), (1, n), (n, n), (2, n)]), elements=FINITE),
        st.lists(st.lists(FINITE, min_size=n, max_size=n), min_size=2, max_size=3),  # nested (k, n)
        st.lists(st.lists(FINITE, max_size=3), min_size=2, max_size=4).filter(
            lambda rows: len({len(r) for r in rows}) > 1
        ),
        hnp.arrays(np.bool_, n),
        hnp.arrays(np.complex128, n, elements=st.complex_numbers(min_magnitude=1.0, max_magnitude=10.0)),
        st.lists(st.text(alphabet="0123456789.", min_size=1, max_size=4), min_size=n, max_size=n),
        st.lists(st.booleans(), min_size=n, max_size=n),
    )


def _as_kind(values: list[float], kind: str) -> Any:
    if kind == "array":
        return np.array(values, dtype=np.float64)
    if kind == "float32":
        return np.array(values, dtype=np.float32)
    if kind == "tuple":
        return tuple(values)
    return list(values)


def vectors(elements: list[st.SearchStrategy[float]]) -> st.SearchStrategy[Any]:
    """Valid vectors, one element strategy per entry, as a float64 array, float32 array, list or tuple."""
    return st.builds(_as_kind, st.tuples(*elements).map(list), st.sampled_from(["array", "float32", "tuple", "list"]))


MARGIN = 1e-6  # [rad] or [m]: keeps float32 round-off inside the closed ranges
ANGLES = vectors(
    [
        st.floats(G.alpha_min + MARGIN, G.alpha_max - MARGIN),
        st.floats(G.beta_min + MARGIN, G.beta_max - MARGIN),
        st.floats(-10.0, 10.0),
    ]
)
RATES = vectors([st.floats(-100.0, 100.0)] * 3)
ACTUATOR = vectors([st.floats(MARGIN, S1 - MARGIN), st.floats(MARGIN, S2 - MARGIN), st.floats(-10.0, 10.0)])
STROKES = vectors([st.floats(MARGIN, S1 - MARGIN), st.floats(MARGIN, S2 - MARGIN)])
PIN_CONFIG = vectors([st.floats(-1.0, 1.0)] * 4)
FORCES = st.one_of(vectors([st.floats(-1e3, 1e3)] * 3), vectors([st.floats(-1e3, 1e3)] * 6))

VALID: dict[str, st.SearchStrategy[Any]] = {
    "q": ANGLES,
    "qd": RATES,
    "qdd": RATES,
    "tau": RATES,
    "s": ACTUATOR,
    "sd": RATES,
    "sdd": RATES,
    "forces": RATES,
    "x": STROKES,
    "q_pinocchio": PIN_CONFIG,
    "f_tool": FORCES,
}
BAD: dict[str, st.SearchStrategy[Any]] = {
    name: bad_vectors(4 if name == "q_pinocchio" else 2 if name == "x" else 3, (3, 6) if name == "f_tool" else None)
    for name in VALID
}
BAD["f_tool"] = BAD["f_tool"].filter(lambda v: v is not None)  # None is "no load"

# --- Wrist methods -----------------------------------------------------------------------------------------------
# method -> (argument names, shape of the result: a tuple, "scalar" or a tuple of shapes)
WRIST_METHODS: dict[str, tuple[tuple[str, ...], Any]] = {
    "check_configuration": (("q",), (3,)),
    "pinocchio_configuration": (("q",), (4,)),
    "joint_angles": (("q_pinocchio",), (3,)),
    "tool_position": (("q",), (3,)),
    "base_T_tool": (("q",), (4, 4)),
    "tool_jacobian": (("q",), (6, 3)),
    "mass_matrix": (("q",), (3, 3)),
    "gravity": (("q",), (3,)),
    "potential_energy": (("q",), "scalar"),
    "coriolis_matrix": (("q", "qd"), (3, 3)),
    "kinetic_energy": (("q", "qd"), "scalar"),
    "external_torque": (("q", "f_tool"), (3,)),
    "inverse_dynamics": (("q", "qd", "qdd"), (3,)),
    "forward_dynamics": (("q", "qd", "tau"), (3,)),
    "check_actuator": (("s",), (3,)),
    "actuator_from_joint": (("q",), (3,)),
    "joint_from_actuator": (("s",), (3,)),
    "actuator_ratio": (("s",), ((3,), (3,))),
    "joint_velocity_from_actuator": (("s", "sd"), (3,)),
    "actuator_velocity_from_joint": (("q", "qd"), (3,)),
    "joint_acceleration_from_actuator": (("s", "sd", "sdd"), (3,)),
    "actuator_acceleration_from_joint": (("q", "qd", "qdd"), (3,)),
    "stroke_jacobian": (("x",), (3, 2)),
    "actuator_dynamics": (("s", "sd"), ((3, 3), (3, 3), (3,))),
    "actuator_forces": (("s", "sd", "sdd"), (3,)),
    "actuator_acceleration": (("s", "sd", "forces"), (3,)),
}
WRIST_CASES = [(m, i) for m, (names, _) in WRIST_METHODS.items() for i in range(len(names))]


def _finite_of_shape(out: Any, shape: Any) -> None:
    if shape == "scalar":
        assert isinstance(out, float) and math.isfinite(out), out
        return
    if isinstance(shape[0], tuple):
        assert len(out) == len(shape)
        for part, part_shape in zip(out, shape, strict=True):
            _finite_of_shape(part, part_shape)
        return
    arr = np.asarray(out)
    assert arr.shape == shape, (arr.shape, shape)
    assert np.all(np.isfinite(arr)), arr


@pytest.mark.parametrize(("method", "which"), WRIST_CASES, ids=[f"{m}-{i}" for m, i in WRIST_CASES])
@budget(20)
@given(data=st.data())
def test_wrist_method_refuses_a_malformed_argument(method: str, which: int, data: st.DataObject) -> None:
    """A malformed argument (type, string, None, shape, ragged, NaN, ±inf) of a Wrist method raises naming it."""
    names, _ = WRIST_METHODS[method]
    args = [data.draw(VALID[n]) for n in names]
    args[which] = data.draw(BAD[names[which]], label=names[which])
    raises_naming(names[which], lambda: getattr(WRIST, method)(*args))


@pytest.mark.parametrize("method", list(WRIST_METHODS))
@budget(15)
@given(data=st.data())
def test_wrist_method_gives_finite_output_of_the_right_shape(method: str, data: st.DataObject) -> None:
    """Valid arguments (arrays, float32 arrays, lists, tuples within the ranges) give finite outputs of the shape."""
    names, shape = WRIST_METHODS[method]
    args = [data.draw(VALID[n], label=n) for n in names]
    _finite_of_shape(getattr(WRIST, method)(*args), shape)


@budget(30)
@given(q=ANGLES)
def test_mass_matrix_is_symmetric_positive_definite_for_valid_input(q: Any) -> None:
    """M(q) of any valid input representation is symmetric with eigenvalues > 0."""
    m = WRIST.mass_matrix(q)
    np.testing.assert_allclose(m, m.T, rtol=0, atol=1e-12 * np.abs(m).max())
    assert np.linalg.eigvalsh(m).min() > 0.0


OUT_OF_LIMITS = st.one_of(
    st.tuples(st.floats(G.alpha_max + 1e-9, 1e6) | st.floats(-1e6, G.alpha_min - 1e-9), st.just(0.0), st.just(0.0)),
    st.tuples(st.just(0.0), st.floats(G.beta_max + 1e-9, 1e6) | st.floats(-1e6, G.beta_min - 1e-9), st.just(0.0)),
).map(np.array)


@budget(40)
@given(q=OUT_OF_LIMITS, kind=st.sampled_from(["array", "list"]))
def test_strict_wrist_refuses_angles_beyond_the_limits(q: np.ndarray, kind: str) -> None:
    """A strict wrist refuses α or β beyond the limits with a JointLimitError naming the axis and the range."""
    arg = q if kind == "array" else q.tolist()
    axis = "alpha" if q[0] != 0.0 else "beta"
    for call in (STRICT.mass_matrix, STRICT.gravity, STRICT.tool_position, STRICT.check_configuration):
        err = raises_naming(axis, lambda call=call: call(arg))
        assert isinstance(err, JointLimitError)
        assert "rad" in str(err)
    err = raises_naming("pitch angle" if axis == "alpha" else "swing angle", lambda: WRIST.actuator_from_joint(arg))
    assert isinstance(err, JointLimitError)


OUT_OF_STROKE = st.one_of(
    st.tuples(st.floats(S1 + 1e-9, 1e6) | st.floats(-1e6, -1e-9), st.just(0.01), st.just(0.0)),
    st.tuples(st.just(0.01), st.floats(S2 + 1e-9, 1e6) | st.floats(-1e6, -1e-9), st.just(0.0)),
).map(np.array)


@budget(40)
@given(s=OUT_OF_STROKE)
def test_strokes_beyond_the_range_raise_stroke_range_error(s: np.ndarray) -> None:
    """Actuator coordinates with a stroke outside [0, S] raise StrokeRangeError naming the cylinder and S."""
    name = "pitch stroke" if s[1] == 0.01 else "swing stroke"
    for call in (WRIST.check_actuator, WRIST.joint_from_actuator, WRIST.actuator_ratio):
        err = raises_naming(name, lambda call=call: call(s))
        assert isinstance(err, StrokeRangeError)
    err = raises_naming(name, lambda: WRIST.actuator_dynamics(s, np.zeros(3)))
    assert isinstance(err, StrokeRangeError)


@budget(30)
@given(name=st.text(max_size=8).filter(lambda n: n not in WRIST._frame_ids), q=ANGLES)
def test_unknown_frame_names_raise_unknown_name_error(name: str, q: Any) -> None:
    """frame_position of a frame the model lacks raises UnknownNameError (a KeyError) listing the frames."""
    err = raises_naming("name", lambda: WRIST.frame_position(name, q))
    assert isinstance(err, UnknownNameError) and isinstance(err, KeyError)
    assert "tool" in str(err)


@budget(20)
@given(name=st.one_of(st.none(), st.integers(), st.lists(st.text(max_size=2), max_size=2)), q=ANGLES)
def test_non_string_frame_names_raise_argument_type_error(name: Any, q: Any) -> None:
    """A frame name that is no string raises ArgumentTypeError (a TypeError) naming the argument."""
    err = raises_naming("name", lambda: WRIST.base_T_frame(name, q))
    assert isinstance(err, ArgumentTypeError) and isinstance(err, TypeError)


@budget(25)
@given(clip=st.one_of(st.integers(), st.text(max_size=3), st.none(), st.floats(allow_nan=False)), s=ACTUATOR)
def test_clip_and_cylinder_inertia_must_be_bools(clip: Any, s: Any) -> None:
    """The clip and cylinder_inertia flags take True or False only (1, "yes", None raise naming the argument)."""
    raises_naming("clip", lambda: WRIST.check_actuator(s, clip=clip))
    raises_naming("clip", lambda: WRIST.joint_from_actuator(s, clip=clip))
    raises_naming("cylinder_inertia", lambda: WRIST.actuator_dynamics(s, np.zeros(3), clip))


# --- with_payload --------------------------------------------------------------------------------------------------
NOT_PSD = st.one_of(
    st.floats(1e-6, 10.0).map(lambda a: -a * np.eye(3)),  # negative definite
    st.floats(0.1, 10.0).map(lambda a: np.array([[1.0, a, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])),  # not symmetric
    st.floats(2.0, 10.0).map(lambda a: np.array([[1.0, a, 0.0], [a, 1.0, 0.0], [0.0, 0.0, 1.0]])),  # indefinite
)


@budget(40)
@given(mass=bad_scalar(0.0))
def test_with_payload_refuses_bad_masses(mass: Any) -> None:
    """with_payload refuses strings, None, bools, arrays, NaN, ±inf and negative masses, naming payload."""
    raises_naming("payload", lambda: WRIST.with_payload(mass))


def _not_a_3x3(value: Any) -> bool:
    try:
        return value is not None and np.shape(value) != (3, 3)
    except ValueError:  # ragged nested lists
        return True


@budget(30)
@given(
    inertia=st.one_of(bad_vectors(3).filter(_not_a_3x3), NOT_PSD, hnp.arrays(np.float64, (3, 3), elements=NON_FINITE))
)
def test_with_payload_refuses_bad_inertias(inertia: Any) -> None:
    """with_payload refuses inertias that are not finite symmetric positive semi-definite (3, 3) matrices."""
    raises_naming("inertia", lambda: WRIST.with_payload(1.0, inertia))


@budget(8)
@given(mass=st.floats(0.0, 100.0), diag=st.none() | st.tuples(*[st.floats(0.0, 1.0)] * 3), q=ANGLES)
def test_with_payload_of_valid_input_adds_the_mass(mass: float, diag: Any, q: Any) -> None:
    """A valid payload gives a wrist whose moving mass grew by the payload and whose M(q) is finite."""
    loaded = WRIST.with_payload(mass, None if diag is None else np.diag(diag))
    assert loaded.total_mass == pytest.approx(WRIST.total_mass + mass, rel=1e-12, abs=1e-12)
    _finite_of_shape(loaded.mass_matrix(q), (3, 3))


@budget(20)
@given(com=bad_vectors(3))
def test_with_payload_refuses_bad_centres_of_mass(com: Any) -> None:
    """with_payload refuses a centre of mass that is not a finite (3,) vector, naming center_of_mass."""
    raises_naming("center_of_mass", lambda: WRIST.with_payload(1.0, center_of_mass=com))


def test_with_payload_center_of_mass_is_a_point_mass_there() -> None:
    """A payload with its centre of mass off P adds m·g·J_c to G(q), J_c the Jacobian of the point P + R·c.

    The point's Jacobian is taken by central differences of its position (the tool frame's position plus the
    tool axes times c), independently of the code; seeded poses and offset. A payload at P keeps its origin
    record; one off P does not (the engine's payload is a point mass at P).
    """
    rng = np.random.default_rng(23)
    com = rng.uniform(-0.05, 0.05, 3)
    mass = 3.7
    loaded = WRIST.with_payload(mass, center_of_mass=com)
    assert loaded.total_mass == pytest.approx(WRIST.total_mass + mass, rel=1e-12)
    assert loaded.payload_origin is None and WRIST.with_payload(mass).payload_origin == (WRIST, mass)
    g = np.asarray(WRIST.gravity_vector, dtype=float)
    for _ in range(3):
        q = rng.uniform([-0.5, -0.4, -3.0], [0.5, 0.4, 3.0])

        def point(q: np.ndarray) -> np.ndarray:
            pose = WRIST.base_T_tool(q)
            return pose[:3, 3] + pose[:3, :3] @ com

        h = 1e-6
        jac = np.column_stack([(point(q + h * e) - point(q - h * e)) / (2 * h) for e in np.eye(3)])
        expected = WRIST.gravity(q) - mass * jac.T @ g
        np.testing.assert_allclose(loaded.gravity(q), expected, rtol=1e-7, atol=1e-7)


# --- linkage methods -----------------------------------------------------------------------------------------------
STROKE_METHODS = [
    "angle",
    "ratio",
    "ratio_derivative",
    "moment_arm",
    "transmission_angle",
    "length",
    "derivatives",
    "check_stroke",
    "base_angle_derivatives",
]
BAD_STROKE_VALUES = st.one_of(
    ODD_OBJECTS,
    NON_FINITE,
    st.lists(st.one_of(st.text(max_size=3), st.none()), min_size=1, max_size=3),
    st.lists(st.lists(FINITE, max_size=3), min_size=2, max_size=3).filter(lambda rows: len({len(r) for r in rows}) > 1),
    hnp.arrays(np.float64, st.integers(1, 4), elements=NON_FINITE),
    hnp.arrays(np.bool_, st.integers(1, 3)),
)
LINKAGE_CASES = [(link, m) for link in ("pitch", "swing") for m in STROKE_METHODS]


@pytest.mark.parametrize(("link", "method"), LINKAGE_CASES, ids=[f"{a}-{b}" for a, b in LINKAGE_CASES])
@budget(20)
@given(x=BAD_STROKE_VALUES)
def test_linkage_refuses_malformed_strokes(link: str, method: str, x: Any) -> None:
    """Stroke maps refuse strings, None, bools, ragged lists, NaN and ±inf, naming the cylinder's stroke."""
    lk = getattr(WRIST.linkage, link)
    raises_naming(f"{link} stroke", lambda: getattr(lk, method)(x))


@pytest.mark.parametrize(("link", "method"), LINKAGE_CASES, ids=[f"{a}-{b}" for a, b in LINKAGE_CASES])
@budget(12)
@given(data=st.data())
def test_linkage_refuses_strokes_beyond_the_range(link: str, method: str, data: st.DataObject) -> None:
    """A stroke below 0 or above S (scalar or inside an array) raises StrokeRangeError with the range [0, S]."""
    lk = getattr(WRIST.linkage, link)
    bad = data.draw(st.floats(lk.stroke_max + 1e-9, 1e9) | st.floats(-1e9, -1e-9), label="x")
    as_array = data.draw(st.booleans(), label="as_array")
    x = np.array([0.5 * lk.stroke_max, bad]) if as_array else bad
    err = raises_naming(f"{link} stroke", lambda: getattr(lk, method)(x))
    assert isinstance(err, StrokeRangeError)
    assert f"[0, {lk.stroke_max:.10g}] m" in str(err)


@pytest.mark.parametrize(("link", "method"), LINKAGE_CASES, ids=[f"{a}-{b}" for a, b in LINKAGE_CASES])
@budget(12)
@given(data=st.data())
def test_linkage_gives_finite_output_for_strokes_in_range(link: str, method: str, data: st.DataObject) -> None:
    """Strokes in [0, S] (scalars, ints, arrays) give finite outputs of the input's shape."""
    lk = getattr(WRIST.linkage, link)
    element = st.floats(0.0, lk.stroke_max)
    x = data.draw(st.one_of(element, st.just(0), hnp.arrays(np.float64, st.integers(1, 4), elements=element)))
    out = getattr(lk, method)(x)
    for part in out if isinstance(out, tuple) else (out,):
        arr = np.asarray(part)
        assert arr.shape == np.shape(x)
        assert np.all(np.isfinite(arr))


@pytest.mark.parametrize("link", ["pitch", "swing"])
@budget(25)
@given(data=st.data())
def test_linkage_stroke_refuses_bad_angles(link: str, data: st.DataObject) -> None:
    """stroke() refuses non-numbers and NaN (naming the angle) and angles beyond the limits (JointLimitError)."""
    lk = getattr(WRIST.linkage, link)
    bad = data.draw(
        st.one_of(BAD_STROKE_VALUES, st.floats(lk.angle_max + 1e-9, 1e6), st.floats(-1e6, lk.angle_min - 1e-9))
    )
    raises_naming(f"{link} angle", lambda: lk.stroke(bad))


@budget(25)
@given(x=bad_vectors(2), l0=st.floats(0.1, 1.0))
def test_linkages_stroke_jacobian_refuses_malformed_strokes(x: Any, l0: float) -> None:
    """Linkages.stroke_jacobian refuses a malformed stroke pair (types, shapes, NaN, ±inf), naming x."""
    raises_naming("x", lambda: WRIST.linkage.stroke_jacobian(x, l0))


@budget(25)
@given(l0=bad_scalar(0.0, open_lower=True))
def test_linkages_stroke_jacobian_refuses_bad_l0(l0: Any) -> None:
    """Linkages.stroke_jacobian refuses an l0 that is not a finite length > 0."""
    raises_naming("l0", lambda: WRIST.linkage.stroke_jacobian(np.array([0.01, 0.01]), l0))


# --- load ----------------------------------------------------------------------------------------------------------
LOAD_BAD: dict[str, st.SearchStrategy[Any]] = {
    "gravity": bad_vectors(3),
    "armature": st.one_of(
        bad_vectors(3).filter(lambda v: v is not None), st.tuples(st.floats(-1e3, -1e-9), FINITE, FINITE)
    ),
    "joint_damping": st.one_of(
        ODD_OBJECTS,
        NON_FINITE,
        st.floats(-1e3, -1e-9),
        st.lists(FINITE, min_size=2, max_size=2),
        st.just([1.0, "a", 1.0]),
    ),
    "strict_limits": st.one_of(st.integers(), st.text(max_size=3), st.none(), st.floats(allow_nan=False)),
    "urdf_path": st.one_of(
        st.integers(), st.floats(allow_nan=False), st.lists(st.text(max_size=2), max_size=2), st.just(b"x.urdf")
    ),
}


@pytest.mark.parametrize("name", list(LOAD_BAD))
@budget(20)
@given(data=st.data())
def test_load_refuses_bad_keyword_arguments(name: str, data: st.DataObject) -> None:
    """load() refuses bad gravity, armature, joint_damping, strict_limits and urdf_path, naming the argument."""
    value = data.draw(LOAD_BAD[name], label=name)
    raises_naming(name, lambda: wristdyn.load(**{name: value}))


@budget(10)
@given(stem=st.text(alphabet="abcdefghij", min_size=1, max_size=8), junk=st.text(max_size=30))
def test_load_refuses_missing_directory_and_malformed_urdfs(tmp_path_factory: Any, stem: str, junk: str) -> None:
    """A missing file, a directory and malformed XML raise URDFError naming the file."""
    folder = tmp_path_factory.mktemp("urdf")
    missing = folder / f"{stem}.urdf"
    for path in (missing, folder):
        with pytest.raises(URDFError) as info:
            wristdyn.load(path)
        assert str(path) in str(info.value)
    broken = folder / f"{stem}_broken.urdf"
    broken.write_text(f"<robot name='x'><link {junk}")
    with pytest.raises(URDFError) as info:
        wristdyn.load(os.fspath(broken))
    assert str(broken) in str(info.value)


# --- analysis ------------------------------------------------------------------------------------------------------
Q_MODAL = np.array([0.1, 0.05, 0.0])
ANALYSIS_BAD: dict[str, st.SearchStrategy[Any]] = {
    "payload": bad_scalar(0.0),
    "q": bad_vectors(3),
    "hydraulics": st.one_of(
        st.integers(), st.text(max_size=3), st.just(object()), st.dictionaries(st.text(max_size=2), FINITE)
    ),
    "pressures": st.one_of(bad_vectors(6), st.lists(st.floats(-1e7, 0.0), min_size=6, max_size=6)),
    "gravity_stiffness": st.one_of(st.integers(), st.text(max_size=3), st.none()),
    "wrist": st.one_of(st.none(), st.integers(), st.text(max_size=3)),
}


@pytest.mark.parametrize("name", list(ANALYSIS_BAD))
@budget(20)
@given(data=st.data())
def test_modal_analysis_refuses_bad_arguments(name: str, data: st.DataObject) -> None:
    """modal_analysis and natural_frequencies refuse bad wrist, q, hydraulics, payload, pressures, naming them."""
    value = data.draw(ANALYSIS_BAD[name], label=name)
    kwargs: dict[str, Any] = {"wrist": WRIST, "q": Q_MODAL, name: value}
    raises_naming(name, lambda: wristdyn.modal_analysis(**kwargs))
    if name in ("payload", "q", "hydraulics", "wrist"):
        raises_naming(name, lambda: wristdyn.natural_frequencies(**kwargs))


@budget(20)
@given(q=OUT_OF_LIMITS)
def test_modal_analysis_refuses_poses_beyond_the_limits(q: np.ndarray) -> None:
    """natural_frequencies refuses a pose beyond the joint limits with a JointLimitError naming the axis."""
    axis = "alpha" if q[0] != 0.0 else "beta"
    err = raises_naming(axis, lambda: wristdyn.natural_frequencies(WRIST, q))
    assert isinstance(err, JointLimitError)


@budget(6)
@given(payload=st.floats(0.0, 20.0), q=vectors([st.floats(-0.3, 0.3), st.floats(-0.3, 0.3), st.floats(-3.0, 3.0)]))
def test_natural_frequencies_of_valid_input_are_finite_and_positive(payload: float, q: Any) -> None:
    """Valid poses and payloads give three finite, positive natural frequencies."""
    f = wristdyn.natural_frequencies(WRIST, q, payload=payload)
    assert f.shape == (3,) and np.all(np.isfinite(f)) and np.all(f > 0.0)


@budget(20)
@given(
    s=bad_vectors(3),
    hyd=st.one_of(st.none(), st.integers(), st.text(max_size=2)),
)
def test_hydraulic_stiffness_refuses_bad_arguments(s: Any, hyd: Any) -> None:
    """hydraulic_stiffness refuses malformed actuator coordinates (s) and non-HydraulicParameters (hydraulics)."""
    raises_naming("s", lambda: hydraulic_stiffness(WRIST, s, wristdyn.default_hydraulics()))
    raises_naming("hydraulics", lambda: hydraulic_stiffness(WRIST, np.array([0.01, 0.01, 0.0]), hyd))


# --- simulate ------------------------------------------------------------------------------------------------------
def _returning(value: Any) -> Callable[[float], Any]:
    return lambda t: value


def _raising(t: float) -> Any:
    raise RuntimeError("user callable failed")


def _controller(sample_rate: Any, has_reset: bool, has_update: bool, arity_ok: bool = True) -> Any:
    """A user controller class instance; a member missing, or (arity_ok False) taking too few arguments."""
    members: dict[str, Any] = {}
    if sample_rate is not _MISSING:
        members["sample_rate"] = sample_rate
    if has_reset:
        members["reset"] = (lambda self, t, q: None) if arity_ok else (lambda self: None)
    if has_update:
        members["update"] = lambda self, t, q, reference: np.zeros(3)
    return type("UserController", (), members)()


class _SensorsWithoutArguments:
    """A sensor set whose measure() takes no (t, q)."""

    def reset(self) -> None:
        """Nothing to reset."""

    def measure(self) -> np.ndarray:
        """A measurement without arguments (wrong signature)."""
        return np.zeros(3)


_MISSING = object()


def bad_callables(n: int, valid_sizes: tuple[int, ...] | None = None) -> st.SearchStrategy[Any]:
    """Callables t -> vector that return malformed vectors, raise, or take no argument."""
    return st.one_of(bad_vectors(n, valid_sizes).map(_returning), st.just(_raising), st.just(lambda: None))


BAD_MOTION = st.one_of(
    st.just(_returning(None)),
    st.just(_returning((np.eye(4), np.zeros(6)))),
    st.builds(lambda a: _returning((a * np.eye(4), np.zeros(6), np.zeros(6))), st.floats(1.5, 10.0)),  # not rigid
    st.builds(lambda v: _returning((np.eye(4), v, np.zeros(6))), bad_vectors(6)),
    st.builds(lambda v: _returning((np.eye(4), np.zeros(6), v)), bad_vectors(6)),
    st.just(_raising),
)
SIMULATE_BAD: dict[str, st.SearchStrategy[Any]] = {
    "wrist": st.one_of(st.none(), st.integers(), st.text(max_size=3), st.just(object())),
    "reference": st.one_of(
        st.none(),
        st.text(max_size=4),
        FINITE,
        st.lists(FINITE, min_size=4, max_size=5),
        st.just(_raising),
        st.just(lambda: np.zeros(3)),
        bad_vectors(3).filter(lambda v: v is not None).map(_returning),
    ),
    "duration": st.one_of(bad_scalar(0.0, open_lower=True), st.floats(1e7, 1e300)),
    "payload": bad_scalar(0.0),
    "f_tool": st.one_of(bad_vectors(3, (3, 6)).filter(lambda v: v is not None), bad_callables(3, (3, 6))),
    "disturbance": st.one_of(bad_vectors(3).filter(lambda v: v is not None), bad_callables(3)),
    "q0": st.one_of(bad_vectors(3).filter(lambda v: v is not None), OUT_OF_LIMITS),
    "valve_commands": st.one_of(bad_vectors(3).filter(lambda v: v is not None), bad_callables(3)),
    "base_motion": st.one_of(bad_vectors(3).filter(lambda v: v is not None), BAD_MOTION),
    "world_gravity": bad_vectors(3),
    "sample_rate": bad_scalar(0.0, open_lower=True),
    "integrator": st.one_of(ODD_OBJECTS, st.text(max_size=6)).filter(
        lambda v: v not in ("dopri5", "rk4", "rosenbrock", "auto")
    ),
    "tolerance": bad_scalar(0.0, 0.1, open_lower=True) | st.just(0.1),  # valid: (0, 0.1)
    "step": bad_scalar(0.0, open_lower=True).filter(lambda v: v is not None),
    "engine": st.one_of(ODD_OBJECTS, st.text(max_size=8), hnp.arrays(np.int64, 2)).filter(
        lambda v: not (isinstance(v, str) and v in ("auto", "python", "compiled"))
    ),
    "progress": st.one_of(st.integers(), st.text(max_size=3), st.floats(allow_nan=False)),
    "controller": st.one_of(
        st.just(object()),
        st.integers(),
        st.builds(_controller, bad_scalar(0.0, open_lower=True) | st.just(_MISSING), st.just(True), st.just(True)),
        st.builds(_controller, st.just(500.0), st.booleans(), st.booleans()).filter(
            lambda c: not (hasattr(c, "reset") and hasattr(c, "update"))
        ),
        st.builds(_controller, st.just(500.0), st.just(True), st.just(True), st.just(False)),
    ),
    "sensors": st.one_of(
        st.integers(), st.text(max_size=3), st.just(object()), st.floats(), st.just(_SensorsWithoutArguments())
    ),
    "hydraulics": st.one_of(
        st.integers(), st.text(max_size=3), st.just(object()), st.dictionaries(st.text(max_size=2), FINITE)
    ),
}


def _simulate(**overrides: Any) -> Any:
    kwargs: dict[str, Any] = {"wrist": WRIST, "reference": HOLD, "duration": 0.002, "engine": "python"}
    kwargs.update(overrides)
    wrist, reference, duration = kwargs.pop("wrist"), kwargs.pop("reference"), kwargs.pop("duration")
    return wristdyn.simulate(wrist, reference, duration, **kwargs)


@pytest.mark.parametrize("name", list(SIMULATE_BAD))
@budget(20)
@given(data=st.data())
def test_simulate_refuses_each_bad_argument_naming_it(name: str, data: st.DataObject) -> None:
    """Every simulate() argument refuses wrong types, strings, None, bad shapes, NaN/inf and bad values by name."""
    value = data.draw(SIMULATE_BAD[name], label=name)
    raises_naming(name, lambda: _simulate(**{name: value}))


@budget(20)
@given(q0=OUT_OF_LIMITS)
def test_simulate_refuses_a_start_beyond_the_limits(q0: np.ndarray) -> None:
    """A q0 beyond the joint limits raises JointLimitError naming q0 and the axis."""
    err = raises_naming("q0", lambda: _simulate(q0=q0))
    assert isinstance(err, JointLimitError)
    assert ("alpha" if q0[0] != 0.0 else "beta") in str(err)


@budget(4)
@given(
    payload=st.sampled_from([0.0, 2.0]),  # each new payload generates (and compiles) the plant's kernels once
    q0=vectors([st.floats(-0.3, 0.3), st.floats(-0.3, 0.3), st.floats(-1.0, 1.0)]),
    f_tool=st.none() | vectors([st.floats(-20.0, 20.0)] * 3),
)
def test_simulate_with_valid_arguments_runs_and_records_finite_values(payload: float, q0: Any, f_tool: Any) -> None:
    """A tiny valid run (python engine, 2 ms) gives finite records of the right shape."""
    q_hold = np.asarray(q0, dtype=float)
    result = _simulate(reference=Hold(q_hold), q0=q0, payload=payload, f_tool=f_tool)
    assert result.q.shape == (3, 3) and result.t.shape == (3,)
    assert np.all(np.isfinite(result.q)) and np.all(np.isfinite(result.s))
    assert all(np.all(np.isfinite(p)) for p in result.pressures.values())


@budget(25)
@given(
    reference=st.sampled_from(["step", "minimum_jerk", "sine", "waypoints"]),
    field=st.sampled_from(["q0", "q1", "t", "duration"]),
    value=st.one_of(
        st.text(max_size=3), st.none(), st.booleans(), st.lists(st.text(max_size=2), min_size=3, max_size=3)
    ),
)
def test_trajectory_constructors_refuse_strings_and_none(reference: str, field: str, value: Any) -> None:
    """Trajectory constructors refuse strings, None and bools for angles and times, naming Class.argument."""
    q = np.zeros(3)
    makers: dict[str, tuple[Callable[..., Any], dict[str, Any], dict[str, str]]] = {
        "step": (
            Step,
            {"q0": q, "q1": q, "t_step": 0.0},
            {"q0": "q0", "q1": "q1", "t": "t_step", "duration": "t_step"},
        ),
        "minimum_jerk": (
            MinimumJerk,
            {"q0": q, "q1": q, "t0": 0.0, "duration": 1.0},
            {"q0": "q0", "q1": "q1", "t": "t0", "duration": "duration"},
        ),
        "sine": (
            Sine,
            {"center": q, "amplitude": q, "frequency": q},
            {"q0": "center", "q1": "amplitude", "t": "frequency", "duration": "phase"},
        ),
        "waypoints": (
            Waypoints,
            {"times": [0.0, 1.0], "points": [q, q]},
            {"q0": "times", "q1": "points", "t": "times", "duration": "points"},
        ),
    }
    cls, kwargs, fields = makers[reference]
    argument = fields[field]
    kwargs = {**kwargs, argument: value}
    raises_naming(f"{cls.__name__}.{argument}", lambda: cls(**kwargs))


# --- the carrier ---------------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def mounted() -> wristdyn.MountedWrist:
    """The wrist on a UR5 (dynamics only); skipped without example-robot-data."""
    try:
        return wristdyn.mount(WRIST, "ur5", geometry=False)
    except WristdynError as exc:  # pragma: no cover - depends on the installed data
        pytest.skip(f"example-robot-data not available: {exc}")


MOUNT_BAD: dict[str, st.SearchStrategy[Any]] = {
    "wrist": st.one_of(st.none(), st.integers(), st.text(max_size=3), st.just(object())),
    "arm": st.one_of(
        st.integers(),
        st.none(),
        st.floats(allow_nan=False),
        st.text(alphabet="abcxyz_", min_size=1, max_size=8).map(lambda t: "no_such_arm_" + t),
    ),
    "frame": st.one_of(st.integers(), st.lists(st.text(max_size=2), max_size=2), st.floats(allow_nan=False)),
    "prefix": st.one_of(st.integers(), st.none(), st.just("")),
    "gravity": bad_vectors(3),
    "placement": st.one_of(
        st.text(max_size=3),
        bad_vectors(16),
        st.floats(1.5, 10.0).map(lambda a: a * np.eye(4)),
        hnp.arrays(np.float64, (4, 4), elements=NON_FINITE),
    ).filter(lambda v: v is not None),
    "geometry": st.one_of(st.integers(), st.text(max_size=3), st.none()),
}


@pytest.mark.parametrize("name", list(MOUNT_BAD))
@budget(15)
@given(data=st.data())
def test_mount_refuses_bad_arguments(name: str, data: st.DataObject) -> None:
    """mount() refuses a bad wrist, an unknown arm name, and bad frame, prefix, gravity, placement, geometry."""
    value = data.draw(MOUNT_BAD[name], label=name)
    kwargs: dict[str, Any] = {"wrist": WRIST, "arm": "ur5", "geometry": False, name: value}
    err = raises_naming(name, lambda: wristdyn.mount(**kwargs))
    if name == "arm" and isinstance(value, str):
        assert isinstance(err, UnknownNameError) and "ur5" in str(err)


MOUNTED_METHODS: dict[str, tuple[str, ...]] = {
    "configuration": ("q_arm", "q_wrist"),
    "velocity": ("qd_arm", "qd_wrist"),
    "tool_position": ("q_arm", "q_wrist"),
    "tool_jacobian": ("q_arm", "q_wrist"),
    "mass_matrix": ("q_arm", "q_wrist"),
    "gravity": ("q_arm", "q_wrist"),
    "coriolis_matrix": ("q_arm", "qd_arm", "q_wrist", "qd_wrist"),
    "inverse_dynamics": ("q_arm", "qd_arm", "qdd_arm", "q_wrist", "qd_wrist", "qdd_wrist"),
    "wrist_dynamics": ("q_arm", "qd_arm", "qdd_arm", "q_wrist", "qd_wrist"),
    "flange_wrench": ("q_arm", "qd_arm", "qdd_arm", "q_wrist", "qd_wrist", "qdd_wrist"),
    "base_motion": ("q_arm", "qd_arm", "qdd_arm"),
    "world_T_base": ("q_arm",),
    "base_gravity": ("q_arm",),
}
MOUNTED_CASES = [(m, i) for m, names in MOUNTED_METHODS.items() for i in range(len(names))]


@pytest.mark.parametrize(("method", "which"), MOUNTED_CASES, ids=[f"{m}-{i}" for m, i in MOUNTED_CASES])
@budget(8)
@given(data=st.data())
def test_mounted_wrist_methods_refuse_malformed_arguments(
    mounted: wristdyn.MountedWrist, method: str, which: int, data: st.DataObject
) -> None:
    """A malformed arm or wrist argument of a MountedWrist method raises a WristdynError naming it."""
    names = MOUNTED_METHODS[method]
    n_arm = mounted.nv_arm
    args: list[Any] = [np.zeros(n_arm) if n.endswith("_arm") else np.array([0.1, -0.1, 0.2]) for n in names]
    bad_name = names[which]
    size = n_arm if bad_name.endswith("_arm") else 3
    valid_sizes = (mounted.nv_arm, mounted.nq_arm) if bad_name == "q_arm" else None
    args[which] = data.draw(bad_vectors(size, valid_sizes), label=bad_name)
    raises_naming(bad_name, lambda: getattr(mounted, method)(*args))


@budget(20)
@given(name=st.one_of(st.none(), st.integers(), st.lists(st.text(max_size=2), max_size=2)))
def test_mounted_names_must_be_strings(mounted: wristdyn.MountedWrist, name: Any) -> None:
    """Frame and joint names of a MountedWrist must be strings; acting_on one of "arm" and "wrist"."""
    z_arm, z3 = np.zeros(mounted.nv_arm), np.zeros(3)
    raises_naming("name", lambda: mounted.frame_id(name))
    raises_naming("joint", lambda: mounted.joint_jacobian(name, z_arm, z3))
    raises_naming("acting_on", lambda: mounted.flange_wrench(z_arm, z_arm, z_arm, z3, z3, z3, acting_on=name))
    raises_naming("reference", lambda: mounted.frame_jacobian("wristdyn_tool", z_arm, z3, name))


def test_mounted_valid_call_still_works(mounted: wristdyn.MountedWrist) -> None:
    """The checks leave valid calls alone: M of the combined tree is (nv, nv), symmetric and finite."""
    m = mounted.mass_matrix(np.zeros(mounted.nv_arm), [0.1, -0.1, 0.2])
    assert m.shape == (mounted.nv, mounted.nv) and np.all(np.isfinite(m))
    np.testing.assert_allclose(m, m.T, rtol=0, atol=1e-12 * np.abs(m).max())


# --- the exception classes -----------------------------------------------------------------------------------------
def test_argument_type_error_is_a_usage_error_and_a_type_error() -> None:
    """ArgumentTypeError subclasses UsageError and TypeError (not ParameterError) and carries name, value, type."""
    err = ArgumentTypeError("duration", "1", "a real number")
    assert isinstance(err, UsageError) and isinstance(err, TypeError) and isinstance(err, ValueError)
    assert not isinstance(err, ParameterError)
    assert (err.field, err.value, err.valid, err.received) == ("duration", "1", "a real number", "str")
    assert str(err) == "duration must be a real number; got str '1'"
    assert issubclass(InputShapeError, WristdynError) and issubclass(NonFiniteError, WristdynError)


def test_huge_argument_reprs_are_shortened() -> None:
    """An ArgumentTypeError for a huge value keeps its message short (the repr is cut at 120 characters)."""
    err = ArgumentTypeError("q", "x" * 10_000, "real numbers")
    assert len(str(err)) < 200 and str(err).endswith("...")


def test_user_callable_errors_are_reported_with_the_argument() -> None:
    """A user callable that raises when probed at t = 0 is reported as a UsageError naming the argument."""
    err = raises_naming("f_tool", lambda: _simulate(f_tool=_raising))
    assert "user callable failed" in str(err)
    assert isinstance(err, UsageError) and not isinstance(err, ParameterError)
    assert isinstance(err.__cause__, RuntimeError)

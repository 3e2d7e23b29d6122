"""Bad inputs of every kind raise ValueError or TypeError with a useful message."""

import math
import pickle

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import fivebar

ERRORS = [
    fivebar.NonFiniteError,
    fivebar.InvalidParameterError,
    fivebar.ImpossibleGeometryError,
    fivebar.UnreachableError,
    fivebar.SingularError,
    fivebar.PathRefusedError,
    fivebar.SimulationError,
    fivebar.IdentificationError,
    fivebar.CalibrationError,
]


def test_error_hierarchy():
    assert issubclass(fivebar.FiveBarError, ValueError)
    for e in ERRORS:
        assert issubclass(e, fivebar.FiveBarError), e
        assert e.__module__ == "fivebar"
        assert e.__doc__
    assert issubclass(fivebar.ImpossibleGeometryError, fivebar.InvalidParameterError)


def pair_functions(fb):
    """Every batchable method, as a function of one (N, 2)-shaped argument."""
    z = np.zeros(2)
    return {
        "forward_kinematics": lambda x: fb.forward_kinematics(x),
        "inverse_kinematics": lambda x: fb.inverse_kinematics(x),
        "reachable": lambda x: fb.reachable(x),
        "jacobian": lambda x: fb.jacobian(x),
        "inverse_jacobian": lambda x: fb.inverse_jacobian(x),
        "passive_jacobian": lambda x: fb.passive_jacobian(x),
        "w_matrix": lambda x: fb.w_matrix(x),
        "w_bias": lambda x: fb.w_bias(x, z),
        "jacobian_bias": lambda x: fb.jacobian_bias(x, z),
        "inverse_dynamics": lambda x: fb.inverse_dynamics(x, z, z),
        "forward_dynamics": lambda x: fb.forward_dynamics(x, z, z),
        "reduced_model": lambda x: fb.reduced_model(x, z),
        "singularity": lambda x: fb.singularity(x),
        "singularity_at": lambda x: fb.singularity_at(x),
        "assembly_at": lambda x: fb.assembly_at(x),
        "working_mode": lambda x: fb.working_mode(x),
        "friction": lambda x: fb.friction(x),
    }


GOOD_P = [0.01, 0.25]


def good_input(name, fb):
    if name in ("inverse_kinematics", "reachable", "singularity_at", "assembly_at"):
        return np.array(GOOD_P)
    return fb.inverse_kinematics(GOOD_P)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_in_a_batch_names_the_point(rig, bad):
    for name, f in pair_functions(rig).items():
        x = np.tile(good_input(name, rig), (6, 1))
        f(x)
        x[4, 1] = bad
        with pytest.raises(fivebar.NonFiniteError) as e:
            f(x)
        assert e.value.index == 4, name
        assert "point 4:" in str(e.value) and "not finite" in str(e.value), name
        assert name in str(e.value)


def test_non_finite_in_the_other_arguments(rig):
    th = rig.inverse_kinematics(GOOD_P)
    for args, what in [
        ((th, [math.nan, 0], [0, 0]), "dtheta_a"),
        ((th, [0, 0], [0, math.inf]), "ddtheta_a"),
    ]:
        with pytest.raises(fivebar.NonFiniteError) as e:
            rig.inverse_dynamics(*args)
        assert e.value.what == what and e.value.index is None
    with pytest.raises(fivebar.NonFiniteError, match="tau_a"):
        rig.forward_dynamics(th, [0, 0], [math.nan, 0])


@pytest.mark.parametrize(
    "shape", [(), (1,), (3,), (2, 3), (3, 1), (2, 2, 2), (0,), (1, 2, 1)]
)
def test_wrong_shapes_raise_value_error(rig, shape):
    x = np.zeros(shape)
    for name, f in pair_functions(rig).items():
        with pytest.raises(ValueError, match=r"must have shape \(2,\) or \(N, 2\)") as e:
            f(x)
        assert not isinstance(e.value, fivebar.FiveBarError), name


@pytest.mark.parametrize(
    "value",
    [
        "ab",
        ["a", "b"],
        [1 + 2j, 0.0],
        np.array([1 + 2j, 0]),
        np.array([True, False]),
        [True, False],
        np.array([None, None]),
        [None, 1.0],
        {"x": 1},
        None,
        object(),
        np.array(["1", "2"]),
        np.array([1, 2], dtype="datetime64[s]"),
    ],
)
def test_not_numbers_raise_type_error(rig, value):
    for name, f in pair_functions(rig).items():
        with pytest.raises(TypeError) as e:
            f(value)
        assert str(e.value), name


@pytest.mark.parametrize("value", [[[1.0, 2.0], [3.0]], [[1.0, 2.0], 3.0], [1.0, [2.0, 3.0]]])
def test_ragged_input_raises_value_error(rig, value):
    with pytest.raises(ValueError, match="theta_a"):
        rig.forward_kinematics(value)


def test_batch_sizes_must_agree(rig):
    th = np.tile(rig.inverse_kinematics(GOOD_P), (5, 1))
    with pytest.raises(ValueError, match="batch sizes differ: theta_a has 5 points, dtheta_a has 4"):
        rig.inverse_dynamics(th, np.zeros((4, 2)), np.zeros((5, 2)))


@pytest.mark.parametrize("assembly", [0, 2, -2, 10**30, np.int64(3)])
def test_bad_assembly_values(rig, assembly):
    with pytest.raises(fivebar.InvalidParameterError) as e:
        rig.forward_kinematics([1.0, 2.0], assembly=assembly)
    # Worded as the core words an invalid parameter, the int itself as the value.
    text = f"FiveBar.forward_kinematics: parameter assembly = {assembly} is invalid: expected -1 or +1"
    assert str(e.value) == text
    assert (e.value.name, e.value.expected) == ("assembly", "-1 or +1")
    assert e.value.value == assembly


@pytest.mark.parametrize("assembly", ["-1", 1.0, True, (1,)])
def test_assembly_of_the_wrong_type(rig, assembly):
    with pytest.raises(TypeError, match="assembly"):
        rig.jacobian([1.0, 2.0], assembly=assembly)


@pytest.mark.parametrize("mode", [(1,), (1, 1, 1), (0, 1), (1, 2), (-1, 0.5), []])
def test_bad_modes(rig, mode):
    with pytest.raises(ValueError, match="mode"):
        rig.inverse_kinematics(GOOD_P, mode=mode)


@pytest.mark.parametrize("mode, side", [((0, 1), "right"), ((1, 2), "left"), ((-1, 0.5), "left")])
def test_a_sign_that_is_not_one_is_an_invalid_parameter(rig, mode, side):
    with pytest.raises(fivebar.InvalidParameterError, match=f"for the {side} elbow$") as e:
        rig.inverse_kinematics(GOOD_P, mode=mode)
    assert str(e.value).startswith(f"FiveBar.inverse_kinematics: parameter mode = {mode} is invalid")
    bad = mode[0] if side == "right" else mode[1]
    assert (e.value.name, e.value.value) == ("mode", bad) and "-1/+1" in e.value.expected


@pytest.mark.parametrize("mode", ["ab", 1, None.__class__, ("a", "b")])
def test_modes_of_the_wrong_type(rig, mode):
    with pytest.raises(TypeError, match="mode"):
        rig.inverse_kinematics(GOOD_P, mode=mode)


def test_numpy_integers_are_assembly_modes(rig):
    theta = rig.inverse_kinematics(GOOD_P)
    asm = rig.assembly_at(np.array([GOOD_P, GOOD_P]))
    np.testing.assert_array_equal(
        rig.forward_kinematics(theta, asm[0])[0], rig.forward_kinematics(theta, -1)[0]
    )


def test_lists_and_arrays_are_modes_too(rig):
    ref = rig.inverse_kinematics(GOOD_P, (1, 1))
    np.testing.assert_array_equal(rig.inverse_kinematics(GOOD_P, mode=[1, 1]), ref)
    np.testing.assert_array_equal(rig.inverse_kinematics(GOOD_P, mode=np.array([1, 1])), ref)


def test_unreachable_says_where(rig):
    with pytest.raises(fivebar.UnreachableError) as e:
        rig.inverse_kinematics([[0.0, 0.25], [0.0, 0.25], [1.0, 1.0]], mode=(1, 1))
    msg = str(e.value)
    assert e.value.index == 2
    assert "point 2" in msg and "p = [1, 1]" in msg and "mode (1, 1)" in msg
    with pytest.raises(fivebar.UnreachableError, match="theta_a"):
        # Both arms pointing away from each other: B and D too far apart to meet.
        rig.forward_kinematics([0.0, math.pi])


def test_singular_says_which_limit(rig):
    # theta3 = pi - theta1 with |B - D| = l2 + l4: links 2 and 4 aligned (type II).
    t = math.acos((rig.l2 + rig.l4 - rig.d) / (2 * rig.l1))
    theta = (t + 1e-13, math.pi - t - 1e-13)
    with pytest.raises(fivebar.SingularError) as e:
        rig.jacobian(theta)
    assert e.value.kind == "type2"
    assert e.value.measure < e.value.margin == rig.margin
    assert "type II" in str(e.value) and "below the margin" in str(e.value)
    # With a tiny margin the same configuration is accepted and finite.
    loose = rig.replace(margin=1e-7)
    assert np.isfinite(loose.jacobian(theta)).all()
    # Type I: P at full stretch of the right chain.
    a = np.array(rig.a)
    p = a + (rig.l1 + rig.l2) * np.array([-0.3, 1.0]) / math.hypot(0.3, 1.0)
    th = rig.inverse_kinematics(p)
    with pytest.raises(fivebar.SingularError) as e:
        rig.inverse_jacobian(th, assembly=rig.assembly_at(p))
    assert e.value.kind == "type1_right"


@pytest.mark.parametrize(
    "kw,name",
    [
        ({"l1": -0.2}, "l1"),
        ({"l2": 0.0}, "l2"),
        ({"l3": math.nan}, "l3"),
        ({"l4": math.inf}, "l4"),
        ({"d": -0.01}, "d"),
        ({"m": (0.3, 0.0, 0.3, 0.2)}, "m2"),
        ({"c": (0.1, math.nan, 0.1, 0.1)}, "c2"),
        ({"J": (0.1, 0.1, -1.0, 0.1)}, "J3"),
        ({"rotor": (0.0, -1e-4)}, "rotor_C"),
        ({"payload": -0.1}, "payload"),
        ({"gravity": (math.inf, 0.0)}, "gravity_x"),
        ({"viscous": (-0.1, 0.0)}, "viscous_A"),
        ({"coulomb": (0.0, -0.1)}, "coulomb_C"),
        ({"margin": 0.0}, "margin"),
        ({"margin": 1.0}, "margin"),
    ],
)
def test_invalid_parameters(rig, kw, name):
    with pytest.raises(fivebar.InvalidParameterError) as e:
        rig.replace(**kw)
    assert e.value.name == name
    assert name in str(e.value) and "expected" in str(e.value)


def test_parameter_tuples_and_types(rig):
    with pytest.raises(ValueError, match="m must have 4 entries, got 3"):
        fivebar.FiveBar(0.2, 0.25, 0.2, 0.25, 0.15, m=(1, 1, 1))
    with pytest.raises(ValueError, match="gravity must have 2 entries, got 3"):
        rig.replace(gravity=(0, 0, -9.81))
    with pytest.raises(TypeError, match="rotor"):
        rig.replace(rotor="ab")
    with pytest.raises(TypeError, match="m must contain numbers"):
        rig.replace(m=(1, 1, "x", 1))
    with pytest.raises(TypeError):
        fivebar.FiveBar("0.2", 0.25, 0.2, 0.25, 0.15, m=(1, 1, 1, 1))
    with pytest.raises(TypeError):
        fivebar.FiveBar(0.2, 0.25, 0.2, 0.25, 0.15)  # masses are required
    with pytest.raises(TypeError, match="unknown parameter"):
        rig.replace(mass=1.0)
    with pytest.raises(fivebar.ImpossibleGeometryError, match="never meet"):
        fivebar.FiveBar(0.1, 0.1, 0.1, 0.1, 1.0, m=(1, 1, 1, 1))


def test_trajectory_and_controller_settings():
    fb = fivebar.FiveBar.default()
    for kw, name in [
        (dict(diameter=0.0), "diameter"),
        (dict(duration=-1.0), "duration"),
        (dict(ramp=-0.1), "ramp"),
        (dict(speed=math.nan), "speed"),
    ]:
        args = dict(center=(0, 0.25), diameter=0.1, speed=0.3, duration=2.0)
        args.update(kw)
        with pytest.raises(fivebar.InvalidParameterError, match=name):
            fivebar.Circle(**args)
    with pytest.raises(fivebar.InvalidParameterError, match="center"):
        fivebar.Circle((math.nan, 0.25), 0.1, 0.3, 2.0)
    with pytest.raises(fivebar.InvalidParameterError, match="duration"):
        fivebar.PointToPoint((0, 0.2), (0, 0.3), 0.0)
    with pytest.raises(TypeError, match="path must be"):
        fivebar.JointTrajectory(fb, "circle")
    with pytest.raises(fivebar.InvalidParameterError, match="step"):
        fivebar.JointTrajectory(fb, fivebar.Circle.paper(1.0), step=0.0)
    with pytest.raises(fivebar.PathRefusedError) as e:
        fivebar.JointTrajectory(fb, fivebar.Circle((0.0, 0.25), 0.1, 0.3, 2.0), margin=0.9)
    assert e.value.cause == "singular" and e.value.time == 0.0 and e.value.kind
    with pytest.raises(fivebar.InvalidParameterError, match="kp"):
        fivebar.Pd(-1.0, 1.0)
    with pytest.raises(fivebar.InvalidParameterError, match="torque_limit"):
        fivebar.Pd(1.0, 1.0, limit=0.0)
    with pytest.raises(fivebar.InvalidParameterError, match="dt"):
        fivebar.Pd(1.0, 1.0, dt=math.inf)
    with pytest.raises(ValueError, match="kd must have 2 entries"):
        fivebar.Pd(1.0, (1.0, 2.0, 3.0))
    with pytest.raises(fivebar.InvalidParameterError, match="guard"):
        fivebar.ComputedTorque(fb, guard=1.5)
    with pytest.raises(TypeError):
        fivebar.ComputedTorque("rig")
    with pytest.raises(fivebar.InvalidParameterError, match="counts_per_rev"):
        fivebar.Encoder(0)
    with pytest.raises(fivebar.InvalidParameterError, match="counts_per_rev"):
        fivebar.Encoder(-5)
    with pytest.raises(ValueError, match="counts_per_rev"):
        fivebar.Encoder(10**30)
    with pytest.raises(TypeError, match="counts_per_rev"):
        fivebar.Encoder(32000.0)
    assert fivebar.Encoder(np.int64(4096)).counts_per_rev == 4096
    with pytest.raises(fivebar.InvalidParameterError, match="bandwidth_hz"):
        fivebar.TrackingObserver(0.0025, 0.0)


def test_controller_steps_refuse_bad_states(rig):
    pd = fivebar.Pd(300.0, 3.0)
    with pytest.raises(fivebar.NonFiniteError, match="measured theta"):
        pd.step([math.nan, 0.0], [0, 0], [0, 0])
    with pytest.raises(ValueError, match="one state"):
        pd.step(np.zeros((3, 2)), [0, 0], [0, 0])
    with pytest.raises(ValueError, match="shape"):
        pd.step([0.0], [0, 0], [0, 0])
    with pytest.raises(TypeError):
        pd.step("ab", [0, 0], [0, 0])


def test_controller_near_a_singularity_stays_finite_and_limited(rig):
    ct = fivebar.ComputedTorque(rig)
    t = math.acos((rig.l2 + rig.l4 - rig.d) / (2 * rig.l1))
    theta = (t, math.pi - t)  # links 2 and 4 aligned
    out = ct.step(theta, [0.0, 0.0], theta, [1.0, -1.0], [10.0, 10.0])
    assert out.degraded
    assert np.isfinite(out.torque).all() and np.all(np.abs(out.torque) <= 1.0)


def test_exceptions_pickle_with_their_attributes(rig):
    with pytest.raises(fivebar.UnreachableError) as e:
        rig.inverse_kinematics([[0, 0.25], [2.0, 2.0]])
    back = pickle.loads(pickle.dumps(e.value))
    assert type(back) is fivebar.UnreachableError
    assert str(back) == str(e.value) and back.index == 1


def _junk():
    scalars = st.one_of(
        st.none(),
        st.booleans(),
        st.text(max_size=4),
        st.complex_numbers(allow_nan=False, allow_infinity=False),
        st.floats(allow_nan=True, allow_infinity=True),
        st.integers(-(10**30), 10**30),
        st.binary(max_size=4),
    )
    return st.recursive(
        scalars,
        lambda inner: st.one_of(
            st.lists(inner, max_size=4),
            st.tuples(inner, inner),
            st.dictionaries(st.text(max_size=2), inner, max_size=2),
        ),
        max_leaves=8,
    )


@given(_junk())
def test_anything_raises_value_or_type_error_or_works(junk):
    """Whatever the input, the outcome is a result or a ValueError/TypeError: never another
    exception, never a crash, never NaN."""
    fb = fivebar.FiveBar.default()
    for f in (fb.forward_kinematics, fb.inverse_kinematics, fb.jacobian):
        try:
            out = f(junk)
        except (ValueError, TypeError) as e:
            assert str(e)
        else:
            for a in out if isinstance(out, tuple) else (out,):
                assert np.isfinite(a).all()


@pytest.mark.parametrize("angle", [1e300, -1e19, 1e13])
def test_wrap_angle_refuses_angles_too_large_to_wrap(angle):
    """Past about 4.4e12 rad the float spacing exceeds a milliradian: wrapping would return
    noise, so it is refused instead of returning a silent 0.0."""
    with pytest.raises(fivebar.InvalidParameterError, match="angle"):
        fivebar.wrap_angle(angle)


@pytest.mark.parametrize("angle", [1e300, -1e19])
def test_encoder_refuses_counts_that_do_not_fit(angle):
    with pytest.raises(fivebar.InvalidParameterError, match="angle"):
        fivebar.Encoder().counts(angle)


def test_observer_reset_to_refuses_nan():
    obs = fivebar.TrackingObserver()
    with pytest.raises(fivebar.NonFiniteError):
        obs.reset_to([float("nan"), 0.0], [0.0, 0.0])


def test_a_huge_value_is_shown_in_exponent_form():
    # 1e200 as its 201 digits would drown the message.
    with pytest.raises(fivebar.InvalidParameterError) as e:
        fivebar.ComputedTorqueGains(1e200)
    assert "= 1e200 is invalid" in str(e.value) and len(str(e.value)) < 200
    assert e.value.value == 1e200
    with pytest.raises(fivebar.FiveBarError, match=r"theta_a = \[1e300, 0\]"):
        fivebar.FiveBar.default().jacobian([1e300, 0.0])


@pytest.mark.parametrize("call, text", [
    (lambda: fivebar.Encoder(2**32), "Encoder: parameter counts_per_rev = 4294967296 is invalid"),
    (lambda: fivebar.Encoder(0), "Encoder: parameter counts_per_rev = 0 is invalid"),
    (lambda: fivebar.Scenario(substeps=-1), "Scenario: parameter substeps = -1 is invalid"),
    (lambda: fivebar.Scenario.circle(scored_turns=2**40),
     "Scenario.circle: parameter scored_turns = 1099511627776 is invalid"),
])
def test_an_integer_out_of_range_reads_as_any_invalid_parameter(call, text):
    # Whether the binding or the core refuses it, the message has the same form.
    with pytest.raises(fivebar.InvalidParameterError) as e:
        call()
    assert str(e.value).startswith(text), str(e.value)


def test_a_torque_limit_refusal_carries_the_causes_fields():
    # A limit no motion can keep: the design's last candidate fails on torque, and the
    # exception has the cause's own fields, beside the singularity ones left at None.
    limit = 1e-4
    with pytest.raises(fivebar.PathRefusedError) as e:
        fivebar.excitation(fivebar.FiveBar.default(), 4.0, torque_limit=limit)
    err = e.value
    assert err.cause == "torque_limit" and err.motor in ("A", "C")
    assert f"motor {err.motor} needs" in str(err), str(err)
    assert 0 < err.allowed < limit
    assert abs(err.torque) > err.allowed and err.time >= 0
    assert (err.kind, err.measure, err.margin, err.index) == (None, None, None, None)

"""Property tests (hypothesis): round trips and identities on random points, both rigs."""

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

import fivebar
from conftest import asymmetric_rig

RIGS = {"default": fivebar.FiveBar.default(), "asymmetric": asymmetric_rig()}

rig_name = st.sampled_from(sorted(RIGS))
mode = st.sampled_from(fivebar.WORKING_MODES)
coord = st.floats(-0.35, 0.35, allow_nan=False)
height = st.floats(-0.15, 0.48, allow_nan=False)
angle = st.floats(-np.pi, np.pi, allow_nan=False)
rate = st.floats(-5.0, 5.0, allow_nan=False)
accel = st.floats(-50.0, 50.0, allow_nan=False)

# Clear of singularities by this much, the round trips are well conditioned.
CLEAR = 1e-2


def angle_diff(a, b):
    return np.angle(np.exp(1j * (np.asarray(a) - np.asarray(b))))


def configuration(fb, x, y, m):
    """Active angles and assembly for P = (x, y) in mode m, clear of singularities."""
    assume(fb.reachable((x, y), m))
    assume(fb.singularity_at((x, y), m).min() > CLEAR)
    return fb.inverse_kinematics((x, y), m), fb.assembly_at((x, y), m)


@given(rig_name, coord, height, mode)
def test_fk_of_ik_is_the_point(name, x, y, m):
    fb = RIGS[name]
    theta, asm = configuration(fb, x, y, m)
    p, theta_p = fb.forward_kinematics(theta, asm)
    np.testing.assert_allclose(p, (x, y), atol=1e-12)
    assert fb.working_mode(theta, asm) == m
    assert np.all(np.abs(theta) <= np.pi) and np.all(np.abs(theta_p) <= np.pi)


@given(rig_name, angle, angle, st.sampled_from(fivebar.ASSEMBLY_MODES))
def test_ik_of_fk_is_the_angles(name, t1, t3, asm):
    fb = RIGS[name]
    try:
        p, _ = fb.forward_kinematics((t1, t3), asm)
    except fivebar.UnreachableError:
        assume(False)
    assume(fb.singularity((t1, t3), asm).min() > CLEAR)
    m = fb.working_mode((t1, t3), asm)
    back = fb.inverse_kinematics(p, m)
    np.testing.assert_allclose(angle_diff(back, (t1, t3)), 0.0, atol=1e-9)
    assert fb.assembly_at(p, m) == asm


@given(rig_name, coord, height, mode, rate, rate, accel, accel)
def test_forward_dynamics_inverts_inverse_dynamics(name, x, y, m, w1, w3, a1, a3):
    fb = RIGS[name]
    theta, asm = configuration(fb, x, y, m)
    assume(fb.singularity(theta, asm)[2] > 0.05)
    tau = fb.inverse_dynamics(theta, (w1, w3), (a1, a3), asm)
    back = fb.forward_dynamics(theta, (w1, w3), tau, asm)
    np.testing.assert_allclose(back, (a1, a3), rtol=1e-7, atol=1e-7)
    ma, ha = fb.reduced_model(theta, (w1, w3), asm)
    np.testing.assert_allclose(ma, ma.T, rtol=1e-12, atol=1e-15)
    assert np.all(np.linalg.eigvalsh(ma) > 0)
    np.testing.assert_allclose(
        ma @ (a1, a3) + ha + fb.friction((w1, w3)), tau, rtol=1e-9, atol=1e-10
    )


@given(rig_name, coord, height, mode, rate, rate)
def test_jacobian_and_w_against_finite_differences(name, x, y, m, w1, w3):
    fb = RIGS[name]
    theta, asm = configuration(fb, x, y, m)
    assume(fb.singularity(theta, asm)[2] > 0.05)
    w = np.array([w1, w3])
    h = 1e-6
    p_plus, tp_plus = fb.forward_kinematics(theta + h * w, asm)
    p_minus, tp_minus = fb.forward_kinematics(theta - h * w, asm)
    pdot = (p_plus - p_minus) / (2 * h)
    tpdot = angle_diff(tp_plus, tp_minus) / (2 * h)
    np.testing.assert_allclose(fb.jacobian(theta, asm) @ w, pdot, atol=1e-6 * (1 + abs(w).max()))
    theta_dot = fb.w_matrix(theta, asm) @ w
    np.testing.assert_allclose(theta_dot[:2], w, atol=0)
    np.testing.assert_allclose(theta_dot[2:], tpdot, rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(fb.inverse_jacobian(theta, asm) @ pdot, w, rtol=1e-5, atol=1e-5)


@given(
    rig_name,
    st.lists(st.tuples(coord, height), min_size=1, max_size=30),
    mode,
)
def test_batch_raises_at_the_first_bad_point_or_equals_the_loop(name, points, m):
    fb = RIGS[name]
    pts = np.asarray(points, dtype=float)
    bad = [i for i, p in enumerate(pts) if not fb.reachable(p, m)]
    if not bad:
        each = np.array([fb.inverse_kinematics(p, m) for p in pts])
        np.testing.assert_array_equal(fb.inverse_kinematics(pts, m), each)
        return
    with pytest.raises(fivebar.UnreachableError) as e:
        fb.inverse_kinematics(pts, m)
    assert e.value.index == bad[0]
    assert f"point {bad[0]}:" in str(e.value)
    np.testing.assert_array_equal(fb.reachable(pts, m), [i not in bad for i in range(len(pts))])


@given(st.floats(-1e6, 1e6, allow_nan=False))
def test_wrap_angle_range(a):
    w = fivebar.wrap_angle(a)
    assert -np.pi < w <= np.pi
    assert abs(np.sin(w) - np.sin(a)) < 1e-6 * max(1.0, abs(a))


@given(st.floats(-100, 100, allow_nan=False))
def test_encoder_round_trip_within_half_a_count(a):
    enc = fivebar.Encoder()
    assert abs(enc.angle(enc.counts(a)) - a) <= 0.5 * enc.resolution + 1e-12

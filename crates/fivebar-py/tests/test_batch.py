"""Batches equal loops of single calls, exactly; shapes, broadcasting and input kinds."""

import numpy as np
import pytest

import fivebar


@pytest.fixture(scope="module")
def states(rig, circle_points):
    rng = np.random.default_rng(7)
    theta = rig.inverse_kinematics(circle_points)
    n = len(theta)
    return theta, rng.uniform(-3, 3, (n, 2)), rng.uniform(-20, 20, (n, 2)), rng.uniform(-1, 1, (n, 2))


def loop(f, *arrays):
    return [f(*(a[i] for a in arrays)) for i in range(len(arrays[0]))]


def test_every_function_batch_equals_loop(any_rig):
    fb = any_rig
    rng = np.random.default_rng(3)
    p = np.column_stack([rng.uniform(-0.03, 0.03, 50), rng.uniform(0.24, 0.28, 50)])
    theta = fb.inverse_kinematics(p)
    w = rng.uniform(-3, 3, (50, 2))
    a = rng.uniform(-20, 20, (50, 2))
    tau = rng.uniform(-1, 1, (50, 2))
    asm = int(fb.assembly_at(p[0]))
    assert (fb.assembly_at(p) == asm).all()

    single = {
        "inverse_kinematics": (fb.inverse_kinematics, (p,), {}),
        "reachable": (fb.reachable, (p,), {}),
        "singularity_at": (fb.singularity_at, (p,), {}),
        "assembly_at": (fb.assembly_at, (p,), {}),
        "jacobian": (fb.jacobian, (theta,), {"assembly": asm}),
        "inverse_jacobian": (fb.inverse_jacobian, (theta,), {"assembly": asm}),
        "passive_jacobian": (fb.passive_jacobian, (theta,), {"assembly": asm}),
        "w_matrix": (fb.w_matrix, (theta,), {"assembly": asm}),
        "singularity": (fb.singularity, (theta,), {"assembly": asm}),
        "working_mode": (fb.working_mode, (theta,), {"assembly": asm}),
        "w_bias": (fb.w_bias, (theta, w), {"assembly": asm}),
        "jacobian_bias": (fb.jacobian_bias, (theta, w), {"assembly": asm}),
        "inverse_dynamics": (fb.inverse_dynamics, (theta, w, a), {"assembly": asm}),
        "forward_dynamics": (fb.forward_dynamics, (theta, w, tau), {"assembly": asm}),
        "friction": (fb.friction, (w,), {}),
    }
    for name, (f, args, kw) in single.items():
        batch = np.asarray(f(*args, **kw))
        each = np.asarray(loop(lambda *x: f(*x, **kw), *args))
        assert batch.shape == each.shape, name
        np.testing.assert_array_equal(batch, each, err_msg=name)

    p_b, tp_b = fb.forward_kinematics(theta, asm)
    for i in range(len(theta)):
        p_i, tp_i = fb.forward_kinematics(theta[i], asm)
        np.testing.assert_array_equal(p_b[i], p_i)
        np.testing.assert_array_equal(tp_b[i], tp_i)
    m_b, h_b = fb.reduced_model(theta, w, asm)
    for i in range(len(theta)):
        m_i, h_i = fb.reduced_model(theta[i], w[i], asm)
        np.testing.assert_array_equal(m_b[i], m_i)
        np.testing.assert_array_equal(h_b[i], h_i)


def test_output_shapes(rig, states):
    theta, w, a, tau = states
    n = len(theta)
    one = theta[0]
    assert rig.forward_kinematics(one)[0].shape == (2,)
    assert rig.forward_kinematics(theta)[1].shape == (n, 2)
    assert rig.jacobian(one).shape == (2, 2)
    assert rig.jacobian(theta).shape == (n, 2, 2)
    assert rig.w_matrix(one).shape == (4, 2)
    assert rig.w_matrix(theta).shape == (n, 4, 2)
    assert rig.w_bias(one, w[0]).shape == (4,)
    assert rig.inverse_dynamics(theta, w, a).shape == (n, 2)
    assert rig.singularity(theta).shape == (n, 3)
    assert rig.reduced_model(theta, w)[0].shape == (n, 2, 2)
    assert isinstance(rig.reachable((0.0, 0.25)), bool)
    assert rig.reachable(np.zeros((n, 2)) + [0, 0.25]).dtype == bool
    assert isinstance(rig.assembly_at((0.0, 0.25)), int)
    assert rig.working_mode(one) == (1, -1)
    for out in (rig.jacobian(theta), rig.inverse_kinematics(rig.forward_kinematics(theta)[0])):
        assert out.dtype == np.float64 and out.flags.c_contiguous and out.flags.writeable


def test_single_inputs_broadcast_against_batches(rig, states):
    theta, w, a, _ = states
    zero = np.zeros(2)
    full = rig.inverse_dynamics(theta, np.zeros_like(w), a)
    np.testing.assert_array_equal(rig.inverse_dynamics(theta, zero, a), full)
    np.testing.assert_array_equal(rig.inverse_dynamics(theta, (0.0, 0.0), a), full)
    one = rig.inverse_dynamics(theta[3], w, a)
    np.testing.assert_array_equal(one[5], rig.inverse_dynamics(theta[3], w[5], a[5]))


def test_empty_batch(rig):
    empty = np.zeros((0, 2))
    assert rig.inverse_kinematics(empty).shape == (0, 2)
    assert rig.jacobian(empty).shape == (0, 2, 2)
    p, tp = rig.forward_kinematics(empty)
    assert p.shape == tp.shape == (0, 2)


def test_input_kinds_give_the_same_result(rig, circle_points):
    ref = rig.inverse_kinematics(circle_points)
    wide = np.zeros((len(circle_points), 4))
    wide[:, ::2] = circle_points
    kinds = [
        circle_points.tolist(),
        [tuple(x) for x in circle_points],
        np.asfortranarray(circle_points),
        wide[:, ::2],  # strided view
        circle_points.astype(">f8"),  # big-endian
        circle_points.astype(np.float32).astype(np.float64),
    ]
    for k in kinds:
        got = rig.inverse_kinematics(k)
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-6 if k is kinds[-1] else 0)
    # Integers are numbers too.
    np.testing.assert_array_equal(rig.forward_kinematics([1, 2])[0], rig.forward_kinematics([1.0, 2.0])[0])
    np.testing.assert_array_equal(
        rig.forward_kinematics(np.array([[1, 2]], dtype=np.int32))[0],
        rig.forward_kinematics(np.array([[1.0, 2.0]]))[0],
    )
    # numpy scalars inside a tuple
    np.testing.assert_array_equal(
        rig.inverse_kinematics((np.float64(0.0), np.float32(0.25))),
        rig.inverse_kinematics((0.0, float(np.float32(0.25)))),
    )


def test_batch_does_not_modify_inputs(rig, circle_points):
    p = circle_points.copy()
    rig.inverse_kinematics(p)
    np.testing.assert_array_equal(p, circle_points)


def test_trajectory_sampling_batch_equals_loop(rig):
    jt = fivebar.JointTrajectory(rig, fivebar.Circle.paper(2.0))
    t = np.linspace(0, 2.0, 41)
    theta, omega, alpha = jt.sample(t)
    for i, ti in enumerate(t):
        th, om, al = jt.sample(float(ti))
        np.testing.assert_array_equal(theta[i], th)
        np.testing.assert_array_equal(omega[i], om)
        np.testing.assert_array_equal(alpha[i], al)
    p, v, a = jt.task(t)
    np.testing.assert_array_equal(p[7], jt.task(t[7])[0])
    np.testing.assert_array_equal(v[7], fivebar.Circle.paper(2.0).sample(t[7])[1])


def test_large_batches_equal_small_ones_and_name_the_first_bad_point(rig):
    """Batches large enough to be split over threads give exactly what the same points give
    in batches small enough to run on one thread, for one or several outputs and single
    inputs standing for every point; a batch with bad points names the first of them."""
    n, small = 70_001, 1_000
    rng = np.random.default_rng(11)
    p = np.column_stack([rng.uniform(-0.03, 0.03, n), rng.uniform(0.24, 0.28, n)])
    theta = rig.inverse_kinematics(p)
    w = rng.uniform(-3, 3, (n, 2))
    a = rng.uniform(-20, 20, (n, 2))

    def in_pieces(f, *arrays):
        parts = [f(*(x[i:i + small] for x in arrays)) for i in range(0, n, small)]
        if isinstance(parts[0], tuple):
            return tuple(np.concatenate(c) for c in zip(*parts))
        return np.concatenate(parts)

    for name, f, args in [
        ("inverse_kinematics", rig.inverse_kinematics, (p,)),
        ("inverse_dynamics", rig.inverse_dynamics, (theta, w, a)),
        ("inverse_dynamics, one rate for all", lambda t, b: rig.inverse_dynamics(t, (0.5, -1.0), b), (theta, a)),
        ("forward_kinematics", rig.forward_kinematics, (theta,)),
        ("reduced_model", rig.reduced_model, (theta, w)),
    ]:
        whole, pieces = f(*args), in_pieces(f, *args)
        for x, y in zip(*(r if isinstance(r, tuple) else (r,) for r in (whole, pieces))):
            assert x.shape == y.shape, name
            np.testing.assert_array_equal(x, y, err_msg=name)

    bad = p.copy()
    # Two points outside the workspace, the first far into the batch: it is the one named.
    bad[[n - 5, 50_000]] = (0.0, 5.0)
    with pytest.raises(fivebar.UnreachableError) as e:
        rig.inverse_kinematics(bad)
    assert e.value.index == 50_000
    assert "50000" in str(e.value)

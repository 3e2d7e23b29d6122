"""Task-space control: FiveBar.estimate_force and Impedance, against the formulas they
implement written here with numpy from the rig's own forward kinematics, Jacobian,
forward dynamics and reduced model."""

import numpy as np
import pytest

import fivebar
from conftest import asymmetric_rig


def states(fb, n, seed):
    """Configurations well inside the workspace, with random rates."""
    rng = np.random.default_rng(seed)
    p = np.column_stack([rng.uniform(-0.06, 0.06, 4 * n), rng.uniform(0.2, 0.3, 4 * n)])
    p = p[fb.reachable(p)]
    theta = fb.inverse_kinematics(p)
    theta = theta[fb.singularity(theta).min(axis=1) > 0.2][:n]
    assert len(theta) == n
    omega = rng.normal(0.0, 1.5, (n, 2))
    return theta, omega, rng


def jt(J, f):
    """J^T f row by row."""
    return np.einsum("nji,nj->ni", J, f)


@pytest.mark.parametrize("rig_name", ["default", "asymmetric"])
def test_estimate_force_recovers_an_applied_force(rig_name):
    fb = fivebar.FiveBar.default() if rig_name == "default" else asymmetric_rig()
    theta, omega, rng = states(fb, 200, seed=1)
    force = rng.normal(0.0, 5.0, (200, 2))
    tau = rng.normal(0.0, 0.5, (200, 2))
    J = fb.jacobian(theta)
    # The motion an outside force F at P produces: M_a a + h_a + friction = tau + J^T F.
    alpha = fb.forward_dynamics(theta, omega, tau + jt(J, force))
    est = fb.estimate_force(theta, omega, alpha, tau)
    assert est.shape == (200, 2) and est.dtype == np.float64
    err = np.abs(est - force).max()
    print(f"[property] estimate_force ({rig_name}): worst error {err:.2e} N on 200 states")
    assert err < 1e-8 * max(1.0, np.abs(force).max())
    # A single call is the batch's row.
    np.testing.assert_array_equal(
        fb.estimate_force(theta[3], omega[3], alpha[3], tau[3]), est[3]
    )
    # No force, no motion beyond the torques: zero.
    alpha0 = fb.forward_dynamics(theta, omega, tau)
    assert np.abs(fb.estimate_force(theta, omega, alpha0, tau)).max() < 1e-9


def test_estimate_force_errors(rig):
    theta = rig.inverse_kinematics([0.0, 0.25])
    with pytest.raises(fivebar.NonFiniteError):
        rig.estimate_force(theta, [0, 0], [0, 0], [np.nan, 0.0])
    with pytest.raises(fivebar.UnreachableError) as e:
        rig.estimate_force([theta, [0.0, np.pi]], [0, 0], [0, 0], [0, 0])
    assert e.value.index == 1
    with pytest.raises(ValueError, match="batch sizes differ"):
        rig.estimate_force(np.tile(theta, (3, 1)), np.zeros((2, 2)), [0, 0], [0, 0])


SPD_K = np.array([[1500.0, 300.0], [300.0, 900.0]])
SPD_D = np.array([[12.0, -2.0], [-2.0, 8.0]])


@pytest.mark.parametrize("gains", ["diagonal", "matrix"])
def test_impedance_is_the_spring_damper_through_jt(gains):
    fb = asymmetric_rig()
    K = np.diag([1200.0, 800.0]) if gains == "diagonal" else SPD_K
    D = np.diag([10.0, 6.0]) if gains == "diagonal" else SPD_D
    k_arg = np.diag(K) if gains == "diagonal" else K
    d_arg = np.diag(D) if gains == "diagonal" else D
    imp = fivebar.Impedance(fb, stiffness=k_arg, damping=d_arg, limit=1e6, compensate=False)
    np.testing.assert_array_equal(imp.stiffness, K)
    np.testing.assert_array_equal(imp.damping, D)
    theta, omega, rng = states(fb, 50, seed=2)
    worst = 0.0
    for th, om in zip(theta, omega):
        p_d = rng.uniform([-0.05, 0.2], [0.05, 0.3])
        v_d, a_d, f_ff = rng.normal(0, 0.2, 2), rng.normal(0, 1, 2), rng.normal(0, 2, 2)
        p, _ = fb.forward_kinematics(th)
        J = fb.jacobian(th)
        want = J.T @ (K @ (p_d - p) + D @ (v_d - J @ om) + f_ff)
        out = imp.step(th, om, p_d, v_d, a_d, f_ff)
        assert not out.degraded and out.saturated == (False, False)
        np.testing.assert_array_equal(out.torque, out.demanded)
        worst = max(worst, np.abs(out.torque - want).max() / max(1.0, np.abs(want).max()))
    print(f"[property] impedance ({gains} gains): worst relative error {worst:.2e}")
    assert worst < 1e-12


def test_impedance_compensation_adds_gravity_and_friction():
    fb = asymmetric_rig()
    plain = fivebar.Impedance(fb, (1000.0, 1000.0), (8.0, 8.0), limit=1e6, compensate=False)
    comp = fivebar.Impedance(fb, (1000.0, 1000.0), (8.0, 8.0), limit=1e6)  # compensate=True
    assert comp.compensation == "gravity_friction" and plain.compensation == "none"
    theta, omega, rng = states(fb, 30, seed=3)
    for th, om in zip(theta, omega):
        p_d = rng.uniform([-0.05, 0.2], [0.05, 0.3])
        _, gravity = fb.reduced_model(th, [0.0, 0.0])  # h_a at rest: the gravity torque
        want = plain.step(th, om, p_d).torque + gravity + fb.friction(om)
        np.testing.assert_allclose(comp.step(th, om, p_d).torque, want, rtol=1e-12, atol=1e-12)


def test_impedance_saturates_and_defaults(rig):
    imp = fivebar.Impedance(rig, stiffness=(3000.0, 3000.0), damping=(20.0, 20.0))
    assert imp.limit == (1.0, 1.0) and imp.assembly == -1 and imp.guard == 0.02
    theta = rig.inverse_kinematics([0.0, 0.25])
    out = imp.step(theta, [0.0, 0.0], [0.05, 0.28])
    assert np.all(np.abs(out.torque) <= 1.0) and any(out.saturated)
    assert np.any(np.abs(out.demanded) > 1.0)
    imp.reset()


def test_impedance_errors(rig):
    with pytest.raises(fivebar.InvalidParameterError, match="stiffness") as e:
        fivebar.Impedance(rig, stiffness=(-1.0, 100.0), damping=(1.0, 1.0))
    assert e.value.name == "stiffness"
    with pytest.raises(fivebar.InvalidParameterError, match="symmetric"):
        fivebar.Impedance(rig, stiffness=[[100.0, 50.0], [0.0, 100.0]], damping=1.0)
    with pytest.raises(fivebar.InvalidParameterError, match="semi-definite"):
        fivebar.Impedance(rig, stiffness=[[100.0, 200.0], [200.0, 100.0]], damping=1.0)
    with pytest.raises(fivebar.InvalidParameterError, match="guard"):
        fivebar.Impedance(rig, 100.0, 1.0, guard=0.7)
    with pytest.raises(ValueError, match="compensate"):
        fivebar.Impedance(rig, 100.0, 1.0, compensate="gravity")
    with pytest.raises(ValueError, match="stiffness must be"):
        fivebar.Impedance(rig, np.ones(3), 1.0)
    imp = fivebar.Impedance(rig, 100.0, 1.0)
    theta = rig.inverse_kinematics([0.0, 0.25])
    with pytest.raises(fivebar.NonFiniteError):
        imp.step(theta, [0.0, np.nan], [0.0, 0.25])
    with pytest.raises(ValueError, match="one state"):
        imp.step(np.tile(theta, (2, 1)), [0.0, 0.0], [0.0, 0.25])

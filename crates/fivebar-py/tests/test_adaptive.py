"""excitation and AdaptiveComputedTorque.

The excitation is checked against what it promises, measured here: it starts and ends at
rest, its rates are the finite differences of its angles, it stays clear of singularities
and within its torque share, and a run of it identifies the rig. The adaptive law runs in
closed loop on a plant integrated here with the plant rig's forward dynamics.
"""

import pickle

import numpy as np
import pytest

import fivebar

RATE = 400.0
LIMIT = 2.0


@pytest.fixture(scope="module")
def gravity_rig():
    return fivebar.FiveBar.default().replace(
        gravity=(0.0, -9.81), viscous=(0.01, 0.015), coulomb=(0.004, 0.003)
    )


@pytest.fixture(scope="module")
def traj(gravity_rig):
    # Holding the default rig up against gravity takes about 0.8 N m at motor A.
    return fivebar.excitation(gravity_rig, 12.0, torque_limit=LIMIT, seed=3)


def test_excitation_keeps_its_promises(gravity_rig, traj):
    assert traj.duration == pytest.approx(12.0)
    assert traj.mode == (1, -1) and traj.assembly == -1 and traj.rig == gravity_rig
    th, om, al = traj.sample(0.5)
    assert th.shape == om.shape == al.shape == (2,)
    t = np.linspace(0.0, traj.duration, 12001)
    theta, omega, alpha = traj.sample(t)
    assert theta.shape == (12001, 2)
    # At rest at the ends, at the offset.
    for k in (0, -1):
        np.testing.assert_allclose(theta[k], traj.offset, atol=1e-12)
        assert np.abs(omega[k]).max() < 1e-9 and np.abs(alpha[k]).max() < 1e-9
    # Rates and accelerations are the derivatives of the angles (central differences).
    h = t[1] - t[0]
    np.testing.assert_allclose((theta[2:] - theta[:-2]) / (2 * h), omega[1:-1], atol=2e-4)
    np.testing.assert_allclose((omega[2:] - omega[:-2]) / (2 * h), alpha[1:-1], atol=2e-3)
    # Clear of singularities and within 60 % of the torque limit on the rig.
    assert gravity_rig.singularity(theta).min() >= 0.05
    tau = gravity_rig.inverse_dynamics(theta, omega, alpha)
    print(f"[property] excitation: peak torque {np.abs(tau).max():.3f} N m "
          f"of {0.6 * LIMIT} allowed, "
          f"smallest singularity measure {gravity_rig.singularity(theta).min():.3f}")
    assert np.abs(tau).max() <= 0.6 * LIMIT + 1e-9
    # P follows from the angles.
    p, v, _ = traj.task(t[::100])
    np.testing.assert_allclose(p, gravity_rig.forward_kinematics(theta[::100])[0], atol=1e-12)
    assert traj.sin.shape == traj.cos.shape == (5, 2)


def test_excitation_is_seeded(gravity_rig, traj):
    assert fivebar.excitation(gravity_rig, 12.0, torque_limit=LIMIT, seed=3) == traj
    assert fivebar.excitation(gravity_rig, 12.0, torque_limit=LIMIT, seed=4) != traj


def test_identify_on_an_excitation_run(gravity_rig, traj):
    """The intended workflow: excite, log, identify; the model predicts new torques."""
    n = int(traj.duration * RATE)
    t = np.arange(n) / RATE
    theta, _, _ = traj.sample(t)
    tau = gravity_rig.inverse_dynamics(*traj.sample(t + 0.5 / RATE))
    ident = fivebar.identify(t, theta, tau, gravity_rig)
    rng = np.random.default_rng(0)
    th, om, al = traj.sample(rng.uniform(0, traj.duration, 300))
    want = gravity_rig.inverse_dynamics(th, om, al)
    err = np.linalg.norm(ident.model.inverse_dynamics(th, om, al) - want) / np.linalg.norm(want)
    print(f"[property] identify on the excitation: condition {ident.condition:.1f}, "
          f"torque error {err:.2e}")
    assert err < 1e-3


def test_excitation_errors(gravity_rig):
    with pytest.raises(fivebar.InvalidParameterError, match="duration") as e:
        fivebar.excitation(gravity_rig, -1.0)
    assert e.value.name == "duration"
    with pytest.raises(fivebar.InvalidParameterError, match="torque_limit"):
        fivebar.excitation(gravity_rig, 10.0, torque_limit=0.0)
    # Far too little torque to hold the arm against gravity: no candidate fits.
    with pytest.raises(fivebar.PathRefusedError, match="more than the"):
        fivebar.excitation(gravity_rig, 10.0, torque_limit=1e-4)
    with pytest.raises(ValueError):
        fivebar.excitation(gravity_rig, 10.0, seed=-1)


# ----------------------------------------------------------------------------- adaptive


def test_adaptive_defaults_and_prior(gravity_rig, traj):
    ad = fivebar.AdaptiveComputedTorque(gravity_rig)
    assert ad.kp == (2500.0, 2500.0) and ad.kd == (100.0, 100.0) and ad.limit == (1.0, 1.0)
    ad = fivebar.AdaptiveComputedTorque(gravity_rig, limit=LIMIT)
    assert ad.dt == 0.0025 and ad.assembly == -1 and not ad.friction
    assert ad.base_names == ["ZZ1R", "MX2R", "ZZ3R", "MX4R", "ZZ4R", "MX1R", "MX3R"]
    np.testing.assert_array_equal(ad.base_parameters, ad.prior_parameters)
    # The prior's base parameters are the rig's: the least squares of identify on exact
    # torques (another route to them: the regressor) give the same numbers.
    n = int(traj.duration * RATE)
    t = np.arange(n) / RATE
    theta, _, _ = traj.sample(t)
    tau = gravity_rig.inverse_dynamics(*traj.sample(t + 0.5 / RATE))
    ident = fivebar.identify(t, theta, tau, gravity_rig, friction=False)
    assert ident.base_names == ad.base_names
    np.testing.assert_allclose(ident.base_parameters, ad.prior_parameters, rtol=2e-3, atol=1e-6)


def run_closed_loop(ctl, plant, traj, duration, substeps=4):
    """The plant integrated with its forward dynamics (semi-implicit Euler, substeps per
    tick), the controller stepped at 400 Hz on exact states; RMS tracking error, rad."""
    theta, omega, _ = traj.sample(0.0)
    theta, omega = theta.copy(), omega.copy()
    h = 1.0 / RATE / substeps
    errs = []
    for k in range(int(duration * RATE)):
        th_d, om_d, al_d = traj.sample(k / RATE)
        tau = ctl.step(theta, omega, th_d, om_d, al_d).torque
        errs.append(np.abs(theta - th_d).max())
        for _ in range(substeps):
            omega = omega + h * plant.forward_dynamics(theta, omega, tau)
            theta = theta + h * omega
    return float(np.sqrt(np.mean(np.square(errs[len(errs) // 2:]))))


def test_adaptive_learns_a_payload(gravity_rig, traj):
    plant = gravity_rig.replace(payload=0.15)
    truth = fivebar.AdaptiveComputedTorque(plant).prior_parameters
    ad = fivebar.AdaptiveComputedTorque(gravity_rig, limit=LIMIT)
    prior = ad.prior_parameters
    ct = fivebar.ComputedTorque(gravity_rig, limit=LIMIT)
    ct_err = run_closed_loop(ct, plant, traj, 8.0)
    ad_err = run_closed_loop(ad, plant, traj, 8.0)
    # The payload sits at P on the left chain's end: it changes ZZ3R, MX4R, ZZ4R, MX3R.
    moved = [ad.base_names.index(n) for n in ("ZZ3R", "MX4R", "ZZ4R", "MX3R")]
    before = np.abs(prior - truth)[moved]
    after = np.abs(ad.base_parameters - truth)[moved]
    print(f"[property] adaptive CT, 0.15 kg payload unknown, 8 s of excitation: rms error "
          f"{ad_err:.2e} rad (computed torque {ct_err:.2e}); |error| of ZZ3R, MX4R, ZZ4R, "
          f"MX3R {np.round(before, 4)} -> {np.round(after, 4)}")
    assert ad_err < 0.25 * ct_err
    assert np.all(after < 0.8 * before)
    assert after.sum() < 0.5 * before.sum()
    ad.reset()
    np.testing.assert_array_equal(ad.base_parameters, prior)


def test_adaptive_pickle_keeps_the_estimate(gravity_rig, traj):
    ad = fivebar.AdaptiveComputedTorque(gravity_rig, kp=(1600.0, 2000.0), kd=80.0, limit=LIMIT)
    back = pickle.loads(pickle.dumps(ad))
    assert back == ad and back.kp == (1600.0, 2000.0)
    plant = gravity_rig.replace(payload=0.1)
    run_closed_loop(ad, plant, traj, 2.0)
    assert np.any(ad.base_parameters != ad.prior_parameters)
    back = pickle.loads(pickle.dumps(ad))
    assert back == ad
    np.testing.assert_array_equal(back.base_parameters, ad.base_parameters)
    np.testing.assert_array_equal(back.prior_parameters, ad.prior_parameters)
    # The restored law resumes where the learnt one is: the same torques from then on, and
    # not those of a law back on its prior.
    fresh = pickle.loads(pickle.dumps(ad))
    fresh.reset()
    th, om, al = traj.sample(3.0)
    steps = [law.step(th, om, th, om, al).torque for law in (ad, back, fresh)]
    np.testing.assert_array_equal(steps[0], steps[1])
    assert np.any(steps[0] != steps[2])


def test_adaptive_state_is_checked(gravity_rig):
    ad = fivebar.AdaptiveComputedTorque(gravity_rig)
    k = len(ad.base_names)
    state = list(ad.prior_parameters)
    with pytest.raises(ValueError, match=f"expected {k} base parameters"):
        ad.__setstate__(state[:-1])
    with pytest.raises(fivebar.NonFiniteError):
        ad.__setstate__([np.nan] + state[1:])
    with pytest.raises(fivebar.InvalidParameterError, match="estimate"):
        ad.__setstate__([1e3 * abs(state[0]) + 1.0] + state[1:])
    np.testing.assert_array_equal(ad.base_parameters, ad.prior_parameters)


def test_adaptive_errors(gravity_rig):
    with pytest.raises(fivebar.InvalidParameterError):
        fivebar.AdaptiveComputedTorque(gravity_rig, dt=0.0)
    with pytest.raises(fivebar.InvalidParameterError):
        fivebar.AdaptiveComputedTorque(gravity_rig, limit=-1.0)
    ad = fivebar.AdaptiveComputedTorque(gravity_rig)
    with pytest.raises(fivebar.NonFiniteError):
        ad.step([np.nan, 0.0], [0.0, 0.0], [0.0, 0.0])

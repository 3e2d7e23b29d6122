"""calibrate / plan_calibration_poses: the geometry, encoder zeros and outside frame.

Measurements are made here with numpy from a perturbed "true" rig: the true motor angles
at planned poses, encoder readings = true angles - offsets, and P from the true rig's
``forward_kinematics`` moved into an outside frame by the inverse of
``p_robot = R(phi) p_outside + (x0, y0)``.
"""

import pickle

import numpy as np
import pytest

import fivebar

ALL = ("l1", "l2", "l3", "l4", "d", "offsets", "frame")
OFFSETS = np.array([0.004, -0.003])
FRAME = (0.012, -0.02, 0.03)


def rot(phi):
    c, s = np.cos(phi), np.sin(phi)
    return np.array([[c, -s], [s, c]])


@pytest.fixture(scope="module")
def nominal():
    return fivebar.FiveBar.default()


@pytest.fixture(scope="module")
def true_rig(nominal):
    return nominal.replace(
        l1=nominal.l1 + 0.0012,
        l2=nominal.l2 - 0.0008,
        l3=nominal.l3 + 0.0005,
        l4=nominal.l4 + 0.0011,
        d=nominal.d - 0.0009,
    )


@pytest.fixture(scope="module")
def plan(nominal):
    return fivebar.plan_calibration_poses(nominal, 30, margin=0.05, noise=1e-5)


def measure(true_rig, theta_true, offsets=OFFSETS, frame=FRAME, noise=0.0, seed=0):
    p_robot, _ = true_rig.forward_kinematics(theta_true)
    x0, y0, phi = frame
    # p_outside = R(phi)^T (p_robot - (x0, y0)), row by row.
    p_out = (p_robot - [x0, y0]) @ rot(phi)
    p_out = p_out + np.random.default_rng(seed).normal(0.0, noise, p_out.shape)
    return theta_true - offsets, p_out


def test_plan_has_the_spec_attributes(nominal, plan):
    assert len(plan) == 30
    for arr in (plan.theta_a, plan.p):
        assert isinstance(arr, np.ndarray) and arr.dtype == np.float64 and arr.shape == (30, 2)
    # The poses are what they say: P is the nominal's forward kinematics of theta_a.
    p, _ = nominal.forward_kinematics(plan.theta_a)
    np.testing.assert_allclose(p, plan.p, atol=1e-12)
    assert nominal.singularity(plan.theta_a).min() >= 0.05
    assert set(plan.expected_std) == set(plan.fitted) == {
        "l1", "l2", "l3", "l4", "d", "offset_A", "offset_C", "frame_x", "frame_y", "frame_phi"
    }
    assert all(np.isfinite(v) and v > 0 for v in plan.expected_std.values())
    assert plan.condition >= 1
    # Expected spread scales with the noise.
    double = fivebar.plan_calibration_poses(nominal, 30, margin=0.05, noise=2e-5)
    for k, v in plan.expected_std.items():
        assert double.expected_std[k] == pytest.approx(2 * v, rel=1e-9)


def test_calibrate_recovers_a_perturbed_rig(nominal, true_rig, plan):
    theta, p = measure(true_rig, plan.theta_a)
    cal = fivebar.calibrate(theta, p, model=nominal)
    got = cal.model
    for name in ("l1", "l2", "l3", "l4", "d"):
        assert getattr(got, name) == pytest.approx(getattr(true_rig, name), abs=1e-9), name
    assert isinstance(cal.offsets, np.ndarray) and cal.offsets.shape == (2,)
    np.testing.assert_allclose(cal.offsets, OFFSETS, atol=1e-9)
    np.testing.assert_allclose(cal.frame, FRAME, atol=1e-9)
    assert cal.residual_rms < 1e-9
    # Inertial terms are the nominal's.
    assert (got.m, got.c, got.J, got.rotor) == (nominal.m, nominal.c, nominal.J, nominal.rotor)
    assert set(cal.std) == set(cal.fitted) and len(cal.fitted) == 10
    # The fitted rig maps the readings onto the measured points through the frame.
    x0, y0, phi = cal.frame
    p_model, _ = got.forward_kinematics(theta + cal.offsets)
    np.testing.assert_allclose(p_model, p @ rot(phi).T + [x0, y0], atol=1e-9)
    print(f"[property] calibrate, exact data: rms {cal.residual_rms:.1e} m, "
          f"{cal.iterations} iterations, condition {cal.condition:.1f}")


def test_a_plan_and_a_calibration_pickle_and_are_read_only(nominal, true_rig, plan):
    cal = fivebar.calibrate(*measure(true_rig, plan.theta_a), model=nominal)
    for result in (plan, cal):
        back = pickle.loads(pickle.dumps(result))
        assert type(back) is type(result)
        for name in ("theta_a", "p", "offsets"):
            if hasattr(result, name):
                np.testing.assert_array_equal(getattr(back, name), getattr(result, name))
                with pytest.raises(ValueError, match="read-only"):
                    getattr(result, name)[0] = 0.0
        for name in ("fitted", "condition", "std", "expected_std", "model", "frame"):
            if hasattr(result, name):
                assert getattr(back, name) == getattr(result, name), name
        with pytest.raises(AttributeError):
            result.condition = 0.0
    assert len(pickle.loads(pickle.dumps(plan))) == len(plan)


def test_calibrate_with_noise_is_within_its_std(nominal, true_rig, plan):
    sigma = 1e-5
    theta, p = measure(true_rig, plan.theta_a, noise=sigma, seed=3)
    cal = fivebar.calibrate(theta, p, nominal, fit=ALL)
    truth = {
        "l1": true_rig.l1, "l2": true_rig.l2, "l3": true_rig.l3, "l4": true_rig.l4,
        "d": true_rig.d, "offset_A": OFFSETS[0], "offset_C": OFFSETS[1],
        "frame_x": FRAME[0], "frame_y": FRAME[1], "frame_phi": FRAME[2],
    }
    value = {
        "l1": cal.model.l1, "l2": cal.model.l2, "l3": cal.model.l3, "l4": cal.model.l4,
        "d": cal.model.d, "offset_A": cal.offsets[0], "offset_C": cal.offsets[1],
        "frame_x": cal.frame[0], "frame_y": cal.frame[1], "frame_phi": cal.frame[2],
    }
    worst = max(abs(value[k] - truth[k]) / cal.std[k] for k in truth)
    print(f"[property] calibrate, 10 um noise: rms {cal.residual_rms:.2e} m, "
          f"worst error {worst:.2f} std")
    assert worst < 5.0
    # The residual is the noise, less what 10 fitted quantities absorb (2N = 60 rows).
    assert cal.residual_rms == pytest.approx(sigma * np.sqrt(50 / 60), rel=0.35)
    # The fit's spread agrees with the plan's prediction for this noise.
    for k, v in cal.std.items():
        assert 0.5 < v / (plan.expected_std[k]) < 2.0, k


def test_calibrate_a_subset_holds_the_rest(nominal, plan):
    """Offsets only: lengths stay nominal, the frame stays the identity."""
    theta, p = measure(nominal, plan.theta_a, frame=(0.0, 0.0, 0.0))
    cal = fivebar.calibrate(theta, p, nominal, fit=["offsets"])
    np.testing.assert_allclose(cal.offsets, OFFSETS, atol=1e-10)
    assert cal.frame == (0.0, 0.0, 0.0)
    assert cal.model == nominal
    assert set(cal.std) == {"offset_A", "offset_C"} and cal.fitted == ["offset_A", "offset_C"]


def test_default_fit_is_everything(nominal, true_rig, plan):
    theta, p = measure(true_rig, plan.theta_a, noise=1e-5)
    a = fivebar.calibrate(theta, p, nominal)
    b = fivebar.calibrate(theta, p, nominal, mode=(1, -1), assembly=-1, fit=ALL)
    assert a.fitted == b.fitted and a.residual_rms == b.residual_rms


# ----------------------------------------------------------------------------- errors


def test_mismatched_lengths(nominal, true_rig, plan):
    theta, p = measure(true_rig, plan.theta_a)
    with pytest.raises(fivebar.CalibrationError, match="theta_a has 30 rows but p has 29") as e:
        fivebar.calibrate(theta, p[:29], nominal)
    assert e.value.cause == "length_mismatch" and (e.value.theta_a, e.value.p) == (30, 29)


@pytest.mark.parametrize("which", ["theta_a", "p"])
def test_non_finite_rows_name_the_first(nominal, true_rig, plan, which):
    theta, p = measure(true_rig, plan.theta_a)
    bad = theta if which == "theta_a" else p
    bad[17, 0] = np.nan
    bad[21, 1] = np.inf
    with pytest.raises(fivebar.CalibrationError, match=f"{which} row 17") as e:
        fivebar.calibrate(theta, p, nominal)
    assert e.value.cause == "non_finite" and e.value.index == 17 and e.value.what == which


def test_too_few_points(nominal, true_rig, plan):
    theta, p = measure(true_rig, plan.theta_a)
    with pytest.raises(fivebar.CalibrationError, match="too few points") as e:
        fivebar.calibrate(theta[:4], p[:4], nominal)
    assert e.value.cause == "too_few_points" and e.value.given == 4 and e.value.fitted == 10
    assert e.value.needed > 4
    with pytest.raises(fivebar.CalibrationError, match="too few"):
        fivebar.plan_calibration_poses(nominal, 2, margin=0.05, noise=1e-5)


def test_unknown_and_empty_fit_sets(nominal, true_rig, plan):
    theta, p = measure(true_rig, plan.theta_a)
    with pytest.raises(fivebar.CalibrationError, match="unknown quantity") as e:
        fivebar.calibrate(theta, p, nominal, fit=("l1", "offset_A"))
    assert e.value.cause == "unknown_quantity" and e.value.name == "offset_A"
    with pytest.raises(fivebar.CalibrationError, match="nothing to fit") as e:
        fivebar.calibrate(theta, p, nominal, fit=())
    assert e.value.cause == "nothing_to_fit"
    with pytest.raises(TypeError):
        fivebar.calibrate(theta, p, nominal, fit="frame")


def test_repeated_pose_is_unidentifiable(nominal, true_rig, plan):
    theta, p = measure(true_rig, np.repeat(plan.theta_a[:1], 20, axis=0))
    with pytest.raises(fivebar.CalibrationError, match="cannot identify") as e:
        fivebar.calibrate(theta, p, nominal)
    assert e.value.cause == "unidentifiable"
    assert e.value.name in ("l1", "l2", "l3", "l4", "d", "offset_A", "offset_C",
                            "frame_x", "frame_y", "frame_phi")
    assert e.value.name in str(e.value)


def test_row_in_another_mode(nominal, true_rig, plan):
    """Row 5 moved to other motor angles that still close the loop: its fitted
    configuration is not in the working mode given."""
    theta, p = measure(true_rig, plan.theta_a)
    theta[5] += [2.5, -2.5]
    with pytest.raises(fivebar.CalibrationError, match="row 5 is not in the given working mode") as e:
        fivebar.calibrate(theta, p, nominal)
    assert e.value.cause == "wrong_mode" and e.value.index == 5


def test_unreachable_row_raises_the_models_error(nominal, true_rig, plan):
    theta, p = measure(true_rig, plan.theta_a)
    # Both links pointing outward: |BD| = d + l1 + l3 = 0.55 m > l2 + l4 = 0.5 m.
    theta[5] = [0.0, np.pi]
    with pytest.raises(fivebar.UnreachableError, match="row 5") as e:
        fivebar.calibrate(theta, p, nominal)
    assert e.value.index == 5


def test_plan_argument_errors(nominal):
    with pytest.raises(fivebar.InvalidParameterError, match="margin") as e:
        fivebar.plan_calibration_poses(nominal, 30, margin=1.5, noise=1e-5)
    assert e.value.name == "margin" and e.value.value == 1.5
    with pytest.raises(fivebar.InvalidParameterError, match="noise"):
        fivebar.plan_calibration_poses(nominal, 30, margin=0.05, noise=-1.0)
    with pytest.raises(fivebar.CalibrationError, match="candidates") as e:
        fivebar.plan_calibration_poses(nominal, 100_000, margin=0.05, noise=1e-5)
    assert e.value.cause == "not_enough_poses" and e.value.requested == 100_000
    with pytest.raises(ValueError):
        fivebar.plan_calibration_poses(nominal, -1, margin=0.05, noise=1e-5)
    with pytest.raises(TypeError):
        fivebar.plan_calibration_poses(nominal, 30)  # margin and noise have no default


def test_shapes_are_checked_at_the_edge(nominal, plan):
    with pytest.raises(ValueError, match=r"p must have shape \(N, 2\)"):
        fivebar.calibrate(plan.theta_a, plan.p[:, 0], nominal)
    with pytest.raises(ValueError, match="mode"):
        fivebar.calibrate(plan.theta_a, plan.p, nominal, mode=(1, 0))

"""identify / identify_log: the base parameters from torques and encoder angles.

Synthetic runs are made here with numpy: a multi-sine joint motion with its exact rates
and accelerations, and the torques the true rig needs for it from ``inverse_dynamics``,
taken at the middle of each hold interval (a torque held from t[k] to t[k+1] stands for
that interval). The identified model is then judged on states it never saw.
"""

import pickle

import numpy as np
import pytest

import fivebar
from conftest import asymmetric_rig

RATE = 400.0


def multisine(rng, centre, amplitude, n_terms=5):
    """theta(t) = centre + sum a sin(2 pi f t + p) per joint, with its derivatives."""
    a = amplitude / n_terms * rng.uniform(0.5, 1.0, (2, n_terms))
    f = rng.uniform(0.1, 1.6, (2, n_terms))
    p = rng.uniform(0.0, 2 * np.pi, (2, n_terms))

    def at(t):
        t = np.asarray(t, dtype=float)[:, None, None]
        w = 2 * np.pi * f
        s, c = np.sin(w * t + p), np.cos(w * t + p)
        theta = centre + (a * s).sum(axis=2)
        omega = (a * w * c).sum(axis=2)
        alpha = -(a * w * w * s).sum(axis=2)
        return theta, omega, alpha

    return at


def clear_motion(fb, seed, duration, amplitude=0.5, margin=0.15):
    """A motion about a workspace point whose configurations stay clear of singularities."""
    rng = np.random.default_rng(seed)
    centre = fb.inverse_kinematics([0.0, 0.27])
    for _ in range(200):
        motion = multisine(rng, centre, amplitude)
        theta, _, _ = motion(np.linspace(0.0, duration, int(duration * 100) + 1))
        try:
            if fb.singularity(theta).min() >= margin:
                return motion
        except fivebar.FiveBarError:
            pass
    raise AssertionError("no clear motion found")


def synthetic_run(fb, motion, duration):
    """t, encoder angles at t, torques held on [t_k, t_k+1) (the true rig at mid-interval)."""
    n = int(duration * RATE)
    t = np.arange(n) / RATE
    theta, _, _ = motion(t)
    mid_theta, mid_omega, mid_alpha = motion(t + 0.5 / RATE)
    tau = fb.inverse_dynamics(mid_theta, mid_omega, mid_alpha)
    return t, theta, tau


@pytest.fixture(scope="module")
def truth():
    return asymmetric_rig()


@pytest.fixture(scope="module")
def run(truth):
    motion = clear_motion(truth, seed=1, duration=20.0)
    return motion, synthetic_run(truth, motion, 20.0)


def test_identify_recovers_the_rig(truth, run):
    motion, (t, theta, tau) = run
    ident = fivebar.identify(t, theta, tau, model=truth)
    # Gravity and friction on: the five inertial terms, two first moments, four friction.
    assert ident.base_names == [
        "ZZ1R", "MX2R", "ZZ3R", "MX4R", "ZZ4R", "MX1R", "MX3R", "FV1", "FV3", "FS1", "FS3"
    ]
    k = len(ident.base_names)
    for arr in (ident.base_parameters, ident.std):
        assert isinstance(arr, np.ndarray) and arr.dtype == np.float64 and arr.shape == (k,)
    assert np.all(np.isfinite(ident.std)) and np.all(ident.std >= 0)
    assert 0 <= ident.relative_residual < 1e-3, ident.relative_residual
    assert ident.friction and ident.samples_used > 0 and ident.condition >= 1
    model = ident.model
    assert isinstance(model, fivebar.FiveBar)
    assert (model.l1, model.l2, model.l3, model.l4, model.d) == (
        truth.l1, truth.l2, truth.l3, truth.l4, truth.d
    )
    assert model.gravity == truth.gravity
    # Judged on other states: another motion, random rates and accelerations.
    rng = np.random.default_rng(7)
    other = clear_motion(truth, seed=2, duration=5.0)
    th, om, al = other(rng.uniform(0.0, 5.0, 500))
    om = om + rng.normal(0.0, 1.0, om.shape)
    al = al + rng.normal(0.0, 5.0, al.shape)
    want = truth.inverse_dynamics(th, om, al)
    got = model.inverse_dynamics(th, om, al)
    err = np.linalg.norm(got - want) / np.linalg.norm(want)
    print(f"[property] identify on a 20 s synthetic run: torque error on new states {err:.2e}")
    assert err < 5e-3
    # Friction is part of the base set, so it comes out directly.
    np.testing.assert_allclose(model.viscous, truth.viscous, rtol=0.05, atol=1e-4)
    np.testing.assert_allclose(model.coulomb, truth.coulomb, rtol=0.05, atol=1e-4)


def test_identify_without_friction_takes_the_models(truth, run):
    _, (t, theta, tau) = run
    ident = fivebar.identify(t, theta, tau, truth, friction=False)
    assert ident.base_names == ["ZZ1R", "MX2R", "ZZ3R", "MX4R", "ZZ4R", "MX1R", "MX3R"]
    assert not ident.friction
    assert ident.model.viscous == truth.viscous and ident.model.coulomb == truth.coulomb
    th, om, al = run[0](np.linspace(0.3, 19.7, 300))
    want = truth.inverse_dynamics(th, om, al)
    err = np.abs(ident.model.inverse_dynamics(th, om, al) - want)
    assert err.max() < 5e-3 * np.abs(want).max()


def test_identify_takes_lists(truth, run):
    """Plain lists convert like arrays; the result does not depend on the container."""
    _, (t, theta, tau) = run
    a = fivebar.identify(t[:1600], theta[:1600], tau[:1600], truth)
    b = fivebar.identify(list(t[:1600]), theta[:1600].tolist(), tau[:1600].tolist(), truth)
    np.testing.assert_array_equal(a.base_parameters, b.base_parameters)


# ----------------------------------------------------------------------------- errors


def test_too_few_samples(truth, run):
    _, (t, theta, tau) = run
    with pytest.raises(fivebar.IdentificationError, match="too few samples") as e:
        fivebar.identify(t[:50], theta[:50], tau[:50], truth)
    assert e.value.cause == "too_few_samples" and e.value.got == 50 and e.value.need > 50
    with pytest.raises(fivebar.IdentificationError, match="too few samples"):
        fivebar.identify([], [], [], truth)


def test_non_uniform_time(truth, run):
    _, (t, theta, tau) = run
    t = t[:2000].copy()
    t[1200:] += 0.3 / RATE
    with pytest.raises(fivebar.IdentificationError, match="not uniform") as e:
        fivebar.identify(t, theta[:2000], tau[:2000], truth)
    assert e.value.cause == "non_uniform_time" and e.value.index == 1199
    assert "t[1200] - t[1199]" in str(e.value)


@pytest.mark.parametrize("which", ["t", "theta_a", "tau"])
def test_non_finite_rows_name_the_first(truth, run, which):
    _, (t, theta, tau) = run
    args = {"t": t[:2000].copy(), "theta_a": theta[:2000].copy(), "tau": tau[:2000].copy()}
    bad = args[which]
    if bad.ndim == 1:
        bad[[900, 1500]] = np.nan
    else:
        bad[900, 1] = np.inf
        bad[1500, 0] = np.nan
    with pytest.raises(fivebar.IdentificationError, match="row 900") as e:
        fivebar.identify(args["t"], args["theta_a"], args["tau"], truth)
    assert e.value.cause == "non_finite" and e.value.index == 900


def test_mismatched_lengths(truth, run):
    _, (t, theta, tau) = run
    with pytest.raises(fivebar.IdentificationError, match="tau has 1999 rows, expected 2000") as e:
        fivebar.identify(t[:2000], theta[:2000], tau[:1999], truth)
    assert e.value.cause == "length_mismatch" and e.value.what == "tau"
    assert (e.value.len, e.value.expected) == (1999, 2000)


def test_not_excited_names_the_parameter(truth, run):
    """Motor A held still: nothing in the data shows its inertia or friction."""
    motion, (t, theta, tau) = run
    t = t[:4000]
    th, om, al = motion(t + 0.5 / RATE)
    still = theta[:4000].copy()
    still[:, 0] = theta[0, 0]
    th[:, 0], om[:, 0], al[:, 0] = theta[0, 0], 0.0, 0.0
    tau = truth.inverse_dynamics(th, om, al)
    with pytest.raises(fivebar.IdentificationError, match="do not excite base parameter") as e:
        fivebar.identify(t, still, tau, truth)
    assert e.value.cause == "not_excited"
    assert e.value.name in ("ZZ1R", "MX1R", "FV1", "FS1"), e.value.name
    assert e.value.name in str(e.value) and e.value.relative_singular_value < 1e-7


def test_unreachable_sample_raises_the_models_error(truth, run):
    _, (t, theta, tau) = run
    theta = theta[:2000].copy()
    # Motor angles that put B on D: the chains cannot meet (|BD| = 0 < |l2 - l4|).
    a, c, l1, l3 = truth.d / 2, -truth.d / 2, truth.l1, truth.l3
    x = (l1**2 - l3**2 - a**2 + c**2) / (2 * (c - a))
    y = np.sqrt(l1**2 - (x - a) ** 2)
    theta[1000:1100] = [np.arctan2(y, x - a), np.arctan2(y, x - c)]
    with pytest.raises(fivebar.FiveBarError) as e:
        fivebar.identify(t[:2000], theta, tau[:2000], truth)
    assert not isinstance(e.value, fivebar.IdentificationError)
    assert isinstance(e.value, (fivebar.UnreachableError, fivebar.SingularError))
    # Row k's state is estimated from the angles k - 19 .. k + 20 (a 0.1 s window).
    assert e.value.index is not None and 980 <= e.value.index < 1100


def test_shapes_and_types_are_checked_at_the_edge(truth, run):
    _, (t, theta, tau) = run
    with pytest.raises(ValueError, match=r"theta_a must have shape \(N, 2\)"):
        fivebar.identify(t, theta[:, :1], tau, truth)
    with pytest.raises(ValueError, match=r"t must have shape \(N,\)"):
        fivebar.identify(theta, theta, tau, truth)
    with pytest.raises(TypeError):
        fivebar.identify(t, theta, tau, "not a rig")
    with pytest.raises(ValueError, match="assembly"):
        fivebar.identify(t, theta, tau, truth, assembly=0)


# ----------------------------------------------------------------------------- logs


@pytest.fixture(scope="module")
def logged_run(tmp_path_factory):
    sc = fivebar.Scenario.circle(fivebar.PdGains(), scored_turns=1)
    path = tmp_path_factory.mktemp("ident") / "pd.mcap"
    run = fivebar.simulate(sc, log=path)
    return sc, run, path


def test_identify_log_gives_finite_results(logged_run):
    sc, run, path = logged_run
    try:
        ident = fivebar.identify_log(path, model=sc.plant)
    except fivebar.IdentificationError as e:
        # A circle run may leave a combination unexcited; the error must then say which.
        assert e.cause == "not_excited" and e.name in str(e)
        ident = fivebar.identify_log(path, sc.plant, friction=False)
    k = len(ident.base_names)
    assert k > 0 and ident.base_parameters.shape == (k,) and ident.std.shape == (k,)
    assert np.all(np.isfinite(ident.base_parameters)) and np.all(np.isfinite(ident.std))
    assert np.isfinite(ident.relative_residual) and ident.relative_residual >= 0
    print(
        f"[property] identify_log on a {len(run.series)}-tick circle run: "
        f"relative residual {ident.relative_residual:.3e}, condition {ident.condition:.1f}"
    )


def test_identify_log_equals_identify_on_the_logged_columns(logged_run):
    """The log path reads the record's encoder readings and applied torques (as the log
    stores them), nothing else."""
    sc, run, path = logged_run
    s = run.series.as_logged()
    theta = np.column_stack([s.theta1_meas, s.theta3_meas])
    tau = np.column_stack([s.tau1, s.tau3])
    for friction in (True, False):
        try:
            direct = fivebar.identify(s.t, theta, tau, sc.plant, friction=friction)
        except fivebar.IdentificationError as e:
            with pytest.raises(fivebar.IdentificationError, match=str(e.name)):
                fivebar.identify_log(path, sc.plant, friction=friction)
            continue
        from_log = fivebar.identify_log(path, sc.plant, friction=friction)
        np.testing.assert_array_equal(from_log.base_parameters, direct.base_parameters)


def test_identify_log_errors(tmp_path, truth):
    with pytest.raises(OSError):
        fivebar.identify_log(tmp_path / "missing.mcap", truth)
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"not an mcap file")
    with pytest.raises(fivebar.SimulationError):
        fivebar.identify_log(junk, truth)


def test_model_raises_when_no_rig_has_the_parameters(truth, run):
    """Torques with the friction reversed identify negative friction: the base parameters
    are returned, but no physical rig has them, and `model` says which parameter."""
    motion, (t, theta, tau) = run
    _, mid_omega, _ = motion(t + 0.5 / RATE)
    flipped = tau - 2 * truth.friction(mid_omega)
    ident = fivebar.identify(t, theta, flipped, truth)
    fv = ident.base_parameters[ident.base_names.index("FV1")]
    assert fv == pytest.approx(-truth.viscous[0], rel=0.05)
    with pytest.raises(fivebar.FiveBarError, match="admits no physically consistent rig") as e:
        ident.model
    assert e.value.name in ("FV1", "FV3", "FS1", "FS3") and e.value.value < 0
    # A study's worker sends such a result back as it is: the refusal survives the pickle.
    back = pickle.loads(pickle.dumps(ident))
    with pytest.raises(type(e.value), match="admits no physically consistent rig") as again:
        back.model
    assert (again.value.name, again.value.value) == (e.value.name, e.value.value)


def test_an_identification_pickles_and_is_read_only(truth, run):
    _, (t, theta, tau) = run
    ident = fivebar.identify(t[:1600], theta[:1600], tau[:1600], truth)
    back = pickle.loads(pickle.dumps(ident, protocol=pickle.HIGHEST_PROTOCOL))
    for name in ("base_parameters", "std", "residual_std"):
        np.testing.assert_array_equal(getattr(back, name), getattr(ident, name))
    assert (back.base_names, back.condition, back.samples_used, back.friction) == (
        ident.base_names, ident.condition, ident.samples_used, ident.friction
    )
    assert back.model == ident.model and repr(back) == repr(ident)
    # Immutable: neither an attribute nor an array's entries can be changed.
    with pytest.raises(AttributeError):
        ident.condition = 0.0  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):
        ident.base_parameters[0] = 0.0

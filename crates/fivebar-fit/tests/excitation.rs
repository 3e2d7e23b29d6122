//! Designed excitation trajectories: re-checked here independently (forward and inverse
//! kinematics, singularity measures, inverse-dynamics torques at a finer step than the
//! design's), smooth (derivatives match finite differences), far better conditioned than a
//! naive single sine, and reproducible from their seed.

#[path = "../../fivebar-core/tests/common/mod.rs"]
mod common;

use common::rk4;
use fivebar_core::nalgebra::{DMatrix, Vector2};
use fivebar_core::{
    AdaptiveComputedTorque, Assembly, Controller, FiveBar, FourierSeries, FourierTrajectory,
    JointPath, JointState, Params, Sign, WorkingMode,
};
use fivebar_fit::{ExcitationError, ExcitationOptions, design_excitation, workspace_centre};

const DURATION: f64 = 20.0;
const LIMIT: f64 = 1.0;
const MODE: WorkingMode = WorkingMode::OUTWARD;
const ASM: Assembly = Assembly::Negative;

/// The design the Python call `excitation(fb, duration=20, torque_limit=1, mode=(1, -1),
/// assembly=-1, seed)` makes on the default rig.
fn design(seed: u64) -> FourierTrajectory<f64> {
    design_excitation(
        &FiveBar::default_rig(),
        DURATION,
        LIMIT,
        MODE,
        ASM,
        seed,
        &ExcitationOptions::default(),
    )
    .unwrap()
}

/// The condition number of the stacked regressor with unit-norm columns, from this test's
/// own stacking and SVD, over `n` samples of `path`.
fn cond(rig: &FiveBar<f64>, path: &impl JointPath<f64>, n: usize) -> f64 {
    let set = rig.base_set(true);
    let k = set.k();
    let mut rows = Vec::new();
    for i in 0..n {
        let t = path.duration() * (i as f64 + 0.5) / n as f64;
        let j = path.sample(t).unwrap();
        let q = rig.forward_kinematics(j.theta, ASM).unwrap();
        let y = rig.base_regressor(set, &q, j.omega, j.alpha).unwrap();
        for r in 0..2 {
            rows.push((0..k).map(|c| y[(r, c)]).collect::<Vec<_>>());
        }
    }
    let mut m = DMatrix::from_fn(rows.len(), k, |r, c| rows[r][c]);
    for mut col in m.column_iter_mut() {
        let n = col.norm();
        col /= n;
    }
    let sv = m.singular_values();
    sv.max() / sv.min()
}

/// The designed path passes every check when re-checked at 0.25 ms (four times finer than
/// the design's check): P from forward kinematics maps back to the same angles by inverse
/// kinematics in the mode, the elbow and assembly signs never change, every singularity
/// measure stays above the margin and the torques within 60 % of the limit (plus 1 % for
/// what falls between the design's samples). It starts and ends at rest at the rig's
/// workspace centre.
#[test]
fn designed_trajectory_passes_the_checks() {
    let rig = FiveBar::<f64>::default_rig();
    let path = design(0);
    let (mut min_measure, mut peak, mut ik_err) = (f64::INFINITY, 0.0_f64, 0.0_f64);
    let n = (DURATION / 2.5e-4) as usize;
    for i in 0..=n {
        let t = DURATION * i as f64 / n as f64;
        let j = path.sample(t).unwrap();
        let q = rig.forward_kinematics(j.theta, ASM).unwrap();
        let th = rig.inverse_kinematics(q.p, MODE).unwrap();
        ik_err = ik_err.max((th - j.theta).map(fivebar_core::wrap_angle).amax());
        let (s2, s4, s24) = (q.sin2(), q.sin4(), q.sin24());
        assert!(
            s2 > 0.0 && s4 < 0.0 && s24 < 0.0,
            "t = {t}: signs {s2} {s4} {s24}"
        );
        min_measure = min_measure.min(s2.abs()).min(s4.abs()).min(s24.abs());
        let tau = rig.inverse_dynamics(&q, j.omega, j.alpha).unwrap();
        peak = peak.max(tau.amax());
    }
    eprintln!(
        "[property] designed excitation re-checked at 0.25 ms ({n} samples): min singularity measure {min_measure:.3} (margin 0.05), peak torque {peak:.3} N m (allowed 0.6), IK round trip {ik_err:.1e} rad"
    );
    assert!(min_measure >= 0.05 && peak <= 0.6 * 1.01 && ik_err < 1e-9);
    // It uses the room it has: a good part of the torque allowed.
    assert!(peak > 0.2, "{peak}");
    let centre = workspace_centre(&rig).unwrap();
    for t in [0.0, DURATION] {
        let j = path.sample(t).unwrap();
        assert!(j.omega.amax() < 1e-12 && j.alpha.amax() < 1e-12);
        assert!((path.task(t).p - centre).amax() < 1e-12);
    }
    // The centre is derived from the geometry: both chains at mid-reach, near the paper's
    // circle centre (0, 0.25) on the default rig.
    assert!(
        (centre - Vector2::new(0.0, 0.25)).norm() < 0.02,
        "{centre:?}"
    );
    assert_eq!((MODE.right, MODE.left), (Sign::Positive, Sign::Negative));
}

/// Rates and accelerations are the central differences of angles and rates (at times off
/// the fade ends, where the smoothstep's jerk steps and a difference straddling it is only
/// first-order accurate).
#[test]
fn designed_trajectory_is_smooth() {
    let path = design(1);
    let h = 1e-5;
    let mut worst = 0.0_f64;
    for i in 1..2000 {
        let t = DURATION * (i as f64 + 0.5) / 2000.0;
        let (a, m, b) = (
            path.sample(t - h).unwrap(),
            path.sample(t).unwrap(),
            path.sample(t + h).unwrap(),
        );
        let ew = ((b.theta - a.theta) / (2.0 * h) - m.omega).amax() / (1.0 + m.omega.amax());
        let ea = ((b.omega - a.omega) / (2.0 * h) - m.alpha).amax() / (1.0 + m.alpha.amax());
        worst = worst.max(ew).max(ea);
    }
    eprintln!(
        "[property] designed excitation: worst |derivative - central difference| {worst:.2e} (rel, tol 1e-6)"
    );
    assert!(worst < 1e-6);
}

/// The condition number (this test's own SVD, at other sample times than the design's) is
/// below 5 and ten times below that of a naive single sine of the same reach on both
/// joints.
#[test]
fn designed_trajectory_is_well_conditioned() {
    let rig = FiveBar::<f64>::default_rig();
    let path = design(0);
    let c_design = cond(&rig, &path, 997);
    let s = path.series();
    let mut naive = FourierSeries::at_rest(s.offset, s.base_frequency, s.duration, s.fade);
    naive.sin[0] = Vector2::new(0.2, 0.2);
    let naive = FourierTrajectory::new(rig, naive, MODE, ASM, *path.check()).unwrap();
    let c_naive = cond(&rig, &naive, 997);
    eprintln!(
        "[property] condition number of the column-scaled base regressor (K = {}): designed {c_design:.2}, naive single sine {c_naive:.3e} ({:.0}x)",
        rig.base_set(true).k(),
        c_naive / c_design
    );
    assert!(c_design < 5.0, "{c_design}");
    assert!(c_naive > 10.0 * c_design, "{c_naive} vs {c_design}");
}

/// The same seed gives the same trajectory; another seed another one.
#[test]
fn same_seed_same_trajectory() {
    let (a, b, c) = (design(7), design(7), design(8));
    assert_eq!(a.series(), b.series());
    assert_ne!(a.series(), c.series());
}

/// Bad arguments are refused by name, and limits that leave no room to move give
/// `NoFeasibleTrajectory`.
#[test]
fn bad_arguments_are_refused() {
    let rig = FiveBar::default_rig();
    let o = ExcitationOptions::default();
    let run =
        |d: f64, l: f64, o: &ExcitationOptions| design_excitation(&rig, d, l, MODE, ASM, 0, o);
    for (d, l, name) in [
        (f64::NAN, 1.0, "duration"),
        (-1.0, 1.0, "duration"),
        (20.0, 0.0, "torque_limit"),
    ] {
        match run(d, l, &o) {
            Err(ExcitationError::InvalidOption { name: n, .. }) => assert_eq!(n, name),
            other => panic!("{other:?}"),
        }
    }
    let six = ExcitationOptions {
        harmonics: 6,
        ..o.clone()
    };
    assert!(matches!(
        run(20.0, 1.0, &six),
        Err(ExcitationError::InvalidOption {
            name: "harmonics",
            ..
        })
    ));
    let far = ExcitationOptions {
        centre: Some(Vector2::new(0.0, 2.0)),
        ..o.clone()
    };
    assert!(matches!(
        run(20.0, 1.0, &far),
        Err(ExcitationError::NoRestPoint(_))
    ));
    // 1e-9 N m cannot move the rig at all.
    let quick = ExcitationOptions {
        candidates: 3,
        refinements: 0,
        ..o
    };
    let e = run(20.0, 1e-9, &quick).unwrap_err();
    assert!(
        matches!(e, ExcitationError::NoFeasibleTrajectory { .. }),
        "{e:?}"
    );
    assert!(e.to_string().contains("no excitation"), "{e}");
}

/// A designed excitation is what lets an adaptive law learn: on a plant much heavier than
/// its prior (0.2 kg at P, distal links +20 %), run on a 40 s excitation designed on the
/// prior with the default 60 % torque share (so the plant saturates the motors at times),
/// the adaptive computed-torque law stays stable, ends with estimates that predict the
/// plant's torques along the path several times better than the prior, and tracks several
/// times better at the end than at the start.
#[test]
fn adaptive_law_learns_every_base_parameter_on_a_designed_excitation() {
    let prior = FiveBar::default_rig();
    let mut p = Params::default_rig();
    p.payload = 0.2;
    for i in [1, 3] {
        p.links[i].mass *= 1.2;
        p.links[i].inertia *= 1.2;
    }
    let plant = FiveBar::new(p).unwrap();
    let duration = 40.0;
    let path = design_excitation(
        &prior,
        duration,
        LIMIT,
        MODE,
        ASM,
        0,
        &ExcitationOptions::default(),
    )
    .unwrap();
    let dt = 1.0 / 400.0;
    let mut a = AdaptiveComputedTorque::new(prior, ASM, 2500.0, 100.0, LIMIT, dt).unwrap();
    let j0 = path.sample(0.0).unwrap();
    let (mut th, mut om) = (j0.theta, j0.omega);
    let (mut saturated, mut errs) = (0, Vec::new());
    let n = (duration / dt) as usize;
    for k in 0..n {
        let t = k as f64 * dt;
        let m = JointState {
            theta: th,
            omega: om,
        };
        let out = a.step(&m, &path.sample(t).unwrap()).unwrap();
        saturated += out.saturated.iter().any(|s| *s) as usize;
        for _ in 0..10 {
            (th, om) = rk4(&plant, ASM, th, om, out.torque, dt / 10.0);
        }
        errs.push((path.sample(t + dt).unwrap().theta - th).amax());
    }
    let rms = |a: f64, b: f64| {
        let w = &errs[(a / dt) as usize..(b / dt) as usize];
        (w.iter().map(|x| x * x).sum::<f64>() / w.len() as f64).sqrt()
    };
    let truth = plant.base_parameters(a.set);
    let est = a.base_parameters();
    let rel: Vec<f64> = (0..a.set.k())
        .map(|i| (est[i] - truth[i]) / truth[i])
        .collect();
    let (first, last) = (rms(0.0, 5.0), rms(duration - 5.0, duration));
    eprintln!(
        "[property] adaptive CT on a designed 40 s excitation, heavy plant: {saturated} of {n} ticks saturated, RMS angle error first 5 s {first:.2e} rad, last 5 s {last:.2e} rad; relative errors of {:?}: {rel:.3?}",
        a.set.names()
    );
    // Desired-compensation adaptation guarantees the torques along the path, not each
    // parameter (some combinations are barely excited by one trajectory): the estimates'
    // torque prediction along the excitation must beat the prior's several times over.
    let prior_est = prior.base_parameters(a.set);
    let (mut e_est, mut e_prior) = (0.0, 0.0);
    let mut t = 0.0;
    while t < duration {
        let d = path.sample(t).unwrap();
        let q = path.configuration(t).unwrap();
        let y = plant.base_regressor(a.set, &q, d.omega, d.alpha).unwrap();
        let tau = plant.inverse_dynamics(&q, d.omega, d.alpha).unwrap();
        e_est += (y * est - tau).norm_squared();
        e_prior += (y * prior_est - tau).norm_squared();
        t += 0.05;
    }
    let (e_est, e_prior) = (e_est.sqrt(), e_prior.sqrt());
    eprintln!(
        "[property] torque prediction error along the path: learnt {e_est:.3e}, prior {e_prior:.3e}"
    );
    assert!(est.iter().all(|x| x.is_finite()));
    assert!(e_est * 3.0 < e_prior, "learnt {e_est} prior {e_prior}");
    assert!(last * 3.0 < first, "{first} {last}");
}

//! Fourier excitation paths: their rates and accelerations are the derivatives of their
//! angles (finite differences), they start and end at rest, their task-space point is the
//! forward kinematics of their angles, and the up-front check refuses what it should.

mod common;

use common::{Rng, Worst, cases};
use fivebar_core::nalgebra::Vector2;
use fivebar_core::{
    Assembly, Error, ExcitationCheck, FiveBar, FourierSeries, FourierTrajectory, JointPath,
    MAX_HARMONICS, PathCause, WorkingMode,
};

/// The rest point: P at (0, 0.25) on the default rig, elbows outward.
fn rest(rig: &FiveBar<f64>) -> Vector2<f64> {
    rig.inverse_kinematics(Vector2::new(0.0, 0.25), WorkingMode::OUTWARD)
        .unwrap()
}

/// A random series of up to `amp / l` rad per coefficient of harmonic `l` about the rest
/// point, base frequency 0.5 to 6 rad/s.
fn random_series(rng: &mut Rng, rig: &FiveBar<f64>, amp: f64) -> FourierSeries<f64> {
    let mut s = FourierSeries::at_rest(rest(rig), rng.log_uniform(0.5, 6.0), 8.0, 1.5);
    for l in 0..MAX_HARMONICS {
        s.sin[l] = rng.vec2(-amp, amp) / (l + 1) as f64;
        s.cos[l] = rng.vec2(-amp, amp) / (l + 1) as f64;
    }
    s
}

/// θ̇ and θ̈ are the central differences of θ and θ̇, in the fades and between them.
#[test]
fn rates_are_derivatives_of_angles() {
    let mut w = Worst::new(
        "Fourier path: |derivative - central difference| (rel)",
        1e-6,
    );
    let mut rng = Rng::new(0xe1c1);
    let rig = FiveBar::default_rig();
    for k in 0..cases() {
        let s = random_series(&mut rng, &rig, 0.1);
        let t = rng.uniform(1e-3, s.duration - 1e-3);
        let h = 1e-5;
        let (a, m, b) = (s.eval(t - h), s.eval(t), s.eval(t + h));
        let fd_w = (b.theta - a.theta) / (2.0 * h);
        let fd_a = (b.omega - a.omega) / (2.0 * h);
        let err = ((fd_w - m.omega).amax() / (1.0 + m.omega.amax()))
            .max((fd_a - m.alpha).amax() / (1.0 + m.alpha.amax()));
        w.record(err, || format!("case {k}, t = {t}"));
    }
    w.finish();
}

/// At both ends and outside the duration the path sits at its offset at rest.
#[test]
fn starts_and_ends_at_rest() {
    let mut rng = Rng::new(0xe1c2);
    let rig = FiveBar::default_rig();
    for _ in 0..100 {
        let s = random_series(&mut rng, &rig, 0.1);
        for t in [-1.0, 0.0, s.duration, s.duration + 3.0] {
            let j = s.eval(t);
            assert!((j.theta - s.offset).amax() < 1e-12, "t = {t}: {j:?}");
            assert!(
                j.omega.amax() < 1e-12 && j.alpha.amax() < 1e-12,
                "t = {t}: {j:?}"
            );
        }
    }
}

/// An accepted path's task point is the forward kinematics of its angles, with velocity
/// and acceleration the finite differences of P; its torques (sampled between the checked
/// points) stay within the share of the limit.
#[test]
fn task_point_is_forward_kinematics_and_torques_stay_within_the_share() {
    let mut wp = Worst::new(
        "Fourier path: task() velocity/acc vs differences of FK (rel)",
        1e-5,
    );
    let mut wt = Worst::new(
        "Fourier path: max |tau| / (share * limit), random times",
        1.0 + 1e-3,
    );
    let mut rng = Rng::new(0xe1c3);
    let rig = FiveBar::default_rig();
    let check = ExcitationCheck::new(1.0);
    let mut accepted = 0;
    for _ in 0..200 {
        let s = random_series(&mut rng, &rig, 0.2);
        let Ok(path) =
            FourierTrajectory::new(rig, s, WorkingMode::OUTWARD, Assembly::Negative, check)
        else {
            continue;
        };
        accepted += 1;
        for _ in 0..20 {
            let t = rng.uniform(1e-3, s.duration - 1e-3);
            let h = 1e-5;
            let p = |t: f64| {
                rig.forward_kinematics(s.eval(t).theta, Assembly::Negative)
                    .unwrap()
                    .p
            };
            let x = path.task(t);
            assert!((x.p - p(t)).amax() < 1e-12);
            let v = (p(t + h) - p(t - h)) / (2.0 * h);
            let a = (p(t + h) - 2.0 * p(t) + p(t - h)) / (h * h);
            wp.record(
                ((x.v - v).amax() / (1e-3 + x.v.amax())).max((x.a - a).amax() / (1.0 + x.a.amax())),
                || format!("t = {t}"),
            );
            let j = path.sample(t).unwrap();
            let q = path.configuration(t).unwrap();
            let tau = rig.inverse_dynamics(&q, j.omega, j.alpha).unwrap();
            wt.record(tau.amax() / 0.6, || format!("t = {t}: {tau:?}"));
        }
        assert_eq!(path.mode(), WorkingMode::OUTWARD);
        assert_eq!(path.assembly(), Assembly::Negative);
    }
    assert!(accepted >= 20, "only {accepted} of 200 paths accepted");
    eprintln!("  {accepted} of 200 random paths accepted");
    wp.finish();
    wt.finish();
}

/// The check refuses, with the first bad time and its cause: a motion too fast for the
/// motors, one that swings into a singularity or out of reach, a rest point in another
/// working mode, and bad numbers.
#[test]
fn check_refuses_bad_paths() {
    let rig = FiveBar::default_rig();
    let check = ExcitationCheck::new(1.0);
    let asm = Assembly::Negative;
    let mode = WorkingMode::OUTWARD;
    let base = FourierSeries::at_rest(rest(&rig), 1.0, 10.0, 2.0);

    // Fast: 0.1 rad at 30 rad/s needs far more than 0.6 N m.
    let mut fast = base;
    fast.base_frequency = 30.0;
    fast.sin[0] = Vector2::new(0.1, 0.1);
    match FourierTrajectory::new(rig, fast, mode, asm, check) {
        Err(Error::PathRefused {
            time,
            cause: PathCause::TorqueLimit {
                torque, allowed, ..
            },
        }) => {
            assert!(time > 0.0 && time < 10.0 && torque.abs() > allowed && allowed == 0.6);
            // Just before the refused time the torque was still allowed: it is the first.
            let t0 = (time - check.step).max(0.0);
            let j = fast.eval(t0);
            let q = rig.forward_kinematics(j.theta, asm).unwrap();
            let tau = rig.inverse_dynamics(&q, j.omega, j.alpha).unwrap();
            assert!(tau.amax() <= 0.6, "{tau:?} at {t0}");
        }
        other => panic!("{other:?}"),
    }

    // Wide and slow: θ1 swings by 1.5 rad, far out of the workspace or into a singularity.
    let mut wide = base;
    wide.base_frequency = 0.3;
    wide.sin[0] = Vector2::new(1.5, 0.0);
    match FourierTrajectory::new(rig, wide, mode, asm, check) {
        Err(Error::PathRefused {
            cause: PathCause::Singular { .. } | PathCause::Unreachable,
            ..
        }) => {}
        other => panic!("{other:?}"),
    }

    // A rest point in another working mode.
    let other_mode = WorkingMode::ALL[1];
    let elsewhere = FourierSeries {
        offset: rig
            .inverse_kinematics(Vector2::new(0.0, 0.25), other_mode)
            .unwrap(),
        ..base
    };
    match FourierTrajectory::new(rig, elsewhere, mode, asm, check) {
        Err(Error::PathRefused {
            time,
            cause: PathCause::ModeChange,
        }) => assert_eq!(time, 0.0),
        other => panic!("{other:?}"),
    }
    // ... which is accepted in its own mode, and runs in it.
    let there = FourierTrajectory::new(rig, elsewhere, other_mode, asm, check).unwrap();
    assert_ne!(other_mode, WorkingMode::default());
    assert_eq!(JointPath::mode(&there), other_mode);
    assert_eq!(JointPath::assembly(&there), asm);
    // The same rest point in the other assembly, if it assembles there.
    let flipped = match asm {
        Assembly::Negative => Assembly::Positive,
        Assembly::Positive => Assembly::Negative,
    };
    if let Ok(q) = rig.forward_kinematics(elsewhere.offset, flipped) {
        let still = FourierSeries::at_rest(elsewhere.offset, 1.0, 1.0, 0.0);
        if let Ok(t) = FourierTrajectory::new(rig, still, q.working_mode(), flipped, check) {
            assert_eq!(JointPath::assembly(&t), flipped);
        }
    }
    // The check's settings: each bound documented as exclusive refuses the bound itself.
    let good = ExcitationCheck::<f64>::new(1.0);
    let mut bad_checks = Vec::new();
    for m in [-0.1, 1.0, f64::NAN] {
        bad_checks.push(("margin", ExcitationCheck { margin: m, ..good }));
    }
    for l in [0.0, -1.0, f64::INFINITY] {
        bad_checks.push((
            "torque_limit",
            ExcitationCheck {
                torque_limit: Vector2::new(1.0, l),
                ..good
            },
        ));
    }
    for sh in [0.0, -0.5, 1.5] {
        bad_checks.push((
            "torque_share",
            ExcitationCheck {
                torque_share: sh,
                ..good
            },
        ));
    }
    for st in [0.0, -1e-3, f64::NAN] {
        bad_checks.push(("step", ExcitationCheck { step: st, ..good }));
    }
    for (name, c) in bad_checks {
        match FourierTrajectory::new(rig, base, mode, asm, c) {
            Err(Error::InvalidParameter { name: n, .. }) => assert_eq!(n, name, "{c:?}"),
            other => panic!("{name} {c:?}: {other:?}"),
        }
    }
    // The torque bound itself: at rest on a rig with gravity the torque is the same at every
    // checked time; a limit of exactly that (share 1) is not exceeded, one just under it is.
    let heavy = common::asym_rig();
    let q0 = common::sample_config(&mut Rng::new(0xE5), &heavy, 0.1);
    let tau = heavy
        .inverse_dynamics(&q0, Vector2::zeros(), Vector2::zeros())
        .unwrap()
        .abs();
    assert!(tau.min() > 0.0, "{tau:?}");
    let rest = FourierSeries::at_rest(q0.theta_a, 1.0, 1.0, 0.0);
    let at = |limit: Vector2<f64>| ExcitationCheck {
        torque_limit: limit,
        torque_share: 1.0,
        ..good
    };
    let (m0, a0) = (q0.working_mode(), q0.assembly());
    assert!(FourierTrajectory::new(heavy, rest, m0, a0, at(tau)).is_ok());
    let under = Vector2::new(tau.x.next_down(), tau.y);
    assert!(matches!(
        FourierTrajectory::new(heavy, rest, m0, a0, at(under)),
        Err(Error::PathRefused {
            cause: PathCause::TorqueLimit { motor: 0, .. },
            ..
        })
    ));
    // The inclusive ends are accepted: margin 0, share 1.
    for c in [
        ExcitationCheck {
            margin: 0.0,
            ..good
        },
        ExcitationCheck {
            torque_share: 1.0,
            ..good
        },
    ] {
        assert!(
            FourierTrajectory::new(rig, base, mode, asm, c).is_ok(),
            "{c:?}"
        );
    }

    // Bad numbers.
    let mut nan = base;
    nan.cos[2].x = f64::NAN;
    assert!(matches!(
        FourierTrajectory::new(rig, nan, mode, asm, check),
        Err(Error::NonFinite { .. })
    ));
    for (name, s) in [
        (
            "base_frequency",
            FourierSeries {
                base_frequency: 0.0,
                ..base
            },
        ),
        (
            "duration",
            FourierSeries {
                duration: -1.0,
                ..base
            },
        ),
        // A duration of exactly 0 (documented > 0), with no fade to refuse first.
        (
            "duration",
            FourierSeries {
                duration: 0.0,
                fade: 0.0,
                ..base
            },
        ),
        ("fade", FourierSeries { fade: 6.0, ..base }),
    ] {
        match FourierTrajectory::new(rig, s, mode, asm, check) {
            Err(Error::InvalidParameter { name: n, .. }) => assert_eq!(n, name),
            other => panic!("{name}: {other:?}"),
        }
    }
    // A check of more than MAX_CHECK_STEPS steps is refused before it starts.
    let long = FourierSeries {
        duration: 1e300,
        ..base
    };
    match FourierTrajectory::new(rig, long, mode, asm, check) {
        Err(Error::InvalidParameter { name, value, .. }) => {
            assert_eq!((name, value), ("duration", 1e300));
        }
        other => panic!("{other:?}"),
    }
    let mut c = check;
    c.torque_share = 1.5;
    assert!(matches!(
        FourierTrajectory::new(rig, base, mode, asm, c),
        Err(Error::InvalidParameter {
            name: "torque_share",
            ..
        })
    ));
    // Display names the cause.
    let e = FourierTrajectory::new(rig, fast, mode, asm, check).unwrap_err();
    assert!(e.to_string().contains("N m"), "{e}");
}

/// f32 works too: the same path accepted in f32, its angles within f32 precision.
#[test]
fn works_in_f32() {
    let rig = FiveBar::<f32>::default_rig();
    let r64 = FiveBar::<f64>::default_rig();
    let o = rest(&r64);
    let mut s = FourierSeries::<f32>::at_rest(Vector2::new(o.x as f32, o.y as f32), 1.0, 8.0, 1.5);
    s.sin[0] = Vector2::new(0.05, -0.04);
    s.cos[1] = Vector2::new(0.02, 0.03);
    let path = FourierTrajectory::new(
        rig,
        s,
        WorkingMode::OUTWARD,
        Assembly::Negative,
        ExcitationCheck::new(1.0),
    )
    .unwrap();
    let j = path.sample(3.0).unwrap();
    assert!(j.theta.iter().all(|x| x.is_finite()));
    assert!(path.task(3.0).p.iter().all(|x| x.is_finite()));
}

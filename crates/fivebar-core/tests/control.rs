//! Controllers: PD and computed torque stay finite and within their limits on any input,
//! compute their laws exactly where they can, degrade near singularities, and computed
//! torque with an exact model tracks the paper's circle on the core's own dynamics.

mod common;

use std::f64::consts::PI;

use common::{
    MIN_MEASURE, Rng, Worst, cases, check_output, rk4, sample_config, sample_near, wild_angles,
    wild2,
};
use fivebar_core::nalgebra::Vector2;
use fivebar_core::{
    Assembly, Circle, ComputedTorque, Controller, Encoder, Error, FiveBar, JointPoint, JointState,
    JointTrajectory, Pd, SingularityKind, TaskTrajectory, TrackingObserver, WorkingMode,
    wrap_angle,
};

/// Over random, near-singular and wild inputs neither controller returns NaN or a torque
/// beyond its limit, and neither fails on finite input.
#[test]
fn controllers_never_return_nan_or_exceed_the_limit() {
    let mut wp = Worst::new("Pd: max |torque| / limit over wild inputs", 1.0);
    let mut wc = Worst::new("ComputedTorque: max |torque| / limit over wild inputs", 1.0);
    let mut rng = Rng::new(61);
    let (mut degraded, mut steps) = (0, 0);
    for (name, rig) in common::rigs() {
        for _ in 0..cases() {
            let limit = Vector2::new(rng.log_uniform(0.05, 20.0), rng.log_uniform(0.05, 20.0));
            let gain = |rng: &mut Rng, lo: f64, hi: f64| {
                Vector2::new(rng.log_uniform(lo, hi), rng.log_uniform(lo, hi))
            };
            let mut pd = Pd::with_gains(
                gain(&mut rng, 1.0, 1e4),
                gain(&mut rng, 0.01, 1e2),
                gain(&mut rng, 1e-3, 1e3),
                limit,
                rng.log_uniform(1e-4, 1e-1),
            )
            .unwrap();
            let asm = rng.assembly();
            let mut ct = ComputedTorque::with_gains(
                rig,
                asm,
                gain(&mut rng, 1.0, 1e5),
                gain(&mut rng, 0.1, 1e3),
                limit,
            )
            .unwrap();
            // A few steps each, so that PD's integrator sees a history.
            for _ in 0..3 {
                let m = JointState {
                    theta: wild_angles(&mut rng, &rig),
                    omega: wild2(&mut rng, 10.0),
                };
                let d = JointPoint {
                    theta: wild_angles(&mut rng, &rig),
                    omega: wild2(&mut rng, 10.0),
                    alpha: wild2(&mut rng, 200.0),
                };
                let ctx = || format!("{name} measured {m:?} desired {d:?}");
                // Angles past the wrap limit mean nothing (their sine, cosine and wrapped
                // difference are rounding): both laws refuse them.
                let limit_angle = fivebar_core::wrap_limit::<f64>();
                if m.theta.amax() > limit_angle || d.theta.amax() > limit_angle {
                    for r in [pd.step(&m, &d), ct.step(&m, &d)] {
                        assert!(
                            matches!(r, Err(Error::InvalidParameter { .. })),
                            "{}",
                            ctx()
                        );
                    }
                    continue;
                }
                let out = pd.step(&m, &d).unwrap();
                assert!(!out.degraded);
                wp.record(check_output(&out, limit), ctx);
                let out = ct.step(&m, &d).unwrap();
                degraded += usize::from(out.degraded);
                steps += 1;
                wc.record(check_output(&out, limit), ctx);
            }
        }
    }
    eprintln!("  computed torque degraded in {degraded} of {steps} steps");
    assert!(degraded > 0);
    wp.finish();
    wc.finish();
}

/// Non-finite measurements or desired points are errors, for both controllers.
#[test]
fn controllers_refuse_non_finite_input() {
    let rig = FiveBar::default_rig();
    let mut pd = Pd::new(150.0, 1.5, 1.0, 1.0 / 400.0).unwrap();
    let mut ct = ComputedTorque::new(rig, Assembly::Negative, 50.0, 1.0, 1.0).unwrap();
    let q = rig
        .ik_configuration(Vector2::new(0.0, 0.25), WorkingMode::OUTWARD)
        .unwrap();
    let ok_m = JointState {
        theta: q.theta_a(),
        omega: Vector2::zeros(),
    };
    let ok_d = JointPoint {
        theta: q.theta_a(),
        omega: Vector2::zeros(),
        alpha: Vector2::zeros(),
    };
    let mut n = 0;
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        for field in 0..5 {
            for comp in 0..2 {
                let (mut m, mut d) = (ok_m, ok_d);
                let slot = match field {
                    0 => &mut m.theta,
                    1 => &mut m.omega,
                    2 => &mut d.theta,
                    3 => &mut d.omega,
                    _ => &mut d.alpha,
                };
                slot[comp] = bad;
                assert!(matches!(pd.step(&m, &d), Err(Error::NonFinite { .. })));
                assert!(matches!(ct.step(&m, &d), Err(Error::NonFinite { .. })));
                n += 1;
            }
        }
    }
    eprintln!("  {n} non-finite inputs refused by each controller");
    // Bad gains, limits and periods are parameter errors.
    let v = |x: f64| Vector2::new(1.0, x);
    for bad in [-1.0, f64::NAN, f64::INFINITY] {
        let one = v(1.0);
        assert!(matches!(
            Pd::with_gains(v(bad), one, one, one, 0.01),
            Err(Error::InvalidParameter { name: "kp", .. })
        ));
        assert!(matches!(
            Pd::with_gains(one, v(bad), one, one, 0.01),
            Err(Error::InvalidParameter { name: "kd", .. })
        ));
        assert!(matches!(
            Pd::with_gains(one, one, v(bad), one, 0.01),
            Err(Error::InvalidParameter { name: "ki", .. })
        ));
        assert!(matches!(
            Pd::with_gains(one, one, one, v(bad), 0.01),
            Err(Error::InvalidParameter {
                name: "torque_limit",
                ..
            })
        ));
        assert!(matches!(
            Pd::with_gains(one, one, one, one, bad),
            Err(Error::InvalidParameter { name: "dt", .. })
        ));
        assert!(matches!(
            ComputedTorque::with_gains(rig, Assembly::Negative, v(bad), one, one),
            Err(Error::InvalidParameter { name: "kp", .. })
        ));
        assert!(matches!(
            ComputedTorque::with_gains(rig, Assembly::Negative, one, v(bad), one),
            Err(Error::InvalidParameter { name: "kd", .. })
        ));
        assert!(matches!(
            ComputedTorque::with_gains(rig, Assembly::Negative, one, one, v(bad)),
            Err(Error::InvalidParameter {
                name: "torque_limit",
                ..
            })
        ));
    }
    assert!(matches!(
        Pd::new(1.0, 1.0, 0.0, 0.01),
        Err(Error::InvalidParameter {
            name: "torque_limit",
            ..
        })
    ));
    assert!(matches!(
        Pd::new(1.0, 1.0, 1.0, 0.0),
        Err(Error::InvalidParameter { name: "dt", .. })
    ));
}

/// Unsaturated PD is exactly Kp e + Kd ė + Ki ∫e with the angle error wrapped, and its
/// integrator holds while a motor saturates.
#[test]
fn pd_computes_its_law() {
    let mut w = Worst::new("Pd torque vs Kp e + Kd de + Ki sum(e dt), abs N m", 1e-12);
    let mut rng = Rng::new(62);
    for _ in 0..cases() {
        let (kp, kd, ki) = (
            rng.vec2(0.0, 200.0),
            rng.vec2(0.0, 5.0),
            rng.vec2(0.0, 50.0),
        );
        let dt = 1.0 / 400.0;
        let limit = Vector2::repeat(1e6);
        let mut pd = Pd::with_gains(kp, kd, ki, limit, dt).unwrap();
        let mut integral = Vector2::zeros();
        let mut worst = 0.0_f64;
        for _ in 0..4 {
            // Angles either side of ±π: the error is the short way round.
            let th = rng.vec2(-PI, PI);
            let e = rng.vec2(-0.5, 0.5);
            let d = JointPoint {
                theta: th + e,
                omega: rng.vec2(-5.0, 5.0),
                alpha: rng.vec2(-50.0, 50.0),
            };
            let m = JointState {
                theta: th.map(|x| x + 2.0 * PI * (rng.below(5) as f64 - 2.0)),
                omega: rng.vec2(-5.0, 5.0),
            };
            let out = pd.step(&m, &d).unwrap();
            let want = kp.component_mul(&e)
                + kd.component_mul(&(d.omega - m.omega))
                + ki.component_mul(&integral);
            integral += e * dt;
            worst = worst.max((out.torque - want).amax());
        }
        pd.reset();
        let m = JointState {
            theta: Vector2::zeros(),
            omega: Vector2::zeros(),
        };
        let d = JointPoint {
            theta: Vector2::repeat(0.1),
            omega: Vector2::zeros(),
            alpha: Vector2::zeros(),
        };
        let out = pd.step(&m, &d).unwrap();
        worst = worst.max((out.torque - kp * 0.1).amax());
        w.record(worst, || format!("kp {kp:?} kd {kd:?} ki {ki:?}"));
    }
    // The integrator does not wind up while saturated.
    let mut pd = Pd::with_gains(
        Vector2::repeat(100.0),
        Vector2::zeros(),
        Vector2::repeat(10.0),
        Vector2::repeat(1.0),
        0.01,
    )
    .unwrap();
    let m = JointState {
        theta: Vector2::zeros(),
        omega: Vector2::zeros(),
    };
    let far = JointPoint {
        theta: Vector2::repeat(0.5),
        omega: Vector2::zeros(),
        alpha: Vector2::zeros(),
    };
    for _ in 0..100 {
        assert!(pd.step(&m, &far).unwrap().saturated[0]);
    }
    let near = JointPoint {
        theta: Vector2::repeat(0.001),
        ..far
    };
    let out = pd.step(&m, &near).unwrap();
    assert!((out.torque.x - 0.1_f64).abs() < 1e-12, "wound up: {out:?}");
    w.finish();
}

/// Away from singularities, computed torque is the inverse dynamics of the outer-loop
/// acceleration at the measured state, not degraded.
#[test]
fn computed_torque_is_the_inverse_dynamics_of_the_outer_loop() {
    let mut w = Worst::new("ComputedTorque vs inverse_dynamics(u), relative", 1e-13);
    let mut rng = Rng::new(63);
    for (name, rig) in common::rigs() {
        let limit = Vector2::repeat(1e9);
        for _ in 0..cases() {
            let (kp, kd) = (rng.vec2(0.0, 1e4), rng.vec2(0.0, 200.0));
            let q = sample_config(&mut rng, &rig, MIN_MEASURE);
            let mut ct = ComputedTorque::with_gains(rig, q.assembly(), kp, kd, limit).unwrap();
            let m = JointState {
                theta: q.theta_a(),
                omega: rng.vec2(-5.0, 5.0),
            };
            let d = JointPoint {
                theta: q.theta_a() + rng.vec2(-0.1, 0.1),
                omega: rng.vec2(-5.0, 5.0),
                alpha: rng.vec2(-100.0, 100.0),
            };
            let out = ct.step(&m, &d).unwrap();
            assert!(
                !out.degraded,
                "{name}: degraded at measure {:?}",
                q.singularity()
            );
            let e = Vector2::new(
                wrap_angle(d.theta.x - m.theta.x),
                wrap_angle(d.theta.y - m.theta.y),
            );
            let u = d.alpha + kd.component_mul(&(d.omega - m.omega)) + kp.component_mul(&e);
            let want = rig.inverse_dynamics(&q, m.omega, u).unwrap();
            w.record((out.demanded - want).amax() / (1.0 + want.amax()), || {
                format!("{name} q = {:?}", q.theta_a())
            });
        }
    }
    w.finish();
}

/// Near a singularity (measure below the controller's guard of 0.02) computed torque
/// reports degraded, stays finite and within limits, and uses the model at the desired
/// configuration when that one is clear.
#[test]
fn computed_torque_degrades_near_a_singularity() {
    let mut w = Worst::new(
        "degraded ComputedTorque vs model at desired, relative",
        1e-12,
    );
    let mut rng = Rng::new(64);
    let kinds = [
        SingularityKind::TypeII,
        SingularityKind::TypeIRight,
        SingularityKind::TypeILeft,
    ];
    let mut fallback = 0;
    for (name, rig) in common::rigs() {
        for _ in 0..cases() / 2 {
            let kind = kinds[rng.below(3)];
            let qm = sample_near(&mut rng, &rig, kind, 1e-6, 0.02);
            let asm = qm.assembly();
            let mut ct = ComputedTorque::new(rig, asm, 50.0, 1.0, 1.0).unwrap();
            let m = JointState {
                theta: qm.theta_a(),
                omega: rng.vec2(-3.0, 3.0),
            };
            // A clear desired configuration in the same assembly mode, or a singular one.
            let clear = rng.coin();
            let qd = loop {
                let q = if clear {
                    sample_config(&mut rng, &rig, MIN_MEASURE)
                } else {
                    let k = kinds[rng.below(3)];
                    sample_near(&mut rng, &rig, k, 0.0, 0.02)
                };
                if q.assembly() == asm {
                    break q;
                }
            };
            let d = JointPoint {
                theta: qd.theta_a(),
                omega: rng.vec2(-3.0, 3.0),
                alpha: rng.vec2(-50.0, 50.0),
            };
            let out = ct.step(&m, &d).unwrap();
            assert!(
                out.degraded,
                "{name}: not degraded at {:?}",
                qm.singularity()
            );
            assert!(out.torque.iter().all(|t| t.is_finite() && t.abs() <= 1.0));
            assert!(out.demanded.iter().all(|t| t.is_finite()));
            if clear {
                let e = Vector2::new(
                    wrap_angle(d.theta.x - m.theta.x),
                    wrap_angle(d.theta.y - m.theta.y),
                );
                let u = d.alpha + (d.omega - m.omega) * 100.0 + e * 2500.0;
                let want = rig.inverse_dynamics(&qd, d.omega, u).unwrap();
                w.record((out.demanded - want).amax() / (1.0 + want.amax()), || {
                    format!("{name} {kind:?}")
                });
            } else {
                fallback += 1;
                w.count();
            }
        }
    }
    // Angles for which the chains do not meet: degraded, finite.
    let rig = FiveBar::default_rig();
    let mut ct = ComputedTorque::new(rig, Assembly::Negative, 50.0, 1.0, 1.0).unwrap();
    let apart = Vector2::new(0.0, PI);
    assert!(matches!(
        rig.forward_kinematics(apart, Assembly::Negative),
        Err(Error::Unreachable)
    ));
    let out = ct
        .step(
            &JointState {
                theta: apart,
                omega: Vector2::zeros(),
            },
            &JointPoint {
                theta: apart,
                omega: Vector2::zeros(),
                alpha: Vector2::zeros(),
            },
        )
        .unwrap();
    assert!(out.degraded && out.torque.iter().all(|t| t.is_finite() && t.abs() <= 1.0));
    eprintln!("  {fallback} degraded cases had a singular desired configuration too");
    w.finish();
}

/// Closed loop at 400 Hz with zero-order hold on the core's own dynamics (RK4, 4 substeps
/// per tick): the tracking error of P over the paper circle, RMS and max in m, and the
/// peak torque. `sensed` quantizes the angles with a 32,000-count encoder and estimates
/// the state with a 50 Hz tracking observer.
fn track_paper_circle(rig: FiveBar<f64>, sensed: bool, limit: f64) -> (f64, f64, f64) {
    let dt = 1.0 / 400.0;
    let circle = Circle::paper(2.0);
    let traj = JointTrajectory::new(rig, circle, WorkingMode::OUTWARD, 0.05, 1e-3).unwrap();
    let asm = traj.assembly();
    let mut ct = ComputedTorque::new(rig, asm, 50.0, 1.0, limit).unwrap();
    let enc = Encoder::default();
    let mut obs = TrackingObserver::new(dt, 50.0).unwrap();
    let start = traj.sample(0.0).unwrap();
    let (mut th, mut om) = (start.theta, start.omega);
    obs.reset_to(th, om).unwrap();
    let (mut sum2, mut max, mut peak) = (0.0_f64, 0.0_f64, 0.0_f64);
    let n = (circle.duration / dt).round() as usize;
    for k in 0..n {
        let t = k as f64 * dt;
        let m = if sensed {
            let counts = th.map(|a| enc.counts(a).unwrap());
            obs.update(counts.map(|c| enc.angle::<f64>(c))).unwrap()
        } else {
            JointState {
                theta: th,
                omega: om,
            }
        };
        let out = ct.step(&m, &traj.sample(t).unwrap()).unwrap();
        assert!(
            !out.degraded && !out.saturated[0] && !out.saturated[1],
            "t = {t}: {out:?}"
        );
        peak = peak.max(out.torque.amax());
        for _ in 0..4 {
            (th, om) = rk4(&rig, asm, th, om, out.torque, dt / 4.0);
        }
        let p = rig.forward_kinematics(th, asm).unwrap().p;
        let e = (p - circle.sample(t + dt).p).norm();
        sum2 += e * e;
        max = max.max(e);
    }
    ((sum2 / n as f64).sqrt(), max, peak)
}

/// Computed torque with an exact model tracks the paper circle on the default rig to a few
/// micrometres, within the 1 N m limit, never degraded; with encoders and the observer the
/// error stays at the ten-micrometre level.
#[test]
fn computed_torque_tracks_the_paper_circle() {
    let report = |what: &str, (rms, max, peak): (f64, f64, f64), tol_rms: f64, tol_max: f64| {
        eprintln!(
            "[property] CT on paper circle, {what}: 800 steps, RMS {:.2} um, max {:.2} um (tol {:.0} um RMS, {:.0} um max), peak torque {peak:.3} N m",
            rms * 1e6,
            max * 1e6,
            tol_rms * 1e6,
            tol_max * 1e6
        );
        assert!(
            rms < tol_rms && max < tol_max,
            "{what}: RMS {rms}, max {max}"
        );
        peak
    };
    let rig = FiveBar::default_rig();
    let peak = report(
        "default rig, exact state",
        track_paper_circle(rig, false, 1.0),
        10e-6,
        20e-6,
    );
    assert!(peak < 1.0);
    let peak = report(
        "default rig, encoder + observer",
        track_paper_circle(rig, true, 1.0),
        20e-6,
        60e-6,
    );
    assert!(peak < 1.0);
    // Gravity, payload, friction and rotors all in the model and the plant.
    report(
        "asymmetric rig, exact state",
        track_paper_circle(common::asym_rig(), false, 10.0),
        20e-6,
        40e-6,
    );
}

/// A demand exactly at the limit is delivered as asked and not flagged: saturation means
/// clamped (a demand past the limit), on either side and either motor.
#[test]
fn a_demand_at_the_limit_is_not_saturated() {
    // Kp = 1, no damping: the torque is the angle error itself, exactly.
    let mut pd = Pd::new(1.0, 0.0, 0.5, 1.0 / 400.0).unwrap();
    let at = |e: Vector2<f64>| JointPoint {
        theta: e,
        omega: Vector2::zeros(),
        alpha: Vector2::zeros(),
    };
    let rest = JointState {
        theta: Vector2::zeros(),
        omega: Vector2::zeros(),
    };
    for e in [Vector2::new(0.5, -0.5), Vector2::new(-0.5, 0.5)] {
        let out = pd.step(&rest, &at(e)).unwrap();
        assert_eq!(out.torque, e);
        assert_eq!(out.saturated, [false, false], "{out:?}");
    }
    let past = pd
        .step(&rest, &at(Vector2::new(0.5 + 1e-12, -0.5 - 1e-12)))
        .unwrap();
    assert_eq!(past.torque, Vector2::new(0.5, -0.5));
    assert_eq!(past.saturated, [true, true]);
}

#[test]
fn computed_torque_refuses_negative_loop_settings_and_guards_outside_zero_to_one() {
    let rig = FiveBar::default_rig();
    let asm = Assembly::default();
    let name = |r: Result<ComputedTorque<f64>, Error>| match r {
        Err(Error::InvalidParameter { name, .. }) => name,
        other => panic!("expected InvalidParameter, got {other:?}"),
    };
    // A negative wn with a negative damping makes Kp = 2500 and Kd = 100, gains that look
    // valid: the settings themselves are refused.
    assert_eq!(
        name(ComputedTorque::new(rig, asm, -50.0, -1.0, 1.0)),
        "natural_frequency"
    );
    assert_eq!(
        name(ComputedTorque::new(rig, asm, 50.0, f64::NAN, 1.0)),
        "damping"
    );
    let ct = ComputedTorque::new(rig, asm, 50.0, 1.0, 1.0).unwrap();
    assert_eq!(
        (ct.kp, ct.kd),
        (Vector2::repeat(2500.0), Vector2::repeat(100.0))
    );
    for g in [-1e-3, 1.0, f64::NAN] {
        assert_eq!(name(ct.with_guard(g)), "guard", "guard {g}");
    }
    let guarded = ct.with_guard(0.1).unwrap();
    assert_eq!(guarded.guard, 0.1);
    // Nothing else changes: the guard back is the law it came from.
    assert_eq!(guarded.with_guard(ct.guard).unwrap(), ct);
}

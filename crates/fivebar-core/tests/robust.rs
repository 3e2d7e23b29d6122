//! Control that survives a wrong model: computed torque with integral action computes its
//! law and does not wind up; on a plant heavier than its model (0.2 kg at P, distal links
//! +20 %) it tracks the paper's circle better than plain computed torque; the adaptive law
//! learns the plant, keeps its estimates bounded when the motion stops exciting, and, like
//! the integral law, never returns NaN or a torque past its limit.

mod common;

use std::f64::consts::PI;

use common::{Rng, Worst, cases, check_output, rk4, sample_config, wild_angles, wild2};
use fivebar_core::nalgebra::Vector2;
use fivebar_core::{
    AdaptiveComputedTorque, Assembly, Circle, ComputedTorque, ComputedTorqueIntegral, Controller,
    Encoder, Error, FiveBar, JointPoint, JointState, JointTrajectory, Params, SingularityKind,
    TaskTrajectory, TrackingObserver, WorkingMode, wrap_angle,
};

/// The paper's control period, s.
const DT: f64 = 1.0 / 400.0;

/// The configuration with P at the paper circle's centre (0, 0.25) m, outward mode.
fn centre(rig: &FiveBar<f64>) -> fivebar_core::Configuration<f64> {
    rig.ik_configuration(Vector2::new(0.0, 0.25), WorkingMode::OUTWARD)
        .unwrap()
}

/// Motor angles with the elbows pointing apart, which do not assemble in `asm` (for
/// `margin` rad around them too), if either of the two tried does not.
fn apart(rig: &FiveBar<f64>, asm: Assembly, margin: f64) -> Option<Vector2<f64>> {
    [(0.0, PI), (PI, 0.0)]
        .map(|(a, b)| Vector2::new(a, b))
        .into_iter()
        .find(|t| {
            rig.forward_kinematics(*t, asm).is_err()
                && rig
                    .forward_kinematics(t + Vector2::repeat(margin), asm)
                    .is_err()
        })
}

/// The default rig with 0.2 kg at P and the distal links 20 % heavier (mass and inertia):
/// the plant the nominal model gets wrong.
fn heavy_plant() -> FiveBar<f64> {
    let mut p = Params::default_rig();
    p.payload = 0.2;
    for i in [1, 3] {
        p.links[i].mass *= 1.2;
        p.links[i].inertia *= 1.2;
    }
    FiveBar::new(p).unwrap()
}

/// A value from one of several regimes: ordinary, huge, tiny.
/// Substeps of the plant per control tick (RK4 at 1/4000 s).
const SUBSTEPS: usize = 10;

/// Closed loop at 400 Hz (zero-order hold) on `plant` over the paper's circle for
/// `duration` s, exact state: the tracking error of P (m) after each tick, and the peak
/// torque (N m). Every tick must be neither degraded nor saturated.
fn track(plant: &FiveBar<f64>, ctl: &mut dyn Controller<f64>, duration: f64) -> (Vec<f64>, f64) {
    let circle = Circle::paper(duration);
    let traj = JointTrajectory::new(*plant, circle, WorkingMode::OUTWARD, 0.05, 1e-3).unwrap();
    let asm = traj.assembly();
    let start = traj.sample(0.0).unwrap();
    let (mut th, mut om) = (start.theta, start.omega);
    let n = (duration / DT).round() as usize;
    let (mut errs, mut peak) = (Vec::with_capacity(n), 0.0_f64);
    for k in 0..n {
        let t = k as f64 * DT;
        let m = JointState {
            theta: th,
            omega: om,
        };
        let out = ctl.step(&m, &traj.sample(t).unwrap()).unwrap();
        assert!(
            !out.degraded && !out.saturated[0] && !out.saturated[1],
            "t = {t}: {out:?}"
        );
        peak = peak.max(out.torque.amax());
        for _ in 0..SUBSTEPS {
            (th, om) = rk4(plant, asm, th, om, out.torque, DT / SUBSTEPS as f64);
        }
        let p = plant.forward_kinematics(th, asm).unwrap().p;
        errs.push((p - circle.sample(t + DT).p).norm());
    }
    (errs, peak)
}

/// RMS of `e` over the ticks in `[t0, t1)` s.
fn rms(e: &[f64], t0: f64, t1: f64) -> f64 {
    let (a, b) = ((t0 / DT).round() as usize, (t1 / DT).round() as usize);
    let w = &e[a..b.min(e.len())];
    (w.iter().map(|x| x * x).sum::<f64>() / w.len() as f64).sqrt()
}

/// The integral law's torque is the model's inverse dynamics of
/// `u = θ̈_d + Kd ė + Kp e + Ki Σ e dt`, the sum kept here independently over the steps
/// that did not saturate.
/// `with_poles` puts the roots of `s³ + Kd s² + Kp s + Ki` (the error dynamics with an exact
/// model) where it says: at `-ωn` and at `-ζωn ± jωn√(1-ζ²)` (or `-ζωn ± ωn√(ζ²-1)`).
#[test]
fn integral_law_places_its_poles() {
    let rig = FiveBar::default_rig();
    for (wn, zeta) in [(30.0, 1.0), (90.0, 0.5), (60.0, 0.2), (40.0, 1.8)] {
        let ctl =
            ComputedTorqueIntegral::with_poles(rig, Assembly::Negative, wn, zeta, 1.0, DT).unwrap();
        let (kp, kd, ki) = (ctl.ct.kp.x, ctl.ct.kd.x, ctl.ki.x);
        assert_eq!((kp, kd, ki), (ctl.ct.kp.y, ctl.ct.kd.y, ctl.ki.y));
        // p(s) for s = a + jb, by hand: s² = (a² - b²) + j 2ab, s³ = s² s.
        let p = |a: f64, b: f64| {
            let (s2r, s2i) = (a * a - b * b, 2.0 * a * b);
            let (s3r, s3i) = (s2r * a - s2i * b, s2r * b + s2i * a);
            let re = s3r + kd * s2r + kp * a + ki;
            let im = s3i + kd * s2i + kp * b;
            (re * re + im * im).sqrt() / (wn * wn * wn)
        };
        let disc = 1.0 - zeta * zeta;
        let pair = if disc >= 0.0 {
            [
                (-zeta * wn, wn * disc.sqrt()),
                (-zeta * wn, -wn * disc.sqrt()),
            ]
        } else {
            let r = wn * (-disc).sqrt();
            [(-zeta * wn + r, 0.0), (-zeta * wn - r, 0.0)]
        };
        for (a, b) in [(-wn, 0.0)].into_iter().chain(pair) {
            assert!(
                p(a, b) < 1e-12,
                "wn {wn}, zeta {zeta}: |p({a} + {b}j)| = {}",
                p(a, b)
            );
        }
    }
    let triple = ComputedTorqueIntegral::new(rig, Assembly::Negative, 50.0, 1.0, DT).unwrap();
    let same = ComputedTorqueIntegral::with_poles(rig, Assembly::Negative, 50.0, 1.0, 1.0, DT);
    assert_eq!(Ok(triple), same);
    for zeta in [-0.1, f64::NAN, f64::INFINITY] {
        let r = ComputedTorqueIntegral::with_poles(rig, Assembly::Negative, 50.0, zeta, 1.0, DT);
        assert!(
            matches!(
                r,
                Err(Error::InvalidParameter {
                    name: "damping",
                    ..
                })
            ),
            "zeta {zeta}: {r:?}"
        );
    }
}

#[test]
fn integral_law_computes_its_formula() {
    let mut w = Worst::new("CT+I: |tau - inverse dynamics of u| (N m)", 1e-9);
    let mut rng = Rng::new(0x1a7e);
    for (name, rig) in common::rigs() {
        let asm = Assembly::Negative;
        let mut ctl = ComputedTorqueIntegral::new(rig, asm, 30.0, 1e6, DT).unwrap();
        let (kp, kd, ki) = (3.0 * 900.0, 3.0 * 30.0, 27000.0);
        assert_eq!((ctl.ct.kp.x, ctl.ct.kd.y, ctl.ki.x), (kp, kd, ki));
        // A large clamp, so that the sum here is the law's integral unclamped.
        ctl.integral_limit = Vector2::repeat(1e9);
        let mut z = Vector2::zeros();
        let mut k = 0;
        while k < cases() / 4 {
            let q = sample_config(&mut rng, &rig, 0.1);
            if q.assembly() != asm {
                continue;
            }
            k += 1;
            let m = JointState {
                theta: q.theta_a(),
                omega: rng.vec2(-3.0, 3.0),
            };
            let d = JointPoint {
                theta: q.theta_a() + rng.vec2(-0.02, 0.02),
                omega: rng.vec2(-3.0, 3.0),
                alpha: rng.vec2(-50.0, 50.0),
            };
            let e = d.theta - m.theta;
            let u = d.alpha + (d.omega - m.omega) * kd + e * kp + z * ki;
            let want = rig.inverse_dynamics(&q, m.omega, u).unwrap();
            // Angles past the wrap limit mean nothing: the law refuses them.
            let beyond = fivebar_core::wrap_limit::<f64>();
            if m.theta.amax() > beyond || d.theta.amax() > beyond {
                assert!(matches!(
                    ctl.step(&m, &d),
                    Err(fivebar_core::Error::InvalidParameter { .. })
                ));
                continue;
            }
            let out = ctl.step(&m, &d).unwrap();
            assert!(!out.degraded && !out.saturated.iter().any(|s| *s));
            w.record((out.torque - want).amax() / (1.0 + want.amax()), || {
                format!("{name}: step {k}")
            });
            z += e * DT;
        }
        // reset() forgets the integral: the next torque is plain computed torque.
        ctl.reset();
        assert_eq!(ctl.integral_term(), Vector2::zeros());
    }
    w.finish();
}

/// Anti-windup: while a motor saturates the integrator holds, and it never commands more
/// than its clamp.
#[test]
fn integral_does_not_wind_up() {
    let rig = FiveBar::<f64>::default_rig();
    let asm = Assembly::Negative;
    let q = centre(&rig);
    let m = JointState {
        theta: q.theta_a(),
        omega: Vector2::zeros(),
    };
    // A persistent 0.2 rad error with a 0.05 N m limit: every step saturates.
    let d = JointPoint {
        theta: q.theta_a() + Vector2::new(0.2, -0.2),
        omega: Vector2::zeros(),
        alpha: Vector2::zeros(),
    };
    let mut ctl = ComputedTorqueIntegral::new(rig, asm, 50.0, 0.05, DT).unwrap();
    for _ in 0..1000 {
        let out = ctl.step(&m, &d).unwrap();
        assert!(out.saturated[0] && out.saturated[1], "{out:?}");
        assert_eq!(ctl.integral_term(), Vector2::zeros());
    }
    // One motor saturating is enough to hold the integrator (either one): its limit low,
    // the other's high.
    let (kp, kd, ki) = ComputedTorqueIntegral::<f64>::pole_gains(50.0, 1.0);
    for j in 0..2 {
        let mut limit = Vector2::repeat(1e6);
        limit[j] = 0.05;
        let (kp, kd, ki) = (
            Vector2::repeat(kp),
            Vector2::repeat(kd),
            Vector2::repeat(ki),
        );
        let mut ctl = ComputedTorqueIntegral::with_gains(rig, asm, kp, kd, ki, limit, DT).unwrap();
        for _ in 0..100 {
            let out = ctl.step(&m, &d).unwrap();
            assert!(out.saturated[j] && !out.saturated[1 - j], "{out:?}");
            assert_eq!(ctl.integral_term(), Vector2::zeros());
        }
    }
    // So is the degraded law (a measured configuration that does not assemble), unsaturated.
    let lost = apart(&rig, asm, 0.0).expect("the elbows pointing apart do not assemble");
    let mut ctl = ComputedTorqueIntegral::new(rig, asm, 50.0, 1e6, DT).unwrap();
    let lost = JointState {
        theta: lost,
        omega: Vector2::zeros(),
    };
    for _ in 0..100 {
        let out = ctl.step(&lost, &d).unwrap();
        assert!(
            out.degraded && !out.saturated[0] && !out.saturated[1],
            "{out:?}"
        );
        assert_eq!(ctl.integral_term(), Vector2::zeros());
    }
    // Unsaturated (a large limit), the same error integrates up to the clamp and stops.
    // The clamp of 1 N m motors, with a limit high enough that the torque never saturates.
    let lim = ComputedTorqueIntegral::new(rig, asm, 50.0, 1.0, DT)
        .unwrap()
        .integral_limit;
    let mut ctl = ComputedTorqueIntegral::new(rig, asm, 50.0, 1e6, DT).unwrap();
    ctl.integral_limit = lim;
    let small = JointPoint {
        theta: q.theta_a() + Vector2::new(1e-3, -1e-3),
        ..d
    };
    let mut last = Vector2::zeros();
    for k in 0..2000 {
        ctl.step(&m, &small).unwrap();
        let it = ctl.integral_term();
        assert!(it.x.abs() <= lim.x * (1.0 + 1e-12) && it.y.abs() <= lim.y * (1.0 + 1e-12));
        // Monotone in the direction of the error until it sits at the clamp.
        assert!(
            it.x >= last.x && it.y <= last.y,
            "step {k}: {it:?} after {last:?}"
        );
        last = it;
    }
    assert!(
        (last.x - lim.x).abs() < 1e-9 * lim.x && (last.y + lim.y).abs() < 1e-9 * lim.y,
        "{last:?} vs {lim:?}"
    );
    eprintln!(
        "[property] CT+I anti-windup: 1000 saturated steps held the integrator at 0; clamp {:.2} rad/s^2 reached and held",
        lim.x
    );
}

/// On the heavy plant with the nominal model, integral action cuts the tracking error of
/// plain computed torque with the same Kp and Kd by a good factor.
#[test]
fn integral_beats_plain_computed_torque_on_a_wrong_model() {
    let plant = heavy_plant();
    let model = FiveBar::default_rig();
    let asm = Assembly::Negative;
    let wn = 50.0;
    let mut cti = ComputedTorqueIntegral::new(model, asm, wn, 1.0, DT).unwrap();
    let mut ct = cti.ct;
    let (e_ct, _) = track(&plant, &mut ct, 6.0);
    let (e_cti, peak) = track(&plant, &mut cti, 6.0);
    let (r_ct, r_cti) = (rms(&e_ct, 1.0, 6.0), rms(&e_cti, 1.0, 6.0));
    eprintln!(
        "[property] heavy plant, nominal model, paper circle 1-6 s: CT (Kp 3wn^2, Kd 3wn) RMS {:.2} um, CT+I RMS {:.2} um ({:.1}x), peak {peak:.3} N m",
        r_ct * 1e6,
        r_cti * 1e6,
        r_ct / r_cti
    );
    assert!(r_cti * 2.0 < r_ct, "CT {r_ct}, CT+I {r_cti}");
}

/// Over random, near-singular and wild inputs the integral law returns finite torques
/// within its limit and never fails on finite input.
#[test]
fn integral_law_is_finite_and_saturated_on_wild_inputs() {
    let mut w = Worst::new("CT+I: max |torque| / limit over wild inputs", 1.0);
    let mut rng = Rng::new(0x3a11);
    for (_, rig) in common::rigs() {
        let mut ctl = ComputedTorqueIntegral::new(rig, Assembly::Negative, 50.0, 1.0, DT).unwrap();
        for k in 0..cases() {
            let m = JointState {
                theta: wild_angles(&mut rng, &rig),
                omega: wild2(&mut rng, 10.0),
            };
            let d = JointPoint {
                theta: wild_angles(&mut rng, &rig),
                omega: wild2(&mut rng, 10.0),
                alpha: wild2(&mut rng, 100.0),
            };
            // Angles past the wrap limit mean nothing: the law refuses them.
            let beyond = fivebar_core::wrap_limit::<f64>();
            if m.theta.amax() > beyond || d.theta.amax() > beyond {
                assert!(matches!(
                    ctl.step(&m, &d),
                    Err(fivebar_core::Error::InvalidParameter { .. })
                ));
                continue;
            }
            let out = ctl.step(&m, &d).unwrap();
            w.record(check_output(&out, Vector2::repeat(1.0)), || {
                format!("step {k}: {m:?} {d:?}")
            });
            assert!(ctl.integral_term().iter().all(|x| x.is_finite()));
        }
    }
    w.finish();
}

/// Computed torque with the outer loop `kp = 2500`, `kd = 100` (double pole at 50 rad/s).
fn ct(model: FiveBar<f64>) -> ComputedTorque<f64> {
    ComputedTorque::with_gains(
        model,
        Assembly::Negative,
        Vector2::repeat(2500.0),
        Vector2::repeat(100.0),
        Vector2::repeat(1.0),
    )
    .unwrap()
}

/// The adaptive law's torque is, independently of the regressor,
/// `M_a(q_d) θ̈_d + h_a(q_d, θ̇_d) + friction(θ̇_d) + M_a(q) (kd ė + kp e)` of its current
/// model (the prior at the start): the inverse dynamics on the desired trajectory plus the
/// computed-torque outer loop on the measured inertia ([`FiveBar::reduced_model`]).
#[test]
fn adaptive_law_computes_its_formula() {
    let mut w = Worst::new(
        "adaptive: |tau - ID(q_d, w_d, a_d) - M (kd e' + kp e)| (rel)",
        1e-9,
    );
    let mut rng = Rng::new(0xada0);
    for (name, rig) in common::rigs() {
        let asm = Assembly::Negative;
        let mut k = 0;
        while k < cases() / 4 {
            let q = sample_config(&mut rng, &rig, 0.1);
            if q.assembly() != asm {
                continue;
            }
            let Ok(qd) = rig.forward_kinematics(q.theta_a() + rng.vec2(-0.01, 0.01), asm) else {
                continue;
            };
            if qd.assembly() != asm || qd.singularity().min().1 < 0.1 {
                continue;
            }
            k += 1;
            let mut ctl = AdaptiveComputedTorque::new(rig, asm, 2500.0, 100.0, 1e6, DT).unwrap();
            assert_eq!(ctl.lambda(), Vector2::repeat(50.0));
            let m = JointState {
                theta: q.theta_a(),
                omega: rng.vec2(-3.0, 3.0),
            };
            let d = JointPoint {
                theta: qd.theta_a(),
                omega: rng.vec2(-3.0, 3.0),
                alpha: rng.vec2(-50.0, 50.0),
            };
            let e = d.theta - m.theta;
            let de = d.omega - m.omega;
            let ma = rig.reduced_model(&q, Vector2::zeros()).unwrap().ma;
            let want = rig.inverse_dynamics(&qd, d.omega, d.alpha).unwrap()
                + ma * (e * 2500.0 + de * 100.0);
            // Angles past the wrap limit mean nothing: the law refuses them.
            let beyond = fivebar_core::wrap_limit::<f64>();
            if m.theta.amax() > beyond || d.theta.amax() > beyond {
                assert!(matches!(
                    ctl.step(&m, &d),
                    Err(fivebar_core::Error::InvalidParameter { .. })
                ));
                continue;
            }
            let before = ctl.base_parameters();
            let out = ctl.step(&m, &d).unwrap();
            assert!(
                !out.degraded && !out.saturated.iter().any(|s| *s),
                "{out:?}"
            );
            w.record((out.torque - want).amax() / (1e-3 + want.amax()), || {
                format!("{name}: case {k}")
            });
            // The estimator's step, by its formula: dt Γ Yᵀ s (1 - dead zone / |s|),
            // normalised by 1 + tr(Y Γ Yᵀ) / (λ_min(M_a⁰) bandwidth²), projected on the box;
            // λ_min by nalgebra's symmetric eigensolver.
            let y = rig.base_regressor(ctl.set, &qd, d.omega, d.alpha).unwrap();
            let s = de + ctl.lambda().component_mul(&e);
            let lmin = ma.symmetric_eigen().eigenvalues.min();
            let mut w2 = 0.0;
            for i in 0..ctl.set.k() {
                w2 += y.column(i).norm_squared() * ctl.gamma[i];
            }
            let normal = 1.0 + w2 / (lmin * ctl.bandwidth * ctl.bandwidth);
            let scale = (1.0 - ctl.dead_zone / s.norm()) * DT / normal;
            let ys = y.transpose() * s;
            let after = ctl.base_parameters();
            for i in 0..ctl.set.k() {
                let next = (before[i] + ctl.gamma[i] * ys[i] * scale)
                    .max(ctl.lower[i])
                    .min(ctl.upper[i]);
                let tol = 1e-9 * (next - before[i]).abs().max(1e-12 * before[i].abs());
                assert!(
                    (after[i] - next).abs() <= tol,
                    "{name}: case {k}, {}: {} against {next} (from {})",
                    ctl.set.names()[i],
                    after[i],
                    before[i]
                );
            }
        }
    }
    w.finish();
}

/// On the heavy plant from the nominal prior the adaptive law learns: its tracking error
/// over the last 3 s of 20 s on the paper's circle is several times smaller than over the
/// first 2 s, and after 10 s within 2x of computed torque with the exact model. Its
/// estimates stay in their box.
#[test]
fn adaptive_learns_a_heavier_plant() {
    let plant = heavy_plant();
    let model = FiveBar::default_rig();
    let (e_exact, _) = track(&plant, &mut ct(plant), 20.0);
    let (e_nominal, _) = track(&plant, &mut ct(model), 20.0);
    let mut a =
        AdaptiveComputedTorque::new(model, Assembly::Negative, 2500.0, 100.0, 1.0, DT).unwrap();
    assert_eq!(a.base_parameters(), model.base_parameters(a.set));
    let (e, peak) = track(&plant, &mut a, 20.0);
    let (first, last) = (rms(&e, 0.0, 2.0), rms(&e, 17.0, 20.0));
    let (late, exact, nominal) = (
        rms(&e, 10.0, 20.0),
        rms(&e_exact, 10.0, 20.0),
        rms(&e_nominal, 10.0, 20.0),
    );
    eprintln!(
        "[property] adaptive CT, heavy plant from the nominal prior, paper circle: RMS 0-2 s {:.2} um, 17-20 s {:.2} um ({:.1}x smaller); 10-20 s {:.2} um vs exact-model CT {:.2} um ({:.2}x) and nominal CT {:.2} um; peak {peak:.3} N m",
        first * 1e6,
        last * 1e6,
        first / last,
        late * 1e6,
        exact * 1e6,
        late / exact,
        nominal * 1e6
    );
    assert!(last * 4.0 < first, "first {first}, last {last}");
    assert!(late < 2.0 * exact, "adaptive {late}, exact CT {exact}");
    let phi = a.base_parameters();
    for i in 0..a.set.k() {
        assert!(phi[i].is_finite() && phi[i] >= a.lower[i] && phi[i] <= a.upper[i]);
    }
    // The estimates moved toward the plant's on the parameters the circle excites most:
    // the left chain's (ZZ3R, MX4R, ZZ4R), which the payload changes most.
    let truth = plant.base_parameters(a.set);
    let prior = model.base_parameters(a.set);
    for i in [2, 3, 4] {
        let (from, to) = ((prior[i] - truth[i]).abs(), (phi[i] - truth[i]).abs());
        eprintln!(
            "  {}: prior {:.5}, estimate {:.5}, plant {:.5}",
            a.set.names()[i],
            prior[i],
            phi[i],
            truth[i]
        );
        assert!(to < 0.5 * from, "{}: {to} vs {from}", a.set.names()[i]);
    }
    // A fresh law given the learnt estimate resumes where this one is: the same torques
    // from then on (what pickling a learnt law relies on), unlike a fresh law on the prior.
    let mut resumed =
        AdaptiveComputedTorque::new(model, Assembly::Negative, 2500.0, 100.0, 1.0, DT).unwrap();
    let mut fresh = resumed;
    resumed.set_base_parameters(&phi).unwrap();
    assert_eq!(resumed.base_parameters(), phi);
    let (ea, _) = track(&plant, &mut a, 2.0);
    let (eb, _) = track(&plant, &mut resumed, 2.0);
    let (ef, _) = track(&plant, &mut fresh, 2.0);
    assert_eq!(ea, eb);
    assert!(rms(&ef, 0.0, 2.0) > 2.0 * rms(&ea, 0.0, 2.0));
    // An estimate the law could not hold is refused, naming it, and changes nothing.
    let before = resumed.base_parameters();
    let mut bad = phi;
    bad[0] = f64::NAN;
    assert!(matches!(
        resumed.set_base_parameters(&bad),
        Err(Error::NonFinite { .. })
    ));
    bad[0] = resumed.upper[0] * 1.5;
    assert!(matches!(
        resumed.set_base_parameters(&bad),
        Err(Error::InvalidParameter {
            name: "estimate",
            ..
        })
    ));
    assert_eq!(resumed.base_parameters(), before);
    a.reset();
    assert_eq!(a.base_parameters(), prior);
}

/// Holding still for 30 s with noise on the measured angles and rates (a motion that
/// excites nothing): the estimates stay finite and inside their box and the rig stays put.
/// By default (the motion gate) they do not move at all, with white noise or with an
/// encoder and observer; without the gate, white noise above the dead zone may move them
/// only within their box (the law's regressor is the desired trajectory's, zero at rest on
/// a horizontal rig, so here they need not move at all), and a dead zone above the noise
/// holds them.
#[test]
fn adaptive_estimates_do_not_drift_when_nothing_excites() {
    let plant = heavy_plant();
    let model = FiveBar::default_rig();
    let asm = Assembly::Negative;
    let rest = plant
        .ik_configuration(Vector2::new(0.02, 0.24), WorkingMode::OUTWARD)
        .unwrap()
        .theta_a();
    let d = JointPoint {
        theta: rest,
        omega: Vector2::zeros(),
        alpha: Vector2::zeros(),
    };
    let default_dz = AdaptiveComputedTorque::<f64>::DEFAULT_DEAD_ZONE;
    let default_gate = AdaptiveComputedTorque::<f64>::DEFAULT_MOTION_GATE;
    // (motion gate, dead zone, whether the estimates must not move at all, whether the
    // measurement is an encoder and observer rather than white noise)
    for (gate, dead_zone, frozen, sensed) in [
        // The defaults: the gate holds the estimates, whatever the noise.
        (default_gate, default_dz, true, false),
        (default_gate, default_dz, true, true),
        // No gate: white noise above the dead zone may move them, within the box...
        (0.0, default_dz, false, false),
        // ... and a dead zone above the noise holds them.
        (0.0, 0.5, true, false),
    ] {
        let mut a = AdaptiveComputedTorque::new(model, asm, 2500.0, 100.0, 1.0, DT).unwrap();
        a.dead_zone = dead_zone;
        a.motion_gate = gate;
        let mut rng = Rng::new(0xd71f);
        let enc = Encoder::default();
        let mut obs = TrackingObserver::new(DT, 50.0).unwrap();
        obs.reset_to(rest, Vector2::zeros()).unwrap();
        let (mut th, mut om) = (rest, Vector2::zeros());
        let (mut worst_err, mut moved) = (0.0_f64, 0.0_f64);
        let prior = a.base_parameters();
        for _ in 0..(30.0 / DT) as usize {
            let m = if sensed {
                let counts = th.map(|x| enc.counts(x).unwrap());
                obs.update(counts.map(|c| enc.angle::<f64>(c))).unwrap()
            } else {
                // 2e-4 rad on the angles, 0.05 rad/s on the rates, white.
                JointState {
                    theta: th + rng.vec2(-2e-4, 2e-4),
                    omega: om + rng.vec2(-0.05, 0.05),
                }
            };
            let out = a.step(&m, &d).unwrap();
            assert!(out.torque.iter().all(|t| t.is_finite() && t.abs() <= 1.0));
            for _ in 0..SUBSTEPS {
                (th, om) = rk4(&plant, asm, th, om, out.torque, DT / SUBSTEPS as f64);
            }
            worst_err = worst_err.max((th - rest).amax());
            let phi = a.base_parameters();
            for i in 0..a.set.k() {
                assert!(phi[i].is_finite() && phi[i] >= a.lower[i] && phi[i] <= a.upper[i]);
                moved = moved.max((phi[i] - prior[i]).abs() / (a.upper[i] - prior[i]));
            }
        }
        eprintln!(
            "[property] adaptive CT holding still 30 s, {}, motion gate {gate} rad/s, dead zone {dead_zone} rad/s: worst angle error {:.2e} rad, estimates moved at most {:.3} of their box half-width",
            if sensed {
                "32k-count encoder + 50 Hz observer"
            } else {
                "white noise"
            },
            worst_err,
            moved
        );
        assert!(worst_err < 2e-3, "{worst_err}");
        if frozen {
            assert_eq!(moved, 0.0);
        } else {
            assert!(moved <= 1.0);
        }
    }
}

/// Over random, near-singular and wild inputs the adaptive law returns finite torques
/// within its limit, never fails on finite input, keeps its estimates finite and in their
/// box, and holds them on degraded steps.
#[test]
fn adaptive_law_is_finite_and_saturated_on_wild_inputs() {
    let mut w = Worst::new("adaptive: max |torque| / limit over wild inputs", 1.0);
    let mut rng = Rng::new(0xada1);
    let mut degraded = 0;
    for (_, rig) in common::rigs() {
        let mut a =
            AdaptiveComputedTorque::new(rig, Assembly::Negative, 2500.0, 100.0, 1.0, DT).unwrap();
        for k in 0..cases() {
            let m = JointState {
                theta: wild_angles(&mut rng, &rig),
                omega: wild2(&mut rng, 10.0),
            };
            let d = JointPoint {
                theta: wild_angles(&mut rng, &rig),
                omega: wild2(&mut rng, 10.0),
                alpha: wild2(&mut rng, 100.0),
            };
            // Angles past the wrap limit mean nothing: the law refuses them.
            let beyond = fivebar_core::wrap_limit::<f64>();
            if m.theta.amax() > beyond || d.theta.amax() > beyond {
                assert!(matches!(
                    a.step(&m, &d),
                    Err(fivebar_core::Error::InvalidParameter { .. })
                ));
                continue;
            }
            let before = a.base_parameters();
            let out = a.step(&m, &d).unwrap();
            w.record(check_output(&out, Vector2::repeat(1.0)), || {
                format!("step {k}: {m:?} {d:?}")
            });
            if out.degraded {
                degraded += 1;
                assert_eq!(a.base_parameters(), before);
            }
            let phi = a.base_parameters();
            for i in 0..a.set.k() {
                assert!(phi[i].is_finite() && phi[i] >= a.lower[i] && phi[i] <= a.upper[i]);
            }
        }
    }
    assert!(degraded > cases() / 10, "{degraded} degraded steps");
    eprintln!("  {degraded} degraded steps");
    w.finish();
}

/// Both laws work in f32: finite torques within the limit on the paper's circle start.
#[test]
fn laws_work_in_f32() {
    let rig = FiveBar::<f32>::default_rig();
    let q = rig
        .ik_configuration(Vector2::new(0.0, 0.2), WorkingMode::OUTWARD)
        .unwrap();
    let m = JointState {
        theta: q.theta_a(),
        omega: Vector2::new(0.5, -0.3),
    };
    let d = JointPoint {
        theta: q.theta_a() + Vector2::new(1e-3, -2e-3),
        omega: Vector2::new(0.4, -0.2),
        alpha: Vector2::new(2.0, 1.0),
    };
    let mut a =
        AdaptiveComputedTorque::new(rig, Assembly::Negative, 2500.0, 100.0, 1.0, 0.0025).unwrap();
    let mut i = ComputedTorqueIntegral::new(rig, Assembly::Negative, 50.0, 1.0, 0.0025).unwrap();
    for _ in 0..100 {
        for out in [a.step(&m, &d).unwrap(), i.step(&m, &d).unwrap()] {
            assert!(!out.degraded);
            assert!(out.torque.iter().all(|t| t.is_finite() && t.abs() <= 1.0));
        }
    }
    assert!(a.base_parameters().iter().all(|x| x.is_finite()));
    assert_ne!(a.base_parameters(), a.prior_parameters());
}

/// Both laws refuse a control period that is not a finite time > 0, naming it, and accept
/// any that is; the integral clamp defaults to half the torque limit over the model's
/// inertia bound (checked against its own formula: the limit, its share, and the inertia
/// the law falls back on, recovered as the degraded law's torque per unit of outer loop).
#[test]
fn laws_check_their_period_and_default_their_clamp() {
    let rig = FiveBar::default_rig();
    let asm = Assembly::Negative;
    for dt in [0.0, -DT, f64::NAN, f64::INFINITY, -f64::INFINITY] {
        let i = ComputedTorqueIntegral::new(rig, asm, 50.0, 1.0, dt);
        let a = AdaptiveComputedTorque::new(rig, asm, 2500.0, 100.0, 1.0, dt);
        for r in [i.map(|_| ()), a.map(|_| ())] {
            assert!(
                matches!(r, Err(Error::InvalidParameter { name: "dt", .. })),
                "dt {dt}: {r:?}"
            );
        }
    }
    for dt in [f64::MIN_POSITIVE, 1e-9, DT, 1.0] {
        assert!(ComputedTorqueIntegral::new(rig, asm, 50.0, 1.0, dt).is_ok());
        assert!(AdaptiveComputedTorque::new(rig, asm, 2500.0, 100.0, 1.0, dt).is_ok());
    }
    // The fallback inertia: far outside the workspace both configurations fail, and the
    // law's torque is that inertia times the outer loop Kp e (zero rates, zero desired
    // acceleration).
    let limit = 2.0;
    let mut ctl = ComputedTorqueIntegral::new(rig, asm, 10.0, limit, DT).unwrap();
    let (kp, e) = (ctl.ct.kp.x, 1e-4);
    let far = apart(&rig, asm, e).expect("the elbows pointing apart do not assemble");
    let m = JointState {
        theta: far,
        omega: Vector2::zeros(),
    };
    let d = JointPoint {
        theta: far + Vector2::repeat(e),
        omega: Vector2::zeros(),
        alpha: Vector2::zeros(),
    };
    let out = ctl.step(&m, &d).unwrap();
    assert!(out.degraded);
    let inertia = out.torque / (kp * e);
    let share = ComputedTorqueIntegral::<f64>::DEFAULT_INTEGRAL_SHARE;
    for j in 0..2 {
        let want = limit / inertia[j] * share;
        assert!(
            (ctl.integral_limit[j] - want).abs() <= 1e-9 * want,
            "joint {j}: clamp {} against {want}",
            ctl.integral_limit[j]
        );
    }
}

/// The adaptive law's `Λ` is the slower root of `s² + kd s + kp` (the outer loop's own
/// poles, so that `s = ė + Λ e` filters like it) when the gains are overdamped, and `kd/2`
/// otherwise; checked against the roots' sum and product.
#[test]
fn adaptive_lambda_is_the_slower_pole() {
    let rig = FiveBar::default_rig();
    for (kp, kd) in [
        (1600.0, 100.0),
        (900.0, 100.0),
        (2500.0, 100.0),
        (2500.0, 60.0),
    ] {
        let a = AdaptiveComputedTorque::new(rig, Assembly::Negative, kp, kd, 1.0, DT).unwrap();
        let lam = a.lambda();
        assert_eq!(lam.x, lam.y);
        if kd * kd > 4.0 * kp {
            // The roots r1 <= r2 of s² - kd s + kp: r1 + r2 = kd, r1 r2 = kp.
            let (r1, r2) = (lam.x, kd - lam.x);
            assert!(r1 <= r2, "kp {kp}, kd {kd}: {r1} is not the slower root");
            assert!(
                (r1 * r2 - kp).abs() <= 1e-9 * kp,
                "kp {kp}, kd {kd}: {r1} x {r2}"
            );
        } else {
            assert_eq!(lam.x, kd / 2.0, "kp {kp}, kd {kd}");
        }
    }
}

/// With the measured configuration lost (it does not assemble) and the desired one fine, the
/// adaptive law falls back on the model at the desired configuration: the prior's inverse
/// dynamics of `θ̈_d + Kd ė + Kp e` there, its friction at the desired rates included (the
/// rigs here have friction; friction is not estimated), flagged degraded.
#[test]
fn adaptive_law_degrades_to_the_model_at_the_desired_configuration() {
    let asm = Assembly::Negative;
    for (name, rig) in common::rigs() {
        let rig = FiveBar::new(Params {
            viscous: Vector2::new(0.02, 0.03),
            coulomb: Vector2::new(0.01, 0.02),
            ..*rig.params()
        })
        .unwrap();
        let Some(lost) = apart(&rig, asm, 0.0) else {
            continue;
        };
        let mut rng = Rng::new(0xde9a);
        let qd = loop {
            let q = sample_config(&mut rng, &rig, 0.1);
            if q.assembly() == asm {
                break q;
            }
        };
        let mut ctl = AdaptiveComputedTorque::new(rig, asm, 2500.0, 100.0, 1e6, DT).unwrap();
        let m = JointState {
            theta: lost,
            omega: Vector2::new(0.3, -0.2),
        };
        let d = JointPoint {
            theta: qd.theta_a(),
            omega: Vector2::new(0.5, -0.4),
            alpha: Vector2::new(3.0, -2.0),
        };
        let e = (d.theta - m.theta).map(wrap_angle);
        let u = d.alpha + e * 2500.0 + (d.omega - m.omega) * 100.0;
        let want = rig.inverse_dynamics(&qd, d.omega, u).unwrap();
        let out = ctl.step(&m, &d).unwrap();
        assert!(out.degraded, "{name}: {out:?}");
        let err = (out.torque - want).amax() / want.amax();
        assert!(err < 1e-9, "{name}: {:?} against {want:?}", out.torque);
        // A measured configuration that assembles, but closer to a singularity than the
        // guard, degrades the same way.
        let near = loop {
            let q = common::sample_near(&mut rng, &rig, SingularityKind::TypeII, 0.0, 0.01);
            if q.assembly() == asm {
                break q;
            }
        };
        let m = JointState {
            theta: near.theta_a(),
            ..m
        };
        let out = ctl.step(&m, &d).unwrap();
        assert!(out.degraded, "{name}: {out:?}");
    }
}

/// `set_base_parameters` takes any estimate inside the box, its ends included, and refuses
/// one just outside either end.
#[test]
fn adaptive_estimate_box_ends_are_inside() {
    let rig = FiveBar::default_rig();
    let mut a =
        AdaptiveComputedTorque::new(rig, Assembly::Negative, 2500.0, 100.0, 1.0, DT).unwrap();
    let (lo, hi) = (a.lower, a.upper);
    for end in [lo, hi] {
        a.set_base_parameters(&end).unwrap();
        assert_eq!(a.base_parameters(), end);
    }
    for i in 0..a.set.k() {
        for (v, end) in [
            (lo[i] - 1e-9 * lo[i].abs().max(1e-12), lo),
            (hi[i] + 1e-9 * hi[i].abs().max(1e-12), hi),
        ] {
            let mut bad = end;
            bad[i] = v;
            assert!(
                matches!(
                    a.set_base_parameters(&bad),
                    Err(Error::InvalidParameter {
                        name: "estimate",
                        ..
                    })
                ),
                "{}: {v}",
                a.set.names()[i]
            );
        }
    }
}

/// A desired motion whose model torque overflows (rates of 1e200 rad/s) leaves the adaptive
/// law nothing to evaluate: it degrades to the outer loop on its inertia bound, finite and
/// within the limit, and does not adapt on it.
#[test]
fn adaptive_law_degrades_on_an_overflowing_desired_motion() {
    let rig = FiveBar::default_rig();
    let asm = Assembly::Negative;
    let q = centre(&rig);
    let mut a = AdaptiveComputedTorque::new(rig, asm, 2500.0, 100.0, 1.0, DT).unwrap();
    let before = a.base_parameters();
    let m = JointState {
        theta: q.theta_a(),
        omega: Vector2::zeros(),
    };
    let d = JointPoint {
        theta: q.theta_a() + Vector2::new(1e-3, -1e-3),
        omega: Vector2::new(1e200, -1e200),
        alpha: Vector2::zeros(),
    };
    let out = a.step(&m, &d).unwrap();
    assert!(out.degraded, "{out:?}");
    check_output(&out, Vector2::repeat(1.0));
    assert_eq!(a.base_parameters(), before);
}

/// The adaptive law's motion gate: it learns only while `|θ̇_d| + |θ̈_d| / Λ` reaches
/// `motion_gate`, and never while a motor saturates. At rest with `|θ̈_d| = 1` (0.02 against
/// the default 0.05 at Λ = 50) the estimate holds; at 3 (0.06) it moves; with `kd = 0`
/// (Λ = 0) the acceleration does not count; saturated, it holds whatever the motion.
#[test]
fn adaptive_law_learns_only_past_its_motion_gate() {
    let rig = FiveBar::default_rig();
    let asm = Assembly::Negative;
    let q = centre(&rig);
    let m = JointState {
        theta: q.theta_a(),
        omega: Vector2::zeros(),
    };
    let moved_by = |kd: f64, limit: Vector2<f64>, omega: Vector2<f64>, alpha: f64, e: f64| {
        let (kp, kd) = (Vector2::repeat(2500.0), Vector2::repeat(kd));
        let mut a = AdaptiveComputedTorque::with_gains(rig, asm, kp, kd, limit, DT, false).unwrap();
        let d = JointPoint {
            theta: q.theta_a() + Vector2::new(e, -e),
            omega,
            alpha: Vector2::new(alpha, 0.0),
        };
        let before = a.base_parameters();
        let out = a.step(&m, &d).unwrap();
        assert!(!out.degraded, "{out:?}");
        (
            a.base_parameters() != before,
            out.saturated[0] || out.saturated[1],
        )
    };
    let moved = |kd: f64, limit: f64, omega: Vector2<f64>, alpha: f64| {
        moved_by(kd, Vector2::repeat(limit), omega, alpha, 1e-3)
    };
    let rest = Vector2::zeros();
    assert_eq!(AdaptiveComputedTorque::<f64>::DEFAULT_MOTION_GATE, 0.05);
    assert_eq!(moved(100.0, 1.0, rest, 1.0), (false, false));
    assert_eq!(moved(100.0, 1.0, rest, 3.0), (true, false));
    // With Λ = 0 the acceleration does not count, even with |s| = |ė| = 0.01 past the dead
    // zone and a rate (0.01) below the gate.
    let slow = Vector2::new(0.01, 0.0);
    assert_eq!(moved(0.0, 1.0, slow, 3.0), (false, false));
    assert_eq!(moved(0.0, 1.0, slow * 10.0, 3.0), (true, false));
    assert_eq!(
        moved(100.0, 1e-6, Vector2::new(1.0, 1.0), 3.0),
        (false, true)
    );
    // One motor saturating is enough to hold it (either one).
    let fast = Vector2::new(1.0, 1.0);
    for limit in [Vector2::new(1e-6, 1e3), Vector2::new(1e3, 1e-6)] {
        assert_eq!(moved_by(100.0, limit, fast, 3.0, 1e-3), (false, true));
    }
    // Inside the dead zone (|s| = Λ |e| ~ 7e-5 rad/s against 5e-4) it holds too.
    assert_eq!(AdaptiveComputedTorque::<f64>::DEFAULT_DEAD_ZONE, 5e-4);
    assert_eq!(
        moved_by(100.0, Vector2::repeat(1.0), rest, 3.0, 1e-6),
        (false, false)
    );
}

//! Regressions found by review of the first test suite:
//! - `guard` compared `measure < margin`, so a hand-built configuration holding NaN passed
//!   the singularity check and `jacobian`, `passive_jacobian`, `inverse_dynamics` returned
//!   `Ok(NaN)`;
//! - finite but absurd rates (1e154 rad/s and up, whose squares overflow) gave `Ok(NaN)` from
//!   the bias terms and inverse dynamics, and `Singular` from forward dynamics;
//! - forward kinematics with B = D reported `Singular` even when l2 != l4, where the chains
//!   simply cannot meet (`Unreachable`).
//!
//! Found by the hardening review (each test below says which bug it pins):
//! - `Encoder::counts` cast absurd counts to a saturated `i64` silently;
//! - `TrackingObserver::update` returned inf/NaN for extreme finite angles;
//! - `wrap_angle(1e300)` is meaningless, silently (kept for hot paths; `try_wrap_angle` refuses);
//! - `TrackingObserver::reset_to` accepted NaN, and the next update returned `Ok(NaN)`;
//! - mutants that survived the suite: Pd's conditional integration (`||` to `&&`), `Sign`'s
//!   integer forms, the `Display` impls, `Circle::paper` and its phase arithmetic,
//!   `wrap_angle`'s large-angle branches, `ComputedTorque`'s degraded branches and fallback
//!   inertia bound, `Params::with_bars`' slender bars and the default rig's values.
//!
//! Found by fuzzing (`fuzz/`, `scripts/fuzz`; the tests named `fuzz_*` hold the offending
//! values):
//! - `wrap_angle` left angles past ~1e16 rad outside (-π, π] (its `floor` turn count rounded
//!   by more than π; it now takes the exact float remainder);
//! - `joint_point` returned `Ok` with an infinite or NaN acceleration for finite but absurd
//!   task velocities;
//! - `FiveBar::new` accepted subnormal lengths (infinite reciprocals: NaN from IK) and
//!   masses whose chain inertias overflow;
//! - `AdaptiveComputedTorque` accepted gains whose square overflows and priors whose base
//!   parameters overflow, and returned infinite rates and estimates;
//! - forward and inverse kinematics returned `Ok(NaN)` when the lengths' squares overflow,
//!   and forward kinematics an infinite link direction for a tiny l4;
//! - `ComputedTorqueIntegral`'s integral reached infinity with a tiny gain and a huge
//!   period;
//! - `JointTrajectory::new` and `FourierTrajectory::new` never finished on a finite but
//!   absurd duration (now at most 2^20 samples);
//! - `FourierTrajectory::sample` returned `Ok(inf)` between checked samples;
//! - `Homing` reported infinite offsets when a stall's offset overflowed.

mod common;

use fivebar_core::nalgebra::{Vector2, Vector4};
use fivebar_core::{
    Assembly, Circle, ComputedTorque, Controller, Encoder, Error, FiveBar, JointPoint, JointState,
    Params, PathCause, Pd, Sign, SingularityKind, TaskTrajectory, TrackingObserver, WorkingMode,
    try_wrap_angle, wrap_angle, wrap_limit,
};
use std::f64::consts::{PI, TAU};

fn rig_and_config() -> (FiveBar<f64>, fivebar_core::Configuration<f64>) {
    let rig = FiveBar::default_rig();
    let q = rig
        .ik_configuration(Vector2::new(0.01, 0.24), WorkingMode::OUTWARD)
        .unwrap();
    (rig, q)
}

#[test]
fn hand_built_nan_configuration_is_refused() {
    let (rig, mut q) = rig_and_config();
    q.e[1] = Vector2::new(f64::NAN, 0.0);
    let w = Vector2::new(1.0, 1.0);
    assert!(rig.jacobian(&q).is_err());
    assert!(rig.inverse_jacobian(&q).is_err());
    assert!(rig.passive_jacobian(&q).is_err());
    assert!(rig.w_matrix(&q).is_err());
    assert!(rig.inverse_dynamics(&q, w, w).is_err());
    assert!(rig.forward_dynamics(&q, w, w).is_err());
    assert!(rig.serial_dynamics(&q, Vector4::repeat(1.0)).is_err());
}

#[test]
fn overflowing_rates_are_non_finite_errors() {
    let (rig, q) = rig_and_config();
    let huge = Vector2::new(1e200, -1e200);
    let a = Vector2::new(1.0, 2.0);
    for r in [
        rig.w_bias(&q, huge).map(|v| v.norm()),
        rig.jacobian_bias(&q, huge).map(|v| v.norm()),
        rig.inverse_dynamics(&q, huge, a).map(|v| v.norm()),
        rig.forward_dynamics(&q, huge, a).map(|v| v.norm()),
        rig.reduced_model(&q, huge).map(|m| m.ha.norm()),
    ] {
        assert!(
            matches!(r, Err(Error::NonFinite { .. })),
            "expected NonFinite, got {r:?}"
        );
    }
}

#[test]
fn coincident_elbows_with_unequal_distal_links_are_unreachable() {
    // d = 0 and l1 = l3: theta1 = theta3 puts B on D.
    let mut p = Params::<f64>::with_bars([0.2, 0.25, 0.2, 0.22], 0.0, [0.3, 0.2, 0.3, 0.2]);
    let rig = FiveBar::new(p).unwrap();
    let r = rig.forward_kinematics(Vector2::new(1.0, 1.0), Assembly::Negative);
    assert_eq!(r, Err(Error::Unreachable));
    // With l2 = l4 the same pose is the degenerate type II case.
    p.l4 = 0.25;
    let rig = FiveBar::new(p).unwrap();
    let r = rig.forward_kinematics(Vector2::new(1.0, 1.0), Assembly::Negative);
    assert!(matches!(r, Err(Error::Singular { measure, .. }) if measure == 0.0));
}

/// Inverse kinematics finds the proximal link's direction without trigonometry, dividing by
/// the squared distance of P from the motor axis: a tip on the axis (equal links, folded
/// flat) must be a type I singularity, not NaN.
#[test]
fn tip_on_the_motor_axis_is_a_type_i_singularity() {
    let rig = FiveBar::new(Params::<f64>::with_bars(
        [0.2, 0.2, 0.25, 0.25],
        0.15,
        [0.3, 0.2, 0.3, 0.2],
    ))
    .unwrap();
    let r = rig.inverse_kinematics(rig.a(), WorkingMode::OUTWARD);
    assert!(
        matches!(r, Err(Error::Singular { kind: fivebar_core::SingularityKind::TypeIRight, measure, .. }) if measure == 0.0),
        "{r:?}"
    );
}

/// `counts(1e300)` returned `i64::MAX` and `counts(-1e19)` `i64::MIN` (an `as` cast
/// saturating): a count past 2^53 is not exact, so such an angle is refused by name.
#[test]
fn encoder_refuses_angles_whose_count_is_not_exact() {
    let enc = Encoder::default();
    let res: f64 = enc.resolution();
    for a in [1e300, -1e19, 1e15, -(2f64.powi(53) * res)] {
        let r = enc.counts(a);
        assert!(
            matches!(r, Err(Error::InvalidParameter { name: "angle", value, .. }) if value == a),
            "{a}: {r:?}"
        );
    }
    // Just inside the bound the count is exact: 2^52 counts is 2^52 · resolution.
    let n = 2i64.pow(52);
    assert_eq!(enc.counts(n as f64 * res), Ok(n));
    assert_eq!(enc.counts(-(n as f64) * res), Ok(-n));
    assert_eq!(
        enc.counts(f64::NAN),
        Err(Error::NonFinite { what: "angle" })
    );
}

/// An update with a finite but absurd angle (f64::MAX / 4 rad after 0.1) overflowed the rate and
/// acceleration to infinity (then NaN): it is an error now (an angle past the wrap limit), and
/// the observer keeps its state.
#[test]
fn observer_refuses_an_update_that_would_overflow() {
    let mut obs = TrackingObserver::new(1.0 / 400.0, 100.0).unwrap();
    obs.update(Vector2::new(0.1, 0.2)).unwrap();
    obs.update(Vector2::new(0.1005, 0.2)).unwrap();
    let before = obs;
    for bad in [
        Vector2::new(f64::MAX / 4.0, 0.2),
        Vector2::new(0.1, -f64::MAX),
    ] {
        let r = obs.update(bad);
        assert!(
            matches!(r, Err(Error::InvalidParameter { name: "theta", .. })),
            "{r:?}"
        );
        assert_eq!(obs, before, "the observer changed on a refused update");
    }
    // And it carries on from where it was.
    let next = obs.update(Vector2::new(0.101, 0.2)).unwrap();
    assert!(next.omega.iter().all(|w| w.is_finite() && w.abs() < 10.0));
}

/// `reset_to(NaN, ..)` was accepted and the next update returned `Ok(NaN)`.
#[test]
fn observer_reset_refuses_non_finite_state() {
    let mut obs = TrackingObserver::new(1.0 / 400.0, 100.0).unwrap();
    obs.reset_to(Vector2::new(0.3, 0.4), Vector2::zeros())
        .unwrap();
    let before = obs;
    let nan = Vector2::new(f64::NAN, 0.0);
    let inf = Vector2::new(0.0, f64::INFINITY);
    assert_eq!(
        obs.reset_to(nan, Vector2::zeros()),
        Err(Error::NonFinite { what: "theta" })
    );
    assert_eq!(
        obs.reset_to(Vector2::zeros(), inf),
        Err(Error::NonFinite { what: "omega" })
    );
    assert_eq!(obs, before);
    let out = obs.update(Vector2::new(0.3, 0.4)).unwrap();
    assert!(
        out.theta
            .iter()
            .chain(out.omega.iter())
            .all(|x| x.is_finite())
    );
}

/// `wrap_angle(1e300)` is meaningless: past 2^42 rad in f64 the float spacing exceeds 1 mrad and
/// wrapping means nothing. `try_wrap_angle` refuses there and agrees with `wrap_angle` below.
#[test]
fn try_wrap_angle_refuses_meaningless_angles() {
    let limit: f64 = wrap_limit();
    assert_eq!(limit, 2f64.powi(42));
    assert_eq!(wrap_limit::<f32>(), 8192.0);
    for a in [1e300, -1e300, 2f64.powi(43), -limit * 1.5] {
        assert!(
            matches!(
                try_wrap_angle(a),
                Err(Error::InvalidParameter { name: "angle", .. })
            ),
            "{a}"
        );
    }
    assert!(matches!(
        try_wrap_angle(f64::NAN),
        Err(Error::NonFinite { .. })
    ));
    assert!(matches!(
        try_wrap_angle(f32::NEG_INFINITY),
        Err(Error::NonFinite { .. })
    ));
    assert!(try_wrap_angle(9000.0f32).is_err());
    for a in [0.5, -3.0, 7.0, 1e6, -1e9, limit] {
        assert_eq!(try_wrap_angle(a), Ok(wrap_angle(a)));
    }
}

/// `wrap_angle`'s branches against an independent form, `(a + π) mod 2π - π` with the
/// closed end moved to +π, on large multiples of 2π plus a remainder and at the ends.
#[test]
fn wrap_angle_large_angles_match_an_independent_form() {
    use core::f64::consts::{PI, TAU};
    let reference = |a: f64| {
        let r = (a + PI).rem_euclid(TAU) - PI;
        if r <= -PI { r + TAU } else { r }
    };
    for k in [-1e6, -1000.0, -3.0, -1.0, 1.0, 2.0, 1000.0, 1e6] {
        for r in [-3.0, -1.0, 0.0, 0.25, 1.5, 3.1] {
            let a = k * TAU + r;
            let w = wrap_angle(a);
            assert!(w > -PI && w <= PI, "{a} -> {w}");
            // The reference's own rounding at |a| ~ 6e6 is ~1e-9.
            assert!(
                (w - reference(a)).abs() < 1e-8,
                "{a}: {w} vs {}",
                reference(a)
            );
            assert!((w - r).abs() < 1e-8 * k.abs().max(1.0), "{a}: {w} vs {r}");
        }
    }
    assert_eq!(wrap_angle(PI), PI);
    assert_eq!(wrap_angle(-PI), PI);
    assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
    assert!((wrap_angle(-3.0 * PI) - PI).abs() < 1e-12);
    assert!((wrap_angle(PI + 0.1) - (0.1 - PI)).abs() < 1e-12);
    assert!((wrap_angle(-PI - 0.1) - (PI - 0.1)).abs() < 1e-12);
}

/// Pd's conditional integration: with `&&` for `||`, one saturated motor kept both
/// integrators running. Drive A into saturation with C well inside its limit: the
/// integrators must stand still, so at zero error afterwards the torque is zero.
#[test]
fn pd_integrator_stops_when_either_motor_saturates() {
    let dt = 1.0 / 400.0;
    let mut pd = Pd::with_gains(
        Vector2::repeat(100.0),
        Vector2::zeros(),
        Vector2::repeat(50.0),
        Vector2::repeat(1.0),
        dt,
    )
    .unwrap();
    let at = |theta: Vector2<f64>| JointPoint {
        theta,
        omega: Vector2::zeros(),
        alpha: Vector2::zeros(),
    };
    let measured = JointState {
        theta: Vector2::zeros(),
        omega: Vector2::zeros(),
    };
    for _ in 0..50 {
        // A: 100 · 0.5 = 50 N m, saturated; C: 100 · 0.001 = 0.1 N m, not.
        let out = pd.step(&measured, &at(Vector2::new(0.5, 0.001))).unwrap();
        assert_eq!(out.saturated, [true, false]);
    }
    let out = pd.step(&measured, &at(Vector2::zeros())).unwrap();
    assert_eq!(
        out.torque,
        Vector2::zeros(),
        "the integrator ran while A saturated"
    );
    // And it does run with neither saturated: 10 steps of e = 0.001 give ki·e·10·dt.
    for _ in 0..10 {
        pd.step(&measured, &at(Vector2::new(0.001, 0.001))).unwrap();
    }
    let out = pd.step(&measured, &at(Vector2::zeros())).unwrap();
    let expected = 50.0 * 0.001 * 10.0 * dt;
    assert!((out.torque.x - expected).abs() < 1e-12, "{}", out.torque.x);
    assert!((out.torque.y - expected).abs() < 1e-12);
}

/// `Sign::as_i8` and `from_i8`: the values and the refusals, not just the round trip.
#[test]
fn sign_integer_forms() {
    assert_eq!(Sign::Negative.as_i8(), -1);
    assert_eq!(Sign::Positive.as_i8(), 1);
    assert_eq!(Sign::from_i8(-1), Some(Sign::Negative));
    assert_eq!(Sign::from_i8(1), Some(Sign::Positive));
    for s in [0, 2, -2, i8::MIN, i8::MAX] {
        assert_eq!(Sign::from_i8(s), None, "{s}");
    }
    assert_eq!(Sign::Negative.value::<f64>(), -1.0);
    // `Sign::of`: zero (either zero) counts as positive, anything below it as negative.
    for (x, s) in [
        (0.0, Sign::Positive),
        (-0.0, Sign::Positive),
        (1e-300, Sign::Positive),
        (-1e-300, Sign::Negative),
        (-2.5, Sign::Negative),
    ] {
        assert_eq!(Sign::of(x), s, "{x}");
    }
}

/// The `Display` impls name what went wrong: every variant's text is distinct and carries its
/// fields (a body replaced by an empty write survived before).
#[test]
fn display_texts_carry_their_fields() {
    let kinds = [
        SingularityKind::TypeIRight,
        SingularityKind::TypeILeft,
        SingularityKind::TypeII,
    ];
    let texts: Vec<String> = kinds.iter().map(|k| k.to_string()).collect();
    assert!(texts[0].contains("right") && texts[0].contains("theta2"));
    assert!(texts[1].contains("left") && texts[1].contains("theta4"));
    assert!(texts[2].contains("type II"));
    let e = Error::InvalidParameter {
        name: "l1",
        expected: "> 0",
        value: -2.5,
    };
    assert_eq!(
        e.to_string(),
        "parameter l1 = -2.5 is invalid: expected > 0"
    );
    assert!(
        Error::NonFinite { what: "omega" }
            .to_string()
            .starts_with("omega is not finite")
    );
    let h = |motor| {
        Error::HomingTimeout {
            motor,
            elapsed: 3.0,
        }
        .to_string()
    };
    assert!(h(0).contains("motor A") && h(1).contains("motor C") && h(0).contains("3.00 s"));
    let t = |motor| {
        Error::PathRefused {
            time: 0.25,
            cause: PathCause::TorqueLimit {
                motor,
                torque: 1.5,
                allowed: 0.8,
            },
        }
        .to_string()
    };
    assert!(t(0).contains("motor A needs 1.5000 N m") && t(1).contains("motor C"));
    assert!(t(0).contains("t = 0.2500 s") && t(0).contains("0.8000 N m allowed"));
    let s = Error::Singular {
        kind: SingularityKind::TypeII,
        measure: 0.01,
        margin: 0.05,
    }
    .to_string();
    assert!(s.contains("1.000e-2") && s.contains("5.000e-2") && s.contains("type II"));
    let all = [
        Error::ImpossibleGeometry.to_string(),
        Error::Unreachable.to_string(),
        Error::Infeasible {
            name: "ZZ1R",
            value: -1.0,
        }
        .to_string(),
    ];
    assert!(all[0].contains("impossible") && all[1].contains("unreachable"));
    assert!(all[2].contains("ZZ1R"));
}

/// `Circle::paper`: the paper's §4 circle, 0.1 m across at 0.3142 m/s about (0, 0.25) m,
/// starting at the bottom; and the phase arithmetic against its closed form: the quintic
/// ramp of length r adds half a ramp's worth of phase, `φ(t) = w (t - r/2)` at full speed,
/// `φ(r/2) = w r S(1/2) = 5 w r / 64` with half the speed there.
#[test]
fn paper_circle_and_its_phase() {
    let c = Circle::<f64>::paper(10.0);
    assert_eq!(c.center, Vector2::new(0.0, 0.25));
    assert_eq!(c.diameter, 0.1);
    assert_eq!(c.speed, 0.3142);
    assert_eq!(c.ramp, 0.5);
    assert_eq!(c.duration, 10.0);
    let w = 0.3142 * 2.0 / 0.1;
    assert!((c.rate() - w).abs() < 1e-12);
    let at = |phase: f64| c.center + 0.05 * Vector2::new(phase.cos(), phase.sin());
    let start = -core::f64::consts::FRAC_PI_2;
    // At rest at the bottom before and at the start.
    for t in [-1.0, 0.0] {
        let s = c.sample(t);
        assert!((s.p - Vector2::new(0.0, 0.2)).norm() < 1e-12);
        assert!(s.v.norm() < 1e-12);
    }
    let mid = c.sample(0.25);
    assert!((mid.p - at(start + w * 0.5 * 5.0 / 64.0)).norm() < 1e-12);
    assert!((mid.v.norm() - 0.5 * 0.3142).abs() < 1e-12);
    for t in [0.5, 1.0, 3.7, 9.5] {
        let s = c.sample(t);
        assert!((s.p - at(start + w * (t - 0.25))).norm() < 1e-12, "{t}");
        assert!((s.v.norm() - 0.3142).abs() < 1e-12, "{t}");
        // Uniform motion: centripetal acceleration v²/r toward the centre.
        let a_expected = -(s.p - c.center) * (w * w);
        assert!((s.a - a_expected).norm() < 1e-9, "{t}");
    }
    // The ramp down mirrors the ramp up: at rest at the end, with full-speed phase less r/2.
    let end = c.sample(10.0);
    assert!((end.p - at(start + w * (10.0 - 0.5))).norm() < 1e-12);
    assert!(end.v.norm() < 1e-12);
}

/// `Params::with_bars`: slender bars, centre of mass mid-link and `J = m l²/12`; the default
/// rig is the README's (d = 0.15 m, l = 0.20/0.25 m, 0.3/0.2 kg bars, 1e-4 kg m² rotors,
/// horizontal, frictionless, margin 1e-6).
#[test]
fn slender_bars_and_the_default_rig() {
    let p = Params::<f64>::with_bars([0.2, 0.3, 0.4, 0.5], 0.1, [1.0, 2.0, 3.0, 4.0]);
    let expect = [(1.0, 0.2), (2.0, 0.3), (3.0, 0.4), (4.0, 0.5)];
    for (link, (m, l)) in p.links.iter().zip(expect) {
        assert_eq!(link.mass, m);
        assert!((link.com - l / 2.0).abs() < 1e-15);
        assert!((link.inertia - m * l * l / 12.0).abs() < 1e-15);
    }
    assert_eq!((p.l1, p.l2, p.l3, p.l4, p.d), (0.2, 0.3, 0.4, 0.5, 0.1));
    assert_eq!(p.rotor, Vector2::zeros());
    assert_eq!(
        (p.payload, p.gravity, p.viscous),
        (0.0, Vector2::zeros(), Vector2::zeros())
    );
    let r = Params::<f64>::default_rig();
    assert_eq!(
        (r.l1, r.l2, r.l3, r.l4, r.d),
        (0.20, 0.25, 0.20, 0.25, 0.15)
    );
    for (link, (m, l)) in r
        .links
        .iter()
        .zip([(0.3, 0.2), (0.2, 0.25), (0.3, 0.2), (0.2, 0.25)])
    {
        assert_eq!(link.mass, m);
        assert!((link.com - l / 2.0).abs() < 1e-15);
        assert!((link.inertia - m * l * l / 12.0).abs() < 1e-15);
    }
    assert_eq!(r.rotor, Vector2::repeat(1e-4));
    assert_eq!(
        (r.gravity, r.viscous, r.coulomb),
        (Vector2::zeros(), Vector2::zeros(), Vector2::zeros())
    );
    assert_eq!((r.payload, r.margin), (0.0, 1e-6));
}

/// Computed torque's last resort: where neither the measured nor the desired configuration
/// assembles, the outer-loop feedback (no feed-forward) is scaled by each chain's inertia
/// about its motor at full stretch, `rotor + m1 l1²/3 + m2 (l1² + l1 l2 + l2²/3)` for slender
/// bars: 0.026267 kg m² on the default rig.
#[test]
fn computed_torque_fallback_uses_the_stretched_arm_inertia() {
    let rig = FiveBar::<f64>::default_rig();
    let mut ct = ComputedTorque::new(rig, Assembly::Negative, 50.0, 1.0, 100.0).unwrap();
    let (l1, l2, m1, m2) = (0.2, 0.25, 0.3, 0.2);
    let bound = 1e-4 + m1 * l1 * l1 / 3.0 + m2 * (l1 * l1 + l1 * l2 + l2 * l2 / 3.0);
    // θ1 = 0, θ3 = π: the elbows 0.55 m apart, more than l2 + l4 = 0.5 m.
    let desired = JointPoint {
        theta: Vector2::new(0.0, core::f64::consts::PI),
        omega: Vector2::new(0.5, -0.5),
        alpha: Vector2::new(30.0, -20.0),
    };
    let measured = JointState {
        theta: desired.theta + Vector2::new(0.01, -0.02),
        omega: Vector2::new(0.2, 0.1),
    };
    assert!(
        rig.forward_kinematics(measured.theta, Assembly::Negative)
            .is_err()
    );
    let out = ct.step(&measured, &desired).unwrap();
    let fb = Vector2::new(2500.0 * -0.01 + 100.0 * 0.3, 2500.0 * 0.02 + 100.0 * -0.6);
    assert!(out.degraded);
    assert!(
        (out.torque - fb * bound).norm() < 1e-12,
        "{out:?} vs {}",
        fb * bound
    );
}

/// Computed torque's degraded branches: measured within `guard` of type II, desired clear,
/// the model is evaluated at the desired configuration (checked against the reduced model
/// there, `M_a u + h_a`); measured just outside the guard, at the measured one, undegraded.
#[test]
fn computed_torque_degraded_branches_against_the_reduced_model() {
    let rig = FiveBar::<f64>::default_rig();
    let mut rng = common::Rng::new(0x5eed_00c7);
    let at = |q: &fivebar_core::Configuration<f64>, w: Vector2<f64>, u: Vector2<f64>| {
        let r = rig.reduced_model(q, w).unwrap();
        r.ma * u + r.ha
    };
    let mut checked = [0usize; 2];
    for _ in 0..40 {
        let near = common::sample_near(&mut rng, &rig, SingularityKind::TypeII, 0.005, 0.04);
        let asm = near.assembly();
        let qd = rig
            .forward_kinematics(near.theta_a + Vector2::new(0.05, -0.05), asm)
            .ok()
            .filter(|q| q.singularity().min().1 > 0.05 && q.assembly() == asm);
        let Some(qd) = qd else { continue };
        let mut ct = ComputedTorque::new(rig, asm, 50.0, 1.0, 1e6).unwrap();
        let d = JointPoint {
            theta: qd.theta_a,
            omega: Vector2::new(0.3, -0.2),
            alpha: Vector2::new(5.0, 2.0),
        };
        let m = JointState {
            theta: near.theta_a,
            omega: Vector2::new(0.1, 0.4),
        };
        let e = Vector2::new(
            wrap_angle(d.theta.x - m.theta.x),
            wrap_angle(d.theta.y - m.theta.y),
        );
        let u = d.alpha + e * 2500.0 + (d.omega - m.omega) * 100.0;
        let out = ct.step(&m, &d).unwrap();
        let measure = near.singularity().min().1;
        let (expected, degraded) = if measure < 0.02 {
            (at(&qd, d.omega, u), true)
        } else {
            (at(&near, m.omega, u), false)
        };
        assert_eq!(out.degraded, degraded, "measure {measure}");
        assert!(
            (out.torque - expected).norm() < 1e-9 * expected.norm().max(1.0),
            "measure {measure}: {} vs {expected}",
            out.torque
        );
        checked[usize::from(degraded)] += 1;
    }
    assert!(checked.iter().all(|&n| n >= 5), "{checked:?}");
}

/// Computed torque with finite but absurd measured rates: where the model at the measured
/// state overflows (the reduced model there refuses it), the law must fall back (degraded),
/// even when only one motor's torque overflowed; the torque stays within the limits.
#[test]
fn computed_torque_falls_back_when_either_model_torque_overflows() {
    let rig = FiveBar::<f64>::default_rig();
    let q = rig
        .ik_configuration(Vector2::new(0.01, 0.24), WorkingMode::OUTWARD)
        .unwrap();
    let mut ct = ComputedTorque::new(rig, q.assembly(), 50.0, 1.0, 1.0).unwrap();
    let d = JointPoint {
        theta: q.theta_a,
        omega: Vector2::zeros(),
        alpha: Vector2::zeros(),
    };
    let mut overflowed = 0;
    for e in 100..308 {
        for w in [
            Vector2::new(10f64.powi(e), 0.0),
            Vector2::new(0.0, -(10f64.powi(e))),
            Vector2::new(10f64.powi(e), 1.5 * 10f64.powi(e)),
        ] {
            let m = JointState {
                theta: q.theta_a,
                omega: w,
            };
            let out = ct.step(&m, &d).unwrap();
            assert!(out.torque.iter().all(|t| t.is_finite() && t.abs() <= 1.0));
            if rig.reduced_model(&q, w).is_err() {
                overflowed += 1;
                assert!(out.degraded, "rates {w}: {out:?}");
            }
        }
    }
    assert!(overflowed > 100, "{overflowed}");
}

#[test]
fn fuzz_wrap_angle_of_huge_angles_stays_in_range() {
    // The fuzzer's angle, then every decade to the float range, both signs, both precisions.
    let mut n = 0;
    let mut angles = vec![137_362_204_149_194_910.0_f64];
    for e in 10..=308 {
        for m in [1.0, 1.37, 3.3, 7.77] {
            angles.push(m * 10f64.powi(e));
        }
    }
    angles.push(f64::MAX);
    for a in angles.into_iter().filter(|a| a.is_finite()) {
        for a in [a, -a] {
            let w = wrap_angle(a);
            assert!(w > -PI && w <= PI, "wrap_angle({a}) = {w}");
            let a32 = a as f32;
            if a32.is_finite() {
                let w = wrap_angle(a32);
                assert!(
                    w > -std::f32::consts::PI && w <= std::f32::consts::PI,
                    "wrap_angle({a32}f32) = {w}"
                );
            }
            n += 1;
        }
    }
    // Below the limit the result is still the angle less whole turns (to the float spacing).
    let a = 1e12_f64;
    let w = wrap_angle(a);
    let turns = ((a - w) / TAU).round();
    assert!(
        ((a - w) - turns * TAU).abs() < 1e-3,
        "wrap_angle(1e12) = {w}"
    );
    assert!(n > 2000);
}

#[test]
fn fuzz_joint_point_with_overflowing_velocity_is_non_finite() {
    let rig = FiveBar::<f64>::default_rig();
    let p = Vector2::new(0.01, 0.24);
    for v in [
        Vector2::new(1e300, -1e300),
        Vector2::new(4.6e300, 0.0),
        Vector2::new(0.0, -1e200),
    ] {
        let x = fivebar_core::TaskPoint {
            p,
            v,
            a: Vector2::zeros(),
        };
        let r = rig.joint_point(&x, WorkingMode::OUTWARD);
        assert!(matches!(r, Err(Error::NonFinite { .. })), "v = {v}: {r:?}");
    }
    // A sane velocity still converts, and its rates are J⁻¹ v.
    let x = fivebar_core::TaskPoint {
        p,
        v: Vector2::new(0.3, -0.1),
        a: Vector2::new(1.0, 2.0),
    };
    let (j, q) = rig.joint_point(&x, WorkingMode::OUTWARD).unwrap();
    let back = rig.jacobian(&q).unwrap() * j.omega;
    assert!((back - x.v).norm() < 1e-12 && j.alpha.iter().all(|a| a.is_finite()));
}

#[test]
fn fuzz_subnormal_lengths_are_refused() {
    // The fuzzer's l2 (5.3e-315) made 1/l2 infinite, and its l1 = 5e-324 made IK return NaN.
    let names = ["l1", "l2", "l3", "l4"];
    for (i, name) in names.iter().enumerate() {
        for tiny in [5e-324, 5.30482535e-315] {
            let mut p = Params::<f64>::default_rig();
            match i {
                0 => p.l1 = tiny,
                1 => p.l2 = tiny,
                2 => p.l3 = tiny,
                _ => p.l4 = tiny,
            }
            let r = FiveBar::new(p);
            assert!(
                matches!(r, Err(Error::InvalidParameter { name: n, .. }) if n == *name),
                "{name} = {tiny}: {r:?}"
            );
        }
    }
    // A tiny but normal length is a valid (if odd) rig, and its IK is finite or refused.
    let mut p = Params::<f64>::default_rig();
    p.l1 = 1e-300;
    let rig = FiveBar::new(p).unwrap();
    for mode in WorkingMode::ALL {
        if let Ok(t) = rig.inverse_kinematics(Vector2::new(0.0, 0.25), mode) {
            assert!(t.iter().all(|x| x.is_finite()), "{t}");
        }
    }
}

#[test]
fn fuzz_inverse_kinematics_with_underflowing_chain_is_refused() {
    // l1 l2 underflows to zero although each length is normal: IK divided by it.
    let mut p = Params::<f64>::default_rig();
    p.l1 = 1e-300;
    p.l2 = 1e-10;
    p.d = 1e-300;
    p.l3 = 0.2;
    p.l4 = 0.2;
    let rig = FiveBar::new(p).unwrap();
    let mut refused = 0;
    for pt in [Vector2::new(0.0, 1e-10), Vector2::new(1e-11, 1e-10)] {
        for mode in WorkingMode::ALL {
            match rig.ik_configuration(pt, mode) {
                Ok(q) => assert!(q.e.iter().all(|e| e.iter().all(|x| x.is_finite()))),
                Err(Error::NonFinite { .. } | Error::Unreachable) => refused += 1,
                Err(e) => panic!("{e}"),
            }
        }
    }
    assert!(refused > 0);
}

#[test]
fn fuzz_huge_lengths_overflow_to_non_finite_not_nan() {
    // Lengths of 1e200: their squares overflow in both kinematics.
    let mut p = Params::<f64>::with_bars([1e200, 1e200, 1e200, 1e200], 1e200, [0.3, 0.2, 0.3, 0.2]);
    // The slender-bar inertias (m l² / 12) are infinite: refused as parameters.
    assert!(matches!(
        FiveBar::new(p),
        Err(Error::InvalidParameter { name: "J1", .. })
    ));
    // With the centres of mass at the joints (m c² overflows) the chain inertias do.
    for l in &mut p.links {
        l.inertia = 0.0;
    }
    assert!(matches!(FiveBar::new(p), Err(Error::NonFinite { .. })));
    // Point masses at the joints keep the inertias finite: the kinematics refuse.
    for l in &mut p.links {
        l.com = 0.0;
    }
    let rig = FiveBar::new(p).unwrap();
    let fk = rig.forward_kinematics(Vector2::new(1.2, 1.9), Assembly::Negative);
    assert!(matches!(fk, Err(Error::NonFinite { .. })), "{fk:?}");
    for mode in WorkingMode::ALL {
        let ik = rig.inverse_kinematics(Vector2::new(0.0, 1e200), mode);
        assert!(matches!(ik, Err(Error::NonFinite { .. })), "{ik:?}");
    }
}

#[test]
fn fuzz_overflowing_mass_properties_are_refused() {
    // m c² overflows for a mass of 1e300 at 1e10 m.
    let mut p = Params::<f64>::default_rig();
    p.links[0].mass = 1e300;
    p.links[0].com = 1e10;
    assert!(matches!(FiveBar::new(p), Err(Error::NonFinite { .. })));
    // J + m c² overflows although each term is finite.
    let mut p = Params::<f64>::default_rig();
    p.links[1].inertia = 1.7e308;
    p.links[1].com = 1e154;
    assert!(matches!(FiveBar::new(p), Err(Error::NonFinite { .. })));
    // Large but representable: accepted.
    let mut p = Params::<f64>::default_rig();
    p.links[3].mass = 1e100;
    assert!(FiveBar::new(p).is_ok());
}

#[test]
fn fuzz_adaptive_law_refuses_what_it_cannot_adapt_with() {
    use fivebar_core::AdaptiveComputedTorque;
    let rig = FiveBar::<f64>::default_rig();
    // kd² overflows: the rate Λ would be -inf.
    let r = AdaptiveComputedTorque::new(rig, Assembly::Negative, 2500.0, 1e200, 1.0, 0.0025);
    assert!(matches!(r, Err(Error::NonFinite { .. })), "{r:?}");
    let r = AdaptiveComputedTorque::with_gains(
        rig,
        Assembly::Negative,
        Vector2::new(2500.0, 2500.0),
        Vector2::new(100.0, 1e200),
        Vector2::new(1.0, 1.0),
        0.0025,
        false,
    );
    assert!(matches!(r, Err(Error::NonFinite { .. })), "{r:?}");
    // A prior whose base parameters overflow (ZZ4R = J2 / l2² and friends) while its chain
    // inertias are finite: the fuzzer's case had l2 = 5.3e-315, now refused up front.
    let mut p = Params::<f64>::default_rig();
    p.l2 = 1e-5;
    p.l1 = 0.2;
    p.links[1].inertia = 1e300;
    let prior = FiveBar::new(p).unwrap();
    let set = prior.base_set(false);
    assert!(prior.base_parameters(set).iter().any(|x| !x.is_finite()));
    let r = AdaptiveComputedTorque::new(prior, Assembly::Negative, 2500.0, 100.0, 1.0, 0.0025);
    assert!(matches!(r, Err(Error::NonFinite { .. })), "{r:?}");
    // The usual gains on the usual rig: finite rates and estimates.
    let a =
        AdaptiveComputedTorque::new(rig, Assembly::Negative, 2500.0, 100.0, 1.0, 0.0025).unwrap();
    assert!(
        a.lambda()
            .iter()
            .chain(a.base_parameters().iter())
            .all(|x| x.is_finite())
    );
    // Λ is the slower root of s² + kd s + kp (here a double root at 50).
    assert!((a.lambda() - Vector2::new(50.0, 50.0)).norm() < 1e-12);
}

#[test]
fn fuzz_path_checks_of_absurd_length_are_refused_not_hung() {
    use fivebar_core::{ExcitationCheck, FourierSeries, FourierTrajectory, PointToPoint};
    // The fuzzer's hang: a circle of 1e300 s checked every 0.02 s never finished (and in
    // f32 `t + step` stops growing long before the end).
    let rig = FiveBar::<f64>::default_rig();
    let r = fivebar_core::JointTrajectory::new(
        rig,
        Circle::paper(1e300),
        WorkingMode::OUTWARD,
        0.05,
        0.02,
    );
    assert!(
        matches!(
            r,
            Err(Error::InvalidParameter {
                name: "duration",
                ..
            })
        ),
        "{r:?}"
    );
    let rig32 = FiveBar::<f32>::default_rig();
    let r = fivebar_core::JointTrajectory::new(
        rig32,
        Circle::paper(1e9_f32),
        WorkingMode::OUTWARD,
        0.05,
        0.01,
    );
    assert!(matches!(
        r,
        Err(Error::InvalidParameter {
            name: "duration",
            ..
        })
    ));
    // One step past MAX_CHECK_STEPS (f64) is refused; a short hold is checked.
    let hold = |duration: f64| PointToPoint {
        start: Vector2::new(0.0, 0.25),
        end: Vector2::new(0.0, 0.25),
        duration,
    };
    let step = 1.0 / 1024.0;
    let ok = fivebar_core::JointTrajectory::new(rig, hold(1.0), WorkingMode::OUTWARD, 0.05, step);
    assert!(ok.is_ok(), "{ok:?}");
    let r = fivebar_core::JointTrajectory::new(
        rig,
        hold(fivebar_core::MAX_CHECK_STEPS * step + step),
        WorkingMode::OUTWARD,
        0.05,
        step,
    );
    assert!(matches!(
        r,
        Err(Error::InvalidParameter {
            name: "duration",
            ..
        })
    ));
    // Exactly MAX_CHECK_STEPS steps (1e7 / 1024 s is exact, and so is its ratio to the
    // step) passes the bound and is walked: here a point out of reach refuses it at its
    // first sample.
    let out = PointToPoint {
        start: Vector2::new(0.0, 5.0),
        end: Vector2::new(0.0, 5.0),
        duration: fivebar_core::MAX_CHECK_STEPS * step,
    };
    let r = fivebar_core::JointTrajectory::new(rig, out, WorkingMode::OUTWARD, 0.05, step);
    assert!(
        matches!(
            r,
            Err(Error::PathRefused {
                time: 0.0,
                cause: PathCause::Unreachable
            })
        ),
        "{r:?}"
    );
    // The excitation check likewise.
    let q = rig
        .ik_configuration(Vector2::new(0.0, 0.25), WorkingMode::OUTWARD)
        .unwrap();
    let series = FourierSeries::at_rest(q.theta_a, 1.0, 1e300, 0.0);
    let r = FourierTrajectory::new(
        rig,
        series,
        WorkingMode::OUTWARD,
        q.assembly(),
        ExcitationCheck::new(1.0),
    );
    assert!(
        matches!(
            r,
            Err(Error::InvalidParameter {
                name: "duration",
                ..
            })
        ),
        "{r:?}"
    );
    let series = FourierSeries::at_rest(q.theta_a, 1.0, 2.0, 0.5);
    let r = FourierTrajectory::new(
        rig,
        series,
        WorkingMode::OUTWARD,
        q.assembly(),
        ExcitationCheck::new(1.0),
    );
    assert!(r.is_ok(), "{r:?}");
}

#[test]
fn fuzz_integral_state_stays_finite_with_a_tiny_gain_and_a_huge_period() {
    use fivebar_core::ComputedTorqueIntegral;
    // The fuzzer's case (f32): Ki subnormal, so `limit / Ki` overflowed and the clamp let the
    // sum of e dt (dt = 3e38 s) reach infinity; every later step then refused its own
    // desired acceleration as non-finite.
    fn run<T: fivebar_core::nalgebra::RealField + Copy>(ki: T, dt: T) {
        let rig = FiveBar::<T>::default_rig();
        let q = rig
            .ik_configuration(
                Vector2::new(T::zero(), fivebar_core::nalgebra::convert(0.25)),
                WorkingMode::OUTWARD,
            )
            .unwrap();
        let z = Vector2::zeros();
        let mut law = ComputedTorqueIntegral::with_gains(
            rig,
            q.assembly(),
            z,
            z,
            Vector2::repeat(ki),
            Vector2::repeat(T::one()),
            dt,
        )
        .unwrap();
        let m = JointState {
            theta: q.theta_a,
            omega: z,
        };
        let d = JointPoint {
            theta: q.theta_a + Vector2::repeat(fivebar_core::nalgebra::convert(0.1)),
            omega: z,
            alpha: z,
        };
        for k in 0..50 {
            let out = law.step(&m, &d).unwrap_or_else(|e| panic!("step {k}: {e}"));
            assert!(
                out.torque
                    .iter()
                    .all(|t| t.is_finite() && t.abs() <= T::one())
            );
            let i = law.integral_term();
            assert!(i.iter().all(|x| x.is_finite()), "step {k}: {i:?}");
            // Still within the clamp: |Ki ∫e| <= integral_limit.
            assert!(i.x.abs() <= law.integral_limit.x && i.y.abs() <= law.integral_limit.y);
        }
    }
    run::<f32>(1e-40, 3e38);
    run::<f64>(1e-310, 1e308);
}

#[test]
fn fuzz_fourier_sample_between_checks_that_overflows_is_non_finite() {
    use fivebar_core::{ExcitationCheck, FourierSeries, FourierTrajectory, JointPath, Link};
    // The fuzzer's case (f32): a check step (750 s) longer than the path (5 s) samples only
    // the two rest ends, and a sine coefficient of 1e38 rad makes θ̈ = -ω² a overflow at
    // t = 0.5 s, which `sample` returned as Ok(inf).
    let link = |mass: f32, com: f32, inertia: f32| Link { mass, com, inertia };
    let mut p = Params::<f32>::default_rig();
    (p.l1, p.l2, p.l3, p.l4, p.d) = (0.20101318, 0.28349304, 0.25048828, 0.3362732, 0.14930786);
    p.links = [
        link(0.46241364, 0.16117553, 0.001),
        link(0.2, 0.125, 0.0004681174),
        link(0.29999176, 0.09999695, 0.0009999726),
        link(0.1999945, 0.124996185, 0.0016180198),
    ];
    p.payload_chain = fivebar_core::Chain::Left;
    p.gravity = Vector2::new(-0.1725769, -9.809851);
    p.viscous = Vector2::repeat(0.009999725);
    p.coulomb = Vector2::repeat(0.016893616);
    p.margin = 8.446808e-7;
    let rig = FiveBar::new(p).unwrap();
    let mut s = FourierSeries::at_rest(
        Vector2::new(1.1466908, 1.8322589),
        1.0614259,
        4.998764,
        0.9999725,
    );
    s.sin[0] = Vector2::new(-0.01370697, 1e38);
    s.sin[1] = Vector2::new(0.03082428, 0.0);
    s.cos[0] = Vector2::new(0.0, 316.22775);
    s.cos[1] = Vector2::new(0.010171508, 5623.413);
    let mut check = ExcitationCheck::new(1.0);
    check.torque_share = 0.9303479;
    check.step = 749.8942;
    let f =
        FourierTrajectory::new(rig, s, WorkingMode::OUTWARD, Assembly::Positive, check).unwrap();
    // The series itself overflows there (its own sum, by hand: ω² · 1e38 > f32::MAX).
    let w = 1.0614259_f32;
    assert!(!(w * w * 1e38_f32).is_finite() || !s.eval(0.49996948).alpha.y.is_finite());
    let r = f.sample(0.49996948);
    assert!(matches!(r, Err(Error::NonFinite { .. })), "{r:?}");
    // The rest ends are still sampled.
    let end = f.sample(0.0).unwrap();
    assert_eq!(end.theta, s.offset);
}

#[test]
fn fuzz_forward_kinematics_with_an_infinite_link_direction_is_non_finite() {
    use fivebar_core::Link;
    // The fuzzer's rig: lengths of 3.5e38 and l4 = 2.2e-308 (normal, so 1/l4 is finite);
    // P - D of 1e23 m divided by l4 made e4 infinite while P stayed finite.
    let link = |mass: f64, com: f64, inertia: f64| Link { mass, com, inertia };
    let mut p = Params::<f64>::default_rig();
    (p.l1, p.l2, p.l3, p.l4, p.d) = (3.5e38, 3.5e38, 3.5e38, 2.2251081917359755e-308, 3.5e38);
    p.links = [
        link(1.0, 1.75e38, 1.0208333333333334e76),
        link(1e-300, 1.75e38, 1.0208333333333333e-224),
        link(9.719819790881666e-231, 1.75e38, 9.922316036525034e-155),
        link(3.5e38, 1.112554095867988e-308, 0.0),
    ];
    p.rotor = Vector2::zeros();
    let rig = FiveBar::new(p).unwrap();
    let r = rig.forward_kinematics(Vector2::new(0.9, TAU), Assembly::Negative);
    assert!(matches!(r, Err(Error::NonFinite { .. })), "{r:?}");
    // On the default rig every field of a configuration is finite, so the check passes.
    let rig = FiveBar::<f64>::default_rig();
    let q = rig
        .forward_kinematics(Vector2::new(1.2, 1.9), Assembly::Negative)
        .unwrap();
    assert!(((q.p - q.b).norm() - 0.25).abs() < 1e-12 && (q.e[3].norm() - 1.0).abs() < 1e-12);
}

#[test]
fn fuzz_homing_offset_that_overflows_fails_the_run() {
    use fivebar_core::{Homing, HomingConfig, HomingPhase};
    // The fuzzer's runs reported offsets of ±inf: here the bound times the compliance
    // (1e300 N m · 1e10 rad/N m) overflows once motor A stalls at its stop.
    let mut cfg = HomingConfig::new(Vector2::new(-0.5, 3.5), [Sign::Positive; 2], 1e300);
    cfg.compliance = 1e10;
    let mut h = Homing::<f64>::new(cfg).unwrap();
    let reading = Vector2::<f64>::new(0.0, 0.0);
    let mut result = None;
    for k in 0..2000 {
        match h.step(reading, 0.0025) {
            Ok(out) => {
                assert!(out.torque.iter().all(|t| t.is_finite() && t.abs() <= 1e300));
                assert!(out.offsets.is_none(), "step {k}: {out:?}");
            }
            Err(e) => {
                result = Some(e);
                break;
            }
        }
    }
    let e = result.expect("the stall is reached");
    assert!(matches!(e, Error::NonFinite { .. }), "{e}");
    assert_eq!(h.phase(), HomingPhase::Failed);
    assert_eq!(h.step(reading, 0.0025), Err(e));
    assert_eq!(h.offsets(), None);
    // The same run with a finite product finds the offset: stop + bound·compliance - reading.
    let mut cfg = HomingConfig::new(Vector2::new(-0.5, 3.5), [Sign::Positive; 2], 1e3);
    cfg.compliance = 1e-3;
    let mut h = Homing::new(cfg).unwrap();
    for _ in 0..2000 {
        h.step(reading, 0.0025).unwrap();
        if h.phase() != HomingPhase::Approach(0) {
            break;
        }
    }
    assert_eq!(h.phase(), HomingPhase::BackOff(0));
}

#[test]
fn integral_state_stays_zero_under_a_zero_gain() {
    use fivebar_core::ComputedTorqueIntegral;
    // A mutant (`ki > 0` as `ki >= 0` in the clamp) let the state grow under a zero gain:
    // invisible until the (public) gain is raised, when the law would jump. The state is
    // the integral of the errors the law ran with while its gain was non-zero: none here.
    let rig = FiveBar::<f64>::default_rig();
    let q = rig
        .ik_configuration(Vector2::new(0.0, 0.25), WorkingMode::OUTWARD)
        .unwrap();
    let z = Vector2::zeros();
    let mut law = ComputedTorqueIntegral::with_gains(
        rig,
        q.assembly(),
        z,
        z,
        z,
        Vector2::repeat(1.0),
        0.0025,
    )
    .unwrap();
    let m = JointState {
        theta: q.theta_a,
        omega: z,
    };
    let d = JointPoint {
        theta: q.theta_a + Vector2::new(0.05, -0.05),
        omega: z,
        alpha: z,
    };
    for _ in 0..20 {
        let out = law.step(&m, &d).unwrap();
        assert!(!out.saturated[0] && !out.saturated[1] && !out.degraded);
    }
    law.ki = Vector2::repeat(1e3);
    assert_eq!(law.integral_term(), Vector2::zeros());
    // One step with the gain on integrates that step's error: Ki e dt.
    law.step(&m, &d).unwrap();
    let want = Vector2::new(0.05, -0.05) * (1e3 * 0.0025);
    assert!(
        (law.integral_term() - want).norm() < 1e-12,
        "{}",
        law.integral_term()
    );
}

#[test]
fn fuzz_singularity_measures_stay_within_one_in_f32() {
    // The fuzzer's case (f32, in a CI run): unequal link lengths, and rounding put the
    // left type I measure at 1.0000025, past the documented [0, 1].
    let mut p = fivebar_core::Params::<f32>::default_rig();
    p.l1 = 6.283_185_5;
    p.l2 = 6.283_185_5;
    p.l3 = 0.257_254_03;
    p.l4 = 0.25;
    p.d = 0.133_054_96;
    let rig = FiveBar::new(p).expect("a valid rig");
    let mut seen = 0;
    for t1 in [1.037_790_5_f32, 1.0, 1.1, 0.9] {
        for t3 in [-std::f32::consts::PI, -3.0, 3.0, 2.5] {
            let Ok(q) =
                rig.forward_kinematics(Vector2::new(t1, t3), fivebar_core::Assembly::Negative)
            else {
                continue;
            };
            seen += 1;
            let m = q.singularity();
            for v in [m.type1_right, m.type1_left, m.type2] {
                assert!((0.0..=1.0).contains(&v), "{m:?} at ({t1}, {t3})");
            }
        }
    }
    assert!(seen > 0, "no configuration assembled");
}

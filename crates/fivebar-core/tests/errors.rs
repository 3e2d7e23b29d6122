//! Bad input of every kind is an error value of the right variant, never a panic and never
//! NaN: non-finite numbers, unreachable points, singular configurations, bad parameters and
//! impossible geometry.

mod common;

use std::f64::consts::PI;

use common::{Rng, Worst, cases, each_case, rigs, sample_config, try_sample_near};
use fivebar_core::nalgebra::{Vector2, Vector4};
use fivebar_core::{
    Assembly, Configuration, Error, FiveBar, Link, Params, SingularityKind, TaskPoint, WorkingMode,
};

const NON_FINITE: [f64; 3] = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY];

/// Sets one named parameter.
fn set(p: &mut Params<f64>, name: &str, v: f64) {
    match name {
        "l1" => p.l1 = v,
        "l2" => p.l2 = v,
        "l3" => p.l3 = v,
        "l4" => p.l4 = v,
        "d" => p.d = v,
        "rotor_A" => p.rotor.x = v,
        "rotor_C" => p.rotor.y = v,
        "payload" => p.payload = v,
        "gravity_x" => p.gravity.x = v,
        "gravity_y" => p.gravity.y = v,
        "viscous_A" => p.viscous.x = v,
        "viscous_C" => p.viscous.y = v,
        "coulomb_A" => p.coulomb.x = v,
        "coulomb_C" => p.coulomb.y = v,
        "margin" => p.margin = v,
        _ => {
            // m1..m4, c1..c4, J1..J4: the link by its digit.
            let l: &mut Link<f64> = &mut p.links[usize::from(name.as_bytes()[1] - b'1')];
            match name.as_bytes()[0] {
                b'm' => l.mass = v,
                b'c' => l.com = v,
                b'J' => l.inertia = v,
                _ => panic!("unknown parameter {name}"),
            }
        }
    }
}

/// Every parameter with values it must refuse and values it must accept (besides those of
/// the base rig).
fn parameter_table() -> Vec<(&'static str, Vec<f64>, Vec<f64>)> {
    let positive = || vec![-0.1, 0.0, -0.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
    let nonneg = || vec![-1e-3, -1e300, f64::NAN, f64::INFINITY];
    let finite = || vec![f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
    let mut t: Vec<(&'static str, Vec<f64>, Vec<f64>)> = vec![];
    for n in ["l1", "l2", "l3", "l4"] {
        t.push((n, positive(), vec![]));
    }
    t.push(("d", nonneg(), vec![0.0]));
    for n in ["m1", "m2", "m3", "m4"] {
        t.push((n, positive(), vec![1e-6]));
    }
    for n in ["c1", "c2", "c3", "c4"] {
        t.push((n, finite(), vec![-0.05, 0.0]));
    }
    for n in ["J1", "J2", "J3", "J4"] {
        t.push((n, nonneg(), vec![0.0]));
    }
    for n in [
        "rotor_A",
        "rotor_C",
        "payload",
        "viscous_A",
        "viscous_C",
        "coulomb_A",
        "coulomb_C",
    ] {
        t.push((n, nonneg(), vec![0.0]));
    }
    for n in ["gravity_x", "gravity_y"] {
        t.push((n, finite(), vec![-9.81, 0.0]));
    }
    t.push((
        "margin",
        vec![0.0, 1.0, -0.1, 1.5, f64::NAN, f64::INFINITY],
        vec![0.5, 1e-12],
    ));
    t
}

/// Each parameter, set to each bad value on an otherwise valid rig, is refused with its
/// own name and the value given; the valid edge values are accepted.
#[test]
fn every_bad_parameter_is_named() {
    let mut n = 0;
    // The default rig is built without validation: it must pass it.
    assert_eq!(
        FiveBar::new(Params::<f64>::default_rig()),
        Ok(FiveBar::default_rig())
    );
    let bases = [*FiveBar::default_rig().params(), common::asym_params()];
    for base in bases {
        assert!(FiveBar::new(base).is_ok());
        for (name, bad, good) in parameter_table() {
            for v in bad {
                let mut p = base;
                set(&mut p, name, v);
                match FiveBar::new(p) {
                    Err(Error::InvalidParameter {
                        name: got, value, ..
                    }) => {
                        assert_eq!(got, name, "{name} = {v} reported as {got}");
                        assert!(
                            value == v || (value.is_nan() && v.is_nan()),
                            "{name}: value {value} for {v}"
                        );
                    }
                    other => panic!("{name} = {v}: expected InvalidParameter, got {other:?}"),
                }
                if name == "margin" {
                    assert!(matches!(
                        FiveBar::new(base).unwrap().with_margin(v),
                        Err(Error::InvalidParameter { name: "margin", .. })
                    ));
                }
                n += 1;
            }
            for v in good {
                let mut p = base;
                set(&mut p, name, v);
                assert!(FiveBar::new(p).is_ok(), "{name} = {v} refused");
            }
        }
    }
    eprintln!("[property] bad parameters: {n} cases, each refused with its name (tol: exact)");
}

/// Whether some motor angles close the loop, by the test's own reasoning: |B - C| ranges
/// over [|d - l1|, d + l1] and, for each such distance, |B - D| over [|r - l3|, r + l3].
/// Returns `None` when the answer is within `eps` of the boundary.
fn own_can_assemble(p: &Params<f64>, eps: f64) -> Option<bool> {
    let (rmin, rmax) = ((p.d - p.l1).abs(), p.d + p.l1);
    let near = if p.l3 < rmin {
        rmin - p.l3
    } else if p.l3 > rmax {
        p.l3 - rmax
    } else {
        0.0
    };
    let far = rmax + p.l3;
    let (lo, hi) = ((p.l2 - p.l4).abs(), p.l2 + p.l4);
    // The loop closes iff the interval [near, far] meets (lo, hi) with some room.
    let room = far.min(hi) - near.max(lo);
    if room.abs() < eps {
        None
    } else {
        Some(room > 0.0)
    }
}

/// Random geometries: FiveBar::new refuses exactly those that can never assemble, and on
/// those it accepts, some motor angles do assemble.
#[test]
fn impossible_geometry_is_refused() {
    let mut w = Worst::new("FiveBar::new vs own assembly test (mismatches)", 0.0);
    let mut rng = Rng::new(81);
    let (mut refused, mut accepted) = (0, 0);
    for _ in 0..cases() {
        let mut p = *FiveBar::default_rig().params();
        p.l1 = rng.log_uniform(0.01, 1.0);
        p.l2 = rng.log_uniform(0.01, 1.0);
        p.l3 = rng.log_uniform(0.01, 1.0);
        p.l4 = rng.log_uniform(0.01, 1.0);
        p.d = if rng.below(8) == 0 {
            0.0
        } else {
            rng.log_uniform(0.01, 2.0)
        };
        let Some(own) = own_can_assemble(&p, 1e-9) else {
            w.count();
            continue;
        };
        let lib = FiveBar::new(p);
        match (&lib, own) {
            (Err(Error::ImpossibleGeometry), false) => refused += 1,
            (Ok(_), true) => accepted += 1,
            _ => {}
        }
        let ok = matches!(
            (&lib, own),
            (Err(Error::ImpossibleGeometry), false) | (Ok(_), true)
        );
        w.record(if ok { 0.0 } else { 1.0 }, || {
            format!("{p:?}: {lib:?}, own {own}")
        });
    }
    eprintln!("  random geometries: {accepted} accepted, {refused} impossible");
    assert!(accepted > cases() / 10 && refused > cases() / 10);
    // A clear example each way.
    let mut p = *FiveBar::default_rig().params();
    p.d = 1.5;
    assert_eq!(FiveBar::new(p), Err(Error::ImpossibleGeometry));
    let mut p = *FiveBar::default_rig().params();
    (p.l1, p.l2, p.l3, p.l4, p.d) = (0.01, 1.0, 0.01, 0.01, 0.01);
    assert_eq!(FiveBar::new(p), Err(Error::ImpossibleGeometry));
    w.finish();
}

/// Non-finite inputs to every function that takes numbers are NonFinite.
#[test]
fn non_finite_inputs_are_non_finite_errors() {
    let mut n = 0;
    for (name, rig) in rigs() {
        let q = rig
            .ik_configuration(Vector2::new(0.0, 0.25), WorkingMode::OUTWARD)
            .unwrap();
        let z = Vector2::zeros();
        for bad in NON_FINITE {
            for k in 0..2 {
                let mut v = Vector2::new(0.1, -0.2);
                v[k] = bad;
                let nf = |r: Result<(), Error>| matches!(r, Err(Error::NonFinite { .. }));
                let checks = [
                    nf(rig.forward_kinematics(v, Assembly::Negative).map(drop)),
                    nf(rig.forward_kinematics(v, Assembly::Positive).map(drop)),
                    nf(rig.inverse_kinematics(v, WorkingMode::OUTWARD).map(drop)),
                    nf(rig.ik_configuration(v, WorkingMode::ALL[3]).map(drop)),
                    nf(rig.w_bias(&q, v).map(drop)),
                    nf(rig.jacobian_bias(&q, v).map(drop)),
                    nf(rig.joint_velocities(&q, v).map(drop)),
                    nf(rig.inverse_dynamics(&q, v, z).map(drop)),
                    nf(rig.inverse_dynamics(&q, z, v).map(drop)),
                    nf(rig.reduced_model(&q, v).map(drop)),
                    nf(rig.forward_dynamics(&q, v, z).map(drop)),
                    nf(rig.forward_dynamics(&q, z, v).map(drop)),
                    nf(rig
                        .serial_dynamics(&q, Vector4::new(0.0, v.x, v.y, 0.0))
                        .map(drop)),
                    nf(rig
                        .joint_point(&TaskPoint { p: v, v: z, a: z }, WorkingMode::OUTWARD)
                        .map(drop)),
                    nf(rig
                        .joint_point(&TaskPoint { p: q.p, v, a: z }, WorkingMode::OUTWARD)
                        .map(drop)),
                    nf(rig
                        .joint_point(&TaskPoint { p: q.p, v: z, a: v }, WorkingMode::OUTWARD)
                        .map(drop)),
                ];
                for (i, ok) in checks.iter().enumerate() {
                    assert!(ok, "{name}: check {i} with {v:?} is not NonFinite");
                }
                n += checks.len();
            }
        }
    }
    eprintln!("[property] non-finite inputs: {n} cases, all NonFinite (tol: exact)");
}

/// Reachability: IK succeeds exactly for points both chains reach (the test's own annulus
/// test), FK exactly for motor angles whose elbows are within reach of each other; the
/// results are finite.
#[test]
fn unreachable_points_and_angles_are_unreachable() {
    let mut w = Worst::new("IK/FK Ok vs own reachability (mismatches)", 0.0);
    let (mut ik_un, mut fk_un) = (0, 0);
    each_case(82, cases(), true, |rng, rig, name| {
        let pr = rig.params();
        let p = match rng.below(3) {
            0 => rng.vec2(-1.0, 1.0),
            1 => rng.vec2(-0.1, 0.1),
            _ => rng.vec2(-1e6, 1e6),
        };
        let ra = (p - rig.a()).norm();
        let rc = (p - rig.c()).norm();
        let inside = |r: f64, a: f64, b: f64| r >= (a - b).abs() && r <= a + b;
        let near =
            |r: f64, a: f64, b: f64| (r - (a - b).abs()).abs() < 1e-12 || (r - a - b).abs() < 1e-12;
        let mode = rng.mode();
        let ik = rig.ik_configuration(p, mode);
        let mut bad = 0.0;
        if !(near(ra, pr.l1, pr.l2) || near(rc, pr.l3, pr.l4)) {
            let own = inside(ra, pr.l1, pr.l2) && inside(rc, pr.l3, pr.l4);
            match (&ik, own) {
                (Ok(q), true) => {
                    if !(q.theta().iter().all(|x| x.is_finite()) && (q.p - p).amax() == 0.0) {
                        bad = 1.0;
                    }
                }
                (Err(Error::Unreachable), false) => ik_un += 1,
                _ => bad = 1.0,
            }
        }
        let th = rng.vec2(-PI, PI);
        let b = rig.a() + common::unit(th.x) * pr.l1;
        let d = rig.c() + common::unit(th.y) * pr.l3;
        let s = (b - d).norm();
        let (lo, hi) = ((pr.l2 - pr.l4).abs(), pr.l2 + pr.l4);
        if (s - lo).abs() > 1e-12 && (s - hi).abs() > 1e-12 {
            let own = s > lo && s < hi;
            match (rig.forward_kinematics(th, rng.assembly()), own) {
                (Ok(q), true) => {
                    if !q.theta().iter().chain(q.p.iter()).all(|x| x.is_finite()) {
                        bad = 1.0;
                    }
                }
                (Err(Error::Unreachable), false) => fk_un += 1,
                _ => bad = 1.0,
            }
        }
        w.record(bad, || format!("{name} p = {p:?}, theta = {th:?}"));
    });
    eprintln!("  unreachable: {ik_un} IK points, {fk_un} FK angle pairs");
    assert!(ik_un > cases() / 2 && fk_un > cases() / 20);
    w.finish();
}

/// What a function guarded by one singularity kind should say at a configuration.
fn expect_guard(r: Result<bool, Error>, kind: SingularityKind, measure: f64, margin: f64) -> bool {
    if measure < margin {
        matches!(r, Err(Error::Singular { kind: k, measure: m, margin: g })
            if k == kind && m == measure && g == margin)
    } else {
        matches!(r, Ok(true))
    }
}

fn finite<const R: usize, const C: usize>(m: fivebar_core::nalgebra::SMatrix<f64, R, C>) -> bool {
    m.iter().all(|x| x.is_finite())
}

/// With a random margin, every guarded function refuses a configuration whose measure is
/// below the margin with Singular (its kind, the measure, the margin), and returns finite
/// values at or above it.
#[test]
fn singular_configurations_are_refused_below_the_margin() {
    let mut w = Worst::new("guarded functions vs measure < margin (mismatches)", 0.0);
    let mut refusals = 0;
    each_case(83, cases(), true, |rng, rig, name| {
        let margin = rng.log_uniform(1e-4, 0.3);
        let rig = rig.with_margin(margin).unwrap();
        let kinds = [
            SingularityKind::TypeII,
            SingularityKind::TypeIRight,
            SingularityKind::TypeILeft,
        ];
        // Configurations spread around the margin of one kind, or anywhere.
        let k = rng.below(4);
        let q: Configuration<f64> = kinds
            .get(k)
            .and_then(|&kind| {
                try_sample_near(
                    rng,
                    &rig,
                    kind,
                    margin / 3.0,
                    (margin * 3.0).min(1.0),
                    10_000,
                )
            })
            .unwrap_or_else(|| sample_config(rng, &rig, 0.0));
        let s = q.singularity();
        let (w_, a, t) = (
            rng.vec2(-5.0, 5.0),
            rng.vec2(-50.0, 50.0),
            rng.vec2(-1.0, 1.0),
        );
        let ii = |r: Result<bool, Error>| expect_guard(r, SingularityKind::TypeII, s.type2, margin);
        let mut ok = [
            ii(rig.jacobian(&q).map(finite)),
            ii(rig.passive_jacobian(&q).map(finite)),
            ii(rig.w_matrix(&q).map(finite)),
            ii(rig.w_bias(&q, w_).map(finite)),
            ii(rig.jacobian_bias(&q, w_).map(finite)),
            ii(rig.joint_velocities(&q, w_).map(finite)),
            ii(rig.inverse_dynamics(&q, w_, a).map(finite)),
            ii(rig
                .reduced_model(&q, w_)
                .map(|m| finite(m.ma) && finite(m.ha))),
            ii(rig.forward_dynamics(&q, w_, t).map(finite)),
        ]
        .to_vec();
        // J⁻¹ checks the right chain first.
        let ji = rig.inverse_jacobian(&q).map(finite);
        ok.push(if s.type1_right < margin {
            expect_guard(ji, SingularityKind::TypeIRight, s.type1_right, margin)
        } else {
            expect_guard(ji, SingularityKind::TypeILeft, s.type1_left, margin)
        });
        // The serial arms have no singularity of their own.
        ok.push(
            rig.serial_dynamics(&q, rng.vec2(-5.0, 5.0).push(0.3).push(-0.2))
                .is_ok_and(|sd| finite(sd.m0) && finite(sd.v0) && finite(sd.g0)),
        );
        refusals += usize::from(s.min().1 < margin);
        let bad = ok.iter().filter(|x| !**x).count();
        w.record(bad as f64, || {
            format!("{name} margin {margin}, {s:?}, checks {ok:?}")
        });
    });
    eprintln!("  configurations below the margin: {refusals}");
    assert!(refusals > cases() / 10);
    w.finish();
}

/// Exactly singular configurations with the default margin: a fully stretched chain, links
/// 2 and 4 exactly aligned, elbows B and D at the same point.
#[test]
fn exactly_singular_configurations() {
    // Fully stretched right chain: P straight above A at l1 + l2 (exact in binary).
    let p = Params::with_bars([0.25, 0.25, 0.3, 0.3], 0.1, [0.3, 0.2, 0.3, 0.2]);
    let rig = FiveBar::new(p).unwrap();
    let q = rig
        .ik_configuration(Vector2::new(0.05, 0.5), WorkingMode::OUTWARD)
        .unwrap();
    assert!(matches!(
        rig.inverse_jacobian(&q),
        Err(Error::Singular {
            kind: SingularityKind::TypeIRight,
            ..
        })
    ));
    let x = TaskPoint {
        p: q.p,
        v: Vector2::zeros(),
        a: Vector2::zeros(),
    };
    assert!(matches!(
        rig.joint_point(&x, WorkingMode::OUTWARD),
        Err(Error::Singular { .. })
    ));

    // Coaxial motors, links 1 and 3 opposite and 2 and 4 in line: |B - D| = l2 + l4.
    let p = Params::with_bars([0.25; 4], 0.0, [0.3, 0.2, 0.3, 0.2]);
    let rig = FiveBar::new(p).unwrap();
    for asm in [Assembly::Negative, Assembly::Positive] {
        let q = rig.forward_kinematics(Vector2::new(0.0, PI), asm).unwrap();
        assert!(q.singularity().type2 < 1e-6);
        for r in [
            rig.jacobian(&q).map(drop),
            rig.passive_jacobian(&q).map(drop),
            rig.inverse_dynamics(&q, Vector2::zeros(), Vector2::zeros())
                .map(drop),
            rig.forward_dynamics(&q, Vector2::zeros(), Vector2::zeros())
                .map(drop),
        ] {
            assert!(
                matches!(
                    r,
                    Err(Error::Singular {
                        kind: SingularityKind::TypeII,
                        ..
                    })
                ),
                "{r:?}"
            );
        }
    }
    // Coaxial motors and equal proximal links at the same angle: B = D.
    for t in [0.3, -2.0, PI] {
        assert!(matches!(
            rig.forward_kinematics(Vector2::new(t, t), Assembly::Negative),
            Err(Error::Singular {
                kind: SingularityKind::TypeII,
                ..
            })
        ));
    }
}

/// Wild but finite inputs (angles up to 1e300, points up to 1e300, rates up to 1e6 rad/s)
/// never panic and never give NaN: each call is an error or finite.
#[test]
fn wild_finite_inputs_give_errors_or_finite_values() {
    let mut w = Worst::new(
        "wild inputs: calls returning Ok with a non-finite value",
        0.0,
    );
    let mut rng = Rng::new(84);
    for (name, rig) in rigs() {
        for _ in 0..cases() {
            let s = |rng: &mut Rng| if rng.coin() { 1.0 } else { -1.0 };
            let big = |rng: &mut Rng| s(rng) * rng.log_uniform(1e-300, 1e300);
            let th = Vector2::new(big(&mut rng), big(&mut rng));
            let p = Vector2::new(big(&mut rng), big(&mut rng));
            let rate = |rng: &mut Rng| {
                Vector2::new(
                    s(rng) * rng.log_uniform(1e-9, 1e6),
                    s(rng) * rng.log_uniform(1e-9, 1e6),
                )
            };
            let (v, a) = (rate(&mut rng), rate(&mut rng));
            let mut bad = 0;
            let mut check = |r: Result<bool, Error>| {
                if matches!(r, Ok(false)) {
                    bad += 1;
                }
            };
            check(rig.inverse_kinematics(p, rng.mode()).map(finite));
            if let Ok(q) = rig.forward_kinematics(th, rng.assembly()) {
                check(Ok(finite(q.p) && finite(q.theta())));
                check(rig.jacobian(&q).map(finite));
                check(rig.inverse_jacobian(&q).map(finite));
                check(rig.w_bias(&q, v).map(finite));
                check(rig.jacobian_bias(&q, v).map(finite));
                check(rig.inverse_dynamics(&q, v, a).map(finite));
                check(rig.forward_dynamics(&q, v, a).map(finite));
                check(
                    rig.joint_point(&TaskPoint { p: q.p, v, a }, q.working_mode())
                        .map(|(j, _)| finite(j.omega) && finite(j.alpha)),
                );
            }
            w.record(f64::from(bad), || {
                format!("{name} theta {th:?} p {p:?} v {v:?} a {a:?}")
            });
        }
    }
    w.finish();
}

/// Angles beyond `wrap_limit` (where their sine, cosine and wrapped value are rounding) are
/// refused wherever an angle is read: forward kinematics, a control step's measured and
/// desired angles, the tracking observer; angles up to the limit are accepted.
#[test]
fn angles_too_large_to_mean_anything_are_refused() {
    use fivebar_core::{Controller, JointPoint, JointState, Pd, TrackingObserver, wrap_limit};
    let rig = FiveBar::default_rig();
    let theta = rig
        .inverse_kinematics(Vector2::new(0.01, 0.25), WorkingMode::OUTWARD)
        .unwrap();
    let limit = wrap_limit::<f64>();
    let refused = |r: Result<(), Error>, name: &str, value: f64| match r {
        Err(Error::InvalidParameter {
            name: n, value: v, ..
        }) => {
            assert_eq!((n, v), (name, value));
        }
        other => panic!("{name} = {value}: {other:?}"),
    };
    // The largest accepted angle is one whose value is still a multiple of 2 pi away from
    // theta: accepted, and the configuration the same to within float spacing at the limit.
    let turns = (limit / (2.0 * PI)).floor() * 2.0 * PI;
    let far = rig.forward_kinematics(theta + Vector2::new(turns, 0.0), Assembly::Negative);
    let near = rig.forward_kinematics(theta, Assembly::Negative).unwrap();
    assert!((far.unwrap().p - near.p).amax() < 1e-2);
    for big in [1.01 * limit, -1e300, 1e300] {
        let th = Vector2::new(theta.x, big);
        refused(
            rig.forward_kinematics(th, Assembly::Negative).map(|_| ()),
            "theta_a",
            big,
        );
        let mut pd = Pd::with_gains(
            Vector2::repeat(2.0),
            Vector2::repeat(0.1),
            Vector2::zeros(),
            Vector2::repeat(1.0),
            0.0025,
        )
        .unwrap();
        let m = JointState {
            theta: th,
            omega: Vector2::zeros(),
        };
        let d = JointPoint {
            theta,
            omega: Vector2::zeros(),
            alpha: Vector2::zeros(),
        };
        refused(pd.step(&m, &d).map(|_| ()), "measured theta", big);
        let m = JointState {
            theta,
            omega: Vector2::zeros(),
        };
        let d = JointPoint { theta: th, ..d };
        refused(pd.step(&m, &d).map(|_| ()), "desired theta", big);
        let mut obs = TrackingObserver::new(0.0025, 100.0).unwrap();
        refused(obs.update(th).map(|_| ()), "theta", big);
        refused(obs.reset_to(th, Vector2::zeros()), "theta", big);
        let dirs = [fivebar_core::Sign::Positive; 2];
        let far_stop = fivebar_core::HomingConfig::new(th, dirs, 0.3);
        refused(
            fivebar_core::Homing::new(far_stop).map(|_| ()),
            "stop_angle",
            big,
        );
        let stops = fivebar_core::HomingConfig::new(Vector2::new(0.5, -0.5), dirs, 0.3);
        let mut homing = fivebar_core::Homing::new(stops).unwrap();
        refused(homing.step(th, 0.0025).map(|_| ()), "reading", big);
    }
}

/// The crate's range checks, which every setting of the core, the simulator and the fits
/// goes through, accept exactly their ranges (each written out here on its own), keep the
/// value, and refuse with the parameter's name, the range and the value; in f32 too.
#[test]
fn range_checks_accept_exactly_their_ranges() {
    use fivebar_core::{
        finite_value, fraction, nonnegative, open_fraction, positive, unit_interval,
    };
    type Check = fn(&'static str, f64) -> Result<f64, Error>;
    type Inside = fn(f64) -> bool;
    let checks: [(Check, &str, Inside); 6] = [
        (finite_value, "a finite value", |v| v.abs() < f64::INFINITY),
        (positive, "a finite value > 0", |v| {
            0.0 < v && v < f64::INFINITY
        }),
        (nonnegative, "a finite value >= 0", |v| {
            (0.0..f64::INFINITY).contains(&v)
        }),
        (fraction, "a value in [0, 1)", |v| (0.0..1.0).contains(&v)),
        (open_fraction, "a value in (0, 1)", |v| 0.0 < v && v < 1.0),
        (unit_interval, "a value in [0, 1]", |v| {
            (0.0..=1.0).contains(&v)
        }),
    ];
    let values = [
        f64::NAN,
        f64::NEG_INFINITY,
        -1.0,
        -f64::MIN_POSITIVE,
        -0.0,
        0.0,
        5e-324,
        0.5,
        1.0 - f64::EPSILON / 2.0,
        1.0,
        1.0 + f64::EPSILON,
        1e300,
        f64::MAX,
        f64::INFINITY,
    ];
    for (check, range, inside) in checks {
        for v in values {
            match check("x", v) {
                Ok(kept) => {
                    assert!(inside(v), "{range}: {v} accepted");
                    assert_eq!(kept.to_bits(), v.to_bits());
                }
                Err(Error::InvalidParameter {
                    name,
                    expected,
                    value,
                }) => {
                    assert!(!inside(v), "{range}: {v} refused");
                    assert_eq!((name, expected), ("x", range));
                    assert!(value.to_bits() == v.to_bits() || v.is_nan() && value.is_nan());
                }
                Err(other) => panic!("{range}: {v}: {other:?}"),
            }
        }
    }
    // The same bounds in f32.
    assert!(positive("x", f32::MIN_POSITIVE).is_ok() && positive("x", 0.0f32).is_err());
    assert!(fraction("x", 0.999_999_94f32).is_ok() && fraction("x", 1.0f32).is_err());
}

/// One path cause of each kind.
fn every_cause() -> [fivebar_core::PathCause; 6] {
    use fivebar_core::PathCause;
    [
        PathCause::Unreachable,
        PathCause::Singular {
            kind: SingularityKind::TypeII,
            measure: 0.01,
            margin: 0.05,
        },
        PathCause::AssemblyChange,
        PathCause::NonFinite,
        PathCause::ModeChange,
        PathCause::TorqueLimit {
            motor: 1,
            torque: 0.9,
            allowed: 0.6,
        },
    ]
}

/// The serde form tags a cause by the name `PathCause::name` gives (two spellings that must
/// agree: the derive's `rename_all` and the match), and writes a kind as its name: the
/// Python exceptions' `cause` and `kind`.
#[cfg(feature = "serde")]
#[test]
fn the_serde_form_names_causes_and_kinds_as_name_does() {
    for cause in every_cause() {
        let form = serde_json::to_value(cause).expect("a cause serializes");
        assert_eq!(form["cause"], cause.name(), "{form}");
    }
    for kind in SingularityKind::ALL {
        assert_eq!(serde_json::to_value(kind).expect("serializes"), kind.name());
    }
    // A motor is named as the conventions name it and as the message does: index 0 is
    // the motor at A (θ1), 1 the one at C (θ3).
    let homing = fivebar_core::Error::HomingTimeout {
        motor: 0,
        elapsed: 1.0,
    };
    let refused = fivebar_core::Error::PathRefused {
        time: 0.5,
        cause: every_cause()[5],
    };
    for (e, motor) in [(homing, "A"), (refused, "C")] {
        let form = serde_json::to_value(e).expect("an error serializes");
        let fields = form
            .as_object()
            .and_then(|v| v.values().next())
            .expect("a variant");
        let named = fields.get("motor").or_else(|| fields["cause"].get("motor"));
        assert_eq!(named, Some(&serde_json::json!(motor)), "{form}");
        assert!(e.to_string().contains(&format!("motor {motor} ")), "{e}");
    }
}

#[test]
fn names_for_programs_are_distinct_and_read_back() {
    use fivebar_core::{Compensation, HomingPhase};
    let kinds = SingularityKind::ALL.map(|k| k.name());
    // The fields of `Singularity`, in its order (docs/conventions.md, "Singularities").
    assert_eq!(kinds, ["type1_right", "type1_left", "type2"]);
    let causes = every_cause().map(|c| c.name());
    // The documented names (PathCause::name), which the Python module's `cause` carries.
    let documented = [
        "unreachable",
        "singular",
        "assembly_change",
        "non_finite",
        "mode_change",
        "torque_limit",
    ];
    assert_eq!(causes, documented);
    for c in Compensation::ALL {
        assert_eq!(Compensation::from_name(c.name()), Some(c));
    }
    assert_eq!(Compensation::from_name("Dynamics"), None);
    assert_eq!(Compensation::from_name(""), None);
    let phases = [
        HomingPhase::Approach(0),
        HomingPhase::BackOff(0),
        HomingPhase::Approach(1),
        HomingPhase::BackOff(1),
        HomingPhase::Done,
        HomingPhase::Failed,
    ]
    .map(|p| p.name());
    for (i, a) in phases.iter().enumerate() {
        assert!(phases[i + 1..].iter().all(|b| a != b), "{a} twice");
    }
}

#[test]
fn messages_show_numbers_short_and_exact() {
    use fivebar_core::Shown;
    // Ordinary values as Rust writes them.
    for (v, text) in [
        (0.5, "0.5"),
        (-3.0, "-3"),
        (0.0, "0"),
        (4294967296.0, "4294967296"),
        (1e-5, "0.00001"),
        (f64::NAN, "NaN"),
        (f64::NEG_INFINITY, "-inf"),
    ] {
        assert_eq!(Shown(v).to_string(), text);
    }
    assert_eq!(Shown(1e200).to_string(), "1e200");
    assert_eq!(Shown(-2.5e-9).to_string(), "-2.5e-9");
    // Every finite value reads back exactly, in at most 24 characters (a sign, 17
    // significant digits, a point and an exponent of four).
    let mut rng = Rng::new(71);
    for _ in 0..20_000 {
        // Random bits: every exponent, subnormals too.
        let v = f64::from_bits(rng.next_u64());
        if !v.is_finite() {
            continue;
        }
        let text = Shown(v).to_string();
        assert_eq!(text.parse::<f64>(), Ok(v), "{text}");
        assert!(text.len() <= 24, "{text}");
    }
    // In an error's message.
    let e = fivebar_core::Error::InvalidParameter {
        name: "natural_frequency",
        expected: "a value with finite gains",
        value: 1e200,
    };
    assert_eq!(
        e.to_string(),
        "parameter natural_frequency = 1e200 is invalid: expected a value with finite gains"
    );
}

#[test]
fn checked_friction_and_sampling_refuse_what_is_not_finite() {
    use fivebar_core::{Circle, JointPath, TaskTrajectory};
    let mut p = Params::default_rig();
    p.viscous = Vector2::new(0.02, 0.03);
    p.coulomb = Vector2::new(0.01, 0.0);
    let rig = FiveBar::new(p).unwrap();
    let w = Vector2::new(-2.0, 0.5);
    // b w + f sign(w), by hand.
    assert_eq!(rig.try_friction(&w), Ok(Vector2::new(-0.04 - 0.01, 0.015)));
    for bad in NON_FINITE {
        for w in [Vector2::new(bad, 0.0), Vector2::new(0.0, bad)] {
            assert_eq!(
                rig.try_friction(&w),
                Err(Error::NonFinite { what: "dtheta_a" })
            );
        }
    }
    // A finite rate whose torque overflows.
    p.viscous = Vector2::new(2.0, 2.0);
    let sticky = FiveBar::new(p).unwrap();
    assert!(matches!(
        sticky.try_friction(&Vector2::new(f64::MAX, 0.0)),
        Err(Error::NonFinite { .. })
    ));
    let circle = Circle::paper(3.0);
    assert_eq!(circle.try_sample(1.25), Ok(circle.sample(1.25)));
    let path =
        fivebar_core::JointTrajectory::new(rig, circle, WorkingMode::OUTWARD, 0.05, 1e-3).unwrap();
    assert_eq!(path.try_task(0.7), Ok(JointPath::task(&path, 0.7)));
    for bad in NON_FINITE {
        assert_eq!(circle.try_sample(bad), Err(Error::NonFinite { what: "t" }));
        assert_eq!(path.try_task(bad), Err(Error::NonFinite { what: "t" }));
    }
}

//! Position and velocity kinematics: FK/IK round trips in every working and assembly mode,
//! the general FK against an independent one, angle wrapping, and the Jacobian and its
//! inverse against finite differences.

mod common;

use std::collections::HashMap;
use std::f64::consts::PI;

use common::{LADDER, MIN_MEASURE, Worst, ang, best_diff, cases, each_case, own_fk, sample_config};
use fivebar_core::nalgebra::{Matrix2, Vector2};
use fivebar_core::{Assembly, WorkingMode, wrap_angle};

fn in_wrap_range(a: f64) -> bool {
    a > -PI && a <= PI
}

/// FK(IK(P, mode)) = P in all four working modes; every (working, assembly) pair occurs.
#[test]
fn fk_of_ik_is_identity_in_every_mode() {
    // IK is exact to rounding; FK amplifies angle rounding by |J| <= l/measure, and IK
    // branches closer than 1e-3 to type II are skipped, so 1e-10 m is a wide bound.
    let mut w = Worst::new("FK(IK(P, mode)) = P, |dP| in m", 1e-10);
    let mut seen: HashMap<(&str, u8, bool), usize> = HashMap::new();
    each_case(11, cases(), true, |rng, rig, name| {
        let q = sample_config(rng, rig, MIN_MEASURE);
        let mut worst = 0.0_f64;
        for mode in WorkingMode::ALL {
            let qi = rig.ik_configuration(q.p, mode).unwrap();
            if qi.singularity().min().1 < 1e-3 {
                continue;
            }
            assert_eq!(qi.working_mode(), mode, "IK returned another working mode");
            let asm = qi.assembly();
            *seen
                .entry((name, mode.paper_mode(), asm == Assembly::Positive))
                .or_default() += 1;
            let back = rig.forward_kinematics(qi.theta_a(), asm).unwrap();
            worst = worst.max((back.p - q.p).amax());
            // The whole configuration, not just P, must come back.
            worst = worst.max(ang(back.theta_p().x, qi.theta_p().x) * rig.params().l2);
            worst = worst.max(ang(back.theta_p().y, qi.theta_p().y) * rig.params().l4);
        }
        w.record(worst, || format!("{name} P = {:?}", q.p));
    });
    for name in ["default", "asymmetric"] {
        for mode in 1..=4 {
            for positive in [false, true] {
                let n = seen.get(&(name, mode, positive)).copied().unwrap_or(0);
                eprintln!("  {name}: Mode {mode}, assembly positive={positive}: {n} cases");
                assert!(
                    n >= cases() / 100,
                    "{name}: too few cases in Mode {mode}/{positive}"
                );
            }
        }
    }
    w.finish();
}

/// IK(FK(θa)) gives back θa in the configuration's own working mode.
#[test]
fn ik_of_fk_gives_back_the_angles() {
    // Away from type I (measure >= 0.05) the IK angle error is rounding over the measure.
    let mut w = Worst::new("IK(FK(theta_a)) = theta_a, rad", 1e-11);
    each_case(12, cases(), true, |rng, rig, name| {
        let q = sample_config(rng, rig, MIN_MEASURE);
        let back = rig.ik_configuration(q.p, q.working_mode()).unwrap();
        let t = back.theta_a();
        assert!(
            in_wrap_range(t.x) && in_wrap_range(t.y),
            "IK not wrapped: {t:?}"
        );
        let tp = back.theta_p();
        assert!(
            in_wrap_range(tp.x) && in_wrap_range(tp.y),
            "theta_p not wrapped"
        );
        let err = [
            ang(t.x, q.theta_a().x),
            ang(t.y, q.theta_a().y),
            ang(tp.x, q.theta_p().x),
            ang(tp.y, q.theta_p().y),
        ]
        .into_iter()
        .fold(0.0, f64::max);
        w.record(err, || format!("{name} theta_a = {:?}", q.theta_a()));
    });
    w.finish();
}

/// The library's FK agrees with the test's own (a different construction) in both
/// assembly modes: P, the passive angles, the modes and the singularity measures.
#[test]
fn fk_agrees_with_an_independent_fk() {
    let mut w = Worst::new("FK against the test's own FK, m or rad", 1e-12);
    each_case(13, cases(), true, |rng, rig, name| {
        let q = sample_config(rng, rig, MIN_MEASURE);
        let asm = q.assembly();
        let t = q.theta_a();
        let own = own_fk(rig.params(), t.x, t.y, asm).unwrap();
        assert_eq!(own.assembly(), asm);
        assert_eq!(common::pose_mode(&own), q.working_mode());
        let s = q.singularity();
        let m = own.measures();
        let tp = own.theta_p();
        let err = [
            (own.p - q.p).amax(),
            (own.b - q.b).amax(),
            (own.d - q.d).amax(),
            ang(tp.x, q.theta_p().x),
            ang(tp.y, q.theta_p().y),
            (m[0] - s.type1_right).abs(),
            (m[1] - s.type1_left).abs(),
            (m[2] - s.type2).abs(),
        ]
        .into_iter()
        .fold(0.0, f64::max);
        // theta() is [θ1, θ3, θ2, θ4].
        let th = q.theta();
        assert_eq!((th[0], th[1]), (t.x, t.y));
        assert_eq!((th[2], th[3]), (q.theta_p().x, q.theta_p().y));
        w.record(err, || format!("{name} theta_a = {t:?} {asm:?}"));
    });
    w.finish();
}

/// wrap_angle maps into (-π, π] and changes its argument by whole turns only.
/// `Singularity::min` and `type1` name the smallest measure; ties go to type I, and between
/// the chains to the right one (as documented).
#[test]
fn singularity_min_names_the_smallest_and_breaks_ties_as_documented() {
    use fivebar_core::{Singularity, SingularityKind as K};
    let s = |type1_right, type1_left, type2| Singularity {
        type1_right,
        type1_left,
        type2,
    };
    assert_eq!(s(0.3, 0.2, 0.1).min(), (K::TypeII, 0.1));
    assert_eq!(s(0.1, 0.2, 0.3).min(), (K::TypeIRight, 0.1));
    assert_eq!(s(0.2, 0.1, 0.3).min(), (K::TypeILeft, 0.1));
    assert_eq!(s(0.1, 0.2, 0.1).min(), (K::TypeIRight, 0.1));
    assert_eq!(s(0.2, 0.1, 0.1).min(), (K::TypeILeft, 0.1));
    assert_eq!(s(0.1, 0.1, 0.3).type1(), (K::TypeIRight, 0.1));
}

#[test]
fn wrap_angle_range_and_turns() {
    assert_eq!(wrap_angle(PI), PI);
    assert_eq!(wrap_angle(-PI), PI);
    assert_eq!(wrap_angle(0.0), 0.0);
    assert_eq!(wrap_angle(PI as f32), PI as f32);
    assert_eq!(wrap_angle(-PI as f32), PI as f32);
    // Odd multiples of π past the fast path whose remainder by the float 2π is ±π exactly
    // (as computed here): both land on the closed end +π.
    for k in 1..=4 {
        let x = PI + f64::from(k) * 2.0 * PI;
        assert_eq!(x % (2.0 * PI), PI, "{k}");
        assert_eq!(wrap_angle(x), PI, "{x}");
        assert_eq!(wrap_angle(-x), PI, "{}", -x);
    }
    // Whole turns are removed, up to the rounding of x itself.
    let mut w = Worst::new("wrap_angle: distance from a whole-turn shift, rad", 1e-12);
    let mut rng = common::Rng::new(14);
    for _ in 0..cases() * 2 {
        let x = match rng.below(3) {
            0 => rng.uniform(-4.0 * PI, 4.0 * PI),
            1 => rng.uniform(-1e3, 1e3),
            _ => (rng.below(41) as f64 - 20.0) * PI + rng.uniform(-1e-12, 1e-12),
        };
        let y = wrap_angle(x);
        assert!(in_wrap_range(y), "wrap_angle({x}) = {y}");
        let turns = (x - y) / (2.0 * PI);
        w.record((turns - turns.round()).abs() * 2.0 * PI, || {
            format!("x = {x}")
        });
        let y32 = wrap_angle(x as f32);
        assert!(
            y32 > -PI as f32 && y32 <= PI as f32,
            "f32 wrap_angle({x}) = {y32}"
        );
    }
    w.finish();
}

/// J against central differences of FK (fourth order, the best of common::LADDER).
#[test]
fn jacobian_matches_finite_differences_of_fk() {
    // Truncation ~h^4 |P^(5)|: near type II, P follows a square root of the distance to it,
    // so its fifth derivative grows like measure^-8; rounding ~1e-16/h; hence a ladder of
    // steps. Relative to max|J|.
    let mut w = Worst::new("J vs FD of FK, relative", 1e-7);
    each_case(15, cases(), true, |rng, rig, name| {
        let q = sample_config(rng, rig, MIN_MEASURE);
        let asm = q.assembly();
        let j = rig.jacobian(&q).unwrap();
        let mut err = 0.0_f64;
        for k in 0..2 {
            err = err.max(best_diff(
                |s| {
                    let mut t = q.theta_a();
                    t[k] += s;
                    Some(rig.forward_kinematics(t, asm).ok()?.p)
                },
                &j.column(k).into_owned(),
                1,
                &LADDER,
                1e-9 * j.amax(),
            ));
        }
        w.record(err / j.amax(), || {
            format!("{name} theta_a = {:?} {asm:?}", q.theta_a())
        });
    });
    w.finish();
}

/// J⁻¹ J = I, and J⁻¹ against finite differences of IK.
#[test]
fn inverse_jacobian_inverts_and_matches_ik() {
    let mut inv = Worst::new("J^-1 J = I, max entry error", 1e-12);
    let mut fdw = Worst::new("J^-1 vs FD of IK, relative", 1e-7);
    each_case(16, cases(), true, |rng, rig, name| {
        let q = sample_config(rng, rig, MIN_MEASURE);
        let j = rig.jacobian(&q).unwrap();
        let ji = rig.inverse_jacobian(&q).unwrap();
        inv.record((ji * j - Matrix2::identity()).amax(), || {
            format!("{name} theta_a = {:?}", q.theta_a())
        });
        let mode = q.working_mode();
        let base = q.theta_a();
        let mut err = 0.0_f64;
        for k in 0..2 {
            err = err.max(best_diff(
                |s| {
                    let mut p = q.p;
                    p[k] += s;
                    let t = rig.inverse_kinematics(p, mode).ok()?;
                    Some(Vector2::new(
                        wrap_angle(t.x - base.x),
                        wrap_angle(t.y - base.y),
                    ))
                },
                &ji.column(k).into_owned(),
                1,
                &LADDER.map(|h| h * rig.params().l1),
                1e-9 * ji.amax(),
            ));
        }
        fdw.record(err / ji.amax(), || {
            format!("{name} theta_a = {:?}", q.theta_a())
        });
    });
    inv.finish();
    fdw.finish();
}

#[test]
fn singularity_check_refuses_the_first_measure_below_the_margin() {
    use fivebar_core::{PathCause, Singularity, SingularityKind};
    let mut rng = common::Rng::new(7);
    for _ in 0..2000 {
        let s = Singularity {
            type1_right: rng.uniform(0.0, 1.0),
            type1_left: rng.uniform(0.0, 1.0),
            type2: rng.uniform(0.0, 1.0),
        };
        let margin = rng.uniform(0.0, 1.0);
        // The first field below the margin, in the struct's order, spelled out.
        let expected = if s.type1_right < margin {
            Some((SingularityKind::TypeIRight, s.type1_right))
        } else if s.type1_left < margin {
            Some((SingularityKind::TypeILeft, s.type1_left))
        } else if s.type2 < margin {
            Some((SingularityKind::TypeII, s.type2))
        } else {
            None
        };
        match (s.check(margin), expected) {
            (Ok(()), None) => {}
            (
                Err(PathCause::Singular {
                    kind,
                    measure,
                    margin: m,
                }),
                Some((k, v)),
            ) => {
                assert_eq!((kind, measure, m), (k, v, margin));
            }
            (got, want) => panic!("{s:?} at {margin}: {got:?}, expected {want:?}"),
        }
    }
    let nan = Singularity {
        type1_right: 0.5,
        type1_left: f64::NAN,
        type2: 0.5,
    };
    let refused = nan.check(0.01);
    assert!(matches!(
        refused,
        Err(PathCause::Singular {
            kind: SingularityKind::TypeILeft,
            ..
        })
    ));
}

//! The paper's closed forms against the general code: the symmetric forward kinematics of
//! eq. (2), the half-angle inverse kinematics of eq. (5) and the mode map of Table 1.
//!
//! Eq. (2) holds as printed (up to its `C_y` notation for `C_ij`) and is the assembly mode
//! `Assembly::Negative`: with `(α, β) = (D - B)/l2`, `ψ = atan2(β, α)` the direction of BD
//! and `a = acos(|BD|/(2 l2))` the base angle of the isosceles triangle BPD, the printed
//! `-γ + asin(√(α²+β²)/2)` equals `ψ - a` (mod 2π) because `atan2(α, β) = π/2 - ψ` and
//! `asin = π/2 - acos`; so φ2 = ψ - a, φ4 = ψ + π + a and `sin(φ4 - φ2) = -sin 2a < 0`.
//! The other assembly mode takes the other branch of the arcsine, `π - asin(·)`.
//!
//! Eq. (5) needs two corrections in its coefficients: squaring eq. (3) gives
//! `α - β C - γ S = 0` with `β1 = 2 Px l3 + l3 d` (printed `2 Py l3 + l3 d`) for the left
//! chain and `β2 = 2 Px l1 - l1 d` (printed `2 Px l1 + l1 d`) for the right chain; the
//! half-angle substitution then gives the printed `2 atan2(γ ± √(γ² - (α² - β²)), α + β)`.
//! With `(β, γ) = 2 l (P - motor)`, the `+` root is the proximal link turned
//! counter-clockwise from the motor-to-P line, i.e. the elbow sign `-1`, for every P (the
//! two-argument atan2 keeps the map uniform). Table 1 then reads Mode 1 = (+1, -1),
//! Mode 2 = (+1, +1), Mode 3 = (-1, -1), Mode 4 = (-1, +1) as (sign sin θ2, sign sin θ4).

mod common;

use common::{
    MIN_MEASURE, Rng, TABLE1, Worst, ang, cases, each_case, half_angle_ik, sample_config,
};
use fivebar_core::nalgebra::Vector2;
use fivebar_core::{Assembly, FiveBar, Params, WorkingMode, wrap_angle};

/// Eq. (2) as printed: the passive angles of the symmetric rig (l1 = l3, l2 = l4).
/// `branch` is `false` for the printed arcsine, `true` for its other branch `π - asin`.
fn eq2(p: &Params<f64>, theta1: f64, theta3: f64, branch: bool) -> Option<(f64, f64)> {
    let (l1, l2, d) = (p.l1, p.l2, p.d);
    let alpha = (-d - l1 * theta1.cos() + l1 * theta3.cos()) / l2;
    let beta = (-l1 * theta1.sin() + l1 * theta3.sin()) / l2;
    let gamma = alpha.atan2(beta);
    let x = (alpha * alpha + beta * beta).sqrt() / 2.0;
    if x > 1.0 {
        return None;
    }
    let s = if branch {
        std::f64::consts::PI - x.asin()
    } else {
        x.asin()
    };
    Some((
        wrap_angle(-gamma + s - theta1),
        wrap_angle(-gamma - s - theta3),
    ))
}

fn symmetric_rig(rng: &mut Rng) -> FiveBar<f64> {
    let l1 = rng.uniform(0.08, 0.3);
    let l2 = rng.uniform(0.08, 0.35);
    let d = rng.uniform(0.0, 0.25);
    FiveBar::new(Params::with_bars([l1, l2, l1, l2], d, [0.3, 0.2, 0.3, 0.2])).unwrap()
}

/// Eq. (2) is the general FK in assembly mode Negative, and not in Positive (where the
/// other arcsine branch is).
#[test]
fn eq2_is_the_negative_assembly_of_the_symmetric_rig() {
    let mut neg = Worst::new("eq. (2) vs FK, Assembly::Negative, rad", 1e-12);
    let mut pos = Worst::new(
        "eq. (2) other asin branch vs FK, Assembly::Positive, rad",
        1e-12,
    );
    let mut rng = Rng::new(21);
    let default = FiveBar::default_rig();
    let p0 = default.params();
    assert!(
        p0.l1 == p0.l3 && p0.l2 == p0.l4,
        "the default rig is symmetric"
    );
    for k in 0..cases() * 2 {
        let rig = if k % 2 == 0 {
            default
        } else {
            symmetric_rig(&mut rng)
        };
        let q = sample_config(&mut rng, &rig, MIN_MEASURE);
        let t = q.theta_a();
        let tp = q.theta_p();
        let (printed, other) = (
            eq2(rig.params(), t.x, t.y, false).unwrap(),
            eq2(rig.params(), t.x, t.y, true).unwrap(),
        );
        let (hit, miss, tracker) = match q.assembly() {
            Assembly::Negative => (printed, other, &mut neg),
            Assembly::Positive => (other, printed, &mut pos),
        };
        let err = ang(hit.0, tp.x).max(ang(hit.1, tp.y));
        tracker.record(err, || format!("theta_a = {t:?}, rig {:?}", rig.params()));
        // The formula for the other mode must be visibly wrong here (the modes are apart).
        assert!(
            ang(miss.0, tp.x).max(ang(miss.1, tp.y)) > 1e-3,
            "eq. (2) does not tell the assembly modes apart at {t:?}"
        );
    }
    neg.finish();
    pos.finish();
}

/// Eq. (5) with the corrected β, with Table 1's signs, is the library's IK for
/// `WorkingMode::ALL[k-1]` = Mode k, and `paper_mode` names it k.
#[test]
fn eq5_with_table1_signs_is_the_library_ik() {
    let mut w = Worst::new("eq. (5) + Table 1 vs inverse_kinematics, rad", 1e-10);
    each_case(22, cases(), true, |rng, rig, name| {
        let q = sample_config(rng, rig, MIN_MEASURE);
        let p = rig.params();
        let mut worst = 0.0_f64;
        for (k, &(sa, sb)) in TABLE1.iter().enumerate() {
            let mode = WorkingMode::ALL[k];
            assert_eq!(usize::from(mode.paper_mode()), k + 1);
            let lib = rig.inverse_kinematics(q.p, mode).unwrap();
            let t3 = half_angle_ik(q.p, -p.d / 2.0, p.l3, p.l4, sa).unwrap();
            let t1 = half_angle_ik(q.p, p.d / 2.0, p.l1, p.l2, sb).unwrap();
            worst = worst.max(ang(t1, lib.x)).max(ang(t3, lib.y));
        }
        w.record(worst, || format!("{name} P = {:?}", q.p));
    });
    w.finish();
}

/// The coefficients of eq. (5) exactly as printed do not solve eq. (4); the corrected ones
/// do. Literal transcriptions, so that the typos are shown rather than assumed.
#[test]
fn eq5_printed_beta_has_typos() {
    let mut rng = Rng::new(23);
    let rig = common::asym_rig();
    let p = *rig.params();
    let (l1, l2, l3, l4, d) = (p.l1, p.l2, p.l3, p.l4, p.d);
    let solve = |alpha: f64, beta: f64, gamma: f64, root: f64| -> Option<f64> {
        let disc = gamma * gamma - (alpha * alpha - beta * beta);
        (disc >= 0.0).then(|| 2.0 * (gamma + root * disc.sqrt()).atan2(alpha + beta))
    };
    // Residuals of eq. (4) for each chain, in m².
    let left = |px: f64, py: f64, t3: f64| {
        (px + (d / 2.0 - l3 * t3.cos())).powi(2) + (py - l3 * t3.sin()).powi(2) - l4 * l4
    };
    let right = |px: f64, py: f64, t1: f64| {
        (px - (d / 2.0 + l1 * t1.cos())).powi(2) + (py - l1 * t1.sin()).powi(2) - l2 * l2
    };
    let mut good = Worst::new("eq. (5) corrected: eq. (4) residual, m^2", 1e-12);
    let (mut bad1, mut bad2, mut n) = (0, 0, 0);
    for _ in 0..cases() {
        let q = sample_config(&mut rng, &rig, MIN_MEASURE);
        let (px, py) = (q.p.x, q.p.y);
        let alpha1 = px * px + py * py + px * d + (d / 2.0).powi(2) + l3 * l3 - l4 * l4;
        let gamma1 = 2.0 * py * l3;
        let alpha2 = px * px + py * py + l1 * l1 - l2 * l2 - px * d + (d / 2.0).powi(2);
        let gamma2 = 2.0 * py * l1;
        let beta1 = 2.0 * px * l3 + l3 * d;
        let beta2 = 2.0 * px * l1 - l1 * d;
        let beta1_printed = 2.0 * py * l3 + l3 * d;
        let beta2_printed = 2.0 * px * l1 + l1 * d;
        let mut worst = 0.0_f64;
        for root in [1.0, -1.0] {
            let t3 = solve(alpha1, beta1, gamma1, root).unwrap();
            let t1 = solve(alpha2, beta2, gamma2, root).unwrap();
            worst = worst
                .max(left(px, py, t3).abs())
                .max(right(px, py, t1).abs());
            n += 1;
            let r3 = solve(alpha1, beta1_printed, gamma1, root).map(|t| left(px, py, t));
            let r1 = solve(alpha2, beta2_printed, gamma2, root).map(|t| right(px, py, t));
            bad1 += usize::from(r3.is_none_or(|r| r.abs() > 1e-6));
            bad2 += usize::from(r1.is_none_or(|r| r.abs() > 1e-6));
        }
        good.record(worst, || format!("P = {:?}", q.p));
    }
    eprintln!("  printed beta1 misses eq. (4) in {bad1} of {n} solutions, printed beta2 in {bad2}");
    assert!(bad1 * 10 > n * 9, "the printed beta1 solves eq. (4)?");
    assert!(bad2 * 10 > n * 9, "the printed beta2 solves eq. (4)?");
    good.finish();
}

/// The root sign of eq. (5) fixes the elbow sign the same way everywhere: `+` is elbow -1.
#[test]
fn eq5_root_sign_is_the_elbow_sign() {
    let mut w = Worst::new("eq. (5) root sign vs elbow sign (count of mismatches)", 0.0);
    each_case(24, cases(), true, |rng, rig, name| {
        let q = sample_config(rng, rig, MIN_MEASURE);
        let p = rig.params();
        let mut bad = 0.0;
        for root in [1.0, -1.0] {
            let t1 = half_angle_ik(q.p, p.d / 2.0, p.l1, p.l2, root).unwrap();
            let t3 = half_angle_ik(q.p, -p.d / 2.0, p.l3, p.l4, root).unwrap();
            let a = Vector2::new(p.d / 2.0, 0.0);
            let c = Vector2::new(-p.d / 2.0, 0.0);
            let b = a + common::unit(t1) * p.l1;
            let dd = c + common::unit(t3) * p.l3;
            let s2 = common::cross(&common::unit(t1), &((q.p - b) / p.l2));
            let s4 = common::cross(&common::unit(t3), &((q.p - dd) / p.l4));
            if s2.signum() != -root || s4.signum() != -root {
                bad += 1.0;
            }
        }
        w.record(bad, || format!("{name} P = {:?}", q.p));
    });
    w.finish();
}

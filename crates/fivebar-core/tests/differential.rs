//! The passive Jacobian G, W = [I; G] and the bias terms Ẇθ̇a and J̇θ̇a against finite
//! differences of the forward kinematics along random motions.

mod common;

use common::{LADDER, MIN_MEASURE, Rng, Worst, best_diff, cases, each_case, sample_config};
use fivebar_core::nalgebra::{Matrix2, Vector2, Vector4};
use fivebar_core::{Assembly, Configuration, FiveBar, wrap_angle};

/// Passive angles at `theta_a`, unwrapped next to `near` so that differences are smooth.
fn passive(
    rig: &FiveBar<f64>,
    theta_a: Vector2<f64>,
    asm: Assembly,
    near: Vector2<f64>,
) -> Option<Vector2<f64>> {
    let tp = rig.forward_kinematics(theta_a, asm).ok()?.theta_p();
    Some(Vector2::new(
        near.x + wrap_angle(tp.x - near.x),
        near.y + wrap_angle(tp.y - near.y),
    ))
}

/// A random active rate, rad/s.
fn rate(rng: &mut Rng) -> Vector2<f64> {
    rng.vec2(-8.0, 8.0)
}

/// The configuration moved along `theta_a + t w`, if it still assembles.
fn moved(
    rig: &FiveBar<f64>,
    q: &Configuration<f64>,
    w: Vector2<f64>,
    t: f64,
) -> Option<Configuration<f64>> {
    rig.forward_kinematics(q.theta_a() + w * t, q.assembly())
        .ok()
}

// Step sizes: near a type II singularity the passive angles follow a square root of the
// distance to it, so high derivatives grow fast (and faster still on random rigs with a
// short distal link); the rates use the best of a ladder of steps (common::LADDER). Second
// differences of FK divide rounding by h², hence their looser tolerance.

/// G = dθp/dθa against central differences; W = [I; G]; θ̇ = W θ̇a.
#[test]
fn g_and_w_match_finite_differences() {
    let mut wg = Worst::new("G vs FD of passive angles, relative", 1e-7);
    let mut ww = Worst::new("W = [I; G] and joint_velocities = W w, abs", 1e-13);
    each_case(31, cases(), true, |rng, rig, name| {
        let q = sample_config(rng, rig, MIN_MEASURE);
        let asm = q.assembly();
        let g = rig.passive_jacobian(&q).unwrap();
        let scale = g.amax().max(1.0);
        let mut err = 0.0_f64;
        for k in 0..2 {
            let col = best_diff(
                |s| {
                    let mut t = q.theta_a();
                    t[k] += s;
                    passive(rig, t, asm, q.theta_p())
                },
                &g.column(k).into_owned(),
                1,
                &LADDER,
                1e-9 * scale,
            );
            err = err.max(col);
        }
        wg.record(err / scale, || {
            format!("{name} theta_a = {:?} {asm:?}", q.theta_a())
        });
        let w = rig.w_matrix(&q).unwrap();
        let top = w.fixed_rows::<2>(0).into_owned();
        let bottom = w.fixed_rows::<2>(2).into_owned();
        let v = rate(rng);
        let jv = rig.joint_velocities(&q, v).unwrap();
        let err = (top - Matrix2::identity())
            .amax()
            .max((bottom - g).amax())
            .max((jv - w * v).amax() / (1.0 + (w * v).amax()));
        ww.record(err, || format!("{name} theta_a = {:?}", q.theta_a()));
    });
    wg.finish();
    ww.finish();
}

/// Ẇ θ̇a: d/dt of W(θa + t w) w, and the second derivative of the passive angles along
/// the motion.
#[test]
fn w_bias_matches_finite_differences_of_w() {
    let mut wdot = Worst::new("w_bias vs d/dt W(theta_a + t w) w, relative", 1e-8);
    let mut acc = Worst::new("w_bias vs d2/dt2 theta_p(theta_a + t w), relative", 1e-6);
    each_case(32, cases(), true, |rng, rig, name| {
        let q = sample_config(rng, rig, MIN_MEASURE);
        let w = rate(rng);
        let bias = rig.w_bias(&q, w).unwrap();
        assert_eq!(
            (bias[0], bias[1]),
            (0.0, 0.0),
            "active rows of the bias are zero"
        );
        // Steps in time that move the angles by the ladder's angle steps.
        let hs = LADDER.map(|h| h / w.amax());
        // The bias can cancel to nearly zero; |w|² rad/s² is its natural size.
        let scale = bias.amax().max(w.norm_squared());
        let first = best_diff(
            |t| Some(rig.w_matrix(&moved(rig, &q, w, t)?).ok()? * w),
            &bias,
            1,
            &hs,
            1e-10 * scale,
        );
        wdot.record(first / scale, || {
            format!("{name} theta_a = {:?}, w = {w:?}", q.theta_a())
        });
        let lp = Vector2::new(bias[2], bias[3]);
        let second = best_diff(
            |t| passive(rig, q.theta_a() + w * t, q.assembly(), q.theta_p()),
            &lp,
            2,
            &hs,
            1e-8 * scale,
        );
        acc.record(second / scale, || {
            format!("{name} theta_a = {:?}, w = {w:?}", q.theta_a())
        });
    });
    wdot.finish();
    acc.finish();
}

/// J̇ θ̇a: d/dt of J(θa + t w) w, and the acceleration of P along the motion.
#[test]
fn jacobian_bias_matches_finite_differences() {
    let mut jdot = Worst::new("jacobian_bias vs d/dt J(theta_a + t w) w, relative", 1e-8);
    let mut acc = Worst::new("jacobian_bias vs d2/dt2 P(theta_a + t w), relative", 1e-6);
    each_case(33, cases(), true, |rng, rig, name| {
        let q = sample_config(rng, rig, MIN_MEASURE);
        let w = rate(rng);
        let lib = rig.jacobian_bias(&q, w).unwrap();
        let hs = LADDER.map(|h| h / w.amax());
        // The acceleration of P can cancel to nearly zero; |w|² l1 is its natural size.
        let scale = lib.amax().max(w.norm_squared() * rig.params().l1);
        let first = best_diff(
            |t| Some(rig.jacobian(&moved(rig, &q, w, t)?).ok()? * w),
            &lib,
            1,
            &hs,
            1e-10 * scale,
        );
        jdot.record(first / scale, || {
            format!("{name} theta_a = {:?}, w = {w:?}", q.theta_a())
        });
        let second = best_diff(
            |t| Some(moved(rig, &q, w, t)?.p),
            &lib,
            2,
            &hs,
            1e-8 * scale,
        );
        acc.record(second / scale, || {
            format!("{name} theta_a = {:?}, w = {w:?}", q.theta_a())
        });
    });
    jdot.finish();
    acc.finish();
}

/// The bias terms are quadratic in the rate and vanish at rest.
#[test]
fn bias_terms_are_quadratic_in_the_rate() {
    let mut w2 = Worst::new("bias(k w) = k^2 bias(w), relative", 1e-12);
    let mut rng = Rng::new(34);
    for (name, rig) in common::rigs() {
        for _ in 0..cases() {
            let q = sample_config(&mut rng, &rig, MIN_MEASURE);
            let w = rate(&mut rng);
            let k = rng.uniform(-3.0, 3.0);
            let b1 = rig.w_bias(&q, w).unwrap();
            let bk = rig.w_bias(&q, w * k).unwrap();
            let j1 = rig.jacobian_bias(&q, w).unwrap();
            let jk = rig.jacobian_bias(&q, w * k).unwrap();
            assert_eq!(rig.w_bias(&q, Vector2::zeros()).unwrap(), Vector4::zeros());
            assert_eq!(
                rig.jacobian_bias(&q, Vector2::zeros()).unwrap(),
                Vector2::zeros()
            );
            let err = ((bk - b1 * (k * k)).amax() / (b1.amax() * k * k).max(1e-12))
                .max((jk - j1 * (k * k)).amax() / (j1.amax() * k * k).max(1e-12));
            w2.record(err, || format!("{name} theta_a = {:?}", q.theta_a()));
        }
    }
    w2.finish();
}

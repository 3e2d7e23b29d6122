//! The Lagrange-multiplier baseline against the W route: on seeded random configurations of
//! the default rig and an asymmetric one (all four working modes, both assembly modes), the
//! two derivations of the closed chain's dynamics must give the same torques and
//! accelerations, and the multiplier route's own pieces must match finite differences.
//!
//! Cases per rig: `FIVEBAR_CASES` (default 4096). Run with `--nocapture` to see the worst
//! differences.

use fivebar::multiplier;
use fivebar_core::nalgebra::{Matrix2x4, Vector2, Vector4};
use fivebar_core::{Chain, Configuration, Error, FiveBar, Params, SingularityKind, WorkingMode};

/// SplitMix64: tiny, seedable and the same on every platform and version.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[lo, hi)`.
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
    }

    fn vec2(&mut self, r: f64) -> Vector2<f64> {
        Vector2::new(self.uniform(-r, r), self.uniform(-r, r))
    }
}

fn cases() -> usize {
    std::env::var("FIVEBAR_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(4096)
}

/// Unequal lengths and masses, an off-centre and a counterweighted link, different rotors,
/// a payload cut onto the left chain, gravity with a sideways part, and friction: every term
/// the two routes must treat alike.
fn asymmetric_rig() -> FiveBar<f64> {
    let mut p = Params::with_bars([0.18, 0.27, 0.22, 0.24], 0.12, [0.35, 0.15, 0.25, 0.22]);
    p.links[1].com = 0.10;
    p.links[2].com = -0.02;
    p.links[3].inertia *= 1.7;
    p.rotor = Vector2::new(2e-4, 5e-5);
    p.payload = 0.08;
    p.payload_chain = Chain::Left;
    p.gravity = Vector2::new(0.5, -9.81);
    p.viscous = Vector2::new(0.02, 0.035);
    p.coulomb = Vector2::new(0.01, 0.02);
    FiveBar::new(p).expect("the asymmetric rig is valid")
}

fn rigs() -> [(&'static str, FiveBar<f64>); 2] {
    [
        ("default", FiveBar::default_rig()),
        ("asymmetric", asymmetric_rig()),
    ]
}

/// A random closed configuration: a reachable P, a random working mode, all singularity
/// measures at least `clear` (where both routes are well conditioned).
fn configuration(rig: &FiveBar<f64>, rng: &mut Rng, clear: f64) -> Configuration<f64> {
    let p = rig.params();
    let reach = (p.l1 + p.l2).max(p.l3 + p.l4) + p.d / 2.0;
    loop {
        let point = rng.vec2(reach);
        let mode = WorkingMode::ALL[(rng.next_u64() % 4) as usize];
        if let Ok(q) = rig.ik_configuration(point, mode)
            && q.singularity().min().1 >= clear
        {
            return q;
        }
    }
}

/// The worst difference seen, absolute and relative to `max(1, |reference|)`.
#[derive(Default)]
struct Worst {
    abs: f64,
    rel: f64,
}

impl Worst {
    fn add(&mut self, got: &[f64], want: &[f64]) {
        for (g, w) in got.iter().zip(want) {
            let d = (g - w).abs();
            self.abs = self.abs.max(d);
            self.rel = self.rel.max(d / w.abs().max(1.0));
        }
    }
}

#[test]
fn inverse_dynamics_matches_w_route() {
    let n = cases();
    for (name, rig) in rigs() {
        let mut rng = Rng(0x5EED_0001);
        let (mut tau, mut acc, mut rate) = (Worst::default(), Worst::default(), Worst::default());
        for _ in 0..n {
            let q = configuration(&rig, &mut rng, 0.02);
            let w = rng.vec2(10.0);
            let a = rng.vec2(200.0);
            let m = multiplier::inverse_dynamics(&rig, &q, w, a).unwrap();
            let t = rig.inverse_dynamics(&q, w, a).unwrap();
            tau.add(m.torque.as_slice(), t.as_slice());
            let dd = rig.w_matrix(&q).unwrap() * a + rig.w_bias(&q, w).unwrap();
            acc.add(m.ddtheta.as_slice(), dd.as_slice());
            rate.add(
                m.dtheta.as_slice(),
                rig.joint_velocities(&q, w).unwrap().as_slice(),
            );
        }
        println!(
            "inverse dynamics, {name} rig, {n} cases: worst |dtau| = {:.2e} N m \
             (rel {:.2e}); worst |d theta_ddot| = {:.2e} rad/s^2 (rel {:.2e}); \
             worst |d theta_dot| = {:.2e} rad/s",
            tau.abs, tau.rel, acc.abs, acc.rel, rate.abs
        );
        assert!(tau.rel < 1e-9, "{name}: torques differ by {:.3e}", tau.rel);
        assert!(
            acc.rel < 1e-9,
            "{name}: accelerations differ by {:.3e}",
            acc.rel
        );
        assert!(rate.rel < 1e-9, "{name}: rates differ by {:.3e}", rate.rel);
    }
}

#[test]
fn forward_dynamics_matches_w_route() {
    let n = cases();
    for (name, rig) in rigs() {
        let mut rng = Rng(0x5EED_0002);
        let (mut active, mut passive) = (Worst::default(), Worst::default());
        for _ in 0..n {
            let q = configuration(&rig, &mut rng, 0.02);
            let w = rng.vec2(10.0);
            let tau = rng.vec2(1.0);
            let m = multiplier::forward_dynamics(&rig, &q, w, tau).unwrap();
            let a = rig.forward_dynamics(&q, w, tau).unwrap();
            active.add(&m.ddtheta.as_slice()[..2], a.as_slice());
            let dd = rig.w_matrix(&q).unwrap() * a + rig.w_bias(&q, w).unwrap();
            passive.add(&m.ddtheta.as_slice()[2..], &dd.as_slice()[2..]);
        }
        println!(
            "forward dynamics, {name} rig, {n} cases: worst |d theta_ddot_a| = {:.2e} rad/s^2 \
             (rel {:.2e}); passive {:.2e} rad/s^2 (rel {:.2e})",
            active.abs, active.rel, passive.abs, passive.rel
        );
        assert!(active.rel < 1e-9, "{name}: active accelerations differ");
        assert!(passive.rel < 1e-9, "{name}: passive accelerations differ");
    }
}

#[test]
fn forward_inverts_inverse_with_the_same_multipliers() {
    let n = cases();
    for (name, rig) in rigs() {
        let mut rng = Rng(0x5EED_0003);
        let (mut acc, mut lambda) = (Worst::default(), Worst::default());
        for _ in 0..n {
            let q = configuration(&rig, &mut rng, 0.02);
            let w = rng.vec2(10.0);
            let a = rng.vec2(200.0);
            let inv = multiplier::inverse_dynamics(&rig, &q, w, a).unwrap();
            let fwd = multiplier::forward_dynamics(&rig, &q, w, inv.torque).unwrap();
            acc.add(fwd.ddtheta.as_slice(), inv.ddtheta.as_slice());
            lambda.add(fwd.lambda.as_slice(), inv.lambda.as_slice());
        }
        println!(
            "multiplier round trip, {name} rig, {n} cases: worst |d theta_ddot| = {:.2e} \
             rad/s^2 (rel {:.2e}); worst |d lambda| = {:.2e} N (rel {:.2e})",
            acc.abs, acc.rel, lambda.abs, lambda.rel
        );
        // Two solves in a row near sin(φ4-φ2) = 0.02 lose more digits than one.
        assert!(acc.rel < 1e-7, "{name}: round trip accelerations differ");
        assert!(lambda.rel < 1e-7, "{name}: multipliers differ");
    }
}

/// `Φ_q` from a 4-angle vector, by central differences of `Φ`.
fn fd_jacobian(rig: &FiveBar<f64>, theta: &Vector4<f64>, h: f64) -> Matrix2x4<f64> {
    let mut j = Matrix2x4::zeros();
    for k in 0..4 {
        let mut dt = Vector4::zeros();
        dt[k] = h;
        let d = (multiplier::loop_residual(rig, &(theta + dt))
            - multiplier::loop_residual(rig, &(theta - dt)))
            / (2.0 * h);
        j.set_column(k, &d);
    }
    j
}

#[test]
fn loop_constraint_matches_finite_differences() {
    let n = cases();
    for (name, rig) in rigs() {
        let mut rng = Rng(0x5EED_0004);
        let (mut closure, mut jac, mut bias) = (0.0f64, Worst::default(), Worst::default());
        for _ in 0..n {
            let q = configuration(&rig, &mut rng, 0.02);
            let theta = q.theta();
            let dtheta = Vector4::new(
                rng.uniform(-10.0, 10.0),
                rng.uniform(-10.0, 10.0),
                rng.uniform(-10.0, 10.0),
                rng.uniform(-10.0, 10.0),
            );
            let c = multiplier::loop_constraint(&rig, &q, &dtheta);
            closure = closure.max(multiplier::loop_residual(&rig, &theta).norm());
            jac.add(
                c.jacobian.as_slice(),
                fd_jacobian(&rig, &theta, 1e-6).as_slice(),
            );
            // Along the straight line q + s q̇ the second derivative of Φ is Φ̇_q q̇ alone.
            let h = 1e-3 / dtheta.norm();
            let fd = (multiplier::loop_residual(&rig, &(theta + dtheta * h))
                - multiplier::loop_residual(&rig, &theta) * 2.0
                + multiplier::loop_residual(&rig, &(theta - dtheta * h)))
                / (h * h);
            bias.add(c.bias.as_slice(), fd.as_slice());
        }
        println!(
            "loop constraint, {name} rig, {n} cases: worst |Phi| = {closure:.2e} m; \
             Phi_q vs FD {:.2e} m/rad; bias vs FD {:.2e} m/s^2 (rel {:.2e})",
            jac.abs, bias.abs, bias.rel
        );
        assert!(
            closure < 1e-12,
            "{name}: the IK configuration does not close"
        );
        assert!(
            jac.abs < 1e-8,
            "{name}: Phi_q differs from finite differences"
        );
        assert!(
            bias.rel < 1e-4,
            "{name}: bias differs from finite differences"
        );
    }
}

#[test]
fn refuses_exactly_where_the_w_route_refuses() {
    let n = cases();
    for (name, rig) in rigs() {
        // A wide margin makes a good share of ordinary configurations count as singular.
        let rig = rig.with_margin(0.5).unwrap();
        let mut rng = Rng(0x5EED_0005);
        let mut refused = 0;
        for _ in 0..n {
            let q = configuration(&rig, &mut rng, 1e-3);
            let (w, a) = (rng.vec2(10.0), rng.vec2(200.0));
            let type2 = |e: Error| matches!(e, Error::Singular { kind, .. } if kind == SingularityKind::TypeII);
            let wi = rig.inverse_dynamics(&q, w, a);
            let mi = multiplier::inverse_dynamics(&rig, &q, w, a);
            let wf = rig.forward_dynamics(&q, w, a);
            let mf = multiplier::forward_dynamics(&rig, &q, w, a);
            assert_eq!(wi.is_err(), mi.is_err(), "{name}: inverse refusals differ");
            assert_eq!(wf.is_err(), mf.is_err(), "{name}: forward refusals differ");
            if let (Err(x), Err(y)) = (wi, mi) {
                assert!(type2(x) && type2(y), "{name}: wrong error variant");
                refused += 1;
            }
        }
        println!("refusals, {name} rig, margin 0.5: {refused} of {n} refused by both routes");
        assert!(
            refused > 0 && refused < n,
            "{name}: the margin tested nothing"
        );
    }
}

#[test]
fn non_finite_input_is_an_error() {
    let rig = FiveBar::<f64>::default_rig();
    let q = configuration(&rig, &mut Rng(7), 0.05);
    let ok = Vector2::new(1.0, -1.0);
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let v = Vector2::new(bad, 0.0);
        for r in [
            multiplier::inverse_dynamics(&rig, &q, v, ok).map(|s| s.torque),
            multiplier::inverse_dynamics(&rig, &q, ok, v).map(|s| s.torque),
            multiplier::forward_dynamics(&rig, &q, v, ok).map(|s| s.lambda),
            multiplier::forward_dynamics(&rig, &q, ok, v).map(|s| s.lambda),
            multiplier::joint_rates(&rig, &q, v).map(|r| r.xy()),
        ] {
            assert!(matches!(r, Err(Error::NonFinite { .. })), "{r:?}");
        }
    }
}

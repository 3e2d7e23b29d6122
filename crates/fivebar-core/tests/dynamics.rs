//! Closed-chain dynamics: inverse dynamics against Lagrange's equations of the test's own
//! energy of the closed chain, forward dynamics against inverse dynamics, the reduced model,
//! the payload's chain, and f32 against f64.

mod common;

use common::{
    MIN_MEASURE, Rng, Worst, cases, each_case, own_fk, params_f32, params_f64, sample_config, unit,
};
use fivebar_core::nalgebra::{Matrix2, Vector2};
use fivebar_core::{Assembly, Chain, Configuration, FiveBar, Link, Params, wrap_angle};

/// Positions that carry mass, and the absolute link angles, from the test's own FK.
struct Bodies {
    /// Centres of mass of links 1..4.
    com: [Vector2<f64>; 4],
    /// Absolute angles of links 1..4.
    phi: [f64; 4],
    /// The end-effector, where the payload sits.
    p: Vector2<f64>,
}

fn bodies(pr: &Params<f64>, theta: Vector2<f64>, asm: Assembly) -> Option<Bodies> {
    let pose = own_fk(pr, theta.x, theta.y, asm)?;
    let a = Vector2::new(pr.d / 2.0, 0.0);
    let c = Vector2::new(-pr.d / 2.0, 0.0);
    let [p1, p2, p3, p4] = pose.phi;
    let l = &pr.links;
    Some(Bodies {
        com: [
            a + unit(p1) * l[0].com,
            pose.b + unit(p2) * l[1].com,
            c + unit(p3) * l[2].com,
            pose.d + unit(p4) * l[3].com,
        ],
        phi: pose.phi,
        p: pose.p,
    })
}

/// Velocities of every centre of mass, the link angular rates and the velocity of P, from
/// the test's own pose. The passive rates come from differentiating the loop closure
/// `B + l2 e(φ2) = D + l4 e(φ4)` and dotting it with e(φ4) and e(φ2):
/// `φ̇2 = (Ḋ - Ḃ)·e4 / (l2 sin(φ4 - φ2))`, `φ̇4 = (Ḋ - Ḃ)·e2 / (l4 sin(φ4 - φ2))`.
/// (Checked against finite differences of the own FK in `own_velocities_match_fd`.)
struct Rates {
    com: [Vector2<f64>; 4],
    omega: [f64; 4],
    p: Vector2<f64>,
}

fn rates(
    pr: &Params<f64>,
    theta: Vector2<f64>,
    dtheta: Vector2<f64>,
    asm: Assembly,
) -> Option<Rates> {
    let pose = own_fk(pr, theta.x, theta.y, asm)?;
    let [p1, p2, p3, p4] = pose.phi;
    let perp = |a: f64| Vector2::new(-a.sin(), a.cos());
    let (e2, e4) = (unit(p2), unit(p4));
    let vb = perp(p1) * (pr.l1 * dtheta.x);
    let vd = perp(p3) * (pr.l3 * dtheta.y);
    let s = (p4 - p2).sin();
    let w2 = (vd - vb).dot(&e4) / (pr.l2 * s);
    let w4 = (vd - vb).dot(&e2) / (pr.l4 * s);
    let l = &pr.links;
    Some(Rates {
        com: [
            perp(p1) * (l[0].com * dtheta.x),
            vb + perp(p2) * (l[1].com * w2),
            perp(p3) * (l[2].com * dtheta.y),
            vd + perp(p4) * (l[3].com * w4),
        ],
        omega: [dtheta.x, w2, dtheta.y, w4],
        p: vb + perp(p2) * (pr.l2 * w2),
    })
}

/// Kinetic energy of the closed chain: four links (translation of the centre of mass and
/// rotation about it), the two rotors, and the payload as a point mass at P.
fn kinetic(
    pr: &Params<f64>,
    theta: Vector2<f64>,
    dtheta: Vector2<f64>,
    asm: Assembly,
) -> Option<f64> {
    let r = rates(pr, theta, dtheta, asm)?;
    let mut t = 0.0;
    for i in 0..4 {
        let link = &pr.links[i];
        t += 0.5 * link.mass * r.com[i].norm_squared();
        t += 0.5 * link.inertia * r.omega[i].powi(2);
    }
    t += 0.5 * (pr.rotor.x * dtheta.x.powi(2) + pr.rotor.y * dtheta.y.powi(2));
    t += 0.5 * pr.payload * r.p.norm_squared();
    Some(t)
}

/// Potential energy in the in-plane gravity field.
fn potential(pr: &Params<f64>, theta: Vector2<f64>, asm: Assembly) -> Option<f64> {
    let b = bodies(pr, theta, asm)?;
    let mut u = -pr.payload * pr.gravity.dot(&b.p);
    for i in 0..4 {
        u -= pr.links[i].mass * pr.gravity.dot(&b.com[i]);
    }
    Some(u)
}

fn d4(f: impl Fn(f64) -> Option<f64>, h: f64) -> Option<f64> {
    Some((f(-2.0 * h)? - f(2.0 * h)? + (f(h)? - f(-h)?) * 8.0) / (12.0 * h))
}

/// Lagrange's equations in the active coordinates, evaluated numerically:
/// `τ = d/dt ∂T/∂θ̇a - ∂T/∂θa + ∂U/∂θa + friction`, the time derivative taken along the
/// motion `θa(t) = θa + θ̇a t + θ̈a t²/2`. `hq` is the angle step of the differences.
fn lagrange_torque(
    pr: &Params<f64>,
    theta: Vector2<f64>,
    dtheta: Vector2<f64>,
    ddtheta: Vector2<f64>,
    asm: Assembly,
    hq: f64,
) -> Option<Vector2<f64>> {
    let e = [Vector2::x(), Vector2::y()];
    // T is quadratic in the rates, so a central difference with a unit step is exact.
    let momentum = |th: Vector2<f64>, dth: Vector2<f64>, k: usize| -> Option<f64> {
        Some((kinetic(pr, th, dth + e[k], asm)? - kinetic(pr, th, dth - e[k], asm)?) / 2.0)
    };
    let ht = hq / (1.0 + dtheta.amax() + ddtheta.amax().sqrt());
    let mut tau = Vector2::zeros();
    for k in 0..2 {
        let dpdt = d4(
            |t| {
                let th = theta + dtheta * t + ddtheta * (0.5 * t * t);
                momentum(th, dtheta + ddtheta * t, k)
            },
            ht,
        )?;
        let dtdq = d4(|s| kinetic(pr, theta + e[k] * s, dtheta, asm), hq)?;
        let dudq = d4(|s| potential(pr, theta + e[k] * s, asm), hq)?;
        tau[k] = dpdt - dtdq + dudq;
    }
    let sgn = |x: f64| if x == 0.0 { 0.0 } else { x.signum() };
    tau += pr.viscous.component_mul(&dtheta)
        + pr.coulomb
            .component_mul(&Vector2::new(sgn(dtheta.x), sgn(dtheta.y)));
    Some(tau)
}

/// The natural size of the torques of a motion: inertial, velocity, gravity and friction
/// parts, so that a relative error means something where the torque cancels to nearly 0.
fn torque_scale(
    rig: &FiveBar<f64>,
    q: &Configuration<f64>,
    w: Vector2<f64>,
    a: Vector2<f64>,
) -> f64 {
    let pr = rig.params();
    let m = rig.reduced_model(q, w).unwrap();
    let gravity: f64 = pr.gravity.norm()
        * (pr.links.iter().map(|l| l.mass).sum::<f64>() + pr.payload)
        * (pr.l1 + pr.l2 + pr.l3 + pr.l4);
    m.ma.amax() * (a.amax() + w.norm_squared()) + m.ha.amax() + gravity + rig.friction(&w).amax()
}

fn motion(rng: &mut Rng) -> (Vector2<f64>, Vector2<f64>) {
    (rng.vec2(-6.0, 6.0), rng.vec2(-60.0, 60.0))
}

/// inverse_dynamics equals Lagrange's equations of the closed chain's own energy.
#[test]
fn inverse_dynamics_matches_lagrange_equations() {
    // Fourth-order differences of an energy exact to rounding: rounding ~1e-16/h, and
    // truncation ~(h/measure²)^4 since near the 0.05 measure floor each derivative of the
    // energy grows like measure^-2; random rigs with a short distal link amplify further.
    // Hence the best of a ladder of steps, 1e-5 rad first. Relative to torque_scale.
    let mut w = Worst::new("inverse_dynamics vs Lagrange, relative", 1e-7);
    each_case(41, cases(), true, |rng, rig, name| {
        let q = sample_config(rng, rig, MIN_MEASURE);
        let (qd, qdd) = motion(rng);
        let lib = rig.inverse_dynamics(&q, qd, qdd).unwrap();
        let s = torque_scale(rig, &q, qd, qdd);
        let (mut err, mut own) = (f64::INFINITY, Vector2::zeros());
        for hq in [1e-5, 3e-6, 3e-5, 1e-6, 1e-4] {
            let Some(t) = lagrange_torque(rig.params(), q.theta_a(), qd, qdd, q.assembly(), hq)
            else {
                continue;
            };
            if (lib - t).amax() / s < err {
                (err, own) = ((lib - t).amax() / s, t);
            }
            if err < 1e-9 {
                break;
            }
        }
        w.record(err, || {
            format!(
                "{name} q = {:?} {:?}, w = {qd:?}, a = {qdd:?}, lib {lib:?} own {own:?}",
                q.theta_a(),
                q.assembly()
            )
        });
    });
    w.finish();
}

/// The test's own velocities (above) against central differences of its own FK.
#[test]
fn own_velocities_match_fd() {
    let mut w = Worst::new(
        "own link velocities vs FD of own FK (test's own code), m/s or rad/s",
        1e-8,
    );
    each_case(40, cases(), true, |rng, rig, name| {
        let q = sample_config(rng, rig, MIN_MEASURE);
        let pr = rig.params();
        let (qd, _) = motion(rng);
        let r = rates(pr, q.theta_a(), qd, q.assembly()).unwrap();
        let base = bodies(pr, q.theta_a(), q.assembly()).unwrap();
        let mut own = vec![r.p.x, r.p.y];
        for i in 0..4 {
            own.extend([r.com[i].x, r.com[i].y, r.omega[i]]);
        }
        let flat = |b: &Bodies| {
            let mut v = vec![b.p.x, b.p.y];
            for i in 0..4 {
                v.extend([b.com[i].x, b.com[i].y, wrap_angle(b.phi[i] - base.phi[i])]);
            }
            fivebar_core::nalgebra::SVector::<f64, 14>::from_row_slice(&v)
        };
        let target = fivebar_core::nalgebra::SVector::<f64, 14>::from_row_slice(&own);
        let hs = common::LADDER.map(|h| h / qd.amax());
        let err = common::best_diff(
            |t| Some(flat(&bodies(pr, q.theta_a() + qd * t, q.assembly())?)),
            &target,
            1,
            &hs,
            1e-10 * (1.0 + target.amax()),
        );
        w.record(err / (1.0 + target.amax()), || {
            format!("{name} q = {:?}", q.theta_a())
        });
    });
    w.finish();
}

/// The reduced model's M_a is the Hessian of the test's own kinetic energy in the rates.
#[test]
fn reduced_mass_matrix_matches_own_kinetic_energy() {
    let mut w = Worst::new("M_a vs Hessian of own T in the rates, relative", 1e-11);
    each_case(42, cases(), true, |rng, rig, name| {
        let q = sample_config(rng, rig, MIN_MEASURE);
        let ma = rig.reduced_model(&q, Vector2::zeros()).unwrap().ma;
        let t = |v: Vector2<f64>| kinetic(rig.params(), q.theta_a(), v, q.assembly()).unwrap();
        let (e1, e2) = (Vector2::x(), Vector2::y());
        let own = Matrix2::new(
            2.0 * t(e1),
            t(e1 + e2) - t(e1) - t(e2),
            t(e1 + e2) - t(e1) - t(e2),
            2.0 * t(e2),
        );
        w.record((ma - own).amax() / ma.amax(), || {
            format!("{name} q = {:?}", q.theta_a())
        });
    });
    w.finish();
}

/// forward_dynamics inverts inverse_dynamics, both ways.
#[test]
fn forward_dynamics_inverts_inverse_dynamics() {
    let mut acc = Worst::new("FD(ID(a)) = a, relative", 1e-9);
    let mut tor = Worst::new("ID(FD(tau)) = tau, relative", 1e-9);
    each_case(43, cases(), true, |rng, rig, name| {
        let q = sample_config(rng, rig, MIN_MEASURE);
        let (qd, qdd) = motion(rng);
        let tau = rig.inverse_dynamics(&q, qd, qdd).unwrap();
        let back = rig.forward_dynamics(&q, qd, tau).unwrap();
        let s = torque_scale(rig, &q, qd, qdd);
        acc.record((back - qdd).amax() / (1.0 + qdd.amax()), || {
            format!("{name} q = {:?}, w = {qd:?}, a = {qdd:?}", q.theta_a())
        });
        let t2 = rng.vec2(-2.0, 2.0);
        let a2 = rig.forward_dynamics(&q, qd, t2).unwrap();
        let t2b = rig.inverse_dynamics(&q, qd, a2).unwrap();
        tor.record((t2b - t2).amax() / s.max(t2.amax()), || {
            format!("{name} q = {:?}, w = {qd:?}, tau = {t2:?}", q.theta_a())
        });
    });
    acc.finish();
    tor.finish();
}

/// M_a is symmetric positive definite; M_a = Wᵀ M0 W and h_a = Wᵀ (M0 Ẇθ̇a + V0 + G0) from
/// the serial arms; inverse dynamics is M_a θ̈a + h_a + friction.
#[test]
fn reduced_model_is_spd_and_consistent_with_the_serial_arms() {
    let mut sym = Worst::new("M_a asymmetry, relative", 1e-15);
    let mut cons = Worst::new("M_a, h_a, ID vs W^T (M0, V0, G0), relative", 1e-12);
    let mut min_ratio = f64::INFINITY;
    each_case(44, cases(), true, |rng, rig, name| {
        let q = sample_config(rng, rig, MIN_MEASURE);
        let (qd, qdd) = motion(rng);
        let m = rig.reduced_model(&q, qd).unwrap();
        let ma = m.ma;
        sym.record((ma.m12 - ma.m21).abs() / ma.amax(), || {
            format!("{name} q = {:?}", q.theta_a())
        });
        let half_tr = 0.5 * (ma.m11 + ma.m22);
        let det = ma.m11 * ma.m22 - ma.m12 * ma.m21;
        let root = (half_tr * half_tr - det).max(0.0).sqrt();
        let (lo, hi) = (half_tr - root, half_tr + root);
        assert!(
            lo > 0.0 && det > 0.0,
            "{name}: M_a not positive definite: {ma:?}"
        );
        min_ratio = min_ratio.min(lo / hi);

        let w = rig.w_matrix(&q).unwrap();
        let dth = w * qd;
        let sd = rig.serial_dynamics(&q, dth).unwrap();
        // M0 is symmetric, and block diagonal per chain in the order [θ1, θ3, θ2, θ4].
        assert_eq!(sd.m0, sd.m0.transpose());
        for (i, j) in [(0, 1), (0, 3), (1, 2), (2, 3)] {
            assert_eq!(sd.m0[(i, j)], 0.0, "M0 couples the chains at ({i}, {j})");
        }
        let bias = rig.w_bias(&q, qd).unwrap();
        let ma2 = w.transpose() * sd.m0 * w;
        let ha2 = w.transpose() * (sd.m0 * bias + sd.v0 + sd.g0);
        let id = rig.inverse_dynamics(&q, qd, qdd).unwrap();
        let id2 = ma * qdd + m.ha + rig.friction(&qd);
        let s = torque_scale(rig, &q, qd, qdd);
        let err = ((ma2 - ma).amax() / ma.amax())
            .max((ha2 - m.ha).amax() / s)
            .max((id2 - id).amax() / s);
        cons.record(err, || format!("{name} q = {:?}, w = {qd:?}", q.theta_a()));
    });
    eprintln!("  smallest eigenvalue ratio of M_a seen: {min_ratio:.3e}");
    sym.finish();
    cons.finish();
}

/// The active torques, accelerations and M_a do not depend on which chain carries the
/// payload in the virtual cut.
#[test]
fn torques_do_not_depend_on_the_payload_chain() {
    let mut w = Worst::new("payload on Right vs Left: ID, FD, M_a, relative", 1e-12);
    let mut rng = Rng::new(45);
    let mut run = |pr: Params<f64>, name: &str, rng: &mut Rng| {
        let right = FiveBar::new(Params {
            payload_chain: Chain::Right,
            ..pr
        })
        .unwrap();
        let left = FiveBar::new(Params {
            payload_chain: Chain::Left,
            ..pr
        })
        .unwrap();
        let q = sample_config(rng, &right, MIN_MEASURE);
        let (qd, qdd) = motion(rng);
        let tr = right.inverse_dynamics(&q, qd, qdd).unwrap();
        let tl = left.inverse_dynamics(&q, qd, qdd).unwrap();
        let tau = rng.vec2(-2.0, 2.0);
        let ar = right.forward_dynamics(&q, qd, tau).unwrap();
        let al = left.forward_dynamics(&q, qd, tau).unwrap();
        let mr = right.reduced_model(&q, qd).unwrap();
        let ml = left.reduced_model(&q, qd).unwrap();
        let s = torque_scale(&right, &q, qd, qdd);
        let err = ((tr - tl).amax() / s)
            .max((ar - al).amax() / (1.0 + ar.amax()))
            .max((mr.ma - ml.ma).amax() / mr.ma.amax())
            .max((mr.ha - ml.ha).amax() / s);
        w.record(err, || format!("{name} q = {:?}", q.theta_a()));
    };
    for _ in 0..cases() {
        // A heavy payload, so that a wrong cut would show.
        let pr = Params {
            payload: 0.5,
            ..common::asym_params()
        };
        run(pr, "asymmetric", &mut rng);
        let pr = Params {
            payload: rng.uniform(0.05, 1.0),
            ..common::random_params(&mut rng)
        };
        run(pr, "random", &mut rng);
    }
    w.finish();
}

/// Friction adds b ω + f sign(ω) to the torques, with sign(0) = 0.
#[test]
fn friction_is_added_to_the_torques() {
    let rig = common::asym_rig();
    let pr = rig.params();
    let frictionless = FiveBar::new(Params {
        viscous: Vector2::zeros(),
        coulomb: Vector2::zeros(),
        ..*pr
    })
    .unwrap();
    let mut w = Worst::new(
        "ID(with friction) - ID(without) = b w + f sign w, relative",
        1e-14,
    );
    let mut rng = Rng::new(46);
    for _ in 0..cases() {
        let q = sample_config(&mut rng, &rig, MIN_MEASURE);
        let (mut qd, qdd) = motion(&mut rng);
        // Each rate exactly 0 in some cases (sign 0 = 0), either joint.
        match rng.below(6) {
            0 => qd.x = 0.0,
            1 => qd.y = 0.0,
            _ => {}
        }
        let f = rig.inverse_dynamics(&q, qd, qdd).unwrap()
            - frictionless.inverse_dynamics(&q, qd, qdd).unwrap();
        let sgn = |x: f64| if x == 0.0 { 0.0 } else { x.signum() };
        let want = Vector2::new(
            pr.viscous.x * qd.x + pr.coulomb.x * sgn(qd.x),
            pr.viscous.y * qd.y + pr.coulomb.y * sgn(qd.y),
        );
        let s = torque_scale(&rig, &q, qd, qdd);
        assert_eq!(rig.friction(&qd), want);
        w.record((f - want).amax() / s, || format!("w = {qd:?}"));
    }
    w.finish();
    // At rest on either joint (and at -0.0) the Coulomb term is zero, not f / 0.
    let (b, f) = (pr.viscous, pr.coulomb);
    for (qd, want) in [
        (Vector2::new(0.3, 0.0), Vector2::new(b.x * 0.3 + f.x, 0.0)),
        (Vector2::new(0.0, -0.2), Vector2::new(0.0, -b.y * 0.2 - f.y)),
        (Vector2::new(-0.0, 0.0), Vector2::zeros()),
    ] {
        assert_eq!(rig.friction(&qd), want, "{qd:?}");
    }
}

/// f32 agrees with f64 on the same rig and inputs (both read from the same f32 values).
#[test]
fn f32_agrees_with_f64() {
    // f32 rounding is 6e-8; FK, J and the dynamics amplify it by up to a few 1/measure
    // factors at the 0.05 floor. Positions in m, the rest relative to their natural size.
    let mut fk = Worst::new("f32 vs f64: FK P, m", 1e-5);
    let mut jac = Worst::new("f32 vs f64: J, relative", 1e-3);
    let mut id = Worst::new("f32 vs f64: inverse dynamics, relative", 1e-3);
    let mut fdy = Worst::new("f32 vs f64: forward dynamics, relative", 1e-3);
    let mut rng = Rng::new(47);
    let fixed = [
        FiveBar::default_rig().params().to_owned(),
        common::asym_params(),
    ];
    for pr in fixed {
        let p32 = params_f32(&pr);
        let rig32 = FiveBar::<f32>::new(p32).unwrap();
        let rig = FiveBar::<f64>::new(params_f64(&p32)).unwrap();
        for _ in 0..cases() {
            let q0 = sample_config(&mut rng, &rig, MIN_MEASURE);
            let t32 = q0.theta_a().map(|x| x as f32);
            let (qd, qdd) = motion(&mut rng);
            let (w32, a32) = (qd.map(|x| x as f32), qdd.map(|x| x as f32));
            let (qd, qdd) = (w32.map(f64::from), a32.map(f64::from));
            let asm = q0.assembly();
            let q = rig.forward_kinematics(t32.map(f64::from), asm).unwrap();
            let Ok(q32) = rig32.forward_kinematics(t32, asm) else {
                panic!("f32 FK failed where f64 assembles at {t32:?}");
            };
            let ctx = || format!("theta_a = {t32:?} {asm:?}, w = {w32:?}, a = {a32:?}");
            fk.record((q32.p.map(f64::from) - q.p).amax(), ctx);
            let (j, j32) = (rig.jacobian(&q).unwrap(), rig32.jacobian(&q32).unwrap());
            jac.record((j32.map(f64::from) - j).amax() / j.amax(), ctx);
            let tau = rig.inverse_dynamics(&q, qd, qdd).unwrap();
            let tau32 = rig32.inverse_dynamics(&q32, w32, a32).unwrap();
            let s = torque_scale(&rig, &q, qd, qdd);
            id.record((tau32.map(f64::from) - tau).amax() / s, ctx);
            let t = rng.vec2(-1.0, 1.0).map(|x| f64::from(x as f32));
            let acc = rig.forward_dynamics(&q, qd, t).unwrap();
            let acc32 = rig32
                .forward_dynamics(&q32, w32, t.map(|x| x as f32))
                .unwrap();
            fdy.record(
                (acc32.map(f64::from) - acc).amax() / (1.0 + acc.amax()),
                ctx,
            );
        }
    }
    fk.finish();
    jac.finish();
    id.finish();
    fdy.finish();
}

#[test]
fn slender_link_obeys_the_parallel_axis_theorem() {
    // The bar's inertia about its proximal end by summing thin slices (midpoint rule), then
    // moved to the centre of mass by the parallel-axis theorem: an independent J = m l²/12.
    for (m, l) in [(0.3, 0.2), (0.2, 0.25), (1.7, 0.05)] {
        let n = 10_000;
        let dm = m / n as f64;
        let about_end: f64 = (0..n)
            .map(|i| dm * ((i as f64 + 0.5) * l / n as f64).powi(2))
            .sum();
        let link = Link::slender(m, l);
        assert_eq!(link.mass, m);
        assert!((link.com - l / 2.0).abs() < 1e-15);
        let expected = about_end - m * (l / 2.0).powi(2);
        assert!(
            (link.inertia - expected).abs() < 1e-7 * expected,
            "{} vs {expected}",
            link.inertia
        );
    }
}

#[test]
fn default_rig_is_the_documented_one() {
    // The README's "The default rig", spelled out: uniform bars, horizontal,
    // frictionless, 1e-4 kg m² rotors, no payload.
    let p = Params::<f64>::default_rig();
    let lengths = [0.20, 0.25, 0.20, 0.25];
    assert_eq!([p.l1, p.l2, p.l3, p.l4], lengths);
    assert_eq!(p.d, 0.15);
    for ((link, m), l) in p.links.iter().zip([0.3, 0.2, 0.3, 0.2]).zip(lengths) {
        assert_eq!(link.mass, m);
        assert!((link.com - l / 2.0).abs() < 1e-15);
        assert!((link.inertia - m * l * l / 12.0).abs() < 1e-15);
    }
    assert_eq!(p.rotor, Vector2::repeat(1e-4));
    assert_eq!(p.payload, 0.0);
    assert_eq!(
        (p.gravity, p.viscous, p.coulomb),
        (Vector2::zeros(), Vector2::zeros(), Vector2::zeros())
    );
    assert_eq!(p.margin, 1e-6);
    assert_eq!(p.payload_chain, Chain::Right);
}

//! Impedance control and force estimation: the law against its formula evaluated with the
//! test's own kinematics (forward kinematics and a finite-difference Jacobian), `Jᵀ` against
//! virtual work, the taper near type II, what happens at type I, safety on wild input, f32
//! against f64, and the force estimate against forward dynamics with a known force.

mod common;

use std::f64::consts::PI;

use common::{
    MIN_MEASURE, Pose, Rng, Worst, cases, check_output, each_case, own_fk, params_f32, params_f64,
    sample_config, sample_near, wild2,
};
use fivebar_core::nalgebra::{Matrix2, Vector2};
use fivebar_core::{
    Assembly, Compensation, Configuration, Error, FiveBar, Impedance, JointState, Params,
    SingularityKind, TaskController, TaskPoint,
};

/// The default guard of [`Impedance`], restated: the taper runs from it to twice it.
const GUARD: f64 = 0.02;
/// A limit no test torque reaches, to see the law unsaturated.
const NO_LIMIT: f64 = 1e12;

fn pose(rig: &FiveBar<f64>, theta: Vector2<f64>, asm: Assembly) -> Option<Pose> {
    own_fk(rig.params(), theta.x, theta.y, asm)
}

/// The test's own Jacobian: fourth-order central differences of its own forward kinematics.
fn fd_jacobian(rig: &FiveBar<f64>, theta: Vector2<f64>, asm: Assembly, h: f64) -> Matrix2<f64> {
    let col = |k: usize| {
        let p = |s: f64| {
            let mut t = theta;
            t[k] += s;
            pose(rig, t, asm).expect("assembles near the sample").p
        };
        (p(-2.0 * h) - p(2.0 * h) + (p(h) - p(-h)) * 8.0) / (12.0 * h)
    };
    Matrix2::from_columns(&[col(0), col(1)])
}

/// A random symmetric positive semi-definite matrix: `R diag(a, b) Rᵀ`.
fn spd(rng: &mut Rng, lo: f64, hi: f64) -> Matrix2<f64> {
    let r = fivebar_core::nalgebra::Rotation2::new(rng.uniform(-PI, PI)).into_inner();
    let d = Matrix2::from_diagonal(&Vector2::new(rng.uniform(lo, hi), rng.uniform(lo, hi)));
    let m = r * d * r.transpose();
    (m + m.transpose()) * 0.5
}

fn impedance(
    rig: &FiveBar<f64>,
    asm: Assembly,
    k: Matrix2<f64>,
    d: Matrix2<f64>,
    limit: f64,
) -> Impedance<f64> {
    Impedance::with_matrices(*rig, asm, k, d, Vector2::repeat(limit)).expect("valid gains")
}

fn rel(a: &Vector2<f64>, b: &Vector2<f64>) -> f64 {
    (a - b).amax() / b.amax().max(1e-3)
}

/// The potential energy's gradient, the torque that holds the rig against gravity: the test's
/// own `U = -g · Σ m r_c` (links and payload) differentiated numerically.
fn fd_gravity(rig: &FiveBar<f64>, theta: Vector2<f64>, asm: Assembly) -> Vector2<f64> {
    let pr: &Params<f64> = rig.params();
    let energy = |t: Vector2<f64>| {
        let ps = pose(rig, t, asm).expect("assembles");
        let u = |a: f64| Vector2::new(a.cos(), a.sin());
        let [l1, l2, l3, l4] = pr.links;
        let (a, c) = (rig.a(), rig.c());
        let r = (a + u(ps.phi[0]) * l1.com) * l1.mass
            + (ps.b + u(ps.phi[1]) * l2.com) * l2.mass
            + (c + u(ps.phi[2]) * l3.com) * l3.mass
            + (ps.d + u(ps.phi[3]) * l4.com) * l4.mass
            + ps.p * pr.payload;
        -pr.gravity.dot(&r)
    };
    let h = 1e-5;
    let d = |k: usize| {
        let e = |s: f64| {
            let mut t = theta;
            t[k] += s;
            energy(t)
        };
        (e(-2.0 * h) - e(2.0 * h) + (e(h) - e(-h)) * 8.0) / (12.0 * h)
    };
    Vector2::new(d(0), d(1))
}

fn own_friction(pr: &Params<f64>, w: &Vector2<f64>) -> Vector2<f64> {
    let s = |x: f64| if x == 0.0 { 0.0 } else { x.signum() };
    Vector2::new(
        pr.viscous.x * w.x + pr.coulomb.x * s(w.x),
        pr.viscous.y * w.y + pr.coulomb.y * s(w.y),
    )
}

/// A random state near `q` with a desired point a few mm away.
fn scene(rng: &mut Rng, q: &Configuration<f64>) -> (JointState<f64>, TaskPoint<f64>, Vector2<f64>) {
    let m = JointState {
        theta: q.theta_a,
        omega: rng.vec2(-3.0, 3.0),
    };
    let d = TaskPoint {
        p: q.p + rng.vec2(-0.01, 0.01),
        v: rng.vec2(-0.5, 0.5),
        a: rng.vec2(-5.0, 5.0),
    };
    (m, d, rng.vec2(-2.0, 2.0))
}

/// Clear of singularities, the torque is `Jᵀ (K (p_d - p) + D (ṗ_d - J θ̇) + F_ff)` with
/// p and J from the test's own kinematics, plus the test's own gravity (gradient of its
/// potential energy) and friction when compensating.
#[test]
fn impedance_computes_its_law() {
    let mut w = Worst::new("impedance law vs own J and FK", 1e-6);
    let mut wc = Worst::new(
        "gravity + friction compensation vs own energy gradient",
        1e-6,
    );
    each_case(0x1AB0, cases() / 4, true, |rng, rig, name| {
        let q = sample_config(rng, rig, MIN_MEASURE);
        let asm = q.assembly();
        let (k, d) = (spd(rng, 0.0, 3000.0), spd(rng, 0.0, 30.0));
        let (m, des, f) = scene(rng, &q);
        let j = fd_jacobian(rig, q.theta_a, asm, 1e-5);
        let p = pose(rig, q.theta_a, asm).unwrap().p;
        let force = k * (des.p - p) + d * (des.v - j * m.omega) + f;
        let want = j.transpose() * force;
        let mut c = impedance(rig, asm, k, d, NO_LIMIT);
        let out = c.step(&m, &des, f).unwrap();
        assert!(!out.degraded && out.saturated == [false, false], "{out:?}");
        w.record(rel(&out.torque, &want), || format!("{name} {q:?}"));

        let mut c = c.with_compensation(Compensation::GravityFriction);
        let out = c.step(&m, &des, f).unwrap();
        let comp = fd_gravity(rig, q.theta_a, asm) + own_friction(rig.params(), &m.omega);
        wc.record(rel(&out.torque, &(want + comp)), || format!("{name} {q:?}"));
        // Clear of every singularity (measures >= 2 guard) nothing is tapered.
        assert!(!out.degraded, "{out:?}");
        let mut c = c.with_compensation(Compensation::Dynamics);
        assert!(!c.step(&m, &des, f).unwrap().degraded, "{name} {q:?}");
    });
    w.finish();
    wc.finish();
}

/// With full compensation and an exact model, the rig's task-space motion obeys
/// `Λ (p̈ - a_d) = F`: the core's forward dynamics under the controller's torque, mapped to
/// P with the test's own `J` and `J̇ θ̇` (second differences of its own FK along the motion),
/// satisfy `M_a J⁻¹ (p̈ - a_d) = Jᵀ F`.
#[test]
fn full_compensation_leaves_spring_damper_and_task_inertia() {
    let mut w = Worst::new("M_a J^-1 (p'' - a_d) = J^T F", 1e-4);
    each_case(0x1AB1, cases() / 8, true, |rng, rig, name| {
        let q = sample_config(rng, rig, MIN_MEASURE);
        let asm = q.assembly();
        let (k, d) = (spd(rng, 0.0, 3000.0), spd(rng, 0.0, 30.0));
        let (m, des, f) = scene(rng, &q);
        let mut c = impedance(rig, asm, k, d, NO_LIMIT).with_compensation(Compensation::Dynamics);
        let tau = c.step(&m, &des, f).unwrap().torque;
        let alpha = rig.forward_dynamics(&q, m.omega, tau).unwrap();
        // P's acceleration along θ(t) = θ + ω t + α t²/2, by second differences at t = 0.
        let h = 1e-4;
        let pt = |t: f64| {
            let th = q.theta_a + m.omega * t + alpha * (0.5 * t * t);
            pose(rig, th, asm).unwrap().p
        };
        let pdd = ((pt(h) + pt(-h)) * 16.0 - pt(2.0 * h) - pt(-2.0 * h) - pt(0.0) * 30.0)
            / (12.0 * h * h);
        let j = fd_jacobian(rig, q.theta_a, asm, 1e-5);
        let p = pose(rig, q.theta_a, asm).unwrap().p;
        let force = k * (des.p - p) + d * (des.v - j * m.omega) + f;
        let ma = rig.reduced_model(&q, m.omega).unwrap().ma;
        let lhs = ma * j.try_inverse().unwrap() * (pdd - des.a);
        let rhs = j.transpose() * force;
        let scale = rhs
            .amax()
            .max((ma * j.try_inverse().unwrap() * des.a).amax());
        w.record((lhs - rhs).amax() / scale.max(1e-3), || {
            format!("{name} {q:?}")
        });
    });
    w.finish();
}

/// `Jᵀ` is the virtual-work map: for a pure force (K = D = 0), `Fᵀ δp = τᵀ δθ_a` with δp
/// the test's own FK over a small motion δθ_a.
#[test]
fn torque_is_the_virtual_work_of_the_force() {
    let mut w = Worst::new("F·δp vs τ·δθ", 1e-7);
    each_case(0x1AB2, cases() / 4, true, |rng, rig, name| {
        let q = sample_config(rng, rig, MIN_MEASURE);
        let asm = q.assembly();
        let f = rng.vec2(-10.0, 10.0);
        let z = Matrix2::zeros();
        let mut c = impedance(rig, asm, z, z, NO_LIMIT);
        let m = JointState {
            theta: q.theta_a,
            omega: rng.vec2(-3.0, 3.0),
        };
        let des = TaskPoint {
            p: rng.vec2(-1.0, 1.0),
            v: rng.vec2(-1.0, 1.0),
            a: Vector2::zeros(),
        };
        let tau = c.step(&m, &des, f).unwrap().torque;
        let dir = rng.vec2(-1.0, 1.0).normalize();
        let h = 1e-6;
        let p = |s: f64| pose(rig, q.theta_a + dir * s, asm).unwrap().p;
        // Central difference: δW over [-h, h], divided by 2h on both sides.
        let dw_force = f.dot(&(p(h) - p(-h))) / (2.0 * h);
        let dw_motor = tau.dot(&dir);
        let scale = f.norm() * (rig.params().l1 + rig.params().l3);
        w.record((dw_force - dw_motor).abs() / scale, || {
            format!("{name} {q:?}")
        });
    });
    w.finish();
}

/// Approaching type II the rendered force is tapered by `3x² - 2x³`,
/// `x = (s - guard)/guard`: the torque is that fraction of the full `Jᵀ F` (the test's own
/// J), `degraded` is set below `2 guard`, nothing at all is rendered below `guard`, and the
/// torque stays under `2 max(l1, l3) |F|∞ / guard` however close the singularity.
#[test]
fn force_tapers_to_zero_approaching_type_ii() {
    let mut wt = Worst::new("taper fraction vs 3x^2 - 2x^3", 1e-5);
    let mut wb = Worst::new("|tau| / bound near type II", 1.0);
    let mut wg = Worst::new("compensated taper vs frac (J^T F + own gravity)", 1e-4);
    let mut rng = Rng::new(0x1AB3);
    let mut seen = [0usize; 3];
    for (name, rig) in common::rigs() {
        let pr = *rig.params();
        let n = cases() / 4;
        for i in 0..n {
            // Measures from 1e-9 up to 3 guard, log-spread on even cases; the odd ones spread
            // evenly over [guard, 3 guard], so that the taper and the full band (a few per
            // cent of the log range) are covered at any FIVEBAR_CASES.
            let x = i as f64 / n as f64;
            let lo = if i % 2 == 0 {
                1e-9 * (3.0 * GUARD / 1e-9f64).powf(x)
            } else {
                GUARD * (1.0 + 2.0 * x)
            };
            let Some(q) = common::try_sample_near(
                &mut rng,
                &rig,
                SingularityKind::TypeII,
                lo,
                lo * 1.1,
                10_000,
            ) else {
                continue;
            };
            let s = q.singularity().type2;
            if q.singularity().type1().1 < 1e-3 {
                continue;
            }
            let asm = q.assembly();
            let f = rng.vec2(-5.0, 5.0);
            let z = Matrix2::zeros();
            let m = JointState {
                theta: q.theta_a,
                omega: Vector2::zeros(),
            };
            let des = TaskPoint {
                p: q.p,
                v: Vector2::zeros(),
                a: Vector2::zeros(),
            };
            let out = impedance(&rig, asm, z, z, NO_LIMIT)
                .step(&m, &des, f)
                .unwrap();
            assert!(out.torque.iter().all(|t| t.is_finite()));
            assert_eq!(out.degraded, s < 2.0 * GUARD, "s = {s:e} {out:?}");
            // The compensation's model terms taper with the force (at rest and with a_d = 0
            // both modes add the gravity torque); friction, on rates only, does not.
            let omega = rng.vec2(-3.0, 3.0);
            let moving = JointState { omega, ..m };
            let friction = own_friction(&pr, &omega);
            let gf = impedance(&rig, asm, z, z, NO_LIMIT)
                .with_compensation(Compensation::GravityFriction)
                .step(&moving, &des, f)
                .unwrap();
            let dy = impedance(&rig, asm, z, z, NO_LIMIT)
                .with_compensation(Compensation::Dynamics)
                .step(&m, &des, f)
                .unwrap();
            assert_eq!(gf.degraded, s < 2.0 * GUARD, "s = {s:e} {gf:?}");
            // The inertia term also tapers with the type I measure.
            let type1 = q.singularity().type1().1;
            assert_eq!(
                dy.degraded,
                s < 2.0 * GUARD || type1 < 2.0 * GUARD,
                "s = {s:e} {dy:?}"
            );
            if s <= GUARD {
                assert!((gf.torque - friction).amax() <= 1e-12, "s = {s:e} {gf:?}");
                assert_eq!(dy.torque, Vector2::zeros(), "s = {s:e}");
            } else if s > 1.2 * GUARD && s < 2.5 * GUARD {
                // Where the test's own gravity gradient is accurate (near type II it
                // grows like 1/s).
                let x = ((s - GUARD) / GUARD).min(1.0);
                let frac = x * x * (3.0 - 2.0 * x);
                let full = fd_jacobian(&rig, q.theta_a, asm, 1e-5).transpose() * f
                    + fd_gravity(&rig, q.theta_a, asm);
                wg.record(rel(&(gf.torque - friction), &(full * frac)), || {
                    format!("{name} s={s:e}")
                });
                wg.record(rel(&dy.torque, &(full * frac)), || {
                    format!("{name} s={s:e}")
                });
            }
            let bound = 2.0 * pr.l1.max(pr.l3) * f.amax() / GUARD;
            wb.record(out.torque.amax() / bound, || format!("{name} s={s:e}"));
            if s <= GUARD {
                assert_eq!(out.torque, Vector2::zeros(), "s = {s:e}");
                seen[0] += 1;
            } else {
                let x = ((s - GUARD) / GUARD).min(1.0);
                let frac = x * x * (3.0 - 2.0 * x);
                let full =
                    fd_jacobian(&rig, q.theta_a, asm, 1e-7 * s.min(1.0) * 100.0).transpose() * f;
                wt.record(rel(&out.torque, &(full * frac)), || {
                    format!("{name} s={s:e}")
                });
                seen[if s < 2.0 * GUARD { 1 } else { 2 }] += 1;
            }
        }
    }
    eprintln!(
        "below guard {}, tapering {}, full {}",
        seen[0], seen[1], seen[2]
    );
    assert!(seen.iter().all(|&n| n >= 10), "{seen:?}");
    wt.finish();
    wb.finish();
    wg.finish();
}

/// At type I (a chain stretched or folded) Jᵀ loses rank: a force F along the stretched
/// link 2 needs no torque at C and only `l1 |sin θ2| |F|` at A (by the geometry: column 1 of
/// J is `l1 sin θ2 / sin(φ4-φ2)` times a unit vector at `φ4 - π/2`, so its dot product with
/// `e2` is `l1 sin θ2`), vanishing with the measure; nothing blows up.
#[test]
fn type_i_force_along_the_stretched_chain_is_not_rendered() {
    let mut w = Worst::new("|tau| / (l1 |sin theta2| |F|) - 1 at type I right", 1e-6);
    let mut rng = Rng::new(0x1AB4);
    for (name, rig) in common::rigs() {
        for _ in 0..cases() / 8 {
            let q = sample_near(&mut rng, &rig, SingularityKind::TypeIRight, 1e-9, 1e-3);
            let sing = q.singularity();
            if sing.type2 < 4.0 * GUARD || sing.type1_left < 0.05 {
                continue;
            }
            let e2 = q.e[1];
            let f = e2 * rng.uniform(-10.0, 10.0);
            let z = Matrix2::zeros();
            let m = JointState {
                theta: q.theta_a,
                omega: Vector2::zeros(),
            };
            let des = TaskPoint {
                p: q.p,
                v: Vector2::zeros(),
                a: Vector2::zeros(),
            };
            for comp in [Compensation::None, Compensation::Dynamics] {
                let out = impedance(&rig, q.assembly(), z, z, NO_LIMIT)
                    .with_compensation(comp)
                    .step(&m, &des, f)
                    .unwrap();
                assert!(out.torque.iter().all(|t| t.is_finite()), "{out:?}");
                if comp == Compensation::None {
                    let want = rig.params().l1 * sing.type1_right * f.norm();
                    assert!(out.torque.y.abs() <= 1e-9 * f.norm(), "{out:?}");
                    w.record((out.torque.x.abs() / want - 1.0).abs(), || {
                        format!("{name} {q:?}")
                    });
                } else {
                    // The inertia term needs J⁻¹: tapered away, and reported; the desired
                    // acceleration, which only it uses, does not enter the torque at all,
                    // however large (J⁻¹ a would overflow here).
                    assert!(out.degraded, "{out:?}");
                    let wild = TaskPoint {
                        a: Vector2::new(4e307, -4e307),
                        ..des
                    };
                    let again = impedance(&rig, q.assembly(), z, z, NO_LIMIT)
                        .with_compensation(comp)
                        .step(&m, &wild, f)
                        .unwrap();
                    assert_eq!(again, out, "{name} {q:?}");
                }
            }
        }
    }
    w.finish();
}

/// Between the type I guard and twice it, the inertia term of the full compensation is
/// the taper `3x² - 2x³` of `M_a J⁻¹ a_d` (at rest, so `J̇ θ̇ = 0`; `M_a J⁻¹ a_d` from the
/// inverse dynamics at the acceleration `J⁻¹ a_d`, J the test's own), and reported as
/// degraded; gravity compensation has no such term and is not.
#[test]
fn type_i_inertia_term_tapers_between_guard_and_twice_it() {
    let mut w = Worst::new("inertia term vs taper * M_a J^-1 a_d near type I", 1e-5);
    let mut rng = Rng::new(0x1AB8);
    let mut n = 0;
    for (name, rig) in common::rigs() {
        for _ in 0..cases() / 8 {
            let Some(q) = common::try_sample_near(
                &mut rng,
                &rig,
                SingularityKind::TypeIRight,
                1.1 * GUARD,
                1.9 * GUARD,
                10_000,
            ) else {
                continue;
            };
            let sing = q.singularity();
            if sing.type2 < 4.0 * GUARD || sing.type1_left < 4.0 * GUARD {
                continue;
            }
            let asm = q.assembly();
            let z = Matrix2::zeros();
            let m = JointState {
                theta: q.theta_a,
                omega: Vector2::zeros(),
            };
            let rest = TaskPoint {
                p: q.p,
                v: Vector2::zeros(),
                a: Vector2::zeros(),
            };
            let des = TaskPoint {
                a: rng.vec2(-5.0, 5.0),
                ..rest
            };
            let law = |comp| impedance(&rig, asm, z, z, NO_LIMIT).with_compensation(comp);
            let out = law(Compensation::Dynamics)
                .step(&m, &des, Vector2::zeros())
                .unwrap();
            let base = law(Compensation::Dynamics)
                .step(&m, &rest, Vector2::zeros())
                .unwrap();
            assert!(out.degraded, "{name} {q:?}");
            let gf = law(Compensation::GravityFriction)
                .step(&m, &des, Vector2::zeros())
                .unwrap();
            assert!(!gf.degraded, "{name} {q:?}");
            let x = (sing.type1_right - GUARD) / GUARD;
            let frac = x * x * (3.0 - 2.0 * x);
            let jinv = fd_jacobian(&rig, q.theta_a, asm, 1e-6)
                .try_inverse()
                .unwrap();
            let id = |acc| rig.inverse_dynamics(&q, Vector2::zeros(), acc).unwrap();
            let want = (id(jinv * des.a) - id(Vector2::zeros())) * frac;
            w.record(rel(&(out.torque - base.torque), &want), || {
                format!("{name} {q:?}")
            });
            n += 1;
        }
    }
    assert!(n >= 10, "{n}");
    w.finish();
}

/// Below the type II guard the rig goes limp apart from friction compensation: in every
/// mode the torque is the friction compensation alone (zero without compensation), not
/// saturated, degraded, whatever the gains and the desired point (even stiffness near the
/// float range and a desired acceleration whose model terms would overflow).
#[test]
fn below_the_type_ii_guard_only_friction_is_compensated() {
    let mut rng = Rng::new(0x1AB7);
    let mut n = 0;
    for (name, rig) in common::rigs() {
        for _ in 0..cases() / 8 {
            let Some(q) = common::try_sample_near(
                &mut rng,
                &rig,
                SingularityKind::TypeII,
                0.2 * GUARD,
                0.9 * GUARD,
                10_000,
            ) else {
                continue;
            };
            if q.singularity().type1().1 < 4.0 * GUARD {
                continue;
            }
            let asm = q.assembly();
            // Inputs under 1 (the law's own scale), so that K (p_d - p) is 1.5e307 N and
            // J^T of it, J ~ l / s, overflows.
            let m = JointState {
                theta: q.theta_a,
                omega: rng.vec2(-0.9, 0.9),
            };
            let des = TaskPoint {
                p: q.p + Vector2::new(0.1, -0.1),
                v: rng.vec2(-0.5, 0.5),
                a: Vector2::new(4e307, -4e307),
            };
            let k = Matrix2::identity() * 1.5e308;
            let d = Matrix2::identity() * 30.0;
            for comp in [
                Compensation::None,
                Compensation::GravityFriction,
                Compensation::Dynamics,
            ] {
                let out = impedance(&rig, asm, k, d, NO_LIMIT)
                    .with_compensation(comp)
                    .step(&m, &des, Vector2::zeros())
                    .unwrap();
                let want = if comp == Compensation::None {
                    Vector2::zeros()
                } else {
                    own_friction(rig.params(), &m.omega)
                };
                assert!(
                    (out.torque - want).amax() <= 1e-12
                        && out.degraded
                        && out.saturated == [false, false],
                    "{name} {comp:?} {q:?}: {out:?}, want {want:?}"
                );
            }
            n += 1;
        }
    }
    assert!(n >= 10, "{n}");
}

/// A demand past the float range keeps its direction: each torque at the limit with the
/// sign of `Jᵀ K (p_d - p)` (the test's own J; errors of 1e307 m, so that only the direction
/// is finite), zero where that is zero (no force rendered, the model terms overflowing).
#[test]
fn an_overflowing_demand_keeps_its_direction() {
    let mut rng = Rng::new(0x1AB9);
    let mut n = 0;
    for (name, rig) in common::rigs() {
        for _ in 0..cases() / 8 {
            let q = sample_config(&mut rng, &rig, MIN_MEASURE);
            let asm = q.assembly();
            let k = spd(&mut rng, 1000.0, 3000.0);
            let dir = common::unit(rng.uniform(-PI, PI));
            let m = JointState {
                theta: q.theta_a,
                omega: Vector2::zeros(),
            };
            let des = TaskPoint {
                p: q.p + dir * 1e307,
                v: Vector2::zeros(),
                a: Vector2::zeros(),
            };
            let lim = Vector2::new(0.7, 1.3);
            let want = fd_jacobian(&rig, q.theta_a, asm, 1e-5).transpose() * (k * dir);
            // Skip a direction with a torque near zero, or one that would not overflow.
            if want.iter().any(|t| t.abs() < 1e-3 * want.amax()) || want.amax() < 100.0 {
                continue;
            }
            let out = Impedance::with_matrices(rig, asm, k, Matrix2::zeros(), lim)
                .unwrap()
                .step(&m, &des, Vector2::zeros())
                .unwrap();
            let sign = want.map(f64::signum);
            assert_eq!(out.torque, sign.component_mul(&lim), "{name} {q:?}");
            assert_eq!(out.demanded, sign * f64::MAX, "{name} {q:?}");
            assert!(out.saturated == [true, true] && out.degraded, "{out:?}");
            n += 1;
        }
    }
    assert!(n >= 10, "{n}");
    // No force (K = D = 0), the full compensation's rate terms overflowing: zero torque.
    let rig = FiveBar::<f64>::default_rig();
    let q = sample_config(&mut rng, &rig, MIN_MEASURE);
    let m = JointState {
        theta: q.theta_a,
        omega: Vector2::new(1e200, -1e200),
    };
    let des = TaskPoint {
        p: q.p,
        v: Vector2::zeros(),
        a: Vector2::zeros(),
    };
    let z = Matrix2::zeros();
    let out = impedance(&rig, q.assembly(), z, z, 1.0)
        .with_compensation(Compensation::Dynamics)
        .step(&m, &des, Vector2::zeros())
        .unwrap();
    assert_eq!(out.torque, Vector2::zeros(), "{out:?}");
    assert!(out.saturated == [true, true] && out.degraded, "{out:?}");
}

/// The joint-space form runs the task-space law on the desired point of P the test derives
/// itself: `p_d` its own FK of θ_d, `ṗ_d = J θ̇_d`, and `p̈_d` the second difference of its
/// own FK along `θ_d + θ̇_d t + θ̈_d t²/2` (so `J θ̈_d + J̇ θ̇_d`), with the full compensation
/// (the only mode that uses `p̈_d`).
#[test]
fn joint_space_form_maps_the_desired_point_by_the_kinematics() {
    use fivebar_core::{Controller, JointPoint};
    let mut w = Worst::new(
        "joint-space impedance vs task law on own p_d, v_d, a_d",
        1e-5,
    );
    each_case(0x1ABA, cases() / 8, true, |rng, rig, name| {
        let q = sample_config(rng, rig, MIN_MEASURE);
        let asm = q.assembly();
        let (k, d) = (spd(rng, 0.0, 3000.0), spd(rng, 0.0, 30.0));
        let jd = JointPoint {
            theta: q.theta_a + rng.vec2(-0.01, 0.01),
            omega: rng.vec2(-3.0, 3.0),
            alpha: rng.vec2(-20.0, 20.0),
        };
        let Some(pd) = pose(rig, jd.theta, asm) else {
            return;
        };
        let h = 1e-4;
        let pt = |t: f64| {
            let th = jd.theta + jd.omega * t + jd.alpha * (0.5 * t * t);
            pose(rig, th, asm).unwrap().p
        };
        let a = ((pt(h) + pt(-h)) * 16.0 - pt(2.0 * h) - pt(-2.0 * h) - pt(0.0) * 30.0)
            / (12.0 * h * h);
        let task = TaskPoint {
            p: pd.p,
            v: fd_jacobian(rig, jd.theta, asm, 1e-5) * jd.omega,
            a,
        };
        let m = JointState {
            theta: q.theta_a,
            omega: rng.vec2(-3.0, 3.0),
        };
        let mut law = impedance(rig, asm, k, d, NO_LIMIT).with_compensation(Compensation::Dynamics);
        let joint = Controller::step(&mut law, &m, &jd).unwrap();
        let direct = TaskController::step(&mut law, &m, &task, Vector2::zeros()).unwrap();
        w.record(rel(&joint.torque, &direct.torque), || {
            format!("{name} {q:?}")
        });
    });
    w.finish();
}

/// On wild finite input (up to 1e300, at and near every singularity, angles that do not
/// assemble) the output is finite and within the limit in every compensation mode; NaN and
/// infinities are refused with [`Error::NonFinite`].
#[test]
fn output_is_finite_and_saturated_on_wild_input() {
    let mut rng = Rng::new(0x1AB5);
    let mut counts = [0usize; 3];
    for (_, rig) in common::rigs() {
        for _ in 0..cases() {
            let theta = match rng.below(6) {
                0 => sample_config(&mut rng, &rig, MIN_MEASURE).theta_a,
                1 => sample_near(&mut rng, &rig, SingularityKind::TypeII, 0.0, 0.05).theta_a,
                2 => sample_near(&mut rng, &rig, SingularityKind::TypeIRight, 0.0, 0.02).theta_a,
                3 => sample_near(&mut rng, &rig, SingularityKind::TypeILeft, 0.0, 0.02).theta_a,
                4 => rng.vec2(-PI, PI),
                _ => wild2(&mut rng, PI),
            };
            let m = JointState {
                theta,
                omega: wild2(&mut rng, 10.0),
            };
            let des = TaskPoint {
                p: wild2(&mut rng, 0.3),
                v: wild2(&mut rng, 1.0),
                a: wild2(&mut rng, 10.0),
            };
            let f = wild2(&mut rng, 10.0);
            let comp = [
                Compensation::None,
                Compensation::GravityFriction,
                Compensation::Dynamics,
            ][rng.below(3)];
            let limit = rng.log_uniform(0.01, 10.0);
            let mut c = impedance(
                &rig,
                rng.assembly(),
                spd(&mut rng, 0.0, 1e4),
                spd(&mut rng, 0.0, 100.0),
                limit,
            )
            .with_compensation(comp);
            let out = c.step(&m, &des, f).unwrap();
            check_output(&out, Vector2::repeat(limit));
            counts[0] += 1;
            counts[1] += usize::from(out.saturated.iter().any(|&s| s));
            counts[2] += usize::from(out.degraded);

            // One input made non-finite: refused.
            let bad = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY][rng.below(3)];
            let mut inputs = (m, des, f);
            match rng.below(6) {
                0 => inputs.0.theta[rng.below(2)] = bad,
                1 => inputs.0.omega[rng.below(2)] = bad,
                2 => inputs.1.p[rng.below(2)] = bad,
                3 => inputs.1.v[rng.below(2)] = bad,
                4 => inputs.1.a[rng.below(2)] = bad,
                _ => inputs.2[rng.below(2)] = bad,
            }
            let r = c.step(&inputs.0, &inputs.1, inputs.2);
            assert!(matches!(r, Err(Error::NonFinite { .. })), "{r:?}");
        }
    }
    eprintln!(
        "steps {}, saturated {}, degraded {}",
        counts[0], counts[1], counts[2]
    );
    assert!(
        counts[1] > counts[0] / 10 && counts[2] > counts[0] / 20,
        "{counts:?}"
    );
}

/// Gains and settings are validated: asymmetric, indefinite or non-finite matrices,
/// negative diagonals, bad limits and guards are refused with a typed error.
#[test]
fn bad_settings_are_refused() {
    let rig = FiveBar::<f64>::default_rig();
    let asm = Assembly::Negative;
    let ok = Matrix2::new(100.0, 10.0, 10.0, 50.0);
    let lim = Vector2::repeat(1.0);
    let bad_k = [
        Matrix2::new(100.0, 10.0, 11.0, 50.0),
        Matrix2::new(100.0, 80.0, 80.0, 50.0),
        Matrix2::new(-1.0, 0.0, 0.0, 50.0),
        Matrix2::new(f64::NAN, 0.0, 0.0, 50.0),
    ];
    for k in bad_k {
        let r = Impedance::with_matrices(rig, asm, k, ok, lim);
        assert!(
            matches!(
                r,
                Err(Error::InvalidParameter {
                    name: "stiffness",
                    ..
                }) | Err(Error::NonFinite { what: "stiffness" })
            ),
            "{k:?}: {r:?}"
        );
        let r = Impedance::with_matrices(rig, asm, ok, k, lim);
        assert!(r.is_err(), "damping {k:?}");
    }
    // Positive semi-definite (rank one: stiff along one direction only) is fine.
    let v = Vector2::new(0.6, 0.8);
    assert!(Impedance::with_matrices(rig, asm, v * v.transpose() * 500.0, ok, lim).is_ok());
    let r = Impedance::new(rig, asm, Vector2::new(100.0, -1.0), Vector2::zeros(), lim);
    assert!(matches!(r, Err(Error::InvalidParameter { .. })), "{r:?}");
    for l in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let r = Impedance::with_matrices(rig, asm, ok, ok, Vector2::new(1.0, l));
        assert!(
            matches!(
                r,
                Err(Error::InvalidParameter {
                    name: "torque_limit",
                    ..
                })
            ),
            "{r:?}"
        );
    }
    let c = Impedance::with_matrices(rig, asm, ok, ok, lim).unwrap();
    for g in [0.0, -0.1, 0.5, f64::NAN] {
        assert!(matches!(
            c.with_guard(g),
            Err(Error::InvalidParameter { name: "guard", .. })
        ));
    }
    for g in [1e-3, 0.1, 0.49] {
        assert_eq!(c.with_guard(g).unwrap().guard(), g);
    }
    let mut c = c;
    assert!(c.set_stiffness(bad_k[1]).is_err());
    assert_eq!(*c.stiffness(), ok, "a refused setting leaves the old one");
    assert!(c.set_damping(bad_k[1]).is_err());
    assert_eq!(*c.damping(), ok, "a refused setting leaves the old one");
    let d2 = Matrix2::new(20.0, 1.0, 1.0, 10.0);
    c.set_damping(d2).unwrap();
    assert_eq!(*c.damping(), d2);
    c.set_stiffness(d2 * 10.0).unwrap();
    assert_eq!(*c.stiffness(), d2 * 10.0);
}

/// The symmetry and definiteness checks are relative to the largest entry (1e-6 of it, the
/// round-off of a rotated diagonal): the same absolute asymmetry or negative eigenvalue is
/// round-off on a stiff matrix and an error on a soft one; the refusal reports the smallest
/// eigenvalue itself.
#[test]
fn matrix_checks_are_relative_to_the_largest_entry() {
    let rig = FiveBar::<f64>::default_rig();
    let asm = Assembly::Negative;
    let ok = Matrix2::new(100.0, 10.0, 10.0, 50.0);
    let lim = Vector2::repeat(1.0);
    let with_k = |k: Matrix2<f64>| Impedance::with_matrices(rig, asm, k, ok, lim);
    // Asymmetry 1e-3 on entries of 1e4 (relative 1e-7): accepted, made symmetric.
    let c = with_k(Matrix2::new(1e4, 1e-3, 0.0, 5e3)).unwrap();
    assert_eq!(*c.stiffness(), Matrix2::new(1e4, 5e-4, 5e-4, 5e3));
    // Asymmetry 1e-8 on entries of 1e-3 (relative 1e-5): refused.
    let r = with_k(Matrix2::new(1e-3, 1e-8, 0.0, 1e-3));
    assert!(
        matches!(
            r,
            Err(Error::InvalidParameter {
                name: "stiffness",
                ..
            })
        ),
        "{r:?}"
    );
    // An eigenvalue of -1e-3 beside 1e4 (relative -1e-7): round-off, accepted.
    assert!(with_k(Matrix2::new(1e4, 0.0, 0.0, -1e-3)).is_ok());
    // Semi-definite at any scale, even with subnormal entries, where the tolerance
    // underflows to zero and the zero eigenvalue meets it exactly.
    for scale in [1e-300, 1e-320, 1.0, 1e300] {
        assert!(
            with_k(Matrix2::new(scale, 0.0, 0.0, 0.0)).is_ok(),
            "{scale}"
        );
    }
    // -0.1 beside 1e4 (relative -1e-5), and [[3, 4], [4, -3]] (eigenvalues ±5): refused,
    // with the smallest eigenvalue as the value.
    for (k, low) in [
        (Matrix2::new(1e4, 0.0, 0.0, -0.1), -0.1),
        (Matrix2::new(3.0, 4.0, 4.0, -3.0), -5.0),
    ] {
        match with_k(k) {
            Err(Error::InvalidParameter {
                name: "stiffness",
                value,
                ..
            }) => assert!((value - low).abs() < 1e-14 * k.amax(), "{k:?}: {value}"),
            other => panic!("{k:?}: {other:?}"),
        }
    }
}

/// f32 and f64 agree on the same rig and inputs, clear of singularities.
#[test]
fn f32_matches_f64() {
    let mut w = Worst::new("impedance f32 vs f64 (relative)", 1e-3);
    let mut rng = Rng::new(0x1AB6);
    for (name, rig) in common::rigs() {
        let p32 = params_f32(rig.params());
        let rig64 = FiveBar::new(params_f64(&p32)).unwrap();
        let rig32 = FiveBar::new(p32).unwrap();
        for _ in 0..cases() / 4 {
            let q = sample_config(&mut rng, &rig64, 2.0 * MIN_MEASURE);
            let (m, des, f) = scene(&mut rng, &q);
            let (k, d) = (spd(&mut rng, 0.0, 3000.0), spd(&mut rng, 0.0, 30.0));
            let comp = [
                Compensation::None,
                Compensation::GravityFriction,
                Compensation::Dynamics,
            ][rng.below(3)];
            let a = impedance(&rig64, q.assembly(), k, d, NO_LIMIT)
                .with_compensation(comp)
                .step(&m, &des, f)
                .unwrap()
                .torque;
            let c = |v: Vector2<f64>| v.cast::<f32>();
            let b = Impedance::with_matrices(
                rig32,
                q.assembly(),
                k.cast::<f32>(),
                d.cast::<f32>(),
                Vector2::repeat(1e12f32),
            )
            .unwrap()
            .with_compensation(comp)
            .step(
                &JointState {
                    theta: c(m.theta),
                    omega: c(m.omega),
                },
                &TaskPoint {
                    p: c(des.p),
                    v: c(des.v),
                    a: c(des.a),
                },
                c(f),
            )
            .unwrap()
            .torque
            .cast::<f64>();
            // Relative to the size of the terms (K e alone reaches tens of N).
            let scale = a.amax().max(1.0);
            w.record((a - b).amax() / scale, || format!("{name} {comp:?} {q:?}"));
        }
    }
    w.finish();
}

/// The force estimate inverts the forced dynamics: with a known external force F the
/// accelerations are `FD(τ + Jᵀ F)` (J from the test's own finite differences, so that the
/// sign convention is checked too); fed back with τ they give F again.
#[test]
fn estimated_force_recovers_a_known_external_force() {
    let mut w = Worst::new("estimate_force vs applied force", 1e-7);
    each_case(0x1AB7, cases() / 4, true, |rng, rig, name| {
        let q = sample_config(rng, rig, MIN_MEASURE);
        let omega = rng.vec2(-5.0, 5.0);
        let tau = rng.vec2(-1.0, 1.0);
        let f = rng.vec2(-10.0, 10.0);
        let j = fd_jacobian(rig, q.theta_a, q.assembly(), 1e-5);
        let alpha = rig
            .forward_dynamics(&q, omega, tau + j.transpose() * f)
            .unwrap();
        let est = rig.estimate_force(&q, omega, alpha, tau).unwrap();
        w.record((est - f).amax() / f.amax(), || format!("{name} {q:?}"));
    });
    w.finish();
}

/// The estimate refuses what it cannot see: type I below the margin (J⁻ᵀ unbounded), type
/// II below the margin, and non-finite input.
#[test]
fn estimated_force_refuses_singular_and_non_finite_input() {
    let mut rng = Rng::new(0x1AB8);
    for (_, rig) in common::rigs() {
        let margin = 1e-3;
        let rig = rig.with_margin(margin).unwrap();
        for kind in [
            SingularityKind::TypeIRight,
            SingularityKind::TypeILeft,
            SingularityKind::TypeII,
        ] {
            for _ in 0..20 {
                let q = sample_near(&mut rng, &rig, kind, 0.0, margin);
                let r =
                    rig.estimate_force(&q, Vector2::zeros(), Vector2::zeros(), Vector2::zeros());
                assert!(
                    matches!(r, Err(Error::Singular { kind: k, .. }) if k == kind
                        || q.singularity().min().1 < margin),
                    "{kind:?}: {r:?}"
                );
            }
        }
        let q = sample_config(&mut rng, &rig, MIN_MEASURE);
        let z = Vector2::zeros();
        let nan = Vector2::new(f64::NAN, 0.0);
        for (a, b, c) in [(nan, z, z), (z, nan, z), (z, z, nan)] {
            let r = rig.estimate_force(&q, a, b, c);
            assert!(matches!(r, Err(Error::NonFinite { .. })), "{r:?}");
        }
    }
}

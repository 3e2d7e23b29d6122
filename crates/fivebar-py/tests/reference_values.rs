//! Reference values from the Rust core for the Python tests (`test_reference.py`): the same
//! cases through both must give the same numbers.
//!
//! The cases and their results are computed afresh on every run and written as JSON for
//! the Python side to read (`FIVEBAR_REFERENCE_OUT`), so both always run the same code.

use std::path::PathBuf;

use fivebar_core::nalgebra::Vector2;
use fivebar_core::{
    Assembly, Circle, ComputedTorque, Controller, Encoder, Error, FiveBar, JointPoint, JointState,
    JointTrajectory, Link, Params, Pd, PointToPoint, TaskTrajectory, TrackingObserver, WorkingMode,
};
use serde_json::{Value, json};

/// A small deterministic generator (xorshift64*), so the cases need no dependency.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let x = self.0.wrapping_mul(0x2545_f491_4f6c_dd1d);
        (x >> 11) as f64 / (1u64 << 53) as f64
    }

    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }

    fn pair(&mut self, lo: f64, hi: f64) -> Vector2<f64> {
        Vector2::new(self.range(lo, hi), self.range(lo, hi))
    }
}

/// The Python exception class a core error becomes.
fn err_name(e: &Error) -> &'static str {
    match e {
        Error::NonFinite { .. } => "NonFiniteError",
        Error::InvalidParameter { .. } => "InvalidParameterError",
        Error::ImpossibleGeometry => "ImpossibleGeometryError",
        Error::Unreachable => "UnreachableError",
        Error::Singular { .. } => "SingularError",
        Error::PathRefused { .. } => "PathRefusedError",
        _ => "FiveBarError",
    }
}

fn v2(v: &Vector2<f64>) -> Value {
    json!([v.x, v.y])
}

fn m2(m: &fivebar_core::nalgebra::Matrix2<f64>) -> Value {
    json!([[m.m11, m.m12], [m.m21, m.m22]])
}

fn result<T>(r: Result<T, Error>, f: impl FnOnce(T) -> Value) -> Value {
    match r {
        Ok(x) => f(x),
        Err(e) => json!({"error": err_name(&e)}),
    }
}

/// The Python constructor's keyword arguments for `p`.
fn kwargs(p: &Params<f64>) -> Value {
    let l = |f: fn(&Link<f64>) -> f64| -> Value { p.links.iter().map(f).collect() };
    json!({
        "l1": p.l1, "l2": p.l2, "l3": p.l3, "l4": p.l4, "d": p.d,
        "m": l(|k| k.mass), "c": l(|k| k.com), "J": l(|k| k.inertia),
        "rotor": v2(&p.rotor), "payload": p.payload, "gravity": v2(&p.gravity),
        "viscous": v2(&p.viscous), "coulomb": v2(&p.coulomb), "margin": p.margin,
    })
}

fn asymmetric() -> Params<f64> {
    Params {
        l1: 0.18,
        l2: 0.27,
        l3: 0.22,
        l4: 0.24,
        d: 0.10,
        links: [
            Link {
                mass: 0.35,
                com: 0.08,
                inertia: 1.1e-3,
            },
            Link {
                mass: 0.15,
                com: 0.14,
                inertia: 0.9e-3,
            },
            Link {
                mass: 0.25,
                com: -0.02,
                inertia: 1.3e-3,
            },
            Link {
                mass: 0.22,
                com: 0.10,
                inertia: 1.0e-3,
            },
        ],
        rotor: Vector2::new(2e-4, 1e-4),
        payload: 0.1,
        payload_chain: Default::default(),
        gravity: Vector2::new(0.3, -9.81),
        viscous: Vector2::new(0.01, 0.02),
        coulomb: Vector2::new(0.005, 0.003),
        margin: 1e-6,
    }
}

fn rig_cases(fb: &FiveBar<f64>, rng: &mut Rng, n: usize) -> Vec<Value> {
    let mut points: Vec<(Vector2<f64>, WorkingMode)> = (0..n)
        .map(|k| {
            (
                Vector2::new(rng.range(-0.3, 0.3), rng.range(-0.1, 0.45)),
                WorkingMode::ALL[k % 4],
            )
        })
        .collect();
    let p = fb.params();
    // Edge cases: P on the reach boundary of the right chain (type I, J^-1 refused).
    let a = fb.a();
    let dir = Vector2::new(-0.3, 1.0).normalize();
    points.push((a + dir * (p.l1 + p.l2), WorkingMode::OUTWARD));
    points.push((a + dir * (p.l1 + p.l2) * 1.0001, WorkingMode::OUTWARD));
    let mut out = Vec::new();
    for (pt, mode) in points {
        let dtheta = rng.pair(-3.0, 3.0);
        let ddtheta = rng.pair(-20.0, 20.0);
        let tau = rng.pair(-1.0, 1.0);
        let mut case = json!({
            "p": v2(&pt),
            "mode": [mode.right.as_i8(), mode.left.as_i8()],
            "dtheta": v2(&dtheta), "ddtheta": v2(&ddtheta), "tau": v2(&tau),
            "reachable": fb.inverse_kinematics(pt, mode).is_ok(),
        });
        match fb.ik_configuration(pt, mode) {
            Err(e) => case["ik_error"] = json!(err_name(&e)),
            Ok(q) => {
                let s = q.singularity();
                case["theta_a"] = v2(&q.theta_a());
                case["assembly"] = json!(q.assembly().sign().as_i8());
                case["singularity_at"] = json!([s.type1_right, s.type1_left, s.type2]);
                fk_case(
                    fb,
                    q.theta_a(),
                    q.assembly(),
                    dtheta,
                    ddtheta,
                    tau,
                    &mut case,
                );
            }
        }
        out.push(case);
    }
    out
}

/// Everything that starts from active angles, in one assembly mode.
fn fk_case(
    fb: &FiveBar<f64>,
    theta: Vector2<f64>,
    asm: Assembly,
    dtheta: Vector2<f64>,
    ddtheta: Vector2<f64>,
    tau: Vector2<f64>,
    case: &mut Value,
) {
    let q = match fb.forward_kinematics(theta, asm) {
        Ok(q) => q,
        Err(e) => {
            case["fk_error"] = json!(err_name(&e));
            return;
        }
    };
    let s = q.singularity();
    let wm = q.working_mode();
    case["fk_p"] = v2(&q.p);
    case["fk_theta_p"] = v2(&q.theta_p());
    case["singularity"] = json!([s.type1_right, s.type1_left, s.type2]);
    case["working_mode"] = json!([wm.right.as_i8(), wm.left.as_i8()]);
    case["jacobian"] = result(fb.jacobian(&q), |m| m2(&m));
    case["inverse_jacobian"] = result(fb.inverse_jacobian(&q), |m| m2(&m));
    case["passive_jacobian"] = result(fb.passive_jacobian(&q), |m| m2(&m));
    case["w_matrix"] = result(fb.w_matrix(&q), |w| {
        json!([
            [w.m11, w.m12],
            [w.m21, w.m22],
            [w.m31, w.m32],
            [w.m41, w.m42]
        ])
    });
    case["w_bias"] = result(fb.w_bias(&q, dtheta), |b| json!([b.x, b.y, b.z, b.w]));
    case["jacobian_bias"] = result(fb.jacobian_bias(&q, dtheta), |b| v2(&b));
    case["inverse_dynamics"] = result(fb.inverse_dynamics(&q, dtheta, ddtheta), |t| v2(&t));
    case["forward_dynamics"] = result(fb.forward_dynamics(&q, dtheta, tau), |a| v2(&a));
    case["reduced_model"] = result(
        fb.reduced_model(&q, dtheta),
        |r| json!({"ma": m2(&r.ma), "ha": v2(&r.ha)}),
    );
    case["friction"] = v2(&fb.friction(&dtheta));
}

/// Configurations at or near a type II singularity of a symmetric rig: θ3 = π - θ1 with
/// |B - D| = l2 + l4 (links 2 and 4 aligned), and slightly off it.
fn type2_cases(fb: &FiveBar<f64>) -> Vec<Value> {
    let p = fb.params();
    let cos_t = (p.l2 + p.l4 - p.d) / (2.0 * p.l1);
    let t = cos_t.acos();
    [0.0, 1e-9, 1e-4, 1e-2]
        .iter()
        .map(|&off| {
            let theta = Vector2::new(t + off, std::f64::consts::PI - t - off);
            let mut case = json!({"theta_a": v2(&theta), "assembly": -1,
                "dtheta": [0.5, -0.5], "ddtheta": [1.0, 2.0], "tau": [0.1, -0.1]});
            fk_case(
                fb,
                theta,
                Assembly::Negative,
                Vector2::new(0.5, -0.5),
                Vector2::new(1.0, 2.0),
                Vector2::new(0.1, -0.1),
                &mut case,
            );
            case
        })
        .collect()
}

fn trajectories(fb: &FiveBar<f64>) -> Value {
    let times: Vec<f64> = (0..=30).map(|k| f64::from(k) * 0.1).collect();
    let circle = Circle::paper(3.0);
    let line = PointToPoint {
        start: Vector2::new(-0.05, 0.22),
        end: Vector2::new(0.05, 0.28),
        duration: 1.0,
    };
    let mut out = Vec::new();
    for (name, path) in [("circle", Ok(circle)), ("line", Err(line))] {
        let (task, joint): (Vec<Value>, Vec<Value>) = match path {
            Ok(c) => {
                let jt = JointTrajectory::new(*fb, c, WorkingMode::OUTWARD, 0.05, 1e-3);
                sample_all(&c, jt.ok().as_ref(), &times)
            }
            Err(l) => {
                let jt = JointTrajectory::new(*fb, l, WorkingMode::OUTWARD, 0.05, 1e-3);
                sample_all(&l, jt.ok().as_ref(), &times)
            }
        };
        out.push(json!({"name": name, "t": times, "task": task, "joint": joint}));
    }
    // A path that leaves the workspace: refused up front.
    let far = PointToPoint {
        start: Vector2::new(0.0, 0.25),
        end: Vector2::new(0.0, 0.6),
        duration: 1.0,
    };
    let refused = match JointTrajectory::new(*fb, far, WorkingMode::OUTWARD, 0.05, 1e-3) {
        Err(Error::PathRefused { time, .. }) => json!({"error": "PathRefusedError", "time": time}),
        Err(e) => json!({"error": err_name(&e)}),
        Ok(_) => json!({}),
    };
    json!({"paths": out, "refused": refused})
}

fn sample_all<Tr: TaskTrajectory<f64>>(
    path: &Tr,
    jt: Option<&JointTrajectory<f64, Tr>>,
    times: &[f64],
) -> (Vec<Value>, Vec<Value>) {
    times
        .iter()
        .map(|&t| {
            let x = path.sample(t);
            let task = json!([v2(&x.p), v2(&x.v), v2(&x.a)]);
            let joint = match jt.map(|j| j.sample(t)) {
                Some(Ok(j)) => json!([v2(&j.theta), v2(&j.omega), v2(&j.alpha)]),
                Some(Err(e)) => json!({"error": err_name(&e)}),
                None => json!({"error": "refused"}),
            };
            (task, joint)
        })
        .unzip()
}

fn controllers(fb: &FiveBar<f64>, rng: &mut Rng) -> Value {
    let mut pd = Pd::with_gains(
        Vector2::new(300.0, 250.0),
        Vector2::new(3.0, 2.5),
        Vector2::new(5.0, 5.0),
        Vector2::new(1.0, 0.8),
        0.0025,
    )
    .expect("valid PD gains");
    let mut ct = ComputedTorque::new(*fb, Assembly::Negative, 50.0, 1.0, 1.0)
        .expect("valid computed-torque gains");
    let path = JointTrajectory::new(*fb, Circle::paper(2.0), WorkingMode::OUTWARD, 0.05, 1e-3)
        .expect("the paper's circle is accepted");
    let mut steps = Vec::new();
    for k in 0..40 {
        let d = path
            .sample(f64::from(k) * 0.05)
            .expect("sampled on an accepted path");
        // Measured state: the desired one with errors, small and sometimes large.
        let scale = if k % 7 == 0 { 0.3 } else { 0.003 };
        let theta = d.theta + rng.pair(-scale, scale);
        let omega = d.omega + rng.pair(-0.5, 0.5);
        let m = JointState { theta, omega };
        let desired = JointPoint { ..d };
        let out = |o: fivebar_core::ControlOutput<f64>| {
            json!({"torque": v2(&o.torque), "demanded": v2(&o.demanded),
                   "saturated": o.saturated, "degraded": o.degraded})
        };
        steps.push(json!({
            "theta": v2(&theta), "omega": v2(&omega),
            "theta_d": v2(&d.theta), "omega_d": v2(&d.omega), "alpha_d": v2(&d.alpha),
            "pd": result(pd.step(&m, &desired), out),
            "ct": result(ct.step(&m, &desired), out),
        }));
    }
    json!({
        "pd": {"kp": [300.0, 250.0], "kd": [3.0, 2.5], "ki": [5.0, 5.0], "limit": [1.0, 0.8],
               "dt": 0.0025},
        "ct": {"natural_frequency": 50.0, "damping": 1.0, "limit": 1.0},
        "steps": steps,
    })
}

fn sensors(rng: &mut Rng) -> Value {
    let enc = Encoder::default();
    let angles: Vec<f64> = (0..20).map(|_| rng.range(-20.0, 20.0)).collect();
    let counts: Vec<i64> = angles
        .iter()
        .map(|a| enc.counts(*a).expect("finite angle"))
        .collect();
    let back: Vec<f64> = counts.iter().map(|c| enc.angle::<f64>(*c)).collect();
    let mut obs = TrackingObserver::new(0.0025, 50.0).expect("valid observer");
    let mut updates = Vec::new();
    for k in 0..30 {
        let t = f64::from(k) * 0.0025;
        let theta = Vector2::new((3.0 * t).sin(), 0.5 * t * t);
        let s = obs.update(theta).expect("finite angles");
        updates.push(json!({"theta": v2(&theta), "out_theta": v2(&s.theta),
                            "out_omega": v2(&s.omega)}));
    }
    let wraps: Vec<f64> = (0..20).map(|_| rng.range(-30.0, 30.0)).collect();
    let wrapped: Vec<f64> = wraps.iter().map(|a| fivebar_core::wrap_angle(*a)).collect();
    json!({
        "encoder": {"angles": angles, "counts": counts, "back": back},
        "observer": updates,
        "wrap": {"angles": wraps, "wrapped": wrapped},
    })
}

fn reference() -> Value {
    let mut rng = Rng(0x5eed_f00d_ba25_0001_u64);
    let mut rigs = Vec::new();
    for (name, params) in [
        ("default", Params::default_rig()),
        ("asymmetric", asymmetric()),
    ] {
        let fb = FiveBar::new(params).expect("valid rig");
        let mut cases = rig_cases(&fb, &mut rng, 80);
        if name == "default" {
            cases.extend(type2_cases(&fb));
        }
        rigs.push(json!({"name": name, "params": kwargs(&params), "cases": cases}));
    }
    let default = FiveBar::default_rig();
    json!({
        "rigs": rigs,
        "trajectories": trajectories(&default),
        "controllers": controllers(&default, &mut rng),
        "sensors": sensors(&mut rng),
    })
}

/// Writes the cases to `$FIVEBAR_REFERENCE_OUT` (the Python suite sets it and reads the
/// file back), or to the test's scratch directory.
#[test]
fn reference_values_are_written() {
    let path = std::env::var_os("FIVEBAR_REFERENCE_OUT")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("reference.json"));
    let now = reference();
    let rigs = now["rigs"].as_array().expect("rigs");
    assert_eq!(rigs.len(), 2);
    for rig in rigs {
        let cases = rig["cases"].as_array().expect("cases");
        // Both successes and refusals must be covered, or the comparison proves little.
        assert!(cases.iter().any(|c| c.to_string().contains("\"error\"")));
        assert!(cases.len() >= 80);
    }
    let text = serde_json::to_string(&now).expect("serializable");
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).expect("output dir");
    }
    std::fs::write(&path, text + "\n").expect("write reference.json");
}

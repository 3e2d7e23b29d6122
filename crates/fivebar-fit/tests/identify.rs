//! Identification of the base parameters: exact states recover them to round-off; a
//! simulated 400 Hz run (zero-order-hold torques, RK4 of the core's forward dynamics,
//! 32,000-count encoders) recovers them within 2 % and predicts the torques of another
//! motion; bad input gives each error. (The simulated run takes ~25 s in a debug build:
//! run this file with `--release`.)

#[path = "../../fivebar-core/tests/common/mod.rs"]
mod common;

use std::f64::consts::PI;

use common::{Rng, random_params};
use fivebar_core::nalgebra::Vector2;
use fivebar_core::{Assembly, Error, FiveBar, Params};
use fivebar_fit::{IdentifyError, IdentifyOptions, identify, identify_states, identify_with};

/// A smooth multi-sine joint motion about a centre: `θ = θ0 + Σ a_i sin(2π f_i t + p_i)` per
/// joint, with its exact rate and acceleration.
#[derive(Clone)]
struct MultiSine {
    centre: Vector2<f64>,
    /// Per joint: (amplitude rad, frequency Hz, phase rad).
    terms: [Vec<(f64, f64, f64)>; 2],
}

impl MultiSine {
    fn random(rng: &mut Rng, centre: Vector2<f64>, amplitude: f64) -> Self {
        let joint = |rng: &mut Rng| {
            let n = 5;
            (0..n)
                .map(|_| {
                    (
                        amplitude / n as f64 * rng.uniform(0.5, 1.0),
                        rng.uniform(0.1, 1.6),
                        rng.uniform(0.0, 2.0 * PI),
                    )
                })
                .collect::<Vec<_>>()
        };
        Self {
            centre,
            terms: [joint(rng), joint(rng)],
        }
    }

    fn at(&self, t: f64) -> (Vector2<f64>, Vector2<f64>, Vector2<f64>) {
        let mut out = [[0.0; 3]; 2];
        for (j, terms) in self.terms.iter().enumerate() {
            for &(a, f, p) in terms {
                let w = 2.0 * PI * f;
                let (s, c) = (w * t + p).sin_cos();
                out[j][0] += a * s;
                out[j][1] += a * w * c;
                out[j][2] -= a * w * w * s;
            }
        }
        (
            self.centre + Vector2::new(out[0][0], out[1][0]),
            Vector2::new(out[0][1], out[1][1]),
            Vector2::new(out[0][2], out[1][2]),
        )
    }

    /// Whether the motion stays assembled and clear of every singularity by `min` over
    /// `[0, duration]`.
    fn clear(&self, rig: &FiveBar<f64>, asm: Assembly, duration: f64, min: f64) -> bool {
        (0..=(duration * 200.0) as usize).all(|i| {
            let (th, _, _) = self.at(i as f64 / 200.0);
            rig.forward_kinematics(th, asm)
                .is_ok_and(|q| q.singularity().min().1 >= min)
        })
    }
}

/// A random rig (gravity and friction on) and an exciting motion clear of singularities.
fn rig_and_motion(rng: &mut Rng, duration: f64) -> (FiveBar<f64>, Assembly, MultiSine) {
    loop {
        let mut p: Params<f64> = random_params(rng);
        // Gravity strong enough to show the first moments; friction as a rig has it.
        p.gravity = Vector2::new(rng.uniform(-2.0, 2.0), -9.81);
        p.viscous = Vector2::new(rng.uniform(0.005, 0.05), rng.uniform(0.005, 0.05));
        p.coulomb = Vector2::new(rng.uniform(0.005, 0.02), rng.uniform(0.005, 0.02));
        let rig = FiveBar::new(p).unwrap();
        for _ in 0..50 {
            let q = common::sample_config(rng, &rig, 0.3);
            let motion = MultiSine::random(rng, q.theta_a(), 0.6);
            if motion.clear(&rig, q.assembly(), duration, 0.15) {
                return (rig, q.assembly(), motion);
            }
        }
    }
}

fn rows(v: &[Vector2<f64>]) -> Vec<[f64; 2]> {
    v.iter().map(|x| [x.x, x.y]).collect()
}

/// Relative error of each base parameter.
fn relative_errors(got: &[f64], want: &[f64]) -> Vec<f64> {
    got.iter()
        .zip(want)
        .map(|(g, w)| (g - w).abs() / w.abs())
        .collect()
}

/// From exact states and torques, every base parameter is recovered to round-off, with and
/// without gravity and friction.
#[test]
fn exact_states_recover_the_base_parameters() {
    let mut rng = Rng::new(81);
    let mut worst: f64 = 0.0;
    for case in 0..8 {
        let (rig, asm, motion) = rig_and_motion(&mut rng, 4.0);
        let friction = case % 2 == 0;
        let rig = if case % 4 >= 2 {
            FiveBar::new(Params {
                gravity: Vector2::zeros(),
                ..*rig.params()
            })
            .unwrap()
        } else {
            rig
        };
        let (mut th, mut om, mut al, mut tau) = (vec![], vec![], vec![], vec![]);
        for i in 0..400 {
            let (t, w, a) = motion.at(i as f64 * 0.01);
            let q = rig.forward_kinematics(t, asm).unwrap();
            th.push(t);
            om.push(w);
            al.push(a);
            tau.push(rig.inverse_dynamics(&q, w, a).unwrap());
        }
        let id = identify_states(
            &rows(&th),
            &rows(&om),
            &rows(&al),
            &rows(&tau),
            &rig,
            asm,
            friction,
        )
        .unwrap();
        let set = rig.base_set(friction);
        assert_eq!(id.base_names, set.names());
        let want = rig.base_parameters(set);
        let err = relative_errors(&id.base_parameters, &want.as_slice()[..set.k()]);
        let e = err.iter().copied().fold(0.0, f64::max);
        assert!(
            e < 1e-9,
            "case {case}: relative errors {err:?} ({:?})",
            id.base_names
        );
        assert!(id.relative_residual < 1e-12, "{}", id.relative_residual);
        assert_eq!(id.samples_used, 400);
        let model = id.model.expect("exact parameters map back");
        let q = rig.forward_kinematics(th[7], asm).unwrap();
        let (t0, t1) = (
            rig.inverse_dynamics(&q, om[7], al[7]).unwrap(),
            model.inverse_dynamics(&q, om[7], al[7]).unwrap(),
        );
        assert!((t0 - t1).amax() < 1e-9 * t0.amax().max(1e-3));
        worst = worst.max(e);
    }
    eprintln!("[property] exact states: 8 rigs, worst relative base parameter error {worst:.3e}");
}

/// A logged run: `t`, quantized angles at the control instants, torques held between them.
struct Run {
    t: Vec<f64>,
    theta: Vec<[f64; 2]>,
    tau: Vec<[f64; 2]>,
}

/// Simulates a 400 Hz run: inverse-dynamics feedforward of the motion plus PD on the
/// quantized angles, each torque held for one period while RK4 (10 substeps) integrates the
/// rig's forward dynamics.
fn simulate(rig: &FiveBar<f64>, asm: Assembly, motion: &MultiSine, duration: f64) -> Run {
    let h = 1.0 / 400.0;
    let sub = 10;
    let count = 2.0 * PI / 32_000.0;
    let quantize = |x: Vector2<f64>| x.map(|v| (v / count).round() * count);
    let (kp, kd) = (5.0, 0.15);
    let (mut th, mut om, _) = motion.at(0.0);
    let mut prev = quantize(th);
    let n = (duration / h).round() as usize;
    let mut run = Run {
        t: Vec::with_capacity(n),
        theta: Vec::with_capacity(n),
        tau: Vec::with_capacity(n),
    };
    let acc = |th: Vector2<f64>, om: Vector2<f64>, tau: Vector2<f64>| {
        let q = rig.forward_kinematics(th, asm).unwrap();
        rig.forward_dynamics(&q, om, tau).unwrap()
    };
    for k in 0..n {
        let t = k as f64 * h;
        let meas = quantize(th);
        let (td, wd, ad) = motion.at(t);
        let qd = rig.forward_kinematics(td, asm).unwrap();
        let ff = rig.inverse_dynamics(&qd, wd, ad).unwrap();
        let rate = (meas - prev) / h;
        prev = meas;
        let tau = ff + (td - meas) * kp + (wd - rate) * kd;
        run.t.push(t);
        run.theta.push([meas.x, meas.y]);
        run.tau.push([tau.x, tau.y]);
        let dt = h / sub as f64;
        for _ in 0..sub {
            let k1 = (om, acc(th, om, tau));
            let k2 = (
                om + k1.1 * (dt / 2.0),
                acc(th + k1.0 * (dt / 2.0), om + k1.1 * (dt / 2.0), tau),
            );
            let k3 = (
                om + k2.1 * (dt / 2.0),
                acc(th + k2.0 * (dt / 2.0), om + k2.1 * (dt / 2.0), tau),
            );
            let k4 = (om + k3.1 * dt, acc(th + k3.0 * dt, om + k3.1 * dt, tau));
            th += (k1.0 + (k2.0 + k3.0) * 2.0 + k4.0) * (dt / 6.0);
            om += (k1.1 + (k2.1 + k3.1) * 2.0 + k4.1) * (dt / 6.0);
        }
    }
    run
}

/// A simulated 20 s run at 400 Hz with quantized encoders: every base parameter within 2 %
/// of the truth or within 3 standard deviations (reported), the identified rig valid, and
/// its torques on a different motion within 2 % relative RMS of the true rig's.
#[test]
fn simulated_run_identifies_the_rig() {
    let mut rng = Rng::new(82);
    for case in 0..2 {
        let (rig, asm, motion) = rig_and_motion(&mut rng, 20.0);
        let run = simulate(&rig, asm, &motion, 20.0);
        let id = identify(&run.t, &run.theta, &run.tau, &rig, asm, true).unwrap();
        let set = rig.base_set(true);
        let want = rig.base_parameters(set);
        let mut weak = vec![];
        for (j, name) in id.base_names.iter().enumerate() {
            let (g, w, s) = (id.base_parameters[j], want[j], id.std[j]);
            let rel = (g - w).abs() / w.abs();
            eprintln!(
                "case {case} {name}: true {w:.6e} got {g:.6e} rel {rel:.2e} std/|true| {:.2e}",
                s / w.abs()
            );
            if rel > 0.02 {
                assert!(
                    (g - w).abs() < 3.0 * s,
                    "case {case} {name}: {g} vs {w} (std {s})"
                );
                weak.push(*name);
            }
        }
        eprintln!(
            "[property] run {case}: residual {:.3e}, condition {:.1}, {} rows, beyond 2 % but within 3 std: {weak:?}",
            id.relative_residual, id.condition, id.samples_used
        );
        let model = id.model.expect("identified rig is feasible");
        // A different motion, exact states: predicted against true torques.
        let other = loop {
            let m = MultiSine::random(&mut rng, motion.centre, 0.6);
            if m.clear(&rig, asm, 10.0, 0.15) {
                break m;
            }
        };
        let (mut num, mut den) = (0.0, 0.0);
        for i in 0..2000 {
            let (th, w, a) = other.at(i as f64 * 0.005);
            let q = rig.forward_kinematics(th, asm).unwrap();
            let t0 = rig.inverse_dynamics(&q, w, a).unwrap();
            let t1 = model.inverse_dynamics(&q, w, a).unwrap();
            num += (t1 - t0).norm_squared();
            den += t0.norm_squared();
        }
        let rms = (num / den).sqrt();
        eprintln!(
            "[property] run {case}: torque prediction on another motion, relative RMS {rms:.3e}"
        );
        assert!(rms < 0.02, "case {case}: prediction RMS {rms}");
    }
}

/// A 4 s run at 400 Hz (exact angles and torques): rig, assembly, t, theta, tau. Long
/// enough for the default filters (2.2 s of parallel filter, plus the window).
type SmallRun = (
    FiveBar<f64>,
    Assembly,
    Vec<f64>,
    Vec<[f64; 2]>,
    Vec<[f64; 2]>,
);

fn small_run() -> SmallRun {
    let mut rng = Rng::new(83);
    let (rig, asm, motion) = rig_and_motion(&mut rng, 4.0);
    let (mut t, mut th, mut tau) = (vec![], vec![], vec![]);
    for k in 0..1600 {
        let tk = k as f64 / 400.0;
        let (x, w, a) = motion.at(tk);
        let q = rig.forward_kinematics(x, asm).unwrap();
        t.push(tk);
        th.push([x.x, x.y]);
        let f = rig.inverse_dynamics(&q, w, a).unwrap();
        tau.push([f.x, f.y]);
    }
    (rig, asm, t, th, tau)
}

/// Every bad input gives its error, with the row or parameter it concerns.
#[test]
fn bad_input_gives_each_error() {
    let (rig, asm, t, th, tau) = small_run();
    // The good run is accepted (the errors below come from the defects alone).
    assert!(identify(&t, &th, &tau, &rig, asm, true).is_ok());

    let e = identify(&t[..30], &th[..30], &tau[..30], &rig, asm, true).unwrap_err();
    assert!(
        matches!(e, IdentifyError::TooFewSamples { got: 30, .. }),
        "{e}"
    );
    assert!(e.to_string().contains("too few samples"));

    let e = identify(&t, &th[..1599], &tau, &rig, asm, true).unwrap_err();
    assert_eq!(
        e,
        IdentifyError::LengthMismatch {
            what: "theta",
            len: 1599,
            expected: 1600
        }
    );
    let e = identify(&t, &th, &tau[1..], &rig, asm, true).unwrap_err();
    assert!(
        matches!(e, IdentifyError::LengthMismatch { what: "tau", .. }),
        "{e}"
    );

    let mut bad_t = t.clone();
    bad_t[300] += 1e-4;
    let e = identify(&bad_t, &th, &tau, &rig, asm, true).unwrap_err();
    assert!(
        matches!(e, IdentifyError::NonUniformTime { index: 299, .. }),
        "{e}"
    );
    let mut back_t = t.clone();
    back_t.swap(10, 11);
    let e = identify(&back_t, &th, &tau, &rig, asm, true).unwrap_err();
    assert!(
        matches!(e, IdentifyError::NonUniformTime { index: 9, .. }),
        "{e}"
    );

    for (what, v) in [("theta", f64::NAN), ("tau", f64::INFINITY), ("t", f64::NAN)] {
        let (mut t2, mut th2, mut tau2) = (t.clone(), th.clone(), tau.clone());
        match what {
            "theta" => th2[417][1] = v,
            "tau" => tau2[417][0] = v,
            _ => t2[417] = v,
        }
        let e = identify(&t2, &th2, &tau2, &rig, asm, true).unwrap_err();
        assert_eq!(e, IdentifyError::NonFinite { what, row: 417 });
        assert!(e.to_string().contains("row 417"), "{e}");
    }

    // Angles the chains cannot assemble at, from row 500 on: the core's error at the
    // first interval whose window reaches them (rows are interval indices).
    let grid = (0..64 * 64).map(|i| Vector2::new((i % 64) as f64, (i / 64) as f64) * (PI / 32.0));
    let far = grid
        .into_iter()
        .find(|x| rig.forward_kinematics(*x, asm).is_err())
        .expect("this rig has unreachable motor angles");
    let mut broken = th.clone();
    for r in broken.iter_mut().skip(500) {
        *r = [far.x, far.y];
    }
    match identify(&t, &broken, &tau, &rig, asm, true).unwrap_err() {
        IdentifyError::Core { row, source } => {
            assert!((470..=520).contains(&row), "row {row}");
            assert_eq!(source, Error::Unreachable);
        }
        other => panic!("expected Core, got {other}"),
    }

    // Joint A held still: nothing shows ZZ1R (nor the friction at A).
    let (mut th0, mut om0, mut al0, mut tau0) = (vec![], vec![], vec![], vec![]);
    // (Equations need not come from one motion: these are the run's angles with A at rest.)
    for (i, x) in th.iter().enumerate() {
        let theta = Vector2::new(x[0], x[1]);
        let q = rig.forward_kinematics(theta, asm).unwrap();
        let (w, a) = (
            Vector2::new(0.0, (i as f64 * 0.05).cos()),
            Vector2::new(0.0, -(i as f64 * 0.05).sin()),
        );
        th0.push([theta.x, theta.y]);
        om0.push([w.x, w.y]);
        al0.push([a.x, a.y]);
        let f = rig.inverse_dynamics(&q, w, a).unwrap();
        tau0.push([f.x, f.y]);
    }
    let e = identify_states(&th0, &om0, &al0, &tau0, &rig, asm, true).unwrap_err();
    assert!(
        matches!(e, IdentifyError::NotExcited { name: "ZZ1R", .. }),
        "{e}"
    );
    assert!(e.to_string().contains("ZZ1R"));

    // A motion of 1e-9 rad about one pose on a rig without gravity: every inertial column
    // is then the same linear map of the two accelerations (velocities and pose changes
    // are below the tolerance), so 5 columns span 2 dimensions.
    let flat = FiveBar::new(Params {
        gravity: Vector2::zeros(),
        ..*rig.params()
    })
    .unwrap();
    let (mut th1, mut om1, mut al1, mut tau1) = (vec![], vec![], vec![], vec![]);
    for i in 0..400 {
        let s = i as f64 * 0.01;
        let amp = 1e-9;
        let theta =
            Vector2::new(th[0][0], th[0][1]) + Vector2::new((3.0 * s).sin(), (5.0 * s).cos()) * amp;
        let w = Vector2::new(3.0 * (3.0 * s).cos(), -5.0 * (5.0 * s).sin()) * amp;
        let a = Vector2::new(-9.0 * (3.0 * s).sin(), -25.0 * (5.0 * s).cos()) * amp;
        let q = flat.forward_kinematics(theta, asm).unwrap();
        let f = flat.inverse_dynamics(&q, w, a).unwrap();
        th1.push([theta.x, theta.y]);
        om1.push([w.x, w.y]);
        al1.push([a.x, a.y]);
        tau1.push([f.x, f.y]);
    }
    match identify_states(&th1, &om1, &al1, &tau1, &flat, asm, false).unwrap_err() {
        IdentifyError::NotExcited {
            name,
            relative_singular_value,
        } => {
            assert!(flat.base_set(false).index(name).is_some(), "{name}");
            assert!(relative_singular_value < 1e-7, "{relative_singular_value}");
            eprintln!(
                "[property] not excited: {name}, relative singular value {relative_singular_value:.2e}"
            );
        }
        other => panic!("expected NotExcited, got {other}"),
    }

    // Exact states with mismatched lengths and a NaN are refused too.
    let e = identify_states(&th0, &om0[1..], &al0, &tau0, &rig, asm, true).unwrap_err();
    assert!(matches!(
        e,
        IdentifyError::LengthMismatch { what: "omega", .. }
    ));
    let mut nan = al0.clone();
    nan[3][0] = f64::NAN;
    let e = identify_states(&th0, &om0, &nan, &tau0, &rig, asm, true).unwrap_err();
    assert_eq!(
        e,
        IdentifyError::NonFinite {
            what: "alpha",
            row: 3
        }
    );
}

/// Options that cannot work are refused by name; sizes that ask for more samples than the run
/// has (a huge window, a tiny cutoff) are too few samples, never an overflow.
#[test]
fn bad_options_are_named() {
    let (rig, asm, t, th, tau) = small_run();
    let run = |o: IdentifyOptions| identify_with(&t, &th, &tau, &rig, asm, true, &o);
    let d = IdentifyOptions::default();
    assert!(run(d).is_ok());
    // 400 Hz: the cutoff must stay below 200 Hz.
    for (name, o) in [
        ("cutoff", IdentifyOptions { cutoff: 0.0, ..d }),
        ("cutoff", IdentifyOptions { cutoff: -1.0, ..d }),
        (
            "cutoff",
            IdentifyOptions {
                cutoff: f64::NAN,
                ..d
            },
        ),
        ("cutoff", IdentifyOptions { cutoff: 200.0, ..d }),
        ("window", IdentifyOptions { window: 0.0, ..d }),
        ("degree", IdentifyOptions { degree: 1, ..d }),
        (
            "decimate",
            IdentifyOptions {
                decimate: Some(0),
                ..d
            },
        ),
        (
            "rank_tolerance",
            IdentifyOptions {
                rank_tolerance: f64::INFINITY,
                ..d
            },
        ),
    ] {
        match run(o) {
            Err(IdentifyError::InvalidOption { name: n, .. }) => assert_eq!(n, name),
            other => panic!("{name}: {other:?}"),
        }
    }
    for o in [
        IdentifyOptions {
            cutoff: 1e-300,
            ..d
        },
        IdentifyOptions { window: 1e300, ..d },
        IdentifyOptions {
            decimate: Some(usize::MAX),
            ..d
        },
    ] {
        let e = run(o).unwrap_err();
        assert!(
            matches!(e, IdentifyError::TooFewSamples { got: 1600, .. }),
            "{o:?}: {e}"
        );
    }
    // Just below Nyquist is a valid, if useless, filter.
    assert!(run(IdentifyOptions { cutoff: 199.0, ..d }).is_ok());
}

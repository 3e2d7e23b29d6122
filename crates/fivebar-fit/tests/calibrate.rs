//! Geometric calibration: the analytic residual Jacobian against central differences, exact
//! recovery of a perturbed geometry from noise-free data, recovery within tolerance from
//! noisy, quantized data on planned poses (three rigs), held quantities, identifiability,
//! and every bad input's error.

#[path = "../../fivebar-core/tests/common/mod.rs"]
mod common;

use common::{Rng, Worst, asym_params};
use fivebar_core::nalgebra::Vector2;
use fivebar_core::{Assembly, Encoder, FiveBar, Params, WorkingMode};
use fivebar_fit::calibrate::residuals;
use fivebar_fit::{
    CalibrateOptions, Calibration, CalibrationError, FitSet, Frame, Quantity, calibrate,
    calibrate_with, plan_poses,
};

const MODE: WorkingMode = WorkingMode::OUTWARD;
const ASM: Assembly = Assembly::Negative;
/// Path margin of the planned poses.
const MARGIN: f64 = 0.25;

/// The three rigs of the tolerance tests: the default, the asymmetric test rig, and a 1 m
/// rig (the default's lengths ×5).
fn rigs() -> Vec<(&'static str, FiveBar<f64>)> {
    let d = Params::<f64>::default_rig();
    let big = Params {
        l1: d.l1 * 5.0,
        l2: d.l2 * 5.0,
        l3: d.l3 * 5.0,
        l4: d.l4 * 5.0,
        d: d.d * 5.0,
        ..d
    };
    vec![
        ("default", FiveBar::default_rig()),
        ("asymmetric", FiveBar::new(asym_params()).unwrap()),
        ("1 m", FiveBar::new(big).unwrap()),
    ]
}

/// The true rig behind a nominal: lengths off by up to 2 mm, d by 1.5 mm; offsets up to 20
/// mrad; a frame shifted by a tenth of the reach and turned by 0.3 rad.
struct Truth {
    rig: FiveBar<f64>,
    offsets: Vector2<f64>,
    frame: Frame,
}

fn truth(nominal: &FiveBar<f64>, rng: &mut Rng) -> Truth {
    let p = *nominal.params();
    let mut dl = || rng.uniform(-2e-3, 2e-3);
    let (a, b, c, d) = (dl(), dl(), dl(), dl());
    let rig = FiveBar::new(Params {
        l1: p.l1 + a,
        l2: p.l2 + b,
        l3: p.l3 + c,
        l4: p.l4 + d,
        d: p.d + rng.uniform(-1.5e-3, 1.5e-3),
        ..p
    })
    .unwrap();
    let reach = p.l1 + p.l2;
    Truth {
        rig,
        offsets: Vector2::new(rng.uniform(-0.02, 0.02), rng.uniform(-0.02, 0.02)),
        frame: Frame {
            x0: 0.1 * reach * rng.uniform(-1.0, 1.0),
            y0: 0.1 * reach * rng.uniform(0.5, 1.0),
            phi: rng.uniform(-0.3, 0.3),
        },
    }
}

fn is_angle(q: Quantity) -> bool {
    matches!(
        q,
        Quantity::OffsetA | Quantity::OffsetC | Quantity::FramePhi
    )
}

fn gauss(rng: &mut Rng) -> f64 {
    let (u, v) = (rng.unit().max(1e-300), rng.unit());
    (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}

/// Readings and outside measurements of the true rig at the commanded angles: readings are
/// the true angles minus the offsets (quantized by `enc` if given), points carry Gaussian
/// noise of `noise` m per coordinate.
fn measure(
    t: &Truth,
    angles: &[[f64; 2]],
    enc: Option<Encoder>,
    noise: f64,
    rng: &mut Rng,
) -> (Vec<[f64; 2]>, Vec<[f64; 2]>) {
    let mut th = Vec::new();
    let mut pts = Vec::new();
    for a in angles {
        let q = t
            .rig
            .forward_kinematics(Vector2::new(a[0], a[1]), ASM)
            .unwrap();
        let read = |x: f64| match enc {
            Some(e) => e.angle::<f64>(e.counts(x).unwrap()),
            None => x,
        };
        th.push([read(a[0] - t.offsets.x), read(a[1] - t.offsets.y)]);
        let po = t.frame.to_outside(q.p);
        pts.push([po.x + noise * gauss(rng), po.y + noise * gauss(rng)]);
    }
    (th, pts)
}

fn true_value(t: &Truth, q: Quantity) -> f64 {
    let p = t.rig.params();
    match q {
        Quantity::L1 => p.l1,
        Quantity::L2 => p.l2,
        Quantity::L3 => p.l3,
        Quantity::L4 => p.l4,
        Quantity::D => p.d,
        Quantity::OffsetA => t.offsets.x,
        Quantity::OffsetC => t.offsets.y,
        Quantity::FrameX => t.frame.x0,
        Quantity::FrameY => t.frame.y0,
        Quantity::FramePhi => t.frame.phi,
    }
}

#[test]
fn residual_jacobian_matches_central_differences() {
    let mut rng = Rng::new(11);
    let mut worst = Worst::new("residual Jacobian vs central differences (relative)", 1e-6);
    for (name, nominal) in rigs() {
        let t = truth(&nominal, &mut rng);
        let plan = plan_poses(&t.rig, 12, MODE, ASM, MARGIN, 0.0, &FitSet::ALL).unwrap();
        let (th, pts) = measure(&t, &plan.theta_a, None, 1e-3, &mut rng);
        // Evaluate away from the solution so that the residuals are not zero.
        let offsets = t.offsets + Vector2::new(3e-3, -2e-3);
        let frame = Frame {
            x0: t.frame.x0 + 1e-3,
            phi: t.frame.phi - 2e-3,
            ..t.frame
        };
        let (_, j) = residuals(&th, &pts, &t.rig, offsets, frame, ASM, &FitSet::ALL).unwrap();
        let h = 1e-6;
        for (col, q) in Quantity::ALL.into_iter().enumerate() {
            let at = |s: f64| {
                let mut p = *t.rig.params();
                let (mut o, mut f) = (offsets, frame);
                match q {
                    Quantity::L1 => p.l1 += s,
                    Quantity::L2 => p.l2 += s,
                    Quantity::L3 => p.l3 += s,
                    Quantity::L4 => p.l4 += s,
                    Quantity::D => p.d += s,
                    Quantity::OffsetA => o.x += s,
                    Quantity::OffsetC => o.y += s,
                    Quantity::FrameX => f.x0 += s,
                    Quantity::FrameY => f.y0 += s,
                    Quantity::FramePhi => f.phi += s,
                }
                let rig = FiveBar::new(p).unwrap();
                residuals(&th, &pts, &rig, o, f, ASM, &FitSet::NONE)
                    .unwrap()
                    .0
            };
            let fd = (at(h) - at(-h)) / (2.0 * h);
            let an = j.column(col);
            let err = (an - &fd).norm() / fd.norm().max(1e-12);
            worst.record(err, || format!("{name}, column {q}"));
        }
    }
    worst.finish();
}

#[test]
fn recovers_a_known_geometry_from_noise_free_data() {
    let mut rng = Rng::new(21);
    let mut worst = Worst::new("noise-free recovery, m or rad", 1e-10);
    for (name, nominal) in rigs() {
        let t = truth(&nominal, &mut rng);
        let plan = plan_poses(&nominal, 30, MODE, ASM, MARGIN, 0.0, &FitSet::ALL).unwrap();
        let (th, pts) = measure(&t, &plan.theta_a, None, 0.0, &mut rng);
        let cal = calibrate(&th, &pts, &nominal, MODE, ASM, &FitSet::ALL).unwrap();
        for q in Quantity::ALL {
            let err = (cal.value(q) - true_value(&t, q)).abs();
            worst.record(err, || format!("{name}, {q}"));
        }
        assert!(cal.rms < 1e-11, "{name}: rms {}", cal.rms);
        // The inertial terms are the nominal's.
        assert_eq!(cal.rig.params().links, nominal.params().links);
    }
    worst.finish();
}

/// The residual RMS per coordinate expected from the measurement noise and the encoder's
/// rounding (uniform, variance q²/12 per motor) mapped through the rig's Jacobian.
fn expected_rms(t: &Truth, angles: &[[f64; 2]], noise: f64, enc: Encoder, nfit: usize) -> f64 {
    let var_q = enc.resolution::<f64>().powi(2) / 12.0;
    let mut sum = 0.0;
    for a in angles {
        let q = t
            .rig
            .forward_kinematics(Vector2::new(a[0], a[1]), ASM)
            .unwrap();
        let j = t.rig.jacobian(&q).unwrap();
        sum += noise * noise + var_q * j.norm_squared() / 2.0;
    }
    let n2 = 2.0 * angles.len() as f64;
    (sum / angles.len() as f64 * (n2 - nfit as f64) / n2).sqrt()
}

#[test]
fn noisy_quantized_data_on_planned_poses_meets_the_tolerances() {
    let noise = 20e-6;
    let enc = Encoder::default();
    let mut rng = Rng::new(31);
    let mut len = Worst::new("lengths and d (per size of the default rig), m", 0.05e-3);
    let mut off = Worst::new("offsets, rad", 0.3e-3);
    let mut fxy = Worst::new("frame origin (per size), m", 0.05e-3);
    let mut fphi = Worst::new("frame rotation, rad", 0.3e-3);
    let mut sig = Worst::new("error / reported std", 5.0);
    let mut rms = Worst::new("|rms / expected - 1|", 0.25);
    let mut plan_vs_fit = Worst::new("|reported std / planned std - 1|", 0.3);
    for (name, nominal) in rigs() {
        let t = truth(&nominal, &mut rng);
        let plan = plan_poses(&nominal, 60, MODE, ASM, MARGIN, noise, &FitSet::ALL).unwrap();
        let (th, pts) = measure(&t, &plan.theta_a, Some(enc), noise, &mut rng);
        let cal = calibrate(&th, &pts, &nominal, MODE, ASM, &FitSet::ALL).unwrap();
        // Lengths and the frame origin are judged relative to the rig's size: on the 1 m
        // rig one count of the encoder moves the tip by 0.25 mm, its rounding alone puts
        // 70 µm of noise on each coordinate, and the fit's std of l2 is 22 µm, so the
        // 0.05 mm of the small rigs would be a 2σ bound there.
        let size = nominal.params().l1 / FiveBar::<f64>::default_rig().params().l1;
        let size = size.max(1.0);
        // The plan again, with the noise the residual sees (measurement and rounding), to
        // compare its expected std with the fit's.
        let sigma = expected_rms(&t, &plan.theta_a, noise, enc, 0);
        let plan = plan_poses(&nominal, 60, MODE, ASM, MARGIN, sigma, &FitSet::ALL).unwrap();
        for q in Quantity::ALL {
            let err = (cal.value(q) - true_value(&t, q)).abs();
            let err = if is_angle(q) { err } else { err / size };
            let tracker = match q {
                Quantity::OffsetA | Quantity::OffsetC => &mut off,
                Quantity::FramePhi => &mut fphi,
                Quantity::FrameX | Quantity::FrameY => &mut fxy,
                _ => &mut len,
            };
            tracker.record(err, || format!("{name}, {q}"));
            let err = (cal.value(q) - true_value(&t, q)).abs();
            let s = cal.std_of(q).unwrap();
            sig.record(err / s, || format!("{name}, {q} (std {s:.2e})"));
            // The plan's σ counts the measurement noise only: the fit's also sees rounding.
            let planned = plan.expected_std_of(q).unwrap();
            plan_vs_fit.record(
                (s / planned - 1.0).abs().min((planned / s - 1.0).abs()),
                || format!("{name}, {q}: fit {s:.2e}, plan {planned:.2e}"),
            );
        }
        let want = expected_rms(&t, &plan.theta_a, noise, enc, 10);
        eprintln!(
            "{name}: rms {:.2e} m (expected {want:.2e}), condition {:.0}, {} iterations",
            cal.rms, cal.condition, cal.iterations
        );
        rms.record((cal.rms / want - 1.0).abs(), || {
            format!("{name}: rms {:.2e}, expected {want:.2e}", cal.rms)
        });
    }
    len.finish();
    off.finish();
    fxy.finish();
    fphi.finish();
    sig.finish();
    rms.finish();
    plan_vs_fit.finish();
}

#[test]
fn planned_poses_clear_the_margin_and_are_distinct() {
    for (name, nominal) in rigs() {
        let plan = plan_poses(&nominal, 40, MODE, ASM, MARGIN, 1e-5, &FitSet::ALL).unwrap();
        assert_eq!(plan.theta_a.len(), 40);
        for (k, (a, p)) in plan.theta_a.iter().zip(&plan.p).enumerate() {
            let q = nominal
                .forward_kinematics(Vector2::new(a[0], a[1]), ASM)
                .unwrap();
            assert!(
                (q.p - Vector2::new(p[0], p[1])).norm() < 1e-12,
                "{name} {k}"
            );
            assert_eq!(q.working_mode(), MODE, "{name} {k}");
            let s = q.singularity();
            let m = s.type1_right.min(s.type1_left).min(s.type2);
            assert!(m >= MARGIN, "{name} pose {k}: measure {m}");
            for b in &plan.theta_a[..k] {
                assert!(a != b, "{name}: pose {k} repeated");
            }
        }
        assert!(plan.condition.is_finite() && plan.condition > 1.0);
        // At 10 µm noise every quantity comes out below a millimetre (or milliradian).
        let std_max = plan.expected_std.iter().cloned().fold(0.0, f64::max);
        assert!(std_max > 0.0 && std_max < 1e-3, "{name}: {std_max}");
    }
}

#[test]
fn held_quantities_stay_at_the_nominal() {
    let mut rng = Rng::new(41);
    let nominal = FiveBar::default_rig();
    // A truth with the offsets and frame zero: only the lengths differ.
    let mut t = truth(&nominal, &mut rng);
    t.offsets = Vector2::zeros();
    t.frame = Frame::default();
    let t = Truth {
        rig: FiveBar::new(Params {
            d: nominal.params().d,
            ..*t.rig.params()
        })
        .unwrap(),
        ..t
    };
    let fit = FitSet::from_names(&["l1", "l2", "l3", "l4"]).unwrap();
    let plan = plan_poses(&nominal, 20, MODE, ASM, MARGIN, 0.0, &fit).unwrap();
    let (th, pts) = measure(&t, &plan.theta_a, None, 0.0, &mut rng);
    let cal: Calibration = calibrate(&th, &pts, &nominal, MODE, ASM, &fit).unwrap();
    assert_eq!(cal.rig.params().d, nominal.params().d);
    assert_eq!(cal.offsets, Vector2::zeros());
    assert_eq!(cal.frame, Frame::default());
    for q in [
        Quantity::D,
        Quantity::OffsetA,
        Quantity::FrameX,
        Quantity::FramePhi,
    ] {
        assert_eq!(cal.std_of(q), None);
    }
    for q in [Quantity::L1, Quantity::L2, Quantity::L3, Quantity::L4] {
        assert!((cal.value(q) - true_value(&t, q)).abs() < 1e-10, "{q}");
    }
    // Holding a quantity that is off biases the others, visible in the residual.
    let fit = FitSet {
        l1: false,
        ..FitSet::ALL
    };
    let t2 = truth(&nominal, &mut rng);
    let (th, pts) = measure(&t2, &plan.theta_a, None, 0.0, &mut rng);
    let cal = calibrate(&th, &pts, &nominal, MODE, ASM, &fit).unwrap();
    assert_eq!(cal.rig.params().l1, nominal.params().l1);
    assert!(cal.rms > 1e-7, "rms {}", cal.rms);
}

#[test]
fn the_full_set_is_identifiable_but_not_with_coaxial_motors() {
    // Full rank with d > 0 (the plan would refuse otherwise), rank deficient with d = 0:
    // a common offset and the frame's rotation are then one motion about the shared axis.
    let plan = plan_poses(
        &FiveBar::default_rig(),
        20,
        MODE,
        ASM,
        MARGIN,
        0.0,
        &FitSet::ALL,
    )
    .unwrap();
    assert!(plan.condition < 1e3, "condition {}", plan.condition);
    let coax = FiveBar::new(Params {
        d: 0.0,
        ..Params::default_rig()
    })
    .unwrap();
    match plan_poses(&coax, 20, MODE, ASM, MARGIN, 0.0, &FitSet::ALL) {
        Err(CalibrationError::Unidentifiable { quantity, rcond }) => {
            assert!(rcond < CalibrateOptions::default().rank_tolerance);
            assert!(
                matches!(
                    quantity,
                    Quantity::OffsetA | Quantity::OffsetC | Quantity::FramePhi
                ),
                "{quantity}"
            );
        }
        other => panic!("expected Unidentifiable, got {other:?}"),
    }
    // Holding the frame makes the coaxial rig identifiable again.
    let fit = FitSet {
        frame: false,
        ..FitSet::ALL
    };
    assert!(plan_poses(&coax, 20, MODE, ASM, MARGIN, 0.0, &fit).is_ok());
}

#[test]
fn bad_inputs_get_their_errors() {
    let nominal = FiveBar::default_rig();
    let mut rng = Rng::new(51);
    let t = truth(&nominal, &mut rng);
    let plan = plan_poses(&nominal, 20, MODE, ASM, MARGIN, 0.0, &FitSet::ALL).unwrap();
    let (th, pts) = measure(&t, &plan.theta_a, None, 0.0, &mut rng);
    let all = FitSet::ALL;
    let run = |th: &[[f64; 2]], pts: &[[f64; 2]], fit: &FitSet| {
        calibrate(th, pts, &nominal, MODE, ASM, fit)
    };
    let show = |e: CalibrationError| {
        let s = e.to_string();
        assert!(!s.is_empty());
        e
    };

    // Too few points: 10 quantities need 6 rows.
    let e = show(run(&th[..5], &pts[..5], &all).unwrap_err());
    assert_eq!(
        e,
        CalibrationError::TooFewPoints {
            given: 5,
            needed: 6,
            fitted: 10
        }
    );
    // Lengths that differ.
    let e = run(&th, &pts[..19], &all).unwrap_err();
    assert_eq!(e, CalibrationError::LengthMismatch { theta_a: 20, p: 19 });
    // NaN and infinity, first row named.
    let mut bad = th.clone();
    bad[7][1] = f64::NAN;
    bad[9][0] = f64::INFINITY;
    let e = show(run(&bad, &pts, &all).unwrap_err());
    assert_eq!(
        e,
        CalibrationError::NonFinite {
            what: "theta_a",
            row: 7
        }
    );
    let mut badp = pts.clone();
    badp[3][0] = f64::NEG_INFINITY;
    let e = run(&th, &badp, &all).unwrap_err();
    assert_eq!(e, CalibrationError::NonFinite { what: "p", row: 3 });
    // One pose repeated.
    let rep_t = vec![th[4]; 20];
    let rep_p = vec![pts[4]; 20];
    let e = show(run(&rep_t, &rep_p, &all).unwrap_err());
    assert!(
        matches!(e, CalibrationError::Unidentifiable { .. }),
        "{e:?}"
    );
    // Poses on one line in the plane: P along a segment.
    let (mut lt, mut lp) = (Vec::new(), Vec::new());
    for k in 0..20 {
        let pt = Vector2::new(-0.05 + 0.005 * k as f64, 0.28);
        let a = t.rig.inverse_kinematics(pt, MODE).unwrap();
        lt.push([a.x - t.offsets.x, a.y - t.offsets.y]);
        let po = t.frame.to_outside(pt);
        lp.push([po.x, po.y]);
    }
    match run(&lt, &lp, &all) {
        Err(CalibrationError::Unidentifiable { quantity, rcond }) => {
            eprintln!("line of poses: {quantity} unidentifiable, rcond {rcond:.2e}");
            assert!(rcond < CalibrateOptions::default().rank_tolerance);
        }
        other => panic!("a line of poses must be refused, got {other:?}"),
    }
    // Forward kinematics failure at row k: B and D too far apart for the links.
    let mut far = th.clone();
    far[12] = [0.0, std::f64::consts::PI];
    let e = show(run(&far, &pts, &all).unwrap_err());
    assert!(
        matches!(e, CalibrationError::ForwardKinematics { row: 12, .. }),
        "{e:?}"
    );
    // Not converged: one iteration from the nominal.
    let e = show(
        calibrate_with(
            &th,
            &pts,
            &nominal,
            MODE,
            ASM,
            &all,
            &CalibrateOptions {
                max_iterations: 1,
                ..CalibrateOptions::default()
            },
        )
        .unwrap_err(),
    );
    match e {
        CalibrationError::NotConverged { iterations, rms } => {
            assert_eq!(iterations, 1);
            assert!(rms > 0.0 && rms.is_finite());
        }
        other => panic!("{other:?}"),
    }
    // Empty fit set and unknown names.
    assert_eq!(
        run(&th, &pts, &FitSet::NONE).unwrap_err(),
        CalibrationError::NothingToFit
    );
    assert!(matches!(
        FitSet::from_names(&["l1", "length"]),
        Err(CalibrationError::UnknownQuantity { .. })
    ));
    // Wrong working mode given for the data.
    let other_mode = WorkingMode::ALL[1];
    let e = calibrate(&th, &pts, &nominal, other_mode, ASM, &all).unwrap_err();
    assert!(matches!(e, CalibrationError::WrongMode { row: 0 }), "{e:?}");
    // Planner arguments.
    for (m, s) in [
        (f64::NAN, 0.0),
        (1.0, 0.0),
        (0.1, -1.0),
        (0.1, f64::INFINITY),
    ] {
        let e = show(plan_poses(&nominal, 20, MODE, ASM, m, s, &all).unwrap_err());
        assert!(
            matches!(e, CalibrationError::InvalidArgument { .. }),
            "{e:?}"
        );
    }
    assert!(matches!(
        plan_poses(&nominal, 3, MODE, ASM, 0.1, 0.0, &all),
        Err(CalibrationError::TooFewPoints { .. })
    ));
    assert!(matches!(
        plan_poses(&nominal, 100_000, MODE, ASM, 0.1, 0.0, &all),
        Err(CalibrationError::NotEnoughPoses { .. })
    ));
}

#[test]
fn error_causes_are_distinct_names_for_programs_and_keep_their_source() {
    use fivebar_fit::{CalibrationError as C, IdentifyError as I};
    use std::error::Error as _;
    let core = fivebar_core::Error::Unreachable;
    let calibration = [
        (
            C::TooFewPoints {
                given: 1,
                needed: 5,
                fitted: 9,
            },
            "too_few_points",
        ),
        (C::LengthMismatch { theta_a: 3, p: 2 }, "length_mismatch"),
        (C::NonFinite { what: "p", row: 4 }, "non_finite"),
        (C::NothingToFit, "nothing_to_fit"),
        (C::UnknownQuantity { name: "l9".into() }, "unknown_quantity"),
        (
            C::InvalidArgument {
                name: "noise",
                expected: "> 0",
                value: -1.0,
            },
            "invalid_argument",
        ),
        (
            C::Unidentifiable {
                quantity: fivebar_fit::Quantity::ALL[0],
                rcond: 1e-17,
            },
            "unidentifiable",
        ),
        (
            C::NotConverged {
                iterations: 100,
                rms: 1e-3,
            },
            "not_converged",
        ),
        (
            C::ForwardKinematics {
                row: 2,
                source: core,
            },
            "forward_kinematics",
        ),
        (
            C::InvalidRig(fivebar_core::Error::ImpossibleGeometry),
            "invalid_rig",
        ),
        (C::WrongMode { row: 7 }, "wrong_mode"),
        (
            C::NotEnoughPoses {
                requested: 30,
                available: 4,
            },
            "not_enough_poses",
        ),
    ];
    for (e, cause) in &calibration {
        assert_eq!(e.cause(), *cause, "{e:?}");
    }
    // The core's error stays reachable, as in the identification's errors.
    let sources: Vec<String> = calibration
        .iter()
        .filter_map(|(e, _)| e.source().map(|s| s.to_string()))
        .collect();
    assert_eq!(
        sources,
        [
            core.to_string(),
            fivebar_core::Error::ImpossibleGeometry.to_string()
        ]
    );
    let identify = [
        (I::TooFewSamples { got: 1, need: 40 }, "too_few_samples"),
        (
            I::LengthMismatch {
                what: "tau",
                len: 3,
                expected: 4,
            },
            "length_mismatch",
        ),
        (
            I::NonUniformTime {
                index: 3,
                step: 0.1,
                expected: 0.0025,
            },
            "non_uniform_time",
        ),
        (I::NonFinite { what: "t", row: 0 }, "non_finite"),
        (
            I::InvalidOption {
                name: "tolerance",
                reason: "must be positive",
            },
            "invalid_option",
        ),
        (
            I::NotExcited {
                name: "MX1R",
                relative_singular_value: 1e-12,
            },
            "not_excited",
        ),
        (
            I::Core {
                row: 5,
                source: core,
            },
            "core",
        ),
    ];
    for (e, cause) in &identify {
        assert_eq!(e.cause(), *cause, "{e:?}");
    }
    let mut all: Vec<&str> = calibration.iter().map(|(e, _)| e.cause()).collect();
    all.sort_unstable();
    let n = all.len();
    all.dedup();
    assert_eq!(all.len(), n, "a cause named twice");
}

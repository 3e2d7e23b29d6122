//! Every path through the runner: a plant that comes apart ends the run with
//! `SimError::PlantDiverged` and a finished log of the ticks before it; `Scenario::validate`
//! refuses each bad field with an error naming it; every rate estimate runs with every law.

use fivebar_sim::log::read_log;
use fivebar_sim::{
    ControllerSpec, CtGains, DIVERGED_GAP, FaultKind, FaultSpec, ForceField, PdGains, Scenario,
    ScoreWindow, SimError, VelocityEstimate, run,
};
use nalgebra::Vector2;

/// A push at P far beyond what the loop joint can hold (10⁵ N on links of a few hundred
/// grams) from t = 0.1 s: the plant's loop opens within a tick or two, the run stops with
/// `PlantDiverged`, and the log holds every tick before it, finished (summary and footer)
/// and readable, the same ticks the scenario ran up to then.
#[test]
fn a_diverging_plant_stops_the_run_and_leaves_a_finished_log() {
    let start = 0.1;
    let mut s = Scenario::paper(ControllerSpec::COMPUTED_TORQUE);
    s.external_force = ForceField::Push {
        direction: Vector2::new(1.0, 0.3),
        peak: 1e5,
        start,
        rise: 0.0,
        hold: 10.0,
        fall: 0.0,
    };
    let path = std::env::temp_dir().join(format!("fivebar-diverge-{}.mcap", std::process::id()));
    let err = run(&s, Some(&path)).expect_err("the plant should come apart");
    let bytes = std::fs::read(&path).expect("the log exists");
    let _ = std::fs::remove_file(&path);
    let SimError::PlantDiverged { time, gap } = err else {
        panic!("expected PlantDiverged, got {err:?}");
    };
    eprintln!("diverged at t = {time} s, gap {gap:.3e} m");
    assert!(gap.is_nan() || gap > DIVERGED_GAP, "gap {gap}");
    assert!(time > start && time < start + 0.1, "diverged at {time} s");
    let log = read_log(&bytes).expect("a readable log");
    assert!(log.complete, "the log was finished");
    // One sample per tick before the one that found the plant apart.
    let ticks = (time * s.control_rate).round() as usize;
    assert_eq!(log.series.len(), ticks);
    for (k, t) in log.series.t.iter().enumerate() {
        assert!((t - k as f64 / s.control_rate).abs() < 1e-12, "tick {k}");
    }
    // Before the push the run is the clean one, tracking to microns with a closed loop.
    let before = (start * s.control_rate) as usize;
    assert!(log.series.error[..before].iter().all(|e| *e < 1e-4));
    assert!(log.series.gap[..before].iter().all(|g| *g < 1e-6));
    assert!(!log.metadata.is_empty(), "the run's metadata is in the log");
}

/// Each field `validate` checks, with a bad value: the error names it and carries the value;
/// the boundary values it allows pass.
#[test]
fn validate_names_every_bad_field() {
    let base = Scenario::paper(ControllerSpec::COMPUTED_TORQUE);
    type Edit = Box<dyn Fn(&mut Scenario)>;
    let fault = |kind: FaultKind, start: f64, duration: f64| -> Edit {
        Box::new(move |s: &mut Scenario| {
            s.faults[0] = Some(FaultSpec {
                kind,
                start,
                duration,
            })
        })
    };
    let ct = |natural_frequency: f64, damping: f64| CtGains {
        natural_frequency,
        damping,
    };
    let pd = |kp: f64, kd: f64, ki: f64| ControllerSpec::Pd(PdGains { kp, kd, ki });
    let stuck = FaultKind::StuckEncoder { joint: 0 };
    let mut cases: Vec<(&str, f64, Edit)> = vec![];
    for v in [f64::NAN, 0.0, -400.0, f64::INFINITY] {
        cases.push(("control_rate", v, Box::new(move |s| s.control_rate = v)));
        cases.push(("torque_limit", v, Box::new(move |s| s.torque_limit = v)));
        cases.push(("duration", v, Box::new(move |s| s.duration = v)));
        cases.push((
            "velocity.bandwidth_hz",
            v,
            Box::new(move |s| s.velocity = VelocityEstimate::Observer { bandwidth_hz: v }),
        ));
        cases.push(("faults.duration", v, fault(stuck, 0.5, v)));
    }
    cases.push(("substeps", 0.0, Box::new(|s| s.substeps = 0)));
    // 400 Hz x 4 = 1.6 kHz physics, under the 2 kHz floor.
    cases.push(("substeps", 4.0, Box::new(|s| s.substeps = 4)));
    cases.push((
        "solver_iterations",
        0.0,
        Box::new(|s| s.solver_iterations = 0),
    ));
    for v in [f64::NAN, -0.1, 1.1] {
        cases.push((
            "feedforward_lead",
            v,
            Box::new(move |s| s.feedforward_lead = v),
        ));
    }
    for v in [f64::NAN, f64::INFINITY] {
        cases.push((
            "encoder_offset_A",
            v,
            Box::new(move |s| s.encoder_offset.x = v),
        ));
        cases.push((
            "encoder_offset_C",
            v,
            Box::new(move |s| s.encoder_offset.y = v),
        ));
    }
    cases.push((
        "force.constant",
        f64::NAN,
        Box::new(|s| s.external_force = ForceField::Constant(Vector2::new(f64::NAN, 0.0))),
    ));
    // The force field's own checks, one per setting: a bad direction (non-finite, or zero
    // with its length 0 as the value), a negative or non-finite magnitude or time.
    let push = ForceField::Push {
        direction: Vector2::new(1.0, 0.0),
        peak: 5.0,
        start: 0.5,
        rise: 0.1,
        hold: 0.1,
        fall: 0.1,
    };
    let wall = ForceField::Wall {
        point: Vector2::new(0.0, 0.3),
        normal: Vector2::new(0.0, -1.0),
        stiffness: 1e4,
        damping: 10.0,
    };
    type Field = fn(&mut ForceField, f64);
    let fields: [(&str, ForceField, Field, f64); 11] = [
        (
            "force.push.direction",
            push,
            |f, v| {
                if let ForceField::Push { direction, .. } = f {
                    direction.y = v
                }
            },
            f64::NAN,
        ),
        (
            "force.push.direction",
            push,
            |f, v| {
                if let ForceField::Push { direction, .. } = f {
                    *direction *= v
                }
            },
            0.0,
        ),
        (
            "force.push.peak",
            push,
            |f, v| {
                if let ForceField::Push { peak, .. } = f {
                    *peak = v
                }
            },
            -1.0,
        ),
        (
            "force.push.start",
            push,
            |f, v| {
                if let ForceField::Push { start, .. } = f {
                    *start = v
                }
            },
            f64::NAN,
        ),
        (
            "force.push.rise",
            push,
            |f, v| {
                if let ForceField::Push { rise, .. } = f {
                    *rise = v
                }
            },
            -0.1,
        ),
        (
            "force.push.hold",
            push,
            |f, v| {
                if let ForceField::Push { hold, .. } = f {
                    *hold = v
                }
            },
            f64::INFINITY,
        ),
        (
            "force.push.fall",
            push,
            |f, v| {
                if let ForceField::Push { fall, .. } = f {
                    *fall = v
                }
            },
            -0.1,
        ),
        (
            "force.wall.point",
            wall,
            |f, v| {
                if let ForceField::Wall { point, .. } = f {
                    point.x = v
                }
            },
            f64::NAN,
        ),
        (
            "force.wall.normal",
            wall,
            |f, v| {
                if let ForceField::Wall { normal, .. } = f {
                    *normal *= v
                }
            },
            0.0,
        ),
        (
            "force.wall.stiffness",
            wall,
            |f, v| {
                if let ForceField::Wall { stiffness, .. } = f {
                    *stiffness = v
                }
            },
            -1.0,
        ),
        (
            "force.wall.damping",
            wall,
            |f, v| {
                if let ForceField::Wall { damping, .. } = f {
                    *damping = v
                }
            },
            f64::NAN,
        ),
    ];
    for (name, field, set, v) in fields {
        let mut f = field;
        set(&mut f, v);
        cases.push((name, v, Box::new(move |s| s.external_force = f)));
    }
    for v in [f64::NAN, -1.0] {
        cases.push(("scene_rate", v, Box::new(move |s| s.scene_rate = v)));
    }
    for v in [f64::NAN, 0.0, 1.0, -0.2] {
        cases.push(("path_margin", v, Box::new(move |s| s.path_margin = v)));
    }
    for (start, end) in [
        (f64::NAN, 1.0),
        (1.0, f64::INFINITY),
        (-1.0, 1.0),
        (2.0, 1.0),
    ] {
        cases.push((
            "score",
            start,
            Box::new(move |s| s.score = ScoreWindow { start, end }),
        ));
    }
    for v in [f64::NAN, -0.5, f64::INFINITY] {
        cases.push(("faults.start", v, fault(stuck, v, 0.1)));
    }
    for kind in [
        FaultKind::EncoderGlitch {
            joint: 2,
            counts: 5,
        },
        FaultKind::StuckEncoder { joint: 2 },
        FaultKind::NanReading { joint: 7 },
    ] {
        let joint = match kind {
            FaultKind::EncoderGlitch { joint, .. }
            | FaultKind::StuckEncoder { joint }
            | FaultKind::NanReading { joint } => joint,
            _ => unreachable!(),
        };
        cases.push(("faults.joint", f64::from(joint), fault(kind, 0.5, 0.1)));
    }
    for counts in [0i64, 1 << 40, -(1 << 40)] {
        let kind = FaultKind::EncoderGlitch { joint: 1, counts };
        cases.push(("faults.counts", counts as f64, fault(kind, 0.5, 0.1)));
    }
    cases.push((
        "faults.motor",
        2.0,
        fault(FaultKind::DeadMotor { motor: 2 }, 0.5, 0.1),
    ));
    for v in [f64::NAN, -1.0, f64::NEG_INFINITY] {
        cases.push(("kp", v, Box::new(move |s| s.controller = pd(v, 3.5, 0.0))));
        cases.push(("kd", v, Box::new(move |s| s.controller = pd(900.0, v, 0.0))));
        cases.push(("ki", v, Box::new(move |s| s.controller = pd(900.0, 3.5, v))));
        for law in [
            ControllerSpec::ComputedTorque,
            ControllerSpec::ComputedTorqueIntegral,
            ControllerSpec::AdaptiveComputedTorque,
        ] {
            cases.push((
                "natural_frequency",
                v,
                Box::new(move |s| s.controller = law(ct(v, 1.0))),
            ));
            cases.push((
                "damping",
                v,
                Box::new(move |s| s.controller = law(ct(50.0, v))),
            ));
        }
    }
    let n = cases.len();
    for (name, value, edit) in cases {
        let mut s = base;
        edit(&mut s);
        match s.validate() {
            Err(e @ SimError::InvalidScenario { .. }) => {
                let SimError::InvalidScenario {
                    name: got,
                    value: v,
                    ..
                } = e
                else {
                    unreachable!()
                };
                assert_eq!(got, name, "{name} = {value}");
                assert!(
                    v == value || (v.is_nan() && value.is_nan()),
                    "{name}: value {v}, set {value}"
                );
                assert!(e.to_string().contains(name), "{e}");
            }
            other => panic!("{name} = {value}: expected InvalidScenario, got {other:?}"),
        }
        // `run` checks the same way before anything runs.
        assert!(matches!(
            run(&s, None),
            Err(SimError::InvalidScenario { name: got, .. }) if got == name
        ));
    }
    eprintln!("{n} bad settings refused");
    // The edges of what is allowed pass.
    let good: Vec<Edit> = vec![
        Box::new(|_| {}),
        Box::new(|s| s.feedforward_lead = 0.0),
        Box::new(|s| s.feedforward_lead = 1.0),
        Box::new(|s| s.scene_rate = 0.0),
        // 200 Hz x 10 is exactly the 2 kHz floor.
        Box::new(|s| {
            s.control_rate = 200.0;
            s.substeps = 10
        }),
        Box::new(|s| {
            s.score = ScoreWindow {
                start: 0.0,
                end: 0.0,
            }
        }),
        Box::new(|s| s.velocity = VelocityEstimate::Exact),
        Box::new(|s| s.velocity = VelocityEstimate::Difference),
        Box::new(move |s| s.controller = pd(0.0, 0.0, 0.0)),
        Box::new(move |s| s.controller = ControllerSpec::ComputedTorque(ct(0.0, 0.0))),
        Box::new(move |s| s.controller = ControllerSpec::IMPEDANCE),
        Box::new(move |s| s.external_force = push),
        Box::new(move |s| s.external_force = wall),
        fault(FaultKind::DelayedTorque, 0.0, 1e-3),
        fault(
            FaultKind::EncoderGlitch {
                joint: 1,
                counts: (1 << 40) - 1,
            },
            0.5,
            0.1,
        ),
        fault(
            FaultKind::EncoderGlitch {
                joint: 0,
                counts: -((1 << 40) - 1),
            },
            0.5,
            0.1,
        ),
        fault(FaultKind::DeadMotor { motor: 1 }, 0.5, 0.1),
        fault(FaultKind::NanReading { joint: 1 }, 0.5, 0.1),
    ];
    for (i, edit) in good.into_iter().enumerate() {
        let mut s = base;
        edit(&mut s);
        assert!(
            s.validate().is_ok(),
            "allowed setting {i}: {:?}",
            s.validate()
        );
    }
}

/// Every rate estimate with every law, with the paper's encoders and with exact angles
/// (`encoder_counts = 0`), on the paper's circle (one scored turn): each run completes with
/// finite samples and torques within the limit, and tracks within loose bounds that hold
/// every pairing, including those the gains were not tuned for (PD on an observer's lag,
/// computed torque on a raw difference's half-sample lag), where a law that lost the path
/// or a rate wired to the wrong joint is off by centimetres: the position-feedback laws
/// within 0.3 mm at worst (measured worst 0.13 mm, CT on a raw difference); the impedance
/// law, a spring of 1500 N/m at P that lets P lag by the force the circle's accelerations
/// need over K (about 1 N / 1500 N/m, under a millimetre: measured 0.82 mm), within 3 mm.
#[test]
fn every_rate_estimate_runs_with_every_law() {
    let laws = [
        ControllerSpec::PD,
        ControllerSpec::PID,
        ControllerSpec::COMPUTED_TORQUE,
        ControllerSpec::COMPUTED_TORQUE_INTEGRAL,
        ControllerSpec::ADAPTIVE,
        ControllerSpec::IMPEDANCE,
    ];
    let rates = [
        VelocityEstimate::Exact,
        VelocityEstimate::Difference,
        VelocityEstimate::Observer {
            bandwidth_hz: VelocityEstimate::OBSERVER_BANDWIDTH_HZ,
        },
    ];
    let mut worst: (f64, String) = (0.0, String::new());
    for counts in [32_000, 0] {
        for law in laws {
            for velocity in rates {
                let mut s = Scenario::circle(law, 1);
                s.velocity = velocity;
                s.encoder_counts = counts;
                s.scene_rate = 0.0;
                let what = format!("{} ({law}), {velocity:?}, {counts} counts", law.name());
                let r = run(&s, None).unwrap_or_else(|e| panic!("{what}: {e}"));
                let x = &r.series;
                assert_eq!(x.len(), s.steps(), "{what}");
                for k in 0..x.len() {
                    let sample = x.get(k).expect("a sample");
                    for v in [
                        sample.p_x,
                        sample.p_y,
                        sample.theta1_meas,
                        sample.theta3_meas,
                        sample.omega1_est,
                        sample.omega3_est,
                        sample.error,
                    ] {
                        assert!(v.is_finite(), "{what}: tick {k}");
                    }
                    assert!(
                        sample.tau1.abs() <= s.torque_limit && sample.tau3.abs() <= s.torque_limit,
                        "{what}: tick {k}"
                    );
                }
                let m = r.summary;
                eprintln!(
                    "{what}: RMS {:.4} mm, max {:.4} mm, peak {:.2} N m, sat {:.1} %",
                    m.rms_error_mm,
                    m.max_error_mm,
                    m.peak_torque,
                    100.0 * m.saturation_fraction
                );
                let bound = match law {
                    ControllerSpec::Impedance(_) => 3.0,
                    _ => 0.3,
                };
                assert!(m.max_error_mm < bound, "{what}: max {} mm", m.max_error_mm);
                assert!(m.rms_error_mm <= m.max_error_mm, "{what}");
                if m.max_error_mm > worst.0 {
                    worst = (m.max_error_mm, what.clone());
                }
                // Without an encoder the law reads the plant's angles themselves.
                if counts == 0 {
                    assert_eq!(x.theta1_meas, x.theta1, "{what}");
                    assert_eq!(x.theta3_meas, x.theta3, "{what}");
                }
                if velocity == VelocityEstimate::Exact {
                    assert_eq!(x.omega1_est, x.omega1, "{what}");
                    assert_eq!(x.omega3_est, x.omega3, "{what}");
                }
            }
        }
    }
    eprintln!("worst: {:.4} mm max ({})", worst.0, worst.1);
}

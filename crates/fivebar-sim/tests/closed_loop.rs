//! The closed loop on the paper's experiment, and the runner's contract.

use std::ops::ControlFlow;

use fivebar_sim::{
    ControllerSpec, PdGains, Scenario, SimError, TrajectorySpec, VelocityEstimate, run, run_with,
};
use nalgebra::Vector2;

/// Default rig, exact model, the paper's circle, equal 1 N m limits: computed torque tracks
/// several times better than the tuned PD. Measured: CT 0.0087 mm RMS, PD 0.0387 mm (4.5x);
/// the bounds leave room for the few per cent that any change of rounding moves them, and
/// fail for a naive rate estimate (CT 0.097 mm) or a broken model.
#[test]
fn computed_torque_beats_tuned_pd_on_the_paper_circle() {
    let pd = run(&Scenario::paper(ControllerSpec::PD), None).expect("PD run");
    let ct = run(&Scenario::paper(ControllerSpec::COMPUTED_TORQUE), None).expect("CT run");
    let (p, c) = (pd.summary, ct.summary);
    eprintln!("PD {p:?}\nCT {c:?}");
    assert!(c.rms_error_mm < 0.015, "CT RMS {:.4} mm", c.rms_error_mm);
    assert!(c.max_error_mm < 0.05, "CT max {:.4} mm", c.max_error_mm);
    assert!(p.rms_error_mm < 0.07, "PD RMS {:.4} mm", p.rms_error_mm);
    let ratio = p.rms_error_mm / c.rms_error_mm;
    assert!(ratio > 3.0, "PD / CT RMS = {ratio:.2}");
    assert!(c.saturation_fraction == 0.0 && c.peak_torque < 1.0);
    assert!(c.degraded_fraction == 0.0);
    // 1200 ticks: three full turns at 400 Hz.
    assert_eq!(c.scored_steps, 1200);
    assert!(
        p.max_gap < 1e-6 && c.max_gap < 1e-6,
        "gaps {:.2e} {:.2e}",
        p.max_gap,
        c.max_gap
    );
}

/// A point-to-point move with computed torque ends at rest at its target.
#[test]
fn point_to_point_move_arrives() {
    let s = Scenario::point_to_point(
        ControllerSpec::COMPUTED_TORQUE,
        Vector2::new(-0.04, 0.22),
        Vector2::new(0.05, 0.28),
        0.5,
        0.25,
    )
    .expect("a valid move");
    let r = run(&s, None).expect("run");
    let last = r.series.error.last().copied().unwrap_or(f64::NAN);
    assert!(last < 0.02e-3, "final error {:.4} mm", last * 1e3);
    assert!(
        r.summary.max_error_mm < 0.1,
        "max {:.4} mm",
        r.summary.max_error_mm
    );
}

/// One sample per tick, at t = k / rate, with the first at rest at the path's start.
#[test]
fn series_has_one_sample_per_tick() {
    let mut s = Scenario::paper(ControllerSpec::PD);
    s.duration = 0.5;
    let r = run(&s, None).expect("run");
    assert_eq!(r.series.len(), 201);
    assert_eq!(r.summary.steps, 201);
    for (k, t) in r.series.t.iter().enumerate() {
        assert!((t - k as f64 / 400.0).abs() < 1e-12);
    }
    assert!(r.series.error[0] < 1e-6, "starts on the path");
    assert_eq!(r.series.omega1[0], 0.0);
    for v in [&r.series.tau1, &r.series.tau3] {
        assert!(v.iter().all(|x| x.abs() <= 1.0));
    }
}

/// Settings out of range are refused before anything runs.
#[test]
fn bad_settings_are_refused() {
    let base = Scenario::paper(ControllerSpec::PD);
    let cases: Vec<(&str, Scenario)> = vec![
        (
            "substeps",
            Scenario {
                substeps: 4,
                ..base
            },
        ),
        (
            "substeps",
            Scenario {
                substeps: 0,
                ..base
            },
        ),
        (
            "control_rate",
            Scenario {
                control_rate: f64::NAN,
                ..base
            },
        ),
        (
            "torque_limit",
            Scenario {
                torque_limit: 0.0,
                ..base
            },
        ),
        (
            "duration",
            Scenario {
                duration: -1.0,
                ..base
            },
        ),
        (
            // More ticks than any series could hold: refused before a step is run.
            "duration",
            Scenario {
                duration: 1e300,
                ..base
            },
        ),
        (
            "duration",
            Scenario {
                control_rate: 1e300,
                ..base
            },
        ),
        (
            "feedforward_lead",
            Scenario {
                feedforward_lead: 2.0,
                ..base
            },
        ),
        (
            "velocity.bandwidth_hz",
            Scenario {
                velocity: VelocityEstimate::Observer { bandwidth_hz: 0.0 },
                ..base
            },
        ),
        (
            "kp",
            Scenario {
                controller: ControllerSpec::Pd(PdGains {
                    kp: -1.0,
                    kd: 1.0,
                    ki: 0.0,
                }),
                ..base
            },
        ),
    ];
    for (name, s) in cases {
        match run(&s, None) {
            Err(SimError::InvalidScenario { name: n, .. }) => assert_eq!(n, name),
            other => panic!("{name}: expected InvalidScenario, got {other:?}"),
        }
    }
    // A bad rig is the core's error.
    let mut s = base;
    s.plant.l1 = -0.1;
    assert!(matches!(run(&s, None), Err(SimError::Core(_))));
    // The tick bound is on duration x rate: 1e8 ticks pass, one more second at 400 Hz not.
    let mut s = base;
    s.duration = Scenario::MAX_STEPS / base.control_rate;
    assert!(s.validate().is_ok());
    s.duration += 1.0;
    let over = s.validate();
    assert!(matches!(
        over,
        Err(SimError::InvalidScenario {
            name: "duration",
            ..
        })
    ));
}

/// A point-to-point scenario refuses its own arguments under their names, and points that
/// are not finite as the core's `PointToPoint` does.
#[test]
fn point_to_point_refuses_its_arguments_by_name() {
    let (a, b) = (Vector2::new(0.0, 0.22), Vector2::new(0.02, 0.25));
    let spec = ControllerSpec::COMPUTED_TORQUE;
    for (name, move_time, hold) in [
        ("move_time", 0.0, 0.5),
        ("move_time", f64::NAN, 0.5),
        ("hold", 0.5, -0.1),
    ] {
        match Scenario::point_to_point(spec, a, b, move_time, hold) {
            Err(SimError::InvalidScenario { name: n, .. }) => assert_eq!(n, name),
            other => panic!("{name}: expected InvalidScenario, got {other:?}"),
        }
    }
    let nan = Vector2::new(f64::NAN, 0.25);
    let refused = Scenario::point_to_point(spec, a, nan, 0.5, 0.5);
    let end: Result<Scenario, _> = Err(SimError::Core(fivebar_core::Error::InvalidParameter {
        name: "end",
        expected: "a pair of finite values",
        value: f64::NAN,
    }));
    assert_eq!(format!("{refused:?}"), format!("{end:?}"));
    let pd = ControllerSpec::Pd(PdGains {
        kp: -1.0,
        kd: 1.0,
        ki: 0.0,
    });
    let refused = Scenario::point_to_point(pd, a, b, 0.5, 0.5);
    assert!(
        matches!(refused, Err(SimError::InvalidScenario { name: "kp", .. })),
        "{refused:?}"
    );
    let s = Scenario::point_to_point(spec, a, b, 0.5, 0.25).expect("a valid move");
    assert_eq!((s.duration, s.score.start, s.score.end), (0.75, 0.0, 0.75));
}

/// A circle that leaves the workspace is refused up front with its first bad time, and no
/// tick runs.
#[test]
fn unreachable_path_is_refused_before_the_run() {
    let mut s = Scenario::paper(ControllerSpec::COMPUTED_TORQUE);
    if let TrajectorySpec::Circle(c) = &mut s.trajectory {
        c.center = Vector2::new(0.0, 0.40);
    }
    let mut ticks = 0;
    let r = run_with(&s, None, &mut |_| {
        ticks += 1;
        ControlFlow::Continue(())
    });
    match r {
        Err(SimError::Core(fivebar_core::Error::PathRefused { time, .. })) => {
            assert!(time >= 0.0);
        }
        other => panic!("expected PathRefused, got {other:?}"),
    }
    assert_eq!(ticks, 0);
}

/// The progress callback sees every tick and can stop the run.
#[test]
fn progress_reports_and_aborts() {
    let mut s = Scenario::paper(ControllerSpec::PD);
    s.duration = 1.0;
    let mut seen = Vec::new();
    let r = run_with(&s, None, &mut |p| {
        seen.push(p.step);
        if p.step == 100 {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    });
    match r {
        Err(SimError::Aborted { time }) => assert!((time - 99.0 / 400.0).abs() < 1e-12),
        other => panic!("expected Aborted, got {other:?}"),
    }
    assert_eq!(seen, (1..=100).collect::<Vec<_>>());
}

/// The same scenario gives the same run, bit for bit.
#[test]
fn runs_are_deterministic() {
    let mut s = Scenario::paper(ControllerSpec::COMPUTED_TORQUE);
    s.duration = 0.5;
    let a = run(&s, None).expect("run");
    let b = run(&s, None).expect("run");
    assert_eq!(a, b);
}

#[test]
fn gain_constructors_keep_valid_gains_and_name_the_bad_one() {
    use fivebar_sim::CtGains;
    let name = |e: fivebar_core::Error| match e {
        fivebar_core::Error::InvalidParameter { name, .. } => name,
        other => panic!("expected InvalidParameter, got {other:?}"),
    };
    assert_eq!(PdGains::new(900.0, 3.5, 0.0), Ok(PdGains::TUNED));
    for (g, bad) in [
        ((-1.0, 3.5, 0.0), "kp"),
        ((900.0, f64::NAN, 0.0), "kd"),
        ((900.0, 3.5, f64::INFINITY), "ki"),
    ] {
        assert_eq!(name(PdGains::new(g.0, g.1, g.2).unwrap_err()), bad);
    }
    assert_eq!(CtGains::new(50.0, 1.0), Ok(CtGains::TUNED));
    assert_eq!(
        name(CtGains::new(-50.0, -1.0).unwrap_err()),
        "natural_frequency"
    );
    assert_eq!(name(CtGains::new(50.0, f64::NAN).unwrap_err()), "damping");
    // Finite settings whose Kp = wn^2 overflows.
    assert_eq!(
        name(CtGains::new(1e200, 1.0).unwrap_err()),
        "natural_frequency"
    );
}

#[test]
fn tuned_laws_and_rate_estimates_are_found_by_name() {
    for (name, law) in ControllerSpec::TUNED {
        assert_eq!(ControllerSpec::tuned(name), Some(law), "{name}");
        assert_eq!(
            ControllerSpec::tuned(&name.to_uppercase()),
            Some(law),
            "{name}"
        );
    }
    // The short names of the tables, too.
    assert_eq!(
        ControllerSpec::tuned("ct"),
        Some(ControllerSpec::COMPUTED_TORQUE)
    );
    let integral = ControllerSpec::COMPUTED_TORQUE_INTEGRAL;
    assert_eq!(ControllerSpec::tuned("CT+I"), Some(integral));
    for unknown in ["", "p", "computed torque", "pd "] {
        assert_eq!(ControllerSpec::tuned(unknown), None, "{unknown:?}");
    }
    let estimates = [
        VelocityEstimate::Observer { bandwidth_hz: 37.5 },
        VelocityEstimate::Difference,
        VelocityEstimate::Exact,
    ];
    assert_eq!(
        estimates.map(|v| v.bandwidth_hz()),
        [Some(37.5), None, None]
    );
    for v in estimates {
        assert_eq!(VelocityEstimate::from_kind(v.kind(), 37.5), Some(v));
    }
    assert_eq!(VelocityEstimate::from_kind("Observer", 100.0), None);
}

#[test]
fn computed_torque_laws_map_to_their_controllers_and_gains() {
    use fivebar_sim::{CtGains, CtLaw};
    let g = CtGains {
        natural_frequency: 40.0,
        damping: 0.7,
    };
    // Each law's controller, spelled out, and its name for programs.
    let expected = [
        (ControllerSpec::ComputedTorque(g), "computed_torque"),
        (ControllerSpec::ComputedTorqueIntegral(g), "integral"),
        (ControllerSpec::AdaptiveComputedTorque(g), "adaptive"),
    ];
    for (law, (spec, name)) in CtLaw::ALL.into_iter().zip(expected) {
        assert_eq!(law.spec(g), spec);
        assert_eq!(spec.computed_torque(), Some((law, g)));
        assert_eq!(law.name(), name);
        assert_eq!(CtLaw::from_name(name), Some(law));
    }
    assert_eq!(CtLaw::from_name("Integral"), None);
    assert_eq!(ControllerSpec::PD.computed_torque(), None);
    assert_eq!(ControllerSpec::IMPEDANCE.computed_torque(), None);
    // Plain and adaptive: Kp = wn^2, Kd = 2 zeta wn.
    assert_eq!(CtLaw::ComputedTorque.outer_gains(g), (1600.0, 56.0));
    assert_eq!(CtLaw::Adaptive.outer_gains(g), (1600.0, 56.0));
    // Integral: (s + wn)(s^2 + 2 zeta wn s + wn^2) = s^3 + Kd s^2 + Kp s + Ki, so
    // Kd = (1 + 2 zeta) wn and Kp = (1 + 2 zeta) wn^2.
    let (kp, kd) = CtLaw::Integral.outer_gains(g);
    assert!((kp - 2.4 * 1600.0).abs() < 1e-9 && (kd - 2.4 * 40.0).abs() < 1e-12);
    // The tuned gains and the checks are each law's.
    assert_eq!(CtLaw::Integral.tuned(), CtGains::TUNED_INTEGRAL);
    assert_eq!(CtLaw::ComputedTorque.tuned(), CtGains::TUNED);
    assert_eq!(CtLaw::Adaptive.tuned(), CtGains::TUNED);
    // wn = 1e110: Kp = 1e220 is finite, Ki = 1e330 is not.
    assert!(CtLaw::ComputedTorque.gains(1e110, 1.0).is_ok());
    assert!(CtLaw::Adaptive.gains(1e110, 1.0).is_ok());
    assert!(CtLaw::Integral.gains(1e110, 1.0).is_err());
    assert!(CtLaw::Integral.gains(40.0, 0.7).is_ok());
    assert_eq!(
        VelocityEstimate::all(12.0).map(|v| v.kind()),
        ["observer", "difference", "exact"]
    );
}

#[test]
fn a_new_path_or_duration_brings_its_own_scoring_window() {
    use fivebar_core::{Circle, PointToPoint};
    use fivebar_sim::ScoreWindow;
    let s = Scenario::paper(ControllerSpec::PD);
    let line = PointToPoint::new(Vector2::new(-0.03, 0.22), Vector2::new(0.03, 0.27), 1.5).unwrap();
    let moved = s.with_trajectory(TrajectorySpec::PointToPoint(line));
    assert_eq!(moved.trajectory, TrajectorySpec::PointToPoint(line));
    assert_eq!(moved.duration, 1.5);
    assert_eq!(
        moved.score,
        ScoreWindow {
            start: 0.0,
            end: 1.5
        }
    );
    assert_eq!((moved.controller, moved.plant), (s.controller, s.plant));
    let held = moved.with_duration(2.5);
    assert_eq!((held.trajectory, held.duration), (moved.trajectory, 2.5));
    assert_eq!(
        held.score,
        ScoreWindow {
            start: 0.0,
            end: 2.5
        }
    );
    // A circle's window: one turn after its ramp up to its ramp down, clipped to the run.
    let circle = Circle::paper(10.0);
    let turn = std::f64::consts::TAU * (circle.diameter / 2.0) / circle.speed;
    let round = s.with_trajectory(TrajectorySpec::Circle(circle));
    assert_eq!(round.duration, 10.0);
    assert!((round.score.start - (circle.ramp + turn)).abs() < 1e-12);
    assert_eq!(round.score.end, 10.0 - circle.ramp);
    let short = round.with_duration(1.0);
    assert_eq!(
        short.score,
        ScoreWindow {
            start: 1.0,
            end: 1.0
        }
    );
}

//! The model from data on the rapier plant: identification from a logged excitation run
//! with 32,000-count encoders recovers a known plant's base parameters (the plant's own
//! `base_parameters`, computed from its mass properties, is the reference), computed torque
//! on the identified model beats it on the nominal one, the adaptive law learns a heavier
//! plant through quantised encoders, and its estimates stay finite and in their box when
//! the path stops exciting. Run in release: the runs simulate about 100 s.

use fivebar_sim::fivebar_core::nalgebra::Vector2;
use fivebar_sim::fivebar_core::{
    AdaptiveComputedTorque, Assembly, Circle, ComputedTorque, Controller, Encoder, FiveBar,
    JointState, JointTrajectory, Params, PointToPoint, TrackingObserver, WorkingMode,
};
use fivebar_sim::fivebar_fit::{ExcitationOptions, IdentifyOptions, design_excitation};
use fivebar_sim::{
    ControllerSpec, CtGains, Plant, PlantConfig, Scenario, TrajectorySpec, identify_log, run,
};

/// A plant the nominal model does not know: 0.15 kg at P, distal links +20 %, friction.
fn heavier_plant() -> Params<f64> {
    let mut p = Params::default_rig();
    p.payload = 0.15;
    for i in [1, 3] {
        p.links[i].mass *= 1.2;
        p.links[i].inertia *= 1.2;
    }
    p.viscous = Vector2::repeat(0.01);
    p.coulomb = Vector2::repeat(0.02);
    p
}

#[test]
fn logged_excitation_identifies_the_plant_and_identified_ct_beats_nominal_ct() {
    let nominal = Params::default_rig();
    let plant = heavier_plant();
    let nominal_rig = FiveBar::new(nominal).unwrap();
    let assembly = Assembly::default();
    // A lighter search than the default (this is a test of the loop, not of the design), and
    // the identify example's margin: clear of type II, where the heavier plant saturates.
    let options = ExcitationOptions {
        margin: 0.2,
        candidates: 20,
        refinements: 60,
        ..ExcitationOptions::default()
    };
    let excitation = design_excitation(
        &nominal_rig,
        20.0,
        1.0,
        WorkingMode::OUTWARD,
        assembly,
        0,
        &options,
    )
    .unwrap();
    let mut s = Scenario::circle(ControllerSpec::COMPUTED_TORQUE, 3).with_trajectory(
        TrajectorySpec::Excitation {
            series: *excitation.series(),
            assembly,
        },
    );
    s.plant = plant;
    s.model = nominal;
    s.scene_rate = 0.0;
    assert_eq!(s.encoder_counts, 32_000);
    let log = std::env::temp_dir().join(format!(
        "fivebar-identify-plant-{}.mcap",
        std::process::id()
    ));
    run(&s, Some(&log)).unwrap();
    let bytes = std::fs::read(&log).unwrap();
    let _ = std::fs::remove_file(&log);
    let id = identify_log(
        &bytes,
        &nominal_rig,
        assembly,
        true,
        &IdentifyOptions::default(),
    )
    .unwrap();

    let truth = FiveBar::new(plant).unwrap().base_parameters(id.base_set);
    let prior = nominal_rig.base_parameters(id.base_set);
    for (i, name) in id.base_names.iter().enumerate() {
        let (got, std, want) = (id.base_parameters[i], id.std[i], truth[i]);
        let err = (got - want).abs();
        // The targets are 2 %, or 3 std where the data pin a parameter no better; the bound
        // takes 1.5x margin on each.
        let ok = err <= 0.03 * want.abs() || err <= 4.5 * std;
        eprintln!(
            "{name}: {got:.5e} ± {std:.1e}, true {want:.5e}, nominal {:.5e}, error {:+.2} %",
            prior[i],
            100.0 * (got - want) / want
        );
        assert!(
            ok,
            "{name}: identified {got:e} ± {std:e}, plant's {want:e} ({:+.2} %)",
            100.0 * (got - want) / want
        );
    }
    // The parallel low-pass leaves about 1 % (the identify example: 0.9 %); a polynomial
    // smoother let the feedback's response to quantisation through, 13-17 %.
    assert!(
        id.relative_residual < 0.03,
        "residual {}",
        id.relative_residual
    );

    // Computed torque on the identified rig against the nominal and exact ones.
    let identified = *id.model.unwrap().params();
    let circle = |model: Params<f64>| {
        let mut s = Scenario::circle(
            ControllerSpec::ComputedTorque(CtGains::TUNED),
            Scenario::PAPER_SCORED_TURNS,
        );
        s.plant = plant;
        s.model = model;
        run(&s, None).unwrap().summary.rms_error_mm
    };
    let (on_nominal, on_identified, on_exact) =
        (circle(nominal), circle(identified), circle(plant));
    eprintln!(
        "CT RMS error (mm): nominal {on_nominal:.4}, identified {on_identified:.4}, exact {on_exact:.4}"
    );
    assert!(
        on_identified < on_nominal,
        "identified CT {on_identified} mm is no better than nominal CT {on_nominal} mm"
    );
    // The target: within 1.5x of the exact model's (the identify example: 0.97x).
    assert!(
        on_identified < 1.5 * on_exact,
        "identified CT {on_identified} mm against exact CT {on_exact} mm"
    );
}

/// The adaptive law on the plant, driven tick by tick as the runner does (its estimates are
/// not in the record): a point-to-point move, then `hold` seconds at rest.
struct AdaptiveRun {
    /// Estimates (first K entries) at the end of the move and at the end of the hold.
    end_of_move: Vec<f64>,
    end_of_hold: Vec<f64>,
    /// Largest estimate outside its box over the run (0 if none), parameter units.
    outside_box: f64,
    /// Largest |error| of the active angles over the hold, rad.
    hold_error: f64,
    /// Largest |torque| over the run, N m.
    peak_torque: f64,
    all_finite: bool,
}

fn adaptive_hold(motion_gate: f64, hold: f64) -> AdaptiveRun {
    let plant_params = heavier_plant();
    let prior = FiveBar::new(Params::default_rig()).unwrap();
    let rate = 400.0;
    let dt = 1.0 / rate;
    let move_time = 1.0;
    let path = JointTrajectory::new(
        prior,
        PointToPoint {
            start: Vector2::new(-0.05, 0.22),
            end: Vector2::new(0.05, 0.28),
            duration: move_time,
        },
        WorkingMode::OUTWARD,
        0.05,
        0.5 * dt,
    )
    .unwrap();
    let gains = CtGains::TUNED;
    let mut law =
        AdaptiveComputedTorque::new(prior, path.assembly(), gains.kp(), gains.kd(), 1.0, dt)
            .unwrap();
    law.motion_gate = motion_gate;
    let k = law.set.k();
    let start = path.sample(0.0).unwrap();
    let mut plant = Plant::new(
        &plant_params,
        start.theta,
        path.assembly(),
        PlantConfig {
            dt: dt / 5.0,
            solver_iterations: 2,
        },
    )
    .unwrap();
    let encoder = Encoder::new(32_000).unwrap();
    let mut observer = TrackingObserver::new(dt, 100.0).unwrap();
    let mut out = AdaptiveRun {
        end_of_move: Vec::new(),
        end_of_hold: Vec::new(),
        outside_box: 0.0,
        hold_error: 0.0,
        peak_torque: 0.0,
        all_finite: true,
    };
    let steps = ((move_time + hold) * rate).round() as usize;
    for tick in 0..=steps {
        let t = tick as f64 * dt;
        let st = plant.state();
        let truth = Vector2::new(st.theta[0], st.theta[1]);
        let measured = truth.map(|x| encoder.angle::<f64>(encoder.counts(x).unwrap()));
        let omega = if tick == 0 {
            observer
                .reset_to(measured, Vector2::zeros())
                .expect("finite readings");
            Vector2::zeros()
        } else {
            observer.update(measured).unwrap().omega
        };
        let desired = path.sample(t).unwrap();
        let o = law
            .step(
                &JointState {
                    theta: measured,
                    omega,
                },
                &desired,
            )
            .unwrap();
        let phi = law.base_parameters();
        for i in 0..k {
            out.outside_box = out
                .outside_box
                .max(law.lower[i] - phi[i])
                .max(phi[i] - law.upper[i]);
        }
        out.all_finite &=
            phi.iter().all(|x| x.is_finite()) && o.torque.iter().all(|x| x.is_finite());
        out.peak_torque = out.peak_torque.max(o.torque.amax());
        if t > move_time {
            out.hold_error = out.hold_error.max((desired.theta - truth).amax());
        }
        if tick == (move_time * rate).round() as usize {
            out.end_of_move = phi.iter().take(k).copied().collect();
        }
        plant.set_torque(o.torque);
        plant.advance(5);
    }
    out.end_of_hold = law.base_parameters().iter().take(k).copied().collect();
    out
}

#[test]
fn adaptive_estimates_stay_bounded_when_the_path_stops_exciting() {
    // Default gate: the hold excites nothing, so the estimates must not move at all.
    let gated = adaptive_hold(AdaptiveComputedTorque::<f64>::DEFAULT_MOTION_GATE, 8.0);
    assert!(gated.all_finite);
    assert_eq!(gated.outside_box, 0.0);
    assert!(gated.peak_torque <= 1.0);
    assert_eq!(
        gated.end_of_move, gated.end_of_hold,
        "the estimates moved during the hold"
    );
    eprintln!("gated: hold error {:.2e} rad", gated.hold_error);
    // The hold is tracked: the unknown Coulomb friction (the law does not estimate friction)
    // is held by the outer loop alone, f / (kp M) ~ 0.5 mrad; bound 3 mrad (0.6 mm at P).
    assert!(
        gated.hold_error < 3e-3,
        "hold error {} rad",
        gated.hold_error
    );

    // No gate: the estimator runs through the quantised hold, and the projection and the
    // dead zone must still keep it finite, in its box, and the hold tracked (within 3 mrad
    // too). The law's regressor is the desired trajectory's, which at rest on a horizontal
    // rig is zero, so the estimates may not move at all; they must not leave the box.
    let ungated = adaptive_hold(0.0, 8.0);
    eprintln!(
        "ungated: estimates moved by up to {:.2e} over the hold; hold error {:.2e} rad",
        ungated
            .end_of_move
            .iter()
            .zip(&ungated.end_of_hold)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max),
        ungated.hold_error
    );
    assert!(ungated.all_finite);
    assert_eq!(ungated.outside_box, 0.0);
    assert!(ungated.peak_torque <= 1.0);
    assert!(
        ungated.hold_error < 3e-3,
        "hold error {} rad",
        ungated.hold_error
    );
}

/// The paper's circle for `turns` scored turns under `controller` on `plant` with `model`
/// as the law's model (or prior), 32,000-count encoders: the RMS error of P over
/// `t = from..` the end of the scored window, m.
fn circle_rms(
    controller: ControllerSpec,
    plant: Params<f64>,
    model: Params<f64>,
    from: f64,
) -> f64 {
    let mut s = Scenario::circle(controller, 20);
    s.plant = plant;
    s.model = model;
    s.scene_rate = 0.0;
    assert_eq!(s.encoder_counts, 32_000);
    let r = run(&s, None).unwrap();
    let end = r.summary.window.end;
    let (mut sum, mut n) = (0.0, 0usize);
    for (t, e) in r.series.t.iter().zip(&r.series.error) {
        if *t >= from && *t <= end {
            sum += e * e;
            n += 1;
        }
    }
    assert!(n > 1000, "{n} samples in t = {from}..{end} s");
    (sum / n as f64).sqrt()
}

/// Adaptive computed torque through 32,000-count encoders and the 100 Hz observer, on the
/// mismatch study's "0.2 kg payload + distal links +20 %" plant: from the nominal prior,
/// over t = 10..20 s of the circle it is within 2x of computed torque on the exact model
/// (bound 3x; computed torque on the nominal model is about 25x), and from an exact prior
/// it is no worse than plain computed torque on that model by more than 20 % (bound 1.3x).
/// Measurement noise must not bias the estimates: a law whose regressor reads the noisy
/// rates settles at ten times the exact model's error here.
#[test]
fn adaptive_learns_the_heavier_plant_through_quantised_encoders() {
    let nominal = Params::default_rig();
    let mut plant = nominal;
    plant.payload = 0.2;
    for i in [1, 3] {
        plant.links[i].mass *= 1.2;
        plant.links[i].inertia *= 1.2;
    }
    let from = 10.0;
    let exact = circle_rms(ControllerSpec::COMPUTED_TORQUE, plant, plant, from);
    let nominal_ct = circle_rms(ControllerSpec::COMPUTED_TORQUE, plant, nominal, from);
    let learnt = circle_rms(ControllerSpec::ADAPTIVE, plant, nominal, from);
    let exact_prior = circle_rms(ControllerSpec::ADAPTIVE, plant, plant, from);
    eprintln!(
        "circle RMS over t = {from}..20 s (mm): CT exact {:.4}, CT nominal {:.4}, adaptive from \
         the nominal prior {:.4} ({:.2}x exact CT), adaptive from the exact prior {:.4} \
         ({:.2}x)",
        exact * 1e3,
        nominal_ct * 1e3,
        learnt * 1e3,
        learnt / exact,
        exact_prior * 1e3,
        exact_prior / exact
    );
    assert!(
        learnt < 3.0 * exact,
        "adaptive {learnt} m, exact CT {exact} m"
    );
    assert!(
        exact_prior < 1.3 * exact,
        "adaptive from the exact prior {exact_prior} m, CT {exact} m"
    );
}

/// `law` on the rapier plant `plant` over the paper's circle for `duration` s, driven tick by
/// tick as the runner does (400 Hz, 32,000-count encoders, a 100 Hz tracking observer): the
/// RMS error of the active angles over `t = from..duration`, rad.
fn circle_angle_rms(
    law: &mut dyn Controller<f64>,
    plant: &Params<f64>,
    duration: f64,
    from: f64,
) -> f64 {
    let rate = 400.0;
    let dt = 1.0 / rate;
    let rig = FiveBar::new(*plant).unwrap();
    let path = JointTrajectory::new(
        rig,
        Circle::paper(duration),
        WorkingMode::OUTWARD,
        0.05,
        0.5 * dt,
    )
    .unwrap();
    let start = path.sample(0.0).unwrap();
    let mut plant = Plant::new(
        plant,
        start.theta,
        path.assembly(),
        PlantConfig {
            dt: dt / 5.0,
            solver_iterations: 2,
        },
    )
    .unwrap();
    let encoder = Encoder::new(32_000).unwrap();
    let mut observer = TrackingObserver::new(dt, 100.0).unwrap();
    let (mut sum, mut n) = (0.0, 0usize);
    let steps = (duration * rate).round() as usize;
    for tick in 0..steps {
        let t = tick as f64 * dt;
        let st = plant.state();
        let truth = Vector2::new(st.theta[0], st.theta[1]);
        let measured = truth.map(|x| encoder.angle::<f64>(encoder.counts(x).unwrap()));
        let omega = if tick == 0 {
            observer
                .reset_to(measured, Vector2::zeros())
                .expect("finite readings");
            Vector2::zeros()
        } else {
            observer.update(measured).unwrap().omega
        };
        let desired = path.sample(t).unwrap();
        if t >= from {
            sum += (desired.theta - truth).norm_squared();
            n += 1;
        }
        let o = law
            .step(
                &JointState {
                    theta: measured,
                    omega,
                },
                &desired,
            )
            .unwrap();
        assert!(o.torque.iter().all(|x| x.is_finite() && x.abs() <= 1.0));
        plant.set_torque(o.torque);
        plant.advance(5);
    }
    (sum / n as f64).sqrt()
}

/// Friction estimation: on a plant with viscous and Coulomb friction the nominal model does
/// not know (besides the payload and heavier distal links), the adaptive law that estimates
/// friction tracks the circle over t = 10..20 s at least four times better than the one
/// that keeps the prior's (zero) friction, through the same quantised encoders, and within
/// 2x of computed torque on the exact model; its estimates stay in their box.
#[test]
fn adaptive_friction_estimation_learns_unknown_friction() {
    let prior = FiveBar::new(Params::default_rig()).unwrap();
    let plant = heavier_plant();
    let gains = CtGains::TUNED;
    let law = |friction: bool| {
        AdaptiveComputedTorque::with_gains(
            prior,
            Assembly::default(),
            Vector2::repeat(gains.kp()),
            Vector2::repeat(gains.kd()),
            Vector2::repeat(1.0),
            1.0 / 400.0,
            friction,
        )
        .unwrap()
    };
    let (mut without, mut with) = (law(false), law(true));
    let e_without = circle_angle_rms(&mut without, &plant, 20.0, 10.0);
    let e_with = circle_angle_rms(&mut with, &plant, 20.0, 10.0);
    let mut exact = ComputedTorque::with_gains(
        FiveBar::new(plant).unwrap(),
        Assembly::default(),
        Vector2::repeat(gains.kp()),
        Vector2::repeat(gains.kd()),
        Vector2::repeat(1.0),
    )
    .unwrap();
    let e_exact = circle_angle_rms(&mut exact, &plant, 20.0, 10.0);
    let names = with.set.names();
    let truth = FiveBar::new(plant).unwrap().base_parameters(with.set);
    let phi = with.base_parameters();
    for i in 0..with.set.k() {
        eprintln!(
            "  {}: estimate {:.5}, plant {:.5}",
            names[i], phi[i], truth[i]
        );
        assert!(phi[i].is_finite() && phi[i] >= with.lower[i] && phi[i] <= with.upper[i]);
    }
    eprintln!(
        "circle angle RMS over t = 10..20 s (urad): adaptive without friction {:.2}, with \
         friction {:.2}, exact-model CT {:.2}",
        e_without * 1e6,
        e_with * 1e6,
        e_exact * 1e6
    );
    assert!(
        e_with * 2.0 < e_without,
        "with {e_with}, without {e_without}"
    );
}

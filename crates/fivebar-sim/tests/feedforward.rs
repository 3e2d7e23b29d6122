//! Open-loop feed-forward: the core's inverse dynamics along the paper's circle, applied to
//! the rapier plant with no feedback at all, makes it trace the circle closely; the same
//! with a slightly wrong model does not, so the agreement is the model's, not the
//! trajectory's.

use fivebar_core::{Circle, FiveBar, JointTrajectory, Params, WorkingMode};
use fivebar_sim::{Plant, PlantConfig};

/// The largest P error (m) over `seconds` of the paper's circle, torques from `model`,
/// plant from the default rig, held at 400 Hz; and the largest loop gap.
fn feedforward_error(model: Params<f64>, seconds: f64) -> (f64, f64) {
    let params = Params::default_rig();
    let model = FiveBar::new(model).expect("valid model");
    let path = JointTrajectory::new(
        model,
        Circle::paper(seconds),
        WorkingMode::OUTWARD,
        0.05,
        1e-3,
    )
    .expect("path accepted");
    let tick = 1.0 / 400.0;
    let start = path.sample(0.0).expect("start");
    let mut plant = Plant::new(
        &params,
        start.theta,
        path.assembly(),
        PlantConfig::default(),
    )
    .expect("plant builds");
    let substeps = (tick / PlantConfig::default().dt).round() as u32;
    let (mut worst, mut gap) = (0.0f64, 0.0f64);
    for k in 0..(seconds / tick).round() as usize {
        // The torque of the middle of the hold interval: the best single value for it.
        let d = path.sample((k as f64 + 0.5) * tick).expect("on path");
        let q = model
            .forward_kinematics(d.theta, path.assembly())
            .expect("assembles");
        plant.set_torque(
            model
                .inverse_dynamics(&q, d.omega, d.alpha)
                .expect("regular"),
        );
        plant.advance(substeps);
        let s = plant.state();
        worst = worst.max((path.task((k + 1) as f64 * tick).p - s.p).norm());
        gap = gap.max(s.gap);
    }
    (worst, gap)
}

/// Over 3 s (the speed ramp, two full turns and the ramp down) the open-loop plant stays
/// within 0.1 mm of the 100 mm circle (measured 0.044 mm); a model that forgets the rotor inertia (1e-4 kg m²
/// at each motor, a small share of the inertia it drives) misses by more than ten times as
/// much.
#[test]
fn inverse_dynamics_feedforward_traces_the_circle() {
    let (exact, gap) = feedforward_error(Params::default_rig(), 3.0);
    let wrong = Params {
        rotor: nalgebra::Vector2::zeros(),
        ..Params::default_rig()
    };
    let (off, _) = feedforward_error(wrong, 3.0);
    eprintln!(
        "open loop over 3 s: max P error {:.4} mm (exact model), {:.4} mm (no rotor inertia); gap {gap:.2e} m",
        exact * 1e3,
        off * 1e3
    );
    assert!(exact < 0.1e-3, "{:.4} mm", exact * 1e3);
    assert!(
        off > 10.0 * exact,
        "a wrong model should miss: {:.4} mm",
        off * 1e3
    );
    assert!(gap < 1e-6, "gap {gap:.2e} m");
}

//! The runner's task-space and sensor settings: an outside force on P held by the impedance
//! law (displacement F/K, estimate from the torques), a wall that only pushes, and encoders
//! with zero offsets (the law tracks the readings; the plant sits offset from them).

use fivebar_core::Compensation;
use fivebar_sim::{ControllerSpec, ForceField, ImpedanceGains, Scenario, run};
use nalgebra::Vector2;

/// P held at (0, 0.25) m for `hold` seconds after a short settle.
fn hold(controller: ControllerSpec, hold: f64) -> Scenario {
    let p = Vector2::new(0.0, 0.25);
    Scenario::point_to_point(controller, p, p, 0.25, hold).expect("a valid hold")
}

fn mean_after(v: &[f64], t: &[f64], from: f64) -> f64 {
    let xs: Vec<f64> = v
        .iter()
        .zip(t)
        .filter(|(_, t)| **t >= from)
        .map(|(x, _)| *x)
        .collect();
    xs.iter().sum::<f64>() / xs.len() as f64
}

/// A constant push on a spring at P settles at F/K along each axis (to 1 %), the record
/// holds the force, and the force estimated from the torques averages to it (to 3 %).
#[test]
fn impedance_holds_a_push_at_f_over_k() {
    let (kx, ky) = (800.0, 1500.0);
    let gains = ImpedanceGains {
        stiffness: [kx, ky],
        damping: [12.0, 12.0],
        compensation: Compensation::GravityFriction,
    };
    let f = Vector2::new(2.0, -3.0);
    let mut s = hold(ControllerSpec::Impedance(gains), 2.0);
    s.external_force = ForceField::Constant(f);
    let r = run(&s, None).expect("run");
    let x = &r.series;
    let settle = 1.2;
    // The push arrives as a step at t = 0; once settled the motors hold it unsaturated.
    assert!(
        (0..x.len())
            .filter(|k| x.t[*k] >= settle)
            .all(|k| !x.saturated1[k] && !x.saturated3[k])
    );
    let dx = mean_after(&x.p_x, &x.t, settle) - mean_after(&x.pd_x, &x.t, settle);
    let dy = mean_after(&x.p_y, &x.t, settle) - mean_after(&x.pd_y, &x.t, settle);
    assert!(
        (dx / (f.x / kx) - 1.0).abs() < 0.01,
        "dx = {dx}, F/K = {}",
        f.x / kx
    );
    assert!(
        (dy / (f.y / ky) - 1.0).abs() < 0.01,
        "dy = {dy}, F/K = {}",
        f.y / ky
    );
    // The first tick has not felt the force yet; every later one records it exactly.
    assert!(x.f_ext_x[1..].iter().all(|v| *v == f.x));
    assert!(x.f_ext_y[1..].iter().all(|v| *v == f.y));
    let ex = mean_after(&x.f_est_x, &x.t, settle);
    let ey = mean_after(&x.f_est_y, &x.t, settle);
    assert!(
        (Vector2::new(ex, ey) - f).norm() < 0.03 * f.norm(),
        "estimated ({ex}, {ey}) N against ({}, {}) N",
        f.x,
        f.y
    );
    // At rest the motors balance the push: their static force at P is minus it.
    let cx = mean_after(&x.f_cmd_x, &x.t, settle);
    let cy = mean_after(&x.f_cmd_y, &x.t, settle);
    assert!(
        (Vector2::new(cx, cy) + f).norm() < 0.03 * f.norm(),
        "({cx}, {cy})"
    );
}

/// A wall below P pushes only where P is inside it: zero force while P stays out, and a
/// force along the normal, never pulling, once a spring at P holds it inside.
#[test]
fn a_wall_pushes_only_inside() {
    let gains = ImpedanceGains {
        stiffness: [1000.0, 1000.0],
        damping: [10.0, 10.0],
        compensation: Compensation::GravityFriction,
    };
    let wall = |y: f64| ForceField::Wall {
        point: Vector2::new(0.0, y),
        normal: Vector2::new(0.0, 1.0),
        stiffness: 2000.0,
        damping: 0.0,
    };
    // The wall's surface 5 mm below the held point: never touched.
    let mut s = hold(ControllerSpec::Impedance(gains), 1.0);
    s.external_force = wall(0.245);
    let r = run(&s, None).expect("run");
    assert!(r.series.f_ext_y.iter().all(|v| *v == 0.0));
    // The surface 3 mm above it: P settles where the spring and the wall balance,
    // 1000 (y0 - y) = 2000 (y - yw) with y0 = 0.25, yw = 0.253, so y = 0.252.
    s.external_force = wall(0.253);
    let r = run(&s, None).expect("run");
    let x = &r.series;
    assert!(x.f_ext_x.iter().all(|v| *v == 0.0));
    assert!(x.f_ext_y.iter().all(|v| *v >= 0.0));
    let y = mean_after(&x.p_y, &x.t, 0.8);
    assert!((y - 0.252).abs() < 2e-5, "y = {y}");
    let fy = mean_after(&x.f_ext_y, &x.t, 0.8);
    assert!((fy - 2.0).abs() < 0.05, "wall force {fy} N");
}

/// Encoders zeroed elsewhere: the law tracks the readings, so the plant's angle is the
/// desired one plus the offset, and the record's readings are the true angles less it (to
/// a count).
#[test]
fn encoder_offsets_shift_the_plant_by_the_offset() {
    let offset = Vector2::new(0.004, -0.003);
    let mut s = hold(ControllerSpec::PD, 0.75);
    s.encoder_offset = offset;
    let r = run(&s, None).expect("run");
    let x = &r.series;
    let count = std::f64::consts::TAU / 32_000.0;
    for k in 0..x.len() {
        assert!((x.theta1[k] - x.theta1_meas[k] - offset.x).abs() <= 0.5 * count + 1e-12);
        assert!((x.theta3[k] - x.theta3_meas[k] - offset.y).abs() <= 0.5 * count + 1e-12);
    }
    // Without the offset the same run holds P on the desired point; with it, P is away by
    // about J·offset (a few mm), which is what calibration is for.
    let exact = run(&hold(ControllerSpec::PD, 0.75), None).expect("run");
    let last = x.len() - 1;
    assert!(exact.series.error[last] < 1e-4);
    assert!(x.error[last] > 5e-4, "error {}", x.error[last]);
}

/// The log carries the outside force: in the record's columns, and as an arrow at P in the
/// scene, along the force and 1 cm a newton long.
#[test]
fn the_scene_draws_the_outside_force() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
    let path = dir.join("pushed.mcap");
    let f = Vector2::new(0.0, -2.0);
    let mut s = hold(ControllerSpec::IMPEDANCE, 0.5);
    s.external_force = ForceField::Constant(f);
    run(&s, Some(&path)).expect("run");
    let bytes = std::fs::read(&path).expect("log");
    let mut arrows = 0;
    for m in mcap::read::MessageStream::new(&bytes).expect("stream") {
        let m = m.expect("message");
        if m.channel.topic != "/scene" {
            continue;
        }
        let v: serde_json::Value = serde_json::from_slice(&m.data).expect("JSON");
        for a in v["entities"][0]["arrows"].as_array().expect("arrows") {
            arrows += 1;
            let len = a["shaft_length"].as_f64().unwrap() + a["head_length"].as_f64().unwrap();
            assert!((len - 0.02).abs() < 1e-12, "length {len}");
            // Pointing down: a quarter turn clockwise about z.
            let (z, w) = (
                a["pose"]["orientation"]["z"].as_f64().unwrap(),
                a["pose"]["orientation"]["w"].as_f64().unwrap(),
            );
            assert!((2.0 * z.atan2(w) + std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        }
    }
    assert!(arrows > 10, "{arrows} arrows");
}

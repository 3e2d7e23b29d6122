//! The README's figures of the paper's experiment, pinned: `cargo run --release --example
//! circle` scores 8 turns and reports PD 0.0384, PID 0.0257 and CT 0.0091 mm RMS. The runner
//! (now the core's `Tick`, as a firmware runs it) must give each within ±15 % (results are
//! chaotic at the scale of single encoder counts, so a few per cent move with any change of
//! arithmetic), never saturate, and measure the error against the trajectory's own P.

use fivebar_core::{Circle, TaskTrajectory};
use fivebar_sim::{ControllerSpec, Scenario, TrajectorySpec, run};

fn pinned(controller: ControllerSpec, readme_mm: f64) {
    let s = Scenario::circle(controller, 8);
    let r = run(&s, None).expect("run");
    let m = r.summary;
    let (lo, hi) = (0.85 * readme_mm, 1.15 * readme_mm);
    assert!(
        (lo..=hi).contains(&m.rms_error_mm),
        "{}: {} mm RMS, README {readme_mm} (bounds {lo:.4}..{hi:.4})",
        controller.name(),
        m.rms_error_mm
    );
    assert_eq!(m.saturation_fraction, 0.0, "{}", controller.name());
    assert!(m.peak_torque < s.torque_limit);
    // The error is |P_d - P| with P_d the circle's own point at the tick.
    let TrajectorySpec::Circle(c) = s.trajectory else {
        panic!("a circle");
    };
    let c: Circle<f64> = c;
    let x = &r.series;
    for k in (0..x.len()).step_by(97) {
        let pd = c.sample(x.t[k]).p;
        assert_eq!((x.pd_x[k], x.pd_y[k]), (pd.x, pd.y));
        let e = ((pd.x - x.p_x[k]).powi(2) + (pd.y - x.p_y[k]).powi(2)).sqrt();
        assert!((e - x.error[k]).abs() <= 1e-15, "error at tick {k}");
    }
}

#[test]
fn pd_as_in_the_readme() {
    pinned(ControllerSpec::PD, 0.0384);
}

#[test]
fn pid_as_in_the_readme() {
    pinned(ControllerSpec::PID, 0.0257);
}

#[test]
fn computed_torque_as_in_the_readme() {
    pinned(ControllerSpec::COMPUTED_TORQUE, 0.0091);
}

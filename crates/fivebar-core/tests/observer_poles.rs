//! The tracking observer's poles are where its documentation puts them: for any bandwidth
//! and period, the estimation error of a parabola (which its constant-acceleration model
//! follows exactly, so the error evolves on its own) obeys the recurrence of a triple pole
//! at ξ = exp(-2π f dt), e[k+3] - 3ξ e[k+2] + 3ξ² e[k+1] - ξ³ e[k] = 0 (Cayley-Hamilton for
//! the error's 3x3 update). Any other gains, stable or not, break the recurrence.

use fivebar_core::TrackingObserver;
use nalgebra::Vector2;

#[test]
fn the_error_of_a_parabola_decays_as_a_triple_pole_at_the_bandwidth() {
    let mut worst = 0.0f64;
    for &(dt, bandwidth) in &[
        (0.0025, 100.0),
        (0.0025, 50.0),
        (0.0025, 20.0),
        (0.001, 150.0),
        (0.005, 30.0),
    ] {
        let xi = (-2.0 * std::f64::consts::PI * bandwidth * dt).exp();
        let truth = |k: usize| {
            let t = k as f64 * dt;
            Vector2::new(
                0.4 + 1.5 * t + 0.5 * 30.0 * t * t,
                -1.0 - 0.8 * t - 0.5 * 12.0 * t * t,
            )
        };
        let mut obs = TrackingObserver::new(dt, bandwidth).expect("valid");
        // Started wrong in angle and rate (and, as reset leaves it, in acceleration).
        obs.reset_to(
            truth(0) + Vector2::new(0.05, -0.03),
            Vector2::new(-0.5, 2.0),
        )
        .expect("finite");
        let mut angle = Vec::new();
        let mut rate = Vec::new();
        for k in 1..40 {
            let s = obs.update(truth(k)).expect("finite");
            let t = k as f64 * dt;
            angle.push(s.theta - truth(k));
            rate.push(s.omega - Vector2::new(1.5 + 30.0 * t, -0.8 - 12.0 * t));
        }
        for e in [&angle, &rate] {
            let scale = e.iter().map(|v| v.amax()).fold(0.0, f64::max);
            assert!(scale > 1e-6, "the error must not vanish at once");
            for k in 0..e.len() - 3 {
                let r = e[k + 3] - e[k + 2] * (3.0 * xi) + e[k + 1] * (3.0 * xi * xi)
                    - e[k] * (xi * xi * xi);
                let rel = r.amax() / scale;
                worst = worst.max(rel);
                assert!(
                    rel < 1e-9,
                    "dt {dt}, {bandwidth} Hz, k {k}: recurrence residual {rel:.2e} of the error"
                );
            }
        }
    }
    println!("[property] observer error on the triple-pole recurrence: worst residual {worst:.1e}");
}

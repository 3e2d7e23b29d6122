//! Sensor models: encoder counts and angles round trip, and the tracking observer follows a
//! parabola with no steady-state error and estimates rates from quantized angles better than
//! a backward difference does.

mod common;

use std::f64::consts::PI;

use common::{Rng, Worst, cases};
use fivebar_core::nalgebra::Vector2;
use fivebar_core::{
    Circle, Encoder, Error, FiveBar, JointTrajectory, TrackingObserver, WorkingMode,
};

/// counts(angle(n)) = n, and angle(counts(x)) is within half a count of x.
#[test]
fn encoder_round_trip() {
    let mut w = Worst::new("encoder |angle(counts(x)) - x| in counts", 0.5 + 1e-6);
    let mut rng = Rng::new(71);
    let enc = Encoder::default();
    assert_eq!(enc.counts_per_rev, 32_000);
    assert_eq!(enc.resolution::<f64>(), 2.0 * PI / 32_000.0);
    for _ in 0..cases() * 2 {
        let cpr = if rng.coin() {
            32_000
        } else {
            1 + rng.below(1 << 20) as u32
        };
        let e = Encoder::new(cpr).unwrap();
        let n = rng.uniform(-1e9, 1e9) as i64;
        assert_eq!(
            e.counts(e.angle::<f64>(n)).unwrap(),
            n,
            "f64 count {n} at {cpr}"
        );
        let n32 = rng.uniform(-1e5, 1e5) as i64;
        assert_eq!(
            e.counts(e.angle::<f32>(n32)).unwrap(),
            n32,
            "f32 count {n32} at {cpr}"
        );
        let x = rng.uniform(-1e3, 1e3);
        let back = e.angle::<f64>(e.counts(x).unwrap());
        w.record((back - x).abs() / e.resolution::<f64>(), || {
            format!("x = {x}, cpr {cpr}")
        });
    }
    assert!(matches!(
        Encoder::new(0),
        Err(Error::InvalidParameter {
            name: "counts_per_rev",
            ..
        })
    ));
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert!(matches!(enc.counts(bad), Err(Error::NonFinite { .. })));
        assert!(matches!(
            enc.counts(bad as f32),
            Err(Error::NonFinite { .. })
        ));
    }
    w.finish();
}

/// Fed exact samples of a parabola, the observer's angle, rate and acceleration converge to
/// the parabola's, with no steady-state lag.
#[test]
fn observer_tracks_a_parabola_without_steady_state_error() {
    let mut w = Worst::new(
        "observer on a parabola: final angle, rate, acceleration errors, relative",
        1e-9,
    );
    let mut rng = Rng::new(72);
    for _ in 0..cases() {
        let dt = 1.0 / rng.uniform(200.0, 2000.0);
        let bw = rng.uniform(0.02, 0.2) / dt;
        let c0 = rng.vec2(-3.0, 3.0);
        let c1 = rng.vec2(-20.0, 20.0);
        let c2 = rng.vec2(-200.0, 200.0);
        let mut obs = TrackingObserver::new(dt, bw).unwrap();
        // The triple pole at exp(-2π bw dt) decays by e^-60 in this many steps (plus a
        // margin for the polynomial factor of a repeated pole).
        let n = (60.0 / (2.0 * PI * bw * dt)) as usize + 60;
        let mut last = None;
        for k in 0..=n {
            let t = k as f64 * dt;
            last = Some((t, obs.update(c0 + c1 * t + c2 * (0.5 * t * t)).unwrap()));
        }
        let (t, est) = last.unwrap();
        let theta = c0 + c1 * t + c2 * (0.5 * t * t);
        let rate = c1 + c2 * t;
        let scale = rate.amax() + c2.amax() * dt + 1.0;
        let err = ((est.omega - rate).amax() / scale)
            .max((est.theta - theta).amax() / (theta.amax() + 1.0))
            .max((obs.acceleration() - c2).amax() / (c2.amax() + 1.0));
        w.record(err, || {
            format!("dt {dt}, bw {bw}, c = {c0:?} {c1:?} {c2:?}")
        });
    }
    assert!(matches!(
        TrackingObserver::<f64>::new(0.0, 50.0),
        Err(Error::InvalidParameter { name: "dt", .. })
    ));
    assert!(matches!(
        TrackingObserver::<f64>::new(0.01, f64::NAN),
        Err(Error::InvalidParameter {
            name: "bandwidth_hz",
            ..
        })
    ));
    let mut obs = TrackingObserver::<f64>::new(0.01, 5.0).unwrap();
    assert!(matches!(
        obs.update(Vector2::new(0.0, f64::NAN)),
        Err(Error::NonFinite { .. })
    ));
    w.finish();
}

/// RMS rate errors of the observer and of a backward difference of the quantized angles
/// against the true rate, after a settling time.
fn rate_errors(
    theta: impl Fn(f64) -> Vector2<f64>,
    omega: impl Fn(f64) -> Vector2<f64>,
    duration: f64,
) -> (f64, f64) {
    let dt = 1.0 / 400.0;
    let enc = Encoder::default();
    let read = |t: f64| theta(t).map(|a| enc.angle::<f64>(enc.counts(a).unwrap()));
    let mut obs = TrackingObserver::new(dt, 50.0).unwrap();
    let (mut so, mut sb, mut n) = (0.0, 0.0, 0);
    let mut prev = read(0.0);
    obs.update(prev).unwrap();
    let steps = (duration / dt) as usize;
    for k in 1..=steps {
        let t = k as f64 * dt;
        let m = read(t);
        let est = obs.update(m).unwrap();
        let bd = (m - prev) / dt;
        prev = m;
        // Skip the observer's start from rest.
        if t >= 0.25 {
            so += (est.omega - omega(t)).norm_squared();
            sb += (bd - omega(t)).norm_squared();
            n += 1;
        }
    }
    ((so / n as f64).sqrt(), (sb / n as f64).sqrt())
}

/// On smooth motions read through a 32,000-count encoder at 400 Hz, the observer's rate is
/// better than the backward difference (which lags half a sample and passes the full
/// quantization step through).
#[test]
fn observer_beats_backward_difference_on_quantized_angles() {
    let mut w = Worst::new("observer RMS rate error / backward-difference RMS", 0.7);
    let mut rng = Rng::new(73);
    for _ in 0..cases() / 2 {
        // Two sinusoids per joint, 0.2-3 Hz, amplitudes up to 1 rad.
        let amp: [f64; 4] = std::array::from_fn(|_| rng.uniform(0.05, 1.0));
        let f: [f64; 4] = std::array::from_fn(|_| 2.0 * PI * rng.uniform(0.2, 3.0));
        let ph: [f64; 4] = std::array::from_fn(|_| rng.uniform(-PI, PI));
        let th = |t: f64| {
            Vector2::new(
                amp[0] * (f[0] * t + ph[0]).sin() + amp[1] * (f[1] * t + ph[1]).sin(),
                amp[2] * (f[2] * t + ph[2]).sin() + amp[3] * (f[3] * t + ph[3]).sin(),
            )
        };
        let om = |t: f64| {
            Vector2::new(
                amp[0] * f[0] * (f[0] * t + ph[0]).cos() + amp[1] * f[1] * (f[1] * t + ph[1]).cos(),
                amp[2] * f[2] * (f[2] * t + ph[2]).cos() + amp[3] * f[3] * (f[3] * t + ph[3]).cos(),
            )
        };
        let (o, b) = rate_errors(th, om, 2.25);
        w.record(o / b, || format!("amp {amp:?} f {f:?}"));
    }
    // The paper circle's joint motion on the default rig.
    let rig = FiveBar::default_rig();
    let traj =
        JointTrajectory::new(rig, Circle::paper(3.0), WorkingMode::OUTWARD, 0.05, 1e-3).unwrap();
    let (o, b) = rate_errors(
        |t| traj.sample(t).unwrap().theta,
        |t| traj.sample(t).unwrap().omega,
        3.0,
    );
    eprintln!(
        "  paper circle: observer RMS rate error {o:.2e} rad/s, backward difference {b:.2e} rad/s"
    );
    w.record(o / b, || "paper circle".to_string());
    w.finish();
}

//! Sensors, trajectories and homing: Encoder, TrackingObserver (update, reset_to), Circle,
//! PointToPoint, JointTrajectory, FourierSeries and FourierTrajectory sampling,
//! wrap_angle / try_wrap_angle, and a Homing run, on fuzzed settings and readings.
#![no_main]

use fivebar_core::nalgebra::{RealField, Vector2};
use fivebar_core::{
    Assembly, Circle, Encoder, ExcitationCheck, FiveBar, FourierSeries, FourierTrajectory, Homing,
    HomingConfig, JointPath, JointTrajectory, MAX_HARMONICS, PointToPoint, TaskTrajectory,
    TrackingObserver, try_wrap_angle, wrap_angle, wrap_limit,
};
use fivebar_fuzz::{Finite, Input, both_precisions, ok, ok_ctx};
use libfuzzer_sys::fuzz_target;

/// At most this many samples in an up-front path check, so that a run stays fast (the
/// check is linear in duration / step by design).
const MAX_SAMPLES: f64 = 2000.0;

fn real_f64<T: RealField + Copy>(x: T) -> f64 {
    fivebar_core::nalgebra::try_convert(x).unwrap_or(f64::NAN)
}

fn angles<T: RealField + Copy>(inp: &mut Input) {
    let a: T = inp.real(0.0, 10.0);
    let w = wrap_angle(a);
    if a.is_finite() {
        assert!(w > -T::pi() && w <= T::pi(), "wrap_angle({a}) = {w}");
    }
    match try_wrap_angle(a) {
        Ok(w) => {
            assert!(
                w.is_finite() && w > -T::pi() && w <= T::pi(),
                "try_wrap_angle({a}) = {w}"
            );
            assert!(a.abs() <= wrap_limit::<T>());
        }
        Err(e) => {
            let _ = e.to_string();
        }
    }
}

fn encoder<T: RealField + Copy>(inp: &mut Input) {
    let n = if inp.bool() { inp.u32() } else { 32_000 };
    let Ok(enc) = Encoder::new(n) else { return };
    let r: T = enc.resolution();
    assert!(r.is_finite() && r > T::zero());
    let angle: T = inp.real(1.0, 10.0);
    if let Ok(c) = enc.counts(angle) {
        let back: T = enc.angle(c);
        assert!(back.is_finite(), "angle({c}) = {back}");
    }
    let _: T = enc.angle(inp.i64());
}

fn observer<T: RealField + Copy>(inp: &mut Input) {
    let Ok(mut o) = TrackingObserver::<T>::new(inp.real(0.0025, 0.9), inp.real(100.0, 0.9)) else {
        return;
    };
    for _ in 0..16 {
        if !inp.more() {
            break;
        }
        if inp.byte() % 8 == 0 {
            let r = o.reset_to(inp.vec2([1.0, 2.0], 1.0), inp.rates());
            if let Err(e) = r {
                let _ = e.to_string();
            }
        } else {
            ok(
                "TrackingObserver::update",
                o.update(inp.vec2([1.0, 2.0], 1.0)),
            );
        }
        assert!(
            o.acceleration().finite(),
            "observer acceleration {:?}",
            o.acceleration()
        );
    }
}

fn task_paths<T: RealField + Copy>(inp: &mut Input) {
    let circle = Circle {
        center: inp.vec2([0.0, 0.25], 0.3),
        diameter: inp.real(0.1, 0.9),
        speed: inp.real(0.3142, 0.9),
        start_phase: inp.real(-1.5708, 2.0),
        ramp: inp.real(0.5, 0.9),
        duration: inp.real(2.0, 0.9),
    };
    let p2p = PointToPoint {
        start: inp.vec2([0.0, 0.25], 0.3),
        end: inp.vec2([0.05, 0.22], 0.3),
        duration: inp.real(1.0, 0.9),
    };
    let _ = circle.rate();
    for _ in 0..4 {
        let t: T = inp.real(0.7, 2.0);
        let _ = circle.sample(t);
        let _ = p2p.sample(t);
    }
    let Ok(rig) = FiveBar::<T>::new(inp.params()) else {
        return;
    };
    let step: T = inp.real(0.01, 0.9);
    let mode = inp.mode();
    let margin: T = inp.real(0.05, 0.9);
    // The check walks duration / step samples: keep a run short.
    let samples = |d: T| real_f64(d) / real_f64(step);
    if inp.bool() {
        if samples(circle.duration) <= MAX_SAMPLES {
            if let Ok(j) = JointTrajectory::new(rig, circle, mode, margin, step) {
                sample_path(inp, &j);
            }
        }
    } else if samples(p2p.duration) <= MAX_SAMPLES {
        if let Ok(j) = JointTrajectory::new(rig, p2p, mode, margin, step) {
            sample_path(inp, &j);
        }
    }
}

fn sample_path<T: RealField + Copy, P: JointPath<T>>(inp: &mut Input, path: &P) {
    let _ = (path.duration(), path.mode(), path.assembly());
    for _ in 0..8 {
        if !inp.more() {
            break;
        }
        let t: T = inp.real(0.5, 2.0);
        ok("JointPath::sample", path.sample(t));
        let _ = path.task(t);
    }
}

fn fourier<T: RealField + Copy>(inp: &mut Input) {
    let Ok(rig) = FiveBar::<T>::new(inp.params()) else {
        return;
    };
    let home = [1.2093, 1.9323];
    let mut s = FourierSeries::at_rest(
        inp.vec2(home, 0.3),
        inp.real(1.2566, 0.9),
        inp.real(5.0, 0.9),
        inp.real(1.0, 0.9),
    );
    for l in 0..MAX_HARMONICS {
        if inp.bool() {
            s.sin[l] = inp.vec2([0.0, 0.0], 0.05);
            s.cos[l] = inp.vec2([0.0, 0.0], 0.05);
        }
    }
    if let Err(e) = s.validate() {
        let _ = e.to_string();
    }
    for _ in 0..4 {
        let _ = s.eval(inp.real(1.0, 3.0));
    }
    let mut check = ExcitationCheck::new(inp.real(1.0, 0.9));
    check.margin = inp.real(0.05, 0.9);
    check.torque_share = inp.real(0.6, 0.9);
    check.step = inp.real(0.01, 0.9);
    if real_f64(s.duration) / real_f64(check.step) > MAX_SAMPLES {
        return;
    }
    let mode = inp.mode();
    let asm = if inp.bool() {
        Assembly::Negative
    } else {
        Assembly::Positive
    };
    if let Ok(f) = FourierTrajectory::new(rig, s, mode, asm, check) {
        let _ = (f.series(), f.rig(), f.check());
        for _ in 0..4 {
            ok(
                "FourierTrajectory::configuration",
                f.configuration(inp.real(1.0, 3.0)),
            );
        }
        for _ in 0..8 {
            if !inp.more() {
                break;
            }
            let t: T = inp.real(0.5, 2.0);
            let ctx = || (t, s, check, mode, asm, *rig.params());
            ok_ctx("FourierTrajectory::sample", ctx, f.sample(t));
            let _ = f.task(t);
        }
    }
}

fn homing<T: RealField + Copy>(inp: &mut Input) {
    let mut cfg = HomingConfig::new(
        inp.vec2([-0.5, 3.5], 1.0),
        [inp.sign(), inp.sign()],
        inp.real(0.2, 0.9),
    );
    if inp.bool() {
        cfg.speed = inp.real(0.3, 0.9);
        cfg.kp = inp.real(4.0, 0.9);
        cfg.kd = inp.real(0.05, 0.9);
        cfg.stall_ticks = u32::from(inp.byte());
        cfg.still_tolerance = inp.real(4e-4, 0.9);
        cfg.backoff = inp.real(0.05, 0.9);
        cfg.timeout = inp.real(30.0, 0.9);
        cfg.compliance = inp.real::<T>(0.0, 0.01).abs();
    }
    let Ok(mut h) = Homing::new(cfg) else { return };
    let mut reading: Vector2<T> = inp.vec2([0.0, 0.0], 1.0);
    for _ in 0..64 {
        if !inp.more() {
            break;
        }
        // Mostly small moves, so that stalls (equal readings) happen.
        match inp.byte() % 4 {
            0 => reading = inp.vec2([0.0, 0.0], 1.0),
            1 => {}
            _ => reading += inp.vec2([0.0, 0.0], 1e-3),
        }
        let dt: T = inp.real(0.0025, 0.9);
        match h.step(reading, dt) {
            Ok(o) => {
                assert!(o.torque.finite(), "homing torque {o:?}");
                let b = cfg.torque_bound;
                assert!(
                    o.torque.x.abs() <= b && o.torque.y.abs() <= b,
                    "homing {o:?}"
                );
                if let Some(off) = o.offsets {
                    assert!(off.finite(), "homing offsets {o:?}");
                }
            }
            Err(e) => {
                let _ = e.to_string();
            }
        }
        let _ = (h.phase(), h.offsets());
    }
}

fn run<T: RealField + Copy>(inp: &mut Input) {
    match inp.byte() % 6 {
        0 => angles::<T>(inp),
        1 => encoder::<T>(inp),
        2 => observer::<T>(inp),
        3 => task_paths::<T>(inp),
        4 => fourier::<T>(inp),
        _ => homing::<T>(inp),
    }
}

fuzz_target!(|data: &[u8]| {
    both_precisions!(data, run);
});

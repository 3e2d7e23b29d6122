//! The supervisor: transparent while nothing is wrong, each detector fires at the tick its
//! threshold predicts, the safe torque is the damping it documents, the law resumes after
//! the hold, and repeated faults latch a stop that only `reset` clears.

mod common;

use fivebar_core::nalgebra::Vector2;
use fivebar_core::{
    Controller, Error, Fault, JointPoint, JointState, Pd, Supervisor, SupervisorConfig,
    SupervisorMode,
};

const DT: f64 = 1.0 / 400.0;

fn pd() -> Pd<f64> {
    Pd::new(10.0, 0.5, 1.0, DT).unwrap()
}

fn config() -> SupervisorConfig<f64> {
    SupervisorConfig::new(DT, 1.0)
}

fn point(theta: Vector2<f64>, omega: Vector2<f64>) -> JointPoint<f64> {
    JointPoint {
        theta,
        omega,
        alpha: Vector2::zeros(),
    }
}

fn state(theta: Vector2<f64>, omega: Vector2<f64>) -> JointState<f64> {
    JointState { theta, omega }
}

/// The desired path: both joints at 1 rad/s from (0.3, 1.2).
fn desired(k: u32) -> JointPoint<f64> {
    let t = f64::from(k) * DT;
    point(Vector2::new(0.3 + t, 1.2 + t), Vector2::repeat(1.0))
}

/// A rig following the path `lag` rad behind, its reading changing every tick.
fn following(k: u32, lag: f64) -> JointState<f64> {
    let d = desired(k);
    state(d.theta - Vector2::repeat(lag), d.omega)
}

#[test]
fn transparent_while_nothing_is_wrong() {
    let mut bare = pd();
    let mut sup = Supervisor::new(pd(), config()).unwrap();
    for k in 0..2000 {
        let (m, d) = (following(k, 0.01), desired(k));
        assert_eq!(sup.step(&m, &d).unwrap(), bare.step(&m, &d).unwrap());
        let s = sup.status();
        assert_eq!(
            (s.mode, s.event, s.total_faults),
            (SupervisorMode::Normal, None, 0)
        );
    }
}

#[test]
fn a_jump_goes_safe_at_once_and_the_law_resumes_after_the_hold() {
    // A persistent 0.12 rad offset is a real tracking error by the reading (and saturates
    // this PD): widen those bounds so that only the jump and the rejoin are under test.
    let mut cfg = config();
    cfg.max_tracking_error = 0.2;
    cfg.saturation_ticks = 10_000;
    let mut sup = Supervisor::new(pd(), cfg).unwrap();
    for k in 0..10 {
        sup.step(&following(k, 0.0), &desired(k)).unwrap();
    }
    // Joint C jumps by 0.12 rad: more than 40 rad/s · 2.5 ms = 0.1 rad.
    let omega = Vector2::new(1.0, 30.0);
    // The caller's rate estimate spikes at the jump (30 rad/s at C), then settles.
    let jumped = |k: u32| {
        let m = following(k, 0.0);
        state(
            m.theta + Vector2::new(0.0, 0.12),
            if k == 10 { omega } else { m.omega },
        )
    };
    let out = sup.step(&jumped(10), &desired(10)).unwrap();
    assert_eq!(sup.status().event, Some(Fault::Jump { joint: 1 }));
    assert_eq!(sup.status().mode, SupervisorMode::Safe);
    // Damping only, -0.05 rad/s per N m s on the supervisor's own difference of the
    // readings: 1 rad/s at A, and zero across the jump at C (the 30 rad/s the caller's
    // estimate reports there is the glitch's, not motion).
    assert!(
        (out.torque - Vector2::new(-0.05, 0.0)).norm() < 1e-9,
        "{out:?}"
    );
    assert!(out.degraded && out.saturated == [false, false]);
    // A jump just under the bound is motion, not a fault.
    let mut calm = Supervisor::new(pd(), cfg).unwrap();
    calm.step(&following(0, 0.0), &desired(0)).unwrap();
    let m = following(1, 0.0);
    let nearly = state(m.theta + Vector2::new(0.099 - 0.0025, 0.0), m.omega);
    calm.step(&nearly, &desired(1)).unwrap();
    assert_eq!(calm.status().event, None);
    // The offset stays (a glitch that persists): no further jump, so after hold_ticks
    // clean ticks the law resumes, fresh, led back to the path from where the rig reads:
    // the target is the path less e0 (1 - s), s = 3x² - 2x³ over rejoin_ticks, e0 the
    // error at the resume (-0.12 rad at C).
    let resume = 10 + cfg.hold_ticks;
    let n = f64::from(cfg.rejoin_ticks);
    let span = n * DT;
    let e0 = Vector2::new(0.0, -0.12);
    for k in 11..resume + cfg.rejoin_ticks + 50 {
        let out = sup.step(&jumped(k), &desired(k)).unwrap();
        if k <= resume {
            // Safe for ticks 10..=10+hold (the hold's last tick still safe).
            assert_eq!(sup.status().mode, SupervisorMode::Safe, "{k}");
            assert!(out.degraded);
            continue;
        }
        assert_eq!(sup.status().mode, SupervisorMode::Normal, "{k}");
        let x = (f64::from(k - resume - 1) / n).min(1.0);
        let s = x * x * (3.0 - 2.0 * x);
        let ds = if x < 1.0 {
            6.0 * x * (1.0 - x) / span
        } else {
            0.0
        };
        let d = desired(k);
        let target = point(d.theta - e0 * (1.0 - s), d.omega + e0 * ds);
        let expected = pd().step(&jumped(k), &target).unwrap();
        assert!(
            (out.torque - expected.torque).norm() < 1e-9,
            "{k}: {out:?} vs {expected:?}"
        );
    }
    assert_eq!(sup.status().last_fault, Some(Fault::Jump { joint: 1 }));
}

#[test]
fn a_still_reading_is_stale_only_while_the_path_moves() {
    let cfg = config();
    let mut sup = Supervisor::new(pd(), cfg).unwrap();
    let stuck = state(Vector2::new(0.3, 1.2), Vector2::zeros());
    let mut found = None;
    for k in 0..100 {
        sup.step(&stuck, &desired(k)).unwrap();
        if let Some(f) = sup.status().event {
            found = Some((k, f));
            break;
        }
    }
    // Still since tick 0, so `stale_ticks` ticks still at tick 5; the path has moved
    // 0.0125 rad > 0.01 by then, and the error is under the tracking bound.
    assert_eq!(found, Some((cfg.stale_ticks, Fault::Stale { joint: 0 })));
    // At rest on a path at rest, a still reading is no fault.
    let mut rest = Supervisor::new(pd(), cfg).unwrap();
    let held = point(Vector2::new(0.3, 1.2), Vector2::zeros());
    for _ in 0..1000 {
        rest.step(&stuck, &held).unwrap();
        assert_eq!(rest.status().event, None);
    }
    // Still for long, but on a path at rest: no stale stretch to resynchronise from, so a
    // move past the jump bound is a jump.
    let moved = state(stuck.theta + Vector2::new(0.15, 0.0), Vector2::zeros());
    rest.step(&moved, &held).unwrap();
    assert_eq!(rest.status().event, Some(Fault::Jump { joint: 0 }));
}

/// The stale test's threshold on values exact in binary (dt = 1/256 s, the path at
/// 1 rad/s: 1/256 rad a period; `stale_motion` four periods of it): a still reading is
/// stale once the path has moved more than `stale_motion` since the reading last changed,
/// not when it has moved exactly that much.
#[test]
fn a_still_reading_is_stale_only_past_the_stale_motion() {
    let dt = 1.0 / 256.0;
    let mut cfg = SupervisorConfig::new(dt, 1.0);
    cfg.stale_ticks = 2;
    cfg.stale_motion = 4.0 * dt;
    let mut sup = Supervisor::new(Pd::new(10.0, 0.5, 1.0, dt).unwrap(), cfg).unwrap();
    let stuck = state(Vector2::new(0.5, 1.0), Vector2::zeros());
    let mut found = None;
    for k in 0..20u32 {
        let t = f64::from(k) * dt;
        let d = point(Vector2::new(0.5 + t, 1.0 + t), Vector2::repeat(1.0));
        sup.step(&stuck, &d).unwrap();
        if let Some(f) = sup.status().event {
            found = Some((k, f));
            break;
        }
    }
    // At tick 4 the path is exactly stale_motion away; at tick 5 past it.
    assert_eq!(found, Some((5, Fault::Stale { joint: 0 })));
}

/// In safe mode the stale detector is off, but its stretch still counts: a reading that
/// stuck while the path moved on and then reads again, past the jump bound, is where the
/// rig now is (a resynchronisation), not a second fault.
#[test]
fn a_reading_back_from_a_stale_stretch_in_safe_mode_is_no_jump() {
    let mut cfg = config();
    cfg.max_tracking_error = 0.5;
    cfg.saturation_ticks = 10_000;
    let mut sup = Supervisor::new(pd(), cfg).unwrap();
    for k in 0..10 {
        sup.step(&following(k, 0.0), &desired(k)).unwrap();
    }
    let shifted = |k: u32| {
        let m = following(k, 0.0);
        state(m.theta + Vector2::new(0.0, 0.12), m.omega)
    };
    sup.step(&shifted(10), &desired(10)).unwrap();
    assert_eq!(sup.status().event, Some(Fault::Jump { joint: 1 }));
    // A sticks at its tick-10 reading for 50 ticks (the path moves 0.125 rad meanwhile).
    let stuck_at = shifted(10).theta.x;
    for k in 11..61 {
        let mut m = shifted(k);
        m.theta.x = stuck_at;
        sup.step(&m, &desired(k)).unwrap();
        assert_eq!(sup.status().event, None, "{k}");
        assert_eq!(sup.status().mode, SupervisorMode::Safe, "{k}");
    }
    assert!((shifted(61).theta.x - stuck_at).abs() > cfg.max_rate * DT);
    sup.step(&shifted(61), &desired(61)).unwrap();
    assert_eq!(sup.status().event, None);
    assert_eq!(sup.status().total_faults, 1);
}

/// The same on values exact in binary (dt = 1/256 s, the path at 1 rad/s, `stale_motion`
/// 16 periods of it): the stretch is stale, and the reading's return no jump, only if the
/// path moved more than `stale_motion` while the reading stuck; exactly that much leaves
/// the return a jump.
#[test]
fn a_stale_stretch_in_safe_mode_needs_the_path_past_the_stale_motion() {
    let dt = 1.0 / 256.0;
    let mut cfg = SupervisorConfig::new(dt, 1.0);
    cfg.stale_motion = 16.0 * dt;
    cfg.max_tracking_error = 0.5;
    let bound = cfg.max_rate * dt;
    let path = |k: u32| {
        let t = f64::from(k) * dt;
        point(Vector2::new(0.5 + t, 1.0 + t), Vector2::repeat(1.0))
    };
    for (n, second_jump) in [(16, true), (17, false)] {
        let mut sup = Supervisor::new(Pd::new(10.0, 0.5, 1.0, dt).unwrap(), cfg).unwrap();
        for k in 0..10 {
            let d = path(k);
            sup.step(&state(d.theta, d.omega), &d).unwrap();
        }
        let shifted = |k: u32| state(path(k).theta + Vector2::new(0.0, 0.2), path(k).omega);
        sup.step(&shifted(10), &path(10)).unwrap();
        assert_eq!(sup.status().event, Some(Fault::Jump { joint: 1 }));
        let stuck_at = shifted(10).theta.x;
        for k in 11..10 + n {
            let mut m = shifted(k);
            m.theta.x = stuck_at;
            sup.step(&m, &path(k)).unwrap();
            assert_eq!(sup.status().event, None, "{n}: {k}");
        }
        let mut back = shifted(10 + n);
        back.theta.x = stuck_at + 0.2;
        assert!(0.2 > bound);
        sup.step(&back, &path(10 + n)).unwrap();
        let want = second_jump.then_some(Fault::Jump { joint: 0 });
        assert_eq!(sup.status().event, want, "path moved {n} periods");
    }
}

#[test]
fn tracking_error_past_the_bound_for_long_enough() {
    let cfg = config();
    let mut sup = Supervisor::new(Pd::new(1.0, 0.0, 1.0, DT).unwrap(), cfg).unwrap();
    let mut found = None;
    for k in 0..200 {
        // 0.15 rad behind on both joints: over the 0.1 rad bound, torque 0.15 N m (no
        // saturation), the reading changes every tick (not stale).
        sup.step(&following(k, 0.15), &desired(k)).unwrap();
        if let Some(f) = sup.status().event {
            found = Some((k, f));
            break;
        }
    }
    // Past the bound from tick 0: the 40th such tick is tick 39.
    assert_eq!(
        found,
        Some((cfg.tracking_ticks - 1, Fault::Tracking { joint: 0 }))
    );
}

/// The tracking bound on values exact in binary (dt = 1/256 s, the path at 1 rad/s, the
/// bound 1/8 rad): an error of exactly the bound is tolerated for ever, one 1/256 rad past
/// it is a fault after `tracking_ticks`.
#[test]
fn tracking_error_at_the_bound_is_tolerated() {
    let dt = 1.0 / 256.0;
    let mut cfg = SupervisorConfig::new(dt, 1.0);
    cfg.max_tracking_error = 0.125;
    for (lag, want) in [
        (0.125, None),
        (0.125 + dt, Some((cfg.tracking_ticks - 1, 0))),
    ] {
        let mut sup = Supervisor::new(Pd::new(1.0, 0.0, 1.0, dt).unwrap(), cfg).unwrap();
        let mut found = None;
        for k in 0..200u32 {
            let t = f64::from(k) * dt;
            let d = point(Vector2::new(0.5 + t, 1.0 + t), Vector2::repeat(1.0));
            sup.step(&state(d.theta - Vector2::repeat(lag), d.omega), &d)
                .unwrap();
            if let Some(f) = sup.status().event {
                found = Some((k, f));
                break;
            }
        }
        let want = want.map(|(k, j)| (k, Fault::Tracking { joint: j }));
        assert_eq!(found, want, "lag {lag}");
    }
}

#[test]
fn saturation_for_long_enough() {
    let cfg = config();
    let mut sup = Supervisor::new(Pd::new(100.0, 0.0, 1.0, DT).unwrap(), cfg).unwrap();
    let mut found = None;
    for k in 0..200 {
        // 0.05 rad behind: 5 N m asked of a 1 N m motor, the error under the bound.
        sup.step(&following(k, 0.05), &desired(k)).unwrap();
        if let Some(f) = sup.status().event {
            found = Some((k, f));
            break;
        }
    }
    assert_eq!(
        found,
        Some((cfg.saturation_ticks - 1, Fault::Saturation { motor: 0 }))
    );
}

#[test]
fn repeated_faults_latch_a_stop_that_only_reset_clears() {
    let cfg = config();
    let mut sup = Supervisor::new(pd(), cfg).unwrap();
    // A reading that glitches by 0.12 rad (over the 0.1 rad jump bound) on and off every
    // 10 ticks: each edge is a jump, none with a clean hold between.
    let glitchy = |k: u32| {
        let m = following(k, 0.0);
        let on = (k / 10) % 2 == 1;
        state(
            m.theta + Vector2::new(if on { 0.12 } else { 0.0 }, 0.0),
            m.omega,
        )
    };
    let mut faults = 0;
    let mut k = 0;
    while sup.status().mode != SupervisorMode::Stopped && k < 10_000 {
        sup.step(&glitchy(k), &desired(k)).unwrap();
        faults += u32::from(sup.status().event.is_some());
        k += 1;
    }
    assert_eq!(faults, cfg.max_faults);
    assert_eq!(k, 10 * cfg.max_faults + 1);
    assert_eq!(sup.status().recent_faults, cfg.max_faults);
    // Stopped: zero torque whatever comes, even good readings, for as long as it runs.
    for j in 0..2000 {
        let out = sup.step(&following(k + j, 0.0), &desired(k + j)).unwrap();
        assert_eq!(out.torque, Vector2::zeros());
        assert_eq!(sup.status().mode, SupervisorMode::Stopped);
    }
    sup.reset();
    assert_eq!(sup.status().mode, SupervisorMode::Normal);
    assert_eq!(sup.status().total_faults, 0);
    let out = sup.step(&following(0, 0.01), &desired(0)).unwrap();
    assert_eq!(out, pd().step(&following(0, 0.01), &desired(0)).unwrap());
}

/// Faults with clean stretches of the law between them shorter than `forgive_ticks` still
/// add up: the third latches the stop.
#[test]
fn faults_between_short_clean_runs_latch_a_stop() {
    let mut cfg = config();
    cfg.max_tracking_error = 0.5;
    cfg.saturation_ticks = 10_000;
    let mut sup = Supervisor::new(pd(), cfg).unwrap();
    // The reading steps by 0.12 rad (a jump) every `period` ticks: each step is followed by
    // the hold and then 20 ticks of the law, well under `forgive_ticks`.
    let period = cfg.hold_ticks + 21;
    assert!(20 < cfg.forgive_ticks);
    let read = |k: u32| {
        let on = (k / period) % 2 == 1;
        following(k, if on { 0.12 } else { 0.0 })
    };
    let mut faults = Vec::new();
    let mut k = 0;
    while sup.status().mode != SupervisorMode::Stopped && k < 10 * period {
        sup.step(&read(k), &desired(k)).unwrap();
        if sup.status().event.is_some() {
            faults.push((k, sup.status().recent_faults));
        }
        k += 1;
    }
    let want: Vec<_> = (1..=cfg.max_faults).map(|n| (n * period, n)).collect();
    assert_eq!(faults, want);
    assert_eq!(sup.status().mode, SupervisorMode::Stopped);
}

#[test]
fn clean_running_forgives_earlier_faults() {
    let cfg = config();
    let mut sup = Supervisor::new(pd(), cfg).unwrap();
    // The reading follows the path 0.06 rad behind, or ahead while `on`: a step of
    // 0.12 rad between them, a tracking error within bounds either way.
    let read = |k: u32, on: bool| following(k, if on { -0.06 } else { 0.06 });
    let mut k = 0;
    sup.step(&read(k, false), &desired(k)).unwrap();
    // Faults one after another (the glitch on, then off after the hold), each followed by
    // a run long enough to forgive it: the count of recent faults never passes 1.
    for round in 0..10u32 {
        let on = round % 2 == 0;
        k += 1;
        sup.step(&read(k, on), &desired(k)).unwrap();
        assert_eq!(
            sup.status().event,
            Some(Fault::Jump { joint: 0 }),
            "round {round}"
        );
        assert_eq!(sup.status().recent_faults, 1, "round {round}");
        for _ in 0..(cfg.hold_ticks + cfg.forgive_ticks + 1) {
            k += 1;
            sup.step(&read(k, on), &desired(k)).unwrap();
            assert_eq!(sup.status().event, None, "round {round}, tick {k}");
        }
        assert_eq!(sup.status().mode, SupervisorMode::Normal);
    }
    assert_eq!(sup.status().total_faults, 10);
    assert_ne!(sup.status().mode, SupervisorMode::Stopped);
}

#[test]
fn bad_config_and_input_are_errors() {
    let mut c = config();
    c.max_rate = f64::NAN;
    assert!(matches!(
        Supervisor::new(pd(), c),
        Err(Error::InvalidParameter {
            name: "max_rate",
            ..
        })
    ));
    for bad in [0.0, -1.0, f64::INFINITY] {
        let mut c = config();
        c.stale_motion = bad;
        assert!(matches!(
            Supervisor::new(pd(), c),
            Err(Error::InvalidParameter {
                name: "stale_motion",
                ..
            })
        ));
    }
    let mut c = config();
    c.hold_ticks = 0;
    assert!(matches!(
        Supervisor::new(pd(), c),
        Err(Error::InvalidParameter {
            name: "hold_ticks",
            ..
        })
    ));
    let mut c = config();
    c.damping = Vector2::new(-1.0, 0.0);
    assert!(matches!(
        Supervisor::new(pd(), c),
        Err(Error::InvalidParameter {
            name: "damping",
            ..
        })
    ));
    let mut sup = Supervisor::new(pd(), config()).unwrap();
    let bad = state(Vector2::new(f64::NAN, 0.0), Vector2::zeros());
    assert!(matches!(
        sup.step(&bad, &desired(0)),
        Err(Error::NonFinite { .. })
    ));
    assert_eq!(sup.status().total_faults, 0);
}

#[test]
fn works_in_f32_and_names_its_faults() {
    let mut sup = Supervisor::new(
        Pd::<f32>::new(10.0, 0.5, 1.0, 1.0 / 400.0).unwrap(),
        SupervisorConfig::new(1.0 / 400.0, 1.0),
    )
    .unwrap();
    let d = JointPoint::<f32> {
        theta: Vector2::new(0.3, 1.2),
        omega: Vector2::zeros(),
        alpha: Vector2::zeros(),
    };
    let m = JointState {
        theta: d.theta,
        omega: Vector2::zeros(),
    };
    sup.step(&m, &d).unwrap();
    let jumped = JointState {
        theta: d.theta + Vector2::new(0.2, 0.0),
        ..m
    };
    sup.step(&jumped, &d).unwrap();
    assert_eq!(sup.status().event, Some(Fault::Jump { joint: 0 }));
    assert_eq!(Fault::Jump { joint: 0 }.to_string(), "angle jump at A");
    assert_eq!(Fault::Stale { joint: 1 }.to_string(), "stale reading at C");
    assert_eq!(
        Fault::Saturation { motor: 1 }.to_string(),
        "saturation of motor C"
    );
    let codes = [
        Fault::Jump { joint: 0 }.code(),
        Fault::Stale { joint: 0 }.code(),
        Fault::Tracking { joint: 0 }.code(),
        Fault::Saturation { motor: 0 }.code(),
    ];
    assert_eq!(codes, [1, 2, 3, 4]);
    let modes = [
        SupervisorMode::Normal.code(),
        SupervisorMode::Safe.code(),
        SupervisorMode::Stopped.code(),
    ];
    assert_eq!(modes, [0, 1, 2]);
}

/// A law that returns zero torque and keeps the state and desired point it was last given.
#[derive(Debug, Clone, Copy, Default)]
struct Spy {
    seen: Option<JointPoint<f64>>,
    measured: Option<JointState<f64>>,
    steps: u32,
}

impl Controller<f64> for Spy {
    fn step(
        &mut self,
        m: &JointState<f64>,
        d: &JointPoint<f64>,
    ) -> Result<fivebar_core::ControlOutput<f64>, Error> {
        self.seen = Some(*d);
        self.measured = Some(*m);
        self.steps += 1;
        Pd::new(0.0, 0.0, 1.0, DT)
            .unwrap()
            .step(&state(d.theta, d.omega), d)
    }
    fn reset(&mut self) {}
}

/// The rejoin target, angle, rate and acceleration, against the smoothstep's closed forms:
/// `θ = θ_d - e0 (1 - s)`, `ω = ω_d + e0 ṡ`, `α = α_d + e0 s̈`, `s = 3x² - 2x³`.
#[test]
fn rejoin_target_matches_the_smoothstep() {
    // The offset stays, a tracking error by the reading: widen that bound.
    let mut cfg = config();
    cfg.max_tracking_error = 0.5;
    let mut sup = Supervisor::new(Spy::default(), cfg).unwrap();
    let accel = |k: u32| JointPoint {
        alpha: Vector2::new(2.0, -3.0),
        ..desired(k)
    };
    sup.step(&following(0, 0.0), &accel(0)).unwrap();
    let off = Vector2::new(0.05, -0.07);
    // A step of 0.05 at A (under the 0.1 rad bound) and -0.12 at C (over it).
    let read = |k: u32| {
        state(
            following(k, 0.0).theta + off + Vector2::new(0.0, -0.05),
            Vector2::repeat(1.0),
        )
    };
    sup.step(&read(1), &accel(1)).unwrap();
    assert_eq!(sup.status().event, Some(Fault::Jump { joint: 1 }));
    let resume = 1 + cfg.hold_ticks;
    let e0 = -(off + Vector2::new(0.0, -0.05));
    let n = f64::from(cfg.rejoin_ticks);
    let span = n * DT;
    let mut checked = 0;
    for k in 2..resume + cfg.rejoin_ticks + 5 {
        sup.step(&read(k), &accel(k)).unwrap();
        if k <= resume {
            continue;
        }
        let seen = sup.inner().seen.unwrap();
        let d = accel(k);
        let x = (f64::from(k - resume - 1) / n).min(1.0);
        let (s, ds, dds) = if x < 1.0 {
            (
                x * x * (3.0 - 2.0 * x),
                6.0 * x * (1.0 - x) / span,
                (6.0 - 12.0 * x) / (span * span),
            )
        } else {
            (1.0, 0.0, 0.0)
        };
        assert!(
            (seen.theta - (d.theta - e0 * (1.0 - s))).norm() < 1e-12,
            "{k}"
        );
        assert!((seen.omega - (d.omega + e0 * ds)).norm() < 1e-9, "{k}");
        assert!((seen.alpha - (d.alpha + e0 * dds)).norm() < 1e-6, "{k}");
        checked += 1;
    }
    assert!(checked > 160);
}

/// A stuck encoder at A: stale after `stale_ticks`, then the law runs blind on A (its
/// reading and rate replaced by the path's, C's left alone), degraded, until A's reading
/// moves again; that move, 0.15 rad at once (past the jump bound), is a resynchronisation:
/// no jump, the law back in normal mode on the real readings and the path itself.
#[test]
fn a_stale_joint_runs_on_the_path_until_its_reading_returns() {
    let cfg = config();
    let mut sup = Supervisor::new(Spy::default(), cfg).unwrap();
    let stuck_at = following(0, 0.0).theta.x;
    let read = |k: u32, stuck: bool| {
        let m = following(k, 0.0);
        let mut theta = m.theta;
        if stuck {
            theta.x = stuck_at;
        }
        state(theta, Vector2::new(if stuck { 0.0 } else { 1.0 }, 1.0))
    };
    let back = 60;
    let mut blind = 0;
    for k in 0..back {
        let out = sup.step(&read(k, true), &desired(k)).unwrap();
        let st = *sup.status();
        if k < cfg.stale_ticks {
            assert_eq!((st.mode, st.event), (SupervisorMode::Normal, None), "{k}");
            continue;
        }
        if k == cfg.stale_ticks {
            assert_eq!(st.event, Some(Fault::Stale { joint: 0 }));
        } else {
            assert_eq!(st.event, None, "{k}");
        }
        assert_eq!(st.mode, SupervisorMode::Blind, "{k}");
        assert!(out.degraded);
        let m = sup.inner().measured.unwrap();
        let d = desired(k);
        assert_eq!((m.theta.x, m.omega.x), (d.theta.x, d.omega.x), "{k}");
        assert_eq!((m.theta.y, m.omega.y), (read(k, true).theta.y, 1.0), "{k}");
        assert_eq!(sup.inner().seen.unwrap(), d);
        blind += 1;
    }
    assert_eq!(blind, back - cfg.stale_ticks);
    // A reads again, 0.15 rad from where it stuck.
    assert!((read(back, false).theta.x - stuck_at).abs() > cfg.max_rate * DT);
    for k in back..back + 300 {
        let out = sup.step(&read(k, false), &desired(k)).unwrap();
        assert_eq!(sup.status().event, None, "{k}");
        assert_eq!(sup.status().mode, SupervisorMode::Normal, "{k}");
        assert!(!out.degraded);
        assert_eq!(sup.inner().measured.unwrap(), read(k, false));
        assert_eq!(sup.inner().seen.unwrap(), desired(k));
    }
    assert_eq!(sup.status().total_faults, 1);
}

/// While A is bridged, C's reading sticks too: once C is stale it is bridged as well (both
/// readings and rates the path's), without a second fault.
#[test]
fn a_second_stale_joint_is_bridged_too() {
    let cfg = config();
    let mut sup = Supervisor::new(Spy::default(), cfg).unwrap();
    let start = following(0, 0.0).theta;
    let read = |k: u32| {
        let m = following(k, 0.0);
        let c = if k >= 20 {
            following(20, 0.0).theta.y
        } else {
            m.theta.y
        };
        state(Vector2::new(start.x, c), m.omega)
    };
    for k in 0..60 {
        sup.step(&read(k), &desired(k)).unwrap();
        if k > cfg.stale_ticks {
            assert_eq!(sup.status().mode, SupervisorMode::Blind, "{k}");
        }
    }
    assert_eq!(sup.status().total_faults, 1);
    let m = sup.inner().measured.unwrap();
    let d = desired(59);
    assert_eq!((m.theta, m.omega), (d.theta, d.omega));
}

/// A reading that never comes back: blind for `max_blind_ticks`, then stopped (latched,
/// zero torque), the stale joint named.
#[test]
fn a_stale_reading_that_never_returns_stops_the_rig() {
    let cfg = config();
    let mut sup = Supervisor::new(pd(), cfg).unwrap();
    let stuck = |k: u32| {
        let m = following(k, 0.0);
        state(Vector2::new(m.theta.x, 1.2), m.omega)
    };
    let mut k = 0;
    while sup.status().mode != SupervisorMode::Stopped && k < 10_000 {
        sup.step(&stuck(k), &desired(k)).unwrap();
        k += 1;
    }
    // Stale at tick `stale_ticks`, blind from there for `max_blind_ticks` steps.
    assert_eq!(k, cfg.stale_ticks + cfg.max_blind_ticks + 1);
    assert_eq!(sup.status().event, Some(Fault::Stale { joint: 1 }));
    assert_eq!(sup.status().total_faults, 2);
    for j in 0..100 {
        let out = sup.step(&following(k + j, 0.0), &desired(k + j)).unwrap();
        assert_eq!(out.torque, Vector2::zeros());
    }
}

/// Steps the caller skipped (a tick that refused its input does not call its law): the path
/// moved on 100 periods and the readings with it, 0.25 rad, far past the jump bound. Not a
/// jump: the law runs on as it would bare (the same torque as an unsupervised law fed the
/// same steps), and while it catches up the tracking detector is off for `rejoin_ticks`.
/// The same readings with the path not having moved on are a jump.
#[test]
fn readings_across_missed_steps_are_a_resynchronisation_not_a_jump() {
    let cfg = config();
    let mut sup = Supervisor::new(Pd::new(1.0, 0.0, 1.0, DT).unwrap(), cfg).unwrap();
    let mut bare = Pd::new(1.0, 0.0, 1.0, DT).unwrap();
    for k in 0..10 {
        let (m, d) = (following(k, 0.0), desired(k));
        assert_eq!(sup.step(&m, &d).unwrap(), bare.step(&m, &d).unwrap());
    }
    // After the gap the rig reads 0.15 rad behind the path (past the tracking bound), and
    // stays so for longer than `tracking_ticks`, under `rejoin_ticks`.
    let gap = 100;
    for k in 10 + gap..10 + gap + 2 * cfg.tracking_ticks {
        let (m, d) = (following(k, 0.15), desired(k));
        assert_eq!(sup.step(&m, &d).unwrap(), bare.step(&m, &d).unwrap(), "{k}");
        assert_eq!(sup.status().event, None, "{k}");
        assert_eq!(sup.status().mode, SupervisorMode::Normal);
    }
    assert!(2 * cfg.tracking_ticks < cfg.rejoin_ticks);
    // Without the gap in the path, the same jump in the readings is one.
    let mut seq = Supervisor::new(pd(), cfg).unwrap();
    for k in 0..10 {
        seq.step(&following(k, 0.0), &desired(k)).unwrap();
    }
    let jumped = state(following(10 + gap, 0.0).theta, Vector2::repeat(1.0));
    seq.step(&jumped, &desired(10)).unwrap();
    assert_eq!(seq.status().event, Some(Fault::Jump { joint: 0 }));
}

/// The gap test's threshold, on values exact in binary (dt = 1/256 s, max_rate = 32 rad/s:
/// jump bound 0.125 rad, a quarter of it 0.03125; the path at 16 rad/s moves 0.0625 a
/// period, which the trapezoid from its rates predicts exactly): a path that moves past
/// that prediction by more than a quarter of the jump bound is a gap, and the reading's
/// move of 0.2 rad there is no jump; by exactly a quarter or less it is one.
#[test]
fn a_gap_is_a_path_ahead_of_its_rates_by_more_than_a_quarter_of_the_jump_bound() {
    let dt = 1.0 / 256.0;
    let mut cfg = SupervisorConfig::new(dt, 1.0);
    cfg.max_rate = 32.0;
    let quarter = 0.25 * cfg.max_rate * dt;
    assert_eq!(quarter, 0.03125);
    let path = |k: u32, ahead: f64| {
        let t = f64::from(k) * dt;
        point(
            Vector2::new(0.5 + 16.0 * t + ahead, 1.0 + 16.0 * t),
            Vector2::repeat(16.0),
        )
    };
    for (ahead, jump) in [
        (0.0, true),
        (0.8 * quarter, true),
        (quarter, true),
        (1.2 * quarter, false),
    ] {
        let mut sup = Supervisor::new(Pd::new(10.0, 0.5, 1.0, dt).unwrap(), cfg).unwrap();
        for k in 0..10 {
            let d = path(k, 0.0);
            sup.step(&state(d.theta, d.omega), &d).unwrap();
            assert_eq!(sup.status().event, None, "{ahead}: tick {k}");
        }
        let d = path(10, ahead);
        let m = state(path(9, 0.0).theta + Vector2::new(0.2, 0.0625), d.omega);
        sup.step(&m, &d).unwrap();
        let want = jump.then_some(Fault::Jump { joint: 0 });
        assert_eq!(sup.status().event, want, "path ahead by {ahead}");
    }
}

/// A law at its limit for longer than `saturation_ticks` while its error shrinks (a motor
/// back after a dropout, catching up) is left alone; the same with the error holding is a
/// stall (`saturation_for_long_enough`).
#[test]
fn saturation_while_gaining_ground_is_recovery() {
    let cfg = config();
    let mut sup = Supervisor::new(Pd::new(100.0, 0.0, 1.0, DT).unwrap(), cfg).unwrap();
    for k in 0..2 * cfg.saturation_ticks {
        // From 0.09 rad behind, gaining 0.2 mrad a tick: over 0.01 rad (1 N m at Kp 100)
        // all along, under the tracking bound.
        let lag = 0.09 - 2e-4 * f64::from(k);
        let out = sup.step(&following(k, lag), &desired(k)).unwrap();
        assert!(out.saturated[0], "{k}");
        assert_eq!(sup.status().event, None, "{k}");
    }
}

/// Whatever the readings do (jumps, stale stretches, gaps in the path, NaN refused), every
/// torque is finite and within the limit, and the supervisor never panics.
#[test]
fn torques_stay_finite_and_limited_under_any_readings() {
    let mut rng = common::Rng::new(0x5afe);
    let cfg = config();
    let law = Pd::with_gains(
        Vector2::repeat(400.0),
        Vector2::repeat(5.0),
        Vector2::repeat(50.0),
        Vector2::repeat(1.0),
        DT,
    )
    .unwrap();
    for case in 0..common::cases().min(200) {
        let mut sup = Supervisor::new(law, cfg).unwrap();
        let mut k = 0u32;
        let mut held = following(0, 0.0);
        for _ in 0..600 {
            k += if rng.below(50) == 0 {
                1 + rng.below(200) as u32
            } else {
                1
            };
            let mut m = following(k, rng.uniform(-0.2, 0.2) * f64::from(u8::from(rng.coin())));
            match rng.below(20) {
                0 => m.theta.x += rng.uniform(-3.0, 3.0),
                1 => m.theta = held.theta,
                2 => m.omega = rng.vec2(-1e3, 1e3),
                3 => m.theta.y = f64::NAN,
                _ => {}
            }
            if rng.below(10) == 0 {
                held = m;
            }
            match sup.step(&m, &desired(k)) {
                Ok(out) => {
                    assert!(
                        out.torque.iter().all(|t| t.is_finite() && t.abs() <= 1.0),
                        "case {case}, tick {k}: {out:?}"
                    );
                }
                Err(e) => assert!(matches!(e, Error::NonFinite { .. }), "{e}"),
            }
        }
    }
}

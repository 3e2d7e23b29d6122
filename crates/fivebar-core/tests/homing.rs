//! Homing on two independent motor inertias with spring hard stops (a plant written here,
//! not the core's model): the offsets come back within one encoder count once the stop's
//! compliance is modelled, the torque never leaves its bound, a missing stop times out, and
//! bad settings and readings get their errors.

mod common;

use common::{Rng, Worst};
use fivebar_core::nalgebra::Vector2;
use fivebar_core::{Encoder, Error, Homing, HomingConfig, HomingPhase, Sign};

/// Two rotors of inertia `j` with viscous damping `b`, each with a one-sided spring stop of
/// stiffness `k` and damping `cs` (while in contact) at `stop` on the side `dir`;
/// integrated by semi-implicit Euler in substeps.
struct Rotors {
    theta: Vector2<f64>,
    omega: Vector2<f64>,
    j: f64,
    b: f64,
    k: f64,
    cs: f64,
    stop: Option<Vector2<f64>>,
    dir: [f64; 2],
}

impl Rotors {
    fn advance(&mut self, tau: Vector2<f64>, dt: f64) {
        let n = 20;
        let h = dt / n as f64;
        for _ in 0..n {
            for i in 0..2 {
                let mut t = tau[i] - self.b * self.omega[i];
                if let Some(s) = self.stop {
                    let pen = (self.theta[i] - s[i]) * self.dir[i];
                    if pen > 0.0 {
                        t -= self.dir[i] * self.k * pen + self.cs * self.omega[i];
                    }
                }
                self.omega[i] += t / self.j * h;
                self.theta[i] += self.omega[i] * h;
            }
        }
    }
}

fn run(
    rng: &mut Rng,
    with_stops: bool,
    compliance_known: bool,
) -> (Result<Vector2<f64>, Error>, f64, usize) {
    let enc = Encoder::default();
    let dir = [
        if rng.coin() {
            Sign::Positive
        } else {
            Sign::Negative
        },
        if rng.coin() {
            Sign::Positive
        } else {
            Sign::Negative
        },
    ];
    let start = rng.vec2(-1.0, 1.0);
    let stop =
        start + Vector2::new(dir[0].value::<f64>(), dir[1].value::<f64>()) * rng.uniform(0.1, 0.4);
    let offset = rng.vec2(-3.0, 3.0);
    let k = 200.0;
    let mut plant = Rotors {
        theta: start,
        omega: Vector2::zeros(),
        j: 1e-3,
        b: 1e-3,
        k,
        // Half of critical damping in contact: 2 ζ sqrt(k j).
        cs: (k * 1e-3_f64).sqrt(),
        stop: with_stops.then_some(stop),
        dir: [dir[0].value(), dir[1].value()],
    };
    let bound = 0.05;
    let mut cfg = HomingConfig::new(stop, dir, bound);
    cfg.timeout = 5.0;
    if compliance_known {
        cfg.compliance = 1.0 / k;
    }
    let mut homing = Homing::new(cfg).unwrap();
    let dt = 1.0 / 400.0;
    let mut max_tau: f64 = 0.0;
    for tick in 0..100_000 {
        let read = |x: f64| enc.angle::<f64>(enc.counts(x).unwrap());
        let reading = Vector2::new(
            read(plant.theta.x - offset.x),
            read(plant.theta.y - offset.y),
        );
        let out = match homing.step(reading, dt) {
            Ok(o) => o,
            Err(e) => return (Err(e), max_tau, tick),
        };
        assert!(out.torque.iter().all(|t| t.is_finite()));
        max_tau = max_tau.max(out.torque.amax());
        if out.phase == HomingPhase::Done {
            let found = out.offsets.unwrap();
            return (Ok(found - offset), max_tau, tick);
        }
        plant.advance(out.torque, dt);
    }
    panic!("homing neither finished nor failed");
}

#[test]
fn recovers_the_offsets_within_one_count() {
    let count = Encoder::default().resolution::<f64>();
    let mut rng = Rng::new(7);
    let mut known = Worst::new("offset error with the compliance modelled, counts", 1.0);
    let mut rigid = Worst::new("offset error, compliance ignored, counts", 2.0);
    let mut tau = Worst::new("largest torque / bound", 1.0);
    for case in 0..20 {
        for (compliance, w) in [(true, &mut known), (false, &mut rigid)] {
            let (res, max_tau, _) = run(&mut rng, true, compliance);
            let err = res.unwrap();
            w.record(err.amax() / count, || format!("case {case}: {err:?}"));
            tau.record(max_tau / 0.05, || format!("case {case}"));
        }
    }
    // Ignoring it costs bound / k = 0.05 / 200 = 2.5e-4 rad = 1.27 counts.
    assert!(rigid.worst() > 1.0, "{}", rigid.worst());
    known.finish();
    rigid.finish();
    tau.finish();
}

#[test]
fn a_missing_stop_times_out_cleanly() {
    let mut rng = Rng::new(8);
    let (res, max_tau, ticks) = run(&mut rng, false, false);
    match res {
        Err(Error::HomingTimeout { motor, elapsed }) => {
            assert_eq!(motor, 0);
            assert!(elapsed > 5.0 && elapsed < 5.1, "{elapsed}");
            assert!(
                !Error::HomingTimeout { motor, elapsed }
                    .to_string()
                    .is_empty()
            );
        }
        other => panic!("expected a timeout, got {other:?}"),
    }
    assert!(max_tau <= 0.05);
    assert!(ticks > 1000);
}

/// A run that approaches with motor A in direction `s` (C's stop the other way), the given
/// gains, and no stall within the test.
fn approach(s: Sign, kp: f64, kd: f64) -> (Homing<f64>, HomingConfig<f64>) {
    let mut cfg = HomingConfig::new(Vector2::new(1.0, -1.0), [s, Sign::Negative], 0.05);
    cfg.kp = kp;
    cfg.kd = kd;
    cfg.stall_ticks = u32::MAX;
    (Homing::new(cfg).unwrap(), cfg)
}

#[test]
fn the_approach_reference_ramps_at_the_speed() {
    // A reading that stays put: the reference of A moves s speed dt a tick from it, C's
    // stays, and the (unsaturated) torque is kp times that lead.
    let dt = 0.0025;
    let th0 = Vector2::new(0.2, -0.3);
    for s in [Sign::Positive, Sign::Negative] {
        let (mut h, cfg) = approach(s, 1.0, 0.0125);
        for k in 1..=10 {
            let out = h.step(th0, dt).unwrap();
            let want = s.value::<f64>() * f64::from(k) * cfg.speed * dt * cfg.kp;
            assert!(
                (out.torque.x - want).abs() < 1e-12 && out.torque.y == 0.0,
                "{s:?} tick {k}: {:?}, want [{want}, 0]",
                out.torque
            );
            assert_eq!(out.phase, HomingPhase::Approach(0));
        }
    }
}

#[test]
fn the_reference_leads_a_stalled_reading_by_twice_the_saturating_error() {
    // With kp = 50 the lead bound 2 bound / kp is 2e-3 rad: the ramp (7.5e-4 rad a tick)
    // reaches it on the third tick and stops there, 20 ticks would take it 1.5e-2 ahead.
    // A reading then moving by lead + speed dt - bound / (2 kp) leaves the reference
    // bound / (2 kp) ahead: half the bound, unsaturated (kd = 0).
    let dt = 0.0025;
    let th0 = Vector2::new(0.2, -0.3);
    for s in [Sign::Positive, Sign::Negative] {
        let (mut h, cfg) = approach(s, 50.0, 0.0);
        let sv = s.value::<f64>();
        let bound = cfg.torque_bound;
        let lead = 2.0 * bound / cfg.kp;
        for _ in 0..20 {
            let out = h.step(th0, dt).unwrap();
            assert!(out.torque.x.abs() <= bound);
        }
        let x = lead + cfg.speed * dt - 0.5 * bound / cfg.kp;
        let out = h.step(th0 + Vector2::new(sv * x, 0.0), dt).unwrap();
        assert!(
            (out.torque.x - sv * 0.5 * bound).abs() < 1e-9,
            "{s:?}: {}, want {}",
            out.torque.x,
            sv * 0.5 * bound
        );
    }
}

#[test]
fn after_a_stall_the_reference_backs_off_at_the_speed_to_the_target() {
    // A reading held still stalls A once the push is at the bound for `stall_ticks`; the
    // reference then restarts at the reading and moves -s speed dt a tick (torque -kp
    // times that) until it is `backoff` behind, where it stops and C's approach starts.
    let dt = 0.0025;
    let th0 = Vector2::new(0.2, -0.3);
    for s in [Sign::Positive, Sign::Negative] {
        let (_, mut cfg) = approach(s, 1.0, 0.0);
        cfg.stall_ticks = 5;
        cfg.backoff = 0.01;
        let mut h = Homing::new(cfg).unwrap();
        let sv = s.value::<f64>();
        let mut ticks = 0;
        while h.phase() == HomingPhase::Approach(0) {
            h.step(th0, dt).unwrap();
            ticks += 1;
            assert!(ticks < 1000, "{s:?}: no stall");
        }
        assert_eq!(h.phase(), HomingPhase::BackOff(0));
        // 0.01 / (0.3 * 0.0025) = 13.3: 13 ticks of ramp, the 14th lands on the target.
        for k in 1..=14 {
            let out = h.step(th0, dt).unwrap();
            let (want, phase) = if k < 14 {
                (-sv * f64::from(k) * cfg.speed * dt, HomingPhase::BackOff(0))
            } else {
                (-sv * cfg.backoff, HomingPhase::Approach(1))
            };
            assert!(
                (out.torque.x - want * cfg.kp).abs() < 1e-12 && out.phase == phase,
                "{s:?} tick {k}: {:?} {:?}, want {} {phase:?}",
                out.torque,
                out.phase,
                want * cfg.kp
            );
        }
    }
}

#[test]
fn the_rate_term_is_kd_times_the_differenced_reading() {
    // C holds its starting angle: a reading that moves d in one tick gives
    // -kp d - kd d / dt (unsaturated).
    let dt = 0.0025;
    let th0 = Vector2::new(0.2, -0.3);
    let (mut h, cfg) = approach(Sign::Positive, 1.0, 0.0125);
    h.step(th0, dt).unwrap();
    let d = 1e-3;
    let out = h.step(th0 + Vector2::new(0.0, d), dt).unwrap();
    let want = -cfg.kp * d - cfg.kd * d / dt;
    assert!(
        (out.torque.y - want).abs() < 1e-12,
        "{}, want {want}",
        out.torque.y
    );
}

#[test]
fn an_approach_may_last_exactly_the_timeout() {
    // dt = 0.25 s and timeout = 1 s are exact: the fourth tick ends at the timeout (the
    // longest approach allowed), the fifth is past it.
    let mut cfg = HomingConfig::new(Vector2::new(1.0, 1.0), [Sign::Positive; 2], 0.05);
    cfg.timeout = 1.0;
    let mut h = Homing::new(cfg).unwrap();
    for _ in 0..4 {
        assert_eq!(
            h.step(Vector2::zeros(), 0.25).unwrap().phase,
            HomingPhase::Approach(0)
        );
    }
    assert_eq!(
        h.step(Vector2::zeros(), 0.25),
        Err(Error::HomingTimeout {
            motor: 0,
            elapsed: 1.25
        })
    );
}

#[test]
fn after_a_failure_every_step_fails() {
    let mut cfg = HomingConfig::new(Vector2::new(1.0, 1.0), [Sign::Positive; 2], 0.05);
    cfg.timeout = 0.01;
    let mut h = Homing::new(cfg).unwrap();
    let mut failed = None;
    for _ in 0..10 {
        if let Err(e) = h.step(Vector2::zeros(), 0.0025) {
            failed = Some(e);
            break;
        }
    }
    let e = failed.expect("timeout");
    assert_eq!(h.phase(), HomingPhase::Failed);
    assert_eq!(h.step(Vector2::zeros(), 0.0025), Err(e));
    assert_eq!(h.offsets(), None);
}

#[test]
fn bad_settings_and_readings_are_refused() {
    let good = HomingConfig::new(
        Vector2::new(1.0, -1.0),
        [Sign::Positive, Sign::Negative],
        0.05,
    );
    // Every bound documented as > 0 refuses 0 itself.
    let cases: [(&str, HomingConfig<f64>); 9] = [
        ("speed", HomingConfig { speed: 0.0, ..good }),
        ("kp", HomingConfig { kp: 0.0, ..good }),
        (
            "torque_bound",
            HomingConfig {
                torque_bound: 0.0,
                ..good
            },
        ),
        (
            "timeout",
            HomingConfig {
                timeout: 0.0,
                ..good
            },
        ),
        (
            "kp",
            HomingConfig {
                kp: f64::NAN,
                ..good
            },
        ),
        (
            "torque_bound",
            HomingConfig {
                torque_bound: -1.0,
                ..good
            },
        ),
        (
            "timeout",
            HomingConfig {
                timeout: f64::INFINITY,
                ..good
            },
        ),
        (
            "stall_ticks",
            HomingConfig {
                stall_ticks: 0,
                ..good
            },
        ),
        (
            "stop_angle_C",
            HomingConfig {
                stop_angle: Vector2::new(0.0, f64::NAN),
                ..good
            },
        ),
    ];
    for (name, cfg) in cases {
        match Homing::new(cfg) {
            Err(Error::InvalidParameter { name: n, .. }) => assert_eq!(n, name),
            other => panic!("{name}: {other:?}"),
        }
    }
    let mut h = Homing::new(good).unwrap();
    assert!(matches!(
        h.step(Vector2::new(f64::NAN, 0.0), 0.0025),
        Err(Error::NonFinite { .. })
    ));
    assert!(matches!(
        h.step(Vector2::zeros(), 0.0),
        Err(Error::InvalidParameter { name: "dt", .. })
    ));
    // Absurd but finite readings: angles past the wrap limit are refused; up to it the
    // torque is still bounded and finite.
    for r in [Vector2::new(1e300, -1e300), Vector2::new(-1e300, 1e300)] {
        assert!(matches!(
            h.step(r, 0.0025),
            Err(Error::InvalidParameter {
                name: "reading",
                ..
            })
        ));
    }
    let big = fivebar_core::wrap_limit::<f64>();
    let out = h.step(Vector2::new(big, -big), 0.0025).unwrap();
    assert!(out.torque.iter().all(|t| t.is_finite() && t.abs() <= 0.05));
    let out = h.step(Vector2::new(-big, big), 1e-300).unwrap();
    assert!(out.torque.iter().all(|t| t.is_finite() && t.abs() <= 0.05));
}

#[test]
fn works_in_f32() {
    let cfg = HomingConfig::<f32>::new(
        Vector2::new(0.1, -0.1),
        [Sign::Positive, Sign::Negative],
        0.05,
    );
    let mut h = Homing::new(cfg).unwrap();
    let out = h.step(Vector2::new(0.0, 0.0), 0.0025).unwrap();
    assert!(out.torque.iter().all(|t| t.abs() <= 0.05));
    assert_eq!(out.phase, HomingPhase::Approach(0));
}

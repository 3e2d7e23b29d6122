//! Fault injection: each fault acts on the reading or the torque exactly as documented, only
//! while it is active; a NaN reading does not end the run; the supervisor is transparent on
//! a clean run and reports its detections in the record.

use fivebar_sim::fivebar_core::Encoder;
use fivebar_sim::{
    ControllerSpec, FaultKind, FaultSpec, MAX_FAULTS, RunResult, Scenario, SimError, run,
};

const START: f64 = 1.0;
const DURATION: f64 = 0.1;

/// The paper's circle with computed torque, cut to 1.5 s (the ramp and a part turn).
fn base() -> Scenario {
    let mut s = Scenario::paper(ControllerSpec::COMPUTED_TORQUE);
    s.duration = 1.5;
    s.score.start = 0.5;
    s.score.end = 1.5;
    s
}

fn with(kind: FaultKind) -> Scenario {
    base()
        .with_fault(FaultSpec {
            kind,
            start: START,
            duration: DURATION,
        })
        .unwrap()
}

fn active(r: &RunResult, i: usize) -> bool {
    let t = r.series.t[i];
    (START..START + DURATION).contains(&t)
}

/// The encoder's reading of the true angle, rad (what the clean run's record holds).
fn quantized(theta: f64) -> f64 {
    let e = Encoder::default();
    e.angle::<f64>(e.counts(theta).unwrap())
}

#[test]
fn glitch_and_stuck_encoder_act_on_the_reading_only_while_active() {
    let res: f64 = Encoder::default().resolution();
    let g = run(
        &with(FaultKind::EncoderGlitch {
            joint: 0,
            counts: 1000,
        }),
        None,
    )
    .unwrap();
    let st = run(&with(FaultKind::StuckEncoder { joint: 1 }), None).unwrap();
    let mut held = None;
    let (mut n_g, mut n_s) = (0, 0);
    for i in 0..g.series.len() {
        let off = g.series.theta1_meas[i] - quantized(g.series.theta1[i]);
        let expected = if active(&g, i) { 1000.0 * res } else { 0.0 };
        assert!((off - expected).abs() < 1e-9, "glitch tick {i}: {off}");
        assert!((g.series.theta3_meas[i] - quantized(g.series.theta3[i])).abs() < 1e-12);
        assert_eq!(g.series.fault_active[i], active(&g, i));
        n_g += usize::from(active(&g, i));
        let m3 = st.series.theta3_meas[i];
        if active(&st, i) {
            // The reading the encoder had at the fault's first tick, held.
            let h = *held.get_or_insert(quantized(st.series.theta3[i]));
            assert_eq!(m3, h, "stuck tick {i}");
            n_s += 1;
        } else {
            assert!(
                (m3 - quantized(st.series.theta3[i])).abs() < 1e-12,
                "tick {i}"
            );
        }
    }
    assert_eq!((n_g, n_s), (40, 40));
    // The held reading is a real one: the joint moved on meanwhile.
    let last = (0..st.series.len()).rfind(|&i| active(&st, i)).unwrap();
    assert!((st.series.theta3[last] - held.unwrap()).abs() > 100.0 * res);
}

#[test]
fn nan_reading_gives_zero_torque_and_the_run_goes_on() {
    let r = run(&with(FaultKind::NanReading { joint: 1 }), None).unwrap();
    let mut refused = 0;
    for i in 0..r.series.len() {
        assert_eq!(r.series.tick_error[i], active(&r, i), "tick {i}");
        if active(&r, i) {
            assert_eq!((r.series.tau1[i], r.series.tau3[i]), (0.0, 0.0));
            refused += 1;
        }
    }
    assert_eq!(refused, 40);
    assert_eq!(r.series.len(), base().steps());
}

#[test]
fn dead_motor_and_delay_act_on_the_torque() {
    let clean = run(&base(), None).unwrap();
    let dead = run(&with(FaultKind::DeadMotor { motor: 0 }), None).unwrap();
    let late = run(&with(FaultKind::DelayedTorque), None).unwrap();
    let first = (0..clean.series.len())
        .find(|&i| active(&clean, i))
        .unwrap();
    // Up to the fault's first tick the runs are the same tick for tick.
    for i in 0..=first {
        assert_eq!(
            dead.series.get(i).map(|s| s.p_x),
            clean.series.get(i).map(|s| s.p_x)
        );
        assert_eq!(
            late.series.get(i).map(|s| s.p_x),
            clean.series.get(i).map(|s| s.p_x)
        );
    }
    // Then a motor that delivers nothing loses the path within the fault (computed torque
    // holds the clean run to microns): over 1 mm.
    let worst = |r: &RunResult| {
        (first..first + 40)
            .map(|i| r.series.error[i])
            .fold(0.0, f64::max)
    };
    assert!(worst(&dead) > 1e-3, "dead motor: {:.2e} m", worst(&dead));
    assert!(worst(&clean) < 1e-4);
    // A one-period delay is a small disturbance, but a real one: the path differs.
    let moved = (first + 1..first + 40)
        .map(|i| (late.series.p_x[i] - clean.series.p_x[i]).abs())
        .fold(0.0, f64::max);
    assert!(
        moved > 0.0 && moved < 1e-3,
        "delay moved P by {moved:.2e} m"
    );
}

#[test]
fn supervisor_is_transparent_on_a_clean_run_and_reports_a_jump() {
    let clean = run(&base(), None).unwrap();
    let mut s = base();
    s.supervised = true;
    let sup = run(&s, None).unwrap();
    assert_eq!(sup.series.tau1, clean.series.tau1);
    assert_eq!(sup.series.tau3, clean.series.tau3);
    assert!(sup.series.supervisor_mode.iter().all(|m| *m == 0.0));
    assert!(sup.series.supervisor_event.iter().all(|e| *e == 0.0));
    let mut g = with(FaultKind::EncoderGlitch {
        joint: 0,
        counts: 1000,
    });
    g.supervised = true;
    let r = run(&g, None).unwrap();
    let first = (0..r.series.len()).find(|&i| active(&r, i)).unwrap();
    // Detected at the glitch's first tick (code 1, jump), and safe from there.
    assert_eq!(r.series.supervisor_event[first], 1.0);
    assert_eq!(r.series.supervisor_mode[first], 1.0);
    assert!(r.series.supervisor_event[..first].iter().all(|e| *e == 0.0));
}

#[test]
fn bad_faults_are_refused() {
    let bad = |kind, start, duration| {
        let s = base()
            .with_fault(FaultSpec {
                kind,
                start,
                duration,
            })
            .unwrap();
        match run(&s, None) {
            Err(SimError::InvalidScenario { name, .. }) => name,
            other => panic!("{other:?}"),
        }
    };
    let stuck = FaultKind::StuckEncoder { joint: 0 };
    assert_eq!(bad(stuck, -1.0, 0.1), "faults.start");
    assert_eq!(bad(stuck, 0.0, 0.0), "faults.duration");
    assert_eq!(bad(stuck, 0.0, f64::NAN), "faults.duration");
    assert_eq!(
        bad(FaultKind::StuckEncoder { joint: 2 }, 0.0, 0.1),
        "faults.joint"
    );
    assert_eq!(
        bad(FaultKind::DeadMotor { motor: 5 }, 0.0, 0.1),
        "faults.motor"
    );
    assert_eq!(
        bad(
            FaultKind::EncoderGlitch {
                joint: 0,
                counts: 0
            },
            0.0,
            0.1
        ),
        "faults.counts"
    );
    let f = FaultSpec {
        kind: stuck,
        start: 0.0,
        duration: 0.1,
    };
    let mut s = base();
    for _ in 0..MAX_FAULTS {
        s = s.with_fault(f).unwrap();
    }
    assert!(matches!(
        s.with_fault(f),
        Err(SimError::InvalidScenario { name: "faults", .. })
    ));
}

/// The faults of `examples/faults.rs` (the README's table): each from t = 2 s for 0.25 s on
/// the paper's circle with computed torque.
const TABLE_START: f64 = 2.0;
const TABLE_DURATION: f64 = 0.25;

/// Peak error from the fault on and max error over the last scored turn (mm), and whether
/// the supervisor (if any) ended in normal mode.
fn fault_run(kind: FaultKind, supervised: bool) -> (f64, f64, bool, RunResult) {
    let mut s = Scenario::paper(ControllerSpec::COMPUTED_TORQUE)
        .with_fault(FaultSpec {
            kind,
            start: TABLE_START,
            duration: TABLE_DURATION,
        })
        .unwrap();
    s.supervised = supervised;
    s.scene_rate = 0.0;
    let r = run(&s, None).unwrap();
    let dt = s.control_period();
    let x = &r.series;
    let max = |a: usize, b: usize| 1e3 * x.error[a..b].iter().fold(0.0f64, |m, e| m.max(*e));
    let from = (TABLE_START / dt).round() as usize;
    let peak = max(from, x.len());
    let last = max(
        ((s.score.end - 1.0) / dt).round() as usize,
        (s.score.end / dt).round() as usize,
    );
    let normal = x.supervisor_mode.last() == Some(&0.0);
    (peak, last, normal, r)
}

/// On every fault of the README's table the supervised run is no worse than the bare law
/// on peak error (within 2 % + 0.05 mm: the runs differ only once the supervisor acts, and
/// where it does nothing they are the same run), and it recovers wherever the bare law
/// does: the last scored turn within twice the fault-free max error + 0.1 mm, back in
/// normal mode. Where the supervisor acts it helps: the glitch is damped (measured 54 mm
/// against 63), the stuck encoder is bridged on the path's feed-forward (71 mm against
/// 181; it was 297 and unrecovered under damping alone), and neither the NaN gap nor the
/// dead motor's catch-up is taken for a new fault.
#[test]
fn supervisor_is_no_worse_than_the_bare_law_on_any_fault() {
    let clean = run(&Scenario::paper(ControllerSpec::COMPUTED_TORQUE), None).unwrap();
    let baseline = clean.summary.max_error_mm;
    let faults = [
        FaultKind::EncoderGlitch {
            joint: 0,
            counts: 1000,
        },
        FaultKind::StuckEncoder { joint: 0 },
        FaultKind::DeadMotor { motor: 0 },
        FaultKind::NanReading { joint: 0 },
        FaultKind::DelayedTorque,
    ];
    for kind in faults {
        let (bare_peak, bare_last, _, _) = fault_run(kind, false);
        let (peak, last, normal, r) = fault_run(kind, true);
        eprintln!(
            "{}: peak {peak:.2} mm supervised, {bare_peak:.2} bare; last turn {last:.3} / \
             {bare_last:.3} mm",
            kind.name()
        );
        assert!(
            peak <= 1.02 * bare_peak + 0.05,
            "{}: supervised peak {peak:.2} mm, bare {bare_peak:.2}",
            kind.name()
        );
        let recovered = |last: f64| last <= 2.0 * baseline + 0.1;
        if recovered(bare_last) {
            assert!(
                recovered(last) && normal,
                "{}: last turn {last:.3} mm, normal at the end: {normal}",
                kind.name()
            );
        }
        let events: Vec<f64> = r
            .series
            .supervisor_event
            .iter()
            .copied()
            .filter(|e| *e != 0.0)
            .collect();
        match kind {
            // A jump on and a jump off.
            FaultKind::EncoderGlitch { .. } => {
                assert_eq!(events, [1.0, 1.0]);
                assert!(peak < 0.95 * bare_peak);
            }
            // Stale once, bridged (mode 3), and the reading's return is no jump.
            FaultKind::StuckEncoder { .. } => {
                assert_eq!(events, [2.0]);
                assert!(r.series.supervisor_mode.contains(&3.0));
                assert!(peak < 0.5 * bare_peak);
            }
            // The tick refuses the NaN; the readings after it are a resynchronisation.
            FaultKind::NanReading { .. }
            | FaultKind::DeadMotor { .. }
            | FaultKind::DelayedTorque => {
                assert_eq!(events, [0.0; 0], "{}", kind.name());
            }
        }
    }
}

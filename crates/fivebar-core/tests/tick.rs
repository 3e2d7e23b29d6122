//! The whole tick: on a stretch of the paper's circle it reproduces, bit for bit in f64, the
//! sequence encoder → rates → path (acceleration half a period ahead) → law written out by
//! hand step by step; bad counts and bad paths give a status and zero or limited torque,
//! never NaN.

mod common;

use common::Rng;
use fivebar_core::nalgebra::Vector2;
use fivebar_core::{
    Assembly, Circle, ComputedTorque, Controller, Encoder, Error, FiveBar, JointPath, JointPoint,
    JointState, JointTrajectory, Pd, Rates, TaskPoint, Tick, TrackingObserver, WorkingMode,
};

const DT: f64 = 1.0 / 400.0;
const LEAD: f64 = 0.5;

fn paper_path() -> JointTrajectory<f64, Circle<f64>> {
    let rig = FiveBar::default_rig();
    JointTrajectory::new(
        rig,
        Circle::paper(3.0),
        WorkingMode::OUTWARD,
        0.05,
        DT * 0.5,
    )
    .unwrap()
}

fn paper_ct(assembly: Assembly) -> ComputedTorque<f64> {
    ComputedTorque::new(FiveBar::default_rig(), assembly, 50.0, 1.0, 1.0).unwrap()
}

/// A stand-in plant: the path's angles with a slow wobble and a little noise, read by the
/// encoder. Counts therefore move like a rig that tracks with some error.
fn counts_at(path: &impl JointPath<f64>, enc: &Encoder, k: u64, rng: &mut Rng) -> [i64; 2] {
    let t = k as f64 * DT;
    let th = path.sample(t).unwrap().theta;
    let wobble = Vector2::new(2e-3 * (7.0 * t).sin(), -1.5e-3 * (5.0 * t).cos());
    let noise = Vector2::new(rng.uniform(-2e-4, 2e-4), rng.uniform(-2e-4, 2e-4));
    let q = th + wobble + noise;
    [enc.counts(q.x).unwrap(), enc.counts(q.y).unwrap()]
}

/// Computed torque with the observer, as the simulator's runner does it, written out.
#[test]
fn tick_matches_the_sequence_by_hand_bit_for_bit() {
    let path = paper_path();
    let enc = Encoder::default();
    let observer = TrackingObserver::new(DT, 100.0).unwrap();
    let mut tick = Tick::new(
        enc,
        Rates::Observer(observer),
        path,
        paper_ct(path.assembly()),
        DT,
        LEAD,
    )
    .unwrap();

    let mut hand_obs = observer;
    let mut hand_ct = paper_ct(path.assembly());
    let mut rng = Rng::new(4001);
    let (mut degraded, mut saturated, mut moving) = (0, 0, 0);
    // The ramp (0-0.5 s) and the start of the full-speed turn.
    for k in 0..480u64 {
        let counts = counts_at(&path, &enc, k, &mut rng);
        let out = tick.step(k, counts);

        let t = k as f64 * DT;
        let theta = Vector2::new(enc.angle::<f64>(counts[0]), enc.angle::<f64>(counts[1]));
        let omega = if k == 0 {
            hand_obs.reset_to(theta, Vector2::zeros()).unwrap();
            Vector2::zeros()
        } else {
            hand_obs.update(theta).unwrap().omega
        };
        let now = path.sample(t).unwrap();
        let ahead = path.sample(t + LEAD * DT).unwrap();
        let desired = JointPoint {
            theta: now.theta,
            omega: now.omega,
            alpha: ahead.alpha,
        };
        let want = hand_ct
            .step(&JointState { theta, omega }, &desired)
            .unwrap();

        assert!(out.status.is_ok(), "k = {k}: {:?}", out.status);
        assert_eq!(out.measured.theta, theta, "k = {k}: angles");
        assert_eq!(out.measured.omega, omega, "k = {k}: rates");
        assert_eq!(out.desired, desired, "k = {k}: desired point");
        assert_eq!(out.torque, want.torque, "k = {k}: torque");
        assert_eq!(out.demanded, want.demanded, "k = {k}: demanded torque");
        assert_eq!(out.status.saturated, want.saturated, "k = {k}");
        assert_eq!(out.status.degraded, want.degraded, "k = {k}");
        if k == 0 {
            assert_eq!(out.measured.omega, Vector2::zeros(), "k = 0 starts at rest");
        }
        degraded += usize::from(want.degraded);
        saturated += usize::from(want.saturated[0] || want.saturated[1]);
        moving += usize::from(omega.norm() > 0.1);
    }
    // The stretch exercises the law itself, not its fallbacks.
    assert_eq!(degraded, 0);
    assert!(moving > 300, "the rig moves on the stretch: {moving} ticks");
    assert!(saturated < 5, "{saturated} saturated ticks");
}

/// PD with backward differences: the same order, the difference zero at k = 0.
#[test]
fn tick_with_differences_matches_by_hand() {
    let path = paper_path();
    let enc = Encoder::default();
    let pd = Pd::new(900.0, 3.5, 1.0, DT).unwrap();
    let mut tick = Tick::new(enc, Rates::Difference, path, pd, DT, LEAD).unwrap();
    let mut hand = pd;
    let mut rng = Rng::new(4002);
    let mut previous: Option<Vector2<f64>> = None;
    for k in 0..240u64 {
        let counts = counts_at(&path, &enc, k, &mut rng);
        let out = tick.step(k, counts);
        let t = k as f64 * DT;
        let theta = Vector2::new(enc.angle::<f64>(counts[0]), enc.angle::<f64>(counts[1]));
        let omega = previous.map_or(Vector2::zeros(), |p| (theta - p) / DT);
        previous = Some(theta);
        let now = path.sample(t).unwrap();
        let desired = JointPoint {
            alpha: path.sample(t + LEAD * DT).unwrap().alpha,
            ..now
        };
        let want = hand.step(&JointState { theta, omega }, &desired).unwrap();
        assert_eq!(out.measured.omega, omega, "k = {k}");
        assert_eq!(out.torque, want.torque, "k = {k}");
    }
}

/// A path that fails on purpose: unreachable between 0.1 s and 0.2 s, a NaN acceleration
/// between 0.3 s and 0.4 s, the paper's circle elsewhere.
struct FaultyPath(JointTrajectory<f64, Circle<f64>>);

impl JointPath<f64> for FaultyPath {
    fn duration(&self) -> f64 {
        self.0.duration()
    }
    fn sample(&self, t: f64) -> Result<JointPoint<f64>, Error> {
        if (0.1..0.2).contains(&t) {
            return Err(Error::Unreachable);
        }
        let mut p = self.0.sample(t)?;
        if (0.3..0.4).contains(&t) {
            p.alpha.x = f64::NAN;
        }
        Ok(p)
    }
    fn task(&self, t: f64) -> TaskPoint<f64> {
        self.0.task(t)
    }
    fn mode(&self) -> WorkingMode {
        self.0.mode()
    }
    fn assembly(&self) -> Assembly {
        self.0.assembly()
    }
}

#[test]
fn a_failing_path_gives_zero_torque_and_the_error() {
    let inner = paper_path();
    let enc = Encoder::default();
    let obs = TrackingObserver::new(DT, 100.0).unwrap();
    let ct = paper_ct(inner.assembly());
    let mut tick = Tick::new(enc, Rates::Observer(obs), FaultyPath(inner), ct, DT, LEAD).unwrap();
    let mut rng = Rng::new(4003);
    let (mut unreachable, mut nan, mut good_after) = (0, 0, 0);
    for k in 0..400u64 {
        let out = tick.step(k, counts_at(&inner, &enc, k, &mut rng));
        assert!(out.torque.iter().all(|x| x.is_finite() && x.abs() <= 1.0));
        let t = k as f64 * DT;
        let ahead = t + LEAD * DT;
        assert_eq!(out.status.is_ok(), out.status.error.is_none(), "k = {k}");
        match out.status.error {
            Some(Error::Unreachable) => {
                unreachable += 1;
                assert!((0.1..0.2).contains(&t) || (0.1..0.2).contains(&ahead));
                assert_eq!(out.torque, Vector2::zeros());
            }
            Some(Error::NonFinite { .. }) => {
                nan += 1;
                assert!((0.3..0.4).contains(&ahead), "t = {t}");
                assert_eq!(out.torque, Vector2::zeros());
            }
            Some(e) => panic!("unexpected {e}"),
            None => {
                assert!(!(0.1..0.2).contains(&t) && !(0.3..0.4).contains(&ahead));
                good_after += usize::from(t >= 0.4);
            }
        }
    }
    assert!(unreachable >= 40, "{unreachable}");
    assert!(nan >= 39, "{nan}");
    assert!(good_after > 150);
}

/// Absurd counts (a glitching encoder at the ends of i64) for a stretch: finite torques
/// within the limits and a flagged status, in f64 and f32, and the tick recovers after.
#[test]
fn absurd_counts_give_a_status_not_nan() {
    fn run<T: fivebar_core::nalgebra::RealField + Copy>(
        path: &JointTrajectory<f64, Circle<f64>>,
        mut tick: Tick<T, JointTrajectory<T, Circle<T>>, ComputedTorque<T>>,
        label: &str,
    ) {
        let enc = Encoder::default();
        let mut rng = Rng::new(4004);
        let (mut flagged, mut errors) = (0, 0);
        for k in 0..600u64 {
            let mut counts = counts_at(path, &enc, k, &mut rng);
            let glitch = (100..140).contains(&k);
            if glitch {
                counts = if k % 2 == 0 {
                    [i64::MAX, i64::MIN]
                } else {
                    [i64::MIN, 0]
                };
            }
            let out = tick.step(k, counts);
            let limit: T = fivebar_core::nalgebra::convert(1.0);
            assert!(
                out.torque.iter().all(|x| x.is_finite() && x.abs() <= limit),
                "{label} k = {k}: {:?}",
                out.torque
            );
            assert!(
                out.demanded.iter().all(|x| x.is_finite()),
                "{label} k = {k}"
            );
            let s = out.status;
            if glitch {
                flagged +=
                    usize::from(s.error.is_some() || s.degraded || s.saturated != [false; 2]);
                errors += usize::from(s.error.is_some());
            }
            if k >= 500 {
                assert!(
                    s.is_ok() && !s.degraded,
                    "{label} k = {k}: not recovered {s:?}"
                );
            }
        }
        assert_eq!(flagged, 40, "{label}: every glitch tick is flagged");
        eprintln!("{label}: {errors} of 40 glitch ticks ended in an error, the rest flagged");
    }
    let path = paper_path();
    let obs = TrackingObserver::new(DT, 100.0).unwrap();
    let tick = Tick::new(
        Encoder::default(),
        Rates::Observer(obs),
        path,
        paper_ct(path.assembly()),
        DT,
        LEAD,
    )
    .unwrap();
    run(&path, tick, "f64");

    let dt = DT as f32;
    let path32 = JointTrajectory::new(
        FiveBar::<f32>::default_rig(),
        Circle::paper(3.0f32),
        WorkingMode::OUTWARD,
        0.05,
        dt * 0.5,
    )
    .unwrap();
    let ct32 = ComputedTorque::new(FiveBar::default_rig(), path32.assembly(), 50.0, 1.0, 1.0);
    let tick32 = Tick::new(
        Encoder::default(),
        Rates::Observer(TrackingObserver::new(dt, 100.0).unwrap()),
        path32,
        ct32.unwrap(),
        dt,
        0.5,
    )
    .unwrap();
    run(&path, tick32, "f32");
}

#[test]
fn non_finite_angles_and_bad_settings_are_refused() {
    let path = paper_path();
    let ct = paper_ct(path.assembly());
    let mut tick = Tick::new(Encoder::default(), Rates::Difference, path, ct, DT, LEAD).unwrap();
    let out = tick.step_angles(3, Vector2::new(f64::NAN, 1.0), None);
    assert!(matches!(out.status.error, Some(Error::NonFinite { .. })));
    assert_eq!(out.torque, Vector2::zeros());
    assert!(out.measured.theta.iter().all(|x| x.is_finite()));
    for (dt, lead, name) in [
        (0.0, 0.5, "dt"),
        (f64::NAN, 0.5, "dt"),
        (DT, 1.5, "feedforward_lead"),
        (DT, -0.1, "feedforward_lead"),
    ] {
        let r = Tick::new(Encoder::default(), Rates::Difference, path, ct, dt, lead);
        assert!(
            matches!(r, Err(Error::InvalidParameter { name: n, .. }) if n == name),
            "{dt} {lead}"
        );
    }
}

/// Tick 0 starts the rate estimate at rest whatever came before (a restart without
/// `reset`), and `reset` forgets the last reading so that the next tick, whatever its
/// number, starts at rest too; the law's own state goes with it (an integral term here).
#[test]
fn tick_zero_and_reset_start_the_rates_at_rest() {
    let path = paper_path();
    let enc = Encoder::default();
    let pid = Pd::with_gains(
        Vector2::repeat(900.0),
        Vector2::repeat(3.5),
        Vector2::repeat(20_000.0),
        Vector2::repeat(1.0),
        DT,
    )
    .unwrap();
    let mut tick = Tick::new(enc, Rates::Difference, path, pid, DT, LEAD).unwrap();
    let mut rng = Rng::new(4005);
    let mut run = |tick: &mut Tick<f64, _, Pd<f64>>, ks: std::ops::Range<u64>| {
        for k in ks {
            let out = tick.step(k, counts_at(&path, &enc, k, &mut rng));
            assert!(out.status.is_ok(), "k = {k}: {:?}", out.status);
        }
    };
    run(&mut tick, 0..200);
    // A restart at tick 0 from a point far along the path: rates at rest.
    let far = counts_at(&path, &enc, 300, &mut Rng::new(1));
    assert_eq!(tick.step(0, far).measured.omega, Vector2::zeros());
    run(&mut tick, 1..200);
    tick.reset();
    let out = tick.step(250, far);
    assert_eq!(out.measured.omega, Vector2::zeros());
    // With the integral cleared too, the torque is that of a fresh law at that point.
    let mut fresh = Tick::new(enc, Rates::Difference, path, pid, DT, LEAD).unwrap();
    assert_eq!(out.torque, fresh.step(250, far).torque);
}

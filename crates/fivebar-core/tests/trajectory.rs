//! Trajectories: the circle and the point-to-point move against finite differences in time,
//! their conversion to joint space against finite differences of IK, and the up-front check
//! of JointTrajectory (which paths it refuses, at which time, and why).

mod common;

use common::{MIN_MEASURE, Rng, Worst, best_diff, cases, each_case, own_ik, sample_config};
use fivebar_core::nalgebra::Vector2;
use fivebar_core::{
    Assembly, Circle, Error, FiveBar, JointTrajectory, PathCause, PointToPoint, SingularityKind,
    TaskPoint, TaskTrajectory, WorkingMode, wrap_angle,
};

/// Steps in seconds for time derivatives of paths. Samples are taken at least two of the
/// largest steps inside the path, where it is not held at its ends.
const TIME_STEPS: [f64; 7] = [1e-2, 3e-3, 1e-3, 3e-4, 1e-4, 3e-5, 1e-5];
const EDGE: f64 = 0.02;

/// v and a against differences of p and v in time, for any task trajectory.
fn check_derivatives(path: &impl TaskTrajectory<f64>, t: f64, w: &mut Worst, what: &str) {
    let x = path.sample(t);
    let vs = x.v.amax().max(1e-3);
    let as_ = x.a.amax().max(1e-2);
    let dp = best_diff(
        |s| Some(path.sample(t + s).p),
        &x.v,
        1,
        &TIME_STEPS,
        1e-8 * vs,
    );
    let dv = best_diff(
        |s| Some(path.sample(t + s).v),
        &x.a,
        1,
        &TIME_STEPS,
        1e-8 * as_,
    );
    let ddp = best_diff(
        |s| Some(path.sample(t + s).p),
        &x.a,
        2,
        &TIME_STEPS,
        1e-8 * as_,
    );
    w.record((dp / vs).max(dv / as_).max(ddp / as_), || {
        format!("{what} t = {t}")
    });
}

fn random_circle(rng: &mut Rng) -> Circle<f64> {
    let duration = rng.uniform(0.5, 4.0);
    Circle {
        center: rng.vec2(-0.1, 0.3),
        diameter: rng.uniform(0.01, 0.2),
        speed: rng.uniform(0.02, 1.0),
        start_phase: rng.uniform(-4.0, 4.0),
        ramp: if rng.below(5) == 0 {
            0.0
        } else {
            rng.uniform(0.01, 0.7 * duration)
        },
        duration,
    }
}

/// The circle: p on the circle, v and a the derivatives of p, ramps start and end at rest
/// with no step in acceleration, full speed between them.
#[test]
fn circle_samples_match_finite_differences() {
    let mut w = Worst::new("Circle v, a vs FD of p and v in time, relative", 1e-6);
    let mut geo = Worst::new(
        "Circle |p - centre| = diameter/2, speed after ramp, abs",
        1e-12,
    );
    let mut rng = Rng::new(51);
    for _ in 0..cases() {
        let c = random_circle(&mut rng);
        let dur = c.duration;
        let r = c.ramp.min(dur / 2.0);
        let t = rng.uniform(EDGE, dur - EDGE);
        check_derivatives(&c, t, &mut w, &format!("{c:?}"));
        let x = c.sample(t);
        let mut err = ((x.p - c.center).norm() - c.diameter / 2.0).abs();
        if t > r && t < dur - r {
            err = err.max((x.v.norm() - c.speed).abs());
        }
        geo.record(err, || format!("{c:?} t = {t}"));
        if r > 0.0 {
            for tt in [0.0, dur, -1.0, dur + 1.0] {
                let x = c.sample(tt);
                assert!(
                    x.v.norm() < 1e-12,
                    "not at rest at t = {tt}: {x:?} for {c:?}"
                );
                assert!(
                    x.a.norm() < 1e-12,
                    "accelerating at t = {tt}: {x:?} for {c:?}"
                );
            }
            // No step in acceleration where the ramps meet the constant speed: the limits
            // from both sides (linear extrapolation, so that the turning of the centripetal
            // part does not count) agree.
            for tj in [r, dur - r] {
                let a = |k: f64| c.sample(tj + k * 1e-6 * r).a;
                let (left, right) = (a(-1.0) * 2.0 - a(-2.0), a(1.0) * 2.0 - a(2.0));
                assert!(
                    (left - right).norm() < 1e-6 * (1.0 + left.norm()),
                    "step in a at {tj}: {left:?} vs {right:?} for {c:?}"
                );
            }
        }
    }
    let paper = Circle::<f64>::paper(3.0);
    assert_eq!((paper.diameter, paper.speed), (0.1, 0.3142));
    assert!((paper.rate() - 2.0 * 0.3142 / 0.1).abs() < 1e-12);
    // The paper's experiment starts at rest at the bottom of the circle about (0, 0.25).
    let start = paper.sample(0.0);
    assert!(
        (start.p - Vector2::new(0.0, 0.2)).norm() < 1e-15 && start.v == Vector2::zeros(),
        "{start:?}"
    );
    // A ramp longer than half the duration is cut to half of it: at rest at both ends,
    // full speed only at mid-time, the speed continuous in between.
    let short = Circle {
        ramp: 2.0,
        duration: 1.0,
        ..paper
    };
    assert_eq!(short.sample(1.0).v, Vector2::zeros());
    assert!((short.sample(0.5).v.norm() - short.speed).abs() < 1e-12);
    let speeds: Vec<f64> = (0..=1000)
        .map(|k| short.sample(f64::from(k) * 1e-3).v.norm())
        .collect();
    // On the half-second ramps |v| changes at most (d/2) w max s' / r = 1.2 m/s²: about
    // 1e-3 a 1 ms step.
    assert!(
        speeds.windows(2).all(|s| (s[1] - s[0]).abs() < 0.01),
        "{speeds:?}"
    );
    assert!(
        speeds[999] < 1e-4 && speeds[1] < 1e-4,
        "{} {}",
        speeds[1],
        speeds[999]
    );
    w.finish();
    geo.finish();
}

/// A trajectory runs in the working mode it was built for and the assembly its start has
/// (the test's own IK and its assembly), in every mode and both assemblies, through its
/// own methods and through `JointPath`.
#[test]
fn a_trajectory_reports_its_mode_and_assembly() {
    use fivebar_core::JointPath;
    let rig = FiveBar::default_rig();
    let mut seen = Vec::new();
    for mode in WorkingMode::ALL {
        for p in [
            Vector2::new(0.0, 0.25),
            Vector2::new(0.05, 0.3),
            Vector2::new(-0.05, 0.15),
            Vector2::new(0.0, 0.1),
        ] {
            let Some(pose) = own_ik(rig.params(), p, mode) else {
                continue;
            };
            let still = PointToPoint {
                start: p,
                end: p,
                duration: 0.1,
            };
            let Ok(traj) = JointTrajectory::new(rig, still, mode, 0.05, 1e-3) else {
                continue;
            };
            assert_eq!((traj.mode(), JointPath::mode(&traj)), (mode, mode));
            let asm = pose.assembly();
            assert_eq!((traj.assembly(), JointPath::assembly(&traj)), (asm, asm));
            seen.push((mode, asm));
        }
    }
    assert!(
        seen.iter().any(|(m, _)| *m != WorkingMode::default())
            && seen.iter().any(|(_, a)| *a != Assembly::default()),
        "{seen:?}"
    );
}

/// The point-to-point move: straight, exact ends, at rest at both ends, v and a the
/// derivatives of p.
#[test]
fn point_to_point_samples_match_finite_differences() {
    let mut w = Worst::new("PointToPoint v, a vs FD of p and v in time, relative", 1e-6);
    let mut rng = Rng::new(52);
    for _ in 0..cases() {
        let path = PointToPoint {
            start: rng.vec2(-0.2, 0.4),
            end: rng.vec2(-0.2, 0.4),
            duration: rng.uniform(0.1, 3.0),
        };
        let t = rng.uniform(EDGE, path.duration - EDGE);
        check_derivatives(&path, t, &mut w, &format!("{path:?}"));
        let x = path.sample(t);
        let along = x.p - path.start;
        let dir = path.end - path.start;
        assert!(common::cross(&along, &dir).abs() < 1e-15, "off the line");
        for (tt, want) in [
            (0.0, path.start),
            (path.duration, path.end),
            (-1.0, path.start),
        ] {
            let x = path.sample(tt);
            assert!((x.p - want).amax() < 1e-15, "end point at {tt}");
            assert_eq!((x.v, x.a), (Vector2::zeros(), Vector2::zeros()));
        }
    }
    // A move of no duration is at its end at any time, at rest.
    let now = PointToPoint {
        start: Vector2::new(0.01, 0.2),
        end: Vector2::new(-0.02, 0.27),
        duration: 0.0,
    };
    for t in [-1.0, 0.0, 1.0] {
        let x = now.sample(t);
        assert!((x.p - now.end).amax() < 1e-15, "t = {t}: {x:?}");
        assert_eq!((x.v, x.a), (Vector2::zeros(), Vector2::zeros()), "t = {t}");
    }
    w.finish();
}

/// joint_point: ω and α are the first and second derivatives of IK along the path
/// `p(t) = p0 + v t + a t²/2`, in the working mode of the configuration.
#[test]
fn joint_point_matches_finite_differences_of_ik() {
    let mut wo = Worst::new("joint_point omega vs d/dt IK(p(t)), relative", 1e-8);
    let mut wa = Worst::new("joint_point alpha vs d2/dt2 IK(p(t)), relative", 1e-6);
    each_case(53, cases(), true, |rng, rig, name| {
        let q = sample_config(rng, rig, MIN_MEASURE);
        let mode = q.working_mode();
        let v = rng.vec2(-1.0, 1.0);
        let a = rng.vec2(-10.0, 10.0);
        let x = TaskPoint { p: q.p, v, a };
        let (jp, qj) = rig.joint_point(&x, mode).unwrap();
        let base = rig.inverse_kinematics(q.p, mode).unwrap();
        assert_eq!(jp.theta, base);
        assert_eq!(qj, rig.ik_configuration(q.p, mode).unwrap());
        let ik = |t: f64| {
            let th = rig
                .inverse_kinematics(q.p + v * t + a * (0.5 * t * t), mode)
                .ok()?;
            Some(Vector2::new(
                base.x + wrap_angle(th.x - base.x),
                base.y + wrap_angle(th.y - base.y),
            ))
        };
        // Time steps that move P by 1e-2 .. 1e-6 of a link length; the second differences
        // need the coarser ones.
        let speed = v.amax() + a.amax().sqrt();
        let l = rig.params().l1.min(rig.params().l3);
        let hs = [1e-2, 3e-3, 1e-3, 3e-4, 1e-4, 3e-5, 1e-5, 3e-6, 1e-6].map(|h| h * l / speed);
        let so = jp.omega.amax().max(v.amax() / l);
        let sa = jp.alpha.amax().max(a.amax() / l + so * so);
        let ctx = || format!("{name} P = {:?}, v = {v:?}, a = {a:?}", q.p);
        wo.record(best_diff(ik, &jp.omega, 1, &hs, 1e-10 * so) / so, ctx);
        wa.record(best_diff(ik, &jp.alpha, 2, &hs, 1e-8 * sa) / sa, ctx);
    });
    wo.finish();
    wa.finish();
}

/// The paper's circle on the default rig is accepted, keeps the usual modes, and its
/// samples are the joint points of the path.
#[test]
fn paper_circle_is_accepted_on_the_default_rig() {
    let rig = FiveBar::default_rig();
    let circle = Circle::paper(3.0);
    let traj = JointTrajectory::new(rig, circle, WorkingMode::OUTWARD, 0.05, 1e-3).unwrap();
    assert_eq!(traj.mode(), WorkingMode::OUTWARD);
    assert_eq!(traj.assembly(), Assembly::Negative);
    assert_eq!(traj.duration(), 3.0);
    let mut min_measure = f64::INFINITY;
    let mut w = Worst::new("JointTrajectory::sample = joint_point(path), abs", 0.0);
    for k in 0..=3000 {
        let t = k as f64 * 1e-3;
        let j = traj.sample(t).unwrap();
        let (jp, q) = rig
            .joint_point(&circle.sample(t), WorkingMode::OUTWARD)
            .unwrap();
        w.record(
            (j.theta - jp.theta)
                .amax()
                .max((j.omega - jp.omega).amax())
                .max((j.alpha - jp.alpha).amax()),
            || format!("t = {t}"),
        );
        assert_eq!(traj.task(t), circle.sample(t));
        min_measure = min_measure.min(q.singularity().min().1);
    }
    eprintln!("  smallest singularity measure on the paper circle (default rig): {min_measure:.3}");
    assert!(
        min_measure > 0.2,
        "the paper circle is not well clear of singularities"
    );
    w.finish();
}

/// What the test's own kinematics says about a path point: why it fails at this margin,
/// if it does, and its assembly mode.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Verdict {
    Unreachable,
    Singular(SingularityKind, f64),
    Ok(Assembly),
}

fn verdict(rig: &FiveBar<f64>, p: Vector2<f64>, mode: WorkingMode, margin: f64) -> Verdict {
    let Some(pose) = own_ik(rig.params(), p, mode) else {
        return Verdict::Unreachable;
    };
    let m = pose.measures();
    let kinds = [
        SingularityKind::TypeIRight,
        SingularityKind::TypeILeft,
        SingularityKind::TypeII,
    ];
    for (k, m) in kinds.into_iter().zip(m) {
        if m < margin {
            return Verdict::Singular(k, m);
        }
    }
    Verdict::Ok(pose.assembly())
}

/// The first time in [0, duration] at which the path fails by the test's own kinematics:
/// a scan at 1/20 of `step`, then bisection to 1e-12 s.
fn first_failure(
    rig: &FiveBar<f64>,
    path: &impl TaskTrajectory<f64>,
    mode: WorkingMode,
    margin: f64,
    step: f64,
) -> Option<(f64, Verdict)> {
    let start = verdict(rig, path.sample(0.0).p, mode, margin);
    let fails = |t: f64| match (verdict(rig, path.sample(t).p, mode, margin), start) {
        (Verdict::Ok(a), Verdict::Ok(a0)) => (a != a0).then_some(Verdict::Ok(a)),
        (v, _) => Some(v),
    };
    let fine = step / 20.0;
    let n = (path.duration() / fine).ceil() as usize;
    let mut prev = 0.0;
    for k in 0..=n {
        let t = (k as f64 * fine).min(path.duration());
        if fails(t).is_some() {
            let (mut lo, mut hi) = (prev, t);
            while hi - lo > 1e-12 {
                let mid = 0.5 * (lo + hi);
                if fails(mid).is_some() {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            return Some((hi, fails(hi).unwrap()));
        }
        prev = t;
    }
    None
}

fn refused(r: Result<impl Sized, Error>) -> (f64, PathCause) {
    match r {
        Err(Error::PathRefused { time, cause }) => (time, cause),
        Err(e) => panic!("expected PathRefused, got {e:?}"),
        Ok(_) => panic!("expected PathRefused, got Ok"),
    }
}

/// A move out of reach is refused at the first checked time past the point where a chain
/// gets too stretched (margin 0.05) or out of reach (the rig's own margin), within one step.
#[test]
fn leaving_the_workspace_is_refused_at_the_right_time() {
    let mut w = Worst::new("refusal time - own first failure time, in check steps", 1.0);
    for (name, rig) in common::rigs() {
        let path = PointToPoint {
            start: Vector2::new(0.02, 0.25),
            end: Vector2::new(0.05, 0.6),
            duration: 1.0,
        };
        for (margin, step) in [(0.05_f64, 1e-3), (0.05, 7e-3), (0.0, 1e-3), (0.0, 3e-3)] {
            let mode = WorkingMode::OUTWARD;
            let (time, cause) = refused(JointTrajectory::new(rig, path, mode, margin, step));
            let floor = margin.max(rig.margin());
            let (t_own, _) = first_failure(&rig, &path, mode, floor, step).unwrap();
            // The cause must be what the own kinematics finds at the refused time itself.
            match (cause, verdict(&rig, path.sample(time).p, mode, floor)) {
                (
                    PathCause::Singular {
                        kind, margin: m, ..
                    },
                    Verdict::Singular(k, _),
                ) => {
                    assert_eq!(kind, k, "{name}: singularity kind");
                    assert_eq!(m, floor);
                    assert!(
                        margin == 0.0 || kind != SingularityKind::TypeII,
                        "{name}: {kind:?}"
                    );
                }
                (PathCause::Unreachable, Verdict::Unreachable) => {}
                other => panic!("{name}: cause {other:?} at margin {margin}"),
            }
            if margin == 0.0 {
                assert_eq!(cause, PathCause::Unreachable, "{name}: tiny margin");
            }
            assert!(
                time >= t_own - 1e-9,
                "{name}: refused at {time} before the failure at {t_own}"
            );
            w.record((time - t_own) / step, || {
                format!("{name} margin {margin} step {step}")
            });
        }
    }
    w.finish();
}

/// A move through a type II singularity (P down through the line of links 2 and 4 in the
/// outward mode) is refused: as Singular near it, or as an assembly change right after it
/// when the margin is tiny and the check steps over it.
#[test]
fn crossing_a_type_ii_singularity_is_refused_at_the_right_time() {
    let mut w = Worst::new(
        "type II refusal time - own first failure time, in check steps",
        1.0,
    );
    let rig = FiveBar::default_rig();
    let path = PointToPoint {
        start: Vector2::new(0.0, 0.25),
        end: Vector2::new(0.01, 0.05),
        duration: 1.0,
    };
    let mode = WorkingMode::OUTWARD;
    for (margin, step) in [(0.05_f64, 1e-3), (0.05, 1e-2), (0.0, 1e-3), (0.0, 1e-2)] {
        let (time, cause) = refused(JointTrajectory::new(rig, path, mode, margin, step));
        let floor = margin.max(rig.margin());
        let (t_own, _) = first_failure(&rig, &path, mode, floor, step).unwrap();
        match (cause, verdict(&rig, path.sample(time).p, mode, floor)) {
            (PathCause::Singular { kind, .. }, Verdict::Singular(k, _)) => {
                assert_eq!(
                    (kind, k),
                    (SingularityKind::TypeII, SingularityKind::TypeII)
                );
            }
            (PathCause::AssemblyChange, Verdict::Ok(a)) => assert_eq!(a, Assembly::Positive),
            other => panic!("cause {other:?} at margin {margin}"),
        }
        if margin == 0.0 {
            assert_eq!(cause, PathCause::AssemblyChange);
        }
        assert!(
            time >= t_own - 1e-9,
            "refused at {time} before the failure at {t_own}"
        );
        w.record((time - t_own) / step, || {
            format!("margin {margin} step {step}")
        });
    }
    w.finish();
}

/// Random straight moves: the library's verdict (accepted, or the first refused check time
/// and its cause) is the one the test's own IK gives at the same check times.
#[test]
fn path_check_agrees_with_own_kinematics_on_random_moves() {
    let mut w = Worst::new(
        "JointTrajectory::new vs own check at the same times (mismatches)",
        0.0,
    );
    let mut lag = Worst::new(
        "random moves: refusal time - own first failure time, in check steps",
        1.0 + 1e-9,
    );
    let (mut accepted, mut refused_n, mut dips) = (0, 0, 0);
    each_case(54, cases() / 2, false, |rng, rig, name| {
        let q0 = sample_config(rng, rig, 0.1);
        let mode = q0.working_mode();
        let path = PointToPoint {
            start: q0.p,
            end: q0.p + rng.vec2(-0.25, 0.25),
            duration: 1.0,
        };
        let margin = rng.uniform(0.01, 0.1);
        let step = 0.01;
        let lib = JointTrajectory::new(*rig, path, mode, margin, step);
        // The same check times as the library: 0, step, 2 step, ... and the end.
        let mut t = 0.0_f64;
        let start = verdict(rig, path.sample(0.0).p, mode, margin);
        let mut own = None;
        let mut close_call = false;
        loop {
            let v = verdict(rig, path.sample(t).p, mode, margin);
            if let Verdict::Singular(_, m) = v {
                close_call |= (m - margin).abs() < 1e-9;
            }
            let bad = match (v, start) {
                (Verdict::Ok(a), Verdict::Ok(a0)) => a != a0,
                _ => true,
            };
            if bad {
                own = Some((t, v));
                break;
            }
            if t >= 1.0 {
                break;
            }
            t = (t + step).min(1.0);
        }
        if close_call {
            w.count();
            return;
        }
        let agree = match (lib, own) {
            (Ok(_), None) => {
                accepted += 1;
                true
            }
            (Err(Error::PathRefused { time, cause }), Some((t, v))) => {
                refused_n += 1;
                // The first failure in continuous time: within one step before the refusal,
                // unless an earlier failure was a dip shorter than the step, which the
                // check at the grid times cannot see (the grid agreement shows it passed
                // there).
                if let Some((t_own, _)) = first_failure(rig, &path, mode, margin, step) {
                    if time - t_own > step + 1e-9 {
                        dips += 1;
                    } else {
                        lag.record((time - t_own) / step, || format!("{name} {path:?}"));
                    }
                }
                time == t
                    && match (cause, v) {
                        (PathCause::Unreachable, Verdict::Unreachable) => true,
                        (PathCause::Singular { kind, .. }, Verdict::Singular(k, _)) => kind == k,
                        (PathCause::AssemblyChange, Verdict::Ok(_)) => true,
                        _ => false,
                    }
            }
            _ => false,
        };
        w.record(if agree { 0.0 } else { 1.0 }, || {
            format!("{name} {path:?} {mode:?} margin {margin}")
        });
    });
    eprintln!(
        "  random moves: {accepted} accepted, {refused_n} refused ({dips} after a dip shorter than the step)"
    );
    assert!(
        accepted > cases() / 20 && refused_n > cases() / 20,
        "random moves do not exercise both outcomes"
    );
    w.finish();
    lag.finish();
}

/// Bad arguments of JointTrajectory and joint_point are errors, never panics.
#[test]
fn trajectory_bad_input_is_an_error() {
    let rig = FiveBar::default_rig();
    let mode = WorkingMode::OUTWARD;
    let circle = Circle::paper(2.0);
    for step in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            JointTrajectory::new(rig, circle, mode, 0.05, step),
            Err(Error::InvalidParameter { name: "step", .. })
        ));
    }
    for duration in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let path = PointToPoint {
            start: Vector2::new(0.0, 0.25),
            end: Vector2::new(0.0, 0.3),
            duration,
        };
        assert!(matches!(
            JointTrajectory::new(rig, path, mode, 0.05, 1e-3),
            Err(Error::InvalidParameter {
                name: "duration",
                ..
            })
        ));
    }
    // A path whose check would take more than MAX_CHECK_STEPS steps is refused at once
    // (1e300 s would otherwise never end: t + step rounds back to t).
    for (duration, step) in [(1e300, 1e-3), (1e5, 1e-3), (1.0, 1e-300)] {
        let long = Circle { duration, ..circle };
        match JointTrajectory::new(rig, long, mode, 0.05, step) {
            Err(Error::InvalidParameter { name, value, .. }) => {
                assert_eq!((name, value), ("duration", duration));
            }
            other => panic!("duration {duration}, step {step}: {other:?}"),
        }
    }
    let nan = Circle {
        center: Vector2::new(f64::NAN, 0.25),
        ..circle
    };
    assert_eq!(
        refused(JointTrajectory::new(rig, nan, mode, 0.05, 1e-3)),
        (0.0, PathCause::NonFinite)
    );
    let far = Circle {
        center: Vector2::new(0.0, 2.0),
        ..circle
    };
    assert_eq!(
        refused(JointTrajectory::new(rig, far, mode, 0.05, 1e-3)),
        (0.0, PathCause::Unreachable)
    );
    let traj = JointTrajectory::new(rig, circle, mode, 0.05, 1e-3).unwrap();
    for t in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert!(matches!(traj.sample(t), Err(Error::NonFinite { .. })));
    }
    // Outside [0, duration] the path holds its ends.
    assert_eq!(traj.sample(-1.0).unwrap(), traj.sample(0.0).unwrap());
    let x = circle.sample(0.3);
    for (v, a) in [
        (Vector2::new(f64::NAN, 0.0), x.a),
        (x.v, Vector2::new(0.0, f64::INFINITY)),
    ] {
        assert!(matches!(
            rig.joint_point(&TaskPoint { p: x.p, v, a }, mode),
            Err(Error::NonFinite { .. })
        ));
    }
    assert!(matches!(
        rig.joint_point(
            &TaskPoint {
                p: Vector2::new(0.0, 3.0),
                ..x
            },
            mode
        ),
        Err(Error::Unreachable)
    ));
    // Nearly stretched right chain (|sin θ2| = 0.03): J⁻¹ is refused below a 0.05 margin.
    let wide = rig.with_margin(0.05).unwrap();
    let reach = rig.params().l1 + rig.params().l2;
    let p = rig.a() + Vector2::new(-0.6, 0.8) * (0.9999 * reach);
    assert!(matches!(
        wide.joint_point(&TaskPoint { p, ..x }, mode),
        Err(Error::Singular {
            kind: SingularityKind::TypeIRight,
            margin: 0.05,
            ..
        })
    ));
    assert!(rig.joint_point(&TaskPoint { p, ..x }, mode).is_ok());
}

/// The name of the parameter an invalid-parameter error refuses.
fn refused_name<V: std::fmt::Debug>(r: Result<V, Error>) -> &'static str {
    match r {
        Err(Error::InvalidParameter { name, .. }) => name,
        other => panic!("expected InvalidParameter, got {other:?}"),
    }
}

#[test]
fn circle_and_move_constructors_refuse_what_is_no_path_and_keep_what_is() {
    let p = Circle::paper(10.0);
    let ok = Circle::new(
        p.center,
        p.diameter,
        p.speed,
        p.duration,
        p.start_phase,
        p.ramp,
    );
    assert_eq!(ok.unwrap(), p);
    // A zero speed or ramp is a path (at rest; started at speed).
    assert!(
        Circle {
            speed: 0.0,
            ramp: 0.0,
            ..p
        }
        .checked()
        .is_ok()
    );
    let (nan, inf) = (f64::NAN, f64::INFINITY);
    let bad = [
        (
            "center",
            Circle {
                center: Vector2::new(nan, 0.0),
                ..p
            },
        ),
        (
            "center",
            Circle {
                center: Vector2::new(0.0, -inf),
                ..p
            },
        ),
        ("diameter", Circle { diameter: 0.0, ..p }),
        (
            "diameter",
            Circle {
                diameter: -0.1,
                ..p
            },
        ),
        ("diameter", Circle { diameter: inf, ..p }),
        ("speed", Circle { speed: nan, ..p }),
        ("duration", Circle { duration: 0.0, ..p }),
        ("duration", Circle { duration: nan, ..p }),
        (
            "start_phase",
            Circle {
                start_phase: 1e13,
                ..p
            },
        ),
        (
            "start_phase",
            Circle {
                start_phase: nan,
                ..p
            },
        ),
        ("ramp", Circle { ramp: -1e-3, ..p }),
        ("ramp", Circle { ramp: inf, ..p }),
    ];
    for (name, c) in bad {
        assert_eq!(refused_name(c.checked()), name, "{c:?}");
    }
    let (a, b) = (Vector2::new(0.0, 0.2), Vector2::new(0.05, 0.25));
    assert_eq!(
        PointToPoint::new(a, b, 1.0).unwrap(),
        PointToPoint {
            start: a,
            end: b,
            duration: 1.0
        }
    );
    assert_eq!(
        refused_name(PointToPoint::new(Vector2::new(nan, 0.0), b, 1.0)),
        "start"
    );
    assert_eq!(
        refused_name(PointToPoint::new(a, Vector2::new(0.0, inf), 1.0)),
        "end"
    );
    for d in [0.0, -1.0, nan, inf] {
        assert_eq!(refused_name(PointToPoint::new(a, b, d)), "duration");
    }
}

#[test]
fn the_path_check_refuses_a_margin_outside_zero_to_one() {
    let rig = FiveBar::default_rig();
    let mode = WorkingMode::default();
    let circle = Circle::paper(2.0);
    for margin in [-0.01, 1.0, f64::NAN, f64::INFINITY] {
        let r = JointTrajectory::new(rig, circle, mode, margin, 1e-3);
        assert_eq!(refused_name(r), "margin", "margin {margin}");
    }
    // Zero is the rig's own margin, the floor: accepted.
    assert!(JointTrajectory::new(rig, circle, mode, 0.0, 1e-3).is_ok());
}

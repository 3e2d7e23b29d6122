//! Task-space trajectories and their conversion to joint space.

use nalgebra::{RealField, Vector2};

use crate::util::{
    c, check_param, check_steps, finite_param, finite_result, finite_time, finite_value, finite2,
    fraction, nonnegative, perp, positive, to_f64, unit,
};
use crate::{Assembly, Error, FiveBar, PathCause, WorkingMode};

/// A point of a task-space trajectory: position, velocity and acceleration of P.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskPoint<T> {
    /// Position, m.
    pub p: Vector2<T>,
    /// Velocity, m/s.
    pub v: Vector2<T>,
    /// Acceleration, m/s².
    pub a: Vector2<T>,
}

/// A point of a joint-space trajectory or a measured state: active angles, rates and
/// accelerations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointPoint<T> {
    /// `[θ1, θ3]`, rad.
    pub theta: Vector2<T>,
    /// `[θ̇1, θ̇3]`, rad/s.
    pub omega: Vector2<T>,
    /// `[θ̈1, θ̈3]`, rad/s².
    pub alpha: Vector2<T>,
}

/// A desired motion of the active joints over `[0, duration]`, checked for one working and
/// assembly mode: what a runner or a firmware samples each tick. [`JointTrajectory`] (a
/// task-space path through IK) implements it, and so can a path planned in joint space.
pub trait JointPath<T> {
    /// Length in seconds (finite, > 0).
    fn duration(&self) -> T;
    /// The desired joint point at time `t` (s); `t` outside `[0, duration]` holds the ends.
    fn sample(&self, t: T) -> Result<JointPoint<T>, Error>;
    /// Where P is meant to be at time `t` (position, velocity, acceleration).
    fn task(&self, t: T) -> TaskPoint<T>;
    /// [`task`](Self::task) at a time that may be bad input (a binding's, a log's).
    ///
    /// Errors: [`Error::NonFinite`] for a NaN or infinite `t`.
    fn try_task(&self, t: T) -> Result<TaskPoint<T>, Error>
    where
        T: RealField + Copy,
    {
        finite_time(t).map(|t| self.task(t))
    }
    /// The working mode the path keeps.
    fn mode(&self) -> WorkingMode;
    /// The assembly mode the path keeps.
    fn assembly(&self) -> Assembly;
}

/// A trajectory of P over `[0, duration]`. Implement it to add your own paths.
pub trait TaskTrajectory<T> {
    /// Length in seconds (finite, > 0).
    fn duration(&self) -> T;
    /// The point at time `t` (s); `t` outside `[0, duration]` holds the end points.
    fn sample(&self, t: T) -> TaskPoint<T>;

    /// [`sample`](Self::sample) at a time that may be bad input (a binding's, a log's).
    ///
    /// Errors: [`Error::NonFinite`] for a NaN or infinite `t`.
    fn try_sample(&self, t: T) -> Result<TaskPoint<T>, Error>
    where
        T: RealField + Copy,
    {
        finite_time(t).map(|t| self.sample(t))
    }
}

/// The paper's circle: centre, diameter, average speed; started and ended at rest by a
/// smooth (quintic) ramp of the angular rate, so the desired acceleration has no step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Circle<T> {
    /// Centre, m. Default rig: (0, 0.25).
    pub center: Vector2<T>,
    /// Diameter, m. The paper: 0.1.
    pub diameter: T,
    /// Tangential speed once ramped up, m/s. The paper: 0.3142 (one turn a second).
    pub speed: T,
    /// Phase of the start point from +x, rad (counter-clockwise travel).
    pub start_phase: T,
    /// Time to ramp the speed up from rest (and down at the end), s; 0 starts at speed.
    pub ramp: T,
    /// Total time, ramps included, s.
    pub duration: T,
}

impl<T: RealField + Copy> Circle<T> {
    /// The ramp of the paper's circle, s: the speed ramps up and down in half a second.
    pub const PAPER_RAMP: f64 = 0.5;

    /// The paper's experiment on the default rig: 0.1 m circle about (0, 0.25) at
    /// 0.3142 m/s, starting at the bottom, ramp [`Circle::PAPER_RAMP`], for `duration`
    /// seconds.
    pub fn paper(duration: T) -> Self {
        Self {
            center: Vector2::new(T::zero(), c(0.25)),
            diameter: c(0.1),
            speed: c(0.3142),
            start_phase: -T::frac_pi_2(),
            ramp: c(Self::PAPER_RAMP),
            duration,
        }
    }

    /// A checked circle (the fields as named).
    ///
    /// Errors: [`Error::InvalidParameter`] for a centre or speed that is not finite, a
    /// diameter or duration that is not finite and > 0, a start phase beyond
    /// [`crate::wrap_limit`] (its sine and cosine would be rounding) or a ramp that is not
    /// finite and >= 0.
    pub fn new(
        center: Vector2<T>,
        diameter: T,
        speed: T,
        duration: T,
        start_phase: T,
        ramp: T,
    ) -> Result<Self, Error> {
        Self {
            center,
            diameter,
            speed,
            start_phase,
            ramp,
            duration,
        }
        .checked()
    }

    /// `self` if its fields make a circle (the checks of [`Circle::new`]).
    pub fn checked(self) -> Result<Self, Error> {
        finite_param("center", self.center)?;
        positive("diameter", self.diameter)?;
        finite_value("speed", self.speed)?;
        positive("duration", self.duration)?;
        let phase = self.start_phase;
        let in_limit = phase.abs() <= crate::wrap_limit::<T>();
        check_param("start_phase", crate::util::WRAP_EXPECTED, phase, in_limit)?;
        nonnegative("ramp", self.ramp)?;
        Ok(self)
    }

    /// Angular rate of the phase once ramped up, rad/s.
    pub fn rate(&self) -> T {
        self.speed * c(2.0) / self.diameter
    }

    /// Phase, its rate and acceleration at time t.
    fn phase(&self, t: T) -> (T, T, T) {
        let w = self.rate();
        let (z, one) = (T::zero(), T::one());
        let dur = self.duration.max(z);
        let t = t.max(z).min(dur);
        let r = self.ramp.min(dur * c(0.5));
        if r <= z {
            return (w * t, w, z);
        }
        // Rate w·s(x) with s the quintic smoothstep; w·r·S(x) is its integral,
        // S(x) = x⁶ - 3x⁵ + 2.5x⁴, so the ramp adds no step in acceleration.
        let ramp = |x: T| -> (T, T, T) {
            let (x2, x3) = (x * x, x * x * x);
            let s = x3 * (c::<T>(10.0) - c::<T>(15.0) * x + c::<T>(6.0) * x2);
            let ds = c::<T>(30.0) * x2 * (one - x) * (one - x);
            let big_s = x2 * x2 * (c::<T>(2.5) - c::<T>(3.0) * x + x2);
            (w * r * big_s, w * s, w * ds / r)
        };
        if t < r {
            ramp(t / r)
        } else if t <= dur - r {
            (w * (t - r * c(0.5)), w, z)
        } else {
            let (rest, rate, acc) = ramp((dur - t) / r);
            (w * (dur - r) - rest, rate, -acc)
        }
    }
}

impl<T: RealField + Copy> TaskTrajectory<T> for Circle<T> {
    fn duration(&self) -> T {
        self.duration
    }

    fn sample(&self, t: T) -> TaskPoint<T> {
        let (ph, dph, ddph) = self.phase(t);
        let rad = self.diameter * c(0.5);
        let e = unit(self.start_phase + ph);
        let n = perp(&e);
        TaskPoint {
            p: self.center + e * rad,
            v: n * (rad * dph),
            a: n * (rad * ddph) - e * (rad * dph * dph),
        }
    }
}

/// A straight move from `start` to `end` with quintic time scaling: zero velocity and
/// acceleration at both ends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointToPoint<T> {
    /// Start point, m.
    pub start: Vector2<T>,
    /// End point, m.
    pub end: Vector2<T>,
    /// Duration of the move, s (> 0).
    pub duration: T,
}

impl<T: RealField + Copy> PointToPoint<T> {
    /// A checked move.
    ///
    /// Errors: [`Error::InvalidParameter`] for an end point that is not finite or a
    /// duration that is not finite and > 0.
    pub fn new(start: Vector2<T>, end: Vector2<T>, duration: T) -> Result<Self, Error> {
        Self {
            start,
            end,
            duration,
        }
        .checked()
    }

    /// `self` if its fields make a move (the checks of [`PointToPoint::new`]).
    pub fn checked(self) -> Result<Self, Error> {
        finite_param("start", self.start)?;
        finite_param("end", self.end)?;
        positive("duration", self.duration)?;
        Ok(self)
    }
}

impl<T: RealField + Copy> TaskTrajectory<T> for PointToPoint<T> {
    fn duration(&self) -> T {
        self.duration
    }

    fn sample(&self, t: T) -> TaskPoint<T> {
        let (z, one) = (T::zero(), T::one());
        let dur = self.duration;
        let x = if dur > z {
            (t / dur).max(z).min(one)
        } else {
            one
        };
        let (x2, x3) = (x * x, x * x * x);
        let s = x3 * (c::<T>(10.0) - c::<T>(15.0) * x + c::<T>(6.0) * x2);
        let (ds, dds) = if dur > z {
            (
                c::<T>(30.0) * x2 * (one - x) * (one - x) / dur,
                c::<T>(60.0) * x * (one - x) * (one - c::<T>(2.0) * x) / (dur * dur),
            )
        } else {
            (z, z)
        };
        let delta = self.end - self.start;
        TaskPoint {
            p: self.start + delta * s,
            v: delta * ds,
            a: delta * dds,
        }
    }
}

/// # Task space to joint space (§2.2–2.3: eq. 5, eq. 9 and its derivative)
impl<T: RealField + Copy> FiveBar<T> {
    /// Turns a task-space point into joint space in `mode`: IK for the angles,
    /// `θ̇_a = J⁻¹ Ṗ`, and `θ̈_a` from differentiating eq. (9) once more per chain,
    /// `l1 S2 θ̈1 = e2·P̈ + φ̇2 (e2⊥·Ṗ) - l1 C2 θ̇2 θ̇1`. Only type I singularities (where
    /// `J⁻¹` blows up) stop it. Returns the point and the configuration it came from.
    pub fn joint_point(
        &self,
        x: &TaskPoint<T>,
        mode: WorkingMode,
    ) -> Result<(JointPoint<T>, crate::Configuration<T>), Error> {
        finite2(&x.v, "v")?;
        finite2(&x.a, "a")?;
        let q = self.ik_configuration(x.p, mode)?;
        let jinv = self.inverse_jacobian(&q)?;
        let omega = jinv * x.v;
        let pr = &self.p;
        let [e1, e2, e3, e4] = q.e;
        let chain = |la: T, lb: T, ea: &Vector2<T>, eb: &Vector2<T>, w: T| -> T {
            let cos = ea.dot(eb);
            let sin = crate::util::cross(ea, eb);
            let ebp = perp(eb);
            let dphi = (ebp.dot(&x.v) - la * cos * w) / lb;
            let dq = dphi - w;
            (eb.dot(&x.a) + dphi * ebp.dot(&x.v) - la * cos * dq * w) / (la * sin)
        };
        let alpha = Vector2::new(
            chain(pr.l1, pr.l2, &e1, &e2, omega.x),
            chain(pr.l3, pr.l4, &e3, &e4, omega.y),
        );
        // Finite but absurd velocities (1e300 m/s) overflow the squared rates.
        let omega = finite_result(omega)?;
        let alpha = finite_result(alpha)?;
        Ok((
            JointPoint {
                theta: q.theta_a(),
                omega,
                alpha,
            },
            q,
        ))
    }
}

/// The usual singularity margin of a path (dimensionless): a useful distance from every
/// singularity, the simulator's default.
pub const PATH_MARGIN: f64 = 0.05;

/// The usual time between the samples a path is checked at, s: 1 ms, far finer than the
/// features of the paths a 400 Hz loop follows.
pub const PATH_STEP: f64 = 1e-3;

/// A task-space trajectory checked and turned into joint space for one working mode.
///
/// [`JointTrajectory::new`] walks the whole path up front and refuses it with the first
/// offending time if it leaves the workspace, comes closer to a singularity than the path
/// margin, or would need another assembly mode than at its start; a path accepted here never
/// jumps between branches mid-run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointTrajectory<T, Tr> {
    rig: FiveBar<T>,
    path: Tr,
    mode: WorkingMode,
    assembly: Assembly,
}

impl<T: RealField + Copy, Tr: TaskTrajectory<T>> JointTrajectory<T, Tr> {
    /// Checks `path` at every `step` seconds from 0 to its duration (and at the end) in
    /// `mode`, with singularity measures required to stay at or above `margin`
    /// (dimensionless; [`PATH_MARGIN`] keeps a useful distance, the rig's own margin is the
    /// floor).
    ///
    /// Errors: [`Error::PathRefused`] with the first bad time and its cause;
    /// [`Error::InvalidParameter`] for a non-positive step or duration, a duration of more
    /// than [`crate::MAX_CHECK_STEPS`] steps, or a margin outside [0, 1).
    pub fn new(
        rig: FiveBar<T>,
        path: Tr,
        mode: WorkingMode,
        margin: T,
        step: T,
    ) -> Result<Self, Error> {
        let dur = positive("duration", path.duration())?;
        positive("step", step)?;
        check_steps(dur, step)?;
        let margin = fraction("margin", margin)?.max(rig.p.margin);
        let refuse = |t: T, cause| Error::PathRefused {
            time: to_f64(t),
            cause,
        };
        let mut assembly = None;
        let mut t = T::zero();
        loop {
            let x = path.sample(t);
            if !(x
                .p
                .iter()
                .chain(x.v.iter())
                .chain(x.a.iter())
                .all(|v| v.is_finite()))
            {
                return Err(refuse(t, PathCause::NonFinite));
            }
            let q = match rig.ik_configuration(x.p, mode) {
                Ok(q) => q,
                Err(_) => return Err(refuse(t, PathCause::Unreachable)),
            };
            if let Err(cause) = q.singularity().check(margin) {
                return Err(refuse(t, cause));
            }
            let here = q.assembly();
            match assembly {
                None => assembly = Some(here),
                Some(a) if a != here => return Err(refuse(t, PathCause::AssemblyChange)),
                Some(_) => {}
            }
            if t >= dur {
                break;
            }
            t = (t + step).min(dur);
        }
        Ok(Self {
            rig,
            path,
            mode,
            assembly: assembly.unwrap_or_default(),
        })
    }

    /// The desired joint point at time `t` (s).
    ///
    /// Errors only for a `t` the check did not cover between its samples and that happens to
    /// fail (choose a `step` well below the path's features).
    pub fn sample(&self, t: T) -> Result<JointPoint<T>, Error> {
        let t = finite_time(t)?;
        self.rig
            .joint_point(&self.path.sample(t), self.mode)
            .map(|(j, _)| j)
    }

    /// The task-space point at time `t`.
    pub fn task(&self, t: T) -> TaskPoint<T> {
        self.path.sample(t)
    }

    /// The path's duration, s.
    pub fn duration(&self) -> T {
        self.path.duration()
    }

    /// The working mode the path keeps.
    pub fn mode(&self) -> WorkingMode {
        self.mode
    }

    /// The assembly mode the path keeps (that of its start).
    pub fn assembly(&self) -> Assembly {
        self.assembly
    }

    /// The rig it was checked on.
    pub fn rig(&self) -> &FiveBar<T> {
        &self.rig
    }

    /// The task-space path.
    pub fn path(&self) -> &Tr {
        &self.path
    }
}

impl<T: RealField + Copy, Tr: TaskTrajectory<T>> JointPath<T> for JointTrajectory<T, Tr> {
    fn duration(&self) -> T {
        JointTrajectory::duration(self)
    }
    fn sample(&self, t: T) -> Result<JointPoint<T>, Error> {
        JointTrajectory::sample(self, t)
    }
    fn task(&self, t: T) -> TaskPoint<T> {
        JointTrajectory::task(self, t)
    }
    fn mode(&self) -> WorkingMode {
        JointTrajectory::mode(self)
    }
    fn assembly(&self) -> Assembly {
        JointTrajectory::assembly(self)
    }
}

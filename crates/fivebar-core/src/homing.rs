//! Homing against hard stops: a state machine a firmware steps once a control tick to find
//! the encoder zeros.
//!
//! One motor at a time (A, then C), a reference angle moves slowly toward that motor's stop
//! and a PD loop with a small torque bound follows it, while the other motor holds where it
//! started. At the stop the motor stops, the reference runs ahead, and the torque saturates
//! at its bound in the pushing direction: a stall is that push with the reading still (within
//! a tolerance) for a number of ticks. The offset follows from the stop's known angle:
//!
//! $$o = \theta_\text{stop} + s\\,\tau_\text{bound}\\,k - \hat\theta_\text{stall},$$
//!
//! with s the direction of approach (±1), k the stop's compliance (rad per N m: the stop
//! gives that much under the homing torque) and $\hat\theta$ the reading, so that the true
//! angle is reading + offset (the convention of the calibration). Then the motor backs off
//! and the next one homes.

use nalgebra::{RealField, Vector2};

use crate::util::{angles2, c, finite_value, nonnegative, positive, to_f64};
use crate::{Error, Sign};

/// Settings of a [`Homing`] run. All angles are true (offset-free) angles or angle
/// differences in rad.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HomingConfig<T> {
    /// True angles of the hard stops `[A, C]`, rad (where the link first touches its stop).
    pub stop_angle: Vector2<T>,
    /// Direction each motor turns to reach its stop `[A, C]`.
    pub direction: [Sign; 2],
    /// Approach and back-off speed, rad/s (> 0). Typical 0.2-0.5.
    pub speed: T,
    /// Proportional gain of the tracking loop, N m/rad (> 0). Typical 1-5 for a desktop rig.
    pub kp: T,
    /// Rate gain, N m s/rad (>= 0), on the differenced readings. Typical 0.02-0.05.
    pub kd: T,
    /// Torque bound of both motors while homing, N m (> 0): a small fraction of the motor's
    /// limit (typical 5-10 %), so that the stop is pressed gently.
    pub torque_bound: T,
    /// Ticks the reading must stay within `still_tolerance` while the torque pushes at its
    /// bound for a stall (>= 1). Typical: 0.1 s worth.
    pub stall_ticks: u32,
    /// How far the reading may move during those ticks and still count as still, rad
    /// (>= 0). Typical: two encoder counts.
    pub still_tolerance: T,
    /// How far a motor backs off its stop after the stall, rad (>= 0). Typical 0.05.
    pub backoff: T,
    /// Longest approach of one motor before the run fails, s (> 0).
    pub timeout: T,
    /// Compliance of the stops, rad per N m (>= 0): how far a stop gives under torque.
    /// 0 models a rigid stop.
    pub compliance: T,
}

impl<T: RealField + Copy> HomingConfig<T> {
    /// Settings for stops at `stop_angle`, approached in `direction`, with a torque bound
    /// of `torque_bound` N m; the rest at their typical values (0.3 rad/s, kp = 20 bound/rad,
    /// kd = bound/(4 rad/s), 40 still ticks within 4e-4 rad (two counts of
    /// 32,000 a turn), 0.05 rad back-off, 30 s
    /// timeout, rigid stops).
    pub fn new(stop_angle: Vector2<T>, direction: [Sign; 2], torque_bound: T) -> Self {
        Self {
            stop_angle,
            direction,
            speed: c(0.3),
            kp: torque_bound * c(20.0),
            kd: torque_bound * c(0.25),
            torque_bound,
            stall_ticks: 40,
            still_tolerance: c(4e-4),
            backoff: c(0.05),
            timeout: c(30.0),
            compliance: T::zero(),
        }
    }

    fn validate(&self) -> Result<(), Error> {
        finite_value("stop_angle_A", self.stop_angle.x)?;
        finite_value("stop_angle_C", self.stop_angle.y)?;
        positive("speed", self.speed)?;
        positive("kp", self.kp)?;
        nonnegative("kd", self.kd)?;
        positive("torque_bound", self.torque_bound)?;
        nonnegative("still_tolerance", self.still_tolerance)?;
        nonnegative("backoff", self.backoff)?;
        positive("timeout", self.timeout)?;
        nonnegative("compliance", self.compliance)?;
        if self.stall_ticks == 0 {
            return Err(Error::InvalidParameter {
                name: "stall_ticks",
                expected: "an integer >= 1",
                value: 0.0,
            });
        }
        // Finite stops (checked above) must also be angles that mean something.
        angles2(&self.stop_angle, "stop_angle")
    }
}

/// Where a [`Homing`] run is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum HomingPhase {
    /// Driving a motor (0 = A, 1 = C) toward its stop.
    Approach(u8),
    /// Backing a motor off its stop after the stall.
    BackOff(u8),
    /// Both offsets found; holding position.
    Done,
    /// Timed out (or a stall's offset overflowed); every later step returns the error.
    Failed,
}

impl HomingPhase {
    /// A name for programs (bindings, logs): `"approach_A"`, `"back_off_A"`, `"approach_C"`,
    /// `"back_off_C"`, `"done"` or `"failed"`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Approach(0) => "approach_A",
            Self::Approach(_) => "approach_C",
            Self::BackOff(0) => "back_off_A",
            Self::BackOff(_) => "back_off_C",
            Self::Done => "done",
            Self::Failed => "failed",
        }
    }
}

/// What one homing step returns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HomingOutput<T> {
    /// Torques to apply at A and C, N m, each within the torque bound.
    pub torque: Vector2<T>,
    /// The phase after this step.
    pub phase: HomingPhase,
    /// The offsets `[A, C]` (rad; true angle = reading + offset) once both are found.
    pub offsets: Option<Vector2<T>>,
}

/// The homing state machine (module docs). Build with [`Homing::new`], call
/// [`Homing::step`] once a tick with the raw readings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Homing<T> {
    config: HomingConfig<T>,
    phase: HomingPhase,
    started: bool,
    reference: Vector2<T>,
    previous: Vector2<T>,
    anchor: T,
    still: u32,
    // Sum of the readings over the still ticks: the stall reading is their mean, which
    // averages out what is left of a bounce on the stop.
    sum: T,
    elapsed: T,
    target: T,
    found: [Option<T>; 2],
    error: Option<Error>,
}

fn get<T: RealField + Copy>(v: &Vector2<T>, i: u8) -> T {
    if i == 0 { v.x } else { v.y }
}

fn set<T: RealField + Copy>(v: &mut Vector2<T>, i: u8, x: T) {
    if i == 0 {
        v.x = x;
    } else {
        v.y = x;
    }
}

impl<T: RealField + Copy> Homing<T> {
    /// A run with these settings. Errors: [`Error::InvalidParameter`] naming the first bad
    /// setting.
    pub fn new(config: HomingConfig<T>) -> Result<Self, Error> {
        config.validate()?;
        Ok(Self {
            config,
            phase: HomingPhase::Approach(0),
            started: false,
            reference: Vector2::zeros(),
            previous: Vector2::zeros(),
            anchor: T::zero(),
            still: 0,
            sum: T::zero(),
            elapsed: T::zero(),
            target: T::zero(),
            found: [None, None],
            error: None,
        })
    }

    /// The phase the run is in.
    pub fn phase(&self) -> HomingPhase {
        self.phase
    }

    /// The offsets `[A, C]` (rad; true angle = reading + offset) once both are found.
    pub fn offsets(&self) -> Option<Vector2<T>> {
        match self.found {
            [Some(a), Some(b)] => Some(Vector2::new(a, b)),
            _ => None,
        }
    }

    fn dir(&self, motor: u8) -> T {
        let d = if motor == 0 {
            self.config.direction[0]
        } else {
            self.config.direction[1]
        };
        d.value()
    }

    /// One tick: the raw encoder readings `[θ̂1, θ̂3]` (rad, unwrapped) and the time since
    /// the last tick `dt` (s, > 0). Returns the torques (within the bound, never NaN) and
    /// the phase.
    ///
    /// Errors: [`Error::NonFinite`] readings, [`Error::InvalidParameter`] for a bad `dt`
    /// (the run's state is left as it was), [`Error::HomingTimeout`] when a motor finds no
    /// stop in time (and on every step after), [`Error::NonFinite`] when the offset of a
    /// stall overflows (readings or settings near the float range; the run fails too).
    pub fn step(&mut self, reading: Vector2<T>, dt: T) -> Result<HomingOutput<T>, Error> {
        if let Some(e) = self.error {
            return Err(e);
        }
        angles2(&reading, "reading")?;
        positive("dt", dt)?;
        if !self.started {
            self.started = true;
            self.reference = reading;
            self.previous = reading;
            self.anchor = reading.x;
        }
        let rate = (reading - self.previous) / dt;
        self.previous = reading;
        let cfg = self.config;
        let bound = cfg.torque_bound;
        // The reference may lead the reading by at most twice the saturating error, so that
        // the push stays at the bound without winding up.
        let lead = bound / cfg.kp * c::<T>(2.0);
        match self.phase {
            HomingPhase::Approach(m) => {
                self.elapsed += dt;
                let s = self.dir(m);
                let r = get(&self.reference, m) + s * cfg.speed * dt;
                let th = get(&reading, m);
                let r = if (r - th) * s > lead {
                    th + s * lead
                } else {
                    r
                };
                set(&mut self.reference, m, r);
            }
            HomingPhase::BackOff(m) => {
                let s = self.dir(m);
                let r = get(&self.reference, m) - s * cfg.speed * dt;
                // Stop the ramp at the target.
                let r = if (r - self.target) * s <= T::zero() {
                    self.target
                } else {
                    r
                };
                set(&mut self.reference, m, r);
            }
            HomingPhase::Done | HomingPhase::Failed => {}
        }
        let raw = (self.reference - reading) * cfg.kp - rate * cfg.kd;
        let clamp = |t: T| {
            if !t.is_finite() {
                T::zero()
            } else {
                t.max(-bound).min(bound)
            }
        };
        let torque = raw.map(clamp);

        match self.phase {
            HomingPhase::Approach(m) => {
                let s = self.dir(m);
                let th = get(&reading, m);
                let pushing = get(&raw, m) * s >= bound;
                if pushing && (th - self.anchor).abs() <= cfg.still_tolerance {
                    self.still = self.still.saturating_add(1);
                    self.sum += th;
                } else {
                    self.anchor = th;
                    self.still = 0;
                    self.sum = T::zero();
                }
                if self.still >= cfg.stall_ticks {
                    let stop = get(&cfg.stop_angle, m);
                    let mean = self.sum / c::<T>(f64::from(self.still));
                    let offset = stop + s * bound * cfg.compliance - mean;
                    if !offset.is_finite() {
                        // Readings or settings near the float range (their sum, or the
                        // bound times the compliance, overflowed): no offset to report.
                        let e = Error::NonFinite {
                            what: "homing offset (readings or settings too large)",
                        };
                        self.error = Some(e);
                        self.phase = HomingPhase::Failed;
                        return Err(e);
                    }
                    if m == 0 {
                        self.found[0] = Some(offset);
                    } else {
                        self.found[1] = Some(offset);
                    }
                    self.target = th - s * cfg.backoff;
                    set(&mut self.reference, m, th);
                    self.phase = HomingPhase::BackOff(m);
                } else if self.elapsed > cfg.timeout {
                    let e = Error::HomingTimeout {
                        motor: m,
                        elapsed: to_f64(self.elapsed),
                    };
                    self.error = Some(e);
                    self.phase = HomingPhase::Failed;
                    return Err(e);
                }
            }
            HomingPhase::BackOff(m) => {
                if get(&self.reference, m) == self.target {
                    if m == 0 {
                        self.phase = HomingPhase::Approach(1);
                        self.elapsed = T::zero();
                        self.still = 0;
                        self.sum = T::zero();
                        self.anchor = reading.y;
                    } else {
                        self.phase = HomingPhase::Done;
                    }
                }
            }
            HomingPhase::Done | HomingPhase::Failed => {}
        }
        Ok(HomingOutput {
            torque,
            phase: self.phase,
            offsets: self.offsets(),
        })
    }
}

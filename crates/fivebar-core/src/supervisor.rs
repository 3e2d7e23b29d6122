//! A safety layer around any control law (see [`Supervisor`]).
use nalgebra::{RealField, Vector2};

use crate::control::{check_inputs, check_limit, saturate};
use crate::util::{c, to_f64, wrap_angle};
use crate::{ControlOutput, Controller, Error, JointPoint, JointState};

/// What a [`Supervisor`] detected. `joint` and `motor` are 0 for A (θ1) and 1 for C (θ3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Fault {
    /// The measured angle moved farther in one period than `max_rate · dt`: an encoder
    /// glitch or a lost count train, not motion.
    Jump {
        /// Which joint.
        joint: u8,
    },
    /// The reading stayed exactly the same for `stale_ticks` ticks while the desired angle
    /// moved more than `stale_motion`: a stuck encoder (or a jammed joint).
    Stale {
        /// Which joint.
        joint: u8,
    },
    /// The wrapped angle error exceeded `max_tracking_error` for `tracking_ticks` ticks in
    /// a row.
    Tracking {
        /// Which joint.
        joint: u8,
    },
    /// A motor stayed saturated for `saturation_ticks` ticks in a row.
    Saturation {
        /// Which motor.
        motor: u8,
    },
}

impl Fault {
    /// A small integer for logs: 1 jump, 2 stale, 3 tracking, 4 saturation (0 is kept for
    /// "none").
    pub fn code(&self) -> u8 {
        match self {
            Self::Jump { .. } => 1,
            Self::Stale { .. } => 2,
            Self::Tracking { .. } => 3,
            Self::Saturation { .. } => 4,
        }
    }
}

impl core::fmt::Display for Fault {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let name = |j: u8| if j == 0 { 'A' } else { 'C' };
        match *self {
            Self::Jump { joint } => write!(f, "angle jump at {}", name(joint)),
            Self::Stale { joint } => write!(f, "stale reading at {}", name(joint)),
            Self::Tracking { joint } => write!(f, "tracking error at {}", name(joint)),
            Self::Saturation { motor } => write!(f, "saturation of motor {}", name(motor)),
        }
    }
}

/// Where the [`Supervisor`] stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SupervisorMode {
    /// The wrapped law runs.
    Normal,
    /// Damping only, until the fault has been clear for `hold_ticks`.
    Safe,
    /// Zero torque, latched until [`Controller::reset`].
    Stopped,
}

impl SupervisorMode {
    /// 0 normal, 1 safe, 2 stopped (for logs).
    pub fn code(&self) -> u8 {
        match self {
            Self::Normal => 0,
            Self::Safe => 1,
            Self::Stopped => 2,
        }
    }
}

/// What the supervisor reports after each step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct SupervisorStatus {
    /// The mode whose torque the last step returned (a step that detects a fault returns
    /// the safe torque; the step that ends the hold still does, the law runs from the next).
    pub mode: SupervisorMode,
    /// A fault detected at this step (`None` on most steps).
    pub event: Option<Fault>,
    /// The fault that last left normal mode (kept after recovery, for the record).
    pub last_fault: Option<Fault>,
    /// Faults since the law last ran `forgive_ticks` ticks clean (or since the reset).
    pub recent_faults: u32,
    /// Faults since the reset.
    pub total_faults: u32,
}

/// The thresholds of a [`Supervisor`]. [`SupervisorConfig::new`] gives values for the
/// project's default rig at 400 Hz.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SupervisorConfig<T> {
    /// Control period, s (the paper: 1/400).
    pub dt: T,
    /// The fastest a motor joint can turn, rad/s: a reading moving faster in one period is
    /// a jump. Default 40 rad/s (the paper's circle needs under 5; 1 N m on the default
    /// rig's inertia cannot reach 40 within the path's margins). At 400 Hz: 0.1 rad, ~510
    /// counts of a 32,000-count encoder.
    pub max_rate: T,
    /// Ticks a reading must stay bit-for-bit the same to be stale. Default 20 (50 ms).
    pub stale_ticks: u32,
    /// How far the desired angle must have moved (rad) since the reading last changed for
    /// a still reading to be stale: the law demands motion. Default 0.01 rad (~50 counts).
    pub stale_motion: T,
    /// Largest wrapped angle error tolerated for long, rad. Default 0.1 rad.
    pub max_tracking_error: T,
    /// Ticks in a row past `max_tracking_error` that make a fault. Default 40 (0.1 s).
    pub tracking_ticks: u32,
    /// Ticks in a row a motor may stay saturated. Default 80 (0.2 s).
    pub saturation_ticks: u32,
    /// Safe-mode damping per joint, N m s/rad. Default 0.05 (0.25 N m at 5 rad/s).
    pub damping: Vector2<T>,
    /// Torque limit per motor, N m (the wrapped law's).
    pub limit: Vector2<T>,
    /// Clean ticks in safe mode before the law resumes. Default 80 (0.2 s).
    pub hold_ticks: u32,
    /// Ticks over which a resumed law is led back to the path. Default 160 (0.4 s).
    pub rejoin_ticks: u32,
    /// Faults without a clean stretch between them that latch [`SupervisorMode::Stopped`].
    /// Default 3.
    pub max_faults: u32,
    /// Clean ticks of the law that forgive the faults before them. Default 400 (1 s).
    pub forgive_ticks: u32,
}

impl<T: RealField + Copy> SupervisorConfig<T> {
    /// The defaults (see each field) for a control period `dt` (s) and a torque limit
    /// `limit` (N m, both motors).
    pub fn new(dt: T, limit: T) -> Self {
        Self {
            dt,
            max_rate: c(40.0),
            stale_ticks: 20,
            stale_motion: c(0.01),
            max_tracking_error: c(0.1),
            tracking_ticks: 40,
            saturation_ticks: 80,
            damping: Vector2::repeat(c(0.05)),
            limit: Vector2::repeat(limit),
            hold_ticks: 80,
            rejoin_ticks: 160,
            max_faults: 3,
            forgive_ticks: 400,
        }
    }

    /// Errors: [`Error::InvalidParameter`] naming the first bad field (periods, rates, angles
    /// and limits finite and > 0, damping finite and >= 0, tick counts >= 1).
    pub fn validate(&self) -> Result<(), Error> {
        for (name, v) in [
            ("dt", self.dt),
            ("max_rate", self.max_rate),
            ("stale_motion", self.stale_motion),
            ("max_tracking_error", self.max_tracking_error),
        ] {
            if !(v.is_finite() && v > T::zero()) {
                return Err(Error::InvalidParameter {
                    name,
                    expected: "a finite value > 0",
                    value: to_f64(v),
                });
            }
        }
        check_limit(&self.limit)?;
        crate::control::check_gains("damping", &self.damping)?;
        for (name, n) in [
            ("stale_ticks", self.stale_ticks),
            ("tracking_ticks", self.tracking_ticks),
            ("saturation_ticks", self.saturation_ticks),
            ("hold_ticks", self.hold_ticks),
            ("rejoin_ticks", self.rejoin_ticks),
            ("max_faults", self.max_faults),
            ("forgive_ticks", self.forgive_ticks),
        ] {
            if n == 0 {
                return Err(Error::InvalidParameter {
                    name,
                    expected: "an integer >= 1",
                    value: 0.0,
                });
            }
        }
        Ok(())
    }
}

/// Per-joint counters of the detectors.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Watch<T> {
    /// The previous reading (None before the first step).
    previous: Option<Vector2<T>>,
    /// The backward difference of the readings, rad/s (zero across a jump).
    rate: Vector2<T>,
    /// Ticks each reading has stayed the same.
    still: [u32; 2],
    /// The desired angle when each reading last changed.
    desired_at_change: Vector2<T>,
    /// Ticks in a row past the tracking bound.
    tracking: [u32; 2],
    /// Ticks in a row saturated.
    saturated: [u32; 2],
}

impl<T: RealField + Copy> Watch<T> {
    fn new() -> Self {
        Self {
            previous: None,
            rate: Vector2::zeros(),
            still: [0; 2],
            desired_at_change: Vector2::zeros(),
            tracking: [0; 2],
            saturated: [0; 2],
        }
    }
}

/// Any [`Controller`] with a safety layer. It is itself a [`Controller`], so a
/// [`crate::Tick`] runs it as it runs the bare law; [`Supervisor::status`] tells what
/// happened at the last step.
///
/// A safety layer around any control law: it watches the measured angles and the law's
/// output for what the rig cannot do or should not keep doing, falls back to damping, and
/// stops for good when faults keep coming.
///
/// # Policy
///
/// - **Normal**: the wrapped law runs; every detector is armed.
/// - **Safe** (on any fault): damping only, `τ = -D θ̇` (saturated), flagged as degraded,
///   with θ̇ the supervisor's own backward difference of the readings, taken as zero across
///   a jump (the caller's rate estimate is what a glitch corrupts: damping on it would drive
///   the rig). Only the jump detector stays armed (the law demands nothing, so a still
///   reading proves nothing, and tracking is not attempted). After `hold_ticks` ticks in a
///   row with no jump the law is reset (integrators cleared) and resumed: a fault that has
///   cleared stays cleared, one that has not is detected again.
/// - **Rejoin** (the first `rejoin_ticks` of a resumed law): the path has moved on while
///   the rig was held, so the law is led back to it rather than thrown at it: its desired
///   point is the path less the error at the resume, `e0 (1 - s(x))` with `s` the cubic
///   smoothstep over the rejoin (rates and accelerations differentiated to match). The
///   detectors judge the law against that target.
/// - **Stopped** (latched): zero torque once `max_faults` faults have come without
///   `forgive_ticks` fault-free ticks of the law between them. Only [`Controller::reset`]
///   leaves it: a rig that keeps faulting needs a person.
///
/// # Limits
///
/// Safe mode brakes only what it can see: a joint whose encoder is stuck reads no motion, so
/// it coasts (on a horizontal rig nothing else stops it), and the law, when it resumes, may
/// find the rig far from the path (`examples/faults.rs` measures this: a stuck encoder is
/// better left to the law than to damping on the default rig). A tick that refuses a NaN
/// reading does not call its law, so the supervisor sees the gap as a jump when readings
/// return.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Supervisor<T, C> {
    inner: C,
    config: SupervisorConfig<T>,
    mode: SupervisorMode,
    watch: Watch<T>,
    /// The error at the resume (rad) and the ticks since, while the law rejoins the path.
    rejoin: Option<(Vector2<T>, u32)>,
    /// Ticks in the current mode without a fault.
    clean: u32,
    status: SupervisorStatus,
}

fn pair<T: RealField + Copy>(v: &Vector2<T>) -> [T; 2] {
    [v.x, v.y]
}

impl<T: RealField + Copy, C: Controller<T>> Supervisor<T, C> {
    /// `inner` under supervision with `config`. Errors: an invalid config
    /// ([`SupervisorConfig::validate`]).
    pub fn new(inner: C, config: SupervisorConfig<T>) -> Result<Self, Error> {
        config.validate()?;
        Ok(Self {
            inner,
            config,
            mode: SupervisorMode::Normal,
            watch: Watch::new(),
            rejoin: None,
            clean: 0,
            status: SupervisorStatus {
                mode: SupervisorMode::Normal,
                event: None,
                last_fault: None,
                recent_faults: 0,
                total_faults: 0,
            },
        })
    }

    /// What happened at the last step.
    pub fn status(&self) -> &SupervisorStatus {
        &self.status
    }

    /// The wrapped law.
    pub fn inner(&self) -> &C {
        &self.inner
    }

    /// The thresholds.
    pub fn config(&self) -> &SupervisorConfig<T> {
        &self.config
    }

    /// The jump detector (armed in every mode but stopped); also keeps the stale counters.
    fn jump_and_stale(&mut self, m: &JointState<T>, d: &JointPoint<T>) -> Option<Fault> {
        let bound = self.config.max_rate * self.config.dt;
        let previous = self.watch.previous.replace(m.theta);
        let [mut at0, mut at1] = pair(&self.watch.desired_at_change);
        let [still0, still1] = &mut self.watch.still;
        let joints = [
            (
                m.theta.x,
                previous.map(|p| p.x),
                d.theta.x,
                still0,
                &mut at0,
            ),
            (
                m.theta.y,
                previous.map(|p| p.y),
                d.theta.y,
                still1,
                &mut at1,
            ),
        ];
        let mut fault = None;
        let mut rate = [T::zero(); 2];
        for ((j, (now, before, desired, still, at)), r) in
            joints.into_iter().enumerate().zip(rate.iter_mut())
        {
            if let Some(b) = before.filter(|b| (now - *b).abs() <= bound) {
                *r = (now - b) / self.config.dt;
            }
            match before {
                Some(b) if now == b => *still = still.saturating_add(1),
                _ => {
                    *still = 0;
                    *at = desired;
                }
            }
            if before.is_some_and(|b| (now - b).abs() > bound) && fault.is_none() {
                fault = Some(Fault::Jump { joint: j as u8 });
            }
        }
        self.watch.desired_at_change = Vector2::new(at0, at1);
        self.watch.rate = Vector2::new(rate[0], rate[1]);
        fault
    }

    /// The detectors that need the law running: stale, tracking, saturation.
    fn law_faults(
        &mut self,
        m: &JointState<T>,
        d: &JointPoint<T>,
        out: &ControlOutput<T>,
    ) -> Option<Fault> {
        let cfg = self.config;
        let at = self.watch.desired_at_change;
        let [still0, still1] = self.watch.still;
        let [tr0, tr1] = &mut self.watch.tracking;
        let [sat0, sat1] = &mut self.watch.saturated;
        let [s0, s1] = out.saturated;
        let joints = [
            (
                d.theta.x - m.theta.x,
                d.theta.x - at.x,
                still0,
                tr0,
                sat0,
                s0,
            ),
            (
                d.theta.y - m.theta.y,
                d.theta.y - at.y,
                still1,
                tr1,
                sat1,
                s1,
            ),
        ];
        let mut fault = None;
        for (j, (error, moved, still, tr, sat, saturated)) in joints.into_iter().enumerate() {
            let j = j as u8;
            *tr = if wrap_angle(error).abs() > cfg.max_tracking_error {
                tr.saturating_add(1)
            } else {
                0
            };
            *sat = if saturated { sat.saturating_add(1) } else { 0 };
            let found = if still >= cfg.stale_ticks && wrap_angle(moved).abs() > cfg.stale_motion {
                Some(Fault::Stale { joint: j })
            } else if *tr >= cfg.tracking_ticks {
                Some(Fault::Tracking { joint: j })
            } else if *sat >= cfg.saturation_ticks {
                Some(Fault::Saturation { motor: j })
            } else {
                None
            };
            fault = fault.or(found);
        }
        fault
    }

    /// The desired point the law is given: the path's, or while rejoining the path less the
    /// share of the resume's error still to take up (and the rejoin clock advanced).
    fn target(&mut self, d: &JointPoint<T>) -> JointPoint<T> {
        let Some((e0, k)) = self.rejoin else {
            return *d;
        };
        let n = self.config.rejoin_ticks;
        // Only a law in normal mode rejoins: a fault clears the rejoin.
        if k >= n {
            self.rejoin = None;
            return *d;
        }
        self.rejoin = Some((e0, k.saturating_add(1)));
        let span = c::<T>(f64::from(n)) * self.config.dt;
        let x = c::<T>(f64::from(k)) / c::<T>(f64::from(n));
        let (two, three, six) = (c::<T>(2.0), c::<T>(3.0), c::<T>(6.0));
        // s = 3x² - 2x³: from 0 to 1 with zero slope at both ends.
        let s = x * x * (three - two * x);
        let ds = six * x * (T::one() - x) / span;
        let dds = (six - c::<T>(12.0) * x) / (span * span);
        JointPoint {
            theta: d.theta - e0 * (T::one() - s),
            omega: d.omega + e0 * ds,
            alpha: d.alpha + e0 * dds,
        }
    }

    fn enter_fault(&mut self, fault: Fault) {
        self.status.event = Some(fault);
        self.status.last_fault = Some(fault);
        self.status.total_faults = self.status.total_faults.saturating_add(1);
        self.status.recent_faults = self.status.recent_faults.saturating_add(1);
        self.clean = 0;
        self.rejoin = None;
        self.watch.tracking = [0; 2];
        self.watch.saturated = [0; 2];
        self.mode = if self.status.recent_faults >= self.config.max_faults {
            SupervisorMode::Stopped
        } else {
            SupervisorMode::Safe
        };
    }
}

impl<T: RealField + Copy, C: Controller<T>> Controller<T> for Supervisor<T, C> {
    /// One supervised step. The status's mode is the one whose torque the step returns:
    /// the step that detects a fault already returns the safe torque.
    fn step(&mut self, m: &JointState<T>, d: &JointPoint<T>) -> Result<ControlOutput<T>, Error> {
        check_inputs(m, d)?;
        self.status.event = None;
        // The mode whose torque this step returns (the hold's last tick is still safe).
        let mut ran = self.mode;
        if self.mode != SupervisorMode::Stopped {
            let target = self.target(d);
            let d = &target;
            let jump = self.jump_and_stale(m, d);
            if self.mode == SupervisorMode::Safe {
                if let Some(f) = jump {
                    self.enter_fault(f);
                } else {
                    self.clean = self.clean.saturating_add(1);
                    if self.clean >= self.config.hold_ticks {
                        // Resume from a clean slate: no windup from before the fault, and
                        // the stale clock starts now.
                        self.inner.reset();
                        self.mode = SupervisorMode::Normal;
                        self.clean = 0;
                        self.watch.still = [0; 2];
                        self.watch.desired_at_change = d.theta;
                        let e0 = Vector2::new(
                            wrap_angle(d.theta.x - m.theta.x),
                            wrap_angle(d.theta.y - m.theta.y),
                        );
                        self.rejoin = Some((e0, 0));
                    }
                }
            } else {
                let law = self.inner.step(m, d)?;
                match jump.or_else(|| self.law_faults(m, d, &law)) {
                    Some(f) => self.enter_fault(f),
                    None => {
                        self.clean = self.clean.saturating_add(1);
                        if self.clean >= self.config.forgive_ticks {
                            self.status.recent_faults = 0;
                        }
                        self.status.mode = SupervisorMode::Normal;
                        return Ok(law);
                    }
                }
            }
            // A law resumed at this tick runs from the next: its first step is the one
            // whose detectors start clean.
            if self.mode != SupervisorMode::Normal {
                ran = self.mode;
            }
        }
        self.status.mode = ran;
        let tau = match ran {
            SupervisorMode::Stopped => Vector2::zeros(),
            _ => -self.config.damping.component_mul(&self.watch.rate),
        };
        let mut out = saturate(tau, &self.config.limit);
        out.degraded = true;
        Ok(out)
    }

    /// Clears the law, the detectors and the fault history, and leaves any mode (the only
    /// way out of [`SupervisorMode::Stopped`]).
    fn reset(&mut self) {
        self.inner.reset();
        self.mode = SupervisorMode::Normal;
        self.watch = Watch::new();
        self.rejoin = None;
        self.clean = 0;
        self.status = SupervisorStatus {
            mode: SupervisorMode::Normal,
            event: None,
            last_fault: None,
            recent_faults: 0,
            total_faults: 0,
        };
    }
}

//! A safety layer around any control law (see [`Supervisor`]).
use nalgebra::{RealField, Vector2};

use crate::control::{check_inputs, check_limit, saturate};
use crate::util::{c, positive, wrap_angle};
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
    /// moved more than `stale_motion`: a stuck encoder (or a jammed joint). Also reported
    /// when a bridged reading stays stale for `max_blind_ticks` (then stopped).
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
    /// A motor stayed saturated for `saturation_ticks` ticks in a row and its joint's error
    /// is still not shrinking.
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
    /// A joint's reading is stale: the law runs with that joint's reading and rate replaced
    /// by the path's (its feed-forward, no feedback on that joint) until the reading moves
    /// again (a resynchronisation) or `max_blind_ticks` pass (then stopped).
    Blind,
}

impl SupervisorMode {
    /// 0 normal, 1 safe, 2 stopped, 3 blind (for logs).
    pub fn code(&self) -> u8 {
        match self {
            Self::Normal => 0,
            Self::Safe => 1,
            Self::Stopped => 2,
            Self::Blind => 3,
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
    /// Ticks a reading must stay bit-for-bit the same to be stale. Default 5 (12.5 ms): the
    /// evidence is `stale_motion` (a rig that follows its path cannot miss 0.01 rad of it
    /// without its reading changing by a count); this only rules out a reading that repeats
    /// for a tick or two where a joint reverses, and every tick more is a tick the law
    /// pushes blind at its limit (`examples/faults.rs`: at 20 the stuck encoder's peak error
    /// was 2.1x that at 5).
    pub stale_ticks: u32,
    /// How far the desired angle must have moved (rad) since the reading last changed for
    /// a still reading to be stale: the law demands motion. Default 0.01 rad (~50 counts).
    pub stale_motion: T,
    /// Largest wrapped angle error tolerated for long, rad. Default 0.1 rad.
    pub max_tracking_error: T,
    /// Ticks in a row past `max_tracking_error` that make a fault. Default 40 (0.1 s).
    pub tracking_ticks: u32,
    /// Ticks in a row a motor may stay saturated: at the count, a law still losing ground on
    /// that joint (its error not shrinking) has stalled, one gaining it is recovering (a
    /// motor back after a dropout) and is left to finish. Default 80 (0.2 s).
    pub saturation_ticks: u32,
    /// Safe-mode damping per joint, N m s/rad. Default 0.05 (0.25 N m at 5 rad/s).
    pub damping: Vector2<T>,
    /// Torque limit per motor, N m (the wrapped law's).
    pub limit: Vector2<T>,
    /// Clean ticks in safe mode before the law resumes. Default 80 (0.2 s).
    pub hold_ticks: u32,
    /// Most ticks a stale joint is bridged on the path's feed-forward
    /// ([`SupervisorMode::Blind`]) before the supervisor stops. Default 200 (0.5 s).
    pub max_blind_ticks: u32,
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
            stale_ticks: 5,
            stale_motion: c(0.01),
            max_tracking_error: c(0.1),
            tracking_ticks: 40,
            saturation_ticks: 80,
            damping: Vector2::repeat(c(0.05)),
            limit: Vector2::repeat(limit),
            hold_ticks: 80,
            max_blind_ticks: 200,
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
            positive(name, v)?;
        }
        check_limit(&self.limit)?;
        crate::control::check_gains("damping", &self.damping)?;
        for (name, n) in [
            ("stale_ticks", self.stale_ticks),
            ("tracking_ticks", self.tracking_ticks),
            ("saturation_ticks", self.saturation_ticks),
            ("hold_ticks", self.hold_ticks),
            ("max_blind_ticks", self.max_blind_ticks),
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
    /// The path's point at the previous step, as the caller gave it (None before the first).
    desired: Option<JointPoint<T>>,
    /// The backward difference of the readings, rad/s (zero across a jump or a gap).
    rate: Vector2<T>,
    /// Ticks each reading has stayed the same.
    still: [u32; 2],
    /// The desired angle when each reading last changed.
    desired_at_change: Vector2<T>,
    /// Ticks in a row past the tracking bound.
    tracking: [u32; 2],
    /// Ticks in a row saturated.
    saturated: [u32; 2],
    /// The wrapped angle error the law was judged on at the previous step, rad.
    error: Vector2<T>,
}

impl<T: RealField + Copy> Watch<T> {
    fn new() -> Self {
        Self {
            previous: None,
            desired: None,
            rate: Vector2::zeros(),
            still: [0; 2],
            desired_at_change: Vector2::zeros(),
            tracking: [0; 2],
            saturated: [0; 2],
            error: Vector2::zeros(),
        }
    }
}

/// What the reading detectors found at a step.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Seen {
    /// A jump the rig cannot make.
    jump: Option<Fault>,
    /// Per joint, a reading that moved again after a stale stretch (or while bridged).
    resumed: [bool; 2],
    /// The path moved more since the last step than one period allows: steps were missed
    /// (the caller refused its input, or did not call), so the readings are compared
    /// across an unknown time.
    gap: bool,
    /// Per joint, a still reading while the path moved ([`Fault::Stale`]'s condition).
    stale: [bool; 2],
}

/// Any [`Controller`] with a safety layer. It is itself a [`Controller`], so a
/// [`crate::Tick`] runs it as it runs the bare law; [`Supervisor::status`] tells what
/// happened at the last step.
///
/// A safety layer around any control law: it watches the measured angles and the law's
/// output for what the rig cannot do or should not keep doing, answers each fault with what
/// helps against it, and stops for good when faults keep coming. The measure of each answer
/// is the bare law under the same fault (`examples/faults.rs`): the supervisor must not make
/// the peak error worse, nor keep a rig from recovering that the bare law brings back.
///
/// # Policy
///
/// - **Normal**: the wrapped law runs; every detector is armed.
/// - **Safe** (on a jump, a tracking error or saturation): damping only, `τ = -D θ̇`
///   (saturated), flagged as degraded, with θ̇ the supervisor's own backward difference of
///   the readings, taken as zero across a jump (the caller's rate estimate is what a glitch
///   corrupts: damping on it would drive the rig). Only the jump detector stays armed (the
///   law demands nothing, so a still reading proves nothing, and tracking is not
///   attempted). After `hold_ticks` ticks in a row with no jump the law is reset
///   (integrators cleared) and resumed: a fault that has cleared stays cleared, one that
///   has not is detected again.
/// - **Blind** (on a stale reading): damping cannot brake a joint whose encoder reads no
///   motion, and on a horizontal rig nothing else does: under damping alone the stuck joint
///   coasts off the path, where the bare law, misled but active, at least keeps the motors
///   doing what the path needs, and stopping leaves both joints to coast. So the law
///   keeps running, with the stale joint's reading and rate replaced by the path's own (the
///   law's feed-forward on that joint, feedback on the other), flagged as degraded. The
///   first change of that reading ends it (a resynchronisation, below). A reading still
///   stale after `max_blind_ticks` stops the rig.
/// - **Rejoin** (the first `rejoin_ticks` of a law resumed after safe mode): the path has
///   moved on while the rig was held, so the law is led back to it rather than thrown at
///   it: its desired point is the path less the error at the resume, `e0 (1 - s(x))` with
///   `s` the cubic smoothstep over the rejoin (rates and accelerations differentiated to
///   match). The detectors judge the law against that target.
/// - **Resynchronisation**: readings back after missed steps, or a reading that moves again
///   after a stale stretch, are not a jump: they are where the rig now is. A
///   [`crate::Tick`] that refuses its input (a NaN reading) does not call its law, so the
///   supervisor sees the readings on either side of the gap as consecutive; it recognises
///   the gap by the path, which moved farther since the last step than its own rates allow
///   for one period (by more than a quarter of the jump bound `max_rate · dt`). The law
///   goes on from the new reading exactly as it would bare (it was running, so nothing is
///   to be reset or led back: a rejoin there only slows the catch-up, 5 % more peak error on
///   the NaN fault), and the tracking detector stays off for `rejoin_ticks` while it
///   catches up (the error it finds is the gap's, not the law's).
/// - **Stopped** (latched): zero torque once `max_faults` faults have come without
///   `forgive_ticks` fault-free ticks of the law between them, or when a stale reading has
///   been bridged for `max_blind_ticks`. Only [`Controller::reset`] leaves it: a rig that
///   keeps faulting needs a person.
///
/// # Limits
///
/// Blind running is open loop on the stale joint: it is as good as the law's feed-forward
/// (computed torque on a good model follows the path for a fraction of a second; PD, which
/// has none, gives that joint zero torque, so it coasts), which is why it is bounded; and
/// the ticks before the stale reading is recognised are the bare law's. A gap while the
/// path is at rest cannot be seen: readings across it that moved farther than the jump
/// bound are taken as a jump (safe mode, then the law resumes). A jump is answered with
/// damping because the bad reading is a wrong one, not a late one: the law on it would
/// drive the rig (on the 1000-count glitch, safe mode cut the peak error by 14 %).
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
    /// The joints bridged on the path while in [`SupervisorMode::Blind`].
    blind: [bool; 2],
    /// Steps left in which the tracking detector is off after a resynchronisation.
    grace: u32,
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
            blind: [false; 2],
            grace: 0,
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

    /// Whether the path `d` is not the continuation by one period of the previous step's:
    /// the trapezoidal prediction from the two steps' rates is exact to third order in `dt`,
    /// so a miss of a quarter of the jump bound is a gap of several periods.
    fn gap(&self, d: &JointPoint<T>) -> bool {
        let Some(before) = self.watch.desired else {
            return false;
        };
        let half = c::<T>(0.5) * self.config.dt;
        let predicted = before.theta + (before.omega + d.omega) * half;
        let tolerance = c::<T>(0.25) * self.config.max_rate * self.config.dt;
        (d.theta - predicted)
            .iter()
            .any(|e| wrap_angle(*e).abs() > tolerance)
    }

    /// The reading detectors (armed in every mode but stopped): jump, resumption, gap,
    /// and the stale condition; also keeps the supervisor's own rates.
    fn observe(&mut self, m: &JointState<T>, d: &JointPoint<T>) -> Seen {
        let cfg = self.config;
        let bound = cfg.max_rate * cfg.dt;
        let gap = self.gap(d);
        self.watch.desired = Some(*d);
        let previous = self.watch.previous.replace(m.theta);
        let mut at = pair(&self.watch.desired_at_change);
        let mut rate = [T::zero(); 2];
        let mut seen = Seen {
            jump: None,
            resumed: [false; 2],
            gap,
            stale: [false; 2],
        };
        let (now, desired) = (pair(&m.theta), pair(&d.theta));
        for j in 0..2 {
            let (Some(now), Some(desired), Some(at), Some(r), Some(still)) = (
                now.get(j).copied(),
                desired.get(j).copied(),
                at.get_mut(j),
                rate.get_mut(j),
                self.watch.still.get_mut(j),
            ) else {
                continue;
            };
            let before = previous.map(|p| if j == 0 { p.x } else { p.y });
            let moved_since = wrap_angle(desired - *at).abs() > cfg.stale_motion;
            let was_stale = *still >= cfg.stale_ticks && moved_since;
            let bridged = self.blind.get(j).copied().unwrap_or(false);
            match before {
                Some(b) if now == b => {
                    *still = still.saturating_add(1);
                }
                Some(b) => {
                    let resumed = was_stale || bridged;
                    if let Some(x) = seen.resumed.get_mut(j) {
                        *x = resumed;
                    }
                    let within = (now - b).abs() <= bound;
                    if within && !gap && !resumed {
                        *r = (now - b) / cfg.dt;
                    }
                    if !within && !gap && !resumed && seen.jump.is_none() {
                        seen.jump = Some(Fault::Jump { joint: j as u8 });
                    }
                    *still = 0;
                    *at = desired;
                }
                None => {
                    *still = 0;
                    *at = desired;
                }
            }
            if gap {
                // Stillness across missed steps proves nothing: the clock restarts.
                *still = 0;
                *at = desired;
            }
            let stale =
                *still >= cfg.stale_ticks && wrap_angle(desired - *at).abs() > cfg.stale_motion;
            if let Some(x) = seen.stale.get_mut(j) {
                *x = stale;
            }
        }
        self.watch.desired_at_change = Vector2::new(at[0], at[1]);
        self.watch.rate = Vector2::new(rate[0], rate[1]);
        seen
    }

    /// The detectors that need the law's output: tracking, saturation.
    fn law_faults(
        &mut self,
        m: &JointState<T>,
        d: &JointPoint<T>,
        out: &ControlOutput<T>,
    ) -> Option<Fault> {
        let cfg = self.config;
        let error = Vector2::new(
            wrap_angle(d.theta.x - m.theta.x),
            wrap_angle(d.theta.y - m.theta.y),
        );
        let before = core::mem::replace(&mut self.watch.error, error);
        self.grace = self.grace.saturating_sub(1);
        let [tr0, tr1] = &mut self.watch.tracking;
        let [sat0, sat1] = &mut self.watch.saturated;
        let [s0, s1] = out.saturated;
        let joints = [
            (error.x, before.x, tr0, sat0, s0),
            (error.y, before.y, tr1, sat1, s1),
        ];
        let mut fault = None;
        for (j, (error, before, tr, sat, saturated)) in joints.into_iter().enumerate() {
            let j = j as u8;
            *tr = if error.abs() > cfg.max_tracking_error && self.grace == 0 {
                tr.saturating_add(1)
            } else {
                0
            };
            *sat = if saturated { sat.saturating_add(1) } else { 0 };
            // A law at its limit that is gaining ground is recovering (a motor back after a
            // dropout): only one still losing it when the count is reached has stalled.
            let losing = error.abs() >= before.abs();
            let found = if *tr >= cfg.tracking_ticks {
                Some(Fault::Tracking { joint: j })
            } else if *sat >= cfg.saturation_ticks && losing {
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

    /// Starts a rejoin of the path `d` from the reading `m` (the detectors' counters of the
    /// law start clean).
    fn start_rejoin(&mut self, m: &JointState<T>, d: &JointPoint<T>) {
        let e0 = Vector2::new(
            wrap_angle(d.theta.x - m.theta.x),
            wrap_angle(d.theta.y - m.theta.y),
        );
        self.rejoin = Some((e0, 0));
        self.watch.tracking = [0; 2];
        self.watch.saturated = [0; 2];
    }

    /// Readings back after missed steps or a stale stretch: the law takes the path up from
    /// where the rig now reads, as it would bare, and is not judged on tracking while it
    /// does (`rejoin_ticks`).
    fn resynchronise(&mut self) {
        self.rejoin = None;
        self.grace = self.config.rejoin_ticks;
        self.watch.tracking = [0; 2];
        self.watch.saturated = [0; 2];
    }

    fn count_fault(&mut self, fault: Fault) {
        self.status.event = Some(fault);
        self.status.last_fault = Some(fault);
        self.status.total_faults = self.status.total_faults.saturating_add(1);
        self.status.recent_faults = self.status.recent_faults.saturating_add(1);
        self.clean = 0;
        self.rejoin = None;
        self.watch.tracking = [0; 2];
        self.watch.saturated = [0; 2];
        self.blind = [false; 2];
    }

    /// `fault` answered with `mode` (or stopped, if faults have come too often).
    fn enter_fault(&mut self, fault: Fault, mode: SupervisorMode) {
        self.count_fault(fault);
        self.mode = if self.status.recent_faults >= self.config.max_faults {
            SupervisorMode::Stopped
        } else {
            mode
        };
    }

    /// The law on `m` with the bridged joints' readings and rates replaced by `d`'s.
    fn bridged_step(
        &mut self,
        m: &JointState<T>,
        d: &JointPoint<T>,
    ) -> Result<ControlOutput<T>, Error> {
        let mut seen = *m;
        let [a, c] = self.blind;
        if a {
            seen.theta.x = d.theta.x;
            seen.omega.x = d.omega.x;
        }
        if c {
            seen.theta.y = d.theta.y;
            seen.omega.y = d.omega.y;
        }
        let mut out = self.inner.step(&seen, d)?;
        out.degraded = true;
        Ok(out)
    }

    /// A normal step of the law on `d` (the rejoin's target), with its detectors.
    fn normal_step(
        &mut self,
        m: &JointState<T>,
        d: &JointPoint<T>,
    ) -> Result<Option<ControlOutput<T>>, Error> {
        let law = self.inner.step(m, d)?;
        match self.law_faults(m, d, &law) {
            Some(f) => {
                self.enter_fault(f, SupervisorMode::Safe);
                Ok(None)
            }
            None => {
                self.clean = self.clean.saturating_add(1);
                if self.clean >= self.config.forgive_ticks {
                    self.status.recent_faults = 0;
                }
                Ok(Some(law))
            }
        }
    }
}

impl<T: RealField + Copy, C: Controller<T>> Controller<T> for Supervisor<T, C> {
    /// One supervised step. The status's mode is the one whose torque the step returns:
    /// the step that detects a fault already returns that fault's answer.
    fn step(&mut self, m: &JointState<T>, d: &JointPoint<T>) -> Result<ControlOutput<T>, Error> {
        check_inputs(m, d)?;
        self.status.event = None;
        if self.mode != SupervisorMode::Stopped {
            let seen = self.observe(m, d);
            match self.mode {
                SupervisorMode::Normal => {
                    if let Some(f) = seen.jump {
                        self.enter_fault(f, SupervisorMode::Safe);
                    } else if let Some(j) = seen.stale.iter().position(|s| *s) {
                        self.enter_fault(Fault::Stale { joint: j as u8 }, SupervisorMode::Blind);
                        if self.mode == SupervisorMode::Blind {
                            self.blind = seen.stale;
                        }
                    } else {
                        if seen.gap || seen.resumed.iter().any(|r| *r) {
                            self.resynchronise();
                        }
                        let target = self.target(d);
                        if let Some(law) = self.normal_step(m, &target)? {
                            self.status.mode = SupervisorMode::Normal;
                            return Ok(law);
                        }
                    }
                }
                SupervisorMode::Blind => {
                    for (b, r) in self.blind.iter_mut().zip(seen.resumed) {
                        *b = *b && !r && !seen.gap;
                    }
                    if let Some(f) = seen.jump {
                        self.enter_fault(f, SupervisorMode::Safe);
                    } else if !self.blind.iter().any(|b| *b) {
                        // The reading is back: the law rejoins the path from it.
                        self.mode = SupervisorMode::Normal;
                        self.clean = 0;
                        self.resynchronise();
                        let target = self.target(d);
                        if let Some(law) = self.normal_step(m, &target)? {
                            self.status.mode = SupervisorMode::Normal;
                            return Ok(law);
                        }
                    } else {
                        self.clean = self.clean.saturating_add(1);
                        if self.clean >= self.config.max_blind_ticks {
                            let joint = self.blind.iter().position(|b| *b).unwrap_or(0) as u8;
                            self.count_fault(Fault::Stale { joint });
                            self.mode = SupervisorMode::Stopped;
                        } else {
                            // A second joint going stale is bridged too.
                            for (b, s) in self.blind.iter_mut().zip(seen.stale) {
                                *b = *b || s;
                            }
                            self.status.mode = SupervisorMode::Blind;
                            return self.bridged_step(m, d);
                        }
                    }
                }
                SupervisorMode::Safe => {
                    if let Some(f) = seen.jump {
                        self.enter_fault(f, SupervisorMode::Safe);
                    } else {
                        self.clean = self.clean.saturating_add(1);
                        if self.clean >= self.config.hold_ticks {
                            // Resume from a clean slate: no windup from before the fault,
                            // and the stale clock starts now. The law runs from the next
                            // step: this one, the hold's last, is still safe.
                            self.inner.reset();
                            self.mode = SupervisorMode::Normal;
                            self.clean = 0;
                            self.watch.still = [0; 2];
                            self.watch.desired_at_change = d.theta;
                            self.start_rejoin(m, d);
                            self.status.mode = SupervisorMode::Safe;
                            return Ok(self.safe_torque());
                        }
                    }
                }
                SupervisorMode::Stopped => {}
            }
        }
        // A fault was found at this step, or the rig is held or stopped.
        match self.mode {
            SupervisorMode::Blind => {
                self.status.mode = SupervisorMode::Blind;
                self.bridged_step(m, d)
            }
            mode => {
                self.status.mode = mode;
                Ok(self.safe_torque())
            }
        }
    }

    /// Clears the law, the detectors and the fault history, and leaves any mode (the only
    /// way out of [`SupervisorMode::Stopped`]).
    fn reset(&mut self) {
        self.inner.reset();
        self.mode = SupervisorMode::Normal;
        self.watch = Watch::new();
        self.rejoin = None;
        self.clean = 0;
        self.blind = [false; 2];
        self.grace = 0;
        self.status = SupervisorStatus {
            mode: SupervisorMode::Normal,
            event: None,
            last_fault: None,
            recent_faults: 0,
            total_faults: 0,
        };
    }
}

impl<T: RealField + Copy, C> Supervisor<T, C> {
    /// The torque of safe mode (damping on the supervisor's own rates) or, stopped, zero;
    /// saturated and flagged as degraded.
    fn safe_torque(&self) -> ControlOutput<T> {
        let tau = match self.mode {
            SupervisorMode::Stopped => Vector2::zeros(),
            _ => -self.config.damping.component_mul(&self.watch.rate),
        };
        let mut out = saturate(tau, &self.config.limit);
        out.degraded = true;
        out
    }
}

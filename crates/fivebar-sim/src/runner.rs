//! The closed-loop runner: a scenario in, time series and a summary out.

use std::ops::ControlFlow;
use std::path::Path;

use fivebar_core::{
    AdaptiveComputedTorque, Assembly, ComputedTorque, ComputedTorqueIntegral, ControlOutput,
    Controller, Encoder, ExcitationCheck, FiveBar, FourierTrajectory, Impedance, JointPath,
    JointPoint, JointState, JointTrajectory, Pd, Rates, Supervisor, SupervisorConfig,
    SupervisorStatus, TaskPoint, TaskTrajectory, Tick, TrackingObserver,
};
use nalgebra::Vector2;

use crate::log::RunLog;
use crate::plant::{Plant, PlantConfig};
use crate::record::{Sample, Series};
use crate::scenario::{
    ControllerSpec, FaultKind, Scenario, ScoreWindow, TrajectorySpec, VelocityEstimate,
};
use crate::{ForceField, HardStops, SimError};

/// A loop gap at P above this (m) means the physics has come apart: the run stops.
pub const DIVERGED_GAP: f64 = 1e-3;

/// The figures of a run. All but `max_gap` and `steps` are taken over the scoring window.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Summary {
    /// RMS of the tracking error of P, mm.
    pub rms_error_mm: f64,
    /// Largest tracking error of P, mm.
    pub max_error_mm: f64,
    /// Largest applied torque magnitude on either motor, N m.
    pub peak_torque: f64,
    /// RMS of the applied torques over both motors, N m.
    pub rms_torque: f64,
    /// Fraction of scored ticks with either motor saturated, in [0, 1].
    pub saturation_fraction: f64,
    /// Fraction of scored ticks in degraded mode, in [0, 1].
    pub degraded_fraction: f64,
    /// Largest loop-closure gap at P over the whole run, m.
    pub max_gap: f64,
    /// The scoring window, s.
    pub window: ScoreWindow,
    /// Ticks inside the scoring window.
    pub scored_steps: usize,
    /// Ticks in the run.
    pub steps: usize,
}

/// What a run returns.
#[derive(Debug, Clone, PartialEq)]
pub struct RunResult {
    /// One sample per control tick.
    pub series: Series,
    /// The figures.
    pub summary: Summary,
}

/// Where a run is, for a progress callback.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Simulated time of the tick just done, s.
    pub time: f64,
    /// Simulated time the run will reach, s.
    pub duration: f64,
    /// Ticks done.
    pub step: usize,
    /// Ticks in the run.
    pub steps: usize,
}

/// The task-space paths as one type. An [`TrajectorySpec::Excitation`] is a joint-space
/// path with no task-space form of its own (its P depends on the rig): sampled here it is
/// NaN, so a [`JointTrajectory`] refuses it as non-finite; the runner samples it directly.
impl TaskTrajectory<f64> for TrajectorySpec {
    fn duration(&self) -> f64 {
        TrajectorySpec::duration(self)
    }

    fn sample(&self, t: f64) -> TaskPoint<f64> {
        match self {
            Self::Circle(c) => c.sample(t),
            Self::PointToPoint(p) => p.sample(t),
            Self::Excitation { .. } => TaskPoint {
                p: Vector2::repeat(f64::NAN),
                v: Vector2::repeat(f64::NAN),
                a: Vector2::repeat(f64::NAN),
            },
        }
    }
}

/// Runs `scenario`, writing an MCAP log to `log` if given. See [`run_with`].
pub fn run(scenario: &Scenario, log: Option<&Path>) -> Result<RunResult, SimError> {
    run_with(scenario, log, &mut |_| ControlFlow::Continue(()))
}

/// Runs `scenario` and calls `progress` after every control tick; returning
/// `ControlFlow::Break(())` stops the run with [`SimError::Aborted`] (the log, if any, is
/// closed cleanly first).
///
/// Order of events at tick k (t = k / control_rate): read the plant (encoder counts of the
/// active angles), estimate the rates, evaluate the desired point (the acceleration
/// `feedforward_lead` of a period ahead), step the controller, hold its saturated torque for
/// `substeps` physics steps. The plant starts at rest at the desired angles of t = 0.
///
/// Injected faults ([`Scenario::faults`]) act where a real one would: on the reading just
/// before the tick (glitch, stuck, NaN) and on the torque just after it (dead motor, delay).
/// While a fault is active a tick that refuses its input (zero torque, the record's
/// `tick_error`) does not end the run.
///
/// Errors, all before the first tick unless stated: an invalid scenario or rig; a path the
/// core refuses on the model; a log path that cannot be created; during the run, a plant
/// whose loop opens (gap above [`DIVERGED_GAP`]) or a log write failure; an abort.
pub fn run_with(
    scenario: &Scenario,
    log: Option<&Path>,
    progress: &mut dyn FnMut(&Progress) -> ControlFlow<()>,
) -> Result<RunResult, SimError> {
    let s = scenario;
    s.validate()?;
    let model = FiveBar::new(s.model)?;
    FiveBar::new(s.plant)?;
    let dt = s.control_period();
    let path = make_path(s, &model)?;
    let start = path.sample(0.0)?;
    let assembly = path.assembly();
    let mut plant = Plant::new(
        &s.plant,
        start.theta,
        assembly,
        PlantConfig {
            dt: s.physics_step(),
            solver_iterations: s.solver_iterations,
        },
    )?;
    if s.hard_stops != HardStops::default() {
        plant = plant.with_stops(s.hard_stops)?;
    }
    let controller = make_controller(s, &model, assembly)?;
    let rates = match s.velocity {
        VelocityEstimate::Observer { bandwidth_hz } => {
            Rates::Observer(TrackingObserver::new(dt, bandwidth_hz)?)
        }
        // Exact rates replace the estimate tick by tick (`step_angles` below).
        VelocityEstimate::Difference | VelocityEstimate::Exact => Rates::Difference,
    };
    // The controller runs exactly as a firmware runs it: the core's whole tick.
    let encoder = match s.encoder_counts {
        0 => None,
        n => Some(Encoder::new(n)?),
    };
    let law = if s.supervised {
        Law::Supervised(Box::new(Supervisor::new(
            AnyLaw(controller),
            SupervisorConfig::new(dt, s.torque_limit),
        )?))
    } else {
        Law::Plain(AnyLaw(controller))
    };
    let mut tick = Tick::new(
        encoder.unwrap_or_default(),
        rates,
        AnyPath(path),
        law,
        dt,
        s.feedforward_lead,
    )?;
    let mut faults = FaultState::default();
    let mut log = match log {
        Some(p) => Some(RunLog::create(p, s)?),
        None => None,
    };

    // From here on an early return by `?` drops the log, and the mcap writer's drop
    // finishes the file, so every error leaves a readable log of the ticks before it.
    let steps = s.steps();
    let mut series = Series::default();
    let mut previous_omega = Vector2::zeros();
    let mut applied = Vector2::zeros();
    let mut f_ext = Vector2::zeros();
    for k in 0..steps {
        let t = k as f64 * dt;
        let state = plant.state();
        let finite = state
            .theta
            .iter()
            .chain(state.omega.iter())
            .all(|x| x.is_finite());
        if !finite || state.gap.is_nan() || state.gap > DIVERGED_GAP {
            if let Some(l) = log.take() {
                l.finish()?;
            }
            return Err(SimError::PlantDiverged {
                time: t,
                gap: state.gap,
            });
        }
        let true_theta = Vector2::new(state.theta[0], state.theta[1]);
        let true_omega = Vector2::new(state.omega[0], state.omega[1]);
        // The encoders count from their own zero: they read the true angle less the offset.
        let zeroed = true_theta - s.encoder_offset;
        let exact = (s.velocity == VelocityEstimate::Exact).then_some(true_omega);
        let reading = faults.read(s, t, &encoder, zeroed)?;
        let out = match (reading, &encoder) {
            (Reading::Counts(n), Some(_)) if exact.is_none() => tick.step(k as u64, n),
            (Reading::Counts(n), Some(e)) => tick.step_angles(
                k as u64,
                Vector2::new(e.angle::<f64>(n[0]), e.angle::<f64>(n[1])),
                exact,
            ),
            (Reading::Angles(a), _) => tick.step_angles(k as u64, a, exact),
            // Counts come only with an encoder.
            (Reading::Counts(_), None) => tick.step_angles(k as u64, zeroed, exact),
        };
        let faulted = s.active_faults(t).next().is_some();
        if let Some(e) = out.status.error
            && !faulted
        {
            if let Some(l) = log.take() {
                l.finish()?;
            }
            return Err(e.into());
        }
        let supervisor = tick.controller().status();
        let joint = out.measured;
        let alpha = match tick.rate_estimator() {
            Rates::Observer(o) => o.acceleration(),
            Rates::Difference if k > 0 => (joint.omega - previous_omega) / dt,
            Rates::Difference => Vector2::zeros(),
        };
        previous_omega = joint.omega;
        let pd = tick.path().task(t).p;
        // What the model makes of the torques at P: the static force the motors exert, and
        // the outside force they balance (held torque of the interval just ended).
        let (f_cmd, f_est) = task_forces(&model, assembly, &joint, alpha, out.torque, applied);
        let sample = Sample {
            t,
            theta1: state.theta[0],
            theta3: state.theta[1],
            theta2: state.theta[2],
            theta4: state.theta[3],
            theta1_meas: joint.theta.x,
            theta3_meas: joint.theta.y,
            omega1: true_omega.x,
            omega3: true_omega.y,
            omega1_est: joint.omega.x,
            omega3_est: joint.omega.y,
            tau1_cmd: out.demanded.x,
            tau3_cmd: out.demanded.y,
            tau1: out.torque.x,
            tau3: out.torque.y,
            pd_x: pd.x,
            pd_y: pd.y,
            p_x: state.p.x,
            p_y: state.p.y,
            error: (pd - state.p).norm(),
            degraded: out.status.degraded,
            saturated1: out.status.saturated[0],
            saturated3: out.status.saturated[1],
            gap: state.gap,
            f_ext_x: f_ext.x,
            f_ext_y: f_ext.y,
            f_cmd_x: f_cmd.x,
            f_cmd_y: f_cmd.y,
            f_est_x: f_est.x,
            f_est_y: f_est.y,
            fault_active: faulted,
            tick_error: out.status.error.is_some(),
            supervisor_mode: supervisor.map_or(0.0, |st| f64::from(st.mode.code())),
            supervisor_event: supervisor
                .and_then(|st| st.event)
                .map_or(0.0, |f| f64::from(f.code())),
        };
        series.push(&sample);
        if let Some(l) = log.as_mut() {
            l.write(&sample)?;
        }
        if k + 1 < steps {
            let delivered = faults.deliver(s, t, out.torque);
            plant.set_torque(delivered);
            applied = delivered;
            if s.external_force == ForceField::None {
                plant.advance(s.substeps);
            } else {
                // The outside force follows P within the tick (a wall reacts at the physics
                // rate, not the control rate).
                for _ in 0..s.substeps {
                    let st = plant.state();
                    f_ext = s
                        .external_force
                        .at(st.time, st.p, tip_velocity(&s.plant, &st));
                    plant.set_external_force(f_ext);
                    plant.step();
                }
            }
        }
        let flow = progress(&Progress {
            time: t,
            duration: s.duration,
            step: k + 1,
            steps,
        });
        if flow.is_break() {
            if let Some(l) = log.take() {
                l.finish()?;
            }
            return Err(SimError::Aborted { time: t });
        }
    }
    if let Some(l) = log.take() {
        l.finish()?;
    }
    let summary = summarize(&series, s.score);
    Ok(RunResult { series, summary })
}

/// The scenario's path behind one type, for the tick.
struct AnyPath(Box<dyn JointPath<f64>>);

impl JointPath<f64> for AnyPath {
    fn duration(&self) -> f64 {
        self.0.duration()
    }
    fn sample(&self, t: f64) -> Result<JointPoint<f64>, fivebar_core::Error> {
        self.0.sample(t)
    }
    fn task(&self, t: f64) -> TaskPoint<f64> {
        self.0.task(t)
    }
    fn mode(&self) -> fivebar_core::WorkingMode {
        self.0.mode()
    }
    fn assembly(&self) -> Assembly {
        self.0.assembly()
    }
}

/// The scenario's control law behind one type, for the tick.
struct AnyLaw(Box<dyn Controller<f64>>);

impl Controller<f64> for AnyLaw {
    fn step(
        &mut self,
        measured: &JointState<f64>,
        desired: &JointPoint<f64>,
    ) -> Result<ControlOutput<f64>, fivebar_core::Error> {
        self.0.step(measured, desired)
    }
    fn reset(&mut self) {
        self.0.reset();
    }
}

/// The law as the tick runs it: bare, or under the core's supervisor.
enum Law {
    Plain(AnyLaw),
    Supervised(Box<Supervisor<f64, AnyLaw>>),
}

impl Law {
    /// The supervisor's report on the last step, if there is a supervisor.
    fn status(&self) -> Option<SupervisorStatus> {
        match self {
            Self::Plain(_) => None,
            Self::Supervised(s) => Some(*s.status()),
        }
    }
}

impl Controller<f64> for Law {
    fn step(
        &mut self,
        measured: &JointState<f64>,
        desired: &JointPoint<f64>,
    ) -> Result<ControlOutput<f64>, fivebar_core::Error> {
        match self {
            Self::Plain(l) => l.step(measured, desired),
            Self::Supervised(s) => s.step(measured, desired),
        }
    }
    fn reset(&mut self) {
        match self {
            Self::Plain(l) => l.reset(),
            Self::Supervised(s) => s.reset(),
        }
    }
}

/// What the controller reads at a tick: counts (with an encoder) or angles (rad).
#[derive(Debug, Clone, Copy)]
enum Reading {
    Counts([i64; 2]),
    Angles(Vector2<f64>),
}

/// What injected faults carry from tick to tick: a stuck encoder's held reading, the
/// torque one period back.
#[derive(Debug, Default)]
struct FaultState {
    /// Per joint, the reading a stuck encoder holds (counts, or rad without an encoder as
    /// f64 bits of the angle).
    held: [Option<Held>; 2],
    /// The torque commanded at the previous tick, N m.
    previous_torque: Vector2<f64>,
}

#[derive(Debug, Clone, Copy)]
enum Held {
    Count(i64),
    Angle(f64),
}

impl FaultState {
    /// The reading at time `t` of the encoders (`zeroed`: the true angles less the offsets),
    /// with the active sensor faults applied.
    fn read(
        &mut self,
        s: &Scenario,
        t: f64,
        encoder: &Option<Encoder>,
        zeroed: Vector2<f64>,
    ) -> Result<Reading, SimError> {
        let mut counts = match encoder {
            Some(e) => Some([e.counts(zeroed.x)?, e.counts(zeroed.y)?]),
            None => None,
        };
        let mut angles = [zeroed.x, zeroed.y];
        let mut nan = false;
        let mut stuck = [false; 2];
        // Without an encoder a glitch's counts are the default encoder's.
        let resolution: f64 = encoder.unwrap_or_default().resolution();
        for kind in s.active_faults(t) {
            match kind {
                FaultKind::EncoderGlitch { joint, counts: n } => {
                    let j = usize::from(joint.min(1));
                    if let Some(c) = counts.as_mut() {
                        c[j] += n;
                    } else {
                        angles[j] += n as f64 * resolution;
                    }
                }
                FaultKind::StuckEncoder { joint } => stuck[usize::from(joint.min(1))] = true,
                FaultKind::NanReading { joint } => {
                    nan = true;
                    angles[usize::from(joint.min(1))] = f64::NAN;
                }
                FaultKind::DeadMotor { .. } | FaultKind::DelayedTorque => {}
            }
        }
        for j in 0..2 {
            if !stuck[j] {
                self.held[j] = None;
                continue;
            }
            let now = match counts {
                Some(c) => Held::Count(c[j]),
                None => Held::Angle(angles[j]),
            };
            match *self.held[j].get_or_insert(now) {
                Held::Count(n) => {
                    if let Some(c) = counts.as_mut() {
                        c[j] = n;
                    }
                }
                Held::Angle(a) => angles[j] = a,
            }
        }
        Ok(match (counts, encoder) {
            (Some(c), Some(e)) if nan => {
                let mut a = Vector2::new(e.angle::<f64>(c[0]), e.angle::<f64>(c[1]));
                for j in 0..2 {
                    if angles[j].is_nan() {
                        a[j] = f64::NAN;
                    }
                }
                Reading::Angles(a)
            }
            (Some(c), _) => Reading::Counts(c),
            (None, _) => Reading::Angles(Vector2::new(angles[0], angles[1])),
        })
    }

    /// The torque the motors deliver at time `t` for the command `torque`, with the active
    /// actuator faults applied.
    fn deliver(&mut self, s: &Scenario, t: f64, torque: Vector2<f64>) -> Vector2<f64> {
        let mut out = torque;
        for kind in s.active_faults(t) {
            if kind == FaultKind::DelayedTorque {
                out = self.previous_torque;
            }
        }
        for kind in s.active_faults(t) {
            if let FaultKind::DeadMotor { motor } = kind {
                out[usize::from(motor.min(1))] = 0.0;
            }
        }
        self.previous_torque = torque;
        out
    }
}

/// The scenario's path, checked on the model up front.
fn make_path(s: &Scenario, model: &FiveBar<f64>) -> Result<Box<dyn JointPath<f64>>, SimError> {
    let step = 0.5 * s.control_period();
    Ok(match s.trajectory {
        TrajectorySpec::Excitation { series, assembly } => {
            let mut check = ExcitationCheck::new(s.torque_limit);
            check.margin = s.path_margin;
            Box::new(FourierTrajectory::new(
                *model, series, s.mode, assembly, check,
            )?)
        }
        TrajectorySpec::Circle(c) => Box::new(JointTrajectory::new(
            *model,
            c,
            s.mode,
            s.path_margin,
            step,
        )?),
        TrajectorySpec::PointToPoint(p) => Box::new(JointTrajectory::new(
            *model,
            p,
            s.mode,
            s.path_margin,
            step,
        )?),
    })
}

fn make_controller(
    s: &Scenario,
    model: &FiveBar<f64>,
    assembly: Assembly,
) -> Result<Box<dyn Controller<f64>>, SimError> {
    let dt = s.control_period();
    let limit = Vector2::repeat(s.torque_limit);
    Ok(match s.controller {
        ControllerSpec::Pd(g) => Box::new(Pd::with_gains(
            Vector2::repeat(g.kp),
            Vector2::repeat(g.kd),
            Vector2::repeat(g.ki),
            limit,
            dt,
        )?),
        ControllerSpec::ComputedTorque(g) => Box::new(ComputedTorque::new(
            *model,
            assembly,
            g.natural_frequency,
            g.damping,
            s.torque_limit,
        )?),
        ControllerSpec::ComputedTorqueIntegral(g) => Box::new(ComputedTorqueIntegral::with_poles(
            *model,
            assembly,
            g.natural_frequency,
            g.damping,
            s.torque_limit,
            dt,
        )?),
        // Friction is estimated too: a rig's friction is as unknown as its inertia.
        ControllerSpec::AdaptiveComputedTorque(g) => Box::new(AdaptiveComputedTorque::with_gains(
            *model,
            assembly,
            Vector2::repeat(g.kp()),
            Vector2::repeat(g.kd()),
            limit,
            dt,
            true,
        )?),
        ControllerSpec::Impedance(g) => Box::new(
            Impedance::new(
                *model,
                assembly,
                Vector2::from(g.stiffness),
                Vector2::from(g.damping),
                limit,
            )?
            .with_compensation(g.compensation),
        ),
    })
}

/// The forces at P the model sees at a tick: the static force of the torques just
/// commanded, `J⁻ᵀ τ`, and the outside force estimated from the torque held over the interval
/// just ended ([`FiveBar::estimate_force`] with the observer's acceleration). Zero where
/// the model cannot give them (near a singularity).
fn task_forces(
    model: &FiveBar<f64>,
    assembly: Assembly,
    m: &JointState<f64>,
    alpha: Vector2<f64>,
    tau: Vector2<f64>,
    held: Vector2<f64>,
) -> (Vector2<f64>, Vector2<f64>) {
    let Ok(q) = model.forward_kinematics(m.theta, assembly) else {
        return (Vector2::zeros(), Vector2::zeros());
    };
    let f_cmd = model
        .inverse_jacobian(&q)
        .map(|ji| ji.transpose() * tau)
        .unwrap_or_else(|_| Vector2::zeros());
    let f_est = model
        .estimate_force(&q, m.omega, alpha, held)
        .unwrap_or_else(|_| Vector2::zeros());
    (f_cmd, f_est)
}

/// Velocity of P on the plant, from link 2's tip: `l1 θ̇1 e1⊥ + l2 (θ̇1 + θ̇2) e2⊥`.
fn tip_velocity(p: &fivebar_core::Params<f64>, st: &crate::PlantState) -> Vector2<f64> {
    let (t1, t2) = (st.theta[0], st.theta[0] + st.theta[2]);
    let (w1, w2) = (st.omega[0], st.omega[0] + st.omega[2]);
    Vector2::new(-t1.sin(), t1.cos()) * (p.l1 * w1)
        + Vector2::new(-t2.sin(), t2.cos()) * (p.l2 * w2)
}

/// The summary of `series` over `window` (the gap over everything). If no sample falls in
/// the window, the whole series is scored and the summary's window says so.
pub fn summarize(series: &Series, window: ScoreWindow) -> Summary {
    let eps = 1e-9;
    let inside = |t: f64| t >= window.start - eps && t <= window.end + eps;
    let window = if series.t.iter().any(|t| inside(*t)) {
        window
    } else {
        ScoreWindow {
            start: series.t.first().copied().unwrap_or(0.0),
            end: series.t.last().copied().unwrap_or(0.0),
        }
    };
    let mut n = 0usize;
    let (mut se, mut max_e, mut peak, mut st2, mut sat, mut deg) =
        (0.0, 0.0f64, 0.0f64, 0.0, 0usize, 0usize);
    for i in 0..series.len() {
        let t = series.t[i];
        if t < window.start - eps || t > window.end + eps {
            continue;
        }
        n += 1;
        let e = series.error[i];
        se += e * e;
        max_e = max_e.max(e);
        let (a, b) = (series.tau1[i], series.tau3[i]);
        peak = peak.max(a.abs()).max(b.abs());
        st2 += a * a + b * b;
        sat += usize::from(series.saturated1[i] || series.saturated3[i]);
        deg += usize::from(series.degraded[i]);
    }
    let nf = n.max(1) as f64;
    Summary {
        rms_error_mm: 1e3 * (se / nf).sqrt(),
        max_error_mm: 1e3 * max_e,
        peak_torque: peak,
        rms_torque: (st2 / (2.0 * nf)).sqrt(),
        saturation_fraction: sat as f64 / nf,
        degraded_fraction: deg as f64 / nf,
        max_gap: series.gap.iter().fold(0.0, |m, g| m.max(*g)),
        window,
        scored_steps: n,
        steps: series.len(),
    }
}

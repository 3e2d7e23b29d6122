//! The closed-loop runner: a scenario in, time series and a summary out.

use std::ops::ControlFlow;
use std::path::Path;

use fivebar_core::{
    ComputedTorque, Controller, Encoder, FiveBar, JointPoint, JointState, JointTrajectory, Pd,
    TaskPoint, TaskTrajectory, TrackingObserver,
};
use nalgebra::Vector2;

use crate::SimError;
use crate::log::RunLog;
use crate::plant::{Plant, PlantConfig};
use crate::record::{Sample, Series};
use crate::scenario::{ControllerSpec, Scenario, ScoreWindow, TrajectorySpec, VelocityEstimate};

/// A loop gap at P above this (m) means the physics has come apart: the run stops.
pub const DIVERGED_GAP: f64 = 1e-3;

/// The figures of a run. All but `max_gap` and `steps` are taken over the scoring window.
#[derive(Debug, Clone, Copy, PartialEq)]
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

impl TaskTrajectory<f64> for TrajectorySpec {
    fn duration(&self) -> f64 {
        match self {
            Self::Circle(c) => c.duration(),
            Self::PointToPoint(p) => p.duration(),
        }
    }

    fn sample(&self, t: f64) -> TaskPoint<f64> {
        match self {
            Self::Circle(c) => c.sample(t),
            Self::PointToPoint(p) => p.sample(t),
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
    let path = JointTrajectory::new(model, s.trajectory, s.mode, s.path_margin, dt * 0.5)?;
    let start = path.sample(0.0)?;
    let mut plant = Plant::new(
        &s.plant,
        start.theta,
        path.assembly(),
        PlantConfig {
            dt: s.physics_step(),
            solver_iterations: s.solver_iterations,
        },
    )?;
    let mut controller = make_controller(s, &model, &path)?;
    let encoder = match s.encoder_counts {
        0 => None,
        n => Some(Encoder::new(n)?),
    };
    let mut observer = match s.velocity {
        VelocityEstimate::Observer { bandwidth_hz } => {
            Some(TrackingObserver::new(dt, bandwidth_hz)?)
        }
        _ => None,
    };
    let mut log = match log {
        Some(p) => Some(RunLog::create(p, s)?),
        None => None,
    };

    // From here on an early return by `?` drops the log, and the mcap writer's drop
    // finishes the file, so every error leaves a readable log of the ticks before it.
    let steps = s.steps();
    let mut series = Series::default();
    let mut previous: Option<Vector2<f64>> = None;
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
        let measured = match &encoder {
            Some(e) => Vector2::new(
                e.angle::<f64>(e.counts(true_theta.x)?),
                e.angle::<f64>(e.counts(true_theta.y)?),
            ),
            None => true_theta,
        };
        let omega = match (&mut observer, s.velocity) {
            (Some(o), _) => {
                if k == 0 {
                    o.reset_to(measured, Vector2::zeros());
                    Vector2::zeros()
                } else {
                    o.update(measured)?.omega
                }
            }
            (None, VelocityEstimate::Exact) => true_omega,
            (None, _) => previous.map_or(Vector2::zeros(), |p| (measured - p) / dt),
        };
        previous = Some(measured);
        let now = path.sample(t)?;
        let ahead = path.sample(t + s.feedforward_lead * dt)?;
        let desired = JointPoint {
            alpha: ahead.alpha,
            ..now
        };
        let out = controller.step(
            &JointState {
                theta: measured,
                omega,
            },
            &desired,
        )?;
        let pd = path.task(t).p;
        let sample = Sample {
            t,
            theta1: state.theta[0],
            theta3: state.theta[1],
            theta2: state.theta[2],
            theta4: state.theta[3],
            theta1_meas: measured.x,
            theta3_meas: measured.y,
            omega1: true_omega.x,
            omega3: true_omega.y,
            omega1_est: omega.x,
            omega3_est: omega.y,
            tau1_cmd: out.demanded.x,
            tau3_cmd: out.demanded.y,
            tau1: out.torque.x,
            tau3: out.torque.y,
            pd_x: pd.x,
            pd_y: pd.y,
            p_x: state.p.x,
            p_y: state.p.y,
            error: (pd - state.p).norm(),
            degraded: out.degraded,
            saturated1: out.saturated[0],
            saturated3: out.saturated[1],
            gap: state.gap,
        };
        series.push(&sample);
        if let Some(l) = log.as_mut() {
            l.write(&sample)?;
        }
        if k + 1 < steps {
            plant.set_torque(out.torque);
            plant.advance(s.substeps);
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

fn make_controller<Tr>(
    s: &Scenario,
    model: &FiveBar<f64>,
    path: &JointTrajectory<f64, Tr>,
) -> Result<Box<dyn Controller<f64>>, SimError>
where
    Tr: TaskTrajectory<f64>,
{
    let dt = s.control_period();
    Ok(match s.controller {
        ControllerSpec::Pd { kp, kd, ki } => Box::new(Pd::with_gains(
            Vector2::repeat(kp),
            Vector2::repeat(kd),
            Vector2::repeat(ki),
            Vector2::repeat(s.torque_limit),
            dt,
        )?),
        ControllerSpec::ComputedTorque {
            natural_frequency,
            damping,
        } => Box::new(ComputedTorque::new(
            *model,
            path.assembly(),
            natural_frequency,
            damping,
            s.torque_limit,
        )?),
    })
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

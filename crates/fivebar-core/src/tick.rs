//! One control tick as a single object: encoder counts in, saturated torques out.
//!
//! The order of events is the simulator runner's (`fivebar_sim::run_with`), so that a
//! firmware and the simulator run the same arithmetic: at tick `k`, `t = k·dt`,
//!
//! 1. counts → angles through the [`Encoder`];
//! 2. rates: at `k = 0` the observer is started at rest at the measured angles (rate zero);
//!    afterwards it is updated with them (or the angles are differenced);
//! 3. the desired point is the path's at `t`, with the acceleration taken
//!    `feedforward_lead` of a period ahead (the torque is held for the coming period);
//! 4. the controller's step, which saturates.
//!
//! [`Tick::step`] never panics and never returns NaN: any error becomes zero torque with the
//! error in the status.

use nalgebra::{RealField, Vector2};

use crate::maths::from_count;
use crate::util::{c, finite2, positive, unit_interval};
use crate::{
    ControlOutput, Controller, Encoder, Error, JointPath, JointPoint, JointState, TrackingObserver,
};

/// How a tick estimates the active joints' rates from the measured angles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rates<T> {
    /// A tracking observer (the simulator's default: triple pole at 100 Hz at 400 Hz control).
    Observer(TrackingObserver<T>),
    /// The backward difference of successive angles over one period (zero at `k = 0`).
    Difference,
}

/// What a tick reports besides its torques.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TickStatus {
    /// The controller fell back to its degraded form (too close to a singularity).
    pub degraded: bool,
    /// Whether each motor (A, C) hit its torque limit.
    pub saturated: [bool; 2],
    /// Why this tick produced zero torque, if it did: the path could not be sampled (e.g.
    /// [`Error::Unreachable`] for a point outside the workspace, [`Error::PathRefused`]), or
    /// an input or estimate was not finite ([`Error::NonFinite`]). `None` on a good tick.
    pub error: Option<Error>,
}

impl TickStatus {
    /// True when the tick ran its law (possibly degraded or saturated) without an error.
    pub fn is_ok(&self) -> bool {
        self.error.is_none()
    }
}

/// The result of one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TickOutput<T> {
    /// Torques to apply at A and C, N m: within the limits, finite, zero on an error.
    pub torque: Vector2<T>,
    /// The law's torques before saturation, N m (zero on an error).
    pub demanded: Vector2<T>,
    /// The measured angles (rad) and estimated rates (rad/s) the law used (rates zero on an
    /// error).
    pub measured: JointState<T>,
    /// The desired point the law used: angles and rates at `t`, acceleration at
    /// `t + feedforward_lead·dt` (all zero on an error).
    pub desired: JointPoint<T>,
    /// Degraded, saturated, error.
    pub status: TickStatus,
}

/// The whole control tick: encoder, rate estimate, desired path sampled at the tick, control
/// law and saturation (the law saturates). Generic over the path (anything implementing
/// [`JointPath`], e.g. [`crate::JointTrajectory`]) and the law ([`crate::ComputedTorque`],
/// [`crate::Pd`], or your own [`Controller`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tick<T, P, C> {
    encoder: Encoder,
    resolution: T,
    rates: Rates<T>,
    path: P,
    controller: C,
    dt: T,
    lead: T,
    previous: Option<Vector2<T>>,
}

impl<T, P, C> Tick<T, P, C>
where
    T: RealField + Copy,
    P: JointPath<T>,
    C: Controller<T>,
{
    /// A tick every `dt` seconds (the paper: 1/400) with the feed-forward acceleration taken
    /// `feedforward_lead` of a period ahead (in [0, 1]; the simulator's default 0.5, the
    /// middle of the period the torque is held for).
    ///
    /// Errors: [`Error::InvalidParameter`] for a non-positive or non-finite `dt`, or a lead
    /// outside [0, 1].
    pub fn new(
        encoder: Encoder,
        rates: Rates<T>,
        path: P,
        controller: C,
        dt: T,
        feedforward_lead: T,
    ) -> Result<Self, Error> {
        positive("dt", dt)?;
        let lead = unit_interval("feedforward_lead", feedforward_lead)?;
        Ok(Self {
            encoder,
            resolution: encoder.resolution(),
            rates,
            path,
            controller,
            dt,
            lead,
            previous: None,
        })
    }

    /// Tick `k` (time `k·dt` on the path) with the encoders reading `counts` (`[A, C]`).
    pub fn step(&mut self, k: u64, counts: [i64; 2]) -> TickOutput<T> {
        // `Encoder::angle`, with its resolution computed once rather than every call.
        let angle = |n: i64| from_count::<T>(n) * self.resolution;
        let theta = Vector2::new(angle(counts[0]), angle(counts[1]));
        self.step_angles(k, theta, None)
    }

    /// Tick `k` with measured angles `theta` (rad) instead of counts, and optionally the
    /// rates themselves (`omega`, rad/s: a plant that reports them, or a test), which then
    /// replace the estimate. [`Tick::step`] is this with the encoder's angles and `None`.
    pub fn step_angles(
        &mut self,
        k: u64,
        theta: Vector2<T>,
        omega: Option<Vector2<T>>,
    ) -> TickOutput<T> {
        match self.try_step(k, theta, omega) {
            Ok(out) => out,
            Err(error) => TickOutput {
                torque: Vector2::zeros(),
                demanded: Vector2::zeros(),
                measured: JointState {
                    theta: if theta.iter().all(|x| x.is_finite()) {
                        theta
                    } else {
                        Vector2::zeros()
                    },
                    omega: Vector2::zeros(),
                },
                desired: JointPoint {
                    theta: Vector2::zeros(),
                    omega: Vector2::zeros(),
                    alpha: Vector2::zeros(),
                },
                status: TickStatus {
                    degraded: false,
                    saturated: [false; 2],
                    error: Some(error),
                },
            },
        }
    }

    fn try_step(
        &mut self,
        k: u64,
        theta: Vector2<T>,
        exact: Option<Vector2<T>>,
    ) -> Result<TickOutput<T>, Error> {
        finite2(&theta, "measured theta")?;
        let dt = self.dt;
        let omega = self.rates(k, theta)?;
        let omega = exact.unwrap_or(omega);
        // The time as the runner forms it: the tick index in the working precision, times dt.
        let t = c::<T>(k as f64) * dt;
        let now = self.path.sample(t)?;
        let ahead = self.path.sample(t + self.lead * dt)?;
        let desired = JointPoint {
            alpha: ahead.alpha,
            ..now
        };
        let measured = JointState { theta, omega };
        let ControlOutput {
            torque,
            demanded,
            saturated,
            degraded,
        } = self.controller.step(&measured, &desired)?;
        Ok(TickOutput {
            torque,
            demanded,
            measured,
            desired,
            status: TickStatus {
                degraded,
                saturated,
                error: None,
            },
        })
    }

    /// The rate estimate at tick `k`. An estimate that has run off to infinity or NaN (angles
    /// that jumped absurdly far) restarts the estimator at rest and reports the error.
    fn rates(&mut self, k: u64, theta: Vector2<T>) -> Result<Vector2<T>, Error> {
        let previous = self.previous.replace(theta);
        let omega = match &mut self.rates {
            Rates::Observer(o) => {
                if k == 0 {
                    o.reset_to(theta, Vector2::zeros())?;
                    Vector2::zeros()
                } else {
                    o.update(theta)?.omega
                }
            }
            Rates::Difference => match previous {
                Some(p) if k > 0 => (theta - p) / self.dt,
                _ => Vector2::zeros(),
            },
        };
        let finite = omega.iter().all(|x| x.is_finite())
            && match &self.rates {
                Rates::Observer(o) => o.acceleration().iter().all(|x| x.is_finite()),
                Rates::Difference => true,
            };
        if !finite {
            if let Rates::Observer(o) = &mut self.rates {
                // `theta` was checked finite above, so the restart cannot fail.
                o.reset_to(theta, Vector2::zeros())?;
            }
            return Err(Error::NonFinite {
                what: "estimated rate",
            });
        }
        Ok(omega)
    }

    /// The rate estimator in its current state (e.g. the observer's acceleration estimate,
    /// for a force estimate at P).
    pub fn rate_estimator(&self) -> &Rates<T> {
        &self.rates
    }

    /// The path being followed (e.g. for the desired P at a tick: `path().task(t)`).
    pub fn path(&self) -> &P {
        &self.path
    }

    /// The control law.
    pub fn controller(&self) -> &C {
        &self.controller
    }

    /// The encoder model.
    pub fn encoder(&self) -> &Encoder {
        &self.encoder
    }

    /// The control period, s.
    pub fn dt(&self) -> T {
        self.dt
    }

    /// Clears the law's internal state and the rate estimator's; the next tick should be
    /// `k = 0` (which starts the observer at rest).
    pub fn reset(&mut self) {
        self.controller.reset();
        self.previous = None;
    }
}

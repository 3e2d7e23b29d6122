//! Sensor models: incremental encoders, and a tracking observer that estimates rates from
//! quantized angles without the half-sample lag of differencing.

use nalgebra::{RealField, Vector2};

use crate::util::{angles2, c, finite2, positive, to_f64};
use crate::{Error, JointState};

/// An incremental encoder: angles quantized to `counts_per_rev` counts per turn, rounded to
/// the nearest count (a floor encoder whose zero sits half a count off).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Encoder {
    /// Counts per revolution (> 0). The paper's motors: 32,000.
    pub counts_per_rev: u32,
}

impl Default for Encoder {
    /// The paper's encoder, [`Encoder::PAPER_COUNTS`].
    fn default() -> Self {
        Self {
            counts_per_rev: Self::PAPER_COUNTS,
        }
    }
}

impl Encoder {
    /// The paper's encoders: 32,000 counts per revolution ([`crate::paper::ENCODER_COUNTS`]).
    pub const PAPER_COUNTS: u32 = crate::paper::ENCODER_COUNTS;

    /// An encoder with `counts_per_rev` counts a turn. Errors: zero counts.
    pub fn new(counts_per_rev: u32) -> Result<Self, Error> {
        if counts_per_rev == 0 {
            return Err(Error::InvalidParameter {
                name: "counts_per_rev",
                expected: "an integer > 0",
                value: 0.0,
            });
        }
        Ok(Self { counts_per_rev })
    }

    /// One count in radians.
    pub fn resolution<T: RealField + Copy>(&self) -> T {
        T::two_pi() / c::<T>(f64::from(self.counts_per_rev.max(1)))
    }

    /// The largest count magnitude [`Encoder::counts`] returns: 2^53, past which an f64
    /// no longer holds every integer, so a count would not be exact (and past 2^63 it
    /// would not fit an `i64` at all).
    pub const MAX_COUNTS: f64 = 9_007_199_254_740_992.0;

    /// The count an angle (rad) reads as.
    ///
    /// Errors: [`Error::NonFinite`] for a non-finite angle; [`Error::InvalidParameter`]
    /// (`"angle"`) for one whose count is not below [`Encoder::MAX_COUNTS`] in magnitude
    /// (|angle| of about 1.8e12 rad at 32,000 counts a turn: no rig turns that far).
    pub fn counts<T: RealField + Copy>(&self, angle: T) -> Result<i64, Error> {
        if !angle.is_finite() {
            return Err(Error::NonFinite { what: "angle" });
        }
        let n = (angle / self.resolution::<T>()).round();
        if n.abs() >= c::<T>(Self::MAX_COUNTS) {
            return Err(Error::InvalidParameter {
                name: "angle",
                expected: "|angle / resolution| < 2^53 counts",
                value: to_f64(angle),
            });
        }
        // Exact: |n| < 2^53 is an integer an i64 holds.
        Ok(to_f64(n) as i64)
    }

    /// The angle (rad) a count stands for.
    pub fn angle<T: RealField + Copy>(&self, counts: i64) -> T {
        c::<T>(counts as f64) * self.resolution::<T>()
    }
}

/// An alpha-beta-gamma tracking observer (constant-acceleration model) per joint, with all
/// three poles at one place: it estimates angle and rate from quantized angles with no
/// steady-state lag on ramps and parabolas, and filters quantization at its bandwidth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackingObserver<T> {
    dt: T,
    alpha: T,
    beta: T,
    gamma: T,
    x: Vector2<T>,
    v: Vector2<T>,
    a: Vector2<T>,
    started: bool,
}

impl<T: RealField + Copy> TrackingObserver<T> {
    /// An observer sampled every `dt` seconds with its triple pole at `bandwidth_hz`
    /// (z = exp(-2π f dt)). At 400 Hz control, 50-100 Hz suits computed torque (the
    /// simulator's default is 100 Hz); a stiff PD does better on a plain difference, since
    /// the observer's phase lag eats into its margin.
    ///
    /// For a triple pole at ξ the gains are α = 1-ξ³, β = 1.5 (1-ξ)² (1+ξ), γ = 0.5 (1-ξ)³
    /// (the characteristic polynomial of the update, matched to (z-ξ)³).
    pub fn new(dt: T, bandwidth_hz: T) -> Result<Self, Error> {
        positive("dt", dt)?;
        positive("bandwidth_hz", bandwidth_hz)?;
        let one = T::one();
        let xi = (-T::two_pi() * bandwidth_hz * dt).exp();
        let m = one - xi;
        Ok(Self {
            dt,
            alpha: one - xi * xi * xi,
            beta: c::<T>(1.5) * m * m * (one + xi),
            gamma: c::<T>(0.5) * m * m * m,
            x: Vector2::zeros(),
            v: Vector2::zeros(),
            a: Vector2::zeros(),
            started: false,
        })
    }

    /// Feeds one measured angle pair (rad, unwrapped, e.g. from encoder counts) and returns
    /// the filtered angle and rate. The first call starts the observer at rest there.
    ///
    /// Errors: [`Error::NonFinite`] for a non-finite angle (`"theta"`), or for finite angles
    /// so far from the estimate that the update overflows (`"observer state (angle jump
    /// too large)"`: a jump of ~1e300 rad); either way the observer is left as it was.
    pub fn update(&mut self, theta: Vector2<T>) -> Result<JointState<T>, Error> {
        angles2(&theta, "theta")?;
        if !self.started {
            self.started = true;
            self.x = theta;
            self.v = Vector2::zeros();
            self.a = Vector2::zeros();
        } else {
            let dt = self.dt;
            let half: T = c(0.5);
            let xp = self.x + self.v * dt + self.a * (half * dt * dt);
            let vp = self.v + self.a * dt;
            let r = theta - xp;
            let x = xp + r * self.alpha;
            let v = vp + r * (self.beta / dt);
            let a = self.a + r * (c::<T>(2.0) * self.gamma / (dt * dt));
            // Commit only a finite state: an overflow would poison every later update.
            if !x
                .iter()
                .chain(v.iter())
                .chain(a.iter())
                .all(|e| e.is_finite())
            {
                return Err(Error::NonFinite {
                    what: "observer state (angle jump too large)",
                });
            }
            self.x = x;
            self.v = v;
            self.a = a;
        }
        Ok(JointState {
            theta: self.x,
            omega: self.v,
        })
    }

    /// Starts the observer at a known state (e.g. the rig at rest at its start): angles in
    /// rad, rates in rad/s, acceleration zero.
    ///
    /// Errors: [`Error::NonFinite`] (`"theta"` or `"omega"`) for a non-finite component; the
    /// observer is then left as it was.
    pub fn reset_to(&mut self, theta: Vector2<T>, omega: Vector2<T>) -> Result<(), Error> {
        angles2(&theta, "theta")?;
        finite2(&omega, "omega")?;
        self.x = theta;
        self.v = omega;
        self.a = Vector2::zeros();
        self.started = true;
        Ok(())
    }

    /// The current acceleration estimate, rad/s².
    pub fn acceleration(&self) -> Vector2<T> {
        self.a
    }
}

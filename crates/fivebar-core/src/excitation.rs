//! Exciting trajectories for identification: a finite Fourier series per active joint,
//! faded in from rest and out to rest, checked up front on the rig.

use nalgebra::{RealField, Vector2};

use crate::util::{
    c, check_steps, finite_result, finite_time, finite2, fraction, positive, to_f64,
};
use crate::{
    Assembly, Configuration, Error, FiveBar, JointPath, JointPoint, PathCause, TaskPoint,
    WorkingMode,
};

/// Most harmonics a [`FourierSeries`] carries (fixed-size arrays, no heap).
pub const MAX_HARMONICS: usize = 5;

/// The joint motion of a [`FourierTrajectory`], per active joint `i` (θ1, θ3):
///
/// $$\theta_i(t) = \theta_{0,i} + w(t) \sum_{l=1}^{L} \big(a_{l,i} \sin(l\omega_f t) +
/// b_{l,i} \cos(l\omega_f t)\big),$$
///
/// with the envelope `w` rising from 0 to 1 over `fade` seconds by the quintic smoothstep
/// (and falling back over the last `fade` seconds), so that the motion starts and ends at
/// `θ0` at rest with zero acceleration. Between the fades the motion is periodic with period
/// `2π/ω_f`. Unused harmonics have zero coefficients.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(bound(
        serialize = "T: nalgebra::Scalar + serde::Serialize",
        deserialize = "T: nalgebra::Scalar + serde::Deserialize<'de>"
    ))
)]
pub struct FourierSeries<T> {
    /// Base frequency ω_f, rad/s (> 0). Typical: 2π/5 (a 5 s period).
    pub base_frequency: T,
    /// Offsets θ0 = `[θ1, θ3]`, rad: where the motion starts and ends.
    pub offset: Vector2<T>,
    /// Sine coefficients `a_l` of harmonic `l = 1..=MAX_HARMONICS` (index `l - 1`), rad.
    pub sin: [Vector2<T>; MAX_HARMONICS],
    /// Cosine coefficients `b_l`, rad.
    pub cos: [Vector2<T>; MAX_HARMONICS],
    /// Total time, fades included, s (> 0).
    pub duration: T,
    /// Length of the fade in and of the fade out, s (>= 0, at most half the duration).
    /// Typical: one base period.
    pub fade: T,
}

/// Quintic smoothstep `s(x)` on [0, 1] and its first two derivatives in `x`.
fn smoothstep<T: RealField + Copy>(x: T) -> (T, T, T) {
    let one = T::one();
    let (x2, x3) = (x * x, x * x * x);
    (
        x3 * (c::<T>(10.0) - c::<T>(15.0) * x + c::<T>(6.0) * x2),
        c::<T>(30.0) * x2 * (one - x) * (one - x),
        c::<T>(60.0) * x * (one - x) * (one - c::<T>(2.0) * x),
    )
}

impl<T: RealField + Copy> FourierSeries<T> {
    /// A series at rest at `offset`: all coefficients zero.
    pub fn at_rest(offset: Vector2<T>, base_frequency: T, duration: T, fade: T) -> Self {
        Self {
            base_frequency,
            offset,
            sin: [Vector2::zeros(); MAX_HARMONICS],
            cos: [Vector2::zeros(); MAX_HARMONICS],
            duration,
            fade,
        }
    }

    /// Validates the numbers: finite coefficients, `ω_f > 0`, `duration > 0`,
    /// `0 <= fade <= duration / 2`.
    pub fn validate(&self) -> Result<(), Error> {
        let bad = |name, expected, value: T| Error::InvalidParameter {
            name,
            expected,
            value: to_f64(value),
        };
        let (w, d, f) = (self.base_frequency, self.duration, self.fade);
        positive("base_frequency", w)?;
        positive("duration", d)?;
        if !(f.is_finite() && f >= T::zero() && f <= d * c(0.5)) {
            return Err(bad("fade", "a value in [0, duration / 2]", f));
        }
        finite2(&self.offset, "offset")?;
        for v in self.sin.iter().chain(self.cos.iter()) {
            finite2(v, "Fourier coefficient")?;
        }
        Ok(())
    }

    /// The envelope and its first two time derivatives at `t` (clamped to the duration).
    fn envelope(&self, t: T) -> (T, T, T) {
        let (z, one) = (T::zero(), T::one());
        let (d, f) = (self.duration, self.fade);
        if f <= z {
            return (one, z, z);
        }
        if t < f {
            let (s, ds, dds) = smoothstep(t / f);
            (s, ds / f, dds / (f * f))
        } else if t > d - f {
            let (s, ds, dds) = smoothstep((d - t) / f);
            (s, -ds / f, dds / (f * f))
        } else {
            (one, z, z)
        }
    }

    /// `θ`, `θ̇`, `θ̈` at time `t` (s); outside `[0, duration]` the ends hold (at rest).
    pub fn eval(&self, t: T) -> JointPoint<T> {
        let t = t.max(T::zero()).min(self.duration);
        let (mut f, mut df, mut ddf) = (Vector2::zeros(), Vector2::zeros(), Vector2::zeros());
        let mut k = T::zero();
        for (a, b) in self.sin.iter().zip(self.cos.iter()) {
            k += T::one();
            let w = k * self.base_frequency;
            let (s, co) = (w * t).sin_cos();
            let v = a * s + b * co;
            f += v;
            df += (a * co - b * s) * w;
            ddf -= v * (w * w);
        }
        let (e, de, dde) = self.envelope(t);
        JointPoint {
            theta: self.offset + f * e,
            omega: f * de + df * e,
            alpha: f * dde + df * (de * c::<T>(2.0)) + ddf * e,
        }
    }
}

/// What [`FourierTrajectory::new`] checks the motion against.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(bound(
        serialize = "T: nalgebra::Scalar + serde::Serialize",
        deserialize = "T: nalgebra::Scalar + serde::Deserialize<'de>"
    ))
)]
pub struct ExcitationCheck<T> {
    /// Every singularity measure must stay at or above this (dimensionless; the rig's own
    /// margin is the floor). Default [`ExcitationCheck::DEFAULT_MARGIN`].
    pub margin: T,
    /// Torque limit of the motors at A and C, N m. The paper's motors: 1.
    pub torque_limit: Vector2<T>,
    /// Share of the limit the motion's own inverse-dynamics torque may use (in (0, 1]),
    /// leaving the rest for feedback. Default [`ExcitationCheck::DEFAULT_TORQUE_SHARE`].
    pub torque_share: T,
    /// Time between checked samples, s (> 0). Default [`ExcitationCheck::DEFAULT_STEP`].
    pub step: T,
}

impl<T: RealField + Copy> ExcitationCheck<T> {
    /// Default singularity margin of an excitation path: as far from singularities as the
    /// trajectories the controllers are tested on keep ([`crate::PATH_MARGIN`]).
    pub const DEFAULT_MARGIN: f64 = crate::PATH_MARGIN;
    /// Default share of the torque limit an excitation may use: 60 %, so that the feedback
    /// keeps 40 % to correct a wrong model without saturating.
    pub const DEFAULT_TORQUE_SHARE: f64 = 0.6;
    /// Default check step, s: [`crate::PATH_STEP`], far below the period of the fifth
    /// harmonic of any useful base frequency.
    pub const DEFAULT_STEP: f64 = crate::PATH_STEP;

    /// The defaults for motors of `torque_limit` N m each.
    pub fn new(torque_limit: T) -> Self {
        Self {
            margin: c(Self::DEFAULT_MARGIN),
            torque_limit: Vector2::repeat(torque_limit),
            torque_share: c(Self::DEFAULT_TORQUE_SHARE),
            step: c(Self::DEFAULT_STEP),
        }
    }

    fn validate(&self) -> Result<(), Error> {
        let bad = |name, expected, value: T| Error::InvalidParameter {
            name,
            expected,
            value: to_f64(value),
        };
        fraction("margin", self.margin)?;
        for l in self.torque_limit.iter() {
            positive("torque_limit", *l)?;
        }
        let s = self.torque_share;
        if !(s.is_finite() && s > T::zero() && s <= T::one()) {
            return Err(bad("torque_share", "a value in (0, 1]", s));
        }
        positive("step", self.step)?;
        Ok(())
    }
}

/// A [`FourierSeries`] checked on a rig for one working and assembly mode: a joint path
/// that starts and ends at rest, never comes closer to a singularity than its margin, and
/// needs at most a share of the torque limit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FourierTrajectory<T> {
    rig: FiveBar<T>,
    series: FourierSeries<T>,
    mode: WorkingMode,
    assembly: Assembly,
    check: ExcitationCheck<T>,
    rest: Vector2<T>,
}

impl<T: RealField + Copy> FourierTrajectory<T> {
    /// Checks `series` at every `check.step` seconds from 0 to its duration (and at the
    /// end): forward kinematics in `assembly` must succeed, keep `mode`, keep every
    /// singularity measure at or above the margin, and the inverse-dynamics torque of each
    /// motor must stay within `torque_share · torque_limit`.
    ///
    /// Errors: [`Error::InvalidParameter`] or [`Error::NonFinite`] for bad numbers (a check
    /// step is refused when it would take more than 2^20 samples);
    /// [`Error::PathRefused`] with the first offending time and its cause
    /// ([`PathCause::Unreachable`], [`PathCause::Singular`], [`PathCause::ModeChange`],
    /// [`PathCause::AssemblyChange`], [`PathCause::TorqueLimit`], [`PathCause::NonFinite`]).
    pub fn new(
        rig: FiveBar<T>,
        series: FourierSeries<T>,
        mode: WorkingMode,
        assembly: Assembly,
        check: ExcitationCheck<T>,
    ) -> Result<Self, Error> {
        series.validate()?;
        check.validate()?;
        check_steps(series.duration, check.step)?;
        let margin = check.margin.max(rig.p.margin);
        let dur = series.duration;
        let mut t = T::zero();
        loop {
            check_point(&rig, &series.eval(t), mode, assembly, margin, &check).map_err(
                |cause| Error::PathRefused {
                    time: to_f64(t),
                    cause,
                },
            )?;
            if t >= dur {
                break;
            }
            t = (t + check.step).min(dur);
        }
        let rest = rig
            .forward_kinematics(series.offset, assembly)
            .map(|q| q.p)
            .unwrap_or_else(|_| Vector2::zeros());
        Ok(Self {
            rig,
            series,
            mode,
            assembly,
            check,
            rest,
        })
    }

    /// The series this path follows.
    pub fn series(&self) -> &FourierSeries<T> {
        &self.series
    }

    /// The rig it was checked on.
    pub fn rig(&self) -> &FiveBar<T> {
        &self.rig
    }

    /// What it was checked against.
    pub fn check(&self) -> &ExcitationCheck<T> {
        &self.check
    }

    /// The configuration at time `t` (forward kinematics in the path's assembly).
    pub fn configuration(&self, t: T) -> Result<Configuration<T>, Error> {
        self.rig
            .forward_kinematics(self.series.eval(t).theta, self.assembly)
    }
}

/// One sample of the check: `Err(cause)` when it fails.
fn check_point<T: RealField + Copy>(
    rig: &FiveBar<T>,
    j: &JointPoint<T>,
    mode: WorkingMode,
    assembly: Assembly,
    margin: T,
    check: &ExcitationCheck<T>,
) -> Result<(), PathCause> {
    if !(j
        .theta
        .iter()
        .chain(j.omega.iter())
        .chain(j.alpha.iter())
        .all(|v| v.is_finite()))
    {
        return Err(PathCause::NonFinite);
    }
    let q = rig
        .forward_kinematics(j.theta, assembly)
        .map_err(|_| PathCause::Unreachable)?;
    q.singularity().check(margin)?;
    if q.assembly() != assembly {
        return Err(PathCause::AssemblyChange);
    }
    if q.working_mode() != mode {
        return Err(PathCause::ModeChange);
    }
    let tau = rig
        .inverse_dynamics(&q, j.omega, j.alpha)
        .map_err(|_| PathCause::NonFinite)?;
    let allowed = check.torque_limit * check.torque_share;
    for (motor, (t, a)) in [(0u8, (tau.x, allowed.x)), (1, (tau.y, allowed.y))] {
        if t.abs() > a {
            return Err(PathCause::TorqueLimit {
                motor,
                torque: to_f64(t),
                allowed: to_f64(a),
            });
        }
    }
    Ok(())
}

impl<T: RealField + Copy> JointPath<T> for FourierTrajectory<T> {
    fn duration(&self) -> T {
        self.series.duration
    }

    fn sample(&self, t: T) -> Result<JointPoint<T>, Error> {
        let t = finite_time(t)?;
        // Between the checked samples huge coefficients can overflow (ω² a in f32).
        let j = self.series.eval(t);
        Ok(JointPoint {
            theta: finite_result(j.theta)?,
            omega: finite_result(j.omega)?,
            alpha: finite_result(j.alpha)?,
        })
    }

    /// P by forward kinematics, `Ṗ = J θ̇_a`, `P̈ = J θ̈_a + J̇ θ̇_a`. At a time the check did
    /// not cover and that fails (choose a fine `step`), or for a non-finite `t`, the rest
    /// point at zero velocity.
    fn task(&self, t: T) -> TaskPoint<T> {
        let j = self.series.eval(if t.is_finite() { t } else { T::zero() });
        let at = || -> Result<TaskPoint<T>, Error> {
            let q = self.rig.forward_kinematics(j.theta, self.assembly)?;
            let jac = self.rig.jacobian(&q)?;
            let bias = self.rig.jacobian_bias(&q, j.omega)?;
            Ok(TaskPoint {
                p: q.p,
                v: jac * j.omega,
                a: jac * j.alpha + bias,
            })
        };
        at().unwrap_or(TaskPoint {
            p: self.rest,
            v: Vector2::zeros(),
            a: Vector2::zeros(),
        })
    }

    fn mode(&self) -> WorkingMode {
        self.mode
    }

    fn assembly(&self) -> Assembly {
        self.assembly
    }
}

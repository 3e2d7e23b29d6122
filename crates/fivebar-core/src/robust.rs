//! Control that survives a wrong model: computed torque with integral action on the outer
//! loop, and an adaptive computed-torque law that estimates the base parameters online.

use nalgebra::{RealField, Vector2};

use crate::JointState;
use crate::control::{angle_error, check_gains, check_inputs, check_limit};
use crate::util::{c, to_f64};
use crate::{Assembly, ComputedTorque, ControlOutput, Controller, Error, FiveBar, JointPoint};

/// Checks a control period.
fn check_dt<T: RealField + Copy>(dt: T) -> Result<(), Error> {
    if dt.is_finite() && dt > T::zero() {
        Ok(())
    } else {
        Err(Error::InvalidParameter {
            name: "dt",
            expected: "a finite value > 0",
            value: to_f64(dt),
        })
    }
}

/// Computed torque (the paper's law, [`ComputedTorque`]) with integral action on the outer
/// loop:
///
/// $$u = \ddot\theta_d + K_d \dot e + K_p e + K_i \textstyle\int e\,dt, \qquad
/// \tau_a = M_a u + h_a + \text{friction},$$
///
/// with `e = θ_d - θ` (wrapped). With an exact model the active joints obey
/// $\dddot e + K_d \ddot e + K_p \dot e + K_i e = 0$; [`ComputedTorqueIntegral::new`] puts
/// its three roots at one real pole $-\omega_n$: $K_p = 3\omega_n^2$, $K_d = 3\omega_n$,
/// $K_i = \omega_n^3$. A wrong model leaves a disturbance $M_a^{-1}(\Delta M \ddot\theta +
/// \Delta h)$ on that loop; the integrator removes its constant part and attenuates its slow
/// part (the paper's circle runs at 1 Hz, far below $\omega_n$).
///
/// The inner law is a [`ComputedTorque`] fed the desired acceleration plus the integral
/// term, so its degraded mode near singularities is reused as is. Anti-windup: the
/// integrator only runs while neither motor saturates and the law is not degraded
/// (conditional integration), and its contribution `Ki ∫e` is clamped to
/// `±integral_limit` (rad/s²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ComputedTorqueIntegral<T> {
    /// The computed-torque law it wraps: model, assembly, `Kp`, `Kd`, torque limit, guard.
    pub ct: ComputedTorque<T>,
    /// Integral gain per joint, 1/s³ (ωn³). Default rig at ωn = 50 rad/s: 125 000.
    pub ki: Vector2<T>,
    /// Bound on the integral term `|Ki ∫e|` per joint, rad/s². Default: the acceleration
    /// that half the torque limit gives on the model's largest joint inertia
    /// ([`ComputedTorqueIntegral::DEFAULT_INTEGRAL_SHARE`]); about 19 rad/s² on the
    /// default rig with 1 N m motors.
    pub integral_limit: Vector2<T>,
    /// Control period, s (the paper: 1/400).
    pub dt: T,
    integral: Vector2<T>,
}

impl<T: RealField + Copy> ComputedTorqueIntegral<T> {
    /// Share of the torque limit the integral term may command by default (dimensionless):
    /// enough to cancel a model error of that size, leaving the rest for the trajectory
    /// and the proportional-derivative feedback.
    pub const DEFAULT_INTEGRAL_SHARE: f64 = 0.5;

    /// A triple real pole at `-natural_frequency` (rad/s): `Kp = 3ωn²`, `Kd = 3ωn`,
    /// `Ki = ωn³`, equal on both joints; `limit` in N m, `dt` in s.
    pub fn new(
        model: FiveBar<T>,
        assembly: Assembly,
        natural_frequency: T,
        limit: T,
        dt: T,
    ) -> Result<Self, Error> {
        let wn = natural_frequency;
        let three: T = c(3.0);
        Self::with_gains(
            model,
            assembly,
            Vector2::repeat(three * wn * wn),
            Vector2::repeat(three * wn),
            Vector2::repeat(wn * wn * wn),
            Vector2::repeat(limit),
            dt,
        )
    }

    /// Per-joint gains (`kp` in 1/s², `kd` in 1/s, `ki` in 1/s³), limits (N m) and the
    /// period (s), validated; the integral clamp takes its default.
    pub fn with_gains(
        model: FiveBar<T>,
        assembly: Assembly,
        kp: Vector2<T>,
        kd: Vector2<T>,
        ki: Vector2<T>,
        limit: Vector2<T>,
        dt: T,
    ) -> Result<Self, Error> {
        check_gains("ki", &ki)?;
        check_dt(dt)?;
        let ct = ComputedTorque::with_gains(model, assembly, kp, kd, limit)?;
        let share: T = c(Self::DEFAULT_INTEGRAL_SHARE);
        let integral_limit = limit.component_div(&ct.fallback_inertia) * share;
        check_limit(&integral_limit).map_err(|_| Error::InvalidParameter {
            name: "integral_limit",
            expected: "a finite value > 0 (torque limit over the model's inertia)",
            value: to_f64(integral_limit.min()),
        })?;
        Ok(Self {
            ct,
            ki,
            integral_limit,
            dt,
            integral: Vector2::zeros(),
        })
    }

    /// The integral term `Ki ∫e` the next step adds to the desired acceleration, rad/s².
    pub fn integral_term(&self) -> Vector2<T> {
        self.ki.component_mul(&self.integral)
    }

    /// Keeps `|Ki ∫e| <= integral_limit` (a zero gain keeps a zero state).
    fn clamp(&mut self) {
        let one = |z: T, k: T, lim: T| -> T {
            if k > T::zero() {
                let zmax = lim / k;
                z.max(-zmax).min(zmax)
            } else {
                T::zero()
            }
        };
        let (z, k, l) = (self.integral, self.ki, self.integral_limit);
        self.integral = Vector2::new(one(z.x, k.x, l.x), one(z.y, k.y, l.y));
    }
}

impl<T: RealField + Copy> Controller<T> for ComputedTorqueIntegral<T> {
    fn step(&mut self, m: &JointState<T>, d: &JointPoint<T>) -> Result<ControlOutput<T>, Error> {
        check_inputs(m, d)?;
        let e = angle_error(&d.theta, &m.theta);
        let shifted = JointPoint {
            alpha: d.alpha + self.integral_term(),
            ..*d
        };
        let out = self.ct.step(m, &shifted)?;
        if !(out.saturated[0] || out.saturated[1] || out.degraded) {
            self.integral += e * self.dt;
            self.clamp();
        }
        Ok(out)
    }

    fn reset(&mut self) {
        self.integral = Vector2::zeros();
    }
}

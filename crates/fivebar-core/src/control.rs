//! Control laws behind one trait: joint-independent PD(+I), and the paper's computed-torque
//! law through W (eqs. 16-19).

use nalgebra::{RealField, Vector2};

use crate::util::{angles2, c, finite2, fraction, nonnegative, positive, wrap_angle};
use crate::{Assembly, Error, FiveBar, JointPoint};

/// Measured state of the active joints.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointState<T> {
    /// `[θ1, θ3]`, rad (from the encoders).
    pub theta: Vector2<T>,
    /// `[θ̇1, θ̇3]`, rad/s (measured or estimated, e.g. by [`crate::TrackingObserver`]).
    pub omega: Vector2<T>,
}

/// What a control step returns: torques already saturated, and its status.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlOutput<T> {
    /// Torques to apply at A and C, N m, within the limits.
    pub torque: Vector2<T>,
    /// The law's torques before saturation, N m (finite).
    pub demanded: Vector2<T>,
    /// Whether each motor hit its limit.
    pub saturated: [bool; 2],
    /// The law could not use its full model here (too close to a singularity) and fell back
    /// to a safe degraded form. Always false for PD.
    pub degraded: bool,
}

/// A control law for the 5-bar: one step per control tick.
pub trait Controller<T> {
    /// One control step: measured state and desired point in, saturated torques out.
    /// Errors only for non-finite input; never returns NaN or a torque past the limit.
    fn step(
        &mut self,
        measured: &JointState<T>,
        desired: &JointPoint<T>,
    ) -> Result<ControlOutput<T>, Error>;
    /// Clears internal state (integrators).
    fn reset(&mut self);
}

/// Clamps each component to `±limit` and reports which were clamped. A non-finite value
/// (which the laws avoid) becomes zero torque, flagged as saturated.
pub(crate) fn saturate<T: RealField + Copy>(
    tau: Vector2<T>,
    limit: &Vector2<T>,
) -> ControlOutput<T> {
    let one = |t: T, l: T| -> (T, T, bool) {
        if !t.is_finite() {
            (T::zero(), T::zero(), true)
        } else if t > l {
            (l, t, true)
        } else if t < -l {
            (-l, t, true)
        } else {
            (t, t, false)
        }
    };
    let (a, da, sa) = one(tau.x, limit.x);
    let (b, db, sb) = one(tau.y, limit.y);
    ControlOutput {
        torque: Vector2::new(a, b),
        demanded: Vector2::new(da, db),
        saturated: [sa, sb],
        degraded: false,
    }
}

pub(crate) fn check_inputs<T: RealField + Copy>(
    m: &JointState<T>,
    d: &JointPoint<T>,
) -> Result<(), Error> {
    angles2(&m.theta, "measured theta")?;
    finite2(&m.omega, "measured omega")?;
    angles2(&d.theta, "desired theta")?;
    finite2(&d.omega, "desired omega")?;
    finite2(&d.alpha, "desired alpha")
}

pub(crate) fn check_limit<T: RealField + Copy>(limit: &Vector2<T>) -> Result<(), Error> {
    for v in [limit.x, limit.y] {
        positive("torque_limit", v)?;
    }
    Ok(())
}

pub(crate) fn check_gains<T: RealField + Copy>(
    name: &'static str,
    g: &Vector2<T>,
) -> Result<(), Error> {
    nonnegative(name, g.x)?;
    nonnegative(name, g.y).map(drop)
}

/// Position error `θ_d - θ`, wrapped so that a desired angle across ±π is not a full turn.
pub(crate) fn angle_error<T: RealField + Copy>(d: &Vector2<T>, m: &Vector2<T>) -> Vector2<T> {
    Vector2::new(wrap_angle(d.x - m.x), wrap_angle(d.y - m.y))
}

/// Joint-independent PD with an optional integral term:
/// `τ = Kp (θ_d - θ) + Kd (θ̇_d - θ̇) + Ki ∫(θ_d - θ) dt`, each motor on its own.
///
/// The integrator only runs while neither motor saturates (conditional integration), so it
/// cannot wind up against the limit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pd<T> {
    /// Stiffness per joint, N m/rad. Tuned on the default rig's plant: 900.
    pub kp: Vector2<T>,
    /// Damping per joint, N m s/rad. Tuned on the default rig's plant: 3.5.
    pub kd: Vector2<T>,
    /// Integral gain per joint, N m/(rad s); zero for plain PD.
    pub ki: Vector2<T>,
    /// Torque limit per motor, N m. The paper's motors: 1.
    pub limit: Vector2<T>,
    /// Control period, s (the paper: 1/400).
    pub dt: T,
    integral: Vector2<T>,
}

impl<T: RealField + Copy> Pd<T> {
    /// PD (no integral term) with equal gains on both joints.
    pub fn new(kp: T, kd: T, limit: T, dt: T) -> Result<Self, Error> {
        Self::with_gains(
            Vector2::repeat(kp),
            Vector2::repeat(kd),
            Vector2::zeros(),
            Vector2::repeat(limit),
            dt,
        )
    }

    /// Per-joint gains and limits, validated.
    pub fn with_gains(
        kp: Vector2<T>,
        kd: Vector2<T>,
        ki: Vector2<T>,
        limit: Vector2<T>,
        dt: T,
    ) -> Result<Self, Error> {
        check_gains("kp", &kp)?;
        check_gains("kd", &kd)?;
        check_gains("ki", &ki)?;
        check_limit(&limit)?;
        positive("dt", dt)?;
        Ok(Self {
            kp,
            kd,
            ki,
            limit,
            dt,
            integral: Vector2::zeros(),
        })
    }
}

impl<T: RealField + Copy> Controller<T> for Pd<T> {
    fn step(&mut self, m: &JointState<T>, d: &JointPoint<T>) -> Result<ControlOutput<T>, Error> {
        check_inputs(m, d)?;
        let e = angle_error(&d.theta, &m.theta);
        let de = d.omega - m.omega;
        let tau = self.kp.component_mul(&e)
            + self.kd.component_mul(&de)
            + self.ki.component_mul(&self.integral);
        let out = saturate(tau, &self.limit);
        if !(out.saturated[0] || out.saturated[1]) {
            self.integral += e * self.dt;
        }
        Ok(out)
    }

    fn reset(&mut self) {
        self.integral = Vector2::zeros();
    }
}

/// The paper's computed-torque law through W (eqs. 16-19, with eq. 19's `W⁻¹` read as `Wᵀ`).
///
/// The outer loop is `u = θ̈_d + Kd (θ̇_d - θ̇) + Kp (θ_d - θ)` on the active joints; it is lifted
/// to all four joints through the loop, `θ̈ = W u + Ẇ θ̇_a`, fed through the serial arms and
/// mapped back, `τ_a = Wᵀ (M0 θ̈ + V0 + G0) + friction = M_a u + h_a + friction`. With an
/// exact model the active joints then obey `ë + Kd ė + Kp e = 0`.
///
/// Degraded mode: when the measured configuration is closer than `guard` to a singularity
/// (or does not assemble), the model is evaluated at the desired configuration instead,
/// which the trajectory check keeps clear; if that fails too, the outer loop is scaled by a
/// constant inertia bound. The torque stays finite and within the limits either way.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ComputedTorque<T> {
    /// The controller's model of the rig (may differ from the real one).
    pub model: FiveBar<T>,
    /// Assembly mode the rig runs in.
    pub assembly: Assembly,
    /// Outer-loop stiffness per joint, 1/s² (ωn²). Default rig: 50² = 2500.
    pub kp: Vector2<T>,
    /// Outer-loop damping per joint, 1/s (2 ζ ωn). Default rig: 100.
    pub kd: Vector2<T>,
    /// Torque limit per motor, N m.
    pub limit: Vector2<T>,
    /// Singularity measure below which the law degrades (dimensionless). Default
    /// [`ComputedTorque::DEFAULT_GUARD`].
    pub guard: T,
    pub(crate) fallback_inertia: Vector2<T>,
}

impl<T: RealField + Copy> ComputedTorque<T> {
    /// Default singularity guard (dimensionless): the law degrades below a measure of 0.02.
    pub const DEFAULT_GUARD: f64 = 0.02;

    /// A critically damped outer loop (`Kp = ωn²`, `Kd = 2 ζ ωn`) with equal gains on both
    /// joints; `natural_frequency` in rad/s, `limit` in N m.
    pub fn new(
        model: FiveBar<T>,
        assembly: Assembly,
        natural_frequency: T,
        damping: T,
        limit: T,
    ) -> Result<Self, Error> {
        let wn = natural_frequency;
        // Checked themselves: a negative ωn with a negative ζ gives valid-looking gains.
        nonnegative("natural_frequency", wn)?;
        nonnegative("damping", damping)?;
        Self::with_gains(
            model,
            assembly,
            Vector2::repeat(wn * wn),
            Vector2::repeat(c::<T>(2.0) * damping * wn),
            Vector2::repeat(limit),
        )
    }

    /// Per-joint outer-loop gains, validated.
    pub fn with_gains(
        model: FiveBar<T>,
        assembly: Assembly,
        kp: Vector2<T>,
        kd: Vector2<T>,
        limit: Vector2<T>,
    ) -> Result<Self, Error> {
        check_gains("kp", &kp)?;
        check_gains("kd", &kd)?;
        check_limit(&limit)?;
        // An upper bound of each diagonal entry of M_a far from singularities (the serial
        // arm's own at full stretch): used only when the model cannot be evaluated at all.
        let bound = |m: &crate::params::ChainMass<T>| {
            m.ia + m.ib + m.mb * m.la * m.la + c::<T>(2.0) * (m.la * m.sb).abs()
        };
        Ok(Self {
            fallback_inertia: Vector2::new(bound(&model.right), bound(&model.left)),
            model,
            assembly,
            kp,
            kd,
            limit,
            guard: c(Self::DEFAULT_GUARD),
        })
    }

    /// The same law with singularity guard `guard` (dimensionless).
    ///
    /// Errors: [`Error::InvalidParameter`] for a guard outside [0, 1).
    pub fn with_guard(mut self, guard: T) -> Result<Self, Error> {
        self.guard = fraction("guard", guard)?;
        Ok(self)
    }

    /// The model's torque `M_a u + h_a + friction` at active angles `theta`, rates `omega`.
    fn model_torque(
        &self,
        theta: Vector2<T>,
        omega: Vector2<T>,
        u: &Vector2<T>,
    ) -> Option<Vector2<T>> {
        let q = self.model.forward_kinematics(theta, self.assembly).ok()?;
        let (_, measure) = q.singularity().min();
        if measure < self.guard || q.assembly() != self.assembly {
            return None;
        }
        let g = self.model.passive_jacobian(&q).ok()?;
        let tau = self.model.inverse_dynamics_with(&q, &g, &omega, u) + self.model.friction(&omega);
        (tau.x.is_finite() && tau.y.is_finite()).then_some(tau)
    }
}

impl<T: RealField + Copy> Controller<T> for ComputedTorque<T> {
    fn step(&mut self, m: &JointState<T>, d: &JointPoint<T>) -> Result<ControlOutput<T>, Error> {
        check_inputs(m, d)?;
        let e = angle_error(&d.theta, &m.theta);
        let fb = self.kp.component_mul(&e) + self.kd.component_mul(&(d.omega - m.omega));
        let u = d.alpha + fb;
        if let Some(tau) = self.model_torque(m.theta, m.omega, &u) {
            return Ok(saturate(tau, &self.limit));
        }
        let tau = self
            .model_torque(d.theta, d.omega, &u)
            .unwrap_or_else(|| self.fallback_inertia.component_mul(&fb));
        let mut out = saturate(tau, &self.limit);
        out.degraded = true;
        Ok(out)
    }

    fn reset(&mut self) {}
}

//! Control that survives a wrong model: computed torque with integral action on the outer
//! loop, and an adaptive computed-torque law that estimates the base parameters online.

use nalgebra::{Matrix2, RealField, Vector2};

use crate::control::{angle_error, check_gains, check_inputs, check_limit, saturate};
use crate::util::{c, positive, to_f64};
use crate::{
    Assembly, BaseRegressor, BaseSet, BaseVector, ComputedTorque, Configuration, ControlOutput,
    Controller, Error, FiveBar, JointPoint, JointState,
};

/// Computed torque (the paper's law, [`ComputedTorque`]) with integral action on the outer
/// loop:
///
/// $$u = \ddot\theta_d + K_d \dot e + K_p e + K_i \textstyle\int e\\,dt, \qquad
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
        Self::with_poles(model, assembly, natural_frequency, T::one(), limit, dt)
    }

    /// A real pole at `-ωn` and a pair `s² + 2ζωn s + ωn²` (`natural_frequency` ωn in rad/s,
    /// `damping` ζ > 0): `Kp = (1 + 2ζ) ωn²`, `Kd = (1 + 2ζ) ωn`, `Ki = ωn³`, equal on both
    /// joints. ζ = 1 is [`ComputedTorqueIntegral::new`]'s triple pole; a smaller ζ keeps
    /// the integral gain with less `Kd` and `Kp`, which carry the rate and angle noise.
    pub fn with_poles(
        model: FiveBar<T>,
        assembly: Assembly,
        natural_frequency: T,
        damping: T,
        limit: T,
        dt: T,
    ) -> Result<Self, Error> {
        check_gains("damping", &Vector2::repeat(damping))?;
        let (kp, kd, ki) = Self::pole_gains(natural_frequency, damping);
        Self::with_gains(
            model,
            assembly,
            Vector2::repeat(kp),
            Vector2::repeat(kd),
            Vector2::repeat(ki),
            Vector2::repeat(limit),
            dt,
        )
    }

    /// `(Kp, Kd, Ki)` of [`ComputedTorqueIntegral::with_poles`]: `((1 + 2ζ) ωn²,
    /// (1 + 2ζ) ωn, ωn³)`, in 1/s², 1/s and 1/s³.
    pub fn pole_gains(natural_frequency: T, damping: T) -> (T, T, T) {
        let (wn, k) = (natural_frequency, T::one() + damping + damping);
        (k * wn * wn, k * wn, wn * wn * wn)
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
        positive("dt", dt)?;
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

    /// Keeps `|Ki ∫e| <= integral_limit` (a zero gain keeps a zero state), and the state
    /// finite: with a tiny gain `lim / k` overflows, and a huge period sums to infinity.
    fn clamp(&mut self) {
        let one = |z: T, k: T, lim: T| -> T {
            if k > T::zero() {
                let zmax = lim / k;
                let zmax = T::max_value().map_or(zmax, |big| zmax.min(big));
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

/// Adaptive computed torque on the closed chain with desired compensation (Sadegh and
/// Horowitz's DCAL), estimating the rig's base parameters online from a prior [`FiveBar`].
///
/// With `e = θ_d - θ` (wrapped), `ė = θ̇_d - θ̇`, the sliding variable `s = ė + Λ e`, the
/// law and the estimator are
///
/// $$\tau_a = Y_d \hat\varphi + M_a^0(q)\,(K_d \dot e + K_p e), \qquad
/// \dot{\hat\varphi} = \Gamma Y_d^\top s, \qquad
/// Y_d \varphi = M_a(q_d)\,\ddot\theta_d + h_a(q_d, \dot\theta_d),$$
///
/// with `Y_d = Y_b(q_d, θ̇_d, θ̈_d)` the base regressor ([`FiveBar::base_regressor`],
/// linear in the base parameters `φ` of [`FiveBar::base_parameters`]) evaluated on the
/// *desired* trajectory, and `M_a⁰` the prior's reduced inertia at the measured
/// configuration. With friction estimated, `Y_d` holds its columns at `θ̇_d`; otherwise the
/// prior's friction at `θ̇_d` is added (the desired rate: no chatter of the Coulomb term on
/// a noisy measured rate near a reversal). The outer loop `M_a⁰ (K_d ė + K_p e)` equals `K_D s + Λ M_a⁰ ė` with
/// `K_D = (kd - Λ) M_a⁰`: the Slotine–Li damping plus the part of `M_a θ̈_r` that the
/// desired regressor leaves out, so that with an exact model the error obeys
/// `ë + kd ė + kp e = 0` to first order, as under [`ComputedTorque`].
///
/// Why the desired regressor: the measured rates of a quantised encoder carry noise `n`.
/// A regressor built on them (`Y(q, θ̇, θ̈_d + Λ ė)` of the Slotine–Li law) contains `n`,
/// and so does `s`: the update `Yᵀ s` then holds `Λ M` times `n nᵀ`, whose mean is the
/// noise's variance, not zero, and the estimates settle where that bias balances the
/// tracking error rather than at the plant's parameters. `Y_d` depends on the reference
/// only, so `E[Y_dᵀ (s + n)] = Y_dᵀ s` for zero-mean noise: the noise makes the estimates
/// jitter but does not bias them. The torque's feed-forward `Y_d φ̂` is noise-free too. The
/// price: `Y φ - Y_d φ` is not compensated, but it is Lipschitz in `(e, ė)` along a bounded
/// reference, so the outer loop dominates it for small errors (the local form of
/// Sadegh–Horowitz's result; their `k_n ‖e‖² s` term, which makes it semi-global, is left
/// out: at the µrad errors of tracking it is nil, and in a large transient it would only
/// saturate the motors). With `V = ½ sᵀ M_a s + ½ eᵀ K e + ½ φ̃ᵀ Γ⁻¹ φ̃` the adaptation
/// cancels the parameter error's term `sᵀ Y_d φ̃` exactly. No acceleration is measured and
/// no model is inverted: the estimates need not stay physically consistent for the proof,
/// only bounded.
///
/// Gains from the computed-torque ones (`kp` 1/s², `kd` 1/s): `Λ` is a root of
/// `Λ² - kd Λ + kp = 0` (the smaller; `kd/2` if complex).
///
/// Robustness:
/// - the update is divided by `1 + tr(Y_d Γ Y_dᵀ) / (M bandwidth²)`, a normalised gradient:
///   on a fast, rich trajectory the plain gradient at 400 Hz outruns the tracking loop and
///   diverges. Where the divisor departs from 1 the cancellation in `V̇` above is only
///   partial, the price of a bounded adaptation rate;
/// - the estimates are projected onto a box `[lower, upper]` around the prior (clamping,
///   the projection for a diagonal Γ);
/// - the update is scaled by `max(0, 1 - dead_zone / |s|)`, so that small residuals do not
///   feed it;
/// - it only runs while the desired motion moves, `|θ̇_d| + |θ̈_d| / Λ >= motion_gate`: a
///   trajectory that holds still excites nothing (`Y_d` is then the gravity and friction
///   columns at most), and the estimator would only integrate sensor noise;
/// - the estimates are held while a motor saturates (the torque applied is not the law's)
///   or the law is degraded.
///
/// Degraded mode: when the measured or the desired configuration is closer than `guard` to
/// a singularity (or does not assemble), the current model's torque for
/// `u = θ̈_d + kd ė + kp e` is evaluated at the desired configuration if that one is clear,
/// and otherwise the outer loop is scaled by the prior's inertia bound, as in
/// [`ComputedTorque`]. The torque is finite and within the limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveComputedTorque<T> {
    /// The prior's computed-torque law: its model (the prior), assembly, outer-loop gains
    /// `kp`, `kd`, torque limit and singularity guard are this law's.
    pub ct: ComputedTorque<T>,
    /// Which base parameters are estimated (friction only if asked for).
    pub set: BaseSet,
    /// Adaptation gain per base parameter (Γ diagonal), in (parameter unit)² / (N m rad).
    /// Default: [`AdaptiveComputedTorque::DEFAULT_ADAPTATION`] times the square of the
    /// parameter's scale (prior value plus floor), so that all adapt at the same relative
    /// rate.
    pub gamma: BaseVector<T>,
    /// Lower end of the box of estimates, in each parameter's unit.
    pub lower: BaseVector<T>,
    /// Upper end of the box of estimates.
    pub upper: BaseVector<T>,
    /// Dead zone on `|s|`, rad/s: no adaptation below it. Default
    /// [`AdaptiveComputedTorque::DEFAULT_DEAD_ZONE`]; noise in `s` above it makes the
    /// estimates jitter about their values, not drift (the regressor is noise-free).
    pub dead_zone: T,
    /// The desired motion's `|θ̇_d| + |θ̈_d| / Λ` below which the estimates are held, rad/s.
    /// Default [`AdaptiveComputedTorque::DEFAULT_MOTION_GATE`]; 0 adapts always.
    pub motion_gate: T,
    /// Bound on the adaptation loop's natural frequency, rad/s: the update is divided by
    /// `1 + tr(Y Γ Yᵀ) / (M bandwidth²)` (`M` the prior's smaller inertia eigenvalue), a
    /// normalised gradient, so that a fast, rich trajectory does not drive the estimator
    /// faster than the tracking loop it feeds. Default
    /// [`AdaptiveComputedTorque::DEFAULT_BANDWIDTH`].
    pub bandwidth: T,
    /// Control period, s (the paper: 1/400).
    pub dt: T,
    lambda: Vector2<T>,
    prior: BaseVector<T>,
    estimate: BaseVector<T>,
}

impl<T: RealField + Copy> AdaptiveComputedTorque<T> {
    /// Default adaptation rate, 1/(N m rad): Γ's diagonal over the squared parameter
    /// scales. Tuned on the default rig: a 0.2 kg payload is learnt within a few seconds of
    /// the paper's circle.
    pub const DEFAULT_ADAPTATION: f64 = 8000.0;
    /// Default half-width of the box of estimates, relative to each parameter's scale: the
    /// estimates may move by up to three times the scale from the prior either way (a 0.2 kg
    /// payload on the default rig moves `ZZ4R` by 1.5 times its scale).
    pub const DEFAULT_BOX: f64 = 3.0;
    /// Default dead zone on `|s|`, rad/s: the residual of computed torque with an exact
    /// model at 400 Hz on the paper's circle (`Λ e` with `e` ~ 10 µrad), so that learning
    /// goes on down to that level. Measurement noise above it (32,000-count encoders and a
    /// 100 Hz observer put `|s|` well above it) only makes the estimates jitter: the
    /// desired regressor does not correlate with it.
    pub const DEFAULT_DEAD_ZONE: f64 = 5e-4;
    /// Default motion gate, rad/s: well below the rates of any trajectory worth learning
    /// from (the paper's circle turns the motors at about 1.5 rad/s), well above zero.
    pub const DEFAULT_MOTION_GATE: f64 = 0.05;
    /// Default bound on the adaptation loop's natural frequency, rad/s: twice `Λ` of the
    /// default gains. It leaves the paper's circle (a slow motion, small regressor) almost
    /// unnormalised, and keeps the estimator stable on a designed excitation run at 60 % of
    /// the torque limit on a plant much heavier than the prior, where the plain gradient
    /// diverges.
    pub const DEFAULT_BANDWIDTH: f64 = 100.0;

    /// From a prior rig, with equal outer-loop gains `kp` (1/s², e.g. 2500) and `kd` (1/s,
    /// e.g. 100) on both joints, `limit` N m, period `dt` s; the inertial base parameters
    /// (and the first moments if the prior has gravity) are estimated, friction is the
    /// prior's.
    pub fn new(
        prior: FiveBar<T>,
        assembly: Assembly,
        kp: T,
        kd: T,
        limit: T,
        dt: T,
    ) -> Result<Self, Error> {
        Self::with_gains(
            prior,
            assembly,
            Vector2::repeat(kp),
            Vector2::repeat(kd),
            Vector2::repeat(limit),
            dt,
            false,
        )
    }

    /// Per-joint gains and limits, and whether friction is estimated too.
    pub fn with_gains(
        prior: FiveBar<T>,
        assembly: Assembly,
        kp: Vector2<T>,
        kd: Vector2<T>,
        limit: Vector2<T>,
        dt: T,
        estimate_friction: bool,
    ) -> Result<Self, Error> {
        positive("dt", dt)?;
        let ct = ComputedTorque::with_gains(prior, assembly, kp, kd, limit)?;
        let root = |kp: T, kd: T| -> T {
            let disc = kd * kd - c::<T>(4.0) * kp;
            if disc > T::zero() {
                (kd - disc.sqrt()) * c(0.5)
            } else {
                kd * c(0.5)
            }
        };
        let (l1, l2) = (root(kp.x, kd.x), root(kp.y, kd.y));
        let set = prior.base_set(estimate_friction);
        let phi0 = prior.base_parameters(set);
        let names = set.names();
        let mut scale = BaseVector::zeros();
        for (i, s) in scale.iter_mut().enumerate() {
            if let Some(name) = names.get(i) {
                *s = phi0.get(i).copied().unwrap_or(T::zero()).abs() + scale_floor(name);
            }
        }
        let half = scale * c::<T>(Self::DEFAULT_BOX);
        let gamma = scale.component_mul(&scale) * c::<T>(Self::DEFAULT_ADAPTATION);
        let (lower, upper) = (phi0 - half, phi0 + half);
        // Finite but absurd gains (kd² overflows) or a prior whose base parameters overflow
        // (masses of 1e300) leave nothing to adapt with.
        let finite = |v: &[T]| v.iter().all(|x| x.is_finite());
        let usable = finite(&[l1, l2])
            && finite(gamma.as_slice())
            && finite(lower.as_slice())
            && finite(upper.as_slice());
        if !usable {
            return Err(Error::NonFinite {
                what: "adaptive law's rates or parameter scales (gains or prior too large)",
            });
        }
        Ok(Self {
            ct,
            set,
            gamma,
            lower,
            upper,
            dead_zone: c(Self::DEFAULT_DEAD_ZONE),
            motion_gate: c(Self::DEFAULT_MOTION_GATE),
            bandwidth: c(Self::DEFAULT_BANDWIDTH),
            dt,
            lambda: Vector2::new(l1, l2),
            prior: phi0,
            estimate: phi0,
        })
    }

    /// The current estimate of the base parameters (in `set`'s order; see
    /// [`FiveBar::base_parameters`]).
    pub fn base_parameters(&self) -> BaseVector<T> {
        self.estimate
    }

    /// Restores an estimate (e.g. one saved from [`AdaptiveComputedTorque::base_parameters`]),
    /// so that a learnt law can be stored and resumed. Entries past `set.k()` are ignored
    /// (kept at zero). Errors: a non-finite entry ([`Error::NonFinite`]), or one outside the
    /// box `lower..=upper` the update projects onto ([`Error::InvalidParameter`], named
    /// `"estimate"`): the law could never have reached it.
    pub fn set_base_parameters(&mut self, estimate: &BaseVector<T>) -> Result<(), Error> {
        let k = self.set.k();
        let mut next = BaseVector::zeros();
        let rows = next
            .iter_mut()
            .zip(estimate.iter().zip(self.lower.iter().zip(&self.upper)));
        for (slot, (&x, (&lo, &hi))) in rows.take(k) {
            if !x.is_finite() {
                return Err(Error::NonFinite {
                    what: "adaptive law's estimate",
                });
            }
            if x < lo || x > hi {
                return Err(Error::InvalidParameter {
                    name: "estimate",
                    expected: "each base parameter within the law's box lower..=upper",
                    value: to_f64(x),
                });
            }
            *slot = x;
        }
        self.estimate = next;
        Ok(())
    }

    /// The prior's base parameters, where [`Controller::reset`] returns.
    pub fn prior_parameters(&self) -> BaseVector<T> {
        self.prior
    }

    /// `Λ` per joint, 1/s.
    pub fn lambda(&self) -> Vector2<T> {
        self.lambda
    }

    /// The model's torque `Y_b(q, ω, a) φ̂` at a guarded configuration, plus the prior's
    /// friction when friction is not estimated.
    fn model_torque(
        &self,
        q: &Configuration<T>,
        w: Vector2<T>,
        a: Vector2<T>,
    ) -> Option<Vector2<T>> {
        let y = self.ct.model.base_regressor(self.set, q, w, a).ok()?;
        let mut tau = y * self.estimate;
        if !self.set.friction() {
            tau += self.ct.model.friction(&w);
        }
        tau.iter().all(|x| x.is_finite()).then_some(tau)
    }

    /// A configuration at `theta` in the law's assembly, clear of the guard.
    fn guarded(&self, theta: Vector2<T>) -> Option<Configuration<T>> {
        let q = self
            .ct
            .model
            .forward_kinematics(theta, self.ct.assembly)
            .ok()?;
        let (_, measure) = q.singularity().min();
        (measure >= self.ct.guard && q.assembly() == self.ct.assembly).then_some(q)
    }

    /// The desired regressor `Y_d` at the guarded desired configuration `qd`, and the
    /// prior's reduced inertia `M_a⁰` at the guarded measured configuration `q` with its
    /// smaller eigenvalue (the inertia the adaptation loop acts on).
    fn regressor(
        &self,
        q: &Configuration<T>,
        qd: &Configuration<T>,
        d: &JointPoint<T>,
    ) -> Option<(BaseRegressor<T>, Matrix2<T>, T)> {
        let model = &self.ct.model;
        let y = model.base_regressor(self.set, qd, d.omega, d.alpha).ok()?;
        let g = model.passive_jacobian(q).ok()?;
        let ma = model.reduced_with(q, &g, &Vector2::zeros()).ma;
        let half = (ma.m11 + ma.m22) * c(0.5);
        let det = ma.m11 * ma.m22 - ma.m12 * ma.m21;
        let inertia = half - (half * half - det).max(T::zero()).sqrt();
        (y.iter().chain(ma.iter()).all(|x| x.is_finite()) && inertia > T::zero())
            .then_some((y, ma, inertia))
    }
}

/// A floor under a base parameter's scale, by its kind (from its name): what a small
/// desktop rig's parameters of that kind are, so that a parameter the prior puts at zero
/// still gets a box and an adaptation rate.
fn scale_floor<T: RealField + Copy>(name: &str) -> T {
    // Inertias (kg m²) 1e-3; first moments (kg m), viscous (N m s/rad) and Coulomb (N m)
    // friction 1e-2.
    c(match name.get(..2) {
        Some("ZZ") => 1e-3,
        _ => 1e-2,
    })
}

impl<T: RealField + Copy> Controller<T> for AdaptiveComputedTorque<T> {
    fn step(&mut self, m: &JointState<T>, d: &JointPoint<T>) -> Result<ControlOutput<T>, Error> {
        check_inputs(m, d)?;
        let e = angle_error(&d.theta, &m.theta);
        let de = d.omega - m.omega;
        let s = de + self.lambda.component_mul(&e);
        let fb = self.ct.kp.component_mul(&e) + self.ct.kd.component_mul(&de);
        let qd = self.guarded(d.theta);
        let law = self
            .guarded(m.theta)
            .zip(qd.as_ref())
            .and_then(|(q, qd)| self.regressor(&q, qd, d));
        if let Some((y, ma, inertia)) = law {
            let mut tau = y * self.estimate + ma * fb;
            if !self.set.friction() {
                tau += self.ct.model.friction(&d.omega);
            }
            let out = saturate(tau, &self.ct.limit);
            let lam = (self.lambda.x + self.lambda.y) * c(0.5);
            let acc = if lam > T::zero() {
                d.alpha.norm() / lam
            } else {
                T::zero()
            };
            let moving = d.omega.norm() + acc >= self.motion_gate;
            if moving && !(out.saturated[0] || out.saturated[1]) {
                self.adapt(&y, &s, inertia);
            }
            return Ok(out);
        }
        let u = d.alpha + fb;
        let tau = qd
            .and_then(|q| self.model_torque(&q, d.omega, u))
            .unwrap_or_else(|| self.ct.fallback_inertia.component_mul(&fb));
        let mut out = saturate(tau, &self.ct.limit);
        out.degraded = true;
        Ok(out)
    }

    /// Back to the prior's estimates.
    fn reset(&mut self) {
        self.estimate = self.prior;
    }
}

impl<T: RealField + Copy> AdaptiveComputedTorque<T> {
    /// One estimator step: `φ̂ += dt Γ Yᵀ s` outside the dead zone, projected on the box.
    fn adapt(&mut self, y: &BaseRegressor<T>, s: &Vector2<T>, inertia: T) {
        let norm = s.norm();
        if norm <= self.dead_zone || !norm.is_finite() {
            return;
        }
        // The adaptation loop's natural frequency², tr(Y Γ Yᵀ) / M: normalised so that it
        // never exceeds `bandwidth`.
        let mut w2 = T::zero();
        for (col, g) in y.column_iter().zip(self.gamma.iter()) {
            w2 += col.norm_squared() * *g;
        }
        let cap = self.bandwidth * self.bandwidth;
        let normal = T::one() + w2 / (inertia * cap);
        if !normal.is_finite() {
            return;
        }
        let scale = (T::one() - self.dead_zone / norm) * self.dt / normal;
        let step = self.gamma.component_mul(&(y.transpose() * s)) * scale;
        if !step.iter().all(|x| x.is_finite()) {
            return;
        }
        let next = self.estimate + step;
        for i in 0..self.set.k() {
            if let (Some(x), Some(lo), Some(hi), Some(v)) = (
                self.estimate.get_mut(i),
                self.lower.get(i),
                self.upper.get(i),
                next.get(i),
            ) {
                *x = v.max(*lo).min(*hi);
            }
        }
    }
}

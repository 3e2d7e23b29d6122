//! Task-space impedance control: a spring and a damper between P and a desired point,
//! rendered through the transpose of the Jacobian, `τ = Jᵀ F`.
//!
//! The law is evaluated on the controller's model of the rig, from the forward kinematics
//! of the measured motor angles: `p = FK(θ_a)`, `ṗ = J θ̇_a`, and
//!
//! $$F = K (p_d - p) + D (\dot p_d - \dot p) + F_{ff}, \qquad \tau = J^\top F\\,(+\\ \text{compensation}).$$
//!
//! `Jᵀ` maps a force at P to the motor torques that balance it, by virtual work:
//! `δW = Fᵀ δp = Fᵀ J δθ_a = (Jᵀ F)ᵀ δθ_a`.
//!
//! Singularities (docs/conventions.md):
//! - Type II (links 2 and 4 aligned): `J ∝ 1/sin(φ4 - φ2)` blows up, so a bounded force needs
//!   unbounded torque. The rendered force is multiplied by a smooth taper of the type II
//!   measure `s`, 0 at or below `guard`, 1 at or above `2 guard`, `3x² - 2x³` with
//!   `x = (s - guard)/guard` in between; since `|J| ≤ l/s`, the product stays below
//!   `l/guard` and the torque is bounded right up to the singularity. Below `guard` the law
//!   renders nothing (the rig goes limp apart from friction compensation) and reports
//!   `degraded`. The model terms of the compensation grow like the passive Jacobian G,
//!   also as `1/sin(φ4 - φ2)`, and are tapered with the force; friction compensation
//!   depends on the rates only and is not.
//! - Measured angles that do not assemble on the model: no torque at all, `degraded`.
//! - Type I (a chain stretched or folded, P on the workspace boundary): `J` stays bounded
//!   but loses rank, so `Jᵀ F` is bounded too: the component of F along the stretched chain
//!   produces no torque (the structure carries it), and P cannot be pushed further out. Nothing
//!   blows up and nothing is tapered, except the optional inertia term, which needs `J⁻¹`
//!   and is tapered with the type I measure in the same way.

use nalgebra::{Matrix2, RealField, Vector2};

use crate::control::{check_limit, saturate};
use crate::util::{c, check_param, finite2, to_f64};
use crate::{
    Assembly, ControlOutput, Controller, Error, FiveBar, JointPoint, JointState, TaskPoint,
};

/// A control law whose desired motion is a point of P in task space, with a force to add.
///
/// The sibling of [`crate::Controller`] for task-space laws.
pub trait TaskController<T> {
    /// One control step: measured joint state, desired point of P and a feedforward force
    /// (N, the force the rig is to exert on P, world frame) in; saturated torques out.
    /// Errors only for non-finite input; never returns NaN or a torque past the limit.
    fn step(
        &mut self,
        measured: &JointState<T>,
        desired: &TaskPoint<T>,
        force: Vector2<T>,
    ) -> Result<ControlOutput<T>, Error>;
    /// Clears internal state (none for [`Impedance`]).
    fn reset(&mut self);
}

/// What the impedance law compensates of the rig's own dynamics, on top of `Jᵀ F`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Compensation {
    /// Nothing: the user feels K, D and the rig's full dynamics (its gravity, friction and
    /// inertia).
    #[default]
    None,
    /// Gravity and friction: `+ g_a(θ_a) + friction(θ̇_a)`, where `g_a` is `h_a` at zero
    /// rate (the gravity part of the reduced model). What the Python module calls
    /// `compensate=True`. The user feels K, D and the rig's inertia.
    GravityFriction,
    /// The whole model: `+ M_a J⁻¹ (a_d - J̇ θ̇_a) + h_a + friction`, so that with an exact
    /// model P obeys `Λ (p̈ - a_d) = F + F_ext` with `Λ = J⁻ᵀ M_a J⁻¹`: the spring and the
    /// damper act about the desired motion, with the rig's task-space inertia Λ (the
    /// inertia itself is not reshaped). Off by default.
    Dynamics,
}

impl Compensation {
    /// Every compensation, lightest first.
    pub const ALL: [Self; 3] = [Self::None, Self::GravityFriction, Self::Dynamics];

    /// A name for programs (bindings, logs): `"none"`, `"gravity_friction"` or `"dynamics"`.
    pub fn name(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::GravityFriction => "gravity_friction",
            Self::Dynamics => "dynamics",
        }
    }

    /// The compensation of that [`name`](Self::name), if any.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|c| c.name() == name)
    }
}

/// Task-space impedance control through `Jᵀ` (see the module documentation for the law and
/// its behaviour at singularities).
///
/// Typical gains on the default rig: K = 500..3000 N/m, D = 5..30 N s/m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Impedance<T> {
    /// The controller's model of the rig (may differ from the real one).
    pub model: FiveBar<T>,
    /// Assembly mode the rig runs in.
    pub assembly: Assembly,
    /// What of the rig's own dynamics the law compensates. Default none.
    pub compensation: Compensation,
    stiffness: Matrix2<T>,
    damping: Matrix2<T>,
    limit: Vector2<T>,
    guard: T,
}

/// Relative tolerance of the symmetry and semi-definiteness checks, for matrices built by
/// rotating a diagonal one (`R K Rᵀ` is symmetric only to round-off).
const MATRIX_TOL: f64 = 1e-6;

/// `m` validated (finite, symmetric, positive semi-definite up to round-off) and made
/// exactly symmetric.
fn check_matrix<T: RealField + Copy>(
    name: &'static str,
    m: &Matrix2<T>,
) -> Result<Matrix2<T>, Error> {
    if !m.iter().all(|x| x.is_finite()) {
        return Err(Error::NonFinite { what: name });
    }
    let scale = m
        .m11
        .abs()
        .max(m.m22.abs())
        .max(m.m12.abs())
        .max(m.m21.abs());
    let tol = c::<T>(MATRIX_TOL) * scale;
    let asym = m.m12 - m.m21;
    if asym.abs() > tol {
        return Err(Error::InvalidParameter {
            name,
            expected: "a symmetric matrix (m12 = m21); value is m12 - m21",
            value: to_f64(asym),
        });
    }
    let half: T = c(0.5);
    let off = m.m12 * half + m.m21 * half;
    if scale == T::zero() {
        return Ok(Matrix2::zeros());
    }
    // The smaller eigenvalue of [[a, b], [b, d]], (a + d)/2 - sqrt(((a - d)/2)² + b²), on
    // the matrix divided by its largest entry so that the squares cannot overflow.
    let (a, b, d) = (m.m11 / scale, off / scale, m.m22 / scale);
    let h = (a - d) * half;
    let low = ((a + d) * half - (h * h + b * b).sqrt()) * scale;
    if low < -tol {
        return Err(Error::InvalidParameter {
            name,
            expected: "a positive semi-definite matrix; value is its smallest eigenvalue",
            value: to_f64(low),
        });
    }
    Ok(Matrix2::new(m.m11, off, off, m.m22))
}

/// The smooth taper of a singularity measure: 0 at or below `guard`, 1 at or above
/// `2 guard`, `3x² - 2x³` with `x = (measure - guard)/guard` in between (C¹). A NaN
/// measure gives 0.
pub(crate) fn taper<T: RealField + Copy>(measure: T, guard: T) -> T {
    let x = (measure - guard) / guard;
    if x >= T::one() {
        T::one()
    } else if x > T::zero() {
        x * x * (c::<T>(3.0) - c::<T>(2.0) * x)
    } else {
        // At or below the guard, and for NaN.
        T::zero()
    }
}

/// Largest absolute component, 0 for a zero vector.
fn max_abs<T: RealField + Copy>(v: &Vector2<T>) -> T {
    v.x.abs().max(v.y.abs())
}

impl<T: RealField + Copy> Impedance<T> {
    /// Diagonal stiffness `k` (N/m) and damping `d` (N s/m) along the world axes, torque
    /// limit per motor `limit` (N m), no compensation, `guard` 0.02.
    ///
    /// Errors: [`Error::InvalidParameter`] for negative or non-finite gains or a limit that
    /// is not finite and > 0.
    pub fn new(
        model: FiveBar<T>,
        assembly: Assembly,
        k: Vector2<T>,
        d: Vector2<T>,
        limit: Vector2<T>,
    ) -> Result<Self, Error> {
        crate::control::check_gains("stiffness", &k)?;
        crate::control::check_gains("damping", &d)?;
        Self::with_matrices(
            model,
            assembly,
            Matrix2::from_diagonal(&k),
            Matrix2::from_diagonal(&d),
            limit,
        )
    }

    /// Full stiffness `k` (N/m) and damping `d` (N s/m) matrices: symmetric and positive
    /// semi-definite (a zero eigenvalue leaves P free along its direction).
    ///
    /// Errors: [`Error::NonFinite`] for a non-finite entry; [`Error::InvalidParameter`] for
    /// an asymmetric or indefinite matrix, or a bad limit.
    pub fn with_matrices(
        model: FiveBar<T>,
        assembly: Assembly,
        k: Matrix2<T>,
        d: Matrix2<T>,
        limit: Vector2<T>,
    ) -> Result<Self, Error> {
        let stiffness = check_matrix("stiffness", &k)?;
        let damping = check_matrix("damping", &d)?;
        check_limit(&limit)?;
        Ok(Self {
            model,
            assembly,
            compensation: Compensation::None,
            stiffness,
            damping,
            limit,
            guard: c(crate::ComputedTorque::<T>::DEFAULT_GUARD),
        })
    }

    /// This controller with another compensation.
    pub fn with_compensation(self, compensation: Compensation) -> Self {
        Self {
            compensation,
            ..self
        }
    }

    /// This controller with another singularity guard (dimensionless, in (0, 0.5)): the
    /// taper runs from `guard` (nothing rendered) to `2 guard` (the full law).
    pub fn with_guard(self, guard: T) -> Result<Self, Error> {
        let ok = guard.is_finite() && guard > T::zero() && guard < c(0.5);
        check_param("guard", "a value in (0, 0.5)", guard, ok)?;
        Ok(Self { guard, ..self })
    }

    /// Stiffness K, N/m (symmetric, positive semi-definite).
    pub fn stiffness(&self) -> &Matrix2<T> {
        &self.stiffness
    }

    /// Damping D, N s/m (symmetric, positive semi-definite).
    pub fn damping(&self) -> &Matrix2<T> {
        &self.damping
    }

    /// Torque limit per motor, N m.
    pub fn limit(&self) -> &Vector2<T> {
        &self.limit
    }

    /// The singularity guard (see [`Impedance::with_guard`]).
    pub fn guard(&self) -> T {
        self.guard
    }

    /// Replaces the stiffness, validated as in [`Impedance::with_matrices`].
    pub fn set_stiffness(&mut self, k: Matrix2<T>) -> Result<(), Error> {
        self.stiffness = check_matrix("stiffness", &k)?;
        Ok(())
    }

    /// Replaces the damping, validated as in [`Impedance::with_matrices`].
    pub fn set_damping(&mut self, d: Matrix2<T>) -> Result<(), Error> {
        self.damping = check_matrix("damping", &d)?;
        Ok(())
    }

    /// The compensation torque and whether it had to be tapered, at configuration `q`.
    fn compensation_torque(
        &self,
        q: &crate::Configuration<T>,
        omega: &Vector2<T>,
        desired: &TaskPoint<T>,
        type2: T,
    ) -> (Vector2<T>, bool) {
        if self.compensation == Compensation::None {
            return (Vector2::zeros(), false);
        }
        let friction = self.model.friction(omega);
        // G (hence h_a and M_a) grows like 1/sin(φ4 - φ2): taper the model terms with the
        // rendered force. Friction depends on the rates only.
        let l2 = taper(type2, self.guard);
        let Some(g) = (l2 > T::zero())
            .then(|| self.model.passive_jacobian(q).ok())
            .flatten()
        else {
            return (friction, true);
        };
        let tapered = l2 < T::one();
        match self.compensation {
            Compensation::None => (Vector2::zeros(), false),
            Compensation::GravityFriction => {
                let gravity = self.model.reduced_with(q, &g, &Vector2::zeros()).ha;
                (gravity * l2 + friction, tapered)
            }
            Compensation::Dynamics => {
                let m = self.model.reduced_with(q, &g, omega);
                let (_, type1) = q.singularity().type1();
                let l1 = taper(type1, self.guard);
                let inertia = (l1 > T::zero())
                    .then(|| {
                        let ji = self.model.inverse_jacobian(q).ok()?;
                        let bias = self.model.jacobian_bias(q, *omega).ok()?;
                        Some(m.ma * (ji * (desired.a - bias)) * l1)
                    })
                    .flatten();
                let inertia_tapered = l1 < T::one() || inertia.is_none();
                (
                    (inertia.unwrap_or_else(Vector2::zeros) + m.ha) * l2 + friction,
                    tapered || inertia_tapered,
                )
            }
        }
    }
}

impl<T: RealField + Copy> TaskController<T> for Impedance<T> {
    fn step(
        &mut self,
        measured: &JointState<T>,
        desired: &TaskPoint<T>,
        force: Vector2<T>,
    ) -> Result<ControlOutput<T>, Error> {
        finite2(&measured.theta, "measured theta")?;
        finite2(&measured.omega, "measured omega")?;
        finite2(&desired.p, "desired p")?;
        finite2(&desired.v, "desired v")?;
        finite2(&desired.a, "desired a")?;
        finite2(&force, "force")?;
        let Ok(q) = self.model.forward_kinematics(measured.theta, self.assembly) else {
            // The measured angles do not assemble on the model (noise at the workspace
            // boundary, or a model far from the rig): no position to render a force from.
            let mut out = saturate(Vector2::zeros(), &self.limit);
            out.degraded = true;
            return Ok(out);
        };
        let type2 = q.singularity().type2;
        let lambda = taper(type2, self.guard);
        let omega = measured.omega;
        // The law is evaluated on inputs scaled by s so that absurd but finite inputs
        // (errors of 1e300 m) cannot overflow before the saturation; τ = s · τ_s.
        let (tau_s, s) = match (lambda > T::zero())
            .then(|| self.model.jacobian(&q).ok())
            .flatten()
        {
            Some(j) => {
                let e = desired.p - q.p;
                let s = T::one()
                    .max(max_abs(&e))
                    .max(max_abs(&desired.v))
                    .max(max_abs(&omega))
                    .max(max_abs(&force));
                let inv = T::one() / s;
                let ev = desired.v * inv - j * (omega * inv);
                let f = self.stiffness * (e * inv) + self.damping * ev + force * inv;
                (j.transpose() * f * lambda, s)
            }
            None => (Vector2::zeros(), T::one()),
        };
        let (comp, comp_tapered) = self.compensation_torque(&q, &omega, desired, type2);
        let degraded = lambda < T::one() || comp_tapered;
        let tau = tau_s * s + comp;
        let mut out = if tau.iter().all(|x| x.is_finite()) {
            saturate(tau, &self.limit)
        } else {
            // Overflow: the demand is beyond anything representable; keep its direction.
            let big = T::max_value().unwrap_or(T::one());
            let one = |t: T, l: T| -> (T, T) {
                if t > T::zero() {
                    (l, big)
                } else if t < T::zero() {
                    (-l, -big)
                } else {
                    (T::zero(), T::zero())
                }
            };
            let (a, da) = one(tau_s.x, self.limit.x);
            let (b, db) = one(tau_s.y, self.limit.y);
            ControlOutput {
                torque: Vector2::new(a, b),
                demanded: Vector2::new(da, db),
                saturated: [true, true],
                degraded: true,
            }
        };
        out.degraded |= degraded;
        Ok(out)
    }

    fn reset(&mut self) {}
}

/// The impedance law behind the joint-space [`Controller`] trait, so that a [`crate::Tick`]
/// (a firmware's timer interrupt, the simulator's runner) can run it on a joint path: the
/// desired joint point is turned into the desired point of P by the model's kinematics,
/// `p_d = FK(θ_d)`, `ṗ_d = J θ̇_d`, `p̈_d = J θ̈_d + J̇ θ̇_d`, and no feed-forward force is added.
/// Where the desired point does not map (a singular or unassembled desired pose, which a
/// checked path avoids) the output is zero torque flagged degraded.
impl<T: RealField + Copy> Controller<T> for Impedance<T> {
    fn step(
        &mut self,
        measured: &JointState<T>,
        desired: &JointPoint<T>,
    ) -> Result<ControlOutput<T>, Error> {
        finite2(&desired.theta, "desired theta")?;
        finite2(&desired.omega, "desired omega")?;
        finite2(&desired.alpha, "desired alpha")?;
        let task = self
            .model
            .forward_kinematics(desired.theta, self.assembly)
            .and_then(|q| {
                let j = self.model.jacobian(&q)?;
                let bias = self.model.jacobian_bias(&q, desired.omega)?;
                Ok(TaskPoint {
                    p: q.p,
                    v: j * desired.omega,
                    a: j * desired.alpha + bias,
                })
            });
        match task {
            Ok(task) => TaskController::step(self, measured, &task, Vector2::zeros()),
            Err(_) => {
                finite2(&measured.theta, "measured theta")?;
                finite2(&measured.omega, "measured omega")?;
                let mut out = saturate(Vector2::zeros(), &self.limit);
                out.degraded = true;
                Ok(out)
            }
        }
    }

    fn reset(&mut self) {}
}

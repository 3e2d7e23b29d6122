//! The closed-chain dynamics done the classic way, with Lagrange multipliers: the baseline
//! the paper's W route avoids (its refs. 4-6), kept here so that benches and tests can put
//! the two side by side.
//!
//! All four joints `q = [θ1, θ3, θ2, θ4]` are coordinates, held together by the loop
//! constraint
//!
//! $$\Phi(q) = P_{\text{right}}(q) - P_{\text{left}}(q) = 0,$$
//!
//! with `P_right = A + l1 e(θ1) + l2 e(θ1+θ2)` and `P_left = C + l3 e(θ3) + l4 e(θ3+θ4)`.
//! The serial arms' `M0`, `V0`, `G0` (from [`FiveBar::serial_dynamics`]) then obey
//!
//! $$M_0 \ddot q + V_0 + G_0 + \Phi_q^\top \lambda = \begin{bmatrix}\tau_a - \tau_f \\ 0\end{bmatrix},
//! \qquad \Phi_q \ddot q = -\dot\Phi_q \dot q,$$
//!
//! where `λ` (N) is the force of the pin at P on the left chain's tip (the right chain's tip
//! feels `-λ`) and `τ_f = b ω + f sign ω` the friction at the active joints. Rotor inertia and
//! payload are already in `M0`, so both routes use the same model and must agree to rounding.

use fivebar_core::nalgebra::{
    Matrix2, Matrix2x4, Matrix4, Matrix6, RealField, Vector2, Vector4, Vector6,
};
use fivebar_core::{Configuration, Error, FiveBar, SingularityKind};

/// The loop constraint's first and second order terms at one configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopConstraint<T> {
    /// `Φ_q = ∂Φ/∂q` (2x4, m/rad), columns in the joint order `[θ1, θ3, θ2, θ4]`.
    pub jacobian: Matrix2x4<T>,
    /// `Φ̇_q q̇` (m/s²): the constraint's acceleration for `q̈ = 0`, its centripetal terms.
    pub bias: Vector2<T>,
}

/// What the multiplier route's inverse dynamics returns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InverseSolution<T> {
    /// Motor torques at A and C, N m, friction included.
    pub torque: Vector2<T>,
    /// Lagrange multipliers: the pin force at P on the left chain's tip, N.
    pub lambda: Vector2<T>,
    /// All four joint rates `[θ̇1, θ̇3, θ̇2, θ̇4]`, rad/s, passive ones from `Φ_q q̇ = 0`.
    pub dtheta: Vector4<T>,
    /// All four joint accelerations, rad/s², passive ones from `Φ_q q̈ = -Φ̇_q q̇`.
    pub ddtheta: Vector4<T>,
}

/// What the multiplier route's forward dynamics returns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForwardSolution<T> {
    /// All four joint accelerations `[θ̈1, θ̈3, θ̈2, θ̈4]`, rad/s².
    pub ddtheta: Vector4<T>,
    /// Lagrange multipliers: the pin force at P on the left chain's tip, N.
    pub lambda: Vector2<T>,
}

/// `Φ(q) = P_right - P_left` (m) for all four angles `[θ1, θ3, θ2, θ4]` (rad), from the
/// angles themselves: zero exactly when the loop closes.
pub fn loop_residual<T: RealField + Copy>(rig: &FiveBar<T>, theta: &Vector4<T>) -> Vector2<T> {
    let p = rig.params();
    let e = |a: T| Vector2::new(a.cos(), a.sin());
    let right = rig.a() + e(theta.x) * p.l1 + e(theta.x + theta.z) * p.l2;
    let left = rig.c() + e(theta.y) * p.l3 + e(theta.y + theta.w) * p.l4;
    right - left
}

/// `Φ_q` and `Φ̇_q q̇` at configuration `q` with all four joint rates `dtheta` (rad/s).
///
/// With `e⊥` the unit vector turned a quarter turn, the columns of `Φ_q` are
/// `l1 e1⊥ + l2 e2⊥`, `-(l3 e3⊥ + l4 e4⊥)`, `l2 e2⊥`, `-l4 e4⊥`, and
/// `Φ̇_q q̇ = -l1 θ̇1² e1 - l2 (θ̇1+θ̇2)² e2 + l3 θ̇3² e3 + l4 (θ̇3+θ̇4)² e4`.
pub fn loop_constraint<T: RealField + Copy>(
    rig: &FiveBar<T>,
    q: &Configuration<T>,
    dtheta: &Vector4<T>,
) -> LoopConstraint<T> {
    let p = rig.params();
    let [e1, e2, e3, e4] = q.e;
    let perp = |v: Vector2<T>| Vector2::new(-v.y, v.x);
    let c3 = perp(e2) * p.l2;
    let c4 = -perp(e4) * p.l4;
    let c1 = perp(e1) * p.l1 + c3;
    let c2 = -perp(e3) * p.l3 + c4;
    #[rustfmt::skip]
    let jacobian = Matrix2x4::new(
        c1.x, c2.x, c3.x, c4.x,
        c1.y, c2.y, c3.y, c4.y,
    );
    let (w1, w3) = (dtheta.x, dtheta.y);
    let (w12, w34) = (w1 + dtheta.z, w3 + dtheta.w);
    let bias = e3 * (p.l3 * w3 * w3) + e4 * (p.l4 * w34 * w34)
        - e1 * (p.l1 * w1 * w1)
        - e2 * (p.l2 * w12 * w12);
    LoopConstraint { jacobian, bias }
}

fn finite2<T: RealField + Copy>(v: &Vector2<T>, what: &'static str) -> Result<(), Error> {
    if v.x.is_finite() && v.y.is_finite() {
        Ok(())
    } else {
        Err(Error::NonFinite { what })
    }
}

fn singular<T: RealField + Copy>(rig: &FiveBar<T>, q: &Configuration<T>) -> Error {
    Error::Singular {
        kind: SingularityKind::TypeII,
        measure: q.sin24().abs().to_subset().unwrap_or(f64::NAN),
        margin: rig.margin().to_subset().unwrap_or(f64::NAN),
    }
}

/// The same refusal as the W route: the passive block of `Φ_q` has determinant
/// `-l2 l4 sin(φ4-φ2)`, so the solves below lose their meaning at a type II singularity.
fn guard<T: RealField + Copy>(rig: &FiveBar<T>, q: &Configuration<T>) -> Result<(), Error> {
    if q.sin24().abs() < rig.margin() {
        Err(singular(rig, q))
    } else {
        Ok(())
    }
}

/// The passive columns `[∂Φ/∂θ2, ∂Φ/∂θ4]` of `Φ_q`.
fn passive_block<T: RealField + Copy>(phi: &Matrix2x4<T>) -> Matrix2<T> {
    phi.fixed_columns::<2>(2).into_owned()
}

/// The active columns `[∂Φ/∂θ1, ∂Φ/∂θ3]` of `Φ_q`.
fn active_block<T: RealField + Copy>(phi: &Matrix2x4<T>) -> Matrix2<T> {
    phi.fixed_columns::<2>(0).into_owned()
}

/// All four joint rates from the active ones, by solving `Φ_q q̇ = 0` for the passive rates
/// (a 2x2 LU solve). Errors: non-finite rates; type II below the rig's margin.
pub fn joint_rates<T: RealField + Copy>(
    rig: &FiveBar<T>,
    q: &Configuration<T>,
    dtheta_a: Vector2<T>,
) -> Result<Vector4<T>, Error> {
    finite2(&dtheta_a, "dtheta_a")?;
    guard(rig, q)?;
    // Φ_q depends on the configuration only, so zero rates give it without the bias.
    let phi = loop_constraint(rig, q, &Vector4::zeros()).jacobian;
    rates_with(rig, q, &phi, &dtheta_a)
}

fn rates_with<T: RealField + Copy>(
    rig: &FiveBar<T>,
    q: &Configuration<T>,
    phi: &Matrix2x4<T>,
    dtheta_a: &Vector2<T>,
) -> Result<Vector4<T>, Error> {
    let rhs = -(active_block(phi) * dtheta_a);
    let dp = passive_block(phi)
        .lu()
        .solve(&rhs)
        .ok_or_else(|| singular(rig, q))?;
    Ok(Vector4::new(dtheta_a.x, dtheta_a.y, dp.x, dp.y))
}

/// Closed-chain inverse dynamics with multipliers: the motor torques (N m, friction
/// included) and pin force that give active accelerations `ddtheta_a` (rad/s²) at rates
/// `dtheta_a` (rad/s).
///
/// The passive rates come from `Φ_q q̇ = 0` and the passive accelerations from
/// `Φ_q q̈ = -Φ̇_q q̇` (2x2 LU solves); then the four equations of motion,
/// linear in the unknowns `[τ1, τ3, λx, λy]`,
///
/// $$\begin{bmatrix} -I_2 & \Phi_{q,a}^\top \\ 0 & \Phi_{q,p}^\top \end{bmatrix}
/// \begin{bmatrix}\tau_a \\ \lambda\end{bmatrix} = -(M_0 \ddot q + V_0 + G_0),$$
///
/// are solved by a 4x4 LU with partial pivoting.
///
/// Errors: non-finite input; type II below the rig's margin.
pub fn inverse_dynamics<T: RealField + Copy>(
    rig: &FiveBar<T>,
    q: &Configuration<T>,
    dtheta_a: Vector2<T>,
    ddtheta_a: Vector2<T>,
) -> Result<InverseSolution<T>, Error> {
    finite2(&dtheta_a, "dtheta_a")?;
    finite2(&ddtheta_a, "ddtheta_a")?;
    guard(rig, q)?;
    let phi = loop_constraint(rig, q, &Vector4::zeros()).jacobian;
    let dtheta = rates_with(rig, q, &phi, &dtheta_a)?;
    let bias = loop_constraint(rig, q, &dtheta).bias;
    let rhs = -(active_block(&phi) * ddtheta_a) - bias;
    let ddp = passive_block(&phi)
        .lu()
        .solve(&rhs)
        .ok_or_else(|| singular(rig, q))?;
    let ddtheta = Vector4::new(ddtheta_a.x, ddtheta_a.y, ddp.x, ddp.y);

    let sd = rig.serial_dynamics(q, dtheta)?;
    let tau0 = sd.m0 * ddtheta + sd.v0 + sd.g0;
    let (o, z) = (T::one(), T::zero());
    #[rustfmt::skip]
    let a = Matrix4::new(
        -o, z,  phi.m11, phi.m21,
        z,  -o, phi.m12, phi.m22,
        z,  z,  phi.m13, phi.m23,
        z,  z,  phi.m14, phi.m24,
    );
    let x = a.lu().solve(&(-tau0)).ok_or_else(|| singular(rig, q))?;
    Ok(InverseSolution {
        torque: Vector2::new(x.x, x.y) + rig.friction(&dtheta_a),
        lambda: Vector2::new(x.z, x.w),
        dtheta,
        ddtheta,
    })
}

/// Closed-chain forward dynamics with multipliers: all four joint accelerations and the
/// pin force under motor torques `tau_a` (N m) at active rates `dtheta_a` (rad/s), from the
/// KKT system solved by a 6x6 LU with partial pivoting,
///
/// $$\begin{bmatrix} M_0 & \Phi_q^\top \\ \Phi_q & 0 \end{bmatrix}
/// \begin{bmatrix}\ddot q \\ \lambda\end{bmatrix} =
/// \begin{bmatrix}\tau - V_0 - G_0 \\ -\dot\Phi_q \dot q\end{bmatrix},
/// \qquad \tau = [\tau_a - \tau_f;\ 0,\ 0].$$
///
/// Errors: non-finite input; type II below the rig's margin.
pub fn forward_dynamics<T: RealField + Copy>(
    rig: &FiveBar<T>,
    q: &Configuration<T>,
    dtheta_a: Vector2<T>,
    tau_a: Vector2<T>,
) -> Result<ForwardSolution<T>, Error> {
    finite2(&dtheta_a, "dtheta_a")?;
    finite2(&tau_a, "tau_a")?;
    guard(rig, q)?;
    let phi = loop_constraint(rig, q, &Vector4::zeros()).jacobian;
    let dtheta = rates_with(rig, q, &phi, &dtheta_a)?;
    let bias = loop_constraint(rig, q, &dtheta).bias;
    let sd = rig.serial_dynamics(q, dtheta)?;

    let mut k = Matrix6::zeros();
    k.fixed_view_mut::<4, 4>(0, 0).copy_from(&sd.m0);
    k.fixed_view_mut::<4, 2>(0, 4).copy_from(&phi.transpose());
    k.fixed_view_mut::<2, 4>(4, 0).copy_from(&phi);
    let drive = tau_a - rig.friction(&dtheta_a);
    let rest = -(sd.v0 + sd.g0);
    let rhs = Vector6::new(
        drive.x + rest.x,
        drive.y + rest.y,
        rest.z,
        rest.w,
        -bias.x,
        -bias.y,
    );
    let x = k.lu().solve(&rhs).ok_or_else(|| singular(rig, q))?;
    Ok(ForwardSolution {
        ddtheta: Vector4::new(x[0], x[1], x[2], x[3]),
        lambda: Vector2::new(x[4], x[5]),
    })
}

//! Kinematics, closed-chain dynamics and real-time control of the planar 2-DOF 5-bar
//! parallel manipulator, after "Dynamics and Control of 2 DOF 5-bar Parallel Manipulator
//! with Closed Chain": the Jacobian by the orthogonality of position and velocity vectors,
//! the matrix W of the passive joints with respect to the active ones, inverse dynamics
//! through two virtual serial arms, and the computed-torque law built on W.
//!
//! `#![no_std]`, no heap, generic over `f32` and `f64`; frames, angles and modes follow the
//! project's [`conventions`] (origin midway between the motors A = (d/2, 0) and
//! C = (-d/2, 0), θ1 and θ3 absolute, θ2 and θ4 relative, joint order `[θ1, θ3, θ2, θ4]`).
//! Features, both off by default: `std` (the platform's float maths) and `serde` (the errors
//! serialize, each variant as its fields; an excitation's series and check serialize and
//! deserialize; no allocator needed).
//!
//! ```
//! use fivebar_core::{Assembly, FiveBar, WorkingMode};
//! use nalgebra::Vector2;
//!
//! let rig = FiveBar::<f64>::default_rig();
//! let p = Vector2::new(0.02, 0.25);
//! let theta_a = rig.inverse_kinematics(p, WorkingMode::OUTWARD)?;
//! let q = rig.forward_kinematics(theta_a, Assembly::Negative)?;
//! assert!((q.p - p).norm() < 1e-12);
//!
//! // Motor torques for a given motion, and back.
//! let (w, a) = (Vector2::new(1.0, -0.5), Vector2::new(3.0, 2.0));
//! let tau = rig.inverse_dynamics(&q, w, a)?;
//! let back = rig.forward_dynamics(&q, w, tau)?;
//! assert!((back - a).norm() < 1e-9);
//! # Ok::<(), fivebar_core::Error>(())
//! ```
//!
//! # The paper, equation by equation
//!
//! Where the paper's closed forms assume a symmetric rig (l1 = l3, l2 = l4), the code solves
//! the general geometry; `tests/paper.rs` checks the closed forms against it.
//!
//! | Eq. | § | What | Implemented by |
//! |---|---|---|---|
//! | 1 | 2.1 | loop closure: P from the right chain = P from the left | [`FiveBar::forward_kinematics`] (circle intersection), [`Configuration`] |
//! | 2 | 2.1 | passive angles, symmetric rig | [`FiveBar::forward_kinematics`]: eq. 2 as printed is [`Assembly::Negative`], its other arcsine branch [`Assembly::Positive`] |
//! | 3, 4 | 2.2 | one chain's P, squared to eliminate its passive angle | [`FiveBar::inverse_kinematics`], [`FiveBar::ik_configuration`] |
//! | 5 | 2.2 | half-angle solution for θ3 (5.a) and θ1 (5.b) | [`FiveBar::inverse_kinematics`]. **Typos**: `β1 = 2 Px l3 + l3 d` (printed `2 Py l3 + l3 d`), `β2 = 2 Px l1 - l1 d` (printed `2 Px l1 + l1 d`) |
//! | Table 1 | 2.2 | the four working modes | [`WorkingMode::ALL`] (Mode 1..4 in order), [`WorkingMode::paper_mode`] |
//! | 7, 8 | 2.3 | right chain's P and its rate `Ṗ` | [`Configuration`], [`FiveBar::jacobian`] |
//! | 9 | 2.3 | `r2 · Ṗ = l1 l2 S2 θ̇1`: the passive rate drops out | [`FiveBar::inverse_jacobian`] (row by row); differentiated once more in [`FiveBar::joint_point`] |
//! | 10 | 2.3 | the Jacobian J | [`FiveBar::jacobian`]; the printed denominator `S_(3+12)` is `sin((θ3+θ4) - (θ1+θ2))` |
//! | 11 | 3.1 | `τ_a = Wᵀ τ0`: serial-arm torques to motor torques | [`FiveBar::inverse_dynamics`] |
//! | 12 | 3.1 | `W = [I; ∂θ_p/∂θ_a]` | [`FiveBar::w_matrix`], [`FiveBar::passive_jacobian`] (G), [`FiveBar::joint_velocities`]; `Ẇ θ̇_a` (for accelerations, not in the paper): [`FiveBar::w_bias`] |
//! | 13, 14 | 3.2 | closed-chain model with multipliers λ and constraint | not formed (no λ is computed); its equivalent in active coordinates, `M_a = Wᵀ M0 W`: [`FiveBar::reduced_model`], [`FiveBar::forward_dynamics`] |
//! | 15 | 3.2 | the two serial arms, `M0 θ̈ + V0 = τ0` | [`FiveBar::serial_dynamics`] ([`SerialDynamics`], gravity `G0` added) |
//! | 16, 17 | 3.2 | computed torque on the serial arms, outer loop `u` | [`ComputedTorque`]: `u` on the active joints, lifted by `θ̈ = W u + Ẇ θ̇_a` |
//! | 18 | 3.2 | `τ^c = P τ_a`: zero torque at the passive joints | implicit: a law returns only `τ_a` ([`ControlOutput`]) |
//! | 19 | 3.2 | the computed-torque law through W | [`ComputedTorque`]. **Typo**: `W⁻¹` is read as `Wᵀ` (W is 4x2; eq. 11) |
//!
//! The paper numbers no eq. 6. Its experiment (§4): [`Circle::paper`], [`Pd`] against
//! [`ComputedTorque`], [`Encoder`]'s default of 32,000 counts a turn; its rate, limits and
//! the settings the project runs it with, once for every crate: [`paper`].
//!
//! # Beyond the paper
//!
//! | Topic | Items |
//! |---|---|
//! | the regressor's derivation, the base set's regrouping formulas ([`regressor`]); the impedance law's ([`impedance`]); homing's state machine ([`homing`]); one control tick's order of events ([`tick`]) | module pages |
//! | regressor form and base parameters (identification) | [`FiveBar::regressor`], [`FiveBar::parameters`], [`FiveBar::base_set`], [`FiveBar::base_parameters`], [`FiveBar::base_regressor`], [`FiveBar::from_base_parameters`], [`BaseSet`] |
//! | exciting trajectories | [`FourierSeries`], [`FourierTrajectory`], [`ExcitationCheck`] |
//! | computed torque with integral action | [`ComputedTorqueIntegral`] |
//! | adaptive computed torque | [`AdaptiveComputedTorque`] |
//! | task-space impedance | [`Impedance`], [`TaskController`], [`Compensation`] |
//! | external force on P | [`FiveBar::estimate_force`] |
//! | homing against hard stops | [`Homing`], [`HomingConfig`] |
//! | friction, accelerations of P | [`FiveBar::friction`], [`FiveBar::jacobian_bias`] |
//! | fault detection and a safe fallback around any law | [`Supervisor`], [`SupervisorConfig`], [`Fault`] |
//! | checked trajectories, sensors | [`JointTrajectory`], [`Encoder`], [`TrackingObserver`] |
#![no_std]
#![warn(missing_docs)]
#![cfg_attr(
    not(test),
    deny(
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::panic,
        clippy::indexing_slicing,
        clippy::unreachable,
        clippy::todo,
        clippy::unimplemented
    )
)]

// Modules whose own documentation carries derivations or tables are public (their items
// are re-exported at the root as well); the rest are private, their items re-exported.
mod control;
mod differential;
mod dynamics;
mod error;
mod excitation;
mod force;
pub mod homing;
pub mod impedance;
mod kinematics;
mod maths;
pub mod paper;
mod params;
pub mod regressor;
mod robust;
mod sensor;
mod supervisor;
pub mod tick;
mod trajectory;
mod util;

/// Frames, angles, modes and parameters: `docs/conventions.md`, the one definition every
/// crate of the workspace follows.
#[doc = include_str!("../conventions.md")]
pub mod conventions {}

pub use control::{ComputedTorque, ControlOutput, Controller, JointState, Pd};
pub use dynamics::{ReducedModel, SerialDynamics};
pub use error::{Error, PathCause, Shown, SingularityKind, motor_name};
pub use excitation::{ExcitationCheck, FourierSeries, FourierTrajectory, MAX_HARMONICS};
#[doc(inline)]
pub use homing::{Homing, HomingConfig, HomingOutput, HomingPhase};
#[doc(inline)]
pub use impedance::{Compensation, Impedance, TaskController};
pub use kinematics::{Assembly, Configuration, Sign, Singularity, WorkingMode};
pub use params::{Chain, FiveBar, Link, Params};
#[doc(inline)]
pub use regressor::{
    BaseRegressor, BaseSet, BaseVector, FULL_NAMES, FULL_PARAMETERS, FullRegressor, MAX_BASE,
};
pub use robust::{AdaptiveComputedTorque, ComputedTorqueIntegral};
pub use sensor::{Encoder, TrackingObserver};
pub use supervisor::{Fault, Supervisor, SupervisorConfig, SupervisorMode, SupervisorStatus};
#[doc(inline)]
pub use tick::{Rates, Tick, TickOutput, TickStatus};
pub use trajectory::{
    Circle, JointPath, JointPoint, JointTrajectory, PATH_MARGIN, PATH_STEP, PointToPoint,
    TaskPoint, TaskTrajectory,
};
pub use util::{
    MAX_CHECK_STEPS, check_param, finite_value, fraction, nonnegative, open_fraction, positive,
    try_wrap_angle, unit_interval, wrap_angle, wrap_limit,
};

/// The nalgebra this crate is built on, re-exported so users match its version.
pub use nalgebra;

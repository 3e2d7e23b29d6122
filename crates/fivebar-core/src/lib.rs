//! Kinematics, closed-chain dynamics and real-time control of the planar 2-DOF 5-bar
//! parallel manipulator, after "Dynamics and Control of 2 DOF 5-bar Parallel Manipulator
//! with Closed Chain": the Jacobian by the orthogonality of position and velocity vectors,
//! the matrix W of the passive joints with respect to the active ones, inverse dynamics
//! through two virtual serial arms, and the computed-torque law built on W.
//!
//! `#![no_std]`, no heap, generic over `f32` and `f64`; frames, angles and modes follow the
//! project's conventions (origin midway between the motors A = (d/2, 0) and C = (-d/2, 0),
//! θ1 and θ3 absolute, θ2 and θ4 relative, joint order `[θ1, θ3, θ2, θ4]`).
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

mod control;
mod differential;
mod dynamics;
mod error;
mod excitation;
mod force;
mod homing;
mod impedance;
mod kinematics;
mod maths;
mod params;
mod regressor;
mod robust;
mod sensor;
mod tick;
mod trajectory;
mod util;

pub use control::{ComputedTorque, ControlOutput, Controller, JointState, Pd};
pub use dynamics::{ReducedModel, SerialDynamics};
pub use error::{Error, PathCause, SingularityKind};
pub use excitation::{ExcitationCheck, FourierSeries, FourierTrajectory, MAX_HARMONICS};
pub use homing::{Homing, HomingConfig, HomingOutput, HomingPhase};
pub use impedance::{Compensation, Impedance, TaskController};
pub use kinematics::{Assembly, Configuration, Sign, Singularity, WorkingMode};
pub use params::{Chain, FiveBar, Link, Params};
pub use regressor::{
    BaseRegressor, BaseSet, BaseVector, FULL_NAMES, FULL_PARAMETERS, FullRegressor, MAX_BASE,
};
pub use robust::{AdaptiveComputedTorque, ComputedTorqueIntegral};
pub use sensor::{Encoder, TrackingObserver};
pub use tick::{Rates, Tick, TickOutput, TickStatus};
pub use trajectory::{
    Circle, JointPath, JointPoint, JointTrajectory, PointToPoint, TaskPoint, TaskTrajectory,
};
pub use util::wrap_angle;

/// The nalgebra this crate is built on, re-exported so users match its version.
pub use nalgebra;

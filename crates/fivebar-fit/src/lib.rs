//! The 5-bar's model from a rig's own data, with std: dynamic identification of the base
//! parameters from logged runs, calibration of the geometry and encoder zeros from outside
//! measurements, and the design of exciting trajectories. The no_std pieces these build on
//! (the regressor, the trajectories, homing) live in `fivebar-core`.
#![warn(missing_docs)]

pub mod excitation;
pub use excitation::{
    ExcitationError, ExcitationOptions, condition_number, design_excitation, workspace_centre,
};

/// The core this crate is built on, re-exported so users match its version.
pub use fivebar_core;

//! The 5-bar's model from a rig's own data, with std: dynamic identification of the base
//! parameters from logged runs, calibration of the geometry and encoder zeros from outside
//! measurements, and the design of exciting trajectories. The no_std pieces these build on
//! (the regressor, the trajectories, homing) live in `fivebar-core`.
#![warn(missing_docs)]

pub mod identify;
pub use identify::{
    Identification, IdentifyError, IdentifyOptions, identify, identify_states, identify_with,
};
pub mod excitation;
pub use excitation::{
    EXCITATION_DURATION, ExcitationError, ExcitationOptions, condition_number, design_excitation,
    workspace_centre,
};

/// The core this crate is built on, re-exported so users match its version.
pub use fivebar_core;

pub mod calibrate;
pub use calibrate::{
    CalibrateOptions, Calibration, CalibrationError, FitSet, Frame, PosePlan, Quantity, calibrate,
    calibrate_with, plan_poses,
};

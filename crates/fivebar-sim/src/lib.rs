#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

mod error;
mod force;
mod identify;
pub mod log;
pub mod mismatch;
mod plant;
pub mod record;
mod runner;
mod scenario;

pub use error::SimError;
pub use force::ForceField;
pub use identify::{identify_log, identify_series};
pub use plant::{HardStops, Plant, PlantConfig, PlantState};
pub use record::{Sample, Series};
pub use runner::{DIVERGED_GAP, Progress, RunResult, Summary, run, run_with, summarize};
pub use scenario::{
    ControllerSpec, CtGains, CtLaw, FaultKind, FaultSpec, ImpedanceGains, MAX_FAULTS, PdGains,
    Scenario, ScoreWindow, TrajectorySpec, VelocityEstimate,
};

/// The core this crate is built on, re-exported so users match its version.
pub use fivebar_core;
/// The fitting crate (identification, calibration) this crate feeds.
pub use fivebar_fit;

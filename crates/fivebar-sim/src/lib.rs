#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

mod error;
mod force;
pub mod log;
mod plant;
mod runner;
mod scenario;

pub use error::SimError;
pub use force::ForceField;
pub use plant::{Plant, PlantConfig, PlantState};
pub use runner::{DIVERGED_GAP, Progress, RunResult, Series, Summary, run, run_with, summarize};
pub use scenario::{ControllerSpec, Scenario, ScoreWindow, TrajectorySpec, VelocityEstimate};

/// The core this crate is built on, re-exported so users match its version.
pub use fivebar_core;

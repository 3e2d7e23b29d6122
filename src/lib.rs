//! `fivebar`: the workspace's umbrella package. It re-exports the core and the simulator,
//! and holds the Lagrange-multiplier baseline the benchmarks compare the W route against.

pub use fivebar_core as core;
pub use fivebar_sim as sim;

pub mod multiplier;

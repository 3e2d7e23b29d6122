//! The one criterion harness of the workspace: the control steps first (what a firmware
//! loop pays per tick), then kinematics, dynamics (the W route and the Lagrange-multiplier
//! baseline), the trajectory point, the simulator, and what its log costs.
//!
//! Every benchmark walks a fixed seeded set of configurations of the default rig, one input
//! per iteration, so that the figures are per call yet not those of one lucky point. Setup
//! happens before the timer starts; inputs and results pass through `black_box`.

use criterion::{criterion_group, criterion_main};

mod control;
mod dynamics;
mod inputs;
mod kinematics;
mod log;
mod simulation;

criterion_group!(
    benches,
    control::bench,
    inputs::bench,
    kinematics::bench,
    dynamics::bench,
    simulation::bench,
    log::bench
);
criterion_main!(benches);

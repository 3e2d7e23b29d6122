//! MCAP logs of runs: writing as the run goes, and reading back (also a log cut short).
//!
//! Every message is JSON with a JSON Schema; log time and publish time are the simulated
//! time in ns. Channels (format 2):
//!
//! | topic | schema | rate | content |
//! |---|---|---|---|
//! | `/record` | `fivebar.Record` | every control tick | the run record, one field per column of [`crate::record::COLUMNS`], plus `timestamp` |
//! | `/scene` | `foxglove.SceneUpdate` | [`crate::Scenario::scene_rate`] | the linkage, joints, desired and actual P, and the path |
//!
//! A metadata record `fivebar.run` holds the scenario (rig, plant errors, gains, rates), the
//! crate version and `log_format`. Chunks are zstd compressed and closed every simulated
//! second, so a run killed part way leaves every earlier second readable. Logs of format 1
//! (three channels `/joint_state`, `/end_effector`, `/controller_status`) still read.

mod metadata;
mod reader;
mod scene;
mod schema;
mod writer;

pub use metadata::{params_json, scenario_json};
pub use reader::{LogContents, read_log};
pub use schema::record_schema;
pub use writer::RunLog;

/// Topic of the run record channel.
pub const RECORD: &str = "/record";
/// Topic of the scene (linkage drawing) channel.
pub const SCENE: &str = "/scene";
/// All topics, in the order they are registered.
pub const TOPICS: [&str; 2] = [RECORD, SCENE];
/// Name of the run's metadata record.
pub const METADATA_NAME: &str = "fivebar.run";
/// The log format this crate writes (metadata entry `log_format`).
pub const LOG_FORMAT: u32 = 2;

fn nanos(t: f64) -> u64 {
    (t * 1e9).round().max(0.0) as u64
}

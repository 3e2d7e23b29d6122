//! MCAP logs of runs: writing as the run goes, and reading back (also a log cut short).
//!
//! Log time and publish time are the simulated time in ns. Channels (format 6):
//!
//! | topic | encoding | schema | rate | content |
//! |---|---|---|---|---|
//! | `/record` | protobuf | `fivebar.Record` ([`record_descriptor`]) | every control tick | the run record, one field per column of [`crate::record::COLUMNS`] but the time, which the log time carries |
//! | `/scene` | JSON | `foxglove.SceneUpdate` (Foxglove's JSON Schema) | [`crate::Scenario::scene_rate`] | the linkage, joints, desired and actual P, and the path, to the micrometre |
//!
//! **Why protobuf for the record.** It is the channel that costs: every control tick, some
//! 26 varying numbers. As JSON each number is 10-20 characters that compress poorly (125 kB
//! per simulated second with the scene); as protobuf the schema travels in the file as a
//! `FileDescriptorSet` generated from the column table (with each column's unit and meaning
//! as its comment), and Foxglove, the official `mcap` readers (with `mcap-protobuf-support`
//! in Python) and any protobuf library decode it. The encoder readings are stored as the
//! encoder's whole counts (`theta1_meas_count`: exact, and 2-4 bytes where a double takes
//! 8); every other value as a double rounded to its column's resolution, a power of two far
//! finer than the rig resolves (`Stored::Rounded`: 2^-20 rad for angles, 2^-18 N m for
//! torques, 2^-24 m for P; [`crate::record::Stored`]); flags as bools; zeros are left out,
//! as proto3 does. The rounding leaves each double's low bytes zero, which zstd finds: a
//! simulated second's record takes about 30 % less than as float32 (format 5), and everything
//! in it stays a plain number in physical units, plotted as it is in Foxglove. The time is
//! no field: the message's log time is the tick's time to the nanosecond, and the reader
//! gives back the runner's exact value from it (`Stored::LogTime`); messages carry no
//! sequence numbers (0, as MCAP allows), which would cost zstd a changing counter in every
//! message. [`as_logged`] says what a sample reads back as. The scene stays JSON against
//! Foxglove's own schema (its descriptions left out of the copy in the file): it is a few
//! messages a second.
//!
//! A metadata record `fivebar.run` holds the scenario (rig, plant errors, gains, rates), the
//! crate version and `log_format`. Chunks are zstd compressed, CRC-checked on reading, and
//! closed every simulated second, so a run killed part way leaves every earlier second
//! readable. All the encoding runs on a writer thread of its own ([`RunLog`]): the control
//! loop only hands its samples over. Logs of format 3 (the time in the record), format 2
//! (the record as JSON) and format 1 (three channels `/joint_state`, `/end_effector`,
//! `/controller_status`) still read, and so do those of format 4 (the readings as doubles)
//! and format 5 (the values as floats).

mod metadata;
mod proto;
mod reader;
mod scene;
mod schema;
mod writer;

pub use metadata::{params_json, scenario_json};
pub use proto::as_logged;
pub use reader::{LogContents, read_log};
pub use schema::{RECORD_SCHEMA_NAME, count_field_name, record_descriptor};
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
pub const LOG_FORMAT: u32 = 6;

fn nanos(t: f64) -> u64 {
    (t * 1e9).round().max(0.0) as u64
}

/// The time of a record message logged at `log_time` (ns), the control period being
/// `period`: the tick's own time `k * period` (exactly what the runner's tick `k` was) when
/// the log time is that time's, else the log time ([`crate::record::Stored::LogTime`]).
fn tick_time(log_time: u64, period: Option<f64>) -> f64 {
    let k = |dt: f64| (log_time as f64 / 1e9 / dt).round();
    match period.map(|dt| k(dt) * dt) {
        Some(t) if nanos(t) == log_time => t,
        _ => log_time as f64 / 1e9,
    }
}

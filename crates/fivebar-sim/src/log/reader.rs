//! Reading a log back, whole or cut short, in this format or the one before it.

use std::collections::BTreeMap;

use serde_json::Value;

use mcap::McapError;
use mcap::sans_io::{LinearReaderOptions, MessageReadEvent, MessageReader};
use prost::Message;

use super::proto::Record;
use super::{LOG_FORMAT, METADATA_NAME, RECORD, tick_time};
use crate::SimError;
use crate::record::{COLUMNS, FieldMut, Sample, Series, Stored};

/// What [`read_log`] found in a log.
#[derive(Debug, Clone, PartialEq)]
pub struct LogContents {
    /// The series rebuilt from the record channel (format 1: from its three data channels,
    /// as many ticks as all three hold).
    pub series: Series,
    /// Messages per topic.
    pub message_counts: BTreeMap<String, usize>,
    /// The `fivebar.run` metadata record, if it was reached.
    pub metadata: BTreeMap<String, String>,
    /// Whether the file ended with its summary and footer (false for a run cut short).
    pub complete: bool,
    /// The log's format: [`LOG_FORMAT`]; 3 for logs whose record held the time, 2 for logs
    /// whose record was JSON, 1 for logs written before the record channel.
    pub format: u32,
}

/// The longest record (a chunk, compressed or not) the reader accepts: chunks are closed
/// every simulated second (about 60 kB) and never exceed the writer's 4 MB backstop.
const RECORD_LIMIT: usize = 64 << 20;

/// Whether a read error is the file simply ending (a run killed part way), rather than
/// damage with more of the file after it.
/// (A record that would run past the end is what a killed writer leaves: mcap writes a
/// chunk's length as u64::MAX until it closes the chunk.)
fn torn(e: &McapError) -> bool {
    match e {
        McapError::UnexpectedEof
        | McapError::UnexpectedEoc
        | McapError::BadChunkLength { .. }
        | McapError::RecordTooLarge { .. } => true,
        McapError::Parse(p) => p.is_eof(),
        McapError::Io(io) => io.kind() == std::io::ErrorKind::UnexpectedEof,
        _ => false,
    }
}

fn bad(message: String) -> SimError {
    SimError::LogFormat { message }
}

/// Reads a log written by [`crate::run`], whole or cut short: messages of every complete
/// chunk are returned, and a torn end is not an error (`complete` tells). Chunk CRCs are
/// checked.
///
/// Errors: [`SimError::LogFormat`] for bytes that are not MCAP, messages that are not this
/// crate's, or a log of a format newer than this crate reads (it says which);
/// [`SimError::LogCorrupt`] for damage before the end (a chunk failing its CRC, or one that
/// does not decompress or parse).
pub fn read_log(bytes: &[u8]) -> Result<LogContents, SimError> {
    if !bytes.starts_with(mcap::MAGIC) {
        return Err(bad("not an MCAP file (no magic at the start)".into()));
    }
    let opts = mcap::read::Options::IgnoreEndMagic.into();
    // A file with its summary and footer has no torn end: an error in it is damage.
    let finished = mcap::Summary::read(bytes).ok().flatten().is_some();
    let mut metadata = BTreeMap::new();
    let mut complete = true;
    for r in
        mcap::read::LinearReader::new_with_options(bytes, opts).map_err(|e| bad(e.to_string()))?
    {
        match r {
            Ok(mcap::records::Record::Metadata(md)) if md.name == METADATA_NAME => {
                metadata = md.metadata;
            }
            Ok(_) => {}
            Err(e) if torn(&e) && !finished => {
                complete = false;
                break;
            }
            Err(source) => {
                return Err(SimError::LogCorrupt {
                    ticks_read: 0,
                    source,
                });
            }
        }
    }
    let format = match metadata.get("log_format") {
        None => 1,
        Some(v) => v
            .parse::<u32>()
            .map_err(|_| bad(format!("log_format {v:?} is not a number")))?,
    };
    if format > LOG_FORMAT {
        return Err(bad(format!(
            "log format {format} is newer than this reader's {LOG_FORMAT}: \
             read it with a newer fivebar-sim"
        )));
    }
    // Each chunk's CRC is checked before any of its messages is let out (so damage reads as
    // damage, not as a message that does not decode, and a message can be decoded as soon
    // as it is out), and no record may claim more than
    // `RECORD_LIMIT` bytes (so a damaged length cannot make the reader allocate it).
    let options = LinearReaderOptions::default()
        .with_skip_end_magic(true)
        .with_prevalidate_chunk_crcs(true)
        .with_record_length_limit(RECORD_LIMIT);
    // The control period, as `Scenario::control_period` makes it from the rate.
    let period = metadata
        .get("control_rate")
        .and_then(|r| r.parse::<f64>().ok())
        .filter(|r| *r > 0.0)
        .map(|r| 1.0 / r);
    // The encoder whose counts the record holds (format 5 on).
    let encoder = metadata
        .get("encoder_counts")
        .and_then(|n| n.parse::<u32>().ok())
        .and_then(|n| fivebar_core::Encoder::new(n).ok());
    let mut reader = MessageReader::new_with_options(options);
    let mut rest = bytes;
    let mut series = Series::default();
    let mut legacy = legacy::Rows::default();
    let mut counts = BTreeMap::new();
    while let Some(event) = reader.next_event() {
        match event {
            Ok(MessageReadEvent::ReadRequest(n)) => {
                let (now, later) = rest.split_at(n.min(rest.len()));
                reader.insert(now.len()).copy_from_slice(now);
                reader.notify_read(now.len());
                rest = later;
            }
            Ok(MessageReadEvent::Message(m)) => {
                let topic = m.channel.topic.as_str();
                *counts.entry(topic.to_string()).or_insert(0) += 1;
                if topic == RECORD {
                    let what = |e: &dyn std::fmt::Display| {
                        bad(format!("{RECORD} message {}: {e}", series.len()))
                    };
                    let mut s: Sample = if format >= 3 {
                        let mut r = Record {
                            encoder,
                            ..Record::default()
                        };
                        r.merge(&m.data[..]).map_err(|e| what(&e))?;
                        if r.uncounted {
                            return Err(what(
                                &"an encoder count, and no encoder_counts in the metadata",
                            ));
                        }
                        r.sample
                    } else {
                        serde_json::from_slice(&m.data).map_err(|e| what(&e))?
                    };
                    if format >= 4 {
                        let t = tick_time(m.log_time, period);
                        for (c, f) in COLUMNS.iter().zip(s.fields_mut()) {
                            if let (Stored::LogTime, FieldMut::F64(x)) = (c.stored, f) {
                                *x = t;
                            }
                        }
                    }
                    series.push(&s);
                } else if format == 1 {
                    legacy.take(topic, &m.data)?;
                }
            }
            Err(e) if torn(&e) && !finished => {
                complete = false;
                break;
            }
            Err(source) => {
                // Format 1 rebuilds its series at the end: count its ticks instead.
                let ticks_read = if format == 1 {
                    counts.get("/joint_state").copied().unwrap_or(0)
                } else {
                    series.len()
                };
                return Err(SimError::LogCorrupt { ticks_read, source });
            }
        }
    }
    if format == 1 {
        series = legacy.series()?;
    }
    complete &= finished;
    Ok(LogContents {
        series,
        message_counts: counts,
        metadata,
        complete,
        format,
    })
}

/// Format 1: the record split over three channels of nested JSON. Kept only to read old
/// logs; new logs carry the record as one flat message.
mod legacy {
    use super::{Sample, Series, SimError, Value, bad};

    #[derive(Default)]
    pub(super) struct Rows {
        joint: Vec<Value>,
        ee: Vec<Value>,
        status: Vec<Value>,
    }

    fn f(v: &Value, key: &str) -> Result<f64, SimError> {
        v.get(key)
            .and_then(Value::as_f64)
            .ok_or_else(|| bad(format!("field {key} missing or not a number")))
    }

    fn arr<const N: usize>(v: &Value, key: &str) -> Result<[f64; N], SimError> {
        let a = v
            .get(key)
            .and_then(Value::as_array)
            .ok_or_else(|| bad(format!("field {key} missing")))?;
        if a.len() != N {
            return Err(bad(format!("field {key} has {} entries, not {N}", a.len())));
        }
        let mut out = [0.0; N];
        for (o, x) in out.iter_mut().zip(a) {
            *o = x
                .as_f64()
                .ok_or_else(|| bad(format!("field {key} holds a non-number")))?;
        }
        Ok(out)
    }

    fn flags<const N: usize>(v: &Value, key: &str) -> Result<[bool; N], SimError> {
        let a = v
            .get(key)
            .and_then(Value::as_array)
            .ok_or_else(|| bad(format!("field {key} missing")))?;
        let mut out = [false; N];
        for (i, o) in out.iter_mut().enumerate() {
            *o = a
                .get(i)
                .and_then(Value::as_bool)
                .ok_or_else(|| bad(format!("field {key}[{i}] missing or not a boolean")))?;
        }
        Ok(out)
    }

    impl Rows {
        pub(super) fn take(&mut self, topic: &str, data: &[u8]) -> Result<(), SimError> {
            let target = match topic {
                "/joint_state" => &mut self.joint,
                "/end_effector" => &mut self.ee,
                "/controller_status" => &mut self.status,
                _ => return Ok(()),
            };
            target.push(serde_json::from_slice(data).map_err(|e| bad(e.to_string()))?);
            Ok(())
        }

        pub(super) fn series(&self) -> Result<Series, SimError> {
            let mut series = Series::default();
            for ((j, e), s) in self.joint.iter().zip(&self.ee).zip(&self.status) {
                let missing = |k: &str| bad(format!("{k} missing"));
                let pd = e.get("desired").ok_or_else(|| missing("desired"))?;
                let p = e.get("actual").ok_or_else(|| missing("actual"))?;
                let [theta1, theta3, theta2, theta4] = arr(j, "theta")?;
                let [omega1, omega3] = arr(j, "omega")?;
                let [omega1_est, omega3_est] = arr(j, "omega_estimate")?;
                let [tau1_cmd, tau3_cmd] = arr(j, "torque_commanded")?;
                let [tau1, tau3] = arr(j, "torque_applied")?;
                let [saturated1, saturated3] = flags(s, "saturated")?;
                series.push(&Sample {
                    t: f(j, "t")?,
                    theta1,
                    theta3,
                    theta2,
                    theta4,
                    omega1,
                    omega3,
                    omega1_est,
                    omega3_est,
                    tau1_cmd,
                    tau3_cmd,
                    tau1,
                    tau3,
                    pd_x: f(pd, "x")?,
                    pd_y: f(pd, "y")?,
                    p_x: f(p, "x")?,
                    p_y: f(p, "y")?,
                    error: f(e, "error")?,
                    degraded: s
                        .get("degraded")
                        .and_then(Value::as_bool)
                        .ok_or_else(|| missing("degraded"))?,
                    saturated1,
                    saturated3,
                    gap: f(s, "loop_gap")?,
                    // Format 1 did not log the readings; without an offset or quantization
                    // they are the angles (the best a format-1 log can give).
                    theta1_meas: theta1,
                    theta3_meas: theta3,
                    // Format 1 had no task-space forces.
                    ..Sample::default()
                });
            }
            Ok(series)
        }
    }
}

//! MCAP logs: what a run writes reads back with the `mcap` crate's own readers, message for
//! message equal to the runner's series as the log stores it, the record's protobuf
//! descriptor naming every column, every scene message valid against Foxglove's JSON Schema;
//! a log cut short still gives back every completed chunk, and a damaged one says so.

use std::collections::{BTreeMap, BTreeSet};
use std::path::PathBuf;

use fivebar_sim::log::{
    LOG_FORMAT, METADATA_NAME, RECORD, RECORD_SCHEMA_NAME, SCENE, TOPICS, as_logged, read_log,
};
use fivebar_sim::record::{COLUMNS, Column, Series, Stored, Values};
use fivebar_sim::{ControllerSpec, RunResult, Scenario, SimError, run};
use mcap::read::{MessageStream, Options};
use serde_json::Value;

/// A fresh path in the target's temporary directory.
fn temp(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("fivebar-sim-mcap");
    std::fs::create_dir_all(&dir).expect("temp dir");
    let p = dir.join(name);
    let _ = std::fs::remove_file(&p);
    p
}

/// 2.5 s of the paper's circle with computed torque, logged.
fn logged_run(name: &str) -> (PathBuf, RunResult, Vec<u8>) {
    let path = temp(name);
    let mut s = Scenario::paper(ControllerSpec::COMPUTED_TORQUE);
    s.duration = 2.5;
    let r = run(&s, Some(&path)).expect("run");
    let bytes = std::fs::read(&path).expect("log written");
    (path, r, bytes)
}

/// A minimal JSON Schema check covering what the schemas here use: type, properties,
/// required, items, minItems/maxItems, minimum/maximum, oneOf with const.
fn validate(schema: &Value, v: &Value, at: &str) -> Result<(), String> {
    if let Some(alts) = schema.get("oneOf").and_then(Value::as_array)
        && !alts.iter().any(|a| validate(a, v, at).is_ok())
    {
        return Err(format!("{at}: {v} matches none of oneOf"));
    }
    if let Some(c) = schema.get("const")
        && c != v
    {
        return Err(format!("{at}: {v} != const {c}"));
    }
    if let Some(t) = schema.get("type").and_then(Value::as_str) {
        let ok = match t {
            "object" => v.is_object(),
            "array" => v.is_array(),
            "number" => v.is_number(),
            "integer" => v.is_u64() || v.is_i64(),
            "boolean" => v.is_boolean(),
            "string" => v.is_string(),
            _ => true,
        };
        if !ok {
            return Err(format!("{at}: {v} is not {t}"));
        }
    }
    let number = |key: &str| schema.get(key).and_then(Value::as_f64);
    if let (Some(min), Some(x)) = (number("minimum"), v.as_f64())
        && x < min
    {
        return Err(format!("{at}: {x} < minimum {min}"));
    }
    if let (Some(max), Some(x)) = (number("maximum"), v.as_f64())
        && x > max
    {
        return Err(format!("{at}: {x} > maximum {max}"));
    }
    if let Some(obj) = v.as_object() {
        for r in schema
            .get("required")
            .and_then(Value::as_array)
            .into_iter()
            .flatten()
        {
            let key = r.as_str().unwrap_or_default();
            if !obj.contains_key(key) {
                return Err(format!("{at}: required field {key} missing"));
            }
        }
        if let Some(props) = schema.get("properties").and_then(Value::as_object) {
            for (k, sub) in props {
                if let Some(x) = obj.get(k) {
                    validate(sub, x, &format!("{at}.{k}"))?;
                }
            }
        }
    }
    if let Some(a) = v.as_array() {
        let n = a.len() as u64;
        if schema
            .get("minItems")
            .and_then(Value::as_u64)
            .is_some_and(|m| n < m)
            || schema
                .get("maxItems")
                .and_then(Value::as_u64)
                .is_some_and(|m| n > m)
        {
            return Err(format!("{at}: {n} items out of range"));
        }
        if let Some(items) = schema.get("items") {
            for (i, x) in a.iter().enumerate() {
                validate(items, x, &format!("{at}[{i}]"))?;
            }
        }
    }
    Ok(())
}

/// The record's schema, decoded as protobuf's own `FileDescriptorSet`: one message
/// `fivebar.Record` with one field per column, in order, numbered from 1, typed as the
/// column is stored, each with its unit in its comment.
fn check_descriptor(data: &[u8]) {
    use prost::Message;
    use prost_types::field_descriptor_proto::Type;
    let set = prost_types::FileDescriptorSet::decode(data).expect("a FileDescriptorSet");
    assert_eq!(set.file.len(), 1);
    let file = &set.file[0];
    assert_eq!(file.syntax(), "proto3");
    let full = format!("{}.{}", file.package(), file.message_type[0].name());
    assert_eq!(full, RECORD_SCHEMA_NAME);
    let message = &file.message_type[0];
    let fields = &message.field;
    // The time is no field (the log time carries it): its number and name are reserved. An
    // encoder reading has two fields: its count (number 1000 past its own), then its own.
    let expected: Vec<(String, i32, Type, &Column)> = COLUMNS
        .iter()
        .enumerate()
        .flat_map(|(i, c)| {
            let own = |ty| (c.name.to_string(), i as i32 + 1, ty, c);
            match c.stored {
                Stored::F64 => vec![own(Type::Double)],
                Stored::Rounded { .. } => vec![own(Type::Double)],
                Stored::Bool => vec![own(Type::Bool)],
                Stored::Counts => vec![
                    (
                        format!("{}_count", c.name),
                        i as i32 + 1001,
                        Type::Sint64,
                        c,
                    ),
                    own(Type::Double),
                ],
                Stored::LogTime => vec![],
            }
        })
        .collect();
    let counted = COLUMNS
        .iter()
        .filter(|c| c.stored == Stored::Counts)
        .count();
    assert_eq!(counted, 2);
    assert_eq!(fields.len(), COLUMNS.len() - 1 + counted);
    assert_eq!(fields.len(), expected.len());
    assert_eq!(message.reserved_name, ["t"]);
    assert_eq!(
        (
            message.reserved_range[0].start(),
            message.reserved_range[0].end()
        ),
        (1, 2)
    );
    let comments = &file.source_code_info.as_ref().expect("comments").location;
    for (k, (f, (name, number, ty, c))) in fields.iter().zip(&expected).enumerate() {
        assert_eq!(f.name(), name);
        assert_eq!(f.number(), *number, "{name}");
        assert_eq!(f.r#type(), *ty, "{name}");
        let comment = comments
            .iter()
            .find(|l| l.path == [4, 0, 2, k as i32])
            .map(|l| l.leading_comments());
        assert!(
            comment
                .is_some_and(|t| t.contains(c.unit) && t.contains(&c.doc[..10.min(c.doc.len())])),
            "{name}"
        );
    }
}

/// Channels, counts, order, schemas, metadata and values of a whole log, read with the
/// `mcap` crate's summary and message readers.
#[test]
fn log_reads_back_equal_to_the_series() {
    let (_, r, bytes) = logged_run("whole.mcap");
    let steps = r.series.len();
    assert_eq!(steps, 1001);

    let summary = mcap::Summary::read(&bytes)
        .expect("summary parses")
        .expect("finished log has a summary");
    let stats = summary.stats.as_ref().expect("statistics");
    // Every tick on the record channel; the scene every 13th tick (30 Hz of 400).
    let scenes = (steps - 1) / 13 + 1;
    assert_eq!(stats.message_count, (steps + scenes) as u64);
    let topics: BTreeSet<String> = summary.channels.values().map(|c| c.topic.clone()).collect();
    assert_eq!(topics, TOPICS.iter().map(|t| t.to_string()).collect());
    for c in summary.channels.values() {
        let schema = c.schema.as_ref().expect("every channel has a schema");
        if c.topic == SCENE {
            assert_eq!(
                (c.message_encoding.as_str(), schema.encoding.as_str()),
                ("json", "jsonschema")
            );
            let parsed: Value = serde_json::from_slice(&schema.data).expect("schema is JSON");
            assert_eq!(
                parsed["title"],
                Value::String(schema.name.clone()),
                "name = title"
            );
        } else {
            assert_eq!(
                (c.message_encoding.as_str(), schema.encoding.as_str()),
                ("protobuf", "protobuf")
            );
            assert_eq!(schema.name, RECORD_SCHEMA_NAME);
            check_descriptor(&schema.data);
        }
        let expected = if c.topic == SCENE { scenes } else { steps };
        assert_eq!(
            stats.channel_message_counts[&c.id], expected as u64,
            "{}",
            c.topic
        );
    }
    assert_eq!(
        summary
            .channels
            .values()
            .find(|c| c.topic == SCENE)
            .and_then(|c| c.schema.as_ref())
            .map(|s| s.name.as_str()),
        Some("foxglove.SceneUpdate")
    );
    // Chunked and compressed: a first chunk with the schemas and channels only, then one
    // closed every simulated second (ticks 0..399, 400..799, 800..1000).
    assert_eq!(summary.chunk_indexes.len(), 4);
    let spans: Vec<(u64, u64)> = summary.chunk_indexes[1..]
        .iter()
        .map(|c| (c.message_start_time, c.message_end_time))
        .collect();
    assert_eq!(
        spans,
        [
            (0, 997_500_000),
            (1_000_000_000, 1_997_500_000),
            (2_000_000_000, 2_500_000_000)
        ]
    );
    assert!(
        summary
            .chunk_indexes
            .iter()
            .all(|c| c.compression == "zstd")
    );
    assert!(
        summary
            .chunk_indexes
            .iter()
            .all(|c| c.compressed_size < c.uncompressed_size / 2)
    );
    assert_eq!(summary.metadata_indexes.len(), 1);

    // Every message in log-time order, valid against its schema, its log time that of its
    // tick's simulated time.
    let mut schemas: BTreeMap<String, Value> = BTreeMap::new();
    let mut per_topic: BTreeMap<String, Vec<Value>> = BTreeMap::new();
    let mut last = 0u64;
    for m in MessageStream::new(&bytes).expect("stream") {
        let m = m.expect("message");
        assert!(m.log_time >= last, "log time goes back");
        last = m.log_time;
        assert_eq!(m.publish_time, m.log_time);
        let v = if m.channel.topic == SCENE {
            let schema = schemas.entry(m.channel.topic.clone()).or_insert_with(|| {
                serde_json::from_slice(&m.channel.schema.as_ref().expect("schema").data)
                    .expect("JSON")
            });
            let v: Value = serde_json::from_slice(&m.data).expect("message is JSON");
            validate(schema, &v, &m.channel.topic).unwrap_or_else(|e| panic!("{e}"));
            v
        } else {
            Value::Null
        };
        let k = per_topic.get(&m.channel.topic).map_or(0, Vec::len);
        let tick = if m.channel.topic == SCENE { 13 * k } else { k };
        assert_eq!(m.log_time, (r.series.t[tick] * 1e9).round() as u64);
        // No sequence numbers: the log time says which tick a message is.
        assert_eq!(m.sequence, 0);
        per_topic
            .entry(m.channel.topic.clone())
            .or_default()
            .push(v);
    }
    assert_eq!(per_topic[RECORD].len(), steps);
    assert_eq!(per_topic[SCENE].len(), scenes);
    // Every record message holds each column's value at its tick as the log stores it: the
    // time exactly, values rounded to their columns' steps (checked here against the step).
    let back = read_log(&bytes).expect("reads");
    for (column, values) in r.series.clone().into_columns() {
        let read = back.series.clone().into_columns();
        let (_, got) = read
            .iter()
            .find(|(c, _)| c.name == column.name)
            .expect("column");
        match (&values, got, column.stored) {
            (Values::F64(x), Values::F64(y), Stored::F64 | Stored::LogTime | Stored::Counts) => {
                assert_eq!(x, y, "{}", column.name)
            }
            (Values::F64(x), Values::F64(y), Stored::Rounded { exp2 }) => {
                // The nearest multiple of the column's step, built here from the exponent.
                let q = f64::from(exp2).exp2();
                for (k, (a, b)) in x.iter().zip(y).enumerate() {
                    assert!(
                        (a - b).abs() <= 0.5 * q,
                        "{} at {k}: {a} vs {b}",
                        column.name
                    );
                    assert_eq!((b / q).fract(), 0.0, "{} at {k}: {b}", column.name);
                }
            }
            (Values::Bool(x), Values::Bool(y), Stored::Bool) => assert_eq!(x, y, "{}", column.name),
            _ => panic!("{}: kind and storage disagree", column.name),
        }
    }
    let mut expected = Series::default();
    for k in 0..steps {
        expected.push(&as_logged(&r.series.get(k).expect("tick")));
    }
    assert_eq!(back.series, expected);
    assert!(back.series.t == r.series.t);
    // The scene draws the linkage at 30 Hz and the path at the first scene of each chunk
    // (ticks 0, 403, 806: the first multiples of 13 past each second).
    let scene = &per_topic[SCENE];
    let drawn = |k: usize| scene[k]["entities"].as_array().map(Vec::len);
    assert_eq!(drawn(0), Some(2));
    assert_eq!(drawn(1), Some(1));
    assert_eq!(drawn(31), Some(2));
    assert_eq!(drawn(32), Some(1));
    assert_eq!(drawn(62), Some(2));
    // Scene k draws tick 13 k: its actual P (the fifth sphere) is the record's P to the
    // drawing's micrometre, each coordinate a whole number of micrometres.
    for (k, msg) in scene.iter().enumerate() {
        let at = &msg["entities"][0]["spheres"][4]["pose"]["position"];
        for (axis, logged) in [("x", &r.series.p_x), ("y", &r.series.p_y)] {
            let v = at[axis].as_f64().expect("coordinate");
            let exact = logged[13 * k];
            assert!(
                (v - exact).abs() <= 0.5e-6 + 1e-15,
                "scene {k} {axis}: {v} vs {exact}"
            );
            let um = v * 1e6;
            assert!((um - um.round()).abs() < 1e-6, "scene {k} {axis}: {v}");
        }
    }

    // The metadata.
    assert!(back.complete);
    let md = &back.metadata;
    for key in [
        "crate_version",
        "scenario",
        "plant",
        "model",
        "controller",
        "control_rate",
        "physics_rate",
    ] {
        assert!(md.contains_key(key), "metadata lacks {key}");
    }
    assert_eq!(md["crate_version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(md["log_format"], LOG_FORMAT.to_string());
    assert_eq!(back.format, LOG_FORMAT);
    let scenario: Value = serde_json::from_str(&md["scenario"]).expect("scenario JSON");
    assert_eq!(scenario["controller"]["kind"], "computed_torque");
    assert_eq!(scenario["control_rate"], 400.0);
    let _ = METADATA_NAME;
}

/// A log cut off part way (no summary, no footer, a torn last chunk) still gives back
/// every tick of its completed chunks, equal to the run's series (and possibly some of the
/// torn chunk's, which zstd streams out).
#[test]
fn log_cut_short_reads_back_its_complete_chunks() {
    let (_, r, bytes) = logged_run("cut.mcap");
    let summary = mcap::Summary::read(&bytes)
        .expect("parses")
        .expect("summary");
    // chunks[0] holds the schemas and channels, chunks[1..] one simulated second each.
    let chunks = &summary.chunk_indexes;
    for (seconds, cut) in [
        // Half way through the second second's chunk: the first second survives.
        (1, chunks[2].chunk_start_offset + chunks[2].chunk_length / 2),
        // Just after the second one: two seconds survive.
        (2, chunks[2].chunk_start_offset + chunks[2].chunk_length + 3),
    ] {
        let torn = &bytes[..cut as usize];
        assert!(!matches!(mcap::Summary::read(torn), Ok(Some(_))));
        let n = MessageStream::new_with_options(torn, Options::IgnoreEndMagic.into())
            .expect("stream")
            .take_while(Result::is_ok)
            .count();
        assert!(
            n >= 400 * seconds,
            "{n} messages, {seconds} s of complete chunks"
        );
        let back = read_log(torn).expect("a torn log still reads");
        assert!(!back.complete);
        let k = back.series.len();
        assert!(
            (400 * seconds..400 * (seconds + 1)).contains(&k),
            "{k} ticks"
        );
        assert!(back.message_counts[SCENE] >= 30 * seconds);
        assert!(
            back.metadata.contains_key("scenario"),
            "metadata precedes the chunks"
        );
        for i in 0..k {
            let want = as_logged(&r.series.get(i).expect("tick"));
            assert_eq!(back.series.get(i), Some(want), "tick {i}");
        }
    }
}

/// Cut anywhere, a log reads as a shorter run, never as a corrupt one: every prefix from
/// the end of the first chunk on, in steps of 997 bytes.
#[test]
fn every_cut_is_a_torn_end_not_corruption() {
    let (_, _, bytes) = logged_run("cuts.mcap");
    let mut last = 0;
    for cut in (2000..bytes.len()).step_by(997) {
        match read_log(&bytes[..cut]) {
            Ok(back) => {
                assert!(!back.complete, "cut at {cut}");
                assert!(
                    back.series.len() >= last,
                    "cut at {cut}: fewer ticks than a shorter cut"
                );
                last = back.series.len();
            }
            Err(e) => panic!("cut at {cut} of {}: {e}", bytes.len()),
        }
    }
    assert!(last >= 800);
}

/// A flipped byte inside any chunk but the last is damage with more after it:
/// `SimError::LogCorrupt`, naming how far the reading got, never a shorter run. (The
/// official readers find the same with their CRC check: `test_log_interop.py`.)
#[test]
fn a_flipped_byte_in_a_middle_chunk_is_corruption() {
    let (_, _, bytes) = logged_run("flip.mcap");
    let summary = mcap::Summary::read(&bytes)
        .expect("parses")
        .expect("summary");
    let chunks = &summary.chunk_indexes;
    assert_eq!(chunks.len(), 4);
    for (k, chunk) in chunks.iter().enumerate().skip(1) {
        // A byte in the compressed records, past the chunk's header.
        let at = (chunk.chunk_start_offset + chunk.chunk_length / 2) as usize;
        let mut bad = bytes.clone();
        bad[at] ^= 0x5A;
        match read_log(&bad) {
            Err(e @ SimError::LogCorrupt { .. }) => {
                let SimError::LogCorrupt { ticks_read, .. } = e else {
                    unreachable!()
                };
                // Everything before the damaged chunk was read, and at most that chunk.
                assert!(
                    (400 * (k - 1)..=400 * k).contains(&ticks_read),
                    "chunk {k}: {ticks_read}"
                );
                assert!(e.to_string().contains("corrupt"), "{e}");
                assert!(std::error::Error::source(&e).is_some());
            }
            other => panic!("chunk {k}: expected LogCorrupt, got {other:?}"),
        }
        // The same damage in a log that is also cut short (no summary, a torn last chunk):
        // still damage, since a complete chunk failed its CRC.
        let last = chunks.last().expect("chunks");
        let cut = (last.chunk_start_offset + last.chunk_length / 2) as usize;
        if at < last.chunk_start_offset as usize {
            match read_log(&bad[..cut]) {
                Err(SimError::LogCorrupt { ticks_read, .. }) => {
                    assert_eq!(ticks_read, 400 * (k - 1), "cut, chunk {k}");
                }
                other => panic!("cut, chunk {k}: expected LogCorrupt, got {other:?}"),
            }
        }
    }
}

const CHILD: &str = "FIVEBAR_SIM_KILLED_RUN";

/// Not a test on its own: the child process of `killed_run_leaves_its_complete_chunks`,
/// which dies by `abort` (no destructors, no `finish`, as SIGKILL) at tick 1000.
#[test]
fn killed_run_child() {
    let Ok(path) = std::env::var(CHILD) else {
        return;
    };
    let mut s = Scenario::paper(ControllerSpec::COMPUTED_TORQUE);
    s.duration = 2.5;
    let _ = fivebar_sim::run_with(&s, Some(std::path::Path::new(&path)), &mut |p| {
        if p.step == 1000 {
            std::process::abort();
        }
        std::ops::ControlFlow::Continue(())
    });
}

/// A run killed part way leaves a log whose flushed seconds read back: the child process
/// aborts after 1000 ticks (2.5 s); the chunks of the first two seconds are on disk.
#[test]
fn killed_run_leaves_its_complete_chunks() {
    let path = temp("killed.mcap");
    let status = std::process::Command::new(std::env::current_exe().expect("test binary"))
        .args([
            "killed_run_child",
            "--exact",
            "--nocapture",
            "--test-threads=1",
        ])
        .env(CHILD, &path)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .status()
        .expect("child runs");
    assert!(!status.success(), "the child should have died");
    let bytes = std::fs::read(&path).expect("the log exists");
    assert!(
        !matches!(mcap::Summary::read(&bytes), Ok(Some(_))),
        "no summary"
    );
    // The chunks on disk, counted record by record: the one with the schemas, then one per
    // flushed second.
    let complete_chunks =
        mcap::read::LinearReader::new_with_options(&bytes, Options::IgnoreEndMagic.into())
            .expect("reader")
            .take_while(Result::is_ok)
            .filter(|r| matches!(r, Ok(mcap::records::Record::Chunk { .. })))
            .count();
    assert_eq!(complete_chunks, 3, "schemas + two flushed seconds");
    let back = read_log(&bytes).expect("a killed run's log reads");
    assert!(!back.complete);
    assert_eq!(
        back.series.len(),
        400 * (complete_chunks - 1),
        "every tick of those chunks"
    );
    let mut s = Scenario::paper(ControllerSpec::COMPUTED_TORQUE);
    s.duration = 2.5;
    let whole = run(&s, None).expect("run");
    for i in 0..back.series.len() {
        assert_eq!(
            back.series.get(i),
            whole.series.get(i).map(|x| as_logged(&x))
        );
    }
}

/// The time travels as the log time (ns): a loop of its own whose ticks are not at
/// `k / control_rate` gets each time back to the nanosecond, while the runner's ticks come
/// back exactly (`log_reads_back_equal_to_the_series`).
#[test]
fn irregular_ticks_read_back_to_the_nanosecond() {
    let path = temp("irregular.mcap");
    let s = Scenario::paper(ControllerSpec::PD);
    let mut log = fivebar_sim::log::RunLog::create(&path, &s).expect("log");
    // Jittered ticks: 0.1 ms late, plus a fraction of a nanosecond that the log drops.
    let times: Vec<f64> = (0..1000)
        .map(|k| k as f64 / s.control_rate + 1e-4 + 0.3e-9 * f64::from(k % 2))
        .collect();
    for &t in &times {
        let x = fivebar_sim::record::Sample {
            t,
            theta1: 1.0,
            ..Default::default()
        };
        log.write(&x).expect("write");
    }
    log.finish().expect("finish");
    let back = read_log(&std::fs::read(&path).expect("log")).expect("reads");
    assert_eq!(back.series.len(), times.len());
    for (got, t) in back.series.t.iter().zip(&times) {
        let ns = (t * 1e9).round();
        assert_eq!(*got, ns / 1e9, "{t}");
        assert!((got - t).abs() <= 0.5e-9 + 1e-15, "{got} vs {t}");
    }
    assert!(back.series.theta1.iter().all(|x| *x == 1.0));
}

/// Bytes that are not an MCAP log are an error, not an empty run.
#[test]
fn foreign_bytes_are_refused() {
    assert!(matches!(
        read_log(b"not a log at all"),
        Err(SimError::LogFormat { .. })
    ));
}

/// A run stopped part way by its caller leaves a finished log of what ran.
#[test]
fn aborted_run_leaves_a_finished_log() {
    let path = temp("aborted.mcap");
    let mut s = Scenario::paper(ControllerSpec::PD);
    s.duration = 2.0;
    let r = fivebar_sim::run_with(&s, Some(&path), &mut |p| {
        if p.step == 500 {
            std::ops::ControlFlow::Break(())
        } else {
            std::ops::ControlFlow::Continue(())
        }
    });
    assert!(matches!(r, Err(SimError::Aborted { .. })));
    let back = read_log(&std::fs::read(&path).expect("log")).expect("reads");
    assert!(back.complete);
    assert_eq!(back.series.len(), 500);
}

/// A path that cannot be written is an error before the first tick.
#[test]
fn unwritable_log_path_fails_before_the_run() {
    let bad = temp("no-such-dir").join("run.mcap");
    let mut ticks = 0;
    let r = fivebar_sim::run_with(
        &Scenario::paper(ControllerSpec::PD),
        Some(&bad),
        &mut |_| {
            ticks += 1;
            std::ops::ControlFlow::Continue(())
        },
    );
    match r {
        Err(e @ SimError::Log { .. }) => {
            let SimError::Log { path, source } = &e else {
                unreachable!()
            };
            assert_eq!(path, &bad);
            // The I/O error itself, as the source.
            let io = source
                .downcast_ref::<std::io::Error>()
                .expect("an I/O error");
            assert!(!io.to_string().is_empty());
            assert!(std::error::Error::source(&e).is_some());
            let text = e.to_string();
            assert!(text.contains("run.mcap"), "{text}");
        }
        other => panic!("expected a log error, got {other:?}"),
    }
    assert_eq!(ticks, 0);
}

/// A log written in format 1 (three nested-JSON channels, before the record channel; made
/// by fivebar-sim 0.1.0 from 0.1 s of the paper's circle under computed torque) still reads,
/// and agrees with the same run made now.
#[test]
fn format_1_logs_still_read() {
    let back = old_log_agrees_with_today(include_bytes!("data/format1.mcap"), 1);
    assert_eq!(back.message_counts["/joint_state"], 41);
}

/// A log of format 2 (the record as JSON), written before the record became protobuf,
/// reads back exactly (JSON kept every digit) and agrees with the same run made now.
#[test]
fn format_2_logs_still_read() {
    old_log_agrees_with_today(include_bytes!("data/format2.mcap"), 2);
}

/// A log of format 3 (the time a double in the record), written before the log time
/// carried it, reads back and agrees with the same run made now.
#[test]
fn format_3_logs_still_read() {
    old_log_agrees_with_today(include_bytes!("data/format3.mcap"), 3);
}

/// An old fixture (0.1 s of the paper's circle with computed torque, 41 ticks) reads as
/// complete, of `format`, and agrees with the same run made now. The plant's f32 rounding
/// has changed since the fixtures were written (by under 2e-6 rad, a hundredth of its
/// error against the exact model): the same run, not the same bits.
fn old_log_agrees_with_today(bytes: &[u8], format: u32) -> fivebar_sim::log::LogContents {
    let back = read_log(bytes).expect("an old log reads");
    assert_eq!(back.format, format);
    assert!(back.complete);
    assert_eq!(back.series.len(), 41);
    let mut s = Scenario::paper(ControllerSpec::COMPUTED_TORQUE);
    s.duration = 0.1;
    let now = run(&s, None).expect("run");
    assert_eq!(back.series.t, now.series.t);
    for k in 0..41 {
        assert!((back.series.theta1[k] - now.series.theta1[k]).abs() < 1e-5);
        assert!((back.series.p_y[k] - now.series.p_y[k]).abs() < 1e-6);
        assert_eq!(back.series.saturated3[k], now.series.saturated3[k]);
    }
    back
}

/// A log that says it is of a newer format is refused with a message naming both formats.
#[test]
fn newer_formats_are_refused_by_name() {
    let path = temp("future.mcap");
    {
        let file = std::fs::File::create(&path).expect("file");
        let mut w = mcap::Writer::new(std::io::BufWriter::new(file)).expect("writer");
        let mut md = BTreeMap::new();
        md.insert("log_format".to_string(), (LOG_FORMAT + 1).to_string());
        w.write_metadata(&mcap::records::Metadata {
            name: METADATA_NAME.into(),
            metadata: md,
        })
        .expect("metadata");
        w.finish().expect("finish");
    }
    match read_log(&std::fs::read(&path).expect("log")) {
        Err(SimError::LogFormat { message }) => {
            assert!(
                message.contains(&format!("{}", LOG_FORMAT + 1)),
                "{message}"
            );
            assert!(message.contains("newer"), "{message}");
        }
        other => panic!("expected a format error, got {other:?}"),
    }
}

/// The numbers and wire types of a protobuf message's fields, read with protobuf's own key
/// decoding (independent of the record's decoder).
fn wire_fields(mut data: &[u8]) -> Vec<(u32, prost::encoding::WireType)> {
    use prost::encoding::{DecodeContext, decode_key, skip_field};
    let mut out = Vec::new();
    while !data.is_empty() {
        let (tag, wt) = decode_key(&mut data).expect("a key");
        skip_field(wt, tag, &mut data, DecodeContext::default()).expect("a field");
        out.push((tag, wt));
    }
    out
}

/// The record messages of a log, raw.
fn record_messages(bytes: &[u8]) -> Vec<Vec<u8>> {
    MessageStream::new_with_options(bytes, Options::IgnoreEndMagic.into())
        .expect("stream")
        .map(|m| m.expect("message"))
        .filter(|m| m.channel.topic == RECORD)
        .map(|m| m.data.to_vec())
        .collect()
}

/// The encoder readings are stored as whole counts (a varint in field 1000 past the
/// column's), which read back as exactly the angles the controller saw; a reading off the
/// encoder's grid (a NaN reading fault, a run with no encoder) keeps its double, exactly.
#[test]
fn encoder_readings_are_stored_as_counts_and_off_grid_readings_as_doubles() {
    use prost::encoding::WireType;
    let number = |name: &str| COLUMNS.iter().position(|c| c.name == name).unwrap() as u32 + 1;
    let (n1, n3) = (number("theta1_meas"), number("theta3_meas"));

    // The paper's 32,000 counts: counts only, and the readings come back bit for bit.
    let (_, r, bytes) = logged_run("counts.mcap");
    let encoder = fivebar_sim::fivebar_core::Encoder::default();
    for (k, m) in record_messages(&bytes).iter().enumerate() {
        let f = wire_fields(m);
        assert!(
            !f.iter().any(|(t, _)| *t == n1 || *t == n3),
            "tick {k}: a double"
        );
        for (n, x) in [(n1, r.series.theta1_meas[k]), (n3, r.series.theta3_meas[k])] {
            // A zero count is left out, as proto3 does.
            let count = encoder.counts(x).unwrap();
            let present = f.contains(&(n + 1000, WireType::Varint));
            assert_eq!(present, count != 0, "tick {k}: {x}");
        }
    }
    let back = read_log(&bytes).expect("reads");
    assert!(back.series.theta1_meas == r.series.theta1_meas);
    assert!(back.series.theta3_meas == r.series.theta3_meas);

    // Readings of a loop of one's own, off the grid (and NaN, and -0.0, whose count 0 would
    // read back as +0.0) among counts: each off-grid one a double, every one back bit for
    // bit.
    let path = temp("off-grid.mcap");
    let s = Scenario::paper(ControllerSpec::COMPUTED_TORQUE);
    let mut log = fivebar_sim::log::RunLog::create(&path, &s).expect("log");
    let step: f64 = encoder.resolution();
    let readings = [0.0, 5.0 * step, 0.1, f64::NAN, -3.0 * step, 1e-300, -0.0];
    for (k, &x) in readings.iter().enumerate() {
        let sample = fivebar_sim::record::Sample {
            t: k as f64 / s.control_rate,
            theta1_meas: x,
            ..Default::default()
        };
        log.write(&sample).expect("write");
    }
    log.finish().expect("finish");
    let bytes = std::fs::read(&path).expect("log");
    let off_grid = [false, false, true, true, false, true, true];
    for ((m, x), off) in record_messages(&bytes).iter().zip(readings).zip(off_grid) {
        let f = wire_fields(m);
        assert_eq!(f.contains(&(n1, WireType::SixtyFourBit)), off, "{x}");
        assert_eq!(
            f.contains(&(n1 + 1000, WireType::Varint)),
            !off && x != 0.0,
            "{x}"
        );
    }
    let back = read_log(&bytes).expect("reads");
    for (a, b) in back.series.theta1_meas.iter().zip(readings) {
        assert_eq!(a.to_bits(), b.to_bits(), "{b}");
    }

    // No encoder: the exact angles, as doubles.
    let path = temp("no-encoder.mcap");
    let mut s = Scenario::paper(ControllerSpec::COMPUTED_TORQUE);
    s.duration = 0.25;
    s.encoder_counts = 0;
    let r = run(&s, Some(&path)).expect("run");
    let bytes = std::fs::read(&path).expect("log");
    assert!(
        record_messages(&bytes)
            .iter()
            .all(|m| wire_fields(m).iter().all(|(t, _)| *t < 1000))
    );
    assert!(read_log(&bytes).expect("reads").series.theta1_meas == r.series.theta1_meas);
}

/// A log of format 4 (the readings as doubles), written before they became counts, reads
/// back and agrees with the same run made now.
#[test]
fn format_4_logs_still_read() {
    old_log_agrees_with_today(include_bytes!("data/format4.mcap"), 4);
}

/// A log of format 5 (the values as floats), written before they became rounded doubles,
/// reads back, every value a float's, and agrees with the same run made now.
#[test]
fn format_5_logs_still_read() {
    let back = old_log_agrees_with_today(include_bytes!("data/format5.mcap"), 5);
    for x in back.series.tau1.iter().chain(&back.series.p_x) {
        assert_eq!(*x, f64::from(*x as f32), "{x}");
    }
    assert!(back.series.tau1.iter().any(|x| x.abs() > 0.0));
}

/// A count in a log whose metadata gives no encoder cannot become an angle: a format error
/// naming the message, not a reading of 0.
#[test]
fn a_count_without_an_encoder_is_refused() {
    let path = temp("uncounted.mcap");
    {
        let file = std::fs::File::create(&path).expect("file");
        let mut w = mcap::Writer::new(std::io::BufWriter::new(file)).expect("writer");
        let mut md = BTreeMap::new();
        md.insert("log_format".to_string(), LOG_FORMAT.to_string());
        w.write_metadata(&mcap::records::Metadata {
            name: METADATA_NAME.into(),
            metadata: md,
        })
        .expect("metadata");
        let schema = w
            .add_schema(
                RECORD_SCHEMA_NAME,
                "protobuf",
                &fivebar_sim::log::record_descriptor(),
            )
            .expect("schema");
        let channel = w
            .add_channel(schema, RECORD, "protobuf", &BTreeMap::new())
            .expect("channel");
        let number = COLUMNS
            .iter()
            .position(|c| c.name == "theta1_meas")
            .unwrap() as u32
            + 1;
        let mut data = Vec::new();
        prost::encoding::sint64::encode(number + 1000, &7, &mut data);
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence: 0,
            log_time: 0,
            publish_time: 0,
        };
        w.write_to_known_channel(&header, &data).expect("message");
        w.finish().expect("finish");
    }
    match read_log(&std::fs::read(&path).expect("log")) {
        Err(SimError::LogFormat { message }) => {
            assert!(message.contains("encoder_counts"), "{message}");
            assert!(message.contains("message 0"), "{message}");
        }
        other => panic!("expected a format error, got {other:?}"),
    }
}

/// Every flag column is stored: samples with each flag set alone, all of them, and none,
/// written through a `RunLog` as a loop of one's own would, read back as they were (the
/// field present exactly for a set flag, as proto3 leaves false out).
#[test]
fn flags_are_stored_and_read_back() {
    use fivebar_sim::record::{FieldMut, Sample};
    let flags: Vec<usize> = COLUMNS
        .iter()
        .enumerate()
        .filter(|(_, c)| c.stored == Stored::Bool)
        .map(|(i, _)| i)
        .collect();
    assert_eq!(flags.len(), 5);
    let s = Scenario::paper(ControllerSpec::COMPUTED_TORQUE);
    let mut samples = Vec::new();
    for k in 0..flags.len() + 2 {
        let mut x = Sample {
            t: k as f64 / s.control_rate,
            ..Default::default()
        };
        for (j, f) in x.fields_mut().into_iter().enumerate() {
            if let FieldMut::Bool(b) = f {
                // Sample k sets flag k alone; the next sets them all; the last none.
                let n = flags.iter().position(|&i| i == j).expect("a flag");
                *b = k == n || k == flags.len();
            }
        }
        samples.push(x);
    }
    let path = temp("flags.mcap");
    let mut log = fivebar_sim::log::RunLog::create(&path, &s).expect("log");
    for x in &samples {
        log.write(x).expect("write");
    }
    log.finish().expect("finish");
    let bytes = std::fs::read(&path).expect("log");
    for (m, x) in record_messages(&bytes).iter().zip(&samples) {
        let set: Vec<u32> = flags
            .iter()
            .filter(|&&i| matches!(x.values()[i], fivebar_sim::record::Scalar::Bool(true)))
            .map(|&i| i as u32 + 1)
            .collect();
        let present: Vec<u32> = wire_fields(m)
            .into_iter()
            .map(|(tag, _)| tag)
            .filter(|tag| flags.contains(&(*tag as usize - 1)))
            .collect();
        assert_eq!(present, set);
    }
    let back = read_log(&bytes).expect("reads");
    for (k, x) in samples.iter().enumerate() {
        assert_eq!(back.series.get(k).expect("tick"), *x, "sample {k}");
    }
}

//! MCAP logs of runs: writing as the run goes, and reading back (also a log cut short).
//!
//! Every message is JSON with a JSON Schema; log time and publish time are the simulated
//! time in ns. Channels, one message per control tick each:
//!
//! | topic | schema | content |
//! |---|---|---|
//! | `/joint_state` | `fivebar.JointState` | `theta` [θ1, θ3, θ2, θ4] rad; `omega` true [θ̇1, θ̇3] and `omega_estimate` rad/s; `torque_commanded` (before saturation) and `torque_applied` [A, C] N m |
//! | `/end_effector` | `fivebar.EndEffector` | `desired` and `actual` P {x, y} m, `error` m |
//! | `/controller_status` | `fivebar.ControllerStatus` | `degraded`, `saturated` [A, C], `loop_gap` m |
//! | `/scene` | `foxglove.SceneUpdate` | the linkage, joints, desired and actual P, and the path |
//!
//! The custom messages also carry `t` (s, exactly the runner's time) and `timestamp`
//! ({sec, nsec}). A metadata record `fivebar.run` holds the scenario (rig, plant errors,
//! gains, rates) and the crate version. Chunks are zstd compressed and closed every
//! simulated second, so a run killed part way leaves every earlier second readable.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use fivebar_core::Params;
use mcap::records::{MessageHeader, Metadata};
use mcap::{Compression, WriteOptions, Writer};
use serde::Serialize;
use serde_json::{Value, json};

use crate::SimError;
use crate::runner::{Sample, Series};
use crate::scenario::{ControllerSpec, Scenario, TrajectorySpec, VelocityEstimate};

/// Topic of the joint state channel.
pub const JOINT_STATE: &str = "/joint_state";
/// Topic of the end-effector channel.
pub const END_EFFECTOR: &str = "/end_effector";
/// Topic of the controller status channel.
pub const CONTROLLER_STATUS: &str = "/controller_status";
/// Topic of the scene (linkage drawing) channel.
pub const SCENE: &str = "/scene";
/// All topics, in the order they are registered.
pub const TOPICS: [&str; 4] = [JOINT_STATE, END_EFFECTOR, CONTROLLER_STATUS, SCENE];
/// Name of the run's metadata record.
pub const METADATA_NAME: &str = "fivebar.run";

const SCENE_SCHEMA: &str = include_str!("../schemas/foxglove.SceneUpdate.json");

fn time_schema() -> Value {
    json!({
        "type": "object",
        "properties": {
            "sec": {"type": "integer", "minimum": 0},
            "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}
        },
        "required": ["sec", "nsec"]
    })
}

fn numbers(n: usize, what: &str) -> Value {
    json!({"type": "array", "items": {"type": "number"}, "minItems": n, "maxItems": n,
           "description": what})
}

fn point_schema(what: &str) -> Value {
    json!({"type": "object", "description": what,
           "properties": {"x": {"type": "number"}, "y": {"type": "number"}},
           "required": ["x", "y"]})
}

fn object_schema(title: &str, description: &str, props: Value) -> Vec<u8> {
    let required: Vec<String> = props
        .as_object()
        .map(|o| o.keys().cloned().collect())
        .unwrap_or_default();
    let v = json!({
        "title": title,
        "description": description,
        "type": "object",
        "properties": props,
        "required": required,
    });
    v.to_string().into_bytes()
}

fn schemas() -> [(&'static str, Vec<u8>); 3] {
    [
        (
            "fivebar.JointState",
            object_schema(
                "fivebar.JointState",
                "5-bar joint state at a control tick (angles rad, rates rad/s, torques N m)",
                json!({
                    "timestamp": time_schema(),
                    "t": {"type": "number", "description": "simulated time, s"},
                    "theta": numbers(4, "[theta1, theta3, theta2, theta4], rad; active unwrapped, passive in (-pi, pi]"),
                    "omega": numbers(2, "true active rates [theta1_dot, theta3_dot], rad/s"),
                    "omega_estimate": numbers(2, "active rates as the controller estimated them, rad/s"),
                    "torque_commanded": numbers(2, "torques the law asked for at A and C before saturation, N m"),
                    "torque_applied": numbers(2, "saturated torques applied at A and C until the next tick, N m"),
                }),
            ),
        ),
        (
            "fivebar.EndEffector",
            object_schema(
                "fivebar.EndEffector",
                "Desired and actual end-effector P, m",
                json!({
                    "timestamp": time_schema(),
                    "t": {"type": "number", "description": "simulated time, s"},
                    "desired": point_schema("desired P, m"),
                    "actual": point_schema("actual P (midpoint of the chains' tips), m"),
                    "error": {"type": "number", "description": "|desired - actual|, m"},
                }),
            ),
        ),
        (
            "fivebar.ControllerStatus",
            object_schema(
                "fivebar.ControllerStatus",
                "Controller status at a control tick",
                json!({
                    "timestamp": time_schema(),
                    "t": {"type": "number", "description": "simulated time, s"},
                    "degraded": {"type": "boolean", "description": "the model could not be used here (near a singularity)"},
                    "saturated": {"type": "array", "items": {"type": "boolean"}, "minItems": 2, "maxItems": 2,
                                  "description": "motor at A, motor at C hit the torque limit"},
                    "loop_gap": {"type": "number", "description": "distance between the two chains' tips at P, m"},
                }),
            ),
        ),
    ]
}

/// The rig's parameters as JSON (SI units).
pub fn params_json(p: &Params<f64>) -> Value {
    let links: Vec<Value> = p
        .links
        .iter()
        .map(|l| json!({"mass": l.mass, "com": l.com, "inertia": l.inertia}))
        .collect();
    json!({
        "l1": p.l1, "l2": p.l2, "l3": p.l3, "l4": p.l4, "d": p.d,
        "links": links,
        "rotor": [p.rotor.x, p.rotor.y],
        "payload": p.payload,
        "payload_chain": format!("{:?}", p.payload_chain),
        "gravity": [p.gravity.x, p.gravity.y],
        "viscous": [p.viscous.x, p.viscous.y],
        "coulomb": [p.coulomb.x, p.coulomb.y],
        "margin": p.margin,
    })
}

/// The whole scenario as JSON (what the metadata record stores under `scenario`).
pub fn scenario_json(s: &Scenario) -> Value {
    let trajectory = match s.trajectory {
        TrajectorySpec::Circle(c) => json!({
            "kind": "circle", "center": [c.center.x, c.center.y], "diameter": c.diameter,
            "speed": c.speed, "start_phase": c.start_phase, "ramp": c.ramp,
            "duration": c.duration,
        }),
        TrajectorySpec::PointToPoint(p) => json!({
            "kind": "point_to_point", "start": [p.start.x, p.start.y],
            "end": [p.end.x, p.end.y], "duration": p.duration,
        }),
    };
    let controller = match s.controller {
        ControllerSpec::Pd { kp, kd, ki } => json!({"kind": "pd", "kp": kp, "kd": kd, "ki": ki}),
        ControllerSpec::ComputedTorque {
            natural_frequency,
            damping,
        } => json!({
            "kind": "computed_torque", "natural_frequency": natural_frequency,
            "damping": damping, "kp": natural_frequency * natural_frequency,
            "kd": 2.0 * damping * natural_frequency,
        }),
    };
    let velocity = match s.velocity {
        VelocityEstimate::Observer { bandwidth_hz } => {
            json!({"kind": "observer", "bandwidth_hz": bandwidth_hz})
        }
        VelocityEstimate::Difference => json!({"kind": "difference"}),
        VelocityEstimate::Exact => json!({"kind": "exact"}),
    };
    json!({
        "plant": params_json(&s.plant),
        "model": params_json(&s.model),
        "trajectory": trajectory,
        "mode": [s.mode.right.as_i8(), s.mode.left.as_i8()],
        "path_margin": s.path_margin,
        "controller": controller,
        "torque_limit": s.torque_limit,
        "control_rate": s.control_rate,
        "substeps": s.substeps,
        "physics_rate": s.control_rate * f64::from(s.substeps),
        "solver_iterations": s.solver_iterations,
        "encoder_counts": s.encoder_counts,
        "velocity": velocity,
        "feedforward_lead": s.feedforward_lead,
        "duration": s.duration,
        "score": {"start": s.score.start, "end": s.score.end},
    })
}

/// The metadata record's entries.
fn metadata(s: &Scenario) -> BTreeMap<String, String> {
    let mut m = BTreeMap::new();
    let scenario = scenario_json(s);
    let get = |k: &str| scenario.get(k).map(Value::to_string).unwrap_or_default();
    m.insert("crate".into(), "fivebar-sim".into());
    m.insert("crate_version".into(), env!("CARGO_PKG_VERSION").into());
    m.insert(
        "physics".into(),
        "rapier2d 0.36 (f32), impulse joints".into(),
    );
    m.insert("scenario".into(), scenario.to_string());
    for k in [
        "plant",
        "model",
        "controller",
        "trajectory",
        "control_rate",
        "physics_rate",
        "encoder_counts",
        "velocity",
        "torque_limit",
        "feedforward_lead",
    ] {
        m.insert(k.into(), get(k));
    }
    m
}

fn nanos(t: f64) -> u64 {
    (t * 1e9).round().max(0.0) as u64
}

// The messages as plain structs: serialised straight into a reused buffer, with no
// intermediate JSON tree (that was most of the cost of logging).

#[derive(Serialize, Clone, Copy)]
struct Stamp {
    sec: u64,
    nsec: u64,
}

impl Stamp {
    fn at(t: f64) -> Self {
        let ns = nanos(t);
        Self {
            sec: ns / 1_000_000_000,
            nsec: ns % 1_000_000_000,
        }
    }
}

#[derive(Serialize)]
struct JointMsg<'a> {
    timestamp: Stamp,
    t: f64,
    theta: &'a [f64; 4],
    omega: &'a [f64; 2],
    omega_estimate: &'a [f64; 2],
    torque_commanded: &'a [f64; 2],
    torque_applied: &'a [f64; 2],
}

#[derive(Serialize, Clone, Copy)]
struct Xy {
    x: f64,
    y: f64,
}

#[derive(Serialize)]
struct EndEffectorMsg {
    timestamp: Stamp,
    t: f64,
    desired: Xy,
    actual: Xy,
    error: f64,
}

#[derive(Serialize)]
struct StatusMsg {
    timestamp: Stamp,
    t: f64,
    degraded: bool,
    saturated: [bool; 2],
    loop_gap: f64,
}

#[derive(Serialize, Clone, Copy)]
struct V3 {
    x: f64,
    y: f64,
    z: f64,
}

impl V3 {
    fn at(p: [f64; 2]) -> Self {
        Self {
            x: p[0],
            y: p[1],
            z: 0.0,
        }
    }
}

#[derive(Serialize, Clone, Copy)]
struct Quat {
    x: f64,
    y: f64,
    z: f64,
    w: f64,
}

#[derive(Serialize, Clone, Copy)]
struct Pose {
    position: V3,
    orientation: Quat,
}

impl Pose {
    fn at(p: [f64; 2]) -> Self {
        Self {
            position: V3::at(p),
            orientation: Quat {
                x: 0.0,
                y: 0.0,
                z: 0.0,
                w: 1.0,
            },
        }
    }
}

#[derive(Serialize, Clone, Copy)]
struct Color {
    r: f64,
    g: f64,
    b: f64,
    a: f64,
}

const fn rgb(r: f64, g: f64, b: f64) -> Color {
    Color { r, g, b, a: 1.0 }
}

const LINK_COLOR: Color = rgb(0.2, 0.5, 0.9);
const BASE_COLOR: Color = rgb(0.4, 0.4, 0.4);
const JOINT_COLOR: Color = rgb(0.15, 0.15, 0.15);
const ACTUAL_COLOR: Color = rgb(0.1, 0.7, 0.2);
const DESIRED_COLOR: Color = rgb(0.9, 0.1, 0.1);
const PATH_COLOR: Color = rgb(0.9, 0.6, 0.1);

/// An empty array of any foxglove primitive this drawing does not use.
type None0 = [u8; 0];

#[derive(Serialize)]
struct Line<'a> {
    /// 0: LINE_STRIP.
    #[serde(rename = "type")]
    kind: u8,
    pose: Pose,
    thickness: f64,
    scale_invariant: bool,
    points: &'a [V3],
    color: Color,
    colors: None0,
    indices: None0,
}

impl<'a> Line<'a> {
    fn strip(points: &'a [V3], thickness: f64, color: Color) -> Self {
        Self {
            kind: 0,
            pose: Pose::at([0.0, 0.0]),
            thickness,
            scale_invariant: false,
            points,
            color,
            colors: [],
            indices: [],
        }
    }
}

#[derive(Serialize)]
struct Sphere {
    pose: Pose,
    size: V3,
    color: Color,
}

impl Sphere {
    fn at(p: [f64; 2], size: f64, color: Color) -> Self {
        Self {
            pose: Pose::at(p),
            size: V3 {
                x: size,
                y: size,
                z: size,
            },
            color,
        }
    }
}

#[derive(Serialize)]
struct Duration0 {
    sec: u64,
    nsec: u64,
}

#[derive(Serialize)]
struct Entity<'a> {
    timestamp: Stamp,
    frame_id: &'static str,
    id: &'static str,
    lifetime: Duration0,
    frame_locked: bool,
    metadata: None0,
    arrows: None0,
    cubes: None0,
    spheres: &'a [Sphere],
    cylinders: None0,
    lines: &'a [Line<'a>],
    triangles: None0,
    texts: None0,
    models: None0,
}

impl<'a> Entity<'a> {
    fn new(
        timestamp: Stamp,
        id: &'static str,
        lines: &'a [Line<'a>],
        spheres: &'a [Sphere],
    ) -> Self {
        Self {
            timestamp,
            frame_id: "world",
            id,
            // 0: shown until replaced.
            lifetime: Duration0 { sec: 0, nsec: 0 },
            frame_locked: false,
            metadata: [],
            arrows: [],
            cubes: [],
            spheres,
            cylinders: [],
            lines,
            triangles: [],
            texts: [],
            models: [],
        }
    }
}

#[derive(Serialize)]
struct SceneUpdate<'a> {
    deletions: None0,
    entities: &'a [Entity<'a>],
}

/// The writer and its serialisation buffer.
struct Out {
    path: PathBuf,
    writer: Writer<BufWriter<File>>,
    buf: Vec<u8>,
}

impl Out {
    fn err(&self, e: &dyn std::fmt::Display) -> SimError {
        SimError::Log {
            path: self.path.clone(),
            message: e.to_string(),
        }
    }

    fn put<M: Serialize>(&mut self, header: &MessageHeader, msg: &M) -> Result<(), SimError> {
        self.buf.clear();
        serde_json::to_writer(&mut self.buf, msg).map_err(|e| self.err(&e))?;
        let result = self.writer.write_to_known_channel(header, &self.buf);
        result.map_err(|e| self.err(&e))
    }
}

/// An open log.
pub(crate) struct RunLog {
    out: Out,
    channels: [u16; 4],
    sequence: u32,
    per_chunk: u32,
    path_points: Vec<V3>,
}

impl RunLog {
    /// Creates the file and writes schemas, channels and metadata; fails before any run.
    pub(crate) fn create(path: &Path, s: &Scenario) -> Result<Self, SimError> {
        let err = |e: &dyn std::fmt::Display| SimError::Log {
            path: path.to_path_buf(),
            message: e.to_string(),
        };
        let file = File::create(path).map_err(|e| err(&e))?;
        let mut writer = WriteOptions::new()
            .compression(Some(Compression::Zstd))
            // Chunks are closed every simulated second; this bound is only a backstop.
            .chunk_size(Some(4 << 20))
            .library(concat!("fivebar-sim ", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::new(file))
            .map_err(|e| err(&e))?;
        let mut ids = Vec::new();
        for (name, schema) in schemas() {
            ids.push(
                writer
                    .add_schema(name, "jsonschema", &schema)
                    .map_err(|e| err(&e))?,
            );
        }
        ids.push(
            writer
                .add_schema(
                    "foxglove.SceneUpdate",
                    "jsonschema",
                    SCENE_SCHEMA.as_bytes(),
                )
                .map_err(|e| err(&e))?,
        );
        let mut channels = [0u16; 4];
        for (i, topic) in TOPICS.iter().enumerate() {
            channels[i] = writer
                .add_channel(ids[i], topic, "json", &BTreeMap::new())
                .map_err(|e| err(&e))?;
        }
        writer
            .write_metadata(&Metadata {
                name: METADATA_NAME.into(),
                metadata: metadata(s),
            })
            .map_err(|e| err(&e))?;
        // Closing the first chunk now puts the schemas and channels on disk, so that even a
        // run killed in its first second leaves a log whose later chunks can be decoded.
        writer.flush().map_err(|e| err(&e))?;
        let path_points = match s.trajectory {
            TrajectorySpec::Circle(c) => (0..=72)
                .map(|i| {
                    let a = std::f64::consts::TAU * f64::from(i) / 72.0;
                    let r = 0.5 * c.diameter;
                    V3::at([c.center.x + r * a.cos(), c.center.y + r * a.sin()])
                })
                .collect(),
            TrajectorySpec::PointToPoint(p) => {
                vec![V3::at([p.start.x, p.start.y]), V3::at([p.end.x, p.end.y])]
            }
        };
        Ok(Self {
            out: Out {
                path: path.to_path_buf(),
                writer,
                buf: Vec::with_capacity(4096),
            },
            channels,
            sequence: 0,
            per_chunk: (s.control_rate.round() as u32).max(1),
            path_points,
        })
    }

    fn header(&self, channel: usize, log_time: u64) -> MessageHeader {
        MessageHeader {
            channel_id: self.channels[channel],
            sequence: self.sequence,
            log_time,
            publish_time: log_time,
        }
    }

    /// Writes one tick on every channel, closing the chunk once a simulated second is full.
    pub(crate) fn write(&mut self, x: &Sample, rig: &Params<f64>) -> Result<(), SimError> {
        let timestamp = Stamp::at(x.t);
        let log_time = nanos(x.t);
        self.out.put(
            &self.header(0, log_time),
            &JointMsg {
                timestamp,
                t: x.t,
                theta: &x.theta,
                omega: &x.omega,
                omega_estimate: &x.omega_est,
                torque_commanded: &x.tau_cmd,
                torque_applied: &x.tau,
            },
        )?;
        self.out.put(
            &self.header(1, log_time),
            &EndEffectorMsg {
                timestamp,
                t: x.t,
                desired: Xy {
                    x: x.pd[0],
                    y: x.pd[1],
                },
                actual: Xy {
                    x: x.p[0],
                    y: x.p[1],
                },
                error: x.error,
            },
        )?;
        self.out.put(
            &self.header(2, log_time),
            &StatusMsg {
                timestamp,
                t: x.t,
                degraded: x.degraded,
                saturated: x.saturated,
                loop_gap: x.gap,
            },
        )?;
        // The linkage as a strip C-D-P-B-A plus the base, joints as spheres, desired P in
        // red; the path is redrawn at the first tick of every chunk, so a log cut short
        // still shows it.
        let (a, c) = ([0.5 * rig.d, 0.0], [-0.5 * rig.d, 0.0]);
        let (t1, t3) = (x.theta[0], x.theta[1]);
        let b = [a[0] + rig.l1 * t1.cos(), a[1] + rig.l1 * t1.sin()];
        let d = [c[0] + rig.l3 * t3.cos(), c[1] + rig.l3 * t3.sin()];
        let chain = [c, d, x.p, b, a].map(V3::at);
        let base = [c, a].map(V3::at);
        let lines = [
            Line::strip(&chain, 0.008, LINK_COLOR),
            Line::strip(&base, 0.012, BASE_COLOR),
        ];
        let spheres = [
            Sphere::at(a, 0.014, JOINT_COLOR),
            Sphere::at(b, 0.014, JOINT_COLOR),
            Sphere::at(c, 0.014, JOINT_COLOR),
            Sphere::at(d, 0.014, JOINT_COLOR),
            Sphere::at(x.p, 0.012, ACTUAL_COLOR),
            Sphere::at(x.pd, 0.008, DESIRED_COLOR),
        ];
        let path_line = [Line::strip(&self.path_points, 0.002, PATH_COLOR)];
        let with_path = self.sequence.is_multiple_of(self.per_chunk);
        let entities = [
            Entity::new(timestamp, "linkage", &lines, &spheres),
            Entity::new(timestamp, "path", &path_line, &[]),
        ];
        let shown = if with_path {
            &entities[..]
        } else {
            &entities[..1]
        };
        let header = self.header(3, log_time);
        self.out.put(
            &header,
            &SceneUpdate {
                deletions: [],
                entities: shown,
            },
        )?;
        self.sequence += 1;
        if self.sequence.is_multiple_of(self.per_chunk) {
            self.out.writer.flush().map_err(|e| self.out.err(&e))?;
        }
        Ok(())
    }

    /// Writes the summary and footer.
    pub(crate) fn finish(mut self) -> Result<(), SimError> {
        self.out.writer.finish().map_err(|e| self.out.err(&e))?;
        Ok(())
    }
}

/// What [`read_log`] found in a log.
#[derive(Debug, Clone, PartialEq)]
pub struct LogContents {
    /// The series rebuilt from `/joint_state`, `/end_effector` and `/controller_status`
    /// (as many ticks as all three hold).
    pub series: Series,
    /// Messages per topic.
    pub message_counts: BTreeMap<String, usize>,
    /// The `fivebar.run` metadata record, if it was reached.
    pub metadata: BTreeMap<String, String>,
    /// Whether the file ended with its summary and footer (false for a run cut short).
    pub complete: bool,
}

fn bad(message: String) -> SimError {
    SimError::LogFormat { message }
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
    let mut out = [0.0; N];
    if a.len() != N {
        return Err(bad(format!("field {key} has {} entries, not {N}", a.len())));
    }
    for (o, x) in out.iter_mut().zip(a) {
        *o = x
            .as_f64()
            .ok_or_else(|| bad(format!("field {key} holds a non-number")))?;
    }
    Ok(out)
}

fn flag(v: &Value, key: &str) -> Result<bool, SimError> {
    v.get(key)
        .and_then(Value::as_bool)
        .ok_or_else(|| bad(format!("field {key} missing or not a boolean")))
}

/// Reads a log written by [`crate::run`], whole or cut short: messages of every complete
/// chunk are returned, and a torn end is not an error (`complete` tells).
///
/// Errors: [`SimError::LogFormat`] for bytes that are not MCAP, or messages that are not
/// this crate's.
pub fn read_log(bytes: &[u8]) -> Result<LogContents, SimError> {
    if !bytes.starts_with(mcap::MAGIC) {
        return Err(bad("not an MCAP file (no magic at the start)".into()));
    }
    let opts = mcap::read::Options::IgnoreEndMagic.into();
    let mut joint = Vec::new();
    let mut ee = Vec::new();
    let mut status = Vec::new();
    let mut counts = BTreeMap::new();
    let mut complete = true;
    let stream =
        mcap::read::MessageStream::new_with_options(bytes, opts).map_err(|e| bad(e.to_string()))?;
    for m in stream {
        let m = match m {
            Ok(m) => m,
            Err(_) => {
                complete = false;
                break;
            }
        };
        let topic = m.channel.topic.clone();
        *counts.entry(topic.clone()).or_insert(0) += 1;
        let target = match topic.as_str() {
            JOINT_STATE => &mut joint,
            END_EFFECTOR => &mut ee,
            CONTROLLER_STATUS => &mut status,
            _ => continue,
        };
        let v: Value = serde_json::from_slice(&m.data).map_err(|e| bad(e.to_string()))?;
        target.push(v);
    }
    let mut metadata = BTreeMap::new();
    for r in
        mcap::read::LinearReader::new_with_options(bytes, opts).map_err(|e| bad(e.to_string()))?
    {
        match r {
            Ok(mcap::records::Record::Metadata(md)) if md.name == METADATA_NAME => {
                metadata = md.metadata;
            }
            Ok(_) => {}
            Err(_) => {
                complete = false;
                break;
            }
        }
    }
    if complete {
        complete = mcap::Summary::read(bytes).ok().flatten().is_some();
    }
    let n = joint.len().min(ee.len()).min(status.len());
    let mut series = Series::default();
    for i in 0..n {
        let (j, e, s) = (&joint[i], &ee[i], &status[i]);
        let pd = e
            .get("desired")
            .ok_or_else(|| bad("desired missing".into()))?;
        let p = e
            .get("actual")
            .ok_or_else(|| bad("actual missing".into()))?;
        series.push(&Sample {
            t: f(j, "t")?,
            theta: arr(j, "theta")?,
            omega: arr(j, "omega")?,
            omega_est: arr(j, "omega_estimate")?,
            tau_cmd: arr(j, "torque_commanded")?,
            tau: arr(j, "torque_applied")?,
            pd: [f(pd, "x")?, f(pd, "y")?],
            p: [f(p, "x")?, f(p, "y")?],
            error: f(e, "error")?,
            degraded: flag(s, "degraded")?,
            saturated: {
                let a = s
                    .get("saturated")
                    .and_then(Value::as_array)
                    .ok_or_else(|| bad("saturated missing".into()))?;
                [
                    a.first().and_then(Value::as_bool).unwrap_or(false),
                    a.get(1).and_then(Value::as_bool).unwrap_or(false),
                ]
            },
            gap: f(s, "loop_gap")?,
        });
    }
    Ok(LogContents {
        series,
        message_counts: counts,
        metadata,
        complete,
    })
}

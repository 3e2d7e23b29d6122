//! The `/scene` channel: the linkage drawn as a `foxglove.SceneUpdate`.
//!
//! Messages are plain structs serialised straight into a reused buffer, with no
//! intermediate JSON tree. Arrays of primitives the drawing does not use are written empty,
//! as Foxglove's schema requires every field.

use fivebar_core::{FiveBar, Params};
use serde::Serialize;

use super::nanos;
use crate::record::Sample;
use crate::scenario::{Scenario, TrajectorySpec};

#[derive(Serialize, Clone, Copy)]
pub(super) struct Stamp {
    sec: u64,
    nsec: u64,
}

impl Stamp {
    pub(super) fn at(t: f64) -> Self {
        let ns = nanos(t);
        Self {
            sec: ns / 1_000_000_000,
            nsec: ns % 1_000_000_000,
        }
    }
}

#[derive(Serialize, Clone, Copy)]
struct V3 {
    x: f64,
    y: f64,
    z: f64,
}

/// What the drawing resolves, in units per metre: a micrometre (and a millionth of a unit
/// quaternion). The scene is for the eye; the record keeps the exact values. Rounded, a
/// coordinate prints in 8 characters of JSON instead of up to 20, which zstd cannot shorten.
const PER_UNIT: f64 = 1e6;

/// `x` to the drawing's resolution. Dividing the whole number of micrometres by 10^6 (both
/// exact) gives the double nearest the decimal, so it prints as that decimal.
fn rounded(x: f64) -> f64 {
    (x * PER_UNIT).round() / PER_UNIT
}

impl V3 {
    fn at(p: [f64; 2]) -> Self {
        Self {
            x: rounded(p[0]),
            y: rounded(p[1]),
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
const FORCE_COLOR: Color = rgb(0.8, 0.1, 0.8);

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
    arrows: &'a [Arrow],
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
            arrows: &[],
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

/// A foxglove ArrowPrimitive: it points along +x of its pose.
#[derive(Serialize)]
struct Arrow {
    pose: Pose,
    shaft_length: f64,
    shaft_diameter: f64,
    head_length: f64,
    head_diameter: f64,
    color: Color,
}

/// Drawn length of a force arrow per newton, m/N.
const ARROW_SCALE: f64 = 0.01;

impl Arrow {
    /// An arrow from `at` along `f` (N), `ARROW_SCALE` m a newton; none for a zero force.
    fn force(at: [f64; 2], f: [f64; 2], color: Color) -> Option<Self> {
        let len = f[0].hypot(f[1]) * ARROW_SCALE;
        if len.is_nan() || len <= 1e-6 {
            return None;
        }
        let half = 0.5 * f[1].atan2(f[0]);
        let head = rounded(len.min(0.015));
        Some(Self {
            pose: Pose {
                position: V3::at(at),
                orientation: Quat {
                    x: 0.0,
                    y: 0.0,
                    z: rounded(half.sin()),
                    w: rounded(half.cos()),
                },
            },
            shaft_length: rounded(len - head),
            shaft_diameter: 0.003,
            head_length: head,
            head_diameter: 0.008,
            color,
        })
    }
}

#[derive(Serialize)]
struct SceneUpdate<'a> {
    deletions: None0,
    entities: &'a [Entity<'a>],
}

/// What the scene draws that does not change during a run.
pub(super) struct Scene {
    rig: Params<f64>,
    path_points: Vec<V3>,
}

impl Scene {
    pub(super) fn new(s: &Scenario) -> Self {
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
            // The joint path drawn through P on the plant (only where it assembles).
            TrajectorySpec::Excitation { series, assembly } => FiveBar::new(s.plant)
                .map(|rig| {
                    (0..=400)
                        .filter_map(|i| {
                            let t = series.duration * f64::from(i) / 400.0;
                            let q = rig.forward_kinematics(series.eval(t).theta, assembly);
                            q.ok().map(|q| V3::at([q.p.x, q.p.y]))
                        })
                        .collect()
                })
                .unwrap_or_default(),
        };
        Self {
            rig: s.plant,
            path_points,
        }
    }

    /// Serialises the scene at `x` into `buf`: the linkage as a strip C-D-P-B-A plus the
    /// base, joints as spheres, desired P in red, the outside force on P as an arrow
    /// (1 cm a newton), and the path when `with_path` (the writer redraws it once a chunk,
    /// so a log cut short still shows it).
    pub(super) fn write(
        &self,
        buf: &mut Vec<u8>,
        x: &Sample,
        with_path: bool,
    ) -> serde_json::Result<()> {
        let rig = &self.rig;
        let timestamp = Stamp::at(x.t);
        let (a, c) = ([0.5 * rig.d, 0.0], [-0.5 * rig.d, 0.0]);
        let (t1, t3) = (x.theta1, x.theta3);
        let b = [a[0] + rig.l1 * t1.cos(), a[1] + rig.l1 * t1.sin()];
        let d = [c[0] + rig.l3 * t3.cos(), c[1] + rig.l3 * t3.sin()];
        let (p, pd) = ([x.p_x, x.p_y], [x.pd_x, x.pd_y]);
        let chain = [c, d, p, b, a].map(V3::at);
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
            Sphere::at(p, 0.012, ACTUAL_COLOR),
            Sphere::at(pd, 0.008, DESIRED_COLOR),
        ];
        let path_line = [Line::strip(&self.path_points, 0.002, PATH_COLOR)];
        let arrows: Vec<Arrow> = Arrow::force(p, [x.f_ext_x, x.f_ext_y], FORCE_COLOR)
            .into_iter()
            .collect();
        let mut linkage = Entity::new(timestamp, "linkage", &lines, &spheres);
        linkage.arrows = &arrows;
        let entities = [linkage, Entity::new(timestamp, "path", &path_line, &[])];
        let shown = if with_path {
            &entities[..]
        } else {
            &entities[..1]
        };
        buf.clear();
        serde_json::to_writer(
            buf,
            &SceneUpdate {
                deletions: [],
                entities: shown,
            },
        )
    }
}

//! The run and its rigs as JSON, for the metadata record.

use std::collections::BTreeMap;

use fivebar_core::Params;
use serde_json::{Value, json};

use super::LOG_FORMAT;
use crate::ForceField;
use crate::scenario::{ControllerSpec, Scenario, TrajectorySpec};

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
        TrajectorySpec::Excitation { series, assembly } => json!({
            "kind": "excitation", "base_frequency": series.base_frequency,
            "offset": [series.offset.x, series.offset.y],
            "sin": series.sin.iter().map(|v| [v.x, v.y]).collect::<Vec<_>>(),
            "cos": series.cos.iter().map(|v| [v.x, v.y]).collect::<Vec<_>>(),
            "duration": series.duration, "fade": series.fade,
            "assembly": assembly.sign().as_i8(),
        }),
    };
    let controller = match s.controller {
        ControllerSpec::Pd(g) => json!({"kind": "pd", "kp": g.kp, "kd": g.kd, "ki": g.ki}),
        ControllerSpec::ComputedTorque(g) => json!({
            "kind": "computed_torque", "natural_frequency": g.natural_frequency,
            "damping": g.damping, "kp": g.kp(), "kd": g.kd(),
        }),
        ControllerSpec::ComputedTorqueIntegral(g) => json!({
            "kind": "computed_torque_integral", "natural_frequency": g.natural_frequency,
        }),
        ControllerSpec::AdaptiveComputedTorque(g) => json!({
            "kind": "adaptive_computed_torque", "natural_frequency": g.natural_frequency,
            "damping": g.damping, "kp": g.kp(), "kd": g.kd(),
        }),
        ControllerSpec::Impedance(g) => json!({
            "kind": "impedance", "stiffness": g.stiffness, "damping": g.damping,
            "compensation": g.compensation.name(),
        }),
    };
    let stop = |r: Option<[f64; 2]>| r.map_or(Value::Null, |[lo, hi]| json!([lo, hi]));
    let external_force = match s.external_force {
        ForceField::None => json!({"kind": "none"}),
        ForceField::Constant(f) => json!({"kind": "constant", "force": [f.x, f.y]}),
        ForceField::Push {
            direction,
            peak,
            start,
            rise,
            hold,
            fall,
        } => json!({
            "kind": "push", "direction": [direction.x, direction.y], "peak": peak,
            "start": start, "rise": rise, "hold": hold, "fall": fall,
        }),
        ForceField::Wall {
            point,
            normal,
            stiffness,
            damping,
        } => json!({
            "kind": "wall", "point": [point.x, point.y], "normal": [normal.x, normal.y],
            "stiffness": stiffness, "damping": damping,
        }),
    };
    let velocity = match s.velocity.bandwidth_hz() {
        Some(bandwidth_hz) => json!({"kind": s.velocity.kind(), "bandwidth_hz": bandwidth_hz}),
        None => json!({"kind": s.velocity.kind()}),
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
        "encoder_offset": [s.encoder_offset.x, s.encoder_offset.y],
        "hard_stops": {"a": stop(s.hard_stops.a), "c": stop(s.hard_stops.c)},
        "external_force": external_force,
        "velocity": velocity,
        "feedforward_lead": s.feedforward_lead,
        "scene_rate": s.scene_rate,
        "duration": s.duration,
        "score": {"start": s.score.start, "end": s.score.end},
        "faults": s.faults.iter().flatten().map(|f| json!({
            "kind": format!("{:?}", f.kind),
            "start": f.start,
            "duration": f.duration,
        })).collect::<Vec<_>>(),
        "supervised": s.supervised,
    })
}

/// The metadata record's entries.
pub(super) fn metadata(s: &Scenario) -> BTreeMap<String, String> {
    let mut m = BTreeMap::new();
    let scenario = scenario_json(s);
    let get = |k: &str| scenario.get(k).map(Value::to_string).unwrap_or_default();
    m.insert("crate".into(), "fivebar-sim".into());
    m.insert("log_format".into(), LOG_FORMAT.to_string());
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

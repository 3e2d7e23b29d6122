//! The run and its rigs as JSON, for the metadata record.

use std::collections::BTreeMap;

use fivebar_core::Params;
use serde_json::{Value, json};

use super::LOG_FORMAT;
use crate::scenario::{ControllerSpec, Scenario, TrajectorySpec, VelocityEstimate};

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
        "scene_rate": s.scene_rate,
        "duration": s.duration,
        "score": {"start": s.score.start, "end": s.score.end},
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

//! JSON Schemas of the log's channels: the record's generated from its column table.

use serde_json::{Map, Value, json};

use crate::record::{COLUMNS, Kind};

/// Foxglove's own schema of `foxglove.SceneUpdate` (@foxglove/schemas 2.1.0).
pub(super) const SCENE_SCHEMA: &str = include_str!("../../schemas/foxglove.SceneUpdate.json");

/// Name (and title) of the record's schema.
pub(super) const RECORD_SCHEMA_NAME: &str = "fivebar.Record";

/// The JSON Schema of a `/record` message: one required field per record column.
pub fn record_schema() -> Value {
    let mut props = Map::new();
    props.insert(
        "timestamp".into(),
        json!({
            "type": "object",
            "properties": {
                "sec": {"type": "integer", "minimum": 0},
                "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}
            },
            "required": ["sec", "nsec"]
        }),
    );
    for c in COLUMNS {
        let kind = match c.kind {
            Kind::F64 => "number",
            Kind::Bool => "boolean",
        };
        let description = if c.unit.is_empty() {
            c.doc.to_string()
        } else {
            format!("{} ({})", c.doc, c.unit)
        };
        props.insert(
            c.name.into(),
            json!({"type": kind, "description": description}),
        );
    }
    let mut required: Vec<&str> = vec!["timestamp"];
    required.extend(COLUMNS.iter().map(|c| c.name));
    json!({
        "title": RECORD_SCHEMA_NAME,
        "description": "The 5-bar run record at one control tick",
        "type": "object",
        "properties": props,
        "required": required,
    })
}

//! The channels' schemas: the record's protobuf descriptor generated from its column table,
//! and Foxglove's own JSON Schema of the scene.

use prost::Message;
use prost_types::descriptor_proto::ReservedRange;
use prost_types::field_descriptor_proto::{Label, Type};
use prost_types::{
    DescriptorProto, FieldDescriptorProto, FileDescriptorProto, FileDescriptorSet, SourceCodeInfo,
    source_code_info::Location,
};

use crate::record::{COLUMNS, Stored};

/// Foxglove's own schema of `foxglove.SceneUpdate` (@foxglove/schemas 2.1.0).
const SCENE_SCHEMA: &str = include_str!("../../schemas/foxglove.SceneUpdate.json");

/// [`SCENE_SCHEMA`] without its indentation and its descriptions: the same schema (a
/// description is an annotation, which no validator or decoder reads) in 10 of its 50 kB,
/// where the summary repeats it uncompressed in every file. Made once per process: parsing
/// it costs as much as a second of logging.
pub(super) fn scene_schema() -> &'static [u8] {
    static COMPACT: std::sync::OnceLock<Vec<u8>> = std::sync::OnceLock::new();
    COMPACT.get_or_init(|| {
        serde_json::from_str::<serde_json::Value>(SCENE_SCHEMA)
            .map(|mut v| {
                drop_descriptions(&mut v);
                v.to_string().into_bytes()
            })
            .unwrap_or_else(|_| SCENE_SCHEMA.as_bytes().to_vec())
    })
}

/// Removes every `description` annotation of a JSON Schema (not a property of that name).
fn drop_descriptions(v: &mut serde_json::Value) {
    match v {
        serde_json::Value::Object(m) => {
            if m.get("description")
                .is_some_and(serde_json::Value::is_string)
            {
                m.remove("description");
            }
            for (key, x) in m.iter_mut() {
                match (key.as_str(), x) {
                    // The property names' schemas, one level down.
                    ("properties", serde_json::Value::Object(props)) => {
                        props.values_mut().for_each(drop_descriptions)
                    }
                    (_, x) => drop_descriptions(x),
                }
            }
        }
        serde_json::Value::Array(a) => a.iter_mut().for_each(drop_descriptions),
        _ => {}
    }
}

/// Full name of the record's protobuf message (and its MCAP schema's name).
pub const RECORD_SCHEMA_NAME: &str = "fivebar.Record";

/// The protobuf field number of column `i` of [`COLUMNS`]: numbers are never reused, so a
/// column is only ever appended.
pub(super) fn field_number(i: usize) -> u32 {
    i as u32 + 1
}

/// The encoder counts' field numbers start past this, clear of every column's own number.
const COUNT_FIELDS: u32 = 1000;

/// The protobuf field number of the count of column `i` ([`Stored::Counts`]).
pub(super) fn count_field_number(i: usize) -> u32 {
    COUNT_FIELDS + field_number(i)
}

/// The column a field number belongs to, and whether it is the column's count.
pub(super) fn column_of(tag: u32) -> (usize, bool) {
    match tag.checked_sub(COUNT_FIELDS + 1) {
        Some(i) => (i as usize, true),
        None => ((tag as usize).wrapping_sub(1), false),
    }
}

/// Name of the count field of a column ([`Stored::Counts`]).
pub fn count_field_name(column: &str) -> String {
    format!("{column}_count")
}

/// The record's protobuf schema: a serialized `FileDescriptorSet` holding the message
/// `fivebar.Record`, one field per column of [`COLUMNS`] stored in the message (double for
/// the values, each rounded to its resolution, bool for flags, and for an encoder reading a
/// `sint64` count plus a double for a reading off the grid), with each column's unit and
/// meaning as the field's comment. The
/// time, which the message's log time carries, has its number and name reserved. This is
/// what an MCAP `protobuf` schema holds; Foxglove and the official readers decode the
/// messages from it.
pub fn record_descriptor() -> Vec<u8> {
    let comment = |doc: &str, unit: &str| {
        if unit.is_empty() {
            format!(" {doc}\n")
        } else {
            format!(" {doc} ({unit})\n")
        }
    };
    // (name, number, type, comment) of every field, in column order.
    let fields: Vec<(String, u32, Type, String)> = COLUMNS
        .iter()
        .enumerate()
        .flat_map(|(i, c)| {
            let own = |ty, doc: &str| {
                (
                    c.name.to_string(),
                    field_number(i),
                    ty,
                    comment(doc, c.unit),
                )
            };
            match c.stored {
                Stored::F64 => vec![own(Type::Double, c.doc)],
                Stored::Rounded { exp2 } => vec![own(
                    Type::Double,
                    &format!("{} To a multiple of 2^{exp2}.", c.doc),
                )],
                Stored::Bool => vec![own(Type::Bool, c.doc)],
                Stored::Counts => vec![
                    (
                        count_field_name(c.name),
                        count_field_number(i),
                        Type::Sint64,
                        comment(
                            &format!(
                                "{} In encoder counts: the angle is count * 2 pi / \
                                 encoder_counts (the log's metadata).",
                                c.doc
                            ),
                            &format!("counts of 2 pi / encoder_counts {}", c.unit),
                        ),
                    ),
                    own(
                        Type::Double,
                        &format!(
                            "{} Only for a reading off the encoder's grid (a fault's, or \
                             with no encoder); else {} holds it.",
                            c.doc,
                            count_field_name(c.name)
                        ),
                    ),
                ],
                Stored::LogTime => vec![],
            }
        })
        .collect();
    let field = fields
        .iter()
        .map(|(name, number, ty, _)| FieldDescriptorProto {
            name: Some(name.clone()),
            json_name: Some(name.clone()),
            number: Some(*number as i32),
            label: Some(Label::Optional as i32),
            r#type: Some(*ty as i32),
            ..Default::default()
        })
        .collect();
    // Comments sit at path [4 (message_type), 0, 2 (field), k], k the field's position.
    let location = fields
        .iter()
        .enumerate()
        .map(|(k, (.., doc))| Location {
            path: vec![4, 0, 2, k as i32],
            leading_comments: Some(doc.clone()),
            ..Default::default()
        })
        .collect();
    let carried = || {
        COLUMNS
            .iter()
            .enumerate()
            .filter(|(_, c)| c.stored == Stored::LogTime)
    };
    let reserved_range = carried()
        .map(|(i, _)| ReservedRange {
            start: Some(field_number(i) as i32),
            end: Some(field_number(i) as i32 + 1),
        })
        .collect();
    let reserved_name = carried().map(|(_, c)| c.name.to_string()).collect();
    let (package, name) = RECORD_SCHEMA_NAME.split_once('.').unwrap_or(("", ""));
    FileDescriptorSet {
        file: vec![FileDescriptorProto {
            name: Some("fivebar/record.proto".into()),
            package: Some(package.into()),
            message_type: vec![DescriptorProto {
                name: Some(name.into()),
                field,
                reserved_range,
                reserved_name,
                ..Default::default()
            }],
            source_code_info: Some(SourceCodeInfo { location }),
            syntax: Some("proto3".into()),
            ..Default::default()
        }],
    }
    .encode_to_vec()
}

//! The record's protobuf wire format, read and written field by field from the column
//! table (prost's encoders; no generated code, so the column table stays the only list).

use prost::bytes::{Buf, BufMut};
use prost::encoding::{DecodeContext, WireType, bool as pbool, double, float, skip_field};
use prost::{DecodeError, Message};

use super::schema::field_number;
use crate::record::{COLUMNS, FieldMut, Sample, Scalar, Stored};

/// A sample as a `fivebar.Record` message. Values equal to zero are left out, as proto3
/// does; a float column holds the value rounded to f32; the time is not in it (the
/// message's log time carries it, [`Stored::LogTime`]).
#[derive(Debug, Default, Clone, Copy, PartialEq)]
pub(super) struct Record(pub Sample);

impl Record {
    /// Appends the encoded message to `buf`. (`Message::encode` would first add up the
    /// fields' lengths to check the buffer's room; a `Vec` grows, so that pass is saved.)
    pub(super) fn append_to(&self, buf: &mut Vec<u8>) {
        self.encode_raw(buf);
    }
}

/// The value column `c` takes in the log, if it is not the default.
fn stored(c: Stored, v: Scalar) -> Option<Scalar> {
    match (c, v) {
        (Stored::F32, Scalar::F64(x)) if (x as f32) != 0.0 => Some(Scalar::F64(x)),
        (Stored::F64, Scalar::F64(x)) if x != 0.0 => Some(v),
        (Stored::Bool, Scalar::Bool(true)) => Some(v),
        _ => None,
    }
}

impl Message for Record {
    fn encode_raw(&self, buf: &mut impl BufMut) {
        for (i, (c, v)) in COLUMNS.iter().zip(self.0.values()).enumerate() {
            let tag = field_number(i);
            match (c.stored, stored(c.stored, v)) {
                (Stored::F64, Some(Scalar::F64(x))) => double::encode(tag, &x, buf),
                (Stored::F32, Some(Scalar::F64(x))) => float::encode(tag, &(x as f32), buf),
                (Stored::Bool, Some(Scalar::Bool(b))) => pbool::encode(tag, &b, buf),
                _ => {}
            }
        }
    }

    fn merge_field(
        &mut self,
        tag: u32,
        wire_type: WireType,
        buf: &mut impl Buf,
        ctx: DecodeContext,
    ) -> Result<(), DecodeError> {
        let i = (tag as usize).wrapping_sub(1);
        let (Some(c), Some(field)) = (COLUMNS.get(i), self.0.fields_mut().into_iter().nth(i))
        else {
            // A column of a newer writer: skipped, as protobuf readers do.
            return skip_field(wire_type, tag, buf, ctx);
        };
        match (c.stored, field) {
            // The time was a double up to format 3.
            (Stored::F64 | Stored::LogTime, FieldMut::F64(x)) => {
                double::merge(wire_type, x, buf, ctx)
            }
            (Stored::F32, FieldMut::F64(x)) => {
                let mut y = 0f32;
                float::merge(wire_type, &mut y, buf, ctx)?;
                *x = f64::from(y);
                Ok(())
            }
            (Stored::Bool, FieldMut::Bool(b)) => pbool::merge(wire_type, b, buf, ctx),
            _ => skip_field(wire_type, tag, buf, ctx),
        }
    }

    fn encoded_len(&self) -> usize {
        COLUMNS
            .iter()
            .zip(self.0.values())
            .enumerate()
            .map(|(i, (c, v))| {
                let tag = field_number(i);
                match (c.stored, stored(c.stored, v)) {
                    (Stored::F64, Some(Scalar::F64(x))) => double::encoded_len(tag, &x),
                    (Stored::F32, Some(Scalar::F64(x))) => float::encoded_len(tag, &(x as f32)),
                    (Stored::Bool, Some(Scalar::Bool(b))) => pbool::encoded_len(tag, &b),
                    _ => 0,
                }
            })
            .sum()
    }

    fn clear(&mut self) {
        self.0 = Sample::default();
    }
}

/// What a sample reads back as from the log: each value as the log stores it.
pub fn as_logged(s: &Sample) -> Sample {
    let mut out = *s;
    for (c, f) in COLUMNS.iter().zip(out.fields_mut()) {
        if let (Stored::F32, FieldMut::F64(x)) = (c.stored, f) {
            *x = f64::from(*x as f32);
        }
    }
    out
}

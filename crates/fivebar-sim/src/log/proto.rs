//! The record's protobuf wire format, read and written field by field from the column
//! table (prost's encoders; no generated code, so the column table stays the only list).

use fivebar_core::Encoder;
use prost::bytes::{Buf, BufMut};
use prost::encoding::{DecodeContext, WireType, bool as pbool, double, float, sint64, skip_field};
use prost::{DecodeError, Message};

use super::schema::{column_of, count_field_number, field_number};
use crate::record::{COLUMNS, Column, FieldMut, Sample, Scalar, Stored};

/// A sample as a `fivebar.Record` message. Values equal to zero are left out, as proto3
/// does; a value column holds the value rounded to its resolution ([`Stored::Rounded`], a
/// double on the wire; older logs' floats still read); an encoder reading on the run's
/// encoder grid is its whole count ([`Stored::Counts`]); the time is not in it (the message's
/// log time carries it, [`Stored::LogTime`]).
#[derive(Debug, Default, Clone, Copy, PartialEq)]
pub(super) struct Record {
    pub sample: Sample,
    /// The run's encoder (none: every reading is stored as a double).
    pub encoder: Option<Encoder>,
    /// Decoding met a count with no encoder to make it an angle (the reader reports it).
    pub uncounted: bool,
}

/// The whole count that reads back as exactly `x`, if there is one.
fn count_of(encoder: Option<Encoder>, x: f64) -> Option<i64> {
    let e = encoder?;
    let n = e.counts(x).ok()?;
    (e.angle::<f64>(n).to_bits() == x.to_bits()).then_some(n)
}

impl Record {
    /// Appends the encoded message to `buf`. (`Message::encode` would first add up the
    /// fields' lengths to check the buffer's room; a `Vec` grows, so that pass is saved.)
    pub(super) fn append_to(&self, buf: &mut Vec<u8>) {
        self.encode_raw(buf);
    }
}

/// A column's value as the log holds it, when it is not the default (proto3 leaves those
/// out).
enum Field {
    Double(f64),
    Count(i64),
    Flag,
}

impl Record {
    /// Column `c`'s field holding `v`, if it is written.
    fn field(&self, c: &Column, v: Scalar) -> Option<Field> {
        match (c.stored, v) {
            // A double exactly (`logged` keeps it) or rounded to its column's step.
            (Stored::F64 | Stored::Rounded { .. }, Scalar::F64(x)) => {
                let y = c.stored.logged(x);
                (y != 0.0).then_some(Field::Double(y))
            }
            (Stored::Counts, Scalar::F64(x)) => match count_of(self.encoder, x) {
                Some(0) => None,
                Some(n) => Some(Field::Count(n)),
                None => Some(Field::Double(x)),
            },
            (Stored::Bool, Scalar::Bool(true)) => Some(Field::Flag),
            _ => None,
        }
    }

    /// Each written field with its number.
    fn fields(&self) -> impl Iterator<Item = (u32, Field)> + '_ {
        COLUMNS
            .iter()
            .zip(self.sample.values())
            .enumerate()
            .filter_map(|(i, (c, v))| {
                self.field(c, v).map(|f| match f {
                    Field::Count(_) => (count_field_number(i), f),
                    _ => (field_number(i), f),
                })
            })
    }
}

impl Message for Record {
    fn encode_raw(&self, buf: &mut impl BufMut) {
        for (tag, f) in self.fields() {
            match f {
                Field::Double(x) => double::encode(tag, &x, buf),
                Field::Count(n) => sint64::encode(tag, &n, buf),
                Field::Flag => pbool::encode(tag, &true, buf),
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
        let (i, counted) = column_of(tag);
        let encoder = self.encoder;
        let (Some(c), Some(field)) = (COLUMNS.get(i), self.sample.fields_mut().into_iter().nth(i))
        else {
            // A column of a newer writer: skipped, as protobuf readers do.
            return skip_field(wire_type, tag, buf, ctx);
        };
        match (c.stored, field) {
            (Stored::Counts, FieldMut::F64(x)) if counted => {
                let mut n = 0i64;
                sint64::merge(wire_type, &mut n, buf, ctx)?;
                match encoder {
                    Some(e) => *x = e.angle(n),
                    None => self.uncounted = true,
                }
                Ok(())
            }
            // The count field of a column stored otherwise: a newer writer's, skipped as
            // protobuf readers skip unknown fields (read as the column's own, a varint
            // would fail as a float or read as a flag).
            _ if counted => skip_field(wire_type, tag, buf, ctx),
            // The time was a double up to format 3, the readings up to format 4; a reading
            // off the encoder's grid still is one.
            (Stored::F64 | Stored::LogTime | Stored::Counts, FieldMut::F64(x)) => {
                double::merge(wire_type, x, buf, ctx)
            }
            // Up to format 5 these were floats.
            (Stored::Rounded { .. }, FieldMut::F64(x)) if wire_type == WireType::ThirtyTwoBit => {
                let mut y = 0f32;
                float::merge(wire_type, &mut y, buf, ctx)?;
                *x = f64::from(y);
                Ok(())
            }
            (Stored::Rounded { .. }, FieldMut::F64(x)) => double::merge(wire_type, x, buf, ctx),
            (Stored::Bool, FieldMut::Bool(b)) => pbool::merge(wire_type, b, buf, ctx),
            _ => skip_field(wire_type, tag, buf, ctx),
        }
    }

    fn encoded_len(&self) -> usize {
        self.fields()
            .map(|(tag, f)| match f {
                Field::Double(x) => double::encoded_len(tag, &x),
                Field::Count(n) => sint64::encoded_len(tag, &n),
                Field::Flag => pbool::encoded_len(tag, &true),
            })
            .sum()
    }

    fn clear(&mut self) {
        self.sample = Sample::default();
    }
}

/// What a sample reads back as from the log: each value as the log stores it.
pub fn as_logged(s: &Sample) -> Sample {
    let mut out = *s;
    for (c, f) in COLUMNS.iter().zip(out.fields_mut()) {
        if let FieldMut::F64(x) = f {
            *x = c.stored.logged(*x);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A count field (number 1001 + i) for a float column and for a flag column, as a newer
    /// writer might add: the message reads as it does without them.
    #[test]
    fn count_fields_of_columns_stored_otherwise_are_skipped() {
        let index = |name: &str| COLUMNS.iter().position(|c| c.name == name).unwrap();
        let (float, flag) = (index("tau1"), index("degraded"));
        assert!(matches!(COLUMNS[float].stored, Stored::Rounded { .. }));
        assert_eq!(COLUMNS[flag].stored, Stored::Bool);
        let sample = Sample {
            tau1: 0.25,
            p_x: -0.125,
            degraded: false,
            ..Sample::default()
        };
        let mut plain = Vec::new();
        Record {
            sample,
            encoder: None,
            uncounted: false,
        }
        .append_to(&mut plain);
        let mut extended = plain.clone();
        // Varints of 1, which the columns' own decoders would take as a flag or refuse as a
        // float's wire type.
        sint64::encode(count_field_number(float), &-1, &mut extended);
        sint64::encode(count_field_number(flag), &-1, &mut extended);
        let read = |bytes: &[u8]| {
            let mut r = Record::default();
            r.merge(bytes).map(|()| r.sample)
        };
        let expected = read(&plain).unwrap();
        assert_eq!(expected.tau1, 0.25);
        assert_eq!(read(&extended).unwrap(), expected);
    }
}

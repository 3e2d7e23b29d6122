//! The run record: one sample per control tick, its columns defined once.
//!
//! The `record!` invocation below is the only list of the record's columns. It generates
//! the per-tick [`Sample`], the column-wise [`Series`] and its `push`, and the [`COLUMNS`]
//! table (name, unit, meaning, type, how the log stores it) from which the log's schema, the log reader and the
//! Python binding's numpy columns are all derived.

use serde::{Deserialize, Serialize};

/// The type of a column's values.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A float64 value.
    F64,
    /// A flag.
    Bool,
}

/// How the log stores a column's values (the in-memory [`Series`] is always f64 or bool).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stored {
    /// Exactly, as a double. (The time was stored so up to log format 3, the encoder
    /// readings up to format 4.)
    F64,
    /// Exactly, as the encoder's whole count (a protobuf `sint64` field of its own, named
    /// `<column>_count`), the angle being `count * 2 pi / encoder_counts` with the run's
    /// `encoder_counts` (in the log's metadata): the encoder readings, which identification
    /// differentiates. A reading off the encoder's grid (a fault's NaN, a run without an
    /// encoder) is stored as a double in the column's own field. A count takes 2 to 4 bytes
    /// where a double takes 8.
    Counts,
    /// As a double rounded to the nearest multiple of `2^exp2` (ties to even; see
    /// [`Stored::logged`]): every other value, each to a resolution far finer than the rig
    /// can tell apart (the constants below say what each is). A power of two keeps the
    /// rounding exact in binary and leaves the double's low bytes zero, which zstd finds:
    /// the record takes about 30 % less than as float32, which logs up to format 5 used (and
    /// which still read, a float field being taken as its value).
    Rounded {
        /// The resolution's exponent: the step is `2^exp2`.
        exp2: i8,
    },
    /// As a flag.
    Bool,
    /// Not in the message: the message's MCAP log time (ns) carries it. The reader gives
    /// back the tick's time `k / control_rate` exactly (the runner's own value) when the log
    /// time is that time's, else the log time (a loop of one's own with irregular ticks gets
    /// its times to the nanosecond). Only the time is stored so (log format 4 on).
    LogTime,
}

impl Stored {
    /// The step a [`Stored::Rounded`] column is stored to.
    pub fn resolution(self) -> Option<f64> {
        match self {
            Self::Rounded { exp2 } => Some(2f64.powi(exp2.into())),
            _ => None,
        }
    }

    /// `x` as the log stores it (and the reader gives it back): rounded for a
    /// [`Stored::Rounded`] column, else unchanged. A value too large to round (past
    /// `2^exp2 * f64::MAX`) is kept; so are NaN and the infinities.
    pub fn logged(self, x: f64) -> f64 {
        match self.resolution() {
            // The step is a power of two: the division and product are exact.
            Some(q) if (x / q).is_finite() => (x / q).round_ties_even() * q,
            _ => x,
        }
    }
}

// The resolutions of the rounded columns, each against what the rig resolves.
/// Angles: 2^-20 rad (0.95 µrad), 1/200 of a 32,000-count encoder's count.
const ANGLE: Stored = Stored::Rounded { exp2: -20 };
/// Rates: 2^-12 rad/s (0.24 mrad/s), 1/320 of one count a tick at 400 Hz.
const RATE: Stored = Stored::Rounded { exp2: -12 };
/// Torques: 2^-18 N m (3.8 µN m), 1/262,144 of the paper's 1 N m motors.
const TORQUE: Stored = Stored::Rounded { exp2: -18 };
/// Positions of P: 2^-24 m (60 nm), 1/150 of the circle's tracking error under computed
/// torque.
const POSITION: Stored = Stored::Rounded { exp2: -24 };
/// The tracking error and the loop gap: 2^-30 m (0.93 nm).
const SMALL_LENGTH: Stored = Stored::Rounded { exp2: -30 };
/// Forces at P: 2^-10 N (0.98 mN).
const FORCE: Stored = Stored::Rounded { exp2: -10 };
/// Whole-number codes: exactly.
const CODE: Stored = Stored::Rounded { exp2: 0 };
const COUNTS: Stored = Stored::Counts;
const FLAG: Stored = Stored::Bool;
const LOG_TIME: Stored = Stored::LogTime;

/// One column of the record.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Column {
    /// Field name, as in [`Sample`], [`Series`], the log and Python.
    pub name: &'static str,
    /// SI unit (`""` for flags and dimensionless values).
    pub unit: &'static str,
    /// What the column holds.
    pub doc: &'static str,
    /// The type of its values.
    pub kind: Kind,
    /// How the log stores them.
    pub stored: Stored,
}

/// A column's values, moved out of a [`Series`].
#[derive(Debug, Clone, PartialEq)]
pub enum Values {
    /// Float64 values.
    F64(Vec<f64>),
    /// Flags.
    Bool(Vec<bool>),
}

impl From<Vec<f64>> for Values {
    fn from(v: Vec<f64>) -> Self {
        Self::F64(v)
    }
}

impl From<Vec<bool>> for Values {
    fn from(v: Vec<bool>) -> Self {
        Self::Bool(v)
    }
}

/// One value of a sample's column, by reference (see [`Sample::fields_mut`]).
#[derive(Debug)]
pub enum FieldMut<'a> {
    /// A float64 column.
    F64(&'a mut f64),
    /// A flag.
    Bool(&'a mut bool),
}

impl<'a> From<&'a mut f64> for FieldMut<'a> {
    fn from(v: &'a mut f64) -> Self {
        Self::F64(v)
    }
}

impl<'a> From<&'a mut bool> for FieldMut<'a> {
    fn from(v: &'a mut bool) -> Self {
        Self::Bool(v)
    }
}

/// One value of a sample's column (see [`Sample::values`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Scalar {
    /// A float64 value.
    F64(f64),
    /// A flag.
    Bool(bool),
}

impl From<f64> for Scalar {
    fn from(v: f64) -> Self {
        Self::F64(v)
    }
}

impl From<bool> for Scalar {
    fn from(v: bool) -> Self {
        Self::Bool(v)
    }
}

trait KindOf {
    const KIND: Kind;
}

impl KindOf for f64 {
    const KIND: Kind = Kind::F64;
}

impl KindOf for bool {
    const KIND: Kind = Kind::Bool;
}

macro_rules! record {
    ($( $(#[doc = $doc:literal])+ $name:ident: $ty:ty => $store:expr, $unit:literal; )+) => {
        /// One control tick's record, taken at the tick (before its torque is applied).
        /// Angles in rad, rates in rad/s, torques in N m, positions in m, forces in N; joints
        /// numbered as in the paper (1 and 3 active, 2 and 4 passive). A column missing from
        /// an older log reads as its default (0, false).
        #[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
        #[serde(default)]
        pub struct Sample {
            $( $(#[doc = $doc])+ pub $name: $ty, )+
        }

        impl Sample {
            /// The values in [`COLUMNS`] order.
            pub fn values(&self) -> [Scalar; COLUMNS.len()] {
                [$( Scalar::from(self.$name) ),+]
            }

            /// The fields in [`COLUMNS`] order, to set by column index.
            pub fn fields_mut(&mut self) -> [FieldMut<'_>; COLUMNS.len()] {
                [$( FieldMut::from(&mut self.$name) ),+]
            }
        }

        /// One [`Sample`] per control tick, column by column (see [`COLUMNS`]).
        #[derive(Debug, Clone, Default, PartialEq)]
        pub struct Series {
            $( $(#[doc = $doc])+ pub $name: Vec<$ty>, )+
        }

        impl Series {
            /// Appends one tick.
            pub fn push(&mut self, s: &Sample) {
                $( self.$name.push(s.$name); )+
            }

            /// The sample at tick `i`, if there is one.
            pub fn get(&self, i: usize) -> Option<Sample> {
                Some(Sample { $( $name: *self.$name.get(i)?, )+ })
            }

            /// The columns in [`COLUMNS`] order, each with its values.
            pub fn into_columns(self) -> Vec<(&'static Column, Values)> {
                COLUMNS.iter().zip([$( Values::from(self.$name) ),+]).collect()
            }
        }

        /// The record's columns, in order: name, unit, meaning and type.
        pub const COLUMNS: &[Column] = &[
            $( Column {
                name: stringify!($name),
                unit: $unit,
                doc: concat!($($doc),+).trim_ascii(),
                kind: <$ty as KindOf>::KIND,
                stored: $store,
            }, )+
        ];
    };
}

record! {
    /// Simulated time, s.
    t: f64 => LOG_TIME, "s";
    /// θ1 (active, at A), unwrapped.
    theta1: f64 => ANGLE, "rad";
    /// θ3 (active, at C), unwrapped.
    theta3: f64 => ANGLE, "rad";
    /// θ2 (passive, link 2 relative to link 1), wrapped to (-π, π].
    theta2: f64 => ANGLE, "rad";
    /// θ4 (passive, link 4 relative to link 3), wrapped to (-π, π].
    theta4: f64 => ANGLE, "rad";
    /// θ1 as the controller read it (the encoder's reading: quantized, less its zero offset).
    theta1_meas: f64 => COUNTS, "rad";
    /// θ3 as the controller read it.
    theta3_meas: f64 => COUNTS, "rad";
    /// True θ̇1.
    omega1: f64 => RATE, "rad/s";
    /// True θ̇3.
    omega3: f64 => RATE, "rad/s";
    /// θ̇1 as the controller estimated it.
    omega1_est: f64 => RATE, "rad/s";
    /// θ̇3 as the controller estimated it.
    omega3_est: f64 => RATE, "rad/s";
    /// Torque the law asked for at A, before saturation.
    tau1_cmd: f64 => TORQUE, "N m";
    /// Torque the law asked for at C, before saturation.
    tau3_cmd: f64 => TORQUE, "N m";
    /// Torque applied at A (saturated), held until the next tick.
    tau1: f64 => TORQUE, "N m";
    /// Torque applied at C (saturated), held until the next tick.
    tau3: f64 => TORQUE, "N m";
    /// Desired P, x.
    pd_x: f64 => POSITION, "m";
    /// Desired P, y.
    pd_y: f64 => POSITION, "m";
    /// Actual P (midpoint of the two chains' tips), x.
    p_x: f64 => POSITION, "m";
    /// Actual P, y.
    p_y: f64 => POSITION, "m";
    /// Tracking error |P_d - P|.
    error: f64 => SMALL_LENGTH, "m";
    /// The law fell back to its degraded form (near a singularity).
    degraded: bool => FLAG, "";
    /// The motor at A saturated.
    saturated1: bool => FLAG, "";
    /// The motor at C saturated.
    saturated3: bool => FLAG, "";
    /// Loop-closure gap at P (distance between the chains' tips).
    gap: f64 => SMALL_LENGTH, "m";
    /// Force from outside acting on P (the scenario's force field), x, held over the tick.
    f_ext_x: f64 => FORCE, "N";
    /// Force from outside acting on P, y.
    f_ext_y: f64 => FORCE, "N";
    /// Static force the applied torques exert at P on the model, `J⁻ᵀ τ`, x (zero near a
    /// type I singularity).
    f_cmd_x: f64 => FORCE, "N";
    /// Static force of the applied torques at P, y.
    f_cmd_y: f64 => FORCE, "N";
    /// Outside force on P estimated from the torques and the observer's acceleration
    /// (`FiveBar::estimate_force`), x: unfiltered, a count's jump in acceleration shows.
    f_est_x: f64 => FORCE, "N";
    /// Estimated outside force on P, y.
    f_est_y: f64 => FORCE, "N";
    /// An injected fault (`Scenario::faults`) is active at this tick.
    fault_active: bool => FLAG, "";
    /// The tick refused its input (e.g. a NaN reading) and commanded zero torque.
    tick_error: bool => FLAG, "";
    /// The supervisor's mode after the tick: 0 normal (or no supervisor), 1 safe (damping
    /// only), 2 stopped (zero torque, latched), 3 blind (a stale joint run on the path's
    /// feed-forward) (`fivebar_core::SupervisorMode::code`).
    supervisor_mode: f64 => CODE, "";
    /// The fault the supervisor detected at this tick: 0 none, 1 angle jump, 2 stale
    /// reading, 3 tracking error, 4 saturation (`fivebar_core::Fault::code`).
    supervisor_event: f64 => CODE, "";
}

impl Series {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rounding to a column's step: to the nearest multiple, halves to the even one, and a
    /// value that has no nearest multiple in f64 (too large, NaN, infinite) left as it is.
    #[test]
    fn rounded_columns_round_to_the_nearest_multiple_of_their_step() {
        let stored = Stored::Rounded { exp2: -20 };
        let q = 1.0 / 1_048_576.0;
        assert_eq!(stored.resolution(), Some(q));
        assert_eq!(stored.logged(3.4 * q), 3.0 * q);
        assert_eq!(stored.logged(-3.6 * q), -4.0 * q);
        assert_eq!(stored.logged(2.5 * q), 2.0 * q);
        assert_eq!(stored.logged(3.5 * q), 4.0 * q);
        assert_eq!(
            stored.logged(0.1),
            (0.1f64 * 1_048_576.0).round() / 1_048_576.0
        );
        assert_eq!(stored.logged(f64::MAX), f64::MAX);
        assert_eq!(stored.logged(f64::NEG_INFINITY), f64::NEG_INFINITY);
        assert!(stored.logged(f64::NAN).is_nan());
        assert_eq!(Stored::Rounded { exp2: 0 }.logged(2.0), 2.0);
        for other in [Stored::F64, Stored::Counts, Stored::Bool, Stored::LogTime] {
            assert_eq!(other.resolution(), None);
            assert_eq!(other.logged(0.1), 0.1);
        }
        // Every value column of the record is rounded, every one a power of two's step.
        for c in COLUMNS.iter().filter(|c| c.kind == Kind::F64) {
            match c.stored {
                Stored::Rounded { exp2 } => assert!((-40..=0).contains(&exp2), "{}", c.name),
                Stored::Counts | Stored::LogTime => {}
                other => panic!("{}: {other:?}", c.name),
            }
        }
    }
}

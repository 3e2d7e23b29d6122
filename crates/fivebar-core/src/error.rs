//! The crate's one error type.

use core::fmt;

/// Which singularity a configuration is too close to (docs/conventions.md, "Singularities").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[cfg_attr(feature = "serde", serde(into = "&'static str"))]
pub enum SingularityKind {
    /// Type I (serial) in the right chain: link 2 stretched or folded on link 1, `sin θ2 = 0`.
    TypeIRight,
    /// Type I (serial) in the left chain: link 4 stretched or folded on link 3, `sin θ4 = 0`.
    TypeILeft,
    /// Type II (parallel): links 2 and 4 aligned, `sin((θ3+θ4)-(θ1+θ2)) = 0`.
    TypeII,
}

impl SingularityKind {
    /// Every kind, in the order of [`crate::Singularity`]'s fields.
    pub const ALL: [Self; 3] = [Self::TypeIRight, Self::TypeILeft, Self::TypeII];

    /// A name for programs (bindings, logs): `"type1_right"`, `"type1_left"` or `"type2"`, the
    /// field of [`crate::Singularity`] that measures it.
    pub fn name(self) -> &'static str {
        match self {
            Self::TypeIRight => "type1_right",
            Self::TypeILeft => "type1_left",
            Self::TypeII => "type2",
        }
    }
}

impl From<SingularityKind> for &'static str {
    /// The kind's [`SingularityKind::name`].
    fn from(kind: SingularityKind) -> Self {
        kind.name()
    }
}

impl fmt::Display for SingularityKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::TypeIRight => "type I (right chain, |sin theta2|)",
            Self::TypeILeft => "type I (left chain, |sin theta4|)",
            Self::TypeII => "type II (links 2 and 4 aligned, |sin(phi4 - phi2)|)",
        })
    }
}

/// Why a trajectory was refused before it started (see [`crate::JointTrajectory::new`]).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
// Tagged by `cause`, its `name`, as `Error::PathRefused` shows it.
#[cfg_attr(feature = "serde", serde(tag = "cause", rename_all = "snake_case"))]
#[non_exhaustive]
pub enum PathCause {
    /// The point lies outside the workspace of the working mode.
    Unreachable,
    /// A singularity measure fell below the path's margin.
    Singular {
        /// Which singularity.
        kind: SingularityKind,
        /// The measure at the offending time (dimensionless).
        measure: f64,
        /// The margin it fell below.
        margin: f64,
    },
    /// The assembly mode at this time differs from the one at the start: the path would
    /// need to pass through a type II singularity.
    AssemblyChange,
    /// The trajectory produced a non-finite point.
    NonFinite,
    /// The working mode (elbow signs) at this time differs from the one the path must keep.
    ModeChange,
    /// The inverse-dynamics torque of a motor exceeds the share of its limit the path may
    /// use (the rest is left for feedback).
    TorqueLimit {
        /// Which motor: 0 at A (θ1), 1 at C (θ3) ([`motor_name`]).
        #[cfg_attr(feature = "serde", serde(serialize_with = "serialize_motor"))]
        motor: u8,
        /// The torque the motion needs at that time, N m.
        torque: f64,
        /// The most the path may ask of that motor, N m.
        allowed: f64,
    },
}

impl PathCause {
    /// A name for programs (bindings, logs): `"unreachable"`, `"singular"`,
    /// `"assembly_change"`, `"non_finite"`, `"mode_change"` or `"torque_limit"`.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Unreachable => "unreachable",
            Self::Singular { .. } => "singular",
            Self::AssemblyChange => "assembly_change",
            Self::NonFinite => "non_finite",
            Self::ModeChange => "mode_change",
            Self::TorqueLimit { .. } => "torque_limit",
        }
    }
}

/// The name of motor 0 (at A, θ1) or 1 (at C, θ3), as messages and the serde form of an
/// error's `motor` give it: `"A"` or `"C"`.
pub fn motor_name(motor: u8) -> &'static str {
    if motor == 0 { "A" } else { "C" }
}

#[cfg(feature = "serde")]
fn serialize_motor<S: serde::Serializer>(motor: &u8, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(motor_name(*motor))
}

/// Everything that can go wrong in `fivebar-core`. Numerical failure is a value, never a panic.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[non_exhaustive]
pub enum Error {
    /// An input (angle, velocity, point, torque, time) was NaN or infinite.
    NonFinite {
        /// Which input.
        what: &'static str,
    },
    /// A parameter is outside its valid range (docs/conventions.md, "Valid values").
    InvalidParameter {
        /// Which parameter, e.g. `"l1"`, `"m3"`, `"margin"`.
        name: &'static str,
        /// What the valid range is, e.g. `"> 0"`.
        expected: &'static str,
        /// The value given.
        value: f64,
    },
    /// The link lengths can never close the loop, whatever the motor angles.
    ImpossibleGeometry,
    /// The point is outside the workspace (inverse kinematics), or the two chains cannot
    /// meet for these motor angles (forward kinematics).
    Unreachable,
    /// The configuration is closer to a singularity than the margin allows.
    Singular {
        /// Which singularity.
        kind: SingularityKind,
        /// The measure (dimensionless, in `[0, 1]`).
        measure: f64,
        /// The margin it fell below.
        margin: f64,
    },
    /// A trajectory was refused up front: the first time at which it fails, and why.
    PathRefused {
        /// The first offending time in seconds from the start of the trajectory.
        time: f64,
        /// What is wrong at that time.
        cause: PathCause,
    },
    /// No physically consistent rig (masses > 0, inertias, rotor inertia and friction >= 0)
    /// with the prior's geometry has these base parameters; names the one to look at.
    Infeasible {
        /// Which base parameter, e.g. `"ZZ1R"`, `"FV1"` (see `BaseSet::names`).
        name: &'static str,
        /// Its value (SI units).
        value: f64,
    },
    /// Homing found no hard stop: the motor approached for longer than the timeout without
    /// stalling (see [`crate::Homing`]).
    HomingTimeout {
        /// Which motor: 0 for A (θ1), 1 for C (θ3) ([`motor_name`]).
        #[cfg_attr(feature = "serde", serde(serialize_with = "serialize_motor"))]
        motor: u8,
        /// Seconds it approached.
        elapsed: f64,
    },
}

/// A number as messages show it: as Rust writes it (`0.5`, `-3`, `NaN`), but in exponent
/// form where that is shorter than its digits (`1e200`, not 201 digits; `1.5e-9`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shown(pub f64);

impl fmt::Display for Shown {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v = self.0;
        // Below 1e16 an integer's digits are exact and few; below 1e-5 the zeros dominate.
        if v.is_finite() && v != 0.0 && !(1e-5..1e16).contains(&v.abs()) {
            write!(f, "{v:e}")
        } else {
            write!(f, "{v}")
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::NonFinite { what } => write!(f, "{what} is not finite (NaN or infinite)"),
            Self::InvalidParameter {
                name,
                expected,
                value,
            } => write!(
                f,
                "parameter {name} = {} is invalid: expected {expected}",
                Shown(value)
            ),
            Self::ImpossibleGeometry => f.write_str(
                "impossible geometry: the two chains can never meet for any motor angles",
            ),
            Self::Unreachable => f.write_str("point is outside the workspace (unreachable)"),
            Self::Singular {
                kind,
                measure,
                margin,
            } => write!(
                f,
                "configuration is singular: {kind} measure {measure:.3e} is below the margin {margin:.3e}"
            ),
            Self::PathRefused { time, cause } => {
                write!(f, "trajectory refused at t = {time:.4} s: ")?;
                match cause {
                    PathCause::Unreachable => f.write_str("the point is unreachable"),
                    PathCause::Singular {
                        kind,
                        measure,
                        margin,
                    } => write!(
                        f,
                        "{kind} measure {measure:.3e} is below the margin {margin:.3e}"
                    ),
                    PathCause::AssemblyChange => f.write_str(
                        "the assembly mode changes (the path crosses a type II singularity)",
                    ),
                    PathCause::NonFinite => f.write_str("the trajectory is not finite"),
                    PathCause::ModeChange => {
                        f.write_str("the working mode differs from the one the path must keep")
                    }
                    PathCause::TorqueLimit {
                        motor,
                        torque,
                        allowed,
                    } => write!(
                        f,
                        "motor {} needs {torque:.4} N m, more than the {allowed:.4} N m allowed",
                        motor_name(motor)
                    ),
                }
            }
            Self::Infeasible { name, value } => write!(
                f,
                "base parameter {name} = {value:.6e} admits no physically consistent rig \
                 (masses > 0, inertias, rotor inertia and friction >= 0) with this geometry"
            ),
            Self::HomingTimeout { motor, elapsed } => write!(
                f,
                "homing timed out: motor {} found no hard stop in {elapsed:.2} s",
                motor_name(motor)
            ),
        }
    }
}

impl core::error::Error for Error {}

//! The crate's error type.

use std::fmt;
use std::path::PathBuf;

/// Everything that can go wrong in a simulation run.
#[derive(Debug)]
#[non_exhaustive]
pub enum SimError {
    /// The core refused something (a parameter, a trajectory, a controller setting).
    Core(fivebar_core::Error),
    /// A scenario setting outside its valid range.
    InvalidScenario {
        /// Which setting, e.g. `"control_rate"`.
        name: &'static str,
        /// What it must be.
        expected: &'static str,
        /// The value given.
        value: f64,
    },
    /// The log file could not be created or written.
    Log {
        /// The file.
        path: PathBuf,
        /// What failed: the I/O, MCAP or encoding error (also as [`std::error::Error::source`]).
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// A log being read is not one this crate wrote, or of a format it cannot read.
    LogFormat {
        /// What is wrong.
        message: String,
    },
    /// A log being read is damaged before its end: a chunk whose CRC does not match, or one
    /// that does not decompress or parse, with more of the file after it. (A log that merely
    /// stops part way, as a killed run's does, is not corrupt: its complete chunks read.)
    LogCorrupt {
        /// Record messages read before the damaged chunk (every one of them intact: a chunk's
        /// CRC is checked before its messages are read).
        ticks_read: usize,
        /// The MCAP reader's error.
        source: mcap::McapError,
    },
    /// The plant left the model's validity: its loop opened or its state is not finite.
    PlantDiverged {
        /// Simulated time, s.
        time: f64,
        /// Loop-closure gap at P at that time, m.
        gap: f64,
    },
    /// The run was stopped by its progress callback; a log, if any, was closed cleanly.
    Aborted {
        /// Simulated time reached, s.
        time: f64,
    },
    /// Identification from a run's record failed (see [`fivebar_fit::IdentifyError`]).
    Identify(fivebar_fit::IdentifyError),
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Core(e) => write!(f, "{e}"),
            Self::InvalidScenario {
                name,
                expected,
                value,
            } => write!(
                f,
                "scenario setting {name} = {} is invalid: expected {expected}",
                fivebar_core::Shown(*value)
            ),
            Self::Log { path, source } => {
                write!(f, "MCAP log {}: {source}", path.display())
            }
            Self::LogFormat { message } => write!(f, "unreadable MCAP log: {message}"),
            Self::LogCorrupt { ticks_read, source } => write!(
                f,
                "corrupt MCAP log: damaged after {ticks_read} intact record messages, with more \
                 of the file after the damage ({source})"
            ),
            Self::PlantDiverged { time, gap } => write!(
                f,
                "the plant diverged at t = {time:.4} s (loop gap at P {gap:.3e} m)"
            ),
            Self::Aborted { time } => write!(f, "run aborted at t = {time:.4} s"),
            Self::Identify(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for SimError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::Core(e) => Some(e),
            Self::Identify(e) => Some(e),
            Self::Log { source, .. } => Some(source.as_ref()),
            Self::LogCorrupt { source, .. } => Some(source),
            _ => None,
        }
    }
}

impl SimError {
    /// A setting refused by one of the core's checks (`fivebar_core::positive` and its
    /// kind), as [`SimError::InvalidScenario`]: the simulator's settings are checked as the
    /// core's are, by the same functions.
    pub(crate) fn setting<T>(r: Result<T, fivebar_core::Error>) -> Result<T, SimError> {
        r.map_err(|e| match e {
            fivebar_core::Error::InvalidParameter {
                name,
                expected,
                value,
            } => Self::InvalidScenario {
                name,
                expected,
                value,
            },
            other => Self::Core(other),
        })
    }
}

impl From<fivebar_core::Error> for SimError {
    fn from(e: fivebar_core::Error) -> Self {
        Self::Core(e)
    }
}

//! Identification from a run's log: what a user has of a run (the control instants, the
//! encoder readings, the applied torques) taken from the record, fed to
//! [`fivebar_fit::identify`].

use fivebar_core::{Assembly, FiveBar};
use fivebar_fit::{Identification, IdentifyOptions, identify_with};

use crate::record::Series;
use crate::{SimError, log::read_log};

/// Identifies the base parameters of `model`'s rig from a run's series: the instants `t`,
/// the readings `theta1_meas`/`theta3_meas` and the applied (held) torques `tau1`/`tau3`.
/// The plant's true angles and rates, which a real rig does not have, are not used.
pub fn identify_series(
    series: &Series,
    model: &FiveBar<f64>,
    assembly: Assembly,
    friction: bool,
    options: &IdentifyOptions,
) -> Result<Identification, SimError> {
    let theta: Vec<[f64; 2]> = series
        .theta1_meas
        .iter()
        .zip(&series.theta3_meas)
        .map(|(a, b)| [*a, *b])
        .collect();
    let tau: Vec<[f64; 2]> = series
        .tau1
        .iter()
        .zip(&series.tau3)
        .map(|(a, b)| [*a, *b])
        .collect();
    identify_with(&series.t, &theta, &tau, model, assembly, friction, options)
        .map_err(SimError::Identify)
}

/// [`identify_series`] on the series of an MCAP log as [`crate::run`] writes it (also one
/// cut short: its complete chunks are used).
pub fn identify_log(
    bytes: &[u8],
    model: &FiveBar<f64>,
    assembly: Assembly,
    friction: bool,
    options: &IdentifyOptions,
) -> Result<Identification, SimError> {
    let log = read_log(bytes)?;
    identify_series(&log.series, model, assembly, friction, options)
}

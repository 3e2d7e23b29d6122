//! The paper's experiment, and the settings the project runs it with: defined once here for
//! the simulator, the firmware, the examples and the Python module.
//!
//! The experiment: the 0.1 m circle at 0.3142 m/s ([`crate::Circle::paper`]) on the default
//! rig ([`crate::Params::default_rig`]), 400 Hz control, 1 N m motors, 32,000-count
//! encoders. The tuned settings are those `fivebar-sim` found best on its plant (its crate
//! docs, "Gains").

/// The paper's control rate, Hz.
pub const CONTROL_RATE: f64 = 400.0;

/// The paper's control period, s: 1 / [`CONTROL_RATE`].
pub const CONTROL_PERIOD: f64 = 1.0 / CONTROL_RATE;

/// The paper's motors' torque limit, N m.
pub const TORQUE_LIMIT: f64 = 1.0;

/// The paper's encoders, counts per revolution.
pub const ENCODER_COUNTS: u32 = 32_000;

/// Computed torque's outer loop as tuned on the default rig: natural frequency ωn, rad/s
/// (`Kp = ωn² = 2500`, `Kd = 2 ζ ωn = 100`).
pub const CT_NATURAL_FREQUENCY: f64 = 50.0;

/// Computed torque's outer loop as tuned on the default rig: damping ratio ζ (critical).
pub const CT_DAMPING: f64 = 1.0;

/// The tracking observer's bandwidth as tuned for computed torque on the paper's encoders,
/// Hz ([`crate::TrackingObserver`]).
pub const OBSERVER_BANDWIDTH_HZ: f64 = 100.0;

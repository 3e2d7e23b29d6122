//! The mismatch study's rows and columns (`examples/mismatch.rs`, the README's "When the
//! model is wrong"): each row one change from the paper's experiment on the default rig,
//! each column a controller on the nominal model, or computed torque on a model identified
//! from that row's plant. Here so that the example and the tests that pin its figures build
//! the same scenarios.

use std::fmt;
use std::ops::ControlFlow;

use fivebar_core::{Assembly, BaseVector, FiveBar, FourierSeries, Params, WorkingMode};
use fivebar_fit::{ExcitationOptions, IdentifyOptions, design_excitation};

use crate::{ControllerSpec, CtGains, Progress, Scenario, SimError, TrajectorySpec};
use crate::{VelocityEstimate, identify_series, run_with};

/// Full-speed turns each run scores (one more settles first).
pub const SCORED_TURNS: u32 = 5;

/// Length of the excitation a row's plant runs before identification, s.
pub const EXCITATION_S: f64 = fivebar_fit::EXCITATION_DURATION;

/// The excitation's singularity margin, as in the identify example: at the design's default
/// the path saturates the heavier plants near a type II singularity, which spoils the fit.
pub const EXCITATION_MARGIN: f64 = 0.2;

/// A row: a change made to the paper's scenario (the plant, the sensors or the rates).
pub type Change = fn(&mut Scenario);

/// Scales the mass and inertia of the given links (1-based) of `p` by `factor`.
pub fn heavier(p: &mut Params<f64>, links: &[usize], factor: f64) {
    for &i in links {
        if let Some(l) = p.links.get_mut(i.wrapping_sub(1)) {
            l.mass *= factor;
            l.inertia *= factor;
        }
    }
}

/// The rows of the study, in the table's order: (name, change).
pub fn rows() -> Vec<(&'static str, Change)> {
    vec![
        ("exact model (the paper's experiment)", |_| {}),
        ("payload 0.1 kg at P, unknown", |s| s.plant.payload = 0.1),
        ("payload 0.2 kg at P, unknown", |s| s.plant.payload = 0.2),
        ("distal links 2, 4 +20 % mass and inertia", |s| {
            heavier(&mut s.plant, &[2, 4], 1.2)
        }),
        ("all links +20 %", |s| {
            heavier(&mut s.plant, &[1, 2, 3, 4], 1.2)
        }),
        ("all links -20 %", |s| {
            heavier(&mut s.plant, &[1, 2, 3, 4], 0.8)
        }),
        ("payload 0.2 kg + distal links +20 %", |s| {
            s.plant.payload = 0.2;
            heavier(&mut s.plant, &[2, 4], 1.2);
        }),
        ("viscous friction 0.02 N m s/rad, unknown", |s| {
            s.plant.viscous = [0.02, 0.02].into()
        }),
        ("Coulomb friction 0.03 N m, unknown", |s| {
            s.plant.coulomb = [0.03, 0.03].into()
        }),
        ("encoders 4,096 counts/rev", |s| s.encoder_counts = 4096),
        ("encoders 8,192 counts/rev", |s| s.encoder_counts = 8192),
        ("encoders exact (no quantization)", |s| s.encoder_counts = 0),
        ("control at 200 Hz", |s| {
            s.control_rate = 200.0;
            s.substeps = 10;
        }),
        ("control at 1 kHz", |s| {
            s.control_rate = 1000.0;
            s.substeps = 2;
        }),
    ]
}

/// The change of the row named `name`, if there is one.
pub fn row(name: &str) -> Option<Change> {
    rows().into_iter().find(|(n, _)| *n == name).map(|(_, c)| c)
}

/// What a column runs: a law on the nominal model, or identification then computed torque.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Column {
    /// This law on the nominal rig.
    Law(ControllerSpec),
    /// Computed torque (ωn = 50 rad/s) on the rig identified from the row's plant
    /// ([`identified`]).
    Identified,
}

/// The columns of the study, in the table's order: (header, column).
pub fn columns() -> [(&'static str, Column); 7] {
    [
        ("PD", Column::Law(ControllerSpec::PD)),
        ("PID", Column::Law(ControllerSpec::PID)),
        ("CT wn 50", Column::Law(ControllerSpec::COMPUTED_TORQUE)),
        (
            "CT wn 100",
            Column::Law(ControllerSpec::ComputedTorque(CtGains {
                natural_frequency: 100.0,
                damping: 1.0,
            })),
        ),
        (
            "CT+I",
            Column::Law(ControllerSpec::COMPUTED_TORQUE_INTEGRAL),
        ),
        ("Adaptive CT", Column::Law(ControllerSpec::ADAPTIVE)),
        ("identified CT", Column::Identified),
    ]
}

/// The circle of `change` under a law: the paper's scenario with [`SCORED_TURNS`] scored
/// turns, the law's tuned rate estimate, then the row's change.
pub fn scenario(change: Change, controller: ControllerSpec) -> Scenario {
    let mut s = Scenario::circle(controller, SCORED_TURNS);
    change(&mut s);
    s
}

/// The excitation every row's identification runs, designed on what is known: the nominal
/// rig, its torque limit, [`EXCITATION_S`] long with margin [`EXCITATION_MARGIN`].
pub fn excitation() -> Result<FourierSeries<f64>, MismatchError> {
    let nominal = scenario(|_| {}, ControllerSpec::COMPUTED_TORQUE);
    let rig = FiveBar::new(nominal.model).map_err(MismatchError::Model)?;
    let t = design_excitation(
        &rig,
        EXCITATION_S,
        nominal.torque_limit,
        WorkingMode::OUTWARD,
        Assembly::default(),
        0,
        &ExcitationOptions {
            margin: EXCITATION_MARGIN,
            ..ExcitationOptions::default()
        },
    )
    .map_err(MismatchError::Design)?;
    Ok(*t.series())
}

/// Why [`excitation`] or [`identified`] gave nothing.
#[derive(Debug)]
pub enum MismatchError {
    /// The nominal rig is invalid.
    Model(fivebar_core::Error),
    /// No excitation could be designed on the nominal rig.
    Design(fivebar_fit::ExcitationError),
    /// The excitation run failed (or was stopped by its progress callback).
    Excitation(SimError),
    /// The fit failed.
    Identification(SimError),
    /// The identified base parameters admit no physically consistent rig.
    NoConsistentRig(fivebar_core::Error),
}

impl fmt::Display for MismatchError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Model(e) => write!(f, "invalid nominal rig: {e}"),
            Self::Design(e) => write!(f, "cannot design the excitation: {e}"),
            Self::Excitation(e) => write!(f, "excitation failed: {e}"),
            Self::Identification(e) => write!(f, "identification failed: {e}"),
            Self::NoConsistentRig(e) => write!(f, "no consistent rig: {e}"),
        }
    }
}

impl std::error::Error for MismatchError {}

/// Excites the plant of `s` (its sensors and rates too) with `series` under computed torque
/// on the nominal model, identifies the base parameters with friction from the record, and
/// returns `s` with the identified rig as its model. `progress` is called after every tick
/// of the excitation, as by [`run_with`].
pub fn identified(
    s: &Scenario,
    series: FourierSeries<f64>,
    progress: &mut dyn FnMut(&Progress) -> ControlFlow<()>,
) -> Result<Scenario, MismatchError> {
    let assembly = Assembly::default();
    let mut excite = s.with_trajectory(TrajectorySpec::Excitation { series, assembly });
    excite.controller = ControllerSpec::COMPUTED_TORQUE;
    excite.velocity = VelocityEstimate::tuned_for(&excite.controller);
    let run = run_with(&excite, None, progress).map_err(MismatchError::Excitation)?;
    let nominal = FiveBar::new(s.model).map_err(MismatchError::Model)?;
    let id = identify_series(
        &run.series,
        &nominal,
        assembly,
        true,
        &IdentifyOptions::default(),
    )
    .map_err(MismatchError::Identification)?;
    // A plant without friction comes out with friction estimates a little either side of
    // zero; no rig has a negative one, so those are set to zero before the rig is built.
    let friction = id.base_set.index("FV1").unwrap_or(usize::MAX);
    let mut phi = BaseVector::zeros();
    for (i, (x, v)) in phi.iter_mut().zip(&id.base_parameters).enumerate() {
        *x = if i >= friction { v.max(0.0) } else { *v };
    }
    let rig = FiveBar::from_base_parameters(&nominal, id.base_set, &phi)
        .map_err(MismatchError::NoConsistentRig)?;
    Ok(Scenario {
        model: *rig.params(),
        ..*s
    })
}

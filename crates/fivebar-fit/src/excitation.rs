//! Design of exciting trajectories: the Fourier coefficients of a [`FourierTrajectory`] that
//! make the stacked base regressor as well conditioned as the rig's limits allow.
//!
//! The identification solves `τ = Y φ` in least squares over a run; its sensitivity to
//! noise is the condition number of the stacked regressor `Y` (rows: the samples, columns:
//! the base parameters). Columns are scaled to unit norm first, so that the units of the
//! parameters (kg m², N m s/rad...) do not count as ill-conditioning: the figure is that of
//! the equilibrated problem the identification effectively solves.
//!
//! The search is a seeded random search over coefficient directions, each scaled down until
//! the core's check passes, then a local refinement by random perturbations with a
//! shrinking step (accepting only improvements that still pass). The check during the
//! search samples every [`ExcitationOptions::search_step`]; the result is checked once more
//! at the fine step and shrunk slightly if that fails.

use std::f64::consts::TAU;
use std::fmt;

use fivebar_core::nalgebra::{DMatrix, Vector2};
use fivebar_core::{
    Assembly, BaseSet, Error, ExcitationCheck, FiveBar, FourierSeries, FourierTrajectory,
    JointPath, MAX_HARMONICS, WorkingMode, positive,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Settings of [`design_excitation`]. `Default` gives the documented values.
#[derive(Debug, Clone, PartialEq)]
pub struct ExcitationOptions {
    /// Harmonics per joint, 1..=[`MAX_HARMONICS`]. Default 5.
    pub harmonics: usize,
    /// Base period, s; `None` picks the one closest to [`ExcitationOptions::PERIOD`] that
    /// fits a whole number of times between the fades.
    pub period: Option<f64>,
    /// Fade in and out, s; `None`: 2 s, at most a quarter of the duration.
    pub fade: Option<f64>,
    /// Where P rests at the start and end, m; `None`: the point where both chains are at
    /// mid-reach ([`workspace_centre`]).
    pub centre: Option<Vector2<f64>>,
    /// Singularity margin of the path (dimensionless). Default
    /// [`ExcitationCheck::DEFAULT_MARGIN`].
    pub margin: f64,
    /// Share of the torque limit the motion may use. Default
    /// [`ExcitationCheck::DEFAULT_TORQUE_SHARE`] (60 %).
    pub torque_share: f64,
    /// Fine check step of the result, s. Default [`ExcitationCheck::DEFAULT_STEP`].
    pub step: f64,
    /// Coarser check step during the search, s. Default 4 ms.
    pub search_step: f64,
    /// Whether the friction columns count in the condition number (they do when the
    /// identification estimates friction). Default true.
    pub friction: bool,
    /// Random directions tried. Default 60.
    pub candidates: usize,
    /// Local refinement steps. Default 240.
    pub refinements: usize,
    /// Time samples of the stacked regressor. Default 400.
    pub samples: usize,
    /// Largest coefficient of the first harmonic in a random direction, rad (harmonic `l`
    /// gets `1/l` of it). Default 0.5.
    pub amplitude: f64,
}

impl ExcitationOptions {
    /// The base period aimed at by default, s: slow enough that five harmonics stay within
    /// the motors of a desktop rig, fast enough for several periods in a 20 s run.
    pub const PERIOD: f64 = 5.0;
    /// The longest default fade, s.
    pub const FADE: f64 = 2.0;
}

impl Default for ExcitationOptions {
    fn default() -> Self {
        Self {
            harmonics: MAX_HARMONICS,
            period: None,
            fade: None,
            centre: None,
            margin: ExcitationCheck::<f64>::DEFAULT_MARGIN,
            torque_share: ExcitationCheck::<f64>::DEFAULT_TORQUE_SHARE,
            step: ExcitationCheck::<f64>::DEFAULT_STEP,
            search_step: 4e-3,
            friction: true,
            candidates: 60,
            refinements: 240,
            samples: 400,
            amplitude: 0.5,
        }
    }
}

/// Why no excitation could be designed.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum ExcitationError {
    /// An option or argument is out of range.
    InvalidOption {
        /// Which, e.g. `"duration"`, `"harmonics"`.
        name: &'static str,
        /// The valid range.
        expected: &'static str,
        /// The value given.
        value: f64,
    },
    /// The rest point cannot be placed: no mid-reach point, or inverse kinematics fails
    /// there in the mode asked for.
    NoRestPoint(Error),
    /// Not one candidate passed the check, even shrunk: the limits leave no room to move
    /// (e.g. a torque limit far below what the rig needs to move at this period).
    NoFeasibleTrajectory {
        /// Candidates tried.
        tried: usize,
        /// The last refusal.
        last: Error,
    },
}

impl fmt::Display for ExcitationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::InvalidOption {
                name,
                expected,
                value,
            } => write!(
                f,
                "{name} = {} is invalid: expected {expected}",
                fivebar_core::Shown(*value)
            ),
            Self::NoRestPoint(e) => write!(f, "no rest point for the excitation: {e}"),
            Self::NoFeasibleTrajectory { tried, last } => write!(
                f,
                "no excitation trajectory passed the check in {tried} candidates (last: {last})"
            ),
        }
    }
}

impl std::error::Error for ExcitationError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::NoRestPoint(e) | Self::NoFeasibleTrajectory { last: e, .. } => Some(e),
            Self::InvalidOption { .. } => None,
        }
    }
}

/// The point where both chains are at mid-reach: `|P - A| = max(l1, l2)` and
/// `|P - C| = max(l3, l4)` (the middle of each chain's annulus `[|la - lb|, la + lb]`), on
/// the far side of the base. On the default rig (0, 0.239), next to the centre (0, 0.25) of
/// the paper's circle.
///
/// Errors: [`Error::Unreachable`] when the two circles do not meet.
pub fn workspace_centre(rig: &FiveBar<f64>) -> Result<Vector2<f64>, Error> {
    let p = rig.params();
    let (ra, rc) = (p.l1.max(p.l2), p.l3.max(p.l4));
    let (a, c) = (rig.a(), rig.c());
    let u = c - a;
    let dist = u.norm();
    if dist == 0.0 {
        // Coaxial motors: straight ahead at the common radius, if they agree.
        return if (ra - rc).abs() < 1e-12 {
            Ok(a + Vector2::new(0.0, ra))
        } else {
            Err(Error::Unreachable)
        };
    }
    let along = (ra * ra - rc * rc + dist * dist) / (2.0 * dist);
    let h2 = ra * ra - along * along;
    if h2 < 0.0 || !h2.is_finite() {
        return Err(Error::Unreachable);
    }
    let e = u / dist;
    // The normal pointing away from the base (+y for A right of C).
    let n = Vector2::new(-e.y, e.x);
    let n = if n.y < 0.0 { -n } else { n };
    Ok(a + e * along + n * h2.sqrt())
}

/// The condition number of the stacked, column-scaled base regressor in `set` over `path`,
/// sampled at `samples` evenly spaced times (both ends included). Columns that are zero
/// over the whole path make it infinite.
///
/// Errors: a sample the core refuses (the path was checked at another step).
pub fn condition_number(
    rig: &FiveBar<f64>,
    path: &impl JointPath<f64>,
    set: BaseSet,
    samples: usize,
) -> Result<f64, Error> {
    let k = set.k();
    let n = samples.max(2);
    let mut y = DMatrix::<f64>::zeros(2 * n, k);
    let dur = path.duration();
    for i in 0..n {
        let t = dur * i as f64 / (n - 1) as f64;
        let j = path.sample(t)?;
        let q = rig.forward_kinematics(j.theta, path.assembly())?;
        let row = rig.base_regressor(set, &q, j.omega, j.alpha)?;
        for r in 0..2 {
            for col in 0..k {
                y[(2 * i + r, col)] = row[(r, col)];
            }
        }
    }
    Ok(scaled_condition(y))
}

/// Condition number after scaling every column to unit norm.
fn scaled_condition(mut y: DMatrix<f64>) -> f64 {
    for mut col in y.column_iter_mut() {
        let norm = col.norm();
        if norm == 0.0 || !norm.is_finite() {
            return f64::INFINITY;
        }
        col /= norm;
    }
    let sv = y.singular_values();
    let (max, min) = (sv.max(), sv.min());
    if min > 0.0 { max / min } else { f64::INFINITY }
}

/// The coefficients the search moves: `[sin; cos]` per harmonic and joint.
type Coefficients = Vec<f64>;

/// Fills a series' coefficients from a flat vector (`harmonics` x 2 joints x sin/cos).
fn with_coefficients(base: &FourierSeries<f64>, x: &[f64], scale: f64) -> FourierSeries<f64> {
    let mut s = *base;
    for (l, chunk) in x.chunks_exact(4).enumerate() {
        if let (Some(sn), Some(cs)) = (s.sin.get_mut(l), s.cos.get_mut(l)) {
            *sn = Vector2::new(chunk[0], chunk[1]) * scale;
            *cs = Vector2::new(chunk[2], chunk[3]) * scale;
        }
    }
    s
}

/// Everything fixed during one design.
struct Problem<'a> {
    rig: &'a FiveBar<f64>,
    base: FourierSeries<f64>,
    mode: WorkingMode,
    assembly: Assembly,
    check: ExcitationCheck<f64>,
    set: BaseSet,
    samples: usize,
}

impl Problem<'_> {
    /// The path for coefficients `x` checked at `step`, and its condition number.
    fn evaluate(&self, x: &[f64], step: f64) -> Result<(FourierTrajectory<f64>, f64), Error> {
        let series = with_coefficients(&self.base, x, 1.0);
        let check = ExcitationCheck { step, ..self.check };
        let path = FourierTrajectory::new(*self.rig, series, self.mode, self.assembly, check)?;
        let cond = condition_number(self.rig, &path, self.set, self.samples)?;
        Ok((path, cond))
    }
}

fn invalid(name: &'static str, expected: &'static str, value: f64) -> ExcitationError {
    ExcitationError::InvalidOption {
        name,
        expected,
        value,
    }
}

/// An option refused by one of the core's checks (`fivebar_core::positive`), as
/// [`ExcitationError::InvalidOption`].
fn option(r: Result<f64, fivebar_core::Error>) -> Result<f64, ExcitationError> {
    r.map_err(|e| match e {
        fivebar_core::Error::InvalidParameter {
            name,
            expected,
            value,
        } => invalid(name, expected, value),
        other => ExcitationError::NoRestPoint(other),
    })
}

/// A typical length of an excitation run, s: four of [`ExcitationOptions::PERIOD`]'s base
/// periods, fades included. The Python `excitation`'s default and the examples' length.
pub const EXCITATION_DURATION: f64 = 20.0;

/// Designs an exciting trajectory of `duration` s for `model` in `mode` and `assembly`:
/// Fourier coefficients that minimise the condition number of the stacked, column-scaled
/// base regressor ([`condition_number`]) while the path passes
/// [`FourierTrajectory::new`]'s check (margin, mode, assembly, at most
/// `torque_share · torque_limit` N m of inverse-dynamics torque). Deterministic for a
/// given `seed`.
///
/// The motion rests at `options.centre` (default [`workspace_centre`]) at both ends.
///
/// Errors: [`ExcitationError::InvalidOption`], [`ExcitationError::NoRestPoint`],
/// [`ExcitationError::NoFeasibleTrajectory`].
#[allow(clippy::too_many_arguments)]
pub fn design_excitation(
    model: &FiveBar<f64>,
    duration: f64,
    torque_limit: f64,
    mode: WorkingMode,
    assembly: Assembly,
    seed: u64,
    options: &ExcitationOptions,
) -> Result<FourierTrajectory<f64>, ExcitationError> {
    option(positive("duration", duration))?;
    option(positive("torque_limit", torque_limit))?;
    let h = options.harmonics;
    if !(1..=MAX_HARMONICS).contains(&h) {
        return Err(invalid("harmonics", "1..=5", h as f64));
    }
    for (name, v) in [
        ("search_step", options.search_step),
        ("amplitude", options.amplitude),
    ] {
        option(positive(name, v))?;
    }
    let fade = options
        .fade
        .unwrap_or((duration * 0.25).min(ExcitationOptions::FADE));
    if !(fade.is_finite() && fade >= 0.0 && 2.0 * fade < duration) {
        return Err(invalid("fade", "a value in [0, duration / 2)", fade));
    }
    let period = match options.period {
        Some(p) => p,
        None => {
            let middle = duration - 2.0 * fade;
            middle / (middle / ExcitationOptions::PERIOD).round().max(1.0)
        }
    };
    option(positive("period", period))?;
    let centre = match options.centre {
        Some(c) => c,
        None => workspace_centre(model).map_err(ExcitationError::NoRestPoint)?,
    };
    let offset = model
        .inverse_kinematics(centre, mode)
        .map_err(ExcitationError::NoRestPoint)?;
    let check = ExcitationCheck {
        margin: options.margin,
        torque_limit: Vector2::repeat(torque_limit),
        torque_share: options.torque_share,
        step: options.step,
    };
    let base = FourierSeries::at_rest(offset, TAU / period, duration, fade);
    // Validates the numbers (and the rest point) once, with a clear error.
    FourierTrajectory::new(*model, base, mode, assembly, check).map_err(|e| match e {
        Error::InvalidParameter {
            name,
            expected,
            value,
        } => invalid(name, expected, value),
        other => ExcitationError::NoRestPoint(other),
    })?;
    let problem = Problem {
        rig: model,
        base,
        mode,
        assembly,
        check,
        set: model.base_set(options.friction),
        samples: options.samples.max(2),
    };

    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = 4 * h;
    // Harmonic l's coefficients are scaled by 1/l so that accelerations grow only as l.
    let weight = |i: usize| options.amplitude / (i / 4 + 1) as f64;
    let mut best: Option<(Coefficients, f64)> = None;
    let mut last = Error::Unreachable;
    let mut tried = 0;
    for _ in 0..options.candidates.max(1) {
        let dir: Coefficients = (0..n)
            .map(|i| rng.random_range(-1.0..=1.0) * weight(i))
            .collect();
        // Shrink until it passes: the largest feasible multiple of this direction.
        let mut scale = 1.0;
        for _ in 0..8 {
            tried += 1;
            let x: Coefficients = dir.iter().map(|v| v * scale).collect();
            match problem.evaluate(&x, options.search_step) {
                Ok((_, cond)) => {
                    if best.as_ref().is_none_or(|(_, b)| cond < *b) {
                        best = Some((x, cond));
                    }
                    break;
                }
                Err(e) => last = e,
            }
            scale *= 0.6;
        }
    }
    let Some((mut x, mut cond)) = best else {
        return Err(ExcitationError::NoFeasibleTrajectory { tried, last });
    };

    // Local refinement: random perturbations, the step halved after a run of failures.
    let mut sigma = 0.2;
    let mut misses = 0;
    for _ in 0..options.refinements {
        let trial: Coefficients = x
            .iter()
            .enumerate()
            .map(|(i, v)| v + rng.random_range(-1.0..=1.0) * sigma * weight(i))
            .collect();
        match problem.evaluate(&trial, options.search_step) {
            Ok((_, c)) if c < cond => {
                (x, cond) = (trial, c);
                misses = 0;
            }
            _ => {
                misses += 1;
                if misses >= 15 {
                    sigma *= 0.5;
                    misses = 0;
                }
            }
        }
    }

    // The final, fine check; shrink a little if a feature between the coarse samples fails.
    for _ in 0..40 {
        match problem.evaluate(&x, options.step) {
            Ok((path, _)) => return Ok(path),
            Err(e) => last = e,
        }
        x.iter_mut().for_each(|v| *v *= 0.97);
    }
    Err(ExcitationError::NoFeasibleTrajectory { tried, last })
}

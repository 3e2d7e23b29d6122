//! Dynamic identification of the base parameters from a rig's data.
//!
//! The closed chain's torques are linear in the base parameters,
//! `τ_a = Y_b(q, θ̇_a, θ̈_a) φ_b` (`fivebar_core`'s regressor module): with the geometry
//! known, a run of torques and motions gives an overdetermined linear system in φ_b.
//!
//! # From a run to equations
//!
//! [`identify`] takes what a rig logs: the control instants `t` (uniform, step h), the encoder
//! angles at those instants (unwrapped, quantized) and the torques applied, each held from
//! `t[k]` to `t[k+1]`. Rates and accelerations are not measured; they are estimated offline:
//!
//! - **Where.** The torque held on `[t[k], t[k+1])` acts on the motion through that whole
//!   interval; its effect is centred at the midpoint `t[k] + h/2`. The equations are written
//!   there, so that the zero-order hold costs no half-step delay.
//! - **How.** A least-squares polynomial of degree [`IdentifyOptions::degree`] (4) through the
//!   `2m` angles nearest the midpoint (a Savitzky–Golay fit, window [`IdentifyOptions::window`],
//!   0.05 s by default) gives the angle, rate and acceleration there. Offline, a centred fit
//!   has no phase lag. The window is short on purpose: the averaging is the next step's job,
//!   and a long polynomial fit smears the step in acceleration that Coulomb friction makes at
//!   each reversal, which biased the inertias by 2-3 % at 0.1 s.
//! - **Parallel filtering** (Gautier). The regressor is not linear in the states, so the
//!   regressor rows computed at every midpoint and the torques (`τ[k]` stands at the
//!   midpoint of its interval) go through one and the same zero-phase low-pass filter, so
//!   that both sides of `τ = Y φ` see exactly the same filter: a windowed-sinc FIR
//!   (Blackman window, cutoff [`IdentifyOptions::cutoff`], 5 Hz by default, transition band
//!   half the cutoff, about -74 dB beyond it). That removes what the estimates cannot follow
//!   from both sides: the hold steps, and the feedback's response to encoder quantization,
//!   torque chatter far above the motion that a polynomial smoother lets through its
//!   sidelobes (with a degree-4 smoother instead, the chatter left made the inertias wrong
//!   by 5-20 % on the rapier plant). It also keeps the Coulomb columns `sign ω` consistent
//!   with the torques they explain: filtering only the torques would smear each friction
//!   step and trade Coulomb for viscous friction (a 5-10 % bias in simulation). Motion
//!   above the cutoff is discarded, not mis-fitted: the identity holds for the filtered
//!   rows whatever the cutoff. The first and last `m` plus half the filter's intervals,
//!   where a window does not fit, are dropped, and so is the last torque (its interval has
//!   no closing sample).
//! - **Decimation.** The filtered rows are correlated over the filter's length, so only
//!   every [`IdentifyOptions::decimate`]-th row is kept (default: four rows per cycle of the
//!   cutoff): the residual is closer to white and the standard deviations less optimistic.
//!
//! [`identify_states`] skips all this for exact states (simulation, or states estimated
//! elsewhere).
//!
//! # Solving
//!
//! Columns are scaled to unit norm (parameters span kg to kg m² and N m s/rad), then solved by
//! SVD. A scaled singular value below [`IdentifyOptions::rank_tolerance`] of the largest means the
//! data does not excite some combination: [`IdentifyError::NotExcited`] names the base
//! parameter that dominates its null-space direction. A second solve weights each joint's
//! rows by the inverse of its residual standard deviation (the two motors' torque noise
//! differ). Standard deviations are `σ² (YᵀY)⁻¹` of the weighted problem; they assume white
//! residuals, so read them as lower bounds when the data are filtered.
//!
//! Without friction in the set, the model's own friction is taken as known and subtracted
//! from the torques.

use std::fmt;

use fivebar_core::nalgebra::{DMatrix, DVector, Vector2};
use fivebar_core::{Assembly, BaseSet, BaseVector, Error, FiveBar, MAX_BASE, positive};

/// How [`identify`] turns a run into equations; see the module docs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IdentifyOptions {
    /// Length of the Savitzky–Golay window in seconds (default 0.05 s: 20 samples at 400 Hz).
    pub window: f64,
    /// Degree of the local polynomial (default 4; at least 2 for an acceleration).
    pub degree: usize,
    /// Cutoff of the parallel low-pass filter, Hz (default 5 Hz: five times the highest
    /// harmonic of the designed excitations and of the paper's circle); below half the
    /// sampling rate. The filter spans `11 / cutoff` seconds.
    pub cutoff: f64,
    /// Keep every `decimate`-th filtered row; `None` for the default, four rows per cycle
    /// of the cutoff (`max(1, ⌊1 / (4 cutoff h)⌋)`, h the sampling step).
    pub decimate: Option<usize>,
    /// Smallest scaled singular value, relative to the largest, that counts as excited
    /// (default 1e-7).
    pub rank_tolerance: f64,
}

impl Default for IdentifyOptions {
    fn default() -> Self {
        Self {
            window: 0.05,
            degree: 4,
            cutoff: 5.0,
            decimate: None,
            rank_tolerance: 1e-7,
        }
    }
}

/// The result of an identification.
#[derive(Debug, Clone, PartialEq)]
pub struct Identification {
    /// The base set identified (gravity from the model, friction as asked).
    pub base_set: BaseSet,
    /// Names of the K base parameters (`BaseSet::names`), e.g. `"ZZ1R"`.
    pub base_names: Vec<&'static str>,
    /// The K base parameters (SI units: kg m², kg m, N m s/rad, N m).
    pub base_parameters: Vec<f64>,
    /// Their standard deviations (same units).
    pub std: Vec<f64>,
    /// `‖τ - Y φ‖ / ‖τ‖` over the rows used (unweighted; torques filtered for [`identify`]).
    pub relative_residual: f64,
    /// Residual standard deviation per motor (A, C), N m.
    pub residual_std: [f64; 2],
    /// Condition number of the column-scaled regressor (dimensionless, >= 1; below ~100 is
    /// a well-exciting run).
    pub condition: f64,
    /// The identified rig: the model's geometry with a physically consistent set of mass
    /// properties and friction having these base parameters, or why none exists.
    pub model: Result<FiveBar<f64>, Error>,
    /// Number of sample instants that gave equations (2 rows each).
    pub samples_used: usize,
}

/// Why an identification could not be done.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[non_exhaustive]
pub enum IdentifyError {
    /// Fewer samples than the estimate needs.
    TooFewSamples {
        /// Samples given.
        got: usize,
        /// Samples needed at least.
        need: usize,
    },
    /// The inputs do not all have the same length.
    LengthMismatch {
        /// Which input.
        what: &'static str,
        /// Its length.
        len: usize,
        /// The length of `theta` (or `t`).
        expected: usize,
    },
    /// A time step differs from the first one (or is not positive).
    NonUniformTime {
        /// Index k of the step `t[k+1] - t[k]`.
        index: usize,
        /// That step, s.
        step: f64,
        /// The first step, s.
        expected: f64,
    },
    /// A NaN or infinite value.
    NonFinite {
        /// Which input.
        what: &'static str,
        /// The first row holding one.
        row: usize,
    },
    /// The options are unusable.
    InvalidOption {
        /// Which option.
        name: &'static str,
        /// Why.
        reason: &'static str,
    },
    /// The data do not excite a base parameter: the column-scaled regressor has a singular
    /// value below the tolerance, and this parameter dominates its null direction.
    NotExcited {
        /// The base parameter, e.g. `"MX1R"`.
        name: &'static str,
        /// The singular value relative to the largest.
        relative_singular_value: f64,
    },
    /// The core refused a sample (unreachable angles, a singular configuration...).
    Core {
        /// The input row at fault: the sample index for [`identify_states`], the index k of
        /// the hold interval `[t[k], t[k+1])` whose estimated state failed for [`identify`].
        row: usize,
        /// The core's error.
        source: Error,
    },
}

impl fmt::Display for IdentifyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::TooFewSamples { got, need } => {
                write!(f, "too few samples: {got} given, at least {need} needed")
            }
            Self::LengthMismatch {
                what,
                len,
                expected,
            } => write!(f, "{what} has {len} rows, expected {expected}"),
            Self::NonUniformTime {
                index,
                step,
                expected,
            } => write!(
                f,
                "time is not uniform: t[{}] - t[{index}] = {step:e} s, expected {expected:e} s",
                index + 1
            ),
            Self::NonFinite { what, row } => {
                write!(f, "{what} is not finite (NaN or infinite) at row {row}")
            }
            Self::InvalidOption { name, reason } => write!(f, "option {name}: {reason}"),
            Self::NotExcited {
                name,
                relative_singular_value,
            } => write!(
                f,
                "the data do not excite base parameter {name} (relative singular value \
                 {relative_singular_value:.2e})"
            ),
            Self::Core { row, source } => write!(f, "row {row}: {source}"),
        }
    }
}

impl IdentifyError {
    /// A name for programs (bindings, logs): `"too_few_samples"`, `"length_mismatch"`,
    /// `"non_uniform_time"`, `"non_finite"`, `"invalid_option"`, `"not_excited"` or `"core"`.
    pub fn cause(&self) -> &'static str {
        match self {
            Self::TooFewSamples { .. } => "too_few_samples",
            Self::LengthMismatch { .. } => "length_mismatch",
            Self::NonUniformTime { .. } => "non_uniform_time",
            Self::NonFinite { .. } => "non_finite",
            Self::InvalidOption { .. } => "invalid_option",
            Self::NotExcited { .. } => "not_excited",
            Self::Core { .. } => "core",
        }
    }
}

impl std::error::Error for IdentifyError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::Core { source, .. } => Some(source),
            _ => None,
        }
    }
}

fn check_len<A>(what: &'static str, x: &[A], n: usize) -> Result<(), IdentifyError> {
    if x.len() == n {
        Ok(())
    } else {
        Err(IdentifyError::LengthMismatch {
            what,
            len: x.len(),
            expected: n,
        })
    }
}

fn check_finite2(what: &'static str, x: &[[f64; 2]]) -> Result<(), IdentifyError> {
    match x
        .iter()
        .position(|r| !(r[0].is_finite() && r[1].is_finite()))
    {
        Some(row) => Err(IdentifyError::NonFinite { what, row }),
        None => Ok(()),
    }
}

fn v2(x: &[f64; 2]) -> Vector2<f64> {
    Vector2::new(x[0], x[1])
}

/// One equation pair: the state and the torque at one instant, and the input row it stands
/// for (for error reports).
struct Row {
    source: usize,
    theta: Vector2<f64>,
    omega: Vector2<f64>,
    alpha: Vector2<f64>,
    tau: Vector2<f64>,
}

/// Identifies the base parameters from exact states: `theta`, `omega`, `alpha` (N x 2, rad,
/// rad/s, rad/s²) and the torques `tau` (N x 2, N m) at the same instants. `model` gives the
/// geometry, gravity (and friction, when `friction` is false) and is the prior for the map
/// back to a rig; `assembly` is the assembly mode of the run.
pub fn identify_states(
    theta: &[[f64; 2]],
    omega: &[[f64; 2]],
    alpha: &[[f64; 2]],
    tau: &[[f64; 2]],
    model: &FiveBar<f64>,
    assembly: Assembly,
    friction: bool,
) -> Result<Identification, IdentifyError> {
    let n = theta.len();
    check_len("omega", omega, n)?;
    check_len("alpha", alpha, n)?;
    check_len("tau", tau, n)?;
    let set = model.base_set(friction);
    if n < set.k() {
        return Err(IdentifyError::TooFewSamples {
            got: n,
            need: set.k(),
        });
    }
    check_finite2("theta", theta)?;
    check_finite2("omega", omega)?;
    check_finite2("alpha", alpha)?;
    check_finite2("tau", tau)?;
    let rows = (0..n).map(|i| Row {
        source: i,
        theta: v2(&theta[i]),
        omega: v2(&omega[i]),
        alpha: v2(&alpha[i]),
        tau: v2(&tau[i]),
    });
    let (ys, taus) = equations(rows, model, assembly, set)?;
    solve(&ys, &taus, model, set, &IdentifyOptions::default())
}

/// Identifies the base parameters from a run as logged: control instants `t` (N, s,
/// uniform), encoder angles `theta` at those instants (N x 2, rad, unwrapped, quantized)
/// and the torques `tau` applied (N x 2, N m), `tau[k]` held from `t[k]` to `t[k+1]`.
/// Default [`IdentifyOptions`]; see the module docs for how rates and accelerations are estimated.
pub fn identify(
    t: &[f64],
    theta: &[[f64; 2]],
    tau: &[[f64; 2]],
    model: &FiveBar<f64>,
    assembly: Assembly,
    friction: bool,
) -> Result<Identification, IdentifyError> {
    identify_with(
        t,
        theta,
        tau,
        model,
        assembly,
        friction,
        &IdentifyOptions::default(),
    )
}

/// [`identify`] with explicit [`IdentifyOptions`].
#[allow(clippy::too_many_arguments)]
pub fn identify_with(
    t: &[f64],
    theta: &[[f64; 2]],
    tau: &[[f64; 2]],
    model: &FiveBar<f64>,
    assembly: Assembly,
    friction: bool,
    options: &IdentifyOptions,
) -> Result<Identification, IdentifyError> {
    let n = t.len();
    check_len("theta", theta, n)?;
    check_len("tau", tau, n)?;
    if options.degree < 2 {
        return Err(IdentifyError::InvalidOption {
            name: "degree",
            reason: "must be at least 2 to estimate an acceleration",
        });
    }
    if positive("window", options.window).is_err() {
        return Err(IdentifyError::InvalidOption {
            name: "window",
            reason: "must be a finite time > 0",
        });
    }
    if positive("rank_tolerance", options.rank_tolerance).is_err() {
        return Err(IdentifyError::InvalidOption {
            name: "rank_tolerance",
            reason: "must be a finite value > 0",
        });
    }
    if options.decimate == Some(0) {
        return Err(IdentifyError::InvalidOption {
            name: "decimate",
            reason: "must be at least 1",
        });
    }
    if let Some(row) = t.iter().position(|x| !x.is_finite()) {
        return Err(IdentifyError::NonFinite { what: "t", row });
    }
    check_finite2("theta", theta)?;
    check_finite2("tau", tau)?;
    let set = model.base_set(friction);
    if n < 3 {
        return Err(IdentifyError::TooFewSamples { got: n, need: 3 });
    }
    let h = t[1] - t[0];
    for k in 0..n - 1 {
        let step = t[k + 1] - t[k];
        if !(step > 0.0 && (step - h).abs() <= 1e-6 * h.abs().max(1e-300) + 1e-12 * t[k].abs()) {
            return Err(IdentifyError::NonUniformTime {
                index: k,
                step,
                expected: h,
            });
        }
    }
    let cycles = options.cutoff * h;
    if !(cycles.is_finite() && cycles > 0.0 && cycles < 0.5) {
        return Err(IdentifyError::InvalidOption {
            name: "cutoff",
            reason: "must be a frequency > 0 below half the sampling rate",
        });
    }
    // Half window in samples: the fit uses 2m angles.
    let m = ((options.window / h / 2.0).round() as usize).max(options.degree.div_ceil(2) + 1);
    // Half length of the low-pass filter (2f + 1 taps): a Blackman window's transition band
    // is about 5.5 / taps cycles per sample, half the cutoff here.
    let f = (FILTER_SPAN / cycles / 2.0).round() as usize;
    let decimate = options
        .decimate
        .unwrap_or(((0.25 / cycles).floor() as usize).max(1));
    // Intervals k with m <= k and k + m <= n - 2 have a state estimate; of those, the ones
    // f away from either end have a full filter.
    // Saturating: a tiny cutoff or a huge window asks for more samples than exist.
    let ends = m.saturating_add(f).saturating_mul(2);
    let usable = (n - 1).saturating_sub(ends);
    let need_rows = set.k();
    if usable.div_ceil(decimate) < need_rows {
        return Err(IdentifyError::TooFewSamples {
            got: n,
            need: ends
                .saturating_add(1)
                .saturating_add(need_rows.saturating_mul(decimate)),
        });
    }
    let fit = SavGol::new(options.degree, m);
    let rows = (m..n - 1 - m).map(|k| {
        let mut th = Vector2::zeros();
        let mut om = Vector2::zeros();
        let mut al = Vector2::zeros();
        for (j, w) in fit.angle.iter().enumerate() {
            let x = v2(&theta[k + 1 + j - m]);
            th += x * w[0];
            om += x * w[1];
            al += x * w[2];
        }
        Row {
            source: k,
            theta: th,
            omega: om / h,
            alpha: al / (h * h),
            tau: v2(&tau[k]),
        }
    });
    let (ys, taus) = equations(rows, model, assembly, set)?;
    // Parallel filtering: the same low-pass filter on the regressor's rows and the torques.
    let kernel = lowpass(cycles, f);
    let (mut fy, mut ft) = (Vec::new(), Vec::new());
    for i in (f..ys.len().saturating_sub(f)).step_by(decimate) {
        let mut y = [0.0; 2 * MAX_BASE];
        let mut t = Vector2::zeros();
        for (j, w) in kernel.iter().enumerate() {
            let src = &ys[i + j - f];
            for (a, b) in y.iter_mut().zip(src) {
                *a += w * b;
            }
            t += taus[i + j - f] * *w;
        }
        fy.push(y);
        ft.push(t);
    }
    solve(&fy, &ft, model, set, options)
}

/// Length of the parallel filter in cycles of its cutoff: 11 gives a Blackman window's
/// transition band (5.5 / taps) of half the cutoff.
const FILTER_SPAN: f64 = 11.0;

/// Windowed-sinc low-pass (Blackman window), cutoff `fc` in cycles per sample, `2 half + 1`
/// taps, symmetric (zero phase about the centre tap), unit gain at DC.
fn lowpass(fc: f64, half: usize) -> Vec<f64> {
    use std::f64::consts::PI;
    let n = (2 * half).max(1) as f64;
    let mut w: Vec<f64> = (0..=2 * half)
        .map(|j| {
            let x = j as f64 - half as f64;
            let sinc = if x == 0.0 {
                2.0 * fc
            } else {
                (2.0 * PI * fc * x).sin() / (PI * x)
            };
            let a = 2.0 * PI * j as f64 / n;
            sinc * (0.42 - 0.5 * a.cos() + 0.08 * (2.0 * a).cos())
        })
        .collect();
    let sum: f64 = w.iter().sum();
    w.iter_mut().for_each(|x| *x /= sum);
    w
}

/// Savitzky–Golay weights for the angles at offsets `(j - m + 1/2)`, j = 0..2m (in steps,
/// the centre at the hold midpoint): the value, first and second derivative (per step).
struct SavGol {
    angle: Vec<[f64; 3]>,
}

impl SavGol {
    fn new(degree: usize, m: usize) -> Self {
        let xa: Vec<f64> = (0..2 * m).map(|j| j as f64 - m as f64 + 0.5).collect();
        let pa = Self::projector(&xa, degree, m as f64);
        let s = m as f64;
        Self {
            // Row d of the projector gives the coefficient of (x/s)^d: the d-th derivative at
            // 0 is d! c_d / s^d.
            angle: (0..xa.len())
                .map(|j| [pa[(0, j)], pa[(1, j)] / s, 2.0 * pa[(2, j)] / (s * s)])
                .collect(),
        }
    }

    /// `(AᵀA)⁻¹ Aᵀ` for the scaled Vandermonde matrix `A_ij = (x_i / s)^j`.
    fn projector(x: &[f64], degree: usize, s: f64) -> DMatrix<f64> {
        let a = DMatrix::from_fn(x.len(), degree + 1, |i, j| (x[i] / s).powi(j as i32));
        // Full column rank by construction (more distinct nodes than the degree).
        a.svd(true, true)
            .pseudo_inverse(1e-12)
            .unwrap_or_else(|_| DMatrix::zeros(degree + 1, x.len()))
    }
}

/// One regressor row pair, flattened: motor A's K entries, then motor C's at `MAX_BASE`.
type Flat = [f64; 2 * MAX_BASE];

/// The base regressor and torque (less the model's friction when friction is not
/// identified) of each row.
fn equations(
    rows: impl Iterator<Item = Row>,
    model: &FiveBar<f64>,
    assembly: Assembly,
    set: BaseSet,
) -> Result<(Vec<Flat>, Vec<Vector2<f64>>), IdentifyError> {
    let k = set.k();
    let mut ys: Vec<Flat> = Vec::new();
    let mut taus: Vec<Vector2<f64>> = Vec::new();
    for r in rows {
        let core = |source| IdentifyError::Core {
            row: r.source,
            source,
        };
        let q = model.forward_kinematics(r.theta, assembly).map_err(core)?;
        let y = model
            .base_regressor(set, &q, r.omega, r.alpha)
            .map_err(core)?;
        let mut tau = r.tau;
        if !set.friction() {
            tau -= model.friction(&r.omega);
        }
        let mut flat: Flat = [0.0; 2 * MAX_BASE];
        for j in 0..k {
            flat[j] = y[(0, j)];
            flat[MAX_BASE + j] = y[(1, j)];
        }
        ys.push(flat);
        taus.push(tau);
    }
    Ok((ys, taus))
}

/// Stacks the rows, solves, weights, solves again and maps back.
fn solve(
    ys: &[Flat],
    taus: &[Vector2<f64>],
    model: &FiveBar<f64>,
    set: BaseSet,
    options: &IdentifyOptions,
) -> Result<Identification, IdentifyError> {
    let k = set.k();
    let n = ys.len();
    if n < k {
        return Err(IdentifyError::TooFewSamples { got: n, need: k });
    }
    // Rows 0..n are motor A's equations, n..2n motor C's.
    let y = DMatrix::from_fn(2 * n, k, |i, j| {
        let (s, off) = if i < n { (i, 0) } else { (i - n, MAX_BASE) };
        ys[s][off + j]
    });
    let b = DVector::from_fn(2 * n, |i, _| if i < n { taus[i].x } else { taus[i - n].y });
    let names = set.names();

    // Column scaling.
    let scale: Vec<f64> = (0..k).map(|j| y.column(j).norm()).collect();
    if let Some(j) = scale.iter().position(|s| s.is_nan() || *s <= 0.0) {
        return Err(IdentifyError::NotExcited {
            name: names[j],
            relative_singular_value: 0.0,
        });
    }
    let ys_scaled = DMatrix::from_fn(2 * n, k, |i, j| y[(i, j)] / scale[j]);

    let first = lstsq(&ys_scaled, &b, names, options.rank_tolerance)?;
    let r = &b - &ys_scaled * &first.x;
    let joint_std = |r: &DVector<f64>| {
        let dof = (2 * n - k) as f64 / 2.0;
        let a = r.rows(0, n).norm() / dof.sqrt();
        let c = r.rows(n, n).norm() / dof.sqrt();
        [a, c]
    };
    let sigma = joint_std(&r);
    // Floor the weights: with exact data the residual is round-off on both joints.
    let floor = 1e-12 * b.amax().max(f64::MIN_POSITIVE);
    let w = [1.0 / sigma[0].max(floor), 1.0 / sigma[1].max(floor)];
    let yw = DMatrix::from_fn(2 * n, k, |i, j| ys_scaled[(i, j)] * w[usize::from(i >= n)]);
    let bw = DVector::from_fn(2 * n, |i, _| b[i] * w[usize::from(i >= n)]);
    let second = lstsq(&yw, &bw, names, options.rank_tolerance)?;
    let rw = &bw - &yw * &second.x;
    let s2 = rw.norm_squared() / (2 * n - k).max(1) as f64;

    let phi: Vec<f64> = (0..k).map(|j| second.x[j] / scale[j]).collect();
    let std: Vec<f64> = (0..k)
        .map(|j| {
            let v = second.v_t.column(j);
            let var: f64 = v
                .iter()
                .zip(second.sv.iter())
                .map(|(vi, s)| (vi / s).powi(2))
                .sum();
            (s2 * var).sqrt() / scale[j]
        })
        .collect();
    let phi_vec = DVector::from_vec(phi.clone());
    let res = &b - &y * &phi_vec;
    let relative_residual = res.norm() / b.norm().max(f64::MIN_POSITIVE);
    let mut base = BaseVector::zeros();
    for (j, v) in phi.iter().enumerate() {
        base[j] = *v;
    }
    Ok(Identification {
        base_set: set,
        base_names: names.to_vec(),
        base_parameters: phi,
        std,
        relative_residual,
        residual_std: joint_std(&res),
        condition: first.condition,
        model: FiveBar::from_base_parameters(model, set, &base),
        samples_used: n,
    })
}

struct Lstsq {
    x: DVector<f64>,
    v_t: DMatrix<f64>,
    sv: DVector<f64>,
    condition: f64,
}

/// Least squares by SVD, refusing a numerically rank-deficient problem and naming the
/// parameter that dominates the weakest direction.
fn lstsq(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    names: &[&'static str],
    tol: f64,
) -> Result<Lstsq, IdentifyError> {
    let svd = a.clone().svd(true, true);
    let sv = svd.singular_values.clone();
    let smax = sv.max();
    let (imin, smin) = sv.argmin();
    let v_t = svd
        .v_t
        .clone()
        .unwrap_or_else(|| DMatrix::identity(a.ncols(), a.ncols()));
    if smin.is_nan() || smin <= tol * smax {
        let dir = v_t.row(imin);
        let (_, j) = dir.iamax_full();
        return Err(IdentifyError::NotExcited {
            name: names.get(j).copied().unwrap_or("?"),
            relative_singular_value: if smax > 0.0 { smin / smax } else { 0.0 },
        });
    }
    let x = svd
        .solve(b, 0.0)
        .unwrap_or_else(|_| DVector::zeros(a.ncols()));
    Ok(Lstsq {
        x,
        v_t,
        sv,
        condition: smax / smin,
    })
}

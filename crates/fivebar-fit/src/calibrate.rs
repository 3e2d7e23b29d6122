//! Geometric calibration: the link lengths, the base width, the encoder zeros and the frame
//! of an outside instrument (camera, probe), fitted to motor readings and end-effector
//! positions measured at the same instants; and the planning of the poses to measure.
//!
//! # Model
//!
//! Row k gives encoder readings $\hat\theta_k = (\hat\theta_1, \hat\theta_3)$ and a point
//! $p_k$ in the outside frame. The true motor angles are $\theta_k = \hat\theta_k + o$
//! (offsets $o = (o_A, o_C)$), the rig's forward kinematics (paper §2.1) put P at
//! $P(\theta_k; l_1..l_4, d)$, and the outside frame maps to the robot frame by
//! $p_\text{robot} = R(\varphi)\, p + (x_0, y_0)$. The fit minimises
//! $\sum_k |P(\hat\theta_k + o) - R(\varphi) p_k - (x_0, y_0)|^2$ over the chosen quantities.
//!
//! The Jacobian of P is analytic, by implicit differentiation of the loop closure
//! $|P - B| = l_2$, $|P - D| = l_4$ with $B = A + l_1 e_1$, $D = C + l_3 e_3$,
//! $A = (d/2, 0)$, $C = (-d/2, 0)$:
//! $(P-B)\cdot dP = (P-B)\cdot dB + l_2\, dl_2$ and $(P-D)\cdot dP = (P-D)\cdot dD + l_4\, dl_4$,
//! a 2×2 system whose determinant $(P-B)\times(P-D) = l_2 l_4 \sin(\varphi_4-\varphi_2)$ is the
//! type II measure.
//!
//! # Identifiability
//!
//! The base A, C is fixed in the robot frame (on its x axis, symmetric about the origin), so
//! the outside frame's three degrees of freedom are not a gauge of the rig: turning both
//! offsets by a common angle turns B about A and D about C, which no rigid motion of the
//! whole picture reproduces when d > 0. With all ten quantities free the scaled Jacobian has
//! full rank on a spread of poses (a tested property). The exceptions are geometric:
//! d = 0 (coaxial motors) makes a common offset and the frame's rotation one motion, and
//! poor pose sets (one pose repeated, too few distinct poses) leave combinations free; both
//! are refused as [`CalibrationError::Unidentifiable`], naming the quantity that carries the
//! free direction. Poses whose P lie on one line keep full rank in exact arithmetic (the
//! motor angles still vary nonlinearly), but are so badly conditioned (reciprocal condition
//! 3e-6 for a 10 cm segment on the default rig, against 0.08 for planned poses) that they
//! fall under [`CalibrateOptions::rank_tolerance`] and are refused the same way.
//!
//! The least squares are a damped Gauss–Newton (Levenberg–Marquardt with Moré's column
//! scaling) of a few lines on nalgebra 0.35's SVD: the `levenberg-marquardt` crate is built
//! on nalgebra 0.34, and the conversion at the boundary would cost more lines than the loop.

use std::fmt;

use fivebar_core::nalgebra::{DMatrix, DVector, Vector2};
use fivebar_core::{Assembly, Configuration, FiveBar, Params, WorkingMode};

/// Number of quantities the model knows.
const NQ: usize = 10;

/// One quantity of the calibration model, in the order of the model's parameter vector.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[cfg_attr(feature = "serde", serde(into = "&'static str"))]
pub enum Quantity {
    /// Length of link 1 (A to B), m.
    L1,
    /// Length of link 2 (B to P), m.
    L2,
    /// Length of link 3 (C to D), m.
    L3,
    /// Length of link 4 (D to P), m.
    L4,
    /// Distance between the motor axes, m.
    D,
    /// Encoder offset of the motor at A, rad (true θ1 = reading + offset).
    OffsetA,
    /// Encoder offset of the motor at C, rad (true θ3 = reading + offset).
    OffsetC,
    /// x of the outside frame's origin in the robot frame, m.
    FrameX,
    /// y of the outside frame's origin in the robot frame, m.
    FrameY,
    /// Rotation of the outside frame relative to the robot frame, rad.
    FramePhi,
}

impl From<Quantity> for &'static str {
    /// The quantity's [`Quantity::name`].
    fn from(q: Quantity) -> Self {
        q.name()
    }
}

impl Quantity {
    /// All quantities, in the model's order.
    pub const ALL: [Self; NQ] = [
        Self::L1,
        Self::L2,
        Self::L3,
        Self::L4,
        Self::D,
        Self::OffsetA,
        Self::OffsetC,
        Self::FrameX,
        Self::FrameY,
        Self::FramePhi,
    ];

    /// Position in the model's parameter vector.
    fn index(self) -> usize {
        self as usize
    }

    /// A short name: `"l1"`, ..., `"d"`, `"offset_A"`, `"offset_C"`, `"frame_x"`,
    /// `"frame_y"`, `"frame_phi"`.
    pub fn name(self) -> &'static str {
        match self {
            Self::L1 => "l1",
            Self::L2 => "l2",
            Self::L3 => "l3",
            Self::L4 => "l4",
            Self::D => "d",
            Self::OffsetA => "offset_A",
            Self::OffsetC => "offset_C",
            Self::FrameX => "frame_x",
            Self::FrameY => "frame_y",
            Self::FramePhi => "frame_phi",
        }
    }
}

impl fmt::Display for Quantity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Which quantities a calibration fits; the others are held at the nominal (lengths, d),
/// zero (offsets) or the identity (frame).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct FitSet {
    /// Fit l1.
    pub l1: bool,
    /// Fit l2.
    pub l2: bool,
    /// Fit l3.
    pub l3: bool,
    /// Fit l4.
    pub l4: bool,
    /// Fit d.
    pub d: bool,
    /// Fit both encoder offsets.
    pub offsets: bool,
    /// Fit the outside frame (x0, y0, φ).
    pub frame: bool,
}

impl FitSet {
    /// Everything: the ten quantities.
    pub const ALL: Self = Self {
        l1: true,
        l2: true,
        l3: true,
        l4: true,
        d: true,
        offsets: true,
        frame: true,
    };

    /// Nothing (a start to set fields on).
    pub const NONE: Self = Self {
        l1: false,
        l2: false,
        l3: false,
        l4: false,
        d: false,
        offsets: false,
        frame: false,
    };

    /// From names `"l1"`, `"l2"`, `"l3"`, `"l4"`, `"d"`, `"offsets"`, `"frame"` (the
    /// Python module's spelling). Errors: [`CalibrationError::UnknownQuantity`].
    pub fn from_names<S: AsRef<str>>(names: &[S]) -> Result<Self, CalibrationError> {
        let mut s = Self::NONE;
        for n in names {
            match n.as_ref() {
                "l1" => s.l1 = true,
                "l2" => s.l2 = true,
                "l3" => s.l3 = true,
                "l4" => s.l4 = true,
                "d" => s.d = true,
                "offsets" => s.offsets = true,
                "frame" => s.frame = true,
                other => {
                    return Err(CalibrationError::UnknownQuantity {
                        name: other.to_owned(),
                    });
                }
            }
        }
        Ok(s)
    }

    /// The fitted quantities, in the model's order.
    pub fn quantities(&self) -> Vec<Quantity> {
        Quantity::ALL
            .into_iter()
            .filter(|q| self.contains(*q))
            .collect()
    }

    /// Whether `q` is fitted.
    pub fn contains(&self, q: Quantity) -> bool {
        match q {
            Quantity::L1 => self.l1,
            Quantity::L2 => self.l2,
            Quantity::L3 => self.l3,
            Quantity::L4 => self.l4,
            Quantity::D => self.d,
            Quantity::OffsetA | Quantity::OffsetC => self.offsets,
            Quantity::FrameX | Quantity::FrameY | Quantity::FramePhi => self.frame,
        }
    }
}

impl Default for FitSet {
    fn default() -> Self {
        Self::ALL
    }
}

/// The pose of the outside frame in the robot frame: $p_\text{robot} = R(\varphi) p + (x_0, y_0)$.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Frame {
    /// Origin x, m.
    pub x0: f64,
    /// Origin y, m.
    pub y0: f64,
    /// Rotation, rad.
    pub phi: f64,
}

impl Frame {
    /// A point of the outside frame in the robot frame.
    pub fn to_robot(&self, p: Vector2<f64>) -> Vector2<f64> {
        let (s, c) = self.phi.sin_cos();
        Vector2::new(c * p.x - s * p.y + self.x0, s * p.x + c * p.y + self.y0)
    }

    /// A point of the robot frame in the outside frame (the inverse of [`Frame::to_robot`]).
    pub fn to_outside(&self, p: Vector2<f64>) -> Vector2<f64> {
        let (s, c) = self.phi.sin_cos();
        let (x, y) = (p.x - self.x0, p.y - self.y0);
        Vector2::new(c * x + s * y, -s * x + c * y)
    }
}

/// Solver settings of [`calibrate_with`]; [`calibrate`] uses the defaults.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CalibrateOptions {
    /// Most Levenberg–Marquardt iterations (steps tried, accepted or not). Default 200.
    pub max_iterations: usize,
    /// Smallest reciprocal condition number of the column-scaled Jacobian accepted as full
    /// rank; below it the fit is refused as unidentifiable. Default 1e-5: a planned set of
    /// poses on the default rig has a condition number near 12 with all ten quantities
    /// free; twenty poses whose P lie on a 10 cm segment have 3e-6 (the nonlinear
    /// kinematics keep the rank full in exact arithmetic, but a quantity's standard
    /// deviation is then some 1e5 times the noise over its column scale).
    pub rank_tolerance: f64,
}

impl Default for CalibrateOptions {
    fn default() -> Self {
        Self {
            max_iterations: 200,
            rank_tolerance: 1e-5,
        }
    }
}

/// The result of a calibration.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    /// The fitted rig: fitted lengths and d, every other parameter the nominal's.
    pub rig: FiveBar<f64>,
    /// Encoder offsets `[A, C]`, rad: true angle = reading + offset (zero when held).
    pub offsets: Vector2<f64>,
    /// The outside frame in the robot frame (the identity when held).
    pub frame: Frame,
    /// Residual RMS per coordinate, m: $\sqrt{\sum_k |r_k|^2 / (2N)}$. With independent
    /// noise of standard deviation σ on each coordinate it tends to
    /// $\sigma\sqrt{(2N - n)/(2N)}$ for n fitted quantities.
    pub rms: f64,
    /// The fitted quantities, in the model's order.
    pub fitted: Vec<Quantity>,
    /// Standard deviation of each fitted quantity (same order as `fitted`), from
    /// $\hat\sigma^2 (J^T J)^{-1}$ with $\hat\sigma^2 = \sum |r|^2 / (2N - n)$; m or rad.
    pub std: Vec<f64>,
    /// Condition number of the Jacobian with unit-norm columns at the solution.
    pub condition: f64,
    /// Levenberg–Marquardt iterations used.
    pub iterations: usize,
}

impl Calibration {
    /// The standard deviation of `q`, `None` when it was held.
    pub fn std_of(&self, q: Quantity) -> Option<f64> {
        self.fitted
            .iter()
            .position(|x| *x == q)
            .and_then(|i| self.std.get(i).copied())
    }

    /// The fitted (or held) value of `q`.
    pub fn value(&self, q: Quantity) -> f64 {
        let p = self.rig.params();
        match q {
            Quantity::L1 => p.l1,
            Quantity::L2 => p.l2,
            Quantity::L3 => p.l3,
            Quantity::L4 => p.l4,
            Quantity::D => p.d,
            Quantity::OffsetA => self.offsets.x,
            Quantity::OffsetC => self.offsets.y,
            Quantity::FrameX => self.frame.x0,
            Quantity::FrameY => self.frame.y0,
            Quantity::FramePhi => self.frame.phi,
        }
    }
}

/// Planned calibration poses (see [`plan_poses`]).
#[derive(Debug, Clone, PartialEq)]
pub struct PosePlan {
    /// Motor angles `[θ1, θ3]` of each pose on the nominal rig, rad.
    pub theta_a: Vec<[f64; 2]>,
    /// The end-effector P each pose reaches on the nominal rig, m (robot frame).
    pub p: Vec<[f64; 2]>,
    /// The quantities the plan was made for, in the model's order.
    pub fitted: Vec<Quantity>,
    /// Expected standard deviation of each fitted quantity (same order as `fitted`) for the
    /// given measurement noise, from the Jacobian at the nominal; m or rad.
    pub expected_std: Vec<f64>,
    /// Condition number of the column-scaled Jacobian of the plan.
    pub condition: f64,
}

impl PosePlan {
    /// The expected standard deviation of `q`, `None` when it is not fitted.
    pub fn expected_std_of(&self, q: Quantity) -> Option<f64> {
        self.fitted
            .iter()
            .position(|x| *x == q)
            .and_then(|i| self.expected_std.get(i).copied())
    }
}

/// Everything that can go wrong in a calibration or a pose plan.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[non_exhaustive]
pub enum CalibrationError {
    /// Fewer rows than the fit needs: 2N residuals must exceed the fitted quantities.
    TooFewPoints {
        /// Rows given (or poses asked for).
        given: usize,
        /// Rows needed at least.
        needed: usize,
        /// Quantities fitted.
        fitted: usize,
    },
    /// `theta_a` and `p` have different lengths.
    LengthMismatch {
        /// Rows of `theta_a`.
        theta_a: usize,
        /// Rows of `p`.
        p: usize,
    },
    /// A row holds NaN or an infinity.
    NonFinite {
        /// Which input, `"theta_a"` or `"p"`.
        what: &'static str,
        /// The first bad row.
        row: usize,
    },
    /// The fit set is empty.
    NothingToFit,
    /// A name given to [`FitSet::from_names`] is not a quantity.
    UnknownQuantity {
        /// The name.
        name: String,
    },
    /// An argument is out of range.
    InvalidArgument {
        /// Which argument.
        name: &'static str,
        /// What it must be.
        expected: &'static str,
        /// The value given.
        value: f64,
    },
    /// The poses leave a quantity unidentifiable: the column-scaled Jacobian is rank
    /// deficient (one pose repeated, too few distinct poses, coaxial motors with the frame
    /// and offsets both free). `quantity` carries the largest share of the free direction.
    Unidentifiable {
        // `name`, as the other variants name a quantity.
        #[cfg_attr(feature = "serde", serde(rename = "name"))]
        /// The quantity the data cannot pin down.
        quantity: Quantity,
        /// Reciprocal condition number of the scaled Jacobian.
        rcond: f64,
    },
    /// The fit did not converge within its iterations.
    NotConverged {
        /// Iterations run.
        iterations: usize,
        /// Residual RMS per coordinate when it stopped, m.
        rms: f64,
    },
    /// Forward kinematics failed at a row for the starting (nominal) model.
    ForwardKinematics {
        /// The row.
        row: usize,
        /// The core's reason.
        source: fivebar_core::Error,
    },
    /// The fitted or nominal lengths are not a valid rig.
    InvalidRig(fivebar_core::Error),
    /// A fitted configuration is not in the working mode given (wrong mode or assembly for
    /// this data).
    WrongMode {
        /// The first such row.
        row: usize,
    },
    /// No candidate pose clears the margin (or fewer than asked for).
    NotEnoughPoses {
        /// Poses asked for.
        requested: usize,
        /// Admissible candidates found.
        available: usize,
    },
}

impl fmt::Display for CalibrationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::TooFewPoints {
                given,
                needed,
                fitted,
            } => write!(
                f,
                "too few points: {given} given, {needed} needed for {fitted} fitted quantities"
            ),
            Self::LengthMismatch { theta_a, p } => write!(
                f,
                "theta_a has {theta_a} rows but p has {p}: they must be measured together"
            ),
            Self::NonFinite { what, row } => {
                write!(f, "{what} row {row} is not finite (NaN or infinite)")
            }
            Self::NothingToFit => f.write_str("the fit set is empty: nothing to fit"),
            Self::UnknownQuantity { name } => write!(
                f,
                "unknown quantity {name:?}: expected l1, l2, l3, l4, d, offsets or frame"
            ),
            Self::InvalidArgument {
                name,
                expected,
                value,
            } => write!(
                f,
                "argument {name} = {} is invalid: expected {expected}",
                fivebar_core::Shown(*value)
            ),
            Self::Unidentifiable { quantity, rcond } => write!(
                f,
                "the poses cannot identify {quantity}: the scaled Jacobian is rank deficient \
                 (reciprocal condition {rcond:.2e}); spread the poses over the workspace"
            ),
            Self::NotConverged { iterations, rms } => write!(
                f,
                "the fit did not converge after {iterations} iterations (residual RMS {rms:.3e} m)"
            ),
            Self::ForwardKinematics { row, source } => {
                write!(f, "forward kinematics failed at row {row}: {source}")
            }
            Self::InvalidRig(e) => write!(f, "the geometry is not a valid rig: {e}"),
            Self::WrongMode { row } => write!(
                f,
                "row {row} is not in the given working mode for the fitted geometry"
            ),
            Self::NotEnoughPoses {
                requested,
                available,
            } => write!(
                f,
                "{requested} poses asked for but only {available} candidates clear the margin"
            ),
        }
    }
}

impl CalibrationError {
    /// A name for programs (bindings, logs): the variant's name in snake case, e.g.
    /// `"too_few_points"`, `"not_converged"`, `"invalid_rig"`.
    pub fn cause(&self) -> &'static str {
        match self {
            Self::TooFewPoints { .. } => "too_few_points",
            Self::LengthMismatch { .. } => "length_mismatch",
            Self::NonFinite { .. } => "non_finite",
            Self::NothingToFit => "nothing_to_fit",
            Self::UnknownQuantity { .. } => "unknown_quantity",
            Self::InvalidArgument { .. } => "invalid_argument",
            Self::Unidentifiable { .. } => "unidentifiable",
            Self::NotConverged { .. } => "not_converged",
            Self::ForwardKinematics { .. } => "forward_kinematics",
            Self::InvalidRig(_) => "invalid_rig",
            Self::WrongMode { .. } => "wrong_mode",
            Self::NotEnoughPoses { .. } => "not_enough_poses",
        }
    }
}

impl std::error::Error for CalibrationError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::ForwardKinematics { source, .. } | Self::InvalidRig(source) => Some(source),
            _ => None,
        }
    }
}

/// The full parameter vector `[l1, l2, l3, l4, d, oA, oC, x0, y0, φ]`.
type Full = [f64; NQ];

fn nominal_vector(nominal: &FiveBar<f64>) -> Full {
    let p = nominal.params();
    [p.l1, p.l2, p.l3, p.l4, p.d, 0.0, 0.0, 0.0, 0.0, 0.0]
}

fn rig_of(nominal: &FiveBar<f64>, x: &Full) -> Result<FiveBar<f64>, fivebar_core::Error> {
    let [l1, l2, l3, l4, d, ..] = *x;
    FiveBar::new(Params {
        l1,
        l2,
        l3,
        l4,
        d,
        ..*nominal.params()
    })
}

fn frame_of(x: &Full) -> Frame {
    Frame {
        x0: x[7],
        y0: x[8],
        phi: x[9],
    }
}

/// The derivatives of P with respect to `[l1, l2, l3, l4, d, θ1, θ3]` at a configuration,
/// by implicit differentiation of the loop closure (module docs).
fn point_jacobian(rig: &FiveBar<f64>, q: &Configuration<f64>) -> [Vector2<f64>; 7] {
    let pr = rig.params();
    let u2 = q.p - q.b;
    let u4 = q.p - q.d;
    let det = u2.x * u4.y - u2.y * u4.x;
    // M dP = (r0, r1) with M = [u2ᵀ; u4ᵀ]; a type II pose (det -> 0) is kept off by the
    // planner's margin, and a zero det gives infinities that the caller refuses.
    let solve =
        |r0: f64, r1: f64| Vector2::new(u4.y * r0 - u2.y * r1, -u4.x * r0 + u2.x * r1) / det;
    let perp = |v: &Vector2<f64>| Vector2::new(-v.y, v.x);
    let (e1, e3) = (q.e[0], q.e[2]);
    [
        solve(u2.dot(&e1), 0.0),
        solve(pr.l2, 0.0),
        solve(0.0, u4.dot(&e3)),
        solve(0.0, pr.l4),
        solve(0.5 * u2.x, -0.5 * u4.x),
        solve(u2.dot(&perp(&e1)) * pr.l1, 0.0),
        solve(0.0, u4.dot(&perp(&e3)) * pr.l3),
    ]
}

/// Residuals (2N) and, if asked, the full Jacobian (2N × 10) of the model at `x`.
/// Errors: the row whose forward kinematics fails, or an invalid rig.
fn model(
    nominal: &FiveBar<f64>,
    assembly: Assembly,
    theta_a: &[[f64; 2]],
    p: &[[f64; 2]],
    x: &Full,
    jacobian: bool,
) -> Result<(DVector<f64>, Option<DMatrix<f64>>), CalibrationError> {
    let rig = rig_of(nominal, x).map_err(CalibrationError::InvalidRig)?;
    let frame = frame_of(x);
    let n = theta_a.len();
    let mut r = DVector::zeros(2 * n);
    let mut jac = jacobian.then(|| DMatrix::zeros(2 * n, NQ));
    for (k, (t, m)) in theta_a.iter().zip(p).enumerate() {
        let th = Vector2::new(t[0] + x[5], t[1] + x[6]);
        let q = rig
            .forward_kinematics(th, assembly)
            .map_err(|source| CalibrationError::ForwardKinematics { row: k, source })?;
        let pm = Vector2::new(m[0], m[1]);
        let res = q.p - frame.to_robot(pm);
        r[2 * k] = res.x;
        r[2 * k + 1] = res.y;
        if let Some(j) = jac.as_mut() {
            let dp = point_jacobian(&rig, &q);
            // θ = reading + offset: the offsets' columns are the angles'.
            for (col, v) in dp.iter().enumerate() {
                j[(2 * k, col)] = v.x;
                j[(2 * k + 1, col)] = v.y;
            }
            let rp = frame.to_robot(pm) - Vector2::new(frame.x0, frame.y0);
            j[(2 * k, 7)] = -1.0;
            j[(2 * k + 1, 8)] = -1.0;
            // d(R p)/dφ = R p turned a quarter turn.
            j[(2 * k, 9)] = rp.y;
            j[(2 * k + 1, 9)] = -rp.x;
        }
    }
    Ok((r, jac))
}

/// The residuals and their Jacobian with respect to the fitted quantities (columns in the
/// model's order) at the given rig, offsets and frame: exposed so that the analytic
/// Jacobian can be checked against finite differences.
///
/// Residual k is $P(\hat\theta_k + o) - R(\varphi) p_k - (x_0, y_0)$, rows interleaved
/// `[x0, y0, x1, y1, ...]`. Errors as [`calibrate`]'s for bad rows.
#[allow(clippy::too_many_arguments)]
pub fn residuals(
    theta_a: &[[f64; 2]],
    p: &[[f64; 2]],
    rig: &FiveBar<f64>,
    offsets: Vector2<f64>,
    frame: Frame,
    assembly: Assembly,
    fit: &FitSet,
) -> Result<(DVector<f64>, DMatrix<f64>), CalibrationError> {
    check_rows(theta_a, p)?;
    let mut x = nominal_vector(rig);
    x[5] = offsets.x;
    x[6] = offsets.y;
    x[7] = frame.x0;
    x[8] = frame.y0;
    x[9] = frame.phi;
    let (r, j) = model(rig, assembly, theta_a, p, &x, true)?;
    let cols = column_indices(fit);
    let j = j.unwrap_or_else(|| DMatrix::zeros(r.len(), NQ));
    Ok((r, j.select_columns(cols.iter())))
}

fn column_indices(fit: &FitSet) -> Vec<usize> {
    fit.quantities().into_iter().map(Quantity::index).collect()
}

fn check_rows(theta_a: &[[f64; 2]], p: &[[f64; 2]]) -> Result<(), CalibrationError> {
    if theta_a.len() != p.len() {
        return Err(CalibrationError::LengthMismatch {
            theta_a: theta_a.len(),
            p: p.len(),
        });
    }
    for (what, rows) in [("theta_a", theta_a), ("p", p)] {
        if let Some(row) = rows.iter().position(|r| !r.iter().all(|v| v.is_finite())) {
            return Err(CalibrationError::NonFinite { what, row });
        }
    }
    Ok(())
}

fn needed_rows(fitted: usize) -> usize {
    // 2N > n leaves at least one degree of freedom for the noise estimate.
    fitted / 2 + 1
}

/// Column norms of `j` (a zero column gets 1, so that rank tests still see it as zero).
fn column_norms(j: &DMatrix<f64>) -> DVector<f64> {
    DVector::from_iterator(
        j.ncols(),
        j.column_iter().map(|c| {
            let n = c.norm();
            if n > 0.0 && n.is_finite() { n } else { 1.0 }
        }),
    )
}

/// Rank check and covariance of the column-scaled Jacobian: `(condition, diag((JᵀJ)⁻¹))`.
/// Errors: rank deficiency, naming the quantity with the largest share of the free
/// direction.
fn spectrum(
    j: &DMatrix<f64>,
    quantities: &[Quantity],
    rank_tolerance: f64,
) -> Result<(f64, Vec<f64>), CalibrationError> {
    let norms = column_norms(j);
    let mut js = j.clone();
    for (mut c, n) in js.column_iter_mut().zip(norms.iter()) {
        c /= *n;
    }
    let ncols = js.ncols();
    let svd = js.svd(false, true);
    let s = &svd.singular_values;
    let (mut imax, mut imin) = (0, 0);
    for (i, v) in s.iter().enumerate() {
        if *v > s[imax] {
            imax = i;
        }
        if *v < s[imin] {
            imin = i;
        }
    }
    let (smax, smin) = (s[imax], s[imin]);
    let rcond = if smax > 0.0 { smin / smax } else { 0.0 };
    let Some(vt) = svd.v_t.as_ref() else {
        return Err(CalibrationError::Unidentifiable {
            quantity: quantities.first().copied().unwrap_or(Quantity::L1),
            rcond,
        });
    };
    if !rcond.is_finite() || rcond < rank_tolerance {
        let row = vt.row(imin);
        let mut best = 0;
        for (i, v) in row.iter().enumerate() {
            if v.abs() > row[best].abs() {
                best = i;
            }
        }
        return Err(CalibrationError::Unidentifiable {
            quantity: quantities.get(best).copied().unwrap_or(Quantity::L1),
            rcond,
        });
    }
    // (JsᵀJs)⁻¹ = V S⁻² Vᵀ, then undo the scaling: J = Js N.
    let diag = (0..ncols)
        .map(|c| {
            let v: f64 = vt
                .column(c)
                .iter()
                .zip(s.iter())
                .map(|(v, s)| (v / s).powi(2))
                .sum();
            v / (norms[c] * norms[c])
        })
        .collect();
    Ok((1.0 / rcond, diag))
}

/// [`calibrate_with`] with the default [`CalibrateOptions`].
///
/// `theta_a`: encoder readings `[θ1, θ3]` (rad) per row; `p`: the end effector measured in
/// the outside frame (m), same rows; `nominal`: the starting geometry (and the inertial
/// terms kept in the result); `mode`: the working mode the rig runs in (every fitted row is
/// checked to lie in it); `assembly`: the forward kinematics branch; `fit`: the quantities to
/// fit.
pub fn calibrate(
    theta_a: &[[f64; 2]],
    p: &[[f64; 2]],
    nominal: &FiveBar<f64>,
    mode: WorkingMode,
    assembly: Assembly,
    fit: &FitSet,
) -> Result<Calibration, CalibrationError> {
    calibrate_with(
        theta_a,
        p,
        nominal,
        mode,
        assembly,
        fit,
        &CalibrateOptions::default(),
    )
}

/// Fits the chosen quantities by Levenberg–Marquardt from the nominal (offsets zero, frame
/// the identity); see the module docs for the model.
///
/// Errors, checked in this order: [`CalibrationError::NothingToFit`],
/// [`CalibrationError::LengthMismatch`], [`CalibrationError::NonFinite`] (the first bad row),
/// [`CalibrationError::TooFewPoints`], [`CalibrationError::ForwardKinematics`] at the
/// nominal, [`CalibrationError::Unidentifiable`] (at the nominal and at the solution),
/// [`CalibrationError::NotConverged`], [`CalibrationError::WrongMode`].
#[allow(clippy::too_many_arguments)]
pub fn calibrate_with(
    theta_a: &[[f64; 2]],
    p: &[[f64; 2]],
    nominal: &FiveBar<f64>,
    mode: WorkingMode,
    assembly: Assembly,
    fit: &FitSet,
    options: &CalibrateOptions,
) -> Result<Calibration, CalibrationError> {
    let quantities = fit.quantities();
    let nfit = quantities.len();
    if nfit == 0 {
        return Err(CalibrationError::NothingToFit);
    }
    check_rows(theta_a, p)?;
    let needed = needed_rows(nfit);
    if theta_a.len() < needed {
        return Err(CalibrationError::TooFewPoints {
            given: theta_a.len(),
            needed,
            fitted: nfit,
        });
    }
    let cols = column_indices(fit);
    let eval = |x: &Full, jac: bool| {
        model(nominal, assembly, theta_a, p, x, jac).map(|(r, j)| {
            let j = j.map(|j| j.select_columns(cols.iter()));
            (r, j)
        })
    };
    let mut x = nominal_vector(nominal);
    let (mut r, j0) = eval(&x, true)?;
    let mut j = j0.unwrap_or_else(|| DMatrix::zeros(r.len(), nfit));
    spectrum(&j, &quantities, options.rank_tolerance)?;

    let mut cost = r.norm_squared();
    let mut scale = column_norms(&j);
    let mut lambda = 1e-3;
    let mut iterations = 0;
    let mut converged = false;
    while iterations < options.max_iterations {
        iterations += 1;
        for (s, c) in scale.iter_mut().zip(j.column_iter()) {
            *s = s.max(c.norm());
        }
        let mut js = j.clone();
        for (mut c, s) in js.column_iter_mut().zip(scale.iter()) {
            c /= *s;
        }
        let svd = js.clone().svd(true, true);
        let (Some(u), Some(vt)) = (svd.u.as_ref(), svd.v_t.as_ref()) else {
            break;
        };
        let ur = u.transpose() * &r;
        let smax = svd.singular_values.max();
        // Damped step in scaled variables: δs = -Σ s/(s² + λ s_max²) (uᵀr) v.
        let mut ds = DVector::zeros(nfit);
        for (i, s) in svd.singular_values.iter().enumerate() {
            let w = s / (s * s + lambda * smax * smax);
            ds -= vt.row(i).transpose() * (w * ur[i]);
        }
        let mut trial = x;
        for (k, col) in cols.iter().enumerate() {
            trial[*col] += ds[k] / scale[k];
        }
        let xs_norm = cols
            .iter()
            .zip(scale.iter())
            .map(|(c, s)| (x[*c] * s).powi(2))
            .sum::<f64>()
            .sqrt();
        let small_step = ds.norm() <= 1e-12 * (xs_norm + 1e-12);
        // Predicted reduction of the linear model, to tell stagnation at round-off apart
        // from a bad step.
        let predicted = cost - (&r + &js * &ds).norm_squared();
        match eval(&trial, true) {
            Ok((rt, Some(jt))) if rt.norm_squared() <= cost => {
                let ct = rt.norm_squared();
                let gain = cost - ct;
                x = trial;
                r = rt;
                j = jt;
                lambda = (lambda / 3.0).max(1e-15);
                cost = ct;
                if small_step || gain <= 1e-15 * cost || cost == 0.0 {
                    converged = true;
                    break;
                }
            }
            _ => {
                if small_step || predicted <= 1e-15 * cost {
                    converged = true;
                    break;
                }
                lambda = (lambda * 4.0).min(1e16);
            }
        }
    }
    let n2 = r.len() as f64;
    let rms = (cost / n2).sqrt();
    if !converged {
        return Err(CalibrationError::NotConverged { iterations, rms });
    }
    let (condition, diag) = spectrum(&j, &quantities, options.rank_tolerance)?;
    let dof = n2 - nfit as f64;
    let sigma2 = cost / dof;
    let std = diag.iter().map(|v| (sigma2 * v).sqrt()).collect();
    let rig = rig_of(nominal, &x).map_err(CalibrationError::InvalidRig)?;
    let offsets = Vector2::new(x[5], x[6]);
    for (k, t) in theta_a.iter().enumerate() {
        let th = Vector2::new(t[0], t[1]) + offsets;
        let q = rig
            .forward_kinematics(th, assembly)
            .map_err(|source| CalibrationError::ForwardKinematics { row: k, source })?;
        if q.working_mode() != mode {
            return Err(CalibrationError::WrongMode { row: k });
        }
    }
    Ok(Calibration {
        rig,
        offsets,
        frame: frame_of(&x),
        rms,
        fitted: quantities,
        std,
        condition,
        iterations,
    })
}

/// Plans `n` calibration poses on the nominal rig: a grid of candidate points over the
/// reachable workspace of `mode`, kept where the assembly is `assembly` and every
/// singularity measure is at least `margin` (dimensionless, as a path's margin; the rig's
/// own margin is the floor), then a greedy D-optimal choice: each pose added is the one
/// that most increases $\det(J^T J)$ of the column-scaled Jacobian of the fit. The
/// expected standard deviations are $\sigma\sqrt{\mathrm{diag}(J^T J)^{-1}}$ at the nominal
/// for `noise_std` σ (m) on each measured coordinate; add the encoders' effect to σ if it
/// matters (a count of 2π/32,000 rad at 0.25 m is 49 µm, its uniform rounding 14 µm RMS).
///
/// Errors: [`CalibrationError::InvalidArgument`] for a margin outside [0, 1) or a negative
/// or non-finite noise; [`CalibrationError::NothingToFit`];
/// [`CalibrationError::TooFewPoints`]; [`CalibrationError::NotEnoughPoses`];
/// [`CalibrationError::Unidentifiable`] if even the plan cannot identify the set.
pub fn plan_poses(
    nominal: &FiveBar<f64>,
    n: usize,
    mode: WorkingMode,
    assembly: Assembly,
    margin: f64,
    noise_std: f64,
    fit: &FitSet,
) -> Result<PosePlan, CalibrationError> {
    // The core's checks, reported as this function's arguments.
    let argument = |r: Result<f64, fivebar_core::Error>| match r {
        Err(fivebar_core::Error::InvalidParameter {
            name,
            expected,
            value,
        }) => Err(CalibrationError::InvalidArgument {
            name,
            expected,
            value,
        }),
        _ => Ok(()),
    };
    argument(fivebar_core::fraction("margin", margin))?;
    argument(fivebar_core::nonnegative("noise_std", noise_std))?;
    let quantities = fit.quantities();
    let nfit = quantities.len();
    if nfit == 0 {
        return Err(CalibrationError::NothingToFit);
    }
    let needed = needed_rows(nfit);
    if n < needed {
        return Err(CalibrationError::TooFewPoints {
            given: n,
            needed,
            fitted: nfit,
        });
    }
    let cands = candidates(nominal, mode, assembly, margin.max(nominal.margin()));
    if cands.len() < n {
        return Err(CalibrationError::NotEnoughPoses {
            requested: n,
            available: cands.len(),
        });
    }
    let cols = column_indices(fit);
    let thetas: Vec<[f64; 2]> = cands.iter().map(|(t, _)| *t).collect();
    let points: Vec<[f64; 2]> = cands.iter().map(|(_, p)| *p).collect();
    let x = nominal_vector(nominal);
    let (_, jall) = model(nominal, assembly, &thetas, &points, &x, true)?;
    let jall = jall
        .unwrap_or_else(|| DMatrix::zeros(2 * thetas.len(), NQ))
        .select_columns(cols.iter());
    // Scale the columns once over all candidates, so that metres and radians weigh alike.
    let norms = column_norms(&jall);
    let mut js = jall.clone();
    for (mut c, s) in js.column_iter_mut().zip(norms.iter()) {
        c /= *s;
    }
    let rows = |k: usize| js.rows(2 * k, 2).into_owned();
    // Greedy D-optimal: det(M + JₖᵀJₖ) = det(M) det(I + Jₖ M⁻¹ Jₖᵀ); M starts as a small
    // ridge so that the first picks are well defined.
    let mut info = DMatrix::<f64>::identity(nfit, nfit) * 1e-6;
    let mut chosen: Vec<usize> = Vec::with_capacity(n);
    let mut used = vec![false; cands.len()];
    for _ in 0..n {
        let Some(minv) = info.clone().try_inverse() else {
            break;
        };
        let mut best: Option<(usize, f64)> = None;
        for (k, u) in used.iter().enumerate() {
            if *u {
                continue;
            }
            let jk = rows(k);
            let g = DMatrix::<f64>::identity(2, 2) + &jk * &minv * jk.transpose();
            let gain = g.determinant();
            if best.is_none_or(|(_, b)| gain > b) {
                best = Some((k, gain));
            }
        }
        let Some((k, _)) = best else { break };
        let jk = rows(k);
        info += jk.transpose() * &jk;
        if let Some(u) = used.get_mut(k) {
            *u = true;
        }
        chosen.push(k);
    }
    let theta_a: Vec<[f64; 2]> = chosen
        .iter()
        .filter_map(|k| thetas.get(*k).copied())
        .collect();
    let p: Vec<[f64; 2]> = chosen
        .iter()
        .filter_map(|k| points.get(*k).copied())
        .collect();
    let (_, j) = model(nominal, assembly, &theta_a, &p, &x, true)?;
    let j = j
        .unwrap_or_else(|| DMatrix::zeros(2 * theta_a.len(), NQ))
        .select_columns(cols.iter());
    let (condition, diag) = spectrum(&j, &quantities, CalibrateOptions::default().rank_tolerance)?;
    Ok(PosePlan {
        theta_a,
        p,
        fitted: quantities,
        expected_std: diag.iter().map(|v| noise_std * v.sqrt()).collect(),
        condition,
    })
}

/// Grid points of the workspace that pass the margin, as (motor angles, P).
fn candidates(
    rig: &FiveBar<f64>,
    mode: WorkingMode,
    assembly: Assembly,
    margin: f64,
) -> Vec<([f64; 2], [f64; 2])> {
    const GRID: usize = 48;
    let pr = rig.params();
    let half = 0.5 * pr.d;
    let (xmin, xmax) = (-half - pr.l3 - pr.l4, half + pr.l1 + pr.l2);
    let reach = (pr.l1 + pr.l2).max(pr.l3 + pr.l4);
    let (ymin, ymax) = (-reach, reach);
    let mut out = Vec::new();
    for i in 0..=GRID {
        for k in 0..=GRID {
            let pt = Vector2::new(
                xmin + (xmax - xmin) * i as f64 / GRID as f64,
                ymin + (ymax - ymin) * k as f64 / GRID as f64,
            );
            let Ok(q) = rig.ik_configuration(pt, mode) else {
                continue;
            };
            if q.assembly() != assembly {
                continue;
            }
            if q.singularity().check(margin).is_err() {
                continue;
            }
            // The forward kinematics of those angles must give the point back (the branch
            // the fit will use).
            let Ok(f) = rig.forward_kinematics(q.theta_a, assembly) else {
                continue;
            };
            if (f.p - pt).norm() > 1e-9 * reach {
                continue;
            }
            out.push(([q.theta_a.x, q.theta_a.y], [pt.x, pt.y]));
        }
    }
    out
}

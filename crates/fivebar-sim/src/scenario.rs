//! What a run simulates: the plant, the controller's model of it, the path, the controller
//! and its gains, the sensors and the rates.

use fivebar_core::{
    Assembly, Circle, Compensation, FourierSeries, Params, PointToPoint, WorkingMode,
};
use nalgebra::Vector2;

use crate::{ForceField, HardStops, SimError};

/// The path P is asked to follow.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TrajectorySpec {
    /// A circle traced counter-clockwise, ramped up from rest (see [`Circle`]).
    Circle(Circle<f64>),
    /// A straight move with quintic time scaling, from rest to rest.
    PointToPoint(PointToPoint<f64>),
    /// A joint-space path: a Fourier series of the active angles from rest to rest (an
    /// excitation for identification, e.g. from `fivebar_fit::design_excitation`), in the
    /// given assembly mode; checked on the model like the others, and within the torque
    /// limit with room for feedback (`fivebar_core::ExcitationCheck`).
    Excitation {
        /// The series of θ1 and θ3.
        series: FourierSeries<f64>,
        /// The assembly mode it runs in.
        assembly: Assembly,
    },
}

impl TrajectorySpec {
    /// Length of the path, s.
    pub fn duration(&self) -> f64 {
        match self {
            Self::Circle(c) => c.duration,
            Self::PointToPoint(p) => p.duration,
            Self::Excitation { series, .. } => series.duration,
        }
    }
}

/// Gains of the joint-independent PD(+I) law, `τ = Kp e + Kd ė + Ki ∫e` per motor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PdGains {
    /// Stiffness, N m/rad. Tuned: 900.
    pub kp: f64,
    /// Damping, N m s/rad. Tuned: 3.5.
    pub kd: f64,
    /// Integral gain, N m/(rad s); 0 for plain PD.
    pub ki: f64,
}

impl PdGains {
    /// Checked gains.
    ///
    /// Errors: [`fivebar_core::Error::InvalidParameter`] for a gain that is not finite and
    /// >= 0.
    pub fn new(kp: f64, kd: f64, ki: f64) -> Result<Self, fivebar_core::Error> {
        let nonnegative = fivebar_core::nonnegative::<f64>;
        Ok(Self {
            kp: nonnegative("kp", kp)?,
            kd: nonnegative("kd", kd)?,
            ki: nonnegative("ki", ki)?,
        })
    }

    /// PD as tuned on the default rig's plant for the paper's circle (crate docs, "Gains"):
    /// Kp = 900 N m/rad, Kd = 3.5 N m s/rad, no integral term.
    pub const TUNED: Self = Self {
        kp: 900.0,
        kd: 3.5,
        ki: 0.0,
    };

    /// PD with an integral term, tuned on its own (crate docs, "Gains"):
    /// Kp = 800 N m/rad, Kd = 3 N m s/rad, Ki = 20,000 N m/(rad s).
    pub const TUNED_PID: Self = Self {
        kp: 800.0,
        kd: 3.0,
        ki: 20_000.0,
    };
}

/// The outer loop of a computed-torque law: critically damped (for `damping = 1`),
/// `Kp = ωn²`, `Kd = 2 ζ ωn`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CtGains {
    /// Outer-loop natural frequency ωn, rad/s. Tuned: 50.
    pub natural_frequency: f64,
    /// Damping ratio ζ (1 = critical).
    pub damping: f64,
}

impl CtGains {
    /// Checked gains.
    ///
    /// Errors: [`fivebar_core::Error::InvalidParameter`] for a natural frequency or damping
    /// that is not finite and >= 0, or one whose `Kp` or `Kd` overflows.
    pub fn new(natural_frequency: f64, damping: f64) -> Result<Self, fivebar_core::Error> {
        fivebar_core::nonnegative("natural_frequency", natural_frequency)?;
        fivebar_core::nonnegative("damping", damping)?;
        let g = Self {
            natural_frequency,
            damping,
        };
        let ok = g.kp().is_finite() && g.kd().is_finite();
        let expected = "a value with finite gains kp, kd";
        fivebar_core::check_param("natural_frequency", expected, natural_frequency, ok)?;
        Ok(g)
    }

    /// Gains for the integral law ([`ControllerSpec::ComputedTorqueIntegral`]): as
    /// [`CtGains::new`], and the law's gains (`Kp`, `Kd` and `Ki = ωn³`,
    /// `fivebar_core::ComputedTorqueIntegral::pole_gains`) must be finite too.
    ///
    /// Errors: [`fivebar_core::Error::InvalidParameter`] as [`CtGains::new`], or for a
    /// natural frequency whose integral-law gains overflow.
    pub fn integral(natural_frequency: f64, damping: f64) -> Result<Self, fivebar_core::Error> {
        let g = Self::new(natural_frequency, damping)?;
        let (kp, kd, ki) =
            fivebar_core::ComputedTorqueIntegral::<f64>::pole_gains(natural_frequency, damping);
        let ok = kp.is_finite() && kd.is_finite() && ki.is_finite();
        let expected = "a value with finite gains kp, kd and ki = natural_frequency^3";
        fivebar_core::check_param("natural_frequency", expected, natural_frequency, ok)?;
        Ok(g)
    }

    /// Computed torque as tuned on the default rig's plant (crate docs, "Gains"):
    /// ωn = 50 rad/s, ζ = 1.
    pub const TUNED: Self = Self {
        natural_frequency: fivebar_core::paper::CT_NATURAL_FREQUENCY,
        damping: fivebar_core::paper::CT_DAMPING,
    };

    /// Computed torque with integral action as tuned on the default rig's plant against the
    /// mismatch study's model errors (crate docs, "Gains"): a real pole at -ωn and a pair
    /// at ωn = 90 rad/s, ζ = 0.5. Stiffer than [`CtGains::TUNED`]: its integral gain, not
    /// its feedback, is what a wrong model needs; the low ζ keeps `Kp` and `Kd`, which carry
    /// the encoder noise, down.
    pub const TUNED_INTEGRAL: Self = Self {
        natural_frequency: 90.0,
        damping: 0.5,
    };

    /// `Kp = ωn²`, 1/s².
    pub const fn kp(&self) -> f64 {
        self.natural_frequency * self.natural_frequency
    }

    /// `Kd = 2 ζ ωn`, 1/s.
    pub const fn kd(&self) -> f64 {
        2.0 * self.damping * self.natural_frequency
    }
}

/// The computed-torque laws a [`CtGains`] drives, each a [`ControllerSpec`] variant.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CtLaw {
    /// [`ControllerSpec::ComputedTorque`].
    ComputedTorque,
    /// [`ControllerSpec::ComputedTorqueIntegral`].
    Integral,
    /// [`ControllerSpec::AdaptiveComputedTorque`].
    Adaptive,
}

impl CtLaw {
    /// Every law, in the order of [`ControllerSpec`]'s variants.
    pub const ALL: [Self; 3] = [Self::ComputedTorque, Self::Integral, Self::Adaptive];

    /// A name for programs (bindings): `"computed_torque"`, `"integral"` or `"adaptive"`.
    pub fn name(self) -> &'static str {
        match self {
            Self::ComputedTorque => "computed_torque",
            Self::Integral => "integral",
            Self::Adaptive => "adaptive",
        }
    }

    /// The law of that [`name`](Self::name).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|l| l.name() == name)
    }

    /// The law's tuned gains: [`CtGains::TUNED_INTEGRAL`] for the integral law,
    /// [`CtGains::TUNED`] for the others.
    pub fn tuned(self) -> CtGains {
        match self {
            Self::Integral => CtGains::TUNED_INTEGRAL,
            Self::ComputedTorque | Self::Adaptive => CtGains::TUNED,
        }
    }

    /// Gains checked for this law: [`CtGains::integral`] for the integral law,
    /// [`CtGains::new`] for the others.
    ///
    /// Errors: those of the constructor.
    pub fn gains(
        self,
        natural_frequency: f64,
        damping: f64,
    ) -> Result<CtGains, fivebar_core::Error> {
        match self {
            Self::Integral => CtGains::integral(natural_frequency, damping),
            Self::ComputedTorque | Self::Adaptive => CtGains::new(natural_frequency, damping),
        }
    }

    /// The outer loop's `(Kp, Kd)` the law runs with these gains, 1/s² and 1/s: those of
    /// the pole placement (`fivebar_core::ComputedTorqueIntegral::pole_gains`) for the
    /// integral law, [`CtGains::kp`] and [`CtGains::kd`] for the others.
    pub fn outer_gains(self, g: CtGains) -> (f64, f64) {
        match self {
            Self::Integral => {
                let (kp, kd, _) = fivebar_core::ComputedTorqueIntegral::<f64>::pole_gains(
                    g.natural_frequency,
                    g.damping,
                );
                (kp, kd)
            }
            Self::ComputedTorque | Self::Adaptive => (g.kp(), g.kd()),
        }
    }

    /// The controller: this law with these gains.
    pub fn spec(self, g: CtGains) -> ControllerSpec {
        match self {
            Self::ComputedTorque => ControllerSpec::ComputedTorque(g),
            Self::Integral => ControllerSpec::ComputedTorqueIntegral(g),
            Self::Adaptive => ControllerSpec::AdaptiveComputedTorque(g),
        }
    }
}

/// Gains of the task-space impedance law at P.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImpedanceGains {
    /// Stiffness along x and y, N/m. Typical: 500..3000.
    pub stiffness: [f64; 2],
    /// Damping along x and y, N s/m. Typical: 5..30.
    pub damping: [f64; 2],
    /// What of the rig's own dynamics the law compensates.
    pub compensation: Compensation,
}

impl ImpedanceGains {
    /// A stiff spring at P for the default rig: K = 1500 N/m, D = 15 N s/m on both axes,
    /// gravity and friction compensated.
    pub const STIFF: Self = Self {
        stiffness: [1500.0, 1500.0],
        damping: [15.0, 15.0],
        compensation: Compensation::GravityFriction,
    };
}

/// The control law and its gains. All saturate at [`Scenario::torque_limit`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ControllerSpec {
    /// Joint-independent PD(+I) (no model).
    Pd(PdGains),
    /// The paper's computed-torque law through W, on the scenario's `model`.
    ComputedTorque(CtGains),
    /// Task-space impedance at P (`fivebar_core::Impedance`): `F = K (p_d - p) +
    /// D (ṗ_d - ṗ)`, `τ = Jᵀ F` plus the chosen compensation, on the scenario's `model`.
    Impedance(ImpedanceGains),
    /// Computed torque with integral action on the outer loop and anti-windup
    /// (`fivebar_core::ComputedTorqueIntegral::with_poles`): a real pole at `-ωn` and the
    /// pair `s² + 2ζωn s + ωn²` (ζ = 1: a triple pole).
    ComputedTorqueIntegral(CtGains),
    /// Adaptive computed torque (`fivebar_core::AdaptiveComputedTorque`): the scenario's
    /// `model` is its prior, the base parameters, friction included, are estimated online.
    AdaptiveComputedTorque(CtGains),
}

impl ControllerSpec {
    /// [`PdGains::TUNED`].
    pub const PD: Self = Self::Pd(PdGains::TUNED);
    /// [`PdGains::TUNED_PID`].
    pub const PID: Self = Self::Pd(PdGains::TUNED_PID);
    /// [`CtGains::TUNED`].
    pub const COMPUTED_TORQUE: Self = Self::ComputedTorque(CtGains::TUNED);
    /// [`ImpedanceGains::STIFF`].
    pub const IMPEDANCE: Self = Self::Impedance(ImpedanceGains::STIFF);
    /// [`CtGains::TUNED_INTEGRAL`].
    pub const COMPUTED_TORQUE_INTEGRAL: Self =
        Self::ComputedTorqueIntegral(CtGains::TUNED_INTEGRAL);
    /// Adaptive computed torque with [`CtGains::TUNED`]'s outer loop.
    pub const ADAPTIVE: Self = Self::AdaptiveComputedTorque(CtGains::TUNED);

    /// The tuned laws by the names [`ControllerSpec::tuned`] takes.
    pub const TUNED: [(&'static str, Self); 6] = [
        ("pd", Self::PD),
        ("pid", Self::PID),
        ("computed_torque", Self::COMPUTED_TORQUE),
        ("computed_torque_integral", Self::COMPUTED_TORQUE_INTEGRAL),
        ("adaptive", Self::ADAPTIVE),
        ("impedance", Self::IMPEDANCE),
    ];

    /// The tuned law of that name in [`ControllerSpec::TUNED`], or of that short
    /// [`name`](Self::name) (`"ct"`, `"ct+i"`), in any case.
    pub fn tuned(name: &str) -> Option<Self> {
        Self::TUNED
            .into_iter()
            .find(|(key, law)| {
                key.eq_ignore_ascii_case(name) || law.name().eq_ignore_ascii_case(name)
            })
            .map(|(_, law)| law)
    }

    /// The computed-torque law and its gains (None for PD and impedance): the inverse of
    /// [`CtLaw::spec`].
    pub fn computed_torque(&self) -> Option<(CtLaw, CtGains)> {
        match *self {
            Self::ComputedTorque(g) => Some((CtLaw::ComputedTorque, g)),
            Self::ComputedTorqueIntegral(g) => Some((CtLaw::Integral, g)),
            Self::AdaptiveComputedTorque(g) => Some((CtLaw::Adaptive, g)),
            Self::Pd(_) | Self::Impedance(_) => None,
        }
    }

    /// A short name for tables and logs: `"PD"`, `"PID"`, `"CT"`, `"CT+I"`, `"Adaptive CT"`
    /// or `"Impedance"`.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Pd(g) if g.ki > 0.0 => "PID",
            Self::Pd(_) => "PD",
            Self::ComputedTorque(_) => "CT",
            Self::ComputedTorqueIntegral(_) => "CT+I",
            Self::AdaptiveComputedTorque(_) => "Adaptive CT",
            Self::Impedance(_) => "Impedance",
        }
    }
}

impl std::fmt::Display for ControllerSpec {
    /// The gains with their units, e.g. `Kp 900 N m/rad, Kd 3.5 N m s/rad`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Pd(PdGains { kp, kd, ki }) if *ki > 0.0 => {
                write!(f, "Kp {kp} N m/rad, Kd {kd} N m s/rad, Ki {ki} N m/(rad s)")
            }
            Self::Pd(PdGains { kp, kd, .. }) => write!(f, "Kp {kp} N m/rad, Kd {kd} N m s/rad"),
            Self::ComputedTorque(g) | Self::AdaptiveComputedTorque(g) => {
                write!(f, "wn {} rad/s, zeta {}", g.natural_frequency, g.damping)
            }
            Self::ComputedTorqueIntegral(g) => write!(
                f,
                "poles at -wn and wn {} rad/s, zeta {}",
                g.natural_frequency, g.damping
            ),
            Self::Impedance(g) => write!(
                f,
                "K {:?} N/m, D {:?} N s/m, {:?}",
                g.stiffness, g.damping, g.compensation
            ),
        }
    }
}

/// How the controller gets the active joint rates from the encoders.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum VelocityEstimate {
    /// An alpha-beta-gamma tracking observer on the encoder angles
    /// ([`fivebar_core::TrackingObserver`]), triple pole at `bandwidth_hz`.
    Observer {
        /// Pole location, Hz.
        bandwidth_hz: f64,
    },
    /// Backward difference of successive encoder angles (lags half a sample).
    Difference,
    /// The plant's true rates (an ideal sensor, for reference).
    Exact,
}

impl VelocityEstimate {
    /// The tracking observer's tuned bandwidth, Hz (crate docs, "Gains").
    pub const OBSERVER_BANDWIDTH_HZ: f64 = fivebar_core::paper::OBSERVER_BANDWIDTH_HZ;

    /// A name for programs (bindings, logs): `"observer"`, `"difference"` or `"exact"`.
    pub fn kind(&self) -> &'static str {
        match self {
            Self::Observer { .. } => "observer",
            Self::Difference => "difference",
            Self::Exact => "exact",
        }
    }

    /// The estimate of that [`kind`](Self::kind), an observer's at `bandwidth_hz`.
    pub fn from_kind(kind: &str, bandwidth_hz: f64) -> Option<Self> {
        Self::all(bandwidth_hz)
            .into_iter()
            .find(|v| v.kind() == kind)
    }

    /// Every estimate, an observer's at `bandwidth_hz`.
    pub fn all(bandwidth_hz: f64) -> [Self; 3] {
        [
            Self::Observer { bandwidth_hz },
            Self::Difference,
            Self::Exact,
        ]
    }

    /// The observer's bandwidth, Hz (None for the other estimates).
    pub fn bandwidth_hz(&self) -> Option<f64> {
        match self {
            Self::Observer { bandwidth_hz } => Some(*bandwidth_hz),
            _ => None,
        }
    }

    /// The estimate each law does best with on the default rig (crate docs, "Gains"): PD
    /// (stiff, so a filter's lag destabilises it) takes the backward difference; computed
    /// torque a 100 Hz tracking observer.
    pub fn tuned_for(controller: &ControllerSpec) -> Self {
        match controller {
            ControllerSpec::Pd(_) => Self::Difference,
            _ => Self::Observer {
                bandwidth_hz: Self::OBSERVER_BANDWIDTH_HZ,
            },
        }
    }
}

/// What goes wrong in a [`FaultSpec`]. `joint` and `motor` are 0 for A (θ1), 1 for C (θ3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FaultKind {
    /// The encoder reads `counts` counts off (added to its reading) while the fault lasts:
    /// a step in the reading at the start, and back at the end.
    EncoderGlitch {
        /// Which joint.
        joint: u8,
        /// Counts added, nonzero (a 32,000-count encoder: 1,000 counts = 0.196 rad).
        counts: i64,
    },
    /// The encoder keeps the reading it had when the fault began.
    StuckEncoder {
        /// Which joint.
        joint: u8,
    },
    /// The motor delivers no torque (the law's command is still recorded in `tau1`/`tau3`).
    DeadMotor {
        /// Which motor.
        motor: u8,
    },
    /// The joint's reading is NaN: the core's tick refuses it and commands zero torque
    /// (the record's `tick_error`), and the run goes on.
    NanReading {
        /// Which joint.
        joint: u8,
    },
    /// Both motors apply the torque commanded one period earlier (a lost or late bus frame).
    DelayedTorque,
}

impl FaultKind {
    /// A short name for tables: `"glitch"`, `"stuck"`, `"dead motor"`, `"NaN"`, `"delay"`.
    pub fn name(&self) -> &'static str {
        match self {
            Self::EncoderGlitch { .. } => "glitch",
            Self::StuckEncoder { .. } => "stuck",
            Self::DeadMotor { .. } => "dead motor",
            Self::NanReading { .. } => "NaN",
            Self::DelayedTorque => "delay",
        }
    }
}

/// A fault injected into a run: `kind` from `start` for `duration` seconds (active at the
/// ticks with `start <= t < start + duration`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FaultSpec {
    /// What goes wrong.
    pub kind: FaultKind,
    /// When it begins, s from the start of the run (>= 0).
    pub start: f64,
    /// How long it lasts, s (> 0).
    pub duration: f64,
}

impl FaultSpec {
    /// Whether the fault is active at time `t` (s).
    pub fn active(&self, t: f64) -> bool {
        t >= self.start && t < self.start + self.duration
    }
}

/// Most faults a [`Scenario`] holds.
pub const MAX_FAULTS: usize = 4;

/// The time interval over which the summary figures are taken, s. Where it holds no tick
/// of the run (a run cut shorter than its start), the whole run is scored instead;
/// [`crate::Summary::window`] tells which.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
// As the pair (start, end).
#[serde(into = "(f64, f64)")]
pub struct ScoreWindow {
    /// First scored time, s (inclusive).
    pub start: f64,
    /// Last scored time, s (inclusive).
    pub end: f64,
}

impl From<ScoreWindow> for (f64, f64) {
    fn from(w: ScoreWindow) -> Self {
        (w.start, w.end)
    }
}

impl ScoreWindow {
    /// The window a path is scored over in a run of `duration` seconds: for a circle
    /// [`ScoreWindow::for_circle`] (cut to the run), for any other path the whole run.
    pub fn default_for(trajectory: &TrajectorySpec, duration: f64) -> Self {
        match trajectory {
            TrajectorySpec::Circle(c) => {
                let w = Self::for_circle(c);
                Self {
                    start: w.start.min(duration),
                    end: w.end.min(duration).max(w.start.min(duration)),
                }
            }
            TrajectorySpec::PointToPoint(_) | TrajectorySpec::Excitation { .. } => Self {
                start: 0.0,
                end: duration,
            },
        }
    }

    /// The window for a circle: from one full turn after the speed ramp has ended to the
    /// start of the ramp down, so neither the start from rest nor the settling after it
    /// counts.
    pub fn for_circle(circle: &Circle<f64>) -> Self {
        let period = std::f64::consts::TAU / circle.rate();
        Self {
            start: circle.ramp + period,
            end: circle.duration - circle.ramp,
        }
    }
}

/// A closed-loop run: everything it needs, in SI units.
///
/// Start from [`Scenario::paper`] and change fields; [`crate::run`] validates it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scenario {
    /// The real rig the physics engine simulates: geometry, masses, rotor inertia, payload,
    /// gravity and friction (the friction acts on the plant only through the physics).
    pub plant: Params<f64>,
    /// The controller's model of the rig (computed torque uses it; PD ignores it). Equal to
    /// `plant` for an exact model; differ to study mismatch.
    pub model: Params<f64>,
    /// The path of P. It is checked up front on the model and the plant: it must stay in the
    /// workspace of `mode`, clear of singularities by `path_margin`.
    pub trajectory: TrajectorySpec,
    /// Working mode the rig runs in (elbow signs). The usual one: elbows outward.
    pub mode: WorkingMode,
    /// Smallest singularity measure the path may reach (dimensionless). Default
    /// [`fivebar_core::PATH_MARGIN`].
    pub path_margin: f64,
    /// The control law and its gains.
    pub controller: ControllerSpec,
    /// Motor torque limit, N m, both motors. The paper: 1.
    pub torque_limit: f64,
    /// Control rate, Hz; the torque is held between ticks. The paper: 400.
    pub control_rate: f64,
    /// Physics steps per control tick (>= 1); the physics rate is `control_rate * substeps`
    /// and must be at least 2 kHz. Default 5 (2 kHz at 400 Hz control).
    pub substeps: u32,
    /// rapier solver iterations per physics step, each a substep of the integration (see
    /// [`crate::PlantConfig::solver_iterations`]). Default 2, so the plant integrates at
    /// 4 kHz: with real encoders the figures do not change beyond 2, but with exact rates
    /// computed torque's error is first order in the integration step (20 um at 2 kHz,
    /// 10 um at 4 kHz, 4 um at 16 kHz).
    pub solver_iterations: usize,
    /// Encoder counts per revolution; 0 reads the plant's angles exactly. The paper: 32,000.
    pub encoder_counts: u32,
    /// The encoders' zero offsets at A and C, rad: the plant's true angle minus what the
    /// encoder reads (so `true = reading + offset`, as `fivebar_fit::calibrate` and
    /// `fivebar_core::Homing` report them). Zero for encoders zeroed exactly.
    pub encoder_offset: Vector2<f64>,
    /// Hard stops on the motor joints of the plant (for homing); none by default.
    pub hard_stops: HardStops,
    /// A force from outside acting on P, evaluated every physics step; none by default.
    pub external_force: ForceField,
    /// How the controller gets the joint rates.
    pub velocity: VelocityEstimate,
    /// The desired acceleration (the feed-forward) is taken this fraction of a control period
    /// ahead of the tick, at the middle of the interval the torque is held over when 0.5.
    /// Default 0.5.
    pub feedforward_lead: f64,
    /// Rate of the log's `/scene` channel (the linkage drawing), Hz; 0 writes no scene.
    /// Default [`Scenario::SCENE_RATE`]: what a viewer needs, a fraction of the cost of
    /// drawing every tick. The record channel keeps every tick whatever this is.
    pub scene_rate: f64,
    /// Simulated time, s.
    pub duration: f64,
    /// Where the summary figures are taken.
    pub score: ScoreWindow,
    /// Faults to inject (sensor, actuator, timing), in any order; `None` slots are unused.
    /// None by default.
    pub faults: [Option<FaultSpec>; MAX_FAULTS],
    /// Wrap the law in the core's [`fivebar_core::Supervisor`] with its default thresholds
    /// ([`fivebar_core::SupervisorConfig::new`] at this control period and torque limit);
    /// its mode and detections go to the record. Off by default.
    pub supervised: bool,
}

impl Scenario {
    /// Number of full-speed turns [`Scenario::paper`] scores.
    pub const PAPER_SCORED_TURNS: u32 = 3;

    /// Default rate of the log's scene channel, Hz.
    pub const SCENE_RATE: f64 = 30.0;

    /// The paper's motors' torque limit, N m.
    pub const PAPER_TORQUE_LIMIT: f64 = fivebar_core::paper::TORQUE_LIMIT;

    /// The paper's control rate, Hz.
    pub const PAPER_CONTROL_RATE: f64 = fivebar_core::paper::CONTROL_RATE;

    /// The paper's encoders, counts per revolution ([`fivebar_core::Encoder::PAPER_COUNTS`]).
    pub const PAPER_ENCODER_COUNTS: u32 = fivebar_core::Encoder::PAPER_COUNTS;

    /// The paper's experiment on the project's default rig with an exact model: the 0.1 m
    /// circle at 0.3142 m/s about (0, 0.25) m, 400 Hz control, 1 N m limit, 32,000-count
    /// encoders, the rate estimate [`VelocityEstimate::tuned_for`] the controller; 0.5 s ramp
    /// up, one settling turn,
    /// [`Scenario::PAPER_SCORED_TURNS`] scored turns, 0.5 s ramp down.
    pub fn paper(controller: ControllerSpec) -> Self {
        Self::circle(controller, Self::PAPER_SCORED_TURNS)
    }

    /// As [`Scenario::paper`] with `scored_turns` scored turns of the circle (at least 1).
    pub fn circle(controller: ControllerSpec, scored_turns: u32) -> Self {
        let mut circle = Circle::paper(0.0);
        let period = std::f64::consts::TAU / circle.rate();
        circle.duration = 2.0 * circle.ramp + period * f64::from(1 + scored_turns.max(1));
        let rig = Params::default_rig();
        Self {
            plant: rig,
            model: rig,
            trajectory: TrajectorySpec::Circle(circle),
            mode: WorkingMode::OUTWARD,
            path_margin: fivebar_core::PATH_MARGIN,
            controller,
            torque_limit: Self::PAPER_TORQUE_LIMIT,
            control_rate: Self::PAPER_CONTROL_RATE,
            substeps: 5,
            solver_iterations: 2,
            encoder_counts: Self::PAPER_ENCODER_COUNTS,
            encoder_offset: Vector2::zeros(),
            hard_stops: HardStops::default(),
            external_force: ForceField::None,
            velocity: VelocityEstimate::tuned_for(&controller),
            feedforward_lead: 0.5,
            scene_rate: Self::SCENE_RATE,
            duration: circle.duration,
            score: ScoreWindow::for_circle(&circle),
            faults: [None; MAX_FAULTS],
            supervised: false,
        }
    }

    /// A point-to-point move of P from `start` to `end` (m) in `move_time` seconds on the
    /// default rig, followed by `hold` seconds at rest at the end; the whole run is scored.
    ///
    /// Errors: [`SimError::InvalidScenario`] naming `move_time` (not > 0) or `hold` (< 0);
    /// the core's refusal of a point that is NaN or infinite; what [`Scenario::validate`]
    /// refuses (the controller's gains).
    pub fn point_to_point(
        controller: ControllerSpec,
        start: Vector2<f64>,
        end: Vector2<f64>,
        move_time: f64,
        hold: f64,
    ) -> Result<Self, SimError> {
        // Checked under their own names: the move's `duration` is `move_time`.
        SimError::setting(fivebar_core::positive("move_time", move_time))?;
        SimError::setting(fivebar_core::nonnegative("hold", hold))?;
        let mut s = Self::paper(controller);
        s.trajectory = TrajectorySpec::PointToPoint(PointToPoint::new(start, end, move_time)?);
        s.duration = move_time + hold;
        s.score = ScoreWindow {
            start: 0.0,
            end: s.duration,
        };
        s.validate()?;
        Ok(s)
    }

    /// This scenario on another path, run for the path's duration and scored over its
    /// default window ([`ScoreWindow::default_for`]).
    pub fn with_trajectory(self, trajectory: TrajectorySpec) -> Self {
        let duration = trajectory.duration();
        Self {
            trajectory,
            duration,
            score: ScoreWindow::default_for(&trajectory, duration),
            ..self
        }
    }

    /// This scenario run for `duration` s, its scoring window the default for its path
    /// over that time ([`ScoreWindow::default_for`]).
    pub fn with_duration(self, duration: f64) -> Self {
        Self {
            duration,
            score: ScoreWindow::default_for(&self.trajectory, duration),
            ..self
        }
    }

    /// This scenario with `fault` in its first free slot. Errors: all
    /// [`MAX_FAULTS`] slots taken ([`SimError::InvalidScenario`], `"faults"`).
    pub fn with_fault(mut self, fault: FaultSpec) -> Result<Self, SimError> {
        match self.faults.iter_mut().find(|f| f.is_none()) {
            Some(slot) => {
                *slot = Some(fault);
                Ok(self)
            }
            None => Err(SimError::InvalidScenario {
                name: "faults",
                expected: "at most MAX_FAULTS (4) faults",
                value: (MAX_FAULTS + 1) as f64,
            }),
        }
    }

    /// The faults active at time `t` (s).
    pub fn active_faults(&self, t: f64) -> impl Iterator<Item = FaultKind> + '_ {
        self.faults
            .iter()
            .flatten()
            .filter(move |f| f.active(t))
            .map(|f| f.kind)
    }

    /// Control period, s.
    pub fn control_period(&self) -> f64 {
        1.0 / self.control_rate
    }

    /// Physics step, s.
    pub fn physics_step(&self) -> f64 {
        1.0 / (self.control_rate * f64::from(self.substeps))
    }

    /// Number of control ticks the run takes (one sample of every series each).
    pub fn steps(&self) -> usize {
        // One sample at t = 0 and one per tick up to the duration.
        (self.duration * self.control_rate + 1e-9).floor() as usize + 1
    }

    /// The most control ticks a run may have (about 3 days at 400 Hz; each tick is a row
    /// of every series).
    pub const MAX_STEPS: f64 = 1e8;

    /// Checks the settings that need no model (the rigs and the path are checked by
    /// [`crate::run`] through the core).
    pub fn validate(&self) -> Result<(), SimError> {
        let bad = |name, expected, value| {
            Err(SimError::InvalidScenario {
                name,
                expected,
                value,
            })
        };
        use fivebar_core::{nonnegative, open_fraction, positive, unit_interval};
        let check = SimError::setting::<f64>;
        check(positive("control_rate", self.control_rate))?;
        if self.substeps == 0 {
            return bad("substeps", "an integer >= 1", 0.0);
        }
        if self.control_rate * f64::from(self.substeps) < 2000.0 - 1e-9 {
            return bad(
                "substeps",
                "control_rate * substeps >= 2000 Hz",
                f64::from(self.substeps),
            );
        }
        if self.solver_iterations == 0 {
            return bad("solver_iterations", "an integer >= 1", 0.0);
        }
        check(positive("torque_limit", self.torque_limit))?;
        check(positive("duration", self.duration))?;
        // steps() sizes every series: a run of more ticks than memory can hold is refused
        // here, not by an allocation failure.
        if self.duration * self.control_rate > Self::MAX_STEPS {
            return bad(
                "duration",
                "at most 1e8 control ticks (duration * control_rate <= 1e8)",
                self.duration,
            );
        }
        check(unit_interval("feedforward_lead", self.feedforward_lead))?;
        for (name, v) in [
            ("encoder_offset_A", self.encoder_offset.x),
            ("encoder_offset_C", self.encoder_offset.y),
        ] {
            check(fivebar_core::finite_value(name, v))?;
        }
        self.external_force.validate()?;
        check(nonnegative("scene_rate", self.scene_rate))?;
        check(open_fraction("path_margin", self.path_margin))?;
        if !(self.score.start.is_finite()
            && self.score.end.is_finite()
            && self.score.start >= 0.0
            && self.score.end >= self.score.start)
        {
            return bad("score", "finite, 0 <= start <= end", self.score.start);
        }
        for f in self.faults.iter().flatten() {
            check(nonnegative("faults.start", f.start))?;
            check(positive("faults.duration", f.duration))?;
            match f.kind {
                FaultKind::EncoderGlitch { joint, counts } => {
                    if joint > 1 {
                        return bad("faults.joint", "0 (A) or 1 (C)", f64::from(joint));
                    }
                    if counts == 0 || counts.unsigned_abs() >= 1 << 40 {
                        return bad("faults.counts", "nonzero, |counts| < 2^40", counts as f64);
                    }
                }
                FaultKind::StuckEncoder { joint } | FaultKind::NanReading { joint } => {
                    if joint > 1 {
                        return bad("faults.joint", "0 (A) or 1 (C)", f64::from(joint));
                    }
                }
                FaultKind::DeadMotor { motor } => {
                    if motor > 1 {
                        return bad("faults.motor", "0 (A) or 1 (C)", f64::from(motor));
                    }
                }
                FaultKind::DelayedTorque => {}
            }
        }
        match self.velocity {
            VelocityEstimate::Observer { bandwidth_hz } => {
                check(positive("velocity.bandwidth_hz", bandwidth_hz))?;
            }
            VelocityEstimate::Difference | VelocityEstimate::Exact => {}
        }
        // Each law's gains by that law's own check (a new law must say which here).
        match self.controller {
            ControllerSpec::Pd(PdGains { kp, kd, ki }) => {
                SimError::setting(PdGains::new(kp, kd, ki))?;
            }
            ControllerSpec::ComputedTorque(g)
            | ControllerSpec::ComputedTorqueIntegral(g)
            | ControllerSpec::AdaptiveComputedTorque(g) => {
                if let Some((law, _)) = self.controller.computed_torque() {
                    SimError::setting(law.gains(g.natural_frequency, g.damping))?;
                }
            }
            // The law's own constructor checks its gains (symmetric, positive
            // semi-definite).
            ControllerSpec::Impedance(_) => {}
        }
        Ok(())
    }
}

impl Default for Scenario {
    /// [`Scenario::paper`] with computed torque.
    fn default() -> Self {
        Self::paper(ControllerSpec::COMPUTED_TORQUE)
    }
}

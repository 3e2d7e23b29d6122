//! The conformance cases' arithmetic, shared word for word by the host generator
//! (`fw/host`) and the firmware: one function per kind of case, generic over the scalar, so
//! that the host's f32 and f64 results and the chip's come from the same source.
//!
//! Inputs are stored in f64 and converted to the working precision with `as`-like rounding
//! (`nalgebra::convert`), on both sides alike.

use fivebar_core::nalgebra::{self, RealField, Vector2};
use fivebar_core::{
    Assembly, Circle, ComputedTorque, Controller, Encoder, FiveBar, JointPoint, JointState,
    JointTrajectory, PATH_MARGIN, Rates, Tick, TrackingObserver, WorkingMode, paper,
};

/// Most outputs a case has.
pub const MAX_OUT: usize = 6;

/// Tolerance of the chip's f64 results against the host's f64 (relative, see
/// [`rel_error`]).
pub const F64_TOL: f64 = 1e-12;

/// Tolerance of the chip's f32 results against the host's f64.
pub const F32_TOL: f64 = 1e-5;

/// Control period of the paper's experiment, s.
pub const DT: f64 = paper::CONTROL_PERIOD;

/// What a case computes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Kind {
    /// Forward kinematics: `[θ1, θ3]` → `[Px, Py, sin θ2, sin θ4, sin(φ4-φ2)]`.
    Fk = 0,
    /// Inverse kinematics (outward mode): `[Px, Py]` → `[θ1, θ3]`.
    Ik = 1,
    /// Jacobian: `[θ1, θ3]` → J row-major (4).
    J = 2,
    /// The passive part of W: `[θ1, θ3]` → G row-major (4).
    W = 3,
    /// Inverse dynamics: `[θ1, θ3, ω1, ω3, α1, α3]` → τ (2).
    Id = 4,
    /// Forward dynamics: `[θ1, θ3, ω1, ω3, τ1, τ3]` → α (2).
    Fd = 5,
    /// One computed-torque step: `[θ, ω, θd, ωd, αd]` (10) → torque, demanded (4).
    Ct = 6,
    /// One tick of the whole loop on the paper's circle, in sequence from k = 0:
    /// `[k, count A, count C]` → torque, demanded, estimated rate (6).
    Tick = 7,
}

impl Kind {
    /// All kinds, in table order.
    pub const ALL: [Kind; 8] = [
        Kind::Fk,
        Kind::Ik,
        Kind::J,
        Kind::W,
        Kind::Id,
        Kind::Fd,
        Kind::Ct,
        Kind::Tick,
    ];

    /// Short name, as printed.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Fk => "FK",
            Kind::Ik => "IK",
            Kind::J => "J",
            Kind::W => "W",
            Kind::Id => "ID",
            Kind::Fd => "FD",
            Kind::Ct => "CT",
            Kind::Tick => "tick",
        }
    }

    /// Number of outputs.
    pub fn outputs(self) -> usize {
        match self {
            Kind::Fk => 5,
            Kind::Ik | Kind::Id | Kind::Fd => 2,
            Kind::J | Kind::W | Kind::Ct => 4,
            Kind::Tick => 6,
        }
    }
}

/// A scalar's conversion from the stored f64 inputs.
#[inline(always)]
pub fn r<T: RealField + Copy>(x: f64) -> T {
    nalgebra::convert::<f64, T>(x)
}

fn v2<T: RealField + Copy>(a: f64, b: f64) -> Vector2<T> {
    Vector2::new(r(a), r(b))
}

/// The rig every case runs on.
pub fn rig<T: RealField + Copy>() -> FiveBar<T> {
    FiveBar::default_rig()
}

/// The assembly mode of the paper's circle on the default rig.
pub const ASSEMBLY: Assembly = Assembly::Negative;

/// The paper's computed-torque law as tuned (ωn = 50 rad/s, ζ = 1, 1 N m motors).
pub fn ct<T: RealField + Copy>() -> Option<ComputedTorque<T>> {
    let (wn, zeta) = (r(paper::CT_NATURAL_FREQUENCY), r(paper::CT_DAMPING));
    ComputedTorque::new(rig(), ASSEMBLY, wn, zeta, r(paper::TORQUE_LIMIT)).ok()
}

/// The paper's circle over 3 s, checked in joint space in the outward mode.
pub fn path<T: RealField + Copy>() -> Option<JointTrajectory<T, Circle<T>>> {
    path_for(3.0)
}

/// The paper's circle lasting `duration` s (ramps included), checked as the simulator's
/// runner checks it: outward mode, the usual margin, every half period.
pub fn path_for<T: RealField + Copy>(duration: f64) -> Option<JointTrajectory<T, Circle<T>>> {
    JointTrajectory::new(
        rig(),
        Circle::paper(r(duration)),
        WorkingMode::OUTWARD,
        r(PATH_MARGIN),
        r(DT * 0.5),
    )
    .ok()
}

/// The whole tick of the paper's experiment: 32,000-count encoders, observer at 100 Hz,
/// the circle, computed torque, feed-forward half a period ahead.
pub type PaperTick<T> = Tick<T, JointTrajectory<T, Circle<T>>, ComputedTorque<T>>;

/// A fresh [`PaperTick`] on the 3 s circle.
pub fn tick<T: RealField + Copy>() -> Option<PaperTick<T>> {
    tick_for(3.0)
}

/// A fresh [`PaperTick`] on the circle lasting `duration` s.
pub fn tick_for<T: RealField + Copy>(duration: f64) -> Option<PaperTick<T>> {
    let obs = TrackingObserver::new(r(DT), r(paper::OBSERVER_BANDWIDTH_HZ)).ok()?;
    Tick::new(
        Encoder::default(),
        Rates::Observer(obs),
        path_for(duration)?,
        ct()?,
        r(DT),
        r(0.5),
    )
    .ok()
}

/// Evaluates a stateless case; `None` if the core returned an error (no case is meant to).
#[inline(never)]
pub fn eval<T: RealField + Copy>(kind: Kind, x: &[f64; 10]) -> Option<[T; MAX_OUT]> {
    let z = T::zero();
    let fb = rig::<T>();
    let th = v2::<T>(x[0], x[1]);
    Some(match kind {
        Kind::Fk => {
            let q = fb.forward_kinematics(th, ASSEMBLY).ok()?;
            [q.p.x, q.p.y, q.sin2(), q.sin4(), q.sin24(), z]
        }
        Kind::Ik => {
            let t = fb.inverse_kinematics(th, WorkingMode::OUTWARD).ok()?;
            [t.x, t.y, z, z, z, z]
        }
        Kind::J => {
            let q = fb.forward_kinematics(th, ASSEMBLY).ok()?;
            let j = fb.jacobian(&q).ok()?;
            [j.m11, j.m12, j.m21, j.m22, z, z]
        }
        Kind::W => {
            let q = fb.forward_kinematics(th, ASSEMBLY).ok()?;
            let g = fb.passive_jacobian(&q).ok()?;
            [g.m11, g.m12, g.m21, g.m22, z, z]
        }
        Kind::Id => {
            let q = fb.forward_kinematics(th, ASSEMBLY).ok()?;
            let t = fb
                .inverse_dynamics(&q, v2(x[2], x[3]), v2(x[4], x[5]))
                .ok()?;
            [t.x, t.y, z, z, z, z]
        }
        Kind::Fd => {
            let q = fb.forward_kinematics(th, ASSEMBLY).ok()?;
            let a = fb
                .forward_dynamics(&q, v2(x[2], x[3]), v2(x[4], x[5]))
                .ok()?;
            [a.x, a.y, z, z, z, z]
        }
        Kind::Ct => {
            let mut law = ct::<T>()?;
            let m = JointState {
                theta: th,
                omega: v2(x[2], x[3]),
            };
            let d = JointPoint {
                theta: v2(x[4], x[5]),
                omega: v2(x[6], x[7]),
                alpha: v2(x[8], x[9]),
            };
            let o = law.step(&m, &d).ok()?;
            [o.torque.x, o.torque.y, o.demanded.x, o.demanded.y, z, z]
        }
        Kind::Tick => return None,
    })
}

/// One tick case on a running [`PaperTick`]: `x = [k, count A, count C, ..]`.
#[inline(never)]
pub fn eval_tick<T: RealField + Copy>(t: &mut PaperTick<T>, x: &[f64; 10]) -> Option<[T; MAX_OUT]> {
    let o = t.step(x[0] as u64, [x[1] as i64, x[2] as i64]);
    if !o.status.is_ok() {
        return None;
    }
    Some([
        o.torque.x,
        o.torque.y,
        o.demanded.x,
        o.demanded.y,
        o.measured.omega.x,
        o.measured.omega.y,
    ])
}

/// Relative error of `got` against `want` on one case: the largest `|got_i - want_i|` over
/// the case's largest `|want_i|` (so that an output that happens to cross zero is judged on
/// the case's scale, not its own). Zero when both are exactly equal.
pub fn rel_error(got: &[f64], want: &[f64]) -> f64 {
    let mut scale = 0.0f64;
    let mut diff = 0.0f64;
    for (g, w) in got.iter().zip(want) {
        scale = scale.max(w.abs());
        let d = (g - w).abs();
        // NaN compares false: make it the worst possible error.
        diff = if d.is_nan() {
            f64::INFINITY
        } else {
            diff.max(d)
        };
    }
    if diff == 0.0 {
        0.0
    } else if scale > 0.0 {
        diff / scale
    } else {
        f64::INFINITY
    }
}

//! The seeded inputs every benchmark walks, and the loop that walks them.

use std::hint::black_box;

use criterion::{Bencher, Criterion};
use fivebar_core::nalgebra::Vector2;
use fivebar_core::{Assembly, Configuration, FiveBar, JointPoint, JointState, WorkingMode};

/// How many configurations the set holds.
pub const SET: usize = 128;

/// Singularity measures of every configuration in the set are at least this (the
/// trajectories' usual margin is 0.05).
const CLEAR: f64 = 0.1;

/// SplitMix64: tiny, seedable and the same on every platform and version.
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[lo, hi)`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
    }

    /// Both components uniform in `[-r, r)`.
    pub fn vec2(&mut self, r: f64) -> Vector2<f64> {
        Vector2::new(self.uniform(-r, r), self.uniform(-r, r))
    }
}

/// One benchmark input: a configuration of the default rig in its usual modes (elbows
/// outward, assembly negative) and a motion through it.
#[derive(Clone, Copy)]
pub struct Sample {
    /// P, m.
    pub p: Vector2<f64>,
    /// The closed configuration at P.
    pub q: Configuration<f64>,
    /// Active rates, rad/s.
    pub omega: Vector2<f64>,
    /// Active accelerations, rad/s².
    pub alpha: Vector2<f64>,
    /// Motor torques, N m.
    pub tau: Vector2<f64>,
    /// The configuration as a desired trajectory point.
    pub desired: JointPoint<f64>,
    /// What the encoders and the observer report: the desired point plus a tracking error
    /// of a few mrad and a few hundredths of rad/s.
    pub measured: JointState<f64>,
}

/// The set: points drawn uniformly over a box around the workspace, kept when reachable in
/// the usual modes and clear of both singularity types.
pub fn samples() -> Vec<Sample> {
    let rig = FiveBar::<f64>::default_rig();
    let p = rig.params();
    let reach = p.l1 + p.l2 + p.d / 2.0;
    let mut rng = Rng(0xF1FE_BA25);
    let mut set = Vec::with_capacity(SET);
    while set.len() < SET {
        let point = Vector2::new(rng.uniform(-reach, reach), rng.uniform(0.0, reach));
        let Ok(q) = rig.ik_configuration(point, WorkingMode::OUTWARD) else {
            continue;
        };
        if q.singularity().min().1 < CLEAR || q.assembly() != Assembly::Negative {
            continue;
        }
        let (omega, alpha, tau) = (rng.vec2(5.0), rng.vec2(100.0), rng.vec2(1.0));
        let desired = JointPoint {
            theta: q.theta_a,
            omega,
            alpha,
        };
        let measured = JointState {
            theta: q.theta_a + rng.vec2(5e-3),
            omega: omega + rng.vec2(5e-2),
        };
        set.push(Sample {
            p: point,
            q,
            omega,
            alpha,
            tau,
            desired,
            measured,
        });
    }
    set
}

/// Times `f` on one input per iteration, walking `set` round and round.
pub fn walk<I, O>(b: &mut Bencher<'_>, set: &[I], mut f: impl FnMut(&I) -> O) {
    let mut i = 0;
    b.iter(|| {
        i += 1;
        if i == set.len() {
            i = 0;
        }
        black_box(f(black_box(&set[i])))
    });
}

/// The cost of the walk itself, to read the others against.
pub fn bench(c: &mut Criterion) {
    let set = samples();
    c.bench_function("overhead/walk", |b| walk(b, &set, |s| s.p));
}

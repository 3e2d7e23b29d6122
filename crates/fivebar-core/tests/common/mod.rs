//! Shared helpers of the integration tests: a seeded PRNG, the case-count knob, the test
//! rigs, configuration sampling, an independent forward and inverse kinematics, and a
//! tracker that reports the worst error of a property.

// Each test binary uses only some of these helpers.
#![allow(dead_code)]

use std::f64::consts::PI;

use fivebar_core::nalgebra::{SVector, Vector2};
use fivebar_core::{
    Assembly, Chain, Configuration, ControlOutput, FiveBar, Link, Params, Sign, SingularityKind,
    WorkingMode, wrap_angle,
};

/// SplitMix64: tiny, seedable, good enough to spread test cases.
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    /// A generator for one test; `FIVEBAR_SEED` shifts every test's stream at once.
    pub fn new(tag: u64) -> Self {
        let base = std::env::var("FIVEBAR_SEED")
            .ok()
            .and_then(|s| s.parse::<u64>().ok())
            .unwrap_or(0x5eed_f17e_0bad_cafe);
        Self(base ^ tag.wrapping_mul(0x9e37_79b9_7f4a_7c15))
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    /// Log-uniform in [lo, hi), both > 0.
    pub fn log_uniform(&mut self, lo: f64, hi: f64) -> f64 {
        (self.uniform(lo.ln(), hi.ln())).exp()
    }

    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }

    pub fn coin(&mut self) -> bool {
        self.next_u64() & 1 == 1
    }

    pub fn vec2(&mut self, lo: f64, hi: f64) -> Vector2<f64> {
        Vector2::new(self.uniform(lo, hi), self.uniform(lo, hi))
    }

    pub fn assembly(&mut self) -> Assembly {
        if self.coin() {
            Assembly::Positive
        } else {
            Assembly::Negative
        }
    }

    pub fn mode(&mut self) -> WorkingMode {
        WorkingMode::ALL[self.below(4)]
    }
}

/// Cases per property and rig: `FIVEBAR_CASES`, default 2000 (so that each property over
/// the fixed rigs and random rigs runs thousands of cases while the suite stays quick in a
/// debug build); at least 20, so that the checks of what the cases covered have something
/// to count.
pub fn cases() -> usize {
    std::env::var("FIVEBAR_CASES")
        .ok()
        .and_then(|s| s.parse::<usize>().ok())
        .unwrap_or(2000)
        .max(20)
}

/// Sampled configurations stay at least this far from every singularity.
pub const MIN_MEASURE: f64 = 0.05;

/// An asymmetric rig with every optional term switched on: l1 != l3, l2 != l4, unequal
/// masses, centres of mass off mid-link (one behind its joint), rotor inertia, a payload
/// on the left chain, gravity with a tilt, viscous and Coulomb friction.
pub fn asym_params() -> Params<f64> {
    Params {
        l1: 0.18,
        l2: 0.27,
        l3: 0.22,
        l4: 0.24,
        d: 0.12,
        links: [
            Link {
                mass: 0.35,
                com: 0.06,
                inertia: 1.4e-3,
            },
            Link {
                mass: 0.15,
                com: 0.17,
                inertia: 6.0e-4,
            },
            Link {
                mass: 0.28,
                com: -0.03,
                inertia: 1.9e-3,
            },
            Link {
                mass: 0.21,
                com: 0.09,
                inertia: 1.1e-3,
            },
        ],
        rotor: Vector2::new(2.0e-4, 5.0e-5),
        payload: 0.12,
        payload_chain: Chain::Left,
        gravity: Vector2::new(0.8, -9.81),
        viscous: Vector2::new(0.02, 0.035),
        coulomb: Vector2::new(0.01, 0.004),
        margin: 1e-6,
    }
}

pub fn asym_rig() -> FiveBar<f64> {
    FiveBar::new(asym_params()).unwrap()
}

/// The two fixed rigs every property runs on.
pub fn rigs() -> Vec<(&'static str, FiveBar<f64>)> {
    vec![
        ("default", FiveBar::default_rig()),
        ("asymmetric", asym_rig()),
    ]
}

/// A random valid rig with general geometry and every dynamic term random.
pub fn random_params(rng: &mut Rng) -> Params<f64> {
    loop {
        let l1 = rng.uniform(0.08, 0.3);
        let l2 = rng.uniform(0.08, 0.35);
        let l3 = rng.uniform(0.08, 0.3);
        let l4 = rng.uniform(0.08, 0.35);
        let d = if rng.below(10) == 0 {
            0.0
        } else {
            rng.uniform(0.0, 0.25)
        };
        let mut link = |l: f64| {
            let mass = rng.uniform(0.05, 0.6);
            Link {
                mass,
                com: rng.uniform(-0.3, 1.0) * l,
                inertia: mass * l * l * rng.uniform(0.0, 0.2),
            }
        };
        let links = [link(l1), link(l2), link(l3), link(l4)];
        let p = Params {
            l1,
            l2,
            l3,
            l4,
            d,
            links,
            rotor: Vector2::new(rng.uniform(0.0, 5e-4), rng.uniform(0.0, 5e-4)),
            payload: rng.uniform(0.0, 0.3),
            payload_chain: if rng.coin() {
                Chain::Left
            } else {
                Chain::Right
            },
            gravity: rng.vec2(-10.0, 10.0),
            viscous: Vector2::new(rng.uniform(0.0, 0.05), rng.uniform(0.0, 0.05)),
            coulomb: Vector2::new(rng.uniform(0.0, 0.02), rng.uniform(0.0, 0.02)),
            margin: 1e-6,
        };
        // Keep only rigs with a usable workspace: some configuration clear of every
        // singularity must turn up quickly, or sampling would spin.
        let Ok(rig) = FiveBar::new(p) else { continue };
        let usable = (0..2000).any(|_| {
            let theta = rng.vec2(-PI, PI);
            rig.forward_kinematics(theta, rng.assembly())
                .is_ok_and(|q| q.singularity().min().1 >= 2.0 * MIN_MEASURE)
        });
        if usable {
            return p;
        }
    }
}

/// A random configuration of `rig` that assembles, with every singularity measure at or
/// above `min`. Active angles are drawn from (-3π, 3π) so that FK sees unwrapped input.
pub fn sample_config(rng: &mut Rng, rig: &FiveBar<f64>, min: f64) -> Configuration<f64> {
    for _ in 0..1_000_000 {
        let k = if rng.below(4) == 0 { 3.0 } else { 1.0 };
        let theta = rng.vec2(-k * PI, k * PI);
        if let Ok(q) = rig.forward_kinematics(theta, rng.assembly())
            && q.singularity().min().1 >= min
        {
            return q;
        }
    }
    panic!("no configuration with measures >= {min} found");
}

/// A random configuration whose measure of `kind` lies in [lo, hi), built directly rather
/// than by rejection (the bands are thin): for type I, one chain is set to the wanted elbow
/// angle and the other chain reaches its tip by IK; for type II, the motor angle θ3 is
/// solved so that |B - D| gives the wanted angle between links 2 and 4. Panics if none is
/// found (see [`try_sample_near`] for rigs that may not reach the band).
pub fn sample_near(
    rng: &mut Rng,
    rig: &FiveBar<f64>,
    kind: fivebar_core::SingularityKind,
    lo: f64,
    hi: f64,
) -> Configuration<f64> {
    try_sample_near(rng, rig, kind, lo, hi, 1_000_000)
        .unwrap_or_else(|| panic!("no configuration near {kind:?} in [{lo}, {hi}) found"))
}

/// As [`sample_near`], giving up after `tries`: some rigs cannot stretch or fold a chain
/// while the other chain reaches its tip.
pub fn try_sample_near(
    rng: &mut Rng,
    rig: &FiveBar<f64>,
    kind: fivebar_core::SingularityKind,
    lo: f64,
    hi: f64,
    tries: usize,
) -> Option<Configuration<f64>> {
    use fivebar_core::SingularityKind as K;
    let p = *rig.params();
    let (a, c) = (rig.a(), rig.c());
    for _ in 0..tries {
        let mu = rng.uniform(lo, hi);
        let delta = mu.asin();
        // Stretched (near 0) or folded (near π), either side.
        let bend =
            if rng.coin() { delta } else { PI - delta } * if rng.coin() { 1.0 } else { -1.0 };
        let theta = match kind {
            K::TypeIRight => {
                let t1 = rng.uniform(-PI, PI);
                let tip = a + unit(t1) * p.l1 + unit(t1 + bend) * p.l2;
                let root = if rng.coin() { 1.0 } else { -1.0 };
                let Some(t3) = half_angle_ik(tip, c.x, p.l3, p.l4, root) else {
                    continue;
                };
                Vector2::new(t1, t3)
            }
            K::TypeILeft => {
                let t3 = rng.uniform(-PI, PI);
                let tip = c + unit(t3) * p.l3 + unit(t3 + bend) * p.l4;
                let root = if rng.coin() { 1.0 } else { -1.0 };
                let Some(t1) = half_angle_ik(tip, a.x, p.l1, p.l2, root) else {
                    continue;
                };
                Vector2::new(t1, t3)
            }
            K::TypeII => {
                // |B - D|² = l2² + l4² ± 2 l2 l4 cos: links 2 and 4 at angle asin(mu) or
                // π - asin(mu) to each other at P.
                let sgn = if rng.coin() { 1.0 } else { -1.0 };
                let s2 =
                    p.l2 * p.l2 + p.l4 * p.l4 + sgn * 2.0 * p.l2 * p.l4 * (1.0 - mu * mu).sqrt();
                let t1 = rng.uniform(-PI, PI);
                let b = a + unit(t1) * p.l1;
                let bc = b - c;
                let r = bc.norm();
                let cos = (r * r + p.l3 * p.l3 - s2) / (2.0 * p.l3 * r);
                if !(-1.0..=1.0).contains(&cos) {
                    continue;
                }
                let side = if rng.coin() { 1.0 } else { -1.0 };
                Vector2::new(t1, bc.y.atan2(bc.x) + side * cos.acos())
            }
        };
        for asm in [Assembly::Negative, Assembly::Positive] {
            let Ok(q) = rig.forward_kinematics(theta, asm) else {
                continue;
            };
            let s = q.singularity();
            let m = match kind {
                K::TypeIRight => s.type1_right,
                K::TypeILeft => s.type1_left,
                K::TypeII => s.type2,
            };
            if (lo..hi).contains(&m) && rng.coin() {
                return Some(q);
            }
        }
    }
    None
}

/// Tracks the worst error of a property over its cases and reports it.
pub struct Worst {
    name: String,
    tol: f64,
    cases: usize,
    worst: f64,
    at: String,
}

impl Worst {
    pub fn new(name: &str, tol: f64) -> Self {
        Self {
            name: name.to_string(),
            tol,
            cases: 0,
            worst: 0.0,
            at: String::new(),
        }
    }

    /// Records one case's error; `ctx` describes the case if it is the worst so far.
    pub fn record(&mut self, err: f64, ctx: impl FnOnce() -> String) {
        self.cases += 1;
        let err = if err.is_nan() { f64::INFINITY } else { err };
        if err > self.worst || (self.cases == 1 && err >= self.worst) {
            self.worst = err;
            self.at = ctx();
        }
    }

    /// Counts a case that checks something other than a number (an error variant, a flag).
    pub fn count(&mut self) {
        self.cases += 1;
    }

    pub fn worst(&self) -> f64 {
        self.worst
    }

    /// Prints the case count and the worst error, and fails if the worst is over tolerance.
    pub fn finish(self) {
        eprintln!(
            "[property] {}: {} cases, worst {:.3e} (tol {:.1e})",
            self.name, self.cases, self.worst, self.tol
        );
        assert!(self.cases > 0, "{}: no cases ran", self.name);
        assert!(
            self.worst <= self.tol,
            "{}: worst error {:.3e} over tolerance {:.1e} at {}",
            self.name,
            self.worst,
            self.tol,
            self.at
        );
    }
}

/// Wrapped angle difference, for comparing angles modulo 2π.
pub fn ang(a: f64, b: f64) -> f64 {
    wrap_angle(a - b).abs()
}

pub fn unit(a: f64) -> Vector2<f64> {
    Vector2::new(a.cos(), a.sin())
}

pub fn cross(a: &Vector2<f64>, b: &Vector2<f64>) -> f64 {
    a.x * b.y - a.y * b.x
}

/// Everything the independent kinematics below knows of a configuration.
#[derive(Debug, Clone, Copy)]
pub struct Pose {
    /// Absolute link angles φ1 = θ1, φ2 = θ1+θ2, φ3 = θ3, φ4 = θ3+θ4.
    pub phi: [f64; 4],
    pub b: Vector2<f64>,
    pub d: Vector2<f64>,
    pub p: Vector2<f64>,
}

impl Pose {
    /// The test's own singularity measures `(|sin θ2|, |sin θ4|, |sin(φ4-φ2)|)`.
    pub fn measures(&self) -> [f64; 3] {
        let [p1, p2, p3, p4] = self.phi;
        [
            (p2 - p1).sin().abs(),
            (p4 - p3).sin().abs(),
            (p4 - p2).sin().abs(),
        ]
    }

    /// Passive angles `[θ2, θ4]`, wrapped.
    pub fn theta_p(&self) -> Vector2<f64> {
        let [p1, p2, p3, p4] = self.phi;
        Vector2::new(wrap_angle(p2 - p1), wrap_angle(p4 - p3))
    }

    /// `sign sin(φ4 - φ2)`, the assembly mode.
    pub fn assembly(&self) -> Assembly {
        let [_, p2, _, p4] = self.phi;
        if (p4 - p2).sin() < 0.0 {
            Assembly::Negative
        } else {
            Assembly::Positive
        }
    }
}

/// Forward kinematics written independently of the library: the angle of BP is the angle
/// of BD turned by the triangle's angle at B (law of cosines); the assembly sign picks the
/// turn whose `sin(φ4 - φ2)` has that sign.
pub fn own_fk(p: &Params<f64>, theta1: f64, theta3: f64, asm: Assembly) -> Option<Pose> {
    let a = Vector2::new(p.d / 2.0, 0.0);
    let c = Vector2::new(-p.d / 2.0, 0.0);
    let b = a + unit(theta1) * p.l1;
    let d = c + unit(theta3) * p.l3;
    let bd = d - b;
    let s = bd.norm();
    let cos_b = (p.l2 * p.l2 + s * s - p.l4 * p.l4) / (2.0 * p.l2 * s);
    if !(-1.0..=1.0).contains(&cos_b) {
        return None;
    }
    let psi = bd.y.atan2(bd.x);
    let want = match asm {
        Assembly::Negative => -1.0,
        Assembly::Positive => 1.0,
    };
    for turn in [cos_b.acos(), -cos_b.acos()] {
        let phi2 = psi + turn;
        let pp = b + unit(phi2) * p.l2;
        let dp = pp - d;
        let phi4 = dp.y.atan2(dp.x);
        if (phi4 - phi2).sin() * want >= 0.0 {
            return Some(Pose {
                phi: [theta1, phi2, theta3, phi4],
                b,
                d,
                p: pp,
            });
        }
    }
    None
}

/// The paper's eq. (5) half-angle solution for one chain, with the corrected coefficient
/// `β`: `θ = 2 atan2(γ ± sqrt(γ² - (α² - β²)), α + β)` for the chain's motor at `(xm, 0)`.
/// `root` is the sign in front of the square root.
pub fn half_angle_ik(p: Vector2<f64>, xm: f64, la: f64, lb: f64, root: f64) -> Option<f64> {
    // (Px - xm - la C)² + (Py - la S)² = lb²  <=>  α - β C - γ S = 0 with
    let alpha = (p.x - xm).powi(2) + p.y * p.y + la * la - lb * lb;
    let beta = 2.0 * la * (p.x - xm);
    let gamma = 2.0 * la * p.y;
    let disc = gamma * gamma - (alpha * alpha - beta * beta);
    if disc < 0.0 {
        return None;
    }
    Some(wrap_angle(
        2.0 * (gamma + root * disc.sqrt()).atan2(alpha + beta),
    ))
}

/// The square-root signs of eq. (5.a) (left chain, θ3) and (5.b) (right chain, θ1) for the
/// paper's Mode 1..4, as printed in its Table 1.
pub const TABLE1: [(f64, f64); 4] = [(1.0, -1.0), (-1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)];

/// The test's own inverse kinematics: eq. (5) with Table 1's signs for the working mode
/// (the map Mode k = `WorkingMode::ALL[k-1]` is itself a tested property), then the passive
/// link angles from the points. `None` when out of reach.
pub fn own_ik(p: &Params<f64>, pt: Vector2<f64>, mode: WorkingMode) -> Option<Pose> {
    let k = WorkingMode::ALL.iter().position(|m| *m == mode)?;
    let (sa, sb) = TABLE1[k];
    let t3 = half_angle_ik(pt, -p.d / 2.0, p.l3, p.l4, sa)?;
    let t1 = half_angle_ik(pt, p.d / 2.0, p.l1, p.l2, sb)?;
    let a = Vector2::new(p.d / 2.0, 0.0);
    let c = Vector2::new(-p.d / 2.0, 0.0);
    let b = a + unit(t1) * p.l1;
    let d = c + unit(t3) * p.l3;
    let (bp, dp) = (pt - b, pt - d);
    Some(Pose {
        phi: [t1, bp.y.atan2(bp.x), t3, dp.y.atan2(dp.x)],
        b,
        d,
        p: pt,
    })
}

/// The working mode of a pose from its elbow signs.
pub fn pose_mode(pose: &Pose) -> WorkingMode {
    let [p1, p2, p3, p4] = pose.phi;
    WorkingMode {
        right: Sign::of((p2 - p1).sin()),
        left: Sign::of((p4 - p3).sin()),
    }
}

/// Central difference of a vector function of one variable, fourth order.
pub fn diff4<const N: usize>(f: impl Fn(f64) -> SVector<f64, N>, h: f64) -> SVector<f64, N> {
    (f(-2.0 * h) - f(2.0 * h) + (f(h) - f(-h)) * 8.0) / (12.0 * h)
}

/// The same parameters in f32.
pub fn params_f32(p: &Params<f64>) -> Params<f32> {
    let v = |v: Vector2<f64>| Vector2::new(v.x as f32, v.y as f32);
    let l = |l: &Link<f64>| Link {
        mass: l.mass as f32,
        com: l.com as f32,
        inertia: l.inertia as f32,
    };
    Params {
        l1: p.l1 as f32,
        l2: p.l2 as f32,
        l3: p.l3 as f32,
        l4: p.l4 as f32,
        d: p.d as f32,
        links: [
            l(&p.links[0]),
            l(&p.links[1]),
            l(&p.links[2]),
            l(&p.links[3]),
        ],
        rotor: v(p.rotor),
        payload: p.payload as f32,
        payload_chain: p.payload_chain,
        gravity: v(p.gravity),
        viscous: v(p.viscous),
        coulomb: v(p.coulomb),
        margin: p.margin as f32,
    }
}

/// The f32 parameters back in f64 (exactly), so both precisions see the same rig.
pub fn params_f64(p: &Params<f32>) -> Params<f64> {
    let v = |v: Vector2<f32>| Vector2::new(f64::from(v.x), f64::from(v.y));
    let l = |l: &Link<f32>| Link {
        mass: f64::from(l.mass),
        com: f64::from(l.com),
        inertia: f64::from(l.inertia),
    };
    Params {
        l1: f64::from(p.l1),
        l2: f64::from(p.l2),
        l3: f64::from(p.l3),
        l4: f64::from(p.l4),
        d: f64::from(p.d),
        links: [
            l(&p.links[0]),
            l(&p.links[1]),
            l(&p.links[2]),
            l(&p.links[3]),
        ],
        rotor: v(p.rotor),
        payload: f64::from(p.payload),
        payload_chain: p.payload_chain,
        gravity: v(p.gravity),
        viscous: v(p.viscous),
        coulomb: v(p.coulomb),
        margin: f64::from(p.margin),
    }
}

/// Runs `f` for `n` cases on each fixed rig and, if `random` is set, for `n` more cases on
/// a fresh random rig each. `f` gets the generator, the rig and its name.
pub fn each_case(
    tag: u64,
    n: usize,
    random: bool,
    mut f: impl FnMut(&mut Rng, &FiveBar<f64>, &'static str),
) {
    let mut rng = Rng::new(tag);
    for (name, rig) in rigs() {
        for _ in 0..n {
            f(&mut rng, &rig, name);
        }
    }
    if random {
        for _ in 0..n {
            let rig = FiveBar::new(random_params(&mut rng)).unwrap();
            f(&mut rng, &rig, "random");
        }
    }
}

/// Angle steps for [`best_diff`]: a ladder from coarse (truncation-limited near a
/// singularity) to fine (rounding-limited), so that one of them suits any configuration.
pub const LADDER: [f64; 6] = [3e-4, 1e-4, 3e-5, 1e-5, 3e-6, 1e-6];

/// The smallest max-norm distance between `target` and a fourth-order finite difference
/// of `f` (first derivative if `order` is 1, second if 2) over the steps `hs`, stopping at
/// the first step whose distance is at most `enough`. Steps at which `f` fails (the motion
/// left the assembly region) are skipped; `f64::INFINITY` if all fail. A wrong `target` is
/// far from every step's estimate, so this still fails.
pub fn best_diff<const N: usize>(
    f: impl Fn(f64) -> Option<SVector<f64, N>>,
    target: &SVector<f64, N>,
    order: u8,
    hs: &[f64],
    enough: f64,
) -> f64 {
    let mut best = f64::INFINITY;
    for &h in hs {
        let pts: Option<Vec<SVector<f64, N>>> = [-2.0, -1.0, 0.0, 1.0, 2.0]
            .iter()
            .map(|k| f(k * h))
            .collect();
        let Some(v) = pts else { continue };
        let est = if order == 1 {
            (v[0] - v[4] + (v[3] - v[1]) * 8.0) / (12.0 * h)
        } else {
            ((v[3] + v[1]) * 16.0 - v[4] - v[0] - v[2] * 30.0) / (12.0 * h * h)
        };
        best = best.min((target - est).amax());
        if best <= enough {
            break;
        }
    }
    best
}

/// A value from one of several regimes: ordinary (within `±ordinary`), large, huge, tiny.
pub fn wild(rng: &mut Rng, ordinary: f64) -> f64 {
    let s = if rng.coin() { 1.0 } else { -1.0 };
    match rng.below(6) {
        0 => s * rng.log_uniform(1e3, 1e12) * ordinary,
        1 => s * rng.log_uniform(1e100, 1e300),
        2 => s * rng.log_uniform(1e-300, 1e-100),
        _ => rng.uniform(-ordinary, ordinary),
    }
}

/// Two [`wild`] values.
pub fn wild2(rng: &mut Rng, ordinary: f64) -> Vector2<f64> {
    Vector2::new(wild(rng, ordinary), wild(rng, ordinary))
}

/// Active angles: a configuration clear of singularities, one near each kind, one that
/// does not assemble, or wild numbers.
pub fn wild_angles(rng: &mut Rng, rig: &FiveBar<f64>) -> Vector2<f64> {
    match rng.below(6) {
        0 => sample_config(rng, rig, MIN_MEASURE).theta_a(),
        1 => sample_near(rng, rig, SingularityKind::TypeII, 0.0, 0.02).theta_a(),
        2 => sample_near(rng, rig, SingularityKind::TypeIRight, 0.0, 0.02).theta_a(),
        3 => sample_near(rng, rig, SingularityKind::TypeILeft, 0.0, 0.02).theta_a(),
        4 => rng.vec2(-PI, PI),
        _ => wild2(rng, PI),
    }
}

/// A control output is what saturation promises: finite; unsaturated torques equal the
/// demand and lie within the limit; saturated ones sit at the limit with the demand's sign,
/// or at zero with a zero demand (a law whose torque could not be evaluated). Returns the
/// larger `|torque| / limit`.
pub fn check_output(out: &ControlOutput<f64>, limit: Vector2<f64>) -> f64 {
    for i in 0..2 {
        let (t, d) = (out.torque[i], out.demanded[i]);
        assert!(t.is_finite() && d.is_finite(), "{out:?}");
        if !out.saturated[i] {
            assert!(t == d && d.abs() <= limit[i], "{out:?}");
        } else if d.abs() > limit[i] {
            assert_eq!(t, limit[i] * d.signum(), "{out:?}");
        } else {
            assert!(t == 0.0 && d == 0.0, "{out:?}");
        }
    }
    (out.torque.x.abs() / limit.x).max(out.torque.y.abs() / limit.y)
}

/// One RK4 step of the core's own forward dynamics under a held torque: the test plant
/// of the closed-loop tests (independent of the controllers, not of the dynamics).
pub fn rk4(
    rig: &FiveBar<f64>,
    asm: Assembly,
    th: Vector2<f64>,
    om: Vector2<f64>,
    tau: Vector2<f64>,
    h: f64,
) -> (Vector2<f64>, Vector2<f64>) {
    let f = |th: Vector2<f64>, om: Vector2<f64>| {
        let q = rig.forward_kinematics(th, asm).unwrap();
        (om, rig.forward_dynamics(&q, om, tau).unwrap())
    };
    let (k1t, k1o) = f(th, om);
    let (k2t, k2o) = f(th + k1t * (h / 2.0), om + k1o * (h / 2.0));
    let (k3t, k3o) = f(th + k2t * (h / 2.0), om + k2o * (h / 2.0));
    let (k4t, k4o) = f(th + k3t * h, om + k3o * h);
    (
        th + (k1t + k2t * 2.0 + k3t * 2.0 + k4t) * (h / 6.0),
        om + (k1o + k2o * 2.0 + k3o * 2.0 + k4o) * (h / 6.0),
    )
}

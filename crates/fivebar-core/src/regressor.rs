//! The closed-chain inverse dynamics in regressor form, `τ_a = Y_a(q, θ̇_a, θ̈_a) φ`, and the
//! base parameters: the independent combinations of mass properties the motor torques show.
//!
//! # The standard parameters
//!
//! Each serial arm of the virtual cut (paper eq. 15, `dynamics.rs`) is linear in five
//! numbers: `ia` (proximal link's inertia about its motor axis, rotor included), `sa`
//! (proximal first moment `m c`), `mb` (distal mass, payload included if this chain carries
//! it), `sb` (distal first moment about its proximal joint) and `ib` (distal inertia about its
//! proximal joint). With `a1`, `a2` the proximal and relative distal accelerations, `w1`, `w2`
//! the rates, `C = cos θ_b`, `S = sin θ_b` (θ_b the relative distal angle), `ga = -g·e_a⊥`,
//! `gb = -g·e_b⊥`, the proximal torque `τp` and distal torque `τd` are
//!
//! | parameter | `τp` column | `τd` column |
//! |---|---|---|
//! | `ia` | `a1` | 0 |
//! | `sa` | `ga` | 0 |
//! | `mb` | `la² a1 + la ga` | 0 |
//! | `sb` | `la [C (2 a1 + a2) - S (2 w1 w2 + w2²)] + gb` | `la (C a1 + S w1²) + gb` |
//! | `ib` | `a1 + a2` | `a1 + a2` |
//!
//! and the closed chain's torques are `τ_a = τ0_active + Gᵀ τ0_passive` (virtual work,
//! paper eq. 11), with the passive accelerations `θ̈_p = G θ̈_a + Ẇ θ̇_a`. Friction adds four
//! columns, `ω1`, `ω3` (viscous) and `sign ω1`, `sign ω3` (Coulomb, sign(0) = 0). The full
//! vector, in [`FULL_NAMES`] order (Khalil's notation: ZZ about the joint axis, MX along the
//! link, M mass, FV viscous, FS Coulomb), is
//! `[ZZ1, MX1, M2, MX2, ZZ2, ZZ3, MX3, M4, MX4, ZZ4, FV1, FV3, FS1, FS3]`.
//!
//! # The base parameters
//!
//! Three kinds of dependency remove columns, all exact identities of the table above:
//!
//! 1. `mb`'s column is `la²` times `ia`'s plus `la` times `sa`'s, with or without gravity:
//!    the distal mass only shows through `ZZ + M la²` and `MX + M la` of the proximal link.
//!    So m1, m3 (which appear nowhere) and M2, M4 are never seen alone.
//! 2. Without gravity `sa` has a zero column: the proximal first moments are unseen.
//! 3. A point mass δ at P can hang on either chain: adding
//!    `δ (l1², l1, l2, l2²)` to the right chain's `(ZZ1, MX1, MX2, ZZ2)` (after 1.) and
//!    removing `δ (l3², l3, l4, l4²)` from the left chain's `(ZZ3, MX3, MX4, ZZ4)` leaves every
//!    torque unchanged. One dependency for the one loop.
//!
//! The base set eliminates `ZZ2` by this last move, with `δ = -ρ`, `ρ = ZZ2 / l2²`: the right
//! distal link's inertia becomes an equivalent point mass ρ at P carried by the left chain.
//! The regrouping formulas are
//!
//! | base | formula |
//! |---|---|
//! | `ZZ1R` | `ZZ1 + M2 l1² - ρ l1²` |
//! | `MX2R` | `MX2 - ρ l2` |
//! | `ZZ3R` | `ZZ3 + M4 l3² + ρ l3²` |
//! | `MX4R` | `MX4 + ρ l4` |
//! | `ZZ4R` | `ZZ4 + ρ l4²` |
//! | `MX1R` (gravity only) | `MX1 + M2 l1 - ρ l1` |
//! | `MX3R` (gravity only) | `MX3 + M4 l3 + ρ l3` |
//! | `FV1`, `FV3`, `FS1`, `FS3` (friction only) | `viscous_A`, `viscous_C`, `coulomb_A`, `coulomb_C` |
//!
//! and each base parameter's column is simply the full regressor's column of its first term
//! (`ZZ1R` takes `ZZ1`'s, and so on). That makes 7 inertial parameters with gravity and 5
//! without, plus 4 for friction: K = 11, 7, 9 or 5. The numerical rank of stacked full
//! regressors on random rigs and states (an SVD, in `tests/regressor.rs`) finds exactly these
//! counts: no other dependency exists for general geometry.
//!
//! # Back to a rig
//!
//! [`FiveBar::from_base_parameters`] picks, among all the rigs with the given base
//! parameters, one close to a prior. What the data cannot tell apart is taken from the prior:
//! the geometry, m1 and m3 (raised only if needed), the split of the proximal inertia between
//! rotor and link (prior's proportion), the payload (lowered only if needed) and which chain
//! carries it, the share δ of point mass at P between the chains and the distal masses M2, M4
//! (prior's values, moved only as far as feasibility asks). A rig exists iff some δ makes
//! both serial arms' inertia matrices positive definite at every elbow angle
//! (`(ZZ1 + M2 l1²) ZZ2 > l1² MX2²` and the same on the left): each of these is linear in δ,
//! so the feasible shares form an interval, found in closed form.

use nalgebra::{Matrix2, RealField, SMatrix, SVector, Vector2};

use crate::params::{ChainMass, Link, Params};
use crate::util::{c, cross, finite_result, finite2, perp, sign0, to_f64};
use crate::{Configuration, Error, FiveBar};

/// Number of standard parameters in the full regressor: 5 per chain and 4 for friction.
pub const FULL_PARAMETERS: usize = 14;

/// Names of the standard parameters, in the order of [`FiveBar::regressor`]'s columns.
///
/// `ZZ1` = J1 + m1 c1² + rotor_A, `MX1` = m1 c1, `M2` = m2 (+ payload on the right),
/// `MX2` = m2 c2 (+ payload l2), `ZZ2` = J2 + m2 c2² (+ payload l2²); 3 and 4 the same on the
/// left; `FV1`, `FV3` viscous at A and C; `FS1`, `FS3` Coulomb at A and C.
pub const FULL_NAMES: [&str; FULL_PARAMETERS] = [
    "ZZ1", "MX1", "M2", "MX2", "ZZ2", "ZZ3", "MX3", "M4", "MX4", "ZZ4", "FV1", "FV3", "FS1", "FS3",
];

/// The largest number of base parameters (gravity and friction): the size of
/// [`BaseVector`] and of [`BaseRegressor`]'s rows.
pub const MAX_BASE: usize = 11;

/// A base parameter vector; entries past [`BaseSet::k`] are zero.
pub type BaseVector<T> = SVector<T, MAX_BASE>;

/// A base regressor (2 x [`MAX_BASE`]); columns past [`BaseSet::k`] are zero.
pub type BaseRegressor<T> = SMatrix<T, 2, MAX_BASE>;

/// The full regressor (2 x [`FULL_PARAMETERS`]).
pub type FullRegressor<T> = SMatrix<T, 2, FULL_PARAMETERS>;

const NAMES_GF: [&str; 11] = [
    "ZZ1R", "MX2R", "ZZ3R", "MX4R", "ZZ4R", "MX1R", "MX3R", "FV1", "FV3", "FS1", "FS3",
];
const NAMES_NF: [&str; 9] = [
    "ZZ1R", "MX2R", "ZZ3R", "MX4R", "ZZ4R", "FV1", "FV3", "FS1", "FS3",
];
/// Full-regressor column of each base parameter, gravity and friction on.
const COLS_GF: [usize; 11] = [0, 3, 5, 8, 9, 1, 6, 10, 11, 12, 13];
/// The same without gravity.
const COLS_NF: [usize; 9] = [0, 3, 5, 8, 9, 10, 11, 12, 13];

/// Which base parameters are in use: the proximal first moments only with gravity, the
/// friction terms only if asked for. Fixes K and the order of the entries.
///
/// The order is `ZZ1R, MX2R, ZZ3R, MX4R, ZZ4R`, then `MX1R, MX3R` (gravity), then
/// `FV1, FV3, FS1, FS3` (friction); see the module docs for the formulas.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct BaseSet {
    gravity: bool,
    friction: bool,
}

impl BaseSet {
    /// A set with or without the gravity columns and the friction columns.
    pub const fn new(gravity: bool, friction: bool) -> Self {
        Self { gravity, friction }
    }

    /// Whether the proximal first moments `MX1R`, `MX3R` are in the set.
    pub const fn gravity(self) -> bool {
        self.gravity
    }

    /// Whether the friction terms are in the set.
    pub const fn friction(self) -> bool {
        self.friction
    }

    /// K, the number of base parameters in use (5, 7, 9 or 11).
    pub const fn k(self) -> usize {
        5 + if self.gravity { 2 } else { 0 } + if self.friction { 4 } else { 0 }
    }

    /// The names of the K base parameters in order: stable identifiers, e.g. `"ZZ1R"`.
    pub fn names(self) -> &'static [&'static str] {
        let all: &'static [&'static str] = if self.gravity { &NAMES_GF } else { &NAMES_NF };
        all.get(..self.k()).unwrap_or(all)
    }

    /// The position of a base parameter by name, if it is in this set.
    pub fn index(self, name: &str) -> Option<usize> {
        self.names().iter().position(|n| *n == name)
    }

    /// The full-regressor column each base parameter takes (K entries).
    fn columns(self) -> &'static [usize] {
        let all: &'static [usize] = if self.gravity { &COLS_GF } else { &COLS_NF };
        all.get(..self.k()).unwrap_or(all)
    }

    /// The position of the first friction entry (`FV1`), when friction is in the set.
    fn friction_start(self) -> usize {
        if self.gravity { 7 } else { 5 }
    }
}

/// One serial arm's regressor: proximal and distal torque columns of `[ia, sa, mb, sb, ib]`.
#[allow(clippy::too_many_arguments)]
#[inline]
fn arm_columns<T: RealField + Copy>(
    la: T,
    ea: &Vector2<T>,
    eb: &Vector2<T>,
    (w1, w2): (T, T),
    (a1, a2): (T, T),
    g: &Vector2<T>,
) -> ([T; 5], [T; 5]) {
    let cos2 = ea.dot(eb);
    let sin2 = cross(ea, eb);
    let two = T::one() + T::one();
    let ga = -g.dot(&perp(ea));
    let gb = -g.dot(&perp(eb));
    let ib = a1 + a2;
    let z = T::zero();
    (
        [
            a1,
            ga,
            la * la * a1 + la * ga,
            la * (cos2 * (two * a1 + a2) - sin2 * (two * w1 * w2 + w2 * w2)) + gb,
            ib,
        ],
        [z, z, z, la * (cos2 * a1 + sin2 * w1 * w1) + gb, ib],
    )
}

/// # Regressor and base parameters (beyond the paper: eq. 15 is linear in the masses)
impl<T: RealField + Copy> FiveBar<T> {
    /// The full regressor `Y_a = Wᵀ Y0` (2 x 14): `τ_a = Y_a φ` with `φ` =
    /// [`FiveBar::parameters`], friction included, equal to [`FiveBar::inverse_dynamics`].
    ///
    /// Errors: non-finite input; type II below the margin.
    pub fn regressor(
        &self,
        q: &Configuration<T>,
        dtheta_a: Vector2<T>,
        ddtheta_a: Vector2<T>,
    ) -> Result<FullRegressor<T>, Error> {
        finite2(&dtheta_a, "dtheta_a")?;
        finite2(&ddtheta_a, "ddtheta_a")?;
        let g = self.passive_jacobian(q)?;
        finite_result(self.regressor_with(q, &g, &dtheta_a, &ddtheta_a))
    }

    /// The full regressor for a configuration whose G is known and guarded.
    fn regressor_with(
        &self,
        q: &Configuration<T>,
        g: &Matrix2<T>,
        w: &Vector2<T>,
        a: &Vector2<T>,
    ) -> FullRegressor<T> {
        let dp = g * w;
        let ddp = g * a + self.bias_with(q, g, w);
        let grav = &self.p.gravity;
        let [e1, e2, e3, e4] = &q.e;
        let (rp, rd) = arm_columns(self.right.la, e1, e2, (w.x, dp.x), (a.x, ddp.x), grav);
        let (lp, ld) = arm_columns(self.left.la, e3, e4, (w.y, dp.y), (a.y, ddp.y), grav);
        let z = T::zero();
        let pick = |v: &[T; 5], k: usize| v.get(k).copied().unwrap_or(z);
        SMatrix::from_fn(|row, col| match (row, col) {
            // Right chain: τ_a += [τ1 + G11 τ2, G12 τ2].
            (0, 0..=4) => pick(&rp, col) + g.m11 * pick(&rd, col),
            (1, 0..=4) => g.m12 * pick(&rd, col),
            // Left chain: τ_a += [G21 τ4, τ3 + G22 τ4].
            (0, 5..=9) => g.m21 * pick(&ld, col - 5),
            (1, 5..=9) => pick(&lp, col - 5) + g.m22 * pick(&ld, col - 5),
            (0, 10) => w.x,
            (1, 11) => w.y,
            (0, 12) => sign0(w.x),
            (1, 13) => sign0(w.y),
            _ => z,
        })
    }

    /// The standard parameters of this rig in [`FULL_NAMES`] order (SI units: kg m², kg m,
    /// kg, N m s/rad, N m).
    pub fn parameters(&self) -> SVector<T, FULL_PARAMETERS> {
        let (r, l, p) = (&self.right, &self.left, &self.p);
        SVector::from([
            r.ia,
            r.sa,
            r.mb,
            r.sb,
            r.ib,
            l.ia,
            l.sa,
            l.mb,
            l.sb,
            l.ib,
            p.viscous.x,
            p.viscous.y,
            p.coulomb.x,
            p.coulomb.y,
        ])
    }

    /// The base set this rig shows: with the first moments iff its gravity is non-zero,
    /// with the friction terms iff `friction`.
    pub fn base_set(&self, friction: bool) -> BaseSet {
        BaseSet::new(self.p.gravity != Vector2::zeros(), friction)
    }

    /// This rig's base parameters in `set` (module docs, "The base parameters").
    pub fn base_parameters(&self, set: BaseSet) -> BaseVector<T> {
        let (r, l, p) = (&self.right, &self.left, &self.p);
        let rho = r.ib * r.inv_lb * r.inv_lb;
        let (l1, l2, l3, l4) = (r.la, r.lb, l.la, l.lb);
        let mut v = [T::zero(); MAX_BASE];
        let inertial = [
            r.ia + (r.mb - rho) * l1 * l1,
            r.sb - rho * l2,
            l.ia + (l.mb + rho) * l3 * l3,
            l.sb + rho * l4,
            l.ib + rho * l4 * l4,
        ];
        let moments = [r.sa + (r.mb - rho) * l1, l.sa + (l.mb + rho) * l3];
        let friction = [p.viscous.x, p.viscous.y, p.coulomb.x, p.coulomb.y];
        let mut it = v.iter_mut();
        let moments: &[T] = if set.gravity { &moments } else { &[] };
        let friction: &[T] = if set.friction { &friction } else { &[] };
        for x in inertial.iter().chain(moments).chain(friction) {
            if let Some(slot) = it.next() {
                *slot = *x;
            }
        }
        BaseVector::from(v)
    }

    /// The base regressor (2 x [`MAX_BASE`], columns past `set.k()` zero):
    /// `τ_a = Y_b φ_b` with `φ_b` = [`FiveBar::base_parameters`], for any rig of this geometry
    /// and gravity. Without friction in `set`, the torques are those less friction.
    ///
    /// Errors: non-finite input; type II below the margin.
    pub fn base_regressor(
        &self,
        set: BaseSet,
        q: &Configuration<T>,
        dtheta_a: Vector2<T>,
        ddtheta_a: Vector2<T>,
    ) -> Result<BaseRegressor<T>, Error> {
        let full = self.regressor(q, dtheta_a, ddtheta_a)?;
        let cols = set.columns();
        Ok(SMatrix::from_fn(|row, col| {
            cols.get(col)
                .and_then(|&fc| full.get((row, fc)))
                .copied()
                .unwrap_or(T::zero())
        }))
    }

    /// A physically consistent rig with `prior`'s geometry, gravity, margin and payload chain
    /// whose base parameters in `set` are `base` (module docs, "Back to a rig"): positive
    /// masses, inertias, rotor inertia and friction `>= 0`. What `set` leaves out (the first
    /// moments without gravity, friction without friction) is `prior`'s.
    ///
    /// Errors: [`Error::NonFinite`] for a non-finite entry; [`Error::Infeasible`] naming a
    /// base parameter that no such rig can have (a negative friction, a `ZZ1R` too small for
    /// the coupling `MX2R`...).
    pub fn from_base_parameters(
        prior: &FiveBar<T>,
        set: BaseSet,
        base: &BaseVector<T>,
    ) -> Result<FiveBar<T>, Error> {
        let z = T::zero();
        let k = set.k();
        if !base.iter().take(k).all(|x| x.is_finite()) {
            return Err(Error::NonFinite {
                what: "base parameters",
            });
        }
        let b = |i: usize| base.get(i).copied().unwrap_or(z);
        let infeasible = |i: usize| Error::Infeasible {
            name: set.names().get(i).copied().unwrap_or("?"),
            value: to_f64(b(i)),
        };
        let (zz1, mx2, zz3, mx4, zz4) = (b(0), b(1), b(2), b(3), b(4));
        let (r0, l0) = (&prior.right, &prior.left);
        let (l1, l2, l3, l4) = (r0.la, r0.lb, l0.la, l0.lb);

        // Friction first: it is independent of the rest.
        let pp = &prior.p;
        let (viscous, coulomb) = if set.friction {
            let f0 = set.friction_start();
            for i in f0..f0 + 4 {
                if b(i) < z {
                    return Err(infeasible(i));
                }
            }
            (
                Vector2::new(b(f0), b(f0 + 1)),
                Vector2::new(b(f0 + 2), b(f0 + 3)),
            )
        } else {
            (pp.viscous, pp.coulomb)
        };

        // The share δ of point mass at P moved onto the right chain: every condition is
        // α + β δ > 0 (module docs). Tagged with the base parameter it bounds.
        let two = T::one() + T::one();
        let constraints: [(usize, T, T); 6] = [
            (0, zz1, l1 * l1),
            (2, zz3, -l3 * l3),
            (4, zz4, -l4 * l4),
            (
                1,
                -l1 * l1 * mx2 * mx2,
                l2 * l2 * zz1 - two * l1 * l1 * l2 * mx2,
            ),
            (
                3,
                zz3 * zz4 - l3 * l3 * mx4 * mx4,
                two * l3 * l3 * l4 * mx4 - zz3 * l4 * l4 - zz4 * l3 * l3,
            ),
            // ZZ2 = δ l2² > 0 (implied by the first and fourth; kept for a bounded interval).
            (1, z, T::one()),
        ];
        let mut lo = T::min_value().unwrap_or(-T::one() / T::default_epsilon());
        let mut hi = T::max_value().unwrap_or(T::one() / T::default_epsilon());
        let mut degenerate = None;
        for &(i, alpha, beta) in &constraints {
            if beta > z {
                lo = lo.max(-alpha / beta);
            } else if beta < z {
                hi = hi.min(-alpha / beta);
            } else if alpha <= z && degenerate.is_none() {
                degenerate = Some(i);
            }
        }
        let delta_prior = r0.ib * r0.inv_lb * r0.inv_lb;
        if let Some(i) = degenerate {
            return Err(infeasible(i));
        }
        if lo >= hi {
            // Name the first condition the prior's share violates: the one to look at.
            let i = constraints
                .iter()
                .find(|(_, alpha, beta)| *alpha + *beta * delta_prior <= z)
                .map_or(0, |x| x.0);
            return Err(infeasible(i));
        }
        let delta = inside(delta_prior, lo, hi);

        // Each chain's regrouped values at this share.
        let right = Regrouped {
            ia: zz1 + delta * l1 * l1,
            sa: if set.gravity { b(5) + delta * l1 } else { z },
            sb: mx2 + delta * l2,
            ib: delta * l2 * l2,
        };
        let left = Regrouped {
            ia: zz3 - delta * l3 * l3,
            sa: if set.gravity { b(6) - delta * l3 } else { z },
            sb: mx4 - delta * l4,
            ib: zz4 - delta * l4 * l4,
        };
        let payload_right = pp.payload_chain == crate::Chain::Right;
        let (a1, b2, p_r) = right.split(
            r0,
            set.gravity,
            &pp.links[0],
            pp.rotor.x,
            if payload_right { pp.payload } else { z },
        );
        let (a3, b4, p_l) = left.split(
            l0,
            set.gravity,
            &pp.links[2],
            pp.rotor.y,
            if payload_right { z } else { pp.payload },
        );
        let params = Params {
            links: [a1.0, b2, a3.0, b4],
            rotor: Vector2::new(a1.1, a3.1),
            payload: if payload_right { p_r } else { p_l },
            viscous,
            coulomb,
            ..*pp
        };
        FiveBar::new(params)
    }
}

/// `x` if strictly inside `(lo, hi)`, else the nearest point a little inside.
fn inside<T: RealField + Copy>(x: T, lo: T, hi: T) -> T {
    if x > lo && x < hi {
        return x;
    }
    let eps: T = c(1e-3);
    let w = hi - lo;
    // An unbounded side (cannot happen with the constraints above) keeps x's side finite.
    if !w.is_finite() {
        return if x <= lo {
            lo + eps * lo.abs().max(T::one())
        } else {
            hi - eps * hi.abs().max(T::one())
        };
    }
    x.max(lo + eps * w).min(hi - eps * w)
}

/// One chain's regrouped values at a chosen share of the point mass at P: `ia` is
/// `ZZ + M la²`, `sa` is `MX + M la` (ignored without gravity), `sb` and `ib` as in
/// [`ChainMass`].
struct Regrouped<T> {
    ia: T,
    sa: T,
    sb: T,
    ib: T,
}

impl<T: RealField + Copy> Regrouped<T> {
    /// The proximal link and its rotor, the distal link and the payload it carries, close to
    /// the prior's: distal mass `M` in `[sb²/ib, ia/la²)` nearest the prior's, payload up to the
    /// prior's while the distal link's J stays >= 0, m_a the prior's unless J + rotor would go
    /// negative, J and rotor in the prior's proportion.
    fn split(
        &self,
        prior: &ChainMass<T>,
        gravity: bool,
        prox: &Link<T>,
        rotor: T,
        payload: T,
    ) -> ((Link<T>, T), Link<T>, T) {
        let z = T::zero();
        let eps: T = c(1e-3);
        let (la, lb) = (prior.la, prior.lb);
        let m_lo = if self.sb == z {
            z
        } else {
            self.sb * self.sb / self.ib
        };
        let m_hi = self.ia / (la * la);
        let mb = inside(prior.mb, m_lo, m_hi).max(m_lo);
        // Payload p: J_b(p) (mb - p) = (mb ib - sb²) - p (ib + mb lb² - 2 sb lb), linear in p.
        let slack = mb * self.ib - self.sb * self.sb;
        let rate = self.ib + mb * lb * lb - (T::one() + T::one()) * self.sb * lb;
        let mut p = payload.min(mb * (T::one() - eps));
        if rate > z && p * rate > slack {
            p = (slack / rate).max(z);
        }
        let m_b = mb - p;
        let c_b = (self.sb - p * lb) / m_b;
        let j_b = (self.ib - p * lb * lb - m_b * c_b * c_b).max(z);

        let ia = self.ia - mb * la * la;
        let sa = if gravity { self.sa - mb * la } else { prior.sa };
        let m_a = prox.mass.max(sa * sa / ia);
        let c_a = sa / m_a;
        let rest = (ia - m_a * c_a * c_a).max(z);
        let total = prox.inertia + rotor;
        let r = if total > z { rest * rotor / total } else { z };
        (
            (
                Link {
                    mass: m_a,
                    com: c_a,
                    inertia: rest - r,
                },
                r,
            ),
            Link {
                mass: m_b,
                com: c_b,
                inertia: j_b,
            },
            p,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-14 * b.abs().max(1.0)
    }

    /// `inside` keeps a value strictly inside (lo, hi) and moves any other a thousandth of
    /// the interval inside; with an unbounded side (which the map back's constraints never
    /// give, so only a call here reaches it) a thousandth of the bound's size, at least
    /// 1e-3. Expected values worked out by hand.
    #[test]
    fn inside_moves_values_strictly_inside() {
        let inf = f64::INFINITY;
        for (x, lo, hi, want) in [
            (0.5, 0.0, 2.0, 0.5),
            (0.0, 0.0, 2.0, 0.002),
            (2.0, 0.0, 2.0, 1.998),
            (-5.0, 0.0, 2.0, 0.002),
            (7.0, 0.0, 2.0, 1.998),
            (1.0, 1.0, 3.0, 1.002),
            (3.0, 1.0, 3.0, 2.998),
            (3.0, 0.0, inf, 3.0),
            (5.0, 10.0, inf, 10.01),
            (-1.0, 0.0, inf, 0.001),
            (10.0, 10.0, inf, 10.01),
            (0.0, -inf, 0.5, 0.0),
            (2.0, -inf, 0.5, 0.499),
            (-3.0, -inf, -5.0, -5.005),
        ] {
            let got = inside(x, lo, hi);
            assert!(
                close(got, want),
                "inside({x}, {lo}, {hi}) = {got}, not {want}"
            );
        }
    }

    /// A distal link that is a point mass at P (sb = m0 lb, ib = m0 lb²) in a chain whose
    /// proximal inertia allows a distal mass of at most 1.5 m0: the distal mass is moved a
    /// thousandth of that range inside, mb = m0 + 5e-4 m0, and a prior payload heavier than
    /// it takes all but a thousandth of mb (the cap that keeps the link's mass > 0; J's own
    /// bound, p <= slack / rate = m0, is looser here), leaving J >= 0.
    #[test]
    fn split_caps_the_payload_at_all_but_a_thousandth_of_the_distal_mass() {
        for (m0, lb, payload) in [(0.2f64, 0.25, 5.0), (0.3, 0.2, 0.5), (0.05, 0.3, 1e3)] {
            let la = 0.2;
            let ia = 1.5 * m0 * la * la;
            let prox = Link {
                mass: 0.3,
                com: 0.1,
                inertia: 1e-4,
            };
            let regrouped = Regrouped {
                ia,
                sa: 0.03,
                sb: m0 * lb,
                ib: m0 * lb * lb,
            };
            let prior = ChainMass {
                la,
                lb,
                ia,
                sa: 0.03,
                mb: m0,
                sb: m0 * lb,
                ib: m0 * lb * lb,
                inv_lb: 1.0 / lb,
            };
            let (_, distal, p) = regrouped.split(&prior, false, &prox, 1e-4, payload);
            let mb = m0 + 1e-3 * (1.5 * m0 - m0);
            assert!((p - mb * (1.0 - 1e-3)).abs() < 1e-12, "{m0}: payload {p}");
            assert!((distal.mass - 1e-3 * mb).abs() < 1e-12, "{m0}: {distal:?}");
            assert!(
                distal.mass > 0.0 && distal.inertia >= 0.0,
                "{m0}: {distal:?}"
            );
        }
    }
}

//! Forward and inverse kinematics (paper §2.1-2.2) for general geometry, and the
//! singularity measures.

use nalgebra::{RealField, Vector2, Vector4};

use crate::util::{angles2, c, cross, finite2, to_f64, unit, wrap_angle};
use crate::{Chain, Error, FiveBar, PathCause, SingularityKind};

/// +1 or -1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Sign {
    /// -1.
    Negative,
    /// +1.
    Positive,
}

impl Sign {
    /// -1 or +1 as an integer.
    pub fn as_i8(self) -> i8 {
        match self {
            Self::Negative => -1,
            Self::Positive => 1,
        }
    }

    /// From an integer: `Some` for -1 and +1 only.
    pub fn from_i8(s: i8) -> Option<Self> {
        match s {
            -1 => Some(Self::Negative),
            1 => Some(Self::Positive),
            _ => None,
        }
    }

    /// -1 or +1 in the working precision.
    pub fn value<T: RealField + Copy>(self) -> T {
        match self {
            Self::Negative => -T::one(),
            Self::Positive => T::one(),
        }
    }

    /// The sign of `x` (zero counts as positive).
    pub fn of<T: RealField + Copy>(x: T) -> Self {
        if x < T::zero() {
            Self::Negative
        } else {
            Self::Positive
        }
    }
}

/// Working mode, the inverse kinematics branch: the elbow signs
/// `(sign sin θ2, sign sin θ4)` (docs/conventions.md, "Modes").
///
/// The paper's Table 1 maps as: Mode 1 = `(+1, -1)` (elbows outward, [`WorkingMode::OUTWARD`]),
/// Mode 2 = `(+1, +1)`, Mode 3 = `(-1, -1)`, Mode 4 = `(-1, +1)` (elbows inward).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct WorkingMode {
    /// Sign of sin θ2 (right elbow).
    pub right: Sign,
    /// Sign of sin θ4 (left elbow).
    pub left: Sign,
}

impl WorkingMode {
    /// Elbows outward, `(right, left) = (+1, -1)`: the paper's Mode 1, the usual one.
    pub const OUTWARD: Self = Self {
        right: Sign::Positive,
        left: Sign::Negative,
    };
    /// All four modes, in the paper's order Mode 1..4.
    pub const ALL: [Self; 4] = [
        Self::OUTWARD,
        Self {
            right: Sign::Positive,
            left: Sign::Positive,
        },
        Self {
            right: Sign::Negative,
            left: Sign::Negative,
        },
        Self {
            right: Sign::Negative,
            left: Sign::Positive,
        },
    ];

    /// The paper's mode number (Table 1), 1..=4.
    pub fn paper_mode(self) -> u8 {
        match (self.right, self.left) {
            (Sign::Positive, Sign::Negative) => 1,
            (Sign::Positive, Sign::Positive) => 2,
            (Sign::Negative, Sign::Negative) => 3,
            (Sign::Negative, Sign::Positive) => 4,
        }
    }
}

impl Default for WorkingMode {
    fn default() -> Self {
        Self::OUTWARD
    }
}

/// Assembly mode, the forward kinematics branch: the sign of `sin((θ3+θ4) - (θ1+θ2))`.
/// [`Assembly::Negative`] (P on the far side of the line B-D from the base) is the usual one.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Assembly {
    /// -1: P on the far side of B-D from the base (the usual one).
    #[default]
    Negative,
    /// +1: P on the base side of B-D.
    Positive,
}

impl Assembly {
    /// As a [`Sign`].
    pub fn sign(self) -> Sign {
        match self {
            Self::Negative => Sign::Negative,
            Self::Positive => Sign::Positive,
        }
    }

    /// From a [`Sign`].
    pub fn from_sign(s: Sign) -> Self {
        match s {
            Sign::Negative => Self::Negative,
            Sign::Positive => Self::Positive,
        }
    }
}

/// The three singularity measures of a configuration (docs/conventions.md), each in `[0, 1]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Singularity<T> {
    /// Type I, right chain: `|sin θ2|`.
    pub type1_right: T,
    /// Type I, left chain: `|sin θ4|`.
    pub type1_left: T,
    /// Type II: `|sin((θ3+θ4)-(θ1+θ2))|`.
    pub type2: T,
}

impl<T: RealField + Copy> Singularity<T> {
    /// The three measures with their kinds, in the order of [`SingularityKind::ALL`].
    pub fn measures(&self) -> [(SingularityKind, T); 3] {
        [
            (SingularityKind::TypeIRight, self.type1_right),
            (SingularityKind::TypeILeft, self.type1_left),
            (SingularityKind::TypeII, self.type2),
        ]
    }

    /// Whether every measure is at or above `margin`: else the first that is not (a NaN one
    /// too), as the cause of a path's refusal ([`PathCause::Singular`]).
    pub fn check(&self, margin: T) -> Result<(), PathCause> {
        for (kind, measure) in self.measures() {
            if let Err(Error::Singular {
                measure, margin, ..
            }) = guard(kind, measure, margin)
            {
                return Err(PathCause::Singular {
                    kind,
                    measure,
                    margin,
                });
            }
        }
        Ok(())
    }

    /// The smaller of the two type I measures, with its kind (a tie goes to the right chain).
    pub fn type1(&self) -> (SingularityKind, T) {
        if self.type1_right <= self.type1_left {
            (SingularityKind::TypeIRight, self.type1_right)
        } else {
            (SingularityKind::TypeILeft, self.type1_left)
        }
    }

    /// The smallest of the three measures, with its kind (a tie goes to type I).
    pub fn min(&self) -> (SingularityKind, T) {
        let (k, m) = self.type1();
        if self.type2 < m {
            (SingularityKind::TypeII, self.type2)
        } else {
            (k, m)
        }
    }
}

/// A closed-chain configuration: all four joint angles and the geometry derived from them
/// (points and link directions), computed once and shared by the Jacobian, W and dynamics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Configuration<T> {
    /// Active angles `[θ1, θ3]`, rad, as given (forward kinematics) or wrapped to (-π, π]
    /// (inverse kinematics).
    pub theta_a: Vector2<T>,
    /// End-effector P, m.
    pub p: Vector2<T>,
    /// Elbow B (end of link 1), m.
    pub b: Vector2<T>,
    /// Elbow D (end of link 3), m.
    pub d: Vector2<T>,
    /// Unit vectors along links 1..4 (absolute directions θ1, θ1+θ2, θ3, θ3+θ4).
    pub e: [Vector2<T>; 4],
}

impl<T: RealField + Copy> Configuration<T> {
    /// Active angles `[θ1, θ3]`.
    pub fn theta_a(&self) -> Vector2<T> {
        self.theta_a
    }

    /// Passive angles `[θ2, θ4]`, rad, wrapped to (-π, π] (computed on demand: the
    /// dynamics only need the link directions).
    pub fn theta_p(&self) -> Vector2<T> {
        let [e1, e2, e3, e4] = &self.e;
        Vector2::new(
            wrap_angle(crate::maths::atan2(cross(e1, e2), e1.dot(e2))),
            wrap_angle(crate::maths::atan2(cross(e3, e4), e3.dot(e4))),
        )
    }

    /// All four joint angles `[θ1, θ3, θ2, θ4]` (the paper's order).
    pub fn theta(&self) -> Vector4<T> {
        let p = self.theta_p();
        Vector4::new(self.theta_a.x, self.theta_a.y, p.x, p.y)
    }

    /// sin θ2, from the link directions.
    #[inline]
    pub fn sin2(&self) -> T {
        cross(&self.e[0], &self.e[1])
    }

    /// sin θ4.
    #[inline]
    pub fn sin4(&self) -> T {
        cross(&self.e[2], &self.e[3])
    }

    /// `sin((θ3+θ4)-(θ1+θ2))`, signed: its sign is the assembly mode.
    #[inline]
    pub fn sin24(&self) -> T {
        cross(&self.e[1], &self.e[3])
    }

    /// The singularity measures.
    pub fn singularity(&self) -> Singularity<T> {
        // |sin| of unit vectors' cross products: rounding can put one a few ulps past 1 (in
        // f32, on rigs of unequal lengths), which the documented range [0, 1] excludes.
        let one = T::one();
        Singularity {
            type1_right: self.sin2().abs().min(one),
            type1_left: self.sin4().abs().min(one),
            type2: self.sin24().abs().min(one),
        }
    }

    /// The assembly mode of this configuration.
    pub fn assembly(&self) -> Assembly {
        Assembly::from_sign(Sign::of(self.sin24()))
    }

    /// The working mode of this configuration.
    pub fn working_mode(&self) -> WorkingMode {
        WorkingMode {
            right: Sign::of(self.sin2()),
            left: Sign::of(self.sin4()),
        }
    }

    /// `Ok(self)` when every number is finite: lengths near the float range overflow the
    /// kinematics' squares (inf - inf is NaN, which the reach tests let through), a product
    /// `la lb` can underflow, and a tiny distal length can turn `(P - B) / l2` infinite.
    fn finite(self) -> Result<Self, Error> {
        let ok = |v: &Vector2<T>| v.x.is_finite() && v.y.is_finite();
        if ok(&self.theta_a) && ok(&self.p) && ok(&self.b) && ok(&self.d) && self.e.iter().all(ok) {
            Ok(self)
        } else {
            Err(Error::NonFinite {
                what: "result (inputs too large)",
            })
        }
    }

    fn from_points(
        fb: &FiveBar<T>,
        theta1: T,
        theta3: T,
        e1: Vector2<T>,
        e3: Vector2<T>,
        p: Vector2<T>,
    ) -> Self {
        let pr = &fb.p;
        let b = fb.a() + e1 * pr.l1;
        let d = fb.c() + e3 * pr.l3;
        let e2 = (p - b) * fb.right.inv_lb;
        let e4 = (p - d) * fb.left.inv_lb;
        Self {
            theta_a: Vector2::new(theta1, theta3),
            p,
            b,
            d,
            e: [e1, e2, e3, e4],
        }
    }
}

/// `Err(Singular)` if `measure < margin`.
#[inline]
pub(crate) fn guard<T: RealField + Copy>(
    kind: SingularityKind,
    measure: T,
    margin: T,
) -> Result<(), Error> {
    // Written so that a NaN measure (a hand-built configuration) is refused too.
    if measure >= margin {
        Ok(())
    } else {
        Err(Error::Singular {
            kind,
            measure: to_f64(measure),
            margin: to_f64(margin),
        })
    }
}

/// # Kinematics (paper §2.1–2.2, eqs. 1–5, Table 1)
///
/// Forward and inverse position kinematics, general geometry.
impl<T: RealField + Copy> FiveBar<T> {
    /// Forward kinematics (paper §2.1, general geometry): the configuration, with P and the
    /// passive angles, for active angles `theta_a = [θ1, θ3]` (rad) in the given assembly mode.
    ///
    /// P is the intersection of the circles of radius l2 about B and l4 about D; the
    /// assembly sign picks the side of the line B-D. Errors: [`Error::NonFinite`],
    /// [`Error::InvalidParameter`] for an angle beyond [`crate::wrap_limit`] (its sine and
    /// cosine would be rounding), [`Error::Unreachable`] when the chains cannot meet (|B-D| out of [|l2-l4|, l2+l4]).
    /// At exactly a type II singularity the two branches coincide and are both returned.
    pub fn forward_kinematics(
        &self,
        theta_a: Vector2<T>,
        assembly: Assembly,
    ) -> Result<Configuration<T>, Error> {
        angles2(&theta_a, "theta_a")?;
        let pr = &self.p;
        let e1 = unit(theta_a.x);
        let e3 = unit(theta_a.y);
        let b = self.a() + e1 * pr.l1;
        let d = self.c() + e3 * pr.l3;
        let u = d - b;
        let s2 = u.norm_squared();
        let (sum, dif) = (pr.l2 + pr.l4, pr.l2 - pr.l4);
        // h² = l2² - a², factored so that it is exact where the circles just touch.
        let h2s2 = (sum * sum - s2) * (s2 - dif * dif);
        if h2s2 < T::zero() {
            return Err(Error::Unreachable);
        }
        if s2 <= T::zero() {
            // B = D with l2 = l4: P may sit anywhere on a circle, a type II singularity.
            return Err(Error::Singular {
                kind: SingularityKind::TypeII,
                measure: 0.0,
                margin: to_f64(pr.margin),
            });
        }
        let inv_s2 = T::one() / s2;
        let half: T = c(0.5);
        // P = B + u a/s + n h with n = u⊥/s: every division is one by s², done once.
        let along = (pr.l2 * pr.l2 - pr.l4 * pr.l4 + s2) * half * inv_s2;
        let across = crate::maths::sqrt(h2s2) * half * inv_s2 * assembly.sign().value::<T>();
        let p = b + u * along + Vector2::new(-u.y, u.x) * across;
        Configuration::from_points(self, theta_a.x, theta_a.y, e1, e3, p).finite()
    }

    /// Inverse kinematics (paper §2.2, all four working modes, general geometry): the active
    /// angles `[θ1, θ3]`, wrapped to (-π, π], that put P at `p` in `mode`.
    ///
    /// Errors: [`Error::NonFinite`], [`Error::Unreachable`] when `p` is out of reach of
    /// either chain.
    pub fn inverse_kinematics(
        &self,
        p: Vector2<T>,
        mode: WorkingMode,
    ) -> Result<Vector2<T>, Error> {
        self.ik_configuration(p, mode).map(|q| q.theta_a())
    }

    /// Inverse kinematics returning the whole [`Configuration`] (passive angles included).
    pub fn ik_configuration(
        &self,
        p: Vector2<T>,
        mode: WorkingMode,
    ) -> Result<Configuration<T>, Error> {
        finite2(&p, "p")?;
        let pr = &self.p;
        let (t1, e1) = chain_ik(
            p - self.a(),
            pr.l1,
            pr.l2,
            mode.right,
            Chain::Right,
            pr.margin,
        )?;
        let (t3, e3) = chain_ik(
            p - self.c(),
            pr.l3,
            pr.l4,
            mode.left,
            Chain::Left,
            pr.margin,
        )?;
        Configuration::from_points(self, t1, t3, e1, e3, p).finite()
    }
}

/// One chain's inverse kinematics: proximal angle (wrapped) and its unit vector, for a tip
/// at `r` from the motor axis, with the elbow sign `sign sin(q2)`.
fn chain_ik<T: RealField + Copy>(
    r: Vector2<T>,
    la: T,
    lb: T,
    elbow: Sign,
    chain: Chain,
    margin: T,
) -> Result<(T, Vector2<T>), Error> {
    let rho2 = r.norm_squared();
    if rho2 <= T::zero() && la == lb {
        // Folded flat onto the motor axis: every proximal angle reaches the tip.
        return Err(Error::Singular {
            kind: match chain {
                Chain::Right => SingularityKind::TypeIRight,
                Chain::Left => SingularityKind::TypeILeft,
            },
            measure: 0.0,
            margin: to_f64(margin),
        });
    }
    let two_ab = c::<T>(2.0) * la * lb;
    let (sum, dif) = (la + lb, la - lb);
    // (2 la lb sin q2)², factored for accuracy near the workspace boundary.
    let sin_sq = (sum * sum - rho2) * (rho2 - dif * dif);
    if sin_sq < T::zero() {
        return Err(Error::Unreachable);
    }
    let cos2 = (rho2 - la * la - lb * lb) / two_ab;
    let sin2 = elbow.value::<T>() * crate::maths::sqrt(sin_sq) / two_ab;
    // (k1, k2) = (la + lb cos q2, lb sin q2) has the length of r: e1 is r turned back by
    // its angle, with no trigonometry.
    let (k1, k2) = (la + lb * cos2, lb * sin2);
    let inv = T::one() / rho2;
    let e1 = Vector2::new((k1 * r.x + k2 * r.y) * inv, (k1 * r.y - k2 * r.x) * inv);
    Ok((wrap_angle(crate::maths::atan2(e1.y, e1.x)), e1))
}

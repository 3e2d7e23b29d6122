//! Rig description: geometry and dynamic parameters, validated once on construction.

use nalgebra::{RealField, Vector2};

use crate::Error;
use crate::util::{c, check_param, finite_value, nonnegative, open_fraction, positive};

/// Mass properties of one link (docs/conventions.md, "Dynamic parameters").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Link<T> {
    /// Mass in kg (> 0). Typical: 0.1-0.5 kg for a desktop rig.
    pub mass: T,
    /// Distance of the centre of mass from the link's proximal joint, along the link, in m.
    /// Any finite value: negative puts it behind the joint (a counterweight).
    pub com: T,
    /// Inertia about the centre of mass (z axis), in kg m² (>= 0). A slender bar: m l²/12.
    pub inertia: T,
}

impl<T: RealField + Copy> Link<T> {
    /// A uniform slender bar of mass `mass` and length `length`: the centre of mass mid-link,
    /// J = m l²/12.
    pub fn slender(mass: T, length: T) -> Self {
        Self {
            mass,
            com: length / c(2.0),
            inertia: mass * length * length / c(12.0),
        }
    }
}

/// Which open chain carries the payload after the virtual cut at P.
///
/// A modelling choice only: the active torques do not depend on it (a tested property).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Chain {
    /// Links 1 and 2, motor at A.
    #[default]
    Right,
    /// Links 3 and 4, motor at C.
    Left,
}

/// Every parameter of a rig, in SI units, before validation. Build a [`FiveBar`] from it.
///
/// Pairs (`rotor`, `viscous`, `coulomb`) are `(A, C)`: `x` for the motor at A (θ1), `y` for
/// the motor at C (θ3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params<T> {
    /// Length of link 1, A to B, in m (> 0).
    pub l1: T,
    /// Length of link 2, B to P, in m (> 0).
    pub l2: T,
    /// Length of link 3, C to D, in m (> 0).
    pub l3: T,
    /// Length of link 4, D to P, in m (> 0).
    pub l4: T,
    /// Distance between the motor axes A and C, in m (>= 0; 0 is coaxial motors).
    pub d: T,
    /// Links 1..4 in that order.
    pub links: [Link<T>; 4],
    /// Rotor inertia of the motors at A and C, kg m² (>= 0). Typical direct drive: 1e-5..1e-3.
    pub rotor: Vector2<T>,
    /// Point mass carried at P, kg (>= 0).
    pub payload: T,
    /// Which chain carries the payload in the virtual cut (no effect on the torques).
    pub payload_chain: Chain,
    /// In-plane gravity acceleration, m/s²: zero for a horizontal rig, (0, -9.81) upright.
    pub gravity: Vector2<T>,
    /// Viscous friction at A and C, N m s/rad (>= 0).
    pub viscous: Vector2<T>,
    /// Coulomb friction at A and C, N m (>= 0).
    pub coulomb: Vector2<T>,
    /// Singularity margin (dimensionless, in (0, 1)): functions that blow up at a singularity
    /// refuse configurations whose measure is below it. Default 1e-6.
    pub margin: T,
}

impl<T: RealField + Copy> Params<T> {
    /// The singularity margin of [`Params::default_rig`] and [`Params::with_bars`].
    pub const DEFAULT_MARGIN: f64 = 1e-6;

    /// The project's default rig (see the README, "Default rig"): d = 0.15 m,
    /// l = (0.20, 0.25, 0.20, 0.25) m, aluminium-bar links of 0.3/0.2 kg with the centre of
    /// mass mid-link and J = m l²/12, rotor inertia 1e-4 kg m², horizontal, frictionless.
    pub fn default_rig() -> Self {
        Self {
            rotor: Vector2::repeat(c(1e-4)),
            ..Self::with_bars(
                [0.20, 0.25, 0.20, 0.25].map(c),
                c(0.15),
                [0.3, 0.2, 0.3, 0.2].map(c),
            )
        }
    }

    /// A rig with the given lengths and slender-bar links of the given masses (centre of mass
    /// mid-link, J = m l²/12), no rotor, payload, gravity or friction.
    pub fn with_bars(l: [T; 4], d: T, m: [T; 4]) -> Self {
        let [l1, l2, l3, l4] = l;
        let [m1, m2, m3, m4] = m;
        Self {
            l1,
            l2,
            l3,
            l4,
            d,
            links: [
                Link::slender(m1, l1),
                Link::slender(m2, l2),
                Link::slender(m3, l3),
                Link::slender(m4, l4),
            ],
            rotor: Vector2::zeros(),
            payload: T::zero(),
            payload_chain: Chain::Right,
            gravity: Vector2::zeros(),
            viscous: Vector2::zeros(),
            coulomb: Vector2::zeros(),
            margin: c(Self::DEFAULT_MARGIN),
        }
    }
}

/// Mass data of one open chain after the cut, in the form the serial-arm equations use.
///
/// The proximal link (1 or 3) turns about a fixed motor axis; the distal link (2 or 4) carries
/// the payload when this chain is chosen for it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ChainMass<T> {
    /// Proximal link length.
    pub la: T,
    /// Distal link length.
    pub lb: T,
    /// Inertia of the proximal link about its motor axis, rotor included.
    pub ia: T,
    /// First moment of the proximal link about its axis, m c.
    pub sa: T,
    /// Mass of the distal link (with payload).
    pub mb: T,
    /// First moment of the distal link about its proximal joint (with payload).
    pub sb: T,
    /// Inertia of the distal link about its proximal joint (with payload).
    pub ib: T,
    /// 1 / lb, so that the hot paths multiply instead of divide.
    pub inv_lb: T,
}

impl<T: RealField + Copy> ChainMass<T> {
    fn new(la: T, lb: T, a: &Link<T>, b: &Link<T>, rotor: T, payload: T) -> Self {
        Self {
            la,
            lb,
            ia: a.inertia + a.mass * a.com * a.com + rotor,
            sa: a.mass * a.com,
            mb: b.mass + payload,
            sb: b.mass * b.com + payload * lb,
            ib: b.inertia + b.mass * b.com * b.com + payload * lb * lb,
            inv_lb: T::one() / lb,
        }
    }

    /// Whether every derived entry is finite (the lengths are checked on their own).
    fn finite(&self) -> bool {
        [self.ia, self.sa, self.mb, self.sb, self.ib]
            .iter()
            .all(|x| x.is_finite())
    }
}

/// A validated rig: the immutable description every computation takes.
///
/// Cheap to copy (a few dozen scalars); construct it once with [`FiveBar::new`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FiveBar<T> {
    pub(crate) p: Params<T>,
    pub(crate) right: ChainMass<T>,
    pub(crate) left: ChainMass<T>,
}

/// # Construction and geometry (paper §2, Fig. 1)
///
/// A validated rig, its singularity margin and the motor axes A and C.
impl<T: RealField + Copy> FiveBar<T> {
    /// Validates `params` (docs/conventions.md, "Valid values") and builds the rig.
    ///
    /// Errors: [`Error::InvalidParameter`] naming the first bad parameter;
    /// [`Error::ImpossibleGeometry`] when no motor angles let the chains meet;
    /// [`Error::NonFinite`] when finite but absurd masses or lengths overflow the chains'
    /// inertias.
    pub fn new(params: Params<T>) -> Result<Self, Error> {
        let z = T::zero();
        let p = &params;
        // The kinematics divide by the lengths: a subnormal one has an infinite reciprocal
        // (and so do zeros: a positive sign and a finite reciprocal make a length > 0).
        let length = "a finite value > 0 with a finite reciprocal";
        let len = |l: T| l.is_sign_positive() && (T::one() / l).is_finite();
        for (name, l) in [("l1", p.l1), ("l2", p.l2), ("l3", p.l3), ("l4", p.l4)] {
            check_param(name, length, l, l.is_finite() && len(l))?;
        }
        nonnegative("d", p.d)?;
        const MASS: [&str; 4] = ["m1", "m2", "m3", "m4"];
        const COM: [&str; 4] = ["c1", "c2", "c3", "c4"];
        const INERTIA: [&str; 4] = ["J1", "J2", "J3", "J4"];
        for (i, link) in p.links.iter().enumerate() {
            let (m, cc, j) = (
                MASS.get(i).copied().unwrap_or("m"),
                COM.get(i).copied().unwrap_or("c"),
                INERTIA.get(i).copied().unwrap_or("J"),
            );
            positive(m, link.mass)?;
            finite_value(cc, link.com)?;
            nonnegative(j, link.inertia)?;
        }
        nonnegative("rotor_A", p.rotor.x)?;
        nonnegative("rotor_C", p.rotor.y)?;
        nonnegative("payload", p.payload)?;
        finite_value("gravity_x", p.gravity.x)?;
        finite_value("gravity_y", p.gravity.y)?;
        nonnegative("viscous_A", p.viscous.x)?;
        nonnegative("viscous_C", p.viscous.y)?;
        nonnegative("coulomb_A", p.coulomb.x)?;
        nonnegative("coulomb_C", p.coulomb.y)?;
        open_fraction("margin", p.margin)?;

        // B runs on a circle of radius l1 about A, D on one of radius l3 about C; the loop
        // closes iff some |B - D| lies in [|l2 - l4|, l2 + l4].
        let far = p.d + p.l1 + p.l3;
        let near = (p.d - p.l1 - p.l3)
            .max(p.l1 - p.l3 - p.d)
            .max(p.l3 - p.l1 - p.d)
            .max(z);
        if near >= p.l2 + p.l4 || far <= (p.l2 - p.l4).abs() {
            return Err(Error::ImpossibleGeometry);
        }

        let rig = Self::build(params);
        // Finite but absurd masses or lengths (1e200) overflow the chains' inertias.
        if !(rig.right.finite() && rig.left.finite()) {
            return Err(Error::NonFinite {
                what: "mass properties (parameters too large)",
            });
        }
        Ok(rig)
    }

    /// Builds without validation: only for parameters known to be valid.
    fn build(p: Params<T>) -> Self {
        let z = T::zero();
        let [m1, m2, m3, m4] = p.links;
        let (pr, pl) = match p.payload_chain {
            Chain::Right => (p.payload, z),
            Chain::Left => (z, p.payload),
        };
        Self {
            right: ChainMass::new(p.l1, p.l2, &m1, &m2, p.rotor.x, pr),
            left: ChainMass::new(p.l3, p.l4, &m3, &m4, p.rotor.y, pl),
            p,
        }
    }

    /// The project's default rig ([`Params::default_rig`]); its validity is a tested property.
    pub fn default_rig() -> Self {
        Self::build(Params::default_rig())
    }

    /// The parameters this rig was built from.
    pub fn params(&self) -> &Params<T> {
        &self.p
    }

    /// The singularity margin in force.
    pub fn margin(&self) -> T {
        self.p.margin
    }

    /// A copy of this rig with another singularity margin (validated like the others).
    pub fn with_margin(&self, margin: T) -> Result<Self, Error> {
        Self::new(Params { margin, ..self.p })
    }

    /// Motor axis A = (d/2, 0).
    pub fn a(&self) -> Vector2<T> {
        Vector2::new(self.p.d * c(0.5), T::zero())
    }

    /// Motor axis C = (-d/2, 0).
    pub fn c(&self) -> Vector2<T> {
        Vector2::new(-self.p.d * c(0.5), T::zero())
    }
}

//! Closed-chain dynamics through the two virtual serial arms (paper §3.1, eqs. 11-15).
//!
//! Cutting P leaves two 2-link arms hanging from A and C. Their equations of motion
//! `M0 θ̈ + V0 + G0 = τ0` (joint order `[θ1, θ3, θ2, θ4]`) are textbook; the closed chain's
//! active torques follow by the principle of virtual work, `τ_a = Wᵀ τ0`, since the
//! constraint forces at P do no work on motions `δθ = W δθ_a` that respect the loop.

use nalgebra::{Matrix2, Matrix4, RealField, Vector2, Vector4};

use crate::params::ChainMass;
use crate::util::{cross, finite_result, finite2, perp, sign0, to_f64};
use crate::{Configuration, Error, FiveBar, SingularityKind};

/// The two serial arms' dynamics (eq. 15), in the joint order `[θ1, θ3, θ2, θ4]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SerialDynamics<T> {
    /// Inertia matrix M0 (4x4, kg m²): block diagonal per chain after reordering.
    pub m0: Matrix4<T>,
    /// Coriolis and centrifugal torques V0 (N m).
    pub v0: Vector4<T>,
    /// Gravity torques G0 (N m).
    pub g0: Vector4<T>,
}

/// The closed chain's model in the active coordinates: `M_a θ̈_a + h_a + τ_friction = τ_a`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReducedModel<T> {
    /// `M_a = Wᵀ M0 W` (2x2, kg m²), symmetric positive definite.
    pub ma: Matrix2<T>,
    /// `h_a = Wᵀ (M0 Ẇ θ̇_a + V0 + G0)` (N m), velocity and gravity terms, friction excluded.
    pub ha: Vector2<T>,
}

/// One serial arm's terms: inertia entries, velocity and gravity torques.
#[derive(Debug, Clone, Copy)]
struct ArmTerms<T> {
    m11: T,
    m12: T,
    m22: T,
    v1: T,
    v2: T,
    g1: T,
    g2: T,
}

impl<T: RealField + Copy> ArmTerms<T> {
    /// A 2-link arm, proximal angle absolute (direction `ea`), distal angle relative
    /// (distal direction `eb`), rates `w1` (proximal) and `w2` (relative).
    #[inline]
    fn new(
        cm: &ChainMass<T>,
        ea: &Vector2<T>,
        eb: &Vector2<T>,
        w1: T,
        w2: T,
        g: &Vector2<T>,
    ) -> Self {
        let cos2 = ea.dot(eb);
        let sin2 = cross(ea, eb);
        let k = cm.la * cm.sb;
        let kc = k * cos2;
        let ks = k * sin2;
        let two = T::one() + T::one();
        // U = -g·(Σ m r_c): G = ∂U/∂q, with ∂ea/∂q1 = ea⊥ and ∂eb/∂q = eb⊥.
        let gb = -cm.sb * g.dot(&perp(eb));
        Self {
            m11: cm.ia + cm.ib + cm.mb * cm.la * cm.la + two * kc,
            m12: cm.ib + kc,
            m22: cm.ib,
            v1: -ks * (two * w1 * w2 + w2 * w2),
            v2: ks * w1 * w1,
            g1: -(cm.sa + cm.mb * cm.la) * g.dot(&perp(ea)) + gb,
            g2: gb,
        }
    }

    /// `M θ̈ + V + G` for this arm.
    #[inline]
    fn torque(&self, a1: T, a2: T) -> (T, T) {
        (
            self.m11 * a1 + self.m12 * a2 + self.v1 + self.g1,
            self.m12 * a1 + self.m22 * a2 + self.v2 + self.g2,
        )
    }
}

/// # Dynamics (§3.1–3.2, eqs. 11–15)
///
/// The two serial arms of the virtual cut, the closed chain's inverse dynamics through `Wᵀ`,
/// the reduced model and forward dynamics.
impl<T: RealField + Copy> FiveBar<T> {
    #[inline]
    fn arms(&self, q: &Configuration<T>, dtheta: &Vector4<T>) -> (ArmTerms<T>, ArmTerms<T>) {
        let g = &self.p.gravity;
        let [e1, e2, e3, e4] = &q.e;
        (
            ArmTerms::new(&self.right, e1, e2, dtheta.x, dtheta.z, g),
            ArmTerms::new(&self.left, e3, e4, dtheta.y, dtheta.w, g),
        )
    }

    /// The serial arms' M0, V0, G0 (eq. 15) at configuration `q` with all four joint rates
    /// `dtheta = [θ̇1, θ̇3, θ̇2, θ̇4]` (rad/s). The payload sits at the tip of the chain chosen
    /// in the parameters; rotor inertia is on the θ1 and θ3 diagonal.
    pub fn serial_dynamics(
        &self,
        q: &Configuration<T>,
        dtheta: Vector4<T>,
    ) -> Result<SerialDynamics<T>, Error> {
        if !dtheta.iter().all(|x| x.is_finite()) {
            return Err(Error::NonFinite { what: "dtheta" });
        }
        let (r, l) = self.arms(q, &dtheta);
        let z = T::zero();
        #[rustfmt::skip]
        let m0 = Matrix4::new(
            r.m11, z,     r.m12, z,
            z,     l.m11, z,     l.m12,
            r.m12, z,     r.m22, z,
            z,     l.m12, z,     l.m22,
        );
        Ok(SerialDynamics {
            m0: finite_result(m0)?,
            v0: finite_result(Vector4::new(r.v1, l.v1, r.v2, l.v2))?,
            g0: finite_result(Vector4::new(r.g1, l.g1, r.g2, l.g2))?,
        })
    }

    /// Friction torque at the active joints, `b ω + f sign(ω)` (sign(0) = 0), N m.
    pub fn friction(&self, dtheta_a: &Vector2<T>) -> Vector2<T> {
        let p = &self.p;
        Vector2::new(
            p.viscous.x * dtheta_a.x + p.coulomb.x * sign0(dtheta_a.x),
            p.viscous.y * dtheta_a.y + p.coulomb.y * sign0(dtheta_a.y),
        )
    }

    /// [`friction`](Self::friction) for rates that may be bad input (a binding's, a log's).
    ///
    /// Errors: [`Error::NonFinite`] for a NaN or infinite rate, or a torque that overflows.
    pub fn try_friction(&self, dtheta_a: &Vector2<T>) -> Result<Vector2<T>, Error> {
        finite2(dtheta_a, "dtheta_a")?;
        finite_result(self.friction(dtheta_a))
    }

    /// Closed-chain inverse dynamics (eq. 11 with eq. 15): the motor torques (N m) that give
    /// active accelerations `ddtheta_a` at rates `dtheta_a`,
    /// `τ_a = Wᵀ (M0 θ̈ + V0 + G0) + friction`, with `θ̇ = W θ̇_a`, `θ̈ = W θ̈_a + Ẇ θ̇_a`.
    ///
    /// Errors: non-finite input; type II below the margin.
    pub fn inverse_dynamics(
        &self,
        q: &Configuration<T>,
        dtheta_a: Vector2<T>,
        ddtheta_a: Vector2<T>,
    ) -> Result<Vector2<T>, Error> {
        finite2(&dtheta_a, "dtheta_a")?;
        finite2(&ddtheta_a, "ddtheta_a")?;
        let g = self.passive_jacobian(q)?;
        finite_result(
            self.inverse_dynamics_with(q, &g, &dtheta_a, &ddtheta_a) + self.friction(&dtheta_a),
        )
    }

    /// `Wᵀ (M0 θ̈ + V0 + G0)` for a configuration whose G is already known and guarded.
    #[inline]
    pub(crate) fn inverse_dynamics_with(
        &self,
        q: &Configuration<T>,
        g: &Matrix2<T>,
        dtheta_a: &Vector2<T>,
        ddtheta_a: &Vector2<T>,
    ) -> Vector2<T> {
        let dp = g * dtheta_a;
        let ddp = g * ddtheta_a + self.bias_with(q, g, dtheta_a);
        let dtheta = Vector4::new(dtheta_a.x, dtheta_a.y, dp.x, dp.y);
        let (r, l) = self.arms(q, &dtheta);
        let (t1, t2) = r.torque(ddtheta_a.x, ddp.x);
        let (t3, t4) = l.torque(ddtheta_a.y, ddp.y);
        // τ_a = Wᵀ τ0 = τ0_active + Gᵀ τ0_passive.
        Vector2::new(t1, t3) + g.transpose() * Vector2::new(t2, t4)
    }

    /// The reduced model `M_a`, `h_a` at `q` and rates `dtheta_a`.
    /// Errors: non-finite rates; type II below the margin.
    pub fn reduced_model(
        &self,
        q: &Configuration<T>,
        dtheta_a: Vector2<T>,
    ) -> Result<ReducedModel<T>, Error> {
        finite2(&dtheta_a, "dtheta_a")?;
        let g = self.passive_jacobian(q)?;
        let m = self.reduced_with(q, &g, &dtheta_a);
        finite_result(m.ma)?;
        finite_result(m.ha)?;
        Ok(m)
    }

    pub(crate) fn reduced_with(
        &self,
        q: &Configuration<T>,
        g: &Matrix2<T>,
        dtheta_a: &Vector2<T>,
    ) -> ReducedModel<T> {
        let dp = g * dtheta_a;
        let bias = self.bias_with(q, g, dtheta_a);
        let dtheta = Vector4::new(dtheta_a.x, dtheta_a.y, dp.x, dp.y);
        let (r, l) = self.arms(q, &dtheta);
        // Per chain, its two joints move as Wc θ̇_a with Wc = [[1, 0], [g11, g12]] (right)
        // or [[0, 1], [g21, g22]] (left); M_a = Σ Wcᵀ Mc Wc.
        let wr = Matrix2::new(T::one(), T::zero(), g.m11, g.m12);
        let wl = Matrix2::new(T::zero(), T::one(), g.m21, g.m22);
        let mr = Matrix2::new(r.m11, r.m12, r.m12, r.m22);
        let ml = Matrix2::new(l.m11, l.m12, l.m12, l.m22);
        let ma = wr.transpose() * mr * wr + wl.transpose() * ml * wl;
        let (h1, h2) = r.torque(T::zero(), bias.x);
        let (h3, h4) = l.torque(T::zero(), bias.y);
        let ha = Vector2::new(h1, h3) + g.transpose() * Vector2::new(h2, h4);
        ReducedModel { ma, ha }
    }

    /// Forward dynamics from the reduced model: `θ̈_a = M_a⁻¹ (τ_a - h_a - friction)`, rad/s².
    ///
    /// Errors: non-finite input; type II below the margin (where `M_a` is unbounded).
    pub fn forward_dynamics(
        &self,
        q: &Configuration<T>,
        dtheta_a: Vector2<T>,
        tau_a: Vector2<T>,
    ) -> Result<Vector2<T>, Error> {
        finite2(&dtheta_a, "dtheta_a")?;
        finite2(&tau_a, "tau_a")?;
        let g = self.passive_jacobian(q)?;
        let m = self.reduced_with(q, &g, &dtheta_a);
        let rhs = finite_result(tau_a - m.ha - self.friction(&dtheta_a))?;
        solve_spd2(&m.ma, &rhs, q, self.p.margin)
    }
}

/// Solves the 2x2 SPD system `m x = b`, refusing a matrix that has lost definiteness
/// (which only the approach to a type II singularity can cause).
pub(crate) fn solve_spd2<T: RealField + Copy>(
    m: &Matrix2<T>,
    b: &Vector2<T>,
    q: &Configuration<T>,
    margin: T,
) -> Result<Vector2<T>, Error> {
    let det = m.m11 * m.m22 - m.m12 * m.m21;
    let x = Vector2::new(m.m22 * b.x - m.m12 * b.y, m.m11 * b.y - m.m21 * b.x) / det;
    if det > T::zero() && m.m11 > T::zero() {
        finite_result(x)
    } else {
        Err(Error::Singular {
            kind: SingularityKind::TypeII,
            measure: to_f64(q.sin24().abs()),
            margin: to_f64(margin),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::WorkingMode;

    /// The definiteness test itself (a valid rig's M_a is positive definite wherever the
    /// margin lets forward dynamics run, so only a matrix made here reaches it): a 2x2
    /// system is solved only when its matrix is positive definite (m11 > 0 and det > 0),
    /// and the solution is that of Cramer's rule, checked by multiplying back.
    #[test]
    fn solve_spd2_solves_only_positive_definite_systems() -> Result<(), Error> {
        let rig = FiveBar::<f64>::default_rig();
        let q = rig.ik_configuration(Vector2::new(0.0, 0.25), WorkingMode::OUTWARD)?;
        let b = Vector2::new(0.3, -0.7);
        let m = Matrix2::new(2.0, 0.5, 0.5, 1.0);
        let x = solve_spd2(&m, &b, &q, 1e-6)?;
        assert!((m * x - b).amax() < 1e-15, "{x}");
        for (m, why) in [
            (Matrix2::new(1.0, 2.0, 2.0, 1.0), "indefinite: det < 0"),
            (Matrix2::new(1.0, 1.0, 1.0, 1.0), "semidefinite: det = 0"),
            (
                Matrix2::new(-1.0, 0.0, 0.0, -2.0),
                "negative definite: det > 0, m11 < 0",
            ),
            (
                Matrix2::new(0.0, 1.0, -1.0, 0.0),
                "m11 = 0 with det > 0 (not symmetric)",
            ),
            (Matrix2::zeros(), "zero"),
        ] {
            assert!(
                matches!(
                    solve_spd2(&m, &b, &q, 1e-6),
                    Err(Error::Singular {
                        kind: SingularityKind::TypeII,
                        ..
                    })
                ),
                "{why}"
            );
        }
        Ok(())
    }
}

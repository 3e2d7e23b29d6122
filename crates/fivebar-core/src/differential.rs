//! First and second order kinematics: the Jacobian by the orthogonality method (paper §2.3,
//! eqs. 8-10), the passive Jacobian G, the W matrix (eq. 12) and its bias term.

use nalgebra::{Matrix2, Matrix4x2, RealField, Vector2, Vector4};

use crate::kinematics::guard;
use crate::util::{cross, finite_result, finite2, perp};
use crate::{Configuration, Error, FiveBar, SingularityKind};

/// # Velocities: Jacobian (§2.3, eqs. 7–10) and W (§3.1, eq. 12)
///
/// `J`, `J⁻¹`, `G = ∂θ_p/∂θ_a`, `W = [I; G]`, and the bias terms `Ẇ θ̇_a`, `J̇ θ̇_a`
/// that accelerations need.
impl<T: RealField + Copy> FiveBar<T> {
    /// The Jacobian `J`, `Ṗ = J θ̇_a` (2x2, m/rad), by the orthogonality of position and
    /// velocity vectors (paper eqs. 9-10): dotting `Ṗ` with `r2 = BP` and `r4 = DP` removes
    /// the passive rates, so `[r2ᵀ; r4ᵀ] Ṗ = diag(l1 l2 sin θ2, l3 l4 sin θ4) θ̇_a` and
    ///
    /// $$J = \frac{1}{\sin(\phi_4-\phi_2)}\begin{bmatrix} l_1 S_2 S_{34} & -l_3 S_4 S_{12} \\\\
    /// -l_1 S_2 C_{34} & l_3 S_4 C_{12}\end{bmatrix}.$$
    ///
    /// Errors: [`Error::Singular`] (type II) below the margin.
    pub fn jacobian(&self, q: &Configuration<T>) -> Result<Matrix2<T>, Error> {
        let s = q.sin24();
        guard(SingularityKind::TypeII, s.abs(), self.p.margin)?;
        let [_, e2, _, e4] = q.e;
        let k1 = self.p.l1 * q.sin2() / s;
        let k3 = self.p.l3 * q.sin4() / s;
        finite_result(Matrix2::new(k1 * e4.y, -k3 * e2.y, -k1 * e4.x, k3 * e2.x))
    }

    /// The inverse Jacobian, `θ̇_a = J⁻¹ Ṗ` (rad/m), from eq. (9) directly:
    /// row i is `e_distalᵀ / (l_proximal sin θ_passive)`. Errors: type I below the margin.
    pub fn inverse_jacobian(&self, q: &Configuration<T>) -> Result<Matrix2<T>, Error> {
        let (s2, s4) = (q.sin2(), q.sin4());
        guard(SingularityKind::TypeIRight, s2.abs(), self.p.margin)?;
        guard(SingularityKind::TypeILeft, s4.abs(), self.p.margin)?;
        let [_, e2, _, e4] = q.e;
        let k1 = self.p.l1 * s2;
        let k3 = self.p.l3 * s4;
        finite_result(Matrix2::new(e2.x / k1, e2.y / k1, e4.x / k3, e4.y / k3))
    }

    /// The passive Jacobian `G = ∂θ_p/∂θ_a` (2x2), from the loop-closure velocity equation
    /// dotted with the distal link directions. Errors: type II below the margin.
    pub fn passive_jacobian(&self, q: &Configuration<T>) -> Result<Matrix2<T>, Error> {
        let s = q.sin24();
        guard(SingularityKind::TypeII, s.abs(), self.p.margin)?;
        let pr = &self.p;
        let [e1, e2, e3, e4] = q.e;
        // φ̇2 = (l3 S4 θ̇3 - l1 sin(φ4-θ1) θ̇1) / (l2 S); φ̇4 = (l3 sin(φ2-θ3) θ̇3 - l1 S2 θ̇1) / (l4 S)
        let inv_s = T::one() / s;
        let a = self.right.inv_lb * inv_s;
        let b = self.left.inv_lb * inv_s;
        finite_result(Matrix2::new(
            -pr.l1 * cross(&e1, &e4) * a - T::one(),
            pr.l3 * q.sin4() * a,
            -pr.l1 * q.sin2() * b,
            pr.l3 * cross(&e3, &e2) * b - T::one(),
        ))
    }

    /// `W = [I; G]` (4x2, eq. 12): `θ̇ = W θ̇_a` in the joint order `[θ1, θ3, θ2, θ4]`.
    /// Errors: type II below the margin.
    pub fn w_matrix(&self, q: &Configuration<T>) -> Result<Matrix4x2<T>, Error> {
        Ok(w_from_g(&self.passive_jacobian(q)?))
    }

    /// The bias term `Ẇ θ̇_a` (4-vector, rad/s², first two entries zero): the joint
    /// accelerations when `θ̈_a = 0`, so that `θ̈ = W θ̈_a + Ẇ θ̇_a`. Analytic, from the
    /// loop-closure acceleration equation. Errors: non-finite rates; type II below the margin.
    pub fn w_bias(&self, q: &Configuration<T>, dtheta_a: Vector2<T>) -> Result<Vector4<T>, Error> {
        finite2(&dtheta_a, "dtheta_a")?;
        let g = self.passive_jacobian(q)?;
        let b = self.bias_with(q, &g, &dtheta_a);
        finite_result(Vector4::new(T::zero(), T::zero(), b.x, b.y))
    }

    /// All four joint rates `θ̇ = W θ̇_a`. Errors: as [`FiveBar::w_matrix`].
    pub fn joint_velocities(
        &self,
        q: &Configuration<T>,
        dtheta_a: Vector2<T>,
    ) -> Result<Vector4<T>, Error> {
        finite2(&dtheta_a, "dtheta_a")?;
        let g = self.passive_jacobian(q)?;
        let dp = g * dtheta_a;
        finite_result(Vector4::new(dtheta_a.x, dtheta_a.y, dp.x, dp.y))
    }

    /// Passive accelerations for zero active acceleration, given G (already guarded).
    pub(crate) fn bias_with(
        &self,
        q: &Configuration<T>,
        g: &Matrix2<T>,
        dtheta_a: &Vector2<T>,
    ) -> Vector2<T> {
        let pr = &self.p;
        let [e1, e2, e3, e4] = q.e;
        let dp = g * dtheta_a;
        let (w1, w3) = (dtheta_a.x, dtheta_a.y);
        let (w12, w34) = (w1 + dp.x, w3 + dp.y);
        // l2 φ̈2 e2⊥ - l4 φ̈4 e4⊥ = R, the centripetal terms of both chains.
        let r = e1 * (pr.l1 * w1 * w1) + e2 * (pr.l2 * w12 * w12)
            - e3 * (pr.l3 * w3 * w3)
            - e4 * (pr.l4 * w34 * w34);
        let inv_s = T::one() / q.sin24();
        Vector2::new(
            r.dot(&e4) * (self.right.inv_lb * inv_s),
            r.dot(&e2) * (self.left.inv_lb * inv_s),
        )
    }

    /// `J̇ θ̇_a`: the acceleration of P when `θ̈_a = 0`. Errors: as [`FiveBar::w_bias`].
    pub fn jacobian_bias(
        &self,
        q: &Configuration<T>,
        dtheta_a: Vector2<T>,
    ) -> Result<Vector2<T>, Error> {
        finite2(&dtheta_a, "dtheta_a")?;
        let g = self.passive_jacobian(q)?;
        let b = self.bias_with(q, &g, &dtheta_a);
        let w1 = dtheta_a.x;
        let w12 = w1 + (g * dtheta_a).x;
        let [e1, e2, _, _] = q.e;
        let l1 = self.p.l1;
        let l2 = self.p.l2;
        finite_result(-e1 * (l1 * w1 * w1) + perp(&e2) * (l2 * b.x) - e2 * (l2 * w12 * w12))
    }
}

/// `[I; G]`.
pub(crate) fn w_from_g<T: RealField + Copy>(g: &Matrix2<T>) -> Matrix4x2<T> {
    let (o, z) = (T::one(), T::zero());
    Matrix4x2::new(o, z, z, o, g.m11, g.m12, g.m21, g.m22)
}

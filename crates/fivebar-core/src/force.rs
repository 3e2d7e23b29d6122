//! The external force on P, estimated from the motor torques and the motion.

use nalgebra::{RealField, Vector2};

use crate::util::{finite_result, finite2};
use crate::{Configuration, Error, FiveBar};

/// # External force on P (beyond the paper)
impl<T: RealField + Copy> FiveBar<T> {
    /// The external force acting on P (N, world frame): the force applied **on** the rig at
    /// P from outside (a hand, a wall), estimated from the motor torques `tau_a` (N m) and
    /// the motion (`dtheta_a` rad/s, `ddtheta_a` rad/s²) at configuration `q`.
    ///
    /// With an external force the equations of motion read
    /// `M_a θ̈_a + h_a + friction = τ_a + Jᵀ F_ext` (virtual work: the force does
    /// `F_extᵀ δp = (Jᵀ F_ext)ᵀ δθ_a`), so
    ///
    /// $$F_{ext} = J^{-\top}\left(\mathrm{ID}(q, \dot\theta_a, \ddot\theta_a) - \tau_a\right).$$
    ///
    /// The force the rig exerts on its surroundings is the negative of this.
    ///
    /// Errors: non-finite input; [`Error::Singular`] below the margin for type II (the
    /// dynamics are unbounded) and for type I (`J⁻ᵀ` is unbounded: a force along a stretched
    /// chain produces no torque and cannot be seen).
    pub fn estimate_force(
        &self,
        q: &Configuration<T>,
        dtheta_a: Vector2<T>,
        ddtheta_a: Vector2<T>,
        tau_a: Vector2<T>,
    ) -> Result<Vector2<T>, Error> {
        finite2(&tau_a, "tau_a")?;
        let inv = self.inverse_jacobian(q)?;
        let id = self.inverse_dynamics(q, dtheta_a, ddtheta_a)?;
        finite_result(inv.transpose() * finite_result(id - tau_a)?)
    }
}

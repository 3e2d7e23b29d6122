//! Forces from outside acting on P: none, a constant push, a timed push, a wall.
//!
//! A [`ForceField`] is evaluated once a physics step (or a control tick) from the time and
//! the state of P, and handed to [`crate::Plant::set_external_force`].

use nalgebra::Vector2;

use crate::SimError;

/// An external force acting on P, N, in the world frame, as a function of time and of P's
/// position and velocity.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum ForceField {
    /// No force.
    #[default]
    None,
    /// The same force at all times, N.
    Constant(Vector2<f64>),
    /// A trapezoidal push along `direction`: zero until `start`, rising linearly to `peak`
    /// over `rise`, held for `hold`, falling linearly to zero over `fall` (all in s).
    Push {
        /// Direction of the force (any non-zero length; normalized on use).
        direction: Vector2<f64>,
        /// Peak magnitude, N (>= 0). A hand: 1..20 N.
        peak: f64,
        /// Time the rise begins, s (>= 0).
        start: f64,
        /// Rise time, s (>= 0; 0 is a step).
        rise: f64,
        /// Time at the peak, s (>= 0).
        hold: f64,
        /// Fall time, s (>= 0; 0 is a step).
        fall: f64,
    },
    /// A one-sided wall through `point` with inward unit `normal` (pointing out of the wall,
    /// into free space): where P is behind it by a penetration `δ = (point - p)·n > 0` it
    /// pushes back with `F = (k δ - c ṗ·n) n`, never pulling (the magnitude is clipped at
    /// zero); zero in free space. The damping acts only while penetrating.
    Wall {
        /// A point on the wall's surface, m.
        point: Vector2<f64>,
        /// Normal out of the wall (any non-zero length; normalized on use).
        normal: Vector2<f64>,
        /// Stiffness k, N/m (>= 0). A hard surface: 1e3..1e5.
        stiffness: f64,
        /// Damping c, N s/m (>= 0).
        damping: f64,
    },
}

fn bad(name: &'static str, expected: &'static str, value: f64) -> Result<(), SimError> {
    Err(SimError::InvalidScenario {
        name,
        expected,
        value,
    })
}

fn nonneg(name: &'static str, v: f64) -> Result<(), SimError> {
    SimError::setting(fivebar_core::nonnegative(name, v)).map(drop)
}

fn direction(name: &'static str, v: &Vector2<f64>) -> Result<(), SimError> {
    let n = v.norm();
    if !(v.x.is_finite() && v.y.is_finite()) {
        bad(
            name,
            "a finite vector",
            if v.x.is_finite() { v.y } else { v.x },
        )
    } else if n > 0.0 && n.is_finite() {
        Ok(())
    } else {
        bad(name, "a non-zero vector", n)
    }
}

impl ForceField {
    /// Checks the settings: finite, non-negative magnitudes and times, non-zero directions.
    ///
    /// Errors: [`SimError::InvalidScenario`] naming the first bad setting.
    pub fn validate(&self) -> Result<(), SimError> {
        match *self {
            Self::None => Ok(()),
            Self::Constant(f) => {
                if f.x.is_finite() && f.y.is_finite() {
                    Ok(())
                } else {
                    bad(
                        "force.constant",
                        "a finite vector",
                        if f.x.is_finite() { f.y } else { f.x },
                    )
                }
            }
            Self::Push {
                direction: d,
                peak,
                start,
                rise,
                hold,
                fall,
            } => {
                direction("force.push.direction", &d)?;
                nonneg("force.push.peak", peak)?;
                nonneg("force.push.start", start)?;
                nonneg("force.push.rise", rise)?;
                nonneg("force.push.hold", hold)?;
                nonneg("force.push.fall", fall)
            }
            Self::Wall {
                point,
                normal,
                stiffness,
                damping,
            } => {
                if !(point.x.is_finite() && point.y.is_finite()) {
                    return bad(
                        "force.wall.point",
                        "a finite point",
                        if point.x.is_finite() {
                            point.y
                        } else {
                            point.x
                        },
                    );
                }
                direction("force.wall.normal", &normal)?;
                nonneg("force.wall.stiffness", stiffness)?;
                nonneg("force.wall.damping", damping)
            }
        }
    }

    /// The force on P, N, at time `t` (s) with P at `p` (m) moving at `v` (m/s).
    /// Settings that fail [`ForceField::validate`] give unspecified (possibly non-finite)
    /// values.
    pub fn at(&self, t: f64, p: Vector2<f64>, v: Vector2<f64>) -> Vector2<f64> {
        match *self {
            Self::None => Vector2::zeros(),
            Self::Constant(f) => f,
            Self::Push {
                direction,
                peak,
                start,
                rise,
                hold,
                fall,
            } => {
                let s = t - start;
                let level = if s < 0.0 {
                    0.0
                } else if s < rise {
                    s / rise
                } else if s < rise + hold {
                    1.0
                } else if s < rise + hold + fall {
                    1.0 - (s - rise - hold) / fall
                } else {
                    0.0
                };
                direction.normalize() * (peak * level)
            }
            Self::Wall {
                point,
                normal,
                stiffness,
                damping,
            } => {
                let n = normal.normalize();
                let depth = (point - p).dot(&n);
                if depth <= 0.0 {
                    return Vector2::zeros();
                }
                // Never pulling: a wall only pushes, even while P leaves it fast.
                n * (stiffness * depth - damping * v.dot(&n)).max(0.0)
            }
        }
    }
}

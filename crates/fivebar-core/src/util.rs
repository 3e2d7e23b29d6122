//! Small numeric helpers shared by the modules.

use nalgebra::{RealField, SMatrix, Vector2};

use crate::Error;

/// An f64 constant in the working precision.
#[inline(always)]
pub(crate) fn c<T: RealField + Copy>(x: f64) -> T {
    nalgebra::convert::<f64, T>(x)
}

/// A value in f64 for error reports (NaN if it does not convert, which cannot happen for
/// f32 and f64).
pub(crate) fn to_f64<T: RealField + Copy>(x: T) -> f64 {
    x.to_subset().unwrap_or(f64::NAN)
}

/// z component of the planar cross product.
#[inline(always)]
pub(crate) fn cross<T: RealField + Copy>(a: &Vector2<T>, b: &Vector2<T>) -> T {
    a.x * b.y - a.y * b.x
}

/// `a` turned a quarter turn counter-clockwise: the derivative direction of a unit vector.
#[inline(always)]
pub(crate) fn perp<T: RealField + Copy>(a: &Vector2<T>) -> Vector2<T> {
    Vector2::new(-a.y, a.x)
}

/// Unit vector at angle `a`.
#[inline(always)]
pub(crate) fn unit<T: RealField + Copy>(a: T) -> Vector2<T> {
    let (s, co) = crate::maths::sin_cos(a);
    Vector2::new(co, s)
}

/// Wraps an angle to (-pi, pi].
pub fn wrap_angle<T: RealField + Copy>(a: T) -> T {
    let two_pi = T::two_pi();
    let pi = T::pi();
    if a > -pi && a <= pi {
        return a;
    }
    // The float remainder is exact: `a` less whole turns of the float 2π, in (-2π, 2π), at
    // any magnitude (a turn count by `floor` rounds by more than π past ~1e16 rad). One
    // more turn brings it into range, the closed end at +π as docs/conventions.md asks.
    let x = a % two_pi;
    if x <= -pi {
        x + two_pi
    } else if x > pi {
        x - two_pi
    } else {
        x
    }
}

/// The tolerance of [`try_wrap_angle`], rad: it refuses an angle whose float spacing could
/// exceed this (2^-10 rad, about 1 mrad).
const WRAP_TOLERANCE: f64 = 1.0 / 1024.0;

/// The largest |angle| (rad) [`try_wrap_angle`] wraps in precision `T`: `2^-10 / ε`, where the
/// spacing of floats (at most |a| ε) still resolves 1 mrad; 2^42 ≈ 4.4e12 rad in f64, 2^13 =
/// 8192 rad in f32. Beyond it `a mod 2π` is mostly rounding: the float `a` stands for
/// every angle within its spacing (whole turns at 1e300), so the exact remainder
/// [`wrap_angle`] returns is one of many.
pub fn wrap_limit<T: RealField + Copy>() -> T {
    c::<T>(WRAP_TOLERANCE) / T::default_epsilon()
}

/// [`wrap_angle`] for angles of unknown origin: wraps to (-π, π], refusing an angle too
/// large for the result to mean anything.
///
/// Errors: [`Error::NonFinite`] (`"angle"`) for NaN or an infinity;
/// [`Error::InvalidParameter`] (`"angle"`) for |a| > [`wrap_limit`].
pub fn try_wrap_angle<T: RealField + Copy>(a: T) -> Result<T, Error> {
    if !a.is_finite() {
        return Err(Error::NonFinite { what: "angle" });
    }
    if a.abs() > wrap_limit::<T>() {
        return Err(Error::InvalidParameter {
            name: "angle",
            expected: WRAP_EXPECTED,
            value: to_f64(a),
        });
    }
    Ok(wrap_angle(a))
}

/// What [`try_wrap_angle`] and [`angles2`] expect of an angle.
pub(crate) const WRAP_EXPECTED: &str =
    "|angle| <= 2^-10 / epsilon (4.4e12 rad in f64, 8192 rad in f32)";

/// `Ok(())` when both angles are finite and within [`wrap_limit`]: beyond it the spacing of
/// floats exceeds 1 mrad, and an angle's sine, cosine or wrapped value is mostly rounding.
///
/// Errors: [`Error::NonFinite`] (`what`); [`Error::InvalidParameter`] (`what`).
pub(crate) fn angles2<T: RealField + Copy>(
    v: &Vector2<T>,
    what: &'static str,
) -> Result<(), Error> {
    finite2(v, what)?;
    match [v.x, v.y].into_iter().find(|a| a.abs() > wrap_limit::<T>()) {
        Some(a) => Err(Error::InvalidParameter {
            name: what,
            expected: WRAP_EXPECTED,
            value: to_f64(a),
        }),
        None => Ok(()),
    }
}

/// The most steps a path check walks ([`crate::JointTrajectory::new`],
/// [`crate::FourierTrajectory::new`]) in f64: 10^7, seconds of checking, 2.8 hours of path at
/// the usual 1 ms step. A longer check would run for hours, or for ever once `t + step`
/// rounds back to `t` (a duration of 1e300 s). In f32 the bound is 2^19 (`1 / (16 ε)`), so
/// that `t + step` still moves `t` by the step to within an eighth of it up to the end.
pub const MAX_CHECK_STEPS: f64 = 1e7;

/// `Ok(())` when checking `duration` s at every `step` s takes at most [`MAX_CHECK_STEPS`]
/// steps (fewer in f32, as there).
pub(crate) fn check_steps<T: RealField + Copy>(duration: T, step: T) -> Result<(), Error> {
    let precision = T::one() / (c::<T>(16.0) * T::default_epsilon());
    if duration / step <= c::<T>(MAX_CHECK_STEPS).min(precision) {
        Ok(())
    } else {
        Err(Error::InvalidParameter {
            name: "duration",
            expected: "at most 1e7 steps of the path check (duration / step <= 1e7)",
            value: to_f64(duration),
        })
    }
}

/// `Ok(v)` when `ok`, else [`Error::InvalidParameter`] for `name` with what it `expected`:
/// the one way every setting of this crate and of the crates built on it is refused (the
/// common ranges are the functions below).
pub fn check_param<T: RealField + Copy>(
    name: &'static str,
    expected: &'static str,
    v: T,
    ok: bool,
) -> Result<T, Error> {
    if ok {
        Ok(v)
    } else {
        Err(Error::InvalidParameter {
            name,
            expected,
            value: to_f64(v),
        })
    }
}

/// `Ok(v)` for a finite `v`, else [`Error::InvalidParameter`] for `name`.
pub fn finite_value<T: RealField + Copy>(name: &'static str, v: T) -> Result<T, Error> {
    check_param(name, "a finite value", v, v.is_finite())
}

/// `Ok(v)` for a finite `v > 0`, else [`Error::InvalidParameter`] for `name`: periods,
/// rates, limits, durations.
pub fn positive<T: RealField + Copy>(name: &'static str, v: T) -> Result<T, Error> {
    check_param(
        name,
        "a finite value > 0",
        v,
        v.is_finite() && v > T::zero(),
    )
}

/// `Ok(v)` for a finite `v >= 0`, else [`Error::InvalidParameter`] for `name`: gains,
/// friction, tolerances.
pub fn nonnegative<T: RealField + Copy>(name: &'static str, v: T) -> Result<T, Error> {
    check_param(
        name,
        "a finite value >= 0",
        v,
        v.is_finite() && v >= T::zero(),
    )
}

/// `Ok(v)` for `v` in [0, 1), else [`Error::InvalidParameter`] for `name`: a singularity
/// margin or guard (a measure of 1 is the farthest a configuration gets from one).
pub fn fraction<T: RealField + Copy>(name: &'static str, v: T) -> Result<T, Error> {
    let ok = v.is_finite() && v >= T::zero() && v < T::one();
    check_param(name, "a value in [0, 1)", v, ok)
}

/// `Ok(v)` for `v` in (0, 1), else [`Error::InvalidParameter`] for `name`: a singularity
/// margin that must keep the singularity itself out (a rig's, a simulated path's).
pub fn open_fraction<T: RealField + Copy>(name: &'static str, v: T) -> Result<T, Error> {
    let ok = v.is_finite() && v > T::zero() && v < T::one();
    check_param(name, "a value in (0, 1)", v, ok)
}

/// `Ok(v)` for `v` in [0, 1], else [`Error::InvalidParameter`] for `name`: a share (of a
/// control period, of a torque limit).
pub fn unit_interval<T: RealField + Copy>(name: &'static str, v: T) -> Result<T, Error> {
    let ok = v.is_finite() && v >= T::zero() && v <= T::one();
    check_param(name, "a value in [0, 1]", v, ok)
}

/// `Ok(v)` when both components of `v` are finite, else [`Error::InvalidParameter`]
/// for `name` (a parameter; [`finite2`] is for inputs).
pub(crate) fn finite_param<T: RealField + Copy>(
    name: &'static str,
    v: Vector2<T>,
) -> Result<Vector2<T>, Error> {
    let bad = [v.x, v.y].into_iter().find(|x| !x.is_finite());
    match bad {
        Some(x) => Err(Error::InvalidParameter {
            name,
            expected: "a pair of finite values",
            value: to_f64(x),
        }),
        None => Ok(v),
    }
}

/// `Ok(())` when both components are finite.
#[inline(always)]
pub(crate) fn finite2<T: RealField + Copy>(
    v: &Vector2<T>,
    what: &'static str,
) -> Result<(), Error> {
    if v.x.is_finite() && v.y.is_finite() {
        Ok(())
    } else {
        Err(Error::NonFinite { what })
    }
}

/// `Ok(t)` for a finite time `t`, else [`Error::NonFinite`] for `"t"`.
#[inline(always)]
pub(crate) fn finite_time<T: RealField + Copy>(t: T) -> Result<T, Error> {
    if t.is_finite() {
        Ok(t)
    } else {
        Err(Error::NonFinite { what: "t" })
    }
}

/// The sign of `x` as -1, 0 or +1 (0 at 0, unlike `signum`).
#[inline(always)]
pub(crate) fn sign0<T: RealField + Copy>(x: T) -> T {
    if x > T::zero() {
        T::one()
    } else if x < T::zero() {
        -T::one()
    } else {
        T::zero()
    }
}

/// `Ok(m)` when every entry is finite: a result can overflow for finite but absurd inputs
/// (rates of 1e154 rad/s square to infinity), and the crate never returns NaN.
#[inline(always)]
pub(crate) fn finite_result<T: RealField + Copy, const R: usize, const C: usize>(
    m: SMatrix<T, R, C>,
) -> Result<SMatrix<T, R, C>, Error> {
    if m.iter().all(|x| x.is_finite()) {
        Ok(m)
    } else {
        Err(Error::NonFinite {
            what: "result (inputs too large)",
        })
    }
}

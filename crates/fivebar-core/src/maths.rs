//! The square root, sine/cosine, atan2 and count conversion of the control path, with a fast route for f32 on
//! hard-float Arm (a Cortex-M4F and its kin), where the generic routes are slow: `libm`'s
//! `sqrtf` is integer code, and its `sinf`/`cosf` reduce and evaluate in f64, which such a
//! chip emulates in software (some 2,000 instructions a call).
//!
//! The choice is made per type after monomorphisation (the scalars are `'static`, so a
//! `TypeId` test folds to a constant): f64 everywhere, and f32 on every other target, take
//! `RealField`'s routes unchanged, so host results are bit for bit those of before.
//!
//! - `sqrt`: the FPU's `vsqrt.f32`, correctly rounded like `sqrtf`, so results are identical.
//! - `atan2`: [`atan2_f32`], the Cephes single-precision atan with octant reduction,
//!   within 2 ulp of π.
//! - encoder counts to f32 by one `vcvt` (the same value as through f64).
//! - `sin_cos`: [`sin_cos_f32`], a Cody-Waite reduction by π/2 and the Cephes single-precision
//!   polynomials: about 40 instructions, within 2 ulp (of 1) of the true values for
//!   |a| ≤ 8192 rad; beyond, an exact reduction modulo f32's 2π first, good to the
//!   argument's own precision. No f64 arithmetic, so none of the soft-float library.

#[cfg(all(target_arch = "arm", target_abi = "eabihf"))]
use core::any::Any;

use nalgebra::RealField;

/// √x; NaN for x < 0, like `RealField::sqrt`.
#[inline(always)]
pub(crate) fn sqrt<T: RealField + Copy>(x: T) -> T {
    #[cfg(all(target_arch = "arm", target_abi = "eabihf"))]
    if let Some(v) = (&x as &dyn Any).downcast_ref::<f32>() {
        return nalgebra::convert::<f32, T>(vsqrt(*v));
    }
    x.sqrt()
}

/// `(sin a, cos a)`.
#[inline(always)]
pub(crate) fn sin_cos<T: RealField + Copy>(a: T) -> (T, T) {
    #[cfg(all(target_arch = "arm", target_abi = "eabihf"))]
    if let Some(v) = (&a as &dyn Any).downcast_ref::<f32>() {
        let (s, c) = sin_cos_f32(*v);
        return (nalgebra::convert(s), nalgebra::convert(c));
    }
    a.sin_cos()
}

/// `atan2(y, x)` in (-π, π].
#[inline(always)]
pub(crate) fn atan2<T: RealField + Copy>(y: T, x: T) -> T {
    #[cfg(all(target_arch = "arm", target_abi = "eabihf"))]
    if let (Some(a), Some(b)) = (
        (&y as &dyn Any).downcast_ref::<f32>(),
        (&x as &dyn Any).downcast_ref::<f32>(),
    ) {
        return nalgebra::convert::<f32, T>(atan2_f32(*a, *b));
    }
    y.atan2(x)
}

/// The count of an encoder in the working precision, as `count as f64` converted: on
/// hard-float Arm in f32 a count that fits an i32 converts in one FPU instruction instead
/// of two software conversions through f64 (the result is the same: an i32 is exact in f64,
/// so both round once).
#[inline(always)]
pub(crate) fn from_count<T: RealField + Copy>(n: i64) -> T {
    #[cfg(all(target_arch = "arm", target_abi = "eabihf"))]
    if core::any::TypeId::of::<T>() == core::any::TypeId::of::<f32>()
        && let Ok(i) = i32::try_from(n)
    {
        return nalgebra::convert::<f32, T>(i as f32);
    }
    nalgebra::convert::<f64, T>(n as f64)
}

/// The FPU's square root, as a two-instruction function: the hard-float ABI passes and
/// returns the value in s0. (Inline `asm!` cannot name VFP registers on stable Rust for
/// these targets, and the assembler needs the `.fpu` directive to accept the instruction;
/// every eabihf target has at least VFPv2.)
#[cfg(all(target_arch = "arm", target_abi = "eabihf"))]
#[unsafe(naked)]
extern "C" fn vsqrt(_x: f32) -> f32 {
    core::arch::naked_asm!(".fpu vfpv2", "vsqrt.f32 s0, s0", "bx lr")
}

/// Beyond this |a| (rad) the three-part reduction constant loses exactness.
const REDUCE_LIMIT: f32 = 8192.0;

/// `(sin a, cos a)` in f32 arithmetic only: `a = k π/2 + r`, |r| ≤ π/4, with π/2 split in
/// three parts whose products with k are exact (Cody-Waite), then the Cephes minimax
/// polynomials for sin and cos on [-π/4, π/4] and the quadrant's signs and swap. Non-finite
/// `a` gives NaN, like the library routines. Compiled on every target (and tested on the
/// host), used on hard-float Arm.
#[cfg_attr(not(all(target_arch = "arm", target_abi = "eabihf")), allow(dead_code))]
pub(crate) fn sin_cos_f32(a: f32) -> (f32, f32) {
    if !a.is_finite() {
        return (f32::NAN, f32::NAN);
    }
    let a = if a.abs() > REDUCE_LIMIT {
        // Exactly a modulo the f32 value of 2π (`%` is fmod, exact, and integer code):
        // that value is 1.7e-7 short of 2π, so the reduced angle is off by a·2.8e-8 rad,
        // under half of a's own ulp: as close as the argument itself is known.
        a % (2.0 * core::f32::consts::PI)
    } else {
        a
    };
    // π/2 = P1 + P2 + P3; P1 and P2 have few enough bits that k·P1 and k·P2 are exact for
    // |k| ≤ 2^13 · 2/π.
    const P1: f32 = 1.570_312_5;
    const P2: f32 = 4.837_513e-4;
    const P3: f32 = 7.549_79e-8;
    let kf = a * core::f32::consts::FRAC_2_PI;
    // Round half away from zero; `as` truncates toward zero (one vcvt).
    let k = (kf + if kf >= 0.0 { 0.5 } else { -0.5 }) as i32;
    let kf = k as f32;
    let r = ((a - kf * P1) - kf * P2) - kf * P3;
    let z = r * r;
    let s = ((-1.951_529_6e-4 * z + 8.332_161e-3) * z - 1.666_665_5e-1) * z * r + r;
    let c = ((2.443_315_7e-5 * z - 1.388_731_6e-3) * z + 4.166_664_6e-2) * z * z - 0.5 * z + 1.0;
    match k & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// `atan2(y, x)` in f32 arithmetic only: the ratio of the smaller to the larger magnitude,
/// reduced below tan(π/8) by the π/4 offset, the Cephes single-precision polynomial for
/// atan, and the octant's reflections. Within 2 ulp of π (5e-7 rad) of the true angle; the
/// C library's values (to an ulp, signs alike) for zeros and infinities, NaN for NaN. Compiled on
/// every target (and tested on the host), used on hard-float Arm.
#[cfg_attr(not(all(target_arch = "arm", target_abi = "eabihf")), allow(dead_code))]
pub(crate) fn atan2_f32(y: f32, x: f32) -> f32 {
    use core::f32::consts::{FRAC_PI_2, FRAC_PI_4, PI};
    if x.is_nan() || y.is_nan() {
        return x + y;
    }
    if x.is_infinite() || y.is_infinite() || (x == 0.0 && y == 0.0) {
        // The C library's conventions for the axes, the zeros and the infinities.
        let left = x.is_sign_negative();
        let a = match (x.is_infinite(), y.is_infinite()) {
            (true, true) => {
                if left {
                    3.0 * FRAC_PI_4
                } else {
                    FRAC_PI_4
                }
            }
            (false, true) => FRAC_PI_2,
            _ => {
                if left {
                    PI
                } else {
                    0.0
                }
            }
        };
        return if y.is_sign_negative() { -a } else { a };
    }
    let (ay, ax) = (y.abs(), x.abs());
    let swap = ay > ax;
    let t = if swap { ax / ay } else { ay / ax };
    // tan(π/8): above it, atan t = π/4 + atan((t - 1) / (t + 1)).
    let (u, base) = if t > 0.414_213_57 {
        ((t - 1.0) / (t + 1.0), FRAC_PI_4)
    } else {
        (t, 0.0)
    };
    let z = u * u;
    let p =
        (((8.053_744_5e-2 * z - 1.387_768_6e-1) * z + 1.997_771_1e-1) * z - 3.333_295e-1) * z * u
            + u;
    let mut a = base + p;
    if swap {
        a = FRAC_PI_2 - a;
    }
    if x < 0.0 {
        a = PI - a;
    }
    if y.is_sign_negative() { -a } else { a }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against f64's sin and cos of the same f32 argument: at most 2 ulp of 1 (2.4e-7)
    /// absolute, on a dense sweep of the reduced range and of angles up to the limit.
    #[test]
    fn sin_cos_f32_is_within_two_ulp() {
        let tol = 2.0 * f32::EPSILON as f64;
        let mut worst = 0.0f64;
        let mut n = 0;
        let mut check = |a: f32| {
            let (s, c) = sin_cos_f32(a);
            let (ws, wc) = (f64::from(a).sin(), f64::from(a).cos());
            let e = (f64::from(s) - ws).abs().max((f64::from(c) - wc).abs());
            assert!(e <= tol, "a = {a}: sin {s} vs {ws}, cos {c} vs {wc}");
            worst = worst.max(e);
            n += 1;
        };
        for i in -200_000..=200_000 {
            check(i as f32 * 1e-5 * core::f32::consts::PI);
        }
        for i in -100_000..=100_000 {
            check(i as f32 * ((REDUCE_LIMIT - 0.2) / 100_000.0) + 0.123);
        }
        for a in [0.0, -0.0, REDUCE_LIMIT, -REDUCE_LIMIT, f32::MIN_POSITIVE] {
            check(a);
        }
        assert!(n > 600_000);
        assert!(worst > 0.0, "the sweep compared something");
        // Beyond the limit: within the argument's own precision (half an ulp of a, whose
        // effect on sin and cos is at most that angle) plus the polynomial's 2 ulp.
        for i in 0..20_000 {
            let a = (REDUCE_LIMIT as f64 * 1.0007f64.powi(i)) as f32;
            for a in [a, -a] {
                let (s, c) = sin_cos_f32(a);
                let (ws, wc) = (f64::from(a).sin(), f64::from(a).cos());
                let tol = 0.5 * f64::from(a.abs()) * f64::from(f32::EPSILON) + 2.5e-7;
                let e = (f64::from(s) - ws).abs().max((f64::from(c) - wc).abs());
                assert!(e <= tol, "a = {a}: {e} > {tol}");
            }
        }
    }

    /// Against f64's atan2 of the same f32 arguments, all around the circle and at several
    /// radii: within 5e-7 rad; and the signed zeros and axes as the library has them.
    #[test]
    fn atan2_f32_is_within_two_ulp_of_pi() {
        let mut worst = 0.0f64;
        for r in [1e-30f32, 1e-3, 1.0, 0.37, 1e4, 3e30] {
            for i in -100_000..=100_000 {
                let ang = i as f64 * 1e-5 * core::f64::consts::PI;
                let (y, x) = ((r as f64 * ang.sin()) as f32, (r as f64 * ang.cos()) as f32);
                let want = f64::from(y).atan2(f64::from(x));
                let e = (f64::from(atan2_f32(y, x)) - want).abs();
                assert!(e <= 5e-7, "atan2({y}, {x}) = {} vs {want}", atan2_f32(y, x));
                worst = worst.max(e);
            }
        }
        assert!(worst > 0.0);
        for (y, x) in [
            (0.0f32, 1.0f32),
            (-0.0, 1.0),
            (0.0, -1.0),
            (-0.0, -1.0),
            (1.0, 0.0),
            (-1.0, 0.0),
            (1.0, -0.0),
            (0.0, 0.0),
            (-0.0, -0.0),
            (f32::INFINITY, 1.0),
            (1.0, f32::NEG_INFINITY),
            (-1.0, f32::INFINITY),
            (f32::INFINITY, f32::INFINITY),
            (f32::NEG_INFINITY, f32::NEG_INFINITY),
            (f32::NEG_INFINITY, 0.0),
        ] {
            let (got, want) = (atan2_f32(y, x), nalgebra::RealField::atan2(y, x));
            assert!(
                (got - want).abs() <= 2.5e-7 && got.is_sign_negative() == want.is_sign_negative(),
                "atan2({y}, {x}) = {got} vs {want}"
            );
        }
        // NaN with either argument, also beside an infinity (whose branch would otherwise
        // give an axis angle).
        for (y, x) in [
            (f32::NAN, 1.0),
            (1.0, f32::NAN),
            (f32::INFINITY, f32::NAN),
            (f32::NAN, f32::NEG_INFINITY),
            (f32::NAN, 0.0),
        ] {
            assert!(atan2_f32(y, x).is_nan(), "atan2({y}, {x})");
        }
    }

    #[test]
    fn sin_cos_f32_of_non_finite_is_nan() {
        for a in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
            let (s, c) = sin_cos_f32(a);
            assert!(s.is_nan() && c.is_nan());
        }
    }

    /// Off Arm, and for f64 everywhere, the generic routes: bit-identical results.
    #[test]
    fn generic_routes_are_unchanged() {
        for i in -1000i64..1000 {
            let a = i as f64 * 0.0137;
            // The trait's routes (what the generic code called before), not std's inherent ones.
            assert_eq!(sin_cos(a), nalgebra::ComplexField::sin_cos(a));
            assert_eq!(atan2(a, 0.7 - a), nalgebra::RealField::atan2(a, 0.7 - a));
            assert_eq!(from_count::<f64>(i * 1_000_003), (i * 1_000_003) as f64);
            let root = nalgebra::ComplexField::sqrt(a.abs());
            assert_eq!(sqrt(a.abs()).to_bits(), root.to_bits());
            #[cfg(not(target_arch = "arm"))]
            {
                let b = a as f32;
                assert_eq!(sin_cos(b), nalgebra::ComplexField::sin_cos(b));
                let (y, x) = (b, 0.7 - b);
                assert_eq!(atan2(y, x), nalgebra::RealField::atan2(y, x));
                assert_eq!(
                    from_count::<f32>(i * 1_000_003),
                    (i * 1_000_003) as f64 as f32
                );
                let root = nalgebra::ComplexField::sqrt(b.abs());
                assert_eq!(sqrt(b.abs()).to_bits(), root.to_bits());
            }
        }
    }
}

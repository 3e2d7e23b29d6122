//! The square root and sine/cosine of the control path, with a fast route for f32 on
//! hard-float Arm (a Cortex-M4F and its kin), where the generic routes are slow: `libm`'s
//! `sqrtf` is integer code, and its `sinf`/`cosf` reduce and evaluate in f64, which such a
//! chip emulates in software (some 2,000 instructions a call).
//!
//! The choice is made per type after monomorphisation (the scalars are `'static`, so a
//! `TypeId` test folds to a constant): f64 everywhere, and f32 on every other target, take
//! `RealField`'s routes unchanged, so host results are bit for bit those of before.
//!
//! - `sqrt`: the FPU's `vsqrt.f32`, correctly rounded like `sqrtf`, so results are identical.
//! - `sin_cos`: [`sin_cos_f32`], a Cody-Waite reduction by π/2 and the Cephes single-precision
//!   polynomials: about 40 instructions, within 2 ulp (of 1) of the true values for
//!   |a| ≤ 8192 rad, and `libm`'s routine beyond (rare: unwrapped angles that large have
//!   lost their fraction to f32 rounding anyway).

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
    if a.is_nan() || a.abs() > REDUCE_LIMIT {
        if !a.is_finite() {
            return (f32::NAN, f32::NAN);
        }
        return libm_sin_cos(a);
    }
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

/// The generic route for f32, for the rare large argument.
fn libm_sin_cos(a: f32) -> (f32, f32) {
    nalgebra::ComplexField::sin_cos(a)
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
            check(i as f32 * (REDUCE_LIMIT / 100_000.0) + 0.123);
        }
        for a in [
            0.0,
            -0.0,
            REDUCE_LIMIT,
            -REDUCE_LIMIT,
            1e5,
            -3e7,
            f32::MIN_POSITIVE,
        ] {
            check(a);
        }
        assert!(n > 600_000);
        assert!(worst > 0.0, "the sweep compared something");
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
        for i in -1000..1000 {
            let a = f64::from(i) * 0.0137;
            // The trait's routes (what the generic code called before), not std's inherent ones.
            assert_eq!(sin_cos(a), nalgebra::ComplexField::sin_cos(a));
            let root = nalgebra::ComplexField::sqrt(a.abs());
            assert_eq!(sqrt(a.abs()).to_bits(), root.to_bits());
            #[cfg(not(target_arch = "arm"))]
            {
                let b = a as f32;
                assert_eq!(sin_cos(b), nalgebra::ComplexField::sin_cos(b));
                let root = nalgebra::ComplexField::sqrt(b.abs());
                assert_eq!(sqrt(b.abs()).to_bits(), root.to_bits());
            }
        }
    }
}

//! An image whose only work is one item per loop, so that its code size is that item's: the
//! features pick the item (`fk`, `id`, `ct`: the computed-torque step, `tick`: the whole
//! tick) and the precision (`f64`; f32 otherwise); with no item it is the baseline to
//! subtract. The item's size is the image's `.text + .rodata` less the baseline's.
#![no_std]
#![no_main]

#[allow(dead_code)]
#[path = "../common.rs"]
mod common;
#[allow(dead_code)]
#[path = "../eval.rs"]
mod eval;

use core::hint::black_box;

use cortex_m_rt::entry;

/// The image's scalar: f32 for the M4F's single-precision FPU.
#[cfg(not(feature = "f64"))]
#[allow(dead_code)]
type Real = f32;
#[cfg(feature = "f64")]
#[allow(dead_code)]
type Real = f64;

#[entry]
fn main() -> ! {
    // Built at start-up and made opaque, as a rig loaded from flash would be: the item
    // cannot be specialised to the default rig's numbers.
    #[cfg(feature = "fk")]
    let rig = black_box(eval::rig::<Real>());
    // A configuration from opaque numbers rather than from FK, so that FK is not counted.
    #[cfg(feature = "id")]
    let (rig, q) = {
        use fivebar_core::nalgebra::Vector2;
        let v: [Real; 14] = black_box([0.0; 14]);
        let q = fivebar_core::Configuration {
            theta_a: Vector2::new(v[0], v[1]),
            p: Vector2::new(v[2], v[3]),
            b: Vector2::new(v[4], v[5]),
            d: Vector2::new(v[6], v[7]),
            e: [
                Vector2::new(v[8], v[9]),
                Vector2::new(v[10], v[11]),
                Vector2::new(v[12], v[13]),
                Vector2::new(v[1], v[0]),
            ],
        };
        (black_box(eval::rig::<Real>()), Some(q))
    };
    #[cfg(feature = "ct")]
    let mut law = black_box(eval::ct::<Real>());
    #[cfg(feature = "tick")]
    let mut tick = black_box(eval::tick::<Real>());
    let mut k = 0u64;
    loop {
        // Stand-ins for the encoders and the trajectory generator.
        let x: [Real; 6] = black_box([1.9, 1.2, 0.0, 0.0, 0.0, 0.0]);
        #[cfg(feature = "fk")]
        black_box(rig.forward_kinematics(
            fivebar_core::nalgebra::Vector2::new(x[0], x[1]),
            eval::ASSEMBLY,
        ))
        .ok();
        #[cfg(feature = "id")]
        if let Some(q) = &q {
            let w = fivebar_core::nalgebra::Vector2::new(x[2], x[3]);
            let a = fivebar_core::nalgebra::Vector2::new(x[4], x[5]);
            black_box(rig.inverse_dynamics(q, w, a)).ok();
        }
        #[cfg(feature = "ct")]
        if let Some(law) = law.as_mut() {
            use fivebar_core::nalgebra::Vector2;
            let m = fivebar_core::JointState {
                theta: Vector2::new(x[0], x[1]),
                omega: Vector2::new(x[2], x[3]),
            };
            let d = fivebar_core::JointPoint {
                theta: Vector2::new(x[0], x[1]),
                omega: Vector2::new(x[2], x[3]),
                alpha: Vector2::new(x[4], x[5]),
            };
            black_box(fivebar_core::Controller::step(law, &m, &d)).ok();
        }
        #[cfg(feature = "tick")]
        if let Some(t) = tick.as_mut() {
            black_box(t.step(k, black_box([17_000, 9_000])));
        }
        black_box(&x);
        k = black_box(k.wrapping_add(1));
    }
}

//! A bare-metal image whose only work is one computed-torque step per loop, in f32 (in f64
//! with the feature `f64`), so that its code size is the control step's: the law, forward
//! kinematics, W and the dynamics, and the float routines they pull in. It links with
//! rust-lld and needs no runtime and no linker script.
#![no_std]
#![no_main]

use core::hint::black_box;
use core::panic::PanicInfo;

use fivebar_core::nalgebra::Vector2;
use fivebar_core::{
    Assembly, ComputedTorque, ControlOutput, Controller, Error, FiveBar, JointPoint, JointState,
};

/// The firmware's scalar: f32 for the M4F's single-precision FPU.
#[cfg(not(feature = "f64"))]
type Real = f32;
#[cfg(feature = "f64")]
type Real = f64;

/// One control step: measured angles and rates and the desired point in, saturated torques
/// out. Kept out of line so that its own size can be read off the symbol table.
#[unsafe(no_mangle)]
#[inline(never)]
pub fn fivebar_ct_step(
    controller: &mut ComputedTorque<Real>,
    measured: &JointState<Real>,
    desired: &JointPoint<Real>,
) -> Result<ControlOutput<Real>, Error> {
    controller.step(measured, desired)
}

#[unsafe(no_mangle)]
pub extern "C" fn _start() -> ! {
    let Ok(controller) =
        ComputedTorque::new(FiveBar::default_rig(), Assembly::Negative, 50.0, 1.0, 1.0)
    else {
        halt()
    };
    // Opaque to the optimiser, as a rig loaded at start-up would be: the step cannot be
    // specialised to the default rig's numbers.
    let mut controller = black_box(controller);
    loop {
        // Stand-ins for the encoders and the trajectory generator.
        let measured = black_box(JointState {
            theta: Vector2::new(1.9, 1.2),
            omega: Vector2::zeros(),
        });
        let desired = black_box(JointPoint {
            theta: Vector2::new(1.9, 1.2),
            omega: Vector2::zeros(),
            alpha: Vector2::zeros(),
        });
        // The output stands in for the PWM registers.
        #[cfg(not(feature = "baseline"))]
        let _ = black_box(fivebar_ct_step(&mut controller, &measured, &desired));
        #[cfg(feature = "baseline")]
        black_box((&mut controller, &measured, &desired));
    }
}

#[panic_handler]
fn panic(_: &PanicInfo) -> ! {
    halt()
}

fn halt() -> ! {
    loop {
        core::hint::spin_loop();
    }
}

//! Control: every law's constructors and steps (Pd, ComputedTorque, ComputedTorqueIntegral,
//! AdaptiveComputedTorque, Impedance in both its traits), a Supervisor around a law (called
//! only), and a whole Tick, on fuzzed rigs, gains, limits and states. A step that returns
//! Ok must give finite torques within the limit.
#![no_main]

use fivebar_core::nalgebra::{Matrix2, RealField, Vector2};
use fivebar_core::{
    AdaptiveComputedTorque, Circle, Compensation, ComputedTorque, ComputedTorqueIntegral,
    Controller, Encoder, FiveBar, Impedance, JointTrajectory, Pd, Rates, Supervisor,
    SupervisorConfig, TaskController, Tick, TrackingObserver, WorkingMode,
};
use fivebar_fuzz::{Finite, Input, both_precisions, check_control};
use libfuzzer_sys::fuzz_target;

/// The default rig's motor angles with P at (0, 0.25), elbows outward.
const HOME: [f64; 2] = [1.2093, 1.9323];

fn drive<T: RealField + Copy, C: Controller<T>>(
    inp: &mut Input,
    law: &mut C,
    limit: Vector2<T>,
    what: &str,
) {
    for _ in 0..16 {
        if !inp.more() {
            break;
        }
        if inp.byte() % 16 == 0 {
            law.reset();
        }
        let m = inp.joint_state::<T>(HOME);
        let d = inp.joint_point::<T>(HOME);
        let out = law.step(&m, &d);
        check_control(what, &out, &limit);
    }
}

fn limits<T: RealField + Copy>(inp: &mut Input) -> Vector2<T> {
    if inp.bool() {
        Vector2::repeat(inp.real(1.0, 0.9))
    } else {
        inp.vec2([1.0, 1.0], 0.9)
    }
}

fn run<T: RealField + Copy>(inp: &mut Input) {
    let kind = inp.byte() % 8;
    let Ok(rig) = FiveBar::<T>::new(inp.params()) else {
        return;
    };
    let asm = inp.assembly();
    match kind {
        0 => {
            let limit = limits::<T>(inp);
            let pd = if inp.bool() {
                Pd::new(
                    inp.real(900.0, 0.9),
                    inp.real(3.5, 0.9),
                    limit.x,
                    inp.real(0.0025, 0.9),
                )
            } else {
                Pd::with_gains(
                    inp.vec2([900.0, 900.0], 0.9),
                    inp.vec2([3.5, 3.5], 0.9),
                    inp.vec2([50.0, 50.0], 1.0),
                    limit,
                    inp.real(0.0025, 0.9),
                )
            };
            if let Ok(mut pd) = pd {
                let lim = pd.limit;
                drive(inp, &mut pd, lim, "Pd");
            }
        }
        1 => {
            let limit = limits::<T>(inp);
            let ct = if inp.bool() {
                ComputedTorque::new(rig, asm, inp.real(50.0, 0.9), inp.real(1.0, 0.9), limit.x)
            } else {
                ComputedTorque::with_gains(
                    rig,
                    asm,
                    inp.vec2([2500.0, 2500.0], 0.9),
                    inp.vec2([100.0, 100.0], 0.9),
                    limit,
                )
            };
            if let Ok(mut ct) = ct {
                if inp.byte() % 4 == 0 {
                    ct.guard = inp.real(0.02, 0.9);
                }
                let lim = ct.limit;
                drive(inp, &mut ct, lim, "ComputedTorque");
            }
        }
        2 => {
            let limit = limits::<T>(inp);
            let dt = inp.real(0.0025, 0.9);
            let cti = if inp.bool() {
                ComputedTorqueIntegral::new(rig, asm, inp.real(50.0, 0.9), limit.x, dt)
            } else {
                ComputedTorqueIntegral::with_gains(
                    rig,
                    asm,
                    inp.vec2([7500.0, 7500.0], 0.9),
                    inp.vec2([150.0, 150.0], 0.9),
                    inp.vec2([125000.0, 125000.0], 0.9),
                    limit,
                    dt,
                )
            };
            if let Ok(mut cti) = cti {
                let lim = cti.ct.limit;
                drive(inp, &mut cti, lim, "ComputedTorqueIntegral");
                assert!(
                    cti.integral_term().finite(),
                    "integral term {:?}",
                    cti.integral_term()
                );
            }
        }
        3 => {
            let limit = limits::<T>(inp);
            let dt = inp.real(0.0025, 0.9);
            let act = if inp.bool() {
                AdaptiveComputedTorque::new(
                    rig,
                    asm,
                    inp.real(2500.0, 0.9),
                    inp.real(100.0, 0.9),
                    limit.x,
                    dt,
                )
            } else {
                AdaptiveComputedTorque::with_gains(
                    rig,
                    asm,
                    inp.vec2([2500.0, 2500.0], 0.9),
                    inp.vec2([100.0, 100.0], 0.9),
                    limit,
                    dt,
                    inp.bool(),
                )
            };
            if let Ok(mut act) = act {
                assert!(
                    act.prior_parameters().finite() && act.lambda().finite(),
                    "adaptive law: prior {:?}, lambda {:?}, kp {:?}, kd {:?}, rig {:?}",
                    act.prior_parameters(),
                    act.lambda(),
                    act.ct.kp,
                    act.ct.kd,
                    act.ct.model.params()
                );
                let lim = act.ct.limit;
                drive(inp, &mut act, lim, "AdaptiveComputedTorque");
                let b = act.base_parameters();
                assert!(b.finite(), "adaptive estimate {b:?}");
            }
        }
        4 => {
            let limit = limits::<T>(inp);
            let imp = if inp.bool() {
                Impedance::new(
                    rig,
                    asm,
                    inp.vec2([1000.0, 1000.0], 0.9),
                    inp.vec2([10.0, 10.0], 0.9),
                    limit,
                )
            } else {
                let k = Matrix2::new(
                    inp.real(1000.0, 0.9),
                    inp.real(0.0, 300.0),
                    inp.real(0.0, 300.0),
                    inp.real(1000.0, 0.9),
                );
                let d = Matrix2::new(
                    inp.real(10.0, 0.9),
                    inp.real(0.0, 3.0),
                    inp.real(0.0, 3.0),
                    inp.real(10.0, 0.9),
                );
                Impedance::with_matrices(rig, asm, k, d, limit)
            };
            let Ok(imp) = imp else { return };
            let comp = match inp.byte() % 3 {
                0 => Compensation::None,
                1 => Compensation::GravityFriction,
                _ => Compensation::Dynamics,
            };
            let mut imp = imp.with_compensation(comp);
            if inp.bool() {
                if let Ok(i) = imp.with_guard(inp.real(0.02, 0.9)) {
                    imp = i;
                }
            }
            if inp.byte() % 4 == 0 {
                let k = Matrix2::from_diagonal(&inp.vec2([500.0, 500.0], 0.9));
                let _ = imp.set_stiffness(k);
                let _ = imp.set_damping(Matrix2::from_diagonal(&inp.vec2([5.0, 5.0], 0.9)));
            }
            let lim = *imp.limit();
            for _ in 0..16 {
                if !inp.more() {
                    break;
                }
                let m = inp.joint_state::<T>(HOME);
                if inp.bool() {
                    let x = inp.task_point::<T>();
                    let f = inp.vec2([0.0, 0.0], 10.0);
                    check_control(
                        "Impedance (task)",
                        &TaskController::step(&mut imp, &m, &x, f),
                        &lim,
                    );
                } else {
                    let d = inp.joint_point::<T>(HOME);
                    check_control(
                        "Impedance (joint)",
                        &Controller::step(&mut imp, &m, &d),
                        &lim,
                    );
                }
            }
        }
        5 => {
            let limit: T = inp.real(1.0, 0.9);
            let dt: T = inp.real(0.0025, 0.9);
            let cfg = SupervisorConfig::new(dt, limit);
            if inp.bool() {
                let Ok(pd) = Pd::new(inp.real(900.0, 0.9), inp.real(3.5, 0.9), limit, dt) else {
                    return;
                };
                if let Ok(mut s) = Supervisor::new(pd, cfg) {
                    drive(inp, &mut s, cfg.limit, "Supervisor<Pd>");
                    let _ = s.status();
                }
            } else {
                let Ok(ct) = ComputedTorque::new(rig, asm, inp.real(50.0, 0.9), T::one(), limit)
                else {
                    return;
                };
                if let Ok(mut s) = Supervisor::new(ct, cfg) {
                    drive(inp, &mut s, cfg.limit, "Supervisor<ComputedTorque>");
                }
            }
        }
        _ => tick(inp, rig),
    }
}

fn tick<T: RealField + Copy>(inp: &mut Input, rig: FiveBar<T>) {
    // A short path: the up-front check walks it every 0.02 s.
    let duration: T = inp.real(2.0, 0.5);
    if !(duration <= fivebar_core::nalgebra::convert(20.0)) {
        return;
    }
    let Ok(path) = JointTrajectory::new(
        rig,
        Circle::paper(duration),
        WorkingMode::OUTWARD,
        inp.real(0.05, 0.9),
        fivebar_core::nalgebra::convert(0.02),
    ) else {
        return;
    };
    let encoder = Encoder::new(inp.u32() % 100_000 + 1).unwrap_or_default();
    let dt: T = inp.real(0.0025, 0.9);
    let rates = if inp.bool() {
        match TrackingObserver::new(dt, inp.real(100.0, 0.9)) {
            Ok(o) => Rates::Observer(o),
            Err(_) => Rates::Difference,
        }
    } else {
        Rates::Difference
    };
    let lead: T = inp.real(0.5, 1.0);
    let limit: T = inp.real(1.0, 0.9);
    let Ok(ct) = ComputedTorque::new(rig, path.assembly(), inp.real(50.0, 0.9), T::one(), limit)
    else {
        return;
    };
    let Ok(mut tick) = Tick::new(encoder, rates, path, ct, dt, lead) else {
        return;
    };
    let lim = Vector2::repeat(limit);
    let mut k: u64 = 0;
    for _ in 0..24 {
        if !inp.more() {
            break;
        }
        k = match inp.byte() % 8 {
            0 => inp.i64() as u64,
            1 => 0,
            _ => k.wrapping_add(1),
        };
        let out = match inp.byte() % 3 {
            0 => {
                let home = HOME.map(|h| encoder.counts(h).unwrap_or(0));
                let counts = [
                    home[0].wrapping_add(inp.i64() >> (inp.byte() % 64)),
                    home[1].wrapping_add(inp.i64() >> (inp.byte() % 64)),
                ];
                tick.step(k, counts)
            }
            1 => tick.step_angles(k, inp.vec2(HOME, 0.2), None),
            _ => {
                let w = inp.rates();
                tick.step_angles(k, inp.vec2(HOME, 0.2), Some(w))
            }
        };
        assert!(out.torque.finite() && out.demanded.finite(), "tick {out:?}");
        assert!(
            out.measured.finite() && out.desired.finite(),
            "tick {out:?}"
        );
        for i in 0..2 {
            assert!(
                out.torque[i].abs() <= lim[i],
                "tick torque past the limit {out:?}"
            );
        }
        if inp.byte() % 32 == 0 {
            tick.reset();
        }
    }
}

fuzz_target!(|data: &[u8]| {
    both_precisions!(data, run);
});

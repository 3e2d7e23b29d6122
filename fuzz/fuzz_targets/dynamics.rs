//! Dynamics: serial-arm terms, friction, inverse and forward dynamics, the reduced model,
//! the regressor and base-set functions, `from_base_parameters` and the force estimate, on
//! fuzzed rigs (gravity, friction, payload) and configurations.
#![no_main]

use fivebar_core::nalgebra::{RealField, Vector4};
use fivebar_core::{BaseSet, BaseVector, FiveBar};
use fivebar_fuzz::{Finite, Input, both_precisions, ok};
use libfuzzer_sys::fuzz_target;

fn run<T: RealField + Copy>(inp: &mut Input) {
    let Ok(rig) = FiveBar::<T>::new(inp.params()) else {
        return;
    };
    let _ = rig.parameters();
    for _ in 0..6 {
        if !inp.more() {
            break;
        }
        let q = if inp.bool() {
            rig.forward_kinematics(inp.theta_a(), inp.assembly())
        } else {
            rig.ik_configuration(inp.point(), inp.mode())
        };
        let Ok(q) = q else { continue };
        let q = if inp.byte() % 8 == 0 {
            inp.tamper(q)
        } else {
            q
        };
        let w = inp.rates::<T>();
        let a = inp.vec2::<T>([0.0, 0.0], 50.0);
        let tau = inp.vec2::<T>([0.0, 0.0], 1.0);
        let dtheta = Vector4::new(w.x, w.y, inp.real(0.0, 5.0), inp.real(0.0, 5.0));
        if let Ok(s) = rig.serial_dynamics(&q, dtheta) {
            assert!(s.m0.finite() && s.v0.finite() && s.g0.finite(), "{s:?}");
        }
        let _ = rig.friction(&w);
        let id = ok("inverse_dynamics", rig.inverse_dynamics(&q, w, a));
        if let Ok(m) = rig.reduced_model(&q, w) {
            assert!(m.ma.finite() && m.ha.finite(), "reduced_model: {m:?}");
        }
        ok("forward_dynamics", rig.forward_dynamics(&q, w, tau));
        if let Some(id) = id {
            ok("forward_dynamics(id)", rig.forward_dynamics(&q, w, id));
        }
        ok("regressor", rig.regressor(&q, w, a));
        ok("estimate_force", rig.estimate_force(&q, w, a, tau));
        for (g, f) in [(false, false), (true, false), (false, true), (true, true)] {
            let set = BaseSet::new(g, f);
            let _ = (
                set.k(),
                set.names(),
                set.index("ZZ4R"),
                set.gravity(),
                set.friction(),
            );
            let own = rig.base_set(f);
            assert_eq!(own.friction(), f);
            ok("base_regressor", rig.base_regressor(set, &q, w, a));
            let base = rig.base_parameters(set);
            let mut fuzzed: BaseVector<T> = base;
            for i in 0..set.k() {
                if inp.byte() % 4 == 0 {
                    let x: f64 = fivebar_core::nalgebra::try_convert(base[i]).unwrap_or(0.0);
                    fuzzed[i] = inp.real(x, 1.0);
                }
            }
            for b in [base, fuzzed] {
                if let Ok(r) = FiveBar::from_base_parameters(&rig, set, &b) {
                    assert!(
                        r.params().finite(),
                        "from_base_parameters: {:?}",
                        r.params()
                    );
                    // What it returns is a valid rig: it passes the constructor's checks.
                    if let Err(e) = FiveBar::new(*r.params()) {
                        panic!("from_base_parameters returned an invalid rig ({e}): {r:?}");
                    }
                }
            }
        }
    }
}

fuzz_target!(|data: &[u8]| {
    both_precisions!(data, run);
});

//! Parameters and kinematics: `Params` validation and constructors, forward and inverse
//! kinematics in every mode, J, J⁻¹, G, W, the bias terms, the task-to-joint conversion and
//! the singularity measures, on fuzzed rigs and (sometimes hand-built) configurations.
#![no_main]

use fivebar_core::nalgebra::RealField;
use fivebar_core::{Configuration, FiveBar, Params, Sign, WorkingMode};
use fivebar_fuzz::{Input, both_precisions, ok, ok_ctx};
use libfuzzer_sys::fuzz_target;

fn derived<T: RealField + Copy>(inp: &mut Input, rig: &FiveBar<T>, q: &Configuration<T>) {
    let s = q.singularity();
    let (_, m) = s.min();
    let _ = (s.type1(), q.assembly(), q.working_mode());
    let _ = (q.theta_p(), q.theta(), q.sin2(), q.sin4(), q.sin24(), m);
    let w = inp.rates::<T>();
    ok("jacobian", rig.jacobian(q));
    ok("inverse_jacobian", rig.inverse_jacobian(q));
    ok("passive_jacobian", rig.passive_jacobian(q));
    ok("w_matrix", rig.w_matrix(q));
    ok("w_bias", rig.w_bias(q, w));
    ok("joint_velocities", rig.joint_velocities(q, w));
    ok("jacobian_bias", rig.jacobian_bias(q, w));
}

fn run<T: RealField + Copy>(inp: &mut Input) {
    let params: Params<T> = if inp.byte() % 4 == 0 {
        let l = [0.2, 0.25, 0.2, 0.25].map(|x| inp.real::<T>(x, 0.5));
        let m = [0.3, 0.2, 0.3, 0.2].map(|x| inp.real::<T>(x, 0.9));
        Params::with_bars(l, inp.real(0.15, 0.9), m)
    } else {
        inp.params()
    };
    let Ok(rig) = FiveBar::new(params).map_err(|e| e.to_string()) else {
        return;
    };
    let rig = match rig.with_margin(inp.real(1e-6, 0.9)) {
        Ok(r) => r,
        Err(e) => {
            let _ = e.to_string();
            rig
        }
    };
    let _ = (rig.a(), rig.c(), rig.margin(), rig.params());
    for _ in 0..8 {
        if !inp.more() {
            break;
        }
        match inp.byte() % 4 {
            0 => {
                let theta = inp.theta_a::<T>();
                let asm = inp.assembly();
                let ctx = || (theta, asm, *rig.params());
                if let Some(q) = ok_ctx(
                    "forward_kinematics",
                    ctx,
                    rig.forward_kinematics(theta, asm),
                ) {
                    let s = q.singularity();
                    let one = T::one() + T::default_epsilon() * nalgebra_c(16.0);
                    // The measures are |sin| of link directions computed as (P - B) / l2:
                    // on rigs whose lengths differ by orders of magnitude the rounding of
                    // P is large against the short link, so the bound is asserted on
                    // rigs of comparable lengths only.
                    let pr = rig.params();
                    let ls = [pr.l1, pr.l2, pr.l3, pr.l4];
                    let (lo, hi) = ls
                        .iter()
                        .fold((ls[0], ls[0]), |(a, b), &l| (a.min(l), b.max(l)));
                    // (and of a scale, 1e-6 to 1e6, whose h² = l⁴ terms neither overflow nor underflow in f32).
                    let comparable = hi <= lo * nalgebra_c(100.0)
                        && pr.d <= hi * nalgebra_c(100.0)
                        && lo >= nalgebra_c(1e-6)
                        && hi <= nalgebra_c(1e6);
                    assert!(
                        !comparable
                            || (s.type1_right <= one && s.type1_left <= one && s.type2 <= one),
                        "measures past 1: {s:?}; inputs {:?}",
                        ctx()
                    );
                    let q = if inp.byte() % 8 == 0 {
                        inp.tamper(q)
                    } else {
                        q
                    };
                    derived(inp, &rig, &q);
                }
            }
            1 => {
                let p = inp.point::<T>();
                for mode in WorkingMode::ALL {
                    let ctx = || (p, mode, *rig.params());
                    ok_ctx("inverse_kinematics", ctx, rig.inverse_kinematics(p, mode));
                    if let Some(q) = ok_ctx("ik_configuration", ctx, rig.ik_configuration(p, mode))
                    {
                        derived(inp, &rig, &q);
                    }
                }
            }
            2 => {
                let x = inp.task_point::<T>();
                let mode = inp.mode();
                if let Some((j, q)) = rig.joint_point(&x, mode).ok() {
                    assert!(fivebar_fuzz::Finite::finite(&j), "joint_point: {j:?}");
                    assert!(fivebar_fuzz::Finite::finite(&q), "joint_point: {q:?}");
                }
            }
            _ => {
                let s = Sign::from_i8(inp.byte() as i8);
                if let Some(s) = s {
                    assert_eq!(Sign::from_i8(s.as_i8()), Some(s));
                }
                let _ = inp.mode().paper_mode();
                let _ = Sign::of(inp.real::<T>(0.0, 1.0)).value::<T>();
            }
        }
    }
}

fn nalgebra_c<T: RealField + Copy>(x: f64) -> T {
    fivebar_core::nalgebra::convert::<f64, T>(x)
}

fuzz_target!(|data: &[u8]| {
    both_precisions!(data, run);
});

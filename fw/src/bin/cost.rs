//! Instructions per item on the chip, to be run under `qemu-system-arm -icount shift=0`:
//! FK, ID, one computed-torque step, one whole tick and one path sample, in f32 and f64, each averaged over
//! the conformance table's inputs of its kind (the tick over its stretch of the circle).
//! Prints `COST <item> <precision> <instructions per call> <calls>`, after a calibration
//! line: the harness's own cost (an empty call) is subtracted, and a block of 1000 `nop`s
//! checks the scale of 40 instructions a SysTick count.
#![no_std]
#![no_main]

#[path = "../common.rs"]
mod common;
#[allow(dead_code)]
#[path = "../eval.rs"]
mod eval;

use core::hint::black_box;

use common::Counter;
use cortex_m_rt::entry;
use cortex_m_semihosting::hprintln;
use eval::{ASSEMBLY, Kind, MAX_OUT};
use fivebar_core::nalgebra::{RealField, Vector2};
use fivebar_core::{Configuration, Controller, FiveBar, JointPoint, JointState};

/// One row of the table (only the inputs are used here).
#[allow(dead_code)]
pub struct Case {
    kind: Kind,
    x: [f64; 10],
    f64: [f64; MAX_OUT],
    f32: [f32; MAX_OUT],
    tol32: f64,
}

include!("../cases.rs");

/// Repetitions of each measured loop: enough that the 40-instruction resolution is small
/// against the total.
const REPS: usize = 8;

fn inputs(kind: Kind) -> impl Iterator<Item = &'static [f64; 10]> {
    CASES.iter().filter(move |c| c.kind == kind).map(|c| &c.x)
}

fn v2<T: RealField + Copy>(a: f64, b: f64) -> Vector2<T> {
    Vector2::new(eval::r(a), eval::r(b))
}

#[inline(never)]
fn fk<T: RealField + Copy>(rig: &FiveBar<T>, th: Vector2<T>) -> Option<Configuration<T>> {
    rig.forward_kinematics(th, ASSEMBLY).ok()
}

#[inline(never)]
fn id<T: RealField + Copy>(
    rig: &FiveBar<T>,
    q: &Configuration<T>,
    w: Vector2<T>,
    a: Vector2<T>,
) -> Option<Vector2<T>> {
    rig.inverse_dynamics(q, w, a).ok()
}

/// A configuration, rates and accelerations for ID.
type IdInput<T> = (Configuration<T>, Vector2<T>, Vector2<T>);

#[inline(never)]
fn empty<T: Copy>(x: T) -> T {
    x
}

/// (instructions per call, calls) of each item in precision T, harness cost subtracted.
fn costs<T: RealField + Copy>(c: &mut Counter) -> [(u64, u64); 5] {
    let rig = black_box(eval::rig::<T>());
    let n_of = |k| inputs(k).count() as u64 * REPS as u64;

    let per = |total: u64, harness: u64, calls: u64| total.saturating_sub(harness) / calls.max(1);

    // FK over the FK inputs.
    let ths: [Vector2<T>; 64] = core::array::from_fn(|i| {
        inputs(Kind::Fk)
            .nth(i)
            .map_or(Vector2::zeros(), |x| v2(x[0], x[1]))
    });
    let nfk = inputs(Kind::Fk).count().min(64);
    let harness = c.measure(|| {
        for _ in 0..REPS {
            for th in ths.iter().take(nfk) {
                black_box(empty(black_box(*th)));
            }
        }
    });
    let total = c.measure(|| {
        for _ in 0..REPS {
            for th in ths.iter().take(nfk) {
                black_box(fk(&rig, black_box(*th)));
            }
        }
    });
    let fk_cost = (per(total, harness, n_of(Kind::Fk)), n_of(Kind::Fk));

    // ID at configurations solved beforehand.
    let mut id_cost = (0, 0);
    let mut qs: [Option<IdInput<T>>; 64] = [None; 64];
    for (slot, x) in qs.iter_mut().zip(inputs(Kind::Id)) {
        *slot = fk(&rig, v2(x[0], x[1])).map(|q| (q, v2(x[2], x[3]), v2(x[4], x[5])));
    }
    let harness = c.measure(|| {
        for _ in 0..REPS {
            for (q, w, a) in qs.iter().flatten() {
                black_box(empty(black_box((q, *w, *a))));
            }
        }
    });
    let total = c.measure(|| {
        for _ in 0..REPS {
            for (q, w, a) in qs.iter().flatten() {
                black_box(id(&rig, black_box(q), black_box(*w), black_box(*a)));
            }
        }
    });
    let calls = qs.iter().flatten().count() as u64 * REPS as u64;
    if calls > 0 {
        id_cost = (per(total, harness, calls), calls);
    }

    // The computed-torque step.
    let mut ct_cost = (0, 0);
    if let Some(law) = eval::ct::<T>() {
        let mut law = black_box(law);
        let pts: [(JointState<T>, JointPoint<T>); 64] = core::array::from_fn(|i| {
            let x = inputs(Kind::Ct).nth(i).copied().unwrap_or([0.0; 10]);
            (
                JointState {
                    theta: v2(x[0], x[1]),
                    omega: v2(x[2], x[3]),
                },
                JointPoint {
                    theta: v2(x[4], x[5]),
                    omega: v2(x[6], x[7]),
                    alpha: v2(x[8], x[9]),
                },
            )
        });
        let n = inputs(Kind::Ct).count().min(64);
        let harness = c.measure(|| {
            for _ in 0..REPS {
                for (m, d) in pts.iter().take(n) {
                    black_box(empty(black_box((m, d))));
                }
            }
        });
        let total = c.measure(|| {
            for _ in 0..REPS {
                for (m, d) in pts.iter().take(n) {
                    black_box(law.step(black_box(m), black_box(d)).ok());
                }
            }
        });
        ct_cost = (per(total, harness, n_of(Kind::Ct)), n_of(Kind::Ct));
    }

    // The whole tick over the circle's stretch, from k = 0 each repetition.
    let mut tick_cost = (0, 0);
    if let Some(fresh) = eval::tick::<T>() {
        let ticks: [(u64, [i64; 2]); 256] = core::array::from_fn(|i| {
            let x = inputs(Kind::Tick).nth(i).copied().unwrap_or([0.0; 10]);
            (x[0] as u64, [x[1] as i64, x[2] as i64])
        });
        let n = inputs(Kind::Tick).count().min(256);
        let mut total = 0;
        let mut harness = 0;
        for _ in 0..REPS {
            let mut t = black_box(fresh);
            harness += c.measure(|| {
                for (k, counts) in ticks.iter().take(n) {
                    black_box(empty(black_box((*k, *counts))));
                }
            });
            total += c.measure(|| {
                for (k, counts) in ticks.iter().take(n) {
                    black_box(t.step(black_box(*k), black_box(*counts)));
                }
            });
        }
        let calls = (n * REPS) as u64;
        tick_cost = (per(total, harness, calls), calls);
    }
    // One sample of the path (IK of both chains and the joint rates and accelerations),
    // which a tick takes twice.
    let mut path_cost = (0, 0);
    if let Some(path) = eval::path::<T>() {
        let path = black_box(path);
        let ts: [T; 240] = core::array::from_fn(|i| eval::r(i as f64 * eval::DT));
        let harness = c.measure(|| {
            for t in ts.iter() {
                black_box(empty(black_box(*t)));
            }
        });
        let total = c.measure(|| {
            for t in ts.iter() {
                black_box(fivebar_core::JointPath::sample(&path, black_box(*t)).ok());
            }
        });
        path_cost = (per(total, harness, 240), 240);
    }
    [fk_cost, id_cost, ct_cost, tick_cost, path_cost]
}

#[entry]
fn main() -> ! {
    let Some(p) = cortex_m::Peripherals::take() else {
        common::exit(false)
    };
    let mut c = Counter::start(p.SYST);
    // Scale check: 1000 nops, less the empty measurement.
    let zero = c.measure(|| {});
    let nops = c.measure(|| unsafe {
        core::arch::asm!(".rept 1000", "nop", ".endr", options(nomem, nostack));
    });
    hprintln!("CAL nop1000 {} empty {}", nops.saturating_sub(zero), zero);
    let mut ok = true;
    for (prec, rows) in [("f32", costs::<f32>(&mut c)), ("f64", costs::<f64>(&mut c))] {
        for (item, (insns, calls)) in ["FK", "ID", "CT", "tick", "path"].iter().zip(rows) {
            hprintln!("COST {} {} {} {}", item, prec, insns, calls);
            ok &= calls > 0 && insns > 0;
        }
    }
    common::exit(ok)
}

//! Closed-chain inverse and forward dynamics: the W route of the core against the
//! Lagrange-multiplier baseline, on the same configurations and motions.

use criterion::Criterion;
use fivebar::multiplier;
use fivebar_core::FiveBar;

use crate::inputs::{samples, walk};

pub fn bench(c: &mut Criterion) {
    let rig = FiveBar::<f64>::default_rig();
    let set = samples();
    let mut g = c.benchmark_group("dynamics");
    g.bench_function("inverse_w", |b| {
        walk(b, &set, |s| rig.inverse_dynamics(&s.q, s.omega, s.alpha))
    });
    g.bench_function("inverse_multiplier", |b| {
        walk(b, &set, |s| {
            multiplier::inverse_dynamics(&rig, &s.q, s.omega, s.alpha)
        })
    });
    g.bench_function("forward_w", |b| {
        walk(b, &set, |s| rig.forward_dynamics(&s.q, s.omega, s.tau))
    });
    g.bench_function("forward_multiplier", |b| {
        walk(b, &set, |s| {
            multiplier::forward_dynamics(&rig, &s.q, s.omega, s.tau)
        })
    });
    g.finish();
}

//! Forward and inverse kinematics, the Jacobian, W with its bias term, and the desired
//! point of the paper's circle.

use criterion::Criterion;
use fivebar_core::{
    Assembly, Circle, FiveBar, JointTrajectory, PATH_MARGIN, PATH_STEP, WorkingMode,
};

use crate::inputs::{Rng, SET, samples, walk};

pub fn bench(c: &mut Criterion) {
    let rig = FiveBar::<f64>::default_rig();
    let set = samples();
    let mut g = c.benchmark_group("kinematics");
    g.bench_function("fk", |b| {
        walk(b, &set, |s| {
            rig.forward_kinematics(s.q.theta_a, Assembly::Negative)
        })
    });
    g.bench_function("ik", |b| {
        walk(b, &set, |s| {
            rig.inverse_kinematics(s.p, WorkingMode::OUTWARD)
        })
    });
    g.bench_function("jacobian", |b| walk(b, &set, |s| rig.jacobian(&s.q)));
    g.bench_function("w_and_bias", |b| {
        walk(b, &set, |s| (rig.w_matrix(&s.q), rig.w_bias(&s.q, s.omega)))
    });
    g.finish();

    // Times spread over a run of the paper's circle, ramps included.
    let circle = Circle::paper(3.0);
    let path = JointTrajectory::new(rig, circle, WorkingMode::OUTWARD, PATH_MARGIN, PATH_STEP)
        .expect("the paper's circle fits the default rig");
    let mut rng = Rng(0x0C1C_1E00);
    let times: Vec<f64> = (0..SET).map(|_| rng.uniform(0.0, 3.0)).collect();
    c.bench_function("trajectory/circle_sample", |b| {
        walk(b, &times, |&t| path.sample(t))
    });
}

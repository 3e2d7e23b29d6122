//! One control step, from the measured active angles and rates and the desired point to
//! saturated torques, for PD and computed torque, in f64 and in f32, beside it the laws
//! that survive a wrong model (computed torque with integral action, adaptive computed
//! torque); and a whole tick that also computes the desired point on the paper's circle.

use criterion::Criterion;
use fivebar_core::nalgebra::{RealField, Vector2, convert};
use fivebar_core::{
    AdaptiveComputedTorque, Assembly, Circle, ComputedTorque, ComputedTorqueIntegral, Controller,
    FiveBar, JointPoint, JointState, JointTrajectory, Pd, WorkingMode,
};
use fivebar_sim::ControllerSpec;

use crate::inputs::{Rng, SET, samples, walk};

/// The control period of the paper's experiment, s.
const DT: f64 = 1.0 / 400.0;

fn to_f32(v: &Vector2<f64>) -> Vector2<f32> {
    convert(*v)
}

/// PD with the gains tuned on the default rig's plant, 1 N m limit.
fn pd<T: RealField + Copy>() -> Pd<T> {
    let ControllerSpec::Pd { kp, kd, ki } = ControllerSpec::PD else {
        panic!("ControllerSpec::PD is a PD law");
    };
    let g = |x: f64| Vector2::repeat(convert::<f64, T>(x));
    Pd::with_gains(g(kp), g(kd), g(ki), Vector2::repeat(T::one()), convert(DT))
        .expect("valid gains")
}

/// Computed torque with the outer loop tuned on the default rig's plant, 1 N m limit.
fn ct<T: RealField + Copy>() -> ComputedTorque<T> {
    let ControllerSpec::ComputedTorque {
        natural_frequency,
        damping,
    } = ControllerSpec::COMPUTED_TORQUE
    else {
        panic!("ControllerSpec::COMPUTED_TORQUE is a computed-torque law");
    };
    ComputedTorque::new(
        FiveBar::default_rig(),
        Assembly::Negative,
        convert(natural_frequency),
        convert(damping),
        T::one(),
    )
    .expect("valid gains")
}

/// Computed torque with integral action, the triple pole at the natural frequency of the
/// computed-torque spec, 1 N m limit.
fn cti<T: RealField + Copy>() -> ComputedTorqueIntegral<T> {
    let ControllerSpec::ComputedTorque {
        natural_frequency, ..
    } = ControllerSpec::COMPUTED_TORQUE
    else {
        panic!("ControllerSpec::COMPUTED_TORQUE is a computed-torque law");
    };
    ComputedTorqueIntegral::new(
        FiveBar::default_rig(),
        Assembly::Negative,
        convert(natural_frequency),
        T::one(),
        convert(DT),
    )
    .expect("valid gains")
}

/// Adaptive computed torque from the default rig as prior, the computed-torque spec's
/// outer loop, 1 N m limit.
fn act<T: RealField + Copy>() -> AdaptiveComputedTorque<T> {
    let ControllerSpec::ComputedTorque {
        natural_frequency,
        damping,
    } = ControllerSpec::COMPUTED_TORQUE
    else {
        panic!("ControllerSpec::COMPUTED_TORQUE is a computed-torque law");
    };
    let wn: T = convert(natural_frequency);
    let kd = convert::<f64, T>(2.0 * damping) * wn;
    AdaptiveComputedTorque::new(
        FiveBar::default_rig(),
        Assembly::Negative,
        wn * wn,
        kd,
        T::one(),
        convert(DT),
    )
    .expect("valid gains")
}

pub fn bench(c: &mut Criterion) {
    let set = samples();
    let pairs: Vec<(JointState<f64>, JointPoint<f64>)> =
        set.iter().map(|s| (s.measured, s.desired)).collect();
    let pairs32: Vec<(JointState<f32>, JointPoint<f32>)> = pairs
        .iter()
        .map(|(m, d)| {
            (
                JointState {
                    theta: to_f32(&m.theta),
                    omega: to_f32(&m.omega),
                },
                JointPoint {
                    theta: to_f32(&d.theta),
                    omega: to_f32(&d.omega),
                    alpha: to_f32(&d.alpha),
                },
            )
        })
        .collect();

    let mut g = c.benchmark_group("control");
    let mut pd64 = pd::<f64>();
    g.bench_function("pd_f64", |b| walk(b, &pairs, |(m, d)| pd64.step(m, d)));
    let mut pd32 = pd::<f32>();
    g.bench_function("pd_f32", |b| walk(b, &pairs32, |(m, d)| pd32.step(m, d)));
    let mut ct64 = ct::<f64>();
    g.bench_function("ct_f64", |b| walk(b, &pairs, |(m, d)| ct64.step(m, d)));
    let mut ct32 = ct::<f32>();
    g.bench_function("ct_f32", |b| walk(b, &pairs32, |(m, d)| ct32.step(m, d)));
    let mut cti64 = cti::<f64>();
    g.bench_function("ct_integral_f64", |b| {
        walk(b, &pairs, |(m, d)| cti64.step(m, d))
    });
    let mut cti32 = cti::<f32>();
    g.bench_function("ct_integral_f32", |b| {
        walk(b, &pairs32, |(m, d)| cti32.step(m, d))
    });
    let mut act64 = act::<f64>();
    g.bench_function("ct_adaptive_f64", |b| {
        walk(b, &pairs, |(m, d)| act64.step(m, d))
    });
    let mut act32 = act::<f32>();
    g.bench_function("ct_adaptive_f32", |b| {
        walk(b, &pairs32, |(m, d)| act32.step(m, d))
    });

    // A whole tick: the desired point on the circle at time t, then the step, from a
    // measured state a small tracking error away from that point.
    let path = JointTrajectory::new(
        FiveBar::<f64>::default_rig(),
        Circle::paper(3.0),
        WorkingMode::OUTWARD,
        0.05,
        1e-3,
    )
    .expect("the paper's circle fits the default rig");
    let mut rng = Rng(0x71C4_0000);
    let ticks: Vec<(f64, JointState<f64>)> = (0..SET)
        .map(|_| {
            let t = rng.uniform(0.0, 3.0);
            let d = path.sample(t).expect("sampled on the checked path");
            let m = JointState {
                theta: d.theta + rng.vec2(5e-3),
                omega: d.omega + rng.vec2(5e-2),
            };
            (t, m)
        })
        .collect();
    let mut ct64 = ct::<f64>();
    g.bench_function("ct_tick_f64", |b| {
        walk(b, &ticks, |(t, m)| {
            path.sample(*t).and_then(|d| ct64.step(m, &d))
        })
    });
    g.finish();
}

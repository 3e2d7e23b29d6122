//! One control step, from the measured active angles and rates and the desired point to
//! saturated torques, for PD and computed torque, in f64 and in f32, beside it the laws
//! that survive a wrong model (computed torque with integral action, adaptive computed
//! torque); and a whole tick that also computes the desired point on the paper's circle.

use criterion::Criterion;
use fivebar_core::nalgebra::{RealField, Vector2, convert};
use fivebar_core::{
    AdaptiveComputedTorque, Assembly, Circle, Compensation, ComputedTorque, ComputedTorqueIntegral,
    Controller, FiveBar, Impedance, JointPoint, JointState, JointTrajectory, Pd, TaskController,
    TaskPoint, WorkingMode,
};
use fivebar_sim::{CtGains, PdGains};

use crate::inputs::{Rng, SET, samples, walk};

/// The control period of the paper's experiment, s.
const DT: f64 = fivebar_core::paper::CONTROL_PERIOD;

fn to_f32(v: &Vector2<f64>) -> Vector2<f32> {
    convert(*v)
}

/// PD with the gains tuned on the default rig's plant, 1 N m limit.
fn pd<T: RealField + Copy>() -> Pd<T> {
    let PdGains { kp, kd, ki } = PdGains::TUNED;
    let g = |x: f64| Vector2::repeat(convert::<f64, T>(x));
    Pd::with_gains(g(kp), g(kd), g(ki), Vector2::repeat(T::one()), convert(DT))
        .expect("valid gains")
}

/// Computed torque with the outer loop tuned on the default rig's plant, 1 N m limit.
fn ct<T: RealField + Copy>() -> ComputedTorque<T> {
    let CtGains {
        natural_frequency,
        damping,
    } = CtGains::TUNED;
    ComputedTorque::new(
        FiveBar::default_rig(),
        Assembly::Negative,
        convert(natural_frequency),
        convert(damping),
        T::one(),
    )
    .expect("valid gains")
}

/// Computed torque with integral action at the simulator's tuned poles, 1 N m limit.
fn cti<T: RealField + Copy>() -> ComputedTorqueIntegral<T> {
    let g = CtGains::TUNED_INTEGRAL;
    ComputedTorqueIntegral::with_poles(
        FiveBar::default_rig(),
        Assembly::Negative,
        convert(g.natural_frequency),
        convert(g.damping),
        T::one(),
        convert(DT),
    )
    .expect("valid gains")
}

/// Adaptive computed torque from the default rig as prior, the computed-torque spec's
/// outer loop, 1 N m limit.
fn act<T: RealField + Copy>() -> AdaptiveComputedTorque<T> {
    let g = CtGains::TUNED;
    AdaptiveComputedTorque::new(
        FiveBar::default_rig(),
        Assembly::Negative,
        convert(g.kp()),
        convert(g.kd()),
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
        fivebar_core::PATH_MARGIN,
        fivebar_core::PATH_STEP,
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
    impedance(c);
}

/// Impedance with typical gains on the default rig (K = 1500 N/m, D = 20 N s/m), 1 N m limit.
fn impedance_law<T: RealField + Copy>(compensation: Compensation) -> Impedance<T> {
    let g = |x: f64| Vector2::repeat(convert::<f64, T>(x));
    let rig = FiveBar::new(fivebar_core::Params::default_rig()).expect("valid rig");
    Impedance::new(rig, Assembly::Negative, g(1500.0), g(20.0), g(1.0))
        .expect("valid gains")
        .with_compensation(compensation)
}

/// One impedance step (forward kinematics, J, the law, optional compensation), f64 and f32:
/// the desired point a few mm from the measured P, moving.
fn impedance(c: &mut Criterion) {
    let mut rng = Rng(0x1A9E_D000);
    let set: Vec<(JointState<f64>, TaskPoint<f64>)> = samples()
        .iter()
        .map(|s| {
            let d = TaskPoint {
                p: s.p + rng.vec2(5e-3),
                v: rng.vec2(0.3),
                a: rng.vec2(3.0),
            };
            (s.measured, d)
        })
        .collect();
    let set32: Vec<(JointState<f32>, TaskPoint<f32>)> = set
        .iter()
        .map(|(m, d)| {
            (
                JointState {
                    theta: to_f32(&m.theta),
                    omega: to_f32(&m.omega),
                },
                TaskPoint {
                    p: to_f32(&d.p),
                    v: to_f32(&d.v),
                    a: to_f32(&d.a),
                },
            )
        })
        .collect();
    let mut g = c.benchmark_group("control");
    for (name, comp) in [
        ("impedance", Compensation::None),
        ("impedance_dynamics", Compensation::Dynamics),
    ] {
        let mut law = impedance_law::<f64>(comp);
        g.bench_function(format!("{name}_f64"), |b| {
            walk(b, &set, |(m, d)| {
                TaskController::step(&mut law, m, d, Vector2::zeros())
            })
        });
        let mut law = impedance_law::<f32>(comp);
        g.bench_function(format!("{name}_f32"), |b| {
            walk(b, &set32, |(m, d)| {
                TaskController::step(&mut law, m, d, Vector2::zeros())
            })
        });
    }
    g.finish();
}

//! Task-space control on the rapier plant: the impedance law renders its stiffness (a
//! known force pushes P by `K⁻¹ F`), and the force estimate reads the plant's external force
//! back from the motor torques, at rest and along the paper's circle.
//!
//! Each test runs its own small loop on [`Plant`], as the runner does: encoder counts of the
//! active angles (32,000 a turn), a tracking observer at 100 Hz for the rates and the
//! accelerations, the controller at a fixed rate, its torque held over the physics steps.

use fivebar_core::nalgebra::{Matrix2, Vector2};
use fivebar_core::{
    Circle, Compensation, Encoder, FiveBar, Impedance, JointState, Link, Params, TaskController,
    TaskPoint, TaskTrajectory, TrackingObserver, WorkingMode,
};
use fivebar_sim::{ForceField, Plant, PlantConfig};

/// Physics steps per control tick at 1 kHz with the plant's default 0.5 ms step.
const SUBSTEPS: u32 = 2;
const RATE: f64 = 1000.0;
/// Ticks the force estimate is averaged over (20 ms): a single encoder count moving in the
/// observer's window is a jump of ~20 rad/s² in its acceleration, ~1-2 N at P, which an
/// average of the estimate removes without delaying a force that changes slowly.
const AVERAGE: usize = 20;

/// What one control tick saw and did.
#[derive(Debug, Clone, Copy)]
struct Tick {
    t: f64,
    /// P as the plant has it, m.
    p: Vector2<f64>,
    /// External force in force over the coming interval, N.
    force: Vector2<f64>,
    /// The estimate of that force from the torques and the observed motion, averaged over
    /// the last [`AVERAGE`] ticks, N (NaN where the estimate refused the configuration).
    estimate: Vector2<f64>,
}

/// The loop: `desired(t)` for the controller, `field` for the plant's external force.
/// The force estimate at tick k uses the torque held over the interval that ends at k, and
/// the observer's rate and acceleration at k.
fn run_loop(
    params: &Params<f64>,
    ctl: &mut Impedance<f64>,
    desired: &dyn Fn(f64) -> TaskPoint<f64>,
    field: ForceField,
    duration: f64,
) -> Vec<Tick> {
    field.validate().expect("valid force field");
    let model = ctl.model;
    let dt = 1.0 / RATE;
    let start = model
        .ik_configuration(desired(0.0).p, WorkingMode::OUTWARD)
        .expect("start reachable");
    assert_eq!(start.assembly(), ctl.assembly);
    let mut plant = Plant::new(params, start.theta_a, ctl.assembly, PlantConfig::default())
        .expect("plant builds");
    let encoder = Encoder::new(32_000).unwrap();
    let mut observer = TrackingObserver::new(dt, 100.0).unwrap();
    let mut held = Vector2::zeros();
    let mut recent = std::collections::VecDeque::with_capacity(AVERAGE);
    let mut previous: Option<Vector2<f64>> = None;
    let mut out = Vec::new();
    let steps = (duration * RATE).round() as usize;
    for k in 0..=steps {
        let t = k as f64 * dt;
        let s = plant.state();
        assert!(s.gap < 1e-4, "loop opened: gap {:.2e} at {t}", s.gap);
        let theta = Vector2::new(
            encoder.angle::<f64>(encoder.counts(s.theta[0]).unwrap()),
            encoder.angle::<f64>(encoder.counts(s.theta[1]).unwrap()),
        );
        let measured = if k == 0 {
            observer.reset_to(theta, Vector2::zeros()).unwrap();
            JointState {
                theta,
                omega: Vector2::zeros(),
            }
        } else {
            observer.update(theta).unwrap()
        };
        let estimate = model
            .forward_kinematics(measured.theta, ctl.assembly)
            .and_then(|q| model.estimate_force(&q, measured.omega, observer.acceleration(), held))
            .unwrap_or(Vector2::repeat(f64::NAN));
        if recent.len() == AVERAGE {
            recent.pop_front();
        }
        recent.push_back(estimate);
        let estimate = recent.iter().sum::<Vector2<f64>>() / recent.len() as f64;
        let tau = ctl
            .step(&measured, &desired(t), Vector2::zeros())
            .unwrap()
            .torque;
        let v = previous.map_or(Vector2::zeros(), |p| (s.p - p) / dt);
        previous = Some(s.p);
        let force = field.at(t, s.p, v);
        out.push(Tick {
            t,
            p: s.p,
            force: plant.external_force(),
            estimate,
        });
        plant.set_torque(tau);
        plant.set_external_force(force);
        plant.advance(SUBSTEPS);
        held = tau;
    }
    out
}

fn hold(p: Vector2<f64>) -> impl Fn(f64) -> TaskPoint<f64> {
    move |_| TaskPoint {
        p,
        v: Vector2::zeros(),
        a: Vector2::zeros(),
    }
}

/// Mean of P over ticks in `[from, to)`.
fn mean_p(ticks: &[Tick], from: f64, to: f64) -> Vector2<f64> {
    let sel: Vec<_> = ticks.iter().filter(|k| k.t >= from && k.t < to).collect();
    sel.iter().map(|k| k.p).sum::<Vector2<f64>>() / sel.len() as f64
}

/// RMS of the estimate's error over ticks in `[from, to)`, relative to the force's size.
fn estimate_error(ticks: &[Tick], from: f64, to: f64) -> f64 {
    let sel: Vec<_> = ticks.iter().filter(|k| k.t >= from && k.t < to).collect();
    let ms = sel
        .iter()
        .map(|k| (k.estimate - k.force).norm_squared())
        .sum::<f64>()
        / sel.len() as f64;
    let size = sel.iter().map(|k| k.force.norm()).sum::<f64>() / sel.len() as f64;
    ms.sqrt() / size
}

/// An asymmetric rig: unequal links, masses off centre, a payload, tilted gravity, viscous
/// and Coulomb friction.
fn asym() -> Params<f64> {
    let link = |mass: f64, com: f64, inertia: f64| Link { mass, com, inertia };
    Params {
        l1: 0.18,
        l2: 0.27,
        l3: 0.22,
        l4: 0.24,
        d: 0.12,
        links: [
            link(0.35, 0.06, 1.4e-3),
            link(0.15, 0.17, 6.0e-4),
            link(0.28, -0.03, 1.9e-3),
            link(0.21, 0.09, 1.1e-3),
        ],
        rotor: Vector2::new(2.0e-4, 5.0e-5),
        payload: 0.12,
        payload_chain: fivebar_core::Chain::Left,
        gravity: Vector2::new(0.8, -9.81),
        viscous: Vector2::new(0.02, 0.035),
        coulomb: Vector2::new(0.01, 0.004),
        margin: 1e-6,
    }
}

/// Holding a point with a diagonal K, a known constant force along each axis in turn moves
/// P by `F / K` along that axis: within 1 % of the commanded compliance, with the other axis
/// moving by under 2 % of that; the force estimate at rest is within 2 % of the force.
fn static_stiffness(name: &str, params: Params<f64>, p0: Vector2<f64>, comp: Compensation) {
    let model = FiveBar::new(params).unwrap();
    let q = model.ik_configuration(p0, WorkingMode::OUTWARD).unwrap();
    eprintln!("{name}: measures at {p0:?}: {:?}", q.singularity());
    let k = Vector2::new(800.0, 1500.0);
    let mut ctl = Impedance::new(
        model,
        q.assembly(),
        k,
        Vector2::new(15.0, 20.0),
        Vector2::repeat(10.0),
    )
    .unwrap()
    .with_compensation(comp);
    let push = 20.0;
    for axis in 0..2 {
        let mut f = Vector2::zeros();
        f[axis] = push;
        // At rest for 0.6 s, then pushed from 0.6 s on (a 50 ms ramp), read over the last 0.3 s.
        let field = ForceField::Push {
            direction: f,
            peak: push,
            start: 0.6,
            rise: 0.05,
            hold: 10.0,
            fall: 0.0,
        };
        let ticks = run_loop(&params, &mut ctl, &hold(p0), field, 1.5);
        let rest = mean_p(&ticks, 0.3, 0.6);
        let pushed = mean_p(&ticks, 1.2, 1.5);
        let moved = pushed - rest;
        let want = f[axis] / k[axis];
        let along = (moved[axis] - want).abs() / want;
        let across = moved[1 - axis].abs() / moved[axis].abs();
        let est = estimate_error(&ticks, 1.2, 1.5);
        let est_rest = ticks
            .iter()
            .filter(|t| t.t >= 0.3 && t.t < 0.6)
            .map(|t| t.estimate.norm())
            .fold(0.0, f64::max);
        eprintln!(
            "{name} axis {axis}: moved {:.4} mm (want {:.4}), along err {:.3} %, across {:.3} %, \
             estimate RMS err {:.3} %, estimate at rest with no force {est_rest:.3e} N",
            moved[axis] * 1e3,
            want * 1e3,
            along * 100.0,
            across * 100.0,
            est * 100.0
        );
        assert!(
            along < 0.01,
            "{name} axis {axis}: along {:.3} %",
            along * 100.0
        );
        assert!(
            across < 0.02,
            "{name} axis {axis}: across {:.3} %",
            across * 100.0
        );
        assert!(
            est < 0.02,
            "{name} axis {axis}: estimate {:.3} %",
            est * 100.0
        );
    }
}

#[test]
fn impedance_renders_its_stiffness_on_the_default_rig() {
    static_stiffness(
        "default",
        Params::default_rig(),
        Vector2::new(0.0, 0.25),
        Compensation::None,
    );
}

#[test]
fn impedance_renders_its_stiffness_on_an_asymmetric_rig() {
    static_stiffness(
        "asymmetric",
        asym(),
        Vector2::new(0.0, 0.25),
        Compensation::GravityFriction,
    );
}

/// Along the paper's circle, tracked by the impedance law with full compensation, a
/// constant push on P is read back by the force estimate (observer rates and accelerations)
/// within 5 % RMS of its size over the part after the ramp-up.
fn estimate_along_circle(name: &str, params: Params<f64>) {
    let model = FiveBar::new(params).unwrap();
    let circle = Circle::paper(2.5);
    let start = model
        .ik_configuration(circle.sample(0.0).p, WorkingMode::OUTWARD)
        .unwrap();
    let mut ctl = Impedance::with_matrices(
        model,
        start.assembly(),
        Matrix2::from_diagonal(&Vector2::repeat(2000.0)),
        Matrix2::from_diagonal(&Vector2::repeat(40.0)),
        Vector2::repeat(10.0),
    )
    .unwrap()
    .with_compensation(Compensation::Dynamics);
    let f = Vector2::new(3.0, -4.0);
    let ticks = run_loop(
        &params,
        &mut ctl,
        &|t| circle.sample(t),
        ForceField::Constant(f),
        2.5,
    );
    let err = estimate_error(&ticks, 0.6, 2.0);
    let worst = ticks
        .iter()
        .filter(|k| k.t >= 0.6 && k.t < 2.0)
        .map(|k| (k.estimate - k.force).norm())
        .fold(0.0, f64::max);
    eprintln!(
        "{name}: circle estimate RMS err {:.3} % of |F| = {:.1} N, worst {worst:.3} N",
        err * 100.0,
        f.norm()
    );
    assert!(err < 0.05, "{name}: RMS {:.3} %", err * 100.0);
}

#[test]
fn force_estimate_along_the_paper_circle_default_rig() {
    estimate_along_circle("default", Params::default_rig());
}

#[test]
fn force_estimate_along_the_paper_circle_asymmetric_rig() {
    estimate_along_circle("asymmetric", asym());
}

/// The plant's external force is the one set, held between calls, and acts at P: with the
/// motors holding exactly `τ = -Jᵀ F` (the model's J) the loaded plant stays at rest, while
/// without them it moves off along the force; a force set back to zero stops acting.
#[test]
fn external_force_acts_at_p_and_is_held() {
    let params = Params::default_rig();
    let model = FiveBar::new(params).unwrap();
    let q = model
        .ik_configuration(Vector2::new(0.03, 0.22), WorkingMode::OUTWARD)
        .unwrap();
    let j = model.jacobian(&q).unwrap();
    let new = || Plant::new(&params, q.theta_a, q.assembly(), PlantConfig::default()).unwrap();
    let f = Vector2::new(3.0, -2.0);

    let mut balanced = new();
    balanced.set_external_force(f);
    balanced.set_torque(-(j.transpose() * f));
    assert_eq!(balanced.external_force(), f);
    balanced.advance(400);
    assert_eq!(balanced.external_force(), f, "held");
    let still = (balanced.state().p - q.p).norm();

    let mut free = new();
    free.set_external_force(f);
    free.advance(400);
    let moved = free.state().p - q.p;

    // Pushed for 10 steps only, then coasting: it moves much less far along the force.
    let mut brief = new();
    brief.set_external_force(f);
    brief.advance(10);
    brief.set_external_force(Vector2::zeros());
    brief.advance(390);
    let coasted = brief.state().p - q.p;
    eprintln!(
        "balanced drift {still:.3e} m, free {:.3e} m, pushed briefly {:.3e} m",
        moved.norm(),
        coasted.norm()
    );
    assert!(still < 1e-3 * moved.norm(), "balanced drift {still:.3e}");
    assert!(moved.dot(&f) > 0.0, "{moved:?}");
    assert!(
        coasted.norm() < 0.2 * moved.norm(),
        "{coasted:?} vs {moved:?}"
    );
}

/// The force fields: profiles against their definitions, and bad settings refused.
#[test]
fn force_fields_follow_their_definitions() {
    let z = Vector2::zeros();
    let push = ForceField::Push {
        direction: Vector2::new(0.0, 2.0),
        peak: 4.0,
        start: 1.0,
        rise: 0.5,
        hold: 1.0,
        fall: 0.25,
    };
    push.validate().unwrap();
    let cases = [
        (0.5, 0.0),
        (1.0, 0.0),
        (1.25, 2.0),
        (1.5, 4.0),
        (2.4, 4.0),
        (2.625, 2.0),
        (2.75, 0.0),
        (5.0, 0.0),
    ];
    for (t, want) in cases {
        let f = push.at(t, z, z);
        assert!(
            (f - Vector2::new(0.0, want)).norm() < 1e-12,
            "t = {t}: {f:?}"
        );
    }
    let wall = ForceField::Wall {
        point: Vector2::new(0.0, 0.3),
        normal: Vector2::new(0.0, -3.0),
        stiffness: 1000.0,
        damping: 10.0,
    };
    wall.validate().unwrap();
    // Free space is below y = 0.3; P at y = 0.31 is 10 mm in: pushed down by 10 N,
    // less the damping of its outward motion, never pulled.
    assert_eq!(
        wall.at(0.0, Vector2::new(0.1, 0.29), Vector2::new(0.0, 1.0)),
        z
    );
    let f = wall.at(0.0, Vector2::new(0.1, 0.31), z);
    assert!((f - Vector2::new(0.0, -10.0)).norm() < 1e-9, "{f:?}");
    let f = wall.at(0.0, Vector2::new(0.1, 0.31), Vector2::new(0.0, 0.2));
    assert!((f - Vector2::new(0.0, -12.0)).norm() < 1e-9, "{f:?}");
    let f = wall.at(0.0, Vector2::new(0.1, 0.31), Vector2::new(0.0, -5.0));
    assert_eq!(f, z, "leaving fast: no pull");
    assert_eq!(
        ForceField::Constant(Vector2::new(1.0, 2.0)).at(3.0, z, z).y,
        2.0
    );
    assert_eq!(ForceField::None.at(1.0, z, z), z);

    let bad = [
        ForceField::Constant(Vector2::new(f64::NAN, 0.0)),
        ForceField::Push {
            direction: z,
            peak: 1.0,
            start: 0.0,
            rise: 0.1,
            hold: 0.1,
            fall: 0.1,
        },
        ForceField::Push {
            direction: Vector2::new(1.0, 0.0),
            peak: -1.0,
            start: 0.0,
            rise: 0.1,
            hold: 0.1,
            fall: 0.1,
        },
        ForceField::Push {
            direction: Vector2::new(1.0, 0.0),
            peak: 1.0,
            start: 0.0,
            rise: f64::INFINITY,
            hold: 0.1,
            fall: 0.1,
        },
        ForceField::Wall {
            point: z,
            normal: Vector2::new(0.0, 1.0),
            stiffness: -5.0,
            damping: 0.0,
        },
        ForceField::Wall {
            point: z,
            normal: z,
            stiffness: 5.0,
            damping: 0.0,
        },
    ];
    for b in bad {
        assert!(
            matches!(
                b.validate(),
                Err(fivebar_sim::SimError::InvalidScenario { .. })
            ),
            "{b:?}"
        );
    }
}

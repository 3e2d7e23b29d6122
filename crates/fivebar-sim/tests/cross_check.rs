//! The rapier plant against the core's model: the same open-loop torques on both, the model
//! integrated by fixed-step RK4 in the active coordinates (`θ̈_a` from
//! `FiveBar::forward_dynamics`). rapier's integrator is first order in its step, so the
//! evidence that the two describe the same machine is an agreement that improves in
//! proportion to the plant's step; a wrong term in either would leave an error that does not.

use fivebar_core::{Assembly, FiveBar, Params, WorkingMode};
use fivebar_sim::{Plant, PlantConfig};
use nalgebra::Vector2;

/// Control period of the torque profile: both plants hold each torque for this long.
const HOLD: f64 = 1.0 / 400.0;
/// RK4 steps per hold interval (0.25 ms): its own error is far below the plant's (the
/// figures below do not change in their third digit at 0.1 ms).
const RK4_PER_HOLD: usize = 10;

/// An open-loop torque profile (N m): slow, small, never zero together, so the linkage
/// sweeps a good part of its workspace; `sign` flips it per motor, `start` is P at rest at
/// t = 0, both chosen so the rig stays clear of singularities (measures above 0.05) for the
/// tested time.
#[derive(Clone, Copy)]
struct Profile {
    sign: Vector2<f64>,
    start: Vector2<f64>,
}

impl Profile {
    fn torque(&self, t: f64) -> Vector2<f64> {
        Vector2::new(
            self.sign.x * 0.05 * (2.0 * std::f64::consts::PI * t).sin(),
            self.sign.y * 0.03 * (3.0 * t).cos(),
        )
    }
}

/// RK4 of the model from rest at `theta0`, torques held per interval; the active angles at
/// every hold boundary.
fn model_run(
    rig: &FiveBar<f64>,
    profile: Profile,
    theta0: Vector2<f64>,
    asm: Assembly,
    t_end: f64,
) -> Vec<Vector2<f64>> {
    let accel = |th: Vector2<f64>, w: Vector2<f64>, tau: Vector2<f64>| {
        let q = rig
            .forward_kinematics(th, asm)
            .expect("the model assembles along the run");
        let (kind, measure) = q.singularity().min();
        assert!(
            measure > 0.05,
            "the run came near a singularity: {kind:?} {measure:.3}"
        );
        rig.forward_dynamics(&q, w, tau)
            .expect("the model stays clear of singularities")
    };
    let n = (t_end / HOLD).round() as usize;
    let h = HOLD / RK4_PER_HOLD as f64;
    let (mut th, mut w) = (theta0, Vector2::zeros());
    let mut out = vec![th];
    for k in 0..n {
        let tau = profile.torque(k as f64 * HOLD);

        for _ in 0..RK4_PER_HOLD {
            let a1 = accel(th, w, tau);
            let (t2, w2) = (th + w * (h / 2.0), w + a1 * (h / 2.0));
            let a2 = accel(t2, w2, tau);
            let (t3, w3) = (th + w2 * (h / 2.0), w + a2 * (h / 2.0));
            let a3 = accel(t3, w3, tau);
            let (t4, w4) = (th + w3 * h, w + a3 * h);
            let a4 = accel(t4, w4, tau);
            th += (w + w2 * 2.0 + w3 * 2.0 + w4) * (h / 6.0);
            w += (a1 + a2 * 2.0 + a3 * 2.0 + a4) * (h / 6.0);
        }
        out.push(th);
    }
    out
}

/// The rapier plant under the same profile: active angles at every hold boundary and the
/// largest loop gap seen.
fn plant_run(
    params: &Params<f64>,
    profile: Profile,
    theta0: Vector2<f64>,
    asm: Assembly,
    t_end: f64,
    substeps: u32,
) -> (Vec<Vector2<f64>>, f64) {
    let mut plant = Plant::new(
        params,
        theta0,
        asm,
        PlantConfig {
            dt: HOLD / f64::from(substeps),
            solver_iterations: PlantConfig::default().solver_iterations,
        },
    )
    .expect("plant builds");
    let n = (t_end / HOLD).round() as usize;
    let mut out = vec![theta0];
    let mut gap: f64 = 0.0;
    for k in 0..n {
        plant.set_torque(profile.torque(k as f64 * HOLD));
        plant.advance(substeps);
        let s = plant.state();
        gap = gap.max(s.gap);
        out.push(Vector2::new(s.theta[0], s.theta[1]));
    }
    (out, gap)
}

fn max_error(a: &[Vector2<f64>], b: &[Vector2<f64>]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).amax())
        .fold(0.0, f64::max)
}

/// An asymmetric rig with everything the plant models switched on: unequal links and
/// masses, offset centres of mass, rotor inertia, a payload, gravity in the plane and
/// viscous friction.
fn loaded_rig() -> Params<f64> {
    let mut p = Params::with_bars([0.21, 0.26, 0.19, 0.24], 0.14, [0.32, 0.18, 0.27, 0.22]);
    p.links[1].com = 0.09;
    p.links[2].com = 0.11;
    p.rotor = Vector2::new(1e-4, 1.5e-4);
    p.payload = 0.05;
    p.gravity = Vector2::new(0.1, -0.25);
    p.viscous = Vector2::new(0.004, 0.002);
    p
}

/// The loaded rig's profile: it stays clear of singularities for 2 s.
const LOADED: Profile = Profile {
    sign: Vector2::new(-1.0, -1.0),
    start: Vector2::new(0.03, 0.22),
};

/// Agreement over `t_end` at 2 kHz and 4 kHz: (error at 2 kHz, error at 4 kHz, max gap).
fn agreement(params: &Params<f64>, profile: Profile, t_end: f64) -> (f64, f64, f64) {
    let rig = FiveBar::new(*params).expect("valid rig");
    let q = rig
        .ik_configuration(profile.start, WorkingMode::OUTWARD)
        .expect("start point reachable");
    let (th0, asm) = (q.theta_a(), q.assembly());
    let reference = model_run(&rig, profile, th0, asm, t_end);
    let (coarse, gap1) = plant_run(params, profile, th0, asm, t_end, 5);
    let (fine, gap2) = plant_run(params, profile, th0, asm, t_end, 10);
    (
        max_error(&coarse, &reference),
        max_error(&fine, &reference),
        gap1.max(gap2),
    )
}

/// Tolerance on the active angles over 1.5 s with the default physics (2 kHz steps of two
/// rapier substeps), rad: about 0.1 mm at P on 0.25 m links.
const TOLERANCE: f64 = 5e-4;
/// Bound on the loop-closure gap at P, m (f32 rounding of 0.25 m links is ~3e-8 m).
const GAP_BOUND: f64 = 1e-6;

fn check_converging(name: &str, params: &Params<f64>, profile: Profile) {
    let (e2k, e4k, gap) = agreement(params, profile, 1.5);
    eprintln!("{name}: max |dθa| {e2k:.3e} rad at 2 kHz, {e4k:.3e} at 4 kHz, gap {gap:.2e} m");
    assert!(e2k < TOLERANCE, "2 kHz error {e2k:.3e} rad");
    let ratio = e2k / e4k;
    assert!(
        (1.6..2.5).contains(&ratio),
        "error ratio 2 kHz / 4 kHz = {ratio:.2}, expected ~2 (first order)"
    );
    assert!(gap < GAP_BOUND, "loop gap {gap:.3e} m");
}

/// Default rig, 1.5 s: the plant's active angles stay within the tolerance of the model at
/// 2 kHz and the error halves at 4 kHz (first order), so what is left is rapier's
/// integration error, not a difference between the two models.
#[test]
fn plant_matches_model_default_rig() {
    check_converging(
        "default rig",
        &Params::default_rig(),
        Profile {
            sign: Vector2::new(1.0, 1.0),
            start: Vector2::new(0.0, 0.2),
        },
    );
}

/// The asymmetric rig with payload, offset centres of mass, rotor inertia and viscous
/// friction (gravity off): the same tolerance and the same first-order convergence.
#[test]
fn plant_matches_model_asymmetric_rig() {
    let p = Params {
        gravity: Vector2::zeros(),
        ..loaded_rig()
    };
    check_converging("asymmetric rig", &p, LOADED);
}

/// With in-plane gravity as well: within the tolerance. (Much finer integration stops
/// converging here, at about 1.5e-4 rad, as the f32 rounding of the small `g h` rapier adds
/// to the velocities every substep h would.)
#[test]
fn plant_matches_model_under_gravity() {
    let (e2k, e4k, gap) = agreement(&loaded_rig(), LOADED, 1.5);
    eprintln!("gravity: max |dθa| {e2k:.3e} rad at 2 kHz, {e4k:.3e} at 4 kHz, gap {gap:.2e} m");
    assert!(
        e2k < TOLERANCE && e4k < TOLERANCE,
        "errors {e2k:.3e}, {e4k:.3e} rad"
    );
    assert!(e4k < e2k, "a finer step should still help at these rates");
    assert!(gap < GAP_BOUND, "loop gap {gap:.3e} m");
}

/// The model's gravity torques hold the plant still: upright gravity (9.81 m/s² in -y) on
/// the loaded rig, the core's inverse dynamics at rest as motor torques; after 0.5 s the
/// plant has moved less than 1e-4 rad (measured 5e-6), where without them it would fall
/// by about 5 rad.
#[test]
fn model_gravity_torques_hold_the_plant() {
    let p = Params {
        gravity: Vector2::new(0.0, -9.81),
        viscous: Vector2::zeros(),
        ..loaded_rig()
    };
    let rig = FiveBar::new(p).expect("valid rig");
    let q = rig
        .ik_configuration(Vector2::new(0.03, 0.22), WorkingMode::OUTWARD)
        .expect("reachable");
    let tau = rig
        .inverse_dynamics(&q, Vector2::zeros(), Vector2::zeros())
        .expect("clear of singularities");
    let fall = rig
        .forward_dynamics(&q, Vector2::zeros(), Vector2::zeros())
        .expect("clear of singularities");
    let mut plant =
        Plant::new(&p, q.theta_a(), q.assembly(), PlantConfig::default()).expect("builds");
    plant.set_torque(tau);
    plant.advance(1000);
    let s = plant.state();
    let moved = (Vector2::new(s.theta[0], s.theta[1]) - q.theta_a()).amax();
    eprintln!(
        "held: moved {moved:.2e} rad in 0.5 s (free fall would start at {:.1} rad/s²)",
        fall.amax()
    );
    assert!(fall.amax() * 0.5 * 0.25 > 1.0, "gravity should matter here");
    assert!(moved < 1e-4, "moved {moved:.3e} rad");
}

/// Coulomb friction, applied by the plant each physics step from the rates at its start
/// (`f sign ω` at A and C) and by the core's model in `forward_dynamics` (its `viscous` and
/// `coulomb` terms): on the asymmetric rig (gravity off) with 6 and 4 mN m of Coulomb
/// friction on top of the viscous, the plant stays within the same tolerance of the model
/// and converges at first order as without it; the sign switches where a joint reverses
/// cost one step's worth of friction impulse each, which first-order convergence absorbs.
/// The friction is no rounding error either: the model without its Coulomb term is many
/// times the tolerance away from the plant with it.
#[test]
fn plant_matches_model_with_coulomb_friction() {
    let p = Params {
        gravity: Vector2::zeros(),
        coulomb: Vector2::new(0.006, 0.004),
        ..loaded_rig()
    };
    check_converging("Coulomb friction", &p, LOADED);
    // The same plant against the model without the Coulomb term.
    let without = FiveBar::new(Params {
        coulomb: Vector2::zeros(),
        ..p
    })
    .expect("valid rig");
    let q = without
        .ik_configuration(LOADED.start, WorkingMode::OUTWARD)
        .expect("start point reachable");
    let (th0, asm) = (q.theta_a(), q.assembly());
    let frictionless = model_run(&without, LOADED, th0, asm, 1.5);
    let (plant, _) = plant_run(&p, LOADED, th0, asm, 1.5, 5);
    let apart = max_error(&plant, &frictionless);
    eprintln!("Coulomb friction left out of the model: {apart:.3e} rad");
    assert!(
        apart > 10.0 * TOLERANCE,
        "Coulomb friction moved the plant by {apart:.3e} rad"
    );
}

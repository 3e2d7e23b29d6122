//! A virtual wall rendered by the impedance controller, pushed by a simulated hand.
//!
//! The wall is in the controller: a one-sided spring `F = K_wall δ n` (δ the penetration of
//! the measured P behind the plane y = 0.25 m, n its normal pointing back into free space),
//! rendered through `Jᵀ` by [`Impedance`], nothing in free space. The hand is the plant's
//! external force: a [`ForceField::Push`] that drives P from 2 mm away into the wall, holds,
//! and lets go, so that the wall pushes P back out. The rig is the default one with viscous
//! friction at the motors, its only physical damping; 32,000-count encoders, 2 N m motors.
//!
//! For each control rate (400 Hz, 1 kHz) it prints the commanded and rendered stiffness
//! (least squares of the motors' force at P against the true penetration), the peak
//! penetration, the energy the hand put in and the energy given back (to the hand, and as
//! the rig's kinetic energy when it leaves the wall after the hand let go): the device is
//! passive if it gives back no more than it was given. It also prints the virtual wall's own
//! work, which under a zero-order hold always gives more than it takes: the physical damping
//! must dissipate the difference. Then a sweep of K_wall finds the largest passive wall at
//! each rate, printed next to the sampled-spring bound `K < 2 b / T` (Colgate and Schenkel)
//! with b the motors' friction seen at P along the normal. Writes the force-penetration
//! samples of the table's runs to `runs/haptic.csv`.
//!
//! `cargo run --release --example haptic`

use std::fs;
use std::process::ExitCode;

use fivebar_core::nalgebra::{Matrix2, Vector2};
use fivebar_core::{
    Encoder, FiveBar, Impedance, JointState, Params, TaskController, TaskPoint, TrackingObserver,
    WorkingMode,
};
use fivebar_sim::{ForceField, Plant, PlantConfig, SimError};

/// The wall: the plane y = WALL_Y, free space below it.
const WALL_Y: f64 = 0.25;
/// Out of the wall, into free space.
const NORMAL: Vector2<f64> = Vector2::new(0.0, -1.0);
/// Where P starts, at rest, 2 mm short of the wall.
const START: Vector2<f64> = Vector2::new(0.0, WALL_Y - 0.002);
/// Physics step, s (2 kHz): a whole number of steps per tick at 400 Hz and at 1 kHz.
const PHYSICS_DT: f64 = 1.0 / 2000.0;
/// Motor torque limit, N m.
const LIMIT: f64 = 2.0;
/// Simulated time per run, s.
const DURATION: f64 = 1.2;
/// The walls of the table, N/m.
const K_TABLE: f64 = 1000.0;

/// Peak force of the hand, N.
const HAND_PEAK: f64 = 2.0;
/// Viscous friction at each motor, N m s/rad: the rig's only physical damping.
const VISCOUS: f64 = 0.05;

/// The hand: up to HAND_PEAK into the wall over 0.1 s from t = 0.05 s, held 0.3 s, released over
/// 0.1 s.
fn hand() -> ForceField {
    ForceField::Push {
        direction: -NORMAL,
        peak: HAND_PEAK,
        start: 0.05,
        rise: 0.1,
        hold: 0.3,
        fall: 0.1,
    }
}

fn rig() -> Params<f64> {
    Params {
        viscous: Vector2::repeat(VISCOUS),
        ..Params::default_rig()
    }
}

/// One sample of a run.
struct Sample {
    t: f64,
    /// True penetration of P behind the wall, m (negative in free space).
    depth: f64,
    /// The motors' force at P along the normal, `nᵀ J⁻ᵀ τ` on the true configuration, N.
    force: f64,
    /// The hand's force along the push, N.
    hand: f64,
}

/// What a run measured.
struct Outcome {
    samples: Vec<Sample>,
    /// Least-squares slope of force against penetration while in contact, N/m.
    rendered: f64,
    peak_depth: f64,
    /// Energy the hand put in (its positive work), J.
    hand_in: f64,
    /// Energy returned: the hand's negative work, plus the rig's kinetic energy as it leaves
    /// the wall after the hand let go (or its kinetic and spring energy at the end of the
    /// run, if it is still in), J.
    returned: f64,
    /// The motors' (the virtual wall's) own work: energy absorbed, and energy given, J. With
    /// a held (zero-order hold) spring it always gives more than it took; the rig's physical
    /// damping has to dissipate the difference.
    wall_took: f64,
    wall_gave: f64,
}

impl Outcome {
    /// The device as the hand feels it is passive: it gave back no more than it was given.
    fn passive(&self) -> bool {
        self.returned <= self.hand_in
    }
}

/// Runs the wall at `rate` Hz with stiffness `k` (N/m).
fn run(rate: f64, k: f64) -> Result<Outcome, SimError> {
    let params = rig();
    let model = FiveBar::new(params)?;
    let q0 = model.ik_configuration(START, WorkingMode::OUTWARD)?;
    let asm = q0.assembly();
    let substeps = (1.0 / (rate * PHYSICS_DT)).round() as u32;
    let dt = 1.0 / rate;
    let mut plant = Plant::new(
        &params,
        q0.theta_a,
        asm,
        PlantConfig {
            dt: PHYSICS_DT,
            solver_iterations: 2,
        },
    )?;
    let encoder = Encoder::new(Encoder::PAPER_COUNTS)?;
    let mut observer = TrackingObserver::new(dt, fivebar_core::paper::OBSERVER_BANDWIDTH_HZ)?;
    let zero = Matrix2::zeros();
    let mut wall = Impedance::with_matrices(model, asm, zero, zero, Vector2::repeat(LIMIT))?;
    let spring = NORMAL * NORMAL.transpose() * k;
    let surface = TaskPoint {
        p: Vector2::new(0.0, WALL_Y),
        v: Vector2::zeros(),
        a: Vector2::zeros(),
    };
    let field = hand();
    field.validate()?;

    let mut samples = Vec::new();
    let (mut wall_took, mut wall_gave, mut hand_in, mut hand_out) = (0.0, 0.0, 0.0, 0.0);
    let released = match field {
        ForceField::Push {
            start,
            rise,
            hold,
            fall,
            ..
        } => start + rise + hold + fall,
        _ => 0.0,
    };
    let mut stored = None;
    let steps = (DURATION * rate).round() as usize;
    for k_tick in 0..steps {
        let t = k_tick as f64 * dt;
        let s = plant.state();
        let theta = Vector2::new(
            encoder.angle::<f64>(encoder.counts(s.theta[0])?),
            encoder.angle::<f64>(encoder.counts(s.theta[1])?),
        );
        let measured = if k_tick == 0 {
            observer.reset_to(theta, Vector2::zeros())?;
            JointState {
                theta,
                omega: Vector2::zeros(),
            }
        } else {
            observer.update(theta)?
        };
        // The wall as the controller sees it: a spring only while the measured P is behind
        // the plane.
        let seen = model.forward_kinematics(measured.theta, asm)?;
        let inside = (surface.p - seen.p).dot(&NORMAL) > 0.0;
        wall.set_stiffness(if inside { spring } else { zero })?;
        let tau = wall.step(&measured, &surface, Vector2::zeros())?.torque;
        let f_hand = field.at(t, s.p, Vector2::zeros());

        // Ground truth: the motors' force at P and P's velocity on the plant's configuration.
        let truth = model.forward_kinematics(Vector2::new(s.theta[0], s.theta[1]), asm)?;
        let f_motor = model
            .jacobian(&truth)?
            .transpose()
            .try_inverse()
            .map_or(Vector2::zeros(), |m| m * tau);
        let depth = (surface.p - s.p).dot(&NORMAL);
        samples.push(Sample {
            t,
            depth,
            force: f_motor.dot(&NORMAL),
            hand: f_hand.dot(&-NORMAL),
        });

        plant.set_torque(tau);
        plant.set_external_force(f_hand);
        plant.advance(substeps);
        // Work over the tick, exactly: torque and force are held, so the motors do τᵀ Δθ_a
        // (the wall's work, by virtual work) and the hand Fᵀ Δp.
        let after = plant.state();
        let w_motor = tau.dot(&Vector2::new(
            after.theta[0] - s.theta[0],
            after.theta[1] - s.theta[1],
        ));
        if w_motor < 0.0 {
            wall_took -= w_motor;
        } else {
            wall_gave += w_motor;
        }
        let w_hand = f_hand.dot(&(after.p - s.p));
        if w_hand > 0.0 {
            hand_in += w_hand;
        } else {
            hand_out -= w_hand;
        }
        // The hand has let go and P is out of the wall: what the rig carries away now is
        // what the wall gave back; the contact is over.
        let out_depth = (surface.p - after.p).dot(&NORMAL);
        let done = after.time >= released && out_depth <= 0.0;
        if done || k_tick + 1 == steps {
            let qa = model.forward_kinematics(Vector2::new(after.theta[0], after.theta[1]), asm)?;
            let w = Vector2::new(after.omega[0], after.omega[1]);
            let kinetic = 0.5 * w.dot(&(model.reduced_model(&qa, w)?.ma * w));
            stored = Some(kinetic + 0.5 * k * out_depth.max(0.0).powi(2));
        }
        if done {
            break;
        }
    }
    let (mut sfd, mut sdd) = (0.0, 0.0);
    for s in samples.iter().filter(|s| s.depth > 0.0) {
        sfd += s.force * s.depth;
        sdd += s.depth * s.depth;
    }
    let peak_depth = samples.iter().map(|s| s.depth).fold(0.0, f64::max);
    Ok(Outcome {
        samples,
        rendered: if sdd > 0.0 { sfd / sdd } else { f64::NAN },
        peak_depth,
        hand_in,
        returned: hand_out + stored.unwrap_or(0.0),
        wall_took,
        wall_gave,
    })
}

/// The motors' viscous friction seen at P along the wall's normal, N s/m:
/// `nᵀ J⁻ᵀ B J⁻¹ n` at the wall.
fn task_damping() -> Result<f64, SimError> {
    let model = FiveBar::new(rig())?;
    let q = model.ik_configuration(Vector2::new(0.0, WALL_Y), WorkingMode::OUTWARD)?;
    let ji = model.inverse_jacobian(&q)?;
    let b = Matrix2::from_diagonal(&rig().viscous);
    let jn = ji * NORMAL;
    Ok(jn.dot(&(b * jn)))
}

fn main() -> ExitCode {
    match report() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("haptic: {e}");
            ExitCode::FAILURE
        }
    }
}

fn report() -> Result<(), SimError> {
    let rates = [400.0, 1000.0];
    println!(
        "Virtual wall at y = {WALL_Y} m, a hand pushing up to {HAND_PEAK} N into it and letting go; \
         default rig, motor viscous friction {VISCOUS} N m s/rad"
    );
    println!(
        "{:>7} {:>8} {:>9} {:>9} {:>9} {:>9} {:>10} {:>10} {:>8}",
        "rate",
        "K N/m",
        "rendered",
        "peak mm",
        "hand mJ",
        "back mJ",
        "wall took",
        "wall gave",
        "passive"
    );
    let mut csv = String::from("rate_hz,k_wall,t,penetration_m,force_n,hand_n\n");
    for &rate in &rates {
        let o = run(rate, K_TABLE)?;
        println!(
            "{:>4} Hz {:>8.0} {:>9.1} {:>9.3} {:>9.3} {:>9.3} {:>10.3} {:>10.3} {:>8}",
            rate,
            K_TABLE,
            o.rendered,
            o.peak_depth * 1e3,
            o.hand_in * 1e3,
            o.returned * 1e3,
            o.wall_took * 1e3,
            o.wall_gave * 1e3,
            if o.passive() { "yes" } else { "no" }
        );
        for s in &o.samples {
            csv.push_str(&format!(
                "{rate},{K_TABLE},{:.6},{:.9},{:.6},{:.6}\n",
                s.t, s.depth, s.force, s.hand
            ));
        }
    }

    let b = task_damping()?;
    println!("\nLargest passive K_wall (sweep from 50 N/m, 8 steps a decade; back <= hand):");
    let sweep: Vec<f64> = (0..=24)
        .map(|i| 50.0 * 10f64.powf(f64::from(i) / 8.0))
        .collect();
    for &rate in &rates {
        let mut best = None;
        let mut first_active = String::from("none up to the end of the sweep");
        for &k in &sweep {
            // A run that fails (the rig thrown past its workspace) is not passive either.
            match run(rate, k) {
                Ok(o) if o.passive() => best = Some(k),
                Ok(o) => {
                    first_active = format!(
                        "{k:.0} N/m gives back {:.3} mJ of {:.3} mJ",
                        o.returned * 1e3,
                        o.hand_in * 1e3
                    );
                    break;
                }
                Err(e) => {
                    first_active = format!("{k:.0} N/m fails: {e}");
                    break;
                }
            }
        }
        let best = best.map_or("none".to_string(), |k| format!("{k:.0} N/m"));
        println!(
            "{rate:>4} Hz: {best:>9}; next: {first_active}; sampled-spring bound 2 b / T = {:.0} N/m",
            2.0 * b * rate
        );
    }
    println!("(b = {b:.3} N s/m: the motors' viscous friction at P along the normal)");

    let path = "runs/haptic.csv";
    fs::create_dir_all("runs")
        .and_then(|()| fs::write(path, csv.as_bytes()))
        .map_err(|e| SimError::Log {
            path: path.into(),
            source: e.into(),
        })?;
    println!("\nforce/penetration samples of the table's runs: {path}");
    Ok(())
}

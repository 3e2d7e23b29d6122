//! The model from data, end to end: a rig that is not what its nominal model says (an
//! unknown payload at P, heavier distal links, unknown friction at both motors) runs a
//! designed excitation under computed torque on its nominal model; its base parameters are
//! identified from the run's log; the identified model is checked on a run it was not fitted
//! to (the torques of the paper's circle); and the circle is tracked on that plant by
//! computed torque on the nominal, identified and exact models, with integral action,
//! adaptively, and by PD and PID.
//!
//! `cargo run --release --example identify`

use std::ops::ControlFlow;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};

use fivebar_sim::fivebar_core::nalgebra::Vector2;
use fivebar_sim::fivebar_core::{Assembly, BaseSet, BaseVector, FiveBar, Params, WorkingMode};
use fivebar_sim::fivebar_fit::{ExcitationOptions, IdentifyOptions, design_excitation};
use fivebar_sim::{
    ControllerSpec, RunResult, Scenario, Series, SimError, TrajectorySpec, identify_log, run_with,
};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;

/// The plant's payload at P, kg (unknown to the model).
const PAYLOAD: f64 = 0.18;
/// Factor on the mass and inertia of the distal links 2 and 4 of the plant.
const DISTAL: f64 = 1.2;
/// The plant's viscous friction at both motors, N m s/rad.
const VISCOUS: f64 = 0.01;
/// The plant's Coulomb friction at both motors, N m.
const COULOMB: f64 = 0.02;
/// Length of the excitation, s.
const EXCITATION_S: f64 = fivebar_sim::fivebar_fit::EXCITATION_DURATION;
/// Singularity margin of the excitation, four times the design's default. Near a type II
/// singularity the torque a motion needs grows without bound: at the default margin the
/// path, within 60 % of the limit on the nominal model, saturates the heavier plant there,
/// and the equations of those instants (a few % of the run) hold most of the residual.
const EXCITATION_MARGIN: f64 = 0.2;
/// Seed of the excitation design.
const SEED: u64 = 0;
/// Full-speed turns of the circle scored per run (one more settles first).
const SCORED_TURNS: u32 = 8;
/// Scored turns of the longer adaptive run that shows the learning over time.
const ADAPTIVE_TURNS: u32 = 20;
/// The adaptive law is compared with exact-model computed torque from this time on, s.
const LEARNT_AFTER: f64 = 10.0;

static STOP: AtomicBool = AtomicBool::new(false);

/// The plant: the default rig with the payload, the heavier distal links and the friction.
fn plant() -> Params<f64> {
    let mut p = Params::default_rig();
    p.payload = PAYLOAD;
    for i in [1, 3] {
        p.links[i].mass *= DISTAL;
        p.links[i].inertia *= DISTAL;
    }
    p.viscous = Vector2::repeat(VISCOUS);
    p.coulomb = Vector2::repeat(COULOMB);
    p
}

fn bar(len: u64, message: &'static str) -> ProgressBar {
    // Draws on stderr only when it is a terminal, so piped output is just the tables.
    let b = ProgressBar::new(len).with_message(message);
    if let Ok(style) =
        ProgressStyle::with_template("{msg:<28} [{bar:32}] {percent:>3} % (eta {eta})")
    {
        b.set_style(style.progress_chars("=> "));
    }
    b
}

/// Runs `s`, ticking `progress` once per control tick; Ctrl-C stops it (its log still reads).
fn simulate(
    s: &Scenario,
    log: Option<&std::path::Path>,
    progress: &ProgressBar,
) -> Result<RunResult, SimError> {
    run_with(s, log, &mut |_| {
        progress.inc(1);
        if STOP.load(Ordering::SeqCst) {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    })
}

/// Relative RMS of the torque a model with base parameters `phi` predicts for the run
/// `series` against the torques it applied, over `[start, end]` s. Each held torque
/// `τ[k]` is compared with the model's torque at the middle of its interval: the state
/// there (the mean of the ends) and the mean acceleration over it, `(ω[k+1] - ω[k]) / h`.
/// The states are the record's true ones, so the figure measures the model, not a rate
/// estimator.
fn prediction_error(
    series: &Series,
    rig: &FiveBar<f64>,
    set: BaseSet,
    phi: &BaseVector<f64>,
    window: (f64, f64),
) -> Result<f64, SimError> {
    let start = Vector2::new(series.p_x[0], series.p_y[0]);
    let assembly = rig
        .ik_configuration(start, WorkingMode::OUTWARD)?
        .assembly();
    let (mut num, mut den) = (0.0, 0.0);
    for k in 0..series.len().saturating_sub(1) {
        let t = series.t[k];
        if t < window.0 || t > window.1 {
            continue;
        }
        let h = series.t[k + 1] - t;
        let th = |i: usize| Vector2::new(series.theta1[i], series.theta3[i]);
        let om = |i: usize| Vector2::new(series.omega1[i], series.omega3[i]);
        let q = rig.forward_kinematics((th(k) + th(k + 1)) * 0.5, assembly)?;
        let y = rig.base_regressor(set, &q, (om(k) + om(k + 1)) * 0.5, (om(k + 1) - om(k)) / h)?;
        let predicted = y * phi;
        let applied = Vector2::new(series.tau1[k], series.tau3[k]);
        num += (predicted - applied).norm_squared();
        den += applied.norm_squared();
    }
    Ok((num / den).sqrt())
}

fn main() -> ExitCode {
    let _ = ctrlc::set_handler(|| STOP.store(true, Ordering::SeqCst));
    match body() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{e}");
            ExitCode::FAILURE
        }
    }
}

fn body() -> Result<(), Box<dyn std::error::Error>> {
    let nominal = Params::default_rig();
    let plant = plant();
    let nominal_rig = FiveBar::new(nominal)?;
    let plant_rig = FiveBar::new(plant)?;
    let assembly = Assembly::default();
    let limit = 1.0;

    // 1. The excitation, designed on what is known: the nominal model.
    eprintln!("designing the excitation on the nominal model ...");
    let excitation = design_excitation(
        &nominal_rig,
        EXCITATION_S,
        limit,
        WorkingMode::OUTWARD,
        assembly,
        SEED,
        &ExcitationOptions {
            margin: EXCITATION_MARGIN,
            ..ExcitationOptions::default()
        },
    )?;

    // 2. Run it on the plant. Computed torque on the nominal model rather than PD: PD's
    // rates are differenced counts (its tuning), so its torque carries Kd times the
    // quantisation of the rate, about 0.27 N m of chatter at 32,000 counts and 400 Hz,
    // which is noise on every equation; computed torque reads a 100 Hz observer and its
    // feedback absorbs the model's error at wn = 50 rad/s.
    let dir = PathBuf::from("runs");
    std::fs::create_dir_all(&dir)?;
    let log = dir.join("identify-excitation.mcap");
    let mut run = Scenario::circle(ControllerSpec::COMPUTED_TORQUE, SCORED_TURNS).with_trajectory(
        TrajectorySpec::Excitation {
            series: *excitation.series(),
            assembly,
        },
    );
    run.plant = plant;
    run.model = nominal;
    let progress = bar(run.steps() as u64, "excitation on the plant");
    let excited = simulate(&run, Some(&log), &progress)?;
    progress.finish_and_clear();

    // 3. Identify from the log, as from a real rig's.
    let bytes = std::fs::read(&log)?;
    let id = identify_log(
        &bytes,
        &nominal_rig,
        assembly,
        true,
        &IdentifyOptions::default(),
    )?;
    let truth = plant_rig.base_parameters(id.base_set);
    println!(
        "Plant: the default rig with {PAYLOAD} kg at P, distal links +{:.0} % mass and inertia, \
         viscous {VISCOUS} N m s/rad and Coulomb {COULOMB} N m at both motors.\nModel: the \
         nominal default rig. Excitation: {EXCITATION_S} s designed on the model (seed {SEED}, \
         {limit} N m, singularity margin {EXCITATION_MARGIN}),\ntracked by CT on the model (RMS error {:.3} mm, peak torque {:.3} N m, \
         saturated {:.1} %); identified from {} with friction, 32,000-count encoders.\n",
        100.0 * (DISTAL - 1.0),
        excited.summary.rms_error_mm,
        excited.summary.peak_torque,
        100.0 * excited.summary.saturation_fraction,
        log.display()
    );
    println!(
        "| base parameter | identified ± std | plant's true value | relative error | within 2 % | within 3 std | note |"
    );
    println!("|---|---|---|---|---|---|---|");
    let mut all_pass = true;
    for (i, name) in id.base_names.iter().enumerate() {
        let (value, std, want) = (id.base_parameters[i], id.std[i], truth[i]);
        let err = (value - want) / want.abs();
        let within2 = err.abs() <= 0.02;
        let within3 = (value - want).abs() <= 3.0 * std;
        // Weakly excited: the data pin it no better than 2 % at three standard deviations.
        let weak = 3.0 * std > 0.02 * want.abs();
        all_pass &= within2 || (weak && within3);
        println!(
            "| {name} | {value:.5e} ± {std:.1e} | {want:.5e} | {:+.2} % | {} | {} | {} |",
            100.0 * err,
            if within2 { "yes" } else { "no" },
            if within3 { "yes" } else { "no" },
            if weak {
                "weakly excited (3 std > 2 %)"
            } else {
                ""
            }
        );
    }
    println!(
        "\nRelative residual {:.2e}; residual std {:.2e} / {:.2e} N m (A / C); condition number \
         {:.1}; {} samples.",
        id.relative_residual, id.residual_std[0], id.residual_std[1], id.condition, id.samples_used
    );
    println!(
        "Target (each within 2 %, or 3 std where weakly excited): {}.",
        if all_pass { "met" } else { "NOT met" }
    );
    let identified = match &id.model {
        Ok(rig) => Some(*rig.params()),
        Err(e) => {
            println!("No physically consistent rig has these base parameters: {e}.");
            None
        }
    };

    // 4. The paper's circle on the plant, every law (in parallel; each run is deterministic).
    let mut laws: Vec<(&str, ControllerSpec, Params<f64>)> = vec![
        ("CT, exact model", ControllerSpec::COMPUTED_TORQUE, plant),
        (
            "CT, nominal model",
            ControllerSpec::COMPUTED_TORQUE,
            nominal,
        ),
    ];
    if let Some(p) = identified {
        laws.push(("CT, identified model", ControllerSpec::COMPUTED_TORQUE, p));
    }
    laws.extend([
        (
            "CT+I, nominal model",
            ControllerSpec::COMPUTED_TORQUE_INTEGRAL,
            nominal,
        ),
        (
            "Adaptive CT, nominal prior",
            ControllerSpec::ADAPTIVE,
            nominal,
        ),
        ("PD", ControllerSpec::PD, nominal),
        ("PID", ControllerSpec::PID, nominal),
    ]);
    let mut scenarios: Vec<Scenario> = laws
        .iter()
        .map(|(_, c, model)| Scenario {
            plant,
            model: *model,
            ..Scenario::circle(*c, SCORED_TURNS)
        })
        .collect();
    scenarios.push(Scenario {
        plant,
        model: nominal,
        ..Scenario::circle(ControllerSpec::ADAPTIVE, ADAPTIVE_TURNS)
    });
    let ticks: usize = scenarios.iter().map(Scenario::steps).sum();
    let progress = bar(ticks as u64, "circle runs on the plant");
    let results: Vec<RunResult> = scenarios
        .par_iter()
        .map(|s| simulate(s, None, &progress))
        .collect::<Result<_, _>>()?;
    progress.finish_and_clear();
    let (long, results) = results.split_last().ok_or("no runs")?;

    // 5. The identified model's torques on the nominal CT circle, a run it was not fitted to.
    let circle = &results[1];
    let window = (circle.summary.window.start, circle.summary.window.end);
    let phi: BaseVector<f64> = BaseVector::from_iterator(
        id.base_parameters
            .iter()
            .copied()
            .chain(std::iter::repeat(0.0)),
    );
    let predicted = prediction_error(&circle.series, &nominal_rig, id.base_set, &phi, window)?;
    let floor = prediction_error(&circle.series, &nominal_rig, id.base_set, &truth, window)?;
    let prior = nominal_rig.base_parameters(id.base_set);
    let before = prediction_error(&circle.series, &nominal_rig, id.base_set, &prior, window)?;
    println!(
        "\nTorque prediction on the paper's circle (the nominal-CT run below, not used for the \
         fit; t = {:.2}..{:.2} s),\nrelative RMS of predicted - applied torque: identified model \
         {:.2} % (target 2 %), the plant's true parameters {:.2} %, nominal model {:.2} %.",
        window.0,
        window.1,
        100.0 * predicted,
        100.0 * floor,
        100.0 * before
    );

    println!(
        "\nThe paper's circle (0.1 m, 0.3142 m/s) on the plant, {SCORED_TURNS} scored turns, \
         t = {:.3}..{:.3} s; 400 Hz, 32,000 counts/rev, 1 N m.\n",
        window.0, window.1
    );
    println!(
        "| controller | model | gains | RMS error (mm) | max error (mm) | peak torque (N m) | saturated |"
    );
    println!("|---|---|---|---|---|---|---|");
    for ((name, c, _), r) in laws.iter().zip(results) {
        let m = &r.summary;
        println!(
            "| {} | {} | {} | {:.4} | {:.4} | {:.3} | {:.1} % |",
            c.name(),
            name.split_once(", ").map_or("none", |x| x.1),
            c,
            m.rms_error_mm,
            m.max_error_mm,
            m.peak_torque,
            100.0 * m.saturation_fraction
        );
    }
    let rms = |name: &str| {
        laws.iter()
            .position(|l| l.0 == name)
            .map(|i| results[i].summary.rms_error_mm)
    };
    let exact = rms("CT, exact model").unwrap_or(f64::NAN);
    if let (Some(idc), Some(pid)) = (rms("CT, identified model"), rms("PID")) {
        println!(
            "\nIdentified CT / exact CT RMS error: {:.2}x (target <= 1.5x); identified CT / PID: \
             {:.2}x (target < 1).",
            idc / exact,
            idc / pid
        );
    }

    // 6. How long the adaptive law takes: its error per second of a longer run.
    let s = &long.series;
    let per_second: Vec<String> = (0..s.t.last().map_or(0, |t| t.ceil() as usize))
        .filter_map(|sec| {
            let e: Vec<f64> =
                s.t.iter()
                    .zip(&s.error)
                    .filter(|(t, _)| **t >= sec as f64 && **t < sec as f64 + 1.0)
                    .map(|(_, e)| *e)
                    .collect();
            (!e.is_empty()).then(|| {
                let r = (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt();
                format!("{:.4}", 1e3 * r)
            })
        })
        .collect();
    let end = long.summary.window.end;
    let late: Vec<f64> =
        s.t.iter()
            .zip(&s.error)
            .filter(|(t, _)| **t >= LEARNT_AFTER && **t <= end)
            .map(|(_, e)| *e)
            .collect();
    let late_rms = 1e3 * (late.iter().map(|x| x * x).sum::<f64>() / late.len() as f64).sqrt();
    println!(
        "\nAdaptive CT (nominal prior) over {ADAPTIVE_TURNS} scored turns: RMS error (mm) per \
         second of the run, from t = 0:\n  {}",
        per_second.join(" ")
    );
    println!(
        "  over t = {LEARNT_AFTER:.0}..{end:.2} s: {late_rms:.4} mm, {:.2}x exact-model CT \
         (target <= 2x).",
        late_rms / exact
    );
    Ok(())
}

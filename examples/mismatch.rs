//! The mismatch study: how the tuned PD, PD with an integral term, computed torque
//! (ωn = 50 and 100 rad/s), computed torque with integral action and adaptive computed
//! torque hold up on the paper's circle when the plant is not what the controller's model
//! says (unknown payload, heavier links, unknown friction), and when the sensors or the
//! control rate change; and what identifying the plant first buys. Each row is one change
//! from the paper's experiment on the default rig; the model is always the nominal rig,
//! except in the identified-CT column: there that row's plant (with that row's sensors and
//! rates) first runs an excitation designed on the nominal model, its base parameters are
//! identified from the run, and computed torque runs on the identified model.
//!
//! The cases run in parallel over the local cores; each is deterministic and the results
//! are collected in order, so the table is that of a serial run.
//!
//! `cargo run --release --example mismatch`

use std::ops::ControlFlow;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};

use fivebar_sim::fivebar_core::{
    Assembly, BaseVector, FiveBar, FourierSeries, Params, WorkingMode,
};
use fivebar_sim::fivebar_fit::{ExcitationOptions, IdentifyOptions, design_excitation};
use fivebar_sim::{
    ControllerSpec, CtGains, Scenario, SimError, TrajectorySpec, identify_series, run_with,
};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;

/// Full-speed turns scored per run (one more settles first).
const SCORED_TURNS: u32 = 5;

/// Scales the mass and inertia of the given links (1-based) of the plant.
fn heavier(p: &mut Params<f64>, links: &[usize], factor: f64) {
    for &i in links {
        p.links[i - 1].mass *= factor;
        p.links[i - 1].inertia *= factor;
    }
}

type Change = fn(&mut Scenario);

fn cases() -> Vec<(&'static str, Change)> {
    vec![
        ("exact model (the paper's experiment)", |_| {}),
        ("payload 0.1 kg at P, unknown", |s| s.plant.payload = 0.1),
        ("payload 0.2 kg at P, unknown", |s| s.plant.payload = 0.2),
        ("distal links 2, 4 +20 % mass and inertia", |s| {
            heavier(&mut s.plant, &[2, 4], 1.2)
        }),
        ("all links +20 %", |s| {
            heavier(&mut s.plant, &[1, 2, 3, 4], 1.2)
        }),
        ("all links -20 %", |s| {
            heavier(&mut s.plant, &[1, 2, 3, 4], 0.8)
        }),
        ("payload 0.2 kg + distal links +20 %", |s| {
            s.plant.payload = 0.2;
            heavier(&mut s.plant, &[2, 4], 1.2);
        }),
        ("viscous friction 0.02 N m s/rad, unknown", |s| {
            s.plant.viscous = [0.02, 0.02].into()
        }),
        ("Coulomb friction 0.03 N m, unknown", |s| {
            s.plant.coulomb = [0.03, 0.03].into()
        }),
        ("encoders 4,096 counts/rev", |s| s.encoder_counts = 4096),
        ("encoders 8,192 counts/rev", |s| s.encoder_counts = 8192),
        ("encoders exact (no quantization)", |s| s.encoder_counts = 0),
        ("control at 200 Hz", |s| {
            s.control_rate = 200.0;
            s.substeps = 10;
        }),
        ("control at 1 kHz", |s| {
            s.control_rate = 1000.0;
            s.substeps = 2;
        }),
    ]
}

/// Length of the excitation each row's plant runs before identification, s.
const EXCITATION_S: f64 = 20.0;
/// Its singularity margin, as in the identify example: at the design's default the path
/// saturates the heavier plants near a type II singularity, which spoils the fit.
const EXCITATION_MARGIN: f64 = 0.2;

static STOP: AtomicBool = AtomicBool::new(false);

/// What a column runs: a law on the nominal model, or identification then CT.
#[derive(Clone, Copy)]
enum Column {
    Law(ControllerSpec),
    Identified,
}

fn stop_flow() -> ControlFlow<()> {
    if STOP.load(Ordering::SeqCst) {
        ControlFlow::Break(())
    } else {
        ControlFlow::Continue(())
    }
}

/// Excites the plant of `s` (its sensors and rates too) with `series` under CT on the
/// nominal model, identifies the base parameters with friction, and returns `s` with the
/// identified rig as its model.
fn identified(s: &Scenario, series: FourierSeries<f64>) -> Result<Scenario, String> {
    let assembly = Assembly::default();
    let mut excite = s.with_trajectory(TrajectorySpec::Excitation { series, assembly });
    excite.controller = ControllerSpec::COMPUTED_TORQUE;
    excite.velocity = fivebar_sim::VelocityEstimate::tuned_for(&excite.controller);
    let run = run_with(&excite, None, &mut |_| stop_flow()).map_err(|e| match e {
        SimError::Aborted { .. } => "stopped".to_string(),
        e => format!("excitation failed: {e}"),
    })?;
    let nominal = FiveBar::new(s.model).map_err(|e| e.to_string())?;
    let id = identify_series(
        &run.series,
        &nominal,
        assembly,
        true,
        &IdentifyOptions::default(),
    )
    .map_err(|e| format!("identification failed: {e}"))?;
    // A plant without friction comes out with friction estimates a little either side of
    // zero; no rig has a negative one, so those are set to zero before the rig is built.
    let friction = id.base_set.index("FV1").unwrap_or(usize::MAX);
    let mut phi = BaseVector::zeros();
    for (i, (x, v)) in phi.iter_mut().zip(&id.base_parameters).enumerate() {
        *x = if i >= friction { v.max(0.0) } else { *v };
    }
    let rig = FiveBar::from_base_parameters(&nominal, id.base_set, &phi)
        .map_err(|e| format!("no consistent rig: {e}"))?;
    Ok(Scenario {
        model: *rig.params(),
        ..*s
    })
}

/// One cell: the circle on case `change` under `column`.
fn cell(change: Change, column: Column, series: FourierSeries<f64>) -> Result<String, ()> {
    let controller = match column {
        Column::Law(c) => c,
        Column::Identified => ControllerSpec::COMPUTED_TORQUE,
    };
    let mut s = Scenario::circle(controller, SCORED_TURNS);
    change(&mut s);
    if let Column::Identified = column {
        s = match identified(&s, series) {
            Ok(s) => s,
            Err(e) if e == "stopped" => return Err(()),
            Err(e) => return Ok(e),
        };
    }
    Ok(match run_with(&s, None, &mut |_| stop_flow()) {
        Ok(r) => {
            let m = r.summary;
            let sat = match m.saturation_fraction {
                0.0 => String::new(),
                f if f < 0.005 => ", sat <1 %".into(),
                f => format!(", sat {:.0} %", 100.0 * f),
            };
            format!("{:.4} ({:.2} N m{sat})", m.rms_error_mm, m.peak_torque)
        }
        Err(SimError::Aborted { .. }) => return Err(()),
        Err(e) => format!("failed: {e}"),
    })
}

fn main() -> ExitCode {
    let _ = ctrlc::set_handler(|| STOP.store(true, Ordering::SeqCst));
    let columns = [
        ("PD", Column::Law(ControllerSpec::PD)),
        ("PID", Column::Law(ControllerSpec::PID)),
        ("CT wn 50", Column::Law(ControllerSpec::COMPUTED_TORQUE)),
        (
            "CT wn 100",
            Column::Law(ControllerSpec::ComputedTorque(CtGains {
                natural_frequency: 100.0,
                damping: 1.0,
            })),
        ),
        (
            "CT+I",
            Column::Law(ControllerSpec::COMPUTED_TORQUE_INTEGRAL),
        ),
        ("Adaptive CT", Column::Law(ControllerSpec::ADAPTIVE)),
        ("identified CT", Column::Identified),
    ];
    // One excitation for every row: it is designed on what is known, the nominal model.
    let nominal = Scenario::circle(ControllerSpec::COMPUTED_TORQUE, SCORED_TURNS);
    let series = match FiveBar::new(nominal.model)
        .map_err(|e| e.to_string())
        .and_then(|rig| {
            design_excitation(
                &rig,
                EXCITATION_S,
                nominal.torque_limit,
                WorkingMode::OUTWARD,
                Assembly::default(),
                0,
                &ExcitationOptions {
                    margin: EXCITATION_MARGIN,
                    ..ExcitationOptions::default()
                },
            )
            .map_err(|e| e.to_string())
        }) {
        Ok(t) => *t.series(),
        Err(e) => {
            eprintln!("cannot design the excitation: {e}");
            return ExitCode::FAILURE;
        }
    };
    let cases = cases();
    let jobs: Vec<(Change, Column)> = cases
        .iter()
        .flat_map(|(_, change)| columns.iter().map(move |(_, c)| (*change, *c)))
        .collect();
    let bar = ProgressBar::new(jobs.len() as u64);
    if let Ok(style) = ProgressStyle::with_template("runs [{bar:40}] {pos}/{len} (eta {eta})") {
        bar.set_style(style.progress_chars("=> "));
    }
    let cells: Result<Vec<String>, ()> = jobs
        .par_iter()
        .map(|(change, column)| {
            let c = cell(*change, *column, series);
            bar.inc(1);
            c
        })
        .collect();
    bar.finish_and_clear();
    let Ok(cells) = cells else {
        eprintln!("stopped");
        return ExitCode::FAILURE;
    };
    println!(
        "Mismatch study: the paper's circle on the default rig, {SCORED_TURNS} scored turns; \
         each row changes one thing from the\nexact-model experiment (400 Hz, 32,000 counts/rev, \
         1 N m). The controllers' model is always the nominal rig, except for identified CT:\n\
         that row's plant, sensors and rates first run a {EXCITATION_S} s excitation designed on \
         the nominal model (singularity margin\n{EXCITATION_MARGIN}) under CT wn 50 on it, the \
         base parameters with friction are identified from the run (a negative friction\nset to \
         0), and CT wn 50 runs on the identified rig. Cells: RMS tracking error of P in mm (peak \
         torque; fraction\nof ticks saturated if any).\n"
    );
    print!("| plant or setting |");
    for (name, _) in &columns {
        print!(" {name} |");
    }
    println!();
    println!("|---|{}", "---|".repeat(columns.len()));
    for ((name, _), row) in cases.iter().zip(cells.chunks(columns.len())) {
        println!("| {name} | {} |", row.join(" | "));
    }
    println!(
        "\nGains as in the circle example: PD Kp 900, Kd 3.5 (difference); PID Kp 800, Kd 3, Ki 20,000; CT \
         zeta 1 with a 100 Hz observer;\nCT+I a triple pole at 50 rad/s; adaptive CT wn 50, zeta 1, \
         the nominal rig as its prior."
    );
    ExitCode::SUCCESS
}

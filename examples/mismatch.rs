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
//! The rows, columns and identification are `fivebar_sim::mismatch`'s, which the tests that
//! pin this table (`crates/fivebar-sim/tests/pinned.rs`) run too.
//!
//! `cargo run --release --example mismatch`

use std::ops::ControlFlow;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};

use fivebar_sim::fivebar_core::FourierSeries;
use fivebar_sim::mismatch::{
    Change, Column, EXCITATION_MARGIN, EXCITATION_S, MismatchError, SCORED_TURNS, columns,
    excitation, identified, rows, scenario,
};
use fivebar_sim::{ControllerSpec, SimError, run_with};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;

static STOP: AtomicBool = AtomicBool::new(false);

fn stop_flow() -> ControlFlow<()> {
    if STOP.load(Ordering::SeqCst) {
        ControlFlow::Break(())
    } else {
        ControlFlow::Continue(())
    }
}

/// One cell: the circle on case `change` under `column`; `Err` when stopped.
fn cell(change: Change, column: Column, series: FourierSeries<f64>) -> Result<String, ()> {
    let s = match column {
        Column::Law(c) => scenario(change, c),
        Column::Identified => {
            let s = scenario(change, ControllerSpec::COMPUTED_TORQUE);
            match identified(&s, series, &mut |_| stop_flow()) {
                Ok(s) => s,
                Err(MismatchError::Excitation(SimError::Aborted { .. })) => return Err(()),
                Err(e) => return Ok(e.to_string()),
            }
        }
    };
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
    let columns = columns();
    // One excitation for every row: it is designed on what is known, the nominal model.
    let series = match excitation() {
        Ok(series) => series,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::FAILURE;
        }
    };
    let cases = rows();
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
         zeta 1 with a 100 Hz observer;\nCT+I {}; adaptive CT {}, the nominal rig as its prior.",
        ControllerSpec::COMPUTED_TORQUE_INTEGRAL,
        ControllerSpec::ADAPTIVE
    );
    ExitCode::SUCCESS
}

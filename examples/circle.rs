//! The paper's experiment: the 0.1 m circle at 0.3142 m/s on the default rig, 400 Hz
//! control, 1 N m motors, 32,000-count encoders, tracked by the tuned PD, PD with an
//! integral term, and the W-based computed-torque law with an exact model, on the rapier2d
//! plant. Prints the table and writes one MCAP log per run under `runs/`.
//!
//! `cargo run --release --example circle`

use std::io::{IsTerminal, Write};
use std::ops::ControlFlow;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use fivebar_sim::{ControllerSpec, Scenario, SimError, VelocityEstimate, run_with};

/// Full-speed turns scored per run (one more settles first): about 10 s simulated a run.
const SCORED_TURNS: u32 = 8;

fn rates(v: &VelocityEstimate) -> String {
    match *v {
        VelocityEstimate::Observer { bandwidth_hz } => format!("observer {bandwidth_hz} Hz"),
        VelocityEstimate::Difference => "difference".into(),
        VelocityEstimate::Exact => "exact".into(),
    }
}

fn main() -> ExitCode {
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        // Without a handler Ctrl-C still ends the program; the chunks written so far read.
        let _ = ctrlc::set_handler(move || stop.store(true, Ordering::SeqCst));
    }
    let dir = PathBuf::from("runs");
    if let Err(e) = std::fs::create_dir_all(&dir) {
        eprintln!("cannot create {}: {e}", dir.display());
        return ExitCode::FAILURE;
    }
    let controllers = [
        ("pd", ControllerSpec::PD),
        ("pid", ControllerSpec::PID),
        ("ct", ControllerSpec::COMPUTED_TORQUE),
    ];
    // Progress goes to a terminal only, so that piped output is just the table.
    let tty = std::io::stderr().is_terminal();
    let mut rows = Vec::new();
    for (file, controller) in controllers {
        let scenario = Scenario::circle(controller, SCORED_TURNS);
        let log = dir.join(format!("circle-{file}.mcap"));
        let started = Instant::now();
        let mut shown = -1.0;
        let result = run_with(&scenario, Some(&log), &mut |p| {
            if tty && p.time - shown >= 0.5 {
                shown = p.time;
                eprint!(
                    "\r{:<4} {:5.1} / {:.1} s simulated",
                    controller.name(),
                    p.time,
                    p.duration
                );
                let _ = std::io::stderr().flush();
            }
            if stop.load(Ordering::SeqCst) {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        });
        let wall = started.elapsed().as_secs_f64();
        if tty {
            eprint!("\r{:60}\r", "");
        }
        match result {
            Ok(r) => rows.push((controller, scenario, r.summary, wall, log)),
            Err(SimError::Aborted { time }) => {
                eprintln!(
                    "stopped at t = {time:.2} s; the log {} is closed and readable",
                    log.display()
                );
                return ExitCode::FAILURE;
            }
            Err(e) => {
                eprintln!("{} run failed: {e}", controller.name());
                return ExitCode::FAILURE;
            }
        }
    }

    let first = &rows[0].1;
    println!(
        "Paper's circle (0.1 m, 0.3142 m/s) on the default rig, exact model; control {} Hz, \
         physics {} Hz x {} rapier substeps, encoders {} counts/rev, limit {} N m.",
        first.control_rate,
        first.control_rate * f64::from(first.substeps),
        first.solver_iterations,
        first.encoder_counts,
        first.torque_limit
    );
    println!(
        "Scored over {SCORED_TURNS} full-speed turns, t = {:.3}..{:.3} s (after the 0.5 s ramp \
         from rest and one settling turn).\n",
        rows[0].2.window.start, rows[0].2.window.end
    );
    println!(
        "| controller | gains | rates from | RMS error (mm) | max error (mm) | peak torque (N m) | saturated |"
    );
    println!("|---|---|---|---|---|---|---|");
    for (c, s, m, _, _) in &rows {
        println!(
            "| {} | {} | {} | {:.4} | {:.4} | {:.3} | {:.1} % |",
            c.name(),
            c,
            rates(&s.velocity),
            m.rms_error_mm,
            m.max_error_mm,
            m.peak_torque,
            100.0 * m.saturation_fraction
        );
    }
    let pd = rows[0].2.rms_error_mm;
    let ct = rows[2].2.rms_error_mm;
    println!("\nPD / CT RMS error: {:.1}x.", pd / ct);
    println!(
        "Largest loop-closure gap at P: {:.1e} m.",
        rows.iter().map(|r| r.2.max_gap).fold(0.0, f64::max)
    );
    println!("\nGains, tuned on this plant (`cargo run -p fivebar-sim --release --example tune`):");
    println!(
        "  PD: the error falls as 1/Kp until encoder chatter through Kd meets the 1 N m limit \
         (Kp >= 1100 saturates\n      at every Kd); Kp 900 / Kd 3.5 is the best that never \
         saturates, within 5 % of the best with saturation\n      allowed. It differences the \
         counts: with a 50 Hz observer PD this stiff goes unstable, and the best\n      \
         150 Hz point is 2 % worse."
    );
    println!(
        "  PID: Ki 20,000 (integral corner 25 rad/s) was the best of 0-60,000; it cuts PD's \
         error by a third."
    );
    println!(
        "  CT: 9-10 um for wn 30-60 rad/s at zeta 1, flat within the chaotic spread of a few %; \
         wn 50 sits toward the\n      stiff end of that plateau, which the mismatch example shows \
         matters against model errors, without\n      wn 100's torque chatter (zeta 0.7 gains \
         about 10 %; zeta 1 keeps the error dynamics free of overshoot).\n      Rates from a \
         100 Hz tracking observer on the counts (differencing costs 10x); the feed-forward\n      \
         half a sample ahead (neutral with this observer, 13 % better with exact rates)."
    );
    println!("\nLogs (open in Foxglove; /scene draws the linkage):");
    for (c, s, _, wall, log) in &rows {
        let bytes = std::fs::metadata(log).map_or(0, |m| m.len());
        println!(
            "  {:<4} {}  ({:.1} s simulated in {:.2} s wall, {:.0}x real time; {:.0} kB, {:.1} kB \
             per simulated second)",
            c.name(),
            log.display(),
            s.duration,
            wall,
            s.duration / wall,
            bytes as f64 / 1e3,
            bytes as f64 / 1e3 / s.duration
        );
    }
    ExitCode::SUCCESS
}

//! The mismatch study: how the tuned PD, PD with an integral term and computed torque
//! (ωn = 50 and 100 rad/s) hold up on the paper's circle when the plant is not what the
//! controller's model says (unknown payload, heavier links, unknown friction), and when
//! the sensors or the control rate change. Each row is one change from the paper's
//! experiment on the default rig; the model is always the nominal rig.
//!
//! `cargo run --release --example mismatch`

use std::io::{IsTerminal, Write};
use std::ops::ControlFlow;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use fivebar_sim::fivebar_core::Params;
use fivebar_sim::{ControllerSpec, CtGains, Scenario, SimError, run_with};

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

fn main() -> ExitCode {
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        let _ = ctrlc::set_handler(move || stop.store(true, Ordering::SeqCst));
    }
    let controllers = [
        ("PD", ControllerSpec::PD),
        ("PID", ControllerSpec::PID),
        ("CT wn 50", ControllerSpec::COMPUTED_TORQUE),
        (
            "CT wn 100",
            ControllerSpec::ComputedTorque(CtGains {
                natural_frequency: 100.0,
                damping: 1.0,
            }),
        ),
    ];
    let cases = cases();
    let total = cases.len() * controllers.len();
    let tty = std::io::stderr().is_terminal();
    let mut table = Vec::new();
    for (i, (name, change)) in cases.iter().enumerate() {
        let mut cells = Vec::new();
        for (j, (_, controller)) in controllers.iter().enumerate() {
            if tty {
                eprint!(
                    "\rrun {:2} / {total}: {name:<42}",
                    i * controllers.len() + j + 1
                );
                let _ = std::io::stderr().flush();
            }
            let mut s = Scenario::circle(*controller, SCORED_TURNS);
            change(&mut s);
            let r = run_with(&s, None, &mut |_| {
                if stop.load(Ordering::SeqCst) {
                    ControlFlow::Break(())
                } else {
                    ControlFlow::Continue(())
                }
            });
            cells.push(match r {
                Ok(r) => {
                    let m = r.summary;
                    let sat = match m.saturation_fraction {
                        0.0 => String::new(),
                        f if f < 0.005 => ", sat <1 %".into(),
                        f => format!(", sat {:.0} %", 100.0 * f),
                    };
                    format!("{:.4} ({:.2} N m{sat})", m.rms_error_mm, m.peak_torque)
                }
                Err(SimError::Aborted { .. }) => {
                    eprintln!("\nstopped");
                    return ExitCode::FAILURE;
                }
                Err(e) => format!("failed: {e}"),
            });
        }
        table.push((name, cells));
    }
    if tty {
        eprint!("\r{:80}\r", "");
    }
    println!(
        "Mismatch study: the paper's circle on the default rig, {SCORED_TURNS} scored turns; \
         each row changes one thing from the\nexact-model experiment (400 Hz, 32,000 counts/rev, \
         1 N m). The controllers' model is always the nominal rig.\nCells: RMS tracking error of \
         P in mm (peak torque; fraction of ticks saturated if any).\n"
    );
    print!("| plant or setting |");
    for (name, _) in &controllers {
        print!(" {name} |");
    }
    println!();
    println!("|---|{}", "---|".repeat(controllers.len()));
    for (name, cells) in &table {
        println!("| {name} | {} |", cells.join(" | "));
    }
    println!(
        "\nGains as in the circle example: PD Kp 900, Kd 3.5 (difference); PID Kp 800, Kd 3, Ki 20,000; CT \
         zeta 1 with a 100 Hz observer."
    );
    ExitCode::SUCCESS
}

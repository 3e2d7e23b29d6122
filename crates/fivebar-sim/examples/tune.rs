//! The sweeps behind the default gains, rate estimates and physics settings: each table is
//! the RMS tracking error (mm) of P on the paper's circle (default rig, exact model, eight
//! scored turns), with the peak torque (N m) and, where any, the share of ticks saturated.
//!
//! The runs go in parallel over the local cores (each is deterministic, so the tables are
//! those of a serial run), with a progress bar on stderr when it is a terminal.
//!
//! `cargo run -p fivebar-sim --release --example tune`

use fivebar_sim::{ControllerSpec, CtGains, PdGains, Scenario, VelocityEstimate, mismatch, run};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;

fn cell(s: &Scenario) -> String {
    match run(s, None) {
        Ok(r) => {
            let m = r.summary;
            if m.saturation_fraction > 0.0 {
                let f = 100.0 * m.saturation_fraction;
                let sat = if f < 0.5 {
                    "<1".into()
                } else {
                    format!("{f:.0}")
                };
                format!("{:.4} ({:.2}, {sat}%)", m.rms_error_mm, m.peak_torque)
            } else {
                format!("{:.4} ({:.2})", m.rms_error_mm, m.peak_torque)
            }
        }
        Err(e) => format!("failed: {e}"),
    }
}

/// One sweep: its title, its rows (a name and one scenario per column) and column heads.
type Table = (String, Vec<(String, Vec<Scenario>)>, Vec<String>);

/// Runs every table's scenarios in parallel (collected in order), then prints the tables.
fn print_tables(tables: &[Table]) {
    let all: Vec<&Scenario> = tables
        .iter()
        .flat_map(|(_, rows, _)| rows.iter().flat_map(|(_, v)| v))
        .collect();
    let bar = ProgressBar::new(all.len() as u64);
    if let Ok(style) = ProgressStyle::with_template("runs [{bar:40}] {pos}/{len} (eta {eta})") {
        bar.set_style(style.progress_chars("=> "));
    }
    let cells: Vec<String> = all
        .par_iter()
        .map(|s| {
            let c = cell(s);
            bar.inc(1);
            c
        })
        .collect();
    bar.finish_and_clear();
    let mut cells = cells.into_iter();
    for (title, rows, columns) in tables {
        println!("\n{title}\n");
        println!("| | {} |", columns.join(" | "));
        println!("|---|{}", "---|".repeat(columns.len()));
        for (name, scenarios) in rows {
            let row: Vec<String> = cells.by_ref().take(scenarios.len()).collect();
            println!("| {name} | {} |", row.join(" | "));
        }
    }
}

fn pd(kp: f64, kd: f64, ki: f64) -> ControllerSpec {
    ControllerSpec::Pd(PdGains { kp, kd, ki })
}

fn ct(wn: f64, zeta: f64) -> ControllerSpec {
    ControllerSpec::ComputedTorque(CtGains {
        natural_frequency: wn,
        damping: zeta,
    })
}

fn main() {
    let mut tables: Vec<Table> = Vec::new();
    let mut table = |title: &str, rows: &[(String, Vec<Scenario>)], columns: &[String]| {
        tables.push((title.to_string(), rows.to_vec(), columns.to_vec()));
    };
    let base = |c: ControllerSpec| Scenario::circle(c, 8);

    let physics = [(5u32, 1usize), (5, 2), (5, 4), (10, 1), (20, 1)];
    let rows = [ControllerSpec::PD, ControllerSpec::COMPUTED_TORQUE]
        .iter()
        .map(|c| {
            let v = physics
                .iter()
                .map(|&(substeps, iters)| Scenario {
                    substeps,
                    solver_iterations: iters,
                    ..base(*c)
                })
                .collect();
            (c.name().to_string(), v)
        })
        .collect::<Vec<_>>();
    let cols: Vec<String> = physics
        .iter()
        .map(|(s, i)| format!("{} kHz x {i} it", 0.4 * f64::from(*s)))
        .collect();
    table("Physics rate x rapier solver iterations", &rows, &cols);

    let estimates = [
        ("difference", VelocityEstimate::Difference),
        (
            "obs 50 Hz",
            VelocityEstimate::Observer { bandwidth_hz: 50.0 },
        ),
        (
            "obs 100 Hz",
            VelocityEstimate::Observer {
                bandwidth_hz: 100.0,
            },
        ),
        (
            "obs 150 Hz",
            VelocityEstimate::Observer {
                bandwidth_hz: 150.0,
            },
        ),
        ("exact", VelocityEstimate::Exact),
    ];
    let mut rows = Vec::new();
    for c in [ControllerSpec::PD, ControllerSpec::COMPUTED_TORQUE] {
        for lead in [0.0, 0.5] {
            let v = estimates
                .iter()
                .map(|(_, e)| Scenario {
                    velocity: *e,
                    feedforward_lead: lead,
                    ..base(c)
                })
                .collect();
            rows.push((format!("{} lead {lead}", c.name()), v));
        }
    }
    let cols: Vec<String> = estimates.iter().map(|(n, _)| n.to_string()).collect();
    table("Rate estimate x feed-forward lead", &rows, &cols);

    let kds = [2.5, 3.0, 3.5, 4.0, 4.5];
    let cols: Vec<String> = kds.iter().map(|kd| format!("Kd {kd}")).collect();
    for (label, est) in [
        ("difference", VelocityEstimate::Difference),
        (
            "observer 150 Hz",
            VelocityEstimate::Observer {
                bandwidth_hz: 150.0,
            },
        ),
    ] {
        let rows: Vec<(String, Vec<Scenario>)> =
            [300.0, 600.0, 800.0, 900.0, 1000.0, 1100.0, 1200.0]
                .iter()
                .map(|&kp| {
                    let v = kds
                        .iter()
                        .map(|&kd| Scenario {
                            velocity: est,
                            ..base(pd(kp, kd, 0.0))
                        })
                        .collect();
                    (format!("Kp {kp}"), v)
                })
                .collect();
        table(&format!("PD, rates by {label}"), &rows, &cols);
    }

    let kis = [0.0, 5_000.0, 10_000.0, 20_000.0, 30_000.0, 60_000.0];
    let rows = vec![(
        "Kp 800, Kd 3".to_string(),
        kis.iter().map(|&ki| base(pd(800.0, 3.0, ki))).collect(),
    )];
    let cols: Vec<String> = kis.iter().map(|ki| format!("Ki {ki}")).collect();
    table("PID (difference)", &rows, &cols);

    let zetas = [0.7, 1.0, 1.4];
    let rows: Vec<(String, Vec<Scenario>)> = [30.0, 40.0, 50.0, 60.0, 80.0, 100.0, 150.0]
        .iter()
        .map(|&wn| {
            (
                format!("wn {wn}"),
                zetas.iter().map(|&z| base(ct(wn, z))).collect(),
            )
        })
        .collect();
    let cols: Vec<String> = zetas.iter().map(|z| format!("zeta {z}")).collect();
    table("Computed torque (observer 100 Hz, lead 0.5)", &rows, &cols);

    // Integral action is for a wrong model, so its pole is tuned on the mismatch study's
    // model-error rows (nominal model, unknown plant) as well as on the exact one.
    let changes = [
        "exact model (the paper's experiment)",
        "payload 0.2 kg at P, unknown",
        "payload 0.2 kg + distal links +20 %",
        "all links -20 %",
        "viscous friction 0.02 N m s/rad, unknown",
        "Coulomb friction 0.03 N m, unknown",
    ];
    let integral = |natural_frequency: f64, damping: f64| {
        ControllerSpec::ComputedTorqueIntegral(CtGains {
            natural_frequency,
            damping,
        })
    };
    let poles = [
        (50.0, 1.0),
        (60.0, 1.0),
        (70.0, 1.0),
        (80.0, 1.0),
        (70.0, 0.7),
        (80.0, 0.7),
        (90.0, 0.7),
        (80.0, 0.5),
        (90.0, 0.5),
        (100.0, 0.5),
        (90.0, 0.4),
        (100.0, 0.4),
        (110.0, 0.5),
    ];
    let laws: Vec<(String, ControllerSpec)> = poles
        .iter()
        .map(|&(wn, z)| (format!("CT+I wn {wn}, zeta {z}"), integral(wn, z)))
        .chain([("PID".to_string(), ControllerSpec::PID)])
        .collect();
    let rows: Vec<(String, Vec<Scenario>)> = laws
        .iter()
        .map(|(name, law)| {
            let v = changes
                .iter()
                .filter_map(|c| mismatch::row(c))
                .map(|change| {
                    let mut s = base(*law);
                    change(&mut s);
                    s
                })
                .collect();
            (name.clone(), v)
        })
        .collect();
    let cols: Vec<String> = changes.iter().map(|c| c.to_string()).collect();
    table(
        "Computed torque with integral action (poles at -wn and s² + 2 zeta wn s + wn²), nominal model",
        &rows,
        &cols,
    );
    print_tables(&tables);
}

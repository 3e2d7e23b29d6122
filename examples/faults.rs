//! Faults on the paper's circle with computed torque, with and without the core's
//! supervisor: what was detected and how soon, what the supervisor did, the peak error, and
//! whether tracking came back after the fault cleared. Prints a markdown table.
//!
//! `cargo run --release --example faults`

use std::process::ExitCode;

use fivebar_sim::{ControllerSpec, FaultKind, FaultSpec, RunResult, Scenario, run};

/// When each fault begins and how long it lasts, s: in the second scored turn.
const START: f64 = 2.0;
const DURATION: f64 = 0.25;

fn scenario(fault: Option<FaultKind>, supervised: bool) -> Result<Scenario, fivebar_sim::SimError> {
    let mut s = Scenario::paper(ControllerSpec::COMPUTED_TORQUE);
    s.supervised = supervised;
    if let Some(kind) = fault {
        s = s.with_fault(FaultSpec {
            kind,
            start: START,
            duration: DURATION,
        })?;
    }
    Ok(s)
}

fn mode_name(code: f64) -> &'static str {
    match code as u8 {
        0 => "normal",
        1 => "safe (damping)",
        3 => "blind (feed-forward on the stale joint)",
        _ => "stopped (latched)",
    }
}

/// How far from normal a mode code is: normal, blind (the law still runs), safe, stopped.
fn severity(code: f64) -> u8 {
    match code as u8 {
        0 => 0,
        3 => 1,
        1 => 2,
        _ => 3,
    }
}

fn event_name(code: f64) -> &'static str {
    match code as u8 {
        1 => "angle jump",
        2 => "stale reading",
        3 => "tracking error",
        4 => "saturation",
        _ => "-",
    }
}

/// One row of the table.
fn row(name: &str, supervised: bool, r: &RunResult, s: &Scenario, baseline_mm: f64) -> String {
    let se = &r.series;
    let dt = s.control_period();
    let from = (START / dt).round() as usize;
    let first = (from..se.len()).find(|&i| se.supervisor_event[i] != 0.0);
    let detected = match first {
        Some(i) => format!(
            "{} after {} ticks",
            event_name(se.supervisor_event[i]),
            i - from
        ),
        None if se.tick_error[from..].iter().any(|e| *e) => "tick refused input".into(),
        None => "-".into(),
    };
    let events = se.supervisor_event[from..]
        .iter()
        .filter(|e| **e != 0.0)
        .count();
    let worst_mode = se.supervisor_mode[from..].iter().fold(0.0f64, |m, x| {
        if severity(*x) > severity(m) { *x } else { m }
    });
    let safe_ticks = se.supervisor_mode.iter().filter(|m| **m != 0.0).count();
    let zero_ticks = se.tick_error.iter().filter(|e| **e).count();
    let did = if !supervised {
        if zero_ticks > 0 {
            format!("(none; tick gave 0 torque {zero_ticks} ticks)")
        } else {
            "(none)".into()
        }
    } else if events == 0 {
        "nothing".into()
    } else {
        format!(
            "{}: {events} fault(s), {safe_ticks} ticks out of normal",
            mode_name(worst_mode)
        )
    };
    let peak = 1e3 * se.error[from..].iter().fold(0.0f64, |m, e| m.max(*e));
    // Recovered: the last scored turn tracks within twice the fault-free peak (+0.1 mm),
    // and the supervisor (if any) is back in normal mode.
    let (a, b) = ((s.score.end - 1.0) / dt, s.score.end / dt);
    let after = 1e3
        * se.error[a.round() as usize..b.round() as usize]
            .iter()
            .fold(0.0f64, |m, e| m.max(*e));
    let normal_at_end = se.supervisor_mode.last().is_none_or(|m| *m == 0.0);
    let recovered = after <= 2.0 * baseline_mm + 0.1 && normal_at_end;
    format!(
        "| {name} | {} | {detected} | {did} | {peak:.2} | {after:.3} | {} |",
        if supervised { "yes" } else { "no" },
        if recovered { "yes" } else { "no" }
    )
}

fn main() -> ExitCode {
    let faults: [(&str, Option<FaultKind>); 6] = [
        ("none", None),
        (
            "glitch +1000 counts at A",
            Some(FaultKind::EncoderGlitch {
                joint: 0,
                counts: 1000,
            }),
        ),
        (
            "stuck encoder at A",
            Some(FaultKind::StuckEncoder { joint: 0 }),
        ),
        ("dead motor A", Some(FaultKind::DeadMotor { motor: 0 })),
        ("NaN reading at A", Some(FaultKind::NanReading { joint: 0 })),
        ("torque delayed 1 period", Some(FaultKind::DelayedTorque)),
    ];
    println!(
        "Paper's circle, computed torque, each fault from t = {START} s for {DURATION} s \
         ({} ticks at {} Hz).\n",
        (DURATION * Scenario::PAPER_CONTROL_RATE).round(),
        Scenario::PAPER_CONTROL_RATE
    );
    println!(
        "| fault | supervised | detected | supervisor did | peak error from fault on (mm) | \
         max error, last scored turn (mm) | recovered |"
    );
    println!("|---|---|---|---|---|---|---|");
    let mut baseline_mm = [0.0; 2];
    let mut failed = false;
    for (name, fault) in faults {
        for (i, supervised) in [false, true].into_iter().enumerate() {
            let s = match scenario(fault, supervised) {
                Ok(s) => s,
                Err(e) => {
                    eprintln!("{name}: {e}");
                    return ExitCode::FAILURE;
                }
            };
            match run(&s, None) {
                Ok(r) => {
                    if fault.is_none() {
                        baseline_mm[i] = r.summary.max_error_mm;
                    }
                    println!("{}", row(name, supervised, &r, &s, baseline_mm[i]));
                }
                Err(e) => {
                    failed = fault.is_none();
                    println!(
                        "| {name} | {} | run ended: {e} | | | | no |",
                        if supervised { "yes" } else { "no" }
                    );
                }
            }
        }
    }
    if failed {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    }
}

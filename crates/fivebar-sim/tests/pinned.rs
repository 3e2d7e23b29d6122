//! The README's figures of the paper's experiment, pinned: `cargo run --release --example
//! circle` scores 8 turns and reports PD, PID and CT mm RMS in the README's first table
//! (read from README.md itself, so a figure lives in one place). The runner
//! (now the core's `Tick`, as a firmware runs it) must give each within ±15 % (results are
//! chaotic at the scale of single encoder counts, so a few per cent move with any change of
//! arithmetic), never saturate, and measure the error against the trajectory's own P.
//!
//! Three rows of the README's table "When the model is wrong" (`cargo run --release
//! --example mismatch`, five scored turns, the scenarios of `fivebar_sim::mismatch`): every
//! figure a row shows within ±20 % and the orderings the README's prose states for it.

/// The README, whose tables these tests hold the code to.
const README: &str = include_str!("../../../README.md");

/// The cells (after the first) of the README's table row that starts with `| {first} |`
/// in the table whose header starts with `header`.
fn readme_row(header: &str, first: &str) -> Vec<&'static str> {
    let table = README
        .split_once(header)
        .unwrap_or_else(|| panic!("README has no table {header:?}"))
        .1;
    // The rest of the header's line, then the table's lines.
    let line = table
        .lines()
        .skip(1)
        .take_while(|l| l.starts_with('|'))
        .find(|l| l.starts_with(&format!("| {first} |")))
        .unwrap_or_else(|| panic!("README table {header:?} has no row {first:?}"));
    line.trim_matches('|')
        .split('|')
        .skip(1)
        .map(str::trim)
        .collect()
}

/// The README's RMS error (mm) of `controller` on the paper's circle.
fn readme_circle(controller: &str) -> f64 {
    let cells = readme_row("| controller | gains | rates from |", controller);
    cells[2].parse().expect("an RMS figure")
}

/// A cell of the mismatch table, "0.0623 (0.83 N m)" or "0.2572 (1.00 N m, sat 80 %)" or
/// "... sat <1 %)"; `None` for a cell that is an error message.
fn readme_cell(text: &str) -> Option<Cell> {
    let (rms, rest) = text.split_once(" (")?;
    let rms_mm = rms.parse().ok()?;
    let (peak, sat) = rest
        .trim_end_matches(')')
        .split_once(" N m")
        .expect("a peak torque");
    let sat = sat.trim_start_matches(", sat ").trim_end_matches(" %");
    let (sat, below_one) = match sat {
        "" => (0.0, false),
        "<1" => (0.01, true),
        v => (v.parse::<f64>().expect("a saturation") / 100.0, false),
    };
    Some(Cell {
        rms_mm,
        peak: peak.parse().expect("a peak"),
        sat,
        below_one,
    })
}

/// The README's mismatch row `row`, its seven cells in column order.
fn readme_mismatch(row: &str) -> [Option<Cell>; 7] {
    let cells = readme_row("| plant or setting | PD | PID |", row);
    let mut out = [None; 7];
    for (o, c) in out.iter_mut().zip(cells) {
        *o = readme_cell(c);
    }
    out
}

use std::ops::ControlFlow;

use fivebar_core::{Circle, TaskTrajectory};
use fivebar_sim::mismatch::{self, Column, MismatchError};
use fivebar_sim::{ControllerSpec, Scenario, TrajectorySpec, run};

fn pinned(controller: ControllerSpec, readme_mm: f64) {
    let s = Scenario::circle(controller, 8);
    let r = run(&s, None).expect("run");
    let m = r.summary;
    let (lo, hi) = (0.85 * readme_mm, 1.15 * readme_mm);
    assert!(
        (lo..=hi).contains(&m.rms_error_mm),
        "{}: {} mm RMS, README {readme_mm} (bounds {lo:.4}..{hi:.4})",
        controller.name(),
        m.rms_error_mm
    );
    assert_eq!(m.saturation_fraction, 0.0, "{}", controller.name());
    assert!(m.peak_torque < s.torque_limit);
    // The error is |P_d - P| with P_d the circle's own point at the tick.
    let TrajectorySpec::Circle(c) = s.trajectory else {
        panic!("a circle");
    };
    let c: Circle<f64> = c;
    let x = &r.series;
    for k in (0..x.len()).step_by(97) {
        let pd = c.sample(x.t[k]).p;
        assert_eq!((x.pd_x[k], x.pd_y[k]), (pd.x, pd.y));
        let e = ((pd.x - x.p_x[k]).powi(2) + (pd.y - x.p_y[k]).powi(2)).sqrt();
        assert!((e - x.error[k]).abs() <= 1e-15, "error at tick {k}");
    }
}

#[test]
fn pd_as_in_the_readme() {
    pinned(ControllerSpec::PD, readme_circle("PD"));
}

#[test]
fn pid_as_in_the_readme() {
    pinned(ControllerSpec::PID, readme_circle("PID"));
}

#[test]
fn computed_torque_as_in_the_readme() {
    pinned(ControllerSpec::COMPUTED_TORQUE, readme_circle("CT"));
}

/// A cell of the README's table "When the model is wrong": RMS error (mm), peak torque
/// (N m) and the fraction of ticks saturated (0 where the cell shows none).
#[derive(Debug, Clone, Copy)]
struct Cell {
    rms_mm: f64,
    peak: f64,
    sat: f64,
    /// The cell says "sat <1 %": some saturation, under 1 %.
    below_one: bool,
}

/// The study's figures are as chaotic as the circle's, and over fewer turns: ±20 %.
const MISMATCH_TOLERANCE: f64 = 0.2;

fn within(what: &str, measured: f64, readme: f64) {
    let (lo, hi) = (
        (1.0 - MISMATCH_TOLERANCE) * readme,
        (1.0 + MISMATCH_TOLERANCE) * readme,
    );
    assert!(
        (lo..=hi).contains(&measured),
        "{what}: measured {measured:.4}, README {readme} (bounds {lo:.4}..{hi:.4})"
    );
}

/// Runs `row` of the study (by its name in the table) under every column the README
/// shows a figure for, checks each figure against `readme` (`None` for the identified
/// column where its cell is an error), and returns the measured cells in the table's
/// column order (the identified one last, `None` where it gave no rig).
fn mismatch_row(row: &str, readme: [Option<Cell>; 7]) -> Vec<Option<Cell>> {
    let change = mismatch::row(row).expect("a row of the study");
    let series = mismatch::excitation().expect("the excitation designs");
    let mut out = Vec::new();
    for ((name, column), expected) in mismatch::columns().into_iter().zip(readme) {
        let s = match column {
            Column::Law(c) => mismatch::scenario(change, c),
            Column::Identified => {
                let s = mismatch::scenario(change, ControllerSpec::COMPUTED_TORQUE);
                match mismatch::identified(&s, series, &mut |_| ControlFlow::Continue(())) {
                    Ok(s) => s,
                    Err(MismatchError::NoConsistentRig(e)) if expected.is_none() => {
                        eprintln!("{row}, {name}: no consistent rig ({e})");
                        out.push(None);
                        continue;
                    }
                    Err(e) => panic!("{row}, {name}: {e}"),
                }
            }
        };
        let expected = expected.unwrap_or_else(|| panic!("{row}, {name}: the README has no rig"));
        let m = run(&s, None).expect("run").summary;
        eprintln!(
            "{row}, {name}: {:.4} mm ({:.2} N m, sat {:.1} %)",
            m.rms_error_mm,
            m.peak_torque,
            100.0 * m.saturation_fraction
        );
        within(
            &format!("{row}, {name}, RMS mm"),
            m.rms_error_mm,
            expected.rms_mm,
        );
        within(
            &format!("{row}, {name}, peak N m"),
            m.peak_torque,
            expected.peak,
        );
        if expected.sat == 0.0 {
            assert_eq!(m.saturation_fraction, 0.0, "{row}, {name}: saturated");
        } else if expected.below_one {
            assert!(
                m.saturation_fraction > 0.0 && m.saturation_fraction < 0.01,
                "{row}, {name}: saturated {}",
                m.saturation_fraction
            );
        } else {
            within(
                &format!("{row}, {name}, saturated"),
                m.saturation_fraction,
                expected.sat,
            );
        }
        assert!(m.peak_torque <= s.torque_limit, "{row}, {name}");
        out.push(Some(Cell {
            rms_mm: m.rms_error_mm,
            peak: m.peak_torque,
            sat: m.saturation_fraction,
            below_one: false,
        }));
    }
    out
}

/// The measured cells by column: PD, PID, CT wn 50, CT wn 100, CT+I, adaptive, identified.
fn rms(cells: &[Option<Cell>], i: usize) -> f64 {
    cells[i].expect("a figure").rms_mm
}

/// "payload 0.2 kg at P, unknown": each figure within ±20 %, and the prose's orderings:
/// computed torque on the nominal model 13-67x worse than on the exact model, and worse
/// than PD; ωn 100 buys most of it back (under half the error) for more torque; integral
/// action at least 5x better than plain CT and better than PID; identified CT within 1.5x
/// of CT on the exact model and at least 1.5x better than PID.
#[test]
fn mismatch_payload_as_in_the_readme() {
    let c = mismatch_row(
        "payload 0.2 kg at P, unknown",
        readme_mismatch("payload 0.2 kg at P, unknown"),
    );
    let (pd, pid, ct50, ct100, cti, _, id) = (
        rms(&c, 0),
        rms(&c, 1),
        rms(&c, 2),
        rms(&c, 3),
        rms(&c, 4),
        rms(&c, 5),
        rms(&c, 6),
    );
    // "each model error makes it at wn 50 13-67x worse" than on the exact model.
    let exact = mismatch::scenario(|_| {}, ControllerSpec::COMPUTED_TORQUE);
    let exact = run(&exact, None).expect("run").summary.rms_error_mm;
    let worse = ct50 / exact;
    assert!((13.0..=67.0).contains(&worse), "CT wn 50 {worse:.1}x worse");
    assert!(ct50 > pd, "CT wn 50 {ct50} not worse than PD {pd}");
    assert!(ct100 < 0.5 * ct50, "wn 100 {ct100} against wn 50 {ct50}");
    assert!(
        c[3].unwrap().peak > c[2].unwrap().peak,
        "wn 100 takes more torque"
    );
    // Integral action at least 5x better than plain CT, and better than PID.
    assert!(
        cti < ct50 / 5.0 && cti < pid,
        "CT+I {cti}, CT {ct50}, PID {pid}"
    );
    // Identified CT within 1.5x of the exact model's, at least 1.5x better than PID.
    assert!(
        id < 1.5 * exact,
        "identified CT {id} against exact CT {exact}"
    );
    assert!(id < pid / 1.5, "identified CT {id} against PID {pid}");
}

/// "encoders 4,096 counts/rev": each figure within ±20 % (every law saturates),
/// identification still finds a physical rig on which CT does about as well as on the
/// nominal one (within 20 %), and coarse encoders hurt the stiff laws most: CT at ωn 50
/// beats PD, PID and CT at ωn 100.
#[test]
fn mismatch_coarse_encoders_as_in_the_readme() {
    let c = mismatch_row(
        "encoders 4,096 counts/rev",
        readme_mismatch("encoders 4,096 counts/rev"),
    );
    let ct50 = rms(&c, 2);
    let id = rms(&c, 6);
    assert!(
        (id / ct50 - 1.0).abs() < 0.2,
        "identified CT {id} against CT {ct50}"
    );
    for i in [0, 1, 3] {
        assert!(ct50 < rms(&c, i), "CT wn 50 {ct50} against column {i}");
    }
}

/// "control at 200 Hz": each figure within ±20 %, and only computed torque survives: PD
/// and PID saturate most of the time at about 1 mm, every computed-torque column stays
/// unsaturated at under a tenth of their error.
#[test]
fn mismatch_slow_control_as_in_the_readme() {
    let c = mismatch_row("control at 200 Hz", readme_mismatch("control at 200 Hz"));
    let best_pd = rms(&c, 0).min(rms(&c, 1));
    assert!(best_pd > 0.8);
    assert!(c[0].unwrap().sat > 0.9 && c[1].unwrap().sat > 0.9);
    for i in 2..7 {
        assert!(rms(&c, i) < 0.1 * best_pd, "column {i}: {}", rms(&c, i));
        assert_eq!(c[i].unwrap().sat, 0.0);
    }
}

//! `fivebar-fw-host generate FILE`: writes the conformance table (inputs, the host's f64 and
//! f32 results) as Rust source for the firmware to include.
//!
//! `fivebar-fw-host compare FILE`: reads what the conformance firmware printed (FILE, or
//! `-` for stdin), compares it with the host's results and prints one row per kind of
//! case; exits 1 on a mismatch or a missing result.
//!
//! Tolerances (per case, relative to the case's largest output, see `eval::rel_error`):
//! the chip's f64 within 1e-12 of the host's f64, the chip's f32 within `F32_TOL` of the
//! host's f64. The f32 results that are bit-identical to the host's f32 are counted.

#[allow(dead_code)]
#[path = "../../src/eval.rs"]
mod eval;

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::io::Read;
use std::process::ExitCode;

use eval::{DT, F32_TOL, F64_TOL, Kind, MAX_OUT, eval_tick, rel_error};
use fivebar_core::Encoder;

/// Cases of each stateless kind.
const PER_KIND: usize = 24;

/// Ticks of the circle in the tick case: the speed ramp and the start of the full turn.
const TICKS: u64 = 240;

/// SplitMix64: a seeded, dependency-free generator, enough to spread cases.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

/// One row of the table.
struct Case {
    kind: Kind,
    x: [f64; 10],
    f64: [f64; MAX_OUT],
    f32: [f32; MAX_OUT],
    tol32: f64,
}

/// The cases: configurations about the paper's circle (a disc of radius 7 cm about its
/// centre, outward mode), rates and accelerations of the circle's size, and the tick on the
/// circle fed by a tracking rig's encoder counts.
fn cases() -> Result<Vec<Case>, String> {
    let rig = eval::rig::<f64>();
    let mut rng = Rng(0x5eed_f1f0);
    let mut inputs: Vec<(Kind, [f64; 10])> = Vec::new();
    let point = |rng: &mut Rng| {
        let (a, rad) = (rng.uniform(-3.2, 3.2), 0.07 * rng.next().sqrt());
        let p = fivebar_core::nalgebra::Vector2::new(rad * a.cos(), 0.25 + rad * a.sin());
        let th = rig
            .inverse_kinematics(p, fivebar_core::WorkingMode::OUTWARD)
            .map_err(|e| e.to_string())?;
        Ok::<_, String>((p, th))
    };
    // Every kind but the tick, whose cases are one sequence (below).
    for kind in Kind::ALL.into_iter().filter(|k| *k != Kind::Tick) {
        for _ in 0..PER_KIND {
            let (p, th) = point(&mut rng)?;
            let mut x = [0.0; 10];
            match kind {
                Kind::Ik => x[..2].copy_from_slice(&[p.x, p.y]),
                _ => x[..2].copy_from_slice(&[th.x, th.y]),
            }
            match kind {
                Kind::Id => {
                    for v in &mut x[2..4] {
                        *v = rng.uniform(-4.0, 4.0);
                    }
                    for v in &mut x[4..6] {
                        *v = rng.uniform(-40.0, 40.0);
                    }
                }
                Kind::Fd => {
                    for v in &mut x[2..4] {
                        *v = rng.uniform(-4.0, 4.0);
                    }
                    for v in &mut x[4..6] {
                        *v = rng.uniform(-0.5, 0.5);
                    }
                }
                Kind::Ct => {
                    // Measured near the desired point: a tracking error of a few mrad.
                    x[2] = rng.uniform(-4.0, 4.0);
                    x[3] = rng.uniform(-4.0, 4.0);
                    x[4] = th.x + rng.uniform(-3e-3, 3e-3);
                    x[5] = th.y + rng.uniform(-3e-3, 3e-3);
                    x[6] = x[2] + rng.uniform(-0.1, 0.1);
                    x[7] = x[3] + rng.uniform(-0.1, 0.1);
                    x[8] = rng.uniform(-40.0, 40.0);
                    x[9] = rng.uniform(-40.0, 40.0);
                }
                _ => {}
            }
            inputs.push((kind, x));
        }
    }
    // The tick: a rig that follows the path with a slow wobble and a little noise.
    let path = eval::path::<f64>().ok_or("the paper's circle is refused")?;
    let enc = Encoder::default();
    for k in 0..TICKS {
        let t = k as f64 * DT;
        let th = path.sample(t).map_err(|e| e.to_string())?.theta;
        let q1 = th.x + 2e-3 * (7.0 * t).sin() + rng.uniform(-2e-4, 2e-4);
        let q3 = th.y - 1.5e-3 * (5.0 * t).cos() + rng.uniform(-2e-4, 2e-4);
        let counts = [q1, q3].map(|q| enc.counts(q).map(|n| n as f64));
        let [Ok(a), Ok(b)] = counts else {
            return Err("bad count".into());
        };
        let mut x = [0.0; 10];
        x[..3].copy_from_slice(&[k as f64, a, b]);
        inputs.push((Kind::Tick, x));
    }

    let mut t64 = eval::tick::<f64>().ok_or("tick (f64)")?;
    let mut t32 = eval::tick::<f32>().ok_or("tick (f32)")?;
    inputs
        .into_iter()
        .map(|(kind, x)| {
            let (a, b) = match kind {
                Kind::Tick => (eval_tick(&mut t64, &x), eval_tick(&mut t32, &x)),
                _ => (eval::eval::<f64>(kind, &x), eval::eval::<f32>(kind, &x)),
            };
            match (a, b) {
                (Some(f64), Some(f32)) => Ok(Case {
                    kind,
                    x,
                    f64,
                    f32,
                    tol32: F32_TOL,
                }),
                _ => Err(format!("{} case {x:?} fails on the host", kind.name())),
            }
        })
        .collect::<Result<Vec<_>, String>>()
        .map(f32_tolerances)
}

/// The f32 tolerance of each case: [`F32_TOL`], or twice the host's own worst f32 error on
/// that kind where the host's f32 cannot reach it. Single precision itself decides there:
/// the law's `θ_d - θ` cancels a 2 rad angle down to a mrad error (a factor 1e3 on 6e-8),
/// and the observer's gains (β/dt ≈ 450 /s, 2γ/dt² ≈ 8e4 /s²) scale a one-ulp angle residual
/// into the rate it feeds the law. The chip must then be no worse than the host.
fn f32_tolerances(mut cases: Vec<Case>) -> Vec<Case> {
    for k in Kind::ALL {
        let n = k.outputs();
        let host = cases
            .iter()
            .filter(|c| c.kind == k)
            .map(|c| {
                let h: Vec<f64> = c.f32[..n].iter().map(|x| f64::from(*x)).collect();
                rel_error(&h, &c.f64[..n])
            })
            .fold(0.0f64, f64::max);
        for c in cases.iter_mut().filter(|c| c.kind == k) {
            c.tol32 = F32_TOL.max(2.0 * host);
        }
    }
    cases
}

fn generate(file: &str) -> Result<(), String> {
    let cases = cases()?;
    let mut s = String::new();
    s.push_str(
        "// Generated by `fivebar-fw-host generate` (fw/host): do not edit; scripts/firmware\n\
         // rewrites it. Inputs and the host's f64 and f32 results, as bit patterns.\n\n\
         /// The conformance table.\n\
         pub static CASES: &[Case] = &[\n",
    );
    for c in &cases {
        let hex64 = |v: &[f64]| {
            v.iter()
                .map(|x| format!("f64::from_bits(0x{:016x})", x.to_bits()))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let hex32 = c
            .f32
            .iter()
            .map(|x| format!("f32::from_bits(0x{:08x})", x.to_bits()))
            .collect::<Vec<_>>()
            .join(", ");
        let _ = writeln!(
            s,
            "    Case {{ kind: Kind::{:?}, x: [{}], f64: [{}], f32: [{}], tol32: {} }},",
            c.kind,
            hex64(&c.x),
            hex64(&c.f64),
            hex32,
            hex64(&[c.tol32])
        );
    }
    s.push_str("];\n");
    std::fs::write(file, s).map_err(|e| format!("{file}: {e}"))?;
    eprintln!("{}: {} cases", file, cases.len());
    Ok(())
}

/// Per kind and precision: cases, worst relative error, bit-identical count, failures.
#[derive(Default)]
struct Row {
    n: usize,
    worst: f64,
    identical: usize,
    failed: usize,
    tol: f64,
    host32: f64,
}

fn compare(file: &str) -> Result<bool, String> {
    let mut text = String::new();
    if file == "-" {
        std::io::stdin()
            .read_to_string(&mut text)
            .map_err(|e| e.to_string())?;
    } else {
        text = std::fs::read_to_string(file).map_err(|e| format!("{file}: {e}"))?;
    }
    let cases = cases()?;
    let mut rows: BTreeMap<(u8, &str), Row> = BTreeMap::new();
    let mut seen = [vec![false; cases.len()], vec![false; cases.len()]];
    let mut ok = true;
    // Lines "R <index> f32|f64 <hex> ..." carry one case's results as bit patterns.
    for line in text.lines() {
        let mut w = line.split_whitespace();
        if w.next() != Some("R") {
            continue;
        }
        let (Some(i), Some(prec)) = (w.next().and_then(|i| i.parse::<usize>().ok()), w.next())
        else {
            return Err(format!("bad line: {line}"));
        };
        let c = cases.get(i).ok_or_else(|| format!("no case {i}"))?;
        let n = c.kind.outputs();
        let vals: Vec<u64> = w.filter_map(|h| u64::from_str_radix(h, 16).ok()).collect();
        if vals.len() != n {
            return Err(format!("case {i}: {} values, expected {n}", vals.len()));
        }
        let (got, tol, p): (Vec<f64>, f64, usize) = match prec {
            "f64" => (
                vals.iter().map(|b| f64::from_bits(*b)).collect(),
                F64_TOL,
                1,
            ),
            "f32" => (
                vals.iter()
                    .map(|b| f64::from(f32::from_bits(*b as u32)))
                    .collect(),
                c.tol32,
                0,
            ),
            _ => return Err(format!("bad precision in: {line}")),
        };
        seen[p][i] = true;
        let err = rel_error(&got, &c.f64[..n]);
        let row = rows
            .entry((c.kind as u8, if p == 1 { "f64" } else { "f32" }))
            .or_default();
        row.n += 1;
        row.worst = row.worst.max(err);
        row.tol = row.tol.max(tol);
        let h: Vec<f64> = c.f32[..n].iter().map(|x| f64::from(*x)).collect();
        row.host32 = row.host32.max(rel_error(&h, &c.f64[..n]));
        let identical = if p == 1 {
            vals.iter().zip(&c.f64).all(|(b, h)| *b == h.to_bits())
        } else {
            vals.iter()
                .zip(&c.f32)
                .all(|(b, h)| *b as u32 == h.to_bits())
        };
        row.identical += usize::from(identical);
        if err > tol {
            row.failed += 1;
            ok = false;
            eprintln!(
                "MISMATCH {} case {i} {prec}: relative error {err:.3e} > {tol:e}",
                c.kind.name()
            );
        }
    }
    for (p, s) in seen.iter().enumerate() {
        let missing = s.iter().filter(|x| !**x).count();
        if missing > 0 {
            ok = false;
            eprintln!(
                "MISSING {missing} {} results",
                if p == 1 { "f64" } else { "f32" }
            );
        }
    }
    println!(
        "{:<6} {:<4} {:>6} {:>12} {:>12} {:>10} {:>14} {:>7}",
        "kind", "prec", "cases", "chip worst", "host f32", "tolerance", "bit-identical", "failed"
    );
    for k in Kind::ALL {
        for prec in ["f64", "f32"] {
            if let Some(r) = rows.get(&(k as u8, prec)) {
                println!(
                    "{:<6} {:<4} {:>6} {:>12.3e} {:>12} {:>10.1e} {:>8} / {:<4} {:>7}",
                    k.name(),
                    prec,
                    r.n,
                    r.worst,
                    if prec == "f64" {
                        "-".to_string()
                    } else {
                        format!("{:.3e}", r.host32)
                    },
                    r.tol,
                    r.identical,
                    r.n,
                    r.failed
                );
            }
        }
    }
    let total = |prec: &str| {
        rows.iter()
            .filter(|((_, p), _)| *p == prec)
            .fold((0, 0, 0), |(n, i, f), (_, r)| {
                (n + r.n, i + r.identical, f + r.failed)
            })
    };
    let (n64, i64_, f64_) = total("f64");
    let (n32, i32_, f32_) = total("f32");
    println!(
        "conformance: f64 {}/{} within {F64_TOL:e} of the host ({i64_} bit-identical); f32 {}/{} within tolerance of the host's f64 ({i32_} bit-identical to the host's f32)",
        n64 - f64_,
        n64,
        n32 - f32_,
        n32
    );
    Ok(ok)
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().collect();
    let r = match (args.get(1).map(String::as_str), args.get(2)) {
        (Some("generate"), Some(f)) => generate(f).map(|()| true),
        (Some("compare"), Some(f)) => compare(f),
        _ => Err("usage: fivebar-fw-host generate FILE | compare FILE|-".into()),
    };
    match r {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::FAILURE,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

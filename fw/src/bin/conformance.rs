//! The conformance suite on the chip: every case of the table the host made (`cases.rs`,
//! see `fw/host`) in f64 and f32, printed as bit patterns (`R <case> <precision> <hex>...`)
//! for the host to compare, and checked here too against the host's f64 results (tolerances
//! in `eval.rs`). Exits 0 when every case ran and passed.
#![no_std]
#![no_main]

#[allow(dead_code)]
#[path = "../common.rs"]
mod common;
#[allow(dead_code)]
#[path = "../eval.rs"]
mod eval;

use core::fmt::Write;

use cortex_m_rt::entry;
use cortex_m_semihosting::hprint;
use eval::{F64_TOL, Kind, MAX_OUT, eval_tick, rel_error};

/// One row of the table: inputs, and the host's f64 and f32 results.
pub struct Case {
    /// What it computes.
    pub kind: Kind,
    /// Inputs (see [`Kind`]).
    pub x: [f64; 10],
    /// The host's f64 results.
    pub f64: [f64; MAX_OUT],
    /// The host's f32 results.
    pub f32: [f32; MAX_OUT],
    /// The f32 results' tolerance against `f64` (at least `F32_TOL`, see `fw/host`).
    pub tol32: f64,
}

include!("../cases.rs");

/// A line assembled in place, so that each case is one semihosting write.
struct Line {
    buf: [u8; 256],
    len: usize,
}

impl Write for Line {
    fn write_str(&mut self, s: &str) -> core::fmt::Result {
        let end = self.len + s.len();
        let dst = self.buf.get_mut(self.len..end).ok_or(core::fmt::Error)?;
        dst.copy_from_slice(s.as_bytes());
        self.len = end;
        Ok(())
    }
}

impl Line {
    fn new() -> Self {
        Self {
            buf: [0; 256],
            len: 0,
        }
    }
    fn as_str(&self) -> &str {
        core::str::from_utf8(self.buf.get(..self.len).unwrap_or(&[])).unwrap_or("")
    }
}

/// Runs the table in one precision; returns (cases, failures).
fn run<T: fivebar_core::nalgebra::RealField + Copy>(
    prec: &str,
    bits: impl Fn(T) -> (u64, f64),
    tol: impl Fn(&Case) -> f64,
) -> (usize, usize) {
    let mut tick = eval::tick::<T>();
    let (mut n, mut failed) = (0, 0);
    for (i, c) in CASES.iter().enumerate() {
        let out = match (c.kind, tick.as_mut()) {
            (Kind::Tick, Some(t)) => eval_tick(t, &c.x),
            (Kind::Tick, None) => None,
            (k, _) => eval::eval::<T>(k, &c.x),
        };
        n += 1;
        let mut line = Line::new();
        let Some(out) = out else {
            failed += 1;
            let _ = writeln!(line, "E {i} {prec} error");
            hprint!("{}", line.as_str());
            continue;
        };
        let m = c.kind.outputs();
        let _ = write!(line, "R {i} {prec}");
        let mut got = [0.0f64; MAX_OUT];
        for (g, v) in got.iter_mut().zip(out.iter()).take(m) {
            let (b, f) = bits(*v);
            *g = f;
            let _ = if prec == "f64" {
                write!(line, " {b:016x}")
            } else {
                write!(line, " {b:08x}")
            };
        }
        let _ = writeln!(line);
        hprint!("{}", line.as_str());
        // rel_error is never NaN (a NaN output counts as an infinite error).
        if rel_error(&got[..m], &c.f64[..m]) > tol(c) {
            failed += 1;
        }
    }
    (n, failed)
}

#[entry]
fn main() -> ! {
    let (n64, f64_failed) = run::<f64>("f64", |x| (x.to_bits(), x), |_| F64_TOL);
    let (n32, f32_failed) = run::<f32>(
        "f32",
        |x| (u64::from(x.to_bits()), f64::from(x)),
        |c| c.tol32,
    );
    cortex_m_semihosting::hprintln!(
        "S chip: f64 {} of {n64} within tolerance, f32 {} of {n32}",
        n64 - f64_failed,
        n32 - f32_failed
    );
    common::exit(f64_failed == 0 && f32_failed == 0)
}

//! Processor in the loop: the paper's whole tick in f32 (`eval::tick_for`), driven over
//! UART0 (CMSDK APB UART at 0x4000_4000, QEMU's first `-serial`) by a host that runs the
//! plant (`examples/pil.rs`). Little-endian frames:
//!
//! - host → chip, once: the circle's duration, f64 (8 bytes);
//! - host → chip, each tick: k (u32), count A (i32), count C (i32); k = u32::MAX ends the
//!   run (semihosting exit, status 0);
//! - chip → host, each tick: torque A, torque C (f32, N m), flags (u8: 1 degraded,
//!   2 saturated A, 4 saturated C, 8 error: zero torque).
//!
//! Nothing is printed over semihosting: the UART and QEMU's stdout may be the same stream.
#![no_std]
#![no_main]

#[allow(dead_code)]
#[path = "../common.rs"]
mod common;
#[allow(dead_code)]
#[path = "../eval.rs"]
mod eval;

use core::ptr::{read_volatile, write_volatile};

use cortex_m_rt::entry;

/// UART0 of mps2-an386.
const UART: usize = 0x4000_4000;
const DATA: usize = UART;
const STATE: usize = UART + 0x4;
const CTRL: usize = UART + 0x8;
const BAUDDIV: usize = UART + 0x10;
const TX_FULL: u32 = 1;
const RX_FULL: u32 = 2;

fn reg(addr: usize) -> *mut u32 {
    addr as *mut u32
}

fn uart_init() {
    // SAFETY: the UART's registers on this machine; nothing else touches them.
    unsafe {
        write_volatile(reg(BAUDDIV), 16);
        write_volatile(reg(CTRL), 0b11);
    }
}

fn getc() -> u8 {
    // SAFETY: as in `uart_init`.
    unsafe {
        while read_volatile(reg(STATE)) & RX_FULL == 0 {}
        read_volatile(reg(DATA)) as u8
    }
}

fn putc(b: u8) {
    // SAFETY: as in `uart_init`.
    unsafe {
        while read_volatile(reg(STATE)) & TX_FULL != 0 {}
        write_volatile(reg(DATA), u32::from(b));
    }
}

fn read<const N: usize>() -> [u8; N] {
    core::array::from_fn(|_| getc())
}

#[entry]
fn main() -> ! {
    uart_init();
    let duration = f64::from_le_bytes(read::<8>());
    let Some(mut tick) = eval::tick_for::<f32>(duration) else {
        common::exit(false)
    };
    // Ready: one byte, so that the host starts only once the path is checked.
    putc(b'R');
    loop {
        let k = u32::from_le_bytes(read::<4>());
        let a = i32::from_le_bytes(read::<4>());
        let c = i32::from_le_bytes(read::<4>());
        if k == u32::MAX {
            common::exit(true)
        }
        let o = tick.step(u64::from(k), [i64::from(a), i64::from(c)]);
        let s = o.status;
        let flags = u8::from(s.degraded)
            | u8::from(s.saturated[0]) << 1
            | u8::from(s.saturated[1]) << 2
            | u8::from(s.error.is_some()) << 3;
        for b in o
            .torque
            .x
            .to_le_bytes()
            .into_iter()
            .chain(o.torque.y.to_le_bytes())
        {
            putc(b);
        }
        putc(flags);
    }
}

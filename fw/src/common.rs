//! What the firmware images share: the semihosting exit, a panic handler that fails the run,
//! and the SysTick instruction counter.

use cortex_m::peripheral::SYST;
use cortex_m::peripheral::syst::SystClkSource;
use cortex_m_semihosting::debug;

/// Ends the QEMU run with `ok` as its exit status (0 or 1).
pub fn exit(ok: bool) -> ! {
    debug::exit(if ok {
        debug::EXIT_SUCCESS
    } else {
        debug::EXIT_FAILURE
    });
    // Only a debugger that resumes the program gets here.
    loop {
        cortex_m::asm::wfi();
    }
}

#[panic_handler]
fn panic(info: &core::panic::PanicInfo) -> ! {
    cortex_m_semihosting::hprintln!("panic: {}", info);
    exit(false)
}

/// SysTick counts down at QEMU's 25 MHz system clock on mps2-an386; under `-icount shift=0`
/// virtual time advances 1 ns an instruction, so one count is 40 instructions.
pub const INSNS_PER_COUNT: u64 = 40;

/// The 24-bit SysTick, free-running from its full reload, as an instruction counter.
pub struct Counter(SYST);

impl Counter {
    /// Takes SysTick and starts it counting down from 2^24 - 1, on the core clock, with no
    /// interrupt.
    pub fn start(mut syst: SYST) -> Self {
        syst.set_clock_source(SystClkSource::Core);
        syst.set_reload(0x00ff_ffff);
        syst.clear_current();
        syst.enable_counter();
        Self(syst)
    }

    /// Instructions `f` takes, to the counter's 40-instruction resolution. `f` must take
    /// fewer than 2^24 counts (670 M instructions).
    #[inline(never)]
    pub fn measure(&mut self, f: impl FnOnce()) -> u64 {
        let before = SYST::get_current();
        f();
        let after = SYST::get_current();
        u64::from(before.wrapping_sub(after) & 0x00ff_ffff) * INSNS_PER_COUNT
    }
}

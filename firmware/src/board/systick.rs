//! SysTick, the same on every board: the counter on the core clock (24 bits, counting down,
//! free-running; each board's `init` calls [`start_counter`]), the millisecond [`Clock`]
//! read from it, and, for the `cycles` feature, the timestamps and the calibration loop of a
//! known number of instructions.

#[cfg(feature = "defmt")]
use core::sync::atomic::{AtomicU32, Ordering};

use cortex_m::peripheral::SYST;
use cortex_m::peripheral::syst::SystClkSource;

/// SysTick's counter mask (24 bits).
pub const TICKS_MASK: u32 = (1 << 24) - 1;

/// Starts SysTick free-running on the core clock over its whole 24-bit range (no interrupt).
/// Does nothing when the core peripherals were already taken (a second `init`: it runs).
pub fn start_counter() {
    if let Some(mut p) = cortex_m::Peripherals::take() {
        p.SYST.set_clock_source(SystClkSource::Core);
        p.SYST.set_reload(TICKS_MASK);
        p.SYST.clear_current();
        p.SYST.enable_counter();
    }
}

/// The time of the last [`Clock::now_ms`] reading, for log timestamps.
#[cfg(feature = "defmt")]
static LAST_MS: AtomicU32 = AtomicU32::new(0);

/// Milliseconds from SysTick's counter. Read it at least once per counter wrap (2²⁴ ticks:
/// 0.34 s at 50 MHz, 1.34 s at 12.5 MHz, 0.1 s at 168 MHz).
pub struct Clock {
    /// The counter at the last read.
    last: u32,
    /// Ticks not yet a whole millisecond.
    sub: u32,
    /// Milliseconds since [`Clock::start`] (wrapping).
    ms: u32,
    /// SysTick ticks per millisecond.
    ticks_per_ms: u32,
}

impl Clock {
    /// Starts counting from now (after [`start_counter`]), at `ticks_per_ms` (at least 1).
    pub fn start(ticks_per_ms: u32) -> Self {
        Clock {
            last: SYST::get_current(),
            sub: 0,
            ms: 0,
            ticks_per_ms: ticks_per_ms.max(1),
        }
    }

    /// Milliseconds since [`Clock::start`] (wraps after 49.7 days: compare with
    /// `wrapping_sub`).
    pub fn now_ms(&mut self) -> u32 {
        let now = SYST::get_current();
        // A down-counter: the ticks since the last read, modulo the 2^24 wrap.
        self.sub += self.last.wrapping_sub(now) & TICKS_MASK;
        self.last = now;
        self.ms = self.ms.wrapping_add(self.sub / self.ticks_per_ms);
        self.sub %= self.ticks_per_ms;
        #[cfg(feature = "defmt")]
        LAST_MS.store(self.ms, Ordering::Relaxed);
        self.ms
    }
}

/// The time of the last [`Clock::now_ms`] reading (ms): the timestamp of log lines, which
/// need it without a `&mut Clock`.
#[cfg(feature = "defmt")]
pub fn last_ms() -> u32 {
    LAST_MS.load(Ordering::Relaxed)
}

/// SysTick's counter now (24 bits, counting down at the board's `systick_hz()`): the
/// timestamps of the `cycles` feature. The ticks from `a` to a later `b` are
/// `a.wrapping_sub(b) & TICKS_MASK`.
#[cfg(feature = "cycles")]
pub fn ticks() -> u32 {
    SYST::get_current()
}

/// Runs a loop of exactly `2 * iterations` instructions (`subs`, `bne`) and returns the
/// SysTick ticks it took: the calibration of ticks against instructions under QEMU's icount.
#[cfg(feature = "cycles")]
pub fn calibration_loop(iterations: u32) -> u32 {
    let start = ticks();
    // SAFETY: a register-only countdown loop; no memory, no stack, no flags beyond the
    // condition codes (clobbered by default).
    unsafe {
        core::arch::asm!(
            "2:",
            "subs {n}, #1",
            "bne 2b",
            n = inout(reg) iterations.max(1) => _,
            options(nomem, nostack),
        );
    }
    start.wrapping_sub(ticks()) & TICKS_MASK
}

//! The `cycles` feature's timestamps, the same on every board: SysTick's counter on the core
//! clock (24 bits, counting down, free-running; each board's `init` starts it) and the
//! calibration loop of a known number of instructions.

use cortex_m::peripheral::SYST;

/// SysTick's counter mask (24 bits).
pub const TICKS_MASK: u32 = (1 << 24) - 1;

/// SysTick's counter now (24 bits, counting down at the board's `systick_hz()`): the
/// timestamps of the `cycles` feature. The ticks from `a` to a later `b` are
/// `a.wrapping_sub(b) & TICKS_MASK`.
pub fn ticks() -> u32 {
    SYST::get_current()
}

/// Runs a loop of exactly `2 * iterations` instructions (`subs`, `bne`) and returns the
/// SysTick ticks it took: the calibration of ticks against instructions under QEMU's icount.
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

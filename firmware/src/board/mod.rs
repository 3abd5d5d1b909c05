//! Board support: the serial line to the host and a millisecond clock.
//!
//! Each board module gives `init()`, a non-blocking `read_byte() -> Option<u8>`, a blocking
//! `write_all(&[u8])`, `ticks_per_ms()` (SysTick's rate, for the shared [`Clock`],
//! whose `now_ms(&mut self) -> u32` counts milliseconds, wrapping; `last_ms()` is the last
//! reading, for log timestamps), and `panic_stop()`, the panic handler's stop (the `Stop(Panic)` frame on the
//! line, once it is up).
//!
//! The motors are the host's here (the simulator drives the robot): the fail-safe stop is
//! the `Stop` message. A board on a real coprocessor that switches the motor driver would
//! also drop its motor-enable line when the server stops (and in the panic handler).

// The only place in the crate where `unsafe` is allowed: the board layer does volatile
// reads and writes of memory-mapped peripheral registers through raw pointers, which safe
// Rust cannot express. Everything above it is safe code.
#[cfg(feature = "lm3s6965")]
#[allow(unsafe_code)]
mod lm3s6965;
#[cfg(all(feature = "lm3s6965", feature = "cycles"))]
pub use self::lm3s6965::systick_hz;
#[cfg(feature = "lm3s6965")]
pub use self::lm3s6965::{init, panic_stop, read_byte, ticks_per_ms, write_all};

// With both boards on, only the `compile_error!` below is reported.
#[cfg(all(feature = "stm32f405", not(feature = "lm3s6965")))]
#[allow(unsafe_code)]
mod stm32f405;
#[cfg(all(feature = "stm32f405", not(feature = "lm3s6965"), feature = "cycles"))]
pub use self::stm32f405::systick_hz;
#[cfg(all(feature = "stm32f405", not(feature = "lm3s6965")))]
pub use self::stm32f405::{init, panic_stop, read_byte, ticks_per_ms, write_all};

// SysTick on every board: the millisecond clock, and the `cycles` feature's timestamps and
// calibration loop (inline assembly: the module's one `unsafe`).
#[allow(unsafe_code)]
mod systick;
pub use self::systick::Clock;
#[cfg(feature = "defmt")]
pub use self::systick::last_ms;
#[cfg(feature = "cycles")]
pub use self::systick::{TICKS_MASK, calibration_loop, ticks};

/// The millisecond clock, counting from now at this board's SysTick rate (after [`init`]).
pub fn clock() -> Clock {
    Clock::start(ticks_per_ms())
}

#[cfg(not(any(feature = "lm3s6965", feature = "stm32f405")))]
compile_error!(
    "no board selected: enable `lm3s6965` (on by default) or `stm32f405` (with --no-default-features)"
);
#[cfg(all(feature = "lm3s6965", feature = "stm32f405"))]
compile_error!(
    "two boards selected: `lm3s6965` is on by default, build `stm32f405` with --no-default-features"
);

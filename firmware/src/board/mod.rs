//! Board support: the serial line to the host and a millisecond clock.
//!
//! Each board module gives `init()`, a non-blocking `read_byte() -> Option<u8>`, a blocking
//! `write_all(&[u8])`, a `Clock` whose `now_ms(&mut self) -> u32` counts milliseconds
//! (wrapping), `last_ms()` (the last reading, for log timestamps), and `panic_stop()`, the panic handler's stop (the `Stop(Panic)` frame on the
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
#[cfg(all(feature = "lm3s6965", feature = "defmt"))]
pub use self::lm3s6965::last_ms;
#[cfg(all(feature = "lm3s6965", feature = "cycles"))]
pub use self::lm3s6965::systick_hz;
#[cfg(feature = "lm3s6965")]
pub use self::lm3s6965::{Clock, init, panic_stop, read_byte, write_all};

// With both boards on, only the `compile_error!` below is reported.
#[cfg(all(feature = "stm32f405", not(feature = "lm3s6965")))]
#[allow(unsafe_code)]
mod stm32f405;
#[cfg(all(feature = "stm32f405", not(feature = "lm3s6965"), feature = "defmt"))]
pub use self::stm32f405::last_ms;
#[cfg(all(feature = "stm32f405", not(feature = "lm3s6965"), feature = "cycles"))]
pub use self::stm32f405::systick_hz;
#[cfg(all(feature = "stm32f405", not(feature = "lm3s6965")))]
pub use self::stm32f405::{Clock, init, panic_stop, read_byte, write_all};

// The `cycles` feature's SysTick timestamps and calibration loop (inline assembly).
#[cfg(feature = "cycles")]
#[allow(unsafe_code)]
mod systick;
#[cfg(feature = "cycles")]
pub use self::systick::{TICKS_MASK, calibration_loop, ticks};

#[cfg(not(any(feature = "lm3s6965", feature = "stm32f405")))]
compile_error!(
    "no board selected: enable `lm3s6965` (on by default) or `stm32f405` (with --no-default-features)"
);
#[cfg(all(feature = "lm3s6965", feature = "stm32f405"))]
compile_error!(
    "two boards selected: `lm3s6965` is on by default, build `stm32f405` with --no-default-features"
);

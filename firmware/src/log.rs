//! Logging: `info!`, `warn!` and `error!` are defmt's with the `defmt` feature (frames over
//! semihosting to QEMU's stdout, never on the UART) and nothing without it (their arguments
//! are still type-checked, not formatted). Only rare events are logged: boot, handshake,
//! configure and reset, the fail-safe, bad frames, panics — never per robot step.
//!
//! Read the log on the host with the ELF: `host-sim run ... --link qemu` writes it decoded to
//! `OUT/firmware.log` (see the firmware README).

// The self-check logs only a panic.
#![cfg_attr(feature = "selfcheck", allow(unused_macros))]

#[cfg(feature = "defmt")]
macro_rules! info {
    ($($t:tt)*) => { defmt::info!($($t)*) };
}
#[cfg(feature = "defmt")]
macro_rules! warn {
    ($($t:tt)*) => { defmt::warn!($($t)*) };
}
#[cfg(feature = "defmt")]
macro_rules! error {
    ($($t:tt)*) => { defmt::error!($($t)*) };
}

#[cfg(not(feature = "defmt"))]
macro_rules! info {
    ($fmt:literal $(, $arg:expr)* $(,)?) => {{ $( let _ = &$arg; )* }};
}
#[cfg(not(feature = "defmt"))]
macro_rules! warn {
    ($fmt:literal $(, $arg:expr)* $(,)?) => {{ $( let _ = &$arg; )* }};
}
#[cfg(not(feature = "defmt"))]
macro_rules! error {
    ($fmt:literal $(, $arg:expr)* $(,)?) => {{ $( let _ = &$arg; )* }};
}

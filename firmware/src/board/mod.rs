//! Board support: the serial line to the host.
//!
//! Each board module gives `init()`, a non-blocking `read_byte() -> Option<u8>` and a
//! blocking `write_all(&[u8])`.

// The only place in the crate where `unsafe` is allowed: the board layer does volatile
// reads and writes of memory-mapped peripheral registers through raw pointers, which safe
// Rust cannot express. Everything above it is safe code.
#[cfg(feature = "lm3s6965")]
#[allow(unsafe_code)]
mod lm3s6965;
#[cfg(feature = "lm3s6965")]
pub use self::lm3s6965::{init, read_byte, write_all};

#[cfg(not(feature = "lm3s6965"))]
compile_error!("no board selected: enable the `lm3s6965` feature (on by default)");

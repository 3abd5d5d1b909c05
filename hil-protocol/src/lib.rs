//! # hil-protocol
//!
//! The wire between `host-sim` and the brain core running as firmware: messages, versioned
//! handshake, CRC-checked COBS framing and a streaming decoder. `no_std`, no allocation.
//!
//! Only the protocol version exists so far; the messages follow with the firmware link.
#![no_std]
#![forbid(unsafe_code)]

/// Version of the wire protocol; a host and a core with different versions refuse each other
/// at the handshake.
pub const PROTOCOL_VERSION: u16 = 0;

/// The brain-core version this protocol crate was built against, for the handshake.
pub const CORE_VERSION: &str = brain_core::VERSION;

//! # hil-protocol
//!
//! The wire between `host-sim` and the brain core running as Cortex-M firmware over a serial
//! line: the messages ([`HostMsg`], [`CoreMsg`]), a versioned handshake ([`PROTOCOL_VERSION`],
//! [`SCHEMA`], [`check_hello`]), CRC-checked COBS framing ([`encode`]) and a streaming,
//! resynchronising decoder ([`Decoder`]). `no_std`, no allocation, no `unsafe`.
//!
//! # A frame on the wire
//! ```text
//! COBS( postcard(message) ‖ CRC-32C(postcard(message)) as 4 little-endian bytes ) ‖ 0x00
//! ```
//! postcard is not self-describing: struct fields go in declaration order, integers as
//! varints (signed ones zigzagged), enum variants as varint indices. Message enums are
//! therefore **append-only**: never reorder, remove or insert variants, only add at the end,
//! and bump [`PROTOCOL_VERSION`] when any message changes (see [`LAYOUT`]).
//!
//! # A session
//! 1. The host opens the port, sends a lone [`DELIMITER`] (flushes line noise in the core's
//!    decoder), then [`HostMsg::Hello`].
//! 2. The core answers [`CoreMsg::HelloAck`] — or [`CoreMsg::Error`] with
//!    [`ErrorCode::VersionMismatch`] / [`ErrorCode::SchemaMismatch`] when [`check_hello`]
//!    fails; the host checks the ack with [`check_hello_ack`].
//! 3. [`HostMsg::Configure`] builds the brain; every [`HostMsg::Sensors`] is answered with one
//!    [`CoreMsg::Command`].
//!
//! # Request/response, with one exception
//! Every core message answers one host message, in order, except [`CoreMsg::Stop`]: the
//! core sends it by itself when it commands zero velocity — after the fail-safe timeout
//! (`failsafe_ms` in the `HelloAck`, see [`FAILSAFE_TIMEOUT_MS`]) without sensors, or when it
//! panics (precomputed: [`stop_frame`]). **A host must accept a `Stop` at any time**: while waiting
//! for an answer it records the stop and goes on waiting: a `Stop(SensorTimeout)` never
//! replaces an answer (a request that crossed it is still answered); after a `Stop(Panic)`
//! nothing more comes, and the host's own answer timeout ends the wait.
#![no_std]
#![forbid(unsafe_code)]

mod decoder;
mod failsafe;
mod frame;
mod handshake;
mod msg;

pub use decoder::{
    Decoder, DecoderStats, FrameDecoder, FrameError, HostMsgDecoder, MAX_HOST_DECODED,
};
pub use failsafe::{FAILSAFE_TIMEOUT_MS, STOP_FRAME_LEN, stop_frame};
pub use frame::{
    CRC, CRC_LEN, DELIMITER, EncodeError, MAX_CORE_PAYLOAD, MAX_DECODED, MAX_FRAME,
    MAX_HOST_PAYLOAD, MAX_PAYLOAD, MAX_SENSOR_FRAME, MAX_SHORT_CORE_PAYLOAD, MAX_SHORT_FRAME,
    MAX_TELEMETRY, cobs_max_len, encode,
};
pub use handshake::{
    LAYOUT, Mismatch, PROTOCOL_VERSION, SCHEMA, Version, check_hello, check_hello_ack, fnv1a,
};
pub use msg::{CommandRef, CoreMsg, ErrorCode, HostMsg, MAX_REPORT, Preset, QueryKind, StopReason};

/// The brain-core version this protocol crate was built against (informational; the
/// handshake compares [`PROTOCOL_VERSION`] and [`SCHEMA`]).
pub const CORE_VERSION: &str = brain_core::VERSION;

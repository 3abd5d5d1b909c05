//! # arcos
//!
//! A `no_std`, allocation-free codec for the wire protocol of Pioneer robots (ARCOS, and the
//! simulators that emulate it).
#![no_std]
#![forbid(unsafe_code)]
#![warn(
    clippy::indexing_slicing,
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::panic,
    clippy::arithmetic_side_effects
)]

mod command;
mod error;
mod frame;
pub mod units;

pub use command::{Arg, Command, MAX_INT_ARG, Phase, RawCommand, arg_type, cmd};
pub use error::{DecodeError, EncodeError, ParseError};
pub use frame::{
    CHECKSUM_LEN, COUNT_LEN, HEADER, HEADER_LEN, HEADER0, HEADER1, ID_LEN, MAX_COUNT, MAX_DATA_LEN,
    MAX_FRAME_LEN, MIN_COUNT, PREFIX_LEN, Packet, PacketWriter, Reader, checksum,
};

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
mod config;
mod error;
mod frame;
mod server;
mod sip;
pub mod units;

pub use command::{Arg, Command, MAX_INT_ARG, Phase, RawCommand, arg_type, cmd};
pub use config::{
    CONFIG_PACKET_ID, Config, ConfigExtension, GYRO_TYPE_ANALOG, NO_HIGH_TEMPERATURE_SHUTDOWN,
    RESET_BAUD_AUTOBAUD, SONARS_PER_ARRAY,
};
pub use error::{DecodeError, EncodeError, ParseError};
pub use frame::{
    CHECKSUM_LEN, COUNT_LEN, HEADER, HEADER_LEN, HEADER0, HEADER1, ID_LEN, MAX_COUNT, MAX_DATA_LEN,
    MAX_FRAME_LEN, MIN_COUNT, PREFIX_LEN, Packet, PacketWriter, Reader, checksum,
};
pub use server::{
    P3AT_SUBCLASS, PIONEER_CLASS, SYNC0_ID, SYNC1_ID, SYNC2_ID, ServerPacket, SyncReply,
};
pub use sip::{
    CapacityError, MAX_SIP_SONAR_READINGS, SIP_FIXED_LEN, SIP_ID_MOVING, SIP_ID_STOPPED,
    SONAR_READING_LEN, Sip, SipIo, SonarReading, SonarReadings, flags, stall,
};

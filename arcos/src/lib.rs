//! # arcos
//!
//! The wire protocol of Pioneer robots — ARCOS, the firmware of the Pioneer 3 controller, and
//! the simulators that emulate it (MobileSim, AMRISim) — as a `no_std`, allocation-free codec:
//! a client (the robot brain) sends [`Command`]s and reads [`Sip`]s; a server (a simulated or
//! emulated rover) reads commands and sends SIPs, [`Config`] and the handshake
//! [`SyncReply`]s. Serial line or TCP, the bytes are the same.
//!
//! # A packet on the wire
//! ```text
//! 0xFA 0xFB  count  id  data…  checksum-high checksum-low
//!            └──────── count bytes ─────────────────────┘
//! ```
//! - `count` is the number of bytes after it, checksum included: [`MIN_COUNT`] ..=
//!   [`MAX_COUNT`] (the protocol's 200-byte limit).
//! - `id` is the command number from client to server ([`cmd`]), the packet type from server
//!   to client (0x32/0x33 SIP, 0x20 CONFIG, 0–2 handshake).
//! - Integers in `data` are little endian; strings are NUL-terminated.
//! - The checksum ([`checksum`]) is the sum of the bytes from the id on taken as big-endian
//!   16-bit pairs, wrapping, with an odd last byte XORed in; it is sent high byte first.
//! - Client commands carry at most one argument: [`arg_type::POSITIVE_INT`] (0x3B) or
//!   [`arg_type::NEGATIVE_INT`] (0x1B) and a two-byte magnitude, low byte first; or
//!   [`arg_type::STRING`] (0x2B), a length byte and the bytes.
//!
//! ```
//! use arcos::{Command, MAX_FRAME_LEN};
//! let mut buf = [0u8; MAX_FRAME_LEN];
//! assert_eq!(Command::Vel(300).encode(&mut buf)?, [0xFA, 0xFB, 0x06, 0x0B, 0x3B, 0x2C, 0x01, 0x37, 0x3C]);
//! # Ok::<(), arcos::EncodeError>(())
//! ```
//!
//! # A session
//! 1. The client sends [`Command::Sync0`], [`Command::Sync1`], [`Command::Sync2`], waiting for
//!    each reply; the server echoes the first two and answers SYNC2 with the robot's name,
//!    class and subclass ([`SyncReply::p3at`]).
//! 2. The client sends [`Command::Open`]; the server starts sending a [`Sip`] every cycle
//!    (100 ms on a Pioneer 3).
//! 3. The client sends motion commands ([`Command::Enable`], [`Command::Vel`],
//!    [`Command::RVel`], …) and [`Command::Pulse`] at least every watchdog period; it may ask
//!    for a [`Config`] with [`Command::Config`].
//! 4. [`Command::Close`] ends the session.
//!
//! Bytes in either direction go through a [`Decoder`], which finds frames, checks them and
//! counts faults; [`Command::decode`] (with the connection's [`Phase`], since SYNC0 and PULSE
//! are the same bytes) and [`ServerPacket::decode`] type them.
//!
//! # What is covered
//! - Commands: SYNC0–2, PULSE, OPEN, CLOSE, ENABLE, SETO, SETV, SETRV, SETA, SETRA, VEL, RVEL,
//!   VEL2, ROTATE, HEAD, MOVE, DHEAD, STOP, ESTOP, SONAR, CONFIG typed; any other command as a
//!   [`RawCommand`].
//! - Server packets: SIP (every field ARIA reads), CONFIG (every field ARIA reads), the
//!   handshake replies; anything else as a [`Packet`].
//! - Units and conversions: [`units`].
//!
//! # Sources
//! Read from the public sources of ARIA (AriaCoda: `include/Aria/ArCommands.h`,
//! `src/ArRobotPacket.cpp`, `src/ArBasePacket.cpp`, `src/ArRobotPacketSender.cpp`,
//! `src/ArRobot.cpp` — `processMotorPacket`, `asyncConnectHandler` —,
//! `src/ArRobotConfigPacketReader.cpp`, `src/ArRobotTypes.cpp`) and of AMRISim, the
//! continuation of MobileSim (`EmulatePioneer.cc`, `PioneerRobotModels.world.inc`). Each
//! module names the functions it follows. The code here is written from those descriptions,
//! not translated from them.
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
mod decoder;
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
pub use decoder::{Decoder, DecoderStats};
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

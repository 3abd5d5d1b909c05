//! Server → client packets: the handshake replies and a dispatch over every packet kind this
//! crate types.
//!
//! The handshake is from AMRISim `EmulatePioneer::handleSyncPacket` (`EmulatePioneer.cc`) and
//! ARIA `ArRobot::asyncConnectHandler` (`src/ArRobot.cpp`): the client sends SYNC0, SYNC1,
//! SYNC2 (command numbers 0, 1, 2, no argument); the server echoes SYNC0 and SYNC1 as empty
//! packets with the same id, and answers SYNC2 with id 2 and three NUL-terminated strings —
//! robot name, class and subclass — which ARIA uses to pick the robot's parameters. The
//! client then sends OPEN and SIPs begin.

use crate::config::{CONFIG_PACKET_ID, Config};
use crate::error::{EncodeError, ParseError};
use crate::frame::{Packet, PacketWriter, Reader};
use crate::sip::{SIP_ID_MOVING, SIP_ID_STOPPED, Sip};

/// Packet id of the SYNC0 echo.
pub const SYNC0_ID: u8 = 0;
/// Packet id of the SYNC1 echo.
pub const SYNC1_ID: u8 = 1;
/// Packet id of the SYNC2 reply.
pub const SYNC2_ID: u8 = 2;
/// Robot class a Pioneer reports in its SYNC2 reply.
pub const PIONEER_CLASS: &str = "Pioneer";
/// Robot subclass of a Pioneer 3-AT (ARIA loads `params/p3at.p` for it).
pub const P3AT_SUBCLASS: &str = "p3at";

/// A server's answer to a handshake packet.
///
/// The handshake is from AMRISim `EmulatePioneer::handleSyncPacket` (`EmulatePioneer.cc`) and
/// ARIA `ArRobot::asyncConnectHandler` (`src/ArRobot.cpp`): the client sends SYNC0, SYNC1,
/// SYNC2 (command numbers 0, 1, 2, no argument); the server echoes SYNC0 and SYNC1 as empty
/// packets with the same id, and answers SYNC2 with id 2 and three NUL-terminated strings —
/// robot name, class and subclass — which ARIA uses to pick the robot's parameters. The
/// client then sends OPEN and SIPs begin.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SyncReply<'a> {
    /// Echo of SYNC0.
    Sync0,
    /// Echo of SYNC1.
    Sync1,
    /// Answer to SYNC2: who the robot is.
    Sync2 {
        /// Robot name (AMRISim sends "AMRISim").
        name: &'a str,
        /// Robot class, e.g. [`PIONEER_CLASS`].
        class: &'a str,
        /// Robot subclass, e.g. [`P3AT_SUBCLASS`].
        subclass: &'a str,
    },
}

impl<'a> SyncReply<'a> {
    /// The SYNC2 reply of a Pioneer 3-AT called `name`.
    #[must_use]
    pub const fn p3at(name: &'a str) -> Self {
        Self::Sync2 {
            name,
            class: PIONEER_CLASS,
            subclass: P3AT_SUBCLASS,
        }
    }

    /// The packet id.
    #[must_use]
    pub const fn id(&self) -> u8 {
        match self {
            Self::Sync0 => SYNC0_ID,
            Self::Sync1 => SYNC1_ID,
            Self::Sync2 { .. } => SYNC2_ID,
        }
    }

    /// Frames this reply into `buf` and returns the frame.
    ///
    /// # Errors
    /// [`EncodeError::InvalidString`] for a string with a NUL, [`EncodeError::TooLong`],
    /// [`EncodeError::BufferTooSmall`].
    pub fn encode<'b>(&self, buf: &'b mut [u8]) -> Result<&'b [u8], EncodeError> {
        let mut w = PacketWriter::new(buf, self.id())?;
        if let Self::Sync2 {
            name,
            class,
            subclass,
        } = self
        {
            w.cstr(name)?;
            w.cstr(class)?;
            w.cstr(subclass)?;
        }
        w.finish()
    }

    /// Decodes a handshake reply. SYNC0 and SYNC1 echoes ignore any data; the SYNC2 reply must
    /// carry its three strings.
    ///
    /// # Errors
    /// [`ParseError::WrongId`], [`ParseError::UnterminatedString`], [`ParseError::InvalidUtf8`].
    pub fn decode(packet: Packet<'a>) -> Result<Self, ParseError> {
        match packet.id {
            SYNC0_ID => Ok(Self::Sync0),
            SYNC1_ID => Ok(Self::Sync1),
            SYNC2_ID => {
                let mut r = Reader::new(packet.data);
                Ok(Self::Sync2 {
                    name: r.cstr()?,
                    class: r.cstr()?,
                    subclass: r.cstr()?,
                })
            }
            id => Err(ParseError::WrongId { id }),
        }
    }
}

/// Any server → client packet, typed when this crate knows its id.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[allow(
    clippy::large_enum_variant,
    reason = "no allocation: the SIP's sonar readings are stored inline"
)]
pub enum ServerPacket<'a> {
    /// A handshake reply (ids 0, 1, 2).
    Sync(SyncReply<'a>),
    /// A standard motor status packet (ids 0x32, 0x33).
    Sip(Sip),
    /// A CONFIG reply (id 0x20).
    Config(Config<'a>),
    /// Any other packet (encoder, IO, gyro, simulator packets, ...), untouched.
    Other(Packet<'a>),
}

impl<'a> ServerPacket<'a> {
    /// Decodes a server packet by its id.
    ///
    /// # Errors
    /// The errors of [`SyncReply::decode`], [`Sip::decode`] and [`Config::decode`].
    pub fn decode(packet: Packet<'a>) -> Result<Self, ParseError> {
        Ok(match packet.id {
            SYNC0_ID | SYNC1_ID | SYNC2_ID => Self::Sync(SyncReply::decode(packet)?),
            SIP_ID_STOPPED | SIP_ID_MOVING => Self::Sip(Sip::decode(packet)?),
            CONFIG_PACKET_ID => Self::Config(Config::decode(packet)?),
            _ => Self::Other(packet),
        })
    }

    /// Frames this packet into `buf` and returns the frame.
    ///
    /// # Errors
    /// The errors of the variant's `encode`.
    pub fn encode<'b>(&self, buf: &'b mut [u8]) -> Result<&'b [u8], EncodeError> {
        match self {
            Self::Sync(s) => s.encode(buf),
            Self::Sip(s) => s.encode(buf),
            Self::Config(c) => c.encode(buf),
            Self::Other(p) => p.encode(buf),
        }
    }
}

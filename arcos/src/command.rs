//! Client → server commands: the command numbers, the argument encoding, an untyped
//! [`RawCommand`] for any command and the typed [`Command`] for those a Pioneer 3-AT client
//! uses.
//!
//! Numbers are from AriaCoda `include/Aria/ArCommands.h`. Argument encoding is from
//! `src/ArRobotPacketSender.cpp`: `comInt` writes [`arg_type::POSITIVE_INT`] or
//! [`arg_type::NEGATIVE_INT`] and then the absolute value as two bytes, low byte first;
//! `comStr`/`comStrN` write [`arg_type::STRING`], a length byte and the bytes. How a server
//! reads them is from AMRISim `EmulatePioneer.cc` (`handleCommand`, `getIntFromPacket`).

use crate::error::{EncodeError, ParseError};
use crate::frame::{Packet, PacketWriter, Reader};

/// Command numbers (the packet id of a client command), from `ArCommands.h`.
///
/// The handshake packets `SYNC0`..`SYNC2` share their numbers with [`PULSE`](cmd::PULSE),
/// [`OPEN`](cmd::OPEN) and [`CLOSE`](cmd::CLOSE); which is meant depends on the connection
/// [`Phase`].
pub mod cmd {
    /// Handshake packet 0 (no argument).
    pub const SYNC0: u8 = 0;
    /// Handshake packet 1 (no argument).
    pub const SYNC1: u8 = 1;
    /// Handshake packet 2 (no argument); the server's reply carries the robot's identity.
    pub const SYNC2: u8 = 2;
    /// Keep-alive, resets the server's watchdog (no argument).
    pub const PULSE: u8 = 0;
    /// Starts the controller after the handshake: SIPs begin.
    pub const OPEN: u8 = 1;
    /// Closes the connection.
    pub const CLOSE: u8 = 2;
    /// Sonar polling sequence (string).
    pub const POLLING: u8 = 3;
    /// Enables (1) or disables (0) the motors.
    pub const ENABLE: u8 = 4;
    /// Translational acceleration (positive, mm/s²) or deceleration (negative).
    pub const SETA: u8 = 5;
    /// Maximum translational velocity, mm/s.
    pub const SETV: u8 = 6;
    /// Resets the odometry origin to 0, 0, 0.
    pub const SETO: u8 = 7;
    /// Translational move, mm.
    pub const MOVE: u8 = 8;
    /// Rotational velocity, deg/s (a duplicate of [`RVEL`]).
    pub const ROTATE: u8 = 9;
    /// Maximum rotational velocity, deg/s.
    pub const SETRV: u8 = 10;
    /// Translational velocity, mm/s.
    pub const VEL: u8 = 11;
    /// Turn to an absolute heading, degrees.
    pub const HEAD: u8 = 12;
    /// Turn relative to the current heading, degrees.
    pub const DHEAD: u8 = 13;
    /// Beeps (string of duration/tone pairs).
    pub const SAY: u8 = 15;
    /// Requests CONFIG packets.
    pub const CONFIG: u8 = 18;
    /// Rotational velocity, deg/s.
    pub const RVEL: u8 = 21;
    /// Rotational acceleration (positive, deg/s²) or deceleration (negative).
    pub const SETRA: u8 = 23;
    /// Enables (1) or disables (0) the sonar.
    pub const SONAR: u8 = 28;
    /// Stops the robot (decelerating).
    pub const STOP: u8 = 29;
    /// Independent wheel velocities: high byte left, low byte right, each a signed multiple of
    /// the robot's VEL2 divisor.
    pub const VEL2: u8 = 32;
    /// Bump-stall behavior (0 off, 1 front, 2 rear, 3 both).
    pub const BUMPSTALL: u8 = 44;
    /// Emergency stop, overriding deceleration.
    pub const ESTOP: u8 = 55;
}

/// Argument type bytes, the first data byte of a command that has an argument.
pub mod arg_type {
    /// A non-negative integer follows: two bytes, low byte first.
    pub const POSITIVE_INT: u8 = 0x3B;
    /// A negative integer follows as its absolute value: two bytes, low byte first.
    pub const NEGATIVE_INT: u8 = 0x1B;
    /// A string follows: a length byte, then that many bytes.
    pub const STRING: u8 = 0x2B;
}

/// Largest magnitude an integer argument can carry (two bytes).
pub const MAX_INT_ARG: i32 = u16::MAX as i32;

/// The argument ARIA sends with [`Command::Open`], [`Command::Close`] and
/// [`Command::Config`] (`comInt(..., 1)`).
const ONE: i32 = 1;
/// The argument that enables ([`Command::Enable`], [`Command::Sonar`]).
const ON: i32 = 1;
/// The argument that disables.
const OFF: i32 = 0;

/// A command's argument as it appears on the wire.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Arg<'a> {
    /// No argument: the packet's data is empty.
    None,
    /// An integer, −[`MAX_INT_ARG`] ..= [`MAX_INT_ARG`].
    Int(i32),
    /// A length-prefixed byte string.
    Str(&'a [u8]),
}

/// Any client command, untyped: the command number, its argument and whatever bytes follow
/// the argument (a few commands, e.g. AMRISim's `SETO` with a pose, carry more).
///
/// Numbers are from AriaCoda `include/Aria/ArCommands.h`. Argument encoding is from
/// `src/ArRobotPacketSender.cpp`: `comInt` writes [`arg_type::POSITIVE_INT`] or
/// [`arg_type::NEGATIVE_INT`] and then the absolute value as two bytes, low byte first;
/// `comStr`/`comStrN` write [`arg_type::STRING`], a length byte and the bytes (`comStr` then
/// also the string's NUL, which [`RawCommand::parse`] leaves in `trailing`). How a server
/// reads them is from AMRISim `EmulatePioneer.cc` (`handleCommand`, `getIntFromPacket`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct RawCommand<'a> {
    /// The command number (see [`cmd`]).
    pub id: u8,
    /// The argument.
    pub arg: Arg<'a>,
    /// Bytes after the argument.
    pub trailing: &'a [u8],
}

impl<'a> RawCommand<'a> {
    /// A command with `id` and `arg` and nothing after it.
    #[must_use]
    pub const fn new(id: u8, arg: Arg<'a>) -> Self {
        Self {
            id,
            arg,
            trailing: &[],
        }
    }

    /// Splits a command packet into number, argument and trailing bytes.
    ///
    /// # Errors
    /// [`ParseError::BadArgType`] when the data starts with an unknown argument type byte,
    /// [`ParseError::Truncated`] when the argument is cut short.
    pub fn parse(packet: Packet<'a>) -> Result<Self, ParseError> {
        let mut r = Reader::new(packet.data);
        let arg = if r.is_empty() {
            Arg::None
        } else {
            match r.u8()? {
                arg_type::POSITIVE_INT => Arg::Int(i32::from(r.u16()?)),
                arg_type::NEGATIVE_INT => Arg::Int(i32::from(r.u16()?).wrapping_neg()),
                arg_type::STRING => {
                    let len = r.u8()?;
                    Arg::Str(r.take(usize::from(len))?)
                }
                byte => return Err(ParseError::BadArgType { byte }),
            }
        };
        Ok(Self {
            id: packet.id,
            arg,
            trailing: r.remaining(),
        })
    }

    /// Frames this command into `buf` and returns the frame.
    ///
    /// # Errors
    /// [`EncodeError::ArgumentOutOfRange`], [`EncodeError::InvalidString`] for a string longer
    /// than 255 bytes, [`EncodeError::TooLong`], [`EncodeError::BufferTooSmall`].
    pub fn encode<'b>(&self, buf: &'b mut [u8]) -> Result<&'b [u8], EncodeError> {
        let mut w = PacketWriter::new(buf, self.id)?;
        match self.arg {
            Arg::None => {}
            Arg::Int(value) => {
                let (kind, magnitude) = if value >= 0 {
                    (arg_type::POSITIVE_INT, value.unsigned_abs())
                } else {
                    (arg_type::NEGATIVE_INT, value.unsigned_abs())
                };
                let magnitude =
                    u16::try_from(magnitude).map_err(|_| EncodeError::ArgumentOutOfRange)?;
                w.u8(kind)?;
                w.u16(magnitude)?;
            }
            Arg::Str(bytes) => {
                let len = u8::try_from(bytes.len()).map_err(|_| EncodeError::InvalidString)?;
                w.u8(arg_type::STRING)?;
                w.u8(len)?;
                w.bytes(bytes)?;
            }
        }
        w.bytes(self.trailing)?;
        w.finish()
    }
}

/// Where a connection is, which decides what command numbers 0, 1 and 2 mean.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Phase {
    /// Before the SYNC2 reply: argument-less packets 0, 1, 2 are `SYNC0`..`SYNC2`.
    Handshake,
    /// After the handshake: 0, 1, 2 are `PULSE`, `OPEN`, `CLOSE`.
    Connected,
}

/// The commands a Pioneer 3-AT client sends, typed. Units are the robot's (see
/// [`units`](crate::units)): mm, mm/s, mm/s², degrees, deg/s, deg/s².
///
/// Encodings follow what ARIA sends: [`Open`](Self::Open), [`Close`](Self::Close) and
/// [`Config`](Self::Config) carry the integer 1 (`comInt(..., 1)` in `ArRobot.cpp` and
/// `ArRobotConfigPacketReader.cpp`); [`Pulse`](Self::Pulse), the SYNCs, [`SetO`](Self::SetO),
/// [`Stop`](Self::Stop) and [`EStop`](Self::EStop) carry none. Because `SYNC0` and `PULSE`
/// are the same bytes, decoding takes a [`Phase`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Command {
    /// Handshake packet 0.
    Sync0,
    /// Handshake packet 1.
    Sync1,
    /// Handshake packet 2.
    Sync2,
    /// Keep-alive.
    Pulse,
    /// Starts the controller (SIPs begin).
    Open,
    /// Closes the connection.
    Close,
    /// Enables or disables the motors.
    Enable(bool),
    /// Resets odometry to 0, 0, 0.
    SetO,
    /// Maximum translational velocity, mm/s.
    SetV(i16),
    /// Maximum rotational velocity, deg/s.
    SetRv(i16),
    /// Translational acceleration (positive) or deceleration (negative), mm/s².
    SetA(i16),
    /// Rotational acceleration (positive) or deceleration (negative), deg/s².
    SetRa(i16),
    /// Translational velocity, mm/s.
    Vel(i16),
    /// Rotational velocity, deg/s (positive counter-clockwise).
    RVel(i16),
    /// Independent wheel velocities, each in units of the VEL2 divisor
    /// ([`Conversions::vel2_divisor_mm_s`](crate::units::Conversions::vel2_divisor_mm_s)).
    Vel2 {
        /// Left wheel, divisor units.
        left: i8,
        /// Right wheel, divisor units.
        right: i8,
    },
    /// Rotational velocity, deg/s (the older duplicate of [`RVel`](Self::RVel)).
    Rotate(i16),
    /// Turn to an absolute heading, degrees.
    Head(i16),
    /// Translational move, mm.
    Move(i16),
    /// Turn relative to the current heading, degrees.
    DHead(i16),
    /// Stops the robot.
    Stop,
    /// Emergency stop.
    EStop,
    /// Enables or disables the sonar.
    Sonar(bool),
    /// Requests a CONFIG packet.
    Config,
}

impl Command {
    /// The command number.
    #[must_use]
    pub const fn id(&self) -> u8 {
        match self {
            Self::Sync0 => cmd::SYNC0,
            Self::Sync1 => cmd::SYNC1,
            Self::Sync2 => cmd::SYNC2,
            Self::Pulse => cmd::PULSE,
            Self::Open => cmd::OPEN,
            Self::Close => cmd::CLOSE,
            Self::Enable(_) => cmd::ENABLE,
            Self::SetO => cmd::SETO,
            Self::SetV(_) => cmd::SETV,
            Self::SetRv(_) => cmd::SETRV,
            Self::SetA(_) => cmd::SETA,
            Self::SetRa(_) => cmd::SETRA,
            Self::Vel(_) => cmd::VEL,
            Self::RVel(_) => cmd::RVEL,
            Self::Vel2 { .. } => cmd::VEL2,
            Self::Rotate(_) => cmd::ROTATE,
            Self::Head(_) => cmd::HEAD,
            Self::Move(_) => cmd::MOVE,
            Self::DHead(_) => cmd::DHEAD,
            Self::Stop => cmd::STOP,
            Self::EStop => cmd::ESTOP,
            Self::Sonar(_) => cmd::SONAR,
            Self::Config => cmd::CONFIG,
        }
    }

    /// The phase in which this command is sent (and decodes back to itself).
    #[must_use]
    pub const fn phase(&self) -> Phase {
        match self {
            Self::Sync0 | Self::Sync1 | Self::Sync2 => Phase::Handshake,
            _ => Phase::Connected,
        }
    }

    /// The untyped command as it goes on the wire.
    #[must_use]
    pub fn to_raw(&self) -> RawCommand<'static> {
        let arg = match *self {
            Self::Sync0
            | Self::Sync1
            | Self::Sync2
            | Self::Pulse
            | Self::SetO
            | Self::Stop
            | Self::EStop => Arg::None,
            Self::Open | Self::Close | Self::Config => Arg::Int(ONE),
            Self::Enable(on) | Self::Sonar(on) => Arg::Int(if on { ON } else { OFF }),
            Self::SetV(v)
            | Self::SetRv(v)
            | Self::SetA(v)
            | Self::SetRa(v)
            | Self::Vel(v)
            | Self::RVel(v)
            | Self::Rotate(v)
            | Self::Head(v)
            | Self::Move(v)
            | Self::DHead(v) => Arg::Int(i32::from(v)),
            Self::Vel2 { left, right } => Arg::Int(i32::from(vel2_pack(left, right))),
        };
        RawCommand::new(self.id(), arg)
    }

    /// Frames this command into `buf` and returns the frame.
    ///
    /// # Errors
    /// [`EncodeError::BufferTooSmall`] when `buf` is shorter than the frame (at most 9 bytes).
    pub fn encode<'b>(&self, buf: &'b mut [u8]) -> Result<&'b [u8], EncodeError> {
        self.to_raw().encode(buf)
    }

    /// Decodes a command packet, as a server reads it in `phase`.
    ///
    /// Commands without an argument accept and ignore one (AMRISim does); commands with an
    /// integer argument require it.
    ///
    /// # Errors
    /// [`ParseError::UnknownCommand`] for a number not typed here (use [`RawCommand`]),
    /// [`ParseError::MissingArgument`], [`ParseError::WrongArgType`],
    /// [`ParseError::ArgumentOutOfRange`], and the errors of [`RawCommand::parse`].
    pub fn decode(packet: Packet<'_>, phase: Phase) -> Result<Self, ParseError> {
        let raw = RawCommand::parse(packet)?;
        let id = raw.id;
        let int = || match raw.arg {
            Arg::Int(v) => Ok(v),
            Arg::None => Err(ParseError::MissingArgument { id }),
            Arg::Str(_) => Err(ParseError::WrongArgType { id }),
        };
        let short = || {
            int().and_then(|v| {
                i16::try_from(v).map_err(|_| ParseError::ArgumentOutOfRange { id, value: v })
            })
        };
        let handshake = phase == Phase::Handshake && raw.arg == Arg::None;
        Ok(match id {
            cmd::SYNC0 if handshake => Self::Sync0,
            cmd::SYNC1 if handshake => Self::Sync1,
            cmd::SYNC2 if handshake => Self::Sync2,
            cmd::PULSE => Self::Pulse,
            cmd::OPEN => Self::Open,
            cmd::CLOSE => Self::Close,
            cmd::ENABLE => Self::Enable(int()? != OFF),
            cmd::SETO => Self::SetO,
            cmd::SETV => Self::SetV(short()?),
            cmd::SETRV => Self::SetRv(short()?),
            cmd::SETA => Self::SetA(short()?),
            cmd::SETRA => Self::SetRa(short()?),
            cmd::VEL => Self::Vel(short()?),
            cmd::RVEL => Self::RVel(short()?),
            cmd::VEL2 => {
                let (left, right) = vel2_unpack(int()?);
                Self::Vel2 { left, right }
            }
            cmd::ROTATE => Self::Rotate(short()?),
            cmd::HEAD => Self::Head(short()?),
            cmd::MOVE => Self::Move(short()?),
            cmd::DHEAD => Self::DHead(short()?),
            cmd::STOP => Self::Stop,
            cmd::ESTOP => Self::EStop,
            cmd::SONAR => Self::Sonar(int()? != OFF),
            cmd::CONFIG => Self::Config,
            _ => return Err(ParseError::UnknownCommand { id }),
        })
    }
}

/// VEL2's argument: the left wheel in the high byte, the right in the low byte, taken as one
/// signed 16-bit integer (ARIA's `com2Bytes` passes `(high << 8) + low` to `comInt`, whose
/// parameter is a `short`).
fn vel2_pack(left: i8, right: i8) -> i16 {
    let [high] = left.to_be_bytes();
    let [low] = right.to_be_bytes();
    i16::from_be_bytes([high, low])
}

/// Splits VEL2's argument back into (left, right): the low 16 bits of the integer, two's
/// complement, as AMRISim does with `(char)intVal` and `(char)(intVal >> 8)`.
fn vel2_unpack(value: i32) -> (i8, i8) {
    let [right, left, ..] = value.to_le_bytes();
    (i8::from_le_bytes([left]), i8::from_le_bytes([right]))
}

//! The three error types: writing a packet ([`EncodeError`]), framing bytes off the wire
//! ([`DecodeError`]) and reading the fields of a well-framed packet ([`ParseError`]).

use core::fmt;

/// Why a packet could not be written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EncodeError {
    /// The caller's buffer is too short for the packet ([`MAX_FRAME_LEN`](crate::MAX_FRAME_LEN)
    /// bytes always suffice).
    BufferTooSmall,
    /// The packet would exceed the protocol's byte count limit of
    /// [`MAX_COUNT`](crate::MAX_COUNT).
    TooLong,
    /// A string contains a NUL byte (strings on the wire are NUL-terminated), or a
    /// length-prefixed string argument is longer than a length byte can say.
    InvalidString,
    /// An integer argument's magnitude does not fit the two bytes that carry it.
    ArgumentOutOfRange,
    /// A [`Sip`](crate::Sip) has an optional trailing field set after one that is `None`;
    /// trailing fields are positional, so a later one cannot be sent without the earlier.
    TailGap,
}

/// Why bytes off the wire do not form a packet.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DecodeError {
    /// The frame does not start with [`HEADER`](crate::HEADER).
    BadHeader,
    /// The byte count is below [`MIN_COUNT`](crate::MIN_COUNT) (no room for an id and a
    /// checksum).
    ShortCount {
        /// The byte count received.
        count: u8,
    },
    /// The byte count is above [`MAX_COUNT`](crate::MAX_COUNT).
    Oversize {
        /// The byte count received.
        count: u8,
    },
    /// A whole frame given to [`Packet::parse_frame`](crate::Packet::parse_frame) is not as long
    /// as its byte count says.
    LengthMismatch {
        /// Frame length the byte count implies.
        expected: usize,
        /// Frame length given.
        actual: usize,
    },
    /// The checksum does not match the packet's bytes.
    BadChecksum {
        /// Checksum computed over the received id and data.
        computed: u16,
        /// Checksum carried by the packet.
        received: u16,
    },
}

/// Why a well-framed packet's contents are not the packet asked for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParseError {
    /// The packet id is not one this type decodes.
    WrongId {
        /// The id received.
        id: u8,
    },
    /// A client command number this crate does not type (see [`RawCommand`](crate::RawCommand)
    /// for access to any command).
    UnknownCommand {
        /// The command number received.
        id: u8,
    },
    /// The packet ends before a field it must carry.
    Truncated,
    /// An argument type byte that is none of the [`arg_type`](crate::arg_type) values.
    BadArgType {
        /// The byte found where the argument type belongs.
        byte: u8,
    },
    /// A command that takes an integer argument came without one.
    MissingArgument {
        /// The command number.
        id: u8,
    },
    /// A command that takes an integer argument came with a string.
    WrongArgType {
        /// The command number.
        id: u8,
    },
    /// An integer argument outside the range of the typed field.
    ArgumentOutOfRange {
        /// The command number.
        id: u8,
        /// The argument received.
        value: i32,
    },
    /// A string field without its terminating NUL.
    UnterminatedString,
    /// A string field that is not UTF-8.
    InvalidUtf8,
    /// A SIP announces more sonar readings than fit in one packet.
    TooManySonarReadings {
        /// The reading count received.
        count: u8,
    },
}

impl fmt::Display for EncodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::BufferTooSmall => f.write_str("output buffer too small for the packet"),
            Self::TooLong => write!(
                f,
                "packet longer than the protocol's {} byte count",
                crate::MAX_COUNT
            ),
            Self::InvalidString => f.write_str("string contains NUL or is too long"),
            Self::ArgumentOutOfRange => f.write_str("integer argument does not fit two bytes"),
            Self::TailGap => f.write_str("optional SIP field set after an unset one"),
        }
    }
}

impl fmt::Display for DecodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::BadHeader => f.write_str("frame does not start with 0xFA 0xFB"),
            Self::ShortCount { count } => write!(
                f,
                "byte count {count} below the minimum {}",
                crate::MIN_COUNT
            ),
            Self::Oversize { count } => write!(
                f,
                "byte count {count} above the maximum {}",
                crate::MAX_COUNT
            ),
            Self::LengthMismatch { expected, actual } => {
                write!(f, "frame is {actual} bytes, its count says {expected}")
            }
            Self::BadChecksum { computed, received } => write!(
                f,
                "checksum mismatch: computed {computed:#06x}, received {received:#06x}"
            ),
        }
    }
}

impl fmt::Display for ParseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::WrongId { id } => write!(f, "unexpected packet id {id:#04x}"),
            Self::UnknownCommand { id } => write!(f, "unknown command number {id}"),
            Self::Truncated => f.write_str("packet ends before a required field"),
            Self::BadArgType { byte } => write!(f, "bad argument type byte {byte:#04x}"),
            Self::MissingArgument { id } => write!(f, "command {id} needs an integer argument"),
            Self::WrongArgType { id } => write!(f, "command {id} takes an integer, not a string"),
            Self::ArgumentOutOfRange { id, value } => {
                write!(f, "argument {value} out of range for command {id}")
            }
            Self::UnterminatedString => f.write_str("string field without NUL terminator"),
            Self::InvalidUtf8 => f.write_str("string field is not UTF-8"),
            Self::TooManySonarReadings { count } => {
                write!(f, "{count} sonar readings do not fit one SIP")
            }
        }
    }
}

impl core::error::Error for EncodeError {}
impl core::error::Error for DecodeError {}
impl core::error::Error for ParseError {}

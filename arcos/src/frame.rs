//! The packet frame shared by both directions, its checksum, and the little-endian field
//! writer and reader every typed packet is built on.
//!
//! Layout and checksum follow AriaCoda `src/ArRobotPacket.cpp` (`finalizePacket`,
//! `calcCheckSum`, `verifyCheckSum`); field encodings follow `src/ArBasePacket.cpp`
//! (`uByte2ToBuf` and friends write the low byte first, `strToBuf` writes the string and its
//! NUL, `bufToStr` reads up to a NUL).

use crate::error::{DecodeError, EncodeError, ParseError};

/// First header byte.
pub const HEADER0: u8 = 0xFA;
/// Second header byte.
pub const HEADER1: u8 = 0xFB;
/// The two header bytes that start every packet.
pub const HEADER: [u8; 2] = [HEADER0, HEADER1];
/// Bytes of the header.
pub const HEADER_LEN: usize = HEADER.len();
/// Bytes of the byte count that follows the header.
pub const COUNT_LEN: usize = 1;
/// Bytes of the packet id (a command number, client to server).
pub const ID_LEN: usize = 1;
/// Bytes of the checksum that ends every packet.
pub const CHECKSUM_LEN: usize = 2;
/// Smallest valid byte count: an id and the checksum, no data.
pub const MIN_COUNT: u8 = 3;
/// Largest valid byte count (the protocol's 200-byte packet limit).
pub const MAX_COUNT: u8 = 200;
/// Most data bytes (after the id, before the checksum) one packet can carry.
pub const MAX_DATA_LEN: usize = MAX_COUNT as usize - ID_LEN - CHECKSUM_LEN;
/// Bytes before the id: header and byte count.
pub const PREFIX_LEN: usize = HEADER_LEN + COUNT_LEN;
/// Longest frame on the wire, header to checksum; a buffer this long fits any packet.
pub const MAX_FRAME_LEN: usize = PREFIX_LEN + MAX_COUNT as usize;

/// Offset of the byte count in a frame.
const COUNT_OFFSET: usize = HEADER_LEN;
/// Offset of the id in a frame.
const ID_OFFSET: usize = PREFIX_LEN;
/// Bytes a packet must have before its data: header, count, id.
const DATA_OFFSET: usize = ID_OFFSET + ID_LEN;

/// The packet checksum over `bytes` (the id and the data, not the header, count or checksum):
/// the sum of the bytes taken as big-endian 16-bit pairs, wrapping at 16 bits, with an odd
/// last byte XORed into the low byte. It is sent high byte first.
#[must_use]
pub fn checksum(bytes: &[u8]) -> u16 {
    checksum_of(bytes.iter().copied())
}

/// [`checksum`] over bytes from an iterator (so an id and its data need not be contiguous).
fn checksum_of(bytes: impl IntoIterator<Item = u8>) -> u16 {
    let mut sum: u16 = 0;
    let mut high: Option<u8> = None;
    for byte in bytes {
        match high.take() {
            None => high = Some(byte),
            Some(h) => sum = sum.wrapping_add(u16::from_be_bytes([h, byte])),
        }
    }
    if let Some(last) = high {
        sum ^= u16::from(last);
    }
    sum
}

/// A packet without its framing: the id (the command number for client commands, the packet
/// type for server packets) and the data between the id and the checksum.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Packet<'a> {
    /// The packet id.
    pub id: u8,
    /// The bytes after the id, checksum excluded.
    pub data: &'a [u8],
}

impl<'a> Packet<'a> {
    /// A packet with `id` and `data`.
    #[must_use]
    pub const fn new(id: u8, data: &'a [u8]) -> Self {
        Self { id, data }
    }

    /// Frames this packet into `buf`: header, byte count, id, data, checksum. Returns the
    /// frame, a prefix of `buf`.
    ///
    /// # Errors
    /// [`EncodeError::TooLong`] when the data exceeds [`MAX_DATA_LEN`],
    /// [`EncodeError::BufferTooSmall`] when `buf` cannot hold the frame.
    pub fn encode<'b>(&self, buf: &'b mut [u8]) -> Result<&'b [u8], EncodeError> {
        let mut w = PacketWriter::new(buf, self.id)?;
        w.bytes(self.data)?;
        w.finish()
    }

    /// Parses one whole frame (header through checksum, nothing more).
    ///
    /// # Errors
    /// [`DecodeError::BadHeader`], [`DecodeError::ShortCount`], [`DecodeError::Oversize`],
    /// [`DecodeError::LengthMismatch`] when `frame` is not exactly as long as its count says,
    /// [`DecodeError::BadChecksum`].
    pub fn parse_frame(frame: &'a [u8]) -> Result<Self, DecodeError> {
        let (header, rest) = frame
            .split_at_checked(HEADER_LEN)
            .ok_or(DecodeError::BadHeader)?;
        if header != HEADER {
            return Err(DecodeError::BadHeader);
        }
        let (&count, body) = rest.split_first().ok_or(DecodeError::LengthMismatch {
            expected: PREFIX_LEN,
            actual: frame.len(),
        })?;
        check_count(count)?;
        let expected = PREFIX_LEN.saturating_add(usize::from(count));
        if body.len() != usize::from(count) {
            return Err(DecodeError::LengthMismatch {
                expected,
                actual: frame.len(),
            });
        }
        verify_body(body)
    }

    /// This packet's checksum.
    #[must_use]
    pub fn checksum(&self) -> u16 {
        checksum_of(core::iter::once(self.id).chain(self.data.iter().copied()))
    }
}

/// Checks a byte count against [`MIN_COUNT`] and [`MAX_COUNT`].
pub(crate) fn check_count(count: u8) -> Result<(), DecodeError> {
    if count < MIN_COUNT {
        Err(DecodeError::ShortCount { count })
    } else if count > MAX_COUNT {
        Err(DecodeError::Oversize { count })
    } else {
        Ok(())
    }
}

/// Verifies the checksum of `body` (id, data, checksum; at least [`MIN_COUNT`] bytes) and splits
/// it into a [`Packet`].
pub(crate) fn verify_body(body: &[u8]) -> Result<Packet<'_>, DecodeError> {
    let payload_len = body.len().saturating_sub(CHECKSUM_LEN);
    let (payload, sum) = body
        .split_at_checked(payload_len)
        .ok_or(DecodeError::ShortCount { count: 0 })?;
    let received = match sum {
        [high, low] => u16::from_be_bytes([*high, *low]),
        _ => {
            return Err(DecodeError::ShortCount {
                count: u8::try_from(body.len()).unwrap_or(u8::MAX),
            });
        }
    };
    let computed = checksum(payload);
    if computed != received {
        return Err(DecodeError::BadChecksum { computed, received });
    }
    let (&id, data) = payload.split_first().ok_or(DecodeError::ShortCount {
        count: u8::try_from(body.len()).unwrap_or(u8::MAX),
    })?;
    Ok(Packet { id, data })
}

/// Writes one packet into a caller's buffer: the header and id on creation, fields in order,
/// then byte count and checksum on [`finish`](Self::finish).
///
/// Integers are little endian (low byte first), as ARIA's `ArBasePacket` writes them; strings
/// are written with their NUL terminator.
#[derive(Debug)]
pub struct PacketWriter<'b> {
    buf: &'b mut [u8],
    len: usize,
}

impl<'b> PacketWriter<'b> {
    /// Starts a packet with `id` in `buf`.
    ///
    /// # Errors
    /// [`EncodeError::BufferTooSmall`] when `buf` cannot hold even an empty packet.
    pub fn new(buf: &'b mut [u8], id: u8) -> Result<Self, EncodeError> {
        let start = buf
            .get_mut(..DATA_OFFSET)
            .ok_or(EncodeError::BufferTooSmall)?;
        start.copy_from_slice(&[HEADER0, HEADER1, 0, id]);
        Ok(Self {
            buf,
            len: DATA_OFFSET,
        })
    }

    /// Data bytes written so far.
    #[must_use]
    pub fn data_len(&self) -> usize {
        self.len.saturating_sub(DATA_OFFSET)
    }

    /// Appends raw bytes.
    ///
    /// # Errors
    /// [`EncodeError::TooLong`] when they would take the packet past [`MAX_COUNT`] (whatever
    /// the buffer's size), [`EncodeError::BufferTooSmall`] when they do not fit the buffer.
    pub fn bytes(&mut self, bytes: &[u8]) -> Result<(), EncodeError> {
        let end = self
            .len
            .checked_add(bytes.len())
            .filter(|end| *end <= MAX_FRAME_LEN - CHECKSUM_LEN)
            .ok_or(EncodeError::TooLong)?;
        self.buf
            .get_mut(self.len..end)
            .ok_or(EncodeError::BufferTooSmall)?
            .copy_from_slice(bytes);
        self.len = end;
        Ok(())
    }

    /// Appends a byte.
    ///
    /// # Errors
    /// [`EncodeError::BufferTooSmall`].
    pub fn u8(&mut self, value: u8) -> Result<(), EncodeError> {
        self.bytes(&[value])
    }

    /// Appends a signed byte.
    ///
    /// # Errors
    /// [`EncodeError::BufferTooSmall`].
    pub fn i8(&mut self, value: i8) -> Result<(), EncodeError> {
        self.bytes(&value.to_le_bytes())
    }

    /// Appends a 16-bit unsigned integer, low byte first.
    ///
    /// # Errors
    /// [`EncodeError::BufferTooSmall`].
    pub fn u16(&mut self, value: u16) -> Result<(), EncodeError> {
        self.bytes(&value.to_le_bytes())
    }

    /// Appends a 16-bit signed integer, low byte first.
    ///
    /// # Errors
    /// [`EncodeError::BufferTooSmall`].
    pub fn i16(&mut self, value: i16) -> Result<(), EncodeError> {
        self.bytes(&value.to_le_bytes())
    }

    /// Appends a 32-bit unsigned integer, low byte first.
    ///
    /// # Errors
    /// [`EncodeError::BufferTooSmall`].
    pub fn u32(&mut self, value: u32) -> Result<(), EncodeError> {
        self.bytes(&value.to_le_bytes())
    }

    /// Appends a string and its NUL terminator.
    ///
    /// # Errors
    /// [`EncodeError::InvalidString`] when `s` contains a NUL,
    /// [`EncodeError::BufferTooSmall`].
    pub fn cstr(&mut self, s: &str) -> Result<(), EncodeError> {
        if s.as_bytes().contains(&0) {
            return Err(EncodeError::InvalidString);
        }
        self.bytes(s.as_bytes())?;
        self.u8(0)
    }

    /// Writes the byte count and checksum and returns the whole frame, a prefix of the buffer.
    ///
    /// # Errors
    /// [`EncodeError::TooLong`] when the packet exceeds [`MAX_COUNT`],
    /// [`EncodeError::BufferTooSmall`] when the checksum does not fit.
    pub fn finish(self) -> Result<&'b [u8], EncodeError> {
        let Self { buf, len } = self;
        let count = len
            .saturating_sub(ID_OFFSET)
            .checked_add(CHECKSUM_LEN)
            .and_then(|c| u8::try_from(c).ok())
            .filter(|c| *c <= MAX_COUNT)
            .ok_or(EncodeError::TooLong)?;
        let sum = checksum(buf.get(ID_OFFSET..len).ok_or(EncodeError::BufferTooSmall)?);
        let end = len
            .checked_add(CHECKSUM_LEN)
            .ok_or(EncodeError::BufferTooSmall)?;
        buf.get_mut(len..end)
            .ok_or(EncodeError::BufferTooSmall)?
            .copy_from_slice(&sum.to_be_bytes());
        *buf.get_mut(COUNT_OFFSET)
            .ok_or(EncodeError::BufferTooSmall)? = count;
        let buf: &'b [u8] = buf;
        buf.get(..end).ok_or(EncodeError::BufferTooSmall)
    }
}

/// Reads the fields of a packet's data in order, little endian, as ARIA's `ArBasePacket`
/// `bufTo*` functions do — but reports a short packet instead of reading zeros.
#[derive(Clone, Copy, Debug)]
pub struct Reader<'a> {
    rest: &'a [u8],
}

impl<'a> Reader<'a> {
    /// A reader over `data`.
    #[must_use]
    pub const fn new(data: &'a [u8]) -> Self {
        Self { rest: data }
    }

    /// Bytes not read yet.
    #[must_use]
    pub const fn remaining(&self) -> &'a [u8] {
        self.rest
    }

    /// Whether every byte has been read.
    #[must_use]
    pub const fn is_empty(&self) -> bool {
        self.rest.is_empty()
    }

    /// Takes the next `n` bytes.
    ///
    /// # Errors
    /// [`ParseError::Truncated`] when fewer remain.
    pub fn take(&mut self, n: usize) -> Result<&'a [u8], ParseError> {
        let (taken, rest) = self.rest.split_at_checked(n).ok_or(ParseError::Truncated)?;
        self.rest = rest;
        Ok(taken)
    }

    fn array<const N: usize>(&mut self) -> Result<[u8; N], ParseError> {
        self.take(N)?.try_into().map_err(|_| ParseError::Truncated)
    }

    /// Reads a byte.
    ///
    /// # Errors
    /// [`ParseError::Truncated`].
    pub fn u8(&mut self) -> Result<u8, ParseError> {
        self.array().map(u8::from_le_bytes)
    }

    /// Reads a signed byte.
    ///
    /// # Errors
    /// [`ParseError::Truncated`].
    pub fn i8(&mut self) -> Result<i8, ParseError> {
        self.array().map(i8::from_le_bytes)
    }

    /// Reads a 16-bit unsigned integer, low byte first.
    ///
    /// # Errors
    /// [`ParseError::Truncated`].
    pub fn u16(&mut self) -> Result<u16, ParseError> {
        self.array().map(u16::from_le_bytes)
    }

    /// Reads a 16-bit signed integer, low byte first.
    ///
    /// # Errors
    /// [`ParseError::Truncated`].
    pub fn i16(&mut self) -> Result<i16, ParseError> {
        self.array().map(i16::from_le_bytes)
    }

    /// Reads a 32-bit unsigned integer, low byte first.
    ///
    /// # Errors
    /// [`ParseError::Truncated`].
    pub fn u32(&mut self) -> Result<u32, ParseError> {
        self.array().map(u32::from_le_bytes)
    }

    /// Reads a NUL-terminated string (the NUL is consumed, not returned).
    ///
    /// # Errors
    /// [`ParseError::UnterminatedString`] when no NUL follows, [`ParseError::InvalidUtf8`].
    pub fn cstr(&mut self) -> Result<&'a str, ParseError> {
        let end = self
            .rest
            .iter()
            .position(|b| *b == 0)
            .ok_or(ParseError::UnterminatedString)?;
        let s = self.take(end)?;
        self.take(1)?;
        core::str::from_utf8(s).map_err(|_| ParseError::InvalidUtf8)
    }

    /// Reads a byte, or gives 0 without reading when none remains (ARIA's reading past the
    /// end).
    pub fn u8_or_zero(&mut self) -> u8 {
        self.u8().unwrap_or(0)
    }

    /// Reads a signed byte, or gives `default` without reading when none remains.
    pub fn i8_or(&mut self, default: i8) -> i8 {
        self.i8().unwrap_or(default)
    }

    /// Reads a 16-bit unsigned integer, or gives 0 without reading when fewer than two bytes
    /// remain.
    pub fn u16_or_zero(&mut self) -> u16 {
        self.u16().unwrap_or(0)
    }

    /// Reads a 16-bit signed integer, or gives 0 without reading when fewer than two bytes
    /// remain.
    pub fn i16_or_zero(&mut self) -> i16 {
        self.i16().unwrap_or(0)
    }

    /// Reads a 32-bit unsigned integer, or gives 0 without reading when fewer than four bytes
    /// remain.
    pub fn u32_or_zero(&mut self) -> u32 {
        self.u32().unwrap_or(0)
    }

    /// Reads a string the way ARIA's `bufToStr` does: up to a NUL, or to the end of the data
    /// when there is none; empty when nothing remains.
    ///
    /// # Errors
    /// [`ParseError::InvalidUtf8`].
    pub fn cstr_lenient(&mut self) -> Result<&'a str, ParseError> {
        if self.rest.contains(&0) {
            self.cstr()
        } else {
            let s = self.rest;
            self.rest = &[];
            core::str::from_utf8(s).map_err(|_| ParseError::InvalidUtf8)
        }
    }
}

//! A streaming decoder fed one byte at a time, for either direction of the link.
//!
//! It hunts for the header `0xFA 0xFB`, reads the byte count, rejects counts outside
//! [`MIN_COUNT`] ..= [`MAX_COUNT`], collects that many bytes and checks the checksum — the
//! receiving side of ARIA's `ArRobotPacketReceiver`, with counters for each kind of fault.
//! After any fault it hunts for the next header.

use crate::error::DecodeError;
#[cfg(doc)]
use crate::frame::MIN_COUNT;
use crate::frame::{HEADER0, HEADER1, MAX_COUNT, Packet, check_count, verify_body};

/// Bytes one header-hunt step discards when a lone first header byte is followed by neither
/// header byte: that byte and the one after it.
const LONE_HEADER_DISCARD: u32 = 2;

/// Counts of what the decoder has seen. Counters saturate at `u32::MAX`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct DecoderStats {
    /// Packets delivered (checksum good).
    pub packets: u32,
    /// Packets dropped for a bad checksum.
    pub bad_checksum: u32,
    /// Headers followed by a byte count above [`MAX_COUNT`].
    pub oversize: u32,
    /// Headers followed by a byte count below [`MIN_COUNT`].
    pub short_count: u32,
    /// Bytes skipped while hunting for a header (not counting the header and count of a
    /// frame rejected for its count).
    pub garbage_bytes: u32,
}

impl DecoderStats {
    /// Frames rejected for any reason.
    #[must_use]
    pub const fn errors(&self) -> u32 {
        self.bad_checksum
            .saturating_add(self.oversize)
            .saturating_add(self.short_count)
    }
}

/// Where the decoder is within a frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum State {
    /// Hunting for [`HEADER0`].
    Header0,
    /// Saw [`HEADER0`], want [`HEADER1`].
    Header1,
    /// Want the byte count.
    Count,
    /// Collecting `count` bytes: id, data, checksum.
    Body,
}

/// The streaming decoder, fed one byte at a time, for either direction of the link. Its
/// buffer holds one packet's id, data and checksum ([`MAX_COUNT`] bytes); it allocates
/// nothing and never panics.
///
/// It hunts for the header `0xFA 0xFB`, reads the byte count, rejects counts outside
/// [`MIN_COUNT`] ..= [`MAX_COUNT`], collects that many bytes and checks the checksum — the
/// receiving side of ARIA's `ArRobotPacketReceiver`, with counters for each kind of fault.
/// After any fault it hunts for the next header.
#[derive(Clone, Debug)]
pub struct Decoder {
    state: State,
    count: u8,
    filled: usize,
    buf: [u8; MAX_COUNT as usize],
    /// What the decoder has seen so far.
    pub stats: DecoderStats,
}

impl Default for Decoder {
    fn default() -> Self {
        Self::new()
    }
}

impl Decoder {
    /// A decoder hunting for a header, with zeroed counters.
    #[must_use]
    pub const fn new() -> Self {
        Self {
            state: State::Header0,
            count: 0,
            filled: 0,
            buf: [0; MAX_COUNT as usize],
            stats: DecoderStats {
                packets: 0,
                bad_checksum: 0,
                oversize: 0,
                short_count: 0,
                garbage_bytes: 0,
            },
        }
    }

    /// Drops any partial frame and hunts for a header again; the counters are kept.
    pub fn reset(&mut self) {
        self.state = State::Header0;
        self.filled = 0;
    }

    /// Whether the decoder is between frames (nothing partial buffered).
    #[must_use]
    pub fn is_idle(&self) -> bool {
        self.state == State::Header0
    }

    /// Feeds one byte. Returns a packet when `byte` completes one, an error when `byte`
    /// completes a rejected frame (a bad count or checksum), and `None` otherwise. Skipped
    /// bytes are only counted.
    pub fn push(&mut self, byte: u8) -> Option<Result<Packet<'_>, DecodeError>> {
        match self.state {
            State::Header0 => {
                if byte == HEADER0 {
                    self.state = State::Header1;
                } else {
                    self.skip(1);
                }
                None
            }
            State::Header1 => {
                if byte == HEADER1 {
                    self.state = State::Count;
                } else if byte == HEADER0 {
                    // The earlier first byte was noise; this one may start the header.
                    self.skip(1);
                } else {
                    self.skip(LONE_HEADER_DISCARD);
                    self.state = State::Header0;
                }
                None
            }
            State::Count => match check_count(byte) {
                Ok(()) => {
                    self.count = byte;
                    self.filled = 0;
                    self.state = State::Body;
                    None
                }
                Err(e) => {
                    match e {
                        DecodeError::Oversize { .. } => {
                            self.stats.oversize = self.stats.oversize.saturating_add(1);
                        }
                        _ => self.stats.short_count = self.stats.short_count.saturating_add(1),
                    }
                    // A rejected count byte may itself start the next header.
                    self.state = if byte == HEADER0 {
                        State::Header1
                    } else {
                        State::Header0
                    };
                    Some(Err(e))
                }
            },
            State::Body => {
                if let Some(slot) = self.buf.get_mut(self.filled) {
                    *slot = byte;
                    self.filled = self.filled.saturating_add(1);
                }
                if self.filled < usize::from(self.count) {
                    return None;
                }
                self.state = State::Header0;
                self.finish()
            }
        }
    }

    /// Checks the collected frame body and counts the outcome.
    fn finish(&mut self) -> Option<Result<Packet<'_>, DecodeError>> {
        let body = self.buf.get(..self.filled).unwrap_or_default();
        let result = verify_body(body);
        let counter = match result {
            Ok(_) => &mut self.stats.packets,
            Err(DecodeError::BadChecksum { .. }) => &mut self.stats.bad_checksum,
            Err(_) => &mut self.stats.short_count,
        };
        *counter = counter.saturating_add(1);
        Some(result)
    }

    fn skip(&mut self, bytes: u32) {
        self.stats.garbage_bytes = self.stats.garbage_bytes.saturating_add(bytes);
    }
}

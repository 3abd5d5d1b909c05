//! The streaming frame decoder.

use core::fmt;

use serde::de::DeserializeOwned;

use crate::frame::{CRC, CRC_LEN, DELIMITER, MAX_FRAME, MAX_HOST_PAYLOAD};

/// Why a frame was dropped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FrameError {
    /// The COBS stuffing is broken: the delimiter came inside a block (a truncated frame or
    /// a lost byte).
    BadCobs,
    /// The frame is shorter than its checksum, or the checksum does not match.
    BadCrc,
    /// The decoded frame would exceed the decoder's buffer; the rest of it, up to the next
    /// delimiter, is discarded.
    Oversize,
    /// The checksum matched but the bytes are not a message of the expected type (or leave
    /// bytes over).
    BadPayload,
}

impl fmt::Display for FrameError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            FrameError::BadCobs => "bad COBS stuffing (truncated frame?)",
            FrameError::BadCrc => "bad CRC",
            FrameError::Oversize => "frame too long",
            FrameError::BadPayload => "payload is not a valid message",
        })
    }
}

/// What a [`Decoder`] has seen since it was made (counters saturate).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct DecoderStats {
    /// Frames delivered (by [`Decoder::push`]: decoded into a message).
    pub frames_ok: u32,
    /// Frames dropped for [`FrameError::BadCobs`].
    pub bad_cobs: u32,
    /// Frames dropped for [`FrameError::BadCrc`].
    pub bad_crc: u32,
    /// Frames dropped for [`FrameError::Oversize`].
    pub oversize: u32,
    /// Frames dropped for [`FrameError::BadPayload`] (only [`Decoder::push`] counts these).
    pub bad_payload: u32,
}

impl DecoderStats {
    /// All dropped frames.
    pub fn errors(&self) -> u32 {
        self.bad_cobs
            .saturating_add(self.bad_crc)
            .saturating_add(self.oversize)
            .saturating_add(self.bad_payload)
    }

    fn count(&mut self, e: FrameError) {
        let c = match e {
            FrameError::BadCobs => &mut self.bad_cobs,
            FrameError::BadCrc => &mut self.bad_crc,
            FrameError::Oversize => &mut self.oversize,
            FrameError::BadPayload => &mut self.bad_payload,
        };
        *c = c.saturating_add(1);
    }
}

/// postcard's input: the payload, read from the front. Its own rather than postcard's `Slice`
/// so that taking a byte is inlined into the varint loops (on the Cortex-M3 each byte of a
/// `Sensors` frame had been a call).
struct Input<'de> {
    bytes: &'de [u8],
}

impl<'de> postcard::de_flavors::Flavor<'de> for Input<'de> {
    type Remainder = &'de [u8];
    type Source = &'de [u8];

    #[inline(always)]
    fn pop(&mut self) -> postcard::Result<u8> {
        let (&first, rest) = self
            .bytes
            .split_first()
            .ok_or(postcard::Error::DeserializeUnexpectedEnd)?;
        self.bytes = rest;
        Ok(first)
    }

    fn try_take_n(&mut self, ct: usize) -> postcard::Result<&'de [u8]> {
        if ct > self.bytes.len() {
            return Err(postcard::Error::DeserializeUnexpectedEnd);
        }
        let (taken, rest) = self.bytes.split_at(ct);
        self.bytes = rest;
        Ok(taken)
    }

    fn finalize(self) -> postcard::Result<&'de [u8]> {
        Ok(self.bytes)
    }
}

/// A decoder sized for every message of this protocol.
pub type FrameDecoder = Decoder<MAX_FRAME>;

/// The largest decoded frame a core receives: a [`HostMsg`](crate::HostMsg)'s payload and the
/// CRC.
pub const MAX_HOST_DECODED: usize = MAX_HOST_PAYLOAD + CRC_LEN;

/// A decoder for the core's end of the line, sized for host messages only: 280 bytes of
/// buffer instead of [`FrameDecoder`]'s 661, the RAM a microcontroller has to spare. A
/// longer frame is [`FrameError::Oversize`], as no host message is that long.
pub type HostMsgDecoder = Decoder<MAX_HOST_DECODED>;

/// A streaming frame decoder, fed one byte at a time as they come off the line.
///
/// `N` bounds the *decoded* frame (postcard payload plus the 4-byte CRC);
/// [`MAX_DECODED`](crate::MAX_DECODED) is the least that holds every message, and
/// [`FrameDecoder`] uses [`MAX_FRAME`] (a little more). Two ways to read it:
/// - [`feed`](Decoder::feed) returns the CRC-checked postcard payload of each frame, as a
///   slice into the decoder's buffer (valid until the next byte);
/// - [`push`](Decoder::push) also deserializes it into a message `M` (a
///   [`HostMsg`](crate::HostMsg) on the core, a [`CoreMsg`](crate::CoreMsg) on the host).
///
/// Both return `None` while a frame is incomplete, and `Some` once per frame, when its
/// `0x00` arrives (an oversize frame reports as soon as it overflows). After any error the
/// decoder drops bytes until the next `0x00` and then starts afresh: it resynchronises on
/// the next delimiter. Empty frames (consecutive delimiters) are ignored. No input makes it
/// panic. Garbage that reaches the decoder without a delimiter after it merges with the next
/// frame and costs that frame: senders flush with a lone `0x00` after opening the line.
#[derive(Clone, Debug)]
pub struct Decoder<const N: usize> {
    buf: [u8; N],
    /// Decoded bytes so far.
    len: usize,
    /// Data bytes left in the current COBS block.
    remaining: u8,
    /// The current block's code byte (0: no block yet in this frame).
    code: u8,
    /// Dropping bytes until the next delimiter.
    discarding: bool,
    stats: DecoderStats,
}

impl<const N: usize> Default for Decoder<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> Decoder<N> {
    /// An empty decoder, waiting for the first frame.
    pub const fn new() -> Self {
        Decoder {
            buf: [0; N],
            len: 0,
            remaining: 0,
            code: 0,
            discarding: false,
            stats: DecoderStats {
                frames_ok: 0,
                bad_cobs: 0,
                bad_crc: 0,
                oversize: 0,
                bad_payload: 0,
            },
        }
    }

    /// The counters.
    pub fn stats(&self) -> DecoderStats {
        self.stats
    }

    /// Drops the frame in progress (the counters stay).
    pub fn reset(&mut self) {
        self.len = 0;
        self.remaining = 0;
        self.code = 0;
        self.discarding = false;
    }

    /// Feeds one byte; at the end of a good frame returns its postcard payload (checksum
    /// stripped). Counts good frames in [`DecoderStats::frames_ok`].
    pub fn feed(&mut self, byte: u8) -> Option<Result<&[u8], FrameError>> {
        match self.step(byte)? {
            Ok(n) => {
                self.stats.frames_ok = self.stats.frames_ok.saturating_add(1);
                Some(Ok(self.buf.get(..n).unwrap_or(&[])))
            }
            Err(e) => Some(Err(e)),
        }
    }

    /// Feeds one byte; at the end of a good frame returns the message it holds. A frame
    /// whose payload is not exactly one `M` is [`FrameError::BadPayload`].
    pub fn push<M: DeserializeOwned>(&mut self, byte: u8) -> Option<Result<M, FrameError>> {
        let result = match self.step(byte)? {
            Ok(n) => {
                let payload = self.buf.get(..n).unwrap_or(&[]);
                let mut de = postcard::Deserializer::from_flavor(Input { bytes: payload });
                match (M::deserialize(&mut de), de.finalize()) {
                    (Ok(msg), Ok([])) => Ok(msg),
                    _ => Err(FrameError::BadPayload),
                }
            }
            Err(e) => Err(e),
        };
        match result {
            Ok(_) => self.stats.frames_ok = self.stats.frames_ok.saturating_add(1),
            Err(FrameError::BadPayload) => self.stats.count(FrameError::BadPayload),
            Err(_) => {} // counted by `step`
        }
        Some(result)
    }

    /// One byte of COBS decoding; at a delimiter, the CRC check. Returns the payload length
    /// of a good frame. Counts every error but `BadPayload`.
    fn step(&mut self, byte: u8) -> Option<Result<usize, FrameError>> {
        if byte == DELIMITER {
            let outcome = self.end_of_frame();
            self.reset();
            if let Some(Err(e)) = outcome {
                self.stats.count(e);
            }
            return outcome;
        }
        if self.discarding {
            return None;
        }
        let pushed = if self.remaining == 0 {
            // A code byte: the previous block, unless it was a full one (0xFF), ended in an
            // implied zero.
            let ok = if self.code != 0 && self.code != 0xFF {
                self.put(0)
            } else {
                true
            };
            self.code = byte;
            self.remaining = byte - 1; // byte != 0 here
            ok
        } else {
            self.remaining -= 1;
            self.put(byte)
        };
        if pushed {
            None
        } else {
            self.discarding = true;
            self.stats.count(FrameError::Oversize);
            Some(Err(FrameError::Oversize))
        }
    }

    fn put(&mut self, byte: u8) -> bool {
        match self.buf.get_mut(self.len) {
            Some(slot) => {
                *slot = byte;
                self.len += 1;
                true
            }
            None => false,
        }
    }

    /// The outcome of the frame a delimiter closes (`None`: nothing to report).
    fn end_of_frame(&self) -> Option<Result<usize, FrameError>> {
        if self.discarding || self.code == 0 {
            // Already reported as oversize / an empty frame.
            return None;
        }
        if self.remaining != 0 {
            return Some(Err(FrameError::BadCobs));
        }
        let Some(n) = self.len.checked_sub(CRC_LEN) else {
            return Some(Err(FrameError::BadCrc));
        };
        let (payload, crc) = self.buf[..self.len].split_at(n);
        let mut sum = [0; CRC_LEN];
        sum.copy_from_slice(crc);
        if CRC.checksum(payload) == u32::from_le_bytes(sum) {
            Some(Ok(n))
        } else {
            Some(Err(FrameError::BadCrc))
        }
    }
}

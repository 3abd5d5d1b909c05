//! Framing: postcard → CRC-32C → COBS → `0x00`, and the frame-size bounds.
//!
//! # Why CRC-32 and not CRC-16
//! Frames run up to [`MAX_FRAME`] (≈ 0.65 KiB; the link is sized for ~1 KiB), one per robot
//! step in each direction, for runs of hundreds of thousands of steps. A 16-bit CRC lets
//! about 1 in 65 536 corrupted frames through, and at 115 200 baud a long run on a noisy
//! line sees enough corrupted frames that an undetected one — a wrong motor command or a
//! silently diverging digest — becomes likely; CRC-16's Hamming distance also falls off
//! for frames over a few hundred bytes. CRC-32C (Castagnoli, `CRC_32_ISCSI`) lets about
//! 1 in 4·10⁹ through and keeps Hamming distance ≥ 4 over these lengths, for 4 bytes per
//! frame (< 1 % of a full frame). COBS already catches a lost or spurious delimiter; the CRC
//! catches flipped bits.

use crc::{CRC_32_ISCSI, Crc};
use serde::Serialize;

use brain_core::brain::MAX_BEHAVIORS;
use brain_core::eb::EB_TARGETS;
use brain_core::fb::FB_VALUES;
use brain_core::io::{FEATURES, MAX_DETECTIONS, ODORS, SONARS};

use crate::msg::MAX_REPORT;

/// The frame delimiter. A sender may also send a lone delimiter to flush line noise (empty
/// frames are ignored by the [`Decoder`](crate::Decoder)).
pub const DELIMITER: u8 = 0x00;

/// The frame checksum: CRC-32C (`CRC_32_ISCSI`) over the postcard bytes, appended little
/// endian. Identical to postcard's `use-crc` flavor with this algorithm.
pub const CRC: Crc<u32> = Crc::<u32>::new(&CRC_32_ISCSI);

/// Bytes of the checksum.
pub const CRC_LEN: usize = 4;

// Largest postcard encodings of the scalar types (varints; signed ones zigzagged).
const U8: usize = 1;
const U16: usize = 3;
const U32: usize = 5;
const U64: usize = 10;
const I16: usize = 3;
const I32: usize = 5;
/// A variant index or a length below 128.
const TAG: usize = 1;

const LEVEL: usize = U16;
const DETECTION: usize = U16 + I16 + FEATURES * U16;
const ODOMETRY: usize = I32 + I32 + U16;
const TARGET_REPORT: usize = U8 + I32 + I32;
const MOTOR_COMMAND: usize = I16 + I16 + U16 + TAG + TAG;

/// The largest postcard encoding of a `SensorFrame` (all fields at their longest varints, all
/// detections present).
pub const MAX_SENSOR_FRAME: usize = U32
    + ODOMETRY
    + ODORS * LEVEL
    + 3 * LEVEL
    + TAG
    + MAX_DETECTIONS * DETECTION
    + SONARS * U16
    + U8;

/// The largest postcard encoding of a `Telemetry` (every vector full).
pub const MAX_TELEMETRY: usize = U32
    + U32
    + 6 * U16
    + TAG
    + ODORS * 2 * I32
    + TAG
    + MAX_BEHAVIORS * U16
    + TAG
    + U8
    + TAG
    + MAX_BEHAVIORS * I32
    + FEATURES * (TAG + FB_VALUES * 2 * I32)
    + I32
    + I32
    + U32
    + TAG
    + EB_TARGETS * TARGET_REPORT
    + U64;

const fn max(a: usize, b: usize) -> usize {
    if a > b { a } else { b }
}

/// The largest postcard encoding of a [`HostMsg`](crate::HostMsg) (a `Sensors`).
pub const MAX_HOST_PAYLOAD: usize = TAG
    + max(
        max(U16 + U64, TAG + U64),
        max(MAX_SENSOR_FRAME, TAG), // Sensors, Query (Reset: nothing)
    );

/// The largest body (after the variant index) of a [`CoreMsg`](crate::CoreMsg) other than
/// `Command`: `HelloAck`; `Report`; `Digest`, `Error`, `Stop`.
const SHORT_CORE_BODY: usize = max(
    U16 + U64 + U32 + U16 + U8 + U16,
    max(TAG + MAX_REPORT * TARGET_REPORT, max(U64, TAG)),
);

/// The largest postcard encoding of a [`CoreMsg`](crate::CoreMsg) (a `Command` with a full
/// telemetry).
pub const MAX_CORE_PAYLOAD: usize = TAG + max(MOTOR_COMMAND + MAX_TELEMETRY, SHORT_CORE_BODY);

/// The largest postcard encoding of a [`CoreMsg`](crate::CoreMsg) other than `Command`.
pub const MAX_SHORT_CORE_PAYLOAD: usize = TAG + SHORT_CORE_BODY;

/// The longest frame of a [`CoreMsg`](crate::CoreMsg) other than `Command`, delimiter
/// included: a core can encode those into a buffer this small and keep its last `Command`
/// frame in another.
pub const MAX_SHORT_FRAME: usize = cobs_max_len(MAX_SHORT_CORE_PAYLOAD + CRC_LEN) + 1;

/// The largest postcard encoding of any message, either direction.
pub const MAX_PAYLOAD: usize = max(MAX_HOST_PAYLOAD, MAX_CORE_PAYLOAD);

/// The largest decoded frame: payload and checksum (the buffer a [`Decoder`](crate::Decoder)
/// needs).
pub const MAX_DECODED: usize = MAX_PAYLOAD + CRC_LEN;

/// The most bytes COBS turns `n` bytes into (one code byte per started block of 254, plus
/// the one that opens the frame), delimiter not included.
pub const fn cobs_max_len(n: usize) -> usize {
    n + n / 254 + 1
}

/// The longest frame on the wire, delimiter included: COBS of [`MAX_DECODED`] bytes plus the
/// `0x00`. Every message of either direction fits; `tests/frame_size.rs` checks it on the
/// largest messages.
pub const MAX_FRAME: usize = cobs_max_len(MAX_DECODED) + 1;

// The handshake reports MAX_FRAME as a u16.
const _: () = assert!(MAX_FRAME <= u16::MAX as usize);

/// Why [`encode`] failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum EncodeError {
    /// The output buffer is too small for the frame ([`MAX_FRAME`] bytes always suffice).
    BufferTooSmall,
    /// postcard could not serialize the message (cannot happen for [`HostMsg`] and
    /// [`CoreMsg`](crate::CoreMsg)).
    ///
    /// [`HostMsg`]: crate::HostMsg
    Serialize,
}

impl core::fmt::Display for EncodeError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            EncodeError::BufferTooSmall => "frame buffer too small",
            EncodeError::Serialize => "message could not be serialized",
        })
    }
}

/// Encodes `msg` as one frame into `buf`: postcard, CRC-32C appended (little endian), COBS,
/// then the `0x00` delimiter. Returns the frame, delimiter included, ready to write to the
/// line. The frame is built in `buf` itself, no scratch buffer: fails only if `buf` is
/// shorter than the frame ([`MAX_FRAME`] bytes always suffice).
///
/// Three passes over the bytes, each a tight loop: postcard into `buf[1..]`, the CRC over
/// the payload in one call, then COBS in place (`cobs_in_place`). The bytes are those of
/// postcard's own `CrcModifier<Cobs<Slice>>` flavor (`tests/roundtrip.rs`, `tests/golden.rs`),
/// which feeds the CRC and the COBS encoder one byte per call: on the Cortex-M3 that took
/// about 105 instructions per byte of a `Command` frame (docs/decisions/0010).
pub fn encode<'a, M: Serialize + ?Sized>(
    msg: &M,
    buf: &'a mut [u8],
) -> Result<&'a [u8], EncodeError> {
    // The payload goes one byte in, where COBS's first code byte will be.
    let body = buf.get_mut(1..).ok_or(EncodeError::BufferTooSmall)?;
    let used = match postcard::serialize_with_flavor(msg, Payload { buf: body, len: 0 }) {
        Ok(used) => used,
        Err(postcard::Error::SerializeBufferFull) => return Err(EncodeError::BufferTooSmall),
        Err(_) => return Err(EncodeError::Serialize),
    };
    let (payload, rest) = body.split_at_mut(used);
    let crc = CRC.checksum(payload).to_le_bytes();
    rest.get_mut(..CRC_LEN)
        .ok_or(EncodeError::BufferTooSmall)?
        .copy_from_slice(&crc);
    cobs_in_place(buf, used + CRC_LEN).ok_or(EncodeError::BufferTooSmall)
}

/// postcard's output into a slice. Its own rather than postcard's `Slice`, which copies each
/// varint with a call of `memcpy`: with it the Cortex-M3 took some 950 instructions more to
/// encode a robot step's `Command` (docs/decisions/0010).
struct Payload<'a> {
    buf: &'a mut [u8],
    /// Bytes written.
    len: usize,
}

impl postcard::ser_flavors::Flavor for Payload<'_> {
    type Output = usize;

    #[inline(never)]
    fn try_push(&mut self, byte: u8) -> postcard::Result<()> {
        let slot = self
            .buf
            .get_mut(self.len)
            .ok_or(postcard::Error::SerializeBufferFull)?;
        *slot = byte;
        self.len += 1;
        Ok(())
    }

    #[inline(never)]
    fn try_extend(&mut self, bytes: &[u8]) -> postcard::Result<()> {
        let end = self.len + bytes.len();
        let slots = self
            .buf
            .get_mut(self.len..end)
            .ok_or(postcard::Error::SerializeBufferFull)?;
        for (slot, &b) in slots.iter_mut().zip(bytes) {
            *slot = b;
        }
        self.len = end;
        Ok(())
    }

    fn finalize(self) -> postcard::Result<usize> {
        Ok(self.len)
    }
}

/// COBS-encodes the `n` bytes at `buf[1..=n]` into `buf` from its start and appends the
/// delimiter; the frame, or `None` if `buf` is too short for it. The same bytes as postcard's
/// COBS flavor (the `cobs` crate's `EncoderState`): a block of 254 non-zero bytes is closed
/// with the code `0xFF` and a new one begins, even at the end of the data.
///
/// In place: a byte is read at `r` and written at `w`, its code bytes before `w`. Each byte
/// moves both on by one, and each block closed at 254 bytes moves `w` by one more; so with the
/// data first moved `splits` bytes right (`splits`: how many blocks close at 254, none in a
/// frame shorter than 254 bytes), `w ≤ r` throughout and no byte is overwritten before it is
/// read.
fn cobs_in_place(buf: &mut [u8], n: usize) -> Option<&[u8]> {
    const FULL: u8 = 0xFF;
    let splits = if n < usize::from(FULL - 1) {
        0
    } else {
        let data = buf.get(1..=n)?;
        data.split(|&b| b == 0)
            .map(|run| run.len() / usize::from(FULL - 1))
            .sum()
    };
    // The frame: a code byte, the data and its splits, the delimiter.
    let len = n + splits + 2;
    if len > buf.len() {
        return None;
    }
    let head = 1 + splits;
    // Byte by byte from the end: `copy_within` would link a `memmove` of 1.5 KiB into the
    // Cortex-M image, for frames the firmware never sends (all its frames are shorter than
    // 254 bytes).
    if splits > 0 {
        for r in (1..=n).rev() {
            let b = *buf.get(r)?;
            *buf.get_mut(r + splits)? = b;
        }
    }
    let (mut code_at, mut w, mut code) = (0, 1, 1u8);
    for r in head..head + n {
        let b = *buf.get(r)?;
        if b == 0 {
            *buf.get_mut(code_at)? = code;
            code_at = w;
            code = 1;
        } else {
            *buf.get_mut(w)? = b;
            code += 1;
            if code == FULL {
                *buf.get_mut(code_at)? = code;
                w += 1;
                code_at = w;
                code = 1;
            }
        }
        w += 1;
    }
    *buf.get_mut(code_at)? = code;
    *buf.get_mut(w)? = DELIMITER;
    buf.get(..=w)
}

#[cfg(test)]
mod tests {
    extern crate std;

    use super::*;
    use proptest::prelude::*;
    use std::{vec, vec::Vec};

    /// `cobs_in_place` on `data` (in a buffer with `spare` bytes over), against postcard's
    /// COBS flavor, which made every frame before (a frame has at least its checksum's
    /// bytes, so never none).
    fn check(data: &[u8], spare: usize) {
        use postcard::ser_flavors::{Cobs, Flavor, Slice};
        if data.is_empty() {
            return;
        }
        let mut out = [0u8; 2 * 1024];
        let mut flavor = Cobs::try_new(Slice::new(&mut out)).unwrap();
        for &b in data {
            flavor.try_push(b).unwrap();
        }
        let expected = flavor.finalize().unwrap();
        let mut buf = [0xAAu8; 2 * 1024];
        buf[1..=data.len()].copy_from_slice(data);
        let len = expected.len() + spare;
        let frame = cobs_in_place(&mut buf[..len], data.len()).expect("room for the frame");
        assert_eq!(frame, &expected[..]);
        if spare == 0 {
            buf[1..=data.len()].copy_from_slice(data);
            let short = cobs_in_place(&mut buf[..len - 1], data.len());
            assert_eq!(short, None, "one byte short");
        }
    }

    /// Runs of non-zero bytes around the 254-byte block, and zeros among them.
    fn runs() -> impl Strategy<Value = Vec<u8>> {
        let run = (0usize..600, 1u8..=255).prop_map(|(len, b)| vec![b; len]);
        prop::collection::vec(run, 0..4).prop_map(|runs| runs.join(&0))
    }

    #[test]
    fn blocks_at_their_edges() {
        for len in [1, 2, 252, 253, 254, 255, 507, 508, 509, 762, 1000] {
            check(&vec![7; len], 0);
            check(&vec![0; len], 0);
            check(&vec![1; len], 2);
            let mut mixed = vec![9; len];
            if len > 300 {
                mixed[len / 2] = 0;
            }
            check(&mixed, 3);
        }
    }

    proptest! {
        #[test]
        fn in_place_is_postcards_cobs_flavor(data in runs(), bytes in prop::collection::vec(any::<u8>(), 0..700), spare in 0usize..4) {
            check(&data, spare);
            check(&bytes, spare);
        }
    }
}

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
/// line. One pass, no scratch buffer (postcard's `CrcModifier<Cobs<Slice>>` flavor).
pub fn encode<'a, M: Serialize + ?Sized>(
    msg: &M,
    buf: &'a mut [u8],
) -> Result<&'a [u8], EncodeError> {
    use postcard::ser_flavors::{Cobs, Slice, crc::CrcModifier};
    let cobs = Cobs::try_new(Slice::new(buf)).map_err(|_| EncodeError::BufferTooSmall)?;
    match postcard::serialize_with_flavor(msg, CrcModifier::new(cobs, CRC.digest())) {
        Ok(frame) => Ok(frame),
        Err(postcard::Error::SerializeBufferFull) => Err(EncodeError::BufferTooSmall),
        Err(_) => Err(EncodeError::Serialize),
    }
}

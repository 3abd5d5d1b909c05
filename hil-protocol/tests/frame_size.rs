//! MAX_FRAME holds the largest message of either direction, and the computed payload bounds
//! are exact.

mod common;

use common::*;
use hil_protocol::{
    CRC_LEN, CoreMsg, HostMsg, MAX_CORE_PAYLOAD, MAX_DECODED, MAX_FRAME, MAX_HOST_PAYLOAD,
    MAX_PAYLOAD, MAX_SHORT_CORE_PAYLOAD, MAX_SHORT_FRAME, cobs_max_len,
};

fn payload_len<M: serde::Serialize>(msg: &M) -> usize {
    let mut buf = [0u8; 4096];
    postcard::to_slice(msg, &mut buf).unwrap().len()
}

#[test]
fn largest_messages_fit_in_max_frame() {
    let sensors = HostMsg::Sensors(largest_sensor_frame());
    let command = CoreMsg::Command(largest_motor_command(), largest_telemetry());

    // The computed bounds are the real worst cases (not just upper bounds).
    assert_eq!(payload_len(&sensors), MAX_HOST_PAYLOAD);
    assert_eq!(payload_len(&command), MAX_CORE_PAYLOAD);
    assert_eq!(MAX_PAYLOAD, MAX_CORE_PAYLOAD.max(MAX_HOST_PAYLOAD));
    assert_eq!(MAX_DECODED, MAX_PAYLOAD + CRC_LEN);

    let sensors_frame = frame_of(&sensors).len();
    let command_frame = frame_of(&command).len();
    println!(
        "MAX_FRAME {MAX_FRAME}; largest HostMsg: payload {MAX_HOST_PAYLOAD}, frame \
         {sensors_frame}; largest CoreMsg: payload {MAX_CORE_PAYLOAD}, frame {command_frame}"
    );
    assert!(sensors_frame <= MAX_FRAME);
    assert!(command_frame <= MAX_FRAME);
    assert!(command_frame + 2 >= MAX_FRAME, "MAX_FRAME is tight");
}

#[test]
fn no_message_exceeds_the_bounds() {
    for (name, msg) in host_samples() {
        assert!(payload_len(&msg) <= MAX_HOST_PAYLOAD, "{name}");
        assert!(frame_of(&msg).len() <= MAX_FRAME, "{name}");
    }
    for (name, msg) in core_samples() {
        assert!(payload_len(&msg) <= MAX_CORE_PAYLOAD, "{name}");
        assert!(frame_of(&msg).len() <= MAX_FRAME, "{name}");
        if !matches!(msg, CoreMsg::Command(..)) {
            assert!(payload_len(&msg) <= MAX_SHORT_CORE_PAYLOAD, "{name}");
            assert!(frame_of(&msg).len() <= MAX_SHORT_FRAME, "{name}");
        }
    }
}

#[test]
fn the_short_bound_is_the_largest_report_or_hello_ack() {
    use brain_core::TargetReport;
    let report = CoreMsg::Report(
        (0..hil_protocol::MAX_REPORT)
            .map(|_| TargetReport {
                template: u8::MAX,
                x_mm: i32::MIN,
                y_mm: i32::MIN,
            })
            .collect(),
    );
    let ack = CoreMsg::HelloAck {
        protocol: u16::MAX,
        schema: u64::MAX,
        build_id: u32::MAX,
        max_frame: u16::MAX,
        max_detections: u8::MAX,
        failsafe_ms: u16::MAX,
    };
    let largest = payload_len(&report).max(payload_len(&ack));
    assert_eq!(largest, MAX_SHORT_CORE_PAYLOAD);
    assert!(frame_of(&report).len() <= MAX_SHORT_FRAME);
    assert!(frame_of(&ack).len() <= MAX_SHORT_FRAME);
    println!("MAX_SHORT_FRAME {MAX_SHORT_FRAME}");
}

#[test]
fn cobs_bound_holds_for_zero_free_data() {
    // Zero-free data is COBS's worst case; the encoder never exceeds the bound.
    for n in [
        0usize,
        1,
        4,
        253,
        254,
        255,
        507,
        508,
        509,
        MAX_DECODED - CRC_LEN,
    ] {
        let data = vec![0xA5u8; n];
        // A [u8] serialized by postcard as a tuple of bytes has no length prefix.
        let mut buf = vec![0u8; 2 * n + 16];
        let frame = hil_protocol::encode(&Bytes(&data), &mut buf).unwrap();
        // The frame holds n payload bytes + CRC, COBS'd, + delimiter.
        assert!(frame.len() <= cobs_max_len(n + CRC_LEN) + 1, "n = {n}");
    }
}

struct Bytes<'a>(&'a [u8]);

impl serde::Serialize for Bytes<'_> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeTuple;
        let mut t = s.serialize_tuple(self.0.len())?;
        for b in self.0 {
            t.serialize_element(b)?;
        }
        t.end()
    }
}

#[test]
fn the_core_side_decoder_takes_every_host_message_and_no_longer_frame() {
    use hil_protocol::{FrameError, HostMsgDecoder, MAX_HOST_DECODED};
    assert_eq!(MAX_HOST_DECODED, MAX_HOST_PAYLOAD + CRC_LEN);
    let mut largest = vec![("largest Sensors", HostMsg::Sensors(largest_sensor_frame()))];
    largest.extend(host_samples());
    for (name, msg) in largest {
        let mut d = HostMsgDecoder::new();
        let got: Vec<Result<HostMsg, FrameError>> = push_all(&mut d, &frame_of(&msg));
        assert_eq!(got, vec![Ok(msg)], "{name}");
    }
    // A frame one decoded byte longer than any host message: oversize, and the decoder
    // takes the next frame.
    // (A byte vector: a 2-byte length, then its bytes, then the CRC.)
    let mut d = HostMsgDecoder::new();
    let bytes: heapless::Vec<u8, 512> =
        core::iter::repeat_n(7u8, MAX_HOST_DECODED + 1 - CRC_LEN - 2).collect();
    assert_eq!(payload_len(&bytes) + CRC_LEN, MAX_HOST_DECODED + 1);
    let errors: Vec<Result<HostMsg, _>> = push_all(&mut d, &frame_of(&bytes));
    assert_eq!(errors, vec![Err(FrameError::Oversize)]);
    let next = HostMsg::Sensors(largest_sensor_frame());
    let got: Vec<Result<HostMsg, _>> = push_all(&mut d, &frame_of(&next));
    assert_eq!(got, vec![Ok(next)]);
}

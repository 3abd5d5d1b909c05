//! Every message variant survives encode → streaming decode, and the frame is exactly
//! postcard → CRC-32C (little endian) → COBS → 0x00.

mod common;

use brain_core::{MotorCommand, Telemetry};
use common::*;
use hil_protocol::{
    CRC, CommandRef, CoreMsg, DELIMITER, FrameDecoder, HostMsg, MAX_FRAME, StopReason,
};
use serde::Serialize;
use serde::de::DeserializeOwned;

/// A plain reference COBS encoder (delimiter not included).
fn cobs_reference(data: &[u8]) -> Vec<u8> {
    let mut out = vec![0];
    let mut code_at = 0;
    let mut code = 1u8;
    for &b in data {
        if b == 0 {
            out[code_at] = code;
            code_at = out.len();
            out.push(0);
            code = 1;
        } else {
            out.push(b);
            code += 1;
            if code == 0xFF {
                out[code_at] = code;
                code_at = out.len();
                out.push(0);
                code = 1;
            }
        }
    }
    out[code_at] = code;
    out
}

fn by_hand<M: Serialize>(msg: &M) -> Vec<u8> {
    let mut buf = [0u8; MAX_FRAME];
    let payload = postcard::to_slice(msg, &mut buf).unwrap().to_vec();
    let mut decoded = payload.clone();
    decoded.extend_from_slice(&CRC.checksum(&payload).to_le_bytes());
    let mut frame = cobs_reference(&decoded);
    frame.push(DELIMITER);
    frame
}

fn round_trip<M: Serialize + DeserializeOwned + PartialEq + core::fmt::Debug>(name: &str, msg: &M) {
    let frame = frame_of(msg);
    assert_eq!(
        frame.last(),
        Some(&0),
        "{name}: frame ends in the delimiter"
    );
    assert!(
        !frame[..frame.len() - 1].contains(&0),
        "{name}: no zero inside the frame"
    );
    assert_eq!(frame, by_hand(msg), "{name}: postcard → CRC → COBS by hand");

    let mut dec = FrameDecoder::new();
    let out: Vec<Result<M, _>> = push_all(&mut dec, &frame);
    assert_eq!(out.len(), 1, "{name}: one outcome per frame");
    assert_eq!(out[0].as_ref().unwrap(), msg, "{name}: decoded equals sent");
    assert_eq!(dec.stats().frames_ok, 1);
    assert_eq!(dec.stats().errors(), 0);

    // `feed` returns the postcard payload itself.
    let mut dec = FrameDecoder::new();
    let mut payloads = Vec::new();
    for &b in &frame {
        if let Some(r) = dec.feed(b) {
            payloads.push(r.unwrap().to_vec());
        }
    }
    let mut buf = [0u8; MAX_FRAME];
    assert_eq!(
        payloads,
        vec![postcard::to_slice(msg, &mut buf).unwrap().to_vec()]
    );
}

#[test]
fn every_host_variant_round_trips() {
    let samples = host_samples();
    assert_eq!(samples.len(), 5, "one sample per HostMsg variant");
    for (name, msg) in &samples {
        round_trip::<HostMsg>(name, msg);
    }
}

#[test]
fn every_core_variant_round_trips() {
    let samples = core_samples();
    assert_eq!(samples.len(), 6, "one sample per CoreMsg variant");
    for (name, msg) in &samples {
        round_trip::<CoreMsg>(name, msg);
    }
}

#[test]
fn largest_messages_round_trip() {
    round_trip("largest sensors", &HostMsg::Sensors(largest_sensor_frame()));
    round_trip(
        "largest command",
        &CoreMsg::Command(largest_motor_command(), largest_telemetry()),
    );
}

#[test]
fn a_command_by_reference_is_the_command_byte_for_byte() {
    let cases = [
        (motor_command(), telemetry()),
        (largest_motor_command(), largest_telemetry()),
        (MotorCommand::default(), Telemetry::default()),
    ];
    for (command, telemetry) in cases {
        let by_ref = frame_of(&CommandRef {
            command: &command,
            telemetry: &telemetry,
        });
        assert_eq!(
            by_ref,
            frame_of(&CoreMsg::Command(command, telemetry.clone()))
        );
        // And it decodes as that message.
        let mut dec = FrameDecoder::new();
        let out: Vec<Result<CoreMsg, _>> = push_all(&mut dec, &by_ref);
        assert_eq!(out, vec![Ok(CoreMsg::Command(command, telemetry))]);
    }
}

#[test]
fn every_stop_reason_round_trips() {
    for r in [StopReason::SensorTimeout, StopReason::Panic] {
        round_trip(&format!("stop {r:?}"), &CoreMsg::Stop(r));
    }
}

#[test]
fn back_to_back_frames_decode_in_order() {
    let mut stream = Vec::new();
    for (_, msg) in host_samples() {
        stream.extend(frame_of(&msg));
    }
    let mut dec = FrameDecoder::new();
    let out: Vec<HostMsg> = push_all(&mut dec, &stream)
        .into_iter()
        .map(Result::unwrap)
        .collect();
    let sent: Vec<HostMsg> = host_samples().into_iter().map(|(_, m)| m).collect();
    assert_eq!(out, sent);
    assert_eq!(dec.stats().frames_ok, 5);
}

#[test]
fn encode_reports_a_small_buffer() {
    let msg = CoreMsg::Command(motor_command(), telemetry());
    let full = frame_of(&msg).len();
    for len in [0, 1, full / 2, full - 1] {
        let mut buf = vec![0u8; len];
        assert_eq!(
            hil_protocol::encode(&msg, &mut buf),
            Err(hil_protocol::EncodeError::BufferTooSmall),
            "buffer of {len} for a {full}-byte frame"
        );
    }
    let mut buf = vec![0u8; full];
    assert_eq!(hil_protocol::encode(&msg, &mut buf).unwrap().len(), full);
}

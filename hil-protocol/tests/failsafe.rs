//! The fail-safe's wire side: the precomputed panic frame is the encoder's, and a `Stop`
//! arriving between a request and its answer leaves the answer intact.

mod common;

use common::*;
use hil_protocol::{CoreMsg, FrameDecoder, STOP_PANIC_FRAME, StopReason, encode};

#[test]
fn the_panic_frame_is_the_encoded_stop_panic() {
    let mut buf = [0u8; 16];
    let frame = encode(&CoreMsg::Stop(StopReason::Panic), &mut buf).unwrap();
    assert_eq!(STOP_PANIC_FRAME.as_slice(), frame);
    let mut dec = FrameDecoder::new();
    let out: Vec<Result<CoreMsg, _>> = push_all(&mut dec, &STOP_PANIC_FRAME);
    assert_eq!(out, vec![Ok(CoreMsg::Stop(StopReason::Panic))]);
}

#[test]
fn a_stop_between_request_and_answer_is_a_frame_of_its_own() {
    // What a host reads when the timeout fires just as it sends the next Sensors: the Stop,
    // then the Command. The decoder delivers both, in order.
    let mut stream = frame_of(&CoreMsg::Stop(StopReason::SensorTimeout));
    let answer = CoreMsg::Command(motor_command(), telemetry());
    stream.extend(frame_of(&answer));
    let mut dec = FrameDecoder::new();
    let out: Vec<CoreMsg> = push_all(&mut dec, &stream)
        .into_iter()
        .map(Result::unwrap)
        .collect();
    assert_eq!(
        out,
        vec![CoreMsg::Stop(StopReason::SensorTimeout), answer],
        "the stop and the answer, in order"
    );
}

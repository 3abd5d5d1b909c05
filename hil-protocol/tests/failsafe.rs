//! The fail-safe's wire side: the precomputed stop frames are the encoder's, and a `Stop`
//! arriving between a request and its answer leaves the answer intact.

mod common;

use common::*;
use hil_protocol::{CoreMsg, FrameDecoder, STOP_FRAME_LEN, StopReason, encode, stop_frame};

#[test]
fn the_precomputed_stop_frames_are_the_encoded_stops() {
    for reason in [StopReason::SensorTimeout, StopReason::Panic] {
        let mut buf = [0u8; 16];
        let frame = encode(&CoreMsg::Stop(reason), &mut buf).unwrap();
        assert_eq!(stop_frame(reason).as_slice(), frame, "{reason:?}");
        assert_eq!(frame.len(), STOP_FRAME_LEN);
        let mut dec = FrameDecoder::new();
        let out: Vec<Result<CoreMsg, _>> = push_all(&mut dec, stop_frame(reason));
        assert_eq!(out, vec![Ok(CoreMsg::Stop(reason))]);
    }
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

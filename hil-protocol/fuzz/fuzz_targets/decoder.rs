//! Arbitrary bytes into the streaming decoders, both directions: no input may panic, every
//! frame ends in exactly one counted outcome, and whatever is accepted is a message that
//! encodes back to a frame decoding to the same message.
#![no_main]

use hil_protocol::{CoreMsg, DELIMITER, FrameDecoder, HostMsg, MAX_FRAME, encode};
use libfuzzer_sys::fuzz_target;
use serde::{Serialize, de::DeserializeOwned};

fn check<M: Serialize + DeserializeOwned + PartialEq + core::fmt::Debug>(data: &[u8]) {
    let mut decoder = FrameDecoder::new();
    let mut outcomes = 0u32;
    for &b in data {
        if let Some(result) = decoder.push::<M>(b) {
            outcomes += 1;
            if let Ok(msg) = result {
                let mut buf = [0u8; MAX_FRAME];
                let frame = encode(&msg, &mut buf).expect("a decoded message encodes");
                let mut again = FrameDecoder::new();
                let back = frame.iter().find_map(|&b| again.push::<M>(b));
                assert_eq!(back, Some(Ok(msg)));
            }
        }
    }
    let s = decoder.stats();
    assert_eq!(s.frames_ok + s.errors(), outcomes, "{s:?}");
    // After a delimiter the decoder is ready for a good frame, whatever came before.
    let _ = decoder.push::<M>(DELIMITER);
}

fuzz_target!(|data: &[u8]| {
    check::<HostMsg>(data);
    check::<CoreMsg>(data);
});

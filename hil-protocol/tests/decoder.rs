//! The streaming decoder resynchronises after garbage, corruption, oversize and truncated
//! frames, counts each kind of error, and never panics.

mod common;

use common::*;
use hil_protocol::{CoreMsg, Decoder, DecoderStats, FrameDecoder, FrameError, HostMsg, encode};
use proptest::prelude::*;

fn sensors() -> HostMsg {
    HostMsg::Sensors(sensor_frame())
}

fn stats(
    frames_ok: u32,
    bad_cobs: u32,
    bad_crc: u32,
    oversize: u32,
    bad_payload: u32,
) -> DecoderStats {
    DecoderStats {
        frames_ok,
        bad_cobs,
        bad_crc,
        oversize,
        bad_payload,
    }
}

#[test]
fn garbage_before_a_frame_is_dropped_at_its_delimiter() {
    let mut stream = vec![0x13, 0x37, 0xFF, 0x01, 0x02, 0xFE, 0x00];
    stream.extend(frame_of(&sensors()));
    let mut dec = FrameDecoder::new();
    let out: Vec<Result<HostMsg, _>> = push_all(&mut dec, &stream);
    assert_eq!(out.len(), 2);
    assert!(out[0].is_err());
    assert_eq!(out[1], Ok(sensors()));
    assert_eq!(dec.stats().frames_ok, 1);
    assert_eq!(dec.stats().errors(), 1);
}

#[test]
fn garbage_without_a_delimiter_costs_one_frame_only() {
    // Noise glued to the front of a frame spoils that frame; the next one decodes.
    let mut stream = vec![0x42, 0x17, 0x99];
    stream.extend(frame_of(&HostMsg::Reset));
    stream.extend(frame_of(&sensors()));
    let mut dec = FrameDecoder::new();
    let out: Vec<Result<HostMsg, _>> = push_all(&mut dec, &stream);
    assert_eq!(out.len(), 2);
    assert!(out[0].is_err());
    assert_eq!(out[1], Ok(sensors()));
}

#[test]
fn leading_and_repeated_delimiters_are_ignored() {
    let mut stream = vec![0, 0, 0];
    stream.extend(frame_of(&HostMsg::Reset));
    stream.extend([0, 0]);
    stream.extend(frame_of(&sensors()));
    let mut dec = FrameDecoder::new();
    let out: Vec<Result<HostMsg, _>> = push_all(&mut dec, &stream);
    assert_eq!(out, vec![Ok(HostMsg::Reset), Ok(sensors())]);
    assert_eq!(dec.stats(), stats(2, 0, 0, 0, 0));
}

#[test]
fn every_single_bit_flip_is_caught_and_the_next_frame_decodes() {
    let good = frame_of(&CoreMsg::Command(motor_command(), telemetry()));
    let next = frame_of(&CoreMsg::Digest(77));
    let body = good.len() - 1; // the delimiter stays
    for i in 0..body {
        for bit in 0..8 {
            let mut bad = good.clone();
            bad[i] ^= 1 << bit;
            let mut stream = bad;
            stream.push(0); // a flip that made a zero splits the frame; resync anyway
            stream.extend(&next);
            let mut dec = FrameDecoder::new();
            let out: Vec<Result<CoreMsg, _>> = push_all(&mut dec, &stream);
            let (last, before) = out.split_last().unwrap();
            assert_eq!(last, &Ok(CoreMsg::Digest(77)), "byte {i} bit {bit}");
            assert!(
                before.iter().all(Result::is_err),
                "byte {i} bit {bit}: a corrupted frame was accepted"
            );
            assert_eq!(dec.stats().frames_ok, 1, "byte {i} bit {bit}");
        }
    }
}

#[test]
fn a_flipped_payload_bit_counts_as_bad_crc() {
    let mut bad = frame_of(&sensors());
    bad[10] ^= 0x04;
    assert_ne!(bad[10], 0);
    let mut stream = bad;
    stream.extend(frame_of(&HostMsg::Query(hil_protocol::QueryKind::Targets)));
    let mut dec = FrameDecoder::new();
    let out: Vec<Result<HostMsg, _>> = push_all(&mut dec, &stream);
    assert_eq!(
        out,
        vec![
            Err(FrameError::BadCrc),
            Ok(HostMsg::Query(hil_protocol::QueryKind::Targets))
        ]
    );
    assert_eq!(dec.stats(), stats(1, 0, 1, 0, 0));
}

#[test]
fn an_oversize_frame_is_discarded_up_to_its_delimiter() {
    // A decoder that holds a sensor frame but not a full command.
    let big = frame_of(&CoreMsg::Command(motor_command(), telemetry()));
    let small = frame_of(&CoreMsg::Error(hil_protocol::ErrorCode::BadFrame));
    let mut dec: Decoder<64> = Decoder::new();
    let mut outcomes = Vec::new();
    for &b in big.iter().chain(&small) {
        if let Some(r) = dec.push::<CoreMsg>(b) {
            outcomes.push(r);
        }
    }
    assert_eq!(
        outcomes,
        vec![
            Err(FrameError::Oversize),
            Ok(CoreMsg::Error(hil_protocol::ErrorCode::BadFrame))
        ]
    );
    assert_eq!(dec.stats(), stats(1, 0, 0, 1, 0));
}

#[test]
fn an_endless_frame_never_overflows_the_full_size_decoder() {
    let mut dec = FrameDecoder::new();
    let mut oversize = 0;
    for _ in 0..10_000 {
        match dec.push::<HostMsg>(0x55) {
            None => {}
            Some(Err(FrameError::Oversize)) => oversize += 1,
            Some(other) => panic!("unexpected {other:?}"),
        }
    }
    assert_eq!(oversize, 1, "reported once, then discarded");
    let out: Vec<Result<HostMsg, _>> = push_all(&mut dec, &[0]);
    assert!(
        out.is_empty(),
        "the delimiter ends the discarded frame silently"
    );
    let out: Vec<Result<HostMsg, _>> = push_all(&mut dec, &frame_of(&sensors()));
    assert_eq!(out, vec![Ok(sensors())]);
}

#[test]
fn truncated_frames_are_dropped_and_the_next_one_decodes() {
    let whole = frame_of(&CoreMsg::Command(motor_command(), telemetry()));
    let next = frame_of(&CoreMsg::Report(target_reports()));
    for cut in 1..whole.len() - 1 {
        let mut stream = whole[..cut].to_vec();
        stream.push(0); // the line lost the tail; the next delimiter comes
        stream.extend(&next);
        let mut dec = FrameDecoder::new();
        let out: Vec<Result<CoreMsg, _>> = push_all(&mut dec, &stream);
        assert_eq!(out.len(), 2, "cut at {cut}");
        assert!(
            matches!(out[0], Err(FrameError::BadCobs | FrameError::BadCrc)),
            "cut at {cut}: {:?}",
            out[0]
        );
        assert_eq!(
            out[1],
            Ok(CoreMsg::Report(target_reports())),
            "cut at {cut}"
        );
        let s = dec.stats();
        assert_eq!(
            (s.frames_ok, s.bad_cobs + s.bad_crc),
            (1, 1),
            "cut at {cut}"
        );
    }
}

#[test]
fn a_runt_frame_is_bad_crc() {
    let mut dec = FrameDecoder::new();
    // COBS of [1, 2]: shorter than the checksum.
    let out: Vec<Result<HostMsg, _>> = push_all(&mut dec, &[0x03, 0x01, 0x02, 0x00]);
    assert_eq!(out, vec![Err(FrameError::BadCrc)]);
}

#[test]
fn a_valid_frame_of_the_wrong_type_is_bad_payload() {
    // A CoreMsg::Command read as a HostMsg: the CRC matches, the payload does not parse.
    let mut dec = FrameDecoder::new();
    let wrong = frame_of(&CoreMsg::Command(motor_command(), telemetry()));
    let out: Vec<Result<HostMsg, _>> = push_all(&mut dec, &wrong);
    assert_eq!(out, vec![Err(FrameError::BadPayload)]);
    // Trailing bytes after a whole message are rejected too.
    let mut buf = [0u8; 64];
    let with_tail = encode(&(HostMsg::Reset, 7u8), &mut buf).unwrap().to_vec();
    let out: Vec<Result<HostMsg, _>> = push_all(&mut dec, &with_tail);
    assert_eq!(out, vec![Err(FrameError::BadPayload)]);
    // An unknown variant index (a newer peer) is a bad payload, not a panic.
    let mut buf = [0u8; 64];
    let unknown = encode(&(200u8,), &mut buf).unwrap().to_vec();
    let out: Vec<Result<HostMsg, _>> = push_all(&mut dec, &unknown);
    assert_eq!(out, vec![Err(FrameError::BadPayload)]);
    // Nine detections for a Vec<_, 8>: the same bytes as a Sensors message, one too many.
    let f = sensor_frame();
    let d = f.detections[0];
    let mirror = |n: usize| {
        let mut buf = [0u8; 1024];
        let dets: heapless::Vec<brain_core::Detection, 9> = (0..n).map(|_| d).collect();
        let msg = (
            2u8,
            f.seq,
            f.odometry,
            f.odor,
            f.punishment,
            f.reward,
            f.battery,
            dets,
            f.sonar_mm,
            f.contact,
        );
        encode(&msg, &mut buf).unwrap().to_vec()
    };
    let out: Vec<Result<HostMsg, _>> = push_all(&mut dec, &mirror(8));
    assert!(matches!(&out[..], [Ok(HostMsg::Sensors(s))] if s.detections.len() == 8));
    let out: Vec<Result<HostMsg, _>> = push_all(&mut dec, &mirror(9));
    assert_eq!(out, vec![Err(FrameError::BadPayload)]);
    assert_eq!(dec.stats(), stats(1, 0, 0, 0, 4));
}

#[test]
fn feed_returns_the_payload_and_counts_it() {
    let mut dec = FrameDecoder::new();
    let frame = frame_of(&HostMsg::Reset);
    let mut got = None;
    for &b in &frame {
        if let Some(r) = dec.feed(b) {
            got = Some(r.map(<[u8]>::to_vec));
        }
    }
    assert_eq!(got, Some(Ok(vec![4]))); // variant index 4, no fields
    assert_eq!(dec.stats().frames_ok, 1);
}

#[test]
fn reset_drops_the_frame_in_progress() {
    let frame = frame_of(&sensors());
    let mut dec = FrameDecoder::new();
    for &b in &frame[..20] {
        assert!(dec.push::<HostMsg>(b).is_none());
    }
    dec.reset();
    let out: Vec<Result<HostMsg, _>> = push_all(&mut dec, &frame);
    assert_eq!(out, vec![Ok(sensors())]);
}

#[test]
fn a_zero_capacity_decoder_does_not_panic() {
    let mut dec: Decoder<0> = Decoder::new();
    for &b in &frame_of(&sensors()) {
        let _ = dec.push::<HostMsg>(b);
    }
    assert_eq!(dec.stats(), stats(0, 0, 0, 1, 0));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// Random byte soup never panics, every outcome is counted, and a good frame after the
    /// soup (and a delimiter) still decodes.
    #[test]
    fn byte_soup_never_panics_and_a_good_frame_still_decodes(
        soup in proptest::collection::vec(any::<u8>(), 0..3000),
    ) {
        let mut dec = FrameDecoder::new();
        let mut outcomes = 0u32;
        let mut oks = 0u32;
        for &b in &soup {
            if let Some(r) = dec.push::<HostMsg>(b) {
                outcomes += 1;
                oks += u32::from(r.is_ok());
            }
        }
        let s = dec.stats();
        prop_assert_eq!(s.frames_ok + s.errors(), outcomes);
        prop_assert_eq!(s.frames_ok, oks);

        let mut tail = vec![0u8];
        tail.extend(frame_of(&sensors()));
        let out: Vec<Result<HostMsg, _>> = push_all(&mut dec, &tail);
        prop_assert_eq!(out.last(), Some(&Ok(sensors())));
        prop_assert_eq!(dec.stats().frames_ok, oks + 1);
    }

    /// Soup through `feed`, and through a small decoder, never panics either.
    #[test]
    fn byte_soup_through_feed_and_a_tiny_decoder(
        soup in proptest::collection::vec(any::<u8>(), 0..600),
    ) {
        let mut a = FrameDecoder::new();
        let mut b: Decoder<8> = Decoder::new();
        for &x in &soup {
            let _ = a.feed(x).map(|r| r.map(<[u8]>::len));
            let _ = b.push::<CoreMsg>(x);
        }
    }

    /// Random corruption of a real frame: never accepted as a different message.
    #[test]
    fn corrupted_frames_never_decode_to_something_else(
        flips in proptest::collection::vec((any::<prop::sample::Index>(), 1u8..=255), 1..6),
    ) {
        let msg = CoreMsg::Command(motor_command(), telemetry());
        let mut frame = frame_of(&msg);
        let body = frame.len() - 1;
        for (i, x) in &flips {
            frame[i.index(body)] ^= x;
        }
        let mut dec = FrameDecoder::new();
        for r in push_all::<CoreMsg, _>(&mut dec, &frame).into_iter().flatten() {
            prop_assert_eq!(r, msg.clone());
        }
    }
}

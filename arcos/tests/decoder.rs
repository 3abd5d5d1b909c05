//! The streaming decoder over clean, noisy and arbitrary byte streams.

use arcos::{
    Command, DecodeError, Decoder, DecoderStats, HEADER0, HEADER1, MAX_COUNT, MAX_DATA_LEN,
    MAX_FRAME_LEN, MIN_COUNT, Packet,
};
use proptest::prelude::*;

/// What one pushed byte produced, owned.
#[derive(Clone, Debug, PartialEq, Eq)]
enum Event {
    Packet(u8, Vec<u8>),
    Error(DecodeError),
}

fn feed(decoder: &mut Decoder, bytes: &[u8]) -> Vec<Event> {
    bytes
        .iter()
        .filter_map(|b| {
            decoder.push(*b).map(|r| match r {
                Ok(p) => Event::Packet(p.id, p.data.to_vec()),
                Err(e) => Event::Error(e),
            })
        })
        .collect()
}

fn frame(id: u8, data: &[u8]) -> Vec<u8> {
    let mut buf = [0u8; MAX_FRAME_LEN];
    Packet::new(id, data).encode(&mut buf).unwrap().to_vec()
}

#[test]
fn clean_stream() {
    let mut bytes = Vec::new();
    let mut buf = [0u8; MAX_FRAME_LEN];
    for c in [Command::Sync0, Command::Enable(true), Command::Vel(300)] {
        bytes.extend_from_slice(c.encode(&mut buf).unwrap());
    }
    let mut d = Decoder::new();
    let events = feed(&mut d, &bytes);
    assert_eq!(
        events,
        [
            Event::Packet(0, vec![]),
            Event::Packet(4, vec![0x3b, 0x01, 0x00]),
            Event::Packet(11, vec![0x3b, 0x2c, 0x01]),
        ]
    );
    assert_eq!(
        d.stats,
        DecoderStats {
            packets: 3,
            ..DecoderStats::default()
        }
    );
    assert!(d.is_idle());
}

#[test]
fn each_fault_is_counted() {
    let mut d = Decoder::new();
    // Garbage, a repeated first header byte, a lone first header byte.
    assert!(
        feed(
            &mut d,
            &[0x00, 0xfb, 0x13, 0xfa, 0xfa, 0xfb, 0x03, 0x00, 0x00, 0x00]
        )
        .len()
            == 1
    );
    assert_eq!(d.stats.garbage_bytes, 4);
    assert!(feed(&mut d, &[0xfa, 0x42]).is_empty());
    assert_eq!(d.stats.garbage_bytes, 6);
    // Counts out of range.
    assert_eq!(
        feed(&mut d, &[0xfa, 0xfb, 0x02]),
        [Event::Error(DecodeError::ShortCount { count: 2 })]
    );
    assert_eq!(
        feed(&mut d, &[0xfa, 0xfb, 201]),
        [Event::Error(DecodeError::Oversize { count: 201 })]
    );
    // A bad checksum.
    assert_eq!(
        feed(&mut d, &[0xfa, 0xfb, 0x03, 0x07, 0x00, 0x08]),
        [Event::Error(DecodeError::BadChecksum {
            computed: 7,
            received: 8
        })]
    );
    assert_eq!(
        d.stats,
        DecoderStats {
            packets: 1,
            bad_checksum: 1,
            oversize: 1,
            short_count: 1,
            garbage_bytes: 6,
        }
    );
    assert_eq!(d.stats.errors(), 3);
}

#[test]
fn rejected_count_may_start_the_next_header() {
    // 0xFA read as a count is oversize, and also the start of the real header.
    let mut d = Decoder::new();
    let events = feed(&mut d, &[0xfa, 0xfb, 0xfa, 0xfb, 0x03, 0x1d, 0x00, 0x1d]);
    assert_eq!(
        events,
        [
            Event::Error(DecodeError::Oversize { count: 0xfa }),
            Event::Packet(0x1d, vec![]),
        ]
    );
    assert_eq!(d.stats.garbage_bytes, 0);
}

#[test]
fn reset_drops_a_partial_frame() {
    let mut d = Decoder::new();
    assert!(feed(&mut d, &[0xfa, 0xfb, 0x06, 0x0b]).is_empty());
    assert!(!d.is_idle());
    d.reset();
    assert!(d.is_idle());
    let events = feed(&mut d, &[0xfa, 0xfb, 0x03, 0x00, 0x00, 0x00]);
    assert_eq!(events, [Event::Packet(0, vec![])]);
}

#[test]
fn largest_frame() {
    let data = [HEADER0; MAX_DATA_LEN];
    let mut d = Decoder::new();
    let events = feed(&mut d, &frame(HEADER1, &data));
    assert_eq!(events, [Event::Packet(HEADER1, data.to_vec())]);
}

/// One piece of a test stream.
#[derive(Clone, Debug)]
enum Item {
    /// A valid packet.
    Valid(u8, Vec<u8>),
    /// Bytes without 0xFA, so no header can form in them.
    Garbage(Vec<u8>),
    /// A packet whose checksum byte (high or low) is XORed with a nonzero mask.
    BadChecksum(u8, Vec<u8>, bool, u8),
    /// A header followed by an out-of-range count (never 0xFA, which would start a header).
    BadCount(u8),
    /// 0xFA followed by a byte that is neither header byte.
    LoneHeader(u8),
}

fn data() -> impl Strategy<Value = Vec<u8>> {
    proptest::collection::vec(any::<u8>(), 0..=MAX_DATA_LEN)
}

fn item() -> impl Strategy<Value = Item> {
    let not_header0 = any::<u8>().prop_filter("no 0xFA", |b| *b != HEADER0);
    let neither = any::<u8>().prop_filter("no header byte", |b| *b != HEADER0 && *b != HEADER1);
    let bad_count = prop_oneof![0..MIN_COUNT, (MAX_COUNT + 1)..=u8::MAX]
        .prop_filter("no 0xFA", |b| *b != HEADER0);
    prop_oneof![
        4 => (any::<u8>(), data()).prop_map(|(id, d)| Item::Valid(id, d)),
        2 => proptest::collection::vec(not_header0, 1..40).prop_map(Item::Garbage),
        1 => (any::<u8>(), data(), any::<bool>(), 1..=u8::MAX)
            .prop_map(|(id, d, high, mask)| Item::BadChecksum(id, d, high, mask)),
        1 => bad_count.prop_map(Item::BadCount),
        1 => neither.prop_map(Item::LoneHeader),
    ]
}

/// Bytes of a stream and the events and counters the decoder must produce for it.
fn render(items: &[Item]) -> (Vec<u8>, Vec<Event>, DecoderStats) {
    let mut bytes = Vec::new();
    let mut events = Vec::new();
    let mut stats = DecoderStats::default();
    for item in items {
        match item {
            Item::Valid(id, d) => {
                bytes.extend(frame(*id, d));
                events.push(Event::Packet(*id, d.clone()));
                stats.packets += 1;
            }
            Item::Garbage(g) => {
                bytes.extend(g);
                stats.garbage_bytes += g.len() as u32;
            }
            Item::BadChecksum(id, d, high, mask) => {
                let mut f = frame(*id, d);
                let n = f.len();
                let at = if *high { n - 2 } else { n - 1 };
                f[at] ^= mask;
                let computed = Packet::new(*id, d).checksum();
                let received = u16::from_be_bytes([f[n - 2], f[n - 1]]);
                bytes.extend(f);
                events.push(Event::Error(DecodeError::BadChecksum {
                    computed,
                    received,
                }));
                stats.bad_checksum += 1;
            }
            Item::BadCount(count) => {
                bytes.extend([HEADER0, HEADER1, *count]);
                if *count < MIN_COUNT {
                    events.push(Event::Error(DecodeError::ShortCount { count: *count }));
                    stats.short_count += 1;
                } else {
                    events.push(Event::Error(DecodeError::Oversize { count: *count }));
                    stats.oversize += 1;
                }
            }
            Item::LoneHeader(b) => {
                bytes.extend([HEADER0, *b]);
                stats.garbage_bytes += 2;
            }
        }
    }
    (bytes, events, stats)
}

proptest! {
    /// Every packet sent intact comes out, in order; nothing else does; every injected fault
    /// is reported and counted.
    #[test]
    fn noisy_stream(items in proptest::collection::vec(item(), 0..24)) {
        let (bytes, expected, stats) = render(&items);
        let mut d = Decoder::new();
        prop_assert_eq!(feed(&mut d, &bytes), expected);
        prop_assert_eq!(d.stats, stats);
        prop_assert!(d.is_idle());
    }

    /// Arbitrary bytes: no panic, every packet out has a good checksum, and the counters
    /// match what came out.
    #[test]
    fn arbitrary_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..2048)) {
        let mut d = Decoder::new();
        let events = feed(&mut d, &bytes);
        let mut packets = 0u32;
        let mut errors = 0u32;
        for e in &events {
            match e {
                Event::Packet(id, data) => {
                    packets += 1;
                    let f = frame(*id, data);
                    prop_assert_eq!(Packet::parse_frame(&f), Ok(Packet::new(*id, data)));
                }
                Event::Error(_) => errors += 1,
            }
        }
        prop_assert_eq!(d.stats.packets, packets);
        prop_assert_eq!(d.stats.errors(), errors);
    }

    /// Arbitrary bytes with 0xFA and 0xFB frequent, so headers and counts are often hit.
    #[test]
    fn header_heavy_bytes(bytes in proptest::collection::vec(
        prop_oneof![Just(HEADER0), Just(HEADER1), 0u8..8, any::<u8>()], 0..2048))
    {
        let mut d = Decoder::new();
        let events = feed(&mut d, &bytes);
        let packets = events.iter().filter(|e| matches!(e, Event::Packet(..))).count();
        prop_assert_eq!(d.stats.packets as usize, packets);
        prop_assert_eq!(d.stats.errors() as usize, events.len() - packets);
    }

    /// A valid packet after any junk is found once the junk is flushed by the decoder's own
    /// rules: here, junk without 0xFA.
    #[test]
    fn resync_after_junk(
        junk in proptest::collection::vec(any::<u8>().prop_filter("no 0xFA", |b| *b != HEADER0), 0..300),
        id in any::<u8>(),
        d in data(),
    ) {
        let mut dec = Decoder::new();
        let mut bytes = junk.clone();
        bytes.extend(frame(id, &d));
        let events = feed(&mut dec, &bytes);
        prop_assert_eq!(events, vec![Event::Packet(id, d)]);
        prop_assert_eq!(dec.stats.garbage_bytes as usize, junk.len());
    }
}

#[test]
fn decoder_is_small() {
    // One packet's bytes after the count, plus a little state.
    assert!(core::mem::size_of::<Decoder>() <= usize::from(MAX_COUNT) + 40);
}

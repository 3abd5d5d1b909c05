//! The frame layer: checksum, framing limits, and the encode errors.

use arcos::{
    Arg, Command, Config, DecodeError, EncodeError, MAX_COUNT, MAX_DATA_LEN, MAX_FRAME_LEN,
    MAX_SIP_SONAR_READINGS, Packet, PacketWriter, RawCommand, Sip, SonarReading, SonarReadings,
    SyncReply, checksum,
};

#[test]
fn checksum_pairs_and_odd_byte() {
    assert_eq!(checksum(&[]), 0);
    assert_eq!(checksum(&[0x1d]), 0x001d);
    assert_eq!(checksum(&[0x04, 0x3b, 0x01, 0x00]), 0x053b);
    // Odd length: 0x0102 + 0x0304, then 0x05 XORed into the low byte.
    assert_eq!(checksum(&[0x01, 0x02, 0x03, 0x04, 0x05]), 0x0406 ^ 0x05);
    // Pairs wrap at 16 bits.
    assert_eq!(checksum(&[0xff, 0xff, 0x00, 0x02]), 0x0001);
    let packet = Packet::new(0x01, &[0x02, 0x03, 0x04, 0x05]);
    assert_eq!(packet.checksum(), 0x0406 ^ 0x05);
}

#[test]
fn parse_frame_errors() {
    assert_eq!(
        Packet::parse_frame(&[0xfa, 0xfc, 0x03, 0x00, 0x00, 0x00]),
        Err(DecodeError::BadHeader)
    );
    assert_eq!(Packet::parse_frame(&[0xfa]), Err(DecodeError::BadHeader));
    assert_eq!(
        Packet::parse_frame(&[0xfa, 0xfb, 0x02, 0x00, 0x00]),
        Err(DecodeError::ShortCount { count: 2 })
    );
    assert_eq!(
        Packet::parse_frame(&[0xfa, 0xfb, 201]),
        Err(DecodeError::Oversize { count: 201 })
    );
    assert_eq!(
        Packet::parse_frame(&[0xfa, 0xfb, 0x03, 0x00, 0x00]),
        Err(DecodeError::LengthMismatch {
            expected: 6,
            actual: 5
        })
    );
    assert_eq!(
        Packet::parse_frame(&[0xfa, 0xfb, 0x03, 0x07, 0x00, 0x08]),
        Err(DecodeError::BadChecksum {
            computed: 0x0007,
            received: 0x0008
        })
    );
}

#[test]
fn largest_packet() {
    let data = [0x55u8; MAX_DATA_LEN];
    let mut buf = [0u8; MAX_FRAME_LEN];
    let frame = Packet::new(0x99, &data).encode(&mut buf).unwrap();
    assert_eq!(frame.len(), MAX_FRAME_LEN);
    assert_eq!(frame[2], MAX_COUNT);
    let frame = frame.to_vec();
    assert_eq!(
        Packet::parse_frame(&frame),
        Ok(Packet::new(0x99, &data[..]))
    );
    let too_long = [0u8; MAX_DATA_LEN + 1];
    let mut big = [0u8; MAX_FRAME_LEN + 8];
    assert_eq!(
        Packet::new(0x99, &too_long).encode(&mut big),
        Err(EncodeError::TooLong)
    );
}

#[test]
fn buffer_too_small() {
    let mut buf = [0u8; 8];
    assert_eq!(
        Command::Vel(1).encode(&mut buf),
        Err(EncodeError::BufferTooSmall)
    );
    let mut tiny = [0u8; 3];
    assert_eq!(
        PacketWriter::new(&mut tiny, 0).err(),
        Some(EncodeError::BufferTooSmall)
    );
    let mut buf = [0u8; 5];
    assert_eq!(
        SyncReply::Sync0.encode(&mut buf),
        Err(EncodeError::BufferTooSmall)
    );
}

#[test]
fn invalid_arguments_and_strings() {
    let mut buf = [0u8; MAX_FRAME_LEN];
    assert_eq!(
        RawCommand::new(11, Arg::Int(65536)).encode(&mut buf),
        Err(EncodeError::ArgumentOutOfRange)
    );
    assert_eq!(
        RawCommand::new(11, Arg::Int(-65536)).encode(&mut buf),
        Err(EncodeError::ArgumentOutOfRange)
    );
    let long = [b'a'; 256];
    assert_eq!(
        RawCommand::new(15, Arg::Str(&long)).encode(&mut buf),
        Err(EncodeError::InvalidString)
    );
    assert_eq!(
        SyncReply::p3at("a\0b").encode(&mut buf),
        Err(EncodeError::InvalidString)
    );
    let long_name = "n".repeat(150);
    let config = Config {
        name: &long_name,
        ..Config::default()
    };
    assert_eq!(config.encode(&mut buf), Err(EncodeError::TooLong));
}

#[test]
fn sip_limits() {
    let mut buf = [0u8; MAX_FRAME_LEN];
    let full = (0..MAX_SIP_SONAR_READINGS)
        .map(|i| SonarReading {
            index: i as u8,
            range: i as u16,
        })
        .collect::<Vec<_>>();
    let mut sip = Sip {
        sonar: SonarReadings::from_slice(&full).unwrap(),
        ..Sip::default()
    };
    let frame = sip.encode(&mut buf).unwrap().to_vec();
    assert_eq!(Sip::decode(Packet::parse_frame(&frame).unwrap()), Ok(sip));
    let mut readings = SonarReadings::from_slice(&full).unwrap();
    assert!(readings.push(SonarReading::default()).is_err());
    readings.clear();
    assert!(readings.is_empty());
    // A full set of readings leaves no room for the trailing fields.
    sip.io = Some(Default::default());
    assert_eq!(sip.encode(&mut buf), Err(EncodeError::TooLong));
    // A trailing field after an unset one.
    let gap = Sip {
        charge_state: Some(1),
        ..Sip::default()
    };
    assert_eq!(gap.encode(&mut buf), Err(EncodeError::TailGap));
}

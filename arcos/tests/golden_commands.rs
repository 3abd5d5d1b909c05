//! Golden bytes of every typed client command.
//!
//! The first three are fixed by the spec; the rest are derived by hand from the packet
//! layout (header, count, id, argument type, magnitude low byte first, checksum of the
//! big-endian pairs from the id on, sent high byte first) and from what ARIA sends for each
//! command (`comInt(OPEN, 1)`, `comInt(CONFIG, 1)`, `com(PULSE)`, ...).

use arcos::{Command, MAX_FRAME_LEN, Packet, Phase};

fn encode(command: Command) -> Vec<u8> {
    let mut buf = [0u8; MAX_FRAME_LEN];
    command.encode(&mut buf).expect("encodes").to_vec()
}

/// Encodes `command`, compares with `expected`, and decodes `expected` back.
fn check(command: Command, expected: &[u8]) {
    assert_eq!(encode(command), expected, "{command:?}");
    let packet = Packet::parse_frame(expected).expect("valid frame");
    assert_eq!(
        Command::decode(packet, command.phase()),
        Ok(command),
        "{command:?}"
    );
}

#[test]
fn spec_sync0() {
    check(Command::Sync0, &[0xfa, 0xfb, 0x03, 0x00, 0x00, 0x00]);
}

#[test]
fn spec_enable_1() {
    check(
        Command::Enable(true),
        &[0xfa, 0xfb, 0x06, 0x04, 0x3b, 0x01, 0x00, 0x05, 0x3b],
    );
}

#[test]
fn spec_vel_300() {
    check(
        Command::Vel(300),
        &[0xfa, 0xfb, 0x06, 0x0b, 0x3b, 0x2c, 0x01, 0x37, 0x3c],
    );
}

#[test]
fn handshake() {
    check(Command::Sync1, &[0xfa, 0xfb, 0x03, 0x01, 0x00, 0x01]);
    check(Command::Sync2, &[0xfa, 0xfb, 0x03, 0x02, 0x00, 0x02]);
}

#[test]
fn session_control() {
    // PULSE is SYNC0's bytes; it decodes as PULSE once connected.
    check(Command::Pulse, &[0xfa, 0xfb, 0x03, 0x00, 0x00, 0x00]);
    check(
        Command::Open,
        &[0xfa, 0xfb, 0x06, 0x01, 0x3b, 0x01, 0x00, 0x02, 0x3b],
    );
    check(
        Command::Close,
        &[0xfa, 0xfb, 0x06, 0x02, 0x3b, 0x01, 0x00, 0x03, 0x3b],
    );
    check(
        Command::Config,
        &[0xfa, 0xfb, 0x06, 0x12, 0x3b, 0x01, 0x00, 0x13, 0x3b],
    );
}

#[test]
fn switches() {
    check(
        Command::Enable(false),
        &[0xfa, 0xfb, 0x06, 0x04, 0x3b, 0x00, 0x00, 0x04, 0x3b],
    );
    check(
        Command::Sonar(true),
        &[0xfa, 0xfb, 0x06, 0x1c, 0x3b, 0x01, 0x00, 0x1d, 0x3b],
    );
    check(
        Command::Sonar(false),
        &[0xfa, 0xfb, 0x06, 0x1c, 0x3b, 0x00, 0x00, 0x1c, 0x3b],
    );
}

#[test]
fn no_argument_commands() {
    // A lone id byte: the checksum is that byte XORed into zero.
    check(Command::SetO, &[0xfa, 0xfb, 0x03, 0x07, 0x00, 0x07]);
    check(Command::Stop, &[0xfa, 0xfb, 0x03, 0x1d, 0x00, 0x1d]);
    check(Command::EStop, &[0xfa, 0xfb, 0x03, 0x37, 0x00, 0x37]);
}

#[test]
fn limits_and_accelerations() {
    check(
        Command::SetV(400),
        &[0xfa, 0xfb, 0x06, 0x06, 0x3b, 0x90, 0x01, 0x96, 0x3c],
    );
    check(
        Command::SetRv(100),
        &[0xfa, 0xfb, 0x06, 0x0a, 0x3b, 0x64, 0x00, 0x6e, 0x3b],
    );
    check(
        Command::SetA(300),
        &[0xfa, 0xfb, 0x06, 0x05, 0x3b, 0x2c, 0x01, 0x31, 0x3c],
    );
    // A deceleration: negative, sent as 0x1B and the magnitude.
    check(
        Command::SetA(-600),
        &[0xfa, 0xfb, 0x06, 0x05, 0x1b, 0x58, 0x02, 0x5d, 0x1d],
    );
    check(
        Command::SetRa(-100),
        &[0xfa, 0xfb, 0x06, 0x17, 0x1b, 0x64, 0x00, 0x7b, 0x1b],
    );
}

#[test]
fn motion() {
    check(
        Command::Vel(-300),
        &[0xfa, 0xfb, 0x06, 0x0b, 0x1b, 0x2c, 0x01, 0x37, 0x1c],
    );
    check(
        Command::RVel(-45),
        &[0xfa, 0xfb, 0x06, 0x15, 0x1b, 0x2d, 0x00, 0x42, 0x1b],
    );
    check(
        Command::Rotate(30),
        &[0xfa, 0xfb, 0x06, 0x09, 0x3b, 0x1e, 0x00, 0x27, 0x3b],
    );
    check(
        Command::Head(-90),
        &[0xfa, 0xfb, 0x06, 0x0c, 0x1b, 0x5a, 0x00, 0x66, 0x1b],
    );
    check(
        Command::Move(1000),
        &[0xfa, 0xfb, 0x06, 0x08, 0x3b, 0xe8, 0x03, 0xf0, 0x3e],
    );
    check(
        Command::DHead(15),
        &[0xfa, 0xfb, 0x06, 0x0d, 0x3b, 0x0f, 0x00, 0x1c, 0x3b],
    );
}

#[test]
fn integer_extremes() {
    // −32768 has magnitude 0x8000, as ARIA's comInt produces by negating a short.
    check(
        Command::Vel(i16::MIN),
        &[0xfa, 0xfb, 0x06, 0x0b, 0x1b, 0x00, 0x80, 0x0b, 0x9b],
    );
    check(
        Command::Vel(i16::MAX),
        &[0xfa, 0xfb, 0x06, 0x0b, 0x3b, 0xff, 0x7f, 0x0a, 0xba],
    );
}

#[test]
fn vel2() {
    // Left in the high byte, right in the low byte, taken as one short: (10, −5) is 0x0AFB,
    // positive.
    check(
        Command::Vel2 {
            left: 10,
            right: -5,
        },
        &[0xfa, 0xfb, 0x06, 0x20, 0x3b, 0xfb, 0x0a, 0x1b, 0x45],
    );
    // (−1, 1) is 0xFF01 = −255 as a short: sent negative with magnitude 255.
    check(
        Command::Vel2 { left: -1, right: 1 },
        &[0xfa, 0xfb, 0x06, 0x20, 0x1b, 0xff, 0x00, 0x1f, 0x1b],
    );
    check(
        Command::Vel2 {
            left: -128,
            right: 127,
        },
        &[0xfa, 0xfb, 0x06, 0x20, 0x1b, 0x81, 0x7f, 0xa1, 0x9a],
    );
}

#[test]
fn phase_decides_ids_0_to_2() {
    let sync0 = [0xfa, 0xfb, 0x03, 0x00, 0x00, 0x00];
    let packet = Packet::parse_frame(&sync0).unwrap();
    assert_eq!(
        Command::decode(packet, Phase::Handshake),
        Ok(Command::Sync0)
    );
    assert_eq!(
        Command::decode(packet, Phase::Connected),
        Ok(Command::Pulse)
    );
    let sync1 = [0xfa, 0xfb, 0x03, 0x01, 0x00, 0x01];
    let packet = Packet::parse_frame(&sync1).unwrap();
    assert_eq!(
        Command::decode(packet, Phase::Handshake),
        Ok(Command::Sync1)
    );
    assert_eq!(Command::decode(packet, Phase::Connected), Ok(Command::Open));
    // OPEN with its argument is OPEN even during the handshake.
    let open = [0xfa, 0xfb, 0x06, 0x01, 0x3b, 0x01, 0x00, 0x02, 0x3b];
    let packet = Packet::parse_frame(&open).unwrap();
    assert_eq!(Command::decode(packet, Phase::Handshake), Ok(Command::Open));
}

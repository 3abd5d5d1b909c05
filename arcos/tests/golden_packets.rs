//! Golden bytes of every server packet kind and of untyped commands, derived by hand from the
//! field layouts ARIA reads (`processMotorPacket`, `ArRobotConfigPacketReader::packetHandler`,
//! `asyncConnectHandler`) and AMRISim writes (`EmulatePioneer.cc`).

use arcos::{
    Arg, Command, Config, ConfigExtension, MAX_FRAME_LEN, Packet, ParseError, Phase, RawCommand,
    ServerPacket, Sip, SipIo, SonarReading, SonarReadings, SyncReply, cmd,
};

fn frame_of(encode: impl FnOnce(&mut [u8]) -> Vec<u8>) -> Vec<u8> {
    let mut buf = [0u8; MAX_FRAME_LEN];
    encode(&mut buf)
}

#[test]
fn sync_replies() {
    let sync0 = frame_of(|b| SyncReply::Sync0.encode(b).unwrap().to_vec());
    assert_eq!(sync0, [0xfa, 0xfb, 0x03, 0x00, 0x00, 0x00]);
    let sync1 = frame_of(|b| SyncReply::Sync1.encode(b).unwrap().to_vec());
    assert_eq!(sync1, [0xfa, 0xfb, 0x03, 0x01, 0x00, 0x01]);
    // What AMRISim sends for a p3at: "AMRISim\0Pioneer\0p3at\0".
    let expected = [
        0xfa, 0xfb, 0x18, 0x02, 0x41, 0x4d, 0x52, 0x49, 0x53, 0x69, 0x6d, 0x00, 0x50, 0x69, 0x6f,
        0x6e, 0x65, 0x65, 0x72, 0x00, 0x70, 0x33, 0x61, 0x74, 0x00, 0xe7, 0xba,
    ];
    let reply = SyncReply::p3at("AMRISim");
    assert_eq!(frame_of(|b| reply.encode(b).unwrap().to_vec()), expected);
    let packet = Packet::parse_frame(&expected).unwrap();
    assert_eq!(SyncReply::decode(packet), Ok(reply));
    assert_eq!(ServerPacket::decode(packet), Ok(ServerPacket::Sync(reply)));
    assert_eq!(
        reply,
        SyncReply::Sync2 {
            name: "AMRISim",
            class: "Pioneer",
            subclass: "p3at"
        }
    );
}

/// The fixed part only, as a stopped robot with no sonar sends it.
#[test]
fn sip_minimal() {
    let sip = Sip {
        moving: false,
        x: 1000,
        y: 0x7fff,
        heading: -1024,
        left_vel: 250,
        right_vel: 300,
        battery_dv: 129,
        stall_bumpers: 0x0101,
        control: 0,
        flags: 0x001f,
        compass: 45,
        ..Sip::default()
    };
    let expected = [
        0xfa, 0xfb, 0x16, 0x32, 0xe8, 0x03, 0xff, 0x7f, 0x00, 0xfc, 0xfa, 0x00, 0x2c, 0x01, 0x81,
        0x01, 0x01, 0x00, 0x00, 0x1f, 0x00, 0x2d, 0x00, 0x01, 0x8f,
    ];
    assert_eq!(frame_of(|b| sip.encode(b).unwrap().to_vec()), expected);
    let decoded = Sip::decode(Packet::parse_frame(&expected).unwrap()).unwrap();
    assert_eq!(decoded, sip);
    assert!(decoded.left_stalled() && decoded.right_stalled());
    assert!(decoded.motors_enabled() && decoded.sonar_enabled() && !decoded.estop());
    assert_eq!((decoded.front_bumpers(), decoded.rear_bumpers()), (0, 0));
}

/// Two sonar readings and the trailing fields AMRISim writes, up to the state of charge.
fn amrisim_sip() -> Sip {
    Sip {
        moving: true,
        x: 0x8123,
        y: 20,
        heading: 2048,
        left_vel: -100,
        right_vel: -120,
        battery_dv: 125,
        stall_bumpers: 0xfe03,
        control: 512,
        flags: 0x0001,
        compass: 0,
        sonar: SonarReadings::from_slice(&[
            SonarReading {
                index: 3,
                range: 1500,
            },
            SonarReading {
                index: 11,
                range: 5000,
            },
        ])
        .unwrap(),
        io: Some(SipIo {
            gripper_state: 0,
            analog_port: 0,
            analog: 0,
            digital_in: 0xff,
            digital_out: 0x00,
        }),
        battery_dv_u16: Some(126),
        charge_state: Some(0),
        rot_vel: Some(-75),
        fault_flags: Some(0),
        lat_vel: Some(0),
        temperature: Some(-127),
        state_of_charge: Some(0),
        controller_time_us: None,
        flags3: None,
    }
}

#[test]
fn sip_as_amrisim_sends_it() {
    let sip = amrisim_sip();
    let expected = [
        0xfa, 0xfb, 0x2c, 0x33, 0x23, 0x81, 0x14, 0x00, 0x00, 0x08, 0x9c, 0xff, 0x88, 0xff, 0x7d,
        0x03, 0xfe, 0x00, 0x02, 0x01, 0x00, 0x00, 0x02, 0x03, 0xdc, 0x05, 0x0b, 0x88, 0x13, 0x00,
        0x00, 0x00, 0xff, 0x00, 0x7e, 0x00, 0x00, 0xb5, 0xff, 0x00, 0x00, 0x00, 0x00, 0x81, 0x00,
        0x8a, 0x50,
    ];
    assert_eq!(frame_of(|b| sip.encode(b).unwrap().to_vec()), expected);
    let packet = Packet::parse_frame(&expected).unwrap();
    let decoded = Sip::decode(packet).unwrap();
    assert_eq!(decoded, sip);
    assert!(decoded.left_stalled() && !decoded.right_stalled());
    // 0xfe03: bit 1 is rear segment 1; bits 9–15 are all seven front segments.
    assert_eq!(decoded.rear_bumpers(), 0b1);
    assert_eq!(decoded.front_bumpers(), 0x7f);
    assert!(decoded.motors_enabled() && !decoded.sonar_enabled());
    assert_eq!(ServerPacket::decode(packet), Ok(ServerPacket::Sip(sip)));
}

#[test]
fn sip_every_field() {
    let sip = Sip {
        controller_time_us: Some(0x1234_5678),
        flags3: Some(0xdead_beef),
        ..amrisim_sip()
    };
    let expected = [
        0xfa, 0xfb, 0x34, 0x33, 0x23, 0x81, 0x14, 0x00, 0x00, 0x08, 0x9c, 0xff, 0x88, 0xff, 0x7d,
        0x03, 0xfe, 0x00, 0x02, 0x01, 0x00, 0x00, 0x02, 0x03, 0xdc, 0x05, 0x0b, 0x88, 0x13, 0x00,
        0x00, 0x00, 0xff, 0x00, 0x7e, 0x00, 0x00, 0xb5, 0xff, 0x00, 0x00, 0x00, 0x00, 0x81, 0x00,
        0x78, 0x56, 0x34, 0x12, 0xef, 0xbe, 0xad, 0xde, 0xd4, 0x54,
    ];
    assert_eq!(frame_of(|b| sip.encode(b).unwrap().to_vec()), expected);
    assert_eq!(
        Sip::decode(Packet::parse_frame(&expected).unwrap()),
        Ok(sip)
    );
}

/// A CONFIG as AMRISim fills it for a p3at (its `case ArCommands::CONFIG`), with round
/// numbers in the speed fields. The packet has an odd number of bytes from the id on, so its
/// checksum XORs the last one in.
fn amrisim_config() -> Config<'static> {
    Config {
        robot_type: "Pioneer",
        subtype: "p3at",
        serial_number: "SIM",
        rot_vel_top: 360,
        trans_vel_top: 1200,
        rot_accel_top: 300,
        trans_accel_top: 1000,
        pwm_max: 400,
        name: "AMRISim",
        sip_cycle_ms: 100,
        front_sonar: 1,
        rear_sonar: 1,
        watchdog_ms: 2000,
        rot_vel_max: 100,
        trans_vel_max: 750,
        rot_accel: 100,
        rot_decel: 100,
        trans_accel: 300,
        trans_decel: 300,
        reset_baud: 2,
        firmware_version: "1.0",
        ..Config::default()
    }
}

const AMRISIM_CONFIG_DATA: [u8; 119] = [
    0x20, 0x50, 0x69, 0x6f, 0x6e, 0x65, 0x65, 0x72, 0x00, 0x70, 0x33, 0x61, 0x74, 0x00, 0x53, 0x49,
    0x4d, 0x00, 0x00, 0x68, 0x01, 0xb0, 0x04, 0x2c, 0x01, 0xe8, 0x03, 0x90, 0x01, 0x41, 0x4d, 0x52,
    0x49, 0x53, 0x69, 0x6d, 0x00, 0x64, 0x00, 0x00, 0x00, 0x00, 0x01, 0x00, 0x01, 0x00, 0x00, 0x00,
    0x00, 0xd0, 0x07, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x64, 0x00, 0xee, 0x02,
    0x64, 0x00, 0x64, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x2c, 0x01, 0x2c, 0x01, 0x00, 0x00,
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x02, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,
    0x00, 0x00, 0x31, 0x2e, 0x30, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,
];

#[test]
fn config_as_amrisim_sends_it() {
    let config = amrisim_config();
    let mut expected = vec![0xfa, 0xfb, 0x79];
    expected.extend_from_slice(&AMRISIM_CONFIG_DATA);
    expected.extend_from_slice(&[0x92, 0x25]);
    assert_eq!(frame_of(|b| config.encode(b).unwrap().to_vec()), expected);
    let packet = Packet::parse_frame(&expected).unwrap();
    let decoded = Config::decode(packet).unwrap();
    assert_eq!(decoded, config);
    assert_eq!(decoded.sonar_count(), 16);
    assert!(decoded.resets_baud() && !decoded.has_gyro());
    assert_eq!(
        ServerPacket::decode(packet),
        Ok(ServerPacket::Config(config))
    );
}

#[test]
fn config_with_extension() {
    let config = Config {
        extension: Some(ConfigExtension {
            pdb_port: 1,
            gyro_rate_limit: 300,
            high_temperature_shutdown: 60,
            power_bits: 0x00ff,
            battery_type: 2,
            state_of_charge_low: 20,
            state_of_charge_shutdown: 5,
            bootloader_version: "boot1",
            config_flags: 0x11,
            gyro_fw_version: -2,
        }),
        ..amrisim_config()
    };
    let mut expected = vec![0xfa, 0xfb, 0x90];
    expected.extend_from_slice(&AMRISIM_CONFIG_DATA);
    expected.extend_from_slice(&[
        0x01, 0x2c, 0x01, 0x3c, 0xff, 0x00, 0x02, 0x14, 0x00, 0x05, 0x00, 0x62, 0x6f, 0x6f, 0x74,
        0x31, 0x00, 0x11, 0x00, 0x00, 0x00, 0xfe, 0xff, 0x27, 0x0a,
    ]);
    assert_eq!(frame_of(|b| config.encode(b).unwrap().to_vec()), expected);
    assert_eq!(
        Config::decode(Packet::parse_frame(&expected).unwrap()),
        Ok(config)
    );
}

#[test]
fn config_extension_read_like_aria() {
    // Only the PDB port and one byte of the gyro rate limit: ARIA reads the port, finds too
    // few bytes for the rate limit (0, nothing consumed), then reads that byte as the
    // temperature, and zeros/empty for the rest.
    let mut data = AMRISIM_CONFIG_DATA[1..].to_vec();
    data.extend_from_slice(&[0x07, 0x2a]);
    let config = Config::decode(Packet::new(0x20, &data)).unwrap();
    assert_eq!(
        config.extension,
        Some(ConfigExtension {
            pdb_port: 7,
            gyro_rate_limit: 0,
            high_temperature_shutdown: 0x2a,
            ..ConfigExtension::default()
        })
    );
    assert_eq!(ConfigExtension::default().high_temperature_shutdown, -128);
}

#[test]
fn other_server_packets_pass_through() {
    let packet = Packet::new(0x90, &[1, 2, 3]);
    assert_eq!(
        ServerPacket::decode(packet),
        Ok(ServerPacket::Other(packet))
    );
    let frame = frame_of(|b| ServerPacket::Other(packet).encode(b).unwrap().to_vec());
    // 0x9001 + 0x0203 = 0x9204.
    assert_eq!(
        frame,
        [0xfa, 0xfb, 0x06, 0x90, 0x01, 0x02, 0x03, 0x92, 0x04]
    );
}

#[test]
fn raw_string_command() {
    // POLLING with a three-byte sequence: 0x2B, length, bytes.
    let raw = RawCommand::new(cmd::POLLING, Arg::Str(&[1, 2, 3]));
    let expected = [
        0xfa, 0xfb, 0x08, 0x03, 0x2b, 0x03, 0x01, 0x02, 0x03, 0x08, 0x2f,
    ];
    assert_eq!(frame_of(|b| raw.encode(b).unwrap().to_vec()), expected);
    let packet = Packet::parse_frame(&expected).unwrap();
    assert_eq!(RawCommand::parse(packet), Ok(raw));
    assert_eq!(
        Command::decode(packet, Phase::Connected),
        Err(ParseError::UnknownCommand { id: cmd::POLLING })
    );
}

#[test]
fn raw_command_with_trailing_bytes() {
    // AMRISim's SETO with a pose: argument type, then x, y, th as two-byte integers.
    let packet = Packet::new(cmd::SETO, &[0x3b, 0x10, 0x00, 0x20, 0x00, 0x5a, 0x00]);
    let raw = RawCommand::parse(packet).unwrap();
    assert_eq!(raw.arg, Arg::Int(16));
    assert_eq!(raw.trailing, [0x20, 0x00, 0x5a, 0x00]);
    assert_eq!(Command::decode(packet, Phase::Connected), Ok(Command::SetO));
}

#[test]
fn command_decode_errors() {
    let connected = |id, data: &[u8]| Command::decode(Packet::new(id, data), Phase::Connected);
    assert_eq!(
        connected(200, &[]),
        Err(ParseError::UnknownCommand { id: 200 })
    );
    assert_eq!(
        connected(cmd::VEL, &[]),
        Err(ParseError::MissingArgument { id: cmd::VEL })
    );
    assert_eq!(
        connected(cmd::VEL, &[0x2b, 0x01, 0x41]),
        Err(ParseError::WrongArgType { id: cmd::VEL })
    );
    assert_eq!(
        connected(cmd::VEL, &[0x3b, 0x00, 0x80]),
        Err(ParseError::ArgumentOutOfRange {
            id: cmd::VEL,
            value: 32768
        })
    );
    assert_eq!(
        connected(cmd::VEL, &[0x3b, 0x01]),
        Err(ParseError::Truncated)
    );
    assert_eq!(
        connected(cmd::VEL, &[0x4b, 0x01, 0x00]),
        Err(ParseError::BadArgType { byte: 0x4b })
    );
    assert_eq!(
        connected(cmd::POLLING, &[0x2b, 0x05, 0x01]),
        Err(ParseError::Truncated)
    );
    // STOP ignores an argument it does not need.
    assert_eq!(connected(cmd::STOP, &[0x3b, 0x01, 0x00]), Ok(Command::Stop));
}

#[test]
fn server_decode_errors() {
    assert_eq!(
        Sip::decode(Packet::new(0x20, &[])),
        Err(ParseError::WrongId { id: 0x20 })
    );
    assert_eq!(
        Sip::decode(Packet::new(0x32, &[0; 10])),
        Err(ParseError::Truncated)
    );
    // A reading count that cannot fit one packet.
    let mut data = [0u8; 19];
    data[18] = 60;
    assert_eq!(
        Sip::decode(Packet::new(0x32, &data)),
        Err(ParseError::TooManySonarReadings { count: 60 })
    );
    // A trailing group cut short.
    let mut data = [0u8; 21];
    data[18] = 0;
    assert_eq!(
        Sip::decode(Packet::new(0x32, &data)),
        Err(ParseError::Truncated)
    );
    assert_eq!(
        Config::decode(Packet::new(0x20, b"Pioneer")),
        Err(ParseError::UnterminatedString)
    );
    assert_eq!(
        SyncReply::decode(Packet::new(2, b"a\0\xff\0c\0")),
        Err(ParseError::InvalidUtf8)
    );
    assert_eq!(
        SyncReply::decode(Packet::new(3, &[])),
        Err(ParseError::WrongId { id: 3 })
    );
}

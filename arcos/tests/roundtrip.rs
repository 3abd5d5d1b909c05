//! Encode → frame → decode round trips for every packet kind, over arbitrary field values.

use arcos::{
    Arg, Command, Config, ConfigExtension, EncodeError, MAX_DATA_LEN, MAX_FRAME_LEN, Packet,
    RawCommand, ServerPacket, Sip, SipIo, SonarReading, SonarReadings, SyncReply,
};
use proptest::prelude::*;

/// Most sonar readings that still leave room for every trailing SIP field.
const SONAR_WITH_FULL_TAIL: usize = 51;

fn command() -> impl Strategy<Value = Command> {
    prop_oneof![
        Just(Command::Sync0),
        Just(Command::Sync1),
        Just(Command::Sync2),
        Just(Command::Pulse),
        Just(Command::Open),
        Just(Command::Close),
        any::<bool>().prop_map(Command::Enable),
        Just(Command::SetO),
        any::<i16>().prop_map(Command::SetV),
        any::<i16>().prop_map(Command::SetRv),
        any::<i16>().prop_map(Command::SetA),
        any::<i16>().prop_map(Command::SetRa),
        any::<i16>().prop_map(Command::Vel),
        any::<i16>().prop_map(Command::RVel),
        (any::<i8>(), any::<i8>()).prop_map(|(left, right)| Command::Vel2 { left, right }),
        any::<i16>().prop_map(Command::Rotate),
        any::<i16>().prop_map(Command::Head),
        any::<i16>().prop_map(Command::Move),
        any::<i16>().prop_map(Command::DHead),
        Just(Command::Stop),
        Just(Command::EStop),
        any::<bool>().prop_map(Command::Sonar),
        Just(Command::Config),
    ]
}

/// A raw command as owned parts: id, argument (None, an integer, or string bytes) and
/// trailing bytes (only after an argument, or they would read as one).
#[derive(Clone, Debug)]
enum OwnedArg {
    None,
    Int(i32),
    Str(Vec<u8>),
}

fn raw_command() -> impl Strategy<Value = (u8, OwnedArg, Vec<u8>)> {
    let arg = prop_oneof![
        Just(OwnedArg::None),
        (-65535i32..=65535).prop_map(OwnedArg::Int),
        proptest::collection::vec(any::<u8>(), 0..=100).prop_map(OwnedArg::Str),
    ];
    (
        any::<u8>(),
        arg,
        proptest::collection::vec(any::<u8>(), 0..=90),
    )
        .prop_map(|(id, arg, trailing)| {
            let trailing = if matches!(arg, OwnedArg::None) {
                Vec::new()
            } else {
                trailing
            };
            (id, arg, trailing)
        })
}

fn sip() -> impl Strategy<Value = Sip> {
    let fixed = (
        any::<bool>(),
        any::<u16>(),
        any::<u16>(),
        any::<i16>(),
        any::<i16>(),
        any::<i16>(),
        any::<u8>(),
        any::<u16>(),
        any::<i16>(),
        any::<u16>(),
        any::<u8>(),
    );
    let sonar = proptest::collection::vec(
        (any::<u8>(), any::<u16>()).prop_map(|(index, range)| SonarReading { index, range }),
        0..=SONAR_WITH_FULL_TAIL,
    );
    let io = any::<[u8; 5]>().prop_map(|[g, p, a, i, o]| SipIo {
        gripper_state: g,
        analog_port: p,
        analog: a,
        digital_in: i,
        digital_out: o,
    });
    let tail = (
        io,
        any::<u16>(),
        any::<u8>(),
        any::<i16>(),
        any::<u16>(),
        any::<i16>(),
        any::<i8>(),
        any::<u8>(),
        any::<u32>(),
        any::<u32>(),
    );
    (fixed, sonar, tail, 0usize..=10).prop_map(|(f, sonar, t, present)| {
        let has = |n: usize| present > n;
        Sip {
            moving: f.0,
            x: f.1,
            y: f.2,
            heading: f.3,
            left_vel: f.4,
            right_vel: f.5,
            battery_dv: f.6,
            stall_bumpers: f.7,
            control: f.8,
            flags: f.9,
            compass: f.10,
            sonar: SonarReadings::from_slice(&sonar).unwrap(),
            io: has(0).then_some(t.0),
            battery_dv_u16: has(1).then_some(t.1),
            charge_state: has(2).then_some(t.2),
            rot_vel: has(3).then_some(t.3),
            fault_flags: has(4).then_some(t.4),
            lat_vel: has(5).then_some(t.5),
            temperature: has(6).then_some(t.6),
            state_of_charge: has(7).then_some(t.7),
            controller_time_us: has(8).then_some(t.8),
            flags3: has(9).then_some(t.9),
        }
    })
}

/// A short string without NUL, multi-byte characters included.
fn text() -> impl Strategy<Value = String> {
    "[a-zA-Z0-9 .é]{0,7}"
}

/// The numeric CONFIG fields, drawn as one array and dealt out in declaration order.
fn config_numbers() -> impl Strategy<Value = Vec<u16>> {
    proptest::collection::vec(any::<u16>(), 64)
}

fn build_config<'a>(s: &'a [String; 6], n: &[u16], ext: bool) -> Config<'a> {
    let mut it = n.iter().copied();
    let mut w = || it.next().unwrap();
    let b = |v: u16| v as u8;
    let mut c = Config {
        robot_type: &s[0],
        subtype: &s[1],
        serial_number: &s[2],
        name: &s[3],
        firmware_version: &s[4],
        ..Config::default()
    };
    c.four_motors = b(w());
    c.rot_vel_top = w();
    c.trans_vel_top = w();
    c.rot_accel_top = w();
    c.trans_accel_top = w();
    c.pwm_max = w();
    c.sip_cycle_ms = b(w());
    c.host_baud = b(w());
    c.aux1_baud = b(w());
    c.has_gripper = w();
    c.front_sonar = w();
    c.rear_sonar = b(w());
    c.low_battery_dv = w();
    c.rev_count = w();
    c.watchdog_ms = w();
    c.normal_motor_packets = b(w());
    c.stall_val = w();
    c.stall_count = w();
    c.joy_vel = w();
    c.joy_rot_vel = w();
    c.rot_vel_max = w();
    c.trans_vel_max = w();
    c.rot_accel = w();
    c.rot_decel = w();
    c.rot_kp = w();
    c.rot_kv = w();
    c.rot_ki = w();
    c.trans_accel = w();
    c.trans_decel = w();
    c.trans_kp = w();
    c.trans_kv = w();
    c.trans_ki = w();
    c.front_bumps = b(w());
    c.rear_bumps = b(w());
    c.charger = b(w());
    c.sonar_cycle_ms = b(w());
    c.reset_baud = b(w());
    c.gyro_type = b(w());
    c.drift_factor = w() as i16;
    c.aux2_baud = b(w());
    c.aux3_baud = b(w());
    c.ticks_mm = w();
    c.shutdown_voltage_dv = w();
    c.gyro_cw = w();
    c.gyro_ccw = w();
    c.kinematics_delay = b(w());
    c.lat_vel_top = w();
    c.lat_accel_top = w();
    c.lat_vel_max = w();
    c.lat_accel = w();
    c.lat_decel = w();
    c.powerbot_charge_threshold = w();
    if ext {
        c.extension = Some(ConfigExtension {
            pdb_port: b(w()),
            gyro_rate_limit: w(),
            high_temperature_shutdown: w() as i8,
            power_bits: w(),
            battery_type: b(w()),
            state_of_charge_low: w(),
            state_of_charge_shutdown: w(),
            bootloader_version: &s[5],
            config_flags: u32::from(w()) << 16 | u32::from(w()),
            gyro_fw_version: w() as i16,
        });
    }
    c
}

proptest! {
    #[test]
    fn commands(c in command()) {
        let mut buf = [0u8; MAX_FRAME_LEN];
        let frame = c.encode(&mut buf).unwrap().to_vec();
        let packet = Packet::parse_frame(&frame).unwrap();
        prop_assert_eq!(packet.id, c.id());
        prop_assert_eq!(Command::decode(packet, c.phase()), Ok(c));
    }

    #[test]
    fn raw_commands((id, arg, trailing) in raw_command()) {
        let arg = match &arg {
            OwnedArg::None => Arg::None,
            OwnedArg::Int(v) => Arg::Int(*v),
            OwnedArg::Str(s) => Arg::Str(s),
        };
        let raw = RawCommand { id, arg, trailing: &trailing };
        let mut buf = [0u8; MAX_FRAME_LEN];
        let frame = raw.encode(&mut buf).unwrap().to_vec();
        prop_assert_eq!(RawCommand::parse(Packet::parse_frame(&frame).unwrap()), Ok(raw));
    }

    #[test]
    fn packets(id in any::<u8>(), data in proptest::collection::vec(any::<u8>(), 0..=MAX_DATA_LEN)) {
        let packet = Packet::new(id, &data);
        let mut buf = [0u8; MAX_FRAME_LEN];
        let frame = packet.encode(&mut buf).unwrap().to_vec();
        prop_assert_eq!(frame.len(), data.len() + 6);
        prop_assert_eq!(Packet::parse_frame(&frame), Ok(packet));
    }

    #[test]
    fn sips(s in sip()) {
        let mut buf = [0u8; MAX_FRAME_LEN];
        let frame = s.encode(&mut buf).unwrap().to_vec();
        let packet = Packet::parse_frame(&frame).unwrap();
        prop_assert_eq!(Sip::decode(packet), Ok(s));
        prop_assert_eq!(ServerPacket::decode(packet), Ok(ServerPacket::Sip(s)));
    }

    #[test]
    fn configs(
        strings in [text(), text(), text(), text(), text(), text()],
        numbers in config_numbers(),
        ext in any::<bool>(),
    ) {
        let config = build_config(&strings, &numbers, ext);
        let mut buf = [0u8; MAX_FRAME_LEN];
        let frame = config.encode(&mut buf).unwrap().to_vec();
        let packet = Packet::parse_frame(&frame).unwrap();
        prop_assert_eq!(Config::decode(packet), Ok(config));
        prop_assert_eq!(ServerPacket::decode(packet), Ok(ServerPacket::Config(config)));
    }

    #[test]
    fn sync_replies(
        kind in 0u8..3,
        name in "[ -~&&[^\0]]{0,60}",
        class in "[a-zA-Z]{0,60}",
        subclass in "[a-z0-9-]{0,60}",
    ) {
        let reply = match kind {
            0 => SyncReply::Sync0,
            1 => SyncReply::Sync1,
            _ => SyncReply::Sync2 { name: &name, class: &class, subclass: &subclass },
        };
        let mut buf = [0u8; MAX_FRAME_LEN];
        let frame = reply.encode(&mut buf).unwrap().to_vec();
        let packet = Packet::parse_frame(&frame).unwrap();
        prop_assert_eq!(SyncReply::decode(packet), Ok(reply));
        prop_assert_eq!(ServerPacket::decode(packet), Ok(ServerPacket::Sync(reply)));
    }

    /// Typed decoding of arbitrary packet contents never panics, and whatever decodes
    /// re-encodes to a packet that decodes the same.
    #[test]
    fn decoding_arbitrary_contents(
        id in any::<u8>(),
        data in proptest::collection::vec(any::<u8>(), 0..=MAX_DATA_LEN),
        connected in any::<bool>(),
    ) {
        let packet = Packet::new(id, &data);
        let phase = if connected { arcos::Phase::Connected } else { arcos::Phase::Handshake };
        let mut buf = [0u8; MAX_FRAME_LEN];
        if let Ok(c) = Command::decode(packet, phase) {
            let frame = c.encode(&mut buf).unwrap().to_vec();
            prop_assert_eq!(Command::decode(Packet::parse_frame(&frame).unwrap(), c.phase()), Ok(c));
        }
        let _ = RawCommand::parse(packet);
        if let Ok(p) = ServerPacket::decode(packet) {
            // A SIP with bytes beyond its last field re-encodes shorter, so compare typed. A
            // CONFIG whose extension was cut short re-encodes it whole, which may not fit.
            match p.encode(&mut buf) {
                Ok(frame) => {
                    let frame = frame.to_vec();
                    prop_assert_eq!(ServerPacket::decode(Packet::parse_frame(&frame).unwrap()), Ok(p));
                }
                Err(e) => {
                    prop_assert_eq!(e, EncodeError::TooLong);
                    prop_assert!(matches!(p, ServerPacket::Config(_)));
                }
            }
        }
    }
}

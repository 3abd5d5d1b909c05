//! Sample messages shared by the tests.
#![allow(dead_code)]

use brain_core::brain::MAX_BEHAVIORS;
use brain_core::eb::EB_TARGETS;
use brain_core::fb::FB_VALUES;
use brain_core::io::{FEATURES, MAX_DETECTIONS, ODORS, SONARS};
use brain_core::{
    Behavior, Detection, Level, MotorCommand, Odometry, Reaction, Reason, SensorFrame,
    TargetReport, Telemetry, VisualFeatures,
};
use hil_protocol::{
    CoreMsg, Decoder, ErrorCode, HostMsg, MAX_FRAME, MAX_REPORT, Preset, QueryKind, StopReason,
    encode,
};
use serde::Serialize;
use serde::de::DeserializeOwned;

pub fn sensor_frame() -> SensorFrame {
    let mut detections = heapless::Vec::new();
    detections
        .push(Detection {
            distance_mm: 1250,
            bearing: -4096,
            features: VisualFeatures {
                hue_deg: 240,
                orientation_deg: 90,
                size_cm2: 300,
                cog_height_mm: 120,
                wideness_mm: 200,
                height_mm: 300,
            },
        })
        .unwrap();
    detections
        .push(Detection {
            distance_mm: 3999,
            bearing: 12000,
            features: VisualFeatures {
                hue_deg: 0,
                orientation_deg: 0,
                size_cm2: 50,
                cog_height_mm: 40,
                wideness_mm: 80,
                height_mm: 60,
            },
        })
        .unwrap();
    let mut sonar_mm = [5000; SONARS];
    sonar_mm[3] = 412;
    sonar_mm[4] = 0;
    sonar_mm[12] = 1777;
    SensorFrame {
        seq: 70_001,
        odometry: Odometry {
            x_mm: -12_345,
            y_mm: 678,
            heading: 49_152,
        },
        odor: [Level(7_500), Level(0)],
        punishment: Level(10_000),
        reward: Level(1),
        battery: Level(8_123),
        detections,
        sonar_mm,
        contact: brain_core::io::contact::BUMP_FRONT | brain_core::io::contact::STALL_LEFT,
    }
}

pub fn target_reports() -> heapless::Vec<TargetReport, MAX_REPORT> {
    let mut v = heapless::Vec::new();
    v.push(TargetReport {
        template: 0,
        x_mm: 2_400,
        y_mm: -1_200,
    })
    .unwrap();
    v.push(TargetReport {
        template: 1,
        x_mm: -300,
        y_mm: 4_100,
    })
    .unwrap();
    v
}

pub fn motor_command() -> MotorCommand {
    MotorCommand {
        turn: -8_192,
        forward_mm: 250,
        speed_mm_s: 600,
        behavior: Behavior::Homing,
        reason: Reason::Eb,
    }
}

pub fn telemetry() -> Telemetry {
    let mut fb_values: [heapless::Vec<(i32, i32), FB_VALUES>; FEATURES] = Default::default();
    fb_values[0].push((240 << 16, 3 << 16)).unwrap();
    fb_values[0].push((120 << 16, -(1 << 15))).unwrap();
    fb_values[4].push((200 << 16, 65_536)).unwrap();
    let mut bsn_spikes = heapless::Vec::new();
    bsn_spikes.extend_from_slice(&[3, 17]).unwrap();
    let mut drives = heapless::Vec::new();
    drives.extend_from_slice(&[52_429, 12_000]).unwrap();
    let mut targets = heapless::Vec::new();
    targets.extend_from_slice(&target_reports()).unwrap();
    Telemetry {
        seq: 70_001,
        robot_step: 70_002,
        mb_spikes: [0, 4, 12, 0, 7, 1],
        mb_reaction: Reaction::Escape,
        mb_weights: [[65_536, -3_277], [0, 131_072]],
        bsn_spikes,
        selected: Some(1),
        drives,
        fb_values,
        fb_danger: 196_608,
        eb_r_mm: 4_321,
        eb_nu: 0xDEAD_BEEF,
        targets,
        digest: 0x0123_4567_89AB_CDEF,
    }
}

/// One message per host → core variant, named as its golden file.
pub fn host_samples() -> Vec<(&'static str, HostMsg)> {
    vec![
        (
            "host_hello",
            HostMsg::Hello {
                protocol: hil_protocol::PROTOCOL_VERSION,
                schema: hil_protocol::SCHEMA,
            },
        ),
        (
            "host_configure",
            HostMsg::Configure {
                preset: Preset::Rescue,
                seed: 0x5EED_0000_0000_0042,
            },
        ),
        ("host_sensors", HostMsg::Sensors(sensor_frame())),
        ("host_query", HostMsg::Query(QueryKind::Digest)),
        ("host_reset", HostMsg::Reset),
    ]
}

/// One message per core → host variant, named as its golden file.
pub fn core_samples() -> Vec<(&'static str, CoreMsg)> {
    vec![
        (
            "core_hello_ack",
            CoreMsg::HelloAck {
                protocol: hil_protocol::PROTOCOL_VERSION,
                schema: hil_protocol::SCHEMA,
                build_id: 0xB01D_0001,
                max_frame: MAX_FRAME as u16,
                max_detections: MAX_DETECTIONS as u8,
                failsafe_ms: hil_protocol::FAILSAFE_TIMEOUT_MS,
            },
        ),
        (
            "core_command",
            CoreMsg::Command(motor_command(), telemetry()),
        ),
        ("core_report", CoreMsg::Report(target_reports())),
        ("core_digest", CoreMsg::Digest(0xFEED_FACE_CAFE_BEEF)),
        ("core_error", CoreMsg::Error(ErrorCode::NotConfigured)),
        ("core_stop", CoreMsg::Stop(StopReason::SensorTimeout)),
    ]
}

/// The largest sensor frame: every detection present, every field at its longest varint.
pub fn largest_sensor_frame() -> SensorFrame {
    let d = Detection {
        distance_mm: u16::MAX,
        bearing: i16::MIN,
        features: VisualFeatures {
            hue_deg: u16::MAX,
            orientation_deg: u16::MAX,
            size_cm2: u16::MAX,
            cog_height_mm: u16::MAX,
            wideness_mm: u16::MAX,
            height_mm: u16::MAX,
        },
    };
    let mut detections = heapless::Vec::new();
    while detections.push(d).is_ok() {}
    assert_eq!(detections.len(), MAX_DETECTIONS);
    SensorFrame {
        seq: u32::MAX,
        odometry: Odometry {
            x_mm: i32::MIN,
            y_mm: i32::MAX,
            heading: u16::MAX,
        },
        odor: [Level(u16::MAX); ODORS],
        punishment: Level(u16::MAX),
        reward: Level(u16::MAX),
        battery: Level(u16::MAX),
        detections,
        sonar_mm: [u16::MAX; SONARS],
        contact: u8::MAX,
    }
}

/// The largest telemetry: every vector full, every field at its longest varint.
pub fn largest_telemetry() -> Telemetry {
    let mut fb_values: [heapless::Vec<(i32, i32), FB_VALUES>; FEATURES] = Default::default();
    for v in &mut fb_values {
        while v.push((i32::MIN, i32::MAX)).is_ok() {}
    }
    let mut bsn_spikes = heapless::Vec::new();
    while bsn_spikes.push(u16::MAX).is_ok() {}
    let mut drives = heapless::Vec::new();
    while drives.push(i32::MIN).is_ok() {}
    let mut targets = heapless::Vec::new();
    while targets
        .push(TargetReport {
            template: u8::MAX,
            x_mm: i32::MIN,
            y_mm: i32::MIN,
        })
        .is_ok()
    {}
    assert_eq!(bsn_spikes.len(), MAX_BEHAVIORS);
    assert_eq!(targets.len(), EB_TARGETS);
    Telemetry {
        seq: u32::MAX,
        robot_step: u32::MAX,
        mb_spikes: [u16::MAX; 6],
        mb_reaction: Reaction::Approach,
        mb_weights: [[i32::MIN; 2]; ODORS],
        bsn_spikes,
        selected: Some(u8::MAX),
        drives,
        fb_values,
        fb_danger: i32::MIN,
        eb_r_mm: i32::MIN,
        eb_nu: u32::MAX,
        targets,
        digest: u64::MAX,
    }
}

pub fn largest_motor_command() -> MotorCommand {
    MotorCommand {
        turn: i16::MIN,
        forward_mm: i16::MIN,
        speed_mm_s: u16::MAX,
        behavior: Behavior::Rest,
        reason: Reason::Contact,
    }
}

/// Encodes `msg` into a fresh `MAX_FRAME` buffer.
pub fn frame_of<M: Serialize>(msg: &M) -> Vec<u8> {
    let mut buf = [0u8; MAX_FRAME];
    encode(msg, &mut buf).expect("encode").to_vec()
}

/// Feeds `bytes` to `dec`, collecting every outcome.
pub fn push_all<M: DeserializeOwned, const N: usize>(
    dec: &mut Decoder<N>,
    bytes: &[u8],
) -> Vec<Result<M, hil_protocol::FrameError>> {
    bytes.iter().filter_map(|&b| dec.push::<M>(b)).collect()
}

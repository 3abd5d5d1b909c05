//! Protocol version, schema hash and the handshake check.
//!
//! # Why a hand-maintained layout string
//! `postcard-schema` derives a const schema key, but only for types that implement its
//! `Schema` trait: the brain-core types the messages carry do not (and the orphan rule keeps
//! this crate from implementing it for them), so [`SCHEMA`] is the 64-bit FNV-1a hash, computed
//! at compile time, of [`LAYOUT`] — a description of every message type as postcard lays it
//! out — extended with the capacities brain-core exports.
//!
//! **The rule: when a message or any type it carries changes, update [`LAYOUT`] and bump
//! [`PROTOCOL_VERSION`].** The golden vectors (`testdata/*.hex`) and the layout tests in
//! `tests/` fail when brain-core's types change under this crate, so a change cannot slip
//! through unnoticed.

use core::fmt;

/// Version of the wire protocol; a host and a core with different versions refuse each other
/// at the handshake. Bump it with every change to [`LAYOUT`].
///
/// Version 2: [`CoreMsg::Stop`](crate::CoreMsg::Stop) (the fail-safe, unsolicited) and
/// `failsafe_ms` in [`CoreMsg::HelloAck`](crate::CoreMsg::HelloAck).
pub const PROTOCOL_VERSION: u16 = 2;

/// The wire layout of every message, in postcard terms: structs are their fields in order,
/// enums a varint variant index (listed in order) then the variant's fields, `Vec<T, CAP>` a
/// varint length then the elements, `[T; K]` K elements, `Option` a 0/1 byte, integers varints
/// (signed ones zigzagged) except `u8`. Capacities written as names are mixed into [`SCHEMA`]
/// by value.
pub const LAYOUT: &str = "\
HostMsg = enum { Hello { protocol: u16, schema: u64 }, Configure { preset: Preset, seed: u64 }, \
Sensors(SensorFrame), Query(QueryKind), Reset }
Preset = enum { Olfactory, Visual, Ellipsoid, Rescue, BsnTest }
QueryKind = enum { Targets, Digest }
CoreMsg = enum { HelloAck { protocol: u16, schema: u64, build_id: u32, max_frame: u16, \
max_detections: u8, failsafe_ms: u16 }, Command(MotorCommand, Telemetry), \
Report(Vec<TargetReport, MAX_REPORT>), Digest(u64), Error(ErrorCode), Stop(StopReason) }
ErrorCode = enum { VersionMismatch, SchemaMismatch, NotConfigured, BadFrame, Unsupported }
StopReason = enum { SensorTimeout, Panic }
SensorFrame = { seq: u32, odometry: Odometry, odor: [Level; ODORS], punishment: Level, \
reward: Level, battery: Level, detections: Vec<Detection, MAX_DETECTIONS>, \
sonar_mm: [u16; SONARS], contact: u8 }
Odometry = { x_mm: i32, y_mm: i32, heading: u16 }
Level = (u16)
Detection = { distance_mm: u16, bearing: i16, features: VisualFeatures }
VisualFeatures = { hue_deg: u16, orientation_deg: u16, size_cm2: u16, cog_height_mm: u16, \
wideness_mm: u16, height_mm: u16 }
MotorCommand = { turn: i16, forward_mm: i16, speed_mm_s: u16, behavior: Behavior, reason: Reason }
Behavior = enum { InitialEscape, Explore, Approach, Escape, Homing, AvoidObstacle, Rest }
Reason = enum { Startup, Bsn, Mb, Fb, Pb, Eb, Sonar, Contact }
Telemetry = { seq: u32, robot_step: u32, mb_spikes: [u16; 6], mb_reaction: Reaction, \
mb_weights: [[i32; 2]; ODORS], bsn_spikes: Vec<u16, MAX_BEHAVIORS>, selected: Option<u8>, \
drives: Vec<i32, MAX_BEHAVIORS>, fb_values: [Vec<(i32, i32), FB_VALUES>; FEATURES], \
fb_danger: i32, eb_r_mm: i32, eb_nu: u32, targets: Vec<TargetReport, EB_TARGETS>, digest: u64 }
Reaction = enum { None, Escape, Approach }
TargetReport = { template: u8, x_mm: i32, y_mm: i32 }
";

const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
const FNV_PRIME: u64 = 0x0000_0100_0000_01b3;

const fn fnv1a_extend(mut hash: u64, bytes: &[u8]) -> u64 {
    let mut i = 0;
    while i < bytes.len() {
        hash ^= bytes[i] as u64;
        hash = hash.wrapping_mul(FNV_PRIME);
        i += 1;
    }
    hash
}

/// 64-bit FNV-1a of `bytes` (a `const fn`).
pub const fn fnv1a(bytes: &[u8]) -> u64 {
    fnv1a_extend(FNV_OFFSET, bytes)
}

const fn schema() -> u64 {
    let caps = [
        crate::msg::MAX_REPORT,
        brain_core::io::ODORS,
        brain_core::io::MAX_DETECTIONS,
        brain_core::io::SONARS,
        brain_core::io::FEATURES,
        brain_core::brain::MAX_BEHAVIORS,
        brain_core::fb::FB_VALUES,
        brain_core::eb::EB_TARGETS,
    ];
    let mut hash = fnv1a(LAYOUT.as_bytes());
    let mut i = 0;
    while i < caps.len() {
        hash = fnv1a_extend(hash, &(caps[i] as u32).to_le_bytes());
        i += 1;
    }
    hash
}

/// The schema hash: FNV-1a of [`LAYOUT`], then of each capacity it names (`MAX_REPORT`,
/// `ODORS`, `MAX_DETECTIONS`, `SONARS`, `FEATURES`, `MAX_BEHAVIORS`, `FB_VALUES`, `EB_TARGETS`
/// as little-endian `u32`s, in that order).
pub const SCHEMA: u64 = schema();

/// A protocol version and schema hash, one side of the handshake.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Version {
    /// The protocol version.
    pub protocol: u16,
    /// The schema hash.
    pub schema: u64,
}

impl Version {
    /// This build's version: [`PROTOCOL_VERSION`] and [`SCHEMA`].
    pub const OURS: Version = Version {
        protocol: PROTOCOL_VERSION,
        schema: SCHEMA,
    };
}

impl fmt::Display for Version {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "protocol {} (schema {:#018x})",
            self.protocol, self.schema
        )
    }
}

/// A failed handshake: what each side speaks.
///
/// Displays as `host speaks protocol 1 (schema 0x…), core speaks protocol 2 (schema 0x…)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Mismatch {
    /// The host's version.
    pub host: Version,
    /// The core's version.
    pub core: Version,
}

impl Mismatch {
    /// The error code the core answers with: [`VersionMismatch`](crate::ErrorCode) when the
    /// protocol versions differ, [`SchemaMismatch`](crate::ErrorCode) when only the schemas
    /// do.
    pub fn error_code(&self) -> crate::ErrorCode {
        if self.host.protocol != self.core.protocol {
            crate::ErrorCode::VersionMismatch
        } else {
            crate::ErrorCode::SchemaMismatch
        }
    }
}

impl fmt::Display for Mismatch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "host speaks {}, core speaks {}", self.host, self.core)
    }
}

fn check(host: Version, core: Version) -> Result<(), Mismatch> {
    if host == core {
        Ok(())
    } else {
        Err(Mismatch { host, core })
    }
}

/// The core's check of a [`HostMsg::Hello`](crate::HostMsg::Hello): the host's `protocol`
/// and `schema` against this build's. Both must match.
pub fn check_hello(protocol: u16, schema: u64) -> Result<(), Mismatch> {
    check(Version { protocol, schema }, Version::OURS)
}

/// The host's check of a [`CoreMsg::HelloAck`](crate::CoreMsg::HelloAck): the core's
/// `protocol` and `schema` against this build's. Both must match.
pub fn check_hello_ack(protocol: u16, schema: u64) -> Result<(), Mismatch> {
    check(Version::OURS, Version { protocol, schema })
}

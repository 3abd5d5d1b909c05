//! The messages, one enum per direction.
//!
//! **Append-only.** postcard encodes an enum variant as its index in declaration order, so a
//! variant may only be added at the end of its enum, and every change to a message (or to a
//! brain-core type it carries) must update [`LAYOUT`](crate::LAYOUT) and bump
//! [`PROTOCOL_VERSION`](crate::PROTOCOL_VERSION).

use brain_core::{MotorCommand, SensorFrame, TargetReport, Telemetry};
use heapless::Vec;
use serde::{Deserialize, Serialize};

/// The most target reports a [`CoreMsg::Report`] carries (the ellipsoid body's long-term
/// memory, `brain_core::eb::EB_TARGETS`).
pub const MAX_REPORT: usize = 4;

// The report vector must hold every target the brain can remember.
const _: () = assert!(MAX_REPORT >= brain_core::eb::EB_TARGETS);

/// The brain presets the host can ask for; each names a `brain_core::BrainConfig`
/// constructor.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Preset {
    /// `BrainConfig::olfactory()` (two behaviors): the olfactory test, §IV.A.
    Olfactory,
    /// `BrainConfig::visual()` (two behaviors): the visual tests, §IV.B.
    Visual,
    /// `BrainConfig::ellipsoid()` (two behaviors): the ellipsoid-body tests, §IV.C.
    Ellipsoid,
    /// `BrainConfig::rescue()` (two behaviors): the rescue robot, §V.
    Rescue,
    /// `BrainConfig::bsn_test()` (four behaviors): the BSN test, §IV.D.
    BsnTest,
}

impl Preset {
    /// Every preset, in wire order.
    pub const ALL: [Preset; 5] = [
        Preset::Olfactory,
        Preset::Visual,
        Preset::Ellipsoid,
        Preset::Rescue,
        Preset::BsnTest,
    ];

    /// The number of behaviors (the `N` of `BrainConfig<N>`) the preset builds.
    pub const fn behaviors(self) -> usize {
        match self {
            Preset::BsnTest => 4,
            _ => 2,
        }
    }
}

/// What the host asks the core about, outside the step loop.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum QueryKind {
    /// The targets in the ellipsoid body's memory: answered by [`CoreMsg::Report`].
    Targets,
    /// The digest of the complete brain state: answered by [`CoreMsg::Digest`].
    Digest,
}

/// Why the core refused a message: the payload of [`CoreMsg::Error`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ErrorCode {
    /// The host's [`PROTOCOL_VERSION`](crate::PROTOCOL_VERSION) differs from the core's.
    VersionMismatch,
    /// Same protocol version, different [`SCHEMA`](crate::SCHEMA): someone changed a message
    /// without bumping the version.
    SchemaMismatch,
    /// Sensors or a query arrived before any [`HostMsg::Configure`].
    NotConfigured,
    /// A frame failed its COBS decoding, CRC or payload decoding.
    BadFrame,
    /// The message is valid but this core does not support it.
    Unsupported,
}

/// Why the core commanded zero velocity: the payload of [`CoreMsg::Stop`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum StopReason {
    /// No valid [`HostMsg::Sensors`] arrived within the fail-safe timeout (the `failsafe_ms`
    /// of [`CoreMsg::HelloAck`], [`FAILSAFE_TIMEOUT_MS`](crate::FAILSAFE_TIMEOUT_MS) on this
    /// project's firmware) after the last one was answered. The brain keeps its state: the
    /// next `Sensors` continues the episode.
    SensorTimeout,
    /// The core panicked; it sends nothing more (on QEMU it exits).
    Panic,
}

/// Host → core.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum HostMsg {
    /// The handshake, first thing after opening the line: the host's protocol version and
    /// schema hash.
    Hello {
        /// The host's [`PROTOCOL_VERSION`](crate::PROTOCOL_VERSION).
        protocol: u16,
        /// The host's [`SCHEMA`](crate::SCHEMA).
        schema: u64,
    },
    /// Build (or rebuild) the brain from a preset and a noise seed.
    Configure {
        /// Which brain.
        preset: Preset,
        /// The seed of the brain's noise source.
        seed: u64,
    },
    /// One robot step's sensor readings; the core answers with [`CoreMsg::Command`].
    Sensors(SensorFrame),
    /// A question outside the step loop.
    Query(QueryKind),
    /// Drop the brain; the core waits for a new [`HostMsg::Configure`].
    Reset,
}

/// Core → host: one answer per request, in order, and the unsolicited [`CoreMsg::Stop`]
/// that a host must accept at any time (see the crate docs).
///
/// `Command` makes the enum about 600 bytes; without an allocator there is nothing to box it
/// into, and the core builds one message at a time, so the size is accepted.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum CoreMsg {
    /// The answer to a matching [`HostMsg::Hello`].
    HelloAck {
        /// The core's [`PROTOCOL_VERSION`](crate::PROTOCOL_VERSION).
        protocol: u16,
        /// The core's [`SCHEMA`](crate::SCHEMA).
        schema: u64,
        /// An identifier of the firmware build.
        build_id: u32,
        /// The longest frame the core accepts, delimiter included
        /// ([`MAX_FRAME`](crate::MAX_FRAME)).
        max_frame: u16,
        /// The most detections a [`SensorFrame`] may carry.
        max_detections: u8,
        /// The core's fail-safe timeout in milliseconds: once configured and stepped, the
        /// core sends [`CoreMsg::Stop`]`(`[`StopReason::SensorTimeout`]`)` when no valid
        /// [`HostMsg::Sensors`] follows its last `Command` within this time. A host must send
        /// sensors more often than that.
        failsafe_ms: u16,
    },
    /// The brain's answer to one [`HostMsg::Sensors`].
    Command(MotorCommand, Telemetry),
    /// The answer to [`QueryKind::Targets`].
    Report(Vec<TargetReport, MAX_REPORT>),
    /// The answer to [`QueryKind::Digest`].
    Digest(u64),
    /// The core refused the last message.
    Error(ErrorCode),
    /// The core has commanded zero velocity, for the reason given. **The one unsolicited
    /// message**: the core sends it on its own, not as an answer, so a host must accept it at
    /// any time — while it waits for an answer it records the stop and goes on waiting (the
    /// answer still comes). Sent once per event: one `SensorTimeout` per silence of the host
    /// (the next valid `Sensors` re-arms it), one `Panic` before the core halts.
    Stop(StopReason),
}

/// [`CoreMsg::Command`] by reference: it serializes to the same bytes as
/// `CoreMsg::Command(command, telemetry)` (`tests/roundtrip.rs`), without moving the
/// telemetry (some 550 bytes on a Cortex-M) into a message first. A core encodes its answer
/// to every `Sensors` this way.
#[derive(Clone, Copy, Debug)]
pub struct CommandRef<'a> {
    /// What the robot does now.
    pub command: &'a MotorCommand,
    /// What the brain did.
    pub telemetry: &'a Telemetry,
}

/// `CoreMsg::Command`'s index among the variants (postcard encodes a variant by its index).
const COMMAND_VARIANT: u32 = 1;

impl Serialize for CommandRef<'_> {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeTupleVariant;
        // What `derive(Serialize)` writes for the tuple variant `Command(_, _)`.
        let mut variant =
            serializer.serialize_tuple_variant("CoreMsg", COMMAND_VARIANT, "Command", 2)?;
        variant.serialize_field(self.command)?;
        variant.serialize_field(self.telemetry)?;
        variant.end()
    }
}

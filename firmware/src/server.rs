//! The protocol server: `hil-protocol` frames in, one brain, frames out.
//!
//! Strict request/response, as the host drives it: `Hello` → `HelloAck` (or
//! `Error(VersionMismatch | SchemaMismatch)`); `Configure` and `Reset` are not answered;
//! `Sensors` → `Command`; `Query(Targets)` → `Report`; `Query(Digest)` → `Digest`; a frame
//! that fails its COBS, CRC or payload decoding → `Error(BadFrame)`; `Sensors` or a query
//! before `Configure` → `Error(NotConfigured)`.
//!
//! The one message sent unasked is the fail-safe's [`CoreMsg::Stop`]: once configured and
//! stepped, when no valid `Sensors` follows the last `Command` within
//! [`FAILSAFE_TIMEOUT_MS`], [`Server::poll`] sends `Stop(SensorTimeout)` once. The brain
//! keeps its state; the next `Sensors` continues the episode and re-arms the timeout.
//!
//! `Sensors` are idempotent by sequence number: a `Sensors` frame with the same `seq` as the
//! last one stepped is answered with the same `Command` frame again, byte for byte, without
//! stepping the brain. A host whose answer was lost or corrupted on the line simply sends the
//! frame again, and a frame duplicated on the line costs one spare answer, never a second
//! robot step (the host drops answers whose telemetry `seq` is not the one it asked for).

use brain_core::io::MAX_DETECTIONS;
use brain_core::{Brain, BrainConfig, Fixed, SensorFrame, StepOutput, TargetReport};
use heapless::Vec;
use hil_protocol::{
    CoreMsg, ErrorCode, FAILSAFE_TIMEOUT_MS, FrameDecoder, FrameError, HostMsg, MAX_FRAME,
    MAX_REPORT, PROTOCOL_VERSION, Preset, QueryKind, SCHEMA, StopReason, check_hello, encode,
    fnv1a, stop_frame,
};

/// Identifies the firmware build in the `HelloAck`: FNV-1a of the package version, low 32
/// bits.
pub const BUILD_ID: u32 = fnv1a(env!("CARGO_PKG_VERSION").as_bytes()) as u32;

const _: () = assert!(MAX_FRAME <= u16::MAX as usize);
const _: () = assert!(MAX_DETECTIONS <= u8::MAX as usize);

/// The brain slot: empty, or a brain of either size the presets build.
///
/// `repr(u8)` forces a tag byte with `Empty` = 0, so an empty [`Server`] is all zeros and
/// its `static` goes to `.bss` (no flash copy in `.data`). The variants differ by ~300
/// bytes; without an allocator there is nothing to box the larger into, and only one
/// brain exists at a time, so the size is accepted.
#[repr(u8)]
#[allow(clippy::large_enum_variant)]
enum AnyBrain {
    /// No brain: before `Configure`, after `Reset`.
    Empty,
    /// `BrainConfig<2>`: olfactory, visual, ellipsoid, rescue.
    Two(Brain<Fixed, 2>),
    /// `BrainConfig<4>`: the BSN test (feature `bsn-test`).
    #[cfg(feature = "bsn-test")]
    Four(Brain<Fixed, 4>),
}

impl AnyBrain {
    fn new(preset: Preset, seed: u64) -> Self {
        let two = |cfg: BrainConfig<2>| AnyBrain::Two(Brain::new(&cfg, seed));
        match preset {
            Preset::Olfactory => two(BrainConfig::olfactory()),
            Preset::Visual => two(BrainConfig::visual()),
            Preset::Ellipsoid => two(BrainConfig::ellipsoid()),
            Preset::Rescue => two(BrainConfig::rescue()),
            #[cfg(feature = "bsn-test")]
            Preset::BsnTest => AnyBrain::Four(Brain::new(&BrainConfig::<4>::bsn_test(), seed)),
            #[cfg(not(feature = "bsn-test"))]
            Preset::BsnTest => AnyBrain::Empty,
        }
    }

    fn step(&mut self, frame: &SensorFrame) -> Option<StepOutput> {
        match self {
            AnyBrain::Empty => None,
            AnyBrain::Two(b) => Some(b.step(frame)),
            #[cfg(feature = "bsn-test")]
            AnyBrain::Four(b) => Some(b.step(frame)),
        }
    }

    fn digest(&self) -> Option<u64> {
        match self {
            AnyBrain::Empty => None,
            AnyBrain::Two(b) => Some(b.digest()),
            #[cfg(feature = "bsn-test")]
            AnyBrain::Four(b) => Some(b.digest()),
        }
    }

    fn report(&self) -> Option<&[TargetReport]> {
        match self {
            AnyBrain::Empty => None,
            AnyBrain::Two(b) => Some(b.report()),
            #[cfg(feature = "bsn-test")]
            AnyBrain::Four(b) => Some(b.report()),
        }
    }
}

/// The fail-safe's watch over the host's sensor frames.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Watch {
    /// Disarmed: no brain, or no `Sensors` since `Configure`.
    Off,
    /// A `Sensors` was just answered; [`Server::poll`] starts the clock.
    Fed,
    /// Waiting for the next `Sensors` since this time (ms).
    Since(u32),
    /// The stop was sent; waiting for the next `Sensors`.
    Stopped,
}

/// The server state: the frame decoder, the reply buffer, the brain (if configured) and the
/// fail-safe's watch.
pub struct Server {
    decoder: FrameDecoder,
    /// Every reply but `Command`.
    tx: [u8; MAX_FRAME],
    /// The last `Command` frame, kept to answer a repeated `Sensors` frame.
    command: [u8; MAX_FRAME],
    /// Length of the frame in `command`; 0: none since `Configure`.
    command_len: usize,
    /// The `seq` of the `Sensors` frame that `command` answers.
    command_seq: u32,
    brain: AnyBrain,
    watch: Watch,
}

impl Server {
    /// No brain yet; waiting for the first frame.
    pub const fn new() -> Self {
        Server {
            decoder: FrameDecoder::new(),
            tx: [0; MAX_FRAME],
            command: [0; MAX_FRAME],
            command_len: 0,
            command_seq: 0,
            brain: AnyBrain::Empty,
            watch: Watch::Off,
        }
    }

    /// The fail-safe, called after every byte and whenever idle with the time
    /// (`board::Clock::now_ms`): starts the clock after a `Command` has gone out, and sends
    /// `Stop(SensorTimeout)` once when more than [`FAILSAFE_TIMEOUT_MS`] have passed since.
    pub fn poll(&mut self, now_ms: u32, send: impl FnOnce(&[u8])) {
        match self.watch {
            Watch::Fed => self.watch = Watch::Since(now_ms),
            // `>`: with a 1 ms tick, at least the whole timeout has passed.
            Watch::Since(t) if now_ms.wrapping_sub(t) > u32::from(FAILSAFE_TIMEOUT_MS) => {
                self.watch = Watch::Stopped;
                warn!(
                    "fail-safe: no sensors for {=u32} ms, Stop(SensorTimeout) sent",
                    now_ms.wrapping_sub(t)
                );
                // Zero velocity is commanded now; the message tells the host (and, on a real
                // coprocessor, the board would drop the motor enable here). Precomputed, to
                // keep a single instance of the encoder in flash.
                send(stop_frame(StopReason::SensorTimeout));
            }
            Watch::Off | Watch::Since(_) | Watch::Stopped => {}
        }
    }

    /// Feeds one received byte; when it completes a frame that needs an answer, hands the
    /// encoded reply frame (delimiter included) to `send`.
    pub fn on_byte(&mut self, byte: u8, send: impl FnOnce(&[u8])) {
        let Some(decoded) = self.decoder.push::<HostMsg>(byte) else {
            return;
        };
        let reply = match decoded {
            Ok(HostMsg::Sensors(frame)) => {
                self.sensors(&frame, send);
                return;
            }
            Ok(msg) => self.handle(msg),
            Err(e) => {
                let n = self.decoder.stats();
                warn!(
                    "bad frame ({=str}): {=u32} dropped so far (cobs {=u32}, crc {=u32}, \
                     oversize {=u32}, payload {=u32}), {=u32} good",
                    frame_error_name(e),
                    n.errors(),
                    n.bad_cobs,
                    n.bad_crc,
                    n.oversize,
                    n.bad_payload,
                    n.frames_ok
                );
                Some(CoreMsg::Error(ErrorCode::BadFrame))
            }
        };
        if let Some(reply) = reply {
            // Every CoreMsg fits MAX_FRAME (hil-protocol checks it), so this cannot fail;
            // if it did, sending nothing makes the host time out rather than read garbage.
            if let Ok(frame) = encode(&reply, &mut self.tx) {
                send(frame);
            }
        }
    }

    /// One robot step, or the last step's answer again if `frame` repeats its `seq`.
    fn sensors(&mut self, frame: &SensorFrame, send: impl FnOnce(&[u8])) {
        if self.command_len > 0 && frame.seq == self.command_seq {
            if let Some(again) = self.command.get(..self.command_len) {
                self.watch = Watch::Fed;
                send(again);
            }
            return;
        }
        let Some(out) = self.brain.step(frame) else {
            if let Ok(f) = encode(&CoreMsg::Error(ErrorCode::NotConfigured), &mut self.tx) {
                send(f);
            }
            return;
        };
        if self.watch == Watch::Stopped {
            info!(
                "fail-safe: sensors again, the episode goes on (robot step {=u32})",
                out.telemetry.robot_step
            );
        }
        self.watch = Watch::Fed;
        // Fits MAX_FRAME (hil-protocol checks it); on failure the host times out.
        if let Ok(f) = encode(
            &CoreMsg::Command(out.command, out.telemetry),
            &mut self.command,
        ) {
            self.command_len = f.len();
            self.command_seq = frame.seq;
            send(f);
        }
    }

    /// No brain, no kept answer, no fail-safe watch.
    fn forget_brain(&mut self) {
        self.brain = AnyBrain::Empty;
        self.command_len = 0;
        self.watch = Watch::Off;
    }

    fn hello_ack(&self) -> CoreMsg {
        CoreMsg::HelloAck {
            protocol: PROTOCOL_VERSION,
            schema: SCHEMA,
            build_id: BUILD_ID,
            max_frame: MAX_FRAME as u16,
            max_detections: MAX_DETECTIONS as u8,
            failsafe_ms: FAILSAFE_TIMEOUT_MS,
        }
    }

    fn handle(&mut self, msg: HostMsg) -> Option<CoreMsg> {
        match msg {
            HostMsg::Hello { protocol, schema } => Some(match check_hello(protocol, schema) {
                Ok(()) => {
                    info!(
                        "hello: protocol {=u16}, schema {=u64:#x}: ok",
                        protocol, schema
                    );
                    self.hello_ack()
                }
                Err(mismatch) => {
                    warn!(
                        "hello refused: host speaks protocol {=u16} (schema {=u64:#x}), core \
                         {=u16} (schema {=u64:#x})",
                        protocol, schema, PROTOCOL_VERSION, SCHEMA
                    );
                    CoreMsg::Error(mismatch.error_code())
                }
            }),

            #[cfg(not(feature = "bsn-test"))]
            HostMsg::Configure {
                preset: Preset::BsnTest,
                ..
            } => {
                warn!("configure: preset BsnTest is not built in (feature bsn-test)");
                // The 4-drive brain is not built in: refuse, and hold no brain.
                self.forget_brain();
                Some(CoreMsg::Error(ErrorCode::Unsupported))
            }
            HostMsg::Configure { preset, seed } => {
                // Drop the old brain first: never two brains in RAM at once. The watch is
                // armed by the first Sensors of the new brain.
                self.forget_brain();
                self.brain = AnyBrain::new(preset, seed);
                info!(
                    "configure: preset {=str}, seed {=u64}",
                    preset_name(preset),
                    seed
                );
                None
            }
            // Answered by `sensors`.
            HostMsg::Sensors(_) => None,
            HostMsg::Query(QueryKind::Targets) => Some(match self.brain.report() {
                Some(targets) => {
                    let mut report = Vec::<TargetReport, MAX_REPORT>::new();
                    for r in targets {
                        // MAX_REPORT >= EB_TARGETS (hil-protocol asserts it): never full.
                        let _ = report.push(*r);
                    }
                    CoreMsg::Report(report)
                }
                None => CoreMsg::Error(ErrorCode::NotConfigured),
            }),
            HostMsg::Query(QueryKind::Digest) => Some(match self.brain.digest() {
                Some(d) => CoreMsg::Digest(d),
                None => CoreMsg::Error(ErrorCode::NotConfigured),
            }),
            HostMsg::Reset => {
                info!("reset: brain dropped");
                self.forget_brain();
                None
            }
        }
    }
}

/// The preset's name, for the log.
fn preset_name(p: Preset) -> &'static str {
    match p {
        Preset::Olfactory => "Olfactory",
        Preset::Visual => "Visual",
        Preset::Ellipsoid => "Ellipsoid",
        Preset::Rescue => "Rescue",
        Preset::BsnTest => "BsnTest",
    }
}

/// Why a frame was dropped, for the log.
fn frame_error_name(e: FrameError) -> &'static str {
    match e {
        FrameError::BadCobs => "bad COBS",
        FrameError::BadCrc => "bad CRC",
        FrameError::Oversize => "oversize",
        FrameError::BadPayload => "bad payload",
    }
}

//! The protocol server: `hil-protocol` frames in, one brain, frames out.
//!
//! Strict request/response, as the host drives it: `Hello` → `HelloAck` (or
//! `Error(VersionMismatch | SchemaMismatch)`); `Configure` and `Reset` are not answered;
//! `Sensors` → `Command`; `Query(Targets)` → `Report`; `Query(Digest)` → `Digest`; a frame
//! that fails its COBS, CRC or payload decoding → `Error(BadFrame)`; `Sensors` or a query
//! before `Configure` → `Error(NotConfigured)`. The core never speaks unasked.

use brain_core::io::MAX_DETECTIONS;
use brain_core::{Brain, BrainConfig, Fixed, SensorFrame, StepOutput, TargetReport};
use heapless::Vec;
use hil_protocol::{
    CoreMsg, ErrorCode, FrameDecoder, FrameError, HostMsg, MAX_FRAME, MAX_REPORT, PROTOCOL_VERSION,
    Preset, QueryKind, SCHEMA, check_hello, encode, fnv1a,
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
        // One call of `Brain::<Fixed, 2>::new` for the four 2-drive presets.
        let cfg = match preset {
            Preset::Olfactory => BrainConfig::olfactory(),
            Preset::Visual => BrainConfig::visual(),
            Preset::Ellipsoid => BrainConfig::ellipsoid(),
            Preset::Rescue => BrainConfig::rescue(),
            #[cfg(feature = "bsn-test")]
            Preset::BsnTest => {
                return AnyBrain::Four(Brain::new(&BrainConfig::<4>::bsn_test(), seed));
            }
            #[cfg(not(feature = "bsn-test"))]
            Preset::BsnTest => return AnyBrain::Empty,
        };
        AnyBrain::Two(Brain::new(&cfg, seed))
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

/// The server state: the frame decoder, the reply buffer and the brain (if configured).
pub struct Server {
    decoder: FrameDecoder,
    tx: [u8; MAX_FRAME],
    brain: AnyBrain,
}

impl Server {
    /// No brain yet; waiting for the first frame.
    pub const fn new() -> Self {
        Server {
            decoder: FrameDecoder::new(),
            tx: [0; MAX_FRAME],
            brain: AnyBrain::Empty,
        }
    }

    /// Feeds one received byte; when it completes a frame that needs an answer, hands the
    /// encoded reply frame (delimiter included) to `send`.
    pub fn on_byte(&mut self, byte: u8, send: impl FnOnce(&[u8])) {
        // Matched by reference: no second copy of the message on this frame.
        let decoded = self.decode(byte);
        let reply = match &decoded {
            None => return,
            Some(Ok(HostMsg::Sensors(frame))) => self.sensors(frame),
            Some(Ok(HostMsg::Configure { preset, seed })) => self.configure(*preset, *seed),
            Some(Ok(msg)) => self.handle(msg),
            Some(Err(_)) => self.error(ErrorCode::BadFrame),
        };
        if let Some(len) = reply {
            send(&self.tx[..len]);
        }
    }

    // Decoding, the robot step, the configuration and the other requests each have a stack
    // frame of their own (`inline(never)`): inlined into `on_byte`, their large temporaries
    // (the decoded frame, the step's telemetry, the new brain, a `CoreMsg`) would all be on
    // the stack at once, for every message. docs/decisions/0006-firmware-size.md.

    /// The decoder's next message, if `byte` completes a frame.
    #[inline(never)]
    fn decode(&mut self, byte: u8) -> Option<Result<HostMsg, FrameError>> {
        self.decoder.push::<HostMsg>(byte)
    }

    /// Encodes `reply` into the reply buffer; the frame's length.
    ///
    /// Every CoreMsg fits MAX_FRAME (hil-protocol checks it), so this cannot fail; if it did,
    /// sending nothing makes the host time out rather than read garbage.
    #[inline(never)]
    fn encode(&mut self, reply: &CoreMsg) -> Option<usize> {
        encode(reply, &mut self.tx).ok().map(|frame| frame.len())
    }

    /// Encodes `Error(code)`. A [`CoreMsg`] is as large as its largest variant (the step's
    /// telemetry), so even an error is built out of line.
    #[inline(never)]
    fn error(&mut self, code: ErrorCode) -> Option<usize> {
        self.encode(&CoreMsg::Error(code))
    }

    /// `Sensors` → `Command`, or `Error(NotConfigured)`.
    #[inline(never)]
    fn sensors(&mut self, frame: &SensorFrame) -> Option<usize> {
        let reply = match self.brain.step(frame) {
            Some(out) => CoreMsg::Command(out.command, out.telemetry),
            None => CoreMsg::Error(ErrorCode::NotConfigured),
        };
        self.encode(&reply)
    }

    /// `Configure`: the brain is rebuilt; no answer (`Error(Unsupported)` for the 4-drive
    /// brain when it is not built in).
    #[inline(never)]
    fn configure(&mut self, preset: Preset, seed: u64) -> Option<usize> {
        // Drop the old brain first: never two brains in RAM at once.
        self.brain = AnyBrain::Empty;
        #[cfg(not(feature = "bsn-test"))]
        if preset == Preset::BsnTest {
            // The 4-drive brain is not built in: refuse, and hold no brain.
            return self.error(ErrorCode::Unsupported);
        }
        self.brain = AnyBrain::new(preset, seed);
        None
    }

    /// The other requests: `Hello`, the queries, `Reset`.
    #[inline(never)]
    fn handle(&mut self, msg: &HostMsg) -> Option<usize> {
        let reply = match *msg {
            HostMsg::Hello { protocol, schema } => Some(match check_hello(protocol, schema) {
                Ok(()) => CoreMsg::HelloAck {
                    protocol: PROTOCOL_VERSION,
                    schema: SCHEMA,
                    build_id: BUILD_ID,
                    max_frame: MAX_FRAME as u16,
                    max_detections: MAX_DETECTIONS as u8,
                },
                Err(mismatch) => CoreMsg::Error(mismatch.error_code()),
            }),
            // Answered by `on_byte` itself.
            HostMsg::Configure { .. } | HostMsg::Sensors(_) => None,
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
                self.brain = AnyBrain::Empty;
                None
            }
        };
        reply.and_then(|reply| self.encode(&reply))
    }
}

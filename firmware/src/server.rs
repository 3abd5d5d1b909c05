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
use brain_core::{Brain, BrainConfig, PreparedConfig, SensorFrame, StepOutput, TargetReport};
use heapless::Vec;
use hil_protocol::{
    CommandRef, CoreMsg, ErrorCode, FAILSAFE_TIMEOUT_MS, FrameError, HostMsg, HostMsgDecoder,
    MAX_FRAME, MAX_REPORT, MAX_SHORT_FRAME, PROTOCOL_VERSION, Preset, QueryKind, SCHEMA,
    StopReason, check_hello, encode, fnv1a, stop_frame,
};

/// Identifies the firmware build in the `HelloAck`: FNV-1a of the package version, low 32
/// bits.
pub const BUILD_ID: u32 = fnv1a(env!("CARGO_PKG_VERSION").as_bytes()) as u32;

/// The brain's arithmetic: `Fixed` (16.16, the product); `f64` or `f32` in software floating
/// point with the features `scalar-f64` / `scalar-f32` (for `cargo xtask perf`).
#[cfg(not(any(feature = "scalar-f64", feature = "scalar-f32")))]
pub type Scalar = brain_core::Fixed;
/// The brain's arithmetic (feature `scalar-f64`).
#[cfg(feature = "scalar-f64")]
pub type Scalar = f64;
/// The brain's arithmetic (feature `scalar-f32`).
#[cfg(feature = "scalar-f32")]
pub type Scalar = f32;

#[cfg(all(feature = "scalar-f64", feature = "scalar-f32"))]
compile_error!("the features scalar-f64 and scalar-f32 exclude each other");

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
    Two(Brain<Scalar, 2>),
    /// `BrainConfig<4>`: the BSN test (feature `bsn-test`).
    #[cfg(feature = "bsn-test")]
    Four(Brain<Scalar, 4>),
}

/// The 2-drive presets, their derived values computed at compile time: building a brain
/// from them takes integer operations only, so the image links no floating-point code
/// (`cargo xtask size` checks it). The olfactory, visual and ellipsoid presets are one
/// configuration, `BrainConfig::explorer()` (brain-core's `presets` test), kept once.
static EXPLORER: PreparedConfig<2> = PreparedConfig::new(BrainConfig::explorer());
static RESCUE: PreparedConfig<2> = PreparedConfig::new(BrainConfig::rescue());
#[cfg(feature = "bsn-test")]
static BSN_TEST: PreparedConfig<4> = PreparedConfig::new(BrainConfig::<4>::bsn_test());

impl AnyBrain {
    fn new(preset: Preset, seed: u64) -> Self {
        // One call of `Brain::<Fixed, 2>::from_prepared` for the four 2-drive presets.
        let prepared = match preset {
            Preset::Olfactory | Preset::Visual | Preset::Ellipsoid => &EXPLORER,
            Preset::Rescue => &RESCUE,
            #[cfg(feature = "bsn-test")]
            Preset::BsnTest => return AnyBrain::Four(Brain::from_prepared(&BSN_TEST, seed)),
            #[cfg(not(feature = "bsn-test"))]
            Preset::BsnTest => return AnyBrain::Empty,
        };
        AnyBrain::Two(Brain::from_prepared(prepared, seed))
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

/// One robot step, out of line: inlined into `Server::sensors`, the networks' loops took
/// some 700 instructions more per robot step (`cargo xtask perf fixed`), from the compiler's
/// other choices of registers alone.
#[inline(never)]
fn step<const N: usize>(
    brain: &mut Brain<Scalar, N>,
    frame: &SensorFrame,
    observer: &mut impl brain_core::Observer<Scalar>,
) -> StepOutput {
    brain.step_observed(frame, observer)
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

/// The server state: the frame decoder, the reply buffers, the brain (if configured) and
/// the fail-safe's watch.
pub struct Server {
    decoder: HostMsgDecoder,
    /// The last `Command` frame (`command_len` bytes), kept to answer a repeated `Sensors`.
    command: [u8; MAX_FRAME],
    /// Length of the frame in `command`; 0: none since `Configure`.
    command_len: usize,
    /// The `seq` of the `Sensors` frame that `command` answers.
    command_seq: u32,
    /// Every other reply (hil-protocol bounds them by `MAX_SHORT_FRAME`).
    short: [u8; MAX_SHORT_FRAME],
    brain: AnyBrain,
    watch: Watch,
    /// The SysTick timestamps of the robot step's parts (feature `cycles`).
    #[cfg(feature = "cycles")]
    cycles: crate::cycles::StepTicks,
}

/// Which buffer holds a reply, and its length.
#[derive(Clone, Copy)]
enum Reply {
    /// `command[..n]`.
    Command(usize),
    /// `short[..n]`.
    Short(usize),
}

impl Server {
    /// No brain yet; waiting for the first frame.
    pub const fn new() -> Self {
        Server {
            decoder: HostMsgDecoder::new(),
            command: [0; MAX_FRAME],
            command_len: 0,
            command_seq: 0,
            short: [0; MAX_SHORT_FRAME],
            brain: AnyBrain::Empty,
            watch: Watch::Off,
            #[cfg(feature = "cycles")]
            cycles: crate::cycles::StepTicks::new(),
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
        // Matched by reference: no second copy of the message on this frame.
        #[cfg(feature = "cycles")]
        let t0 = crate::board::ticks();
        let decoded = self.decode(byte);
        #[cfg(feature = "cycles")]
        self.cycles.decoded(t0);
        let reply = match &decoded {
            None => return,
            #[cfg(not(feature = "cycles"))]
            Some(Ok(HostMsg::Sensors(frame))) => self.sensors(frame),
            #[cfg(feature = "cycles")]
            Some(Ok(HostMsg::Sensors(frame))) => {
                let t0 = crate::board::ticks();
                let reply = self.sensors(frame);
                // Logged outside the timed parts, and only for a step that ran.
                if self.cycles.handled(t0) {
                    self.cycles.log();
                }
                reply
            }
            Some(Ok(HostMsg::Configure { preset, seed })) => self.configure(*preset, *seed),
            Some(Ok(msg)) => self.handle(msg),
            Some(Err(e)) => {
                self.log_bad_frame(*e);
                self.error(ErrorCode::BadFrame)
            }
        };
        let frame = match reply {
            Some(Reply::Command(n)) => self.command.get(..n),
            Some(Reply::Short(n)) => self.short.get(..n),
            None => None,
        };
        if let Some(frame) = frame {
            send(frame);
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

    #[inline(never)]
    fn log_bad_frame(&self, e: FrameError) {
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
    }

    /// Encodes a reply other than `Command` into the short buffer.
    ///
    /// hil-protocol checks that every such `CoreMsg` fits `MAX_SHORT_FRAME`, so this cannot
    /// fail; if it did, sending nothing makes the host time out rather than read garbage.
    #[inline(never)]
    fn encode_short(&mut self, reply: &CoreMsg) -> Option<Reply> {
        encode(reply, &mut self.short)
            .ok()
            .map(|frame| Reply::Short(frame.len()))
    }

    /// Encodes `Error(code)`. A [`CoreMsg`] is as large as its largest variant (the step's
    /// telemetry), so even an error is built out of line.
    #[inline(never)]
    fn error(&mut self, code: ErrorCode) -> Option<Reply> {
        self.encode_short(&CoreMsg::Error(code))
    }

    /// `Sensors` → `Command` (the kept one again if `frame` repeats the last `seq`), or
    /// `Error(NotConfigured)`.
    #[inline(never)]
    fn sensors(&mut self, frame: &SensorFrame) -> Option<Reply> {
        if self.command_len > 0 && frame.seq == self.command_seq {
            // A host that lost the answer, or a frame the line duplicated: no second step.
            self.watch = Watch::Fed;
            return Some(Reply::Command(self.command_len));
        }
        // Matched here rather than in a method of `AnyBrain` returning `Option<StepOutput>`:
        // that option was copied twice on its way here (549 bytes each, some 1,100
        // instructions a robot step).
        #[cfg(feature = "cycles")]
        let observer = &mut self.cycles;
        #[cfg(not(feature = "cycles"))]
        let observer = &mut ();
        let out = match &mut self.brain {
            AnyBrain::Empty => return self.error(ErrorCode::NotConfigured),
            AnyBrain::Two(b) => step(b, frame, observer),
            #[cfg(feature = "bsn-test")]
            AnyBrain::Four(b) => step(b, frame, observer),
        };
        if self.watch == Watch::Stopped {
            info!(
                "fail-safe: sensors again, the episode goes on (robot step {=u32})",
                out.telemetry.robot_step
            );
        }
        self.watch = Watch::Fed;
        // Fits MAX_FRAME (hil-protocol checks it); on failure the host times out and asks
        // again, and the step is not repeated only if it was kept.
        let reply = CommandRef {
            command: &out.command,
            telemetry: &out.telemetry,
        };
        #[cfg(feature = "cycles")]
        let t0 = crate::board::ticks();
        let len = encode(&reply, &mut self.command).ok()?.len();
        #[cfg(feature = "cycles")]
        self.cycles.encoded(t0);
        self.command_len = len;
        self.command_seq = frame.seq;
        Some(Reply::Command(len))
    }

    /// No brain, no kept answer, no fail-safe watch.
    fn forget_brain(&mut self) {
        self.brain = AnyBrain::Empty;
        self.command_len = 0;
        self.watch = Watch::Off;
    }

    /// `Configure`: the brain is rebuilt; no answer (`Error(Unsupported)` for the 4-drive
    /// brain when it is not built in).
    #[inline(never)]
    fn configure(&mut self, preset: Preset, seed: u64) -> Option<Reply> {
        // Drop the old brain first: never two brains in RAM at once. The watch is armed by
        // the first Sensors of the new brain.
        self.forget_brain();
        #[cfg(feature = "cycles")]
        self.cycles.clear();
        #[cfg(not(feature = "bsn-test"))]
        if preset == Preset::BsnTest {
            warn!("configure: preset BsnTest is not built in (feature bsn-test)");
            // The 4-drive brain is not built in: refuse, and hold no brain.
            return self.error(ErrorCode::Unsupported);
        }
        self.brain = AnyBrain::new(preset, seed);
        info!(
            "configure: preset {=str}, seed {=u64}",
            preset_name(preset),
            seed
        );
        None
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

    /// The other requests: `Hello`, the queries, `Reset`.
    #[inline(never)]
    fn handle(&mut self, msg: &HostMsg) -> Option<Reply> {
        let reply = match *msg {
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
                info!("reset: brain dropped");
                self.forget_brain();
                None
            }
        };
        reply.and_then(|reply| self.encode_short(&reply))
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

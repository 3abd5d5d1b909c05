//! Links to a brain outside this process, speaking `hil-protocol`: the firmware under QEMU
//! (`qemu[:ELF]`), a core on a TCP port (`tcp:HOST:PORT`) or a board on a serial port
//! (`serial:PATH[@BAUD]`). Every link is a [`Link`], so `run` and `batch` work with all of
//! them; [`LinkSpec`] parses the `--link` option and opens one.
//!
//! # The client side of the protocol ([`FramedLink`])
//! - Opening: a lone delimiter (flushes whatever the line held), `Hello` → `HelloAck`
//!   (protocol and schema checked), then `Configure` (preset and seed), confirmed by a
//!   `Query(Digest)` — `Configure` has no answer of its own, and a lost one would otherwise show
//!   only as `NotConfigured` at the first robot step.
//! - Every request waits for its answer for [`RetryPolicy::answer_timeout`]; then it is sent
//!   again, at most [`RetryPolicy::attempts`] times in all, and the link fails with
//!   [`LinkError::Silent`]. Sending again is safe: the core answers a repeated `Sensors` frame
//!   (same `seq`) with the same `Command` without stepping its brain, and queries change
//!   nothing.
//! - What arrives while waiting that is not the answer is dropped and counted
//!   ([`LinkStats`]): frames that fail COBS/CRC/decoding, the core's `Error(BadFrame)` for a
//!   frame the line spoiled on the way in, and answers to an earlier or repeated request
//!   (a `Command` whose telemetry `seq` is not the one asked for).
//! - The core's one unsolicited message, `CoreMsg::Stop` (its fail-safe: no sensors within
//!   the `failsafe_ms` of its `HelloAck`, or a panic), is accepted at any time: it is recorded
//!   ([`FramedLink::stops`]) and the wait goes on.

mod fault;
mod qemu;

use std::io::{Read, Write};
use std::net::TcpStream;
use std::path::PathBuf;
use std::str::FromStr;
use std::time::{Duration, Instant};

use brain_core::{MotorCommand, SensorFrame, TargetReport, Telemetry};
use hil_protocol::{
    CoreMsg, DELIMITER, DecoderStats, ErrorCode, FrameDecoder, HostMsg, MAX_FRAME,
    PROTOCOL_VERSION, Preset, QueryKind, SCHEMA, StopReason, check_hello_ack, encode,
};
use serde::Serialize;

pub use fault::{FaultConfig, FaultCounts, FaultKind, FaultyTransport};
pub use qemu::{QemuLink, QemuMachine, bsn_image, check_image, default_image, stm32f405_image};

/// What can go wrong on a link, named, each with what to do about it.
#[derive(Debug, thiserror::Error)]
pub enum LinkError {
    /// QEMU could not be started.
    #[error("cannot start {program}: {message} (install it: apt-get install qemu-system-arm)")]
    Spawn {
        /// The program.
        program: String,
        /// Why.
        message: String,
    },
    /// The firmware image is missing.
    #[error("no firmware image at {0} (build it: cargo xtask firmware)")]
    NoImage(PathBuf),
    /// The file given as the firmware image is not an ARM ELF executable.
    #[error(
        "{path} is not a firmware image: {why} (the images `cargo xtask firmware` builds are under firmware/target/)"
    )]
    NotAnImage {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        why: &'static str,
    },
    /// The core's line could not be opened.
    #[error("cannot open the link to the core at {place}: {message}")]
    Connect {
        /// The socket, address or port.
        place: String,
        /// Why, and what to do.
        message: String,
    },
    /// Reading or writing the line failed.
    #[error("link I/O: {0}")]
    Io(#[from] std::io::Error),
    /// The core refused the handshake.
    #[error("handshake: {0}")]
    Handshake(String),
    /// The core answered something else than expected.
    #[error("unexpected answer from the core: {0}")]
    Unexpected(String),
    /// No answer after every attempt.
    #[error(
        "the core at {place} did not answer {what} ({attempts} attempts, {timeout:?} each): {hint}"
    )]
    Silent {
        /// Where the core is.
        place: String,
        /// What to check (the link's [`RetryPolicy::silent_hint`]).
        hint: &'static str,
        /// The request.
        what: &'static str,
        /// Attempts made.
        attempts: u32,
        /// Wait per attempt.
        timeout: Duration,
    },
    /// A message did not fit a frame.
    #[error("cannot encode a message: {0:?}")]
    Encode(hil_protocol::EncodeError),
    /// The option `--link` is malformed.
    #[error("{0}")]
    Spec(String),
    /// The scenario's brain is not one of the firmware's presets.
    #[error(
        "the scenario changes the {0:?} preset (its [brain] overrides or model tables); the \
         firmware knows only the presets: run it in-process, without --link"
    )]
    NotAPreset(Preset),
}

/// A brain behind a link: one robot step at a time, then the target report.
pub trait Link: Send {
    /// One robot step on the remote brain.
    fn step(&mut self, frame: &SensorFrame) -> Result<(MotorCommand, Telemetry), LinkError>;
    /// The remote brain's target report.
    fn report(&mut self) -> Result<Vec<TargetReport>, LinkError>;
    /// The remote brain's state digest.
    fn digest(&mut self) -> Result<u64, LinkError>;
    /// What the link has counted so far.
    fn stats(&self) -> LinkStats;
}

/// What a link counts: requests, retries and everything it dropped while waiting.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct LinkStats {
    /// Requests made (each counted once, however often it was sent).
    pub requests: u64,
    /// Requests sent again after an answer did not come in time.
    pub retries: u64,
    /// Frames from the core that the host's decoder dropped (by kind: COBS, CRC, oversize,
    /// payload) and the good ones it delivered.
    pub decoded: DecoderCounts,
    /// `Error(BadFrame)` answers: the core dropped a frame of ours.
    pub rejected_by_core: u64,
    /// Good answers that did not answer the request waited for (duplicates, answers to a
    /// request sent again, answers to garbage), dropped.
    pub stale: u64,
    /// `Stop` messages from the core (its fail-safe; 0 while the host keeps pace).
    pub stops: u64,
}

/// [`DecoderStats`], serializable.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct DecoderCounts {
    /// Frames decoded into a message.
    pub frames_ok: u32,
    /// Dropped: bad COBS stuffing.
    pub bad_cobs: u32,
    /// Dropped: bad CRC.
    pub bad_crc: u32,
    /// Dropped: too long.
    pub oversize: u32,
    /// Dropped: not a message.
    pub bad_payload: u32,
}

impl DecoderCounts {
    /// All dropped frames.
    pub fn errors(&self) -> u32 {
        self.bad_cobs + self.bad_crc + self.oversize + self.bad_payload
    }
}

impl From<DecoderStats> for DecoderCounts {
    fn from(s: DecoderStats) -> Self {
        DecoderCounts {
            frames_ok: s.frames_ok,
            bad_cobs: s.bad_cobs,
            bad_crc: s.bad_crc,
            oversize: s.oversize,
            bad_payload: s.bad_payload,
        }
    }
}

/// How long to wait for an answer and how often to ask.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RetryPolicy {
    /// Wait for one answer.
    pub answer_timeout: Duration,
    /// Sends of one request in all (at least 1).
    pub attempts: u32,
    /// What to check when the core never answers (in [`LinkError::Silent`]).
    pub silent_hint: &'static str,
}

impl RetryPolicy {
    /// For a core on a real line (serial or TCP): a robot step takes about a millisecond on
    /// the core, a 661-byte frame 57 ms at 115200 baud.
    pub const LINE: RetryPolicy = RetryPolicy {
        answer_timeout: Duration::from_secs(1),
        attempts: 5,
        silent_hint: "is it running the flybrain firmware, on this port, at this baud rate?",
    };
    /// For the firmware under QEMU, which emulates the Cortex-M3 in software and shares the
    /// host's cores with the simulation (and other QEMUs in a batch).
    /// A QEMU whose guest is not the flybrain firmware, or not the one for its machine, runs
    /// on and answers nothing: the image is what to check.
    pub const QEMU: RetryPolicy = RetryPolicy {
        answer_timeout: Duration::from_secs(5),
        attempts: 4,
        silent_hint: "is the image the flybrain firmware built for this machine (`qemu:` the \
                      LM3S6965 image, `qemu-stm32f405:` the STM32F405 one)?",
    };
}

/// Read timeout of the transports: how often a waiting link looks at the clock.
pub const POLL: Duration = Duration::from_millis(20);

/// The host side of `hil-protocol` over any byte stream whose reads time out after about
/// [`POLL`] (a unix socket, a TCP stream, a serial port, or one of those behind a
/// [`FaultyTransport`]).
pub struct FramedLink<T> {
    io: T,
    place: String,
    policy: RetryPolicy,
    decoder: FrameDecoder,
    buf: [u8; MAX_FRAME],
    /// Bytes read but not yet decoded: `rx[rx_pos..rx_len]`.
    rx: [u8; RX_CHUNK],
    rx_pos: usize,
    rx_len: usize,
    stats: LinkStats,
    /// Every `Stop` the core sent, in order.
    stops: Vec<StopReason>,
    /// The core's fail-safe timeout, from its `HelloAck`.
    failsafe: Duration,
}

/// Bytes read from the transport at a time.
const RX_CHUNK: usize = 1024;

impl<T: Read + Write + Send> FramedLink<T> {
    /// Opens the protocol on `io`: handshake, then `Configure { preset, seed }`, confirmed.
    /// `place` names the core in errors.
    pub fn open(
        io: T,
        place: impl Into<String>,
        policy: RetryPolicy,
        preset: Preset,
        seed: u64,
    ) -> Result<Self, LinkError> {
        let mut link = FramedLink {
            io,
            place: place.into(),
            policy: RetryPolicy {
                attempts: policy.attempts.max(1),
                ..policy
            },
            decoder: FrameDecoder::new(),
            buf: [0; MAX_FRAME],
            rx: [0; RX_CHUNK],
            rx_pos: 0,
            rx_len: 0,
            stats: LinkStats::default(),
            stops: Vec::new(),
            failsafe: Duration::ZERO,
        };
        link.io.write_all(&[DELIMITER])?;
        let hello = HostMsg::Hello {
            protocol: PROTOCOL_VERSION,
            schema: SCHEMA,
        };
        let ack = link.request(&hello, "the handshake (Hello)", |m| match m {
            CoreMsg::HelloAck {
                protocol,
                schema,
                failsafe_ms,
                ..
            } => Some(Ok((*protocol, *schema, *failsafe_ms))),
            CoreMsg::Error(
                code @ (ErrorCode::VersionMismatch
                | ErrorCode::SchemaMismatch
                | ErrorCode::Unsupported),
            ) => Some(Err(*code)),
            _ => None,
        })?;
        match ack {
            Ok((protocol, schema, failsafe_ms)) => {
                check_hello_ack(protocol, schema).map_err(|m| {
                    LinkError::Handshake(format!(
                        "{m}: rebuild and flash the firmware from this source tree (cargo xtask firmware)"
                    ))
                })?;
                link.failsafe = Duration::from_millis(failsafe_ms.into());
            }
            Err(code) => {
                return Err(LinkError::Handshake(format!(
                    "the core refused our protocol {PROTOCOL_VERSION} / schema {SCHEMA:#018x} ({code:?}): rebuild and flash the firmware from this source tree (cargo xtask firmware)"
                )));
            }
        }
        link.configure(preset, seed)?;
        Ok(link)
    }

    /// `Configure`, sent until a `Query(Digest)` after it finds a brain.
    fn configure(&mut self, preset: Preset, seed: u64) -> Result<(), LinkError> {
        for _ in 0..self.policy.attempts {
            self.send(&HostMsg::Configure { preset, seed })?;
            let answer = self.request(
                &HostMsg::Query(QueryKind::Digest),
                "Configure",
                |m| match m {
                    CoreMsg::Digest(_) => Some(Ok(())),
                    CoreMsg::Error(ErrorCode::NotConfigured) => Some(Err(false)),
                    CoreMsg::Error(ErrorCode::Unsupported) => Some(Err(true)),
                    _ => None,
                },
            )?;
            match answer {
                Ok(()) => return Ok(()),
                Err(true) => {
                    return Err(LinkError::Unexpected(format!(
                        "the core does not support the {preset:?} preset (a firmware built without its feature)"
                    )));
                }
                Err(false) => self.stats.retries += 1,
            }
        }
        Err(LinkError::Silent {
            place: self.place.clone(),
            hint: self.policy.silent_hint,
            what: "Configure",
            attempts: self.policy.attempts,
            timeout: self.policy.answer_timeout,
        })
    }

    fn send(&mut self, msg: &HostMsg) -> Result<(), LinkError> {
        let frame = encode(msg, &mut self.buf).map_err(LinkError::Encode)?;
        self.io.write_all(frame)?;
        self.io.flush()?;
        Ok(())
    }

    /// Sends `msg` and waits for the message `answer` accepts (`Some`), sending again after
    /// each timeout. Everything else is counted and dropped.
    fn request<R>(
        &mut self,
        msg: &HostMsg,
        what: &'static str,
        mut answer: impl FnMut(&CoreMsg) -> Option<R>,
    ) -> Result<R, LinkError> {
        self.stats.requests += 1;
        for attempt in 0..self.policy.attempts {
            if attempt > 0 {
                self.stats.retries += 1;
            }
            self.send(msg)?;
            let deadline = Instant::now() + self.policy.answer_timeout;
            while let Some(m) = self.receive(deadline)? {
                if let Some(r) = answer(&m) {
                    return Ok(r);
                }
                match m {
                    // Recorded by `receive`; the answer is still to come.
                    CoreMsg::Stop(_) => {}
                    CoreMsg::Error(ErrorCode::BadFrame) => self.stats.rejected_by_core += 1,
                    _ => self.stats.stale += 1,
                }
            }
        }
        Err(LinkError::Silent {
            place: self.place.clone(),
            hint: self.policy.silent_hint,
            what,
            attempts: self.policy.attempts,
            timeout: self.policy.answer_timeout,
        })
    }

    /// The next good message before `deadline`, or `None`. Bytes after a complete frame stay
    /// buffered for the next call.
    fn receive(&mut self, deadline: Instant) -> Result<Option<CoreMsg>, LinkError> {
        loop {
            while self.rx_pos < self.rx_len {
                let byte = self.rx[self.rx_pos];
                self.rx_pos += 1;
                if let Some(Ok(m)) = self.decoder.push::<CoreMsg>(byte) {
                    if let CoreMsg::Stop(reason) = m {
                        self.stops.push(reason);
                        self.stats.stops += 1;
                    }
                    return Ok(Some(m));
                }
            }
            if Instant::now() >= deadline {
                return Ok(None);
            }
            match self.io.read(&mut self.rx) {
                Ok(0) => {
                    let why = if self.stops.last() == Some(&StopReason::Panic) {
                        "the firmware panicked (Stop(Panic)) and closed the line"
                    } else {
                        "closed the line"
                    };
                    return Err(LinkError::Unexpected(format!("{}: {why}", self.place)));
                }
                Ok(n) => {
                    self.rx_pos = 0;
                    self.rx_len = n;
                }
                Err(e) if nothing_yet(&e) => {}
                Err(e) => return Err(e.into()),
            }
        }
    }

    /// Listens without sending: the next message the core sends within `timeout`, `Stop`
    /// included (and recorded), or `None`.
    pub fn wait_for(&mut self, timeout: Duration) -> Result<Option<CoreMsg>, LinkError> {
        self.receive(Instant::now() + timeout)
    }

    /// Every `Stop` the core has sent so far, in order.
    pub fn stops(&self) -> &[StopReason] {
        &self.stops
    }

    /// The core's fail-safe timeout, as its `HelloAck` gave it.
    pub fn failsafe_timeout(&self) -> Duration {
        self.failsafe
    }

    /// The transport (for tests that look at what it counted).
    pub fn transport(&self) -> &T {
        &self.io
    }
}

impl<T: Read + Write + Send> Link for FramedLink<T> {
    fn step(&mut self, frame: &SensorFrame) -> Result<(MotorCommand, Telemetry), LinkError> {
        let seq = frame.seq;
        self.request(
            &HostMsg::Sensors(frame.clone()),
            "a robot step (Sensors)",
            |m| match m {
                CoreMsg::Command(c, t) if t.seq == seq => Some(Ok((*c, t.clone()))),
                CoreMsg::Error(ErrorCode::NotConfigured) => Some(Err(())),
                _ => None,
            },
        )?
        .map_err(|()| {
            LinkError::Unexpected(
                "the core lost its brain mid-episode (NotConfigured): did it reset?".into(),
            )
        })
    }

    fn report(&mut self) -> Result<Vec<TargetReport>, LinkError> {
        self.request(
            &HostMsg::Query(QueryKind::Targets),
            "the target report",
            |m| match m {
                CoreMsg::Report(r) => Some(r.to_vec()),
                _ => None,
            },
        )
    }

    fn digest(&mut self) -> Result<u64, LinkError> {
        self.request(
            &HostMsg::Query(QueryKind::Digest),
            "the digest",
            |m| match m {
                CoreMsg::Digest(d) => Some(*d),
                _ => None,
            },
        )
    }

    fn stats(&self) -> LinkStats {
        LinkStats {
            decoded: self.decoder.stats().into(),
            ..self.stats
        }
    }
}

/// Serial ports' default speed, the firmware's UART setting.
pub const DEFAULT_BAUD: u32 = 115_200;

/// Where the brain runs: the `--link` option.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum LinkSpec {
    /// In this process (no link).
    InProcess,
    /// The firmware image under QEMU (`lm3s6965evb`), started and stopped by the link.
    Qemu(PathBuf),
    /// The STM32F405 image (Cortex-M4F) under QEMU's `netduinoplus2`
    /// (`qemu-stm32f405[:ELF]`), started and stopped by the link.
    QemuStm32f405(PathBuf),
    /// A core on a TCP port (`HOST:PORT`): QEMU started by hand with
    /// `-serial tcp::PORT,server=on,nodelay=on`, or a board behind a serial-to-TCP bridge.
    Tcp(String),
    /// A board on a serial port.
    Serial {
        /// The device (`/dev/ttyACM0`, `COM3`).
        path: String,
        /// Baud rate (8N1).
        baud: u32,
    },
}

impl FromStr for LinkSpec {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || {
            format!(
                "a link is inproc, qemu, qemu:ELF, qemu-stm32f405, qemu-stm32f405:ELF, tcp:HOST:PORT or serial:PATH[@BAUD], not {s:?}"
            )
        };
        if s == "inproc" {
            return Ok(LinkSpec::InProcess);
        }
        if s == "qemu" {
            return Ok(LinkSpec::Qemu(default_image()));
        }
        if let Some(p) = s.strip_prefix("qemu:") {
            return if p.is_empty() {
                Err(bad())
            } else {
                Ok(LinkSpec::Qemu(PathBuf::from(p)))
            };
        }
        if s == "qemu-stm32f405" {
            return Ok(LinkSpec::QemuStm32f405(stm32f405_image()));
        }
        if let Some(p) = s.strip_prefix("qemu-stm32f405:") {
            return if p.is_empty() {
                Err(bad())
            } else {
                Ok(LinkSpec::QemuStm32f405(PathBuf::from(p)))
            };
        }
        if let Some(a) = s.strip_prefix("tcp:") {
            return match a.rsplit_once(':') {
                Some((host, port)) if !host.is_empty() && port.parse::<u16>().is_ok() => {
                    Ok(LinkSpec::Tcp(a.to_string()))
                }
                _ => Err(format!("tcp:HOST:PORT, e.g. tcp:127.0.0.1:4444, not {s:?}")),
            };
        }
        if let Some(p) = s.strip_prefix("serial:") {
            let (path, baud) = match p.rsplit_once('@') {
                Some((path, baud)) => (
                    path,
                    baud.parse::<u32>()
                        .ok()
                        .filter(|&b| b > 0)
                        .ok_or_else(|| format!("{baud:?} is not a baud rate (in {s:?})"))?,
                ),
                None => (p, DEFAULT_BAUD),
            };
            if path.is_empty() {
                return Err(bad());
            }
            return Ok(LinkSpec::Serial {
                path: path.to_string(),
                baud,
            });
        }
        Err(bad())
    }
}

impl LinkSpec {
    /// Whether several episodes may run at once, each on its own link: true for QEMU (one
    /// emulator per episode), false for a single device or port.
    pub fn parallel(&self) -> bool {
        matches!(
            self,
            LinkSpec::InProcess | LinkSpec::Qemu(_) | LinkSpec::QemuStm32f405(_)
        )
    }

    /// Opens the link and configures `preset` with `seed`; `None` for in-process.
    pub fn open(&self, preset: Preset, seed: u64) -> Result<Option<Box<dyn Link>>, LinkError> {
        self.open_logged(preset, seed, None)
    }

    /// The machine and the firmware image a QEMU link runs for `preset` (see [`image_for`]);
    /// `None` for the other links.
    pub fn qemu(&self, preset: Preset) -> Option<(QemuMachine, PathBuf)> {
        match self {
            LinkSpec::Qemu(image) => Some((QemuMachine::Lm3s6965evb, image_for(image, preset))),
            // One image: the 2-drive brain (a BsnTest `Configure` is answered `Unsupported`).
            LinkSpec::QemuStm32f405(image) => Some((QemuMachine::Netduinoplus2, image.clone())),
            _ => None,
        }
    }

    /// [`open`](Self::open); for `qemu`, the firmware's raw defmt log (QEMU's stdout) goes
    /// to `firmware_log` (see [`crate::firmware_log`]). A core on a line logs on its own
    /// channel (RTT on a probe), not here.
    pub fn open_logged(
        &self,
        preset: Preset,
        seed: u64,
        firmware_log: Option<&std::path::Path>,
    ) -> Result<Option<Box<dyn Link>>, LinkError> {
        if let Some((machine, image)) = self.qemu(preset) {
            return Ok(Some(Box::new(QemuLink::start_on(
                machine,
                &image,
                preset,
                seed,
                firmware_log,
            )?)));
        }
        Ok(match self {
            LinkSpec::InProcess | LinkSpec::Qemu(_) | LinkSpec::QemuStm32f405(_) => None,
            LinkSpec::Tcp(addr) => Some(Box::new(open_tcp(addr, preset, seed)?)),
            LinkSpec::Serial { path, baud } => {
                Some(Box::new(open_serial(path, *baud, preset, seed)?))
            }
        })
    }
}

/// The image a `qemu` link runs for `preset`: `image`, except that the default image (no
/// 4-drive brain) gives way to [`bsn_image`] for the BSN test.
pub fn image_for(image: &std::path::Path, preset: Preset) -> PathBuf {
    if preset == Preset::BsnTest && image == default_image() {
        bsn_image()
    } else {
        image.to_path_buf()
    }
}

/// A core on a TCP port.
pub fn open_tcp(addr: &str, preset: Preset, seed: u64) -> Result<FramedLink<TcpStream>, LinkError> {
    let connect = |message: String| LinkError::Connect {
        place: format!("tcp:{addr}"),
        message,
    };
    let stream = TcpStream::connect(addr).map_err(|e| {
        connect(match e.kind() {
            std::io::ErrorKind::ConnectionRefused => format!(
                "{e}: nothing listens there (start QEMU with -serial tcp::PORT,server=on,nodelay=on, or the bridge)"
            ),
            _ => e.to_string(),
        })
    })?;
    stream.set_nodelay(true)?;
    stream.set_read_timeout(Some(POLL))?;
    FramedLink::open(
        stream,
        format!("tcp:{addr}"),
        RetryPolicy::LINE,
        preset,
        seed,
    )
}

/// Whether a read error only means that no byte has come yet (a read timeout, a
/// non-blocking socket, a signal): read again.
pub(crate) fn nothing_yet(e: &std::io::Error) -> bool {
    matches!(
        e.kind(),
        std::io::ErrorKind::WouldBlock
            | std::io::ErrorKind::TimedOut
            | std::io::ErrorKind::Interrupted
    )
}

/// Opens a serial port, 8N1 at `baud`, reads timing out after [`POLL`]; the error names
/// the problem and what to check (`device`: what should be on the port, e.g. "the board").
pub fn open_serial_port(
    path: &str,
    baud: u32,
    device: &str,
) -> Result<Box<dyn serialport::SerialPort>, String> {
    serialport::new(path, baud)
        .timeout(POLL)
        .open()
        .map_err(|e| match e.kind() {
            serialport::ErrorKind::NoDevice
            | serialport::ErrorKind::Io(std::io::ErrorKind::NotFound) => {
                format!("{e}: no such port (is {device} plugged in? see ls /dev/tty*)")
            }
            serialport::ErrorKind::Io(std::io::ErrorKind::PermissionDenied) => {
                format!("{e}: permission denied (add yourself to the dialout group)")
            }
            serialport::ErrorKind::Io(std::io::ErrorKind::ResourceBusy) => {
                format!("{e}: the port is busy (another program has it open)")
            }
            _ => format!("{e} (is {path} the serial port of {device}? see ls /dev/tty*)"),
        })
}

/// A board on a serial port, 8N1.
pub fn open_serial(
    path: &str,
    baud: u32,
    preset: Preset,
    seed: u64,
) -> Result<FramedLink<Box<dyn serialport::SerialPort>>, LinkError> {
    let port = open_serial_port(path, baud, "the board").map_err(|message| LinkError::Connect {
        place: format!("serial:{path}"),
        message,
    })?;
    FramedLink::open(
        port,
        format!("serial:{path}@{baud}"),
        RetryPolicy::LINE,
        preset,
        seed,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn link_specs_parse_and_bad_ones_say_what_a_link_is() {
        assert_eq!("inproc".parse(), Ok(LinkSpec::InProcess));
        assert_eq!("qemu".parse(), Ok(LinkSpec::Qemu(default_image())));
        assert_eq!(
            "qemu:/tmp/fw.elf".parse(),
            Ok(LinkSpec::Qemu("/tmp/fw.elf".into()))
        );
        assert_eq!(
            "qemu-stm32f405".parse(),
            Ok(LinkSpec::QemuStm32f405(stm32f405_image()))
        );
        assert_eq!(
            "qemu-stm32f405:/tmp/f4.elf".parse(),
            Ok(LinkSpec::QemuStm32f405("/tmp/f4.elf".into()))
        );
        assert_eq!(
            "tcp:127.0.0.1:4444".parse(),
            Ok(LinkSpec::Tcp("127.0.0.1:4444".into()))
        );
        assert_eq!(
            "serial:/dev/ttyACM0".parse(),
            Ok(LinkSpec::Serial {
                path: "/dev/ttyACM0".into(),
                baud: DEFAULT_BAUD
            })
        );
        assert_eq!(
            "serial:/dev/ttyUSB1@921600".parse(),
            Ok(LinkSpec::Serial {
                path: "/dev/ttyUSB1".into(),
                baud: 921_600
            })
        );
        for bad in [
            "",
            "qemu:",
            "qemu-stm32f405:",
            "qemu-stm32f4",
            "tcp:4444",
            "tcp:host:port",
            "serial:",
            "serial:/dev/x@fast",
            "uart",
        ] {
            let e = bad.parse::<LinkSpec>().expect_err(bad);
            assert!(e.contains(&format!("{bad:?}")), "{bad}: {e}");
        }
        assert!(LinkSpec::Qemu(default_image()).parallel());
        assert!(LinkSpec::QemuStm32f405(stm32f405_image()).parallel());
        assert!(!LinkSpec::Tcp("h:1".into()).parallel());
    }
}

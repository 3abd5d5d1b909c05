//! Links to a brain outside this process: the firmware under QEMU, over its UART (a unix
//! socket), speaking `hil-protocol`.
//!
//! QEMU is started as
//! `qemu-system-arm -cpu cortex-m3 -machine lm3s6965evb -nographic -monitor none
//! -semihosting-config enable=on,target=native -chardev socket,id=u0,path=SOCK,server=on,wait=on
//! -serial chardev:u0 -kernel ELF`: a unix socket per link, so that parallel runs never clash on
//! a port. The host speaks first (a lone delimiter, then `Hello`), checks the `HelloAck`'s
//! protocol and schema, and configures the brain with a preset and a seed.
//!
//! The core's one unsolicited message, `CoreMsg::Stop`, is accepted at any time: while
//! waiting for an answer the link counts it ([`QemuLink::stops`]) and goes on waiting.

use std::io::{Read, Write};
use std::os::unix::net::UnixStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use brain_core::{MotorCommand, SensorFrame, TargetReport, Telemetry};
use hil_protocol::{
    CoreMsg, DELIMITER, FrameDecoder, HostMsg, MAX_FRAME, PROTOCOL_VERSION, Preset, QueryKind,
    SCHEMA, StopReason, check_hello_ack, encode,
};

/// What can go wrong on a link, named.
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
    /// The UART socket could not be reached.
    #[error("cannot reach the firmware's UART at {path}: {message}")]
    Connect {
        /// The socket.
        path: PathBuf,
        /// Why.
        message: String,
    },
    /// Reading or writing the UART failed.
    #[error("UART: {0}")]
    Io(#[from] std::io::Error),
    /// The core refused the handshake.
    #[error("handshake: {0}")]
    Handshake(String),
    /// The core answered something else than expected.
    #[error("unexpected answer from the core: {0}")]
    Unexpected(String),
    /// No answer in time.
    #[error("no answer from the core within {0:?}")]
    Timeout(Duration),
    /// A message did not fit a frame.
    #[error("cannot encode a message: {0:?}")]
    Encode(hil_protocol::EncodeError),
}

/// The firmware image that `cargo xtask firmware` builds.
pub fn default_image() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../firmware/target/thumbv7m-none-eabi/release/flybrain-firmware")
}

/// How long one answer may take (QEMU emulates the Cortex-M3 in software).
const ANSWER_TIMEOUT: Duration = Duration::from_secs(20);

/// The longest single blocking read of the UART.
const READ_SLICE: Duration = Duration::from_millis(200);

/// The firmware under QEMU, with the brain configured.
pub struct QemuLink {
    child: Child,
    stream: UnixStream,
    decoder: FrameDecoder,
    socket: PathBuf,
    buf: [u8; MAX_FRAME],
    /// Bytes read from the UART; those from `rx_at` on are not decoded yet.
    rx: Vec<u8>,
    rx_at: usize,
    /// Every `Stop` the core sent, in order.
    stops: Vec<StopReason>,
    /// The core's fail-safe timeout, from its `HelloAck`.
    failsafe: Duration,
}

impl QemuLink {
    /// Starts QEMU with `image`, performs the handshake and configures `preset` with `seed`.
    pub fn start(image: &Path, preset: Preset, seed: u64) -> Result<QemuLink, LinkError> {
        Self::start_logged(image, preset, seed, None)
    }

    /// [`start`](Self::start), and with `firmware_log` QEMU's stdout — the firmware's defmt
    /// log over semihosting — goes to that file (created), for
    /// [`firmware_log::decode_files`](crate::firmware_log::decode_files) with `image`.
    /// Without it, stdout goes nowhere.
    pub fn start_logged(
        image: &Path,
        preset: Preset,
        seed: u64,
        firmware_log: Option<&Path>,
    ) -> Result<QemuLink, LinkError> {
        let stdout = match firmware_log {
            Some(path) => Stdio::from(std::fs::File::create(path)?),
            None => Stdio::null(),
        };
        if !image.is_file() {
            return Err(LinkError::NoImage(image.to_path_buf()));
        }
        static NEXT: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
        let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let socket =
            std::env::temp_dir().join(format!("flybrain-uart-{}-{n}.sock", std::process::id()));
        let _ = std::fs::remove_file(&socket);
        let program = "qemu-system-arm";
        let child = Command::new(program)
            .args([
                "-cpu",
                "cortex-m3",
                "-machine",
                "lm3s6965evb",
                "-nographic",
                "-monitor",
                "none",
                "-semihosting-config",
                "enable=on,target=native",
                "-chardev",
            ])
            .arg(format!(
                "socket,id=u0,path={},server=on,wait=on",
                socket.display()
            ))
            .args(["-serial", "chardev:u0", "-kernel"])
            .arg(image)
            .stdin(Stdio::null())
            .stdout(stdout)
            .stderr(Stdio::null())
            .spawn()
            .map_err(|e| LinkError::Spawn {
                program: program.into(),
                message: e.to_string(),
            })?;
        let start = Instant::now();
        let stream = loop {
            match UnixStream::connect(&socket) {
                Ok(s) => break s,
                Err(e) if start.elapsed() > Duration::from_secs(10) => {
                    let mut child = child;
                    let _ = child.kill();
                    return Err(LinkError::Connect {
                        path: socket,
                        message: e.to_string(),
                    });
                }
                Err(_) => std::thread::sleep(Duration::from_millis(20)),
            }
        };
        let mut link = QemuLink {
            child,
            stream,
            decoder: FrameDecoder::new(),
            socket,
            buf: [0; MAX_FRAME],
            rx: Vec::new(),
            rx_at: 0,
            stops: Vec::new(),
            failsafe: Duration::ZERO,
        };
        link.stream.write_all(&[DELIMITER])?;
        match link.request(&HostMsg::Hello {
            protocol: PROTOCOL_VERSION,
            schema: SCHEMA,
        })? {
            CoreMsg::HelloAck {
                protocol,
                schema,
                failsafe_ms,
                ..
            } => {
                check_hello_ack(protocol, schema)
                    .map_err(|m| LinkError::Handshake(m.to_string()))?;
                link.failsafe = Duration::from_millis(failsafe_ms.into());
            }
            other => return Err(LinkError::Handshake(format!("{other:?}"))),
        }
        link.send(&HostMsg::Configure { preset, seed })?;
        Ok(link)
    }

    fn send(&mut self, msg: &HostMsg) -> Result<(), LinkError> {
        let frame = encode(msg, &mut self.buf).map_err(LinkError::Encode)?;
        self.stream.write_all(frame)?;
        Ok(())
    }

    /// The next answer: any message but a `Stop`, which is counted and waited past.
    fn receive(&mut self) -> Result<CoreMsg, LinkError> {
        let deadline = Instant::now() + ANSWER_TIMEOUT;
        loop {
            match self.next_message(deadline)? {
                Some(CoreMsg::Stop(_)) => {} // counted by `next_message`; the answer follows
                Some(msg) => return Ok(msg),
                None => return Err(LinkError::Timeout(ANSWER_TIMEOUT)),
            }
        }
    }

    /// Listens without sending: the next message the core sends within `timeout`, `Stop`
    /// included (and counted), or `None`.
    pub fn wait_for(&mut self, timeout: Duration) -> Result<Option<CoreMsg>, LinkError> {
        self.next_message(Instant::now() + timeout)
    }

    /// Every `CoreMsg::Stop` the core has sent so far, in order.
    pub fn stops(&self) -> &[StopReason] {
        &self.stops
    }

    /// The core's fail-safe timeout, as its `HelloAck` gave it.
    pub fn failsafe_timeout(&self) -> Duration {
        self.failsafe
    }

    /// The next message before `deadline`, or `None`. Counts stops. Bytes read past the end
    /// of a frame wait in `rx` for the next call.
    fn next_message(&mut self, deadline: Instant) -> Result<Option<CoreMsg>, LinkError> {
        loop {
            while let Some(&b) = self.rx.get(self.rx_at) {
                self.rx_at += 1;
                if let Some(r) = self.decoder.push::<CoreMsg>(b) {
                    let msg = r.map_err(|e| LinkError::Unexpected(format!("{e:?}")))?;
                    if let CoreMsg::Stop(reason) = msg {
                        self.stops.push(reason);
                    }
                    return Ok(Some(msg));
                }
            }
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return Ok(None);
            }
            self.stream.set_read_timeout(Some(left.min(READ_SLICE)))?;
            self.rx.resize(256, 0);
            self.rx_at = 0;
            match self.stream.read(&mut self.rx) {
                Ok(0) => {
                    self.rx.clear();
                    let why = if self.stops.last() == Some(&StopReason::Panic) {
                        "the firmware panicked (Stop(Panic)) and closed the UART"
                    } else {
                        "the firmware closed the UART"
                    };
                    return Err(LinkError::Unexpected(why.into()));
                }
                Ok(n) => self.rx.truncate(n),
                Err(e)
                    if matches!(
                        e.kind(),
                        std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                    ) =>
                {
                    self.rx.clear();
                }
                Err(e) => {
                    self.rx.clear();
                    return Err(e.into());
                }
            }
        }
    }

    fn request(&mut self, msg: &HostMsg) -> Result<CoreMsg, LinkError> {
        self.send(msg)?;
        self.receive()
    }

    /// One robot step on the firmware's brain.
    pub fn step(&mut self, frame: &SensorFrame) -> Result<(MotorCommand, Telemetry), LinkError> {
        match self.request(&HostMsg::Sensors(frame.clone()))? {
            CoreMsg::Command(c, t) => Ok((c, t)),
            other => Err(LinkError::Unexpected(format!("{other:?}"))),
        }
    }

    /// The firmware brain's target report.
    pub fn report(&mut self) -> Result<Vec<TargetReport>, LinkError> {
        match self.request(&HostMsg::Query(QueryKind::Targets))? {
            CoreMsg::Report(r) => Ok(r.to_vec()),
            other => Err(LinkError::Unexpected(format!("{other:?}"))),
        }
    }
}

impl Drop for QemuLink {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
        let _ = std::fs::remove_file(&self.socket);
    }
}

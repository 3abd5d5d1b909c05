//! host-sim as an ARCOS server: the internal P3-AT world served over the Pioneer's own
//! protocol on a TCP port, as MobileSim and AMRISim serve theirs, so that any ARIA program
//! (or `host-sim run --robot arcos:tcp:…`) can connect and drive it.
//!
//! `host-sim serve SCENARIO.toml --arcos 127.0.0.1:8101 [--time-scale X] [--seed N]`.
//!
//! # A session
//! - One client at a time, each with a fresh robot (a new [`World`] of the scenario, at home,
//!   odometry at 0, motors disabled, sonar on). A client that connects while another is served
//!   waits up to [`WAIT_FOR_TURN`] (one that came as the last was closing is served next),
//!   then is closed unanswered (logged).
//! - Handshake: SYNC0 and SYNC1 are echoed, SYNC2 is answered with the robot's name
//!   ([`ROBOT_NAME`]), class `Pioneer` and subclass `p3at`. A SYNC out of sequence is answered
//!   with its own number and the handshake follows the client (AMRISim's default).
//! - OPEN starts the status packets (SIP): one every [`SIP_CYCLE_S`] of simulated time, that
//!   is every 100 ms of wall-clock time divided by the time scale. CLOSE (or the client going
//!   away) ends the session.
//! - Time: the world's physics tick (10 ms) advances with the (scaled) wall clock; a command
//!   takes effect at the tick after it arrives. If the server falls behind (the host is
//!   busy), it catches up tick by tick and sends one SIP for the cycles it missed (counted in
//!   [`SessionReport::sips_skipped`]).
//!
//! # Commands (see [`World::step_drive`] for the motion model)
//! | command | effect |
//! |---|---|
//! | PULSE | nothing (resets the watchdog, like every command) |
//! | ENABLE 1 / 0 | motors on / off; either stops the robot at once. While off, motion commands are ignored (logged once) |
//! | VEL mm/s, RVEL and ROTATE deg/s, VEL2 | velocity mode, clamped to 600 mm/s and 43 deg/s, reached at the set accelerations |
//! | MOVE mm, HEAD deg, DHEAD deg | position mode: drive that far at the SETV speed, turn to that heading of the odometry frame (DHEAD: relative to the current odometry heading) at the SETRV speed |
//! | SETV, SETRV | speeds of the position modes, at most 600 mm/s, 43 deg/s |
//! | SETA, SETRA | acceleration (positive) or deceleration (negative), at most 300 / 600 mm/s², 100 deg/s² |
//! | STOP | both channels to velocity 0, decelerating |
//! | ESTOP | stands at once (within one tick) |
//! | SETO | odometry to 0, 0, 0 (a HEAD target keeps its place in the world) |
//! | SONAR 1 / 0 | sonar readings in the SIP on / off |
//! | CONFIG | a CONFIG packet with the P3-AT's values ([`p3at_config`]) |
//! | CLOSE | ends the session |
//!
//! The watchdog: no command for [`WATCHDOG_S`] (simulated) stops the robot (decelerating),
//! as the robot's controller does; the next command is obeyed again.
//!
//! # The SIP
//! Odometry pose (the world's, with its error model) in P3-AT encoder ticks
//! ([`arcos::units::P3AT`]: 0.465 mm) and angle units, wheel velocities, battery (volts and
//! state of charge, see [`battery_volts`]), the motor stall bits while the robot pushes against
//! something, the motors and sonar flags, the heading setpoint, all 16 sonar ranges from the
//! world's ray-cast, and the optional fields through the state of charge (rotational
//! velocity included).
//!
//! # Bad input
//! Garbage between frames, bad checksums, byte counts out of range, unknown commands, bad
//! arguments and commands out of place are counted ([`SessionReport`]) and logged to stderr
//! (the first [`LOGGED_FAULTS`] of a session, then counted only); the session goes on.

use std::collections::VecDeque;
use std::io::{self, Read, Write};
use std::net::{Shutdown, SocketAddr, TcpListener, TcpStream, ToSocketAddrs};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::time::{Duration, Instant};

use arcos::units::{self, P3AT};
use arcos::{
    Command, Config, Decoder, DecoderStats, MAX_DATA_LEN, MAX_FRAME_LEN, Packet, ParseError, Phase,
    Sip, SipIo, SonarReading, SonarReadings, SyncReply, cmd, flags, stall,
};

use crate::scenario::Scenario;
use crate::world::{ACCEL, DECEL, Drive, MAX_ROT_SPEED, MAX_SPEED, ROT_ACCEL, Rot, Trans, World};

/// The SIP cycle, simulated seconds (a Pioneer 3's 100 ms).
pub const SIP_CYCLE_S: f64 = 0.1;
/// The watchdog: no command for this long (simulated seconds) stops the robot.
pub const WATCHDOG_S: f64 = 2.0;
/// The robot's name in the SYNC2 reply and the CONFIG packet.
pub const ROBOT_NAME: &str = "host-sim";
/// Battery voltage of an empty battery (level 0), V.
pub const BATTERY_EMPTY_V: f64 = 11.0;
/// Battery voltage of a full battery (level 1), V.
pub const BATTERY_FULL_V: f64 = 13.0;
/// A handshake not finished after this long (wall clock) ends the session.
pub const HANDSHAKE_TIMEOUT: Duration = Duration::from_secs(10);
/// A client that sends nothing for this long (wall clock) is dropped.
pub const CLIENT_TIMEOUT: Duration = Duration::from_secs(60);
/// A client that connects while another is served waits this long (wall clock) for its
/// turn, then is closed: one that came as the last one was closing is served next.
pub const WAIT_FOR_TURN: Duration = Duration::from_secs(1);
/// Clients that may wait for their turn at once; more are closed at once.
pub const MAX_WAITING: usize = 4;
/// Faults logged per session; later ones are only counted.
pub const LOGGED_FAULTS: u32 = 20;
/// How long a session whose write failed still reads what the client sent before it hung up.
pub const LAST_WORDS: Duration = Duration::from_millis(100);
/// Commands ARCOS knows that the server accepts and ignores (sonar polling order, sounds,
/// bump-stall: there are no bumpers).
const IGNORED: [u8; 3] = [cmd::POLLING, cmd::SAY, cmd::BUMPSTALL];

/// The battery voltage of a battery level (fraction): linear from [`BATTERY_EMPTY_V`] to
/// [`BATTERY_FULL_V`].
pub fn battery_volts(level: f64) -> f64 {
    BATTERY_EMPTY_V + level.clamp(0.0, 1.0) * (BATTERY_FULL_V - BATTERY_EMPTY_V)
}

/// The battery level (fraction) of a voltage, the inverse of [`battery_volts`], clamped.
pub fn battery_level(volts: f64) -> f64 {
    ((volts - BATTERY_EMPTY_V) / (BATTERY_FULL_V - BATTERY_EMPTY_V)).clamp(0.0, 1.0)
}

/// How the server runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ServerOptions {
    /// Simulated seconds per wall-clock second (1: real time).
    pub time_scale: f64,
    /// Seed of every session's world (odometry error, sensor noise).
    pub seed: u64,
    /// Stop after this many sessions (None: serve until stopped).
    pub max_sessions: Option<usize>,
}

/// How a session ended.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub enum SessionEnd {
    /// The client sent CLOSE.
    #[default]
    Close,
    /// The client closed the connection.
    Disconnected,
    /// The handshake did not finish in [`HANDSHAKE_TIMEOUT`].
    HandshakeTimeout,
    /// The client sent nothing for [`CLIENT_TIMEOUT`].
    Silent,
    /// The connection failed.
    Io(String),
    /// The server was stopped.
    Stopped,
}

impl std::fmt::Display for SessionEnd {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SessionEnd::Close => write!(f, "the client sent CLOSE"),
            SessionEnd::Disconnected => write!(f, "the client closed the connection"),
            SessionEnd::HandshakeTimeout => write!(f, "no handshake in time"),
            SessionEnd::Silent => write!(f, "the client was silent"),
            SessionEnd::Io(e) => write!(f, "connection failed: {e}"),
            SessionEnd::Stopped => write!(f, "the server was stopped"),
        }
    }
}

/// What one session saw and did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SessionReport {
    /// The client's address.
    pub peer: String,
    /// The handshake finished.
    pub handshake: bool,
    /// OPEN was received.
    pub opened: bool,
    /// How it ended.
    pub end: SessionEnd,
    /// SIPs sent.
    pub sips: u64,
    /// SIP cycles missed while catching up.
    pub sips_skipped: u64,
    /// Commands obeyed (typed and well formed).
    pub commands: u64,
    /// Commands ARCOS has that are accepted and ignored.
    pub ignored_commands: u64,
    /// Command numbers the server does not know.
    pub unknown_commands: u64,
    /// Known commands with a missing, wrong or out-of-range argument.
    pub bad_arguments: u64,
    /// Packets that are not a SYNC during the handshake.
    pub unexpected_in_handshake: u64,
    /// Motion commands ignored while the motors were disabled.
    pub ignored_while_disabled: u64,
    /// Rejected clients (another was being served).
    pub refused_clients: u64,
    /// The decoder's counts: packets, bad checksums, byte counts out of range, garbage bytes.
    pub decoder: DecoderStats,
    /// Watchdog stops.
    pub watchdog_stops: u64,
    /// SIPs with the stall bits set.
    pub stall_sips: u64,
    /// Simulated time of the session, s.
    pub sim_seconds: f64,
}

impl SessionReport {
    /// Every piece of bad input counted: frames the decoder dropped, garbage bytes, unknown
    /// commands, bad arguments, packets out of place.
    pub fn bad_input(&self) -> u64 {
        u64::from(self.decoder.errors())
            + u64::from(self.decoder.garbage_bytes)
            + self.unknown_commands
            + self.bad_arguments
            + self.unexpected_in_handshake
    }
}

/// The CONFIG packet of the P3-AT: its limits (those of [`crate::world`]), the current
/// motion settings of `drive`, 16 sonars, a 2 s watchdog, a 100 ms SIP cycle; no gripper,
/// bumpers or gyro; no baud-rate switching (TCP).
pub fn p3at_config(drive: &Drive) -> Config<'static> {
    let deg = |rad: f64| rad.to_degrees().round() as u16;
    let mm = |v: f64| v.round() as u16;
    Config {
        robot_type: arcos::PIONEER_CLASS,
        subtype: arcos::P3AT_SUBCLASS,
        serial_number: ROBOT_NAME,
        rot_vel_top: deg(MAX_ROT_SPEED),
        trans_vel_top: mm(MAX_SPEED),
        rot_accel_top: deg(ROT_ACCEL),
        // One number for acceleration and deceleration: the larger, the deceleration.
        trans_accel_top: mm(DECEL),
        pwm_max: 1000,
        name: ROBOT_NAME,
        sip_cycle_ms: (SIP_CYCLE_S * 1000.0) as u8,
        front_sonar: 1,
        rear_sonar: 1,
        low_battery_dv: (battery_volts(0.0) * 10.0).round() as u16,
        watchdog_ms: (WATCHDOG_S * 1000.0) as u16,
        rot_vel_max: deg(drive.rot_max),
        trans_vel_max: mm(drive.trans_max),
        rot_accel: deg(drive.rot_accel),
        rot_decel: deg(drive.rot_decel),
        trans_accel: mm(drive.trans_accel),
        trans_decel: mm(drive.trans_decel),
        firmware_version: env!("CARGO_PKG_VERSION"),
        ..Config::default()
    }
}

/// The server: a listening socket and the scenario each session's world is made from.
pub struct ArcosServer {
    listener: TcpListener,
    scenario: Scenario,
    opts: ServerOptions,
    stop: Arc<AtomicBool>,
}

impl ArcosServer {
    /// Listens on `addr` (port 0: any free port, see [`ArcosServer::local_addr`]).
    pub fn bind(
        addr: impl ToSocketAddrs,
        scenario: Scenario,
        opts: ServerOptions,
    ) -> io::Result<ArcosServer> {
        if !(opts.time_scale.is_finite() && opts.time_scale > 0.0) {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!("time scale {} is not a positive number", opts.time_scale),
            ));
        }
        let listener = TcpListener::bind(addr)?;
        listener.set_nonblocking(true)?;
        Ok(ArcosServer {
            listener,
            scenario,
            opts,
            stop: Arc::new(AtomicBool::new(false)),
        })
    }

    /// The address it listens on.
    pub fn local_addr(&self) -> io::Result<SocketAddr> {
        self.listener.local_addr()
    }

    /// A flag that stops the server (and the session in progress) when set.
    pub fn stop_handle(&self) -> Arc<AtomicBool> {
        Arc::clone(&self.stop)
    }

    /// Serves clients one after the other until stopped or [`ServerOptions::max_sessions`]
    /// are done; returns what each session saw.
    pub fn serve(&self) -> io::Result<Vec<SessionReport>> {
        let mut reports = Vec::new();
        let mut waiting = VecDeque::new();
        while !self.stop.load(Ordering::Relaxed)
            && self.opts.max_sessions.is_none_or(|n| reports.len() < n)
        {
            let next = match waiting.pop_front() {
                Some(Waiting { stream, peer, .. }) => Ok((stream, peer)),
                None => self.listener.accept(),
            };
            match next {
                Ok((stream, peer)) => {
                    let report = self.session(stream, peer, &mut waiting);
                    log(
                        &report.peer,
                        &format!(
                            "session ended ({}): {} SIPs, {} commands, {:.1} s simulated; bad input: {} garbage bytes, {} bad checksums, {} oversize and {} short counts, {} unknown commands, {} bad arguments, {} out of place; {} watchdog stops",
                            report.end,
                            report.sips,
                            report.commands,
                            report.sim_seconds,
                            report.decoder.garbage_bytes,
                            report.decoder.bad_checksum,
                            report.decoder.oversize,
                            report.decoder.short_count,
                            report.unknown_commands,
                            report.bad_arguments,
                            report.unexpected_in_handshake,
                            report.watchdog_stops
                        ),
                    );
                    reports.push(report);
                }
                Err(e) if e.kind() == io::ErrorKind::WouldBlock => {
                    std::thread::sleep(Duration::from_millis(10));
                }
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) => {
                    eprintln!("arcos-server: accepting a client: {e}");
                    std::thread::sleep(Duration::from_millis(100));
                }
            }
        }
        Ok(reports)
    }

    /// One session with a fresh world.
    fn session(
        &self,
        stream: TcpStream,
        peer: SocketAddr,
        waiting: &mut VecDeque<Waiting>,
    ) -> SessionReport {
        let peer = peer.to_string();
        log(&peer, "client connected");
        let mut s = Session::new(
            stream,
            &self.listener,
            waiting,
            World::new(&self.scenario, self.opts.seed),
            self.opts.time_scale,
            &self.stop,
            peer,
        );
        let end = match s.setup() {
            Ok(input) => s.run(&input),
            Err(e) => SessionEnd::Io(e.to_string()),
        };
        // Ends the reader thread, if it still reads.
        let _ = s.stream.shutdown(Shutdown::Both);
        s.report.end = end;
        s.report.decoder = s.decoder.stats;
        s.report.sim_seconds = s.ticks as f64 * s.world.tick_s();
        s.report
    }
}

fn log(peer: &str, message: &str) {
    eprintln!("arcos-server: {peer}: {message}");
}

/// A client waiting for its turn.
struct Waiting {
    stream: TcpStream,
    peer: SocketAddr,
    since: Instant,
}

/// What the reader thread passes on.
enum Input {
    /// Bytes from the client, and when they came.
    Bytes(Instant, Vec<u8>),
    /// The connection ended (with the error, if it failed).
    End(Option<String>),
}

/// One client's session.
struct Session<'a> {
    stream: TcpStream,
    listener: &'a TcpListener,
    waiting: &'a mut VecDeque<Waiting>,
    stop: &'a AtomicBool,
    world: World,
    drive: Drive,
    decoder: Decoder,
    /// The SYNC expected next, while in the handshake.
    handshake: Option<u8>,
    open: bool,
    motors: bool,
    sonar: bool,
    start: Instant,
    last_byte: Instant,
    scale: f64,
    /// Physics ticks done.
    ticks: u64,
    /// The SIP cycle due next.
    next_sip: u64,
    /// Simulated time of the last command, s.
    last_command_s: f64,
    watchdog_tripped: bool,
    /// Command numbers already logged as unknown or ignored.
    logged_ids: [bool; 256],
    logged_faults: u32,
    logged_disabled: bool,
    report: SessionReport,
    out: [u8; MAX_FRAME_LEN],
}

impl<'a> Session<'a> {
    fn new(
        stream: TcpStream,
        listener: &'a TcpListener,
        waiting: &'a mut VecDeque<Waiting>,
        world: World,
        scale: f64,
        stop: &'a AtomicBool,
        peer: String,
    ) -> Session<'a> {
        let now = Instant::now();
        Session {
            stream,
            listener,
            waiting,
            stop,
            world,
            drive: Drive::new(),
            decoder: Decoder::new(),
            handshake: Some(0),
            open: false,
            motors: false,
            sonar: true,
            start: now,
            last_byte: now,
            scale,
            ticks: 0,
            next_sip: 0,
            last_command_s: 0.0,
            watchdog_tripped: false,
            logged_ids: [false; 256],
            logged_faults: 0,
            logged_disabled: false,
            report: SessionReport {
                peer,
                ..SessionReport::default()
            },
            out: [0; MAX_FRAME_LEN],
        }
    }

    /// Sets the socket up and starts a thread that reads it: the session waits on the
    /// thread's channel, whose timeouts are precise (a socket's read timeout is counted in
    /// the kernel's ticks, several milliseconds, too coarse for a SIP cycle of 1 ms at a time
    /// scale of 100).
    fn setup(&mut self) -> io::Result<Receiver<Input>> {
        self.stream.set_nonblocking(false)?;
        self.stream.set_nodelay(true)?;
        self.stream
            .set_write_timeout(Some(Duration::from_secs(2)))?;
        let mut reader = self.stream.try_clone()?;
        reader.set_read_timeout(None)?;
        let (tx, rx) = mpsc::channel();
        std::thread::Builder::new()
            .name("arcos-reader".into())
            .spawn(move || {
                let mut buf = [0u8; 512];
                loop {
                    let input = match reader.read(&mut buf) {
                        Ok(0) => Input::End(None),
                        Ok(n) => {
                            Input::Bytes(Instant::now(), buf.get(..n).unwrap_or_default().to_vec())
                        }
                        Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                        Err(e) => Input::End(Some(e.to_string())),
                    };
                    let last = matches!(input, Input::End(_));
                    if tx.send(input).is_err() || last {
                        break;
                    }
                }
            })?;
        Ok(rx)
    }

    fn log(&self, message: &str) {
        log(&self.report.peer, message);
    }

    /// Logs a piece of bad input, up to [`LOGGED_FAULTS`] per session.
    fn fault(&mut self, message: &str) {
        self.logged_faults = self.logged_faults.saturating_add(1);
        if self.logged_faults <= LOGGED_FAULTS {
            self.log(message);
        }
        if self.logged_faults == LOGGED_FAULTS {
            self.log("further bad input is counted, not logged");
        }
    }

    /// Simulated time now, s.
    fn now_s(&self) -> f64 {
        self.start.elapsed().as_secs_f64() * self.scale
    }

    /// Steps the physics up to simulated time `t`, with the watchdog.
    fn advance_to(&mut self, t: f64) {
        let tick = self.world.tick_s();
        let target = (t / tick).floor() as u64;
        while self.ticks < target {
            self.ticks += 1;
            let now = self.ticks as f64 * tick;
            if self.open && !self.watchdog_tripped && now - self.last_command_s > WATCHDOG_S {
                self.watchdog_tripped = true;
                self.report.watchdog_stops += 1;
                self.drive.stop();
                self.log(&format!(
                    "no command for {WATCHDOG_S} s: watchdog stop (at {now:.1} s simulated)"
                ));
            }
            if self.motors {
                self.world.step_drive(&mut self.drive);
            }
        }
    }

    /// The session's loop: SIPs when due, input as it comes.
    fn run(&mut self, input: &Receiver<Input>) -> SessionEnd {
        let mut pending = None;
        loop {
            if self.stop.load(Ordering::Relaxed) {
                return SessionEnd::Stopped;
            }
            // Input that came while this thread was not running first, each piece at the time
            // it came: a late thread must not see a silent client.
            while let Some(i) = pending.take().or_else(|| input.try_recv().ok()) {
                if let Some(end) = self.input(i) {
                    return end;
                }
            }
            if self.open {
                let now = self.now_s();
                if now >= self.next_sip as f64 * SIP_CYCLE_S {
                    self.advance_to(now);
                    let cycle = (now / SIP_CYCLE_S).floor() as u64;
                    self.report.sips_skipped += cycle.saturating_sub(self.next_sip);
                    if let Err(e) = self.send_sip() {
                        return self.end_after_write_error(input, &e);
                    }
                    self.next_sip = cycle + 1;
                }
            }
            if self.handshake.is_some() && self.start.elapsed() > HANDSHAKE_TIMEOUT {
                self.log("no handshake in time: closing");
                return SessionEnd::HandshakeTimeout;
            }
            if self.last_byte.elapsed() > CLIENT_TIMEOUT {
                self.log("the client is silent: closing");
                return SessionEnd::Silent;
            }
            self.queue_waiting_clients();
            let wait_s = if self.open {
                self.next_sip as f64 * SIP_CYCLE_S - self.now_s()
            } else {
                SIP_CYCLE_S
            };
            let wait = Duration::from_secs_f64((wait_s / self.scale).clamp(0.0, 0.02));
            match input.recv_timeout(wait) {
                Ok(i) => pending = Some(i),
                Err(RecvTimeoutError::Disconnected) => pending = Some(Input::End(None)),
                Err(RecvTimeoutError::Timeout) => {}
            }
        }
    }

    /// How the session ended when a write failed: a client that sends CLOSE and hangs up at
    /// once makes the next SIP fail before its CLOSE is read, so what it sent is read first
    /// (for up to [`LAST_WORDS`]); a write to a closed connection is the client's disconnection.
    fn end_after_write_error(&mut self, input: &Receiver<Input>, e: &io::Error) -> SessionEnd {
        let deadline = Instant::now() + LAST_WORDS;
        while let Ok(i) = input.recv_timeout(deadline.saturating_duration_since(Instant::now())) {
            if let Some(end) = self.input(i) {
                return end;
            }
        }
        match e.kind() {
            io::ErrorKind::BrokenPipe | io::ErrorKind::ConnectionReset => {
                self.log("the client closed the connection");
                SessionEnd::Disconnected
            }
            _ => SessionEnd::Io(e.to_string()),
        }
    }

    /// Handles what the reader thread passed on.
    fn input(&mut self, input: Input) -> Option<SessionEnd> {
        match input {
            Input::Bytes(at, bytes) => {
                self.last_byte = at;
                let t = at.saturating_duration_since(self.start).as_secs_f64() * self.scale;
                for byte in bytes {
                    if let Some(end) = self.push(byte, t) {
                        return Some(end);
                    }
                }
                None
            }
            Input::End(None) => {
                self.log("the client closed the connection");
                Some(SessionEnd::Disconnected)
            }
            Input::End(Some(e)) => {
                self.log(&format!("connection failed: {e}"));
                Some(SessionEnd::Io(e))
            }
        }
    }

    /// Clients that connect while this session runs wait for their turn for
    /// [`WAIT_FOR_TURN`] (at most [`MAX_WAITING`] of them), then are closed.
    fn queue_waiting_clients(&mut self) {
        while let Ok((stream, peer)) = self.listener.accept() {
            if self.waiting.len() < MAX_WAITING {
                self.waiting.push_back(Waiting {
                    stream,
                    peer,
                    since: Instant::now(),
                });
            } else {
                self.refuse(peer);
            }
        }
        while let Some(w) = self.waiting.front() {
            if w.since.elapsed() < WAIT_FOR_TURN {
                break;
            }
            if let Some(w) = self.waiting.pop_front() {
                self.refuse(w.peer);
            }
        }
    }

    fn refuse(&mut self, peer: SocketAddr) {
        self.report.refused_clients += 1;
        self.log(&format!(
            "refused {peer}: one client at a time, this one is being served"
        ));
    }

    /// Feeds one byte, received at simulated time `t`, to the decoder and handles a completed
    /// packet.
    fn push(&mut self, byte: u8, t: f64) -> Option<SessionEnd> {
        let mut data = [0u8; MAX_DATA_LEN];
        let got = match self.decoder.push(byte) {
            None => return None,
            Some(Err(e)) => Err(e),
            Some(Ok(p)) => {
                let len = p.data.len().min(MAX_DATA_LEN);
                if let (Some(dst), Some(src)) = (data.get_mut(..len), p.data.get(..len)) {
                    dst.copy_from_slice(src);
                }
                Ok((p.id, len))
            }
        };
        match got {
            Err(e) => {
                self.fault(&format!("dropped a frame: {e}"));
                None
            }
            Ok((id, len)) => self.packet(Packet::new(id, data.get(..len).unwrap_or_default()), t),
        }
    }

    fn packet(&mut self, packet: Packet<'_>, t: f64) -> Option<SessionEnd> {
        self.advance_to(t);
        self.last_command_s = self.last_command_s.max(t);
        self.watchdog_tripped = false;
        if let Some(expected) = self.handshake {
            return self.handshake_packet(packet, expected);
        }
        match Command::decode(packet, Phase::Connected) {
            Ok(c) => {
                self.report.commands += 1;
                self.command(c)
            }
            Err(ParseError::UnknownCommand { id }) => {
                let known = IGNORED.contains(&id);
                if known {
                    self.report.ignored_commands += 1;
                } else {
                    self.report.unknown_commands += 1;
                }
                let seen = self
                    .logged_ids
                    .get(usize::from(id))
                    .copied()
                    .unwrap_or(true);
                if !seen {
                    if let Some(s) = self.logged_ids.get_mut(usize::from(id)) {
                        *s = true;
                    }
                    if known {
                        self.log(&format!("command {id} is not emulated: ignored"));
                    } else {
                        self.fault(&format!("unknown command {id}: ignored"));
                    }
                }
                None
            }
            Err(e) => {
                self.report.bad_arguments += 1;
                self.fault(&format!("command {}: {e}: ignored", packet.id));
                None
            }
        }
    }

    fn handshake_packet(&mut self, packet: Packet<'_>, expected: u8) -> Option<SessionEnd> {
        let n = match Command::decode(packet, Phase::Handshake) {
            Ok(Command::Sync0) => 0,
            Ok(Command::Sync1) => 1,
            Ok(Command::Sync2) => 2,
            _ => {
                self.report.unexpected_in_handshake += 1;
                self.fault(&format!(
                    "packet {} during the handshake (expected SYNC{expected}): ignored",
                    packet.id
                ));
                return None;
            }
        };
        if n != expected {
            self.fault(&format!(
                "SYNC{n} out of sequence (expected SYNC{expected}): following the client"
            ));
        }
        let reply = match n {
            0 => SyncReply::Sync0,
            1 => SyncReply::Sync1,
            _ => SyncReply::p3at(ROBOT_NAME),
        };
        if let Err(e) = self.send(|buf| reply.encode(buf)) {
            return Some(SessionEnd::Io(e.to_string()));
        }
        if n == 2 {
            self.handshake = None;
            self.report.handshake = true;
            self.log("handshake done: P3-AT");
        } else {
            self.handshake = Some(n + 1);
        }
        None
    }

    fn command(&mut self, c: Command) -> Option<SessionEnd> {
        let motion = matches!(
            c,
            Command::Vel(_)
                | Command::RVel(_)
                | Command::Rotate(_)
                | Command::Vel2 { .. }
                | Command::Head(_)
                | Command::DHead(_)
                | Command::Move(_)
        );
        if motion && !self.motors {
            self.report.ignored_while_disabled += 1;
            if !self.logged_disabled {
                self.logged_disabled = true;
                self.log("motion command while the motors are disabled (send ENABLE 1): ignored");
            }
            return None;
        }
        let d = &mut self.drive;
        match c {
            Command::Sync0 | Command::Sync1 | Command::Sync2 | Command::Pulse => {}
            Command::Open => {
                if !self.open {
                    self.open = true;
                    self.report.opened = true;
                    self.next_sip = (self.last_command_s / SIP_CYCLE_S).floor() as u64 + 1;
                }
            }
            Command::Close => {
                self.log("CLOSE");
                return Some(SessionEnd::Close);
            }
            Command::Enable(on) => {
                if on != self.motors {
                    self.motors = on;
                    d.halt();
                }
            }
            Command::SetO => {
                // A heading target keeps its place in the world.
                if let Rot::Heading(t) = &mut d.rot {
                    *t -= self.world.odometry().2;
                }
                self.world.reset_odometry();
            }
            Command::SetV(v) => d.trans_max = f64::from(v.unsigned_abs()).min(MAX_SPEED),
            Command::SetRv(v) => {
                d.rot_max = f64::from(v.unsigned_abs()).to_radians().min(MAX_ROT_SPEED);
            }
            Command::SetA(a) => {
                let a = f64::from(a);
                if a > 0.0 {
                    d.trans_accel = a.min(ACCEL);
                } else if a < 0.0 {
                    d.trans_decel = (-a).min(DECEL);
                }
            }
            Command::SetRa(a) => {
                let a = f64::from(a).to_radians();
                if a > 0.0 {
                    d.rot_accel = a.min(ROT_ACCEL);
                } else if a < 0.0 {
                    d.rot_decel = (-a).min(ROT_ACCEL);
                }
            }
            Command::Vel(v) => d.trans = Trans::Velocity(f64::from(v)),
            Command::RVel(r) | Command::Rotate(r) => {
                d.rot = Rot::Velocity(f64::from(r).to_radians());
            }
            Command::Vel2 { left, right } => {
                let l = f64::from(P3AT.vel2_to_mm_s(left));
                let r = f64::from(P3AT.vel2_to_mm_s(right));
                d.trans = Trans::Velocity((l + r) / 2.0);
                d.rot = Rot::Velocity((r - l) / 2.0 * f64::from(P3AT.diff_conv));
            }
            Command::Head(h) => d.rot = Rot::Heading(f64::from(h).to_radians()),
            Command::DHead(h) => {
                d.rot = Rot::Heading(self.world.odometry().2 + f64::from(h).to_radians());
            }
            Command::Move(mm) => {
                d.trans = Trans::Move {
                    left_mm: f64::from(mm),
                };
            }
            Command::Stop => d.stop(),
            Command::EStop => d.halt(),
            Command::Sonar(on) => self.sonar = on,
            Command::Config => {
                let config = p3at_config(&self.drive);
                if let Err(e) = self.send(|buf| config.encode(buf)) {
                    return Some(SessionEnd::Io(e.to_string()));
                }
            }
        }
        None
    }

    /// The SIP of now.
    fn sip(&mut self) -> Sip {
        let (x, y, th) = self.world.odometry();
        let (v, w) = self.drive.velocity();
        // Wheel speeds of the rotation (ARIA: rotation = (right − left) / 2 · DiffConvFactor).
        let half = w / f64::from(P3AT.diff_conv);
        let mut sonar = SonarReadings::new();
        if self.sonar {
            for (i, range) in self.world.sonar().iter().enumerate() {
                let _ = sonar.push(SonarReading {
                    index: i as u8,
                    range: P3AT.mm_to_range(f32::from(*range)),
                });
            }
        }
        let battery = self.world.battery();
        let dv = (battery_volts(battery) * 10.0).round() as u16;
        let stalled = std::mem::take(&mut self.drive.stalled);
        if stalled {
            self.report.stall_sips += 1;
        }
        let angle = |rad: f64| units::degrees_to_angle_units(rad.to_degrees() as f32);
        let control = match self.drive.rot {
            Rot::Heading(t) => angle(t),
            Rot::Velocity(_) => angle(th),
        };
        let mut f = 0;
        if self.motors {
            f |= flags::MOTORS_ENABLED;
        }
        if self.sonar {
            f |= flags::SONAR_ENABLED;
        }
        Sip {
            moving: v != 0.0 || w != 0.0,
            x: P3AT.mm_to_position(x as f32),
            y: P3AT.mm_to_position(y as f32),
            heading: angle(th),
            left_vel: P3AT.mm_s_to_wheel_vel((v - half) as f32),
            right_vel: P3AT.mm_s_to_wheel_vel((v + half) as f32),
            battery_dv: u8::try_from(dv).unwrap_or(u8::MAX),
            stall_bumpers: if stalled {
                stall::LEFT_MOTOR | stall::RIGHT_MOTOR
            } else {
                0
            },
            control,
            flags: f,
            compass: 0,
            sonar,
            io: Some(SipIo::default()),
            battery_dv_u16: Some(dv),
            charge_state: Some(0),
            rot_vel: Some(units::deg_s_to_sip_rot_vel(w.to_degrees() as f32)),
            fault_flags: Some(0),
            lat_vel: Some(0),
            temperature: Some(-127),
            state_of_charge: Some((battery * 100.0).round().clamp(0.0, 100.0) as u8),
            controller_time_us: None,
            flags3: None,
        }
    }

    fn send_sip(&mut self) -> io::Result<()> {
        let sip = self.sip();
        self.report.sips += 1;
        self.send(|buf| sip.encode(buf))
    }

    /// Encodes a packet into the output buffer and writes it.
    fn send(
        &mut self,
        encode: impl FnOnce(&mut [u8]) -> Result<&[u8], arcos::EncodeError>,
    ) -> io::Result<()> {
        let frame = encode(&mut self.out)
            .map_err(|e| io::Error::other(format!("cannot encode a packet: {e:?}")))?;
        self.stream.write_all(frame)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(c: Command) -> Vec<u8> {
        let mut out = [0; MAX_FRAME_LEN];
        c.encode(&mut out).unwrap().to_vec()
    }

    /// The write of a SIP fails because the client sent CLOSE and hung up before the session
    /// read it: the session reads what came first and ends with CLOSE; with nothing sent, a
    /// broken pipe is the client's disconnection, and another error stays one.
    #[test]
    fn a_failed_write_reads_what_the_client_sent_before_it_hung_up() {
        let listener = TcpListener::bind("127.0.0.1:0").unwrap();
        let _client = TcpStream::connect(listener.local_addr().unwrap()).unwrap();
        let (stream, peer) = listener.accept().unwrap();
        let scenario = Scenario::parse(
            "experiment = \"eb-random\"\nreproduces = \"test\"\nrobot_steps = 10\n\
             [arena]\nwidth_m = 10.0\nheight_m = 10.0\n[home]\nx_m = 5.0\ny_m = 5.0\nheading_deg = 0.0\n",
        )
        .unwrap();
        let stop = AtomicBool::new(false);
        let mut waiting = VecDeque::new();
        let mut s = Session::new(
            stream,
            &listener,
            &mut waiting,
            World::new(&scenario, 1),
            1.0,
            &stop,
            peer.to_string(),
        );
        let (tx, rx) = mpsc::channel();
        let mut bytes = Vec::new();
        for c in [
            Command::Sync0,
            Command::Sync1,
            Command::Sync2,
            Command::Open,
        ] {
            bytes.extend(frame(c));
        }
        tx.send(Input::Bytes(Instant::now(), bytes)).unwrap();
        tx.send(Input::Bytes(Instant::now(), frame(Command::Close)))
            .unwrap();
        let broken = io::Error::from(io::ErrorKind::BrokenPipe);
        assert_eq!(s.end_after_write_error(&rx, &broken), SessionEnd::Close);
        assert!(s.report.handshake && s.report.opened);
        let (_tx, silent) = mpsc::channel();
        assert_eq!(
            s.end_after_write_error(&silent, &broken),
            SessionEnd::Disconnected
        );
        let other = io::Error::other("disk on fire");
        assert_eq!(
            s.end_after_write_error(&silent, &other),
            SessionEnd::Io("disk on fire".into())
        );
        assert_eq!(SessionEnd::Close.to_string(), "the client sent CLOSE");
    }
}

//! host-sim as an ARCOS client: the brain drives a robot that speaks the Pioneer's protocol —
//! MobileSim or AMRISim (TCP port 8101), `host-sim serve`, or a P3-AT on a serial port —
//! instead of the internal model. `host-sim run … --robot arcos:tcp:HOST:PORT` or
//! `--robot arcos:serial:PATH[@BAUD]` ([`RobotSpec`]).
//!
//! # What comes from where
//! - From the robot's SIPs: odometry (the brain's odometry frame is the robot's pose when the
//!   episode starts), the sonar ranges, the stall and bumper bits, the battery (the state of
//!   charge when the robot sends one, else the voltage, see
//!   [`battery_level`]).
//! - Computed on the host: odor, punishment, reward and vision, from the robot's pose in the
//!   scenario's world — the scenario's home composed with the reported odometry — and the
//!   scenario's objects ([`World::sense_virtual`]), as the paper did with MobileSim. The
//!   robot must therefore start at the scenario's home, facing its heading.
//!
//! # A motor command over ARCOS ([`ArcosRobot::execute`])
//! 1. Turn (if at least 0.5°): `VEL 0`, then `HEAD` to the current heading plus the turn,
//!    rounded to a whole degree (HEAD's unit); done when the SIP heading is within
//!    [`HEADING_DONE_DEG`] and the robot has settled (stopped, and two SIPs in a row with the
//!    same pose). A stall ends the turn (as the internal model: the drive is still tried).
//! 2. Drive (if any): `RVEL 0`, `SETV speed`, `MOVE forward_mm`; done when the robot has
//!    settled within [`MOVE_DONE_MM`] of the distance (measured along the heading at the
//!    start, in odometry), or stalled (`VEL 0` then).
//! 3. In both phases a robot that stands short of its goal for [`STUCK_CYCLES`] SIP cycles
//!    (e.g. stopped by its watchdog) is sent the rest again (HEAD again, MOVE of the remaining
//!    distance), at most [`RETRIES`] times; a phase gives up after [`TIMEOUT_CYCLES`]
//!    (`COMMAND_TIMEOUT_S`).
//!
//! The stall bits of the first SIP after a phase's commands are not counted: that SIP may have
//! been made before the commands arrived. A stall with no bumper bits is a bump at the front
//! when driving forward, at the rear when backing up (as the internal model reports it).
//!
//! # Timing
//! Status every SIP cycle (100 ms of robot time); a PULSE whenever nothing was sent for
//! [`REFRESH_CYCLES`] SIPs or [`REFRESH_S`] of robot time (wall clock × `--time-scale`), well
//! inside the robot's 2 s watchdog. No SIP for [`SILENCE_CYCLES`] cycles (and at least
//! [`MIN_SILENCE`] of wall clock) is an error. The connection is closed with STOP and CLOSE
//! when the robot is dropped, on an error and on Ctrl-C (through [`ArcosOptions::interrupt`]).

use std::f64::consts::TAU;
use std::fmt;
use std::io::{self, Read, Write};
use std::net::{TcpStream, ToSocketAddrs};
use std::str::FromStr;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use arcos::units::{self, Conversions, P3AT};
use arcos::{Command, Decoder, MAX_FRAME_LEN, PIONEER_CLASS, ServerPacket, Sip, SyncReply, stall};
use brain_core::io::{Level, Odometry, SONARS, contact};
use brain_core::{MotorCommand, SensorFrame};

use crate::arcos_server::{SIP_CYCLE_S, battery_level};
use crate::robot::{Robot, RobotError};
use crate::scenario::Scenario;
use crate::world::{
    ACCEL, COMMAND_TIMEOUT_S, DECEL, Executed, MAX_ROT_SPEED, MAX_SPEED, Pose, ROT_ACCEL,
    SONAR_MAX_MM, World,
};

/// Serial baud rate of a P3-AT's host port unless told otherwise.
pub const DEFAULT_BAUD: u32 = 9600;
/// A turn is done within this of the target heading, degrees.
pub const HEADING_DONE_DEG: f64 = 1.0;
/// A drive is done within this of the distance, mm.
pub const MOVE_DONE_MM: f64 = 20.0;
/// Stopped: translational speed at most this, mm/s (ARIA's `myStoppedVel`).
pub const STOPPED_MM_S: f64 = 4.0;
/// Stopped: rotational speed at most this, deg/s (ARIA's `myStoppedRotVel`).
pub const STOPPED_DEG_S: f64 = 1.0;
/// SIP cycles without progress short of the goal before the rest is sent again.
pub const STUCK_CYCLES: u32 = 10;
/// Times the rest of a phase is sent again.
pub const RETRIES: u32 = 3;
/// SIP cycles a phase may take.
pub const TIMEOUT_CYCLES: u32 = (COMMAND_TIMEOUT_S / SIP_CYCLE_S) as u32;
/// A PULSE after this many SIPs without a command.
pub const REFRESH_CYCLES: u32 = 2;
/// A PULSE after this much robot time without a command, s.
pub const REFRESH_S: f64 = 0.2;
/// SIP cycles without a SIP that make the robot silent.
pub const SILENCE_CYCLES: f64 = 20.0;
/// The shortest wall-clock wait for a SIP before the robot is silent.
pub const MIN_SILENCE: Duration = Duration::from_secs(2);
/// How long to wait for each handshake reply (wall clock).
pub const SYNC_WAIT: Duration = Duration::from_secs(1);
/// SYNC packets sent at most before the handshake fails.
pub const SYNC_ATTEMPTS: u32 = 12;
/// Read timeout of the port: how often a waiting client looks at the clock.
const POLL: Duration = Duration::from_millis(5);

/// The robot an episode drives (`--robot`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum RobotSpec {
    /// The internal P3-AT model (`sim`, the default).
    Sim,
    /// An ARCOS server on a TCP port (`arcos:tcp:HOST:PORT`): MobileSim, AMRISim,
    /// `host-sim serve`, a robot behind a serial-to-network bridge.
    ArcosTcp(String),
    /// A robot on a serial port (`arcos:serial:PATH[@BAUD]`, 9600 baud by default).
    ArcosSerial {
        /// The port.
        path: String,
        /// Baud rate.
        baud: u32,
    },
}

impl FromStr for RobotSpec {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let help = "robots are sim, arcos:tcp:HOST:PORT or arcos:serial:PATH[@BAUD]";
        if s == "sim" {
            return Ok(RobotSpec::Sim);
        }
        if let Some(addr) = s.strip_prefix("arcos:tcp:") {
            let ok = addr
                .rsplit_once(':')
                .is_some_and(|(host, port)| !host.is_empty() && port.parse::<u16>().is_ok());
            if !ok {
                return Err(format!(
                    "{s:?}: the address is HOST:PORT, e.g. arcos:tcp:127.0.0.1:8101"
                ));
            }
            return Ok(RobotSpec::ArcosTcp(addr.to_string()));
        }
        if let Some(rest) = s.strip_prefix("arcos:serial:") {
            let (path, baud) = match rest.rsplit_once('@') {
                Some((path, baud)) => (
                    path,
                    baud.parse::<u32>()
                        .ok()
                        .filter(|b| *b > 0)
                        .ok_or_else(|| format!("{s:?}: {baud:?} is not a baud rate"))?,
                ),
                None => (rest, DEFAULT_BAUD),
            };
            if path.is_empty() {
                return Err(format!(
                    "{s:?}: no serial port, e.g. arcos:serial:/dev/ttyS0"
                ));
            }
            return Ok(RobotSpec::ArcosSerial {
                path: path.to_string(),
                baud,
            });
        }
        Err(format!("{s:?}: {help}"))
    }
}

impl fmt::Display for RobotSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RobotSpec::Sim => write!(f, "sim"),
            RobotSpec::ArcosTcp(a) => write!(f, "arcos:tcp:{a}"),
            RobotSpec::ArcosSerial { path, baud } => write!(f, "arcos:serial:{path}@{baud}"),
        }
    }
}

/// How the client runs.
#[derive(Clone, Debug)]
pub struct ArcosOptions {
    /// Robot seconds per wall-clock second: the server's `--time-scale` (1 for a real robot).
    pub time_scale: f64,
    /// When set (e.g. by a Ctrl-C handler), the client stops the robot, closes the
    /// connection and fails with [`RobotError::Interrupted`].
    pub interrupt: Option<Arc<AtomicBool>>,
}

impl Default for ArcosOptions {
    fn default() -> Self {
        ArcosOptions {
            time_scale: 1.0,
            interrupt: None,
        }
    }
}

/// What the client counted.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ArcosStats {
    /// SIPs received.
    pub sips: u64,
    /// Other packets received (CONFIG, handshake replies, packets not typed).
    pub other_packets: u64,
    /// Packets with a good checksum that did not decode.
    pub bad_packets: u64,
    /// Commands sent.
    pub commands: u64,
    /// HEAD sent again to a robot standing short of the heading.
    pub head_retries: u64,
    /// MOVE of the rest sent to a robot standing short of the distance.
    pub move_retries: u64,
    /// Phases that timed out.
    pub timeouts: u64,
    /// Robot time the commands took, s (SIP cycles).
    pub robot_seconds: f64,
}

/// A byte stream to the robot whose reads time out after about [`POLL`].
trait Port: Read + Write + Send {}
impl<T: Read + Write + Send> Port for T {}

/// What arrived.
enum Incoming {
    Sip(Box<Sip>),
    Sync(u8, Option<[String; 3]>),
    Other,
}

/// A robot behind ARCOS, driven by the episode loop ([`Robot`]).
pub struct ArcosRobot {
    port: Box<dyn Port>,
    place: String,
    scale: f64,
    interrupt: Option<Arc<AtomicBool>>,
    decoder: Decoder,
    rx: [u8; 512],
    rx_pos: usize,
    rx_len: usize,
    out: [u8; MAX_FRAME_LEN],
    conv: Conversions,
    /// The host's model: the scenario's layout, the virtual sensors, the pose as reported.
    world: World,
    home: Pose,
    sip: Sip,
    /// The last SIP's pose is the one before: the robot has stopped moving.
    unchanged: bool,
    /// Unwrapped position, ticks.
    ticks: (i64, i64),
    previous: Option<(u16, u16)>,
    /// The raw pose (mm, mm, angle units) the odometry frame starts at.
    origin: (f64, f64, i16),
    sonar: [u16; SONARS],
    battery: f64,
    contact: u8,
    last_sent: Instant,
    sips_since_sent: u32,
    stats: ArcosStats,
    name: String,
    subclass: String,
    closed: bool,
}

impl ArcosRobot {
    /// Connects to the robot of `spec` (not [`RobotSpec::Sim`]), does the handshake, opens
    /// the controller and sets it up for an episode of `s` (odometry reset, motors on, sonar
    /// on, the P3-AT's accelerations); the host's world (virtual sensors) is seeded with
    /// `seed`.
    pub fn connect(
        spec: &RobotSpec,
        s: &Scenario,
        seed: u64,
        opts: ArcosOptions,
    ) -> Result<ArcosRobot, RobotError> {
        let (port, place): (Box<dyn Port>, String) = match spec {
            RobotSpec::Sim => {
                return Err(RobotError::Spec(
                    "the internal robot needs no connection".into(),
                ));
            }
            RobotSpec::ArcosTcp(addr) => (Box::new(open_tcp(addr)?), format!("tcp:{addr}")),
            RobotSpec::ArcosSerial { path, baud } => {
                (open_serial(path, *baud)?, format!("serial:{path}"))
            }
        };
        ArcosRobot::over(port, place, s, seed, opts)
    }

    fn over(
        port: Box<dyn Port>,
        place: String,
        s: &Scenario,
        seed: u64,
        opts: ArcosOptions,
    ) -> Result<ArcosRobot, RobotError> {
        if !(opts.time_scale.is_finite() && opts.time_scale > 0.0) {
            return Err(RobotError::Spec(format!(
                "time scale {} is not a positive number",
                opts.time_scale
            )));
        }
        let world = World::new(s, seed);
        let home = world.home();
        let mut robot = ArcosRobot {
            port,
            place,
            scale: opts.time_scale,
            interrupt: opts.interrupt,
            decoder: Decoder::new(),
            rx: [0; 512],
            rx_pos: 0,
            rx_len: 0,
            out: [0; MAX_FRAME_LEN],
            conv: P3AT,
            world,
            home,
            sip: Sip::default(),
            unchanged: false,
            ticks: (0, 0),
            previous: None,
            origin: (0.0, 0.0, 0),
            sonar: [SONAR_MAX_MM as u16; SONARS],
            battery: 1.0,
            contact: 0,
            last_sent: Instant::now(),
            sips_since_sent: 0,
            stats: ArcosStats::default(),
            name: String::new(),
            subclass: String::new(),
            closed: false,
        };
        robot.handshake()?;
        robot.start()?;
        Ok(robot)
    }

    /// The robot's name and subclass from its SYNC2 reply.
    pub fn identity(&self) -> (&str, &str) {
        (&self.name, &self.subclass)
    }

    /// What the client counted.
    pub fn stats(&self) -> ArcosStats {
        self.stats
    }

    /// Frames the decoder dropped (bad checksums, byte counts out of range) and garbage bytes
    /// skipped.
    pub fn decoder_faults(&self) -> (u32, u32) {
        (
            self.decoder.stats.errors(),
            self.decoder.stats.garbage_bytes,
        )
    }

    /// Stops the robot and closes the connection (also done on drop).
    pub fn close(&mut self) {
        if !self.closed {
            self.closed = true;
            let _ = self.send(Command::Stop);
            let _ = self.send(Command::Close);
            let _ = self.port.flush();
        }
    }

    /// The SIP period in wall-clock time.
    fn cycle_wall(&self) -> Duration {
        Duration::from_secs_f64(SIP_CYCLE_S / self.scale)
    }

    fn send(&mut self, c: Command) -> Result<(), RobotError> {
        let frame = c
            .encode(&mut self.out)
            .map_err(|e| RobotError::Io(io::Error::other(format!("encoding {c:?}: {e:?}"))))?;
        self.port.write_all(frame)?;
        self.last_sent = Instant::now();
        self.sips_since_sent = 0;
        self.stats.commands += 1;
        Ok(())
    }

    fn interrupted(&self) -> bool {
        self.interrupt
            .as_ref()
            .is_some_and(|f| f.load(Ordering::Relaxed))
    }

    /// The next packet, or None when the read timed out.
    fn poll(&mut self) -> Result<Option<Incoming>, RobotError> {
        loop {
            while self.rx_pos < self.rx_len {
                let byte = self.rx.get(self.rx_pos).copied().unwrap_or_default();
                self.rx_pos += 1;
                if let Some(incoming) = self.take(byte) {
                    if let Incoming::Sip(sip) = &incoming {
                        self.update(sip);
                    }
                    return Ok(Some(incoming));
                }
            }
            match self.port.read(&mut self.rx) {
                Ok(0) => {
                    return Err(RobotError::Io(io::Error::new(
                        io::ErrorKind::UnexpectedEof,
                        format!("the robot at {} closed the connection", self.place),
                    )));
                }
                Ok(n) => {
                    self.rx_pos = 0;
                    self.rx_len = n;
                }
                Err(e) if crate::link::nothing_yet(&e) => {
                    return Ok(None);
                }
                Err(e) => return Err(e.into()),
            }
        }
    }

    /// Feeds one byte to the decoder; a completed packet, typed.
    fn take(&mut self, byte: u8) -> Option<Incoming> {
        let packet = match self.decoder.push(byte) {
            Some(Ok(p)) => p,
            // Dropped frames and garbage are counted by the decoder.
            _ => return None,
        };
        let incoming = match ServerPacket::decode(packet) {
            Ok(ServerPacket::Sip(sip)) => Ok(Incoming::Sip(Box::new(sip))),
            Ok(ServerPacket::Sync(SyncReply::Sync2 {
                name,
                class,
                subclass,
            })) => Ok(Incoming::Sync(
                2,
                Some([name.to_string(), class.to_string(), subclass.to_string()]),
            )),
            Ok(ServerPacket::Sync(reply)) => Ok(Incoming::Sync(reply.id(), None)),
            Ok(ServerPacket::Config(c)) => {
                eprintln!(
                    "arcos: CONFIG of {} ({} {}): top speeds {} mm/s, {} deg/s; now {} mm/s, {} deg/s; watchdog {} ms",
                    c.name,
                    c.robot_type,
                    c.subtype,
                    c.trans_vel_top,
                    c.rot_vel_top,
                    c.trans_vel_max,
                    c.rot_vel_max,
                    c.watchdog_ms
                );
                Ok(Incoming::Other)
            }
            Ok(ServerPacket::Other(_)) => Ok(Incoming::Other),
            Err(e) => Err(e),
        };
        match incoming {
            Ok(Incoming::Sip(sip)) => {
                self.stats.sips += 1;
                Some(Incoming::Sip(sip))
            }
            Ok(other) => {
                self.stats.other_packets += 1;
                Some(other)
            }
            Err(_) => {
                self.stats.bad_packets += 1;
                None
            }
        }
    }

    /// Takes in a SIP: position unwrapped, sonar, battery, the host's pose.
    fn update(&mut self, sip: &Sip) {
        self.unchanged = self.previous == Some((sip.x, sip.y)) && self.sip.heading == sip.heading;
        match self.previous {
            None => {
                self.ticks = (
                    i64::from(sip.x & units::POSITION_MASK),
                    i64::from(sip.y & units::POSITION_MASK),
                );
            }
            Some((px, py)) => {
                self.ticks.0 += i64::from(units::position_delta(px, sip.x));
                self.ticks.1 += i64::from(units::position_delta(py, sip.y));
            }
        }
        self.previous = Some((sip.x, sip.y));
        for r in &sip.sonar {
            if let Some(slot) = self.sonar.get_mut(usize::from(r.index)) {
                *slot = self
                    .conv
                    .range_to_mm(r.range)
                    .clamp(0.0, SONAR_MAX_MM as f32) as u16;
            }
        }
        self.battery = match sip.state_of_charge {
            Some(p) if p > 0 => (f64::from(p) / 100.0).min(1.0),
            _ => {
                let dv = sip.battery_dv_u16.unwrap_or(u16::from(sip.battery_dv));
                battery_level(f64::from(units::decivolts_to_volts(dv)))
            }
        };
        self.sip = *sip;
        self.sips_since_sent = self.sips_since_sent.saturating_add(1);
        let (x, y, th, _) = self.odometry();
        let (wx, wy) = self.world.odometry_to_world(x, y);
        self.world.set_pose(Pose {
            x: wx,
            y: wy,
            th: crate::world::wrap(self.home.th + th),
        });
        self.world.set_battery(self.battery);
    }

    /// The raw pose: mm, mm in the robot's odometry, heading in radians.
    fn raw_pose(&self) -> (f64, f64, f64) {
        let d = f64::from(self.conv.dist_mm_per_tick);
        (
            self.ticks.0 as f64 * d,
            self.ticks.1 as f64 * d,
            f64::from(self.sip.heading) * TAU / f64::from(units::ANGLE_UNITS_PER_REVOLUTION),
        )
    }

    /// The robot's heading as it reports it, degrees.
    fn heading_deg(&self) -> f64 {
        f64::from(units::angle_units_to_degrees(self.sip.heading))
    }

    /// The odometry of the episode's frame (its origin the pose at the start): mm, mm, rad,
    /// and the heading as the brain reads it.
    fn odometry(&self) -> (f64, f64, f64, u16) {
        let (x, y, _) = self.raw_pose();
        let (x0, y0, h0) = self.origin;
        let units =
            units::normalize_angle_units(i32::from(self.sip.heading).wrapping_sub(i32::from(h0)));
        let th0 = f64::from(h0) * TAU / f64::from(units::ANGLE_UNITS_PER_REVOLUTION);
        let (s, c) = th0.sin_cos();
        let (dx, dy) = (x - x0, y - y0);
        let th = f64::from(units) * TAU / f64::from(units::ANGLE_UNITS_PER_REVOLUTION);
        // 4096 angle units a turn, 65536 binary-angle units: × 16, exact.
        let heading = (i32::from(units) * 16) as u16;
        (dx * c + dy * s, -dx * s + dy * c, th, heading)
    }

    /// Whether the last SIP says the robot stands.
    fn stopped(&self) -> bool {
        let l = f64::from(self.conv.wheel_vel_to_mm_s(self.sip.left_vel));
        let r = f64::from(self.conv.wheel_vel_to_mm_s(self.sip.right_vel));
        let rot = self.sip.rot_vel.map_or_else(
            || f64::from(self.conv.wheels_to_rot_vel_deg_s(l as f32, r as f32)),
            |v| f64::from(units::sip_rot_vel_to_deg_s(v)),
        );
        ((l + r) / 2.0).abs() <= STOPPED_MM_S && rot.abs() <= STOPPED_DEG_S
    }

    /// Whether the robot stands and the last two SIPs have the same pose: its motion is
    /// over, not in its last slow ticks (which would leave the next command a timing-dependent
    /// rest).
    fn settled(&self) -> bool {
        self.unchanged && self.stopped()
    }

    /// The contact bits of the last SIP's stall and bumper word.
    fn stall_bits(&self) -> u8 {
        let mut bits = 0;
        if self.sip.left_stalled() {
            bits |= contact::STALL_LEFT;
        }
        if self.sip.right_stalled() {
            bits |= contact::STALL_RIGHT;
        }
        if self.sip.front_bumpers() != 0 {
            bits |= contact::BUMP_FRONT;
        }
        if self.sip.rear_bumpers() != 0 {
            bits |= contact::BUMP_REAR;
        }
        bits
    }

    /// Waits for the next SIP, keeping the watchdog fed.
    fn next_sip(&mut self) -> Result<(), RobotError> {
        let start = Instant::now();
        let silence = self.cycle_wall().mul_f64(SILENCE_CYCLES).max(MIN_SILENCE);
        loop {
            if self.interrupted() {
                self.close();
                return Err(RobotError::Interrupted);
            }
            let refresh = Duration::from_secs_f64(REFRESH_S / self.scale);
            if self.sips_since_sent >= REFRESH_CYCLES || self.last_sent.elapsed() >= refresh {
                self.send(Command::Pulse)?;
            }
            if let Some(Incoming::Sip(_)) = self.poll()? {
                return Ok(());
            }
            if start.elapsed() > silence {
                return Err(RobotError::Silent {
                    place: self.place.clone(),
                    seconds: start.elapsed().as_secs_f64(),
                });
            }
        }
    }

    /// SYNC0, SYNC1, SYNC2 as ARIA does them: a reply out of sequence starts over, a SIP
    /// (a session left open) is answered with CLOSE and the handshake starts over.
    fn handshake(&mut self) -> Result<(), RobotError> {
        let fail = |robot: &ArcosRobot, message: String| RobotError::Handshake {
            place: robot.place.clone(),
            message,
        };
        let mut state = 0u8;
        for _ in 0..SYNC_ATTEMPTS {
            let sync = match state {
                0 => Command::Sync0,
                1 => Command::Sync1,
                _ => Command::Sync2,
            };
            self.send(sync)?;
            let asked = Instant::now();
            let reply = loop {
                if self.interrupted() {
                    return Err(RobotError::Interrupted);
                }
                match self.poll()? {
                    Some(Incoming::Sync(id, identity)) => break Some((id, identity)),
                    Some(Incoming::Sip(_)) => {
                        eprintln!(
                            "arcos: {} is still in a session: closing it and starting over",
                            self.place
                        );
                        self.send(Command::Close)?;
                        let drain = Instant::now();
                        while drain.elapsed() < Duration::from_millis(500) {
                            self.poll()?;
                        }
                        self.previous = None;
                        break None;
                    }
                    Some(Incoming::Other) => {}
                    None if asked.elapsed() > SYNC_WAIT => break None,
                    None => {}
                }
            };
            match reply {
                Some((id, identity)) if id == state => {
                    if let Some([name, class, subclass]) = identity {
                        if class != PIONEER_CLASS {
                            eprintln!(
                                "arcos: {name} is a {class:?}, not a {PIONEER_CLASS:?}: driving it as a P3-AT"
                            );
                        }
                        // ARIA's p3at-sh (and other -sh controllers) count millimetres.
                        if subclass.ends_with("-sh") {
                            self.conv.dist_mm_per_tick = 1.0;
                        } else if subclass != arcos::P3AT_SUBCLASS {
                            eprintln!(
                                "arcos: {name} is a {subclass:?}, not a p3at: its P3-AT conversions are assumed"
                            );
                        }
                        eprintln!(
                            "arcos: connected to {name} ({class} {subclass}) at {}",
                            self.place
                        );
                        self.name = name;
                        self.subclass = subclass;
                        return Ok(());
                    }
                    state += 1;
                    if state > 2 {
                        return Err(fail(
                            self,
                            "SYNC2 answered without the robot's identity".into(),
                        ));
                    }
                }
                _ => state = 0,
            }
        }
        Err(fail(
            self,
            format!(
                "no handshake after {SYNC_ATTEMPTS} SYNC packets: is it an ARCOS robot or simulator?"
            ),
        ))
    }

    /// OPEN and the episode's settings; the odometry frame starts at the first SIP after the
    /// odometry reset is surely in effect.
    fn start(&mut self) -> Result<(), RobotError> {
        std::thread::sleep(self.cycle_wall());
        self.send(Command::Open)?;
        self.send(Command::Config)?;
        self.send(Command::SetO)?;
        self.send(Command::Enable(true))?;
        self.send(Command::Sonar(true))?;
        let deg = |rad: f64| rad.to_degrees().round() as i16;
        self.send(Command::SetA(ACCEL as i16))?;
        self.send(Command::SetA(-(DECEL as i16)))?;
        self.send(Command::SetRa(deg(ROT_ACCEL)))?;
        self.send(Command::SetRa(-deg(ROT_ACCEL)))?;
        self.send(Command::SetRv(deg(MAX_ROT_SPEED)))?;
        self.send(Command::SetV(MAX_SPEED as i16))?;
        self.send(Command::Vel(0))?;
        self.send(Command::RVel(0))?;
        for _ in 0..3 {
            self.next_sip()?;
        }
        let (x, y, _) = self.raw_pose();
        self.origin = (x, y, self.sip.heading);
        let sip = self.sip;
        self.update(&sip);
        Ok(())
    }

    /// Waits for SIPs until `done` says the phase is over (or [`TIMEOUT_CYCLES`]); returns the
    /// cycles it took. `done` sees the robot and the phase's SIP count (from 1).
    fn phase(
        &mut self,
        mut done: impl FnMut(&mut ArcosRobot, u32) -> Result<Step, RobotError>,
    ) -> Result<u32, RobotError> {
        let mut n = 0;
        loop {
            self.next_sip()?;
            n += 1;
            match done(self, n)? {
                Step::Done => return Ok(n),
                Step::Going => {}
            }
            if n >= TIMEOUT_CYCLES {
                self.stats.timeouts += 1;
                return Ok(n);
            }
        }
    }
}

/// A phase's state after a SIP.
enum Step {
    Going,
    Done,
}

/// `a − b` in degrees, wrapped to (−180, 180].
fn wrap_deg(a: f64) -> f64 {
    crate::world::wrap(a.to_radians()).to_degrees()
}

impl Robot for ArcosRobot {
    fn sense(&mut self, seq: u32) -> Result<SensorFrame, RobotError> {
        let pose = self.world.pose();
        let mut f = self.world.sense_virtual(pose, seq);
        let (x, y, _, heading) = self.odometry();
        f.odometry = Odometry {
            x_mm: x.round() as i32,
            y_mm: y.round() as i32,
            heading,
        };
        f.sonar_mm = self.sonar;
        f.battery = Level::from_fraction(self.world.battery_reading());
        f.contact = self.contact;
        Ok(f)
    }

    fn execute(&mut self, cmd: &MotorCommand) -> Result<Executed, RobotError> {
        self.contact = 0;
        let mut seen = 0u8;
        let mut cycles = 0;
        let mut turn_blocked = false;
        // Turn.
        let turn_deg = f64::from(cmd.turn) * 360.0 / 65536.0;
        if turn_deg.abs() >= 0.5 {
            let target = wrap_deg(self.heading_deg() + turn_deg).round();
            let head = Command::Head(target as i16);
            self.send(Command::Vel(0))?;
            self.send(head)?;
            let mut progress = Progress::new(self.heading_deg());
            cycles += self.phase(|r, n| {
                if n > 1 && r.sip.stall_bumpers & (stall::LEFT_MOTOR | stall::RIGHT_MOTOR) != 0 {
                    seen |= r.stall_bits();
                    turn_blocked = true;
                    r.send(Command::RVel(0))?;
                    return Ok(Step::Done);
                }
                let h = r.heading_deg();
                if wrap_deg(h - target).abs() <= HEADING_DONE_DEG && r.settled() {
                    return Ok(Step::Done);
                }
                let moved = wrap_deg(h - progress.last).abs() > 0.05;
                match progress.update(h, moved, r.stopped()) {
                    Stuck::GiveUp => return Ok(Step::Done),
                    Stuck::Retry => {
                        r.stats.head_retries += 1;
                        r.send(head)?;
                    }
                    Stuck::No => {}
                }
                Ok(Step::Going)
            })?;
        }
        // Drive.
        let mut driven = 0.0;
        let mut drive_blocked = false;
        if cmd.forward_mm != 0 && cmd.speed_mm_s > 0 {
            let speed = f64::from(cmd.speed_mm_s).min(MAX_SPEED) as i16;
            let goal = f64::from(cmd.forward_mm);
            let (x0, y0, h0) = self.raw_pose();
            let (s0, c0) = h0.sin_cos();
            self.send(Command::RVel(0))?;
            self.send(Command::SetV(speed))?;
            self.send(Command::Move(cmd.forward_mm))?;
            let mut progress = Progress::new(0.0);
            cycles += self.phase(|r, n| {
                let (x, y, _) = r.raw_pose();
                let d = (x - x0) * c0 + (y - y0) * s0;
                driven = d.abs();
                if n > 1 && r.sip.stall_bumpers & (stall::LEFT_MOTOR | stall::RIGHT_MOTOR) != 0 {
                    seen |= r.stall_bits();
                    drive_blocked = true;
                    r.send(Command::Vel(0))?;
                    return Ok(Step::Done);
                }
                let left = goal - d;
                if left.abs() <= MOVE_DONE_MM && r.settled() {
                    return Ok(Step::Done);
                }
                match progress.update(d, (d - progress.last).abs() > 1.0, r.stopped()) {
                    Stuck::GiveUp => return Ok(Step::Done),
                    Stuck::Retry => {
                        r.stats.move_retries += 1;
                        r.send(Command::SetV(speed))?;
                        r.send(Command::Move(left.round().clamp(-32767.0, 32767.0) as i16))?;
                    }
                    Stuck::No => {}
                }
                Ok(Step::Going)
            })?;
        }
        let collided = turn_blocked || drive_blocked;
        if collided {
            let bumpers = contact::BUMP_FRONT | contact::BUMP_REAR;
            self.contact = seen | contact::STALL_LEFT | contact::STALL_RIGHT;
            if seen & bumpers == 0 {
                self.contact |= if cmd.forward_mm < 0 {
                    contact::BUMP_REAR
                } else {
                    contact::BUMP_FRONT
                };
            }
        }
        let seconds = f64::from(cycles) * SIP_CYCLE_S;
        self.stats.robot_seconds += seconds;
        Ok(Executed {
            collided,
            driven_mm: driven,
            seconds,
        })
    }

    fn world(&self) -> &World {
        &self.world
    }

    fn metrics(&self) -> Vec<(String, f64)> {
        let st = self.stats;
        [
            ("robot_sips", st.sips as f64),
            ("robot_commands_sent", st.commands as f64),
            (
                "robot_frames_dropped",
                f64::from(self.decoder.stats.errors()) + st.bad_packets as f64,
            ),
            (
                "robot_garbage_bytes",
                f64::from(self.decoder.stats.garbage_bytes),
            ),
            ("robot_head_retries", st.head_retries as f64),
            ("robot_move_retries", st.move_retries as f64),
            ("robot_phase_timeouts", st.timeouts as f64),
            ("robot_seconds", st.robot_seconds),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect()
    }
}

impl Drop for ArcosRobot {
    fn drop(&mut self) {
        self.close();
    }
}

fn open_tcp(addr: &str) -> Result<TcpStream, RobotError> {
    let connect = |message: String| RobotError::Connect {
        place: format!("tcp:{addr}"),
        message,
    };
    let addrs: Vec<_> = addr
        .to_socket_addrs()
        .map_err(|e| connect(e.to_string()))?
        .collect();
    let mut last = None;
    for a in addrs {
        match TcpStream::connect_timeout(&a, Duration::from_secs(5)) {
            Ok(stream) => {
                stream.set_nodelay(true)?;
                stream.set_read_timeout(Some(POLL))?;
                stream.set_write_timeout(Some(Duration::from_secs(2)))?;
                return Ok(stream);
            }
            Err(e) => last = Some(e),
        }
    }
    Err(connect(match last {
        Some(e) if e.kind() == io::ErrorKind::ConnectionRefused => format!(
            "{e}: nothing listens there (start MobileSim, AMRISim or host-sim serve; MobileSim's port is 8101)"
        ),
        Some(e) => e.to_string(),
        None => "the address resolves to nothing".into(),
    }))
}

fn open_serial(path: &str, baud: u32) -> Result<Box<dyn Port>, RobotError> {
    let port =
        crate::link::open_serial_port(path, baud, "the robot's cable").map_err(|message| {
            RobotError::Connect {
                place: format!("serial:{path}"),
                message,
            }
        })?;
    Ok(Box::new(port))
}

/// The progress of one motion phase (a turn in degrees, a drive in mm): tells a robot that
/// stands short of its goal from one that moves, and counts the retries.
struct Progress {
    /// Where the robot was when it last made progress.
    last: f64,
    /// SIP cycles since then.
    since: u32,
    retries: u32,
}

/// What [`Progress::update`] found.
enum Stuck {
    /// Moving, or not stopped long enough to tell.
    No,
    /// Stopped for [`STUCK_CYCLES`]: send the command again.
    Retry,
    /// Stuck after [`RETRIES`] retries: the phase ends.
    GiveUp,
}

impl Progress {
    fn new(at: f64) -> Self {
        Progress {
            last: at,
            since: 0,
            retries: 0,
        }
    }

    /// One SIP cycle at `now`; `moved`: whether `now` is progress since [`Progress::last`].
    fn update(&mut self, now: f64, moved: bool, stopped: bool) -> Stuck {
        if moved {
            (self.last, self.since) = (now, 0);
        } else {
            self.since += 1;
        }
        if self.since < STUCK_CYCLES || !stopped {
            return Stuck::No;
        }
        if self.retries >= RETRIES {
            return Stuck::GiveUp;
        }
        self.retries += 1;
        self.since = 0;
        Stuck::Retry
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stopped_robot_is_retried_then_given_up() {
        let mut p = Progress::new(0.0);
        // Moving: never stuck, however long.
        for k in 1..=3 * STUCK_CYCLES {
            assert!(matches!(p.update(k as f64, true, true), Stuck::No));
        }
        // Standing but not yet stopped (decelerating): not stuck either.
        for _ in 0..2 * STUCK_CYCLES {
            assert!(matches!(p.update(30.0, false, false), Stuck::No));
        }
        // Stopped after standing that long: retried at once, then every STUCK_CYCLES
        // cycles, RETRIES times in all; then the phase ends.
        let mut retried_at = Vec::new();
        let mut gave_up_at = None;
        for cycle in 0..10 * STUCK_CYCLES {
            match p.update(30.0, false, true) {
                Stuck::No => {}
                Stuck::Retry => retried_at.push(cycle),
                Stuck::GiveUp => {
                    gave_up_at = Some(cycle);
                    break;
                }
            }
        }
        let expected: Vec<u32> = (0..RETRIES).map(|k| k * STUCK_CYCLES).collect();
        assert_eq!(retried_at, expected);
        assert_eq!(gave_up_at, Some(RETRIES * STUCK_CYCLES));
    }

    #[test]
    fn robot_specs_parse_and_print() {
        assert_eq!("sim".parse::<RobotSpec>(), Ok(RobotSpec::Sim));
        let tcp: RobotSpec = "arcos:tcp:127.0.0.1:8101".parse().unwrap();
        assert_eq!(tcp, RobotSpec::ArcosTcp("127.0.0.1:8101".into()));
        assert_eq!(tcp.to_string(), "arcos:tcp:127.0.0.1:8101");
        assert_eq!(
            "arcos:serial:/dev/ttyS0".parse::<RobotSpec>(),
            Ok(RobotSpec::ArcosSerial {
                path: "/dev/ttyS0".into(),
                baud: DEFAULT_BAUD
            })
        );
        assert_eq!(
            "arcos:serial:/dev/ttyUSB0@115200".parse::<RobotSpec>(),
            Ok(RobotSpec::ArcosSerial {
                path: "/dev/ttyUSB0".into(),
                baud: 115_200
            })
        );
        for bad in [
            "",
            "arcos",
            "arcos:tcp:",
            "arcos:tcp:host",
            "arcos:tcp:host:port",
            "arcos:serial:",
            "arcos:serial:/dev/x@fast",
            "arcos:serial:/dev/x@0",
            "mobilesim",
        ] {
            assert!(bad.parse::<RobotSpec>().is_err(), "{bad:?}");
        }
    }

    #[test]
    fn degrees_wrap() {
        assert!((wrap_deg(190.0) + 170.0).abs() < 1e-9);
        assert!((wrap_deg(-190.0) - 170.0).abs() < 1e-9);
        assert!((wrap_deg(45.0) - 45.0).abs() < 1e-9);
    }
}

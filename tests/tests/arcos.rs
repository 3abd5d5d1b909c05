//! The Pioneer's own protocol (ARCOS) at both ends: `host-sim serve` (the P3-AT world as an
//! ARCOS server, here in a thread on 127.0.0.1 with a free port) driven by a test client
//! written with the `arcos` crate, and `--robot arcos:tcp:…` (the brain driving a robot over
//! ARCOS) against that server.
//!
//! Time is scaled: the server's clock runs 20 (protocol tests) or 100 (the episode) times
//! faster than the wall clock, SIPs and watchdog with it.

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use arcos::units::{self, P3AT};
use arcos::{Command, Decoder, MAX_FRAME_LEN, Packet, ServerPacket, Sip, SyncReply, cmd};
use flybrain_tests::scenario;
use host_sim::arcos_client::{ArcosOptions, ArcosRobot, RobotSpec};
use host_sim::arcos_server::{ArcosServer, ServerOptions, SessionEnd, SessionReport};
use host_sim::link::LinkSpec;
use host_sim::robot::RobotError;
use host_sim::scenario::Scenario;
use host_sim::sim::{Arith, RunError, RunOptions, run, run_on_robot};

/// An empty 6 m × 4 m arena, home in the middle facing east (+x): the east wall is 3 m ahead.
const ARENA: &str = r#"
experiment = "eb-random"
reproduces = "test"
robot_steps = 10

[arena]
width_m = 6.0
height_m = 4.0

[home]
x_m = 3.0
y_m = 2.0
heading_deg = 0.0

[robot]
odometry = "none"
odometry_error = 0.0
battery_start = 0.8
battery_per_m = 0.0
battery_per_step = 0.0
tick_ms = 10.0
"#;

/// Protocol tests' time scale: 1 s of robot time is 50 ms.
const SCALE: f64 = 20.0;

/// A server for `sessions` sessions in a thread; its address and its reports.
fn server(
    s: Scenario,
    time_scale: f64,
    seed: u64,
    sessions: usize,
) -> (SocketAddr, JoinHandle<Vec<SessionReport>>) {
    let server = ArcosServer::bind(
        "127.0.0.1:0",
        s,
        ServerOptions {
            time_scale,
            seed,
            max_sessions: Some(sessions),
        },
    )
    .expect("the server listens");
    let addr = server.local_addr().unwrap();
    let handle = std::thread::spawn(move || server.serve().expect("the server runs"));
    (addr, handle)
}

fn arena() -> Scenario {
    Scenario::parse(ARENA).expect("valid scenario")
}

/// A test client: raw ARCOS over TCP with the `arcos` crate.
struct Client {
    stream: TcpStream,
    decoder: Decoder,
    out: [u8; MAX_FRAME_LEN],
    rx: Vec<u8>,
    /// SIPs since the last command sent.
    quiet: u32,
}

impl Client {
    fn connect(addr: SocketAddr) -> Client {
        let stream = TcpStream::connect(addr).expect("connects");
        stream.set_nodelay(true).unwrap();
        stream
            .set_read_timeout(Some(Duration::from_millis(2)))
            .unwrap();
        Client {
            stream,
            decoder: Decoder::new(),
            out: [0; MAX_FRAME_LEN],
            rx: Vec::new(),
            quiet: 0,
        }
    }

    fn send(&mut self, c: Command) {
        let frame = c.encode(&mut self.out).unwrap();
        self.stream.write_all(frame).unwrap();
        self.quiet = 0;
    }

    fn send_raw(&mut self, bytes: &[u8]) {
        self.stream.write_all(bytes).unwrap();
    }

    /// The next packet (id and data), or None after `timeout`.
    fn packet(&mut self, timeout: Duration) -> Option<(u8, Vec<u8>)> {
        let start = Instant::now();
        loop {
            while !self.rx.is_empty() {
                let byte = self.rx.remove(0);
                if let Some(Ok(p)) = self.decoder.push(byte) {
                    return Some((p.id, p.data.to_vec()));
                }
            }
            if start.elapsed() > timeout {
                return None;
            }
            let mut buf = [0u8; 512];
            match self.stream.read(&mut buf) {
                Ok(0) => return None,
                Ok(n) => self.rx.extend_from_slice(&buf[..n]),
                Err(_) => {}
            }
        }
    }

    /// The next SIP (other packets skipped); with `pulse`, a PULSE every two SIPs so that
    /// the watchdog stays fed.
    fn sip(&mut self, pulse: bool) -> Sip {
        loop {
            let (id, data) = self
                .packet(Duration::from_secs(5))
                .expect("a SIP within 5 s");
            if let Ok(ServerPacket::Sip(sip)) = ServerPacket::decode(Packet::new(id, &data)) {
                self.quiet += 1;
                if pulse && self.quiet >= 2 {
                    self.send(Command::Pulse);
                }
                return sip;
            }
        }
    }

    /// The SIPs of `robot_s` seconds of robot time (one per 100 ms cycle).
    fn sips(&mut self, robot_s: f64, pulse: bool) -> Vec<Sip> {
        (0..(robot_s * 10.0).round() as usize)
            .map(|_| self.sip(pulse))
            .collect()
    }

    /// SYNC0, SYNC1, SYNC2: the robot's name, class and subclass.
    fn handshake(&mut self) -> [String; 3] {
        for (sync, id) in [(Command::Sync0, 0), (Command::Sync1, 1)] {
            self.send(sync);
            let (got, _) = self.packet(Duration::from_secs(2)).expect("a SYNC reply");
            assert_eq!(got, id);
        }
        self.send(Command::Sync2);
        let (id, data) = self
            .packet(Duration::from_secs(2))
            .expect("the SYNC2 reply");
        match SyncReply::decode(Packet::new(id, &data)).expect("a SYNC2 reply") {
            SyncReply::Sync2 {
                name,
                class,
                subclass,
            } => [name.into(), class.into(), subclass.into()],
            other => panic!("{other:?}"),
        }
    }

    /// Handshake and OPEN.
    fn open(addr: SocketAddr) -> Client {
        let mut c = Client::connect(addr);
        c.handshake();
        c.send(Command::Open);
        c
    }
}

fn x_mm(sip: &Sip) -> f32 {
    P3AT.position_to_mm(sip.x)
}

fn heading_deg(sip: &Sip) -> f32 {
    units::angle_units_to_degrees(sip.heading)
}

fn moving(sip: &Sip) -> bool {
    sip.left_vel != 0 || sip.right_vel != 0
}

/// A frame with any id and data.
fn frame(id: u8, data: &[u8]) -> Vec<u8> {
    let mut buf = [0u8; MAX_FRAME_LEN];
    Packet::new(id, data).encode(&mut buf).unwrap().to_vec()
}

#[test]
fn a_client_drives_the_server_through_every_command() {
    let (addr, server) = server(arena(), SCALE, 1, 1);
    let mut c = Client::connect(addr);
    assert_eq!(c.handshake(), ["host-sim", "Pioneer", "p3at"]);
    c.send(Command::Open);

    // SIPs every 100 ms of robot time: 200 a second at a time scale of 20.
    c.sip(true);
    let start = Instant::now();
    let n = c.sips(1.0 * SCALE, true).len();
    let rate = n as f64 / start.elapsed().as_secs_f64();
    println!("SIP rate at time scale {SCALE}: {rate:.0} per second of wall clock");
    assert!(rate > 100.0 && rate < 210.0, "{rate}");

    // CONFIG: the P3-AT's values.
    c.send(Command::Config);
    let config = loop {
        let (id, data) = c.packet(Duration::from_secs(2)).expect("CONFIG");
        if id == arcos::CONFIG_PACKET_ID {
            break data;
        }
    };
    let config = arcos::Config::decode(Packet::new(arcos::CONFIG_PACKET_ID, &config)).unwrap();
    assert_eq!((config.robot_type, config.subtype), ("Pioneer", "p3at"));
    assert_eq!((config.trans_vel_top, config.rot_vel_top), (600, 43));
    assert_eq!((config.watchdog_ms, config.sip_cycle_ms), (2000, 100));
    assert_eq!(config.sonar_count(), 16);

    // The motors start disabled: VEL does nothing.
    c.send(Command::Vel(300));
    let sips = c.sips(1.0, true);
    assert!(sips.iter().all(|s| !s.motors_enabled() && !moving(s)));
    assert!(
        sips.iter()
            .all(|s| s.sonar_enabled() && s.sonar.len() == 16)
    );

    // ENABLE, VEL: both wheels at 300 mm/s after the ramp (1 s at 0.3 m/s²), moving +x.
    c.send(Command::Enable(true));
    c.send(Command::Vel(300));
    let sips = c.sips(1.5, true);
    let last = sips.last().unwrap();
    assert!(last.motors_enabled());
    assert_eq!((last.left_vel, last.right_vel), (300, 300));
    assert!(x_mm(last) > x_mm(&sips[0]) + 100.0, "{last:?}");
    assert!(last.moving && last.rot_vel == Some(0));

    // RVEL 20: turns counter-clockwise, the right wheel faster than the left.
    c.send(Command::Vel(0));
    c.send(Command::RVel(20));
    let sips = c.sips(1.5, true);
    let last = sips.last().unwrap();
    assert_eq!(last.rot_vel, Some(200));
    assert!(last.right_vel > last.left_vel);
    assert!(heading_deg(last) > heading_deg(&sips[0]) + 10.0);

    // STOP, then SETO: the odometry is back at 0, 0, 0.
    c.send(Command::Stop);
    c.sips(1.0, true);
    c.send(Command::SetO);
    let sips = c.sips(0.3, true);
    let last = sips.last().unwrap();
    assert_eq!((last.x, last.y, last.heading), (0, 0, 0));

    // VEL2: the same speed on both wheels drives straight.
    c.send(Command::Vel2 { left: 5, right: 5 });
    let sips = c.sips(1.0, true);
    let last = sips.last().unwrap();
    assert_eq!((last.left_vel, last.right_vel), (100, 100));

    // The watchdog: no command for 2 s stops the robot.
    c.send(Command::Vel(300));
    assert!(moving(c.sips(1.0, false).last().unwrap()));
    let sips = c.sips(2.0 + 1.0, false);
    assert!(moving(&sips[5]), "still moving 1.5 s into the silence");
    assert!(!moving(sips.last().unwrap()), "stopped by the watchdog");
    // ...and the next command is obeyed again.
    c.send(Command::Vel(300));
    assert!(moving(c.sips(1.0, true).last().unwrap()));

    // ESTOP: standing in the next SIP or the one after.
    c.send(Command::EStop);
    let sips = c.sips(0.2, true);
    assert!(!moving(&sips[1]), "{:?}", sips[1]);

    // HEAD, then MOVE: position modes.
    c.send(Command::Head(90));
    let sips = c.sips(4.0, true);
    let last = sips.last().unwrap();
    assert!((heading_deg(last) - 90.0).abs() < 0.2, "{last:?}");
    assert!(!moving(last));
    let y0 = P3AT.position_to_mm(last.y);
    c.send(Command::Move(500));
    let last = *c.sips(4.0, true).last().unwrap();
    let dy = P3AT.position_to_mm(last.y) - y0;
    assert!((dy - 500.0).abs() < 2.0, "moved {dy} mm");

    // Into the east wall: the stall bits appear and the robot stands there.
    c.send(Command::Head(0));
    c.sips(4.0, true);
    c.send(Command::Vel(600));
    let sips = c.sips(8.0, true);
    let stalled: Vec<&Sip> = sips
        .iter()
        .filter(|s| s.left_stalled() && s.right_stalled())
        .collect();
    assert!(stalled.len() > 10, "{} SIPs stalled", stalled.len());
    // Pushing, it gets nowhere.
    let (first, last) = (stalled[0], stalled[stalled.len() - 1]);
    let crept =
        units::position_delta(first.x, last.x).abs() + units::position_delta(first.y, last.y).abs();
    assert!(crept < 20, "{crept} ticks");
    // The front sonars see the wall close.
    let near = last
        .sonar
        .iter()
        .filter(|r| r.index < 8)
        .map(|r| r.range)
        .min();
    assert!(near.is_some_and(|r| r < 500), "{:?}", last.sonar);
    // Backing off clears them.
    c.send(Command::Vel(-200));
    let last = *c.sips(1.5, true).last().unwrap();
    assert_eq!(last.stall_bumpers, 0);
    c.send(Command::Vel(0));

    // SONAR off and on.
    c.send(Command::Sonar(false));
    let last = *c.sips(0.3, true).last().unwrap();
    assert!(last.sonar.is_empty() && !last.sonar_enabled());
    c.send(Command::Sonar(true));
    let last = *c.sips(0.3, true).last().unwrap();
    assert_eq!(last.sonar.len(), 16);

    // ENABLE 0: the flag goes, motion is ignored.
    c.send(Command::Enable(false));
    c.send(Command::Vel(300));
    let last = *c.sips(1.0, true).last().unwrap();
    assert!(!last.motors_enabled() && !moving(&last));

    c.send(Command::Close);
    let reports = server.join().unwrap();
    let r = &reports[0];
    println!("{r:?}");
    assert_eq!(r.end, SessionEnd::Close);
    assert!(r.handshake && r.opened);
    assert_eq!(r.watchdog_stops, 1);
    assert!(r.stall_sips > 10);
    assert_eq!(r.bad_input(), 0);
    assert!(r.ignored_while_disabled >= 2);
}

#[test]
fn bad_input_is_counted_and_the_session_goes_on() {
    let (addr, server) = server(arena(), SCALE, 1, 1);
    let mut c = Client::connect(addr);
    // Garbage before the handshake.
    c.send_raw(&[0x00, 0x13, 0x37, 0xFA, 0x00]);
    assert_eq!(c.handshake()[2], "p3at");
    c.send(Command::Open);
    c.sip(true);

    let mut vel = frame(cmd::VEL, &[arcos::arg_type::POSITIVE_INT, 0x2C, 0x01]);
    let last = vel.len() - 1;
    vel[last] ^= 0x55;
    c.send_raw(&vel); // wrong checksum
    c.send_raw(&frame(200, &[])); // unknown command
    c.send_raw(&[0xFA, 0xFB, 0xF0, 1, 2, 3]); // byte count over 200
    c.send_raw(&[0xFA, 0xFB, 0x01]); // byte count under 3
    c.send_raw(&frame(cmd::VEL, &[arcos::arg_type::STRING, 1, b'x'])); // a string for VEL
    c.send_raw(&frame(cmd::VEL, &[0x77, 1, 0])); // no such argument type
    c.send_raw(&[0x42; 50]); // garbage
    c.send_raw(&frame(
        cmd::BUMPSTALL,
        &[arcos::arg_type::POSITIVE_INT, 0, 0],
    )); // ignored

    // Still in session: the robot obeys.
    c.send(Command::Enable(true));
    c.send(Command::Vel(200));
    let sips = c.sips(1.5, true);
    assert_eq!(sips.last().unwrap().left_vel, 200);
    c.send(Command::Close);

    let r = &server.join().unwrap()[0];
    println!("{r:?}");
    assert_eq!(r.end, SessionEnd::Close);
    assert_eq!(r.decoder.bad_checksum, 1);
    assert_eq!(r.decoder.oversize, 1);
    assert_eq!(r.decoder.short_count, 1);
    assert!(r.decoder.garbage_bytes >= 53, "{:?}", r.decoder);
    assert_eq!(r.unknown_commands, 1);
    assert_eq!(r.bad_arguments, 2);
    assert_eq!(r.ignored_commands, 1);
}

/// A small deterministic byte generator (xorshift64*).
struct Bytes(u64);

impl Bytes {
    fn next(&mut self) -> u8 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 56) as u8
    }
}

#[test]
fn arbitrary_bytes_never_stop_the_server() {
    let (addr, server) = server(arena(), SCALE, 1, 5);
    let mut noise = Bytes(0x9E37_79B9_7F4A_7C15);
    for session in 0..4 {
        let mut c = Client::connect(addr);
        if session % 2 == 1 {
            c.handshake();
            c.send(Command::Open);
        }
        // Random bytes, with headers sprinkled in so that frames of every kind start.
        let mut bytes: Vec<u8> = (0..20_000).map(|_| noise.next()).collect();
        for i in (0..bytes.len() - 2).step_by(37) {
            bytes[i] = 0xFA;
            bytes[i + 1] = 0xFB;
        }
        // The server may end the session (a random CLOSE): then writing fails, which is fine.
        let _ = c.stream.write_all(&bytes);
        // Done writing: the server reads to the end and closes.
        let _ = c.stream.shutdown(std::net::Shutdown::Write);
        let start = Instant::now();
        let mut buf = [0u8; 4096];
        while start.elapsed() < Duration::from_secs(5) {
            match c.stream.read(&mut buf) {
                Ok(0) => break,
                Ok(_) => {}
                Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {}
                Err(e) if e.kind() == std::io::ErrorKind::TimedOut => {}
                Err(_) => break,
            }
        }
    }
    // And then a proper client is served.
    let mut c = Client::connect(addr);
    assert_eq!(c.handshake()[0], "host-sim");
    c.send(Command::Open);
    c.sip(true);
    c.send(Command::Close);
    let reports = server.join().expect("the server did not panic");
    assert_eq!(reports.len(), 5);
    for r in &reports[..4] {
        println!("{:?}: {} bad input, {:?}", r.end, r.bad_input(), r.decoder);
        assert!(r.bad_input() > 0);
    }
    assert_eq!(reports[4].end, SessionEnd::Close);
}

#[test]
fn clients_in_turn_each_get_a_fresh_robot_and_one_at_a_time() {
    let (addr, server) = server(arena(), SCALE, 1, 2);
    let mut first = Client::open(addr);
    first.send(Command::Enable(true));
    first.send(Command::Vel(400));
    let moved = *first.sips(2.0, true).last().unwrap();
    assert!(x_mm(&moved) > 300.0);
    first.send(Command::Close);

    let mut second = Client::open(addr);
    let fresh = second.sip(true);
    assert_eq!((fresh.x, fresh.y, fresh.heading), (0, 0, 0));
    assert!(!fresh.motors_enabled() && !moving(&fresh));
    // A third client while the second is served: closed at once.
    let mut third = TcpStream::connect(addr).unwrap();
    third
        .set_read_timeout(Some(Duration::from_secs(2)))
        .unwrap();
    let mut buf = [0u8; 16];
    let got = third.read(&mut buf);
    assert!(matches!(got, Ok(0) | Err(_)), "{got:?}");
    second.sip(true);
    second.send(Command::Close);

    let reports = server.join().unwrap();
    assert_eq!(reports.len(), 2);
    assert!(reports.iter().all(|r| r.end == SessionEnd::Close));
    assert_eq!(reports[1].refused_clients, 1);
}

#[test]
fn the_client_names_a_robot_that_is_not_there() {
    let free = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = free.local_addr().unwrap();
    drop(free);
    let spec: RobotSpec = format!("arcos:tcp:{addr}").parse().unwrap();
    let e = ArcosRobot::connect(&spec, &arena(), 1, ArcosOptions::default())
        .err()
        .expect("nothing listens");
    let msg = e.to_string();
    assert!(matches!(e, RobotError::Connect { .. }), "{msg}");
    assert!(
        msg.contains(&addr.to_string()) && msg.contains("MobileSim"),
        "{msg}"
    );

    // A peer that hangs up at once.
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = listener.local_addr().unwrap();
    let peer = std::thread::spawn(move || drop(listener.accept()));
    let spec: RobotSpec = format!("arcos:tcp:{addr}").parse().unwrap();
    let e = ArcosRobot::connect(&spec, &arena(), 1, ArcosOptions::default())
        .err()
        .expect("hung up");
    assert!(matches!(e, RobotError::Io(_)), "{e}");
    peer.join().unwrap();
}

#[test]
fn ctrl_c_stops_the_robot_and_closes_the_connection() {
    let s = scenario("mb");
    let (addr, server) = server(s.clone(), 50.0, 1, 1);
    let interrupt = Arc::new(AtomicBool::new(false));
    let spec = RobotSpec::ArcosTcp(addr.to_string());
    let mut robot = ArcosRobot::connect(
        &spec,
        &s,
        1,
        ArcosOptions {
            time_scale: 50.0,
            interrupt: Some(Arc::clone(&interrupt)),
        },
    )
    .unwrap();
    let flag = Arc::clone(&interrupt);
    std::thread::spawn(move || {
        std::thread::sleep(Duration::from_millis(500));
        flag.store(true, Ordering::Relaxed);
    });
    let opts = RunOptions {
        seed: 1,
        arith: Arith::Fixed,
        neurons: false,
    };
    let e = run_on_robot(&s, opts, &LinkSpec::InProcess, &mut robot).expect_err("interrupted");
    assert!(matches!(e, RunError::Robot(RobotError::Interrupted)), "{e}");
    let r = &server.join().unwrap()[0];
    assert_eq!(r.end, SessionEnd::Close);
}

/// The mb episode on `host-sim serve` through `--robot arcos:tcp:…` and on the internal
/// robot, same scenario and seed.
///
/// Exact equality of the two episodes is impossible, and not asked: over ARCOS a turn is a
/// HEAD of whole degrees (the first turn, 156.38°, becomes 156°), the pose comes back in
/// ticks of 0.465 mm and 0.088°, and the pose recorded (and the one the virtual sensors are
/// computed at) is the reported odometry, not the server's true pose; the paths part after
/// a few robot steps. What is compared:
/// - the first robot step is the same (same frame, same brain state digest, same command),
///   and for the first three steps the recorded poses are within 30 mm of the internal ones;
/// - the episode completes: all 450 robot steps;
/// - every SIP is decoded: no frame dropped, no garbage, on either side; the server sent a
///   SIP in at least half of its 100 ms cycles (98–99 % when the host is not busy);
/// - the path stays in the arena, and the MB learns Odor1 → escape on both robots;
/// - if the run was undisturbed (no watchdog stop, no retry — a host too busy to answer for
///   2 s of robot time, 20 ms here, makes one), the outcomes are the internal robot's: over
///   ARCOS the loop is deterministic (position modes end on the tick they end on; the client
///   waits for two equal SIPs), so for this seed they are reproducibly equal; a disturbed run
///   may take another path, and only the checks above are made.
#[test]
fn an_mb_episode_over_arcos_completes_and_learns_as_in_process() {
    const LOOPBACK_SCALE: f64 = 100.0;
    let s = scenario("mb");
    let seed = 1;
    let (addr, server) = server(s.clone(), LOOPBACK_SCALE, seed, 1);
    let spec: RobotSpec = format!("arcos:tcp:{addr}").parse().unwrap();
    let start = Instant::now();
    let mut robot = ArcosRobot::connect(
        &spec,
        &s,
        seed,
        ArcosOptions {
            time_scale: LOOPBACK_SCALE,
            interrupt: None,
        },
    )
    .unwrap();
    assert_eq!(robot.identity(), ("host-sim", "p3at"));
    let opts = RunOptions {
        seed,
        arith: Arith::Fixed,
        neurons: false,
    };
    let ep = run_on_robot(&s, opts, &LinkSpec::InProcess, &mut robot).unwrap();
    robot.close();
    drop(robot);
    let wall = start.elapsed();
    let report = server.join().unwrap().remove(0);
    let internal = run(&s, opts);
    let m = &ep.summary.metrics;
    println!(
        "mb over ARCOS at time scale {LOOPBACK_SCALE}: {} robot steps in {wall:.1?}, {:.0} s of robot time; {} SIPs, {} skipped; {} watchdog stops, {} HEAD and {} MOVE retries",
        ep.summary.robot_steps,
        report.sim_seconds,
        report.sips,
        report.sips_skipped,
        report.watchdog_stops,
        m["robot_head_retries"],
        m["robot_move_retries"]
    );
    println!("over ARCOS: {:?}", ep.summary.outcomes);
    println!("in-process: {:?}", internal.summary.outcomes);

    let (a, b) = (&ep.recording.steps, &internal.recording.steps);
    assert_eq!(a[0].digest, b[0].digest);
    assert_eq!(
        (a[0].turn_deg, a[0].forward_mm),
        (b[0].turn_deg, b[0].forward_mm)
    );
    for (x, y) in a.iter().zip(b).take(3) {
        let d = (x.true_x_mm - y.true_x_mm).hypot(x.true_y_mm - y.true_y_mm);
        assert!(d < 30.0, "robot step {}: {d:.1} mm apart", x.step);
    }

    assert_eq!(ep.summary.robot_steps, s.robot_steps);
    assert_eq!(m["robot_frames_dropped"], 0.0);
    assert_eq!(m["robot_garbage_bytes"], 0.0);
    assert_eq!(report.bad_input(), 0);
    assert_eq!(report.end, SessionEnd::Close);
    let cycles = report.sim_seconds / 0.1;
    assert!(report.sips as f64 > 0.5 * cycles, "{report:?}");

    let (w, h) = (s.arena.width_m * 1000.0, s.arena.height_m * 1000.0);
    assert!(
        a.iter()
            .all(|r| (0.0..=w).contains(&r.true_x_mm) && (0.0..=h).contains(&r.true_y_mm))
    );
    assert!(ep.summary.outcomes["odor1_escape_learned"]);
    assert!(internal.summary.outcomes["odor1_escape_learned"]);

    let undisturbed = report.watchdog_stops == 0
        && m["robot_head_retries"] == 0.0
        && m["robot_move_retries"] == 0.0
        && m["robot_phase_timeouts"] == 0.0;
    if undisturbed {
        assert_eq!(ep.summary.outcomes, internal.summary.outcomes);
    } else {
        println!("disturbed run: outcomes not compared");
    }
}

//! Every link to a brain outside the process: the firmware over a TCP port and over a serial
//! port (a pseudo-terminal), episodes through a line that spoils frames on purpose, and the
//! one-line errors of a line that cannot work.
//!
//! The firmware tests need `qemu-system-arm` and the image (see `firmware.rs`).

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use flybrain_tests::{assert_same_as_in_process, firmware_prerequisites, scenario};
use hil_protocol::{CoreMsg, FrameDecoder, HostMsg, Preset, encode};
use host_sim::link::{
    FaultConfig, FaultKind, FaultyTransport, FramedLink, Link, LinkError, LinkSpec, QemuLink,
    RetryPolicy, default_image, open_serial, open_tcp,
};
use host_sim::sim::{checked_preset, run_linked, run_on_link};

/// QEMU with the firmware and its UART on `serial` (a `-serial` argument); killed on drop.
struct Qemu(Child);

impl Qemu {
    fn start(serial: &str) -> Qemu {
        let child = Command::new("qemu-system-arm")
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
                "-serial",
                serial,
                "-kernel",
            ])
            .arg(default_image())
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("qemu-system-arm starts");
        Qemu(child)
    }
}

impl Drop for Qemu {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .expect("a free port")
}

#[test]
fn an_episode_over_tcp_is_the_in_process_one() {
    if !firmware_prerequisites() {
        return;
    }
    let port = free_port();
    let _qemu = Qemu::start(&format!(
        "tcp:127.0.0.1:{port},server=on,wait=on,nodelay=on"
    ));
    let spec: LinkSpec = format!("tcp:127.0.0.1:{port}").parse().unwrap();
    let s = scenario("mb");
    // QEMU listens once it has started: retry the connection for a while.
    let start = Instant::now();
    let ep = loop {
        match run_on_link(&s, 3, &spec) {
            Err(LinkError::Connect { .. }) if start.elapsed() < Duration::from_secs(10) => {
                std::thread::sleep(Duration::from_millis(50));
            }
            other => break other.unwrap_or_else(|e| panic!("{e}")),
        }
    };
    assert_same_as_in_process(&s, 3, &ep);
}

#[test]
fn an_episode_over_a_serial_port_is_the_in_process_one() {
    if !firmware_prerequisites() {
        return;
    }
    let mut qemu = Qemu::start("pty");
    // QEMU names the pseudo-terminal on its stdout: "char device redirected to /dev/pts/N".
    let stdout = qemu.0.stdout.take().expect("piped");
    let mut line = String::new();
    BufReader::new(stdout)
        .read_line(&mut line)
        .expect("QEMU says where the pty is");
    let pty = line
        .split_whitespace()
        .find(|w| w.starts_with("/dev/"))
        .unwrap_or_else(|| panic!("no pty in {line:?}"))
        .to_string();
    let s = scenario("rescue");
    let spec: LinkSpec = format!("serial:{pty}@115200").parse().unwrap();
    let ep = run_on_link(&s, 5, &spec).unwrap_or_else(|e| panic!("{e}"));
    assert_same_as_in_process(&s, 5, &ep);
}

/// An mb episode on the firmware through a line with seeded faults in one direction.
fn faulty_episode(to_core: bool, seed: u64) {
    let s = scenario("mb");
    let cfg = FaultConfig {
        seed,
        to_core: if to_core { 0.06 } else { 0.0 },
        to_host: if to_core { 0.0 } else { 0.06 },
        kinds: FaultKind::ALL.to_vec(),
    };
    // A robot step takes about a millisecond on QEMU: a lost answer is declared after half a
    // second, far beyond any honest delay, so every retry is one a fault caused.
    let policy = RetryPolicy {
        answer_timeout: Duration::from_millis(500),
        attempts: 4,
        ..RetryPolicy::QEMU
    };
    let preset = checked_preset(&s).unwrap();
    let mut link = QemuLink::start_with(&default_image(), preset, seed, policy, None, |u| {
        FaultyTransport::new(u, cfg)
    })
    .unwrap_or_else(|e| panic!("{e}"));
    let ep = run_linked(&s, seed, &mut link).unwrap_or_else(|e| panic!("{e}"));
    // The episode completed, and no spoiled frame was accepted: every robot step's digest
    // and command is the in-process brain's.
    assert_same_as_in_process(&s, seed, &ep);

    let faults = link.framed().transport().counts();
    let stats = link.stats();
    let n = |k| faults.get(to_core, k) as u64;
    println!(
        "faults to the {}: {faults:?}\nlink: {stats:?}",
        if to_core { "core" } else { "host" }
    );
    assert!(
        faults.total() >= 10,
        "too few faults to show anything: {faults:?}"
    );
    for k in FaultKind::ALL {
        assert!(n(k) > 0, "no {k:?} fault injected: {faults:?}");
    }
    // Every fault is accounted for (the table in host_sim::link::fault).
    let spoiled = n(FaultKind::Corrupt) + n(FaultKind::Truncate) + n(FaultKind::Garbage);
    let (seen_by_core, seen_by_host) = if to_core { (spoiled, 0) } else { (0, spoiled) };
    assert_eq!(stats.rejected_by_core, seen_by_core, "{stats:?}");
    assert_eq!(u64::from(stats.decoded.errors()), seen_by_host, "{stats:?}");
    assert_eq!(
        stats.retries,
        n(FaultKind::Drop) + n(FaultKind::Corrupt) + n(FaultKind::Truncate),
        "{stats:?}"
    );
    assert_eq!(stats.stale, n(FaultKind::Duplicate), "{stats:?}");
}

#[test]
fn faults_on_the_way_to_the_core_are_survived_and_accounted_for() {
    if !firmware_prerequisites() {
        return;
    }
    faulty_episode(true, 11);
}

#[test]
fn faults_on_the_way_to_the_host_are_survived_and_accounted_for() {
    if !firmware_prerequisites() {
        return;
    }
    faulty_episode(false, 12);
}

#[test]
fn a_missing_image_says_how_to_build_it() {
    let e = LinkSpec::Qemu("/nonexistent/flybrain-firmware".into())
        .open(Preset::Rescue, 1)
        .err()
        .expect("no image, no link");
    let msg = e.to_string();
    assert!(msg.contains("/nonexistent/flybrain-firmware"), "{msg}");
    assert!(msg.contains("cargo xtask firmware"), "{msg}");
}

#[test]
fn a_port_nobody_listens_on_is_named_with_what_to_start() {
    let port = free_port();
    let e = open_tcp(&format!("127.0.0.1:{port}"), Preset::Rescue, 1)
        .err()
        .expect("nothing listens");
    let msg = e.to_string();
    assert!(msg.contains(&format!("tcp:127.0.0.1:{port}")), "{msg}");
    assert!(msg.contains("nothing listens"), "{msg}");
}

#[test]
fn a_missing_serial_port_is_named() {
    let e = open_serial("/dev/flybrain-no-such-port", 115_200, Preset::Rescue, 1)
        .err()
        .expect("no such port");
    let msg = e.to_string();
    assert!(msg.contains("serial:/dev/flybrain-no-such-port"), "{msg}");
    assert!(
        msg.contains("no such port (is the board plugged in?"),
        "{msg}"
    );
    // A file that is not a serial port says which device was meant.
    let e = open_serial("/dev/null", 115_200, Preset::Rescue, 1)
        .err()
        .expect("not a serial port");
    let msg = e.to_string();
    assert!(
        msg.contains("is /dev/null the serial port of the board?"),
        "{msg}"
    );
}

/// A fake core on a TCP port that answers each `Hello` with `answer` (or never, with
/// `None`).
fn fake_core(answer: Option<CoreMsg>) -> (String, std::thread::JoinHandle<()>) {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = listener.local_addr().unwrap().to_string();
    let handle = std::thread::spawn(move || {
        let (mut stream, _) = listener.accept().unwrap();
        stream
            .set_read_timeout(Some(Duration::from_secs(5)))
            .unwrap();
        let mut decoder = FrameDecoder::new();
        let mut byte = [0u8; 1];
        let mut buf = [0u8; hil_protocol::MAX_FRAME];
        while let Ok(1) = stream.read(&mut byte) {
            if let Some(Ok(HostMsg::Hello { .. })) = decoder.push::<HostMsg>(byte[0]) {
                if let Some(a) = &answer {
                    let frame = encode(a, &mut buf).unwrap();
                    let _ = stream.write_all(frame);
                }
            }
        }
    });
    (addr, handle)
}

#[test]
fn a_core_of_another_protocol_version_is_refused_naming_both() {
    let (addr, core) = fake_core(Some(CoreMsg::HelloAck {
        protocol: 99,
        schema: 0x1234,
        build_id: 0,
        max_frame: 661,
        max_detections: 8,
        failsafe_ms: 500,
    }));
    let e = open_tcp(&addr, Preset::Rescue, 1).err().expect("refused");
    let msg = e.to_string();
    assert!(matches!(e, LinkError::Handshake(_)), "{msg}");
    assert!(msg.contains("99"), "{msg}");
    assert!(
        msg.contains(&hil_protocol::PROTOCOL_VERSION.to_string()),
        "{msg}"
    );
    assert!(msg.contains("cargo xtask firmware"), "{msg}");
    core.join().unwrap();
}

#[test]
fn a_silent_core_is_named_after_every_attempt() {
    let (addr, core) = fake_core(None);
    let stream = TcpStream::connect(&addr).unwrap();
    stream.set_read_timeout(Some(host_sim::link::POLL)).unwrap();
    let policy = RetryPolicy {
        answer_timeout: Duration::from_millis(100),
        attempts: 3,
        ..RetryPolicy::LINE
    };
    let start = Instant::now();
    let e = FramedLink::open(stream, format!("tcp:{addr}"), policy, Preset::Rescue, 1)
        .err()
        .expect("silent");
    let waited = start.elapsed();
    let msg = e.to_string();
    assert!(matches!(e, LinkError::Silent { attempts: 3, .. }), "{msg}");
    assert!(msg.contains(&addr) && msg.contains("Hello"), "{msg}");
    assert!(msg.contains("on this port, at this baud rate?"), "{msg}");
    // Three attempts of 100 ms each, no more, no less.
    assert!(waited >= Duration::from_millis(300), "{waited:?}");
    assert!(waited < Duration::from_secs(3), "{waited:?}");
    drop(e);
    core.join().unwrap();
}

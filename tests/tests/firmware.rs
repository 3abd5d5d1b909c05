//! The same brain on the firmware under QEMU and in this process: identical state digests at
//! every robot step, for whole scenario episodes.
//!
//! Needs `qemu-system-arm` and the firmware images (`cargo xtask firmware`). `cargo xtask test`
//! builds the images first and sets `FLYBRAIN_REQUIRE_QEMU=1`, which turns a missing
//! prerequisite into a failure; a plain `cargo test` without them says so and passes.

use std::path::Path;
use std::time::{Duration, Instant};

use brain_core::io::SONARS;
use brain_core::{Brain, BrainConfig, Fixed, Level, SensorFrame};
use flybrain_tests::{assert_firmware_episode, firmware_prerequisites, scenario};
use hil_protocol::{
    CoreMsg, FAILSAFE_TIMEOUT_MS, MAX_FRAME, Preset, StopReason, encode, stop_frame,
};
use host_sim::firmware_log::{FirmwareLog, decode_files};
use host_sim::link::{Link, LinkSpec, QemuLink, bsn_image, default_image};
use host_sim::sim::run_on_firmware_logged;

fn check(name: &str, seed: u64, image: &Path) {
    let link = LinkSpec::Qemu(image.to_path_buf());
    assert_firmware_episode(name, seed, &link, "the LM3S6965 image");
}

#[test]
fn mb_fb_color_rescue_and_bsn_episodes_are_bit_identical_on_the_firmware() {
    if !firmware_prerequisites() {
        return;
    }
    check("mb", 1, &default_image());
    check("fb-color", 1, &default_image());
    check("rescue", 1, &default_image());
    check("bsn", 2, &bsn_image());
}

/// A plain sensor frame: nothing in view, a full battery, the sonar clear.
fn frame(seq: u32) -> SensorFrame {
    SensorFrame {
        seq,
        battery: Level(10_000),
        sonar_mm: [5_000; SONARS],
        odor: [Level((seq * 400 % 10_000) as u16), Level(0)],
        ..SensorFrame::default()
    }
}

/// The firmware answers `frame(seq)` exactly as the in-process twin does.
fn step_both(link: &mut QemuLink, twin: &mut Brain<Fixed, 2>, seq: u32) {
    let (command, telemetry) = link.step(&frame(seq)).expect("a Command");
    let local = twin.step(&frame(seq));
    assert_eq!(
        telemetry.digest, local.telemetry.digest,
        "digest at seq {seq}"
    );
    assert_eq!(command, local.command, "command at seq {seq}");
}

/// How much earlier than the timeout the host may see the stop: the host starts its clock
/// when the `Command` arrives, a little after the firmware started its own (after sending
/// it), and the firmware's clock ticks in whole milliseconds.
const EARLY_SLACK: Duration = Duration::from_millis(25);
/// How much later: QEMU's clock follows the host's, but with two cores shared by the test
/// threads, the other tests' QEMUs and cargo, the QEMU thread that delivers the stop and
/// the test thread that reads it can each wait for a core (tens of ms under load). 250 ms
/// keeps the check meaningful (half the timeout) without flaking on a busy machine.
const LATE_MARGIN: Duration = Duration::from_millis(250);

/// Sends a few sensor frames, goes silent and waits for the stop; returns how long it took.
fn silence_until_stop(link: &mut QemuLink) -> Duration {
    let timeout = link.failsafe_timeout();
    let silent = Instant::now();
    let msg = link.wait_for(timeout + LATE_MARGIN).expect("the UART");
    let waited = silent.elapsed();
    assert_eq!(
        msg,
        Some(CoreMsg::Stop(StopReason::SensorTimeout)),
        "the next message after {waited:?} of silence"
    );
    assert!(
        waited + EARLY_SLACK >= timeout && waited <= timeout + LATE_MARGIN,
        "stop after {waited:?}, timeout {timeout:?}"
    );
    // Once: nothing more however long the host stays silent.
    assert_eq!(link.wait_for(2 * timeout).expect("the UART"), None);
    waited
}

#[test]
fn the_firmware_stops_once_when_the_sensors_stop_and_the_episode_goes_on() {
    if !firmware_prerequisites() {
        return;
    }
    let seed = 3;
    let dir = scratch_dir("failsafe");
    let raw = dir.join("firmware.defmt");
    let mut link =
        QemuLink::start_logged(&default_image(), Preset::Rescue, seed, Some(&raw)).expect("QEMU");
    assert_eq!(
        link.failsafe_timeout(),
        Duration::from_millis(FAILSAFE_TIMEOUT_MS.into()),
        "the HelloAck carries the firmware's timeout"
    );
    // Configured but not stepped yet: disarmed.
    assert_eq!(link.wait_for(link.failsafe_timeout() * 2).unwrap(), None);

    let mut twin = Brain::<Fixed, 2>::new(&BrainConfig::rescue(), seed);
    for seq in 0..5 {
        step_both(&mut link, &mut twin, seq);
    }
    let first = silence_until_stop(&mut link);
    assert_eq!(link.stops(), [StopReason::SensorTimeout]);

    // The brain kept its state: the episode continues where it was.
    for seq in 5..10 {
        step_both(&mut link, &mut twin, seq);
    }
    assert_eq!(link.stops().len(), 1, "no stop while the sensors come");

    // And the next sensors re-armed the fail-safe.
    let second = silence_until_stop(&mut link);
    assert_eq!(
        link.stops(),
        [StopReason::SensorTimeout, StopReason::SensorTimeout]
    );
    step_both(&mut link, &mut twin, 10);
    println!(
        "fail-safe: timeout {:?}; stops seen by the host after {first:?} and {second:?} of silence",
        link.failsafe_timeout()
    );

    // The firmware logged each stop and each resumption.
    drop(link);
    let log = read_log(&raw, &default_image());
    let count = |text: &str| log.lines.iter().filter(|l| l.contains(text)).count();
    assert_eq!(count("WARN fail-safe: no sensors for 50"), 2, "{log:#?}");
    assert_eq!(count("INFO fail-safe: sensors again"), 2, "{log:#?}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A fresh directory for one test's files.
fn scratch_dir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("flybrain-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("a scratch directory");
    dir
}

/// The decoded firmware log: every frame whole.
fn read_log(raw: &Path, image: &Path) -> FirmwareLog {
    let log = decode_files(image, raw).expect("the firmware log decodes");
    assert_eq!((log.malformed, log.trailing_bytes), (0, 0), "{log:#?}");
    log
}

#[test]
fn the_firmware_log_of_a_short_episode_decodes_with_boot_and_configure() {
    if !firmware_prerequisites() {
        return;
    }
    let dir = scratch_dir("log");
    let raw = dir.join("firmware.defmt");
    let ep = run_on_firmware_logged(&scenario("bsn"), 2, &bsn_image(), Some(&raw))
        .expect("the bsn episode on the firmware");
    assert_eq!(
        ep.summary.outcomes.get("firmware_bit_identical"),
        Some(&true)
    );
    let log = read_log(&raw, &bsn_image());
    for line in &log.lines {
        println!("firmware log: {line}");
    }
    // "0.000 INFO boot: flybrain firmware 0.1.0, protocol 2, build 0x…"
    let boot = format!(
        "INFO boot: flybrain firmware {}, protocol {}, build 0x",
        env!("CARGO_PKG_VERSION"),
        hil_protocol::PROTOCOL_VERSION
    );
    assert!(log.lines[0].contains(&boot), "{log:#?}");
    let hello = format!(
        "INFO hello: protocol {}, schema ",
        hil_protocol::PROTOCOL_VERSION
    );
    assert!(
        log.lines[1].contains(&hello) && log.lines[1].ends_with(": ok"),
        "{log:#?}"
    );
    assert!(
        log.lines[2].ends_with("INFO configure: preset BsnTest, seed 2"),
        "{log:#?}"
    );
    // A healthy episode logs nothing else: no stop, no bad frame, one line per event.
    assert_eq!(log.lines.len(), 3, "{log:#?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_panic_handlers_frame_is_the_encoded_stop_panic() {
    // What the firmware's panic handler writes on the UART (`board::panic_stop`).
    let mut buf = [0u8; MAX_FRAME];
    let encoded = encode(&CoreMsg::Stop(StopReason::Panic), &mut buf).unwrap();
    assert_eq!(stop_frame(StopReason::Panic).as_slice(), encoded);
    // And the image carries exactly these bytes (the handler writes the constant as it is).
    if let Ok(elf) = std::fs::read(default_image()) {
        let found = elf.windows(encoded.len()).filter(|w| *w == encoded).count();
        assert!(
            found >= 1,
            "Stop(Panic) frame not found in the firmware image"
        );
    }
}

//! Project chores, run as `cargo xtask <command>` (an alias in `.cargo/config.toml`).
//!
//! - `test`: everything CI checks — formatting, clippy, the workspace tests in debug *and*
//!   release (`fixed` checks overflow only in debug), `brain-core` and `hil-protocol` built for
//!   `thumbv6m-none-eabi` and `thumbv7m-none-eabi`, and the firmware built and booted under QEMU. Ends with one line
//!   `tests: N passed, N failed` that sums every `cargo test` result.
//! - `firmware`: build the firmware and boot it under QEMU (`lm3s6965evb`).
//!
//! Missing rustup targets are added; a missing `qemu-system-arm` is reported with the command
//! that installs it.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode, Stdio};
use std::time::{Duration, Instant};

/// Targets `brain-core` must build for (Cortex-M0/M0+ and Cortex-M3).
const CORE_TARGETS: [&str; 2] = ["thumbv6m-none-eabi", "thumbv7m-none-eabi"];
/// Target of the QEMU firmware.
const FIRMWARE_TARGET: &str = "thumbv7m-none-eabi";
/// Longest a firmware boot under QEMU may take.
const QEMU_TIMEOUT: Duration = Duration::from_secs(120);

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        Some("test") => test(),
        Some("firmware") => firmware(),
        Some("help") | Some("--help") | Some("-h") | None => {
            println!("{}", usage());
            Ok(())
        }
        Some(other) => Err(format!("unknown command {other:?}\n{}", usage())),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask: {e}");
            ExitCode::FAILURE
        }
    }
}

fn usage() -> &'static str {
    "usage: cargo xtask <command>\n\
     \n\
     commands:\n  \
       test       formatting, clippy, all tests (debug and release), Cortex-M builds, firmware under QEMU\n  \
       firmware   build the firmware and boot it under QEMU (lm3s6965evb)"
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask lives in the workspace")
        .to_path_buf()
}

fn cargo() -> Command {
    let mut c = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    c.current_dir(root());
    c
}

fn run(what: &str, cmd: &mut Command) -> Result<(), String> {
    println!("xtask: {what}");
    let status = cmd
        .status()
        .map_err(|e| format!("{what}: cannot start: {e}"))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("{what}: failed ({status})"))
    }
}

/// Test totals parsed from `cargo test` output.
#[derive(Default)]
struct Totals {
    passed: u64,
    failed: u64,
}

/// Runs `cargo test` with `args`, echoing its output and adding up its result lines.
fn cargo_test(what: &str, args: &[&str], totals: &mut Totals) -> Result<(), String> {
    println!("xtask: {what}");
    let mut child = cargo()
        .arg("test")
        .args(args)
        .stdout(Stdio::piped())
        .spawn()
        .map_err(|e| format!("{what}: cannot start: {e}"))?;
    let out = child.stdout.take().expect("piped");
    for line in BufReader::new(out).lines() {
        let line = line.map_err(|e| format!("{what}: reading output: {e}"))?;
        println!("{line}");
        // "test result: ok. 15 passed; 0 failed; 0 ignored; ..."
        if let Some(rest) = line.strip_prefix("test result: ") {
            for part in rest.split(';') {
                let mut words = part.split_whitespace().rev();
                let (Some(kind), Some(n)) = (words.next(), words.next()) else {
                    continue;
                };
                let n: u64 = n.parse().unwrap_or(0);
                match kind {
                    "passed" => totals.passed += n,
                    "failed" => totals.failed += n,
                    _ => {}
                }
            }
        }
    }
    let status = child.wait().map_err(|e| format!("{what}: {e}"))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("{what}: failed ({status})"))
    }
}

fn ensure_targets(targets: &[&str]) -> Result<(), String> {
    let installed = Command::new("rustup")
        .args(["target", "list", "--installed"])
        .output()
        .map_err(|e| format!("rustup is needed to add Cortex-M targets: {e}"))?;
    let installed = String::from_utf8_lossy(&installed.stdout);
    let missing: Vec<&str> = targets
        .iter()
        .copied()
        .filter(|t| !installed.lines().any(|l| l.trim() == *t))
        .collect();
    if missing.is_empty() {
        return Ok(());
    }
    run(
        &format!("rustup target add {}", missing.join(" ")),
        Command::new("rustup")
            .args(["target", "add"])
            .args(&missing),
    )
}

fn test() -> Result<(), String> {
    let mut totals = Totals::default();
    let outcome = (|| {
        run(
            "cargo fmt --check",
            cargo().args(["fmt", "--all", "--", "--check"]),
        )?;
        run(
            "cargo clippy",
            cargo().args([
                "clippy",
                "--workspace",
                "--all-targets",
                "--",
                "-D",
                "warnings",
            ]),
        )?;
        run(
            "cargo clippy (brain-core with serde)",
            cargo().args([
                "clippy",
                "-p",
                "brain-core",
                "--all-targets",
                "--features",
                "serde",
                "--",
                "-D",
                "warnings",
            ]),
        )?;
        cargo_test("cargo test (debug)", &["--workspace"], &mut totals)?;
        cargo_test(
            "cargo test (release)",
            &["--workspace", "--release"],
            &mut totals,
        )?;
        ensure_targets(&CORE_TARGETS)?;
        for target in CORE_TARGETS {
            run(
                &format!("brain-core and hil-protocol for {target}"),
                cargo().args([
                    "build",
                    "-p",
                    "brain-core",
                    "-p",
                    "hil-protocol",
                    "--release",
                    "--target",
                    target,
                ]),
            )?;
        }
        firmware_checks()?;
        firmware()
    })();
    println!("tests: {} passed, {} failed", totals.passed, totals.failed);
    outcome
}

fn firmware_cargo() -> Command {
    let mut c = cargo();
    c.current_dir(root().join("firmware"));
    c
}

fn firmware_checks() -> Result<(), String> {
    ensure_targets(&[FIRMWARE_TARGET])?;
    run(
        "firmware: cargo fmt --check",
        firmware_cargo().args(["fmt", "--", "--check"]),
    )?;
    run(
        "firmware: cargo clippy",
        firmware_cargo().args(["clippy", "--release", "--", "-D", "warnings"]),
    )
}

fn firmware() -> Result<(), String> {
    ensure_targets(&[FIRMWARE_TARGET])?;
    run(
        "firmware: cargo build --release",
        firmware_cargo().args(["build", "--release"]),
    )?;
    if Command::new("qemu-system-arm")
        .arg("--version")
        .stdout(Stdio::null())
        .status()
        .is_err()
    {
        return Err("qemu-system-arm is not installed: apt-get install qemu-system-arm".into());
    }
    println!("xtask: firmware: boot under QEMU (lm3s6965evb)");
    let mut child = firmware_cargo()
        .args(["run", "--release"])
        .spawn()
        .map_err(|e| format!("firmware: cannot start QEMU: {e}"))?;
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().map_err(|e| e.to_string())? {
            return if status.success() {
                Ok(())
            } else {
                Err(format!("firmware under QEMU: failed ({status})"))
            };
        }
        if start.elapsed() > QEMU_TIMEOUT {
            let _ = child.kill();
            return Err(format!(
                "firmware under QEMU: no exit within {} s",
                QEMU_TIMEOUT.as_secs()
            ));
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

//! Project chores, run as `cargo xtask <command>` (an alias in `.cargo/config.toml`).
//!
//! - `test`: everything CI checks — formatting, clippy, the workspace tests in debug *and*
//!   release (`fixed` checks overflow only in debug), `brain-core` and `hil-protocol` built for
//!   `thumbv6m-none-eabi` and `thumbv7m-none-eabi`, and the firmware built and booted under QEMU. Ends with one line
//!   `tests: N passed, N failed` that sums every `cargo test` result.
//! - `firmware`: build the firmware and run scenario episodes on it under QEMU
//!   (`lm3s6965evb`, and the STM32F405 image on `netduinoplus2`), checking them against the
//!   in-process brain, over every kind of link.
//! - `size`: build the firmware and print its flash, static RAM and stack high-water mark
//!   (measured in a rescue episode under QEMU) against the budgets; fails when over.
//! - `perf`: build the firmware with instruction counting (`cycles`) for the `Fixed`, `f64`
//!   and `f32` brains (Cortex-M3) and the `Fixed` brain on the STM32F405 (Cortex-M4F), run
//!   the rescue episode on each under QEMU with `-icount shift=0` and
//!   print (and write to `runs/perf/perf.md`) the instructions per robot step, by part. Not
//!   part of `test`.
//! - `perf`: instructions per robot step on the firmware (Cortex-M3: fixed, f64, f32;
//!   Cortex-M4F: fixed) under QEMU, then the host's speed (episodes, a 1000-seed batch, the
//!   networks against Brian2 when it is installed): one table, `runs/perf/perf.md`.
//! - `fuzz [SECONDS]`: the `hil-protocol` decoder fuzz target (`hil-protocol/fuzz`) under
//!   `cargo fuzz` for SECONDS (default 30; `test` runs it for 20). cargo-fuzz is installed if
//!   missing; it needs nightly-only compiler flags (sanitizer, coverage), which the stable
//!   toolchain accepts with `RUSTC_BOOTSTRAP=1`, set for this command only.
//!
//! Missing rustup targets are added; a missing `qemu-system-arm` is reported with the command
//! that installs it.

mod elf;
mod host_perf;
mod perf;
mod profile;
mod size;

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode, Stdio};

/// Targets `brain-core` must build for (Cortex-M0/M0+ and Cortex-M3).
const CORE_TARGETS: [&str; 2] = ["thumbv6m-none-eabi", "thumbv7m-none-eabi"];
/// Target of the QEMU firmware.
const FIRMWARE_TARGET: &str = "thumbv7m-none-eabi";
/// Target of the STM32F405 firmware (Cortex-M4F; QEMU `netduinoplus2`).
const STM32_TARGET: &str = "thumbv7em-none-eabihf";
/// Cargo arguments of the STM32F405 image (one board at a time: no default features).
const STM32_ARGS: [&str; 6] = [
    "--release",
    "--no-default-features",
    "--features",
    "stm32f405,defmt",
    "--target",
    STM32_TARGET,
];

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        Some("test") => test(),
        Some("firmware") => firmware(),
        Some("size") => size(),
        Some("perf") => match args.get(1).map(String::as_str) {
            None => perf(),
            Some("fixed") => perf_fixed(),
            Some("profile") => perf_profile(),
            Some(other) => Err(format!(
                "perf takes nothing, `fixed` or `profile`, not {other:?}"
            )),
        },
        Some("fuzz") => match args.get(1).map(|a| a.parse::<u32>()) {
            None => fuzz(30),
            Some(Ok(secs)) => fuzz(secs),
            Some(Err(_)) => Err(format!("fuzz takes a number of seconds, not {:?}", args[1])),
        },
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
       test       formatting, clippy, docs, all tests (debug and release), Cortex-M builds, firmware under\n             QEMU, its size and instruction budgets, 20 s of fuzzing\n  \
       firmware   build the firmware and run episodes on it under QEMU (lm3s6965evb, netduinoplus2)\n  \
       size       firmware flash, static RAM and stack high-water mark against the budgets\n  \
       perf       instructions per robot step on the firmware under QEMU: fixed, f64, f32; M4 fixed\n  \
       perf fixed the Cortex-M3 fixed-point image alone, by part (quick: a change's cost)\n  \
       perf profile  instructions per robot step of the default image, by function and line\n  \
       fuzz [S]   fuzz the hil-protocol frame decoder for S seconds (default 30)"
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

/// Runs `cargo test` with `args` and environment `env`, echoing its output and adding up its
/// result lines.
fn cargo_test_env(
    what: &str,
    args: &[&str],
    env: &[(&str, &str)],
    totals: &mut Totals,
) -> Result<(), String> {
    println!("xtask: {what}");
    let mut child = cargo()
        .arg("test")
        .args(args)
        .envs(env.iter().copied())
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
        run(
            "cargo doc (warnings are errors)",
            cargo()
                .args(["doc", "--workspace", "--no-deps"])
                .env("RUSTDOCFLAGS", "-D warnings"),
        )?;
        // The firmware image first: the integration tests run it under QEMU.
        firmware_checks()?;
        firmware_build()?;
        qemu_available()?;
        let require = [("FLYBRAIN_REQUIRE_QEMU", "1")];
        cargo_test_env(
            "cargo test (debug)",
            &["--workspace"],
            &require,
            &mut totals,
        )?;
        cargo_test_env(
            "cargo test (release)",
            &["--workspace", "--release"],
            &require,
            &mut totals,
        )?;
        // After the firmware tests: an image over its budgets fails CI too, and so does a
        // robot step over its instruction budget.
        size_report()?;
        perf_fixed_with(true)?;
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
        fuzz(20)?;
        Ok(())
    })();
    println!("tests: {} passed, {} failed", totals.passed, totals.failed);
    outcome
}

/// The firmware's own target directory, where `host-sim` and the commands here look for its
/// images.
fn firmware_target_dir() -> PathBuf {
    root().join("firmware/target")
}

/// Cargo in the firmware's own workspace (`firmware/`), building into
/// [`firmware_target_dir`] whatever `CARGO_TARGET_DIR` the environment sets.
fn firmware_cargo() -> Command {
    let mut c = cargo();
    c.current_dir(root().join("firmware"))
        .env("CARGO_TARGET_DIR", firmware_target_dir());
    c
}

fn firmware_checks() -> Result<(), String> {
    ensure_targets(&[FIRMWARE_TARGET, STM32_TARGET])?;
    run(
        "firmware: cargo fmt --check",
        firmware_cargo().args(["fmt", "--", "--check"]),
    )?;
    run(
        "firmware: cargo clippy",
        firmware_cargo().args(["clippy", "--release", "--", "-D", "warnings"]),
    )?;
    run(
        "firmware: cargo clippy (stm32f405)",
        firmware_cargo()
            .arg("clippy")
            .args(STM32_ARGS)
            .args(["--", "-D", "warnings"]),
    )
}

/// The release image of the default features (the rescue brain): what `host-sim --link
/// qemu` runs.
fn firmware_image() -> PathBuf {
    firmware_target_dir().join(format!("{FIRMWARE_TARGET}/release/flybrain-firmware"))
}

/// The release image with the 4-drive brain of the BSN test (feature `bsn-test`) as well,
/// beside the default one.
fn firmware_bsn_image() -> PathBuf {
    firmware_image().with_file_name("flybrain-firmware-bsn-test")
}

/// Builds the images: the STM32F405 one (its own target directory), then the LM3S6965 one
/// with `bsn-test` first (copied aside), then the default one, so that `flybrain-firmware` is
/// always the default build.
fn firmware_build() -> Result<(), String> {
    ensure_targets(&[FIRMWARE_TARGET, STM32_TARGET])?;
    run(
        "firmware: cargo build (stm32f405, thumbv7em-none-eabihf)",
        firmware_cargo().arg("build").args(STM32_ARGS),
    )?;
    run(
        "firmware: cargo build --release --features bsn-test",
        firmware_cargo().args(["build", "--release", "--features", "bsn-test"]),
    )?;
    std::fs::copy(firmware_image(), firmware_bsn_image()).map_err(|e| {
        format!(
            "copying the bsn-test image to {}: {e}",
            firmware_bsn_image().display()
        )
    })?;
    run(
        "firmware: cargo build --release",
        firmware_cargo().args(["build", "--release"]),
    )
}

fn size_report() -> Result<(), String> {
    println!("xtask: firmware size and stack");
    size::report(
        &firmware_image(),
        &root().join("scenarios/rescue.toml"),
        &root().join("runs/firmware-size"),
    )
}

/// Builds the images, then reports the size of the default one.
fn size() -> Result<(), String> {
    firmware_build()?;
    qemu_available()?;
    size_report()
}

/// `cargo xtask perf fixed`: the Cortex-M3 fixed-point image alone, its per-part table (what
/// a change to the core costs, in seconds). Leaves the default image built.
fn perf_fixed() -> Result<(), String> {
    perf_fixed_with(false)
}

/// [`perf_fixed`], and with `budget` fails when the mean robot step is over
/// [`perf::STEP_BUDGET`] (what `cargo xtask test` runs).
fn perf_fixed_with(budget: bool) -> Result<(), String> {
    ensure_targets(&[FIRMWARE_TARGET])?;
    qemu_available()?;
    run(
        "firmware: cargo build --release --features cycles",
        firmware_cargo().args(["build", "--release", "--features", "cycles"]),
    )?;
    let image = firmware_image().with_file_name("flybrain-firmware-perf-fixed");
    std::fs::copy(firmware_image(), &image)
        .map_err(|e| format!("copying the fixed image to {}: {e}", image.display()))?;
    run(
        "firmware: cargo build --release",
        firmware_cargo().args(["build", "--release"]),
    )?;
    perf::report_fixed(&image, &root().join("scenarios/rescue.toml"), budget)
}

/// `cargo xtask perf profile`: the default image's instructions per robot step, by function
/// and by source line (`profile.rs`), written to runs/perf/profile.md.
fn perf_profile() -> Result<(), String> {
    ensure_targets(&[FIRMWARE_TARGET])?;
    qemu_available()?;
    run(
        "firmware: cargo build --release",
        firmware_cargo().args(["build", "--release"]),
    )?;
    profile::report(
        &firmware_image(),
        &root().join("scenarios/rescue.toml"),
        &root().join("runs/perf/profile.md"),
    )
}

/// Builds the `cycles` images of the three scalars and the STM32F405 `cycles` image (copied
/// aside), then the default images again, and measures them (`perf.rs`).
fn perf() -> Result<(), String> {
    ensure_targets(&[FIRMWARE_TARGET, STM32_TARGET])?;
    qemu_available()?;
    let variants: [(&'static str, &str); 3] = [
        ("fixed", "cycles"),
        ("f64", "cycles,scalar-f64"),
        ("f32", "cycles,scalar-f32"),
    ];
    let mut images = Vec::new();
    for (name, features) in variants {
        run(
            &format!("firmware: cargo build --release --features {features}"),
            firmware_cargo().args(["build", "--release", "--features", features]),
        )?;
        let image = firmware_image().with_file_name(format!("flybrain-firmware-perf-{name}"));
        std::fs::copy(firmware_image(), &image)
            .map_err(|e| format!("copying the {name} image to {}: {e}", image.display()))?;
        images.push((name, image));
    }
    // The STM32F405 image with `cycles` (fixed point), copied aside as well.
    let m4_args = [
        "--release",
        "--no-default-features",
        "--features",
        "stm32f405,cycles",
        "--target",
        STM32_TARGET,
    ];
    run(
        "firmware: cargo build (stm32f405, cycles, thumbv7em-none-eabihf)",
        firmware_cargo().arg("build").args(m4_args),
    )?;
    let m4_built = firmware_target_dir().join(format!("{STM32_TARGET}/release/flybrain-firmware"));
    let m4_image = m4_built.with_file_name("flybrain-firmware-perf-m4-fixed");
    std::fs::copy(&m4_built, &m4_image)
        .map_err(|e| format!("copying the M4 image to {}: {e}", m4_image.display()))?;
    // `flybrain-firmware` stays the default build, on both targets.
    run(
        "firmware: cargo build (stm32f405, thumbv7em-none-eabihf)",
        firmware_cargo().arg("build").args(STM32_ARGS),
    )?;
    run(
        "firmware: cargo build --release",
        firmware_cargo().args(["build", "--release"]),
    )?;
    let out = root().join("runs/perf/perf.md");
    perf::report(
        &[
            (images[0].0, images[0].1.as_path()),
            (images[1].0, images[1].1.as_path()),
            (images[2].0, images[2].1.as_path()),
        ],
        ("M4 fixed", m4_image.as_path()),
        &root().join("scenarios/rescue.toml"),
        &out,
    )?;
    // The host half, appended to the same table file.
    let host = host_perf::report(&root(), &mut cargo)?;
    println!("\n{host}");
    let mut all = std::fs::read_to_string(&out).map_err(|e| format!("{}: {e}", out.display()))?;
    all.push('\n');
    all.push_str(&host);
    std::fs::write(&out, all).map_err(|e| format!("{}: {e}", out.display()))?;
    println!("xtask: host measurements added to {}", out.display());
    Ok(())
}

fn qemu_available() -> Result<(), String> {
    if Command::new("qemu-system-arm")
        .arg("--version")
        .stdout(Stdio::null())
        .status()
        .is_err()
    {
        return Err("qemu-system-arm is not installed: apt-get install qemu-system-arm".into());
    }
    Ok(())
}

/// Builds the firmware image and runs whole scenario episodes on it under QEMU against the
/// in-process brain (`tests/tests/firmware.rs`).
fn firmware() -> Result<(), String> {
    firmware_build()?;
    qemu_available()?;
    let mut totals = Totals::default();
    cargo_test_env(
        "firmware under QEMU: episodes bit-identical to the in-process brain, over every link",
        &[
            "--release",
            "-p",
            "flybrain-tests",
            "--test",
            "firmware",
            "--test",
            "links",
            "--test",
            "stm32",
        ],
        &[("FLYBRAIN_REQUIRE_QEMU", "1")],
        &mut totals,
    )?;
    println!("tests: {} passed, {} failed", totals.passed, totals.failed);
    Ok(())
}

/// Runs the decoder fuzz target for `secs` seconds; a crash fails (its input is kept in
/// `hil-protocol/fuzz/artifacts/`).
fn fuzz(secs: u32) -> Result<(), String> {
    let have = cargo()
        .args(["fuzz", "--version"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !have {
        run(
            "cargo install cargo-fuzz",
            cargo().args(["install", "cargo-fuzz", "--locked"]),
        )?;
    }
    run(
        &format!("fuzz the hil-protocol decoder for {secs} s"),
        cargo()
            .current_dir(root().join("hil-protocol/fuzz"))
            .env("RUSTC_BOOTSTRAP", "1")
            .args([
                "fuzz",
                "run",
                "decoder",
                "--",
                &format!("-max_total_time={secs}"),
            ]),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_firmware_builds_into_its_own_target_directory_whatever_the_environment_says() {
        // Run with CARGO_TARGET_DIR set elsewhere (`CARGO_TARGET_DIR=/tmp/t cargo test`), the
        // firmware's cargo must not inherit it.
        let out = firmware_cargo()
            .args([
                "metadata",
                "--format-version",
                "1",
                "--no-deps",
                "--offline",
            ])
            .output()
            .expect("cargo runs");
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let meta: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
        let dir = meta["target_directory"].as_str().expect("target_directory");
        assert_eq!(Path::new(dir), firmware_target_dir());
        assert!(firmware_image().starts_with(firmware_target_dir()));
    }
}

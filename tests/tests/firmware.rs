//! The same brain on the firmware under QEMU and in this process: identical state digests at
//! every robot step, for whole scenario episodes.
//!
//! Needs `qemu-system-arm` and the firmware images (`cargo xtask firmware`). `cargo xtask test`
//! builds the images first and sets `FLYBRAIN_REQUIRE_QEMU=1`, which turns a missing
//! prerequisite into a failure; a plain `cargo test` without them says so and passes.

use std::path::{Path, PathBuf};

use flybrain_tests::scenario;
use host_sim::link::default_image;
use host_sim::sim::{Arith, RunOptions, run, run_on_firmware};

fn prerequisites() -> bool {
    let qemu = std::process::Command::new("qemu-system-arm")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    let image = default_image().is_file() && bsn_image().is_file();
    if qemu && image {
        return true;
    }
    let why = format!(
        "qemu-system-arm {}, firmware images {} ({}, {})",
        if qemu { "found" } else { "missing" },
        if image { "found" } else { "missing" },
        default_image().display(),
        bsn_image().display()
    );
    assert!(
        std::env::var_os("FLYBRAIN_REQUIRE_QEMU").is_none(),
        "firmware equivalence needs its prerequisites: {why}"
    );
    eprintln!("firmware equivalence not checked: {why}");
    false
}

/// The image with the 4-drive brain of the BSN test as well (`cargo xtask firmware` builds it
/// beside the default image, which has the 2-drive brain only).
fn bsn_image() -> PathBuf {
    default_image().with_file_name("flybrain-firmware-bsn-test")
}

fn check(name: &str, seed: u64, image: &Path) {
    let s = scenario(name);
    let ep = run_on_firmware(&s, seed, image).unwrap_or_else(|e| panic!("{name}: {e}"));
    println!(
        "{name} seed {seed}: {} robot steps on the firmware, {} digest mismatches",
        ep.summary.robot_steps, ep.summary.metrics["firmware_digest_mismatches"]
    );
    assert!(ep.summary.robot_steps > 10);
    assert_eq!(
        ep.summary.outcomes.get("firmware_bit_identical"),
        Some(&true)
    );
    // And the episode is the in-process one: same steps, same summary (less the link's own
    // entries).
    let local = run(
        &s,
        RunOptions {
            seed,
            arith: Arith::Fixed,
            neurons: false,
        },
    );
    assert_eq!(ep.recording.steps, local.recording.steps, "{name}");
    let mut summary = ep.summary.clone();
    summary.outcomes.remove("firmware_bit_identical");
    summary.metrics.remove("firmware_digest_mismatches");
    assert_eq!(summary, local.summary, "{name}");
}

#[test]
fn mb_fb_color_rescue_and_bsn_episodes_are_bit_identical_on_the_firmware() {
    if !prerequisites() {
        return;
    }
    check("mb", 1, &default_image());
    check("fb-color", 1, &default_image());
    check("rescue", 1, &default_image());
    check("bsn", 2, &bsn_image());
}

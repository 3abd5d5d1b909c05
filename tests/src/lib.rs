//! Integration tests across the flybrain crates live in `tests/tests/`; this library holds
//! what they share.

use std::path::PathBuf;

use host_sim::scenario::Scenario;

/// A scenario shipped in `scenarios/`, by name (`"rescue"` for `scenarios/rescue.toml`).
pub fn scenario(name: &str) -> Scenario {
    let path: PathBuf = [
        env!("CARGO_MANIFEST_DIR"),
        "..",
        "scenarios",
        &format!("{name}.toml"),
    ]
    .iter()
    .collect();
    Scenario::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// Whether `qemu-system-arm` and the firmware images (the LM3S6965 ones and the STM32F405
/// one) are there. Without them a test says so
/// and passes, unless `FLYBRAIN_REQUIRE_QEMU` is set (`cargo xtask test` sets it after
/// building the image), which turns a missing prerequisite into a failure.
pub fn firmware_prerequisites() -> bool {
    let (image, bsn) = (host_sim::link::default_image(), host_sim::link::bsn_image());
    let stm32 = host_sim::link::stm32f405_image();
    let qemu = std::process::Command::new("qemu-system-arm")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    let found = image.is_file() && bsn.is_file() && stm32.is_file();
    if qemu && found {
        return true;
    }
    let why = format!(
        "qemu-system-arm {}, firmware images {} ({}, {}, {})",
        if qemu { "found" } else { "missing" },
        if found { "found" } else { "missing" },
        image.display(),
        bsn.display(),
        stm32.display()
    );
    assert!(
        std::env::var_os("FLYBRAIN_REQUIRE_QEMU").is_none(),
        "firmware tests need their prerequisites: {why}"
    );
    eprintln!("firmware tests not run: {why}");
    false
}

/// The summary less what only a linked run has (`firmware_*`, `link_*`).
pub fn without_link_entries(s: &host_sim::sim::Summary) -> host_sim::sim::Summary {
    let mut s = s.clone();
    s.outcomes
        .retain(|k, _| !k.starts_with("firmware_") && !k.starts_with("link_"));
    s.metrics
        .retain(|k, _| !k.starts_with("firmware_") && !k.starts_with("link_"));
    s
}

/// Runs scenario `name` with the brain behind `link` (`what` names it in a failure) and asserts
/// that the firmware never had to stop on its fail-safe and that the episode is the in-process
/// one ([`assert_same_as_in_process`]).
pub fn assert_firmware_episode(name: &str, seed: u64, link: &host_sim::link::LinkSpec, what: &str) {
    let s = scenario(name);
    let ep = host_sim::sim::run_on_link(&s, seed, link)
        .unwrap_or_else(|e| panic!("{name} on {what}: {e}"));
    assert_eq!(
        ep.summary.metrics.get("firmware_stops"),
        Some(&0.0),
        "{name}: no fail-safe stop while the host keeps pace"
    );
    assert_same_as_in_process(&s, seed, &ep);
}

/// Asserts that `ep`, an episode run behind a link, is the in-process episode: bit-identical
/// state digests at every robot step (`firmware_bit_identical`), the same recorded steps and
/// the same summary, less the link's own entries.
pub fn assert_same_as_in_process(s: &Scenario, seed: u64, ep: &host_sim::sim::Episode) {
    use host_sim::sim::{Arith, RunOptions, run};
    let name = s.experiment.name();
    println!(
        "{name} seed {seed}: {} robot steps behind the link, {} digest mismatches",
        ep.summary.robot_steps, ep.summary.metrics["firmware_digest_mismatches"]
    );
    assert!(ep.summary.robot_steps > 10, "{name}");
    assert_eq!(
        ep.summary.outcomes.get("firmware_bit_identical"),
        Some(&true),
        "{name}"
    );
    let local = run(
        s,
        RunOptions {
            seed,
            arith: Arith::Fixed,
            neurons: false,
        },
    );
    assert_eq!(ep.recording.steps, local.recording.steps, "{name}");
    assert_eq!(without_link_entries(&ep.summary), local.summary, "{name}");
}

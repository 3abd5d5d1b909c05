//! The same brain on the firmware under QEMU and in this process: identical state digests at
//! every robot step, for whole scenario episodes.
//!
//! Needs `qemu-system-arm` and the firmware image (`cargo xtask firmware`). `cargo xtask test`
//! builds the image first and sets `FLYBRAIN_REQUIRE_QEMU=1`, which turns a missing
//! prerequisite into a failure; a plain `cargo test` without them says so and passes.

use flybrain_tests::{assert_same_as_in_process, firmware_prerequisites, scenario};
use host_sim::link::default_image;
use host_sim::sim::run_on_firmware;

fn check(name: &str, seed: u64) {
    let s = scenario(name);
    let ep = run_on_firmware(&s, seed, &default_image()).unwrap_or_else(|e| panic!("{name}: {e}"));
    assert_same_as_in_process(&s, seed, &ep);
}

#[test]
fn mb_fb_color_rescue_and_bsn_episodes_are_bit_identical_on_the_firmware() {
    if !firmware_prerequisites() {
        return;
    }
    check("mb", 1);
    check("fb-color", 1);
    check("rescue", 1);
    check("bsn", 2);
}

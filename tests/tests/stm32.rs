//! The STM32F405 image (Cortex-M4F, `thumbv7em-none-eabihf`) under QEMU's `netduinoplus2`:
//! identical state digests at every robot step to the in-process brain, as the LM3S6965
//! image (Cortex-M3) has in `firmware.rs`. So the fixed-point core computes the same bits on
//! Cortex-M3, Cortex-M4F and x86-64.
//!
//! Needs `qemu-system-arm` and the images (`cargo xtask firmware`); `cargo xtask test` sets
//! `FLYBRAIN_REQUIRE_QEMU=1`, which turns a missing prerequisite into a failure.

use flybrain_tests::{assert_firmware_episode, firmware_prerequisites};
use hil_protocol::{CoreMsg, Preset};
use host_sim::link::{LinkSpec, QemuLink, QemuMachine, stm32f405_image};

fn check(name: &str, seed: u64) {
    let link = LinkSpec::QemuStm32f405(stm32f405_image());
    assert_firmware_episode(name, seed, &link, "the STM32F405 image");
}

#[test]
fn mb_and_rescue_episodes_are_bit_identical_on_the_stm32f405_image() {
    if !firmware_prerequisites() {
        return;
    }
    check("mb", 1);
    check("rescue", 1);
}

#[test]
fn the_stm32f405_image_says_bsn_test_is_unsupported_and_keeps_serving() {
    if !firmware_prerequisites() {
        return;
    }
    // One image on this board: the 2-drive brain only, like the default LM3S6965 image.
    let e = QemuLink::start_on(
        QemuMachine::Netduinoplus2,
        &stm32f405_image(),
        Preset::BsnTest,
        1,
        None,
    )
    .err()
    .expect("BsnTest needs the bsn-test feature");
    assert!(e.to_string().contains("BsnTest"), "{e}");
    // The server itself is fine: a supported preset on a fresh emulator.
    let mut link = QemuLink::start_on(
        QemuMachine::Netduinoplus2,
        &stm32f405_image(),
        Preset::Rescue,
        1,
        None,
    )
    .expect("Rescue on the STM32F405 image");
    assert_eq!(
        link.wait_for(std::time::Duration::ZERO).unwrap(),
        None::<CoreMsg>
    );
}

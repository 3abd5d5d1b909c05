//! flybrain firmware for the QEMU `lm3s6965evb` board (Cortex-M3, `thumbv7m-none-eabi`).
//!
//! What it does now: a boot self-check of the brain-core mushroom bodies. It runs one robot
//! step of `MushroomBody<Fixed>` with full punishment and no odor, checks that the network
//! proposes `Reaction::Escape`, prints one fixed line over semihosting and exits QEMU with
//! success or failure. A panic also exits QEMU with failure.
//!
//! Not yet here: the UART protocol to the host, defmt logging and the fail-safe.
#![no_std]
#![no_main]

use brain_core::{Fixed, MbConfig, MbInput, MushroomBody, Reaction, Scalar};
use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hio};
// Links the board's interrupt vector (and its `memory.x`).
use lm3s6965 as _;

/// One robot step with punishment and no odor must make the mushroom bodies escape.
fn mb_self_check() -> bool {
    let mut mb = MushroomBody::<Fixed>::new(&MbConfig::default());
    let input = MbInput {
        odor: [Fixed::ZERO; 2],
        punishment: Fixed::ONE,
        reward: Fixed::ZERO,
    };
    let out = mb.robot_step(&input, &mut ());
    out.reaction == Reaction::Escape
}

/// Writes a fixed string to the host's stdout over semihosting (no `core::fmt`).
fn host_print(line: &str) {
    if let Ok(mut stdout) = hio::hstdout() {
        // Nothing to do if the host does not take it.
        let _ = stdout.write_all(line.as_bytes());
    }
}

#[entry]
fn main() -> ! {
    if mb_self_check() {
        host_print("flybrain firmware: mb self-check ok\n");
        debug::exit(debug::EXIT_SUCCESS);
    } else {
        host_print("flybrain firmware: mb self-check FAILED\n");
        debug::exit(debug::EXIT_FAILURE);
    }
    // Only reached without a debugger/QEMU to exit to.
    loop {
        cortex_m::asm::wfi();
    }
}

/// Exits QEMU with failure; prints a fixed line only, to keep `core::fmt` out of the image.
#[panic_handler]
fn panic(_info: &core::panic::PanicInfo) -> ! {
    host_print("flybrain firmware: panic\n");
    debug::exit(debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::wfi();
    }
}

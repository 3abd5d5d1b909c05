//! flybrain firmware for the QEMU `lm3s6965evb` board (Cortex-M3, `thumbv7m-none-eabi`).
//!
//! Default build: the `hil-protocol` server on UART0. It decodes [`hil_protocol::HostMsg`]
//! frames, runs a `brain_core::Brain<Fixed, N>` built from the preset the host configures and
//! answers with [`hil_protocol::CoreMsg`] frames (see [`server`]), with a fail-safe stop
//! when the sensor frames stop coming. It never exits by itself; a panic sends
//! `CoreMsg::Stop(Panic)` on the UART and exits QEMU with failure over semihosting.
//!
//! `--features selfcheck`: the boot self-check of the mushroom bodies instead (one robot step
//! of `MushroomBody<Fixed>` with full punishment and no odor must propose `Escape`; one line
//! over semihosting, exit code 0 or 1).
//!
#![no_std]
#![no_main]

// The log macros, before the modules that use them.
#[macro_use]
mod log;
// The self-check does not use the UART.
#[cfg_attr(feature = "selfcheck", allow(dead_code, unused_imports))]
mod board;
#[cfg(all(feature = "cycles", not(feature = "selfcheck")))]
mod cycles;
#[cfg(not(feature = "selfcheck"))]
mod server;

use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hio};
// The defmt global logger: frames over semihosting to the host's stdout; with `rtt`, over
// RTT to a debug probe instead.
#[cfg(feature = "rtt")]
use defmt_rtt as _;
#[cfg(all(feature = "defmt", not(feature = "rtt")))]
use defmt_semihosting as _;

// Log lines carry the firmware's clock, in ms (shown as seconds.milliseconds).
#[cfg(feature = "defmt")]
defmt::timestamp!("{=u32:ms}", board::last_ms());

/// One robot step with punishment and no odor must make the mushroom bodies escape.
#[cfg(feature = "selfcheck")]
fn mb_self_check() -> bool {
    use brain_core::{Fixed, MbConfig, MbInput, MushroomBody, Reaction, Scalar};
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
#[cfg(feature = "selfcheck")]
fn host_print(line: &str) {
    if let Ok(mut stdout) = hio::hstdout() {
        // Nothing to do if the host does not take it.
        let _ = stdout.write_all(line.as_bytes());
    }
}

/// Writes a fixed string to the host's stderr over semihosting (no `core::fmt`): stdout
/// carries the defmt frames.
fn host_eprint(line: &str) {
    if let Ok(mut stderr) = hio::hstderr() {
        let _ = stderr.write_all(line.as_bytes());
    }
}

/// The self-check: prints one line and exits QEMU.
#[cfg(feature = "selfcheck")]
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

/// The protocol server: polls UART0 and answers every complete frame.
#[cfg(not(feature = "selfcheck"))]
#[entry]
fn main() -> ! {
    // cortex-m-rt turns this into a `&'static mut` (safe: `main` runs once). The server,
    // brain included, lives in .bss instead of on the stack.
    static mut SERVER: server::Server = server::Server::new();
    board::init();
    let mut clock = board::clock();
    info!(
        "boot: flybrain firmware {=str}, protocol {=u16}, build {=u32:#010x}",
        env!("CARGO_PKG_VERSION"),
        hil_protocol::PROTOCOL_VERSION,
        server::BUILD_ID
    );
    #[cfg(feature = "cycles")]
    cycles::calibrate();
    loop {
        if let Some(byte) = board::read_byte() {
            SERVER.on_byte(byte, board::write_all);
        }
        SERVER.poll(clock.now_ms(), board::write_all);
    }
}

/// Stops and reports, then exits QEMU with failure. In order: the precomputed
/// `Stop(Panic)` frame on the UART (the host learns that zero velocity is commanded; on a
/// real coprocessor the board would drop the motor-enable line first), a `panic` log line,
/// then a fixed line on QEMU's stderr over semihosting (never on the UART, which carries
/// binary frames, nor on stdout, which carries the log). No `core::fmt`: the frame is a
/// constant, the log line and the text are fixed.
#[panic_handler]
fn panic(_info: &core::panic::PanicInfo) -> ! {
    use core::sync::atomic::{AtomicBool, Ordering};
    /// A panic while reporting a panic (in the logger, say) goes straight to the exit.
    static PANICKING: AtomicBool = AtomicBool::new(false);
    if !PANICKING.swap(true, Ordering::Relaxed) {
        board::panic_stop();
        // Not the location: reading `info` keeps the formatting of every panic message
        // (core::fmt, ~600 B of flash) in the image.
        error!("panic");
        host_eprint("flybrain firmware: panic\n");
    }
    debug::exit(debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::wfi();
    }
}

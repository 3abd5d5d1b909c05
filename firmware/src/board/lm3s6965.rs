//! TI LM3S6965 (QEMU `lm3s6965evb`): UART0, a PL011 at `0x4000_C000`, polled, 115 200 8N1;
//! and a millisecond time base from SysTick.
//!
//! The UART init follows the data sheet as on silicon (clock gating, pin mux, baud-rate
//! divisors, enables) although QEMU checks none of it and ignores the baud rate.
//!
//! # The time base
//! SysTick on the core clock, free-running over its full 24 bits (1.34 s per wrap), read by
//! [`super::Clock::now_ms`]: the elapsed ticks since the last read, modulo 2^24, add up to
//! milliseconds. No interrupt: under QEMU a periodic SysTick interrupt loses ticks when the
//! busy-polling CPU keeps QEMU from delivering them in time (a 1 ms tick counted 500 "ms" in
//! about 720 ms of wall time), whereas the counter value is computed from QEMU's clock at
//! every read. The price: the clock must be read at least once per wrap (1.34 s); the main
//! loop reads it after every byte and whenever idle, and a robot step takes milliseconds.
//! The alternatives do not work under QEMU: DWT's cycle counter reads 0, and QEMU's
//! Stellaris model does not connect SysTick's external reference clock.
//!
//! QEMU derives the core clock as on silicon from RCC (a 200 MHz PLL output divided by
//! SYSDIV + 1) but ignores USESYSDIV, so with the reset RCC (SYSDIV = 15) the core runs at
//! 12.5 MHz ([`SYSTICK_HZ`]); QEMU's clock follows the host's, so a millisecond here is a
//! millisecond of wall time (measured by the fail-safe test in `tests/tests/firmware.rs`).
//! On silicon the reset clock is the 12 MHz ±30 % internal oscillator, which is no time
//! base: a board for silicon switches to the crystal (and the PLL) first and sets
//! [`SYSTICK_HZ`] from that.

use core::ptr::{read_volatile, write_volatile};
use core::sync::atomic::{AtomicBool, Ordering};

// Links the device crate: its interrupt vector and `memory.x`.
use ::lm3s6965 as _;

/// Core clock the baud-rate divisors are computed for: the 12 MHz main oscillator, no PLL
/// (the reset clock of the board; QEMU's default too). At 50 MHz (PLL) use
/// [`CLOCK_HZ_PLL`] instead.
#[cfg_attr(feature = "cycles", allow(dead_code))]
pub const CLOCK_HZ: u32 = 12_000_000;

/// The core clock with the PLL at 50 MHz (IBRD 27, FBRD 8): the `cycles` feature's.
#[cfg_attr(not(feature = "cycles"), allow(dead_code))]
pub const CLOCK_HZ_PLL: u32 = 50_000_000;

/// Line speed.
pub const BAUD: u32 = 115_200;

/// SysTick's clock, the core clock as QEMU's `lm3s6965evb` runs it out of reset:
/// 200 MHz / (SYSDIV 15 + 1). (The UART divisors use [`CLOCK_HZ`], the silicon's value;
/// QEMU ignores the baud rate.)
#[cfg(not(feature = "cycles"))]
pub const SYSTICK_HZ: u32 = 12_500_000;

/// With the `cycles` feature, [`init`] switches the core to the PLL at 50 MHz
/// (200 MHz / (SYSDIV 3 + 1)), so that one SysTick tick is 20 ns, i.e. 20 instructions
/// under QEMU's `-icount shift=0` (instead of 80 at the reset clock).
#[cfg(feature = "cycles")]
pub const SYSTICK_HZ: u32 = 50_000_000;

/// Set once UART0 is up: before that, a write would touch a clock-gated peripheral (a bus
/// fault on silicon).
static UART_UP: AtomicBool = AtomicBool::new(false);

/// SysTick ticks per millisecond.
pub const TICKS_PER_MS: u32 = SYSTICK_HZ / 1000;

const UART0: usize = 0x4000_C000;
const DR: usize = UART0;
const FR: usize = UART0 + 0x018;
const IBRD: usize = UART0 + 0x024;
const FBRD: usize = UART0 + 0x028;
const LCRH: usize = UART0 + 0x02C;
const CR: usize = UART0 + 0x030;

/// FR: UART busy transmitting.
const FR_BUSY: u32 = 1 << 3;
/// FR: receive FIFO empty.
const FR_RXFE: u32 = 1 << 4;
/// FR: transmit FIFO full.
const FR_TXFF: u32 = 1 << 5;

/// LCRH: 8 data bits (WLEN = 0b11), FIFOs on; no parity, one stop bit.
const LCRH_8N1_FIFO: u32 = (0b11 << 5) | (1 << 4);
/// CR: UARTEN | TXE | RXE.
const CR_ENABLE: u32 = (1 << 0) | (1 << 8) | (1 << 9);

// System control: run-mode clock gating (RCGC1 bit 0 = UART0, RCGC2 bit 0 = GPIO port A).
const RCGC1: usize = 0x400F_E104;
const RCGC2: usize = 0x400F_E108;
// GPIO port A: PA0 = U0Rx, PA1 = U0Tx as the alternate function, digital enable.
const GPIOA: usize = 0x4000_4000;
const GPIOA_AFSEL: usize = GPIOA + 0x420;
const GPIOA_DEN: usize = GPIOA + 0x51C;
const PA0_PA1: u32 = 0b11;

/// The PL011 divisors `(IBRD, FBRD)` for `clock_hz` and `baud`: BRD = clock / (16 · baud),
/// IBRD its integer part, FBRD its fraction · 64 rounded (i.e. round(4 · clock / baud) split
/// into 16 + 6 bits). 12 MHz → (6, 33); 50 MHz → (27, 8).
pub const fn divisors(clock_hz: u32, baud: u32) -> (u32, u32) {
    let div64 = ((4 * clock_hz as u64) + (baud as u64 / 2)) / baud as u64;
    ((div64 >> 6) as u32, (div64 & 0x3F) as u32)
}

const _: () = assert!(matches!(divisors(12_000_000, 115_200), (6, 33)));
const _: () = assert!(matches!(divisors(50_000_000, 115_200), (27, 8)));

fn read(addr: usize) -> u32 {
    // SAFETY: `addr` is one of the fixed, aligned LM3S6965 peripheral registers above; a
    // volatile 32-bit read of them has no side effect beyond the documented one (DR pops the
    // receive FIFO).
    unsafe { read_volatile(addr as *const u32) }
}

fn write(addr: usize, value: u32) {
    // SAFETY: as in `read`: a fixed, aligned peripheral register of this MCU, written with
    // a documented value.
    unsafe { write_volatile(addr as *mut u32, value) }
}

/// Brings up UART0 at [`BAUD`] 8N1 for [`CLOCK_HZ`] and starts SysTick for [`super::Clock`]. Call
/// once, before any other function here. With the `cycles` feature, the core clock is
/// switched to the PLL at 50 MHz first.
pub fn init() {
    #[cfg(feature = "cycles")]
    init_pll_50mhz();
    init_uart();
    UART_UP.store(true, Ordering::Release);
    super::systick::start_counter();
}

/// SysTick ticks per millisecond, for [`super::Clock`].
pub fn ticks_per_ms() -> u32 {
    TICKS_PER_MS
}

// System control: raw interrupt status (bit 6: PLL locked) and run-mode clock configuration.
#[cfg(feature = "cycles")]
const RIS: usize = 0x400F_E050;
#[cfg(feature = "cycles")]
const RCC: usize = 0x400F_E060;

/// The core clock from the PLL at 50 MHz, the data sheet's sequence (LM3S6965 §6.3):
/// bypass the PLL and stop the system divider, select the 8 MHz crystal of the evaluation
/// board and power the PLL up, set SYSDIV = 3 (400 MHz / 2 / 4), wait for the lock, then stop
/// bypassing. QEMU's model derives the core clock from SYSDIV alone (200 MHz / (SYSDIV + 1),
/// USESYSDIV and BYPASS ignored) and reports the lock as soon as the PLL is powered up.
#[cfg(feature = "cycles")]
fn init_pll_50mhz() {
    const BYPASS: u32 = 1 << 11;
    const PWRDN: u32 = 1 << 13;
    const USESYSDIV: u32 = 1 << 22;
    const SYSDIV_MASK: u32 = 0xF << 23;
    const XTAL_MASK: u32 = 0xF << 6;
    const XTAL_8MHZ: u32 = 0xE << 6;
    const OSCSRC_MASK: u32 = 0b11 << 4;
    const PLLLRIS: u32 = 1 << 6;
    let rcc = (read(RCC) | BYPASS) & !USESYSDIV;
    write(RCC, rcc);
    let rcc = (rcc & !(XTAL_MASK | OSCSRC_MASK | PWRDN)) | XTAL_8MHZ;
    write(RCC, rcc);
    let rcc = (rcc & !SYSDIV_MASK) | (3 << 23) | USESYSDIV;
    write(RCC, rcc);
    while read(RIS) & PLLLRIS == 0 {}
    write(RCC, rcc & !BYPASS);
}

/// SysTick's clock (Hz): [`SYSTICK_HZ`], for the `cycles` feature's calibration line.
#[cfg(feature = "cycles")]
pub fn systick_hz() -> u32 {
    SYSTICK_HZ
}

fn init_uart() {
    // Clocks for UART0 and GPIO port A, then a few cycles before touching them.
    write(RCGC1, read(RCGC1) | 1);
    write(RCGC2, read(RCGC2) | 1);
    cortex_m::asm::delay(16);
    write(GPIOA_AFSEL, read(GPIOA_AFSEL) | PA0_PA1);
    write(GPIOA_DEN, read(GPIOA_DEN) | PA0_PA1);

    // The PL011 sequence: disable, wait for the end of a transmission, divisors, LCRH (which
    // latches the divisors), enable.
    write(CR, 0);
    while read(FR) & FR_BUSY != 0 {}
    #[cfg(not(feature = "cycles"))]
    let (ibrd, fbrd) = divisors(CLOCK_HZ, BAUD);
    #[cfg(feature = "cycles")]
    let (ibrd, fbrd) = divisors(CLOCK_HZ_PLL, BAUD);
    write(IBRD, ibrd);
    write(FBRD, fbrd);
    write(LCRH, LCRH_8N1_FIFO);
    write(CR, CR_ENABLE);
}

/// The panic handler's stop: sends the precomputed `CoreMsg::Stop(Panic)` frame, if the UART
/// is up. (The motors are the host's here; a board that drives them would drop their
/// enable line first.)
pub fn panic_stop() {
    if UART_UP.load(Ordering::Acquire) {
        write_all(hil_protocol::stop_frame(hil_protocol::StopReason::Panic));
    }
}

/// The next received byte, if any (does not block). Bytes with a framing, parity, break or
/// overrun error are passed on as they are: the frame CRC rejects them.
pub fn read_byte() -> Option<u8> {
    if read(FR) & FR_RXFE != 0 {
        None
    } else {
        Some((read(DR) & 0xFF) as u8)
    }
}

/// Writes every byte, blocking while the transmit FIFO is full.
pub fn write_all(bytes: &[u8]) {
    for &b in bytes {
        while read(FR) & FR_TXFF != 0 {}
        write(DR, u32::from(b));
    }
}

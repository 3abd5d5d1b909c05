//! ST STM32F405 (Cortex-M4F; QEMU `netduinoplus2`): USART1 on PA9 (TX) / PA10 (RX), AF7,
//! polled, 115 200 8N1; and a millisecond time base from SysTick.
//!
//! Peripheral access goes through the `stm32f4` PAC (svd2rust): typed, checked register
//! fields, owned through `Peripherals::take` in [`init`]. The one `unsafe` is [`usart1`]: the
//! polled reads and writes after `init` reach USART1 through the PAC's fixed address rather
//! than a `static` holding the taken peripheral.
//!
//! # The clock tree: the reset clock, never waited for
//! The board boots on the reset clock, the 16 MHz internal HSI oscillator (±1 % at 25 °C
//! after factory trimming), with every prescaler at 1: USART1 (on APB2) is clocked at 16 MHz
//! and BRR = 16 MHz / 115 200 = 138.9 → 0x8B (mantissa 8, fraction 11: 115 108 baud, −0.08 %).
//! No HSE, no PLL: QEMU does not emulate the RCC (its registers read 0), so a loop waiting for
//! HSERDY or PLLRDY would never end there, and the same image is meant to run on silicon and
//! under QEMU. (The PLL's 168 MHz would make a robot step ~10× faster on silicon; it needs
//! flash wait states, the voltage scaling and a bounded wait for the ready flags.)
//!
//! # The time base
//! As on the LM3S6965 (see `lm3s6965.rs`): SysTick on the core clock, free-running over 24
//! bits, read by [`super::Clock::now_ms`] without an interrupt. The tick rate differs between
//! silicon and QEMU, and the board tells them apart by RCC_CR.HSIRDY, which is set on silicon
//! whenever the core runs on the HSI (always, out of reset) and reads 0 under QEMU:
//! - silicon: the core clock is the HSI, 16 MHz ([`HSI_HZ`]); SysTick wraps every 1.05 s;
//! - QEMU `netduinoplus2`: the machine's system clock is fixed at 168 MHz whatever RCC says
//!   ([`QEMU_SYSCLK_HZ`]); SysTick wraps every 0.1 s, and the main loop reads the clock
//!   after every byte and whenever idle, far more often than that, except inside a robot step
//!   (milliseconds).

use core::sync::atomic::{AtomicBool, AtomicU32, Ordering};

use stm32f4::stm32f405 as pac;

/// The reset clock: the internal 16 MHz RC oscillator (HSI), SYSCLK = HCLK = PCLK2.
pub const HSI_HZ: u32 = 16_000_000;

/// The core clock QEMU's `netduinoplus2` runs SysTick from (its fixed `SYSCLK`; the RCC is
/// not emulated).
pub const QEMU_SYSCLK_HZ: u32 = 168_000_000;

/// Line speed.
pub const BAUD: u32 = 115_200;

/// USART1's BRR for `pclk_hz` and `baud` with 16× oversampling: USARTDIV = pclk / (16 ·
/// baud) as 12.4 fixed point, i.e. round(pclk / baud). 16 MHz → 0x8B.
pub const fn brr(pclk_hz: u32, baud: u32) -> u16 {
    ((pclk_hz + baud / 2) / baud) as u16
}

const _: () = assert!(brr(HSI_HZ, BAUD) == 0x8B);
// At 84 MHz (PCLK2 with the PLL at 168 MHz): 0x2D9, as in the reference manual's table.
const _: () = assert!(brr(84_000_000, BAUD) == 0x2D9);

/// Set once USART1 is up: before that, a write would touch a clock-gated peripheral.
static UART_UP: AtomicBool = AtomicBool::new(false);

/// SysTick ticks per millisecond, set by [`init`] (silicon or QEMU).
static TICKS_PER_MS: AtomicU32 = AtomicU32::new(HSI_HZ / 1000);

/// USART1's registers (after [`init`] has enabled its clock).
fn usart1() -> &'static pac::usart1::RegisterBlock {
    // SAFETY: the PAC's fixed address of USART1; only this module touches it, from the main
    // loop and the panic handler (single core, no interrupts use it). `take` in `init` keeps
    // the rest of the PAC's ownership rules.
    unsafe { &*pac::USART1::ptr() }
}

/// Brings up USART1 at [`BAUD`] 8N1 on PA9/PA10 and starts SysTick for [`super::Clock`]. Call once,
/// before any other function here.
pub fn init() {
    // `take` is `None` only when called twice; then everything is already up.
    let Some(dp) = pac::Peripherals::take() else {
        return;
    };
    let on_silicon = dp.RCC.cr().read().hsirdy().bit_is_set();
    let core_hz = if on_silicon { HSI_HZ } else { QEMU_SYSCLK_HZ };
    TICKS_PER_MS.store(core_hz / 1000, Ordering::Relaxed);

    // Clocks for GPIO port A (AHB1ENR bit 0) and USART1 (APB2ENR bit 4); the read back
    // makes sure the enable took effect before the peripherals are touched (RM0090's
    // two-cycle delay after a clock enable).
    dp.RCC.ahb1enr().modify(|_, w| w.gpioaen().set_bit());
    dp.RCC.apb2enr().modify(|_, w| w.usart1en().set_bit());
    let _ = dp.RCC.apb2enr().read();

    // PA9 = USART1_TX, PA10 = USART1_RX: alternate function 7; TX push-pull at medium speed,
    // RX with a pull-up (an unconnected line idles high instead of reading noise).
    dp.GPIOA
        .afrh()
        .modify(|_, w| w.afrh9().af7().afrh10().af7());
    dp.GPIOA
        .ospeedr()
        .modify(|_, w| w.ospeedr9().medium_speed());
    dp.GPIOA.pupdr().modify(|_, w| w.pupdr10().pull_up());
    dp.GPIOA
        .moder()
        .modify(|_, w| w.moder9().alternate().moder10().alternate());

    // 8N1, 16× oversampling (CR1 reset values but UE/TE/RE), the divisor, then enable.
    let uart = &dp.USART1;
    uart.cr1().reset();
    uart.cr2().reset();
    uart.cr3().reset();
    uart.brr().write(|w| {
        let div = brr(HSI_HZ, BAUD);
        w.div_mantissa()
            .set(div >> 4)
            .div_fraction()
            .set((div & 0xF) as u8)
    });
    uart.cr1()
        .write(|w| w.ue().set_bit().te().set_bit().re().set_bit());
    UART_UP.store(true, Ordering::Release);
    super::systick::start_counter();
}

/// SysTick ticks per millisecond, as [`init`] found the core clock, for [`super::Clock`].
pub fn ticks_per_ms() -> u32 {
    TICKS_PER_MS.load(Ordering::Relaxed)
}

/// SysTick's clock (Hz), as [`init`] found it: [`QEMU_SYSCLK_HZ`] under QEMU, [`HSI_HZ`] on
/// silicon. For the `cycles` feature: under QEMU's `-icount shift=0` one tick is
/// 1e9 / 168e6 ≈ 5.95 instructions; on silicon a tick is a core cycle.
#[cfg(feature = "cycles")]
pub fn systick_hz() -> u32 {
    TICKS_PER_MS.load(Ordering::Relaxed) * 1000
}

/// The panic handler's stop: sends the precomputed `CoreMsg::Stop(Panic)` frame, if the UART
/// is up. (The motors are the host's here; a board that drives them would drop their
/// enable line first.)
pub fn panic_stop() {
    if UART_UP.load(Ordering::Acquire) {
        write_all(hil_protocol::stop_frame(hil_protocol::StopReason::Panic));
    }
}

/// The next received byte, if any (does not block). Reading SR then DR also clears an
/// overrun, framing or noise error; the byte is passed on as it is and the frame CRC rejects
/// it.
pub fn read_byte() -> Option<u8> {
    let uart = usart1();
    if uart.sr().read().rxne().bit_is_set() {
        Some(uart.dr().read().dr().bits() as u8)
    } else {
        None
    }
}

/// Writes every byte, blocking while the transmit data register is full.
pub fn write_all(bytes: &[u8]) {
    let uart = usart1();
    for &b in bytes {
        while uart.sr().read().txe().bit_is_clear() {}
        uart.dr().write(|w| w.dr().set(u16::from(b)));
    }
}

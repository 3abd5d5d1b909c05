//! The `cycles` feature: SysTick timestamps of the parts of every robot step, logged over
//! defmt (one line per robot step, after the step, outside the timed parts).
//!
//! Under QEMU with `-icount shift=0` every instruction advances the virtual clock by 1 ns, so
//! one SysTick tick is `1e9 / f_core` instructions: 20 on the LM3S6965 at the 50 MHz core
//! clock of this feature (see `board::init`), 5.95 on QEMU's `netduinoplus2`, whose STM32F405
//! runs at a fixed 168 MHz. At boot the feature logs the ticks of a loop of a known number of
//! instructions and the clock (`board::systick_hz`), which checks that factor. `cargo xtask
//! perf` runs a rescue episode on such an image and turns the lines into the table of
//! docs/decisions/0010-instruction-counts.md.
//!
//! The counts per part include the reading of the counter (a few instructions per boundary);
//! the decoding is timed byte by byte (every `HostMsgDecoder::push`), so its sum carries the
//! rounding of one tick per byte, unbiased but noisy.

use brain_core::{Observer, Phase};

use crate::board;

/// The parts of a robot step that [`Observer::phase`] marks.
const PARTS: usize = Phase::PARTS.len();

/// Ticks from the reading `from` to now.
fn since(from: u32) -> u32 {
    from.wrapping_sub(board::ticks()) & board::TICKS_MASK
}

/// The ticks of one robot step, by part.
pub struct StepTicks {
    /// Decoding the bytes since the last robot step (the `Sensors` frame's, mostly).
    decode: u32,
    /// Each part of `Brain::step_observed`, in [`Phase::PARTS`] order.
    parts: [u32; PARTS],
    /// Encoding the `Command` frame.
    encode: u32,
    /// The whole `Server::sensors` call: the step, the encoding and the server's own work.
    handler: u32,
    /// The part that runs, and when it started.
    current: Option<(usize, u32)>,
    /// Whether a robot step ran since the last log line.
    stepped: bool,
    /// Robot steps since `Configure`.
    steps: u32,
}

impl StepTicks {
    /// Nothing timed yet.
    pub const fn new() -> Self {
        StepTicks {
            decode: 0,
            parts: [0; PARTS],
            encode: 0,
            handler: 0,
            current: None,
            stepped: false,
            steps: 0,
        }
    }

    /// A new brain: the counts start again.
    pub fn clear(&mut self) {
        *self = StepTicks::new();
    }

    /// One decoder call (one byte) that started at `t0` is done.
    pub fn decoded(&mut self, t0: u32) {
        self.decode += since(t0);
    }

    /// The encoding of the `Command` that started at `t0` is done.
    pub fn encoded(&mut self, t0: u32) {
        self.encode = since(t0);
    }

    /// The `Sensors` handler that started at `t0` is done; whether it stepped the brain.
    pub fn handled(&mut self, t0: u32) -> bool {
        self.handler = since(t0);
        self.stepped
    }

    /// Logs the last robot step's ticks and starts the next step's count.
    pub fn log(&mut self) {
        self.steps += 1;
        let p = &self.parts;
        info!(
            "cycles: step {=u32} ticks: decode {=u32} eb {=u32} evaluation {=u32} mb {=u32} \
             bsn {=u32} fb {=u32} behavior {=u32} telemetry {=u32} encode {=u32} \
             handler {=u32}",
            self.steps,
            self.decode,
            p[0],
            p[1],
            p[2],
            p[3],
            p[4],
            p[5],
            p[6],
            self.encode,
            self.handler
        );
        self.decode = 0;
        self.stepped = false;
    }
}

impl<S: brain_core::Scalar> Observer<S> for StepTicks {
    fn phase(&mut self, p: Phase) {
        let now = board::ticks();
        if let Some((i, t0)) = self.current {
            self.parts[i] = t0.wrapping_sub(now) & board::TICKS_MASK;
        }
        // `Phase::Done` is the one past the parts.
        let i = p as usize;
        self.current = (i < PARTS).then_some((i, now));
        self.stepped |= p == Phase::Done;
    }
}

/// Logs the ticks of a loop of `2 * ITERATIONS` instructions: the calibration of ticks
/// against instructions.
pub fn calibrate() {
    const ITERATIONS: u32 = 1_000_000;
    let ticks = board::calibration_loop(ITERATIONS);
    info!(
        "cycles: calibration {=u32} instructions in {=u32} ticks at {=u32} Hz",
        2 * ITERATIONS,
        ticks,
        board::systick_hz()
    );
}

//! The fail-safe: when the core stops the robot by itself, and the frames it sends then.
//!
//! # The rule
//! Once configured ([`HostMsg::Configure`](crate::HostMsg::Configure)) and after the first
//! [`HostMsg::Sensors`](crate::HostMsg::Sensors), a core that receives no valid `Sensors`
//! within its timeout after answering the last one commands zero velocity and says so with
//! [`CoreMsg::Stop`](crate::CoreMsg::Stop)`(`[`StopReason::SensorTimeout`](crate::StopReason)`)`,
//! **once** per silence. The brain keeps its state: the next valid `Sensors` is answered as
//! usual and continues the episode (and re-arms the timeout). `Configure` and `Reset`
//! disarm it until the next `Sensors`; queries, bad frames and `Hello` do not feed it.
//!
//! The core reports its timeout in [`CoreMsg::HelloAck`](crate::CoreMsg::HelloAck)
//! (`failsafe_ms`), so a host never has to assume it; [`FAILSAFE_TIMEOUT_MS`] is the value
//! this project's firmware uses.
//!
//! # Who owns the motors
//! In the simulator the motors are the host's: the stop is the message (the host's robot
//! model may act on it). On a real coprocessor the board layer would also drop the
//! motor-enable line at the same moment, so the robot stops even if the host is dead.

use crate::msg::StopReason;

/// The firmware's fail-safe timeout: 500 ms.
///
/// - **Long enough** never to fire in a healthy session: under QEMU a robot step takes about
///   1 ms on the wire and well under 1 ms of host physics and sensing in release (a few ms in
///   a debug build); the slowest host step seen is two orders of magnitude below 500 ms, so
///   a stop means the host really is gone (or stuck), not that it is slow.
/// - **Short enough** to matter: a P3-AT at its top speed of 0.7 m/s covers 35 cm in 500 ms
///   before the stop, about its own body length — the distance at which the sonar ring
///   already treats an obstacle as close.
pub const FAILSAFE_TIMEOUT_MS: u16 = 500;

// A P3-AT at 0.7 m/s (700 mm/s) covers at most 35 cm before the stop.
const _: () = assert!(700 * FAILSAFE_TIMEOUT_MS as u32 / 1000 <= 350);

/// The bytes of a [`stop_frame`], delimiter included.
pub const STOP_FRAME_LEN: usize = 8;

/// The frame of [`CoreMsg::Stop`](crate::CoreMsg::Stop)`(reason)`, delimiter included,
/// precomputed: a core writes it to the line as it is. A panic handler cannot trust the
/// encoder's state (and must not pull in `core::fmt`); the fail-safe saves a second
/// instance of the encoder (about 650 bytes of flash on the Cortex-M3). `tests/failsafe.rs`
/// checks both frames against [`encode`](crate::encode).
pub const fn stop_frame(reason: StopReason) -> &'static [u8; STOP_FRAME_LEN] {
    match reason {
        StopReason::SensorTimeout => &[0x02, 0x05, 0x05, 0x79, 0x8e, 0x49, 0xac, 0x00],
        StopReason::Panic => &[0x07, 0x05, 0x01, 0x7a, 0x0d, 0x22, 0x5e, 0x00],
    }
}

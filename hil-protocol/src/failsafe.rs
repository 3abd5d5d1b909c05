//! The fail-safe: when the core stops the robot by itself, and the frame it sends when it
//! cannot run the encoder.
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

/// The frame of [`CoreMsg::Stop`](crate::CoreMsg::Stop)`(`[`StopReason::Panic`](crate::StopReason)`)`,
/// delimiter included, precomputed: a panic handler writes it to the line as it is, without
/// the encoder (whose state it cannot trust) and without `core::fmt`. `tests/failsafe.rs`
/// checks it against [`encode`](crate::encode).
pub const STOP_PANIC_FRAME: [u8; 8] = [0x07, 0x05, 0x01, 0x7a, 0x0d, 0x22, 0x5e, 0x00];

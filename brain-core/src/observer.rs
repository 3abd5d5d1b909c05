//! The observer hook: a caller records every network step without the core storing anything.
//!
//! Every method has a no-op default, so an observer implements only what it records, and
//! `()` is the observer that records nothing (it compiles away).

use crate::bsn::Bsn;
use crate::mb::MushroomBody;
use crate::scalar::Scalar;

/// The parts of one robot step of [`crate::Brain::step_observed`], in the order they run.
///
/// [`Observer::phase`] is called with each part as it starts, and with [`Phase::Done`] when
/// the step is over: the time between two calls is the cost of the part named by the first
/// (the firmware's `cycles` feature reads its clock there).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Phase {
    /// The ellipsoid body's path integration of the odometry.
    Eb,
    /// The drives and the evaluation of the last behavior (the BSN's bias).
    Evaluation,
    /// The mushroom bodies' robot step (its network steps).
    Mb,
    /// The behavior selection network's robot step (its network steps).
    Bsn,
    /// Vision: the protocerebral bridge and the fan-shaped body.
    Fb,
    /// The behaviors: the choice of the motor command.
    Behavior,
    /// The telemetry, the state digest included.
    Telemetry,
    /// The robot step is over.
    Done,
}

impl Phase {
    /// Every part of a robot step, in order ([`Phase::Done`] excluded).
    pub const PARTS: [Phase; 7] = [
        Phase::Eb,
        Phase::Evaluation,
        Phase::Mb,
        Phase::Bsn,
        Phase::Fb,
        Phase::Behavior,
        Phase::Telemetry,
    ];
}

/// Sees the networks after every network step (potentials, spikes, weights through the
/// networks' read accessors), and the boundaries of the parts of a robot step.
pub trait Observer<S: Scalar> {
    /// Called as part `p` of a robot step starts, and with [`Phase::Done`] at its end.
    fn phase(&mut self, _p: Phase) {}
    /// Called after each network step of a mushroom body.
    fn mb_step<const O: usize>(&mut self, _mb: &MushroomBody<S, O>) {}
    /// Called after each network step of a behavior selection network.
    fn bsn_step<const N: usize>(&mut self, _bsn: &Bsn<S, N>) {}
}

/// Records nothing.
impl<S: Scalar> Observer<S> for () {}

impl<S: Scalar, T: Observer<S>> Observer<S> for &mut T {
    fn phase(&mut self, p: Phase) {
        (**self).phase(p);
    }
    fn mb_step<const O: usize>(&mut self, mb: &MushroomBody<S, O>) {
        (**self).mb_step(mb);
    }
    fn bsn_step<const N: usize>(&mut self, bsn: &Bsn<S, N>) {
        (**self).bsn_step(bsn);
    }
}

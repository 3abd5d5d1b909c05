//! The observer hook: a caller records every network step without the core storing anything.
//!
//! Every method has a no-op default, so an observer implements only what it records, and
//! `()` is the observer that records nothing (it compiles away).

use crate::bsn::Bsn;
use crate::mb::MushroomBody;
use crate::scalar::Scalar;

/// Sees the networks after every network step (potentials, spikes, weights through the
/// networks' read accessors).
pub trait Observer<S: Scalar> {
    /// Called after each network step of a mushroom body.
    fn mb_step<const O: usize>(&mut self, _mb: &MushroomBody<S, O>) {}
    /// Called after each network step of a behavior selection network.
    fn bsn_step<const N: usize>(&mut self, _bsn: &Bsn<S, N>) {}
}

/// Records nothing.
impl<S: Scalar> Observer<S> for () {}

impl<S: Scalar, T: Observer<S>> Observer<S> for &mut T {
    fn mb_step<const O: usize>(&mut self, mb: &MushroomBody<S, O>) {
        (**self).mb_step(mb);
    }
    fn bsn_step<const N: usize>(&mut self, bsn: &Bsn<S, N>) {
        (**self).bsn_step(bsn);
    }
}

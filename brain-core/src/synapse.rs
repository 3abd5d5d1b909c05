//! Alpha synapse (MODEL.md §3): two state variables per presynaptic neuron.
//!
//! ```text
//! x ← x (1 − 1/τ_s) + (1 if the presynaptic neuron spiked this step)
//! s ← s + (e x − s) / τ_s          (a single spike peaks at s ≈ 1, about τ_s steps later)
//! I_j = I_ext_j + Σ_i w_ij s_i
//! ```
//! `x` is updated first, so a spike enters `s` in the step it happens.

use crate::scalar::{Coef, Scalar, way};

/// Synapse parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct SynapseConfig {
    /// Time constant τ_s in network steps [P: 800 ms at 20 ms per step = 40 steps].
    pub tau: f64,
}

impl SynapseConfig {
    /// The defaults: the values in the fields' documentation.
    pub const DEFAULT: SynapseConfig = SynapseConfig { tau: 40.0 };
}

impl Default for SynapseConfig {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// [`SynapseConfig`] converted into the working arithmetic.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SynapseParams<S: Scalar> {
    /// `1 − 1/τ_s`.
    x_decay: Coef<S>,
    /// `1/τ_s`.
    inv_tau: Coef<S>,
    /// Euler's number, which makes a single spike peak at 1.
    e: Coef<S>,
    /// Whether the three parameters take the ways of the default τ_s = 40 in fixed point
    /// (`x_decay` a fraction, `e` a split product, `1/τ_s` the high word), for which
    /// [`AlphaSynapse::step`] has a step of its own (as the neuron has, docs/decisions/0010).
    /// Set from the parameters themselves, which cannot change afterwards.
    usual_ways: bool,
}

/// The ways to multiply ([`Coef::way`]) of `x_decay`, `e` and `1/τ_s` for which the synapse
/// step is compiled with them.
const USUAL_WAYS: [u8; 3] = [way::FRACTION, way::SPLIT, way::HIGH];

/// The values a [`SynapseConfig`] derives, computed once in `f64`
/// (at compile time for a [`PreparedConfig`](crate::brain::PreparedConfig)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SynapseDerived {
    /// `1 − 1/τ_s`.
    pub x_decay: f64,
    /// `1/τ_s`.
    pub inv_tau: f64,
}

impl SynapseConfig {
    /// The derived values; τ_s below 1 step is treated as 1.
    pub const fn derive(&self) -> SynapseDerived {
        let tau = if self.tau >= 1.0 { self.tau } else { 1.0 };
        SynapseDerived {
            x_decay: 1.0 - 1.0 / tau,
            inv_tau: 1.0 / tau,
        }
    }
}

impl<S: Scalar> SynapseParams<S> {
    /// Converts the configuration; τ_s below 1 step is treated as 1.
    pub fn new(cfg: &SynapseConfig) -> Self {
        Self::with(&cfg.derive())
    }

    /// [`new`](Self::new) from the configuration's derived values.
    pub(crate) fn with(derived: &SynapseDerived) -> Self {
        let (x_decay, inv_tau, e) = (
            Coef::new(derived.x_decay),
            Coef::new(derived.inv_tau),
            Coef::new(core::f64::consts::E),
        );
        SynapseParams {
            x_decay,
            inv_tau,
            e,
            usual_ways: [x_decay.way(), e.way(), inv_tau.way()] == USUAL_WAYS,
        }
    }
}

/// The alpha-function state of one presynaptic neuron's output.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AlphaSynapse<S> {
    /// Rise variable `x`.
    pub x: S,
    /// Synaptic activation `s`, the factor of every weight from this neuron.
    pub s: S,
}

impl<S: Scalar> AlphaSynapse<S> {
    /// Advances one network step, given whether the presynaptic neuron spiked.
    #[inline]
    pub fn step(&mut self, p: &SynapseParams<S>, spiked: bool) {
        // Compiled on 32-bit targets only, in an arithmetic with ways (`Scalar::HAS_WAYS`).
        // On a 64-bit host this step compiled for its ways gained nothing in fixed point and
        // made the f64 MB 7 % slower (`network_bench`), where the neuron's gains fixed point
        // 15–18 % and costs f64 nothing.
        #[cfg(target_pointer_width = "32")]
        if S::HAS_WAYS && p.usual_ways {
            use way::{FRACTION, HIGH, SPLIT};
            self.step_by::<FRACTION, SPLIT, HIGH>(p, spiked);
            return;
        }
        self.step_by::<{ way::ANY }, { way::ANY }, { way::ANY }>(p, spiked);
    }

    /// [`step`](Self::step) with `x_decay`, `e` and `1/τ_s` multiplied the ways `X`, `E`
    /// and `T` ([`Coef::times_by_way`]), each the parameter's own or `way::ANY`.
    #[inline(always)]
    fn step_by<const X: u8, const E: u8, const T: u8>(
        &mut self,
        p: &SynapseParams<S>,
        spiked: bool,
    ) {
        self.x = p.x_decay.times_by_way::<X>(self.x);
        if spiked {
            self.x += S::ONE;
        }
        self.s += p
            .inv_tau
            .times_by_way::<T>(p.e.times_by_way::<E>(self.x) - self.s);
    }

    /// [`step`](Self::step), skipped where its result is known: `rest` is `true` once a step
    /// without a presynaptic spike left `x` and `s` unchanged, bit for bit (in fixed point the
    /// decays stop at a few units of the last place after a silence). Until the next spike
    /// every step would leave them unchanged again. `rest` must start as `false` and go with
    /// this synapse and `p` only.
    #[inline]
    pub fn step_unless_at_rest(&mut self, p: &SynapseParams<S>, spiked: bool, rest: &mut bool) {
        if *rest && !spiked {
            return;
        }
        let (x, s) = (self.x.to_bits_u64(), self.s.to_bits_u64());
        self.step(p, spiked);
        *rest = !spiked && self.x.to_bits_u64() == x && self.s.to_bits_u64() == s;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scalar::Fixed;

    fn single_spike_response<S: Scalar>() -> (usize, f64) {
        let p = SynapseParams::<S>::new(&SynapseConfig::default());
        let mut syn = AlphaSynapse::<S>::default();
        let mut best = (0, 0.0);
        for t in 0..400 {
            syn.step(&p, t == 0);
            if syn.s.to_f64() > best.1 {
                best = (t, syn.s.to_f64());
            }
        }
        best
    }

    /// `step_unless_at_rest` against `step`, bit for bit, over spikes and long silences;
    /// returns how many steps it skipped.
    fn skipping_matches_stepping<S: Scalar>() -> usize {
        let p = SynapseParams::<S>::new(&SynapseConfig::default());
        let (mut plain, mut memo) = (AlphaSynapse::<S>::default(), AlphaSynapse::<S>::default());
        let (mut rest, mut skipped) = (false, 0);
        for t in 0..5000 {
            let spiked = matches!(t, 10 | 15 | 900 | 2500..=2504);
            skipped += usize::from(rest && !spiked);
            plain.step(&p, spiked);
            memo.step_unless_at_rest(&p, spiked, &mut rest);
            assert_eq!(plain.x.to_bits_u64(), memo.x.to_bits_u64(), "x at {t}");
            assert_eq!(plain.s.to_bits_u64(), memo.s.to_bits_u64(), "s at {t}");
        }
        skipped
    }

    #[test]
    fn the_default_synapse_in_fixed_point_has_its_own_step() {
        assert!(SynapseParams::<Fixed>::new(&SynapseConfig::default()).usual_ways);
        // τ_s = 0.5 is taken as 1: x_decay = 0, 1/τ_s = 1.
        assert!(!SynapseParams::<Fixed>::new(&SynapseConfig { tau: 0.5 }).usual_ways);
        assert!(!SynapseParams::<f64>::new(&SynapseConfig::default()).usual_ways);
    }

    #[test]
    fn a_synapse_at_rest_is_skipped_with_the_same_results() {
        // In fixed point the decays stop at a few units of the last place after a silence.
        assert!(skipping_matches_stepping::<Fixed>() > 1000);
        skipping_matches_stepping::<f64>();
    }

    #[test]
    fn single_spike_peaks_near_one_after_tau() {
        for (t, peak) in [
            single_spike_response::<f64>(),
            single_spike_response::<Fixed>(),
        ] {
            assert!((38..=41).contains(&t), "peak at step {t}");
            assert!((peak - 1.0).abs() < 0.02, "peak {peak}");
        }
    }
}

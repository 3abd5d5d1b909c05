//! Pair-based STDP with traces, and the periodic weight decay (MODEL.md §4).
//!
//! ```text
//! pre trace  p_i ← p_i exp(−1/τ₊) + 1 on a spike of i
//! post trace q_j ← q_j exp(−1/τ₋) + 1 on a spike of j
//! on a spike of j (post):  w_ij ← w_ij + A₊ p_i
//! on a spike of i (pre):   w_ij ← w_ij − A₋ q_j
//! clip w_ij to [0, w_max]
//! every `decay_period` steps: w_ij ← w_ij · (1 − decay)
//! ```
//! Within one network step the traces decay first, the weights change with the decayed
//! traces, and only then are this step's spikes added to the traces: simultaneous pre and
//! post spikes (Δt = 0) change nothing.
//!
//! Potentiation can be *gated* per postsynaptic neuron (a third factor): the caller says, each
//! step, which postsynaptic neurons may potentiate; depression is never gated. The mushroom
//! bodies use this for dopamine-like reinforcement (see [`crate::mb::LtpGate`]).

use crate::const_math;
use crate::scalar::{Coef, Scalar};

/// STDP and decay parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct StdpConfig {
    /// Potentiation amplitude A₊ [R: 0.8, see docs/decisions/0003].
    pub a_plus: f64,
    /// Depression amplitude A₋ [R: 0.2].
    pub a_minus: f64,
    /// Pre-trace time constant τ₊ in network steps [R: 20].
    pub tau_plus: f64,
    /// Post-trace time constant τ₋ in network steps [R: 20].
    pub tau_minus: f64,
    /// Upper weight bound [R: 20].
    pub w_max: f64,
    /// Initial plastic weight [P: 0.05].
    pub w_init: f64,
    /// Fraction of its value a plastic weight loses every `decay_period` steps [P: 1 %].
    pub decay: f64,
    /// Network steps between two decays [P: 100].
    pub decay_period: u32,
}

impl StdpConfig {
    /// The defaults: the values in the fields' documentation.
    pub const DEFAULT: StdpConfig = StdpConfig {
        a_plus: 0.8,
        a_minus: 0.2,
        tau_plus: 20.0,
        tau_minus: 20.0,
        w_max: 20.0,
        w_init: 0.05,
        decay: 0.01,
        decay_period: 100,
    };
}

impl Default for StdpConfig {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// [`StdpConfig`] converted into the working arithmetic.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StdpParams<S: Scalar> {
    a_plus: Coef<S>,
    a_minus: Coef<S>,
    pre_decay: Coef<S>,
    post_decay: Coef<S>,
    w_max: S,
    w_init: S,
    keep: Coef<S>,
    decay_period: u32,
}

/// The values a [`StdpConfig`] derives, computed once in `f64`
/// (at compile time for a [`PreparedConfig`](crate::brain::PreparedConfig)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StdpDerived {
    /// `exp(−1/τ₊)` (0 for τ₊ ≤ 0).
    pub pre_decay: f64,
    /// `exp(−1/τ₋)` (0 for τ₋ ≤ 0).
    pub post_decay: f64,
    /// `1 − decay`.
    pub keep: f64,
    /// The upper weight bound, at least 0.
    pub w_max: f64,
}

/// `exp(−1/τ)`, 0 for τ ≤ 0.
const fn trace_decay(tau: f64) -> f64 {
    if tau > 0.0 {
        const_math::exp(-1.0 / tau)
    } else {
        0.0
    }
}

impl StdpConfig {
    /// The derived values.
    pub const fn derive(&self) -> StdpDerived {
        StdpDerived {
            pre_decay: trace_decay(self.tau_plus),
            post_decay: trace_decay(self.tau_minus),
            keep: 1.0 - self.decay,
            w_max: self.w_max.max(0.0),
        }
    }
}

impl<S: Scalar> StdpParams<S> {
    /// Converts the configuration.
    pub fn new(cfg: &StdpConfig) -> Self {
        Self::with(cfg, &cfg.derive())
    }

    /// The largest weight, which bounds every weight of a [`PlasticSynapses`] (each is set,
    /// initialised, learned and decayed with the clip to `[0, w_max]`).
    pub fn w_max(&self) -> S {
        self.w_max
    }

    /// [`new`](Self::new) with `derived = cfg.derive()` computed beforehand.
    pub(crate) fn with(cfg: &StdpConfig, derived: &StdpDerived) -> Self {
        StdpParams {
            a_plus: Coef::new(cfg.a_plus),
            a_minus: Coef::new(cfg.a_minus),
            pre_decay: Coef::new(derived.pre_decay),
            post_decay: Coef::new(derived.post_decay),
            w_max: S::from_f64(derived.w_max),
            w_init: S::from_f64(cfg.w_init),
            keep: Coef::new(derived.keep),
            decay_period: cfg.decay_period,
        }
    }
}

/// Which traces of a [`PlasticSynapses`] are known to be at rest (see
/// [`PlasticSynapses::step_unless_at_rest`]).
#[derive(Clone, Copy, Debug)]
pub struct TracesAtRest<const PRE: usize, const POST: usize> {
    pre: [bool; PRE],
    post: [bool; POST],
}

impl<const PRE: usize, const POST: usize> Default for TracesAtRest<PRE, POST> {
    fn default() -> Self {
        TracesAtRest {
            pre: [false; PRE],
            post: [false; POST],
        }
    }
}

/// One step of the traces' decay, skipping the traces known to be at rest (`at_rest`, only
/// where state comes to rest, [`Scalar::NEURONS_REST`]: in f64 a trace's decay does not stop
/// short of the subnormals, and the test would only cost). Returns whether every trace was
/// given back bit for bit.
#[inline(always)]
fn decay_traces<S: Scalar, const K: usize>(
    traces: &mut [S; K],
    at_rest: &mut [bool; K],
    decay: Coef<S>,
) -> bool {
    let mut all_kept = true;
    for (t, at_rest) in traces.iter_mut().zip(at_rest) {
        if S::NEURONS_REST && *at_rest {
            continue;
        }
        let next = decay * *t;
        let kept = next.to_bits_u64() == t.to_bits_u64();
        all_kept &= kept;
        if S::NEURONS_REST {
            *at_rest = kept;
        }
        *t = next;
    }
    all_kept
}

/// Adds one to the trace of every neuron that spiked (which then is no longer at rest).
#[inline(always)]
fn raise_traces<S: Scalar, const K: usize>(
    traces: &mut [S; K],
    spiked: &[bool; K],
    at_rest: &mut [bool; K],
) {
    for ((t, &spiked), at_rest) in traces.iter_mut().zip(spiked).zip(at_rest) {
        if spiked {
            *t += S::ONE;
            if S::NEURONS_REST {
                *at_rest = false;
            }
        }
    }
}

/// A fully connected bank of plastic synapses from `PRE` neurons to `POST` neurons, with
/// their STDP traces. Weight `w[i][j]` is from presynaptic `i` to postsynaptic `j`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlasticSynapses<S: Scalar, const PRE: usize, const POST: usize> {
    w: [[S; POST]; PRE],
    pre_trace: [S; PRE],
    post_trace: [S; POST],
    steps_since_decay: u32,
}

impl<S: Scalar, const PRE: usize, const POST: usize> PlasticSynapses<S, PRE, POST> {
    /// All weights at `w_init` (clipped to `[0, w_max]`), traces at zero.
    pub fn new(p: &StdpParams<S>) -> Self {
        PlasticSynapses {
            w: [[p.w_init.clamp_to(S::ZERO, p.w_max); POST]; PRE],
            pre_trace: [S::ZERO; PRE],
            post_trace: [S::ZERO; POST],
            steps_since_decay: 0,
        }
    }

    /// The weight from presynaptic `pre` to postsynaptic `post`.
    #[inline]
    pub fn weight(&self, pre: usize, post: usize) -> S {
        self.w[pre][post]
    }

    /// All weights, `[pre][post]`.
    #[inline]
    pub fn weights(&self) -> &[[S; POST]; PRE] {
        &self.w
    }

    /// Sets one weight (clipped to `[0, w_max]`), e.g. to start from a learned state.
    pub fn set_weight(&mut self, p: &StdpParams<S>, pre: usize, post: usize, w: S) {
        if pre < PRE && post < POST {
            self.w[pre][post] = w.clamp_to(S::ZERO, p.w_max);
        }
    }

    /// The total synaptic input `Σ_i w_ij s_i` of postsynaptic neuron `post`.
    #[inline]
    pub fn input(&self, post: usize, s: &[S; PRE]) -> S {
        let mut sum = S::ZERO;
        for (row, &si) in self.w.iter().zip(s) {
            sum += row[post] * si;
        }
        sum
    }

    /// [`input`](Self::input) where the caller has shown that no product and no partial sum
    /// can leave the range (every weight is inside `[0, w_max]`): without saturation
    /// ([`Scalar::add_in_range`]), the same bits.
    #[inline(always)]
    pub fn input_in_range(&self, post: usize, s: &[S; PRE]) -> S {
        let mut sum = S::ZERO;
        for (row, &si) in self.w.iter().zip(s) {
            sum = sum.add_in_range(row[post].mul_in_range(si));
        }
        sum
    }

    /// One network step of learning, given this step's spikes and which postsynaptic neurons
    /// may potentiate (`ltp_open`); applies the periodic decay. Returns whether the step was
    /// *still*: no spike, no decay, and every trace's decay gave the trace back bit for bit
    /// (in fixed point a trace stops at a few units of the last place after a silence). A
    /// still step's successor without spikes and without the decay is still too, and
    /// changes nothing but the decay's count ([`count_towards_decay`](Self::count_towards_decay)).
    pub fn step(
        &mut self,
        p: &StdpParams<S>,
        pre: &[bool; PRE],
        post: &[bool; POST],
        ltp_open: &[bool; POST],
    ) -> bool {
        self.step_unless_at_rest(p, pre, post, ltp_open, &mut TracesAtRest::default())
    }

    /// [`step`](Self::step), with the traces' decays skipped where they are known to give the
    /// trace back bit for bit (`rest`: a trace whose last decay did, and which no spike has
    /// raised since). `rest` must start as [`TracesAtRest::default`] and go with these
    /// synapses and `p` only.
    pub fn step_unless_at_rest(
        &mut self,
        p: &StdpParams<S>,
        pre: &[bool; PRE],
        post: &[bool; POST],
        ltp_open: &[bool; POST],
        rest: &mut TracesAtRest<PRE, POST>,
    ) -> bool {
        let pre_kept = decay_traces(&mut self.pre_trace, &mut rest.pre, p.pre_decay);
        let post_kept = decay_traces(&mut self.post_trace, &mut rest.post, p.post_decay);
        // Without a spike no weight changes: every weight is already inside [0, w_max] (set,
        // initialised and decayed with the clip), so the clip alone would give it back
        // unchanged. Most network steps have no spike.
        let spiked = pre.iter().chain(post).any(|&spiked| spiked);
        if spiked {
            for (i, row) in self.w.iter_mut().enumerate() {
                for (j, w) in row.iter_mut().enumerate() {
                    let mut next = *w;
                    if post[j] && ltp_open[j] {
                        next += p.a_plus * self.pre_trace[i];
                    }
                    if pre[i] {
                        next -= p.a_minus * self.post_trace[j];
                    }
                    *w = next.clamp_to(S::ZERO, p.w_max);
                }
            }
        }
        raise_traces(&mut self.pre_trace, pre, &mut rest.pre);
        raise_traces(&mut self.post_trace, post, &mut rest.post);
        if self.decay_due(p) {
            self.steps_since_decay = 0;
            for w in self.w.iter_mut().flatten() {
                *w = (p.keep * *w).clamp_to(S::ZERO, p.w_max);
            }
            return false;
        }
        self.count_towards_decay(p);
        pre_kept && post_kept && !spiked
    }

    /// Whether the next [`step`](Self::step) applies the periodic decay.
    #[inline]
    pub fn decay_due(&self, p: &StdpParams<S>) -> bool {
        p.decay_period != 0 && self.steps_since_decay + 1 >= p.decay_period
    }

    /// Counts a step without the decay towards the next one (there is none without a
    /// period). This is all that [`step`](Self::step) does after a still step, without
    /// spikes and when the decay is not [due](Self::decay_due): the weights and traces stay
    /// as they are.
    #[inline]
    pub fn count_towards_decay(&mut self, p: &StdpParams<S>) {
        if p.decay_period != 0 {
            self.steps_since_decay += 1;
        }
    }

    /// Feeds every weight and trace to `f` (for state digests).
    pub fn for_each_state(&self, mut f: impl FnMut(S)) {
        self.w.iter().flatten().for_each(|&w| f(w));
        self.pre_trace.iter().for_each(|&t| f(t));
        self.post_trace.iter().for_each(|&t| f(t));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scalar::Fixed;

    fn pair<S: Scalar>(pre_first: bool, dt: usize) -> f64 {
        let p = StdpParams::<S>::new(&StdpConfig {
            decay_period: 0,
            ..StdpConfig::default()
        });
        let mut syn = PlasticSynapses::<S, 1, 1>::new(&p);
        let w0 = syn.weight(0, 0).to_f64();
        for t in 0..=dt {
            let first = t == 0;
            let second = t == dt;
            let (pre, post) = if pre_first {
                (first, second)
            } else {
                (second, first)
            };
            syn.step(&p, &[pre], &[post], &[true]);
        }
        syn.weight(0, 0).to_f64() - w0
    }

    #[test]
    fn causal_pair_potentiates_acausal_depresses() {
        for dt in [1usize, 5, 20] {
            let expected = StdpConfig::default().a_plus * libm::exp(-(dt as f64) / 20.0);
            let up = pair::<f64>(true, dt);
            assert!((up - expected).abs() < 1e-12, "dt {dt}: {up}");
            let up_fx = pair::<Fixed>(true, dt);
            assert!((up_fx - expected).abs() < 1e-3, "dt {dt}: {up_fx}");
            // Depression is clipped at 0 from w_init = 0.05: A₋ e^{−dt/20} = 0.2 e^{−dt/20} > 0.05
            // for dt ≤ 20.
            assert!((pair::<f64>(false, dt) + 0.05).abs() < 1e-12);
        }
    }

    /// `step_unless_at_rest` against `step`, bit for bit, over spikes of every neuron and
    /// long silences; returns how many trace decays were skipped.
    fn skipping_matches_stepping<S: Scalar>() -> usize {
        let p = StdpParams::<S>::new(&StdpConfig::default());
        let (mut plain, mut memo) = (
            PlasticSynapses::<S, 2, 2>::new(&p),
            PlasticSynapses::<S, 2, 2>::new(&p),
        );
        let mut rest = TracesAtRest::default();
        let mut skipped = 0;
        for t in 0..6000 {
            let pre = [matches!(t, 10 | 12 | 3000), t == 1500];
            let post = [matches!(t, 11 | 3001), t == 14];
            skipped += rest.pre.iter().chain(&rest.post).filter(|&&r| r).count();
            let a = plain.step(&p, &pre, &post, &[true, false]);
            let b = memo.step_unless_at_rest(&p, &pre, &post, &[true, false], &mut rest);
            assert_eq!(a, b, "still at {t}");
            let bits = |s: &PlasticSynapses<S, 2, 2>| {
                let mut v = [0u64; 8];
                let mut n = 0;
                s.for_each_state(|x| {
                    v[n] = x.to_bits_u64();
                    n += 1;
                });
                v
            };
            assert_eq!(bits(&plain), bits(&memo), "state at {t}");
        }
        skipped
    }

    #[test]
    fn traces_at_rest_are_skipped_with_the_same_results() {
        // In fixed point a trace stops at a few units of the last place after a silence.
        assert!(skipping_matches_stepping::<Fixed>() > 10_000);
        skipping_matches_stepping::<f64>();
    }

    #[test]
    fn closed_gate_blocks_potentiation_only() {
        let p = StdpParams::<f64>::new(&StdpConfig::default());
        let mut syn = PlasticSynapses::<f64, 1, 2>::new(&p);
        syn.set_weight(&p, 0, 1, 1.0);
        // pre, then post on both: only the open column potentiates.
        syn.step(&p, &[true], &[false; 2], &[false, true]);
        syn.step(&p, &[false], &[true; 2], &[false, true]);
        assert_eq!(syn.weight(0, 0), 0.05);
        assert!(syn.weight(0, 1) > 1.5);
        // post, then pre: depression acts whatever the gate says.
        syn.step(&p, &[true], &[false; 2], &[false; 2]);
        assert!(syn.weight(0, 0) < 0.05);
    }

    #[test]
    fn decay_is_one_percent_per_period() {
        let p = StdpParams::<f64>::new(&StdpConfig::default());
        let mut syn = PlasticSynapses::<f64, 2, 2>::new(&p);
        syn.set_weight(&p, 1, 0, 10.0);
        for _ in 0..300 {
            syn.step(&p, &[false; 2], &[false; 2], &[true; 2]);
        }
        assert!((syn.weight(1, 0) - 10.0 * 0.99f64.powi(3)).abs() < 1e-12);
        assert!((syn.weight(0, 1) - 0.05 * 0.99f64.powi(3)).abs() < 1e-12);
    }
}

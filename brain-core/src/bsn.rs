//! Behavior Selection Network (paper Fig. 11, MODEL.md §6).
//!
//! Drive `i` → input neuron `i` (current `g_drive · drive_i` plus Gaussian noise, σ = 2
//! \[P\]) → WTA neuron `j` through weight `W_ij` (drive `i` → behavior `j`, \[R\] reading of the
//! paper's indices). WTA neurons excite themselves (`Y_jj`) and inhibit each other (`Y_kj`,
//! WTA `k` → WTA `j`). A bias current per WTA neuron carries the behavior evaluation
//! ([`crate::eval`], MODEL.md §7).
//!
//! Read-out \[R\]: the selected behavior is the WTA neuron with the most spikes in the last
//! window of `window` network steps; a tie (or a silent window) keeps the previous choice,
//! and a challenger must beat the current winner's count by more than `switch_margin`
//! spikes (0 in the paper's test: the plain most-spikes rule).

use crate::neuron::{Izhikevich, NeuronConfig, NeuronDerived, NeuronParams, saturated_count};
use crate::noise::NoiseSource;
use crate::observer::Observer;
use crate::scalar::{Coef, Scalar, way, whole};
use crate::synapse::{AlphaSynapse, SynapseConfig, SynapseDerived, SynapseParams};

/// Parameters of a BSN with `N` drives and `N` behaviors.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct BsnConfig<const N: usize> {
    /// Neuron model of every BSN neuron [P: Izhikevich class I].
    pub neuron: NeuronConfig,
    /// Synapse time constant [P: 40 steps].
    pub synapse: SynapseConfig,
    /// `w[i][j]`: input neuron `i` (drive `i`) → WTA neuron `j` (behavior `j`) [P for N = 4].
    #[cfg_attr(feature = "serde", serde(with = "crate::config_serde::matrix"))]
    pub w: [[f64; N]; N],
    /// `y[k][j]`: WTA neuron `k` → WTA neuron `j`; the diagonal is self-excitation [P: +3 on
    /// the diagonal, −3 elsewhere].
    #[cfg_attr(feature = "serde", serde(with = "crate::config_serde::matrix"))]
    pub y: [[f64; N]; N],
    /// Input current of an input neuron per unit of drive level [R: 40].
    pub g_drive: f64,
    /// Standard deviation of the Gaussian noise on every input current [P: 2].
    pub noise_sigma: f64,
    /// Network steps per read-out window [R: 100].
    pub window: u32,
    /// Spikes by which a challenger must outnumber the current winner in a window to take
    /// over [R: 0].
    pub switch_margin: u16,
    /// Network steps per robot step [P: 100].
    pub steps_per_robot_step: u32,
}

/// The values a [`BsnConfig`] derives, computed once in `f64`
/// (at compile time for a [`PreparedConfig`](crate::brain::PreparedConfig)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BsnDerived {
    /// The neurons'.
    pub neuron: NeuronDerived,
    /// The synapses'.
    pub synapse: SynapseDerived,
    /// The factor of the input noise ([`NoiseSource::scale_value`] of `noise_sigma`).
    pub noise_scale: f64,
}

impl<const N: usize> BsnConfig<N> {
    /// The derived values.
    pub const fn derive(&self) -> BsnDerived {
        BsnDerived {
            neuron: self.neuron.derive(),
            synapse: self.synapse.derive(),
            noise_scale: NoiseSource::scale_value(self.noise_sigma),
        }
    }

    /// A BSN where drive `i` serves behavior `i` only: `W_ii = 10`, `Y_jj = +3`, `Y_jk = −3`
    /// (the paper's values without its cross terms).
    pub const fn diagonal() -> Self {
        let (mut w, mut y) = ([[0.0; N]; N], [[-3.0; N]; N]);
        let mut j = 0;
        while j < N {
            w[j][j] = 10.0;
            y[j][j] = 3.0;
            j += 1;
        }
        BsnConfig {
            neuron: NeuronConfig::CLASS_1,
            synapse: SynapseConfig::DEFAULT,
            w,
            y,
            g_drive: 40.0,
            noise_sigma: 2.0,
            window: 100,
            switch_margin: 0,
            steps_per_robot_step: 100,
        }
    }

    /// The same network with every self-excitation `Y_jj` set to `y_self`.
    pub fn with_self_excitation(mut self, y_self: f64) -> Self {
        for (j, row) in self.y.iter_mut().enumerate() {
            row[j] = y_self;
        }
        self
    }
}

impl BsnConfig<4> {
    /// The paper's first BSN test (§IV.D): W11 = W22 = W33 = W44 = 10;
    /// W12 = W21 = W31 = W32 = W43 = 1.5; Y_jj = 3; Y_jk = −3.
    pub const fn paper() -> Self {
        let mut cfg = BsnConfig::<4>::diagonal();
        let cross = [(0, 1), (1, 0), (2, 0), (2, 1), (3, 2)];
        let mut k = 0;
        while k < cross.len() {
            let (i, j) = cross[k];
            cfg.w[i][j] = 1.5;
            k += 1;
        }
        cfg
    }
}

impl<const N: usize> Default for BsnConfig<N> {
    fn default() -> Self {
        BsnConfig::diagonal()
    }
}

/// Where a WTA neuron's current needs no saturation: every synaptic activation `s` with
/// `−S ≤ s < S`, every bias with `−B ≤ bias < B`, and every weight an integer parameter
/// (the fixed-point way [`way::INTEGER`], an exact product) with `−W ≤ w < W`. Then
/// `bias + Σ W_ij s_i + Σ Y_kj s_k` is at most `B + 2 N W S` in magnitude at every partial
/// sum, inside the 16.16 range (±32768) for `N ≤ 5`, and is computed without saturation
/// ([`Scalar::add_in_range`]): the same bits. The diagonal preset's weights (10, 3, −3, 0)
/// are such integers, and activations stay below `e · τ_s ≈ 109`. Measured (`host-sim
/// batch`, seeds 1–20): every network step of six scenarios is inside; none of `bsn`,
/// whose paper weights include cross terms of 1.5.
pub const CURRENT_WINDOW: CurrentWindow = CurrentWindow {
    s: 128,
    bias: 8192,
    w: 17,
};

/// The bounds of [`CURRENT_WINDOW`], whole numbers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CurrentWindow {
    /// Bound of a synaptic activation's magnitude.
    pub s: i32,
    /// Bound of a bias current's magnitude.
    pub bias: i32,
    /// Bound of a weight's magnitude.
    pub w: i32,
}

impl CurrentWindow {
    /// Whether a network of `n` drives keeps its currents inside the range in the window.
    pub const fn fits(&self, n: usize) -> bool {
        n <= 5 && self.bias + 2 * (n as i32) * self.w * self.s < 32768
    }
}

/// The bounds of the input neurons' window (`Bsn`'s `noise_in_window`): the noise factor
/// below [`NOISE_FACTOR_WINDOW`] and `g_drive` below [`G_DRIVE_WINDOW`] in magnitude keep
/// `|g_drive · drive| < 2¹³` and the noise (`|q| < 2¹⁷` units of 2⁻¹⁶ times the factor)
/// below 2¹³, so their sum is inside the range.
pub const NOISE_FACTOR_WINDOW: i32 = 1 << 12;
/// See [`NOISE_FACTOR_WINDOW`].
pub const G_DRIVE_WINDOW: i32 = 1 << 13;

/// Result of one robot step of the BSN.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BsnOutput<const N: usize> {
    /// The selected behavior after this robot step (`None` until a WTA neuron has fired).
    pub winner: Option<usize>,
    /// Spikes of each input neuron in this robot step.
    pub input_spikes: [u16; N],
    /// Spikes of each WTA neuron in this robot step.
    pub wta_spikes: [u16; N],
}

/// The Behavior Selection Network with `N` drives and `N` behaviors.
#[derive(Clone, Debug, PartialEq)]
pub struct Bsn<S: Scalar, const N: usize> {
    neuron: NeuronParams<S>,
    synapse: SynapseParams<S>,
    w: [[Coef<S>; N]; N],
    y: [[Coef<S>; N]; N],
    g_drive: Coef<S>,
    noise_scale: Coef<S>,
    window: u32,
    switch_margin: u16,
    steps_per_robot_step: u32,

    input: [Izhikevich<S>; N],
    wta: [Izhikevich<S>; N],
    input_syn: [AlphaSynapse<S>; N],
    wta_syn: [AlphaSynapse<S>; N],
    bias: [S; N],
    noise: NoiseSource,

    input_spiked: [bool; N],
    wta_spiked: [bool; N],
    /// Each WTA neuron's spikes in the window so far (a window of at most `u32::MAX`
    /// network steps cannot wrap them).
    window_counts: [u32; N],
    window_step: u32,
    winner: Option<usize>,
    network_steps: u32,
    /// Whether every weight is an integer inside [`CURRENT_WINDOW`] (and the network small
    /// enough for it), in an arithmetic with ways: fixed point.
    integer_weights: bool,
    /// Whether every bias is inside [`CURRENT_WINDOW`] (set with the bias).
    bias_in_window: bool,
    /// With `integer_weights`, the weights as whole numbers by WTA neuron: `w_in[j][i]` is
    /// `W_ij` and `w_wta[j][k]` is `Y_kj` (zeros otherwise). The window's sum reads each
    /// neuron's weights from one row of words instead of a column of parameters.
    w_in: [[i32; N]; N],
    w_wta: [[i32; N]; N],
    /// Whether the input neurons' currents need no saturation: the noise's factor a split
    /// parameter (the fixed-point way [`way::SPLIT`]) inside [`NOISE_FACTOR_WINDOW`] and
    /// `g_drive` inside [`G_DRIVE_WINDOW`]. In fixed point only.
    noise_in_window: bool,
}

impl<S: Scalar, const N: usize> Bsn<S, N> {
    /// A network at rest whose noise is determined by `seed`.
    pub fn new(cfg: &BsnConfig<N>, seed: u64) -> Self {
        Self::with(cfg, &cfg.derive(), seed)
    }

    /// [`new`](Self::new) with `derived = cfg.derive()` computed beforehand.
    pub(crate) fn with(cfg: &BsnConfig<N>, derived: &BsnDerived, seed: u64) -> Self {
        let neuron = NeuronParams::with(&cfg.neuron, &derived.neuron);
        let rest = Izhikevich::new(&neuron);
        let (w, y) = (
            cfg.w.map(|row| row.map(Coef::<S>::new)),
            cfg.y.map(|row| row.map(Coef::<S>::new)),
        );
        let mut integer_weights = S::HAS_WAYS && CURRENT_WINDOW.fits(N);
        for row in w.iter().chain(&y) {
            for c in row {
                integer_weights &= c.is_integer_within(CURRENT_WINDOW.w);
            }
        }
        let (g_drive, noise_scale) = (
            Coef::<S>::new(cfg.g_drive),
            Coef::<S>::new(derived.noise_scale),
        );
        let (mut w_in, mut w_wta) = ([[0; N]; N], [[0; N]; N]);
        if integer_weights {
            for j in 0..N {
                for i in 0..N {
                    w_in[j][i] = w[i][j].whole_value();
                    w_wta[j][i] = y[i][j].whole_value();
                }
            }
        }
        let noise_in_window = S::HAS_WAYS
            && noise_scale.way() == way::SPLIT
            && (noise_scale * S::ONE).within(whole(NOISE_FACTOR_WINDOW))
            && (g_drive * S::ONE).within(whole(G_DRIVE_WINDOW));
        Bsn {
            neuron,
            synapse: SynapseParams::with(&derived.synapse),
            w,
            y,
            g_drive,
            noise_scale,
            window: cfg.window.max(1),
            switch_margin: cfg.switch_margin,
            steps_per_robot_step: cfg.steps_per_robot_step,
            input: [rest; N],
            wta: [rest; N],
            input_syn: [AlphaSynapse::default(); N],
            wta_syn: [AlphaSynapse::default(); N],
            bias: [S::ZERO; N],
            noise: NoiseSource::new(seed),
            input_spiked: [false; N],
            wta_spiked: [false; N],
            window_counts: [0; N],
            window_step: 0,
            winner: None,
            network_steps: 0,
            integer_weights,
            bias_in_window: S::HAS_WAYS,
            w_in,
            w_wta,
            noise_in_window,
        }
    }

    /// Sets the bias current of every WTA neuron (the behavior evaluation's output).
    pub fn set_bias(&mut self, bias: [S; N]) {
        self.bias = bias;
        let bound = whole(CURRENT_WINDOW.bias);
        // Asked in an arithmetic with ways only, where the window is used.
        self.bias_in_window = S::HAS_WAYS && S::all_within(&bias, bound);
    }

    /// The bias currents of the WTA neurons.
    pub fn bias(&self) -> [S; N] {
        self.bias
    }

    /// One network step under the given drive levels (each clamped to `[0, 1]`).
    pub fn step(&mut self, drives: &[S; N], observer: &mut impl Observer<S>) {
        let drive_currents = self.drive_currents(drives);
        let mut spikes = ([0; N], [0; N]);
        let mut s_in_window = self.activations_in_window();
        self.network_step(
            &drive_currents,
            &mut spikes,
            &mut [false; N],
            &mut s_in_window,
            observer,
        );
    }

    /// Whether every synaptic activation is inside [`CURRENT_WINDOW`] (false in an
    /// arithmetic without ways, where the window is not used).
    fn activations_in_window(&self) -> bool {
        S::HAS_WAYS && {
            let synapses = self.input_syn.iter().chain(&self.wta_syn);
            S::all_within(synapses.map(|syn| &syn.s), whole(CURRENT_WINDOW.s))
        }
    }

    /// The input neurons' currents from the drives, before the noise: `g_drive · drive`, the
    /// drive clamped to `[0, 1]`.
    fn drive_currents(&self, drives: &[S; N]) -> [S; N] {
        drives.map(|d| self.g_drive * d.clamp_to(S::ZERO, S::ONE))
    }

    /// One network step with the input neurons' drive currents (the noise is added here);
    /// adds the input and WTA neurons' spikes to `spikes` (32-bit counts, which a robot step
    /// of at most `u32::MAX` network steps cannot wrap; `saturated_count` makes them the
    /// output's). `wta_syn_rest`: which WTA
    /// neurons' synapses are known to be at rest ([`AlphaSynapse::step_unless_at_rest`]: a
    /// WTA neuron that loses stays silent for whole robot steps, and its synapse comes to
    /// rest; the input neurons fire all the time).
    fn network_step(
        &mut self,
        drive_currents: &[S; N],
        spikes: &mut ([u32; N], [u32; N]),
        wta_syn_rest: &mut [bool; N],
        s_in_window: &mut bool,
        observer: &mut impl Observer<S>,
    ) {
        // The synapses step after every neuron has: the currents are those of the activations
        // the previous network step left.
        let p = &self.neuron;
        let mut input_spiked = [false; N];
        for (i, &drive_current) in drive_currents.iter().enumerate() {
            let current = if S::HAS_WAYS && self.noise_in_window {
                let noise = self
                    .noise
                    .sample_in_range::<S, { way::SPLIT }>(self.noise_scale);
                drive_current.add_in_range(noise)
            } else {
                drive_current + self.noise.sample(self.noise_scale)
            };
            let spiked = self.input[i].step(p, current);
            input_spiked[i] = spiked;
            spikes.0[i] = spikes.0[i].wrapping_add(u32::from(spiked));
        }
        let mut wta_spiked = [false; N];
        // `S::HAS_WAYS` first: in f64 the window's code is not compiled at all.
        let in_window = S::HAS_WAYS && self.integer_weights && self.bias_in_window && *s_in_window;
        // `j` indexes the weights' columns and four arrays of the network's own.
        #[allow(clippy::needless_range_loop)]
        for j in 0..N {
            let current = if in_window {
                self.wta_current_in_window(j)
            } else {
                self.wta_current(j)
            };
            let spiked = self.wta[j].step(p, current);
            wta_spiked[j] = spiked;
            self.window_counts[j] = self.window_counts[j].wrapping_add(u32::from(spiked));
            spikes.1[j] = spikes.1[j].wrapping_add(u32::from(spiked));
        }
        // The activations' window for the next step, tested as the synapses step.
        let bound = whole(CURRENT_WINDOW.s);
        let mut next_in_window = S::HAS_WAYS;
        for i in 0..N {
            self.input_syn[i].step(&self.synapse, input_spiked[i]);
            self.wta_syn[i].step_unless_at_rest(&self.synapse, wta_spiked[i], &mut wta_syn_rest[i]);
            if S::HAS_WAYS {
                next_in_window &=
                    self.input_syn[i].s.within(bound) & self.wta_syn[i].s.within(bound);
            }
        }
        *s_in_window = next_in_window;
        self.input_spiked = input_spiked;
        self.wta_spiked = wta_spiked;
        self.window_step += 1;
        if self.window_step >= self.window {
            self.close_window();
        }
        self.network_steps = self.network_steps.wrapping_add(1);
        observer.bsn_step(self);
    }

    /// WTA neuron `j`'s current, `bias_j + Σ_i W_ij s_i + Σ_k Y_kj s_k`, from the
    /// activations the previous network step left. Out of line on 32-bit targets, where the
    /// network inside [`CURRENT_WINDOW`] takes [`wta_current_in_window`](Self::wta_current_in_window)
    /// instead: one copy of the loops fewer in flash.
    #[cfg_attr(target_pointer_width = "32", inline(never))]
    #[cfg_attr(not(target_pointer_width = "32"), inline(always))]
    fn wta_current(&self, j: usize) -> S {
        let mut current = self.bias[j];
        for (w_i, syn) in self.w.iter().zip(&self.input_syn) {
            current += w_i[j] * syn.s;
        }
        for (y_k, syn) in self.y.iter().zip(&self.wta_syn) {
            current += y_k[j] * syn.s;
        }
        current
    }

    /// [`wta_current`](Self::wta_current) for a network inside [`CURRENT_WINDOW`]: the
    /// same sum without saturation, its products by the integer way. The same bits.
    #[inline(always)]
    fn wta_current_in_window(&self, j: usize) -> S {
        // In fixed point (the only arithmetic that takes this sum) `to_q16` and `from_q16`
        // are the value's bits, and an integer weight's product is its bits' (the integer
        // way: `x · w` as a word).
        let term = |w: i32, syn: &AlphaSynapse<S>| syn.s.to_q16().wrapping_mul(w);
        let mut current = self.bias[j].to_q16();
        for (&w, syn) in self.w_in[j].iter().zip(&self.input_syn) {
            current = current.wrapping_add(term(w, syn));
        }
        for (&y, syn) in self.w_wta[j].iter().zip(&self.wta_syn) {
            current = current.wrapping_add(term(y, syn));
        }
        S::from_q16(current)
    }

    /// Ends a read-out window: the most active WTA neuron wins; ties keep the previous choice,
    /// and a challenger needs more than `switch_margin` spikes over the current winner.
    fn close_window(&mut self) {
        // The window's counts as `u16`s saturated (a window may be longer than `u16::MAX`).
        let counts = self.window_counts.map(saturated_count);
        let best = counts.iter().copied().max().unwrap_or(0);
        let leaders = counts.iter().filter(|&&c| c == best).count();
        if best > 0 && leaders == 1 {
            let leader = counts.iter().position(|&c| c == best);
            let holder = self.winner.map_or(0, |w| counts[w]);
            if self.winner.is_none() || best > holder.saturating_add(self.switch_margin) {
                self.winner = leader;
            }
        }
        self.window_counts = [0; N];
        self.window_step = 0;
    }

    /// Runs one robot step (`steps_per_robot_step` network steps) with the drives held.
    pub fn robot_step(&mut self, drives: &[S; N], observer: &mut impl Observer<S>) -> BsnOutput<N> {
        // The drives are held for the robot step, and so are their currents.
        let drive_currents = self.drive_currents(drives);
        let mut spikes = ([0; N], [0; N]);
        let mut wta_syn_rest = [false; N];
        let mut s_in_window = self.activations_in_window();
        for _ in 0..self.steps_per_robot_step {
            self.network_step(
                &drive_currents,
                &mut spikes,
                &mut wta_syn_rest,
                &mut s_in_window,
                observer,
            );
        }
        let mut out = BsnOutput {
            winner: None,
            input_spikes: spikes.0.map(saturated_count),
            wta_spikes: spikes.1.map(saturated_count),
        };
        out.winner = self.winner;
        out
    }

    /// The selected behavior (`None` until a window has had a single most active neuron).
    pub fn winner(&self) -> Option<usize> {
        self.winner
    }

    /// Membrane potential of input neuron `i` after the last step (zero if out of range).
    pub fn input_potential(&self, i: usize) -> S {
        self.input.get(i).map_or(S::ZERO, |n| n.v)
    }

    /// Membrane potential of WTA neuron `j` after the last step (zero if out of range).
    pub fn wta_potential(&self, j: usize) -> S {
        self.wta.get(j).map_or(S::ZERO, |n| n.v)
    }

    /// Which input neurons spiked in the last step.
    pub fn input_spiked(&self) -> &[bool; N] {
        &self.input_spiked
    }

    /// Which WTA neurons spiked in the last step.
    pub fn wta_spiked(&self) -> &[bool; N] {
        &self.wta_spiked
    }

    /// Network steps run since construction (wrapping).
    pub fn network_steps(&self) -> u32 {
        self.network_steps
    }

    /// Feeds every state variable to `f`, in a fixed order (for state digests); the noise
    /// generator's fingerprint goes to `g`.
    pub fn for_each_state(&self, mut f: impl FnMut(S), g: impl FnMut(u64)) {
        for n in self.input.iter().chain(&self.wta) {
            f(n.v);
            f(n.u);
        }
        for syn in self.input_syn.iter().chain(&self.wta_syn) {
            f(syn.x);
            f(syn.s);
        }
        self.bias.iter().for_each(|&b| f(b));
        self.noise.for_each_state(g);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scalar::Fixed;

    /// The WTA currents in the window against the saturating sum, bit for bit, for the
    /// window's edges and random activations and biases inside it.
    fn currents_match<const N: usize>(cfg: &BsnConfig<N>) {
        let mut bsn = Bsn::<Fixed, N>::new(cfg, 3);
        assert!(bsn.integer_weights);
        let mut rng = NoiseSource::new(5);
        let mut pick = |w: i32| rng.bits_in_window(w);
        for _ in 0..20_000 {
            let bias = core::array::from_fn(|_| Fixed::from_bits(pick(CURRENT_WINDOW.bias)));
            bsn.set_bias(bias);
            assert!(bsn.bias_in_window);
            for syn in bsn.input_syn.iter_mut().chain(&mut bsn.wta_syn) {
                syn.s = Fixed::from_bits(pick(CURRENT_WINDOW.s));
            }
            for j in 0..N {
                assert_eq!(bsn.wta_current_in_window(j), bsn.wta_current(j));
            }
        }
    }

    #[test]
    fn the_wta_currents_in_the_window_are_the_saturating_ones_bit_for_bit() {
        currents_match(&BsnConfig::<2>::diagonal());
        currents_match(&BsnConfig::<4>::diagonal());
        // The weights at the window's bounds, in a network of five, the largest it allows.
        let mut cfg = BsnConfig::<5>::diagonal();
        for (k, row) in cfg.w.iter_mut().chain(&mut cfg.y).enumerate() {
            row.fill(if k % 2 == 0 { 16.0 } else { -17.0 });
        }
        currents_match(&cfg);
    }

    #[test]
    fn a_robot_step_leaves_the_window_when_its_activations_do() {
        // An input synapse's rise variable far above any spike train's: within a few network
        // steps its activation leaves the window, and at its peak (some 5000, about τ_s steps
        // in) WTA neuron 0's current 10 · s saturates. A robot step, which carries the
        // window's test from one network step to the next, must end where a hundred single
        // steps end, which test their state afresh.
        let cfg = BsnConfig::<2>::diagonal();
        let mut carried = Bsn::<Fixed, 2>::new(&cfg, 7);
        carried.input_syn[0].x = Fixed::from_f64(5000.0);
        let mut fresh = carried.clone();
        assert!(carried.activations_in_window());
        let drives = [Fixed::from_f64(1.0), Fixed::from_f64(0.8)];
        carried.robot_step(&drives, &mut ());
        let mut saturated = 0;
        for _ in 0..cfg.steps_per_robot_step {
            saturated += u32::from(fresh.wta_current(0) == Fixed::MAX);
            fresh.step(&drives, &mut ());
        }
        assert!(saturated > 10, "{saturated} saturated steps");
        assert!(!carried.activations_in_window());
        assert_eq!(carried, fresh);
    }

    #[test]
    fn the_input_currents_in_their_window_are_the_saturating_ones_bit_for_bit() {
        use crate::scalar::way::SPLIT;
        // The preset's factor (σ = 2), and the largest the window allows, on 200,000 draws,
        // with the largest drive current it allows.
        for sigma in [2.0, 4095.9 / 1.732_050_807_568_877_2] {
            let scale = NoiseSource::scale::<Fixed>(sigma);
            assert_eq!(scale.way(), SPLIT);
            let drive = Fixed::from_f64(-8191.99);
            let (mut a, mut b) = (NoiseSource::new(4), NoiseSource::new(4));
            for _ in 0..200_000 {
                let plain = drive + a.sample(scale);
                let in_range = drive.add_in_range(b.sample_in_range::<Fixed, SPLIT>(scale));
                assert_eq!(plain, in_range, "σ = {sigma}");
            }
        }
        let takes = |sigma: f64, g_drive: f64| {
            let cfg = BsnConfig::<2> {
                noise_sigma: sigma,
                g_drive,
                ..BsnConfig::diagonal()
            };
            Bsn::<Fixed, 2>::new(&cfg, 1).noise_in_window
        };
        assert!(takes(2.0, 40.0));
        assert!(takes(2.0, 8191.0));
        assert!(!takes(2.0, 8192.0));
        assert!(!takes(4096.0 / 1.732_050_807_568_877_2, 40.0));
        // A factor below 1 is a fraction, not a split parameter.
        assert!(!takes(0.1, 40.0));
        assert!(!Bsn::<f64, 2>::new(&BsnConfig::diagonal(), 1).noise_in_window);
    }

    #[test]
    fn only_integer_weights_inside_the_window_and_small_networks_take_it() {
        let takes = |cfg: &BsnConfig<4>| Bsn::<Fixed, 4>::new(cfg, 1).integer_weights;
        assert!(takes(&BsnConfig::diagonal()));
        // The paper's cross terms of 1.5 are not integers.
        assert!(!takes(&BsnConfig::paper()));
        assert!(!takes(&BsnConfig::diagonal().with_self_excitation(17.0)));
        assert!(takes(&BsnConfig::diagonal().with_self_excitation(-17.0)));
        assert!(!Bsn::<Fixed, 6>::new(&BsnConfig::diagonal(), 1).integer_weights);
        assert!(!Bsn::<f64, 4>::new(&BsnConfig::diagonal(), 1).integer_weights);
        // A bias outside the window leaves it.
        let mut bsn = Bsn::<Fixed, 2>::new(&BsnConfig::diagonal(), 1);
        bsn.set_bias([Fixed::from_f64(8191.9), Fixed::from_f64(-8192.0)]);
        assert!(bsn.bias_in_window);
        bsn.set_bias([Fixed::from_f64(0.0), Fixed::from_f64(8192.0)]);
        assert!(!bsn.bias_in_window);
    }
}

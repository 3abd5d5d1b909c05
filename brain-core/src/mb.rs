//! Mushroom bodies: the olfactory learning network of the paper's Fig. 2 (MODEL.md §5).
//!
//! Layer 1 (sensory): one receptor neuron per odor channel, a punishment neuron and a reward
//! neuron, each driven by `I = g_in · level` with `level ∈ [0, 1]` from its virtual sensor.
//! Layer 2 (pre-motor): Escape and Approach.
//!
//! - Fixed synapses [P: values; R: wiring]: Punishment → Escape +10, Reward → Approach +10,
//!   Punishment → Approach −3, Reward → Escape −3, Escape ↔ Approach −3.
//! - Plastic synapses \[P\]: every odor → Escape and → Approach, from 0.05, under STDP
//!   ([`crate::stdp`]) with the 1 % decay every 100 network steps.
//! - Reinforcement \[R\]: by default potentiation of the synapses onto Escape needs the
//!   punishment pathway active, and onto Approach the reward pathway ([`LtpGate`]), as
//!   dopaminergic neurons gate plasticity in the fly's mushroom body; depression and the decay
//!   are never gated. Without the gate an odor that alone drives a pre-motor neuron keeps
//!   potentiating itself, and whichever valence an ambiguous odor met first wins for good
//!   (docs/decisions/0003-stdp-calibration.md).
//!
//! [`MushroomBody::robot_step`] runs one robot step (100 network steps, \[P\]) with the sensor
//! levels held, and reads out the pre-motor spike counts: the larger count, if it reaches
//! `min_spikes`, proposes escape or approach; a tie proposes nothing.

use crate::neuron::{Izhikevich, NeuronConfig, NeuronDerived, NeuronParams, Rest};
use crate::observer::Observer;
use crate::scalar::{Coef, Scalar, way, whole};
use crate::stdp::{PlasticSynapses, StdpConfig, StdpDerived, StdpParams, TracesAtRest};
use crate::synapse::{AlphaSynapse, SynapseConfig, SynapseDerived, SynapseParams};

/// Number of odor channels of the paper's network (Odor1, Odor2).
pub const PAPER_ODORS: usize = 2;

/// Where the pre-motor currents need no saturation: every synaptic activation `s` with
/// `−S ≤ s < S`, the fixed weights integer parameters (the fixed-point way
/// [`way::INTEGER`], an exact product) with `−W ≤ w < W`, and `w_max < P`, which bounds
/// every plastic weight (they stay inside `[0, w_max]`). Then each partial sum of an
/// Escape or Approach current is at most `3 W S + O P S` (and `O` units of the last place
/// of rounding) in magnitude, inside the 16.16 range (±32768) for `O ≤ 5` odors, and is
/// computed without saturation ([`Scalar::add_in_range`]): the same bits. The presets'
/// fixed weights are 10 and −3, `w_max` 20, and activations stay below `e · τ_s ≈ 109`.
/// Measured (`host-sim batch`, seeds 1–20 of each of the seven scenarios, 1.6 million
/// network steps computed): every one inside.
pub const PREMOTOR_WINDOW: PremotorWindow = PremotorWindow {
    s: 128,
    w: 17,
    w_max: 32,
};

/// The bounds of [`PREMOTOR_WINDOW`], whole numbers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PremotorWindow {
    /// Bound of a synaptic activation's magnitude.
    pub s: i32,
    /// Bound of a fixed weight's magnitude.
    pub w: i32,
    /// Bound of `w_max`.
    pub w_max: i32,
}

impl PremotorWindow {
    /// Whether a network of `odors` odor channels keeps its currents inside the range in
    /// the window.
    pub const fn fits(&self, odors: usize) -> bool {
        let n = odors as i32;
        odors <= 5 && (3 * self.w + n * self.w_max) * self.s + n < 32768
    }
}

/// Index of the Escape neuron among the pre-motor neurons (columns of the plastic weights).
pub const ESCAPE: usize = 0;
/// Index of the Approach neuron among the pre-motor neurons.
pub const APPROACH: usize = 1;

/// Parameters of the mushroom-body network.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct MbConfig {
    /// Neuron model of every MB neuron [P: Izhikevich class I].
    pub neuron: NeuronConfig,
    /// Synapse time constant [P: 40 steps].
    pub synapse: SynapseConfig,
    /// Plasticity of the odor synapses [P: STDP, 0.05, 1 %/100 steps; R: amplitudes].
    pub stdp: StdpConfig,
    /// Sensory gain: input current of a sensory neuron at level 1 [R: 50].
    pub g_in: f64,
    /// Weight of the fixed excitatory synapses [P: 10].
    pub w_excitatory: f64,
    /// Weight of the fixed inhibitory synapses [P: −3].
    pub w_inhibitory: f64,
    /// Network steps per robot step [P: 100].
    pub steps_per_robot_step: u32,
    /// Fewest pre-motor spikes in a robot step that propose a reaction [R: 1].
    pub min_spikes: u16,
    /// Third factor of the odor synapses' potentiation [R: reinforcement-gated].
    pub ltp_gate: LtpGate,
}

/// The values an [`MbConfig`] derives, computed once in `f64`
/// (at compile time for a [`PreparedConfig`](crate::brain::PreparedConfig)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MbDerived {
    /// The neurons'.
    pub neuron: NeuronDerived,
    /// The synapses'.
    pub synapse: SynapseDerived,
    /// The plastic synapses'.
    pub stdp: StdpDerived,
}

impl MbConfig {
    /// The derived values.
    pub const fn derive(&self) -> MbDerived {
        MbDerived {
            neuron: self.neuron.derive(),
            synapse: self.synapse.derive(),
            stdp: self.stdp.derive(),
        }
    }

    /// The defaults: the values in the fields' documentation.
    pub const DEFAULT: MbConfig = MbConfig {
        neuron: NeuronConfig::CLASS_1,
        synapse: SynapseConfig::DEFAULT,
        stdp: StdpConfig::DEFAULT,
        g_in: 50.0,
        w_excitatory: 10.0,
        w_inhibitory: -3.0,
        steps_per_robot_step: 100,
        min_spikes: 1,
        ltp_gate: LtpGate::DEFAULT,
    };
}

impl Default for MbConfig {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// Which postsynaptic activity may potentiate the plastic synapses.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields, rename_all = "snake_case")
)]
pub enum LtpGate {
    /// Plain pair-based STDP: every post spike potentiates.
    Always,
    /// Potentiation onto Escape needs the punishment neuron's synaptic activation above
    /// `threshold`, onto Approach the reward neuron's [R: default, threshold 0.1].
    Reinforcement {
        /// Synaptic activation (`s`, a single spike peaks at 1) that opens the gate.
        threshold: f64,
    },
}

impl LtpGate {
    /// The defaults: the values in the fields' documentation.
    pub const DEFAULT: LtpGate = LtpGate::Reinforcement { threshold: 0.1 };
}

impl Default for LtpGate {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// What [`MushroomBody::robot_step`] knows to be at rest (see
/// [`Izhikevich::step_unless_at_rest`] and [`AlphaSynapse::step_unless_at_rest`]). Kept for
/// one robot step: most of the network is silent most of the time.
#[derive(Clone, Copy, Debug)]
struct AtRest<const O: usize> {
    odor: [Rest; O],
    /// Punishment, reward, Escape, Approach.
    others: [Rest; 4],
    odor_syn: [bool; O],
    /// The synapses of punishment, reward, Escape, Approach.
    others_syn: [bool; 4],
    /// The last network step changed nothing but the counters: every neuron and synapse
    /// was at rest, and the learning step was still ([`PlasticSynapses::step`]). Under the
    /// same inputs the next one would change nothing again, unless the weights' decay is
    /// due. Only looked for where neurons rest ([`Scalar::NEURONS_REST`]).
    quiet: bool,
    /// The learning traces.
    traces: TracesAtRest<O, 2>,
}

impl<const O: usize> Default for AtRest<O> {
    fn default() -> Self {
        AtRest {
            odor: [Rest::UNKNOWN; O],
            others: [Rest::UNKNOWN; 4],
            odor_syn: [false; O],
            others_syn: [false; 4],
            quiet: false,
            traces: TracesAtRest::default(),
        }
    }
}

/// Sensor levels for one robot step, each in `[0, 1]` (values outside are clamped).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MbInput<S, const O: usize = PAPER_ODORS> {
    /// Odor level per odor channel.
    pub odor: [S; O],
    /// Punishment level.
    pub punishment: S,
    /// Reward level.
    pub reward: S,
}

impl<S: Scalar, const O: usize> Default for MbInput<S, O> {
    fn default() -> Self {
        MbInput {
            odor: [S::ZERO; O],
            punishment: S::ZERO,
            reward: S::ZERO,
        }
    }
}

/// What the pre-motor layer proposes for this robot step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Reaction {
    /// Neither pre-motor neuron won.
    #[default]
    None,
    /// Escape won.
    Escape,
    /// Approach won.
    Approach,
}

/// Spike counts and the proposed reaction of one robot step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MbOutput<const O: usize = PAPER_ODORS> {
    /// Spikes of each odor receptor neuron.
    pub odor_spikes: [u16; O],
    /// Spikes of the punishment neuron.
    pub punishment_spikes: u16,
    /// Spikes of the reward neuron.
    pub reward_spikes: u16,
    /// Spikes of the Escape neuron.
    pub escape_spikes: u16,
    /// Spikes of the Approach neuron.
    pub approach_spikes: u16,
    /// The proposed reaction.
    pub reaction: Reaction,
}

impl<const O: usize> Default for MbOutput<O> {
    fn default() -> Self {
        MbOutput {
            odor_spikes: [0; O],
            punishment_spikes: 0,
            reward_spikes: 0,
            escape_spikes: 0,
            approach_spikes: 0,
            reaction: Reaction::None,
        }
    }
}

/// A neuron of the network, for read access.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MbNeuron {
    /// The receptor neuron of odor channel `i`.
    Odor(usize),
    /// The punishment neuron.
    Punishment,
    /// The reward neuron.
    Reward,
    /// The Escape pre-motor neuron.
    Escape,
    /// The Approach pre-motor neuron.
    Approach,
}

impl MbNeuron {
    /// Every neuron of the paper's network (two odor channels), in the order of its figures
    /// and of the recordings: Odor1, Odor2, punishment, reward, Escape, Approach.
    pub const PAPER: [MbNeuron; 6] = [
        MbNeuron::Odor(0),
        MbNeuron::Odor(1),
        MbNeuron::Punishment,
        MbNeuron::Reward,
        MbNeuron::Escape,
        MbNeuron::Approach,
    ];
}

/// The mushroom-body network with `O` odor channels.
#[derive(Clone, Debug, PartialEq)]
pub struct MushroomBody<S: Scalar, const O: usize = PAPER_ODORS> {
    neuron: NeuronParams<S>,
    synapse: SynapseParams<S>,
    stdp: StdpParams<S>,
    g_in: Coef<S>,
    w_excitatory: Coef<S>,
    w_inhibitory: Coef<S>,
    steps_per_robot_step: u32,
    min_spikes: u16,
    /// `None`: always open; `Some(θ)`: open while the reinforcing pathway's `s` exceeds θ.
    ltp_threshold: Option<S>,

    odor: [Izhikevich<S>; O],
    punishment: Izhikevich<S>,
    reward: Izhikevich<S>,
    escape: Izhikevich<S>,
    approach: Izhikevich<S>,

    odor_syn: [AlphaSynapse<S>; O],
    punishment_syn: AlphaSynapse<S>,
    reward_syn: AlphaSynapse<S>,
    escape_syn: AlphaSynapse<S>,
    approach_syn: AlphaSynapse<S>,

    plastic: PlasticSynapses<S, O, 2>,

    /// Which neurons spiked in the last network step, in [`MbNeuron`] order.
    odor_spiked: [bool; O],
    other_spiked: [bool; 4],
    network_steps: u32,
}

impl<S: Scalar, const O: usize> MushroomBody<S, O> {
    /// A network at rest with every plastic weight at `w_init`.
    pub fn new(cfg: &MbConfig) -> Self {
        Self::with(cfg, &cfg.derive())
    }

    /// [`new`](Self::new) with `derived = cfg.derive()` computed beforehand.
    pub(crate) fn with(cfg: &MbConfig, derived: &MbDerived) -> Self {
        let neuron = NeuronParams::with(&cfg.neuron, &derived.neuron);
        let stdp = StdpParams::with(&cfg.stdp, &derived.stdp);
        let rest = Izhikevich::new(&neuron);
        MushroomBody {
            neuron,
            synapse: SynapseParams::with(&derived.synapse),
            stdp,
            g_in: Coef::new(cfg.g_in),
            w_excitatory: Coef::new(cfg.w_excitatory),
            w_inhibitory: Coef::new(cfg.w_inhibitory),
            steps_per_robot_step: cfg.steps_per_robot_step,
            min_spikes: cfg.min_spikes,
            ltp_threshold: match cfg.ltp_gate {
                LtpGate::Always => None,
                LtpGate::Reinforcement { threshold } => Some(S::from_f64(threshold)),
            },
            odor: [rest; O],
            punishment: rest,
            reward: rest,
            escape: rest,
            approach: rest,
            odor_syn: [AlphaSynapse::default(); O],
            punishment_syn: AlphaSynapse::default(),
            reward_syn: AlphaSynapse::default(),
            escape_syn: AlphaSynapse::default(),
            approach_syn: AlphaSynapse::default(),
            plastic: PlasticSynapses::new(&stdp),
            odor_spiked: [false; O],
            other_spiked: [false; 4],
            network_steps: 0,
        }
    }

    /// Whether the fixed weights and `w_max` are inside [`PREMOTOR_WINDOW`] for a network of
    /// `O` odors, in an arithmetic with ways (fixed point). Asked once per robot step, not
    /// kept in a field: a field of it made the firmware's deepest stack frame, where the
    /// brain is built, 512 bytes deeper.
    #[inline]
    fn weights_in_premotor_window(&self) -> bool {
        S::HAS_WAYS
            && PREMOTOR_WINDOW.fits(O)
            && self.w_excitatory.is_integer_within(PREMOTOR_WINDOW.w)
            && self.w_inhibitory.is_integer_within(PREMOTOR_WINDOW.w)
            && self.stdp.w_max() < whole(PREMOTOR_WINDOW.w_max)
    }

    /// Runs one robot step: `steps_per_robot_step` network steps with `input` held, then the
    /// read-out. `observer` sees the network after every network step.
    pub fn robot_step(
        &mut self,
        input: &MbInput<S, O>,
        observer: &mut impl Observer<S>,
    ) -> MbOutput<O> {
        self.run_robot_step::<true>(input, observer).0
    }

    /// [`robot_step`](Self::robot_step), skipping the network steps that follow a quiet one
    /// (`SKIP_QUIET`, see [`AtRest::quiet`]) or computing every one; also returns how many
    /// it skipped.
    fn run_robot_step<const SKIP_QUIET: bool>(
        &mut self,
        input: &MbInput<S, O>,
        observer: &mut impl Observer<S>,
    ) -> (MbOutput<O>, u32) {
        let level = |x: S| x.clamp_to(S::ZERO, S::ONE);
        let odor_current = input.odor.map(|x| self.g_in * level(x));
        let punishment_current = self.g_in * level(input.punishment);
        let reward_current = self.g_in * level(input.reward);

        let mut out = MbOutput::<O>::default();
        let mut rest = AtRest::<O>::default();
        let mut skipped = 0;
        let weights_in_window = self.weights_in_premotor_window();
        for _ in 0..self.steps_per_robot_step {
            if SKIP_QUIET && rest.quiet && !self.plastic.decay_due(&self.stdp) {
                // The step would leave every state variable as it is (no spike, nothing
                // moves: the inputs are held for the robot step, and the pre-motor currents
                // come from unchanged activations and weights).
                self.plastic.count_towards_decay(&self.stdp);
                self.network_steps = self.network_steps.wrapping_add(1);
                skipped += 1;
            } else {
                self.network_step(
                    &odor_current,
                    punishment_current,
                    reward_current,
                    weights_in_window,
                    &mut rest,
                    &mut out,
                );
            }
            observer.mb_step(self);
        }
        out.reaction = self.read_out(out.escape_spikes, out.approach_spikes);
        (out, skipped)
    }

    fn read_out(&self, escape: u16, approach: u16) -> Reaction {
        if escape >= self.min_spikes && escape > approach {
            Reaction::Escape
        } else if approach >= self.min_spikes && approach > escape {
            Reaction::Approach
        } else {
            Reaction::None
        }
    }

    /// One network step with the given external currents of the sensory neurons (`rest`:
    /// what is known to be at rest; `weights_in_window`: what
    /// [`weights_in_premotor_window`](Self::weights_in_premotor_window) says); adds its spikes
    /// to `out`'s counts.
    fn network_step(
        &mut self,
        odor_current: &[S; O],
        punishment_current: S,
        reward_current: S,
        weights_in_window: bool,
        rest: &mut AtRest<O>,
        out: &mut MbOutput<O>,
    ) {
        // Synaptic currents from the activations left by the previous step (§3).
        let s_odor: [S; O] = core::array::from_fn(|k| self.odor_syn[k].s);
        let s = [
            self.punishment_syn.s,
            self.reward_syn.s,
            self.escape_syn.s,
            self.approach_syn.s,
        ];
        // `S::HAS_WAYS` first: in f64 the window's code is not compiled at all.
        let in_window = S::HAS_WAYS && weights_in_window && {
            S::all_within(s_odor.iter().chain(&s), whole(PREMOTOR_WINDOW.s))
        };
        let [i_escape, i_approach] = if in_window {
            self.premotor_currents_in_window(&s_odor, s)
        } else {
            self.premotor_currents(&s_odor, s)
        };

        let (p, sp) = (&self.neuron, &self.synapse);
        // Each odor neuron's synapse steps right after it: the currents of this network step
        // were taken from the activations above, before any synapse moved.
        for (k, &current) in odor_current.iter().enumerate() {
            let spiked = self.odor[k].step_unless_at_rest(p, current, &mut rest.odor[k]);
            self.odor_spiked[k] = spiked;
            self.odor_syn[k].step_unless_at_rest(sp, spiked, &mut rest.odor_syn[k]);
            out.odor_spikes[k] = out.odor_spikes[k].saturating_add(u16::from(spiked));
        }
        let [r_pun, r_rew, r_esc, r_app] = &mut rest.others;
        let pun = self
            .punishment
            .step_unless_at_rest(p, punishment_current, r_pun);
        let rew = self.reward.step_unless_at_rest(p, reward_current, r_rew);
        let esc = self.escape.step_unless_at_rest(p, i_escape, r_esc);
        let app = self.approach.step_unless_at_rest(p, i_approach, r_app);
        self.other_spiked = [pun, rew, esc, app];
        out.punishment_spikes = out.punishment_spikes.saturating_add(u16::from(pun));
        out.reward_spikes = out.reward_spikes.saturating_add(u16::from(rew));
        out.escape_spikes = out.escape_spikes.saturating_add(u16::from(esc));
        out.approach_spikes = out.approach_spikes.saturating_add(u16::from(app));

        let [r_pun, r_rew, r_esc, r_app] = &mut rest.others_syn;
        self.punishment_syn.step_unless_at_rest(sp, pun, r_pun);
        self.reward_syn.step_unless_at_rest(sp, rew, r_rew);
        self.escape_syn.step_unless_at_rest(sp, esc, r_esc);
        self.approach_syn.step_unless_at_rest(sp, app, r_app);

        let ltp_open = match self.ltp_threshold {
            None => [true; 2],
            Some(theta) => [self.punishment_syn.s > theta, self.reward_syn.s > theta],
        };
        let still = self.plastic.step_unless_at_rest(
            &self.stdp,
            &self.odor_spiked,
            &[esc, app],
            &ltp_open,
            &mut rest.traces,
        );
        // A neuron's rest is set after its step only if the step left it unchanged (without
        // a spike), a synapse's likewise.
        rest.quiet = S::NEURONS_REST
            && still
            && rest.odor.iter().chain(&rest.others).all(|r| r.is_known())
            && rest.odor_syn.iter().chain(&rest.others_syn).all(|&r| r);
        self.network_steps = self.network_steps.wrapping_add(1);
    }

    /// The Escape and Approach neurons' currents (§3) from the activations `s_odor` and `[s_pun,
    /// s_rew, s_esc, s_app]`: each neuron's fixed excitation and inhibitions, then its plastic
    /// input.
    #[inline(always)]
    fn premotor_currents(&self, s_odor: &[S; O], [s_pun, s_rew, s_esc, s_app]: [S; 4]) -> [S; 2] {
        let (excite, inhibit) = (self.w_excitatory, self.w_inhibitory);
        [
            excite * s_pun + inhibit * s_rew + inhibit * s_app + self.plastic.input(ESCAPE, s_odor),
            excite * s_rew
                + inhibit * s_pun
                + inhibit * s_esc
                + self.plastic.input(APPROACH, s_odor),
        ]
    }

    /// [`premotor_currents`](Self::premotor_currents) inside [`PREMOTOR_WINDOW`]: the same
    /// sums without saturation, the fixed weights' products by the integer way. The same
    /// bits.
    #[inline(always)]
    fn premotor_currents_in_window(
        &self,
        s_odor: &[S; O],
        [s_pun, s_rew, s_esc, s_app]: [S; 4],
    ) -> [S; 2] {
        let times = |w: Coef<S>, s: S| w.times_in_range_by_way::<{ way::INTEGER }>(s);
        let (excite, inhibit) = (self.w_excitatory, self.w_inhibitory);
        let sum =
            |a: S, b: S, c: S, plastic: S| a.add_in_range(b).add_in_range(c).add_in_range(plastic);
        [
            sum(
                times(excite, s_pun),
                times(inhibit, s_rew),
                times(inhibit, s_app),
                self.plastic.input_in_range(ESCAPE, s_odor),
            ),
            sum(
                times(excite, s_rew),
                times(inhibit, s_pun),
                times(inhibit, s_esc),
                self.plastic.input_in_range(APPROACH, s_odor),
            ),
        ]
    }

    fn neuron_ref(&self, n: MbNeuron) -> Option<&Izhikevich<S>> {
        match n {
            MbNeuron::Odor(i) => self.odor.get(i),
            MbNeuron::Punishment => Some(&self.punishment),
            MbNeuron::Reward => Some(&self.reward),
            MbNeuron::Escape => Some(&self.escape),
            MbNeuron::Approach => Some(&self.approach),
        }
    }

    /// Membrane potential of a neuron after the last network step (zero for an odor channel
    /// that does not exist).
    pub fn potential(&self, n: MbNeuron) -> S {
        self.neuron_ref(n).map_or(S::ZERO, |x| x.v)
    }

    /// Whether a neuron spiked in the last network step.
    pub fn spiked(&self, n: MbNeuron) -> bool {
        match n {
            MbNeuron::Odor(i) => self.odor_spiked.get(i).copied().unwrap_or(false),
            MbNeuron::Punishment => self.other_spiked[0],
            MbNeuron::Reward => self.other_spiked[1],
            MbNeuron::Escape => self.other_spiked[2],
            MbNeuron::Approach => self.other_spiked[3],
        }
    }

    /// The plastic weight from odor channel `odor` to pre-motor neuron `premotor`
    /// ([`ESCAPE`] or [`APPROACH`]); zero if either index is out of range.
    pub fn weight(&self, odor: usize, premotor: usize) -> S {
        self.plastic
            .weights()
            .get(odor)
            .and_then(|row| row.get(premotor))
            .copied()
            .unwrap_or(S::ZERO)
    }

    /// Sets a plastic weight (clipped to `[0, w_max]`), e.g. to start from a learned state.
    pub fn set_weight(&mut self, odor: usize, premotor: usize, w: S) {
        self.plastic.set_weight(&self.stdp, odor, premotor, w);
    }

    /// Network steps run since construction (wrapping).
    pub fn network_steps(&self) -> u32 {
        self.network_steps
    }

    /// Feeds every state variable to `f`, in a fixed order (for state digests).
    pub fn for_each_state(&self, mut f: impl FnMut(S)) {
        let neurons =
            self.odor
                .iter()
                .chain([&self.punishment, &self.reward, &self.escape, &self.approach]);
        for n in neurons {
            f(n.v);
            f(n.u);
        }
        let synapses = self.odor_syn.iter().chain([
            &self.punishment_syn,
            &self.reward_syn,
            &self.escape_syn,
            &self.approach_syn,
        ]);
        for syn in synapses {
            f(syn.x);
            f(syn.s);
        }
        self.plastic.for_each_state(f);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::noise::NoiseSource;
    use crate::scalar::Fixed;

    /// The pre-motor currents in the window against the saturating sums, bit for bit, at the
    /// window's edges and on random activations and plastic weights inside it.
    fn premotor_currents_match<const O: usize>(cfg: &MbConfig) {
        let mut mb = MushroomBody::<Fixed, O>::new(cfg);
        assert!(mb.weights_in_premotor_window());
        let w_max = mb.stdp.w_max();
        let mut rng = NoiseSource::new(9);
        let mut pick = |w: i32| rng.bits_in_window(w);
        for _ in 0..20_000 {
            let s_odor: [Fixed; O] =
                core::array::from_fn(|_| Fixed::from_bits(pick(PREMOTOR_WINDOW.s)));
            let s = core::array::from_fn(|_| Fixed::from_bits(pick(PREMOTOR_WINDOW.s)));
            for odor in 0..O {
                for premotor in [ESCAPE, APPROACH] {
                    // Anywhere in [0, w_max], its ends included (the setter clips).
                    let w = Fixed::from_bits(pick(PREMOTOR_WINDOW.w_max).abs());
                    mb.set_weight(odor, premotor, w.min_of(w_max));
                }
            }
            assert_eq!(
                mb.premotor_currents_in_window(&s_odor, s),
                mb.premotor_currents(&s_odor, s)
            );
        }
    }

    #[test]
    fn the_premotor_currents_in_the_window_are_the_saturating_ones_bit_for_bit() {
        premotor_currents_match::<2>(&MbConfig::default());
        // The weights at the window's bounds, in a network of five odors, the most it allows.
        let cfg = MbConfig {
            w_excitatory: 16.0,
            w_inhibitory: -17.0,
            stdp: StdpConfig {
                w_max: 31.999,
                ..StdpConfig::DEFAULT
            },
            ..MbConfig::default()
        };
        premotor_currents_match::<5>(&cfg);
    }

    #[test]
    fn only_integer_fixed_weights_and_a_small_w_max_take_the_premotor_window() {
        let takes =
            |cfg: &MbConfig| MushroomBody::<Fixed, 2>::new(cfg).weights_in_premotor_window();
        assert!(takes(&MbConfig::default()));
        for cfg in [
            MbConfig {
                w_excitatory: 10.5,
                ..MbConfig::default()
            },
            MbConfig {
                w_inhibitory: 17.0,
                ..MbConfig::default()
            },
            MbConfig {
                stdp: StdpConfig {
                    w_max: 32.0,
                    ..StdpConfig::DEFAULT
                },
                ..MbConfig::default()
            },
        ] {
            assert!(!takes(&cfg), "{cfg:?}");
        }
        let six = MushroomBody::<Fixed, 6>::new(&MbConfig::default());
        assert!(!six.weights_in_premotor_window());
        let float = MushroomBody::<f64, 2>::new(&MbConfig::default());
        assert!(!float.weights_in_premotor_window());
    }

    /// The state of `mb`, bit for bit (its 32 state variables, then the network steps).
    fn bits<S: Scalar>(mb: &MushroomBody<S>) -> [u64; 33] {
        let mut v = [0; 33];
        let mut n = 0;
        mb.for_each_state(|x| {
            v[n] = x.to_bits_u64();
            n += 1;
        });
        assert_eq!(n, 32);
        v[n] = u64::from(mb.network_steps());
        v
    }

    /// Skipping the network steps after a quiet one against computing them all, bit for bit
    /// after every robot step, over encounters with every input and long silences; returns
    /// the skipped network steps.
    fn skipping_matches_stepping<S: Scalar>() -> u32 {
        let cfg = MbConfig::default();
        let (mut plain, mut skipping) =
            (MushroomBody::<S>::new(&cfg), MushroomBody::<S>::new(&cfg));
        let mut skipped = 0;
        for k in 0..400usize {
            let mut input = MbInput::<S>::default();
            let level = S::from_f64(0.8);
            match k % 80 {
                0..=2 => {
                    input.odor[0] = level;
                    input.punishment = level;
                }
                20..=22 => {
                    input.odor[1] = level;
                    input.reward = level;
                }
                40..=41 => input.odor[k / 80 % 2] = level,
                50 => input.punishment = S::from_f64(0.3),
                _ => {}
            }
            let (a, _) = plain.run_robot_step::<false>(&input, &mut ());
            let (b, n) = skipping.run_robot_step::<true>(&input, &mut ());
            skipped += n;
            assert_eq!(a, b, "output of robot step {k}");
            assert_eq!(bits(&plain), bits(&skipping), "state after robot step {k}");
        }
        skipped
    }

    #[test]
    fn quiet_network_steps_are_skipped_with_the_same_results() {
        // In fixed point the network comes to a quiet state some hundreds of network steps
        // into a silence (15,675 of the 40,000 steps are skipped); f64 never looks; f32
        // looks, but its decays do not stop within these silences (0 skipped).
        let skipped = skipping_matches_stepping::<Fixed>();
        assert!(skipped > 10_000, "skipped {skipped} of 40,000");
        assert_eq!(skipping_matches_stepping::<f64>(), 0);
        skipping_matches_stepping::<f32>();
    }
}

//! Izhikevich class-I spiking neuron (MODEL.md §2), forward-Euler integrated (§1).
//!
//! ```text
//! v' = k2 v² + k1 v + k0 − u + I
//! u' = a (b v − u)
//! if v ≥ v_peak: v ← c, u ← u + d
//! ```
//! One network step advances the neuron by `h` of Izhikevich's time units, split into
//! `substeps` equal Euler steps. Both derivatives are evaluated at the state at the start of
//! each Euler step (plain forward Euler). After each Euler step `v` is clamped below at
//! `v_min`, so strong inhibition cannot make Euler diverge.

use crate::scalar::{Coef, Scalar, way, whole};

/// Parameters of an Izhikevich neuron, in Izhikevich's units (mV, ms-like time units).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct NeuronConfig {
    /// Recovery time scale `a` [R: Izhikevich's class-1 value 0.02].
    pub a: f64,
    /// Recovery sensitivity `b` [R: class-1 value −0.1].
    pub b: f64,
    /// Reset potential `c` [R: class-1 value −55].
    pub c: f64,
    /// Recovery increment on a spike `d` [R: class-1 value 6].
    pub d: f64,
    /// Quadratic coefficient `k2` of v' [R: 0.04, the authors' group's form].
    pub k2: f64,
    /// Linear coefficient `k1` of v' [R: 5; Izhikevich's class-1 variant uses 4.1].
    pub k1: f64,
    /// Constant term `k0` of v' [R: 140; the variant uses 108].
    pub k0: f64,
    /// Spike peak: `v ≥ v_peak` is a spike [R: 30].
    pub v_peak: f64,
    /// Lower clamp of `v` [R: −90].
    pub v_min: f64,
    /// Initial membrane potential; `u(0) = b · v0` [R: −70].
    pub v0: f64,
    /// Integration step per network step, in Izhikevich's time units [R: 0.5].
    pub h: f64,
    /// Euler sub-steps per network step (each of length `h / substeps`) [R: 1].
    pub substeps: u16,
}

impl NeuronConfig {
    /// The class-I neuron of MODEL.md §2: `0.04 v² + 5 v + 140`, rheobase ≈ 22.56.
    pub const CLASS_1: NeuronConfig = NeuronConfig {
        a: 0.02,
        b: -0.1,
        c: -55.0,
        d: 6.0,
        k2: 0.04,
        k1: 5.0,
        k0: 140.0,
        v_peak: 30.0,
        v_min: -90.0,
        v0: -70.0,
        h: 0.5,
        substeps: 1,
    };

    /// Izhikevich's own class-1 variant (`0.04 v² + 4.1 v + 108`, from his 2004 figure
    /// code), rheobase ≈ 2.25.
    pub const CLASS_1_VARIANT: NeuronConfig = NeuronConfig {
        k1: 4.1,
        k0: 108.0,
        v0: -60.0,
        ..NeuronConfig::CLASS_1
    };

    /// The constant input current at which the resting state disappears (saddle-node
    /// bifurcation of the `v`-`u` system): `(k1 − b)² / (4 k2) − k0`.
    pub fn rheobase(&self) -> f64 {
        let k = self.k1 - self.b;
        k * k / (4.0 * self.k2) - self.k0
    }
}

impl Default for NeuronConfig {
    fn default() -> Self {
        NeuronConfig::CLASS_1
    }
}

/// [`NeuronConfig`] converted once into the working arithmetic (round to nearest).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NeuronParams<S: Scalar> {
    a: Coef<S>,
    b: Coef<S>,
    c: S,
    d: S,
    k2: Coef<S>,
    k1: Coef<S>,
    k0: S,
    v_peak: S,
    v_min: S,
    v0: S,
    dt: Coef<S>,
    substeps: u16,
    /// Whether `k2`, `k1`, `a`, `b` and `dt` take the ways of the class-I neuron at `h = 0.5`
    /// in fixed point ([`CLASS_ONE_WAYS`]) and `k1`, `k0` are inside [`WINDOW`]'s bounds,
    /// for which [`Izhikevich::step`] has an Euler step of its own (docs/decisions/0010).
    /// Set from the parameters themselves, which cannot change afterwards (the fields are
    /// private).
    class_one_ways: bool,
    /// `class_one_ways` with one Euler step per network step (the default): the network
    /// step is that Euler step alone, without the loop over sub-steps.
    class_one_single: bool,
}

/// Where the class-I Euler step needs no saturation: `−V ≤ v < V`, `−U ≤ u < U` and
/// `−I ≤ i < I` (the state and the input), for parameters with `−K1 ≤ k1 < K1` and
/// `−K0 ≤ k0 < K0` besides the class-I ways (`|k2|`, `|a|`, `|b|` below 1/4, `dt` a power of
/// two from 1/2 down). There no operation of the step can leave the 16.16 range (±32768):
/// - `v² ≤ V² = 16384`, `|k2 · v²| ≤ V²/4 = 4096` (rounded: a unit of the last place more
///   at most, here and below), `|k1 · v| ≤ K1 · V = 2176`;
/// - so every partial sum of `k2 v² + k1 v + k0 − u + i` is below
///   `4096 + 2176 + 2048 + 8192 + 8192 = 24704` in magnitude;
/// - `|b v| ≤ 32`, `|b v − u| ≤ 8224`, `|a (b v − u)| ≤ 2056`;
/// - `|v + dt · dv| ≤ 128 + 12352`, `|u + dt · du| ≤ 8192 + 1028`.
///
/// Inside the window the step's sums and the two products that could saturate (`v · v`,
/// `k1 · v`) are computed without saturation ([`Scalar::add_in_range`]), and the products
/// by `dt` by a rounding shift that is exact only away from the range's end: the same bits
/// as the saturating step. A step starting outside the window is the saturating one; the
/// reset's `u + d` keeps its saturation. Measured (`host-sim batch`, seeds 1–20 of each of
/// the seven scenarios, 21 million Euler steps): none started outside.
pub const WINDOW: Window = Window {
    v: 128,
    u: 8192,
    i: 8192,
    k1: 17,
    k0: 2048,
};

/// The bounds of [`WINDOW`], whole numbers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Window {
    /// Bound of `|v|`.
    pub v: i32,
    /// Bound of `|u|`.
    pub u: i32,
    /// Bound of the input current's magnitude.
    pub i: i32,
    /// Bound of `|k1|`.
    pub k1: i32,
    /// Bound of `|k0|`.
    pub k0: i32,
}

impl Window {
    /// The largest magnitude a partial sum of `dv` can take inside the window, as the proof
    /// of [`WINDOW`] adds it up (a quarter of `v²` for `k2 v²`).
    pub const fn dv_bound(&self) -> i32 {
        self.v * self.v / 4 + self.k1 * self.v + self.k0 + self.u + self.i
    }
}

// The proof of `WINDOW`, checked when the crate is compiled: `v²` below the range, `dv` with
// room for its rounding, and `v + dt · dv` (dt at most 1/2) inside the range.
const _: () = {
    let w = WINDOW;
    assert!(w.v * w.v < 32768 && w.dv_bound() < 32000 && w.v + w.dv_bound() / 2 + 1 < 32768);
    assert!(w.u + (w.v / 4 + w.u) / 4 + 1 < 32768);
};

/// A spike count kept in 32 bits (one spike a network step at most, so a robot step or a
/// window of up to `u32::MAX` network steps cannot wrap it) as the networks report it:
/// saturated at `u16::MAX`, as a `u16` count kept by saturating additions would be. Counting
/// in 32 bits and saturating once saves a saturation a spike on a Cortex-M.
#[inline]
pub(crate) fn saturated_count(count: u32) -> u16 {
    u16::try_from(count).unwrap_or(u16::MAX)
}

/// The ways to multiply ([`Coef::way`]) of `k2`, `k1`, `a`, `b` and `dt` for which the Euler
/// step is compiled with them: `k2`, `a`, `b` below 0.25 in magnitude, `k1` an integer, `dt`
/// a power of two. The same bits as choosing at every product; five choices fewer an Euler
/// step.
const CLASS_ONE_WAYS: [u8; 5] = [
    way::HIGH,
    way::INTEGER,
    way::HIGH,
    way::HIGH,
    way::POWER_OF_TWO,
];

/// The values a [`NeuronConfig`] derives, computed once in `f64`
/// (at compile time for a [`PreparedConfig`](crate::brain::PreparedConfig)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NeuronDerived {
    /// Length of one Euler step, `h / substeps`.
    pub dt: f64,
}

impl NeuronConfig {
    /// Euler sub-steps per network step; 0 is treated as 1.
    const fn substeps_or_one(&self) -> u16 {
        if self.substeps == 0 { 1 } else { self.substeps }
    }

    /// The derived values.
    pub const fn derive(&self) -> NeuronDerived {
        NeuronDerived {
            dt: self.h / self.substeps_or_one() as f64,
        }
    }
}

impl<S: Scalar> NeuronParams<S> {
    /// Converts the configuration. `substeps = 0` is treated as 1.
    pub fn new(cfg: &NeuronConfig) -> Self {
        Self::with(cfg, &cfg.derive())
    }

    /// [`new`](Self::new) with `derived = cfg.derive()` computed beforehand.
    pub(crate) fn with(cfg: &NeuronConfig, derived: &NeuronDerived) -> Self {
        let substeps = cfg.substeps_or_one();
        let (k2, k1, a, b, dt) = (
            Coef::new(cfg.k2),
            Coef::new(cfg.k1),
            Coef::new(cfg.a),
            Coef::new(cfg.b),
            Coef::new(derived.dt),
        );
        let k0 = S::from_f64(cfg.k0);
        let class_one_ways = [k2.way(), k1.way(), a.way(), b.way(), dt.way()] == CLASS_ONE_WAYS
            && k1.is_integer_within(WINDOW.k1)
            && k0.within(whole(WINDOW.k0));
        NeuronParams {
            a,
            b,
            c: S::from_f64(cfg.c),
            d: S::from_f64(cfg.d),
            k2,
            k1,
            k0,
            v_peak: S::from_f64(cfg.v_peak),
            v_min: S::from_f64(cfg.v_min),
            v0: S::from_f64(cfg.v0),
            dt,
            substeps,
            class_one_ways,
            class_one_single: class_one_ways && substeps == 1,
        }
    }
}

/// The state of one Izhikevich neuron.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Izhikevich<S> {
    /// Membrane potential `v` (after any reset this step).
    pub v: S,
    /// Recovery variable `u`.
    pub u: S,
}

/// What [`Izhikevich::step_unless_at_rest`] knows of a neuron's rest: the bits of the input
/// under which its last step left it unchanged, or nothing.
///
/// Nothing is `u64::MAX`, which is no input's bits in an arithmetic that looks for rests
/// ([`Scalar::NEURONS_REST`]: fixed point and `f32`, whose values are 32-bit words, zero
/// extended): a word, not an `Option`, so that the test is one comparison (on a Cortex-M3
/// the MB's robot step 1,000 instructions cheaper).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Rest(u64);

impl Rest {
    /// No rest known.
    pub const UNKNOWN: Rest = Rest(u64::MAX);

    /// Whether a rest is known.
    pub fn is_known(self) -> bool {
        self != Self::UNKNOWN
    }
}

impl Default for Rest {
    fn default() -> Self {
        Self::UNKNOWN
    }
}

impl<S: Scalar> Izhikevich<S> {
    /// A neuron at rest: `v = v0`, `u = b · v0`.
    pub fn new(p: &NeuronParams<S>) -> Self {
        Izhikevich {
            v: p.v0,
            u: p.b * p.v0,
        }
    }

    /// Advances one network step under input current `i`; returns whether it spiked.
    #[inline(always)]
    pub fn step(&mut self, p: &NeuronParams<S>, i: S) -> bool {
        if S::HAS_WAYS && p.class_one_single {
            use way::{HIGH, INTEGER, POWER_OF_TWO};
            return self.class_one_step::<HIGH, INTEGER, HIGH, HIGH, POWER_OF_TWO>(p, i);
        }
        let mut spiked = self.euler_step(p, i);
        // `substeps ≥ 1` (`NeuronParams::new`): the first Euler step is above.
        for _ in 1..p.substeps {
            spiked |= self.euler_step(p, i);
        }
        spiked
    }

    /// [`step`](Self::step), skipped where its result is known: `rest` holds the input `i`
    /// under which the neuron was seen at a fixed point (a step that left `v` and `u`
    /// unchanged, bit for bit, without a spike). The step is a function of `v`, `u`, the input
    /// and `p` alone, so under the same input (and the same `p`) it would leave them unchanged
    /// again. A silent neuron with a steady input costs a comparison instead of an Euler step.
    /// `rest` must start as [`Rest::UNKNOWN`] and go with this neuron and `p` only.
    #[inline]
    pub fn step_unless_at_rest(&mut self, p: &NeuronParams<S>, i: S, rest: &mut Rest) -> bool {
        if !S::NEURONS_REST {
            return self.step(p, i);
        }
        let input = i.to_bits_u64();
        if rest.0 == input {
            return false;
        }
        let (v, u) = (self.v.to_bits_u64(), self.u.to_bits_u64());
        let spiked = self.step(p, i);
        let unchanged = self.v.to_bits_u64() == v && self.u.to_bits_u64() == u;
        *rest = if !spiked && unchanged {
            Rest(input)
        } else {
            Rest::UNKNOWN
        };
        spiked
    }

    /// One Euler step of length `h / substeps`; returns whether it ended in a spike.
    ///
    /// The step compiled for the class-I ways exists only in an arithmetic that has ways
    /// ([`Scalar::HAS_WAYS`]): in `f64` a second copy of the inlined step, never taken, made
    /// the host's robot step 6 % slower. In fixed point it is the Cortex-M's step, and on a
    /// 64-bit host it takes the 64-bit forms of the ways: the fixed-point MB and BSN of
    /// `network_bench` 15–18 % faster.
    #[inline(always)]
    fn euler_step(&mut self, p: &NeuronParams<S>, i: S) -> bool {
        use way::ANY;
        if S::HAS_WAYS && p.class_one_ways {
            use way::{HIGH, INTEGER, POWER_OF_TWO};
            return self.class_one_step::<HIGH, INTEGER, HIGH, HIGH, POWER_OF_TWO>(p, i);
        }
        self.euler_step_by::<ANY, ANY, ANY, ANY, ANY>(p, i)
    }

    /// [`euler_step`](Self::euler_step) with `k2`, `k1`, `a`, `b` and `dt` multiplied the ways
    /// `K2`, `K1`, `A`, `B` and `DT` ([`Coef::times_by_way`]), each the parameter's own way or
    /// `way::ANY` ([`CLASS_ONE_WAYS`]).
    ///
    /// Out of line on 32-bit targets, on purpose: each parameter is loaded where it is used,
    /// once per Euler step. Inlined into [`step`](Self::step)'s loop, the compiler hoists all
    /// twelve out of it and spills them to the stack on every call, for a loop that runs once
    /// (one sub-step, the default): 40 more instructions per neuron update on a Cortex-M3. A
    /// 64-bit host has the registers, and inlines it.
    #[cfg_attr(target_pointer_width = "32", inline(never))]
    #[cfg_attr(not(target_pointer_width = "32"), inline(always))]
    fn euler_step_by<const K2: u8, const K1: u8, const A: u8, const B: u8, const DT: u8>(
        &mut self,
        p: &NeuronParams<S>,
        i: S,
    ) -> bool {
        let (v, u) = (self.v, self.u);
        // At the start of an Euler step v_min ≤ v < v_peak (a crossing is reset at once), so
        // with the defaults v² ≤ 8100 never comes near the 16.16 limit of 32768; with other
        // configurations it saturates, which still reads as a spike.
        let dv = p.k2.times_by_way::<K2>(v * v) + p.k1.times_by_way::<K1>(v) + p.k0 - u + i;
        let du = p.a.times_by_way::<A>(p.b.times_by_way::<B>(v) - u);
        self.v = (v + p.dt.times_by_way::<DT>(dv)).max_of(p.v_min);
        self.u = u + p.dt.times_by_way::<DT>(du);
        self.reset_at_peak(p)
    }

    /// [`euler_step_by`](Self::euler_step_by) with the class-I ways, computed without
    /// saturation where the step starts inside [`WINDOW`] (the same bits: nothing there can
    /// leave the range), and by `euler_step_by` itself elsewhere. On a Cortex-M3, which has
    /// no saturating addition, a saturated sum is three instructions and a plain one one:
    /// the step takes some 60 instructions instead of 105 (docs/decisions/0010). Out of line
    /// on 32-bit targets as `euler_step_by` is, with the window's test inside, so that each
    /// neuron's update calls one function.
    #[cfg_attr(target_pointer_width = "32", inline(never))]
    #[cfg_attr(not(target_pointer_width = "32"), inline(always))]
    fn class_one_step<const K2: u8, const K1: u8, const A: u8, const B: u8, const DT: u8>(
        &mut self,
        p: &NeuronParams<S>,
        i: S,
    ) -> bool {
        let (v, u) = (self.v, self.u);
        let inside =
            v.within(whole(WINDOW.v)) && u.within(whole(WINDOW.u)) && i.within(whole(WINDOW.i));
        if !inside {
            return self.euler_step_by::<K2, K1, A, B, DT>(p, i);
        }
        let v2 = v.mul_in_range(v);
        let dv = (p.k2.times_by_way::<K2>(v2))
            .add_in_range(p.k1.times_in_range_by_way::<K1>(v))
            .add_in_range(p.k0)
            .sub_in_range(u)
            .add_in_range(i);
        let du =
            p.a.times_by_way::<A>(p.b.times_by_way::<B>(v).sub_in_range(u));
        self.v = v
            .add_in_range(p.dt.times_in_range_by_way::<DT>(dv))
            .max_of(p.v_min);
        self.u = u.add_in_range(p.dt.times_in_range_by_way::<DT>(du));
        self.reset_at_peak(p)
    }

    /// The end of an Euler step: at `v ≥ v_peak` a spike, `v ← c` and `u ← u + d`.
    #[inline(always)]
    fn reset_at_peak(&mut self, p: &NeuronParams<S>) -> bool {
        if self.v >= p.v_peak {
            self.v = p.c;
            self.u += p.d;
            return true;
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scalar::Fixed;

    #[test]
    fn a_spike_count_saturates_as_a_u16_count_would() {
        for (count, reported) in [(0, 0), (1, 1), (65_535, 65_535), (65_536, 65_535)] {
            assert_eq!(saturated_count(count), reported);
        }
        assert_eq!(saturated_count(u32::MAX), u16::MAX);
    }

    #[test]
    fn the_class_one_neuron_in_fixed_point_has_its_own_euler_step() {
        let own = |cfg: &NeuronConfig| NeuronParams::<Fixed>::new(cfg).class_one_ways;
        let single = |cfg: &NeuronConfig| NeuronParams::<Fixed>::new(cfg).class_one_single;
        assert!(own(&NeuronConfig::CLASS_1));
        assert!(single(&NeuronConfig::CLASS_1));
        // k1 = 4.1 is not an integer; four sub-steps make dt = 1/8, still a power of two.
        assert!(!own(&NeuronConfig::CLASS_1_VARIANT));
        let fine = NeuronConfig {
            substeps: 4,
            ..NeuronConfig::CLASS_1
        };
        assert!(own(&fine));
        assert!(!single(&fine));
        let odd_step = NeuronConfig {
            h: 0.3,
            ..NeuronConfig::CLASS_1
        };
        assert!(!own(&odd_step));
        // One way to multiply in f64: the general step.
        assert!(!NeuronParams::<f64>::new(&NeuronConfig::CLASS_1).class_one_ways);
        // The window's bounds on k1 and k0: −17 ≤ k1 < 17, −2048 ≤ k0 < 2048.
        let with = |k1: f64, k0: f64| NeuronConfig {
            k1,
            k0,
            ..NeuronConfig::CLASS_1
        };
        for (k1, k0, inside) in [
            (16.0, 140.0, true),
            (-17.0, 140.0, true),
            (17.0, 140.0, false),
            (-18.0, 140.0, false),
            (5.0, 2047.99, true),
            (5.0, -2048.0, true),
            (5.0, 2048.0, false),
            (5.0, -2048.01, false),
        ] {
            assert_eq!(own(&with(k1, k0)), inside, "k1 {k1}, k0 {k0}");
        }
    }

    /// Parameters with the class-I ways at the ends of the window's bounds (`k2`, `a`, `b`
    /// just below 1/4 in magnitude, `k1` and `k0` at their bounds, `dt = 1/2`), and the
    /// class-I neuron's own.
    fn class_one_extremes() -> [NeuronParams<Fixed>; 5] {
        let base = NeuronConfig::CLASS_1;
        // The largest magnitude a parameter of the high-word way has: (2³⁰ − 1) / 2³².
        let q = (((1u64 << 30) - 1) as f64) / (1u64 << 32) as f64;
        let cfg = |k2: f64, k1: f64, k0: f64, a: f64, b: f64| NeuronConfig {
            k2,
            k1,
            k0,
            a,
            b,
            ..base
        };
        [
            base,
            cfg(q, 16.0, 2047.99, q, q),
            cfg(-q, -17.0, -2048.0, q, -q),
            cfg(q, -17.0, 2047.99, -q, q),
            cfg(-q, 16.0, -2048.0, -q, -q),
        ]
        .map(|c| {
            let p = NeuronParams::<Fixed>::new(&c);
            assert!(p.class_one_ways, "{c:?}");
            p
        })
    }

    #[test]
    fn the_class_one_step_without_saturation_is_the_saturating_step_bit_for_bit() {
        use crate::noise::NoiseSource;
        use crate::scalar::way::{HIGH, INTEGER, POWER_OF_TWO};
        let edges = |w: i32| [-w << 16, -(w << 16) + 1, -1, 0, 1, (w << 16) - 1, w << 16];
        let mut rng = NoiseSource::new(11);
        let (mut inside, mut outside) = (0, 0);
        for p in class_one_extremes() {
            let mut check = |v: i32, u: i32, i: i32| {
                let start = Izhikevich {
                    v: Fixed::from_bits(v),
                    u: Fixed::from_bits(u),
                };
                let i = Fixed::from_bits(i);
                let (mut plain, mut windowed) = (start, start);
                let a = plain.euler_step_by::<HIGH, INTEGER, HIGH, HIGH, POWER_OF_TWO>(&p, i);
                let b = windowed.class_one_step::<HIGH, INTEGER, HIGH, HIGH, POWER_OF_TWO>(&p, i);
                assert_eq!((a, plain), (b, windowed), "from {start:?} under {i:?}");
                let w = |b: i32| Fixed::from_bits(b << 16);
                let within = start.v.within(w(WINDOW.v))
                    && start.u.within(w(WINDOW.u))
                    && i.within(w(WINDOW.i));
                if within { inside += 1 } else { outside += 1 }
            };
            // The window's corners and edges, and just outside them.
            for v in edges(WINDOW.v) {
                for u in edges(WINDOW.u) {
                    for i in edges(WINDOW.i) {
                        check(v, u, i);
                    }
                }
            }
            // Random states inside the window and around it, and anywhere at all.
            for _ in 0..20_000 {
                let r = |rng: &mut NoiseSource, w: i32| {
                    (rng.next_u32() % (w as u32 * 2 * 65536 + 512)) as i32 - (w << 16) - 256
                };
                check(
                    r(&mut rng, WINDOW.v),
                    r(&mut rng, WINDOW.u),
                    r(&mut rng, WINDOW.i),
                );
                let any = |rng: &mut NoiseSource| rng.next_u32() as i32;
                check(any(&mut rng), any(&mut rng), any(&mut rng));
            }
        }
        assert!(
            inside > 100_000 && outside > 100_000,
            "{inside} inside, {outside} outside"
        );
    }

    /// `step_unless_at_rest` against `step`, bit for bit, over held inputs (rest, a spiking
    /// input, a sub-threshold one, rest again); returns how many steps it skipped.
    fn skipping_matches_stepping<S: Scalar>() -> usize {
        let p = NeuronParams::<S>::new(&NeuronConfig::CLASS_1);
        let (mut plain, mut memo) = (Izhikevich::new(&p), Izhikevich::new(&p));
        let mut rest = Rest::UNKNOWN;
        let mut skipped = 0;
        for (level, steps) in [
            (0.0, 4000),
            (40.0, 300),
            (20.0, 400),
            (0.0, 4000),
            (40.0, 50),
        ] {
            let i = S::from_f64(level);
            for _ in 0..steps {
                skipped += usize::from(rest == Rest(i.to_bits_u64()));
                let a = plain.step(&p, i);
                let b = memo.step_unless_at_rest(&p, i, &mut rest);
                assert_eq!(a, b);
                assert_eq!(plain.v.to_bits_u64(), memo.v.to_bits_u64());
                assert_eq!(plain.u.to_bits_u64(), memo.u.to_bits_u64());
            }
        }
        skipped
    }

    #[test]
    fn no_input_of_a_resting_arithmetic_is_an_unknown_rest() {
        // `Rest::UNKNOWN` is u64::MAX: the arithmetics that look for rests have 32-bit words.
        const { assert!(Fixed::NEURONS_REST && f32::NEURONS_REST && !f64::NEURONS_REST) };
        for x in [Fixed::MIN, Fixed::MAX, Fixed::from_bits(-1), Fixed::ZERO] {
            assert!(x.to_bits_u64() <= u64::from(u32::MAX));
        }
        for x in [
            f32::NAN,
            -f32::NAN,
            f32::NEG_INFINITY,
            -0.0,
            f32::MIN,
            f32::from_bits(u32::MAX),
        ] {
            assert!(x.to_bits_u64() <= u64::from(u32::MAX));
        }
        assert!(!Rest::default().is_known());
    }

    #[test]
    fn a_neuron_at_rest_is_skipped_with_the_same_results() {
        // Fixed point comes to rest within the long silent stretches (some 800 steps after
        // the initial state); f64 does not look for a rest, and only must give the same
        // results.
        let (fixed, float) = (
            skipping_matches_stepping::<Fixed>(),
            skipping_matches_stepping::<f64>(),
        );
        assert!(fixed > 1000, "skipped: fixed {fixed}, f64 {float}");
    }

    /// Network steps until a plain `step` under a steady input `level` first leaves `v` and
    /// `u` unchanged, bit for bit (`None` within `limit`).
    fn steps_to_rest<S: Scalar>(level: f64, limit: usize) -> Option<usize> {
        let p = NeuronParams::<S>::new(&NeuronConfig::CLASS_1);
        let mut n = Izhikevich::new(&p);
        let i = S::from_f64(level);
        (1..=limit).find(|_| {
            let (v, u) = (n.v.to_bits_u64(), n.u.to_bits_u64());
            let spiked = n.step(&p, i);
            !spiked && n.v.to_bits_u64() == v && n.u.to_bits_u64() == u
        })
    }

    #[test]
    fn how_soon_each_arithmetic_comes_to_rest() {
        // What `Scalar::NEURONS_REST` rests on: fixed point soon, f32 under some steady
        // inputs, f64 only after thousands of steps of one held input, if at all.
        let fixed = steps_to_rest::<Fixed>(0.0, 20_000);
        assert!(fixed.is_some_and(|n| n < 2_000), "fixed: {fixed:?}");
        assert!(steps_to_rest::<f32>(10.0, 20_000).is_some());
        assert_eq!(steps_to_rest::<f64>(0.0, 20_000), None);
        assert_eq!(steps_to_rest::<f64>(10.0, 20_000), None);
        assert!(steps_to_rest::<f64>(20.0, 20_000).is_some_and(|n| n > 3_000));
        const { assert!(Fixed::NEURONS_REST && f32::NEURONS_REST && !f64::NEURONS_REST) };
    }

    #[test]
    fn rheobase_of_both_forms() {
        assert!((NeuronConfig::CLASS_1.rheobase() - 22.5625).abs() < 1e-9);
        assert!((NeuronConfig::CLASS_1_VARIANT.rheobase() - 2.25).abs() < 1e-9);
    }

    #[test]
    fn rests_without_input() {
        let p = NeuronParams::<Fixed>::new(&NeuronConfig::CLASS_1);
        let mut n = Izhikevich::new(&p);
        for _ in 0..10_000 {
            assert!(!n.step(&p, Fixed::ZERO));
        }
        // The stable resting point of 0.04 v² + 5.1 v + 140 = 0 (u = b v): v = −87.5.
        assert!((n.v.to_f64() + 87.5).abs() < 0.05, "v = {:?}", n.v);
    }

    #[test]
    fn overshooting_step_saturates_and_spikes() {
        let p = NeuronParams::<Fixed>::new(&NeuronConfig::CLASS_1);
        let mut n = Izhikevich::new(&p);
        n.v = Fixed::from_f64(29.9);
        // From just below the peak, one step lands far past 181, where v² overflows 16.16.
        assert!(n.step(&p, Fixed::from_f64(30_000.0)));
        assert_eq!(n.v, Fixed::from_f64(-55.0));
        n.v = Fixed::from_f64(200.0);
        assert!(n.step(&p, Fixed::MAX));
    }
}

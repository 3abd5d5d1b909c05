//! Seeded, platform-independent noise for the BSN drive currents (MODEL.md §6: σ = 2).
//!
//! The generator is xoshiro128++ (`rand_xoshiro`, through `rand_core`): 16 bytes of state,
//! 32-bit operations only, cheap on a Cortex-M0/M3. A normal deviate is the sum of four
//! 16-bit uniforms taken from 64 random bits (Irwin–Hall, n = 4), centred and scaled to unit
//! variance. It uses integer operations only, so the *same integer* comes out on every target
//! and in both arithmetics: the fixed-point and the `f64` brain are driven by identical noise
//! samples (see [`Scalar::from_q16`]). Its variance is exactly 1; its tails end at ±√12/… =
//! ±3.46 σ (a true Gaussian exceeds that with probability 5·10⁻⁴). See
//! `docs/decisions/0001-time-base-and-noise.md`.

use rand_core::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro128PlusPlus;

use crate::scalar::{Coef, Scalar};

/// The mean of a sum of four `u16` uniforms: 4 · 65535 / 2.
const IRWIN_HALL_MEAN: i32 = 2 * 0xFFFF;

/// √3: a sum of four U(0, 1) has variance 4/12 = 1/3.
const IRWIN_HALL_SCALE: f64 = 1.732_050_807_568_877_2;

/// A seeded stream of approximately normal deviates.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct NoiseSource {
    rng: Xoshiro128PlusPlus,
}

impl NoiseSource {
    /// A stream determined entirely by `seed`.
    pub fn new(seed: u64) -> Self {
        NoiseSource {
            rng: Xoshiro128PlusPlus::seed_from_u64(seed),
        }
    }

    /// The next deviate as an integer `q`: `q · 2⁻¹⁶ / √3` has zero mean and unit variance.
    /// The range is `±131070`.
    #[inline]
    pub fn next_q16(&mut self) -> i32 {
        let a = self.rng.next_u32();
        let b = self.rng.next_u32();
        let sum = (a & 0xFFFF) + (a >> 16) + (b & 0xFFFF) + (b >> 16);
        sum as i32 - IRWIN_HALL_MEAN
    }

    /// The next 32 uniformly distributed bits.
    #[inline]
    pub fn next_u32(&mut self) -> u32 {
        self.rng.next_u32()
    }

    /// The next deviate times `scale`, where `scale` comes from [`NoiseSource::scale`].
    #[inline]
    pub fn sample<S: Scalar>(&mut self, scale: Coef<S>) -> S {
        scale * S::from_q16(self.next_q16())
    }

    /// [`sample`](Self::sample) for a `scale` whose way is `WAY`, multiplied without
    /// saturation ([`Coef::times_in_range_by_way`]): the same bits where `|scale| < 2¹⁴`, since
    /// `|next_q16()| < 2¹⁷` units of 2⁻¹⁶.
    #[inline(always)]
    pub fn sample_in_range<S: Scalar, const WAY: u8>(&mut self, scale: Coef<S>) -> S {
        scale.times_in_range_by_way::<WAY>(S::from_q16(self.next_q16()))
    }

    /// The factor that turns [`NoiseSource::next_q16`] into a deviate of standard deviation
    /// `sigma`.
    pub fn scale<S: Scalar>(sigma: f64) -> Coef<S> {
        Coef::new(Self::scale_value(sigma))
    }

    /// The value of [`scale`](Self::scale), in `f64` (a constant function, for the values a
    /// configuration derives).
    pub const fn scale_value(sigma: f64) -> f64 {
        sigma * IRWIN_HALL_SCALE
    }

    /// Feeds a fingerprint of the generator state to `f` (for state digests): the next two
    /// 64-bit outputs of a copy, which the 128-bit state determines.
    pub fn for_each_state(&self, f: impl FnMut(u64)) {
        let mut probe = self.rng.clone();
        [probe.next_u64(), probe.next_u64()].into_iter().for_each(f);
    }
}

#[cfg(test)]
impl NoiseSource {
    /// For the windows' tests: the bits of a 16.16 value in `[−bound, bound)`, one of its
    /// edges (`−bound`, the last value below `bound`, zero) a quarter of the time each,
    /// uniform over it otherwise.
    pub(crate) fn bits_in_window(&mut self, bound: i32) -> i32 {
        let edges = [-(bound << 16), (bound << 16) - 1, 0];
        match self.next_u32() % 4 {
            k @ 0..=2 => edges[k as usize],
            _ => (self.next_u32() % ((2 * bound as u32) << 16)) as i32 - (bound << 16),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_variance_zero_mean() {
        let mut n = NoiseSource::new(7);
        let scale = NoiseSource::scale::<f64>(1.0);
        let count = 200_000;
        let (mut sum, mut sq, mut beyond_2) = (0.0, 0.0, 0);
        for _ in 0..count {
            let x: f64 = n.sample(scale);
            sum += x;
            sq += x * x;
            if x.abs() > 2.0 {
                beyond_2 += 1;
            }
            assert!(x.abs() <= 3.465);
        }
        let mean = sum / count as f64;
        let var = sq / count as f64 - mean * mean;
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((var - 1.0).abs() < 0.01, "variance {var}");
        // A Gaussian has 4.55 % beyond 2σ; Irwin–Hall(4) has 3.9 %.
        let frac = beyond_2 as f64 / count as f64;
        assert!((0.03..0.05).contains(&frac), "beyond 2σ: {frac}");
    }

    #[test]
    fn same_seed_same_stream_different_seed_different_stream() {
        let mut a = NoiseSource::new(1);
        let mut b = NoiseSource::new(1);
        let mut c = NoiseSource::new(2);
        let sa: [i32; 8] = core::array::from_fn(|_| a.next_q16());
        let sb: [i32; 8] = core::array::from_fn(|_| b.next_q16());
        let sc: [i32; 8] = core::array::from_fn(|_| c.next_q16());
        assert_eq!(sa, sb);
        assert_ne!(sa, sc);
    }
}

//! The scalar abstraction: the same model code runs in fixed point (the product) and in
//! `f64` (the reference), so accuracy checks compare one implementation in two arithmetics.
//!
//! # The fixed-point format
//! [`Fixed`] is a signed 32-bit number with 16 integer and 16 fractional bits
//! ([`fixed::types::I16F16`]): range ±32768, resolution 2⁻¹⁶ ≈ 1.5·10⁻⁵. Every quantity of the
//! neural model fits with room to spare (membrane potentials −90…30 mV, synaptic states below
//! about 110, currents of a few hundred, weights 0…20), and a 32 × 32 → 64-bit multiply is a
//! single `SMULL` on a Cortex-M3/M4. See `docs/decisions/0002-fixed-point-format.md`.
//!
//! # Arithmetic rules of [`Fixed`]
//! - `+`, `-` and unary `-` **saturate** at the ends of the range: an Euler step that
//!   overshoots the spike peak (v² passes 32768 near v = 181) pins at the range end instead of
//!   wrapping, and the spike test still sees `v ≥ v_peak`.
//! - `*` computes the exact 64-bit product, **rounds to nearest** (ties up) and saturates.
//!   Rounding, not truncation, keeps long products of decay factors unbiased.
//! - Constants enter through [`Scalar::from_f64`], which rounds to nearest (ties to even) and
//!   saturates; NaN becomes zero. Truncated constants make spikes systematically late.
//! - Model *parameters* that multiply state (Izhikevich's `a`, `b`, `0.04`, `1/τ`, decay
//!   factors, ...) are [`Coef`]s: in fixed point a 32-bit mantissa with its own binary exponent,
//!   so every parameter keeps 30 significant bits. Stored as 16.16, `0.04` would be 0.039993 and
//!   `a = 0.02` would be 0.020004; those errors of 1.6·10⁻⁴ and 2.1·10⁻⁴ shift the rheobase and
//!   make spike trains drift from the reference near threshold by up to 8 %. A `Coef` product
//!   is still one 32 × 32 → 64-bit multiply, a rounding shift and a saturation.
//!
//! - Where an equation cannot leave the range (a window of its state, inputs and parameters,
//!   proven in its doc comment), it uses [`Scalar::add_in_range`] and its kin: plain
//!   wrapping operations in fixed point, the same bits as the saturating ones there, and
//!   one instruction a sum instead of three on a Cortex-M3.
//!
//! None of these operations can panic, in debug or release.

use core::fmt;
use core::ops::{Add, AddAssign, Mul, Neg, Sub, SubAssign};

use fixed::types::I16F16;

use crate::trig::{self, BinAngle};

/// 2³², the full turn of a [`BinAngle`], as a float.
const TURN: f64 = 4_294_967_296.0;

/// A [`BinAngle`] in radians.
#[inline]
fn bin_to_rad(a: BinAngle) -> f64 {
    a as f64 * (core::f64::consts::TAU / TURN)
}

/// Radians (any value) as a [`BinAngle`], rounded to nearest and wrapped.
#[inline]
fn rad_to_bin(rad: f64) -> BinAngle {
    let turns = rad / core::f64::consts::TAU;
    let frac = turns - libm::floor(turns);
    (libm::round(frac * TURN) as u64) as u32
}

/// Number of fractional bits of the fixed-point format, and the scale of [`Scalar::from_q16`].
pub const FRAC_BITS: u32 = 16;

/// A number the brain can compute with.
///
/// Implemented by [`Fixed`] (product) and `f64` (reference). Model code uses only these
/// operations, so both arithmetics run the very same equations.
pub trait Scalar:
    Copy
    + PartialEq
    + PartialOrd
    + Default
    + fmt::Debug
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + 'static
{
    /// Zero.
    const ZERO: Self;
    /// One.
    const ONE: Self;
    /// Short name of the arithmetic, for reports (`"fixed"`, `"f64"`).
    const NAME: &'static str;

    /// Converts a constant: round to nearest, saturate at the range ends, NaN → zero.
    fn from_f64(x: f64) -> Self;
    /// The value as an `f64` (exact for both implementations).
    fn to_f64(self) -> f64;
    /// The number `q · 2⁻¹⁶`, exact in both arithmetics. Stochastic inputs are generated as
    /// such integers, so the fixed and the `f64` brain see identical noise samples.
    fn from_q16(q: i32) -> Self;
    /// The raw bits of the value, for state digests (bit-for-bit comparisons).
    fn to_bits_u64(self) -> u64;
    /// Whether [`Izhikevich::step_unless_at_rest`](crate::neuron::Izhikevich::step_unless_at_rest)
    /// looks for a rest: a neuron of this arithmetic comes to an exact rest often enough for
    /// the check to pay. A hint for speed only: a step skipped at rest and a step computed
    /// give the same bits.
    const NEURONS_REST: bool;

    /// The representation of a model parameter (see [`Coef`]).
    type CoefRepr: Copy + PartialEq + fmt::Debug;
    /// Converts a parameter to its representation, as precisely as the arithmetic allows.
    fn coef_repr(x: f64) -> Self::CoefRepr;
    /// `self` times a parameter, rounded to nearest and saturated.
    fn mul_coef(self, c: Self::CoefRepr) -> Self;
    /// The parameter's value in this arithmetic (rounded to nearest).
    fn coef_value(c: Self::CoefRepr) -> Self;
    /// Whether this arithmetic multiplies by a parameter in more than one way ([`way`]), so
    /// that model code compiled for its parameters' ways ([`Coef::times_by_way`]) is a
    /// different, cheaper computation of the same bits. Where it is `false`, that code is
    /// not compiled at all: a second copy of a step would only cost flash and, inlined on a
    /// host, speed (docs/decisions/0010).
    const HAS_WAYS: bool = false;
    /// Which way (a [`way`] number) [`mul_coef`](Self::mul_coef) multiplies by `c`;
    /// [`way::ANY`] in an arithmetic with one way.
    #[inline]
    fn coef_way(_c: Self::CoefRepr) -> u8 {
        way::ANY
    }
    /// [`mul_coef`](Self::mul_coef) for a `c` whose [`coef_way`](Self::coef_way) is `WAY`,
    /// the way chosen when the code is compiled. The same bits when `WAY` is `c`'s way or
    /// [`way::ANY`]; another way gives a wrong product (never a panic).
    #[inline(always)]
    fn mul_coef_by_way<const WAY: u8>(self, c: Self::CoefRepr) -> Self {
        self.mul_coef(c)
    }

    /// `self + o` for operands whose sum the caller has shown to be inside the range: in
    /// fixed point the addition then needs no saturation (out of the range it would wrap,
    /// never panic); elsewhere it is `+`. The same bits as `+` wherever the sum is in range.
    #[inline(always)]
    fn add_in_range(self, o: Self) -> Self {
        self + o
    }
    /// `self - o`, as [`add_in_range`](Self::add_in_range).
    #[inline(always)]
    fn sub_in_range(self, o: Self) -> Self {
        self - o
    }
    /// `self * o`, as [`add_in_range`](Self::add_in_range): rounded, not saturated.
    #[inline(always)]
    fn mul_in_range(self, o: Self) -> Self {
        self * o
    }
    /// [`mul_coef_by_way`](Self::mul_coef_by_way) for a product the caller has shown to be
    /// inside the range, `WAY` being `c`'s way: in fixed point the integer and the split
    /// ways then need no saturation, and the power-of-two way rounds in fewer instructions.
    /// The same bits as `mul_coef_by_way` there.
    #[inline(always)]
    fn mul_coef_in_range_by_way<const WAY: u8>(self, c: Self::CoefRepr) -> Self {
        self.mul_coef_by_way::<WAY>(c)
    }
    /// Whether `−bound ≤ self < bound`, for a `bound` from 0 to 2¹⁴ (any other bound gives
    /// an answer of no meaning, and no panic).
    #[inline(always)]
    fn within(self, bound: Self) -> bool {
        -bound <= self && self < bound
    }
    /// Whether every value of `xs` is [`within`](Self::within) `bound`.
    #[inline(always)]
    fn all_within<'a>(xs: impl IntoIterator<Item = &'a Self>, bound: Self) -> bool {
        xs.into_iter().all(|x| x.within(bound))
    }

    /// The value as `q · 2⁻¹⁶`, rounded to nearest and saturated (for telemetry).
    fn to_q16(self) -> i32;
    /// The cartesian form `(len cos a, len sin a)` of a polar vector, each product rounded
    /// once (fixed point multiplies by the 30-bit sine and cosine).
    fn from_polar(len: Self, a: BinAngle) -> (Self, Self);
    /// The polar form of `(x, y)`: its angle `atan2(y, x)` and its length.
    fn polar(x: Self, y: Self) -> (BinAngle, Self);

    /// The larger of two values.
    #[inline]
    fn max_of(self, other: Self) -> Self {
        if other > self { other } else { self }
    }
    /// The smaller of two values.
    #[inline]
    fn min_of(self, other: Self) -> Self {
        if other < self { other } else { self }
    }
    /// `self` limited to `[lo, hi]` (requires `lo <= hi`; NaN maps to `lo`).
    #[inline]
    fn clamp_to(self, lo: Self, hi: Self) -> Self {
        if self >= lo {
            if self > hi { hi } else { self }
        } else {
            lo
        }
    }
}

/// The whole number `n` (`|n| < 2¹⁵`) as a number of the arithmetic, exactly: the windows'
/// bounds.
#[inline(always)]
pub(crate) fn whole<S: Scalar>(n: i32) -> S {
    S::from_q16(n << 16)
}

/// A model parameter that multiplies a state variable: `coef * x` is `x` scaled by the
/// parameter, computed with the parameter's full precision (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coef<S: Scalar>(S::CoefRepr);

impl<S: Scalar> Coef<S> {
    /// Converts a parameter value.
    #[inline]
    pub fn new(x: f64) -> Self {
        Coef(S::coef_repr(x))
    }

    /// `self * x`, always inlined, for the neuron's Euler step (up to 1,000 a robot step in the
    /// rescue brain). A `*` is a call to one shared function, which keeps the image small;
    /// inlined there, the products cost 7 % fewer instructions per robot step on a Cortex-M3
    /// for 1 KiB of flash (docs/decisions/0010).
    #[inline(always)]
    pub fn times(self, x: S) -> S {
        x.mul_coef(self.0)
    }

    /// [`times`](Self::times) the way `WAY` ([`Scalar::mul_coef_by_way`]), which must be
    /// this parameter's [`way`](Self::way) or [`way::ANY`] for the product to be right.
    #[inline(always)]
    pub fn times_by_way<const WAY: u8>(self, x: S) -> S {
        x.mul_coef_by_way::<WAY>(self.0)
    }

    /// [`times_by_way`](Self::times_by_way) for a product the caller has shown to be inside
    /// the range ([`Scalar::mul_coef_in_range_by_way`]).
    #[inline(always)]
    pub fn times_in_range_by_way<const WAY: u8>(self, x: S) -> S {
        x.mul_coef_in_range_by_way::<WAY>(self.0)
    }

    /// The way the arithmetic multiplies by this parameter (a [`way`] number).
    #[inline]
    pub fn way(self) -> u8 {
        S::coef_way(self.0)
    }

    /// Whether this parameter is an integer of the fixed-point way [`way::INTEGER`] (an
    /// exact product) with `−bound ≤ self < bound`: the test of the windows' weights. False
    /// in an arithmetic with one way.
    pub(crate) fn is_integer_within(self, bound: i32) -> bool {
        // Its value by the integer way, which the first test makes its own.
        self.way() == way::INTEGER && (-bound..bound).contains(&self.whole_value())
    }

    /// The parameter by the integer way as a whole number (`1 · self`, its integer part): its
    /// value, where [`is_integer_within`](Self::is_integer_within) holds.
    pub(crate) fn whole_value(self) -> i32 {
        self.times_by_way::<{ way::INTEGER }>(S::ONE).to_q16() >> 16
    }

    /// The parameter as a plain number of the arithmetic (rounded to nearest).
    #[inline]
    pub fn value(self) -> S {
        S::coef_value(self.0)
    }
}

impl<S: Scalar> Mul<S> for Coef<S> {
    type Output = S;
    #[inline]
    fn mul(self, rhs: S) -> S {
        rhs.mul_coef(self.0)
    }
}

/// A fixed-point parameter: `mantissa · 2^−shift`, the parameter rounded to 30 significant
/// bits (any parameter from 2⁻³² to 2³⁰), then reduced: trailing zero bits of the mantissa are
/// moved into the exponent (`0.5` is `1 · 2⁻¹`, `5` is `5 · 2⁰`). The value is the same, so is
/// every product; the reduced form lets [`FixedCoef::scale`] pick, once at construction, the
/// cheapest of five exact ways to compute it (`Kind`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct FixedCoef {
    mantissa: i32,
    shift: u8,
    kind: Kind,
    /// The exponent of the rounding term the kind adds: `shift − 33` for `Kind::High`,
    /// `shift − 1` for the others that shift (0 for `Kind::Integer`, which does not round).
    round: Shift,
    /// The rounding term itself, `2^round` (loaded with the mantissa, where computing it
    /// would be two instructions in every product on a Cortex-M3).
    half: u32,
    /// The shift that ends the kind's product: `shift − 32` for `Kind::High` (it shifts the
    /// high word), `shift` for the others.
    down: Shift,
}

/// A shift amount from 0 to 31, as a type whose values are just those: a shift by one
/// (`wrapping_shl`, `wrapping_shr`) then needs no masking of its amount, which a Cortex-M3
/// would do with an instruction of its own in every product (the compiler knows an enum's
/// range where it loads one).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
#[rustfmt::skip]
enum Shift {
    S0, S1, S2, S3, S4, S5, S6, S7, S8, S9, S10, S11, S12, S13, S14, S15,
    S16, S17, S18, S19, S20, S21, S22, S23, S24, S25, S26, S27, S28, S29, S30, S31,
}

impl Shift {
    /// `n` modulo 32.
    const fn of(n: u32) -> Shift {
        use Shift::*;
        #[rustfmt::skip]
        const ALL: [Shift; 32] = [
            S0, S1, S2, S3, S4, S5, S6, S7, S8, S9, S10, S11, S12, S13, S14, S15,
            S16, S17, S18, S19, S20, S21, S22, S23, S24, S25, S26, S27, S28, S29, S30, S31,
        ];
        ALL[(n % 32) as usize]
    }

    /// The amount.
    #[inline(always)]
    const fn get(self) -> u32 {
        self as u32
    }
}

/// How [`FixedCoef::scale_halves`] computes `round(x · mantissa / 2^shift)`: each way gives
/// the general formula's bits (tested at every shift); they differ in instructions on a
/// 32-bit core. Each kind's discriminant is its [`way`] number.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
enum Kind {
    /// `shift ≥ 33` (every parameter below 0.25 in magnitude; a reduced shift of 32 is
    /// kept as twice the mantissa at 33): the product's high word, a rounding add and a
    /// shift.
    High = way::HIGH,
    /// `shift = 0` (an integer parameter): the saturated product.
    Integer = way::INTEGER,
    /// `mantissa = 1`, `shift` 1 to 31 (1/2, 1/4, ...): a rounding shift of `x`, no product.
    PowerOfTwo = way::POWER_OF_TWO,
    /// `shift` 1 to 31 and `|mantissa| < 2^shift` (a parameter below 1 in magnitude, such
    /// as a decay factor): the product's two halves shifted apart; the result cannot leave
    /// the range of `x`, so it is not saturated.
    Fraction = way::FRACTION,
    /// Any other `shift` from 1 to 31: the product's two halves shifted apart, saturated.
    Split = way::SPLIT,
}

impl Kind {
    /// The kind's number in [`way`] (its discriminant).
    const fn way(self) -> u8 {
        self as u8
    }

    /// The kind numbered `way`; `None` for [`way::ANY`] (and any other number).
    const fn of_way(way: u8) -> Option<Kind> {
        match way {
            way::HIGH => Some(Kind::High),
            way::INTEGER => Some(Kind::Integer),
            way::POWER_OF_TWO => Some(Kind::PowerOfTwo),
            way::FRACTION => Some(Kind::Fraction),
            way::SPLIT => Some(Kind::Split),
            _ => None,
        }
    }
}

/// The ways an arithmetic multiplies by a parameter, numbered, so that model code can pick
/// one when it is compiled ([`Coef::times_by_way`]): fixed point's five (see
/// [`FixedCoef`]); `f64` and `f32` have one, [`ANY`](way::ANY).
pub mod way {
    /// A parameter below 0.25 in magnitude: the product's high word.
    pub const HIGH: u8 = 0;
    /// An integer parameter: the saturated product.
    pub const INTEGER: u8 = 1;
    /// A power of two from 1/2 down to 2⁻³¹: a rounding shift.
    pub const POWER_OF_TWO: u8 = 2;
    /// Another parameter below 1 in magnitude: the product's halves, not saturated.
    pub const FRACTION: u8 = 3;
    /// Any other parameter: the product's halves, saturated.
    pub const SPLIT: u8 = 4;
    /// Whatever way the parameter takes, chosen at run time.
    pub const ANY: u8 = u8::MAX;
}

/// The largest exponent a [`FixedCoef`] uses; keeps `bits · mantissa` and the rounding term
/// inside an `i64`.
const MAX_COEF_SHIFT: u32 = 62;

impl FixedCoef {
    /// Converts a parameter: NaN → 0, ±∞ and |x| ≥ 2³⁰ saturate.
    ///
    /// The exponent is the largest `shift ≤ 62` with `|x| · 2^shift < 2³⁰`, and the mantissa
    /// `x · 2^shift` rounded to nearest, ties away from zero. Integer operations on the bits
    /// of `x` only (exact; no floating-point code on an MCU without an FPU).
    pub const fn new(x: f64) -> Self {
        const ZERO: FixedCoef = FixedCoef::from_parts(0, 0);
        let Some(d) = Decoded::of(x) else {
            return ZERO;
        };
        let Some((m, e)) = d.finite else {
            // ±∞: saturated at shift 0.
            return FixedCoef::from_parts(if d.negative { i32::MIN } else { i32::MAX }, 0);
        };
        // |x| = m · 2^e with 2^top ≤ m < 2^(top + 1): floor(log2 |x|) = top + e.
        let top = (63 - m.leading_zeros()) as i32;
        let log2 = top + e;
        let shift = if log2 >= 29 {
            0
        } else if 29 - log2 > MAX_COEF_SHIFT as i32 {
            MAX_COEF_SHIFT
        } else {
            (29 - log2) as u32
        };
        // |x| · 2^shift = m · 2^t, rounded half away from zero.
        let t = e + shift as i32;
        let magnitude: u64 = if t >= 0 {
            // Only |x| ≥ 2³⁰ (shift 0) gets here with a value beyond i32: saturate.
            if top + t >= 31 { 1u64 << 31 } else { m << t }
        } else if -t > 54 {
            0
        } else {
            (m + (1u64 << (-t - 1))) >> -t
        };
        FixedCoef::from_parts(signed_saturated(d.negative, magnitude), shift)
    }

    /// The parameter `mantissa · 2^−shift` (`shift ≤ 62`; `|mantissa| < 2³⁰` where the
    /// reduced shift is 32 or more), reduced, with its [`Kind`].
    const fn from_parts(mut mantissa: i32, mut shift: u32) -> Self {
        while mantissa != 0 && mantissa & 1 == 0 && shift > 0 {
            mantissa >>= 1;
            shift -= 1;
        }
        if shift == 32 {
            // Odd and below 2³⁰ in magnitude (`new` keeps |x| · 2^shift ≤ 2³⁰), so twice the
            // mantissa fits, with the same value: `Kind::High` then has one formula.
            mantissa *= 2;
            shift = 33;
        }
        let kind = if shift >= 32 {
            Kind::High
        } else if shift == 0 {
            Kind::Integer
        } else if mantissa == 1 {
            Kind::PowerOfTwo
        } else if mantissa.unsigned_abs() < 1 << shift {
            Kind::Fraction
        } else {
            Kind::Split
        };
        let (round, down) = match kind {
            Kind::High => (shift - 33, shift - 32),
            Kind::Integer => (0, 0),
            _ => (shift - 1, shift),
        };
        FixedCoef {
            mantissa,
            shift: shift as u8,
            kind,
            round: Shift::of(round),
            half: 1 << (round % 32),
            down: Shift::of(down),
        }
    }

    /// `x · self`, rounded to nearest and saturated: `round(x · mantissa / 2^shift)`, ties
    /// toward +∞. Two implementations with the same result bit for bit (tested at every
    /// shift): on 32-bit words for 32-bit targets, on one 64-bit word elsewhere (where that
    /// is the faster one).
    #[inline(always)]
    pub fn scale(self, x: Fixed) -> Fixed {
        #[cfg(target_pointer_width = "32")]
        {
            self.scale_halves(x)
        }
        #[cfg(not(target_pointer_width = "32"))]
        {
            self.scale_wide(x)
        }
    }

    /// [`scale`](Self::scale) on one 64-bit word.
    #[inline]
    pub fn scale_wide(self, x: Fixed) -> Fixed {
        let wide = (x.to_bits() as i64) * (self.mantissa as i64);
        let rounded = if self.shift == 0 {
            wide
        } else {
            (wide + (1i64 << (self.shift - 1))) >> self.shift
        };
        Fixed::from_bits(saturate_bits(rounded))
    }

    /// [`scale_wide`](Self::scale_wide) the way `kind` says: the same product, saturated
    /// only where it can leave the range, and not multiplied for a power of two. Every shift
    /// and sum wraps, so a kind that is not the parameter's gives a wrong product, never a
    /// panic.
    #[cfg_attr(target_pointer_width = "32", allow(dead_code))]
    #[inline(always)]
    fn wide_by(self, kind: Kind, x: Fixed) -> Fixed {
        let s = self.shift as u32;
        let round = |wide: i64| {
            let half = 1i64.wrapping_shl(s.wrapping_sub(1));
            wide.wrapping_add(half).wrapping_shr(s)
        };
        let wide = (x.to_bits() as i64) * (self.mantissa as i64);
        match kind {
            // The bounds of `halves_by`: |wide| < 2⁶¹ and s ≥ 33 (High), |mantissa| < 2^s
            // (Fraction) keep the rounded quotient inside an i32.
            Kind::High | Kind::Fraction => Fixed::from_bits(round(wide) as i32),
            // mantissa = 1: (x + 2^(s−1)) >> s, |x| < 2³¹ and s ≥ 1.
            Kind::PowerOfTwo => Fixed::from_bits(round(x.to_bits() as i64) as i32),
            Kind::Integer => Fixed::from_bits(saturate_bits(wide)),
            Kind::Split => Fixed::from_bits(saturate_bits(round(wide))),
        }
    }

    /// [`scale`](Self::scale) on 32-bit words: what a 32-bit core (Cortex-M) runs, where a
    /// variable 64-bit shift is a branchy sequence of a dozen instructions.
    #[inline(always)]
    pub fn scale_halves(self, x: Fixed) -> Fixed {
        self.halves_by(self.kind, x)
    }

    /// [`scale`](Self::scale) for a parameter whose [`way`](Self::way) is `WAY`, the way
    /// chosen when the code is compiled: no choice on the parameter's kind at run time. The
    /// same bits as `scale` when `WAY` is the parameter's way or [`way::ANY`] (which chooses
    /// at run time); with another way the product is wrong, but still no panic (every shift
    /// wraps).
    #[inline(always)]
    pub fn scale_by_way<const WAY: u8>(self, x: Fixed) -> Fixed {
        #[cfg(target_pointer_width = "32")]
        {
            self.halves_by(Kind::of_way(WAY).unwrap_or(self.kind), x)
        }
        #[cfg(not(target_pointer_width = "32"))]
        {
            match Kind::of_way(WAY) {
                Some(kind) => self.wide_by(kind, x),
                None => self.scale_wide(x),
            }
        }
    }

    /// Which way to multiply ([`way`]) [`scale_halves`](Self::scale_halves) takes for this
    /// parameter.
    pub const fn way(self) -> u8 {
        self.kind.way()
    }

    /// [`scale_halves`](Self::scale_halves) the way `kind` says. Every shift wraps, so a
    /// kind that is not the parameter's gives a wrong product, never a panic; with the
    /// parameter's own kind every shift is in range.
    #[inline(always)]
    fn halves_by(self, kind: Kind, x: Fixed) -> Fixed {
        let (round, down) = (self.round.get(), self.down.get());
        match kind {
            Kind::High => {
                // |wide| < 2³¹ · 2³¹ = 2⁶², so the rounded quotient is below 2²⁹ in magnitude
                // and never saturates, and (wide + 2^(s−1)) >> s = ((wide + 2^(s−1)) >> 32)
                // >> (s − 32) (floor division composes). With s ≥ 33 the rounding term is a
                // multiple of 2³², so it is added to the high word alone.
                let wide = (x.to_bits() as i64) * (self.mantissa as i64);
                let hi = ((wide >> 32) as i32).wrapping_add(self.half as i32);
                Fixed::from_bits(hi.wrapping_shr(down))
            }
            Kind::PowerOfTwo => {
                // x = q · 2^s + r with 0 ≤ r < 2^s: floor((x + 2^(s−1)) / 2^s) = q + [r ≥
                // 2^(s−1)], and that comparison is bit s − 1 of x. |q| < 2³⁰: no overflow.
                let bits = x.to_bits();
                let up = bits.wrapping_shr(round) & 1;
                Fixed::from_bits(bits.wrapping_shr(down).wrapping_add(up))
            }
            Kind::Integer => {
                let wide = (x.to_bits() as i64) * (self.mantissa as i64);
                Fixed::from_bits(fit_halves(wide as i32, (wide >> 32) as i32))
            }
            Kind::Fraction => {
                // |x · mantissa / 2^s| < |x| ≤ 2³¹ and |mantissa / 2^s| ≤ 1 − 2⁻³¹: the
                // rounded quotient is an i32, its low word.
                Fixed::from_bits(self.split_halves(x, down).0)
            }
            Kind::Split => {
                let (lo, hi) = self.split_halves(x, down);
                Fixed::from_bits(fit_halves(lo, hi))
            }
        }
    }

    /// `round(x · mantissa / 2^s)` for shifts 1..=31 as (low word, high word), on the two
    /// 32-bit halves of the product (no variable 64-bit shift): the rounding term 2^(s−1)
    /// enters the low word with its carry, then the halves shift right. |wide| ≤ 2⁶¹ keeps
    /// the high word's increment from overflowing. `down` is `s` and the rounding term
    /// `half` (the coefficient's own fields); the high word moves up by
    /// `32 − s = 1 + (31 ^ s)`, which keeps every amount in 0..=31.
    #[inline(always)]
    fn split_halves(self, x: Fixed, down: u32) -> (i32, i32) {
        let wide = (x.to_bits() as i64) * (self.mantissa as i64);
        let (lo, carry) = (wide as u32).overflowing_add(self.half);
        let hi = ((wide >> 32) as i32).wrapping_add(i32::from(carry));
        let q_lo = lo.wrapping_shr(down) | ((hi as u32) << 1).wrapping_shl(down ^ 31);
        (q_lo as i32, hi.wrapping_shr(down))
    }
}

/// The 64-bit number with halves `hi:lo`, saturated to an `i32`: it fits iff its high word
/// extends the low word's sign.
#[inline(always)]
fn fit_halves(lo: i32, hi: i32) -> i32 {
    if hi == lo >> 31 { lo } else { saturated(hi) }
}

/// The end of the `i32` range on the side of a 64-bit number's high word `hi`: out of line
/// and cold, so the products that fit (all but a few) take one comparison and a branch.
#[cold]
#[inline(never)]
fn saturated(hi: i32) -> i32 {
    if hi < 0 { i32::MIN } else { i32::MAX }
}

/// `±magnitude` as an `i32`, saturated.
const fn signed_saturated(negative: bool, magnitude: u64) -> i32 {
    if negative {
        if magnitude >= 1u64 << 31 {
            i32::MIN
        } else {
            -(magnitude as i32)
        }
    } else if magnitude > i32::MAX as u64 {
        i32::MAX
    } else {
        magnitude as i32
    }
}

/// An `f64` taken apart: `None` for NaN and ±0.
struct Decoded {
    negative: bool,
    /// `Some((m, e))`: the magnitude is `m · 2^e` exactly (`m < 2⁵³`); `None`: infinite.
    finite: Option<(u64, i32)>,
}

impl Decoded {
    const fn of(x: f64) -> Option<Decoded> {
        let bits = x.to_bits();
        let negative = bits >> 63 != 0;
        let biased = ((bits >> 52) & 0x7FF) as i32;
        let fraction = bits & ((1u64 << 52) - 1);
        let finite = match biased {
            0x7FF if fraction != 0 => return None, // NaN
            0x7FF => None,
            0 if fraction == 0 => return None, // ±0
            0 => Some((fraction, -1074)),      // subnormal
            _ => Some((fraction | (1u64 << 52), biased - 1075)),
        };
        Some(Decoded { negative, finite })
    }
}

/// The product arithmetic: saturating, round-to-nearest 16.16 fixed point.
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Default, Hash)]
#[repr(transparent)]
pub struct Fixed(pub I16F16);

impl Fixed {
    /// The largest value, 32767.99998.
    pub const MAX: Fixed = Fixed(I16F16::MAX);
    /// The smallest value, −32768.
    pub const MIN: Fixed = Fixed(I16F16::MIN);

    /// The value whose raw representation is `bits` (value = `bits` · 2⁻¹⁶).
    #[inline]
    pub const fn from_bits(bits: i32) -> Self {
        Fixed(I16F16::from_bits(bits))
    }

    /// The raw representation.
    #[inline]
    pub const fn to_bits(self) -> i32 {
        self.0.to_bits()
    }

    /// `x` rounded to nearest, ties to even, saturated at the range ends; NaN → zero (what
    /// `fixed`'s `saturating_from_num` gives). Integer operations on the bits of `x` only.
    pub const fn from_f64_exact(x: f64) -> Fixed {
        let Some(d) = Decoded::of(x) else {
            return Fixed::ZERO;
        };
        // The value in units of 2⁻¹⁶, as a magnitude saturated at 2³¹.
        let magnitude: u64 = match d.finite {
            None => 1u64 << 31,
            Some((m, e)) => {
                let t = e + FRAC_BITS as i32;
                if t >= 0 {
                    // m · 2^t ≥ 2³¹ saturates (and m << t must not overflow).
                    if (63 - m.leading_zeros()) as i32 + t >= 31 {
                        1u64 << 31
                    } else {
                        m << t
                    }
                } else if -t > 54 {
                    0
                } else {
                    let s = -t as u32;
                    let q = m >> s;
                    let rest = m & ((1u64 << s) - 1);
                    let half = 1u64 << (s - 1);
                    if rest > half || (rest == half && q & 1 == 1) {
                        q + 1
                    } else {
                        q
                    }
                }
            }
        };
        let bits = signed_saturated(d.negative, magnitude);
        Fixed::from_bits(bits)
    }
}

impl fmt::Debug for Fixed {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(&self.0, f)
    }
}

impl fmt::Display for Fixed {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(&self.0, f)
    }
}

/// Saturates a 64-bit intermediate to the 32-bit raw range.
#[inline]
fn saturate_bits(wide: i64) -> i32 {
    if wide > i32::MAX as i64 {
        i32::MAX
    } else if wide < i32::MIN as i64 {
        i32::MIN
    } else {
        wide as i32
    }
}

impl Add for Fixed {
    type Output = Fixed;
    #[inline]
    fn add(self, rhs: Fixed) -> Fixed {
        Fixed(self.0.saturating_add(rhs.0))
    }
}

impl Sub for Fixed {
    type Output = Fixed;
    #[inline]
    fn sub(self, rhs: Fixed) -> Fixed {
        Fixed(self.0.saturating_sub(rhs.0))
    }
}

impl Mul for Fixed {
    type Output = Fixed;
    /// Exact 64-bit product, rounded to nearest (ties toward +∞), saturated.
    #[inline]
    fn mul(self, rhs: Fixed) -> Fixed {
        let wide = (self.to_bits() as i64) * (rhs.to_bits() as i64);
        let rounded = (wide + (1 << (FRAC_BITS - 1))) >> FRAC_BITS;
        Fixed::from_bits(saturate_bits(rounded))
    }
}

impl Neg for Fixed {
    type Output = Fixed;
    #[inline]
    fn neg(self) -> Fixed {
        Fixed(self.0.saturating_neg())
    }
}

impl AddAssign for Fixed {
    #[inline]
    fn add_assign(&mut self, rhs: Fixed) {
        *self = *self + rhs;
    }
}

impl SubAssign for Fixed {
    #[inline]
    fn sub_assign(&mut self, rhs: Fixed) {
        *self = *self - rhs;
    }
}

impl Scalar for Fixed {
    const ZERO: Self = Fixed(I16F16::ZERO);
    const ONE: Self = Fixed(I16F16::ONE);
    const NAME: &'static str = "fixed";
    /// Measured: 50–94 % of the neuron steps are skipped in the seven scenarios.
    const NEURONS_REST: bool = true;

    #[inline]
    fn from_f64(x: f64) -> Self {
        Fixed::from_f64_exact(x)
    }

    #[inline]
    fn to_f64(self) -> f64 {
        self.0.to_num::<f64>()
    }

    #[inline]
    fn from_q16(q: i32) -> Self {
        Fixed::from_bits(q)
    }

    #[inline]
    fn to_bits_u64(self) -> u64 {
        self.to_bits() as u32 as u64
    }

    #[inline]
    fn to_q16(self) -> i32 {
        self.to_bits()
    }

    fn from_polar(len: Self, a: BinAngle) -> (Self, Self) {
        let (s, c) = trig::sin_cos_q30(a);
        // Q16 × Q30 → Q16, rounded to nearest: |product| ≤ 2⁶¹, no overflow.
        let mul = |v: i32| {
            let wide = len.to_bits() as i64 * v as i64;
            Fixed::from_bits(saturate_bits((wide + (1 << 29)) >> 30))
        };
        (mul(c), mul(s))
    }

    fn polar(x: Self, y: Self) -> (BinAngle, Self) {
        // Q16 → Q24 for guard bits (|bits| < 2³¹, so |x| < 2³⁹, inside trig's 2⁴⁰).
        let (angle, mag) = trig::atan2_hypot((x.to_bits() as i64) << 8, (y.to_bits() as i64) << 8);
        let q16 = (mag + 128) >> 8;
        (angle, Fixed::from_bits(q16.min(i32::MAX as u64) as i32))
    }

    type CoefRepr = FixedCoef;
    const HAS_WAYS: bool = true;

    #[inline]
    fn coef_repr(x: f64) -> FixedCoef {
        FixedCoef::new(x)
    }

    #[inline(always)]
    fn mul_coef(self, c: FixedCoef) -> Fixed {
        c.scale(self)
    }

    #[inline]
    fn coef_way(c: FixedCoef) -> u8 {
        c.way()
    }

    #[inline(always)]
    fn mul_coef_by_way<const WAY: u8>(self, c: FixedCoef) -> Fixed {
        c.scale_by_way::<WAY>(self)
    }

    #[inline(always)]
    fn add_in_range(self, o: Self) -> Self {
        Fixed::from_bits(self.to_bits().wrapping_add(o.to_bits()))
    }

    #[inline(always)]
    fn sub_in_range(self, o: Self) -> Self {
        Fixed::from_bits(self.to_bits().wrapping_sub(o.to_bits()))
    }

    #[inline(always)]
    fn mul_in_range(self, o: Self) -> Self {
        // `*` without its saturation: the rounded quotient's low word.
        let wide = (self.to_bits() as i64) * (o.to_bits() as i64);
        Fixed::from_bits((wide.wrapping_add(1 << (FRAC_BITS - 1)) >> FRAC_BITS) as i32)
    }

    #[inline(always)]
    fn mul_coef_in_range_by_way<const WAY: u8>(self, c: FixedCoef) -> Fixed {
        if WAY == way::INTEGER {
            // The integer way without its saturation: the product's low word.
            Fixed::from_bits(self.to_bits().wrapping_mul(c.mantissa))
        } else if WAY == way::POWER_OF_TWO {
            // floor((x + 2^(s−1)) / 2^s) = (floor(x / 2^(s−1)) + 1) >> 1 (the remainder of
            // the first division is below 2^(s−1), so it cannot carry into the second): one
            // instruction fewer than `halves_by`'s, and the + 1 wraps only at x = i32::MAX
            // with s = 1, a product out of any range a caller shows.
            let y = self.to_bits().wrapping_shr(c.round.get());
            Fixed::from_bits(y.wrapping_add(1) >> 1)
        } else if WAY == way::SPLIT {
            // The split way without its saturation: the rounded quotient's low word.
            Fixed::from_bits(c.split_halves(self, c.down.get()).0)
        } else {
            c.scale_by_way::<WAY>(self)
        }
    }

    #[inline(always)]
    fn within(self, bound: Self) -> bool {
        // −bound ≤ x < bound iff x + bound lies in 0..2·bound, as unsigned words (the
        // bound's bits are at most 2³⁰, so 2·bound does not wrap).
        let b = bound.to_bits() as u32;
        (self.to_bits() as u32).wrapping_add(b) < b.wrapping_mul(2)
    }

    #[inline(always)]
    fn all_within<'a>(xs: impl IntoIterator<Item = &'a Self>, bound: Self) -> bool {
        let (b, width) = (
            (bound.to_bits() as u32),
            (bound.to_bits() as u32).wrapping_mul(2),
        );
        if !width.is_power_of_two() {
            return xs.into_iter().all(|x| x.within(bound));
        }
        // Each x + bound below a power of two, 2 · bound, iff their bitwise OR is: one test
        // for all of them, no branch per value.
        let any = xs
            .into_iter()
            .fold(0, |any, x| any | (x.to_bits() as u32).wrapping_add(b));
        any < width
    }

    #[inline]
    fn coef_value(c: FixedCoef) -> Fixed {
        c.scale(Fixed::ONE)
    }
}

impl Scalar for f64 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    /// Measured: no neuron step at rest in the seven scenarios (10 seeds each, 14.3 million
    /// steps); a neuron comes to rest only under a steady input held for thousands of steps.
    const NEURONS_REST: bool = false;
    const NAME: &'static str = "f64";

    #[inline]
    fn from_f64(x: f64) -> Self {
        if x.is_nan() { 0.0 } else { x }
    }

    #[inline]
    fn to_f64(self) -> f64 {
        self
    }

    #[inline]
    fn from_q16(q: i32) -> Self {
        q as f64 / (1u32 << FRAC_BITS) as f64
    }

    #[inline]
    fn to_bits_u64(self) -> u64 {
        self.to_bits()
    }

    fn to_q16(self) -> i32 {
        // `as` saturates and maps NaN to 0.
        libm::round(self * (1u32 << FRAC_BITS) as f64) as i32
    }

    fn from_polar(len: Self, a: BinAngle) -> (Self, Self) {
        let rad = bin_to_rad(a);
        (len * libm::cos(rad), len * libm::sin(rad))
    }

    fn polar(x: Self, y: Self) -> (BinAngle, Self) {
        if x == 0.0 && y == 0.0 {
            return (0, 0.0);
        }
        (rad_to_bin(libm::atan2(y, x)), libm::hypot(x, y))
    }

    type CoefRepr = f64;

    #[inline]
    fn coef_repr(x: f64) -> f64 {
        <f64 as Scalar>::from_f64(x)
    }

    #[inline]
    fn mul_coef(self, c: f64) -> f64 {
        self * c
    }

    #[inline]
    fn coef_value(c: f64) -> f64 {
        c
    }
}

/// Single precision: not a product arithmetic, but a yardstick. Where `f32` and `f64` part
/// ways, the dynamics themselves are sensitive, and no arithmetic can be asked to do better.
impl Scalar for f32 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    const NAME: &'static str = "f32";
    /// Coarser than f64: a neuron under a steady sub-threshold input rests within 20,000
    /// steps (`neuron.rs` tests).
    const NEURONS_REST: bool = true;

    #[inline]
    fn from_f64(x: f64) -> Self {
        if x.is_nan() { 0.0 } else { x as f32 }
    }

    #[inline]
    fn to_f64(self) -> f64 {
        self as f64
    }

    #[inline]
    fn from_q16(q: i32) -> Self {
        // Exact for |q| < 2²⁴, which covers every noise sample (|q| ≤ 131070).
        q as f32 / (1u32 << FRAC_BITS) as f32
    }

    #[inline]
    fn to_bits_u64(self) -> u64 {
        self.to_bits() as u64
    }

    fn to_q16(self) -> i32 {
        (self as f64).to_q16()
    }

    fn from_polar(len: Self, a: BinAngle) -> (Self, Self) {
        let (x, y) = <f64 as Scalar>::from_polar(len as f64, a);
        (x as f32, y as f32)
    }

    fn polar(x: Self, y: Self) -> (BinAngle, Self) {
        let (a, r) = <f64 as Scalar>::polar(x as f64, y as f64);
        (a, r as f32)
    }

    type CoefRepr = f32;

    #[inline]
    fn coef_repr(x: f64) -> f32 {
        <f32 as Scalar>::from_f64(x)
    }

    #[inline]
    fn mul_coef(self, c: f32) -> f32 {
        self * c
    }

    #[inline]
    fn coef_value(c: f32) -> f32 {
        c
    }
}

#[cfg(test)]
mod tests {

    /// The general formula of `FixedCoef::scale`, at every shift.
    fn scale_reference(mantissa: i32, shift: u32, x: Fixed) -> Fixed {
        let wide = (x.to_bits() as i64) * (mantissa as i64);
        let rounded = if shift == 0 {
            wide
        } else {
            (wide + (1i64 << (shift - 1))) >> shift
        };
        Fixed::from_bits(saturate_bits(rounded))
    }

    #[test]
    fn both_ways_of_scale_are_the_general_formula_bit_for_bit() {
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let mantissa_max = (1i32 << 30) - 1;
        let edges_x = [i32::MIN, i32::MIN + 1, -1, 0, 1, i32::MAX - 1, i32::MAX];
        // With trailing zero bits too: the reduced form and its kinds.
        let edges_m = [
            -mantissa_max,
            -1,
            0,
            1,
            2,
            mantissa_max,
            1 << 29,
            -(1 << 29),
            3 << 20,
            -(5 << 11),
        ];
        for shift in 0..=MAX_COEF_SHIFT {
            // Where the parameter's magnitude crosses 1 (Fraction against Split).
            let one = 1i32
                .checked_shl(shift)
                .filter(|&o| o > 0 && o <= mantissa_max);
            let near_one = one.map(|o| [o - 1, 1 - o, o, -o, o + 1, -o - 1]);
            for &m in edges_m.iter().chain(near_one.iter().flatten()) {
                for &x in &edges_x {
                    let c = FixedCoef::from_parts(m, shift);
                    let x = Fixed::from_bits(x);
                    let r = scale_reference(m, shift, x);
                    assert_eq!(c.scale_halves(x), r, "{m} >> {shift}, {x:?}");
                    assert_eq!(c.scale_wide(x), r, "{m} >> {shift}, {x:?}");
                    assert_eq!(c.wide_by(c.kind, x), r, "{m} >> {shift}, {x:?}");
                }
            }
            for k in 0..20_000 {
                // Every other mantissa with a random number of trailing zeros.
                let zeros = if k % 2 == 0 { 0 } else { next() % 30 };
                let m = ((next() as i32) % mantissa_max) & !((1i32 << zeros) - 1);
                let x = Fixed::from_bits(next() as i32);
                let c = FixedCoef::from_parts(m, shift);
                let r = scale_reference(m, shift, x);
                assert_eq!(c.scale_halves(x), r, "{m} >> {shift}, {x:?}");
                assert_eq!(c.scale_wide(x), r, "{m} >> {shift}, {x:?}");
                assert_eq!(c.wide_by(c.kind, x), r, "{m} >> {shift}, {x:?}");
            }
        }
    }
    use super::*;

    #[test]
    fn a_way_chosen_when_compiled_is_the_parameters_own_and_any_way_is_safe() {
        let kinds = [
            Kind::High,
            Kind::Integer,
            Kind::PowerOfTwo,
            Kind::Fraction,
            Kind::Split,
        ];
        for kind in kinds {
            assert_eq!(Kind::of_way(kind.way()), Some(kind));
        }
        assert_eq!(Kind::of_way(way::ANY), None);
        // Every way on every parameter: the parameter's own gives the product; the others
        // give something else, without a panic (this test runs with overflow checks).
        let xs = [i32::MIN, -(1 << 20) - 7, -1, 0, 1, 99_999, i32::MAX].map(Fixed::from_bits);
        for shift in 0..=MAX_COEF_SHIFT {
            for m in [-(1i32 << 29) + 3, -3, -1, 1, 3, (1 << 29) - 1] {
                let c = FixedCoef::from_parts(m, shift);
                for x in xs {
                    for kind in kinds {
                        let products = [c.halves_by(kind, x), c.wide_by(kind, x)];
                        if kind == c.kind {
                            assert_eq!(products, [scale_reference(m, shift, x); 2]);
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn parameters_take_the_cheapest_exact_way() {
        let kind = |x: f64| FixedCoef::new(x).kind;
        assert_eq!(kind(0.5), Kind::PowerOfTwo);
        assert_eq!(kind(0.25), Kind::PowerOfTwo);
        assert_eq!(kind(5.0), Kind::Integer);
        assert_eq!(kind(-3.0), Kind::Integer);
        assert_eq!(kind(1.0), Kind::Integer);
        assert_eq!(kind(0.02), Kind::High);
        assert_eq!(kind(0.975), Kind::Fraction);
        assert_eq!(kind(-0.5), Kind::Fraction);
        assert_eq!(kind(-0.75), Kind::Fraction);
        assert_eq!(kind(core::f64::consts::E), Kind::Split);
        assert_eq!(kind(-1.5), Kind::Split);
        // A reduced shift of 32 is kept as twice the mantissa at 33, for one High formula.
        let c = FixedCoef::new(0.075);
        assert!(c.kind == Kind::High && c.shift >= 33, "{c:?}");
        assert_eq!(FixedCoef::from_parts(3, 32), FixedCoef::from_parts(6, 33));
        assert_eq!(FixedCoef::from_parts(3, 32).shift, 33);
        // The reduced form has the value of the 30-bit one.
        assert_eq!(FixedCoef::new(0.5), FixedCoef::from_parts(1 << 29, 30));
        assert_eq!(
            FixedCoef::new(5.0).scale(Fixed::from_f64(1.5)),
            Fixed::from_f64(7.5)
        );
    }

    #[test]
    fn constants_round_to_nearest() {
        // 0.04 · 2¹⁶ = 2621.44 → 2621; 0.975 · 2¹⁶ = 63897.6 → 63898 (truncation gives 63897).
        assert_eq!(Fixed::from_f64(0.04).to_bits(), 2621);
        assert_eq!(Fixed::from_f64(0.975).to_bits(), 63898);
        assert_eq!(Fixed::from_f64(-0.975).to_bits(), -63898);
        assert_eq!(Fixed::from_f64(1e12), Fixed::MAX);
        assert_eq!(Fixed::from_f64(-1e12), Fixed::MIN);
        assert_eq!(Fixed::from_f64(f64::NAN), Fixed::ZERO);
        assert_eq!(Fixed::from_f64(f64::INFINITY), Fixed::MAX);
    }

    /// The conversions as they were written with floating-point operations: the integer
    /// versions must give the very same bits.
    fn coef_by_float(x: f64) -> FixedCoef {
        if x.is_nan() || x == 0.0 {
            return FixedCoef::from_parts(0, 0);
        }
        let limit = (1u64 << 30) as f64;
        let mut shift = MAX_COEF_SHIFT;
        while shift > 0 && libm::fabs(x) * ((1u64 << shift) as f64) >= limit {
            shift -= 1;
        }
        let scaled = libm::round(x * ((1u64 << shift) as f64));
        FixedCoef::from_parts(scaled as i32, shift)
    }

    fn fixed_by_fixed_crate(x: f64) -> Fixed {
        if x.is_nan() {
            return Fixed::ZERO;
        }
        Fixed(I16F16::saturating_from_num(x))
    }

    #[test]
    fn integer_conversions_match_the_float_ones() {
        let check = |x: f64| {
            assert_eq!(FixedCoef::new(x), coef_by_float(x), "coef of {x:e}");
            assert_eq!(
                Fixed::from_f64(x),
                fixed_by_fixed_crate(x),
                "fixed of {x:e}"
            );
        };
        for x in [
            0.0,
            -0.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE,
            5e-324,
            -5e-324,
            f64::MAX,
            f64::MIN,
            core::f64::consts::E,
            1.732_050_807_568_877_2,
        ] {
            check(x);
        }
        for k in -80..=80 {
            let p = libm::ldexp(1.0, k);
            for d in [-1.0, -0.5, 0.0, 0.5, 1.0] {
                let v = p + d * libm::ldexp(1.0, k - 17);
                for x in [v, -v, p * 1.5, -p * 1.5] {
                    check(x);
                }
            }
            // Ties of both roundings: odd multiples of a half.
            for j in 0..8 {
                let v = libm::ldexp(2.0 * j as f64 + 1.0, k - 1);
                check(v);
                check(-v);
            }
        }
        // A deterministic spread of bit patterns (xorshift), and of values the size of
        // model parameters and states.
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        for _ in 0..200_000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            check(f64::from_bits(state));
            check((state >> 11) as f64 / (1u64 << 53) as f64 * 2e5 - 1e5);
            check((state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0);
        }
    }

    #[test]
    fn within_and_the_sums_in_range_are_the_plain_ones_where_they_apply() {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state as i32
        };
        for bound in [0, 1, 2, 128, 2048, 8192, 16384] {
            let b = Fixed::from_bits(bound << 16);
            let edges = [
                i32::MIN,
                -(bound << 16) - 1,
                -(bound << 16),
                0,
                (bound << 16) - 1,
            ];
            let edges = edges.into_iter().chain([bound << 16, i32::MAX]);
            for x in edges.chain((0..20_000).map(|_| next())) {
                let x = Fixed::from_bits(x);
                assert_eq!(x.within(b), -b <= x && x < b, "{x:?} within {b:?}");
            }
        }
        for bound in [1, 3, 128, 8192, 10_000] {
            let b = Fixed::from_bits(bound << 16);
            for _ in 0..20_000 {
                // Three values, each inside the bound or just outside it, or anywhere.
                let xs: [Fixed; 3] = core::array::from_fn(|_| {
                    let r = next();
                    Fixed::from_bits(match r & 3 {
                        0 => r >> 2,
                        1 => -(bound << 16) + (r >> 14 & 1) - 1,
                        2 => (bound << 16) - (r >> 14 & 1),
                        _ => (r >> 2) % (bound << 16),
                    })
                });
                let each = xs.iter().all(|x| -b <= *x && *x < b);
                assert_eq!(Fixed::all_within(&xs, b), each, "{xs:?} within {b:?}");
            }
        }
        for _ in 0..20_000 {
            // Operands whose sum, difference and product stay in range.
            let (x, y) = (Fixed::from_bits(next() >> 2), Fixed::from_bits(next() >> 2));
            assert_eq!(x.add_in_range(y), x + y);
            assert_eq!(x.sub_in_range(y), x - y);
            let (x, y) = (Fixed::from_bits(next() >> 9), Fixed::from_bits(next() >> 9));
            assert_eq!(x.mul_in_range(y), x * y);
            let k = Coef::<Fixed>::new(f64::from(next() >> 26));
            assert_eq!(k.times_in_range_by_way::<{ way::INTEGER }>(x), k * x);
            // Every power of two the way takes, on any x but i32::MAX.
            let p = Coef::<Fixed>::new(1.0 / f64::from(1u32 << (1 + (next() as u32 % 31))));
            let x = Fixed::from_bits(next().min(i32::MAX - 1));
            assert_eq!(
                p.times_in_range_by_way::<{ way::POWER_OF_TWO }>(x),
                p * x,
                "{p:?}"
            );
            // A split parameter (above 1, not an integer) on a product inside the range.
            let k = Coef::<Fixed>::new(1.0 + f64::from(next() as u32 >> 20) / 3.0);
            let x = Fixed::from_bits(next() >> 14);
            if k.way() == way::SPLIT {
                assert_eq!(k.times_in_range_by_way::<{ way::SPLIT }>(x), k * x, "{k:?}");
            }
        }
    }

    #[test]
    fn add_sub_neg_saturate() {
        let big = Fixed::from_f64(30000.0);
        assert_eq!(big + big, Fixed::MAX);
        assert_eq!(-big - big, Fixed::MIN);
        assert_eq!(-Fixed::MIN, Fixed::MAX);
    }

    #[test]
    fn mul_rounds_to_nearest_and_saturates() {
        // One LSB times 0.75 rounds up to one LSB; times 0.25 rounds to zero.
        let lsb = Fixed::from_bits(1);
        assert_eq!(lsb * Fixed::from_f64(0.75), lsb);
        assert_eq!(lsb * Fixed::from_f64(0.25), Fixed::ZERO);
        // v² just past the overflow point (≈181) saturates instead of wrapping.
        let v = Fixed::from_f64(182.0);
        assert_eq!(v * v, Fixed::MAX);
        assert_eq!(v * -v, Fixed::MIN);
        assert_eq!(Fixed::MIN * Fixed::MIN, Fixed::MAX);
        let x = Fixed::from_f64(-70.0) * Fixed::from_f64(0.04);
        // 0.04 is stored as 2621 · 2⁻¹⁶ = 0.039993: the product is off by 4.7e-4.
        assert!((x.to_f64() + 2.8).abs() < 6e-4);
    }

    #[test]
    fn coefficients_keep_thirty_significant_bits() {
        for c in [
            0.04,
            0.02,
            -0.1,
            0.025,
            0.975,
            core::f64::consts::E,
            5.0,
            140.0,
            1e-6,
        ] {
            let k = FixedCoef::new(c);
            let x = Fixed::from_f64(-70.0);
            let exact = -70.0 * c;
            let got = k.scale(x).to_f64();
            // Only the final rounding to 2⁻¹⁶ remains.
            assert!(
                (got - exact).abs() <= 0.5 / 65536.0 + 1e-12,
                "{c}: {got} vs {exact}"
            );
        }
        assert_eq!(FixedCoef::new(f64::NAN).scale(Fixed::MAX), Fixed::ZERO);
        assert_eq!(FixedCoef::new(f64::INFINITY).scale(Fixed::ONE), Fixed::MAX);
        assert_eq!(FixedCoef::new(-1e300).scale(Fixed::ONE), Fixed::MIN);
        assert_eq!(FixedCoef::new(1e9).scale(Fixed::MIN), Fixed::MIN);
        assert_eq!(
            Coef::<Fixed>::new(0.5) * Fixed::from_f64(3.0),
            Fixed::from_f64(1.5)
        );
        assert_eq!(Coef::<f64>::new(0.04) * -70.0, -70.0 * 0.04);
    }

    #[test]
    fn geometry_agrees_across_arithmetics() {
        for deg in [0u32, 30, 90, 135, 180, 225, 270, 359] {
            let a = (deg as u64 * (1u64 << 32) / 360) as u32;
            let (cf, sf) = <f64 as Scalar>::from_polar(1.0, a);
            let (cx, sx) = Fixed::from_polar(Fixed::ONE, a);
            assert!((sx.to_f64() - sf).abs() < 8e-6 && (cx.to_f64() - cf).abs() < 8e-6);
            let (ax, rx) = Fixed::polar(Fixed::from_f64(3.0 * cf), Fixed::from_f64(3.0 * sf));
            let (af, rf) = <f64 as Scalar>::polar(3.0 * cf, 3.0 * sf);
            assert!((rx.to_f64() - 3.0).abs() < 1e-4 && (rf - 3.0).abs() < 1e-12);
            let da = (ax.wrapping_sub(a) as i32).unsigned_abs();
            let df = (af.wrapping_sub(a) as i32).unsigned_abs();
            assert!(da < 50_000 && df < 4, "{deg}: {da} {df}");
        }
        assert_eq!(<f64 as Scalar>::polar(0.0, 0.0), (0, 0.0));
        assert_eq!(Fixed::polar(Fixed::ZERO, Fixed::ZERO), (0, Fixed::ZERO));
        assert_eq!(f64::NAN.to_q16(), 0);
        assert_eq!(1e12f64.to_q16(), i32::MAX);
        assert_eq!((-1.5f64).to_q16(), -98_304);
    }

    #[test]
    fn q16_is_exact_in_both_arithmetics() {
        for q in [-131_070, -1, 0, 1, 65_536, 98_304] {
            assert_eq!(Fixed::from_q16(q).to_f64(), <f64 as Scalar>::from_q16(q));
        }
    }

    #[test]
    fn clamp_and_extremes() {
        let lo = Fixed::from_f64(-90.0);
        let hi = Fixed::from_f64(30.0);
        assert_eq!(Fixed::MIN.clamp_to(lo, hi), lo);
        assert_eq!(Fixed::MAX.clamp_to(lo, hi), hi);
        assert_eq!(f64::NAN.clamp_to(-1.0, 1.0), -1.0);
        assert_eq!(2.0f64.max_of(3.0), 3.0);
        assert_eq!(2.0f64.min_of(3.0), 2.0);
    }
}

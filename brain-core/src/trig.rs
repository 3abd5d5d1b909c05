//! Deterministic integer trigonometry for fixed point.
//!
//! Every function here computes with integers only (no floats, no run-time tables, no
//! platform intrinsics), so the results are bit-identical on x86-64 and on a Cortex-M.
//! Floats (through `libm`) appear only in the tests, as the reference. No function panics
//! or overflows on any input.
//!
//! | function | method | accuracy (measured in the tests) |
//! |---|---|---|
//! | [`sin_cos_q30`] | octant reduction, Taylor series by Horner in unsigned Q64 | ≤ 0.50002 LSB of Q30 (every angle) |
//! | [`atan2_hypot`] | octant reduction, normalization, 32-step CORDIC vectoring, exact fix-up of the magnitude | angle < 0.82 units; magnitude exactly rounded |
//! | [`isqrt_u64`] | 16-bit digit root, one 32-bit division, exact fix-up | exact |
//!
//! The 64 × 64-bit products are built from 32 × 32 → 64-bit ones (one `UMULL` each on a
//! Cortex-M3): no 128-bit multiplication or division is compiled in (only 128-bit adds and
//! compares, in the magnitude fix-up). Cost on a Cortex-M3 (instructions executed, counted
//! in an emulator, `opt-level = 3`): `sin_cos_q30` ≈ 230 (straight-line code),
//! `atan2_hypot` ≈ 850 (≈ 890 near the i64 limits), `isqrt_u64` ≈ 215.

/// A binary angle: the full turn is 2^32 (wrapping u32 arithmetic), so 0x4000_0000 is 90°.
pub type BinAngle = u32;

/// 45°, one octant, as a [`BinAngle`].
const OCTANT: u32 = 1 << 29;
/// 90° as a [`BinAngle`].
const QUARTER: u32 = 1 << 30;
/// 180° as a [`BinAngle`].
const HALF: u32 = 1 << 31;

/// 2π · 2³², integer part: one [`BinAngle`] unit is 2π / 2³² rad, so r · 2π · 2³² is the
/// angle r in radians as Q64. The fraction is in [`TWO_PI_Q32_FRAC`] (Q32). Computed offline.
const TWO_PI_Q32_INT: u64 = 26986075409;
/// 2π · 2³², fractional part as Q32: round(frac(2π · 2³²) · 2³²).
const TWO_PI_Q32_FRAC: u64 = 189141414;

/// Taylor coefficients of (x − sin x) / x³ in powers of x²: round(2⁶⁴ / (2k + 1)!) for
/// k = 1..=6 (1/3!, 1/5!, …, 1/13!).
const SIN_COEFS: [u64; 6] = [
    3074457345618258603, // 1/3!
    153722867280912930,  // 1/5!
    3660068268593165,    // 1/7!
    50834281508238,      // 1/9!
    462129831893,        // 1/11!
    2962370717,          // 1/13!
];

/// Taylor coefficients of (1 − cos x) / x² in powers of x²: round(2⁶⁴ / (2k)!) for
/// k = 1..=7 (1/2!, 1/4!, …, 1/14!).
const COS_COEFS: [u64; 7] = [
    9223372036854775808, // 1/2!
    768614336404564651,  // 1/4!
    25620477880152155,   // 1/6!
    457508533574146,     // 1/8!
    5083428150824,       // 1/10!
    38510819324,         // 1/12!
    211597908,           // 1/14!
];

/// Number of CORDIC vectoring iterations: the residual angle after them is at most
/// atan(2⁻³¹) ≈ 0.32 [`BinAngle`] units.
const CORDIC_STEPS: usize = 32;

/// CORDIC arctangents: round(atan(2⁻ⁱ) / 2π · 2⁶⁴), i.e. in units of 2⁻⁶⁴ turn (2³² finer
/// than a [`BinAngle`]), for i = 0..32. Computed offline with 300-bit arithmetic.
const ATAN_TABLE: [i64; CORDIC_STEPS] = [
    2305843009213693952,
    1361218612134873190,
    719230530580881038,
    365092647525521947,
    183254791493294829,
    91716730292036216,
    45869556482713130,
    22936177926750895,
    11468263948075831,
    5734153847876408,
    2867079658191483,
    1433540170878135,
    716770128161890,
    358385069421298,
    179192535378193,
    89596267772540,
    44798133896700,
    22399066949654,
    11199533474990,
    5599766737515,
    2799883368760,
    1399941684380,
    699970842190,
    349985421095,
    174992710548,
    87496355274,
    43748177637,
    21874088818,
    10937044409,
    5468522205,
    2734261102,
    1367130551,
];

/// The inverse CORDIC gain for [`CORDIC_STEPS`] steps as Q64:
/// round(2⁶⁴ / ∏ᵢ₌₀³¹ √(1 + 2⁻²ⁱ)) (the gain is 1.646760258121065648…). Computed offline.
const INV_GAIN_Q64: u64 = 11201839480117811816;

/// ⌊a · b / 2⁶⁴⌋, exactly, from four 32 × 32 → 64-bit products.
#[inline]
const fn mulhi(a: u64, b: u64) -> u64 {
    const LO: u64 = 0xFFFF_FFFF;
    let (a1, a0) = (a >> 32, a & LO);
    let (b1, b0) = (b >> 32, b & LO);
    let p00 = a0 * b0;
    let p01 = a0 * b1;
    let p10 = a1 * b0;
    let p11 = a1 * b1;
    // At most 3 · (2³² − 1): no overflow.
    let mid = (p00 >> 32) + (p01 & LO) + (p10 & LO);
    // Every partial sum is at most the (representable) final high word.
    p11 + (p01 >> 32) + (p10 >> 32) + (mid >> 32)
}

/// a · b as a u128, exactly (without a u128 multiplication).
#[inline]
const fn mul_wide(a: u64, b: u64) -> u128 {
    ((mulhi(a, b) as u128) << 64) | a.wrapping_mul(b) as u128
}

/// c₀ − w(c₁ − w(c₂ − …)) in unsigned Q64 (truncating products).
///
/// Every partial value stays in (0, cₖ] because cₖ₊₁ / cₖ ≤ 1/12 and w < 1: no underflow.
#[inline]
fn horner_alternating<const N: usize>(w: u64, coefs: &[u64; N]) -> u64 {
    let mut acc = coefs[N - 1];
    for &c in coefs[..N - 1].iter().rev() {
        acc = c - mulhi(w, acc);
    }
    acc
}

/// sin and cos (Q30, rounded) of the angle `r` ∈ [0, 2²⁹] (0..=45°), both in [0, 2³⁰].
fn sin_cos_octant(r: u32) -> (i32, i32) {
    let r = u64::from(r);
    // x = r · 2π / 2³² rad as Q64; x ≤ π/4 · 2⁶⁴ < 2⁶⁴. Error ≤ 1 unit of 2⁻⁶⁴.
    let x = r * TWO_PI_Q32_INT + ((r * TWO_PI_Q32_FRAC + (1 << 31)) >> 32);
    let w = mulhi(x, x); // x², < 0.62 · 2⁶⁴
    // sin x = x − x · w · (1/3! − w (1/5! − …)), every term non-negative.
    let sin = x - mulhi(x, mulhi(w, horner_alternating(w, &SIN_COEFS)));
    // 1 − cos x = w · (1/2! − w (1/4! − …)).
    let one_minus_cos = mulhi(w, horner_alternating(w, &COS_COEFS));
    // Q64 → Q30, rounded to nearest (sin ≤ 0.71 · 2⁶⁴ and 1 − cos ≤ 0.3 · 2⁶⁴: no overflow).
    let s = ((sin + (1 << 33)) >> 34) as i32;
    let c = (1 << 30) - ((one_minus_cos + (1 << 33)) >> 34) as i32;
    (s, c)
}

/// sin and cos of a binary angle, as Q30 (1.0 = 1 << 30), rounded to nearest; |error| <= 2 LSB of Q30 (about 2e-9).
///
/// Valid for every `angle`; never panics. In fact the error before the final rounding is
/// below 2.2e-5 LSB (the first omitted Taylor term, x¹⁵/15! at 45°; the 64-bit arithmetic adds
/// ~1e-8), so the result is the correctly rounded value except within 2.2e-5 LSB of a tie:
/// |error| ≤ 0.50002 LSB, checked exhaustively over every angle by an ignored test. Both
/// outputs are in [−2³⁰, 2³⁰]; the axes are exact: `sin_cos_q30(0) == (0, 1 << 30)`,
/// `sin_cos_q30(0x4000_0000) == (1 << 30, 0)`, and so on.
///
/// The angle is reduced to the first octant, so the symmetries hold bit for bit:
/// sin(−a) = −sin a, cos(−a) = cos a, sin(a + 90°) = cos a, cos(a + 90°) = −sin a,
/// sin(180° − a) = sin a.
///
/// Cost: 15 64 × 64 → high-64 products (4 `UMULL`/`UMLAL` each), straight-line code: about
/// 230 instructions on a Cortex-M3.
pub fn sin_cos_q30(angle: BinAngle) -> (i32, i32) {
    let octant = angle >> 29;
    let t = angle & (OCTANT - 1);
    // Odd octants run backwards from the next multiple of 45°: r ∈ [0, 45°].
    let r = if (octant & 1) == 1 { OCTANT - t } else { t };
    let (s, c) = sin_cos_octant(r);
    match octant {
        0 => (s, c),   // a = r
        1 => (c, s),   // a = 90° − r
        2 => (c, -s),  // a = 90° + r
        3 => (s, -c),  // a = 180° − r
        4 => (-s, -c), // a = 180° + r
        5 => (-c, -s), // a = 270° − r
        6 => (-c, s),  // a = 270° + r
        _ => (-s, c),  // a = 360° − r
    }
}

/// CORDIC vectoring of (x, y) with x ∈ [2⁶¹, 2⁶²) and 0 ≤ y ≤ x: rotates the vector onto
/// the positive x axis. Returns (its angle in units of 2⁻⁶⁴ turn, gain · its length).
///
/// Bounds (no overflow): x only grows, to at most 1.647 · √2 · 2⁶² < 2⁶³·²³; |y| < 2⁶²;
/// |z| < Σ atan(2⁻ⁱ) / 2π · 2⁶⁴ < 2⁶²·². The residual angle is at most atan(2⁻³¹).
fn cordic_vectoring(x: u64, y: u64) -> (i64, u64) {
    let mut x = x;
    let mut y = y as i64; // y ≤ x < 2⁶²
    let mut z: i64 = 0;
    // A loop, not unrolled: unrolled, every shift is by a constant (3 instructions for a
    // 64-bit shift on a Cortex-M3 instead of about 8 for a variable one), but the firmware
    // image was 2.1 KiB larger (33,088 against 30,940 bytes), over its 32 KiB budget
    // (docs/decisions/0006); the function is called two or three times per robot step.
    for (i, &atan) in ATAN_TABLE.iter().enumerate().take(CORDIC_STEPS - 1) {
        // Both updates use the old (x, y); x >> i < 2⁶² for every i.
        let dy = (x >> i) as i64;
        if y >= 0 {
            x += (y >> i) as u64;
            y -= dy;
            z += atan;
        } else {
            // y >> i < 0, so this is x + |y >> i| (the cast wraps, the sum does not).
            x = x.wrapping_sub((y >> i) as u64);
            y += dy;
            z -= atan;
        }
    }
    // The last step: the final y is not needed.
    let last = CORDIC_STEPS - 1;
    if y >= 0 {
        x += (y >> last) as u64;
        z += ATAN_TABLE[last];
    } else {
        x = x.wrapping_sub((y >> last) as u64);
        z -= ATAN_TABLE[last];
    }
    (z, x)
}

/// The angle of (x, y), an estimate of its magnitude, and the exact x² + y².
///
/// The CORDIC works on the vector normalized to max(|x|, |y|) ∈ [2⁶¹, 2⁶²), where its
/// magnitude is good to about ±10 units (measured ≤ 9.3; the truncation bound is ~21).
/// Scaled back to b-bit inputs that is ±10 · 2^(b − 62) units: below 10⁻⁵ for |x|, |y| < 2⁴⁰,
/// and up to a few dozen units for b = 63, 64 (where 1 or 2 input bits are also dropped).
/// [`round_sqrt_from`] then makes it exact.
fn polar_estimate(x: i64, y: i64) -> (BinAngle, u64, u128) {
    let (ax, ay) = (x.unsigned_abs(), y.unsigned_abs());
    // First octant: 0 ≤ q ≤ p.
    let swapped = ay > ax;
    let (p, q) = if swapped { (ay, ax) } else { (ax, ay) };
    if p == 0 {
        return (0, 0, 0);
    }
    // Normalize: p → [2⁶¹, 2⁶²). Exact (a left shift) unless |x| or |y| ≥ 2⁶², where the
    // right shift drops at most 2 low bits (a relative change < 2⁻⁶⁰).
    let bits = 64 - p.leading_zeros(); // 1..=64
    let (pn, qn) = if bits <= 62 {
        let s = 62 - bits;
        (p << s, q << s)
    } else {
        let s = bits - 62;
        (p >> s, q >> s)
    };
    let (z, gx) = cordic_vectoring(pn, qn);

    // Angle in the first octant, rounded to a BinAngle: z ∈ [−0.33, 2²⁹ + 0.33] · 2³²,
    // so phi ∈ [0, 2²⁹].
    let phi = ((z + (1 << 31)) >> 32) as u32;
    // Unfold the octant. Rounding first keeps the symmetries exact.
    let mut angle = if swapped {
        QUARTER.wrapping_sub(phi)
    } else {
        phi
    };
    if x < 0 {
        angle = HALF.wrapping_sub(angle);
    }
    if y < 0 {
        angle = angle.wrapping_neg();
    }

    // Magnitude: remove the gain, then undo the normalization (rounded). mag_n < 2⁶²·⁵¹.
    let mag_n = mulhi(gx, INV_GAIN_Q64);
    let estimate = if bits <= 62 {
        let s = 62 - bits;
        if s == 0 {
            mag_n
        } else {
            (mag_n + (1 << (s - 1))) >> s
        }
    } else {
        // bits − 62 ∈ {1, 2}; the result ≈ √(x² + y²) ≤ √2 · 2⁶³ < 2⁶³·⁵¹: no overflow.
        mag_n << (bits - 62)
    };
    (angle, estimate, mul_wide(ax, ax) + mul_wide(ay, ay))
}

/// round(√n), exactly, from an estimate: moves `r` one unit at a time until
/// r² − r < n ≤ r² + r, i.e. (r − ½)² < n < (r + ½)² (√n is never half-way for an integer n).
///
/// Takes about |estimate − √n| steps (none when the estimate is already right). No overflow
/// for n ≤ 2¹²⁷: r² + r < 2¹²⁸ for every u64 r, and the upward walk stops at r ≤ √n + 1.
fn round_sqrt_from(n: u128, estimate: u64) -> u64 {
    let mut r = estimate;
    let mut t = mul_wide(r, r) + u128::from(r); // r² + r, < 2¹²⁸
    while n > t {
        // (r + 1)² + (r + 1) = t + 2r + 2
        t += 2 * u128::from(r) + 2;
        r += 1;
    }
    // t − 2r = r² − r ≥ 0.
    while r > 0 && n <= t - 2 * u128::from(r) {
        t -= 2 * u128::from(r);
        r -= 1;
    }
    r
}

/// Polar form of the vector (x, y), both in the same arbitrary integer units with |x|, |y| < 2^40:
/// returns (atan2(y, x) as a BinAngle, sqrt(x^2 + y^2) in the same units, rounded to nearest).
/// Angle error <= 4 units of the BinAngle (about 6e-9 rad) when the magnitude is >= 2^20 units; for smaller vectors the error
/// may grow as the input's own resolution limits it (what this implementation guarantees is listed below). (0, 0) returns (0, 0).
///
/// What this implementation guarantees (and the tests check):
///
/// * **Angle**: |error| < 0.82 units (≈ 1.2e-9 rad) against the exact atan2 of the integer
///   input, for *every* non-zero input, however small: the vector is normalized (shifted
///   left, exactly) before the CORDIC, so (1, 1) or (3, −7) are as accurate as large vectors.
///   The resolution limit of a small vector is then only the caller's: a vector of length L
///   quantized to integers carries an angle uncertainty of up to ~0.7 / L rad by itself.
///   Angles follow atan2: (x, 0) with x > 0 → 0, (0, y > 0) → 0x4000_0000, (x < 0, 0) →
///   0x8000_0000 (±180° are the same BinAngle), (0, y < 0) → 0xC000_0000; the mirror
///   symmetries are exact (atan2(−y, x) = −atan2(y, x) bit for bit, and so on).
/// * **Magnitude**: exactly round(√(x² + y²)) (never a tie), for every input.
/// * **Out of range**: any i64 is accepted, including `i64::MIN` (nothing is clamped); the same
///   guarantees hold, since the magnitude of the whole i64 range fits in a u64 (≤ √2 · 2⁶³).
///   Only the cost grows: inside the documented range the exact-rounding fix-up is a single
///   check; when max(|x|, |y|) ≥ 2⁵⁸ it walks ±1 at a time from the CORDIC estimate, about
///   10 · 2^(b − 62) steps for b-bit inputs (measured ≤ 19 steps over 20 million random
///   vectors up to the i64 limits, ~90 at worst; each step is a 128-bit add and compare).
///
/// Never panics and never overflows. The 32 CORDIC steps are a loop (see
/// `cordic_vectoring`).
pub fn atan2_hypot(x: i64, y: i64) -> (BinAngle, u64) {
    let (angle, estimate, n) = polar_estimate(x, y);
    (angle, round_sqrt_from(n, estimate))
}

/// floor(sqrt(x)) exactly, for every u64.
///
/// Never panics. Method: normalize x by an even shift into [2⁶², 2⁶⁴), take the exact 16-bit
/// root of the top 32 bits (bit by bit, 32-bit arithmetic), one 32 / 32-bit division for the
/// low 16 bits of the root (an estimate that is the root or one more, in the tests), then an
/// exact fix-up with 64-bit squares. About 215 instructions on a Cortex-M3 (`UDIV`; on a
/// Cortex-M0 the division is a library call).
pub fn isqrt_u64(x: u64) -> u32 {
    if x == 0 {
        return 0;
    }
    // xn = x · 4^k ∈ [2⁶², 2⁶⁴); ⌊√x⌋ = ⌊√xn⌋ >> k exactly.
    let shift = x.leading_zeros() & !1;
    let xn = x << shift;
    let (root_hi, rem) = isqrt_rem_u32((xn >> 32) as u32); // root_hi ∈ [2¹⁵, 2¹⁶)
    // √xn ≈ root_hi · 2¹⁶ + (rem · 2³² + lo) / (2 · root_hi · 2¹⁶) (the next term is −2 at
    // most). rem ≤ 2 · root_hi < 2¹⁷, so the halved numerator fits in 32 bits.
    let num = (rem << 15) | ((xn as u32) >> 17);
    // (root_hi ≥ 2¹⁵: the `max` only lets the compiler drop the division-by-zero panic.)
    let estimate = (u64::from(root_hi) << 16) + u64::from(num / root_hi.max(1));
    // Exact fix-up; r ≤ 2³² − 1 keeps r² and (r + 1)² inside a u64.
    let mut r = estimate.min(u64::from(u32::MAX));
    while r * r > xn {
        r -= 1;
    }
    while r < u64::from(u32::MAX) && (r + 1) * (r + 1) <= xn {
        r += 1;
    }
    (r >> (shift / 2)) as u32
}

/// (⌊√x⌋, x − ⌊√x⌋²) for a u32, bit by bit (16 iterations).
fn isqrt_rem_u32(x: u32) -> (u32, u32) {
    let mut rem = x;
    let mut root = 0u32;
    let mut bit = 1u32 << 30;
    while bit != 0 {
        // root < 2¹⁷ here, so no overflow.
        let trial = root + bit;
        if rem >= trial {
            rem -= trial;
            root = (root >> 1) + bit;
        } else {
            root >>= 1;
        }
        bit >>= 2;
    }
    (root, rem)
}

#[cfg(test)]
mod tests {
    extern crate std;

    use super::*;
    use core::f64::consts::TAU;
    use std::println;

    /// 2³² as a float: the full turn in BinAngle units.
    const TURN: f64 = 4294967296.0;
    /// 2³⁰: 1.0 in Q30.
    const Q30: f64 = 1073741824.0;

    /// Knuth's MMIX LCG; the high half of the state as the output.
    struct Lcg(u64);

    impl Lcg {
        fn next_u32(&mut self) -> u32 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 32) as u32
        }

        fn next_u64(&mut self) -> u64 {
            (u64::from(self.next_u32()) << 32) | u64::from(self.next_u32())
        }

        /// Uniform-ish in [−2^bits + 1, 2^bits − 1], for bits ≤ 63.
        fn signed_bits(&mut self, bits: u32) -> i64 {
            let mag = if bits == 0 {
                0
            } else {
                (self.next_u64() >> (64 - bits)) as i64
            };
            if self.next_u32() & 1 == 1 { -mag } else { mag }
        }
    }

    /// |a − reference| in BinAngle units, wrapped into [0, 2³¹].
    fn angle_err(a: BinAngle, reference: f64) -> f64 {
        let mut d = f64::from(a) - reference;
        while d > TURN / 2.0 {
            d -= TURN;
        }
        while d < -TURN / 2.0 {
            d += TURN;
        }
        libm::fabs(d)
    }

    /// The max |error| in Q30 LSB of `sin_cos_q30(a)` over both outputs.
    fn sin_cos_err(a: BinAngle) -> f64 {
        let (s, c) = sin_cos_q30(a);
        let th = f64::from(a) * (TAU / TURN);
        let es = libm::fabs(f64::from(s) - libm::sin(th) * Q30);
        let ec = libm::fabs(f64::from(c) - libm::cos(th) * Q30);
        es.max(ec)
    }

    /// Is `r` exactly round(√n)?
    fn is_rounded_sqrt(n: u128, r: u64) -> bool {
        let r = u128::from(r);
        if r == 0 {
            n == 0
        } else {
            r * r - r < n && n <= r * r + r
        }
    }

    #[test]
    fn mulhi_matches_u128() {
        let mut rng = Lcg(1);
        let edge = [
            0,
            1,
            2,
            u64::MAX,
            u64::MAX - 1,
            1 << 63,
            (1 << 32) - 1,
            1 << 32,
        ];
        for &a in &edge {
            for &b in &edge {
                assert_eq!(mulhi(a, b), ((u128::from(a) * u128::from(b)) >> 64) as u64);
                assert_eq!(mul_wide(a, b), u128::from(a) * u128::from(b));
            }
        }
        for _ in 0..100_000 {
            let (a, b) = (rng.next_u64(), rng.next_u64());
            assert_eq!(mulhi(a, b), ((u128::from(a) * u128::from(b)) >> 64) as u64);
            assert_eq!(mul_wide(a, b), u128::from(a) * u128::from(b));
        }
    }

    #[test]
    fn constants_match_libm() {
        // The CORDIC arctangents, against libm (f64 is good to ~2⁻⁵³ relative).
        assert_eq!(ATAN_TABLE[0], 1 << 61); // exactly 45°
        for (i, &a) in ATAN_TABLE.iter().enumerate() {
            let reference = libm::atan(libm::ldexp(1.0, -(i as i32))) / TAU * TURN * TURN;
            let err = libm::fabs(a as f64 - reference);
            assert!(
                err <= 1.0 + reference * 4e-16,
                "atan table {i}: {a} vs {reference}"
            );
        }
        // The inverse gain.
        let mut gain = 1.0;
        for i in 0..CORDIC_STEPS {
            gain *= libm::sqrt(1.0 + libm::ldexp(1.0, -2 * i as i32));
        }
        let inv = INV_GAIN_Q64 as f64 / TURN / TURN;
        assert!(
            libm::fabs(inv - 1.0 / gain) < 1e-15,
            "{inv} vs {}",
            1.0 / gain
        );
        // 2π · 2³².
        let two_pi = TWO_PI_Q32_INT as f64 + TWO_PI_Q32_FRAC as f64 / TURN;
        assert!(libm::fabs(two_pi - TAU * TURN) < 1e-5);
        const { assert!(TWO_PI_Q32_FRAC < 1 << 32) };
        // The Taylor coefficients are round(2⁶⁴ / n!): check them exactly.
        let round_inv = |n: u128| -> u64 {
            let fact: u128 = (1..=n).product();
            ((1u128 << 65) / fact).div_ceil(2) as u64
        };
        for (k, &c) in SIN_COEFS.iter().enumerate() {
            assert_eq!(c, round_inv(2 * k as u128 + 3), "1/{}!", 2 * k + 3);
        }
        for (k, &c) in COS_COEFS.iter().enumerate() {
            assert_eq!(c, round_inv(2 * k as u128 + 2), "1/{}!", 2 * k + 2);
        }
    }

    #[test]
    fn sin_cos_sweeps() {
        let mut worst = (0.0f64, 0u32);
        let mut check = |a: BinAngle| {
            let e = sin_cos_err(a);
            if e > worst.0 {
                worst = (e, a);
            }
        };
        // 100k pseudo-random angles.
        let mut rng = Lcg(0x5eed);
        for _ in 0..100_000 {
            check(rng.next_u32());
        }
        // Every multiple of 2²⁰ and a denser grid of every multiple of 2¹³ + 77.
        for k in 0..(1u32 << 12) {
            check(k << 20);
        }
        for k in 0..(1u32 << 19) {
            check((k << 13).wrapping_add(77));
        }
        // Around every octant boundary.
        for o in 0..8u32 {
            for d in 0..256u32 {
                check((o << 29).wrapping_add(d));
                check((o << 29).wrapping_sub(d));
            }
        }
        println!(
            "sin_cos_q30: max |error| = {:.6} LSB at {:#010x}",
            worst.0, worst.1
        );
        assert!(worst.0 <= 2.0, "spec bound");
        assert!(worst.0 <= 0.5001, "implementation bound");
    }

    /// Every angle in [0°, 90°] (2³⁰ + 1 of them); with the exact symmetries that covers every
    /// u32. Slow: `cargo test --release -p brain-core trig -- --ignored` (≈ 20 s).
    #[test]
    #[ignore]
    fn sin_cos_exhaustive() {
        let mut worst = 0.0f64;
        for a in 0..=QUARTER {
            worst = worst.max(sin_cos_err(a));
        }
        println!("sin_cos_q30, every angle: max |error| = {worst:.7} LSB");
        assert!(worst <= 0.50003);
    }

    #[test]
    fn sin_cos_axes_and_tiny() {
        const ONE: i32 = 1 << 30;
        assert_eq!(sin_cos_q30(0), (0, ONE));
        assert_eq!(sin_cos_q30(0x4000_0000), (ONE, 0));
        assert_eq!(sin_cos_q30(0x8000_0000), (0, -ONE));
        assert_eq!(sin_cos_q30(0xC000_0000), (-ONE, 0));
        // 45°: √½ · 2³⁰ = 759250124.994 → 759250125 for both.
        assert_eq!(sin_cos_q30(0x2000_0000), (759250125, 759250125));
        assert_eq!(sin_cos_q30(0x6000_0000), (759250125, -759250125));
        // 30°: sin = ½ exactly; 0x1555_5555 is 30° − ⅓ unit.
        let (s, c) = sin_cos_q30(0x1555_5555);
        assert!(
            (s - ONE / 2).abs() <= 1 && (c - 929887697).abs() <= 1,
            "{s} {c}"
        );
        // ±1 unit: sin = 2π / 2³² · 2³⁰ = π/2 = 1.57 → 2; cos rounds to 1.0.
        assert_eq!(sin_cos_q30(1), (2, ONE));
        assert_eq!(sin_cos_q30(u32::MAX), (-2, ONE));
        assert_eq!(sin_cos_q30(0x4000_0001), (ONE, -2));
        assert_eq!(sin_cos_q30(0x3FFF_FFFF), (ONE, 2));
        // Around ±180°.
        assert_eq!(sin_cos_q30(0x7FFF_FFFF), (2, -ONE));
        assert_eq!(sin_cos_q30(0x8000_0001), (-2, -ONE));
        assert_eq!(sin_cos_q30(0xC000_0001), (-ONE, 2));
        // Small angles: sin x ≈ x.
        for a in [2u32, 3, 10, 1000, 1 << 16] {
            let (s, c) = sin_cos_q30(a);
            let th = f64::from(a) * (TAU / TURN);
            assert_eq!(s, libm::round(libm::sin(th) * Q30) as i32);
            assert_eq!(c, libm::round(libm::cos(th) * Q30) as i32);
            assert_eq!(sin_cos_q30(a.wrapping_neg()), (-s, c));
        }
    }

    #[test]
    fn sin_cos_symmetries_are_exact() {
        let mut rng = Lcg(7);
        for _ in 0..50_000 {
            let a = rng.next_u32();
            let (s, c) = sin_cos_q30(a);
            assert_eq!(sin_cos_q30(a.wrapping_neg()), (-s, c), "{a:#x}");
            assert_eq!(sin_cos_q30(a.wrapping_add(QUARTER)), (c, -s), "{a:#x}");
            assert_eq!(sin_cos_q30(a.wrapping_add(HALF)), (-s, -c), "{a:#x}");
            assert_eq!(sin_cos_q30(HALF.wrapping_sub(a)), (s, -c), "{a:#x}");
            assert_eq!(sin_cos_q30(QUARTER.wrapping_sub(a)), (c, s), "{a:#x}");
            // |(s, c)| = 1 to within the rounding.
            let norm = (i64::from(s) * i64::from(s) + i64::from(c) * i64::from(c)) as f64;
            assert!(libm::fabs(libm::sqrt(norm) - Q30) <= 1.0);
        }
    }

    /// Checks one vector against libm and the exact magnitude; returns the angle error.
    fn check_polar(x: i64, y: i64) -> f64 {
        let (a, r) = atan2_hypot(x, y);
        let (ax, ay) = (u128::from(x.unsigned_abs()), u128::from(y.unsigned_abs()));
        assert!(
            is_rounded_sqrt(ax * ax + ay * ay, r),
            "hypot({x}, {y}) = {r}"
        );
        // Sanity against libm as well (f64 is exact enough below 2⁵²).
        if x.unsigned_abs().max(y.unsigned_abs()) < 1 << 50 {
            let h = libm::hypot(x as f64, y as f64);
            assert!(
                libm::fabs(r as f64 - h) <= 0.5 + 1e-3,
                "hypot({x}, {y}) = {r} vs {h}"
            );
        }
        if x == 0 && y == 0 {
            assert_eq!(a, 0);
            return 0.0;
        }
        let reference = libm::atan2(y as f64, x as f64) / TAU * TURN;
        let e = angle_err(a, reference);
        assert!(e <= 1.0, "atan2({y}, {x}) = {a:#x} vs {reference}: {e}");
        e
    }

    #[test]
    fn atan2_hypot_random() {
        let mut rng = Lcg(42);
        let mut worst = 0.0f64;
        let mut worst_big = 0.0f64; // magnitude ≥ 2²⁰
        for i in 0..100_000u32 {
            let bits = i % 41; // 0..=40 bits: the whole documented range, every scale
            let (x, y) = (rng.signed_bits(bits), rng.signed_bits(bits));
            let e = check_polar(x, y);
            worst = worst.max(e);
            if x.unsigned_abs().max(y.unsigned_abs()) >= 1 << 20 {
                worst_big = worst_big.max(e);
            }
        }
        // Uniform angles at magnitude ~2³⁹ (through sin_cos, rounded).
        for _ in 0..20_000 {
            let (s, c) = sin_cos_q30(rng.next_u32());
            let check = check_polar(i64::from(c) << 9, i64::from(s) << 9);
            worst_big = worst_big.max(check);
        }
        println!("atan2_hypot: max angle |error| = {worst:.4} units (≥ 2^20: {worst_big:.4})");
        assert!(worst_big <= 4.0 && worst <= 0.82);
    }

    #[test]
    fn atan2_hypot_small_vectors_exhaustive() {
        let mut worst = 0.0f64;
        for x in -48..=48 {
            for y in -48..=48 {
                worst = worst.max(check_polar(x, y));
            }
        }
        println!("atan2_hypot, |x|, |y| <= 48: max angle |error| = {worst:.4} units");
        assert!(worst <= 0.82);
    }

    #[test]
    fn atan2_hypot_axes_and_diagonals() {
        assert_eq!(atan2_hypot(0, 0), (0, 0));
        let max = (1i64 << 40) - 1;
        for k in [1i64, 2, 3, 5, 1000, 1 << 20, 123_456_789, max] {
            assert_eq!(atan2_hypot(k, 0), (0, k as u64));
            assert_eq!(atan2_hypot(0, k), (0x4000_0000, k as u64));
            assert_eq!(atan2_hypot(-k, 0), (0x8000_0000, k as u64));
            assert_eq!(atan2_hypot(0, -k), (0xC000_0000, k as u64));
            let d = libm::round(k as f64 * core::f64::consts::SQRT_2) as u64;
            assert_eq!(atan2_hypot(k, k), (0x2000_0000, d));
            assert_eq!(atan2_hypot(-k, k), (0x6000_0000, d));
            assert_eq!(atan2_hypot(-k, -k), (0xA000_0000, d));
            assert_eq!(atan2_hypot(k, -k), (0xE000_0000, d));
            // (3, 4) · k: magnitude 5k.
            assert_eq!(
                atan2_hypot(3 * (k >> 2), 4 * (k >> 2)).1,
                5 * (k as u64 >> 2)
            );
        }
        // Near the ±180° wrap: just above and just below the negative x axis.
        for (x, y) in [
            (-max, 1),
            (-max, -1),
            (-1 << 20, 1),
            (-1 << 20, -1),
            (-1000, 1),
            (-1000, -1),
        ] {
            let (a, _) = atan2_hypot(x, y);
            let e = check_polar(x, y);
            assert!(e <= 1.0);
            // (−(2⁴⁰ − 1), ±1) is within 0.0006 units of 180°: it rounds to exactly 180°.
            if y > 0 {
                assert!((HALF - QUARTER + 1..=HALF).contains(&a), "{a:#x}");
            } else {
                assert!((HALF..HALF + QUARTER).contains(&a), "{a:#x}");
            }
            assert_eq!(atan2_hypot(x, -y).0, a.wrapping_neg());
        }
        // Tiny angles: (2⁴⁰ − 1, ±1) is 2³² / 2π / 2⁴⁰ ≈ 0.0006 units → 0.
        assert_eq!(atan2_hypot(max, 1).0, 0);
        assert_eq!(atan2_hypot(max, -1).0, 0);
        assert_eq!(atan2_hypot(1 << 20, 1).0, 652); // 2¹² / 2π = 651.9
    }

    #[test]
    fn atan2_hypot_symmetries_are_exact() {
        let mut rng = Lcg(99);
        for i in 0..20_000u32 {
            let bits = i % 41;
            let (x, y) = (rng.signed_bits(bits), rng.signed_bits(bits));
            if (x, y) == (0, 0) {
                continue;
            }
            let (a, r) = atan2_hypot(x, y);
            assert_eq!(atan2_hypot(x, -y), (a.wrapping_neg(), r));
            assert_eq!(atan2_hypot(-x, y), (HALF.wrapping_sub(a), r));
            assert_eq!(atan2_hypot(-x, -y), (a.wrapping_add(HALF), r));
            assert_eq!(atan2_hypot(y, x), (QUARTER.wrapping_sub(a), r));
        }
    }

    #[test]
    fn atan2_hypot_extremes() {
        let max = (1i64 << 40) - 1;
        let mut cases = std::vec::Vec::new();
        for &x in &[
            max,
            -max,
            1,
            -1,
            0,
            i64::MAX,
            i64::MIN,
            i64::MIN + 1,
            1 << 62,
            -(1 << 62),
            3 << 61,
        ] {
            for &y in &[
                max,
                -max,
                1,
                -1,
                0,
                i64::MAX,
                i64::MIN,
                (1 << 62) - 1,
                -(1 << 61),
            ] {
                cases.push((x, y));
            }
        }
        let mut worst_steps = 0u64;
        for &(x, y) in &cases {
            check_polar(x, y);
            let (_, est, _) = polar_estimate(x, y);
            let r = atan2_hypot(x, y).1;
            worst_steps = worst_steps.max(est.abs_diff(r));
        }
        // Random vectors of every size up to the full i64 range.
        let mut rng = Lcg(2024);
        let mut worst_in_range = 0u64;
        for i in 0..50_000u32 {
            let bits = i % 64;
            let (x, y) = (rng.signed_bits(bits), rng.signed_bits(bits));
            check_polar(x, y);
            let (_, est, _) = polar_estimate(x, y);
            let d = est.abs_diff(atan2_hypot(x, y).1);
            worst_steps = worst_steps.max(d);
            if bits <= 40 {
                worst_in_range = worst_in_range.max(d);
            }
        }
        println!(
            "atan2_hypot: magnitude estimate off by <= {worst_in_range} in range, <= {worst_steps} overall"
        );
        assert!(worst_in_range <= 1);
        assert_eq!(atan2_hypot(i64::MIN, 0), (HALF, 1 << 63));
        assert_eq!(atan2_hypot(0, i64::MIN), (0xC000_0000, 1 << 63));
        assert_eq!(atan2_hypot(i64::MIN, i64::MIN).0, 0xA000_0000);
    }

    #[test]
    fn isqrt_exact() {
        let check = |x: u64| {
            let r = u128::from(isqrt_u64(x));
            let x = u128::from(x);
            assert!(r * r <= x && x < (r + 1) * (r + 1), "isqrt({x}) = {r}");
        };
        assert_eq!(isqrt_u64(0), 0);
        assert_eq!(isqrt_u64(1), 1);
        assert_eq!(isqrt_u64(2), 1);
        assert_eq!(isqrt_u64(3), 1);
        assert_eq!(isqrt_u64(4), 2);
        assert_eq!(isqrt_u64(u64::MAX), u32::MAX);
        for k in
            (0..2000u64)
                .chain((1 << 32) - 2000..1 << 32)
                .chain([1 << 16, 1 << 31, 3_037_000_499])
        {
            let sq = k * k;
            assert_eq!(isqrt_u64(sq), k as u32);
            if sq > 0 {
                assert_eq!(isqrt_u64(sq - 1), (k - 1) as u32);
            }
            if k < u64::from(u32::MAX) {
                assert_eq!(isqrt_u64(sq + 2 * k), k as u32); // (k + 1)² − 1
            }
        }
        for p in 0..64 {
            check(1 << p);
            check((1 << p) - 1);
            check((1 << p) + 1);
        }
        let mut rng = Lcg(3);
        for i in 0..200_000u32 {
            let x = rng.next_u64() >> (i % 64);
            check(x);
        }
        // The 32-bit helper, with its remainder.
        for x in (0..1u32 << 16).chain([u32::MAX, u32::MAX - 1, 1 << 30, 1 << 31]) {
            let (r, rem) = isqrt_rem_u32(x);
            assert!(u64::from(r) * u64::from(r) <= u64::from(x));
            assert!(u64::from(r + 1) * u64::from(r + 1) > u64::from(x));
            assert_eq!(rem, x - r * r);
        }
    }

    /// (r, a) → (r cos a, r sin a), rounded to integers → `atan2_hypot` gives back r and a
    /// within what the vector itself carries: the Q30 sin/cos (≤ 0.5 LSB, i.e. up to r · 2⁻³¹
    /// units on each component) and the ½-unit rounding of each component. So r comes back
    /// within 1 unit only while r ≤ 2³⁰ (measured: ±323 at r ≈ 2⁴⁰), and a within a few units
    /// only from r ≈ 2²⁸ on (the rounding alone is worth up to 0.7 / r rad, ≈ 29 units at
    /// r = 2²⁴; measured 24).
    #[test]
    fn round_trip() {
        let mut rng = Lcg(11);
        let unit_rad = TAU / TURN;
        let mut worst = [(0u64, 0.0f64); 3]; // r ∈ [2²⁴, 2²⁸), [2²⁸, 2³⁰], (2³⁰, 2⁴⁰)
        for i in 0..60_000u32 {
            let bits = 24 + i % 16; // 2²⁴ ≤ r < 2⁴⁰
            let r = (rng.next_u64() >> (64 - bits)) | (1 << (bits - 1)) | (1 << 24);
            let a = rng.next_u32();
            let (s, c) = sin_cos_q30(a);
            let round_q30 = |v: i32| -> i64 {
                let p = i128::from(r) * i128::from(v);
                ((p + (1 << 29)) >> 30) as i64
            };
            let (x, y) = (round_q30(c), round_q30(s));
            let (a2, r2) = atan2_hypot(x, y);
            let dr = r2.abs_diff(r);
            let da = angle_err(a2, f64::from(a));
            // Vector error: ≤ 0.51 LSB of Q30 on each of r·cos, r·sin, plus ½ each rounding.
            let e_vec = (r as f64 * 0.51 / Q30 + 0.5) * core::f64::consts::SQRT_2;
            assert!(dr as f64 <= e_vec + 0.5, "r = {r}, a = {a:#x}: r2 = {r2}");
            assert!(
                da <= 0.82 + e_vec / r as f64 / unit_rad,
                "r = {r}, a = {a:#x}: a2 = {a2:#x}"
            );
            if r <= 1 << 30 {
                assert!(dr <= 1, "r = {r}, a = {a:#x}: r2 = {r2}");
            }
            let slot = if r < 1 << 28 {
                0
            } else if r <= 1 << 30 {
                1
            } else {
                2
            };
            worst[slot] = (worst[slot].0.max(dr), worst[slot].1.max(da));
        }
        println!(
            "round trip (max |dr|, max |da| units): [2^24, 2^28) {:?}, [2^28, 2^30] {:?}, (2^30, 2^40) {:?}",
            worst[0], worst[1], worst[2]
        );
        assert!(worst[1].1 <= 4.0 && worst[2].1 <= 4.0);
    }

    /// Pins the exact bits (a digest over many outputs) so that any change in the arithmetic
    /// — which would change recorded traces — is caught. Integer-only code: the same on every
    /// target (this digest was also obtained from a `thumbv7m-none-eabi` build of this file
    /// run on an emulated Cortex-M3, QEMU `lm3s6965evb`).
    #[test]
    fn golden_digest() {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325; // FNV-1a
        let mut eat = |v: u64| {
            for b in v.to_le_bytes() {
                h = (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
            }
        };
        let mut rng = Lcg(123);
        for i in 0..4096u32 {
            let (s, c) = sin_cos_q30(rng.next_u32());
            eat(s as u64);
            eat(c as u64);
            let bits = i % 41;
            let (a, r) = atan2_hypot(rng.signed_bits(bits), rng.signed_bits(bits));
            eat(u64::from(a));
            eat(r);
            eat(u64::from(isqrt_u64(rng.next_u64())));
        }
        println!("golden digest {h:#018x}");
        assert_eq!(h, 0xc441_9850_5eae_45ed);
    }
}

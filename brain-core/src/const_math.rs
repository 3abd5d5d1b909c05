//! `f64` functions that can be evaluated at compile time, for the values a configuration
//! derives (trace decays `exp(−1/τ)`): a preset that is a constant then gets them without
//! floating-point code on the target (`crate::brain::PreparedConfig`).
//!
//! Each gives the bits of the `libm` function of the same name (tested): the same algorithm,
//! operation by operation, and IEEE 754 arithmetic is exact to the bit on every target.

/// `2^n · x` (`libm::scalbn` for `f64`).
const fn scalbn(mut x: f64, mut n: i32) -> f64 {
    const EXP_MAX: i32 = 1023;
    const EXP_MIN: i32 = -1022;
    // 2¹⁰²³ and 2⁻¹⁰²² · 2⁵³ = 2⁻⁹⁶⁹, the largest and smallest scale steps.
    let up = f64::from_bits(0x7fe0_0000_0000_0000);
    let down = f64::from_bits(0x0360_0000_0000_0000);
    let down_by = -EXP_MIN - 53;
    if n > EXP_MAX {
        x *= up;
        n -= EXP_MAX;
        if n > EXP_MAX {
            x *= up;
            n -= EXP_MAX;
            if n > EXP_MAX {
                n = EXP_MAX;
            }
        }
    } else if n < EXP_MIN {
        x *= down;
        n += down_by;
        if n < EXP_MIN {
            x *= down;
            n += down_by;
            if n < EXP_MIN {
                n = EXP_MIN;
            }
        }
    }
    x * f64::from_bits(((1023 + n) as u64) << 52)
}

/// `e^x` (`libm::exp`: FreeBSD's `e_exp.c`, © 2004 Sun Microsystems, Inc., freely
/// distributable with this notice): `x = k ln 2 + r` with `|r| ≤ ln 2 / 2`, a degree-5
/// rational approximation of `e^r`, scaled by `2^k`; error below 1 ulp.
pub const fn exp(mut x: f64) -> f64 {
    const HALF: [f64; 2] = [0.5, -0.5];
    // The constants by their bits, as the original source gives them.
    const LN2HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
    const LN2LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
    const INVLN2: f64 = f64::from_bits(0x3ff7_1547_652b_82fe);
    const P1: f64 = f64::from_bits(0x3fc5_5555_5555_553e);
    const P2: f64 = f64::from_bits(0xbf66_c16c_16be_bd93);
    const P3: f64 = f64::from_bits(0x3f11_566a_af25_de2c);
    const P4: f64 = f64::from_bits(0xbebb_bd41_c5d2_6bf1);
    const P5: f64 = f64::from_bits(0x3e66_3769_72be_a4d0);
    // Above this exp overflows, below the other it is 0 (the literals of the original).
    #[allow(clippy::excessive_precision)]
    const OVERFLOW: f64 = 709.782_712_893_383_973_096;
    #[allow(clippy::excessive_precision)]
    const UNDERFLOW: f64 = -745.133_219_101_941_108_42;
    let x1p1023 = f64::from_bits(0x7fe0_0000_0000_0000);

    let hx_full = (x.to_bits() >> 32) as u32;
    let sign = (hx_full >> 31) as i32;
    let hx = hx_full & 0x7fff_ffff;

    if hx >= 0x4086_232b {
        // |x| ≥ 708.39…
        if x.is_nan() {
            return x;
        }
        if x > OVERFLOW {
            return x * x1p1023;
        }
        if x < UNDERFLOW {
            return 0.0;
        }
    }

    let (hi, lo, k);
    if hx > 0x3fd6_2e42 {
        // |x| > ln 2 / 2
        k = if hx >= 0x3ff0_a2b2 {
            // |x| ≥ 1.5 ln 2
            (INVLN2 * x + HALF[sign as usize]) as i32
        } else {
            1 - sign - sign
        };
        hi = x - k as f64 * LN2HI;
        lo = k as f64 * LN2LO;
        x = hi - lo;
    } else if hx > 0x3e30_0000 {
        // |x| > 2⁻²⁸
        k = 0;
        hi = x;
        lo = 0.0;
    } else {
        return 1.0 + x;
    }

    let xx = x * x;
    let c = x - xx * (P1 + xx * (P2 + xx * (P3 + xx * (P4 + xx * P5))));
    let y = 1.0 + (x * c / (2.0 - c) - lo + hi);
    if k == 0 { y } else { scalbn(y, k) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exp_is_libm_exp_bit_for_bit() {
        // Every trace decay exp(−1/τ) for τ from 0.01 to 10,000 steps, and a sweep of the
        // whole domain with its special values.
        let mut checked = 0;
        let mut tau = 0.01f64;
        while tau < 10_000.0 {
            let x = -1.0 / tau;
            assert_eq!(exp(x).to_bits(), libm::exp(x).to_bits(), "exp({x})");
            tau *= 1.001;
            checked += 1;
        }
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        for _ in 0..200_000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            // Uniform over [−760, 720] and, every other draw, any bit pattern.
            let x = if state & 1 == 0 {
                (state >> 11) as f64 / (1u64 << 53) as f64 * 1480.0 - 760.0
            } else {
                f64::from_bits(state)
            };
            let (a, b) = (exp(x), libm::exp(x));
            assert!(
                a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
                "exp({x:e})"
            );
            checked += 1;
        }
        for x in [
            0.0,
            -0.0,
            1e-300,
            -1e-300,
            709.78,
            709.79,
            -745.13,
            -745.14,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ] {
            assert_eq!(exp(x).to_bits(), libm::exp(x).to_bits(), "exp({x:e})");
        }
        assert!(exp(f64::NAN).is_nan());
        assert!(checked > 200_000);
    }

    #[test]
    fn exp_is_a_constant_expression() {
        const DECAY: f64 = exp(-1.0 / 20.0);
        assert_eq!(DECAY.to_bits(), libm::exp(-0.05).to_bits());
    }
}

//! A 64-bit digest of brain state (FNV-1a over 64-bit words), so that two brains — one on the
//! host, one on the microcontroller — can be shown to agree bit for bit at every robot step.

/// FNV-1a, fed with 64-bit words (little-endian bytes).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Digest(u64);

const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
const PRIME: u64 = 0x0000_0100_0000_01b3;
/// `PRIME^k` (mod 2⁶⁴) for k = 0 to 8: FNV-1a over k zero bytes is one multiplication by
/// `PRIME^k`, since a zero byte's XOR changes nothing.
const PRIME_POW: [u64; 9] = {
    let mut p = [1u64; 9];
    let mut k = 1;
    while k < 9 {
        p[k] = p[k - 1].wrapping_mul(PRIME);
        k += 1;
    }
    p
};

impl Default for Digest {
    fn default() -> Self {
        Digest(OFFSET)
    }
}

impl Digest {
    /// An empty digest.
    pub fn new() -> Self {
        Self::default()
    }

    /// Mixes in one word.
    #[inline]
    pub fn word(&mut self, w: u64) {
        // The little-endian bytes of `w`, lowest first, by shifting (`to_le_bytes` would be
        // the same bytes through an array iterator, a call per byte on a Cortex-M at
        // `opt-level = "z"`).
        // Most words are small: 32-bit fixed-point values, counts, zeros. Their zero high
        // bytes are one multiplication by a power of PRIME, the same digest for less work
        // (a zero word is one multiplication instead of eight).
        let bytes = (71 - w.leading_zeros() as usize) / 8;
        // The state in a local: through `self`, a Cortex-M3 stored it back after every byte.
        let (mut h, mut rest) = (self.0, w);
        for _ in 0..bytes {
            h = (h ^ (rest & 0xff)).wrapping_mul(PRIME);
            rest >>= 8;
        }
        self.0 = h.wrapping_mul(PRIME_POW[8 - bytes]);
    }

    /// The digest value.
    pub fn value(&self) -> u64 {
        self.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn order_and_content_matter() {
        let mut a = Digest::new();
        a.word(1);
        a.word(2);
        let mut b = Digest::new();
        b.word(2);
        b.word(1);
        assert_ne!(a.value(), b.value());
        let mut c = Digest::new();
        c.word(1);
        c.word(2);
        assert_eq!(a, c);
        // FNV-1a of the eight bytes 0..0: a known constant.
        let mut z = Digest::new();
        z.word(0);
        assert_eq!(z.value(), 0xa8c7_f832_281a_39c5);
    }

    /// FNV-1a byte by byte, as the definition says.
    fn by_bytes(d: &mut u64, w: u64) {
        for b in w.to_le_bytes() {
            *d ^= u64::from(b);
            *d = d.wrapping_mul(PRIME);
        }
    }

    #[test]
    fn the_short_way_for_small_words_is_fnv_1a() {
        let (mut fast, mut plain) = (Digest::new(), OFFSET);
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        for k in 0..10_000u64 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            // Words of every length in bytes (0 to 8 significant bytes), 32-bit values (as
            // fixed point gives), full words, and the edges between.
            let w = match k % 6 {
                0 => x >> 32,
                1 => x,
                2 => (k % 3) << 32,
                3 => x >> (8 * (k % 9)).min(63),
                4 => (1u64 << (k % 64)) - (k & 1),
                _ => u64::from(u32::MAX) - (k & 1),
            };
            fast.word(w);
            by_bytes(&mut plain, w);
            assert_eq!(fast.value(), plain, "word {k}: {w:#x}");
        }
    }
}

//! A 64-bit digest of brain state (FNV-1a over 64-bit words), so that two brains — one on the
//! host, one on the microcontroller — can be shown to agree bit for bit at every robot step.

/// FNV-1a, fed with 64-bit words (little-endian bytes).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Digest(u64);

const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
const PRIME: u64 = 0x0000_0100_0000_01b3;
/// `PRIME⁴` (mod 2⁶⁴): FNV-1a over four zero bytes is this one multiplication, since a zero
/// byte's XOR changes nothing.
const PRIME_4: u64 = PRIME
    .wrapping_mul(PRIME)
    .wrapping_mul(PRIME)
    .wrapping_mul(PRIME);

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
        // Most words are 32-bit values (fixed-point state): their four zero high bytes are
        // one multiplication by PRIME⁴, the same digest in a quarter of the work.
        let upper_zero = w >> 32 == 0;
        let mut rest = w;
        for _ in 0..if upper_zero { 4 } else { 8 } {
            self.0 ^= rest & 0xff;
            self.0 = self.0.wrapping_mul(PRIME);
            rest >>= 8;
        }
        if upper_zero {
            self.0 = self.0.wrapping_mul(PRIME_4);
        }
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
    fn the_short_way_for_32_bit_words_is_fnv_1a() {
        let (mut fast, mut plain) = (Digest::new(), OFFSET);
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        for k in 0..10_000u64 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            // 32-bit values (as fixed point gives), full words, and the edges between.
            let w = match k % 4 {
                0 => x >> 32,
                1 => x,
                2 => (k % 3) << 32,
                _ => u64::from(u32::MAX) - (k & 1),
            };
            fast.word(w);
            by_bytes(&mut plain, w);
            assert_eq!(fast.value(), plain, "word {k}: {w:#x}");
        }
    }
}

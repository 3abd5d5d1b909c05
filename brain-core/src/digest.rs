//! A 64-bit digest of brain state (FNV-1a over 64-bit words), so that two brains — one on the
//! host, one on the microcontroller — can be shown to agree bit for bit at every robot step.

/// FNV-1a, fed with 64-bit words (little-endian bytes).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Digest(u64);

const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
const PRIME: u64 = 0x0000_0100_0000_01b3;
/// `PRIME⁴` (mod 2⁶⁴): FNV-1a over four zero bytes is one multiplication by it, since a zero
/// byte's XOR changes nothing.
const PRIME_4: u64 = PRIME
    .wrapping_mul(PRIME)
    .wrapping_mul(PRIME)
    .wrapping_mul(PRIME);

/// FNV-1a over the four little-endian bytes of `w`.
#[inline(always)]
fn four_bytes(h: u64, w: u32) -> u64 {
    let byte = |h: u64, b: u32| (h ^ u64::from(b & 0xff)).wrapping_mul(PRIME);
    byte(byte(byte(byte(h, w), w >> 8), w >> 16), w >> 24)
}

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

    /// Mixes in one word: its eight bytes, lowest first.
    pub fn word(&mut self, w: u64) {
        // Four bytes at a time, without a loop (at `opt-level = "z"` a Cortex-M3 loops over
        // them otherwise: 11 instructions a byte against 5). Most words have four zero high
        // bytes (fixed-point values, counts): those are one multiplication by `PRIME⁴`.
        let (low, high) = (w as u32, (w >> 32) as u32);
        let h = four_bytes(self.0, low);
        self.0 = if high == 0 {
            h.wrapping_mul(PRIME_4)
        } else {
            four_bytes(h, high)
        };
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
    fn words_are_fnv_1a_over_their_bytes() {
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
        // The words of an empty slot and the edges of the high half.
        for w in [u64::MAX, 0, 1 << 32, (1 << 32) - 1, 0xff << 56] {
            fast.word(w);
            by_bytes(&mut plain, w);
            assert_eq!(fast.value(), plain, "{w:#x}");
        }
    }
}

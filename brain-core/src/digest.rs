//! A 64-bit digest of brain state (FNV-1a over 64-bit words), so that two brains — one on the
//! host, one on the microcontroller — can be shown to agree bit for bit at every robot step.

/// FNV-1a, fed with 64-bit words (little-endian bytes).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Digest(u64);

const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
const PRIME: u64 = 0x0000_0100_0000_01b3;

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
        let mut rest = w;
        for _ in 0..8 {
            self.0 ^= rest & 0xff;
            self.0 = self.0.wrapping_mul(PRIME);
            rest >>= 8;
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
}

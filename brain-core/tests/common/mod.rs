//! Helpers shared by the integration tests.
#![allow(dead_code)]

/// A deterministic generator for test inputs (splitmix64), independent of the crate's own.
pub struct Splitmix(pub u64);

impl Splitmix {
    /// The next 64 random bits.
    pub fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in 0..n.
    pub fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
}

/// A heading in radians as the frame's `u16` binary angle, rounded.
pub fn heading_u16(rad: f64) -> u16 {
    let turns = rad.rem_euclid(std::f64::consts::TAU) / std::f64::consts::TAU;
    ((turns * 65536.0).round() as u32 & 0xFFFF) as u16
}

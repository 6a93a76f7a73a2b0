//! What the core's integration tests share: a deterministic stream of random numbers.
#![allow(dead_code)] // each test binary uses its own part

/// A deterministic stream of numbers in [0, 1) (xorshift64).
pub struct Rng(pub u64);

impl Rng {
    pub fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }

    /// A switching state 0..=7.
    pub fn state(&mut self) -> u8 {
        (self.uniform() * 8.0) as u8
    }
}

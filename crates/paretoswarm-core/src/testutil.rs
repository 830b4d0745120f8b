//! Helpers shared by the unit tests: a tiny deterministic random number generator.

/// xorshift64: deterministic, seedable, good enough to draw random test instances.
pub(crate) struct XorShift(pub u64);

impl XorShift {
    /// A number in `0..m`.
    pub(crate) fn below(&mut self, m: u64) -> u32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 % m) as u32
    }
}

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

impl XorShift {
    /// A random pair space of up to `max_len` x `max_len` states with about one blocked
    /// point in `sparsity`.
    pub(crate) fn pair_space(&mut self, max_len: u64, sparsity: u32) -> crate::coordination::projection::PairSpace {
        let (la, lb) = (1 + self.below(max_len), 1 + self.below(max_len));
        let count = self.below((la * lb / sparsity) as u64 + 1);
        let pts = (0..count).map(|_| (self.below(la as u64), self.below(lb as u64))).collect();
        crate::coordination::projection::PairSpace::from_points(la, lb, pts)
    }
}

//! Helpers shared by the unit tests: a tiny deterministic random number generator, and a
//! ring of rotating drones.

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

/// Wide drones (0.25 m radii on 0.2 m cells: each blocks its four neighbours) on the
/// corners of an empty 3 x 3 plane, each moving one cell along the square's side onto the
/// cell beside where the next one starts: no two conflict when all four move at once, but
/// each must wait for the next, round the square. The grid, the model and the four moves.
pub(crate) fn rotating_square() -> (
    crate::world::grid::Grid,
    crate::collision::CollisionModel,
    [(crate::world::grid::CellIndex, crate::world::grid::CellIndex); 4],
) {
    let dims = [3, 3, 1];
    let grid = crate::world::grid::Grid::empty(dims).unwrap();
    let envelope = crate::collision::envelope::Envelope::new(dims, [0.2; 3], [0.25, 0.25, 0.3]).unwrap();
    let c = |x: u32, y: u32| grid.index([x, y, 0]);
    let moves = [(c(2, 0), c(2, 1)), (c(2, 2), c(1, 2)), (c(0, 2), c(0, 1)), (c(0, 0), c(1, 0))];
    (grid, crate::collision::CollisionModel::Envelope(envelope), moves)
}

//! What the oracle tests share: a seedable generator and random instances of paths.

#![allow(dead_code)] // each test file uses its own part

/// Candidate paths, one per robot, as flat cell indices.
pub type Paths = Vec<Vec<u32>>;

/// xorshift64: deterministic, seedable, good enough to draw random test instances.
pub struct Rng(pub u64);
impl Rng {
    /// A number in `0..m`.
    pub fn below(&mut self, m: u64) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0 % m
    }
}

/// Random simple walks on a w x w grid (cells x + w*y), distinct starts and distinct ends.
pub fn random_instance(rng: &mut Rng, n: usize, w: u32, max_len: u64) -> Paths {
    loop {
        let mut paths = Vec::new();
        for _ in 0..n {
            let mut cell = rng.below((w * w) as u64) as u32;
            let mut path = vec![cell];
            let len = 1 + rng.below(max_len);
            for _ in 0..len {
                let (x, y) = (cell % w, cell / w);
                let options: Vec<u32> = [(1i32, 0i32), (-1, 0), (0, 1), (0, -1)]
                    .iter()
                    .filter_map(|&(dx, dy)| {
                        let (nx, ny) = (x as i32 + dx, y as i32 + dy);
                        (nx >= 0 && ny >= 0 && nx < w as i32 && ny < w as i32).then(|| nx as u32 + w * ny as u32)
                    })
                    .filter(|c| !path.contains(c))
                    .collect();
                if options.is_empty() {
                    break;
                }
                cell = options[rng.below(options.len() as u64) as usize];
                path.push(cell);
            }
            paths.push(path);
        }
        let starts: std::collections::HashSet<_> = paths.iter().map(|p| p[0]).collect();
        let ends: std::collections::HashSet<_> = paths.iter().map(|p| *p.last().unwrap()).collect();
        if starts.len() == n && ends.len() == n {
            return paths;
        }
    }
}

/// The envelope model by its definition, for cells x + w·y of a plane of `cell`-metre
/// cells: robots stepping (a0 → a1) and (b0 → b1) in straight lines with the same timing
/// collide when their centres come inside the ellipse of radii `radii` at any moment of the
/// step, its end included.
pub fn envelope_steps_collide(w: u32, cell: [f64; 2], radii: [f64; 2], a: (u32, u32), b: (u32, u32)) -> bool {
    let at = |c: u32| [(c % w) as f64 * cell[0] / radii[0], (c / w) as f64 * cell[1] / radii[1]];
    let (a0, a1, b0, b1) = (at(a.0), at(a.1), at(b.0), at(b.1));
    let p = [a0[0] - b0[0], a0[1] - b0[1]];
    let q = [(a1[0] - b1[0]) - p[0], (a1[1] - b1[1]) - p[1]];
    let qq = q[0] * q[0] + q[1] * q[1];
    let s = if qq == 0.0 { 0.0 } else { (-(p[0] * q[0] + p[1] * q[1]) / qq).clamp(0.0, 1.0) };
    let closest = (p[0] + s * q[0]).powi(2) + (p[1] + s * q[1]).powi(2);
    let end = (p[0] + q[0]).powi(2) + (p[1] + q[1]).powi(2);
    closest.min(end) < 1.0 - 1e-9
}

/// Robots crossing between two rooms of a 5 x 3 grid (cells x + 5y) through the one hole at
/// (2, 1), in both directions: each path runs x first, then y, to (1, 1) or (3, 1), through
/// the hole, and on to its goal. Distinct starts and distinct goals.
pub fn hole_instance(rng: &mut Rng, n: usize) -> Paths {
    let cell = |x: u32, y: u32| x + 5 * y;
    let walk = |path: &mut Vec<u32>, (mut x, mut y): (u32, u32), (tx, ty): (u32, u32)| {
        while x != tx {
            x = if x < tx { x + 1 } else { x - 1 };
            path.push(cell(x, y));
        }
        while y != ty {
            y = if y < ty { y + 1 } else { y - 1 };
            path.push(cell(x, y));
        }
    };
    loop {
        let mut paths = Vec::new();
        for _ in 0..n {
            let left = (rng.below(2) as u32, rng.below(3) as u32);
            let right = (3 + rng.below(2) as u32, rng.below(3) as u32);
            let (from, to, door, exit) =
                if rng.below(2) == 0 { (left, right, (1, 1), (3, 1)) } else { (right, left, (3, 1), (1, 1)) };
            let mut path = vec![cell(from.0, from.1)];
            walk(&mut path, from, door);
            path.push(cell(2, 1));
            path.push(cell(exit.0, exit.1));
            walk(&mut path, exit, to);
            paths.push(path);
        }
        let starts: std::collections::HashSet<_> = paths.iter().map(|p| p[0]).collect();
        let ends: std::collections::HashSet<_> = paths.iter().map(|p| *p.last().unwrap()).collect();
        if starts.len() == n && ends.len() == n {
            return paths;
        }
    }
}

/// A MovingAI map of the repository's tests/data/movingai as a grid, and the first
/// `agents` rows of a scenario as (starts, goals) in flat cell indices.
pub fn movingai(map: &str, scen: &str, agents: usize) -> (paretoswarm_core::Grid, Vec<u32>, Vec<u32>) {
    let folder = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/movingai");
    let text = std::fs::read_to_string(folder.join(map)).expect("a map of tests/data/movingai");
    let mut lines = text.lines();
    let (mut width, mut height) = (0u32, 0u32);
    for line in lines.by_ref() {
        let mut words = line.split_whitespace();
        match (words.next(), words.next()) {
            (Some("width"), Some(w)) => width = w.parse().unwrap(),
            (Some("height"), Some(h)) => height = h.parse().unwrap(),
            (Some("map"), None) => break,
            _ => {}
        }
    }
    let blocked: Vec<bool> =
        lines.take(height as usize).flat_map(|row| row.chars().map(|c| !matches!(c, '.' | 'G' | 'S'))).collect();
    let grid = paretoswarm_core::Grid::new([width, height, 1], blocked).unwrap();
    let text = std::fs::read_to_string(folder.join(scen)).expect("a scenario of tests/data/movingai");
    let (mut starts, mut goals) = (Vec::new(), Vec::new());
    for row in text.lines().skip(1).take(agents) {
        let f: Vec<u32> = row.split('\t').skip(4).take(4).map(|v| v.trim().parse().unwrap()).collect();
        starts.push(grid.index([f[0], f[1], 0]));
        goals.push(grid.index([f[2], f[3], 0]));
    }
    assert_eq!(starts.len(), agents, "{scen} has fewer than {agents} rows");
    (grid, starts, goals)
}

use paretoswarm_core::mapf::{solve, MapfOptions};
use paretoswarm_core::{CollisionModel, Grid, Instance};
use std::time::{Duration, Instant};
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let map = std::fs::read_to_string(&a[1]).unwrap();
    let lines: Vec<&str> = map.lines().collect();
    let h: u32 = lines[1].split_whitespace().nth(1).unwrap().parse().unwrap();
    let w: u32 = lines[2].split_whitespace().nth(1).unwrap().parse().unwrap();
    let mut blocked = vec![false; (w * h) as usize];
    for y in 0..h { for (x, ch) in lines[4 + y as usize].chars().enumerate() { blocked[(x as u32 + w * y) as usize] = !matches!(ch, '.' | 'G' | 'S'); } }
    let grid = Grid::new([w, h, 1], blocked).unwrap();
    let n: usize = a[3].parse().unwrap();
    let scen = std::fs::read_to_string(&a[2]).unwrap();
    let (mut s, mut g) = (vec![], vec![]);
    for l in scen.lines().skip(1).take(n) { let f: Vec<u32> = l.split('\t').skip(4).take(4).map(|x| x.parse().unwrap()).collect(); s.push(grid.index([f[0], f[1], 0])); g.push(grid.index([f[2], f[3], 0])); }
    let inst = Instance::new(grid, s, g, CollisionModel::Cell).unwrap();
    let secs: f64 = a[4].parse().unwrap();
    let o = MapfOptions { deadline: Some(Instant::now() + Duration::from_secs_f64(secs)), ..Default::default() };
    let r = solve(&inst, &o).unwrap();
    println!("{:?} {:?} {:?}", r.solution.costs.makespan, r.solution.costs.sum_of_costs, r.stats);
}

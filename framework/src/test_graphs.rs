//! Test graphs for this crate's unit tests. The seeded generators proper live in
//! `copath-generate`, which depends on this crate and so cannot serve its unit tests.

use crate::graph::{Graph, GraphBuilder};
use crate::rng::Rng;

/// An undirected 4-neighbour lattice of `n` nodes, ⌈√n⌉ wide, 100 apart, with
/// coordinates, and costs of at least the spacing drawn from `seed`.
pub(crate) fn grid(n: usize, seed: u64) -> Graph {
    let mut rng = Rng::new(seed);
    let w = (1..).find(|w| w * w >= n).unwrap_or(1);
    let mut b = GraphBuilder::new(n, false);
    for u in 0..n {
        b.set_coords(u, (u % w) as f64 * 100.0, (u / w) as f64 * 100.0);
    }
    for u in 0..n {
        let neighbours = [(u % w + 1 < w).then_some(u + 1), Some(u + w)];
        for v in neighbours.into_iter().flatten().filter(|&v| v < n) {
            b.add_edge(u, v, 100.0 * rng.range_f64(1.0, 3.0)).unwrap();
        }
    }
    b.build()
}

//! # copath-generate
//!
//! Seeded, deterministic graph generators for tests, benchmarks and experiments.
//!
//! Every generator takes a `seed` and returns the same graph — same nodes, arcs, costs
//! and coordinates, bit for bit — on every platform and every version of this crate's
//! dependencies: the random stream comes from [`Rng`] (`copath_framework::rng`, a small
//! generator written out there, not the `rand` crate, whose streams may change between
//! versions), and the
//! arithmetic uses only `+ − × ÷` and `sqrt`, which IEEE 754 rounds exactly, never
//! `sin`, `exp` or other library functions whose last bit varies between platforms.
//! Changing a generator's stream for a given seed is a breaking change; the tests pin
//! fingerprints.
//!
//! | generator | shape | size |
//! |---|---|---|
//! | [`road_like`] | jittered grid with a random spanning tree, extra grid edges and diagonals | any n, 10⁶ in about half a second |
//! | [`geometric`] | random points, k nearest neighbours, made connected | any n, grid-bucketed |
//! | [`augv_like`] | 15–30 waypoints, 2–4 neighbours each, off-road costs | small n (O(n²)) |
//! | [`grid`] | ⌈√n⌉-wide 4-neighbour grid, smooth random terrain costs | any n, 10⁶ in well under a second |
//!
//! [`random_mandatory`] draws a mandatory set for an instance on such a graph.
//!
//! # Example
//! ```
//! use copath_generate::{augv_like, random_mandatory};
//! let g = augv_like(23, 7);
//! let m = random_mandatory(&g, 0, 22, 12, 7);
//! assert_eq!(g.node_count(), 23);
//! assert_eq!(m.len(), 12);
//! assert_eq!(g.fingerprint(), augv_like(23, 7).fingerprint());
//! ```
//!
//! ## References
//! - A. Osanlou et al., IROS 2019: the AUGV crisis-scenario graphs of 15–23 nodes that
//!   [`augv_like`] imitates.
#![deny(missing_docs)]
// Unit tests unwrap what they built themselves.
#![cfg_attr(test, allow(clippy::unwrap_used))]

/// Re-exported: the generator every function here draws from, for callers that draw
/// their own seeded choices alongside.
pub use copath_framework::rng::Rng;
use copath_framework::{Graph, GraphBuilder, NodeId};
use petgraph::unionfind::UnionFind;

#[inline]
fn dist2(a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (a[0] - b[0], a[1] - b[1]);
    dx * dx + dy * dy
}

#[inline]
fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    dist2(a, b).sqrt()
}

/// Integer square root, rounded up: the least `w` with `w * w >= n`.
fn ceil_sqrt(n: usize) -> usize {
    let mut w = (n as f64).sqrt() as usize;
    // Correct the float estimate exactly, so the result never depends on rounding.
    while w * w > n {
        w -= 1;
    }
    while w * w < n {
        w += 1;
    }
    w
}

/// Points bucketed into a square grid of cells, for nearest-neighbour queries.
#[derive(Debug)]
struct PointGrid<'a> {
    points: &'a [[f64; 2]],
    side: usize,
    origin: [f64; 2],
    cell: f64,
    /// Points of cell `c` are `items[start[c]..start[c + 1]]`, ascending by id.
    start: Vec<u32>,
    items: Vec<u32>,
    /// `at[i]` = `points[items[i]]`: coordinates in cell order, so a ring scan reads
    /// memory linearly instead of jumping around `points`.
    at: Vec<[f64; 2]>,
}

impl<'a> PointGrid<'a> {
    /// A grid of about two points per cell over the bounding square of `points`.
    fn new(points: &'a [[f64; 2]]) -> Self {
        let n = points.len();
        let side = ceil_sqrt(n.div_ceil(2)).max(1);
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in points {
            for a in 0..2 {
                lo[a] = lo[a].min(p[a]);
                hi[a] = hi[a].max(p[a]);
            }
        }
        let extent = if n == 0 {
            1.0
        } else {
            (hi[0] - lo[0]).max(hi[1] - lo[1])
        };
        let cell = if extent > 0.0 {
            extent / side as f64
        } else {
            1.0
        };
        let origin = if n == 0 { [0.0, 0.0] } else { lo };
        let mut grid = PointGrid {
            points,
            side,
            origin,
            cell,
            start: vec![0; side * side + 1],
            items: vec![0; n],
            at: Vec::new(),
        };
        let cells: Vec<usize> = points.iter().map(|&p| grid.cell_index(p)).collect();
        for &c in &cells {
            grid.start[c + 1] += 1;
        }
        for c in 0..side * side {
            grid.start[c + 1] += grid.start[c];
        }
        let mut fill = grid.start.clone();
        for (i, &c) in cells.iter().enumerate() {
            grid.items[fill[c] as usize] = i as u32;
            fill[c] += 1;
        }
        grid.at = grid.items.iter().map(|&i| points[i as usize]).collect();
        grid
    }

    fn cell_xy(&self, p: [f64; 2]) -> (usize, usize) {
        let f = |a: usize| {
            let c = ((p[a] - self.origin[a]) / self.cell).max(0.0) as usize;
            c.min(self.side - 1)
        };
        (f(0), f(1))
    }

    fn cell_index(&self, p: [f64; 2]) -> usize {
        let (x, y) = self.cell_xy(p);
        y * self.side + x
    }

    /// Calls `visit` on every point in the cells at Chebyshev distance exactly `r`
    /// from cell `(cx, cy)`. Returns false when the ring lies wholly outside the grid.
    fn ring(&self, cx: usize, cy: usize, r: usize, mut visit: impl FnMut(u32, [f64; 2])) -> bool {
        let side = self.side as isize;
        let (cx, cy, r) = (cx as isize, cy as isize, r as isize);
        if cx - r < 0 && cy - r < 0 && cx + r >= side && cy + r >= side {
            return false;
        }
        let mut cell = |x: isize, y: isize| {
            if (0..side).contains(&x) && (0..side).contains(&y) {
                let c = (y * side + x) as usize;
                let range = self.start[c] as usize..self.start[c + 1] as usize;
                for (&j, &q) in self.items[range.clone()].iter().zip(&self.at[range]) {
                    visit(j, q);
                }
            }
        };
        if r == 0 {
            cell(cx, cy);
            return true;
        }
        for x in cx - r..=cx + r {
            cell(x, cy - r);
            cell(x, cy + r);
        }
        for y in cy - r + 1..cy + r {
            cell(cx - r, y);
            cell(cx + r, y);
        }
        true
    }

    /// The `k` nearest other points of point `i`, written to `out` as
    /// `(squared distance, id)`, nearest first; ties go to the smaller id.
    fn nearest(&self, i: u32, k: usize, out: &mut Vec<(f64, u32)>) {
        out.clear();
        if k == 0 {
            return;
        }
        let p = self.points[i as usize];
        let (cx, cy) = self.cell_xy(p);
        let by_dist = |a: &(f64, u32), b: &(f64, u32)| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1));
        for r in 0.. {
            let inside = self.ring(cx, cy, r, |j, q| {
                if j != i {
                    out.push((dist2(p, q), j));
                }
            });
            if !inside {
                break;
            }
            if out.len() >= k {
                out.select_nth_unstable_by(k - 1, by_dist);
                out.truncate(k);
                // Every point beyond ring r is at least r cells away.
                let reach = r as f64 * self.cell;
                if out[k - 1].0 <= reach * reach {
                    break;
                }
            }
        }
        out.sort_unstable_by(by_dist);
        out.truncate(k);
    }

    /// The nearest point `j` to point `i` with `accept(j)`, as `(squared distance, j)`.
    fn nearest_where(&self, i: u32, mut accept: impl FnMut(u32) -> bool) -> Option<(f64, u32)> {
        let p = self.points[i as usize];
        let (cx, cy) = self.cell_xy(p);
        let mut best: Option<(f64, u32)> = None;
        for r in 0.. {
            let inside = self.ring(cx, cy, r, |j, q| {
                if j != i && accept(j) {
                    let cand = (dist2(p, q), j);
                    if best.is_none_or(|b| cand.0.total_cmp(&b.0).then(cand.1.cmp(&b.1)).is_lt()) {
                        best = Some(cand);
                    }
                }
            });
            if !inside {
                break;
            }
            let reach = r as f64 * self.cell;
            if best.is_some_and(|b| b.0 <= reach * reach) {
                break;
            }
        }
        best
    }
}

/// Adds edges between the components of `edges` until the graph is connected: each
/// round, every component but the largest links to its nearest point in another
/// component (closest pair; ties to smaller ids).
fn connect_components(points: &[[f64; 2]], edges: &mut Vec<(u32, u32)>) {
    let n = points.len();
    if n <= 1 {
        return;
    }
    let grid = PointGrid::new(points);
    let mut sets = UnionFind::<u32>::new(n);
    for &(u, v) in edges.iter() {
        sets.union(u, v);
    }
    loop {
        // Components by root, members ascending, listed by their smallest member.
        let mut members: Vec<Vec<u32>> = Vec::new();
        let mut slot = vec![u32::MAX; n];
        for u in 0..n as u32 {
            let r = sets.find_mut(u) as usize;
            if slot[r] == u32::MAX {
                slot[r] = members.len() as u32;
                members.push(Vec::new());
            }
            members[slot[r] as usize].push(u);
        }
        if members.len() <= 1 {
            return;
        }
        let largest = (0..members.len())
            .max_by(|&a, &b| members[a].len().cmp(&members[b].len()).then(b.cmp(&a)))
            .unwrap_or(0);
        for (c, comp) in members.iter().enumerate() {
            if c == largest {
                continue;
            }
            let root = sets.find_mut(comp[0]);
            let mut best: Option<(f64, u32, u32)> = None;
            for &p in comp {
                // A read-only find: the sets are not compressed during the search.
                let found = grid.nearest_where(p, |q| sets.find(q) != root);
                if let Some((d, q)) = found
                    && best.is_none_or(|b| d.total_cmp(&b.0).is_lt())
                {
                    best = Some((d, p, q));
                }
            }
            if let Some((_, p, q)) = best {
                sets.union(p, q);
                edges.push((p.min(q), p.max(q)));
            }
        }
    }
}

/// A graph builder for `points` with their coordinates set.
fn builder_with_points(points: &[[f64; 2]]) -> GraphBuilder {
    let mut b = GraphBuilder::new(points.len(), false);
    for (u, p) in points.iter().enumerate() {
        b.set_coords(u, p[0], p[1]);
    }
    b
}

/// Adds an edge the generator computed; ids are in range and costs finite and ≥ 0 by
/// construction, so a failure is a bug in this module.
fn add(b: &mut GraphBuilder, u: u32, v: u32, cost: f64) {
    b.add_edge(u as usize, v as usize, cost)
        .expect("generated edges have valid ids and costs");
}

/// Grid spacing of [`road_like`], in coordinate units (think metres).
pub const ROAD_SPACING: f64 = 100.0;

/// Side of the square that [`geometric`] and [`augv_like`] scatter points in.
pub const SQUARE_SIDE: f64 = 1000.0;

/// An undirected, connected, sparse road-like graph of `n` nodes with coordinates.
///
/// Nodes sit on a ⌈√n⌉-wide grid (row-major, the last row possibly partial), spaced
/// [`ROAD_SPACING`] apart and jittered by up to 30% of the spacing in each axis. Edges:
/// a random spanning tree of the grid (Kruskal over shuffled grid edges — this keeps
/// the graph connected), each remaining grid edge with probability 0.4, and a diagonal
/// across each grid cell with probability 0.1. Cost = Euclidean length × a random
/// factor in `[1, 1.5)`, so costs are > 0 and straight-line distance is an admissible
/// lower bound. Average degree ≈ 3.
///
/// # Complexity
/// O(n) time and memory (shuffle, union–find, the builder's bucket sort); 10⁶ nodes
/// take about half a second in a release build.
///
/// # Example
/// ```
/// let g = copath_generate::road_like(100, 1);
/// assert_eq!(g.node_count(), 100);
/// assert!(!g.is_directed());
/// ```
pub fn road_like(n: usize, seed: u64) -> Graph {
    let mut rng = Rng::new(seed);
    let w = ceil_sqrt(n).max(1);
    let points: Vec<[f64; 2]> = (0..n)
        .map(|u| {
            let (r, c) = ((u / w) as f64, (u % w) as f64);
            let jx = rng.range_f64(-0.3, 0.3);
            let jy = rng.range_f64(-0.3, 0.3);
            [(c + 0.5 + jx) * ROAD_SPACING, (r + 0.5 + jy) * ROAD_SPACING]
        })
        .collect();
    let mut grid: Vec<(u32, u32)> = Vec::with_capacity(2 * n);
    for u in 0..n {
        if u % w + 1 < w && u + 1 < n {
            grid.push((u as u32, (u + 1) as u32));
        }
        if u + w < n {
            grid.push((u as u32, (u + w) as u32));
        }
    }
    rng.shuffle(&mut grid);
    let mut sets = UnionFind::<u32>::new(n);
    let mut edges: Vec<(u32, u32)> = Vec::with_capacity(n + n / 2);
    for &(u, v) in &grid {
        // Tree edges are always kept; the others with probability 0.4.
        if sets.union(u, v) || rng.chance(0.4) {
            edges.push((u, v));
        }
    }
    drop(grid);
    for u in 0..n {
        if u % w + 1 < w && u + w + 1 < n && rng.chance(0.1) {
            if rng.chance(0.5) {
                edges.push((u as u32, (u + w + 1) as u32));
            } else {
                edges.push(((u + 1) as u32, (u + w) as u32));
            }
        }
    }
    let mut b = builder_with_points(&points);
    b.reserve(edges.len());
    for (u, v) in edges {
        let len = dist(points[u as usize], points[v as usize]);
        add(&mut b, u, v, len * rng.range_f64(1.0, 1.5));
    }
    b.build()
}

/// Grid spacing of [`grid`], in coordinate units (think metres).
pub const GRID_SPACING: f64 = 100.0;

/// Terrain of [`grid`] varies smoothly over blocks of this many cells.
const TERRAIN_BLOCK: usize = 8;

/// An undirected, connected 4-neighbour grid of `n` nodes with off-road-like costs.
///
/// Nodes sit row-major on a ⌈√n⌉-wide grid (the last row possibly partial), spaced
/// [`GRID_SPACING`] apart; coordinates are stored. Every node is joined to its right
/// and lower neighbour when it exists, so the graph is connected (each row is a path
/// and every node below the first row links upwards). Costs model terrain: a random
/// roughness in `[0, 1)` is drawn at every 8th row and column (`TERRAIN_BLOCK`) and
/// interpolated bilinearly in between (value noise), a node's terrain factor is
/// `1 + 2 · roughness²` (mostly easy ground with rough patches, factor in `[1, 3)`),
/// and an edge costs the spacing × the mean factor of its ends × a jitter in
/// `[1, 1.1)`. Costs are therefore > 0 and at least the straight-line length.
///
/// # Complexity
/// O(n) time and memory; 10⁶ nodes take a fraction of a second in a release build.
///
/// # Example
/// ```
/// let g = copath_generate::grid(100, 1);
/// assert_eq!(g.node_count(), 100);
/// assert_eq!(g.arc_count(), 2 * 2 * 10 * 9);
/// ```
pub fn grid(n: usize, seed: u64) -> Graph {
    let mut rng = Rng::new(seed);
    let w = ceil_sqrt(n).max(1);
    let rows = n.div_ceil(w);
    // Roughness lattice: one value per block corner, row-major.
    let lw = w / TERRAIN_BLOCK + 2;
    let lh = rows / TERRAIN_BLOCK + 2;
    let lattice: Vec<f64> = (0..lw * lh).map(|_| rng.unit_f64()).collect();
    let factor: Vec<f64> = (0..n)
        .map(|u| {
            let (r, c) = (u / w, u % w);
            let (br, bc) = (r / TERRAIN_BLOCK, c / TERRAIN_BLOCK);
            let fy = (r % TERRAIN_BLOCK) as f64 / TERRAIN_BLOCK as f64;
            let fx = (c % TERRAIN_BLOCK) as f64 / TERRAIN_BLOCK as f64;
            let at = |dr: usize, dc: usize| lattice[(br + dr) * lw + bc + dc];
            let top = at(0, 0) + (at(0, 1) - at(0, 0)) * fx;
            let bottom = at(1, 0) + (at(1, 1) - at(1, 0)) * fx;
            let rough = top + (bottom - top) * fy;
            1.0 + 2.0 * rough * rough
        })
        .collect();
    let mut b = GraphBuilder::new(n, false);
    for u in 0..n {
        b.set_coords(
            u,
            (u % w) as f64 * GRID_SPACING,
            (u / w) as f64 * GRID_SPACING,
        );
    }
    b.reserve(2 * n);
    let edge = |b: &mut GraphBuilder, u: usize, v: usize, rng: &mut Rng| {
        let cost = GRID_SPACING * 0.5 * (factor[u] + factor[v]) * rng.range_f64(1.0, 1.1);
        add(b, u as u32, v as u32, cost);
    };
    for u in 0..n {
        if u % w + 1 < w && u + 1 < n {
            edge(&mut b, u, u + 1, &mut rng);
        }
        if u + w < n {
            edge(&mut b, u, u + w, &mut rng);
        }
    }
    b.build()
}

/// `n` uniform random points in the square `[0, 1000)²`.
fn random_points(n: usize, rng: &mut Rng) -> Vec<[f64; 2]> {
    (0..n)
        .map(|_| {
            let x = rng.unit_f64() * SQUARE_SIDE;
            let y = rng.unit_f64() * SQUARE_SIDE;
            [x, y]
        })
        .collect()
}

/// The undirected k-nearest-neighbour edges of `points`, each once as `(min, max)`.
fn knn_edges(points: &[[f64; 2]], k: usize) -> Vec<(u32, u32)> {
    let grid = PointGrid::new(points);
    let mut edges = Vec::with_capacity(points.len() * k);
    let mut near = Vec::new();
    // Queries in cell order, so consecutive queries scan the same cells.
    for &i in &grid.items {
        grid.nearest(i, k, &mut near);
        edges.extend(near.iter().map(|&(_, j)| (i.min(j), i.max(j))));
    }
    edges.sort_unstable();
    edges.dedup();
    edges
}

/// An undirected, connected random geometric graph: `n` uniform points in
/// `[0, 1000)²`, each joined to its `k` nearest neighbours, cost = Euclidean distance.
///
/// When the k-nearest-neighbour graph is not connected, components are linked by
/// their closest pairs until it is (so `k = 0` gives a Euclidean spanning tree-like
/// graph). Degrees range from `k` to about `2k`. Coordinates are stored.
///
/// # Complexity
/// About O(n (k + log n)) with a grid of ~2 points per cell; 10⁵ nodes take well
/// under a second in release builds.
///
/// # Example
/// ```
/// let g = copath_generate::geometric(500, 4, 3);
/// assert_eq!(g.node_count(), 500);
/// assert!(g.arc_count() >= 2 * 4 * 500 / 2);
/// ```
pub fn geometric(n: usize, k: usize, seed: u64) -> Graph {
    let mut rng = Rng::new(seed);
    let points = random_points(n, &mut rng);
    let mut edges = knn_edges(&points, k.min(n.saturating_sub(1)));
    connect_components(&points, &mut edges);
    let mut b = builder_with_points(&points);
    b.reserve(edges.len());
    for (u, v) in edges {
        add(&mut b, u, v, dist(points[u as usize], points[v as usize]));
    }
    b.build()
}

/// A small sparse graph imitating the AUGV crisis-scenario graphs of the paper:
/// waypoints spread over `[0, 1000)²`, 2–4 neighbours each, off-road costs.
///
/// Waypoints are drawn by dart throwing with a minimum separation of half the mean
/// spacing (`500 / √n`), so they spread like map waypoints rather than clump. Each
/// joins its 2 nearest waypoints, and its 3rd nearest with probability 0.35; the
/// components are then linked by closest pairs. Each waypoint gets a terrain factor
/// in `[1, 3)` and an edge costs its length × the mean factor of its ends (so the
/// factor is in `[1, 3)`, and rough regions are dear to cross). Meant for the paper's
/// sizes (15–30 nodes), but any `n` works.
///
/// # Complexity
/// O(n²) (the dart throwing).
///
/// # Example
/// ```
/// let g = copath_generate::augv_like(20, 5);
/// assert_eq!(g.node_count(), 20);
/// ```
pub fn augv_like(n: usize, seed: u64) -> Graph {
    let mut rng = Rng::new(seed);
    let min_sep = 0.5 * SQUARE_SIDE / (n.max(1) as f64).sqrt();
    let mut points: Vec<[f64; 2]> = Vec::with_capacity(n);
    while points.len() < n {
        let mut p = [0.0; 2];
        // Up to 30 darts; the last is kept even when too close, so this always ends.
        for _ in 0..30 {
            p = [rng.unit_f64() * SQUARE_SIDE, rng.unit_f64() * SQUARE_SIDE];
            if points.iter().all(|&q| dist2(p, q) >= min_sep * min_sep) {
                break;
            }
        }
        points.push(p);
    }
    let terrain: Vec<f64> = (0..n).map(|_| rng.range_f64(1.0, 3.0)).collect();
    let grid = PointGrid::new(&points);
    let mut edges = Vec::with_capacity(3 * n);
    let mut near = Vec::new();
    for i in 0..n as u32 {
        grid.nearest(i, 3, &mut near);
        let take = if rng.chance(0.35) { 3 } else { 2 };
        edges.extend(near.iter().take(take).map(|&(_, j)| (i.min(j), i.max(j))));
    }
    edges.sort_unstable();
    edges.dedup();
    connect_components(&points, &mut edges);
    let mut b = builder_with_points(&points);
    b.reserve(edges.len());
    for (u, v) in edges {
        let (ui, vi) = (u as usize, v as usize);
        let factor = 0.5 * (terrain[ui] + terrain[vi]);
        add(&mut b, u, v, dist(points[ui], points[vi]) * factor);
    }
    b.build()
}

/// A directed copy of the undirected `g` in which each street keeps only one of its
/// two directions with probability `share` (which one drawn at random): asymmetric
/// closures, as on real maps with one-way streets. Some node pairs may become
/// unreachable from each other.
///
/// # Example
/// ```
/// use copath_generate::{one_way, road_like};
/// let g = one_way(&road_like(50, 2), 0.2, 7);
/// assert!(g.is_directed());
/// ```
pub fn one_way(g: &Graph, share: f64, seed: u64) -> Graph {
    let mut rng = Rng::new(seed);
    let n = g.node_count();
    let mut b = GraphBuilder::new(n, true);
    for u in 0..n as NodeId {
        for (v, c) in g.arcs(u) {
            if u >= v {
                continue;
            }
            let (fwd, back) = if rng.chance(share) {
                if rng.chance(0.5) {
                    (true, false)
                } else {
                    (false, true)
                }
            } else {
                (true, true)
            };
            // Arcs of a valid graph are valid again: the errors cannot occur.
            if fwd {
                let _ = b.add_edge(u as usize, v as usize, c);
            }
            if back {
                let _ = b.add_edge(v as usize, u as usize, c);
            }
        }
    }
    b.build()
}

/// `k` distinct random nodes of `g`, none equal to `start` or `dest`, in draw order:
/// a mandatory set for an instance on `g`.
///
/// When `g` has fewer than `k` other nodes, all of them are returned (shuffled).
///
/// # Complexity
/// O(k) expected when `k` is at most half the nodes, O(n) otherwise.
///
/// # Example
/// ```
/// use copath_generate::{random_mandatory, road_like};
/// let g = road_like(50, 2);
/// let m = random_mandatory(&g, 0, 49, 5, 9);
/// assert_eq!(m.len(), 5);
/// assert!(!m.contains(&0) && !m.contains(&49));
/// ```
pub fn random_mandatory(
    g: &Graph,
    start: NodeId,
    dest: NodeId,
    k: usize,
    seed: u64,
) -> Vec<NodeId> {
    let mut rng = Rng::new(seed);
    let n = g.node_count();
    let excluded = |u: NodeId| u == start || u == dest;
    let in_graph = |u: NodeId| (u as usize) < n;
    let terminals = usize::from(in_graph(start)) + usize::from(in_graph(dest) && dest != start);
    let available = n - terminals;
    if 2 * k <= available {
        let mut chosen = std::collections::HashSet::with_capacity(k);
        let mut out = Vec::with_capacity(k);
        while out.len() < k {
            let u = rng.below(n) as NodeId;
            if !excluded(u) && chosen.insert(u) {
                out.push(u);
            }
        }
        out
    } else {
        let mut all: Vec<NodeId> = (0..n as NodeId).filter(|&u| !excluded(u)).collect();
        rng.shuffle(&mut all);
        all.truncate(k);
        all
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Nodes reached from node 0 by a breadth-first search.
    fn reached(g: &Graph) -> usize {
        let n = g.node_count();
        if n == 0 {
            return 0;
        }
        let mut seen = vec![false; n];
        let mut queue = std::collections::VecDeque::from([0 as NodeId]);
        seen[0] = true;
        let mut count = 1;
        while let Some(u) = queue.pop_front() {
            for &v in g.neighbors(u) {
                if !std::mem::replace(&mut seen[v as usize], true) {
                    count += 1;
                    queue.push_back(v);
                }
            }
        }
        count
    }

    fn mean_degree(g: &Graph) -> f64 {
        g.arc_count() as f64 / g.node_count() as f64
    }

    /// Connected, undirected, finite costs ≥ 0, coordinates for every node.
    fn check_sound(g: &Graph, n: usize) {
        assert_eq!(g.node_count(), n);
        assert!(!g.is_directed());
        assert_eq!(reached(g), n, "not connected");
        assert_eq!(g.coords().map(<[_]>::len), Some(n));
        for u in 0..n as NodeId {
            for (v, c) in g.arcs(u) {
                assert!(c.is_finite() && c >= 0.0, "arc {u}->{v} costs {c}");
                assert_eq!(g.arc_cost(v, u), Some(c), "arc {u}->{v} has no twin");
            }
        }
    }

    #[test]
    fn road_like_is_connected_sparse_and_deterministic() {
        for n in [0, 1, 2, 3, 7, 10, 99, 1000, 20_000] {
            let g = road_like(n, 42);
            if n == 0 {
                assert_eq!(g.node_count(), 0);
                continue;
            }
            check_sound(&g, n);
            if n >= 1000 {
                let d = mean_degree(&g);
                assert!((2.5..=3.5).contains(&d), "n = {n}: mean degree {d}");
            }
            assert_eq!(g.fingerprint(), road_like(n, 42).fingerprint());
        }
        let g = road_like(1000, 42);
        assert_ne!(g.fingerprint(), road_like(1000, 43).fingerprint());
        // Cost is length × [1, 1.5): never below the straight line, never far above.
        let xy = g.coords().unwrap();
        for u in 0..1000 {
            for (v, c) in g.arcs(u) {
                let d = dist(xy[u as usize], xy[v as usize]);
                assert!(c >= d && c < 1.5 * d + 1e-9, "arc {u}->{v}: {c} vs {d}");
            }
        }
    }

    #[test]
    fn geometric_is_connected_with_k_neighbours_and_deterministic() {
        for (n, k) in [(1, 3), (2, 3), (5, 10), (50, 0), (300, 1), (2000, 5)] {
            let g = geometric(n, k, 7);
            check_sound(&g, n);
            let kk = k.min(n - 1);
            for u in 0..n as NodeId {
                assert!(g.neighbors(u).len() >= kk.max(usize::from(n > 1)));
            }
            assert_eq!(g.fingerprint(), geometric(n, k, 7).fingerprint());
        }
        assert_ne!(
            geometric(500, 4, 1).fingerprint(),
            geometric(500, 4, 2).fingerprint()
        );
        assert_eq!(geometric(0, 4, 1).node_count(), 0);
    }

    #[test]
    fn geometric_finds_the_true_nearest_neighbours() {
        let g = geometric(400, 3, 11);
        let xy = g.coords().unwrap();
        for u in 0..400usize {
            let mut all: Vec<(f64, usize)> = (0..400)
                .filter(|&v| v != u)
                .map(|v| (dist2(xy[u], xy[v]), v))
                .collect();
            all.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            for &(_, v) in &all[..3] {
                assert!(
                    g.arc_cost(u as NodeId, v as NodeId).is_some(),
                    "{u} misses {v}"
                );
            }
            for (v, c) in g.arcs(u as NodeId) {
                assert!((c - dist(xy[u], xy[v as usize])).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn augv_like_is_small_sparse_and_connected() {
        for seed in 0..50 {
            for n in [15, 23, 30] {
                let g = augv_like(n, seed);
                check_sound(&g, n);
                let d = mean_degree(&g);
                assert!(
                    (2.0..=4.0).contains(&d),
                    "n = {n}, seed {seed}: mean degree {d}"
                );
                let xy = g.coords().unwrap();
                for u in 0..n as NodeId {
                    for (v, c) in g.arcs(u) {
                        let len = dist(xy[u as usize], xy[v as usize]);
                        assert!(c >= len && c < 3.0 * len + 1e-9);
                    }
                }
            }
        }
        assert_eq!(
            augv_like(23, 3).fingerprint(),
            augv_like(23, 3).fingerprint()
        );
        assert_ne!(
            augv_like(23, 3).fingerprint(),
            augv_like(23, 4).fingerprint()
        );
        assert_eq!(augv_like(0, 3).node_count(), 0);
        assert_eq!(augv_like(1, 3).node_count(), 1);
    }

    #[test]
    fn grid_is_a_connected_four_neighbour_grid_and_deterministic() {
        for n in [1, 2, 3, 5, 16, 17, 99, 1000, 20_000] {
            let g = grid(n, 9);
            check_sound(&g, n);
            let w = ceil_sqrt(n);
            let xy = g.coords().expect("coordinates");
            for u in 0..n as NodeId {
                assert!(g.neighbors(u).len() <= 4);
                for (v, c) in g.arcs(u) {
                    // Only horizontal and vertical neighbours, one spacing apart.
                    let (u, v) = (u as usize, v as usize);
                    let (lo, hi) = (u.min(v), u.max(v));
                    assert!(hi == lo + w || (hi == lo + 1 && lo % w + 1 < w));
                    assert!((dist(xy[u], xy[v]) - GRID_SPACING).abs() < 1e-9);
                    assert!((GRID_SPACING..3.0 * 1.1 * GRID_SPACING).contains(&c));
                }
            }
            assert_eq!(g.fingerprint(), grid(n, 9).fingerprint());
        }
        // A full 10 × 10 grid has 2 · 10 · 9 edges.
        assert_eq!(grid(100, 1).arc_count(), 2 * 180);
        assert_ne!(grid(400, 1).fingerprint(), grid(400, 2).fingerprint());
        assert_eq!(grid(0, 1).node_count(), 0);
    }

    #[test]
    fn grid_terrain_is_smooth_with_rough_patches() {
        // Neighbouring cells differ little; the whole map spans easy and rough ground.
        let g = grid(10_000, 3);
        let (mut lo, mut hi, mut max_step) = (f64::INFINITY, 0.0f64, 0.0f64);
        for u in 0..10_000 {
            let costs = g.costs(u);
            for &c in costs {
                lo = lo.min(c);
                hi = hi.max(c);
            }
            for w in costs.windows(2) {
                max_step = max_step.max((w[0] - w[1]).abs());
            }
        }
        assert!(
            lo < 1.2 * GRID_SPACING && hi > 2.3 * GRID_SPACING,
            "{lo} {hi}"
        );
        assert!(max_step < 0.8 * GRID_SPACING, "{max_step}");
    }

    #[test]
    fn pinned_fingerprints() {
        // The promise of this module: a seed means the same graph forever.
        assert_eq!(road_like(500, 1).fingerprint(), PINNED[0]);
        assert_eq!(geometric(500, 4, 1).fingerprint(), PINNED[1]);
        assert_eq!(augv_like(23, 1).fingerprint(), PINNED[2]);
        assert_eq!(random_mandatory(&augv_like(23, 1), 0, 22, 12, 1), PINNED_M);
        assert_eq!(grid(500, 1).fingerprint(), PINNED_GRID);
    }

    const PINNED_GRID: u64 = 17_490_117_201_271_917_754;
    const PINNED: [u64; 3] = [
        6_855_569_728_818_702_986,
        8_733_423_153_480_409_210,
        3_429_520_910_105_470_182,
    ];
    const PINNED_M: [NodeId; 12] = [4, 16, 13, 21, 1, 18, 5, 14, 9, 10, 19, 7];

    #[test]
    fn random_mandatory_draws_distinct_non_terminals() {
        let g = augv_like(23, 1);
        for k in [0, 1, 5, 12, 20, 21, 30] {
            let m = random_mandatory(&g, 0, 22, k, 5);
            assert_eq!(m.len(), k.min(21));
            let mut s = m.clone();
            s.sort_unstable();
            s.dedup();
            assert_eq!(s.len(), m.len(), "duplicates in {m:?}");
            assert!(m.iter().all(|&u| u != 0 && u != 22 && u < 23));
            assert_eq!(m, random_mandatory(&g, 0, 22, k, 5));
        }
        assert_ne!(
            random_mandatory(&g, 0, 22, 6, 1),
            random_mandatory(&g, 0, 22, 6, 2)
        );
        // start = dest leaves n - 1 candidates.
        assert_eq!(random_mandatory(&g, 3, 3, 99, 1).len(), 22);
        assert!(random_mandatory(&GraphBuilder::new(0, false).build(), 0, 0, 3, 1).is_empty());
    }
}

/// The paper's protocol for drawing start and destination: the `fraction` (the paper:
/// 0.2) of ordered pairs `(s, t)`, `s ≠ t`, with the longest shortest paths, longest
/// first (at least one pair when any is connected).
///
/// # Complexity
/// One Dijkstra per node: O(V (V + E) log V).
pub fn far_pairs(g: &Graph, fraction: f64) -> Vec<(NodeId, NodeId)> {
    let n = g.node_count();
    let mut pairs = Vec::new();
    let mut dij = copath_framework::Dijkstra::new(n);
    for s in 0..n as NodeId {
        dij.run(g, s, &[]);
        for t in 0..n as NodeId {
            if s != t && dij.dist(t).is_finite() {
                pairs.push((dij.dist(t), s, t));
            }
        }
    }
    // Longest first; ties in a fixed order so the result is deterministic.
    pairs.sort_by(|a, b| b.0.total_cmp(&a.0).then((a.1, a.2).cmp(&(b.1, b.2))));
    let keep = ((pairs.len() as f64 * fraction.clamp(0.0, 1.0)) as usize).max(1);
    pairs.truncate(keep);
    pairs.into_iter().map(|(_, s, t)| (s, t)).collect()
}

#[cfg(test)]
mod far_pair_tests {
    use super::*;
    use copath_framework::GraphBuilder;

    #[test]
    fn keeps_the_longest_fifth() {
        // A path 0-1-2-3-4 with unit costs: 20 ordered pairs, the 4 longest are the
        // ends (distance 4) and the pairs at distance 3.
        let mut b = GraphBuilder::new(5, false);
        for i in 0..4 {
            b.add_edge(i, i + 1, 1.0).unwrap();
        }
        let p = far_pairs(&b.build(), 0.2);
        assert_eq!(p, vec![(0, 4), (4, 0), (0, 3), (1, 4)]);
    }
}

//! The closure of a hierarchy with a core: every terminal crosses the core only
//! about halfway towards its farthest fellow terminal.
//!
//! Crossing the core is what a closure on a large hierarchy costs: by Dijkstra's
//! algorithm, and a forward search that must meet every target crosses nearly all of
//! the core (some target always lies near its far side). But the closure's sources
//! are its targets, so a pair can be met in the middle, as a bidirectional search
//! meets: if terminal `i`'s forward core search has settled every core node closer
//! than `r_i`, and `j`'s backward one (on the reversed arcs) every one closer than
//! `r_j`, then every pair `i → j` whose best meet so far costs less than `r_i + r_j`
//! is exact. (Along a shortest path `i → j` through the core, take the last node `p`
//! with `d_i(p) < r_i`; `i` settled it and relaxed the arc to the next node `q`, so
//! `i` labelled `q` at its distance, and `d(q, j) ≤ L − r_i < r_j`, so `j` settled
//! `q`: the meet at `q` costs `L`. With no such `p` the path's first core node, where
//! `i`'s upward search enters the core, is `q`; with `p` the path's last core node,
//! `j`'s upward search leaves the core there.) So meets are taken at `i`'s frontier
//! (labelled, not settled) where `j` settled, and at `j`'s ways out of the core
//! where `i` settled. On a symmetric hierarchy (an undirected graph's) one search per
//! terminal serves it as source and as target, and each pair is met once.
//!
//! The radii come from three terminals whose searches cross the whole core (the
//! landmarks: the first terminal, the one farthest from it, and the one between
//! those two): their rows and columns are exact, and `d(i, l) + d(l, j)` bounds every
//! pair from above, so radii with `r_i + r_j` at least each pair's bound make every
//! pair's condition hold (half of each search's largest bound, then each lowered as
//! far as its pairs allow). The condition is checked, not assumed: searches covering
//! the pairs that fail it (floating-point rounding could make one) cross the whole
//! core again, and their rows (columns) are taken from those crossings. On the
//! 10⁶-node grid the searches settle about a third of the core each instead of
//! nearly all of it (the project's `docs/hierarchy.md`).

use rayon::prelude::*;

use super::{ContractionHierarchy, CoreSearch};
use crate::closure::{CLOCK_EVERY, NO_NODE};
use crate::graph::NodeId;
use crate::limits::LimitClock;

/// A closure row under construction: the cost to every terminal and the rank of the
/// node where that cost's paths meet.
type Row = (Vec<f64>, Vec<NodeId>);

/// Each terminal's upward search space below the core: (node, distance) by rank.
type Spaces = [Vec<(NodeId, f64)>];

/// Values grouped by core node: the group of core node `c` is `at[first[c]..first[c + 1]]`.
struct Groups<T> {
    first: Vec<usize>,
    at: Vec<T>,
}

impl<T: Copy + Default> Groups<T> {
    /// Groups `items` of (core node, value) over `size` core nodes.
    fn new(size: usize, items: &[(u32, T)]) -> Groups<T> {
        let mut first = vec![0usize; size + 1];
        for &(c, _) in items {
            first[c as usize + 1] += 1;
        }
        for c in 0..size {
            first[c + 1] += first[c];
        }
        let mut fill = first.clone();
        let mut at = vec![T::default(); items.len()];
        for &(c, v) in items {
            at[fill[c as usize]] = v;
            fill[c as usize] += 1;
        }
        Groups { first, at }
    }

    fn of(&self, c: usize) -> &[T] {
        &self.at[self.first[c]..self.first[c + 1]]
    }
}

impl CoreSearch {
    /// Dijkstra's algorithm on the core alone from `entries` (core node, distance),
    /// until every node closer than `radius` is settled. Returns the least distance
    /// left unsettled (infinite when the search ran out of nodes): every node closer
    /// than that is settled, and a label in `dist` below it is a settled node's
    /// distance. The heap then holds the frontier (labelled, not settled, at an upper
    /// bound). `None` when the clock stopped it.
    fn across(
        &mut self,
        (first, arc): (&[u32], &[[u32; 3]]),
        entries: &[(u32, f64)],
        radius: f64,
        clock: &LimitClock,
    ) -> Option<f64> {
        self.reset(false);
        for &(c, d) in entries {
            if d < self.dist[c as usize] {
                self.lower(c, d);
            }
        }
        let mut pops = 0u32;
        loop {
            let Some(&(key, _)) = self.heap.first() else {
                return Some(f64::INFINITY);
            };
            if key > radius {
                return Some(key);
            }
            let (d, c) = self.pop()?;
            pops = pops.wrapping_add(1);
            if pops.is_multiple_of(CLOCK_EVERY) && clock.time_up() {
                return None;
            }
            let (a, b) = (first[c as usize] as usize, first[c as usize + 1] as usize);
            for &[v, lo, hi] in &arc[a..b] {
                let dv = d + f64::from_bits(u64::from(lo) | u64::from(hi) << 32);
                if dv < self.dist[v as usize] {
                    self.lower(v, dv);
                }
            }
        }
    }
}

impl ContractionHierarchy {
    /// The closure of the terminals (ranks) on a hierarchy with a core, as rows of
    /// costs and meeting nodes (ranks; the diagonal left to the caller). `forward`
    /// and `backward` are the terminals' whole upward searches (stopping at the core;
    /// the same on a symmetric hierarchy), `first`/`buckets` the backward ones
    /// grouped by node as in [`ContractionHierarchy::many_to_many`]. `None` when
    /// `clock`'s time ran out.
    ///
    /// On a directed hierarchy each terminal crosses the core twice, forward (as a
    /// source) and backward on the reversed arcs (as a target), each with its own
    /// radius, and a pair `i → j` is met between `i`'s forward and `j`'s backward
    /// crossing; on a symmetric one a single crossing serves both, and each pair is
    /// met once.
    pub(super) fn closure_halfway(
        &self,
        (forward, backward): (&Spaces, &Spaces),
        (first, buckets): (&[u32], &[(u32, f64)]),
        radius_scale: f64,
        clock: &LimitClock,
    ) -> Option<Vec<Row>> {
        let t = forward.len();
        let core = &self.core;
        let size = core.size();
        let core_start = self.core_start;
        let symmetric = self.symmetric;
        // Meets below the core and at core nodes both upward searches reach.
        let mut rows: Vec<Row> = forward
            .par_iter()
            .map(|sp| {
                let mut row = (vec![f64::INFINITY; t], vec![NO_NODE; t]);
                for &(x, d) in sp {
                    let x_ = x as usize;
                    for &(j, dj) in &buckets[first[x_] as usize..first[x_ + 1] as usize] {
                        better(&mut row, j as usize, d + dj, x);
                    }
                }
                row
            })
            .collect();
        // Each terminal's ways into the core as a source (`starts`) and out of it as
        // a target (`ends`), (core node, distance), and all of them grouped by core
        // node as (terminal, distance).
        let in_core = |spaces: &Spaces| -> Vec<Vec<(u32, f64)>> {
            spaces
                .iter()
                .map(|sp| {
                    sp.iter()
                        .filter(|&&(x, _)| x >= core_start)
                        .map(|&(x, d)| (core.local[(x - core_start) as usize], d))
                        .collect()
                })
                .collect()
        };
        let ends = in_core(backward);
        let starts = if symmetric {
            ends.clone()
        } else {
            in_core(forward)
        };
        let group = |e: &[Vec<(u32, f64)>]| {
            let mut by_core = Vec::new();
            for (j, e) in e.iter().enumerate() {
                #[allow(clippy::cast_possible_truncation)]
                by_core.extend(e.iter().map(|&(c, d)| (c, (j as u32, d))));
            }
            Groups::new(size, &by_core)
        };
        let exits = group(&ends);
        let entrances = if symmetric {
            None
        } else {
            Some(group(&starts))
        };
        // The crossings: search `k < t` is terminal k's forward one; on a directed
        // hierarchy `t + k` is its backward one (on a symmetric one, the same).
        let searches = if symmetric { t } else { 2 * t };
        let fwd = |i: usize| i;
        let bwd = |j: usize| if symmetric { j } else { t + j };
        let source = |k: usize| -> (&[(u32, f64)], bool) {
            if k < t {
                (&starts[k], true)
            } else {
                (&ends[k - t], false)
            }
        };
        // A whole crossing: its terminal's row (forward) or column (backward)
        // exactly, from the distances to every terminal's ways out of (into) the core.
        let whole = |search: &mut CoreSearch, k: usize, rows: &mut [Row]| -> Option<()> {
            let (from, ahead) = source(k);
            search.across(core.arcs(ahead), from, f64::INFINITY, clock)?;
            for (c, &d) in search.dist.iter().enumerate().filter(|x| x.1.is_finite()) {
                let x = core.rank[c];
                if ahead {
                    for &(j, dj) in exits.of(c) {
                        better(&mut rows[k], j as usize, d + dj, x);
                    }
                } else if let Some(entrances) = &entrances {
                    for &(i, di) in entrances.of(c) {
                        better(&mut rows[i as usize], k - t, di + d, x);
                    }
                }
            }
            Some(())
        };
        let mut search = CoreSearch::new(core);
        // Landmarks, crossing the whole core both ways: terminal 0, the one farthest
        // from it, and the one between those two.
        let mut landmarks: Vec<usize> = Vec::with_capacity(3);
        let mut add = |l: usize, rows: &mut [Row], landmarks: &mut Vec<usize>| -> Option<()> {
            landmarks.push(l);
            whole(&mut search, fwd(l), rows)?;
            if !symmetric {
                whole(&mut search, bwd(l), rows)?;
            }
            Some(())
        };
        // The terminal of least or largest finite key.
        let pick = |key: &dyn Fn(usize) -> f64, largest: bool| -> Option<usize> {
            (0..t).filter(|&j| key(j).is_finite()).max_by(|&a, &b| {
                let o = key(a).total_cmp(&key(b));
                if largest { o } else { o.reverse() }
            })
        };
        // The cost from terminal i to landmark l: its column on a directed
        // hierarchy (its backward crossing), its row on a symmetric one.
        let to = |rows: &[Row], i: usize, l: usize| {
            if symmetric {
                rows[l].0[i]
            } else {
                rows[i].0[l]
            }
        };
        // Both ways between a landmark and a terminal (the larger).
        let apart = |rows: &[Row], l: usize, j: usize| rows[l].0[j].max(to(rows, j, l));
        if t > 0 {
            add(0, &mut rows, &mut landmarks)?;
            let far = pick(&|j| apart(&rows, 0, j), true).filter(|&b| b != 0);
            if let Some(b) = far {
                add(b, &mut rows, &mut landmarks)?;
                let mid = pick(&|j| apart(&rows, 0, j).max(apart(&rows, b, j)), false)
                    .filter(|c| !landmarks.contains(c));
                if let Some(c) = mid {
                    add(c, &mut rows, &mut landmarks)?;
                }
            }
        }
        let is_landmark = |i: usize| landmarks.contains(&i);
        // Radii: any with r(fwd i) + r(bwd j) ≥ bound(i, j) for every pair will do.
        // First half of each search's largest bound; then, largest first, each
        // lowered to the least its pairs allow given the others' (the pairs stay
        // covered, and a central terminal whose partners reach far need hardly search
        // at all).
        let others: Vec<usize> = (0..t).filter(|&i| !is_landmark(i)).collect();
        let m = others.len();
        let bounds: Vec<f64> = others
            .iter()
            .flat_map(|&i| others.iter().map(move |&j| (i, j)))
            .map(|(i, j)| {
                if i == j {
                    0.0
                } else {
                    landmarks
                        .iter()
                        .map(|&l| to(&rows, i, l) + rows[l].0[j])
                        .fold(rows[i].0[j], f64::min)
                }
            })
            .collect();
        // The radii of the others' searches: forward (as a) at `a`, backward at
        // `m + a` on a directed hierarchy; the pairs (a, b) each bounds.
        let slot_b = |b: usize| if symmetric { b } else { m + b };
        let mut r = vec![0.0f64; if symmetric { m } else { 2 * m }];
        for a in 0..m {
            for b in (0..m).filter(|&b| b != a) {
                let half = bounds[a * m + b] / 2.0;
                r[a] = r[a].max(half);
                r[slot_b(b)] = r[slot_b(b)].max(half);
            }
        }
        let mut by_size: Vec<usize> = (0..r.len()).collect();
        by_size.sort_by(|&x, &y| r[y].total_cmp(&r[x]));
        for &k in &by_size {
            let mut need = 0.0f64;
            if symmetric || k < m {
                // k is a's forward search: the pairs (a, b) against b's backward one.
                let a = k;
                for b in (0..m).filter(|&b| b != a) {
                    need = need.max(bounds[a * m + b] - r[slot_b(b)]);
                }
            }
            if symmetric || k >= m {
                // k is b's backward search: the pairs (a, b) against a's forward one.
                let b = if symmetric { k } else { k - m };
                for a in (0..m).filter(|&a| a != b) {
                    need = need.max(bounds[a * m + b] - r[a]);
                }
            }
            r[k] = need;
        }
        let mut radius = vec![f64::INFINITY; searches];
        for (a, &i) in others.iter().enumerate() {
            radius[fwd(i)] = r[a] * radius_scale;
            radius[bwd(i)] = r[slot_b(a)] * radius_scale;
        }
        // Each other search's crossing: its labels (a dense row over the core), its
        // frontier and its reach.
        let crossed: Vec<Crossing> = (0..searches)
            .into_par_iter()
            .map_init(
                || CoreSearch::new(core),
                |s, k| {
                    let i = if k < t { k } else { k - t };
                    if is_landmark(i) {
                        return Some(Crossing {
                            dist: Vec::new(),
                            frontier: Vec::new(),
                            reach: f64::INFINITY,
                        });
                    }
                    let (from, ahead) = source(k);
                    let reach = s.across(core.arcs(ahead), from, radius[k], clock)?;
                    Some(Crossing {
                        frontier: s.heap.iter().map(|&(d, c)| (c, d)).collect(),
                        dist: std::mem::replace(&mut s.dist, vec![f64::INFINITY; size]),
                        reach,
                    })
                },
            )
            .collect::<Option<_>>()?;
        // Meets in the core of each pair i → j (on a symmetric hierarchy each pair
        // once, for its lower-numbered terminal), at the two places the argument
        // above needs: i's forward frontier where j's backward crossing settled, and
        // j's ways out of the core where i's forward crossing settled.
        rows.par_iter_mut()
            .enumerate()
            .filter(|(i, _)| !is_landmark(*i))
            .for_each(|(i, row)| {
                let mine = &crossed[fwd(i)];
                let partners = if symmetric { i + 1 } else { 0 };
                for j in (partners..t).filter(|&j| j != i && !is_landmark(j)) {
                    let theirs = &crossed[bwd(j)];
                    for &(c, d) in &mine.frontier {
                        let dj = theirs.dist[c as usize];
                        if dj < theirs.reach {
                            better(row, j, d + dj, core.rank[c as usize]);
                        }
                    }
                    for &(c, dj) in &ends[j] {
                        let d = mine.dist[c as usize];
                        if d < mine.reach {
                            better(row, j, d + dj, core.rank[c as usize]);
                        }
                    }
                }
            });
        if symmetric {
            for i in 0..t {
                for j in i + 1..t {
                    if !is_landmark(i) && !is_landmark(j) {
                        let (c, m) = (rows[i].0[j], rows[i].1[j]);
                        better(&mut rows[j], i, c, m);
                    }
                }
            }
        }
        // The check; searches covering the pairs that fail it cross the whole core.
        // A search that ran out of nodes labelled every core node it can reach, so
        // its pairs are exact whatever the other's radius.
        let reach = |k: usize| crossed[k].reach;
        let proven = |i: usize, j: usize| {
            let (a, b) = (reach(fwd(i)), reach(bwd(j)));
            rows[i].0[j] < a + b || a.is_infinite() || b.is_infinite()
        };
        let mut failing: Vec<(usize, usize)> = (0..t)
            .flat_map(|i| (0..t).map(move |j| (i, j)))
            .filter(|&(i, j)| i != j && (!symmetric || i < j) && !proven(i, j))
            .map(|(i, j)| (fwd(i), bwd(j)))
            .collect();
        // Greedily: the search in most of the failing pairs left.
        let mut again = Vec::new();
        while !failing.is_empty() {
            let mut count = vec![0usize; searches];
            for &(a, b) in &failing {
                count[a] += 1;
                count[b] += 1;
            }
            let k = (0..searches).max_by_key(|&k| count[k]).unwrap_or(0);
            again.push(k);
            failing.retain(|&(a, b)| a != k && b != k);
        }
        for &k in &again {
            whole(&mut search, k, &mut rows)?;
        }
        // Exact rows (the landmarks' and the re-crossed forward searches') and exact
        // columns (the backward ones') replace what the others found.
        let exact_rows: Vec<usize> = landmarks
            .iter()
            .copied()
            .chain(again.iter().filter(|&&k| k < t).copied())
            .collect();
        if symmetric {
            for &i in &exact_rows {
                for j in 0..t {
                    let (c, m) = (rows[i].0[j], rows[i].1[j]);
                    rows[j].0[i] = c;
                    rows[j].1[i] = m;
                }
            }
        }
        Some(rows)
    }
}

/// What a terminal's core search left: its labels as a dense row over the core, the
/// frontier (core node, label), and its reach (every core node closer is settled).
struct Crossing {
    dist: Vec<f64>,
    frontier: Vec<(u32, f64)>,
    reach: f64,
}

/// Lowers `row`'s cost to terminal `j` to `c`, met at `x`, when `c` is cheaper.
#[inline]
fn better(row: &mut Row, j: usize, c: f64, x: NodeId) {
    if c < row.0[j] {
        row.0[j] = c;
        row.1[j] = x;
    }
}

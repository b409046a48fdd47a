//! The closure of a symmetric hierarchy with a core: every terminal crosses the
//! core only about halfway towards its farthest fellow terminal.
//!
//! Crossing the core is what a closure on a large hierarchy costs: by Dijkstra's
//! algorithm, and a forward search that must meet every target crosses nearly all of
//! the core (some target always lies near its far side). On a symmetric hierarchy
//! the search from a terminal serves it as source and as target alike, so a pair
//! can be met in the middle, as a bidirectional search meets: if terminal `i`'s core
//! search has settled every core node closer than `r_i`, and `j`'s every one closer
//! than `r_j`, then every pair whose best meet so far costs less than `r_i + r_j` is
//! exact. (Along a shortest path `i → j` through the core, take the last node `p`
//! with `d_i(p) < r_i`; `i` settled it and relaxed the arc to the next node `q`, so
//! `i` labelled `q` at its distance, and `d_j(q) ≤ L − r_i < r_j`, so `j` settled
//! `q`: the meet at `q` costs `L`. With no such `p`, `q` is the path's first core
//! node, where `i`'s upward search enters the core: `i` labelled it there, and it stays
//! in `i`'s heap unsettled. With `p` the path's last core node, `j`'s upward search
//! leaves the core at `p`.) So meets are taken at `i`'s frontier (labelled, not
//! settled) where `j` settled, and at `j`'s ways out of the core where `i` settled;
//! one of the two orders of each pair suffices.
//!
//! The radii come from three terminals whose searches cross the whole core (the
//! landmarks: the first terminal, the one farthest from it, and the one between
//! those two): their rows are exact, and `d(i, l) + d(l, j)` bounds every pair from
//! above, so radii with `r_i + r_j` at least each pair's bound make every pair's
//! condition hold (half of each terminal's largest bound, then each lowered as far
//! as its pairs allow). The condition is checked, not assumed: a terminal with a pair
//! that fails it (floating-point rounding could make one) crosses the whole core
//! again and its row is taken from that search. On the 10⁶-node grid the searches
//! settle about a third of the core each instead of nearly all of it (the project's
//! `docs/hierarchy.md`).
//!
//! Memory: each terminal's labels are kept as a dense row over the core until the
//! meets are taken, 8 bytes a core node (40 MB for 102 terminals on the 10⁶-node
//! grid's core of 49 853 nodes, 48 MB on the 10⁷-node road-like graph's); beyond
//! 2 GiB of rows (`HALFWAY_MAX_CELLS`) a closure takes the whole crossings instead.

use rayon::prelude::*;

use super::{ContractionHierarchy, Core, CoreSearch};
use crate::closure::{CLOCK_EVERY, NO_NODE};
use crate::graph::NodeId;
use crate::limits::LimitClock;

/// A closure row under construction: the cost to every terminal and the rank of the
/// node where that cost's paths meet.
type Row = (Vec<f64>, Vec<NodeId>);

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
        core: &Core,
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
            let (a, b) = (
                core.first[c as usize] as usize,
                core.first[c as usize + 1] as usize,
            );
            for &[v, lo, hi] in &core.arc[a..b] {
                let dv = d + f64::from_bits(u64::from(lo) | u64::from(hi) << 32);
                if dv < self.dist[v as usize] {
                    self.lower(v, dv);
                }
            }
        }
    }
}

impl ContractionHierarchy {
    /// The closure of the terminals `terms` (ranks) on a symmetric hierarchy with a
    /// core, as rows of costs and meeting nodes (ranks; the diagonal left to the
    /// caller). `spaces` are the terminals' whole upward searches (stopping at the
    /// core), `first`/`buckets` those spaces grouped by node as in
    /// [`ContractionHierarchy::many_to_many`]. `None` when `clock`'s time ran out.
    pub(super) fn closure_halfway(
        &self,
        spaces: &[Vec<(NodeId, f64)>],
        (first, buckets): (&[u32], &[(u32, f64)]),
        radius_scale: f64,
        clock: &LimitClock,
    ) -> Option<Vec<Row>> {
        let t = spaces.len();
        let core = &self.core;
        let size = core.size();
        let core_start = self.core_start;
        // Meets below the core and at core nodes two upward searches both reach.
        let mut rows: Vec<Row> = spaces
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
        // Each terminal's ways into the core (core node, distance), and all of them
        // grouped by core node as (terminal, distance).
        let entries: Vec<Vec<(u32, f64)>> = spaces
            .iter()
            .map(|sp| {
                sp.iter()
                    .filter(|&&(x, _)| x >= core_start)
                    .map(|&(x, d)| (core.local[(x - core_start) as usize], d))
                    .collect()
            })
            .collect();
        let mut by_core = Vec::new();
        for (j, e) in entries.iter().enumerate() {
            #[allow(clippy::cast_possible_truncation)]
            by_core.extend(e.iter().map(|&(c, d)| (c, (j as u32, d))));
        }
        let exits = Groups::new(size, &by_core);
        drop(by_core);
        // A whole crossing from terminal i: its row exactly, from the distances to
        // every terminal's ways out of the core.
        let whole = |search: &mut CoreSearch, i: usize, row: &mut Row| -> Option<()> {
            search.across(core, &entries[i], f64::INFINITY, clock)?;
            for (c, &d) in search.dist.iter().enumerate() {
                if d.is_finite() {
                    for &(j, dj) in exits.of(c) {
                        better(row, j as usize, d + dj, core.rank[c]);
                    }
                }
            }
            Some(())
        };
        let mut search = CoreSearch::new(core);
        let mut landmarks: Vec<usize> = Vec::with_capacity(3);
        // The terminal of least or largest finite key.
        let pick = |key: &dyn Fn(usize) -> f64, largest: bool| -> Option<usize> {
            (0..t).filter(|&j| key(j).is_finite()).max_by(|&a, &b| {
                let o = key(a).total_cmp(&key(b));
                if largest { o } else { o.reverse() }
            })
        };
        if t > 0 {
            landmarks.push(0);
            whole(&mut search, 0, &mut rows[0])?;
            let far = pick(&|j| rows[0].0[j], true).filter(|&b| b != 0);
            if let Some(b) = far {
                landmarks.push(b);
                whole(&mut search, b, &mut rows[b])?;
                let mid = pick(
                    &|j| {
                        if landmarks.contains(&j) {
                            f64::INFINITY
                        } else {
                            rows[0].0[j].max(rows[b].0[j])
                        }
                    },
                    false,
                );
                if let Some(c) = mid {
                    landmarks.push(c);
                    whole(&mut search, c, &mut rows[c])?;
                }
            }
        }
        let is_landmark = |i: usize| landmarks.contains(&i);
        // Terminals a landmark's exact row shows apart (one reached, the other not):
        // their pair is exactly unreachable, and it must not make the radii infinite.
        let reached: Vec<Vec<bool>> = landmarks
            .iter()
            .map(|&l| rows[l].0.iter().map(|c| c.is_finite()).collect())
            .collect();
        let apart = |i: usize, j: usize| reached.iter().any(|r| r[i] != r[j]);
        // Radii: any with r_i + r_j ≥ bound(i, j) for every pair will do. First half
        // of each terminal's largest bound; then, largest first, each lowered to the
        // least its pairs allow given the others' (the pairs stay covered, and a
        // central terminal whose partners reach far need hardly search at all).
        let bound = |i: usize, j: usize| {
            landmarks
                .iter()
                .map(|&l| rows[l].0[i] + rows[l].0[j])
                .fold(rows[i].0[j], f64::min)
        };
        let others: Vec<usize> = (0..t).filter(|&i| !is_landmark(i)).collect();
        let bounds: Vec<f64> = others
            .iter()
            .flat_map(|&i| others.iter().map(move |&j| (i, j)))
            .map(|(i, j)| {
                if i == j || apart(i, j) {
                    0.0
                } else {
                    bound(i, j)
                }
            })
            .collect();
        let m = others.len();
        let mut r: Vec<f64> = (0..m)
            .map(|a| {
                bounds[a * m..(a + 1) * m]
                    .iter()
                    .fold(0.0f64, |x, &y| x.max(y))
                    / 2.0
            })
            .collect();
        let mut by_size: Vec<usize> = (0..m).collect();
        by_size.sort_by(|&a, &b| r[b].total_cmp(&r[a]));
        for &a in &by_size {
            r[a] = (0..m)
                .filter(|&b| b != a)
                .map(|b| bounds[a * m + b] - r[b])
                .fold(0.0f64, f64::max);
        }
        let mut radius = vec![f64::INFINITY; t];
        for (a, &i) in others.iter().enumerate() {
            radius[i] = if r[a].is_finite() {
                r[a] * radius_scale
            } else {
                f64::INFINITY
            };
        }
        // Each other terminal's crossing: its labels (a dense row over the core),
        // its frontier and its reach.
        let crossed: Vec<Crossing> = (0..t)
            .into_par_iter()
            .map_init(
                || CoreSearch::new(core),
                |s, i| {
                    if is_landmark(i) {
                        return Some(Crossing {
                            dist: Vec::new(),
                            frontier: Vec::new(),
                            reach: f64::INFINITY,
                        });
                    }
                    let reach = s.across(core, &entries[i], radius[i], clock)?;
                    Some(Crossing {
                        frontier: s.heap.iter().map(|&(d, c)| (c, d)).collect(),
                        dist: std::mem::replace(&mut s.dist, vec![f64::INFINITY; size]),
                        reach,
                    })
                },
            )
            .collect::<Option<_>>()?;
        // Meets in the core, each pair {i, j} once, for its lower-numbered terminal
        // i, at the two places the argument above needs: i's frontier where j
        // settled, and j's ways out of the core where i settled.
        rows.par_iter_mut()
            .enumerate()
            .filter(|(i, _)| !is_landmark(*i))
            .try_for_each(|(i, row)| {
                if clock.time_up() {
                    return None;
                }
                let mine = &crossed[i];
                for j in (i + 1..t).filter(|&j| !is_landmark(j)) {
                    let theirs = &crossed[j];
                    for &(c, d) in &mine.frontier {
                        let dj = theirs.dist[c as usize];
                        if dj < theirs.reach {
                            better(row, j, d + dj, core.rank[c as usize]);
                        }
                    }
                    for &(c, dj) in &entries[j] {
                        let d = mine.dist[c as usize];
                        if d < mine.reach {
                            better(row, j, d + dj, core.rank[c as usize]);
                        }
                    }
                }
                Some(())
            })?;
        // rows[i][j] started from rows[j][i] (the meets below the core are the same
        // both ways) and can only have fallen: it is the pair's value both ways.
        for i in 0..t {
            for j in i + 1..t {
                if !is_landmark(i) && !is_landmark(j) {
                    rows[j].0[i] = rows[i].0[j];
                    rows[j].1[i] = rows[i].1[j];
                }
            }
        }
        // The check; a terminal with a pair it does not prove crosses the whole core.
        // A search that ran out of nodes labelled every core node it can reach, so
        // its pairs are exact whatever the other's radius.
        let reach = |i: usize| crossed[i].reach;
        let proven = |i: usize, j: usize| {
            rows[i].0[j] < reach(i) + reach(j)
                || reach(i).is_infinite()
                || reach(j).is_infinite()
                || apart(i, j)
        };
        let mut failing: Vec<(usize, usize)> = (0..t)
            .flat_map(|i| (i + 1..t).map(move |j| (i, j)))
            .filter(|&(i, j)| !proven(i, j))
            .collect();
        // Re-cross a few terminals that cover every failing pair: greedily, the one
        // in most of the pairs left.
        let mut unproven = Vec::new();
        while !failing.is_empty() {
            let mut count = vec![0usize; t];
            for &(i, j) in &failing {
                count[i] += 1;
                count[j] += 1;
            }
            let pick = (0..t).max_by_key(|&i| count[i]).unwrap_or(0);
            unproven.push(pick);
            failing.retain(|&(i, j)| i != pick && j != pick);
        }
        for &i in &unproven {
            whole(&mut search, i, &mut rows[i])?;
        }
        // Exact rows (landmarks, the re-crossed) give their columns too.
        for i in landmarks.iter().chain(&unproven).copied() {
            for j in 0..t {
                let (c, m) = (rows[i].0[j], rows[i].1[j]);
                rows[j].0[i] = c;
                rows[j].1[i] = m;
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

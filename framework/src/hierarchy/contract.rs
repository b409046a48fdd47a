//! Node ordering and contraction: the preprocessing of a [`ContractionHierarchy`].
//!
//! Nodes are contracted in rounds. Each round takes the remaining nodes whose
//! priority is below that of all their remaining neighbours (an independent set, ties
//! broken by a hash of the id), keeps the cheapest fifth of them, finds their
//! shortcuts in parallel and applies them. Priorities are updated lazily: a node whose
//! neighbour was contracted is marked dirty and re-estimated only when it next stands
//! as a local minimum (re-estimating every neighbour after each round cost five times
//! the witness searches for no better hierarchy).
//!
//! A node's priority adds three terms:
//! - its *level*, one more than the highest level of a contracted neighbour (the depth
//!   of the search space below it: keeps the hierarchy shallow and spreads the
//!   contraction evenly over the graph);
//! - the *edge quotient*, shortcuts added over arcs removed;
//! - the *hop quotient*, original arcs the added shortcuts stand for over those of the
//!   removed arcs (penalises long shortcuts, so the top stays sparse).
//!
//! Measured on a generated 20 000-node grid (`examples/closure_scale.rs`, arcs with
//! shortcuts; fewer is better): these terms 341 k; with the deleted-neighbours term
//! added 658 k; edge difference + deleted neighbours + level instead 389 k; without
//! the hop quotient 394 k; all local minima per round instead of the cheapest fifth
//! 345 k. A nested-dissection order from the coordinates (median splits, separators
//! last) gave 589 k, and 4.5 M against 2.4 M on 10⁵ nodes, with slower closures:
//! dropped.
//!
//! Witness searches are Dijkstra searches from each in-neighbour that avoid the node
//! being contracted and every node of its round (so two nodes of a round never rely on
//! each other's paths as witnesses: with equal costs each could otherwise witness the
//! other and both shortcuts be lost). A search stops as soon as every target is reached
//! at most as dearly as its shortcut, when the next node is dearer than the dearest
//! target still open, or after [`CONTRACT`]'s settled nodes or scanned arcs (a cheaper
//! [`SIMULATE`] while priorities are estimated). A search cut short only adds a
//! superfluous shortcut, never a wrong distance. Larger limits than [`CONTRACT`]'s
//! gave no fewer arcs; smaller ones more arcs and slower contraction overall.
//!
//! On a graph whose every arc has its reverse at the same cost, each shortcut is added
//! both ways, so the hierarchy is symmetric and the closure needs half the searches.
//!
//! Contraction stops once the remaining graph has more than a given number of arcs
//! per node on average (`CORE_DEGREE` of the parent module): the nodes left are the
//! core, kept with all their arcs. Grids get there with about 4 % of their nodes
//! left, road-like graphs of 10⁶ nodes with 0.5 %; contracting that dense remainder
//! would cost most of the preprocessing (98 s against 30 s on a 10⁵-node grid, 10–15
//! min against 39 s on a 10⁶-node road-like graph, hours on a 10⁶-node grid) for
//! closures no faster (the project's docs/hierarchy.md).
//!
//! [`ContractionHierarchy`]: super::ContractionHierarchy
//!
//! ## References
//! - R. Geisberger, P. Sanders, D. Schultes, D. Delling, "Contraction Hierarchies:
//!   Faster and Simpler Hierarchical Routing in Road Networks", WEA 2008 (lazy
//!   priorities, edge difference, deleted neighbours, limited witness searches).
//! - C. Vetter, "Parallel Time-Dependent Contraction Hierarchies", 2009 (contraction
//!   of independent node sets).
//! - J. Dibbelt, B. Strasser, D. Wagner, "Customizable Contraction Hierarchies", 2014
//!   (the level and hop-count terms, as in their `RoutingKit` ordering).

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use rayon::prelude::*;

use super::pool::Pool;
use crate::closure::NO_NODE;
use crate::graph::{Graph, NodeId};

/// An arc of the graph being contracted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Link {
    /// The other end.
    pub other: NodeId,
    /// The contracted node a shortcut skips ([`NO_NODE`] for an original arc).
    pub mid: NodeId,
    pub cost: f64,
    /// How many original arcs this arc stands for.
    hops: u32,
}

/// A shortcut `from → to` over `mid`.
#[derive(Debug, Clone, Copy)]
struct Shortcut {
    from: NodeId,
    to: NodeId,
    cost: f64,
    hops: u32,
}

/// What a witness search may do before it gives up (and its pair gets a shortcut).
#[derive(Debug, Clone, Copy)]
struct Limits {
    settled: u32,
    scanned: u32,
}

/// The limits of a witness search while a priority is estimated.
const SIMULATE: Limits = Limits {
    settled: 50,
    scanned: 1_000,
};
/// The limits of a witness search while a node is contracted.
const CONTRACT: Limits = Limits {
    settled: 500,
    scanned: 10_000,
};
/// A round contracts the local minima whose priority is among the lowest
/// `1 / BATCH_SHARE` of them.
const BATCH_SHARE: usize = 5;

/// The outcome of contraction: ranks, and each node's arcs to higher-ranked nodes at
/// the time it was contracted (`up` out-arcs, `down` in-arcs). The nodes ranked from
/// `core_start` on were left uncontracted (the core): their `up` and `down` arcs are
/// all their arcs to and from other core nodes, whatever the ranks.
pub(super) struct Contracted {
    pub rank: Vec<u32>,
    pub up: Vec<Vec<Link>>,
    pub down: Vec<Vec<Link>>,
    pub core_start: u32,
}

/// The remaining graph: per-node out- and in-arcs among uncontracted nodes, at most
/// one arc per ordered pair (the cheapest).
struct Remaining {
    out: Vec<Vec<Link>>,
    inn: Vec<Vec<Link>>,
}

/// Reusable buffers of one witness search.
#[derive(Debug)]
struct Witness {
    dist: Vec<f64>,
    touched: Vec<NodeId>,
    heap: BinaryHeap<Reverse<u128>>,
    /// `target[x] == stamp` marks the targets of the current search.
    target: Vec<u32>,
    /// The candidate (shortcut) cost of each target.
    cand: Vec<f64>,
    stamp: u32,
    /// The out-arcs of the node being contracted, dearest first.
    order: Vec<(f64, NodeId, u32)>,
}

#[inline]
fn entry(dist: f64, node: NodeId) -> u128 {
    u128::from(dist.to_bits()) << 32 | u128::from(node)
}

impl Witness {
    fn new(n: usize) -> Witness {
        Witness {
            dist: vec![f64::INFINITY; n],
            touched: Vec::new(),
            heap: BinaryHeap::new(),
            target: vec![0; n],
            cand: vec![0.0; n],
            stamp: 0,
            order: Vec::new(),
        }
    }

    fn next_stamp(&mut self) -> u32 {
        self.stamp = self.stamp.wrapping_add(1);
        if self.stamp == 0 {
            self.target.fill(0);
            self.stamp = 1;
        }
        self.stamp
    }

    /// Appends to `found` the shortcuts that contracting `v` needs: one for each
    /// in-arc `u → v` and out-arc `v → x` whose path has no witness at most as cheap
    /// that avoids `v` and every `busy` node.
    fn shortcuts(
        &mut self,
        g: &Remaining,
        v: NodeId,
        busy: &[bool],
        limits: Limits,
        found: &mut Vec<Shortcut>,
    ) {
        let (ins, outs) = (&g.inn[v as usize], &g.out[v as usize]);
        if ins.is_empty() || outs.is_empty() {
            return;
        }
        // Targets dearest first: the search bound is that of the dearest target not
        // yet witnessed.
        let mut order = std::mem::take(&mut self.order);
        order.clear();
        order.extend(outs.iter().map(|b| (b.cost, b.other, b.hops)));
        order.sort_unstable_by(|a, b| b.0.total_cmp(&a.0));
        for a in ins {
            let u = a.other;
            let stamp = self.next_stamp();
            let mut left = 0u32;
            for &(w2, x, _) in &order {
                if x != u {
                    self.target[x as usize] = stamp;
                    self.cand[x as usize] = a.cost + w2;
                    left += 1;
                }
            }
            if left > 0 {
                self.search(g, u, v, busy, a.cost, &order, left, limits);
            }
            for &(w2, x, hops) in &order {
                let c = a.cost + w2;
                if x != u && self.dist[x as usize] > c {
                    found.push(Shortcut {
                        from: u,
                        to: x,
                        cost: c,
                        hops: a.hops.saturating_add(hops),
                    });
                }
            }
        }
        self.order = order;
    }

    /// Dijkstra from `u` avoiding `v` and `busy` nodes until each of the `left`
    /// marked targets is reached at most as dearly as its candidate cost, no target
    /// can be any more, or a limit is reached. `order` lists `v`'s out-arcs dearest
    /// first; `w1` is the cost of `u → v`.
    #[allow(clippy::too_many_arguments)]
    fn search(
        &mut self,
        g: &Remaining,
        u: NodeId,
        v: NodeId,
        busy: &[bool],
        w1: f64,
        order: &[(f64, NodeId, u32)],
        mut left: u32,
        limits: Limits,
    ) {
        for &x in &self.touched {
            self.dist[x as usize] = f64::INFINITY;
        }
        self.touched.clear();
        self.heap.clear();
        self.dist[u as usize] = 0.0;
        self.touched.push(u);
        self.heap.push(Reverse(entry(0.0, u)));
        let stamp = self.stamp;
        let mut top = 0;
        let (mut settled, mut scanned) = (0u32, 0u32);
        while let Some(Reverse(e)) = self.heap.pop() {
            #[allow(clippy::cast_possible_truncation)]
            let (d, y) = (f64::from_bits((e >> 32) as u64), e as NodeId);
            if d.to_bits() != self.dist[y as usize].to_bits() {
                continue;
            }
            while self.target[order[top].1 as usize] != stamp {
                top += 1;
            }
            let bound = w1 + order[top].0;
            if d > bound {
                break;
            }
            settled += 1;
            let arcs = &g.out[y as usize];
            #[allow(clippy::cast_possible_truncation)]
            {
                scanned = scanned.saturating_add(arcs.len() as u32);
            }
            if settled > limits.settled || scanned > limits.scanned {
                break;
            }
            for l in arcs {
                let z = l.other;
                let zi = z as usize;
                let nd = d + l.cost;
                if z == v || nd > bound || busy[zi] || nd >= self.dist[zi] {
                    continue;
                }
                if self.dist[zi].is_infinite() {
                    self.touched.push(z);
                }
                self.dist[zi] = nd;
                self.heap.push(Reverse(entry(nd, z)));
                if self.target[zi] == stamp && nd <= self.cand[zi] {
                    // Witnessed.
                    self.target[zi] = 0;
                    left -= 1;
                    if left == 0 {
                        return;
                    }
                }
            }
        }
    }
}

/// The shortcut terms of `v`'s priority in the remaining graph: the edge quotient
/// and the hop quotient.
#[allow(clippy::cast_precision_loss)]
fn quotients(
    g: &Remaining,
    w: &mut Witness,
    busy: &[bool],
    v: NodeId,
    scratch: &mut Vec<Shortcut>,
) -> f64 {
    scratch.clear();
    w.shortcuts(g, v, busy, SIMULATE, scratch);
    let (ins, outs) = (&g.inn[v as usize], &g.out[v as usize]);
    let removed = (ins.len() + outs.len()) as f64;
    let removed_hops: u64 = ins.iter().chain(outs).map(|l| u64::from(l.hops)).sum();
    let added_hops: u64 = scratch.iter().map(|s| u64::from(s.hops)).sum();
    scratch.len() as f64 / removed.max(1.0) + added_hops as f64 / (removed_hops as f64).max(1.0)
}

/// A fixed pseudo-random order of the nodes: breaks ties between equal priorities so
/// that a round's nodes are independent.
#[inline]
fn tie(v: NodeId) -> u64 {
    let mut z = u64::from(v).wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Contracts the nodes of `g` until the remaining graph has more than
/// `core_degree` arcs per node on average; the nodes left form the core.
pub(super) fn contract(g: &Graph, core_degree: f64) -> Contracted {
    let mut st = State::new(g, core_degree);
    st.greedy();
    Contracted {
        core_start: st.core_start,
        rank: st.rank,
        up: st.up,
        down: st.down,
    }
}

/// The contraction in progress.
struct State {
    rem: Remaining,
    pool: Pool<'static, Witness>,
    /// Nodes of the round being contracted.
    busy: Vec<bool>,
    rank: Vec<u32>,
    next_rank: u32,
    up: Vec<Vec<Link>>,
    down: Vec<Vec<Link>>,
    /// Scratch of [`merge`].
    pos: Vec<u32>,
    /// Whether every arc has its reverse at the same cost.
    symmetric: bool,
    /// Contraction stops once the remaining graph has more arcs per node.
    core_degree: f64,
    /// The rank of the first core node (the node count when there is no core).
    core_start: u32,
}

impl State {
    fn new(g: &Graph, core_degree: f64) -> State {
        let n = g.node_count();
        let mut rem = Remaining {
            out: vec![Vec::new(); n],
            inn: vec![Vec::new(); n],
        };
        // Arcs are unique per pair (GraphBuilder keeps the cheapest); loops are useless.
        for u in 0..n as NodeId {
            for (v, c) in g.arcs(u) {
                if v != u {
                    let l = |other| Link {
                        other,
                        mid: NO_NODE,
                        cost: c,
                        hops: 1,
                    };
                    rem.out[u as usize].push(l(v));
                    rem.inn[v as usize].push(l(u));
                }
            }
        }
        // Sorted per node, so a dense graph costs O(m log m), not O(m · degree).
        let symmetric = (0..n).all(|u| {
            let ends = |l: &[Link]| {
                let mut e: Vec<(NodeId, u64)> =
                    l.iter().map(|a| (a.other, a.cost.to_bits())).collect();
                e.sort_unstable();
                e
            };
            ends(&rem.out[u]) == ends(&rem.inn[u])
        });
        State {
            symmetric,
            core_degree,
            #[allow(clippy::cast_possible_truncation)]
            core_start: n as u32,
            rem,
            pool: Pool::new(move || Witness::new(n)),
            busy: vec![false; n],
            rank: vec![u32::MAX; n],
            next_rank: 0,
            up: vec![Vec::new(); n],
            down: vec![Vec::new(); n],
            pos: vec![u32::MAX; n],
        }
    }

    /// Contracts `batch`, an independent set of remaining nodes: shortcuts found in
    /// parallel, then applied. Calls `neighbour(x, v)` for each remaining neighbour
    /// `x` of each contracted `v` (a node once per neighbour it lost).
    fn contract_batch(&mut self, batch: &[NodeId], mut neighbour: impl FnMut(NodeId, NodeId)) {
        for &v in batch {
            self.busy[v as usize] = true;
        }
        let (rem, busy, pool) = (&self.rem, &self.busy, &self.pool);
        let found: Vec<Vec<Shortcut>> = batch
            .par_iter()
            .map_init(
                || pool.lease(),
                |w, &v| {
                    let mut s = Vec::new();
                    w.shortcuts(rem, v, busy, CONTRACT, &mut s);
                    s
                },
            )
            .collect();
        for (&v, mut shortcuts) in batch.iter().zip(found) {
            if self.symmetric {
                // Witness searches cut short may find a witness one way only; both
                // ways keep the hierarchy symmetric, so the closure's queries need
                // only the t backward searches.
                let mirrored: Vec<Shortcut> = shortcuts
                    .iter()
                    .map(|s| Shortcut {
                        from: s.to,
                        to: s.from,
                        ..*s
                    })
                    .collect();
                shortcuts.extend(mirrored);
                shortcuts.sort_unstable_by_key(|s| s.from);
            }
            let vi = v as usize;
            self.busy[vi] = false;
            self.rank[vi] = self.next_rank;
            self.next_rank += 1;
            let outs = std::mem::take(&mut self.rem.out[vi]);
            let ins = std::mem::take(&mut self.rem.inn[vi]);
            for l in &outs {
                self.rem.inn[l.other as usize].retain(|a| a.other != v);
            }
            for l in &ins {
                self.rem.out[l.other as usize].retain(|a| a.other != v);
            }
            for l in outs.iter().chain(&ins) {
                neighbour(l.other, v);
            }
            // Shortcuts come grouped by their tail; group them by head too.
            merge(&mut self.rem.out, &mut self.pos, &shortcuts, v, |s| {
                (s.from, s.to)
            });
            shortcuts.sort_unstable_by_key(|s| s.to);
            merge(&mut self.rem.inn, &mut self.pos, &shortcuts, v, |s| {
                (s.to, s.from)
            });
            self.up[vi] = outs;
            self.down[vi] = ins;
        }
    }

    /// Leaves the `remaining` nodes uncontracted: they take the top ranks, and each
    /// keeps all its remaining arcs as its `up` (out) and `down` (in) arcs.
    fn make_core(&mut self, remaining: &[NodeId]) {
        self.core_start = self.next_rank;
        for &v in remaining {
            let vi = v as usize;
            self.rank[vi] = self.next_rank;
            self.next_rank += 1;
            self.up[vi] = std::mem::take(&mut self.rem.out[vi]);
            self.down[vi] = std::mem::take(&mut self.rem.inn[vi]);
        }
    }

    /// Whether `v` ranks below each of its remaining neighbours by `key`.
    fn local_min<K: PartialOrd>(&self, v: NodeId, key: impl Fn(NodeId) -> K) -> bool {
        let k = key(v);
        let vi = v as usize;
        self.rem.out[vi]
            .iter()
            .chain(&self.rem.inn[vi])
            .all(|l| k < key(l.other))
    }

    /// Contracts greedily: each round takes the remaining nodes whose priority is
    /// below that of all their remaining neighbours, priorities updated lazily.
    fn greedy(&mut self) {
        let n = self.rank.len();
        let mut level = vec![0u32; n];
        // The shortcut terms of each node's priority, as last estimated; `dirty` once
        // a neighbour was contracted since. The level term is always current.
        let mut quot: Vec<f64> = vec![0.0; n];
        let mut dirty = vec![true; n];
        let mut remaining: Vec<NodeId> = (0..n as NodeId).collect();
        let mut candidates: Vec<NodeId> = remaining.clone();
        while !remaining.is_empty() {
            if remaining.len() > 1 {
                let arcs: usize = remaining
                    .par_iter()
                    .map(|&v| self.rem.out[v as usize].len())
                    .sum();
                #[allow(clippy::cast_precision_loss)]
                let degree = arcs as f64 / remaining.len() as f64;
                if degree > self.core_degree {
                    self.make_core(&remaining);
                    return;
                }
            }
            // Lazy updates: only the nodes that may be contracted now are re-estimated.
            let (rem, busy, pool) = (&self.rem, &self.busy, &self.pool);
            let fresh: Vec<f64> = candidates
                .par_iter()
                .map_init(
                    || (pool.lease(), Vec::new()),
                    |(w, s), &x| {
                        if dirty[x as usize] {
                            quotients(rem, w, busy, x, s)
                        } else {
                            quot[x as usize]
                        }
                    },
                )
                .collect();
            for (&x, q) in candidates.iter().zip(fresh) {
                quot[x as usize] = q;
                dirty[x as usize] = false;
            }
            let key = |v: NodeId| {
                let vi = v as usize;
                (f64::from(level[vi]) + quot[vi], tie(v))
            };
            let mut batch: Vec<NodeId> = candidates
                .par_iter()
                .copied()
                .filter(|&v| self.local_min(v, key))
                .collect();
            // Only the cheapest fifth of the local minima: closer to the sequential
            // order (fewer arcs), at a few more rounds.
            if batch.len() > 1 {
                let mut keys: Vec<f64> = batch.iter().map(|&v| key(v).0).collect();
                let k = batch.len() / BATCH_SHARE;
                let (_, &mut cut, _) = keys.select_nth_unstable_by(k, f64::total_cmp);
                batch.retain(|&v| key(v).0 <= cut);
            }
            self.contract_batch(&batch, |x, v| {
                let (x, v) = (x as usize, v as usize);
                level[x] = level[x].max(level[v] + 1);
                dirty[x] = true;
            });
            let rank = &self.rank;
            remaining.retain(|&v| rank[v as usize] == u32::MAX);
            // The next candidates: local minima by the current (partly stale) keys.
            let key = |v: NodeId| {
                let vi = v as usize;
                (f64::from(level[vi]) + quot[vi], tie(v))
            };
            candidates = remaining
                .par_iter()
                .copied()
                .filter(|&v| self.local_min(v, key))
                .collect();
        }
    }
}

/// Adds the shortcuts (over `mid`) to the arc lists `lists`, keyed by `ends(s)` =
/// (list owner, other end): lowers an existing arc when the shortcut is cheaper.
/// `shortcuts` must be grouped by owner; `pos` is all `u32::MAX` and left so.
fn merge(
    lists: &mut [Vec<Link>],
    pos: &mut [u32],
    shortcuts: &[Shortcut],
    mid: NodeId,
    ends: impl Fn(&Shortcut) -> (NodeId, NodeId),
) {
    let mut i = 0;
    while i < shortcuts.len() {
        let owner = ends(&shortcuts[i]).0;
        let mut j = i;
        while j < shortcuts.len() && ends(&shortcuts[j]).0 == owner {
            j += 1;
        }
        let list = &mut lists[owner as usize];
        for (k, l) in list.iter().enumerate() {
            #[allow(clippy::cast_possible_truncation)]
            {
                pos[l.other as usize] = k as u32;
            }
        }
        for s in &shortcuts[i..j] {
            let other = ends(s).1;
            let link = Link {
                other,
                mid,
                cost: s.cost,
                hops: s.hops,
            };
            match pos[other as usize] {
                u32::MAX => {
                    #[allow(clippy::cast_possible_truncation)]
                    {
                        pos[other as usize] = list.len() as u32;
                    }
                    list.push(link);
                }
                k if s.cost < list[k as usize].cost => list[k as usize] = link,
                _ => {}
            }
        }
        for l in list.iter() {
            pos[l.other as usize] = u32::MAX;
        }
        i = j;
    }
}

//! Contraction hierarchies: preprocess a graph once, then answer the t × t terminal
//! closure by many-to-many queries in milliseconds on graphs of millions of nodes.
//!
//! Costs stay `f64` throughout, so a closure on a hierarchy equals Dijkstra's up to
//! floating-point association: exactly for integer costs, within a few ulps
//! otherwise. That is why this is copath's own rather than the `fast_paths` crate's:
//! `fast_paths` 1.0 takes integer weights (rounding copath's costs, so closures would
//! differ from Dijkstra's), refuses zero-cost arcs (OSM and CSV graphs have them),
//! and answers one pair per query, where the closure needs t² pairs from 2t upward
//! searches (its multi-source query still gives one best pair). The contraction
//! itself is in the private module `contract`; the queries, path unpacking and the
//! cache file here.
//!
//! Arcs are stored by rank (ends and middles as ranks), so the top nodes that every
//! search reaches lie together in memory.
//!
//! ## References
//! - R. Geisberger, P. Sanders, D. Schultes, D. Delling, "Contraction Hierarchies:
//!   Faster and Simpler Hierarchical Routing in Road Networks", WEA 2008.
//! - S. Knopp, P. Sanders, D. Schultes, F. Schulz, D. Wagner, "Computing Many-to-Many
//!   Shortest Paths Using Highway Hierarchies", ALENEX 2007 (the bucket algorithm).

use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::path::Path;

use rayon::prelude::*;

use self::pool::Pool;
use crate::closure::{CLOCK_EVERY, NO_NODE};
use crate::error::{Error, Result};
use crate::graph::{Graph, NodeId};
use crate::limits::LimitClock;

mod contract;
mod halfway;
mod pool;

/// The default core threshold of [`ContractionHierarchy::build`]: arcs per remaining
/// node (see the module `contract`).
pub const CORE_DEGREE: f64 = 40.0;

/// The most terminals × core nodes for which a closure crosses the core halfway
/// (module `halfway`, which keeps a dense row over the core per terminal, 8 bytes a
/// cell): 2 GiB of rows. Beyond, each source crosses the core whole, as on a
/// directed hierarchy, in memory of the core's size per thread.
const HALFWAY_MAX_CELLS: usize = 1 << 28;

/// File magic and version of the cache format.
const MAGIC: &[u8; 8] = b"COPATHCH";
const VERSION: u32 = 3;

/// A contraction hierarchy of one graph: node ranks and the upward and downward arc
/// sets, each arc an original arc or a shortcut over a middle node.
///
/// Built by [`ContractionHierarchy::build`], saved and loaded as a cache file tied to
/// the graph's [`Graph::fingerprint`].
#[derive(Debug, Clone, PartialEq)]
pub struct ContractionHierarchy {
    fingerprint: u64,
    rank: Vec<u32>,
    /// The node of each rank (the inverse of `rank`).
    node: Vec<NodeId>,
    /// Upward arcs u → v (rank v > rank u), stored at u.
    up: Arcs,
    /// Downward arcs u → v (rank u > rank v), stored at v with u as `other`.
    down: Arcs,
    /// Whether `up` and `down` are the same arcs (each arc has its reverse at equal
    /// cost): then a node's forward search space is its backward one.
    symmetric: bool,
    /// The rank of the first core node: the nodes ranked from here on were left
    /// uncontracted, and their `up` / `down` arcs are all their out- / in-arcs within
    /// the core (the node count when every node was contracted).
    core_start: u32,
    /// The core's arcs again, numbered within the core (derived from `up`, not
    /// stored in the cache).
    core: Core,
}

/// The core's forward arcs in CSR form, its nodes renumbered `0..size` in
/// breadth-first order (so that nodes near each other in the graph have their arcs
/// near each other in memory): the arcs of `c` are `first[c]..first[c + 1]`, arc `k`
/// is the upward arc `up_arc[k]` of the hierarchy, node `c` has rank `rank[c]`, and
/// the core node of rank `core_start + i` is `local[i]`. Dense and small, so a
/// forward search crosses the core on arrays of the core's size.
#[derive(Debug, Clone, PartialEq, Default)]
struct Core {
    first: Vec<u32>,
    /// Each arc as (head, low and high halves of its cost's bits): one stream of
    /// 12 bytes an arc.
    arc: Vec<[u32; 3]>,
    up_arc: Vec<u32>,
    rank: Vec<NodeId>,
    local: Vec<u32>,
}

impl Core {
    #[allow(clippy::cast_possible_truncation)]
    fn new(up: &Arcs, core_start: u32) -> Core {
        let n = up.first.len() - 1;
        let size = n - core_start as usize;
        let old = |c: usize| up.range(core_start + c as u32);
        // Breadth-first order over the core's arcs, from each node not yet reached.
        let mut local = vec![u32::MAX; size];
        let mut order: Vec<u32> = Vec::with_capacity(size);
        for root in 0..size {
            if local[root] != u32::MAX {
                continue;
            }
            local[root] = order.len() as u32;
            order.push(root as u32);
            let mut next = order.len() - 1;
            while next < order.len() {
                let c = order[next] as usize;
                next += 1;
                for e in old(c) {
                    let v = (up.other[e] - core_start) as usize;
                    if local[v] == u32::MAX {
                        local[v] = order.len() as u32;
                        order.push(v as u32);
                    }
                }
            }
        }
        let mut core = Core {
            first: Vec::with_capacity(size + 1),
            arc: Vec::new(),
            up_arc: Vec::new(),
            rank: order.iter().map(|&c| core_start + c).collect(),
            local,
        };
        core.first.push(0);
        for &c in &order {
            for e in old(c as usize) {
                let b = up.cost[e].to_bits();
                core.arc.push([
                    core.local[(up.other[e] - core_start) as usize],
                    b as u32,
                    (b >> 32) as u32,
                ]);
                core.up_arc.push(e as u32);
            }
            core.first.push(core.arc.len() as u32);
        }
        core
    }

    fn size(&self) -> usize {
        self.first.len().saturating_sub(1)
    }
}

/// Not in the heap of a [`CoreSearch`] (never pushed, or already popped).
const OUT: u32 = u32::MAX;

/// Reusable buffers of a forward search through the core: a dense distance array of
/// the core's size and an indexed 4-ary heap with decrease-key (each node at most
/// once in the heap, no stale entries).
#[derive(Debug)]
struct CoreSearch {
    dist: Vec<f64>,
    /// Each node's place in `heap`, or [`OUT`].
    pos: Vec<u32>,
    heap: Vec<(f64, u32)>,
    /// (predecessor as a rank, upward arc index) of each reached node, kept only when
    /// a path is wanted.
    pred: Vec<(NodeId, u32)>,
}

impl CoreSearch {
    fn new(core: &Core) -> CoreSearch {
        let size = core.size();
        CoreSearch {
            dist: vec![f64::INFINITY; size],
            pos: vec![OUT; size],
            heap: Vec::new(),
            pred: Vec::new(),
        }
    }

    fn reset(&mut self, with_pred: bool) {
        self.dist.fill(f64::INFINITY);
        self.pos.fill(OUT);
        self.heap.clear();
        if with_pred {
            self.pred.clear();
            self.pred.resize(self.dist.len(), (NO_NODE, 0));
        }
    }

    /// Lowers `v`'s key to `d` (pushing it when it is not in the heap); `d` is below
    /// `dist[v]`, which is never the case once `v` was popped (costs are not
    /// negative).
    #[inline]
    fn lower(&mut self, v: u32, d: f64) {
        self.dist[v as usize] = d;
        let mut i = self.pos[v as usize];
        if i == OUT {
            #[allow(clippy::cast_possible_truncation)]
            {
                i = self.heap.len() as u32;
            }
            self.heap.push((d, v));
        }
        // Sift up.
        let mut i = i as usize;
        while i > 0 {
            let p = (i - 1) / 4;
            let up = self.heap[p];
            if up.0 <= d {
                break;
            }
            self.heap[i] = up;
            #[allow(clippy::cast_possible_truncation)]
            {
                self.pos[up.1 as usize] = i as u32;
            }
            i = p;
        }
        self.heap[i] = (d, v);
        #[allow(clippy::cast_possible_truncation)]
        {
            self.pos[v as usize] = i as u32;
        }
    }

    #[inline]
    fn pop(&mut self) -> Option<(f64, u32)> {
        let top = *self.heap.first()?;
        self.pos[top.1 as usize] = OUT;
        let last = self.heap.pop()?;
        let len = self.heap.len();
        if len > 0 {
            // Sift `last` down from the root.
            let mut i = 0;
            loop {
                let c = 4 * i + 1;
                if c >= len {
                    break;
                }
                let end = (c + 4).min(len);
                let mut m = c;
                let mut mk = self.heap[c].0;
                for k in c + 1..end {
                    let kk = self.heap[k].0;
                    if kk < mk {
                        m = k;
                        mk = kk;
                    }
                }
                if mk >= last.0 {
                    break;
                }
                let child = self.heap[m];
                self.heap[i] = child;
                #[allow(clippy::cast_possible_truncation)]
                {
                    self.pos[child.1 as usize] = i as u32;
                }
                i = m;
            }
            self.heap[i] = last;
            #[allow(clippy::cast_possible_truncation)]
            {
                self.pos[last.1 as usize] = i as u32;
            }
        }
        Some(top)
    }
}

/// Arcs in CSR form: the arcs of node `x` are `first[x]..first[x + 1]`.
#[derive(Debug, Clone, PartialEq, Default)]
struct Arcs {
    first: Vec<u64>,
    other: Vec<NodeId>,
    cost: Vec<f64>,
    /// The contracted node a shortcut skips ([`NO_NODE`] for an original arc).
    mid: Vec<NodeId>,
}

impl Arcs {
    fn from_lists(lists: Vec<Vec<(NodeId, f64, NodeId)>>) -> Arcs {
        let m: usize = lists.iter().map(Vec::len).sum();
        let mut a = Arcs {
            first: Vec::with_capacity(lists.len() + 1),
            other: Vec::with_capacity(m),
            cost: Vec::with_capacity(m),
            mid: Vec::with_capacity(m),
        };
        a.first.push(0);
        for l in lists {
            for (o, c, mid) in l {
                a.other.push(o);
                a.cost.push(c);
                a.mid.push(mid);
            }
            a.first.push(a.other.len() as u64);
        }
        a
    }

    #[inline]
    fn range(&self, x: NodeId) -> std::ops::Range<usize> {
        self.first[x as usize] as usize..self.first[x as usize + 1] as usize
    }

    /// The arc of `x` whose other end is `o` (the cheapest, though there is one).
    fn find(&self, x: NodeId, o: NodeId) -> Option<usize> {
        self.range(x)
            .filter(|&e| self.other[e] == o)
            .min_by(|&a, &b| self.cost[a].total_cmp(&self.cost[b]))
    }
}

/// Reusable buffers of a local Dijkstra (witness searches, upward searches).
#[derive(Debug)]
struct Search {
    dist: Vec<f64>,
    /// (predecessor node, arc index) of each reached node.
    pred: Vec<(NodeId, u32)>,
    touched: Vec<NodeId>,
    heap: BinaryHeap<Reverse<u128>>,
    /// The part of a forward search inside the core ([`Search::forward`]).
    core: CoreSearch,
}

#[inline]
fn entry(dist: f64, node: NodeId) -> u128 {
    u128::from(dist.to_bits()) << 32 | u128::from(node)
}

#[inline]
fn unpack(e: u128) -> (f64, NodeId) {
    (f64::from_bits((e >> 32) as u64), e as NodeId)
}

impl Search {
    /// Buffers for `n` nodes, with those of a forward search through `core`.
    fn new(n: usize, core: &Core) -> Search {
        Search {
            dist: vec![f64::INFINITY; n],
            pred: vec![(NO_NODE, 0); n],
            touched: Vec::new(),
            heap: BinaryHeap::new(),
            core: CoreSearch::new(core),
        }
    }

    fn reset(&mut self) {
        for &u in &self.touched {
            self.dist[u as usize] = f64::INFINITY;
            self.pred[u as usize] = (NO_NODE, 0);
        }
        self.touched.clear();
        self.heap.clear();
    }

    fn start(&mut self, s: NodeId) {
        self.reset();
        self.dist[s as usize] = 0.0;
        self.touched.push(s);
        self.heap.push(Reverse(entry(0.0, s)));
    }

    #[inline]
    fn relax(&mut self, v: NodeId, d: f64, from: NodeId, arc: u32) {
        let vi = v as usize;
        if d < self.dist[vi] {
            if self.dist[vi].is_infinite() {
                self.touched.push(v);
            }
            self.dist[vi] = d;
            self.pred[vi] = (from, arc);
            self.heap.push(Reverse(entry(d, v)));
        }
    }

    /// Pops the next settled node, skipping stale entries.
    #[inline]
    fn pop(&mut self) -> Option<(f64, NodeId)> {
        while let Some(Reverse(e)) = self.heap.pop() {
            let (d, u) = unpack(e);
            if d.to_bits() == self.dist[u as usize].to_bits() {
                return Some((d, u));
            }
        }
        None
    }

    /// The whole upward search space of `s` in `arcs`: every settled node with its
    /// distance ([`Search::climb`] with `cross_core`). `None` when the clock stopped
    /// it.
    fn upward(
        &mut self,
        arcs: &Arcs,
        stall: &Arcs,
        s: NodeId,
        core_start: NodeId,
        cross_core: bool,
        clock: &LimitClock,
    ) -> Option<Vec<(NodeId, f64)>> {
        let mut space = Vec::new();
        self.climb(arcs, stall, s, core_start, cross_core, clock, |u, d| {
            space.push((u, d));
            true
        })?;
        Some(space)
    }

    /// The upward search from `s` in `arcs`, calling `visit(node, distance)` on each
    /// settled node in order of distance until it returns `false`. Core nodes (ranked
    /// `core_start` or higher) are visited; with `cross_core` the search goes on
    /// through the core as a plain Dijkstra search, without it the core's nodes are
    /// not expanded. `None` when the clock stopped it.
    ///
    /// Stall on demand: a node below the core reached more cheaply through a higher
    /// node's arc into it (`stall`, the opposite arc set) is not on any shortest
    /// up-down path, so it is neither visited nor expanded. (Inside the core the
    /// search is Dijkstra's: a settled node's distance is final, nothing to stall.)
    #[allow(clippy::too_many_arguments)]
    fn climb(
        &mut self,
        arcs: &Arcs,
        stall: &Arcs,
        s: NodeId,
        core_start: NodeId,
        cross_core: bool,
        clock: &LimitClock,
        mut visit: impl FnMut(NodeId, f64) -> bool,
    ) -> Option<()> {
        self.start(s);
        let mut pops = 0u32;
        while let Some((d, u)) = self.pop() {
            pops = pops.wrapping_add(1);
            if pops.is_multiple_of(CLOCK_EVERY) && clock.time_up() {
                return None;
            }
            let core = u >= core_start;
            if !core
                && stall
                    .range(u)
                    .any(|e| self.dist[stall.other[e] as usize] + stall.cost[e] < d)
            {
                continue;
            }
            if !visit(u, d) {
                break;
            }
            if core && !cross_core {
                continue;
            }
            for e in arcs.range(u) {
                self.relax(arcs.other[e], d + arcs.cost[e], u, e as u32);
            }
        }
        Some(())
    }

    /// The forward search from `s` through the core: [`Search::climb`] with
    /// `cross_core`, in two phases. First the upward search below the core, which
    /// visits its nodes and leaves the core nodes it reaches with their distances
    /// (no core node leads below the core, so those distances are the ones the whole
    /// search would give them before it crosses the core); then Dijkstra's algorithm
    /// on the core alone (`ch.core`), from those nodes. Both phases visit in order of
    /// distance, the second after the first, so `visit` returning `false` ends the
    /// search as in [`Search::climb`]. With `with_pred`, the core's predecessors
    /// are kept in `self.core.pred` (the others in `self.pred`, as ever).
    fn forward(
        &mut self,
        ch: &ContractionHierarchy,
        s: NodeId,
        with_pred: bool,
        clock: &LimitClock,
        mut visit: impl FnMut(NodeId, f64) -> bool,
    ) -> Option<()> {
        let core_start = ch.core_start;
        let mut stopped = false;
        self.climb(&ch.up, &ch.down, s, core_start, false, clock, |u, d| {
            if u >= core_start {
                return true;
            }
            stopped = !visit(u, d);
            !stopped
        })?;
        if stopped || ch.core.size() == 0 {
            return Some(());
        }
        let core = &ch.core;
        let cs = &mut self.core;
        cs.reset(with_pred);
        for &u in &self.touched {
            if u >= core_start {
                let c = core.local[(u - core_start) as usize];
                cs.lower(c, self.dist[u as usize]);
                if with_pred {
                    cs.pred[c as usize] = self.pred[u as usize];
                }
            }
        }
        let mut pops = 0u32;
        while let Some((d, c)) = cs.pop() {
            pops = pops.wrapping_add(1);
            if pops.is_multiple_of(CLOCK_EVERY) && clock.time_up() {
                return None;
            }
            if !visit(core.rank[c as usize], d) {
                break;
            }
            let (a, b) = (
                core.first[c as usize] as usize,
                core.first[c as usize + 1] as usize,
            );
            for (k, &[v, lo, hi]) in core.arc[a..b].iter().enumerate() {
                let dv = d + f64::from_bits(u64::from(lo) | u64::from(hi) << 32);
                if dv < cs.dist[v as usize] {
                    cs.lower(v, dv);
                    if with_pred {
                        #[allow(clippy::cast_possible_truncation)]
                        {
                            cs.pred[v as usize] = (core.rank[c as usize], core.up_arc[a + k]);
                        }
                    }
                }
            }
        }
        Some(())
    }
}

impl ContractionHierarchy {
    /// Contracts every node of `g` in parallel on the rayon pool (the module
    /// `contract` describes the ordering and the witness searches).
    ///
    /// # Complexity
    /// Each witness search is bounded, and contraction stops where the remaining
    /// graph turns dense (the core, [`CORE_DEGREE`]): measured about 5 s of CPU for a
    /// 10⁵-node road-like graph, 160 s for 10⁶, 30 s for a 10⁵-node grid and about
    /// 270 s for a 10⁶-node grid (the project's `docs/hierarchy.md`). Meant to be
    /// done once and cached ([`ContractionHierarchy::load_or_build`]).
    pub fn build(g: &Graph) -> ContractionHierarchy {
        ContractionHierarchy::build_with_core_degree(g, CORE_DEGREE)
    }

    /// [`ContractionHierarchy::build`] with another core threshold: contraction stops
    /// once the remaining graph has more than `core_degree` arcs per node on average,
    /// and those nodes stay as the core (`f64::INFINITY` contracts every node).
    pub fn build_with_core_degree(g: &Graph, core_degree: f64) -> ContractionHierarchy {
        let c = contract::contract(g, core_degree);
        let core_start = c.core_start;
        let rank = c.rank;
        let node = inverse(&rank);
        // Stored by rank, ends and middles as ranks: every search climbs to the same
        // top nodes, which then share a few cache lines instead of being spread over
        // the graph (closures on a 10⁵-node road-like graph 1.2-2.5x faster, runs
        // alternated on a loaded machine; on 10⁶ nodes within that machine's noise).
        let at = |x: NodeId| {
            if x == NO_NODE {
                NO_NODE
            } else {
                rank[x as usize]
            }
        };
        let lists = |mut l: Vec<Vec<contract::Link>>| {
            Arcs::from_lists(
                node.iter()
                    .map(|&v| {
                        let mut v: Vec<_> = std::mem::take(&mut l[v as usize])
                            .into_iter()
                            .map(|a| (at(a.other), a.cost, at(a.mid)))
                            .collect();
                        // By the other end: a symmetric graph's two sets come out equal.
                        v.sort_unstable_by_key(|a| a.0);
                        v
                    })
                    .collect(),
            )
        };
        let (up, down) = (lists(c.up), lists(c.down));
        ContractionHierarchy {
            fingerprint: g.fingerprint(),
            rank,
            node,
            symmetric: up == down,
            core: Core::new(&up, core_start),
            up,
            down,
            core_start,
        }
    }

    /// The node of rank `x`, [`NO_NODE`] kept.
    fn node_of(&self, x: NodeId) -> NodeId {
        if x == NO_NODE {
            NO_NODE
        } else {
            self.node[x as usize]
        }
    }

    /// Number of nodes.
    pub fn node_count(&self) -> usize {
        self.rank.len()
    }

    /// Number of nodes left uncontracted (the core), 0 when every node was contracted.
    pub fn core_size(&self) -> usize {
        self.node_count() - self.core_start as usize
    }

    /// Number of arcs, shortcuts included (upward plus downward).
    pub fn arc_count(&self) -> usize {
        self.up.other.len() + self.down.other.len()
    }

    /// The fingerprint of the graph this hierarchy was built on.
    pub fn fingerprint(&self) -> u64 {
        self.fingerprint
    }

    /// Whether this hierarchy was built on `g` (same fingerprint and size).
    pub fn fits(&self, g: &Graph) -> bool {
        self.node_count() == g.node_count() && self.fingerprint == g.fingerprint()
    }

    /// Shortest-path costs from every source to every target (row-major,
    /// `sources.len() × targets.len()`), and the meeting node of each pair
    /// ([`NO_NODE`] when unreachable), by the bucket algorithm: one backward upward
    /// search per target fills buckets, one forward upward search per source scans
    /// them. With a core, the backward searches stop where they enter it and the
    /// forward ones cross it by Dijkstra's algorithm: a shortest path climbs to the
    /// core, crosses it, and descends from its last core node, which the target's
    /// backward search reached. A symmetric hierarchy's closure (the same sources and
    /// targets) crosses the core only halfway from each end (module `halfway`).
    /// `None` when `clock`'s time ran out.
    pub fn many_to_many(
        &self,
        sources: &[NodeId],
        targets: &[NodeId],
        clock: &LimitClock,
    ) -> Option<(Vec<f64>, Vec<NodeId>)> {
        self.many_to_many_with(sources, targets, clock, 1.0)
    }

    /// [`ContractionHierarchy::many_to_many`] with the halfway crossings' radii
    /// scaled by `radius_scale` (1 in use; tests shrink them to reach the check
    /// that re-crosses the core).
    fn many_to_many_with(
        &self,
        sources: &[NodeId],
        targets: &[NodeId],
        clock: &LimitClock,
        radius_scale: f64,
    ) -> Option<(Vec<f64>, Vec<NodeId>)> {
        let n = self.node_count();
        let nt = targets.len();
        let r =
            |v: &[NodeId]| -> Vec<NodeId> { v.iter().map(|&x| self.rank[x as usize]).collect() };
        let (sources, targets) = (&r(sources)[..], &r(targets)[..]);
        let below = Pool::new(move || Search::new(n, &Core::default()));
        let spaces: Vec<Vec<(NodeId, f64)>> = targets
            .par_iter()
            .map(|&t| {
                below
                    .lease()
                    .upward(&self.down, &self.up, t, self.core_start, false, clock)
            })
            .collect::<Option<_>>()?;
        // On a symmetric hierarchy (an undirected graph's, as a rule) a node's forward
        // search space is its backward one: the closure needs t searches, not 2t.
        // With a core the forward spaces hold the whole core, the backward ones only
        // where they enter it.
        let reuse = self.symmetric && sources == targets && self.core_size() == 0;
        // Buckets: (target index, distance) grouped by node, the group of node x at
        // `first[x]..first[x + 1]`.
        let mut first = vec![0u32; n + 1];
        for sp in &spaces {
            for &(x, _) in sp {
                first[x as usize + 1] += 1;
            }
        }
        for x in 0..n {
            first[x + 1] += first[x];
        }
        let mut buckets = vec![(0u32, 0.0f64); first[n] as usize];
        let mut fill = first.clone();
        for (j, sp) in spaces.iter().enumerate() {
            for &(x, d) in sp {
                let k = &mut fill[x as usize];
                #[allow(clippy::cast_possible_truncation)]
                {
                    buckets[*k as usize] = (j as u32, d);
                }
                *k += 1;
            }
        }
        drop(fill);
        if self.symmetric
            && sources == targets
            && self.core_size() > 0
            && sources.len().saturating_mul(self.core_size()) <= HALFWAY_MAX_CELLS
        {
            let rows = self.closure_halfway(&spaces, (&first, &buckets), radius_scale, clock)?;
            let (mut cost, mut meet) = (Vec::with_capacity(nt * nt), Vec::with_capacity(nt * nt));
            for (c, m) in rows {
                cost.extend(c);
                meet.extend(m.into_iter().map(|x| self.node_of(x)));
            }
            return Some((cost, meet));
        }
        // The cheapest way into the core from each target (its backward search's
        // least distance to a core node): a meet in the core at a node reached at `d`
        // costs at least `d` plus that.
        let core_start = self.core_start;
        let into_core: Vec<f64> = spaces
            .iter()
            .map(|sp| {
                sp.iter()
                    .filter(|&&(x, _)| x >= core_start)
                    .fold(f64::INFINITY, |m, &(_, d)| m.min(d))
            })
            .collect();
        let forward = if reuse { spaces } else { Vec::new() };
        // Meets at `x`, reached at `d` from the source, with every target waiting there.
        let scan = |x: NodeId, d: f64, cost: &mut [f64], meet: &mut [NodeId]| {
            let x_ = x as usize;
            for &(j, dj) in &buckets[first[x_] as usize..first[x_ + 1] as usize] {
                let c = d + dj;
                if c < cost[j as usize] {
                    cost[j as usize] = c;
                    meet[j as usize] = x;
                }
            }
        };
        let across = Pool::new(|| Search::new(n, &self.core));
        let rows: Vec<(Vec<f64>, Vec<NodeId>)> = sources
            .par_iter()
            .enumerate()
            .map(|(i, &src)| {
                let mut cost = vec![f64::INFINITY; nt];
                let mut meet = vec![NO_NODE; nt];
                if reuse {
                    for &(x, d) in &forward[i] {
                        scan(x, d, &mut cost, &mut meet);
                    }
                    return Some((cost, meet));
                }
                // Nodes are visited by distance, those below the core first: once
                // every target is met at most as dearly as the node at hand, no
                // later meet can be cheaper (this ends most searches through a
                // core early); in the core, as dearly as the node at hand plus the
                // target's way into the core.
                let mut visits = 0u32;
                across.lease().forward(self, src, false, clock, |x, d| {
                    visits = visits.wrapping_add(1);
                    if visits.is_multiple_of(64)
                        && if x >= core_start {
                            cost.iter().zip(&into_core).all(|(&c, &l)| c <= d + l)
                        } else {
                            cost.iter().all(|&c| c <= d)
                        }
                    {
                        return false;
                    }
                    scan(x, d, &mut cost, &mut meet);
                    true
                })?;
                Some((cost, meet))
            })
            .collect::<Option<_>>()?;
        let mut cost = Vec::with_capacity(sources.len() * nt);
        let mut meet = Vec::with_capacity(sources.len() * nt);
        for (c, m) in rows {
            cost.extend(c);
            meet.extend(m.into_iter().map(|x| self.node_of(x)));
        }
        Some((cost, meet))
    }

    /// Appends the shortest path `s → t` through meeting node `x` (from
    /// [`ContractionHierarchy::many_to_many`]) to `out`, both ends included, with
    /// every shortcut unpacked into original arcs.
    pub fn append_path(&self, s: NodeId, t: NodeId, x: NodeId, out: &mut Vec<NodeId>) {
        self.append_path_with(
            &mut Search::new(self.node_count(), &self.core),
            s,
            t,
            x,
            out,
        );
    }

    /// The paths of many legs `(s, t, meeting node)` at once, in parallel, with one
    /// set of search buffers per thread (a buffer is as large as the graph).
    pub fn leg_paths(&self, legs: &[(NodeId, NodeId, NodeId)]) -> Vec<Vec<NodeId>> {
        let n = self.node_count();
        let pool = Pool::new(|| Search::new(n, &self.core));
        legs.par_iter()
            .map(|&(s, t, x)| {
                let mut out = Vec::new();
                self.append_path_with(&mut pool.lease(), s, t, x, &mut out);
                out
            })
            .collect()
    }

    fn append_path_with(
        &self,
        search: &mut Search,
        s: NodeId,
        t: NodeId,
        x: NodeId,
        out: &mut Vec<NodeId>,
    ) {
        if x == NO_NODE {
            return;
        }
        let (s, t, x) = (
            self.rank[s as usize],
            self.rank[t as usize],
            self.rank[x as usize],
        );
        if self.symmetric && x >= self.core_start {
            // Met inside the core (`halfway`), maybe beyond t's way into it: the path
            // s → x, then t → x reversed (every arc of a symmetric hierarchy has its
            // reverse at equal cost).
            let mut back = Vec::new();
            self.append_climb(search, s, x, out);
            self.append_climb(search, t, x, &mut back);
            back.pop();
            out.extend(back.into_iter().rev());
            return;
        }
        self.append_climb(search, s, x, out);
        // Downward arcs x → … → t: the backward search from t reaches x.
        let unlimited = LimitClock::unlimited();
        let _ = search.upward(&self.down, &self.up, t, self.core_start, false, &unlimited);
        let mut bwd = Vec::new();
        let mut u = x;
        while u != t {
            let (p, e) = search.pred[u as usize];
            // Arc u → p, stored at p in `down`.
            bwd.push((u, p, self.down.mid[e as usize]));
            u = p;
        }
        for (a, b, mid) in bwd {
            self.unpack_arc(a, b, mid, out);
        }
    }

    /// Appends the original nodes of a shortest path from rank `s` up to rank `x`
    /// (both included) by a forward search: within the core by the core search's
    /// predecessors, below it by the upward search's.
    fn append_climb(&self, search: &mut Search, s: NodeId, x: NodeId, out: &mut Vec<NodeId>) {
        let unlimited = LimitClock::unlimited();
        let _ = search.forward(self, s, true, &unlimited, |u, _| u != x);
        let mut fwd = Vec::new();
        let mut u = x;
        while u != s {
            let (p, e) = if u >= self.core_start {
                search.core.pred[self.core.local[(u - self.core_start) as usize] as usize]
            } else {
                search.pred[u as usize]
            };
            fwd.push((p, u, self.up.mid[e as usize]));
            u = p;
        }
        out.push(self.node[s as usize]);
        for (a, b, mid) in fwd.into_iter().rev() {
            self.unpack_arc(a, b, mid, out);
        }
    }

    /// Appends the original nodes of the arc `a → b` after `a` (so `b` last).
    fn unpack_arc(&self, a: NodeId, b: NodeId, mid: NodeId, out: &mut Vec<NodeId>) {
        // An explicit stack of arcs still to unpack, leftmost on top.
        let mut stack = vec![(a, b, mid)];
        while let Some((a, b, mid)) = stack.pop() {
            if mid == NO_NODE {
                out.push(self.node[b as usize]);
                continue;
            }
            // a → mid is downward (stored at mid), mid → b upward (stored at mid).
            let left = self.down.find(mid, a).map_or(NO_NODE, |e| self.down.mid[e]);
            let right = self.up.find(mid, b).map_or(NO_NODE, |e| self.up.mid[e]);
            stack.push((mid, b, right));
            stack.push((a, mid, left));
        }
    }

    /// The hierarchy as bytes of the cache format (little endian: magic, version,
    /// fingerprint, sizes, then the arrays).
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut b = Vec::with_capacity(64 + self.rank.len() * 20 + self.arc_count() * 16);
        b.extend_from_slice(MAGIC);
        b.extend_from_slice(&VERSION.to_le_bytes());
        b.extend_from_slice(&self.fingerprint.to_le_bytes());
        for x in [self.rank.len(), self.up.other.len(), self.down.other.len()] {
            b.extend_from_slice(&(x as u64).to_le_bytes());
        }
        b.extend_from_slice(&self.core_start.to_le_bytes());
        for &r in &self.rank {
            b.extend_from_slice(&r.to_le_bytes());
        }
        for a in [&self.up, &self.down] {
            for &f in &a.first {
                b.extend_from_slice(&f.to_le_bytes());
            }
            for &o in &a.other {
                b.extend_from_slice(&o.to_le_bytes());
            }
            for &c in &a.cost {
                b.extend_from_slice(&c.to_le_bytes());
            }
            for &m in &a.mid {
                b.extend_from_slice(&m.to_le_bytes());
            }
        }
        b
    }

    /// Reads a hierarchy from the bytes of [`ContractionHierarchy::to_bytes`],
    /// checking every size, index and cost, so a truncated, foreign or corrupted file
    /// is an error, never a panic or a wrong distance.
    ///
    /// # Errors
    /// [`Error::Parse`] naming `path` and what is wrong.
    pub fn from_bytes(bytes: &[u8], path: &Path) -> Result<ContractionHierarchy> {
        let bad = |m: &str| Error::parse(path, format!("contraction hierarchy cache: {m}"));
        let mut r = Reader { bytes, pos: 0 };
        if r.take(8) != Some(MAGIC.as_slice()) {
            return Err(bad("not a copath hierarchy file"));
        }
        if r.u32() != Some(VERSION) {
            return Err(bad("unsupported version"));
        }
        let header = (r.u64(), r.u64(), r.u64(), r.u64(), r.u32());
        let (Some(fingerprint), Some(n), Some(mu), Some(md), Some(core_start)) = header else {
            return Err(bad("truncated header"));
        };
        let size = |x: u64| usize::try_from(x).map_err(|_| bad("size out of range"));
        let (n, mu, md) = (size(n)?, size(mu)?, size(md)?);
        if core_start as usize > n {
            return Err(bad("the core starts beyond the last rank"));
        }
        // The exact file size, before anything is allocated.
        let expected = [(n, 4), (n + 1, 16), (mu, 16), (md, 16)]
            .iter()
            .try_fold(r.pos, |acc, &(count, width)| {
                count.checked_mul(width).and_then(|b| acc.checked_add(b))
            })
            .ok_or_else(|| bad("sizes overflow"))?;
        if expected != bytes.len() || n >= NO_NODE as usize {
            return Err(bad(&format!(
                "{} bytes, expected {expected} for {n} nodes and {} arcs",
                bytes.len(),
                mu + md
            )));
        }
        let rank: Vec<u32> = (0..n).filter_map(|_| r.u32()).collect();
        let mut seen = vec![false; n];
        for &x in &rank {
            match seen.get_mut(x as usize) {
                Some(s) if !*s => *s = true,
                _ => return Err(bad("ranks are not a permutation")),
            }
        }
        // Both arc sets are stored at their lower-ranked end.
        let mut arcs = |m: usize| -> Result<Arcs> {
            let first: Vec<u64> = (0..=n).filter_map(|_| r.u64()).collect();
            let other: Vec<NodeId> = (0..m).filter_map(|_| r.u32()).collect();
            let cost: Vec<f64> = (0..m).filter_map(|_| r.u64().map(f64::from_bits)).collect();
            let mid: Vec<NodeId> = (0..m).filter_map(|_| r.u32()).collect();
            if first.first() != Some(&0)
                || first.last() != Some(&(m as u64))
                || first.windows(2).any(|w| w[0] > w[1])
            {
                return Err(bad("arc offsets are not monotone"));
            }
            let a = Arcs {
                first,
                other,
                cost,
                mid,
            };
            for x in 0..n as NodeId {
                for e in a.range(x) {
                    let (o, c, md) = (a.other[e], a.cost[e], a.mid[e]);
                    // Indices are ranks: an arc goes up (or joins two core nodes),
                    // over a lower middle that was contracted.
                    let ok = (o as usize) < n
                        && (o > x || (x >= core_start && o >= core_start && o != x))
                        && c.is_finite()
                        && c >= 0.0
                        && (md == NO_NODE || (md < x && md < core_start));
                    if !ok {
                        return Err(bad(&format!("arc {e} of node {x} is invalid")));
                    }
                }
            }
            Ok(a)
        };
        let up = arcs(mu)?;
        let down = arcs(md)?;
        Ok(ContractionHierarchy {
            fingerprint,
            node: inverse(&rank),
            rank,
            symmetric: up == down,
            core: Core::new(&up, core_start),
            up,
            down,
            core_start,
        })
    }

    /// The hierarchy of `g` from the cache file `path` when it holds one built on `g`;
    /// otherwise built, and written to `path` atomically (a stale, foreign or
    /// corrupted cache is replaced). A cache that cannot be written is not an error:
    /// the outcome says so.
    ///
    /// # Errors
    /// None today beyond what the outcome reports; kept fallible for the file system.
    pub fn load_or_build(g: &Graph, path: &Path) -> Result<(ContractionHierarchy, CacheOutcome)> {
        let why = match std::fs::read(path) {
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => None,
            Err(e) => Some(format!("unreadable ({e})")),
            Ok(bytes) => match ContractionHierarchy::from_bytes(&bytes, path) {
                Ok(ch) if ch.fits(g) => return Ok((ch, CacheOutcome::Loaded)),
                Ok(_) => Some("built on another graph".to_string()),
                Err(e) => Some(e.to_string()),
            },
        };
        let ch = ContractionHierarchy::build(g);
        let written = crate::formats::write_atomic(path, &ch.to_bytes()).map_err(|e| e.to_string());
        Ok((
            ch,
            CacheOutcome::Built {
                replaced: why,
                written,
            },
        ))
    }
}

/// What [`ContractionHierarchy::load_or_build`] did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum CacheOutcome {
    /// The cache held this graph's hierarchy.
    Loaded,
    /// The hierarchy was built.
    Built {
        /// Why an existing cache was not used (stale, foreign, corrupted), if any.
        replaced: Option<String>,
        /// Whether the new cache was written, or why not.
        written: std::result::Result<(), String>,
    },
}

/// The inverse of a permutation.
fn inverse(rank: &[u32]) -> Vec<NodeId> {
    let mut node = vec![0; rank.len()];
    for (v, &r) in rank.iter().enumerate() {
        #[allow(clippy::cast_possible_truncation)]
        {
            node[r as usize] = v as NodeId;
        }
    }
    node
}

/// A little-endian cursor over a byte slice.
struct Reader<'a> {
    bytes: &'a [u8],
    pos: usize,
}

impl Reader<'_> {
    fn take(&mut self, k: usize) -> Option<&[u8]> {
        let s = self.bytes.get(self.pos..self.pos.checked_add(k)?)?;
        self.pos += k;
        Some(s)
    }
    fn u32(&mut self) -> Option<u32> {
        self.take(4)?.try_into().ok().map(u32::from_le_bytes)
    }
    fn u64(&mut self) -> Option<u64> {
        self.take(8)?.try_into().ok().map(u64::from_le_bytes)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::closure::Closure;
    use crate::test_graphs as generate;

    #[test]
    fn hierarchy_closure_equals_dijkstra_on_a_grid() {
        let g = generate::grid(400, 3);
        // No core, cores of several sizes, and all of the graph as the core.
        let mut cores = Vec::new();
        for core_degree in [f64::INFINITY, 4.2, 3.9, 0.0] {
            let ch = ContractionHierarchy::build_with_core_degree(&g, core_degree);
            // An undirected graph's hierarchy is symmetric.
            assert!(ch.symmetric);
            cores.push(ch.core_size());
            let bytes = ch.to_bytes();
            let back = ContractionHierarchy::from_bytes(&bytes, Path::new("g.ch"));
            assert_eq!(back.expect("its own bytes"), ch);
            closure_equals_dijkstra(&g, ch);
        }
        assert_eq!(cores[0], 0);
        assert!(cores[1] > 0 && cores[1] < cores[2], "{cores:?}");
        assert_eq!(cores[3], 400);
    }

    fn closure_equals_dijkstra(g: &Graph, ch: ContractionHierarchy) {
        let ch = std::sync::Arc::new(ch);
        let terminals: Vec<NodeId> = vec![0, 17, 133, 250, 399, 17];
        let clock = LimitClock::unlimited();
        let d = Closure::with_dijkstra(g, &terminals, &clock).expect("no limit");
        let h = Closure::with_hierarchy(&ch, &terminals, &clock).expect("no limit");
        for i in 0..terminals.len() {
            for j in 0..terminals.len() {
                let (a, b) = (d.cost(i, j), h.cost(i, j));
                assert!((a - b).abs() <= 1e-9 * a.max(1.0), "{i}->{j}: {a} vs {b}");
                let p = h.path(i, j);
                assert_eq!(p.first(), Some(&terminals[i]));
                assert_eq!(p.last(), Some(&terminals[j]));
                let walk: f64 = p
                    .windows(2)
                    .map(|w| g.arc_cost(w[0], w[1]).expect("a real arc"))
                    .sum();
                assert!((walk - b).abs() <= 1e-9 * b.max(1.0));
            }
        }
    }

    #[test]
    fn halfway_crossings_check_their_radii() {
        // Radii too small for the pairs they must cover: the check finds the pairs
        // not proven and their terminals cross the whole core; at a fraction of the
        // radii some pairs are proven by the meets and the rest re-crossed. Every
        // entry must still be Dijkstra's (integer costs: exact whatever the order).
        // Two terminals lie on an island of four nodes, apart from the grid: their
        // pairs with the grid's terminals are exactly unreachable.
        let (w, n) = (30, 900);
        let mut b = crate::GraphBuilder::new(n + 4, false);
        for u in n..n + 3 {
            b.add_edge(u, u + 1, 10.0).expect("valid");
        }
        for u in 0..n {
            for v in [(u % w + 1 < w).then_some(u + 1), Some(u + w)]
                .into_iter()
                .flatten()
            {
                if v < n {
                    // Integer costs 10..=29, so sums are exact in any order.
                    b.add_edge(u, v, f64::from(10 + ((u * 7 + v * 13) % 20) as u32))
                        .expect("valid");
                }
            }
        }
        let g = b.build();
        let ch = ContractionHierarchy::build_with_core_degree(&g, 4.0);
        assert!(
            ch.symmetric && ch.core_size() > 100,
            "core {}",
            ch.core_size()
        );
        let mut terminals: Vec<NodeId> = (0..30).map(|k| (k * 131 + 7) % 900).collect();
        terminals[5] = 901;
        terminals[17] = 903;
        let clock = LimitClock::unlimited();
        let d = Closure::with_dijkstra(&g, &terminals, &clock).expect("no limit");
        assert!(d.cost(5, 17).is_finite() && d.cost(0, 5).is_infinite());
        let t = terminals.len();
        for scale in [0.0, 0.3, 0.8, 0.9, 0.95, 1.0] {
            let (cost, meet) = ch
                .many_to_many_with(&terminals, &terminals, &clock, scale)
                .expect("no limit");
            for i in 0..t {
                for j in (0..t).filter(|&j| j != i) {
                    assert_eq!(cost[i * t + j], d.cost(i, j), "{i} -> {j} at scale {scale}");
                    if d.cost(i, j).is_infinite() {
                        assert_eq!(meet[i * t + j], NO_NODE);
                        continue;
                    }
                    let mut p = Vec::new();
                    ch.append_path(terminals[i], terminals[j], meet[i * t + j], &mut p);
                    let walk: f64 = p
                        .windows(2)
                        .map(|w| g.arc_cost(w[0], w[1]).expect("a real arc"))
                        .sum();
                    assert_eq!(walk, d.cost(i, j), "walk {i} -> {j} at scale {scale}");
                    assert_eq!(
                        (p.first(), p.last()),
                        (Some(&terminals[i]), Some(&terminals[j]))
                    );
                }
            }
        }
    }

    use proptest::prelude::*;

    prop_compose! {
        /// A random graph of 2..40 nodes, directed or not, with integer costs (exact
        /// in f64 whatever the order of summation) including zeros.
        fn random_graph()(n in 2usize..40, directed in any::<bool>())
            (arcs in proptest::collection::vec((0..n, 0..n, 0u32..20), 0..4 * n),
             n in Just(n), directed in Just(directed)) -> Graph {
            let mut b = crate::GraphBuilder::new(n, directed);
            for (u, v, c) in arcs {
                b.add_edge(u, v, f64::from(c)).expect("valid edge");
            }
            b.build()
        }
    }

    proptest! {
        /// Every closure entry on the hierarchy equals Dijkstra's, and every leg is a
        /// real walk of that cost, with or without a core of any size.
        #[test]
        fn hierarchy_closure_equals_dijkstra(
            g in random_graph(),
            picks in proptest::collection::vec(0usize..1000, 2..14),
            core_degree in prop_oneof![Just(f64::INFINITY), 0.0f64..5.0],
        ) {
            let n = g.node_count();
            let terminals: Vec<NodeId> = picks.iter().map(|&p| (p % n) as NodeId).collect();
            let clock = LimitClock::unlimited();
            let d = Closure::with_dijkstra(&g, &terminals, &clock).expect("no limit");
            let ch = ContractionHierarchy::build_with_core_degree(&g, core_degree);
            let bytes = ch.to_bytes();
            prop_assert_eq!(&ContractionHierarchy::from_bytes(&bytes, Path::new("g.ch")).expect("its own bytes"), &ch);
            let ch = std::sync::Arc::new(ch);
            let h = Closure::with_hierarchy(&ch, &terminals, &clock).expect("no limit");
            for i in 0..terminals.len() {
                for j in 0..terminals.len() {
                    prop_assert_eq!(d.cost(i, j).to_bits(), h.cost(i, j).to_bits(), "entry {} -> {}", i, j);
                    let p = h.path(i, j);
                    if d.cost(i, j).is_finite() {
                        prop_assert_eq!(p.first(), Some(&terminals[i]));
                        prop_assert_eq!(p.last(), Some(&terminals[j]));
                        let walk: f64 = p.windows(2).map(|w| g.arc_cost(w[0], w[1]).expect("a real arc")).sum();
                        prop_assert_eq!(walk, d.cost(i, j));
                    } else {
                        prop_assert!(p.is_empty());
                    }
                }
            }
            let order: Vec<usize> = (1..terminals.len() - 1).collect();
            prop_assert_eq!(d.order_cost(&order).to_bits(), h.order_cost(&order).to_bits());
            match (d.expand(&order), h.expand(&order)) {
                (None, None) => {}
                (Some(_), Some(w)) => {
                    let walk: f64 = w.windows(2).map(|p| g.arc_cost(p[0], p[1]).expect("a real arc")).sum();
                    prop_assert_eq!(walk, h.order_cost(&order));
                    prop_assert_eq!(w.first(), Some(&terminals[0]));
                    prop_assert_eq!(w.last(), terminals.last());
                }
                (a, b) => prop_assert!(false, "expand differs: {:?} vs {:?}", a, b),
            }
        }
    }

    #[test]
    fn cache_round_trips_and_refuses_damage() {
        let g = generate::grid(100, 1);
        let ch = ContractionHierarchy::build(&g);
        let bytes = ch.to_bytes();
        let p = Path::new("x.ch");
        assert_eq!(
            ContractionHierarchy::from_bytes(&bytes, p).expect("valid"),
            ch
        );
        for cut in [0, 7, 20, bytes.len() - 1] {
            assert!(ContractionHierarchy::from_bytes(&bytes[..cut], p).is_err());
        }
        let mut bad = bytes.clone();
        let at = bad.len() - 30;
        bad[at] ^= 0xff;
        bad[at + 1] ^= 0xff;
        bad[at + 3] ^= 0x7f;
        // A flipped cost or index is refused or still a valid hierarchy; never a panic.
        let _ = ContractionHierarchy::from_bytes(&bad, p);
    }

    #[test]
    fn load_or_build_detects_stale_caches() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("g.ch");
        let g1 = generate::grid(64, 1);
        let g2 = generate::grid(64, 2);
        let (_, o) = ContractionHierarchy::load_or_build(&g1, &path).expect("build");
        assert!(matches!(
            o,
            CacheOutcome::Built {
                replaced: None,
                written: Ok(())
            }
        ));
        let (_, o) = ContractionHierarchy::load_or_build(&g1, &path).expect("load");
        assert_eq!(o, CacheOutcome::Loaded);
        let (ch, o) = ContractionHierarchy::load_or_build(&g2, &path).expect("rebuild");
        assert!(matches!(
            o,
            CacheOutcome::Built {
                replaced: Some(_),
                ..
            }
        ));
        assert!(ch.fits(&g2));
        std::fs::write(&path, b"garbage").expect("write");
        let (_, o) = ContractionHierarchy::load_or_build(&g2, &path).expect("rebuild");
        assert!(matches!(
            o,
            CacheOutcome::Built {
                replaced: Some(_),
                ..
            }
        ));
    }
}

//! The branch-and-cut search over the tour LP (HiGHS, `highs` feature).
//!
//! One LP holds the degree equations, the pool of cuts and the columns priced in so
//! far; a node of the tree is a set of column bounds over it. Each node runs cutting
//! rounds (subtours exactly, then blossoms until the bound tails off), prices the
//! absent edges by reduced cost, and either closes (integral tour, or bound at the
//! incumbent) or branches on a fractional edge, chosen by strong branching near the
//! root and by pseudocosts below (reliability branching: an edge is probed by
//! strong branching until both its directions have been observed). Nodes are taken
//! best-bound first.
//!
//! Every bound is recomputed from the LP duals as a Lagrangian bound over *all*
//! edges, Σ b·y + Σ_e min(rc_e·lo_e, rc_e·hi_e), so it is valid whatever columns the
//! LP holds and however accurate the LP solve was (duals of the wrong sign are
//! clamped to zero). Reduced-cost fixing uses the same reduced costs.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use copath_framework::{Closure, Error, LimitClock, Result, StopReason};

use super::Settings;
use super::cuts::Cut;
use super::graph::TourGraph;
use super::heuristic::lp_guided_order;
use super::lp::{Lp, LpStatus};
use super::separation::{EPS, blossom_cuts, exact_blossoms, subtour_cuts};

/// What the search found.
#[derive(Debug, Clone)]
pub(crate) struct SearchResult {
    /// The best order and its cost.
    pub(crate) best: Option<(Vec<usize>, f64)>,
    /// A valid lower bound on the optimum (the incumbent's cost when proven).
    pub(crate) lower_bound: f64,
    /// Why the search stopped early, if it did.
    pub(crate) stopped: Option<StopReason>,
    /// Branch-and-bound nodes processed.
    pub(crate) nodes: u64,
    /// Lower bound at the end of the root.
    pub(crate) root_bound: f64,
    /// Cuts added in all (subtour, blossom).
    pub(crate) cuts: (usize, usize),
    /// LP solves.
    pub(crate) lp_solves: u64,
}

const NONE: u32 = u32::MAX;

/// An open node: its bound and the column bounds that define it.
#[derive(Debug, Clone)]
struct Node {
    bound: f64,
    depth: usize,
    /// (edge id u·n+v, value) fixings along the way from the root.
    fix: Vec<(usize, bool)>,
    /// The branching that made this node: (edge id, value, the parent's LP value of
    /// the edge, the parent's LP objective), for the pseudocosts.
    origin: Option<(usize, bool, f64, f64)>,
}

impl PartialEq for Node {
    fn eq(&self, o: &Self) -> bool {
        self.cmp(o) == Ordering::Equal
    }
}
impl Eq for Node {}
impl PartialOrd for Node {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Node {
    // BinaryHeap is a max-heap: the smallest bound first, then the deepest.
    fn cmp(&self, o: &Self) -> Ordering {
        o.bound
            .total_cmp(&self.bound)
            .then(self.depth.cmp(&o.depth))
    }
}

enum NodeEnd {
    /// Closed: no better tour below (bound given).
    Pruned,
    /// Fractional; branch on this edge, with these fixings below the node.
    Branch(usize, Vec<(usize, bool)>),
    /// The time limit hit inside the node.
    Stopped,
}

pub(crate) struct BranchAndCut<'a> {
    g: &'a TourGraph,
    c: &'a Closure,
    clock: &'a LimitClock,
    set: Settings,
    n: usize,
    lp: Lp,
    /// Column of each edge id, or NONE.
    col_of: Vec<u32>,
    /// Edge id of each column.
    edge_of: Vec<usize>,
    /// Global bounds per edge id (after fixings): (lo, hi).
    glob: Vec<(bool, bool)>,
    /// Cuts, row i + n.
    cuts: Vec<Cut>,
    /// Columns whose bounds the current node changed.
    applied: Vec<usize>,
    /// Reduced costs of every edge at the last pricing (dense, ∞ where no edge).
    rc: Vec<f64>,
    acc: Vec<f64>,
    /// Root bound and the reduced costs there, for fixing when the incumbent improves.
    root: Option<(f64, Vec<f64>)>,
    ub: f64,
    best: Option<Vec<usize>>,
    nodes: u64,
    lp_solves: u64,
    cut_count: (usize, usize),
    last_progress: f64,
    /// Pseudocosts per edge id: objective gain per unit change, summed, and the
    /// number of observations, down (index 0) and up (index 1).
    pseudo: Vec<[(f64, u32); 2]>,
}

impl<'a> BranchAndCut<'a> {
    pub(crate) fn new(
        g: &'a TourGraph,
        c: &'a Closure,
        clock: &'a LimitClock,
        set: Settings,
        incumbent: Option<(Vec<usize>, f64)>,
    ) -> Result<Self> {
        let n = g.len();
        let mut glob = vec![(false, true); n * n];
        for u in 0..n {
            for v in 0..n {
                if g.is_fixed(u, v) {
                    glob[u * n + v] = (true, true);
                } else if !g.has(u, v) {
                    glob[u * n + v] = (false, false);
                }
            }
        }
        let mut s = BranchAndCut {
            g,
            c,
            clock,
            set,
            n,
            lp: Lp::new()?,
            col_of: vec![NONE; n * n],
            edge_of: Vec::new(),
            glob,
            cuts: Vec::new(),
            applied: Vec::new(),
            rc: vec![f64::INFINITY; n * n],
            acc: vec![0.0; n * n],
            root: None,
            ub: f64::INFINITY,
            best: None,
            nodes: 0,
            lp_solves: 0,
            cut_count: (0, 0),
            last_progress: 0.0,
            pseudo: vec![[(0.0, 0); 2]; n * n],
        };
        for _ in 0..n {
            s.lp.add_row(2.0, 2.0, &[])?;
        }
        let mut initial = g.candidates(set.neighbours);
        if let Some((order, cost)) = incumbent {
            initial.extend(g.order_edges(&order));
            s.record(order, cost);
        }
        initial.sort_unstable();
        initial.dedup();
        for (u, v) in initial {
            s.add_column(u * n + v)?;
        }
        Ok(s)
    }

    /// Whether a bound proves that nothing strictly better than the incumbent exists.
    fn prunes(&self, bound: f64) -> bool {
        if !self.ub.is_finite() {
            return false;
        }
        if self.g.integral {
            bound > self.ub - 1.0 + 1e-6
        } else {
            bound >= self.ub - 1e-9 * self.ub.abs().max(1.0)
        }
    }

    fn record(&mut self, order: Vec<usize>, cost: f64) {
        if cost < self.ub {
            self.ub = cost;
            self.best = Some(order);
            self.fix_from_root();
        }
    }

    fn add_column(&mut self, e: usize) -> Result<()> {
        let n = self.n;
        let (u, v) = (e / n, e % n);
        let mut entries = vec![(u, 1.0), (v, 1.0)];
        for (i, cut) in self.cuts.iter().enumerate() {
            if cut.set.binary_search(&u).is_ok() && cut.set.binary_search(&v).is_ok() {
                entries.push((n + i, 1.0));
            }
        }
        let (lo, hi) = self.glob[e];
        let col = self.lp.add_col(
            self.g.cost(u, v),
            f64::from(u8::from(lo)),
            f64::from(u8::from(hi)),
            &entries,
        )?;
        self.col_of[e] = col as u32;
        self.edge_of.push(e);
        Ok(())
    }

    fn add_cut(&mut self, cut: Cut) -> Result<()> {
        let n = self.n;
        let mut inside = vec![false; n];
        for &v in &cut.set {
            inside[v] = true;
        }
        let mut entries = Vec::new();
        for (col, &e) in self.edge_of.iter().enumerate() {
            let (u, v) = (e / n, e % n);
            let mut coef = 0.0;
            if inside[u] && inside[v] {
                coef += 1.0;
            }
            if cut.teeth.binary_search(&(u, v)).is_ok() {
                coef += 1.0;
            }
            if coef != 0.0 {
                entries.push((col, coef));
            }
        }
        self.lp.add_row(f64::NEG_INFINITY, cut.rhs, &entries)?;
        if cut.is_blossom() {
            self.cut_count.1 += 1;
        } else {
            self.cut_count.0 += 1;
        }
        self.cuts.push(cut);
        Ok(())
    }

    /// Rebuilds the LP with the cuts that are tight or have a dual (cut purging).
    fn purge(&mut self) -> Result<()> {
        let n = self.n;
        let x = self.support();
        let keep: Vec<bool> = self
            .cuts
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let dual = self.lp.y.get(n + i).copied().unwrap_or(0.0);
                dual.abs() > 1e-9 || c.lhs(n, &x) > c.rhs - 1e-3
            })
            .collect();
        let cuts: Vec<Cut> = std::mem::take(&mut self.cuts)
            .into_iter()
            .zip(keep)
            .filter_map(|(c, k)| k.then_some(c))
            .collect();
        let edges = std::mem::take(&mut self.edge_of);
        for &e in &edges {
            self.col_of[e] = NONE;
        }
        self.lp = Lp::new()?;
        self.applied.clear();
        for _ in 0..n {
            self.lp.add_row(2.0, 2.0, &[])?;
        }
        for &e in &edges {
            self.add_column(e)?;
        }
        let counts = self.cut_count;
        for c in cuts {
            self.add_cut(c)?;
        }
        self.cut_count = counts;
        Ok(())
    }

    /// The LP point as (u, v, x) over the columns with a positive value.
    fn support(&self) -> Vec<(usize, usize, f64)> {
        let n = self.n;
        self.edge_of
            .iter()
            .zip(&self.lp.x)
            .filter(|&(_, &x)| x > EPS)
            .map(|(&e, &x)| (e / n, e % n, x.min(1.0)))
            .collect()
    }

    /// Sets the bounds of a node; false when they contradict the global fixings.
    fn apply(&mut self, fix: &[(usize, bool)]) -> Result<bool> {
        for col in std::mem::take(&mut self.applied) {
            let (lo, hi) = self.glob[self.edge_of[col]];
            self.lp
                .set_bounds(col, f64::from(u8::from(lo)), f64::from(u8::from(hi)))?;
        }
        for &(e, val) in fix {
            let (lo, hi) = self.glob[e];
            if (val && !hi) || (!val && lo) {
                return Ok(false);
            }
            if self.col_of[e] == NONE {
                self.add_column(e)?;
            }
            let col = self.col_of[e] as usize;
            let b = f64::from(u8::from(val));
            self.lp.set_bounds(col, b, b)?;
            self.applied.push(col);
        }
        Ok(true)
    }

    /// Bounds of an edge at the current node.
    fn bounds_of(&self, e: usize, fix: &[(usize, bool)]) -> (bool, bool) {
        fix.iter()
            .rev()
            .find(|f| f.0 == e)
            .map_or(self.glob[e], |&(_, v)| (v, v))
    }

    /// Prices every edge from the LP duals: fills `self.rc` and returns the valid
    /// Lagrangian bound at the node and the absent edges of negative reduced cost.
    fn price(&mut self, fix: &[(usize, bool)]) -> (f64, Vec<(f64, usize)>) {
        let n = self.n;
        let y = &self.lp.y;
        let mut bound = 0.0;
        for &yi in &y[..n] {
            bound += 2.0 * yi;
        }
        self.acc.iter_mut().for_each(|a| *a = 0.0);
        for (i, cut) in self.cuts.iter().enumerate() {
            let yr = y[n + i].min(0.0);
            if yr == 0.0 {
                continue;
            }
            bound += cut.rhs * yr;
            for (a, &u) in cut.set.iter().enumerate() {
                for &v in &cut.set[a + 1..] {
                    self.acc[u * n + v] += yr;
                }
            }
            for &(u, v) in &cut.teeth {
                self.acc[u * n + v] += yr;
            }
        }
        let mut fixmap: Vec<(usize, bool)> = fix.to_vec();
        fixmap.sort_unstable_by_key(|f| f.0);
        let mut enter = Vec::new();
        for u in 0..n {
            for v in u + 1..n {
                let e = u * n + v;
                if !self.g.has(u, v) {
                    continue;
                }
                let r = self.g.cost(u, v) - y[u] - y[v] - self.acc[e];
                self.rc[e] = r;
                let (lo, hi) = match fixmap.binary_search_by_key(&e, |f| f.0) {
                    Ok(p) => (fixmap[p].1, fixmap[p].1),
                    Err(_) => self.glob[e],
                };
                if r > 0.0 {
                    if lo {
                        bound += r;
                    }
                } else if hi {
                    bound += r;
                    if self.col_of[e] == NONE && r < -1e-9 {
                        enter.push((r, e));
                    }
                }
            }
        }
        (bound, enter)
    }

    /// Fixes edges to 0 for good from the root reduced costs and the incumbent.
    fn fix_from_root(&mut self) {
        let Some((rb, rc)) = self.root.take() else {
            return;
        };
        for (e, &r) in rc.iter().enumerate() {
            if r.is_finite() && r > 0.0 && !self.glob[e].0 && self.glob[e].1 && self.prunes(rb + r)
            {
                self.glob[e].1 = false;
                if let Some(col) = (self.col_of[e] != NONE).then_some(self.col_of[e] as usize) {
                    // Takes effect now; a node that fixed it to 1 is infeasible anyway.
                    let _ = self.lp.set_bounds(col, 0.0, 0.0);
                }
            }
        }
        self.root = Some((rb, rc));
    }

    fn solve_lp(&mut self) -> Result<LpStatus> {
        self.lp_solves += 1;
        // HiGHS measures its time limit over the life of the instance, not per solve:
        // the clock is checked between solves instead (each takes well under a second
        // at these sizes).
        self.lp.solve(None)
    }

    /// Runs the cutting and pricing loop of one node.
    fn process(&mut self, node: &Node) -> Result<(NodeEnd, f64)> {
        let root = node.depth == 0;
        let max_rounds = if root { 200 } else { self.set.node_rounds };
        let mut fix = node.fix.clone();
        let mut blossoms = true;
        let mut history: Vec<f64> = Vec::new();
        let mut bound = node.bound;
        // The Lagrangian bound of the last duals alone (reduced-cost fixing needs it).
        let mut lagr: f64;
        let mut rounds = 0;
        let mut widened = false;
        loop {
            if self.clock.time_up() {
                return Ok((NodeEnd::Stopped, bound));
            }
            match self.solve_lp()? {
                LpStatus::TimeLimit => return Ok((NodeEnd::Stopped, bound)),
                LpStatus::Infeasible => {
                    // Infeasible over the columns at hand: bring in every absent edge
                    // still allowed, then it is a proof.
                    // The cheapest 5n by the last reduced costs first, all of them
                    // on a second failure.
                    let mut absent: Vec<(f64, usize)> = (0..self.n * self.n)
                        .filter(|&e| {
                            let (u, v) = (e / self.n, e % self.n);
                            u < v && self.glob[e].1 && self.col_of[e] == NONE
                        })
                        .map(|e| (self.rc[e], e))
                        .collect();
                    if absent.is_empty() {
                        return Ok((NodeEnd::Pruned, f64::INFINITY));
                    }
                    if !widened && absent.len() > 5 * self.n {
                        absent.sort_by(|a, b| a.0.total_cmp(&b.0));
                        absent.truncate(5 * self.n);
                    }
                    widened = true;
                    for (_, e) in absent {
                        self.add_column(e)?;
                    }
                    continue;
                }
                LpStatus::Optimal => {}
            }
            if rounds == 0
                && let Some((e, val, frac, parent_obj)) = node.origin
            {
                let dist = if val { 1.0 - frac } else { frac };
                self.observe(e, val, (self.lp.objective - parent_obj).max(0.0), dist);
            }
            let (b, enter) = self.price(&fix);
            lagr = b;
            bound = bound.max(b);
            if self.prunes(bound) {
                return Ok((NodeEnd::Pruned, bound));
            }
            let x = self.support();
            let mut new_cuts = subtour_cuts(self.n, &x);
            rounds += 1;
            history.push(self.lp.objective);
            if new_cuts.is_empty() && blossoms && rounds < max_rounds {
                new_cuts = self.blossoms(&x);
                if history.len() > 3 {
                    let old = history[history.len() - 4];
                    if self.lp.objective - old < 1e-5 * old.abs().max(1.0) {
                        blossoms = false;
                    }
                }
            }
            if !new_cuts.is_empty() {
                for c in new_cuts {
                    self.add_cut(c)?;
                }
                continue;
            }
            if !enter.is_empty() {
                let mut enter = enter;
                enter.sort_by(|a, b| a.0.total_cmp(&b.0));
                enter.truncate(self.n.max(50));
                for (_, e) in enter {
                    self.add_column(e)?;
                }
                continue;
            }
            // Cuts and columns settled: the LP optimum is a valid bound up to its
            // tolerances; `bound` is the safe one.
            // An LP-guided tour at every node: its local search is O(k²) a pass on
            // directed closures too, and an early optimum saves strong branching on
            // nodes it would prune (road-M100-0: 201 → 113 nodes).
            if let Some((order, cost)) = lp_guided_order(self.g, self.c, &x) {
                self.record(order, cost);
                if self.prunes(bound) {
                    return Ok((NodeEnd::Pruned, bound));
                }
            }
            let integral = x.iter().all(|e| e.2 > 1.0 - EPS);
            if integral {
                let edges: Vec<(usize, usize)> = x.iter().map(|e| (e.0, e.1)).collect();
                let order = self.g.tour_order(&edges).ok_or_else(|| Error::Backend {
                    strategy: "bnc".into(),
                    backend: "highs".into(),
                    message: "an integral LP point without violated subtours is not a tour".into(),
                })?;
                let cost = self.c.order_cost(&order);
                self.record(order, cost);
                return Ok((NodeEnd::Pruned, bound));
            }
            // Reduced-cost fixing below this node.
            if self.ub.is_finite() {
                for col in 0..self.edge_of.len() {
                    let e = self.edge_of[col];
                    let (lo, hi) = self.bounds_of(e, &fix);
                    if lo == hi {
                        continue;
                    }
                    let r = self.rc[e];
                    if r > 0.0 && self.prunes(lagr + r) {
                        fix.push((e, false));
                    } else if r < 0.0 && self.prunes(lagr - r) {
                        fix.push((e, true));
                    }
                }
            }
            if root {
                self.root = Some((lagr, self.rc.clone()));
                self.fix_from_root();
                for &(e, v) in &fix {
                    let g = &mut self.glob[e];
                    if v { g.0 = true } else { g.1 = false }
                }
                fix.clear();
            }
            let branch = self.choose_branch(&x, &fix, node.depth)?;
            return Ok(match branch {
                Some(e) => (NodeEnd::Branch(e, fix), bound),
                None => (NodeEnd::Stopped, bound),
            });
        }
    }

    /// Blossoms at `x`: the Padberg–Hong heuristic, or with `exact-blossoms` the
    /// exact separation too; on a directed closure the same again at the point
    /// projected onto the terminals, lifted back.
    fn blossoms(&self, x: &[(usize, usize, f64)]) -> Vec<Cut> {
        let exact = self.set.exact_blossoms;
        let mut cuts = blossom_cuts(self.n, x);
        if exact {
            cuts.extend(exact_blossoms(self.n, x));
        }
        if self.g.is_directed() {
            let y = self.g.project(x);
            let t = self.g.terminals();
            let mut projected = blossom_cuts(t, &y);
            if exact {
                projected.extend(exact_blossoms(t, &y));
            }
            cuts.extend(projected.iter().map(|c| self.g.lift(c)));
        }
        cuts
    }

    /// Records an observed objective gain of branching edge `e` to `val` over a
    /// change of `dist` in its value.
    fn observe(&mut self, e: usize, val: bool, gain: f64, dist: f64) {
        if dist > EPS && gain.is_finite() {
            let p = &mut self.pseudo[e][usize::from(val)];
            p.0 += gain / dist;
            p.1 += 1;
        }
    }

    /// The pseudocost estimate of the gains (down, up) of branching on `e` at value
    /// `val`, `None` while a direction has no observation; `avg` fills in for it.
    fn estimate(&self, e: usize, val: f64, avg: [f64; 2]) -> ([f64; 2], bool) {
        let p = self.pseudo[e];
        let per = |d: usize| {
            if p[d].1 > 0 {
                p[d].0 / f64::from(p[d].1)
            } else {
                avg[d]
            }
        };
        (
            [per(0) * val, per(1) * (1.0 - val)],
            p[0].1 > 0 && p[1].1 > 0,
        )
    }

    /// The branching edge, by reliability branching: full strong branching on the
    /// `strong` fractional edges closest to ½ down to depth `strong-depth`; below,
    /// pseudocosts, strong branching only the candidates whose pseudocosts have no
    /// observation yet in some direction (at most `strong` of them, and stopping
    /// when the best has not changed for 4). Scores are the product of the two
    /// gains.
    ///
    /// ## References
    /// - T. Achterberg, T. Koch, A. Martin, "Branching rules revisited", Operations
    ///   Research Letters 33(1), 2005.
    fn choose_branch(
        &mut self,
        x: &[(usize, usize, f64)],
        fix: &[(usize, bool)],
        depth: usize,
    ) -> Result<Option<usize>> {
        let n = self.n;
        let mut frac: Vec<(f64, usize, f64)> = x
            .iter()
            .filter(|e| e.2 < 1.0 - EPS)
            .map(|&(u, v, val)| ((val - 0.5).abs(), u * n + v, val))
            .collect();
        frac.sort_by(|a, b| {
            a.0.total_cmp(&b.0).then(
                self.g
                    .cost(b.1 / n, b.1 % n)
                    .total_cmp(&self.g.cost(a.1 / n, a.1 % n)),
            )
        });
        if frac.is_empty() {
            return Ok(None);
        }
        let k = self.set.strong_candidates;
        if k <= 1 || frac.len() == 1 {
            return Ok(Some(frac[0].1));
        }
        let full = depth < self.set.strong_depth;
        // Average pseudocosts over every observed edge, for the unobserved.
        let mut avg = [1.0; 2];
        for (d, a) in avg.iter_mut().enumerate() {
            let (sum, count) = self
                .pseudo
                .iter()
                .filter(|p| p[d].1 > 0)
                .fold((0.0, 0u32), |acc, p| {
                    (acc.0 + p[d].0 / f64::from(p[d].1), acc.1 + 1)
                });
            if count > 0 {
                *a = sum / f64::from(count);
            }
        }
        let score = |g: [f64; 2]| g[0].max(1e-6) * g[1].max(1e-6);
        let mut best: Option<(f64, usize)> = None;
        let mut to_probe = Vec::new();
        for (i, &(_, e, val)) in frac.iter().enumerate() {
            let (gains, reliable) = self.estimate(e, val, avg);
            if (full && i < k) || (!full && !reliable && to_probe.len() < k) {
                to_probe.push((e, val));
            } else if best.is_none_or(|b| score(gains) > b.0) {
                best = Some((score(gains), e));
            }
        }
        if to_probe.is_empty() {
            return Ok(best.map(|b| b.1));
        }
        let base = self.lp.objective;
        let saved = (self.lp.x.clone(), self.lp.y.clone(), base);
        let mut unchanged = 0;
        for (e, val) in to_probe {
            let col = self.col_of[e] as usize;
            let (lo, hi) = self.bounds_of(e, fix);
            let mut child = [0.0; 2];
            for (i, b) in [0.0, 1.0].into_iter().enumerate() {
                self.lp.set_bounds(col, b, b)?;
                child[i] = match self.solve_lp()? {
                    LpStatus::Optimal => {
                        let gain = (self.lp.objective - base).max(0.0);
                        self.observe(e, i == 1, gain, if i == 1 { 1.0 - val } else { val });
                        gain
                    }
                    LpStatus::Infeasible => 1e12,
                    LpStatus::TimeLimit => 0.0,
                };
            }
            self.lp
                .set_bounds(col, f64::from(u8::from(lo)), f64::from(u8::from(hi)))?;
            if best.is_none_or(|b| score(child) > b.0) {
                best = Some((score(child), e));
                unchanged = 0;
            } else {
                unchanged += 1;
                if !full && unchanged >= 4 {
                    break;
                }
            }
            if self.clock.time_up() {
                break;
            }
        }
        (self.lp.x, self.lp.y, self.lp.objective) = saved;
        Ok(best.map(|b| b.1))
    }

    fn progress(&mut self, open: &BinaryHeap<Node>, force: bool) {
        if !self.set.progress {
            return;
        }
        let t = self.clock.elapsed().as_secs_f64();
        if !force && t - self.last_progress < 2.0 {
            return;
        }
        self.last_progress = t;
        let lb = open.peek().map_or(self.ub, |nd| nd.bound.min(self.ub));
        let gap = if self.ub.is_finite() && self.ub != 0.0 {
            100.0 * (self.ub - lb) / self.ub.abs()
        } else {
            f64::INFINITY
        };
        eprintln!(
            "bnc: {t:8.2}s  nodes {:>7}  open {:>6}  bound {lb:.6}  incumbent {:.6}  gap {gap:.3}%  cuts {}+{}  cols {}  rows {}",
            self.nodes,
            open.len(),
            self.ub,
            self.cut_count.0,
            self.cut_count.1,
            self.lp.num_cols(),
            self.lp.num_rows(),
        );
    }

    /// Runs the search to the proof or to a limit.
    pub(crate) fn run(mut self) -> Result<SearchResult> {
        let mut open = BinaryHeap::new();
        // Costs are ≥ 0: 0 bounds every tour before any LP.
        open.push(Node {
            bound: 0.0,
            depth: 0,
            fix: Vec::new(),
            origin: None,
        });
        let mut stopped = None;
        let mut root_bound = 0.0;
        // The smallest bound of a node left unfinished by a stop.
        let mut cut_short = f64::INFINITY;
        // Depth first, then best bound: the child on the side the LP leans to is
        // processed at once (its LP is a few pivots from the parent's), the other
        // waits in the best-bound queue.
        let mut next: Option<Node> = None;
        while let Some(node) = next.take().or_else(|| open.pop()) {
            if self.prunes(node.bound) {
                continue;
            }
            if self.clock.nodes_exhausted(self.nodes) {
                stopped = Some(StopReason::NodeLimit);
                cut_short = node.bound;
                break;
            }
            if self.clock.time_up() {
                stopped = Some(StopReason::TimeLimit);
                cut_short = node.bound;
                break;
            }
            self.nodes += 1;
            if self.cuts.len() > 4 * self.n + 200 {
                self.purge()?;
            }
            if !self.apply(&node.fix)? {
                continue;
            }
            let (end, bound) = self.process(&node)?;
            if node.depth == 0 {
                root_bound = bound;
                if self.set.progress {
                    eprintln!(
                        "bnc: root bound {bound:.6} (incumbent {:.6}) after {:.2}s, {}+{} cuts",
                        self.ub,
                        self.clock.elapsed().as_secs_f64(),
                        self.cut_count.0,
                        self.cut_count.1
                    );
                }
                if self.cuts.len() > 2 * self.n {
                    self.purge()?;
                }
            }
            match end {
                NodeEnd::Pruned => {}
                NodeEnd::Stopped => {
                    stopped = Some(StopReason::TimeLimit);
                    cut_short = bound;
                    break;
                }
                NodeEnd::Branch(e, fix) => {
                    let col = self.col_of[e] as usize;
                    let frac = self.lp.x.get(col).copied().unwrap_or(0.5);
                    let parent_obj = self.lp.objective;
                    let up = frac >= 0.5;
                    for val in [!up, up] {
                        let mut f = fix.clone();
                        f.push((e, val));
                        let child = Node {
                            bound,
                            depth: node.depth + 1,
                            fix: f,
                            origin: Some((e, val, frac, parent_obj)),
                        };
                        if val == up && self.set.plunge {
                            next = Some(child);
                        } else {
                            open.push(child);
                        }
                    }
                }
            }
            self.progress(&open, false);
        }
        self.progress(&open, true);
        let open_min = open.iter().map(|nd| nd.bound).fold(cut_short, f64::min);
        let lower_bound = if stopped.is_some() {
            open_min.min(self.ub)
        } else {
            self.ub
        };
        let best = self.best.take().map(|o| (o, self.ub));
        Ok(SearchResult {
            best,
            lower_bound,
            stopped,
            nodes: self.nodes,
            root_bound,
            cuts: self.cut_count,
            lp_solves: self.lp_solves,
        })
    }
}

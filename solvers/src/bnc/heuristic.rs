//! Incumbents for `bnc`: the local-search order of [`crate::bounders`] at the start,
//! then LP-guided tours during the search (greedy on the LP values, fragments joined
//! nearest-first, then 2-opt and Or-opt over the closure).

use copath_framework::Closure;

use super::graph::TourGraph;
use super::separation::{EPS, UnionFind};
use crate::bounders::{improve, iterated, nearest_order};

/// Whether [`improve`] is affordable on `k` terminals. Its passes are O(k²) on
/// every closure now (the asymmetric 2-opt sums the reversed arcs incrementally),
/// but it runs at every tree node: directed closures above 300 terminals, never
/// measured with it, keep the LP-guided tours unimproved.
fn local_search_affordable(c: &Closure) -> bool {
    let k = c.mandatory_count();
    c.is_symmetric() || k <= 300
}

/// The start incumbent: nearest neighbour, then the iterated local search with as
/// many kicks as a budget of move evaluations allows.
pub(crate) fn initial_order(c: &Closure) -> (Vec<usize>, f64) {
    let mut order = nearest_order(c);
    let k = order.len();
    if !local_search_affordable(c) {
        let cost = c.order_cost(&order);
        return (order, cost);
    }
    // A kick costs a local-search pass or two, O(k²): 5·10⁶ move evaluations in all.
    let (per_kick, budget) = (k * k, 5_000_000);
    let kicks = crate::bounders::default_kicks(k).min(budget / per_kick.max(1));
    let cost = iterated(c, &mut order, kicks, 0x5eed);
    (order, cost)
}

/// An order from LP values: edges taken greedily by value (then cost) into a path
/// cover, fragments chained nearest-first, the order then improved by local search.
/// `None` when the fragments cannot be joined through existing edges.
pub(crate) fn lp_guided_order(
    g: &TourGraph,
    c: &Closure,
    x: &[(usize, usize, f64)],
) -> Option<(Vec<usize>, f64)> {
    let n = g.len();
    let mut sorted: Vec<(usize, usize, f64)> = x.iter().copied().filter(|e| e.2 > EPS).collect();
    sorted.sort_by(|a, b| {
        let fa = g.is_fixed(a.0, a.1);
        let fb = g.is_fixed(b.0, b.1);
        fb.cmp(&fa)
            .then(b.2.total_cmp(&a.2))
            .then(g.cost(a.0, a.1).total_cmp(&g.cost(b.0, b.1)))
    });
    let mut deg = vec![0u8; n];
    let mut uf = UnionFind::new(n);
    let mut adj = vec![Vec::with_capacity(2); n];
    let mut edges = Vec::with_capacity(n);
    for &(u, v, _) in &sorted {
        if deg[u] < 2 && deg[v] < 2 && uf.union(u, v) {
            deg[u] += 1;
            deg[v] += 1;
            adj[u].push(v);
            adj[v].push(u);
            edges.push((u, v));
        }
    }
    // Fixed edges the greedy could not take make the cover useless.
    if sorted
        .iter()
        .any(|e| g.is_fixed(e.0, e.1) && !edges.contains(&(e.0, e.1)))
    {
        return None;
    }
    // Fragments as (end, other end).
    let mut seen = vec![false; n];
    let mut frags: Vec<(usize, usize)> = Vec::new();
    for s in 0..n {
        if seen[s] || deg[s] == 2 {
            continue;
        }
        let (mut prev, mut at) = (usize::MAX, s);
        seen[s] = true;
        loop {
            let next = adj[at].iter().copied().find(|&w| w != prev);
            match next {
                Some(w) if !seen[w] => {
                    seen[w] = true;
                    prev = at;
                    at = w;
                }
                _ => break,
            }
        }
        frags.push((s, at));
    }
    if frags.is_empty() {
        return None; // a cycle already: the greedy never closes one, so unreachable
    }
    let mut used = vec![false; frags.len()];
    used[0] = true;
    let first = frags[0].0;
    let mut cur = frags[0].1;
    for _ in 1..frags.len() {
        let mut best: Option<(f64, usize, bool)> = None;
        for (f, &(a, b)) in frags.iter().enumerate() {
            if used[f] {
                continue;
            }
            for (entry, flip) in [(a, false), (b, true)] {
                if g.has(cur, entry) {
                    let w = g.cost(cur, entry);
                    if best.is_none_or(|bb| w < bb.0) {
                        best = Some((w, f, flip));
                    }
                }
            }
        }
        let (_, f, flip) = best?;
        used[f] = true;
        let (a, b) = frags[f];
        let (entry, exit) = if flip { (b, a) } else { (a, b) };
        edges.push((cur.min(entry), cur.max(entry)));
        cur = exit;
    }
    if !g.has(cur, first) {
        return None;
    }
    edges.push((cur.min(first), cur.max(first)));
    for e in &mut edges {
        *e = (e.0.min(e.1), e.0.max(e.1));
    }
    let mut order = g.tour_order(&edges)?;
    let cost = if local_search_affordable(c) {
        improve(c, &mut order)
    } else {
        c.order_cost(&order)
    };
    cost.is_finite().then_some((order, cost))
}

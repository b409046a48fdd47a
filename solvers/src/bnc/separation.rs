//! Separation of subtour and blossom cuts at a fractional point of the tour LP.
//!
//! Subtours are separated **exactly**: the connected components of the support graph
//! first (each component is violated when there are several); on a connected support,
//! Padberg–Rinaldi shrinking of edges at 1 followed by the Stoer–Wagner global minimum
//! cut, keeping every phase cut below 2 (the global minimum is one of them, so a
//! violated subtour is found whenever one exists). Blossoms by the Padberg–Hong
//! odd-component heuristic.
//!
//! ## References
//! - M. Padberg, G. Rinaldi, "Facet identification for the symmetric traveling
//!   salesman polytope", Mathematical Programming 47, 1990; "A branch-and-cut algorithm
//!   for the resolution of large-scale symmetric traveling salesman problems", SIAM
//!   Review 33(1), 1991 (shrinking).
//! - M. Padberg, S. Hong, "On the symmetric travelling salesman problem: a computational
//!   study", Mathematical Programming Study 12, 1980 (odd components as blossoms).
//! - M. Stoer, F. Wagner, "A simple min-cut algorithm", JACM 44(4), 1997.
//! - D. Applegate, R. Bixby, V. Chvátal, W. Cook, *The Traveling Salesman Problem: A
//!   Computational Study*, Princeton 2006 (ch. 6–7, the same cascade in Concorde).

use super::cuts::Cut;

/// Values below this count as zero, above 1 − this as one.
pub(crate) const EPS: f64 = 1e-6;
/// A subtour cut is violated when x(δ(S)) < 2 − this.
pub(crate) const VIOLATION: f64 = 1e-4;

/// Disjoint sets (petgraph's union–find with rank and path compression).
pub(crate) type UnionFind = petgraph::unionfind::UnionFind<usize>;

/// The connected components of the support graph (edges with x > EPS).
pub(crate) fn components(n: usize, x: &[(usize, usize, f64)]) -> Vec<Vec<usize>> {
    let mut uf = UnionFind::new(n);
    for &(u, v, val) in x {
        if val > EPS {
            uf.union(u, v);
        }
    }
    let mut by_root: Vec<Vec<usize>> = vec![Vec::new(); n];
    for v in 0..n {
        let r = uf.find_mut(v);
        by_root[r].push(v);
    }
    by_root.into_iter().filter(|c| !c.is_empty()).collect()
}

/// Violated subtour cuts at `x`; empty exactly when x(δ(S)) ≥ 2 − [`VIOLATION`] for
/// every proper nonempty S.
///
/// # Complexity
/// O(n + m) for the components; O(n'³) for Stoer–Wagner on the n' nodes left after
/// shrinking.
pub(crate) fn subtour_cuts(n: usize, x: &[(usize, usize, f64)]) -> Vec<Cut> {
    let comps = components(n, x);
    if comps.len() > 1 {
        let mut cuts: Vec<Cut> = comps.into_iter().map(|c| Cut::subtour(c, n)).collect();
        dedup(&mut cuts);
        return cuts;
    }
    // Shrink edges at 1 (Padberg–Rinaldi): with every degree at 2, a violated cut that
    // separates the two ends of a 1-edge can be moved to one that does not.
    let mut uf = UnionFind::new(n);
    for &(u, v, val) in x {
        if val >= 1.0 - EPS {
            uf.union(u, v);
        }
    }
    let mut id = vec![usize::MAX; n];
    let mut members: Vec<Vec<usize>> = Vec::new();
    for v in 0..n {
        let r = uf.find_mut(v);
        if id[r] == usize::MAX {
            id[r] = members.len();
            members.push(Vec::new());
        }
        id[v] = id[r];
        members[id[v]].push(v);
    }
    let m = members.len();
    if m < 2 {
        return Vec::new();
    }
    let mut w = vec![0.0f64; m * m];
    for &(u, v, val) in x {
        let (a, b) = (id[u], id[v]);
        if a != b && val > EPS {
            w[a * m + b] += val;
            w[b * m + a] += val;
        }
    }
    let mut cuts = Vec::new();
    for set in stoer_wagner_phase_cuts(m, &mut w, &mut members, 2.0 - VIOLATION) {
        cuts.push(Cut::subtour(set, n));
    }
    dedup(&mut cuts);
    cuts
}

/// Runs Stoer–Wagner on the dense weights `w` (m × m, destroyed) with node groups
/// `members`; returns the groups of every phase cut lighter than `limit`.
fn stoer_wagner_phase_cuts(
    m: usize,
    w: &mut [f64],
    members: &mut [Vec<usize>],
    limit: f64,
) -> Vec<Vec<usize>> {
    let mut alive: Vec<usize> = (0..m).collect();
    let mut out = Vec::new();
    let mut key = vec![0.0f64; m];
    let mut added = vec![false; m];
    while alive.len() > 1 {
        for &v in &alive {
            key[v] = 0.0;
            added[v] = false;
        }
        let mut prev = alive[0];
        let mut last = alive[0];
        added[last] = true;
        for &v in &alive {
            key[v] += w[last * m + v];
        }
        for _ in 1..alive.len() {
            let mut best = usize::MAX;
            for &v in &alive {
                if !added[v] && (best == usize::MAX || key[v] > key[best]) {
                    best = v;
                }
            }
            prev = last;
            last = best;
            added[best] = true;
            for &v in &alive {
                if !added[v] {
                    key[v] += w[best * m + v];
                }
            }
        }
        // The cut of the phase: `last` against everything else.
        if key[last] < limit {
            out.push(members[last].clone());
        }
        // Merge `last` into `prev`.
        let moved = std::mem::take(&mut members[last]);
        members[prev].extend(moved);
        for &v in &alive {
            let add = w[last * m + v];
            w[prev * m + v] += add;
            w[v * m + prev] += add;
        }
        w[prev * m + prev] = 0.0;
        alive.retain(|&v| v != last);
    }
    out
}

/// Violated blossoms by the Padberg–Hong odd-component heuristic: each component H of
/// the fractional edges, with the edges at 1 leaving H as teeth.
pub(crate) fn blossom_cuts(n: usize, x: &[(usize, usize, f64)]) -> Vec<Cut> {
    let mut uf = UnionFind::new(n);
    let mut frac_node = vec![false; n];
    for &(u, v, val) in x {
        if val > EPS && val < 1.0 - EPS {
            uf.union(u, v);
            frac_node[u] = true;
            frac_node[v] = true;
        }
    }
    let mut one_edges: Vec<Vec<usize>> = vec![Vec::new(); n];
    for &(u, v, val) in x {
        if val >= 1.0 - EPS {
            one_edges[u].push(v);
            one_edges[v].push(u);
        }
    }
    let mut groups: Vec<Vec<usize>> = vec![Vec::new(); n];
    for v in (0..n).filter(|&v| frac_node[v]) {
        let r = uf.find_mut(v);
        groups[r].push(v);
    }
    let mut cuts = Vec::new();
    let mut inside = vec![false; n];
    for handle in groups.into_iter().filter(|g| g.len() >= 3) {
        let mut handle = handle;
        for &v in &handle {
            inside[v] = true;
        }
        // Teeth; an outside node with two teeth joins the handle (parity unchanged).
        loop {
            let mut hits: Vec<(usize, usize)> = Vec::new();
            for &v in &handle {
                for &w in &one_edges[v] {
                    if !inside[w] {
                        hits.push((w, v));
                    }
                }
            }
            hits.sort_unstable();
            let shared: Vec<usize> = hits
                .windows(2)
                .filter(|p| p[0].0 == p[1].0)
                .map(|p| p[0].0)
                .collect();
            if shared.is_empty() {
                let teeth: Vec<(usize, usize)> =
                    hits.iter().map(|&(w, v)| (w.min(v), w.max(v))).collect();
                if teeth.len() >= 3 && teeth.len() % 2 == 1 {
                    let cut = Cut::blossom(handle.clone(), teeth);
                    if cut.lhs(n, x) > cut.rhs + VIOLATION {
                        cuts.push(cut);
                    }
                }
                break;
            }
            for w in shared {
                if !inside[w] {
                    inside[w] = true;
                    handle.push(w);
                }
            }
        }
        for &v in &handle {
            inside[v] = false;
        }
    }
    cuts
}

/// Maximum flow on an undirected graph (Dinic), for the Gomory–Hu tree of
/// [`exact_blossoms`]: arcs in pairs (2k, 2k + 1), one per direction of an edge.
struct MaxFlow {
    head: Vec<usize>,
    cap: Vec<f64>,
    adj: Vec<Vec<usize>>,
    level: Vec<u32>,
    iter: Vec<usize>,
}

impl MaxFlow {
    fn new(m: usize, edges: &[(usize, usize, f64)]) -> MaxFlow {
        let mut f = MaxFlow {
            head: Vec::with_capacity(2 * edges.len()),
            cap: Vec::with_capacity(2 * edges.len()),
            adj: vec![Vec::new(); m],
            level: vec![0; m],
            iter: vec![0; m],
        };
        for &(u, v, _) in edges {
            f.adj[u].push(f.head.len());
            f.head.push(v);
            f.adj[v].push(f.head.len());
            f.head.push(u);
        }
        f.cap = vec![0.0; f.head.len()];
        f
    }

    /// The minimum s–t cut: its value and the source side.
    fn min_cut(&mut self, edges: &[(usize, usize, f64)], s: usize, t: usize) -> (f64, Vec<bool>) {
        for (k, &(_, _, w)) in edges.iter().enumerate() {
            self.cap[2 * k] = w;
            self.cap[2 * k + 1] = w;
        }
        let m = self.adj.len();
        let mut flow = 0.0;
        loop {
            // Levels by breadth-first search over residual arcs.
            self.level.iter_mut().for_each(|l| *l = u32::MAX);
            self.level[s] = 0;
            let mut queue = std::collections::VecDeque::from([s]);
            while let Some(u) = queue.pop_front() {
                for &a in &self.adj[u] {
                    let v = self.head[a];
                    if self.cap[a] > FLOW_EPS && self.level[v] == u32::MAX {
                        self.level[v] = self.level[u] + 1;
                        queue.push_back(v);
                    }
                }
            }
            if self.level[t] == u32::MAX {
                break;
            }
            self.iter.iter_mut().for_each(|i| *i = 0);
            loop {
                let pushed = self.augment(s, t, f64::INFINITY);
                if pushed <= FLOW_EPS {
                    break;
                }
                flow += pushed;
            }
        }
        let side = (0..m).map(|v| self.level[v] != u32::MAX).collect();
        (flow, side)
    }

    fn augment(&mut self, u: usize, t: usize, limit: f64) -> f64 {
        if u == t {
            return limit;
        }
        while self.iter[u] < self.adj[u].len() {
            let a = self.adj[u][self.iter[u]];
            let v = self.head[a];
            if self.cap[a] > FLOW_EPS && self.level[v] == self.level[u] + 1 {
                let d = self.augment(v, t, limit.min(self.cap[a]));
                if d > FLOW_EPS {
                    self.cap[a] -= d;
                    self.cap[a ^ 1] += d;
                    return d;
                }
            }
            self.iter[u] += 1;
        }
        0.0
    }
}

/// Capacities below this count as saturated in [`MaxFlow`].
const FLOW_EPS: f64 = 1e-9;

/// The most violated blossom of each fundamental cut of a Gomory–Hu tree, exact
/// separation of the (generalised) blossom inequalities
/// x(E(H)) + x(F) ≤ |H| + (|F| − 1)/2, F ⊆ δ(H) odd, after Letchford, Reinelt &
/// Theis: the tree is built for the weights min(x_e, 1 − x_e), and some fundamental
/// cut of it carries a most violated blossom when one exists; on each cut the best
/// F takes the edges above ½, flipping the one nearest ½ when that count is even.
///
/// Teeth need not be disjoint: for a 0/1 point of degree 2, x(δ(H)) is even, so
/// x(δ(H) \ F) + |F| − x(F) is odd, hence ≥ 1 — the inequality above.
///
/// # Complexity
/// n − 1 maximum flows (Gusfield) on the support graph.
///
/// ## References
/// - M. Padberg, M. R. Rao, "Odd minimum cut-sets and b-matchings", Mathematics of
///   Operations Research 7(1), 1982.
/// - A. Letchford, G. Reinelt, D. Theis, "Odd minimum cut sets and b-matchings
///   revisited", SIAM Journal on Discrete Mathematics 22(4), 2008.
/// - D. Gusfield, "Very simple methods for all pairs network flow analysis", SIAM
///   Journal on Computing 19(1), 1990.
pub(crate) fn exact_blossoms(n: usize, x: &[(usize, usize, f64)]) -> Vec<Cut> {
    let support: Vec<(usize, usize, f64)> = x.iter().copied().filter(|e| e.2 > EPS).collect();
    let weighted: Vec<(usize, usize, f64)> = support
        .iter()
        .map(|&(u, v, val)| (u, v, val.min(1.0 - val).max(0.0)))
        .filter(|e| e.2 > EPS)
        .collect();
    if n < 3 {
        return Vec::new();
    }
    // Gusfield's Gomory–Hu tree: parent p[v], cut value as the edge v–p[v].
    let mut flow = MaxFlow::new(n, &weighted);
    let mut p = vec![0usize; n];
    let mut candidates: Vec<Vec<bool>> = Vec::with_capacity(2 * n);
    for s in 1..n {
        let t = p[s];
        let (_, side) = flow.min_cut(&weighted, s, t);
        for i in 0..n {
            if i != s && side[i] && p[i] == t {
                p[i] = s;
            }
        }
        if side[p[t]] && p[t] != t {
            p[s] = p[t];
            p[t] = s;
        }
        candidates.push(side);
    }
    // The fundamental cuts of the tree: each node's subtree.
    let mut children = vec![Vec::new(); n];
    let root = (0..n).find(|&v| p[v] == v).unwrap_or(0);
    for v in 0..n {
        if p[v] != v {
            children[p[v]].push(v);
        }
    }
    for v in (0..n).filter(|&v| v != root) {
        let mut inside = vec![false; n];
        let mut stack = vec![v];
        while let Some(u) = stack.pop() {
            inside[u] = true;
            stack.extend(children[u].iter().copied());
        }
        candidates.push(inside);
    }
    let mut cuts = Vec::new();
    for inside in candidates {
        let size = inside.iter().filter(|&&b| b).count();
        if size < 2 || size > n - 2 {
            continue;
        }
        let mut total = 0.0;
        let mut teeth = Vec::new();
        let mut flip: Option<(f64, usize)> = None;
        let mut crossing = Vec::new();
        for &(u, v, val) in &support {
            if inside[u] == inside[v] {
                continue;
            }
            let k = crossing.len();
            crossing.push((u.min(v), u.max(v)));
            if val > 0.5 {
                total += 1.0 - val;
                teeth.push(k);
            } else {
                total += val;
            }
            let d = (1.0 - 2.0 * val).abs();
            if flip.is_none_or(|f| d < f.0) {
                flip = Some((d, k));
            }
        }
        if teeth.len() % 2 == 0 {
            let Some((d, k)) = flip else { continue };
            total += d;
            match teeth.iter().position(|&j| j == k) {
                Some(at) => {
                    teeth.swap_remove(at);
                }
                None => teeth.push(k),
            }
        }
        if total >= 1.0 - VIOLATION {
            continue;
        }
        let mut handle: Vec<usize> = (0..n).filter(|&v| inside[v]).collect();
        if 2 * handle.len() > n {
            handle = (0..n).filter(|&v| !inside[v]).collect();
        }
        let cut = Cut::blossom(handle, teeth.into_iter().map(|k| crossing[k]).collect());
        if cut.lhs(n, x) > cut.rhs + VIOLATION {
            cuts.push(cut);
        }
    }
    dedup(&mut cuts);
    cuts
}

/// Removes duplicate cuts.
fn dedup(cuts: &mut Vec<Cut>) {
    cuts.sort_by(|a, b| a.set.cmp(&b.set).then(a.teeth.cmp(&b.teeth)));
    cuts.dedup_by(|a, b| a.set == b.set && a.teeth == b.teeth);
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// x(δ(S)) for S given as a bit mask.
    fn cut_value(mask: u32, x: &[(usize, usize, f64)]) -> f64 {
        x.iter()
            .filter(|&&(u, v, _)| ((mask >> u) & 1) != ((mask >> v) & 1))
            .map(|&(_, _, val)| val)
            .sum()
    }

    fn brute_min_cut(n: usize, x: &[(usize, usize, f64)]) -> f64 {
        (1..(1u32 << n) - 1)
            .map(|m| cut_value(m, x))
            .fold(f64::INFINITY, f64::min)
    }

    fn delta(cut: &Cut, n: usize, x: &[(usize, usize, f64)]) -> f64 {
        let mask = cut.set.iter().fold(0u32, |m, &v| m | (1 << v));
        assert!(cut.set.len() < n && !cut.set.is_empty());
        cut_value(mask, x)
    }

    prop_compose! {
        /// A fractional point with every degree exactly 2: a random convex combination
        /// of two permutations' cycle covers (each a union of cycles of length ≥ 3 or
        /// a tour), so subtours are likely.
        fn degree_two_point()(n in 5usize..11, p in proptest::collection::vec(any::<u32>(), 22),
                              split in proptest::collection::vec(3usize..6, 4), lam in 0.1f64..0.9)
            -> (usize, Vec<(usize, usize, f64)>) {
            let covers: Vec<Vec<(usize, usize)>> = (0..2).map(|c| {
                // A random permutation cut into cycles of the given lengths.
                let mut perm: Vec<usize> = (0..n).collect();
                for i in (1..n).rev() {
                    let j = (p[c * 11 + i] as usize) % (i + 1);
                    perm.swap(i, j);
                }
                let mut edges = Vec::new();
                let mut start = 0;
                let mut k = 0;
                while start < n {
                    let mut len = split[(k + c) % 4].min(n - start);
                    if n - start - len < 3 { len = n - start; }
                    for i in 0..len {
                        let (a, b) = (perm[start + i], perm[start + (i + 1) % len]);
                        edges.push((a.min(b), a.max(b)));
                    }
                    start += len;
                    k += 1;
                }
                edges
            }).collect();
            let mut x: Vec<(usize, usize, f64)> = Vec::new();
            for (c, w) in [(0, lam), (1, 1.0 - lam)] {
                for &(u, v) in &covers[c] {
                    match x.iter_mut().find(|e| e.0 == u && e.1 == v) {
                        Some(e) => e.2 += w,
                        None => x.push((u, v, w)),
                    }
                }
            }
            (n, x)
        }
    }

    proptest! {
        /// Exactness: a violated subtour is reported iff the brute-force minimum cut
        /// is below 2, every reported cut is violated, and the minimum is among them.
        #[test]
        fn subtour_separation_is_exact((n, x) in degree_two_point()) {
            let best = brute_min_cut(n, &x);
            let cuts = subtour_cuts(n, &x);
            prop_assert_eq!(cuts.is_empty(), best >= 2.0 - VIOLATION, "min cut {}", best);
            let mut found = f64::INFINITY;
            for c in &cuts {
                let d = delta(c, n, &x);
                prop_assert!(d < 2.0 - VIOLATION, "reported cut of value {}", d);
                found = found.min(d);
            }
            if !cuts.is_empty() {
                prop_assert!((found - best).abs() < 1e-9, "found {} best {}", found, best);
            }
        }

        /// Exact blossoms: one is reported iff brute force over every handle (with
        /// the best odd F ⊆ δ(H)) finds a violated one, and each reported is violated.
        #[test]
        fn blossom_separation_is_exact((n, x) in degree_two_point()) {
            let mut best = f64::INFINITY;
            for mask in 1..(1u32 << n) - 1 {
                let (mut total, mut odd, mut flip) = (0.0, false, f64::INFINITY);
                for &(u, v, val) in &x {
                    if ((mask >> u) & 1) != ((mask >> v) & 1) {
                        total += val.min(1.0 - val);
                        odd ^= val > 0.5;
                        flip = flip.min((1.0 - 2.0 * val).abs());
                    }
                }
                if !odd {
                    total += flip;
                }
                best = best.min(total);
            }
            let cuts = exact_blossoms(n, &x);
            for c in &cuts {
                prop_assert!(c.lhs(n, &x) > c.rhs + VIOLATION, "{:?}", c);
                prop_assert!(c.teeth.len() % 2 == 1);
            }
            prop_assert_eq!(!cuts.is_empty(), best < 1.0 - VIOLATION, "best {}", best);
        }

        /// Every blossom reported is violated and has an odd number (≥ 3) of teeth.
        #[test]
        fn blossoms_are_violated((n, x) in degree_two_point()) {
            for c in blossom_cuts(n, &x) {
                prop_assert!(c.lhs(n, &x) > c.rhs + VIOLATION);
                prop_assert!(c.teeth.len() % 2 == 1 && c.teeth.len() >= 3);
            }
        }
    }

    #[test]
    fn two_triangles_give_their_subtours() {
        let x = [
            (0, 1, 1.0),
            (1, 2, 1.0),
            (0, 2, 1.0),
            (3, 4, 1.0),
            (4, 5, 1.0),
            (3, 5, 1.0),
        ];
        // One cut per component (the two are the same cut under the degree
        // equations; both are valid rows).
        let cuts = subtour_cuts(6, &x);
        assert!(!cuts.is_empty() && cuts.len() <= 2, "{cuts:?}");
        assert!(cuts.iter().all(|c| c.set.len() == 3), "{cuts:?}");
    }

    #[test]
    fn connected_point_with_a_light_cut() {
        // Two paths 0-1-2 and 3-4-5 at 1, closed by half edges, joined by two half
        // edges: every degree 2, connected, x(δ({0, 1, 2})) = 1.
        let x = [
            (0, 1, 1.0),
            (1, 2, 1.0),
            (0, 2, 0.5),
            (3, 4, 1.0),
            (4, 5, 1.0),
            (3, 5, 0.5),
            (0, 3, 0.5),
            (2, 5, 0.5),
        ];
        let cuts = subtour_cuts(6, &x);
        assert!(!cuts.is_empty());
        assert!(cuts.iter().all(|c| c.set.len() == 3));
    }

    #[test]
    fn the_classic_blossom_is_found() {
        // Triangle 0-1-2 at 1/2, teeth 0-3, 1-4, 2-5 at 1, outer triangle 3-4-5 at 1/2.
        let x = [
            (0, 1, 0.5),
            (1, 2, 0.5),
            (0, 2, 0.5),
            (0, 3, 1.0),
            (1, 4, 1.0),
            (2, 5, 1.0),
            (3, 4, 0.5),
            (4, 5, 0.5),
            (3, 5, 0.5),
        ];
        assert!(subtour_cuts(6, &x).is_empty());
        let b = blossom_cuts(6, &x);
        assert!(!b.is_empty());
        assert!(!exact_blossoms(6, &x).is_empty());
    }
}

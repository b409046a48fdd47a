//! The tour problem behind a closure: a symmetric graph on which the s→t Hamiltonian
//! path becomes a Hamiltonian cycle.
//!
//! - Symmetric closure: one node per terminal; the edge dest–start is *fixed* to 1 at
//!   cost 0 (with s = t the closure already holds two copies of the depot joined by a
//!   zero edge, so the same construction gives the closed tour).
//! - Asymmetric closure: the 2n-node transformation (Jonker & Volgenant 1983): terminal
//!   i becomes in(i) = 2i and out(i) = 2i + 1 joined by a fixed edge; the arc i→j becomes
//!   the edge out(i)–in(j) of cost c(i, j); the arc dest→start is fixed. Every
//!   Hamiltonian cycle alternates fixed and arc edges, i.e. is a directed tour.
//!
//! ## References
//! - R. Jonker, T. Volgenant, "Transforming asymmetric into symmetric traveling
//!   salesman problems", Operations Research Letters 2(4), 1983.

use copath_framework::Closure;

use super::cuts::Cut;

/// A symmetric tour instance: dense costs (∞ = no edge) and the edges fixed to 1.
#[derive(Debug, Clone)]
pub(crate) struct TourGraph {
    n: usize,
    t: usize,
    directed: bool,
    cost: Vec<f64>,
    fixed: Vec<bool>,
    /// Whether every finite cost is an integer (bounds may be rounded up).
    pub(crate) integral: bool,
}

impl TourGraph {
    /// The tour graph of a closure (2n nodes when the closure is asymmetric).
    pub(crate) fn new(c: &Closure) -> TourGraph {
        let t = c.len();
        let dest = c.dest_index();
        let directed = !c.is_symmetric();
        let n = if directed { 2 * t } else { t };
        let mut g = TourGraph {
            n,
            t,
            directed,
            cost: vec![f64::INFINITY; n * n],
            fixed: vec![false; n * n],
            integral: true,
        };
        let set = |g: &mut TourGraph, u: usize, v: usize, w: f64, fixed: bool| {
            g.cost[u * n + v] = w;
            g.cost[v * n + u] = w;
            g.fixed[u * n + v] = fixed;
            g.fixed[v * n + u] = fixed;
            if w.is_finite() && (w.fract() != 0.0 || w.abs() >= 1e15) {
                g.integral = false;
            }
        };
        if directed {
            for i in 0..t {
                set(&mut g, 2 * i, 2 * i + 1, 0.0, true);
            }
            for i in 0..t {
                for j in 0..t {
                    // Nothing enters the start or leaves dest but the fixed arc.
                    if i == j || j == 0 || i == dest {
                        continue;
                    }
                    let w = c.cost(i, j);
                    if w.is_finite() && !(i == 0 && j == dest) {
                        set(&mut g, 2 * i + 1, 2 * j, w, false);
                    }
                }
            }
            set(&mut g, 2 * dest + 1, 0, 0.0, true);
        } else {
            for i in 0..t {
                for j in i + 1..t {
                    let w = c.cost(i, j);
                    if w.is_finite() && !(i == 0 && j == dest) {
                        set(&mut g, i, j, w, false);
                    }
                }
            }
            set(&mut g, 0, dest, 0.0, true);
        }
        g
    }

    /// Number of nodes of the tour problem.
    pub(crate) fn len(&self) -> usize {
        self.n
    }

    /// Whether this is the 2n-node transformation of an asymmetric closure.
    pub(crate) fn is_directed(&self) -> bool {
        self.directed
    }

    /// Cost of edge u–v (∞ when there is none).
    #[inline]
    pub(crate) fn cost(&self, u: usize, v: usize) -> f64 {
        self.cost[u * self.n + v]
    }

    /// Whether edge u–v exists.
    #[inline]
    pub(crate) fn has(&self, u: usize, v: usize) -> bool {
        u != v && self.cost[u * self.n + v].is_finite()
    }

    /// Whether edge u–v is fixed to 1.
    #[inline]
    pub(crate) fn is_fixed(&self, u: usize, v: usize) -> bool {
        self.fixed[u * self.n + v]
    }

    /// Number of terminals (nodes of the closure).
    pub(crate) fn terminals(&self) -> usize {
        self.t
    }

    /// The point projected onto the terminals' undirected graph (2n-node
    /// transformation only): y(i, j) = x(i→j) + x(j→i), the closing arc included.
    ///
    /// Every directed Hamiltonian cycle projects onto an undirected one, so every
    /// inequality valid for the symmetric tour polytope holds for y (lift it back
    /// with [`TourGraph::lift`]). On near-symmetric costs these are the cuts that
    /// close the gap: the transformed graph's own blossoms are rare (its pair
    /// edges sit at 1).
    pub(crate) fn project(&self, x: &[(usize, usize, f64)]) -> Vec<(usize, usize, f64)> {
        debug_assert!(self.directed);
        let t = self.t;
        let mut y = vec![0.0f64; t * t];
        for &(u, v, val) in x {
            let (a, b) = (u / 2, v / 2);
            if a != b {
                y[a.min(b) * t + a.max(b)] += val;
            }
        }
        let mut out = Vec::new();
        for a in 0..t {
            for b in a + 1..t {
                let val = y[a * t + b];
                if val > 0.0 {
                    out.push((a, b, val.min(1.0)));
                }
            }
        }
        out
    }

    /// A cut of the projected point lifted onto the 2n-node graph: a handle H becomes
    /// {in(i), out(i) : i ∈ H}, whose inside holds the |H| pair edges besides the
    /// arcs within H, so the right-hand side grows by |H|; an edge i–j of the
    /// projection becomes its two arcs.
    pub(crate) fn lift(&self, cut: &Cut) -> Cut {
        debug_assert!(self.directed);
        let mut set: Vec<usize> = cut.set.iter().flat_map(|&i| [2 * i, 2 * i + 1]).collect();
        set.sort_unstable();
        let mut teeth: Vec<(usize, usize)> = Vec::with_capacity(2 * cut.teeth.len());
        for &(a, b) in &cut.teeth {
            for (u, v) in [(2 * a + 1, 2 * b), (2 * b + 1, 2 * a)] {
                teeth.push((u.min(v), u.max(v)));
            }
        }
        teeth.sort_unstable();
        Cut {
            rhs: cut.rhs + cut.set.len() as f64,
            set,
            teeth,
        }
    }

    /// The candidate edges of the sparse LP: the fixed edges and, per node, its
    /// `k` cheapest edges.
    pub(crate) fn candidates(&self, k: usize) -> Vec<(usize, usize)> {
        let mut out = Vec::new();
        let mut row: Vec<(f64, usize)> = Vec::with_capacity(self.n);
        for u in 0..self.n {
            row.clear();
            row.extend(
                (0..self.n)
                    .filter(|&v| self.has(u, v) && !self.is_fixed(u, v))
                    .map(|v| (self.cost(u, v), v)),
            );
            let take = k.min(row.len());
            if take > 0 && take < row.len() {
                row.select_nth_unstable_by(take - 1, |a, b| a.0.total_cmp(&b.0));
            }
            for &(_, v) in &row[..take] {
                out.push((u.min(v), u.max(v)));
            }
            for v in 0..self.n {
                if u < v && self.is_fixed(u, v) {
                    out.push((u, v));
                }
            }
        }
        out.sort_unstable();
        out.dedup();
        out
    }

    /// The tour edges (u < v) of a service order (mandatory terminals `1..=k`).
    pub(crate) fn order_edges(&self, order: &[usize]) -> Vec<(usize, usize)> {
        let dest = self.t - 1;
        let mut seq = Vec::with_capacity(order.len() + 2);
        seq.push(0);
        seq.extend_from_slice(order);
        seq.push(dest);
        let mut out = Vec::with_capacity(self.n);
        let mut push = |u: usize, v: usize| out.push((u.min(v), u.max(v)));
        if self.directed {
            for i in 0..self.t {
                push(2 * i, 2 * i + 1);
            }
            for w in seq.windows(2) {
                push(2 * w[0] + 1, 2 * w[1]);
            }
            push(2 * dest + 1, 0);
        } else {
            for w in seq.windows(2) {
                push(w[0], w[1]);
            }
            push(0, dest);
        }
        out
    }

    /// The service order of a tour given as edges, or `None` when the edges are not
    /// one Hamiltonian cycle through the fixed edges.
    pub(crate) fn tour_order(&self, edges: &[(usize, usize)]) -> Option<Vec<usize>> {
        let n = self.n;
        if edges.len() != n {
            return None;
        }
        let mut adj = vec![[usize::MAX; 2]; n];
        for &(u, v) in edges {
            for (a, b) in [(u, v), (v, u)] {
                let slot = adj[a].iter_mut().find(|s| **s == usize::MAX)?;
                *slot = b;
            }
        }
        let dest = self.t - 1;
        // Walk from the start away from the fixed closing edge.
        let (first, closing) = if self.directed {
            (0, 2 * dest + 1)
        } else {
            (0, dest)
        };
        if !adj[first].contains(&closing) {
            return None;
        }
        let mut order = Vec::with_capacity(self.t);
        let mut prev = closing;
        let mut at = first;
        for _ in 0..n {
            let next = if adj[at][0] == prev {
                adj[at][1]
            } else {
                adj[at][0]
            };
            if next == usize::MAX {
                return None;
            }
            prev = at;
            at = next;
            if at == first {
                break;
            }
            let term = if self.directed {
                if at % 2 == 1 {
                    continue;
                }
                at / 2
            } else {
                at
            };
            if term != 0 && term != dest {
                order.push(term);
            }
        }
        if at != first || order.len() != self.t - 2 {
            return None;
        }
        // In the directed graph the walk must traverse in(i) before out(i).
        if self.directed && adj[0][0] != 1 && adj[0][1] != 1 {
            return None;
        }
        Some(order)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn closure(m: Vec<f64>) -> Closure {
        let t = (m.len() as f64).sqrt() as usize;
        Closure::from_matrix((0..t as u32).collect(), m)
    }

    #[test]
    fn lifted_cuts_keep_their_slack() {
        let t = 6;
        let mut m = vec![0.0; t * t];
        for i in 0..t {
            for j in 0..t {
                m[i * t + j] = if i == j {
                    0.0
                } else {
                    (i * 7 + j * 3 % 5) as f64
                };
            }
        }
        let g = TourGraph::new(&closure(m));
        assert!(g.is_directed());
        // Two directed tours mixed half and half, as an LP point of the 2n graph.
        let mut x: Vec<(usize, usize, f64)> = Vec::new();
        for order in [vec![1, 2, 3, 4], vec![3, 1, 4, 2]] {
            for (u, v) in g.order_edges(&order) {
                match x.iter_mut().find(|e| (e.0, e.1) == (u, v)) {
                    Some(e) => e.2 += 0.5,
                    None => x.push((u, v, 0.5)),
                }
            }
        }
        let y = g.project(&x);
        let total: f64 = y.iter().map(|e| e.2).sum();
        assert!((total - t as f64).abs() < 1e-9, "{y:?}");
        for cut in [
            Cut::subtour(vec![1, 2, 3], t),
            Cut::blossom(vec![1, 2, 3], vec![(0, 1), (2, 5), (3, 4)]),
        ] {
            let lifted = g.lift(&cut);
            let (a, b) = (cut.lhs(t, &y) - cut.rhs, lifted.lhs(2 * t, &x) - lifted.rhs);
            assert!((a - b).abs() < 1e-9, "{a} vs {b}");
        }
    }

    #[test]
    fn orders_round_trip_symmetric_and_directed() {
        let sym = closure(vec![
            0., 1., 2., 3., 4., 1., 0., 1., 2., 3., 2., 1., 0., 1., 2., 3., 2., 1., 0., 1., 4., 3.,
            2., 1., 0.,
        ]);
        let mut asym_m = vec![0.0; 25];
        for i in 0..5 {
            for j in 0..5 {
                asym_m[i * 5 + j] = if i == j { 0.0 } else { (i * 7 + j * 3) as f64 };
            }
        }
        let asym = closure(asym_m);
        for c in [&sym, &asym] {
            let g = TourGraph::new(c);
            assert_eq!(g.is_directed(), !c.is_symmetric());
            for order in [vec![1, 2, 3], vec![3, 1, 2], vec![2, 3, 1]] {
                let e = g.order_edges(&order);
                assert_eq!(e.len(), g.len());
                assert!(e.iter().all(|&(u, v)| g.has(u, v)));
                let cost: f64 = e.iter().map(|&(u, v)| g.cost(u, v)).sum();
                assert_eq!(cost, c.order_cost(&order));
                assert_eq!(g.tour_order(&e), Some(order));
            }
        }
    }
}

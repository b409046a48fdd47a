//! The Held–Karp Lagrangian spanning-tree bound for the remaining Hamiltonian path.
//!
//! The rest of a service order is a Hamiltonian path from `v` through R to `dest`: a
//! spanning tree of D = {v} ∪ R ∪ {dest} in which `v` and `dest` have degree 1 and every
//! other node degree 2. Relaxing the degree constraints with multipliers λ gives
//! L(λ) = MST(c_xy + λ_x + λ_y) − Σ_x λ_x·target_x ≤ optimum, maximised by subgradient
//! ascent. This is the 1-tree bound of Held and Karp adapted to a path with fixed ends;
//! the multipliers of a tree node warm-start its children.
//!
//! ## References
//! - M. Held, R. M. Karp, "The traveling-salesman problem and minimum spanning trees",
//!   Operations Research 18, 1970; part II, Math. Programming 1, 1971.
//! - T. Volgenant, R. Jonker, "A branch and bound algorithm for the symmetric traveling
//!   salesman problem based on the 1-tree relaxation", EJOR 9, 1982 (warm-started
//!   multipliers, step-size schedule).

use copath_framework::Closure;

/// Settings of the subgradient ascent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OneTree {
    /// Iterations at the root, where the multipliers start from zero.
    pub root_iterations: usize,
    /// Iterations at every other tree node (warm-started).
    pub child_iterations: usize,
}

impl Default for OneTree {
    fn default() -> Self {
        OneTree {
            root_iterations: 60,
            child_iterations: 15,
        }
    }
}

/// The bound of one tree node.
#[derive(Debug, Clone, PartialEq)]
pub struct OneTreeResult {
    /// The best Lagrangian value found (a valid lower bound on the remaining cost).
    pub bound: f64,
    /// When the spanning tree of some iteration was itself a Hamiltonian path from `v`
    /// to `dest`: the order of R along it, which is then an optimal completion.
    pub completion: Option<Vec<usize>>,
    /// For each entry `r` of the remaining set (in the order given): a lower bound on
    /// the completion whose first step is `v → r`, from the best tree by edge exchange
    /// (forcing `v–r` into the tree costs its weight minus the heaviest tree edge on the
    /// tree path between them). Empty when the node was pruned or solved.
    pub child_bounds: Vec<f64>,
}

/// Reusable buffers for the Prim step.
#[derive(Debug, Clone, Default)]
pub struct OneTreeBuffers {
    key: Vec<f64>,
    parent: Vec<usize>,
    in_tree: Vec<bool>,
    degree: Vec<i32>,
    nodes: Vec<usize>,
    base: Vec<f64>,
    lam: Vec<f64>,
    rest: Vec<usize>,
    best_parent: Vec<usize>,
    best_lambda: Vec<f64>,
    heaviest: Vec<f64>,
    stack: Vec<usize>,
}

impl OneTree {
    /// Maximises L(λ) for the path from `v` through `rem` to dest, starting from the
    /// multipliers in `lambda` (indexed by terminal, updated in place). Stops early as
    /// soon as the bound reaches `ub` (the node can be pruned), or when the tree is a
    /// Hamiltonian path (the bound is then exact).
    ///
    /// With `integral` set (all closure costs are integers) the bound is rounded up.
    ///
    /// # Complexity
    /// O(iterations · |D|²).
    #[allow(clippy::too_many_arguments)]
    pub fn bound(
        &self,
        c: &Closure,
        v: usize,
        rem: &[usize],
        lambda: &mut [f64],
        ub: f64,
        root: bool,
        integral: bool,
        buf: &mut OneTreeBuffers,
    ) -> OneTreeResult {
        let clock = copath_framework::LimitClock::unlimited();
        self.bound_within(c, v, rem, lambda, ub, root, integral, buf, &clock)
    }

    /// [`OneTree::bound`], stopping its subgradient iterations when `clock`'s time is
    /// up (every iteration's tree is a valid bound, so the best so far is returned): at
    /// |M| = 400 the root's iterations alone take a fifth of a second.
    #[allow(clippy::too_many_arguments)]
    pub fn bound_within(
        &self,
        c: &Closure,
        v: usize,
        rem: &[usize],
        lambda: &mut [f64],
        ub: f64,
        root: bool,
        integral: bool,
        buf: &mut OneTreeBuffers,
        clock: &copath_framework::LimitClock,
    ) -> OneTreeResult {
        let dest = c.dest_index();
        if rem.is_empty() {
            return OneTreeResult {
                bound: c.cost(v, dest),
                completion: Some(Vec::new()),
                child_bounds: Vec::new(),
            };
        }
        // Local indices: 0 = v, 1 = dest, 2.. = rem.
        let d = &mut buf.nodes;
        d.clear();
        d.push(v);
        d.push(dest);
        d.extend_from_slice(rem);
        let m = d.len();
        let target = |i: usize| if i < 2 { 1 } else { 2 };
        let iterations = if root {
            self.root_iterations
        } else {
            self.child_iterations
        };
        let round = |x: f64| if integral { (x - 1e-6).ceil() } else { x };
        let mut best = f64::NEG_INFINITY;
        let mut mu = if root { 2.0 } else { 1.0 };
        let mut since_improved = 0;
        buf.key.resize(m, 0.0);
        buf.parent.resize(m, 0);
        buf.in_tree.resize(m, false);
        buf.degree.resize(m, 0);
        // Local copies: the cost matrix over D (v–dest and the diagonal excluded) and
        // the multipliers, so the inner loops index flat arrays.
        buf.base.clear();
        for i in 0..m {
            for j in 0..m {
                let excluded = i == j || (i < 2 && j < 2);
                buf.base.push(if excluded {
                    f64::INFINITY
                } else {
                    c.cost(d[i], d[j])
                });
            }
        }
        buf.lam.clear();
        buf.lam.extend(d.iter().map(|&x| lambda[x]));
        // Only large trees read the clock: a small one's iterations take microseconds,
        // and the clock read would cost a visible share of them.
        let reads_clock = m >= 64;
        for it in 0..iterations.max(1) {
            if reads_clock && it > 0 && clock.time_up() {
                break;
            }
            // Prim on the complete graph over D with costs c + λ_x + λ_y, scanning only
            // the nodes not yet in the tree.
            for i in 0..m {
                buf.key[i] = f64::INFINITY;
                buf.degree[i] = 0;
            }
            buf.rest.clear();
            buf.rest.extend(1..m);
            let mut tree = 0.0;
            let mut u = 0;
            loop {
                let (row, lu) = (&buf.base[u * m..u * m + m], buf.lam[u]);
                let mut pick = usize::MAX;
                let mut best_key = f64::INFINITY;
                for (pos, &i) in buf.rest.iter().enumerate() {
                    let w = row[i] + lu + buf.lam[i];
                    if w < buf.key[i] {
                        buf.key[i] = w;
                        buf.parent[i] = u;
                    }
                    if buf.key[i] < best_key {
                        best_key = buf.key[i];
                        pick = pos;
                    }
                }
                if buf.rest.is_empty() {
                    break;
                }
                if pick == usize::MAX {
                    // Some terminal is unreachable from the rest: no completion exists.
                    return OneTreeResult {
                        bound: f64::INFINITY,
                        completion: None,
                        child_bounds: Vec::new(),
                    };
                }
                u = buf.rest.swap_remove(pick);
                tree += best_key;
                buf.degree[u] += 1;
                buf.degree[buf.parent[u]] += 1;
            }
            let mut value = tree;
            let mut norm2 = 0.0;
            for i in 0..m {
                value -= buf.lam[i] * f64::from(target(i));
                let g = f64::from(buf.degree[i] - target(i));
                norm2 += g * g;
            }
            if best == f64::NEG_INFINITY || value > best + 1e-12 * best.abs().max(1.0) {
                best = value;
                since_improved = 0;
                buf.best_parent.clear();
                buf.best_parent.extend_from_slice(&buf.parent[..m]);
                buf.best_lambda.clear();
                buf.best_lambda.extend_from_slice(&buf.lam[..m]);
            } else {
                since_improved += 1;
                if since_improved >= 5 {
                    mu *= 0.5;
                    since_improved = 0;
                }
            }
            if norm2 == 0.0 {
                // The tree is a Hamiltonian path v → … → dest: walk it.
                // Undirected adjacency from parent links.
                let mut adj = vec![Vec::with_capacity(2); m];
                for i in 1..m {
                    adj[i].push(buf.parent[i]);
                    adj[buf.parent[i]].push(i);
                }
                let mut order = Vec::with_capacity(m - 2);
                let (mut prev, mut at) = (usize::MAX, 0);
                loop {
                    let nxt = adj[at].iter().copied().find(|&x| x != prev);
                    match nxt {
                        Some(x) if x != 1 => {
                            order.push(d[x]);
                            prev = at;
                            at = x;
                        }
                        _ => break,
                    }
                }
                if order.len() == m - 2 {
                    return OneTreeResult {
                        bound: round(best),
                        completion: Some(order),
                        child_bounds: Vec::new(),
                    };
                }
            }
            if round(best) >= ub {
                break;
            }
            if mu < 1e-4 || norm2 == 0.0 {
                break;
            }
            let goal = if ub.is_finite() {
                ub
            } else {
                best.abs() * 1.05 + 1.0
            };
            let step = mu * (goal - value).max(1e-9 * goal.abs().max(1.0)) / norm2;
            for i in 0..m {
                buf.lam[i] += step * f64::from(buf.degree[i] - target(i));
            }
        }
        // The children start from the multipliers of the best bound.
        for (i, &x) in d.iter().enumerate() {
            lambda[x] = buf.best_lambda[i];
        }
        if round(best) >= ub {
            return OneTreeResult {
                bound: round(best),
                completion: None,
                child_bounds: Vec::new(),
            };
        }
        // Edge exchange on the best tree: heaviest edge on the tree path from v (local 0).
        let w = |i: usize, j: usize| c.cost(d[i], d[j]) + buf.best_lambda[i] + buf.best_lambda[j];
        let mut adj_head = vec![usize::MAX; m];
        let mut adj_next = vec![usize::MAX; m];
        // Children lists from parent links (the tree is rooted at local 0).
        for (i, next) in adj_next.iter_mut().enumerate().skip(1) {
            let p = buf.best_parent[i];
            *next = adj_head[p];
            adj_head[p] = i;
        }
        buf.heaviest.clear();
        buf.heaviest.resize(m, f64::NEG_INFINITY);
        buf.stack.clear();
        buf.stack.push(0);
        while let Some(x) = buf.stack.pop() {
            let mut ch = adj_head[x];
            while ch != usize::MAX {
                buf.heaviest[ch] = buf.heaviest[x].max(w(x, ch));
                buf.stack.push(ch);
                ch = adj_next[ch];
            }
        }
        let child_bounds = (2..m)
            .map(|i| round(best + w(0, i) - buf.heaviest[i]))
            .collect();
        OneTreeResult {
            bound: round(best),
            completion: None,
            child_bounds,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square_closure() -> Closure {
        // start 0 and dest 5 at the ends of a line of points 0..=5: optimum 5.
        let pts = [0.0f64, 3.0, 1.0, 4.0, 2.0, 5.0];
        let t = pts.len();
        let mut m = vec![0.0; t * t];
        for i in 0..t {
            for j in 0..t {
                m[i * t + j] = (pts[i] - pts[j]).abs();
            }
        }
        Closure::from_matrix((0..t as u32).collect(), m)
    }

    #[test]
    fn bound_is_valid_and_finds_the_path() {
        let c = square_closure();
        let mut lambda = vec![0.0; c.len()];
        let r = OneTree::default().bound(
            &c,
            0,
            &[1, 2, 3, 4],
            &mut lambda,
            f64::INFINITY,
            true,
            true,
            &mut OneTreeBuffers::default(),
        );
        assert!(r.bound <= 5.0 + 1e-9, "{r:?}");
        assert_eq!(r.completion, Some(vec![2, 4, 1, 3]));
    }
}

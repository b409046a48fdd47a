//! Cuts of the tour LP and the pool that holds them.
//!
//! Every cut has the form x(E(S)) + x(T) ≤ rhs: the edges inside a node set S plus an
//! explicit edge list T, each with coefficient 1.
//! - Subtour elimination (Dantzig, Fulkerson & Johnson 1954): x(E(S)) ≤ |S| − 1, which
//!   under the degree equations is x(δ(S)) ≥ 2; S is stored as the smaller side.
//! - Blossom (Edmonds 1965; a 2-matching inequality): handle H, an odd number of
//!   disjoint teeth T ⊆ δ(H): x(E(H)) + x(T) ≤ |H| + (|T| − 1)/2.
//!
//! The "inside a set" form lets a column that enters the LP later (pricing) find its
//! coefficient in O(1) per cut and lets reduced costs of all absent edges be priced by
//! one pass over the pairs of each cut with a nonzero dual.

/// One cut x(E(set)) + x(teeth) ≤ rhs.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Cut {
    /// The node set, sorted.
    pub(crate) set: Vec<usize>,
    /// Extra edges (u < v) with coefficient 1, each with exactly one end in `set`.
    pub(crate) teeth: Vec<(usize, usize)>,
    /// The right-hand side.
    pub(crate) rhs: f64,
}

impl Cut {
    /// The subtour elimination cut of `set` (either side of the cut; the smaller is
    /// kept) in a graph of `n` nodes.
    pub(crate) fn subtour(mut set: Vec<usize>, n: usize) -> Cut {
        set.sort_unstable();
        if 2 * set.len() > n {
            let mut inside = vec![false; n];
            for &v in &set {
                inside[v] = true;
            }
            set = (0..n).filter(|&v| !inside[v]).collect();
        }
        let rhs = set.len() as f64 - 1.0;
        Cut {
            set,
            teeth: Vec::new(),
            rhs,
        }
    }

    /// The blossom with handle `handle` and teeth `teeth` (odd count).
    pub(crate) fn blossom(mut handle: Vec<usize>, mut teeth: Vec<(usize, usize)>) -> Cut {
        handle.sort_unstable();
        teeth.sort_unstable();
        let rhs = handle.len() as f64 + ((teeth.len() - 1) / 2) as f64;
        Cut {
            set: handle,
            teeth,
            rhs,
        }
    }

    /// Whether this is a blossom (it has teeth).
    pub(crate) fn is_blossom(&self) -> bool {
        !self.teeth.is_empty()
    }

    /// Left-hand side at a point given by its edges (u < v) and values.
    pub(crate) fn lhs(&self, n: usize, x: &[(usize, usize, f64)]) -> f64 {
        let mut inside = vec![false; n];
        for &v in &self.set {
            inside[v] = true;
        }
        x.iter()
            .map(|&(u, v, val)| {
                let mut c = 0.0;
                if inside[u] && inside[v] {
                    c += 1.0;
                }
                if self.teeth.binary_search(&(u.min(v), u.max(v))).is_ok() {
                    c += 1.0;
                }
                c * val
            })
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn subtour_keeps_the_smaller_side() {
        let c = Cut::subtour(vec![5, 1, 2, 3, 4], 7);
        assert_eq!(c.set, vec![0, 6]);
        assert_eq!(c.rhs, 1.0);
        let b = Cut::blossom(vec![2, 0, 1], vec![(2, 5), (0, 3), (1, 4)]);
        assert_eq!(b.rhs, 4.0);
        // A triangle at 1/2 with three teeth at 1: 1.5 + 3 > 4.
        let x = [
            (0, 1, 0.5),
            (1, 2, 0.5),
            (0, 2, 0.5),
            (0, 3, 1.0),
            (1, 4, 1.0),
            (2, 5, 1.0),
        ];
        assert_eq!(b.lhs(6, &x), 4.5);
    }
}

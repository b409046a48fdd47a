//! What both formulations take from the precedence pairs: the pairs between terminal
//! indices, their transitive closure, and the range of service positions each
//! mandatory terminal can take.
//!
//! Positions are `1..=k` over the mandatory terminals `1..=k` (the start is served at
//! 0, the destination at `k + 1`). A terminal with `p` strict ancestors (terminals that
//! must be served before it, directly or through a chain of pairs) and `q` strict
//! descendants is served at a position in `1 + p ..= k − q` in every feasible order;
//! these ranges, and the arcs they rule out, are valid cuts, so the formulations may
//! use them freely.

use copath_framework::Problem;

/// The precedence structure of a problem, over terminal indices.
#[derive(Debug, Clone)]
pub(crate) struct Ordering {
    k: usize,
    /// Direct pairs `(a, b)`: `a` is served before `b`; deduplicated.
    pairs: Vec<(usize, usize)>,
    /// `before[a * (k + 2) + b]`: `a ≠ b` and `a` must be served before `b` (transitively).
    before: Vec<bool>,
    /// Earliest and latest position of each terminal (index 0 and k + 1 unused).
    range: Vec<(usize, usize)>,
}

impl Ordering {
    /// The ordering of `problem`'s pairs.
    pub(crate) fn new(problem: &Problem) -> Ordering {
        let mut pairs = Vec::new();
        for (b, preds) in problem.predecessors().iter().enumerate() {
            for &a in preds {
                pairs.push((a, b));
            }
        }
        Ordering::from_pairs(problem.mandatory().len(), pairs)
    }

    /// The ordering of `pairs` between the mandatory terminals `1..=k`.
    pub(crate) fn from_pairs(k: usize, mut pairs: Vec<(usize, usize)>) -> Ordering {
        let t = k + 2;
        pairs.sort_unstable();
        pairs.dedup();
        // Transitive closure by a search from each terminal along the pairs (k is at
        // most a few hundred here).
        let mut succ: Vec<Vec<usize>> = vec![Vec::new(); t];
        for &(a, b) in &pairs {
            succ[a].push(b);
        }
        let mut before = vec![false; t * t];
        for a in 0..t {
            let mut stack = succ[a].clone();
            while let Some(b) = stack.pop() {
                if b != a && !std::mem::replace(&mut before[a * t + b], true) {
                    stack.extend_from_slice(&succ[b]);
                }
            }
        }
        let mut range = vec![(0, 0); t];
        for (i, r) in range.iter_mut().enumerate().take(k + 1).skip(1) {
            let ancestors = (1..=k).filter(|&a| before[a * t + i]).count();
            let descendants = (1..=k).filter(|&b| before[i * t + b]).count();
            *r = (1 + ancestors, k.saturating_sub(descendants));
        }
        Ordering {
            k,
            pairs,
            before,
            range,
        }
    }

    /// True when there is no pair: the formulations then add nothing.
    pub(crate) fn is_empty(&self) -> bool {
        self.pairs.is_empty()
    }

    /// The number of terminals, `k + 2`.
    pub(crate) fn terminal_count(&self) -> usize {
        self.k + 2
    }

    /// The direct pairs `(a, b)` of terminal indices.
    pub(crate) fn pairs(&self) -> &[(usize, usize)] {
        &self.pairs
    }

    /// Whether `a ≠ b` must be served before `b`, directly or through a chain.
    pub(crate) fn before(&self, a: usize, b: usize) -> bool {
        self.before[a * (self.k + 2) + b]
    }

    /// Whether mandatory terminal `i` has a strict ancestor (so it cannot come first).
    pub(crate) fn has_ancestor(&self, i: usize) -> bool {
        self.range[i].0 > 1
    }

    /// Whether mandatory terminal `i` has a strict descendant (so it cannot come last).
    pub(crate) fn has_descendant(&self, i: usize) -> bool {
        self.range[i].1 < self.k
    }

    /// Earliest and latest service position `1..=k` of mandatory terminal `i`.
    pub(crate) fn range(&self, i: usize) -> (usize, usize) {
        self.range[i]
    }

    /// True when some terminal's range is empty: it has so many ancestors and
    /// descendants that no position is left (in particular on some cycles of pairs), so
    /// no order is feasible.
    pub(crate) fn has_empty_range(&self) -> bool {
        (1..=self.k).any(|i| self.range[i].0 > self.range[i].1)
    }

    /// Whether the service order `order` (mandatory terminal indices) respects every
    /// pair.
    pub(crate) fn respects(&self, order: &[usize]) -> bool {
        self.first_violation(order).is_none()
    }

    /// The position in `order` of the first terminal served before one of its
    /// predecessors, with that predecessor.
    pub(crate) fn first_violation(&self, order: &[usize]) -> Option<(usize, usize)> {
        let mut served = vec![false; self.k + 2];
        for (p, &b) in order.iter().enumerate() {
            if let Some(&(a, _)) = self.pairs.iter().find(|&&(a, bb)| bb == b && !served[a]) {
                return Some((p, a));
            }
            served[b] = true;
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ordering(k: usize, pairs: &[(usize, usize)]) -> Ordering {
        Ordering::from_pairs(k, pairs.to_vec())
    }

    #[test]
    fn ranges_follow_the_chains() {
        // 1 -> 2 -> 3, 4 free, k = 4.
        let o = ordering(4, &[(1, 2), (2, 3)]);
        assert!(o.before(1, 3) && !o.before(3, 1) && !o.before(1, 4));
        assert_eq!(o.range(1), (1, 2));
        assert_eq!(o.range(2), (2, 3));
        assert_eq!(o.range(3), (3, 4));
        assert_eq!(o.range(4), (1, 4));
        assert!(!o.has_empty_range());
        assert!(o.respects(&[4, 1, 2, 3]) && o.respects(&[1, 4, 2, 3]));
        assert_eq!(o.first_violation(&[2, 1, 3, 4]), Some((0, 1)));
    }

    #[test]
    fn a_cycle_leaves_no_position() {
        let o = ordering(2, &[(1, 2), (2, 1)]);
        assert!(o.has_empty_range());
        assert!(!o.respects(&[1, 2]) && !o.respects(&[2, 1]));
    }
}

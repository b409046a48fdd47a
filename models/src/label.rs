//! Exact labels for sampled planning states: a backward Held–Karp over a pool of
//! mandatory nodes.
//!
//! An *episode* fixes a destination `d` and a pool `P` of `p ≤` [`MAX_POOL`] nodes.
//! [`PoolDp`] computes, for every subset `S ⊆ P` and every `j ∈ P ∖ S`, the optimal
//! cost `D(S, j)` of a walk from `j` that serves every node of `S` and ends at `d`
//! (over the closure's shortest-path costs):
//!
//! ```text
//! D(∅, j) = c(j, d)        D(S, j) = min_{q ∈ S} c(j, q) + D(S ∖ {q}, q)
//! ```
//!
//! One table then labels every state `(s, d, S)` with `S ⊆ P`, from any node `s`
//! whose costs to the pool are known: its optimal cost is
//! `min_{q ∈ S} c(s, q) + D(S ∖ {q}, q)` and its labels are *every* `q` reaching that
//! minimum ([`PoolDp::first_moves`]). Ties are kept explicitly, because the closure
//! has many of them: when the shortest path from `s` to `q` passes through another
//! mandatory node `r`, going to `r` first costs the same. A model is right on a
//! sample when it picks any tied label.
//!
//! # Complexity
//! O(2^p · p²) time and O(2^p · p) memory for the table (p = 20: 168 MB and about
//! 0.3 s); O(|S|) per labelled state.

/// The largest pool an episode takes (the table has 2^p · p entries).
pub const MAX_POOL: usize = 20;

/// The relative tolerance under which two costs count as tied.
pub const TIE_TOLERANCE: f64 = 1e-9;

/// Whether `c` is within [`TIE_TOLERANCE`] of the optimum `best`.
#[inline]
pub fn tied(c: f64, best: f64) -> bool {
    c <= best + TIE_TOLERANCE * best.abs().max(1.0)
}

/// The backward Held–Karp table of one episode.
#[derive(Debug, Clone)]
pub struct PoolDp {
    p: usize,
    /// `D(S, j)` at `S · p + j` (infinite where `j ∈ S`).
    rest: Vec<f64>,
    /// `c(j, q)` at `j · p + q` within the pool.
    cost: Vec<f64>,
}

impl PoolDp {
    /// The table for a pool of `p` nodes with pool costs `cost(j, q)` and costs to the
    /// destination `to_dest(j)`.
    ///
    /// # Panics
    /// When `p` exceeds [`MAX_POOL`] (a caller's bug: pools are sized by the sampler).
    pub fn new(
        p: usize,
        cost: impl Fn(usize, usize) -> f64,
        to_dest: impl Fn(usize) -> f64,
    ) -> Self {
        assert!(p <= MAX_POOL, "a pool of {p} nodes exceeds {MAX_POOL}");
        let c: Vec<f64> = (0..p * p).map(|e| cost(e / p, e % p)).collect();
        let mut rest = vec![f64::INFINITY; (1usize << p) * p];
        for (j, r) in rest.iter_mut().enumerate().take(p) {
            *r = to_dest(j);
        }
        // Subsets in increasing order: S ∖ {q} < S, so its row is final.
        for set in 1usize..1 << p {
            for j in 0..p {
                if set >> j & 1 == 1 {
                    continue;
                }
                let mut best = f64::INFINITY;
                let mut s = set;
                while s != 0 {
                    let q = s.trailing_zeros() as usize;
                    s &= s - 1;
                    let v = c[j * p + q] + rest[(set & !(1 << q)) * p + q];
                    if v < best {
                        best = v;
                    }
                }
                rest[set * p + j] = best;
            }
        }
        PoolDp { p, rest, cost: c }
    }

    /// Pool size.
    pub fn pool(&self) -> usize {
        self.p
    }

    /// `D(S, j)`: the optimal cost from pool node `j ∉ S` through `set` to the
    /// destination.
    pub fn rest(&self, set: u32, j: usize) -> f64 {
        self.rest[set as usize * self.p + j]
    }

    /// For a vehicle at pool node `j ∉ set`: [`PoolDp::first_moves`] with the pool's
    /// own costs.
    pub fn first_moves_from_pool(&self, set: u32, j: usize) -> (f64, u32) {
        self.first_moves(set, |q| self.cost[j * self.p + q])
    }

    /// For a vehicle whose cost to pool node `q` is `from(q)`: the optimal cost of
    /// serving the non-empty `set` and reaching the destination, and the bit set of
    /// the optimal first nodes (every tie).
    pub fn first_moves(&self, set: u32, from: impl Fn(usize) -> f64) -> (f64, u32) {
        let vals: Vec<(usize, f64)> = crate::data::bits(u64::from(set))
            .map(|q| {
                let q = q as usize;
                (
                    q,
                    from(q) + self.rest[(set as usize & !(1 << q)) * self.p + q],
                )
            })
            .collect();
        let best = vals.iter().map(|&(_, v)| v).fold(f64::INFINITY, f64::min);
        let ties = vals
            .iter()
            .filter(|&&(_, v)| best.is_finite() && tied(v, best))
            .fold(0u32, |t, &(q, _)| t | 1 << q);
        (best, ties)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use copath_framework::rng::Rng;

    /// Every order of `set` from `from` to the destination, by brute force.
    fn brute(c: &[Vec<f64>], dest: usize, from: usize, set: &[usize]) -> (f64, Vec<usize>) {
        fn go(c: &[Vec<f64>], dest: usize, at: usize, left: &mut Vec<usize>) -> f64 {
            if left.is_empty() {
                return c[at][dest];
            }
            let mut best = f64::INFINITY;
            for i in 0..left.len() {
                let q = left.remove(i);
                best = best.min(c[at][q] + go(c, dest, q, left));
                left.insert(i, q);
            }
            best
        }
        let mut best = f64::INFINITY;
        let mut per = Vec::new();
        for i in 0..set.len() {
            let mut left = set.to_vec();
            let q = left.remove(i);
            let v = c[from][q] + go(c, dest, q, &mut left);
            per.push((q, v));
            best = best.min(v);
        }
        let firsts = per
            .iter()
            .filter(|&&(_, v)| tied(v, best))
            .map(|&(q, _)| q)
            .collect();
        (best, firsts)
    }

    #[test]
    fn first_moves_match_brute_force_with_every_tie() {
        let mut rng = Rng::new(7);
        for round in 0..40 {
            // Pool 0..p, an outside start p, the destination p + 1. Integer costs
            // (some rounds on a tiny range) make ties common.
            let p = 1 + rng.below(6);
            let m = p + 2;
            let span = if round % 2 == 0 { 3 } else { 100 };
            let c: Vec<Vec<f64>> = (0..m)
                .map(|i| {
                    (0..m)
                        .map(|j| {
                            if i == j {
                                0.0
                            } else {
                                (1 + rng.below(span)) as f64
                            }
                        })
                        .collect()
                })
                .collect();
            let dp = PoolDp::new(p, |j, q| c[j][q], |j| c[j][p + 1]);
            for set in 1u32..1 << p {
                let members: Vec<usize> = (0..p).filter(|&q| set >> q & 1 == 1).collect();
                let (cost, ties) = dp.first_moves(set, |q| c[p][q]);
                let (want, firsts) = brute(&c, p + 1, p, &members);
                assert!((cost - want).abs() < 1e-9, "cost {cost} vs {want}");
                let want_ties = firsts.iter().fold(0u32, |t, &q| t | 1 << q);
                assert_eq!(ties, want_ties, "set {set:b}");
                for j in (0..p).filter(|&j| set >> j & 1 == 0) {
                    let (cost, ties) = dp.first_moves_from_pool(set, j);
                    let (want, firsts) = brute(&c, p + 1, j, &members);
                    assert!((cost - want).abs() < 1e-9);
                    assert_eq!(ties, firsts.iter().fold(0u32, |t, &q| t | 1 << q));
                }
            }
        }
    }
}

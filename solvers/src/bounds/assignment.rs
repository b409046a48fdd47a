//! The assignment bound for asymmetric closures.
//!
//! ## References
//! - H. W. Kuhn, "The Hungarian method for the assignment problem", 1955; the
//!   shortest-augmenting-path form with potentials (Jonker & Volgenant 1987).

use copath_framework::Closure;

/// Cost of a minimum assignment of successors: every terminal of {v} ∪ R gets a distinct
/// successor in R ∪ {dest}, never itself (and `v → dest` only when R is empty). The
/// remaining path is such an assignment, so its cost is a lower bound.
///
/// Returns +∞ when no finite assignment exists.
///
/// # Complexity
/// O(|R|³).
pub fn assignment_bound(c: &Closure, v: usize, rem: &[usize]) -> f64 {
    let dest = c.dest_index();
    let n = rem.len() + 1;
    let rows: Vec<usize> = std::iter::once(v).chain(rem.iter().copied()).collect();
    let cols: Vec<usize> = rem.iter().copied().chain(std::iter::once(dest)).collect();
    // Forbidden pairs get a large finite cost so the algorithm stays in finite
    // arithmetic; a result at or above it means no finite assignment.
    let finite_max = rows
        .iter()
        .flat_map(|&x| cols.iter().map(move |&y| (x, y)))
        .map(|(x, y)| c.cost(x, y))
        .filter(|d| d.is_finite())
        .fold(0.0f64, f64::max);
    let big = (finite_max + 1.0) * (n as f64 + 1.0);
    let cost = |i: usize, j: usize| -> f64 {
        let (x, y) = (rows[i], cols[j]);
        let forbidden = x == y || (x == v && y == dest && n > 1);
        let d = c.cost(x, y);
        if forbidden || !d.is_finite() { big } else { d }
    };
    let total = hungarian(n, cost);
    if total >= big { f64::INFINITY } else { total }
}

/// Minimum-cost perfect assignment of an n × n matrix given by `cost(i, j)`.
fn hungarian(n: usize, cost: impl Fn(usize, usize) -> f64) -> f64 {
    // 1-based arrays as in the classic formulation; column 0 is a sentinel.
    let mut u = vec![0.0; n + 1];
    let mut w = vec![0.0; n + 1];
    let mut p = vec![0usize; n + 1];
    let mut way = vec![0usize; n + 1];
    for i in 1..=n {
        p[0] = i;
        let mut j0 = 0;
        let mut minv = vec![f64::INFINITY; n + 1];
        let mut used = vec![false; n + 1];
        loop {
            used[j0] = true;
            let i0 = p[j0];
            let mut delta = f64::INFINITY;
            let mut j1 = 0;
            for j in 1..=n {
                if !used[j] {
                    let cur = cost(i0 - 1, j - 1) - u[i0] - w[j];
                    if cur < minv[j] {
                        minv[j] = cur;
                        way[j] = j0;
                    }
                    if minv[j] < delta {
                        delta = minv[j];
                        j1 = j;
                    }
                }
            }
            for j in 0..=n {
                if used[j] {
                    u[p[j]] += delta;
                    w[j] -= delta;
                } else {
                    minv[j] -= delta;
                }
            }
            j0 = j1;
            if p[j0] == 0 {
                break;
            }
        }
        loop {
            let j1 = way[j0];
            p[j0] = p[j1];
            j0 = j1;
            if j0 == 0 {
                break;
            }
        }
    }
    (1..=n).map(|j| cost(p[j] - 1, j - 1)).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hungarian_matches_brute_force() {
        let m = [[4.0, 1.0, 3.0], [2.0, 0.0, 5.0], [3.0, 2.0, 2.0]];
        assert_eq!(hungarian(3, |i, j| m[i][j]), 5.0);
    }
}

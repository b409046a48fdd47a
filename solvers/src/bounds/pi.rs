//! The paper's bound π.
//!
//! ## References
//! - A. Osanlou et al., IROS 2019, §III: π(v) = ½ (min₁(v) + min₁(dest) +
//!   Σ_{r∈R} (min₁(r) + min₂(r))), min₁/min₂ the cheapest and second-cheapest closure
//!   cost from x to D \ {x}, D = {v} ∪ R ∪ {dest}.

use copath_framework::Closure;

/// π for a symmetric closure, exactly as the paper states it.
///
/// Valid because every remaining terminal has two distinct path edges inside D, and `v`
/// and `dest` one each: summing the cheapest incident costs counts each path edge at
/// most twice.
///
/// # Complexity
/// O(|D|²).
pub fn pi_bound(c: &Closure, v: usize, rem: &[usize]) -> f64 {
    let dest = c.dest_index();
    let min1_2 = |x: usize| {
        let (mut m1, mut m2) = (f64::INFINITY, f64::INFINITY);
        let mut see = |y: usize| {
            if y != x {
                let d = c.cost(x, y);
                if d < m1 {
                    m2 = m1;
                    m1 = d;
                } else if d < m2 {
                    m2 = d;
                }
            }
        };
        see(v);
        see(dest);
        for &r in rem {
            see(r);
        }
        (m1, m2)
    };
    let mut sum = min1_2(v).0 + min1_2(dest).0;
    for &r in rem {
        let (a, b) = min1_2(r);
        sum += a + b;
    }
    0.5 * sum
}

/// The directed form of π for asymmetric closures: the larger of the cheapest-out sum
/// over {v} ∪ R (targets in R ∪ {dest}) and the cheapest-in sum over R ∪ {dest}
/// (sources in {v} ∪ R). Each is a valid bound: the path leaves every node of the first
/// set once and enters every node of the second once.
///
/// # Complexity
/// O(|D|²).
pub fn pi_bound_directed(c: &Closure, v: usize, rem: &[usize]) -> f64 {
    let dest = c.dest_index();
    let mut out_sum = 0.0;
    for &x in std::iter::once(&v).chain(rem) {
        let mut m = c.cost(x, dest);
        for &y in rem {
            if y != x {
                m = m.min(c.cost(x, y));
            }
        }
        out_sum += m;
    }
    let mut in_sum = 0.0;
    for &y in rem.iter().chain(std::iter::once(&dest)) {
        let mut m = c.cost(v, y);
        for &x in rem {
            if x != y {
                m = m.min(c.cost(x, y));
            }
        }
        in_sum += m;
    }
    out_sum.max(in_sum)
}

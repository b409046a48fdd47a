//! Heuristic upper-bound providers: `none`, `nearest`, `local-search`.
//!
//! Each proposes a service order of the mandatory terminals; the pipeline prices it
//! through the closure, and its cost becomes the search's initial upper bound.

use copath_framework::{
    BounderRegistration, Closure, LimitClock, Result, SearchContext, Terminal, UpperBoundProvider,
};

/// `none`: no initial upper bound; the search starts from +∞.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoBound;

impl UpperBoundProvider for NoBound {
    fn name(&self) -> &str {
        "none"
    }

    fn propose(&self, _ctx: &SearchContext<'_>) -> Result<Option<Vec<Terminal>>> {
        Ok(None)
    }
}

/// `nearest`: from the start, always go to the nearest unserved mandatory node.
///
/// # Complexity
/// O(k²).
#[derive(Debug, Clone, Copy, Default)]
pub struct NearestNeighbour;

/// The nearest-neighbour order over the closure (ties: lowest index).
pub fn nearest_order(c: &Closure) -> Vec<usize> {
    let k = c.mandatory_count();
    let mut left: Vec<usize> = (1..=k).collect();
    let mut order = Vec::with_capacity(k);
    let mut at = 0;
    while !left.is_empty() {
        let (pos, _) = left
            .iter()
            .enumerate()
            .fold((0, f64::INFINITY), |best, (p, &j)| {
                let d = c.cost(at, j);
                if d < best.1 { (p, d) } else { best }
            });
        at = left.swap_remove(pos);
        order.push(at);
    }
    order
}

impl UpperBoundProvider for NearestNeighbour {
    fn name(&self) -> &str {
        "nearest"
    }

    fn propose(&self, ctx: &SearchContext<'_>) -> Result<Option<Vec<Terminal>>> {
        Ok(Some(Terminal::from_indices(&nearest_order(ctx.closure()?))))
    }
}

/// `local-search`: the nearest-neighbour order improved by 2-opt and Or-opt moves to a
/// local optimum (start and dest fixed), then, for |M| ≥ 15, by an iterated local
/// search with double-bridge kicks ([`iterated`]; option `kicks`).
///
/// 2-opt reverses a segment of the order; Or-opt moves a segment of 1 to 3 nodes
/// elsewhere, possibly reversed. First improvement, repeated until no move improves.
/// On asymmetric closures reversals are priced in full.
///
/// # Complexity
/// O(k²) per pass for Or-opt and symmetric 2-opt; passes until a local optimum.
#[derive(Debug, Clone, Copy, Default)]
pub struct LocalSearch {
    kicks: Option<usize>,
}

/// Improves `order` in place with 2-opt and Or-opt until a local optimum; returns its
/// cost through the closure. Reads no clock: [`improve_within`] stops at a time limit.
pub fn improve(c: &Closure, order: &mut Vec<usize>) -> f64 {
    improve_within(c, order, &LimitClock::unlimited())
}

/// [`improve`] that stops, with the best order so far (still a permutation, never
/// worse than the one given), as soon as `clock`'s time is up. The clock is read once
/// per outer position of each pass, every O(k) (symmetric) or O(k²) move evaluations.
pub fn improve_within(c: &Closure, order: &mut Vec<usize>, clock: &LimitClock) -> f64 {
    let k = order.len();
    if k < 2 {
        return c.order_cost(order);
    }
    // seq = start, order..., dest: positions 1..=k are movable.
    let dest = c.dest_index();
    let mut seq = Vec::with_capacity(k + 2);
    seq.push(0);
    seq.extend_from_slice(order);
    seq.push(dest);
    // Moves must gain more than rounding noise at the scale of the whole order, or
    // float error could make two moves undo each other forever.
    let scale = c.order_cost(order);
    let tol = 1e-10
        * if scale.is_finite() {
            scale.abs().max(1.0)
        } else {
            1.0
        };
    let eps = |_: f64| tol;
    // A hard cap on accepted moves, as a second guard.
    let mut moves_left: usize = 1000 * (k + 1) * (k + 1);
    let sym = c.is_symmetric();
    let d = |a: usize, b: usize| c.cost(a, b);
    let mut improved = true;
    let mut passes = 0;
    'passes: while improved && passes < 1000 {
        improved = false;
        passes += 1;
        // 2-opt: reverse seq[i..=j], 1 <= i < j <= k.
        for i in 1..k {
            if clock.time_up() {
                break 'passes;
            }
            // Asymmetric: the inner arcs change direction; their cost change over
            // seq[i..=j] grows by one arc per j (summed in the same order as a
            // fresh sum, so O(k²) per pass instead of O(k³)), and is summed afresh
            // after a reversal changed seq.
            let mut inner = 0.0;
            let mut inner_to = i;
            for j in i + 1..=k {
                let (a, b, e, f) = (seq[i - 1], seq[i], seq[j], seq[j + 1]);
                let mut delta = d(a, e) + d(b, f) - d(a, b) - d(e, f);
                if !sym {
                    if inner_to != j - 1 {
                        inner = 0.0;
                        inner_to = i;
                    }
                    for p in inner_to..j {
                        inner += d(seq[p + 1], seq[p]) - d(seq[p], seq[p + 1]);
                    }
                    inner_to = j;
                    delta += inner;
                }
                if delta < -eps(delta) && delta.is_finite() && moves_left > 0 {
                    seq[i..=j].reverse();
                    improved = true;
                    moves_left -= 1;
                    inner_to = usize::MAX;
                }
            }
        }
        // Or-opt: move seq[i..i+len] between seq[p] and seq[p+1].
        for len in 1..=3.min(k) {
            let mut i = 1;
            while i + len <= k + 1 {
                if clock.time_up() {
                    break 'passes;
                }
                let (prev, first, last, next) =
                    (seq[i - 1], seq[i], seq[i + len - 1], seq[i + len]);
                let removed = d(prev, first) + d(last, next) - d(prev, next);
                let mut best: Option<(usize, bool, f64)> = None;
                for p in 0..=k {
                    if p + 1 >= i && p < i + len {
                        continue; // inside or adjacent to the segment
                    }
                    let (x, y) = (seq[p], seq[p + 1]);
                    for rev in [false, true] {
                        if rev && len == 1 {
                            continue;
                        }
                        let (h, t) = if rev { (last, first) } else { (first, last) };
                        let mut gain = removed - (d(x, h) + d(t, y) - d(x, y));
                        if rev && !sym {
                            for q in i..i + len - 1 {
                                gain -= d(seq[q + 1], seq[q]) - d(seq[q], seq[q + 1]);
                            }
                        }
                        if gain > eps(gain) && gain.is_finite() && best.is_none_or(|b| gain > b.2) {
                            best = Some((p, rev, gain));
                        }
                    }
                }
                if let Some((p, rev, _)) = best.filter(|_| moves_left > 0) {
                    moves_left -= 1;
                    let mut seg: Vec<usize> = seq.drain(i..i + len).collect();
                    if rev {
                        seg.reverse();
                    }
                    let at = if p < i { p + 1 } else { p + 1 - len };
                    seq.splice(at..at, seg);
                    improved = true;
                } else {
                    i += 1;
                }
            }
        }
    }
    order.clear();
    order.extend_from_slice(&seq[1..=k]);
    c.order_cost(order)
}

/// Kicks of the iterated local search for `k` mandatory nodes by default: none below
/// 15 (2-opt and Or-opt alone are then almost always optimal, and the search stays
/// in microseconds), 10·k above.
pub fn default_kicks(k: usize) -> usize {
    if k < 15 { 0 } else { 10 * k }
}

/// Iterated local search: from the local optimum `order`, apply `kicks` random
/// double-bridge moves (segments A B C D become A C B D), each followed by [`improve`];
/// keep the result when it is no worse. Deterministic for a seed. Returns the cost.
///
/// Reads no clock: [`iterated_within`] stops at a time limit.
///
/// ## References
/// - O. Martin, S. W. Otto, E. W. Felten, "Large-step Markov chains for the traveling
///   salesman problem", Complex Systems 5, 1991 (the double-bridge kick).
pub fn iterated(c: &Closure, order: &mut Vec<usize>, kicks: usize, seed: u64) -> f64 {
    iterated_within(c, order, kicks, seed, &LimitClock::unlimited())
}

/// [`iterated`] that stops, with the best order found so far, as soon as `clock`'s
/// time is up: before each kick, and inside each [`improve_within`]. With the time
/// already up it returns `order` unchanged (its cost).
pub fn iterated_within(
    c: &Closure,
    order: &mut Vec<usize>,
    kicks: usize,
    seed: u64,
    clock: &LimitClock,
) -> f64 {
    let mut best = improve_within(c, order, clock);
    let k = order.len();
    if k < 8 {
        return best;
    }
    let mut rng = copath_framework::rng::Rng::new(seed);
    let mut trial = Vec::with_capacity(k);
    for _ in 0..kicks {
        if clock.time_up() {
            break;
        }
        let mut cuts = [
            1 + rng.below(k - 1),
            1 + rng.below(k - 1),
            1 + rng.below(k - 1),
        ];
        cuts.sort_unstable();
        let [a, b, d] = cuts;
        if a == b || b == d {
            continue;
        }
        trial.clear();
        trial.extend_from_slice(&order[..a]);
        trial.extend_from_slice(&order[b..d]);
        trial.extend_from_slice(&order[a..b]);
        trial.extend_from_slice(&order[d..]);
        let cost = improve_within(c, &mut trial, clock);
        if cost <= best {
            best = cost;
            order.clone_from(&trial);
        }
    }
    best
}

impl LocalSearch {
    /// Builds from options (`kicks`: double-bridge kicks of the iterated local search;
    /// default [`default_kicks`]).
    ///
    /// # Errors
    /// [`copath_framework::Error::BadOption`] when `kicks` is not a number.
    pub fn from_options(options: &copath_framework::PluginOptions) -> Result<Self> {
        let kicks = match options.get("kicks") {
            None => None,
            Some(_) => Some(options.parse_or("bounder local-search", "kicks", 0usize)?),
        };
        Ok(LocalSearch { kicks })
    }
}

impl UpperBoundProvider for LocalSearch {
    fn name(&self) -> &str {
        "local-search"
    }

    fn propose(&self, ctx: &SearchContext<'_>) -> Result<Option<Vec<Terminal>>> {
        let c = ctx.closure()?;
        let mut order = nearest_order(c);
        let kicks = self.kicks.unwrap_or_else(|| default_kicks(order.len()));
        // The kicks read the search's clock: at |M| = 400 they once took 39 s of a
        // 0.5 s limit. The order so far is always a valid proposal.
        iterated_within(c, &mut order, kicks, 0x5eed, ctx.clock);
        Ok(Some(Terminal::from_indices(&order)))
    }
}

copath_framework::inventory::submit! {
    BounderRegistration::new("none", "no initial upper bound", |_| Ok(Box::new(NoBound)))
}
copath_framework::inventory::submit! {
    BounderRegistration::new(
        "nearest",
        "nearest-neighbour order over the closure",
        |_| Ok(Box::new(NearestNeighbour)),
    )
}
copath_framework::inventory::submit! {
    BounderRegistration::new(
        "local-search",
        "nearest-neighbour order improved by 2-opt and Or-opt, then iterated with double-bridge kicks",
        |o| Ok(Box::new(LocalSearch::from_options(o)?)),
    )
    .with_options(&[copath_framework::OptionSpec::new(
        "kicks",
        copath_framework::OptionType::Integer,
        "double-bridge kicks of the iterated local search (default: by the number of mandatory nodes)",
    )])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line_closure(points: &[f64]) -> Closure {
        // Terminals on a line; cost = distance.
        let t = points.len();
        let mut m = vec![0.0; t * t];
        for i in 0..t {
            for j in 0..t {
                m[i * t + j] = (points[i] - points[j]).abs();
            }
        }
        Closure::from_matrix((0..t as u32).collect(), m)
    }

    #[test]
    fn local_search_fixes_a_bad_order() {
        // start 0, mandatory at 5, 1, 3, 2, 4, dest at 6: optimum is sorted, cost 6.
        let c = line_closure(&[0.0, 5.0, 1.0, 3.0, 2.0, 4.0, 6.0]);
        let mut order = vec![1, 2, 3, 4, 5];
        let cost = improve(&c, &mut order);
        assert_eq!(cost, 6.0);
        assert_eq!(order, vec![2, 4, 3, 5, 1]);
        assert_eq!(c.order_cost(&order), 6.0);
    }

    #[test]
    fn local_search_stops_at_the_time_limit_with_a_permutation() {
        // 300 terminals on a circle, visited in a scrambled order: many passes of work.
        let t = 302;
        let pts: Vec<(f64, f64)> = (0..t)
            .map(|i| {
                let a = (i * 97 % t) as f64 * std::f64::consts::TAU / t as f64;
                (a.cos(), a.sin())
            })
            .collect();
        let mut m = vec![0.0; t * t];
        for i in 0..t {
            for j in 0..t {
                m[i * t + j] = (pts[i].0 - pts[j].0).hypot(pts[i].1 - pts[j].1);
            }
        }
        let c = Closure::from_matrix((0..t as u32).collect(), m);
        let given: Vec<usize> = (1..t - 1).collect();
        let stopped = copath_framework::Limits {
            time: Some(std::time::Duration::ZERO),
            nodes: None,
            cancel: None,
        }
        .start();
        let mut order = given.clone();
        let cost = iterated_within(&c, &mut order, 3000, 1, &stopped);
        // Time was up before the first move: the order comes back as given.
        assert_eq!(order, given);
        assert_eq!(cost, c.order_cost(&given));
        let mut free = given.clone();
        let better = iterated_within(&c, &mut free, 2, 1, &LimitClock::unlimited());
        assert!(better < cost);
        free.sort_unstable();
        assert_eq!(free, given);
    }

    #[test]
    fn nearest_is_a_permutation() {
        let c = line_closure(&[0.0, 5.0, 1.0, 3.0, 6.0]);
        let mut o = nearest_order(&c);
        assert_eq!(o, vec![2, 3, 1]);
        o.sort_unstable();
        assert_eq!(o, vec![1, 2, 3]);
    }
}

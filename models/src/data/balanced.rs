//! Balanced training data: every size `|M| = 1..=K` equally often, each sample
//! labelled exactly with every tied optimal first node.
//!
//! Algorithm 1 ([`super::generate`]) settles states cheapest first, so a budget fills
//! the small sizes and hardly reaches those the bounder is used on (of 1 M samples on
//! a 23-node graph, about a thousand have `|M| = 10` and two have `|M| = 12`). This
//! generator draws states instead, and labels them with [`PoolDp`]:
//!
//! - an *episode* picks a destination `d`, a pool `P` of `p = min(K, n − 2)` nodes
//!   `≠ d`, and a start `s0 ∉ P ∪ {d}`, and builds one backward Held–Karp table over
//!   the graph's shortest-path costs (one Dijkstra per node, so directed graphs work);
//! - each sample of the episode draws `|M|` uniformly in `1..=p`, `M` a uniform
//!   subset of `P` of that size, and the vehicle at `s0` or — half the time, when
//!   `P ∖ M` is not empty — at a uniform node of `P ∖ M`.
//!
//! A sample's `ties` holds every optimal first node, `next` the lowest of them.
//!
//! # Why ties are kept
//! The labels are optimal over the *closure* (shortest-path costs between the
//! nodes), which is how the bounder's order is priced. When the shortest path from
//! `s` to `q` passes through another mandatory node `r`, going to `r` first costs
//! exactly as much — `c(s, r) + c(r, q) = c(s, q)` — so `r` and `q` are both optimal
//! first nodes, and which one a fixed rule picks says nothing about the graph. A
//! model that predicts any tied node yields an order whose closure cost is optimal,
//! so the loss ([`crate::train`]) counts every tie as right, and so does the
//! validation accuracy. (Algorithm 1's samples carry their one label, `1 << next`.)
//!
//! # Determinism
//! Episode `e` draws from its own [`Rng`], seeded from the seed and `e`; episodes run
//! in parallel (rayon) and are concatenated in index order, so a run that the time
//! limit does not cut is the same for a seed on every machine.
//!
//! # Complexity
//! Per episode O(n (V + E) log V) for the costs, O(2^p · p²) time and O(2^p · p)
//! memory for the table (p = 20: 0.2–0.3 s and 168 MB; rayon runs one episode per
//! thread at a time), then O(p) per sample.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use copath_framework::rng::Rng;
use copath_framework::{Dijkstra, Error, Graph, NodeId, Result};
use rayon::prelude::*;

use super::{DataKind, Dataset, Sample, check_graph};
use crate::label::{MAX_POOL, PoolDp};

/// Budget and shape of the balanced data ([`balanced`]).
#[derive(Debug, Clone)]
pub struct BalancedConfig {
    /// Samples over all episodes. Default 1 000 000.
    pub samples: u64,
    /// `K`: the largest `|M|` (and the pool size), at most [`MAX_POOL`]; graphs of
    /// fewer than `K + 2` nodes take `n − 2`. Default 20.
    pub max_mandatory: usize,
    /// Samples drawn from one episode's table. Default 4096: the table of a 20-node
    /// pool costs as much as labelling about a million states, so fewer samples per
    /// episode buy more destinations and pools for the same time only up to a point.
    pub per_episode: usize,
    /// Seed of every draw.
    pub seed: u64,
    /// Wall-time limit of the whole generation, if any (no new episode starts after it).
    pub time_limit: Option<Duration>,
    /// Draw a progress bar on stderr (hidden when stderr is not a terminal).
    pub progress: bool,
}

impl Default for BalancedConfig {
    fn default() -> Self {
        BalancedConfig {
            samples: 1_000_000,
            max_mandatory: MAX_POOL,
            per_episode: 4096,
            seed: 1,
            time_limit: None,
            progress: false,
        }
    }
}

impl BalancedConfig {
    /// The pool size (and largest `|M|`) on a graph of `n` nodes: `min(K, n − 2)`.
    pub fn pool_size(&self, n: usize) -> usize {
        self.max_mandatory.min(n.saturating_sub(2))
    }
}

/// The generator of episode `e`: its own stream, fixed by the seed and `e`.
fn episode_rng(seed: u64, e: u64) -> Rng {
    // Multiplying by an odd constant is a bijection of `e`, so episodes get distinct
    // seeds, and SplitMix64 (inside `Rng::new`) scatters them.
    let base = Rng::new(seed).next_u64();
    Rng::new(base ^ e.wrapping_add(1).wrapping_mul(0xD6E8_FEB8_6659_FD93))
}

/// Generates balanced, exactly labelled samples on `graph`.
///
/// # Errors
/// When the graph does not fit ([`check_graph`]), has fewer than 3 nodes (no pool and
/// outside start), or `max_mandatory`, `samples` or `per_episode` is 0 or
/// `max_mandatory` exceeds [`MAX_POOL`].
///
/// # Example
/// ```
/// use copath_models::data::{BalancedConfig, balanced};
/// let g = copath_generate::augv_like(10, 1);
/// let cfg = BalancedConfig { samples: 2000, max_mandatory: 8, ..BalancedConfig::default() };
/// let data = balanced(&g, &cfg).unwrap();
/// assert_eq!(data.samples.len(), 2000);
/// assert!(data.samples.iter().all(|s| s.ties & (1 << s.next) != 0));
/// ```
pub fn balanced(graph: &Graph, config: &BalancedConfig) -> Result<Dataset> {
    check_graph(graph)?;
    let n = graph.node_count();
    let bad = |field: &str, message: String| Error::Invalid {
        context: String::new(),
        field: field.into(),
        message,
    };
    if n < 3 {
        return Err(bad(
            "graph",
            format!("balanced data needs a graph of at least 3 nodes, got {n}"),
        ));
    }
    if config.max_mandatory == 0 || config.max_mandatory > MAX_POOL {
        return Err(bad(
            "max_mandatory",
            format!(
                "must be in 1..={MAX_POOL} (the exact labels' table has 2^K entries per node), got {}",
                config.max_mandatory
            ),
        ));
    }
    if config.samples == 0 || config.per_episode == 0 {
        return Err(bad(
            "samples",
            "the sample budget and samples per episode must be positive".into(),
        ));
    }
    let began = Instant::now();
    let deadline = config.time_limit.map(|t| began + t);
    let p = config.pool_size(n);
    // All-pairs shortest-path costs, row `u` from `u` (directed graphs included).
    let dist: Vec<Vec<f64>> = (0..n as NodeId)
        .into_par_iter()
        .map_init(
            || Dijkstra::new(n),
            |dij, u| {
                dij.run(graph, u, &[]);
                (0..n as NodeId).map(|v| dij.dist(v)).collect()
            },
        )
        .collect();
    let per = config.per_episode as u64;
    let episodes = config.samples.div_ceil(per);
    let bar = crate::progress::Bar::new(
        config.progress,
        config.samples,
        "data   [{elapsed_precise}] {bar:40} {human_pos}/{human_len} samples ({per_sec}, eta {eta})",
    );
    let stop = AtomicBool::new(false);
    let runs: Vec<Vec<Sample>> = (0..episodes)
        .into_par_iter()
        .map(|e| {
            if stop.load(Ordering::Relaxed) || deadline.is_some_and(|t| Instant::now() >= t) {
                stop.store(true, Ordering::Relaxed);
                return Vec::new();
            }
            let want = per.min(config.samples - e * per) as usize;
            let samples = episode(&dist, p, want, &mut episode_rng(config.seed, e));
            bar.inc(samples.len() as u64);
            samples
        })
        .collect();
    bar.finish_and_clear();
    let samples: Vec<Sample> = runs.into_iter().flatten().collect();
    Ok(Dataset {
        nodes: n,
        fingerprint: graph.fingerprint(),
        kind: DataKind::Balanced,
        settled: samples.len() as u64,
        samples,
        elapsed: began.elapsed(),
        timed_out: stop.load(Ordering::Relaxed),
        exhausted: 0,
    })
}

/// One episode: a destination, a pool, an outside start, one table, `want` samples
/// (fewer when the draws keep hitting unreachable states).
fn episode(dist: &[Vec<f64>], p: usize, want: usize, rng: &mut Rng) -> Vec<Sample> {
    let n = dist.len();
    let d = rng.below(n);
    let mut others: Vec<usize> = (0..n).filter(|&v| v != d).collect();
    rng.shuffle(&mut others);
    let pool = &others[..p];
    let s0 = others[p + rng.below(others.len() - p)];
    let table = PoolDp::new(p, |j, q| dist[pool[j]][pool[q]], |j| dist[pool[j]][d]);
    let to_graph = |set: u32| -> u64 {
        super::bits(u64::from(set)).fold(0u64, |acc, j| acc | 1 << pool[j as usize])
    };
    let mut members: Vec<usize> = (0..p).collect();
    let mut samples = Vec::with_capacity(want);
    // Unreachable states (directed graphs) are redrawn, within a bound.
    for _ in 0..want.saturating_mul(4) {
        if samples.len() == want {
            break;
        }
        let k = 1 + rng.below(p);
        // A uniform k-subset: the first k of a partial Fisher–Yates shuffle.
        for i in 0..k {
            let j = i + rng.below(p - i);
            members.swap(i, j);
        }
        let set = members[..k].iter().fold(0u32, |acc, &j| acc | 1 << j);
        let (start, (cost, ties)) = if k < p && rng.chance(0.5) {
            let j = members[k + rng.below(p - k)];
            (pool[j], table.first_moves_from_pool(set, j))
        } else {
            (s0, table.first_moves(set, |q| dist[s0][pool[q]]))
        };
        if ties == 0 || !cost.is_finite() {
            continue;
        }
        let ties = to_graph(ties);
        samples.push(Sample {
            start: start as u8,
            dest: d as u8,
            mandatory: to_graph(set),
            next: ties.trailing_zeros() as u8,
            ties,
            cost,
        });
    }
    samples
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_are_balanced_and_states_well_formed() {
        let g = copath_generate::augv_like(12, 4);
        let cfg = BalancedConfig {
            samples: 20_000,
            max_mandatory: 8,
            per_episode: 500,
            ..BalancedConfig::default()
        };
        let data = balanced(&g, &cfg).unwrap();
        assert_eq!(data.samples.len(), 20_000);
        assert_eq!(data.kind, DataKind::Balanced);
        let h = data.size_histogram();
        assert_eq!(h.len(), 9);
        assert_eq!(h[0], 0);
        for &c in &h[1..] {
            assert!((2000..3000).contains(&c), "{h:?}");
        }
        for s in &data.samples {
            assert_eq!(s.mandatory & (1 << s.start), 0);
            assert_eq!(s.mandatory & (1 << s.dest), 0);
            assert_ne!(s.start, s.dest);
            assert_eq!(s.ties & !s.mandatory, 0);
            assert_eq!(s.next, s.ties.trailing_zeros() as u8);
        }
    }

    #[test]
    fn small_graphs_clamp_the_pool_and_bad_sizes_are_refused() {
        let g = copath_generate::augv_like(6, 1);
        let cfg = BalancedConfig {
            samples: 300,
            ..BalancedConfig::default()
        };
        assert_eq!(cfg.pool_size(6), 4);
        let data = balanced(&g, &cfg).unwrap();
        assert_eq!(data.size_histogram().len(), 5);
        for k in [0, MAX_POOL + 1] {
            let cfg = BalancedConfig {
                max_mandatory: k,
                ..cfg.clone()
            };
            assert!(matches!(balanced(&g, &cfg), Err(Error::Invalid { .. })));
        }
    }
}

//! Balanced training data for the general model, from any number of graphs.
//!
//! An *episode* draws, on one graph, a start `s₀`, a destination `d` (now and then
//! `d = s₀`, a round trip) and a pool of `p` further nodes, computes their closure
//! (one Dijkstra search per terminal) and the backward Held–Karp table of the pool
//! ([`crate::label::PoolDp`]). From it come many samples: |M| drawn uniformly in
//! `1..=K` (so every size is equally represented), `M` a random subset of the pool,
//! the current node `s₀` or — half the time — a pool node outside `M` (the states the
//! recursion meets after serving it), labelled with every optimal first move.
//!
//! Deterministic per seed: episode `i` draws from its own generator, seeded from the
//! seed and `i`, and episodes run in parallel (rayon) but are collected in order. The
//! graphs are used in turn (episode `i` on graph `i mod |graphs|`).

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use copath_framework::closure::Dijkstra;
use copath_framework::rng::Rng;
use copath_framework::{Error, Graph, NodeId, Result};
use rayon::prelude::*;

use super::{StateInput, features};
use crate::label::{MAX_POOL, PoolDp};

/// Budget and shape of the data.
#[derive(Debug, Clone)]
pub struct GnnDataConfig {
    /// Samples to draw (about; whole episodes are kept).
    pub samples: usize,
    /// The largest |M| (at most [`MAX_POOL`]).
    pub max_mandatory: usize,
    /// Samples per episode.
    pub per_episode: usize,
    /// Seed.
    pub seed: u64,
    /// Wall-time limit of the generation, if any.
    pub time_limit: Option<Duration>,
    /// Draw a progress bar on stderr.
    pub progress: bool,
}

impl Default for GnnDataConfig {
    fn default() -> Self {
        GnnDataConfig {
            samples: 200_000,
            max_mandatory: 16,
            per_episode: 512,
            seed: 1,
            time_limit: None,
            progress: false,
        }
    }
}

/// The closure of one episode: terminal 0 is `s₀`, `1..=p` the pool, `p + 1` the
/// destination.
#[derive(Debug, Clone)]
pub struct Episode {
    /// The graph (index into the generation's graphs).
    pub graph: usize,
    /// Terminals, as graph nodes.
    pub nodes: Vec<NodeId>,
    /// `m × m` costs, row-major (`m = p + 2`).
    pub cost: Vec<f64>,
}

impl Episode {
    /// Terminals.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Whether the episode has no terminals (never, for a generated one).
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// Pool size.
    pub fn pool(&self) -> usize {
        self.nodes.len() - 2
    }

    /// The cost from terminal `i` to terminal `j`.
    pub fn cost(&self, i: usize, j: usize) -> f64 {
        self.cost[i * self.nodes.len() + j]
    }
}

/// One labelled state of an episode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GnnSample {
    /// The episode.
    pub episode: u32,
    /// The current terminal: 0 (`s₀`) or a pool terminal `1..=p` outside `set`.
    pub current: u8,
    /// The remaining mandatory terminals: bit `q` = pool terminal `q + 1`.
    pub set: u32,
    /// Every optimal first move, in the same bits.
    pub ties: u32,
    /// The optimal cost of the state.
    pub cost: f64,
}

impl GnnSample {
    /// |M|.
    pub fn size(&self) -> usize {
        self.set.count_ones() as usize
    }

    /// The state's terminals in model order (current, the remaining ones ascending,
    /// the destination) as episode terminal indices, and the model positions of the
    /// tied labels.
    pub fn layout(&self, ep: &Episode) -> (Vec<usize>, Vec<usize>) {
        let mut list = vec![self.current as usize];
        let mut labels = Vec::new();
        for q in crate::data::bits(u64::from(self.set)) {
            if self.ties >> q & 1 == 1 {
                labels.push(list.len());
            }
            list.push(q as usize + 1);
        }
        list.push(ep.len() - 1);
        (list, labels)
    }

    /// The model input of this state.
    pub fn input(&self, ep: &Episode) -> (StateInput, Vec<usize>) {
        let (list, labels) = self.layout(ep);
        (
            features(list.len(), |i, j| ep.cost(list[i], list[j])),
            labels,
        )
    }
}

/// Episodes and their samples.
#[derive(Debug, Clone, Default)]
pub struct GnnDataset {
    /// The episodes.
    pub episodes: Vec<Episode>,
    /// The samples, by episode.
    pub samples: Vec<GnnSample>,
    /// Wall time of the generation.
    pub elapsed: Duration,
    /// Whether the time limit ended it early.
    pub timed_out: bool,
}

impl GnnDataset {
    /// Samples per |M| (index = |M|).
    pub fn size_histogram(&self) -> Vec<usize> {
        let top = self.samples.iter().map(GnnSample::size).max().unwrap_or(0);
        let mut h = vec![0; top + 1];
        for s in &self.samples {
            h[s.size()] += 1;
        }
        h
    }
}

/// Draws one episode on `g` (`None` when a terminal cannot reach another, on a
/// directed graph).
fn episode(
    g: &Graph,
    gi: usize,
    pool: usize,
    rng: &mut Rng,
    dijkstra: &mut Dijkstra,
) -> Option<Episode> {
    let n = g.node_count();
    let mut picked: Vec<NodeId> = Vec::with_capacity(pool + 2);
    while picked.len() < pool + 2 {
        let v = rng.below(n) as NodeId;
        if !picked.contains(&v) {
            picked.push(v);
        }
    }
    // Terminal 0 the start, the last the destination; one in ten a round trip.
    let mut nodes = picked;
    if rng.chance(0.1) {
        let s = nodes[0];
        if let Some(last) = nodes.last_mut() {
            *last = s;
        }
    }
    let m = nodes.len();
    let mut cost = vec![0f64; m * m];
    for i in 0..m {
        dijkstra.run(g, nodes[i], &nodes);
        for j in 0..m {
            let c = dijkstra.dist(nodes[j]);
            if !c.is_finite() {
                return None;
            }
            cost[i * m + j] = c;
        }
    }
    Some(Episode {
        graph: gi,
        nodes,
        cost,
    })
}

/// The samples of one episode.
fn samples(ep: &Episode, index: u32, k_max: usize, count: usize, rng: &mut Rng) -> Vec<GnnSample> {
    let p = ep.pool();
    let dp = PoolDp::new(p, |j, q| ep.cost(j + 1, q + 1), |j| ep.cost(j + 1, p + 1));
    let mut out = Vec::with_capacity(count);
    let mut members: Vec<usize> = (0..p).collect();
    for _ in 0..count {
        let from_pool = rng.chance(0.5);
        let top = if from_pool {
            k_max.min(p - 1)
        } else {
            k_max.min(p)
        };
        if top == 0 {
            continue;
        }
        let k = 1 + rng.below(top);
        rng.shuffle(&mut members);
        let set = members[..k].iter().fold(0u32, |s, &q| s | 1 << q);
        let (current, (cost, ties)) = if from_pool {
            let j = members[k];
            (j + 1, dp.first_moves_from_pool(set, j))
        } else {
            (0, dp.first_moves(set, |q| ep.cost(0, q + 1)))
        };
        if ties == 0 || !cost.is_finite() {
            continue;
        }
        out.push(GnnSample {
            episode: index,
            current: current as u8,
            set,
            ties,
            cost,
        });
    }
    out
}

/// Generates balanced data on `graphs`.
///
/// # Errors
/// [`Error::Invalid`] without a graph of at least 4 nodes or with `max_mandatory`
/// outside `1..=MAX_POOL`.
pub fn generate(graphs: &[&Graph], config: &GnnDataConfig) -> Result<GnnDataset> {
    let began = Instant::now();
    let k = config.max_mandatory;
    if k == 0 || k > MAX_POOL {
        return Err(Error::Invalid {
            context: String::new(),
            field: "max_mandatory".into(),
            message: format!("must be in 1..={MAX_POOL} (the labelling table has 2^|M| rows)"),
        });
    }
    let usable: Vec<usize> = (0..graphs.len())
        .filter(|&i| graphs[i].node_count() >= 4)
        .collect();
    if usable.is_empty() {
        return Err(Error::Invalid {
            context: String::new(),
            field: "graph".into(),
            message: "the general model trains on graphs of at least 4 nodes".into(),
        });
    }
    let per = config.per_episode.max(1);
    let wanted = config.samples.div_ceil(per);
    let deadline = config.time_limit.map(|t| began + t);
    let stop = AtomicBool::new(false);
    let bar = crate::progress::Bar::new(
        config.progress,
        wanted as u64,
        "data [{elapsed_precise}] {bar:40} {human_pos}/{human_len} episodes ({per_sec})",
    );
    let results: Vec<Option<(Episode, Vec<GnnSample>)>> = (0..wanted)
        .into_par_iter()
        .map_init(
            || Dijkstra::new(0),
            |dijkstra, i| {
                if stop.load(Ordering::Relaxed) {
                    return None;
                }
                if deadline.is_some_and(|d| Instant::now() >= d) {
                    stop.store(true, Ordering::Relaxed);
                    return None;
                }
                let mut rng =
                    Rng::new(config.seed ^ (i as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15));
                let gi = usable[i % usable.len()];
                let g = graphs[gi];
                // One more pool node than the largest |M|, so that a pool node can be
                // the current one at every size.
                let pool = (k + 1).min(MAX_POOL).min(g.node_count() - 2);
                // A few tries for a directed graph's unreachable pairs.
                let ep = (0..8).find_map(|_| episode(g, gi, pool, &mut rng, dijkstra))?;
                let s = samples(&ep, 0, k, per, &mut rng);
                bar.inc(1);
                Some((ep, s))
            },
        )
        .collect();
    bar.finish_and_clear();
    let timed_out = stop.load(Ordering::Relaxed);
    let mut data = GnnDataset {
        timed_out,
        ..GnnDataset::default()
    };
    for (ep, mut s) in results.into_iter().flatten() {
        let index = data.episodes.len() as u32;
        for x in &mut s {
            x.episode = index;
        }
        data.episodes.push(ep);
        data.samples.extend(s);
    }
    data.elapsed = began.elapsed();
    Ok(data)
}

#[cfg(test)]
mod tests {
    use super::*;
    use copath_framework::GraphBuilder;

    fn ring(n: usize, directed: bool) -> Graph {
        let mut b = GraphBuilder::new(n, directed);
        for i in 0..n {
            b.add_edge(i, (i + 1) % n, 1.0 + (i % 3) as f64).unwrap();
            b.add_edge(i, (i + 5) % n, 4.5).unwrap();
        }
        b.build()
    }

    #[test]
    fn data_are_balanced_deterministic_and_labelled_in_range() {
        let (a, b) = (ring(30, false), ring(25, true));
        let cfg = GnnDataConfig {
            samples: 2000,
            max_mandatory: 6,
            per_episode: 50,
            seed: 4,
            ..GnnDataConfig::default()
        };
        let d1 = generate(&[&a, &b], &cfg).unwrap();
        let d2 = generate(&[&a, &b], &cfg).unwrap();
        assert_eq!(d1.samples, d2.samples);
        let h = d1.size_histogram();
        assert_eq!(h.len(), 7);
        let mean = d1.samples.len() as f64 / 6.0;
        for &c in &h[1..] {
            assert!((c as f64 - mean).abs() < 0.3 * mean, "{h:?}");
        }
        for s in &d1.samples {
            let ep = &d1.episodes[s.episode as usize];
            assert!(s.ties & !s.set == 0 && s.ties != 0);
            assert!(s.current == 0 || s.set >> (s.current - 1) & 1 == 0);
            let (list, labels) = s.layout(ep);
            assert_eq!(list.len(), s.size() + 2);
            assert!(!labels.is_empty());
        }
        assert!(d1.episodes.iter().any(|e| e.graph == 1));
    }
}

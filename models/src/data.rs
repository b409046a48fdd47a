//! Self-supervised training data: the paper's Algorithm 1 ([`generate`]), and
//! balanced, exactly labelled samples ([`balanced`]).
//!
//! A *planning state* `(s, d, M)` is a vehicle at node `s` that must reach `d` after
//! visiting every node of `M` (`s ∉ M`, `d ∉ M`). Arriving at a node of `M` serves
//! it: the forward move along an arc `s → t` leads from `(s, d, M)` to
//! `(t, d, M ∖ {t})`. The termination state of destination `i` is `F_i = (i, i, ∅)`.
//!
//! From every `F_i`, a backwards Dijkstra (A* with `h = 0`) over predecessor states
//! settles states in order of their optimal cost-to-go. The predecessors of
//! `(s, d, M)` over an arc `s' → s` are `(s', d, M)` and, when `s ≠ d`,
//! `(s', d, M ∪ {s})`; never one with `s'` in its own set, never an end state. Each
//! settled state with `M ≠ ∅` yields a [`Sample`]: the state and the first mandatory
//! node served on its optimal walk (propagated along the Dijkstra parent links), so a
//! sample is correct by construction.
//!
//! States are encoded as a node byte and a 64-bit set, so graphs have at most
//! [`MAX_NODES`] nodes (the GCN has one output per node and is meant for the paper's
//! 15–30-node graphs). The search from each destination is bounded by its share of the
//! state budget and by a shared deadline; destinations run in parallel (rayon). With
//! no deadline hit, the result is deterministic: each destination's search breaks cost
//! ties by discovery order, and results are concatenated by destination.

use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use copath_framework::{Error, Graph, NodeId, Result};
use rayon::prelude::*;
use rustc_hash::FxHashMap;

mod balanced;
pub use balanced::{BalancedConfig, balanced};

/// The largest graph the data generator and the GCN take.
pub const MAX_NODES: usize = 64;

/// One training pair: a planning state and the first mandatory node on its optimal walk.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Current node `s`.
    pub start: u8,
    /// Destination `d`.
    pub dest: u8,
    /// The remaining mandatory nodes `M` as a bit set (bit `v` = node `v`); never empty.
    pub mandatory: u64,
    /// The label: the first node of `M` the optimal walk serves (with several, the
    /// lowest of `ties` for [`balanced`] data).
    pub next: u8,
    /// Every optimal first node as a bit set (contains `next`): a model is right when
    /// it predicts any of them. Algorithm 1 finds one walk per state, so its samples
    /// carry `1 << next`; [`balanced`] labels carry every tie.
    pub ties: u64,
    /// The optimal cost of the walk from `s` through `M` to `d`.
    pub cost: f64,
}

impl Sample {
    /// The remaining mandatory nodes, ascending.
    pub fn mandatory_nodes(&self) -> Vec<NodeId> {
        bits(self.mandatory).collect()
    }

    /// `|M|`.
    pub fn size(&self) -> usize {
        self.mandatory.count_ones() as usize
    }
}

/// The nodes of a bit set, ascending.
pub fn bits(mut set: u64) -> impl Iterator<Item = NodeId> {
    std::iter::from_fn(move || {
        if set == 0 {
            None
        } else {
            let v = set.trailing_zeros();
            set &= set - 1;
            Some(v)
        }
    })
}

/// Budget of the data generation.
#[derive(Debug, Clone)]
pub struct DataConfig {
    /// Settled states over all destinations (each destination gets an equal share).
    /// Default 1 000 000.
    pub states: u64,
    /// Wall-time limit of the whole generation, if any.
    pub time_limit: Option<Duration>,
    /// Draw a progress bar on stderr (hidden when stderr is not a terminal).
    pub progress: bool,
}

impl Default for DataConfig {
    fn default() -> Self {
        DataConfig {
            states: 1_000_000,
            time_limit: None,
            progress: false,
        }
    }
}

/// Which generator made a [`Dataset`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DataKind {
    /// The paper's Algorithm 1 ([`generate`]).
    Paper,
    /// Balanced sizes with exact, tie-aware labels ([`balanced`]).
    Balanced,
}

impl DataKind {
    /// The name in the CLI and in model files: `paper` or `balanced`.
    pub fn name(self) -> &'static str {
        match self {
            DataKind::Paper => "paper",
            DataKind::Balanced => "balanced",
        }
    }
}

impl std::fmt::Display for DataKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Generated samples and how the generation went.
#[derive(Debug, Clone)]
pub struct Dataset {
    /// Nodes of the graph.
    pub nodes: usize,
    /// The graph's [`Graph::fingerprint`].
    pub fingerprint: u64,
    /// The generator.
    pub kind: DataKind,
    /// The samples: for Algorithm 1 grouped by destination, each group in settling
    /// order; for balanced data grouped by episode.
    pub samples: Vec<Sample>,
    /// Settled states, including those with `M = ∅` (Algorithm 1); labelled states
    /// (balanced data).
    pub settled: u64,
    /// Wall time of the generation.
    pub elapsed: Duration,
    /// Whether the deadline stopped some destination before its budget.
    pub timed_out: bool,
    /// Destinations whose whole state space was settled within the budget.
    pub exhausted: usize,
}

impl Dataset {
    /// Settled (or labelled) states per second.
    pub fn states_per_sec(&self) -> f64 {
        let s = self.elapsed.as_secs_f64();
        if s > 0.0 {
            self.settled as f64 / s
        } else {
            0.0
        }
    }

    /// How many samples have each `|M|` (index = |M|).
    pub fn size_histogram(&self) -> Vec<usize> {
        let mut h = vec![0usize; self.nodes + 1];
        for s in &self.samples {
            h[s.size()] += 1;
        }
        while h.len() > 1 && h.last() == Some(&0) {
            h.pop();
        }
        h
    }
}

/// Checks that `graph` fits the GCN (2 to [`MAX_NODES`] nodes).
///
/// # Errors
/// [`Error::TooLarge`] or [`Error::Invalid`] saying why.
pub fn check_graph(graph: &Graph) -> Result<()> {
    let n = graph.node_count();
    if n > MAX_NODES {
        return Err(Error::TooLarge {
            strategy: "gcn".into(),
            message: format!(
                "the graph has {n} nodes; the GCN takes at most {MAX_NODES} (one output per node; \
                 it is meant for the paper's 15-30-node scenario graphs)"
            ),
        });
    }
    if n < 2 {
        return Err(Error::Invalid {
            context: String::new(),
            field: "graph".into(),
            message: format!("the GCN needs a graph of at least 2 nodes, got {n}"),
        });
    }
    Ok(())
}

/// Runs Algorithm 1 on `graph`.
///
/// # Errors
/// When the graph does not fit ([`check_graph`]).
pub fn generate(graph: &Graph, config: &DataConfig) -> Result<Dataset> {
    check_graph(graph)?;
    let n = graph.node_count();
    let began = Instant::now();
    let deadline = config.time_limit.map(|t| began + t);
    let share = config.states.div_ceil(n as u64).max(1);
    let reversed = graph.reversed();
    let bar = crate::progress::Bar::new(
        config.progress,
        share * n as u64,
        "data   [{elapsed_precise}] {bar:40} {human_pos}/{human_len} states ({per_sec}, eta {eta})",
    );
    let stop = AtomicBool::new(false);
    let runs: Vec<Run> = (0..n as NodeId)
        .into_par_iter()
        .map(|d| backwards(&reversed, d, share, deadline, &stop, &bar))
        .collect();
    bar.finish_and_clear();
    let mut samples = Vec::with_capacity(runs.iter().map(|r| r.samples.len()).sum());
    let mut settled = 0;
    let mut exhausted = 0;
    for r in runs {
        settled += r.settled;
        exhausted += usize::from(r.exhausted);
        samples.extend(r.samples);
    }
    Ok(Dataset {
        nodes: n,
        fingerprint: graph.fingerprint(),
        kind: DataKind::Paper,
        samples,
        settled,
        elapsed: began.elapsed(),
        timed_out: stop.load(Ordering::Relaxed),
        exhausted,
    })
}

struct Run {
    samples: Vec<Sample>,
    settled: u64,
    exhausted: bool,
}

/// Per-state record of one backwards search.
struct Entry {
    node: u8,
    set: u64,
    cost: f64,
    /// First mandatory node of the best walk found so far (`u8::MAX` for `M = ∅`).
    label: u8,
    settled: bool,
}

#[inline]
fn key(node: u8, set: u64) -> u128 {
    (u128::from(set) << 8) | u128::from(node)
}

/// Backwards Dijkstra from `F_d`. `reversed` holds, for each node `s`, its in-arcs
/// `s' → s` as out-arcs `s → s'`.
fn backwards(
    reversed: &Graph,
    d: NodeId,
    budget: u64,
    deadline: Option<Instant>,
    stop: &AtomicBool,
    bar: &crate::progress::Bar,
) -> Run {
    let mut entries: Vec<Entry> = Vec::new();
    let mut index: FxHashMap<u128, u32> = FxHashMap::default();
    // Keys: cost bits (non-negative f64s order like their bits) then entry index, so
    // ties settle in discovery order.
    let mut heap: BinaryHeap<Reverse<(u64, u32)>> = BinaryHeap::new();
    let mut samples = Vec::new();
    let mut settled = 0u64;
    let d8 = d as u8;

    let push = |entries: &mut Vec<Entry>,
                index: &mut FxHashMap<u128, u32>,
                heap: &mut BinaryHeap<Reverse<(u64, u32)>>,
                node: u8,
                set: u64,
                cost: f64,
                label: u8| {
        match index.entry(key(node, set)) {
            std::collections::hash_map::Entry::Occupied(o) => {
                let e = &mut entries[*o.get() as usize];
                if !e.settled && cost < e.cost {
                    e.cost = cost;
                    e.label = label;
                    heap.push(Reverse((cost.to_bits(), *o.get())));
                }
            }
            std::collections::hash_map::Entry::Vacant(v) => {
                let id = entries.len() as u32;
                v.insert(id);
                entries.push(Entry {
                    node,
                    set,
                    cost,
                    label,
                    settled: false,
                });
                heap.push(Reverse((cost.to_bits(), id)));
            }
        }
    };

    push(&mut entries, &mut index, &mut heap, d8, 0, 0.0, u8::MAX);
    let mut pending_ticks = 0u64;
    let mut exhausted = false;
    loop {
        let Some(Reverse((bits_, id))) = heap.pop() else {
            exhausted = true;
            break;
        };
        let e = &mut entries[id as usize];
        if e.settled || e.cost.to_bits() != bits_ {
            continue;
        }
        e.settled = true;
        let (s, set, cost, label) = (e.node, e.set, e.cost, e.label);
        settled += 1;
        pending_ticks += 1;
        if set != 0 {
            samples.push(Sample {
                start: s,
                dest: d8,
                mandatory: set,
                next: label,
                ties: 1 << label,
                cost,
            });
        }
        if settled >= budget {
            break;
        }
        if pending_ticks == 4096 {
            bar.inc(pending_ticks);
            pending_ticks = 0;
            if stop.load(Ordering::Relaxed) || deadline.is_some_and(|t| Instant::now() >= t) {
                stop.store(true, Ordering::Relaxed);
                break;
            }
        }
        let s_bit = 1u64 << s;
        for (p, c) in reversed.arcs(u32::from(s)) {
            let p8 = p as u8;
            let p_bit = 1u64 << p;
            let next_cost = cost + c;
            // (p, d, M): p must not be in M, and it must not be the end state F_d.
            if set & p_bit == 0 && !(set == 0 && p == d) {
                push(
                    &mut entries,
                    &mut index,
                    &mut heap,
                    p8,
                    set,
                    next_cost,
                    label,
                );
            }
            // (p, d, M ∪ {s}): s is served on arrival; s ≠ d, p ∉ M ∪ {s}.
            if s != d8 {
                let bigger = set | s_bit;
                if bigger & p_bit == 0 {
                    push(
                        &mut entries,
                        &mut index,
                        &mut heap,
                        p8,
                        bigger,
                        next_cost,
                        s,
                    );
                }
            }
        }
    }
    bar.inc(pending_ticks);
    Run {
        samples,
        settled,
        exhausted,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use copath_framework::GraphBuilder;

    fn path3() -> Graph {
        // 0 - 1 - 2 with costs 1 and 2.
        let mut b = GraphBuilder::new(3, false);
        b.add_edge(0, 1, 1.0).unwrap();
        b.add_edge(1, 2, 2.0).unwrap();
        b.build()
    }

    #[test]
    fn settles_every_state_of_a_tiny_graph() {
        let g = path3();
        let data = generate(&g, &DataConfig::default()).unwrap();
        assert_eq!(data.exhausted, 3);
        // The state (0, 0, {2}): go to 2 and back, cost 6, first served 2.
        let s = data
            .samples
            .iter()
            .find(|s| s.start == 0 && s.dest == 0 && s.mandatory == 0b100)
            .unwrap();
        assert_eq!((s.next, s.cost), (2, 6.0));
        // (0, 2, {1}): 1 is on the way, served first.
        let s = data
            .samples
            .iter()
            .find(|s| s.start == 0 && s.dest == 2 && s.mandatory == 0b010)
            .unwrap();
        assert_eq!((s.next, s.cost), (1, 3.0));
        // No state has its node or its destination in its own set.
        for s in &data.samples {
            assert_eq!(s.mandatory & (1 << s.start), 0);
            assert_eq!(s.mandatory & (1 << s.dest), 0);
            assert!(s.mandatory & (1 << s.next) != 0);
        }
    }

    #[test]
    fn budget_bounds_the_work_and_is_deterministic() {
        let g = copath_generate::augv_like(12, 4);
        let cfg = DataConfig {
            states: 3000,
            ..DataConfig::default()
        };
        let a = generate(&g, &cfg).unwrap();
        let b = generate(&g, &cfg).unwrap();
        assert_eq!(a.settled, 3000);
        assert_eq!(a.samples, b.samples);
        assert!(!a.timed_out);
    }

    #[test]
    fn refuses_graphs_the_bit_sets_cannot_hold() {
        let g = copath_generate::geometric(65, 3, 1);
        assert!(matches!(
            generate(&g, &DataConfig::default()),
            Err(Error::TooLarge { .. })
        ));
    }
}

//! Measures how large a layered `graph` model (the `milp` graph formulation under
//! precedence pairs) microlp finishes: random connected graphs of `n` nodes and about
//! `3n` edges, `k` mandatory nodes and `k − 1` precedence pairs among them (forward
//! along a shuffled pool, one in ten backward, as the property tests draw them),
//! solved with `formulation=graph, backend=microlp` under a time limit. Prints, per
//! (n, k), the model's size (layers × arcs, the guard's measure, and its rows), the
//! median and maximum time and how many runs the limit stopped; the guard
//! `GRAPH_LAYERED_MAX_SIZE_MICROLP` is set from this table.
//!
//! ```sh
//! cargo run --release --example milp_layered_sizes -- [RUNS] [LIMIT_SECS] [SEED]
//! ```

use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::Context;
use copath::prelude::*;
use copath::solvers::milp::{Backend, Formulation, Milp};
use copath_generate::Rng;

/// A ring (connected) with `2n` random chords, undirected, costs 1 to 20.
fn graph(n: usize, rng: &mut Rng) -> Graph {
    let mut b = GraphBuilder::new(n, false);
    for u in 0..n {
        b.add_edge(u, (u + 1) % n, 1.0 + rng.below(20) as f64)
            .expect("valid edge");
    }
    for _ in 0..2 * n {
        let (u, v) = (rng.below(n), rng.below(n));
        if u != v {
            b.add_edge(u, v, 1.0 + rng.below(20) as f64)
                .expect("valid edge");
        }
    }
    b.build()
}

fn main() -> anyhow::Result<()> {
    copath::link_plugins();
    let args: Vec<u64> = std::env::args()
        .skip(1)
        .map(|a| a.parse().context("arguments are numbers"))
        .collect::<anyhow::Result<_>>()?;
    let runs = args.first().copied().unwrap_or(5);
    let limit = Duration::from_secs(args.get(1).copied().unwrap_or(10));
    let seed = args.get(2).copied().unwrap_or(1);
    let registry = Registry::global()?;
    let milp = Milp::new(Formulation::Graph, Backend::Microlp);
    println!("milp(graph, microlp) under k precedence pairs, {runs} runs, limit {limit:?}");
    println!("| n | arcs | k | layers x arcs | rows | median s | max s | stopped |");
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|");
    for (n, k) in [
        (10, 5),
        (10, 7),
        (10, 8),
        (15, 8),
        (20, 7),
        (20, 9),
        (20, 11),
        (30, 9),
        (30, 12),
        (40, 11),
        (60, 10),
    ] {
        let mut rng = Rng::new(seed ^ (n as u64) << 8 ^ k as u64);
        let mut times = Vec::new();
        let mut stopped = 0;
        let mut arcs = 0;
        for _ in 0..runs {
            let g = Arc::new(graph(n, &mut rng));
            arcs = g.arc_count();
            let mut pool: Vec<usize> = (2..n).collect();
            for i in (1..pool.len()).rev() {
                pool.swap(i, rng.below(i + 1));
            }
            pool.truncate(k);
            // k - 1 pairs forward along the pool (chains and forks), one in ten
            // backward (a cycle now and then: an infeasibility to prove), as the
            // property tests draw them.
            let pairs: Vec<[usize; 2]> = (1..k)
                .map(|_| {
                    let i = rng.below(k - 1);
                    let j = i + 1 + rng.below(k - 1 - i);
                    if rng.below(10) == 0 {
                        [pool[j], pool[i]]
                    } else {
                        [pool[i], pool[j]]
                    }
                })
                .collect();
            let constraints = vec![
                registry
                    .build_constraint(&serde_json::json!({"type": "mandatory", "nodes": pool}))?,
                registry
                    .build_constraint(&serde_json::json!({"type": "precedence", "pairs": pairs}))?,
            ];
            let inst = Instance::new("layered", Arc::clone(&g), 0, 1, constraints)?;
            let limits = Limits {
                time: Some(limit),
                nodes: None,
                cancel: None,
            };
            let t = Instant::now();
            let r = match copath::solve(&inst, &milp, None, limits.clone()) {
                Err(e @ Error::TooLarge { .. }) => {
                    println!("| {n} | {arcs} | {k} | refused: {e} |");
                    break;
                }
                other => other?,
            };
            times.push(t.elapsed().as_secs_f64());
            if r.status != Status::Optimal && r.status != Status::Infeasible {
                stopped += 1;
            }
        }
        if times.is_empty() {
            continue;
        }
        times.sort_by(f64::total_cmp);
        // The layered model: a layer of arc columns per leg; a balance row per node and
        // leg, a leave and an enter row per mandatory node and leg, a row per pair and
        // position, and the assignment rows.
        let rows = (k + 1) * n + 2 * k * (k + 1) + (k - 1) * k + 2 * k;
        println!(
            "| {n} | {arcs} | {k} | {} | {rows} | {:.2} | {:.2} | {stopped} |",
            (k + 1) * arcs,
            times[times.len() / 2],
            times[times.len() - 1],
        );
    }
    Ok(())
}

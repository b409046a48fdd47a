//! Compares search strategies on generated AUGV-like graphs, in the layout of the
//! paper's tables: average tree-node (or state) visits and average time per solver per
//! |M|. Every run is cross-checked: all exact strategies must agree on the optimum.
//!
//! ```sh
//! cargo run --release --example compare_strategies -- [NODES] [INSTANCES_PER_M] [M_MIN] [M_MAX] [SEED]
//! cargo run --release --example compare_strategies -- 23 20 5 12 1
//! ```

use std::sync::Arc;
use std::time::Instant;

use anyhow::{Context, bail};
use copath::prelude::*;
use copath_generate::{Rng, augv_like, far_pairs, random_mandatory};

struct Solver {
    label: &'static str,
    strategy: &'static str,
    lower_bound: Option<&'static str>,
    bounder: &'static str,
}

const SOLVERS: &[Solver] = &[
    Solver {
        label: "dp",
        strategy: "dp",
        lower_bound: None,
        bounder: "none",
    },
    Solver {
        label: "bnb(pi, none)",
        strategy: "bnb",
        lower_bound: Some("pi"),
        bounder: "none",
    },
    Solver {
        label: "bnb(pi, local-search)",
        strategy: "bnb",
        lower_bound: Some("pi"),
        bounder: "local-search",
    },
    Solver {
        label: "bnb(one-tree, local-search)",
        strategy: "bnb",
        lower_bound: Some("one-tree"),
        bounder: "local-search",
    },
    Solver {
        label: "auto",
        strategy: "auto",
        lower_bound: None,
        bounder: "none",
    },
    Solver {
        label: "astar-mst",
        strategy: "astar-mst",
        lower_bound: None,
        bounder: "none",
    },
];

fn main() -> anyhow::Result<()> {
    copath::link_plugins();
    let args: Vec<u64> = std::env::args()
        .skip(1)
        .map(|a| a.parse().context("arguments are numbers"))
        .collect::<anyhow::Result<_>>()?;
    let get = |i: usize, d: u64| args.get(i).copied().unwrap_or(d);
    let (nodes, per_m, m_min, m_max, seed) =
        (get(0, 23), get(1, 20), get(2, 5), get(3, 12), get(4, 1));
    let graph = Arc::new(augv_like(nodes as usize, seed));
    let pairs = far_pairs(&graph, 0.2);
    let registry = Registry::global()?;
    let mut rng = Rng::new(seed ^ 0x9e37_79b9);
    println!(
        "graph: augv_like({nodes}, seed {seed}), {} arcs; {per_m} instances per |M|",
        graph.arc_count()
    );
    print!("| |M| |");
    for s in SOLVERS {
        print!(" {} nodes | {} ms |", s.label, s.label);
    }
    println!();
    print!("|---|");
    for _ in SOLVERS {
        print!("---:|---:|");
    }
    println!();
    for m in m_min..=m_max {
        let mut sum_nodes = vec![0u64; SOLVERS.len()];
        let mut sum_ms = vec![0f64; SOLVERS.len()];
        for i in 0..per_m {
            let (s, t) = pairs[rng.below(pairs.len())];
            let mand = random_mandatory(&graph, s, t, m as usize, seed + 1000 * m + i);
            let inst =
                copath::mandatory_instance(format!("m{m}-{i}"), Arc::clone(&graph), s, t, mand)?;
            let mut optimum = None;
            for (j, sv) in SOLVERS.iter().enumerate() {
                let mut o = PluginOptions::new();
                if let Some(lb) = sv.lower_bound {
                    o.set("lower-bound", lb);
                }
                let strategy = registry.build_strategy(sv.strategy, &o)?;
                let bounder = registry.build_bounder(sv.bounder, &PluginOptions::new())?;
                // Median of 5 timed runs; the work count is deterministic.
                let mut times = Vec::new();
                let mut report = None;
                for _ in 0..5 {
                    let t0 = Instant::now();
                    let r = copath::solve(
                        &inst,
                        strategy.as_ref(),
                        Some(bounder.as_ref()),
                        Limits::NONE,
                    )?;
                    times.push(t0.elapsed().as_secs_f64() * 1e3);
                    report = Some(r);
                }
                times.sort_by(f64::total_cmp);
                let r = report.context("ran")?;
                if r.status != Status::Optimal {
                    bail!("{} on {}: status {}", sv.label, inst.name(), r.status);
                }
                let cost = r.cost.context("cost")?;
                match optimum {
                    None => optimum = Some(cost),
                    Some(o) if !copath::costs_agree(o, cost) => {
                        bail!(
                            "{} on {}: cost {cost} disagrees with {o}",
                            sv.label,
                            inst.name()
                        )
                    }
                    _ => {}
                }
                sum_nodes[j] += r.stats.nodes;
                sum_ms[j] += times[2];
            }
        }
        print!("| {m} |");
        for j in 0..SOLVERS.len() {
            print!(
                " {} | {:.4} |",
                sum_nodes[j] / per_m,
                sum_ms[j] / per_m as f64
            );
        }
        println!();
    }
    Ok(())
}

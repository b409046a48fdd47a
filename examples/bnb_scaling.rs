//! Measures `bnb` (1-tree bound, local-search incumbent) on larger mandatory sets:
//! |M| = 20, 30, 40 on generated geometric graphs of 300 and 1500 nodes. Reports the
//! median and maximum time per instance, closure included, and the median node count;
//! every answer is checked to be proven optimal.
//!
//! ```sh
//! cargo run --release --example bnb_scaling -- [INSTANCES] [SEED]
//! ```

use std::sync::Arc;
use std::time::Instant;

use anyhow::{Context, bail};
use copath::prelude::*;
use copath_generate::{Rng, geometric, random_mandatory};

fn main() -> anyhow::Result<()> {
    copath::link_plugins();
    let args: Vec<u64> = std::env::args()
        .skip(1)
        .map(|a| a.parse().context("arguments are numbers"))
        .collect::<anyhow::Result<_>>()?;
    let per = args.first().copied().unwrap_or(10);
    let seed = args.get(1).copied().unwrap_or(7);
    let registry = Registry::global()?;
    let strategy =
        registry.build_strategy("bnb", &PluginOptions::new().with("lower-bound", "one-tree"))?;
    let bounder = registry.build_bounder("local-search", &PluginOptions::new())?;
    println!("bnb(one-tree, local-search), {per} instances per row, seed {seed}");
    println!("| nodes | |M| | median ms | max ms | median tree nodes |");
    println!("|---:|---:|---:|---:|---:|");
    for n in [300usize, 1500] {
        let graph = Arc::new(geometric(n, 4, seed));
        for m in [20usize, 30, 40] {
            let mut rng = Rng::new(seed ^ (n as u64) << 8 ^ m as u64);
            let mut times = Vec::new();
            let mut nodes = Vec::new();
            for i in 0..per {
                let s = rng.below(n) as NodeId;
                let t = rng.below(n) as NodeId;
                let mand = random_mandatory(&graph, s, t, m, seed + i);
                let inst = copath::mandatory_instance(
                    format!("n{n}-m{m}-{i}"),
                    Arc::clone(&graph),
                    s,
                    t,
                    mand,
                )?;
                let t0 = Instant::now();
                let r = copath::solve(
                    &inst,
                    strategy.as_ref(),
                    Some(bounder.as_ref()),
                    Limits::NONE,
                )?;
                times.push(t0.elapsed().as_secs_f64() * 1e3);
                if r.status != Status::Optimal {
                    bail!("{}: status {}", inst.name(), r.status);
                }
                nodes.push(r.stats.nodes);
            }
            times.sort_by(f64::total_cmp);
            nodes.sort_unstable();
            println!(
                "| {n} | {m} | {:.2} | {:.2} | {} |",
                times[times.len() / 2],
                times[times.len() - 1],
                nodes[nodes.len() / 2]
            );
        }
    }
    Ok(())
}

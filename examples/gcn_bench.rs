//! Measures a trained GCN on its graph, with the paper's protocol (far pairs, random
//! mandatory sets): inference latency (per call and per instance), the gap of the GCN
//! order to the optimum and to `local-search`, and bnb(π) node visits without an
//! upper bound, with `local-search`, and with `gcn`. Every bnb run is checked against
//! the optimum of `auto`.
//!
//! ```sh
//! cargo run --release --example gcn_bench -- GRAPH MODEL [INSTANCES_PER_M] [M_MIN] [M_MAX] [SEED]
//! cargo run --release --example gcn_bench -- scenarios/g2.json models/g2.safetensors 20 5 12 1
//! ```
//! With `--features gcn` it also times libtorch's forward pass of the same model.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use anyhow::{Context, bail};
use copath::models::bounder::predict_order;
use copath::models::model::Scratch;
use copath::models::{GcnBounder, GcnModel, ModelFile};
use copath::prelude::*;
use copath_generate::{Rng, far_pairs, random_mandatory};

fn main() -> anyhow::Result<()> {
    copath::link_plugins();
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 2 {
        bail!("usage: gcn_bench GRAPH MODEL [INSTANCES_PER_M] [M_MIN] [M_MAX] [SEED]");
    }
    let num = |i: usize, d: u64| -> anyhow::Result<u64> {
        args.get(i)
            .map_or(Ok(d), |a| a.parse().context("arguments 3.. are numbers"))
    };
    let (per_m, m_min, m_max, seed) = (num(2, 20)?, num(3, 5)?, num(4, 12)?, num(5, 1)?);
    let graph = Arc::new(copath::framework::formats::read_graph(&PathBuf::from(
        &args[0],
    ))?);
    let file = ModelFile::read(&PathBuf::from(&args[1]))?;
    let model = file.for_graph(&graph)?;
    let bounder = GcnBounder::new(file);
    let registry = Registry::global()?;
    let pairs = far_pairs(&graph, 0.2);
    let mut rng = Rng::new(seed ^ 0x5eed);
    let t = &model.meta().training;
    println!(
        "graph {} ({} nodes); model: validation top-1 {:.2}% (uniform {:.2}%), {} training samples, {} epochs",
        args[0],
        graph.node_count(),
        100.0 * t.val_accuracy,
        100.0 * t.baseline_accuracy,
        t.train_samples,
        t.epochs
    );

    // Latency at |M| = 12 (or the largest the graph allows).
    let k = 12.min(graph.node_count() - 2);
    let instances: Vec<Problem> = (0..200)
        .map(|i| {
            let (s, d) = pairs[rng.below(pairs.len())];
            let m = random_mandatory(&graph, s, d, k, seed * 7919 + i);
            let inst = copath::mandatory_instance("lat", Arc::clone(&graph), s, d, m)?;
            Ok(Problem::new(&inst))
        })
        .collect::<copath::Result<_>>()?;
    let mut scratch = Scratch::default();
    let reps = 20;
    let t0 = Instant::now();
    let mut calls = 0u64;
    for _ in 0..reps {
        for p in &instances {
            let order = predict_order(&model, p, &mut scratch).context("an order")?;
            calls += order.len().saturating_sub(1) as u64;
        }
    }
    let total = t0.elapsed().as_secs_f64();
    let per_instance_ms = 1e3 * total / (reps * instances.len()) as f64;
    let per_call_us = 1e6 * total / calls as f64;
    println!(
        "inference (pure Rust), |M| = {k}: {per_instance_ms:.4} ms per instance, {per_call_us:.1} µs per forward pass ({} passes per instance)",
        calls / (reps * instances.len()) as u64
    );
    tch_latency(&model, &instances[0])?;

    println!();
    println!(
        "| \\|M\\| | optimum | gcn gap % | local-search gap % | gcn vs local-search % | bnb(π) nodes, no bound | bnb(π) + local-search | bnb(π) + gcn | bnb(1-tree) + gcn | gcn ms/instance |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    let pi = PluginOptions::new().with("lower-bound", "pi");
    let bnb_pi = registry.build_strategy("bnb", &pi)?;
    let bnb_tree = registry.build_strategy("bnb", &PluginOptions::new())?;
    let auto = registry.build_strategy("auto", &PluginOptions::new())?;
    let none = registry.build_bounder("none", &PluginOptions::new())?;
    let ls = registry.build_bounder("local-search", &PluginOptions::new())?;
    for m in m_min..=m_max.min(graph.node_count() as u64 - 2) {
        let (mut opt_sum, mut gcn_gap, mut ls_gap, mut gcn_vs_ls, mut gcn_ms) =
            (0.0, 0.0, 0.0, 0.0, 0.0);
        let mut nodes = [0u64; 4];
        for i in 0..per_m {
            let (s, d) = pairs[rng.below(pairs.len())];
            let mand = random_mandatory(&graph, s, d, m as usize, seed + 1000 * m + i);
            let inst =
                copath::mandatory_instance(format!("m{m}-{i}"), Arc::clone(&graph), s, d, mand)?;
            let opt = copath::solve(&inst, auto.as_ref(), None, Limits::NONE)?;
            let optimum = opt.cost.context("auto solves")?;
            let runs = [
                (bnb_pi.as_ref(), none.as_ref()),
                (bnb_pi.as_ref(), ls.as_ref()),
                (bnb_pi.as_ref(), &bounder as &dyn UpperBoundProvider),
                (bnb_tree.as_ref(), &bounder as &dyn UpperBoundProvider),
            ];
            let mut ubs = [f64::NAN; 4];
            for (j, (strategy, b)) in runs.into_iter().enumerate() {
                let r = copath::solve(&inst, strategy, Some(b), Limits::NONE)?;
                if r.status != Status::Optimal
                    || !copath::costs_agree(r.cost.unwrap_or(f64::NAN), optimum)
                {
                    bail!(
                        "run {j} on {}: {} {:?} vs optimum {optimum}",
                        inst.name(),
                        r.status,
                        r.cost
                    );
                }
                nodes[j] += r.stats.nodes;
                ubs[j] = r.stats.upper_bound.unwrap_or(f64::NAN);
            }
            let t0 = Instant::now();
            let p = Problem::new(&inst);
            predict_order(&model, &p, &mut scratch).context("an order")?;
            gcn_ms += t0.elapsed().as_secs_f64() * 1e3;
            opt_sum += optimum;
            gcn_gap += 100.0 * (ubs[2] - optimum) / optimum;
            ls_gap += 100.0 * (ubs[1] - optimum) / optimum;
            gcn_vs_ls += 100.0 * (ubs[2] - ubs[1]) / ubs[1];
        }
        let n = per_m as f64;
        println!(
            "| {m} | {:.1} | {:.2} | {:.2} | {:+.2} | {} | {} | {} | {} | {:.4} |",
            opt_sum / n,
            gcn_gap / n,
            ls_gap / n,
            gcn_vs_ls / n,
            nodes[0] / per_m,
            nodes[1] / per_m,
            nodes[2] / per_m,
            nodes[3] / per_m,
            gcn_ms / n
        );
    }
    Ok(())
}

#[cfg(feature = "gcn")]
fn tch_latency(model: &GcnModel, p: &Problem) -> anyhow::Result<()> {
    copath::models::train::set_threads(1);
    let reference = copath::models::train::TchGcn::new(model)?;
    let set = p.mandatory().iter().fold(0u64, |acc, &v| acc | 1 << v);
    let reps = 2000;
    let t0 = Instant::now();
    for _ in 0..reps {
        std::hint::black_box(reference.logits(p.start(), p.dest(), set));
    }
    println!(
        "inference (libtorch, 1 thread): {:.1} µs per forward pass",
        1e6 * t0.elapsed().as_secs_f64() / f64::from(reps)
    );
    Ok(())
}

#[cfg(not(feature = "gcn"))]
fn tch_latency(_model: &GcnModel, _p: &Problem) -> anyhow::Result<()> {
    println!("inference (libtorch): build with --features gcn to time it");
    Ok(())
}

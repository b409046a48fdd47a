//! Benchmark (not a test): the upper-bound providers compared on instances no model
//! was trained on — the order's gap to the optimum, and the node visits of bnb(π) and
//! bnb(1-tree) started from each bound — for `none`, `nearest`, `local-search`, any
//! number of per-graph GCN models and the general model (`gnn`).
//!
//! ```text
//! cargo run --release --example bound_compare -- GRAPH [options]
//!   --gcn NAME=FILE     a per-graph GCN model (repeatable; skipped on other graphs)
//!   --gnn FILE          the general model (default: the shipped one)
//!   --sizes 5,6,12,20   |M| values (default 5..=12,15,20,30, capped at n − 2)
//!   --per N             instances per size (default 20)
//!   --seed S            instance seed (default 1000: the training data never used it)
//!   --limit SECS        time limit of every solve (default 10)
//!   --far               start/dest among the 20 % farthest pairs (the paper's protocol)
//!   --beam W            also the general model with a beam of W partial orders
//!   --opt-limit SECS    time limit of the optimum's solve (default: 6 × --limit)
//! ```
//! The optimum is `auto`'s; an instance it does not prove within the limit is skipped
//! (and counted). A bnb run that hits the limit counts its nodes so far and is
//! reported in the `capped` column. Every proven bnb result is checked against the
//! optimum.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use copath::models::GcnBounder;
use copath::models::ModelFile;
use copath::models::gnn::{GnnBounder, GnnModel};
use copath::prelude::*;
use copath::{LimitClock, Terminal};
use copath_generate::{Rng, far_pairs, random_mandatory};

struct Row {
    gap: Vec<f64>,
    ms: Vec<f64>,
    pi_nodes: Vec<u64>,
    tree_nodes: Vec<u64>,
    capped: usize,
}

fn main() -> anyhow::Result<()> {
    copath::link_plugins();
    let args: Vec<String> = std::env::args().skip(1).collect();
    let graph_path = args
        .first()
        .context("usage: bound_compare GRAPH [options]")?;
    let mut gcn_files: Vec<(String, PathBuf)> = Vec::new();
    let mut gnn_file: Option<PathBuf> = None;
    let mut sizes: Vec<usize> = (5..=12).chain([15, 20, 30]).collect();
    let (mut per, mut seed, mut limit, mut far) = (20usize, 1000u64, 10.0f64, false);
    let mut beam = 1usize;
    let mut opt_limit: Option<f64> = None;
    let mut i = 1;
    while i < args.len() {
        let val = || args.get(i + 1).context("an option needs a value");
        match args[i].as_str() {
            "--gcn" => {
                let (name, file) = val()?.split_once('=').context("--gcn NAME=FILE")?;
                gcn_files.push((name.to_string(), PathBuf::from(file)));
            }
            "--gnn" => gnn_file = Some(PathBuf::from(val()?)),
            "--sizes" => {
                sizes = val()?
                    .split(',')
                    .map(str::parse)
                    .collect::<Result<_, _>>()
                    .context("--sizes 5,6,7")?;
            }
            "--per" => per = val()?.parse()?,
            "--beam" => beam = val()?.parse()?,
            "--opt-limit" => opt_limit = Some(val()?.parse()?),
            "--seed" => seed = val()?.parse()?,
            "--limit" => limit = val()?.parse()?,
            "--far" => {
                far = true;
                i += 1;
                continue;
            }
            other => bail!("unknown option {other}"),
        }
        i += 2;
    }
    let graph = Arc::new(copath::framework::formats::read_graph(&PathBuf::from(
        graph_path,
    ))?);
    let n = graph.node_count();
    let registry = Registry::global()?;
    let none = PluginOptions::new();
    let mut bounders: Vec<(String, Box<dyn UpperBoundProvider>)> = vec![
        ("none".into(), registry.build_bounder("none", &none)?),
        ("nearest".into(), registry.build_bounder("nearest", &none)?),
        (
            "local-search".into(),
            registry.build_bounder("local-search", &none)?,
        ),
    ];
    for (name, file) in &gcn_files {
        let f = ModelFile::read(file)?;
        if f.for_graph(&graph).is_ok() {
            bounders.push((name.clone(), Box::new(GcnBounder::new(f))));
        } else {
            eprintln!("{name}: trained for another graph, skipped");
        }
    }
    let gnn = match &gnn_file {
        Some(f) => GnnBounder::new(GnnModel::read(f)?),
        None => GnnBounder::shipped()?,
    };
    let t = &gnn.model().meta().training;
    bounders.push(("gnn".into(), Box::new(gnn.clone())));
    if beam > 1 {
        bounders.push((
            format!("gnn beam {beam}"),
            Box::new(gnn.clone().with_beam(beam)),
        ));
    }
    println!(
        "graph {graph_path}: {n} nodes, {} arcs, {}; gnn validation top-1 {:.1} % (uniform {:.1} %), {} training graphs",
        graph.arc_count(),
        if graph.is_directed() {
            "directed"
        } else {
            "undirected"
        },
        100.0 * t.val_accuracy,
        100.0 * t.baseline_accuracy,
        t.graphs.len()
    );
    let bnb_pi = registry.build_strategy("bnb", &PluginOptions::new().with("lower-bound", "pi"))?;
    let bnb_tree = registry.build_strategy("bnb", &PluginOptions::new())?;
    let auto = registry.build_strategy("auto", &PluginOptions::new())?;
    let limits = Limits {
        time: Some(Duration::from_secs_f64(limit)),
        ..Limits::NONE
    };
    let opt_limits = Limits {
        time: Some(Duration::from_secs_f64(opt_limit.unwrap_or(6.0 * limit))),
        ..Limits::NONE
    };
    let pairs = if far {
        far_pairs(&graph, 0.2)
    } else {
        Vec::new()
    };
    let mut rng = Rng::new(seed);
    let names: Vec<&str> = bounders.iter().map(|(b, _)| b.as_str()).collect();
    print!("\n| \\|M\\| | solved |");
    for b in &names[1..] {
        print!(" {b} gap % |");
    }
    for b in &names {
        print!(" π {b} |");
    }
    for b in &names {
        print!(" 1-tree {b} |");
    }
    for b in &names[1..] {
        print!(" {b} ms |");
    }
    println!(" capped |");
    println!("|{}", "---:|".repeat(2 + 4 * names.len() - 1));
    for &k in sizes.iter().filter(|&&k| k + 2 <= n) {
        let mut row = Row {
            gap: vec![0.0; names.len()],
            ms: vec![0.0; names.len()],
            pi_nodes: vec![0; names.len()],
            tree_nodes: vec![0; names.len()],
            capped: 0,
        };
        let (mut solved, mut skipped) = (0usize, 0usize);
        for i in 0..per {
            let (s, d) = if far {
                pairs[rng.below(pairs.len())]
            } else {
                let s = rng.below(n) as NodeId;
                let mut d = rng.below(n) as NodeId;
                while d == s {
                    d = rng.below(n) as NodeId;
                }
                (s, d)
            };
            let m = random_mandatory(&graph, s, d, k, seed * 7919 + (k * 1000 + i) as u64);
            let inst =
                copath::mandatory_instance(format!("m{k}-{i}"), Arc::clone(&graph), s, d, m)?;
            let opt = copath::solve(&inst, auto.as_ref(), None, opt_limits.clone())?;
            let Some(optimum) = opt.cost.filter(|_| opt.status == Status::Optimal) else {
                skipped += 1;
                continue;
            };
            solved += 1;
            let problem = Problem::new(&inst);
            let closure = Closure::compute(&graph, &problem.terminals());
            for (j, (_, b)) in bounders.iter().enumerate() {
                let clock = LimitClock::unlimited();
                let ctx = SearchContext {
                    problem: &problem,
                    closure: Some(&closure),
                    incumbent: None,
                    clock: &clock,
                    observer: None,
                };
                let t0 = Instant::now();
                let order = b.propose(&ctx)?;
                row.ms[j] += 1e3 * t0.elapsed().as_secs_f64();
                if let Some(o) = order {
                    let cost = closure.order_cost(&Terminal::indices(&o));
                    row.gap[j] += (100.0 * (cost - optimum) / optimum).max(0.0);
                }
                for (strategy, nodes) in [
                    (bnb_pi.as_ref(), &mut row.pi_nodes[j]),
                    (bnb_tree.as_ref(), &mut row.tree_nodes[j]),
                ] {
                    let r = copath::solve(&inst, strategy, Some(b.as_ref()), limits.clone())?;
                    *nodes += r.stats.nodes;
                    if r.status == Status::Optimal {
                        if !copath::costs_agree(r.cost.unwrap_or(f64::NAN), optimum) {
                            bail!(
                                "{} on {}: {:?} vs optimum {optimum}",
                                names[j],
                                inst.name(),
                                r.cost
                            );
                        }
                    } else {
                        row.capped += 1;
                    }
                }
            }
        }
        if solved == 0 {
            println!("| {k} | 0 of {per} |");
            continue;
        }
        let f = solved as f64;
        print!(
            "| {k} | {solved}{} |",
            if skipped > 0 {
                format!(" ({skipped} unproven)")
            } else {
                String::new()
            }
        );
        for j in 1..names.len() {
            print!(" {:.2} |", row.gap[j] / f);
        }
        for j in 0..names.len() {
            print!(" {} |", row.pi_nodes[j] / solved as u64);
        }
        for j in 0..names.len() {
            print!(" {} |", row.tree_nodes[j] / solved as u64);
        }
        for j in 1..names.len() {
            print!(" {:.3} |", row.ms[j] / f);
        }
        println!(" {} |", row.capped);
    }
    Ok(())
}

//! TSPTW-style benchmark of the strategies that honour resource constraints: time
//! windows on every mandatory node, of three widths, on the scenario graphs G1–G4 and
//! on a generated 300-node graph. Prints a markdown table of the average time and node
//! count per strategy, |M| and width, with how many runs proved their answer; every
//! proof is cross-checked against the others (the program fails on a disagreement).
//!
//! Windows follow the usual TSPTW generation (Dumas et al. 1995): a random service
//! order is walked at closure costs, and each node's window is centred on its arrival
//! time, so every instance is feasible. Widths are a fraction of that order's total
//! time: tight 5 %, medium 20 %, loose 50 %.
//!
//! ```sh
//! cargo run --release --example tsptw_bench -- [INSTANCES_PER_CELL=2] [TIME_LIMIT_SECS=10] [SOLVERS=all]
//! ```
//!
//! `SOLVERS` is a comma-separated list of the labels in the table (`dp,auto`), to rerun
//! some of them on the very same instances (the instances depend only on the seed).

use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use copath::plugins::{TimeWindows, Window};
use copath::prelude::*;
use copath::{Closure, Graph};
use copath_generate::{Rng, geometric};

const WIDTHS: [(&str, f64); 3] = [("tight", 0.05), ("medium", 0.20), ("loose", 0.50)];

/// Label, strategy, options, bounder.
type Solver = (
    &'static str,
    &'static str,
    &'static [(&'static str, &'static str)],
    &'static str,
);

const SOLVERS: &[Solver] = &[
    ("dp", "dp", &[], "none"),
    ("bnb(1-tree, ls)", "bnb", &[], "local-search"),
    (
        "bnb(pi, ls)",
        "bnb",
        &[("lower-bound", "pi")],
        "local-search",
    ),
    ("milp", "milp", &[], "none"),
    ("auto", "auto", &[], "none"),
];

/// A time-windowed instance from `start` to `dest` serving `m`, windows around the
/// arrival times of a random order.
fn windowed(
    g: &Arc<Graph>,
    start: NodeId,
    dest: NodeId,
    m: &[NodeId],
    width: f64,
    rng: &mut Rng,
) -> anyhow::Result<Option<Instance>> {
    let mut terminals = vec![start];
    terminals.extend_from_slice(m);
    terminals.push(dest);
    let c = Closure::compute(g, &terminals);
    let mut order: Vec<usize> = (1..=m.len()).collect();
    rng.shuffle(&mut order);
    let total = c.order_cost(&order);
    if !total.is_finite() {
        return Ok(None);
    }
    let w = width * total;
    let mut t = 0.0;
    let mut at = 0;
    let mut windows = Vec::with_capacity(m.len());
    for &i in &order {
        t += c.cost(at, i);
        windows.push(Window {
            node: c.node(i),
            open: (t - w / 2.0).max(0.0),
            close: t + w / 2.0,
            service: 0.0,
        });
        at = i;
    }
    let tw = TimeWindows::new(windows, 0.0)?;
    Ok(Some(
        Instance::builder(Arc::clone(g), start.into(), dest.into())
            .name(format!("{start}-{dest}"))
            .constraint(Box::new(tw))
            .build()?,
    ))
}

#[derive(Default, Clone)]
struct Cell {
    runs: u32,
    proved: u32,
    ms: f64,
    nodes: f64,
}

fn main() -> anyhow::Result<()> {
    copath::link_plugins();
    let args: Vec<String> = std::env::args().skip(1).collect();
    let per_cell: usize = args.first().map_or(Ok(2), |s| s.parse())?;
    let limit: f64 = args.get(1).map_or(Ok(10.0), |s| s.parse())?;
    let only: Option<Vec<String>> = args
        .get(2)
        .filter(|s| s.as_str() != "all")
        .map(|s| s.split(',').map(str::to_string).collect());
    let registry = Registry::global()?;
    let limits = Limits {
        time: Some(Duration::from_secs_f64(limit)),
        nodes: None,
        cancel: None,
    };
    let mut graphs: Vec<(String, Arc<Graph>)> = Vec::new();
    for name in ["g1", "g2", "g3", "g4"] {
        let g = copath::framework::formats::read_graph(format!("scenarios/{name}.json").as_ref())
            .context("run from the repository root")?;
        graphs.push((name.to_uppercase(), Arc::new(g)));
    }
    graphs.push(("geometric-300".into(), Arc::new(geometric(300, 4, 7))));
    println!("| graph | \\|M\\| | windows | solver | proved | avg ms | avg nodes |");
    println!("|---|---:|---|---|---:|---:|---:|");
    let mut rng = Rng::new(2026);
    for (gname, g) in &graphs {
        let n = g.node_count();
        for k in [10usize, 15, 20, 25] {
            if k + 2 > n {
                continue;
            }
            for (wname, width) in WIDTHS {
                let mut cells = vec![Cell::default(); SOLVERS.len()];
                let mut made = 0;
                while made < per_cell {
                    let mut nodes: Vec<NodeId> = (0..n as NodeId).collect();
                    rng.shuffle(&mut nodes);
                    let (start, dest) = (nodes[0], nodes[1]);
                    let Some(inst) = windowed(g, start, dest, &nodes[2..2 + k], width, &mut rng)?
                    else {
                        continue;
                    };
                    made += 1;
                    let mut proofs: Vec<(String, Status, Option<f64>)> = Vec::new();
                    for (i, &(label, name, opts, bounder)) in SOLVERS.iter().enumerate() {
                        if only.as_ref().is_some_and(|o| !o.iter().any(|x| x == label)) {
                            continue;
                        }
                        let mut o = PluginOptions::new();
                        for &(key, v) in opts {
                            o.set(key, v);
                        }
                        let s = registry.build_strategy(name, &o)?;
                        let b = registry.build_bounder(bounder, &PluginOptions::new())?;
                        let t0 = Instant::now();
                        let r = match solve(&inst, s.as_ref(), Some(b.as_ref()), limits.clone()) {
                            Ok(r) => r,
                            Err(Error::TooLarge { .. }) => continue,
                            Err(e) => return Err(e.into()),
                        };
                        let cell = &mut cells[i];
                        cell.runs += 1;
                        cell.ms += t0.elapsed().as_secs_f64() * 1e3;
                        cell.nodes += r.stats.nodes as f64;
                        if matches!(r.status, Status::Optimal | Status::Infeasible) {
                            cell.proved += 1;
                            proofs.push((label.to_string(), r.status, r.cost));
                        }
                    }
                    if let Some((first, status, cost)) = proofs.first() {
                        for (label, s, c) in &proofs {
                            let agree = s == status
                                && match (c, cost) {
                                    (Some(a), Some(b)) => copath::costs_agree(*a, *b),
                                    (None, None) => true,
                                    _ => false,
                                };
                            if !agree {
                                bail!(
                                    "{gname} |M|={k} {wname} {}: {label} says {s} {c:?}, {first} {status} {cost:?}",
                                    inst.name()
                                );
                            }
                        }
                    }
                }
                for (cell, &(label, ..)) in cells.iter().zip(SOLVERS) {
                    if only.as_ref().is_some_and(|o| !o.iter().any(|x| x == label)) {
                        continue;
                    }
                    if cell.runs == 0 {
                        println!("| {gname} | {k} | {wname} | {label} | refused | | |");
                        continue;
                    }
                    let r = f64::from(cell.runs);
                    println!(
                        "| {gname} | {k} | {wname} | {label} | {}/{} | {:.2} | {:.0} |",
                        cell.proved,
                        cell.runs,
                        cell.ms / r,
                        cell.nodes / r
                    );
                }
            }
        }
    }
    Ok(())
}

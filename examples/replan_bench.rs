//! Benchmark (not a test): a mission's re-plan against a fresh solve of the same
//! instance, after a `block` on the current path, a `cost` change off the path and an
//! `add` of one task.
//!
//! ```text
//! cargo run --release --example replan_bench -- grid NODES M [STRATEGY]
//! cargo run --release --example replan_bench -- osm FILE.osm.pbf M [STRATEGY]
//! ```
//! The graph is in memory for both (as in `copath serve`); the fresh solve computes
//! its closure (Dijkstra, one search per terminal) and searches; the re-plan keeps the
//! trees the change cannot affect and is seeded with the previous plan. Each line:
//! event, fresh ms, re-plan ms, ratio, trees kept/searched; both answers are checked
//! to agree.

use std::sync::Arc;
use std::time::Instant;

use anyhow::{Context, bail};
use copath::framework::mission::{Event, Mission};
use copath::{Graph, Instance, Limits, NodeId, PluginOptions, Registry, costs_agree};
use copath_generate as generate;

fn main() -> anyhow::Result<()> {
    copath::link_plugins();
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (kind, what, m) = match args.as_slice() {
        [k, w, m, ..] => (k.as_str(), w.as_str(), m.parse::<usize>()?),
        _ => bail!("usage: replan_bench grid NODES M [STRATEGY] | osm FILE M [STRATEGY]"),
    };
    let strategy_name = args.get(3).map_or("auto", String::as_str);
    let t = Instant::now();
    let g: Arc<Graph> = Arc::new(match kind {
        "grid" => generate::grid(what.parse()?, 1),
        "osm" => copath::framework::formats::read_graph(what.as_ref())?,
        _ => bail!("kind must be grid or osm"),
    });
    println!(
        "graph: {} nodes, {} arcs, built/read in {:.2} s",
        g.node_count(),
        g.arc_count(),
        t.elapsed().as_secs_f64()
    );
    let n = g.node_count() as NodeId;
    let (start, dest) = (0, n - 1);
    let tasks = generate::random_mandatory(&g, start, dest, m + 1, 7);
    let (extra, tasks) = tasks.split_last().context("tasks")?;
    let inst = Instance::builder(Arc::clone(&g), u64::from(start), u64::from(dest))
        .name(format!("{kind}-{m}"))
        .mandatory(tasks.iter().map(|&u| u64::from(u)))
        .build()?;
    let registry = Registry::global()?;
    let strategy = registry.build_strategy(strategy_name, &PluginOptions::new())?;
    let limits = Limits {
        time: Some(std::time::Duration::from_secs(120)),
        nodes: None,
        cancel: None,
    };
    let mut mission = Mission::new(inst)?;
    let t = Instant::now();
    let first = mission
        .replan(strategy.as_ref(), None, limits.clone())?
        .clone();
    println!(
        "first plan: {:.0} ms ({:?}, cost {:?}, {} trees)",
        t.elapsed().as_secs_f64() * 1e3,
        first.report.status,
        first.report.cost,
        first.stats.trees_searched
    );
    let path = first.report.path.clone().context("no path")?;
    // A block on the plan's path, halfway.
    let mid = path.len() / 2;
    let block = Event::Block {
        edges: vec![(path[mid], path[mid + 1])],
        nodes: vec![],
    };
    // A costlier edge away from the path: the first arc of the last node that the path
    // does not touch.
    let on_path: std::collections::HashSet<NodeId> = path.iter().copied().collect();
    let off = (0..n)
        .rev()
        .find(|u| !on_path.contains(u) && g.neighbors(*u).iter().all(|v| !on_path.contains(v)))
        .context("a node off the path")?;
    let off_to = g.neighbors(off)[0];
    let off_cost = g.arc_cost(off, off_to).context("arc")? * 3.0;
    let cost = Event::Cost(vec![(off, off_to, off_cost)]);
    let add = Event::Add {
        nodes: vec![*extra],
        fields: serde_json::Map::new(),
    };
    println!("event      fresh_ms  replan_ms  ratio  trees kept/repaired/searched");
    // One after the other on the same mission, as a service sees them.
    for (name, event) in [("block", block), ("cost", cost), ("add", add)] {
        let m = &mut mission;
        m.apply(&[event])?;
        let t = Instant::now();
        let plan = m.replan(strategy.as_ref(), None, limits.clone())?.clone();
        let replan_ms = t.elapsed().as_secs_f64() * 1e3;
        let fresh_inst = m.instance()?;
        let t = Instant::now();
        let fresh = copath::solve(&fresh_inst, strategy.as_ref(), None, limits.clone())?;
        let fresh_ms = t.elapsed().as_secs_f64() * 1e3;
        let same = match (plan.report.cost, fresh.cost) {
            (Some(a), Some(b)) => costs_agree(a, b),
            (a, b) => a == b,
        };
        if !same || plan.report.status != fresh.status {
            bail!(
                "{name}: re-plan {:?} {:?}, fresh {:?} {:?}",
                plan.report.status,
                plan.report.cost,
                fresh.status,
                fresh.cost
            );
        }
        println!(
            "{name:<10} {fresh_ms:>8.0}  {replan_ms:>9.0}  {:>5.3}  {}/{}/{}  (fresh: closure {:.0} ms, search {:.0} ms; re-plan: closure {:.0} ms, search {:.0} ms)",
            replan_ms / fresh_ms,
            plan.stats.trees_kept,
            plan.stats.trees_repaired,
            plan.stats.trees_searched,
            fresh.stats.closure_ms,
            fresh.stats.search_ms,
            plan.report.stats.closure_ms,
            plan.report.stats.search_ms,
        );
    }
    Ok(())
}

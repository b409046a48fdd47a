//! Trains the paper's GCN for a graph from a program, saves it, and uses it as the
//! upper bound of branch and bound (feature `gcn`).
//!
//! ```sh
//! eval "$(scripts/setup-libtorch.sh --env)"
//! cargo run --release --features gcn --example train_gcn -- [GRAPH] [SECONDS] [OUT]
//! cargo run --release --features gcn --example train_gcn -- scenarios/g1.json 60 /tmp/g1.safetensors
//! ```

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use anyhow::Context;
use copath::models::train::{DataSource, TrainConfig, train};
use copath::models::{DataConfig, GcnBounder, ModelFile};
use copath::prelude::*;
use copath_generate::{Rng, far_pairs, random_mandatory};

fn main() -> anyhow::Result<()> {
    copath::link_plugins();
    let args: Vec<String> = std::env::args().skip(1).collect();
    let graph_path = PathBuf::from(args.first().map_or("scenarios/g1.json", String::as_str));
    let seconds: u64 = args
        .get(1)
        .map_or(Ok(60), |s| s.parse())
        .context("SECONDS is a number")?;
    let out = PathBuf::from(
        args.get(2)
            .map_or("/tmp/copath-example.safetensors", String::as_str),
    );
    let graph = Arc::new(copath::framework::formats::read_graph(&graph_path)?);

    // Algorithm 1 data and training, within the time budget; the best checkpoint is kept.
    let config = TrainConfig {
        data: DataSource::Paper(DataConfig {
            states: 1_000_000,
            ..DataConfig::default()
        }),
        time_limit: Some(Duration::from_secs(seconds)),
        progress: true,
        ..TrainConfig::default()
    };
    let (model, report) = train(&graph, &config)?;
    println!(
        "{} samples ({:.0} states/s); {:.0} samples/s; validation top-1 {:.1}% (uniform guess {:.1}%)",
        report.data.samples.len(),
        report.data.states_per_sec(),
        report.samples_per_sec,
        100.0 * report.best_accuracy,
        100.0 * report.baseline_accuracy
    );
    model.save(&out)?;
    println!("model written to {}", out.display());

    // The saved model as bnb's initial upper bound, next to local search.
    let gcn = GcnBounder::new(ModelFile::read(&out)?);
    let registry = Registry::global()?;
    let options = PluginOptions::new().with("lower-bound", "pi");
    let bnb = registry.build_strategy("bnb", &options)?;
    let local = registry.build_bounder("local-search", &PluginOptions::new())?;
    let pairs = far_pairs(&graph, 0.2);
    let mut rng = Rng::new(7);
    let k = 8.min(graph.node_count() - 2);
    for i in 0..5 {
        let (s, d) = pairs[rng.below(pairs.len())];
        let m = random_mandatory(&graph, s, d, k, i);
        let inst = copath::mandatory_instance(format!("example-{i}"), Arc::clone(&graph), s, d, m)?;
        let with_gcn = solve(&inst, bnb.as_ref(), Some(&gcn), Limits::NONE)?;
        let with_ls = solve(&inst, bnb.as_ref(), Some(local.as_ref()), Limits::NONE)?;
        println!(
            "{}: optimum {:.1}; gcn bound {:.1} ({} nodes), local-search bound {:.1} ({} nodes)",
            inst.name(),
            with_gcn.cost.context("bnb proves the optimum")?,
            with_gcn.stats.upper_bound.unwrap_or(f64::NAN),
            with_gcn.stats.nodes,
            with_ls.stats.upper_bound.unwrap_or(f64::NAN),
            with_ls.stats.nodes
        );
    }
    Ok(())
}

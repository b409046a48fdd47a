//! `copath train --arch gnn`: balanced data with exact labels on every `--graph`, and
//! the general model over the terminal closure trained on it (feature `gcn`).

use std::path::PathBuf;

use super::train::{TrainArgs, read_training_graph};

/// Runs `copath train --arch gnn`; returns the exit code.
pub fn run(args: &TrainArgs) -> u8 {
    use copath::models::gnn::GnnHyper;
    use copath::models::gnn::data::GnnDataConfig;
    use copath::models::gnn::train::{GnnTrainConfig, train};
    use copath::models::label::MAX_POOL;

    if args.data == Some(super::train::DataArg::Paper) {
        eprintln!(
            "copath: error: the general model trains on balanced data only (Algorithm 1 is \
             defined on one graph's states); drop --data paper"
        );
        return crate::exit::USAGE;
    }
    let max_mandatory = args.max_mandatory.unwrap_or(18);
    let samples = args.samples.unwrap_or(400_000);
    let lr = args.lr.unwrap_or(1e-3);
    let hidden = args.hidden.unwrap_or(64);
    for (name, ok) in [
        ("--data-share", (0.0..=1.0).contains(&args.data_share)),
        (
            "--val-fraction",
            args.val_fraction > 0.0 && args.val_fraction <= 0.5,
        ),
        ("--lr", lr.is_finite() && lr > 0.0),
        ("--batch", args.batch > 0),
        ("--hidden", hidden > 0 && hidden <= 4096),
        ("--layers", args.layers > 0 && args.layers <= 64),
        ("--epochs", args.epochs > 0),
        ("--samples", samples > 0),
        ("--max-mandatory", (1..=MAX_POOL).contains(&max_mandatory)),
        ("--threads", args.threads > 0 && args.threads <= 1024),
        ("--one-way", (0.0..1.0).contains(&args.one_way)),
    ] {
        if !ok {
            eprintln!("copath: error: {name} is out of range (see `copath train --help`)");
            return crate::exit::USAGE;
        }
    }
    let inputs: Vec<PathBuf> = args
        .graph
        .iter()
        .flat_map(|g| super::inputs_of(g))
        .collect();
    if let Err(e) = super::check_output(&args.out, &inputs) {
        eprintln!("copath: error: {e}");
        return crate::exit::BAD_INPUT;
    }
    let stop = super::train::stop_on_interrupt(&args.out);
    let mut graphs = Vec::with_capacity(args.graph.len());
    for path in &args.graph {
        match read_training_graph(path) {
            Ok(g) => graphs.push(g),
            Err(e) => {
                eprintln!("copath: error: {e}");
                return crate::exit::BAD_INPUT;
            }
        }
    }
    let mut names: Vec<String> = args
        .graph
        .iter()
        .map(|p| {
            p.file_name().map_or_else(
                || p.display().to_string(),
                |f| f.to_string_lossy().into_owned(),
            )
        })
        .collect();
    if args.one_way > 0.0 {
        let copies: Vec<(copath::Graph, String)> = graphs
            .iter()
            .zip(&names)
            .enumerate()
            .filter(|(_, (g, _))| !g.is_directed())
            .map(|(i, (g, name))| {
                (
                    copath_generate::one_way(g, args.one_way, args.seed.wrapping_add(i as u64)),
                    format!("{name} (one-way {:.0} %)", 100.0 * args.one_way),
                )
            })
            .collect();
        for (g, name) in copies {
            graphs.push(g);
            names.push(name);
        }
    }
    let config = GnnTrainConfig {
        hyper: GnnHyper {
            hidden,
            layers: args.layers,
            lr,
            batch: args.batch,
        },
        data: GnnDataConfig {
            samples: usize::try_from(samples).unwrap_or(usize::MAX),
            max_mandatory,
            seed: args.seed,
            ..GnnDataConfig::default()
        },
        epochs: args.epochs,
        time_limit: Some(args.time_limit),
        data_share: args.data_share,
        val_fraction: args.val_fraction,
        seed: args.seed,
        progress: !args.quiet,
        threads: args.threads,
        stop: Some(stop),
        ..GnnTrainConfig::default()
    };
    let refs: Vec<&copath::Graph> = graphs.iter().collect();
    let (model, report) = match train(&refs, &names, &config) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("copath: error: {e}");
            return crate::error_code(&e);
        }
    };
    if let Err(code) = super::train::write_model(&args.out, model.to_bytes(), &inputs) {
        return code;
    }
    let summary = serde_json::json!({
        "model": args.out.display().to_string(),
        "arch": "gnn",
        "data": "balanced",
        "graphs": model.meta().training.graphs,
        "max_mandatory": max_mandatory,
        "samples": report.data.samples.len(),
        "episodes": report.data.episodes.len(),
        "data_seconds": report.data.elapsed.as_secs_f64(),
        "data_timed_out": report.data.timed_out,
        "samples_by_size": report.data.size_histogram(),
        "train_samples": report.split.0,
        "val_samples": report.split.1,
        "epochs": report.epochs,
        "checkpoints": report.checkpoints.len(),
        "val_accuracy": report.best_accuracy,
        "baseline_accuracy": report.baseline_accuracy,
        "train_samples_per_sec": report.samples_per_sec,
        "train_seconds": report.train_seconds,
        "timed_out": report.timed_out,
        "interrupted": report.interrupted,
        "seconds": report.elapsed.as_secs_f64(),
        "hyper": model.meta().hyper,
    });
    if report.interrupted {
        eprintln!(
            "copath: interrupted: wrote the best checkpoint (validation top-1 {:.2}%) to {}",
            100.0 * report.best_accuracy,
            args.out.display()
        );
    }
    super::train::finish(&summary, report.interrupted)
}

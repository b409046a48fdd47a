//! `copath train`: generates self-supervised data on a graph (the paper's Algorithm 1,
//! or balanced samples with exact labels) and trains the GCN for it (feature `gcn`).

use std::path::{Path, PathBuf};
use std::time::Duration;

use copath::{Error, Graph};

/// The network `copath train --arch` trains.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum ArchArg {
    /// The paper's GCN, tied to the one graph it is trained for (at most 64 nodes).
    Gcn,
    /// The general model over the terminal closure, for any graph (`--bounder gnn`),
    /// trained on every `--graph` given.
    Gnn,
}

/// The training data generator of `copath train --data`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum DataArg {
    /// The paper's Algorithm 1: states settled cheapest first (mostly small |M|).
    Paper,
    /// Every |M| in 1..=K equally often, each labelled with every optimal first node
    /// by an exact Held–Karp table.
    Balanced,
}

/// The largest `--max-mandatory`: the exact labels' table has 2^K · K entries.
#[cfg_attr(not(feature = "gcn"), allow(dead_code))]
const MAX_MANDATORY: usize = copath::models::label::MAX_POOL;

/// Arguments of `copath train`.
#[derive(clap::Args, Debug)]
pub struct TrainArgs {
    /// The graph to train for: a graph file (JSON, TSPLIB `.tsp`, DIMACS `.gr`) or an
    /// instance JSON (its graph is used). `--arch gnn` takes it several times and
    /// draws its data from all of them.
    #[arg(long, required = true)]
    pub graph: Vec<PathBuf>,
    /// The network: `gcn` (the paper's, one graph) or `gnn` (the general model).
    #[arg(long, value_enum, default_value_t = ArchArg::Gcn)]
    pub arch: ArchArg,
    /// `--arch gnn`: also train on a directed copy of every undirected graph with this
    /// share of its streets made one-way (asymmetric closures, as on real maps); 0
    /// turns it off.
    #[arg(long, default_value_t = 0.15)]
    pub one_way: f64,
    /// Where to write the model (safetensors; written only when training succeeds).
    #[arg(long)]
    pub out: PathBuf,
    /// Training data: `paper` (Algorithm 1, budget `--states`) or `balanced` (every
    /// |M| up to `--max-mandatory` equally often, budget `--samples`) [default: paper
    /// for gcn; `--arch gnn` always trains on balanced data].
    #[arg(long, value_enum)]
    pub data: Option<DataArg>,
    /// Budget of settled planning states for the data generation (`--data paper`),
    /// shared equally by the destinations.
    #[arg(long, default_value_t = 1_000_000)]
    pub states: u64,
    /// The largest |M| of `--data balanced` (at most 20; taken as n − 2 on graphs of
    /// fewer than K + 2 nodes) [default: 20; `--arch gnn`: 18].
    #[arg(long)]
    pub max_mandatory: Option<usize>,
    /// Samples of `--data balanced` [default: 1000000; `--arch gnn`: 400000].
    #[arg(long)]
    pub samples: Option<u64>,
    /// Maximum training epochs.
    #[arg(long, default_value_t = 200)]
    pub epochs: usize,
    /// Wall-time budget of the whole run (data generation and training), in seconds;
    /// the data generation takes at most `--data-share` of it. The best checkpoint so
    /// far is kept when it runs out, and when SIGINT or SIGTERM stops training (exit
    /// 130, the model written). Default: one hour.
    #[arg(long, value_parser = crate::parse_seconds, default_value = "3600")]
    pub time_limit: Duration,
    /// Share of `--time-limit` the data generation may use.
    #[arg(long, default_value_t = 0.25)]
    pub data_share: f64,
    /// Seed of the weight initialisation and the shuffling.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Samples per batch.
    #[arg(long, default_value_t = 128)]
    pub batch: usize,
    /// Adam's learning rate [default: the paper's 1e-4 for gcn, 1e-3 for gnn].
    #[arg(long)]
    pub lr: Option<f64>,
    /// Width of each graph convolution or hidden layer [default: the paper's 100 for
    /// gcn, 64 for gnn].
    #[arg(long)]
    pub hidden: Option<usize>,
    /// Number of graph convolutions (the paper's 3).
    #[arg(long, default_value_t = 3)]
    pub layers: usize,
    /// Dropout after each convolution (the paper's 0.1).
    #[arg(long, default_value_t = 0.1)]
    pub dropout: f64,
    /// Softmax over the remaining mandatory nodes in the loss, instead of over every
    /// node as in the paper.
    #[arg(long)]
    pub masked_loss: bool,
    /// Fraction of the samples held out for validation.
    #[arg(long, default_value_t = 0.1)]
    pub val_fraction: f64,
    /// libtorch threads for training (1 is robust on shared cores: libtorch's OpenMP
    /// workers spin-wait and slow down badly when another process uses a core).
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// No progress bars or per-epoch lines on stderr.
    #[arg(long)]
    pub quiet: bool,
}

/// Reads the graph of a graph file or of an instance file.
#[cfg_attr(not(feature = "gcn"), allow(dead_code))]
pub fn read_training_graph(path: &Path) -> Result<Graph, Error> {
    let is_instance = path.extension().is_some_and(|e| e == "json")
        && copath::framework::error::read_text(path)
            .ok()
            .is_some_and(|text| {
                serde_json::from_str::<serde_json::Value>(&text)
                    .is_ok_and(|v| v.get("graph").is_some() || v.get("graph_file").is_some())
            });
    if is_instance {
        let inst = copath::Instance::load(path)?;
        Ok((**inst.graph()).clone())
    } else {
        copath::framework::formats::read_graph(path)
    }
}

/// A stop signal raised by the first SIGINT or SIGTERM during training (the run then
/// stops at the next batch and writes its best checkpoint to `out`); before training
/// (the data generation) there is nothing to keep, and the run exits at once.
#[cfg(feature = "gcn")]
pub fn stop_on_interrupt(out: &Path) -> copath::models::train::StopSignal {
    let stop = copath::models::train::StopSignal::new();
    let handler = stop.clone();
    let out = out.display().to_string();
    super::cleanup::on_first_interrupt(move || {
        if handler.is_training() {
            handler.request();
            eprintln!(
                "copath: interrupted; training stops after this batch and writes its best \
                 checkpoint to {out} (interrupt again to quit without it)"
            );
            true
        } else {
            eprintln!("copath: interrupted before training began; no model written");
            false
        }
    });
    stop
}

/// Writes a trained model's bytes to `out` atomically (never over one of `inputs`);
/// the exit code on failure, with the message on stderr.
#[cfg(feature = "gcn")]
pub fn write_model(
    out: &Path,
    bytes: copath::Result<Vec<u8>>,
    inputs: &[PathBuf],
) -> Result<(), u8> {
    let bytes = bytes.map_err(|e| {
        eprintln!("copath: error: {e}");
        crate::exit::INTERNAL
    })?;
    super::write_file(out, &bytes, inputs).map_err(|e| {
        eprintln!("copath: error: {e}");
        crate::exit::BAD_INPUT
    })
}

/// Runs `copath train`; returns the exit code.
/// Prints a training's summary line on stdout and gives the exit code: an
/// interrupted run (its best checkpoint written) exits as a shell reports a run
/// stopped by SIGINT.
#[cfg(feature = "gcn")]
pub fn finish(summary: &serde_json::Value, interrupted: bool) -> u8 {
    if !crate::emit(&summary.to_string()) {
        crate::exit::INTERNAL
    } else if interrupted {
        u8::try_from(super::cleanup::INTERRUPTED).unwrap_or(crate::exit::INTERNAL)
    } else {
        crate::exit::SOLVED
    }
}

#[cfg(feature = "gcn")]
pub fn run(args: &TrainArgs) -> u8 {
    use copath::models::train::{DataSource, TrainConfig, train};
    use copath::models::{BalancedConfig, DataConfig, Hyper};

    if args.arch == ArchArg::Gnn {
        return super::train_gnn::run(args);
    }
    let [graph_path] = args.graph.as_slice() else {
        eprintln!(
            "copath: error: the gcn is trained for one graph; give --graph once (or train \
             the general model on several with --arch gnn)"
        );
        return crate::exit::USAGE;
    };
    for (name, ok) in [
        ("--data-share", (0.0..=1.0).contains(&args.data_share)),
        (
            "--val-fraction",
            args.val_fraction > 0.0 && args.val_fraction <= 0.5,
        ),
        ("--dropout", (0.0..1.0).contains(&args.dropout)),
        ("--lr", args.lr.is_none_or(|lr| lr.is_finite() && lr > 0.0)),
        ("--batch", args.batch > 0),
        ("--hidden", args.hidden.is_none_or(|h| h > 0)),
        ("--layers", args.layers > 0),
        ("--epochs", args.epochs > 0),
        ("--states", args.states > 0),
        ("--samples", args.samples.is_none_or(|s| s > 0)),
        ("--threads", args.threads > 0 && args.threads <= 1024),
    ] {
        if !ok {
            eprintln!("copath: error: {name} is out of range (see `copath train --help`)");
            return crate::exit::USAGE;
        }
    }
    if let Some(k) = args
        .max_mandatory
        .filter(|k| !(1..=MAX_MANDATORY).contains(k))
    {
        eprintln!(
            "copath: error: --max-mandatory {k} is out of range: 1..={MAX_MANDATORY} (the exact \
             labels' table has 2^K·K entries per episode)"
        );
        return crate::exit::USAGE;
    }
    let data_kind = args.data.unwrap_or(DataArg::Paper);
    if data_kind == DataArg::Paper {
        for (name, given) in [
            ("--max-mandatory", args.max_mandatory.is_some()),
            ("--samples", args.samples.is_some()),
        ] {
            if given {
                eprintln!(
                    "copath: error: {name} applies to `--data balanced`; Algorithm 1's budget is --states"
                );
                return crate::exit::USAGE;
            }
        }
    }
    // Checked before hours of training: the model must not replace its own input.
    let inputs = super::inputs_of(graph_path);
    if let Err(e) = super::check_output(&args.out, &inputs) {
        eprintln!("copath: error: {e}");
        return crate::exit::BAD_INPUT;
    }
    // SIGINT or SIGTERM during training stops it at the next batch with the best
    // checkpoint, which is written as at the end; before training (the data
    // generation) there is nothing to keep, and the run exits at once.
    let stop = stop_on_interrupt(&args.out);
    let graph = match read_training_graph(graph_path) {
        Ok(g) => g,
        Err(e) => {
            eprintln!("copath: error: {e}");
            return crate::exit::BAD_INPUT;
        }
    };
    let data = match data_kind {
        DataArg::Paper => DataSource::Paper(DataConfig {
            states: args.states,
            time_limit: None,
            progress: !args.quiet,
        }),
        DataArg::Balanced => {
            let n = graph.node_count();
            if n < 3 {
                eprintln!(
                    "copath: error: {}: balanced data needs a graph of at least 3 nodes, got {n}",
                    graph_path.display()
                );
                return crate::exit::BAD_INPUT;
            }
            let asked = args.max_mandatory.unwrap_or(MAX_MANDATORY);
            let k = asked.min(n - 2);
            if k < asked {
                eprintln!(
                    "copath: note: --max-mandatory {asked} exceeds n - 2 = {} on this {n}-node graph; using {k}",
                    n - 2
                );
            }
            DataSource::Balanced(BalancedConfig {
                samples: args.samples.unwrap_or(BalancedConfig::default().samples),
                max_mandatory: k,
                seed: args.seed,
                time_limit: None,
                progress: !args.quiet,
                ..BalancedConfig::default()
            })
        }
    };
    let config = TrainConfig {
        hyper: Hyper {
            hidden: args.hidden.unwrap_or(100),
            layers: args.layers,
            dropout: args.dropout,
            lr: args.lr.unwrap_or(1e-4),
            batch: args.batch,
            masked_loss: args.masked_loss,
            ..Hyper::default()
        },
        data,
        epochs: args.epochs,
        time_limit: Some(args.time_limit),
        data_share: args.data_share,
        val_fraction: args.val_fraction,
        seed: args.seed,
        progress: !args.quiet,
        threads: args.threads,
        stop: Some(stop),
        ..TrainConfig::default()
    };
    let (model, report) = match train(&graph, &config) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("copath: error: {}: {e}", graph_path.display());
            return crate::error_code(&e);
        }
    };
    if let Err(code) = write_model(&args.out, model.to_bytes(), &inputs) {
        return code;
    }
    let summary = serde_json::json!({
        "model": args.out.display().to_string(),
        "graph": graph_path.display().to_string(),
        "nodes": graph.node_count(),
        "samples": report.data.samples.len(),
        "settled_states": report.data.settled,
        "data_seconds": report.data.elapsed.as_secs_f64(),
        "states_per_sec": report.data.states_per_sec(),
        "data_timed_out": report.data.timed_out,
        "samples_by_size": report.data.size_histogram(),
        "data": report.data.kind.name(),
        "max_mandatory": model.meta().training.max_mandatory,
        "train_samples": report.split.0,
        "val_samples": report.split.1,
        "epochs": report.epochs.last().map_or(0, |e| e.epoch),
        "checkpoints": report.epochs.len(),
        "best_epoch": report.best_epoch,
        "val_accuracy": report.best_accuracy,
        "baseline_accuracy": report.baseline_accuracy,
        "train_samples_per_sec": report.samples_per_sec,
        "timed_out": report.timed_out,
        "interrupted": report.interrupted,
        "seconds": report.elapsed.as_secs_f64(),
    });
    if report.interrupted {
        eprintln!(
            "copath: interrupted: wrote the best checkpoint (epoch {}, validation top-1 {:.2}%) to {}",
            report.best_epoch,
            100.0 * report.best_accuracy,
            args.out.display()
        );
    }
    finish(&summary, report.interrupted)
}

/// Runs `copath train`; without the `gcn` feature there is no libtorch to train with.
#[cfg(not(feature = "gcn"))]
pub fn run(args: &TrainArgs) -> u8 {
    let _ = args;
    eprintln!(
        "copath: error: this copath was built without the `gcn` feature, so it cannot train; \
         run `eval \"$(scripts/setup-libtorch.sh --env)\"` and build with \
         `cargo build --release --features gcn` (models it writes work in every build)"
    );
    crate::exit::BAD_INPUT
}

//! Training the general model with libtorch (through `tch`), and a libtorch forward
//! pass the pure-Rust one is checked against.
//!
//! [`train`] draws balanced data on the given graphs ([`super::data`]), holds out a
//! validation share, and trains with Adam on −log Σ_{q tied} softmax(q) over the
//! candidates, in batches of one |M| each (the network's tensors are
//! `[batch, n, …]`), until the epochs or the time budget run out. The validation
//! top-1 accuracy (a tied label counts as right) is measured every `eval_every`
//! samples; the best weights are kept.

use std::time::{Duration, Instant};

use copath_framework::rng::Rng;
use copath_framework::{Error, Graph, Result};
use tch::nn::{self, Module, OptimizerConfig};
use tch::{Device, Kind, Tensor};

use super::data::{self, GnnDataConfig, GnnDataset, GnnSample};
use super::{
    EDGE_FEATURES, GnnHyper, GnnMeta, GnnModel, GnnTrainingInfo, NODE_FEATURES, TrainingGraph,
};
use crate::train::{LIBTORCH_VERSION, StopSignal};

/// What to train on and for how long.
#[derive(Debug, Clone)]
pub struct GnnTrainConfig {
    /// Model and optimiser hyperparameters.
    pub hyper: GnnHyper,
    /// The data.
    pub data: GnnDataConfig,
    /// Maximum epochs.
    pub epochs: usize,
    /// Wall-time budget of the whole run (data and training), if any.
    pub time_limit: Option<Duration>,
    /// Share of `time_limit` the data generation may use when it has no limit of its
    /// own.
    pub data_share: f64,
    /// Fraction of the samples held out for validation.
    pub val_fraction: f64,
    /// At most this many validation samples.
    pub max_val: usize,
    /// Validate every this many training samples (and at the end).
    pub eval_every: usize,
    /// Seed of the initialisation and the shuffling.
    pub seed: u64,
    /// Progress on stderr.
    pub progress: bool,
    /// libtorch's intra-op threads (1: see [`crate::train::TrainConfig::threads`]).
    pub threads: usize,
    /// Stops training at the next batch when raised.
    pub stop: Option<StopSignal>,
}

impl Default for GnnTrainConfig {
    fn default() -> Self {
        GnnTrainConfig {
            hyper: GnnHyper::default(),
            data: GnnDataConfig::default(),
            epochs: 100,
            time_limit: None,
            data_share: 0.25,
            val_fraction: 0.05,
            max_val: 10_000,
            eval_every: 100_000,
            seed: 1,
            progress: false,
            threads: 1,
            stop: None,
        }
    }
}

/// How a training run went.
#[derive(Debug, Clone)]
pub struct GnnTrainReport {
    /// The data.
    pub data: GnnDataset,
    /// (training samples seen, validation accuracy) per checkpoint.
    pub checkpoints: Vec<(usize, f64)>,
    /// Accuracy of the kept weights, and of a uniform guess.
    pub best_accuracy: f64,
    /// A uniform guess's accuracy.
    pub baseline_accuracy: f64,
    /// Training and validation samples.
    pub split: (usize, usize),
    /// Epochs run (the last may be partial).
    pub epochs: usize,
    /// Training samples per second.
    pub samples_per_sec: f64,
    /// Whether the time budget ended training.
    pub timed_out: bool,
    /// Whether a stop signal ended training.
    pub interrupted: bool,
    /// Seconds of training.
    pub train_seconds: f64,
    /// Total wall time.
    pub elapsed: Duration,
}

/// The network in libtorch, with the variable names of [`GnnModel::tensor_specs`].
#[derive(Debug)]
pub struct GnnNet {
    input: nn::Linear,
    layers: Vec<[nn::Linear; 4]>,
    out: nn::Linear,
}

fn linear(p: nn::Path<'_>, i: usize, o: usize, bias: bool) -> nn::Linear {
    nn::linear(
        p,
        i as i64,
        o as i64,
        nn::LinearConfig {
            bias,
            ..Default::default()
        },
    )
}

impl GnnNet {
    /// The variables under `vs`.
    pub fn new(vs: &nn::Path<'_>, hyper: &GnnHyper) -> GnnNet {
        let h = hyper.hidden;
        let layers = (0..hyper.layers)
            .map(|l| {
                let p = vs / "layers" / l;
                [
                    linear(&p / "msg", h, h, false),
                    linear(&p / "edge", EDGE_FEATURES.len(), h, true),
                    linear(&p / "self", h, h, false),
                    linear(&p / "agg", 2 * h, h, true),
                ]
            })
            .collect();
        GnnNet {
            input: linear(vs / "input", NODE_FEATURES.len(), h, true),
            layers,
            out: linear(vs / "out", h, 1, true),
        }
    }

    /// Scores `[B, n]` for node features `[B, n, F]` and pair features `[B, n, n, E]`.
    pub fn forward(&self, x: &Tensor, e: &Tensor) -> Tensor {
        let mut h = x.apply(&self.input).relu();
        for [msg, edge, slf, agg] in &self.layers {
            let a = h.apply(msg).unsqueeze(1);
            let m = (a + e.apply(edge)).relu();
            let pooled = Tensor::cat(&[m.mean_dim(2, false, Kind::Float), m.amax(2, false)], -1);
            h = (slf.forward(&h) + agg.forward(&pooled)).relu() + h;
        }
        h.apply(&self.out).squeeze_dim(-1)
    }
}

fn tch_error(e: tch::TchError) -> Error {
    Error::Backend {
        strategy: "gnn".into(),
        backend: "libtorch".into(),
        message: e.to_string(),
    }
}

/// The variables of `vs` in [`GnnModel::tensor_specs`] order.
fn export(vs: &nn::VarStore, hyper: &GnnHyper) -> Result<Vec<Vec<f32>>> {
    let vars = vs.variables();
    GnnModel::tensor_specs(hyper)
        .iter()
        .map(|(name, _)| {
            let t = vars.get(name).ok_or_else(|| Error::Backend {
                strategy: "gnn".into(),
                backend: "libtorch".into(),
                message: format!("variable `{name}` missing from the network"),
            })?;
            Vec::<f32>::try_from(&t.detach().contiguous().view([-1])).map_err(tch_error)
        })
        .collect()
}

/// A batch of samples of one size: features `[B, n, F]`, `[B, n, n, E]`, the additive
/// candidate mask and the additive label mask `[B, n]` (0 where allowed, −1e9
/// elsewhere).
fn batch(data: &GnnDataset, samples: &[GnnSample]) -> (Tensor, Tensor, Tensor, Tensor) {
    let n = samples[0].size() + 2;
    let (f, e) = (NODE_FEATURES.len(), EDGE_FEATURES.len());
    let b = samples.len();
    let mut x = Vec::with_capacity(b * n * f);
    let mut ef = Vec::with_capacity(b * n * n * e);
    let mut cand = vec![-1e9f32; b * n];
    let mut lab = vec![-1e9f32; b * n];
    for (i, s) in samples.iter().enumerate() {
        let (input, labels) = s.input(&data.episodes[s.episode as usize]);
        x.extend_from_slice(&input.x);
        ef.extend_from_slice(&input.e);
        for v in 1..n - 1 {
            cand[i * n + v] = 0.0;
        }
        for l in labels {
            lab[i * n + l] = 0.0;
        }
    }
    let (b, n) = (b as i64, n as i64);
    (
        Tensor::from_slice(&x).view([b, n, f as i64]),
        Tensor::from_slice(&ef).view([b, n, n, e as i64]),
        Tensor::from_slice(&cand).view([b, n]),
        Tensor::from_slice(&lab).view([b, n]),
    )
}

/// Batches of one size each, `size` samples at most, in a shuffled order.
fn batches(samples: &[GnnSample], size: usize, rng: &mut Rng) -> Vec<Vec<GnnSample>> {
    let top = samples.iter().map(GnnSample::size).max().unwrap_or(0);
    let mut by: Vec<Vec<GnnSample>> = vec![Vec::new(); top + 1];
    for s in samples {
        by[s.size()].push(*s);
    }
    let mut out = Vec::new();
    for mut group in by {
        rng.shuffle(&mut group);
        out.extend(group.chunks(size.max(1)).map(<[GnnSample]>::to_vec));
    }
    rng.shuffle(&mut out);
    out
}

/// Top-1 accuracy of `net` on `val` (a tied label counts as right).
fn accuracy(net: &GnnNet, data: &GnnDataset, val: &[Vec<GnnSample>]) -> f64 {
    let (mut right, mut all) = (0i64, 0usize);
    for b in val {
        let (x, e, cand, lab) = batch(data, b);
        right += tch::no_grad(|| {
            let pick = (net.forward(&x, &e) + cand).argmax(-1, false).unsqueeze(-1);
            lab.gather(1, &pick, false)
                .ge(-1.0)
                .to_kind(Kind::Int64)
                .sum(Kind::Int64)
                .int64_value(&[])
        });
        all += b.len();
    }
    if all == 0 {
        0.0
    } else {
        right as f64 / all as f64
    }
}

/// Draws data on `graphs` (named `names`) and trains a general model.
///
/// # Errors
/// When the data generation fails or yields too few samples, or libtorch fails.
pub fn train(
    graphs: &[&Graph],
    names: &[String],
    config: &GnnTrainConfig,
) -> Result<(GnnModel, GnnTrainReport)> {
    let began = Instant::now();
    let hyper = &config.hyper;
    if hyper.batch == 0 || hyper.hidden == 0 || hyper.layers == 0 {
        return Err(Error::BadOption {
            plugin: "train".into(),
            option: "batch/hidden/layers".into(),
            message: "must be positive".into(),
        });
    }
    let deadline = config.time_limit.map(|t| began + t);
    let mut data_cfg = config.data.clone();
    if data_cfg.time_limit.is_none() {
        data_cfg.time_limit = config
            .time_limit
            .map(|t| t.mul_f64(config.data_share.clamp(0.0, 1.0)));
    }
    data_cfg.progress = config.progress;
    let dataset = data::generate(graphs, &data_cfg)?;
    if config.progress {
        eprintln!(
            "data: {} samples from {} episodes in {:.1} s{}",
            dataset.samples.len(),
            dataset.episodes.len(),
            dataset.elapsed.as_secs_f64(),
            if dataset.timed_out {
                ", stopped by the time limit"
            } else {
                ""
            }
        );
    }
    if dataset.samples.len() < 2 {
        return Err(Error::Invalid {
            context: String::new(),
            field: "graph".into(),
            message: "the data generation produced fewer than 2 samples (raise --samples or the time limit)".into(),
        });
    }
    // Validation: whole episodes held out, so it measures unseen closures.
    let mut rng = Rng::new(config.seed);
    let n_ep = dataset.episodes.len();
    let n_val_ep = ((n_ep as f64 * config.val_fraction.clamp(0.0, 0.5)).round() as usize)
        .clamp(1, n_ep.saturating_sub(1).max(1));
    let mut val_samples: Vec<GnnSample> = Vec::new();
    let mut train_samples: Vec<GnnSample> = Vec::new();
    for s in &dataset.samples {
        if (s.episode as usize) < n_val_ep && val_samples.len() < config.max_val {
            val_samples.push(*s);
        } else if (s.episode as usize) >= n_val_ep || n_ep == 1 {
            train_samples.push(*s);
        }
    }
    if train_samples.is_empty() || val_samples.is_empty() {
        return Err(Error::Invalid {
            context: String::new(),
            field: "graph".into(),
            message: "too few episodes to hold some out for validation (raise --samples)".into(),
        });
    }
    let baseline = val_samples
        .iter()
        .map(|s| f64::from(s.ties.count_ones()) / s.size() as f64)
        .sum::<f64>()
        / val_samples.len() as f64;
    let val = batches(&val_samples, 512, &mut rng);

    tch::set_num_threads(config.threads.max(1) as i32);
    tch::manual_seed(config.seed as i64);
    let vs = nn::VarStore::new(Device::Cpu);
    let net = GnnNet::new(&vs.root(), hyper);
    let mut opt = nn::Adam::default()
        .build(&vs, hyper.lr)
        .map_err(tch_error)?;

    let bar = crate::progress::Bar::new(
        config.progress,
        (train_samples.len() * config.epochs) as u64,
        "train [{elapsed_precise}] {bar:40} {human_pos}/{human_len} samples ({per_sec}) {msg}",
    );
    let mut checkpoints = Vec::new();
    let mut best: Option<(f64, Vec<Vec<f32>>)> = None;
    let (mut timed_out, mut interrupted) = (false, false);
    let (mut seen, mut since_eval, mut train_secs) = (0usize, 0usize, 0.0f64);
    let mut epochs = 0;
    let mut loss_sum = (0.0f64, 0usize);
    'epochs: for _ in 0..config.epochs {
        epochs += 1;
        let plan = batches(&train_samples, hyper.batch, &mut rng);
        let count = plan.len();
        for (i, b) in plan.iter().enumerate() {
            timed_out = deadline.is_some_and(|d| Instant::now() >= d);
            interrupted = config.stop.as_ref().is_some_and(StopSignal::is_requested);
            let stopping = timed_out || interrupted;
            if !stopping {
                let t0 = Instant::now();
                let (x, e, cand, lab) = batch(&dataset, b);
                let logp = (net.forward(&x, &e) + cand).log_softmax(-1, Kind::Float);
                let loss = -(logp + lab)
                    .logsumexp([-1].as_slice(), false)
                    .mean(Kind::Float);
                opt.backward_step(&loss);
                loss_sum.0 += loss.double_value(&[]);
                loss_sum.1 += 1;
                train_secs += t0.elapsed().as_secs_f64();
                seen += b.len();
                since_eval += b.len();
                bar.inc(b.len() as u64);
            }
            let last = epochs == config.epochs && i + 1 == count;
            if since_eval > 0 && (since_eval >= config.eval_every || stopping || last) {
                since_eval = 0;
                let acc = accuracy(&net, &dataset, &val);
                checkpoints.push((seen, acc));
                let improved = best.as_ref().is_none_or(|(a, _)| acc > *a);
                if improved {
                    best = Some((acc, export(&vs, hyper)?));
                }
                let loss = loss_sum.0 / loss_sum.1.max(1) as f64;
                loss_sum = (0.0, 0);
                bar.set_message(format!(
                    "loss {loss:.3}, validation top-1 {:.2}%",
                    100.0 * acc
                ));
                if config.progress {
                    bar.suspend(|| {
                        eprintln!(
                            "{seen} samples: loss {loss:.4}, validation top-1 {:.2}% (uniform {:.2}%){}",
                            100.0 * acc,
                            100.0 * baseline,
                            if improved { ", best so far" } else { "" }
                        );
                    });
                }
            }
            if stopping {
                break 'epochs;
            }
        }
    }
    bar.finish_and_clear();
    let (best_accuracy, tensors) = match best {
        Some(b) => b,
        None => (accuracy(&net, &dataset, &val), export(&vs, hyper)?),
    };
    let graphs_info = graphs
        .iter()
        .zip(names)
        .map(|(g, name)| TrainingGraph {
            name: name.clone(),
            nodes: g.node_count(),
            directed: g.is_directed(),
            fingerprint: format!("{:016x}", g.fingerprint()),
        })
        .collect();
    let training = GnnTrainingInfo {
        origin: "train".into(),
        seed: config.seed,
        graphs: graphs_info,
        max_mandatory: config.data.max_mandatory,
        train_samples: train_samples.len(),
        val_samples: val_samples.len(),
        samples_by_size: dataset.size_histogram(),
        epochs,
        val_accuracy: best_accuracy,
        baseline_accuracy: baseline,
        data_seconds: dataset.elapsed.as_secs_f64(),
        train_seconds: train_secs,
        libtorch: LIBTORCH_VERSION.into(),
        copath: env!("CARGO_PKG_VERSION").into(),
    };
    let model = GnnModel::from_parts(GnnMeta::new(hyper.clone(), training), tensors)?;
    let report = GnnTrainReport {
        checkpoints,
        best_accuracy,
        baseline_accuracy: baseline,
        split: (train_samples.len(), val_samples.len()),
        epochs,
        samples_per_sec: if train_secs > 0.0 {
            seen as f64 / train_secs
        } else {
            0.0
        },
        timed_out,
        interrupted,
        train_seconds: train_secs,
        elapsed: began.elapsed(),
        data: dataset,
    };
    Ok((model, report))
}

/// libtorch's scores for one state of `model` (the reference of the pure-Rust pass).
///
/// # Errors
/// When libtorch refuses a copy.
pub fn tch_scores(model: &GnnModel, input: &super::StateInput) -> Result<Vec<f32>> {
    let hyper = &model.meta().hyper;
    let mut vs = nn::VarStore::new(Device::Cpu);
    let net = GnnNet::new(&vs.root(), hyper);
    let vars = vs.variables();
    tch::no_grad(|| -> Result<()> {
        for ((name, shape), values) in GnnModel::tensor_specs(hyper).iter().zip(model.tensors()) {
            let mut t = vars
                .get(name)
                .ok_or_else(|| Error::Backend {
                    strategy: "gnn".into(),
                    backend: "libtorch".into(),
                    message: format!("variable `{name}` missing"),
                })?
                .shallow_clone();
            let shape: Vec<i64> = shape.iter().map(|&d| d as i64).collect();
            t.f_copy_(&Tensor::from_slice(values).view(shape.as_slice()))
                .map_err(tch_error)?;
        }
        Ok(())
    })?;
    vs.freeze();
    let n = input.n as i64;
    let x = Tensor::from_slice(&input.x).view([1, n, NODE_FEATURES.len() as i64]);
    let e = Tensor::from_slice(&input.e).view([1, n, n, EDGE_FEATURES.len() as i64]);
    let out = tch::no_grad(|| net.forward(&x, &e));
    Vec::<f32>::try_from(&out.contiguous().view([-1])).map_err(tch_error)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn libtorch_and_native_scores_agree() {
        let model = GnnModel::random(
            GnnHyper {
                hidden: 24,
                layers: 3,
                ..GnnHyper::default()
            },
            5,
        );
        let mut s = super::super::GnnScratch::default();
        for (n, seed) in [(3usize, 1u64), (9, 2), (17, 3)] {
            let mut rng = Rng::new(seed);
            let c: Vec<f64> = (0..n * n).map(|_| rng.range_f64(0.5, 9.0)).collect();
            let input = super::super::features(n, |i, j| c[i * n + j]);
            let a = model.scores(&input, &mut s);
            let b = tch_scores(&model, &input).unwrap();
            assert_eq!(a.len(), b.len());
            for (x, y) in a.iter().zip(&b) {
                assert!((x - y).abs() <= 1e-4 * (1.0 + y.abs()), "{x} vs {y}");
            }
        }
    }

    #[test]
    fn a_short_training_beats_the_uniform_guess() {
        let g = copath_generate::geometric(60, 4, 3);
        let cfg = GnnTrainConfig {
            hyper: GnnHyper {
                hidden: 16,
                layers: 2,
                ..GnnHyper::default()
            },
            data: GnnDataConfig {
                samples: 6000,
                max_mandatory: 6,
                ..GnnDataConfig::default()
            },
            epochs: 3,
            time_limit: Some(Duration::from_secs(60)),
            ..GnnTrainConfig::default()
        };
        let (model, report) = train(&[&g], &["g".into()], &cfg).unwrap();
        assert!(
            report.best_accuracy > report.baseline_accuracy + 0.1,
            "{report:?}"
        );
        assert_eq!(model.meta().training.graphs.len(), 1);
        assert!(model.meta().graph_agnostic);
    }
}

//! Training the GCN with libtorch (through `tch`), and a libtorch forward pass.
//!
//! [`train`] generates data with [`crate::data::generate`] (the paper's Algorithm 1)
//! or [`crate::data::balanced`] (every `|M|` equally often, every tie labelled; see
//! [`DataSource`]), splits it into shuffled training and validation sets, and trains
//! the paper's network ([`crate::model`]) with Adam on the NLL of the log-softmax, in
//! batches, for a number of epochs or until a wall-time budget is spent. After every
//! epoch the validation top-1 accuracy is measured the way the bounder predicts
//! (argmax over the remaining mandatory nodes); the weights of the best epoch are kept.
//!
//! Both count every tied optimal first node as right: the loss of a sample with tie
//! set `T` is `−log Σ_{q ∈ T} softmax(q)` (the paper's NLL when `|T| = 1`), and a
//! prediction in `T` is a hit. A tie is as good a first move as any other for a bounder
//! that prices its order over the closure (see [`crate::data::balanced`]); a loss that
//! insisted on one of them would teach an arbitrary rule.
//!
//! Deterministic for a seed as long as no time limit cuts the data generation or the
//! training short (libtorch's CPU kernels are run with the thread count it chooses;
//! reductions may differ in the last bits across machines).

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use copath_framework::rng::Rng;
use copath_framework::{Error, Graph, Result};
use tch::nn::{self, OptimizerConfig};
use tch::{Device, Kind, Tensor};

use crate::data::{self, BalancedConfig, DataConfig, DataKind, Dataset, Sample};
use crate::model::{
    BASE_CHANNELS, FORMAT, GcnModel, Hyper, LayerParams, ModelMeta, Params, TrainingInfo,
};

/// Sets libtorch's intra-op thread count (see [`TrainConfig::threads`]).
pub fn set_threads(n: usize) {
    tch::set_num_threads(n.clamp(1, 1024) as i32);
}

/// The libtorch version copath's `tch` binds.
pub const LIBTORCH_VERSION: &str = "2.15.0";

/// A request from outside the training loop (an interrupt handler) to stop at the
/// next batch with the best checkpoint so far, and whether training has begun (before,
/// during the data generation, there is nothing to keep).
///
/// Clones share the state: give one to [`TrainConfig::stop`] and keep one for the
/// handler.
#[derive(Debug, Clone, Default)]
pub struct StopSignal {
    requested: Arc<AtomicBool>,
    training: Arc<AtomicBool>,
}

impl StopSignal {
    /// A signal nobody has raised.
    pub fn new() -> Self {
        StopSignal::default()
    }

    /// Asks the training to stop at the next batch.
    pub fn request(&self) {
        self.requested.store(true, Ordering::SeqCst);
    }

    /// Whether a stop was asked for.
    pub fn is_requested(&self) -> bool {
        self.requested.load(Ordering::SeqCst)
    }

    /// Whether the training loop runs, so that a stop now still returns a model (the
    /// best checkpoint, or the weights so far when none was validated yet).
    pub fn is_training(&self) -> bool {
        self.training.load(Ordering::SeqCst)
    }
}

/// Where the training samples come from.
#[derive(Debug, Clone)]
pub enum DataSource {
    /// The paper's Algorithm 1 ([`data::generate`]).
    Paper(DataConfig),
    /// Balanced sizes with exact, tie-aware labels ([`data::balanced`]).
    Balanced(BalancedConfig),
}

impl Default for DataSource {
    fn default() -> Self {
        DataSource::Paper(DataConfig::default())
    }
}

impl DataSource {
    /// Which generator.
    pub fn kind(&self) -> DataKind {
        match self {
            DataSource::Paper(_) => DataKind::Paper,
            DataSource::Balanced(_) => DataKind::Balanced,
        }
    }

    /// Runs the generator with `time_limit` when it has none of its own, and with
    /// progress bars when `progress`.
    ///
    /// # Errors
    /// As [`data::generate`] and [`data::balanced`].
    pub fn generate(
        &self,
        graph: &Graph,
        time_limit: Option<Duration>,
        progress: bool,
    ) -> Result<Dataset> {
        match self {
            DataSource::Paper(c) => {
                let mut c = c.clone();
                c.time_limit = c.time_limit.or(time_limit);
                c.progress = progress;
                data::generate(graph, &c)
            }
            DataSource::Balanced(c) => {
                let mut c = c.clone();
                c.time_limit = c.time_limit.or(time_limit);
                c.progress = progress;
                data::balanced(graph, &c)
            }
        }
    }
}

/// What to train and for how long.
#[derive(Debug, Clone)]
pub struct TrainConfig {
    /// Model and optimiser hyperparameters.
    pub hyper: Hyper,
    /// The data generator and its budget (its `time_limit` is set from `time_limit`
    /// × `data_share` when absent).
    pub data: DataSource,
    /// Maximum epochs. Default 200.
    pub epochs: usize,
    /// Wall-time budget of the whole run (data and training), if any.
    pub time_limit: Option<Duration>,
    /// Share of `time_limit` the data generation may use when it has no limit of its
    /// own. Default 0.25.
    pub data_share: f64,
    /// Fraction of the samples held out for validation. Default 0.1.
    pub val_fraction: f64,
    /// At most this many validation samples. Default 20 000.
    pub max_val: usize,
    /// Validate (and keep the best weights) every this many training samples, besides
    /// the end of each epoch. Default 250 000.
    pub eval_every: usize,
    /// Seed of the initialisation and the shuffling.
    pub seed: u64,
    /// Progress bars and a line per epoch on stderr.
    pub progress: bool,
    /// libtorch's intra-op threads. Default 1: its OpenMP workers spin-wait, and on a
    /// machine whose cores are busy with anything else (a build, the data generation
    /// of another run) two threads on two cores ran 50× slower than one in copath's
    /// measurements; raise it on an idle many-core machine.
    pub threads: usize,
    /// Stops training at the next batch when raised (the best checkpoint is returned).
    pub stop: Option<StopSignal>,
}

impl Default for TrainConfig {
    fn default() -> Self {
        TrainConfig {
            hyper: Hyper::default(),
            data: DataSource::default(),
            epochs: 200,
            time_limit: None,
            data_share: 0.25,
            val_fraction: 0.1,
            max_val: 20_000,
            eval_every: 250_000,
            seed: 1,
            progress: false,
            threads: 1,
            stop: None,
        }
    }
}

/// The figures of one validation checkpoint (every [`TrainConfig::eval_every`]
/// samples and at the end of each epoch).
#[derive(Debug, Clone, PartialEq)]
pub struct EpochStats {
    /// The epoch (1-based) the checkpoint falls in.
    pub epoch: usize,
    /// Mean training loss since the previous checkpoint.
    pub loss: f64,
    /// Validation top-1 accuracy (masked to the remaining mandatory nodes).
    pub val_accuracy: f64,
    /// Training samples processed since the previous checkpoint.
    pub samples: usize,
    /// Seconds spent training since the previous checkpoint (validation excluded).
    pub seconds: f64,
}

/// How a training run went.
#[derive(Debug, Clone)]
pub struct TrainReport {
    /// The data generation.
    pub data: Dataset,
    /// Per validation checkpoint.
    pub epochs: Vec<EpochStats>,
    /// The epoch of the checkpoint whose weights were kept.
    pub best_epoch: usize,
    /// Its validation accuracy.
    pub best_accuracy: f64,
    /// A uniform guess's accuracy on the validation set.
    pub baseline_accuracy: f64,
    /// Training samples and validation samples.
    pub split: (usize, usize),
    /// Training samples per second (forward + backward), over all epochs.
    pub samples_per_sec: f64,
    /// Whether the time budget ended training before `epochs`.
    pub timed_out: bool,
    /// Whether a [`StopSignal`] ended training before `epochs`.
    pub interrupted: bool,
    /// Total wall time.
    pub elapsed: Duration,
}

/// The network in libtorch.
#[derive(Debug)]
pub struct Net {
    adj: Tensor,
    convs: Vec<(nn::Linear, nn::BatchNorm)>,
    fc: nn::Linear,
    dropout: f64,
    nodes: i64,
    hidden: i64,
    channels: i64,
}

impl Net {
    /// Builds the network's variables under `vs` for a graph with dense normalised
    /// adjacency `adj` (`n × n`).
    pub fn new(vs: &nn::Path<'_>, adj: &[f32], n: usize, channels: usize, hyper: &Hyper) -> Net {
        let (n64, h, c) = (n as i64, hyper.hidden as i64, channels as i64);
        let adj = Tensor::from_slice(adj).view([n64, n64]);
        let mut convs = Vec::with_capacity(hyper.layers);
        let mut width = c;
        let layers = vs / "layers";
        for l in 0..hyper.layers {
            let p = &layers / l;
            let lin = nn::linear(
                &p,
                width,
                h,
                nn::LinearConfig {
                    bias: false,
                    ..Default::default()
                },
            );
            let bn = nn::batch_norm1d(
                &p / "bn",
                h,
                nn::BatchNormConfig {
                    momentum: 1.0 - hyper.bn_decay,
                    eps: hyper.bn_eps,
                    ..Default::default()
                },
            );
            convs.push((lin, bn));
            width = h;
        }
        let fc = nn::linear(vs / "fc", n64 * h, n64, nn::LinearConfig::default());
        Net {
            adj,
            convs,
            fc,
            dropout: hyper.dropout,
            nodes: n64,
            hidden: h,
            channels: c,
        }
    }

    /// Logits `[B, |V|]` for inputs `[B, |V|, C]`.
    pub fn forward(&self, x: &Tensor, train: bool) -> Tensor {
        let b = x.size()[0];
        let mut h = x.shallow_clone();
        for (lin, bn) in &self.convs {
            let z = self.adj.matmul(&h).apply(lin);
            let z = z
                .view([b * self.nodes, self.hidden])
                .apply_t(bn, train)
                .view([b, self.nodes, self.hidden]);
            h = z.relu().dropout(self.dropout, train);
        }
        h.view([b, self.nodes * self.hidden]).apply(&self.fc)
    }

    /// Input channels.
    pub fn channels(&self) -> i64 {
        self.channels
    }
}

fn tch_error(e: tch::TchError) -> Error {
    Error::Backend {
        strategy: "gcn".into(),
        backend: "libtorch".into(),
        message: e.to_string(),
    }
}

fn flat(t: &Tensor) -> Result<Vec<f32>> {
    Vec::<f32>::try_from(&t.detach().to_kind(Kind::Float).contiguous().view([-1]))
        .map_err(tch_error)
}

/// The parameters of `vs` (built by [`Net::new`]) in copath's layout.
///
/// # Errors
/// When a variable is missing (a bug) or cannot be read.
pub fn export_params(
    vs: &nn::VarStore,
    n: usize,
    channels: usize,
    hyper: &Hyper,
) -> Result<Params> {
    let vars = vs.variables();
    let get = |name: &str| -> Result<Vec<f32>> {
        let t = vars.get(name).ok_or_else(|| Error::Backend {
            strategy: "gcn".into(),
            backend: "libtorch".into(),
            message: format!("variable `{name}` missing from the network"),
        })?;
        flat(t)
    };
    let mut layers = Vec::with_capacity(hyper.layers);
    let mut width = channels;
    for l in 0..hyper.layers {
        layers.push(LayerParams {
            weight: get(&format!("layers.{l}.weight"))?,
            input: width,
            output: hyper.hidden,
            bn_weight: get(&format!("layers.{l}.bn.weight"))?,
            bn_bias: get(&format!("layers.{l}.bn.bias"))?,
            bn_mean: get(&format!("layers.{l}.bn.running_mean"))?,
            bn_var: get(&format!("layers.{l}.bn.running_var"))?,
        });
        width = hyper.hidden;
    }
    let _ = n;
    Ok(Params {
        layers,
        fc_weight: get("fc.weight")?,
        fc_bias: get("fc.bias")?,
    })
}

/// A libtorch copy of `model`, in eval mode: the reference the pure-Rust forward pass
/// is checked against, and a second inference path for measurements.
#[derive(Debug)]
pub struct TchGcn {
    _vs: nn::VarStore,
    net: Net,
    nodes: usize,
}

impl TchGcn {
    /// Copies `model`'s weights into a libtorch network.
    ///
    /// # Errors
    /// When libtorch refuses a copy.
    pub fn new(model: &GcnModel) -> Result<TchGcn> {
        let meta = model.meta();
        let mut vs = nn::VarStore::new(Device::Cpu);
        let net = Net::new(
            &vs.root(),
            model.adjacency(),
            meta.nodes,
            meta.channels.len(),
            &meta.hyper,
        );
        let p = model.params();
        let mut pairs: Vec<(String, &Vec<f32>)> = Vec::new();
        for (l, lp) in p.layers.iter().enumerate() {
            pairs.push((format!("layers.{l}.weight"), &lp.weight));
            pairs.push((format!("layers.{l}.bn.weight"), &lp.bn_weight));
            pairs.push((format!("layers.{l}.bn.bias"), &lp.bn_bias));
            pairs.push((format!("layers.{l}.bn.running_mean"), &lp.bn_mean));
            pairs.push((format!("layers.{l}.bn.running_var"), &lp.bn_var));
        }
        pairs.push(("fc.weight".into(), &p.fc_weight));
        pairs.push(("fc.bias".into(), &p.fc_bias));
        let vars = vs.variables();
        tch::no_grad(|| -> Result<()> {
            for (name, values) in pairs {
                let mut t = vars
                    .get(&name)
                    .ok_or_else(|| Error::Backend {
                        strategy: "gcn".into(),
                        backend: "libtorch".into(),
                        message: format!("variable `{name}` missing"),
                    })?
                    .shallow_clone();
                let src = Tensor::from_slice(values).view(t.size().as_slice());
                t.f_copy_(&src).map_err(tch_error)?;
            }
            Ok(())
        })?;
        vs.freeze();
        Ok(TchGcn {
            _vs: vs,
            net,
            nodes: meta.nodes,
        })
    }

    /// Logits of every node for one state (base channels only).
    pub fn logits(&self, start: u32, dest: u32, mandatory: u64) -> Vec<f32> {
        let sample = Sample {
            start: start as u8,
            dest: dest as u8,
            mandatory,
            next: 0,
            ties: 0,
            cost: 0.0,
        };
        let (x, _, _) = batch(&[sample], self.nodes, self.net.channels() as usize);
        let out = tch::no_grad(|| self.net.forward(&x, false));
        flat(&out).unwrap_or_default()
    }
}

/// The additive value of a node outside a mask: far below any logit, yet finite, so
/// a masked row never yields `−∞ − (−∞)`.
const MASKED: f32 = -1e9;

/// Inputs `[B, |V|, C]`, the additive tie mask `[B, |V|]` (0 for every optimal first
/// node, [`MASKED`] elsewhere) and the additive candidate mask `[B, |V|]` (0 for the
/// remaining mandatory nodes, [`MASKED`] elsewhere) of a batch.
fn batch(samples: &[Sample], n: usize, c: usize) -> (Tensor, Tensor, Tensor) {
    let b = samples.len();
    let mut x = vec![0f32; b * n * c];
    let mut mask = vec![MASKED; b * n];
    let mut ties = vec![MASKED; b * n];
    for (i, s) in samples.iter().enumerate() {
        let base = i * n * c;
        x[base + s.start as usize * c] = 1.0;
        x[base + s.dest as usize * c + 1] = 1.0;
        for v in data::bits(s.mandatory) {
            x[base + v as usize * c + 2] = 1.0;
            mask[i * n + v as usize] = 0.0;
        }
        for v in data::bits(s.ties) {
            ties[i * n + v as usize] = 0.0;
        }
    }
    let (b, n, c) = (b as i64, n as i64, c as i64);
    (
        Tensor::from_slice(&x).view([b, n, c]),
        Tensor::from_slice(&ties).view([b, n]),
        Tensor::from_slice(&mask).view([b, n]),
    )
}

/// The tie-aware loss of logits `[B, |V|]`: the mean over the batch of
/// `−log Σ_{q ∈ T} softmax(logits)_q`, with `ties` the additive tie mask of
/// [`batch`]. With one tie per sample it is the paper's NLL.
fn tie_loss(logits: &Tensor, ties: &Tensor) -> Tensor {
    let log_p = logits.log_softmax(-1, Kind::Float);
    -(log_p + ties)
        .logsumexp([-1i64].as_slice(), false)
        .mean(Kind::Float)
}

/// How many rows of `logits` have their masked argmax (the bounder's prediction) in
/// the tie set.
fn tie_hits(logits: &Tensor, ties: &Tensor, mask: &Tensor) -> i64 {
    let pred = (logits + mask).argmax(-1, true);
    ties.gather(-1, &pred, false)
        .ge(f64::from(MASKED) / 2.0)
        .to_kind(Kind::Int64)
        .sum(Kind::Int64)
        .int64_value(&[])
}

/// Masked top-1 accuracy of `net` on `samples`, a prediction in the tie set counting
/// as right.
fn accuracy(net: &Net, samples: &[Sample], n: usize, c: usize) -> f64 {
    if samples.is_empty() {
        return 0.0;
    }
    let mut correct = 0i64;
    for chunk in samples.chunks(2048) {
        let (x, ties, mask) = batch(chunk, n, c);
        correct += tch::no_grad(|| tie_hits(&net.forward(&x, false), &ties, &mask));
    }
    correct as f64 / samples.len() as f64
}

fn progress(show: bool, total: u64, what: &str) -> crate::progress::Bar {
    crate::progress::Bar::new(
        show,
        total,
        &format!(
            "{what} [{{elapsed_precise}}] {{bar:40}} {{human_pos}}/{{human_len}} samples ({{per_sec}}) {{msg}}"
        ),
    )
}

/// Generates data on `graph` and trains a model for it.
///
/// # Errors
/// When the graph does not fit the GCN, yields no samples, or libtorch fails.
pub fn train(graph: &Graph, config: &TrainConfig) -> Result<(GcnModel, TrainReport)> {
    let began = Instant::now();
    data::check_graph(graph)?;
    let hyper = &config.hyper;
    if hyper.batch == 0 || hyper.hidden == 0 || hyper.layers == 0 {
        return Err(Error::BadOption {
            plugin: "train".into(),
            option: "batch/hidden/layers".into(),
            message: "must be positive".into(),
        });
    }
    let deadline = config.time_limit.map(|t| began + t);
    let data_limit = config
        .time_limit
        .map(|t| t.mul_f64(config.data_share.clamp(0.0, 1.0)));
    let dataset = config.data.generate(graph, data_limit, config.progress)?;
    if config.progress {
        eprintln!(
            "data ({}): {} samples from {} {} states in {:.1} s ({:.0} states/s), by |M| {:?}{}",
            dataset.kind,
            dataset.samples.len(),
            dataset.settled,
            match dataset.kind {
                DataKind::Paper => "settled",
                DataKind::Balanced => "labelled",
            },
            dataset.elapsed.as_secs_f64(),
            dataset.states_per_sec(),
            dataset.size_histogram(),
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
            message: format!(
                "the data generation produced fewer than 2 samples (raise --{})",
                match dataset.kind {
                    DataKind::Paper => "states",
                    DataKind::Balanced => "samples",
                }
            ),
        });
    }
    let n = graph.node_count();
    let c = BASE_CHANNELS.len();
    let mut rng = Rng::new(config.seed);
    let mut order: Vec<usize> = (0..dataset.samples.len()).collect();
    rng.shuffle(&mut order);
    let n_val = ((order.len() as f64 * config.val_fraction.clamp(0.0, 0.5)).round() as usize)
        .clamp(1, config.max_val.max(1))
        .min(order.len() - 1);
    let val: Vec<Sample> = order[..n_val].iter().map(|&i| dataset.samples[i]).collect();
    let mut train_set: Vec<Sample> = order[n_val..].iter().map(|&i| dataset.samples[i]).collect();
    // A uniform guess among the remaining nodes hits a tie with probability |T| / |M|.
    let baseline = val
        .iter()
        .map(|s| f64::from(s.ties.count_ones()) / s.size() as f64)
        .sum::<f64>()
        / val.len() as f64;

    tch::set_num_threads(config.threads.max(1) as i32);
    tch::manual_seed(config.seed as i64);
    let vs = nn::VarStore::new(Device::Cpu);
    let adj = crate::model::normalized_adjacency(graph);
    let net = Net::new(&vs.root(), &adj, n, c, hyper);
    let mut opt = nn::Adam::default()
        .build(&vs, hyper.lr)
        .map_err(tch_error)?;

    let mut epochs = Vec::new();
    let mut best: Option<(f64, usize, Params)> = None;
    let mut timed_out = false;
    let mut interrupted = false;
    let mut trained = 0usize;
    let mut train_secs = 0.0f64;
    // Validate every `eval_every` training samples and at the end of every epoch.
    let eval_every = config.eval_every.max(1);
    let mut since_eval = 0usize;
    let mut window = (0.0f64, 0usize, 0usize, 0.0f64); // loss sum, batches, samples, seconds
    if let Some(s) = &config.stop {
        s.training.store(true, Ordering::SeqCst);
    }
    'epochs: for epoch in 1..=config.epochs {
        rng.shuffle(&mut train_set);
        let bar = progress(
            config.progress,
            train_set.len() as u64,
            &format!("epoch {epoch:>3}"),
        );
        let chunks: Vec<&[Sample]> = train_set.chunks(hyper.batch).collect();
        for (b_i, chunk) in chunks.iter().enumerate() {
            if deadline.is_some_and(|d| Instant::now() >= d) {
                timed_out = true;
            }
            if config.stop.as_ref().is_some_and(StopSignal::is_requested) {
                interrupted = true;
            }
            let stopping = timed_out || interrupted;
            let last = b_i + 1 == chunks.len();
            if !stopping {
                let t0 = Instant::now();
                let (x, ties, mask) = batch(chunk, n, c);
                let mut logits = net.forward(&x, true);
                if hyper.masked_loss {
                    logits += mask;
                }
                let loss = tie_loss(&logits, &ties);
                opt.backward_step(&loss);
                window.0 += loss.double_value(&[]);
                window.1 += 1;
                window.2 += chunk.len();
                window.3 += t0.elapsed().as_secs_f64();
                since_eval += chunk.len();
                bar.inc(chunk.len() as u64);
                if window.1.is_multiple_of(50) {
                    bar.set_message(format!(
                        "loss {:.3}, best validation top-1 {}",
                        window.0 / window.1 as f64,
                        best.as_ref()
                            .map_or("-".to_string(), |b| format!("{:.2}%", 100.0 * b.0))
                    ));
                }
            }
            if window.2 > 0 && (since_eval >= eval_every || last || stopping) {
                since_eval = 0;
                trained += window.2;
                train_secs += window.3;
                let acc = accuracy(&net, &val, n, c);
                let loss = window.0 / window.1.max(1) as f64;
                let improved = best.as_ref().is_none_or(|(b, _, _)| acc > *b);
                if improved {
                    best = Some((acc, epoch, export_params(&vs, n, c, hyper)?));
                }

                if config.progress {
                    bar.suspend(|| {
                        eprintln!(
                            "epoch {epoch:>3} ({:>5.1}%): loss {loss:.4}, validation top-1 {:.2}% (uniform guess {:.2}%), {:.0} samples/s{}",
                            100.0 * (b_i + 1) as f64 / chunks.len() as f64,
                            100.0 * acc,
                            100.0 * baseline,
                            window.2 as f64 / window.3.max(1e-9),
                            if improved { ", best so far" } else { "" }
                        );
                    });
                }
                epochs.push(EpochStats {
                    epoch,
                    loss,
                    val_accuracy: acc,
                    samples: window.2,
                    seconds: window.3,
                });
                window = (0.0, 0, 0, 0.0);
            }
            if stopping {
                bar.finish_and_clear();
                break 'epochs;
            }
        }
        bar.finish_and_clear();
    }
    let (best_accuracy, best_epoch, params) = match best {
        Some(b) => b,
        None => (
            accuracy(&net, &val, n, c),
            0,
            export_params(&vs, n, c, hyper)?,
        ),
    };
    let meta = ModelMeta {
        format: FORMAT.into(),
        graph_fingerprint: format!("{:016x}", graph.fingerprint()),
        nodes: n,
        directed: graph.is_directed(),
        channels: GcnModel::base_channels(),
        hyper: hyper.clone(),
        training: TrainingInfo {
            origin: "train".into(),
            seed: config.seed,
            train_samples: train_set.len(),
            val_samples: val.len(),
            epochs: epochs.last().map_or(0, |e| e.epoch),
            best_epoch,
            val_accuracy: best_accuracy,
            baseline_accuracy: baseline,
            libtorch: LIBTORCH_VERSION.into(),
            copath: env!("CARGO_PKG_VERSION").into(),
            data: dataset.kind.name().into(),
            max_mandatory: dataset.size_histogram().len().saturating_sub(1),
            samples_by_size: dataset.size_histogram(),
        },
    };
    let model = GcnModel::from_parts(graph, meta, params)?;
    let report = TrainReport {
        data: dataset,
        best_epoch,
        best_accuracy,
        baseline_accuracy: baseline,
        split: (train_set.len(), val.len()),
        samples_per_sec: if train_secs > 0.0 {
            trained as f64 / train_secs
        } else {
            0.0
        },
        timed_out,
        interrupted,
        elapsed: began.elapsed(),
        epochs,
    };
    Ok((model, report))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(mandatory: u64, ties: u64) -> Sample {
        Sample {
            start: 0,
            dest: 1,
            mandatory,
            next: ties.trailing_zeros() as u8,
            ties,
            cost: 1.0,
        }
    }

    #[test]
    fn every_tie_counts_in_the_loss_and_the_accuracy() {
        // 4 nodes; M = {2, 3}. Logits favour node 3, then 2.
        let logits = Tensor::from_slice(&[0.0f32, 1.0, 2.0, 3.0]).view([1, 4]);
        let p: Vec<f64> = {
            let e: Vec<f64> = [0.0f64, 1.0, 2.0, 3.0].iter().map(|x| x.exp()).collect();
            let z: f64 = e.iter().sum();
            e.iter().map(|x| x / z).collect()
        };
        let one = batch(&[sample(0b1100, 0b0100)], 4, 3);
        let both = batch(&[sample(0b1100, 0b1100)], 4, 3);
        // One tie: the paper's NLL.
        let nll = logits
            .log_softmax(-1, Kind::Float)
            .nll_loss(&Tensor::from_slice(&[2i64]))
            .double_value(&[]);
        let l1 = tie_loss(&logits, &one.1).double_value(&[]);
        assert!(
            (l1 - nll).abs() < 1e-5 && (l1 + p[2].ln()).abs() < 1e-5,
            "{l1} {nll}"
        );
        // Two ties: −log(p2 + p3), below either alone.
        let l2 = tie_loss(&logits, &both.1).double_value(&[]);
        assert!((l2 + (p[2] + p[3]).ln()).abs() < 1e-5, "{l2}");
        // Masked: the softmax over M only.
        let masked = &logits + &one.2;
        let lm = tie_loss(&masked, &one.1).double_value(&[]);
        assert!((lm + (p[2] / (p[2] + p[3])).ln()).abs() < 1e-5, "{lm}");
        // The prediction (node 3) misses the tie set {2} and hits {2, 3}; the mask
        // keeps it within M even when a node outside has the best logit.
        assert_eq!(tie_hits(&logits, &one.1, &one.2), 0);
        assert_eq!(tie_hits(&logits, &both.1, &both.2), 1);
        let favour_1 = Tensor::from_slice(&[0.0f32, 9.0, 2.0, 1.0]).view([1, 4]);
        assert_eq!(tie_hits(&favour_1, &one.1, &one.2), 1);
        // A batch of both: the mean of the two losses, one hit of two.
        let two = batch(&[sample(0b1100, 0b0100), sample(0b1100, 0b1100)], 4, 3);
        let lb = tie_loss(&Tensor::cat(&[&logits, &logits], 0), &two.1).double_value(&[]);
        assert!((lb - (l1 + l2) / 2.0).abs() < 1e-5);
    }

    #[test]
    fn libtorch_and_native_forward_passes_agree() {
        let g = copath_generate::augv_like(12, 5);
        let model = GcnModel::random(&g, Hyper::default(), &GcnModel::base_channels(), 3).unwrap();
        let reference = TchGcn::new(&model).unwrap();
        let mut scratch = crate::model::Scratch::default();
        for (s, d, m) in [
            (0u32, 11u32, 0b0110_0110_0000u64),
            (3, 3, 0b1111_0000_0110),
            (5, 1, 0b1),
        ] {
            let a = model.logits(&mut scratch, s, d, m, &[]);
            let b = reference.logits(s, d, m);
            assert_eq!(a.len(), b.len());
            for (x, y) in a.iter().zip(&b) {
                assert!((x - y).abs() <= 1e-4 * (1.0 + y.abs()), "{x} vs {y}");
            }
        }
    }
}

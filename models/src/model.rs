//! The GCN of the paper, its weights, its file format, and a pure-Rust forward pass.
//!
//! Architecture (Osanlou et al. 2019): input `x ∈ ℝ^{|V|×C}` (channels `start`, `dest`,
//! `mandatory`, then any constraint channels); `layers` graph convolutions
//! `h' = dropout(ReLU(BN(Â h W)))` of width `hidden`, with `Â = D̃^{-½}(A + I)D̃^{-½}`
//! on the symmetrised, unweighted adjacency; flatten; a fully connected layer to one
//! logit per node. Training minimises the NLL of the log-softmax (module `train`,
//! feature `gcn`).
//!
//! Inference here needs no libtorch: batch norm (eval mode) is folded into each
//! layer's weights and a bias, dropout is the identity, the sparse `Â` is applied row
//! by row, products skip the zeros that ReLU leaves, and only the logits of the
//! candidate nodes are computed. It is the same function as the libtorch forward pass
//! up to float rounding (the `gcn` feature's tests compare the two).
//!
//! # File format
//! A model file is a [safetensors](https://huggingface.co/docs/safetensors) file: the
//! raw parameters in libtorch's layout (`layers.{l}.weight` `[out, in]`,
//! `layers.{l}.bn.{weight,bias,running_mean,running_var}`, `fc.weight`
//! `[|V|, |V|·hidden]`, `fc.bias`), all `f32`, and under the metadata key `copath` a
//! JSON [`ModelMeta`]: the graph's fingerprint and size, the input channels, the
//! hyperparameters and how training went.

use std::collections::HashMap;
use std::path::Path;

use copath_framework::{Error, Graph, NodeId, Result};
use safetensors::tensor::TensorView;
use safetensors::{Dtype, SafeTensors};
use serde::{Deserialize, Serialize};

use crate::data::{MAX_NODES, check_graph};

/// Format tag of model files.
pub const FORMAT: &str = "copath-gcn/1";

/// The three input channels every model has, in order.
pub const BASE_CHANNELS: [&str; 3] = ["start", "dest", "mandatory"];

/// Hyperparameters of the model and its training (the paper's values by default).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Hyper {
    /// Width of each graph convolution. Paper: 100.
    pub hidden: usize,
    /// Number of graph convolutions. Paper: 3.
    pub layers: usize,
    /// Dropout probability after each convolution. Paper: 0.1.
    pub dropout: f64,
    /// Moving-average decay of batch norm's running statistics. Paper: 0.9 (libtorch
    /// momentum 0.1).
    pub bn_decay: f64,
    /// Batch norm's epsilon.
    pub bn_eps: f64,
    /// Adam's learning rate. Paper: 1e-4.
    pub lr: f64,
    /// Samples per batch.
    pub batch: usize,
    /// Softmax over the remaining mandatory nodes only, instead of over every node
    /// (the paper's). Off by default.
    pub masked_loss: bool,
}

impl Default for Hyper {
    fn default() -> Self {
        Hyper {
            hidden: 100,
            layers: 3,
            dropout: 0.1,
            bn_decay: 0.9,
            bn_eps: 1e-5,
            lr: 1e-4,
            batch: 128,
            masked_loss: false,
        }
    }
}

/// What a model file says about itself.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelMeta {
    /// [`FORMAT`].
    pub format: String,
    /// The training graph's [`Graph::fingerprint`], as 16 hex digits.
    pub graph_fingerprint: String,
    /// Nodes of the training graph.
    pub nodes: usize,
    /// Whether the training graph is directed.
    pub directed: bool,
    /// Input channels, [`BASE_CHANNELS`] first.
    pub channels: Vec<String>,
    /// Hyperparameters.
    pub hyper: Hyper,
    /// How the weights were made.
    pub training: TrainingInfo,
}

/// Provenance of a model's weights.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TrainingInfo {
    /// `train` (by `copath train`) or `random` (untrained, for tests).
    pub origin: String,
    /// Seed of the weights' initialisation and the data shuffling.
    pub seed: u64,
    /// Samples used for training and for validation.
    pub train_samples: usize,
    /// Validation samples.
    pub val_samples: usize,
    /// Epochs run; the weights are those of `best_epoch`.
    pub epochs: usize,
    /// The epoch (1-based) with the best validation accuracy.
    pub best_epoch: usize,
    /// Top-1 validation accuracy (prediction masked to the remaining mandatory nodes).
    pub val_accuracy: f64,
    /// The accuracy of a uniform guess among the remaining mandatory nodes.
    pub baseline_accuracy: f64,
    /// The libtorch version the weights were trained with.
    pub libtorch: String,
    /// The copath version that wrote the file.
    pub copath: String,
    /// The data generator: `paper` (Algorithm 1) or `balanced`; empty in files written
    /// before it was recorded (which all used Algorithm 1) and in random models.
    #[serde(default)]
    pub data: String,
    /// The largest `|M|` in the data (`K` for balanced data).
    #[serde(default)]
    pub max_mandatory: usize,
    /// How many samples (training and validation) have each `|M|` (index = |M|).
    #[serde(default)]
    pub samples_by_size: Vec<usize>,
}

/// Raw parameters of one graph convolution, in libtorch's layout.
#[derive(Debug, Clone, PartialEq)]
pub struct LayerParams {
    /// `[out, in]`, row-major.
    pub weight: Vec<f32>,
    /// Input width.
    pub input: usize,
    /// Output width.
    pub output: usize,
    /// Batch norm scale γ.
    pub bn_weight: Vec<f32>,
    /// Batch norm shift β.
    pub bn_bias: Vec<f32>,
    /// Running mean.
    pub bn_mean: Vec<f32>,
    /// Running variance.
    pub bn_var: Vec<f32>,
}

/// Every parameter of a model.
#[derive(Debug, Clone, PartialEq)]
pub struct Params {
    /// The graph convolutions.
    pub layers: Vec<LayerParams>,
    /// `[|V|, |V|·hidden]`, row-major.
    pub fc_weight: Vec<f32>,
    /// `[|V|]`.
    pub fc_bias: Vec<f32>,
}

/// A layer with batch norm folded in: `z = Â h W + b`, `W` as `[in, out]`.
#[derive(Debug, Clone)]
struct Folded {
    w: Vec<f32>,
    b: Vec<f32>,
    input: usize,
    output: usize,
}

/// `Â` as compressed rows.
#[derive(Debug, Clone)]
struct SparseAdj {
    start: Vec<usize>,
    cols: Vec<usize>,
    vals: Vec<f32>,
}

/// A GCN tied to one graph, ready for inference.
#[derive(Debug, Clone)]
pub struct GcnModel {
    meta: ModelMeta,
    params: Params,
    adj_dense: Vec<f32>,
    adj: SparseAdj,
    /// Closed neighbourhood of each node in `Â`, as a bit set.
    reach: Vec<u64>,
    folded: Vec<Folded>,
    /// Identifies the model to [`Scratch`] buffers.
    id: u64,
}

/// The state of the forward pass between calls: the last input and every layer's
/// activations, so that the next call recomputes only the rows its input change can
/// reach.
///
/// The recursive ordering changes two input rows per call (the old and the new
/// current node), and a change in row `v` reaches layer `l` only within `l` hops of
/// `v`. Each row is recomputed from scratch with the same operations as a full pass,
/// so the output is bit-for-bit that of a full pass.
#[derive(Debug, Clone, Default)]
pub struct Scratch {
    /// The model these buffers belong to ([`GcnModel`]'s id); 0 = none.
    model: u64,
    x: Vec<f32>,
    /// `Â x` (`|V| × C`).
    t: Vec<f32>,
    /// `h_{l-1} W_l` per layer (unused for layer 0).
    y: Vec<Vec<f32>>,
    /// Layer outputs.
    h: Vec<Vec<f32>>,
}

static NEXT_MODEL_ID: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);

/// `Â = D̃^{-½}(A + I)D̃^{-½}` of `graph`, symmetrised and unweighted, dense `|V|×|V|`.
pub fn normalized_adjacency(graph: &Graph) -> Vec<f32> {
    let n = graph.node_count();
    let mut a = vec![0u8; n * n];
    for u in 0..n {
        a[u * n + u] = 1;
        for &v in graph.neighbors(u as NodeId) {
            let v = v as usize;
            a[u * n + v] = 1;
            a[v * n + u] = 1;
        }
    }
    let deg: Vec<f64> = (0..n)
        .map(|u| {
            f64::from(
                a[u * n..(u + 1) * n]
                    .iter()
                    .map(|&x| u32::from(x))
                    .sum::<u32>(),
            )
        })
        .collect();
    let mut out = vec![0f32; n * n];
    for u in 0..n {
        for v in 0..n {
            if a[u * n + v] != 0 {
                out[u * n + v] = (1.0 / (deg[u] * deg[v]).sqrt()) as f32;
            }
        }
    }
    out
}

fn sparse(dense: &[f32], n: usize) -> SparseAdj {
    let mut start = Vec::with_capacity(n + 1);
    let mut cols = Vec::new();
    let mut vals = Vec::new();
    start.push(0);
    for u in 0..n {
        for v in 0..n {
            let a = dense[u * n + v];
            if a != 0.0 {
                cols.push(v);
                vals.push(a);
            }
        }
        start.push(cols.len());
    }
    SparseAdj { start, cols, vals }
}

fn fingerprint_hex(g: &Graph) -> String {
    format!("{:016x}", g.fingerprint())
}

/// A model file's parse error, naming the file (shared by the models' readers).
pub(crate) fn model_error(path: &Path, message: impl Into<String>) -> Error {
    Error::parse(path, message)
}

/// The `f32` tensor `name` of a model file, which must have `shape` (shared by the
/// models' readers).
pub(crate) fn f32_tensor(
    tensors: &SafeTensors<'_>,
    name: &str,
    shape: &[usize],
    path: &Path,
) -> Result<Vec<f32>> {
    let t = tensors
        .tensor(name)
        .map_err(|_| model_error(path, format!("tensor `{name}` is missing")))?;
    if t.dtype() != Dtype::F32 || t.shape() != shape {
        return Err(model_error(
            path,
            format!(
                "tensor `{name}` is {:?} {:?}, expected F32 {shape:?}",
                t.dtype(),
                t.shape()
            ),
        ));
    }
    Ok(t.data()
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect())
}

impl GcnModel {
    /// A model from its parts; checks every shape.
    ///
    /// # Errors
    /// [`Error::Invalid`] when a shape or value does not fit the metadata.
    pub fn from_parts(graph: &Graph, meta: ModelMeta, params: Params) -> Result<GcnModel> {
        let bad = |message: String| Error::Invalid {
            context: String::new(),
            field: "model".into(),
            message,
        };
        check_graph(graph)?;
        if meta.nodes != graph.node_count() {
            return Err(bad(format!(
                "the model has {} nodes, the graph {}",
                meta.nodes,
                graph.node_count()
            )));
        }
        let n = meta.nodes;
        let h = meta.hyper.hidden;
        if meta.hyper.layers == 0 || h == 0 || params.layers.len() != meta.hyper.layers {
            return Err(bad(format!(
                "{} layers of width {h} declared, {} present",
                meta.hyper.layers,
                params.layers.len()
            )));
        }
        if meta.channels.len() < BASE_CHANNELS.len()
            || meta.channels[..BASE_CHANNELS.len()] != BASE_CHANNELS
        {
            return Err(bad(format!(
                "input channels must begin with {BASE_CHANNELS:?}, got {:?}",
                meta.channels
            )));
        }
        let mut width = meta.channels.len();
        for (l, p) in params.layers.iter().enumerate() {
            let ok = p.input == width
                && p.output == h
                && p.weight.len() == h * width
                && [&p.bn_weight, &p.bn_bias, &p.bn_mean, &p.bn_var]
                    .iter()
                    .all(|v| v.len() == h);
            if !ok {
                return Err(bad(format!("layer {l} has the wrong shape")));
            }
            width = h;
        }
        if params.fc_weight.len() != n * n * h || params.fc_bias.len() != n {
            return Err(bad("the output layer has the wrong shape".into()));
        }
        let all_finite = params
            .layers
            .iter()
            .flat_map(|p| [&p.weight, &p.bn_weight, &p.bn_bias, &p.bn_mean, &p.bn_var])
            .chain([&params.fc_weight, &params.fc_bias])
            .all(|v| v.iter().all(|x| x.is_finite()));
        if !all_finite
            || params
                .layers
                .iter()
                .any(|p| p.bn_var.iter().any(|&v| v < 0.0))
        {
            return Err(bad(
                "the weights contain non-finite values or negative variances".into(),
            ));
        }
        let eps = meta.hyper.bn_eps;
        let folded = params
            .layers
            .iter()
            .map(|p| {
                let scale: Vec<f64> = (0..p.output)
                    .map(|j| f64::from(p.bn_weight[j]) / (f64::from(p.bn_var[j]) + eps).sqrt())
                    .collect();
                let mut w = vec![0f32; p.input * p.output];
                for j in 0..p.output {
                    for c in 0..p.input {
                        w[c * p.output + j] =
                            (f64::from(p.weight[j * p.input + c]) * scale[j]) as f32;
                    }
                }
                let b = (0..p.output)
                    .map(|j| (f64::from(p.bn_bias[j]) - f64::from(p.bn_mean[j]) * scale[j]) as f32)
                    .collect();
                Folded {
                    w,
                    b,
                    input: p.input,
                    output: p.output,
                }
            })
            .collect();
        let adj_dense = normalized_adjacency(graph);
        let adj = sparse(&adj_dense, n);
        let reach = (0..n)
            .map(|u| {
                adj.cols[adj.start[u]..adj.start[u + 1]]
                    .iter()
                    .fold(0u64, |m, &v| m | 1 << v)
            })
            .collect();
        Ok(GcnModel {
            meta,
            params,
            adj_dense,
            adj,
            reach,
            folded,
            id: NEXT_MODEL_ID.fetch_add(1, std::sync::atomic::Ordering::Relaxed),
        })
    }

    /// A model with random (untrained) weights for `graph`: Kaiming-uniform layers and
    /// identity batch norm, as libtorch initialises them. For tests and measurements.
    pub fn random(graph: &Graph, hyper: Hyper, channels: &[String], seed: u64) -> Result<GcnModel> {
        let mut rng = copath_framework::rng::Rng::new(seed);
        let n = graph.node_count();
        let h = hyper.hidden;
        let mut uniform = |len: usize, fan_in: usize| -> Vec<f32> {
            let bound = 1.0 / (fan_in.max(1) as f64).sqrt();
            (0..len)
                .map(|_| rng.range_f64(-bound, bound) as f32)
                .collect()
        };
        let mut layers = Vec::with_capacity(hyper.layers);
        let mut width = channels.len();
        for _ in 0..hyper.layers {
            layers.push(LayerParams {
                weight: uniform(h * width, width),
                input: width,
                output: h,
                bn_weight: vec![1.0; h],
                bn_bias: vec![0.0; h],
                bn_mean: vec![0.0; h],
                bn_var: vec![1.0; h],
            });
            width = h;
        }
        let params = Params {
            layers,
            fc_weight: uniform(n * n * h, n * h),
            fc_bias: uniform(n, n * h),
        };
        let meta = ModelMeta {
            format: FORMAT.into(),
            graph_fingerprint: fingerprint_hex(graph),
            nodes: n,
            directed: graph.is_directed(),
            channels: channels.to_vec(),
            hyper,
            training: TrainingInfo {
                origin: "random".into(),
                seed,
                copath: env!("CARGO_PKG_VERSION").into(),
                ..TrainingInfo::default()
            },
        };
        GcnModel::from_parts(graph, meta, params)
    }

    /// The base channel names as owned strings.
    pub fn base_channels() -> Vec<String> {
        BASE_CHANNELS.iter().map(|s| (*s).to_string()).collect()
    }

    /// The metadata.
    pub fn meta(&self) -> &ModelMeta {
        &self.meta
    }

    /// Mutable metadata (training fills in how it went).
    pub fn meta_mut(&mut self) -> &mut ModelMeta {
        &mut self.meta
    }

    /// The raw parameters.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The dense `Â` the model uses (`|V|×|V|`, row-major).
    pub fn adjacency(&self) -> &[f32] {
        &self.adj_dense
    }

    /// Nodes of the model's graph.
    pub fn nodes(&self) -> usize {
        self.meta.nodes
    }

    /// Number of input channels.
    pub fn channels(&self) -> usize {
        self.meta.channels.len()
    }

    /// Checks that `graph` is the graph the model was trained on.
    ///
    /// # Errors
    /// [`Error::Invalid`] naming both fingerprints and sizes.
    pub fn check_graph(&self, graph: &Graph) -> Result<()> {
        check_fingerprint(&self.meta, graph)
    }

    /// Serialises the model (safetensors bytes).
    ///
    /// # Errors
    /// Never in practice; a serialisation failure is reported as [`Error::Invalid`].
    pub fn to_bytes(&self) -> Result<Vec<u8>> {
        let n = self.meta.nodes;
        let h = self.meta.hyper.hidden;
        let mut owned: Vec<(String, Vec<usize>, Vec<u8>)> = Vec::new();
        let le = |v: &[f32]| v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
        for (l, p) in self.params.layers.iter().enumerate() {
            owned.push((
                format!("layers.{l}.weight"),
                vec![p.output, p.input],
                le(&p.weight),
            ));
            for (name, v) in [
                ("weight", &p.bn_weight),
                ("bias", &p.bn_bias),
                ("running_mean", &p.bn_mean),
                ("running_var", &p.bn_var),
            ] {
                owned.push((format!("layers.{l}.bn.{name}"), vec![p.output], le(v)));
            }
        }
        owned.push((
            "fc.weight".into(),
            vec![n, n * h],
            le(&self.params.fc_weight),
        ));
        owned.push(("fc.bias".into(), vec![n], le(&self.params.fc_bias)));
        let ser = |e: safetensors::SafeTensorError| Error::Invalid {
            context: String::new(),
            field: "model".into(),
            message: format!("cannot serialise: {e}"),
        };
        let views = owned
            .iter()
            .map(|(name, shape, data)| {
                TensorView::new(Dtype::F32, shape.clone(), data).map(|v| (name.clone(), v))
            })
            .collect::<std::result::Result<Vec<_>, _>>()
            .map_err(ser)?;
        let meta = serde_json::to_string(&self.meta).map_err(|e| Error::Invalid {
            context: String::new(),
            field: "model".into(),
            message: format!("cannot serialise the metadata: {e}"),
        })?;
        let info = HashMap::from([("copath".to_string(), meta)]);
        safetensors::serialize(views, Some(info)).map_err(ser)
    }

    /// Writes the model to `path` atomically.
    ///
    /// # Errors
    /// [`Error::Io`] naming the file.
    pub fn save(&self, path: &Path) -> Result<()> {
        copath_framework::formats::write_atomic(path, &self.to_bytes()?)
    }

    /// Reads only the metadata of a model file.
    ///
    /// # Errors
    /// [`Error::Io`], or [`Error::Parse`] when the file is not a copath model.
    pub fn read_meta(path: &Path) -> Result<ModelMeta> {
        let bytes = read_bytes(path)?;
        Ok(parse_meta(path, &bytes)?.0)
    }

    /// Loads a model file for `graph`.
    ///
    /// # Errors
    /// [`Error::Io`]; [`Error::Parse`] when the file is not a copath GCN model or is
    /// damaged; [`Error::Invalid`] when it was trained for another graph.
    pub fn load(path: &Path, graph: &Graph) -> Result<GcnModel> {
        ModelFile::read(path)?.for_graph(graph)
    }

    /// Fills the input matrix for state `(start, dest, mandatory)` plus `extra`
    /// channel values (`extra[c][v]` for channel `3 + c`).
    fn fill_input(
        &self,
        x: &mut Vec<f32>,
        start: NodeId,
        dest: NodeId,
        mandatory: u64,
        extra: &[Vec<f32>],
    ) {
        let n = self.meta.nodes;
        let c = self.channels();
        x.clear();
        x.resize(n * c, 0.0);
        x[start as usize * c] = 1.0;
        x[dest as usize * c + 1] = 1.0;
        for v in crate::data::bits(mandatory) {
            x[v as usize * c + 2] = 1.0;
        }
        for (k, ch) in extra.iter().enumerate().take(c - BASE_CHANNELS.len()) {
            for (v, &val) in ch.iter().enumerate().take(n) {
                x[v * c + BASE_CHANNELS.len() + k] = val;
            }
        }
    }

    /// Nodes within one hop (in `Â`) of `rows`.
    fn spread(&self, rows: u64) -> u64 {
        crate::data::bits(rows).fold(0, |m, v| m | self.reach[v as usize])
    }

    /// Runs the layers for one state; the last layer's output is `s.h.last()`.
    fn hidden(
        &self,
        s: &mut Scratch,
        start: NodeId,
        dest: NodeId,
        mandatory: u64,
        extra: &[Vec<f32>],
    ) {
        let n = self.meta.nodes;
        let c = self.channels();
        let layers = self.folded.len();
        let all = if n == 64 { u64::MAX } else { (1u64 << n) - 1 };
        let mut x = Vec::with_capacity(n * c);
        self.fill_input(&mut x, start, dest, mandatory, extra);
        let fresh = s.model != self.id || s.x.len() != x.len();
        let changed_x = if fresh {
            s.model = self.id;
            s.t = vec![0.0; n * c];
            s.y = self
                .folded
                .iter()
                .map(|f| vec![0.0; n * f.output])
                .collect();
            s.h = self
                .folded
                .iter()
                .map(|f| vec![0.0; n * f.output])
                .collect();
            all
        } else {
            (0..n).fold(0u64, |m, v| {
                if x[v * c..(v + 1) * c] == s.x[v * c..(v + 1) * c] {
                    m
                } else {
                    m | 1 << v
                }
            })
        };
        s.x = x;
        if changed_x == 0 {
            return;
        }
        // Layer 0: (Â x) W + b; x is narrow and mostly zeros.
        let rows = self.spread(changed_x);
        let f = &self.folded[0];
        for i in crate::data::bits(rows).map(|v| v as usize) {
            let t = &mut s.t[i * c..(i + 1) * c];
            t.fill(0.0);
            for k in self.adj.start[i]..self.adj.start[i + 1] {
                let (j, a) = (self.adj.cols[k], self.adj.vals[k]);
                for (o, &xv) in t.iter_mut().zip(&s.x[j * c..(j + 1) * c]) {
                    *o += a * xv;
                }
            }
            let out = &mut s.h[0][i * f.output..(i + 1) * f.output];
            out.fill(0.0);
            for (ch, &tv) in s.t[i * c..(i + 1) * c].iter().enumerate() {
                if tv != 0.0 {
                    axpy(out, tv, &f.w[ch * f.output..(ch + 1) * f.output]);
                }
            }
            bias_relu(out, &f.b);
        }
        let mut changed = rows;
        // Layers 1..: Â (h W) + b, skipping the zeros ReLU left in h.
        for l in 1..layers {
            let f = &self.folded[l];
            let (fin, fout) = (f.input, f.output);
            let (before, after) = s.h.split_at_mut(l);
            let h_in = &before[l - 1];
            let y = &mut s.y[l];
            for i in crate::data::bits(changed).map(|v| v as usize) {
                let out = &mut y[i * fout..(i + 1) * fout];
                out.fill(0.0);
                for (ch, &hv) in h_in[i * fin..(i + 1) * fin].iter().enumerate() {
                    if hv != 0.0 {
                        axpy(out, hv, &f.w[ch * fout..(ch + 1) * fout]);
                    }
                }
            }
            let rows = self.spread(changed);
            let h_out = &mut after[0];
            for i in crate::data::bits(rows).map(|v| v as usize) {
                let out = &mut h_out[i * fout..(i + 1) * fout];
                out.fill(0.0);
                for k in self.adj.start[i]..self.adj.start[i + 1] {
                    let (j, a) = (self.adj.cols[k], self.adj.vals[k]);
                    axpy(out, a, &y[j * fout..(j + 1) * fout]);
                }
                bias_relu(out, &f.b);
            }
            changed = rows;
        }
    }

    /// The logit of every node for state `(start, dest, mandatory)`.
    pub fn logits(
        &self,
        s: &mut Scratch,
        start: NodeId,
        dest: NodeId,
        mandatory: u64,
        extra: &[Vec<f32>],
    ) -> Vec<f32> {
        self.hidden(s, start, dest, mandatory, extra);
        let h = s.h.last().map_or(&[][..], Vec::as_slice);
        (0..self.meta.nodes).map(|j| self.logit(h, j)).collect()
    }

    fn logit(&self, h: &[f32], j: usize) -> f32 {
        let k = h.len();
        let w = &self.params.fc_weight[j * k..(j + 1) * k];
        dot(h, w) + self.params.fc_bias[j]
    }

    /// The candidate of highest logit (ties: lowest node id), or `None` when there is
    /// no candidate. `candidates` is a bit set of nodes.
    pub fn predict(
        &self,
        s: &mut Scratch,
        start: NodeId,
        dest: NodeId,
        mandatory: u64,
        candidates: u64,
        extra: &[Vec<f32>],
    ) -> Option<NodeId> {
        if candidates == 0 {
            return None;
        }
        if candidates.count_ones() == 1 {
            return Some(candidates.trailing_zeros());
        }
        self.hidden(s, start, dest, mandatory, extra);
        let h = s.h.last().map_or(&[][..], Vec::as_slice);
        let mut best: Option<(f32, NodeId)> = None;
        for v in crate::data::bits(candidates) {
            let l = self.logit(h, v as usize);
            if best.is_none_or(|(b, _)| l > b) {
                best = Some((l, v));
            }
        }
        best.map(|(_, v)| v)
    }
}

/// A model file's contents, not yet tied to a graph.
#[derive(Debug, Clone)]
pub struct ModelFile {
    /// Where it was read from.
    pub path: std::path::PathBuf,
    /// Its metadata.
    pub meta: ModelMeta,
    /// Its parameters.
    pub params: Params,
}

impl ModelFile {
    /// Reads and checks a model file.
    ///
    /// # Errors
    /// [`Error::Io`]; [`Error::Parse`] when the file is not a copath GCN model or a
    /// tensor is missing or misshapen.
    pub fn read(path: &Path) -> Result<ModelFile> {
        let bytes = read_bytes(path)?;
        let (meta, tensors) = parse_meta(path, &bytes)?;
        if meta.nodes > MAX_NODES
            || meta.nodes < 2
            || meta.hyper.hidden == 0
            || meta.hyper.hidden > 1 << 16
            || meta.hyper.layers == 0
            || meta.hyper.layers > 64
            || meta.channels.len() > 1024
        {
            return Err(model_error(path, "implausible model dimensions"));
        }
        let fetch = |name: &str, shape: &[usize]| f32_tensor(&tensors, name, shape, path);
        let (n, h) = (meta.nodes, meta.hyper.hidden);
        let mut layers = Vec::with_capacity(meta.hyper.layers);
        let mut width = meta.channels.len();
        for l in 0..meta.hyper.layers {
            layers.push(LayerParams {
                weight: fetch(&format!("layers.{l}.weight"), &[h, width])?,
                input: width,
                output: h,
                bn_weight: fetch(&format!("layers.{l}.bn.weight"), &[h])?,
                bn_bias: fetch(&format!("layers.{l}.bn.bias"), &[h])?,
                bn_mean: fetch(&format!("layers.{l}.bn.running_mean"), &[h])?,
                bn_var: fetch(&format!("layers.{l}.bn.running_var"), &[h])?,
            });
            width = h;
        }
        let params = Params {
            layers,
            fc_weight: fetch("fc.weight", &[n, n * h])?,
            fc_bias: fetch("fc.bias", &[n])?,
        };
        Ok(ModelFile {
            path: path.to_path_buf(),
            meta,
            params,
        })
    }

    /// The model for `graph`.
    ///
    /// # Errors
    /// [`Error::Invalid`] (naming the file) when it was trained for another graph or
    /// its weights are unusable.
    pub fn for_graph(&self, graph: &Graph) -> Result<GcnModel> {
        check_fingerprint(&self.meta, graph).map_err(|e| e.in_file(&self.path))?;
        GcnModel::from_parts(graph, self.meta.clone(), self.params.clone())
            .map_err(|e| e.in_file(&self.path))
    }
}

/// Checks that `graph` is the graph `meta` was trained on.
fn check_fingerprint(meta: &ModelMeta, graph: &Graph) -> Result<()> {
    let fp = fingerprint_hex(graph);
    if fp != meta.graph_fingerprint || graph.node_count() != meta.nodes {
        return Err(Error::Invalid {
            context: String::new(),
            field: "model".into(),
            message: format!(
                "the model was trained for another graph (fingerprint {}, {} nodes); this \
                 instance's graph has fingerprint {fp} and {} nodes — train a model for it \
                 with `copath train`",
                meta.graph_fingerprint,
                meta.nodes,
                graph.node_count()
            ),
        });
    }
    Ok(())
}

#[inline]
fn bias_relu(out: &mut [f32], b: &[f32]) {
    for (v, &bb) in out.iter_mut().zip(b) {
        *v = (*v + bb).max(0.0);
    }
}

#[inline]
fn axpy(out: &mut [f32], a: f32, x: &[f32]) {
    for (o, &v) in out.iter_mut().zip(x) {
        *o += a * v;
    }
}

/// The dot product of two rows (shared by the models' forward passes).
#[inline]
pub(crate) fn dot(a: &[f32], b: &[f32]) -> f32 {
    // Eight independent sums, so the loop vectorises.
    let mut acc = [0f32; 8];
    let (ca, cb) = (a.chunks_exact(8), b.chunks_exact(8));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for i in 0..8 {
            acc[i] += x[i] * y[i];
        }
    }
    let mut s: f32 = acc.iter().sum();
    for (x, y) in ra.iter().zip(rb) {
        s += x * y;
    }
    s
}

/// The file's bytes; devices and files beyond copath's input limit are refused unread
/// (`--model /dev/zero` would otherwise read until memory runs out).
fn read_bytes(path: &Path) -> Result<Vec<u8>> {
    copath_framework::error::read_bytes(path)
}

fn parse_meta<'a>(path: &Path, bytes: &'a [u8]) -> Result<(ModelMeta, SafeTensors<'a>)> {
    let tensors = SafeTensors::deserialize(bytes)
        .map_err(|e| model_error(path, format!("not a copath GCN model (safetensors: {e})")))?;
    let (_, header) = SafeTensors::read_metadata(bytes)
        .map_err(|e| model_error(path, format!("not a copath GCN model (safetensors: {e})")))?;
    let text = header
        .metadata()
        .as_ref()
        .and_then(|m| m.get("copath"))
        .ok_or_else(|| model_error(path, "not a copath GCN model (no `copath` metadata)"))?;
    let meta: ModelMeta = serde_json::from_str(text)
        .map_err(|e| model_error(path, format!("damaged model metadata: {e}")))?;
    if meta.format != FORMAT {
        return Err(model_error(
            path,
            format!(
                "model format `{}`; this copath reads `{FORMAT}`",
                meta.format
            ),
        ));
    }
    Ok((meta, tensors))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn adjacency_is_symmetric_normalised() {
        let g = copath_generate::augv_like(10, 2);
        let a = normalized_adjacency(&g);
        for u in 0..10 {
            assert!(a[u * 10 + u] > 0.0);
            for v in 0..10 {
                assert_eq!(a[u * 10 + v], a[v * 10 + u]);
            }
        }
    }

    #[test]
    fn incremental_passes_equal_fresh_ones_bit_for_bit() {
        let g = copath_generate::augv_like(20, 3);
        let m = GcnModel::random(&g, Hyper::default(), &GcnModel::base_channels(), 9).unwrap();
        let mut reused = Scratch::default();
        let mut rng = copath_framework::rng::Rng::new(4);
        for _ in 0..200 {
            let (s, d) = (rng.below(20) as NodeId, rng.below(20) as NodeId);
            let set = rng.next_u64() & ((1 << 20) - 1) & !(1 << s) & !(1 << d);
            let a = m.logits(&mut reused, s, d, set, &[]);
            let b = m.logits(&mut Scratch::default(), s, d, set, &[]);
            assert_eq!(a, b);
        }
    }

    #[test]
    fn save_load_round_trip_is_bit_exact() {
        let g = copath_generate::augv_like(12, 3);
        let m = GcnModel::random(&g, Hyper::default(), &GcnModel::base_channels(), 7).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.safetensors");
        m.save(&path).unwrap();
        let back = GcnModel::load(&path, &g).unwrap();
        assert_eq!(back.params(), m.params());
        assert_eq!(back.meta(), m.meta());
    }
}

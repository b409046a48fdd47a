//! A learned bound for any graph: message passing over the terminal closure.
//!
//! The paper's GCN is tied to one graph (a fully connected layer to |V| logits, data
//! for at most 64 nodes). This network never sees the graph: its input is the closure
//! of one planning state — the current terminal, the remaining mandatory terminals
//! and the destination, with their shortest-path costs — so one model, trained once
//! on many generated graphs, applies to any graph of any size, a real road map
//! included. The `gnn` bounder calls it recursively like the GCN: predict the next
//! mandatory terminal, move there, predict again.
//!
//! # Input ([`features`])
//! Costs are divided by σ, the mean cost between the state's terminals, so that the
//! model sees shapes, not units (clamped at [`COST_CLAMP`]; unreachable pairs take the
//! clamp). Per terminal `v`, [`NODE_FEATURES`]: whether it is the current node, the
//! destination or mandatory; `c(cur, v)`, `c(v, dest)`, `c(v, cur)`, `c(dest, v)`;
//! for a mandatory `v` its rank by `c(cur, v)` among the mandatory (0 = nearest, over
//! |M|), its cost to the nearest other mandatory terminal, and its detour
//! `c(cur, v) + c(v, dest) − c(cur, dest)`; and `ln(1 + |M|) / 4`. Per ordered pair
//! (`v` hearing from `u`), [`EDGE_FEATURES`]: `c(v, u)`, `c(u, v)`, and whether `u` is
//! among `v`'s [`NEAR`] nearest.
//!
//! # Network
//! `h⁰ = ReLU(W_in x + b_in)`; each of `layers` rounds computes messages
//! `m_vu = ReLU(W_a h_u + W_e e_vu + b_e)` from every terminal `u` (itself included),
//! aggregates them by mean and by max, and updates
//! `h_v ← ReLU(W_s h_v + W_g [mean_u m_vu, max_u m_vu] + b_g) + h_v`; a terminal's
//! score is `w_out · h_v + b_out`, a softmax over the candidates gives the prediction.
//! Training (feature `gcn`, module `train`) minimises −log of the probability mass on the
//! tied optimal first moves ([`crate::label`]).
//!
//! # File
//! A safetensors file like the GCN's (`f32` tensors in libtorch's `[out, in]` layout,
//! names from [`GnnModel::tensor_specs`]) with the JSON [`GnnMeta`] under the metadata
//! key `copath`: format [`FORMAT`], `graph_agnostic: true` and the scope of the model
//! (it reads only the closure, so it works on any graph), the feature names, the
//! hyperparameters and how it was trained (on which graphs).

pub mod bounder;
pub mod data;
#[cfg(feature = "gcn")]
pub mod train;

use std::collections::HashMap;
use std::path::Path;

use copath_framework::{Error, Result};
use safetensors::tensor::TensorView;
use safetensors::{Dtype, SafeTensors};
use serde::{Deserialize, Serialize};

use crate::model::{dot, f32_tensor, model_error};

pub use bounder::GnnBounder;

/// Format tag of general model files.
pub const FORMAT: &str = "copath-gnn/1";

/// Names of the per-terminal input features, in order.
pub const NODE_FEATURES: [&str; 11] = [
    "current",
    "dest",
    "mandatory",
    "cost_from_current",
    "cost_to_dest",
    "cost_to_current",
    "cost_from_dest",
    "rank_from_current",
    "cost_to_nearest_mandatory",
    "detour",
    "log_size",
];

/// Names of the per-pair input features, in order.
pub const EDGE_FEATURES: [&str; 3] = ["cost_out", "cost_in", "near"];

/// A terminal's [`NEAR`] nearest others are flagged in the pair features.
pub const NEAR: usize = 4;

/// Scaled costs are clamped to this (unreachable pairs take it).
pub const COST_CLAMP: f32 = 10.0;

const F: usize = NODE_FEATURES.len();
const E: usize = EDGE_FEATURES.len();

/// The input of one planning state: `n` terminals, position 0 the current one,
/// `1..=k` the remaining mandatory ones, `n − 1` the destination.
#[derive(Debug, Clone, PartialEq)]
pub struct StateInput {
    /// Terminals.
    pub n: usize,
    /// `n × F` node features, row-major.
    pub x: Vec<f32>,
    /// `n × n × E` pair features: `[v][u]` is what `v` hears from `u`.
    pub e: Vec<f32>,
}

/// The features of the state whose terminal `i` has cost `cost(i, j)` to terminal
/// `j` (position 0 current, `1..=k` mandatory, `n − 1` destination; `n ≥ 3`).
pub fn features(n: usize, cost: impl Fn(usize, usize) -> f64) -> StateInput {
    debug_assert!(n >= 3);
    let k = n - 2;
    let dest = n - 1;
    let mut raw = vec![0f64; n * n];
    let (mut sum, mut cnt) = (0.0f64, 0usize);
    for i in 0..n {
        for j in 0..n {
            if i != j {
                let c = cost(i, j);
                raw[i * n + j] = c;
                if c.is_finite() {
                    sum += c;
                    cnt += 1;
                }
            }
        }
    }
    let sigma = if cnt > 0 && sum > 0.0 {
        sum / cnt as f64
    } else {
        1.0
    };
    let c = |i: usize, j: usize| -> f32 {
        let v = raw[i * n + j] / sigma;
        if v.is_finite() {
            (v as f32).min(COST_CLAMP)
        } else {
            COST_CLAMP
        }
    };
    let mut x = vec![0f32; n * F];
    let mut by_cur: Vec<usize> = (1..=k).collect();
    by_cur.sort_by(|&a, &b| c(0, a).total_cmp(&c(0, b)).then(a.cmp(&b)));
    let mut rank = vec![0f32; n];
    for (r, &v) in by_cur.iter().enumerate() {
        rank[v] = r as f32 / k as f32;
    }
    let log_size = ((1 + k) as f32).ln() / 4.0;
    for v in 0..n {
        let row = &mut x[v * F..(v + 1) * F];
        row[0] = f32::from(v == 0);
        row[1] = f32::from(v == dest);
        let mandatory = v != 0 && v != dest;
        row[2] = f32::from(mandatory);
        row[3] = if v == 0 { 0.0 } else { c(0, v) };
        row[4] = if v == dest { 0.0 } else { c(v, dest) };
        row[5] = if v == 0 { 0.0 } else { c(v, 0) };
        row[6] = if v == dest { 0.0 } else { c(dest, v) };
        if mandatory {
            row[7] = rank[v];
            row[8] = (1..=k)
                .filter(|&u| u != v)
                .map(|u| c(v, u))
                .fold(f32::INFINITY, f32::min);
            if !row[8].is_finite() {
                row[8] = 0.0;
            }
            row[9] = (c(0, v) + c(v, dest) - c(0, dest)).clamp(-COST_CLAMP, COST_CLAMP);
        }
        row[10] = log_size;
    }
    let mut e = vec![0f32; n * n * E];
    let mut near: Vec<usize> = Vec::with_capacity(n);
    for v in 0..n {
        near.clear();
        near.extend((0..n).filter(|&u| u != v));
        near.sort_by(|&a, &b| c(v, a).total_cmp(&c(v, b)).then(a.cmp(&b)));
        near.truncate(NEAR);
        for u in 0..n {
            let p = &mut e[(v * n + u) * E..(v * n + u + 1) * E];
            if u != v {
                p[0] = c(v, u);
                p[1] = c(u, v);
            }
            p[2] = f32::from(near.contains(&u));
        }
    }
    StateInput { n, x, e }
}

/// Hyperparameters of the general model and its training.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GnnHyper {
    /// Width of every hidden representation.
    pub hidden: usize,
    /// Message-passing rounds.
    pub layers: usize,
    /// Adam's learning rate.
    pub lr: f64,
    /// Samples per batch (all of one size).
    pub batch: usize,
}

impl Default for GnnHyper {
    fn default() -> Self {
        GnnHyper {
            hidden: 64,
            layers: 3,
            lr: 1e-3,
            batch: 128,
        }
    }
}

/// One graph a general model was trained on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainingGraph {
    /// Where it came from (the file name).
    pub name: String,
    /// Nodes.
    pub nodes: usize,
    /// Whether it is directed.
    pub directed: bool,
    /// Its fingerprint, as 16 hex digits.
    pub fingerprint: String,
}

/// Provenance of a general model's weights.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct GnnTrainingInfo {
    /// `train` (by `copath train --arch gnn`) or `random` (untrained, for tests).
    pub origin: String,
    /// Seed of the data, the initialisation and the shuffling.
    pub seed: u64,
    /// The graphs the data came from.
    pub graphs: Vec<TrainingGraph>,
    /// The largest |M| in the data.
    pub max_mandatory: usize,
    /// Training and validation samples.
    pub train_samples: usize,
    /// Validation samples.
    pub val_samples: usize,
    /// Samples per |M| (index = |M|).
    pub samples_by_size: Vec<usize>,
    /// Epochs run (the last may be partial).
    pub epochs: usize,
    /// Top-1 validation accuracy of the kept weights (a tied label counts as right).
    pub val_accuracy: f64,
    /// A uniform guess's accuracy on the validation set.
    pub baseline_accuracy: f64,
    /// Seconds of data generation and of training.
    pub data_seconds: f64,
    /// Seconds of training.
    pub train_seconds: f64,
    /// The libtorch version the weights were trained with.
    pub libtorch: String,
    /// The copath version that wrote the file.
    pub copath: String,
}

/// What a general model file says about itself.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GnnMeta {
    /// [`FORMAT`].
    pub format: String,
    /// Always true: the model reads the terminal closure only.
    pub graph_agnostic: bool,
    /// What the model applies to, in words.
    pub scope: String,
    /// [`NODE_FEATURES`] when written.
    pub node_features: Vec<String>,
    /// [`EDGE_FEATURES`] when written.
    pub edge_features: Vec<String>,
    /// Hyperparameters.
    pub hyper: GnnHyper,
    /// How the weights were made.
    pub training: GnnTrainingInfo,
}

impl GnnMeta {
    /// Metadata for a model of `hyper` made by `training`.
    pub fn new(hyper: GnnHyper, training: GnnTrainingInfo) -> GnnMeta {
        GnnMeta {
            format: FORMAT.into(),
            graph_agnostic: true,
            scope: "any graph: the model reads only the terminal closure of each planning \
                    state (costs between the current, remaining mandatory and destination \
                    terminals), never the graph itself"
                .into(),
            node_features: NODE_FEATURES.iter().map(|s| (*s).to_string()).collect(),
            edge_features: EDGE_FEATURES.iter().map(|s| (*s).to_string()).collect(),
            hyper,
            training,
        }
    }
}

/// A general model: weights and metadata, ready for inference.
#[derive(Debug, Clone)]
pub struct GnnModel {
    meta: GnnMeta,
    /// Tensors by name, in [`GnnModel::tensor_specs`] order.
    tensors: Vec<Vec<f32>>,
}

/// Reusable buffers of [`GnnModel::scores`].
#[derive(Debug, Clone, Default)]
pub struct GnnScratch {
    h: Vec<f32>,
    a: Vec<f32>,
    next: Vec<f32>,
    sum: Vec<f32>,
    max: Vec<f32>,
    m: Vec<f32>,
    agg: Vec<f32>,
}

impl GnnModel {
    /// Names and shapes of the tensors of a model with `hyper`, in file order.
    pub fn tensor_specs(hyper: &GnnHyper) -> Vec<(String, Vec<usize>)> {
        let h = hyper.hidden;
        let mut s = vec![
            ("input.weight".to_string(), vec![h, F]),
            ("input.bias".to_string(), vec![h]),
        ];
        for l in 0..hyper.layers {
            s.push((format!("layers.{l}.msg.weight"), vec![h, h]));
            s.push((format!("layers.{l}.edge.weight"), vec![h, E]));
            s.push((format!("layers.{l}.edge.bias"), vec![h]));
            s.push((format!("layers.{l}.self.weight"), vec![h, h]));
            s.push((format!("layers.{l}.agg.weight"), vec![h, 2 * h]));
            s.push((format!("layers.{l}.agg.bias"), vec![h]));
        }
        s.push(("out.weight".to_string(), vec![1, h]));
        s.push(("out.bias".to_string(), vec![1]));
        s
    }

    /// A model from its metadata and tensors (in [`GnnModel::tensor_specs`] order).
    ///
    /// # Errors
    /// [`Error::Invalid`] when a tensor has the wrong size, a weight is not finite or
    /// the features are not this copath's.
    pub fn from_parts(meta: GnnMeta, tensors: Vec<Vec<f32>>) -> Result<GnnModel> {
        let bad = |message: String| Error::Invalid {
            context: String::new(),
            field: "model".into(),
            message,
        };
        if meta.node_features != NODE_FEATURES || meta.edge_features != EDGE_FEATURES {
            return Err(bad(format!(
                "the model reads features {:?} / {:?}; this copath computes {NODE_FEATURES:?} / \
                 {EDGE_FEATURES:?}",
                meta.node_features, meta.edge_features
            )));
        }
        let specs = GnnModel::tensor_specs(&meta.hyper);
        if specs.len() != tensors.len() {
            return Err(bad(format!(
                "{} tensors, expected {}",
                tensors.len(),
                specs.len()
            )));
        }
        for ((name, shape), t) in specs.iter().zip(&tensors) {
            if t.len() != shape.iter().product::<usize>() {
                return Err(bad(format!("tensor `{name}` has {} values", t.len())));
            }
            if t.iter().any(|v| !v.is_finite()) {
                return Err(bad(format!("tensor `{name}` holds a non-finite weight")));
            }
        }
        Ok(GnnModel { meta, tensors })
    }

    /// A model with random weights (for tests and measurements of an untrained model).
    pub fn random(hyper: GnnHyper, seed: u64) -> GnnModel {
        let mut rng = copath_framework::rng::Rng::new(seed);
        let tensors = GnnModel::tensor_specs(&hyper)
            .iter()
            .map(|(_, shape)| {
                let fan_in = shape.last().copied().unwrap_or(1).max(1) as f64;
                let r = 1.0 / fan_in.sqrt();
                (0..shape.iter().product::<usize>())
                    .map(|_| rng.range_f64(-r, r) as f32)
                    .collect()
            })
            .collect();
        let training = GnnTrainingInfo {
            origin: "random".into(),
            seed,
            copath: env!("CARGO_PKG_VERSION").into(),
            ..GnnTrainingInfo::default()
        };
        GnnModel {
            meta: GnnMeta::new(hyper, training),
            tensors,
        }
    }

    /// The metadata.
    pub fn meta(&self) -> &GnnMeta {
        &self.meta
    }

    /// The tensors, in [`GnnModel::tensor_specs`] order.
    pub fn tensors(&self) -> &[Vec<f32>] {
        &self.tensors
    }

    /// The model file's bytes.
    ///
    /// # Errors
    /// [`Error::Invalid`] when serialisation fails.
    pub fn to_bytes(&self) -> Result<Vec<u8>> {
        let ser = |m: String| Error::Invalid {
            context: String::new(),
            field: "model".into(),
            message: m,
        };
        let bytes: Vec<Vec<u8>> = self
            .tensors
            .iter()
            .map(|t| t.iter().flat_map(|x| x.to_le_bytes()).collect())
            .collect();
        let views = GnnModel::tensor_specs(&self.meta.hyper)
            .into_iter()
            .zip(&bytes)
            .map(|((name, shape), data)| {
                TensorView::new(Dtype::F32, shape, data).map(|v| (name, v))
            })
            .collect::<std::result::Result<Vec<_>, _>>()
            .map_err(|e| ser(format!("cannot serialise: {e}")))?;
        let meta = serde_json::to_string(&self.meta)
            .map_err(|e| ser(format!("cannot serialise the metadata: {e}")))?;
        safetensors::serialize(views, Some(HashMap::from([("copath".to_string(), meta)])))
            .map_err(|e| ser(format!("cannot serialise: {e}")))
    }

    /// Writes the model to `path` atomically.
    ///
    /// # Errors
    /// [`Error::Io`] naming the file.
    pub fn save(&self, path: &Path) -> Result<()> {
        copath_framework::formats::write_atomic(path, &self.to_bytes()?)
    }

    /// Reads a model file.
    ///
    /// # Errors
    /// [`Error::Io`]; [`Error::Parse`] when the file is not a copath general model, a
    /// tensor is missing or misshapen; [`Error::Invalid`] for unusable weights.
    pub fn read(path: &Path) -> Result<GnnModel> {
        let bytes = copath_framework::error::read_bytes(path)?;
        GnnModel::from_bytes(&bytes, path)
    }

    /// Reads a model from the bytes of a file (`path` names it in errors).
    ///
    /// # Errors
    /// As [`GnnModel::read`].
    pub fn from_bytes(bytes: &[u8], path: &Path) -> Result<GnnModel> {
        let not = |e: String| model_error(path, format!("not a copath general model ({e})"));
        let tensors =
            SafeTensors::deserialize(bytes).map_err(|e| not(format!("safetensors: {e}")))?;
        let (_, header) =
            SafeTensors::read_metadata(bytes).map_err(|e| not(format!("safetensors: {e}")))?;
        let text = header
            .metadata()
            .as_ref()
            .and_then(|m| m.get("copath"))
            .ok_or_else(|| not("no `copath` metadata".into()))?;
        // The format first: a per-graph GCN's metadata has other fields.
        let value: serde_json::Value = serde_json::from_str(text).map_err(|e| {
            model_error(path, format!("not a copath general model (metadata: {e})"))
        })?;
        let format = value.get("format").and_then(|f| f.as_str()).unwrap_or("");
        if format != FORMAT {
            let hint = if format == crate::model::FORMAT {
                " — it is a per-graph GCN: use it with `--bounder gcn`"
            } else {
                ""
            };
            return Err(model_error(
                path,
                format!("model format `{format}`; the gnn bounder reads `{FORMAT}`{hint}"),
            ));
        }
        let meta: GnnMeta = serde_json::from_value(value)
            .map_err(|e| model_error(path, format!("damaged general model metadata: {e}")))?;
        let h = meta.hyper.hidden;
        if h == 0 || h > 4096 || meta.hyper.layers == 0 || meta.hyper.layers > 64 {
            return Err(model_error(path, "implausible model dimensions"));
        }
        let out = GnnModel::tensor_specs(&meta.hyper)
            .iter()
            .map(|(name, shape)| f32_tensor(&tensors, name, shape, path))
            .collect::<Result<Vec<_>>>()?;
        GnnModel::from_parts(meta, out).map_err(|e| e.in_file(path))
    }

    /// The score of every terminal of `input` (higher = sooner); the caller masks
    /// them to the candidates.
    pub fn scores(&self, input: &StateInput, s: &mut GnnScratch) -> Vec<f32> {
        let n = input.n;
        let h = self.meta.hyper.hidden;
        let t = &self.tensors;
        // h⁰ = ReLU(W_in x + b_in)
        s.h.clear();
        s.h.resize(n * h, 0.0);
        for v in 0..n {
            let xv = &input.x[v * F..(v + 1) * F];
            for o in 0..h {
                let w = &t[0][o * F..(o + 1) * F];
                s.h[v * h + o] = (dot(w, xv) + t[1][o]).max(0.0);
            }
        }
        for l in 0..self.meta.hyper.layers {
            let base = 2 + 6 * l;
            let (wa, we, be, ws, wg, bg) = (
                &t[base],
                &t[base + 1],
                &t[base + 2],
                &t[base + 3],
                &t[base + 4],
                &t[base + 5],
            );
            // a_u = W_a h_u
            s.a.clear();
            s.a.resize(n * h, 0.0);
            for u in 0..n {
                let hu = &s.h[u * h..(u + 1) * h];
                for o in 0..h {
                    s.a[u * h + o] = dot(&wa[o * h..(o + 1) * h], hu);
                }
            }
            s.next.clear();
            s.next.resize(n * h, 0.0);
            s.sum.resize(h, 0.0);
            s.max.resize(h, 0.0);
            s.m.resize(h, 0.0);
            s.agg.resize(2 * h, 0.0);
            for v in 0..n {
                s.sum.fill(0.0);
                s.max.fill(f32::NEG_INFINITY);
                for u in 0..n {
                    let ev = &input.e[(v * n + u) * E..(v * n + u + 1) * E];
                    let au = &s.a[u * h..(u + 1) * h];
                    for o in 0..h {
                        let mut z = au[o] + be[o];
                        for (f, &x) in ev.iter().enumerate() {
                            z += we[o * E + f] * x;
                        }
                        let z = z.max(0.0);
                        s.sum[o] += z;
                        if z > s.max[o] {
                            s.max[o] = z;
                        }
                    }
                }
                for o in 0..h {
                    s.agg[o] = s.sum[o] / n as f32;
                    s.agg[h + o] = s.max[o];
                }
                let hv = &s.h[v * h..(v + 1) * h];
                for o in 0..h {
                    let z = dot(&ws[o * h..(o + 1) * h], hv)
                        + dot(&wg[o * 2 * h..(o + 1) * 2 * h], &s.agg)
                        + bg[o];
                    s.m[o] = z.max(0.0) + hv[o];
                }
                s.next[v * h..(v + 1) * h].copy_from_slice(&s.m);
            }
            std::mem::swap(&mut s.h, &mut s.next);
        }
        let (wo, bo) = (&t[t.len() - 2], t[t.len() - 1][0]);
        (0..n)
            .map(|v| dot(wo, &s.h[v * h..(v + 1) * h]) + bo)
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn input(n: usize, seed: u64) -> StateInput {
        let mut rng = copath_framework::rng::Rng::new(seed);
        let c: Vec<f64> = (0..n * n).map(|_| rng.range_f64(1.0, 50.0)).collect();
        features(n, |i, j| c[i * n + j])
    }

    #[test]
    fn features_are_scale_free() {
        let a = features(6, |i, j| (i * 7 + j * 3) as f64 % 11.0 + 1.0);
        let b = features(6, |i, j| 1000.0 * ((i * 7 + j * 3) as f64 % 11.0 + 1.0));
        for (x, y) in a.x.iter().zip(&b.x).chain(a.e.iter().zip(&b.e)) {
            assert!((x - y).abs() < 1e-5, "{x} vs {y}");
        }
        // The current node and the destination are flagged once each.
        assert_eq!(a.x[0], 1.0);
        assert_eq!(a.x[5 * F + 1], 1.0);
        assert_eq!((0..6).map(|v| a.x[v * F + 2]).sum::<f32>(), 4.0);
    }

    #[test]
    fn save_load_round_trip_is_bit_exact() {
        let m = GnnModel::random(
            GnnHyper {
                hidden: 16,
                layers: 2,
                ..GnnHyper::default()
            },
            3,
        );
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("g.safetensors");
        m.save(&p).unwrap();
        let back = GnnModel::read(&p).unwrap();
        assert_eq!(back.meta(), m.meta());
        assert_eq!(back.tensors(), m.tensors());
        let x = input(7, 1);
        let mut s = GnnScratch::default();
        assert_eq!(
            m.scores(&x, &mut s),
            back.scores(&x, &mut GnnScratch::default())
        );
        assert!(back.meta().graph_agnostic);
    }

    #[test]
    fn refuses_files_that_are_not_general_models() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x.safetensors");
        std::fs::write(&p, b"not a model").unwrap();
        assert!(matches!(GnnModel::read(&p), Err(Error::Parse { .. })));
        let m = GnnModel::random(
            GnnHyper {
                hidden: 8,
                layers: 1,
                ..GnnHyper::default()
            },
            1,
        );
        let mut bytes = m.to_bytes().unwrap();
        // A damaged tensor region is refused or read as finite weights, never a panic.
        let len = bytes.len();
        bytes.truncate(len - 10);
        std::fs::write(&p, &bytes).unwrap();
        assert!(GnnModel::read(&p).is_err());
    }

    #[test]
    fn scores_do_not_depend_on_scratch_history() {
        let m = GnnModel::random(
            GnnHyper {
                hidden: 12,
                layers: 3,
                ..GnnHyper::default()
            },
            9,
        );
        let mut s = GnnScratch::default();
        let big = m.scores(&input(12, 4), &mut s);
        let small = m.scores(&input(4, 5), &mut s);
        assert_eq!(big, m.scores(&input(12, 4), &mut GnnScratch::default()));
        assert_eq!(small, m.scores(&input(4, 5), &mut GnnScratch::default()));
        assert!(big.iter().all(|v| v.is_finite()));
    }
}

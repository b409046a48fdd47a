//! # copath-models
//!
//! Learned models for copath: the graph convolutional network of Osanlou et al.
//! (IROS 2019), its self-supervised training data (the paper's Algorithm 1), and the
//! `gcn` upper-bound provider.
//!
//! - [`data`]: backwards Dijkstra over planning states from every termination state;
//!   each settled state yields a correct-by-construction training pair; and balanced
//!   samples (every `|M|` equally often) labelled exactly with every tie.
//! - [`label`]: exact labels (every tied optimal first node) for sampled states, by a
//!   backward Held–Karp over a pool of mandatory nodes.
//! - [`model`]: the network's weights, its file format, and a pure-Rust forward pass
//!   (no libtorch needed to *use* a model).
//! - [`bounder`]: the `gcn` bounder (recursive next-node prediction).
//! - `train` (feature `gcn`): training with libtorch through `tch`, and a libtorch
//!   forward pass used to cross-check the pure-Rust one.
#![deny(missing_docs)]
// Unit tests unwrap what they built themselves.
#![cfg_attr(test, allow(clippy::unwrap_used))]

pub mod bounder;
pub mod data;
pub mod gnn;
pub mod label;
pub mod model;
mod progress;
#[cfg(feature = "gcn")]
pub mod train;

pub use bounder::GcnBounder;
pub use data::{BalancedConfig, DataConfig, DataKind, Dataset, Sample};
pub use model::{GcnModel, Hyper, ModelFile, ModelMeta};

/// Keeps this crate in the link of binaries that depend on it, so that plugins it
/// registers with `inventory` are seen.
pub fn link() {}

//! # copath-models
//!
//! Learned models for copath. The graph convolutional network bounder of Osanlou et
//! al. (IROS 2019) lives behind the `gcn` feature (libtorch through `tch`); the default
//! build has no learned model and needs no C++ toolchain.
#![deny(missing_docs)]

/// Keeps this crate in the link of binaries that depend on it, so that plugins it
/// registers with `inventory` are seen.
pub fn link() {}

//! # copath-python
//!
//! The native module `copath._copath` of the Python package `copath`: PyO3 bindings
//! of the copath library, built by maturin (`pip install ./python`). It holds no solver
//! logic, only conversion between Python values and the library's types; the Pythonic
//! API (caller node ids, `Report`, exceptions, Ray batches) is the pure-Python package
//! in `python/copath/`, which calls the raw classes and functions here.
//!
//! The bindings are behind the `python` feature, which maturin enables: without it
//! this crate is empty, so `cargo build` and `cargo test --workspace` need no Python.
#![deny(missing_docs)]

#[cfg(feature = "python")]
mod module;

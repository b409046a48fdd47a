//! # copath-tools
//!
//! The application side of copath: the `copath` command line (`src/main.rs`) and the
//! tools it is made of, usable from programs and tests as well:
//!
//! - [`bench`](mod@bench): the benchmark runner behind `copath bench` (grids of instances ×
//!   strategies, JSON Lines rows, summaries, the paper's tables);
//! - [`crosscheck`]: `copath verify`, every exact strategy against the others;
//! - [`draw`]: the SVG drawing of a solved instance (`copath solve --svg`);
//! - [`plot`]: the bench charts (SVG and PNG);
//! - [`instances`]: the paper's instance protocol (`copath gen instances`).
//!
//! The library itself is the `copath` crate, which needs none of these tools'
//! dependencies; the seeded graph generators are `copath-generate`.
#![deny(missing_docs)]

pub mod bench;
pub mod crosscheck;
pub mod draw;
pub mod instances;
pub mod plot;
pub use crosscheck::{CheckRow, InstanceCheck, Verdict, compare, contenders, verify_instance};

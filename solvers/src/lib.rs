//! # copath-solvers
//!
//! Search strategies and heuristic upper-bound providers for copath, each registered
//! by name with `inventory`:
//!
//! | name | kind | what |
//! |---|---|---|
//! | `dp` | strategy | Held–Karp bitmask DP over the terminal closure, exact |
//! | `bnc` | strategy | branch and cut over the closure (HiGHS, `highs` feature), exact |
//! | `auto` | strategy | the best available exact strategy for the instance |
//! | `milp` | strategy | MILP through good_lp (microlp; HiGHS with the `highs` feature), exact |
//! | `none` | bounder | no initial upper bound |
//!
//! Binaries must reference this crate (`use copath_solvers as _;`) for the
//! registrations to be linked.
#![deny(missing_docs)]

pub mod astar_mst;
pub mod auto;
pub mod bnb;
pub mod bnc;
pub mod bounders;
pub mod bounds;
pub mod held_karp;
pub mod milp;

pub use astar_mst::AStarMst;
pub use auto::Auto;
pub use bnb::BranchAndBound;
pub use bnc::BranchAndCut;
pub use bounders::{LocalSearch, NearestNeighbour, NoBound};
pub use held_karp::HeldKarp;
pub use milp::Milp;

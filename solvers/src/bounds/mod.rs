//! Lower bounds on the cost of completing a partial service order: from the current
//! terminal `v`, through every terminal of the remaining set `R`, to the destination.
//!
//! Every bound here is valid for the closure it is used on: the paper's π and the
//! Lagrangian spanning-tree (1-tree) bound need a symmetric closure; on an asymmetric
//! one copath uses the directed form of π and the assignment bound.

pub mod assignment;
pub mod one_tree;
pub mod pi;

pub use assignment::assignment_bound;
pub use one_tree::{OneTree, OneTreeResult};
pub use pi::{pi_bound, pi_bound_directed};

/// The lower bound a branch and bound uses, by option name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LowerBoundKind {
    /// No bound beyond the cost so far (pure depth-first enumeration with cost pruning).
    None,
    /// The paper's π (its directed form on asymmetric closures).
    Pi,
    /// Held–Karp Lagrangian spanning-tree bound with subgradient ascent, warm-started
    /// from the parent's multipliers; the assignment bound on asymmetric closures.
    OneTree,
}

impl LowerBoundKind {
    /// The option name.
    pub fn name(self) -> &'static str {
        match self {
            LowerBoundKind::None => "none",
            LowerBoundKind::Pi => "pi",
            LowerBoundKind::OneTree => "one-tree",
        }
    }
}

impl std::str::FromStr for LowerBoundKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "none" => Ok(LowerBoundKind::None),
            "pi" => Ok(LowerBoundKind::Pi),
            "one-tree" => Ok(LowerBoundKind::OneTree),
            other => Err(format!(
                "unknown lower bound `{other}` (known: none, pi, one-tree)"
            )),
        }
    }
}

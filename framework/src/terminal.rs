//! Terminal indices: positions in the terminal closure, a space of their own.
//!
//! A graph node is a [`NodeId`](crate::NodeId); a *terminal* is an index into the
//! closure's terminal list: `0` the start, `1..=k` the mandatory nodes in the
//! problem's order, `k + 1` the destination (a separate index even when start = dest).
//! The two are different types so that a service order of terminals
//! ([`Solution::Order`](crate::Solution::Order)) cannot be mistaken for one of node ids
//! ([`SolveReport::order`](crate::SolveReport::order)).

use serde::{Deserialize, Serialize};

/// An index into the terminal closure (0 = start, `1..=k` mandatory, `k + 1` = dest).
///
/// # Example
/// ```
/// use copath_framework::Terminal;
/// let t = Terminal::new(3);
/// assert_eq!(t.index(), 3);
/// assert_eq!(Terminal::indices(&[Terminal::new(2), t]), vec![2, 3]);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Terminal(u32);

impl Terminal {
    /// The start terminal.
    pub const START: Terminal = Terminal(0);

    /// The terminal at closure index `i`.
    ///
    /// # Panics
    /// Never for closures copath can build (fewer than 2^32 terminals); an index past
    /// `u32::MAX` saturates, and every closure look-up of it is then out of range.
    pub fn new(i: usize) -> Terminal {
        Terminal(u32::try_from(i).unwrap_or(u32::MAX))
    }

    /// The closure index.
    pub fn index(self) -> usize {
        self.0 as usize
    }

    /// Terminals from closure indices.
    pub fn from_indices(indices: &[usize]) -> Vec<Terminal> {
        indices.iter().map(|&i| Terminal::new(i)).collect()
    }

    /// Closure indices of terminals.
    pub fn indices(terminals: &[Terminal]) -> Vec<usize> {
        terminals.iter().map(|t| t.index()).collect()
    }
}

impl std::fmt::Display for Terminal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "t{}", self.0)
    }
}

//! Cooperative limits on a search: wall time and node budget.

use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

/// Limits a search must respect. Strategies check them cooperatively (every few
/// hundred nodes), so a search may overrun by that much work.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Limits {
    /// Wall-clock budget for closure and search together.
    pub time: Option<Duration>,
    /// Budget of developed tree nodes (or expanded states, for A*).
    pub nodes: Option<u64>,
}

impl Limits {
    /// No limits.
    pub const NONE: Limits = Limits {
        time: None,
        nodes: None,
    };

    /// Starts the clock on these limits.
    pub fn start(self) -> LimitClock {
        LimitClock {
            limits: self,
            started: Instant::now(),
        }
    }
}

/// Why a search stopped before its proof.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StopReason {
    /// The wall-time budget ran out.
    TimeLimit,
    /// The node budget ran out.
    NodeLimit,
    /// The strategy's memory budget ran out (for example the labels of `dp` under
    /// resource constraints).
    MemoryLimit,
}

/// Running limits: [`Limits`] plus the instant they started.
#[derive(Debug, Clone, Copy)]
pub struct LimitClock {
    limits: Limits,
    started: Instant,
}

impl LimitClock {
    /// A clock with no limits.
    pub fn unlimited() -> LimitClock {
        Limits::NONE.start()
    }

    /// The limits.
    pub fn limits(&self) -> Limits {
        self.limits
    }

    /// Time since the clock started.
    pub fn elapsed(&self) -> Duration {
        self.started.elapsed()
    }

    /// Time left, if a time limit is set.
    pub fn remaining(&self) -> Option<Duration> {
        self.limits.time.map(|t| t.saturating_sub(self.elapsed()))
    }

    /// Whether a search that has used `nodes` nodes has exhausted its node budget.
    /// Cheap: strategies call it at every node.
    #[inline]
    pub fn nodes_exhausted(&self, nodes: u64) -> bool {
        self.limits.nodes.is_some_and(|n| nodes >= n)
    }

    /// Whether the time budget is spent. Reads the clock: strategies call it every few
    /// dozen nodes.
    pub fn time_up(&self) -> bool {
        self.limits
            .time
            .is_some_and(|t| self.started.elapsed() >= t)
    }

    /// Whether a search that has used `nodes` nodes must stop now.
    pub fn check(&self, nodes: u64) -> Option<StopReason> {
        if self.limits.nodes.is_some_and(|n| nodes >= n) {
            return Some(StopReason::NodeLimit);
        }
        if self
            .limits
            .time
            .is_some_and(|t| self.started.elapsed() >= t)
        {
            return Some(StopReason::TimeLimit);
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn node_and_time_limits_fire() {
        let c = Limits {
            time: None,
            nodes: Some(10),
        }
        .start();
        assert_eq!(c.check(9), None);
        assert_eq!(c.check(10), Some(StopReason::NodeLimit));
        let c = Limits {
            time: Some(Duration::ZERO),
            nodes: None,
        }
        .start();
        assert_eq!(c.check(0), Some(StopReason::TimeLimit));
        assert_eq!(LimitClock::unlimited().check(u64::MAX), None);
    }
}

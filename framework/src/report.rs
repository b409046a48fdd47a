//! The solve report: one JSON object per instance, identical across strategies.

use serde::{Deserialize, Serialize};

use crate::graph::NodeId;
use crate::limits::StopReason;

/// How a search ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// The reported solution is proven optimal.
    Optimal,
    /// A solution was found but a limit stopped the proof; see `gap`.
    Feasible,
    /// Proven: no path satisfies every constraint.
    Infeasible,
    /// A limit stopped the search before any solution was found.
    Unknown,
}

impl Status {
    /// The lowercase name used in reports.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Optimal => "optimal",
            Status::Feasible => "feasible",
            Status::Infeasible => "infeasible",
            Status::Unknown => "unknown",
        }
    }
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Work statistics of one solve.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Stats {
    /// Developed tree nodes (or expanded planning states, for A*): the paper's unit.
    pub nodes: u64,
    /// Milliseconds spent computing the terminal closure.
    pub closure_ms: f64,
    /// Milliseconds spent in the bounder and the search.
    pub search_ms: f64,
    /// Cost of the bounder's initial order, when a bounder ran.
    pub upper_bound: Option<f64>,
    /// Why the search stopped early, when a limit stopped it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stop_reason: Option<StopReason>,
    /// For strategies that delegate (such as `auto`): the strategy that ran.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub delegate: Option<String>,
}

/// The result of solving one instance, printed as one JSON object.
///
/// `cost`, `lower_bound` and `gap` are `null` when unknown; `order` and `path` are
/// `null` when there is no solution. `gap` is `(cost − lower_bound) / cost` (0 when
/// both are 0).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SolveReport {
    /// The instance, as named on the command line or by the caller.
    pub instance: String,
    /// How the search ended.
    pub status: Status,
    /// Cost of the reported path.
    pub cost: Option<f64>,
    /// Best proven lower bound on the optimum.
    pub lower_bound: Option<f64>,
    /// Relative optimality gap.
    pub gap: Option<f64>,
    /// Service order of the mandatory nodes.
    pub order: Option<Vec<NodeId>>,
    /// The full walk on the original graph, start to dest.
    pub path: Option<Vec<NodeId>>,
    /// Registry name of the strategy.
    pub strategy: String,
    /// Registry name of the bounder (`none` when none ran).
    pub bounder: String,
    /// Work statistics.
    pub stats: Stats,
}

/// Relative gap between an upper bound `cost` and a lower bound `lb`.
pub fn relative_gap(cost: f64, lb: f64) -> f64 {
    let diff = (cost - lb).max(0.0);
    if diff == 0.0 {
        0.0
    } else if cost.abs() < f64::MIN_POSITIVE {
        f64::INFINITY
    } else {
        diff / cost.abs()
    }
}

impl SolveReport {
    /// One-line JSON.
    pub fn to_json_line(&self) -> String {
        serde_json::to_string(self).unwrap_or_else(|e| format!("{{\"error\":\"{e}\"}}"))
    }

    /// A short human-readable summary.
    pub fn to_text(&self) -> String {
        use std::fmt::Write as _;
        let num = |x: Option<f64>| x.map_or_else(|| "-".to_string(), |v| format!("{v}"));
        let list = |v: &Option<Vec<NodeId>>| {
            v.as_ref().map_or_else(
                || "-".to_string(),
                |v| {
                    v.iter()
                        .map(ToString::to_string)
                        .collect::<Vec<_>>()
                        .join(" ")
                },
            )
        };
        let mut s = String::new();
        let _ = writeln!(s, "instance     {}", self.instance);
        let _ = writeln!(s, "status       {}", self.status);
        let _ = writeln!(s, "cost         {}", num(self.cost));
        let _ = writeln!(s, "lower bound  {}", num(self.lower_bound));
        let _ = writeln!(s, "gap          {}", num(self.gap));
        let _ = writeln!(s, "order        {}", list(&self.order));
        let _ = writeln!(s, "path         {}", list(&self.path));
        let _ = writeln!(
            s,
            "strategy     {} (bounder {})",
            self.strategy, self.bounder
        );
        let _ = write!(
            s,
            "stats        {} nodes, closure {:.3} ms, search {:.3} ms",
            self.stats.nodes, self.stats.closure_ms, self.stats.search_ms
        );
        if let Some(r) = self.stats.stop_reason {
            let _ = write!(
                s,
                ", stopped by {}",
                serde_json::to_value(r)
                    .map(|v| v.as_str().unwrap_or("").to_string())
                    .unwrap_or_default()
            );
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_field_names_are_the_contract() {
        let r = SolveReport {
            instance: "a.json".into(),
            status: Status::Optimal,
            cost: Some(118.0),
            lower_bound: Some(118.0),
            gap: Some(0.0),
            order: Some(vec![3, 9, 5]),
            path: Some(vec![0, 2, 3, 9, 4, 5, 7]),
            strategy: "bnb".into(),
            bounder: "local-search".into(),
            stats: Stats {
                nodes: 1423,
                closure_ms: 0.02,
                search_ms: 0.31,
                upper_bound: Some(121.0),
                stop_reason: None,
                delegate: None,
            },
        };
        let v: serde_json::Value = serde_json::from_str(&r.to_json_line()).unwrap();
        let keys: Vec<_> = v.as_object().unwrap().keys().cloned().collect();
        for k in [
            "instance",
            "status",
            "cost",
            "lower_bound",
            "gap",
            "order",
            "path",
            "strategy",
            "bounder",
            "stats",
        ] {
            assert!(keys.contains(&k.to_string()), "missing {k}");
        }
        assert_eq!(v["status"], "optimal");
        let stats: Vec<_> = v["stats"].as_object().unwrap().keys().cloned().collect();
        assert_eq!(stats, ["closure_ms", "nodes", "search_ms", "upper_bound"]);
        let back: SolveReport = serde_json::from_value(v).unwrap();
        assert_eq!(back, r);
    }

    #[test]
    fn gap_is_relative_and_safe_at_zero() {
        assert_eq!(relative_gap(0.0, 0.0), 0.0);
        assert_eq!(relative_gap(10.0, 10.0), 0.0);
        assert!((relative_gap(10.0, 8.0) - 0.2).abs() < 1e-12);
        assert_eq!(relative_gap(10.0, 12.0), 0.0);
    }
}

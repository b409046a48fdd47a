//! The solve report: one JSON object per instance, identical across strategies.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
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
/// both are 0). `order` and `path` hold node ids `0..n`; `names`, `osm_ids` and `ids`
/// (the CSV ids of a CSV graph) say which nodes those are and appear only when the
/// graph has them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SolveReport {
    /// The version of this layout ([`SolveReport::SCHEMA`]): it changes when a field
    /// changes meaning or goes away, not when one is added.
    #[serde(default = "schema_one")]
    pub schema: u32,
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
    /// For strategies that delegate (`auto`): the registry name of the one that ran.
    #[serde(default)]
    pub delegate: Option<String>,
    /// The lower bound the strategy proved with (`one-tree`, `assignment`, `pi`,
    /// `pi-directed`, `none` for bnb; `dp`, `mst`, `lp` for the others), when known.
    #[serde(default)]
    pub lower_bound_kind: Option<String>,
    /// Milliseconds of the whole solve: closure, bounder, search and verification.
    #[serde(default)]
    pub wall_ms: f64,
    /// Names of the nodes of `path` that have one, by node id.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub names: Option<BTreeMap<NodeId, String>>,
    /// The OpenStreetMap id of each node of `path`, in order, for imported maps.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub osm_ids: Option<Vec<Option<i64>>>,
    /// The CSV id of each node of `path`, in order, for a graph read from a CSV edge
    /// list (its own node ids, as the instance and the command line name them).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ids: Option<Vec<String>>,
    /// Work statistics.
    pub stats: Stats,
}

fn schema_one() -> u32 {
    1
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
    /// The version of the report layout this build writes.
    pub const SCHEMA: u32 = 1;

    /// One-line JSON.
    pub fn to_json_line(&self) -> String {
        serde_json::to_string(self).unwrap_or_else(|e| format!("{{\"error\":\"{e}\"}}"))
    }

    /// Where each node of `order` is served along `path`: its position in the walk
    /// (the first visit after the previous service), in service order. `None`
    /// without a solution.
    pub fn served_at(&self) -> Option<Vec<usize>> {
        let (path, order) = (self.path.as_ref()?, self.order.as_ref()?);
        let mut at = Vec::with_capacity(order.len());
        let mut from = 0;
        for m in order {
            let i = from + path[from..].iter().position(|u| u == m)?;
            at.push(i);
            from = i;
        }
        Some(at)
    }

    /// A short human-readable summary: costs rounded to six significant digits, the
    /// gap in percent, the strategy that ran, the time, node names, and where each
    /// mandatory node is served along the path.
    pub fn to_text(&self) -> String {
        use std::fmt::Write as _;
        let num = |x: Option<f64>| x.map_or_else(|| "-".to_string(), round_cost);
        // The CSV id of each path node, by node id.
        let ids: BTreeMap<NodeId, &str> = match (&self.path, &self.ids) {
            (Some(p), Some(ids)) => p
                .iter()
                .copied()
                .zip(ids.iter().map(String::as_str))
                .collect(),
            _ => BTreeMap::new(),
        };
        let node = |u: NodeId| {
            let name = self
                .names
                .as_ref()
                .and_then(|n| n.get(&u))
                .map(String::as_str);
            match (ids.get(&u).copied(), name) {
                (Some(id), Some(name)) if id != name => format!("{u} ({id}: {name})"),
                (Some(label), _) | (None, Some(label)) => format!("{u} ({label})"),
                (None, None) => u.to_string(),
            }
        };
        let list = |v: &Option<Vec<NodeId>>| {
            v.as_ref().map_or_else(
                || "-".to_string(),
                |v| v.iter().map(|&u| node(u)).collect::<Vec<_>>().join(" "),
            )
        };
        let mut s = String::new();
        let _ = writeln!(s, "instance     {}", self.instance);
        let _ = writeln!(s, "status       {}", self.status);
        let _ = writeln!(s, "cost         {}", num(self.cost));
        let kind = self
            .lower_bound_kind
            .as_ref()
            .filter(|_| self.lower_bound.is_some())
            .map_or_else(String::new, |k| format!(" ({k})"));
        let _ = writeln!(s, "lower bound  {}{kind}", num(self.lower_bound));
        let _ = writeln!(
            s,
            "gap          {}",
            self.gap.map_or_else(|| "-".to_string(), percent)
        );
        let ran = match &self.delegate {
            Some(d) => format!("{} -> {d}", self.strategy),
            None => self.strategy.clone(),
        };
        let _ = writeln!(s, "strategy     {ran} (bounder {})", self.bounder);
        let _ = writeln!(s, "order        {}", list(&self.order));
        if let (Some(order), Some(at), Some(path)) = (&self.order, self.served_at(), &self.path)
            && !order.is_empty()
        {
            let last = path.len().saturating_sub(1);
            let served: Vec<String> = order
                .iter()
                .zip(&at)
                .map(|(&u, i)| format!("{} at step {i}/{last}", node(u)))
                .collect();
            let _ = writeln!(s, "served       {}", served.join(", "));
        }
        let _ = writeln!(s, "path         {}", list(&self.path));
        let _ = write!(
            s,
            "time         {} (closure {}, search {}), {} node{}",
            millis(self.wall_ms),
            millis(self.stats.closure_ms),
            millis(self.stats.search_ms),
            self.stats.nodes,
            if self.stats.nodes == 1 { "" } else { "s" }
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

/// A cost for people: six significant digits (at most 12 decimals), no trailing zeros (`169.5`, not
/// `169.50000000000003`); whole numbers above a million in full.
pub fn round_cost(v: f64) -> String {
    if !v.is_finite() {
        return v.to_string();
    }
    let digits = if v == 0.0 {
        1
    } else {
        // Digits before the point (negative below 0.1); |v| <= 1.8e308.
        v.abs().log10().floor() as i64 + 1
    };
    let decimals = (6 - digits).clamp(0, 12) as usize;
    let s = format!("{v:.decimals$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" { "0".into() } else { s }
}

/// A relative gap as a percentage: `0 %`, `1.25 %`, `< 0.01 %`.
fn percent(gap: f64) -> String {
    let p = gap * 100.0;
    if p == 0.0 {
        "0 %".into()
    } else if p < 0.01 {
        "< 0.01 %".into()
    } else {
        format!("{} %", round_cost((p * 100.0).round() / 100.0))
    }
}

/// Milliseconds as `0.42 ms`, `120 ms` or `3.5 s`.
fn millis(ms: f64) -> String {
    if ms >= 1000.0 {
        format!("{} s", round_cost((ms / 10.0).round() / 100.0))
    } else if ms >= 10.0 {
        format!("{} ms", ms.round())
    } else {
        format!("{} ms", round_cost((ms * 100.0).round() / 100.0))
    }
}

/// One run of one solver on one instance: a line of `results.jsonl`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// The instance file.
    pub instance: String,
    /// |M| of the instance.
    pub m: usize,
    /// The solver's label.
    pub solver: String,
    /// The strategy's registry name.
    pub strategy: String,
    /// The lower bound given as `NAME:BOUND`, if any.
    pub lower_bound_kind: Option<String>,
    /// The bounder (`none` for strategies that use none).
    pub bounder: String,
    /// `optimal`, `feasible`, `infeasible`, `unknown` (as in the report), `skipped`
    /// (the strategy cannot take the instance) or `failed` (an error, such as an answer
    /// that failed verification).
    pub status: String,
    /// Cost of the path found.
    pub cost: Option<f64>,
    /// Best proven lower bound.
    pub lower_bound: Option<f64>,
    /// Tree nodes (or states) visited.
    pub nodes: u64,
    /// Wall time of the solve, closure and search, in milliseconds.
    pub time_ms: f64,
    /// Whether a limit (time or nodes) stopped the run: T/O in the table.
    pub timed_out: bool,
    /// Which limit stopped it.
    pub stop_reason: Option<StopReason>,
    /// Why the run was skipped or failed.
    pub error: Option<String>,
}

impl RunRecord {
    /// Whether the run ended with a proof (optimal or infeasible) within the limits.
    pub fn finished(&self) -> bool {
        !self.timed_out && matches!(self.status.as_str(), "optimal" | "infeasible")
    }

    /// Sets the outcome fields from the solve's result: the report's status, cost,
    /// bound, nodes and stop reason; `skipped` for a strategy that cannot take the
    /// instance, `failed` with the message for any other error.
    pub fn set_outcome(&mut self, result: &Result<SolveReport>) {
        match result {
            Ok(r) => {
                self.status = r.status.as_str().to_string();
                self.cost = r.cost;
                self.lower_bound = r.lower_bound;
                self.nodes = r.stats.nodes;
                self.timed_out = r.stats.stop_reason.is_some();
                self.stop_reason = r.stats.stop_reason;
            }
            Err(e @ (Error::Unsupported { .. } | Error::TooLarge { .. })) => {
                self.status = "skipped".into();
                self.error = Some(e.to_string());
            }
            Err(e) => {
                self.status = "failed".into();
                self.error = Some(e.to_string());
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_field_names_are_the_contract() {
        let r = SolveReport {
            schema: SolveReport::SCHEMA,
            instance: "a.json".into(),
            status: Status::Optimal,
            cost: Some(118.0),
            lower_bound: Some(118.0),
            gap: Some(0.0),
            order: Some(vec![3, 9, 5]),
            path: Some(vec![0, 2, 3, 9, 4, 5, 7]),
            strategy: "bnb".into(),
            bounder: "local-search".into(),
            delegate: None,
            lower_bound_kind: Some("one-tree".into()),
            wall_ms: 0.4,
            names: None,
            osm_ids: None,
            ids: None,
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
            "schema",
            "wall_ms",
            "lower_bound_kind",
            "delegate",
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
        assert_eq!(v["schema"], SolveReport::SCHEMA);
        // Absent unless the graph has them.
        assert!(!keys.contains(&"names".to_string()));
        assert!(!keys.contains(&"osm_ids".to_string()));
        assert!(!keys.contains(&"ids".to_string()));
        let stats: Vec<_> = v["stats"].as_object().unwrap().keys().cloned().collect();
        assert_eq!(stats, ["closure_ms", "nodes", "search_ms", "upper_bound"]);
        let back: SolveReport = serde_json::from_value(v).unwrap();
        assert_eq!(back, r);
    }

    #[test]
    fn costs_round_for_people() {
        assert_eq!(round_cost(169.50000000000003), "169.5");
        assert_eq!(round_cost(118.0), "118");
        assert_eq!(round_cost(0.0), "0");
        assert_eq!(round_cost(0.000_123_456_7), "0.000123457");
        assert_eq!(round_cost(-2.5), "-2.5");
        assert_eq!(round_cost(1_234_567.89), "1234568");
        assert_eq!(round_cost(2.0 / 3.0), "0.666667");
        assert_eq!(percent(0.0), "0 %");
        assert_eq!(percent(0.012_345), "1.23 %");
        assert_eq!(percent(0.000_01), "< 0.01 %");
        assert_eq!(millis(0.0123), "0.01 ms");
        assert_eq!(millis(123.4), "123 ms");
        assert_eq!(millis(3456.0), "3.46 s");
    }

    #[test]
    fn served_positions_follow_the_walk() {
        let mut r: SolveReport = serde_json::from_str(
            r#"{"instance":"a","status":"optimal","cost":1.0,"lower_bound":1.0,"gap":0.0,
                "order":[3,1],"path":[0,1,3,2,1,4],"strategy":"dp","bounder":"none",
                "stats":{"nodes":1,"closure_ms":0.0,"search_ms":0.0,"upper_bound":null}}"#,
        )
        .unwrap();
        // 1 is passed before 3 but served after it, at its second visit.
        assert_eq!(r.served_at(), Some(vec![2, 4]));
        assert_eq!(r.schema, 1, "older reports read as schema 1");
        r.names = Some([(3, "school".to_string())].into_iter().collect());
        let t = r.to_text();
        assert!(
            t.contains("served       3 (school) at step 2/5, 1 at step 4/5"),
            "{t}"
        );
        assert!(t.contains("path         0 1 3 (school) 2 1 4"), "{t}");
        // A CSV graph: the CSV ids, and the name where it differs.
        r.ids = Some(["a", "b", "s", "c", "b", "e"].map(String::from).to_vec());
        let t = r.to_text();
        assert!(
            t.contains("path         0 (a) 1 (b) 3 (s: school) 2 (c) 1 (b) 4 (e)"),
            "{t}"
        );
        assert!(t.contains("order        3 (s: school) 1 (b)"), "{t}");
        r.path = None;
        assert_eq!(r.served_at(), None);
    }

    #[test]
    fn gap_is_relative_and_safe_at_zero() {
        assert_eq!(relative_gap(0.0, 0.0), 0.0);
        assert_eq!(relative_gap(10.0, 10.0), 0.0);
        assert!((relative_gap(10.0, 8.0) - 0.2).abs() < 1e-12);
        assert_eq!(relative_gap(10.0, 12.0), 0.0);
    }
}

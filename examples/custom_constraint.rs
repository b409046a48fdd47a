//! A constraint type defined outside copath's crates, written only against the public
//! plugin API: `deadline` says one node must be served by a given time, with time
//! running with cost (no waiting). It carries a resource along the service order — the
//! time elapsed — through copath's resource hook, so `bnb` and `dp` search with it and
//! `milp` honours it through the rows it contributes; the three must agree.
//!
//! ```sh
//! cargo run --release --example custom_constraint
//! ```

use std::path::Path;

use anyhow::{Context, bail, ensure};
use copath::prelude::*;
use copath::{
    Capabilities, Closure, ClosureRows, ConstraintRegistration, InstanceView, Leg, Resource,
    ResourceModel, RowSense, SolutionView, Terminal,
};

/// Node `node` must be served no later than `by` (the cost walked so far).
#[derive(Debug, Clone)]
struct Deadline {
    node: NodeId,
    by: f64,
}

impl Deadline {
    fn from_json(v: &serde_json::Value) -> copath::Result<Box<dyn Constraint>> {
        let node = v
            .get("node")
            .and_then(serde_json::Value::as_u64)
            .and_then(|n| NodeId::try_from(n).ok())
            .ok_or_else(|| Error::invalid("node", "must be a node id"))?;
        let by = v
            .get("by")
            .and_then(serde_json::Value::as_f64)
            .filter(|b| b.is_finite() && *b >= 0.0)
            .ok_or_else(|| Error::invalid("by", "must be a finite time >= 0"))?;
        Ok(Box::new(Deadline { node, by }))
    }
}

/// The resource: the time since the start, at the terminal served last.
#[derive(Debug)]
struct Elapsed {
    /// The deadline's terminal index.
    target: Terminal,
    by: f64,
}

impl ResourceModel for Elapsed {
    type State = f64;

    fn initial(&self) -> Option<f64> {
        Some(0.0)
    }

    fn extend(&self, t: &f64, leg: &Leg) -> Option<f64> {
        let t = t + leg.cost;
        (leg.to != self.target || t <= self.by + 1e-9).then_some(t)
    }

    /// Earlier is never worse.
    fn dominates(&self, a: &f64, b: &f64) -> bool {
        a <= b
    }

    /// While the node is still to be served, its direct leg must make the deadline.
    fn may_complete(&self, t: &f64, at: Terminal, remaining: &[Terminal], c: &Closure) -> bool {
        !remaining.contains(&self.target)
            || t + c.cost(at.index(), self.target.index()) <= self.by + 1e-9
    }

    /// `T_j ≥ T_i + c_ij` on used arcs (big-M), `T_0 = 0`, `T_target ≤ by`.
    fn closure_rows(&self, rows: &mut dyn ClosureRows) -> bool {
        let n = rows.terminal_count();
        let term = Terminal::new;
        let horizon: f64 = (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| rows.cost(term(i), term(j)))
                    .filter(|c| c.is_finite())
                    .fold(0.0, f64::max)
            })
            .sum();
        let t: Vec<_> = (0..n)
            .map(|i| match i {
                0 => rows.add_column(0.0, 0.0),
                _ if term(i) == self.target => rows.add_column(0.0, self.by.min(horizon)),
                _ => rows.add_column(0.0, horizon),
            })
            .collect();
        for i in 0..n {
            for j in 1..n {
                if let Some(x) = rows.arc(term(i), term(j)) {
                    let c = rows.cost(term(i), term(j));
                    let big = horizon + c;
                    // T_i - T_j + M x_ij <= M - c_ij
                    rows.add_row(
                        &[(t[i], 1.0), (t[j], -1.0), (x, big)],
                        RowSense::Le,
                        big - c,
                    );
                }
            }
        }
        true
    }
}

impl Constraint for Deadline {
    fn kind(&self) -> &str {
        "deadline"
    }

    fn to_json(&self) -> serde_json::Value {
        serde_json::json!({"type": "deadline", "node": self.node, "by": self.by})
    }

    fn validate(&self, inst: InstanceView<'_>) -> copath::Result<()> {
        if !inst.graph.contains(self.node) || self.node == inst.start {
            return Err(Error::invalid(
                "node",
                "must be a node of the graph other than the start",
            ));
        }
        Ok(())
    }

    /// The node is served, so it is mandatory.
    fn mandatory_nodes(&self) -> &[NodeId] {
        std::slice::from_ref(&self.node)
    }

    fn requires(&self) -> Capabilities {
        Capabilities::MANDATORY | Capabilities::RESOURCES
    }

    fn resource(&self, terminals: &[NodeId]) -> Option<Box<dyn Resource>> {
        // The dest may be the node; a mandatory terminal comes first in the list.
        let target = terminals
            .iter()
            .skip(1)
            .position(|&u| u == self.node)
            .map(|i| Terminal::new(i + 1))?;
        Some(Box::new(Elapsed {
            target,
            by: self.by,
        }))
    }

    /// Re-checks the finished walk on the original graph.
    fn check(&self, s: &SolutionView<'_>) -> std::result::Result<(), String> {
        let legs = s.leg_costs();
        let served = s.order.iter().position(|&u| u == self.node);
        let served_leg = served.unwrap_or(s.order.len());
        let t: f64 = legs[..=served_leg].iter().sum();
        if t > self.by + 1e-6 * self.by.max(1.0) {
            return Err(format!(
                "node {} served at {t}, after {}",
                self.node, self.by
            ));
        }
        Ok(())
    }
}

copath::inventory::submit! {
    ConstraintRegistration::new(
        "deadline",
        "node `node` is served by time `by` (time = cost walked)",
        Deadline::from_json,
    )
    .with_node_fields(&["node"])
}

fn main() -> anyhow::Result<()> {
    copath::link_plugins();
    let registry = Registry::global()?;
    ensure!(
        registry.constraints().any(|r| r.name == "deadline"),
        "the example's constraint is registered"
    );
    // The bundled town: serve 3, 5 and 6; without a deadline the vehicle serves the
    // school (3) first and reaches 6 last, at 121.2.
    let base = std::fs::read_to_string("examples/instances/town.json")
        .context("run from the repository root")?;
    let mut json: serde_json::Value = serde_json::from_str(&base)?;
    json["constraints"] = serde_json::json!([{"type": "mandatory", "nodes": [5, 6, 3]}]);
    let town = Path::new("examples/instances/town.json");
    let free = Instance::from_json_str(&json.to_string(), town)?;
    // Node 6 must be served by time 95: it is 89.6 from the depot (through 5).
    json["constraints"]
        .as_array_mut()
        .context("constraints")?
        .push(serde_json::json!({"type": "deadline", "node": 6, "by": 95.0}));
    let instance = Instance::from_json_str(&json.to_string(), town)?;

    let ls = registry.build_bounder("local-search", &PluginOptions::new())?;
    let limits = Limits {
        time: Some(std::time::Duration::from_secs(60)),
        nodes: None,
        cancel: None,
    };
    let bnb = registry.build_strategy("bnb", &PluginOptions::new())?;
    let unconstrained = solve(&free, bnb.as_ref(), Some(ls.as_ref()), limits.clone())?;
    println!("{}", unconstrained.to_json_line());
    let mut reports = Vec::new();
    for name in ["bnb", "dp", "milp"] {
        let s = registry.build_strategy(name, &PluginOptions::new())?;
        let r = solve(&instance, s.as_ref(), Some(ls.as_ref()), limits.clone())?;
        println!("{}", r.to_json_line());
        reports.push(r);
    }
    let first = reports[0].cost.context("bnb found a path")?;
    for r in &reports {
        let c = r.cost.context("a path")?;
        if r.status != Status::Optimal || !copath::costs_agree(c, first) {
            bail!("{} says {} {c}, bnb {first}", r.strategy, r.status);
        }
    }
    let order = reports[0].order.clone().context("an order")?;
    ensure!(
        order.last() == Some(&3),
        "the school is served last: {order:?}"
    );
    ensure!(
        unconstrained.cost.is_some_and(|c| c < first),
        "the deadline costs something"
    );
    println!(
        "bnb, dp and milp agree: optimum {first} with the deadline ({} without)",
        unconstrained.cost.unwrap_or(f64::NAN)
    );
    Ok(())
}

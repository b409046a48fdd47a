//! The `capacity` constraint: a vehicle load that stays within its capacity.

use copath_framework::{
    Capabilities, Change, Closure, ClosureRows, Constraint, ConstraintRegistration, Error,
    InstanceView, Leg, NodeId, Resource, ResourceModel, Result, RowSense, SolutionView, Terminal,
    Update,
};

use crate::fields::{Fields, check_time};

/// A load picked up (positive) or delivered (negative) when a node is served.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Demand {
    /// The node.
    pub node: NodeId,
    /// The load change on serving it.
    pub load: f64,
}

/// A vehicle of capacity `capacity` starting with `initial_load`; serving a node with a
/// demand adds its `load` (positive: pickup, negative: delivery), and the load must
/// stay within `[0, capacity]` after every service. Every node with a demand is
/// mandatory; a demand on the destination is applied on arrival there. With
/// `precedence` pairs (pickup before its delivery) this is the single-vehicle
/// pickup-and-delivery path.
///
/// JSON: `{"type": "capacity", "capacity": 10.0, "initial_load": 0.0, "demands":
/// [{"node": 3, "load": 4.0}, {"node": 7, "load": -4.0}]}` (`initial_load` defaults to
/// 0). A negative or non-finite capacity, an initial load outside `[0, capacity]`, a
/// non-finite load, an unknown node, a node with two demands or a demand on the start
/// are input errors.
#[derive(Debug, Clone, PartialEq)]
pub struct Capacity {
    capacity: f64,
    initial_load: f64,
    demands: Vec<Demand>,
    nodes: Vec<NodeId>,
}

/// Slack on load comparisons (sums of the same loads in another order).
fn slack(capacity: f64) -> f64 {
    1e-9 * capacity.abs().max(1.0)
}

impl Capacity {
    /// The constraint.
    ///
    /// # Errors
    /// [`Error::Invalid`] naming the field at fault.
    pub fn new(capacity: f64, initial_load: f64, demands: Vec<Demand>) -> Result<Self> {
        check_time("capacity", capacity, false)?;
        check_time("initial_load", initial_load, false)?;
        if initial_load > capacity {
            return Err(Error::invalid(
                "initial_load",
                format!("{initial_load} exceeds the capacity {capacity}"),
            ));
        }
        let mut nodes = Vec::with_capacity(demands.len());
        for (i, d) in demands.iter().enumerate() {
            if !d.load.is_finite() {
                return Err(Error::invalid(
                    format!("demands[{i}].load"),
                    format!("{} must be finite", d.load),
                ));
            }
            if nodes.contains(&d.node) {
                return Err(Error::invalid(
                    format!("demands[{i}].node"),
                    format!("node {} has two demands", d.node),
                ));
            }
            nodes.push(d.node);
        }
        Ok(Capacity {
            capacity,
            initial_load,
            demands,
            nodes,
        })
    }

    /// Builds from the JSON object.
    ///
    /// # Errors
    /// [`Error::Invalid`] naming the field at fault.
    pub fn from_json(value: &serde_json::Value) -> Result<Box<dyn Constraint>> {
        crate::deny_unknown_fields(value, &["capacity", "initial_load", "demands"])?;
        let top = Fields::new(value, "")?;
        let capacity = top.required_number("capacity")?;
        let initial_load = top.number("initial_load")?.unwrap_or(0.0);
        let list = top.array("demands")?;
        let mut demands = Vec::with_capacity(list.len());
        for (i, d) in list.iter().enumerate() {
            let f = Fields::new(d, &format!("demands[{i}]"))?;
            f.deny_unknown(&["node", "load"])?;
            demands.push(Demand {
                node: f.node("node")?,
                load: f.required_number("load")?,
            });
        }
        Ok(Box::new(Capacity::new(capacity, initial_load, demands)?))
    }

    fn demand_of(&self, u: NodeId) -> f64 {
        self.demands
            .iter()
            .find(|d| d.node == u)
            .map_or(0.0, |d| d.load)
    }
}

/// The compiled resource: the demand of each terminal.
#[derive(Debug, Clone)]
struct Load {
    capacity: f64,
    initial: f64,
    /// Per terminal index.
    demand: Vec<f64>,
}

impl Load {
    fn within(&self, load: f64) -> bool {
        let s = slack(self.capacity);
        load >= -s && load <= self.capacity + s
    }
}

impl ResourceModel for Load {
    /// The load after the terminal served last.
    type State = f64;

    fn initial(&self) -> Option<f64> {
        Some(self.initial)
    }

    fn extend(&self, load: &f64, leg: &Leg) -> Option<f64> {
        let next = load + self.demand.get(leg.to.index()).copied().unwrap_or(0.0);
        self.within(next).then_some(next)
    }

    /// The load after a set of services does not depend on their order: states of the
    /// same served set are equal, and only an equal load is as good.
    fn dominates(&self, a: &f64, b: &f64) -> bool {
        (a - b).abs() <= slack(self.capacity)
    }

    /// The final load (after every remaining service and the destination's) must be
    /// within the capacity.
    fn may_complete(&self, load: &f64, _at: Terminal, remaining: &[Terminal], c: &Closure) -> bool {
        let d = |i: usize| self.demand.get(i).copied().unwrap_or(0.0);
        let end = remaining.iter().map(|r| d(r.index())).sum::<f64>() + d(c.dest_index());
        self.within(load + end)
    }

    /// Load columns `L_i ∈ [0, capacity]` (the start's fixed at the initial load) with
    /// `L_j = L_i + q_j` when `x_ij = 1`, as two big-M rows with `M = capacity + |q_j|`.
    fn closure_rows(&self, rows: &mut dyn ClosureRows) -> bool {
        let t = rows.terminal_count();
        let cols: Vec<_> = (0..t)
            .map(|i| {
                if i == 0 {
                    rows.add_column(self.initial, self.initial)
                } else {
                    rows.add_column(0.0, self.capacity)
                }
            })
            .collect();
        for i in 0..t {
            for j in 1..t {
                let Some(x) = rows.arc(Terminal::new(i), Terminal::new(j)) else {
                    continue;
                };
                let q = self.demand.get(j).copied().unwrap_or(0.0);
                let big = self.capacity + q.abs();
                // L_j - L_i + M x_ij <= M + q_j  and  L_i - L_j + M x_ij <= M - q_j
                rows.add_row(
                    &[(cols[j], 1.0), (cols[i], -1.0), (x, big)],
                    RowSense::Le,
                    big + q,
                );
                rows.add_row(
                    &[(cols[i], 1.0), (cols[j], -1.0), (x, big)],
                    RowSense::Le,
                    big - q,
                );
            }
        }
        true
    }
}

impl Constraint for Capacity {
    fn kind(&self) -> &str {
        "capacity"
    }

    fn update(&self, change: &Change<'_>) -> Result<Update> {
        let keep = |gone: &[NodeId], initial: f64, extra: Vec<Demand>| {
            let mut demands: Vec<Demand> = self
                .demands
                .iter()
                .copied()
                .filter(|d| !gone.contains(&d.node))
                .collect();
            demands.extend(extra);
            Capacity::new(self.capacity, initial, demands)
        };
        match change {
            Change::Driven { served, .. } => {
                let mut load = self.initial_load;
                for &u in *served {
                    load += self.demand_of(u);
                    let eps = slack(self.capacity);
                    if load < -eps || load > self.capacity + eps {
                        return Err(Error::invalid(
                            "advance",
                            format!(
                                "serving node {u} leaves a load of {load}, outside [0, {}]",
                                self.capacity
                            ),
                        ));
                    }
                }
                let load = load.clamp(0.0, self.capacity);
                Ok(Update::Replaced(Box::new(keep(served, load, Vec::new())?)))
            }
            Change::Removed(nodes) => Ok(Update::Replaced(Box::new(keep(
                nodes,
                self.initial_load,
                Vec::new(),
            )?))),
            Change::Added { nodes, fields } => {
                let Some(list) = fields.get("demands") else {
                    return Ok(Update::Unchanged);
                };
                let list = list
                    .as_array()
                    .ok_or_else(|| Error::invalid("demands", "must be a list"))?;
                let mut demands = Vec::with_capacity(list.len());
                for (i, d) in list.iter().enumerate() {
                    let f = Fields::new(d, &format!("demands[{i}]"))?;
                    f.deny_unknown(&["node", "load"])?;
                    let node = f.node("node")?;
                    if !nodes.contains(&node) {
                        return Err(Error::invalid(
                            format!("demands[{i}].node"),
                            format!("node {node} is not among the added nodes {nodes:?}"),
                        ));
                    }
                    demands.push(Demand {
                        node,
                        load: f.required_number("load")?,
                    });
                }
                Ok(Update::Took {
                    constraint: Box::new(keep(&[], self.initial_load, demands)?),
                    fields: vec!["demands".to_string()],
                })
            }
            Change::Budget { .. } => Ok(Update::Unchanged),
        }
    }

    fn to_json(&self) -> serde_json::Value {
        let demands: Vec<serde_json::Value> = self
            .demands
            .iter()
            .map(|d| serde_json::json!({"node": d.node, "load": d.load}))
            .collect();
        serde_json::json!({
            "type": "capacity",
            "capacity": self.capacity,
            "initial_load": self.initial_load,
            "demands": demands,
        })
    }

    fn validate(&self, instance: InstanceView<'_>) -> Result<()> {
        let nodes = self.demands.iter().map(|d| d.node);
        crate::check_served_entries("demands", nodes, instance, "initial_load")
    }

    fn mandatory_nodes(&self) -> &[NodeId] {
        &self.nodes
    }

    fn requires(&self) -> Capabilities {
        Capabilities::MANDATORY | Capabilities::RESOURCES
    }

    fn resource(&self, terminals: &[NodeId]) -> Option<Box<dyn Resource>> {
        let demand = terminals
            .iter()
            .enumerate()
            .map(|(i, &u)| if i == 0 { 0.0 } else { self.demand_of(u) })
            .collect();
        Some(Box::new(Load {
            capacity: self.capacity,
            initial: self.initial_load,
            demand,
        }))
    }

    fn check(&self, s: &SolutionView<'_>) -> std::result::Result<(), String> {
        let tol = 1e-6 * self.capacity.abs().max(1.0);
        let mut load = self.initial_load;
        let dest = *s.path.last().ok_or("the path is empty")?;
        for u in s.order.iter().copied().chain(std::iter::once(dest)) {
            load += self.demand_of(u);
            if load < -tol || load > self.capacity + tol {
                return Err(format!(
                    "the load is {load} after serving node {u}, outside [0, {}]",
                    self.capacity
                ));
            }
        }
        Ok(())
    }
}

copath_framework::inventory::submit! {
    ConstraintRegistration::new(
        "capacity",
        "serving a node adds its load (pickup > 0, delivery < 0); the load stays within [0, capacity]",
        Capacity::from_json,
    )
    .with_node_fields(&["demands[].node"])
}

//! The `Constraint` plugin kind: a requirement on the path.

use std::fmt::Debug;

use dyn_clone::DynClone;

use crate::error::Result;
use crate::graph::{Graph, NodeId};
use crate::resource::Resource;

/// What a strategy must be able to do to honour a constraint, as a small bit set.
///
/// The pipeline refuses to run a strategy on an instance holding a constraint whose
/// [`Constraint::requires`] is not within the strategy's
/// [`SearchStrategy::capabilities`](crate::SearchStrategy::capabilities), with an
/// [`Error::Unsupported`](crate::Error::Unsupported) that names both.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct Capabilities(u32);

impl Capabilities {
    /// Nothing beyond the graph: restrictions are applied by the pipeline for everyone.
    pub const NONE: Capabilities = Capabilities(0);
    /// Serves a set of mandatory terminals.
    pub const MANDATORY: Capabilities = Capabilities(1);
    /// Respects precedence pairs between served nodes ([`OrderRules::precedence`]).
    pub const PRECEDENCE: Capabilities = Capabilities(1 << 1);
    /// Carries resource states along the service order ([`Constraint::resource`]).
    pub const RESOURCES: Capabilities = Capabilities(1 << 2);

    const NAMES: [(Capabilities, &'static str); 3] = [
        (Capabilities::MANDATORY, "mandatory nodes"),
        (Capabilities::PRECEDENCE, "precedence"),
        (
            Capabilities::RESOURCES,
            "resource constraints (time windows, loads, …)",
        ),
    ];

    /// The union of two sets.
    #[must_use]
    pub const fn with(self, other: Capabilities) -> Capabilities {
        Capabilities(self.0 | other.0)
    }

    /// True when every capability of `other` is in `self`.
    pub const fn contains(self, other: Capabilities) -> bool {
        self.0 & other.0 == other.0
    }

    /// Human names of the capabilities in `self` but not in `have`.
    pub fn missing_from(self, have: Capabilities) -> Vec<&'static str> {
        Capabilities::NAMES
            .iter()
            .filter(|(c, _)| self.contains(*c) && !have.contains(*c))
            .map(|(_, n)| *n)
            .collect()
    }
}

impl std::ops::BitOr for Capabilities {
    type Output = Capabilities;
    fn bitor(self, rhs: Capabilities) -> Capabilities {
        self.with(rhs)
    }
}

/// Graph restrictions contributed by constraints: the closure and every strategy work
/// on the graph without these nodes and arcs.
#[derive(Debug, Clone, Default)]
pub struct Restriction {
    /// Nodes the path may not use, as a flag per node (empty: none).
    pub forbidden_nodes: Vec<bool>,
    /// Arcs the path may not use. An undirected edge is forbidden by listing both arcs.
    pub forbidden_arcs: Vec<(NodeId, NodeId)>,
}

impl Restriction {
    /// True when nothing is restricted.
    pub fn is_empty(&self) -> bool {
        !self.forbidden_nodes.iter().any(|&b| b) && self.forbidden_arcs.is_empty()
    }

    /// Forbids node `u` in a graph of `n` nodes.
    pub fn forbid_node(&mut self, n: usize, u: NodeId) {
        if self.forbidden_nodes.len() < n {
            self.forbidden_nodes.resize(n, false);
        }
        self.forbidden_nodes[u as usize] = true;
    }

    /// True when node `u` is forbidden.
    pub fn is_node_forbidden(&self, u: NodeId) -> bool {
        self.forbidden_nodes
            .get(u as usize)
            .copied()
            .unwrap_or(false)
    }
}

/// Rules on the service order contributed by constraints.
#[derive(Debug, Clone, Default)]
pub struct OrderRules {
    /// `(a, b)`: node `a` is served before node `b`.
    pub precedence: Vec<(NodeId, NodeId)>,
    /// Total cost must not exceed this (the tightest of all budgets). Every strategy
    /// honours it: the pipeline enforces it on every answer, and `bnb` prunes with it.
    pub budget: Option<f64>,
}

impl OrderRules {
    /// Tightens the budget to `b` if it is lower than the current one.
    pub fn tighten_budget(&mut self, b: f64) {
        self.budget = Some(self.budget.map_or(b, |old| old.min(b)));
    }
}

/// What the framework knows of an instance while validating a constraint.
#[derive(Debug, Clone, Copy)]
pub struct InstanceView<'a> {
    /// The original graph.
    pub graph: &'a Graph,
    /// Start node.
    pub start: NodeId,
    /// Destination node.
    pub dest: NodeId,
}

/// A finished solution, as [`Constraint::check`] sees it.
#[derive(Debug, Clone, Copy)]
pub struct SolutionView<'a> {
    /// The original graph (before restrictions).
    pub graph: &'a Graph,
    /// The full walk, start to dest.
    pub path: &'a [NodeId],
    /// The service order of the mandatory nodes.
    pub order: &'a [NodeId],
    /// For each entry of `order`, the position in `path` where it is served.
    pub served_at: &'a [usize],
    /// The walk's cost.
    pub cost: f64,
}

/// A requirement on the path: mandatory nodes first, and the kinds that follow
/// (forbidden nodes or edges, precedence, budget, time windows, loads, …).
///
/// Only [`Constraint::kind`] and [`Constraint::to_json`] are required; every capability
/// has a default that contributes nothing, so a new constraint type implements what it
/// needs. What a constraint contributes is a small typed value: mandatory nodes, a
/// [`Restriction`], [`OrderRules`], or a [`Resource`] carried along the service order.
/// [`Constraint::requires`] must name every capability a strategy needs to honour it,
/// so that strategies that cannot refuse the instance instead of ignoring it.
pub trait Constraint: Send + Sync + Debug + DynClone {
    /// The registry name of this constraint's type (the JSON `type`).
    fn kind(&self) -> &str;

    /// The constraint in the instance JSON syntax, `type` field included.
    fn to_json(&self) -> serde_json::Value;

    /// Checks the constraint against the instance; called once when loading.
    ///
    /// # Errors
    /// [`Error::Invalid`](crate::Error::Invalid) naming the offending field or node.
    fn validate(&self, _instance: InstanceView<'_>) -> Result<()> {
        Ok(())
    }

    /// Nodes that the path must serve (they join the instance's mandatory set).
    fn mandatory_nodes(&self) -> &[NodeId] {
        &[]
    }

    /// Adds forbidden nodes and arcs.
    fn restrict(&self, _graph: &Graph, _restriction: &mut Restriction) {}

    /// Adds precedence pairs or a budget.
    fn order_rules(&self, _rules: &mut OrderRules) {}

    /// The resource this constraint carries along the service order, compiled for the
    /// problem's `terminals` (closure order: start, the mandatory nodes, dest; see
    /// [`Terminal`](crate::Terminal)), or `None` (the default) for constraints that
    /// carry none. A constraint returning one must include
    /// [`Capabilities::RESOURCES`] in [`Constraint::requires`].
    fn resource(&self, _terminals: &[NodeId]) -> Option<Box<dyn Resource>> {
        None
    }

    /// What a strategy needs to honour this constraint.
    fn requires(&self) -> Capabilities {
        if self.mandatory_nodes().is_empty() {
            Capabilities::NONE
        } else {
            Capabilities::MANDATORY
        }
    }

    /// Node feature channels for learned models (one value per node), if any.
    fn node_features(&self, _graph: &Graph) -> Vec<Vec<f32>> {
        Vec::new()
    }

    /// Checks a finished solution on the original graph.
    ///
    /// # Errors
    /// A message saying which requirement the solution violates.
    fn check(&self, _solution: &SolutionView<'_>) -> std::result::Result<(), String> {
        Ok(())
    }

    /// This constraint after a change of a mission ([`crate::mission`]): the vehicle
    /// drove part of the way, tasks were removed or added, the budget changed. The
    /// result applies from the vehicle's new position on, so that a fresh solve of
    /// the mission's instance is the re-plan.
    ///
    /// The default keeps the constraint through additions and budget changes, and
    /// through removals of nodes it does not name, and refuses the rest: a type that
    /// carries state along the way (a clock, a load, a budget) must say how it
    /// advances.
    ///
    /// # Errors
    /// [`Error::Invalid`](crate::Error::Invalid) when the change cannot be carried (the
    /// type cannot advance, or the driven part violates it).
    fn update(&self, change: &Change<'_>) -> Result<Update> {
        match change {
            Change::Added { .. } | Change::Budget { .. } => Ok(Update::Unchanged),
            Change::Removed(nodes) if !self.mandatory_nodes().iter().any(|m| nodes.contains(m)) => {
                Ok(Update::Unchanged)
            }
            _ => Err(crate::Error::invalid(
                format!("constraint {}", self.kind()),
                format!("cannot be carried through a mission's {}", change.name()),
            )),
        }
    }
}

/// A change of a mission, as [`Constraint::update`] sees it.
#[derive(Debug, Clone, Copy)]
pub enum Change<'a> {
    /// The vehicle drove `walk` (from its old position to its new one, both included)
    /// on `graph`, serving `served` at positions `served_at` of the walk, at a cost of
    /// `cost`.
    Driven {
        /// The graph the walk was driven on (the mission's graph at that time).
        graph: &'a Graph,
        /// The walk.
        walk: &'a [NodeId],
        /// The nodes served on the way, in order.
        served: &'a [NodeId],
        /// For each served node, its position in `walk`.
        served_at: &'a [usize],
        /// The walk's cost.
        cost: f64,
    },
    /// Tasks cancelled: the nodes no longer need service.
    Removed(&'a [NodeId]),
    /// Tasks added at `nodes`, with the `add` event's other fields (`windows`,
    /// `demands`, …) for the constraint types that take them.
    Added {
        /// The new mandatory nodes.
        nodes: &'a [NodeId],
        /// The event object.
        fields: &'a serde_json::Map<String, serde_json::Value>,
    },
    /// The mission's budget changed: `remaining` is what the rest of the way may cost.
    Budget {
        /// The budget from the vehicle's position on.
        remaining: f64,
    },
}

impl Change<'_> {
    /// The event's name, for messages.
    pub fn name(&self) -> &'static str {
        match self {
            Change::Driven { .. } => "advance",
            Change::Removed(_) => "remove",
            Change::Added { .. } => "add",
            Change::Budget { .. } => "budget",
        }
    }
}

/// What [`Constraint::update`] made of a constraint.
#[derive(Debug)]
pub enum Update {
    /// It applies as it is.
    Unchanged,
    /// It becomes this one.
    Replaced(Box<dyn Constraint>),
    /// Nothing is left of it (every node it constrained was served or removed).
    Dropped,
    /// For [`Change::Added`] and [`Change::Budget`]: it took the change (the named
    /// fields of the event, or the budget) and becomes this one.
    Took {
        /// The constraint with the change.
        constraint: Box<dyn Constraint>,
        /// The event fields it took (empty for a budget).
        fields: Vec<String>,
    },
}

impl SolutionView<'_> {
    /// The cost of each leg of the walk on the original graph: start → the first
    /// service, between consecutive services, and the last service → dest
    /// (`order.len() + 1` legs). A step that is not an arc costs +∞ (verification
    /// reports such a walk before any constraint sees it).
    ///
    /// What a resource constraint's [`Constraint::check`] simulates its resource over.
    pub fn leg_costs(&self) -> Vec<f64> {
        let step = |w: &[NodeId]| self.graph.arc_cost(w[0], w[1]).unwrap_or(f64::INFINITY);
        let mut cuts: Vec<usize> = Vec::with_capacity(self.served_at.len() + 2);
        cuts.push(0);
        cuts.extend_from_slice(self.served_at);
        cuts.push(self.path.len().saturating_sub(1));
        cuts.windows(2)
            .map(|c| {
                let (a, b) = (c[0], c[1].max(c[0]));
                self.path
                    .get(a..=b)
                    .map_or(f64::INFINITY, |seg| seg.windows(2).map(step).sum())
            })
            .collect()
    }
}

dyn_clone::clone_trait_object!(Constraint);

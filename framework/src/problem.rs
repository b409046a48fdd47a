//! The compiled form of an instance that strategies search.

use std::sync::Arc;

use crate::constraint::{Capabilities, Constraint, OrderRules, Restriction};
use crate::graph::{Graph, NodeId};
use crate::instance::Instance;

/// An instance with its constraints applied: the restricted graph, the distinct
/// mandatory nodes, and the order rules.
#[derive(Debug, Clone)]
pub struct Problem {
    /// Display name of the instance.
    pub name: String,
    /// The graph as loaded.
    pub original: Arc<Graph>,
    /// The graph without forbidden nodes and arcs (the same `Arc` when none).
    pub graph: Arc<Graph>,
    /// Start node.
    pub start: NodeId,
    /// Destination node.
    pub dest: NodeId,
    /// Distinct mandatory nodes other than start and dest, in the order the
    /// constraints list them (start and dest are served by any path).
    pub mandatory: Vec<NodeId>,
    /// Precedence pairs and budget.
    pub rules: OrderRules,
    /// For each terminal index (0 = start, `1..=k` mandatory, `k + 1` = dest): the
    /// terminal indices that must be served before it, from [`OrderRules::precedence`].
    pub predecessors: Vec<Vec<usize>>,
    /// Union of what the constraints require of a strategy.
    pub requires: Capabilities,
    /// The constraints, for checks and custom hooks.
    pub constraints: Vec<Box<dyn Constraint>>,
}

impl Problem {
    /// Applies the constraints of `instance`.
    pub fn new(instance: &Instance) -> Problem {
        let g = &instance.graph;
        let mut restriction = Restriction::default();
        let mut rules = OrderRules::default();
        let mut requires = Capabilities::NONE;
        let mut seen = vec![false; g.node_count()];
        seen[instance.start as usize] = true;
        seen[instance.dest as usize] = true;
        let mut mandatory = Vec::new();
        for c in &instance.constraints {
            for &m in c.mandatory_nodes() {
                if !std::mem::replace(&mut seen[m as usize], true) {
                    mandatory.push(m);
                }
            }
            c.restrict(g, &mut restriction);
            c.order_rules(&mut rules);
            requires = requires | c.requires();
        }
        let mut terminal_of = std::collections::HashMap::new();
        for (i, &m) in mandatory.iter().enumerate() {
            terminal_of.insert(m, i + 1);
        }
        let mut predecessors = vec![Vec::new(); mandatory.len() + 2];
        for &(a, b) in &rules.precedence {
            // Constraints make both ends mandatory; pairs naming anything else are
            // rejected on load.
            if let (Some(&ta), Some(&tb)) = (terminal_of.get(&a), terminal_of.get(&b)) {
                if !predecessors[tb].contains(&ta) {
                    predecessors[tb].push(ta);
                }
            }
        }
        let graph = if restriction.is_empty() {
            Arc::clone(g)
        } else {
            let arcs: std::collections::HashSet<(NodeId, NodeId)> =
                restriction.forbidden_arcs.iter().copied().collect();
            Arc::new(g.restricted(&restriction.forbidden_nodes, |u, v| arcs.contains(&(u, v))))
        };
        Problem {
            name: instance.name.clone(),
            original: Arc::clone(g),
            graph,
            start: instance.start,
            dest: instance.dest,
            mandatory,
            rules,
            predecessors,
            requires,
            constraints: instance.constraints.clone(),
        }
    }

    /// Whether a service order of mandatory terminal indices respects every precedence
    /// pair.
    pub fn respects_precedence(&self, order: &[usize]) -> bool {
        let mut served = vec![false; self.predecessors.len()];
        for &i in order {
            if self.predecessors[i].iter().any(|&p| !served[p]) {
                return false;
            }
            served[i] = true;
        }
        true
    }

    /// The terminals in closure order: start, the mandatory nodes, dest.
    pub fn terminals(&self) -> Vec<NodeId> {
        let mut t = Vec::with_capacity(self.mandatory.len() + 2);
        t.push(self.start);
        t.extend_from_slice(&self.mandatory);
        t.push(self.dest);
        t
    }
}

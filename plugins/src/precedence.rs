//! The `precedence` constraint: some mandatory nodes are served before others.

use copath_framework::{
    Capabilities, Change, Constraint, ConstraintRegistration, Error, InstanceView, NodeId,
    OrderRules, Result, SolutionView, Update,
};

/// Pairs `(a, b)`: node `a` is served before node `b` in the service order. Both become
/// mandatory. Passing through `b` on the way to `a` is a visit, not a service (the README's "Report JSON": the service order).
///
/// JSON: `{"type": "precedence", "pairs": [[3, 5], [5, 9]]}`. A pair naming the start or
/// the destination, or a node twice, is an input error; a cycle of pairs makes the
/// instance infeasible.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Precedence {
    pairs: Vec<(NodeId, NodeId)>,
    nodes: Vec<NodeId>,
}

impl Precedence {
    /// The constraint for `pairs`.
    pub fn new(pairs: Vec<(NodeId, NodeId)>) -> Self {
        let mut nodes = Vec::new();
        for &(a, b) in &pairs {
            for u in [a, b] {
                if !nodes.contains(&u) {
                    nodes.push(u);
                }
            }
        }
        Precedence { pairs, nodes }
    }

    /// Builds from the JSON object.
    ///
    /// # Errors
    /// [`Error::Invalid`] when `pairs` is missing or not a list of `[a, b]` node pairs.
    pub fn from_json(value: &serde_json::Value) -> Result<Box<dyn Constraint>> {
        crate::deny_unknown_fields(value, &["pairs"])?;
        Ok(Box::new(Precedence::new(crate::parse_pair_list(
            value, "pairs",
        )?)))
    }
}

impl Constraint for Precedence {
    fn kind(&self) -> &str {
        "precedence"
    }

    fn update(&self, change: &Change<'_>) -> Result<Update> {
        let gone: &[NodeId] = match change {
            Change::Driven { served, .. } => {
                for (i, &b) in served.iter().enumerate() {
                    if let Some(&(a, _)) = self
                        .pairs
                        .iter()
                        .find(|&&(a, bb)| bb == b && !served[..i].contains(&a))
                    {
                        return Err(Error::invalid(
                            "advance",
                            format!("the walk serves node {b} before node {a} (precedence)"),
                        ));
                    }
                }
                served
            }
            Change::Removed(nodes) => nodes,
            Change::Added { .. } | Change::Budget { .. } => return Ok(Update::Unchanged),
        };
        let pairs: Vec<(NodeId, NodeId)> = self
            .pairs
            .iter()
            .copied()
            .filter(|(a, b)| !gone.contains(a) && !gone.contains(b))
            .collect();
        Ok(if pairs.is_empty() {
            Update::Dropped
        } else {
            Update::Replaced(Box::new(Precedence::new(pairs)))
        })
    }

    fn to_json(&self) -> serde_json::Value {
        let pairs: Vec<[NodeId; 2]> = self.pairs.iter().map(|&(a, b)| [a, b]).collect();
        serde_json::json!({"type": "precedence", "pairs": pairs})
    }

    fn validate(&self, instance: InstanceView<'_>) -> Result<()> {
        for (i, &(a, b)) in self.pairs.iter().enumerate() {
            for (j, u) in [a, b].into_iter().enumerate() {
                crate::check_node(|| format!("pairs[{i}][{j}]"), u, instance, true)?;
            }
            if a == b {
                return Err(Error::invalid(
                    format!("pairs[{i}]"),
                    format!("node {a} cannot precede itself"),
                ));
            }
        }
        Ok(())
    }

    fn mandatory_nodes(&self) -> &[NodeId] {
        &self.nodes
    }

    fn order_rules(&self, rules: &mut OrderRules) {
        rules.precedence.extend_from_slice(&self.pairs);
    }

    fn requires(&self) -> Capabilities {
        Capabilities::MANDATORY | Capabilities::PRECEDENCE
    }

    fn check(&self, s: &SolutionView<'_>) -> std::result::Result<(), String> {
        let pos = |u: NodeId| s.order.iter().position(|&x| x == u);
        for &(a, b) in &self.pairs {
            match (pos(a), pos(b)) {
                (Some(pa), Some(pb)) if pa < pb => {}
                _ => return Err(format!("node {a} is not served before node {b}")),
            }
        }
        Ok(())
    }
}

copath_framework::inventory::submit! {
    ConstraintRegistration::new(
        "precedence",
        "pairs [a, b]: a is served before b (both mandatory)",
        Precedence::from_json,
    )
    .with_node_fields(&["pairs[][]"])
}

//! The `ordered` constraint: a sequence of nodes served in the given order.

use copath_framework::{
    Capabilities, Change, Constraint, ConstraintRegistration, Error, InstanceView, NodeId,
    OrderRules, Result, SolutionView, Update,
};

/// The listed nodes are mandatory and are served in this order (other mandatory nodes
/// may be served in between). Equivalent to precedence pairs between consecutive
/// entries, and honoured by the same strategies.
///
/// JSON: `{"type": "ordered", "nodes": [3, 9, 5]}`. A node listed twice, the start or
/// the destination is an input error.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Ordered {
    nodes: Vec<NodeId>,
}

impl Ordered {
    /// The constraint for `nodes`, in service order.
    pub fn new(nodes: Vec<NodeId>) -> Self {
        Ordered { nodes }
    }

    /// Builds from the JSON object.
    ///
    /// # Errors
    /// [`Error::Invalid`] when `nodes` is missing or holds something other than ids.
    pub fn from_json(value: &serde_json::Value) -> Result<Box<dyn Constraint>> {
        crate::deny_unknown_fields(value, &["nodes"])?;
        Ok(Box::new(Ordered::new(crate::parse_node_list(
            value, "nodes",
        )?)))
    }
}

impl Constraint for Ordered {
    fn kind(&self) -> &str {
        "ordered"
    }

    fn update(&self, change: &Change<'_>) -> Result<Update> {
        let gone: &[NodeId] = match change {
            Change::Driven { served, .. } => {
                let mine: Vec<NodeId> = served
                    .iter()
                    .copied()
                    .filter(|u| self.nodes.contains(u))
                    .collect();
                if self.nodes[..mine.len()] != mine[..] {
                    return Err(Error::invalid(
                        "advance",
                        format!(
                            "the walk serves {mine:?} out of the order {:?} (ordered)",
                            self.nodes
                        ),
                    ));
                }
                served
            }
            Change::Removed(nodes) => nodes,
            Change::Added { .. } | Change::Budget { .. } => return Ok(Update::Unchanged),
        };
        Ok(
            crate::without(&self.nodes, gone).map_or(Update::Dropped, |nodes| {
                Update::Replaced(Box::new(Ordered::new(nodes)))
            }),
        )
    }

    fn to_json(&self) -> serde_json::Value {
        serde_json::json!({"type": "ordered", "nodes": self.nodes})
    }

    fn validate(&self, instance: InstanceView<'_>) -> Result<()> {
        for (i, &u) in self.nodes.iter().enumerate() {
            crate::check_node(|| format!("nodes[{i}]"), u, instance, true)?;
            if self.nodes[..i].contains(&u) {
                return Err(Error::invalid(
                    format!("nodes[{i}]"),
                    format!("node {u} is listed twice"),
                ));
            }
        }
        Ok(())
    }

    fn mandatory_nodes(&self) -> &[NodeId] {
        &self.nodes
    }

    fn order_rules(&self, rules: &mut OrderRules) {
        rules
            .precedence
            .extend(self.nodes.windows(2).map(|w| (w[0], w[1])));
    }

    fn requires(&self) -> Capabilities {
        Capabilities::MANDATORY | Capabilities::PRECEDENCE
    }

    fn check(&self, s: &SolutionView<'_>) -> std::result::Result<(), String> {
        let served: Vec<NodeId> = s
            .order
            .iter()
            .copied()
            .filter(|u| self.nodes.contains(u))
            .collect();
        if served == self.nodes {
            Ok(())
        } else {
            Err(format!(
                "the nodes {:?} are served as {served:?}",
                self.nodes
            ))
        }
    }
}

copath_framework::inventory::submit! {
    ConstraintRegistration::new(
        "ordered",
        "the listed nodes are served in this order (others may come in between)",
        Ordered::from_json,
    )
    .with_node_fields(&["nodes[]"])
}

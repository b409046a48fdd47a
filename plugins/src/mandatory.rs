//! The `mandatory` constraint: the path serves every node of a set M, in any order.

use copath_framework::{
    Change, Constraint, ConstraintRegistration, InstanceView, NodeId, Result, SolutionView, Update,
};

/// The path must pass through every node of `nodes`, in any order.
///
/// Duplicates and members equal to start or dest are tolerated (the latter are served by
/// every path); out-of-range nodes are rejected when the instance is loaded.
///
/// JSON: `{"type": "mandatory", "nodes": [3, 5, 9]}`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MandatoryNodes {
    nodes: Vec<NodeId>,
}

impl MandatoryNodes {
    /// The constraint for `nodes`.
    pub fn new(nodes: Vec<NodeId>) -> Self {
        MandatoryNodes { nodes }
    }

    /// Builds from the JSON object.
    ///
    /// # Errors
    /// `Error::Invalid` when `nodes` is missing or holds something other than ids.
    pub fn from_json(value: &serde_json::Value) -> Result<Box<dyn Constraint>> {
        crate::deny_unknown_fields(value, &["nodes"])?;
        Ok(Box::new(MandatoryNodes::new(crate::parse_node_list(
            value, "nodes",
        )?)))
    }
}

impl Constraint for MandatoryNodes {
    fn kind(&self) -> &str {
        "mandatory"
    }

    fn update(&self, change: &Change<'_>) -> Result<Update> {
        let gone: &[NodeId] = match change {
            Change::Driven { served, .. } => served,
            Change::Removed(nodes) => nodes,
            Change::Added { .. } | Change::Budget { .. } => return Ok(Update::Unchanged),
        };
        Ok(
            crate::without(&self.nodes, gone).map_or(Update::Dropped, |nodes| {
                Update::Replaced(Box::new(MandatoryNodes::new(nodes)))
            }),
        )
    }

    fn to_json(&self) -> serde_json::Value {
        serde_json::json!({"type": "mandatory", "nodes": self.nodes})
    }

    fn validate(&self, instance: InstanceView<'_>) -> Result<()> {
        for (i, &u) in self.nodes.iter().enumerate() {
            crate::check_node(|| format!("nodes[{i}]"), u, instance, false)?;
        }
        Ok(())
    }

    fn mandatory_nodes(&self) -> &[NodeId] {
        &self.nodes
    }

    fn check(&self, s: &SolutionView<'_>) -> std::result::Result<(), String> {
        let mut on_path = vec![false; s.graph.node_count()];
        for &v in s.path {
            on_path[v as usize] = true;
        }
        match self.nodes.iter().find(|&&m| !on_path[m as usize]) {
            Some(m) => Err(format!("mandatory node {m} is not on the path")),
            None => Ok(()),
        }
    }
}

copath_framework::inventory::submit! {
    ConstraintRegistration::new(
        "mandatory",
        "the path passes through every listed node, in any order",
        MandatoryNodes::from_json,
    )
    .with_node_fields(&["nodes[]"])
}

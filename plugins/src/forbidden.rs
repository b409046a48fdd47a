//! The `forbidden-nodes` and `forbidden-edges` constraints: parts of the graph the path
//! may not use. The pipeline computes the closure, and every strategy searches, on the
//! graph without them, so every strategy honours them.

use copath_framework::{
    Change, Constraint, ConstraintRegistration, Error, Graph, InstanceView, NodeId, Restriction,
    Result, SolutionView, Update,
};

/// The path may not pass through any node of `nodes`.
///
/// JSON: `{"type": "forbidden-nodes", "nodes": [4, 7]}`. Forbidding the start or the
/// destination is a contradiction and is rejected on load; forbidding a mandatory node
/// makes the instance infeasible.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ForbiddenNodes {
    nodes: Vec<NodeId>,
}

impl ForbiddenNodes {
    /// The constraint for `nodes`.
    pub fn new(nodes: Vec<NodeId>) -> Self {
        ForbiddenNodes { nodes }
    }

    /// Builds from the JSON object.
    ///
    /// # Errors
    /// [`Error::Invalid`] when `nodes` is missing or holds something other than ids.
    pub fn from_json(value: &serde_json::Value) -> Result<Box<dyn Constraint>> {
        crate::deny_unknown_fields(value, &["nodes"])?;
        Ok(Box::new(ForbiddenNodes::new(crate::parse_node_list(
            value, "nodes",
        )?)))
    }
}

impl Constraint for ForbiddenNodes {
    fn kind(&self) -> &str {
        "forbidden-nodes"
    }

    fn update(&self, _change: &Change<'_>) -> Result<Update> {
        // The mission drives on the restricted graph, so nothing is owed.
        Ok(Update::Unchanged)
    }

    fn to_json(&self) -> serde_json::Value {
        serde_json::json!({"type": "forbidden-nodes", "nodes": self.nodes})
    }

    fn validate(&self, instance: InstanceView<'_>) -> Result<()> {
        for (i, &u) in self.nodes.iter().enumerate() {
            crate::check_node(|| format!("nodes[{i}]"), u, instance, false)?;
            for (what, end) in [("start", instance.start), ("dest", instance.dest)] {
                if u == end {
                    return Err(Error::invalid(
                        format!("nodes[{i}]"),
                        format!("node {u} is the {what}; a path cannot avoid it"),
                    ));
                }
            }
        }
        Ok(())
    }

    /// One channel for learned models: 1 at a forbidden node, 0 elsewhere.
    fn node_features(&self, graph: &Graph) -> Vec<Vec<f32>> {
        let mut channel = vec![0.0; graph.node_count()];
        for &u in &self.nodes {
            if let Some(v) = channel.get_mut(u as usize) {
                *v = 1.0;
            }
        }
        vec![channel]
    }

    fn restrict(&self, graph: &Graph, restriction: &mut Restriction) {
        for &u in &self.nodes {
            restriction.forbid_node(graph.node_count(), u);
        }
    }

    fn check(&self, s: &SolutionView<'_>) -> std::result::Result<(), String> {
        match s.path.iter().find(|v| self.nodes.contains(v)) {
            Some(v) => Err(format!("the path passes through forbidden node {v}")),
            None => Ok(()),
        }
    }
}

/// The path may not use any edge of `edges`. On an undirected graph an edge is
/// forbidden in both directions; on a directed graph only the listed arc.
///
/// JSON: `{"type": "forbidden-edges", "edges": [[0, 3], [5, 2]]}`. Every listed edge
/// must exist in the graph (a typo is an error, not a silent no-op).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ForbiddenEdges {
    edges: Vec<(NodeId, NodeId)>,
}

impl ForbiddenEdges {
    /// The constraint for `edges`.
    pub fn new(edges: Vec<(NodeId, NodeId)>) -> Self {
        ForbiddenEdges { edges }
    }

    /// Builds from the JSON object.
    ///
    /// # Errors
    /// [`Error::Invalid`] when `edges` is missing or is not a list of `[from, to]` pairs.
    pub fn from_json(value: &serde_json::Value) -> Result<Box<dyn Constraint>> {
        crate::deny_unknown_fields(value, &["edges"])?;
        let edges = crate::parse_pair_list(value, "edges")?;
        Ok(Box::new(ForbiddenEdges::new(edges)))
    }

    fn forbids(&self, directed: bool, u: NodeId, v: NodeId) -> bool {
        self.edges
            .iter()
            .any(|&(a, b)| (a, b) == (u, v) || (!directed && (b, a) == (u, v)))
    }
}

impl Constraint for ForbiddenEdges {
    fn kind(&self) -> &str {
        "forbidden-edges"
    }

    fn update(&self, _change: &Change<'_>) -> Result<Update> {
        // The mission drives on the restricted graph, so nothing is owed.
        Ok(Update::Unchanged)
    }

    fn to_json(&self) -> serde_json::Value {
        let pairs: Vec<[NodeId; 2]> = self.edges.iter().map(|&(a, b)| [a, b]).collect();
        serde_json::json!({"type": "forbidden-edges", "edges": pairs})
    }

    fn validate(&self, instance: InstanceView<'_>) -> Result<()> {
        let g = instance.graph;
        for (i, &(a, b)) in self.edges.iter().enumerate() {
            for (j, u) in [a, b].into_iter().enumerate() {
                crate::check_node(|| format!("edges[{i}][{j}]"), u, instance, false)?;
            }
            if g.arc_cost(a, b).is_none() {
                return Err(Error::invalid(
                    format!("edges[{i}]"),
                    format!("the graph has no edge {a} -> {b}"),
                ));
            }
        }
        Ok(())
    }

    fn restrict(&self, graph: &Graph, restriction: &mut Restriction) {
        for &(a, b) in &self.edges {
            restriction.forbidden_arcs.push((a, b));
            if !graph.is_directed() {
                restriction.forbidden_arcs.push((b, a));
            }
        }
    }

    fn check(&self, s: &SolutionView<'_>) -> std::result::Result<(), String> {
        let directed = s.graph.is_directed();
        match s
            .path
            .windows(2)
            .find(|w| self.forbids(directed, w[0], w[1]))
        {
            Some(w) => Err(format!("the path uses forbidden edge {} -> {}", w[0], w[1])),
            None => Ok(()),
        }
    }
}

copath_framework::inventory::submit! {
    ConstraintRegistration::new(
        "forbidden-nodes",
        "the path never passes through the listed nodes",
        ForbiddenNodes::from_json,
    )
    .with_node_fields(&["nodes[]"])
}
copath_framework::inventory::submit! {
    ConstraintRegistration::new(
        "forbidden-edges",
        "the path never uses the listed edges ([from, to] pairs; both ways when undirected)",
        ForbiddenEdges::from_json,
    )
    .with_node_fields(&["edges[][]"])
}

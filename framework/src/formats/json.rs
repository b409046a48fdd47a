//! The JSON formats of DESIGN.md: a graph object, and an instance object that holds a
//! graph inline or names a `graph_file`.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::graph::{Graph, GraphBuilder, NodeId};

/// A node of the JSON graph format.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JsonNode {
    /// Id in `0..n`.
    pub id: u64,
    /// Optional x coordinate.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x: Option<f64>,
    /// Optional y coordinate.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub y: Option<f64>,
    /// Optional name.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
}

/// An edge of the JSON graph format.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JsonEdge {
    /// Tail node id.
    pub from: u64,
    /// Head node id.
    pub to: u64,
    /// Finite cost ≥ 0.
    pub cost: f64,
}

/// The JSON graph format.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JsonGraph {
    /// Whether edges are one-way (default false).
    #[serde(default)]
    pub directed: bool,
    /// The nodes, ids `0..n` each exactly once.
    pub nodes: Vec<JsonNode>,
    /// The edges.
    #[serde(default)]
    pub edges: Vec<JsonEdge>,
}

/// The JSON instance format.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JsonInstance {
    /// Optional display name.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// The graph, inline.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub graph: Option<JsonGraph>,
    /// Or: a graph file (JSON, `.tsp` or `.gr`), relative to the instance file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub graph_file: Option<String>,
    /// Start node id.
    pub start: u64,
    /// Destination node id.
    pub dest: u64,
    /// Constraint objects, each with a `type` field naming a registered constraint.
    #[serde(default)]
    pub constraints: Vec<serde_json::Value>,
}

/// Checks a node id; `field` names it in the error and is only built on failure, so
/// a graph of millions of edges allocates no field names.
fn id_field(field: impl FnOnce() -> String, id: u64, n: usize) -> Result<usize> {
    if id < n as u64 {
        #[allow(clippy::cast_possible_truncation)]
        Ok(id as usize)
    } else {
        Err(Error::invalid(
            field(),
            format!(
                "node {id} is out of range (the graph has {n} nodes, ids 0..{})",
                n.saturating_sub(1)
            ),
        ))
    }
}

impl JsonGraph {
    /// Validates and builds the graph.
    ///
    /// # Errors
    /// [`Error::Invalid`] naming the node or edge at fault.
    pub fn build(&self) -> Result<Graph> {
        let n = self.nodes.len();
        if n > NodeId::MAX as usize - 1 {
            return Err(Error::invalid("graph.nodes", "too many nodes"));
        }
        let mut seen = vec![false; n];
        let mut b = GraphBuilder::new(n, self.directed);
        b.reserve(self.edges.len());
        let has_coords = self.nodes.iter().any(|v| v.x.is_some() || v.y.is_some());
        for (i, node) in self.nodes.iter().enumerate() {
            let id = id_field(|| format!("graph.nodes[{i}].id"), node.id, n)?;
            if std::mem::replace(&mut seen[id], true) {
                return Err(Error::invalid(
                    format!("graph.nodes[{i}].id"),
                    format!("node {id} is listed twice"),
                ));
            }
            if has_coords {
                match (node.x, node.y) {
                    (Some(x), Some(y)) if x.is_finite() && y.is_finite() => b.set_coords(id, x, y),
                    _ => {
                        return Err(Error::invalid(
                            format!("graph.nodes[{i}]"),
                            "when any node has coordinates, every node needs finite x and y",
                        ));
                    }
                }
            }
            if let Some(name) = &node.name {
                b.set_name(id, name.clone());
            }
        }
        for (i, e) in self.edges.iter().enumerate() {
            let from = id_field(|| format!("graph.edges[{i}].from"), e.from, n)?;
            let to = id_field(|| format!("graph.edges[{i}].to"), e.to, n)?;
            crate::graph::check_cost(e.cost)
                .map_err(|m| Error::invalid(format!("graph.edges[{i}].cost"), m))?;
            b.add_edge(from, to, e.cost)?;
        }
        Ok(b.build())
    }

    /// The JSON form of a graph (each undirected edge once).
    pub fn from_graph(g: &Graph) -> JsonGraph {
        let coords = g.coords();
        let nodes = (0..g.node_count())
            .map(|u| JsonNode {
                id: u as u64,
                x: coords.map(|c| c[u][0]),
                y: coords.map(|c| c[u][1]),
                #[allow(clippy::cast_possible_truncation)]
                name: g.name(u as NodeId).map(str::to_string),
            })
            .collect();
        let mut edges = Vec::new();
        for u in 0..g.node_count() as NodeId {
            for (v, c) in g.arcs(u) {
                if g.is_directed() || u < v {
                    edges.push(JsonEdge {
                        from: u64::from(u),
                        to: u64::from(v),
                        cost: c,
                    });
                }
            }
        }
        JsonGraph {
            directed: g.is_directed(),
            nodes,
            edges,
        }
    }
}

/// Turns a serde_json error into a parse error with line and column.
pub(crate) fn json_error(path: &std::path::Path, e: &serde_json::Error) -> Error {
    let what = match e.classify() {
        serde_json::error::Category::Eof => "unexpected end of file (truncated JSON?)",
        serde_json::error::Category::Syntax => "syntax error",
        serde_json::error::Category::Data => "wrong structure",
        serde_json::error::Category::Io => "read error",
    };
    // serde_json's message carries "at line L column C".
    Error::parse(path, format!("{what}: {e}"))
}

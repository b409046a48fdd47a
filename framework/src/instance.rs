//! Instances: a graph, a start, a destination and constraints, validated on load.

use std::path::Path;
use std::sync::Arc;

use crate::constraint::{Constraint, InstanceView};
use crate::error::{Error, Result, read_text};
use crate::formats::json::{JsonGraph, JsonInstance, json_error};
use crate::formats::{GraphFormat, read_graph_cached, tsplib};
use crate::graph::{Graph, NodeId};
use crate::registry::Registry;

/// A constrained path-planning instance.
#[derive(Debug, Clone)]
pub struct Instance {
    /// Display name (the file name, or the JSON `name`).
    pub name: String,
    /// The graph.
    pub graph: Arc<Graph>,
    /// Start node.
    pub start: NodeId,
    /// Destination node (may equal `start`: a closed tour).
    pub dest: NodeId,
    /// The constraints.
    pub constraints: Vec<Box<dyn Constraint>>,
}

/// Graph files already read, by path: instances that name one `graph_file` share
/// one graph ([`Instance::from_json_str_cached`]).
#[derive(Debug, Clone, Default)]
pub struct GraphCache {
    graphs: std::collections::HashMap<std::path::PathBuf, Arc<Graph>>,
}

impl GraphCache {
    /// The graph in `path` (any format [`read_graph_cached`] takes, through its binary
    /// cache for large JSON files), read on first use.
    ///
    /// # Errors
    /// As [`read_graph_cached`].
    pub fn read(&mut self, path: &Path) -> Result<Arc<Graph>> {
        // The canonical path, so `a/../g.json` and `g.json` are one entry.
        let key = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
        if let Some(g) = self.graphs.get(&key) {
            return Ok(Arc::clone(g));
        }
        let g = Arc::new(read_graph_cached(path)?);
        self.graphs.insert(key, Arc::clone(&g));
        Ok(g)
    }

    /// How many graphs were read.
    pub fn len(&self) -> usize {
        self.graphs.len()
    }

    /// Whether none was read.
    pub fn is_empty(&self) -> bool {
        self.graphs.is_empty()
    }
}

fn node_field(field: &str, id: u64, g: &Graph) -> Result<NodeId> {
    let n = g.node_count();
    if id < n as u64 {
        #[allow(clippy::cast_possible_truncation)]
        Ok(id as NodeId)
    } else {
        Err(Error::invalid(
            field,
            format!(
                "node {id} is out of range (the graph has {n} nodes, ids 0..{})",
                n.saturating_sub(1)
            ),
        ))
    }
}

impl Instance {
    /// Builds and validates an instance.
    ///
    /// # Errors
    /// [`Error::Invalid`] when start or dest is out of range or a constraint does not
    /// validate.
    pub fn new(
        name: impl Into<String>,
        graph: Arc<Graph>,
        start: u64,
        dest: u64,
        constraints: Vec<Box<dyn Constraint>>,
    ) -> Result<Instance> {
        let start = node_field("start", start, &graph)?;
        let dest = node_field("dest", dest, &graph)?;
        let inst = Instance {
            name: name.into(),
            graph,
            start,
            dest,
            constraints,
        };
        for (i, c) in inst.constraints.iter().enumerate() {
            c.validate(inst.view())
                .map_err(|e| e.under_field(&format!("constraints[{i}]")))?;
        }
        // Any walk a strategy builds costs at most (|M| + 1) shortest paths, each at most
        // the sum of all arc costs: if that overflows, +inf would read as "unreachable".
        let legs: usize = inst
            .constraints
            .iter()
            .map(|c| c.mandatory_nodes().len())
            .sum::<usize>()
            + 1;
        let total: f64 = (0..inst.graph.node_count() as NodeId)
            .flat_map(|u| inst.graph.costs(u).iter().copied())
            .sum();
        if !(total * legs as f64).is_finite() {
            return Err(Error::invalid(
                "graph",
                "edge costs are too large: their sum times (|M| + 1) overflows a 64-bit float; rescale the costs",
            ));
        }
        Ok(inst)
    }

    /// What constraints see of the instance.
    pub fn view(&self) -> InstanceView<'_> {
        InstanceView {
            graph: &self.graph,
            start: self.start,
            dest: self.dest,
        }
    }

    /// Loads an instance file: JSON, or a TSPLIB `.tsp` read as its closed tour
    /// (start = dest = the first node, every other node mandatory).
    ///
    /// # Errors
    /// Errors name the file and the field at fault; see [`Error`].
    pub fn load(path: &Path) -> Result<Instance> {
        match GraphFormat::of(path) {
            GraphFormat::Tsplib => {
                let text = read_text(path)?;
                let t = tsplib::parse(&text, path)?;
                Instance::tour(path.display().to_string(), Arc::new(t.graph))
                    .map_err(|e| e.in_file(path))
            }
            GraphFormat::Csv | GraphFormat::Osm => Err(Error::parse(
                path,
                "a CSV edge list or OSM extract has no start or destination; name it as `graph_file` in an instance JSON",
            )),
            GraphFormat::Dimacs => Err(Error::parse(
                path,
                "a DIMACS graph has no start or destination; name it as `graph_file` in an instance JSON",
            )),
            GraphFormat::Json => {
                let text = read_text(path)?;
                Instance::from_json_str(&text, path)
            }
        }
    }

    /// The closed tour on `graph`: start = dest = node 0, every other node mandatory.
    ///
    /// # Errors
    /// When the `mandatory` constraint is not registered or the graph is empty.
    pub fn tour(name: String, graph: Arc<Graph>) -> Result<Instance> {
        if graph.node_count() == 0 {
            return Err(Error::invalid("graph", "the graph has no nodes"));
        }
        let nodes: Vec<usize> = (1..graph.node_count()).collect();
        let c = Registry::global()?
            .build_constraint(&serde_json::json!({"type": "mandatory", "nodes": nodes}))?;
        Instance::new(name, graph, 0, 0, vec![c])
    }

    /// Parses instance JSON. `path` names the file in messages and anchors a relative
    /// `graph_file`.
    ///
    /// # Errors
    /// Parse and validation errors naming the file and field.
    pub fn from_json_str(text: &str, path: &Path) -> Result<Instance> {
        Instance::from_json_str_cached(text, path, &mut GraphCache::default())
    }

    /// [`Instance::from_json_str`], reading a `graph_file` through `graphs`: many
    /// instances that name one graph file share one graph, read once.
    ///
    /// # Errors
    /// As [`Instance::from_json_str`].
    pub fn from_json_str_cached(
        text: &str,
        path: &Path,
        graphs: &mut GraphCache,
    ) -> Result<Instance> {
        let raw: JsonInstance = serde_json::from_str(text).map_err(|e| json_error(path, &e))?;
        let graph = match (&raw.graph, &raw.graph_file) {
            (Some(g), None) => Arc::new(g.build().map_err(|e| e.in_file(path))?),
            (None, Some(f)) => {
                let base = path.parent().unwrap_or(Path::new("."));
                graphs.read(&base.join(f))?
            }
            (Some(_), Some(_)) => {
                return Err(Error::invalid(
                    "graph",
                    "give either `graph` or `graph_file`, not both",
                )
                .in_file(path));
            }
            (None, None) => {
                return Err(
                    Error::invalid("graph", "missing: give `graph` or `graph_file`").in_file(path),
                );
            }
        };
        let registry = Registry::global()?;
        let mut constraints = Vec::with_capacity(raw.constraints.len());
        for (i, c) in raw.constraints.iter().enumerate() {
            let built = registry
                .build_constraint(c)
                .map_err(|e| e.under_field(&format!("constraints[{i}]")).in_file(path))?;
            constraints.push(built);
        }
        let name = raw
            .name
            .clone()
            .unwrap_or_else(|| path.display().to_string());
        Instance::new(name, graph, raw.start, raw.dest, constraints).map_err(|e| e.in_file(path))
    }

    /// The instance as JSON with the graph inline.
    pub fn to_json(&self) -> serde_json::Value {
        let raw = JsonInstance {
            name: Some(self.name.clone()),
            graph: Some(JsonGraph::from_graph(&self.graph)),
            graph_file: None,
            start: u64::from(self.start),
            dest: u64::from(self.dest),
            constraints: self.constraints.iter().map(|c| c.to_json()).collect(),
        };
        serde_json::to_value(raw).unwrap_or(serde_json::Value::Null)
    }
}

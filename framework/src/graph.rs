//! Weighted graphs on petgraph's compressed sparse row storage.

use std::sync::{Arc, OnceLock};

use petgraph::Directed;
use petgraph::csr::Csr;

use crate::error::{Error, Result};
use crate::hierarchy::ContractionHierarchy;

/// A node of a [`Graph`]: an index in `0..node_count`.
pub type NodeId = u32;

/// A weighted graph, directed or undirected, with optional coordinates and names.
///
/// Storage is petgraph's [`Csr`]: the out-arcs of a node are two contiguous slices
/// (targets sorted ascending, costs in lock step), so Dijkstra walks memory linearly and
/// a graph of 10⁶ nodes needs no per-node allocation. An undirected edge is stored as two
/// arcs. Parallel edges collapse to the cheapest; self-loops are dropped (with costs
/// ≥ 0 they never shorten a walk).
///
/// # Example
/// ```
/// use copath_framework::GraphBuilder;
/// let mut b = GraphBuilder::new(3, false);
/// b.add_edge(0, 1, 2.0).unwrap();
/// b.add_edge(1, 2, 3.5).unwrap();
/// let g = b.build();
/// assert_eq!(g.arc_cost(2, 1), Some(3.5));
/// ```
#[derive(Debug, Clone)]
pub struct Graph {
    directed: bool,
    csr: Csr<(), f64, Directed, u32>,
    coords: Option<Vec<[f64; 2]>>,
    names: Option<Vec<Option<String>>>,
    /// The OpenStreetMap node id of each node, for graphs read from OSM.
    osm_ids: Option<Vec<i64>>,
    /// A contraction hierarchy of exactly this graph, when one was attached: the
    /// closure then uses it ([`Graph::attach_hierarchy`]).
    hierarchy: OnceLock<Arc<ContractionHierarchy>>,
}

impl Graph {
    /// Attaches a contraction hierarchy of this graph, so that
    /// [`Closure::compute`](crate::Closure::compute) answers by many-to-many queries on
    /// it. Graphs derived from this one ([`Graph::restricted`], [`Graph::reversed`])
    /// do not inherit it.
    ///
    /// # Errors
    /// [`Error::Invalid`] when the hierarchy was built on another graph (fingerprint
    /// or size differ), or a different hierarchy is already attached.
    pub fn attach_hierarchy(&self, ch: Arc<ContractionHierarchy>) -> Result<()> {
        if !ch.fits(self) {
            return Err(Error::invalid(
                "contraction hierarchy",
                format!(
                    "built on another graph (fingerprint {:016x}, {} nodes; this graph {:016x}, {} nodes)",
                    ch.fingerprint(),
                    ch.node_count(),
                    self.fingerprint(),
                    self.node_count()
                ),
            ));
        }
        let attached = self.hierarchy.get_or_init(|| Arc::clone(&ch));
        if Arc::ptr_eq(attached, &ch) || **attached == *ch {
            Ok(())
        } else {
            Err(Error::invalid(
                "contraction hierarchy",
                "another hierarchy is already attached to this graph",
            ))
        }
    }

    /// A graph from arcs already sorted by (tail, head) without duplicates or loops,
    /// as a binary graph file stores them (checked by its reader).
    pub(crate) fn from_sorted_arcs(
        n: usize,
        directed: bool,
        arcs: &[(NodeId, NodeId, f64)],
        coords: Option<Vec<[f64; 2]>>,
        names: Option<Vec<Option<String>>>,
    ) -> Graph {
        let mut csr = Csr::from_sorted_edges(arcs)
            .expect("arcs are sorted and unique, checked by the caller");
        while csr.node_count() < n {
            csr.add_node(());
        }
        Graph {
            directed,
            csr,
            coords,
            names,
            osm_ids: None,
            hierarchy: OnceLock::new(),
        }
    }

    /// The attached contraction hierarchy, if any.
    pub fn hierarchy(&self) -> Option<&Arc<ContractionHierarchy>> {
        self.hierarchy.get()
    }

    /// Number of nodes.
    pub fn node_count(&self) -> usize {
        self.csr.node_count()
    }

    /// Number of stored arcs (an undirected edge counts twice).
    pub fn arc_count(&self) -> usize {
        self.csr.edge_count()
    }

    /// Whether edges are one-way.
    pub fn is_directed(&self) -> bool {
        self.directed
    }

    /// The out-neighbours of `u`, sorted ascending.
    #[inline]
    pub fn neighbors(&self, u: NodeId) -> &[NodeId] {
        self.csr.neighbors_slice(u)
    }

    /// The costs of the out-arcs of `u`, in the order of [`Graph::neighbors`].
    #[inline]
    pub fn costs(&self, u: NodeId) -> &[f64] {
        self.csr.edges_slice(u)
    }

    /// The out-arcs of `u` as `(target, cost)` pairs.
    pub fn arcs(&self, u: NodeId) -> impl Iterator<Item = (NodeId, f64)> + '_ {
        self.neighbors(u)
            .iter()
            .copied()
            .zip(self.costs(u).iter().copied())
    }

    /// The cost of the (cheapest) arc `u → v`, or `None` when there is none.
    ///
    /// # Complexity
    /// O(log deg(u)).
    pub fn arc_cost(&self, u: NodeId, v: NodeId) -> Option<f64> {
        if (u as usize) >= self.node_count() {
            return None;
        }
        let ns = self.neighbors(u);
        ns.binary_search(&v).ok().map(|i| self.costs(u)[i])
    }

    /// Coordinates of every node, when the input gave them.
    pub fn coords(&self) -> Option<&[[f64; 2]]> {
        self.coords.as_deref()
    }

    /// The OpenStreetMap id of node `u`, for graphs imported from OSM.
    pub fn osm_id(&self, u: NodeId) -> Option<i64> {
        self.osm_ids.as_ref()?.get(u as usize).copied()
    }

    /// Whether the nodes carry OpenStreetMap ids.
    pub fn has_osm_ids(&self) -> bool {
        self.osm_ids.is_some()
    }

    /// The name of node `u`, when the input gave one.
    pub fn name(&self, u: NodeId) -> Option<&str> {
        self.names.as_ref()?.get(u as usize)?.as_deref()
    }

    /// True when `u` is a node of this graph.
    pub fn contains(&self, u: NodeId) -> bool {
        (u as usize) < self.node_count()
    }

    /// The underlying petgraph CSR, for use with petgraph's algorithms.
    pub fn as_petgraph(&self) -> &Csr<(), f64, Directed, u32> {
        &self.csr
    }

    /// The same graph with every arc reversed (equal to `self` when undirected).
    pub fn reversed(&self) -> Graph {
        if !self.directed {
            return self.clone();
        }
        let mut b = GraphBuilder::new(self.node_count(), true);
        for u in 0..self.node_count() as NodeId {
            for (v, c) in self.arcs(u) {
                b.push_unchecked(v, u, c);
            }
        }
        let mut g = b.build();
        g.coords.clone_from(&self.coords);
        g.names.clone_from(&self.names);
        g.osm_ids.clone_from(&self.osm_ids);
        g
    }

    /// A copy without the given nodes' arcs and without the arcs for which `drop_arc`
    /// says yes. Node ids are kept, so paths stay comparable with the original.
    pub fn restricted(
        &self,
        forbidden_nodes: &[bool],
        drop_arc: impl Fn(NodeId, NodeId) -> bool,
    ) -> Graph {
        let mut b = GraphBuilder::new(self.node_count(), true);
        let banned = |u: NodeId| forbidden_nodes.get(u as usize).copied().unwrap_or(false);
        for u in 0..self.node_count() as NodeId {
            if banned(u) {
                continue;
            }
            for (v, c) in self.arcs(u) {
                if !banned(v) && !drop_arc(u, v) {
                    b.push_unchecked(u, v, c);
                }
            }
        }
        let mut g = b.build();
        g.directed = self.directed;
        g.coords.clone_from(&self.coords);
        g.names.clone_from(&self.names);
        g.osm_ids.clone_from(&self.osm_ids);
        g
    }

    /// A stable 64-bit fingerprint of the structure and costs (FNV-1a), used to tie a
    /// learned model to the graph it was trained on.
    pub fn fingerprint(&self) -> u64 {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        let mut eat = |x: u64| {
            for b in x.to_le_bytes() {
                h ^= u64::from(b);
                h = h.wrapping_mul(0x0000_0100_0000_01b3);
            }
        };
        eat(self.node_count() as u64);
        eat(u64::from(self.directed));
        for u in 0..self.node_count() as NodeId {
            for (v, c) in self.arcs(u) {
                eat(u64::from(u) << 32 | u64::from(v));
                eat(c.to_bits());
            }
        }
        h
    }
}

/// Collects edges, validates them, and builds a [`Graph`].
#[derive(Debug, Clone)]
pub struct GraphBuilder {
    n: usize,
    directed: bool,
    arcs: Vec<(NodeId, NodeId, f64)>,
    coords: Option<Vec<[f64; 2]>>,
    names: Option<Vec<Option<String>>>,
    osm_ids: Option<Vec<i64>>,
}

impl GraphBuilder {
    /// A builder for a graph of `n` nodes.
    pub fn new(n: usize, directed: bool) -> Self {
        GraphBuilder {
            n,
            directed,
            arcs: Vec::new(),
            coords: None,
            names: None,
            osm_ids: None,
        }
    }

    /// Reserves room for `edges` more edges.
    pub fn reserve(&mut self, edges: usize) {
        self.arcs
            .reserve(if self.directed { edges } else { 2 * edges });
    }

    /// Number of nodes.
    pub fn node_count(&self) -> usize {
        self.n
    }

    /// Adds an edge (two arcs when undirected).
    ///
    /// # Errors
    /// [`Error::Invalid`] when an endpoint is out of range or the cost is negative,
    /// NaN or infinite.
    pub fn add_edge(&mut self, from: usize, to: usize, cost: f64) -> Result<()> {
        for (field, u) in [("from", from), ("to", to)] {
            if u >= self.n {
                return Err(Error::invalid(
                    format!("edge {from}->{to} {field}"),
                    out_of_range(u, self.n),
                ));
            }
        }
        check_cost(cost).map_err(|m| Error::invalid(format!("edge {from}->{to} cost"), m))?;
        self.push_unchecked(from as NodeId, to as NodeId, cost);
        Ok(())
    }

    pub(crate) fn push_unchecked(&mut self, u: NodeId, v: NodeId, c: f64) {
        if u == v {
            return;
        }
        self.arcs.push((u, v, c));
        if !self.directed {
            self.arcs.push((v, u, c));
        }
    }

    /// Sets the coordinates of node `u`.
    pub fn set_coords(&mut self, u: usize, x: f64, y: f64) {
        let n = self.n;
        let c = self.coords.get_or_insert_with(|| vec![[0.0, 0.0]; n]);
        if let Some(slot) = c.get_mut(u) {
            *slot = [x, y];
        }
    }

    /// Sets the OpenStreetMap id of node `u`.
    pub fn set_osm_id(&mut self, u: usize, id: i64) {
        let n = self.n;
        let ids = self.osm_ids.get_or_insert_with(|| vec![0; n]);
        if let Some(slot) = ids.get_mut(u) {
            *slot = id;
        }
    }

    /// Sets the name of node `u`.
    pub fn set_name(&mut self, u: usize, name: String) {
        let n = self.n;
        let names = self.names.get_or_insert_with(|| vec![None; n]);
        if let Some(slot) = names.get_mut(u) {
            *slot = Some(name);
        }
    }

    /// Builds the graph with `like`'s direction, coordinates, names and OSM ids (for a
    /// copy of `like` with other arcs, pushed arc by arc).
    pub(crate) fn build_like(self, like: &Graph) -> Graph {
        let mut g = self.build();
        g.directed = like.directed;
        g.coords.clone_from(&like.coords);
        g.names.clone_from(&like.names);
        g.osm_ids.clone_from(&like.osm_ids);
        g
    }

    /// Builds the graph: sorts arcs, keeps the cheapest of parallel arcs.
    ///
    /// # Complexity
    /// O(V + E log d) for maximum out-degree d: arcs are bucketed by tail in linear
    /// time, then each node's few arcs are sorted.
    pub fn build(self) -> Graph {
        let mut arcs = sort_arcs(self.arcs, self.n);
        arcs.dedup_by(|later, first| (later.0, later.1) == (first.0, first.1));
        let mut csr =
            Csr::from_sorted_edges(&arcs).expect("arcs are sorted and unique by construction");
        // `from_sorted_edges` sizes the graph by the largest id it saw.
        while csr.node_count() < self.n {
            csr.add_node(());
        }
        Graph {
            directed: self.directed,
            csr,
            coords: self.coords,
            names: self.names,
            osm_ids: self.osm_ids,
            hierarchy: OnceLock::new(),
        }
    }
}

/// Sorts arcs by (tail, head, cost), costs in [`f64::total_cmp`] order, so the first
/// of each run of parallel arcs is the cheapest.
///
/// A counting sort by tail (every id is below `n`), then a sort of each tail's arcs:
/// the same order as one comparison sort of the whole list (equal keys are equal
/// bits), but linear in the number of arcs for sparse graphs.
fn sort_arcs(arcs: Vec<(NodeId, NodeId, f64)>, n: usize) -> Vec<(NodeId, NodeId, f64)> {
    let mut start = vec![0usize; n + 1];
    for a in &arcs {
        start[a.0 as usize + 1] += 1;
    }
    for u in 0..n {
        start[u + 1] += start[u];
    }
    let mut sorted = vec![(0, 0, 0.0); arcs.len()];
    let mut next = start.clone();
    for a in arcs {
        let slot = &mut next[a.0 as usize];
        sorted[*slot] = a;
        *slot += 1;
    }
    for u in 0..n {
        sorted[start[u]..start[u + 1]]
            .sort_unstable_by(|a, b| a.1.cmp(&b.1).then(a.2.total_cmp(&b.2)));
    }
    sorted
}

/// The message for a node id outside a graph of `n` nodes: the valid ids, or that the
/// graph has none (not "ids 0..0", which reads as if node 0 existed).
pub fn out_of_range(id: impl std::fmt::Display, n: usize) -> String {
    if n == 0 {
        format!("node {id} is out of range (the graph has no nodes)")
    } else {
        format!(
            "node {id} is out of range (the graph has {n} nodes, ids 0..{})",
            n - 1
        )
    }
}

/// Checks that an edge cost is finite and ≥ 0; the error message says which.
///
/// # Errors
/// A message describing the bad value.
pub fn check_cost(cost: f64) -> std::result::Result<(), String> {
    if cost.is_nan() {
        Err("cost is NaN; costs must be finite and >= 0".into())
    } else if cost.is_infinite() {
        Err(format!("cost is {cost}; costs must be finite and >= 0"))
    } else if cost < 0.0 {
        Err(format!(
            "cost {cost} is negative; costs must be finite and >= 0"
        ))
    } else {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parallel_edges_keep_cheapest_and_loops_vanish() {
        let mut b = GraphBuilder::new(3, true);
        b.add_edge(0, 1, 5.0).unwrap();
        b.add_edge(0, 1, 2.0).unwrap();
        b.add_edge(1, 1, 0.0).unwrap();
        b.add_edge(2, 0, 1.0).unwrap();
        let g = b.build();
        assert_eq!(g.arc_cost(0, 1), Some(2.0));
        assert_eq!(g.arc_cost(1, 0), None);
        assert_eq!(g.arc_count(), 2);
        assert_eq!(g.node_count(), 3);
        let r = g.reversed();
        assert_eq!(r.arc_cost(1, 0), Some(2.0));
        assert_eq!(r.arc_cost(0, 2), Some(1.0));
    }

    #[test]
    fn bucketed_sort_matches_a_full_comparison_sort() {
        let mut rng = crate::rng::Rng::new(5);
        let costs = [0.0, -0.0, 1.0, 2.5, 1.0];
        let arcs: Vec<(NodeId, NodeId, f64)> = (0..5000)
            .map(|_| {
                (
                    rng.below(40) as NodeId,
                    rng.below(40) as NodeId,
                    costs[rng.below(5)],
                )
            })
            .collect();
        let mut expected = arcs.clone();
        expected.sort_unstable_by(|a, b| (a.0, a.1).cmp(&(b.0, b.1)).then(a.2.total_cmp(&b.2)));
        let got = sort_arcs(arcs, 50);
        let bits = |v: &[(NodeId, NodeId, f64)]| -> Vec<(NodeId, NodeId, u64)> {
            v.iter().map(|a| (a.0, a.1, a.2.to_bits())).collect()
        };
        assert_eq!(bits(&got), bits(&expected));
    }

    #[test]
    fn isolated_trailing_nodes_are_kept() {
        let mut b = GraphBuilder::new(5, false);
        b.add_edge(0, 1, 1.0).unwrap();
        let g = b.build();
        assert_eq!(g.node_count(), 5);
        assert!(g.neighbors(4).is_empty());
    }

    #[test]
    fn bad_costs_and_ids_are_rejected() {
        let mut b = GraphBuilder::new(2, false);
        assert!(
            b.add_edge(0, 2, 1.0)
                .unwrap_err()
                .to_string()
                .contains("out of range")
        );
        assert!(
            b.add_edge(0, 1, -1.0)
                .unwrap_err()
                .to_string()
                .contains("negative")
        );
        assert!(
            b.add_edge(0, 1, f64::NAN)
                .unwrap_err()
                .to_string()
                .contains("NaN")
        );
        assert!(
            b.add_edge(0, 1, f64::INFINITY)
                .unwrap_err()
                .to_string()
                .contains("inf")
        );
    }

    #[test]
    fn restriction_drops_nodes_and_arcs() {
        let mut b = GraphBuilder::new(3, false);
        b.add_edge(0, 1, 1.0).unwrap();
        b.add_edge(1, 2, 1.0).unwrap();
        b.add_edge(0, 2, 5.0).unwrap();
        let g = b.build();
        let r = g.restricted(&[false, true, false], |_, _| false);
        assert_eq!(r.arc_cost(0, 1), None);
        assert_eq!(r.arc_cost(0, 2), Some(5.0));
        let r = g.restricted(&[], |u, v| (u, v) == (0, 2));
        assert_eq!(r.arc_cost(0, 2), None);
        assert_eq!(r.arc_cost(2, 0), Some(5.0));
        assert!(!r.is_directed());
        assert_ne!(g.fingerprint(), r.fingerprint());
    }
}

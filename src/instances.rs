//! Benchmark instance sets: the paper's protocol for drawing start, destination and
//! mandatory nodes on a graph, the library behind `copath gen instances`.
//!
//! [`plan`] turns a graph and a [`Protocol`] into [`PlannedInstance`]s, one per
//! (start–dest pair, |M|, draw); [`PlannedInstance::to_json`] gives the instance file,
//! which names its graph by `graph_file`.
//!
//! # Example
//! ```
//! use copath_generate::augv_like;
//! use copath_tools::instances::{Plan, Protocol, plan};
//!
//! let g = augv_like(15, 1);
//! let set = plan(&g, &Plan { protocol: Protocol::Paper, sizes: vec![5, 6], per_pair: 1, pairs: None, seed: 1 })?;
//! // 15 · 14 ordered pairs, the longest 20 % kept: 42 pairs, two sizes, one draw each.
//! assert_eq!(set.len(), 84);
//! assert!(set.iter().all(|i| i.mandatory.len() == i.size));
//! # Ok::<(), copath::Error>(())
//! ```
//!
//! ## References
//! - A. Osanlou et al., IROS 2019, section V: "we keep the 20 % of (start, destination)
//!   pairs with the longest shortest paths", |M| from 5 to 12.

use copath_framework::noderef;
use copath_framework::{Error, Graph, NodeId, Result};
use copath_generate::{Rng, far_pairs, random_mandatory};

/// The paper's protocol ranks all n(n − 1) ordered pairs (one Dijkstra per node, every
/// pair in memory); beyond this many nodes use [`Protocol::Random`].
pub const PAIR_RANKING_MAX_NODES: usize = 5000;

/// How start and destination are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Protocol {
    /// The paper's: the 20 % of ordered pairs `(s, t)`, `s ≠ t`, with the longest
    /// shortest paths ([`far_pairs`]).
    Paper,
    /// Every ordered pair `(s, t)`, `s ≠ t`, with a path from s to t.
    All,
    /// Uniformly random ordered pairs with a path (needs [`Plan::pairs`]); for graphs
    /// too large to rank every pair.
    Random,
}

impl Protocol {
    /// The name used on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            Protocol::Paper => "paper",
            Protocol::All => "all",
            Protocol::Random => "random",
        }
    }
}

impl std::str::FromStr for Protocol {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "paper" => Ok(Protocol::Paper),
            "all" => Ok(Protocol::All),
            "random" => Ok(Protocol::Random),
            _ => Err(format!(
                "unknown protocol `{s}` (known: paper, all, random)"
            )),
        }
    }
}

/// What to generate.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Plan {
    /// How (start, dest) pairs are chosen.
    pub protocol: Protocol,
    /// The mandatory-set sizes |M|, each drawn for every pair.
    pub sizes: Vec<usize>,
    /// Draws per pair and size.
    pub per_pair: usize,
    /// Keep only this many of the protocol's pairs, drawn without replacement (seeded);
    /// `None` keeps them all. Required by [`Protocol::Random`].
    pub pairs: Option<usize>,
    /// The seed of every random choice.
    pub seed: u64,
}

/// One instance to write: start, destination and mandatory set.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PlannedInstance {
    /// File stem, encoding |M|, the pair and the draw: `m05-s3-t17-0`.
    pub name: String,
    /// |M|.
    pub size: usize,
    /// Start node.
    pub start: NodeId,
    /// Destination node.
    pub dest: NodeId,
    /// The mandatory nodes, distinct, none equal to start or dest.
    pub mandatory: Vec<NodeId>,
}

impl PlannedInstance {
    /// The instance JSON on `g`, naming it as `graph_file` (relative to the instance),
    /// its nodes by the graph's own ids ([`noderef::reference()`]: node ids, OSM ids
    /// on an `.osm.pbf`, CSV ids on a CSV edge list), which that file reads back as
    /// these nodes.
    pub fn to_json(&self, g: &Graph, graph_file: &str) -> serde_json::Value {
        let r = |u: NodeId| noderef::reference(g, u);
        let mandatory: Vec<serde_json::Value> = self.mandatory.iter().map(|&u| r(u)).collect();
        serde_json::json!({
            "name": self.name,
            "graph_file": graph_file,
            "start": r(self.start),
            "dest": r(self.dest),
            "constraints": [{"type": "mandatory", "nodes": mandatory}],
        })
    }
}

/// A seed for one draw, mixed from the plan's seed and what identifies the draw, so a
/// draw does not change when other pairs or sizes are added to the plan.
fn draw_seed(seed: u64, parts: &[u64]) -> u64 {
    parts.iter().fold(Rng::new(seed).next_u64(), |h, &p| {
        Rng::new(h ^ p).next_u64()
    })
}

/// Nodes reachable from `s` (breadth-first).
fn reachable(g: &Graph, s: NodeId) -> Vec<bool> {
    let mut seen = vec![false; g.node_count()];
    let mut stack = vec![s];
    seen[s as usize] = true;
    while let Some(u) = stack.pop() {
        for &v in g.neighbors(u) {
            if !std::mem::replace(&mut seen[v as usize], true) {
                stack.push(v);
            }
        }
    }
    seen
}

/// The (start, dest) pairs of `plan` on `g`, in a fixed order.
fn pairs(g: &Graph, plan: &Plan) -> Result<Vec<(NodeId, NodeId)>> {
    let n = g.node_count();
    if plan.pairs == Some(0) {
        return Err(Error::invalid(
            "pairs",
            "--pairs 0 keeps no pair, so the set would be empty; give at least 1",
        ));
    }
    let mut rng = Rng::new(draw_seed(plan.seed, &[u64::from(u32::MAX)]));
    match plan.protocol {
        Protocol::Paper | Protocol::All => {
            if n > PAIR_RANKING_MAX_NODES {
                return Err(Error::invalid(
                    "protocol",
                    format!(
                        "the {} protocol ranks all n(n - 1) ordered pairs by shortest-path cost, \
                         which is beyond reach on {n} nodes (limit {PAIR_RANKING_MAX_NODES}); \
                         use --protocol random --pairs N",
                        plan.protocol.as_str()
                    ),
                ));
            }
            let fraction = if plan.protocol == Protocol::Paper {
                0.2
            } else {
                1.0
            };
            let mut all = far_pairs(g, fraction);
            if let Some(k) = plan.pairs.filter(|&k| k < all.len()) {
                // A seeded sample without replacement, kept in ranking order.
                let mut idx: Vec<usize> = (0..all.len()).collect();
                rng.shuffle(&mut idx);
                idx.truncate(k);
                idx.sort_unstable();
                all = idx.into_iter().map(|i| all[i]).collect();
            }
            Ok(all)
        }
        Protocol::Random => {
            let Some(k) = plan.pairs else {
                return Err(Error::invalid(
                    "pairs",
                    "the random protocol needs --pairs N",
                ));
            };
            if n < 2 {
                return Err(Error::invalid("graph", "fewer than two nodes: no pairs"));
            }
            let mut out = Vec::with_capacity(k);
            let mut tries = 0usize;
            while out.len() < k {
                tries += 1;
                if tries > 100 * k.max(1) {
                    return Err(Error::invalid(
                        "graph",
                        "no connected pair found in 100 tries per pair: is the graph disconnected?",
                    ));
                }
                let (s, t) = (rng.below(n) as NodeId, rng.below(n) as NodeId);
                if s != t && reachable(g, s)[t as usize] {
                    out.push((s, t));
                }
            }
            Ok(out)
        }
    }
}

/// Every instance of `plan` on `g`: for each size, each pair, each draw.
///
/// Deterministic: the same graph and plan give the same instances, and each draw's
/// mandatory set depends only on the seed, the pair, the size and the draw number.
///
/// # Errors
/// [`Error::Invalid`] when a size leaves too few nodes (|M| ≤ n − 2 is needed), the
/// graph is too large for the protocol, or has no pair with a path.
///
/// # Complexity
/// [`Protocol::Paper`] and [`Protocol::All`]: one Dijkstra per node and every ordered
/// pair in memory (hence [`PAIR_RANKING_MAX_NODES`]); [`Protocol::Random`]: one
/// breadth-first search per drawn pair.
pub fn plan(g: &Graph, plan: &Plan) -> Result<Vec<PlannedInstance>> {
    let n = g.node_count();
    if let Some(&k) = plan.sizes.iter().max()
        && k + 2 > n
    {
        return Err(Error::invalid(
            "mandatory",
            format!(
                "|M| = {k} needs at least {} nodes; the graph has {n}",
                k + 2
            ),
        ));
    }
    let pairs = pairs(g, plan)?;
    if pairs.is_empty() {
        return Err(Error::invalid(
            "graph",
            "no (start, dest) pair with a path between them",
        ));
    }
    let width = plan
        .sizes
        .iter()
        .max()
        .map_or(1, |m| m.to_string().len())
        .max(2);
    let mut out = Vec::with_capacity(plan.sizes.len() * pairs.len() * plan.per_pair);
    for &size in &plan.sizes {
        for &(s, t) in &pairs {
            for draw in 0..plan.per_pair {
                let seed = draw_seed(
                    plan.seed,
                    &[u64::from(s), u64::from(t), size as u64, draw as u64],
                );
                out.push(PlannedInstance {
                    name: format!("m{size:0width$}-s{s}-t{t}-{draw}"),
                    size,
                    start: s,
                    dest: t,
                    mandatory: random_mandatory(g, s, t, size, seed),
                });
            }
        }
    }
    Ok(out)
}

/// Parses `5..12` (inclusive, as the paper's "5 to 12"), `5..=12`, or a single `7`.
///
/// # Errors
/// A message naming the malformed text.
pub fn parse_sizes(s: &str) -> std::result::Result<Vec<usize>, String> {
    let num = |t: &str| {
        t.trim()
            .parse::<usize>()
            .map_err(|_| format!("`{s}` is not a size or a range like 5..12"))
    };
    let (lo, hi) = match s.split_once("..") {
        Some((a, b)) => (num(a)?, num(b.strip_prefix('=').unwrap_or(b))?),
        None => {
            let k = num(s)?;
            (k, k)
        }
    };
    if lo > hi {
        return Err(format!("`{s}`: the range is empty ({lo} > {hi})"));
    }
    Ok((lo..=hi).collect())
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use copath_framework::GraphBuilder;
    use copath_generate::augv_like;

    fn path_graph(n: usize) -> Graph {
        let mut b = GraphBuilder::new(n, false);
        for i in 0..n - 1 {
            b.add_edge(i, i + 1, 1.0).unwrap();
        }
        b.build()
    }

    fn base(protocol: Protocol) -> Plan {
        Plan {
            protocol,
            sizes: vec![2, 3],
            per_pair: 2,
            pairs: None,
            seed: 7,
        }
    }

    #[test]
    fn sizes_parse_as_inclusive_ranges() {
        assert_eq!(parse_sizes("5..12").unwrap(), (5..=12).collect::<Vec<_>>());
        assert_eq!(parse_sizes("5..=6").unwrap(), vec![5, 6]);
        assert_eq!(parse_sizes("7").unwrap(), vec![7]);
        assert!(parse_sizes("8..5").unwrap_err().contains("empty"));
        assert!(parse_sizes("five").is_err());
        assert!(parse_sizes("1..").is_err());
    }

    #[test]
    fn paper_protocol_keeps_the_longest_fifth_and_is_deterministic() {
        // Path 0-1-2-3-4: the 4 longest of 20 ordered pairs.
        let g = path_graph(5);
        let set = plan(&g, &base(Protocol::Paper)).unwrap();
        assert_eq!(set.len(), 2 * 4 * 2);
        let mut pairs: Vec<_> = set.iter().map(|i| (i.start, i.dest)).collect();
        pairs.dedup();
        assert_eq!(pairs[..4], [(0, 4), (4, 0), (0, 3), (1, 4)]);
        for i in &set {
            assert_eq!(i.mandatory.len(), i.size);
            assert!(!i.mandatory.contains(&i.start) && !i.mandatory.contains(&i.dest));
            assert!(i.name.starts_with(&format!("m{:02}-", i.size)));
        }
        assert_eq!(set, plan(&g, &base(Protocol::Paper)).unwrap());
        let other = Plan {
            seed: 8,
            ..base(Protocol::Paper)
        };
        assert_ne!(set, plan(&g, &other).unwrap());
        // A draw does not depend on the other sizes of the plan.
        let only3 = Plan {
            sizes: vec![3],
            ..base(Protocol::Paper)
        };
        let a: Vec<_> = set.iter().filter(|i| i.size == 3).cloned().collect();
        assert_eq!(a, plan(&g, &only3).unwrap());
    }

    #[test]
    fn all_and_random_protocols_and_pair_samples() {
        let g = augv_like(15, 2);
        let all = plan(&g, &base(Protocol::All)).unwrap();
        assert_eq!(all.len(), 15 * 14 * 2 * 2);
        let sample = Plan {
            pairs: Some(5),
            ..base(Protocol::Paper)
        };
        let s = plan(&g, &sample).unwrap();
        assert_eq!(s.len(), 5 * 2 * 2);
        let paper: std::collections::HashSet<_> = plan(&g, &base(Protocol::Paper))
            .unwrap()
            .iter()
            .map(|i| (i.start, i.dest))
            .collect();
        assert!(s.iter().all(|i| paper.contains(&(i.start, i.dest))));
        let random = Plan {
            pairs: Some(6),
            ..base(Protocol::Random)
        };
        let r = plan(&g, &random).unwrap();
        assert_eq!(r.len(), 6 * 2 * 2);
        assert!(r.iter().all(|i| i.start != i.dest));
        assert!(
            plan(&g, &base(Protocol::Random))
                .unwrap_err()
                .to_string()
                .contains("--pairs")
        );
    }

    #[test]
    fn sizes_beyond_the_graph_are_refused() {
        let g = path_graph(5);
        let big = Plan {
            sizes: vec![4],
            ..base(Protocol::Paper)
        };
        let e = plan(&g, &big).unwrap_err().to_string();
        assert!(e.contains("|M| = 4 needs at least 6 nodes"), "{e}");
    }

    #[test]
    fn instance_json_names_its_graph_file() {
        let g = path_graph(5);
        let i = &plan(&g, &base(Protocol::Paper)).unwrap()[0];
        let v = i.to_json(&g, "graph.json");
        assert_eq!(v["graph_file"], "graph.json");
        assert_eq!(v["constraints"][0]["type"], "mandatory");
        assert_eq!(v["start"], i.start);
        // On a CSV graph the nodes are named by CSV id.
        let csv = copath_framework::formats::csv::parse(
            "from,to,cost\nq,r,1\nr,s,1\ns,t,1\nt,u,1\n",
            std::path::Path::new("g.csv"),
            None,
        )
        .unwrap();
        let i = &plan(&csv, &base(Protocol::Paper)).unwrap()[0];
        let v = i.to_json(&csv, "graph.csv");
        assert_eq!(v["start"], csv.csv_id(i.start).unwrap());
        let nodes = v["constraints"][0]["nodes"].as_array().unwrap();
        assert!(nodes.iter().all(serde_json::Value::is_string), "{v}");
    }
}

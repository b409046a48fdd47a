//! `forbidden-nodes` and `forbidden-edges`: every exact strategy against a brute force
//! on the graph without the forbidden parts, and their bad inputs.

use std::ffi::OsStr;
use std::path::Path;

use copath::{Limits, PluginOptions, Status};
use proptest::prelude::*;

use crate::common::{
    best_completion, close, copath, exit, floyd_warshall, registry, tempdir, walk_cost, write_json,
};

type Edge = (usize, usize, f64);

#[derive(Debug, Clone)]
struct Case {
    n: usize,
    directed: bool,
    edges: Vec<Edge>,
    start: usize,
    dest: usize,
    mandatory: Vec<usize>,
    forbidden_nodes: Vec<usize>,
    forbidden_edges: Vec<(usize, usize)>,
}

impl Case {
    fn json(&self) -> serde_json::Value {
        let mut v = crate::common::instance_json(
            self.n,
            self.directed,
            &self.edges,
            self.start,
            self.dest,
            Some(&self.mandatory),
        );
        let cs = v["constraints"].as_array_mut().unwrap();
        cs.push(serde_json::json!({"type": "forbidden-nodes", "nodes": self.forbidden_nodes}));
        let pairs: Vec<[usize; 2]> = self.forbidden_edges.iter().map(|&(a, b)| [a, b]).collect();
        cs.push(serde_json::json!({"type": "forbidden-edges", "edges": pairs}));
        v
    }

    /// The edges a path may use: none touching a forbidden node, none forbidden.
    fn allowed_edges(&self) -> Vec<Edge> {
        self.edges
            .iter()
            .copied()
            .filter(|&(a, b, _)| {
                !self.forbidden_nodes.contains(&a) && !self.forbidden_nodes.contains(&b)
            })
            .filter(|&(a, b, _)| {
                !self
                    .forbidden_edges
                    .iter()
                    .any(|&(x, y)| (x, y) == (a, b) || (!self.directed && (y, x) == (a, b)))
            })
            .collect()
    }

    fn optimum(&self) -> f64 {
        let d = floyd_warshall(self.n, self.directed, &self.allowed_edges());
        let mut through: Vec<usize> = Vec::new();
        for &m in &self.mandatory {
            if m != self.start && m != self.dest && !through.contains(&m) {
                through.push(m);
            }
        }
        best_completion(&d, self.start, &through, self.dest)
    }
}

fn case() -> impl Strategy<Value = Case> {
    (2usize..=9, any::<bool>(), any::<u64>()).prop_map(|(n, directed, seed)| {
        let mut rng = crate::common::Rng::new(seed);
        let m = rng.below(3 * n) + n;
        let edges: Vec<Edge> = (0..m)
            .map(|_| (rng.below(n), rng.below(n), (rng.below(20)) as f64 * 0.5))
            .collect();
        let start = rng.below(n);
        let dest = rng.below(n);
        let mandatory: Vec<usize> = (0..rng.below(5)).map(|_| rng.below(n)).collect();
        let forbidden_nodes: Vec<usize> = (0..rng.below(3))
            .map(|_| rng.below(n))
            .filter(|&u| u != start && u != dest)
            .collect();
        let real: Vec<(usize, usize)> = edges
            .iter()
            .filter(|e| e.0 != e.1)
            .map(|e| (e.0, e.1))
            .collect();
        let forbidden_edges: Vec<(usize, usize)> = if real.is_empty() {
            Vec::new()
        } else {
            (0..rng.below(4))
                .map(|_| {
                    let (a, b) = real[rng.below(real.len())];
                    if !directed && rng.below(2) == 1 {
                        (b, a)
                    } else {
                        (a, b)
                    }
                })
                .collect()
        };
        Case {
            n,
            directed,
            edges,
            start,
            dest,
            mandatory,
            forbidden_nodes,
            forbidden_edges,
        }
    })
}

const STRATEGIES: &[(&str, &[(&str, &str)])] = &[
    ("dp", &[]),
    ("bnb", &[("lower-bound", "pi")]),
    ("bnb", &[("lower-bound", "one-tree")]),
    ("astar-mst", &[]),
    (
        "milp",
        &[("formulation", "closure"), ("backend", "microlp")],
    ),
    ("milp", &[("formulation", "graph"), ("backend", "microlp")]),
];

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    #[test]
    fn every_strategy_avoids_what_is_forbidden(c in case()) {
        let text = c.json().to_string();
        let inst = copath::Instance::from_json_str(&text, Path::new("case.json")).unwrap();
        let optimum = c.optimum();
        let bounder = registry().build_bounder("local-search", &PluginOptions::new()).unwrap();
        for &(name, opts) in STRATEGIES {
            let mut o = PluginOptions::new();
            for &(k, v) in opts {
                o.set(k, v);
            }
            let s = registry().build_strategy(name, &o).unwrap();
            let r = copath::solve(&inst, s.as_ref(), Some(bounder.as_ref()), Limits::NONE)
                .map_err(|e| TestCaseError::fail(format!("{name} {opts:?}: {e}")))?;
            if optimum.is_finite() {
                prop_assert_eq!(r.status, Status::Optimal, "{} {:?}: {:?}", name, opts, r);
                let cost = r.cost.unwrap();
                prop_assert!(close(cost, optimum), "{} {:?}: {} vs {}", name, opts, cost, optimum);
                let path: Vec<usize> = r.path.unwrap().iter().map(|&v| v as usize).collect();
                let walked = walk_cost(c.directed, &c.allowed_edges(), &path)
                    .map_err(|e| TestCaseError::fail(format!("{name}: {e}")))?;
                prop_assert!(close(walked, cost));
                prop_assert!(path.iter().all(|v| !c.forbidden_nodes.contains(v)));
            } else {
                prop_assert_eq!(r.status, Status::Infeasible, "{} {:?}: {:?}", name, opts, r);
            }
        }
    }
}

fn solve_file(v: &serde_json::Value) -> crate::common::Run {
    let dir = tempdir();
    let f = write_json(dir.path(), "i.json", v);
    copath([OsStr::new("solve"), f.as_os_str()])
}

fn line() -> serde_json::Value {
    // 0 - 1 - 2 - 3 and a dear detour 0 - 4 - 3.
    crate::common::instance_json(
        5,
        false,
        &[
            (0, 1, 1.0),
            (1, 2, 1.0),
            (2, 3, 1.0),
            (0, 4, 5.0),
            (4, 3, 5.0),
        ],
        0,
        3,
        None,
    )
}

#[test]
fn forbidding_a_node_takes_the_detour() {
    let mut v = line();
    v["constraints"] = serde_json::json!([{"type": "forbidden-nodes", "nodes": [2]}]);
    let run = solve_file(&v);
    run.assert_code(exit::SOLVED);
    let r = run.report();
    assert_eq!(r["cost"].as_f64(), Some(10.0), "{r}");
    assert_eq!(r["path"], serde_json::json!([0, 4, 3]));
}

#[test]
fn forbidding_an_undirected_edge_bans_both_directions() {
    let mut v = line();
    v["constraints"] = serde_json::json!([{"type": "forbidden-edges", "edges": [[2, 1]]}]);
    let r = solve_file(&v).report();
    assert_eq!(r["cost"].as_f64(), Some(10.0), "{r}");
}

#[test]
fn a_forbidden_mandatory_node_is_infeasible() {
    let mut v = line();
    v["constraints"] = serde_json::json!([
        {"type": "mandatory", "nodes": [2]},
        {"type": "forbidden-nodes", "nodes": [2]}
    ]);
    let run = solve_file(&v);
    run.assert_code(exit::INFEASIBLE).assert_no_panic();
    assert_eq!(run.report()["status"], "infeasible");
}

#[test]
fn bad_forbidden_constraints_are_bad_input() {
    for (c, needles) in [
        (
            serde_json::json!({"type": "forbidden-nodes", "nodes": [9]}),
            vec!["constraints[0].nodes[0]", "out of range"],
        ),
        (
            serde_json::json!({"type": "forbidden-nodes", "nodes": [0]}),
            vec!["constraints[0].nodes[0]", "start"],
        ),
        (
            serde_json::json!({"type": "forbidden-nodes", "nodes": [3]}),
            vec!["dest"],
        ),
        (
            serde_json::json!({"type": "forbidden-edges", "edges": [[0, 9]]}),
            vec!["constraints[0].edges[0][1]", "out of range"],
        ),
        (
            serde_json::json!({"type": "forbidden-edges", "edges": [[0, 2]]}),
            vec!["constraints[0].edges[0]", "no edge 0 -> 2"],
        ),
        (
            serde_json::json!({"type": "forbidden-edges", "edges": [[0]]}),
            vec!["edges[0]", "pair"],
        ),
        (
            serde_json::json!({"type": "forbidden-edges", "edge": [[0, 1]]}),
            vec!["edge", "unknown field"],
        ),
    ] {
        let mut v = line();
        v["constraints"] = serde_json::json!([c]);
        let run = solve_file(&v);
        run.assert_code(exit::BAD_INPUT).assert_no_panic();
        run.assert_stderr_has(&needles);
    }
}

//! `forbidden-nodes` and `forbidden-edges`: every exact strategy against a brute force
//! on the graph without the forbidden parts, and their bad inputs.

use std::ffi::OsStr;

use copath::{PluginOptions, Status};
use proptest::prelude::*;

use crate::common::cases::{self, Case, Costs, GraphSpec};
use crate::common::{LIMITS, close, copath, exit, registry, tempdir, write_json};

/// Graphs on 2 to 9 nodes, up to 4 mandatory nodes, up to 2 forbidden nodes (a
/// mandatory one among them makes the case infeasible) and up to 3 forbidden edges.
fn case() -> impl Strategy<Value = Case> {
    let spec = GraphSpec {
        edges: |n| n..=4 * n,
        ..GraphSpec::new(2..=9, Costs::Halves)
    };
    cases::forbidden(cases::mandatory(cases::graph(spec), 4, false), 2, 3, false)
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
    #![proptest_config(crate::common::proptest_config(96))]

    #[test]
    fn every_strategy_avoids_what_is_forbidden(c in case()) {
        let inst = c.instance();
        let optimum = c.optimum();
        let bounder = registry().build_bounder("local-search", &PluginOptions::new()).unwrap();
        for &(name, opts) in STRATEGIES {
            let mut o = PluginOptions::new();
            for &(k, v) in opts {
                o.set(k, v);
            }
            let s = registry().build_strategy(name, &o).unwrap();
            let r = copath::solve(&inst, s.as_ref(), Some(bounder.as_ref()), LIMITS)
                .map_err(|e| TestCaseError::fail(format!("{name} {opts:?}: {e}")))?;
            if let Some(optimum) = optimum {
                prop_assert_eq!(r.status, Status::Optimal, "{} {:?}: {:?}", name, opts, r);
                let cost = c.check_walk(&r)
                    .map_err(|e| TestCaseError::fail(format!("{name} {opts:?}: {e}")))?;
                prop_assert!(close(cost, optimum), "{} {:?}: {} vs {}", name, opts, cost, optimum);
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

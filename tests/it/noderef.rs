//! The node-reference contract on CSV edge lists: ids are any strings, and a bare
//! reference — on the command line, in the instance JSON, in constraints and in
//! mission events — is the CSV id, not the node's index (issue 14).

use std::path::Path;

use copath::framework::mission::{Event, Mission};
use copath::{Instance, PluginOptions};
use serde_json::{Value, json};

use crate::common::{LIMITS, copath_in, exit, registry, tempdir, write, write_json};

/// A line `depot - a - b - c` (cost 1 a step) with a detour `depot - c` (10).
fn line(dir: &Path) {
    write(
        dir,
        "roads.csv",
        "source,target,cost\ndepot,a,1\na,b,1\nb,c,1\ndepot,c,10\n",
    );
}

/// A square `depot - a - b - c - depot` (cost 1 a side), `a` named `Shop A` in the
/// node file.
fn square(dir: &Path) {
    write(
        dir,
        "sq.csv",
        "from,to,cost\ndepot,a,1\na,b,1\nb,c,1\nc,depot,1\n",
    );
    write(
        dir,
        "sq.nodes.csv",
        "id,x,y,name\ndepot,0,0,\na,1,0,Shop A\nb,1,1,\nc,0,1,\n",
    );
}

fn solve_flags(dir: &Path, graph: &str, flags: &[&str]) -> crate::common::Run {
    let mut args = vec!["solve", "--graph", graph];
    args.extend_from_slice(flags);
    args.extend_from_slice(&["--time-limit", "10"]);
    copath_in(dir, &args)
}

fn solve_json(dir: &Path, instance: &Value) -> crate::common::Run {
    write_json(dir, "i.json", instance);
    copath_in(dir, ["solve", "i.json", "--time-limit", "10"])
}

#[test]
fn csv_string_ids_name_nodes_on_the_command_line() {
    let dir = tempdir();
    line(dir.path());
    let flags = ["--start", "depot", "--dest", "c", "--mandatory", "b,a"];
    let run = solve_flags(dir.path(), "roads.csv", &flags);
    run.assert_no_panic().assert_code(exit::SOLVED);
    let r = run.report();
    assert_eq!(r["cost"], 3.0);
    assert_eq!(r["ids"], json!(["depot", "a", "b", "c"]));
    // `name:` still works: a CSV node without a name in a node file is named by its id.
    let named = solve_flags(
        dir.path(),
        "roads.csv",
        &[
            "--start",
            "name:depot",
            "--dest",
            "c",
            "--mandatory",
            "a,name:b",
        ],
    );
    named.assert_no_panic().assert_code(exit::SOLVED);
    assert_eq!(named.report()["path"], r["path"]);
    // The text report shows the CSV ids.
    let mut text = flags.to_vec();
    text.extend_from_slice(&["--format", "text"]);
    let t = solve_flags(dir.path(), "roads.csv", &text);
    t.assert_code(exit::SOLVED);
    assert!(
        t.stdout
            .contains("path         0 (depot) 1 (a) 2 (b) 3 (c)"),
        "{}",
        t.stdout
    );
}

#[test]
fn csv_string_ids_name_nodes_in_instance_json() {
    let dir = tempdir();
    line(dir.path());
    let run = solve_json(
        dir.path(),
        &json!({"graph_file": "roads.csv", "start": "depot", "dest": "c", "mandatory": ["b"],
            "constraints": [{"type": "mandatory", "nodes": ["a"]}]}),
    );
    run.assert_no_panic().assert_code(exit::SOLVED);
    let r = run.report();
    assert_eq!(r["cost"], 3.0);
    assert_eq!(r["path"], json!([0, 1, 2, 3]));
    assert_eq!(r["ids"], json!(["depot", "a", "b", "c"]));
}

/// CSV ids 100, 200, 300 on the nodes numbered 1, 2, 0: a bare integer, on the
/// command line or as a JSON number, is the CSV id.
#[test]
fn bare_integers_on_a_csv_graph_are_csv_ids_not_indices() {
    let dir = tempdir();
    write(dir.path(), "n.csv", "from,to,cost\n300,100,1\n100,200,1\n");
    let run = solve_flags(
        dir.path(),
        "n.csv",
        &["--start", "100", "--dest", "300", "--mandatory", "200"],
    );
    run.assert_no_panic().assert_code(exit::SOLVED);
    let r = run.report();
    assert_eq!(r["cost"], 3.0);
    assert_eq!(r["path"], json!([1, 2, 1, 0]));
    assert_eq!(r["ids"], json!(["100", "200", "100", "300"]));
    let by_json = solve_json(
        dir.path(),
        &json!({"graph_file": "n.csv", "start": 100, "dest": "300", "mandatory": [200]}),
    );
    by_json.assert_no_panic().assert_code(exit::SOLVED);
    assert_eq!(by_json.report()["path"], r["path"]);
    // Index 2 is no CSV id: not silently the node numbered 2.
    solve_json(
        dir.path(),
        &json!({"graph_file": "n.csv", "start": 100, "dest": 2}),
    )
    .assert_no_panic()
    .assert_code(exit::BAD_INPUT)
    .assert_stderr_has(&["i.json", "dest", "no node has CSV id `2`"]);
}

#[test]
fn an_unknown_csv_id_is_an_input_error_naming_it() {
    let dir = tempdir();
    line(dir.path());
    solve_flags(
        dir.path(),
        "roads.csv",
        &["--start", "depot", "--dest", "3"],
    )
    .assert_no_panic()
    .assert_code(exit::BAD_INPUT)
    .assert_no_report()
    .assert_stderr_has(&["--dest", "`3`", "no node has CSV id"]);
    solve_flags(
        dir.path(),
        "roads.csv",
        &[
            "--start",
            "depot",
            "--dest",
            "c",
            "--mandatory",
            "a,harbour",
        ],
    )
    .assert_no_panic()
    .assert_code(exit::BAD_INPUT)
    .assert_stderr_has(&["--mandatory", "`harbour`"]);
    solve_json(
        dir.path(),
        &json!({"graph_file": "roads.csv", "start": "depot", "dest": "nowhere"}),
    )
    .assert_no_panic()
    .assert_code(exit::BAD_INPUT)
    .assert_stderr_has(&["i.json", "dest", "`nowhere`"]);
}

#[test]
fn constraints_name_nodes_by_csv_id_and_name() {
    let dir = tempdir();
    square(dir.path());
    // Serve a and c from the depot, c first, never through b.
    let run = solve_json(
        dir.path(),
        &json!({"graph_file": "sq.csv", "start": "depot", "dest": "depot",
        "constraints": [
            {"type": "precedence", "pairs": [["c", "name:Shop A"]]},
            {"type": "forbidden-nodes", "nodes": ["b"]},
            {"type": "time-windows", "windows": [{"node": "name:Shop A", "close": 100}]},
            {"type": "capacity", "capacity": 2, "demands": [{"node": "c", "load": 1}]},
        ]}),
    );
    run.assert_no_panic().assert_code(exit::SOLVED);
    let r = run.report();
    assert_eq!(r["cost"], 4.0);
    assert_eq!(r["order"], json!([3, 1]));
    assert_eq!(r["ids"], json!(["depot", "c", "depot", "a", "depot"]));
    assert_eq!(r["names"]["1"], "Shop A");
}

#[test]
fn bad_references_in_constraints_name_the_field() {
    let dir = tempdir();
    square(dir.path());
    let cases = [
        (
            json!({"type": "precedence", "pairs": [["c", "zz"]]}),
            "constraints[0].pairs[0][1]",
            "`zz`",
        ),
        (
            json!({"type": "time-windows", "windows": [{"node": "name:Nobody"}]}),
            "constraints[0].windows[0].node",
            "no node is named `Nobody`",
        ),
        (
            json!({"type": "capacity", "capacity": 5, "demands": [{"node": 7, "load": 1}]}),
            "constraints[0].demands[0].node",
            "no node has CSV id `7`",
        ),
        (
            json!({"type": "forbidden-edges", "edges": [["a", "osm:5"]]}),
            "constraints[0].edges[0][1]",
            "no OSM ids",
        ),
        (
            json!({"type": "ordered", "nodes": ["a", null]}),
            "nodes[1]",
            "not a node id",
        ),
    ];
    for (c, field, message) in cases {
        solve_json(
            dir.path(),
            &json!({"graph_file": "sq.csv", "start": "depot", "dest": "depot",
                "constraints": [c]}),
        )
        .assert_no_panic()
        .assert_code(exit::BAD_INPUT)
        .assert_stderr_has(&["i.json", field, message]);
    }
}

/// Mission events name nodes as instances do, and the log names them by CSV id, so
/// that it reads back on the same graph.
#[test]
fn mission_events_on_a_csv_graph_take_csv_ids_and_log_them() {
    let dir = tempdir();
    square(dir.path());
    let text = json!({"graph_file": "sq.csv", "start": "depot", "dest": "depot",
        "mandatory": ["b"],
        "constraints": [{"type": "time-windows", "windows": [{"node": "b", "close": 50}]}]})
    .to_string();
    let inst = Instance::from_json_str(&text, &dir.path().join("i.json")).unwrap();
    let g = std::sync::Arc::clone(inst.graph());
    let dp = registry()
        .build_strategy("dp", &PluginOptions::new())
        .unwrap();
    let mut m = Mission::new(inst.clone()).unwrap();
    m.replan(dp.as_ref(), None, LIMITS).unwrap();
    let batch = [
        json!({"type": "add", "nodes": ["c"], "windows": [{"node": "c", "close": 60}]}),
        json!({"type": "block", "edges": [["name:Shop A", "b"]]}),
    ];
    let events: Vec<Event> = batch
        .iter()
        .map(|e| Event::from_json(e, &g).unwrap())
        .collect();
    assert_eq!(
        events[1],
        Event::Block {
            edges: vec![(1, 2)],
            nodes: vec![]
        }
    );
    m.apply(&events).unwrap();
    let plan = m.replan(dp.as_ref(), None, LIMITS).unwrap().clone();
    assert_eq!(
        plan.report.ids,
        Some(["depot", "c", "b", "c", "depot"].map(String::from).to_vec())
    );
    let logged: Vec<Value> = m.log()[0].iter().map(|e| e.to_json(&g)).collect();
    assert_eq!(logged[0]["nodes"], json!(["c"]));
    assert_eq!(logged[0]["windows"][0]["node"], "c");
    assert_eq!(logged[1]["edges"], json!([["a", "b"]]));
    // The log reads back as it was.
    let again: Vec<Event> = logged
        .iter()
        .map(|e| Event::from_json(e, &g).unwrap())
        .collect();
    assert_eq!(again, m.log()[0]);
    let restored = Mission::restore(inst, &[again]).unwrap();
    assert_eq!(
        restored.instance().unwrap().to_json(),
        m.instance().unwrap().to_json()
    );
    // A bad reference in an event's constraint field names it.
    let e = Event::from_json(
        &json!({"type": "add", "nodes": ["c"], "windows": [{"node": "zz"}]}),
        &g,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("windows[0].node") && e.contains("`zz`"), "{e}");
}

/// Every built-in constraint that names nodes declares where, so that each takes node
/// references: built by reference on a CSV graph, it is the constraint built by node
/// id.
#[test]
fn every_builtin_constraint_takes_node_references() {
    let dir = tempdir();
    square(dir.path());
    let g = copath::framework::formats::read_graph(&dir.path().join("sq.csv")).unwrap();
    // depot 0, a 1, b 2, c 3.
    let cases = [
        (
            json!({"type": "mandatory", "nodes": ["a", "name:Shop A", "c"]}),
            json!({"type": "mandatory", "nodes": [1, 1, 3]}),
        ),
        (
            json!({"type": "forbidden-nodes", "nodes": ["b"]}),
            json!({"type": "forbidden-nodes", "nodes": [2]}),
        ),
        (
            json!({"type": "forbidden-edges", "edges": [["a", "b"], ["c", "depot"]]}),
            json!({"type": "forbidden-edges", "edges": [[1, 2], [3, 0]]}),
        ),
        (
            json!({"type": "ordered", "nodes": ["c", "a"]}),
            json!({"type": "ordered", "nodes": [3, 1]}),
        ),
        (
            json!({"type": "precedence", "pairs": [["a", "c"], ["c", "b"]]}),
            json!({"type": "precedence", "pairs": [[1, 3], [3, 2]]}),
        ),
        (
            json!({"type": "time-windows", "windows": [{"node": "b", "close": 9}]}),
            json!({"type": "time-windows", "windows": [{"node": 2, "close": 9}]}),
        ),
        (
            json!({"type": "capacity", "capacity": 2, "demands": [{"node": "c", "load": 1}]}),
            json!({"type": "capacity", "capacity": 2, "demands": [{"node": 3, "load": 1}]}),
        ),
        (
            json!({"type": "budget", "max": 3}),
            json!({"type": "budget", "max": 3}),
        ),
    ];
    let r = registry();
    for (by_ref, by_id) in &cases {
        let built = r.build_constraint_on(by_ref, &g).unwrap();
        assert_eq!(
            built.to_json(),
            r.build_constraint(by_id).unwrap().to_json(),
            "{by_ref}"
        );
    }
    let mut covered: Vec<&str> = cases
        .iter()
        .map(|(c, _)| c["type"].as_str().unwrap())
        .collect();
    let mut builtin: Vec<&str> = copath::BUILTIN_PLUGINS
        .iter()
        .filter(|(kind, _)| *kind == "constraint")
        .map(|(_, name)| *name)
        .collect();
    covered.sort_unstable();
    builtin.sort_unstable();
    assert_eq!(
        covered, builtin,
        "a built-in constraint type is not covered"
    );
}

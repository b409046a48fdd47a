//! Bad input through the CLI: a clear message that names the file, field or node, the
//! exact exit code, no report on stdout (only the JSON Lines record of the failed
//! file), and never a panic.

use std::path::Path;

use serde_json::json;

use crate::common::{Run, copath, copath_in, exit, graph_json, tempdir, write, write_json};

/// Runs `copath solve FILE` and checks the bad-input contract: exit 3, no report,
/// no panic, the file named on stderr along with every needle.
fn refused(file: &Path, needles: &[&str]) -> Run {
    let run = copath([std::ffi::OsStr::new("solve"), file.as_os_str()]);
    run.assert_code(exit::BAD_INPUT).assert_no_panic();
    run.assert_no_report();
    let shown = file.display().to_string();
    run.assert_stderr_has(&[&shown]).assert_stderr_has(needles);
    assert!(run.stderr.starts_with("copath: error: "), "{run:#?}");
    run
}

/// A valid two-node instance, to be spoiled by each test.
fn base() -> serde_json::Value {
    json!({
        "graph": graph_json(2, false, &[(0, 1, 1.0)]),
        "start": 0,
        "dest": 1,
        "constraints": [{"type": "mandatory", "nodes": [1]}],
    })
}

#[test]
fn base_instance_is_fine() {
    // Guards the other tests: their failure comes from what they spoil.
    let dir = tempdir();
    let f = write_json(dir.path(), "ok.json", &base());
    let run = copath([std::ffi::OsStr::new("solve"), f.as_os_str()]);
    run.assert_code(exit::SOLVED).assert_no_panic();
    assert_eq!(run.report()["cost"].as_f64(), Some(1.0));
}

#[test]
fn truncated_json() {
    let dir = tempdir();
    let full = serde_json::to_string(&base()).unwrap();
    let f = write(dir.path(), "cut.json", &full[..full.len() / 2]);
    refused(&f, &["truncated", "line 1"]);
    let f = write(dir.path(), "empty.json", "");
    refused(&f, &["truncated"]);
}

#[test]
fn non_utf8_json() {
    let dir = tempdir();
    let mut bytes = br#"{"name": ""#.to_vec();
    bytes.extend_from_slice(&[0xff, 0xfe, 0xc3]);
    bytes.extend_from_slice(br#"", "graph": {"nodes": [{"id": 0}]}, "start": 0, "dest": 0}"#);
    let f = write(dir.path(), "latin.json", &bytes);
    refused(&f, &["UTF-8", "byte 10"]);
}

#[test]
fn missing_start_and_dest() {
    let dir = tempdir();
    for field in ["start", "dest"] {
        let mut v = base();
        v.as_object_mut().unwrap().remove(field);
        let f = write_json(dir.path(), &format!("no-{field}.json"), &v);
        refused(&f, &[&format!("missing field `{field}`")]);
    }
}

#[test]
fn node_ids_out_of_range_name_the_field() {
    let dir = tempdir();
    type Spoil = (
        &'static str,
        fn(&mut serde_json::Value),
        &'static [&'static str],
    );
    let spoil: [Spoil; 5] = [
        (
            "start",
            |v| v["start"] = json!(5),
            &["invalid start", "node 5", "out of range"],
        ),
        (
            "dest",
            |v| v["dest"] = json!(2),
            &["invalid dest", "node 2", "out of range"],
        ),
        (
            "edge-to",
            |v| v["graph"]["edges"][0]["to"] = json!(7),
            &["graph.edges[0].to", "node 7", "out of range"],
        ),
        (
            "edge-from",
            |v| {
                v["graph"]["edges"] =
                    json!([{"from": 0, "to": 1, "cost": 1.0}, {"from": 9, "to": 0, "cost": 1.0}]);
            },
            &["graph.edges[1].from", "node 9"],
        ),
        (
            "mandatory",
            |v| v["constraints"][0]["nodes"] = json!([1, 9]),
            &["constraints[0].nodes[1]", "node 9", "out of range"],
        ),
    ];
    for (name, f, needles) in spoil {
        let mut v = base();
        f(&mut v);
        let file = write_json(dir.path(), &format!("{name}.json"), &v);
        refused(&file, needles);
    }
}

#[test]
fn bad_mandatory_entries_name_the_field() {
    let dir = tempdir();
    let mut v = base();
    v["constraints"] =
        json!([{"type": "mandatory", "nodes": [1]}, {"type": "mandatory", "nodes": [0, -1]}]);
    let f = write_json(dir.path(), "neg-id.json", &v);
    refused(&f, &["constraints[1].nodes[1]", "`-1`"]);
    v["constraints"] = json!([{"type": "mandatory"}]);
    let f = write_json(dir.path(), "no-nodes.json", &v);
    refused(&f, &["constraints[0].nodes", "missing"]);
}

#[test]
fn negative_cost() {
    let dir = tempdir();
    let mut v = base();
    v["graph"]["edges"][0]["cost"] = json!(-2.5);
    let f = write_json(dir.path(), "neg.json", &v);
    refused(&f, &["graph.edges[0].cost", "-2.5", "negative"]);
}

#[test]
fn nan_and_infinite_costs_in_json() {
    // JSON cannot spell NaN or infinity: the literal `NaN` is a syntax error, and
    // `1e999` overflows f64 and must be refused, not read as +inf.
    let dir = tempdir();
    let text = serde_json::to_string(&base()).unwrap();
    assert!(text.contains(r#""cost":1.0"#), "{text}");
    for (name, lit) in [
        ("nan", "NaN"),
        ("inf", "1e999"),
        ("neginf", "-1e999"),
        ("infinity", "Infinity"),
    ] {
        let spoiled = text.replace(r#""cost":1.0"#, &format!(r#""cost":{lit}"#));
        let f = write(dir.path(), &format!("{name}.json"), spoiled);
        refused(&f, &["line 1", "column"]);
    }
}

#[test]
fn nan_and_infinite_costs_in_dimacs() {
    let dir = tempdir();
    for (name, cost, needle) in [
        ("nan", "nan", "NaN"),
        ("inf", "inf", "inf"),
        ("neg", "-3", "negative"),
    ] {
        write(
            dir.path(),
            &format!("{name}.gr"),
            format!("c bad\np sp 3 2\na 1 2 4\na 2 3 {cost}\n"),
        );
        let inst = write_json(
            dir.path(),
            &format!("{name}.json"),
            &json!({"graph_file": format!("{name}.gr"), "start": 0, "dest": 2}),
        );
        let gr = format!("{name}.gr");
        refused(&inst, &[&gr, "line 4", needle, "edge 1->2 cost"]);
    }
}

#[test]
fn dimacs_graph_is_not_an_instance() {
    let dir = tempdir();
    let f = write(dir.path(), "road.gr", "p sp 2 1\na 1 2 3\n");
    refused(
        &f,
        &[
            "this is a graph file",
            "graph_file",
            "--graph/--start/--dest",
        ],
    );
}

#[test]
fn unknown_constraint_type_lists_known_types() {
    let dir = tempdir();
    let mut v = base();
    v["constraints"] =
        json!([{"type": "mandatory", "nodes": [1]}, {"type": "teleport", "nodes": [1]}]);
    let f = write_json(dir.path(), "teleport.json", &v);
    refused(
        &f,
        &["unknown constraint type `teleport`", "known:", "mandatory"],
    );
}

#[test]
fn unreadable_files() {
    let dir = tempdir();
    let missing = dir.path().join("does-not-exist.json");
    refused(&missing, &["cannot read"]);
    // A folder is not a readable file either.
    let folder = dir.path().join("folder.json");
    std::fs::create_dir(&folder).unwrap();
    refused(&folder, &["cannot read"]);
    // A graph_file that does not exist names that file.
    let inst = write_json(
        dir.path(),
        "dangling.json",
        &json!({"graph_file": "nowhere.gr", "start": 0, "dest": 0}),
    );
    refused(&inst, &["cannot read", "nowhere.gr"]);
}

#[test]
fn tsplib_with_unknown_edge_weight_type() {
    let dir = tempdir();
    let f = write(
        dir.path(),
        "xray.tsp",
        "NAME: xray\nTYPE: TSP\nDIMENSION: 3\nEDGE_WEIGHT_TYPE: XRAY1\nNODE_COORD_SECTION\n1 0 0\n2 1 1\n3 2 2\nEOF\n",
    );
    refused(&f, &["line 4", "EDGE_WEIGHT_TYPE", "XRAY1", "EUC_2D"]);
}

#[test]
fn unknown_plugin_names_list_known_ones() {
    let dir = tempdir();
    let f = write_json(dir.path(), "ok.json", &base());
    let run = copath([
        std::ffi::OsStr::new("solve"),
        "--strategy".as_ref(),
        "warp".as_ref(),
        f.as_os_str(),
    ]);
    run.assert_code(exit::BAD_INPUT).assert_no_panic();
    run.assert_stderr_has(&["unknown strategy `warp`", "known:", "dp", "auto"]);
    assert!(run.stdout.is_empty());
    let run = copath([
        std::ffi::OsStr::new("solve"),
        "--bounder".as_ref(),
        "oracle".as_ref(),
        f.as_os_str(),
    ]);
    run.assert_code(exit::BAD_INPUT).assert_no_panic();
    run.assert_stderr_has(&["unknown bounder `oracle`", "known:", "none"]);
}

#[test]
fn bad_flags_are_usage_errors() {
    let dir = tempdir();
    let f = write_json(dir.path(), "ok.json", &base());
    let f = f.to_str().unwrap();
    for (args, needle) in [
        (vec!["--time-limit", "soon"], "--time-limit"),
        (vec!["--time-limit=-1"], "--time-limit"),
        (vec!["--time-limit", "inf"], "--time-limit"),
        (vec!["--time-limit", "NaN"], "--time-limit"),
        (vec!["--node-limit", "many"], "--node-limit"),
        (vec!["--format", "xml"], "--format"),
        (vec!["--option", "memory"], "KEY=VALUE"),
    ] {
        let mut all = vec!["solve"];
        all.extend(&args);
        all.push(f);
        let run = copath(&all);
        run.assert_code(exit::USAGE)
            .assert_no_panic()
            .assert_stderr_has(&[needle]);
        assert!(run.stdout.is_empty(), "{run:#?}");
    }
    // No file at all, or no subcommand.
    copath(["solve"]).assert_code(exit::USAGE).assert_no_panic();
    copath::<[&str; 0], &str>([])
        .assert_code(exit::USAGE)
        .assert_no_panic();
}

#[test]
fn a_bad_file_does_not_stop_the_others() {
    let dir = tempdir();
    write_json(dir.path(), "a.json", &base());
    write(dir.path(), "b.json", "{");
    write_json(dir.path(), "c.json", &base());
    let run = copath_in(dir.path(), ["solve", "a.json", "b.json", "c.json"]);
    run.assert_code(exit::BAD_INPUT)
        .assert_no_panic()
        .assert_stderr_has(&["b.json"]);
    // The failed file keeps its place in the stream, as a line of its own.
    let lines: Vec<_> = run
        .json_lines()
        .iter()
        .map(|r| (r["instance"].clone(), r["status"].clone()))
        .collect();
    assert_eq!(
        lines,
        [
            (json!("a.json"), json!("optimal")),
            (json!("b.json"), json!("error")),
            (json!("c.json"), json!("optimal"))
        ]
    );
}

//! The command line as a tool: typed and strict plugin options, `--skip`, one name for
//! the time limit, pipes (standard input, a closed standard output), the graph-file
//! hint, JSON and text output, and the exit codes in `--help`.

use std::path::PathBuf;

use serde_json::{Value, json};

use crate::common::{
    copath, copath_bin, copath_in, copath_stdin, exit, graph_json, tempdir, write, write_json,
};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A small instance with named nodes: 0 -> 3 through mandatory 1 and 2.
fn named() -> Value {
    let mut g = graph_json(
        4,
        false,
        &[
            (0, 1, 1.0),
            (1, 2, 1.0 / 3.0),
            (2, 3, 1.0),
            (0, 3, 10.0),
            (0, 2, 2.0),
        ],
    );
    g["nodes"][1]["name"] = json!("mill");
    g["nodes"][2]["name"] = json!("well");
    json!({
        "graph": g,
        "start": 0,
        "dest": 3,
        "constraints": [{"type": "mandatory", "nodes": [2, 1]}],
    })
}

fn solve_args<'a>(file: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut v = vec!["solve", file, "--time-limit", "20"];
    v.extend_from_slice(extra);
    v
}

#[test]
fn unknown_and_mistyped_options_are_refused_naming_the_plugin_and_its_keys() {
    let dir = tempdir();
    let f = write_json(dir.path(), "a.json", &named());
    let file = f.to_str().unwrap();
    let run = copath(solve_args(
        file,
        &["--strategy", "dp", "--option", "memroy=5"],
    ));
    run.assert_code(exit::BAD_INPUT)
        .assert_no_panic()
        .assert_stderr_has(&[
            "--option memroy=... is not used by strategy dp or bounder none",
            "strategy dp takes memory",
            "bounder none takes no options",
        ]);
    assert!(run.stdout.is_empty(), "{run:#?}");
    // A value of the wrong type for a declared option.
    for (opt, needle) in [
        ("memory=lots", "`lots` is not a whole number"),
        ("memory=-3", "`-3` is not a whole number"),
    ] {
        copath(solve_args(file, &["--strategy", "dp", "--option", opt]))
            .assert_code(exit::BAD_INPUT)
            .assert_stderr_has(&[needle, "option `memory` of strategy dp"]);
    }
    copath(solve_args(
        file,
        &["--strategy", "bnb", "--lower-bound", "pie"],
    ))
    .assert_code(exit::BAD_INPUT)
    .assert_stderr_has(&["--lower-bound", "`pie` is not one of one-tree, pi, none"]);
    copath(solve_args(
        file,
        &["--strategy", "milp", "--option", "mip-gap=big"],
    ))
    .assert_code(exit::BAD_INPUT)
    .assert_stderr_has(&["mip-gap", "not a finite number"]);
    copath(solve_args(
        file,
        &["--strategy", "bnc", "--option", "plunge=yes"],
    ))
    .assert_code(exit::BAD_INPUT)
    .assert_stderr_has(&["plunge", "not a bool"]);
    // The same options, well typed, run.
    for extra in [
        &["--strategy", "dp", "--option", "memory=64"][..],
        &[
            "--strategy",
            "bnb",
            "--lower-bound",
            "pi",
            "--option",
            "root-iterations=5",
        ],
        &[
            "--strategy",
            "milp",
            "--option",
            "mip-gap=0",
            "--option",
            "formulation=graph",
        ],
        &[
            "--strategy",
            "auto",
            "--option",
            "memory=64",
            "--option",
            "child-iterations=3",
        ],
        &["--bounder", "local-search", "--option", "kicks=2"],
    ] {
        let run = copath(solve_args(file, extra));
        run.assert_code(exit::SOLVED);
        assert_eq!(run.report()["status"], "optimal", "{extra:?}");
    }
}

#[test]
fn lower_bound_on_a_strategy_without_one_is_refused_in_solve_and_bench() {
    let dir = tempdir();
    let f = write_json(dir.path(), "a.json", &named());
    let file = f.to_str().unwrap();
    for strategy in ["dp", "astar-mst", "milp"] {
        copath(solve_args(
            file,
            &["--strategy", strategy, "--lower-bound", "pi"],
        ))
        .assert_code(exit::BAD_INPUT)
        .assert_stderr_has(&[
            &format!("--lower-bound is not used by strategy {strategy}"),
            "taken by strategy auto, strategy bnb",
        ]);
    }
    let out = dir.path().join("out");
    for strategies in ["dp:pi", "milp:one-tree"] {
        copath([
            "bench",
            "--instances",
            file,
            "--strategies",
            strategies,
            "--out",
            out.to_str().unwrap(),
        ])
        .assert_code(exit::BAD_INPUT)
        .assert_stderr_has(&["takes no lower bound", "auto and bnb"]);
        assert!(!out.exists());
    }
}

#[test]
fn bench_takes_time_limit_and_the_old_timeout() {
    let dir = tempdir();
    let f = write_json(dir.path(), "a.json", &named());
    for (flag, seconds) in [("--time-limit", "7"), ("--timeout", "9")] {
        let out = dir.path().join(flag.trim_start_matches('-'));
        copath([
            "bench",
            "--instances",
            f.to_str().unwrap(),
            "--strategies",
            "dp",
            flag,
            seconds,
            "--out",
            out.to_str().unwrap(),
        ])
        .assert_code(exit::SOLVED);
        let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
        assert!(
            summary.contains(&format!("{seconds} s")),
            "{flag} {seconds} not in the summary:\n{summary}"
        );
    }
    let help = copath(["bench", "--help"]);
    assert!(help.stdout.contains("--time-limit"), "{}", help.stdout);
}

#[test]
fn unknown_skip_names_are_refused_with_the_lineup() {
    let dir = tempdir();
    let f = write_json(dir.path(), "a.json", &named());
    let file = f.to_str().unwrap();
    let run = copath(["verify", file, "--time-limit", "20", "--skip", "astar"]);
    run.assert_code(exit::BAD_INPUT)
        .assert_no_panic()
        .assert_stderr_has(&["--skip astar", "astar-mst", "milp(graph, "]);
    assert!(run.stdout.is_empty());
    // Names and row labels that exist are left out.
    let run = copath([
        "verify",
        file,
        "--time-limit",
        "20",
        "--format",
        "json",
        "--skip",
        "astar-mst",
        "--skip",
        "milp",
    ]);
    run.assert_code(exit::SOLVED);
    let v = run.report();
    let labels: Vec<&str> = v["rows"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["label"].as_str().unwrap())
        .collect();
    assert!(
        labels.contains(&"dp") && labels.contains(&"bnb"),
        "{labels:?}"
    );
    assert!(
        !labels
            .iter()
            .any(|l| l.starts_with("astar") || l.starts_with("milp")),
        "{labels:?}"
    );
}

#[test]
fn an_instance_reads_from_standard_input() {
    let text = named().to_string();
    let run = copath_stdin(["solve", "-", "--time-limit", "20"], &text);
    run.assert_code(exit::SOLVED).assert_no_panic();
    let r = run.report();
    assert_eq!(r["instance"], "<stdin>");
    assert_eq!(r["status"], "optimal");
    let run = copath_stdin(["verify", "-", "--time-limit", "20"], &text);
    run.assert_code(exit::SOLVED);
    assert!(run.stdout.contains("instance <stdin>"), "{run:#?}");
    // `graph_file` is relative to the working directory.
    let dir = tempdir();
    write_json(dir.path(), "g.json", &named()["graph"]);
    let by_file = json!({"graph_file": "g.json", "start": 0, "dest": 3});
    let mut cmd = std::process::Command::new(copath_bin());
    cmd.current_dir(dir.path())
        .args(["solve", "-", "--time-limit", "20"])
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped());
    let mut child = cmd.spawn().unwrap();
    {
        use std::io::Write as _;
        let mut stdin = child.stdin.take().unwrap();
        stdin.write_all(by_file.to_string().as_bytes()).unwrap();
    }
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(exit::SOLVED));
    let r: Value = serde_json::from_slice(&out.stdout).unwrap();
    // No mandatory nodes: the shortest path 0 -> 1 -> 2 -> 3, read from g.json.
    assert!(
        (r["cost"].as_f64().unwrap() - 7.0 / 3.0).abs() < 1e-9,
        "{r}"
    );
    assert_eq!(r["names"]["1"], "mill");
    // Bad input on stdin is reported as such; `-` twice, or with --svg, is a usage error.
    copath_stdin(["solve", "-", "--time-limit", "5"], "{")
        .assert_code(exit::BAD_INPUT)
        .assert_stderr_has(&["<stdin>"]);
    copath_stdin(["solve", "-", "-"], &text)
        .assert_code(exit::USAGE)
        .assert_stderr_has(&["once"]);
    copath_stdin(["solve", "-", "--svg", "x.svg"], &text).assert_code(exit::USAGE);
}

#[test]
fn a_graph_file_where_an_instance_belongs_says_what_to_do() {
    let dir = tempdir();
    let g = write_json(dir.path(), "g.json", &named()["graph"]);
    let csv = write(dir.path(), "g.csv", "source,target,cost\n0,1,1\n");
    let hint = "this is a graph file; write an instance that names it in graph_file, or use \
                --graph/--start/--dest";
    for file in [&g, &csv] {
        copath(["solve", file.to_str().unwrap()])
            .assert_code(exit::BAD_INPUT)
            .assert_stderr_has(&[hint, file.to_str().unwrap()]);
        copath(["verify", file.to_str().unwrap()])
            .assert_code(exit::BAD_INPUT)
            .assert_stderr_has(&[hint]);
    }
    copath_stdin(["solve", "-"], &named()["graph"].to_string())
        .assert_code(exit::BAD_INPUT)
        .assert_stderr_has(&[hint]);
    // A missing graph file is missing, not a graph.
    let run = copath(["solve", dir.path().join("none.csv").to_str().unwrap()]);
    run.assert_code(exit::BAD_INPUT);
    assert!(!run.stderr.contains(hint), "{run:#?}");
    // A real instance next to it still solves.
    let i = write_json(dir.path(), "i.json", &named());
    copath(["solve", i.to_str().unwrap(), "--time-limit", "20"]).assert_code(exit::SOLVED);
}

#[test]
fn a_closed_stdout_ends_quietly_with_status_0() {
    let dir = tempdir();
    let f = write_json(dir.path(), "a.json", &named());
    // Enough reports that some are written after the reader has gone.
    let files: Vec<PathBuf> = (0..64).map(|_| f.clone()).collect();
    let mut child = std::process::Command::new(copath_bin())
        .arg("solve")
        .args(&files)
        .args(["--time-limit", "20"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // `| head -0`: the reader closes its end before reading anything.
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "stderr: {stderr}");
    assert!(stderr.is_empty(), "not quiet: {stderr}");
    // The same for `list` and a graph written to stdout.
    for args in [
        &["list", "--verbose"][..],
        &["gen", "graph", "--kind", "grid", "--nodes", "40000"],
    ] {
        let mut child = std::process::Command::new(copath_bin())
            .args(args)
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take());
        let out = child.wait_with_output().unwrap();
        assert_eq!(out.status.code(), Some(0), "{args:?}");
        assert!(
            out.stderr.is_empty(),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

#[test]
fn a_failed_instance_is_a_line_of_the_json_stream() {
    let dir = tempdir();
    let good = write_json(dir.path(), "good.json", &named());
    let broken = write(dir.path(), "broken.json", "{\"start\": 0");
    let missing = dir.path().join("missing.json");
    let run = copath([
        "solve",
        good.to_str().unwrap(),
        broken.to_str().unwrap(),
        missing.to_str().unwrap(),
        good.to_str().unwrap(),
        "--time-limit",
        "20",
    ]);
    run.assert_code(exit::BAD_INPUT).assert_no_panic();
    let lines = run.json_lines();
    assert_eq!(lines.len(), 4, "{run:#?}");
    let statuses: Vec<&str> = lines
        .iter()
        .map(|l| l["status"].as_str().unwrap())
        .collect();
    assert_eq!(statuses, ["optimal", "error", "error", "optimal"]);
    for (line, file) in [(&lines[1], &broken), (&lines[2], &missing)] {
        assert_eq!(line["instance"], file.to_str().unwrap());
        assert_eq!(line["schema"], 1);
        let message = line["message"].as_str().unwrap();
        assert!(
            run.stderr.contains(message),
            "the line carries the message printed on stderr: {message}"
        );
    }
    // verify --format json too, with the other instances' checks.
    let run = copath([
        "verify",
        good.to_str().unwrap(),
        missing.to_str().unwrap(),
        "--format",
        "json",
        "--time-limit",
        "20",
    ]);
    run.assert_code(exit::BAD_INPUT);
    let lines = run.json_lines();
    assert_eq!(lines.len(), 2, "{run:#?}");
    assert_eq!(lines[0]["verdict"], "agree");
    assert_eq!(lines[1]["status"], "error");
    assert_eq!(lines[1]["instance"], missing.to_str().unwrap());
}

#[test]
fn the_json_report_names_what_ran_and_how_long_it_took() {
    let dir = tempdir();
    let f = write_json(dir.path(), "a.json", &named());
    let file = f.to_str().unwrap();
    let report = |extra: &[&str]| copath(solve_args(file, extra)).report();
    let r = report(&[]);
    assert_eq!(r["schema"], 1);
    assert_eq!(r["strategy"], "auto");
    assert_eq!(r["delegate"], "dp", "auto runs dp on two mandatory nodes");
    assert_eq!(r["lower_bound_kind"], "dp");
    let wall = r["wall_ms"].as_f64().unwrap();
    let parts =
        r["stats"]["closure_ms"].as_f64().unwrap() + r["stats"]["search_ms"].as_f64().unwrap();
    assert!(
        wall >= parts,
        "wall_ms {wall} covers closure and search ({parts})"
    );
    assert_eq!(r["names"], json!({"1": "mill", "2": "well"}));
    assert!(r.get("osm_ids").is_none(), "no OSM ids on this graph");
    let r = report(&["--strategy", "bnb"]);
    assert_eq!(r["lower_bound_kind"], "one-tree");
    assert_eq!(r["delegate"], Value::Null);
    assert_eq!(
        report(&["--strategy", "bnb", "--lower-bound", "pi"])["lower_bound_kind"],
        "pi"
    );
    assert_eq!(
        report(&["--strategy", "astar-mst"])["lower_bound_kind"],
        "mst"
    );
    assert_eq!(report(&["--strategy", "milp"])["lower_bound_kind"], "lp");
    // An imported map: one OSM id per path node.
    let osm = tempdir();
    std::fs::copy(
        crate::common::data_dir().join("osm/test.osm.pbf"),
        osm.path().join("t.osm.pbf"),
    )
    .unwrap();
    let g = copath::framework::formats::read_graph(&osm.path().join("t.osm.pbf")).unwrap();
    let o = |u: u32| g.osm_id(u).unwrap();
    write_json(
        osm.path(),
        "i.json",
        &json!({"graph_file": "t.osm.pbf", "start": o(0), "dest": o(40),
            "constraints": [{"type": "mandatory", "nodes": [o(10), o(20)]}]}),
    );
    let run = copath_in(osm.path(), ["solve", "i.json", "--time-limit", "20"]);
    run.assert_code(exit::SOLVED);
    let r = run.report();
    let path = r["path"].as_array().unwrap();
    let ids = r["osm_ids"].as_array().unwrap();
    assert_eq!(ids.len(), path.len());
    assert!(ids.iter().all(Value::is_i64), "{ids:?}");
}

#[test]
fn text_output_is_for_people() {
    let dir = tempdir();
    let f = write_json(dir.path(), "a.json", &named());
    let run = copath(solve_args(f.to_str().unwrap(), &["--format", "text"]));
    run.assert_code(exit::SOLVED);
    let t = &run.stdout;
    // 0 -> 1 -> 2 -> 3 costs 2 + 1/3: rounded, not 2.3333333333333335.
    assert!(t.contains("cost         2.33333\n"), "{t}");
    assert!(t.contains("lower bound  2.33333 (dp)\n"), "{t}");
    assert!(t.contains("gap          0 %\n"), "{t}");
    assert!(
        t.contains("strategy     auto -> dp (bounder none)\n"),
        "{t}"
    );
    assert!(t.contains("order        1 (mill) 2 (well)\n"), "{t}");
    assert!(
        t.contains("served       1 (mill) at step 1/3, 2 (well) at step 2/3\n"),
        "{t}"
    );
    assert!(t.contains("path         0 1 (mill) 2 (well) 3\n"), "{t}");
    assert!(
        t.contains("time         ") && t.contains(" ms (closure "),
        "{t}"
    );
    // A limited search shows its gap as a percentage.
    let big = root().join("examples/instances/g2-patrol.json");
    let run = copath([
        "solve",
        big.to_str().unwrap(),
        "--strategy",
        "bnb",
        "--lower-bound",
        "none",
        "--node-limit",
        "3",
        "--bounder",
        "nearest",
        "--format",
        "text",
    ]);
    let gap = run
        .stdout
        .lines()
        .find_map(|l| l.strip_prefix("gap          "))
        .unwrap_or_else(|| panic!("{run:#?}"))
        .to_string();
    assert!(gap == "-" || gap.ends_with(" %"), "{gap}");
}

#[test]
fn list_shows_each_plugins_options_as_text_and_json() {
    let run = copath(["list", "--verbose"]);
    run.assert_code(exit::SOLVED);
    for needle in [
        "--option memory=<integer>",
        "(default 4096)",
        "--option lower-bound=<one-tree|pi|none>",
        "(default one-tree)",
        "--option formulation=<closure|graph>",
        "--option mip-gap=<number>",
        "--option plunge=<bool>",
        "--option model=<path>",
        "--option kicks=<integer>",
    ] {
        assert!(
            run.stdout.contains(needle),
            "list --verbose lacks {needle}:\n{}",
            run.stdout
        );
    }
    let plain = copath(["list"]);
    assert!(!plain.stdout.contains("--option"), "{}", plain.stdout);
    let run = copath(["list", "--format", "json"]);
    run.assert_code(exit::SOLVED);
    let lines = run.json_lines();
    let bnb = lines
        .iter()
        .find(|l| l["kind"] == "strategy" && l["name"] == "bnb")
        .unwrap();
    let names: Vec<&str> = bnb["options"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| o["name"].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        ["lower-bound", "root-iterations", "child-iterations"]
    );
    assert_eq!(bnb["options"][0]["default"], "one-tree");
    assert_eq!(bnb["options"][0]["type"], "one-tree|pi|none");
    let mandatory = lines.iter().find(|l| l["name"] == "mandatory").unwrap();
    assert_eq!(mandatory["kind"], "constraint");
    assert!(mandatory.get("options").is_none());
}

#[test]
fn help_lists_the_exit_codes() {
    for args in [&["--help"][..], &["solve", "--help"], &["verify", "--help"]] {
        let run = copath(args);
        run.assert_code(exit::SOLVED);
        for needle in [
            "Exit status:",
            "  3  bad input",
            "  6  verify: the strategies disagree",
            "130  interrupted",
        ] {
            assert!(
                run.stdout.contains(needle),
                "{args:?} lacks {needle}: {}",
                run.stdout
            );
        }
    }
}

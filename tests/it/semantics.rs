//! What the answers mean: infeasibility, plain shortest paths, trivial tours, limits,
//! text output and graph files relative to the instance.

use std::ffi::OsStr;

use serde_json::json;

use crate::common::{
    Rng, close, copath, copath_in, dijkstra, exit, graph_json, instance_json, nodes, tempdir,
    tsplib, walk_cost, write, write_json,
};

#[test]
fn unreachable_mandatory_node_is_infeasible() {
    let dir = tempdir();
    // One-way arcs: 2 can reach 0, but 0 cannot reach 2.
    let one_way = instance_json(
        3,
        true,
        &[(0, 1, 1.0), (1, 0, 1.0), (2, 0, 1.0)],
        0,
        1,
        Some(&[2]),
    );
    // Undirected, node 3 and 4 in a component of their own.
    let island = instance_json(
        5,
        false,
        &[(0, 1, 1.0), (1, 2, 1.0), (3, 4, 1.0)],
        0,
        2,
        Some(&[1, 4]),
    );
    for (name, v) in [("one-way.json", one_way), ("island.json", island)] {
        write_json(dir.path(), name, &v);
        let run = copath_in(dir.path(), ["solve", name]);
        run.assert_code(exit::INFEASIBLE).assert_no_panic();
        let r = run.report();
        assert_eq!(r["instance"], name);
        assert_eq!(r["status"], "infeasible", "{r}");
        for field in ["cost", "path", "order"] {
            assert!(
                r[field].is_null(),
                "{field} must be null when infeasible: {r}"
            );
        }
    }
}

#[test]
fn unreachable_dest_is_infeasible() {
    let dir = tempdir();
    let v = instance_json(3, true, &[(1, 0, 1.0), (0, 2, 1.0)], 0, 1, None);
    let f = write_json(dir.path(), "away.json", &v);
    let run = copath([OsStr::new("solve"), f.as_os_str()]);
    run.assert_code(exit::INFEASIBLE);
    assert_eq!(run.report()["status"], "infeasible");
}

#[test]
fn infeasible_and_solved_files_together_exit_4() {
    let dir = tempdir();
    write_json(
        dir.path(),
        "ok.json",
        &instance_json(2, false, &[(0, 1, 2.0)], 0, 1, None),
    );
    write_json(
        dir.path(),
        "no.json",
        &instance_json(2, false, &[], 0, 1, None),
    );
    let run = copath_in(dir.path(), ["solve", "ok.json", "no.json", "ok.json"]);
    run.assert_code(exit::INFEASIBLE).assert_no_panic();
    let status: Vec<_> = run
        .json_lines()
        .iter()
        .map(|r| r["status"].clone())
        .collect();
    assert_eq!(
        status,
        [json!("optimal"), json!("infeasible"), json!("optimal")]
    );
}

/// A connected random graph with parallel edges and some zero costs.
fn random_graph(rng: &mut Rng, n: usize) -> Vec<(usize, usize, f64)> {
    let mut edges = Vec::new();
    // A ring keeps it strongly connected; the rest is noise.
    for u in 0..n {
        edges.push((u, (u + 1) % n, 50.0 + rng.below(50) as f64));
    }
    for _ in 0..4 * n {
        let (u, v) = (rng.below(n), rng.below(n));
        let c = match rng.below(5) {
            0 => 0.0,
            1 => rng.below(10) as f64 + 0.5,
            _ => rng.below(60) as f64,
        };
        edges.push((u, v, c));
    }
    // A parallel copy that is dearer than the original: the cheapest counts.
    let (u, v, c) = edges[n];
    edges.push((u, v, c + 7.0));
    edges
}

#[test]
fn no_constraints_is_a_plain_shortest_path() {
    let dir = tempdir();
    let mut rng = Rng::new(0x00c0_ffee);
    for (round, directed) in [(0, false), (1, true), (2, false), (3, true)] {
        let n = 30;
        let edges = random_graph(&mut rng, n);
        let (start, dest) = (rng.below(n), rng.below(n));
        let dest = if dest == start { (start + 7) % n } else { dest };
        // Half without a `constraints` field, half with an empty list.
        let mut v = instance_json(n, directed, &edges, start, dest, None);
        if round % 2 == 1 {
            v["constraints"] = json!([]);
        }
        let name = format!("sp{round}.json");
        write_json(dir.path(), &name, &v);
        let run = copath_in(dir.path(), ["solve", &name]);
        run.assert_code(exit::SOLVED).assert_no_panic();
        let r = run.report();
        let want = dijkstra(n, directed, &edges, start)[dest];
        assert!(want.is_finite());
        let cost = r["cost"].as_f64().expect("a cost");
        assert!(
            close(cost, want),
            "round {round}: cost {cost}, Dijkstra says {want}"
        );
        let path = nodes(&r["path"]);
        assert_eq!(path.first(), Some(&start));
        assert_eq!(path.last(), Some(&dest));
        let walked = walk_cost(directed, &edges, &path).unwrap_or_else(|e| panic!("{e}: {path:?}"));
        assert!(
            close(walked, cost),
            "the path costs {walked}, the report {cost}"
        );
        assert_eq!(r["order"], json!([]));
        assert_eq!(r["status"], "optimal");
    }
}

#[test]
fn start_equal_dest_without_mandatory_nodes_is_free() {
    let dir = tempdir();
    let edges = [(0, 1, 3.0), (1, 2, 4.0), (2, 0, 5.0)];
    for (name, mandatory) in [("none.json", None), ("self.json", Some(&[1usize, 1][..]))] {
        let v = instance_json(3, true, &edges, 1, 1, mandatory);
        write_json(dir.path(), name, &v);
        let run = copath_in(dir.path(), ["solve", name]);
        run.assert_code(exit::SOLVED).assert_no_panic();
        let r = run.report();
        assert_eq!(r["status"], "optimal");
        assert_eq!(r["cost"].as_f64(), Some(0.0), "{r}");
        assert_eq!(r["path"], json!([1]), "{r}");
        assert_eq!(r["order"], json!([]), "{r}");
    }
    // An isolated node is its own trivial tour.
    write_json(
        dir.path(),
        "alone.json",
        &instance_json(4, false, &[(0, 1, 1.0)], 3, 3, None),
    );
    let r = copath_in(dir.path(), ["solve", "alone.json"])
        .assert_code(exit::SOLVED)
        .report();
    assert_eq!(r["path"], json!([3]));
}

#[test]
fn node_limit_stops_dp_before_any_solution() {
    for name in ["burma14", "ulysses16", "gr17"] {
        let file = tsplib(name);
        let strategy = "dp";
        let run = copath([
            OsStr::new("solve"),
            "--strategy".as_ref(),
            strategy.as_ref(),
            "--node-limit".as_ref(),
            "1".as_ref(),
            file.as_os_str(),
        ]);
        run.assert_code(exit::UNKNOWN).assert_no_panic();
        let r = run.report();
        assert_eq!(r["status"], "unknown", "{name} {strategy}: {r}");
        assert_eq!(r["stats"]["stop_reason"], "node-limit", "{r}");
        for field in ["cost", "path", "order"] {
            assert!(
                r[field].is_null(),
                "{field} must be null without a solution: {r}"
            );
        }
    }
}

#[test]
fn node_limit_never_claims_optimality_with_auto() {
    // `auto` may delegate to a strategy with an incumbent; whatever it picks, a node
    // limit of 1 on 13 mandatory nodes allows a proof only at the root itself.
    let file = tsplib("burma14");
    let run = copath([
        OsStr::new("solve"),
        "--node-limit".as_ref(),
        "1".as_ref(),
        file.as_os_str(),
    ]);
    run.assert_no_panic();
    let r = run.report();
    match r["status"].as_str() {
        Some("unknown") => run.assert_code(exit::UNKNOWN),
        Some("feasible") => run.assert_code(exit::SOLVED),
        Some("optimal") => {
            // Only a root that proves the optimum by itself fits in the budget.
            run.assert_code(exit::SOLVED);
            assert_eq!(r["stats"]["nodes"], 1, "{r}");
            assert_eq!(r["cost"].as_f64(), Some(3323.0), "{r}");
            return;
        }
        _ => panic!("a node limit of 1 must not end with {}: {r}", r["status"]),
    };
    assert_eq!(r["stats"]["stop_reason"], "node-limit", "{r}");
}

#[test]
fn zero_time_limit_stops_dp_before_any_solution() {
    let file = tsplib("ulysses16");
    let run = copath([
        OsStr::new("solve"),
        "--strategy".as_ref(),
        "dp".as_ref(),
        "--time-limit".as_ref(),
        "0".as_ref(),
        file.as_os_str(),
    ]);
    run.assert_code(exit::UNKNOWN).assert_no_panic();
    let r = run.report();
    assert_eq!(r["status"], "unknown", "{r}");
    assert_eq!(r["stats"]["stop_reason"], "time-limit", "{r}");
    assert!(r["path"].is_null(), "{r}");
}

#[test]
fn generous_limits_still_prove_optimality() {
    let file = tsplib("burma14");
    let run = copath([
        OsStr::new("solve"),
        "--node-limit".as_ref(),
        "100000000".as_ref(),
        "--time-limit".as_ref(),
        "600".as_ref(),
        file.as_os_str(),
    ]);
    run.assert_code(exit::SOLVED);
    let r = run.report();
    assert_eq!(r["status"], "optimal");
    assert_eq!(r["cost"].as_f64(), Some(3323.0));
}

#[test]
fn text_format_is_a_readable_block() {
    let file = tsplib("burma14");
    let run = copath([
        OsStr::new("solve"),
        "--format".as_ref(),
        "text".as_ref(),
        file.as_os_str(),
    ]);
    run.assert_code(exit::SOLVED).assert_no_panic();
    assert!(
        serde_json::from_str::<serde_json::Value>(run.stdout.trim()).is_err(),
        "text, not JSON"
    );
    let field = |key: &str| {
        run.stdout
            .lines()
            .find_map(|l| l.strip_prefix(key).map(str::trim))
            .unwrap_or_else(|| panic!("no `{key}` line in:\n{}", run.stdout))
            .to_string()
    };
    assert_eq!(field("status"), "optimal");
    assert_eq!(
        field("cost").parse::<f64>().ok(),
        Some(3323.0),
        "{}",
        run.stdout
    );
    assert!(field("instance").contains("burma14.tsp"));
    let path: Vec<usize> = field("path")
        .split_whitespace()
        .map(|t| t.parse().unwrap())
        .collect();
    assert_eq!(
        (path.first(), path.last(), path.len()),
        (Some(&0), Some(&0), 15)
    );
}

#[test]
fn text_format_for_an_infeasible_instance() {
    let dir = tempdir();
    write_json(
        dir.path(),
        "no.json",
        &instance_json(2, false, &[], 0, 1, None),
    );
    let run = copath_in(dir.path(), ["solve", "--format", "text", "no.json"]);
    run.assert_code(exit::INFEASIBLE);
    assert!(
        run.stdout
            .lines()
            .any(|l| l.starts_with("status") && l.contains("infeasible")),
        "{}",
        run.stdout
    );
}

/// A 4-node directed fixture: the only cheap way from 0 to 3 through 2 is 0→1→2→3.
const GR: &str = "c fixture\np sp 4 5\na 1 2 2\na 2 3 3\na 3 4 4\na 1 4 1\na 4 3 10\n";
const CO: &str = "c coords\np aux sp co 4\nv 1 0 0\nv 2 1 0\nv 3 2 0\nv 4 3 1\n";

#[test]
fn graph_file_relative_to_the_instance() {
    let dir = tempdir();
    let root = dir.path();
    // JSON graph one folder down, DIMACS graph two folders down.
    write_json(
        root,
        "inst/graphs/g.json",
        &graph_json(
            4,
            true,
            &[
                (0, 1, 2.0),
                (1, 2, 3.0),
                (2, 3, 4.0),
                (0, 3, 1.0),
                (3, 2, 10.0),
            ],
        ),
    );
    write(root, "inst/graphs/deep/road.gr", GR);
    write(root, "inst/graphs/deep/road.co", CO);
    let constraints = json!([{"type": "mandatory", "nodes": [2]}]);
    write_json(
        root,
        "inst/a.json",
        &json!({"graph_file": "graphs/g.json", "start": 0, "dest": 3, "constraints": constraints}),
    );
    write_json(
        root,
        "inst/b.json",
        &json!({"graph_file": "graphs/deep/road.gr", "start": 0, "dest": 3, "constraints": constraints}),
    );
    write_json(
        root,
        "inst/graphs/c.json",
        &json!({"graph_file": "deep/road.gr", "start": 0, "dest": 3, "constraints": constraints}),
    );
    // From the root, from inside the folder, and by absolute path from elsewhere.
    let abs = root.join("inst/b.json");
    let runs = [
        copath_in(
            root,
            ["solve", "inst/a.json", "inst/b.json", "inst/graphs/c.json"],
        ),
        copath_in(
            &root.join("inst"),
            ["solve", "a.json", "b.json", "graphs/c.json"],
        ),
        copath_in(
            std::env::temp_dir().as_path(),
            [OsStr::new("solve"), abs.as_os_str()],
        ),
    ];
    for run in &runs {
        run.assert_code(exit::SOLVED).assert_no_panic();
        for r in run.json_lines() {
            assert_eq!(r["status"], "optimal", "{r}");
            // 0→1→2 (5) then 2→3 (4) beats 0→3→2→3 (1 + 10 + 4).
            assert_eq!(r["cost"].as_f64(), Some(9.0), "{r}");
            assert_eq!(r["path"], json!([0, 1, 2, 3]), "{r}");
        }
    }
    assert_eq!(runs[0].json_lines().len(), 3);
    assert_eq!(runs[1].json_lines().len(), 3);
}

#[test]
fn dimacs_graph_keeps_directions_and_coordinates() {
    copath::link_plugins();
    let dir = tempdir();
    write(dir.path(), "road.gr", GR);
    write(dir.path(), "road.co", CO);
    let inst = write_json(
        dir.path(),
        "i.json",
        &json!({"graph_file": "road.gr", "start": 3, "dest": 0}),
    );
    let loaded = copath::Instance::load(&inst).expect("the instance loads");
    let g = &loaded.graph();
    assert!(g.is_directed());
    assert_eq!(g.node_count(), 4);
    assert_eq!(g.arc_cost(0, 1), Some(2.0));
    assert_eq!(g.arc_cost(1, 0), None);
    assert_eq!(g.coords().map(|c| c[3]), Some([3.0, 1.0]));
    // No arc leaves node 3 except to 2, and none reaches 0: infeasible.
    let run = copath([OsStr::new("solve"), inst.as_os_str()]);
    run.assert_code(exit::INFEASIBLE);
    // Without a .co file, a .gr still loads (without coordinates).
    std::fs::remove_file(dir.path().join("road.co")).unwrap();
    let loaded = copath::Instance::load(&inst).expect("loads without .co");
    assert!(loaded.graph().coords().is_none());
}

/// A full disk (Linux's `/dev/full`) makes every write to stdout fail: copath must say
/// so and exit 1 (`exit::INTERNAL`, "output could not be written"), not panic.
#[cfg(target_os = "linux")]
#[test]
fn unwritable_stdout_is_an_internal_error() {
    let file = tsplib("burma14");
    for args in [
        vec![OsStr::new("list")],
        vec![OsStr::new("solve"), file.as_os_str()],
    ] {
        let full = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .expect("/dev/full opens on Linux");
        let out = std::process::Command::new(crate::common::copath_bin())
            .args(&args)
            .stdout(full)
            .output()
            .expect("copath runs");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(
            out.status.code(),
            Some(exit::INTERNAL),
            "{args:?}: {stderr}"
        );
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        assert!(
            stderr.contains("cannot write to stdout"),
            "{args:?}: {stderr}"
        );
    }
}

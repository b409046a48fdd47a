//! `copath gen graph` and `copath gen instances`: seeded, connected, deterministic
//! graphs; the shipped scenario graphs are exactly what the generator writes; the
//! paper's protocol keeps exactly the longest 20% of pairs; bad input is refused
//! without leaving files behind.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::common::{copath, exit, floyd_warshall, tempdir, write_json};

/// The repository root.
fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Node count, edges and whether every node has coordinates, of a JSON graph.
fn graph_parts(v: &Value) -> (usize, Vec<(usize, usize, f64)>, bool) {
    let nodes = v["nodes"].as_array().expect("nodes");
    for (i, n) in nodes.iter().enumerate() {
        assert_eq!(n["id"].as_u64(), Some(i as u64), "ids are 0..n in order");
    }
    let coords = nodes
        .iter()
        .all(|n| n["x"].as_f64().is_some() && n["y"].as_f64().is_some());
    let edges = v["edges"]
        .as_array()
        .expect("edges")
        .iter()
        .map(|e| {
            (
                e["from"].as_u64().unwrap() as usize,
                e["to"].as_u64().unwrap() as usize,
                e["cost"].as_f64().unwrap(),
            )
        })
        .collect();
    (nodes.len(), edges, coords)
}

/// Whether the undirected graph on `n` nodes and `edges` is connected.
fn connected(n: usize, edges: &[(usize, usize, f64)]) -> bool {
    let mut adj = vec![Vec::new(); n];
    for &(u, v, _) in edges {
        adj[u].push(v);
        adj[v].push(u);
    }
    let mut seen = vec![false; n];
    let mut stack = vec![0];
    seen[0] = true;
    while let Some(u) = stack.pop() {
        for &v in &adj[u] {
            if !std::mem::replace(&mut seen[v], true) {
                stack.push(v);
            }
        }
    }
    seen.iter().all(|&s| s)
}

fn gen_graph(kind: &str, n: usize, seed: u64) -> String {
    let run = copath([
        "gen",
        "graph",
        "--kind",
        kind,
        "--nodes",
        &n.to_string(),
        "--seed",
        &seed.to_string(),
    ]);
    run.assert_code(exit::SOLVED).assert_no_panic();
    run.stdout
}

#[test]
fn scenario_graphs_match_their_generator() {
    // scenarios/README.md: G1-G4 analogues, 15, 23, 22 and 23 nodes, seeds 1-4.
    for (file, n, seed) in [("g1", 15, 1), ("g2", 23, 2), ("g3", 22, 3), ("g4", 23, 4)] {
        let path = root().join("scenarios").join(format!("{file}.json"));
        let shipped = std::fs::read_to_string(&path).unwrap();
        assert_eq!(
            shipped,
            gen_graph("augv", n, seed),
            "{} drifted from `copath gen graph --kind augv --nodes {n} --seed {seed}`",
            path.display()
        );
        let v: Value = serde_json::from_str(&shipped).unwrap();
        let (nodes, edges, coords) = graph_parts(&v);
        assert_eq!(nodes, n);
        assert!(coords, "{file} has coordinates");
        assert!(connected(n, &edges), "{file} is connected");
        // Sparse, like the paper's AUGV graphs.
        assert!(
            edges.len() >= n - 1 && edges.len() <= 2 * n,
            "{file}: {} edges",
            edges.len()
        );
        // And the framework reads it back, as the generator made it.
        let g = copath::framework::formats::read_graph(&path).unwrap();
        assert_eq!(
            g.fingerprint(),
            copath_generate::augv_like(n, seed).fingerprint()
        );
    }
}

#[test]
fn every_kind_is_connected_deterministic_and_seeded() {
    let dir = tempdir();
    for kind in ["augv", "grid", "geometric", "road"] {
        let text = gen_graph(kind, 300, 5);
        assert_eq!(
            text,
            gen_graph(kind, 300, 5),
            "{kind}: same seed, same file"
        );
        assert_ne!(
            text,
            gen_graph(kind, 300, 6),
            "{kind}: another seed, another graph"
        );
        let v: Value = serde_json::from_str(&text).unwrap();
        let (n, edges, coords) = graph_parts(&v);
        assert_eq!(n, 300);
        assert!(coords && connected(n, &edges), "{kind}");
        assert!(edges.iter().all(|e| e.2.is_finite() && e.2 > 0.0));
        // --out writes the same bytes, and leaves no temporary file.
        let out = dir.path().join(format!("{kind}.json"));
        copath([
            "gen", "graph", "--kind", kind, "--nodes", "300", "--seed", "5", "--out",
        ])
        .assert_code(exit::USAGE);
        let run = copath([
            "gen".as_ref(),
            "graph".as_ref(),
            "--kind".as_ref(),
            kind.as_ref(),
            "--nodes".as_ref(),
            "300".as_ref(),
            "--seed".as_ref(),
            "5".as_ref(),
            "--out".as_ref(),
            out.as_os_str(),
        ]);
        run.assert_code(exit::SOLVED);
        assert_eq!(std::fs::read_to_string(&out).unwrap(), text);
    }
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert!(names.iter().all(|n| !n.starts_with('.')), "{names:?}");
    // A grid of 100 nodes is the full 10 x 10 grid: 180 edges.
    let v: Value = serde_json::from_str(&gen_graph("grid", 100, 1)).unwrap();
    assert_eq!(graph_parts(&v).1.len(), 180);
}

#[test]
fn large_graphs_are_streamed_quickly() {
    // 200 000 nodes: well under a second of generation in a release build; the file is
    // readable by the framework (no timing assertion here).
    let dir = tempdir();
    let out = dir.path().join("big.json");
    let run = copath([
        "gen".as_ref(),
        "graph".as_ref(),
        "--kind".as_ref(),
        "grid".as_ref(),
        "--nodes".as_ref(),
        "200000".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    run.assert_code(exit::SOLVED);
    let g = copath::framework::formats::read_graph(&out).unwrap();
    assert_eq!(g.node_count(), 200_000);
    // ⌈√200000⌉ = 448 columns: 447 · 446 full rows of horizontal edges and so on; the
    // builder's arc count is exact for this shape.
    let (w, n) = (448usize, 200_000usize);
    let horizontal = (n / w) * (w - 1) + (n % w).saturating_sub(1);
    let vertical = n - w;
    assert_eq!(g.arc_count(), 2 * (horizontal + vertical));
}

/// Runs `copath gen instances` and returns the run.
fn gen_instances(graph: &Path, out: &Path, extra: &[&str]) -> crate::common::Run {
    let mut args: Vec<std::ffi::OsString> = vec![
        "gen".into(),
        "instances".into(),
        "--graph".into(),
        graph.into(),
        "--out".into(),
        out.into(),
    ];
    args.extend(extra.iter().map(Into::into));
    copath(args)
}

/// The instance files of a folder, by name, parsed.
fn instance_files(dir: &Path) -> BTreeMap<String, Value> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.file_name().unwrap() != "graph.json")
        .map(|p| {
            let text = std::fs::read_to_string(&p).unwrap();
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                serde_json::from_str(&text).unwrap(),
            )
        })
        .collect()
}

#[test]
fn paper_protocol_keeps_exactly_the_longest_fifth() {
    let dir = tempdir();
    let graph = root().join("scenarios/g1.json");
    let out = dir.path().join("set");
    gen_instances(
        &graph,
        &out,
        &["--mandatory", "5..6", "--per-pair", "2", "--seed", "3"],
    )
    .assert_code(exit::SOLVED)
    .assert_no_panic();
    // The graph is copied beside the instances, which name it.
    assert_eq!(
        std::fs::read(out.join("graph.json")).unwrap(),
        std::fs::read(&graph).unwrap()
    );
    let files = instance_files(&out);
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&graph).unwrap()).unwrap();
    let (n, edges, _) = graph_parts(&v);
    let d = floyd_warshall(n, false, &edges);
    // 15 · 14 = 210 ordered pairs; the longest 42 are kept.
    let mut all: Vec<(f64, usize, usize)> = Vec::new();
    for (s, row) in d.iter().enumerate() {
        for (t, &dist) in row.iter().enumerate() {
            if s != t {
                all.push((dist, s, t));
            }
        }
    }
    let keep = all.len() / 5;
    assert_eq!(keep, 42);
    let mut kept = BTreeSet::new();
    let mut per_size: BTreeMap<usize, usize> = BTreeMap::new();
    for (name, inst) in &files {
        assert_eq!(inst["graph_file"], "graph.json", "{name}");
        let (s, t) = (
            inst["start"].as_u64().unwrap() as usize,
            inst["dest"].as_u64().unwrap() as usize,
        );
        let m: Vec<u64> = inst["constraints"][0]["nodes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_u64().unwrap())
            .collect();
        let distinct: BTreeSet<_> = m.iter().collect();
        assert_eq!(distinct.len(), m.len(), "{name}: distinct mandatory nodes");
        assert!(
            !m.contains(&(s as u64)) && !m.contains(&(t as u64)),
            "{name}"
        );
        // The file name encodes |M|.
        assert!(
            name.starts_with(&format!("m{:02}-s{s}-t{t}-", m.len())),
            "{name}"
        );
        *per_size.entry(m.len()).or_default() += 1;
        kept.insert((s, t));
    }
    assert_eq!(kept.len(), keep);
    assert_eq!(per_size, BTreeMap::from([(5, 2 * keep), (6, 2 * keep)]));
    // Every kept pair is at least as far apart as every dropped one.
    let shortest_kept = kept
        .iter()
        .map(|&(s, t)| d[s][t])
        .fold(f64::INFINITY, f64::min);
    let longest_dropped = all
        .iter()
        .filter(|&&(_, s, t)| !kept.contains(&(s, t)))
        .map(|p| p.0)
        .fold(0.0, f64::max);
    assert!(
        shortest_kept >= longest_dropped,
        "kept down to {shortest_kept}, dropped up to {longest_dropped}"
    );

    // Deterministic for a seed, different for another.
    let again = dir.path().join("again");
    gen_instances(
        &graph,
        &again,
        &["--mandatory", "5..6", "--per-pair", "2", "--seed", "3"],
    )
    .assert_code(exit::SOLVED);
    assert_eq!(instance_files(&again), files);
    let other = dir.path().join("other");
    gen_instances(
        &graph,
        &other,
        &["--mandatory", "5..6", "--per-pair", "2", "--seed", "4"],
    )
    .assert_code(exit::SOLVED);
    assert_ne!(instance_files(&other), files);

    // The instances solve, through their graph_file.
    let first = out.join(files.keys().next().unwrap());
    let run = copath([std::ffi::OsStr::new("solve"), first.as_os_str()]);
    run.assert_code(exit::SOLVED);
    assert_eq!(run.report()["status"], "optimal");
}

#[test]
fn single_sizes_pair_samples_and_the_random_protocol() {
    let dir = tempdir();
    let graph = root().join("scenarios/g2.json");
    let out = dir.path().join("one");
    gen_instances(&graph, &out, &["--mandatory", "7", "--pairs", "5"]).assert_code(exit::SOLVED);
    let files = instance_files(&out);
    assert_eq!(files.len(), 5);
    assert!(files.keys().all(|k| k.starts_with("m07-")));
    let out = dir.path().join("random");
    gen_instances(
        &graph,
        &out,
        &[
            "--protocol",
            "random",
            "--pairs",
            "4",
            "--mandatory",
            "3..4",
        ],
    )
    .assert_code(exit::SOLVED);
    assert_eq!(instance_files(&out).len(), 8);
    let out = dir.path().join("all");
    gen_instances(&graph, &out, &["--protocol", "all", "--mandatory", "2"])
        .assert_code(exit::SOLVED);
    assert_eq!(instance_files(&out).len(), 23 * 22);
}

/// Instances drawn on a CSV graph or an extract name their nodes by the graph's own
/// ids (CSV ids, OSM ids), which their `graph_file` reads back: each solves.
#[test]
fn instances_on_csv_and_osm_graphs_name_nodes_by_the_graphs_ids() {
    let dir = tempdir();
    let csv = dir.path().join("ring.csv");
    std::fs::write(
        &csv,
        "from,to,cost\n30,10,1\n10,20,1\n20,40,1\n40,50,2\n50,30,1\n10,50,4\n",
    )
    .unwrap();
    let pbf = crate::common::data_dir().join("osm/test.osm.pbf");
    let osm = copath::framework::formats::read_graph(&pbf).unwrap();
    for (graph, kind) in [(csv.as_path(), "csv"), (pbf.as_path(), "osm")] {
        let out = dir.path().join(kind);
        gen_instances(
            graph,
            &out,
            &["--protocol", "random", "--pairs", "2", "--mandatory", "2"],
        )
        .assert_code(exit::SOLVED);
        let files: Vec<PathBuf> = std::fs::read_dir(&out)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "json"))
            .collect();
        assert_eq!(files.len(), 2, "{kind}");
        for f in &files {
            let v: Value = serde_json::from_str(&std::fs::read_to_string(f).unwrap()).unwrap();
            if kind == "csv" {
                assert!(v["start"].is_string(), "{v}");
            } else {
                let id = v["start"].as_i64().unwrap();
                assert!(osm.node_with_osm_id(id).is_some(), "{v}");
            }
            let mut args: Vec<std::ffi::OsString> = vec!["solve".into(), f.into()];
            args.extend(["--time-limit".into(), "20".into()]);
            copath(args).assert_no_panic().assert_code(exit::SOLVED);
        }
    }
}

#[test]
fn bad_input_is_refused_without_leaving_files() {
    let dir = tempdir();
    let graph = root().join("scenarios/g1.json");
    let out = dir.path().join("set");
    let cases: Vec<(Vec<&str>, i32, &str)> = vec![
        (
            vec!["--mandatory", "14"],
            exit::BAD_INPUT,
            "|M| = 14 needs at least 16 nodes",
        ),
        (vec!["--mandatory", "8..5"], exit::USAGE, "empty"),
        (vec!["--mandatory", "five"], exit::USAGE, "range"),
        (vec!["--protocol", "random"], exit::BAD_INPUT, "--pairs"),
        (vec!["--protocol", "nope"], exit::USAGE, "unknown protocol"),
        (vec!["--per-pair", "0"], exit::BAD_INPUT, "--per-pair"),
    ];
    for (extra, code, needle) in cases {
        let run = gen_instances(&graph, &out, &extra);
        run.assert_code(code)
            .assert_no_panic()
            .assert_stderr_has(&[needle]);
        assert!(!out.exists(), "{extra:?} left {}", out.display());
    }
    // A graph that is not there, or not a graph.
    let missing = dir.path().join("missing.json");
    gen_instances(&missing, &out, &[])
        .assert_code(exit::BAD_INPUT)
        .assert_stderr_has(&["missing.json"]);
    let not_graph = write_json(dir.path(), "inst.json", &serde_json::json!({"start": 0}));
    gen_instances(&not_graph, &out, &[])
        .assert_code(exit::BAD_INPUT)
        .assert_no_panic();
    assert!(!out.exists());
    // A folder that already holds files is left alone.
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("keep.txt"), "mine").unwrap();
    gen_instances(&graph, &out, &[])
        .assert_code(exit::BAD_INPUT)
        .assert_stderr_has(&["not empty"]);
    assert_eq!(std::fs::read_dir(&out).unwrap().count(), 1);
    // gen graph: sizes the generator refuses.
    copath(["gen", "graph", "--kind", "augv", "--nodes", "1000000"])
        .assert_code(exit::BAD_INPUT)
        .assert_stderr_has(&["--kind grid"]);
    copath(["gen", "graph", "--kind", "ring", "--nodes", "10"]).assert_code(exit::USAGE);
    // Nothing half-written anywhere.
    let stray: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(stray.is_empty(), "{stray:?}");
}

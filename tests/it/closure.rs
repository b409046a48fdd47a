//! `solve --closure`: the contraction hierarchy gives Dijkstra's answers, its cache
//! beside the graph is reused, and a stale or damaged cache is rebuilt; a time limit
//! stops the closure with status `unknown`.

use crate::common::{copath_in, exit, graph_json, tempdir, write_json};

/// A 12 × 12 grid with integer costs, as `g.json`, and an instance naming it.
fn grid_instance(dir: &std::path::Path) -> std::path::PathBuf {
    let w = 12;
    let mut edges = Vec::new();
    for r in 0..w {
        for c in 0..w {
            let u = r * w + c;
            let cost = |k: usize| ((u * 7 + k * 13) % 5 + 1) as f64;
            if c + 1 < w {
                edges.push((u, u + 1, cost(1)));
            }
            if r + 1 < w {
                edges.push((u, u + w, cost(2)));
            }
        }
    }
    write_json(dir, "g.json", &graph_json(w * w, false, &edges));
    write_json(
        dir,
        "i.json",
        &serde_json::json!({
            "graph_file": "g.json",
            "start": 0,
            "dest": 143,
            "constraints": [{"type": "mandatory", "nodes": [11, 132, 70, 33, 100, 5]}],
        }),
    )
}

#[test]
fn hierarchy_closure_gives_dijkstras_answer_and_reuses_its_cache() {
    let dir = tempdir();
    grid_instance(dir.path());
    let solve = |method: &str| {
        let run = copath_in(
            dir.path(),
            [
                "solve",
                "i.json",
                "--strategy",
                "bnb",
                "--time-limit",
                "30",
                "--closure",
                method,
            ],
        );
        run.assert_no_panic().assert_code(exit::SOLVED);
        run
    };
    let d = solve("dijkstra").report();
    let built = solve("ch");
    built.assert_stderr_has(&["built a contraction hierarchy"]);
    let h = built.report();
    assert_eq!(d["cost"], h["cost"]);
    assert_eq!(d["status"], "optimal");
    let cache_dir = dir.path().join(".copath-cache");
    let caches: Vec<_> = std::fs::read_dir(&cache_dir).unwrap().collect();
    assert_eq!(caches.len(), 1, "one cache file, no temporary left behind");
    let cache = caches[0].as_ref().unwrap().path();
    // Loaded, not rebuilt, by `ch` and `auto`.
    let again = solve("ch");
    assert!(!again.stderr.contains("built"), "{again:#?}");
    assert_eq!(again.report()["cost"], d["cost"]);
    assert_eq!(solve("auto").report()["cost"], d["cost"]);
    // A damaged cache is detected and rebuilt.
    std::fs::write(&cache, b"COPATHCH garbage").unwrap();
    let rebuilt = solve("ch");
    rebuilt.assert_stderr_has(&["not usable", "built a contraction hierarchy"]);
    assert_eq!(rebuilt.report()["cost"], d["cost"]);
    // `auto` without a usable cache falls back to Dijkstra, silently.
    std::fs::write(&cache, b"x").unwrap();
    let auto = solve("auto");
    assert!(auto.stderr.is_empty(), "{auto:#?}");
    assert_eq!(auto.report()["cost"], d["cost"]);
}

#[test]
fn an_unknown_closure_method_is_a_usage_error() {
    let dir = tempdir();
    grid_instance(dir.path());
    let run = copath_in(dir.path(), ["solve", "i.json", "--closure", "magic"]);
    run.assert_no_panic().assert_stderr_has(&["magic"]);
    assert_ne!(run.code, exit::SOLVED);
}

#[test]
fn a_time_limit_of_zero_stops_a_large_closure_as_unknown() {
    let dir = tempdir();
    // A 150 × 150 grid: large enough that the closure reads the clock.
    let w = 150;
    let mut edges = Vec::new();
    for u in 0..w * w {
        if u % w + 1 < w {
            edges.push((u, u + 1, 1.0));
        }
        if u + w < w * w {
            edges.push((u, u + w, 1.0));
        }
    }
    write_json(dir.path(), "g.json", &graph_json(w * w, false, &edges));
    write_json(
        dir.path(),
        "i.json",
        &serde_json::json!({
            "graph_file": "g.json", "start": 0, "dest": w * w - 1,
            "constraints": [{"type": "mandatory", "nodes": [w - 1, w * (w - 1), w * w / 2]}],
        }),
    );
    let run = copath_in(
        dir.path(),
        ["solve", "i.json", "--strategy", "bnb", "--time-limit", "0"],
    );
    run.assert_no_panic().assert_code(exit::UNKNOWN);
    let r = run.report();
    assert_eq!(r["status"], "unknown");
    assert_eq!(r["stats"]["stop_reason"], "time-limit");
}

/// The hierarchy's closure equals Dijkstra's on every pair of `terminals`.
fn assert_closure_matches(g: &copath::Graph, terminals: &[copath::NodeId]) {
    let clock = copath::LimitClock::unlimited();
    let d = copath::Closure::with_dijkstra(g, terminals, &clock).expect("no limit");
    let ch = std::sync::Arc::new(copath::ContractionHierarchy::build(g));
    let h = copath::Closure::with_hierarchy(&ch, terminals, &clock).expect("no limit");
    for i in 0..terminals.len() {
        for j in 0..terminals.len() {
            let (a, b) = (d.cost(i, j), h.cost(i, j));
            assert!(
                a == b || (a - b).abs() <= 1e-12 * a.max(1.0),
                "{i}->{j}: {a} vs {b}"
            );
        }
    }
}

/// Graphs large and dense enough that witness searches hit their limits, so
/// superfluous shortcuts are added; directed ones with one-way arcs too.
#[test]
fn hierarchy_closure_equals_dijkstra_where_witness_searches_are_cut() {
    let mut rng = copath_generate::Rng::new(11);
    // A road-like graph with a third of its streets one-way, the rest dearer one
    // way than the other.
    let road = copath_generate::road_like(4000, 5);
    let mut b = copath::GraphBuilder::new(4000, true);
    for u in 0..4000 {
        for (v, c) in road.arcs(u) {
            if u < v {
                let (u, v) = (u as usize, v as usize);
                b.add_edge(u, v, c).expect("valid edge");
                if !rng.chance(0.33) {
                    b.add_edge(v, u, c * rng.range_f64(1.0, 1.3))
                        .expect("valid edge");
                }
            }
        }
    }
    let g = b.build();
    let terminals: Vec<copath::NodeId> =
        (0..30).map(|_| rng.below(4000) as copath::NodeId).collect();
    assert_closure_matches(&g, &terminals);
    // A random graph (an expander: a dense top, many cut searches).
    let n = 400;
    let mut b = copath::GraphBuilder::new(n, true);
    for _ in 0..3 * n {
        let (u, v) = (rng.below(n), rng.below(n));
        b.add_edge(u, v, rng.range_f64(0.0, 10.0))
            .expect("valid edge");
    }
    let g = b.build();
    let terminals: Vec<copath::NodeId> = (0..30).map(|_| rng.below(n) as copath::NodeId).collect();
    assert_closure_matches(&g, &terminals);
    let g = copath_generate::road_like(5000, 3);
    let terminals: Vec<copath::NodeId> =
        (0..30).map(|_| rng.below(5000) as copath::NodeId).collect();
    assert_closure_matches(&g, &terminals);
}

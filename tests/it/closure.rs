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

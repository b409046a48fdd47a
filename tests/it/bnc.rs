//! `bnc`, branch and cut over the closure: every TSPLIB tour of data/tsplib proven at
//! its published optimum, agreement with `dp` on random instances larger than the
//! shared proptest lineup reaches (symmetric and directed), honest limits; without
//! the `highs` feature, a clear refusal naming it. (`bnc` also runs in the lineup of
//! `strategies.rs`.)

use crate::common::{copath, exit, tsplib};

#[cfg(not(feature = "highs"))]
#[test]
fn bnc_refuses_without_highs_naming_the_feature() {
    let run = copath([
        std::ffi::OsStr::new("solve"),
        tsplib("burma14").as_os_str(),
        std::ffi::OsStr::new("--strategy"),
        std::ffi::OsStr::new("bnc"),
    ]);
    run.assert_code(exit::BAD_INPUT)
        .assert_no_panic()
        .assert_stderr_has(&["bnc", "--features highs"]);
}

#[cfg(feature = "highs")]
mod with_highs {
    use std::ffi::OsString;
    use std::sync::Arc;
    use std::time::Duration;

    use copath::{GraphBuilder, Instance, Limits, PluginOptions, SolveReport, Status};
    use proptest::prelude::*;

    use super::*;
    use crate::common::{data_dir, registry};
    use crate::tsplib::check_tour;

    /// The optimum `bnc` must prove for a tour of OPTIMA.tsv: the published tour
    /// length, except brazil58, whose matrix breaks the triangle inequality so that
    /// the optimal *walk* (through the closure) is shorter than the published tour.
    fn expected(name: &str, published: f64) -> f64 {
        if name == "brazil58" {
            25386.0
        } else {
            published
        }
    }

    #[test]
    fn bnc_proves_every_tsplib_tour() {
        let table = std::fs::read_to_string(data_dir().join("tsplib/OPTIMA.tsv"))
            .expect("data/tsplib/OPTIMA.tsv");
        let tours: Vec<(String, usize, f64)> = table
            .lines()
            .skip(1)
            .map(|l| {
                let f: Vec<&str> = l.split('\t').collect();
                (
                    f[0].to_string(),
                    f[1].parse().expect("dimension"),
                    f[4].parse().expect("optimum"),
                )
            })
            .collect();
        assert!(tours.len() >= 28, "OPTIMA.tsv lists {} tours", tours.len());
        let mut argv: Vec<OsString> = ["solve", "--strategy", "bnc", "--time-limit", "120"]
            .iter()
            .map(OsString::from)
            .collect();
        argv.extend(tours.iter().map(|t| tsplib(&t.0).into_os_string()));
        let run = copath(&argv);
        run.assert_code(exit::SOLVED).assert_no_panic();
        let reports = run.json_lines();
        assert_eq!(reports.len(), tours.len(), "one line per tour: {run:#?}");
        for (report, (name, n, optimum)) in reports.iter().zip(&tours) {
            assert_eq!(report["strategy"], "bnc", "{name}: {report}");
            check_tour(report, name, *n, expected(name, *optimum));
        }
    }

    /// A complete graph on `t` terminals from a cost function; start 0, dest t − 1
    /// (or 0 when `tour`), every other node mandatory.
    fn complete_instance(
        t: usize,
        directed: bool,
        tour: bool,
        cost: impl Fn(usize, usize) -> f64,
    ) -> Instance {
        let mut b = GraphBuilder::new(t, directed);
        for u in 0..t {
            for v in 0..t {
                if u != v && (directed || u < v) {
                    b.add_edge(u, v, cost(u, v)).expect("valid edge");
                }
            }
        }
        let dest = if tour { 0 } else { t - 1 };
        let mandatory: Vec<usize> = (1..t).filter(|&v| v != dest).collect();
        let c = registry()
            .build_constraint(&serde_json::json!({"type": "mandatory", "nodes": mandatory}))
            .expect("mandatory builds");
        Instance::new("bnc", Arc::new(b.build()), 0, dest as u64, vec![c]).expect("valid instance")
    }

    fn solve(inst: &Instance, name: &str, limits: Limits) -> SolveReport {
        let s = registry()
            .build_strategy(name, &PluginOptions::new())
            .expect("strategy builds");
        copath::solve(inst, s.as_ref(), None, limits).unwrap_or_else(|e| panic!("{name}: {e}"))
    }

    prop_compose! {
        /// 9 to 14 terminals: points in a square (Euclidean, integral or not) or
        /// near-symmetric directed costs (a one-way penalty on some arcs).
        fn case()(t in 9usize..=14, directed in any::<bool>(), tour in any::<bool>(),
                  integral in any::<bool>(),
                  pts in proptest::collection::vec((0u32..1000, 0u32..1000), 14),
                  skew in proptest::collection::vec(0u32..4, 14 * 14))
            -> (usize, bool, bool, Vec<f64>) {
            let mut m = vec![0.0; t * t];
            for u in 0..t {
                for v in 0..t {
                    let (dx, dy) = (f64::from(pts[u].0) - f64::from(pts[v].0), f64::from(pts[u].1) - f64::from(pts[v].1));
                    let mut d = (dx * dx + dy * dy).sqrt();
                    if directed && skew[u * 14 + v] == 0 {
                        d *= 1.7;
                    }
                    m[u * t + v] = if integral { d.round() } else { d };
                }
            }
            (t, directed, tour, m)
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

        /// bnc = dp on 7 to 12 mandatory nodes, symmetric and directed, tours and paths.
        #[test]
        fn bnc_agrees_with_dp((t, directed, tour, m) in case()) {
            let inst = complete_instance(t, directed, tour, |u, v| m[u * t + v]);
            let limits = Limits { time: Some(Duration::from_secs(60)), nodes: None };
            let dp = solve(&inst, "dp", limits);
            let bnc = solve(&inst, "bnc", limits);
            prop_assert_eq!(dp.status, Status::Optimal);
            prop_assert_eq!(bnc.status, Status::Optimal, "{:?}", bnc);
            let (a, b) = (dp.cost.unwrap(), bnc.cost.unwrap());
            prop_assert!((a - b).abs() <= 1e-6 * a.abs().max(1.0), "dp {} bnc {}", a, b);
            prop_assert_eq!(bnc.lower_bound, bnc.cost);
        }
    }

    /// A node limit of 1 and a zero time limit on kroA100: `feasible`, the bound at
    /// most the optimum, the incumbent at least it.
    #[test]
    fn limits_are_honest_on_kroa100() {
        for limit in [["--node-limit", "1"], ["--time-limit", "0"]] {
            let run = copath([
                OsString::from("solve"),
                tsplib("kroA100").into_os_string(),
                "--strategy".into(),
                "bnc".into(),
                limit[0].into(),
                limit[1].into(),
            ]);
            run.assert_code(exit::SOLVED).assert_no_panic();
            let r = run.report();
            assert_eq!(r["status"], "feasible", "{limit:?}: {r}");
            let lb = r["lower_bound"].as_f64().expect("a bound");
            let cost = r["cost"].as_f64().expect("a cost");
            assert!(lb <= 21282.0 && cost >= 21282.0, "{limit:?}: {r}");
            if limit[0] == "--node-limit" {
                // The root LP alone is within 1 % of the optimum.
                assert!(lb >= 0.99 * 21282.0, "{r}");
                assert_eq!(r["stats"]["nodes"], 1, "{r}");
            }
        }
    }
}

/// On a directed graph with |M| = 20 (an asymmetric closure, where bnb's assignment
/// bound is weak) `auto` hands the instance to the LP: `bnc` with HiGHS, the closure
/// `milp` without; its optimum is dp's.
#[test]
fn auto_hands_directed_instances_to_the_lp() {
    use crate::common::{Rng, instance_json, tempdir, write_json};
    use std::ffi::OsString;
    let n = 60;
    let mut rng = Rng::new(17);
    let mut edges = Vec::new();
    for u in 0..n {
        // A ring keeps it strongly connected; a few random arcs with asymmetric costs.
        edges.push((u, (u + 1) % n, 10.0 + rng.below(20) as f64));
        for _ in 0..3 {
            let v = rng.below(n);
            if v != u {
                edges.push((u, v, 5.0 + rng.below(60) as f64));
            }
        }
    }
    let mandatory: Vec<usize> = (1..=20).map(|i| i * 2).collect();
    let inst = instance_json(n, true, &edges, 0, 59, Some(&mandatory));
    let dir = tempdir();
    let file = write_json(dir.path(), "directed.json", &inst);
    let solve = |strategy: &str| {
        let run = copath([
            OsString::from("solve"),
            file.clone().into_os_string(),
            "--strategy".into(),
            strategy.into(),
            "--time-limit".into(),
            "120".into(),
        ]);
        run.assert_code(exit::SOLVED).assert_no_panic();
        run.report()
    };
    let auto = solve("auto");
    let dp = solve("dp");
    assert_eq!(auto["status"], "optimal", "{auto}");
    let want = if cfg!(feature = "highs") {
        "bnc"
    } else {
        "milp"
    };
    assert_eq!(auto["stats"]["delegate"], want, "{auto}");
    let (a, d) = (auto["cost"].as_f64().unwrap(), dp["cost"].as_f64().unwrap());
    assert!((a - d).abs() <= 1e-6 * d.max(1.0), "auto {a}, dp {d}");
}

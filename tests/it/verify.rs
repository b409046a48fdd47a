//! `copath verify` and the cross-check library behind it: every exact strategy and both
//! MILP formulations agree on TSPLIB and generated instances; a wrong answer — a
//! tampered report, a strategy that claims a suboptimal optimum, a wrong stated
//! optimum — makes the check fail; bad input and oversized models are handled.

use std::ffi::{OsStr, OsString};
use std::path::PathBuf;

use copath::{
    Closure, Instance, PluginOptions, Result, SearchContext, SearchOutcome, SearchStrategy,
    Solution, Status,
};
use copath_generate::{augv_like, random_mandatory};
use copath_tools::crosscheck::{CheckRow, Contender, Outcome, Verdict};

use crate::common::{
    copath, copath_in, exit, instance_json, registry, tempdir, tsplib, write_json,
};

fn verify(args: &[&OsStr]) -> crate::common::Run {
    let mut all: Vec<&OsStr> = vec![OsStr::new("verify")];
    all.extend_from_slice(args);
    copath(all)
}

/// The verdict lines of a `copath verify` run, one per instance.
fn verdicts(stdout: &str) -> Vec<&str> {
    stdout
        .lines()
        .filter_map(|l| l.trim().strip_prefix("verdict: "))
        .collect()
}

/// Checks that every file got an agreeing verdict with `optimum`, and that the rows
/// named in `proved` are optimal at that cost.
fn assert_agrees(run: &crate::common::Run, optima: &[f64], proved: &[&str]) {
    run.assert_code(exit::SOLVED).assert_no_panic();
    let v = verdicts(&run.stdout);
    assert_eq!(v.len(), optima.len(), "{}", run.stdout);
    for (line, want) in v.iter().zip(optima) {
        assert!(
            line.starts_with(&format!("agree, optimum {want} ")),
            "expected optimum {want}: {line}\n{}",
            run.stdout
        );
    }
    for label in proved {
        let rows: Vec<&str> = run
            .stdout
            .lines()
            .filter(|l| l.trim_start().starts_with(&format!("{label} ")))
            .collect();
        assert_eq!(rows.len(), optima.len(), "{label} missing:\n{}", run.stdout);
        for row in rows {
            assert!(
                row.contains(" optimal "),
                "{label} did not prove: {row}\n{}",
                run.stdout
            );
        }
    }
}

#[test]
fn tsplib_up_to_17_cities_agree_with_the_published_optima() {
    // Every exact strategy, microlp included, in well under a minute.
    let files = [tsplib("burma14"), tsplib("ulysses16"), tsplib("gr17")];
    let mut args: Vec<OsString> = vec!["--time-limit".into(), "60".into()];
    args.extend(files.iter().map(|f| f.clone().into_os_string()));
    let args: Vec<&OsStr> = args.iter().map(OsString::as_os_str).collect();
    let run = verify(&args);
    let milp = format!(
        "milp(closure, {})",
        copath::solvers::milp::Backend::default_for_build()
    );
    assert_agrees(
        &run,
        &[3323.0, 6859.0, 2085.0],
        &["dp", "bnb", "auto", "astar-mst", &milp],
    );
}

#[test]
fn tsplib_up_to_29_cities_agree() {
    // The larger instances: dp up to |M| = 23 (its default memory budget), bnb, auto
    // and the closure MILP — which proves even the 29-city tours in well under a second,
    // on microlp as on HiGHS. A* is skipped (2^28 planning states); the graph
    // formulation is skipped on microlp (the complete graphs are over its size limit)
    // and runs on HiGHS.
    let names = ["gr21", "ulysses22", "gr24", "fri26", "bayg29", "bays29"];
    let optima = [2707.0, 7013.0, 1272.0, 937.0, 1610.0, 2020.0];
    let files: Vec<PathBuf> = names.iter().map(|n| tsplib(n)).collect();
    let mut args: Vec<OsString> = ["--time-limit", "120", "--skip", "astar-mst"]
        .iter()
        .map(OsString::from)
        .collect();
    args.extend(files.iter().map(|f| f.clone().into_os_string()));
    let args: Vec<&OsStr> = args.iter().map(OsString::as_os_str).collect();
    let run = verify(&args);
    let b = copath::solvers::milp::Backend::default_for_build();
    let closure = format!("milp(closure, {b})");
    assert_agrees(&run, &optima, &["bnb", "auto", &closure]);
    let graph = format!("milp(graph, {b})");
    for line in run
        .stdout
        .lines()
        .filter(|l| l.trim_start().starts_with(&graph))
    {
        // Proved, stopped by the time limit (then consistent, as assert_agrees showed),
        // or skipped as too large; never a failure.
        assert!(!line.contains("FAILED"), "{line}");
    }
}

/// Writes `count` AUGV-like instances (23 nodes, |M| from 5 up) and returns their
/// names in `dir`.
fn generated(dir: &std::path::Path, count: usize) -> Vec<String> {
    (0..count)
        .map(|i| {
            let seed = 100 + i as u64;
            let n = 23;
            let g = augv_like(n, seed);
            let (start, dest) = (0, if i % 3 == 0 { 0 } else { n as u32 - 1 });
            let m = random_mandatory(&g, start, dest, 5 + i % 6, seed);
            let mut edges = Vec::new();
            for u in 0..n as u32 {
                for (v, c) in g.arcs(u) {
                    if u < v {
                        edges.push((u as usize, v as usize, c));
                    }
                }
            }
            let m: Vec<usize> = m.iter().map(|&x| x as usize).collect();
            let name = format!("augv{i}.json");
            write_json(
                dir,
                &name,
                &instance_json(n, false, &edges, start as usize, dest as usize, Some(&m)),
            );
            name
        })
        .collect()
}

#[test]
fn generated_instances_agree_including_the_graph_formulation() {
    let dir = tempdir();
    let names = generated(dir.path(), 6);
    let mut args = vec!["verify", "--time-limit", "60"];
    args.extend(names.iter().map(String::as_str));
    let run = copath_in(dir.path(), &args);
    run.assert_code(exit::SOLVED).assert_no_panic();
    let v = verdicts(&run.stdout);
    assert_eq!(v.len(), names.len(), "{}", run.stdout);
    assert!(
        v.iter().all(|l| l.starts_with("agree, optimum ")),
        "{}",
        run.stdout
    );
    // Both formulations proved every instance (sparse graphs are well within the limits).
    for b in copath::solvers::milp::Backend::available().iter().take(1) {
        for f in ["closure", "graph"] {
            let label = format!("milp({f}, {b})");
            let proofs = run
                .stdout
                .lines()
                .filter(|l| l.trim_start().starts_with(&label) && l.contains(" optimal "))
                .count();
            assert_eq!(proofs, names.len(), "{label}:\n{}", run.stdout);
        }
    }
}

#[test]
fn infeasible_instances_agree_on_infeasibility() {
    let dir = tempdir();
    let v = instance_json(
        4,
        true,
        &[(0, 1, 1.0), (1, 0, 1.0), (2, 3, 1.0)],
        0,
        1,
        Some(&[2]),
    );
    write_json(dir.path(), "no.json", &v);
    let run = copath_in(dir.path(), ["verify", "no.json"]);
    run.assert_code(exit::SOLVED).assert_no_panic();
    let v = verdicts(&run.stdout);
    assert_eq!(v.len(), 1, "{}", run.stdout);
    assert!(v[0].starts_with("agree, infeasible ("), "{}", run.stdout);
}

#[test]
fn a_wrong_stated_optimum_makes_verify_fail() {
    let file = tsplib("burma14");
    let run = verify(&[OsStr::new("--expect"), OsStr::new("3322"), file.as_os_str()]);
    run.assert_code(exit::DISAGREE).assert_no_panic();
    assert!(run.stdout.contains("verdict: DISAGREE"), "{}", run.stdout);
    assert!(run.stdout.contains("3322"), "{}", run.stdout);
    // The right one agrees.
    let run = verify(&[OsStr::new("--expect"), OsStr::new("3323"), file.as_os_str()]);
    run.assert_code(exit::SOLVED);
}

/// A deliberately wrong strategy: it serves the mandatory terminals in index order
/// and claims that order is optimal. Its path and cost are consistent, so the
/// pipeline's own verification passes; only the cross-check can catch it.
#[derive(Debug, Clone)]
struct ClaimsIndexOrderIsOptimal;

impl SearchStrategy for ClaimsIndexOrderIsOptimal {
    fn name(&self) -> &str {
        "test-wrong"
    }

    fn solve(&self, ctx: &SearchContext<'_>) -> Result<SearchOutcome> {
        let c: &Closure = ctx.closure()?;
        let order: Vec<usize> = (1..=c.mandatory_count()).collect();
        let cost = c.order_cost(&order);
        Ok(SearchOutcome::optimal(
            Solution::Order(copath::framework::Terminal::from_indices(&order)),
            cost,
            1,
        ))
    }
}

#[test]
fn an_injected_wrong_optimum_is_caught_by_the_cross_check() {
    let inst = Instance::load(&tsplib("burma14")).unwrap();
    let mut lineup: Vec<Contender> = Vec::new();
    for name in ["dp", "milp"] {
        let s = registry()
            .build_strategy(name, &PluginOptions::new())
            .unwrap();
        lineup.push(Contender::new(name, s));
    }
    let honest = copath_tools::verify_instance(&inst, &lineup, None, crate::common::LIMITS);
    assert_eq!(
        honest.verdict,
        Verdict::Agree {
            optimum: Some(3323.0),
            proofs: 2
        },
        "{}",
        honest.to_table()
    );
    lineup.push(Contender::new(
        "test-wrong",
        Box::new(ClaimsIndexOrderIsOptimal),
    ));
    let check = copath_tools::verify_instance(&inst, &lineup, None, crate::common::LIMITS);
    let table = check.to_table();
    match &check.verdict {
        Verdict::Disagree(problems) => {
            assert!(problems.iter().any(|p| p.contains("test-wrong")), "{table}");
        }
        other => panic!("the wrong optimum went through: {other:?}\n{table}"),
    }
    assert!(!check.agrees());
    assert!(table.contains("verdict: DISAGREE"), "{table}");
}

#[test]
fn a_tampered_report_is_caught() {
    let inst = Instance::load(&tsplib("burma14")).unwrap();
    let dp = registry()
        .build_strategy("dp", &PluginOptions::new())
        .unwrap();
    let report = copath::solve(&inst, dp.as_ref(), None, crate::common::LIMITS).unwrap();
    let row = |label: &str, outcome: Outcome| CheckRow {
        label: label.into(),
        outcome,
        millis: 0.0,
    };
    let mut tampered = report.clone();
    tampered.cost = Some(3323.5);
    tampered.lower_bound = Some(3323.5);
    let rows = vec![
        row("dp", Outcome::Solved(Box::new(report.clone()))),
        row("tampered", Outcome::Solved(Box::new(tampered))),
    ];
    assert!(matches!(copath_tools::compare(&rows), Verdict::Disagree(_)));
    // Within the relative tolerance of 1e-6 is agreement.
    let mut close = report.clone();
    close.cost = Some(3323.0 * (1.0 + 1e-8));
    let rows = vec![
        row("dp", Outcome::Solved(Box::new(report.clone()))),
        row("close", Outcome::Solved(Box::new(close))),
    ];
    assert!(matches!(
        copath_tools::compare(&rows),
        Verdict::Agree { proofs: 2, .. }
    ));
    // A proof of infeasibility next to a solution.
    let mut infeasible = report.clone();
    infeasible.status = Status::Infeasible;
    infeasible.cost = None;
    let rows = vec![
        row("dp", Outcome::Solved(Box::new(report))),
        row("infeasible", Outcome::Solved(Box::new(infeasible))),
    ];
    assert!(matches!(copath_tools::compare(&rows), Verdict::Disagree(_)));
}

#[test]
fn oversized_formulations_are_skipped_rows_not_hangs() {
    // bays29's complete graph is over microlp's graph-formulation limit: a skipped row
    // naming the limit; the other strategies still prove the optimum.
    let file = tsplib("bays29");
    let run = verify(&[
        OsStr::new("--option"),
        OsStr::new("backend=microlp"),
        OsStr::new("--skip"),
        OsStr::new("astar-mst"),
        OsStr::new("--skip"),
        OsStr::new("milp(closure, microlp)"),
        OsStr::new("--skip"),
        OsStr::new("dp"),
        file.as_os_str(),
    ]);
    run.assert_code(exit::SOLVED).assert_no_panic();
    let row = run
        .stdout
        .lines()
        .find(|l| l.trim_start().starts_with("milp(graph, microlp)"))
        .unwrap_or_else(|| panic!("no graph row:\n{}", run.stdout));
    assert!(row.contains("skipped") && row.contains("arcs"), "{row}");
    assert!(!run.stdout.contains("milp(closure"), "{}", run.stdout);
    assert_eq!(verdicts(&run.stdout).len(), 1);
    assert!(
        verdicts(&run.stdout)[0].starts_with("agree, optimum 2020 "),
        "{}",
        run.stdout
    );
}

#[test]
fn verify_bad_input_and_usage() {
    let dir = tempdir();
    std::fs::write(dir.path().join("bad.json"), "{").unwrap();
    let run = copath_in(dir.path(), ["verify", "bad.json"]);
    run.assert_code(exit::BAD_INPUT).assert_no_panic();
    run.assert_stderr_has(&["bad.json"]);
    let run = copath_in(
        dir.path(),
        ["verify", "--option", "backend=nope", "bad.json"],
    );
    run.assert_code(exit::BAD_INPUT);
    run.assert_stderr_has(&["`nope` is not one of microlp, highs"]);
    let run = copath_in(dir.path(), ["verify", "--expect", "1", "a.json", "b.json"]);
    run.assert_code(exit::USAGE);
    let run = copath_in(dir.path(), ["verify", "--expect", "nan", "a.json"]);
    run.assert_code(exit::USAGE);
    let run = copath_in(dir.path(), ["verify"]);
    run.assert_code(exit::USAGE);
}

#[test]
fn verify_library_lineup_has_every_exact_strategy_and_both_formulations() {
    let lineup = copath_tools::contenders(registry(), &PluginOptions::new()).unwrap();
    let labels: Vec<&str> = lineup.iter().map(|c| c.label.as_str()).collect();
    let b = copath::solvers::milp::Backend::default_for_build();
    for want in ["auto", "bnb", "dp", "astar-mst"] {
        assert!(labels.contains(&want), "{labels:?}");
    }
    assert!(
        labels.contains(&format!("milp(closure, {b})").as_str()),
        "{labels:?}"
    );
    assert!(
        labels.contains(&format!("milp(graph, {b})").as_str()),
        "{labels:?}"
    );
}

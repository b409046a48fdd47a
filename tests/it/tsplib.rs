//! Published TSPLIB optima through the CLI: a `.tsp` instance is the closed tour from
//! node 0 through every other node.

use serde_json::Value;

use crate::common::{copath, exit, nodes, tsplib};

/// (file stem, dimension, optimal tour length) — data/tsplib/OPTIMA.tsv.
const OPTIMA: &[(&str, usize, f64)] = &[
    ("burma14", 14, 3323.0),
    ("ulysses16", 16, 6859.0),
    ("gr17", 17, 2085.0),
    ("gr21", 21, 2707.0),
    ("ulysses22", 22, 7013.0),
];

/// Checks one report against the table entry: optimal, exact cost, a closed tour from
/// node 0 through every node, every other node served once.
pub(crate) fn check_tour(report: &Value, file: &str, n: usize, optimum: f64) {
    assert_eq!(report["status"], "optimal", "{file}: {report}");
    assert_eq!(report["cost"].as_f64(), Some(optimum), "{file}: {report}");
    assert_eq!(
        report["lower_bound"].as_f64(),
        Some(optimum),
        "{file}: {report}"
    );
    assert_eq!(report["gap"].as_f64(), Some(0.0), "{file}: {report}");
    let path = nodes(&report["path"]);
    assert_eq!(
        path.first(),
        Some(&0),
        "{file}: the tour must start at node 0: {path:?}"
    );
    assert_eq!(
        path.last(),
        Some(&0),
        "{file}: the tour must end at node 0: {path:?}"
    );
    let mut seen = vec![false; n];
    for &v in &path {
        assert!(v < n, "{file}: node {v} is outside the {n}-node graph");
        seen[v] = true;
    }
    assert!(
        seen.iter().all(|&s| s),
        "{file}: the tour misses nodes: {path:?}"
    );
    // The service order is every node but the depot, each once.
    let mut order = nodes(&report["order"]);
    order.sort_unstable();
    assert_eq!(
        order,
        (1..n).collect::<Vec<_>>(),
        "{file}: bad order {}",
        report["order"]
    );
}

fn solve_one(name: &str, n: usize, optimum: f64) {
    let file = tsplib(name);
    let run = copath([std::ffi::OsStr::new("solve"), file.as_os_str()]);
    run.assert_code(exit::SOLVED).assert_no_panic();
    let report = run.report();
    assert_eq!(report["instance"], file.display().to_string());
    assert_eq!(report["strategy"], "auto");
    check_tour(&report, name, n, optimum);
}

#[test]
fn burma14_is_3323() {
    solve_one("burma14", 14, 3323.0);
}

#[test]
fn ulysses16_is_6859() {
    solve_one("ulysses16", 16, 6859.0);
}

#[test]
fn gr17_is_2085() {
    solve_one("gr17", 17, 2085.0);
}

#[test]
fn gr21_is_2707() {
    solve_one("gr21", 21, 2707.0);
}

#[test]
fn ulysses22_is_7013() {
    solve_one("ulysses22", 22, 7013.0);
}

#[test]
fn several_files_give_one_json_line_each_in_order() {
    let files: Vec<_> = OPTIMA.iter().map(|&(name, _, _)| tsplib(name)).collect();
    let mut args: Vec<std::ffi::OsString> = vec!["solve".into(), "--strategy".into(), "dp".into()];
    args.extend(files.iter().map(|f| f.clone().into_os_string()));
    let run = copath(&args);
    run.assert_code(exit::SOLVED).assert_no_panic();
    assert_eq!(
        run.stdout.lines().count(),
        OPTIMA.len(),
        "one line per instance, nothing else: {}",
        run.stdout
    );
    let reports = run.json_lines();
    for ((report, &(name, n, optimum)), file) in reports.iter().zip(OPTIMA).zip(&files) {
        assert_eq!(
            report["instance"],
            file.display().to_string(),
            "reports out of order"
        );
        assert_eq!(report["strategy"], "dp");
        check_tour(report, name, n, optimum);
    }
}

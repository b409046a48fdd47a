//! Progress reports of long searches: the library's observer hook and `solve -v`.

use std::sync::Mutex;
use std::time::Duration;

use copath::{Instance, Limits, Observer, PluginOptions, Problem, Progress, Status};

use crate::common::{copath, exit, registry, tsplib};

#[derive(Debug, Default)]
struct Collect(Mutex<Vec<Progress>>);

impl Observer for Collect {
    fn observe(&self, p: &Progress) {
        self.0.lock().unwrap().push(p.clone());
    }
}

#[test]
fn bnb_reports_improving_incumbents_and_a_valid_bound() {
    let inst = Instance::load(&tsplib("st70")).unwrap();
    let problem = Problem::new(&inst);
    let bnb = registry()
        .build_strategy("bnb", &PluginOptions::new().with("lower-bound", "pi"))
        .unwrap();
    let seen = Collect::default();
    let limits = Limits {
        time: Some(Duration::from_millis(800)),
        nodes: None,
        cancel: None,
    };
    let r = copath::solve_observed(&problem, bnb.as_ref(), None, limits, Some(&seen)).unwrap();
    let seen = seen.0.into_inner().unwrap();
    assert!(!seen.is_empty(), "no progress reported");
    let mut last = f64::INFINITY;
    for p in &seen {
        assert_eq!(p.strategy, "bnb");
        if let Some(u) = p.incumbent {
            assert!(
                u <= last + 1e-9,
                "the incumbent got worse: {u} after {last}"
            );
            last = u;
        }
        if let (Some(b), Some(u)) = (p.bound, p.incumbent) {
            assert!(b <= u + 1e-9, "bound {b} above incumbent {u}");
        }
    }
    // The last incumbent reported is the answer's cost (a proof or the limit's best).
    assert!(matches!(r.status, Status::Optimal | Status::Feasible));
    assert!(
        (r.cost.unwrap() - last).abs() < 1e-6,
        "{:?} vs {last}",
        r.cost
    );
    // No observer: the same search, nothing reported anywhere.
    let quiet = copath::solve(
        &inst,
        bnb.as_ref(),
        None,
        Limits {
            time: Some(Duration::from_millis(50)),
            nodes: None,
            cancel: None,
        },
    )
    .unwrap();
    assert!(quiet.cost.is_some());
}

#[test]
fn solve_verbose_prints_progress_lines_on_stderr_only() {
    let file = tsplib("kroA100");
    let run = copath([
        "solve".as_ref(),
        file.as_os_str(),
        "--strategy".as_ref(),
        "bnb".as_ref(),
        "--lower-bound".as_ref(),
        "pi".as_ref(),
        "--time-limit".as_ref(),
        "1.2".as_ref(),
        "-v".as_ref(),
    ]);
    run.assert_code(exit::SOLVED).assert_no_panic();
    let lines: Vec<&str> = run
        .stderr
        .lines()
        .filter(|l| l.contains("incumbent"))
        .collect();
    assert!(lines.len() >= 2, "{}", run.stderr);
    assert!(
        lines
            .iter()
            .all(|l| l.contains("bnb") && l.contains("gap") && l.contains("nodes"))
    );
    // stdout holds the report alone.
    assert_eq!(run.report()["status"], "feasible");
}

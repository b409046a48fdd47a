//! `budget`: every strategy against a brute force with the budget around the optimum,
//! and its bad inputs.

use std::ffi::OsStr;
use std::path::Path;

use copath::{Limits, PluginOptions, Status};
use proptest::prelude::*;

use crate::common::{
    best_completion, close, copath, exit, floyd_warshall, instance_json, registry, tempdir,
    write_json,
};

type Edge = (usize, usize, f64);

fn case() -> impl Strategy<Value = (usize, bool, Vec<Edge>, usize, usize, Vec<usize>, u8)> {
    (2usize..=8, any::<bool>(), any::<u64>(), 0u8..5).prop_map(|(n, directed, seed, f)| {
        let mut rng = crate::common::Rng::new(seed);
        let m = rng.below(3 * n) + n;
        let edges: Vec<Edge> = (0..m)
            .map(|_| (rng.below(n), rng.below(n), (1 + rng.below(20)) as f64 * 0.5))
            .collect();
        let mandatory: Vec<usize> = (0..rng.below(5)).map(|_| rng.below(n)).collect();
        (n, directed, edges, rng.below(n), rng.below(n), mandatory, f)
    })
}

const STRATEGIES: &[crate::common::StrategyEntry] = &[
    ("dp", &[], "none"),
    ("auto", &[], "none"),
    ("bnb", &[("lower-bound", "pi")], "none"),
    ("bnb", &[("lower-bound", "one-tree")], "local-search"),
    ("bnb", &[("lower-bound", "none")], "nearest"),
    ("astar-mst", &[], "none"),
    (
        "milp",
        &[("formulation", "closure"), ("backend", "microlp")],
        "none",
    ),
    (
        "milp",
        &[("formulation", "graph"), ("backend", "microlp")],
        "none",
    ),
];

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    #[test]
    fn every_strategy_respects_the_budget(
        (n, directed, edges, start, dest, mandatory, f) in case()
    ) {
        let d = floyd_warshall(n, directed, &edges);
        let mut through = Vec::new();
        for &m in &mandatory {
            if m != start && m != dest && !through.contains(&m) {
                through.push(m);
            }
        }
        let optimum = best_completion(&d, start, &through, dest);
        // Budgets below, at and above the optimum (and some when it is infinite).
        let factor = [0.5, 0.999, 1.0, 1.001, 2.0][f as usize];
        let budget = if optimum.is_finite() { optimum * factor } else { 100.0 };
        let mut v = instance_json(n, directed, &edges, start, dest, Some(&mandatory));
        v["constraints"].as_array_mut().unwrap().push(serde_json::json!({"type": "budget", "max": budget}));
        let inst = copath::Instance::from_json_str(&v.to_string(), Path::new("case.json")).unwrap();
        let fits = optimum.is_finite() && optimum <= budget * (1.0 + 1e-12);
        for &(name, opts, bounder) in STRATEGIES {
            let mut o = PluginOptions::new();
            for &(k, val) in opts {
                o.set(k, val);
            }
            let s = registry().build_strategy(name, &o).unwrap();
            let b = registry().build_bounder(bounder, &PluginOptions::new()).unwrap();
            let r = copath::solve(&inst, s.as_ref(), Some(b.as_ref()), Limits::NONE)
                .map_err(|e| TestCaseError::fail(format!("{name} {opts:?}: {e}")))?;
            if fits {
                prop_assert_eq!(r.status, Status::Optimal, "{} {:?} budget {}: {:?}", name, opts, budget, r);
                prop_assert!(close(r.cost.unwrap(), optimum));
            } else {
                prop_assert_eq!(r.status, Status::Infeasible, "{} {:?} budget {} optimum {}: {:?}", name, opts, budget, optimum, r);
                prop_assert!(r.path.is_none());
            }
        }
    }
}

fn solve_with_budget(max: serde_json::Value) -> crate::common::Run {
    let mut v = instance_json(3, false, &[(0, 1, 2.0), (1, 2, 3.0)], 0, 2, Some(&[1]));
    v["constraints"]
        .as_array_mut()
        .unwrap()
        .push(serde_json::json!({"type": "budget", "max": max}));
    let dir = tempdir();
    let f = write_json(dir.path(), "i.json", &v);
    copath([OsStr::new("solve"), f.as_os_str()])
}

#[test]
fn a_budget_at_the_optimum_is_met_and_below_it_is_infeasible() {
    let r = solve_with_budget(serde_json::json!(5.0));
    r.assert_code(exit::SOLVED);
    assert_eq!(r.report()["cost"].as_f64(), Some(5.0));
    let r = solve_with_budget(serde_json::json!(4.5));
    r.assert_code(exit::INFEASIBLE).assert_no_panic();
    assert_eq!(r.report()["status"], "infeasible");
}

#[test]
fn bad_budgets_are_bad_input() {
    for (max, needle) in [
        (serde_json::json!(-1.0), "must be finite and >= 0"),
        (serde_json::json!("lots"), "must be a number"),
    ] {
        let r = solve_with_budget(max);
        r.assert_code(exit::BAD_INPUT).assert_no_panic();
        r.assert_stderr_has(&["constraints[1].max", needle]);
    }
}

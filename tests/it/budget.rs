//! `budget`: every strategy against a brute force with the budget around the optimum,
//! and its bad inputs.

use std::ffi::OsStr;

use copath::{PluginOptions, Status};
use proptest::prelude::*;

use crate::common::cases::{self, Case, Costs, GraphSpec};
use crate::common::{LIMITS, close, copath, exit, instance_json, registry, tempdir, write_json};

/// Graphs on 2 to 8 nodes with positive costs and up to 4 mandatory nodes.
fn case() -> impl Strategy<Value = Case> {
    let spec = GraphSpec {
        edges: |n| n..=4 * n,
        ..GraphSpec::new(2..=8, Costs::Positive)
    };
    cases::mandatory(cases::graph(spec), 4, false)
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
    #![proptest_config(crate::common::proptest_config(96))]

    #[test]
    fn every_strategy_respects_the_budget(c in case(), f in 0usize..5) {
        check_budget(c, f)?;
    }
}

/// Solves `c` with a budget of `[0.5, 0.999, 1, 1.001, 2][f]` times its optimum
/// (100 when it has none) with every strategy, against the oracle.
fn check_budget(mut c: Case, f: usize) -> Result<(), TestCaseError> {
    let optimum = c.optimum();
    // Budgets below, at and above the optimum (and some when there is none).
    let factor = [0.5, 0.999, 1.0, 1.001, 2.0][f];
    let budget = optimum.map_or(100.0, |o| o * factor);
    c.rules.budget = Some(budget);
    let inst = c.instance();
    let fits = optimum.is_some_and(|o| o <= budget * (1.0 + 1e-12));
    prop_assert_eq!(fits, c.optimum().is_some(), "the oracle with the budget");
    for &(name, opts, bounder) in STRATEGIES {
        let mut o = PluginOptions::new();
        for &(k, val) in opts {
            o.set(k, val);
        }
        let s = registry().build_strategy(name, &o).unwrap();
        let b = registry()
            .build_bounder(bounder, &PluginOptions::new())
            .unwrap();
        let r = copath::solve(&inst, s.as_ref(), Some(b.as_ref()), LIMITS)
            .map_err(|e| TestCaseError::fail(format!("{name} {opts:?}: {e}")))?;
        if fits {
            prop_assert_eq!(
                r.status,
                Status::Optimal,
                "{} {:?} budget {}: {:?}",
                name,
                opts,
                budget,
                r
            );
            let cost = c
                .check_walk(&r)
                .map_err(|e| TestCaseError::fail(format!("{name} {opts:?}: {e}")))?;
            prop_assert!(close(cost, optimum.unwrap()));
        } else {
            prop_assert_eq!(
                r.status,
                Status::Infeasible,
                "{} {:?} budget {} optimum {:?}: {:?}",
                name,
                opts,
                budget,
                optimum,
                r
            );
            prop_assert!(r.path.is_none());
        }
    }
    Ok(())
}

/// Failures the property test once found (its former generator's regressions).
#[test]
fn past_failures() {
    let c = Case {
        n: 6,
        directed: false,
        edges: vec![
            (1, 4, 0.5),
            (4, 2, 3.0),
            (0, 1, 6.5),
            (5, 5, 2.0),
            (5, 1, 3.5),
            (5, 5, 3.0),
            (3, 0, 7.5),
            (1, 4, 1.0),
            (1, 2, 2.5),
            (3, 2, 7.0),
            (2, 2, 1.0),
            (4, 5, 1.5),
            (0, 4, 4.5),
            (2, 1, 7.5),
        ],
        start: 0,
        dest: 3,
        mandatory: Some(vec![3, 2, 0, 4]),
        ..Case::default()
    };
    check_budget(c, 2).unwrap_or_else(|e| panic!("{e}"));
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

//! Property tests of `dp` through the library API on small random instances, against
//! a brute force over every order of the mandatory nodes on an all-pairs
//! shortest-path matrix computed here (Floyd–Warshall), not by the framework.

use copath::{Instance, PluginOptions, SolveReport, Status};
use proptest::prelude::*;

use crate::common::cases::{self, Case, Costs, GraphSpec};
use crate::common::{LIMITS, close, registry};

/// Mostly larger graphs (so that many cases have several distinct mandatory nodes),
/// edge counts from empty to dense (so that both outcomes are common), up to 9 served
/// nodes (the brute force stays at <= 9! orders); one case in ten has no `mandatory`
/// constraint at all (a plain shortest path).
fn case() -> impl Strategy<Value = Case> {
    cases::mandatory(
        cases::graph(GraphSpec::new(1..=12, Costs::Mixed(1e6))),
        9,
        true,
    )
}

fn solve_with(strategy: &str, inst: &Instance) -> SolveReport {
    let s = registry()
        .build_strategy(strategy, &PluginOptions::new())
        .expect("strategy builds");
    copath::solve(inst, s.as_ref(), None, LIMITS)
        .unwrap_or_else(|e| panic!("{strategy} failed: {e}"))
}

/// Checks a report of `case` against the brute-force optimum.
fn check(case: &Case, report: &SolveReport, optimum: Option<f64>) -> Result<(), TestCaseError> {
    let Some(optimum) = optimum else {
        prop_assert_eq!(report.status, Status::Infeasible);
        prop_assert!(report.path.is_none() && report.cost.is_none() && report.order.is_none());
        return Ok(());
    };
    prop_assert_eq!(report.status, Status::Optimal);
    let cost = case.check_walk(report).map_err(TestCaseError::fail)?;
    prop_assert!(
        close(cost, optimum),
        "cost {} but the brute force finds {}",
        cost,
        optimum
    );
    prop_assert_eq!(report.lower_bound, Some(cost));
    prop_assert_eq!(report.gap, Some(0.0));
    Ok(())
}

proptest! {
    #![proptest_config(crate::common::proptest_config(200))]

    #[test]
    fn dp_matches_brute_force(case in case()) {
        let inst = case.instance();
        let optimum = case.optimum();
        let report = solve_with("dp", &inst);
        check(&case, &report, optimum)?;
        prop_assert_eq!(report.strategy.as_str(), "dp");
        // `auto` delegates to an exact strategy: same status and optimum.
        let auto = solve_with("auto", &inst);
        check(&case, &auto, optimum)?;
    }
}

/// Hand-made cases the generator may miss, through the same checks.
#[test]
fn fixed_edge_cases() {
    let cases = [
        // A single node: start = dest, mandatory is the start itself.
        Case {
            n: 1,
            directed: false,
            edges: vec![],
            start: 0,
            dest: 0,
            mandatory: Some(vec![0, 0]),
            ..Case::default()
        },
        // Mandatory node behind a one-way arc: infeasible.
        Case {
            n: 3,
            directed: true,
            edges: vec![(0, 1, 1.0), (2, 0, 1.0)],
            start: 0,
            dest: 1,
            mandatory: Some(vec![2]),
            ..Case::default()
        },
        // Directed triangle: serving 2 before 1 costs a detour.
        Case {
            n: 3,
            directed: true,
            edges: vec![(0, 1, 1.0), (1, 2, 1.0), (2, 0, 5.0)],
            start: 0,
            dest: 0,
            mandatory: Some(vec![2, 1, 2]),
            ..Case::default()
        },
        // Zero-cost cycles and parallel edges.
        Case {
            n: 4,
            directed: false,
            edges: vec![
                (0, 1, 0.0),
                (1, 2, 0.0),
                (2, 0, 0.0),
                (2, 3, 7.0),
                (2, 3, 3.0),
            ],
            start: 3,
            dest: 1,
            mandatory: Some(vec![0, 3, 1]),
            ..Case::default()
        },
        // Disconnected start and dest.
        Case {
            n: 2,
            directed: false,
            edges: vec![],
            start: 0,
            dest: 1,
            mandatory: None,
            ..Case::default()
        },
    ];
    for case in &cases {
        let optimum = case.optimum();
        let report = solve_with("dp", &case.instance());
        check(case, &report, optimum).unwrap_or_else(|e| panic!("{case:?}: {e}"));
    }
}

//! Resource constraints (`time-windows`, `capacity`): every strategy that honours
//! resources against the brute-force oracle on random instances with |M| ≤ 8, alone
//! and mixed with precedence, forbidden nodes and a budget (infeasible cases included);
//! every answer re-checked on the test's own graph; strategies that cannot honour a
//! resource refuse it; bad inputs are input errors naming the field.

use copath::{Error, Instance, Limits, PluginOptions, SolveReport, Status};
use proptest::prelude::*;
use serde_json::{Value, json};

use crate::common::cases::{self, Among, Case, Costs, GraphSpec};
use crate::common::{close, copath, exit, registry, tempdir, write_json};

/// Graphs on 4 to 11 nodes, up to 8 served nodes, windows or a capacity or both, and
/// now and then precedence pairs among the served nodes, a forbidden node (not a
/// served one) and a budget.
fn case() -> impl Strategy<Value = Case> {
    let spec = GraphSpec {
        edges: |n| n..=4 * n,
        ..GraphSpec::new(4..=11, Costs::Halves)
    };
    let base = cases::mandatory(cases::graph(spec), 8, false);
    let base = cases::precedence(base, Among::Served, 0..=3, 2);
    let base = cases::forbidden(cases::resources(base), 1, 0, true);
    cases::budget(base, 2)
}

/// The strategies that honour resources, with their options and bounders.
const RESOURCE_STRATEGIES: &[crate::common::StrategyEntry] = &[
    ("dp", &[], "none"),
    ("bnb", &[], "local-search"),
    ("bnb", &[("lower-bound", "pi")], "none"),
    ("bnb", &[("lower-bound", "none")], "nearest"),
    ("auto", &[], "none"),
    ("milp", &[], "none"),
];

fn run(
    inst: &Instance,
    name: &str,
    opts: &[(&str, &str)],
    bounder: &str,
) -> copath::Result<SolveReport> {
    let mut o = PluginOptions::new();
    for &(k, v) in opts {
        o.set(k, v);
    }
    let s = registry().build_strategy(name, &o)?;
    let b = registry().build_bounder(bounder, &PluginOptions::new())?;
    let limits = Limits {
        time: Some(std::time::Duration::from_secs(20)),
        nodes: None,
        cancel: None,
    };
    copath::solve(inst, s.as_ref(), Some(b.as_ref()), limits.clone())
}

proptest! {
    #![proptest_config(crate::common::proptest_config(96))]

    #[test]
    fn every_resource_strategy_agrees_with_brute_force(c in case()) {
        check_lineup(&c)?;
    }
}

/// Solves `c` with every strategy that honours resources, against the oracle; the
/// others must refuse it.
fn check_lineup(c: &Case) -> Result<(), TestCaseError> {
    let inst = c.instance();
    let want = c.optimum();
    for &(name, opts, bounder) in RESOURCE_STRATEGIES {
        let label = format!("{name} {opts:?} + {bounder}");
        let r = run(&inst, name, opts, bounder).unwrap_or_else(|e| panic!("{label}: {e}"));
        match (r.status, want) {
            (Status::Optimal, Some(w)) => {
                prop_assert!(
                    close(r.cost.unwrap(), w),
                    "{label}: cost {:?}, oracle {w}",
                    r.cost
                );
                c.check_walk(&r)
                    .map_err(|m| TestCaseError::fail(format!("{label}: {m}")))?;
            }
            (Status::Infeasible, None) => {}
            // Only milp may run into the limit on these sizes, and then it claims
            // nothing beyond a valid solution and bound.
            (Status::Feasible, Some(w)) if name == "milp" => {
                prop_assert!(r.cost.unwrap() >= w - 1e-6);
                prop_assert!(r.lower_bound.is_none_or(|lb| lb <= w + 1e-6));
                c.check_walk(&r)
                    .map_err(|m| TestCaseError::fail(format!("{label}: {m}")))?;
            }
            (Status::Unknown, _) if name == "milp" => {}
            (status, w) => prop_assert!(false, "{label}: {status} ({:?}), oracle {w:?}", r.cost),
        }
    }
    // A strategy that cannot carry resource states refuses them clearly.
    let has_resource = c
        .constraints()
        .iter()
        .any(|v| v["type"] == "time-windows" || v["type"] == "capacity");
    if has_resource {
        let err = run(&inst, "astar-mst", &[], "none").unwrap_err();
        prop_assert!(matches!(err, Error::Unsupported { .. }), "{err}");
        prop_assert!(err.to_string().contains("resource"), "{err}");
    }
    Ok(())
}

/// Failures the property test once found (its former generator's regressions).
#[test]
fn past_failures() {
    // Only zero-cost self-loops; start = dest, nothing to serve.
    let c = Case {
        n: 4,
        directed: false,
        edges: vec![(0, 0, 0.0); 4],
        start: 0,
        dest: 0,
        mandatory: Some(Vec::new()),
        ..Case::default()
    };
    check_lineup(&c).unwrap_or_else(|e| panic!("{e}"));
}

fn town_with(constraints: Value) -> Value {
    let text = std::fs::read_to_string("examples/instances/town.json").unwrap();
    let mut v: Value = serde_json::from_str(&text).unwrap();
    v["constraints"] = constraints;
    v
}

#[test]
fn bad_windows_and_demands_are_input_errors_naming_the_field() {
    let dir = tempdir();
    let cases = [
        (
            json!({"type": "time-windows", "windows": [{"node": 5, "open": -1.0}]}),
            "windows[0].open",
        ),
        (
            json!({"type": "time-windows", "windows": [{"node": 5, "open": 9.0, "close": 3.0}]}),
            "windows[0]",
        ),
        (
            json!({"type": "time-windows", "windows": [{"node": 99}]}),
            "windows[0].node",
        ),
        (
            json!({"type": "time-windows", "windows": [{"node": 0}]}),
            "start",
        ),
        (
            json!({"type": "time-windows", "windows": [{"node": 5, "opn": 1.0}]}),
            "opn",
        ),
        (
            json!({"type": "time-windows", "windows": [{"node": 5}, {"node": 5}]}),
            "two windows",
        ),
        (
            json!({"type": "time-windows", "windows": [], "start_time": -3.0}),
            "start_time",
        ),
        (
            json!({"type": "capacity", "capacity": -1.0, "demands": []}),
            "capacity",
        ),
        (
            json!({"type": "capacity", "capacity": 5.0, "initial_load": 6.0, "demands": []}),
            "initial_load",
        ),
        (
            json!({"type": "capacity", "capacity": 5.0, "demands": [{"node": 99, "load": 1.0}]}),
            "demands[0].node",
        ),
        (
            json!({"type": "capacity", "capacity": 5.0, "demands": [{"node": 5, "load": "x"}]}),
            "demands[0].load",
        ),
        (json!({"type": "capacity", "demands": []}), "capacity"),
    ];
    for (i, (c, needle)) in cases.iter().enumerate() {
        let file = write_json(dir.path(), &format!("bad{i}.json"), &town_with(json!([c])));
        let run = copath(["solve".as_ref(), file.as_os_str()]);
        run.assert_code(exit::BAD_INPUT).assert_no_panic();
        assert!(
            run.stderr.contains(needle),
            "case {i}: {needle} not in {}",
            run.stderr
        );
    }
}

#[test]
fn a_tight_window_changes_the_order_and_an_impossible_one_is_infeasible() {
    let dir = tempdir();
    // Without windows the vehicle serves 5, then 6 on its way to the destination.
    // With service at 5 opening at 150 and at 6 closing at 100 (it lies 89.6 from the
    // depot, through 5), it serves 6 first, passing 5 (a visit), and comes back to 5;
    // with 6 closing at 50 no walk meets it.
    let free = town_with(json!([{"type": "mandatory", "nodes": [5, 6]}]));
    let free = copath([
        "solve".as_ref(),
        write_json(dir.path(), "free.json", &free).as_os_str(),
    ])
    .report();
    assert_eq!(free["order"], json!([5, 6]), "{free}");
    let tight = town_with(
        json!([{"type": "time-windows", "windows": [{"node": 5, "open": 150.0}, {"node": 6, "close": 100.0}]}]),
    );
    let file = write_json(dir.path(), "tight.json", &tight);
    for strategy in ["dp", "bnb", "milp", "auto"] {
        let run = copath([
            "solve".as_ref(),
            file.as_os_str(),
            "--strategy".as_ref(),
            strategy.as_ref(),
            "--time-limit".as_ref(),
            "20".as_ref(),
        ]);
        run.assert_code(exit::SOLVED);
        let r = run.report();
        assert_eq!(r["status"], "optimal", "{strategy}: {r}");
        assert_eq!(r["order"][0], 6, "{strategy}: {r}");
        assert!(
            r["cost"].as_f64().unwrap() > free["cost"].as_f64().unwrap() + 1.0,
            "{r} vs {free}"
        );
    }
    let impossible = town_with(
        json!([{"type": "time-windows", "windows": [{"node": 5}, {"node": 6, "close": 50.0}]}]),
    );
    let file = write_json(dir.path(), "impossible.json", &impossible);
    let run = copath([
        "solve".as_ref(),
        file.as_os_str(),
        "--time-limit".as_ref(),
        "20".as_ref(),
    ]);
    run.assert_code(exit::INFEASIBLE);
    assert_eq!(run.report()["status"], "infeasible");
}

#[test]
fn verify_cross_checks_resource_instances_with_the_milp() {
    let dir = tempdir();
    let inst = town_with(json!([
        {"type": "time-windows", "windows": [{"node": 5, "open": 40.0, "close": 130.0, "service": 1.0}, {"node": 6, "close": 150.0}]},
        {"type": "capacity", "capacity": 3.0, "demands": [{"node": 5, "load": 2.0}, {"node": 3, "load": -2.0}]},
        {"type": "precedence", "pairs": [[5, 3]]}
    ]));
    let file = write_json(dir.path(), "mixed.json", &inst);
    let run = copath([
        "verify".as_ref(),
        "--skip".as_ref(),
        "astar-mst".as_ref(),
        file.as_os_str(),
        "--time-limit".as_ref(),
        "20".as_ref(),
    ]);
    run.assert_code(exit::SOLVED).assert_no_panic();
    assert!(run.stdout.contains("milp"), "{}", run.stdout);
}

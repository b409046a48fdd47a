//! `precedence` and `ordered`: every strategy against a brute force over the orders that
//! respect the pairs (`milp` in both formulations on every backend of the build); bad
//! inputs and cycles.

use std::ffi::OsStr;
use std::path::Path;

use copath::solvers::milp::{Backend, Formulation, Milp};
use copath::{Error, Instance, PluginOptions, SolveReport, Status};
use proptest::prelude::*;

use crate::common::cases::{self, Among, Case, Costs, Edge, GraphSpec};
use crate::common::oracle::Rules;
use crate::common::{LIMITS, close, copath, exit, instance_json, registry, tempdir, write_json};

/// Graphs on 3 to 9 nodes, up to 3 mandatory nodes, and up to 3 pairs among up to 7
/// nodes other than start and dest (about uniform: cycles occur).
fn case() -> impl Strategy<Value = Case> {
    let spec = GraphSpec {
        edges: |n| n..=4 * n,
        ..GraphSpec::new(3..=9, Costs::Halves)
    };
    let base = cases::mandatory(cases::graph(spec), 3, false);
    cases::precedence(base, Among::Inner(7), 0..=3, 2)
}

const STRATEGIES: &[crate::common::StrategyEntry] = &[
    ("dp", &[], "none"),
    ("auto", &[], "none"),
    ("bnb", &[("lower-bound", "pi")], "local-search"),
    ("bnb", &[("lower-bound", "one-tree")], "local-search"),
    ("bnb", &[("lower-bound", "none")], "nearest"),
    ("astar-mst", &[], "none"),
];

/// `milp` in every (formulation, backend) of this build.
fn milp_variants() -> Vec<Milp> {
    let mut out = Vec::new();
    for &b in Backend::available() {
        for f in [Formulation::Closure, Formulation::Graph] {
            out.push(Milp::new(f, b));
        }
    }
    out
}

/// Checks a report against the brute-force `optimum` of `c`: optimal at that cost and
/// serving in precedence order, or infeasible when nothing respects the pairs.
fn check(c: &Case, optimum: Option<f64>, who: &str, r: &SolveReport) -> Result<(), TestCaseError> {
    if let Some(optimum) = optimum {
        prop_assert_eq!(r.status, Status::Optimal, "{}: {:?}", who, r);
        prop_assert!(
            close(r.cost.unwrap(), optimum),
            "{}: {:?} vs {}",
            who,
            r.cost,
            optimum
        );
        c.check_walk(r)
            .map_err(|e| TestCaseError::fail(format!("{who}: {e}")))?;
        let order: Vec<usize> = r
            .order
            .as_ref()
            .unwrap()
            .iter()
            .map(|&v| v as usize)
            .collect();
        for &(a, b) in &c.rules.precedence {
            let pa = order.iter().position(|&x| x == a);
            let pb = order.iter().position(|&x| x == b);
            prop_assert!(
                pa < pb,
                "{}: {} must be served before {} in {:?}",
                who,
                a,
                b,
                order
            );
        }
    } else {
        prop_assert_eq!(r.status, Status::Infeasible, "{}: {:?}", who, r);
    }
    Ok(())
}

/// Solves `inst` with a milp variant; `None` when the graph formulation on microlp
/// refuses the layered model as over its guard (`GRAPH_LAYERED_MAX_SIZE_MICROLP`).
fn solve_with(inst: &Instance, m: &Milp) -> Result<Option<SolveReport>, TestCaseError> {
    match copath::solve(inst, m, None, LIMITS) {
        Ok(r) => Ok(Some(r)),
        Err(Error::TooLarge { message, .. })
            if (m.formulation(), m.backend()) == (Formulation::Graph, Backend::Microlp)
                && message.contains("layered") =>
        {
            Ok(None)
        }
        Err(e) => Err(TestCaseError::fail(format!("{}: {e}", milp_label(m)))),
    }
}

fn milp_label(m: &Milp) -> String {
    format!("milp({}, {})", m.formulation(), m.backend())
}

proptest! {
    #![proptest_config(crate::common::proptest_config(128))]

    #[test]
    fn every_strategy_serves_in_precedence_order(c in case()) {
        check_lineup(&c)?;
    }

}

/// Solves `c` with every strategy and every milp variant, against the oracle.
fn check_lineup(c: &Case) -> Result<(), TestCaseError> {
    let inst = c.instance();
    let optimum = c.optimum();
    for &(name, opts, bounder) in STRATEGIES {
        let mut o = PluginOptions::new();
        for &(k, v) in opts {
            o.set(k, v);
        }
        let s = registry().build_strategy(name, &o).unwrap();
        let b = registry()
            .build_bounder(bounder, &PluginOptions::new())
            .unwrap();
        let r = copath::solve(&inst, s.as_ref(), Some(b.as_ref()), LIMITS)
            .map_err(|e| TestCaseError::fail(format!("{name} {opts:?}: {e}")))?;
        check(c, optimum, &format!("{name} {opts:?}"), &r)?;
    }
    for m in milp_variants() {
        if let Some(r) = solve_with(&inst, &m)? {
            check(c, optimum, &milp_label(&m), &r)?;
        }
    }
    Ok(())
}

/// Failures the property test once found (its former generator's regressions).
#[test]
fn past_failures() {
    let cases = [
        Case {
            n: 8,
            directed: false,
            edges: vec![
                (6, 1, 1.0),
                (2, 5, 5.0),
                (5, 0, 4.0),
                (5, 6, 5.5),
                (7, 7, 1.0),
                (3, 2, 0.5),
                (6, 3, 3.5),
                (2, 6, 2.0),
                (4, 6, 1.5),
                (2, 2, 1.0),
                (6, 2, 9.5),
                (3, 1, 4.5),
                (4, 7, 9.5),
                (0, 1, 2.0),
                (6, 4, 1.5),
                (1, 6, 1.5),
                (7, 4, 1.5),
                (5, 2, 5.5),
                (4, 0, 7.5),
                (1, 2, 5.5),
            ],
            start: 3,
            dest: 5,
            mandatory: Some(vec![6, 6, 0]),
            rules: Rules {
                precedence: vec![(2, 7), (4, 1), (1, 4)],
                ..Rules::default()
            },
            ..Case::default()
        },
        Case {
            n: 8,
            directed: false,
            edges: vec![
                (0, 1, 3.0),
                (5, 7, 1.5),
                (5, 5, 8.0),
                (2, 2, 9.5),
                (4, 3, 7.0),
                (3, 7, 7.0),
                (6, 6, 8.0),
                (3, 6, 0.5),
                (2, 1, 0.5),
                (2, 7, 5.0),
                (6, 5, 6.0),
                (6, 7, 9.0),
                (2, 0, 8.0),
                (6, 3, 1.5),
                (6, 2, 2.0),
                (3, 1, 4.5),
                (6, 4, 7.5),
                (5, 0, 9.0),
                (0, 7, 9.5),
                (1, 3, 3.5),
                (3, 3, 1.5),
                (7, 2, 6.0),
                (3, 7, 9.0),
                (6, 3, 4.0),
                (6, 2, 9.5),
                (0, 1, 5.5),
                (7, 2, 0.5),
            ],
            start: 3,
            dest: 2,
            mandatory: Some(vec![6, 5]),
            rules: Rules {
                precedence: vec![(1, 6), (4, 5), (0, 5)],
                ..Rules::default()
            },
            ..Case::default()
        },
    ];
    for c in &cases {
        check_lineup(c).unwrap_or_else(|e| panic!("{e}"));
    }
}

proptest! {
    #![proptest_config(crate::common::proptest_config(128))]

    /// Denser pair sets than above (chains, and cycles that make the instance
    /// infeasible), for the formulations whose precedence rows are new.
    #[test]
    fn milp_serves_in_precedence_order_under_many_pairs(c in many_pairs()) {
        let inst = c.instance();
        let optimum = c.optimum();
        let dp = registry().build_strategy("dp", &PluginOptions::new()).unwrap();
        let r = copath::solve(&inst, dp.as_ref(), None, LIMITS).unwrap();
        check(&c, optimum, "dp", &r)?;
        for m in milp_variants() {
            if let Some(r) = solve_with(&inst, &m)? {
                check(&c, optimum, &milp_label(&m), &r)?;
            }
        }
    }
}

proptest! {
    #![proptest_config(crate::common::proptest_config(60))]

    /// `ordered [a, b, c]` and the pairs (a, b), (b, c) agree, for every strategy that
    /// takes them.
    #[test]
    fn ordered_is_a_chain_of_precedence_pairs(c in ordered_chain()) {
        check_ordered(&c)?;
    }
}

/// 5 to 10 nodes with positive costs; 1 to 7 pairs on up to 7 nodes other than start
/// and dest: chains, forks, and one pair in ten backward (a cycle now and then: then
/// the instance is infeasible); up to 4 more mandatory nodes.
fn many_pairs() -> impl Strategy<Value = Case> {
    let spec = GraphSpec {
        edges: |n| 2 * n..=5 * n,
        ..GraphSpec::new(5..=10, Costs::Positive)
    };
    let base = cases::mandatory(cases::graph(spec), 4, false);
    cases::precedence(base, Among::Inner(7), 1..=7, 10)
}

/// 6 to 9 nodes with costs 1 to 9 (as halves), one mandatory node, and a chain of 3
/// distinct nodes other than start and dest.
fn ordered_chain() -> impl Strategy<Value = Case> {
    let spec = GraphSpec {
        edges: |n| 3 * n..=3 * n,
        ..GraphSpec::new(6..=9, Costs::Positive)
    };
    cases::chain(cases::mandatory(cases::graph(spec), 1, false), 3)
}

/// Solves `c` with its chain written as an `ordered` list, with dp, bnb, astar-mst and
/// every milp variant, against the oracle on the pairs.
fn check_ordered(c: &Case) -> Result<(), TestCaseError> {
    let mut seq: Vec<usize> = c.rules.precedence.iter().map(|p| p.0).collect();
    seq.extend(c.rules.precedence.last().map(|p| p.1));
    let mut v = c.json();
    let cs = v["constraints"].as_array_mut().unwrap();
    cs.retain(|x| x["type"] != "precedence");
    cs.push(serde_json::json!({"type": "ordered", "nodes": seq}));
    let inst = Instance::from_json_str(&v.to_string(), Path::new("o.json")).unwrap();
    let optimum = c.optimum();
    let mut lineup: Vec<(String, Option<SolveReport>)> = Vec::new();
    for name in ["dp", "bnb", "astar-mst"] {
        let s = registry()
            .build_strategy(name, &PluginOptions::new())
            .unwrap();
        let r = copath::solve(&inst, s.as_ref(), None, LIMITS).unwrap();
        lineup.push((name.to_string(), Some(r)));
    }
    for m in milp_variants() {
        lineup.push((milp_label(&m), solve_with(&inst, &m)?));
    }
    for (name, r) in lineup {
        let Some(r) = r else { continue };
        check(c, optimum, &name, &r)?;
        if optimum.is_some() {
            let order: Vec<usize> = r.order.unwrap().iter().map(|&x| x as usize).collect();
            let served: Vec<usize> = order.into_iter().filter(|x| seq.contains(x)).collect();
            prop_assert_eq!(&served, &seq, "{}", name);
        }
    }
    Ok(())
}

fn solve(v: &serde_json::Value, extra: &[&str]) -> crate::common::Run {
    let dir = tempdir();
    let f = write_json(dir.path(), "i.json", v);
    let mut args: Vec<&OsStr> = vec![OsStr::new("solve")];
    args.extend(extra.iter().map(OsStr::new));
    args.push(f.as_os_str());
    copath(args)
}

/// A line 0 - 1 - 2 - 3 - 4 from 0 to 4; serving 3 before 1 costs a detour.
fn line(pairs: serde_json::Value) -> serde_json::Value {
    let mut v = instance_json(
        5,
        false,
        &[(0, 1, 1.0), (1, 2, 1.0), (2, 3, 1.0), (3, 4, 1.0)],
        0,
        4,
        Some(&[]),
    );
    v["constraints"]
        .as_array_mut()
        .unwrap()
        .push(serde_json::json!({"type": "precedence", "pairs": pairs}));
    v
}

#[test]
fn passing_through_is_not_serving() {
    // 3 before 1: the walk passes 1 on the way to 3, then must come back for it.
    let r = solve(&line(serde_json::json!([[3, 1]])), &[]);
    r.assert_code(exit::SOLVED);
    let rep = r.report();
    assert_eq!(rep["cost"].as_f64(), Some(8.0), "{rep}");
    assert_eq!(rep["order"], serde_json::json!([3, 1]));
}

#[test]
fn a_cycle_of_pairs_is_infeasible() {
    let cycle = line(serde_json::json!([[1, 3], [3, 2], [2, 1]]));
    for extra in [
        &[][..],
        &["--strategy", "milp"],
        &["--strategy", "milp", "--option", "formulation=graph"],
    ] {
        let r = solve(&cycle, extra);
        r.assert_code(exit::INFEASIBLE).assert_no_panic();
        assert_eq!(r.report()["status"], "infeasible", "{extra:?}");
    }
    // A cycle among some of the nodes only, next to a free one: every node still has a
    // position, so the empty-range shortcut does not apply and the model must prove it.
    let mut v = line(serde_json::json!([[1, 2], [2, 1]]));
    v["constraints"][0]["nodes"] = serde_json::json!([3]);
    for m in milp_variants() {
        let inst = Instance::from_json_str(&v.to_string(), Path::new("c.json")).unwrap();
        let r = copath::solve(&inst, &m, None, LIMITS).unwrap();
        assert_eq!(r.status, Status::Infeasible, "{}", milp_label(&m));
    }
}

#[test]
fn milp_serves_in_precedence_order_in_both_formulations() {
    // 3 before 1 on the line 0 - 1 - 2 - 3 - 4: the walk passes 1 on the way to 3 (a
    // visit), serves 3, and comes back to serve 1.
    for extra in [
        &["--strategy", "milp"][..],
        &["--strategy", "milp", "--option", "formulation=graph"],
        &["--strategy", "milp", "--option", "backend=microlp"],
        &[
            "--strategy",
            "milp",
            "--option",
            "formulation=graph",
            "--option",
            "backend=microlp",
        ],
    ] {
        let r = solve(&line(serde_json::json!([[3, 1]])), extra);
        r.assert_code(exit::SOLVED).assert_no_panic();
        let rep = r.report();
        assert_eq!(rep["status"], "optimal", "{extra:?}: {rep}");
        assert_eq!(rep["cost"].as_f64(), Some(8.0), "{extra:?}: {rep}");
        assert_eq!(rep["order"], serde_json::json!([3, 1]), "{extra:?}: {rep}");
        let path = crate::common::nodes(&rep["path"]);
        let at3 = path.iter().position(|&v| v == 3).unwrap();
        assert!(path[at3..].contains(&1), "{extra:?}: {rep}");
    }
}

#[test]
fn verify_runs_every_row_on_a_precedence_instance() {
    // No row is skipped as unsupported but `bnc`'s (it declares mandatory nodes only
    // and refuses precedence): milp takes precedence in both formulations.
    let dir = tempdir();
    let f = write_json(
        dir.path(),
        "p.json",
        &line(serde_json::json!([[3, 1], [2, 1]])),
    );
    let r = copath([OsStr::new("verify"), f.as_os_str()]);
    r.assert_code(exit::SOLVED).assert_no_panic();
    assert!(
        !r.stdout
            .lines()
            .any(|l| l.contains("skipped") && !l.trim_start().starts_with("bnc ")),
        "{}",
        r.stdout
    );
    for label in ["milp(closure", "milp(graph"] {
        let row = r
            .stdout
            .lines()
            .find(|l| l.trim_start().starts_with(label))
            .unwrap_or_else(|| panic!("no {label} row:\n{}", r.stdout));
        assert!(row.contains(" optimal "), "{row}");
    }
    assert!(
        r.stdout.contains("verdict: agree, optimum 8 "),
        "{}",
        r.stdout
    );
}

#[test]
fn bad_pairs_are_bad_input() {
    for (pairs, needles) in [
        (
            serde_json::json!([[0, 2]]),
            vec!["constraints[1].pairs[0][0]", "start"],
        ),
        (
            serde_json::json!([[2, 4]]),
            vec!["pairs[0][1]", "destination"],
        ),
        (serde_json::json!([[2, 2]]), vec!["pairs[0]", "itself"]),
        (
            serde_json::json!([[2, 9]]),
            vec!["pairs[0][1]", "out of range"],
        ),
        (serde_json::json!([[2]]), vec!["pairs[0]", "pair"]),
    ] {
        let r = solve(&line(pairs), &[]);
        r.assert_code(exit::BAD_INPUT).assert_no_panic();
        r.assert_stderr_has(&needles);
    }
}

/// Found by the property test: astar-mst once served every mandatory node at its first
/// visit, ignoring the pairs; the pipeline's verification caught it.
#[test]
fn astar_serves_only_when_the_predecessors_are_served() {
    let edges: &[Edge] = &[
        (7, 6, 3.0),
        (8, 7, 1.0),
        (6, 0, 3.0),
        (3, 1, 9.0),
        (0, 2, 6.0),
        (8, 0, 4.0),
        (1, 5, 0.0),
        (8, 8, 5.5),
        (4, 8, 4.5),
        (4, 2, 7.5),
        (0, 6, 7.0),
        (2, 5, 4.5),
        (5, 6, 2.0),
        (7, 2, 8.0),
        (4, 3, 8.5),
        (2, 5, 0.0),
        (1, 1, 0.5),
        (5, 5, 1.0),
        (2, 1, 7.0),
        (6, 3, 1.0),
        (6, 2, 2.0),
        (5, 5, 0.5),
        (7, 0, 4.5),
        (7, 8, 4.5),
        (5, 8, 2.5),
        (0, 8, 6.0),
        (2, 5, 3.0),
        (4, 6, 0.5),
        (1, 4, 6.5),
        (7, 8, 9.0),
        (3, 0, 9.5),
        (4, 8, 4.5),
        (4, 3, 6.5),
        (6, 6, 1.5),
    ];
    let c = Case {
        n: 9,
        directed: false,
        edges: edges.to_vec(),
        start: 8,
        dest: 7,
        mandatory: Some(vec![6, 5, 6]),
        rules: crate::common::oracle::Rules {
            precedence: vec![(6, 2), (5, 6)],
            ..Default::default()
        },
        ..Case::default()
    };
    let inst = c.instance();
    for name in ["astar-mst", "dp", "bnb"] {
        let s = registry()
            .build_strategy(name, &PluginOptions::new())
            .unwrap();
        let r = copath::solve(&inst, s.as_ref(), None, LIMITS).unwrap();
        assert_eq!(r.status, Status::Optimal, "{name}");
        assert!(
            close(r.cost.unwrap(), c.optimum().unwrap()),
            "{name}: {r:?}"
        );
        assert_eq!(r.order, Some(vec![5, 6, 2]), "{name}");
    }
}

#[test]
fn bad_ordered_lists_are_bad_input() {
    for (nodes, needles) in [
        (
            serde_json::json!([2, 3, 2]),
            vec!["constraints[1].nodes[2]", "twice"],
        ),
        (serde_json::json!([4, 2]), vec!["nodes[0]", "destination"]),
        (serde_json::json!([2, 11]), vec!["nodes[1]", "out of range"]),
    ] {
        let mut v = instance_json(
            5,
            false,
            &[(0, 1, 1.0), (1, 2, 1.0), (2, 3, 1.0), (3, 4, 1.0)],
            0,
            4,
            Some(&[]),
        );
        v["constraints"]
            .as_array_mut()
            .unwrap()
            .push(serde_json::json!({"type": "ordered", "nodes": nodes}));
        let r = solve(&v, &[]);
        r.assert_code(exit::BAD_INPUT).assert_no_panic();
        r.assert_stderr_has(&needles);
    }
}

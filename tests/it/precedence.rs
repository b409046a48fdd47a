//! `precedence` and `ordered`: every strategy against a brute force over the orders that
//! respect the pairs (`milp` in both formulations on every backend of the build); bad
//! inputs and cycles.

use std::ffi::OsStr;
use std::path::Path;

use copath::solvers::milp::{Backend, Formulation, Milp};
use copath::{Instance, Limits, PluginOptions, SearchStrategy, SolveReport, Status};
use proptest::prelude::*;

use crate::common::{
    close, copath, exit, floyd_warshall, instance_json, registry, tempdir, write_json,
};

type Edge = (usize, usize, f64);

#[derive(Debug, Clone)]
struct Case {
    n: usize,
    directed: bool,
    edges: Vec<Edge>,
    start: usize,
    dest: usize,
    mandatory: Vec<usize>,
    pairs: Vec<(usize, usize)>,
}

fn case() -> impl Strategy<Value = Case> {
    (3usize..=9, any::<bool>(), any::<u64>()).prop_map(|(n, directed, seed)| {
        let mut rng = crate::common::Rng::new(seed);
        let m = rng.below(3 * n) + n;
        let edges: Vec<Edge> = (0..m)
            .map(|_| (rng.below(n), rng.below(n), (rng.below(20)) as f64 * 0.5))
            .collect();
        let start = rng.below(n);
        let dest = rng.below(n);
        let inner: Vec<usize> = (0..n).filter(|&u| u != start && u != dest).collect();
        let mandatory: Vec<usize> = (0..rng.below(4))
            .map(|_| inner[rng.below(inner.len())])
            .collect();
        let mut pairs = Vec::new();
        if inner.len() >= 2 {
            for _ in 0..rng.below(4) {
                let a = inner[rng.below(inner.len())];
                let b = inner[rng.below(inner.len())];
                if a != b {
                    pairs.push((a, b));
                }
            }
        }
        Case {
            n,
            directed,
            edges,
            start,
            dest,
            mandatory,
            pairs,
        }
    })
}

impl Case {
    fn json(&self) -> serde_json::Value {
        let mut v = instance_json(
            self.n,
            self.directed,
            &self.edges,
            self.start,
            self.dest,
            Some(&self.mandatory),
        );
        let pairs: Vec<[usize; 2]> = self.pairs.iter().map(|&(a, b)| [a, b]).collect();
        v["constraints"]
            .as_array_mut()
            .unwrap()
            .push(serde_json::json!({"type": "precedence", "pairs": pairs}));
        v
    }

    /// The best cost over the service orders that respect every pair.
    fn optimum(&self) -> f64 {
        let d = floyd_warshall(self.n, self.directed, &self.edges);
        let mut serve: Vec<usize> = Vec::new();
        for &u in self
            .mandatory
            .iter()
            .chain(self.pairs.iter().flat_map(|p| [&p.0, &p.1]))
        {
            if !serve.contains(&u) {
                serve.push(u);
            }
        }
        let mut best = f64::INFINITY;
        let mut order = Vec::new();
        let mut used = vec![false; serve.len()];
        fn go(
            c: &Case,
            d: &[Vec<f64>],
            serve: &[usize],
            used: &mut [bool],
            order: &mut Vec<usize>,
            best: &mut f64,
        ) {
            if order.len() == serve.len() {
                let mut at = c.start;
                let mut cost = 0.0;
                for &x in order.iter() {
                    cost += d[at][x];
                    at = x;
                }
                *best = best.min(cost + d[at][c.dest]);
                return;
            }
            for i in 0..serve.len() {
                let x = serve[i];
                // x may come next only when everything that must precede it is placed.
                if used[i] || c.pairs.iter().any(|&(a, b)| b == x && !order.contains(&a)) {
                    continue;
                }
                used[i] = true;
                order.push(x);
                go(c, d, serve, used, order, best);
                order.pop();
                used[i] = false;
            }
        }
        go(self, &d, &serve, &mut used, &mut order, &mut best);
        best
    }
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
fn check(c: &Case, optimum: f64, who: &str, r: &SolveReport) -> Result<(), TestCaseError> {
    if optimum.is_finite() {
        prop_assert_eq!(r.status, Status::Optimal, "{}: {:?}", who, r);
        prop_assert!(
            close(r.cost.unwrap(), optimum),
            "{}: {:?} vs {}",
            who,
            r.cost,
            optimum
        );
        let order: Vec<usize> = r
            .order
            .as_ref()
            .unwrap()
            .iter()
            .map(|&v| v as usize)
            .collect();
        for &(a, b) in &c.pairs {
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

fn solve_with(inst: &Instance, m: &Milp) -> Result<SolveReport, TestCaseError> {
    copath::solve(inst, m, None, Limits::NONE)
        .map_err(|e| TestCaseError::fail(format!("{}: {e}", milp_label(m))))
}

fn milp_label(m: &Milp) -> String {
    format!("milp({}, {})", m.formulation(), m.backend())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]

    #[test]
    fn every_strategy_serves_in_precedence_order(c in case()) {
        let inst = copath::Instance::from_json_str(&c.json().to_string(), Path::new("case.json")).unwrap();
        let optimum = c.optimum();
        for &(name, opts, bounder) in STRATEGIES {
            let mut o = PluginOptions::new();
            for &(k, v) in opts {
                o.set(k, v);
            }
            let s = registry().build_strategy(name, &o).unwrap();
            let b = registry().build_bounder(bounder, &PluginOptions::new()).unwrap();
            let r = copath::solve(&inst, s.as_ref(), Some(b.as_ref()), Limits::NONE)
                .map_err(|e| TestCaseError::fail(format!("{name} {opts:?}: {e}")))?;
            check(&c, optimum, &format!("{name} {opts:?}"), &r)?;
        }
        for m in milp_variants() {
            let r = solve_with(&inst, &m)?;
            check(&c, optimum, &milp_label(&m), &r)?;
        }
    }

}

proptest! {
    // A fixed seed: a random draw can give microlp a layered graph model that runs for
    // many minutes (seen once in CI simulation), and a test must end.
    #![proptest_config(ProptestConfig {
        cases: 128,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x00c0_9a7f),
        ..ProptestConfig::default()
    })]

    /// Denser pair sets than above (chains, and cycles that make the instance
    /// infeasible), for the formulations whose precedence rows are new.
    #[test]
    fn milp_serves_in_precedence_order_under_many_pairs(c in many_pairs()) {
        let inst = copath::Instance::from_json_str(&c.json().to_string(), Path::new("case.json")).unwrap();
        let optimum = c.optimum();
        let dp = registry().build_strategy("dp", &PluginOptions::new()).unwrap();
        let r = copath::solve(&inst, dp.as_ref(), None, Limits::NONE).unwrap();
        check(&c, optimum, "dp", &r)?;
        for m in milp_variants() {
            let r = solve_with(&inst, &m)?;
            check(&c, optimum, &milp_label(&m), &r)?;
        }
    }
}

/// Up to 7 served nodes with 1 to 7 pairs among them: chains, forks, and now and then a
/// cycle (then the instance is infeasible).
fn many_pairs() -> impl Strategy<Value = Case> {
    (5usize..=10, any::<bool>(), any::<u64>()).prop_map(|(n, directed, seed)| {
        let mut rng = crate::common::Rng::new(seed);
        let m = rng.below(3 * n) + 2 * n;
        let edges: Vec<Edge> = (0..m)
            .map(|_| (rng.below(n), rng.below(n), (1 + rng.below(20)) as f64 * 0.5))
            .collect();
        let start = rng.below(n);
        let dest = if rng.below(4) == 0 {
            start
        } else {
            rng.below(n)
        };
        let mut pool: Vec<usize> = (0..n).filter(|&u| u != start && u != dest).collect();
        for i in (1..pool.len()).rev() {
            pool.swap(i, rng.below(i + 1));
        }
        pool.truncate(7);
        let mut pairs = Vec::new();
        for _ in 0..1 + rng.below(7) {
            let i = rng.below(pool.len() - 1);
            // Mostly forward along the pool (acyclic), sometimes backward.
            let j = i + 1 + rng.below(pool.len() - 1 - i);
            pairs.push(if rng.below(10) == 0 {
                (pool[j], pool[i])
            } else {
                (pool[i], pool[j])
            });
        }
        let mandatory: Vec<usize> = pool.iter().copied().filter(|_| rng.below(2) == 0).collect();
        Case {
            n,
            directed,
            edges,
            start,
            dest,
            mandatory,
            pairs,
        }
    })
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
        let r = copath::solve(&inst, &m, None, Limits::NONE).unwrap();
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
        mandatory: vec![6, 5, 6],
        pairs: vec![(6, 2), (5, 6)],
    };
    let inst =
        copath::Instance::from_json_str(&c.json().to_string(), Path::new("case.json")).unwrap();
    for name in ["astar-mst", "dp", "bnb"] {
        let s = registry()
            .build_strategy(name, &PluginOptions::new())
            .unwrap();
        let r = copath::solve(&inst, s.as_ref(), None, Limits::NONE).unwrap();
        assert_eq!(r.status, Status::Optimal, "{name}");
        assert!(close(r.cost.unwrap(), c.optimum()), "{name}: {r:?}");
        assert_eq!(r.order, Some(vec![5, 6, 2]), "{name}");
    }
}

#[test]
fn ordered_is_a_chain_of_precedence_pairs() {
    // On random instances, `ordered [a, b, c]` and pairs (a, b), (b, c) agree.
    let mut rng = crate::common::Rng::new(77);
    for _ in 0..60 {
        let n = 6 + rng.below(4);
        let edges: Vec<Edge> = (0..3 * n)
            .map(|_| (rng.below(n), rng.below(n), 1.0 + rng.below(9) as f64))
            .collect();
        let (start, dest) = (0, 1);
        let mut seq: Vec<usize> = Vec::new();
        while seq.len() < 3 {
            let u = 2 + rng.below(n - 2);
            if !seq.contains(&u) {
                seq.push(u);
            }
        }
        let c = Case {
            n,
            directed: rng.below(2) == 1,
            edges,
            start,
            dest,
            mandatory: vec![2 + rng.below(n - 2)],
            pairs: vec![(seq[0], seq[1]), (seq[1], seq[2])],
        };
        let mut v = instance_json(c.n, c.directed, &c.edges, start, dest, Some(&c.mandatory));
        v["constraints"]
            .as_array_mut()
            .unwrap()
            .push(serde_json::json!({"type": "ordered", "nodes": seq}));
        let inst = copath::Instance::from_json_str(&v.to_string(), Path::new("o.json")).unwrap();
        let optimum = c.optimum();
        let mut lineup: Vec<(String, Box<dyn SearchStrategy>)> = ["dp", "bnb", "astar-mst"]
            .into_iter()
            .map(|name| {
                let s = registry()
                    .build_strategy(name, &PluginOptions::new())
                    .unwrap();
                (name.to_string(), s)
            })
            .collect();
        for m in milp_variants() {
            lineup.push((milp_label(&m), Box::new(m)));
        }
        for (name, s) in &lineup {
            let r = copath::solve(&inst, s.as_ref(), None, Limits::NONE).unwrap();
            if optimum.is_finite() {
                assert_eq!(r.status, Status::Optimal, "{name}");
                assert!(
                    close(r.cost.unwrap(), optimum),
                    "{name}: {r:?} vs {optimum}"
                );
                let order: Vec<usize> = r.order.unwrap().iter().map(|&x| x as usize).collect();
                let served: Vec<usize> = order.into_iter().filter(|x| seq.contains(x)).collect();
                assert_eq!(served, seq, "{name}");
            } else {
                assert_eq!(r.status, Status::Infeasible, "{name}");
            }
        }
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

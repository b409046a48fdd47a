//! The tree strategies and bounders against each other and against the oracles of
//! `common`: on small random instances `dp`, `bnb` (every lower bound × every bounder)
//! and `astar-mst` agree with a brute force over Floyd–Warshall; every lower bound of
//! `copath_solvers::bounds` ≤ the optimal completion ≤ every bounder's cost; limits never
//! fake a proof; and the published TSPLIB optima through the CLI. With the `highs`
//! feature, `bnc` joins the exact lineup and the limit checks.

use std::ffi::OsString;
use std::time::Duration;

use copath::solvers::bounds::one_tree::OneTreeBuffers;
use copath::solvers::bounds::{OneTree, assignment_bound, pi_bound, pi_bound_directed};
use copath::{Closure, Instance, Limits, NodeId, PluginOptions, SolveReport, Status};
use proptest::collection::vec;
use proptest::prelude::*;

use crate::common::cases::{self, Case, Costs, GraphSpec};
use crate::common::{
    LIMITS, Rng, close, copath, exit, floyd_warshall, node_limit, oracle, registry, tsplib,
};
use crate::tsplib::check_tour;

/// The lower-bound options of `bnb`.
const LOWER_BOUNDS: &[&str] = &["pi", "one-tree", "none"];
/// Every bounder.
const BOUNDERS: &[&str] = &["none", "nearest", "local-search"];

/// Graphs on 1 to 12 nodes (sparse, dense, complete, or forward-only edges), costs
/// from zero (±0) to 10⁶, and a mandatory list of at most 7 distinct nodes (start, dest
/// and repeats may be listed).
fn case() -> impl Strategy<Value = Case> {
    let spec = GraphSpec {
        shapes: true,
        ..GraphSpec::new(1..=12, Costs::Mixed(1e6))
    };
    cases::mandatory(cases::graph(spec), 7, false)
}

/// A case, a random order of its served nodes (terminal indices 1..=k) and random
/// 1-tree multipliers (any λ gives a valid bound), for [`check_bounds`].
fn bounds_case() -> impl Strategy<Value = (Case, Vec<usize>, Vec<f64>)> {
    case().prop_flat_map(|c| {
        let k = c.served().len();
        let order = Just((1..=k).collect::<Vec<_>>()).prop_shuffle();
        let lambda = vec((-1000i32..=1000).prop_map(|x| f64::from(x) / 20.0), k + 2);
        (Just(c), order, lambda)
    })
}

/// The brute-force optimum (∞ when infeasible).
fn brute_force(case: &Case) -> f64 {
    case.optimum().unwrap_or(f64::INFINITY)
}

/// `bnb` with a lower bound, or any other strategy by name.
fn strategy(name: &str, lower_bound: Option<&str>) -> Box<dyn copath::SearchStrategy> {
    let mut options = PluginOptions::new();
    if let Some(lb) = lower_bound {
        options.set("lower-bound", lb);
    }
    registry()
        .build_strategy(name, &options)
        .expect("strategy builds")
}

fn bounder(name: &str) -> Box<dyn copath::UpperBoundProvider> {
    registry()
        .build_bounder(name, &PluginOptions::new())
        .expect("bounder builds")
}

/// Solves `inst` with `strategy` (`bnb` with `lower_bound`) and `bounder`.
fn run(
    inst: &Instance,
    name: &str,
    lower_bound: Option<&str>,
    bounder_name: Option<&str>,
    limits: Limits,
) -> SolveReport {
    let s = strategy(name, lower_bound);
    let b = bounder_name.map(bounder);
    copath::solve(inst, s.as_ref(), b.as_deref(), limits.clone()).unwrap_or_else(|e| {
        panic!("{name} (lower bound {lower_bound:?}, bounder {bounder_name:?}) failed: {e}")
    })
}

/// A human-readable label of one configuration, for failure messages.
fn label(report: &SolveReport, lower_bound: Option<&str>) -> String {
    format!(
        "{} lower-bound={} bounder={}",
        report.strategy,
        lower_bound.unwrap_or("-"),
        report.bounder
    )
}

/// `a ≤ b` up to a relative 1e-9 (∞ ≤ ∞ holds; ∞ ≤ a number does not).
fn at_most(a: f64, b: f64) -> bool {
    a <= b || (a.is_finite() && a - b <= 1e-9 * a.abs().max(b.abs()).max(1.0))
}

/// Checks the solution of a report that has one: a walk of the graph from start to
/// dest costing `cost`, through every mandatory node, with the served nodes as the
/// service order, a subsequence of the walk.
fn check_solution(case: &Case, report: &SolveReport, what: &str) -> Result<f64, TestCaseError> {
    case.check_walk(report)
        .map_err(|e| TestCaseError::fail(format!("{what}: {e}")))
}

/// Checks an unlimited report against the brute-force optimum.
fn check_exact(
    case: &Case,
    report: &SolveReport,
    optimum: f64,
    what: &str,
) -> Result<(), TestCaseError> {
    if optimum.is_infinite() {
        prop_assert_eq!(report.status, Status::Infeasible, "{}", what);
        prop_assert!(
            report.path.is_none() && report.cost.is_none() && report.order.is_none(),
            "{}: an infeasible report has no solution",
            what
        );
        return Ok(());
    }
    prop_assert_eq!(report.status, Status::Optimal, "{}", what);
    let cost = check_solution(case, report, what)?;
    prop_assert!(
        close(cost, optimum),
        "{}: cost {} but the brute force finds {}",
        what,
        cost,
        optimum
    );
    prop_assert_eq!(report.lower_bound, Some(cost), "{}", what);
    prop_assert_eq!(report.gap, Some(0.0), "{}", what);
    prop_assert!(report.stats.stop_reason.is_none(), "{}", what);
    Ok(())
}

/// Checks the bounder's upper bound of a report: absent without a bounder, never below
/// the optimum, and present whenever every leg of the closure is finite.
fn check_upper_bound(
    case: &Case,
    report: &SolveReport,
    bounder: &str,
    optimum: f64,
    what: &str,
) -> Result<(), TestCaseError> {
    match (bounder, report.stats.upper_bound) {
        ("none", ub) => prop_assert_eq!(ub, None, "{}", what),
        (_, Some(ub)) => prop_assert!(
            at_most(optimum, ub),
            "{}: the bounder's cost {} is below the optimum {}",
            what,
            ub,
            optimum
        ),
        // Undirected and feasible: all terminals are connected, so any order is.
        (_, None) => prop_assert!(
            case.directed || optimum.is_infinite(),
            "{}: no upper bound on a connected undirected instance",
            what
        ),
    }
    Ok(())
}

/// Checks a report under limits: `optimal` only with the optimum, `feasible` with
/// lower bound ≤ optimum ≤ cost and the gap of those two, `unknown` without a solution.
fn check_limited(
    case: &Case,
    report: &SolveReport,
    optimum: f64,
    what: &str,
) -> Result<(), TestCaseError> {
    match report.status {
        Status::Optimal | Status::Infeasible => check_exact(case, report, optimum, what)?,
        Status::Feasible => {
            prop_assert!(
                report.stats.stop_reason.is_some(),
                "{}: feasible without a stop",
                what
            );
            let cost = check_solution(case, report, what)?;
            let lb = report
                .lower_bound
                .ok_or_else(|| TestCaseError::fail(format!("{what}: feasible without a bound")))?;
            prop_assert!(
                at_most(lb, optimum) && at_most(optimum, cost),
                "{}: expected lower bound {} <= optimum {} <= cost {}",
                what,
                lb,
                optimum,
                cost
            );
            let gap = report
                .gap
                .ok_or_else(|| TestCaseError::fail(format!("{what}: feasible without a gap")))?;
            let want = if cost == lb { 0.0 } else { (cost - lb) / cost };
            prop_assert!(
                (gap - want).abs() <= 1e-9,
                "{}: gap {} but (cost - lb) / cost = {}",
                what,
                gap,
                want
            );
        }
        Status::Unknown => {
            prop_assert!(
                report.stats.stop_reason.is_some(),
                "{}: unknown without a stop",
                what
            );
            prop_assert!(
                report.path.is_none() && report.order.is_none() && report.cost.is_none(),
                "{}: an unknown report has no solution",
                what
            );
            prop_assert_eq!(report.gap, None, "{}", what);
            if let Some(lb) = report.lower_bound {
                prop_assert!(
                    at_most(lb, optimum),
                    "{}: bound {} > optimum {}",
                    what,
                    lb,
                    optimum
                );
            }
            // A bounder's order is an incumbent: a stopped search still has it.
            prop_assert_eq!(
                report.stats.upper_bound,
                None,
                "{}: unknown although the bounder found an order",
                what
            );
        }
    }
    Ok(())
}

/// Checks every bound function at the root and along `order` (of the terminal indices
/// 1..=k), the 1-tree also warm-started from `lambda`: each is ≤ the
/// brute-force optimal completion, exact at the leaves, and the 1-tree's completion is
/// optimal.
fn check_bounds(case: &Case, order: &[usize], lambda: &[f64]) -> Result<(), TestCaseError> {
    let served = case.served();
    let k = served.len();
    let terminals: Vec<usize> = std::iter::once(case.start)
        .chain(served.iter().copied())
        .chain([case.dest])
        .collect();
    let ids: Vec<NodeId> = terminals.iter().map(|&t| t as NodeId).collect();
    let c = Closure::compute(&case.graph(), &ids);
    let d = floyd_warshall(case.n, case.directed, &case.edges);
    // The closure itself against Floyd–Warshall, since every bound reads it.
    for (i, &a) in terminals.iter().enumerate() {
        for (j, &b) in terminals.iter().enumerate() {
            prop_assert!(
                close(c.cost(i, j), d[a][b]),
                "closure cost {} -> {} is {} but Floyd–Warshall says {}",
                a,
                b,
                c.cost(i, j),
                d[a][b]
            );
        }
    }
    let dest = c.dest_index();
    // Symmetric by Floyd–Warshall: each pair equal both ways (both ∞, or within 1e-9).
    let symmetric = terminals.iter().all(|&a| {
        terminals.iter().all(|&b| {
            let (x, y) = (d[a][b], d[b][a]);
            x == y
                || (x.is_finite() && y.is_finite() && (x - y).abs() <= 1e-9 * x.abs().max(y.abs()))
        })
    });
    if !case.directed {
        prop_assert!(
            symmetric && c.is_symmetric(),
            "an undirected closure is symmetric"
        );
    }
    // What bnb and local search go by, so that they use π and the 1-tree exactly here.
    prop_assert_eq!(c.is_symmetric(), symmetric);
    for depth in 0..=k {
        let v = if depth == 0 { 0 } else { order[depth - 1] };
        let rem = &order[depth..];
        let rem_nodes: Vec<usize> = rem.iter().map(|&r| terminals[r]).collect();
        let exact = oracle::completion(&d, terminals[v], &rem_nodes, case.dest);
        let at = format!("v = {v}, rem = {rem:?}, optimal completion {exact}");
        let mut bounds: Vec<(&str, f64)> = vec![
            ("pi_bound_directed", pi_bound_directed(&c, v, rem)),
            ("assignment_bound", assignment_bound(&c, v, rem)),
        ];
        if symmetric {
            bounds.push(("pi_bound", pi_bound(&c, v, rem)));
            // From zero multipliers at the root; warm-started from arbitrary ones (any
            // λ gives a valid bound) with the early stop at the optimum.
            let mut zero = vec![0.0; c.len()];
            let mut random = lambda.to_vec();
            random.resize(c.len(), 0.0);
            let runs = [
                ("OneTree (root)", &mut zero, f64::INFINITY, true),
                ("OneTree (warm, ub = optimum)", &mut random, exact, false),
            ];
            for (name, lambda, ub, root) in runs {
                let r = OneTree::default().bound(
                    &c,
                    v,
                    rem,
                    lambda,
                    ub,
                    root,
                    false,
                    &mut OneTreeBuffers::default(),
                );
                if let Some(tail) = &r.completion {
                    let mut sorted = tail.clone();
                    sorted.sort_unstable();
                    let mut want = rem.to_vec();
                    want.sort_unstable();
                    prop_assert_eq!(sorted, want, "{}: completion {:?} at {}", name, tail, at);
                    let mut cost = 0.0;
                    let mut prev = terminals[v];
                    for &x in tail.iter().map(|&x| &terminals[x]) {
                        cost += d[prev][x];
                        prev = x;
                    }
                    cost += d[prev][case.dest];
                    prop_assert!(
                        close(cost, exact),
                        "{}: completion {:?} costs {} at {}",
                        name,
                        tail,
                        cost,
                        at
                    );
                    prop_assert!(
                        close(r.bound, exact),
                        "{}: a completion makes the bound {} exact at {}",
                        name,
                        r.bound,
                        at
                    );
                }
                bounds.push((name, r.bound));
            }
        }
        for (name, b) in bounds {
            prop_assert!(!b.is_nan(), "{} is NaN at {}", name, at);
            prop_assert!(
                at_most(b, exact),
                "{} = {} exceeds the optimum at {}",
                name,
                b,
                at
            );
            if rem.is_empty() {
                prop_assert!(
                    close(b, c.cost(v, dest)),
                    "{} = {} at a leaf, where the completion costs {}",
                    name,
                    b,
                    c.cost(v, dest)
                );
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(crate::common::proptest_config(256))]

    /// dp = bnb (every lower bound × every bounder) = astar-mst = brute force.
    #[test]
    fn exact_strategies_match_brute_force(case in case()) {
        let inst = case.instance();
        let optimum = brute_force(&case);
        let dp = run(&inst, "dp", None, None, LIMITS);
        check_exact(&case, &dp, optimum, "dp")?;
        for &lb in LOWER_BOUNDS {
            let mut nearest = None;
            for &b in BOUNDERS {
                let r = run(&inst, "bnb", Some(lb), Some(b), LIMITS);
                let what = label(&r, Some(lb));
                prop_assert_eq!(r.strategy.as_str(), "bnb");
                prop_assert_eq!(r.bounder.as_str(), b);
                check_exact(&case, &r, optimum, &what)?;
                check_upper_bound(&case, &r, b, optimum, &what)?;
                // Local search starts from the nearest-neighbour order and only improves.
                match b {
                    "nearest" => nearest = r.stats.upper_bound,
                    "local-search" => prop_assert!(
                        at_most(
                            r.stats.upper_bound.unwrap_or(f64::INFINITY),
                            nearest.unwrap_or(f64::INFINITY)
                        ),
                        "local search {:?} is worse than nearest {:?}",
                        r.stats.upper_bound,
                        nearest
                    ),
                    _ => {}
                }
            }
        }
        let astar = run(&inst, "astar-mst", None, None, LIMITS);
        prop_assert_eq!(astar.strategy.as_str(), "astar-mst");
        check_exact(&case, &astar, optimum, "astar-mst")?;
        #[cfg(feature = "highs")]
        for b in ["none", "local-search"] {
            let r = run(&inst, "bnc", None, Some(b), LIMITS);
            check_exact(&case, &r, optimum, &format!("bnc bounder={b}"))?;
        }
    }

    /// Every lower bound ≤ the optimal completion, at the root and along random orders.
    #[test]
    fn lower_bounds_never_exceed_the_optimal_completion((case, order, lambda) in bounds_case()) {
        check_bounds(&case, &order, &lambda)?;
    }

    /// Node and time limits: no false proofs, consistent bounds and gaps.
    #[test]
    fn limits_never_fake_a_proof(
        case in case(),
        nodes in 1u64..=50,
        kind in 0..3u8,
    ) {
        let limits = match kind {
            0 => node_limit(nodes),
            1 => Limits { time: Some(Duration::ZERO), nodes: None, cancel: None },
            _ => Limits { time: Some(Duration::ZERO), nodes: Some(nodes), cancel: None },
        };
        let inst = case.instance();
        let optimum = brute_force(&case);
        for &lb in LOWER_BOUNDS {
            for &b in BOUNDERS {
                let r = run(&inst, "bnb", Some(lb), Some(b), limits.clone());
                check_limited(&case, &r, optimum, &format!("{} {limits:?}", label(&r, Some(lb))))?;
            }
        }
        let r = run(&inst, "astar-mst", None, None, limits.clone());
        check_limited(&case, &r, optimum, &format!("astar-mst {limits:?}"))?;
        #[cfg(feature = "highs")]
        for b in ["none", "local-search"] {
            let r = run(&inst, "bnc", None, Some(b), limits.clone());
            check_limited(&case, &r, optimum, &format!("bnc bounder={b} {limits:?}"))?;
        }
    }
}

/// Hand-made cases through the strategy and bound checks.
#[test]
fn fixed_cases() {
    let cases = [
        // Start = dest, nothing else: the empty walk.
        Case {
            n: 1,
            directed: false,
            edges: vec![],
            start: 0,
            dest: 0,
            mandatory: Some(vec![0]),
            ..Case::default()
        },
        // Directed triangle: serving 2 before 1 costs a detour.
        Case {
            n: 3,
            directed: true,
            edges: vec![(0, 1, 1.0), (1, 2, 1.0), (2, 0, 5.0)],
            start: 0,
            dest: 0,
            mandatory: Some(vec![2, 1]),
            ..Case::default()
        },
        // A mandatory node behind a one-way arc: infeasible.
        Case {
            n: 3,
            directed: true,
            edges: vec![(0, 1, 1.0), (2, 0, 1.0)],
            start: 0,
            dest: 1,
            mandatory: Some(vec![2]),
            ..Case::default()
        },
        // Two components: infeasible with a symmetric closure.
        Case {
            n: 5,
            directed: false,
            edges: vec![(0, 1, 1.0), (1, 2, 1.0), (3, 4, 0.0)],
            start: 0,
            dest: 2,
            mandatory: Some(vec![1, 4, 3]),
            ..Case::default()
        },
        // One-way links into and out of a two-way pair: every pair of the closure is
        // equal both ways or finite one way only. Not symmetric: π and the 1-tree are
        // not valid here (π was ∞ at the root, so bnb(pi) "proved" 12 optimal).
        Case {
            n: 4,
            directed: true,
            edges: vec![
                (0, 1, 1.0),
                (0, 2, 2.0),
                (1, 2, 5.0),
                (2, 1, 5.0),
                (1, 3, 1.0),
                (2, 3, 10.0),
            ],
            start: 0,
            dest: 3,
            mandatory: Some(vec![1, 2]),
            ..Case::default()
        },
        // A one-way chain of zero arcs: the 1-tree, read in one direction only, grew
        // without bound (7·10¹²) while the optimum is 0.
        Case {
            n: 5,
            directed: true,
            edges: vec![(3, 4, 0.0), (2, 3, 0.0), (1, 2, 0.0), (0, 1, 0.0)],
            start: 0,
            dest: 4,
            mandatory: Some(vec![3, 1]),
            ..Case::default()
        },
        // Zero-cost cycle, parallel edges, a star where every order but one is dear.
        Case {
            n: 6,
            directed: false,
            edges: vec![
                (0, 1, 0.0),
                (1, 2, 0.0),
                (2, 0, 0.0),
                (2, 3, 7.0),
                (2, 3, 3.0),
                (3, 4, 1.0),
                (4, 5, 2.5),
                (5, 0, 9.0),
            ],
            start: 3,
            dest: 1,
            mandatory: Some(vec![0, 5, 3, 1, 4]),
            ..Case::default()
        },
        // Failures the property tests once found (their former generator's
        // regressions): zero arcs with start and dest among the mandatory nodes, and
        // zero (±0) arcs beside costs from 9 to 10⁶.
        Case {
            n: 5,
            directed: true,
            edges: vec![(0, 3, 0.0), (3, 4, 0.0), (4, 2, 0.0)],
            start: 1,
            dest: 2,
            mandatory: Some(vec![3, 2, 0, 4, 1, 4]),
            ..Case::default()
        },
        Case {
            n: 10,
            directed: true,
            edges: vec![
                (2, 4, 0.0),
                (0, 2, 0.0),
                (4, 5, -0.0),
                (5, 6, 0.0),
                (2, 4, 15.0),
                (4, 6, 93.98428064298561),
                (0, 3, 9.0),
                (5, 8, -0.0),
                (0, 9, 9.0),
                (6, 7, 8.0),
                (0, 4, 5.0),
                (4, 9, 0.0),
                (4, 8, 0.0),
                (7, 9, 93980.4028489775),
                (2, 8, 0.0),
                (4, 7, 45.40253870543916),
                (7, 9, 43.608745941384825),
                (3, 9, 55.925261837152725),
                (0, 2, 556088.6076513432),
                (0, 6, 0.0),
                (1, 4, 0.0),
                (1, 8, 36.49867094557065),
                (8, 9, 930894.407820982),
            ],
            start: 0,
            dest: 9,
            mandatory: Some(vec![9, 4, 6, 7]),
            ..Case::default()
        },
    ];
    for case in &cases {
        let inst = case.instance();
        let optimum = brute_force(case);
        let fail = |e: TestCaseError| panic!("{case:?}: {e}");
        check_exact(case, &run(&inst, "dp", None, None, LIMITS), optimum, "dp")
            .unwrap_or_else(fail);
        for &lb in LOWER_BOUNDS {
            for &b in BOUNDERS {
                let r = run(&inst, "bnb", Some(lb), Some(b), LIMITS);
                check_exact(case, &r, optimum, &label(&r, Some(lb))).unwrap_or_else(fail);
            }
        }
        let r = run(&inst, "astar-mst", None, None, LIMITS);
        check_exact(case, &r, optimum, "astar-mst").unwrap_or_else(fail);
        for nodes in [1, 2, 10] {
            let limits = node_limit(nodes);
            for &lb in LOWER_BOUNDS {
                for &b in BOUNDERS {
                    let r = run(&inst, "bnb", Some(lb), Some(b), limits.clone());
                    check_limited(case, &r, optimum, &label(&r, Some(lb))).unwrap_or_else(fail);
                }
            }
        }
        let k = case.served().len();
        let order: Vec<usize> = (1..=k).rev().collect();
        let lambda: Vec<f64> = (0..k + 2).map(|i| [-12.5, 0.0, 30.0][i % 3]).collect();
        check_bounds(case, &order, &lambda).unwrap_or_else(fail);
    }
}

/// A complete directed graph on 16 nodes with random costs 1..=100, start = dest = 0
/// and 12 mandatory nodes: the bounds of an asymmetric closure are weak enough that no
/// lower bound finishes the search within one limit-check interval.
fn nontrivial_case(seed: u64) -> Case {
    let mut rng = Rng::new(seed);
    let n = 16;
    let mut edges = Vec::new();
    for i in 0..n {
        for j in 0..n {
            if i != j {
                edges.push((i, j, (1 + rng.below(100)) as f64));
            }
        }
    }
    Case {
        n,
        directed: true,
        edges,
        start: 0,
        dest: 0,
        mandatory: Some((1..=12).collect()),
        ..Case::default()
    }
}

#[test]
fn a_node_limit_keeps_the_bounders_incumbent() {
    // Seed 5: bnb(pi) takes ~28 000 nodes, bnb(one-tree) ~3 000 (checked below).
    let case = nontrivial_case(5);
    let inst = case.instance();
    // The optimum by `dp` (12 mandatory nodes are many for the brute force);
    // `exact_strategies_match_brute_force` cross-checks dp on smaller instances.
    let full = run(&inst, "dp", None, None, LIMITS);
    assert_eq!(full.status, Status::Optimal);
    let optimum = full.cost.unwrap();
    let limits = node_limit(1);
    for &lb in LOWER_BOUNDS {
        if lb != "none" {
            // Without a bound the unlimited search takes seconds; it cannot be short.
            let unlimited = run(&inst, "bnb", Some(lb), Some("local-search"), LIMITS);
            assert!(close(unlimited.cost.unwrap(), optimum), "{unlimited:?}");
            assert!(
                unlimited.stats.nodes > 100,
                "the instance must be non-trivial for bnb({lb}): {unlimited:?}"
            );
        }
        let r = run(&inst, "bnb", Some(lb), Some("local-search"), limits.clone());
        assert_eq!(
            r.status,
            Status::Feasible,
            "bnb({lb}) with node limit 1: {r:?}"
        );
        assert!(
            r.stats
                .upper_bound
                .is_some_and(|ub| at_most(r.cost.unwrap(), ub)),
            "{r:?}"
        );
        check_limited(&case, &r, optimum, &label(&r, Some(lb))).unwrap_or_else(|e| panic!("{e}"));
    }
}

// ---- The CLI on TSPLIB -----------------------------------------------------------------

/// (file stem, dimension, optimal tour length) — data/tsplib/OPTIMA.tsv.
const BNB_TOURS: &[(&str, usize, f64)] = &[
    ("burma14", 14, 3323.0),
    ("ulysses16", 16, 6859.0),
    ("gr17", 17, 2085.0),
    ("gr21", 21, 2707.0),
    ("ulysses22", 22, 7013.0),
    ("gr24", 24, 1272.0),
    ("fri26", 26, 937.0),
    ("bayg29", 29, 1610.0),
    ("bays29", 29, 2020.0),
];

/// Runs `copath solve ARGS FILES…` on the TSPLIB tours and checks one optimal line each.
fn solve_tours(args: &[&str], tours: &[(&str, usize, f64)], strategy: &str, bounder: &str) {
    let mut argv: Vec<OsString> = vec!["solve".into()];
    argv.extend(args.iter().map(OsString::from));
    argv.extend(
        tours
            .iter()
            .map(|&(name, _, _)| tsplib(name).into_os_string()),
    );
    let run = copath(&argv);
    run.assert_code(exit::SOLVED).assert_no_panic();
    let reports = run.json_lines();
    assert_eq!(reports.len(), tours.len(), "one line per tour: {run:#?}");
    for (report, &(name, n, optimum)) in reports.iter().zip(tours) {
        assert_eq!(report["strategy"], strategy, "{name}: {report}");
        assert_eq!(report["bounder"], bounder, "{name}: {report}");
        check_tour(report, name, n, optimum);
        if let Some(ub) = report["stats"]["upper_bound"].as_f64() {
            assert!(
                ub >= optimum,
                "{name}: the bounder's {ub} beats the optimum: {report}"
            );
        }
    }
}

#[test]
fn bnb_with_local_search_proves_tsplib_optima() {
    solve_tours(
        &["--strategy", "bnb", "--bounder", "local-search"],
        BNB_TOURS,
        "bnb",
        "local-search",
    );
}

#[test]
fn astar_mst_proves_small_tsplib_optima() {
    solve_tours(
        &["--strategy", "astar-mst"],
        &BNB_TOURS[..2],
        "astar-mst",
        "none",
    );
}

#[test]
fn bnb_pi_proves_burma14() {
    solve_tours(
        &[
            "--strategy",
            "bnb",
            "--bounder",
            "local-search",
            "--option",
            "lower-bound=pi",
        ],
        &BNB_TOURS[..1],
        "bnb",
        "local-search",
    );
}

/// The slowest test of the suite (π is weak on closed tours: ~3·10⁷ tree nodes).
#[test]
fn bnb_pi_proves_ulysses16() {
    solve_tours(
        &[
            "--strategy",
            "bnb",
            "--bounder",
            "local-search",
            "--option",
            "lower-bound=pi",
        ],
        &BNB_TOURS[1..2],
        "bnb",
        "local-search",
    );
}

/// Runs `copath solve ARGS gr24.tsp`, checks the report under limits against the
/// optimum 1272 and returns it.
fn solve_gr24_limited(args: &[&str], code: i32) -> serde_json::Value {
    let optimum = 1272.0;
    let mut argv: Vec<OsString> = vec!["solve".into()];
    argv.extend(args.iter().map(OsString::from));
    argv.push(tsplib("gr24").into_os_string());
    let run = copath(&argv);
    run.assert_code(code).assert_no_panic();
    let r = run.report();
    match r["status"].as_str() {
        Some("optimal") => assert_eq!(r["cost"].as_f64(), Some(optimum), "{args:?}: {r}"),
        Some("feasible") => {
            let (cost, lb, gap) = (
                r["cost"].as_f64().unwrap(),
                r["lower_bound"].as_f64().unwrap(),
                r["gap"].as_f64().unwrap(),
            );
            assert!(lb <= optimum && optimum <= cost, "{args:?}: {r}");
            assert!((gap - (cost - lb) / cost).abs() <= 1e-9, "{args:?}: {r}");
            assert!(!r["path"].is_null(), "{args:?}: {r}");
            assert!(r["stats"]["stop_reason"].is_string(), "{args:?}: {r}");
        }
        Some("unknown") => {
            for field in ["cost", "gap", "order", "path"] {
                assert!(r[field].is_null(), "{args:?}: {field} must be null: {r}");
            }
            if let Some(lb) = r["lower_bound"].as_f64() {
                assert!(lb <= optimum, "{args:?}: {r}");
            }
            assert!(r["stats"]["stop_reason"].is_string(), "{args:?}: {r}");
        }
        _ => panic!("{args:?}: unexpected status: {r}"),
    }
    r
}

/// `--node-limit` and `--time-limit 0` through the CLI on gr24: bnb keeps the bounder's
/// tour as `feasible` (exit 0) where the proof needs many nodes (π), and is consistent
/// whatever its bound; astar-mst without an incumbent is `unknown` (exit 5).
#[test]
fn cli_limits_report_feasible_or_unknown() {
    for limit in [["--node-limit", "1"], ["--time-limit", "0"]] {
        let bnb = ["--strategy", "bnb", "--bounder", "local-search"];
        let pi: Vec<&str> = bnb
            .iter()
            .chain(&["--lower-bound", "pi"])
            .chain(&limit)
            .copied()
            .collect();
        let r = solve_gr24_limited(&pi, exit::SOLVED);
        assert_eq!(r["status"], "feasible", "{pi:?}: {r}");
        // With the default bound (one-tree) the root may already close the gap.
        let one_tree: Vec<&str> = bnb.iter().chain(&limit).copied().collect();
        solve_gr24_limited(&one_tree, exit::SOLVED);
        let astar: Vec<&str> = ["--strategy", "astar-mst"]
            .iter()
            .chain(&limit)
            .copied()
            .collect();
        let r = solve_gr24_limited(&astar, exit::UNKNOWN);
        assert_eq!(r["status"], "unknown", "{astar:?}: {r}");
    }
}

/// A token cancelled from another thread stops a search that would run for hours: it
/// answers at once with its best solution (checked against the case) and the stop
/// reason `cancelled`, never a claimed optimum.
#[test]
fn a_cancelled_search_stops_with_its_best_answer() {
    use proptest::strategy::ValueTree as _;
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let case = cases::complete_euclidean(40..=40)
        .new_tree(&mut runner)
        .expect("a case")
        .current();
    let inst = case.instance();
    for (name, lower_bound) in [("bnb", Some("none")), ("astar-mst", None)] {
        let cancel = copath::Cancel::new();
        let limits = LIMITS.with_cancel(cancel.clone());
        let r = std::thread::scope(|s| {
            s.spawn(|| {
                std::thread::sleep(Duration::from_millis(200));
                cancel.cancel();
            });
            run(&inst, name, lower_bound, None, limits)
        });
        assert_eq!(
            r.stats.stop_reason,
            Some(copath::StopReason::Cancelled),
            "{name}: {r:?}"
        );
        assert_ne!(r.status, Status::Optimal, "{name}");
        if r.cost.is_some() {
            case.check_walk(&r)
                .unwrap_or_else(|e| panic!("{name}: {e}"));
        }
    }
}

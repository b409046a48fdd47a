//! The tree strategies and bounders against each other and against the oracles of
//! `common`: on small random instances `dp`, `bnb` (every lower bound × every bounder)
//! and `astar-mst` agree with a brute force over Floyd–Warshall; every lower bound of
//! `copath_solvers::bounds` ≤ the optimal completion ≤ every bounder's cost; limits never
//! fake a proof; and the published TSPLIB optima through the CLI. With the `highs`
//! feature, `bnc` joins the exact lineup and the limit checks.

use std::ffi::OsString;
use std::sync::Arc;
use std::time::Duration;

use copath::solvers::bounds::one_tree::OneTreeBuffers;
use copath::solvers::bounds::{OneTree, assignment_bound, pi_bound, pi_bound_directed};
use copath::{
    Closure, Graph, GraphBuilder, Instance, Limits, NodeId, PluginOptions, SolveReport, Status,
};
use proptest::collection::vec;
use proptest::prelude::*;
use proptest::sample::{Index, subsequence};

use crate::common::{
    Rng, best_completion, close, copath, exit, floyd_warshall, registry, tsplib, walk_cost,
};
use crate::tsplib::check_tour;

/// The lower-bound options of `bnb`.
const LOWER_BOUNDS: &[&str] = &["pi", "one-tree", "none"];
/// Every bounder.
const BOUNDERS: &[&str] = &["none", "nearest", "local-search"];

/// A random instance: graph, endpoints and a mandatory list (start, dest and duplicates
/// may be listed; at most 7 distinct nodes are served).
#[derive(Debug, Clone)]
struct Case {
    n: usize,
    directed: bool,
    edges: Vec<(usize, usize, f64)>,
    start: usize,
    dest: usize,
    mandatory: Vec<usize>,
}

fn cost() -> impl Strategy<Value = f64> {
    prop_oneof![
        2 => Just(0.0),
        1 => Just(-0.0),
        6 => (0u32..=20).prop_map(f64::from),
        1 => (0u32..=1000).prop_map(|x| f64::from(x) * 0.25),
        2 => 0.0f64..100.0,
        1 => 0.0f64..1e6,
    ]
}

/// Random edges on `n` nodes: sparse, dense, every ordered pair (so that directed
/// instances with many mandatory nodes are often feasible), or only from lower to
/// higher ids (a DAG when directed: reachability one way only).
fn edges(n: usize) -> impl Strategy<Value = (Vec<(usize, usize, f64)>, bool)> {
    let pairs: Vec<(usize, usize)> = (0..n)
        .flat_map(|u| (0..n).filter(move |&v| v != u).map(move |v| (u, v)))
        .collect();
    let complete = vec(cost(), pairs.len()).prop_map(move |costs| {
        let edges = pairs
            .iter()
            .zip(costs)
            .map(|(&(u, v), c)| (u, v, c))
            .collect();
        (edges, false)
    });
    let forward = vec((0..n, 0..n, cost()), 0..=2 * n * n).prop_map(|e| {
        let edges = e
            .into_iter()
            .filter(|&(u, v, _)| u != v)
            .map(|(u, v, c)| (u.min(v), u.max(v), c));
        (edges.collect(), true)
    });
    prop_oneof![
        3 => vec((0..n, 0..n, cost()), 0..=n * n / 2 + 2 * n).prop_map(|e| (e, false)),
        2 => vec((0..n, 0..n, cost()), n * n / 2..=2 * n * n).prop_map(|e| (e, false)),
        2 => complete,
        2 => forward,
    ]
}

fn case() -> impl Strategy<Value = Case> {
    let size = prop_oneof![1 => 1usize..=4, 6 => 5usize..=12];
    (size, any::<bool>())
        .prop_flat_map(|(n, directed)| {
            let most = n.min(7);
            (
                Just(n),
                Just(directed),
                edges(n),
                0..n,
                0..n,
                prop_oneof![1 => Just(true), 3 => Just(false)],
                // Distinct served nodes, mostly many, shuffled; then a few repeats of
                // them or of start and dest.
                prop_oneof![1 => 0..=most.min(4), 3 => most.min(5)..=most].prop_flat_map(
                    move |k| subsequence((0..n).collect::<Vec<_>>(), k).prop_shuffle(),
                ),
                vec(any::<Index>(), 0..=2),
            )
        })
        .prop_map(
            |(n, directed, (edges, forward), start, dest, same, mut mandatory, extra)| {
                // On forward-only edges, a path from the first node to the last can be
                // feasible.
                let (start, dest) = if forward { (0, n - 1) } else { (start, dest) };
                let dest = if same && !forward { start } else { dest };
                let pool: Vec<usize> = mandatory.iter().copied().chain([start, dest]).collect();
                mandatory.extend(extra.iter().map(|i| pool[i.index(pool.len())]));
                Case {
                    n,
                    directed,
                    edges,
                    start,
                    dest,
                    mandatory,
                }
            },
        )
}

impl Case {
    fn graph(&self) -> Graph {
        let mut b = GraphBuilder::new(self.n, self.directed);
        for &(u, v, c) in &self.edges {
            b.add_edge(u, v, c).expect("generated edges are valid");
        }
        b.build()
    }

    fn instance(&self) -> Instance {
        let constraint = registry()
            .build_constraint(&serde_json::json!({"type": "mandatory", "nodes": self.mandatory}))
            .expect("mandatory builds");
        Instance::new(
            "strategies",
            Arc::new(self.graph()),
            self.start as u64,
            self.dest as u64,
            vec![constraint],
        )
        .expect("generated instances are valid")
    }

    /// The distinct mandatory nodes that are neither start nor dest, in listed order
    /// (the closure's terminals 1..=k).
    fn served(&self) -> Vec<usize> {
        let mut out: Vec<usize> = Vec::new();
        for &m in &self.mandatory {
            if m != self.start && m != self.dest && !out.contains(&m) {
                out.push(m);
            }
        }
        out
    }

    /// The optimum by brute force over Floyd–Warshall (∞ when infeasible).
    fn brute_force(&self) -> f64 {
        let d = floyd_warshall(self.n, self.directed, &self.edges);
        best_completion(&d, self.start, &self.served(), self.dest)
    }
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
    copath::solve(inst, s.as_ref(), b.as_deref(), limits).unwrap_or_else(|e| {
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
    let cost = report.cost.expect("a report with a solution has a cost");
    let path: Vec<usize> = report
        .path
        .as_ref()
        .expect("a report with a solution has a path")
        .iter()
        .map(|&v| v as usize)
        .collect();
    prop_assert_eq!(
        path.first().copied(),
        Some(case.start),
        "{}: path {:?}",
        what,
        path
    );
    prop_assert_eq!(
        path.last().copied(),
        Some(case.dest),
        "{}: path {:?}",
        what,
        path
    );
    let walked = walk_cost(case.directed, &case.edges, &path)
        .map_err(|e| TestCaseError::fail(format!("{what}: {e} on {path:?}")))?;
    prop_assert!(
        close(walked, cost),
        "{}: the path costs {} but the report says {}",
        what,
        walked,
        cost
    );
    for &m in &case.mandatory {
        prop_assert!(
            path.contains(&m),
            "{}: mandatory {} is not on {:?}",
            what,
            m,
            path
        );
    }
    let order: Vec<usize> = report
        .order
        .as_ref()
        .expect("a report with a solution has an order")
        .iter()
        .map(|&v| v as usize)
        .collect();
    let mut sorted = order.clone();
    sorted.sort_unstable();
    let mut want = case.served();
    want.sort_unstable();
    prop_assert_eq!(sorted, want, "{}: order {:?}", what, order);
    let mut rest = path.iter();
    for m in &order {
        prop_assert!(
            rest.any(|v| v == m),
            "{}: order {:?} is not a subsequence of {:?}",
            what,
            order,
            path
        );
    }
    Ok(cost)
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

/// A random permutation of `1..=k` from `seed` (Fisher–Yates on `common::Rng`).
fn permutation(k: usize, seed: u64) -> Vec<usize> {
    let mut rng = Rng::new(seed);
    let mut p: Vec<usize> = (1..=k).collect();
    for i in (1..k).rev() {
        p.swap(i, rng.below(i + 1));
    }
    p
}

/// Checks every bound function at the root and along one random order: each is ≤ the
/// brute-force optimal completion, exact at the leaves, and the 1-tree's completion is
/// optimal.
fn check_bounds(case: &Case, seed: u64) -> Result<(), TestCaseError> {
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
    let order = permutation(k, seed);
    let mut rng = Rng::new(seed ^ 0x5eed);
    for depth in 0..=k {
        let v = if depth == 0 { 0 } else { order[depth - 1] };
        let rem = &order[depth..];
        let rem_nodes: Vec<usize> = rem.iter().map(|&r| terminals[r]).collect();
        let exact = best_completion(&d, terminals[v], &rem_nodes, case.dest);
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
            let mut random: Vec<f64> = (0..c.len())
                .map(|_| rng.below(2001) as f64 / 20.0 - 50.0)
                .collect();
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
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    /// dp = bnb (every lower bound × every bounder) = astar-mst = brute force.
    #[test]
    fn exact_strategies_match_brute_force(case in case()) {
        let inst = case.instance();
        let optimum = case.brute_force();
        let dp = run(&inst, "dp", None, None, Limits::NONE);
        check_exact(&case, &dp, optimum, "dp")?;
        for &lb in LOWER_BOUNDS {
            let mut nearest = None;
            for &b in BOUNDERS {
                let r = run(&inst, "bnb", Some(lb), Some(b), Limits::NONE);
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
        let astar = run(&inst, "astar-mst", None, None, Limits::NONE);
        prop_assert_eq!(astar.strategy.as_str(), "astar-mst");
        check_exact(&case, &astar, optimum, "astar-mst")?;
        #[cfg(feature = "highs")]
        for b in ["none", "local-search"] {
            let r = run(&inst, "bnc", None, Some(b), Limits::NONE);
            check_exact(&case, &r, optimum, &format!("bnc bounder={b}"))?;
        }
    }

    /// Every lower bound ≤ the optimal completion, at the root and along random orders.
    #[test]
    fn lower_bounds_never_exceed_the_optimal_completion(case in case(), seed in any::<u64>()) {
        check_bounds(&case, seed)?;
    }

    /// Node and time limits: no false proofs, consistent bounds and gaps.
    #[test]
    fn limits_never_fake_a_proof(
        case in case(),
        nodes in 1u64..=50,
        kind in 0..3u8,
    ) {
        let limits = match kind {
            0 => Limits { time: None, nodes: Some(nodes) },
            1 => Limits { time: Some(Duration::ZERO), nodes: None },
            _ => Limits { time: Some(Duration::ZERO), nodes: Some(nodes) },
        };
        let inst = case.instance();
        let optimum = case.brute_force();
        for &lb in LOWER_BOUNDS {
            for &b in BOUNDERS {
                let r = run(&inst, "bnb", Some(lb), Some(b), limits);
                check_limited(&case, &r, optimum, &format!("{} {limits:?}", label(&r, Some(lb))))?;
            }
        }
        let r = run(&inst, "astar-mst", None, None, limits);
        check_limited(&case, &r, optimum, &format!("astar-mst {limits:?}"))?;
        #[cfg(feature = "highs")]
        for b in ["none", "local-search"] {
            let r = run(&inst, "bnc", None, Some(b), limits);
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
            mandatory: vec![0],
        },
        // Directed triangle: serving 2 before 1 costs a detour.
        Case {
            n: 3,
            directed: true,
            edges: vec![(0, 1, 1.0), (1, 2, 1.0), (2, 0, 5.0)],
            start: 0,
            dest: 0,
            mandatory: vec![2, 1],
        },
        // A mandatory node behind a one-way arc: infeasible.
        Case {
            n: 3,
            directed: true,
            edges: vec![(0, 1, 1.0), (2, 0, 1.0)],
            start: 0,
            dest: 1,
            mandatory: vec![2],
        },
        // Two components: infeasible with a symmetric closure.
        Case {
            n: 5,
            directed: false,
            edges: vec![(0, 1, 1.0), (1, 2, 1.0), (3, 4, 0.0)],
            start: 0,
            dest: 2,
            mandatory: vec![1, 4, 3],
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
            mandatory: vec![1, 2],
        },
        // A one-way chain of zero arcs: the 1-tree, read in one direction only, grew
        // without bound (7·10¹²) while the optimum is 0.
        Case {
            n: 5,
            directed: true,
            edges: vec![(3, 4, 0.0), (2, 3, 0.0), (1, 2, 0.0), (0, 1, 0.0)],
            start: 0,
            dest: 4,
            mandatory: vec![3, 1],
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
            mandatory: vec![0, 5, 3, 1, 4],
        },
    ];
    for case in &cases {
        let inst = case.instance();
        let optimum = case.brute_force();
        let fail = |e: TestCaseError| panic!("{case:?}: {e}");
        check_exact(
            case,
            &run(&inst, "dp", None, None, Limits::NONE),
            optimum,
            "dp",
        )
        .unwrap_or_else(fail);
        for &lb in LOWER_BOUNDS {
            for &b in BOUNDERS {
                let r = run(&inst, "bnb", Some(lb), Some(b), Limits::NONE);
                check_exact(case, &r, optimum, &label(&r, Some(lb))).unwrap_or_else(fail);
            }
        }
        let r = run(&inst, "astar-mst", None, None, Limits::NONE);
        check_exact(case, &r, optimum, "astar-mst").unwrap_or_else(fail);
        for nodes in [1, 2, 10] {
            let limits = Limits {
                time: None,
                nodes: Some(nodes),
            };
            for &lb in LOWER_BOUNDS {
                for &b in BOUNDERS {
                    let r = run(&inst, "bnb", Some(lb), Some(b), limits);
                    check_limited(case, &r, optimum, &label(&r, Some(lb))).unwrap_or_else(fail);
                }
            }
        }
        check_bounds(case, 7).unwrap_or_else(fail);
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
        mandatory: (1..=12).collect(),
    }
}

#[test]
fn a_node_limit_keeps_the_bounders_incumbent() {
    // Seed 5: bnb(pi) takes ~28 000 nodes, bnb(one-tree) ~3 000 (checked below).
    let case = nontrivial_case(5);
    let inst = case.instance();
    // The optimum by `dp` (12 mandatory nodes are many for the brute force);
    // `exact_strategies_match_brute_force` cross-checks dp on smaller instances.
    let full = run(&inst, "dp", None, None, Limits::NONE);
    assert_eq!(full.status, Status::Optimal);
    let optimum = full.cost.unwrap();
    let limits = Limits {
        time: None,
        nodes: Some(1),
    };
    for &lb in LOWER_BOUNDS {
        if lb != "none" {
            // Without a bound the unlimited search takes seconds; it cannot be short.
            let unlimited = run(&inst, "bnb", Some(lb), Some("local-search"), Limits::NONE);
            assert!(close(unlimited.cost.unwrap(), optimum), "{unlimited:?}");
            assert!(
                unlimited.stats.nodes > 100,
                "the instance must be non-trivial for bnb({lb}): {unlimited:?}"
            );
        }
        let r = run(&inst, "bnb", Some(lb), Some("local-search"), limits);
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

//! Property tests of `dp` through the library API on small random instances, against
//! a brute force over every order of the mandatory nodes on an all-pairs
//! shortest-path matrix computed here (Floyd–Warshall), not by the framework.

use std::sync::Arc;

use copath::{GraphBuilder, Instance, Limits, PluginOptions, SolveReport, Status};
use proptest::collection::vec;
use proptest::prelude::*;

use crate::common::{close, floyd_warshall, registry, walk_cost};

/// A random instance: graph, endpoints and a mandatory list (duplicates allowed,
/// start and dest may be members).
#[derive(Debug, Clone)]
struct Case {
    n: usize,
    directed: bool,
    edges: Vec<(usize, usize, f64)>,
    start: usize,
    dest: usize,
    mandatory: Vec<usize>,
    /// Whether the instance has a `mandatory` constraint at all (else a plain
    /// shortest path).
    constrained: bool,
}

fn cost() -> impl Strategy<Value = f64> {
    prop_oneof![
        2 => Just(0.0),
        1 => Just(-0.0),
        5 => (0u32..=20).prop_map(f64::from),
        1 => (0u32..=1000).prop_map(|x| f64::from(x) * 0.25),
        3 => 0.0f64..100.0,
        1 => 0.0f64..1e6,
    ]
}

fn case() -> impl Strategy<Value = Case> {
    // Mostly larger graphs, so that many cases have several distinct mandatory nodes;
    // edge counts from empty to dense, so that both outcomes are common.
    let size = prop_oneof![1 => 1usize..=4, 5 => 5usize..=12];
    (size, any::<bool>())
        .prop_flat_map(|(n, directed)| {
            (
                Just(n),
                Just(directed),
                vec((0..n, 0..n, cost()), 0..=n * n / 2 + 2 * n),
                0..n,
                0..n,
                prop_oneof![1 => Just(true), 3 => Just(false)],
                // At most 9 entries: the brute force stays at <= 9! orders.
                prop_oneof![1 => vec(0..n, 0..=2), 4 => vec(0..n, 3..=9)],
                prop_oneof![1 => Just(false), 9 => Just(true)],
            )
        })
        .prop_map(
            |(n, directed, edges, start, dest, same, mandatory, constrained)| Case {
                n,
                directed,
                edges,
                start,
                dest: if same { start } else { dest },
                mandatory,
                constrained,
            },
        )
}

impl Case {
    fn instance(&self) -> Instance {
        let mut b = GraphBuilder::new(self.n, self.directed);
        for &(u, v, c) in &self.edges {
            b.add_edge(u, v, c).expect("generated edges are valid");
        }
        let constraints = if self.constrained {
            vec![
                registry()
                    .build_constraint(
                        &serde_json::json!({"type": "mandatory", "nodes": self.mandatory}),
                    )
                    .expect("mandatory builds"),
            ]
        } else {
            Vec::new()
        };
        Instance::new(
            "prop",
            Arc::new(b.build()),
            self.start as u64,
            self.dest as u64,
            constraints,
        )
        .expect("generated instances are valid")
    }

    /// The distinct mandatory nodes that are neither start nor dest.
    fn served(&self) -> Vec<usize> {
        let mut out: Vec<usize> = Vec::new();
        if self.constrained {
            for &m in &self.mandatory {
                if m != self.start && m != self.dest && !out.contains(&m) {
                    out.push(m);
                }
            }
        }
        out
    }

    /// The optimum over every order of the served nodes (∞ when none is finite).
    fn brute_force(&self) -> f64 {
        let d = floyd_warshall(self.n, self.directed, &self.edges);
        let m = self.served();
        let mut best = f64::INFINITY;
        let mut used = vec![false; m.len()];
        permute(&d, &m, self.dest, self.start, 0.0, 0, &mut used, &mut best);
        best
    }
}

/// Enumerates every order of `m` (no pruning), extending a walk that is at `at` with
/// cost `acc` after `depth` services.
#[allow(clippy::too_many_arguments)]
fn permute(
    d: &[Vec<f64>],
    m: &[usize],
    dest: usize,
    at: usize,
    acc: f64,
    depth: usize,
    used: &mut [bool],
    best: &mut f64,
) {
    if depth == m.len() {
        let total = acc + d[at][dest];
        if total < *best {
            *best = total;
        }
        return;
    }
    for i in 0..m.len() {
        if !used[i] {
            used[i] = true;
            permute(d, m, dest, m[i], acc + d[at][m[i]], depth + 1, used, best);
            used[i] = false;
        }
    }
}

fn solve_with(strategy: &str, inst: &Instance) -> SolveReport {
    let s = registry()
        .build_strategy(strategy, &PluginOptions::new())
        .expect("strategy builds");
    copath::solve(inst, s.as_ref(), None, Limits::NONE)
        .unwrap_or_else(|e| panic!("{strategy} failed: {e}"))
}

/// Checks a report of `case` against the brute-force optimum.
fn check(case: &Case, report: &SolveReport, optimum: f64) -> Result<(), TestCaseError> {
    let served = case.served();
    if optimum.is_infinite() {
        prop_assert_eq!(report.status, Status::Infeasible);
        prop_assert!(report.path.is_none() && report.cost.is_none() && report.order.is_none());
        return Ok(());
    }
    prop_assert_eq!(report.status, Status::Optimal);
    let cost = report.cost.expect("an optimal report has a cost");
    prop_assert!(
        close(cost, optimum),
        "cost {} but the brute force finds {}",
        cost,
        optimum
    );
    prop_assert_eq!(report.lower_bound, Some(cost));
    prop_assert_eq!(report.gap, Some(0.0));

    let path: Vec<usize> = report
        .path
        .as_ref()
        .expect("an optimal report has a path")
        .iter()
        .map(|&v| v as usize)
        .collect();
    prop_assert_eq!(path.first().copied(), Some(case.start), "path {:?}", path);
    prop_assert_eq!(path.last().copied(), Some(case.dest), "path {:?}", path);
    let walked = walk_cost(case.directed, &case.edges, &path).map_err(TestCaseError::fail)?;
    prop_assert!(
        close(walked, cost),
        "the path costs {} but the report says {}",
        walked,
        cost
    );
    for &m in &case.mandatory {
        if case.constrained {
            prop_assert!(
                path.contains(&m),
                "mandatory node {} is not on {:?}",
                m,
                path
            );
        }
    }
    // The service order is the served nodes, each once, as a subsequence of the path.
    let order: Vec<usize> = report
        .order
        .as_ref()
        .expect("an optimal report has an order")
        .iter()
        .map(|&v| v as usize)
        .collect();
    let mut sorted = order.clone();
    sorted.sort_unstable();
    let mut want = served.clone();
    want.sort_unstable();
    prop_assert_eq!(sorted, want, "order {:?}", order);
    let mut rest = path.iter();
    for m in &order {
        prop_assert!(
            rest.any(|v| v == m),
            "order {:?} is not a subsequence of {:?}",
            order,
            path
        );
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    #[test]
    fn dp_matches_brute_force(case in case()) {
        let inst = case.instance();
        let optimum = case.brute_force();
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
            mandatory: vec![0, 0],
            constrained: true,
        },
        // Mandatory node behind a one-way arc: infeasible.
        Case {
            n: 3,
            directed: true,
            edges: vec![(0, 1, 1.0), (2, 0, 1.0)],
            start: 0,
            dest: 1,
            mandatory: vec![2],
            constrained: true,
        },
        // Directed triangle: serving 2 before 1 costs a detour.
        Case {
            n: 3,
            directed: true,
            edges: vec![(0, 1, 1.0), (1, 2, 1.0), (2, 0, 5.0)],
            start: 0,
            dest: 0,
            mandatory: vec![2, 1, 2],
            constrained: true,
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
            mandatory: vec![0, 3, 1],
            constrained: true,
        },
        // Disconnected start and dest.
        Case {
            n: 2,
            directed: false,
            edges: vec![],
            start: 0,
            dest: 1,
            mandatory: vec![],
            constrained: false,
        },
    ];
    for case in &cases {
        let optimum = case.brute_force();
        let report = solve_with("dp", &case.instance());
        check(case, &report, optimum).unwrap_or_else(|e| panic!("{case:?}: {e}"));
    }
}

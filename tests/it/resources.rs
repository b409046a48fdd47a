//! Resource constraints (`time-windows`, `capacity`): every strategy that honours
//! resources against the brute-force oracle on random instances with |M| ≤ 8, alone
//! and mixed with precedence, forbidden nodes and a budget (infeasible cases included);
//! every answer re-checked on the test's own graph; strategies that cannot honour a
//! resource refuse it; bad inputs are input errors naming the field.

use std::path::Path;

use copath::{Error, Instance, Limits, PluginOptions, SolveReport, Status};
use proptest::prelude::*;
use serde_json::{Value, json};

use crate::common::oracle::{self, Load, Rules, Window};
use crate::common::{
    close, copath, exit, floyd_warshall, graph_json, registry, tempdir, write_json,
};

type Edge = (usize, usize, f64);

/// A random instance: a graph, endpoints, M, and the rules on it.
#[derive(Debug, Clone)]
struct Case {
    n: usize,
    directed: bool,
    edges: Vec<Edge>,
    start: usize,
    dest: usize,
    mandatory: Vec<usize>,
    forbidden: Vec<usize>,
    rules: Rules,
}

prop_compose! {
    fn edges(n: usize)(list in prop::collection::vec((0..n, 0..n, 0u32..=24), n..=4 * n)) -> Vec<Edge> {
        list.into_iter().map(|(u, v, c)| (u, v, f64::from(c) * 0.5)).collect()
    }
}

prop_compose! {
    fn graph()(n in 4usize..=11)(
        n in Just(n),
        directed in any::<bool>(),
        edges in edges(n),
        start in 0..n,
        dest in 0..n,
    ) -> (usize, bool, Vec<Edge>, usize, usize) {
        (n, directed, edges, start, dest)
    }
}

/// Which rules a case draws.
#[derive(Debug, Clone, Copy)]
struct Mix {
    windows: bool,
    load: bool,
    precedence: bool,
    forbidden: bool,
    budget: bool,
}

fn mix() -> impl Strategy<Value = Mix> {
    (any::<[bool; 5]>(), 0u8..3).prop_map(|(b, which)| Mix {
        // At least one resource in every case.
        windows: b[0] || which == 0,
        load: b[1] || which == 1,
        precedence: b[2],
        forbidden: b[3],
        budget: b[4],
    })
}

prop_compose! {
    fn case()(g in graph(), mix in mix(), picks in prop::collection::vec(any::<u32>(), 48))
        -> Case {
        let (n, directed, edges, start, dest) = g;
        let mut p = picks.into_iter().cycle();
        let mut next = move |m: u32| p.next().unwrap_or(0) % m.max(1);
        let inner: Vec<usize> = (0..n).filter(|&u| u != start && u != dest).collect();
        let k = (next(9) as usize).min(inner.len()).min(8);
        let mut pool = inner.clone();
        let mut mandatory = Vec::new();
        for _ in 0..k {
            mandatory.push(pool.remove(next(pool.len() as u32) as usize));
        }
        let forbidden = if mix.forbidden && !pool.is_empty() {
            vec![pool[next(pool.len() as u32) as usize]]
        } else {
            Vec::new()
        };
        let mut rules = Rules::default();
        if mix.windows {
            rules.start_time = f64::from(next(4)) * 2.5;
            for &m in &mandatory {
                if next(3) > 0 {
                    let open = f64::from(next(50));
                    let width = [0.0, 5.0, 20.0, 60.0, f64::INFINITY][next(5) as usize];
                    rules.windows.push(Window { node: m, open, close: open + width, service: f64::from(next(3)) });
                }
            }
            if dest != start && next(3) == 0 {
                rules.windows.push(Window { node: dest, open: 0.0, close: f64::from(20 + next(80)), service: 0.0 });
            }
        }
        if mix.load {
            let capacity = f64::from(3 + next(8));
            let initial = f64::from(next(capacity as u32 + 1));
            let mut demands = Vec::new();
            for &m in &mandatory {
                if next(3) > 0 {
                    demands.push((m, f64::from(next(9)) - 4.0));
                }
            }
            if dest != start && next(4) == 0 {
                demands.push((dest, -f64::from(next(4))));
            }
            rules.load = Some(Load { capacity, initial, demands });
        }
        if mix.precedence && mandatory.len() >= 2 {
            for _ in 0..1 + next(3) {
                let a = mandatory[next(mandatory.len() as u32) as usize];
                let b = mandatory[next(mandatory.len() as u32) as usize];
                if a != b {
                    rules.precedence.push((a, b));
                }
            }
        }
        if mix.budget {
            rules.budget = Some(f64::from(5 + next(60)));
        }
        Case { n, directed, edges, start, dest, mandatory, forbidden, rules }
    }
}

impl Case {
    fn constraints(&self) -> Vec<Value> {
        let mut cs = vec![json!({"type": "mandatory", "nodes": self.mandatory})];
        let r = &self.rules;
        if !r.windows.is_empty() || r.start_time != 0.0 {
            let ws: Vec<Value> = r
                .windows
                .iter()
                .map(|w| {
                    let mut o = json!({"node": w.node, "open": w.open, "service": w.service});
                    if w.close.is_finite() {
                        o["close"] = json!(w.close);
                    }
                    o
                })
                .collect();
            cs.push(json!({"type": "time-windows", "windows": ws, "start_time": r.start_time}));
        }
        if let Some(l) = &r.load {
            let ds: Vec<Value> = l
                .demands
                .iter()
                .map(|&(u, q)| json!({"node": u, "load": q}))
                .collect();
            cs.push(json!({"type": "capacity", "capacity": l.capacity, "initial_load": l.initial, "demands": ds}));
        }
        if !r.precedence.is_empty() {
            let ps: Vec<[usize; 2]> = r.precedence.iter().map(|&(a, b)| [a, b]).collect();
            cs.push(json!({"type": "precedence", "pairs": ps}));
        }
        if !self.forbidden.is_empty() {
            cs.push(json!({"type": "forbidden-nodes", "nodes": self.forbidden}));
        }
        if let Some(b) = r.budget {
            cs.push(json!({"type": "budget", "max": b}));
        }
        cs
    }

    fn json(&self) -> Value {
        json!({
            "graph": graph_json(self.n, self.directed, &self.edges),
            "start": self.start,
            "dest": self.dest,
            "constraints": self.constraints(),
        })
    }

    fn instance(&self) -> Instance {
        Instance::from_json_str(&self.json().to_string(), Path::new("case.json"))
            .unwrap_or_else(|e| panic!("the case builds: {e}\n{self:#?}"))
    }

    /// The graph without the forbidden nodes.
    fn open_edges(&self) -> Vec<Edge> {
        self.edges
            .iter()
            .copied()
            .filter(|&(u, v, _)| !self.forbidden.contains(&u) && !self.forbidden.contains(&v))
            .collect()
    }

    fn optimum(&self) -> Option<f64> {
        let d = floyd_warshall(self.n, self.directed, &self.open_edges());
        oracle::optimum(&d, self.start, self.dest, &self.mandatory, &self.rules)
    }

    /// Checks a reported solution on the test's own graph: a walk from start to dest
    /// avoiding the forbidden nodes, serving the order at increasing positions, whose
    /// legs (as walked) satisfy every rule, at the reported cost.
    fn check_solution(&self, r: &SolveReport) -> Result<(), String> {
        let path: Vec<usize> = r
            .path
            .as_ref()
            .ok_or("no path")?
            .iter()
            .map(|&u| u as usize)
            .collect();
        let order: Vec<usize> = r
            .order
            .as_ref()
            .ok_or("no order")?
            .iter()
            .map(|&u| u as usize)
            .collect();
        if path.first() != Some(&self.start) || path.last() != Some(&self.dest) {
            return Err(format!("the path {path:?} does not run from start to dest"));
        }
        if path.iter().any(|u| self.forbidden.contains(u)) {
            return Err(format!("the path {path:?} uses a forbidden node"));
        }
        let mut sorted = order.clone();
        sorted.sort_unstable();
        let mut want = self.mandatory.clone();
        want.sort_unstable();
        if sorted != want {
            return Err(format!("the order {order:?} is not a permutation of M"));
        }
        // Positions of the services, then the cost of each walked leg.
        let mut cuts = vec![0];
        let mut pos = 0;
        for &m in &order {
            pos += path[pos..]
                .iter()
                .position(|&v| v == m)
                .ok_or(format!("{m} not on the path"))?;
            cuts.push(pos);
        }
        cuts.push(path.len() - 1);
        let mut legs = Vec::new();
        for w in cuts.windows(2) {
            legs.push(crate::common::walk_cost(
                self.directed,
                &self.edges,
                &path[w[0]..=w[1]],
            )?);
        }
        // The walked legs as the matrix the oracle's simulation reads: d[a][b] = the
        // leg walked from a to b (each pair occurs once: M excludes start and dest).
        let total: f64 = legs.iter().sum();
        let mut seq = vec![self.start];
        seq.extend_from_slice(&order);
        seq.push(self.dest);
        let mut d = vec![vec![f64::INFINITY; self.n]; self.n];
        for (w, &leg) in seq.windows(2).zip(&legs) {
            d[w[0]][w[1]] = leg;
        }
        if self
            .rules
            .simulate(&d, self.start, &order, self.dest)
            .is_none()
        {
            return Err(format!(
                "the walked legs {legs:?} break a rule for order {order:?}"
            ));
        }
        let cost = r.cost.ok_or("no cost")?;
        if !close(cost, total) {
            return Err(format!("reported cost {cost}, the walk costs {total}"));
        }
        Ok(())
    }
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
    };
    copath::solve(inst, s.as_ref(), Some(b.as_ref()), limits)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    #[test]
    fn every_resource_strategy_agrees_with_brute_force(c in case()) {
        let inst = c.instance();
        let want = c.optimum();
        for &(name, opts, bounder) in RESOURCE_STRATEGIES {
            let label = format!("{name} {opts:?} + {bounder}");
            let r = run(&inst, name, opts, bounder).unwrap_or_else(|e| panic!("{label}: {e}"));
            match (r.status, want) {
                (Status::Optimal, Some(w)) => {
                    prop_assert!(close(r.cost.unwrap(), w), "{label}: cost {:?}, oracle {w}", r.cost);
                    c.check_solution(&r).map_err(|m| TestCaseError::fail(format!("{label}: {m}")))?;
                }
                (Status::Infeasible, None) => {}
                // Only milp may run into the limit on these sizes, and then it claims
                // nothing beyond a valid solution and bound.
                (Status::Feasible, Some(w)) if name == "milp" => {
                    prop_assert!(r.cost.unwrap() >= w - 1e-6);
                    prop_assert!(r.lower_bound.is_none_or(|lb| lb <= w + 1e-6));
                    c.check_solution(&r).map_err(|m| TestCaseError::fail(format!("{label}: {m}")))?;
                }
                (Status::Unknown, _) if name == "milp" => {}
                (status, w) => prop_assert!(false, "{label}: {status} ({:?}), oracle {w:?}", r.cost),
            }
        }
        // A strategy that cannot carry resource states refuses them clearly.
        let has_resource = c.constraints().iter().any(|v| v["type"] == "time-windows" || v["type"] == "capacity");
        if has_resource {
            let err = run(&inst, "astar-mst", &[], "none").unwrap_err();
            prop_assert!(matches!(err, Error::Unsupported { .. }), "{err}");
            prop_assert!(err.to_string().contains("resource"), "{err}");
        }
    }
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

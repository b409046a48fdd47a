//! Missions: a re-plan after any sequence of events is exactly a fresh solve of the
//! equivalent instance, for every strategy that takes it; the event log replays; the
//! warm trees are reused where a change cannot affect them; `copath replan` end to end.

use std::sync::Arc;
use std::time::Duration;

use copath::framework::mission::{Advance, Event, Mission};
use copath::{Graph, GraphBuilder, Instance, Limits, NodeId, PluginOptions, Status, costs_agree};
use proptest::prelude::*;
use serde_json::json;

use crate::common::{copath, exit, registry, tempdir, write, write_json};

/// Limits of every solve here: far above what these sizes need, so a limit never
/// decides a comparison, and low enough that no draw can hang.
const LIMITS: Limits = Limits {
    time: Some(Duration::from_secs(20)),
    nodes: None,
    cancel: None,
};

/// A scripted event, by indices resolved against the mission when it is applied (so
/// that every draw is meaningful and shrinks).
#[derive(Debug, Clone)]
enum Step {
    Block(usize),
    BlockNode(usize),
    Unblock(usize),
    Cost(usize, u8),
    Add(usize),
    Remove(usize),
    AdvanceTo(usize),
    Walk(Vec<usize>),
    Budget(u8),
}

fn step() -> impl Strategy<Value = Step> {
    prop_oneof![
        3 => (0..64usize).prop_map(Step::Block),
        1 => (0..64usize).prop_map(Step::BlockNode),
        2 => (0..64usize).prop_map(Step::Unblock),
        3 => (0..64usize, 0..20u8).prop_map(|(e, c)| Step::Cost(e, c)),
        2 => (0..64usize).prop_map(Step::Add),
        2 => (0..64usize).prop_map(Step::Remove),
        3 => (0..64usize).prop_map(Step::AdvanceTo),
        2 => prop::collection::vec(0..8usize, 1..4).prop_map(Step::Walk),
        1 => (0..60u8).prop_map(Step::Budget),
    ]
}

/// The kind of side constraint a case carries besides its tasks.
#[derive(Debug, Clone, Copy)]
enum Side {
    None,
    Budget,
    Windows,
    Precedence,
    Capacity,
}

#[derive(Debug, Clone)]
struct Case {
    n: usize,
    directed: bool,
    edges: Vec<(usize, usize, u8)>,
    start: usize,
    dest: usize,
    tasks: Vec<usize>,
    side: Side,
    batches: Vec<Vec<Step>>,
}

fn case() -> impl Strategy<Value = Case> {
    (5usize..=9, any::<bool>()).prop_flat_map(|(n, directed)| {
        (
            prop::collection::vec((0..n, 0..n, 0..25u8), n..3 * n),
            0..n,
            0..n,
            prop::collection::vec(0..n, 1..5),
            prop_oneof![
                Just(Side::None),
                Just(Side::Budget),
                Just(Side::Windows),
                Just(Side::Precedence),
                Just(Side::Capacity)
            ],
            prop::collection::vec(prop::collection::vec(step(), 1..3), 1..6),
        )
            .prop_map(move |(mut edges, start, dest, tasks, side, batches)| {
                // A spanning path keeps most draws feasible at first.
                for u in 1..n {
                    edges.push((u - 1, u, 7));
                    if directed {
                        edges.push((u, u - 1, 9));
                    }
                }
                Case {
                    n,
                    directed,
                    edges,
                    start,
                    dest,
                    tasks,
                    side,
                    batches,
                }
            })
    })
}

fn graph(c: &Case) -> Arc<Graph> {
    let mut b = GraphBuilder::new(c.n, c.directed);
    for &(u, v, w) in &c.edges {
        b.add_edge(u, v, f64::from(w) * 0.5).unwrap();
    }
    Arc::new(b.build())
}

fn instance(c: &Case) -> Instance {
    let g = graph(c);
    let mut tasks: Vec<usize> = Vec::new();
    for &t in &c.tasks {
        if t != c.start && t != c.dest && !tasks.contains(&t) {
            tasks.push(t);
        }
    }
    let r = registry();
    let side = match c.side {
        Side::None => None,
        Side::Budget => Some(json!({"type": "budget", "max": 60.0})),
        Side::Windows => Some(
            json!({"type": "time-windows", "windows": tasks.iter().enumerate()
            .map(|(i, &t)| json!({"node": t, "open": 3.0 * i as f64, "close": 40.0 + 5.0 * i as f64, "service": 1.0}))
            .collect::<Vec<_>>()}),
        ),
        Side::Precedence if tasks.len() >= 2 => {
            Some(json!({"type": "precedence", "pairs": [[tasks[0], tasks[1]]]}))
        }
        Side::Precedence => None,
        Side::Capacity => Some(
            json!({"type": "capacity", "capacity": 3.0, "demands": tasks.iter().enumerate()
            .map(|(i, &t)| json!({"node": t, "load": if i % 2 == 0 { 2.0 } else { -1.0 }}))
            .collect::<Vec<_>>(), "initial_load": 1.0}),
        ),
    };
    let mut b = Instance::builder(g, c.start as u64, c.dest as u64)
        .name("mission")
        .mandatory(tasks.iter().map(|&t| t as u64));
    if let Some(s) = side {
        b = b.constraint(r.build_constraint(&s).unwrap());
    }
    b.build().unwrap()
}

/// The event a step stands for on `mission` now, or `None` when it means nothing here.
fn resolve(step: &Step, m: &Mission, c: &Case, blocked: &[(usize, usize)]) -> Option<Event> {
    let g = m.graph();
    let at = m.at() as usize;
    match step {
        Step::Block(i) => {
            let (u, v, _) = c.edges[i % c.edges.len()];
            (u != v).then(|| Event::Block {
                edges: vec![(u as NodeId, v as NodeId)],
                nodes: vec![],
            })
        }
        Step::BlockNode(i) => {
            let u = i % c.n;
            (u != at && u != c.dest).then(|| Event::Block {
                edges: vec![],
                nodes: vec![u as NodeId],
            })
        }
        Step::Unblock(i) => (!blocked.is_empty()).then(|| {
            let (u, v) = blocked[i % blocked.len()];
            Event::Unblock {
                edges: vec![(u as NodeId, v as NodeId)],
                nodes: vec![],
            }
        }),
        Step::Cost(i, w) => {
            let (u, v, _) = c.edges[i % c.edges.len()];
            (u != v).then(|| Event::Cost(vec![(u as NodeId, v as NodeId, f64::from(*w) * 0.5)]))
        }
        Step::Add(i) => {
            let u = (i % c.n) as NodeId;
            let windows = matches!(c.side, Side::Windows);
            let demands = matches!(c.side, Side::Capacity);
            (u != m.at() && u as usize != c.dest && !m.remaining().contains(&u)).then(|| {
                let mut fields = serde_json::Map::new();
                if windows {
                    fields.insert(
                        "windows".into(),
                        json!([{"node": u, "open": 0.0, "close": 80.0}]),
                    );
                }
                if demands {
                    fields.insert("demands".into(), json!([{"node": u, "load": 1.0}]));
                }
                Event::Add {
                    nodes: vec![u],
                    fields,
                }
            })
        }
        Step::Remove(i) => {
            let r = m.remaining();
            (!r.is_empty()).then(|| Event::Remove(vec![r[i % r.len()]]))
        }
        Step::AdvanceTo(i) => {
            let plan = m.plan()?;
            let path = plan.report.path.as_ref()?;
            (plan.report.status == Status::Optimal)
                .then(|| Event::Advance(Advance::To(path[i % path.len()])))
        }
        Step::Walk(choices) => {
            let mut walk = vec![m.at()];
            for &k in choices {
                let u = *walk.last().unwrap();
                let out = g.neighbors(u);
                if out.is_empty() {
                    break;
                }
                walk.push(out[k % out.len()]);
            }
            (walk.len() > 1).then_some(Event::Advance(Advance::Walk {
                walk,
                served_at: None,
            }))
        }
        Step::Budget(b) => Some(Event::Budget(m.driven_cost() + f64::from(*b))),
    }
}

const STRATEGIES: &[(&str, &[(&str, &str)])] = &[
    ("dp", &[]),
    ("bnb", &[]),
    ("bnb", &[("lower-bound", "pi")]),
    ("astar-mst", &[]),
    ("auto", &[]),
    (
        "milp",
        &[("formulation", "closure"), ("backend", "microlp")],
    ),
];

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn a_replan_is_a_fresh_solve(c in case()) {
        let r = registry();
        for &(name, opts) in STRATEGIES {
            let mut o = PluginOptions::new();
            for &(k, v) in opts {
                o.set(k, v);
            }
            let strategy = r.build_strategy(name, &o).unwrap();
            let base = instance(&c);
            let mut mission = Mission::new(base.clone()).unwrap();
            let mut blocked: Vec<(usize, usize)> = Vec::new();
            for (b, batch) in std::iter::once(&Vec::new()).chain(&c.batches).enumerate() {
                let events: Vec<Event> = batch
                    .iter()
                    .filter_map(|s| resolve(s, &mission, &c, &blocked))
                    .collect();
                let before = mission.instance().unwrap().to_json();
                if mission.apply(&events).is_err() {
                    // A refused batch changes nothing.
                    prop_assert_eq!(mission.instance().unwrap().to_json(), before);
                    continue;
                }
                for e in &events {
                    match e {
                        Event::Block { edges, .. } => blocked.extend(edges.iter().map(|&(u, v)| (u as usize, v as usize))),
                        Event::Unblock { edges, .. } => blocked.retain(|x| !edges.iter().any(|&(u, v)| (u as usize, v as usize) == *x)),
                        _ => {}
                    }
                }
                let fresh_instance = mission.instance().unwrap();
                let plan = match mission.replan(strategy.as_ref(), None, LIMITS) {
                    Ok(p) => p.clone(),
                    Err(e) => {
                        // The strategy cannot take it: neither can a fresh solve.
                        prop_assert!(copath::solve(&fresh_instance, strategy.as_ref(), None, LIMITS).is_err(), "{name}: replan refused ({e}) what a fresh solve takes");
                        continue;
                    }
                };
                let fresh = copath::solve(&fresh_instance, strategy.as_ref(), None, LIMITS).unwrap();
                prop_assert_eq!(plan.report.status, fresh.status, "{} batch {}: {:?}", name, b, events);
                match (plan.report.cost, fresh.cost) {
                    (Some(a), Some(f)) => prop_assert!(costs_agree(a, f), "{name} batch {b}: replan {a}, fresh {f}"),
                    (None, None) => {}
                    (a, f) => prop_assert!(false, "{name} batch {b}: replan {a:?}, fresh {f:?}"),
                }
                // The plan starts where the vehicle is and serves what remains.
                if let Some(path) = &plan.report.path {
                    prop_assert_eq!(path[0], mission.at());
                }
                // The log replays to the same mission.
                let restored = Mission::restore(base.clone(), mission.log()).unwrap();
                prop_assert_eq!(restored.instance().unwrap().to_json(), fresh_instance.to_json());
                prop_assert_eq!(restored.walk(), mission.walk());
            }
        }
    }
}

/// The edges of a `side` × `side` grid, with costs that make shortest paths unique.
fn grid_edges(side: usize) -> Vec<(usize, usize, f64)> {
    let mut edges = Vec::new();
    for r in 0..side {
        for col in 0..side {
            let u = r * side + col;
            let c = |k: usize| 1.0 + ((k * 7919) % 1009) as f64 / 1009.0;
            if col + 1 < side {
                edges.push((u, u + 1, c(2 * u)));
            }
            if r + 1 < side {
                edges.push((u, u + side, c(2 * u + 1)));
            }
        }
    }
    edges
}

fn grid(side: usize) -> Arc<Graph> {
    let mut b = GraphBuilder::new(side * side, false);
    for (u, v, c) in grid_edges(side) {
        b.add_edge(u, v, c).unwrap();
    }
    Arc::new(b.build())
}

#[test]
fn trees_a_change_cannot_affect_are_kept() {
    let side = 30;
    let edges = grid_edges(side);
    let terminals = [0usize, 31, 95, 450, 610, 777, 899];
    let inst = Instance::builder(grid(side), 0, 899)
        .mandatory([31, 95, 450, 610, 777])
        .build()
        .unwrap();
    let dp = registry()
        .build_strategy("dp", &PluginOptions::new())
        .unwrap();
    let mut m = Mission::new(inst).unwrap();
    let first = m.replan(dp.as_ref(), None, LIMITS).unwrap().clone();
    assert_eq!(
        (
            first.stats.trees_kept,
            first.stats.trees_repaired,
            first.stats.trees_searched
        ),
        (0, 0, 7)
    );
    // Nothing changed: every tree is kept, and the plan seeds the search.
    let again = m.replan(dp.as_ref(), None, LIMITS).unwrap().clone();
    assert_eq!((again.stats.trees_kept, again.stats.trees_searched), (7, 0));
    assert!(again.stats.seeded);
    // Each edge, blocked or made costlier, affects exactly the trees of the terminals
    // with a shortest path through it (they are repaired, the rest kept as they are) (costs are tie-free, so a tree uses
    // an edge exactly when it is tight: dist[a] + c = dist[b]), by an independent
    // Dijkstra. Cheaper edges, exactly the trees they shorten.
    let dist: Vec<Vec<f64>> = terminals
        .iter()
        .map(|&s| crate::common::dijkstra(side * side, false, &edges, s))
        .collect();
    let tight = |d: &[f64], a: usize, b: usize, c: f64| {
        (d[a] + c - d[b]).abs() < 1e-9 || (d[b] + c - d[a]).abs() < 1e-9
    };
    for (k, &(a, b, c)) in edges.iter().enumerate().step_by(97) {
        let mut m = m.clone();
        let (kind, new) = match k % 3 {
            0 => ("block", f64::INFINITY),
            1 => ("costlier", c + 2.0),
            _ => ("cheaper", c * 0.25),
        };
        let event = if new.is_infinite() {
            Event::Block {
                edges: vec![(a as NodeId, b as NodeId)],
                nodes: vec![],
            }
        } else {
            Event::Cost(vec![(a as NodeId, b as NodeId, new)])
        };
        m.apply(&[event]).unwrap();
        let p = m.replan(dp.as_ref(), None, LIMITS).unwrap().clone();
        let affected = dist
            .iter()
            .filter(|d| {
                if new > c {
                    tight(d, a, b, c)
                } else {
                    d[a] + new < d[b] - 1e-12 || d[b] + new < d[a] - 1e-12
                }
            })
            .count();
        // A repair gives up (for a fresh search) when more than half the graph hangs
        // below the change.
        assert_eq!(p.stats.trees_kept, 7 - affected, "{kind} edge {a}-{b}");
        assert_eq!(
            p.stats.trees_repaired + p.stats.trees_searched,
            affected,
            "{kind} edge {a}-{b}"
        );
        let fresh = copath::solve(&m.instance().unwrap(), dp.as_ref(), None, LIMITS).unwrap();
        assert!(
            costs_agree(p.report.cost.unwrap(), fresh.cost.unwrap()),
            "{kind} {a}-{b}"
        );
    }
}

#[test]
fn an_unreachable_task_is_named_as_the_conflict() {
    let g = grid(5);
    let inst = Instance::builder(g, 0, 24)
        .mandatory([12, 4])
        .build()
        .unwrap();
    let dp = registry()
        .build_strategy("dp", &PluginOptions::new())
        .unwrap();
    let mut m = Mission::new(inst).unwrap();
    m.replan(dp.as_ref(), None, LIMITS).unwrap();
    // Wall node 4 (a corner) off: its two edges blocked.
    m.apply(&[Event::from_json(
        &json!({"type": "block", "edges": [[3, 4], [4, 9]]}),
        m.graph(),
    )
    .unwrap()])
        .unwrap();
    let p = m.replan(dp.as_ref(), None, LIMITS).unwrap();
    assert_eq!(p.report.status, Status::Infeasible);
    assert_eq!(p.conflicts, vec![4]);
}

#[test]
fn bad_events_are_clear_errors_and_change_nothing() {
    let g = grid(4);
    let inst = Instance::builder(g, 0, 15)
        .mandatory([5, 10])
        .build()
        .unwrap();
    let m = Mission::new(inst).unwrap();
    let graph = m.graph();
    for (event, needle) in [
        (json!({"type": "fly"}), "unknown event type"),
        (json!({"nodes": [1]}), "type"),
        (json!({"type": "block"}), "names no"),
        (json!({"type": "block", "edges": [[0]]}), "pair"),
        (
            json!({"type": "cost", "edges": [{"from": 0, "to": 1, "cost": -1}]}),
            "cost",
        ),
        (json!({"type": "advance"}), "give `to`"),
        (json!({"type": "add", "nodes": [99]}), "out of range"),
        (json!({"type": "budget", "max": -3}), "budget"),
        (
            json!({"type": "remove", "nodes": [1], "x": 1}),
            "unknown field",
        ),
    ] {
        let e = match Event::from_json(&event, graph) {
            Ok(parsed) => panic!("{event} parsed as {parsed:?}"),
            Err(e) => e.to_string(),
        };
        assert!(e.contains(needle), "{event}: {e}");
    }
    let mut m2 = m.clone();
    for (events, needle) in [
        (vec![json!({"type": "advance", "to": 3})], "no current plan"),
        (
            vec![json!({"type": "block", "edges": [[0, 5]]})],
            "no edge 0 -> 5",
        ),
        (
            vec![json!({"type": "remove", "nodes": [3]})],
            "not a remaining task",
        ),
        (vec![json!({"type": "add", "nodes": [5]})], "already a task"),
        (
            vec![json!({"type": "add", "nodes": [6], "windows": []})],
            "no constraint of the mission takes `windows`",
        ),
        (
            vec![json!({"type": "advance", "walk": [1, 2]})],
            "must start where the vehicle is",
        ),
        (
            vec![json!({"type": "advance", "walk": [0, 5]})],
            "no usable arc",
        ),
        (
            vec![
                json!({"type": "block", "edges": [[0, 1]]}),
                json!({"type": "remove", "nodes": [7]}),
            ],
            "events[1]",
        ),
    ] {
        let parsed: Vec<Event> = events
            .iter()
            .map(|e| Event::from_json(e, graph).unwrap())
            .collect();
        let before = m2.instance().unwrap().to_json();
        let e = m2.apply(&parsed).unwrap_err().to_string();
        assert!(e.contains(needle), "{events:?}: {e}");
        assert_eq!(
            m2.instance().unwrap().to_json(),
            before,
            "a refused batch changes nothing"
        );
        assert!(m2.log().is_empty());
    }
}

#[test]
fn replan_prints_one_line_per_batch() {
    let dir = tempdir();
    let inst = write_json(
        dir.path(),
        "town.json",
        &serde_json::from_str::<serde_json::Value>(
            &std::fs::read_to_string(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/examples/instances/town.json"
            ))
            .unwrap(),
        )
        .unwrap(),
    );
    let events = write(
        dir.path(),
        "events.jsonl",
        "{\"type\": \"block\", \"edges\": [[1, 2]]}\n\n{\"type\": \"advance\", \"to\": 4}\n[{\"type\": \"add\", \"nodes\": [3]}, {\"type\": \"remove\", \"nodes\": [6]}]\n{\"type\": \"fly\"}\n",
    );
    let run = copath([
        "replan",
        inst.to_str().unwrap(),
        "--events",
        events.to_str().unwrap(),
        "--strategy",
        "dp",
        "--time-limit",
        "30",
    ]);
    run.assert_code(exit::BAD_INPUT).assert_no_panic();
    let lines: Vec<serde_json::Value> = run
        .stdout
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 5, "the initial plan and one line per batch");
    for (i, l) in lines.iter().enumerate() {
        assert_eq!(l["batch"], i);
    }
    assert_eq!(lines[0]["status"], "optimal");
    let blocked = lines[1]["path"].as_array().unwrap();
    assert!(
        !blocked
            .windows(2)
            .any(|w| (w[0] == 1 && w[1] == 2) || (w[0] == 2 && w[1] == 1))
    );
    assert_eq!(lines[2]["mission"]["at"], 4);
    assert_eq!(lines[2]["path"][0], 4);
    assert_eq!(
        lines[3]["mission"]["remaining"].as_array().unwrap().len(),
        2
    );
    assert_eq!(lines[4]["status"], "error");
    assert!(
        lines[4]["error"]
            .as_str()
            .unwrap()
            .contains("unknown event type")
    );
}

//! Criterion benchmarks of the solve pipeline on generated graphs.
//!
//! | benchmark | what is timed | target |
//! |---|---|---|
//! | `closure_dp_23_m12` | `copath::solve` with `dp` on 23-node AUGV-like graphs, \|M\| = 12 (closure included), one instance per iteration, cycling over a handful | ≤ 1 ms |
//! | `closure_1m_20_terminals` | `Closure::compute` for 20 spread terminals on a 10⁶-node road-like graph | ≤ 2 s on 2 cores |
//! | `json_load_1m` | `serde_json::from_str::<JsonGraph>` + `build()` of that graph's JSON | — |
//! | `closure_23_m12` | the closure alone on the `closure_dp_23_m12` instances | — |
//! | `bnb_one_tree_ls_23_m12`, `bnb_pi_ls_23_m12`, `auto_23_m12`, `astar_mst_23_m12` | `copath::solve` with that strategy (and bounder) on the same instances | best and `auto` ≤ 0.1 ms |
//!
//! Run with `cargo bench --bench solve` (add a name to run one). Under
//! `cargo test --benches` criterion runs each benchmark once as a smoke test; the large
//! graph then has 10⁴ nodes instead of 10⁶ so the test stays fast, and it is only
//! built when a benchmark that needs it is selected.
// criterion's group macros generate undocumented functions.
#![allow(missing_docs)]

use std::hint::black_box;
use std::sync::{Arc, LazyLock};
use std::time::Duration;

use copath::formats::json::JsonGraph;
use copath::{Closure, Graph, Instance, Limits, NodeId, PluginOptions, Registry};
use copath_generate::{Rng, augv_like, random_mandatory, road_like};
use criterion::{Criterion, criterion_group, criterion_main};

/// Criterion's own rule: without `--bench`, or with `--test`, it only smoke-tests.
fn test_mode() -> bool {
    let args: Vec<String> = std::env::args().collect();
    !args.iter().any(|a| a == "--bench") || args.iter().any(|a| a == "--test")
}

/// Nodes of the large road-like graph: 10⁶, or 10⁴ in test mode.
fn big_n() -> usize {
    if test_mode() { 10_000 } else { 1_000_000 }
}

/// The large road-like graph, built on first use (outside any timing).
static BIG: LazyLock<Graph> = LazyLock::new(|| road_like(big_n(), 2019));

/// Its JSON text, built on first use.
static BIG_JSON: LazyLock<String> = LazyLock::new(|| {
    serde_json::to_string(&JsonGraph::from_graph(&BIG)).expect("a graph serialises")
});

/// 20 terminals on a 5 × 4 lattice over the grid, so every Dijkstra must cross most of
/// the graph before it has settled them all.
fn spread_terminals(g: &Graph) -> Vec<NodeId> {
    let n = g.node_count();
    let w = (n as f64).sqrt().ceil() as usize;
    let h = n.div_ceil(w);
    let mut t = Vec::with_capacity(20);
    for i in 0..5 {
        for j in 0..4 {
            let r = (2 * i + 1) * h / 10;
            let c = (2 * j + 1) * w / 8;
            t.push(((r * w + c).min(n - 1)) as NodeId);
        }
    }
    t
}

/// A handful of 23-node instances with 12 mandatory nodes, from fixed seeds.
fn augv_instances() -> Vec<Instance> {
    (0..5u64)
        .map(|seed| {
            let g = Arc::new(augv_like(23, seed));
            let mut rng = Rng::new(seed);
            let start = rng.below(23) as NodeId;
            let mut dest = rng.below(23) as NodeId;
            if dest == start {
                dest = (start + 11) % 23;
            }
            let m = random_mandatory(&g, start, dest, 12, seed);
            copath::mandatory_instance(format!("augv-23-seed{seed}"), g, start, dest, m)
                .expect("a valid instance")
        })
        .collect()
}

fn closure_dp(c: &mut Criterion) {
    copath::link_plugins();
    let instances = augv_instances();
    let dp = Registry::global()
        .expect("plugins register")
        .build_strategy("dp", &PluginOptions::new())
        .expect("dp is registered");
    let mut next = 0;
    c.bench_function("closure_dp_23_m12", |b| {
        b.iter(|| {
            let inst = &instances[next % instances.len()];
            next += 1;
            let report =
                copath::solve(black_box(inst), dp.as_ref(), None, Limits::NONE).expect("dp solves");
            black_box(report.cost)
        });
    });
}

/// The strategies of the strategies issue on the same instances, closure included:
/// the target for the best one (and `auto`) is ≤ 0.1 ms median per instance.
fn strategies_23_m12(c: &mut Criterion) {
    copath::link_plugins();
    let instances = augv_instances();
    let registry = Registry::global().expect("plugins register");
    let closure_only = instances.clone();
    let mut next = 0;
    c.bench_function("closure_23_m12", |b| {
        b.iter(|| {
            let inst = &closure_only[next % closure_only.len()];
            next += 1;
            let p = copath::Problem::new(inst);
            black_box(Closure::compute(p.graph(), &p.terminals()))
        });
    });
    for (label, strategy, lower_bound, bounder) in [
        ("bnb_one_tree_ls_23_m12", "bnb", "one-tree", "local-search"),
        ("bnb_pi_ls_23_m12", "bnb", "pi", "local-search"),
        ("auto_23_m12", "auto", "one-tree", "none"),
        ("astar_mst_23_m12", "astar-mst", "one-tree", "none"),
    ] {
        let o = PluginOptions::new().with("lower-bound", lower_bound);
        // One set for both: each takes the options it declares.
        let s = registry
            .build_strategy_shared(strategy, &o)
            .expect("registered");
        let bnd = registry
            .build_bounder_shared(bounder, &o)
            .expect("registered");
        let mut next = 0;
        c.bench_function(label, |b| {
            b.iter(|| {
                let inst = &instances[next % instances.len()];
                next += 1;
                let report = copath::solve(
                    black_box(inst),
                    s.as_ref(),
                    Some(bnd.as_ref()),
                    Limits::NONE,
                )
                .expect("solves");
                black_box(report.cost)
            });
        });
    }
}

fn closure_large(c: &mut Criterion) {
    c.bench_function("closure_1m_20_terminals", |b| {
        let g = &*BIG;
        let terminals = spread_terminals(g);
        b.iter(|| black_box(Closure::compute(g, black_box(&terminals))));
    });
}

fn json_load(c: &mut Criterion) {
    c.bench_function("json_load_1m", |b| {
        let text = BIG_JSON.as_str();
        b.iter(|| {
            let raw: JsonGraph = serde_json::from_str(black_box(text)).expect("valid JSON");
            black_box(raw.build().expect("a valid graph"))
        });
    });
}

/// Seconds-long iterations: criterion's minimum of 10 samples, one iteration each.
/// The GCN's recursive order (11 forward passes) at |M| = 12 on 23 nodes, pure Rust.
/// The weights are random (untrained), which costs the same multiplications; ReLU
/// sparsity, which the forward pass exploits, differs somewhat from a trained model's
/// (examples/gcn_bench.rs times a trained one).
fn gcn_23_m12(c: &mut Criterion) {
    use copath::models::bounder::predict_order;
    use copath::models::model::Scratch;
    use copath::models::{GcnModel, Hyper};
    let instances = augv_instances();
    let setups: Vec<(GcnModel, copath::Problem)> = instances
        .iter()
        .map(|inst| {
            let model = GcnModel::random(
                inst.graph(),
                Hyper::default(),
                &GcnModel::base_channels(),
                1,
            )
            .expect("23 nodes fit");
            (model, copath::Problem::new(inst))
        })
        .collect();
    let mut scratch = Scratch::default();
    let mut next = 0;
    c.bench_function("gcn_order_23_m12", |b| {
        b.iter(|| {
            let (model, p) = &setups[next % setups.len()];
            next += 1;
            black_box(predict_order(model, black_box(p), &mut scratch))
        });
    });
}

/// The paper's Algorithm 1 on a 23-node AUGV-like graph: 230 000 settled planning
/// states (10 000 per destination), both cores.
fn gcn_data_23(c: &mut Criterion) {
    use copath::models::data::{DataConfig, generate};
    let g = augv_like(23, 2);
    let config = DataConfig {
        states: 230_000,
        ..DataConfig::default()
    };
    c.bench_function("gcn_data_23_230k_states", |b| {
        b.iter(|| {
            black_box(
                generate(black_box(&g), &config)
                    .expect("23 nodes fit")
                    .samples
                    .len(),
            )
        });
    });
}

fn large_config() -> Criterion {
    Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(10))
}

criterion_group!(small, closure_dp, strategies_23_m12, gcn_23_m12);
criterion_group! {
    name = large;
    config = large_config();
    targets = closure_large, json_load, gcn_data_23
}
criterion_main!(small, large);

//! The GCN: Algorithm 1's and the balanced generator's samples against `dp`, the
//! balanced data's sizes and determinism, the model file (save → load, another
//! graph, damaged files), the `gcn` bounder's orders, and — with feature `gcn` —
//! training through the CLI.

use std::sync::Arc;

use copath::models::bounder::{predict_feasible_order, predict_order};
use copath::models::data::{BalancedConfig, DataConfig, balanced, generate};
use copath::models::model::Scratch;
use copath::models::{GcnBounder, GcnModel, Hyper, ModelFile};
use copath::{Graph, PluginOptions, Problem, Status};
use copath_generate::{Rng, augv_like};

use crate::common::{
    close, copath, dp_optimum as optimum, dp_optimum_or_infinity as optimum_or_infinity, exit,
    registry, shortest, tempdir, write,
};

/// The AUGV graph, or when `directed` the AUGV graph with one direction of some edges
/// dropped.
fn augv_graph(n: usize, seed: u64, directed: bool) -> Graph {
    if !directed {
        return augv_like(n, seed);
    }
    let base = augv_like(n, seed);
    let mut b = copath::GraphBuilder::new(n, true);
    let mut rng = Rng::new(seed);
    for u in 0..n as u32 {
        for (v, c) in base.arcs(u) {
            if u < v || rng.chance(0.7) {
                b.add_edge(u as usize, v as usize, c).unwrap();
            }
        }
    }
    b.build()
}

#[test]
fn algorithm_1_samples_are_optimal_by_dp() {
    for (n, seed, directed) in [(11usize, 3u64, false), (13, 8, true)] {
        let g = Arc::new(augv_graph(n, seed, directed));
        let data = generate(
            &g,
            &DataConfig {
                states: 40_000,
                ..DataConfig::default()
            },
        )
        .unwrap();
        assert!(
            data.samples.len() > 10_000,
            "{} samples",
            data.samples.len()
        );
        let mut rng = Rng::new(seed ^ 77);
        for _ in 0..150 {
            let s = data.samples[rng.below(data.samples.len())];
            let m = s.mandatory_nodes();
            let opt = optimum(&g, u32::from(s.start), u32::from(s.dest), m.clone());
            assert!(close(opt, s.cost), "{s:?}: dp says {opt}");
            // The label starts an optimal order: going there first costs nothing extra.
            let rest: Vec<u32> = m.into_iter().filter(|&v| v != u32::from(s.next)).collect();
            let via = shortest(&g, u32::from(s.start), u32::from(s.next))
                + optimum(&g, u32::from(s.next), u32::from(s.dest), rest);
            assert!(close(via, opt), "{s:?}: via the label {via}, optimum {opt}");
        }
    }
}

/// Balanced samples against `dp`: the cost is the optimum, every tie starts an optimal
/// order (`c(s, q) + opt(q, d, M ∖ q) = opt`), and no other node of `M` does.
#[test]
fn balanced_samples_are_optimal_by_dp_with_every_tie() {
    for (n, seed, directed) in [(12usize, 5u64, false), (13, 8, true)] {
        let g = Arc::new(augv_graph(n, seed, directed));
        let data = balanced(
            &g,
            &BalancedConfig {
                samples: 6000,
                max_mandatory: 9,
                per_episode: 500,
                seed,
                ..BalancedConfig::default()
            },
        )
        .unwrap();
        // A directed graph may leave some states unreachable; they are not sampled.
        assert!(
            data.samples.len() == 6000 || (directed && data.samples.len() > 3000),
            "{} samples",
            data.samples.len()
        );
        let mut rng = Rng::new(seed ^ 91);
        let mut with_ties = 0;
        for _ in 0..60 {
            let s = data.samples[rng.below(data.samples.len())];
            let (start, dest) = (u32::from(s.start), u32::from(s.dest));
            let m = s.mandatory_nodes();
            let opt = optimum(&g, start, dest, m.clone());
            assert!(close(opt, s.cost), "{s:?}: dp says {opt}");
            assert!(
                s.ties & (1 << s.next) != 0 && s.ties & !s.mandatory == 0,
                "{s:?}"
            );
            with_ties += usize::from(s.ties.count_ones() > 1);
            for &q in &m {
                let rest: Vec<u32> = m.iter().copied().filter(|&v| v != q).collect();
                let via = shortest(&g, start, q) + optimum_or_infinity(&g, q, dest, rest);
                if s.ties & (1 << q) != 0 {
                    assert!(close(via, opt), "{s:?}: via tie {q} {via}, optimum {opt}");
                } else {
                    assert!(
                        !close(via, opt) && via > opt,
                        "{s:?}: {q} is optimal ({via}) but not a tie"
                    );
                }
            }
        }
        // Ties are common on the closure (a shortest path through another mandatory
        // node), so the check above has met some.
        assert!(with_ties > 0, "no sample with several ties");
    }
}

#[test]
fn balanced_sizes_are_even_and_a_seed_fixes_the_data() {
    let g = augv_like(16, 3);
    let cfg = BalancedConfig {
        samples: 42_000,
        max_mandatory: 14,
        per_episode: 1000,
        seed: 4,
        ..BalancedConfig::default()
    };
    let a = balanced(&g, &cfg).unwrap();
    let h = a.size_histogram();
    assert_eq!(h.len(), 15, "{h:?}");
    assert_eq!(h[0], 0);
    // 3 000 per size expected; the binomial's deviation is about 53.
    for (k, &c) in h.iter().enumerate().skip(1) {
        assert!((2700..3300).contains(&c), "|M| = {k}: {c} samples ({h:?})");
    }
    let b = balanced(&g, &cfg).unwrap();
    assert_eq!(a.samples, b.samples);
    let c = balanced(&g, &BalancedConfig { seed: 5, ..cfg }).unwrap();
    assert_ne!(a.samples, c.samples);
}

fn problem_on(graph: &Arc<Graph>, s: u32, d: u32, m: Vec<u32>) -> (copath::Instance, Problem) {
    let inst = copath::mandatory_instance("p", Arc::clone(graph), s, d, m).unwrap();
    let p = Problem::new(&inst);
    (inst, p)
}

#[test]
fn save_load_gives_identical_predictions() {
    let g = Arc::new(augv_like(15, 2));
    let model = GcnModel::random(&g, Hyper::default(), &GcnModel::base_channels(), 11).unwrap();
    let dir = tempdir();
    let path = dir.path().join("m.safetensors");
    model.save(&path).unwrap();
    let back = GcnModel::load(&path, &g).unwrap();
    let mut rng = Rng::new(5);
    let (mut a, mut b) = (Scratch::default(), Scratch::default());
    for _ in 0..50 {
        let s = rng.below(15) as u32;
        let d = rng.below(15) as u32;
        let m = copath_generate::random_mandatory(&g, s, d, 6, rng.next_u64());
        let set = m.iter().fold(0u64, |acc, &v| acc | 1 << v);
        let la = model.logits(&mut a, s, d, set, &[]);
        let lb = back.logits(&mut b, s, d, set, &[]);
        assert_eq!(
            la.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
            lb.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
        );
        let (_, p) = problem_on(&g, s, d, m);
        assert_eq!(
            predict_order(&model, &p, &mut a),
            predict_order(&back, &p, &mut b)
        );
    }
}

#[test]
fn gcn_orders_are_permutations_and_never_beat_the_optimum() {
    let g = Arc::new(augv_like(14, 9));
    let model = GcnModel::random(&g, Hyper::default(), &GcnModel::base_channels(), 4).unwrap();
    let dir = tempdir();
    let path = dir.path().join("m.safetensors");
    model.save(&path).unwrap();
    let bounder = GcnBounder::new(ModelFile::read(&path).unwrap());
    let bnb = registry()
        .build_strategy("bnb", &PluginOptions::new().with("lower-bound", "pi"))
        .unwrap();
    let mut rng = Rng::new(21);
    for k in [1usize, 3, 6, 9] {
        let s = rng.below(14) as u32;
        let d = rng.below(14) as u32;
        let m = copath_generate::random_mandatory(&g, s, d, k, rng.next_u64());
        let (inst, p) = problem_on(&g, s, d, m.clone());
        let mut order = predict_order(&model, &p, &mut Scratch::default()).unwrap();
        order.sort_unstable();
        assert_eq!(order, (1..=p.mandatory().len()).collect::<Vec<_>>());
        let r = copath::solve(&inst, bnb.as_ref(), Some(&bounder), crate::common::LIMITS).unwrap();
        assert_eq!(r.status, Status::Optimal);
        let ub = r.stats.upper_bound.expect("the gcn order is priced");
        assert!(
            ub + 1e-9 >= r.cost.unwrap(),
            "bound {ub} below optimum {:?}",
            r.cost
        );
        assert!(close(r.cost.unwrap(), optimum(&g, s, d, m)));
    }
}

#[test]
fn precedence_masks_the_predictions() {
    let g = Arc::new(augv_like(12, 6));
    let model = GcnModel::random(&g, Hyper::default(), &GcnModel::base_channels(), 8).unwrap();
    let text = serde_json::json!({
        "graph": copath::framework::formats::json::JsonGraph::from_graph(&g),
        "start": 0, "dest": 11,
        "constraints": [
            {"type": "mandatory", "nodes": [2, 4, 6, 8]},
            {"type": "ordered", "nodes": [8, 6, 4, 2]}
        ]
    })
    .to_string();
    let inst = copath::Instance::from_json_str(&text, std::path::Path::new("ordered")).unwrap();
    let p = Problem::new(&inst);
    let order = predict_order(&model, &p, &mut Scratch::default()).unwrap();
    let nodes: Vec<u32> = order.iter().map(|&i| p.mandatory()[i - 1]).collect();
    assert_eq!(nodes, vec![8, 6, 4, 2]);
}

#[test]
fn resources_mask_the_predictions() {
    // Windows that admit exactly one order: each node's window is a point at its
    // arrival time along 8, 6, 4, 2 (closure costs from the start), so any other
    // prediction would be rejected and the mask must steer the model.
    let g = Arc::new(augv_like(12, 6));
    let model = GcnModel::random(&g, Hyper::default(), &GcnModel::base_channels(), 8).unwrap();
    let mut terminals = vec![0u32, 8, 6, 4, 2, 11];
    let c = copath::Closure::compute(&g, &terminals);
    let mut t = 0.0;
    let mut windows = Vec::new();
    for (i, &node) in terminals.iter().enumerate().take(5).skip(1) {
        t += c.cost(i - 1, i);
        windows.push(serde_json::json!({"node": node, "open": t, "close": t}));
    }
    terminals.truncate(5);
    let text = serde_json::json!({
        "graph": copath::framework::formats::json::JsonGraph::from_graph(&g),
        "start": 0, "dest": 11,
        "constraints": [{"type": "time-windows", "windows": windows}]
    })
    .to_string();
    let inst = copath::Instance::from_json_str(&text, std::path::Path::new("tw")).unwrap();
    let p = Problem::new(&inst);
    let closure = copath::Closure::compute(p.graph(), &p.terminals());
    let order = predict_feasible_order(&model, &p, &closure, &mut Scratch::default())
        .expect("a feasible order exists and the mask finds it");
    let nodes: Vec<u32> = order.iter().map(|&i| p.mandatory()[i - 1]).collect();
    // Point windows at strictly increasing times force the order (the costs between
    // these AUGV nodes are positive).
    assert_eq!(nodes, vec![8, 6, 4, 2]);
    assert!(p.accepts_order(&closure, &order));
    // Through the pipeline the bounder's order is the incumbent: bnb starts from it.
    let dir = tempdir();
    let path = dir.path().join("m.safetensors");
    model.save(&path).unwrap();
    let bounder = GcnBounder::new(ModelFile::read(&path).unwrap());
    let bnb = registry()
        .build_strategy("bnb", &PluginOptions::new())
        .unwrap();
    let r = copath::solve(&inst, bnb.as_ref(), Some(&bounder), crate::common::LIMITS).unwrap();
    assert_eq!(r.status, Status::Optimal);
    assert!(close(r.stats.upper_bound.expect("priced"), r.cost.unwrap()));
}

#[test]
fn constraint_channels_reach_models_that_have_them() {
    let g = Arc::new(augv_like(12, 6));
    let mut channels = GcnModel::base_channels();
    channels.push("forbidden-nodes".into());
    let with = GcnModel::random(&g, Hyper::default(), &channels, 8).unwrap();
    let without = GcnModel::random(&g, Hyper::default(), &GcnModel::base_channels(), 8).unwrap();
    let inst_json = |forbidden: bool| {
        let mut cs = vec![serde_json::json!({"type": "mandatory", "nodes": [2, 4, 6]})];
        if forbidden {
            cs.push(serde_json::json!({"type": "forbidden-nodes", "nodes": [5, 7]}));
        }
        serde_json::json!({
            "graph": copath::framework::formats::json::JsonGraph::from_graph(&g),
            "start": 0, "dest": 11, "constraints": cs
        })
        .to_string()
    };
    let p_plain = Problem::new(
        &copath::Instance::from_json_str(&inst_json(false), std::path::Path::new("a")).unwrap(),
    );
    let p_forb = Problem::new(
        &copath::Instance::from_json_str(&inst_json(true), std::path::Path::new("b")).unwrap(),
    );
    let ch = copath::models::bounder::channels(&p_forb, p_forb.original());
    assert_eq!(ch.len(), 1);
    assert_eq!(ch[0].0, "forbidden-nodes");
    assert_eq!(ch[0].1.iter().filter(|&&v| v == 1.0).count(), 2);
    let mut s = Scratch::default();
    let set = (1u64 << 2) | (1 << 4) | (1 << 6);
    // The model with the channel sees it ...
    let a = with.logits(&mut s, 0, 11, set, &[vec![0.0; 12]]);
    let b = with.logits(&mut s, 0, 11, set, &[ch[0].1.clone()]);
    assert_ne!(a, b);
    // ... and a model without it predicts as if the constraint were absent.
    assert_eq!(
        predict_order(&without, &p_plain, &mut s),
        predict_order(&without, &p_forb, &mut s)
    );
}

#[test]
fn cli_refuses_missing_damaged_and_foreign_models() {
    let dir = tempdir();
    let g15 = augv_like(15, 1);
    let g16 = augv_like(16, 1);
    let instance = |g: &Graph| {
        serde_json::json!({
            "graph": copath::framework::formats::json::JsonGraph::from_graph(g),
            "start": 0, "dest": 3,
            "constraints": [{"type": "mandatory", "nodes": [5, 7, 9]}]
        })
    };
    let inst = crate::common::write_json(dir.path(), "i.json", &instance(&g15));
    let solve_gcn = |model: Option<&std::path::Path>| {
        let mut args = vec![
            "solve".to_string(),
            inst.display().to_string(),
            "--strategy".into(),
            "bnb".into(),
            "--bounder".into(),
            "gcn".into(),
        ];
        if let Some(m) = model {
            args.extend(["--model".to_string(), m.display().to_string()]);
        }
        copath(args)
    };
    // No model.
    solve_gcn(None)
        .assert_code(exit::BAD_INPUT)
        .assert_no_panic()
        .assert_stderr_has(&["model", "copath train"]);
    // Not a model.
    let junk = write(dir.path(), "junk.safetensors", b"not a model at all");
    solve_gcn(Some(&junk))
        .assert_code(exit::BAD_INPUT)
        .assert_no_panic()
        .assert_stderr_has(&["junk.safetensors", "not a copath GCN model"]);
    // A model of another graph.
    let other = GcnModel::random(&g16, Hyper::default(), &GcnModel::base_channels(), 1).unwrap();
    let path = dir.path().join("other.safetensors");
    other.save(&path).unwrap();
    solve_gcn(Some(&path))
        .assert_code(exit::BAD_INPUT)
        .assert_no_panic()
        .assert_stderr_has(&["trained for another graph"]);
    // The right one works, and the report says which bounder ran.
    let own = GcnModel::random(&g15, Hyper::default(), &GcnModel::base_channels(), 1).unwrap();
    let path = dir.path().join("own.safetensors");
    own.save(&path).unwrap();
    let run = solve_gcn(Some(&path));
    run.assert_code(exit::SOLVED);
    let r = run.report();
    assert_eq!(r["status"], "optimal");
    assert_eq!(r["bounder"], "gcn");
    assert!(r["stats"]["upper_bound"].as_f64().unwrap() + 1e-9 >= r["cost"].as_f64().unwrap());
}

/// `g` written as `g.json` in `dir`.
fn graph_file(dir: &std::path::Path, g: &Graph) -> std::path::PathBuf {
    crate::common::write_json(
        dir,
        "g.json",
        &serde_json::to_value(copath::framework::formats::json::JsonGraph::from_graph(g)).unwrap(),
    )
}

#[cfg(not(feature = "gcn"))]
#[test]
fn train_without_the_feature_says_how_to_get_it() {
    let dir = tempdir();
    let g = augv_like(8, 1);
    let graph = graph_file(dir.path(), &g);
    let out = dir.path().join("m.safetensors");
    copath([
        "train",
        "--graph",
        graph.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ])
    .assert_code(exit::BAD_INPUT)
    .assert_no_panic()
    .assert_stderr_has(&["gcn", "feature"]);
    assert!(!out.exists());
}

#[test]
fn train_has_a_default_time_limit() {
    let run = copath(["train", "--help"]);
    run.assert_code(exit::SOLVED);
    assert!(run.stdout.contains("[default: 3600]"), "{}", run.stdout);
}

#[cfg(feature = "gcn")]
mod training {
    use super::*;
    use copath::models::train::TchGcn;

    #[test]
    fn training_a_small_graph_beats_the_uniform_guess_and_bounds_validly() {
        let dir = tempdir();
        let g = Arc::new(augv_like(10, 1));
        let graph = graph_file(dir.path(), &g);
        let out = dir.path().join("m.safetensors");
        let run = copath([
            "train",
            "--graph",
            graph.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--states",
            "30000",
            "--epochs",
            "8",
            "--time-limit",
            "60",
            "--seed",
            "3",
            "--quiet",
        ]);
        run.assert_code(exit::SOLVED).assert_no_panic();
        let summary = run.report();
        let acc = summary["val_accuracy"].as_f64().unwrap();
        let base = summary["baseline_accuracy"].as_f64().unwrap();
        assert!(
            acc > base + 0.2,
            "validation accuracy {acc} vs uniform {base}"
        );
        let model = GcnModel::load(&out, &g).unwrap();
        assert_eq!(model.meta().training.origin, "train");
        assert!((model.meta().training.val_accuracy - acc).abs() < 1e-12);
        // The libtorch forward pass and the pure-Rust one agree on the trained weights.
        let reference = TchGcn::new(&model).unwrap();
        let mut s = Scratch::default();
        let mut rng = Rng::new(2);
        for _ in 0..20 {
            let (a, b) = (rng.below(10) as u32, rng.below(10) as u32);
            let m = copath_generate::random_mandatory(&g, a, b, 4, rng.next_u64());
            let set = m.iter().fold(0u64, |acc, &v| acc | 1 << v);
            let x = model.logits(&mut s, a, b, set, &[]);
            let y = reference.logits(a, b, set);
            for (p, q) in x.iter().zip(&y) {
                assert!((p - q).abs() <= 1e-3 * (1.0 + q.abs()), "{p} vs {q}");
            }
        }
        // Its bound is never below the optimum.
        let bounder = GcnBounder::new(ModelFile::read(&out).unwrap());
        let bnb = registry()
            .build_strategy("bnb", &PluginOptions::new())
            .unwrap();
        for k in [2usize, 4, 7] {
            let (a, b) = (rng.below(10) as u32, rng.below(10) as u32);
            let m = copath_generate::random_mandatory(&g, a, b, k, rng.next_u64());
            let inst = copath::mandatory_instance("t", Arc::clone(&g), a, b, m.clone()).unwrap();
            let r =
                copath::solve(&inst, bnb.as_ref(), Some(&bounder), crate::common::LIMITS).unwrap();
            assert!(r.stats.upper_bound.unwrap() + 1e-9 >= r.cost.unwrap());
            assert!(close(r.cost.unwrap(), optimum(&g, a, b, m)));
        }
    }

    /// `--data balanced`: `--max-mandatory` is taken as n − 2 on a small graph (with a
    /// note), every size is filled, the summary and the model file say which data.
    #[test]
    fn training_on_balanced_data_records_its_kind_and_sizes() {
        let dir = tempdir();
        let g = Arc::new(augv_like(10, 1));
        let graph = graph_file(dir.path(), &g);
        let out = dir.path().join("m.safetensors");
        let run = copath([
            "train",
            "--graph",
            graph.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--data",
            "balanced",
            "--samples",
            "20000",
            "--epochs",
            "6",
            "--time-limit",
            "60",
            "--seed",
            "3",
            "--quiet",
        ]);
        run.assert_code(exit::SOLVED)
            .assert_no_panic()
            .assert_stderr_has(&["--max-mandatory 20", "using 8"]);
        let summary = run.report();
        assert_eq!(summary["data"], "balanced");
        assert_eq!(summary["max_mandatory"], 8);
        assert_eq!(summary["samples"], 20_000);
        let sizes: Vec<u64> = serde_json::from_value(summary["samples_by_size"].clone()).unwrap();
        assert_eq!(sizes.len(), 9, "{sizes:?}");
        assert!(sizes[1..].iter().all(|&c| c > 2000), "{sizes:?}");
        let acc = summary["val_accuracy"].as_f64().unwrap();
        let base = summary["baseline_accuracy"].as_f64().unwrap();
        assert!(
            acc > base + 0.2,
            "validation accuracy {acc} vs uniform {base}"
        );
        let model = GcnModel::load(&out, &g).unwrap();
        let t = &model.meta().training;
        assert_eq!((t.data.as_str(), t.max_mandatory), ("balanced", 8));
        assert_eq!(t.samples_by_size.iter().sum::<usize>(), 20_000);
        assert_eq!(
            t.samples_by_size
                .iter()
                .map(|&c| c as u64)
                .collect::<Vec<_>>(),
            sizes
        );
        // Its bound is valid.
        let bounder = GcnBounder::new(ModelFile::read(&out).unwrap());
        let bnb = registry()
            .build_strategy("bnb", &PluginOptions::new())
            .unwrap();
        let mut rng = Rng::new(4);
        for k in [3usize, 8] {
            let (a, b) = (rng.below(10) as u32, rng.below(10) as u32);
            let m = copath_generate::random_mandatory(&g, a, b, k, rng.next_u64());
            let inst = copath::mandatory_instance("t", Arc::clone(&g), a, b, m.clone()).unwrap();
            let r =
                copath::solve(&inst, bnb.as_ref(), Some(&bounder), crate::common::LIMITS).unwrap();
            assert!(r.stats.upper_bound.unwrap() + 1e-9 >= r.cost.unwrap());
            assert!(close(r.cost.unwrap(), optimum(&g, a, b, m)));
        }
    }

    #[test]
    fn bad_data_options_are_refused() {
        let dir = tempdir();
        let g = augv_like(10, 1);
        let graph = graph_file(dir.path(), &g);
        let out = dir.path().join("m.safetensors");
        let base = [
            "train",
            "--graph",
            graph.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ];
        for (extra, says) in [
            (
                &["--data", "balanced", "--max-mandatory", "21"][..],
                &["--max-mandatory 21", "1..=20"][..],
            ),
            (
                &["--data", "balanced", "--max-mandatory", "0"],
                &["--max-mandatory 0"],
            ),
            (&["--data", "balanced", "--samples", "0"], &["--samples"]),
            (
                &["--max-mandatory", "5"],
                &["--max-mandatory", "--data balanced"],
            ),
            (
                &["--data", "paper", "--samples", "100"],
                &["--samples", "--data balanced"],
            ),
            (&["--data", "exact"], &["exact", "paper", "balanced"]),
        ] {
            let args: Vec<&str> = base.iter().chain(extra).copied().collect();
            copath(args)
                .assert_code(exit::USAGE)
                .assert_no_panic()
                .assert_stderr_has(says);
            assert!(!out.exists());
        }
    }

    /// SIGINT or SIGTERM during training stops it with the best checkpoint written,
    /// said on stderr, and exit 130.
    #[test]
    fn an_interrupted_training_writes_its_best_checkpoint() {
        use std::io::BufRead as _;
        for signal in ["INT", "TERM"] {
            let dir = tempdir();
            let g = Arc::new(augv_like(10, 1));
            let graph = graph_file(dir.path(), &g);
            let out = dir.path().join("m.safetensors");
            // Far more epochs than the test waits for; the time limit is the safety net.
            let mut child = std::process::Command::new(crate::common::copath_bin())
                .args(["train", "--graph"])
                .arg(&graph)
                .arg("--out")
                .arg(&out)
                .args([
                    "--states",
                    "20000",
                    "--epochs",
                    "100000",
                    "--time-limit",
                    "120",
                ])
                .stdout(std::process::Stdio::piped())
                .stderr(std::process::Stdio::piped())
                .spawn()
                .unwrap();
            let mut stderr = std::io::BufReader::new(child.stderr.take().unwrap());
            let mut seen = String::new();
            // The first validation line: training runs, a checkpoint exists.
            loop {
                let mut line = String::new();
                assert!(
                    stderr.read_line(&mut line).unwrap() > 0,
                    "train ended before its first epoch line: {seen}"
                );
                seen.push_str(&line);
                if line.starts_with("epoch") {
                    break;
                }
            }
            let killed = std::process::Command::new("kill")
                .args([&format!("-{signal}"), &child.id().to_string()])
                .status()
                .unwrap();
            assert!(killed.success());
            let mut rest = String::new();
            std::io::Read::read_to_string(&mut stderr, &mut rest).unwrap();
            seen.push_str(&rest);
            let run = child.wait_with_output().unwrap();
            assert_eq!(run.status.code(), Some(130), "SIG{signal}: {seen}");
            assert!(seen.contains("wrote the best checkpoint"), "{seen}");
            assert!(seen.contains(out.to_str().unwrap()), "{seen}");
            let summary: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
            assert_eq!(summary["interrupted"], true);
            assert_eq!(summary["timed_out"], false);
            let model = GcnModel::load(&out, &g).unwrap();
            assert!(
                (model.meta().training.val_accuracy - summary["val_accuracy"].as_f64().unwrap())
                    .abs()
                    < 1e-12
            );
        }
    }
}

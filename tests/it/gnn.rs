//! The general model (`gnn`): its balanced samples against `dp`, the shipped model
//! file, the bounder's orders on unseen graphs (never below the optimum, precedence
//! respected, a directed real map), bad models and options, and — with feature
//! `gcn` — training through the CLI.

use std::sync::Arc;

use copath::models::gnn::data::{GnnDataConfig, generate};
use copath::models::gnn::{GnnBounder, GnnHyper, GnnModel};
use copath::{Graph, PluginOptions, Status};
use copath_generate::{Rng, geometric, random_mandatory, road_like};

use crate::common::{
    close, copath, dp_optimum as solve_dp, exit, registry, shortest, tempdir, write, write_json,
};

/// A directed road-like graph: some streets one-way.
fn one_way(n: usize, seed: u64) -> Graph {
    copath_generate::one_way(&road_like(n, seed), 0.2, seed)
}

#[test]
fn balanced_samples_are_optimal_by_dp_with_every_tie() {
    let graphs = [Arc::new(geometric(120, 4, 5)), Arc::new(one_way(150, 2))];
    let refs: Vec<&Graph> = graphs.iter().map(AsRef::as_ref).collect();
    let data = generate(
        &refs,
        &GnnDataConfig {
            samples: 4000,
            max_mandatory: 7,
            per_episode: 100,
            seed: 11,
            ..GnnDataConfig::default()
        },
    )
    .unwrap();
    let hist = data.size_histogram();
    assert_eq!(hist.len(), 8, "{hist:?}");
    let mut rng = Rng::new(3);
    let mut ties_seen = 0;
    for _ in 0..60 {
        let s = data.samples[rng.below(data.samples.len())];
        let ep = &data.episodes[s.episode as usize];
        let g = &graphs[ep.graph];
        let node = |t: usize| ep.nodes[t];
        let set: Vec<usize> = (0..ep.pool()).filter(|&q| s.set >> q & 1 == 1).collect();
        let (from, dest) = (node(s.current as usize), node(ep.len() - 1));
        let mandatory: Vec<u32> = set.iter().map(|&q| node(q + 1)).collect();
        let opt = solve_dp(g, from, dest, mandatory.clone());
        assert!(close(opt, s.cost), "dp {opt} vs sample {}", s.cost);
        // A label is right exactly when going there first is optimal.
        for &q in &set {
            let first = node(q + 1);
            let rest: Vec<u32> = mandatory.iter().copied().filter(|&v| v != first).collect();
            let via = shortest(g, from, first)
                + if rest.is_empty() {
                    shortest(g, first, dest)
                } else {
                    solve_dp(g, first, dest, rest)
                };
            let tied = s.ties >> q & 1 == 1;
            assert_eq!(close(via, opt), tied, "first {first}: {via} vs {opt}");
        }
        ties_seen += usize::from(s.ties.count_ones() > 1);
    }
    // The closure has ties (a shortest path through another mandatory node).
    assert!(ties_seen > 0);
}

#[test]
fn the_shipped_model_is_a_trained_general_model() {
    let b = GnnBounder::shipped().unwrap();
    let meta = b.model().meta();
    assert!(meta.graph_agnostic);
    assert_eq!(meta.training.origin, "train");
    assert!(meta.training.graphs.len() >= 5);
    assert!(meta.training.val_accuracy > meta.training.baseline_accuracy + 0.3);
    // Its summary is committed beside it and tells the same story.
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/models/general.train.json"
        ))
        .unwrap(),
    )
    .unwrap();
    assert!(close(
        summary["val_accuracy"].as_f64().unwrap(),
        meta.training.val_accuracy
    ));
}

#[test]
fn gnn_bounds_are_never_below_the_optimum_on_unseen_graphs() {
    let bnb = registry()
        .build_strategy("bnb", &PluginOptions::new())
        .unwrap();
    let greedy = GnnBounder::shipped().unwrap();
    let beam = greedy.clone().with_beam(4);
    let mut rng = Rng::new(21);
    for (g, k) in [
        (Arc::new(road_like(800, 77)), 9usize),
        (Arc::new(one_way(600, 78)), 7),
        (Arc::new(geometric(500, 4, 79)), 12),
    ] {
        let n = g.node_count();
        let s = rng.below(n) as u32;
        // On the one-way graph, only nodes on a round trip from s make a feasible
        // instance.
        let mut ok: Vec<u32> = (0..n as u32)
            .filter(|&v| v != s && shortest(&g, s, v).is_finite() && shortest(&g, v, s).is_finite())
            .collect();
        rng.shuffle(&mut ok);
        let (d, m) = (ok[0], ok[1..=k].to_vec());
        let inst = copath::mandatory_instance("t", Arc::clone(&g), s, d, m.clone()).unwrap();
        let opt = solve_dp(&g, s, d, m);
        for b in [&greedy, &beam] {
            let r = copath::solve(&inst, bnb.as_ref(), Some(b), crate::common::LIMITS).unwrap();
            assert_eq!(r.status, Status::Optimal);
            assert!(close(r.cost.unwrap(), opt));
            let ub = r.stats.upper_bound.unwrap();
            assert!(ub + 1e-9 >= opt, "bound {ub} below the optimum {opt}");
        }
    }
}

#[test]
fn gnn_through_the_cli_respects_precedence_and_reads_options() {
    let dir = tempdir();
    let g = road_like(300, 5);
    let instance = serde_json::json!({
        "graph": copath::framework::formats::json::JsonGraph::from_graph(&g),
        "start": 0, "dest": 299,
        "constraints": [
            {"type": "mandatory", "nodes": [10, 50, 120, 200, 250, 280]},
            {"type": "precedence", "pairs": [[280, 10], [250, 50]]}
        ]
    });
    let inst = write_json(dir.path(), "i.json", &instance);
    let solve = |extra: &[&str]| {
        let mut args = vec![
            "solve",
            inst.to_str().unwrap(),
            "--strategy",
            "bnb",
            "--bounder",
            "gnn",
        ];
        args.extend_from_slice(extra);
        copath(args)
    };
    let run = solve(&[]);
    run.assert_code(exit::SOLVED).assert_no_panic();
    let r = run.report();
    assert_eq!(r["status"], "optimal");
    assert_eq!(r["bounder"], "gnn");
    let ub = r["stats"]["upper_bound"].as_f64().unwrap();
    assert!(ub + 1e-9 >= r["cost"].as_f64().unwrap());
    let beam = solve(&["--option", "beam=6"]);
    beam.assert_code(exit::SOLVED);
    assert!(close(
        beam.report()["cost"].as_f64().unwrap(),
        r["cost"].as_f64().unwrap()
    ));
    // Bad options and models: clear errors, no panic.
    solve(&["--option", "beam=0"])
        .assert_code(exit::BAD_INPUT)
        .assert_no_panic()
        .assert_stderr_has(&["beam"]);
    let junk = write(dir.path(), "junk.safetensors", b"not a model");
    solve(&["--model", junk.to_str().unwrap()])
        .assert_code(exit::BAD_INPUT)
        .assert_no_panic()
        .assert_stderr_has(&["junk.safetensors", "not a copath general model"]);
    // A per-graph GCN is not a general model, and the message says what to do.
    let gcn = copath::models::GcnModel::random(
        &copath_generate::augv_like(12, 1),
        copath::models::Hyper::default(),
        &copath::models::GcnModel::base_channels(),
        1,
    )
    .unwrap();
    let gcn_path = dir.path().join("gcn.safetensors");
    gcn.save(&gcn_path).unwrap();
    solve(&["--model", gcn_path.to_str().unwrap()])
        .assert_code(exit::BAD_INPUT)
        .assert_no_panic()
        .assert_stderr_has(&["--bounder gcn"]);
    // A general model file of one's own is used.
    let own = GnnModel::random(
        GnnHyper {
            hidden: 8,
            layers: 1,
            ..GnnHyper::default()
        },
        4,
    );
    let own_path = dir.path().join("own.safetensors");
    own.save(&own_path).unwrap();
    solve(&["--model", own_path.to_str().unwrap()]).assert_code(exit::SOLVED);
}

#[test]
fn gnn_orders_respect_precedence() {
    use copath::models::gnn::bounder::beam_order;
    let g = Arc::new(road_like(400, 9));
    let model = GnnModel::random(GnnHyper::default(), 2);
    let mut rng = Rng::new(4);
    for width in [1usize, 3] {
        let m = random_mandatory(&g, 0, 399, 8, rng.next_u64());
        let pairs: Vec<[u32; 2]> = vec![[m[7], m[0]], [m[5], m[1]], [m[1], m[2]]];
        let v = serde_json::json!({
            "graph": copath::framework::formats::json::JsonGraph::from_graph(&g),
            "start": 0, "dest": 399,
            "constraints": [
                {"type": "mandatory", "nodes": m},
                {"type": "precedence", "pairs": pairs}
            ]
        });
        let inst = copath::Instance::from_json_str(&v.to_string(), std::path::Path::new("p.json"))
            .unwrap();
        let problem = copath::Problem::new(&inst);
        let closure = copath::Closure::compute(&g, &problem.terminals());
        let order = beam_order(
            &model,
            &problem,
            &closure,
            width,
            &copath::LimitClock::unlimited(),
        )
        .unwrap();
        let pos = |v: u32| {
            let t = 1 + problem.mandatory().iter().position(|&x| x == v).unwrap();
            order.iter().position(|&o| o == t).unwrap()
        };
        for [a, b] in pairs {
            assert!(pos(a) < pos(b), "{a} before {b} in {order:?}");
        }
    }
}

/// A large instance: the model's passes cost O(n² · hidden) each, and the bounder
/// reads the solve's clock between steps, so a beam over 300 terminals (minutes of
/// work) gives up at the limit instead of overrunning it.
#[test]
fn the_gnn_bound_stops_at_the_solve_time_limit() {
    let g = Arc::new(road_like(4000, 31));
    let m = random_mandatory(&g, 0, 3999, 300, 5);
    let inst = copath::mandatory_instance("big", Arc::clone(&g), 0, 3999, m).unwrap();
    let bnb = registry()
        .build_strategy("bnb", &PluginOptions::new())
        .unwrap();
    let beam = GnnBounder::shipped().unwrap().with_beam(8);
    let limits = copath::Limits {
        time: Some(std::time::Duration::from_millis(800)),
        ..copath::Limits::NONE
    };
    let t0 = std::time::Instant::now();
    let r = copath::solve(&inst, bnb.as_ref(), Some(&beam), limits).unwrap();
    // Generous: without the clock the beam alone takes minutes on this machine.
    assert!(t0.elapsed().as_secs() < 30, "{:?}", t0.elapsed());
    assert_ne!(r.status, Status::Optimal);
}

#[cfg(feature = "gcn")]
mod training {
    use super::*;

    #[test]
    fn train_arch_gnn_writes_a_general_model_the_bounder_uses() {
        let dir = tempdir();
        let mut args = vec!["train".to_string(), "--arch".into(), "gnn".into()];
        for (i, g) in [road_like(300, 1), geometric(200, 4, 2)].iter().enumerate() {
            let p = write_json(
                dir.path(),
                &format!("g{i}.json"),
                &serde_json::to_value(copath::framework::formats::json::JsonGraph::from_graph(g))
                    .unwrap(),
            );
            args.extend(["--graph".into(), p.display().to_string()]);
        }
        let out = dir.path().join("general.safetensors");
        args.extend(
            [
                "--out",
                out.to_str().unwrap(),
                "--samples",
                "6000",
                "--max-mandatory",
                "6",
                "--hidden",
                "16",
                "--layers",
                "2",
                "--epochs",
                "3",
                "--time-limit",
                "90",
                "--seed",
                "2",
                "--quiet",
            ]
            .map(String::from),
        );
        let run = copath(&args);
        run.assert_code(exit::SOLVED).assert_no_panic();
        let summary = run.report();
        let acc = summary["val_accuracy"].as_f64().unwrap();
        let base = summary["baseline_accuracy"].as_f64().unwrap();
        assert!(acc > base + 0.1, "validation {acc} vs uniform {base}");
        assert_eq!(summary["samples_by_size"].as_array().unwrap().len(), 7);
        let model = GnnModel::read(&out).unwrap();
        // The two graphs and, by default, a one-way copy of each.
        let graphs = &model.meta().training.graphs;
        assert_eq!(graphs.len(), 4);
        assert_eq!(graphs.iter().filter(|g| g.directed).count(), 2);
        assert!(graphs[2].name.contains("one-way"), "{graphs:?}");
        assert!(model.meta().graph_agnostic);
        // The gcn is for one graph: two are refused before any work.
        let mut two = args.clone();
        two[2] = "gcn".into();
        copath(&two)
            .assert_code(exit::USAGE)
            .assert_stderr_has(&["--arch gnn"]);
    }
}

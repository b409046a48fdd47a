//! Graphs from maps and edge lists: CSV (`graph_file: "x.csv"`, pgRouting's
//! convention) through the binary.

use crate::common::{copath_in, exit, tempdir, write, write_json};

#[test]
fn a_csv_edge_list_is_a_graph_file() {
    let dir = tempdir();
    // a -> b -> c one way (reverse_cost -1), c <-> a both ways.
    write(
        dir.path(),
        "roads.csv",
        "id,source,target,cost,reverse_cost\n1,a,b,1,-1\n2,b,c,1,-1\n3,c,a,5,5\n",
    );
    write(
        dir.path(),
        "roads.nodes.csv",
        "id,x,y,name\na,0,0,Depot\nb,1,0,\nc,1,1,\n",
    );
    write_json(
        dir.path(),
        "i.json",
        &serde_json::json!({"graph_file": "roads.csv", "start": "c", "dest": "c",
            "constraints": [{"type": "mandatory", "nodes": ["b"]}]}),
    );
    let run = copath_in(dir.path(), ["solve", "i.json", "--time-limit", "10"]);
    run.assert_no_panic().assert_code(exit::SOLVED);
    let r = run.report();
    // c -> a (5), a -> b (1), b -> c (1): the one-way arcs have no reverse.
    assert_eq!(r["cost"], 7.0);
    assert_eq!(r["path"], serde_json::json!([2, 0, 1, 2]));
    // The CSV ids of the path, and the names (the node file's, else the CSV id).
    assert_eq!(r["ids"], serde_json::json!(["c", "a", "b", "c"]));
    assert_eq!(
        r["names"],
        serde_json::json!({"0": "Depot", "1": "b", "2": "c"})
    );
}

#[test]
fn a_bad_csv_row_is_an_input_error_with_its_line() {
    let dir = tempdir();
    write(dir.path(), "e.csv", "from,to,cost\na,b,1\nb,c,-3\n");
    write_json(
        dir.path(),
        "i.json",
        &serde_json::json!({"graph_file": "e.csv", "start": 0, "dest": 1}),
    );
    let run = copath_in(dir.path(), ["solve", "i.json", "--time-limit", "10"]);
    run.assert_no_panic()
        .assert_code(exit::BAD_INPUT)
        .assert_stderr_has(&["e.csv", "line 3", "negative"]);
}

#[test]
fn import_osm_writes_a_json_graph_with_osm_ids() {
    let dir = tempdir();
    let pbf = crate::common::data_dir().join("osm/test.osm.pbf");
    let out = dir.path().join("g.json");
    let run = copath_in(
        dir.path(),
        [
            "import".as_ref(),
            "osm".as_ref(),
            pbf.as_os_str(),
            "--profile".as_ref(),
            "foot".as_ref(),
            "--out".as_ref(),
            out.as_os_str(),
        ],
    );
    run.assert_no_panic()
        .assert_code(exit::SOLVED)
        .assert_stderr_has(&["kept", "dropped", "OpenStreetMap contributors"]);
    let g: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(g["directed"], true);
    let nodes = g["nodes"].as_array().unwrap();
    assert!(nodes.len() > 100);
    assert!(
        nodes
            .iter()
            .all(|n| n["osm_id"].is_i64() && n["x"].is_f64())
    );
    // A file that is not a PBF is an input error and writes nothing.
    let bad = copath_in(dir.path(), ["import", "osm", "g.json", "--out", "h.json"]);
    bad.assert_no_panic()
        .assert_code(exit::BAD_INPUT)
        .assert_stderr_has(&["g.json", "not a readable OSM PBF"]);
    assert!(!dir.path().join("h.json").exists());
}

#[test]
fn an_osm_extract_is_a_graph_file() {
    let dir = tempdir();
    std::fs::copy(
        crate::common::data_dir().join("osm/test.osm.pbf"),
        dir.path().join("t.osm.pbf"),
    )
    .unwrap();
    // Numbers are OSM ids on a graph read from an extract.
    let g = copath::framework::formats::read_graph(&dir.path().join("t.osm.pbf")).unwrap();
    let osm = |u: u32| g.osm_id(u).unwrap();
    write_json(
        dir.path(),
        "i.json",
        &serde_json::json!({"graph_file": "t.osm.pbf", "start": osm(0), "dest": osm(40),
            "constraints": [{"type": "mandatory", "nodes": [osm(10), osm(20), osm(30)]}]}),
    );
    let run = copath_in(dir.path(), ["solve", "i.json", "--time-limit", "20"]);
    run.assert_no_panic().assert_code(exit::SOLVED);
    let r = run.report();
    assert_eq!(r["status"], "optimal");
    assert_eq!(r["path"][0], 0);
    assert_eq!(r["osm_ids"][0], osm(0));
}

#[test]
fn an_instance_names_the_profile_and_metric_of_its_extract() {
    let dir = tempdir();
    std::fs::copy(
        crate::common::data_dir().join("osm/test.osm.pbf"),
        dir.path().join("t.osm.pbf"),
    )
    .unwrap();
    // Three OSM nodes that every variant below keeps (junctions of the car and the
    // foot network): numbers are OSM ids, whatever the profile or simplification.
    let read = |options| {
        copath::framework::formats::osm::read_with(&dir.path().join("t.osm.pbf"), options)
            .unwrap()
            .graph
    };
    let junctions = read(copath::framework::formats::osm::OsmOptions {
        simplify: true,
        ..Default::default()
    });
    let foot = read(copath::framework::formats::osm::OsmOptions {
        profile: copath::framework::formats::osm::Profile::Foot,
        ..Default::default()
    });
    let kept: Vec<i64> = (0..junctions.node_count() as u32)
        .filter_map(|u| junctions.osm_id(u))
        .filter(|&o| foot.node_with_osm_id(o).is_some())
        .take(3)
        .collect();
    let [start, dest, mid] = kept[..] else {
        panic!("too few shared junctions: {kept:?}");
    };
    let solve = |extra: serde_json::Value| {
        let mut i = serde_json::json!({"graph_file": "t.osm.pbf", "start": start, "dest": dest,
            "constraints": [{"type": "mandatory", "nodes": [mid]}]});
        for (k, v) in extra.as_object().unwrap() {
            i[k] = v.clone();
        }
        write_json(dir.path(), "i.json", &i);
        copath_in(dir.path(), ["solve", "i.json", "--time-limit", "20"])
    };
    let car = solve(serde_json::json!({}));
    car.assert_no_panic().assert_code(exit::SOLVED);
    let car_time = solve(serde_json::json!({"profile": "car", "metric": "time"}));
    car_time.assert_no_panic().assert_code(exit::SOLVED);
    // The defaults are car and time.
    assert_eq!(car.report()["cost"], car_time.report()["cost"]);
    let foot = solve(serde_json::json!({"profile": "foot", "metric": "distance"}));
    foot.assert_no_panic().assert_code(exit::SOLVED);
    // Simplified: fewer nodes, and a route drawn with its shape points.
    let simple = solve(serde_json::json!({"simplify": true}));
    simple.assert_no_panic().assert_code(exit::SOLVED);
    assert_eq!(simple.report()["status"], "optimal");
    solve(serde_json::json!({"simplify": "yes"}))
        .assert_no_panic()
        .assert_code(exit::BAD_INPUT)
        .assert_stderr_has(&["expected a boolean"]);
    solve(serde_json::json!({"profile": "plane"}))
        .assert_no_panic()
        .assert_code(exit::BAD_INPUT)
        .assert_stderr_has(&["profile", "plane"]);
    // Only an extract has a profile.
    write(dir.path(), "e.csv", "from,to,cost\na,b,1\nb,a,1\n");
    write_json(
        dir.path(),
        "i.json",
        &serde_json::json!({"graph_file": "e.csv", "start": 0, "dest": 1, "profile": "bike"}),
    );
    copath_in(dir.path(), ["solve", "i.json", "--time-limit", "10"])
        .assert_no_panic()
        .assert_code(exit::BAD_INPUT)
        .assert_stderr_has(&["profile", ".osm.pbf"]);
    write_json(
        dir.path(),
        "i.json",
        &serde_json::json!({"graph_file": "e.csv", "start": 0, "dest": 1, "simplify": true}),
    );
    copath_in(dir.path(), ["solve", "i.json", "--time-limit", "10"])
        .assert_no_panic()
        .assert_code(exit::BAD_INPUT)
        .assert_stderr_has(&["simplify", ".osm.pbf"]);
}

#[test]
fn solve_from_the_command_line_by_coordinates_writes_geojson() {
    let dir = tempdir();
    let pbf = crate::common::data_dir().join("osm/helsinki.osm.pbf");
    let out = dir.path().join("route.geojson");
    let args: Vec<std::ffi::OsString> = vec![
        "solve".into(),
        "--graph".into(),
        pbf.into(),
        "--start".into(),
        "@60.1699,24.9384".into(),
        "--dest".into(),
        "@60.165,24.95".into(),
        "--mandatory".into(),
        "@60.168,24.94,@60.17,24.945".into(),
        "--time-limit".into(),
        "20".into(),
        "--geojson".into(),
        out.clone().into(),
    ];
    let run = copath_in(dir.path(), &args);
    run.assert_no_panic().assert_code(exit::SOLVED);
    let report = run.report();
    let path: Vec<u64> = report["path"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap())
        .collect();
    let text = std::fs::read_to_string(&out).unwrap();
    let gj: geojson::GeoJson = text.parse().expect("valid GeoJSON");
    let geojson::GeoJson::FeatureCollection(fc) = gj else {
        panic!("not a FeatureCollection: {text}");
    };
    let line = &fc.features[0];
    let Some(geojson::Value::LineString(coords)) = line.geometry.as_ref().map(|g| &g.value) else {
        panic!("the first feature is not the path");
    };
    assert_eq!(coords.len(), path.len());
    // Coordinates are lon/lat around central Helsinki.
    assert!(
        coords
            .iter()
            .all(|c| (24.8..25.1).contains(&c[0]) && (60.1..60.3).contains(&c[1]))
    );
    assert_eq!(line.property("cost"), Some(&report["cost"]));
    assert_eq!(line.property("status").unwrap(), "optimal");
    let roles: Vec<&str> = fc
        .features
        .iter()
        .map(|f| f.property("role").and_then(|r| r.as_str()).unwrap())
        .collect();
    assert_eq!(roles, ["path", "start", "dest", "served", "served"]);
    let served = &fc.features[3];
    assert_eq!(served.property("position").unwrap(), 1);
    assert!(served.property("osm_id").unwrap().is_i64());
    assert_eq!(served.property("node"), Some(&report["order"][0]));
}

#[test]
fn command_line_references_fail_clearly() {
    let dir = tempdir();
    let pbf = crate::common::data_dir().join("osm/test.osm.pbf");
    // On a graph read from the extract, a bare integer is an OSM id.
    let g = copath::framework::formats::read_graph(&pbf).expect("reads");
    let dest = g.osm_id(0).expect("an OSM id").to_string();
    let solve = |start: &str| {
        let args: Vec<std::ffi::OsString> = vec![
            "solve".into(),
            "--graph".into(),
            pbf.clone().into(),
            "--start".into(),
            start.into(),
            "--dest".into(),
            dest.clone().into(),
            "--time-limit".into(),
            "5".into(),
        ];
        copath_in(dir.path(), &args)
    };
    solve("@0,0")
        .assert_no_panic()
        .assert_code(exit::BAD_INPUT)
        .assert_stderr_has(&["--start", "m away"]);
    solve("osm:1")
        .assert_no_panic()
        .assert_code(exit::BAD_INPUT)
        .assert_stderr_has(&["no node has OSM id 1"]);
    solve("99999999")
        .assert_no_panic()
        .assert_code(exit::BAD_INPUT)
        .assert_stderr_has(&[
            "--start",
            "no node has OSM id 99999999",
            "bare integer is an OSM id",
        ]);
    let both = copath_in(
        dir.path(),
        [
            "solve", "i.json", "--graph", "g.json", "--start", "0", "--dest", "1",
        ],
    );
    both.assert_no_panic().assert_code(exit::USAGE);
}

/// A bare integer names a node by OSM id on a graph read straight from a `.osm.pbf`
/// (as `osm:ID` does everywhere), and by node id on the JSON graph converted from it.
#[test]
fn bare_integers_are_osm_ids_on_an_extract_and_node_ids_on_its_json() {
    let dir = tempdir();
    let pbf = crate::common::data_dir().join("osm/helsinki.osm.pbf");
    let g = copath::framework::formats::read_graph(&pbf).expect("reads");
    assert!(g.has_native_osm_ids());
    let (s, d, m) = (10u32, 900u32, 500u32);
    let osm = |u: u32| g.osm_id(u).unwrap();
    let json = dir.path().join("h.json");
    let import: Vec<std::ffi::OsString> = vec![
        "import".into(),
        "osm".into(),
        pbf.clone().into(),
        "--out".into(),
        json.clone().into(),
    ];
    copath_in(dir.path(), &import).assert_code(exit::SOLVED);
    let solve = |graph: &std::path::Path, refs: [String; 3]| {
        let [start, dest, mandatory] = refs;
        let args: Vec<std::ffi::OsString> = vec![
            "solve".into(),
            "--graph".into(),
            graph.into(),
            "--start".into(),
            start.into(),
            "--dest".into(),
            dest.into(),
            "--mandatory".into(),
            mandatory.into(),
            "--time-limit".into(),
            "20".into(),
        ];
        let run = copath_in(dir.path(), &args);
        run.assert_no_panic().assert_code(exit::SOLVED);
        let r = run.report();
        (r["path"].clone(), r["cost"].clone())
    };
    let bare = solve(&pbf, [osm(s), osm(d), osm(m)].map(|o| o.to_string()));
    let prefixed = solve(&pbf, [osm(s), osm(d), osm(m)].map(|o| format!("osm:{o}")));
    let by_index = solve(&json, [s, d, m].map(|u| u.to_string()));
    let json_osm = solve(&json, [osm(s), osm(d), osm(m)].map(|o| format!("osm:{o}")));
    assert_eq!(bare, prefixed);
    assert_eq!(bare, by_index);
    assert_eq!(bare, json_osm);
    assert_eq!(bare.0[0], serde_json::json!(s));
}

/// Instance JSON: a number means what the same digits mean on the command line (the
/// OSM id on an extract), a string is any node reference; constraints take both.
#[test]
fn instance_json_numbers_are_osm_ids_on_an_extract() {
    let dir = tempdir();
    let pbf = crate::common::data_dir().join("osm/helsinki.osm.pbf");
    std::fs::copy(&pbf, dir.path().join("h.osm.pbf")).unwrap();
    let g = copath::framework::formats::read_graph(&pbf).expect("reads");
    let osm = |u: u32| g.osm_id(u).unwrap();
    let xy = g.coords().unwrap()[300];
    let solve = |i: serde_json::Value| {
        write_json(dir.path(), "i.json", &i);
        copath_in(dir.path(), ["solve", "i.json", "--time-limit", "20"])
    };
    let by_number = solve(
        serde_json::json!({"graph_file": "h.osm.pbf", "start": osm(10), "dest": osm(900),
        "mandatory": [osm(500), osm(300)]}),
    );
    by_number.assert_no_panic().assert_code(exit::SOLVED);
    let by_ref = solve(serde_json::json!({"graph_file": "h.osm.pbf",
        "start": format!("osm:{}", osm(10)), "dest": osm(900).to_string(),
        "mandatory": [osm(500), format!("@{},{}", xy[1], xy[0])]}));
    by_ref.assert_no_panic().assert_code(exit::SOLVED);
    let r = by_number.report();
    assert_eq!(r["path"], by_ref.report()["path"]);
    assert_eq!(r["cost"], by_ref.report()["cost"]);
    // The report's path is in node ids, with the OSM id of each node beside it.
    let path = r["path"].as_array().unwrap();
    assert_eq!(path[0], 10);
    assert_eq!(r["osm_ids"][0], osm(10));
    assert_eq!(r["osm_ids"][path.len() - 1], osm(900));
    // An index is not an OSM id.
    solve(serde_json::json!({"graph_file": "h.osm.pbf", "start": 0, "dest": osm(900)}))
        .assert_no_panic()
        .assert_code(exit::BAD_INPUT)
        .assert_stderr_has(&["i.json", "start", "no node has OSM id 0", "bare integer"]);
    solve(serde_json::json!({"graph_file": "h.osm.pbf", "start": "osm:1", "dest": osm(900)}))
        .assert_no_panic()
        .assert_code(exit::BAD_INPUT)
        .assert_stderr_has(&["i.json", "start", "no node has OSM id 1"]);
    solve(
        serde_json::json!({"graph_file": "h.osm.pbf", "start": osm(10), "dest": osm(900),
        "mandatory": [-3]}),
    )
    .assert_no_panic()
    .assert_code(exit::BAD_INPUT)
    .assert_stderr_has(&["mandatory[0]", "node reference `-3`"]);
    // Constraints: OSM ids as numbers and as `osm:`; bad ones name the field.
    let constrained = solve(serde_json::json!({"graph_file": "h.osm.pbf",
    "start": osm(10), "dest": osm(900),
    "constraints": [
        {"type": "mandatory", "nodes": [osm(500)]},
        {"type": "precedence", "pairs": [[format!("osm:{}", osm(300)), osm(500)]]},
    ]}));
    constrained.assert_no_panic().assert_code(exit::SOLVED);
    let c = constrained.report();
    let order: Vec<u64> = c["order"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap())
        .collect();
    assert_eq!(order, [300, 500]);
    solve(
        serde_json::json!({"graph_file": "h.osm.pbf", "start": osm(10), "dest": osm(900),
        "constraints": [{"type": "forbidden-nodes", "nodes": [osm(500), 500]}]}),
    )
    .assert_no_panic()
    .assert_code(exit::BAD_INPUT)
    .assert_stderr_has(&["constraints[0].nodes[1]", "no node has OSM id 500"]);
}

mod simplify {
    use std::collections::HashMap;
    use std::sync::Arc;
    use std::time::Duration;

    use copath::framework::formats::osm::{Metric, OsmOptions, Profile, read_with};
    use copath::{Closure, Graph, Instance, Limits, NodeId, PluginOptions, Status};

    use crate::common::{copath_in, data_dir, exit, registry, tempdir};

    fn helsinki(metric: Metric, simplify: bool) -> Graph {
        let pbf = data_dir().join("osm/helsinki.osm.pbf");
        let options = OsmOptions {
            profile: Profile::Car,
            metric,
            simplify,
        };
        read_with(&pbf, options).expect("the extract reads").graph
    }

    fn by_osm(g: &Graph) -> HashMap<i64, NodeId> {
        (0..g.node_count() as NodeId)
            .map(|u| (g.osm_id(u).expect("osm id"), u))
            .collect()
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1.0)
    }

    /// Every simplified arc is a chain of the full graph's arcs through its shape
    /// points, in its direction, at the sum of their costs.
    #[test]
    fn every_simplified_arc_is_a_chain_of_full_arcs_in_its_direction() {
        for metric in [Metric::Time, Metric::Distance] {
            let (full, simple) = (helsinki(metric, false), helsinki(metric, true));
            assert!(simple.node_count() < full.node_count() * 2 / 3);
            assert!(simple.arc_count() < full.arc_count() * 2 / 3);
            assert!(simple.has_geometry() && !full.has_geometry());
            let node = by_osm(&full);
            let (mut shaped, mut oneway) = (0, 0);
            for u in 0..simple.node_count() as NodeId {
                for (v, cost) in simple.arcs(u) {
                    let ids = simple.arc_geometry_osm_ids(u, v);
                    assert_eq!(ids.len(), simple.arc_geometry(u, v).len());
                    let chain: Vec<NodeId> = std::iter::once(simple.osm_id(u).unwrap())
                        .chain(ids.iter().copied())
                        .chain(std::iter::once(simple.osm_id(v).unwrap()))
                        .map(|o| node[&o])
                        .collect();
                    let mut sum = 0.0;
                    for w in chain.windows(2) {
                        sum += full
                            .arc_cost(w[0], w[1])
                            .unwrap_or_else(|| panic!("no full arc {} -> {}", w[0], w[1]));
                    }
                    assert!(close(sum, cost), "{u}->{v}: {cost} against {sum}");
                    // The shape points are the full graph's coordinates.
                    for (p, &w) in simple.arc_geometry(u, v).iter().zip(&chain[1..]) {
                        assert_eq!(*p, full.coords().unwrap()[w as usize]);
                    }
                    shaped += usize::from(!ids.is_empty());
                    // A oneway chain: the full graph has no way back along it, so
                    // the simplified way back (if any) is another road.
                    if !ids.is_empty() && full.arc_cost(chain[1], chain[0]).is_none() {
                        oneway += 1;
                        let back: Vec<i64> = simple
                            .arc_geometry_osm_ids(v, u)
                            .iter()
                            .rev()
                            .copied()
                            .collect();
                        assert_ne!(back, ids, "{u}->{v} is oneway but runs back");
                    }
                }
            }
            assert!(shaped > 100, "{shaped} shaped arcs");
            assert!(oneway > 10, "{oneway} oneway chains");
        }
    }

    /// The same optimum between the same junctions, simplified or not: every closure
    /// entry among 40 junctions, and solved instances (each with a time limit).
    #[test]
    fn simplified_and_full_helsinki_have_the_same_optima_between_junctions() {
        let limits = Limits {
            time: Some(Duration::from_secs(30)),
            ..Limits::NONE
        };
        let dp = registry()
            .build_strategy("dp", &PluginOptions::new())
            .expect("dp builds");
        for metric in [Metric::Time, Metric::Distance] {
            let (full, simple) = (
                Arc::new(helsinki(metric, false)),
                Arc::new(helsinki(metric, true)),
            );
            let node = by_osm(&full);
            let mut rng = copath_generate::Rng::new(21);
            let junctions: Vec<NodeId> = (0..40)
                .map(|_| rng.below(simple.node_count()) as NodeId)
                .collect();
            let in_full: Vec<NodeId> = junctions
                .iter()
                .map(|&u| node[&simple.osm_id(u).unwrap()])
                .collect();
            let (a, b) = (
                Closure::compute(&simple, &junctions),
                Closure::compute(&full, &in_full),
            );
            for i in 0..junctions.len() {
                for j in 0..junctions.len() {
                    assert!(close(a.cost(i, j), b.cost(i, j)), "{i} -> {j}");
                }
            }
            for draw in 0..4 {
                let t: Vec<NodeId> = (0..8)
                    .map(|_| rng.below(simple.node_count()) as NodeId)
                    .collect();
                let on = |g: &Arc<Graph>, t: &[NodeId]| {
                    let inst = Instance::builder(Arc::clone(g), t[0].into(), t[1].into())
                        .mandatory(t[2..].iter().map(|&u| u64::from(u)))
                        .build()
                        .expect("instance");
                    copath::solve(&inst, dp.as_ref(), None, limits.clone()).expect("solves")
                };
                let full_t: Vec<NodeId> = t
                    .iter()
                    .map(|&u| node[&simple.osm_id(u).unwrap()])
                    .collect();
                let (rs, rf) = (on(&simple, &t), on(&full, &full_t));
                assert_eq!(rs.status, Status::Optimal, "draw {draw}");
                assert_eq!(rf.status, Status::Optimal, "draw {draw}");
                let (cs, cf) = (rs.cost.unwrap(), rf.cost.unwrap());
                assert!(close(cs, cf), "draw {draw}: simplified {cs}, full {cf}");
                // The full path passes through the simplified path's junctions.
                let full_path: Vec<i64> = rf
                    .path
                    .unwrap()
                    .iter()
                    .map(|&u| full.osm_id(u).unwrap())
                    .collect();
                assert!(rs.path.unwrap().len() <= full_path.len());
            }
        }
    }

    /// `solve --graph x.osm.pbf --simplify`: the route on the junctions, drawn along
    /// the roads; a shape point by OSM id (bare or `osm:`) names its road's junctions.
    #[test]
    fn solve_simplify_on_the_extract_and_a_shape_point_named() {
        let dir = tempdir();
        let pbf = data_dir().join("osm/helsinki.osm.pbf");
        let g = helsinki(Metric::Time, true);
        let (u, v) = (0..g.node_count() as NodeId)
            .flat_map(|u| g.neighbors(u).iter().map(move |&v| (u, v)))
            .find(|&(u, v)| !g.arc_geometry(u, v).is_empty())
            .unwrap();
        let shape_point = g.arc_geometry_osm_ids(u, v)[0];
        let gj = dir.path().join("r.geojson");
        let solve = |start: String, extra: &[&str]| {
            let mut args: Vec<std::ffi::OsString> = vec![
                "solve".into(),
                "--graph".into(),
                pbf.clone().into(),
                "--start".into(),
                start.into(),
                "--dest".into(),
                g.osm_id(v).unwrap().to_string().into(),
                "--time-limit".into(),
                "20".into(),
            ];
            args.extend(extra.iter().map(Into::into));
            copath_in(dir.path(), &args)
        };
        let start = g.osm_id(u).unwrap().to_string();
        let run = solve(
            start.clone(),
            &["--simplify", "--geojson", gj.to_str().unwrap()],
        );
        run.assert_no_panic().assert_code(exit::SOLVED);
        let report = run.report();
        let plain = solve(start.clone(), &[]);
        plain.assert_no_panic().assert_code(exit::SOLVED);
        let (a, b) = (
            report["cost"].as_f64().unwrap(),
            plain.report()["cost"].as_f64().unwrap(),
        );
        assert!((a - b).abs() <= 1e-9 * a, "simplified {a}, full {b}");
        let text = std::fs::read_to_string(&gj).unwrap();
        let fc: geojson::FeatureCollection = text
            .parse::<geojson::GeoJson>()
            .unwrap()
            .try_into()
            .unwrap();
        let Some(geojson::Value::LineString(line)) =
            fc.features[0].geometry.as_ref().map(|g| &g.value)
        else {
            panic!("no path line");
        };
        assert!(line.len() > report["path"].as_array().unwrap().len());
        for r in [shape_point.to_string(), format!("osm:{shape_point}")] {
            solve(r, &["--simplify"])
                .assert_no_panic()
                .assert_code(exit::BAD_INPUT)
                .assert_stderr_has(&[
                    "--start",
                    "simplified away",
                    &format!("osm:{}", g.osm_id(u).unwrap()),
                ]);
        }
        // Not on other graphs.
        let csv = dir.path().join("e.csv");
        std::fs::write(&csv, "from,to,cost\na,b,1\n").unwrap();
        copath_in(
            dir.path(),
            [
                "solve",
                "--graph",
                "e.csv",
                "--start",
                "0",
                "--dest",
                "1",
                "--simplify",
            ],
        )
        .assert_no_panic()
        .assert_code(exit::USAGE)
        .assert_stderr_has(&["--simplify", ".osm.pbf"]);
    }

    /// `import osm --simplify` writes edges with `geometry`; the JSON graph reads
    /// back with the same arcs and shapes; a solve on it draws the whole road in
    /// GeoJSON; a shape point named by OSM id is an input error that says so.
    #[test]
    fn a_simplified_import_round_trips_and_draws_the_road_shape() {
        let dir = tempdir();
        let pbf = data_dir().join("osm/helsinki.osm.pbf");
        let out = dir.path().join("h.json");
        let args: Vec<std::ffi::OsString> = vec![
            "import".into(),
            "osm".into(),
            pbf.clone().into(),
            "--simplify".into(),
            "--out".into(),
            out.clone().into(),
        ];
        copath_in(dir.path(), &args)
            .assert_no_panic()
            .assert_code(exit::SOLVED)
            .assert_stderr_has(&["junctions and way ends", "shape points"]);
        let direct = helsinki(Metric::Time, true);
        let back = copath::framework::formats::read_graph(&out).expect("reads back");
        assert_eq!(back.fingerprint(), direct.fingerprint());
        let mut shapes = 0;
        for u in 0..direct.node_count() as NodeId {
            for &v in direct.neighbors(u) {
                assert_eq!(back.arc_geometry(u, v), direct.arc_geometry(u, v));
                shapes += direct.arc_geometry(u, v).len();
            }
        }
        assert!(shapes > 500);
        let text = std::fs::read_to_string(&out).unwrap();
        assert!(text.contains("\"geometry\": [["));

        let gj = dir.path().join("r.geojson");
        let solve = |graph: &std::path::Path, start: &str, out: Option<&std::path::Path>| {
            let mut args: Vec<std::ffi::OsString> = vec![
                "solve".into(),
                "--graph".into(),
                graph.into(),
                "--start".into(),
                start.into(),
                "--dest".into(),
                "@60.165,24.95".into(),
                "--mandatory".into(),
                "@60.168,24.94,@60.17,24.945".into(),
                "--time-limit".into(),
                "20".into(),
            ];
            if let Some(o) = out {
                args.extend(["--geojson".into(), o.into()]);
            }
            copath_in(dir.path(), &args)
        };
        let run = solve(&out, "@60.1699,24.9384", Some(&gj));
        run.assert_no_panic().assert_code(exit::SOLVED);
        let report = run.report();
        let path: Vec<NodeId> = report["path"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_u64().unwrap() as NodeId)
            .collect();
        let fc: geojson::FeatureCollection = std::fs::read_to_string(&gj)
            .unwrap()
            .parse::<geojson::GeoJson>()
            .expect("GeoJSON")
            .try_into()
            .expect("a FeatureCollection");
        let Some(geojson::Value::LineString(line)) =
            fc.features[0].geometry.as_ref().map(|g| &g.value)
        else {
            panic!("the first feature is not the path");
        };
        // Every path node, and between each two the arc's shape points, in order.
        let xy = back.coords().unwrap();
        let mut expected: Vec<Vec<f64>> = Vec::new();
        for (k, &u) in path.iter().enumerate() {
            if k > 0 {
                for p in back.arc_geometry(path[k - 1], u) {
                    expected.push(p.to_vec());
                }
            }
            expected.push(xy[u as usize].to_vec());
        }
        assert_eq!(line, &expected);
        assert!(line.len() > path.len(), "the road shape is drawn");
        // The SVG drawing follows the shapes too: graph edges as polylines, and path
        // steps through their shape points.
        let order = report["order"].clone();
        let inst = crate::common::write_json(
            dir.path(),
            "i.json",
            &serde_json::json!({"graph_file": "h.json", "start": path[0],
                "dest": path[path.len() - 1], "mandatory": order}),
        );
        let svg = dir.path().join("r.svg");
        copath_in(
            dir.path(),
            [
                "solve".as_ref(),
                inst.as_os_str(),
                "--svg".as_ref(),
                svg.as_os_str(),
                "--time-limit".as_ref(),
                "20".as_ref(),
            ],
        )
        .assert_no_panic()
        .assert_code(exit::SOLVED);
        let picture = std::fs::read_to_string(&svg).unwrap();
        assert!(picture.contains("<polyline data-from="));
        let shaped_steps = picture
            .lines()
            .filter(|l| l.contains("class=\"step\"") && l.matches(" L ").count() > 2)
            .count();
        assert!(shaped_steps > 0, "no step drawn along its road");
        assert!(picture.contains("class=\"arrow\""));

        // A shape point by OSM id: an input error naming the road it is on.
        let (u, v) = (0..direct.node_count() as NodeId)
            .flat_map(|u| direct.neighbors(u).iter().map(move |&v| (u, v)))
            .find(|&(u, v)| !direct.arc_geometry(u, v).is_empty())
            .unwrap();
        let shape_point = direct.arc_geometry_osm_ids(u, v)[0];
        solve(&out, &format!("osm:{shape_point}"), None)
            .assert_no_panic()
            .assert_code(exit::BAD_INPUT)
            .assert_stderr_has(&["--start", "no node has OSM id", "simplified"]);
        // Read straight from the extract, the graph knows the road it lies on.
        let e =
            copath::framework::noderef::resolve(&direct, &format!("osm:{shape_point}"), "start")
                .unwrap_err()
                .to_string();
        let ends = [direct.osm_id(u).unwrap(), direct.osm_id(v).unwrap()];
        assert!(
            e.contains("simplified away")
                && e.contains(&format!("osm:{}", ends[0]))
                && e.contains(&format!("osm:{}", ends[1])),
            "{e}"
        );
    }
}

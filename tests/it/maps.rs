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
        &serde_json::json!({"graph_file": "roads.csv", "start": 2, "dest": 2,
            "constraints": [{"type": "mandatory", "nodes": [1]}]}),
    );
    let run = copath_in(dir.path(), ["solve", "i.json", "--time-limit", "10"]);
    run.assert_no_panic().assert_code(exit::SOLVED);
    let r = run.report();
    // c -> a (5), a -> b (1), b -> c (1): the one-way arcs have no reverse.
    assert_eq!(r["cost"], 7.0);
    assert_eq!(r["path"], serde_json::json!([2, 0, 1, 2]));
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
    write_json(
        dir.path(),
        "i.json",
        &serde_json::json!({"graph_file": "t.osm.pbf", "start": 0, "dest": 40,
            "constraints": [{"type": "mandatory", "nodes": [10, 20, 30]}]}),
    );
    let run = copath_in(dir.path(), ["solve", "i.json", "--time-limit", "20"]);
    run.assert_no_panic().assert_code(exit::SOLVED);
    assert_eq!(run.report()["status"], "optimal");
}

#[test]
fn an_instance_names_the_profile_and_metric_of_its_extract() {
    let dir = tempdir();
    std::fs::copy(
        crate::common::data_dir().join("osm/test.osm.pbf"),
        dir.path().join("t.osm.pbf"),
    )
    .unwrap();
    let solve = |extra: serde_json::Value| {
        let mut i = serde_json::json!({"graph_file": "t.osm.pbf", "start": 0, "dest": 5,
            "constraints": [{"type": "mandatory", "nodes": [3]}]});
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
    let solve = |start: &str| {
        let args: Vec<std::ffi::OsString> = vec![
            "solve".into(),
            "--graph".into(),
            pbf.clone().into(),
            "--start".into(),
            start.into(),
            "--dest".into(),
            "0".into(),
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
        .assert_stderr_has(&["out of range"]);
    let both = copath_in(
        dir.path(),
        [
            "solve", "i.json", "--graph", "g.json", "--start", "0", "--dest", "1",
        ],
    );
    both.assert_no_panic().assert_code(exit::USAGE);
}

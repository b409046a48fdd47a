//! `copath solve --svg FILE`: a well-formed SVG that draws every step of the path in
//! order, at the nodes' (scaled) coordinates or a layout; written only after a
//! successful solve, for one instance.

use std::collections::HashMap;
use std::ffi::OsStr;
use std::path::{Path, PathBuf};

use crate::common::{copath, exit, instance_json, nodes, tempdir, write_json};

/// Checks that `svg` is well-formed XML as far as elements go: every start tag closed
/// in order, quoted attributes, one root `<svg>`. Returns the elements (name and
/// attributes) in document order.
fn elements(svg: &str) -> Vec<(String, HashMap<String, String>)> {
    let body = svg
        .strip_prefix("<?xml version=\"1.0\" encoding=\"UTF-8\"?>")
        .expect("XML declaration")
        .trim();
    assert!(
        body.starts_with("<svg ") && body.ends_with("</svg>"),
        "one <svg> root"
    );
    let mut out = Vec::new();
    let mut stack: Vec<String> = Vec::new();
    let mut rest = body;
    while let Some(open) = rest.find('<') {
        let text = &rest[..open];
        assert!(!text.contains('>'), "stray '>' in text {text:?}");
        assert!(
            !text
                .replace("&amp;", "")
                .replace("&lt;", "")
                .replace("&gt;", "")
                .replace("&quot;", "")
                .contains('&'),
            "unescaped & in {text:?}"
        );
        let close = rest[open..].find('>').expect("unclosed tag") + open;
        let tag = &rest[open + 1..close];
        rest = &rest[close + 1..];
        if let Some(name) = tag.strip_prefix('/') {
            assert_eq!(stack.pop().as_deref(), Some(name), "mismatched </{name}>");
            continue;
        }
        let self_closing = tag.ends_with('/');
        let tag = tag.trim_end_matches('/');
        let (name, mut attrs_text) = tag.split_once(' ').unwrap_or((tag, ""));
        let mut attrs = HashMap::new();
        while let Some(eq) = attrs_text.find("=\"") {
            let key = attrs_text[..eq].trim().to_string();
            let after = &attrs_text[eq + 2..];
            let end = after.find('"').expect("attribute value closed");
            assert!(
                attrs
                    .insert(key.clone(), after[..end].to_string())
                    .is_none(),
                "duplicate {key}"
            );
            attrs_text = &after[end + 1..];
        }
        assert!(
            attrs_text.trim().is_empty(),
            "junk in <{name}>: {attrs_text:?}"
        );
        if !self_closing {
            stack.push(name.to_string());
        }
        out.push((name.to_string(), attrs));
    }
    assert!(stack.is_empty(), "unclosed {stack:?}");
    out
}

fn num(attrs: &HashMap<String, String>, key: &str) -> f64 {
    attrs[key]
        .parse()
        .unwrap_or_else(|_| panic!("{key} = {:?}", attrs[key]))
}

/// Where each node is drawn: circle centres, and the centres of the start and dest
/// squares (24 × 24).
fn node_positions(els: &[(String, HashMap<String, String>)]) -> HashMap<usize, (f64, f64)> {
    let mut at = HashMap::new();
    for (name, a) in els {
        let Some(id) = a.get("data-node") else {
            continue;
        };
        let p = match name.as_str() {
            "circle" => (num(a, "cx"), num(a, "cy")),
            "rect" => (num(a, "x") + 12.0, num(a, "y") + 12.0),
            other => panic!("data-node on <{other}>"),
        };
        assert!(
            at.insert(id.parse().unwrap(), p).is_none(),
            "node {id} drawn twice"
        );
    }
    at
}

/// A drawn step: (step, from, to, start point, end point).
type Step = (usize, usize, usize, (f64, f64), (f64, f64));

/// The steps of the drawn path in document order.
fn steps(els: &[(String, HashMap<String, String>)]) -> Vec<Step> {
    els.iter()
        .filter(|(n, a)| n == "path" && a.get("class").map(String::as_str) == Some("step"))
        .map(|(_, a)| {
            let d: Vec<f64> = a["d"]
                .split(' ')
                .filter(|t| *t != "M" && *t != "L")
                .map(|t| t.parse().unwrap())
                .collect();
            assert_eq!(d.len(), 6, "M x y L x y L x y: {}", a["d"]);
            (
                a["data-step"].parse().unwrap(),
                a["data-from"].parse().unwrap(),
                a["data-to"].parse().unwrap(),
                (d[0], d[1]),
                (d[4], d[5]),
            )
        })
        .collect()
}

fn solve_svg(file: &Path, svg: &Path, extra: &[&str]) -> crate::common::Run {
    let mut args: Vec<&OsStr> = vec![
        OsStr::new("solve"),
        file.as_os_str(),
        OsStr::new("--svg"),
        svg.as_os_str(),
    ];
    args.extend(extra.iter().map(OsStr::new));
    copath(args)
}

#[test]
fn the_svg_draws_the_path_in_order_at_the_coordinates() {
    let dir = tempdir();
    let graph = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/g2.json");
    std::fs::copy(&graph, dir.path().join("g2.json")).unwrap();
    let file = write_json(
        dir.path(),
        "a.json",
        &serde_json::json!({
            "graph_file": "g2.json", "start": 0, "dest": 12,
            "constraints": [{"type": "mandatory", "nodes": [8, 17, 11, 2, 16, 18, 15, 21]}]
        }),
    );
    let svg = dir.path().join("a.svg");
    let run = solve_svg(
        &file,
        &svg,
        &["--strategy", "bnb", "--bounder", "local-search"],
    );
    run.assert_code(exit::SOLVED).assert_no_panic();
    let report = run.report();
    let path = nodes(&report["path"]);
    let order = nodes(&report["order"]);
    let text = std::fs::read_to_string(&svg).unwrap();
    let els = elements(&text);
    let at = node_positions(&els);
    assert_eq!(at.len(), 23, "every node drawn once");

    // Every step, in order, from node centre to node centre (or its lane beside it).
    let st = steps(&els);
    assert_eq!(st.len(), path.len() - 1);
    let near = |p: (f64, f64), q: (f64, f64)| (p.0 - q.0).hypot(p.1 - q.1) <= 2.6;
    for (i, (step, from, to, a, b)) in st.iter().enumerate() {
        assert_eq!((*step, *from, *to), (i, path[i], path[i + 1]));
        assert!(near(*a, at[from]), "step {i} starts at node {from}");
        assert!(near(*b, at[to]), "step {i} ends at node {to}");
    }

    // Positions are the graph's coordinates, scaled uniformly, y pointing up.
    let g: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&graph).unwrap()).unwrap();
    let xy: Vec<(f64, f64)> = g["nodes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| (n["x"].as_f64().unwrap(), n["y"].as_f64().unwrap()))
        .collect();
    let (lo, hi) = (0..23).fold((0, 0), |(lo, hi), i| {
        (
            if xy[i].0 < xy[lo].0 { i } else { lo },
            if xy[i].0 > xy[hi].0 { i } else { hi },
        )
    });
    let scale = (at[&hi].0 - at[&lo].0) / (xy[hi].0 - xy[lo].0);
    assert!(scale > 0.0);
    for i in 0..23 {
        let dx = at[&i].0 - at[&lo].0 - scale * (xy[i].0 - xy[lo].0);
        let dy = at[&i].1 - at[&lo].1 + scale * (xy[i].1 - xy[lo].1);
        assert!(
            dx.abs() < 0.05 && dy.abs() < 0.05,
            "node {i} misplaced by ({dx}, {dy})"
        );
    }

    // Start, dest and the mandatory nodes are marked, numbered in service order.
    let kind = |class: &str| -> Vec<&HashMap<String, String>> {
        els.iter()
            .filter(|(_, a)| a.get("class").map(String::as_str) == Some(class))
            .map(|(_, a)| a)
            .collect()
    };
    assert_eq!(kind("start")[0]["data-node"], "0");
    assert_eq!(kind("dest")[0]["data-node"], "12");
    let mandatory = kind("mandatory");
    assert_eq!(mandatory.len(), 8);
    for m in mandatory {
        let id: usize = m["data-node"].parse().unwrap();
        let k: usize = m["data-order"].parse().unwrap();
        assert_eq!(order[k - 1], id, "node {id} is served at position {k}");
    }
    assert!(text.contains("optimal") && text.contains("id=\"legend\""));
    // Nothing but the picture was written.
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 3, "{names:?}");
}

#[test]
fn graphs_without_coordinates_get_a_layout() {
    let dir = tempdir();
    // A ring of 8 with two chords, no coordinates.
    let mut edges: Vec<(usize, usize, f64)> = (0..8).map(|i| (i, (i + 1) % 8, 1.0)).collect();
    edges.extend([(0, 4, 2.5), (2, 6, 2.5)]);
    let file = write_json(
        dir.path(),
        "ring.json",
        &instance_json(8, false, &edges, 0, 5, Some(&[2, 7, 3])),
    );
    let svg = dir.path().join("ring.svg");
    let run = solve_svg(&file, &svg, &[]);
    run.assert_code(exit::SOLVED);
    let path = nodes(&run.report()["path"]);
    let els = elements(&std::fs::read_to_string(&svg).unwrap());
    let at = node_positions(&els);
    assert_eq!(at.len(), 8);
    for i in 0..8 {
        for j in 0..i {
            let (a, b) = (at[&i], at[&j]);
            assert!(
                (a.0 - b.0).hypot(a.1 - b.1) > 20.0,
                "nodes {i} and {j} overlap"
            );
        }
    }
    let st = steps(&els);
    assert_eq!(
        st.iter().map(|s| (s.1, s.2)).collect::<Vec<_>>(),
        path.windows(2).map(|w| (w[0], w[1])).collect::<Vec<_>>()
    );
    // The same graph always gets the same picture.
    let again = dir.path().join("again.svg");
    solve_svg(&file, &again, &[]).assert_code(exit::SOLVED);
    assert_eq!(std::fs::read(&svg).unwrap(), std::fs::read(&again).unwrap());
}

#[test]
fn the_svg_is_written_only_for_one_solved_instance() {
    let dir = tempdir();
    let edges = [(0, 1, 1.0), (1, 2, 1.0), (3, 4, 1.0)];
    let ok = write_json(
        dir.path(),
        "ok.json",
        &instance_json(5, false, &edges, 0, 2, Some(&[1])),
    );
    let infeasible = write_json(
        dir.path(),
        "inf.json",
        &instance_json(5, false, &edges, 0, 2, Some(&[3])),
    );
    let svg = dir.path().join("out.svg");
    // Several files with one picture: a usage error, before anything runs.
    let run = copath([
        OsStr::new("solve"),
        ok.as_os_str(),
        ok.as_os_str(),
        OsStr::new("--svg"),
        svg.as_os_str(),
    ]);
    run.assert_code(exit::USAGE)
        .assert_stderr_has(&["exactly one instance"]);
    assert!(run.stdout.is_empty());
    // Infeasible: the report, no picture.
    solve_svg(&infeasible, &svg, &[])
        .assert_code(exit::INFEASIBLE)
        .assert_stderr_has(&["no path to draw"]);
    // A bad instance: the error, no picture.
    let bad = write_json(dir.path(), "bad.json", &serde_json::json!({"start": 0}));
    solve_svg(&bad, &svg, &[])
        .assert_code(exit::BAD_INPUT)
        .assert_no_panic();
    assert!(!svg.exists());
    // An unwritable destination: the report is printed, the write error is reported.
    let nowhere = dir.path().join("no/such/dir/out.svg");
    let run = solve_svg(&ok, &nowhere, &[]);
    run.assert_code(exit::INTERNAL)
        .assert_stderr_has(&["cannot write"]);
    assert_eq!(run.report()["status"], "optimal");
    // And a good one.
    solve_svg(&ok, &svg, &["--format", "text"]).assert_code(exit::SOLVED);
    assert!(
        std::fs::read_to_string(&svg)
            .unwrap()
            .contains("class=\"step\"")
    );
    let stray: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(stray.is_empty(), "{stray:?}");
}

/// The `<path class="step">` elements' attributes, in order.
fn step_attrs(els: &[(String, HashMap<String, String>)]) -> Vec<&HashMap<String, String>> {
    els.iter()
        .filter(|(n, a)| n == "path" && a.get("class").map(String::as_str) == Some("step"))
        .map(|(_, a)| a)
        .collect()
}

#[test]
fn complete_graphs_show_the_path_without_their_edges() {
    let dir = tempdir();
    let svg = dir.path().join("tour.svg");
    let run = solve_svg(
        &crate::common::tsplib("burma14"),
        &svg,
        &["--strategy", "dp", "--time-limit", "60"],
    );
    run.assert_code(exit::SOLVED).assert_no_panic();
    let text = std::fs::read_to_string(&svg).unwrap();
    let els = elements(&text);
    let edges = els
        .iter()
        .filter(|(n, a)| n == "line" && a.contains_key("data-from"))
        .count();
    assert_eq!(edges, 0, "the complete graph's 91 edges are not drawn");
    assert!(text.contains("complete graph: edges not drawn"));
    assert_eq!(steps(&els).len(), 14, "the closed tour's 14 steps are");
    // A sparse graph still shows its edges.
    let ring: Vec<(usize, usize, f64)> = (0..12).map(|i| (i, (i + 1) % 12, 1.0)).collect();
    let file = write_json(
        dir.path(),
        "ring.json",
        &instance_json(12, false, &ring, 0, 6, Some(&[3])),
    );
    solve_svg(&file, &svg, &[]).assert_code(exit::SOLVED);
    let els = elements(&std::fs::read_to_string(&svg).unwrap());
    let edges = els
        .iter()
        .filter(|(n, a)| n == "line" && a.contains_key("data-from"))
        .count();
    assert_eq!(edges, 12);
}

#[test]
fn an_edge_driven_both_ways_gets_two_lanes_and_each_arc_one_arrow() {
    let dir = tempdir();
    // A star: from the centre 0 out to each leaf and back, twice over the same spoke
    // when the start sits on a leaf.
    let edges: Vec<(usize, usize, f64)> = (1..5).map(|i| (0, i, 1.0 + i as f64)).collect();
    let file = write_json(
        dir.path(),
        "star.json",
        &instance_json(5, false, &edges, 1, 1, Some(&[2, 3, 4])),
    );
    let svg = dir.path().join("star.svg");
    let run = solve_svg(&file, &svg, &["--time-limit", "30"]);
    run.assert_code(exit::SOLVED);
    let path = nodes(&run.report()["path"]);
    let els = elements(&std::fs::read_to_string(&svg).unwrap());
    let st = steps(&els);
    assert_eq!(st.len(), path.len() - 1);
    // Every spoke is driven out and back: the two directions are drawn apart.
    for &(_, u, v, a, b) in &st {
        let back = st
            .iter()
            .find(|s| (s.1, s.2) == (v, u))
            .expect("driven both ways");
        assert_ne!((a, b), (back.4, back.3), "lanes of {u}-{v} coincide");
    }
    // One arrow per driven arc.
    let mut arrows: HashMap<(String, String), usize> = HashMap::new();
    for a in step_attrs(&els) {
        if a.get("marker-mid").map(String::as_str) == Some("url(#arrow)") {
            *arrows
                .entry((a["data-from"].clone(), a["data-to"].clone()))
                .or_default() += 1;
        }
    }
    let arcs: std::collections::HashSet<(usize, usize)> =
        path.windows(2).map(|w| (w[0], w[1])).collect();
    assert_eq!(arrows.len(), arcs.len());
    assert!(arrows.values().all(|&k| k == 1), "{arrows:?}");
}

#[test]
fn node_names_label_the_picture() {
    let dir = tempdir();
    let mut graph = crate::common::graph_json(4, false, &[(0, 1, 1.0), (1, 2, 1.0), (2, 3, 1.0)]);
    for (i, name) in ["Depot", "Mill & Co", "Quay", "Harbour"].iter().enumerate() {
        graph["nodes"][i]["name"] = serde_json::json!(name);
    }
    let instance = serde_json::json!({
        "graph": graph, "start": 0, "dest": 3, "mandatory": [1]
    });
    let file = write_json(dir.path(), "named.json", &instance);
    let svg = dir.path().join("named.svg");
    solve_svg(&file, &svg, &[]).assert_code(exit::SOLVED);
    let text = std::fs::read_to_string(&svg).unwrap();
    elements(&text);
    for name in ["Depot", "Mill &amp; Co", "Quay", "Harbour"] {
        assert!(text.contains(&format!(">{name}</text>")), "{name} missing");
    }
}

#[test]
fn layouts_do_not_bunch_nodes() {
    let dir = tempdir();
    // No coordinates; 24 leaves hang off node 0 by cheap edges and one far node hangs
    // off by an expensive one: a metric layout piles the leaves on top of each other.
    let mut edges: Vec<(usize, usize, f64)> = (1..25).map(|i| (0, i, 1.0)).collect();
    edges.push((0, 25, 1000.0));
    edges.push((3, 4, 0.0));
    let file = write_json(
        dir.path(),
        "star.json",
        &instance_json(26, false, &edges, 25, 25, Some(&[5, 9])),
    );
    let svg = dir.path().join("star.svg");
    solve_svg(&file, &svg, &[]).assert_code(exit::SOLVED);
    let els = elements(&std::fs::read_to_string(&svg).unwrap());
    let at = node_positions(&els);
    assert_eq!(at.len(), 26);
    let pts: Vec<(f64, f64)> = at.values().copied().collect();
    let closest = pts
        .iter()
        .enumerate()
        .flat_map(|(i, p)| {
            pts[i + 1..]
                .iter()
                .map(move |q| (p.0 - q.0).hypot(p.1 - q.1))
        })
        .fold(f64::INFINITY, f64::min);
    assert!(closest >= 20.0, "two nodes {closest:.1} px apart");
}

//! `copath solve --graph G --start A --dest B --mandatory X,Y,Z`: an instance from
//! the command line, its nodes named by any node reference; and `--geojson FILE`,
//! the solution as a GeoJSON FeatureCollection.

use std::path::Path;
use std::sync::Arc;

use copath::framework::formats::osm::OsmOptions;
use copath::framework::noderef;
use copath::{Error, GraphCache, Instance, NodeId, SolveReport};
use serde_json::{Value, json};

use crate::exit;

/// Splits a `--mandatory` list on commas, keeping `@A,B` coordinates whole.
pub fn split_references(list: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut parts = list.split(',').map(str::trim).filter(|s| !s.is_empty());
    while let Some(p) = parts.next() {
        if p.starts_with('@') && !p.contains(',') {
            match parts.next() {
                Some(q) => out.push(format!("{p},{q}")),
                None => out.push(p.to_string()),
            }
        } else {
            out.push(p.to_string());
        }
    }
    out
}

/// The instance the flags describe: the graph file, start, dest and mandatory nodes
/// by node reference (see [`noderef`]); `simplify` reads an `.osm.pbf` with only its
/// junctions as nodes.
///
/// # Errors
/// The graph's read errors, and an unknown or malformed reference, naming the flag.
pub fn instance_from_flags(
    graph: &Path,
    start: &str,
    dest: &str,
    mandatory: &[String],
    simplify: bool,
) -> Result<Instance, Error> {
    let mut cache = GraphCache::default();
    let g: Arc<copath::Graph> = if simplify {
        let options = OsmOptions {
            simplify: true,
            ..OsmOptions::default()
        };
        cache.read_osm(graph, options)?
    } else {
        cache.read(graph)?
    };
    let s = noderef::resolve(&g, start, "--start")?;
    let d = noderef::resolve(&g, dest, "--dest")?;
    let m = mandatory
        .iter()
        .map(|r| noderef::resolve(&g, r, "--mandatory"))
        .collect::<Result<Vec<NodeId>, Error>>()?;
    let file = std::fs::canonicalize(graph).unwrap_or_else(|_| graph.to_path_buf());
    // The nodes as the graph's own ids, which the instance JSON reads back as these.
    let r = |u: NodeId| noderef::reference(&g, u);
    let m: Vec<Value> = m.into_iter().map(r).collect();
    let mut text = json!({
        "graph_file": file,
        "start": r(s),
        "dest": r(d),
        "constraints": if m.is_empty() { json!([]) } else { json!([{"type": "mandatory", "nodes": m}]) },
    });
    if simplify {
        // The same graph again, from the cache.
        text["simplify"] = json!(true);
    }
    let text = text.to_string();
    let inst = Instance::from_json_str_cached(&text, Path::new("<command line>"), &mut cache)?;
    Ok(inst.renamed(graph.display().to_string()))
}

/// The node's ids as GeoJSON properties: `node`, and `osm_id` / `name` when the graph
/// has them.
fn node_props(g: &copath::Graph, u: NodeId) -> serde_json::Map<String, Value> {
    let mut p = serde_json::Map::new();
    p.insert("node".into(), json!(u));
    if let Some(o) = g.osm_id(u) {
        p.insert("osm_id".into(), json!(o));
    }
    if let Some(n) = g.name(u) {
        p.insert("name".into(), json!(n));
    }
    p
}

/// The solution as a GeoJSON FeatureCollection: the path as a LineString through
/// every path node and the shape points of every arc between them (with the
/// report's status, cost, bound and gap; `nodes` lists the path nodes alone), and the start, dest and every served node
/// as Points (`role`, service `position` from 1, ids). Coordinates are the graph's:
/// `[lon, lat]` on OSM graphs, `[x, y]` otherwise.
///
/// # Errors
/// When the graph has no coordinates or the report no path.
pub fn geojson(instance: &Instance, report: &SolveReport) -> Result<Value, String> {
    let g = &instance.graph();
    let xy = g
        .coords()
        .ok_or("the graph has no coordinates, so the solution cannot be put on a map")?;
    let path = report.path.as_ref().ok_or("no path to write")?;
    let at = |u: NodeId| json!([xy[u as usize][0], xy[u as usize][1]]);
    let mut features = Vec::new();
    // Each step's shape points between its two nodes: the full road where the map
    // was simplified to its junctions.
    let mut line: Vec<Value> = Vec::with_capacity(path.len());
    for (k, &u) in path.iter().enumerate() {
        if k > 0 {
            let shape = g.arc_geometry(path[k - 1], u);
            line.extend(shape.iter().map(|p| json!([p[0], p[1]])));
        }
        line.push(at(u));
    }
    features.push(json!({
        "type": "Feature",
        "geometry": {"type": "LineString", "coordinates": line},
        "properties": {
            "role": "path",
            "status": report.status.to_string(),
            "cost": report.cost,
            "lower_bound": report.lower_bound,
            "gap": report.gap,
            "strategy": report.strategy,
            "nodes": path,
        },
    }));
    let mut point = |u: NodeId, role: &str, position: Option<usize>| {
        let mut p = node_props(g, u);
        p.insert("role".into(), json!(role));
        if let Some(k) = position {
            p.insert("position".into(), json!(k));
        }
        features.push(json!({
            "type": "Feature",
            "geometry": {"type": "Point", "coordinates": at(u)},
            "properties": p,
        }));
    };
    point(instance.start(), "start", None);
    point(instance.dest(), "dest", None);
    for (k, &u) in report.order.iter().flatten().enumerate() {
        point(u, "served", Some(k + 1));
    }
    Ok(json!({"type": "FeatureCollection", "features": features}))
}

/// Writes [`geojson`] into `out` atomically; returns the exit code it adds.
pub fn write_geojson(
    instance: &Instance,
    report: &SolveReport,
    out: &Path,
    inputs: &[std::path::PathBuf],
) -> u8 {
    if report.path.is_none() {
        eprintln!(
            "copath: note: {} is {}: no path to write, {} not written",
            instance.name(),
            report.status,
            out.display()
        );
        return exit::SOLVED;
    }
    match geojson(instance, report) {
        Ok(v) => match super::write_file(out, format!("{v}\n").as_bytes(), inputs) {
            Ok(()) => exit::SOLVED,
            Err(e) => {
                eprintln!("copath: error: {e}");
                exit::INTERNAL
            }
        },
        Err(e) => {
            eprintln!("copath: error: --geojson: {e}");
            exit::BAD_INPUT
        }
    }
}

//! Node references: one syntax wherever a user names a node.
//!
//! - `17` — the graph's own node id: the JSON `id` (`0..n`), or, on a graph read
//!   straight from an OpenStreetMap extract `.osm.pbf`, the OSM id
//!   ([`Graph::has_native_osm_ids`]);
//! - `osm:123` — the node whose OpenStreetMap id is 123 (on every graph with OSM ids:
//!   an extract, or a JSON graph converted from one);
//! - `name:Kauppatori` — the node with that name (CSV ids are names too); an error
//!   when no node or more than one node has it;
//! - `@LAT,LON` on graphs with OSM ids (lon/lat coordinates), `@X,Y` on planar
//!   graphs — snapped to the nearest node; an error when the nearest node is far
//!   (over 1 km on a map, or outside the graph's bounding box grown by a tenth of its larger side).

use crate::error::{Error, Result};
use crate::formats::osm::haversine_m;
use crate::graph::{Graph, NodeId};

/// A point further than this from every node of a map is refused.
pub const MAX_SNAP_METRES: f64 = 1000.0;

/// Resolves `reference` on `g`; `field` names it in errors (e.g. `--start`).
///
/// # Errors
/// [`Error::Invalid`] naming the field and the reference: malformed, unknown id,
/// ambiguous name, a coordinate far from every node, a coordinate on a graph without
/// coordinates.
pub fn resolve(g: &Graph, reference: &str, field: &str) -> Result<NodeId> {
    let r = reference.trim();
    let bad = |m: String| Error::invalid(field, format!("node reference `{r}`: {m}"));
    if let Some(osm) = r.strip_prefix("osm:") {
        let id: i64 = osm
            .trim()
            .parse()
            .map_err(|_| bad("an OSM id is an integer".into()))?;
        if !g.has_osm_ids() {
            return Err(bad("this graph has no OSM ids".into()));
        }
        return by_osm_id(g, id).map_err(bad);
    }
    if let Some(name) = r.strip_prefix("name:") {
        let mut hits = (0..g.node_count() as NodeId).filter(|&u| g.name(u) == Some(name));
        return match (hits.next(), hits.next()) {
            (Some(u), None) => Ok(u),
            (None, _) => Err(bad(format!("no node is named `{name}`"))),
            (Some(a), Some(b)) => Err(bad(format!(
                "the name `{name}` is not unique (nodes {a}, {b}, ...); use an id"
            ))),
        };
    }
    if let Some(at) = r.strip_prefix('@') {
        let (a, b) = at
            .split_once(',')
            .ok_or_else(|| bad("a coordinate is @LAT,LON or @X,Y".into()))?;
        let num = |s: &str| {
            s.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| bad(format!("`{s}` is not a number")))
        };
        let (a, b) = (num(a)?, num(b)?);
        return snap(g, a, b).map_err(bad);
    }
    if g.has_native_osm_ids() {
        let id: i64 = r
            .parse()
            .map_err(|_| bad("not an OSM node id, `osm:ID`, `name:NAME` or `@LAT,LON`".into()))?;
        return by_osm_id(g, id).map_err(|m| {
            bad(format!(
                "{m} (on a graph read from an .osm.pbf a bare integer is an OSM id)"
            ))
        });
    }
    let id: u64 = r
        .parse()
        .map_err(|_| bad("not a node id, `osm:ID`, `name:NAME`, `@LAT,LON` or `@X,Y`".into()))?;
    if id < g.node_count() as u64 {
        Ok(id as NodeId)
    } else {
        Err(bad(format!(
            "node {id} is out of range (the graph has {} nodes)",
            g.node_count()
        )))
    }
}

/// The node whose OSM id is `id`; an error says why there is none, and names the
/// road when `--simplify` made that OSM node a shape point.
fn by_osm_id(g: &Graph, id: i64) -> std::result::Result<NodeId, String> {
    if let Some(u) = (0..g.node_count() as NodeId).find(|&u| g.osm_id(u) == Some(id)) {
        return Ok(u);
    }
    let osm = |u: NodeId| {
        g.osm_id(u)
            .map_or_else(|| u.to_string(), |o| format!("osm:{o}"))
    };
    if let Some((u, v)) = g.arc_through_shape_point(id) {
        return Err(format!(
            "OSM node {id} was simplified away: it is a shape point of the road between junctions {} and {} (nodes {u} and {v}); name one of those, give a coordinate @LAT,LON, or read the map without simplify",
            osm(u),
            osm(v)
        ));
    }
    if g.has_geometry() {
        return Err(format!(
            "no node has OSM id {id} (this graph was simplified: only junctions and way ends are nodes; a coordinate @LAT,LON snaps to the nearest junction)"
        ));
    }
    Err(format!("no node has OSM id {id}"))
}

/// The nearest node to a point: `(lat, lon)` on maps, `(x, y)` otherwise.
///
/// Through the graph's spatial index ([`Graph::spatial_index`], an R*-tree built on
/// the first snap and kept with the graph): O(log n) a reference after an O(n log n)
/// build. On maps the index is on the sphere, so the nearest node is the nearest by
/// haversine, across the antimeridian and near the poles too.
fn snap(g: &Graph, a: f64, b: f64) -> std::result::Result<NodeId, String> {
    let xy = g
        .coords()
        .ok_or_else(|| "this graph has no coordinates".to_string())?;
    let index = g
        .spatial_index()
        .ok_or_else(|| "this graph has no coordinates".to_string())?;
    if index.is_sphere() {
        let p = [b, a];
        let u = index.nearest(p).ok_or("the graph has no nodes")?;
        let d = haversine_m(p, xy[u as usize]);
        if d > MAX_SNAP_METRES {
            return Err(format!(
                "the nearest node ({u}) is {d:.0} m away (more than {MAX_SNAP_METRES} m); is it @LAT,LON inside the map?"
            ));
        }
        return Ok(u);
    }
    if index.is_empty() {
        return Err("the graph has no nodes".into());
    }
    let (lo, hi) = index.bounds();
    // A tenth of the larger side on every side (a line of nodes has a flat box).
    let m = 0.1 * (hi[0] - lo[0]).max(hi[1] - lo[1]);
    if a < lo[0] - m || a > hi[0] + m || b < lo[1] - m || b > hi[1] + m {
        return Err(format!(
            "({a}, {b}) is outside the graph's extent ({}..{} x {}..{})",
            lo[0], hi[0], lo[1], hi[1]
        ));
    }
    index
        .nearest([a, b])
        .ok_or_else(|| "the graph has no nodes".into())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::GraphBuilder;

    fn planar() -> Graph {
        let mut b = GraphBuilder::new(3, false);
        b.add_edge(0, 1, 1.0).unwrap();
        b.add_edge(1, 2, 1.0).unwrap();
        for (u, x) in [(0, 0.0), (1, 10.0), (2, 20.0)] {
            b.set_coords(u, x, 0.0);
        }
        b.set_name(0, "base".into());
        b.set_name(1, "dup".into());
        b.set_name(2, "dup".into());
        b.build()
    }

    #[test]
    fn every_reference_form_resolves_or_says_why() {
        let g = planar();
        assert_eq!(resolve(&g, "2", "start").unwrap(), 2);
        assert_eq!(resolve(&g, "name:base", "start").unwrap(), 0);
        assert_eq!(resolve(&g, "@11,1", "start").unwrap(), 1);
        let err = |r: &str| resolve(&g, r, "--dest").unwrap_err().to_string();
        assert!(err("3").contains("out of range"));
        assert!(err("name:dup").contains("not unique"));
        assert!(err("name:nowhere").contains("no node is named"));
        assert!(err("@500,0").contains("outside the graph's extent"));
        assert!(err("osm:5").contains("no OSM ids"));
        assert!(err("@1").contains("@LAT,LON"));
        assert!(err("x").contains("--dest") && err("x").contains("`x`"));
        // The index is built once and kept with the graph.
        let index = g.spatial_index().unwrap();
        assert!(std::ptr::eq(index, g.spatial_index().unwrap()));
        assert!(!index.is_sphere());
    }

    #[test]
    fn snapping_agrees_with_a_scan_of_every_node() {
        let g = crate::test_graphs::grid(400, 3);
        let xy = g.coords().unwrap().to_vec();
        let (lo, hi) = g.spatial_index().unwrap().bounds();
        let mut rng = crate::rng::Rng::new(4);
        for _ in 0..200 {
            let a = lo[0] + (hi[0] - lo[0]) * rng.below(1000) as f64 / 1000.0 + 0.3;
            let b = lo[1] + (hi[1] - lo[1]) * rng.below(1000) as f64 / 1000.0 - 0.2;
            let u = resolve(&g, &format!("@{a},{b}"), "start").unwrap();
            let d = |q: [f64; 2]| (q[0] - a).hypot(q[1] - b);
            let best = xy.iter().map(|&q| d(q)).fold(f64::INFINITY, f64::min);
            assert_eq!(d(xy[u as usize]), best, "@{a},{b}");
        }
    }

    #[test]
    fn map_coordinates_snap_within_a_kilometre() {
        let mut b = GraphBuilder::new(2, true);
        b.add_edge(0, 1, 1.0).unwrap();
        b.set_coords(0, 24.9384, 60.1699);
        b.set_coords(1, 24.9500, 60.1700);
        b.set_osm_id(0, 42);
        b.set_osm_id(1, 43);
        let g = b.build();
        assert_eq!(resolve(&g, "@60.1699,24.9390", "start").unwrap(), 0);
        assert_eq!(resolve(&g, "osm:43", "start").unwrap(), 1);
        let far = resolve(&g, "@61.0,25.0", "start").unwrap_err().to_string();
        assert!(far.contains("m away"), "{far}");
        assert!(
            resolve(&g, "osm:44", "start")
                .unwrap_err()
                .to_string()
                .contains("no node has OSM id 44")
        );
        // A converted graph: bare integers are node ids.
        assert_eq!(resolve(&g, "1", "start").unwrap(), 1);
    }

    #[test]
    fn bare_integers_are_osm_ids_on_a_graph_read_from_an_extract() {
        let mut b = GraphBuilder::new(3, true);
        b.add_edge(0, 1, 1.0).unwrap();
        b.add_edge(1, 2, 1.0).unwrap();
        for (u, osm) in [(0, 5001), (1, 2), (2, -7)] {
            b.set_coords(u, 24.9 + u as f64 * 1e-3, 60.17);
            b.set_osm_id(u, osm);
        }
        b.set_native_osm_ids();
        let g = b.build();
        assert!(g.has_native_osm_ids());
        assert_eq!(resolve(&g, "5001", "start").unwrap(), 0);
        assert_eq!(resolve(&g, "2", "start").unwrap(), 1);
        assert_eq!(resolve(&g, "-7", "start").unwrap(), 2);
        assert_eq!(resolve(&g, "osm:5001", "start").unwrap(), 0);
        let e = resolve(&g, "0", "--dest").unwrap_err().to_string();
        assert!(
            e.contains("--dest")
                && e.contains("no node has OSM id 0")
                && e.contains("bare integer"),
            "{e}"
        );
        assert!(
            resolve(&g, "x1", "start")
                .unwrap_err()
                .to_string()
                .contains("OSM node id")
        );
        // Derived graphs keep the meaning; the JSON form of the graph does not.
        assert!(g.reversed().has_native_osm_ids());
        assert!(g.restricted(&[], |_, _| false).has_native_osm_ids());
        let json = crate::formats::json::JsonGraph::from_graph(&g)
            .build()
            .unwrap();
        assert!(json.has_osm_ids() && !json.has_native_osm_ids());
        assert_eq!(resolve(&json, "2", "start").unwrap(), 2);
    }
}

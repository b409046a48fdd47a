//! A spatial index of a graph's node coordinates, for snapping `@LAT,LON` / `@X,Y`
//! node references to the nearest node ([`crate::noderef`]).
//!
//! An R*-tree ([`rstar`]) bulk-loaded once per graph, on first use
//! ([`Graph::spatial_index`](crate::Graph::spatial_index)): O(n log n) to build, O(log n) a query, against the
//! O(n) scan of every node it replaces.
//!
//! On maps (graphs with OSM ids, coordinates `[lon, lat]`) the tree holds each node as
//! a 3-D unit vector on the sphere, not as a lon/lat pair: the straight-line (chord)
//! distance between unit vectors grows strictly with the great-circle distance, so the
//! nearest node by chord is the nearest node by haversine, with no seam at the
//! antimeridian (lon 180° = −180°) and no distortion near the poles, where a lon/lat
//! box would be wrong. On planar graphs the tree holds `[x, y]` and the distance is
//! Euclidean. Ties (several nodes at the same distance) go to the smallest node id,
//! as the linear scan did.

use rstar::RTree;
use rstar::primitives::GeomWithData;

use crate::graph::NodeId;

/// The nearest-node index of one graph's coordinates.
pub struct SpatialIndex {
    kind: Kind,
    /// The bounding box of the coordinates as given (`[x, y]` or `[lon, lat]`).
    lo: [f64; 2],
    hi: [f64; 2],
}

enum Kind {
    Sphere(RTree<GeomWithData<[f64; 3], NodeId>>),
    Plane(RTree<GeomWithData<[f64; 2], NodeId>>),
}

impl std::fmt::Debug for SpatialIndex {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SpatialIndex")
            .field("sphere", &self.is_sphere())
            .field("nodes", &self.len())
            .field("lo", &self.lo)
            .field("hi", &self.hi)
            .finish()
    }
}

/// The unit vector of a `[lon, lat]` point in degrees.
fn unit([lon, lat]: [f64; 2]) -> [f64; 3] {
    let (lo, la) = (lon.to_radians(), lat.to_radians());
    [la.cos() * lo.cos(), la.cos() * lo.sin(), la.sin()]
}

impl SpatialIndex {
    /// The index of `xy`: on the sphere when `sphere` (`[lon, lat]` in degrees),
    /// else in the plane.
    ///
    /// # Complexity
    /// O(n log n) (rstar's bulk load).
    pub fn new(xy: &[[f64; 2]], sphere: bool) -> SpatialIndex {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for q in xy {
            for k in 0..2 {
                lo[k] = lo[k].min(q[k]);
                hi[k] = hi[k].max(q[k]);
            }
        }
        let kind = if sphere {
            Kind::Sphere(RTree::bulk_load(
                xy.iter()
                    .enumerate()
                    .map(|(u, &p)| GeomWithData::new(unit(p), u as NodeId))
                    .collect(),
            ))
        } else {
            Kind::Plane(RTree::bulk_load(
                xy.iter()
                    .enumerate()
                    .map(|(u, &p)| GeomWithData::new(p, u as NodeId))
                    .collect(),
            ))
        };
        SpatialIndex { kind, lo, hi }
    }

    /// Whether distances are on the sphere (a map) rather than in the plane.
    pub fn is_sphere(&self) -> bool {
        matches!(self.kind, Kind::Sphere(_))
    }

    /// Number of indexed nodes.
    pub fn len(&self) -> usize {
        match &self.kind {
            Kind::Sphere(t) => t.size(),
            Kind::Plane(t) => t.size(),
        }
    }

    /// Whether no node is indexed.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The bounding box of the coordinates, `(lo, hi)`.
    pub fn bounds(&self) -> ([f64; 2], [f64; 2]) {
        (self.lo, self.hi)
    }

    /// The nearest node to `p` (`[lon, lat]` on the sphere, `[x, y]` in the plane): by
    /// great-circle distance on the sphere, Euclidean in the plane; the smallest id
    /// among equally near nodes; `None` when the index is empty.
    ///
    /// # Complexity
    /// O(log n) expected.
    pub fn nearest(&self, p: [f64; 2]) -> Option<NodeId> {
        match &self.kind {
            Kind::Sphere(t) => t.nearest_neighbors(&unit(p)).iter().map(|g| g.data).min(),
            Kind::Plane(t) => t.nearest_neighbors(&p).iter().map(|g| g.data).min(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formats::osm::haversine_m;

    /// The linear scan the index replaces, as the oracle.
    fn scan(xy: &[[f64; 2]], dist: impl Fn([f64; 2]) -> f64) -> (NodeId, f64) {
        let mut best = (0, f64::INFINITY);
        for (u, &q) in xy.iter().enumerate() {
            let d = dist(q);
            if d < best.1 {
                best = (u as NodeId, d);
            }
        }
        best
    }

    #[test]
    fn planar_nearest_matches_a_linear_scan() {
        let mut rng = crate::rng::Rng::new(11);
        let xy: Vec<[f64; 2]> = (0..2000)
            .map(|_| [rng.below(1000) as f64, rng.below(1000) as f64])
            .collect();
        let index = SpatialIndex::new(&xy, false);
        assert_eq!(index.len(), 2000);
        for _ in 0..300 {
            let p = [rng.below(1100) as f64 - 50.0, rng.below(1100) as f64 - 50.0];
            let u = index.nearest(p).unwrap();
            let d = (xy[u as usize][0] - p[0]).hypot(xy[u as usize][1] - p[1]);
            let (v, e) = scan(&xy, |q| (q[0] - p[0]).hypot(q[1] - p[1]));
            // Integer grid points tie often: both take the smallest id.
            assert_eq!((u, d), (v, e), "at {p:?}");
        }
    }

    #[test]
    fn sphere_nearest_matches_haversine_across_the_antimeridian_and_poles() {
        let mut rng = crate::rng::Rng::new(12);
        // Points near the antimeridian, near both poles, and anywhere.
        let mut xy: Vec<[f64; 2]> = Vec::new();
        for _ in 0..1500 {
            let lon = rng.below(3_600_000) as f64 / 10_000.0 - 180.0;
            let lat = rng.below(1_800_000) as f64 / 10_000.0 - 90.0;
            xy.push([lon, lat]);
        }
        for k in 0..50 {
            let f = f64::from(k) / 1000.0;
            xy.push([179.99 - f, 10.0 + f]);
            xy.push([-179.99 + f, 10.0 - f]);
            xy.push([f * 3000.0 - 75.0, 89.99 - f]);
            xy.push([f * 3000.0 - 75.0, -89.99 + f]);
        }
        let index = SpatialIndex::new(&xy, true);
        let mut queries = vec![
            [180.0, 10.0],
            [-180.0, 10.0],
            [179.999, 10.02],
            [-179.999, 9.98],
            [0.0, 90.0],
            [123.0, -90.0],
        ];
        for _ in 0..200 {
            queries.push([
                rng.below(3_600_000) as f64 / 10_000.0 - 180.0,
                rng.below(1_800_000) as f64 / 10_000.0 - 90.0,
            ]);
        }
        for p in queries {
            let u = index.nearest(p).unwrap();
            let d = haversine_m(p, xy[u as usize]);
            let (v, e) = scan(&xy, |q| haversine_m(p, q));
            assert!(
                u == v || (d - e).abs() <= 1e-6 * e.max(1.0),
                "at {p:?}: index {u} at {d} m, scan {v} at {e} m"
            );
            assert!((d - e).abs() <= 1e-6 * e.max(1.0), "at {p:?}: {d} vs {e}");
        }
        // Across the seam: a point just east of 180° finds its neighbour just west.
        let u = index.nearest([-179.9899, 10.0]).unwrap();
        let d = haversine_m([-179.9899, 10.0], xy[u as usize]);
        assert!(
            xy[u as usize][0] < -179.9 && d < 1000.0,
            "{:?} {d}",
            xy[u as usize]
        );
        let u = index.nearest([179.9899, 10.0]).unwrap();
        assert!(xy[u as usize][0] > 179.9);
    }

    #[test]
    fn an_empty_index_has_no_nearest_node() {
        assert!(SpatialIndex::new(&[], true).nearest([0.0, 0.0]).is_none());
        assert!(SpatialIndex::new(&[], false).is_empty());
    }
}

//! Pictures of solutions: the graph, start, destination, mandatory nodes and the path in
//! order, as a hand-written SVG (the library behind `copath solve --svg`).
//!
//! Nodes are placed at their coordinates when the graph has them (y pointing up, as on
//! a map), else by [`layout`]: classical multidimensional scaling of the shortest-path
//! costs refined by stress majorization for graphs of up to [`LAYOUT_MAX_NODES`]
//! nodes, a circle beyond, then spread so that no two nodes bunch together. The path
//! is drawn step by step, one `<path class="step">` per arc; each arc the path drives
//! carries one arrow 60% along it however often it is driven, and an edge driven both
//! ways is drawn as two lanes side by side, one per direction. Arcs with a shape (an
//! OpenStreetMap extract simplified to its junctions, [`Graph::arc_geometry`]) are
//! drawn along their shape points, graph edges as `<polyline>` and path steps as
//! polylines with the arrow on a separate `<path class="arrow">` on their middle
//! segment. The mandatory nodes
//! carry their position in the service order; nodes are labelled with their names when
//! the graph has them. On a complete or nearly complete graph (TSPLIB's, distance
//! matrices) the graph's own edges would hide everything: only the path is drawn.
//!
//! Every element that stands for a node or a step names it (`data-node`, `data-from`,
//! `data-to`, `data-step`), so the picture can be checked by a program.
//!
//! # Example
//! ```no_run
//! use copath::prelude::*;
//! copath::link_plugins();
//! let instance = Instance::load("examples/instances/town.json".as_ref())?;
//! let dp = Registry::global()?.build_strategy("dp", &PluginOptions::new())?;
//! let report = solve(&instance, dp.as_ref(), None, Limits::NONE)?;
//! let svg = copath_tools::draw::solution_svg(&instance, &report);
//! assert!(svg.contains("class=\"step\""));
//! # Ok::<(), copath::Error>(())
//! ```
//!
//! ## References
//! - W. S. Torgerson, "Multidimensional scaling: I. Theory and method",
//!   Psychometrika 17, 1952 (classical MDS).
//! - E. R. Gansner, Y. Koren, S. North, "Graph drawing by stress majorization",
//!   Graph Drawing 2004.

use std::fmt::Write as _;

use copath_framework::rng::Rng;
use copath_framework::{Dijkstra, Graph, Instance, NodeId, Problem, SolveReport};

/// Graphs without coordinates up to this size get a stress layout (O(n²) memory and
/// time per iteration); larger ones a circle.
pub const LAYOUT_MAX_NODES: usize = 1000;

/// Above this many arcs only the path's arcs are drawn (a picture of millions of lines
/// helps nobody); above [`MAX_DRAWN_NODES`] nodes only the terminals and the path's
/// nodes.
pub const MAX_DRAWN_ARCS: usize = 40_000;

/// See [`MAX_DRAWN_ARCS`].
pub const MAX_DRAWN_NODES: usize = 10_000;

/// Node positions for drawing `g`: its coordinates, or a layout of its shortest-path
/// costs (see the module documentation). Deterministic.
///
/// # Complexity
/// With coordinates O(n); else O(n (n + m) log n + n² · iterations) up to
/// [`LAYOUT_MAX_NODES`] nodes, O(n) beyond.
pub fn layout(g: &Graph) -> Vec<[f64; 2]> {
    if let Some(c) = g.coords() {
        return c.to_vec();
    }
    let n = g.node_count();
    if !(3..=LAYOUT_MAX_NODES).contains(&n) {
        return circle(n);
    }
    let d = distances(g);
    let mut x = classical_mds(&d, n);
    stress_majorization(&d, n, &mut x, if n <= 200 { 200 } else { 40 });
    if x.iter().any(|p| !p[0].is_finite() || !p[1].is_finite()) {
        return circle(n);
    }
    spread(&mut x);
    x
}

/// The least distance between two nodes of a layout, as a fraction of the spacing
/// `n` nodes would have spread evenly over the layout's bounding box.
pub const MIN_SEPARATION: f64 = 0.3;

/// Pushes apart nodes closer than [`MIN_SEPARATION`] of the even spacing, a few sweeps
/// of pairwise moves: a metric layout puts nodes joined by cheap edges (or at equal
/// cost from everything) on top of each other, which a picture cannot show.
fn spread(x: &mut [[f64; 2]]) {
    let n = x.len();
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in x.iter() {
        for a in 0..2 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    let side = (hi[0] - lo[0]).max(hi[1] - lo[1]);
    if side.is_nan() || side <= 0.0 {
        return;
    }
    let want = MIN_SEPARATION * side / (n as f64).sqrt();
    for sweep in 0..100 {
        let mut moved = false;
        for i in 0..n {
            for j in i + 1..n {
                let (dx, dy) = (x[j][0] - x[i][0], x[j][1] - x[i][1]);
                let len = dx.hypot(dy);
                // Slightly more than asked, so the sweeps settle.
                if len >= want {
                    continue;
                }
                moved = true;
                let (ux, uy) = if len > 1e-12 * side {
                    (dx / len, dy / len)
                } else {
                    // Same place: a direction that depends only on the pair.
                    let a = (i * 7 + j * 13 + sweep) as f64;
                    (a.cos(), a.sin())
                };
                let push = 0.5 * (1.05 * want - len);
                x[i][0] -= push * ux;
                x[i][1] -= push * uy;
                x[j][0] += push * ux;
                x[j][1] += push * uy;
            }
        }
        if !moved {
            break;
        }
    }
}

/// Whether `g` has at least half of all possible arcs (and more than a handful of
/// nodes): drawing its edges would cover the picture.
pub fn is_dense(g: &Graph) -> bool {
    let n = g.node_count();
    let possible = (n * n.saturating_sub(1)) as f64;
    let arcs = g.arc_count() as f64;
    n > 8 && arcs >= 0.5 * possible
}

/// `n` points on a circle.
fn circle(n: usize) -> Vec<[f64; 2]> {
    (0..n)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / n.max(1) as f64;
            [a.cos(), a.sin()]
        })
        .collect()
}

/// Symmetric shortest-path costs, row-major; unreachable pairs get 1.5 × the largest
/// finite cost (so components sit apart but on the picture); all-zero costs count as
/// hops.
fn distances(g: &Graph) -> Vec<f64> {
    let n = g.node_count();
    let mut d = vec![f64::INFINITY; n * n];
    let mut dij = Dijkstra::new(n);
    for s in 0..n {
        dij.run(g, s as NodeId, &[]);
        for t in 0..n {
            let v = dij.dist(t as NodeId);
            // Symmetrize: the cheaper direction (a layout has no direction).
            d[s * n + t] = d[s * n + t].min(v);
            d[t * n + s] = d[t * n + s].min(v);
        }
    }
    let max = d
        .iter()
        .copied()
        .filter(|v| v.is_finite())
        .fold(0.0f64, f64::max);
    let fill = if max > 0.0 { 1.5 * max } else { 1.0 };
    for (i, v) in d.iter_mut().enumerate() {
        if !v.is_finite() {
            *v = fill;
        } else if *v <= 0.0 && i / n != i % n {
            // Distinct nodes at cost 0 would be drawn on top of each other.
            *v = fill * 1e-3;
        }
    }
    d
}

/// Classical MDS (Torgerson): the top two eigenvectors of the double-centred squared
/// distances, by power iteration from a fixed start.
fn classical_mds(d: &[f64], n: usize) -> Vec<[f64; 2]> {
    let nf = n as f64;
    let sq: Vec<f64> = d.iter().map(|v| v * v).collect();
    let row: Vec<f64> = (0..n)
        .map(|i| sq[i * n..(i + 1) * n].iter().sum::<f64>() / nf)
        .collect();
    let total = row.iter().sum::<f64>() / nf;
    let b: Vec<f64> = (0..n * n)
        .map(|k| -0.5 * (sq[k] - row[k / n] - row[k % n] + total))
        .collect();
    let mut rng = Rng::new(0x6d64_735f_6c61_796f);
    let mut axes: Vec<(Vec<f64>, f64)> = Vec::with_capacity(2);
    for _ in 0..2 {
        let mut v: Vec<f64> = (0..n).map(|_| rng.unit_f64() - 0.5).collect();
        let mut lambda = 0.0;
        for _ in 0..300 {
            for (u, _) in &axes {
                let dot: f64 = v.iter().zip(u).map(|(a, b)| a * b).sum();
                v.iter_mut().zip(u).for_each(|(a, b)| *a -= dot * b);
            }
            let w: Vec<f64> = (0..n)
                .map(|i| {
                    b[i * n..(i + 1) * n]
                        .iter()
                        .zip(&v)
                        .map(|(a, x)| a * x)
                        .sum()
                })
                .collect();
            let norm = w.iter().map(|x| x * x).sum::<f64>().sqrt();
            if norm == 0.0 {
                break;
            }
            lambda = w.iter().zip(&v).map(|(a, b)| a * b).sum::<f64>();
            v = w.into_iter().map(|x| x / norm).collect();
        }
        axes.push((v, lambda.max(0.0)));
    }
    (0..n)
        .map(|i| {
            [
                axes[0].0[i] * axes[0].1.sqrt(),
                axes[1].0[i] * axes[1].1.sqrt(),
            ]
        })
        .collect()
}

/// Stress majorization with weights d⁻², node by node (Gansner, Koren and North).
fn stress_majorization(d: &[f64], n: usize, x: &mut [[f64; 2]], iterations: usize) {
    for _ in 0..iterations {
        for i in 0..n {
            let (mut num, mut den) = ([0.0f64; 2], 0.0f64);
            for j in (0..n).filter(|&j| j != i) {
                let dij = d[i * n + j];
                let w = 1.0 / (dij * dij);
                let (dx, dy) = (x[i][0] - x[j][0], x[i][1] - x[j][1]);
                let len = (dx * dx + dy * dy).sqrt();
                let (ux, uy) = if len > 0.0 {
                    (dx / len, dy / len)
                } else {
                    (1.0, 0.0)
                };
                num[0] += w * (x[j][0] + dij * ux);
                num[1] += w * (x[j][1] + dij * uy);
                den += w;
            }
            if den > 0.0 {
                x[i] = [num[0] / den, num[1] / den];
            }
        }
    }
}

/// Escapes text for XML.
fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Maps layout coordinates into the picture: uniform scale, a margin, y flipped when
/// the coordinates are real (map convention: y up).
struct View {
    x0: f64,
    y0: f64,
    scale: f64,
    height: f64,
    flip: bool,
}

const MARGIN: f64 = 40.0;
/// How far each lane of an edge driven both ways sits from the edge, in pixels.
const LANE: f64 = 2.5;
const LEGEND_WIDTH: f64 = 240.0;
const CAPTION: f64 = 36.0;

impl View {
    fn new(points: &[[f64; 2]], flip: bool) -> (View, f64, f64) {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in points {
            for a in 0..2 {
                lo[a] = lo[a].min(p[a]);
                hi[a] = hi[a].max(p[a]);
            }
        }
        if !lo[0].is_finite() {
            lo = [0.0; 2];
            hi = [1.0; 2];
        }
        let (w, h) = ((hi[0] - lo[0]).max(1e-9), (hi[1] - lo[1]).max(1e-9));
        let scale = (760.0 / w).min(640.0 / h);
        let (pw, ph) = (w * scale, h * scale);
        let view = View {
            x0: lo[0],
            y0: lo[1],
            scale,
            height: ph,
            flip,
        };
        let width = pw.max(200.0) + 2.0 * MARGIN + LEGEND_WIDTH;
        let height = ph.max(200.0) + 2.0 * MARGIN + CAPTION;
        (view, width, height)
    }

    fn at(&self, p: [f64; 2]) -> (f64, f64) {
        let x = MARGIN + (p[0] - self.x0) * self.scale;
        let y = (p[1] - self.y0) * self.scale;
        let y = if self.flip { self.height - y } else { y };
        (round(x), round(CAPTION + MARGIN + y))
    }
}

/// A cost for the caption: six significant digits, no trailing zeros.
fn short(c: f64) -> String {
    let s = crate::bench::significant(c, 6);
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// Two decimals: plenty for a picture, and stable text.
fn round(v: f64) -> f64 {
    (v * 100.0).round() / 100.0
}

const PATH_COLOUR: &str = "#d62728";
const START_COLOUR: &str = "#2ca02c";
const DEST_COLOUR: &str = "#7b3294";
const MANDATORY_COLOUR: &str = "#ff9f1c";

/// The picture of `report` on `instance`: the graph, start (green square, `S`),
/// destination (purple square, `D`), mandatory nodes (orange discs numbered by their
/// position in the service order) and the path, arc by arc with arrows. Without a path
/// (an infeasible or unknown report), the instance alone.
pub fn solution_svg(instance: &Instance, report: &SolveReport) -> String {
    let g = &instance.graph();
    let problem = Problem::new(instance);
    let pos = layout(g);
    let n = g.node_count();
    // Arc shapes (a simplified map's roads) may reach outside the nodes' box.
    let view_points: std::borrow::Cow<'_, [[f64; 2]]> = if g.has_geometry() {
        let mut all = pos.clone();
        for u in 0..n as NodeId {
            for &v in g.neighbors(u) {
                all.extend_from_slice(g.arc_geometry(u, v));
            }
        }
        all.into()
    } else {
        pos.as_slice().into()
    };
    let (view, width, height) = View::new(&view_points, g.coords().is_some());
    let path: &[NodeId] = report.path.as_deref().unwrap_or(&[]);
    let mut order_of = std::collections::HashMap::new();
    for (k, &m) in report.order.iter().flatten().enumerate() {
        order_of.entry(m).or_insert(k + 1);
    }
    let mut s = String::with_capacity(4096 + 80 * g.arc_count().min(MAX_DRAWN_ARCS));
    let _ = writeln!(
        s,
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width:.0}\" height=\"{height:.0}\" viewBox=\"0 0 {width:.0} {height:.0}\" font-family=\"DejaVu Sans, Verdana, sans-serif\">"
    );
    let cost = report
        .cost
        .map_or_else(|| "no path".to_string(), |c| format!("cost {}", short(c)));
    let caption = format!(
        "{} — {}, {} (|M| = {}, {})",
        instance.name(),
        report.status,
        cost,
        problem.mandatory().len(),
        report.strategy
    );
    let _ = writeln!(s, "<title>{}</title>", escape(&caption));
    let _ = writeln!(
        s,
        "<defs><marker id=\"arrow\" viewBox=\"0 0 10 10\" refX=\"5\" refY=\"5\" markerWidth=\"5\" markerHeight=\"5\" orient=\"auto\"><path d=\"M0,0 L10,5 L0,10 z\" fill=\"{PATH_COLOUR}\"/></marker></defs>"
    );
    let _ = writeln!(s, "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>");
    let _ = writeln!(
        s,
        "<text x=\"{MARGIN}\" y=\"26\" font-size=\"16\">{}</text>",
        escape(&caption)
    );

    // Graph arcs, each undirected edge once; none on a (nearly) complete graph.
    let dense = is_dense(g);
    let draw_arcs = !dense && g.arc_count() <= MAX_DRAWN_ARCS;
    s.push_str("<g id=\"edges\" stroke=\"#b8b8b8\" stroke-width=\"1.2\">\n");
    if draw_arcs {
        for u in 0..n as NodeId {
            for &v in g.neighbors(u) {
                if g.is_directed() || u < v {
                    let (x1, y1) = view.at(pos[u as usize]);
                    let (x2, y2) = view.at(pos[v as usize]);
                    let shape = g.arc_geometry(u, v);
                    if shape.is_empty() {
                        let _ = writeln!(
                            s,
                            "<line data-from=\"{u}\" data-to=\"{v}\" x1=\"{x1}\" y1=\"{y1}\" x2=\"{x2}\" y2=\"{y2}\"/>"
                        );
                    } else {
                        // The road's shape between its two junctions.
                        let mut points = format!("{x1},{y1}");
                        for &p in shape {
                            let (x, y) = view.at(p);
                            let _ = write!(points, " {x},{y}");
                        }
                        let _ = write!(points, " {x2},{y2}");
                        let _ = writeln!(
                            s,
                            "<polyline data-from=\"{u}\" data-to=\"{v}\" points=\"{points}\" fill=\"none\"/>"
                        );
                    }
                }
            }
        }
    }
    s.push_str("</g>\n");

    // The path, step by step. Each arc gets one arrow 60% along it, on its first step
    // only; an edge driven both ways gets two lanes, each shifted to its right.
    let _ = writeln!(
        s,
        "<g id=\"path\" stroke=\"{PATH_COLOUR}\" stroke-width=\"3\" fill=\"none\" stroke-linecap=\"round\" opacity=\"0.85\">"
    );
    let driven: std::collections::HashSet<(NodeId, NodeId)> =
        path.windows(2).map(|w| (w[0], w[1])).collect();
    let mut arrowed = std::collections::HashSet::new();
    for (i, w) in path.windows(2).enumerate() {
        let (u, v) = (w[0], w[1]);
        let (mut x1, mut y1) = view.at(pos[u as usize]);
        let (mut x2, mut y2) = view.at(pos[v as usize]);
        let len = (x2 - x1).hypot(y2 - y1);
        if u != v && driven.contains(&(v, u)) && len > 0.0 {
            // The right-hand normal of the direction (screen y points down).
            let (nx, ny) = (-(y2 - y1) / len * LANE, (x2 - x1) / len * LANE);
            (x1, y1, x2, y2) = (
                round(x1 + nx),
                round(y1 + ny),
                round(x2 + nx),
                round(y2 + ny),
            );
        }
        let first = arrowed.insert((u, v));
        let shape = g.arc_geometry(u, v);
        if !shape.is_empty() {
            // A shaped arc (a simplified map's road): the polyline through its shape
            // points, shifted as its chord is, and the arrow on its middle segment.
            let (dx, dy) = (
                x1 - view.at(pos[u as usize]).0,
                y1 - view.at(pos[u as usize]).1,
            );
            let mut pts = vec![(x1, y1)];
            pts.extend(shape.iter().map(|&p| {
                let (x, y) = view.at(p);
                (round(x + dx), round(y + dy))
            }));
            pts.push((x2, y2));
            let mut d = format!("M {x1} {y1}");
            for &(x, y) in &pts[1..] {
                let _ = write!(d, " L {x} {y}");
            }
            let _ = writeln!(
                s,
                "<path class=\"step\" data-step=\"{i}\" data-from=\"{u}\" data-to=\"{v}\" d=\"{d}\"/>"
            );
            if first {
                let k = (pts.len() - 1) / 2;
                let ((ax, ay), (bx, by)) = (pts[k], pts[k + 1]);
                let (mx, my) = (round(ax + 0.6 * (bx - ax)), round(ay + 0.6 * (by - ay)));
                let _ = writeln!(
                    s,
                    "<path class=\"arrow\" data-step=\"{i}\" d=\"M {ax} {ay} L {mx} {my} L {bx} {by}\" marker-mid=\"url(#arrow)\"/>"
                );
            }
            continue;
        }
        let (mx, my) = (round(x1 + 0.6 * (x2 - x1)), round(y1 + 0.6 * (y2 - y1)));
        let marker = if first {
            " marker-mid=\"url(#arrow)\""
        } else {
            ""
        };
        let _ = writeln!(
            s,
            "<path class=\"step\" data-step=\"{i}\" data-from=\"{u}\" data-to=\"{v}\" d=\"M {x1} {y1} L {mx} {my} L {x2} {y2}\"{marker}/>"
        );
    }
    s.push_str("</g>\n");

    // Nodes: plain ones small and grey, then mandatory, start and dest on top.
    let on_path: std::collections::HashSet<NodeId> = path.iter().copied().collect();
    let mandatory: std::collections::HashSet<NodeId> =
        problem.mandatory().iter().copied().collect();
    let labels = n <= 100;
    // A node's label: its name when the graph has one, else its id.
    let label = |u: NodeId| g.name(u).map_or_else(|| u.to_string(), escape);
    s.push_str("<g id=\"nodes\" font-size=\"10\" text-anchor=\"middle\">\n");
    for u in 0..n as NodeId {
        let special = u == problem.start() || u == problem.dest() || mandatory.contains(&u);
        if special || (n > MAX_DRAWN_NODES && !on_path.contains(&u)) {
            continue;
        }
        let (x, y) = view.at(pos[u as usize]);
        let _ = writeln!(
            s,
            "<circle class=\"node\" data-node=\"{u}\" cx=\"{x}\" cy=\"{y}\" r=\"4\" fill=\"#777\"/>"
        );
        if labels {
            let _ = writeln!(
                s,
                "<text class=\"label\" data-label=\"{u}\" x=\"{}\" y=\"{}\" fill=\"#666\">{}</text>",
                round(x + 9.0),
                round(y - 6.0),
                label(u)
            );
        }
    }
    for &m in problem.mandatory() {
        let (x, y) = view.at(pos[m as usize]);
        let k = order_of
            .get(&m)
            .map_or_else(String::new, ToString::to_string);
        let _ = writeln!(
            s,
            "<circle class=\"mandatory\" data-node=\"{m}\" data-order=\"{k}\" cx=\"{x}\" cy=\"{y}\" r=\"11\" fill=\"{MANDATORY_COLOUR}\" stroke=\"#8a5200\" stroke-width=\"1.5\"/>"
        );
        let _ = writeln!(
            s,
            "<text x=\"{x}\" y=\"{}\" font-size=\"12\" font-weight=\"bold\">{k}</text>",
            round(y + 4.0)
        );
        if labels || g.name(m).is_some() {
            let _ = writeln!(
                s,
                "<text class=\"label\" data-label=\"{m}\" x=\"{}\" y=\"{}\" fill=\"#666\">{}</text>",
                round(x + 14.0),
                round(y - 10.0),
                label(m)
            );
        }
    }
    let terminals: Vec<(NodeId, &str, &str, &str)> = if problem.start() == problem.dest() {
        vec![(problem.start(), "start dest", "S/D", START_COLOUR)]
    } else {
        vec![
            (problem.start(), "start", "S", START_COLOUR),
            (problem.dest(), "dest", "D", DEST_COLOUR),
        ]
    };
    for (u, class, mark, colour) in terminals {
        let (x, y) = view.at(pos[u as usize]);
        let _ = writeln!(
            s,
            "<rect class=\"{class}\" data-node=\"{u}\" x=\"{}\" y=\"{}\" width=\"24\" height=\"24\" rx=\"3\" fill=\"{colour}\"/>",
            round(x - 12.0),
            round(y - 12.0)
        );
        let _ = writeln!(
            s,
            "<text x=\"{x}\" y=\"{}\" font-size=\"12\" font-weight=\"bold\" fill=\"white\">{mark}</text>",
            round(y + 4.0)
        );
        if labels || g.name(u).is_some() {
            let _ = writeln!(
                s,
                "<text class=\"label\" data-label=\"{u}\" x=\"{}\" y=\"{}\" fill=\"#666\">{}</text>",
                round(x + 16.0),
                round(y - 13.0),
                label(u)
            );
        }
    }
    s.push_str("</g>\n");

    // Legend.
    let lx = width - LEGEND_WIDTH + 10.0;
    let ly = CAPTION + MARGIN;
    let _ = writeln!(s, "<g id=\"legend\" font-size=\"13\">");
    let _ = writeln!(
        s,
        "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"white\" stroke=\"#aaa\"/>",
        lx - 10.0,
        ly - 20.0,
        LEGEND_WIDTH - 20.0,
        if draw_arcs { 150.0 } else { 170.0 }
    );
    let item = |s: &mut String, row: f64, shape: String, text: &str| {
        let y = ly + row * 26.0;
        let _ = writeln!(s, "{}", shape.replace("{Y}", &format!("{}", y - 5.0)));
        let _ = writeln!(
            s,
            "<text x=\"{}\" y=\"{}\">{}</text>",
            lx + 32.0,
            y,
            escape(text)
        );
    };
    item(
        &mut s,
        0.0,
        format!(
            "<rect x=\"{}\" y=\"{{Y}}\" width=\"14\" height=\"14\" transform=\"translate(0,-7)\" fill=\"{START_COLOUR}\"/>",
            lx + 4.0
        ),
        "start (S)",
    );
    item(
        &mut s,
        1.0,
        format!(
            "<rect x=\"{}\" y=\"{{Y}}\" width=\"14\" height=\"14\" transform=\"translate(0,-7)\" fill=\"{DEST_COLOUR}\"/>",
            lx + 4.0
        ),
        "destination (D)",
    );
    item(
        &mut s,
        2.0,
        format!(
            "<circle cx=\"{}\" cy=\"{{Y}}\" r=\"8\" fill=\"{MANDATORY_COLOUR}\"/>",
            lx + 11.0
        ),
        "mandatory (service order)",
    );
    item(
        &mut s,
        3.0,
        format!(
            "<line x1=\"{}\" y1=\"{{Y}}\" x2=\"{}\" y2=\"{{Y}}\" stroke=\"{PATH_COLOUR}\" stroke-width=\"3\"/>",
            lx,
            lx + 24.0
        ),
        "path",
    );
    item(
        &mut s,
        4.0,
        format!(
            "<line x1=\"{}\" y1=\"{{Y}}\" x2=\"{}\" y2=\"{{Y}}\" stroke=\"#b8b8b8\" stroke-width=\"1.2\"/>",
            lx,
            lx + 24.0
        ),
        "graph edge",
    );
    if dense {
        item(
            &mut s,
            5.0,
            String::new(),
            "(complete graph: edges not drawn)",
        );
    } else if !draw_arcs {
        item(
            &mut s,
            5.0,
            String::new(),
            &format!("({} arcs not drawn)", g.arc_count()),
        );
    }
    s.push_str("</g>\n</svg>\n");
    s
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use copath_framework::GraphBuilder;

    fn cycle(n: usize) -> Graph {
        let mut b = GraphBuilder::new(n, false);
        for i in 0..n {
            b.add_edge(i, (i + 1) % n, 1.0).unwrap();
        }
        b.build()
    }

    fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
        ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
    }

    #[test]
    fn layout_of_a_cycle_is_round_and_deterministic() {
        let g = cycle(12);
        let p = layout(&g);
        assert_eq!(p, layout(&g));
        // Neighbours close, opposite nodes far: the embedding keeps the metric's shape.
        let near = dist(p[0], p[1]);
        let far = dist(p[0], p[6]);
        assert!(far > 2.5 * near, "near {near}, far {far}");
        let c = [
            p.iter().map(|q| q[0]).sum::<f64>() / 12.0,
            p.iter().map(|q| q[1]).sum::<f64>() / 12.0,
        ];
        let r: Vec<f64> = p.iter().map(|&q| dist(q, c)).collect();
        let (lo, hi) = r
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
        assert!(hi < 1.2 * lo, "radii {r:?}");
    }

    #[test]
    fn layout_survives_odd_graphs() {
        for g in [
            GraphBuilder::new(0, false).build(),
            GraphBuilder::new(1, false).build(),
            GraphBuilder::new(2, false).build(),
            // Disconnected, with a zero-cost edge.
            {
                let mut b = GraphBuilder::new(5, true);
                b.add_edge(0, 1, 0.0).unwrap();
                b.add_edge(2, 3, 4.0).unwrap();
                b.build()
            },
        ] {
            let p = layout(&g);
            assert_eq!(p.len(), g.node_count());
            assert!(p.iter().all(|q| q[0].is_finite() && q[1].is_finite()));
        }
        assert_eq!(
            layout(&cycle(LAYOUT_MAX_NODES + 1)).len(),
            LAYOUT_MAX_NODES + 1
        );
    }

    #[test]
    fn captions_show_short_costs() {
        assert_eq!(short(7.0), "7");
        assert_eq!(short(5_816.665_016), "5816.67");
        assert_eq!(short(123_456_789.0), "123456789");
    }

    #[test]
    fn escapes_xml() {
        assert_eq!(escape("a<b & \"c\">"), "a&lt;b &amp; &quot;c&quot;&gt;");
    }
}

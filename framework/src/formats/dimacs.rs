//! DIMACS shortest-path challenge format: `.gr` arcs, optional `.co` coordinates.

use std::path::Path;

use crate::error::{Error, Result};
use crate::graph::{Graph, GraphBuilder, NodeId};

/// The shortest arc line, `a 1 2 0` and its newline: a file of `len` bytes holds at
/// most `(len + 1) / 8` arcs.
const MIN_ARC_LINE: usize = 8;
/// The shortest coordinate line, `v 1 0 0` and its newline.
const MIN_COORD_LINE: usize = 8;
/// Nodes a problem line may declare beyond those its files can name (isolated nodes).
const SPARE_NODES: usize = 1 << 16;

/// Parses a `.gr` file's text (`p sp N M`, `a u v w`, 1-based ids, directed arcs) and,
/// when given, a `.co` file's text (`v id x y`).
///
/// # Errors
/// [`Error::Parse`] naming the file and line at fault.
pub fn parse(gr: &str, gr_path: &Path, co: Option<(&str, &Path)>) -> Result<Graph> {
    let err = |path: &Path, line: usize, m: String| Error::parse(path, format!("line {line}: {m}"));
    let mut builder: Option<GraphBuilder> = None;
    let mut declared_arcs = 0usize;
    let mut arcs = 0usize;
    for (i, line) in gr.lines().enumerate() {
        let lineno = i + 1;
        let mut f = line.split_whitespace();
        match f.next() {
            None | Some("c") => {}
            Some("p") => {
                if builder.is_some() {
                    return Err(err(gr_path, lineno, "second problem line".into()));
                }
                let (kind, n, m) = (f.next(), f.next(), f.next());
                if kind != Some("sp") {
                    return Err(err(gr_path, lineno, "expected `p sp NODES ARCS`".into()));
                }
                let count = |s: Option<&str>, what: &str| -> Result<u64> {
                    let s = s.unwrap_or("");
                    s.parse::<u64>().map_err(|_| {
                        err(
                            gr_path,
                            lineno,
                            format!("bad {what} count `{s}` in problem line `p sp NODES ARCS`"),
                        )
                    })
                };
                let (n, m) = (count(n, "node")?, count(m, "arc")?);
                // Checked against what the files can hold before anything is allocated,
                // so a 20-byte file cannot ask for 10^12 nodes or arcs.
                let max_arcs = (gr.len() + 1) / MIN_ARC_LINE;
                if m > max_arcs as u64 {
                    return Err(err(
                        gr_path,
                        lineno,
                        format!(
                            "problem line declares {m} arcs, but a file of {} bytes holds at most {max_arcs}",
                            gr.len()
                        ),
                    ));
                }
                let co_len = co.map_or(0, |(c, _)| c.len());
                let max_nodes = (2 * max_arcs)
                    .saturating_add((co_len + 1) / MIN_COORD_LINE)
                    .saturating_add(SPARE_NODES)
                    .min(NodeId::MAX as usize);
                if n > max_nodes as u64 {
                    return Err(err(
                        gr_path,
                        lineno,
                        format!(
                            "problem line declares {n} nodes, but its files ({} bytes) can name at most {max_nodes}{}",
                            gr.len() + co_len,
                            if max_nodes == NodeId::MAX as usize {
                                " (copath's node ids are 32-bit)"
                            } else {
                                " (the rest would all be isolated)"
                            }
                        ),
                    ));
                }
                if n == 0 {
                    return Err(err(
                        gr_path,
                        lineno,
                        "problem line declares 0 nodes; a graph needs at least one".into(),
                    ));
                }
                let (n, m) = (n as usize, m as usize);
                declared_arcs = m;
                let mut b = GraphBuilder::new(n, true);
                b.reserve(declared_arcs);
                builder = Some(b);
            }
            Some("a") => {
                let b = builder
                    .as_mut()
                    .ok_or_else(|| err(gr_path, lineno, "arc before the problem line".into()))?;
                let mut num = |what: &str| -> Result<&str> {
                    f.next()
                        .ok_or_else(|| err(gr_path, lineno, format!("arc line misses its {what}")))
                };
                let (u, v, w) = (num("tail")?, num("head")?, num("cost")?);
                let id = |s: &str| -> Result<usize> {
                    match s.parse::<usize>() {
                        Ok(x) if x >= 1 && x <= b.node_count() => Ok(x - 1),
                        _ => Err(err(
                            gr_path,
                            lineno,
                            format!("node `{s}` outside 1..={}", b.node_count()),
                        )),
                    }
                };
                let (u, v) = (id(u)?, id(v)?);
                let c: f64 = w
                    .parse()
                    .map_err(|_| err(gr_path, lineno, format!("cost `{w}` is not a number")))?;
                b.add_edge(u, v, c)
                    .map_err(|e| err(gr_path, lineno, e.to_string()))?;
                arcs += 1;
            }
            Some(other) => {
                return Err(err(gr_path, lineno, format!("unknown line type `{other}`")));
            }
        }
    }
    let mut b = builder.ok_or_else(|| Error::parse(gr_path, "missing problem line `p sp N M`"))?;
    if arcs != declared_arcs {
        return Err(Error::parse(
            gr_path,
            format!("problem line declares {declared_arcs} arcs, file has {arcs}"),
        ));
    }
    if let Some((co, co_path)) = co {
        for (i, line) in co.lines().enumerate() {
            let mut f = line.split_whitespace();
            match f.next() {
                None | Some("c" | "p") => {}
                Some("v") => {
                    let vals: Vec<&str> = f.collect();
                    // `nan` and `inf` parse as floats; coordinates must be finite, as in
                    // every other reader.
                    let coord = |s: Option<&&str>| s.and_then(|s| s.parse::<f64>().ok());
                    let parsed = (
                        vals.first().and_then(|s| s.parse::<usize>().ok()),
                        coord(vals.get(1)),
                        coord(vals.get(2)),
                    );
                    if let (Some(x), Some(y)) = (parsed.1, parsed.2)
                        && !(x.is_finite() && y.is_finite())
                    {
                        return Err(err(
                            co_path,
                            i + 1,
                            format!("coordinates {x} {y} must be finite"),
                        ));
                    }
                    match parsed {
                        (Some(id), Some(x), Some(y)) if id >= 1 && id <= b.node_count() => {
                            b.set_coords(id - 1, x, y);
                        }
                        _ => {
                            return Err(err(
                                co_path,
                                i + 1,
                                "expected `v ID X Y` with ID in range".into(),
                            ));
                        }
                    }
                }
                Some(other) => {
                    return Err(err(co_path, i + 1, format!("unknown line type `{other}`")));
                }
            }
        }
    }
    Ok(b.build())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_arcs_and_coordinates() {
        let gr = "c tiny\np sp 3 2\na 1 2 5\na 2 3 7\n";
        let co = "p aux sp co 3\nv 1 0 0\nv 2 1 0\nv 3 2 0\n";
        let g = parse(gr, Path::new("t.gr"), Some((co, Path::new("t.co")))).unwrap();
        assert!(g.is_directed());
        assert_eq!(g.arc_cost(0, 1), Some(5.0));
        assert_eq!(g.arc_cost(1, 0), None);
        assert_eq!(g.coords().unwrap()[2], [2.0, 0.0]);
    }

    #[test]
    fn bad_costs_and_counts() {
        for (gr, needle) in [
            ("p sp 2 1\na 1 2 nan\n", "NaN"),
            ("p sp 2 1\na 1 2 inf\n", "inf"),
            ("p sp 2 1\na 1 2 -4\n", "negative"),
            ("p sp 2 1\na 1 3 4\n", "outside 1..=2"),
            ("p sp 2 2\na 1 2 4\n", "declares 2 arcs"),
            ("a 1 2 4\n", "before the problem line"),
            ("p sp 3 99999999999\na 1 2 4\n", "27 bytes holds at most 3"),
            ("p sp 99999999999 1\na 1 2 4\n", "can name at most"),
            ("p sp 18446744073709551616 1\n", "bad node count"),
            ("p sp 0 0\n", "at least one"),
        ] {
            let e = parse(gr, Path::new("t.gr"), None).unwrap_err().to_string();
            assert!(e.contains(needle), "{e}");
            assert!(e.starts_with("t.gr"), "{e}");
        }
    }

    #[test]
    fn coordinates_must_be_finite() {
        for co in [
            "v 1 nan 0\nv 2 0 0\n",
            "v 1 0 inf\nv 2 0 0\n",
            "v 1 0 -infinity\n",
        ] {
            let e = parse(
                "p sp 2 1\na 1 2 1\n",
                Path::new("t.gr"),
                Some((co, Path::new("t.co"))),
            )
            .unwrap_err()
            .to_string();
            assert!(e.contains("t.co: line 1") && e.contains("finite"), "{e}");
        }
    }
}

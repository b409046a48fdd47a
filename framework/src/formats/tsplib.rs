//! TSPLIB `.tsp` reader (Reinelt 1991): EUC_2D, CEIL_2D, GEO, ATT and EXPLICIT
//! (FULL_MATRIX, UPPER_ROW, LOWER_ROW, UPPER_DIAG_ROW, LOWER_DIAG_ROW).
//!
//! ## References
//! - G. Reinelt, "TSPLIB — A Traveling Salesman Problem Library", ORSA J. Computing
//!   3(4), 1991, and its DOC.pdf. GEO takes the degrees by truncation (the canonical
//!   tours of DOC.pdf §2.7 are only reproduced that way).

use std::path::Path;

use crate::error::{Error, Result};
use crate::graph::{Graph, GraphBuilder};

/// A parsed TSPLIB problem: the complete graph on its nodes.
#[derive(Debug, Clone)]
pub struct Tsplib {
    /// The `NAME` field.
    pub name: String,
    /// The complete graph (undirected for TSP, directed for ATSP).
    pub graph: Graph,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum WeightType {
    Euc2d,
    Ceil2d,
    Geo,
    Att,
    Explicit,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum WeightFormat {
    FullMatrix,
    UpperRow,
    LowerRow,
    UpperDiagRow,
    LowerDiagRow,
}

/// The largest `DIMENSION` copath reads. A TSPLIB problem is a complete graph: 5 000
/// nodes are 12.5 M edges, about 1 GB while the graph is built; the largest instance
/// of the data sets (pr1002) has 1 002.
pub const MAX_DIMENSION: usize = 5_000;

const WEIGHT_TYPES: &str = "EUC_2D, CEIL_2D, GEO, ATT, EXPLICIT";
const WEIGHT_FORMATS: &str = "FULL_MATRIX, UPPER_ROW, LOWER_ROW, UPPER_DIAG_ROW, LOWER_DIAG_ROW";

/// TSPLIB's `nint`: round half away from zero.
fn nint(x: f64) -> f64 {
    (x + 0.5).floor()
}

/// Latitude or longitude in radians from TSPLIB's DDD.MM format.
fn geo_radians(x: f64) -> f64 {
    // TSPLIB's reference value, not std's: the published GEO optima depend on it.
    #[allow(clippy::approx_constant)]
    const PI: f64 = 3.141592;
    let deg = x.trunc();
    let min = x - deg;
    PI * (deg + 5.0 * min / 3.0) / 180.0
}

fn distance(t: WeightType, a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (a[0] - b[0], a[1] - b[1]);
    match t {
        WeightType::Euc2d => nint((dx * dx + dy * dy).sqrt()),
        WeightType::Ceil2d => (dx * dx + dy * dy).sqrt().ceil(),
        WeightType::Att => {
            let r = ((dx * dx + dy * dy) / 10.0).sqrt();
            let t = nint(r);
            if t < r { t + 1.0 } else { t }
        }
        WeightType::Geo => {
            const RRR: f64 = 6378.388;
            let (lat_a, lon_a) = (geo_radians(a[0]), geo_radians(a[1]));
            let (lat_b, lon_b) = (geo_radians(b[0]), geo_radians(b[1]));
            let q1 = (lon_a - lon_b).cos();
            let q2 = (lat_a - lat_b).cos();
            let q3 = (lat_a + lat_b).cos();
            (RRR * (0.5 * ((1.0 + q1) * q2 - (1.0 - q1) * q3)).acos() + 1.0).trunc()
        }
        WeightType::Explicit => unreachable!("explicit weights are not computed"),
    }
}

/// The lines of a text, read one at a time: a file of empty lines costs nothing (a
/// `Vec` of every line would cost 16 bytes per newline). `line` is the 1-based number
/// of the last line read.
#[derive(Debug, Clone, Copy)]
struct Lines<'a> {
    rest: &'a str,
    line: usize,
}

impl<'a> Lines<'a> {
    fn next_line(&mut self) -> Option<&'a str> {
        if self.rest.is_empty() {
            return None;
        }
        let (line, rest) = match self.rest.find('\n') {
            Some(p) => (&self.rest[..p], &self.rest[p + 1..]),
            None => (self.rest, ""),
        };
        self.rest = rest;
        self.line += 1;
        Some(line.strip_suffix('\r').unwrap_or(line))
    }

    fn peek(&self) -> Option<&'a str> {
        let mut ahead = *self;
        ahead.next_line()
    }
}

/// The shortest coordinate line, `1 0 0` and its newline.
const MIN_COORD_LINE: usize = 6;

/// Parses TSPLIB text. `path` only names the file in error messages.
///
/// # Errors
/// [`Error::Parse`] naming the line and field at fault, including unsupported
/// `EDGE_WEIGHT_TYPE`s and formats.
pub fn parse(text: &str, path: &Path) -> Result<Tsplib> {
    let err = |line: usize, m: String| Error::parse(path, format!("line {line}: {m}"));
    let mut name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let mut dimension: Option<usize> = None;
    let mut wtype: Option<WeightType> = None;
    let mut wformat: Option<WeightFormat> = None;
    let mut directed = false;
    let mut coords: Option<Vec<[f64; 2]>> = None;
    let mut weights: Vec<f64> = Vec::new();
    let mut weights_line = 0;

    let mut lines = Lines {
        rest: text,
        line: 0,
    };
    while let Some(raw) = lines.next_line() {
        let line = raw.trim();
        let lineno = lines.line;
        if line.is_empty() {
            continue;
        }
        if line == "EOF" {
            break;
        }
        let (key, value) = match line.split_once(':') {
            Some((k, v)) => (k.trim(), v.trim()),
            None => (line, ""),
        };
        match key {
            "NAME" => name = value.to_string(),
            "TYPE" => match value.split_whitespace().next().unwrap_or("") {
                "TSP" => directed = false,
                "ATSP" => directed = true,
                other => {
                    return Err(err(
                        lineno,
                        format!("unsupported TYPE `{other}` (supported: TSP, ATSP)"),
                    ));
                }
            },
            "COMMENT" | "CAPACITY" | "DISPLAY_DATA_TYPE" | "NODE_COORD_TYPE" => {}
            "DIMENSION" => {
                let d: u64 = value
                    .parse()
                    .map_err(|_| err(lineno, format!("DIMENSION `{value}` is not a number")))?;
                if d == 0 {
                    return Err(err(lineno, "DIMENSION must be at least 1".into()));
                }
                if d > MAX_DIMENSION as u64 {
                    return Err(err(
                        lineno,
                        format!(
                            "DIMENSION {d} is above copath's limit of {MAX_DIMENSION} nodes (its complete graph would have {} edges)",
                            u128::from(d) * u128::from(d - 1) / 2
                        ),
                    ));
                }
                let d = d as usize;
                dimension = Some(d);
            }
            "EDGE_WEIGHT_TYPE" => {
                wtype = Some(match value {
                    "EUC_2D" => WeightType::Euc2d,
                    "CEIL_2D" => WeightType::Ceil2d,
                    "GEO" => WeightType::Geo,
                    "ATT" => WeightType::Att,
                    "EXPLICIT" => WeightType::Explicit,
                    other => {
                        return Err(err(
                            lineno,
                            format!(
                                "unsupported EDGE_WEIGHT_TYPE `{other}` (supported: {WEIGHT_TYPES})"
                            ),
                        ));
                    }
                });
            }
            "EDGE_WEIGHT_FORMAT" => {
                wformat = Some(match value {
                    "FULL_MATRIX" => WeightFormat::FullMatrix,
                    "UPPER_ROW" => WeightFormat::UpperRow,
                    "LOWER_ROW" => WeightFormat::LowerRow,
                    "UPPER_DIAG_ROW" => WeightFormat::UpperDiagRow,
                    "LOWER_DIAG_ROW" => WeightFormat::LowerDiagRow,
                    "FUNCTION" => continue,
                    other => {
                        return Err(err(
                            lineno,
                            format!(
                                "unsupported EDGE_WEIGHT_FORMAT `{other}` (supported: {WEIGHT_FORMATS})"
                            ),
                        ));
                    }
                });
            }
            "NODE_COORD_SECTION" | "DISPLAY_DATA_SECTION" => {
                let n = dimension.ok_or_else(|| err(lineno, format!("{key} before DIMENSION")))?;
                // One line per node: checked against what is left of the file before
                // the table is allocated.
                let left = lines.rest.len();
                if n.saturating_mul(MIN_COORD_LINE) > left + 1 {
                    return Err(err(
                        lineno,
                        format!(
                            "{key} ends early: DIMENSION {n} needs {n} lines of `id x y`, the file has {left} bytes left"
                        ),
                    ));
                }
                let mut c = vec![[f64::NAN; 2]; n];
                for _ in 0..n {
                    let Some(l) = lines.next_line() else {
                        return Err(err(
                            lines.line + 1,
                            format!("{key} ends early: expected {n} nodes"),
                        ));
                    };
                    let i = lines.line;
                    let f: Vec<&str> = l.split_whitespace().collect();
                    if f.len() < 3 {
                        return Err(err(i, format!("expected `id x y`, found `{}`", l.trim())));
                    }
                    let id: usize = f[0]
                        .parse()
                        .map_err(|_| err(i, format!("node id `{}` is not a number", f[0])))?;
                    if id == 0 || id > n {
                        return Err(err(i, format!("node id {id} outside 1..={n}")));
                    }
                    let x: f64 = f[1]
                        .parse()
                        .map_err(|_| err(i, format!("coordinate `{}` is not a number", f[1])))?;
                    let y: f64 = f[2]
                        .parse()
                        .map_err(|_| err(i, format!("coordinate `{}` is not a number", f[2])))?;
                    if !x.is_finite() || !y.is_finite() {
                        return Err(err(i, "coordinates must be finite".into()));
                    }
                    c[id - 1] = [x, y];
                }
                if let Some(pos) = c.iter().position(|p| p[0].is_nan()) {
                    return Err(err(
                        lines.line,
                        format!("{key} gives no coordinates for node {}", pos + 1),
                    ));
                }
                // Display data never overrides real coordinates.
                if key == "NODE_COORD_SECTION" || coords.is_none() {
                    coords = Some(c);
                }
            }
            "EDGE_WEIGHT_SECTION" => {
                weights_line = lineno;
                while let Some(l) = lines.peek() {
                    let t = l.trim();
                    if t.starts_with(|c: char| c.is_ascii_alphabetic()) {
                        break;
                    }
                    lines.next_line();
                    let i = lines.line;
                    for tok in t.split_whitespace() {
                        // No format of DIMENSION <= MAX_DIMENSION needs more.
                        if weights.len() >= MAX_DIMENSION * MAX_DIMENSION {
                            return Err(err(
                                i,
                                format!(
                                    "EDGE_WEIGHT_SECTION holds more than {} weights, the most a DIMENSION of {MAX_DIMENSION} needs",
                                    MAX_DIMENSION * MAX_DIMENSION
                                ),
                            ));
                        }
                        let w: f64 = tok
                            .parse()
                            .map_err(|_| err(i, format!("edge weight `{tok}` is not a number")))?;
                        if !w.is_finite() || w < 0.0 {
                            return Err(err(
                                i,
                                format!("edge weight {tok} must be finite and >= 0"),
                            ));
                        }
                        weights.push(w);
                    }
                }
            }
            other => return Err(err(lineno, format!("unknown keyword `{other}`"))),
        }
    }

    let n = dimension.ok_or_else(|| Error::parse(path, "missing DIMENSION"))?;
    let wtype = wtype.ok_or_else(|| Error::parse(path, "missing EDGE_WEIGHT_TYPE"))?;
    let mut b = GraphBuilder::new(n, directed);
    if let Some(c) = &coords {
        for (u, p) in c.iter().enumerate() {
            b.set_coords(u, p[0], p[1]);
        }
    }
    if wtype == WeightType::Explicit {
        let format = wformat.ok_or_else(|| {
            Error::parse(
                path,
                "EDGE_WEIGHT_TYPE EXPLICIT needs an EDGE_WEIGHT_FORMAT",
            )
        })?;
        // n <= MAX_DIMENSION, so none of these overflows; checked all the same.
        let expected = match format {
            WeightFormat::FullMatrix => n.checked_mul(n),
            WeightFormat::UpperRow | WeightFormat::LowerRow => n.checked_mul(n - 1).map(|x| x / 2),
            WeightFormat::UpperDiagRow | WeightFormat::LowerDiagRow => {
                n.checked_mul(n + 1).map(|x| x / 2)
            }
        }
        .ok_or_else(|| err(weights_line, format!("DIMENSION {n} is too large")))?;
        if weights.len() != expected {
            return Err(err(
                weights_line,
                format!(
                    "EDGE_WEIGHT_SECTION has {} weights; {format:?} of dimension {n} needs {expected}",
                    weights.len()
                ),
            ));
        }
        if directed && format != WeightFormat::FullMatrix {
            return Err(Error::parse(
                path,
                "ATSP needs EDGE_WEIGHT_FORMAT FULL_MATRIX",
            ));
        }
        b.reserve(expected);
        let mut w = weights.into_iter();
        let mut next = || w.next().unwrap_or(0.0);
        match format {
            WeightFormat::FullMatrix => {
                for u in 0..n {
                    for v in 0..n {
                        let c = next();
                        // A symmetric TSP's full matrix lists each edge twice; the
                        // builder keeps the cheaper copy.
                        if u != v {
                            b.add_edge(u, v, c)?;
                        }
                    }
                }
            }
            WeightFormat::UpperRow => {
                for u in 0..n {
                    for v in u + 1..n {
                        b.add_edge(u, v, next())?;
                    }
                }
            }
            WeightFormat::LowerRow => {
                for u in 0..n {
                    for v in 0..u {
                        b.add_edge(u, v, next())?;
                    }
                }
            }
            WeightFormat::UpperDiagRow => {
                for u in 0..n {
                    for v in u..n {
                        let c = next();
                        if u != v {
                            b.add_edge(u, v, c)?;
                        }
                    }
                }
            }
            WeightFormat::LowerDiagRow => {
                for u in 0..n {
                    for v in 0..=u {
                        let c = next();
                        if u != v {
                            b.add_edge(u, v, c)?;
                        }
                    }
                }
            }
        }
    } else {
        let c = coords.ok_or_else(|| {
            Error::parse(
                path,
                format!("EDGE_WEIGHT_TYPE {wtype:?} needs a NODE_COORD_SECTION"),
            )
        })?;
        b.reserve(n * (n - 1) / 2);
        for u in 0..n {
            for v in u + 1..n {
                b.add_edge(u, v, distance(wtype, c[u], c[v]))?;
            }
        }
    }
    Ok(Tsplib {
        name,
        graph: b.build(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(text: &str) -> Result<Tsplib> {
        parse(text, Path::new("t.tsp"))
    }

    #[test]
    fn explicit_formats_agree() {
        // The same 3-node symmetric matrix [[0,1,2],[1,0,3],[2,3,0]] in every format.
        let head = "NAME : t\nTYPE: TSP\nDIMENSION: 3\nEDGE_WEIGHT_TYPE: EXPLICIT\n";
        for (fmt, data) in [
            ("FULL_MATRIX", "0 1 2\n1 0 3\n2 3 0"),
            ("UPPER_ROW", "1 2\n3"),
            ("LOWER_ROW", "1\n2 3"),
            ("UPPER_DIAG_ROW", "0 1 2\n0 3\n0"),
            ("LOWER_DIAG_ROW", "0\n1 0\n2 3 0"),
        ] {
            let t = p(&format!(
                "{head}EDGE_WEIGHT_FORMAT: {fmt}\nEDGE_WEIGHT_SECTION\n{data}\nEOF\n"
            ))
            .unwrap();
            let g = &t.graph;
            assert_eq!(g.arc_cost(0, 1), Some(1.0), "{fmt}");
            assert_eq!(g.arc_cost(2, 0), Some(2.0), "{fmt}");
            assert_eq!(g.arc_cost(1, 2), Some(3.0), "{fmt}");
        }
    }

    #[test]
    fn coordinate_metrics() {
        let a = [0.0, 0.0];
        let b = [3.0, 4.2];
        assert_eq!(distance(WeightType::Euc2d, a, b), 5.0);
        assert_eq!(distance(WeightType::Ceil2d, a, b), 6.0);
        // att: r = sqrt(27.64/10) = 1.66, nint = 2 >= r.
        assert_eq!(distance(WeightType::Att, a, b), 2.0);
        assert_eq!(distance(WeightType::Att, [0.0, 0.0], [10.0, 0.0]), 4.0);
    }

    #[test]
    fn errors_name_the_line() {
        let e = p("NAME: x\nDIMENSION: 2\nEDGE_WEIGHT_TYPE: XRAY1\n").unwrap_err();
        assert_eq!(
            e.to_string(),
            "t.tsp: line 3: unsupported EDGE_WEIGHT_TYPE `XRAY1` (supported: EUC_2D, CEIL_2D, GEO, ATT, EXPLICIT)"
        );
        let e =
            p("DIMENSION: 2\nEDGE_WEIGHT_TYPE: EUC_2D\nNODE_COORD_SECTION\n1 0 0\n").unwrap_err();
        assert!(e.to_string().contains("ends early"), "{e}");
        let e = p("DIMENSION: 2\nEDGE_WEIGHT_TYPE: EXPLICIT\nEDGE_WEIGHT_FORMAT: FULL_MATRIX\nEDGE_WEIGHT_SECTION\n0 1 1\n")
            .unwrap_err();
        assert!(e.to_string().contains("needs 4"), "{e}");
        let e = p("DIMENSION: 2\nEDGE_WEIGHT_TYPE: EXPLICIT\nEDGE_WEIGHT_FORMAT: UPPER_ROW\nEDGE_WEIGHT_SECTION\n-3\n")
            .unwrap_err();
        assert!(e.to_string().contains(">= 0"), "{e}");
    }

    #[test]
    fn hostile_dimensions_are_refused_before_allocating() {
        // 110 bytes that once wrapped n*n to 0 and built edges without end.
        let e = p("NAME: x\nTYPE: TSP\nDIMENSION: 4294967296\nEDGE_WEIGHT_TYPE: EXPLICIT\nEDGE_WEIGHT_FORMAT: FULL_MATRIX\nEDGE_WEIGHT_SECTION\nEOF\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("line 3") && e.contains("DIMENSION 4294967296 is above"),
            "{e}"
        );
        for d in ["18446744073709551615", "99999999999999999999", "-1"] {
            let e = p(&format!("DIMENSION: {d}\n")).unwrap_err().to_string();
            assert!(e.contains("line 1: DIMENSION"), "{e}");
        }
        let e = p("DIMENSION: 5000\nEDGE_WEIGHT_TYPE: EUC_2D\nNODE_COORD_SECTION\n1 0 0\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("needs 5000 lines of `id x y`, the file has 6 bytes left"),
            "{e}"
        );
    }
}

//! A compact binary graph file: the CSR arrays as they are in memory, so a graph of
//! 10⁶ nodes loads in a fraction of the time its JSON takes to parse. Used as a cache
//! of large JSON graph files ([`read_graph`](super::read_graph)); JSON stays the
//! interchange format. OSM ids and arc shapes are not stored: graphs that have them
//! are not cached.
//!
//! Layout (little endian): magic `COPATHGR`, version u32, directed u8, has-coords u8,
//! has-names u8, pad u8, source length u64, source modification time in ns u64, n u64,
//! m u64; then n + 1 offsets u64, m heads u32, m costs f64, 2n coordinates f64 when
//! present, and per node a name length u32 (`u32::MAX` = none) and its UTF-8 bytes.

use std::path::Path;

use crate::error::{Error, Result};
use crate::graph::{Graph, NodeId, check_cost};

const MAGIC: &[u8; 8] = b"COPATHGR";
const VERSION: u32 = 1;
const NO_NAME: u32 = u32::MAX;

/// Which source file a cache was made from: its length and modification time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SourceStamp {
    /// Length in bytes.
    pub len: u64,
    /// Modification time in nanoseconds since the epoch (0 when unknown).
    pub modified_ns: u64,
}

impl SourceStamp {
    /// The stamp of the file at `path`, if it can be read.
    pub fn of(path: &Path) -> Option<SourceStamp> {
        let m = std::fs::metadata(path).ok()?;
        let modified_ns = m
            .modified()
            .ok()
            .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
            .map_or(0, |d| u64::try_from(d.as_nanos()).unwrap_or(u64::MAX));
        Some(SourceStamp {
            len: m.len(),
            modified_ns,
        })
    }
}

/// The bytes of `g` in the binary format, stamped with its source file.
pub fn to_bytes(g: &Graph, source: SourceStamp) -> Vec<u8> {
    let n = g.node_count();
    let m = g.arc_count();
    let mut b = Vec::with_capacity(64 + n * 24 + m * 12);
    b.extend_from_slice(MAGIC);
    b.extend_from_slice(&VERSION.to_le_bytes());
    let names = (0..n as NodeId).any(|u| g.name(u).is_some());
    b.extend_from_slice(&[
        u8::from(g.is_directed()),
        u8::from(g.coords().is_some()),
        u8::from(names),
        0,
    ]);
    for x in [source.len, source.modified_ns, n as u64, m as u64] {
        b.extend_from_slice(&x.to_le_bytes());
    }
    let mut offset = 0u64;
    b.extend_from_slice(&offset.to_le_bytes());
    for u in 0..n as NodeId {
        offset += g.neighbors(u).len() as u64;
        b.extend_from_slice(&offset.to_le_bytes());
    }
    for u in 0..n as NodeId {
        for &v in g.neighbors(u) {
            b.extend_from_slice(&v.to_le_bytes());
        }
    }
    for u in 0..n as NodeId {
        for &c in g.costs(u) {
            b.extend_from_slice(&c.to_le_bytes());
        }
    }
    if let Some(xy) = g.coords() {
        for p in xy {
            b.extend_from_slice(&p[0].to_le_bytes());
            b.extend_from_slice(&p[1].to_le_bytes());
        }
    }
    if names {
        for u in 0..n as NodeId {
            match g.name(u) {
                Some(s) => {
                    b.extend_from_slice(&(s.len() as u32).to_le_bytes());
                    b.extend_from_slice(s.as_bytes());
                }
                None => b.extend_from_slice(&NO_NAME.to_le_bytes()),
            }
        }
    }
    b
}

/// Reads the header's source stamp without reading the graph.
pub fn stamp_of(bytes: &[u8]) -> Option<SourceStamp> {
    if bytes.get(..8)? != MAGIC || bytes.get(8..12)? != VERSION.to_le_bytes() {
        return None;
    }
    let u = |at: usize| -> Option<u64> {
        Some(u64::from_le_bytes(bytes.get(at..at + 8)?.try_into().ok()?))
    };
    Some(SourceStamp {
        len: u(16)?,
        modified_ns: u(24)?,
    })
}

/// The graph in `bytes`, every size, index and cost checked (a damaged file is an
/// error naming `path`, never a panic).
///
/// # Errors
/// [`Error::Parse`] saying what is wrong.
pub fn from_bytes(bytes: &[u8], path: &Path) -> Result<Graph> {
    let bad = |m: String| Error::parse(path, format!("binary graph: {m}"));
    if bytes.get(..8) != Some(MAGIC.as_slice()) {
        return Err(bad("not a copath binary graph".into()));
    }
    if bytes.get(8..12) != Some(VERSION.to_le_bytes().as_slice()) {
        return Err(bad("unsupported version".into()));
    }
    let mut pos = 48usize;
    let word = |at: usize| -> Result<u64> {
        bytes
            .get(at..at + 8)
            .and_then(|s| s.try_into().ok())
            .map(u64::from_le_bytes)
            .ok_or_else(|| bad("truncated header".into()))
    };
    let flags = bytes
        .get(12..16)
        .ok_or_else(|| bad("truncated header".into()))?;
    let (directed, has_coords, has_names) = (flags[0] == 1, flags[1] == 1, flags[2] == 1);
    let n = usize::try_from(word(32)?).map_err(|_| bad("node count out of range".into()))?;
    let m = usize::try_from(word(40)?).map_err(|_| bad("arc count out of range".into()))?;
    // Everything but the names has a fixed size: check it before allocating.
    let fixed = (|| {
        let mut s = pos.checked_add(n.checked_add(1)?.checked_mul(8)?)?;
        s = s.checked_add(m.checked_mul(12)?)?;
        if has_coords {
            s = s.checked_add(n.checked_mul(16)?)?;
        }
        Some(s)
    })()
    .ok_or_else(|| bad("sizes overflow".into()))?;
    if fixed > bytes.len() || n >= NodeId::MAX as usize {
        return Err(bad(format!(
            "{} bytes cannot hold {n} nodes and {m} arcs",
            bytes.len()
        )));
    }
    let mut take = |k: usize| {
        let s = &bytes[pos..pos + k];
        pos += k;
        s
    };
    let offsets: Vec<u64> = take((n + 1) * 8)
        .chunks_exact(8)
        .map(|c| u64::from_le_bytes(c.try_into().unwrap_or([0; 8])))
        .collect();
    let heads: Vec<NodeId> = take(m * 4)
        .chunks_exact(4)
        .map(|c| u32::from_le_bytes(c.try_into().unwrap_or([0; 4])))
        .collect();
    let costs: Vec<f64> = take(m * 8)
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap_or([0; 8])))
        .collect();
    if offsets[0] != 0 || offsets[n] != m as u64 || offsets.windows(2).any(|w| w[0] > w[1]) {
        return Err(bad("arc offsets are not monotone".into()));
    }
    let mut arcs = Vec::with_capacity(m);
    for u in 0..n {
        let row = offsets[u] as usize..offsets[u + 1] as usize;
        let mut prev: Option<NodeId> = None;
        for e in row {
            let (v, c) = (heads[e], costs[e]);
            if v as usize >= n || v as usize == u || prev.is_some_and(|p| p >= v) {
                return Err(bad(format!("arc {e} of node {u} is invalid")));
            }
            check_cost(c).map_err(|msg| bad(format!("arc {e} of node {u}: {msg}")))?;
            prev = Some(v);
            arcs.push((u as NodeId, v, c));
        }
    }
    let coords = if has_coords {
        let xy: Vec<[f64; 2]> = take(n * 16)
            .chunks_exact(16)
            .map(|c| {
                let f = |k: usize| f64::from_le_bytes(c[k..k + 8].try_into().unwrap_or([0; 8]));
                [f(0), f(8)]
            })
            .collect();
        if xy.iter().flatten().any(|v| !v.is_finite()) {
            return Err(bad("a coordinate is not finite".into()));
        }
        Some(xy)
    } else {
        None
    };
    let names = if has_names {
        let mut names = Vec::with_capacity(n);
        for u in 0..n {
            let len = bytes
                .get(pos..pos + 4)
                .and_then(|s| s.try_into().ok())
                .map(u32::from_le_bytes)
                .ok_or_else(|| bad(format!("truncated name of node {u}")))?;
            pos += 4;
            if len == NO_NAME {
                names.push(None);
                continue;
            }
            let s = bytes
                .get(pos..pos + len as usize)
                .ok_or_else(|| bad(format!("truncated name of node {u}")))?;
            pos += len as usize;
            let s = std::str::from_utf8(s)
                .map_err(|_| bad(format!("name of node {u} is not UTF-8")))?;
            names.push(Some(s.to_string()));
        }
        Some(names)
    } else {
        None
    };
    if pos != bytes.len() {
        return Err(bad(format!("{} trailing bytes", bytes.len() - pos)));
    }
    Ok(Graph::from_sorted_arcs(n, directed, &arcs, coords, names))
}

/// Where the binary cache of the graph file `source` lives: `.copath-cache/` beside it.
pub fn cache_path(source: &Path) -> std::path::PathBuf {
    let dir = source
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = source
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    dir.join(".copath-cache").join(format!("{name}.graph.bin"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_keeps_the_fingerprint_coordinates_and_names() {
        let mut b = crate::GraphBuilder::new(4, false);
        b.add_edge(0, 1, 1.5).unwrap();
        b.add_edge(1, 2, 2.0).unwrap();
        b.set_coords(3, 1.0, -2.0);
        b.set_name(2, "Kauppatori".into());
        let g = b.build();
        let bytes = to_bytes(
            &g,
            SourceStamp {
                len: 9,
                modified_ns: 3,
            },
        );
        let p = Path::new("g.bin");
        let h = from_bytes(&bytes, p).unwrap();
        assert_eq!(h.fingerprint(), g.fingerprint());
        assert_eq!(h.coords(), g.coords());
        assert_eq!(h.name(2), Some("Kauppatori"));
        assert_eq!(h.name(1), None);
        assert!(!h.is_directed());
        assert_eq!(
            stamp_of(&bytes),
            Some(SourceStamp {
                len: 9,
                modified_ns: 3
            })
        );
        for cut in [0, 10, 47, 60, bytes.len() - 1] {
            assert!(from_bytes(&bytes[..cut], p).is_err(), "cut at {cut}");
        }
        let big = crate::test_graphs::grid(5000, 2);
        let back = from_bytes(&to_bytes(&big, SourceStamp::default()), p).unwrap();
        assert_eq!(back.fingerprint(), big.fingerprint());
    }
}

//! File formats: JSON instances and graphs, TSPLIB `.tsp`, DIMACS `.gr` / `.co`.

pub mod binary;
pub mod csv;
pub mod dimacs;
pub mod json;
pub mod osm;
pub mod tsplib;

use std::path::Path;

use crate::error::{Error, Result, read_text};
use crate::graph::Graph;

/// The graph file formats copath reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GraphFormat {
    /// The JSON graph object of DESIGN.md.
    Json,
    /// TSPLIB `.tsp`.
    Tsplib,
    /// DIMACS `.gr` (with `.co` beside it when present).
    Dimacs,
    /// A CSV edge list `.csv` (with `NAME.nodes.csv` beside it when present).
    Csv,
    /// An OpenStreetMap extract `.osm.pbf` (car profile, travel time).
    Osm,
}

impl GraphFormat {
    /// The format implied by a file name's extension (JSON for anything else).
    pub fn of(path: &Path) -> GraphFormat {
        match path.extension().and_then(|e| e.to_str()) {
            Some("tsp") => GraphFormat::Tsplib,
            Some("gr") => GraphFormat::Dimacs,
            Some("csv") => GraphFormat::Csv,
            Some("pbf") => GraphFormat::Osm,
            _ => GraphFormat::Json,
        }
    }
}

/// Reads a graph file in the format its extension names.
///
/// # Errors
/// [`Error::Io`], [`Error::NotUtf8`], [`Error::Parse`] or [`Error::Invalid`], each
/// naming the file.
pub fn read_graph(path: &Path) -> Result<Graph> {
    let format = GraphFormat::of(path);
    // A PBF is binary: not read as text.
    let text = match format {
        GraphFormat::Osm => String::new(),
        _ => read_text(path)?,
    };
    match format {
        GraphFormat::Osm => Ok(osm::read(path, osm::Profile::Car, osm::Metric::Time)?.graph),
        GraphFormat::Tsplib => Ok(tsplib::parse(&text, path)?.graph),
        GraphFormat::Dimacs => {
            let co_path = path.with_extension("co");
            let co = if co_path.exists() {
                Some(read_text(&co_path)?)
            } else {
                None
            };
            dimacs::parse(&text, path, co.as_deref().map(|c| (c, co_path.as_path())))
        }
        GraphFormat::Csv => {
            let nodes_path = csv::nodes_path(path);
            let nodes = if nodes_path.exists() {
                Some(read_text(&nodes_path)?)
            } else {
                None
            };
            csv::parse(
                &text,
                path,
                nodes.as_deref().map(|n| (n, nodes_path.as_path())),
            )
        }
        GraphFormat::Json => {
            let g: json::JsonGraph =
                serde_json::from_str(&text).map_err(|e| json::json_error(path, &e))?;
            g.build().map_err(|e| e.in_file(path))
        }
    }
}

/// JSON graph files at least this large are cached in binary beside them.
pub const BINARY_CACHE_MIN_BYTES: u64 = 8 << 20;

/// [`read_graph`] through the binary cache: a JSON graph file of at least
/// [`BINARY_CACHE_MIN_BYTES`] is read from `.copath-cache/NAME.graph.bin` beside it
/// when that cache was made from this very file (same length and modification time),
/// and otherwise parsed and cached (atomically; a cache that cannot be written, or a
/// damaged one, only costs the parse).
///
/// # Errors
/// As [`read_graph`].
pub fn read_graph_cached(path: &Path) -> Result<Graph> {
    read_graph_cached_from(path, BINARY_CACHE_MIN_BYTES)
}

/// [`read_graph_cached`] for JSON files of at least `min_bytes`.
///
/// # Errors
/// As [`read_graph`].
pub fn read_graph_cached_from(path: &Path, min_bytes: u64) -> Result<Graph> {
    let stamp = binary::SourceStamp::of(path);
    let big = stamp.is_some_and(|s| s.len >= min_bytes);
    if !big || GraphFormat::of(path) != GraphFormat::Json {
        return read_graph(path);
    }
    let cache = binary::cache_path(path);
    if let Ok(bytes) = std::fs::read(&cache)
        && binary::stamp_of(&bytes) == stamp
        && let Ok(g) = binary::from_bytes(&bytes, &cache)
    {
        return Ok(g);
    }
    let g = read_graph(path)?;
    // The binary format does not carry OSM ids: such graphs are not cached.
    if g.has_osm_ids() {
        return Ok(g);
    }
    if let Some(dir) = cache.parent() {
        let _ = std::fs::create_dir_all(dir);
    }
    let _ = write_atomic(&cache, &binary::to_bytes(&g, stamp.unwrap_or_default()));
    Ok(g)
}

/// Writes `contents` to `path` atomically: to a temporary file beside it, then a
/// rename, so a failure never leaves a half-written file.
///
/// # Errors
/// [`Error::Io`] naming the file.
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<()> {
    let io = |source| Error::Io {
        path: path.to_path_buf(),
        source,
    };
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    std::fs::write(&tmp, contents).map_err(io)?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        io(e)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_binary_cache_is_used_refreshed_and_survives_damage() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("g.json");
        let g = crate::generate::grid(300, 4);
        let text = |g: &Graph| {
            let mut v = Vec::new();
            json::write_graph(g, &mut v).expect("in memory");
            v
        };
        std::fs::write(&path, text(&g)).expect("write");
        let first = read_graph_cached_from(&path, 0).expect("parsed");
        let cache = binary::cache_path(&path);
        assert!(cache.exists());
        assert_eq!(first.fingerprint(), g.fingerprint());
        let cached = read_graph_cached_from(&path, 0).expect("cached");
        assert_eq!(cached.fingerprint(), g.fingerprint());
        // An edited source makes the cache stale; a damaged cache is reparsed.
        let h = crate::generate::grid(200, 5);
        // Same length would be possible; a different size makes the stamp differ.
        std::fs::write(&path, text(&h)).expect("write");
        assert_eq!(
            read_graph_cached_from(&path, 0)
                .expect("reparsed")
                .fingerprint(),
            h.fingerprint()
        );
        let mut bytes = std::fs::read(&cache).expect("cache");
        let at = bytes.len() / 2;
        bytes.truncate(at);
        std::fs::write(&cache, bytes).expect("write");
        assert_eq!(
            read_graph_cached_from(&path, 0)
                .expect("reparsed")
                .fingerprint(),
            h.fingerprint()
        );
    }
}
